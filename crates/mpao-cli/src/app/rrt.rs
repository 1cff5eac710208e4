//! `mpao rrt`: the paper's classical baseline on a dataset split — RRT-Connect between the IK
//! solutions of each object's waypoints (or between the first and the last only), its path
//! checked with the method's criteria; per type: paths found, feasible, their deviation, time.

use super::object_progress;
use mpao::Exit;
use mpao::args::DecodeArgs;
use mpao::io::format;
use mpao::io::labels::find_labels;
use mpao::io::reports::{RrtFile, RrtObject, RrtPath, RrtSegments, RrtType, SkippedObject, finite};
use mpao::object::Group;
use mpao::pipeline::{Dataset, Decode, SceneCache, check_labels_present};
use mpao::planners::{Connect, RrtOptions, rrt_connect};
use mpao::split::Splits;
use mpao::{Error, Result};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    dataset: PathBuf,
    /// Split planned for.
    #[arg(long, default_value = "test")]
    split: Splits,
    /// The objects' labels: each object's base and θ₀ are its first feasible candidate's, else
    /// those of the candidate that got furthest with every waypoint solved.
    #[arg(long)]
    labels: PathBuf,
    /// Join each waypoint's IK solution to the next, or the first to the last only.
    #[arg(long, value_enum, default_value = "waypoints")]
    connect: Connect,
    /// Seed of the planner's sampling.
    #[arg(long, default_value_t = RrtOptions::default().seed)]
    seed: u64,
    /// Node spacing of the trees (rad, Euclidean over the joints).
    #[arg(long, default_value_t = RrtOptions::default().extend, value_parser = mpao::args::positive)]
    extend: f64,
    /// Random samples per segment before giving up.
    #[arg(long, default_value_t = RrtOptions::default().max_samples)]
    max_samples: usize,
    /// The results (`mpao.rrt` v1: per type and per object).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        Ok(Config {
            dataset: self.dataset,
            split: self.split,
            labels: self.labels,
            connect: self.connect,
            opts: RrtOptions { seed: self.seed, extend: self.extend, max_samples: self.max_samples },
            out: self.out,
            decode: self.decode.config()?,
        })
    }
}

pub struct Config {
    pub dataset: PathBuf,
    pub split: Splits,
    pub labels: PathBuf,
    pub connect: Connect,
    pub opts: RrtOptions,
    pub out: Option<PathBuf>,
    pub decode: Decode,
}

/// Per type.
#[derive(Default)]
struct Tally {
    objects: usize,
    /// Objects with a candidate whose every waypoint is solved (something to connect).
    with_waypoints: usize,
    found: usize,
    feasible: usize,
    /// Each path's largest deviation (m, rad).
    deviations: Vec<(f64, f64)>,
    seconds: Vec<f64>,
}

fn median(v: &[f64]) -> f64 {
    mpao::math::median(v).unwrap_or(f64::NAN)
}

pub fn run(c: &Config) -> Result<Exit> {
    let d = &c.decode;
    let ds = Dataset::open(&c.dataset)?;
    let work = ds.objects(c.split)?;
    check_labels_present(&c.labels, &work)?;
    let robots = d.robots()?;
    let mut scenes = SceneCache::new(d.up);
    let mut by: BTreeMap<Group, Tally> = BTreeMap::new();
    let (mut per_object, mut skipped) = (Vec::new(), Vec::new());
    let bar = object_progress(work.len());
    for &item in &work {
        bar.set_message(item.object.to_string());
        let one = (|| -> Result<RrtObject> {
            let file = find_labels(&c.labels, &item.scene.name, item.object)
                .ok_or_else(|| Error::mismatch(format!("no labels of {} in {}", item.object, c.labels.display())))?;
            let (obj, scene, stat) = scenes.prepare(&ds, item)?;
            let l = d.read_labels(&file, &obj.id)?;
            let fam = obj.articulation.family();
            // The strategy RRT starts from: a feasible candidate's, else the furthest failure
            // that solved every waypoint.
            let reached = |c: &&mpao::labels::CandidateLabel| {
                !matches!(c.outcome.reason_name(), "base_in_collision" | "ik_failed")
            };
            let pick = l.candidates.iter().find(|c| c.outcome.success).or_else(|| {
                l.candidates.iter().filter(reached).max_by(|a, b| a.outcome.progress.total_cmp(&b.outcome.progress))
            });
            let mut row = RrtObject {
                object: obj.id.clone(),
                articulation: obj.articulation.name().to_string(),
                ..Default::default()
            };
            for g in Group::of(fam) {
                by.entry(g).or_default().objects += 1;
            }
            let Some(pick) = pick else {
                row.result = Some("no candidate solves every waypoint".into());
                return Ok(row);
            };
            let obstacles = d.obstacles(scene, &stat, &obj)?;
            let checker = d.checker(&obj, &obstacles, &robots)?;
            let plan = checker.decode_full(pick.index.index);
            let r = rrt_connect(&checker, plan.candidate.height, &plan.base, &plan.waypoint_q, c.connect, &c.opts);
            let rep = r.report.as_ref();
            let (mt, mr) = rep.map(|x| x.max_deviation()).unwrap_or((f64::NAN, f64::NAN));
            for g in Group::of(fam) {
                let t = by.entry(g).or_default();
                t.with_waypoints += 1;
                t.seconds.push(r.seconds);
                if let Some(x) = rep {
                    t.found += 1;
                    t.feasible += x.success() as usize;
                    t.deviations.push((mt, mr));
                }
            }
            row.candidate = Some(pick.index.index);
            row.candidate_success = Some(pick.outcome.success);
            row.segments = Some(RrtSegments { connected: r.segments.0, tried: r.segments.1 });
            row.found = Some(rep.is_some());
            row.seconds = Some(r.seconds);
            row.path = rep.map(|x| RrtPath {
                success: x.success(),
                reason: x.outcome.reason_name().to_string(),
                configurations: r.path.as_ref().map(Vec::len),
                states: x.steps.len(),
                max_translation: finite(mt),
                max_rotation: finite(mr),
                goal: [x.goal_translation, x.goal_rotation],
            });
            Ok(row)
        })();
        match one {
            Ok(row) => per_object.push(row),
            Err(e) => {
                bar.println(format!("error: {}: {e}", item.object));
                skipped.push(SkippedObject { object: item.object.to_string(), error: e.to_string() });
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let pct = |a: usize, b: usize| if b == 0 { f64::NAN } else { 100.0 * a as f64 / b as f64 };
    println!(
        "RRT-Connect ({}) from each object's waypoint IK solutions, paths checked with the method's criteria",
        match c.connect {
            Connect::Waypoints => "waypoint to waypoint",
            Connect::Ends => "first to last waypoint",
        }
    );
    println!(
        "{:<15} {:>7} {:>9} {:>10} {:>9} {:>24} {:>9}",
        "type", "objects", "with IK", "path found", "feasible", "max deviation m / rad", "median s"
    );
    let mut types = Vec::new();
    for g in Group::ALL {
        let Some(t) = by.get(&g) else { continue };
        let (dt, dr): (Vec<f64>, Vec<f64>) = t.deviations.iter().copied().unzip();
        let (mt, mr, secs) = (median(&dt), median(&dr), median(&t.seconds));
        let least = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "{:<15} {:>7} {:>9} {:>9.1}% {:>8.1}% {:>24} {:>9.2}",
            g.name(),
            t.objects,
            t.with_waypoints,
            pct(t.found, t.with_waypoints),
            pct(t.feasible, t.objects),
            format!("{mt:.3} / {mr:.3} (min {:.3})", least(&dt)),
            secs
        );
        types.push(RrtType {
            family: g,
            objects: t.objects,
            with_waypoints: t.with_waypoints,
            found: t.found,
            feasible: t.feasible,
            success_pct: finite(pct(t.feasible, t.objects)),
            median_max_translation: finite(mt),
            median_max_rotation: finite(mr),
            min_max_translation: finite(least(&dt)),
            min_max_rotation: finite(least(&dr)),
            median_seconds: finite(secs),
        });
    }
    if let Some(out) = &c.out {
        let connect = match c.connect {
            Connect::Waypoints => "waypoints",
            Connect::Ends => "ends",
        };
        let file = RrtFile {
            split: c.split.to_string(),
            connect: connect.into(),
            seed: c.opts.seed,
            extend: c.opts.extend,
            max_samples: c.opts.max_samples,
            types,
            objects: per_object,
            skipped: skipped.clone(),
        };
        format::write(out, &file)?;
        println!("-> {}", out.display());
    }
    Ok(if skipped.is_empty() { Exit::Ok } else { Exit::BadInput })
}

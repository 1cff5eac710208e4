//! `mpao label`: ground-truth labels of one object, or of a dataset split with a progress bar,
//! resumable (finished objects are skipped; files are written atomically so a partial one never
//! counts), shardable, recording bad objects and going on.

use super::{Decode, SceneCache, object_progress, prepare, split_objects};
use mpao::feasibility::RobotAtHeight;
use mpao::io::dataset::load_manifest;
use mpao::io::labels::{LabelFormat, read_summary, write_labels};
use mpao::io::object::load_object;
use mpao::io::write_json;
use mpao::labels::{LabelFile, label_all, label_file};
use mpao::object::ArticulatedObject;
use mpao::scene::Scene;
use mpao::{Error, Result};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What to label.
pub enum Target {
    Object { scene: PathBuf, object: PathBuf },
    Dataset { dataset: PathBuf, split: String, shard: Shard },
}

/// Part `index` (0-based) of `count`, for cluster job arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// "i/n" with 1 <= i <= n.
    pub fn parse(s: &str) -> Result<Shard> {
        let bad = || Error::usage(format!("--shard {s}: expected i/n with 1 <= i <= n"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if i == 0 || i > n {
            return Err(bad());
        }
        Ok(Shard { index: i - 1, count: n })
    }
}

pub struct Config {
    pub target: Target,
    /// Labels file (one object) or folder (dataset).
    pub out: PathBuf,
    /// Storage of the files written into a dataset folder (one object: by `out`'s name).
    pub format: LabelFormat,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<i32> {
    match &c.target {
        Target::Object { scene, object } => label_one(c, scene, object),
        Target::Dataset { dataset, split, shard } => label_dataset(c, dataset, split, *shard),
    }
}

/// Labels one object against its static scene.
/// Labels one object against its static obstacles (`Decode::obstacles`: the scene without the
/// part, or depth voxels of views of `full`).
pub fn label_with(
    obj: &ArticulatedObject,
    full: &Scene,
    stat: &Scene,
    robots: &[RobotAtHeight],
    d: &Decode,
) -> Result<LabelFile> {
    let obstacles = d.obstacles(full, stat, obj)?;
    let checker = d.checker(obj, &obstacles, robots)?;
    let t = Instant::now();
    let outcomes = label_all(&checker);
    let mut l = label_file(&checker, outcomes, t.elapsed().as_secs_f64());
    l.obstacles = d.obstacles.name();
    Ok(l)
}

fn print_counts(l: &LabelFile) {
    let total = l.candidates.len();
    println!("{:<20} {:>6} {:>7}", "result", "count", "share");
    for (k, v) in &l.counts {
        println!("{:<20} {:>6} {:>6.1}%", k, v, 100.0 * *v as f64 / total as f64);
    }
    println!(
        "{} candidates in {:.2} s ({:.0} us per candidate, {} threads)",
        total,
        l.seconds,
        l.seconds * 1e6 / total as f64,
        rayon::current_num_threads()
    );
}

fn label_one(c: &Config, scene: &Path, object: &Path) -> Result<i32> {
    let (obj, full, stat) = prepare(scene, object, c.decode.up)?;
    let robots = c.decode.robots()?;
    let l = label_with(&obj, &full, &stat, &robots, &c.decode)?;
    write_labels(&c.out, &l)?;
    println!(
        "{} ({}): {} of {} candidates feasible -> {}",
        l.object,
        l.articulation,
        l.successes,
        l.candidates.len(),
        c.out.display()
    );
    print_counts(&l);
    Ok(0)
}

/// `DIR/<scene>/<object file stem>.labels.parquet` (or `.labels.json`).
pub fn labels_path(out: &Path, scene: &str, object_rel: &str, format: LabelFormat) -> PathBuf {
    let stem = Path::new(object_rel).file_stem().and_then(|s| s.to_str()).unwrap_or("object");
    out.join(scene).join(format!("{stem}.{}", format.extension()))
}

/// A labels file that reads completely counts as done.
pub fn is_done(p: &Path) -> bool {
    p.is_file() && read_summary(p).is_ok()
}

fn label_dataset(c: &Config, dataset: &Path, split: &str, shard: Shard) -> Result<i32> {
    let (m, root) = load_manifest(dataset)?;
    let work = split_objects(&m, split, dataset)?;
    let mine: Vec<_> =
        work.into_iter().enumerate().filter(|(i, _)| i % shard.count == shard.index).map(|(_, w)| w).collect();
    let robots = c.decode.robots()?;
    let bar = object_progress(mine.len());
    let mut scenes = SceneCache::default();
    let (mut done, mut skipped, mut failed) = (0, 0, Vec::new());
    for (s, o) in mine {
        let target = labels_path(&c.out, &s.name, o, c.format);
        bar.set_message(o.clone());
        if is_done(&target) {
            skipped += 1;
            bar.inc(1);
            continue;
        }
        let result = (|| -> Result<()> {
            let mesh = root.join(&s.mesh);
            let scene = scenes.get(&s.name, &mesh, c.decode.up)?;
            let obj = load_object(&root.join(o))?;
            let stat = scene.without_part(&obj).map_err(|e| e.in_file(&mesh))?;
            let l = label_with(&obj, scene, &stat, &robots, &c.decode)?;
            write_labels(&target, &l)
        })();
        match result {
            Ok(()) => done += 1,
            Err(e) => {
                bar.println(format!("error: {e}"));
                failed.push(json!({"object": o, "scene": s.name, "error": e.to_string()}));
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if !failed.is_empty() {
        let name = if shard == Shard::ALL {
            "failures.json".to_string()
        } else {
            format!("failures.shard{}of{}.json", shard.index + 1, shard.count)
        };
        write_json(&c.out.join(name), &failed)?;
    }
    println!("labeled {done}, already done {skipped}, failed {} -> {}", failed.len(), c.out.display());
    Ok(if failed.is_empty() { 0 } else { 1 })
}

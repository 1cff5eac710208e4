//! `mpao lift-eval`: the annotation round trip on a split — each object's view 0 rendered, its
//! true corners and handle projected into the image with pixel noise, lifted (`mpao lift`'s
//! code) and compared with the truth; per type and noise level the median errors. With
//! `--decode`, drawers are also decoded from the lifted annotation (full Θ) and the plan a
//! search finds (first feasible in the random scorer's order) is re-checked against the true
//! drawer, at the method's 0.01 m tolerances and with the path and goal within 0.05 m (the
//! paper's two figures). With `--detector`, the annotation is the learned detector's face under
//! the marker instead of the projected clicks (`mpao::detect`), and the table also counts the
//! objects whose face it missed and how its detections match the view's true parts.

use super::object_progress;
use mpao::Exit;
use mpao::args::{DecodeArgs, Floats};
use mpao::detect::{Detection, Detector, Matches, marked, matches, targets};
use mpao::feasibility::{CheckOptions, Checker, FirstFailure, RobotAtHeight};
use mpao::io::format;
use mpao::io::reports::{DrawerFigures, DrawerRecheck, LiftEvalFile, LiftEvalRow, LiftRecord, finite};
use mpao::lift::{lift, lift_error, round_trip};
use mpao::math::median;
use mpao::object::{ArticulatedObject, ArticulationType, Family, Group};
use mpao::pipeline::{Dataset, Decode, Item, SceneCache};
use mpao::render::View;
use mpao::robot::ik::IkWorkspace;
use mpao::scene::Scene;
use mpao::search::{RandomScorer, ScoreInput, Scorer, order};
use mpao::split::Splits;
use mpao::{Error, Result};
use rand::SeedableRng;
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    dataset: PathBuf,
    /// Split evaluated.
    #[arg(long, default_value = "test")]
    split: Splits,
    /// Image side (px) of the rendered view.
    #[arg(long, default_value_t = 960, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(32..=4096))]
    size: u32,
    /// Pixel noise levels (each coordinate moved by up to this much, uniform), comma-separated.
    #[arg(long, default_value = "1.5")]
    noise: Floats,
    /// Annotations from the learned detector instead of projected clicks: `onnx` (the shipped
    /// model) or `onnx:MODEL.onnx`; the face under the marker is lifted with the detected type.
    #[arg(long, conflicts_with_all = ["noise", "guess_type"])]
    detector: Option<String>,
    /// Seed of the pixel noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Also decode drawers from the lifted annotation and re-check against the truth (the
    /// decode flags below take effect with it only).
    #[arg(long = "decode")]
    decode_drawers: bool,
    /// Annotations without their type, as a person clicking on an image gives them: lift
    /// guesses it (and fits the face's plane in any orientation); the table counts wrong guesses.
    #[arg(long)]
    guess_type: bool,
    /// Write the results as JSON (`mpao.lift_eval`) here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The drawers' curve (valid plans vs noise, needs --decode) as a PNG.
    #[arg(long, requires = "decode_drawers")]
    plot: Option<PathBuf>,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        if self.noise.0.iter().any(|n| *n < 0.0) {
            return Err(Error::flag("--noise: pixel noise levels must be non-negative"));
        }
        if !self.decode_drawers && !self.decode.only_up_given() {
            return Err(Error::flag(
                "the decode flags (--decoder, --substeps, --grid-*, --collision-model, --robot, \
                 --obstacles, …) take effect with --decode only",
            ));
        }
        let decode = self.decode.config()?;
        if !decode.obstacles.is_full() {
            return Err(Error::flag("lift-eval re-checks against the full scene: leave --obstacles full"));
        }
        let detector = match self.detector.as_deref() {
            None => None,
            Some("onnx") => Some(None),
            Some(d) => match d.strip_prefix("onnx:") {
                Some(f) if !f.is_empty() => Some(Some(PathBuf::from(f))),
                _ => return Err(Error::flag(format!("--detector {d}: expected onnx or onnx:MODEL.onnx"))),
            },
        };
        Ok(Config {
            dataset: self.dataset,
            detector,
            split: self.split,
            size: self.size,
            noise: self.noise.0,
            seed: self.seed,
            guess_type: self.guess_type,
            up: decode.up,
            decode: self.decode_drawers.then_some(decode),
            out: self.out,
            plot: self.plot,
        })
    }
}

pub struct Config {
    pub dataset: PathBuf,
    /// Annotations from the detector (`Some(None)`: the shipped one) instead of noisy clicks.
    pub detector: Option<Option<PathBuf>>,
    pub split: Splits,
    pub size: u32,
    pub noise: Vec<f64>,
    pub seed: u64,
    /// Annotations without their type (lift guesses it).
    pub guess_type: bool,
    /// Up axis of the scene files.
    pub up: mpao::io::scene_mesh::Up,
    /// Decode drawers from their lifted annotation and re-check against the truth.
    pub decode: Option<Decode>,
    pub out: Option<PathBuf>,
    /// The drawers' curve (valid plans vs noise) as a PNG.
    pub plot: Option<PathBuf>,
}

#[derive(Default)]
struct Cell {
    corner: Vec<f64>,
    handle: Vec<f64>,
    normal: Vec<f64>,
    waypoint: Vec<f64>,
    failed: usize,
    /// No face detected under the marker (`--detector`; also counted in `failed`).
    missed: usize,
    /// The detector's matches with the true parts of the views (`--detector`).
    matches: Matches,
    /// Views where the marked detection was compared with the marked part, and it was right.
    marker_checked: usize,
    marker_hits: usize,
    /// Lifts whose guessed type is not the truth's (`--guess-type`).
    wrong_type: usize,
    decoded: usize,
    found: usize,
    valid: usize,
    valid_loose: usize,
}

/// Per noise level (its index) and table row.
type Cells = BTreeMap<(usize, Group), Cell>;

const DRAWERS: Group = Group::Family(Family::Prismatic);

pub fn run(c: &Config) -> Result<Exit> {
    let ds = Dataset::open(&c.dataset)?;
    let work = ds.objects(c.split)?;
    let robots = c.decode.as_ref().map(|d| d.robots()).transpose()?;
    let detector = c.detector.as_ref().map(|m| mpao::io::scorer::load_detector(m.as_deref())).transpose()?;
    let mut cells = Cells::new();
    let mut objects = Vec::new();
    let mut scenes = SceneCache::new(c.up);
    let bar = object_progress(work.len());
    for &item in &work {
        bar.set_message(item.object.to_string());
        if let Err(e) = round_trips(
            c,
            &ds,
            &mut scenes,
            item,
            Tools { robots: robots.as_deref(), detector: detector.as_ref() },
            &mut cells,
            &mut objects,
        ) {
            bar.println(format!("error: {}: {e}", item.object));
            objects.push(LiftRecord {
                object: item.object.to_string(),
                failed: Some(e.to_string()),
                ..Default::default()
            });
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let table = print_table(c, &cells);
    if let Some(png) = &c.plot {
        plot(c, &cells, png)?;
        println!("-> {}", png.display());
    }
    if let Some(out) = &c.out {
        format::write(out, &LiftEvalFile { size: c.size, seed: c.seed, table, objects })?;
        println!("-> {}", out.display());
    }
    Ok(Exit::Ok)
}

/// What the round trips use beyond the dataset: the robots (`--decode`) and the detector.
#[derive(Clone, Copy)]
struct Tools<'a> {
    robots: Option<&'a [RobotAtHeight]>,
    detector: Option<&'a Detector>,
}

/// One object's round trips at every noise level, counted into `cells`, one record each.
fn round_trips(
    c: &Config,
    ds: &Dataset,
    scenes: &mut SceneCache,
    item: Item,
    tools: Tools,
    cells: &mut Cells,
    objects: &mut Vec<LiftRecord>,
) -> Result<()> {
    let Tools { robots, detector } = tools;
    let (truth, scene, stat) = scenes.prepare(ds, item)?;
    let (_, view) = mpao::render::render_view(scene, &truth, 0, 0, c.size);
    for (k, &noise) in levels(c).iter().enumerate() {
        let rows = Group::of(truth.articulation.family());
        let mut rec = LiftRecord { object: truth.id.clone(), ..Default::default() };
        let r = if let Some(det) = detector {
            let all = det.detect(&view, mpao::detect::CENTRE_THRESHOLD)?;
            let found = marked(&all).cloned();
            let in_scene: Vec<ArticulatedObject> = item
                .scene
                .objects
                .iter()
                .map(|o| ds.load_object(Item { scene: item.scene, object: o }))
                .collect::<Result<_>>()?;
            let m = matches(&all, &targets(&view.camera, &view.depth, &in_scene, &truth.id));
            for key in rows {
                let x = &mut cells.entry((k, key)).or_default();
                x.matches.parts += m.parts;
                x.matches.found += m.found;
                x.matches.detections += m.detections;
                x.matches.on_part += m.on_part;
                if let Some(right) = m.marker_right {
                    x.marker_checked += 1;
                    x.marker_hits += right as usize;
                }
            }
            rec.detection = Some(found.clone());
            rec.matches = Some(m);
            match found {
                Some(d) => lift_detected(&view, &d, &truth),
                None => {
                    for key in rows {
                        cells.entry((k, key)).or_default().missed += 1;
                    }
                    Err(Error::unsolved(format!("{}: no face detected", truth.id)))
                }
            }
        } else {
            rec.noise_px = Some(noise);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(c.seed ^ mpao::search::fnv1a(&truth.id) ^ k as u64);
            round_trip(&view.camera, &view.depth, &truth, noise, !c.guess_type, &mut rng)
        };
        for key in rows {
            let cell = cells.entry((k, key)).or_default();
            match &r {
                Ok((lifted, _, e)) => {
                    cell.wrong_type += (lifted.articulation != truth.articulation) as usize;
                    cell.corner.push(e.corner);
                    cell.handle.push(e.handle);
                    cell.normal.push(e.normal);
                    cell.waypoint.push(e.waypoint);
                }
                Err(_) => cell.failed += 1,
            }
        }
        match &r {
            Ok((lifted, rep, e)) => {
                rec.error = Some(*e);
                rec.articulation = Some(lifted.articulation);
                rec.report = Some(rep.clone());
            }
            Err(e) => rec.failed = Some(e.to_string()),
        }
        if let (Some(d), Some(robots), Ok((lifted, _, _))) = (&c.decode, robots, &r)
            && truth.articulation == ArticulationType::Prismatic
        {
            let v = decode_and_recheck(d, robots, scene, &stat, lifted, &truth)?;
            rec.decode = Some(DrawerRecheck { found: v.0, valid: v.1, valid_5cm: v.2, recheck: v.3.to_string() });
            for key in rows {
                let cell = cells.entry((k, key)).or_default();
                cell.decoded += 1;
                cell.found += v.0 as usize;
                cell.valid += v.1 as usize;
                cell.valid_loose += v.2 as usize;
            }
        }
        objects.push(rec);
    }
    Ok(())
}

/// The levels of the table: the noise levels, or one (NaN) for the detector.
fn levels(c: &Config) -> Vec<f64> {
    if c.detector.is_some() { vec![f64::NAN] } else { c.noise.clone() }
}

/// A detection lifted with the view's depth and compared with the truth (range and thickness,
/// which no image shows, the truth's); a refused lift is an error.
fn lift_detected(
    view: &View,
    d: &Detection,
    truth: &ArticulatedObject,
) -> Result<(ArticulatedObject, mpao::lift::LiftReport, mpao::lift::LiftError)> {
    let a = d.annotation(&truth.id, &truth.scene);
    let (mut obj, report) = lift(&view.camera, &view.depth, &a)?;
    if let Some(r) = report.refused {
        return Err(Error::refused(format!("{}: lift refused: {r}", truth.id)));
    }
    obj.range = truth.range;
    obj.thickness = truth.thickness;
    let e = lift_error(&obj, truth);
    Ok((obj, report, e))
}

/// Prints the table per noise level and type; returns its rows.
fn print_table(c: &Config, cells: &Cells) -> Vec<LiftEvalRow> {
    let med = |v: &[f64]| median(v).unwrap_or(f64::NAN);
    let max = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::max);
    println!(
        "round trip at {} px, view 0 (1 px ≈ {:.1} mm at 1.5 m){}:",
        c.size,
        1.5 * 2.0 * 40f64.to_radians().tan() / c.size as f64 * 1e3,
        if c.detector.is_some() { ", annotations from the detector (face under the marker)" } else { "" }
    );
    println!("errors: median / max over the lifts that did not fail");
    println!(
        "{:>6} {:<15} {:>4} {:>6} {:>6} {:>16} {:>16} {:>16} {:>14}",
        "noise",
        "type",
        "n",
        "failed",
        if c.detector.is_some() { "missed" } else { "w.type" },
        "corner mm",
        "handle mm",
        "waypoint mm",
        "normal °"
    );
    let mut table = Vec::new();
    for (k, &noise) in levels(c).iter().enumerate() {
        for fam in Group::ALL {
            let Some(x) = cells.get(&(k, fam)) else { continue };
            let pair = |v: &[f64], scale: f64| format!("{:.1} / {:.1}", med(v) * scale, max(v) * scale);
            println!(
                "{:>6} {:<15} {:>4} {:>6} {:>6} {:>16} {:>16} {:>16} {:>14}",
                if c.detector.is_some() { "det".into() } else { format!("{noise:.1}") },
                fam.name(),
                x.corner.len() + x.failed,
                x.failed,
                if c.detector.is_some() {
                    x.missed.to_string()
                } else if c.guess_type {
                    x.wrong_type.to_string()
                } else {
                    "-".into()
                },
                pair(&x.corner, 1e3),
                pair(&x.handle, 1e3),
                pair(&x.waypoint, 1e3),
                pair(&x.normal, 180.0 / std::f64::consts::PI),
            );
            let mut row = LiftEvalRow {
                family: fam,
                objects: x.corner.len() + x.failed,
                failed: x.failed,
                median_corner_m: finite(med(&x.corner)),
                median_handle_m: finite(med(&x.handle)),
                median_waypoint_m: finite(med(&x.waypoint)),
                median_normal_deg: finite(med(&x.normal).to_degrees()),
                max_corner_m: finite(max(&x.corner)),
                max_handle_m: finite(max(&x.handle)),
                max_waypoint_m: finite(max(&x.waypoint)),
                max_normal_deg: finite(max(&x.normal).to_degrees()),
                noise_px: None,
                source: None,
                missed: None,
                wrong_type: None,
                parts_in_view: None,
                parts_found: None,
                detections: None,
                detections_on_a_part: None,
                marker_checked: None,
                marker_right: None,
                drawers: None,
            };
            if c.detector.is_some() {
                let m = &x.matches;
                println!(
                    "{:>6} {:<15} parts in view 0 found {}/{} ({:.0} %), detections on a part {}/{} ({:.0} %), marker on the right face {}/{}, wrong type {}",
                    "",
                    "",
                    m.found,
                    m.parts,
                    100.0 * m.found as f64 / m.parts.max(1) as f64,
                    m.on_part,
                    m.detections,
                    100.0 * m.on_part as f64 / m.detections.max(1) as f64,
                    x.marker_hits,
                    x.marker_checked,
                    x.wrong_type
                );
                row.source = Some("detector".into());
                row.missed = Some(x.missed);
                row.wrong_type = Some(x.wrong_type);
                row.parts_in_view = Some(m.parts);
                row.parts_found = Some(m.found);
                row.detections = Some(m.detections);
                row.detections_on_a_part = Some(m.on_part);
                row.marker_checked = Some(x.marker_checked);
                row.marker_right = Some(x.marker_hits);
            } else {
                row.noise_px = Some(noise);
            }
            if c.guess_type {
                row.wrong_type = Some(x.wrong_type);
            }
            if x.decoded > 0 {
                println!(
                    "{:>6} {:<15} drawers decoded from the lift: plan found {}/{}, valid on the true drawer within 0.01 m {} ({:.0} %), within 0.05 m {} ({:.0} %)",
                    "",
                    "",
                    x.found,
                    x.decoded,
                    x.valid,
                    100.0 * x.valid as f64 / x.decoded as f64,
                    x.valid_loose,
                    100.0 * x.valid_loose as f64 / x.decoded as f64
                );
                row.drawers = Some(DrawerFigures {
                    decoded: x.decoded,
                    found: x.found,
                    valid: x.valid,
                    valid_5cm: x.valid_loose,
                });
            }
            table.push(row);
        }
    }
    table
}

/// The drawers' valid plans against the noise, as a PNG.
fn plot(c: &Config, cells: &Cells, png: &std::path::Path) -> Result<()> {
    if c.detector.is_some() {
        return Err(Error::flag("--plot draws the drawers against the noise: leave out --detector"));
    }
    let line = |pick: fn(&Cell) -> usize| -> Vec<(f64, f64)> {
        c.noise
            .iter()
            .enumerate()
            .filter_map(|(k, &n)| {
                cells.get(&(k, DRAWERS)).filter(|x| x.decoded > 0).map(|x| (n, pick(x) as f64 / x.decoded as f64))
            })
            .collect()
    };
    let lines = [
        ("plan valid within 0.01 m (the method's tolerances)", line(|x| x.valid)),
        ("within 0.05 m (path and goal)", line(|x| x.valid_loose)),
    ];
    if lines[0].1.is_empty() {
        return Err(Error::flag("--plot needs --decode and drawers in the split"));
    }
    let bytes = mpao::io::plot::fraction_lines_png(
        &format!(
            "Drawers decoded from lifted annotations ({} px view, {} drawers)",
            c.size,
            cells.get(&(0, DRAWERS)).map_or(0, |x| x.decoded)
        ),
        "annotation noise (px, each coordinate)",
        "fraction of drawers with a valid plan",
        &lines,
        900,
        560,
    )?;
    mpao::io::write_atomic(png, &bytes)
}

/// Full Θ decoded with the lifted drawer (base grid anchored on it, the scene without the true
/// part as obstacles); the first feasible candidate in the random scorer's order is the plan
/// found; its trajectory re-checked against the true drawer at 0.01 m and, path and goal, at
/// 0.05 m.
fn decode_and_recheck(
    d: &Decode,
    robots: &[RobotAtHeight],
    scene: &Scene,
    stat: &Scene,
    lifted: &ArticulatedObject,
    truth: &ArticulatedObject,
) -> Result<(bool, bool, bool, &'static str)> {
    let checker = Checker::new(lifted, stat, robots, &d.arms, &d.grid, d.opts.clone())?;
    let outcomes = mpao::labels::label_all(&checker);
    let input =
        ScoreInput { obj: lifted, scene, grid: &d.grid, arm_configs: &d.arms, labels: None, view: Default::default() };
    let scores = RandomScorer { seed: 0 }.score(&input)?;
    let Some(&i) = order(&scores).iter().find(|&&i| outcomes[i].success) else {
        return Ok((false, false, false, "no plan"));
    };
    let cand = d.grid.unpack(d.arms.len(), i);
    let base = d.grid.base_pose(lifted, cand.row, cand.col);
    let mut ws = IkWorkspace::new(robots[0].robot.kin.dof());
    let (_, solved) = checker.decode_at(cand.height, &base, &d.arms[cand.arm], &mut ws, &mut FirstFailure);
    let strict = Checker::new(truth, stat, robots, &d.arms, &d.grid, d.opts.clone())?;
    let strict_out = strict.check_trajectory(cand.height, &base, &solved.q, &mut FirstFailure);
    let ok = strict_out.success;
    let loose_opts = CheckOptions { path_translation: 0.05, goal_translation: 0.05, ..d.opts.clone() };
    let loose = Checker::new(truth, stat, robots, &d.arms, &d.grid, loose_opts)?;
    let ok_loose = loose.check_trajectory(cand.height, &base, &solved.q, &mut FirstFailure).success;
    if ok && !ok_loose {
        return Err(Error::internal("a plan valid at 0.01 m failed at 0.05 m (the loose check must be looser)"));
    }
    Ok((true, ok, ok_loose, strict_out.reason_name()))
}

//! Label runs as the CLI drives them: one object, or a dataset split with a progress bar,
//! resumable (finished objects are skipped; files are written atomically so a partial one never
//! counts), shardable, recording bad objects and going on.

use indicatif::{ProgressBar, ProgressStyle};
use mpao::candidates::{ARM_CONFIGS_FORMAT, ArmConfigs, GridSpec};
use mpao::feasibility::{CheckOptions, Checker, RobotAtHeight, panda_robots};
use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::io::write_atomic;
use mpao::labels::{LabelFile, label_all, label_file};
use mpao::math::matrix_row_major;
use mpao::object::ArticulatedObject;
use mpao::scene::Scene;
use mpao::{Error, Result};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub fn arm_configs(path: Option<&Path>) -> Result<Vec<Vec<f64>>> {
    let a = match path {
        None => ArmConfigs::embedded(),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
            let a: ArmConfigs = serde_json::from_str(&text).map_err(|e| Error::invalid(p, "json", e.to_string()))?;
            if a.format != ARM_CONFIGS_FORMAT {
                return Err(Error::invalid(p, "format", format!("expected \"{ARM_CONFIGS_FORMAT}\"")));
            }
            if a.configs.is_empty() || a.configs.iter().any(|c| c.len() != 7 || c.iter().any(|v| !v.is_finite())) {
                return Err(Error::invalid(p, "configs", "expected a non-empty list of 7 finite joint values each"));
            }
            a
        }
    };
    Ok(a.configs)
}

/// The object, its full scene and the static scene without the part.
pub fn prepare(scene_path: &Path, object_path: &Path, up: Up) -> Result<(ArticulatedObject, Scene, Scene)> {
    let obj = load_object(object_path)?;
    let (scene, _) = load_scene(scene_path, up)?;
    let stat = scene.without_part(&obj).map_err(|e| Error::invalid(scene_path, "mesh", e))?;
    Ok((obj, scene, stat))
}

fn label_with(
    obj: &ArticulatedObject,
    stat: &Scene,
    robots: &[RobotAtHeight],
    arms: &[Vec<f64>],
    grid: &GridSpec,
    opts: &CheckOptions,
) -> LabelFile {
    let checker = Checker::new(obj, stat, robots, arms, grid, opts.clone());
    let t = Instant::now();
    let outcomes = label_all(&checker);
    label_file(&checker, outcomes, t.elapsed().as_secs_f64())
}

fn write_json(path: &Path, v: &impl serde::Serialize) -> Result<()> {
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    write_atomic(path, (serde_json::to_string(v).expect("json") + "\n").as_bytes())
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

pub fn label_one(
    scene: &Path,
    object: &Path,
    out: &Path,
    up: Up,
    arms: &[Vec<f64>],
    opts: &CheckOptions,
    grid: &GridSpec,
) -> Result<i32> {
    let (obj, _, stat) = prepare(scene, object, up)?;
    let robots = panda_robots(grid)?;
    let l = label_with(&obj, &stat, &robots, arms, grid, opts);
    write_json(out, &l)?;
    println!(
        "{} ({}): {} of {} candidates feasible -> {}",
        l.object,
        l.articulation,
        l.successes,
        l.candidates.len(),
        out.display()
    );
    print_counts(&l);
    Ok(0)
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || Error::usage(format!("--shard {s}: expected i/n with 1 <= i <= n"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if i == 0 || i > n {
        return Err(bad());
    }
    Ok((i - 1, n))
}

/// The progress bar of batch runs over objects.
fn object_progress(n: usize) -> ProgressBar {
    let bar = ProgressBar::new(n as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} objects {elapsed_precise} eta {eta} {msg}").expect("style"),
    );
    bar
}

/// `DIR/<scene>/<object id>.labels.json`.
pub fn labels_path(out: &Path, scene: &str, object_rel: &str) -> PathBuf {
    let stem = Path::new(object_rel).file_stem().and_then(|s| s.to_str()).unwrap_or("object");
    out.join(scene).join(format!("{stem}.labels.json"))
}

/// A labels file that parses completely counts as done.
fn is_done(p: &Path) -> bool {
    std::fs::read_to_string(p).ok().and_then(|t| serde_json::from_str::<LabelFile>(&t).ok()).is_some()
}

#[allow(clippy::too_many_arguments)]
pub fn label_dataset(
    dataset: &Path,
    split: &str,
    shard: Option<&str>,
    out: &Path,
    up: Up,
    arms: &[Vec<f64>],
    opts: &CheckOptions,
    grid: &GridSpec,
) -> Result<i32> {
    let (m, root) = load_manifest(dataset)?;
    let (k, n) = match shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    let mut work = Vec::new();
    for s in m.split(split) {
        for o in &s.objects {
            work.push((s, o));
        }
    }
    if work.is_empty() {
        return Err(Error::usage(format!("split '{split}' of {} has no objects", dataset.display())));
    }
    let mine: Vec<_> = work.into_iter().enumerate().filter(|(i, _)| i % n == k).map(|(_, w)| w).collect();
    let robots = panda_robots(grid)?;
    let bar = object_progress(mine.len());
    let mut loaded: Option<(String, Scene)> = None;
    let (mut done, mut skipped, mut failed) = (0, 0, Vec::new());
    for (s, o) in mine {
        let target = labels_path(out, &s.name, o);
        bar.set_message(o.clone());
        if is_done(&target) {
            skipped += 1;
            bar.inc(1);
            continue;
        }
        let result = (|| -> Result<()> {
            if loaded.as_ref().is_none_or(|(n, _)| n != &s.name) {
                let (scene, _) = load_scene(&root.join(&s.mesh), up)?;
                loaded = Some((s.name.clone(), scene));
            }
            let scene = &loaded.as_ref().expect("loaded").1;
            let obj = load_object(&root.join(o))?;
            let stat = scene.without_part(&obj).map_err(|e| Error::invalid(root.join(&s.mesh), "mesh", e))?;
            let l = label_with(&obj, &stat, &robots, arms, grid, opts);
            write_json(&target, &l)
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
        let name = match shard {
            Some(_) => format!("failures.shard{}of{}.json", k + 1, n),
            None => "failures.json".into(),
        };
        write_json(&out.join(name), &failed)?;
    }
    println!("labeled {done}, already done {skipped}, failed {} -> {}", failed.len(), out.display());
    Ok(if failed.is_empty() { 0 } else { 1 })
}

#[allow(clippy::too_many_arguments)]
pub fn plan(
    scene: &Path,
    object: &Path,
    candidate: usize,
    out: &Path,
    up: Up,
    arms: &[Vec<f64>],
    opts: &CheckOptions,
    grid: &GridSpec,
) -> Result<i32> {
    let (obj, _, stat) = prepare(scene, object, up)?;
    let robots = panda_robots(grid)?;
    let checker = Checker::new(&obj, &stat, &robots, arms, grid, opts.clone());
    if candidate >= checker.count() {
        return Err(Error::usage(format!(
            "--candidate {candidate}: there are {} candidates (0..{})",
            checker.count(),
            checker.count() - 1
        )));
    }
    let p = checker.decode_full(candidate);
    let v = json!({
        "format": "mpao.plan", "version": 1,
        "object": obj.id,
        "candidate": p.candidate,
        "base_pose": matrix_row_major(&p.base),
        "column_height": grid.heights[p.candidate.height],
        "theta0": arms[p.candidate.arm],
        "success": p.outcome.success,
        "outcome": p.outcome,
        "waypoints": checker.waypoints.iter().map(matrix_row_major).collect::<Vec<_>>(),
        "waypoint_q": p.waypoint_q,
        "steps": p.steps,
    });
    write_json(out, &v)?;
    let reason = p.outcome.failure.as_ref().map(|f| f.reason()).unwrap_or("success");
    println!("candidate {candidate} {:?}: {reason}; {} states -> {}", p.candidate, p.steps.len(), out.display());
    Ok(0)
}

fn label_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir) else { return out };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(label_files(&p));
        } else if p.to_string_lossy().ends_with(".labels.json") {
            out.push(p);
        }
    }
    out.sort();
    out
}

pub fn stats(dir: &Path, as_json: bool) -> Result<i32> {
    let files = label_files(dir);
    if files.is_empty() {
        return Err(Error::usage(format!("no *.labels.json under {}", dir.display())));
    }
    // family -> (objects, objects with a success, candidates, successes, reason counts)
    let mut by: BTreeMap<String, (usize, usize, usize, usize, BTreeMap<String, usize>)> = BTreeMap::new();
    for f in &files {
        let text = std::fs::read_to_string(f).map_err(|e| Error::io(f, e))?;
        let l: LabelFile = serde_json::from_str(&text).map_err(|e| Error::invalid(f, "json", e.to_string()))?;
        let e = by.entry(l.family.clone()).or_default();
        e.0 += 1;
        e.1 += (l.successes > 0) as usize;
        e.2 += l.candidates.len();
        e.3 += l.successes;
        for (k, v) in &l.counts {
            *e.4.entry(k.clone()).or_default() += v;
        }
    }
    if as_json {
        let v: serde_json::Value = by
            .iter()
            .map(|(k, (o, os, c, s, r))| (k.clone(), json!({"objects": o, "objects_with_a_feasible_candidate": os, "candidates": c, "successes": s, "success_rate": *s as f64 / *c as f64, "reasons": r})))
            .collect::<serde_json::Map<_, _>>()
            .into();
        println!("{}", serde_json::to_string_pretty(&v).expect("json"));
        return Ok(0);
    }
    println!(
        "{:<16} {:>7} {:>14} {:>10} {:>9}   failure reasons (share of candidates)",
        "type", "objects", "any feasible", "candidates", "success"
    );
    for (k, (o, os, c, s, r)) in &by {
        let reasons: Vec<String> = r
            .iter()
            .filter(|(n, v)| *n != "success" && **v > 0)
            .map(|(n, v)| format!("{n} {:.1}%", 100.0 * *v as f64 / *c as f64))
            .collect();
        println!(
            "{:<16} {:>7} {:>13.1}% {:>10} {:>8.2}%   {}",
            k,
            o,
            100.0 * *os as f64 / *o as f64,
            c,
            100.0 * *s as f64 / *c as f64,
            reasons.join(", ")
        );
    }
    Ok(0)
}

pub fn merge(dir: &Path, dataset: &Path, split: &str) -> Result<i32> {
    let (m, _) = load_manifest(dataset)?;
    let mut present = Vec::new();
    let mut missing = Vec::new();
    for s in m.split(split) {
        for o in &s.objects {
            let p = labels_path(dir, &s.name, o);
            if is_done(&p) {
                present.push(json!({"scene": s.name, "object": o, "labels": p.strip_prefix(dir).unwrap_or(&p).display().to_string()}));
            } else {
                missing.push(o.clone());
            }
        }
    }
    write_json(
        &dir.join("index.json"),
        &json!({"format": "mpao.labels_index", "version": 1, "split": split, "objects": present, "missing": missing}),
    )?;
    println!("{} objects labeled, {} missing -> {}", present.len(), missing.len(), dir.join("index.json").display());
    for o in &missing {
        println!("  missing: {o}");
    }
    Ok(if missing.is_empty() { 0 } else { 1 })
}

pub fn choose_arm_configs(
    dataset: &Path,
    split: &str,
    seed: u64,
    samples: usize,
    keep: usize,
    out: &Path,
) -> Result<i32> {
    use rand::SeedableRng;
    if keep == 0 || keep > samples {
        return Err(Error::usage("--keep must be between 1 and --samples"));
    }
    let (m, root) = load_manifest(dataset)?;
    let grid = GridSpec::default();
    let robots = panda_robots(&grid)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let cands: Vec<Vec<f64>> =
        (0..samples).map(|_| mpao::robot::ik::random_configuration(&robots[0].robot.kin, &mut rng)).collect();
    let mut wins = vec![0usize; samples];
    let entries: Vec<_> = m.split(split).collect();
    let total: usize = entries.iter().map(|s| s.objects.len()).sum();
    let bar = object_progress(total);
    for s in entries {
        let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z)?;
        for o in &s.objects {
            let obj = load_object(&root.join(o))?;
            let stat = scene.without_part(&obj).map_err(|e| Error::invalid(root.join(&s.mesh), "mesh", e))?;
            let l = label_with(&obj, &stat, &robots, &cands, &grid, &CheckOptions::default());
            for c in &l.candidates {
                wins[c.index.arm] += c.outcome.success as usize;
            }
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let mut order: Vec<usize> = (0..samples).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(wins[i]), i));
    let kept: Vec<Vec<f64>> = order[..keep].iter().map(|&i| cands[i].clone()).collect();
    let a = ArmConfigs {
        format: ARM_CONFIGS_FORMAT.into(),
        version: 1,
        provenance: format!(
            "mpao arm-configs --dataset {} --split {split} --seed {seed} --samples {samples} --keep {keep}; successes of the kept: {:?}",
            dataset.display(),
            order[..keep].iter().map(|&i| wins[i]).collect::<Vec<_>>()
        ),
        configs: kept,
    };
    let text = serde_json::to_string_pretty(&a).expect("json") + "\n";
    if let Some(d) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    write_atomic(out, text.as_bytes())?;
    println!("successes per sampled configuration: {wins:?}");
    println!("kept {keep} -> {}", out.display());
    Ok(0)
}

/// One object's inspection data: labels, checks and chosen plans, ready to record.
struct Inspected<'a> {
    obj: ArticulatedObject,
    scene: &'a Scene,
    art: mpao::object::articulation::Articulation,
    checks: Vec<mpao::quality::Check>,
    labels: Vec<mpao::feasibility::Outcome>,
    plans: Vec<mpao::feasibility::Plan>,
}

/// Labels an object and decodes the candidates `pick` chooses from the labels.
fn inspect_object<'a>(
    obj: ArticulatedObject,
    scene: &'a Scene,
    robots: &[RobotAtHeight],
    arms: &[Vec<f64>],
    grid: &GridSpec,
    opts: &CheckOptions,
    pick: &dyn Fn(&[mpao::feasibility::Outcome]) -> Vec<usize>,
) -> Result<Inspected<'a>> {
    let stat = scene.without_part(&obj).map_err(|e| Error::usage(format!("{}: {e}", obj.id)))?;
    let checks = mpao::quality::check_object(&obj, scene, &stat);
    let checker = Checker::new(&obj, &stat, robots, arms, grid, opts.clone());
    let labels = label_all(&checker);
    let plans = pick(&labels).into_iter().map(|i| checker.decode_full(i)).collect();
    let art = checker.art.clone();
    drop(checker);
    Ok(Inspected { obj, scene, art, checks, labels, plans })
}

/// The first feasible candidate, else the failure that got furthest.
fn best_candidate(labels: &[mpao::feasibility::Outcome]) -> usize {
    labels.iter().position(|o| o.success).unwrap_or_else(|| nearest_failures(labels, 1)[0])
}

/// Failed candidates that got furthest (largest part of the trajectory done), best first.
fn nearest_failures(labels: &[mpao::feasibility::Outcome], n: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..labels.len()).filter(|&i| !labels[i].success).collect();
    idx.sort_by(|&a, &b| labels[b].progress.total_cmp(&labels[a].progress).then(a.cmp(&b)));
    idx.truncate(n);
    idx
}

#[allow(clippy::too_many_arguments)]
fn log_inspected(
    rec: &rerun::RecordingStream,
    prefix: &str,
    title: &str,
    x: &Inspected,
    plan: usize,
    robots: &[RobotAtHeight],
    grid: &GridSpec,
    arms: usize,
    tiles: Option<(usize, usize)>,
) -> Result<()> {
    let p = &x.plans[plan];
    let ins = mpao::record::Inspection {
        title: title.to_string(),
        scene: &x.scene.mesh,
        obj: &x.obj,
        art: &x.art,
        checks: &x.checks,
        grid,
        arms,
        labels: &x.labels,
        plan: Some((p, &robots[p.candidate.height].robot)),
        tiles,
    };
    mpao::record::log_inspection(rec, prefix, &ins).map_err(|e| Error::usage(format!("recording: {e}")))
}

/// Writes a recording atomically: log into a temporary file, drop the stream (which writes the
/// footer), then rename.
fn write_recording(
    out: &Path,
    id: &str,
    root: rerun::blueprint::ContainerLike,
    body: &dyn Fn(&rerun::RecordingStream) -> Result<()>,
) -> Result<u64> {
    if let Some(d) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    let name = out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = out.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    {
        let rec =
            mpao::record::open("mpao", id, root, &tmp).map_err(|e| Error::usage(format!("{}: {e}", tmp.display())))?;
        let r = body(&rec);
        rec.flush_blocking().map_err(|e| Error::usage(format!("{}: {e}", tmp.display())))?;
        drop(rec);
        if let Err(e) = r {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    }
    std::fs::rename(&tmp, out).map_err(|e| Error::io(out, e))?;
    Ok(std::fs::metadata(out).map(|m| m.len()).unwrap_or(0))
}

#[allow(clippy::too_many_arguments)]
pub fn inspect(
    scene: &Path,
    object: &Path,
    candidate: Option<usize>,
    tiles: Option<(usize, usize)>,
    out: &Path,
    up: Up,
    arms: &[Vec<f64>],
    opts: &CheckOptions,
    grid: &GridSpec,
) -> Result<i32> {
    let t = Instant::now();
    if let Some((h, a)) = tiles
        && (h >= grid.heights.len() || a >= arms.len())
    {
        return Err(Error::usage(format!(
            "--tiles {h},{a}: height index 0..{} and arm configuration 0..{}",
            grid.heights.len() - 1,
            arms.len() - 1
        )));
    }
    let obj = load_object(object)?;
    let (sc, _) = load_scene(scene, up)?;
    if let Some(c) = candidate
        && c >= grid.count(arms.len())
    {
        return Err(Error::usage(format!("--candidate {c}: there are {} candidates", grid.count(arms.len()))));
    }
    let robots = panda_robots(grid)?;
    let x =
        inspect_object(obj, &sc, &robots, arms, grid, opts, &|l| vec![candidate.unwrap_or_else(|| best_candidate(l))])?;
    let root = mpao::record::layout("", &x.obj.id).into();
    let size = write_recording(out, &x.obj.id, root, &|rec| {
        log_inspected(rec, "", &x.obj.id, &x, 0, &robots, grid, arms.len(), tiles)
    })?;
    let p = &x.plans[0];
    println!(
        "{}: candidate {} {} ({} steps, {} of {} candidates feasible) -> {} ({:.1} MiB, {:.1} s)",
        x.obj.id,
        p.candidate.index,
        p.outcome.failure.as_ref().map(|f| f.reason()).unwrap_or("success"),
        p.steps.len(),
        x.labels.iter().filter(|o| o.success).count(),
        x.labels.len(),
        out.display(),
        size as f64 / (1 << 20) as f64,
        t.elapsed().as_secs_f64()
    );
    println!("open it with: rerun {}", out.display());
    Ok(0)
}

/// The demo: one object of each articulation type from the embedded dataset (the first with a
/// feasible candidate, else the first, shown failing), one recording with a tab per type. The
/// embedded dataset is regenerated in memory (it equals `assets/dataset`, see the tests), so the
/// demo needs no files.
pub fn demo(out: &Path) -> Result<i32> {
    let t = Instant::now();
    let grid = GridSpec::default();
    let robots = panda_robots(&grid)?;
    let arms = arm_configs(None)?;
    let opts = CheckOptions::default();
    let generated: Vec<_> = (0..mpao::generate::DEFAULT_SCENES)
        .map(|i| mpao::generate::generate_scene(mpao::generate::DEFAULT_SEED, i))
        .collect();
    // One collision structure per scene, shared by its objects.
    let scenes: Vec<(Scene, &[ArticulatedObject])> = generated
        .iter()
        .map(|g| Ok((Scene::new(g.mesh.clone()).map_err(Error::usage)?, g.objects.as_slice())))
        .collect::<Result<_>>()?;
    let mut shown: Vec<(String, Inspected)> = Vec::new();
    for family in ["vertical_hinge", "prismatic", "down_hinge", "up_hinge"] {
        let mut first: Option<Inspected> = None;
        let mut chosen = None;
        'scan: for (sc, objects) in &scenes {
            for obj in objects.iter().filter(|o| o.articulation.family() == family) {
                let x = inspect_object(obj.clone(), sc, &robots, &arms, &grid, &opts, &|l| vec![best_candidate(l)])?;
                if x.plans[0].outcome.success {
                    chosen = Some(x);
                    break 'scan;
                }
                if first.is_none() {
                    first = Some(x);
                }
            }
        }
        if let Some(x) = chosen.or(first) {
            shown.push((family.to_string(), x));
        }
    }
    let tabs: Vec<rerun::blueprint::ContainerLike> = shown
        .iter()
        .map(|(f, x)| mpao::record::layout(&format!("{f}/"), &x.obj.id).with_name(f.clone()).into())
        .collect();
    let root_c = rerun::blueprint::Tabs::new(tabs).into();
    let size = write_recording(out, "mpao-demo", root_c, &|rec| {
        for (f, x) in &shown {
            log_inspected(
                rec,
                &format!("{f}/"),
                &format!("{f}: {}", x.obj.id),
                x,
                0,
                &robots,
                &grid,
                arms.len(),
                None,
            )?;
        }
        Ok(())
    })?;
    println!("{:<16} {:<34} {:>9} {:<18} {:>6}", "type", "object", "candidate", "result", "steps");
    for (f, x) in &shown {
        let p = &x.plans[0];
        println!(
            "{:<16} {:<34} {:>9} {:<18} {:>6}",
            f,
            x.obj.id,
            p.candidate.index,
            p.outcome.failure.as_ref().map(|f| f.reason()).unwrap_or("success"),
            p.steps.len()
        );
    }
    println!(
        "wrote {} ({:.1} MiB) in {:.1} s; open it with: rerun {}",
        out.display(),
        size as f64 / (1 << 20) as f64,
        t.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(0)
}

/// Failure cases of a dataset split for review: per object a recording of up to 3 failed
/// candidates nearest to success (or, with no feasible candidate at all, of its best attempts),
/// and an index in Markdown and JSON.
#[allow(clippy::too_many_arguments)]
pub fn failures(
    dataset: &Path,
    split: &str,
    out: &Path,
    up: Up,
    arms: &[Vec<f64>],
    opts: &CheckOptions,
    grid: &GridSpec,
) -> Result<i32> {
    let (m, root) = load_manifest(dataset)?;
    let robots = panda_robots(grid)?;
    let work: Vec<_> = m.split(split).flat_map(|s| s.objects.iter().map(move |o| (s, o))).collect();
    if work.is_empty() {
        return Err(Error::usage(format!("split '{split}' of {} has no objects", dataset.display())));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let bar = object_progress(work.len());
    let mut index: Vec<serde_json::Value> = Vec::new();
    let mut errors = Vec::new();
    let mut loaded: Option<(String, Scene)> = None;
    for (s, o) in work {
        let stem = Path::new(o).file_stem().and_then(|x| x.to_str()).unwrap_or("object").to_string();
        let file = out.join(format!("{stem}.rrd"));
        let meta = out.join(format!(".{stem}.json"));
        bar.set_message(stem.clone());
        if file.is_file()
            && let Some(v) =
                std::fs::read_to_string(&meta).ok().and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        {
            index.push(v);
            bar.inc(1);
            continue;
        }
        let r = (|| -> Result<serde_json::Value> {
            if loaded.as_ref().is_none_or(|(n, _)| n != &s.name) {
                loaded = Some((s.name.clone(), load_scene(&root.join(&s.mesh), up)?.0));
            }
            let sc = &loaded.as_ref().expect("loaded").1;
            let obj = load_object(&root.join(o))?;
            let x = inspect_object(obj, sc, &robots, arms, grid, opts, &|l| nearest_failures(l, 3))?;
            let feasible = x.labels.iter().filter(|l| l.success).count();
            let tabs: Vec<rerun::blueprint::ContainerLike> = (0..x.plans.len())
                .map(|k| {
                    mpao::record::layout(&format!("case{}/", k + 1), &x.obj.id)
                        .with_name(format!("case {}", k + 1))
                        .into()
                })
                .collect();
            write_recording(&file, &x.obj.id, rerun::blueprint::Tabs::new(tabs).into(), &|rec| {
                for k in 0..x.plans.len() {
                    let p = &x.plans[k];
                    let title = format!(
                        "{} — case {}: candidate {} ({})",
                        x.obj.id,
                        k + 1,
                        p.candidate.index,
                        p.outcome.failure.as_ref().map(|f| f.reason()).unwrap_or("success")
                    );
                    log_inspected(rec, &format!("case{}/", k + 1), &title, &x, k, &robots, grid, arms.len(), None)?;
                }
                Ok(())
            })?;
            let cases: Vec<serde_json::Value> = x.plans.iter().map(|p| json!({"candidate": p.candidate.index, "reason": p.outcome.failure.as_ref().map(|f| f.reason()), "failure": p.outcome.failure, "progress": p.outcome.progress})).collect();
            let v = json!({"object": x.obj.id, "scene": s.name, "articulation": x.obj.articulation.name(), "feasible_candidates": feasible, "no_feasible_candidate": feasible == 0, "cases": cases, "file": file.file_name().map(|n| n.to_string_lossy().into_owned())});
            write_atomic(&meta, v.to_string().as_bytes())?;
            Ok(v)
        })();
        match r {
            Ok(v) => index.push(v),
            Err(e) => {
                bar.println(format!("error: {e}"));
                errors.push(json!({"object": o, "scene": s.name, "error": e.to_string()}));
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mut md = String::from(
        "# Failure cases\n\n| object | type | feasible candidates | case | candidate | reason | progress | file |\n|---|---|---|---|---|---|---|---|\n",
    );
    for v in &index {
        for (k, c) in v["cases"].as_array().into_iter().flatten().enumerate() {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {:.2} | {} |\n",
                v["object"].as_str().unwrap_or(""),
                v["articulation"].as_str().unwrap_or(""),
                v["feasible_candidates"],
                k + 1,
                c["candidate"],
                c["reason"].as_str().unwrap_or(""),
                c["progress"].as_f64().unwrap_or(0.0),
                v["file"].as_str().unwrap_or("")
            ));
        }
    }
    if !errors.is_empty() {
        md.push_str("\n## Objects that could not be processed\n\n");
        for e in &errors {
            md.push_str(&format!("- {}: {}\n", e["object"].as_str().unwrap_or(""), e["error"].as_str().unwrap_or("")));
        }
    }
    write_atomic(&out.join("index.md"), md.as_bytes())?;
    write_json(
        &out.join("index.json"),
        &json!({"format": "mpao.failures_index", "version": 1, "split": split, "objects": index, "errors": errors}),
    )?;
    println!("{} objects reviewed, {} errors -> {}", index.len(), errors.len(), out.join("index.md").display());
    Ok(if errors.is_empty() { 0 } else { 1 })
}

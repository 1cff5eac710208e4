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

fn label_with(obj: &ArticulatedObject, stat: &Scene, robots: &[RobotAtHeight], arms: &[Vec<f64>], grid: &GridSpec, opts: &CheckOptions) -> LabelFile {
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

pub fn label_one(scene: &Path, object: &Path, out: &Path, up: Up, arms: &[Vec<f64>], opts: &CheckOptions) -> Result<i32> {
    let (obj, _, stat) = prepare(scene, object, up)?;
    let grid = GridSpec::default();
    let robots = panda_robots(&grid)?;
    let l = label_with(&obj, &stat, &robots, arms, &grid, opts);
    write_json(out, &l)?;
    println!("{} ({}): {} of {} candidates feasible -> {}", l.object, l.articulation, l.successes, l.candidates.len(), out.display());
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

/// `DIR/<scene>/<object id>.labels.json`.
pub fn labels_path(out: &Path, scene: &str, object_rel: &str) -> PathBuf {
    let stem = Path::new(object_rel).file_stem().and_then(|s| s.to_str()).unwrap_or("object");
    out.join(scene).join(format!("{stem}.labels.json"))
}

/// A labels file that parses completely counts as done.
fn is_done(p: &Path) -> bool {
    std::fs::read_to_string(p).ok().and_then(|t| serde_json::from_str::<LabelFile>(&t).ok()).is_some()
}

pub fn label_dataset(dataset: &Path, split: &str, shard: Option<&str>, out: &Path, up: Up, arms: &[Vec<f64>], opts: &CheckOptions) -> Result<i32> {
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
    let grid = GridSpec::default();
    let robots = panda_robots(&grid)?;
    let bar = ProgressBar::new(mine.len() as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} objects {elapsed_precise} eta {eta} {msg}").expect("style"));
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
            let l = label_with(&obj, &stat, &robots, arms, &grid, opts);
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

pub fn plan(scene: &Path, object: &Path, candidate: usize, out: &Path, up: Up, arms: &[Vec<f64>], opts: &CheckOptions) -> Result<i32> {
    let (obj, _, stat) = prepare(scene, object, up)?;
    let grid = GridSpec::default();
    let robots = panda_robots(&grid)?;
    let checker = Checker::new(&obj, &stat, &robots, arms, &grid, opts.clone());
    if candidate >= checker.count() {
        return Err(Error::usage(format!("--candidate {candidate}: there are {} candidates (0..{})", checker.count(), checker.count() - 1)));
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
    println!("{:<16} {:>7} {:>14} {:>10} {:>9}   failure reasons (share of candidates)", "type", "objects", "any feasible", "candidates", "success");
    for (k, (o, os, c, s, r)) in &by {
        let reasons: Vec<String> = r.iter().filter(|(n, v)| *n != "success" && **v > 0).map(|(n, v)| format!("{n} {:.1}%", 100.0 * *v as f64 / *c as f64)).collect();
        println!("{:<16} {:>7} {:>13.1}% {:>10} {:>8.2}%   {}", k, o, 100.0 * *os as f64 / *o as f64, c, 100.0 * *s as f64 / *c as f64, reasons.join(", "));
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
    write_json(&dir.join("index.json"), &json!({"format": "mpao.labels_index", "version": 1, "split": split, "objects": present, "missing": missing}))?;
    println!("{} objects labeled, {} missing -> {}", present.len(), missing.len(), dir.join("index.json").display());
    for o in &missing {
        println!("  missing: {o}");
    }
    Ok(if missing.is_empty() { 0 } else { 1 })
}

pub fn choose_arm_configs(dataset: &Path, split: &str, seed: u64, samples: usize, keep: usize, out: &Path) -> Result<i32> {
    use rand::SeedableRng;
    if keep == 0 || keep > samples {
        return Err(Error::usage("--keep must be between 1 and --samples"));
    }
    let (m, root) = load_manifest(dataset)?;
    let grid = GridSpec::default();
    let robots = panda_robots(&grid)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let cands: Vec<Vec<f64>> = (0..samples).map(|_| mpao::robot::ik::random_configuration(&robots[0].robot.kin, &mut rng)).collect();
    let mut wins = vec![0usize; samples];
    let entries: Vec<_> = m.split(split).collect();
    let total: usize = entries.iter().map(|s| s.objects.len()).sum();
    let bar = ProgressBar::new(total as u64);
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
        provenance: format!("mpao arm-configs --dataset {} --split {split} --seed {seed} --samples {samples} --keep {keep}; successes of the kept: {:?}", dataset.display(), order[..keep].iter().map(|&i| wins[i]).collect::<Vec<_>>()),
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

//! Labelling speed and identity against an older build, side by side in one run: both binaries
//! label the same dataset (`label --dataset D --format json`), each object's labelling time is
//! read from its label file (`seconds`, measured the same way by both), medians per type, and
//! every candidate's outcome is compared. Outcomes must be equal field for field, except a
//! first IK solve that failed (ik_failed at waypoint 0) whose residual may differ: the reach
//! bound skips solves that cannot converge and reports the bound instead. Any other difference
//! fails the bench.
//!
//! With MPAO_COMPARE_RUNS=R (default 1) the two binaries take turns R times (old, new, old,
//! new, …) and each object's time is its fastest of the R: on a shared machine whose speed
//! drifts by tens of percent within minutes, one pass each measures the drift as much as the
//! code.
//!
//! MPAO_COMPARE_ARGS adds `label` arguments to both commands (split at spaces), e.g.
//! `--obstacles depth` to compare the labels against depth voxels.
//!
//! Run: MPAO_BASELINE_BIN=/path/to/old/mpao [MPAO_COMPARE_DATASET=DIR] [MPAO_COMPARE_RUNS=R]
//! [MPAO_COMPARE_ARGS="..."] cargo bench --bench label_compare (the old binary, e.g. from `git worktree add /tmp/old
//! 7bfd00b && cargo build --release`; the dataset defaults to the embedded one). Without
//! MPAO_BASELINE_BIN it says so and stops.

use mpao::feasibility::Failure;
use mpao::io::labels::{find_label_files, read_labels};
use mpao::math::median;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn label(bin: &Path, dataset: &Path, out: &Path, extra: &[String]) -> f64 {
    let _ = std::fs::remove_dir_all(out);
    let t = Instant::now();
    let o = Command::new(bin)
        .args(["label", "--dataset", dataset.to_str().unwrap(), "--format", "json", "--out", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{} failed: {}", bin.display(), String::from_utf8_lossy(&o.stderr));
    t.elapsed().as_secs_f64()
}

fn main() {
    let Some(old_bin) = std::env::var_os("MPAO_BASELINE_BIN").map(PathBuf::from) else {
        println!("label_compare: set MPAO_BASELINE_BIN to an older mpao binary to compare with; skipped");
        return;
    };
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let dataset = std::env::var_os("MPAO_COMPARE_DATASET").map(PathBuf::from).unwrap_or(root.join("assets/dataset"));
    let work = root.join("target/bench-data/label_compare");
    let (old_dir, new_dir) = (work.join("old"), work.join("new"));
    let new_bin = PathBuf::from(env!("CARGO_BIN_EXE_mpao"));
    let extra: Vec<String> =
        std::env::var("MPAO_COMPARE_ARGS").unwrap_or_default().split_whitespace().map(String::from).collect();
    let runs: usize = std::env::var("MPAO_COMPARE_RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(1).max(1);
    // Each object's fastest time over the runs (by label file path); the last run's files are
    // compared.
    let mut fastest: BTreeMap<PathBuf, f64> = BTreeMap::new();
    let mut keep = |dir: &Path| {
        for f in find_label_files(dir) {
            let s = read_labels(&f).unwrap().seconds;
            let e = fastest.entry(f).or_insert(f64::INFINITY);
            *e = e.min(s);
        }
    };
    let (mut old_wall, mut new_wall) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..runs {
        old_wall = old_wall.min(label(&old_bin, &dataset, &old_dir, &extra));
        keep(&old_dir);
        new_wall = new_wall.min(label(&new_bin, &dataset, &new_dir, &extra));
        keep(&new_dir);
    }

    let mut times: BTreeMap<String, (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    let (mut total, mut equal, mut first_solve, mut skipped) = (0usize, 0usize, 0usize, 0usize);
    let mut different = Vec::new();
    let files = find_label_files(&old_dir);
    for a in &files {
        let b = new_dir.join(a.strip_prefix(&old_dir).unwrap());
        let (la, lb) = (read_labels(a).unwrap(), read_labels(&b).unwrap());
        assert_eq!(la.candidates.len(), lb.candidates.len(), "{}", la.object);
        let e = times.entry(la.family.to_string()).or_default();
        e.0.push(fastest[a]);
        e.1.push(fastest[&b]);
        for (i, (ca, cb)) in la.candidates.iter().zip(&lb.candidates).enumerate() {
            total += 1;
            let (oa, ob) = (&ca.outcome, &cb.outcome);
            if oa == ob {
                equal += 1;
                continue;
            }
            let first = |f: &Option<Failure>| matches!(f, Some(Failure::IkFailed { waypoint: 0, .. }));
            let rest_equal = oa.success == ob.success && oa.states == ob.states && oa.progress == ob.progress;
            if first(&oa.failure) && first(&ob.failure) && rest_equal {
                first_solve += 1;
                skipped += matches!(ob.failure, Some(Failure::IkFailed { rotation_error, .. }) if rotation_error == 0.0)
                    as usize;
            } else {
                different.push(format!("{} #{i}: {oa:?} -> {ob:?}", la.object));
            }
        }
    }
    println!(
        "label --dataset {}{}{} ({} objects, fastest of {runs} run(s) each): old {} {:.1} s, new {:.1} s (whole commands, {:.2}×)",
        dataset.display(),
        if extra.is_empty() { "" } else { " " },
        extra.join(" "),
        files.len(),
        old_bin.display(),
        old_wall,
        new_wall,
        old_wall / new_wall
    );
    println!("{:<16} {:>7} {:>12} {:>12} {:>7}", "type", "objects", "old median s", "new median s", "speed-up");
    for (k, (a, b)) in &times {
        let (ma, mb) = (median(a).unwrap_or(f64::NAN), median(b).unwrap_or(f64::NAN));
        println!("{:<16} {:>7} {:>12.3} {:>12.3} {:>7.2}×", k, a.len(), ma, mb, ma / mb);
    }
    println!(
        "candidates compared: {total}; equal field for field: {equal}; failed first solve with another residual: {first_solve} (of them skipped by the reach bound: {skipped}); different: {}",
        different.len()
    );
    assert!(
        different.is_empty(),
        "labels changed:\n{}",
        different.iter().take(20).cloned().collect::<Vec<_>>().join("\n")
    );
}

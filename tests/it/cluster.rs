//! docs/cluster: the Slurm scripts' shard loop, run locally with 2 shards, gives the labels of
//! an unsharded run; the finishing script merges, builds the prior and evaluates.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    crate::common::root().to_path_buf()
}

fn script(name: &str, env: &[(&str, &Path)], more: &[(&str, &str)]) -> std::process::Output {
    let mut c = Command::new("bash");
    c.arg(root().join("docs/cluster").join(name)).env("MPAO", env!("CARGO_BIN_EXE_mpao"));
    c.env_remove("SLURM_ARRAY_TASK_ID");
    for (k, v) in env {
        c.env(k, v);
    }
    for (k, v) in more {
        c.env(k, v);
    }
    c.output().unwrap()
}

#[test]
fn sharded_labels_merge_to_the_unsharded_run_and_finish_evaluates() {
    let dir = tempfile::tempdir().unwrap();
    let ds = root().join("assets/dataset");
    let (sharded, whole) = (dir.path().join("sharded"), dir.path().join("whole"));
    let o = script("label.sbatch", &[("DATASET", &ds), ("LABELS", &sharded)], &[("SPLIT", "test"), ("SHARDS", "2")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Two shards ran, each on part of the split.
    let out = String::from_utf8_lossy(&o.stdout);
    let runs: Vec<&str> = out.lines().filter(|l| l.starts_with("labeled ")).collect();
    assert_eq!(runs.len(), 2, "{out}");
    assert!(runs.iter().all(|l| !l.starts_with("labeled 0,")), "{out}");
    let o = script("label.sbatch", &[("DATASET", &ds), ("LABELS", &whole)], &[("SPLIT", "test"), ("SHARDS", "1")]);
    assert!(o.status.success());
    assert_eq!(common::assert_same_labels(&sharded, &whole), 4);
    // Merge, prior and eval after the array (prior and eval on the test split to stay small).
    let eval = dir.path().join("eval");
    let o = script(
        "finish.sbatch",
        &[("DATASET", &ds), ("LABELS", &sharded), ("EVAL", &eval)],
        &[("SPLIT", "test"), ("PRIOR_SPLIT", "test"), ("EVAL_SPLIT", "test"), ("SCORERS", "random prior labels")],
    );
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(sharded.join("index.json").is_file() && sharded.join("prior.json").is_file());
    let e: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(eval.join("eval.json")).unwrap()).unwrap();
    assert_eq!(e["scorers"].as_array().unwrap().len(), 3);
}

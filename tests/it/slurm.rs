//! docs/cluster under a real Slurm: `label.sbatch` submitted as a job array, `finish.sbatch`
//! after it with `--dependency=afterok`, both run by slurmd; the labels equal a single-machine
//! run bit for bit.
//!
//! Needs a running cluster that `SLURM_CONF` (or Slurm's default config) names: `.ci/run` and
//! `docs/cluster/local-slurm.sh test` start a one-node cluster on localhost first and set
//! `MPAO_REQUIRE_SLURM=1`, so that there a missing cluster fails the test. Elsewhere it is
//! skipped with a message.

use crate::common;

use common::{mpao, s};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    crate::common::root().to_path_buf()
}

/// A Slurm client command's stdout, or why it failed.
fn slurm(cmd: &str, args: &[&str]) -> Result<String, String> {
    match Command::new(cmd).args(args).output() {
        Ok(o) if o.status.success() => Ok(String::from_utf8_lossy(&o.stdout).into_owned()),
        Ok(o) => Err(format!("{cmd} {}: {}", args.join(" "), String::from_utf8_lossy(&o.stderr).trim())),
        Err(e) => Err(format!("{cmd}: {e}")),
    }
}

/// Whether a cluster answers; without one the test is skipped unless MPAO_REQUIRE_SLURM is set.
fn cluster() -> bool {
    // Without a config file the clients retry for a minute before they give up.
    let conf = std::env::var_os("SLURM_CONF").map(PathBuf::from).unwrap_or_else(|| "/etc/slurm/slurm.conf".into());
    let answer = if conf.is_file() {
        slurm("sinfo", &["-h", "-o", "%P %t %c"])
    } else {
        Err(format!("no Slurm config at {}", conf.display()))
    };
    match answer {
        Ok(out) if !out.trim().is_empty() => {
            eprintln!("slurm: partitions {}", out.trim());
            true
        }
        other => {
            let why = other.err().unwrap_or_else(|| "no partitions".into());
            assert!(
                std::env::var_os("MPAO_REQUIRE_SLURM").is_none(),
                "MPAO_REQUIRE_SLURM is set but no cluster answers: {why}"
            );
            eprintln!("skipped: no Slurm cluster answers ({why}); start one with docs/cluster/local-slurm.sh start");
            false
        }
    }
}

/// The states of a job's tasks (an array job: every task), by `scontrol show job`.
fn states(job: &str) -> Vec<(String, String)> {
    let out = slurm("scontrol", &["show", "job", "-o", job]).unwrap_or_default();
    out.lines()
        .map(|l| {
            let field = |k: &str| l.split_whitespace().find_map(|f| f.strip_prefix(k)).unwrap_or("?").to_string();
            (field("JobState="), field("Reason="))
        })
        .collect()
}

/// Waits until every task of `job` has ended; panics with `logs` when one did not complete.
fn wait(job: &str, bound: Duration, logs: &Path) {
    let t = Instant::now();
    loop {
        let st = states(job);
        let done = !st.is_empty() && st.iter().all(|(s, _)| s == "COMPLETED");
        if done {
            return;
        }
        let bad = st.iter().find(|(s, r)| {
            ["FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL"].contains(&s.as_str())
                || r == "DependencyNeverSatisfied"
        });
        if bad.is_some() || t.elapsed() > bound {
            let _ = slurm("scancel", &[job]);
            let mut out = String::new();
            for e in std::fs::read_dir(logs).unwrap().flatten() {
                if e.file_name().to_string_lossy().ends_with(".out") {
                    out += &format!("--- {}\n{}", e.path().display(), std::fs::read_to_string(e.path()).unwrap());
                }
            }
            panic!("job {job} did not complete within {bound:?}: {st:?}\n{out}");
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// `sbatch --parsable` with the scripts' settings in the environment; the job id.
fn submit(args: &[&str], env: &str) -> String {
    let mut a = vec!["--parsable".to_string(), format!("--export=ALL,{env}")];
    a.extend(args.iter().map(|s| s.to_string()));
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let out = slurm("sbatch", &a).unwrap();
    // --parsable prints "id" or "id;cluster".
    out.trim().split(';').next().unwrap().to_string()
}

#[test]
fn the_label_array_and_the_finishing_job_run_under_slurm() {
    if !cluster() {
        return;
    }
    let t = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let ds = root().join("assets/dataset");
    let (labels, whole, eval) = (dir.path().join("labels"), dir.path().join("whole"), dir.path().join("eval"));
    let env = format!(
        "MPAO={},DATASET={},LABELS={},SPLIT=test,PRIOR_SPLIT=test,EVAL_SPLIT=test,EVAL={},SCORERS=random prior labels",
        env!("CARGO_BIN_EXE_mpao"),
        s(&ds),
        s(&labels),
        s(&eval)
    );
    let chdir = format!("--chdir={}", s(dir.path()));
    let cluster = root().join("docs/cluster");
    // The scripts ask for 8 CPUs and 8 GiB a task; one CPU and 1 GiB fit the test's node.
    let small = ["--cpus-per-task=1", "--mem=1G", "--time=00:10:00"];
    let mut args = vec!["--array=0-1", chdir.as_str()];
    args.extend(small);
    let label = cluster.join("label.sbatch");
    args.push(s(&label));
    let jid = submit(&args, &env);
    let dep = format!("--dependency=afterok:{jid}");
    let mut args = vec![dep.as_str(), chdir.as_str()];
    args.extend(small);
    let finish = cluster.join("finish.sbatch");
    args.push(s(&finish));
    let fid = submit(&args, &env);
    wait(&jid, Duration::from_secs(300), dir.path());
    wait(&fid, Duration::from_secs(300), dir.path());
    eprintln!("slurm: array {jid} (2 tasks) and finishing job {fid} completed in {:.1} s", t.elapsed().as_secs_f64());

    // Each array task labelled its own shard (its log, named by the script's --output).
    for task in 0..2 {
        let log = dir.path().join(format!("mpao-label-{jid}_{task}.out"));
        let text = std::fs::read_to_string(&log).unwrap_or_else(|e| panic!("{}: {e}", log.display()));
        let run = text.lines().find(|l| l.starts_with("labeled ")).unwrap_or_else(|| panic!("{text}"));
        assert!(!run.starts_with("labeled 0,"), "task {task} labelled nothing: {text}");
    }
    // The same split labelled on this machine in one run: the same labels, bit for bit.
    let o = mpao(&["label", "--dataset", s(&ds), "--split", "test", "--out", s(&whole)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(common::assert_same_labels(&labels, &whole), 4);
    // The finishing job merged, built the prior and evaluated the three scorers.
    assert!(labels.join("index.json").is_file() && labels.join("prior.json").is_file());
    let e: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(eval.join("eval.json")).unwrap()).unwrap();
    assert_eq!(e["scorers"].as_array().unwrap().len(), 3);
    assert!(dir.path().join(format!("mpao-finish-{fid}.out")).is_file());
}

//! The search's speed. (1) `mpao eval` of the embedded test split with 3 scorers (random, the
//! training-split prior, ik-init), from its labels: median wall time of the command over 5 runs
//! (target ≤ 5 s on the 2-core machine). (2) `search` with the training prior on every
//! prismatic and vertical-hinge object of the embedded validation and test splits: wall time to
//! the first feasible plan, median per type (the paper's anchors: 9.8 s and 434 s per object);
//! the same with the shipped learned scorer (`onnx`: rendering and inference included).
//! Run: cargo bench --bench search (labels the embedded dataset first, ~2 min).

use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::feasibility::{CheckOptions, Checker};
use mpao::io::dataset::load_manifest;
use mpao::io::labels::read_labels;
use mpao::io::object::load_object;
use mpao::io::prior::read_prior;
use mpao::io::robot::{CollisionGeometry, RobotSource, robots_for_heights};
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::object::Family;
use mpao::search::learned::LearnedScorer;
use mpao::search::prior::PriorScorer;
use mpao::search::{ScoreInput, Scorer, search};
use mpao::split::Split;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

mod common;
use common::median;

fn mpao(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_mpao")).args(args).output().unwrap();
    assert!(o.status.success(), "mpao {args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench"); // `cargo test` runs it small
    let ds = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("assets/dataset");
    let dir = tempfile::tempdir().unwrap();
    let labels = dir.path().join("labels");
    let (d, l) = (ds.to_str().unwrap(), labels.to_str().unwrap());
    // The prior comes from the training split (in the small run, from the test split).
    let prior_split = if quick { "test" } else { "train" };
    for split in if quick { vec!["test"] } else { vec!["train", "test"] } {
        mpao(&["label", "--dataset", d, "--split", split, "--out", l]);
    }
    let prior = dir.path().join("prior.json");
    mpao(&["prior", "--labels", l, "--dataset", d, "--split", prior_split, "--out", prior.to_str().unwrap()]);
    let prior_arg = format!("prior:{}", prior.display());
    let eval = dir.path().join("eval");
    let mut times = Vec::new();
    for _ in 0..if quick { 1 } else { 5 } {
        let t = Instant::now();
        mpao(&[
            "eval",
            "--dataset",
            d,
            "--split",
            "test",
            "--labels",
            l,
            "--scorer",
            "random",
            "--scorer",
            &prior_arg,
            "--scorer",
            "ik-init",
            "--out",
            eval.to_str().unwrap(),
        ]);
        times.push(t.elapsed().as_secs_f64());
    }
    println!(
        "mpao eval, embedded test split, scorers random + prior ({prior_split} split) + ik-init: median {:.2} s over {} runs",
        median(&times),
        times.len()
    );

    // Search with the prior: time to the first feasible plan.
    let grid = GridSpec::default();
    let arms = ArmConfigs::embedded().configs;
    let robots =
        robots_for_heights(&RobotSource { collision: CollisionGeometry::Meshes, ..Default::default() }, &grid.heights)
            .unwrap();
    let prior_scorer = PriorScorer { prior: read_prior(&prior).unwrap(), file: prior.display().to_string() };
    let learned = LearnedScorer::shipped().unwrap();
    let scorers: [(&str, &dyn Scorer); 2] = [("prior", &prior_scorer), ("onnx", &learned)];
    let (m, root) = load_manifest(&ds).unwrap();
    // Objects the prior did not learn from: validation and test splits (small run: test).
    let splits: &[Split] = if quick { &[Split::Test] } else { &[Split::Val, Split::Test] };
    if !quick {
        mpao(&["label", "--dataset", d, "--split", "val", "--out", l]);
    }
    // (scorer, type) -> (seconds, tries) of the objects solved.
    type Solved<'a> = BTreeMap<(&'a str, Family), (Vec<f64>, Vec<f64>)>;
    let mut found: Solved = BTreeMap::new();
    let mut unsolved: BTreeMap<(&str, Family), (usize, Vec<f64>)> = BTreeMap::new();
    for s in m.scenes.iter().filter(|s| splits.contains(&s.split)) {
        let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
        for o in &s.objects {
            let obj = load_object(&root.join(o)).unwrap();
            let fam = obj.articulation.family();
            if !matches!(fam, Family::Prismatic | Family::VerticalHinge) {
                continue;
            }
            let stem = Path::new(o).file_stem().unwrap().to_str().unwrap();
            let lab = read_labels(&labels.join(&s.name).join(format!("{stem}.labels.parquet"))).unwrap();
            for (name, scorer) in scorers {
                let t = Instant::now();
                let stat = scene.without_part(&obj).unwrap();
                let c = Checker::new(&obj, &stat, &robots, &arms, &grid, CheckOptions::dense()).unwrap();
                let input = ScoreInput {
                    obj: &obj,
                    scene: &scene,
                    grid: &grid,
                    arm_configs: &arms,
                    labels: None,
                    view: Default::default(),
                };
                let scores = scorer.score(&input).unwrap();
                let r = search(&c, &scores, 7040);
                let secs = t.elapsed().as_secs_f64();
                assert_eq!(r.found.is_some(), lab.successes > 0, "{o}: search and labels disagree");
                match r.tries_to_success() {
                    Some(k) => {
                        let e = found.entry((name, fam)).or_default();
                        e.0.push(secs);
                        e.1.push(k as f64);
                    }
                    None => {
                        let e = unsolved.entry((name, fam)).or_default();
                        e.0 += 1;
                        e.1.push(secs);
                    }
                }
            }
        }
    }
    println!(
        "mpao search ({splits:?} objects, {} threads), incl. removing the part from the scene and scoring:",
        rayon::current_num_threads()
    );
    println!(
        "{:<7} {:<16} {:>7} {:>22} {:>13} {:>24}",
        "scorer", "type", "solved", "median s to first plan", "median tries", "unsolved: median s to give up"
    );
    for ((name, f), (secs, tries)) in found.iter_mut() {
        let (n, s, k) = (secs.len(), median(secs), median(tries));
        let un = unsolved
            .get_mut(&(*name, *f))
            .map(|(n, v)| format!("{n} objects, {:.2}", median(v)))
            .unwrap_or_else(|| "-".into());
        println!("{name:<7} {f:<16} {n:>7} {s:>22.3} {k:>13.1} {un:>24}");
    }
}

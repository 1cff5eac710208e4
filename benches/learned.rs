//! The learned scorer's speed on the CPU (tract): (1) inference per image with the shipped
//! model (`assets/models/scorer.onnx`), input rendered beforehand, median of 30 runs per object
//! (target ≤ 50 ms on the 2-core machine); (2) the whole scoring call, rendering view 0
//! included. Objects: one per family of the embedded dataset.
//! Run: cargo bench --bench learned

use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::search::learned::LearnedScorer;
use mpao::search::{ScoreInput, Scorer};
use std::path::Path;
use std::time::Instant;

mod common;
use common::median;

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench"); // `cargo test` runs it small
    let runs = if quick { 2 } else { 30 };
    let t = Instant::now();
    let m = LearnedScorer::shipped().unwrap();
    println!(
        "load + optimise the shipped model ({} × {} input): {:.0} ms",
        m.size,
        m.size,
        t.elapsed().as_secs_f64() * 1e3
    );
    let ds = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("assets/dataset");
    let (man, root) = load_manifest(&ds).unwrap();
    let (grid, arms) = (GridSpec::default(), ArmConfigs::embedded().configs);
    let mut seen = std::collections::BTreeSet::new();
    let (mut infer, mut whole) = (Vec::new(), Vec::new());
    for s in &man.scenes {
        let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
        for o in &s.objects {
            let obj = load_object(&root.join(o)).unwrap();
            if !seen.insert(obj.articulation.family()) {
                continue;
            }
            let input = ScoreInput {
                obj: &obj,
                scene: &scene,
                grid: &grid,
                arm_configs: &arms,
                labels: None,
                view: Default::default(),
            };
            let x = m.input(&input);
            m.run(&x).unwrap(); // warm-up
            for _ in 0..runs {
                let t = Instant::now();
                std::hint::black_box(m.run(&x).unwrap());
                infer.push(t.elapsed().as_secs_f64() * 1e3);
                let t = Instant::now();
                std::hint::black_box(m.score(&input).unwrap());
                whole.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
    }
    println!(
        "learned scorer, {} objects ({:?}) × {runs} runs: inference median {:.1} ms; render view 0 + inference median {:.1} ms",
        seen.len(),
        seen,
        median(&infer),
        median(&whole)
    );
}

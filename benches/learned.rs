//! The learned scorer's speed on the CPU (tract), criterion medians: (1) `inference`: one image
//! through the shipped model (`assets/models/scorer.onnx`), input rendered beforehand (target
//! ≤ 50 ms on the 2-core machine); (2) `render_and_inference`: the whole scoring call, view 0
//! rendered. One object per articulation family of the embedded dataset, each its own
//! benchmark; loading and optimising the model is timed once and printed.
//! Run: cargo bench --bench learned

use criterion::{Criterion, criterion_group, criterion_main};
use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::search::learned::LearnedScorer;
use mpao::search::{ScoreInput, Scorer};
use std::path::Path;
use std::time::{Duration, Instant};

fn benches(c: &mut Criterion) {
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
    let mut g = c.benchmark_group("learned_scorer");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    for s in &man.scenes {
        let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
        for o in &s.objects {
            let obj = load_object(&root.join(o)).unwrap();
            let family = obj.articulation.family();
            if !seen.insert(family) {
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
            assert_eq!(m.run(&x).unwrap().len(), grid.count(arms.len()));
            g.bench_function(format!("inference/{}", family.name()), |b| b.iter(|| m.run(&x).unwrap()));
            g.bench_function(format!("render_and_inference/{}", family.name()), |b| {
                b.iter(|| m.score(&input).unwrap())
            });
        }
    }
    g.finish();
    assert_eq!(seen.len(), 4, "one object per family: {seen:?}");
}

criterion_group!(learned, benches);
criterion_main!(learned);

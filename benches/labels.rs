//! Labeling speed: full Θ (7040 candidates) of every object of the embedded dataset, median
//! wall time per articulation type (target ≤ 2 s on the 2-core machine), with the default
//! decoder (dense, Franka's meshes) and the paper's (capsules); and the per-state collision
//! check against a 1M-triangle scene with either collision model (target median ≤ 5 µs).
//! Run: cargo bench --bench labels

use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::feasibility::{CheckOptions, Checker};
use mpao::io::robot::{CollisionGeometry, RobotSource, robots_for_heights};
use mpao::math::Pose;
use mpao::pipeline::{Dataset, Decode, Decoder, SceneCache};
use mpao::robot::ik::random_configuration;
use mpao::split::Splits;
use rand::SeedableRng;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

mod common;
use common::median;

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench"); // `cargo bench` passes --bench; `cargo test` runs it small
    let grid = GridSpec::default();
    let arms = ArmConfigs::embedded().configs;
    let ds = Dataset::open(&Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("assets/dataset")).unwrap();
    // What `mpao label` does with each `--decoder`, objects walked as `label --dataset` walks them.
    for (name, decoder) in [("dense (default)", Decoder::Dense), ("paper", Decoder::Paper)] {
        let d = Decode::preset(decoder);
        let robots = d.robots().unwrap();
        let mut times: BTreeMap<mpao::object::Family, Vec<f64>> = BTreeMap::new();
        let mut solved: BTreeMap<mpao::object::Family, usize> = BTreeMap::new();
        let mut scenes = SceneCache::new(d.up);
        for item in ds.objects(Splits::All).unwrap() {
            let obj = ds.load_object(item).unwrap();
            let scene = scenes.scene(&ds, item.scene).unwrap();
            let t0 = Instant::now();
            let stat = scene.without_part(&obj).unwrap();
            let l = d.label(&obj, scene, &stat, &robots).unwrap();
            times.entry(obj.articulation.family()).or_default().push(t0.elapsed().as_secs_f64());
            *solved.entry(obj.articulation.family()).or_default() += usize::from(l.successes > 0);
            assert_eq!(l.candidates.len(), 7040);
            if quick {
                break;
            }
        }
        println!(
            "full Θ labeling, decoder {name}, {} threads (wall time per object, incl. removing the part from the scene):",
            rayon::current_num_threads()
        );
        println!(
            "{:<16} {:>7} {:>9} {:>9} {:>9} {:>14} {:>7}",
            "type", "objects", "median s", "min s", "max s", "µs/candidate", "solved"
        );
        for (k, v) in times.iter_mut() {
            let (lo, hi) = (v.iter().cloned().fold(f64::INFINITY, f64::min), v.iter().cloned().fold(0.0, f64::max));
            let (n, med) = (v.len(), median(v));
            let us = med * 1e6 / 7040.0;
            println!("{:<16} {:>7} {:>9.3} {:>9.3} {:>9.3} {:>14.1} {:>7}", k, n, med, lo, hi, us, solved[k]);
        }
    }

    // Per-state collision check against a 1M-triangle scene: a wavy floor (707 × 707 quads,
    // 20 m × 20 m) with the robot on it, random in-limit configurations.
    let n = if quick { 100 } else { 707 };
    let mut b = mpao::generate::builder::MeshBuilder::new();
    let mut mesh = {
        b.cuboid([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0, 0, 0]);
        b.finish()
    };
    mesh.positions.clear();
    mesh.triangles.clear();
    mesh.vertex_colors = None;
    let step = 20.0 / n as f32;
    for i in 0..=n {
        for j in 0..=n {
            let (x, y) = (i as f32 * step - 10.0, j as f32 * step - 10.0);
            mesh.positions.push([x, y, 0.05 * (3.0 * x).sin() * (2.0 * y).cos() - 0.06]);
        }
    }
    for i in 0..n as u32 {
        for j in 0..n as u32 {
            let a = i * (n as u32 + 1) + j;
            let (bb, c, d) = (a + 1, a + n as u32 + 1, a + n as u32 + 2);
            mesh.triangles.push([a, bb, d]);
            mesh.triangles.push([a, d, c]);
        }
    }
    let tris = mesh.triangles.len();
    let scene = mpao::scene::Scene::new(mesh).unwrap();
    let obj = ds.load_object(ds.objects(Splits::All).unwrap()[0]).unwrap();
    for (name, collision) in [("capsules", CollisionGeometry::Capsules), ("meshes", CollisionGeometry::Meshes)] {
        let robots = robots_for_heights(&RobotSource { collision, ..Default::default() }, &grid.heights).unwrap();
        let c = Checker::new(&obj, &scene, &robots, &arms, &grid, CheckOptions::default()).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let states: Vec<Vec<f64>> = (0..2000).map(|_| random_configuration(&robots[1].robot.kin, &mut rng)).collect();
        let base = Pose::translation(0.3, 0.2, 0.0);
        let mut per_state = Vec::new();
        let mut free = 0;
        for q in &states {
            let t = Instant::now();
            let hit = c.state_contact(1, &base, q, 0.0);
            per_state.push(t.elapsed().as_secs_f64() * 1e6);
            free += hit.is_none() as usize;
        }
        let free_times: Vec<f64> = states
            .iter()
            .zip(&per_state)
            .filter(|(q, _)| c.state_contact(1, &base, q, 0.0).is_none())
            .map(|(_, t)| *t)
            .collect();
        println!(
            "per-state collision check ({name}), {} triangles: median {:.2} µs over {} states ({} collision-free, median {:.2} µs for those)",
            tris,
            median(&per_state),
            states.len(),
            free,
            median(&free_times)
        );
    }
}

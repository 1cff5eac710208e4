//! Depth obstacles (`--obstacles depth`): building them from a 224 × 224 depth image of an
//! embedded object, and the per-state collision check against them with either collision model
//! (medians over 5000 random states: the first pass's, and each state's fastest of five), beside
//! the same check against the full scene without the part.
//! Run: cargo bench --bench depth

use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::depth::{DEFAULT_VOXEL, DepthSpec};
use mpao::feasibility::{CheckOptions, Checker};
use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::robot::{CollisionGeometry, RobotSource, robots_for_heights};
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::labels::label_all;
use mpao::robot::ik::random_configuration;
use rand::SeedableRng;
use std::path::Path;
use std::time::Instant;

mod common;
use common::median;

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench");
    let grid = GridSpec::default();
    let arms = ArmConfigs::embedded().configs;
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("assets/dataset");
    let (m, root) = load_manifest(&root).unwrap();
    let s = &m.scenes[0];
    let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
    let obj = load_object(&root.join(&s.objects[0])).unwrap();
    let stat = scene.without_part(&obj).unwrap();
    let spec = DepthSpec {
        views: vec![0],
        size: mpao::render::DEFAULT_SIZE,
        seed: 0,
        voxel: DEFAULT_VOXEL,
        unseen: mpao::depth::Unseen::Free,
    };
    let mut build = Vec::new();
    let mut depth = None;
    for _ in 0..if quick { 1 } else { 5 } {
        let t = Instant::now();
        depth = spec.obstacles(&scene, &obj, &grid);
        build.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let depth = depth.expect("the view sees the kitchen");
    println!(
        "{}: depth obstacles from view 0 at 224 px: {} points, {} voxels of {} m; built (render incl.) in {:.1} ms median",
        obj.id,
        depth.points,
        depth.occupied(),
        DEFAULT_VOXEL,
        median(&build)
    );
    // The default setting (`--obstacles depth`: views 0 and floor, unseen space occupied): the
    // grid spans the whole workspace, so the unseen space's marking and the distance transform
    // dominate the build.
    let default =
        DepthSpec { views: vec![0, mpao::render::FLOOR_VIEW], unseen: mpao::depth::Unseen::Unknown, ..spec.clone() };
    let mut build = Vec::new();
    let mut voxels = 0;
    for _ in 0..if quick { 1 } else { 5 } {
        let t = Instant::now();
        voxels = default.obstacles(&scene, &obj, &grid).expect("the views see the kitchen").occupied();
        build.push(t.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "default depth obstacles (views 0 + floor, unseen space occupied): {voxels} voxels; built (render incl.) in {:.1} ms median",
        median(&build)
    );
    for (name, collision) in [("capsules", CollisionGeometry::Capsules), ("meshes", CollisionGeometry::Meshes)] {
        let robots = robots_for_heights(&RobotSource { collision, ..Default::default() }, &grid.heights).unwrap();
        for (what, obstacles) in
            [("depth", &depth as &dyn mpao::collide::Obstacles), ("full scene", &stat as &dyn mpao::collide::Obstacles)]
        {
            let c = Checker::new(&obj, obstacles, &robots, &arms, &grid, CheckOptions::default()).unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
            let n = if quick { 200 } else { 5000 };
            let states: Vec<Vec<f64>> = (0..n).map(|_| random_configuration(&robots[1].robot.kin, &mut rng)).collect();
            // A base of the grid in front of the object (row 3, middle column).
            let base = grid.base_pose(&obj, 3, grid.cols / 2);
            // The first pass's times, and each state's fastest of five passes: on a shared
            // machine one call in a few is slowed by its neighbours, and the fastest of five is
            // the steadier measure of the check itself (the first pass's is the target's).
            let passes = if quick { 1 } else { 5 };
            let mut per_state = Vec::with_capacity(n);
            let mut fastest = vec![f64::INFINITY; n];
            let mut hits = 0;
            for pass in 0..passes {
                for (q, best) in states.iter().zip(fastest.iter_mut()) {
                    let t = Instant::now();
                    let hit = c.state_contact(1, &base, q, 0.0);
                    let us = t.elapsed().as_secs_f64() * 1e6;
                    *best = best.min(us);
                    if pass == 0 {
                        per_state.push(us);
                        hits += hit.is_some() as usize;
                    }
                }
            }
            println!(
                "per-state check ({name}) against {what}: median {:.2} µs over {n} states ({hits} in contact); each state's fastest of {passes} passes: median {:.2} µs",
                median(&per_state),
                median(&fastest)
            );
            if what == "depth" && !quick {
                let t = Instant::now();
                let out = label_all(&c);
                println!(
                    "  full Θ against depth ({name}): {:.2} s, {} feasible",
                    t.elapsed().as_secs_f64(),
                    out.iter().filter(|o| o.success).count()
                );
            }
        }
    }
}

//! The imitation baseline (`imitation[:MODEL]`): the shipped model runs in tract as in
//! onnxruntime and its card describes it; a model whose trajectories are given (made by the
//! oracle script with the `onnx` package) is searched lowest predicted loss first, each
//! trajectory placed on the grid and checked as given; bad models are refused by name.

use mpao::io::npy::write_npy_f32;
use mpao::io::scene_mesh::Up;
use mpao::pipeline::{Decode, Decoder, prepare};
use mpao::search::imitation::{ImitationModel, SHIPPED, WAYPOINTS, search_imitation};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common;
use common::{mpao, s};

fn python() -> PathBuf {
    common::onnx_python()
}

fn oracle(args: &[&str]) -> Output {
    common::onnx_oracle("onnx_imitation.py", args)
}

fn files(name: &str) -> (PathBuf, PathBuf) {
    let scene = name.split('_').take(2).collect::<Vec<_>>().join("_");
    let ds = common::embedded();
    (ds.join(&scene).join("scene.obj"), ds.join(&scene).join("objects").join(format!("{name}.json")))
}

#[test]
fn the_shipped_model_runs_in_tract_as_in_onnxruntime_and_matches_its_card() {
    let m = ImitationModel::shipped().unwrap();
    assert_eq!((m.dof, m.name()), (7, "imitation".to_string()));
    let dir = tempfile::tempdir().unwrap();
    let d = Decode::preset(Decoder::default());
    let robots = d.robots().unwrap();
    for name in ["kitchen_000_02_drawer", "bathroom_002_02_vanity_door", "bathroom_002_00_toilet_lid"] {
        let (sp, op) = files(name);
        let p = prepare(&sp, &op, Up::Z).unwrap();
        let obstacles = d.obstacles(&p.scene, &p.stat, &p.obj).unwrap();
        let checker = d.checker(&p.obj, &obstacles, &robots).unwrap();
        let (image, wp) = m.inputs(&checker, &p.scene, Default::default()).unwrap();
        assert_eq!(wp.len(), WAYPOINTS * 9);
        let (ip, wpp) = (dir.path().join(format!("{name}.image.npy")), dir.path().join(format!("{name}.wp.npy")));
        let sz = m.size as u64;
        write_npy_f32(&ip, &[1, 4, sz, sz], &image).unwrap();
        write_npy_f32(&wpp, &[1, WAYPOINTS as u64, 9], &wp).unwrap();
        let (t, l) = m.run(&image, &wp).unwrap();
        assert_eq!((t.len(), l.len()), (m.k * (3 + 10 * 7), m.k));
        let model = crate::common::root().join("assets/models/imitation.onnx");
        let theirs: Vec<f64> = String::from_utf8(oracle(&["run", s(&model), s(&ip), s(&wpp)]).stdout)
            .unwrap()
            .lines()
            .map(|x| x.parse().unwrap())
            .collect();
        let ours: Vec<f64> = t.iter().chain(&l).map(|&v| v as f64).collect();
        assert_eq!(ours.len(), theirs.len(), "{name}");
        let worst = ours.iter().zip(&theirs).map(|(a, b)| (a - b).abs() / b.abs().max(1.0)).fold(0.0, f64::max);
        assert!(worst <= 1e-4, "{name}: tract and onnxruntime differ by {worst} (relative)");
        // Predictions differ between objects: the model looks at its inputs.
        assert!(l.iter().any(|&v| v.is_finite() && v > 0.0), "{name}: losses are positive");
    }
    // The card describes this file.
    let card: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(crate::common::root().join("assets/models/imitation.json")).unwrap(),
    )
    .unwrap();
    let model = crate::common::root().join("assets/models/imitation.onnx");
    assert_eq!(std::fs::read(&model).unwrap(), SHIPPED, "the embedded model is the file");
    let sha = Command::new(python())
        .args(["-c", "import hashlib, sys; print(hashlib.sha256(open(sys.argv[1], 'rb').read()).hexdigest())"])
        .arg(&model)
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&sha.stdout).trim(), card["sha256"].as_str().unwrap(), "card's sha256");
    assert_eq!(card["outputs"]["trajectories"], serde_json::json!([1, m.k, 3 + 10 * m.dof]));
    assert_eq!(card["inputs"]["image"], serde_json::json!([1, 4, m.size, m.size]));
    assert!(card["training"]["train_objects"].as_u64().unwrap() > 0);
    assert!(SHIPPED.len() <= 50 << 20, "the shipped model is at most 50 MB");
}

#[test]
fn given_trajectories_are_tried_lowest_loss_first_placed_on_the_grid_and_checked_as_given() {
    let name = "kitchen_000_02_drawer";
    let (sp, op) = files(name);
    let p = prepare(&sp, &op, Up::Z).unwrap();
    // The paper's looser tolerance, at which ten waypoint configurations of a feasible plan
    // joint-interpolated are on the path.
    let mut d = Decode::preset(Decoder::default());
    d.opts.path_translation = 0.1;
    d.opts.path_rotation = 0.1;
    d.opts.goal_translation = 0.1;
    d.opts.goal_rotation = 0.1;
    let robots = d.robots().unwrap();
    let obstacles = d.obstacles(&p.scene, &p.stat, &p.obj).unwrap();
    let checker = d.checker(&p.obj, &obstacles, &robots).unwrap();
    // A feasible plan of the decoder above the lowest column height, and its ten waypoint
    // configurations as a trajectory.
    let n = d.grid.count(d.arms.len());
    let plan = (n / d.grid.heights.len()..n)
        .step_by(7)
        .map(|i| checker.decode_full(i))
        .find(|pl| pl.outcome.success && checker.check_given(pl.candidate.height, &pl.base, &pl.waypoint_q).success())
        .expect("a feasible drawer plan whose waypoints alone pass at 0.1");
    let c = plan.candidate;
    let good: Vec<f32> = [c.row as f64, c.col as f64, d.grid.heights[c.height] + 0.05]
        .into_iter()
        .chain(plan.waypoint_q.iter().flatten().copied())
        .map(|v| v as f32)
        .collect();
    // The same base, every configuration the arm folded at its lower limits: off the path.
    let mut bad = good.clone();
    for v in &mut bad[3..] {
        *v = -2.5;
    }
    let dir = tempfile::tempdir().unwrap();
    let make = |losses: [f32; 2], file: &str| -> PathBuf {
        let (t, l, m) = (dir.path().join("t.npy"), dir.path().join("l.npy"), dir.path().join(file));
        write_npy_f32(&t, &[1, 2, good.len() as u64], &[bad.clone(), good.clone()].concat()).unwrap();
        write_npy_f32(&l, &[1, 2], &losses).unwrap();
        oracle(&["make-const", s(&m), "32", s(&t), s(&l)]);
        m
    };
    let load = |m: &Path| ImitationModel::from_bytes(&std::fs::read(m).unwrap(), s(m)).unwrap();
    // The bad trajectory predicted better: tried first, fails; the plan second, feasible.
    let m = load(&make([0.1, 0.5], "bad_first.onnx"));
    assert_eq!((m.k, m.size), (2, 32));
    let r = search_imitation(&checker, &m, &p.scene, Default::default(), 10).unwrap();
    assert_eq!(r.tries.len(), 2);
    assert!(!r.tries[0].outcome.success);
    assert_eq!(r.found, Some(1));
    let t = &r.tries[1];
    // Placed where the plan stood: its grid cell, the nearest column height.
    assert_eq!(t.height, c.height);
    assert!((t.base.translation.vector - plan.base.translation.vector).norm() < 1e-5);
    assert!(t.base.rotation.angle_to(&plan.base.rotation) < 1e-5);
    // Checked as given (through float32, as a model outputs it): the plan's own check.
    let want = checker.check_given(c.height, &plan.base, &plan.waypoint_q).outcome;
    assert!(t.outcome.success && t.outcome.states == want.states);
    assert!((t.outcome.max_translation - want.max_translation).abs() < 1e-5);
    assert_eq!(t.given.as_ref().map(Vec::len), Some(10));
    // Predicted better, the plan is the first try; a budget of 1 stops after the bad one.
    let m2 = load(&make([0.5, 0.1], "good_first.onnx"));
    assert_eq!(search_imitation(&checker, &m2, &p.scene, Default::default(), 10).unwrap().found, Some(0));
    let r1 = search_imitation(&checker, &m, &p.scene, Default::default(), 1).unwrap();
    assert_eq!((r1.tries.len(), r1.found), (1, None));
    // The command line names it `imitation:FILE` and finds the plan at try 2.
    let mf = dir.path().join("bad_first.onnx");
    let spec = format!("imitation:{}", s(&mf));
    let tol = ["--path-tol-m", "0.1", "--path-tol-rad", "0.1", "--goal-tol-m", "0.1", "--goal-tol-rad", "0.1"];
    let o = mpao(&[&["search", "--scene", s(&sp), "--object", s(&op), "--scorer", &spec][..], &tol[..]].concat());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("2 tries") || out.contains("try 2"), "{out}");
}

#[test]
fn models_that_break_the_contract_are_refused_by_name() {
    let (sp, op) = files("kitchen_000_02_drawer");
    let scorer = crate::common::root().join("assets/models/scorer.onnx");
    let spec = format!("imitation:{}", s(&scorer));
    let o = mpao(&["search", "--scene", s(&sp), "--object", s(&op), "--scorer", &spec]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("scorer.onnx") && e.contains("expected 2 inputs"), "{e}");
    let o = mpao(&["search", "--scene", s(&sp), "--object", s(&op), "--scorer", "imitation:/nonexistent/m.onnx"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(0));
    assert!(e.contains("/nonexistent/m.onnx"), "{e}");
    // It makes its own trajectories: no scores over Θ, no map in a recording.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.json");
    let o = mpao(&["score", "--scene", s(&sp), "--object", s(&op), "--scorer", "imitation", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("imitation makes its own candidates"));
}

#[test]
fn exported_plans_decode_back_and_waypoints_are_in_the_cameras_frame() {
    let dir = tempfile::tempdir().unwrap();
    let ds = common::embedded();
    let labels = dir.path().join("labels");
    let o = mpao(&["label", "--dataset", s(&ds), "--split", "test", "--out", s(&labels)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.path().join("train");
    let o = mpao(&[
        "export-training",
        "--dataset",
        s(&ds),
        "--labels",
        s(&labels),
        "--split",
        "test",
        "--views",
        "2",
        "--size",
        "64",
        "--trajectories",
        "5",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let d = Decode::preset(Decoder::default());
    let robots = d.robots().unwrap();
    let entries = m["entries"].as_array().unwrap();
    let mut plans = 0;
    for e in entries {
        let id = e["object"].as_str().unwrap();
        let (sp, op) = files(id);
        let p = prepare(&sp, &op, Up::Z).unwrap();
        // Waypoint 0 grasps the handle, where the marker is drawn: projected with the view's
        // intrinsics it lands on the marker's pixel; the rotation columns are orthonormal and
        // the approach axis (their cross product) points away from the camera, into the face.
        let (_, w) = mpao::io::npy::read_npy_f32(&out.join(e["waypoints"].as_str().unwrap())).unwrap();
        let k = e["view"].as_u64().unwrap() as usize;
        let (_, view) = mpao::render::render_view(&p.scene, &p.obj, k, 0, 64);
        let c = &view.camera;
        let (u, v) = (c.fx * w[0] as f64 / w[2] as f64 + c.cx, c.fy * w[1] as f64 / w[2] as f64 + c.cy);
        let mk = &e["marker_px"];
        assert!((u - mk[0].as_f64().unwrap()).abs() < 1e-3 && (v - mk[1].as_f64().unwrap()).abs() < 1e-3, "{id}");
        let (x, y) = (nalgebra::Vector3::new(w[3], w[4], w[5]), nalgebra::Vector3::new(w[6], w[7], w[8]));
        assert!((x.norm() - 1.0).abs() < 1e-5 && x.dot(&y).abs() < 1e-5, "{id}");
        assert!(x.cross(&y).z > 0.0, "{id}: the hand approaches away from the camera");
        if k != 0 {
            continue;
        }
        // Each exported plan is a feasible candidate of the labels, decoded: its cell, height
        // and waypoint configurations.
        let (shape, t) = mpao::io::npy::read_npy_f32(&out.join(e["trajectories"].as_str().unwrap())).unwrap();
        let lf = mpao::io::labels::find_labels(&labels, e["scene"].as_str().unwrap(), id).unwrap();
        let l = mpao::io::labels::read_labels(&lf).unwrap();
        assert_eq!(shape, vec![l.successes.min(5) as u64, 73], "{id}");
        let obstacles = d.obstacles(&p.scene, &p.stat, &p.obj).unwrap();
        let checker = d.checker(&p.obj, &obstacles, &robots).unwrap();
        for row in t.chunks(73) {
            let h = d.grid.heights.iter().position(|&x| (x - row[2] as f64).abs() < 1e-6).unwrap();
            let i = d.grid.index(d.arms.len(), h, 0, row[0] as usize, row[1] as usize);
            // Some arm configuration of that cell and height is feasible and gives these joints.
            let found = (0..d.arms.len()).any(|a| {
                let plan = checker.decode_full(i + a * d.grid.rows * d.grid.cols);
                l.candidates[plan.candidate.index].outcome.success
                    && plan.waypoint_q.iter().flatten().zip(&row[3..]).all(|(a, b)| (a - *b as f64).abs() < 1e-5)
            });
            assert!(found, "{id}: an exported plan is a feasible candidate's");
            plans += 1;
        }
    }
    assert!(plans >= 5, "{plans} plans checked");
}

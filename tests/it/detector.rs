//! The face and handle detector (`mpao detect`, `mpao::detect`): the shipped model matches its
//! card and runs in tract as in onnxruntime (the oracle venv of tests/it/learned.rs); its
//! detections lift to the true parts of embedded objects it never saw in training; its training
//! data puts the marked handle where the image's red marker is; bad models are refused by name.

use mpao::detect::{Detector, targets};
use mpao::render::{fit_view, input_tensor, render_view};

use crate::common;
use common::{mpao, s};

fn embedded_prepared(name: &str) -> mpao::pipeline::Prepared {
    let ds = common::embedded();
    let scene = name.split('_').take(2).collect::<Vec<_>>().join("_");
    mpao::pipeline::prepare(
        &ds.join(&scene).join("scene.obj"),
        &ds.join(&scene).join("objects").join(format!("{name}.json")),
        mpao::io::scene_mesh::Up::Z,
    )
    .unwrap()
}

/// One embedded object per family (the embedded dataset is not the detector's training data).
const OBJECTS: [&str; 4] =
    ["kitchen_000_02_drawer", "bathroom_002_02_vanity_door", "kitchen_000_06_dishwasher", "bathroom_002_00_toilet_lid"];

#[test]
fn shipped_detector_matches_its_card_and_onnxruntime() {
    let root = crate::common::root();
    let model = root.join("assets/models/detector.onnx");
    let bytes = std::fs::read(&model).unwrap();
    let card: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("assets/models/detector.json")).unwrap()).unwrap();
    assert_eq!(card["bytes"].as_u64(), Some(bytes.len() as u64));
    // The digest by Python's hashlib (the oracle venv's), not by code of ours.
    let o = std::process::Command::new(common::onnx_python())
        .args(["-c", "import hashlib, sys; print(hashlib.sha256(open(sys.argv[1], 'rb').read()).hexdigest())"])
        .arg(&model)
        .output()
        .unwrap();
    let digest = String::from_utf8(o.stdout).unwrap().trim().to_string();
    assert_eq!(card["sha256"].as_str(), Some(digest.as_str()));
    assert!(bytes.len() <= 50 << 20, "the shipped model is over 50 MB");
    let det = Detector::shipped().unwrap();
    assert_eq!(card["input"]["shape"][2].as_u64(), Some(det.size as u64));
    let dir = tempfile::tempdir().unwrap();
    for name in OBJECTS {
        let p = embedded_prepared(name);
        let (_, view) = render_view(&p.scene, &p.obj, 0, 0, 640);
        let x = input_tensor(&fit_view(&view, det.size));
        let ours = det.run(&x).unwrap();
        let inp = dir.path().join(format!("{name}.npy"));
        let side = det.size as u64;
        mpao::io::npy::write_npy_f32(&inp, &[1, 4, side, side], &x).unwrap();
        let out = common::onnx_oracle("onnx_scorer.py", &["run", s(&model), s(&inp)]);
        let theirs: Vec<f32> = String::from_utf8(out.stdout).unwrap().lines().map(|l| l.parse().unwrap()).collect();
        assert_eq!(ours.len(), theirs.len(), "{name}");
        let worst = ours.iter().zip(&theirs).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst <= 1e-3, "{name}: tract and onnxruntime differ by {worst}");
    }
}

/// `mpao render` → `mpao detect --marker` → `mpao lift`: the lifted part is the marked object,
/// its handle within 5 cm of the truth, for one object of each family. A lid is the hardest (a model
/// trained without lid oversampling found none): where no face is under the marker, no other
/// face may stand in for it — `detect --marker` exits 3.
#[test]
fn detected_faces_lift_to_the_marked_objects() {
    let dir = tempfile::tempdir().unwrap();
    let ds = common::embedded();
    let mut handle_errors = Vec::new();
    for name in OBJECTS {
        let scene = name.split('_').take(2).collect::<Vec<_>>().join("_");
        let (sc, ob) =
            (ds.join(&scene).join("scene.obj"), ds.join(&scene).join("objects").join(format!("{name}.json")));
        let out = dir.path().join(name);
        let o = mpao(&["render", "--scene", s(&sc), "--object", s(&ob), "--size", "960", "--out", s(&out)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let views = out.join(format!("{name}.views.json"));
        let dets = out.join("det");
        let o = mpao(&["detect", "--view", s(&views), "--marker", "--out", s(&dets)]);
        if name.ends_with("lid") && o.status.code() == Some(3) {
            assert!(String::from_utf8_lossy(&o.stderr).contains("no face detected under the marker"));
            assert!(!dets.exists(), "{name}: nothing written");
            continue;
        }
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let files: Vec<_> = std::fs::read_dir(&dets).unwrap().map(|e| e.unwrap().path()).collect();
        assert_eq!(files.len(), 1, "{name}: --marker keeps one face");
        let a = mpao::io::annotation::load_annotation(&files[0]).unwrap();
        let info = a.detection.as_ref().expect("a detection says so");
        assert!(info.score >= mpao::detect::CENTRE_THRESHOLD && info.marked > 0.5, "{name}: {info:?}");
        let lifted = out.join("lifted.json");
        let o = mpao(&["lift", "--view", s(&views), "--annotation", s(&files[0]), "--out", s(&lifted)]);
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let got = mpao::io::object::load_object(&lifted).unwrap();
        let truth = mpao::io::object::load_object(&ob).unwrap();
        assert_eq!(got.articulation.family(), truth.articulation.family(), "{name}");
        let e = (got.handle.point - truth.handle.point).norm();
        handle_errors.push(e);
        assert!(e < 0.05, "{name}: handle {e:.3} m off");
        if name == OBJECTS[0] {
            // A detection's annotation draws on its view as a person's does.
            let rec = out.join("inspect.rrd");
            let o = mpao(&[
                "inspect",
                "--scene",
                s(&sc),
                "--object",
                s(&lifted),
                "--view",
                s(&views),
                "--annotation",
                s(&files[0]),
                "--out",
                s(&rec),
            ]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
    }
    eprintln!("handle errors (m): {handle_errors:?}");
}

/// Without --marker every face the view shows comes back: a drawer stack shows more than one.
#[test]
fn without_marker_every_face_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let ds = common::embedded();
    let sc = ds.join("kitchen_000/scene.obj");
    let ob = ds.join("kitchen_000/objects/kitchen_000_02_drawer.json");
    let o = mpao(&["render", "--scene", s(&sc), "--object", s(&ob), "--size", "512", "--out", s(dir.path())]);
    assert!(o.status.success());
    let views = dir.path().join("kitchen_000_02_drawer.views.json");
    let o = mpao(&["detect", "--view", s(&views), "--out", s(&dir.path().join("all"))]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p = embedded_prepared("kitchen_000_02_drawer");
    let (_, v) = render_view(&p.scene, &p.obj, 0, 0, 512);
    let objects: Vec<_> = std::fs::read_dir(ds.join("kitchen_000/objects"))
        .unwrap()
        .map(|e| mpao::io::object::load_object(&e.unwrap().path()).unwrap())
        .collect();
    let truth = targets(&v.camera, &v.depth, &objects, &p.obj.id);
    // The written annotations, as detections, against the true parts of the view.
    let dets: Vec<mpao::detect::Detection> = std::fs::read_dir(dir.path().join("all"))
        .unwrap()
        .map(|e| {
            let a = mpao::io::annotation::load_annotation(&e.unwrap().path()).unwrap();
            let info = a.detection.unwrap();
            mpao::detect::Detection {
                score: info.score,
                family: a.part.articulation.unwrap().family(),
                marked: info.marked,
                face: a.part.face,
                handle: a.part.handle,
            }
        })
        .collect();
    let m = mpao::detect::matches(&dets, &truth);
    assert!(truth.len() >= 2, "{} parts in view", truth.len());
    assert!(m.found + 1 >= m.parts && m.on_part == m.detections, "{m:?}");
    assert_eq!(m.marker_right, Some(true), "{m:?}");
}

/// The training data's marked part: its handle is where the image's red marker is (the
/// tensor's red pixels), so the export's coordinates are the image's.
#[test]
fn exported_targets_put_the_marked_handle_under_the_marker() {
    let dir = tempfile::tempdir().unwrap();
    let ds = common::kitchen_000_dataset(dir.path(), &["kitchen_000_02_drawer", "kitchen_000_06_dishwasher"]);
    let out = dir.path().join("det");
    let o = mpao(&[
        "export-detection",
        "--dataset",
        s(&ds),
        "--split",
        "all",
        "--views",
        "2",
        "--size",
        "128",
        "--render",
        "256",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap();
    let scene = &index["scenes"][0];
    let (shape, x) = mpao::io::npy::read_npy_f32(&out.join(scene["inputs"].as_str().unwrap())).unwrap();
    assert_eq!(shape, [4, 4, 128, 128]);
    let n = 128 * 128;
    for (i, v) in scene["views"].as_array().unwrap().iter().enumerate() {
        let img = &x[i * 4 * n..(i + 1) * 4 * n];
        let red: Vec<(f64, f64)> = (0..n)
            .filter(|&p| img[p] > 0.95 && img[n + p] < 0.05 && img[2 * n + p] < 0.05)
            .map(|p| ((p % 128) as f64 + 0.5, (p / 128) as f64 + 0.5))
            .collect();
        assert!(red.len() >= 4, "view {i}: the marker is drawn");
        let (mx, my) = red.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0 / red.len() as f64, a.1 + p.1 / red.len() as f64));
        let parts = v["parts"].as_array().unwrap();
        let m: Vec<_> = parts.iter().filter(|p| p["marked"].as_f64() == Some(1.0)).collect();
        assert_eq!(m.len(), 1, "view {i}: one marked part");
        let h = &m[0]["handle"];
        let (hx, hy) = (
            (h[0][0].as_f64().unwrap() + h[1][0].as_f64().unwrap()) / 2.0,
            (h[0][1].as_f64().unwrap() + h[1][1].as_f64().unwrap()) / 2.0,
        );
        assert!((hx - mx).hypot(hy - my) < 1.5, "view {i}: marker at ({mx:.1}, {my:.1}), handle at ({hx:.1}, {hy:.1})");
    }
}

#[test]
fn bad_models_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let ds = common::embedded();
    let (sc, ob) = (ds.join("kitchen_000/scene.obj"), ds.join("kitchen_000/objects/kitchen_000_02_drawer.json"));
    assert!(mpao(&["render", "--scene", s(&sc), "--object", s(&ob), "--out", s(dir.path())]).status.success());
    let views = dir.path().join("kitchen_000_02_drawer.views.json");
    let junk = dir.path().join("junk.onnx");
    std::fs::write(&junk, b"not a model").unwrap();
    let scorer = crate::common::root().join("assets/models/scorer.onnx");
    for (model, why) in [(junk.as_path(), "not a readable ONNX model"), (scorer.as_path(), "output shape")] {
        let o = mpao(&["detect", "--view", s(&views), "--model", s(model), "--out", s(&dir.path().join("x"))]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(s(model)) && err.contains(why), "{err}");
    }
    let o = mpao(&["detect", "--view", s(&dir.path().join("missing.json")), "--out", s(&dir.path().join("x"))]);
    assert_eq!(o.status.code(), Some(1));
    let o = mpao(&["lift-eval", "--dataset", s(&dir.path().join("none")), "--detector", "tflite"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `lift-eval --detector onnx`: one row per type from the detector's annotations, each object's
/// detection and errors on record.
#[test]
fn lift_eval_measures_the_detector() {
    let dir = tempfile::tempdir().unwrap();
    let ds = common::kitchen_000_dataset(dir.path(), &["kitchen_000_02_drawer", "kitchen_000_06_dishwasher"]);
    let out = dir.path().join("lift_eval.json");
    let o = mpao(&["lift-eval", "--dataset", s(&ds), "--detector", "onnx", "--size", "640", "--out", s(&out)]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("annotations from the detector") && stdout.contains("waypoint mm"), "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let rows = v["table"].as_array().unwrap();
    assert!(rows.iter().all(|r| r["source"] == "detector"), "{rows:?}");
    let all = rows.iter().find(|r| r["type"] == "all").expect("an all row");
    assert_eq!(all["objects"], 2);
    assert_eq!(all["failed"], 0, "{all}");
    assert!(all["max_waypoint_m"].as_f64().unwrap() < 0.05, "{all}");
    for rec in v["objects"].as_array().unwrap() {
        assert!(rec["detection"]["face"].is_array() && rec["error"]["waypoint"].is_number(), "{rec}");
    }
}

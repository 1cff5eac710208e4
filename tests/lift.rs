//! 2D → 3D lifting: the round trip on rendered views of generated objects (true corners and
//! handle projected, pixel noise, lifted, compared with the truth), and `mpao lift` on files.

use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::lift::{lift_error, project_annotation, round_trip};
use mpao::search::eval::median;
use rand::SeedableRng;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

mod common;
use common::embedded;

#[test]
fn round_trip_within_a_centimetre_and_two_degrees() {
    let (m, root) = load_manifest(&embedded()).unwrap();
    let mut errs: BTreeMap<mpao::object::Family, Vec<(f64, f64, f64)>> = BTreeMap::new();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    // The val and test splits: every articulation type.
    for s in m.scenes.iter().filter(|s| s.split != mpao::split::Split::Train) {
        let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
        for o in &s.objects {
            let truth = load_object(&root.join(o)).unwrap();
            let (_, view) = mpao::render::render_view(&scene, &truth, 0, 0, 960);
            let (_, _, e) = round_trip(&view.camera, &view.depth, &truth, 1.5, &mut rng)
                .unwrap_or_else(|e| panic!("{}: {e}", truth.id));
            errs.entry(truth.articulation.family()).or_default().push((e.corner, e.handle, e.normal));
        }
    }
    assert!(errs.len() >= 3, "{:?}", errs.keys());
    for (fam, v) in &errs {
        let col = |k: usize| median(&v.iter().map(|e| [e.0, e.1, e.2][k]).collect::<Vec<_>>()).unwrap();
        let (c, h, n) = (col(0), col(1), col(2));
        assert!(c <= 0.01 && h <= 0.01 && n <= 2f64.to_radians(), "{fam}: corner {c} m, handle {h} m, normal {n} rad");
    }
}

#[test]
fn lift_command_reads_a_rendered_view_and_names_bad_annotations() {
    let dir = tempfile::tempdir().unwrap();
    let root = embedded();
    let scene = root.join("kitchen_000/scene.obj");
    let object = root.join("kitchen_000/objects/kitchen_000_03_cabinet_door.json");
    let views = dir.path().join("views");
    let mpao = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_mpao")).args(args).output().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let o = mpao(&["render", "--scene", &s(&scene), "--object", &s(&object), "--out", &s(&views), "--size", "640"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let index = views.join("kitchen_000_03_cabinet_door.views.json");
    // The annotation: the true points as the camera of the file sees them (the camera is read
    // back from the file, so a wrong camera convention in render or lift fails here).
    let (cam, _) = mpao::io::annotation::load_camera(&index, 0).unwrap();
    let truth = load_object(&object).unwrap();
    let (face, handle) = project_annotation(&cam, &truth).unwrap();
    let ann = |face: serde_json::Value, articulation: Option<&str>| {
        let mut a = serde_json::json!({
            "format": "mpao.annotation", "version": 1, "width": 640, "height": 640,
            "id": "door", "scene": "kitchen_000", "face": face, "handle": handle,
        });
        if let Some(t) = articulation {
            a["articulation"] = t.into();
        }
        a
    };
    let write = |name: &str, v: &serde_json::Value| {
        let p = dir.path().join(name);
        std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
        p
    };
    let good = write("good.json", &ann(serde_json::json!([face[1], face[3], face[0], face[2]]), None));
    let out = dir.path().join("door.json");
    let report = dir.path().join("report.json");
    let o =
        mpao(&["lift", "--view", &s(&index), "--annotation", &s(&good), "--out", &s(&out), "--report", &s(&report)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lifted = load_object(&out).unwrap();
    // Type guessed: a door hinged on the side away from its handle.
    assert_eq!(lifted.articulation, truth.articulation);
    let e = lift_error(&lifted, &truth);
    assert!(e.corner < 0.005 && e.handle < 0.01 && e.normal < 0.01, "{e:?}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert!(r["fit_residual"].as_f64().unwrap() < 0.002 && r["corner_reprojection"].as_f64().unwrap() < 0.5, "{r}");
    assert_eq!(r["guessed_type"], true);

    // `check` with the view: the lifted object passes the depth and reprojection checks; the
    // same object moved 5 cm off the face fails them.
    let check = |obj: &Path| {
        mpao(&[
            "check",
            "--scene",
            &s(&scene),
            "--object",
            &s(obj),
            "--view",
            &s(&index),
            "--annotation",
            &s(&good),
            "--json",
        ])
    };
    let o = check(&out);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = v["checks"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    for n in ["depth_fit", "corners_on_depth", "reprojection", "handle_reprojection"] {
        let c = v["checks"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == n)
            .unwrap_or_else(|| panic!("{n} in {names:?}"));
        assert_eq!(c["verdict"], "pass", "{c}");
    }
    let mut moved: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let n = truth.normal();
    for k in 0..4 {
        for (i, d) in [n.x, n.y, n.z].iter().enumerate() {
            let x = moved["face"][k][i].as_f64().unwrap();
            moved["face"][k][i] = (x + 0.05 * d).into();
        }
    }
    let moved_path = write("moved.json", &moved);
    let o = check(&moved_path);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(o.status.code(), Some(4), "{v}");
    let fit = v["checks"].as_array().unwrap().iter().find(|c| c["name"] == "depth_fit").unwrap();
    assert_eq!(fit["verdict"], "fail", "{fit}");

    // Bad input: named, exit 1, nothing written.
    let three = write("three.json", &ann(serde_json::json!([face[0], face[1], face[2]]), None));
    let outside = write("outside.json", &ann(serde_json::json!([face[0], face[1], face[2], [700.0, 10.0]]), None));
    let bad_type = write("badtype.json", &ann(serde_json::json!(face), Some("sliding")));
    let wrong_size = write("size.json", &{
        let mut a = ann(serde_json::json!(face), None);
        a["width"] = 320.into();
        a
    });
    for (p, says) in [(&three, "face"), (&outside, "outside"), (&bad_type, "sliding"), (&wrong_size, "640")] {
        let bad_out = dir.path().join("bad.json");
        let o = mpao(&["lift", "--view", &s(&index), "--annotation", &s(p), "--out", &s(&bad_out)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(p.file_name().unwrap().to_str().unwrap()) && err.contains(says), "{err}");
        assert!(!bad_out.exists());
    }
}

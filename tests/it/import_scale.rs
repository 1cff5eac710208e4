//! `mpao import-scale` on task lists written in the Scale format the paper's release uses
//! (fixtures made here, not copied from the release): handles matched to faces by containment,
//! malformed tasks reported per task without stopping, and lifting where cameras are given.

use mpao::io::object::load_object;
use mpao::lift::{lift_error, project_annotation};
use serde_json::{Value, json};
use std::path::Path;

use crate::common;
use common::mpao;

fn poly(label: &str, kind: &str, uuid: &str, pts: &[[f64; 2]]) -> Value {
    let v: Vec<Value> = pts.iter().map(|p| json!({"x": p[0], "y": p[1]})).collect();
    json!({"label": label, "type": kind, "uuid": uuid, "vertices": v, "attributes": {}})
}

fn task(filename: &str, anns: Vec<Value>) -> Value {
    json!({"task_id": "t", "status": "completed", "created_at": "2022-01-01", "params": {"x": 1},
        "metadata": {"filename": filename}, "response": {"annotations": anns}})
}

fn face(uuid: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Value {
    // Clicked in a scrambled order.
    poly("compartment faces", "polygon", uuid, &[[x1, y1], [x0, y0], [x1, y0], [x0, y1]])
}

fn line(uuid: &str, a: [f64; 2], b: [f64; 2]) -> Value {
    poly("Handle", "line", uuid, &[a, b])
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn handles_go_to_the_faces_containing_them_and_bad_tasks_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let tasks = json!([
        task(
            "sceneA_cent_2.png",
            vec![
                face("big", 100.0, 100.0, 900.0, 900.0),
                face("small", 200.0, 200.0, 400.0, 400.0), // nested in "big"
                face("side", 1000.0, 100.0, 1400.0, 900.0),
                face("bare", 1500.0, 100.0, 1800.0, 500.0),       // no handle
                line("h_small", [250.0, 300.0], [350.0, 300.0]),  // both ends in small (and big)
                line("h_big", [600.0, 800.0], [700.0, 800.0]),    // both in big only
                line("h_side", [1350.0, 500.0], [1450.0, 500.0]), // one end in side
                line("h_none", [10.0, 1900.0], [50.0, 1900.0]),   // in no face
                face("wide", 100.0, 1000.0, 900.0, 1400.0),
                face("notch", 150.0, 1050.0, 300.0, 1200.0), // smaller, inside "wide"
                line("h_wide", [200.0, 1100.0], [600.0, 1100.0]), // both ends in wide, one in notch
                poly("Shelf", "polygon", "other", &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), // ignored label
            ]
        ),
        task(
            "sceneB_top_0.png",
            vec![
                poly("compartment faces", "polygon", "tri", &[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]),
                face("out", 1800.0, 100.0, 1990.0, 300.0),
                poly("compartment faces", "polygon", "novert", &[]),
                json!({"label": "compartment faces", "type": "polygon", "uuid": "nov"}),
                poly("Handle", "line", "long", &[[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]),
                face("ok", 300.0, 300.0, 600.0, 900.0),
                line("h_ok", [350.0, 400.0], [350.0, 700.0]),
            ]
        ),
        json!({"response": {"annotations": []}}),              // no filename
        json!({"metadata": {"filename": "sceneC_bot_5.png"}}), // no response
    ]);
    let file = dir.path().join("scale_annotations_x.json");
    std::fs::write(&file, serde_json::to_string(&tasks).unwrap()).unwrap();
    let out = dir.path().join("imported");
    let o = mpao(&["import-scale", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = read(&out.join("summary.json"));
    // Four tasks listed, two of them unreadable (counted, not dropped).
    assert_eq!((s["tasks"].as_u64(), s["unreadable_tasks"].as_u64()), (Some(4), Some(2)), "{s}");
    assert_eq!(s["images"], 2);
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.starts_with("4 tasks (2 unreadable; 2 images)"), "{said}");
    assert!(
        said.contains(
            "7 faces, 6 handles; 5 annotations written, 2 faces without handle, 1 handles matching no face; 7 problems"
        ),
        "{said}"
    );
    assert_eq!(s["faces"], 7); // big small side bare wide notch | ok
    assert_eq!(s["handles"], 6);
    assert_eq!(s["annotations_written"], 5);
    assert_eq!(s["faces_without_handle"], 2);
    assert_eq!(s["unmatched_handles"], 1);
    assert_eq!(s["lifted"], 0);
    let problems: Vec<String> = s["problems"].as_array().unwrap().iter().map(|p| p.to_string()).collect();
    for want in ["tri", "out", "novert", "\"nov\"", "long", "no metadata.filename", "no response.annotations"] {
        assert!(problems.iter().any(|p| p.contains(want)), "{want} not in {problems:?}");
    }
    assert_eq!(problems.len(), 7, "{problems:?}");
    assert!(s["without_handle"][0]["face"] == "bare" && s["unmatched"][0]["handle"] == "h_none", "{s}");
    // Which handle went where: by the annotation files.
    let ann = |stem: &str, k: usize| read(&out.join(stem).join(format!("{stem}_f{k}.annotation.json")));
    assert_eq!(ann("sceneA_cent_2", 0)["handle"], json!([[600.0, 800.0], [700.0, 800.0]]));
    assert_eq!(ann("sceneA_cent_2", 1)["handle"], json!([[250.0, 300.0], [350.0, 300.0]]));
    assert_eq!(ann("sceneA_cent_2", 2)["handle"], json!([[1350.0, 500.0], [1450.0, 500.0]]));
    // Both ends inside beats one end inside a smaller face.
    assert_eq!(ann("sceneA_cent_2", 4)["handle"], json!([[200.0, 1100.0], [600.0, 1100.0]]));
    let a = ann("sceneB_top_0", 0);
    assert_eq!(
        (a["scene"].as_str(), a["width"].as_u64(), a["image"].as_str()),
        (Some("sceneB"), Some(1920), Some("sceneB_top_0.png"))
    );
    assert!(a.get("articulation").is_none());
    // Not a list: an error naming the file.
    std::fs::write(&file, "{\"tasks\": []}").unwrap();
    let o = mpao(&["import-scale", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(1) && err.contains("scale_annotations_x.json"), "{err}");
}

#[test]
fn with_cameras_and_depth_every_face_is_lifted() {
    let dir = tempfile::tempdir().unwrap();
    let root = crate::common::root().join("assets/dataset");
    let scene = root.join("kitchen_000/scene.obj");
    let objects = ["kitchen_000_02_drawer", "kitchen_000_03_cabinet_door"];
    let views = dir.path().join("views");
    let mut tasks = Vec::new();
    let mut cams = serde_json::Map::new();
    let mut truths = Vec::new();
    for (i, o) in objects.iter().enumerate() {
        let object = root.join(format!("kitchen_000/objects/{o}.json"));
        let r = mpao(&[
            "render",
            "--scene",
            scene.to_str().unwrap(),
            "--object",
            object.to_str().unwrap(),
            "--out",
            views.to_str().unwrap(),
            "--size",
            "800",
        ]);
        assert!(r.status.success());
        let index = views.join(format!("{o}.views.json"));
        let v = read(&index)["views"][0].clone();
        let (cam, _) = mpao::io::annotation::load_camera(&index, 0).unwrap();
        let truth = load_object(&object).unwrap();
        let (f, h) = project_annotation(&cam, &truth).unwrap();
        let name = format!("kitchen_000_cent_{i}.png");
        tasks.push(task(
            &name,
            vec![poly("compartment faces", "polygon", "f", &[f[2], f[0], f[3], f[1]]), line("h", h[0], h[1])],
        ));
        let mut c = v.clone();
        c["depth"] = format!("views/{}", v["depth"].as_str().unwrap()).into();
        cams.insert(name, c);
        truths.push(truth);
    }
    let file = dir.path().join("scale.json");
    std::fs::write(&file, serde_json::to_string(&tasks).unwrap()).unwrap();
    let camf = dir.path().join("cameras.json");
    std::fs::write(
        &camf,
        serde_json::to_string(&json!({"format": "mpao.cameras", "version": 1, "images": cams})).unwrap(),
    )
    .unwrap();
    let out = dir.path().join("imported");
    let o = mpao(&[
        "import-scale",
        file.to_str().unwrap(),
        "--cameras",
        camf.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--width",
        "800",
        "--height",
        "800",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = read(&out.join("summary.json"));
    assert_eq!(s["lifted"], 2, "{s}");
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("handles matching no face; 2 lifted; 0 problems"), "{said}");
    for (i, truth) in truths.iter().enumerate() {
        let stem = format!("kitchen_000_cent_{i}");
        let lifted = load_object(&out.join(&stem).join(format!("{stem}_f0.object.json"))).unwrap();
        let e = lift_error(&lifted, truth);
        assert_eq!(lifted.articulation, truth.articulation, "{stem}: type guessed by aspect and handle");
        assert!(e.corner < 0.005 && e.handle < 0.01, "{stem}: {e:?}");
    }
}

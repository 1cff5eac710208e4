//! Dataset-scale labeling through the CLI: shards, merge, resume, bad objects, stats, plan.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mpao(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpao")).args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A copy of the embedded dataset (so tests may break files in it).
fn dataset_copy(dir: &Path) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/dataset");
    let dst = dir.join("ds");
    copy_dir(&src, &dst);
    dst
}

fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap().flatten() {
        let p = e.path();
        let t = dst.join(e.file_name());
        if p.is_dir() {
            copy_dir(&p, &t)
        } else {
            std::fs::copy(&p, &t).unwrap();
        }
    }
}

#[test]
fn shards_merge_resume_and_stats() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dataset_copy(dir.path());
    let out = dir.path().join("labels");
    let o = mpao(&["label", "--dataset", s(&ds), "--split", "test", "--shard", "1/2", "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Half done: merge names what is missing and fails.
    let m = mpao(&["merge", s(&out), "--dataset", s(&ds), "--split", "test"]);
    assert_eq!(m.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&m.stdout).contains("missing:"));
    let o = mpao(&["label", "--dataset", s(&ds), "--split", "test", "--shard", "2/2", "--out", s(&out)]);
    assert!(o.status.success());
    let m = mpao(&["merge", s(&out), "--dataset", s(&ds), "--split", "test"]);
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stdout));
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap();
    assert_eq!(index["missing"].as_array().unwrap().len(), 0);
    let n = index["objects"].as_array().unwrap().len();
    assert!(n >= 3);

    // Resume: everything is skipped; a truncated file is redone.
    let o = mpao(&["label", "--dataset", s(&ds), "--split", "test", "--out", s(&out)]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(&format!("labeled 0, already done {n}")),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let first = out.join(index["objects"][0]["labels"].as_str().unwrap());
    let full = std::fs::read(&first).unwrap();
    std::fs::write(&first, &full[..full.len() / 2]).unwrap();
    let o = mpao(&["label", "--dataset", s(&ds), "--split", "test", "--out", s(&out)]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("labeled 1,"), "{}", String::from_utf8_lossy(&o.stdout));
    // Deterministic: the same labels again (only the timing differs).
    let strip = |b: &[u8]| {
        let mut v: serde_json::Value = serde_json::from_slice(b).unwrap();
        v.as_object_mut().unwrap().remove("seconds");
        v
    };
    assert!(strip(&std::fs::read(&first).unwrap()) == strip(&full), "labels differ between runs");

    let st = mpao(&["stats", s(&out)]);
    assert!(st.status.success());
    let t = String::from_utf8_lossy(&st.stdout);
    assert!(t.contains("up_hinge") && t.contains("ik_failed"), "{t}");
    let st = mpao(&["stats", s(&out), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    let total: u64 = v.as_object().unwrap().values().map(|x| x["candidates"].as_u64().unwrap()).sum();
    assert_eq!(total, 7040 * n as u64);
}

#[test]
fn a_bad_object_is_recorded_and_the_batch_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dataset_copy(dir.path());
    let (m, _) = mpao::io::dataset::load_manifest(&ds).unwrap();
    let test_scene = m.scenes.iter().find(|x| x.split == "test").unwrap();
    let bad = ds.join(&test_scene.objects[0]);
    std::fs::write(&bad, "{ not json").unwrap();
    let out = dir.path().join("labels");
    let o = mpao(&["label", "--dataset", s(&ds), "--split", "test", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    let failures: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("failures.json")).unwrap()).unwrap();
    assert_eq!(failures.as_array().unwrap().len(), 1);
    assert!(failures[0]["error"].as_str().unwrap().contains(bad.file_name().unwrap().to_str().unwrap()));
    let done = String::from_utf8_lossy(&o.stdout);
    assert!(done.contains(&format!("labeled {}", test_scene.objects.len() - 1)), "{done}");
}

#[test]
fn single_object_label_and_plan() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/dataset");
    let (m, _) = mpao::io::dataset::load_manifest(&root).unwrap();
    let sc = &m.scenes[0];
    let drawer = sc.objects.iter().find(|o| o.contains("drawer")).unwrap();
    let (scene, obj) = (root.join(&sc.mesh), root.join(drawer));
    let out = dir.path().join("l.json");
    let o = mpao(&["label", "--scene", s(&scene), "--object", s(&obj), "--out", s(&out), "--threads", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = String::from_utf8_lossy(&o.stdout);
    assert!(t.contains("ik_failed") && t.contains("success"), "{t}");
    let l: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(l["candidates"].as_array().unwrap().len(), 7040);
    let ok = l["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["success"] == true)
        .expect("a drawer has feasible candidates");
    let i = ok["index"].as_u64().unwrap().to_string();
    let p = dir.path().join("p.json");
    let o = mpao(&["plan", "--scene", s(&scene), "--object", s(&obj), "--candidate", &i, "--out", s(&p)]);
    assert!(o.status.success());
    let plan: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    assert_eq!(plan["success"], true);
    assert_eq!(plan["waypoint_q"].as_array().unwrap().len(), 10);
    let steps = plan["steps"].as_array().unwrap();
    assert!(steps.len() > 10 && steps.iter().all(|st| st["collisions"].as_array().unwrap().is_empty()));
    assert_eq!(plan["base_pose"].as_array().unwrap().len(), 4);
    let o = mpao(&["plan", "--scene", s(&scene), "--object", s(&obj), "--candidate", "99999", "--out", s(&p)]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn the_grid_is_configurable() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/dataset");
    let (m, _) = mpao::io::dataset::load_manifest(&root).unwrap();
    let sc = &m.scenes[0];
    let (scene, obj) = (root.join(&sc.mesh), root.join(&sc.objects[2]));
    let out = dir.path().join("l.json");
    let o = mpao(&[
        "label",
        "--scene",
        s(&scene),
        "--object",
        s(&obj),
        "--out",
        s(&out),
        "--heights",
        "0.5,1.0",
        "--grid-rows",
        "3",
        "--grid-cols",
        "4",
        "--grid-spacing",
        "0.2",
        "--grid-offset",
        "0.4",
        "--yaw-offset",
        "-0.1",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let l: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(l["candidates"].as_array().unwrap().len(), 2 * 10 * 3 * 4);
    assert_eq!(l["grid"]["heights"], serde_json::json!([0.5, 1.0]));
    let last = &l["candidates"][2 * 10 * 3 * 4 - 1];
    assert_eq!((last["height"].as_u64(), last["row"].as_u64(), last["col"].as_u64()), (Some(1), Some(2), Some(3)));
    let o = mpao(&["label", "--scene", s(&scene), "--object", s(&obj), "--out", s(&out), "--heights", "7"]);
    assert_eq!(o.status.code(), Some(1));
}

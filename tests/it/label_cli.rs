//! Dataset-scale labeling through the CLI: shards, merge, resume, bad objects, stats, plan.

use std::path::{Path, PathBuf};

use crate::common;
use common::{copy_dir, mpao, s};

/// A copy of the embedded dataset (so tests may break files in it).
fn dataset_copy(dir: &Path) -> PathBuf {
    let src = crate::common::root().join("assets/dataset");
    let dst = dir.join("ds");
    copy_dir(&src, &dst);
    dst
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
    assert!(first.to_str().unwrap().ends_with(".labels.parquet"), "{}", first.display());
    let read = |p: &Path| {
        let mut l = mpao::io::labels::read_labels(p).unwrap();
        l.seconds = 0.0;
        l
    };
    let again = read(&first);
    std::fs::write(&first, &full).unwrap();
    assert!(read(&first) == again, "labels differ between runs");

    let st = mpao(&["stats", s(&out)]);
    assert!(st.status.success());
    let t = String::from_utf8_lossy(&st.stdout);
    assert!(t.contains("up_hinge") && t.contains("ik_failed"), "{t}");
    let st = mpao(&["stats", s(&out), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    let total: u64 = v.as_object().unwrap().values().map(|x| x["candidates"].as_u64().unwrap()).sum();
    assert_eq!(total, 7040 * n as u64);
    // --detail reads every candidate: one furthest reason per unsolved object, every deviation
    // failure measured.
    let st = mpao(&["stats", s(&out), "--json", "--detail"]);
    assert!(st.status.success());
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    for (family, t) in v.as_object().unwrap() {
        let d = &t["detail"];
        let unsolved = t["objects"].as_u64().unwrap() - t["objects_with_a_feasible_candidate"].as_u64().unwrap();
        let furthest: u64 =
            d["unsolved_by_furthest_reason"].as_object().unwrap().values().map(|x| x.as_u64().unwrap()).sum();
        assert_eq!(furthest, unsolved, "{family}");
        assert_eq!(d["deviation_failures"], t["reasons"]["deviation"], "{family}");
        if t["reasons"]["deviation"].as_u64().unwrap() > 0 {
            assert!(d["deviation_rotation_rad"]["median"].as_f64().unwrap() > 0.0);
        }
    }
}

#[test]
fn parquet_labels_hold_the_json_content_and_bad_files_are_named() {
    // One object labelled as JSON and as Parquet: the Parquet rows read back to the same labels
    // (every outcome, reason and failure detail), and its columns are typed.
    let dir = tempfile::tempdir().unwrap();
    let root = crate::common::root().join("assets/dataset");
    let (m, _) = mpao::io::dataset::load_manifest(&root).unwrap();
    let sc = &m.scenes[0];
    let (scene, obj) = (root.join(&sc.mesh), root.join(&sc.objects[0]));
    let (j, p) = (dir.path().join("o.labels.json"), dir.path().join("o.labels.parquet"));
    for out in [&j, &p] {
        let o = mpao(&["label", "--scene", s(&scene), "--object", s(&obj), "--out", s(out)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // Any other name is refused before labelling (it would be a file no command finds).
    let txt = dir.path().join("y.txt");
    let o = mpao(&["label", "--scene", s(&scene), "--object", s(&obj), "--out", s(&txt)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(2) && err.contains("y.txt") && err.contains(".labels.parquet"), "{err}");
    assert!(!txt.exists());
    let text = std::fs::read_to_string(&j).unwrap();
    assert!(text.starts_with("{\"format\":\"mpao.labels\""), "JSON as before");
    let (a, b) = (mpao::io::labels::read_labels(&j).unwrap(), mpao::io::labels::read_labels(&p).unwrap());
    // serde_json parses floats to within an ulp, Parquet stores them bit for bit: compare the
    // JSON read-back with a relative tolerance, everything else exactly.
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-14 * x.abs().max(1.0);
    assert_eq!((a.object.as_str(), &a.counts, a.successes), (b.object.as_str(), &b.counts, b.successes));
    for (x, y) in a.candidates.iter().zip(&b.candidates) {
        let (ox, oy) = (&x.outcome, &y.outcome);
        assert_eq!(
            (x.index, ox.success, ox.states, ox.reason_name()),
            (y.index, oy.success, oy.states, oy.reason_name())
        );
        for (u, v) in [
            (ox.max_translation, oy.max_translation),
            (ox.max_rotation, oy.max_rotation),
            (ox.progress, oy.progress),
            (x.base[2], y.base[2]),
        ] {
            assert!(close(u, v), "candidate {}: {u} vs {v}", x.index.index);
        }
        let (fx, fy) = (serde_json::to_value(&ox.failure).unwrap(), serde_json::to_value(&oy.failure).unwrap());
        assert_eq!(fx["reason"], fy["reason"]);
        assert_eq!(fx.get("link"), fy.get("link"));
        assert_eq!(fx.get("waypoint"), fy.get("waypoint"));
        assert_eq!(fx.get("step"), fy.get("step"));
    }
    assert!(a.candidates.iter().any(|c| c.outcome.failure.is_some()));
    let kinds: std::collections::BTreeSet<_> = a.candidates.iter().map(|c| c.outcome.reason_name()).collect();
    assert!(kinds.len() >= 3, "{kinds:?}");
    let batch = mpao::io::labels::to_record_batch(&a);
    assert_eq!(batch.num_rows(), 7040);
    assert_eq!(batch.schema().field_with_name("fail_waypoint").unwrap().data_type(), &arrow_schema::DataType::UInt32);
    assert!(std::fs::metadata(&p).unwrap().len() * 10 <= std::fs::metadata(&j).unwrap().len(), "Parquet ≥ 10× smaller");

    // Broken files: a truncated one, a foreign Parquet file, another version.
    let bytes = std::fs::read(&p).unwrap();
    let cut = dir.path().join("cut.labels.parquet");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let e = mpao::io::labels::read_labels(&cut).unwrap_err().to_string();
    assert!(e.contains("cut.labels.parquet"), "{e}");
    let v2 = dir.path().join("v2.labels.json");
    std::fs::write(&v2, text.replacen("\"version\":1", "\"version\":2", 1)).unwrap();
    let e = mpao::io::labels::read_labels(&v2).unwrap_err().to_string();
    assert!(e.contains("v2.labels.json") && e.contains("version 2 is not supported"), "{e}");
    // stats names each bad file, counts the good ones and exits 1.
    let o = mpao(&["stats", s(dir.path()), "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("cut.labels.parquet") && err.contains("v2.labels.json"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let total: u64 = v.as_object().unwrap().values().map(|x| x["objects"].as_u64().unwrap()).sum();
    assert_eq!(total, 2, "the JSON and Parquet files of the object still count");
}

#[test]
fn labels_round_trip_bit_for_bit_as_parquet_and_json() {
    use mpao::feasibility::{CheckOptions, Checker};
    let dir = tempfile::tempdir().unwrap();
    let root = crate::common::root().join("assets/dataset");
    let (m, _) = mpao::io::dataset::load_manifest(&root).unwrap();
    let sc = &m.scenes[0];
    let (scene, _) = mpao::io::scene_mesh::load_scene(&root.join(&sc.mesh), mpao::io::scene_mesh::Up::Z).unwrap();
    let grid = mpao::candidates::GridSpec::default();
    let robots = mpao::io::robot::panda_robots(&grid.heights).unwrap();
    let arms = mpao::candidates::ArmConfigs::embedded().configs;
    // A drawer (successes and several failure reasons) and a door.
    for o in [
        sc.objects.iter().find(|o| o.contains("drawer")).unwrap(),
        sc.objects.iter().find(|o| o.contains("door")).unwrap(),
    ] {
        let obj = mpao::io::object::load_object(&root.join(o)).unwrap();
        let stat = scene.without_part(&obj).unwrap();
        let c = Checker::new(&obj, &stat, &robots, &arms, &grid, CheckOptions::default()).unwrap();
        let l = mpao::labels::label_file(&c, mpao::labels::label_all(&c), 1.25);
        let p = dir.path().join(format!("{}.labels.parquet", obj.id));
        mpao::io::labels::write_labels(&p, &l).unwrap();
        assert!(mpao::io::labels::read_labels(&p).unwrap() == l, "{}: Parquet read-back differs", obj.id);
        // JSON too: floats are written shortest-round-trip and parsed back exactly.
        let j = dir.path().join(format!("{}.labels.json", obj.id));
        mpao::io::labels::write_labels(&j, &l).unwrap();
        assert!(mpao::io::labels::read_labels(&j).unwrap() == l, "{}: JSON read-back differs", obj.id);
        let reasons = mpao::io::labels::read_summary(&p).unwrap().reasons;
        assert_eq!(reasons, l.candidates.iter().map(|c| c.outcome.reason_name().to_string()).collect::<Vec<_>>());
    }
}

#[test]
fn a_bad_object_is_recorded_and_the_batch_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dataset_copy(dir.path());
    let (m, _) = mpao::io::dataset::load_manifest(&ds).unwrap();
    let test_scene = m.scenes.iter().find(|x| x.split == mpao::split::Split::Test).unwrap();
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

/// An object past `--item-timeout` is given up, recorded with the reason, and the batch goes
/// on to the next (here every object: no labelling finishes in a microsecond).
#[test]
fn objects_past_the_item_timeout_are_recorded_and_the_batch_goes_on() {
    let ds = crate::common::root().join("assets/dataset");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("labels");
    let o = mpao(&["label", "--dataset", s(&ds), "--split", "test", "--out", s(&out), "--item-timeout", "0.000001"]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    let failures: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("failures.json")).unwrap()).unwrap();
    let (m, _) = mpao::io::dataset::load_manifest(&ds).unwrap();
    let test_objects: usize =
        m.scenes.iter().filter(|x| x.split == mpao::split::Split::Test).map(|x| x.objects.len()).sum();
    assert_eq!(failures.as_array().unwrap().len(), test_objects);
    for f in failures.as_array().unwrap() {
        assert!(f["error"].as_str().unwrap().contains("took longer than"), "{f}");
    }
    assert!(mpao::io::labels::find_label_files(&out).is_empty());
    let bad = mpao(&["label", "--dataset", s(&ds), "--out", s(&out), "--item-timeout", "-1"]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn single_object_label_and_plan() {
    let dir = tempfile::tempdir().unwrap();
    let root = crate::common::root().join("assets/dataset");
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
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn the_grid_is_configurable() {
    let dir = tempfile::tempdir().unwrap();
    let root = crate::common::root().join("assets/dataset");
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
    assert_eq!(o.status.code(), Some(2));
    let o = mpao(&["label", "--scene", s(&scene), "--object", s(&obj), "--out", s(&out), "--lid-grid-offset", "nan"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--lid-grid-offset"));
}

#[test]
fn decoder_presets_label_as_the_library_options_say() {
    // `--decoder paper` is mpao 0.x's labeling (the 10 waypoints, capsules); the default is
    // `dense` (4 substeps, refinement, Franka's meshes). Both must equal labeling through the
    // library with those options, candidate by candidate.
    use mpao::feasibility::{CheckOptions, Checker};
    use mpao::io::robot::{CollisionGeometry, RobotSource, robots_for_heights};
    let dir = tempfile::tempdir().unwrap();
    let root = crate::common::root().join("assets/dataset");
    let (m, _) = mpao::io::dataset::load_manifest(&root).unwrap();
    let sc = &m.scenes[0];
    let o = sc.objects.iter().find(|o| o.contains("door")).unwrap();
    let (scene, _) = mpao::io::scene_mesh::load_scene(&root.join(&sc.mesh), mpao::io::scene_mesh::Up::Z).unwrap();
    let obj = mpao::io::object::load_object(&root.join(o)).unwrap();
    let stat = scene.without_part(&obj).unwrap();
    let arms = mpao::candidates::ArmConfigs::embedded().configs;
    let (mesh, object) = (root.join(&sc.mesh), root.join(o));
    let mut solved = Vec::new();
    // mpao 0.x's grid had no separate first row for toilet lids.
    let paper_grid = mpao::candidates::GridSpec { lid_offset: None, ..Default::default() };
    for (flags, opts, collision, grid) in [
        (vec!["--decoder", "paper"], CheckOptions::paper(), CollisionGeometry::Capsules, paper_grid),
        (vec![], CheckOptions::dense(), CollisionGeometry::Meshes, mpao::candidates::GridSpec::default()),
    ] {
        let out = dir.path().join("x.labels.parquet");
        let mut args = vec!["label", "--scene", s(&mesh), "--object", s(&object), "--out", s(&out)];
        args.extend(flags.iter());
        let r = mpao(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let cli = mpao::io::labels::read_labels(&out).unwrap();
        let robots = robots_for_heights(&RobotSource { collision, ..Default::default() }, &grid.heights).unwrap();
        let c = Checker::new(&obj, &stat, &robots, &arms, &grid, opts).unwrap();
        let lib = mpao::labels::label_file(&c, mpao::labels::label_all(&c), cli.seconds);
        if cli != lib {
            let diff = cli.candidates.iter().zip(&lib.candidates).filter(|(a, b)| a != b).count();
            let first = cli.candidates.iter().zip(&lib.candidates).find(|(a, b)| a != b);
            panic!(
                "{flags:?}: CLI labels differ from the library's: {diff} candidates, header equal {}; first {first:?}",
                cli.grid == lib.grid
                    && cli.arm_configs == lib.arm_configs
                    && cli.object == lib.object
                    && cli.counts == lib.counts
            );
        }
        solved.push(lib.successes);
    }
    assert!(solved[1] > solved[0], "dense {} vs paper {} successes", solved[1], solved[0]);
}

#[test]
fn toilet_lids_stand_closer_by_default_and_as_in_mpao_0x_with_the_paper_decoder() {
    // The default grid's first row lies 0.2 m in front of a lid's front edge (its opened tip is
    // out of reach from 0.3 m); `--decoder paper` keeps mpao 0.x's 0.3 m, and a drawer's grid
    // is the same with either.
    let dir = tempfile::tempdir().unwrap();
    let root = crate::common::root().join("assets/dataset");
    let (m, _) = mpao::io::dataset::load_manifest(&root).unwrap();
    let find = |kind: &str| {
        m.scenes
            .iter()
            .find_map(|sc| sc.objects.iter().find(|o| o.contains(kind)).map(|o| (root.join(&sc.mesh), root.join(o))))
    };
    for (kind, want) in [("toilet_lid", [0.2, 0.3]), ("drawer", [0.3, 0.3])] {
        let (mesh, object) = find(kind).unwrap();
        let obj = mpao::io::object::load_object(&object).unwrap();
        let (h, _) = mpao::candidates::GridSpec::directions(&obj);
        let face = obj.face[0].coords;
        for (flags, want) in [(vec![], want[0]), (vec!["--decoder", "paper"], want[1])] {
            let out = dir.path().join("x.labels.json");
            let mut args = vec!["label", "--scene", s(&mesh), "--object", s(&object), "--out", s(&out)];
            args.extend(flags.iter());
            let r = mpao(&args);
            assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
            let l = mpao::io::labels::read_labels(&out).unwrap();
            // Row 0's distance from the face plane along the approach direction, from the file.
            let c = l.candidates.iter().find(|c| c.index.row == 0).unwrap();
            let d = (nalgebra::Vector3::new(c.base[0], c.base[1], 0.0) - nalgebra::Vector3::new(face.x, face.y, 0.0))
                .dot(&h);
            assert!((d - want).abs() < 1e-9, "{kind} {flags:?}: row 0 at {d} m");
        }
    }
}

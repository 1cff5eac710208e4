//! `mpao check-trajectory` on constructed trajectories of an embedded drawer: a feasible plan's
//! configurations (on the path), the same moved 2 cm sideways (off the path by 2 cm at every
//! state), and a plan the method found colliding; a plan file re-checked gives the plan's own
//! outcome; bad files are named.

use crate::common;

use common::{mpao, s};
use mpao::io::labels::read_labels;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

fn drawer() -> (PathBuf, PathBuf) {
    let d = common::embedded();
    (d.join("bathroom_008/scene.obj"), d.join("bathroom_008/objects/bathroom_008_01_drawer.json"))
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// `check-trajectory` of `traj`: exit code, report.
fn check(traj: &Path, out: &Path) -> (i32, Value) {
    let (scene, obj) = drawer();
    let o = mpao(&[
        "check-trajectory",
        "--scene",
        s(&scene),
        "--object",
        s(&obj),
        "--trajectory",
        s(traj),
        "--out",
        s(out),
    ]);
    let code = o.status.code().unwrap();
    assert!(code == 0 || code == 3, "{}", String::from_utf8_lossy(&o.stderr));
    (code, read(out))
}

/// `mpao plan` of candidate `k`.
fn plan(k: usize, out: &Path) -> Value {
    let (scene, obj) = drawer();
    let o = mpao(&["plan", "--scene", s(&scene), "--object", s(&obj), "--candidate", &k.to_string(), "--out", s(out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    read(out)
}

/// The first candidate labelled `reason`.
fn first(dir: &Path, reason: &str) -> usize {
    let (scene, obj) = drawer();
    let labels = dir.join("d.labels.json");
    if !labels.is_file() {
        let o = mpao(&["label", "--scene", s(&scene), "--object", s(&obj), "--out", s(&labels)]);
        assert!(o.status.success());
    }
    let l = read_labels(&labels).unwrap();
    l.candidates.iter().position(|c| c.outcome.reason_name() == reason).unwrap()
}

/// An `mpao.trajectory` of a plan's targets, its base moved by `shift` (world, m).
fn trajectory(p: &Value, shift: [f64; 3], path: &Path) {
    let mut base = p["base_pose"].clone();
    for (i, d) in shift.iter().enumerate() {
        base[i][3] = json!(base[i][3].as_f64().unwrap() + d);
    }
    let t = json!({"format": "mpao.trajectory", "version": 1, "base_pose": base,
                   "column_height": p["column_height"], "q": p["target_q"]});
    std::fs::write(path, t.to_string()).unwrap();
}

#[test]
fn a_plan_on_the_path_is_feasible_and_two_centimetres_off_it_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let k = first(d, "success");
    let p = plan(k, &d.join("plan.json"));
    trajectory(&p, [0.0; 3], &d.join("on.json"));
    let (code, r) = check(&d.join("on.json"), &d.join("on.report.json"));
    assert_eq!(code, 0, "{r}");
    assert_eq!(r["success"], true);
    assert!(r["goal"]["translation"].as_f64().unwrap() < 0.01);
    assert!(r["deviation"]["max_translation"].as_f64().unwrap() < 0.01);
    assert_eq!(r["deviation"]["states_off_path"], 0);
    assert_eq!(r["collisions"]["states"], 0);
    assert_eq!(r["states"].as_u64().unwrap() as usize, r["steps"].as_array().unwrap().len());

    // The same configurations from a base 2 cm to the side (along the drawer's face, across
    // its motion): the hand is 2 cm off the handle's path at every state and at the goal.
    let obj = mpao::io::object::load_object(&drawer().1).unwrap();
    let u = obj.u().normalize();
    let shift = [0.02 * u.x, 0.02 * u.y, 0.02 * u.z];
    trajectory(&p, shift, &d.join("off.json"));
    let (code, r) = check(&d.join("off.json"), &d.join("off.report.json"));
    assert_eq!(code, 3);
    assert_eq!(r["success"], false);
    assert_eq!(r["reason"], "goal_error");
    let on_max = |r: &Value| r["deviation"]["max_translation"].as_f64().unwrap();
    let (g, m) = (r["goal"]["translation"].as_f64().unwrap(), on_max(&r));
    assert!((g - 0.02).abs() < 0.002, "goal error {g}");
    assert!((m - 0.02).abs() < 0.002, "max deviation {m}");
    assert_eq!(r["deviation"]["states_off_path"], r["states"], "every state is off the path");
    for st in r["steps"].as_array().unwrap() {
        assert!(st["translation"].as_f64().unwrap() > 0.015, "{st}");
    }
}

#[test]
fn a_colliding_plan_is_reported_with_its_contacts_and_plan_files_recheck_as_decoded() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for reason in ["scene_collision", "success", "part_collision"] {
        let k = first(d, reason);
        let file = d.join(format!("{reason}.plan.json"));
        let p = plan(k, &file);
        let (code, r) = check(&file, &d.join(format!("{reason}.report.json")));
        // The plan's own verdict, its outcome field for field.
        assert_eq!(r["outcome"], p["outcome"], "{reason}");
        assert_eq!(code == 0, reason == "success");
        if reason == "scene_collision" {
            let pairs = r["collisions"]["pairs"].as_array().unwrap();
            assert!(pairs.iter().any(|c| c["kind"] == "scene"), "{pairs:?}");
            let first = r["collisions"]["first"].as_u64().unwrap() as usize;
            assert!(!r["steps"][first]["collisions"].as_array().unwrap().is_empty());
        }
    }
}

#[test]
fn bad_trajectories_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (scene, obj) = drawer();
    let eye = json!([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]);
    let q7 = json!([0.0, -0.7, 0.0, -2.3, 0.0, 1.6, 0.8]);
    let cases = [
        (
            json!({"format": "mpao.trajectory", "version": 1, "base_pose": eye, "column_height": 0.5, "q": [[0.0, 1.0]]}),
            "has 2 values",
        ),
        (
            json!({"format": "mpao.trajectory", "version": 1, "base_pose": eye, "column_height": 0.5, "q": []}),
            "no configurations",
        ),
        (
            json!({"format": "mpao.trajectory", "version": 1, "base_pose": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], "column_height": 0.5, "q": [q7]}),
            "not a rigid transform",
        ),
        (
            json!({"format": "mpao.trajectory", "version": 1, "base_pose": eye, "column_height": 0.7, "q": [q7]}),
            "not one of the column heights",
        ),
        (json!({"format": "mpao.views", "version": 1}), "expected mpao.trajectory or mpao.plan"),
    ];
    for (k, (doc, msg)) in cases.iter().enumerate() {
        let f = d.join(format!("bad{k}.json"));
        std::fs::write(&f, doc.to_string()).unwrap();
        let o = mpao(&["check-trajectory", "--scene", s(&scene), "--object", s(&obj), "--trajectory", s(&f)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(msg) && err.contains(&format!("bad{k}.json")), "case {k}: {err}");
    }
}

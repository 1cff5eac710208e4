//! The RRT-Connect baseline (`mpao::planners`, `mpao rrt`) on an embedded drawer: its paths join
//! the waypoints' IK solutions through free states, repeat with the same seed, and are judged
//! by the method's check; first-to-last paths do not track the handle.

use crate::common;

use common::{mpao, s};
use mpao::pipeline::{Decode, Decoder, prepare};
use mpao::planners::{Connect, RrtOptions, rrt_connect};

fn drawer() -> (std::path::PathBuf, std::path::PathBuf) {
    let d = common::embedded();
    (d.join("bathroom_008/scene.obj"), d.join("bathroom_008/objects/bathroom_008_01_drawer.json"))
}

#[test]
fn rrt_paths_join_the_waypoints_through_free_states_and_repeat_with_the_seed() {
    let (scene, obj) = drawer();
    let d = Decode::preset(Decoder::Dense);
    let p = prepare(&scene, &obj, d.up).unwrap();
    let robots = d.robots().unwrap();
    let obstacles = d.obstacles(&p.scene, &p.stat, &p.obj).unwrap();
    let checker = d.checker(&p.obj, &obstacles, &robots).unwrap();
    // Candidate 0 of this drawer is feasible (its labels): 10 waypoint solutions to join.
    let plan = checker.decode_full(0);
    assert!(plan.outcome.success && plan.waypoint_q.len() == 10);
    let h = plan.candidate.height;
    let kin = &robots[h].robot.kin;
    for connect in [Connect::Waypoints, Connect::Ends] {
        let opts = RrtOptions { seed: 3, ..RrtOptions::default() };
        let r = rrt_connect(&checker, h, &plan.base, &plan.waypoint_q, connect, &opts);
        let path = r.path.clone().unwrap_or_else(|| panic!("{connect:?}: no path ({:?} segments)", r.segments));
        assert_eq!(path.first(), plan.waypoint_q.first());
        assert_eq!(path.last(), plan.waypoint_q.last());
        // Every node is a free state: within the limits, no contact at its opening.
        for q in &path {
            assert!(kin.within_limits(q), "{connect:?}: {q:?}");
            let tip = plan.base * kin.fk_tip(q);
            let s = checker.art.tracking(&tip, 0.01, 0.01).s;
            assert!(checker.state_contact(h, &plan.base, q, s).is_none(), "{connect:?}: a node collides");
        }
        // Nodes at most `extend` apart, but where the two trees met: the crate's path leaves
        // out the two nodes that met (each tree's last), so their neighbours are up to
        // 3 × extend apart (the method's check below interpolates across that gap like any other).
        for w in path.windows(2) {
            let step: f64 = w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
            assert!(step <= 3.0 * opts.extend + 1e-9, "{connect:?}: nodes {step} rad apart");
        }
        // The same seed, the same path; the report is the method's check of it.
        let again = rrt_connect(&checker, h, &plan.base, &plan.waypoint_q, connect, &opts);
        assert_eq!(again.path, r.path);
        let rep = r.report.unwrap();
        assert_eq!(rep, checker.check_given(h, &plan.base, &path));
        if connect == Connect::Ends {
            // Joining the ends alone leaves the handle's path (the paper: RRT-Connect never
            // tracks the handle).
            assert!(!rep.success() && rep.max_deviation().0 > 0.01, "{:?}", rep.max_deviation());
        }
    }
}

#[test]
fn a_segment_to_a_state_in_contact_is_not_planned() {
    let (scene, obj) = drawer();
    let d = Decode::preset(Decoder::Dense);
    let p = prepare(&scene, &obj, d.up).unwrap();
    let robots = d.robots().unwrap();
    let obstacles = d.obstacles(&p.scene, &p.stat, &p.obj).unwrap();
    let checker = d.checker(&p.obj, &obstacles, &robots).unwrap();
    // Candidate 1067 of this drawer collides with the scene (its labels): a state of its plan
    // in contact as the goal.
    let plan = checker.decode_full(1067);
    assert_eq!(plan.outcome.reason_name(), "scene_collision");
    let bad = plan.steps.iter().find(|s| !s.collisions.is_empty()).unwrap().q.clone();
    let h = plan.candidate.height;
    let targets = [plan.waypoint_q[0].clone(), bad];
    let r = rrt_connect(&checker, h, &plan.base, &targets, Connect::Ends, &RrtOptions::default());
    assert!(r.path.is_none() && r.segments == (0, 1), "{:?}", r.segments);
}

#[test]
fn the_rrt_command_reports_per_type_and_per_object() {
    let dir = tempfile::tempdir().unwrap();
    let (labels, out) = (dir.path().join("labels"), dir.path().join("rrt.json"));
    let ds = common::embedded();
    let o = mpao(&["label", "--dataset", s(&ds), "--split", "test", "--out", s(&labels)]);
    assert!(o.status.success());
    let o = mpao(&[
        "rrt",
        "--dataset",
        s(&ds),
        "--split",
        "test",
        "--labels",
        s(&labels),
        "--connect",
        "ends",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["format"], "mpao.rrt");
    let objects = v["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 4);
    let all = v["types"].as_array().unwrap().iter().find(|t| t["type"] == "all").unwrap();
    assert_eq!(all["objects"], 4);
    let found = objects.iter().filter(|o| o["found"] == true).count();
    assert_eq!(all["found"].as_u64().unwrap() as usize, found);
    assert!(found >= 1);
    for o in objects.iter().filter(|o| o["found"] == true) {
        assert!(o["max_translation"].as_f64().unwrap() > 0.0);
        assert_eq!(o["segments"]["tried"], 1);
    }
    // Without labels for the split it says so in one line.
    let empty = dir.path().join("none");
    std::fs::create_dir_all(&empty).unwrap();
    let o = mpao(&["rrt", "--dataset", s(&ds), "--split", "test", "--labels", s(&empty)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("has no labels"));
}

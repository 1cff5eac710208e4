//! Grasp choice (`--grasps K`, docs/grasps.md): the table's poses re-derived from the face and
//! the handle, the labels of K grasps containing the paper's, the search over (candidate, grasp)
//! pairs agreeing with the labels, a bar close to its front held where the paper's grasp cannot,
//! and the command line's files and errors.

use mpao::feasibility::{Checker, RobotAtHeight};
use mpao::generate::builder::MeshBuilder;
use mpao::labels::{label_all, label_grasps_within};
use mpao::object::articulation::Articulation;
use mpao::object::grasp::{FINGERTIP_DEPTH, MAX_GRASPS};
use mpao::object::{ArticulatedObject, ArticulationType, Category, HandleKind};
use mpao::pipeline::{Decode, Decoder};
use mpao::scene::Scene;
use mpao::search::{grasp_order, search_grasps, tries_from_labels};
use nalgebra::{Point3, Vector3};
use std::sync::OnceLock;

use crate::common;
use common::{drawer, mpao, s};
use mpao::io::dataset::obj_text;
use mpao::io::object::to_file;

/// The default decoder's (`label` with no flags): Franka's collision meshes and finger boxes.
fn dense() -> &'static (Decode, Vec<RobotAtHeight>) {
    static D: OnceLock<(Decode, Vec<RobotAtHeight>)> = OnceLock::new();
    D.get_or_init(|| {
        let d = Decode::preset(Decoder::Dense);
        let robots = d.robots().unwrap();
        (d, robots)
    })
}

/// The test drawer with its bar `standoff` in front of the face (y = 1.0, facing −y).
fn drawer_with_standoff(standoff: f64) -> ArticulatedObject {
    let mut d = drawer();
    d.handle.point.y = 1.0 - standoff;
    d
}

/// Floor and the cabinet body behind the drawer.
fn scene_for(obj: &ArticulatedObject) -> Scene {
    let mut b = MeshBuilder::new();
    b.cuboid([-3.0, -3.0, -0.05], [3.0, 4.0, 0.0], [150, 120, 90]);
    let back = 1.0 + obj.thickness + 0.03;
    b.cuboid([-0.6, back, 0.0], [0.6, back + 0.3, 1.0], [200, 200, 200]);
    Scene::new(b.finish()).unwrap()
}

fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
    (a - b).norm() < 1e-9
}

#[test]
fn grasp_poses_follow_the_documented_table() {
    let obj = drawer();
    let n = obj.normal().into_inner(); // out of the face, towards the robot: −y
    assert!(close(n, -Vector3::y()));
    let pose = |g: usize| Articulation::with_grasp(&obj, g).unwrap().grasp;
    let p0 = pose(0);
    let (t0, x0, z0) = (p0.translation.vector, p0.rotation * Vector3::x(), p0.rotation * Vector3::z());
    // The paper's: TCP at the bar's centre, approach into the face, x along the bar.
    assert!(close(t0, obj.handle.point.coords) && close(z0, -n) && close(x0, Vector3::x()));
    let bar = obj.handle.length;
    // Row by row: (TCP, x axis) written out from the face and the bar, not from the code's offsets.
    let expected: [(Vector3<f64>, Vector3<f64>); MAX_GRASPS] = [
        (t0, x0),
        (t0 + n * FINGERTIP_DEPTH, x0),
        (t0, -x0),
        (t0 + n * FINGERTIP_DEPTH, -x0),
        (t0 + n * FINGERTIP_DEPTH - x0 * bar / 4.0, x0),
        (t0 + n * FINGERTIP_DEPTH + x0 * bar / 4.0, x0),
    ];
    for (g, (t, x)) in expected.iter().enumerate() {
        let p = pose(g);
        assert!(close(p.translation.vector, *t), "grasp {g}: TCP at {:?}, expected {t:?}", p.translation.vector);
        assert!(close(p.rotation * Vector3::x(), *x), "grasp {g}: x axis");
        // Every grasp approaches the face the same way.
        assert!(close(p.rotation * Vector3::z(), z0), "grasp {g}: approach axis");
    }
    // The motion is the part's whatever the grasp: the fully open waypoint moves by the range.
    for g in 0..MAX_GRASPS {
        let art = Articulation::with_grasp(&obj, g).unwrap();
        let moved = art.path(1.0).translation.vector - art.path(0.0).translation.vector;
        assert!(close(moved, n * obj.range), "grasp {g}: opening moves the grasp by {moved:?}");
    }
    // A knob has no length: grasps 4 and 5 turn the fingertip grasp a quarter turn either way.
    let mut knob = drawer();
    knob.handle.kind = HandleKind::Knob;
    knob.handle.direction = None;
    let k0 = Articulation::with_grasp(&knob, 0).unwrap().grasp;
    let y0 = k0.rotation * Vector3::y();
    for (g, sign) in [(4, -1.0), (5, 1.0)] {
        let p = Articulation::with_grasp(&knob, g).unwrap().grasp;
        assert!(close(p.translation.vector, k0.translation.vector + n * FINGERTIP_DEPTH));
        assert!(close(p.rotation * Vector3::x(), y0 * sign), "knob grasp {g}");
    }
    // A bar too short for the fingers a quarter of it off its centre: grasps 0–3 only.
    let mut short = drawer();
    short.handle.length = 0.03;
    assert!(Articulation::with_grasp(&short, 3).is_ok());
    let e = Articulation::with_grasp(&short, 4).unwrap_err().to_string();
    assert!(e.contains("drawer") && e.contains("3.0 cm") && e.contains("--grasps 4"), "{e}");
    assert!(!e.contains('\n'), "{e}");
    // A toilet lid's rounded front: straight within 2 mm of its tip over 2 · (w/2) · √(1 − c²),
    // c = 1 − 2 · 0.002 / h (the half ellipse of its plate).
    let lid = ArticulatedObject {
        id: "lid".into(),
        category: Category::ToiletLid,
        articulation: ArticulationType::UpHinge,
        face: [
            Point3::new(-0.19, 0.5, 0.4),
            Point3::new(0.19, 0.5, 0.4),
            Point3::new(0.19, 0.95, 0.4),
            Point3::new(-0.19, 0.95, 0.4),
        ],
        handle: mpao::object::Handle {
            point: Point3::new(0.0, 0.5, 0.4),
            kind: HandleKind::Knob,
            direction: None,
            length: 0.0,
            synthesized: false,
        },
        axis: Some(mpao::object::Axis { origin: Point3::new(0.0, 0.95, 0.4), direction: Vector3::x_axis() }),
        range: 1.4,
        thickness: 0.03,
        ..drawer()
    };
    let c: f64 = 1.0 - 2.0 * 0.002 / 0.45;
    let straight = 0.38 * (1.0 - c * c).sqrt();
    let l0 = Articulation::with_grasp(&lid, 0).unwrap().grasp;
    let l5 = Articulation::with_grasp(&lid, 5).unwrap().grasp;
    let lx = l0.rotation * Vector3::x();
    let moved = l5.translation.vector - l0.translation.vector;
    assert!((moved.dot(&lx) - straight / 4.0).abs() < 1e-9, "lid grasp 5 moved {moved:?}, straight {straight}");
}

#[test]
fn labels_of_k_grasps_contain_the_papers_and_the_search_agrees_with_them() {
    let obj = drawer_with_standoff(0.011);
    let scene = scene_for(&obj);
    let (d, robots) = dense();
    let c = Checker::new(&obj, &scene, robots, &d.arms, &d.grid, d.opts.clone()).unwrap();
    let paper = label_all(&c);
    let checkers = c.grasps(4).unwrap();
    assert_eq!(checkers.iter().map(Checker::grasp).collect::<Vec<_>>(), [0, 1, 2, 3]);
    let all = label_grasps_within(&checkers, None, &obj.id).unwrap();
    let n = c.count();
    assert_eq!(all.len(), 4 * n);
    assert!(all[..n] == paper[..], "grasp 0 of 4 is not the paper's grasp");
    let feasible = |g: usize| all[g * n..(g + 1) * n].iter().filter(|o| o.success).count();
    let per_grasp: Vec<usize> = (0..4).map(feasible).collect();
    // The bar stands 1.1 cm off the front and the finger pads reach 9.5 mm past the TCP: held at
    // its centre a fingertip grazes the front, held by the fingertips it does not.
    assert!(per_grasp[1] > 2 * per_grasp[0].max(1), "feasible per grasp {per_grasp:?}");
    let part = |g: usize| all[g * n..(g + 1) * n].iter().filter(|o| o.reason_name() == "part_collision").count();
    assert!(part(0) > 2 * part(1), "part collisions: paper {}, fingertips {}", part(0), part(1));
    // Decoding (candidate, grasp) pairs in the documented order finds what the labels say.
    let scores: Vec<f64> = (0..n).map(|i| (mpao::search::fnv1a(&i.to_string()) % 997) as f64).collect();
    let r = search_grasps(&checkers, &scores, 4 * n).unwrap();
    let ok: Vec<bool> = all.iter().map(|o| o.success).collect();
    assert_eq!(r.tries_to_success(), tries_from_labels(&scores, &ok));
    let order = grasp_order(&scores, 4);
    for (t, &i) in r.tries.iter().zip(&order) {
        assert_eq!(t.index, Some(i));
        assert!(t.outcome == all[i], "try of candidate {i} decoded another outcome than its label");
    }
}

#[test]
fn the_command_line_labels_searches_and_checks_grasps() {
    let dir = tempfile::tempdir().unwrap();
    let obj = drawer_with_standoff(0.011);
    let (scene_file, obj_file) = (dir.path().join("scene.obj"), dir.path().join("drawer.json"));
    let (o, m) = obj_text(&scene_for(&obj).mesh, "scene.mtl");
    std::fs::write(&scene_file, o).unwrap();
    std::fs::write(dir.path().join("scene.mtl"), m).unwrap();
    let save =
        |obj: &ArticulatedObject| std::fs::write(&obj_file, serde_json::to_string(&to_file(obj)).unwrap()).unwrap();
    save(&obj);
    let files = ["--scene", s(&scene_file), "--object", s(&obj_file)];
    let run = |args: &[&str]| {
        let o = mpao(&[args, &files[..]].concat());
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let three = dir.path().join("three.labels.parquet");
    let (code, out, err) = run(&["label", "--grasps", "3", "--out", s(&three)]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("grasp 1 (fingertips):") && out.contains("any grasp:"), "{out}");
    let l = mpao::io::labels::read_labels(&three).unwrap();
    assert_eq!((l.grasps, l.candidates.len()), (3, 3 * 7040));
    for (k, c) in l.candidates.iter().enumerate() {
        assert_eq!((c.index.index, c.index.grasp), (k, k / 7040));
    }
    // `stats` counts the objects solved with the first k grasps.
    let folder = dir.path().join("labels");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::copy(&three, folder.join("drawer.labels.parquet")).unwrap();
    let st = mpao(&["stats", s(&folder)]);
    let text = String::from_utf8_lossy(&st.stdout);
    let paper_solves = l.candidates[..7040].iter().any(|c| c.outcome.success) as usize;
    let line = format!("paper: {paper_solves}, fingertips: 1, flipped: 1");
    assert!(text.contains("objects solved with the first k grasps") && text.contains(&line), "{text}");
    // The same labels through JSON (the grasp in each candidate).
    let json = dir.path().join("three.labels.json");
    mpao::io::labels::write_labels(&json, &l).unwrap();
    assert!(mpao::io::labels::read_labels(&json).unwrap() == l);
    // Search over the pairs, with the labels; the plan names its grasp.
    let plan = dir.path().join("plan.json");
    let (code, out, err) =
        run(&["search", "--grasps", "3", "--scorer", "random:3", "--labels", s(&three), "--out", s(&plan)]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("found a feasible plan") && out.contains(", grasp "), "{out}");
    let p: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    let i = p["candidate"]["index"].as_u64().unwrap() as usize;
    assert_eq!(p["candidate"]["grasp"].as_u64().unwrap_or(0) as usize, i / 7040);
    assert!(l.candidates[i].outcome.success);
    // `blend` with a prior of pairs ranks the pairs: the model's logit of a candidate goes to each
    // of its grasps. This drawer's own pair prior, made to dominate, finds a fingertip pair at
    // once; with weight 0 (the model alone, the same score for a candidate's three pairs) the
    // paper's grasp of the model's best candidate comes first, and fails.
    let feasible: Vec<bool> = l.candidates.iter().map(|c| c.outcome.success).collect();
    let d = Decode::preset(Decoder::Dense);
    let own = vec![(ArticulationType::Prismatic, &feasible[..])];
    let pair_prior = dir.path().join("pairs.json");
    mpao::io::format::write(
        &pair_prior,
        &mpao::search::Prior::from_labels(&d.grid, &d.arms, own, "own".into()).unwrap(),
    )
    .unwrap();
    let tries = |w: &str| {
        let b = format!("blend:{},{w}", s(&pair_prior));
        let (code, out, err) =
            run(&["search", "--grasps", "3", "--scorer", &b, "--labels", s(&three), "--out", s(&plan)]);
        assert_eq!(code, Some(0), "{out}{err}");
        let p: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
        (p["search"]["tries"].as_u64().unwrap(), p["candidate"]["grasp"].as_u64().unwrap_or(0))
    };
    assert_eq!(tries("1000"), (1, 1));
    assert!(tries("0").0 > 1);
    // Labels of 3 grasps are not those of 1: the file and the flag named.
    let (code, _, err) = run(&["search", "--scorer", "random:3", "--labels", s(&three)]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("three.labels.parquet") && err.contains("3 grasps") && err.contains("--grasps"), "{err}");
    // Bad counts and a baseline that makes its own candidates: one-line errors.
    for (args, needle) in [
        (vec!["label", "--grasps", "0", "--out", "x.json"], "1 (the paper's grasp) to 6"),
        (vec!["label", "--grasps", "7", "--out", "x.json"], "1 (the paper's grasp) to 6"),
        (vec!["search", "--grasps", "2", "--scorer", "ik-init"], "paper's grasp"),
    ] {
        let (code, _, err) = run(&args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.lines().next().unwrap_or_default().contains(needle), "{args:?}: {err}");
    }
    // A bar too short for grasps along it, labelled with 6: the object and the flag named.
    let mut short = obj.clone();
    short.handle.length = 0.03;
    save(&short);
    let (code, _, err) = run(&["label", "--grasps", "6", "--out", s(&dir.path().join("short.json"))]);
    assert_ne!(code, Some(0));
    assert!(err.contains("drawer") && err.contains("--grasps 4") && err.trim().lines().count() == 1, "{err}");
}

#[test]
fn a_prior_of_grasp_labels_rates_each_pair_and_orders_the_search() {
    use mpao::search::{Prior, pair_order};
    // 1 height × 1 row × 2 columns × 2 arm configurations: 4 candidates per grasp, 2 grasps.
    let g = mpao::candidates::GridSpec { rows: 1, cols: 2, heights: vec![0.5], ..Default::default() };
    let arms = vec![vec![0.0; 7]; 2];
    let (a, b) =
        ([false, true, false, false, true, true, false, false], [false, false, false, false, true, false, true, false]);
    let objects: Vec<(ArticulationType, &[bool])> =
        vec![(ArticulationType::Prismatic, &a), (ArticulationType::Prismatic, &b)];
    let p = Prior::from_labels(&g, &arms, objects, "test".into()).unwrap();
    assert_eq!(p.grasps, 2);
    assert_eq!(p.types["prismatic"].rates, vec![0.0, 0.5, 0.0, 0.0, 1.0, 0.5, 0.5, 0.0]);
    assert!(p.validate().is_ok());
    // The pairs by their own rates: candidate 0 held with grasp 1 first, then the halves by index.
    let rates = &p.types["prismatic"].rates;
    assert_eq!(pair_order(rates, 4, 2).unwrap()[..4], [4, 1, 5, 6]);
    // Searched with one grasp: the paper grasp's rates alone.
    assert_eq!(pair_order(rates, 4, 1).unwrap(), mpao::search::order(&rates[..4]));
    // Objects with different grasp counts, and a file whose rates do not fit its grasps.
    let short = [false; 4];
    let mixed: Vec<(ArticulationType, &[bool])> =
        vec![(ArticulationType::Prismatic, &a), (ArticulationType::Prismatic, &short)];
    assert!(Prior::from_labels(&g, &arms, mixed, "test".into()).is_err());
    let mut bad = p.clone();
    bad.grasps = 3;
    assert!(bad.validate().unwrap_err().contains("3 grasps"));
}

#[test]
fn an_inspection_searched_with_a_pair_prior_shows_the_plan_with_its_own_grasp() {
    use mpao::inspect::{InspectOptions, record_inspection};
    use mpao::search::{Prior, prior::PriorScorer};
    let dir = tempfile::tempdir().unwrap();
    let obj = drawer_with_standoff(0.011);
    let scene = scene_for(&obj);
    let d = Decode { grasps: 2, ..Decode::preset(Decoder::Dense) };
    let robots = d.robots().unwrap();
    let stat = scene.without_part(&obj).unwrap();
    let c = Checker::new(&obj, &stat, &robots, &d.arms, &d.grid, d.opts.clone()).unwrap();
    let labels = label_grasps_within(&c.grasps(2).unwrap(), None, &obj.id).unwrap();
    let feasible: Vec<bool> = labels.iter().map(|o| o.success).collect();
    // A prior of pairs made from this drawer's own labels: its first try is a feasible pair, and
    // with the bar 1.1 cm off the front that pair holds it by the fingertips (grasp 1).
    assert!(!feasible[..7040].iter().any(|&f| f) && feasible[7040..].iter().any(|&f| f));
    let objects: Vec<(ArticulationType, &[bool])> = vec![(ArticulationType::Prismatic, &feasible)];
    let prior = Prior::from_labels(&d.grid, &d.arms, objects, "test".into()).unwrap();
    let opts =
        InspectOptions { scorer: Some(Box::new(PriorScorer { prior, file: "own".into() })), ..Default::default() };
    let sink = mpao::record::Sink::File(dir.path().join("x.rrd"));
    let r = record_inspection(obj.clone(), &scene, &dir.path().join("scene.obj"), &d, &opts, &sink).unwrap();
    assert_eq!(r.search.as_ref().map(|s| s.1), Some(Some(1)), "the pair prior's first try is feasible");
    // The plan shown is the one found, decoded with its own grasp: feasible, as labelled.
    assert!(r.candidate >= 7040 && r.grasp.starts_with("1,"), "{} {}", r.candidate, r.grasp);
    assert_eq!(r.reason, "success", "candidate {} decoded with another grasp than its own", r.candidate);
}

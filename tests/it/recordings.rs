//! Recordings checked with the official Rerun CLI of the locked version (rerun-sdk 0.36.3 from
//! PyPI, installed by the test into the target directory): `rrd verify`, `rrd print` to read
//! entities and values back, `rrd compare --unordered` for determinism.

use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::feasibility::{CheckOptions, Checker};
use mpao::generate::builder::MeshBuilder;
use mpao::io::dataset::obj_text;
use mpao::io::object::to_file;
use mpao::io::robot::panda_robots;
use mpao::labels::label_all;
use mpao::object::ArticulatedObject;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common;
use common::{copy_dir, mpao};

const RERUN_VERSION: &str = "0.36.3";

/// The official `rerun` CLI, installed once into a venv under the target directory.
fn rerun() -> PathBuf {
    let runs = |v: &Path| Command::new(v.join("bin/rerun")).arg("--version").output().is_ok_and(|o| o.status.success());
    common::venv(&format!("rerun-sdk-{RERUN_VERSION}"), &[&format!("rerun-sdk=={RERUN_VERSION}")], runs)
        .join("bin/rerun")
}

fn rr(args: &[&str]) -> (bool, String) {
    let o = Command::new(rerun()).args(args).output().unwrap();
    (o.status.success(), String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr))
}

/// `mpao inspect` of `obj` in `scene`, with `extra` arguments.
fn inspect(scene: &Path, obj: &Path, extra: &[&str]) -> std::process::Output {
    mpao(&[&["inspect", "--scene", scene.to_str().unwrap(), "--object", obj.to_str().unwrap()][..], extra].concat())
}

/// `mpao plan` of candidate `i` of `obj` in `scene`, its JSON (written to `out`).
fn plan_of(scene: &Path, obj: &Path, i: usize, out: &Path) -> serde_json::Value {
    let (sc, ob, o) = (scene.to_str().unwrap(), obj.to_str().unwrap(), out.to_str().unwrap());
    let p = mpao(&["plan", "--scene", sc, "--object", ob, "--candidate", &i.to_string(), "--out", o]);
    assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

/// Entity path -> (columns, rows) from the chunk summary lines of `rerun rrd print`.
fn entities(rec: &Path) -> BTreeMap<String, (BTreeSet<String>, usize)> {
    let (ok, out) = rr(&["rrd", "print", rec.to_str().unwrap()]);
    assert!(ok, "{out}");
    let mut m: BTreeMap<String, (BTreeSet<String>, usize)> = BTreeMap::new();
    for line in out.lines().filter(|l| l.starts_with("Chunk(")) {
        let rows: usize =
            line.split(" with ").nth(1).and_then(|s| s.split(' ').next()).and_then(|s| s.parse().ok()).unwrap_or(0);
        let Some(rest) = line.split(" - ").nth(1) else { continue };
        let path = rest.trim().to_string();
        let cols: BTreeSet<String> = line
            .split("data columns: [")
            .nth(1)
            .map(|s| s.trim_end_matches(']').split(' ').map(str::to_string).collect())
            .unwrap_or_default();
        let e = m.entry(path).or_default();
        e.0.extend(cols);
        e.1 = e.1.max(rows);
    }
    m
}

/// Drawer in front of a cabinet; with `shelf`, a shelf across the arm's way.
fn fixture(dir: &Path, shelf: Option<f64>) -> (PathBuf, PathBuf, ArticulatedObject) {
    let obj = common::drawer();
    let mut b = MeshBuilder::new();
    b.cuboid([-3.0, -3.0, -0.05], [3.0, 4.0, 0.0], [150, 120, 90]);
    b.cuboid([-0.6, 1.43, 0.0], [0.6, 1.73, 1.0], [200, 200, 200]);
    if let Some(y0) = shelf {
        b.cuboid([-1.0, y0, 0.71], [1.0, 0.9, 0.73], [200, 0, 0]);
    }
    let (o, m) = obj_text(&b.finish(), "scene.mtl");
    std::fs::write(dir.join("scene.obj"), o).unwrap();
    std::fs::write(dir.join("scene.mtl"), m).unwrap();
    std::fs::write(dir.join("drawer.json"), serde_json::to_string(&to_file(&obj)).unwrap()).unwrap();
    (dir.join("scene.obj"), dir.join("drawer.json"), obj)
}

#[test]
fn inspect_recording_has_the_layout_highlights_and_passes_verify() {
    let dir = tempfile::tempdir().unwrap();
    let free = dir.path().join("free");
    std::fs::create_dir_all(&free).unwrap();
    let (_, _, obj) = fixture(&free, None);
    // A feasible candidate in the free scene, then a shelf across that arm.
    let grid = GridSpec::default();
    let robots = panda_robots(&grid.heights).unwrap();
    let arms = ArmConfigs::embedded().configs;
    let scene = mpao::io::scene_mesh::load_scene(&free.join("scene.obj"), mpao::io::scene_mesh::Up::Z).unwrap().0;
    let stat = scene.without_part(&obj).unwrap();
    let c = Checker::new(&obj, &stat, &robots, &arms, &grid, CheckOptions::default()).unwrap();
    let i = label_all(&c).iter().position(|o| o.success).unwrap();
    let base_y = grid.base_pose(&obj, grid.unpack(10, i).row, grid.unpack(10, i).col).translation.y;
    let blocked = dir.path().join("blocked");
    std::fs::create_dir_all(&blocked).unwrap();
    let (scene_p, obj_p, _) = fixture(&blocked, Some(base_y + 0.12));
    let rec = dir.path().join("out/drawer.rrd");
    let o = inspect(&scene_p, &obj_p, &["--candidate", &i.to_string(), "-o", rec.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let leftovers: Vec<_> = std::fs::read_dir(rec.parent().unwrap())
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind");

    let (ok, out) = rr(&["rrd", "verify", rec.to_str().unwrap()]);
    assert!(ok, "rrd verify: {out}");

    let ents = entities(&rec);
    let has = |path: &str, col: &str| ents.get(path).is_some_and(|(c, _)| c.contains(col));
    assert!(has("/world/scene", "Mesh3D:vertex_positions"), "{:?}", ents.keys().collect::<Vec<_>>());
    assert!(has("/world/object/part", "Boxes3D:half_sizes") && has("/world/object/part", "Transform3D:translation"));
    assert!(has("/world/object/axis", "Arrows3D:vectors") && has("/world/object/face", "LineStrips3D:strips"));
    assert!(has("/world/waypoints", "Arrows3D:vectors") && has("/world/object/handle", "Points3D:positions"));
    assert!(has("/world/base_grid/selected", "Boxes3D:half_sizes") && has("/world/contacts", "Points3D:positions"));
    assert!(has("/report", "TextDocument:text") && has("/plots/deviation/translation", "Scalars:scalars"));
    // The rendered view (what an image scorer sees): a camera in the scene with its image.
    assert!(has("/world/camera", "Pinhole:image_from_camera") && has("/world/camera", "Transform3D:translation"));
    assert!(has("/world/camera/rgb", "Image:buffer") && has("/view/depth", "DepthImage:buffer"));
    // The robot as Rerun's URDF importer lays one out (checked against the importer itself in
    // robot_is_logged_as_rerun_urdf_importer_logs_it): visual and collision trees in the links'
    // frames, the joints moved on `transforms`, one row per moving joint and step.
    let root = "/world/robot/panda_column";
    assert!(has(root, "CoordinateFrame:frame") && has("/world/robot", "Transform3D:child_frame"));
    assert!(
        has("/tf_static", "Transform3D:parent_frame") && ents["/tf_static"].1 == 13,
        "{:?}",
        ents.get("/tf_static")
    );
    assert!(has("/transforms", "Transform3D:child_frame") && ents["/transforms"].1 > 10);
    for link in ["panda_link1", "panda_link4", "panda_hand", "panda_leftfinger"] {
        let vis = format!("{root}/visual_geometries/{link}/visual_0");
        let col = format!("{root}/collision_geometries/capsule/{link}/collision_0");
        for path in [&vis, &col] {
            assert!(has(path, "Capsules3D:radii") && has(path, "Capsules3D:fill_mode"), "{path}: drawn solid");
            assert!(has(path, "CoordinateFrame:frame") && has(path, "InstancePoses3D:translations"), "{path}");
        }
    }
    // Franka's exact meshes inside the capsules (the default collision model decides with them).
    assert!(has(&format!("{root}/collision_geometries/mesh/panda_link4/exact_0"), "Mesh3D:vertex_positions"));
    for h in 0..4 {
        for a in 0..10 {
            assert!(has(&format!("/heatmaps/maps/h{h}/arm{a}"), "DepthImage:buffer"));
        }
    }
    assert!(!ents.contains_key("/heatmaps/scorer"), "no scorer asked for, no scorer map");
    // The 3D view's eye is set in the blueprint, on the 3D view's own property entity.
    let eyes: Vec<&String> = ents.keys().filter(|k| k.ends_with("/EyeControls3D")).collect();
    assert_eq!(eyes.len(), 1, "{:?}", ents.keys());
    assert!(
        ents[eyes[0]].0.is_superset(&["EyeControls3D:position", "EyeControls3D:look_target"].map(String::from).into())
    );
    let view = eyes[0].trim_end_matches("/EyeControls3D");
    let (_, bp) = rr(&["rrd", "print", "-vvv", rec.to_str().unwrap()]);
    let view_chunk = bp.split("Chunk(").find(|b| b.contains(&format!("- {view} -"))).expect("the eye's view");
    assert!(view_chunk.contains("drawer: 3D"), "the eye belongs to the 3D view");
    // Each map's view keeps the map and its colour bar in sight, whatever its panel's shape;
    // the deviation plot's legend sits top right, over an axis with room above the limits.
    let bounds: Vec<&String> = ents.keys().filter(|k| k.ends_with("/VisualBounds2D")).collect();
    assert_eq!(bounds.len(), 2, "success and failure-reason maps: {:?}", ents.keys());
    assert!(bounds.iter().all(|b| ents[*b].0.contains("VisualBounds2D:range")));
    assert!(ents.keys().any(|k| k.ends_with("/PlotLegend") && ents[k].0.contains("PlotLegend:corner")));
    assert!(ents.keys().any(|k| k.ends_with("/ScalarAxis") && ents[k].0.contains("ScalarAxis:range")));
    // The type's label stands apart from the handle's.
    let label = mpao_points(&rec, "/world/object/axis/label");
    let handle = mpao_points(&rec, "/world/object/handle");
    assert!(dist(label[0], handle[0]) > 0.15, "{label:?} vs {handle:?}");
    // With a scorer (the shipped learned model), its map goes beside the ground truth's.
    let scored = dir.path().join("out/scored.rrd");
    let o = inspect(&scene_p, &obj_p, &["--scorer", "onnx", "-o", scored.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let se = entities(&scored);
    // ... with their difference, and a colour bar under each (one scale for scores, one for
    // the signed difference).
    for e in ["/heatmaps/scorer", "/heatmaps/success", "/heatmaps/difference", "/heatmaps/legend/unit/bar"] {
        assert!(se.get(e).is_some_and(|(c, _)| c.contains("DepthImage:buffer")), "{e}: {:?}", se.keys());
    }
    for e in ["/heatmaps/legend/unit/ticks", "/heatmaps/legend/signed/ticks", "/heatmaps/legend/reasons"] {
        assert!(se.get(e).is_some_and(|(c, _)| c.contains("Points2D:labels")), "{e}: {:?}", se.keys());
    }
    let (_, bp) = rr(&["rrd", "print", "-vvv", scored.to_str().unwrap()]);
    assert!(bp.contains("scorer onnx"), "the blueprint names the scorer's map");
    assert!(bp.contains("onnx − ground truth"), "the blueprint shows the difference map");
    let diff = bp.split("Chunk(").find(|b| b.contains("- /heatmaps/difference -")).unwrap();
    // Colormap 7 (CyanToYellow, diverging) over [-1, 1].
    assert!(diff.contains("┆ [7]") && diff.contains("[[-1"), "a signed colour map for the difference");
    // ... and its search plays back on the `try` timeline.
    for (e, col) in [("/world/try/tile", "Boxes3D:centers"), ("/search/log", "TextLog:text")] {
        assert!(se.get(e).is_some_and(|(c, _)| c.contains(col)), "{e}: {:?}", se.keys());
    }
    assert!(String::from_utf8_lossy(&o.stdout).contains("search with onnx"));

    // Values: heat maps are 11 x 16, and the colliding links are red exactly at the steps
    // where the plan says they collide.
    let (_, full) = rr(&["rrd", "print", "-vvv", rec.to_str().unwrap()]);
    let blocks: Vec<&str> = full.split("Chunk(").collect();
    let hm = blocks.iter().find(|b| b.contains("- /heatmaps/maps/h0/arm0 -")).unwrap();
    assert!(hm.contains("width: 16, height: 11"), "heat map shape");
    let plan = plan_of(&scene_p, &obj_p, i, &dir.path().join("plan.json"));
    assert_eq!(plan["outcome"]["failure"]["reason"], "scene_collision");
    let mut expected: BTreeMap<String, BTreeSet<i64>> = BTreeMap::new();
    for (k, st) in plan["steps"].as_array().unwrap().iter().enumerate() {
        for c in st["collisions"].as_array().unwrap() {
            expected.entry(c["link"].as_str().unwrap().to_string()).or_default().insert(k as i64);
            if let Some(o) = c["other"].as_str() {
                expected.entry(o.to_string()).or_default().insert(k as i64);
            }
        }
    }
    assert!(!expected.is_empty());
    let red = u32::from_be_bytes([230, 30, 30, 255]);
    let n_steps = plan["steps"].as_array().unwrap().len() as i64;
    let mut checked = 0;
    for (link, steps) in &expected {
        let path = format!("- /world/robot/panda_column/visual_geometries/{link}/visual_0 -");
        // The colour rows on the step timeline (logged where a link's colour changes).
        let mut rows: Vec<(i64, bool)> = Vec::new();
        for block in blocks.iter().filter(|b| b.contains(&path) && b.contains("index_name: step")) {
            for line in block.lines().filter(|l| l.contains("row_")) {
                let cells: Vec<&str> = line.split('┆').map(str::trim).collect();
                if cells.len() >= 3 {
                    rows.push((cells[1].parse().unwrap(), cells[2].contains(&red.to_string())));
                }
            }
        }
        if rows.is_empty() {
            continue;
        }
        rows.sort();
        assert_eq!(rows[0], (0, steps.contains(&0)), "{link}: a colour from the first step");
        // Red at a step: the latest colour at or before it (what the viewer shows there).
        let red_steps: BTreeSet<i64> =
            (0..n_steps).filter(|k| rows.iter().rev().find(|(s, _)| s <= k).is_some_and(|r| r.1)).collect();
        assert!(rows.len() < n_steps as usize, "{link}: logged where it changes, not per step");
        assert_eq!(&red_steps, steps, "{link}: red exactly at its colliding steps");
        checked += 1;
    }
    assert!(checked > 0);
}

#[test]
fn inspect_with_grasps_has_a_success_map_per_grasp_and_shows_the_plans_grasp() {
    let dir = tempfile::tempdir().unwrap();
    let (scene_p, obj_p, _) = fixture(dir.path(), None);
    let rec = dir.path().join("grasps.rrd");
    // Candidate 7040 + 1234: Θ's candidate 1234 held by the fingertips (grasp 1).
    let o = inspect(&scene_p, &obj_p, &["--grasps", "3", "--candidate", "8274", "-o", rec.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{out}");
    assert!(out.contains("candidate 8274 (grasp 1, fingertips)") && out.contains("of 21120 candidates"), "{out}");
    let (ok, v) = rr(&["rrd", "verify", rec.to_str().unwrap()]);
    assert!(ok, "rrd verify: {v}");
    let ents = entities(&rec);
    for g in 0..3 {
        let path = format!("/heatmaps/grasps/{g}/success");
        assert!(ents.get(&path).is_some_and(|(c, _)| c.contains("DepthImage:buffer")), "no {path}: {:?}", ents.keys());
    }
    assert!(!ents.contains_key("/heatmaps/grasps/3/success"));
    assert!(ents.contains_key("/heatmaps/success") && ents.contains_key("/heatmaps/reasons"));
    let (_, printed) = rr(&["rrd", "print", "-vvv", rec.to_str().unwrap()]);
    // The layout: the main map is the best over grasps, each grasp's map in a tab of its own.
    assert!(printed.contains("success per tile, best of 3 grasps"), "the main map's title");
    for name in ["grasp 0: paper", "grasp 1: fingertips", "grasp 2: flipped"] {
        assert!(printed.contains(name), "no view '{name}'");
    }
}

#[test]
fn recordings_are_deterministic_and_the_demo_verifies() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.rrd"), dir.path().join("b.rrd"));
    for p in [&a, &b] {
        let o = mpao(&["demo", "-o", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (ok, out) = rr(&["rrd", "verify", a.to_str().unwrap()]);
    assert!(ok, "{out}");
    let (ok, out) = rr(&["rrd", "compare", "--unordered", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(ok, "two demo runs differ: {out}");
    let ents = entities(&a);
    for family in ["prismatic", "vertical_hinge", "down_hinge", "up_hinge"] {
        assert!(ents.contains_key(&format!("/{family}/world/scene")), "{family} tab");
    }
}

/// An object past `--item-timeout` is recorded among the index's errors and the review goes
/// on (here every object: none labels in a microsecond).
#[test]
fn failures_past_the_item_timeout_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let ds = crate::common::root().join("assets/dataset");
    let out = dir.path().join("failures");
    let o = mpao(&[
        "failures",
        "--dataset",
        ds.to_str().unwrap(),
        "--split",
        "test",
        "--out",
        out.to_str().unwrap(),
        "--item-timeout",
        "0.000001",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap();
    assert!(index["objects"].as_array().unwrap().is_empty(), "{index}");
    let errors = index["errors"].as_array().unwrap();
    assert!(!errors.is_empty());
    for e in errors {
        assert!(e["error"].as_str().unwrap().contains("took longer than"), "{e}");
    }
}

#[test]
fn failures_batch_writes_recordings_and_an_index() {
    let dir = tempfile::tempdir().unwrap();
    let ds = crate::common::root().join("assets/dataset");
    let out = dir.path().join("failures");
    let o = mpao(&["failures", "--dataset", ds.to_str().unwrap(), "--split", "test", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap();
    let objs = index["objects"].as_array().unwrap();
    assert!(!objs.is_empty());
    let md = std::fs::read_to_string(out.join("index.md")).unwrap();
    for v in objs {
        let f = out.join(v["file"].as_str().unwrap());
        let (ok, msg) = rr(&["rrd", "verify", f.to_str().unwrap()]);
        assert!(ok, "{msg}");
        assert!(md.contains(v["object"].as_str().unwrap()));
        assert!(!v["cases"].as_array().unwrap().is_empty());
    }
    // Resumable: a second run reuses every finished object (its recording untouched) and
    // redoes one whose recording is gone.
    let files: Vec<std::path::PathBuf> = objs.iter().map(|v| out.join(v["file"].as_str().unwrap())).collect();
    let stamp = |f: &Path| std::fs::metadata(f).unwrap().modified().unwrap();
    let before: Vec<_> = files.iter().map(|f| stamp(f)).collect();
    std::fs::remove_file(&files[0]).unwrap();
    let o = mpao(&["failures", "--dataset", ds.to_str().unwrap(), "--split", "test", "--out", out.to_str().unwrap()]);
    assert!(o.status.success());
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains(&format!("{} objects reviewed ({} already done, reused)", objs.len(), objs.len() - 1)),
        "{said}"
    );
    assert!(files[0].is_file(), "the missing recording is written again");
    for (f, t) in files.iter().zip(&before).skip(1) {
        assert_eq!(stamp(f), *t, "{} was rewritten", f.display());
    }
}

#[test]
fn search_and_eval_recordings_play_back_and_pass_verify() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, obj, _) = fixture(dir.path(), None);
    let (scene, obj) = (scene.to_str().unwrap(), obj.to_str().unwrap());
    let labels = dir.path().join("drawer.labels.json");
    assert!(mpao(&["label", "--scene", scene, "--object", obj, "--out", labels.to_str().unwrap()]).status.success());
    let rec = dir.path().join("search.rrd");
    let o = mpao(&[
        "search",
        "--scene",
        scene,
        "--object",
        obj,
        "--scorer",
        "random:2",
        "--labels",
        labels.to_str().unwrap(),
        "-o",
        rec.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (ok, out) = rr(&["rrd", "verify", rec.to_str().unwrap()]);
    assert!(ok, "rrd verify: {out}");
    let ents = entities(&rec);
    let has = |path: &str, col: &str| ents.get(path).is_some_and(|(c, _)| c.contains(col));
    assert!(
        has("/world/try/tile", "Boxes3D:centers") && has("/world/try/arm", "Capsules3D:radii"),
        "{:?}",
        ents.keys()
    );
    assert!(has("/search/log", "TextLog:text") && has("/plots/search/score", "Scalars:scalars"));
    assert!(has("/heatmaps/scorer", "DepthImage:buffer") && has("/heatmaps/success", "DepthImage:buffer"));
    assert!(has("/transforms", "Transform3D:translation"), "the plan found animates");
    assert!(ents.keys().any(|k| k.contains("__properties")), "the recording has a name: {:?}", ents.keys());

    // The evaluation's curves: one series per scorer and type, 7040 tries long.
    let ds = crate::common::root().join("assets/dataset");
    let lab = dir.path().join("labels");
    let o = mpao(&["label", "--dataset", ds.to_str().unwrap(), "--split", "test", "--out", lab.to_str().unwrap()]);
    assert!(o.status.success());
    let ev = dir.path().join("eval");
    let args = ["eval", "--dataset", ds.to_str().unwrap(), "--split", "test", "--labels", lab.to_str().unwrap()];
    let o = mpao(&[&args[..], &["--scorer", "random", "--scorer", "labels", "--out", ev.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = ev.join("eval.rrd");
    let (ok, out) = rr(&["rrd", "verify", rec.to_str().unwrap()]);
    assert!(ok, "rrd verify: {out}");
    let ents = entities(&rec);
    for s in ["random", "labels"] {
        for f in ["prismatic", "all"] {
            let (cols, rows) = &ents[&format!("/curves/{f}/{s}")];
            assert!(cols.contains("Scalars:scalars"), "{cols:?}");
            assert_eq!(*rows, 7040, "/curves/{f}/{s}");
        }
    }
}

/// Entity paths of a recording (blueprint included, its random view and container ids as
/// `*`), from `rerun rrd print`.
fn entity_paths(rec: &Path) -> BTreeSet<String> {
    let uuid = |s: &str| s.len() == 36 && s.matches('-').count() == 4;
    entities(rec)
        .into_keys()
        .map(|p| p.split('/').map(|s| if uuid(s) { "*" } else { s }).collect::<Vec<_>>().join("/"))
        .collect()
}

/// The live sinks deliver what the file sink writes: `--stdout` bytes are a valid recording
/// (the report goes to stderr), and `--connect` streams it to a gRPC server of the official CLI
/// (`rerun --port P --save F`, no viewer), which receives every entity.
#[test]
fn stdout_and_connect_sinks_deliver_the_file_recording() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, obj, _) = fixture(dir.path(), None);
    let file = dir.path().join("file.rrd");
    assert!(inspect(&scene, &obj, &["-o", file.to_str().unwrap()]).status.success());
    let expected = entity_paths(&file);
    assert!(expected.contains("/world/robot/panda_column") && expected.contains("/heatmaps/success"));

    let o = inspect(&scene, &obj, &["--stdout"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("recording sent to stdout"));
    let piped = dir.path().join("stdout.rrd");
    std::fs::write(&piped, &o.stdout).unwrap();
    let (ok, out) = rr(&["rrd", "verify", piped.to_str().unwrap()]);
    assert!(ok, "stdout bytes: {out}");
    assert_eq!(entity_paths(&piped), expected);

    // Two sinks at once is a command-line mistake.
    let o = inspect(&scene, &obj, &["--stdout", "-o", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("give one of -o FILE, --connect"));

    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    // Nobody listens there yet: a clear error, not a hang.
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let o = inspect(&scene, &obj, &["--connect", &url]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("nothing listens at"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let received = dir.path().join("received.rrd");
    let mut server = Command::new(rerun())
        .args(["--port", &port.to_string(), "--save", received.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(start.elapsed().as_secs() < 30, "the gRPC server did not start");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let o = inspect(&scene, &obj, &["--connect", &url]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains(&url));
    // The server writes what it receives as it comes; wait (bounded) until all of it is there.
    let mut got = BTreeSet::new();
    while start.elapsed().as_secs() < 60 {
        if received.is_file() {
            got = entity_paths(&received);
            if got == expected {
                break;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(300));
    }
    assert_eq!(got, expected, "entities received over gRPC");
    // eval streams its curves too (beside its files).
    let ds = crate::common::root().join("assets/dataset");
    let lab = dir.path().join("labels");
    let (d, l) = (ds.to_str().unwrap(), lab.to_str().unwrap());
    assert!(mpao(&["label", "--dataset", d, "--split", "test", "--out", l]).status.success());
    let ev = dir.path().join("eval");
    let args = ["eval", "--dataset", d, "--split", "test", "--labels", l, "--scorer", "random"];
    let o = mpao(&[&args[..], &["--out", ev.to_str().unwrap(), "--connect", &url]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(ev.join("eval.rrd").is_file());
    let curve = "/curves/prismatic/random".to_string();
    while start.elapsed().as_secs() < 90 && !entity_paths(&received).contains(&curve) {
        std::thread::sleep(std::time::Duration::from_millis(300));
    }
    // failures streams each object's recording beside its file.
    let fo = dir.path().join("failures");
    let o = mpao(&["failures", "--dataset", d, "--split", "test", "--out", fo.to_str().unwrap(), "--connect", &url]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let case = "/case1/world/robot/panda_column".to_string();
    while start.elapsed().as_secs() < 150 && !entity_paths(&received).contains(&case) {
        std::thread::sleep(std::time::Duration::from_millis(300));
    }
    let _ = server.kill();
    let _ = server.wait();
    let got = entity_paths(&received);
    assert!(got.contains(&curve), "eval's curves received over gRPC");
    assert!(got.contains(&case), "failure recordings received over gRPC");
    assert!(std::fs::read_dir(&fo).unwrap().flatten().any(|e| e.path().extension().is_some_and(|x| x == "rrd")));
}

/// A user's own robot description is what gets decoded and drawn: franka_description's Panda
/// (from example-robot-data) with its COLLADA visual meshes per link, posed per step, and its
/// STL collision meshes as a second, translucent layer.
#[test]
fn recording_with_franka_description_draws_its_link_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, obj, _) = fixture(dir.path(), None);
    let share = common::example_robot_data();
    let urdf = share.join("example-robot-data/robots/panda_description/urdf/panda.urdf");
    let rec = dir.path().join("franka.rrd");
    let srdf = share.join("example-robot-data/robots/panda_description/srdf/panda.srdf");
    let o = inspect(
        &scene,
        &obj,
        &[
            "--urdf",
            urdf.to_str().unwrap(),
            "--srdf",
            srdf.to_str().unwrap(),
            "--package-path",
            share.to_str().unwrap(),
            "--heights",
            "0.5",
            "-o",
            rec.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // On a 0.5 m pedestal, with Franka's SRDF, it opens the drawer (a plan is drawn).
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("candidate") && said.contains(" success ") && !said.contains(" 0 of 1760"), "{said}");
    let (ok, out) = rr(&["rrd", "verify", rec.to_str().unwrap()]);
    assert!(ok, "{out}");
    let ents = entities(&rec);
    let has = |path: &str, col: &str| ents.get(path).is_some_and(|(c, _)| c.contains(col));
    // Laid out as Rerun's URDF importer lays it out, under the URDF's robot name, with the
    // pedestal mpao adds as the root link.
    let root = "/world/robot/panda";
    assert!(has(root, "CoordinateFrame:frame") && has("/transforms", "Transform3D:child_frame"));
    for link in ["panda_link0", "panda_link3", "panda_link7", "panda_hand", "panda_leftfinger"] {
        let vis = format!("{root}/visual_geometries/{link}/visual_0");
        assert!(
            has(&vis, "Mesh3D:vertex_positions") && has(&vis, "Mesh3D:triangle_indices"),
            "{vis}: {:?}",
            ents.get(&vis)
        );
        assert!(has(&vis, "CoordinateFrame:frame") && has(&vis, "Mesh3D:albedo_factor"), "{vis}");
        // Its STL meshes (the fingers: boxes), each in the link's frame.
        let col: Vec<&String> = ents
            .keys()
            .filter(|k| {
                k.starts_with(&format!("{root}/collision_geometries/"))
                    && k.contains(&format!("/{link}/collision_"))
                    && (has(k, "Mesh3D:vertex_positions") || has(k, "Boxes3D:half_sizes"))
            })
            .collect();
        assert!(!col.is_empty() && col.iter().all(|k| has(k, "CoordinateFrame:frame")), "{link}: {col:?}");
    }
}

/// The dataset overview: every scene, objects coloured by state (a bad annotation red, with its
/// marker and a row in the quality table), per-type charts; a broken scene is reported and the
/// rest still recorded.
#[test]
fn overview_shows_every_scene_state_charts_and_quality_failures() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("ds");
    copy_dir(&crate::common::root().join("assets/dataset"), &ds);
    // A handle half a metre off its door: the handle_offset check fails.
    let bad = ds.join("bathroom_002/objects/bathroom_002_02_vanity_door.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&bad).unwrap()).unwrap();
    let y = v["handle"]["point"][1].as_f64().unwrap();
    v["handle"]["point"][1] = serde_json::json!(y - 0.5);
    std::fs::write(&bad, v.to_string()).unwrap();
    let labels = dir.path().join("labels");
    let (d, l) = (ds.to_str().unwrap(), labels.to_str().unwrap());
    assert!(mpao(&["label", "--dataset", d, "--split", "test", "--out", l]).status.success());
    let rec = dir.path().join("overview.rrd");
    let o = mpao(&["overview", "--dataset", d, "--labels", l, "-o", rec.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("9 scenes, 144 objects") && out.contains("1 with a failed quality check"), "{out}");
    let (ok, v) = rr(&["rrd", "verify", rec.to_str().unwrap()]);
    assert!(ok, "{v}");
    let ents = entities(&rec);
    let has = |path: &str, col: &str| ents.get(path).is_some_and(|(c, _)| c.contains(col));
    let (m, _) = mpao::io::dataset::load_manifest(&ds).unwrap();
    for s in &m.scenes {
        assert!(has(&format!("/scenes/{}/mesh", s.name), "Mesh3D:vertex_positions"), "{}", s.name);
        assert!(has(&format!("/scenes/{}", s.name), "Transform3D:translation"), "{}: placed", s.name);
    }
    let obj = "/scenes/bathroom_002/objects/bathroom_002_02_vanity_door";
    assert!(has(&format!("{obj}/face"), "LineStrips3D:strips") && has(&format!("{obj}/handle"), "Points3D:positions"));
    assert!(has(&format!("{obj}/quality/handle_offset"), "Points3D:positions"), "the failed check's marker");
    assert!(has("/charts/objects", "TextDocument:text") && has("/charts/candidates", "TextDocument:text"));
    assert!(has("/quality", "TextDocument:text"));
    let (_, full) = rr(&["rrd", "print", "-vvv", rec.to_str().unwrap()]);
    let blocks: Vec<&str> = full.split("Chunk(").collect();
    // (`rrd print` cuts long text cells: the table's rows are not readable here; its marker is.)
    let table = blocks.iter().find(|b| b.contains("- /quality -")).unwrap();
    assert!(table.contains("Quality-check failures"), "the quality table");
    let marker = blocks.iter().find(|b| b.contains(&format!("- {obj}/quality/handle_offset -"))).unwrap();
    assert!(marker.contains("handle_offset"), "the marker is labelled with its check");
    let red = u32::from_be_bytes([230, 30, 30, 255]).to_string();
    let face = blocks.iter().find(|b| b.contains(&format!("- {obj}/face -"))).unwrap();
    assert!(face.contains(&red), "a failed quality check colours the object red");
    let good =
        blocks.iter().find(|b| b.contains("- /scenes/kitchen_000/objects/kitchen_000_02_drawer/face -")).unwrap();
    assert!(!good.contains(&red));

    // A broken scene: named, left out, exit 1; the others are still recorded.
    std::fs::write(ds.join("bathroom_005/scene.obj"), "v 0 0 nan\nf 1 2 3\n").unwrap();
    let o = mpao(&["overview", "--dataset", d, "-o", rec.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("error: scene bathroom_005") && out.contains("8 scenes"), "{out}");
}

#[test]
fn depth_obstacles_and_a_2d_annotation_are_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, object, obj) = fixture(dir.path(), None);
    let views = dir.path().join("views");
    let o = mpao(&[
        "render",
        "--scene",
        scene.to_str().unwrap(),
        "--object",
        object.to_str().unwrap(),
        "--out",
        views.to_str().unwrap(),
        "--size",
        "320",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let index = views.join(format!("{}.views.json", obj.id));
    let (cam, _) = mpao::io::annotation::load_camera(&index, 0).unwrap();
    let (face, handle) = mpao::lift::project_annotation(&cam, &obj).unwrap();
    let ann = dir.path().join("ann.json");
    let a = serde_json::json!({"format": "mpao.annotation", "version": 1, "width": 320, "height": 320,
        "id": "d", "scene": "s", "face": face, "handle": handle});
    std::fs::write(&ann, a.to_string()).unwrap();
    let rec = dir.path().join("x.rrd");
    let o = inspect(
        &scene,
        &object,
        &[
            "--obstacles",
            "depth",
            "--view",
            index.to_str().unwrap(),
            "--annotation",
            ann.to_str().unwrap(),
            "-o",
            rec.to_str().unwrap(),
            "--grid-rows",
            "3",
            "--grid-cols",
            "4",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e = entities(&rec);
    let has = |path: &str, col: &str| e.get(path).is_some_and(|(c, _)| c.iter().any(|x| x.contains(col)));
    assert!(has("/world/depth_obstacles", "Points3D:positions"), "{:?}", e.keys());
    // The default takes unseen space as occupied: its surface is drawn apart.
    assert!(has("/world/depth_unseen", "Points3D:positions"), "{:?}", e.keys());
    assert!(has("/world/camera/annotation/clicked", "LineStrips2D:strips"), "{:?}", e.keys());
    assert!(has("/world/camera/annotation/reprojected", "LineStrips2D:strips"), "{:?}", e.keys());
    let (ok, out) = rr(&["rrd", "verify", rec.to_str().unwrap()]);
    assert!(ok, "{out}");
    // Without depth obstacles, none are drawn.
    let o = inspect(&scene, &object, &["-o", rec.to_str().unwrap(), "--grid-rows", "3", "--grid-cols", "4"]);
    assert!(o.status.success());
    assert!(!entities(&rec).contains_key("/world/depth_obstacles"));
    assert!(!entities(&rec).contains_key("/world/depth_unseen"));
}

/// An imported real drawer (the vendored IAI kitchen): its own mesh is the part the recording
/// draws and moves along the plan; the file passes `rerun rrd verify`.
#[test]
fn an_imported_part_is_drawn_with_its_own_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let fixture = crate::common::root().join("tests/fixtures/iai_cabinets");
    let urdf = fixture.join("iai_apartment/urdf/cabinets.urdf");
    let ds = dir.path().join("iai");
    let o = mpao(&[
        "import-urdf",
        urdf.to_str().unwrap(),
        "--package-path",
        fixture.to_str().unwrap(),
        "--out",
        ds.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = dir.path().join("drawer.rrd");
    let scene = ds.join("iai_cabinets/scene.obj");
    let obj = ds.join("iai_cabinets/objects/iai_cabinets_01_cabinet1_drawer_middle_joint.json");
    let o = inspect(&scene, &obj, &["-o", rec.to_str().unwrap(), "--decoder", "paper", "--candidate", "0"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (ok, out) = rr(&["rrd", "verify", rec.to_str().unwrap()]);
    assert!(ok, "{out}");
    let ents = entities(&rec);
    let has = |path: &str, col: &str| ents.get(path).is_some_and(|(c, _)| c.contains(col));
    assert!(has("/world/object/part", "Mesh3D:vertex_positions"), "{:?}", ents.keys().collect::<Vec<_>>());
    assert!(!has("/world/object/part", "Boxes3D:half_sizes"), "a real part is not a box");
    assert!(has("/world/object/part", "Transform3D:translation"), "the part moves along the plan");

    // Its own 3D view beside the first: the environment's tree with the robot, not the mesh.
    let (_, bp) = rr(&["rrd", "print", "-vvv", rec.to_str().unwrap()]);
    assert!(bp.contains("environment as URDF") && bp.contains("$origin/environment/**"), "the environment's view");
    assert!(bp.contains("- $origin/environment/**"), "the first view leaves the tree out (the mesh is there)");
    // The environment link by link, drawn by Rerun's own importer from its `scene.urdf` (each
    // link's mesh an `Asset3D` in the link's frame; the same frames and static transforms as
    // the importer gives for that file on its own, so a dropped `scene.urdf` lines up), and the
    // drawer's link moved by its joint exactly as the part.
    use rerun::external::re_importer::UrdfTree;
    let root = "/world/environment/iai_cabinets";
    let drawer = format!("{root}/collision_geometries/mesh/cabinet1_drawer_middle/collision_0");
    assert!(has(&drawer, "Asset3D:blob") && has(&drawer, "CoordinateFrame:frame"), "{drawer}: {:?}", ents.get(&drawer));
    let tree = UrdfTree::from_file_path(ds.join("iai_cabinets/scene.urdf"), Some("world/environment".into())).unwrap();
    let mut theirs = Vec::new();
    tree.emit(&mut |c| theirs.push(c), &rerun::time::TimePoint::STATIC, true).unwrap();
    let ours = chunks_of(&rec);
    let (tf, of) = (coordinate_frames(&theirs), coordinate_frames(&ours));
    assert_eq!(tf.get(root), of.get(root), "the root link's frame");
    for (path, f) in tf.iter().filter(|(p, _)| p.contains("/collision_geometries/")) {
        assert_eq!(of.get(path), Some(f), "{path}");
    }
    let their_static: Vec<FrameTransform> =
        frame_transforms(&theirs, "/tf_static").into_iter().map(|(_, t)| t).collect();
    let our_static: Vec<FrameTransform> =
        frame_transforms(&ours, "/world/environment/tf_static").into_iter().map(|(_, t)| t).collect();
    assert_eq!(their_static.len(), our_static.len());
    for t in &their_static {
        assert!(our_static.iter().any(|o| same_pose(o, t)), "{t:?}");
    }
    // World pose of a frame: up the static tree, the moving joint at its step.
    let iso = |t: &FrameTransform| {
        let q = nalgebra::Quaternion::new(t.3[3] as f64, t.3[0] as f64, t.3[1] as f64, t.3[2] as f64);
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(t.2[0] as f64, t.2[1] as f64, t.2[2] as f64),
            nalgebra::UnitQuaternion::from_quaternion(q),
        )
    };
    let moving = frame_transforms(&ours, "/world/environment/transforms");
    let world_of = |frame: &str, step: i64| {
        let mut pose = nalgebra::Isometry3::identity();
        let mut f = frame.to_string();
        while let Some(t) = moving
            .iter()
            .find(|(s, t)| *s == Some(step) && t.1 == f)
            .map(|(_, t)| t)
            .or_else(|| our_static.iter().find(|t| t.1 == f))
        {
            pose = iso(t) * pose;
            f = t.0.clone();
        }
        assert_eq!(f, "mpao_world", "{frame}: up to the environment's root");
        pose
    };
    let part = frame_transforms(&ours, "/world/object/part");
    let part_at = |k: i64| {
        // The part's transform rows carry no frames: read them as plain transforms.
        let c = ours.iter().filter(|c| c.entity_path().to_string() == "/world/object/part");
        let mut out = None;
        for c in c {
            let steps = c.timelines().get(&"step".into()).map(|t| t.times_raw().to_vec());
            let ts: Vec<_> = c
                .iter_component::<rerun::components::Translation3D>(
                    rerun::Transform3D::descriptor_translation().component,
                )
                .collect();
            let qs: Vec<_> = c
                .iter_component::<rerun::components::RotationQuat>(
                    rerun::Transform3D::descriptor_quaternion().component,
                )
                .collect();
            for r in 0..c.num_rows() {
                if steps.as_ref().is_some_and(|s| s[r] == k)
                    && let (Some(t), Some(q)) = (ts.get(r).and_then(|v| v.first()), qs.get(r).and_then(|v| v.first()))
                {
                    out = Some(iso(&(String::new(), String::new(), (t.0).0, (q.0).0)));
                }
            }
        }
        out.unwrap_or_else(|| panic!("part at step {k}"))
    };
    assert!(part.is_empty(), "the part is placed by the implicit tree");
    let n = moving.len() as i64;
    assert!(n > 10, "{n} steps of the drawer's joint");
    let (l0, p0) = (world_of("cabinet1_drawer_middle", 0), part_at(0));
    for k in [n / 2, n - 1] {
        let link = world_of("cabinet1_drawer_middle", k) * l0.inverse();
        let moved = part_at(k) * p0.inverse();
        let d = (link.translation.vector - moved.translation.vector).norm();
        assert!(d < 1e-4 && link.rotation.angle_to(&moved.rotation) < 1e-4, "step {k}: link {link} vs part {moved}");
        assert!(moved.translation.vector.norm() > 0.05 || k == 0, "the drawer opens: {moved}");
    }
}

/// A recording that cannot be written or sent is one line naming the problem, exit 1, and
/// nothing written: a path below a file, `--spawn` with no viewer installed. A folder that does
/// not exist yet is made, as for every output of mpao.
#[test]
fn unwritable_recordings_and_missing_viewers_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, obj, _) = fixture(dir.path(), None);
    let file = dir.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    let below = file.join("x.rrd");
    let o = inspect(&scene, &obj, &["-o", below.to_str().unwrap(), "--grid-rows", "2", "--grid-cols", "2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("a_file"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    // No viewer on PATH.
    let empty = dir.path().join("empty-path");
    std::fs::create_dir(&empty).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mpao"))
        .args(["inspect", "--scene", scene.to_str().unwrap(), "--object", obj.to_str().unwrap(), "--spawn"])
        .args(["--grid-rows", "2", "--grid-cols", "2"])
        .env("PATH", &empty)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("no `rerun` viewer on PATH"), "{err}");
    let deep = dir.path().join("new/sub/x.rrd");
    let o = inspect(&scene, &obj, &["-o", deep.to_str().unwrap(), "--grid-rows", "2", "--grid-cols", "2"]);
    assert!(o.status.success() && deep.is_file(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The 3D positions the static `Points3D` of `entity` holds, read from `rerun rrd print -vvv`.
fn mpao_points(rec: &Path, entity: &str) -> Vec<[f64; 3]> {
    let (ok, out) = rr(&["rrd", "print", "-vvv", rec.to_str().unwrap()]);
    assert!(ok, "{out}");
    let chunk =
        out.split("Chunk(").find(|c| c.contains(&format!("- {entity} -"))).unwrap_or_else(|| panic!("no {entity}"));
    let re = regex::Regex::new(r"\[\[(-?[\d.e-]+), (-?[\d.e-]+), (-?[\d.e-]+)\]\]").unwrap();
    re.captures_iter(chunk).map(|c| [1, 2, 3].map(|k| c[k].parse::<f64>().unwrap())).collect()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Every chunk of a recording file, decoded with the SDK's own reader.
fn chunks_of(rec: &Path) -> Vec<rerun::log::Chunk> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::external::re_log_types::LogMsg;
    let file = std::io::BufReader::new(std::fs::File::open(rec).unwrap());
    DecoderApp::decode_lazy(file)
        .filter_map(|m| match m.unwrap() {
            LogMsg::ArrowMsg(_, a) => Some(rerun::log::Chunk::from_arrow_msg(&a).unwrap()),
            _ => None,
        })
        .collect()
}

/// One named-frame transform: (parent, child, translation, quaternion xyzw), with its step.
type FrameTransform = (String, String, [f32; 3], [f32; 4]);

/// The `Transform3D` rows of `entity` with parent and child frames, and each row's `step`
/// (None: static).
fn frame_transforms(chunks: &[rerun::log::Chunk], entity: &str) -> Vec<(Option<i64>, FrameTransform)> {
    use rerun::components::{RotationQuat, TransformFrameId, Translation3D};
    let mut out = Vec::new();
    for c in chunks.iter().filter(|c| c.entity_path().to_string() == entity) {
        let id = |d: rerun::ComponentDescriptor| d.component;
        let parents: Vec<_> =
            c.iter_component::<TransformFrameId>(id(rerun::Transform3D::descriptor_parent_frame())).collect();
        let children: Vec<_> =
            c.iter_component::<TransformFrameId>(id(rerun::Transform3D::descriptor_child_frame())).collect();
        let ts: Vec<_> = c.iter_component::<Translation3D>(id(rerun::Transform3D::descriptor_translation())).collect();
        let qs: Vec<_> = c.iter_component::<RotationQuat>(id(rerun::Transform3D::descriptor_quaternion())).collect();
        let steps = c.timelines().get(&"step".into()).map(|t| t.times_raw().to_vec());
        for r in 0..c.num_rows() {
            let (Some(p), Some(ch)) = (parents.get(r).and_then(|v| v.first()), children.get(r).and_then(|v| v.first()))
            else {
                continue;
            };
            let t = ts.get(r).and_then(|v| v.first()).map_or([0.0; 3], |t| (t.0).0);
            let q = qs.get(r).and_then(|v| v.first()).map_or([0.0, 0.0, 0.0, 1.0], |q| (q.0).0);
            out.push((steps.as_ref().map(|s| s[r]), (p.0.as_str().to_string(), ch.0.as_str().to_string(), t, q)));
        }
    }
    out
}

/// Entity path -> its `CoordinateFrame`.
fn coordinate_frames(chunks: &[rerun::log::Chunk]) -> BTreeMap<String, String> {
    let id = rerun::CoordinateFrame::descriptor_frame().component;
    let mut m = BTreeMap::new();
    for c in chunks {
        for f in c.iter_component::<rerun::components::TransformFrameId>(id) {
            if let Some(f) = f.first() {
                m.insert(c.entity_path().to_string(), f.0.as_str().to_string());
            }
        }
    }
    m
}

fn same_pose(a: &FrameTransform, b: &FrameTransform) -> bool {
    let dt = (0..3).map(|k| (a.2[k] - b.2[k]).abs()).fold(0.0, f32::max);
    // q and -q are the same rotation.
    let dot: f32 = (0..4).map(|k| a.3[k] * b.3[k]).sum();
    a.0 == b.0 && a.1 == b.1 && dt < 1e-5 && 1.0 - dot.abs() < 1e-5
}

/// The robot is laid out as Rerun's own URDF importer lays out the same URDF (the importer's
/// output for `mpao robot urdf`'s file is the oracle), so a user dropping that file into the
/// viewer sees it line up: the same frame names for the root and every link's visual and
/// collision geometry, the same static joint transforms on the same entity (`tf_static`), the
/// joints animated on `transforms` by exactly the transforms the importer's own joint
/// function gives for the plan's joint values, and the robot placed at the plan's base.
#[test]
fn robot_is_logged_as_rerun_urdf_importer_logs_it() {
    use rerun::external::re_importer::{UrdfTree, urdf_joint_transform::internal::compute_joint_transform};
    let dir = tempfile::tempdir().unwrap();
    let (scene, obj, _) = fixture(dir.path(), None);
    let rec = dir.path().join("drawer.rrd");
    let o = inspect(&scene, &obj, &["-o", rec.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The plan shown: "candidate N" on stdout; the same plan's joint values from `mpao plan`.
    let said = String::from_utf8_lossy(&o.stdout).into_owned();
    let i: usize = said
        .split("candidate ")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{said}"));
    let plan = plan_of(&scene, &obj, i, &dir.path().join("plan.json"));
    let h = plan["column_height"].as_f64().unwrap();
    let urdf = dir.path().join("panda.urdf");
    std::fs::write(&urdf, mpao::robot::panda::urdf(h)).unwrap();

    let tree = UrdfTree::from_file_path(&urdf, Some("world/robot".into())).unwrap();
    let mut theirs = Vec::new();
    tree.emit(&mut |c| theirs.push(c), &rerun::time::TimePoint::STATIC, true).unwrap();
    let ours = chunks_of(&rec);

    // Frames: the root's, and every link's geometry in that link's frame, in the same subtree
    // (visual or collision) of the same link.
    let (their_frames, our_frames) = (coordinate_frames(&theirs), coordinate_frames(&ours));
    let root = "/world/robot/panda_column";
    assert_eq!(their_frames.get(root), Some(&"column".to_string()));
    assert_eq!(our_frames.get(root), their_frames.get(root), "the root link's frame");
    // (kind, link) of a geometry entity, from its path.
    let key = |path: &str| {
        let rest = path.strip_prefix(&format!("{root}/"))?;
        let parts: Vec<&str> = rest.split('/').collect();
        match parts.as_slice() {
            ["visual_geometries", link, _] => Some(("visual", link.to_string())),
            ["collision_geometries", _, link, _] => Some(("collision", link.to_string())),
            _ => None,
        }
    };
    let by_key = |frames: &BTreeMap<String, String>| {
        let mut m: BTreeMap<(&str, String), BTreeSet<String>> = BTreeMap::new();
        for (p, f) in frames {
            if let Some(k) = key(p) {
                m.entry(k).or_default().insert(f.clone());
            }
        }
        m
    };
    let (their_geo, our_geo) = (by_key(&their_frames), by_key(&our_frames));
    assert!(their_geo.len() >= 20, "{their_geo:?}");
    for (k, f) in &their_geo {
        assert_eq!(our_geo.get(k), Some(f), "{k:?}: the importer's geometry frames vs ours");
    }

    // The static joint transforms: every one the importer writes, the same on `/tf_static`.
    let their_static: Vec<FrameTransform> =
        frame_transforms(&theirs, "/tf_static").into_iter().map(|(_, t)| t).collect();
    let our_static: Vec<FrameTransform> = frame_transforms(&ours, "/tf_static")
        .into_iter()
        .map(|(s, t)| {
            assert_eq!(s, None, "static");
            t
        })
        .collect();
    assert_eq!(their_static.len(), 13, "{their_static:?}");
    for t in &their_static {
        assert!(our_static.iter().any(|o| same_pose(o, t)), "{t:?} not in {our_static:?}");
    }

    // Placement: the world's frame to the root link's, at the plan's base.
    let placed = frame_transforms(&ours, "/world/robot");
    assert_eq!(placed.len(), 1);
    let (_, (parent, child, t, _)) = &placed[0];
    assert_eq!((parent.as_str(), child.as_str()), ("tf#/world", "column"));
    let b = &plan["base_pose"];
    for k in 0..3 {
        assert!((t[k] as f64 - b[k][3].as_f64().unwrap()).abs() < 1e-5, "base {t:?} vs {b}");
    }

    // The joints per step: the importer's transform for the plan's joint value.
    let robot = mpao::io::robot::panda_model(h).unwrap();
    let joint_of = |child: &str| robot.joints.iter().find(|j| robot.links[j.child].name == child).unwrap();
    let chain: Vec<String> =
        mpao::io::robot::panda_robots(&[h]).unwrap()[0].robot.kin.joints().iter().map(|j| j.name.clone()).collect();
    let steps = plan["steps"].as_array().unwrap();
    let moving = frame_transforms(&ours, "/transforms");
    assert!(moving.len() >= 7 * steps.len(), "{} rows for {} steps", moving.len(), steps.len());
    let mut checked = 0;
    for (step, ours_t) in &moving {
        let k = step.expect("on the step timeline") as usize;
        let q = steps[k]["q"].as_array().unwrap();
        let joint = tree.get_joint_by_name(&joint_of(&ours_t.1).name).unwrap();
        let value = match chain.iter().position(|n| *n == joint.name) {
            Some(c) => q[c].as_f64().unwrap(),
            // Held joints (the fingers): the value mpao holds them at, within their limits.
            None => {
                let a = joint.axis.xyz.0;
                let o = joint.origin.xyz.0;
                let v: f64 = (0..3).map(|d| (ours_t.2[d] as f64 - o[d]) * a[d]).sum();
                assert!((joint.limit.lower - 1e-6..=joint.limit.upper + 1e-6).contains(&v), "{}: {v}", joint.name);
                v
            }
        };
        let r = compute_joint_transform(joint, value, false).unwrap();
        let theirs_t = (r.parent_frame, r.child_frame, r.translation.to_array(), r.quaternion.to_array());
        assert!(same_pose(ours_t, &theirs_t), "step {k}: ours {ours_t:?} vs the importer's {theirs_t:?}");
        checked += 1;
    }
    assert!(checked >= 7 * steps.len());
}

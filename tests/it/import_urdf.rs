//! `mpao import-urdf` on real geometry: a trimmed copy of the IAI Bremen apartment's kitchen
//! (`tests/fixtures/iai_cabinets`, MIT, from code-iai/iai_maps). The imported waypoints are
//! checked against the environment's own kinematics as pinocchio reads its URDF; the part's
//! own meshes are what plans are checked against; bad environments are named, never a panic.

use crate::common;

use common::{mpao, s};
use mpao::geometry::TriMesh;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture() -> PathBuf {
    crate::common::root().join("tests/fixtures/iai_cabinets")
}

fn urdf() -> PathBuf {
    fixture().join("iai_apartment/urdf/cabinets.urdf")
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap()
}

/// The fixture imported into `dir`, with its handle links only (the two drawers without a
/// handle link left out, as before synthesized interaction points).
fn import(dir: &Path) -> PathBuf {
    import_with(dir, &["--no-synthesized-handles"])
}

fn import_with(dir: &Path, extra: &[&str]) -> PathBuf {
    let out = dir.join("iai");
    let (u, f) = (urdf(), fixture());
    let mut a = vec!["import-urdf", s(&u), "--package-path", s(&f), "--out", s(&out)];
    a.extend_from_slice(extra);
    let o = mpao(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

#[test]
fn the_fixture_imports_with_every_joint_accounted_for() {
    let dir = tempfile::tempdir().unwrap();
    let out = import(dir.path());
    let r = read(&out.join("import.json"));
    let imported: Vec<(String, String)> = r["imported"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| (o["joint"].as_str().unwrap().to_string(), o["articulation"].as_str().unwrap().to_string()))
        .collect();
    let want = [
        ("cabinet1_door_top_left_joint", "vertical_hinge_left"),
        ("cabinet1_drawer_middle_joint", "prismatic"),
        ("cabinet1_drawer_bottom_joint", "prismatic"),
        ("cabinet7_door_bottom_left_joint", "down_hinge"),
        ("dishwasher_drawer_middle_joint", "prismatic"),
    ];
    assert_eq!(imported, want.map(|(a, b)| (a.to_string(), b.to_string())), "{r}");
    let skipped: Vec<(String, String)> = r["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| (o["joint"].as_str().unwrap().to_string(), o["reason"].as_str().unwrap().to_string()))
        .collect();
    let want_skipped = [
        ("cabinet2_door_out_joint", "mimic_slave"),
        ("cabinet2_door_left_joint", "chain_deeper_than_one_movable_joint"),
        ("cabinet2_drawer_small_joint", "no_handle"),
        ("cabinet2_drawer_big_joint", "no_handle"),
    ];
    assert_eq!(skipped, want_skipped.map(|(a, b)| (a.to_string(), b.to_string())));
    assert_eq!(r["movable_joints"], 9, "every movable joint is imported or listed");
    // By default the two drawers without a handle link get synthesized interaction points.
    let d = tempfile::tempdir().unwrap();
    let r2 = read(&import_with(d.path(), &[]).join("import.json"));
    let synthesized: Vec<&str> = r2["imported"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["synthesized_handle"] == true)
        .map(|o| o["joint"].as_str().unwrap())
        .collect();
    assert_eq!(synthesized, ["cabinet2_drawer_small_joint", "cabinet2_drawer_big_joint"], "{r2}");
    assert_eq!(r2["imported"].as_array().unwrap().len(), 7);
    // A one-scene dataset every command reads: the objects are version 2, with their meshes.
    let m = read(&out.join("dataset.json"));
    assert_eq!(
        (m["scenes"][0]["name"].as_str(), m["scenes"][0]["split"].as_str()),
        (Some("iai_cabinets"), Some("test"))
    );
    let objects = m["scenes"][0]["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 5);
    let drawer = read(&out.join(objects[1].as_str().unwrap()));
    assert_eq!((drawer["version"].as_u64(), drawer["category"].as_str()), (Some(2), Some("drawer")));
    assert_eq!(drawer["handle"]["kind"], "bar");
    assert!((drawer["range"].as_f64().unwrap() - 0.45).abs() < 1e-12, "the joint's upper limit");
    let stats = mpao(&[
        "check",
        "--scene",
        s(&out.join("iai_cabinets/scene.obj")),
        "--object",
        s(&out.join(objects[1].as_str().unwrap())),
    ]);
    assert!(!String::from_utf8_lossy(&stats.stderr).contains("panicked"));
}

/// The scene without a part loses exactly the part's triangles (body and handle), and the
/// part's body is what the arm is checked against: a drawer box, not a slab.
#[test]
fn the_part_is_its_own_meshes_and_leaves_the_scene_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let out = import(dir.path());
    let scene_path = out.join("iai_cabinets/scene.obj");
    let obj_path = out.join("iai_cabinets/objects/iai_cabinets_01_cabinet1_drawer_middle_joint.json");
    let p = mpao::pipeline::prepare(&scene_path, &obj_path, mpao::io::scene_mesh::Up::Z).unwrap();
    let part = p.obj.part.as_ref().expect("a version-2 object has its part");
    let (body, handle): (&TriMesh, &TriMesh) = (&part.body, &part.handle);
    assert!(body.triangles.len() > 100 && handle.triangles.len() > 10);
    assert_eq!(
        p.scene.mesh.triangles.len() - p.stat.mesh.triangles.len(),
        body.triangles.len() + handle.triangles.len()
    );
    let art = mpao::object::articulation::Articulation::new(&p.obj);
    assert!(matches!(art.shape, mpao::object::articulation::PartShape::Mesh { .. }));
    // Labels with the real drawer: feasible plans exist, and they differ from the slab's.
    let labels = |obj: &mpao::object::ArticulatedObject| {
        let d = mpao::pipeline::Decode::preset(mpao::pipeline::Decoder::Dense);
        let robots = d.robots().unwrap();
        let l = d.label(obj, &p.scene, &p.stat, &robots).unwrap();
        l.candidates.iter().map(|c| c.outcome.success).collect::<Vec<bool>>()
    };
    let real = labels(&p.obj);
    assert!(real.iter().any(|&f| f), "the fixture's middle drawer is solvable");
    let slab = labels(&mpao::object::ArticulatedObject { part: None, ..p.obj.clone() });
    assert_ne!(real, slab, "the part's own body is what is checked");
}

/// Every imported waypoint against the environment's own kinematics (pinocchio, the URDF
/// parsed independently): the handle point moved by the joint, within 1 mm at all 10
/// waypoints, and the gripper turning with the handle link.
#[test]
fn waypoints_follow_the_environments_own_kinematics() {
    let dir = tempfile::tempdir().unwrap();
    let out = import_with(dir.path(), &[]);
    let r = read(&out.join("import.json"));
    let m = read(&out.join("dataset.json"));
    let files: Vec<PathBuf> =
        m["scenes"][0]["objects"].as_array().unwrap().iter().map(|o| out.join(o.as_str().unwrap())).collect();
    let scene = out.join("iai_cabinets/scene.obj");
    let mut queries = Vec::new();
    let mut waypoints = Vec::new();
    for (o, file) in r["imported"].as_array().unwrap().iter().zip(&files) {
        let obj = read(file);
        let plan = dir.path().join("plan.json");
        let p = mpao(&["plan", "--scene", s(&scene), "--object", s(file), "--candidate", "0", "--out", s(&plan)]);
        assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
        let w: Vec<[[f64; 4]; 4]> = serde_json::from_value(read(&plan)["waypoints"].clone()).unwrap();
        waypoints.push(w);
        queries.push(serde_json::json!({
            "joint": o["joint"], "handle_link": o["handle_link"], "sign": o["direction"],
            "point": obj["handle"]["point"], "mpao_range": obj["range"],
        }));
    }
    let q = dir.path().join("objects.json");
    std::fs::write(&q, serde_json::to_string(&queries).unwrap()).unwrap();
    let script = crate::common::root().join("tests/oracles/pinocchio_environment.py");
    let o = Command::new(common::pinocchio_venv().join("bin/python")).arg(script).arg(urdf()).arg(&q).output().unwrap();
    assert!(o.status.success(), "pinocchio: {}", String::from_utf8_lossy(&o.stderr));
    let pin: Vec<Value> = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(pin.len(), 7);
    for (k, ((p, w), query)) in pin.iter().zip(&waypoints).zip(&queries).enumerate() {
        // The range is the joint's own limit in the direction it opens.
        let (theirs, ours) = (p["range"].as_f64().unwrap(), query["mpao_range"].as_f64().unwrap());
        assert!((theirs - ours).abs() < 1e-9, "object {k}: range {ours}, the URDF's limit {theirs}");
        let states = p["states"].as_array().unwrap();
        assert_eq!((states.len(), w.len()), (10, 10));
        let rot = |m: &[[f64; 4]; 4]| nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
        let w0 = rot(&w[0]);
        for (t, (st, wt)) in states.iter().zip(w).enumerate() {
            let p: [f64; 3] = serde_json::from_value(st["point"].clone()).unwrap();
            let d = nalgebra::Vector3::new(p[0] - wt[0][3], p[1] - wt[1][3], p[2] - wt[2][3]).norm();
            assert!(d < 1e-3, "object {k} waypoint {t}: {d} m from pinocchio's handle point");
            let r: [[f64; 3]; 3] = serde_json::from_value(st["rotation"].clone()).unwrap();
            let turned = nalgebra::Matrix3::from_fn(|i, j| r[i][j]) * w0;
            let angle = nalgebra::Rotation3::from_matrix(&(turned.transpose() * rot(wt))).angle();
            assert!(angle < 1e-3, "object {k} waypoint {t}: the gripper is {angle} rad off the handle link's turn");
        }
        // The last waypoint really moved: by the joint's range.
        let moved =
            nalgebra::Vector3::new(w[9][0][3] - w[0][0][3], w[9][1][3] - w[0][1][3], w[9][2][3] - w[0][2][3]).norm();
        assert!(moved > 0.1, "object {k} moved {moved} m");
    }
}

/// A URDF (with `body` for its links and joints) and its meshes under a package folder.
fn env_urdf(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(format!("{name}.urdf"));
    std::fs::write(&p, format!("<robot name='{name}'>{body}</robot>")).unwrap();
    p
}

const CABINET: &str = "
<link name='root'/>
<joint name='base' type='fixed'><parent link='root'/><child link='carcass'/><origin xyz='0 0 0.45'/></joint>
<link name='carcass'><collision><geometry><box size='0.6 0.6 0.9'/></geometry></collision></link>
<joint name='drawer_joint' type='prismatic'><parent link='carcass'/><child link='drawer'/>
  <origin xyz='0.31 0 0.2'/><axis xyz='1 0 0'/><limit lower='0' upper='0.4' effort='1' velocity='1'/></joint>
<link name='drawer'><collision><origin xyz='-0.25 0 0'/><geometry><box size='0.5 0.5 0.2'/></geometry></collision></link>
<joint name='drawer_handle_joint' type='fixed'><parent link='drawer'/><child link='drawer_handle'/><origin xyz='0.03 0 0'/></joint>
<link name='drawer_handle'><collision><geometry><box size='0.02 0.2 0.02'/></geometry></collision></link>
";

#[test]
fn bad_environments_are_named_and_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let run = |urdf: &Path, extra: &[&str]| {
        let mut a = vec!["import-urdf", s(urdf), "--out"];
        let out = dir.path().join("out");
        let out = s(&out).to_string();
        a.push(&out);
        a.extend_from_slice(extra);
        let o = mpao(&a);
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    // A good one imports; its drawer pulls out along +x, its handle 3 cm in front of its box.
    let good = env_urdf(dir.path(), "good", CABINET);
    let (code, err) = run(&good, &[]);
    assert_eq!(code, Some(0), "{err}");
    let drawer = || read(&dir.path().join("out/good/objects/good_00_drawer_joint.json"));
    let d = drawer();
    let h: [f64; 3] = serde_json::from_value(d["handle"]["point"].clone()).unwrap();
    assert!((h[0] - 0.34).abs() < 1e-6 && h[1].abs() < 1e-6 && (h[2] - 0.65).abs() < 1e-6, "{d}");
    assert_eq!((d["articulation"].as_str(), d["range"].as_f64()), (Some("prismatic"), Some(0.4)));
    // --pose places the base link: turned a quarter about z, then moved.
    let (code, err) = run(&good, &["--pose", "1,2,0,1.5707963267948966"]);
    assert_eq!(code, Some(0), "{err}");
    let h2: [f64; 3] = serde_json::from_value(drawer()["handle"]["point"].clone()).unwrap();
    assert!((h2[0] - 1.0).abs() < 1e-6 && (h2[1] - 2.34).abs() < 1e-6 && (h2[2] - 0.65).abs() < 1e-6, "{h2:?}");
    // Broken structure: an error naming the file and the element.
    let cases: Vec<(String, &str)> = vec![
        (
            CABINET.replace(
                "<parent link='carcass'/><child link='drawer'/>",
                "<parent link='nope'/><child link='drawer'/>",
            ),
            "parent link 'nope'",
        ),
        (CABINET.replace("<child link='drawer_handle'/>", "<child link='ghost'/>"), "child link 'ghost'"),
        (CABINET.replace("<axis xyz='1 0 0'/>", "<axis xyz='0 0 0'/>"), "axis"),
        (CABINET.replace("lower='0' upper='0.4'", "lower='0.4' upper='0'"), "limit"),
        (CABINET.replace("lower='0' upper='0.4'", "lower='nan' upper='0.4'"), "limit"),
        (
            CABINET.to_string()
                + "<joint name='loop' type='fixed'><parent link='drawer_handle'/><child link='root'/></joint>",
            "cycle",
        ),
    ];
    for (k, (body, want)) in cases.iter().enumerate() {
        let u = env_urdf(dir.path(), &format!("bad{k}"), body);
        let (code, err) = run(&u, &[]);
        assert_eq!(code, Some(1), "case {k}: {err}");
        assert!(
            err.contains(&format!("bad{k}.urdf")) && err.contains(want) && !err.contains("panicked"),
            "case {k}: {err}"
        );
    }
    // A mesh that cannot be found: named in import.json, the rest imported.
    let missing = CABINET.replace("<box size='0.6 0.6 0.9'/>", "<mesh filename='carcass_missing.stl'/>");
    let u = env_urdf(dir.path(), "missing_mesh", &missing);
    let (code, err) = run(&u, &[]);
    assert_eq!(code, Some(0), "{err}");
    let r = read(&dir.path().join("out/import.json"));
    assert!(r["unreadable_meshes"][0]["problem"].as_str().unwrap().contains("carcass_missing.stl"), "{r}");
    // No handle link matches (and none synthesized): nothing importable, exit 1, saying why.
    let (code, err) = run(&good, &["--handle-pattern", "knob$", "--no-synthesized-handles"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("no link matches --handle-pattern 'knob$'"), "{err}");
    // An empty or malformed pattern is a command-line mistake.
    for bad in ["", "(unclosed"] {
        let (code, err) = run(&good, &["--handle-pattern", bad]);
        assert_eq!(code, Some(2), "{bad}: {err}");
    }
    // A part the size of a knob is left out with its reason.
    let tap = CABINET.replace("<box size='0.5 0.5 0.2'/>", "<box size='0.03 0.03 0.03'/>");
    let u = env_urdf(dir.path(), "tap", &tap);
    let (code, _) = run(&u, &[]);
    assert_eq!(code, Some(1));
    let r = read(&dir.path().join("out/import.json"));
    assert_eq!(r["skipped"][0]["reason"], "knob_sized_part", "{r}");
}

/// The whole pipeline reads an imported environment: labels of every object, stats, a prior,
/// an evaluation (checked against a real search), a search, a render, the overview.
#[test]
fn every_command_reads_an_imported_environment() {
    let dir = tempfile::tempdir().unwrap();
    let out = import(dir.path());
    let labels = dir.path().join("labels");
    let ok = |args: &[&str]| {
        let o = mpao(args);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    ok(&["label", "--dataset", s(&out), "--out", s(&labels), "--decoder", "paper"]);
    let stats = ok(&["stats", s(&labels), "--json"]);
    let v: Value = serde_json::from_str(&stats).unwrap();
    assert_eq!(v["prismatic"]["objects"], 3, "{v}");
    let prior = dir.path().join("prior.json");
    ok(&["prior", "--labels", s(&labels), "--dataset", s(&out), "--split", "test", "--out", s(&prior)]);
    let eval = dir.path().join("eval");
    let said = ok(&[
        "eval",
        "--dataset",
        s(&out),
        "--labels",
        s(&labels),
        "--scorer",
        "random",
        "--scorer",
        &format!("prior:{}", s(&prior)),
        "--decode",
        "--decoder",
        "paper",
        "--out",
        s(&eval),
    ]);
    assert!(said.contains("search and labels agree on every try of every object"), "{said}");
    let first = out.join("iai_cabinets/objects/iai_cabinets_01_cabinet1_drawer_middle_joint.json");
    let scene = out.join("iai_cabinets/scene.obj");
    let o = mpao(&["search", "--scene", s(&scene), "--object", s(&first), "--scorer", "random", "--decoder", "paper"]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", String::from_utf8_lossy(&o.stderr));
    ok(&["render", "--scene", s(&scene), "--object", s(&first), "--out", s(&dir.path().join("views"))]);
    ok(&["overview", "--dataset", s(&out), "--labels", s(&labels), "-o", s(&dir.path().join("overview.rrd"))]);
}

/// Version 2 object files: the part's meshes are read with the object; a missing mesh, or a
/// part in a version-1 file, is an error naming the file.
#[test]
fn object_files_with_a_part_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let out = import(dir.path());
    let file = out.join("iai_cabinets/objects/iai_cabinets_01_cabinet1_drawer_middle_joint.json");
    let mut v = read(&file);
    let obj = mpao::io::object::load_object(&file).unwrap();
    assert!(obj.part.as_ref().is_some_and(|p| !p.body.triangles.is_empty()));
    let write = |v: &Value| {
        let p = dir.path().join("iai/iai_cabinets/objects/edited.json");
        std::fs::write(&p, v.to_string()).unwrap();
        mpao::io::object::load_object(&p).map(|_| ()).map_err(|e| e.to_string())
    };
    v["part"]["body"] = "missing.body.obj".into();
    let e = write(&v).unwrap_err();
    assert!(e.contains("edited.json") && e.contains("part.body") && e.contains("missing.body.obj"), "{e}");
    let mut v1 = read(&file);
    v1["version"] = 1.into();
    let e = write(&v1).unwrap_err();
    assert!(e.contains("edited.json") && e.contains("version 2"), "{e}");
}

// ---- PartNet-Mobility folders and the conventions of other public assets ----

fn partnet(id: &str) -> PathBuf {
    crate::common::root().join("tests/fixtures/partnet_like").join(id)
}

/// `import-urdf` of `src` into `out` with `extra` flags: exit code, stderr, import.json (if any).
fn import_into(src: &Path, out: &Path, extra: &[&str]) -> (Option<i32>, String, Option<Value>) {
    let mut a = vec!["import-urdf", s(src), "--out", s(out)];
    a.extend_from_slice(extra);
    let o = mpao(&a);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    let report = out.join("import.json");
    (o.status.code(), err, report.is_file().then(|| read(&report)))
}

/// The 4×4 `urdf_to_world` of an import report.
fn urdf_to_world(r: &Value) -> nalgebra::Matrix4<f64> {
    let m: [[f64; 4]; 4] = serde_json::from_value(r["urdf_to_world"].clone()).unwrap();
    nalgebra::Matrix4::from_fn(|i, j| m[i][j])
}

/// A point of the fixtures' own (raw, y-up, front +z) frame in the world: through the base
/// joint's rotation (rpy π/2, 0, −π/2: raw (x, y, z) → (−z, −x, y)) and `urdf_to_world`.
fn raw_to_world(r: &Value, p: [f64; 3]) -> nalgebra::Point3<f64> {
    let m = urdf_to_world(r);
    let q = m * nalgebra::Vector4::new(-p[2], -p[0], p[1], 1.0);
    nalgebra::Point3::new(q.x, q.y, q.z)
}

/// Per imported object: joint, type, handle visual, synthesized, category.
type ImportedRow = (String, String, Value, bool, String);
/// Per joint left out: joint, reason, label.
type SkippedRow = (String, String, String);

fn summary(r: &Value) -> (Vec<ImportedRow>, Vec<SkippedRow>) {
    let imported = r["imported"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                o["joint"].as_str().unwrap().to_string(),
                o["articulation"].as_str().unwrap().to_string(),
                o["handle_visual"].clone(),
                o["synthesized_handle"].as_bool().unwrap(),
                o["category"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let skipped = r["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                o["joint"].as_str().unwrap().to_string(),
                o["reason"].as_str().unwrap().to_string(),
                o["label"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect();
    (imported, skipped)
}

fn object_file(out: &Path, scene: &str, id: &str) -> Value {
    read(&out.join(scene).join("objects").join(format!("{id}.json")))
}

/// A PartNet-Mobility folder imports with the default options: doors and drawers become
/// objects (a handle-less drawer with a synthesized interaction point), the knob is left out by
/// its semantic label, the limits without effort/velocity are warnings, and the object is made
/// real-size by its category and stands on the floor.
#[test]
fn partnet_folders_import_at_real_size_by_their_semantics() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cab");
    let (code, err, r) = import_into(&partnet("9001"), &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    let r = r.unwrap();
    assert_eq!((r["source"].as_str(), r["semantics"].as_str()), (Some("partnet_mobility"), Some("semantics.txt")));
    assert_eq!((r["scene"].as_str(), r["model_cat"].as_str()), (Some("partnet_9001"), Some("StorageFurniture")));
    let (imported, skipped) = summary(&r);
    let want = [
        ("joint_0", "vertical_hinge_left", Value::from("handle-4"), false, "cabinet_door"),
        ("joint_1", "prismatic", Value::from("handle-15"), false, "drawer"),
        ("joint_2", "prismatic", Value::Null, true, "drawer"),
    ];
    assert_eq!(imported, want.map(|(a, b, c, d, e)| (a.into(), b.into(), c, d, e.into())), "{r}");
    assert_eq!(skipped, [("joint_3".to_string(), "not_openable".to_string(), "knob".to_string())], "{r}");
    let warnings = r["warnings"].to_string();
    assert!(warnings.contains("without effort/velocity on 4 joint(s)"), "{warnings}");
    // Real size: a storage furniture is 0.9 m tall (the raw geometry 1.03 units, knob included).
    let scale = r["scale"].as_f64().unwrap();
    assert!((scale - 0.9 / 1.03).abs() < 1e-6, "scale {scale}");
    let e: [f64; 3] = serde_json::from_value(r["extent"].clone()).unwrap();
    assert!((e[2] - 0.9).abs() < 1e-5 && (e[1] - 1.2 * scale).abs() < 1e-5, "{e:?}");
    assert!(r["scale_source"].as_str().unwrap().contains("StorageFurniture"), "{r}");
    // On the floor, centred: the scene's bounds from its own file.
    let (scene, _) =
        mpao::io::scene_mesh::load_scene_mesh(&out.join("partnet_9001/scene.obj"), mpao::io::scene_mesh::Up::Z)
            .unwrap();
    let (lo, hi) = scene.bounds().unwrap();
    assert!(lo[2].abs() < 1e-5 && (lo[0] + hi[0]).abs() < 1e-5 && (lo[1] + hi[1]).abs() < 1e-5, "{lo:?} {hi:?}");
    // The door's handle: the bar of three meshes named handle-4, vertical, at its centre.
    let door = object_file(&out, "partnet_9001", "partnet_9001_00_joint_0");
    assert_eq!(door["handle"]["kind"], "bar", "{door}");
    let d: [f64; 3] = serde_json::from_value(door["handle"]["direction"].clone()).unwrap();
    assert!(d[2].abs() > 0.999, "a vertical bar: {d:?}");
    let hp: [f64; 3] = serde_json::from_value(door["handle"]["point"].clone()).unwrap();
    let want = raw_to_world(&r, [-0.09, 0.0, 0.45]);
    assert!((nalgebra::Point3::from(hp) - want).norm() < 1e-5, "{hp:?} vs {want}");
    // The face is the door's front plane (not tilted by the handle's stand-off from the axis):
    // the bar's centre 2 cm (raw) in front of it.
    let face: [[f64; 3]; 4] = serde_json::from_value(door["face"].clone()).unwrap();
    let f = face.map(nalgebra::Point3::from);
    let n = (f[1] - f[0]).cross(&(f[3] - f[0])).normalize();
    assert!((n.x + 1.0).abs() < 1e-6, "the door faces −x: {n}");
    assert!(((nalgebra::Point3::from(hp) - f[0]).dot(&n) - 0.02 * scale).abs() < 1e-5, "{face:?}");
    // A slide scales with the object; a hinge's angle does not.
    let drawer = object_file(&out, "partnet_9001", "partnet_9001_01_joint_1");
    assert!((drawer["range"].as_f64().unwrap() - 0.5 * scale).abs() < 1e-9, "{drawer}");
    assert!((door["range"].as_f64().unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    // The push-to-open drawer: the middle of its front's top edge, 2 cm inside, marked.
    let push = object_file(&out, "partnet_9001", "partnet_9001_02_joint_2");
    assert_eq!(push["handle"]["synthesized"], true, "{push}");
    let pp: [f64; 3] = serde_json::from_value(push["handle"]["point"].clone()).unwrap();
    let want = raw_to_world(&r, [0.295, -0.01, 0.43]) - nalgebra::Vector3::new(0.0, 0.0, 0.02);
    assert!((nalgebra::Point3::from(pp) - want).norm() < 1e-5, "{pp:?} vs {want}");
    assert!(drawer["handle"].get("synthesized").is_none(), "found handles are not marked");

    // A microwave: 0.30 m tall, its handle-less door gets the free edge's middle (on the glass
    // front, 2 cm in from the edge opposite the hinge); the button and turntable are left out.
    let out = dir.path().join("mw");
    let (code, err, r) = import_into(&partnet("9002"), &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    let r = r.unwrap();
    let (imported, skipped) = summary(&r);
    assert_eq!(
        imported,
        [("joint_0".to_string(), "vertical_hinge_left".to_string(), Value::Null, true, "microwave".to_string())]
    );
    let skipped: Vec<(&str, &str, &str)> =
        skipped.iter().map(|(a, b, c)| (a.as_str(), b.as_str(), c.as_str())).collect();
    assert_eq!(skipped, [("joint_1", "not_openable", "button"), ("joint_2", "not_openable", "rotation_tray")]);
    let e: [f64; 3] = serde_json::from_value(r["extent"].clone()).unwrap();
    assert!((e[2] - 0.30).abs() < 1e-5, "{e:?}");
    let door = object_file(&out, "partnet_9002", "partnet_9002_00_joint_0");
    let pp: [f64; 3] = serde_json::from_value(door["handle"]["point"].clone()).unwrap();
    let want = raw_to_world(&r, [0.2, 0.0, 0.385]) + nalgebra::Vector3::new(0.0, 0.02, 0.0);
    assert!((nalgebra::Point3::from(pp) - want).norm() < 1e-5, "{pp:?} vs {want}");
    // --height and --scale override the table.
    let (code, err, r) = import_into(&partnet("9002"), &dir.path().join("mw2"), &["--height", "0.45"]);
    assert_eq!(code, Some(0), "{err}");
    assert!((r.unwrap()["extent"][2].as_f64().unwrap() - 0.45).abs() < 1e-5);
    let (code, err, r) = import_into(&partnet("9002"), &dir.path().join("mw3"), &["--scale", "2"]);
    assert_eq!(code, Some(0), "{err}");
    assert!((r.unwrap()["extent"][2].as_f64().unwrap() - 1.2).abs() < 1e-5);
}

/// A URDF with every effort and velocity written, for pinocchio (urdfdom needs them; the
/// kinematics do not depend on them).
fn with_rates(urdf: &Path, to: &Path) {
    let text = std::fs::read_to_string(urdf).unwrap();
    std::fs::write(to, text.replace("<limit ", "<limit effort=\"1\" velocity=\"1\" ")).unwrap();
}

/// Every imported PartNet waypoint against the object's own kinematics (pinocchio reading its
/// URDF), mapped through `urdf_to_world`: within 1 mm at all 10 waypoints, the gripper turning
/// with the part. Also run on real PartNet-Mobility folders when MPAO_PARTNET_DIRS names them
/// (e.g. SAPIEN's manualtest objects 40147 and 41083), since those cannot be shipped.
#[test]
fn partnet_waypoints_follow_the_objects_own_kinematics() {
    let mut folders = vec![partnet("9001"), partnet("9002")];
    if let Ok(more) = std::env::var("MPAO_PARTNET_DIRS") {
        folders.extend(std::env::split_paths(&more));
    }
    let dir = tempfile::tempdir().unwrap();
    for (f, folder) in folders.iter().enumerate() {
        let out = dir.path().join(format!("o{f}"));
        let (code, err, r) = import_into(folder, &out, &[]);
        assert_eq!(code, Some(0), "{}: {err}", folder.display());
        let r = r.unwrap();
        let m = urdf_to_world(&r);
        let scale = r["scale"].as_f64().unwrap();
        let inv = m.try_inverse().unwrap();
        let rot = m.fixed_view::<3, 3>(0, 0) / scale;
        let scene_name = r["scene"].as_str().unwrap();
        let scene = out.join(scene_name).join("scene.obj");
        let (mut queries, mut waypoints, mut ranges) = (Vec::new(), Vec::new(), Vec::new());
        for o in r["imported"].as_array().unwrap() {
            let file = out.join(scene_name).join("objects").join(format!("{}.json", o["id"].as_str().unwrap()));
            let obj = read(&file);
            let plan = dir.path().join("plan.json");
            let p = mpao(&["plan", "--scene", s(&scene), "--object", s(&file), "--candidate", "0", "--out", s(&plan)]);
            assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
            let w: Vec<[[f64; 4]; 4]> = serde_json::from_value(read(&plan)["waypoints"].clone()).unwrap();
            waypoints.push(w);
            let hp: [f64; 3] = serde_json::from_value(obj["handle"]["point"].clone()).unwrap();
            let local = inv * nalgebra::Vector4::new(hp[0], hp[1], hp[2], 1.0);
            queries.push(serde_json::json!({
                "joint": o["joint"], "handle_link": o["handle_link"], "sign": o["direction"],
                "point": [local.x, local.y, local.z],
            }));
            let unit = if o["articulation"] == "prismatic" { scale } else { 1.0 };
            ranges.push((obj["range"].as_f64().unwrap(), unit));
        }
        assert!(!queries.is_empty(), "{}: nothing imported", folder.display());
        let q = dir.path().join("objects.json");
        std::fs::write(&q, serde_json::to_string(&queries).unwrap()).unwrap();
        let urdf = dir.path().join(format!("rated{f}.urdf"));
        with_rates(&folder.join("mobility.urdf"), &urdf);
        let script = crate::common::root().join("tests/oracles/pinocchio_environment.py");
        let o =
            Command::new(common::pinocchio_venv().join("bin/python")).arg(script).arg(&urdf).arg(&q).output().unwrap();
        assert!(o.status.success(), "pinocchio: {}", String::from_utf8_lossy(&o.stderr));
        let pin: Vec<Value> = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(pin.len(), queries.len());
        for (k, ((p, w), (ours, unit))) in pin.iter().zip(&waypoints).zip(&ranges).enumerate() {
            let what = format!("{} object {k}", folder.display());
            let theirs = p["range"].as_f64().unwrap() * unit;
            assert!((theirs - ours).abs() < 1e-9, "{what}: range {ours}, the URDF's limit {theirs}");
            let states = p["states"].as_array().unwrap();
            assert_eq!((states.len(), w.len()), (10, 10));
            let wrot = |m: &[[f64; 4]; 4]| nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
            let w0 = wrot(&w[0]);
            for (t, (st, wt)) in states.iter().zip(w).enumerate() {
                let pt: [f64; 3] = serde_json::from_value(st["point"].clone()).unwrap();
                let pw = m * nalgebra::Vector4::new(pt[0], pt[1], pt[2], 1.0);
                let d = nalgebra::Vector3::new(pw.x - wt[0][3], pw.y - wt[1][3], pw.z - wt[2][3]).norm();
                assert!(d < 1e-3, "{what} waypoint {t}: {d} m from pinocchio's handle point");
                let r3: [[f64; 3]; 3] = serde_json::from_value(st["rotation"].clone()).unwrap();
                let turned = rot * nalgebra::Matrix3::from_fn(|i, j| r3[i][j]) * rot.transpose() * w0;
                let angle = nalgebra::Rotation3::from_matrix(&(turned.transpose() * wrot(wt))).angle();
                assert!(angle < 1e-3, "{what} waypoint {t}: the gripper is {angle} rad off the part's turn");
            }
        }
    }
}

/// Missing or broken semantic files, bad sizes, unreadable meshes: warnings or errors naming
/// the file, never a panic, never a non-openable part imported.
#[test]
fn partnet_bad_input_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let copy = |name: &str| {
        let to = dir.path().join(name);
        common::copy_dir(&partnet("9001"), &to);
        to
    };
    let joints = |r: &Value| summary(r).0.into_iter().map(|o| o.0).collect::<Vec<_>>();
    // Without semantics.txt: mobility_v2.json's labels, the same objects.
    let v2 = copy("v2only");
    std::fs::remove_file(v2.join("semantics.txt")).unwrap();
    let (code, err, r) = import_into(&v2, &dir.path().join("o1"), &[]);
    assert_eq!(code, Some(0), "{err}");
    let r = r.unwrap();
    assert_eq!(r["semantics"], "mobility_v2.json");
    assert_eq!(joints(&r), ["joint_0", "joint_1", "joint_2"]);
    assert!(r["warnings"].to_string().contains("read from mobility_v2.json"), "{r}");
    // Without either: names and geometry; the knob is knob-sized, the nameless push drawer has
    // no handle; no non-openable part comes in.
    std::fs::remove_file(v2.join("mobility_v2.json")).unwrap();
    let (code, err, r) = import_into(&v2, &dir.path().join("o2"), &[]);
    assert_eq!(code, Some(0), "{err}");
    let r = r.unwrap();
    assert_eq!(joints(&r), ["joint_0", "joint_1"]);
    let (_, skipped) = summary(&r);
    assert_eq!(skipped.iter().map(|s| s.1.as_str()).collect::<Vec<_>>(), ["no_handle", "knob_sized_part"]);
    assert!(r["warnings"].to_string().contains("names and geometry only"), "{r}");
    // A semantic file naming a link the URDF lacks: a warning naming it.
    let extra = copy("extra");
    let sem = extra.join("semantics.txt");
    std::fs::write(&sem, std::fs::read_to_string(&sem).unwrap() + "link_9 hinge door\n").unwrap();
    let (code, _, r) = import_into(&extra, &dir.path().join("o3"), &[]);
    assert_eq!(code, Some(0));
    assert!(r.unwrap()["warnings"].to_string().contains("names links the URDF lacks: link_9"));
    // A malformed one: an error naming the file and line.
    std::fs::write(&sem, "link_0 hinge\n").unwrap();
    let (code, err, _) = import_into(&extra, &dir.path().join("o4"), &[]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("semantics.txt") && err.contains("line 1"), "{err}");
    // A category the size table lacks: scale 1, said.
    let odd = copy("odd");
    std::fs::write(odd.join("meta.json"), r#"{"model_cat": "Spaceship"}"#).unwrap();
    let (code, _, r) = import_into(&odd, &dir.path().join("o5"), &[]);
    assert_eq!(code, Some(0));
    let r = r.unwrap();
    assert_eq!(r["scale"], 1.0);
    assert!(r["warnings"].to_string().contains("'Spaceship' is not in the size table"), "{r}");
    // A zero, negative or non-numeric size is a command-line mistake.
    for bad in [["--scale", "0"], ["--scale", "-1"], ["--height", "nan"]] {
        let (code, err, _) = import_into(&partnet("9001"), &dir.path().join("o6"), &bad);
        assert_eq!(code, Some(2), "{bad:?}: {err}");
        assert!(err.contains(bad[0]), "{err}");
    }
    // A folder without mobility.urdf.
    let (code, err, _) = import_into(dir.path(), &dir.path().join("o7"), &[]);
    assert_eq!(code, Some(1));
    assert!(err.contains("mobility.urdf"), "{err}");
    // A mesh that cannot be read (a broken GLB): named, the rest imported.
    let glb = copy("glb");
    std::fs::write(glb.join("textured_objs/broken.glb"), b"glTF not really").unwrap();
    let u = glb.join("mobility.urdf");
    let text =
        std::fs::read_to_string(&u).unwrap().replacen("textured_objs/original-19.obj", "textured_objs/broken.glb", 2);
    std::fs::write(&u, text).unwrap();
    let (code, err, r) = import_into(&glb, &dir.path().join("o8"), &[]);
    assert_eq!(code, Some(0), "{err}");
    assert!(r.unwrap()["unreadable_meshes"].to_string().contains("broken.glb"));
}

/// A binary glTF of one box, (lo, hi) corners, written here (not by the code under test).
fn glb_box(lo: [f32; 3], hi: [f32; 3]) -> Vec<u8> {
    let mut bin = Vec::new();
    for i in 0..8 {
        for k in 0..3 {
            bin.extend_from_slice(&(if i >> k & 1 == 1 { hi[k] } else { lo[k] }).to_le_bytes());
        }
    }
    for t in mpao::geometry::BOX_TRIANGLES {
        for i in t {
            bin.extend_from_slice(&i.to_le_bytes());
        }
    }
    let json = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5125, "count": 36, "type": "SCALAR"}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 96}, {"buffer": 0, "byteOffset": 96, "byteLength": 144}],
        "buffers": [{"byteLength": bin.len()}],
    });
    common::glb_container(json.to_string().as_bytes(), &bin)
}

/// Conventions of common assets: door pulls named `*_nob_link`, a fixed joint with a stale
/// `<mimic>`, vectors written with commas, and a Habitat-style door of GLB meshes (y up) with
/// its handle baked into the mesh.
#[test]
fn other_asset_conventions_import() {
    let dir = tempfile::tempdir().unwrap();
    let run = |urdf: &Path, name: &str| import_into(urdf, &dir.path().join(name), &[]);
    // A pull named like a knob, behind a fixed joint that still carries a mimic, origins with commas.
    let nob = CABINET
        .replace("drawer_handle", "drawer_nob_link")
        .replace("<child link='drawer_nob_link'/>", "<child link='drawer_nob_link'/><mimic joint='drawer_joint'/>")
        .replace("<origin xyz='0.31 0 0.2'/>", "<origin xyz='0.31, 0, 0.2'/>");
    let u = env_urdf(dir.path(), "nob", &nob);
    let (code, err, r) = run(&u, "nob");
    assert_eq!(code, Some(0), "{err}");
    let r = r.unwrap();
    let (imported, _) = summary(&r);
    assert_eq!((imported.len(), imported[0].0.as_str(), imported[0].3), (1, "drawer_joint", false), "{r}");
    assert_eq!(r["imported"][0]["handle_link"], "drawer_nob_link");
    let w = r["warnings"].to_string();
    assert!(w.contains("<mimic> on 1 fixed joint(s) ignored") && w.contains("written with commas"), "{w}");
    let d = read(&dir.path().join("nob/nob/objects/nob_00_drawer_joint.json"));
    let h: [f64; 3] = serde_json::from_value(d["handle"]["point"].clone()).unwrap();
    assert!((h[0] - 0.34).abs() < 1e-6 && (h[2] - 0.65).abs() < 1e-6, "{d}");
    // A GLB cabinet (glTF's y up: its 0.9 m height along y) and door in front of it (its front
    // at y = −0.32 once turned), hinged on its right edge, no handle.
    std::fs::write(dir.path().join("carcass.glb"), glb_box([-0.3, 0.0, -0.3], [0.3, 0.9, 0.3])).unwrap();
    std::fs::write(dir.path().join("door.glb"), glb_box([-0.6, 0.1, 0.0], [0.0, 0.8, 0.02])).unwrap();
    let habitat = "
<link name='root'><visual><geometry><mesh filename='carcass.glb' scale='1.0, 1.0, 1.0'/></geometry></visual></link>
<joint name='door1_joint' type='revolute'><parent link='root'/><child link='door1'/>
  <origin xyz='0.3 -0.3 0'/><axis xyz='0 0 1'/><limit lower='0' upper='1.57' effort='1' velocity='1'/></joint>
<link name='door1'><visual><geometry><mesh filename='door.glb' scale='1.0,1.0,1.0'/></geometry></visual></link>";
    let u = env_urdf(dir.path(), "habitat", habitat);
    let (code, err, r) = run(&u, "habitat");
    assert_eq!(code, Some(0), "{err}");
    let r = r.unwrap();
    let (imported, _) = summary(&r);
    assert_eq!(imported.len(), 1, "{r}");
    assert_eq!((imported[0].1.as_str(), imported[0].3), ("vertical_hinge_right", true), "{r}");
    // Turned to z up: the scene is 0.9 m tall, the door spans z 0.1..0.8.
    assert!((r["extent"][2].as_f64().unwrap() - 0.9).abs() < 1e-6, "{r}");
    let door = read(&dir.path().join("habitat/habitat/objects/habitat_00_door1_joint.json"));
    let face: [[f64; 3]; 4] = serde_json::from_value(door["face"].clone()).unwrap();
    let (zlo, zhi) = face.iter().fold((9.0f64, -9.0f64), |(a, b), p| (a.min(p[2]), b.max(p[2])));
    assert!((zlo - 0.1).abs() < 1e-6 && (zhi - 0.8).abs() < 1e-6, "{face:?}");
    // --gltf-keep-axes takes the file as it is: the scene then lies 0.6 m "tall".
    let (code, _, r) = import_into(&u, &dir.path().join("kept"), &["--gltf-keep-axes"]);
    assert!(code.is_some());
    assert!((r.unwrap()["extent"][2].as_f64().unwrap() - 0.6).abs() < 1e-6);
}

/// `generate --objects`: real objects placed in the kitchens where they belong (a storage
/// furniture under the counter, a microwave on it), facing the room like the procedural
/// fronts, recorded as real in the dataset, and labelled like any other object; without
/// `--objects` the scenes are the generator's own.
#[test]
fn real_objects_are_placed_in_generated_kitchens() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gen");
    let (a, b) = (partnet("9001"), partnet("9002"));
    let o = mpao(&["generate", "--scenes", "3", "--seed", "5", "--objects", s(&a), s(&b), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = read(&out.join("dataset.json"));
    let scenes = m["scenes"].as_array().unwrap();
    assert!(m["generator"].as_str().unwrap().contains("--objects"), "{m}");
    for sc in scenes {
        let name = sc["name"].as_str().unwrap();
        let real: Vec<&str> =
            sc["real"].as_array().map_or(vec![], |r| r.iter().map(|e| e["object"].as_str().unwrap()).collect());
        if name.starts_with("bathroom") {
            assert!(real.is_empty());
            continue;
        }
        // 9001's door and two drawers, 9002's door.
        assert_eq!(real.len(), 4, "{name}: {sc}");
        let listed: Vec<&str> = sc["objects"].as_array().unwrap().iter().map(|o| o.as_str().unwrap()).collect();
        let objects: Vec<Value> = listed.iter().map(|rel| read(&out.join(rel))).collect();
        let normal = |o: &Value| {
            let f: [[f64; 3]; 4] = serde_json::from_value(o["face"].clone()).unwrap();
            let f = f.map(nalgebra::Point3::from);
            (f[1] - f[0]).cross(&(f[3] - f[0])).normalize()
        };
        // The back run's fronts face −y; so do the real ones, in front of the wall.
        let procedural =
            objects.iter().find(|o| o["category"] == "drawer" && !real.contains(&o["id"].as_str().unwrap())).unwrap();
        let back = normal(procedural);
        for id in &real {
            let o =
                objects.iter().find(|o| o["id"] == *id).unwrap_or_else(|| panic!("{id} not among the scene's objects"));
            assert!(normal(o).dot(&back) > 0.999, "{id} faces {}", normal(o));
            assert!(o["version"] == 2 && o["part"]["body"].is_string(), "{id}: the real part's own meshes");
            let z = o["face"].as_array().unwrap().iter().map(|p| p[2].as_f64().unwrap()).fold(0.0, f64::max);
            if o["category"] == "microwave" {
                assert!(z > 0.9 && o["handle"]["synthesized"] == true, "{id}: on the counter: {o}");
            } else {
                assert!(z < 0.87, "{id}: under the counter (top {z})");
            }
        }
    }
    // Every command reads it: labels of the first kitchen, real objects among them.
    let labels = dir.path().join("first.labels.parquet");
    let kitchen = out.join("kitchen_000/scene.obj");
    let first = out.join(
        scenes[0]["objects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o.as_str().unwrap().contains("partnet_9001"))
            .unwrap()
            .as_str()
            .unwrap(),
    );
    let l = mpao(&["label", "--scene", s(&kitchen), "--object", s(&first), "--out", s(&labels), "--decoder", "paper"]);
    assert!(l.status.success(), "{}", String::from_utf8_lossy(&l.stderr));
    // Without --objects: the generator's own scenes, byte for byte.
    let plain = dir.path().join("plain");
    let p = mpao(&["generate", "--scenes", "3", "--seed", "5", "--out", s(&plain)]);
    assert!(p.status.success());
    let again = dir.path().join("again");
    assert!(mpao(&["generate", "--scenes", "3", "--seed", "5", "--out", s(&again)]).status.success());
    assert_eq!(
        std::fs::read(plain.join("kitchen_000/scene.obj")).unwrap(),
        std::fs::read(again.join("kitchen_000/scene.obj")).unwrap()
    );
    let mesh = |d: &Path| std::fs::read(d.join("kitchen_000/scene.obj")).unwrap();
    assert_ne!(mesh(&plain), mesh(&out), "the real objects are in the scene");
    // An object with no kitchen slot is a clear error, recorded; the others are still placed.
    let odd = dir.path().join("odd");
    common::copy_dir(&partnet("9001"), &odd);
    std::fs::write(odd.join("meta.json"), r#"{"model_cat": "Toilet"}"#).unwrap();
    let x = dir.path().join("x");
    let o = mpao(&["generate", "--scenes", "3", "--objects", s(&odd), s(&a), "--out", s(&x)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no kitchen slot"), "{}", String::from_utf8_lossy(&o.stderr));
    let failed: serde_json::Value = read(&x.join("failures.json"));
    assert_eq!(failed.as_array().map(Vec::len), Some(1));
    assert!(failed[0]["object"].as_str().unwrap().ends_with("odd"), "{failed}");
    let placed = read(&x.join("dataset.json"));
    let reals: usize =
        placed["scenes"].as_array().unwrap().iter().map(|sc| sc["real"].as_array().map_or(0, Vec::len)).sum();
    assert!(reals > 0, "the good object is still placed: {placed}");
}

/// Names taken from the file (joints, the robot) never write outside `--out`: a joint named
/// like a path, one of 300 characters, a robot named `../..`: the objects land in the scene's
/// folder with file-safe names.
#[test]
fn names_from_the_file_stay_inside_out() {
    let dir = tempfile::tempdir().unwrap();
    let long = "j".repeat(300);
    let body = CABINET.replace("name='drawer_joint'", "name='a/../../../../tmp/x'").replace("</robot>", "")
        + &format!(
            "<joint name='{long}' type='prismatic'><parent link='carcass'/><child link='d2'/>
  <origin xyz='0.31 0 -0.2'/><axis xyz='1 0 0'/><limit lower='0' upper='0.4' effort='1' velocity='1'/></joint>
<link name='d2'><collision><origin xyz='-0.25 0 0'/><geometry><box size='0.5 0.5 0.2'/></geometry></collision></link>
<joint name='h2' type='fixed'><parent link='d2'/><child link='d2_handle'/><origin xyz='0.03 0 0'/></joint>
<link name='d2_handle'><collision><geometry><box size='0.02 0.2 0.02'/></geometry></collision></link>"
        );
    let p = dir.path().join("evil.urdf");
    std::fs::write(&p, format!("<robot name='../..'>{body}</robot>")).unwrap();
    let out = dir.path().join("sub/out");
    let (code, err, r) = import_into(&p, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    let r = r.unwrap();
    assert_eq!(r["scene"], "_____", "{r}");
    let m = read(&out.join("dataset.json"));
    let files: Vec<&str> = m["scenes"][0]["objects"].as_array().unwrap().iter().map(|o| o.as_str().unwrap()).collect();
    assert_eq!(files.len(), 2, "{m}");
    for f in &files {
        assert!(!f.contains("..") && f.starts_with("_____/objects/") && f.len() < 200, "{f}");
        assert!(out.join(f).is_file(), "{f}");
    }
    assert_eq!(files[0], "_____/objects/______00_a_____________tmp_x.json");
    assert_eq!(files[1], format!("_____/objects/______01_{}.json", "j".repeat(80)));
    // Nothing was written beside `out` or above it.
    let beside: Vec<_> = std::fs::read_dir(dir.path().join("sub")).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(beside, ["out"]);
}

/// Several inputs make one dataset, a scene each; an input that fails (not XML) or brings
/// nothing importable is recorded and the others go on; two inputs of one name get two scenes.
#[test]
fn several_inputs_make_one_dataset_and_bad_ones_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.urdf");
    std::fs::write(&broken, "<robot name='b'><link name='a'>").unwrap();
    let bare = dir.path().join("bare.urdf");
    std::fs::write(
        &bare,
        format!("<robot name='bare'>{}</robot>", CABINET.split("<joint name='drawer_joint'").next().unwrap()),
    )
    .unwrap();
    let out = dir.path().join("ds");
    let (a, b) = (partnet("9001"), partnet("9002"));
    let o = mpao(&["import-urdf", s(&a), s(&broken), s(&b), s(&bare), s(&a), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    let (m, _) = mpao::io::dataset::load_manifest(&out).unwrap();
    let names: Vec<&str> = m.scenes.iter().map(|sc| sc.name.as_str()).collect();
    assert_eq!(names, ["partnet_9001", "partnet_9002", "partnet_9001_2"]);
    for sc in &m.scenes {
        assert!(!sc.objects.is_empty());
        for rel in &sc.objects {
            let obj = mpao::io::object::load_object(&out.join(rel)).unwrap();
            assert_eq!(obj.scene, sc.name);
        }
    }
    let report = read(&out.join("import.json"));
    assert_eq!(report["format"], "mpao.urdf_import_batch");
    let inputs = report["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 5);
    assert!(inputs[1]["error"].as_str().unwrap().contains("broken.urdf"), "{}", inputs[1]);
    assert_eq!(inputs[3]["error"], "nothing importable");
    for i in [0, 2, 3, 4] {
        let r = read(&out.join(inputs[i]["report"].as_str().unwrap()));
        assert_eq!(r["format"], "mpao.urdf_import", "{}", inputs[i]);
    }
    // --name names one scene only.
    let o = mpao(&["import-urdf", s(&a), s(&b), "--name", "x", "--out", s(&dir.path().join("n"))]);
    assert_eq!(o.status.code(), Some(2));
}

/// An input past `--item-timeout` is recorded with the reason and the batch goes on (here every
/// input: no import finishes in a microsecond); one input given a limit fails on it alone.
#[test]
fn inputs_past_the_item_timeout_are_recorded_and_the_batch_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ds");
    let (a, b) = (partnet("9001"), partnet("9002"));
    let o = mpao(&["import-urdf", s(&a), s(&b), "--item-timeout", "0.000001", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    let inputs = read(&out.join("import.json"))["inputs"].as_array().unwrap().clone();
    assert_eq!(inputs.len(), 2);
    for i in &inputs {
        assert!(i["error"].as_str().unwrap().contains("took longer than 0.000001 s"), "{i}");
    }
    assert!(mpao::io::dataset::load_manifest(&out).unwrap().0.scenes.is_empty());
    let one = dir.path().join("one");
    let o = mpao(&["import-urdf", s(&a), "--item-timeout", "0.000001", "--out", s(&one)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("took longer than"));
    // Without a limit (one input) or with the batch default, both import.
    let o = mpao(&["import-urdf", s(&a), s(&b), "--out", s(&dir.path().join("ok"))]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let bad = mpao(&["import-urdf", s(&a), "--item-timeout", "0", "--out", s(&one)]);
    assert_eq!(bad.status.code(), Some(2));
}

/// The environment `import-urdf` writes beside its scene (`scene.urdf`: real size, in the
/// world) is the environment as imported: pinocchio reads it as a standard URDF, and moving
/// each object's joint (named in `environment.json`) through the object's range moves the
/// handle point along mpao's 10 waypoints (within 1 mm) and turns the handle link as the
/// gripper turns — for the lab kitchen (scale 1) and a PartNet-like object (scaled and placed
/// on the floor).
#[test]
fn the_written_scene_urdf_is_the_environment_in_the_world() {
    let dir = tempfile::tempdir().unwrap();
    let iai = import_with(dir.path(), &[]);
    let (code, err, _) = import_into(&partnet("9001"), &dir.path().join("p"), &[]);
    assert_eq!(code, Some(0), "{err}");
    let mut checked = 0;
    for out in [iai, dir.path().join("p")] {
        let r = read(&out.join("import.json"));
        let scene_dir = out.join(r["scene"].as_str().unwrap());
        let env = read(&scene_dir.join("environment.json"));
        assert_eq!((env["format"].as_str(), env["urdf"].as_str()), (Some("mpao.environment"), Some("scene.urdf")));
        // Its geometry at the joints' zero (each link's collision elements, else its visuals)
        // spans the scene mesh's box.
        let opts = mpao::io::urdf::LoadOptions { visuals_without_collision: true, ..Default::default() };
        let model = mpao::io::urdf::load_urdf_file(&scene_dir.join("scene.urdf"), &opts).unwrap().model;
        let poses = mpao::environment::link_poses(&model, model.root, &mpao::math::Pose::identity());
        let mut urdf_mesh = TriMesh::default();
        for (l, pose) in model.links.iter().zip(&poses) {
            for sh in if l.collisions.is_empty() { &l.visuals } else { &l.collisions } {
                urdf_mesh.append(&sh.shape.triangles().transformed(&(pose * sh.origin)));
            }
        }
        let scene_mesh =
            mpao::io::scene_mesh::load_scene_mesh(&scene_dir.join("scene.obj"), mpao::io::scene_mesh::Up::Z).unwrap().0;
        let bounds = |m: &TriMesh| {
            m.positions.iter().fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
                (std::array::from_fn(|k| lo[k].min(p[k])), std::array::from_fn(|k| hi[k].max(p[k])))
            })
        };
        let ((a0, a1), (b0, b1)) = (bounds(&urdf_mesh), bounds(&scene_mesh));
        for k in 0..3 {
            assert!(
                (a0[k] - b0[k]).abs() < 1e-3 && (a1[k] - b1[k]).abs() < 1e-3,
                "{a0:?} {a1:?} vs the scene's {b0:?} {b1:?}"
            );
        }
        let (mut queries, mut waypoints, mut ranges) = (Vec::new(), Vec::new(), Vec::new());
        for (o, e) in r["imported"].as_array().unwrap().iter().zip(env["objects"].as_array().unwrap()) {
            assert_eq!((&o["id"], &o["joint"], &o["direction"]), (&e["id"], &e["joint"], &e["sign"]));
            let file = scene_dir.join("objects").join(format!("{}.json", o["id"].as_str().unwrap()));
            let obj = read(&file);
            let plan = dir.path().join("plan.json");
            let scene = scene_dir.join("scene.obj");
            let p = mpao(&["plan", "--scene", s(&scene), "--object", s(&file), "--candidate", "0", "--out", s(&plan)]);
            assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
            let w: Vec<[[f64; 4]; 4]> = serde_json::from_value(read(&plan)["waypoints"].clone()).unwrap();
            waypoints.push(w);
            queries.push(serde_json::json!({
                "joint": e["joint"], "handle_link": o["handle_link"], "sign": e["sign"], "point": obj["handle"]["point"],
            }));
            ranges.push(obj["range"].as_f64().unwrap());
        }
        let q = dir.path().join("objects.json");
        std::fs::write(&q, serde_json::to_string(&queries).unwrap()).unwrap();
        let script = crate::common::root().join("tests/oracles/pinocchio_environment.py");
        let o = Command::new(common::pinocchio_venv().join("bin/python"))
            .arg(script)
            .arg(scene_dir.join("scene.urdf"))
            .arg(&q)
            .output()
            .unwrap();
        assert!(o.status.success(), "pinocchio: {}", String::from_utf8_lossy(&o.stderr));
        let pin: Vec<Value> = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(pin.len(), queries.len());
        for (k, ((p, w), ours)) in pin.iter().zip(&waypoints).zip(&ranges).enumerate() {
            let what = format!("{} object {k}", scene_dir.display());
            let theirs = p["range"].as_f64().unwrap();
            assert!((theirs - ours).abs() < 1e-9, "{what}: range {ours}, scene.urdf's limit {theirs}");
            let rot = |m: &[[f64; 4]; 4]| nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
            let w0 = rot(&w[0]);
            for (t, (st, wt)) in p["states"].as_array().unwrap().iter().zip(w).enumerate() {
                let pt: [f64; 3] = serde_json::from_value(st["point"].clone()).unwrap();
                let d = nalgebra::Vector3::new(pt[0] - wt[0][3], pt[1] - wt[1][3], pt[2] - wt[2][3]).norm();
                assert!(d < 1e-3, "{what} waypoint {t}: {d} m from pinocchio's handle point");
                let r3: [[f64; 3]; 3] = serde_json::from_value(st["rotation"].clone()).unwrap();
                let turned = nalgebra::Matrix3::from_fn(|i, j| r3[i][j]) * w0;
                let angle = nalgebra::Rotation3::from_matrix(&(turned.transpose() * rot(wt))).angle();
                assert!(angle < 1e-3, "{what} waypoint {t}: the gripper is {angle} rad off the handle link's turn");
                checked += 1;
            }
        }
    }
    assert!(checked >= 80, "{checked}");
}

/// A broken `environment.json` beside an imported scene is an error naming it and the problem
/// (a recording would draw the wrong thing), exit 1, never a panic; a path out of the scene's
/// folder is refused.
#[test]
fn a_broken_environment_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = import_with(dir.path(), &[]);
    let scene_dir = out.join("iai_cabinets");
    let env = scene_dir.join("environment.json");
    let good = std::fs::read_to_string(&env).unwrap();
    let obj = scene_dir.join("objects/iai_cabinets_01_cabinet1_drawer_middle_joint.json");
    let scene = scene_dir.join("scene.obj");
    let rec = dir.path().join("r.rrd");
    let bad_joint = good.replacen("\"cabinet1_drawer_middle_joint\"", "\"no_such_joint\"", 1);
    let outside = good.replace("\"scene.urdf\"", "\"../../cabinets.urdf\"");
    for (text, says) in [
        ("{not json", "not an mpao.environment file"),
        (bad_joint.as_str(), "'no_such_joint' is not a movable joint"),
        (outside.as_str(), "expected a file name beside it"),
    ] {
        std::fs::write(&env, text).unwrap();
        let o = mpao(&["inspect", "--scene", s(&scene), "--object", s(&obj), "-o", s(&rec)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains("environment.json") && err.contains(says) && !err.contains("panicked"), "{err}");
    }
    std::fs::write(&env, good).unwrap();
    assert!(mpao(&["inspect", "--scene", s(&scene), "--object", s(&obj), "-o", s(&rec)]).status.success());
}

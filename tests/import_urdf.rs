//! `mpao import-urdf` on real geometry: a trimmed copy of the IAI Bremen apartment's kitchen
//! (`tests/fixtures/iai_cabinets`, MIT, from code-iai/iai_maps). The imported waypoints are
//! checked against the environment's own kinematics as pinocchio reads its URDF; the part's
//! own meshes are what plans are checked against; bad environments are named, never a panic.

mod common;

use common::{mpao, s};
use mpao::geometry::TriMesh;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/iai_cabinets")
}

fn urdf() -> PathBuf {
    fixture().join("iai_apartment/urdf/cabinets.urdf")
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap()
}

/// The fixture imported into `dir`.
fn import(dir: &Path) -> PathBuf {
    let out = dir.join("iai");
    let o = mpao(&["import-urdf", s(&urdf()), "--package-path", s(&fixture()), "--out", s(&out)]);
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
    let out = import(dir.path());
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
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/oracles/pinocchio_environment.py");
    let o = Command::new(common::pinocchio_venv().join("bin/python")).arg(script).arg(urdf()).arg(&q).output().unwrap();
    assert!(o.status.success(), "pinocchio: {}", String::from_utf8_lossy(&o.stderr));
    let pin: Vec<Value> = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(pin.len(), 5);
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
    // No handle link matches: nothing importable, exit 1, saying why.
    let (code, err) = run(&good, &["--handle-pattern", "knob$"]);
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

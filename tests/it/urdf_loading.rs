//! URDF loading: package:// meshes (STL and OBJ), mimic joints, chain selection, and each error
//! class naming its file and problem.

use mpao::geometry::Shape;
use mpao::io::urdf::{LoadOptions, PackagePath, load_urdf_file};
use mpao::robot::Robot;
use std::path::{Path, PathBuf};

fn write_stl_box(path: &Path, s: f32) {
    // A closed cube of side s as 12 triangles, binary STL through stl_io's writer.
    let v = |x: f32, y: f32, z: f32| stl_io::Vertex::new([x * s, y * s, z * s]);
    let quads = [
        [(0., 0., 0.), (1., 0., 0.), (1., 1., 0.), (0., 1., 0.)],
        [(0., 0., 1.), (1., 0., 1.), (1., 1., 1.), (0., 1., 1.)],
        [(0., 0., 0.), (1., 0., 0.), (1., 0., 1.), (0., 0., 1.)],
        [(0., 1., 0.), (1., 1., 0.), (1., 1., 1.), (0., 1., 1.)],
        [(0., 0., 0.), (0., 1., 0.), (0., 1., 1.), (0., 0., 1.)],
        [(1., 0., 0.), (1., 1., 0.), (1., 1., 1.), (1., 0., 1.)],
    ];
    let mut tris = Vec::new();
    for q in quads {
        let p: Vec<_> = q.iter().map(|&(x, y, z)| v(x, y, z)).collect();
        for t in [[0, 1, 2], [0, 2, 3]] {
            tris.push(stl_io::Triangle {
                normal: stl_io::Normal::new([0.0, 0.0, 1.0]),
                vertices: [p[t[0]], p[t[1]], p[t[2]]],
            });
        }
    }
    let mut f = std::fs::File::create(path).unwrap();
    stl_io::write_stl(&mut f, tris.iter()).unwrap();
}

const OBJ_TETRA: &str = "# tetrahedron\nmtllib t.mtl\nv 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nusemtl red\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

/// A package `demo_robot` with meshes, and a URDF using them: two revolute joints, a prismatic
/// joint with a mimic that doubles it on the chain, and a two-finger gripper with a mimic finger.
fn fixture() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let pkg = dir.path().join("ws/src/demo_robot");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    write_stl_box(&pkg.join("meshes/base.stl"), 0.1);
    std::fs::write(pkg.join("meshes/tip.obj"), OBJ_TETRA).unwrap();
    std::fs::write(pkg.join("meshes/t.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let urdf = pkg.join("urdf/demo.urdf");
    std::fs::write(&urdf, DEMO).unwrap();
    (dir, urdf)
}

const DEMO: &str = r#"<?xml version="1.0"?>
<robot name="demo">
  <link name="base">
    <collision><geometry><mesh filename="package://demo_robot/meshes/base.stl"/></geometry></collision>
    <visual><geometry><mesh filename="package://demo_robot/meshes/base.stl" scale="2 2 2"/></geometry></visual>
  </link>
  <link name="l1"><collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></collision></link>
  <link name="l2"><collision><geometry><capsule radius="0.02" length="0.3"/></geometry></collision></link>
  <link name="slide1"><collision><geometry><box size="0.02 0.02 0.02"/></geometry></collision></link>
  <link name="slide2"/>
  <link name="hand"><collision><geometry><mesh filename="package://demo_robot/meshes/tip.obj"/></geometry></collision></link>
  <link name="tool0"/>
  <link name="finger_l"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="finger_r"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="s1" type="prismatic">
    <parent link="l2"/><child link="slide1"/><origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="1" velocity="1"/>
  </joint>
  <joint name="s2" type="prismatic">
    <parent link="slide1"/><child link="slide2"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.4" effort="1" velocity="1"/>
    <mimic joint="s1" multiplier="2" offset="0.01"/>
  </joint>
  <joint name="wrist" type="fixed"><parent link="slide2"/><child link="hand"/><origin rpy="0 1.5707963267948966 0"/></joint>
  <joint name="tool" type="fixed"><parent link="hand"/><child link="tool0"/><origin xyz="0 0 0.1"/></joint>
  <joint name="fl" type="prismatic">
    <parent link="hand"/><child link="finger_l"/><origin xyz="0 0 0.05"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/>
  </joint>
  <joint name="fr" type="prismatic">
    <parent link="hand"/><child link="finger_r"/><origin xyz="0 0 0.05"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/>
    <mimic joint="fl"/>
  </joint>
</robot>
"#;

fn opts(dirs: &[PathBuf]) -> LoadOptions {
    LoadOptions { package_path: PackagePath::new(dirs, None), visual_meshes: true, ..Default::default() }
}

#[test]
fn loads_package_meshes_mimics_and_chain() {
    let (dir, urdf) = fixture();
    // The package sits two levels below the search directory (a ROS workspace).
    let loaded = load_urdf_file(&urdf, &opts(&[dir.path().join("ws")])).unwrap();
    let m = &loaded.model;
    assert_eq!(m.links.len(), 9);
    let base = &m.links[m.link_index("base").unwrap()];
    match &base.collisions[0].shape {
        Shape::Mesh { mesh, .. } => {
            assert_eq!(mesh.num_triangles(), 12);
            assert_eq!(mesh.bounds().unwrap().1, [0.1, 0.1, 0.1]);
        }
        s => panic!("expected a mesh, got {s:?}"),
    }
    match &base.visuals[0].shape {
        Shape::Mesh { mesh, .. } => assert!((mesh.bounds().unwrap().1[0] - 0.2).abs() < 1e-6, "scale applied"),
        s => panic!("{s:?}"),
    }
    let hand = &m.links[m.link_index("hand").unwrap()];
    match &hand.collisions[0].shape {
        Shape::Mesh { mesh, .. } => {
            assert_eq!(mesh.num_triangles(), 4);
            assert_eq!(mesh.vertex_colors.as_ref().unwrap()[0], [255, 0, 0], "MTL colour");
        }
        s => panic!("{s:?}"),
    }

    let held = |n: &str| (n == "fl").then_some(0.03);
    let r = Robot::new(loaded.model.clone(), None, None, None, &held).unwrap();
    assert_eq!(r.kin.tip_name(), "tool0", "default tip is the tool frame");
    let names: Vec<_> = r.kin.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["j1", "j2", "s1"], "mimic s2 follows s1; fingers are off the chain");

    // FK by hand: j1 about z at 0.1, j2 about y at 0.6, slide x by s1 + (2 s1 + 0.01), then the
    // wrist turns z onto x and the tool sits 0.1 further along it.
    let q = [0.0, 0.0, 0.1];
    let t = r.kin.fk_tip(&q).translation.vector;
    let x = 0.3 + 0.1 + (2.0 * 0.1 + 0.01) + 0.1;
    assert!((t - nalgebra::Vector3::new(x, 0.0, 0.6)).norm() < 1e-12, "{t:?}");
    let q = [std::f64::consts::FRAC_PI_2, 0.0, 0.0];
    let t = r.kin.fk_tip(&q).translation.vector;
    assert!((t - nalgebra::Vector3::new(0.0, 0.3 + 0.01 + 0.1, 0.6)).norm() < 1e-12, "{t:?}");
    // The Jacobian column of s1 counts its mimic: d(tip)/d(s1) = 3 along the slide.
    let j = r.kin.jacobian(&[0.0, 0.0, 0.05]);
    assert!((j[(0, 2)] - 3.0).abs() < 1e-12, "{}", j[(0, 2)]);

    // Held fingers: fl = 0.03, fr mimics it on the opposite axis.
    let poses = r.kin.fk_all(&[0.0, 0.0, 0.0]);
    let fl = poses[r.kin.frame_index("finger_l").unwrap()];
    let fr = poses[r.kin.frame_index("finger_r").unwrap()];
    let hand_pose = poses[r.kin.frame_index("hand").unwrap()];
    let (l, rr) = (hand_pose.inverse() * fl, hand_pose.inverse() * fr);
    assert!((l.translation.vector.y - 0.03).abs() < 1e-12 && (rr.translation.vector.y + 0.03).abs() < 1e-12);

    // Chain override: another tip.
    let r2 = Robot::new(loaded.model, Some("base"), Some("l2"), None, &|_| None).unwrap();
    assert_eq!(r2.kin.dof(), 2);
}

#[test]
fn ros_package_path_is_searched() {
    // The URDF lies outside its package, so only the search path can find the meshes.
    let (dir, in_pkg) = fixture();
    let urdf = dir.path().join("elsewhere/demo.urdf");
    std::fs::create_dir_all(urdf.parent().unwrap()).unwrap();
    std::fs::copy(&in_pkg, &urdf).unwrap();
    let none = LoadOptions { package_path: PackagePath::new(&[], None), ..Default::default() };
    let e = load_urdf_file(&urdf, &none).expect_err("no search path: the package is not found").to_string();
    assert!(e.contains("package 'demo_robot' not found"), "{e}");
    // ROS_PACKAGE_PATH syntax: ':'-separated, entries that do not exist are passed over.
    let env = format!("/nonexistent:{}", dir.path().join("ws/src").display());
    let o = LoadOptions { package_path: PackagePath::new(&[], Some(&env)), ..Default::default() };
    let m = load_urdf_file(&urdf, &o).unwrap().model;
    let base = &m.links[m.link_index("base").unwrap()];
    match &base.collisions[0].shape {
        Shape::Mesh { mesh, source } => {
            assert_eq!(mesh.num_triangles(), 12);
            assert!(source.contains("ws/src/demo_robot/meshes/base.stl"), "{source}");
        }
        s => panic!("expected the STL mesh, got {s:?}"),
    }
}

#[test]
fn the_robot_knows_its_fixed_and_gripper_frames() {
    let (dir, urdf) = fixture();
    let loaded = load_urdf_file(&urdf, &opts(&[dir.path().join("ws")])).unwrap();
    let r = Robot::new(loaded.model, None, None, None, &|_| None).unwrap();
    let frames: Vec<&str> = r.kin.frame_names().collect();
    let pick =
        |flags: &[bool]| -> Vec<&str> { frames.iter().zip(flags).filter(|(_, f)| **f).map(|(n, _)| *n).collect() };
    assert_eq!(pick(&r.fixed), ["base"], "only the base frame never moves");
    let mut gripper = pick(&r.gripper);
    gripper.sort();
    assert_eq!(gripper, ["finger_l", "finger_r"], "frames moved by joints off the chain");
    assert!(r.footprint.is_none(), "a URDF robot stands on no column");
}

/// Loads `text` as a URDF in the fixture's package and returns the error message.
fn error_of(text: &str) -> String {
    let (dir, urdf) = fixture();
    let bad = urdf.with_file_name("bad.urdf");
    std::fs::write(&bad, text).unwrap();
    let err = load_urdf_file(&bad, &opts(&[dir.path().join("ws")])).expect_err("must fail").to_string();
    assert!(err.contains("bad.urdf"), "message names the file: {err}");
    err
}

#[test]
fn malformed_xml_is_reported() {
    let e = error_of(&DEMO[..DEMO.len() / 2]);
    assert!(e.contains("malformed XML"), "{e}");
}

#[test]
fn missing_link_is_reported() {
    let e = error_of(&DEMO.replace(r#"<child link="l2"/>"#, r#"<child link="nowhere"/>"#));
    assert!(e.contains("joint 'j2'") && e.contains("'nowhere' is not defined"), "{e}");
}

#[test]
fn cycles_are_reported() {
    // base -> l1 -> ... and a joint making l1 the parent of base: every link has a parent.
    let text = DEMO.replace(
        "</robot>",
        r#"<joint name="loop" type="fixed"><parent link="l1"/><child link="base"/></joint></robot>"#,
    );
    let e = error_of(&text);
    assert!(e.contains("cycle"), "{e}");
    // A second parent for one link is not a tree either.
    let text = DEMO.replace(
        "</robot>",
        r#"<joint name="again" type="fixed"><parent link="base"/><child link="l2"/></joint></robot>"#,
    );
    let e = error_of(&text);
    assert!(e.contains("joint 'again'") && e.contains("already has parent joint 'j2'"), "{e}");
}

#[test]
fn unknown_joint_type_is_reported() {
    let e = error_of(&DEMO.replace(r#"name="j2" type="continuous""#, r#"name="j2" type="hinge""#));
    assert!(e.contains("joint 'j2'") && e.contains("unknown joint type 'hinge'"), "{e}");
    let e = error_of(&DEMO.replace(r#"name="j2" type="continuous""#, r#"name="j2" type="floating""#));
    assert!(e.contains("joint 'j2'") && e.contains("not supported"), "{e}");
}

#[test]
fn missing_mesh_file_is_reported() {
    let e = error_of(&DEMO.replace("meshes/tip.obj", "meshes/missing.obj"));
    assert!(e.contains("link 'hand' collision 1") && e.contains("missing.obj") && e.contains("file not found"), "{e}");
    let e = error_of(&DEMO.replace("package://demo_robot/meshes/tip.obj", "package://other_pkg/tip.obj"));
    assert!(e.contains("package 'other_pkg' not found"), "{e}");
}

#[test]
fn bad_numbers_are_reported() {
    let e = error_of(&DEMO.replace(r#"<origin xyz="0 0 0.5"/>"#, r#"<origin xyz="0 NaN 0.5"/>"#));
    assert!(e.contains("joint 'j2' origin") && e.contains("non-finite"), "{e}");
    let e = error_of(&DEMO.replace(r#"lower="-3" upper="3""#, r#"lower="3" upper="-3""#));
    assert!(e.contains("joint 'j1' limit"), "{e}");
    let e = error_of(&DEMO.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#));
    assert!(e.contains("joint 'j2' axis"), "{e}");
    let e = error_of(&DEMO.replace(r#"radius="0.03""#, r#"radius="-1""#));
    assert!(e.contains("link 'l1' collision 1 geometry") && e.contains("radius"), "{e}");
}

#[test]
fn broken_mesh_files_are_reported() {
    let (dir, urdf) = fixture();
    let meshes = urdf.parent().unwrap().parent().unwrap().join("meshes");
    std::fs::write(meshes.join("tip.obj"), "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = load_urdf_file(&urdf, &opts(&[dir.path().join("ws")])).unwrap_err().to_string();
    assert!(e.contains("tip.obj") && (e.contains("NaN") || e.contains("malformed")), "{e}");
    std::fs::write(meshes.join("tip.obj"), "").unwrap();
    let e = load_urdf_file(&urdf, &opts(&[dir.path().join("ws")])).unwrap_err().to_string();
    assert!(e.contains("tip.obj") && e.contains("no triangles"), "{e}");
    std::fs::write(meshes.join("base.stl"), [0u8; 90]).unwrap();
    let e = load_urdf_file(&urdf, &opts(&[dir.path().join("ws")])).unwrap_err().to_string();
    assert!(e.contains("base.stl"), "{e}");
}

#[test]
fn missing_urdf_file_is_reported() {
    let e = load_urdf_file(Path::new("/no/such/robot.urdf"), &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("/no/such/robot.urdf"), "{e}");
}

#[test]
fn shipped_panda_urdf_matches_the_generator() {
    let shipped = std::fs::read_to_string(crate::common::root().join("assets/robots/panda/panda.urdf")).unwrap();
    assert_eq!(
        shipped,
        mpao::robot::panda::urdf(mpao::robot::panda::DEFAULT_MOUNT_HEIGHT),
        "regenerate with `mpao robot urdf > assets/robots/panda/panda.urdf`"
    );
    // And it loads as a file like any third-party URDF, with the same kinematics.
    let path = &crate::common::root().join("assets/robots/panda/panda.urdf");
    let m = load_urdf_file(path, &LoadOptions::default()).unwrap().model;
    let a = Robot::new(m, None, None, None, &|_| None).unwrap();
    let b = mpao::io::robot::load_robot(&Default::default()).unwrap().0;
    let q = [0.3, -0.2, 0.1, -1.9, 0.4, 1.7, -0.6];
    assert_eq!(a.kin.tip_name(), "panda_hand_tcp");
    assert!(mpao::math::pose_distance(&a.kin.fk_tip(&q), &b.kin.fk_tip(&q)).0 < 1e-15);
}

/// A load past its deadline stops with a time-limit error naming the file (the batch records it
/// and goes on), not with a robot.
#[test]
fn a_load_past_its_deadline_is_given_up() {
    let (dir, urdf) = fixture();
    let deadline = mpao::error::Deadline::after(std::time::Duration::from_nanos(1));
    std::thread::sleep(std::time::Duration::from_millis(2));
    let dirs = [dir.path().join("ws")];
    let e = load_urdf_file(&urdf, &LoadOptions { deadline: Some(deadline), ..opts(&dirs) }).unwrap_err();
    assert!(matches!(e, mpao::Error::TimedOut(_)), "{e}");
    assert!(e.to_string().contains(&urdf.display().to_string()), "{e}");
    let far = mpao::error::Deadline::after(std::time::Duration::from_secs(600));
    assert!(load_urdf_file(&urdf, &LoadOptions { deadline: Some(far), ..opts(&dirs) }).is_ok());
}

//! Against a real third-party description: franka_description's `panda.urdf` with its STL
//! collision meshes and COLLADA visuals, as packaged in `example-robot-data` on PyPI. The test
//! fetches that wheel itself (pip, the package registry) into the target directory once.

use crate::common;
use common::example_robot_data as share_dir;

use mpao::geometry::Shape;
use mpao::io::robot::{RobotSource, load_robot};
use mpao::math::Pose;
use mpao::robot::Robot;
use mpao::robot::ik::random_configuration;
use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use std::process::Command;

fn franka() -> (Robot, Vec<String>) {
    let share = share_dir();
    let urdf = share.join("example-robot-data/robots/panda_description/urdf/panda.urdf");
    load_robot(&RobotSource {
        urdf: Some(urdf),
        package_paths: vec![share],
        base_link: Some("panda_link0".into()),
        tip: Some("panda_hand_tcp".into()),
        visual_meshes: true,
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn franka_description_loads_with_stl_collision_meshes() {
    let (r, warnings) = franka();
    assert_eq!(r.kin.dof(), 7);
    // Every arm link and the hand have an STL collision mesh.
    for l in ["panda_link0", "panda_link3", "panda_link7", "panda_hand"] {
        let link = &r.model.links[r.model.link_index(l).unwrap()];
        assert!(
            link.collisions.iter().any(|c| matches!(&c.shape, Shape::Mesh { mesh, .. } if mesh.num_triangles() > 50)),
            "{l} has no STL collision mesh"
        );
    }
    // Its visual meshes are COLLADA: read too, with their triangles.
    assert!(warnings.is_empty(), "{warnings:?}");
    for l in ["panda_link0", "panda_link4", "panda_hand"] {
        let link = &r.model.links[r.model.link_index(l).unwrap()];
        assert!(
            link.visuals.iter().any(|v| matches!(&v.shape, Shape::Mesh { mesh, source } if source.ends_with(".dae") && mesh.num_triangles() > 100)),
            "{l} has no COLLADA visual mesh"
        );
    }
    // Joint limits as published.
    let lims: Vec<_> = r.kin.joints().iter().map(|j| (j.lower, j.upper)).collect();
    assert_eq!(lims, mpao::robot::panda::LIMITS.to_vec());
}

#[test]
fn franka_description_kinematics_equal_ours() {
    let (theirs, _) = franka();
    let (ours, _) = load_robot(&RobotSource::default()).unwrap();
    let column = Pose::translation(0.0, 0.0, mpao::robot::panda::DEFAULT_MOUNT_HEIGHT);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for _ in 0..500 {
        let q = random_configuration(&ours.kin, &mut rng);
        let a = column * theirs.kin.fk_tip(&q);
        let b = ours.kin.fk_tip(&q);
        let (dp, dr) = mpao::math::pose_distance(&a, &b);
        assert!(dp < 1e-9 && dr < 1e-9, "{q:?}: {dp:e} m {dr:e} rad");
    }
    // Every link frame too.
    let q = [0.4, -0.3, 0.2, -2.0, 0.1, 1.9, 0.5];
    let fa = theirs.kin.fk_all(&q);
    let fb = ours.kin.fk_all(&q);
    for (i, name) in theirs.kin.frame_names().enumerate() {
        if let Some(j) = ours.kin.frame_index(name) {
            let (dp, dr) = mpao::math::pose_distance(&(column * fa[i]), &fb[j]);
            assert!(dp < 1e-9 && dr < 1e-9, "{name}");
        }
    }
}

#[test]
fn our_capsules_cover_franka_collision_meshes() {
    // Conservative means: every point of Franka's own collision mesh of a link lies inside our
    // capsules of that link (sampled on each triangle, not just its corners).
    let (theirs, _) = franka();
    let (ours, _) = load_robot(&RobotSource::default()).unwrap();
    for link in [
        "panda_link0",
        "panda_link1",
        "panda_link2",
        "panda_link3",
        "panda_link4",
        "panda_link5",
        "panda_link6",
        "panda_link7",
        "panda_hand",
    ] {
        let mesh_link = &theirs.model.links[theirs.model.link_index(link).unwrap()];
        let caps: Vec<(Point3<f64>, Point3<f64>, f64)> = ours.model.links[ours.model.link_index(link).unwrap()]
            .collisions
            .iter()
            .map(|c| match &c.shape {
                Shape::Capsule { a, b, radius } => (c.origin * a, c.origin * b, *radius),
                Shape::Sphere { radius } => (c.origin * Point3::origin(), c.origin * Point3::origin(), *radius),
                s => panic!("{link}: unexpected shape {s:?}"),
            })
            .collect();
        let mut worst = f64::NEG_INFINITY;
        for c in &mesh_link.collisions {
            let Shape::Mesh { mesh, .. } = &c.shape else { continue };
            for t in &mesh.triangles {
                let p = t.map(|i| {
                    let v = mesh.positions[i as usize];
                    c.origin * Point3::new(v[0] as f64, v[1] as f64, v[2] as f64)
                });
                for (u, w) in
                    [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0 / 3.0, 1.0 / 3.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)]
                {
                    let x = p[0] + (p[1] - p[0]) * u + (p[2] - p[0]) * w;
                    let outside =
                        caps.iter().map(|(a, b, r)| segment_distance(&x, a, b) - r).fold(f64::INFINITY, f64::min);
                    worst = worst.max(outside);
                }
            }
        }
        assert!(worst.is_finite(), "{link}: no mesh");
        assert!(worst <= 0.0, "{link}: Franka's collision mesh sticks out of our capsules by {worst:.4} m");
    }
}

fn segment_distance(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab: Vector3<f64> = b - a;
    let l = ab.norm_squared();
    let t = if l == 0.0 { 0.0 } else { ((p - a).dot(&ab) / l).clamp(0.0, 1.0) };
    (p - (a + ab * t)).norm()
}

#[test]
fn package_path_can_come_from_ros_package_path() {
    // A copy of the URDF outside the package tree: only ROS_PACKAGE_PATH leads to its meshes.
    let share = share_dir();
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("panda.urdf");
    std::fs::copy(share.join("example-robot-data/robots/panda_description/urdf/panda.urdf"), &urdf).unwrap();
    let info = |env: Option<&std::path::Path>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_mpao"));
        c.args(["robot", "info", "--json", "--urdf"]).arg(&urdf).env_remove("ROS_PACKAGE_PATH");
        if let Some(e) = env {
            c.env("ROS_PACKAGE_PATH", format!("/nonexistent:{}", e.display()));
        }
        c.output().unwrap()
    };
    let without = info(None);
    assert_eq!(without.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&without.stderr).contains("not found"),
        "{}",
        String::from_utf8_lossy(&without.stderr)
    );
    let with = info(Some(&share));
    assert!(with.status.success(), "{}", String::from_utf8_lossy(&with.stderr));
    let v: serde_json::Value = serde_json::from_slice(&with.stdout).unwrap();
    let meshes: Vec<&serde_json::Value> =
        v["collision_shapes"].as_array().unwrap().iter().filter(|s| s["shape"] == "mesh").collect();
    assert!(meshes.len() >= 8, "{} collision meshes", meshes.len());
    assert!(
        meshes.iter().all(|m| m["file"].as_str().unwrap().starts_with(share.to_str().unwrap())
            && m["triangles"].as_u64().unwrap() > 50)
    );
}

#[test]
fn embedded_collision_meshes_are_frankas() {
    // The meshes of `--collision-model meshes` are franka_description's files byte for byte, and
    // the finger boxes are the ones its URDF gives.
    let dir = share_dir().join("example-robot-data/robots/panda_description/meshes/collision");
    for (link, file, bytes) in mpao::robot::panda::COLLISION_MESHES {
        let theirs = std::fs::read(dir.join(file)).unwrap();
        assert!(theirs == *bytes, "{link}: embedded {file} differs from franka_description's");
    }
    let (theirs, _) = franka();
    let finger = &theirs.model.links[theirs.model.link_index("panda_leftfinger").unwrap()];
    assert_eq!(finger.collisions.len(), mpao::robot::panda::FINGER_BOXES.len());
    for (c, (centre, roll, size)) in finger.collisions.iter().zip(mpao::robot::panda::FINGER_BOXES) {
        let Shape::Cuboid { half_extents } = &c.shape else { panic!("finger collision is not a box: {c:?}") };
        assert!((half_extents * 2.0 - Vector3::from(*size)).norm() < 1e-12);
        assert!((c.origin.translation.vector - Vector3::from(*centre)).norm() < 1e-12);
        assert!((c.origin.rotation.angle() - roll.abs()).abs() < 1e-9);
    }
}

#[test]
fn mesh_collision_model_reports_what_frankas_meshes_report() {
    // Random in-limit states of the Panda at a grid base in front of a kitchen cabinet door:
    // the checker with `--collision-model meshes` (capsules as broad phase, meshes confirm) must
    // find a contact exactly where a brute-force check of franka_description's own collision
    // geometry (every shape of every link, no broad phase) finds one — self pairs, the door at
    // its opening, the scene.
    use mpao::candidates::{ArmConfigs, GridSpec};
    use mpao::collide::{part_collider, to_parry};
    use mpao::feasibility::{CheckOptions, Checker};
    use mpao::io::robot::{CollisionGeometry, robots_for_heights};
    let root = crate::common::root().join("assets/dataset/kitchen_000");
    let (scene, _) = mpao::io::scene_mesh::load_scene(&root.join("scene.obj"), mpao::io::scene_mesh::Up::Z).unwrap();
    let obj = mpao::io::object::load_object(&root.join("objects/kitchen_000_03_cabinet_door.json")).unwrap();
    let grid = GridSpec { heights: vec![0.5], ..GridSpec::default() };
    let arms = ArmConfigs::embedded().configs;
    let src = RobotSource { collision: CollisionGeometry::Meshes, ..Default::default() };
    let robots = robots_for_heights(&src, &grid.heights).unwrap();
    let checker = Checker::new(&obj, &scene, &robots, &arms, &grid, CheckOptions::default()).unwrap();
    let (theirs, _) = franka();
    let ours = &robots[0].robot;
    let names: Vec<&str> = ours.kin.frame_names().collect();
    // Per frame of ours: franka's shapes of the same link, else ours (the column).
    let shapes: Vec<Vec<(Pose, parry3d::shape::SharedShape)>> = names
        .iter()
        .enumerate()
        .map(|(fi, n)| match theirs.model.link_index(n) {
            Some(l) if !theirs.model.links[l].collisions.is_empty() => {
                theirs.model.links[l].collisions.iter().filter_map(to_parry).collect()
            }
            _ => ours.collision.frames[fi].iter().filter_map(to_parry).collect(),
        })
        .collect();
    let touch =
        |pa: &Pose, a: &(Pose, parry3d::shape::SharedShape), pb: &Pose, b: &(Pose, parry3d::shape::SharedShape)| {
            let (x, y) = (mpao::collide::parry_pose(&(pa * a.0)), mpao::collide::parry_pose(&(pb * b.0)));
            parry3d::query::intersection_test(&x, a.1.as_ref(), &y, b.1.as_ref()).unwrap().intersecting
        };
    let base = grid.base_pose(&obj, 5, 8);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let (mut agree, mut colliding, mut capsule_colliding) = (0, 0, 0);
    let capsules = robots_for_heights(&RobotSource::default(), &grid.heights).unwrap();
    let capsule_checker = Checker::new(&obj, &scene, &capsules, &arms, &grid, CheckOptions::default()).unwrap();
    let n = 1500;
    // Per kind (self, part, scene): states in contact with (meshes, capsules).
    let mut per_kind = [(0usize, 0usize); 3];
    for k in 0..n {
        let q = random_configuration(&ours.kin, &mut rng);
        let opening = (k % 11) as f64 / 10.0;
        let poses: Vec<Pose> = ours.kin.fk_all(&q).into_iter().map(|p| base * p).collect();
        let (ppose, pshape) = part_collider(&checker.art, (opening * 64.0).round() / 64.0, 0.0);
        let part = (ppose, pshape);
        // Self, part, scene contacts of one shape table.
        let kinds = |shapes: &[Vec<(Pose, parry3d::shape::SharedShape)>]| {
            let self_hit = ours.collision.self_pairs.iter().any(|&(a, b)| {
                shapes[a].iter().any(|sa| shapes[b].iter().any(|sb| touch(&poses[a], sa, &poses[b], sb)))
            });
            let part_hit =
                (0..names.len()).any(|fi| shapes[fi].iter().any(|s| touch(&poses[fi], s, &Pose::identity(), &part)));
            let scene_hit = (0..names.len()).filter(|&fi| !ours.fixed[fi]).any(|fi| {
                shapes[fi].iter().any(|(o, s)| {
                    let p = mpao::collide::parry_pose(&(poses[fi] * o));
                    parry3d::query::intersection_test(&parry3d::math::Pose::IDENTITY, scene.collision(), &p, s.as_ref())
                        .unwrap()
                        .intersecting
                })
            });
            [self_hit, part_hit, scene_hit]
        };
        let (mesh_kinds, capsule_kinds) = (kinds(&shapes), kinds(&capsules[0].shapes.frames));
        for i in 0..3 {
            per_kind[i].0 += usize::from(mesh_kinds[i]);
            per_kind[i].1 += usize::from(capsule_kinds[i]);
        }
        let [self_hit, part_hit, scene_hit] = mesh_kinds;
        let expected = self_hit || part_hit || scene_hit;
        let got = checker.state_contact(0, &base, &q, opening).is_some();
        agree += usize::from(got == expected);
        colliding += usize::from(got);
        capsule_colliding += usize::from(capsule_checker.state_contact(0, &base, &q, opening).is_some());
    }
    println!("colliding states of {n}: meshes {colliding}, capsules {capsule_colliding}");
    for (kind, (m, c)) in ["self", "part", "scene"].iter().zip(per_kind) {
        println!("  {kind}: meshes {m}, capsules {c}");
        // The capsules enclose the meshes: never fewer contacts of any kind.
        assert!(m <= c, "{kind}: meshes {m} > capsules {c}");
    }
    assert_eq!(agree, n, "the mesh model disagrees with franka's meshes on {} of {n} states", n - agree);
    // The meshes are tighter than the capsules, and something collides at all.
    assert!(colliding > 50 && colliding < capsule_colliding, "{colliding} vs capsules {capsule_colliding}");
}

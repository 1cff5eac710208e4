//! The shipped Panda is standard URDF: ROS's own checker (`check_urdf`, urdfdom) parses it at
//! every column height of the grid, and pinocchio (an independent parser, with its own
//! geometry) reads the collision primitives mpao uses. `check_urdf` is Debian's
//! (`liburdfdom-tools`, which `.ci/run` installs) where it is on PATH, else urdfdom's own build
//! from PyPI (`cmeel-urdfdom`, a dependency of pinocchio's `pin` wheel), which the test installs
//! into its venv under the target directory with pinocchio.

use mpao::candidates::GridSpec;
use mpao::geometry::Shape;
use mpao::io::robot::{CollisionGeometry, RobotSource, load_robot};
use nalgebra::{Matrix4, Point3, Vector3};
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common;

use common::pinocchio_venv as venv;

/// Debian's `check_urdf` where installed, else urdfdom's from the venv.
fn check_urdf() -> PathBuf {
    let on_path = Command::new("sh").args(["-c", "command -v check_urdf"]).output().unwrap();
    match on_path.status.success() {
        true => PathBuf::from(String::from_utf8_lossy(&on_path.stdout).trim()),
        false => venv().join("bin/check_urdf"),
    }
}

#[test]
fn shipped_urdf_passes_ros_check_urdf_at_every_column_height() {
    let dir = tempfile::tempdir().unwrap();
    let bin = check_urdf();
    let committed = crate::common::root().join("assets/robots/panda/panda.urdf");
    let mut files = vec![committed];
    for h in GridSpec::default().heights {
        let p = dir.path().join(format!("panda_{h}.urdf"));
        std::fs::write(&p, mpao::robot::panda::urdf(h)).unwrap();
        files.push(p);
    }
    for f in &files {
        let o = Command::new(&bin).arg(f).output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{} {}: {text}", bin.display(), f.display());
        for bad in ["Error", "Could not", "Unknown", "Warning"] {
            assert!(!text.contains(bad), "{} {}: {text}", bin.display(), f.display());
        }
        assert!(text.contains("robot name is: panda_column"), "{text}");
        assert!(text.contains("child(1):  panda_link0"), "{text}");
    }
}

/// Pinocchio's collision objects at joint values `q` (mpao's chain joints by name).
fn pinocchio_geometry(urdf: &Path, q: &[(String, f64)]) -> Vec<serde_json::Value> {
    let script = crate::common::root().join("tests/oracles/pinocchio_geometry.py");
    let values: serde_json::Map<String, serde_json::Value> = q.iter().map(|(n, v)| (n.clone(), (*v).into())).collect();
    let o = Command::new(venv().join("bin/python"))
        .arg(script)
        .arg(urdf)
        .arg(serde_json::Value::Object(values).to_string())
        .output()
        .unwrap();
    assert!(o.status.success(), "pinocchio: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap().as_array().unwrap().clone()
}

fn pose_of(v: &serde_json::Value) -> Matrix4<f64> {
    let rows: Vec<f64> = v["pose"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().clone())
        .map(|x| x.as_f64().unwrap())
        .collect();
    Matrix4::from_row_slice(&rows)
}

#[test]
fn pinocchio_reads_the_collision_primitives_mpao_uses() {
    let dir = tempfile::tempdir().unwrap();
    for h in [0.25, 1.5] {
        let urdf = dir.path().join(format!("panda_{h}.urdf"));
        std::fs::write(&urdf, mpao::robot::panda::urdf(h)).unwrap();
        let src = RobotSource { base_height: Some(h), collision: CollisionGeometry::Capsules, ..Default::default() };
        let (robot, _) = load_robot(&src).unwrap();
        // A configuration away from zero, so that every joint's frame matters.
        let q: Vec<f64> = robot.kin.joints().iter().map(|j| 0.3 * j.lower + 0.6 * j.upper).collect();
        let named: Vec<(String, f64)> =
            robot.kin.joints().iter().map(|j| j.name.clone()).zip(q.iter().copied()).collect();
        let theirs = pinocchio_geometry(&urdf, &named);
        let mut poses = Vec::new();
        robot.kin.fk_all_into(&q, &mut poses);
        let names: Vec<&str> = robot.kin.frame_names().collect();
        let near = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() < 1e-9;
        let mut matched = vec![false; theirs.len()];
        let mut take =
            |link: &str, kind: &str, radius: f64, test: &dyn Fn(&Matrix4<f64>, &serde_json::Value) -> bool| {
                let i = (0..theirs.len()).find(|&i| {
                    let t = &theirs[i];
                    !matched[i]
                        && t["link"] == link
                        && t["kind"] == kind
                        && (t["radius"].as_f64().unwrap() - radius).abs() < 1e-12
                        && test(&pose_of(t), t)
                });
                let i = i.unwrap_or_else(|| panic!("{link}: no {kind} of radius {radius} in pinocchio's model"));
                matched[i] = true;
            };
        let mut shapes = 0;
        for (fi, placed) in robot.collision.frames.iter().enumerate() {
            let link = names[fi];
            for s in placed {
                let world = poses[fi] * s.origin;
                shapes += 1;
                match &s.shape {
                    Shape::Capsule { a, b, radius } => {
                        // A cylinder between the end centres and a sphere on each.
                        let (wa, wb) = ((world * a).coords, (world * b).coords);
                        let axis = (wb - wa).normalize();
                        let half = (wb - wa).norm() / 2.0;
                        take(link, "Cylinder", *radius, &|m, t| {
                            let c = Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
                            let z = Vector3::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]);
                            near(c, (wa + wb) / 2.0)
                                && (z.dot(&axis).abs() - 1.0).abs() < 1e-9
                                && (t["half_length"].as_f64().unwrap() - half).abs() < 1e-9
                        });
                        for end in [wa, wb] {
                            take(link, "Sphere", *radius, &|m, _| {
                                near(Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), end)
                            });
                        }
                    }
                    Shape::Cylinder { radius, half_length } => {
                        let c = (world * Point3::origin()).coords;
                        take(link, "Cylinder", *radius, &|m, t| {
                            near(Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), c)
                                && (t["half_length"].as_f64().unwrap() - half_length).abs() < 1e-9
                        });
                    }
                    Shape::Sphere { radius } => {
                        let c = (world * Point3::origin()).coords;
                        take(link, "Sphere", *radius, &|m, _| near(Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), c));
                    }
                    other => panic!("{link}: unexpected {}", other.kind()),
                }
            }
        }
        assert_eq!(shapes, 18, "17 capsules and the column");
        let extra: Vec<&serde_json::Value> =
            theirs.iter().zip(&matched).filter(|(_, m)| !**m).map(|(t, _)| t).collect();
        assert!(extra.is_empty(), "pinocchio has primitives mpao does not: {extra:?}");
    }
}

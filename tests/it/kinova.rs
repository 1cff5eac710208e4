//! A ROS description with COLLADA collision meshes: example-robot-data's Kinova Gen2 (j2s6s200)
//! loads with its `.dae` meshes, and its FK equals an independent evaluation of the URDF's
//! joint chain written here (XML read with roxmltree, transforms composed with nalgebra).

use crate::common;

use mpao::collide::ParryModel;
use mpao::geometry::Shape;
use mpao::io::robot::{RobotSource, load_robot};
use mpao::math::Pose;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use std::collections::HashMap;
use std::path::PathBuf;

fn urdf() -> (PathBuf, PathBuf) {
    let share = common::example_robot_data();
    (share.join("example-robot-data/robots/kinova_description/robots/kinova.urdf"), share)
}

fn floats(s: Option<&str>, default: [f64; 3]) -> [f64; 3] {
    match s {
        None => default,
        Some(s) => {
            let v: Vec<f64> = s.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        }
    }
}

/// The URDF's joints by child link: (parent, type, origin, axis, name).
type Joints = HashMap<String, (String, String, Isometry3<f64>, Vector3<f64>, String)>;

fn joints_of(text: &str) -> Joints {
    let doc = roxmltree::Document::parse(text).unwrap();
    let mut out = HashMap::new();
    for j in doc.root_element().children().filter(|n| n.has_tag_name("joint")) {
        let child = j.children().find(|c| c.has_tag_name("child")).unwrap().attribute("link").unwrap();
        let parent = j.children().find(|c| c.has_tag_name("parent")).unwrap().attribute("link").unwrap();
        let origin = j.children().find(|c| c.has_tag_name("origin"));
        let xyz = floats(origin.and_then(|o| o.attribute("xyz")), [0.0; 3]);
        let rpy = floats(origin.and_then(|o| o.attribute("rpy")), [0.0; 3]);
        // URDF: rotation = Rz(yaw) Ry(pitch) Rx(roll), fixed axes.
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rpy[2])
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), rpy[1])
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), rpy[0]);
        let axis =
            floats(j.children().find(|c| c.has_tag_name("axis")).and_then(|a| a.attribute("xyz")), [1.0, 0.0, 0.0]);
        out.insert(
            child.to_string(),
            (
                parent.to_string(),
                j.attribute("type").unwrap().to_string(),
                Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), rot),
                Vector3::from(axis),
                j.attribute("name").unwrap().to_string(),
            ),
        );
    }
    out
}

/// Pose of `link` in `base` for joint values by name.
fn reference_fk(joints: &Joints, base: &str, link: &str, q: &HashMap<String, f64>) -> Pose {
    let mut t = Pose::identity();
    let mut l = link.to_string();
    while l != base {
        let (parent, kind, origin, axis, name) = &joints[&l];
        let v = q.get(name).copied().unwrap_or(0.0);
        let motion = match kind.as_str() {
            "revolute" | "continuous" => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Unit::new_normalize(*axis), v),
            ),
            "prismatic" => Isometry3::from_parts(Translation3::from(axis.normalize() * v), UnitQuaternion::identity()),
            _ => Pose::identity(),
        };
        t = origin * motion * t;
        l = parent.clone();
    }
    t
}

#[test]
fn kinova_loads_with_collada_meshes_and_fk_equals_the_reference() {
    let (path, share) = urdf();
    let src =
        RobotSource { urdf: Some(path.clone()), package_paths: vec![share], visual_meshes: true, ..Default::default() };
    let (r, warnings) = load_robot(&src).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(r.kin.dof(), 6, "j2s6s200: six arm joints");
    // Every link with collision geometry has its COLLADA mesh, with triangles, in metres.
    let mut meshes = 0;
    for l in &r.model.links {
        for c in &l.collisions {
            let Shape::Mesh { mesh, source } = &c.shape else { continue };
            assert!(source.ends_with(".dae"), "{source}");
            assert!(mesh.num_triangles() > 20, "{}: {source} has {} triangles", l.name, mesh.num_triangles());
            let (lo, hi) = mesh.bounds().unwrap();
            let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f32, f32::max);
            assert!(size > 0.02 && size < 0.6, "{}: {source} is {size} m across", l.name);
            meshes += 1;
        }
    }
    assert!(meshes >= 8, "{meshes} collision meshes");
    // Collision queries take them as convex hulls.
    let pm = ParryModel::new(&r.collision);
    assert_eq!(pm.frames.iter().map(Vec::len).sum::<usize>(), r.collision.num_shapes());

    let joints = joints_of(&std::fs::read_to_string(&path).unwrap());
    let base = r.kin.base_name().to_string();
    let names: Vec<String> = r.kin.joints().iter().map(|j| j.name.clone()).collect();
    let frames: Vec<String> = r.kin.frame_names().map(str::to_string).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let q: Vec<f64> = r
            .kin
            .joints()
            .iter()
            .map(|j| {
                let (lo, hi) = if j.lower.is_finite() { (j.lower, j.upper) } else { (-3.2, 3.2) };
                rng.random_range(lo..hi)
            })
            .collect();
        let by_name: HashMap<String, f64> = names.iter().cloned().zip(q.iter().copied()).collect();
        let ours = r.kin.fk_all(&q);
        for (i, f) in frames.iter().enumerate() {
            let theirs = reference_fk(&joints, &base, f, &by_name);
            let (dp, dr) = mpao::math::pose_distance(&ours[i], &theirs);
            assert!(dp < 1e-9 && dr < 1e-9, "{f} at {q:?}: {dp:e} m, {dr:e} rad");
        }
    }

    // The reach bound of a chain whose axes do not meet (robot::reach) holds over the
    // reference FK's tip at any joint values, and is not loose by more than a few cm.
    let reach = r.kin.reach().expect("all revolute");
    let tip = r.kin.tip_name().to_string();
    let mut longest = 0.0f64;
    for _ in 0..20000 {
        let q: Vec<f64> = names.iter().map(|_| rng.random_range(-3.2..3.2)).collect();
        let by_name: HashMap<String, f64> = names.iter().cloned().zip(q.iter().copied()).collect();
        let d = (reference_fk(&joints, &base, &tip, &by_name) * reach.wrist - reach.shoulder).norm();
        assert!(d <= reach.length + 1e-12, "wrist {d} m from the shoulder, bound {}", reach.length);
        longest = longest.max(d);
    }
    assert!(longest > reach.length - 0.03, "bound {} vs longest sampled {longest}", reach.length);
}

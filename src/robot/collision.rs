//! The robot's collision model: shapes per kinematic frame and the link pairs that are checked
//! against each other for self-collision.
//!
//! Excluded from self-collision: (1) adjacent links — a frame and its nearest ancestor that has
//! collision geometry (frames without geometry, such as a flange or TCP, are skipped over), since
//! their shapes overlap at the joint by construction; (2) pairs the description disables (SRDF
//! `disable_collisions`), e.g. links that can never touch.

use super::kinematics::Kinematics;
use super::model::RobotModel;
use crate::geometry::PlacedShape;

#[derive(Debug, Clone, PartialEq)]
pub struct ExcludedPair {
    pub a: usize,
    pub b: usize,
    pub reason: String,
}

#[derive(Debug, Clone)]
pub struct CollisionModel {
    /// Shapes of each kinematic frame (index = `Kinematics` frame index).
    pub frames: Vec<Vec<PlacedShape>>,
    /// Frame pairs (a < b) checked for self-collision.
    pub self_pairs: Vec<(usize, usize)>,
    pub excluded: Vec<ExcludedPair>,
}

impl CollisionModel {
    pub fn new(model: &RobotModel, kin: &Kinematics) -> Self {
        let n = kin.frame_names().count();
        let frames: Vec<Vec<PlacedShape>> = (0..n).map(|i| model.links[kin.frame_link(i)].collisions.clone()).collect();
        let has = |i: usize| !frames[i].is_empty();
        let geometric_parent = |mut i: usize| {
            while let Some(p) = kin.frame_parent(i) {
                if has(p) {
                    return Some(p);
                }
                i = p;
            }
            None
        };
        let name = |i: usize| model.links[kin.frame_link(i)].name.as_str();
        let mut self_pairs = Vec::new();
        let mut excluded = Vec::new();
        for a in (0..n).filter(|&i| has(i)) {
            for b in (a + 1..n).filter(|&i| has(i)) {
                let reason = if geometric_parent(b) == Some(a) || geometric_parent(a) == Some(b) {
                    Some("adjacent".to_string())
                } else {
                    model
                        .disabled_collisions
                        .iter()
                        .find(|(x, y, _)| (x == name(a) && y == name(b)) || (x == name(b) && y == name(a)))
                        .map(|(_, _, r)| if r.is_empty() { "disabled".to_string() } else { r.clone() })
                };
                match reason {
                    Some(reason) => excluded.push(ExcludedPair { a, b, reason }),
                    None => self_pairs.push((a, b)),
                }
            }
        }
        CollisionModel { frames, self_pairs, excluded }
    }

    pub fn num_shapes(&self) -> usize {
        self.frames.iter().map(Vec::len).sum()
    }
}

/// parry shapes of a collision model, converted once (f32 as parry3d uses).
pub struct ParryModel {
    /// Per frame: (pose of the shape in the frame, shape).
    pub frames: Vec<Vec<(crate::math::Pose, parry3d::shape::SharedShape)>>,
}

/// Converts a core shape. Link meshes become their convex hull: robot link meshes are close to
/// convex and parry tests convex pairs exactly. Cylinders are along z here, along y in parry.
pub fn to_parry(s: &PlacedShape) -> Option<(crate::math::Pose, parry3d::shape::SharedShape)> {
    use crate::geometry::Shape;
    use parry3d::math::Vector as V;
    use parry3d::shape::SharedShape;
    let p = |x: &nalgebra::Point3<f64>| V::new(x.x as f32, x.y as f32, x.z as f32);
    Some(match &s.shape {
        Shape::Sphere { radius } => (s.origin, SharedShape::ball(*radius as f32)),
        Shape::Capsule { a, b, radius } => (s.origin, SharedShape::capsule(p(a), p(b), *radius as f32)),
        Shape::Cuboid { half_extents: h } => (s.origin, SharedShape::cuboid(h.x as f32, h.y as f32, h.z as f32)),
        Shape::Cylinder { radius, half_length } => {
            let y_to_z =
                nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
            (
                s.origin * nalgebra::Isometry3::from_parts(nalgebra::Translation3::identity(), y_to_z),
                SharedShape::cylinder(*half_length as f32, *radius as f32),
            )
        }
        Shape::Mesh { mesh, .. } => {
            let pts: Vec<V> = mesh.positions.iter().map(|v| V::new(v[0], v[1], v[2])).collect();
            (s.origin, SharedShape::convex_hull(&pts)?)
        }
    })
}

/// parry pose of a core pose.
pub fn parry_pose(p: &crate::math::Pose) -> parry3d::math::Pose {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    parry3d::math::Pose::from_parts(
        parry3d::math::Vector::new(t.x as f32, t.y as f32, t.z as f32),
        parry3d::math::Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}

impl ParryModel {
    pub fn new(model: &CollisionModel) -> Self {
        ParryModel { frames: model.frames.iter().map(|fs| fs.iter().filter_map(to_parry).collect()).collect() }
    }

    /// Where the shapes of frames `a` and `b` touch (a contact point), given every frame's pose.
    pub fn pair_contact(&self, a: usize, b: usize, frame_poses: &[crate::math::Pose]) -> Option<[f64; 3]> {
        self.frames[a].iter().find_map(|(oa, sa)| {
            let pa = parry_pose(&(frame_poses[a] * oa));
            self.frames[b].iter().find_map(|(ob, sb)| {
                let pb = parry_pose(&(frame_poses[b] * ob));
                let touching =
                    parry3d::query::intersection_test(&pa, sa.as_ref(), &pb, sb.as_ref()).is_ok_and(|r| r.intersecting);
                touching.then(|| {
                    let c = parry3d::query::contact(&pa, sa.as_ref(), &pb, sb.as_ref(), 0.0).ok().flatten();
                    c.map(|c| [c.point1.x as f64, c.point1.y as f64, c.point1.z as f64]).unwrap_or([0.0; 3])
                })
            })
        })
    }

    /// Non-excluded frame pairs whose shapes intersect, given every frame's pose.
    pub fn self_collisions(&self, model: &CollisionModel, frame_poses: &[crate::math::Pose]) -> Vec<(usize, usize)> {
        model.self_pairs.iter().copied().filter(|&(a, b)| self.pair_contact(a, b, frame_poses).is_some()).collect()
    }
}

//! The collision boundary: what the plan checker collides with (`Obstacles`), and the
//! conversions between the core's shapes and parry's. The checker asks only `Obstacles`, so an
//! obstacle representation other than the scene mesh (the depth voxels of `depth`, which run
//! parry's pair tests on their own cubes) only has to implement it; the scene's point queries
//! for its part region (`scene`) are the one other use of parry's queries.

use crate::geometry::{PlacedShape, Shape as CoreShape};
use crate::math::Pose;
use crate::object::articulation::{Articulation, PartShape};
use crate::robot::collision::CollisionModel;
use crate::scene::Scene;
use nalgebra::{Point3, Vector3};
use parry3d::math::Vector as PV;
use parry3d::query::RayCast;
use parry3d::shape::{ConvexPolyhedron, Cuboid, Shape, SharedShape};

mod hull;
mod mesh;
pub use hull::Hull;

/// The static geometry a plan is checked against (the scene without the moving part).
pub trait Obstacles: Sync {
    /// A point where `shape` placed at `pose` (world frame) touches the obstacles, if it does.
    fn contact(&self, pose: &Pose, shape: &dyn Shape) -> Option<Point3<f64>>;

    /// First surface along the ray (unit `dir`) up to `max`: its distance and the surface's
    /// outward normal.
    fn ray_hit(&self, origin: Point3<f64>, dir: Vector3<f64>, max: f64) -> Option<(f64, Vector3<f64>)>;

    /// Distance along the ray to the first surface, up to `max`.
    fn ray(&self, origin: Point3<f64>, dir: Vector3<f64>, max: f64) -> Option<f64> {
        self.ray_hit(origin, dir, max).map(|(t, _)| t)
    }

    /// Whether the capsule around segment `a`–`b` (world) with `radius` certainly touches
    /// nothing, so that `contact` finds no shape inside it in contact: a cheaper query the
    /// plan checker uses to skip states. `false` means not known (the default: no shortcut).
    fn capsule_clear(&self, _a: &Point3<f64>, _b: &Point3<f64>, _radius: f64) -> bool {
        false
    }

    /// Whether `contact` finds a point: a broad phase whose point is not wanted asks this,
    /// which may skip the work of locating the contact.
    fn intersects(&self, pose: &Pose, shape: &dyn Shape) -> bool {
        self.contact(pose, shape).is_some()
    }
}

fn parry_ray(origin: Point3<f64>, dir: Vector3<f64>) -> parry3d::query::Ray {
    parry3d::query::Ray::new(
        PV::new(origin.x as f32, origin.y as f32, origin.z as f32),
        PV::new(dir.x as f32, dir.y as f32, dir.z as f32),
    )
}

/// The triangle-mesh scene, through parry's BVH.
impl Obstacles for Scene {
    fn contact(&self, pose: &Pose, shape: &dyn Shape) -> Option<Point3<f64>> {
        if !self.intersects(pose, shape) {
            return None;
        }
        let c = mesh::contact(&parry3d::math::Pose::IDENTITY, self.collision(), &parry_pose(pose), shape);
        Some(match c {
            Some(c) => Point3::new(c.point1.x as f64, c.point1.y as f64, c.point1.z as f64),
            None => Point3::from(pose.translation.vector),
        })
    }

    /// The normal is the hit triangle's by its winding (counter-clockwise = outward, as OBJ and
    /// glTF meshes are written), not parry's, which faces the ray.
    fn ray_hit(&self, origin: Point3<f64>, dir: Vector3<f64>, max: f64) -> Option<(f64, Vector3<f64>)> {
        self.first_hit(origin, dir, max).map(|(t, _, n)| (t, n))
    }

    fn intersects(&self, pose: &Pose, shape: &dyn Shape) -> bool {
        mesh::intersects(&parry3d::math::Pose::IDENTITY, self.collision(), &parry_pose(pose), shape)
    }

    fn ray(&self, origin: Point3<f64>, dir: Vector3<f64>, max: f64) -> Option<f64> {
        self.collision().cast_local_ray(&parry_ray(origin, dir), max as f32, false).map(|t| t as f64)
    }

    /// parry's intersection test of the capsule with the mesh (`mesh::capsule_intersects`);
    /// `contact` starts with the same test on the shapes inside it. Callers keep a margin to
    /// f32 rounding (feasibility).
    fn capsule_clear(&self, a: &Point3<f64>, b: &Point3<f64>, radius: f64) -> bool {
        let p = |x: &Point3<f64>| PV::new(x.x as f32, x.y as f32, x.z as f32);
        let capsule = parry3d::shape::Capsule::new(p(a), p(b), radius as f32);
        !mesh::capsule_intersects(self.collision(), &parry3d::math::Pose::IDENTITY, &capsule)
    }
}

impl Scene {
    /// The first triangle along a ray (unit `dir`) up to `max`: distance, triangle index and its
    /// unit normal by winding.
    pub fn first_hit(&self, origin: Point3<f64>, dir: Vector3<f64>, max: f64) -> Option<(f64, usize, Vector3<f64>)> {
        let hit = self.collision().cast_local_ray_and_get_normal(&parry_ray(origin, dir), max as f32, false)?;
        let i = hit.subshape as usize;
        let t = self.mesh.triangles.get(i)?;
        let p = |i: u32| {
            let v = self.mesh.positions[i as usize];
            Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64)
        };
        let n = (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0])));
        Some((hit.time_of_impact as f64, i, n.normalize()))
    }

    /// A triangle's colour: the mean of its vertex colours, when the mesh has them.
    pub fn triangle_color(&self, i: usize) -> Option<[u8; 3]> {
        let c = self.mesh.vertex_colors.as_ref()?;
        let t = self.mesh.triangles.get(i)?;
        let sum = t.iter().fold([0u32; 3], |a, &v| {
            let x = c[v as usize];
            [a[0] + x[0] as u32, a[1] + x[1] as u32, a[2] + x[2] as u32]
        });
        Some(sum.map(|v| (v / 3) as u8))
    }
}

/// Whether two convex shapes intersect: `shape_contact` without locating the contact.
pub fn shapes_intersect(pa: &Pose, a: &dyn Shape, pb: &Pose, b: &dyn Shape) -> bool {
    mesh::intersects(&parry_pose(pa), a, &parry_pose(pb), b)
}

/// Where two convex shapes touch: a point on `a`, if they intersect.
pub fn shape_contact(pa: &Pose, a: &dyn Shape, pb: &Pose, b: &dyn Shape) -> Option<[f64; 3]> {
    shapes_intersect(pa, a, pb, b).then(|| {
        let c = mesh::contact(&parry_pose(pa), a, &parry_pose(pb), b);
        c.map(|c| [c.point1.x as f64, c.point1.y as f64, c.point1.z as f64]).unwrap_or([0.0; 3])
    })
}

/// Axis-aligned bounds of a placed shape: (min, max) corners in the frame of `pose`'s parent.
pub fn shape_bounds(pose: &Pose, shape: &dyn Shape) -> (Point3<f64>, Point3<f64>) {
    let a = shape.compute_aabb(&parry_pose(pose));
    let p = |v: PV| Point3::new(v.x as f64, v.y as f64, v.z as f64);
    (p(a.mins), p(a.maxs))
}

/// parry shapes of a robot's collision model, converted once (f32 as parry3d uses).
pub struct ParryModel {
    /// Per frame: (pose of the shape in the frame, shape).
    pub frames: Vec<Vec<(Pose, SharedShape)>>,
}

/// Converts a core shape. Link meshes become their convex hull (`Hull`: parry's polyhedron with
/// a faster support function): robot link meshes are close to convex and parry tests convex
/// pairs exactly. Cylinders are along z here, along y in parry.
pub fn to_parry(s: &PlacedShape) -> Option<(Pose, SharedShape)> {
    let p = |x: &Point3<f64>| PV::new(x.x as f32, x.y as f32, x.z as f32);
    Some(match &s.shape {
        CoreShape::Sphere { radius } => (s.origin, SharedShape::ball(*radius as f32)),
        CoreShape::Capsule { a, b, radius } => (s.origin, SharedShape::capsule(p(a), p(b), *radius as f32)),
        CoreShape::Cuboid { half_extents: h } => (s.origin, SharedShape::cuboid(h.x as f32, h.y as f32, h.z as f32)),
        CoreShape::Cylinder { radius, half_length } => {
            let y_to_z = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
            (
                s.origin * nalgebra::Isometry3::from_parts(nalgebra::Translation3::identity(), y_to_z),
                SharedShape::cylinder(*half_length as f32, *radius as f32),
            )
        }
        CoreShape::Mesh { mesh, .. } => {
            let pts: Vec<PV> = mesh.positions.iter().map(|v| PV::new(v[0], v[1], v[2])).collect();
            (s.origin, SharedShape::new(Hull::from_points(&pts)?))
        }
    })
}

/// parry pose of a core pose.
pub fn parry_pose(p: &Pose) -> parry3d::math::Pose {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    parry3d::math::Pose::from_parts(
        PV::new(t.x as f32, t.y as f32, t.z as f32),
        parry3d::math::Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}

impl ParryModel {
    pub fn new(model: &CollisionModel) -> Self {
        Self::from_frames(&model.frames)
    }

    /// The exact shapes of a model that has them (`CollisionModel::exact`).
    pub fn exact(model: &CollisionModel) -> Option<Self> {
        model.exact.as_deref().map(Self::from_frames)
    }

    pub fn from_frames(frames: &[Vec<PlacedShape>]) -> Self {
        ParryModel { frames: frames.iter().map(|fs| fs.iter().filter_map(to_parry).collect()).collect() }
    }

    /// Where the shapes of frames `a` and `b` touch (a contact point), given every frame's pose.
    pub fn pair_contact(&self, a: usize, b: usize, frame_poses: &[Pose]) -> Option<[f64; 3]> {
        self.frames[a].iter().find_map(|(oa, sa)| {
            self.frames[b].iter().find_map(|(ob, sb)| {
                shape_contact(&(frame_poses[a] * oa), sa.as_ref(), &(frame_poses[b] * ob), sb.as_ref())
            })
        })
    }

    /// A lower bound of the distance between the shapes of frames `a` and `b` (m), None where
    /// it cannot be had (shapes touching, not convex, or parry unable to measure a pair). Per
    /// shape pair, the gap between the two along the direction of parry's closest points: the
    /// second shape's least extent along it minus the first's greatest, from their support
    /// points. Any direction's gap bounds the distance from below (so it holds whatever parry's
    /// iteration reached, unlike its distance, which can come out above the true one); f32
    /// rounding, about 1e-7 m here, is all it can be off by.
    pub fn pair_gap(&self, a: usize, b: usize, frame_poses: &[Pose]) -> Option<f64> {
        use parry3d::query::ClosestPoints;
        let mut gap = f64::INFINITY;
        for (oa, sa) in &self.frames[a] {
            for (ob, sb) in &self.frames[b] {
                let (pa, pb) = (parry_pose(&(frame_poses[a] * oa)), parry_pose(&(frame_poses[b] * ob)));
                let (ma, mb) = (sa.as_support_map()?, sb.as_support_map()?);
                let ClosestPoints::WithinMargin(p1, p2) =
                    parry3d::query::closest_points(&pa, sa.as_ref(), &pb, sb.as_ref(), 1e3).ok()?
                else {
                    return None;
                };
                let d = p2 - p1;
                let len = d.length();
                if len.is_nan() || len <= 0.0 {
                    return None;
                }
                let n = d / len;
                let (reach_a, reach_b) = (ma.support_point(&pa, n).dot(n), mb.support_point(&pb, -n).dot(n));
                gap = gap.min((reach_b - reach_a) as f64);
            }
        }
        gap.is_finite().then_some(gap)
    }

    /// Whether the shapes of frames `a` and `b` intersect (`pair_contact` finds a point).
    pub fn pair_intersects(&self, a: usize, b: usize, frame_poses: &[Pose]) -> bool {
        self.frames[a].iter().any(|(oa, sa)| {
            self.frames[b].iter().any(|(ob, sb)| {
                shapes_intersect(&(frame_poses[a] * oa), sa.as_ref(), &(frame_poses[b] * ob), sb.as_ref())
            })
        })
    }

    /// Non-excluded frame pairs whose shapes intersect, given every frame's pose.
    pub fn self_collisions(&self, model: &CollisionModel, frame_poses: &[Pose]) -> Vec<(usize, usize)> {
        model.self_pairs.iter().copied().filter(|&(a, b)| self.pair_contact(a, b, frame_poses).is_some()).collect()
    }

    /// A point where a shape of `frame` at `pose` touches the obstacles, if any does.
    pub fn frame_contact(&self, frame: usize, pose: &Pose, obstacles: &dyn Obstacles) -> Option<[f64; 3]> {
        self.frames[frame]
            .iter()
            .find_map(|(o, shape)| obstacles.contact(&(pose * o), shape.as_ref()))
            .map(|p| [p.x, p.y, p.z])
    }

    /// Whether a shape of `frame` at `pose` touches the obstacles (`frame_contact` finds one).
    pub fn frame_intersects(&self, frame: usize, pose: &Pose, obstacles: &dyn Obstacles) -> bool {
        self.frames[frame].iter().any(|(o, shape)| obstacles.intersects(&(pose * o), shape.as_ref()))
    }
}

/// The part's collision geometry at each opening of `openings` (one shape, placed at each).
/// A mesh body's collision structure is built once and shared by every placement.
pub fn part_colliders(art: &Articulation, openings: &[f64], shrink: f64) -> Vec<(Pose, SharedShape)> {
    match &art.shape {
        PartShape::Mesh { pose, part } => {
            let shape = mesh_collider(&part.body, shrink);
            openings.iter().map(|&s| (art.motion(s) * pose, shape.clone())).collect()
        }
        _ => openings.iter().map(|&s| part_collider(art, s, shrink)).collect(),
    }
}

/// Points moved `shrink` (m) towards their centre (a point nearer than that to it: onto it), as
/// parry's f32: the inset of a part's shape that keeps its form.
fn inset(points: impl ExactSizeIterator<Item = Point3<f64>> + Clone, shrink: f64) -> Vec<PV> {
    let c = points.clone().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len().max(1) as f64;
    points
        .map(|p| {
            let d = p.coords - c;
            let n = d.norm();
            let q = if n > shrink { c + d * ((n - shrink) / n) } else { c };
            PV::new(q.x as f32, q.y as f32, q.z as f32)
        })
        .collect()
}

/// A body mesh as a parry triangle mesh, inset by `shrink`. A body without triangles (which
/// loading refuses) would be a point.
fn mesh_collider(mesh: &crate::geometry::TriMesh, shrink: f64) -> SharedShape {
    let points = mesh.positions.iter().map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64));
    parry3d::shape::TriMesh::new(inset(points, shrink), mesh.triangles.clone())
        .map(SharedShape::new)
        .unwrap_or_else(|_| SharedShape::ball(1e-6))
}

/// The part's collision geometry at opening `s` as a parry shape and its pose; `shrink` (m)
/// makes it smaller on every side (used for the swept-volume check, where touching the gap's
/// neighbours is not a collision).
pub fn part_collider(art: &Articulation, s: f64, shrink: f64) -> (Pose, SharedShape) {
    match art.shape_at(s) {
        PartShape::Mesh { pose, part } => (pose, mesh_collider(&part.body, shrink)),
        PartShape::Slab { pose, half_extents } => {
            let h = half_extents.map(|x| (x - shrink).max(1e-4));
            (pose, SharedShape::new(Cuboid::new(PV::new(h.x as f32, h.y as f32, h.z as f32))))
        }
        PartShape::Plate { points } => {
            let hull = ConvexPolyhedron::from_convex_hull(&inset(points.iter().copied(), shrink))
                .expect("a lid plate has volume");
            (Pose::identity(), SharedShape::new(hull))
        }
    }
}

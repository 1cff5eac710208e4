//! A scene: its triangle mesh (z-up, metres) and the collision structure over it (parry's BVH).
//! The static scene a plan is checked against is the scene without the closed part
//! (`without_part`): the part is simulated separately at each opening.

use crate::geometry::TriMesh;
use crate::math::Pose;
use crate::object::ArticulatedObject;
use crate::object::articulation::{Articulation, PartShape, face_frame};
use crate::robot::collision::parry_pose;
use nalgebra::Point3;
use parry3d::math::Vector as PV;
use parry3d::query::RayCast;
use parry3d::shape::{ConvexPolyhedron, Cuboid, SharedShape};

pub struct Scene {
    pub mesh: TriMesh,
    pub collision: parry3d::shape::TriMesh,
}

/// Margin (m) around the closed part within which scene triangles count as the part.
pub const PART_REGION_MARGIN: f64 = 0.01;

impl Scene {
    /// Builds the BVH. Fails only for meshes parry rejects (e.g. no triangles).
    pub fn new(mesh: TriMesh) -> Result<Self, String> {
        let verts: Vec<PV> = mesh.positions.iter().map(|p| PV::new(p[0], p[1], p[2])).collect();
        let collision = parry3d::shape::TriMesh::new(verts, mesh.triangles.clone())
            .map_err(|e| format!("cannot build the collision mesh: {e}"))?;
        Ok(Scene { mesh, collision })
    }

    /// The scene without the closed part: every triangle whose centroid lies inside the part's
    /// closed box (face rectangle × thickness behind it, reaching 3 cm past the handle in
    /// front), grown by `PART_REGION_MARGIN`, is dropped. The part's own face and body go; neighbouring fronts, carcass sides behind a
    /// gap and the wall behind stay.
    pub fn without_part(&self, obj: &ArticulatedObject) -> Result<Scene, String> {
        let frame = face_frame(obj);
        let inv = frame.inverse();
        let (hw, hh) = (obj.width() / 2.0 + PART_REGION_MARGIN, obj.height() / 2.0 + PART_REGION_MARGIN);
        // In front, the region reaches past the handle (it moves with the part).
        let standoff = (obj.handle.point - obj.face[0]).dot(&obj.normal());
        let (z_lo, z_hi) = (-obj.thickness - PART_REGION_MARGIN, PART_REGION_MARGIN.max(standoff + 0.03));
        let p = &self.mesh.positions;
        let keep = |t: &[u32; 3]| {
            let c = [0, 1, 2].map(|k| (p[t[0] as usize][k] + p[t[1] as usize][k] + p[t[2] as usize][k]) as f64 / 3.0);
            let l = inv * Point3::new(c[0], c[1], c[2]);
            !(l.x.abs() <= hw && l.y.abs() <= hh && l.z >= z_lo && l.z <= z_hi)
        };
        let mesh = TriMesh {
            positions: self.mesh.positions.clone(),
            triangles: self.mesh.triangles.iter().filter(|t| keep(t)).copied().collect(),
            vertex_colors: self.mesh.vertex_colors.clone(),
        };
        Scene::new(mesh)
    }

    /// First contact of a shape at `pose` with the scene: a point on the scene, if touching.
    pub fn contact(&self, pose: &Pose, shape: &dyn parry3d::shape::Shape) -> Option<Point3<f64>> {
        let id = parry3d::math::Pose::IDENTITY;
        let pp = parry_pose(pose);
        if !parry3d::query::intersection_test(&id, &self.collision, &pp, shape).map(|r| r.intersecting).unwrap_or(false)
        {
            return None;
        }
        let c = parry3d::query::contact(&id, &self.collision, &pp, shape, 0.0).ok().flatten();
        Some(match c {
            Some(c) => Point3::new(c.point1.x as f64, c.point1.y as f64, c.point1.z as f64),
            None => Point3::from(pose.translation.vector),
        })
    }

    /// First surface along the ray, up to `max`: distance and that triangle's normal by its
    /// winding (counter-clockwise = outward, as OBJ and glTF meshes are written).
    pub fn ray_hit(
        &self,
        origin: Point3<f64>,
        dir: nalgebra::Vector3<f64>,
        max: f64,
    ) -> Option<(f64, nalgebra::Vector3<f64>)> {
        let ray = parry3d::query::Ray::new(
            PV::new(origin.x as f32, origin.y as f32, origin.z as f32),
            PV::new(dir.x as f32, dir.y as f32, dir.z as f32),
        );
        let hit = self.collision.cast_local_ray_and_get_normal(&ray, max as f32, false)?;
        let t = self.mesh.triangles.get(hit.subshape as usize)?;
        let p = |i: u32| {
            let v = self.mesh.positions[i as usize];
            nalgebra::Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64)
        };
        let n = (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0])));
        Some((hit.time_of_impact as f64, n.normalize()))
    }

    /// Distance along the ray to the first surface, up to `max`.
    pub fn ray(&self, origin: Point3<f64>, dir: nalgebra::Vector3<f64>, max: f64) -> Option<f64> {
        let ray = parry3d::query::Ray::new(
            PV::new(origin.x as f32, origin.y as f32, origin.z as f32),
            PV::new(dir.x as f32, dir.y as f32, dir.z as f32),
        );
        self.collision.cast_local_ray(&ray, max as f32, false).map(|t| t as f64)
    }
}

/// The part's collision geometry at opening `s` as a parry shape and its pose; `shrink` (m)
/// makes it smaller on every side (used for the swept-volume check, where touching the gap's
/// neighbours is not a collision).
pub fn part_collider(art: &Articulation, s: f64, shrink: f64) -> (Pose, SharedShape) {
    match art.shape_at(s) {
        PartShape::Slab { pose, half_extents } => {
            let h = half_extents.map(|x| (x - shrink).max(1e-4));
            (pose, SharedShape::new(Cuboid::new(PV::new(h.x as f32, h.y as f32, h.z as f32))))
        }
        PartShape::Plate { points } => {
            let c = points.iter().fold(nalgebra::Vector3::zeros(), |a, p| a + p.coords) / points.len() as f64;
            let pts: Vec<PV> = points
                .iter()
                .map(|p| {
                    let d = p.coords - c;
                    let n = d.norm();
                    let q = if n > shrink { c + d * ((n - shrink) / n) } else { c };
                    PV::new(q.x as f32, q.y as f32, q.z as f32)
                })
                .collect();
            let hull = ConvexPolyhedron::from_convex_hull(&pts).expect("a lid plate has volume");
            (Pose::identity(), SharedShape::new(hull))
        }
    }
}

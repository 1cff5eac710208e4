//! A scene: its triangle mesh (z-up, metres) and the collision structure over it (parry's BVH).
//! The static scene a plan is checked against is the scene without the closed part
//! (`without_part`): the part is simulated separately at each opening. Queries against it go
//! through `collide::Obstacles`.

use crate::error::{Error, Result};
use crate::geometry::TriMesh;
use crate::object::ArticulatedObject;
use crate::object::articulation::face_frame;
use nalgebra::{Point3, Vector3};
use parry3d::math::Vector as PV;

pub struct Scene {
    pub mesh: TriMesh,
    /// parry's mesh and BVH, built on first use: a scene read only to be drawn, or only to lose
    /// its part, never pays for it (a 1M-triangle BVH takes ~0.5 s).
    collision: std::sync::OnceLock<parry3d::shape::TriMesh>,
}

/// Margin (m) around the closed part within which scene triangles count as the part.
pub const PART_REGION_MARGIN: f64 = 0.01;

impl Scene {
    /// A scene over `mesh`; its BVH is built when first queried (`collision`). Fails only for
    /// meshes parry rejects (no triangles: its one refusal); the error is `Error::Geometry`,
    /// which callers that know the file turn into `Invalid` (`Error::in_file`).
    ///
    /// A floor triangle, and a ray down onto it through `collide::Obstacles`:
    ///
    /// ```
    /// use mpao::collide::Obstacles;
    /// use mpao::geometry::TriMesh;
    /// use nalgebra::{Point3, Vector3};
    /// let floor = TriMesh { positions: vec![[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]], triangles: vec![[0, 1, 2]], vertex_colors: None };
    /// let scene = mpao::scene::Scene::new(floor).unwrap();
    /// let t = scene.ray(Point3::new(0.0, 0.0, 2.0), -Vector3::z(), 10.0).unwrap();
    /// assert!((t - 2.0).abs() < 1e-6);
    /// let empty = TriMesh { positions: vec![], triangles: vec![], vertex_colors: None };
    /// assert!(mpao::scene::Scene::new(empty).is_err());
    /// ```
    pub fn new(mesh: TriMesh) -> Result<Self> {
        if mesh.triangles.is_empty() {
            return Err(Error::geometry("mesh", "cannot build the collision mesh: it has no triangles"));
        }
        Ok(Scene { mesh, collision: std::sync::OnceLock::new() })
    }

    /// A static scene, which is there to be queried: its BVH built now, before the threads
    /// that label against it would wait on its first query.
    fn static_of(mesh: TriMesh) -> Result<Self> {
        let scene = Scene::new(mesh)?;
        scene.collision();
        Ok(scene)
    }

    /// parry's collision mesh over the scene, its BVH built on the first call (by one thread;
    /// others wait for it).
    pub fn collision(&self) -> &parry3d::shape::TriMesh {
        self.collision.get_or_init(|| {
            let verts: Vec<PV> = self.mesh.positions.iter().map(|p| PV::new(p[0], p[1], p[2])).collect();
            match parry3d::shape::TriMesh::new(verts, self.mesh.triangles.clone()) {
                Ok(m) => m,
                // `new` refused the one mesh parry rejects (no triangles).
                Err(e) => unreachable!("parry refused a mesh with triangles: {e}"),
            }
        })
    }

    /// The scene without the closed part: every triangle whose centroid lies inside the part's
    /// closed box (face rectangle × thickness behind it, reaching 3 cm past the handle in
    /// front), grown by `PART_REGION_MARGIN`, is dropped. The part's own face and body go; neighbouring fronts, carcass sides behind a
    /// gap and the wall behind stay.
    ///
    /// A part whose own geometry is known (`ArticulatedObject::part`) is taken out exactly: every
    /// triangle whose three vertices are vertices of its body or handle (the scene and the part
    /// files are written from the same geometry, so they share positions bit for bit).
    pub fn without_part(&self, obj: &ArticulatedObject) -> Result<Scene> {
        if let Some(part) = &obj.part {
            return self.without_geometry(&[&part.body, &part.handle]);
        }
        let inside = part_region(obj);
        let p = &self.mesh.positions;
        let keep = |t: &[u32; 3]| {
            let c = [0, 1, 2].map(|k| (p[t[0] as usize][k] + p[t[1] as usize][k] + p[t[2] as usize][k]) as f64 / 3.0);
            !inside(&Point3::new(c[0], c[1], c[2]))
        };
        let mesh = TriMesh {
            positions: self.mesh.positions.clone(),
            triangles: self.mesh.triangles.iter().filter(|t| keep(t)).copied().collect(),
            vertex_colors: self.mesh.vertex_colors.clone(),
        };
        Scene::static_of(mesh)
    }
}

impl Scene {
    /// The scene without every triangle all of whose vertices are vertices of `meshes`.
    fn without_geometry(&self, meshes: &[&TriMesh]) -> Result<Scene> {
        let key = |p: &[f32; 3]| p.map(f32::to_bits);
        let part: std::collections::HashSet<[u32; 3]> =
            meshes.iter().flat_map(|m| m.positions.iter().map(key)).collect();
        let p = &self.mesh.positions;
        let keep = |t: &[u32; 3]| !t.iter().all(|&i| part.contains(&key(&p[i as usize])));
        let mesh = TriMesh {
            positions: self.mesh.positions.clone(),
            triangles: self.mesh.triangles.iter().filter(|t| keep(t)).copied().collect(),
            vertex_colors: self.mesh.vertex_colors.clone(),
        };
        Scene::static_of(mesh)
    }
}

/// A box (min, max corners, world) that holds all of `part_region(obj)`: a cheap test before
/// the region's own (which may query a mesh).
pub fn part_region_bounds(obj: &ArticulatedObject) -> (Point3<f64>, Point3<f64>) {
    // The face's slab (the region without part geometry), joined with the part's vertices.
    let n = obj.normal().into_inner();
    let standoff = (obj.handle.point - obj.face[0]).dot(&n);
    let (back, front) = (obj.thickness, standoff.max(0.0) + 0.03);
    let slab = obj.face.iter().flat_map(|c| [c - n * back, c + n * front]);
    let part = obj.part.iter().flat_map(|p| p.body.positions.iter().chain(&p.handle.positions));
    let part = part.map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64));
    let far = Point3::from(Vector3::repeat(f64::INFINITY));
    let near = Point3::from(Vector3::repeat(f64::NEG_INFINITY));
    let (lo, hi) = slab.chain(part).fold((far, near), |(l, h), p| (l.inf(&p), h.sup(&p)));
    let m = Vector3::repeat(PART_REGION_MARGIN + 1e-3);
    (lo - m, hi + m)
}

/// A test of world points: inside a region or not.
pub type Region = Box<dyn Fn(&Point3<f64>) -> bool + Send + Sync>;

/// Whether a world point lies in the closed part's region: the face rectangle × the part's
/// thickness behind it, reaching 3 cm past the handle in front, grown by `PART_REGION_MARGIN`.
/// What `Scene::without_part` drops, and what depth obstacles drop from their points.
pub fn part_region(obj: &ArticulatedObject) -> Region {
    if let Some(part) = &obj.part {
        // Its own geometry: within the margin of its body or handle surface.
        let mut all = part.body.clone();
        all.append(&part.handle);
        let verts: Vec<PV> = all.positions.iter().map(|p| PV::new(p[0], p[1], p[2])).collect();
        if let Ok(mesh) = parry3d::shape::TriMesh::new(verts, all.triangles) {
            use parry3d::query::PointQuery;
            return Box::new(move |p: &Point3<f64>| {
                let q = PV::new(p.x as f32, p.y as f32, p.z as f32);
                (mesh.distance_to_local_point(q, false) as f64) <= PART_REGION_MARGIN
            });
        }
    }
    let inv = face_frame(obj).inverse();
    let (hw, hh) = (obj.width() / 2.0 + PART_REGION_MARGIN, obj.height() / 2.0 + PART_REGION_MARGIN);
    // In front, the region reaches past the handle (it moves with the part).
    let standoff = (obj.handle.point - obj.face[0]).dot(&obj.normal());
    let (z_lo, z_hi) = (-obj.thickness - PART_REGION_MARGIN, PART_REGION_MARGIN.max(standoff + 0.03));
    Box::new(move |p: &Point3<f64>| {
        let l = inv * p;
        l.x.abs() <= hw && l.y.abs() <= hh && l.z >= z_lo && l.z <= z_hi
    })
}

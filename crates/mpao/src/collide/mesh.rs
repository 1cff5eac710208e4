//! A convex shape against a triangle mesh: parry's answer, got cheaper.
//!
//! parry tests a shape against a mesh by walking the mesh's BVH with the shape's bounding box
//! and running its pair test (GJK) on every triangle whose box overlaps: most of the labelling
//! time on real meshes (docs/benchmarks.md). Here the same walk, pruned where no triangle can
//! be near, answers in closed form every triangle it can and asks parry's pair test about the
//! rest. A capsule is its segment and radius; a Franka hull lies inside its enclosing capsule,
//! any other convex shape inside its bounding sphere. parry's GJK is not the exact distance: on
//! fine meshes it calls a capsule or a hull touching a triangle up to 6.4 mm away (in up to half
//! the pairs 0.1–1 mm apart), and never called a capsule more than 0.1 mm inside apart (hulls
//! it did, so they are never taken as touching here) (`band::parry_band`). So a triangle more
//! than `APART` beyond the shape's stand-in is apart, one more than `TOUCHING` inside a capsule
//! touches, and only the triangles between go to parry: the answer for the mesh, whether any
//! triangle touches, is parry's.

use crate::geometry::{segment_closest, segment_point_closest};
use nalgebra::Point3;
use parry3d::bounding_volume::BoundingVolume;
use parry3d::math::{Pose, Vector as PV};
use parry3d::partitioning::BvhNode;
use parry3d::query::{Contact, DefaultQueryDispatcher, QueryDispatcher};
use parry3d::shape::{Capsule, Shape, TriMesh, Triangle};

/// How far (m) beyond a shape a triangle lies where parry's pair test is taken to call it apart
/// (the widest gap it was seen to call touching: 6.4 mm), and how far inside a capsule where it
/// is taken to call it touching (`band::parry_band`).
const APART: f64 = 1e-2;
const TOUCHING: f64 = 1e-4;

/// `parry3d::query::intersection_test(pa, a, pb, b)`'s answer, a triangle mesh against a convex
/// shape (either way round) walked as `mesh_intersects` walks it.
pub fn intersects(pa: &Pose, a: &dyn Shape, pb: &Pose, b: &dyn Shape) -> bool {
    // As parry: the second shape in the first's frame; a mesh second is walked with the other
    // shape in its frame.
    let pos12 = pa.inv_mul(pb);
    if let Some(m) = a.as_trimesh()
        && let Some(walk) = Walk::new(&pos12, b)
    {
        return mesh_intersects(m, &pos12, b, &walk);
    }
    if let Some(m) = b.as_trimesh() {
        let pos21 = pos12.inverse();
        if let Some(walk) = Walk::new(&pos21, a) {
            return mesh_intersects(m, &pos21, a, &walk);
        }
    }
    DefaultQueryDispatcher.intersection_test(&pos12, a, b).is_ok_and(|r| r.intersecting)
}

/// Whether `capsule`, at `pose12` in the mesh's frame, intersects `mesh`, as parry decides it.
pub fn capsule_intersects(mesh: &TriMesh, pose12: &Pose, capsule: &Capsule) -> bool {
    mesh_intersects(mesh, pose12, capsule, &Walk::capsule(pose12, capsule))
}

/// parry's composite test (`intersects_shape`): the leaves whose box overlaps the shape's, each
/// triangle's answer from `walk` where it has one, else parry's own test of the pair. The walk
/// answers every triangle it can before asking parry about the rest (the answer is whether any
/// touches, so the order is free).
fn mesh_intersects(mesh: &TriMesh, pose12: &Pose, shape: &dyn Shape, walk: &Walk) -> bool {
    let aabb = shape.compute_aabb(pose12);
    let hull = shape.as_shape::<super::Hull>();
    let mut band: smallvec::SmallVec<[Triangle; 16]> = smallvec::SmallVec::new();
    for leaf in mesh.bvh().leaves(|node| node.aabb().intersects(&aabb) && walk.may_touch(node)) {
        let tri = mesh.triangle(leaf);
        match walk.distance2(&tri) {
            d2 if d2 > walk.far => {}
            d2 if d2 < walk.near => return true,
            _ => band.push(tri),
        }
    }
    // The pair test parry's dispatch picks for a triangle and a capsule or a hull, called
    // directly; anything else through the dispatch.
    let support_map = shape.as_support_map().filter(|_| shape.as_capsule().is_some() || hull.is_some());
    band.iter().any(|tri| match support_map {
        Some(s) => parry3d::query::details::intersection_test_support_map_support_map(pose12, tri, s),
        None => DefaultQueryDispatcher.intersection_test(pose12, tri, shape).is_ok_and(|r| r.intersecting),
    })
}

/// `parry3d::query::contact(pa, a, pb, b, 0.0)`, a triangle mesh `a` against a convex shape `b`
/// asking parry only about the triangles that can touch it: parry's contact of a triangle apart
/// by more than the band is none, so the deepest contact is the same, found in the same order.
pub fn contact(pa: &Pose, a: &dyn Shape, pb: &Pose, b: &dyn Shape) -> Option<Contact> {
    let pose12 = pa.inv_mul(pb);
    let (Some(mesh), Some(walk)) = (a.as_trimesh(), Walk::new(&pose12, b)) else {
        return parry3d::query::contact(pa, a, pb, b, 0.0).ok().flatten();
    };
    let query = BvhNode::leaf(b.compute_aabb(&pose12).loosened(0.0), 0);
    let mut best = None::<Contact>;
    for leaf in mesh.bvh().leaves(|node| node.intersects(&query) && walk.may_touch(node)) {
        let tri = mesh.triangle(leaf);
        if walk.distance2(&tri) > walk.far {
            continue;
        }
        if let Ok(Some(c)) = DefaultQueryDispatcher.contact(&pose12, &tri, b, 0.0)
            && best.is_none_or(|b| c.dist < b.dist)
        {
            best = Some(Contact { subshape1: leaf, ..c });
        }
    }
    best.map(|mut c| {
        c.transform_by_mut(pa, pb);
        c
    })
}

/// A shape's closed-form stand-in in the mesh's frame, for one walk of the mesh's BVH: a
/// capsule's segment, a hull's enclosing capsule, or another convex shape's bounding sphere (a
/// segment of no length).
struct Walk {
    a: Point3<f64>,
    b: Point3<f64>,
    /// The radius and the band beyond it.
    reach: f64,
    /// Squared distances to the segment above `far` are apart for parry, below `near` touching.
    far: f64,
    near: f64,
}

impl Walk {
    /// The stand-in for `shape` at `pose12`, where parry's mesh test is the composite walk
    /// with a convex pair test per triangle (not for balls: parry projects their centre).
    fn new(pose12: &Pose, shape: &dyn Shape) -> Option<Self> {
        if let Some(c) = shape.as_capsule() {
            return Some(Self::capsule(pose12, c));
        }
        if shape.as_ball().is_some() || shape.as_support_map().is_none() {
            return None;
        }
        if let Some(h) = shape.as_shape::<super::Hull>() {
            let (a, b, r) = h.enclosing_capsule();
            let at = |p: [f64; 3]| point(pose12.transform_point(PV::new(p[0] as f32, p[1] as f32, p[2] as f32)));
            let reach = r + APART;
            return Some(Walk { a: at(a), b: at(b), reach, far: reach * reach, near: -1.0 });
        }
        let sphere = shape.compute_local_bounding_sphere();
        let c = point(pose12.transform_point(sphere.center));
        let reach = sphere.radius as f64 + APART;
        Some(Walk { a: c, b: c, reach, far: reach * reach, near: -1.0 })
    }

    fn capsule(pose12: &Pose, capsule: &Capsule) -> Self {
        let (a, b) =
            (point(pose12.transform_point(capsule.segment.a)), point(pose12.transform_point(capsule.segment.b)));
        let r = capsule.radius as f64;
        let near = if r > TOUCHING { (r - TOUCHING).powi(2) } else { -1.0 };
        Walk { a, b, reach: r + APART, far: (r + APART).powi(2), near }
    }

    /// Whether a node's box may hold a triangle within reach: its bounding sphere is.
    fn may_touch(&self, node: &BvhNode) -> bool {
        let (lo, hi) = (point(node.mins()), point(node.maxs()));
        let c = nalgebra::center(&lo, &hi);
        let q = segment_point_closest(&self.a, &self.b, &c);
        (q - c).norm() - (hi - lo).norm() / 2.0 <= self.reach
    }

    fn distance2(&self, tri: &Triangle) -> f64 {
        segment_triangle_distance2(&self.a, &self.b, &[point(tri.a), point(tri.b), point(tri.c)], self.reach)
    }
}

fn point(v: PV) -> Point3<f64> {
    Point3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// Squared distance between segment `a`–`b` and triangle `t`; any value above `reach²` once
/// the distance is known to exceed `reach` (a triangle whose plane the segment stays beyond).
fn segment_triangle_distance2(a: &Point3<f64>, b: &Point3<f64>, t: &[Point3<f64>; 3], reach: f64) -> f64 {
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let n = e1.cross(&e2);
    let nn = n.norm_squared();
    // Closest points lie on the triangle's edges, or are an end of the segment over the face, or
    // the segment crosses the face. A triangle too thin for its normal (sin of its angle under
    // 1e-6) is its edges.
    let mut best = f64::INFINITY;
    if nn > 1e-12 * e1.norm_squared() * e2.norm_squared() {
        let (sa, sb) = (n.dot(&(a - t[0])), n.dot(&(b - t[0])));
        let limit = reach * nn.sqrt();
        if (sa > limit && sb > limit) || (sa < -limit && sb < -limit) {
            return f64::INFINITY;
        }
        let over = |p: &Point3<f64>| (0..3).all(|k| (t[(k + 1) % 3] - t[k]).cross(&(p - t[k])).dot(&n) >= 0.0);
        if (sa <= 0.0) != (sb <= 0.0) || sa == 0.0 {
            let x = if sa == sb { *a } else { a + (b - a) * (sa / (sa - sb)) };
            if over(&x) {
                return 0.0;
            }
        }
        for (p, s) in [(a, sa), (b, sb)] {
            if over(p) {
                best = best.min(s * s / nn);
            }
        }
    }
    for k in 0..3 {
        let (p, q) = segment_closest(a, b, &t[k], &t[(k + 1) % 3]);
        best = best.min((p - q).norm_squared());
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn pv(p: &Point3<f64>) -> PV {
        PV::new(p.x as f32, p.y as f32, p.z as f32)
    }

    /// The closest point of triangle `t` to `p` (Ericson, Real-Time Collision Detection 5.1.5).
    fn closest_on_triangle(p: &Point3<f64>, t: &[Point3<f64>; 3]) -> Point3<f64> {
        let [a, b, c] = *t;
        let (ab, ac, ap) = (b - a, c - a, p - a);
        let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
        if d1 <= 0.0 && d2 <= 0.0 {
            return a;
        }
        let bp = p - b;
        let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
        if d3 >= 0.0 && d4 <= d3 {
            return b;
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            return a + ab * (d1 / (d1 - d3));
        }
        let cp = p - c;
        let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
        if d6 >= 0.0 && d5 <= d6 {
            return c;
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            return a + ac * (d2 / (d2 - d6));
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
        }
        let denom = 1.0 / (va + vb + vc);
        a + ab * (vb * denom) + ac * (vc * denom)
    }

    /// The reference distance: a point's distance to the triangle is convex along the segment,
    /// so a golden-section search over the segment finds its least value.
    fn reference_distance(a: &Point3<f64>, b: &Point3<f64>, t: &[Point3<f64>; 3]) -> f64 {
        let f = |s: f64| {
            let p = a + (b - a) * s;
            (closest_on_triangle(&p, t) - p).norm()
        };
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..200 {
            let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if f(m1) <= f(m2) { hi = m2 } else { lo = m1 }
        }
        f(0.0).min(f(1.0)).min(f((lo + hi) / 2.0))
    }

    /// Segment–triangle distances against an independent reference (closest points on the
    /// triangle, searched along the segment); segments that are points and segments parallel
    /// to an edge included. Triangles that are segments against parry's distance query (the
    /// reference's barycentric form needs area), within its relative tolerance (1e-3).
    #[test]
    fn segment_triangle_distance_is_the_distance() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let mut pt =
            || Point3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        for i in 0..3000 {
            let mut t = [pt(), pt(), pt()];
            let (a, mut b) = (pt(), pt());
            match i % 10 {
                0 => t[2] = t[0] + (t[1] - t[0]) * 0.3, // a triangle that is a segment
                1 => b = a,                             // a segment that is a point
                2 => b = a + (t[1] - t[0]) * 0.5,       // parallel to an edge
                3 => b = a + (t[2] - t[0]).cross(&(t[1] - t[0])) * 3.0, // across the face
                _ => {}
            }
            let d = segment_triangle_distance2(&a, &b, &t, f64::INFINITY).sqrt();
            if i % 10 == 0 {
                let seg = parry3d::shape::Segment::new(pv(&a), pv(&b));
                let tri = Triangle::new(pv(&t[0]), pv(&t[1]), pv(&t[2]));
                let id = Pose::IDENTITY;
                let reference = parry3d::query::distance(&id, &seg, &id, &tri).unwrap().distance as f64;
                assert!(
                    (d - reference).abs() < 1e-5 + 1e-3 * reference,
                    "case {i}: closed form {d}, parry {reference}"
                );
            } else {
                let reference = reference_distance(&a, &b, &t);
                assert!((d - reference).abs() < 1e-9, "case {i}: closed form {d}, reference {reference}");
            }
            // Beyond `reach`, any value above it.
            let reach = 0.5 * d;
            assert!(segment_triangle_distance2(&a, &b, &t, reach) > reach * reach || d == 0.0);
        }
    }

    /// A room's kind of triangles: a 3 m floor and two walls of two triangles each, meeting at
    /// a corner.
    pub(super) fn coarse_mesh() -> TriMesh {
        let v = |x: f32, y: f32, z: f32| PV::new(x, y, z);
        let verts = vec![
            v(-1.5, -1.5, 0.0),
            v(1.5, -1.5, 0.0),
            v(1.5, 1.5, 0.0),
            v(-1.5, 1.5, 0.0),
            v(-1.5, 1.5, 2.5),
            v(1.5, 1.5, 2.5),
            v(-1.5, -1.5, 2.5),
        ];
        TriMesh::new(verts, vec![[0, 1, 2], [0, 2, 3], [3, 2, 5], [3, 5, 4], [0, 3, 4], [0, 4, 6]]).unwrap()
    }

    /// A wavy, folded surface of small triangles (a real mesh's kind of detail).
    pub(super) fn wavy_mesh() -> TriMesh {
        wavy_mesh_of(24)
    }

    pub(super) fn wavy_mesh_of(n: u32) -> TriMesh {
        let mut verts = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                let (x, y) = (i as f32 / n as f32 - 0.5, j as f32 / n as f32 - 0.5);
                verts.push(PV::new(x, y, 0.05 * (9.0 * x).sin() * (7.0 * y).cos()));
            }
        }
        let mut tris = Vec::new();
        let at = |i: u32, j: u32| i * (n + 1) + j;
        for i in 0..n {
            for j in 0..n {
                tris.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                tris.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        TriMesh::new(verts, tris).unwrap()
    }

    /// Franka's link hulls and a box at random poses near the mesh: every answer, and every
    /// contact, is parry's.
    #[test]
    fn convex_shapes_against_mesh_answer_as_parry() {
        let mesh = wavy_mesh();
        let mut shapes: Vec<parry3d::shape::SharedShape> =
            super::super::hull::tests::hulls().into_iter().map(parry3d::shape::SharedShape::new).collect();
        shapes.push(parry3d::shape::SharedShape::cuboid(0.04, 0.1, 0.02));
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let (mut hits, mut misses) = (0, 0);
        let id = Pose::IDENTITY;
        for i in 0..6000 {
            let shape = shapes[i % shapes.len()].as_ref();
            let mut r = || rng.random_range(-1.0..1.0f32);
            let pose = Pose::from_parts(
                PV::new(0.6 * r(), 0.6 * r(), 0.12 * r()),
                parry3d::math::Rotation::from_scaled_axis(PV::new(r(), r(), r()) * 3.0),
            );
            let parry = parry3d::query::intersection_test(&id, &mesh, &pose, shape).unwrap().intersecting;
            assert_eq!(intersects(&id, &mesh, &pose, shape), parry, "case {i}");
            let parry21 = parry3d::query::intersection_test(&pose, shape, &id, &mesh).unwrap().intersecting;
            assert_eq!(intersects(&pose, shape, &id, &mesh), parry21, "case {i}, the other way round");
            let reference = parry3d::query::contact(&id, &mesh, &pose, shape, 0.0).unwrap();
            assert_eq!(contact(&id, &mesh, &pose, shape), reference, "case {i}: contact, parry {parry}");
            if parry { hits += 1 } else { misses += 1 }
        }
        assert!(hits > 1000 && misses > 1000, "{hits} hits, {misses} misses");
    }

    /// Capsules at random poses, with radii around their distance to the mesh (inside and
    /// outside the band where parry decides, and at its edges): every answer is parry's.
    #[test]
    fn capsule_against_mesh_answers_as_parry() {
        let mesh = wavy_mesh();
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let (mut hits, mut misses, mut banded) = (0, 0, 0);
        for i in 0..4000 {
            let mut r = || rng.random_range(-1.0..1.0f32);
            let pose = Pose::from_parts(
                PV::new(0.6 * r(), 0.6 * r(), 0.15 * r()),
                parry3d::math::Rotation::from_scaled_axis(PV::new(r(), r(), r()) * 3.0),
            );
            let half = 0.2 * r().abs();
            let (sa, sb) = (PV::new(0.0, -half, 0.0), PV::new(0.0, half, 0.0));
            // Distance of the segment to the mesh, from the closed form over every triangle.
            let f = |v: PV| Point3::new(v.x as f64, v.y as f64, v.z as f64);
            let (a, b) = (f(pose.transform_point(sa)), f(pose.transform_point(sb)));
            let d = (0..mesh.num_triangles() as u32)
                .map(|k| {
                    let t = mesh.triangle(k);
                    segment_triangle_distance2(&a, &b, &[f(t.a), f(t.b), f(t.c)], f64::INFINITY).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            let offset = match i % 4 {
                0 => rng.random_range(-0.05..0.05),
                1 => rng.random_range(-3.0 * APART..3.0 * TOUCHING),
                // Just beyond either edge of the band, where the closed form answers.
                2 => {
                    if rng.random_bool(0.5) {
                        TOUCHING * 1.0001
                    } else {
                        -APART * 1.0001
                    }
                }
                _ => rng.random_range(-2e-5..2e-5),
            };
            let radius = (d + offset).max(1e-3);
            if radius - d <= TOUCHING && d - radius <= APART {
                banded += 1;
            }
            let capsule = Capsule::new(sa, sb, radius as f32);
            let id = Pose::IDENTITY;
            let parry = parry3d::query::intersection_test(&id, &mesh, &pose, &capsule).unwrap().intersecting;
            assert_eq!(intersects(&id, &mesh, &pose, &capsule), parry, "case {i}: distance {d}, radius {radius}");
            // The other way round parry works with the inverse pose, which may round differently.
            let parry21 = parry3d::query::intersection_test(&pose, &capsule, &id, &mesh).unwrap().intersecting;
            assert_eq!(intersects(&pose, &capsule, &id, &mesh), parry21, "case {i}, the other way round");
            if parry { hits += 1 } else { misses += 1 }
        }
        assert!(hits > 1000 && misses > 1000 && banded > 1000, "{hits} hits, {misses} misses, {banded} in the band");
    }
}

#[cfg(test)]
mod band {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Where parry's intersection test of a convex shape and a mesh answers other than the
    /// shapes' distance: capsules (distance by the closed form) and Franka's hulls (distance by
    /// parry's distance query) placed at gaps from 1 µm to 3 cm, apart and inside. Prints, per
    /// half decade of gap, how often parry calls an apart pair touching, and the widest such gap
    /// (`APART` must lie well beyond it), and the deepest pair it calls apart (`TOUCHING`).
    /// `cargo test --release --lib parry_band -- --ignored --nocapture` (about a minute);
    /// `MPAO_BAND_MESH=coarse|fine|nN` picks metre-sized triangles, 1 cm ones or an N × N grid
    /// (the default: 24, 4 cm), `MPAO_BAND_GAPS=lo:hi` the gaps' decades, `MPAO_BAND_N` the count.
    #[test]
    #[ignore]
    fn parry_band() {
        let coarse = std::env::var("MPAO_BAND_MESH").is_ok_and(|v| v == "coarse");
        let fine = std::env::var("MPAO_BAND_MESH").is_ok_and(|v| v == "fine");
        let mesh = if coarse {
            super::tests::coarse_mesh()
        } else if fine {
            super::tests::wavy_mesh_of(100)
        } else if let Some(n) =
            std::env::var("MPAO_BAND_MESH").ok().and_then(|v| v.strip_prefix("n").and_then(|n| n.parse().ok()))
        {
            super::tests::wavy_mesh_of(n)
        } else {
            super::tests::wavy_mesh()
        };
        let hulls = super::super::hull::tests::hulls();
        // Gaps drawn log-uniformly between 10^lo and 10^hi m (MPAO_BAND_GAPS=lo:hi).
        let (lo, hi) = std::env::var("MPAO_BAND_GAPS")
            .ok()
            .and_then(|v| v.split_once(':').and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?))))
            .unwrap_or((-6.0, -1.5));
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let id = Pose::IDENTITY;
        for kind in ["capsule", "hull"] {
            let (mut widest, mut deepest) = (0.0f64, 0.0f64);
            let mut bins = std::collections::BTreeMap::<i32, (u32, u32)>::new();
            for i in 0..std::env::var("MPAO_BAND_N").ok().and_then(|n| n.parse().ok()).unwrap_or(100_000) {
                let v: [f32; 7] = std::array::from_fn(|_| rng.random_range(-1.0..1.0f32));
                let at = if coarse {
                    PV::new(1.4 * v[0], 1.4 * v[1], 1.2 + 1.2 * v[2])
                } else {
                    PV::new(0.6 * v[0], 0.6 * v[1], 0.15 * v[2])
                };
                let pose =
                    Pose::from_parts(at, parry3d::math::Rotation::from_scaled_axis(PV::new(v[3], v[4], v[5]) * 3.0));
                let gap = 10f64.powf(rng.random_range(lo..hi)) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                // The shape moved along its closest direction to the mesh so that it lies `gap` away.
                let (shape, true_gap): (parry3d::shape::SharedShape, f64) = if kind == "capsule" {
                    let half = 0.2 * v[6].abs();
                    let (sa, sb) = (PV::new(0.0, -half, 0.0), PV::new(0.0, half, 0.0));
                    let (a, b) = (point(pose.transform_point(sa)), point(pose.transform_point(sb)));
                    let d = (0..mesh.num_triangles() as u32)
                        .map(|k| {
                            let t = mesh.triangle(k);
                            segment_triangle_distance2(&a, &b, &[point(t.a), point(t.b), point(t.c)], f64::INFINITY)
                                .sqrt()
                        })
                        .fold(f64::INFINITY, f64::min);
                    if d - gap < 1e-2 {
                        continue;
                    }
                    let c = Capsule::new(sa, sb, (d - gap) as f32);
                    (parry3d::shape::SharedShape::new(c), d - c.radius as f64)
                } else {
                    let h = hulls[i % hulls.len()].clone();
                    let d = parry3d::query::distance(&id, &mesh, &pose, &h).unwrap().distance as f64;
                    if d <= 0.0 {
                        continue;
                    }
                    // Shrunk or grown about its centre is not a hull of the same shape; moved
                    // towards the mesh instead: along the closest points' direction.
                    let cp = parry3d::query::closest_points(&id, &mesh, &pose, &h, 1.0).unwrap();
                    let parry3d::query::ClosestPoints::WithinMargin(p1, p2) = cp else { continue };
                    let dir = (p2 - p1).normalize_or_zero();
                    let moved = Pose::from_parts(pose.translation - dir * (d - gap) as f32, pose.rotation);
                    let d2 = parry3d::query::distance(&id, &mesh, &moved, &h).unwrap().distance as f64;
                    if gap > 0.0 && (d2 - gap).abs() > 0.2 * gap {
                        continue;
                    }
                    let g = if gap > 0.0 { d2 } else { gap };
                    let shape = parry3d::shape::SharedShape::new(h);
                    let parry =
                        parry3d::query::intersection_test(&id, &mesh, &moved, shape.as_ref()).unwrap().intersecting;
                    record(&mut bins, &mut widest, &mut deepest, g, parry);
                    continue;
                };
                let parry = parry3d::query::intersection_test(&id, &mesh, &pose, shape.as_ref()).unwrap().intersecting;
                record(&mut bins, &mut widest, &mut deepest, true_gap, parry);
            }
            for (k, (touching, all)) in &bins {
                eprintln!("{kind}: gap 10^{:.1} m: {touching} of {all} called touching", *k as f64 / 2.0);
            }
            eprintln!("{kind}: called touching at gaps up to {widest:e} m, apart at depths up to {deepest:e} m");
        }
    }

    fn record(
        bins: &mut std::collections::BTreeMap<i32, (u32, u32)>,
        widest: &mut f64,
        deepest: &mut f64,
        gap: f64,
        parry: bool,
    ) {
        if gap > 0.0 {
            let e = bins.entry((gap.log10() * 2.0).floor() as i32).or_insert((0, 0));
            e.1 += 1;
            if parry {
                e.0 += 1;
                *widest = widest.max(gap);
            }
        } else if !parry {
            *deepest = deepest.max(-gap);
        }
    }
}

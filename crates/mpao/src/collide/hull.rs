//! A convex hull as a parry shape whose support function is faster than parry's own and
//! returns the same point, bit for bit: parry's `ConvexPolyhedron` scans its vertices one by
//! one for the first greatest dot product, which is most of a hull's GJK and EPA time (a
//! Franka link hull has 100–150 vertices). Everything else is the wrapped polyhedron's.

use parry3d::bounding_volume::{Aabb, BoundingSphere};
use parry3d::mass_properties::MassProperties;
use parry3d::math::{Pose as PPose, Real, Vector as PV};
use parry3d::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use parry3d::shape::{ConvexPolyhedron, FeatureId, PolygonalFeatureMap, Shape, ShapeType, SupportMap, TypedShape};

/// Lanes of the vector scan.
const LANES: usize = 8;

/// A convex polyhedron with its vertices also stored coordinate by coordinate (padded to a
/// multiple of `LANES` with the first vertex, which can never be the first maximum there), and
/// its local bounds worked out once (parry recomputes them from the vertices at each call).
#[derive(Clone)]
pub struct Hull {
    poly: ConvexPolyhedron,
    xyz: [Vec<f32>; 3],
    /// The largest vertex coordinate's magnitude (NaN or infinite for such vertices).
    max_abs: f32,
    local_aabb: Aabb,
    local_sphere: BoundingSphere,
    /// A capsule holding every vertex (segment ends, radius; local frame).
    enclosing: ([f64; 3], [f64; 3], f64),
}

impl Hull {
    pub fn new(poly: ConvexPolyhedron) -> Self {
        let pts = poly.points();
        let padded = pts.len().div_ceil(LANES) * LANES;
        let coord = |k: usize| (0..padded).map(|i| pts.get(i).unwrap_or(&pts[0])[k]).collect();
        let xyz = [coord(0), coord(1), coord(2)];
        let max_abs = max_abs(pts);
        let (local_aabb, local_sphere) = (poly.local_aabb(), poly.local_bounding_sphere());
        let enclosing = enclosing_capsule(pts, &local_aabb);
        Hull { poly, xyz, max_abs, local_aabb, local_sphere, enclosing }
    }

    /// A capsule holding the hull (segment ends and radius, in its frame): around the longest
    /// axis of its bounding box, through the box's centre.
    pub fn enclosing_capsule(&self) -> ([f64; 3], [f64; 3], f64) {
        self.enclosing
    }

    /// The convex hull of `points` (None where parry cannot build one).
    pub fn from_points(points: &[PV]) -> Option<Self> {
        ConvexPolyhedron::from_convex_hull(points).map(Self::new)
    }

    pub fn polyhedron(&self) -> &ConvexPolyhedron {
        &self.poly
    }

    /// The index of the first vertex with the greatest `dot(dir)`, as parry's scan computes it
    /// (`utils::point_cloud_support_point_id`: each dot `x·dx + y·dy + z·dz` in f32, in that
    /// order; the first of equal maxima).
    pub fn support_index(&self, dir: PV) -> usize {
        #[cfg(target_arch = "x86_64")]
        if self.vector_scan(dir) {
            // SAFETY: `vector_scan` found AVX2 on this CPU.
            #[allow(unsafe_code)]
            return unsafe { self.support_index_avx(dir) };
        }
        parry3d::utils::point_cloud_support_point_id(dir, self.poly.points())
    }

    /// Whether `support_index` scans eight vertices at a time for `dir`: on a CPU with AVX2,
    /// where no dot can overflow (so none is NaN): every product below 1e37 in magnitude, a sum
    /// of three below f32's largest. NaN or infinite directions or vertices take parry's scan.
    fn vector_scan(&self, dir: PV) -> bool {
        dir.is_finite() && dir.abs().max_element() * self.max_abs < 1e37 && avx2()
    }

    /// `support_index` eight vertices at a time. Each lane keeps the first of its greatest dots
    /// (a later one must be strictly greater), and the lanes are merged by value, then by the
    /// lowest index: that is the first greatest over all vertices. The dots are the same IEEE
    /// products and sums in the same order as the scalar scan's (no fused multiply-add), so the
    /// same values; `support_index` calls it only where none can be NaN. A lane's greatest
    /// value is kept with `max` (off the index's dependency chain): equal values may differ
    /// only in the sign of zero, which no comparison sees.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn support_index_avx(&self, dir: PV) -> usize {
        use std::arch::x86_64::*;
        let [xs, ys, zs] = &self.xyz;
        let (dx, dy, dz) = (_mm256_set1_ps(dir.x), _mm256_set1_ps(dir.y), _mm256_set1_ps(dir.z));
        let dots = |i: usize| {
            // SAFETY: i + LANES ≤ the padded length (a multiple of LANES).
            #[allow(unsafe_code)]
            let (x, y, z) = unsafe {
                (
                    _mm256_loadu_ps(xs.as_ptr().add(i)),
                    _mm256_loadu_ps(ys.as_ptr().add(i)),
                    _mm256_loadu_ps(zs.as_ptr().add(i)),
                )
            };
            _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(x, dx), _mm256_mul_ps(y, dy)), _mm256_mul_ps(z, dz))
        };
        let mut best = dots(0);
        let mut index = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let (mut at, step) = (index, _mm256_set1_epi32(LANES as i32));
        let mut i = LANES;
        while i < xs.len() {
            let d = dots(i);
            at = _mm256_add_epi32(at, step);
            let gt = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(d, best));
            best = _mm256_max_ps(best, d);
            index = _mm256_blendv_epi8(index, at, gt);
            i += LANES;
        }
        // The greatest value in every lane (swapping halves, pairs, neighbours), then the
        // lowest index among the lanes that hold it.
        let mut top = _mm256_max_ps(best, _mm256_permute2f128_ps::<1>(best, best));
        top = _mm256_max_ps(top, _mm256_permute_ps::<0b01_00_11_10>(top));
        top = _mm256_max_ps(top, _mm256_permute_ps::<0b10_11_00_01>(top));
        let held = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_EQ_OQ>(best, top));
        let mut low = _mm256_blendv_epi8(_mm256_set1_epi32(i32::MAX), index, held);
        low = _mm256_min_epi32(low, _mm256_permute2x128_si256::<1>(low, low));
        low = _mm256_min_epi32(low, _mm256_shuffle_epi32::<0b01_00_11_10>(low));
        low = _mm256_min_epi32(low, _mm256_shuffle_epi32::<0b10_11_00_01>(low));
        _mm256_cvtsi256_si32(low) as usize
    }
}

/// The capsule of `Hull::enclosing_capsule`: the radius is the vertices' greatest distance to
/// the axis; the segment is the shortest along it that comes within the radius of each vertex
/// (a vertex at axial position t and distance ρ is within reach of [t - w, t + w], w = √(R² − ρ²)).
fn enclosing_capsule(pts: &[PV], aabb: &Aabb) -> ([f64; 3], [f64; 3], f64) {
    let v = |p: PV| nalgebra::Vector3::new(p.x as f64, p.y as f64, p.z as f64);
    let (lo, hi) = (v(aabb.mins), v(aabb.maxs));
    let (c, ext) = ((lo + hi) / 2.0, hi - lo);
    let k = ext.imax();
    let axis_t = |p: PV| v(p)[k] - c[k];
    let rho = |p: PV| {
        let mut d = v(p) - c;
        d[k] = 0.0;
        d.norm()
    };
    // Above f32 rounding of the vertices (the walk that uses it keeps a far larger margin).
    let r = pts.iter().map(|&p| rho(p)).fold(0.0, f64::max) * (1.0 + 1e-6) + 1e-7;
    let w = |p: PV| (r * r - rho(p).powi(2)).max(0.0).sqrt();
    let s1 = pts.iter().map(|&p| axis_t(p) - w(p)).fold(f64::NEG_INFINITY, f64::max);
    let s0 = pts.iter().map(|&p| axis_t(p) + w(p)).fold(f64::INFINITY, f64::min);
    let (s0, s1) = if s0 > s1 { ((s0 + s1) / 2.0, (s0 + s1) / 2.0) } else { (s0, s1) };
    let end = |s: f64| {
        let mut e = c;
        e[k] += s;
        [e.x, e.y, e.z]
    };
    (end(s0), end(s1), r)
}

/// The largest coordinate magnitude of `pts`, NaN where any coordinate is NaN (`f32::max`
/// and glam's `max_element` both pass over a NaN, so it is carried by hand).
fn max_abs(pts: &[PV]) -> f32 {
    pts.iter()
        .flat_map(|p| p.to_array())
        .fold(0.0f32, |m, c| if m.is_nan() || c.is_nan() { f32::NAN } else { m.max(c.abs()) })
}

/// Whether the vector scan may run here (its target feature; std caches the detection).
fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

impl SupportMap for Hull {
    #[inline]
    fn local_support_point(&self, dir: PV) -> PV {
        self.poly.points()[self.support_index(dir)]
    }
}

impl PointQuery for Hull {
    fn project_local_point(&self, pt: PV, solid: bool) -> PointProjection {
        self.poly.project_local_point(pt, solid)
    }

    fn project_local_point_and_get_feature(&self, pt: PV) -> (PointProjection, FeatureId) {
        self.poly.project_local_point_and_get_feature(pt)
    }
}

impl RayCast for Hull {
    fn cast_local_ray_and_get_normal(&self, ray: &Ray, max: Real, solid: bool) -> Option<RayIntersection> {
        self.poly.cast_local_ray_and_get_normal(ray, max, solid)
    }
}

impl Shape for Hull {
    fn compute_local_aabb(&self) -> Aabb {
        self.local_aabb
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        self.local_sphere
    }

    fn compute_aabb(&self, position: &PPose) -> Aabb {
        self.poly.aabb(position)
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(self.clone())
    }

    fn scale_dyn(&self, scale: PV, _num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        Some(Box::new(Hull::new(self.poly.clone().scaled(scale)?)))
    }

    fn mass_properties(&self, density: Real) -> MassProperties {
        self.poly.mass_properties(density)
    }

    fn is_convex(&self) -> bool {
        true
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }

    fn ccd_thickness(&self) -> Real {
        self.poly.ccd_thickness()
    }

    fn ccd_angular_thickness(&self) -> Real {
        self.poly.ccd_angular_thickness()
    }

    fn as_support_map(&self) -> Option<&dyn SupportMap> {
        Some(self as &dyn SupportMap)
    }

    fn as_polygonal_feature_map(&self) -> Option<(&dyn PolygonalFeatureMap, Real)> {
        self.poly.as_polygonal_feature_map()
    }

    fn feature_normal_at_point(
        &self,
        subshape: parry3d::shape::SubShapeId,
        feature: FeatureId,
        point: PV,
    ) -> Option<PV> {
        self.poly.feature_normal_at_point(subshape, feature, point)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Every vertex of Franka's hulls lies inside the hull's enclosing capsule, and the capsule
    /// is tighter than the bounding sphere.
    #[test]
    fn enclosing_capsule_holds_the_hull() {
        for h in hulls() {
            let (a, b, r) = h.enclosing_capsule();
            let p = |x: [f64; 3]| nalgebra::Point3::new(x[0], x[1], x[2]);
            for v in h.polyhedron().points() {
                let v = nalgebra::Point3::new(v.x as f64, v.y as f64, v.z as f64);
                let q = crate::geometry::segment_point_closest(&p(a), &p(b), &v);
                assert!((q - v).norm() <= r + 1e-12, "vertex {v} outside: {} > {r}", (q - v).norm());
            }
            assert!(r < h.compute_local_bounding_sphere().radius as f64);
        }
    }

    pub(crate) fn hulls() -> Vec<Hull> {
        crate::robot::panda::COLLISION_MESHES
            .iter()
            .map(|(_, file, bytes)| {
                let path = std::path::PathBuf::from(file);
                let (mesh, _) = crate::io::mesh::load_mesh_bytes(bytes, &path, "stl").unwrap();
                let pts: Vec<PV> = mesh.positions.iter().map(|v| PV::new(v[0], v[1], v[2])).collect();
                Hull::from_points(&pts).unwrap()
            })
            .collect()
    }

    /// The vector scan picks parry's vertex: random directions of every scale, axis and
    /// diagonal directions (where vertices tie), directions along the vertices themselves and
    /// their differences (ties between pairs), signed zeros, and non-finite directions.
    #[test]
    fn support_is_parrys_vertex() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut dirs = Vec::new();
        for _ in 0..200_000 {
            let s = 10f32.powi(rng.random_range(-46..30));
            dirs.push(
                PV::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * s,
            );
        }
        for a in [-1.0f32, -0.0, 0.0, 1.0, 0.5] {
            for b in [-1.0f32, -0.0, 0.0, 1.0] {
                for c in [-1.0f32, -0.0, 0.0, 1.0, 3.0] {
                    dirs.push(PV::new(a, b, c));
                }
            }
        }
        for d in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, f32::MIN_POSITIVE, 1e-45] {
            dirs.extend([PV::new(d, 0.0, 0.0), PV::new(1.0, d, 0.0), PV::new(0.0, 1.0, d), PV::splat(d)]);
        }
        // Products that overflow: dots of +inf and -inf terms are NaN.
        for d in [1e38f32, 3e38, 1e37, 9e36] {
            dirs.extend([PV::new(d, -d, 0.0), PV::new(d, d, -d), PV::new(-d, 1.0, d)]);
        }
        // A hull of huge coordinates, where directions of 1e9–1e10 give overflowing products
        // (dots of +inf and -inf terms: NaN).
        let mut all = hulls();
        all.push(Hull::new(all[5].polyhedron().clone().scaled(PV::splat(1e30)).unwrap()));
        for d in [1e9f32, 1e10, 3e10] {
            dirs.extend([PV::new(d, -d, 0.0), PV::new(d, d, -d), PV::new(-d, 1.0, d)]);
        }
        let (mut ties, mut vector) = (0, 0);
        for h in all {
            let pts = h.polyhedron().points();
            let mut own = dirs.clone();
            for (i, p) in pts.iter().enumerate() {
                own.push(*p);
                own.push(*p - pts[(i * 7 + 3) % pts.len()]);
                let e = pts[(i + 1) % pts.len()] - *p;
                own.push(e.cross(PV::Z));
                own.push(e.cross(PV::X));
            }
            for d in own {
                let want = parry3d::utils::point_cloud_support_point_id(d, pts);
                assert_eq!(h.support_index(d), want, "direction {d:?}");
                vector += h.vector_scan(d) as usize;
                let top = pts[want].dot(d);
                ties += (pts.iter().filter(|p| p.dot(d) == top).count() > 1) as usize;
            }
        }
        // Ties decided by the lowest index really occur among these directions (dots that
        // round alike, or underflow to zero).
        assert!(ties > 1000, "{ties} directions with tied vertices");
        // Where the CPU has AVX2 nearly all of them went through the vector scan.
        if avx2() {
            assert!(vector > 1_700_000, "{vector} directions scanned eight vertices at a time");
        }
    }

    /// A NaN coordinate anywhere (beside finite ones, before finite vertices) makes the bound
    /// NaN, and infinities make it infinite: `vector_scan`'s product then fails its test.
    #[test]
    fn max_abs_carries_nan_and_infinity() {
        let v = |x, y, z| PV::new(x, y, z);
        assert_eq!(max_abs(&[v(1.0, -3.0, 2.0), v(0.5, 0.0, -2.5)]), 3.0);
        assert!(max_abs(&[v(1.0, f32::NAN, 2.0), v(4.0, 5.0, 6.0)]).is_nan());
        assert!(max_abs(&[v(4.0, 5.0, 6.0), v(f32::NAN, 1.0, 1.0)]).is_nan());
        assert_eq!(max_abs(&[v(1.0, f32::NEG_INFINITY, 2.0), v(4.0, 5.0, 6.0)]), f32::INFINITY);
    }

    /// The wrapper answers parry's queries as the polyhedron does, bit for bit.
    #[test]
    fn queries_are_the_polyhedrons() {
        use parry3d::query;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let hulls = hulls();
        let mut touching = 0;
        for (n, h) in hulls.iter().enumerate() {
            // (the other shape as queried, the same as the reference queries it)
            let g = &hulls[(n + 1) % hulls.len()];
            let others: Vec<(Box<dyn Shape>, Box<dyn Shape>)> = vec![
                (
                    Box::new(parry3d::shape::Cuboid::new(PV::splat(0.01))),
                    Box::new(parry3d::shape::Cuboid::new(PV::splat(0.01))),
                ),
                (
                    Box::new(parry3d::shape::Capsule::new(PV::new(0.0, 0.0, -0.1), PV::new(0.0, 0.05, 0.1), 0.05)),
                    Box::new(parry3d::shape::Capsule::new(PV::new(0.0, 0.0, -0.1), PV::new(0.0, 0.05, 0.1), 0.05)),
                ),
                (Box::new(parry3d::shape::Ball::new(0.04)), Box::new(parry3d::shape::Ball::new(0.04))),
                (Box::new(g.clone()), Box::new(g.polyhedron().clone())),
            ];
            for (other, reference) in &others {
                for _ in 0..1500 {
                    let mut v = || {
                        PV::new(rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2))
                    };
                    let (t, axis) = (v(), v());
                    let rot = parry3d::math::Rotation::from_scaled_axis(axis * 10.0);
                    let (p1, p2) = (PPose::from_parts(v(), rot), PPose::from_translation(t));
                    let (o, r, poly) = (other.as_ref(), reference.as_ref(), h.polyhedron());
                    let hit = |p1: &PPose, a: &dyn Shape, p2: &PPose, b: &dyn Shape| {
                        query::intersection_test(p1, a, p2, b).unwrap().intersecting
                    };
                    let a = hit(&p1, h, &p2, o);
                    assert_eq!(a, hit(&p1, poly, &p2, r));
                    assert_eq!(hit(&p2, o, &p1, h), hit(&p2, r, &p1, poly));
                    touching += a as usize;
                    let c = query::contact(&p1, h, &p2, o, 0.0).unwrap();
                    assert_eq!(format!("{c:?}"), format!("{:?}", query::contact(&p1, poly, &p2, r, 0.0).unwrap()));
                    let c = query::contact(&p2, o, &p1, h, 0.0).unwrap();
                    assert_eq!(format!("{c:?}"), format!("{:?}", query::contact(&p2, r, &p1, poly, 0.0).unwrap()));
                    let cp = query::closest_points(&p1, h, &p2, o, 1e3).unwrap();
                    assert_eq!(
                        format!("{cp:?}"),
                        format!("{:?}", query::closest_points(&p1, poly, &p2, r, 1e3).unwrap())
                    );
                    let d = query::distance(&p1, h, &p2, o).unwrap();
                    assert_eq!(format!("{d:?}"), format!("{:?}", query::distance(&p1, poly, &p2, r).unwrap()));
                    assert_eq!(format!("{:?}", h.compute_aabb(&p1)), format!("{:?}", poly.compute_aabb(&p1)));
                    assert_eq!(
                        format!("{:?}", h.compute_bounding_sphere(&p1)),
                        format!("{:?}", poly.compute_bounding_sphere(&p1))
                    );
                }
            }
        }
        assert!(touching > 1000, "{touching} touching placements");
    }
}

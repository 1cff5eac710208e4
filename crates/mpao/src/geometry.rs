//! Plain geometry data shared by the robot, scenes and recordings: triangle meshes and the
//! primitive shapes of collision models. No file formats here (see `io::mesh`).

use crate::math::Pose;
use nalgebra::{Point3, Vector3};
use std::sync::Arc;

/// An indexed triangle mesh. f32 positions: scans reach millions of triangles, and
/// millimetre-level precision over a room is far below f32's resolution limit.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub positions: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Per-vertex colours (sRGB, 0..255), same length as `positions`, when the source has them.
    pub vertex_colors: Option<Vec<[u8; 3]>>,
}

impl TriMesh {
    pub fn num_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// Axis-aligned bounds (min, max); None for an empty mesh.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let first = *self.positions.first()?;
        let (mut lo, mut hi) = (first, first);
        for p in &self.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Some((lo, hi))
    }

    /// Appends `other`'s triangles (its vertices after this mesh's). Colours are kept where
    /// either mesh has them (grey for the other's vertices).
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        if self.vertex_colors.is_some() || other.vertex_colors.is_some() {
            const GREY: [u8; 3] = [180, 180, 180];
            let mut c = self.vertex_colors.take().unwrap_or_else(|| vec![GREY; self.positions.len()]);
            c.extend(other.vertex_colors.clone().unwrap_or_else(|| vec![GREY; other.positions.len()]));
            self.vertex_colors = Some(c);
        }
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }

    /// The mesh moved by `pose` (positions in the pose's parent frame).
    pub fn transformed(mut self, pose: &Pose) -> Self {
        for p in &mut self.positions {
            let q = pose * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            *p = [q.x as f32, q.y as f32, q.z as f32];
        }
        self
    }

    /// The mesh moved, turned and uniformly scaled by `t` (a real object placed in a room).
    pub fn similar(mut self, t: &nalgebra::Similarity3<f64>) -> Self {
        for p in &mut self.positions {
            let q = t * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            *p = [q.x as f32, q.y as f32, q.z as f32];
        }
        self
    }

    /// Scales every vertex component-wise (URDF `<mesh scale>`).
    pub fn scaled(mut self, s: [f64; 3]) -> Self {
        for p in &mut self.positions {
            for k in 0..3 {
                p[k] = (p[k] as f64 * s[k]) as f32;
            }
        }
        self
    }
}

/// The 12 outward triangles of a box whose 8 corners are numbered by bits: bit 0 set = +x, bit
/// 1 = +y, bit 2 = +z.
pub const BOX_TRIANGLES: [[u32; 3]; 12] = [
    [0, 2, 3],
    [0, 3, 1],
    [4, 5, 7],
    [4, 7, 6],
    [0, 1, 5],
    [0, 5, 4],
    [2, 6, 7],
    [2, 7, 3],
    [1, 3, 7],
    [1, 7, 5],
    [0, 4, 6],
    [0, 6, 2],
];

/// A collision or visual shape in its own local frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Sphere {
        radius: f64,
    },
    /// Segment from `a` to `b` swept by a sphere of `radius` (a URDF `<capsule>` is along z,
    /// centred, `length` between the sphere centres).
    Capsule {
        a: Point3<f64>,
        b: Point3<f64>,
        radius: f64,
    },
    /// Box with half extents along x, y, z, centred.
    Cuboid {
        half_extents: Vector3<f64>,
    },
    /// Cylinder along z, centred.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    Mesh {
        mesh: Arc<TriMesh>,
        source: String,
    },
}

impl Shape {
    /// The shape as triangles in its own frame (curved surfaces in 24 segments): what a scene
    /// mesh is built from. A mesh is itself.
    pub fn triangles(&self) -> TriMesh {
        const SEG: usize = 24;
        let ring = |r: f64, z: f64| -> Vec<[f32; 3]> {
            (0..SEG)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / SEG as f64;
                    [(r * a.cos()) as f32, (r * a.sin()) as f32, z as f32]
                })
                .collect()
        };
        // Rings of (radius, z) from bottom to top, closed by a point below and above.
        let lathe = |rings: &[(f64, f64)], bottom: f64, top: f64| -> TriMesh {
            let mut m = TriMesh::default();
            m.positions.push([0.0, 0.0, bottom as f32]);
            for &(r, z) in rings {
                m.positions.extend(ring(r, z));
            }
            m.positions.push([0.0, 0.0, top as f32]);
            let at = |ri: usize, k: usize| (1 + ri * SEG + k % SEG) as u32;
            let last = m.positions.len() as u32 - 1;
            for k in 0..SEG {
                m.triangles.push([0, at(0, k + 1), at(0, k)]);
                for ri in 0..rings.len() - 1 {
                    m.triangles.push([at(ri, k), at(ri, k + 1), at(ri + 1, k + 1)]);
                    m.triangles.push([at(ri, k), at(ri + 1, k + 1), at(ri + 1, k)]);
                }
                let top_ring = rings.len() - 1;
                m.triangles.push([at(top_ring, k), at(top_ring, k + 1), last]);
            }
            m
        };
        let sphere_rings = |r: f64, z0: f64, z1: f64| -> Vec<(f64, f64)> {
            // Lower cap around z0, upper cap around z1 (a sphere when z0 = z1).
            let n = 6;
            let mut v = Vec::new();
            for i in 1..n {
                let a = std::f64::consts::FRAC_PI_2 * (i as f64 / n as f64);
                v.push((r * a.sin(), z0 - r * a.cos()));
            }
            v.push((r, z0));
            v.push((r, z1));
            for i in (1..n).rev() {
                let a = std::f64::consts::FRAC_PI_2 * (i as f64 / n as f64);
                v.push((r * a.sin(), z1 + r * a.cos()));
            }
            v
        };
        match self {
            Shape::Mesh { mesh, .. } => (**mesh).clone(),
            Shape::Cuboid { half_extents: h } => {
                let mut m = TriMesh::default();
                for i in 0..8 {
                    let s = |b: usize, v: f64| if i >> b & 1 == 1 { v } else { -v };
                    m.positions.push([s(0, h.x) as f32, s(1, h.y) as f32, s(2, h.z) as f32]);
                }
                m.triangles = BOX_TRIANGLES.to_vec();
                m
            }
            Shape::Cylinder { radius, half_length } => {
                lathe(&[(*radius, -half_length), (*radius, *half_length)], -half_length, *half_length)
            }
            Shape::Sphere { radius } => lathe(&sphere_rings(*radius, 0.0, 0.0), -radius, *radius),
            Shape::Capsule { a, b, radius } => {
                // Along z from 0 to |b − a|, then turned onto a → b.
                let d = b - a;
                let len = d.norm();
                let m = lathe(&sphere_rings(*radius, 0.0, len), -radius, len + radius);
                let rot = nalgebra::UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
                    nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                });
                let rot = if len < 1e-12 { nalgebra::UnitQuaternion::identity() } else { rot };
                m.transformed(&Pose::from_parts(nalgebra::Translation3::from(a.coords), rot))
            }
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Capsule { .. } => "capsule",
            Shape::Cuboid { .. } => "box",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Mesh { .. } => "mesh",
        }
    }
}

/// A shape placed in a link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedShape {
    pub origin: Pose,
    pub shape: Shape,
    /// RGBA colour from the URDF material, when given (visuals only).
    pub rgba: Option<[f32; 4]>,
    /// The element's `name` in the URDF, when given (PartNet-Mobility names its visuals by
    /// part: `handle-15`).
    pub name: Option<String>,
}

/// The point of segment [a0, a1] closest to `p`: `segment_closest(a0, a1, p, p).0`, bit for
/// bit (its branch for a second segment of length zero), without the second segment's terms.
#[inline]
pub fn segment_point_closest(a0: &Point3<f64>, a1: &Point3<f64>, p: &Point3<f64>) -> Point3<f64> {
    let d1 = a1 - a0;
    let a = d1.norm_squared();
    let s = if a <= 1e-12 { 0.0 } else { (-d1.dot(&(a0 - p)) / a).clamp(0.0, 1.0) };
    a0 + d1 * s
}

/// Closest points of segments [a0, a1] and [b0, b1] (Ericson, Real-Time Collision Detection 5.1.9).
pub fn segment_closest(
    a0: &Point3<f64>,
    a1: &Point3<f64>,
    b0: &Point3<f64>,
    b1: &Point3<f64>,
) -> (Point3<f64>, Point3<f64>) {
    let (d1, d2, r) = (a1 - a0, b1 - b0, a0 - b0);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let eps = 1e-12;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > eps { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    (a0 + d1 * s, b0 + d2 * t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The point-segment form is `segment_closest`'s answer with a point for the second
    /// segment, bit for bit: random segments and points, degenerate and short segments, points
    /// beyond either end, signed zeros.
    #[test]
    fn segment_point_closest_is_segment_closests_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let mut cases = vec![
            (Point3::origin(), Point3::origin(), Point3::new(-0.0, 0.0, -0.0)),
            (Point3::new(-0.0, -0.0, -0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(-3.0, -0.0, 0.0)),
            (Point3::new(-0.0, 1.0, -0.0), Point3::new(-0.0, 1.0, 5e-7), Point3::new(-0.0, 2.0, 0.0)),
        ];
        for _ in 0..200_000 {
            let scale = 10f64.powi(rng.random_range(-7..2));
            let mut p =
                || Point3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let (a, d, q) = (p(), p(), p());
            cases.push((a, a + d.coords * scale, q));
        }
        for (a, b, q) in cases {
            let want = segment_closest(&a, &b, &q, &q).0;
            let got = segment_point_closest(&a, &b, &q);
            assert_eq!(got.coords.map(f64::to_bits), want.coords.map(f64::to_bits), "{a} {b} {q}");
        }
    }
}

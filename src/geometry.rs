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

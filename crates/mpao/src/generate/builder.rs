//! A small mesh builder for procedural scenes: coloured boxes and cylinders.

use crate::geometry::TriMesh;
use nalgebra::{Point3, Vector3};

#[derive(Default)]
pub struct MeshBuilder {
    pub mesh: TriMesh,
    colors: Vec<[u8; 3]>,
}

impl MeshBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    /// Axis-aligned box from `lo` to `hi`.
    pub fn cuboid(&mut self, lo: [f64; 3], hi: [f64; 3], rgb: [u8; 3]) {
        let c = [
            [lo[0], lo[1], lo[2]],
            [hi[0], lo[1], lo[2]],
            [hi[0], hi[1], lo[2]],
            [lo[0], hi[1], lo[2]],
            [lo[0], lo[1], hi[2]],
            [hi[0], lo[1], hi[2]],
            [hi[0], hi[1], hi[2]],
            [lo[0], hi[1], hi[2]],
        ];
        let base = self.mesh.positions.len() as u32;
        for p in c {
            self.mesh.positions.push(p.map(|x| x as f32));
            self.colors.push(rgb);
        }
        // Outward-facing (counter-clockwise seen from outside).
        const F: [[u32; 3]; 12] = [
            [0, 2, 1],
            [0, 3, 2], // bottom
            [4, 5, 6],
            [4, 6, 7], // top
            [0, 1, 5],
            [0, 5, 4], // front (-y)
            [2, 3, 7],
            [2, 7, 6], // back (+y)
            [1, 2, 6],
            [1, 6, 5], // right (+x)
            [3, 0, 4],
            [3, 4, 7], // left (-x)
        ];
        for t in F {
            self.mesh.triangles.push([base + t[0], base + t[1], base + t[2]]);
        }
    }

    /// A box given by its centre, half extents along the unit axes `ax`, `ay`, `az`.
    pub fn oriented_box(&mut self, center: Point3<f64>, axes: [Vector3<f64>; 3], half: [f64; 3], rgb: [u8; 3]) {
        let base = self.mesh.positions.len() as u32;
        for k in 0..8 {
            let sx = if k & 1 == 0 { -1.0 } else { 1.0 };
            let sy = if k & 2 == 0 { -1.0 } else { 1.0 };
            let sz = if k & 4 == 0 { -1.0 } else { 1.0 };
            let p = center + axes[0] * (sx * half[0]) + axes[1] * (sy * half[1]) + axes[2] * (sz * half[2]);
            self.mesh.positions.push([p.x as f32, p.y as f32, p.z as f32]);
            self.colors.push(rgb);
        }
        for t in crate::geometry::BOX_TRIANGLES {
            self.mesh.triangles.push([base + t[0], base + t[1], base + t[2]]);
        }
    }

    /// Vertical cylinder (z axis) with `n` sides.
    pub fn cylinder(&mut self, center_xy: [f64; 2], z0: f64, z1: f64, r: f64, n: usize, rgb: [u8; 3]) {
        let base = self.mesh.positions.len() as u32;
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            let (x, y) = (center_xy[0] + r * a.cos(), center_xy[1] + r * a.sin());
            self.mesh.positions.push([x as f32, y as f32, z0 as f32]);
            self.mesh.positions.push([x as f32, y as f32, z1 as f32]);
            self.colors.push(rgb);
            self.colors.push(rgb);
        }
        let c0 = self.mesh.positions.len() as u32;
        self.mesh.positions.push([center_xy[0] as f32, center_xy[1] as f32, z0 as f32]);
        self.mesh.positions.push([center_xy[0] as f32, center_xy[1] as f32, z1 as f32]);
        self.colors.push(rgb);
        self.colors.push(rgb);
        let n = n as u32;
        for k in 0..n {
            let (a0, a1) = (base + 2 * k, base + 2 * ((k + 1) % n));
            self.mesh.triangles.push([a0, a1, a1 + 1]);
            self.mesh.triangles.push([a0, a1 + 1, a0 + 1]);
            self.mesh.triangles.push([c0, a1, a0]);
            self.mesh.triangles.push([c0 + 1, a0 + 1, a1 + 1]);
        }
    }

    pub fn finish(mut self) -> TriMesh {
        self.mesh.vertex_colors = Some(self.colors);
        self.mesh
    }
}

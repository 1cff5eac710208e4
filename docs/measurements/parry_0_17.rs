use nalgebra::{Isometry3, Point3};
use parry3d::shape::{Capsule, TriMesh};
use std::time::Instant;
fn main() {
    let n = 1000usize;
    let mut v = Vec::with_capacity((n + 1) * (n + 1));
    for i in 0..=n { for j in 0..=n {
        let (x, y) = (i as f32 * 0.02, j as f32 * 0.02);
        v.push(Point3::new(x, y, 0.1 * (x * 3.0).sin() * (y * 2.0).cos()));
    }}
    let mut idx = Vec::with_capacity(2 * n * n);
    for i in 0..n { for j in 0..n {
        let a = (i * (n + 1) + j) as u32; let b = a + 1; let c = a + (n + 1) as u32; let d = c + 1;
        idx.push([a, b, d]); idx.push([a, d, c]);
    }}
    let t = Instant::now();
    let mesh = TriMesh::new(v, idx);
    println!("parry3d 0.17: build 2M-triangle TriMesh+BVH: {:.3} s", t.elapsed().as_secs_f64());
    let cap = Capsule::new(Point3::new(0.0, 0.0, -0.1), Point3::new(0.0, 0.0, 0.1), 0.06);
    let id = Isometry3::identity();
    let mut hits = 0; let m = 200_000;
    let t = Instant::now();
    for k in 0..m {
        let x = 1.0 + (k % 997) as f32 * 0.018; let y = 1.0 + (k % 991) as f32 * 0.018;
        let z = 0.1 * (x * 3.0).sin() * (y * 2.0).cos() + if k % 2 == 0 { 0.05 } else { 0.3 };
        let p = Isometry3::translation(x, y, z);
        if parry3d::query::intersection_test(&id, &mesh, &p, &cap).unwrap() { hits += 1; }
    }
    println!("parry3d 0.17: capsule vs mesh intersection: {:.3} us/query ({hits} hits)", t.elapsed().as_secs_f64() * 1e6 / m as f64);
}

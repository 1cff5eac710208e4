//! What several benchmarks share (each uses some of it).
#![allow(dead_code)]

use mpao::geometry::TriMesh;

/// Adds a floor of `n` × `n` quads (2 n² triangles) just under the mesh's bounding box: the way
/// the benchmarks make a scene of about a million triangles from an embedded kitchen.
pub fn add_tessellated_floor(mesh: &mut TriMesh, n: u32) {
    let (lo, hi) = mesh.bounds().unwrap();
    let base = mesh.positions.len() as u32;
    for i in 0..=n {
        for j in 0..=n {
            let x = lo[0] + (hi[0] - lo[0]) * i as f32 / n as f32;
            let y = lo[1] + (hi[1] - lo[1]) * j as f32 / n as f32;
            mesh.positions.push([x, y, -0.001]);
            if let Some(c) = mesh.vertex_colors.as_mut() {
                c.push([140, 115, 90]);
            }
        }
    }
    for i in 0..n {
        for j in 0..n {
            let a = base + i * (n + 1) + j;
            mesh.triangles.push([a, a + n + 2, a + 1]);
            mesh.triangles.push([a, a + n + 1, a + n + 2]);
        }
    }
}

/// The peak resident memory (MiB, `VmHWM`) in a `/proc/PID/status` file; 0 when unreadable.
pub fn peak_rss_mib(status_file: &str) -> f64 {
    let s = std::fs::read_to_string(status_file).unwrap_or_default();
    let kib = s.lines().find(|l| l.starts_with("VmHWM")).and_then(|l| l.split_whitespace().nth(1));
    kib.and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0) / 1024.0
}

/// The library's median (`mpao::math::median`, the one every figure uses); a bench times at
/// least one run.
pub fn median(v: &[f64]) -> f64 {
    mpao::math::median(v).expect("a bench times at least one run")
}

//! Large scenes: loading a 2M-triangle OBJ and building its collision BVH (target: seconds, not
//! minutes). The OBJ is written once into the target directory. Peak memory is printed.

use criterion::{Criterion, criterion_group, criterion_main};
use mpao::io::scene_mesh::{Up, load_scene_mesh};
use mpao::scene::Scene;
use std::path::PathBuf;
use std::time::Duration;

mod common;

/// A wavy 20 m × 20 m surface of 1000 × 1000 quads = 2,000,000 triangles, as OBJ text.
fn big_obj() -> PathBuf {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("target/bench-data/wavy_2m.obj");
    if p.is_file() {
        return p;
    }
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    let n = 1000;
    let mut s = String::with_capacity(100 << 20);
    for i in 0..=n {
        for j in 0..=n {
            let (x, y) = (i as f64 * 0.02, j as f64 * 0.02);
            s.push_str(&format!("v {x:.3} {y:.3} {:.4}\n", 0.1 * (3.0 * x).sin() * (2.0 * y).cos()));
        }
    }
    for i in 0..n {
        for j in 0..n {
            let a = i * (n + 1) + j + 1;
            let (b, c, d) = (a + 1, a + n + 1, a + n + 2);
            s.push_str(&format!("f {a} {b} {d}\nf {a} {d} {c}\n"));
        }
    }
    std::fs::write(&p, s).unwrap();
    p
}

fn benches(c: &mut Criterion) {
    let path = big_obj();
    let mut g = c.benchmark_group("scene_2m_triangles");
    g.sample_size(10).measurement_time(Duration::from_secs(30));
    g.bench_function("load_obj", |b| b.iter(|| load_scene_mesh(&path, Up::Z).unwrap()));
    let (mesh, _) = load_scene_mesh(&path, Up::Z).unwrap();
    assert_eq!(mesh.num_triangles(), 2_000_000);
    g.bench_function("build_bvh", |b| {
        b.iter(|| {
            let scene = Scene::new(mesh.clone()).unwrap();
            scene.collision(); // built on first use
            scene
        })
    });
    g.finish();
    println!("peak resident memory of the benchmark process: {:.0} MiB", common::peak_rss_mib("/proc/self/status"));
}

criterion_group!(scene, benches);
criterion_main!(scene);

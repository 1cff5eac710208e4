//! `mpao inspect` on a 1M-triangle scene (target ≤ 5 s on the 2-core machine) and the size of
//! the recording. The scene is the first embedded kitchen with a finely tessellated floor
//! (1M triangles in all), written once into the target directory. Also `mpao overview` of the
//! embedded dataset with the labels of all its objects (target ≤ 10 s) and its size. Runs the
//! real binary.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

mod common;

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench"); // `cargo bench` passes --bench; `cargo test` runs it small
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let data = root.join("target/bench-data");
    std::fs::create_dir_all(&data).unwrap();
    // The small run's scene has its own name, so `cargo bench` never reuses it.
    let name = if quick { "kitchen_small" } else { "kitchen_1m" };
    let obj_path = data.join(format!("{name}.obj"));
    let (m, ds) = mpao::io::dataset::load_manifest(&root.join("assets/dataset")).unwrap();
    let s = &m.scenes[0];
    let object = ds.join(s.objects.iter().find(|o| o.contains("wall_cabinet")).unwrap_or(&s.objects[0]));
    if !obj_path.is_file() {
        let (mut mesh, _) =
            mpao::io::scene_mesh::load_scene_mesh(&ds.join(&s.mesh), mpao::io::scene_mesh::Up::Z).unwrap();
        let n: u32 = if quick { 50 } else { 707 };
        common::add_tessellated_floor(&mut mesh, n);
        let (obj, mtl) = mpao::io::dataset::obj_text(&mesh, &format!("{name}.mtl"));
        std::fs::write(data.join(format!("{name}.mtl")), mtl).unwrap();
        std::fs::write(&obj_path, obj).unwrap();
    }
    let out = data.join("inspect_1m.rrd");
    let runs = if quick { 1 } else { 5 };
    let mut times = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        let o = Command::new(env!("CARGO_BIN_EXE_mpao"))
            .args([
                "inspect",
                "--scene",
                obj_path.to_str().unwrap(),
                "--object",
                object.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let (mesh, _) = mpao::io::scene_mesh::load_scene_mesh(&obj_path, mpao::io::scene_mesh::Up::Z).unwrap();
    println!(
        "inspect of a {}-triangle scene: median {:.2} s over {} runs (min {:.2}, max {:.2}); recording {:.1} MiB",
        mesh.num_triangles(),
        times[times.len() / 2],
        runs,
        times[0],
        times[times.len() - 1],
        std::fs::metadata(&out).unwrap().len() as f64 / (1 << 20) as f64
    );

    // The dataset overview (small run: without labels).
    let tmp = tempfile::tempdir().unwrap();
    let (dsd, labels, ov) = (root.join("assets/dataset"), tmp.path().join("labels"), tmp.path().join("overview.rrd"));
    let mut args = vec!["overview", "--dataset", dsd.to_str().unwrap(), "-o", ov.to_str().unwrap()];
    if !quick {
        let o = Command::new(env!("CARGO_BIN_EXE_mpao"))
            .args(["label", "--dataset", dsd.to_str().unwrap(), "--out", labels.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        args.extend(["--labels", labels.to_str().unwrap()]);
    }
    let mut times = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        let o = Command::new(env!("CARGO_BIN_EXE_mpao")).args(&args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    println!(
        "overview of the embedded dataset ({}labels): median {:.2} s over {runs} runs; recording {:.1} MiB",
        if quick { "no " } else { "all " },
        times[times.len() / 2],
        std::fs::metadata(&ov).unwrap().len() as f64 / (1 << 20) as f64
    );
}

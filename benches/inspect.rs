//! `mpao inspect` on a 1M-triangle scene (target ≤ 2 s on the 2-core machine) and the size of
//! the recording. The scene is the first embedded kitchen with a finely tessellated floor
//! (1M triangles in all), written once into the target directory. The full run (`cargo bench`)
//! also inspects a 10M-triangle version once and prints its time and the command's peak memory.
//! Also `mpao overview` of the embedded dataset with the labels of all its objects (target ≤ 10
//! s) and its size. Runs the real binary.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

mod common;

/// The first embedded kitchen with an `n` × `n`-quad floor, as OBJ in `data` (written once).
fn kitchen_with_floor(root: &Path, data: &Path, name: &str, n: u32) -> (PathBuf, PathBuf) {
    let obj_path = data.join(format!("{name}.obj"));
    let (m, ds) = mpao::io::dataset::load_manifest(&root.join("assets/dataset")).unwrap();
    let s = &m.scenes[0];
    let object = ds.join(s.objects.iter().find(|o| o.contains("wall_cabinet")).unwrap_or(&s.objects[0]));
    if !obj_path.is_file() {
        let (mut mesh, _) =
            mpao::io::scene_mesh::load_scene_mesh(&ds.join(&s.mesh), mpao::io::scene_mesh::Up::Z).unwrap();
        common::add_tessellated_floor(&mut mesh, n);
        let (obj, mtl) = mpao::io::dataset::obj_text(&mesh, &format!("{name}.mtl"));
        std::fs::write(data.join(format!("{name}.mtl")), mtl).unwrap();
        std::fs::write(&obj_path, obj).unwrap();
    }
    (obj_path, object)
}

/// One `mpao inspect` run: seconds, and its peak resident memory (MiB; its `VmHWM`, read every
/// 10 ms while it runs).
fn inspect(scene: &Path, object: &Path, out: &Path) -> (f64, f64) {
    let t = Instant::now();
    let log = out.with_extension("stderr");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mpao"))
        .args(["inspect", "--scene", scene.to_str().unwrap(), "--object", object.to_str().unwrap(), "-o"])
        .arg(out)
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0.0f64;
    let exit = loop {
        if let Some(exit) = child.try_wait().unwrap() {
            break exit;
        }
        peak = peak.max(common::peak_rss_mib(&status));
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    let secs = t.elapsed().as_secs_f64();
    assert!(exit.success(), "{}", std::fs::read_to_string(&log).unwrap_or_default());
    (secs, peak)
}

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench"); // `cargo bench` passes --bench; `cargo test` runs it small
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let data = root.join("target/bench-data");
    std::fs::create_dir_all(&data).unwrap();
    // The small run's scene has its own name, so `cargo bench` never reuses it.
    let (obj_path, object) = if quick {
        kitchen_with_floor(&root, &data, "kitchen_small", 50)
    } else {
        kitchen_with_floor(&root, &data, "kitchen_1m", 707)
    };
    let out = data.join("inspect_1m.rrd");
    let runs = if quick { 1 } else { 5 };
    let (mut times, peaks): (Vec<f64>, Vec<f64>) = (0..runs).map(|_| inspect(&obj_path, &object, &out)).unzip();
    times.sort_by(f64::total_cmp);
    let (mesh, _) = mpao::io::scene_mesh::load_scene_mesh(&obj_path, mpao::io::scene_mesh::Up::Z).unwrap();
    println!(
        "inspect of a {}-triangle scene: median {:.2} s over {} runs (min {:.2}, max {:.2}); recording {:.1} MiB; peak memory {:.0} MiB",
        mesh.num_triangles(),
        times[times.len() / 2],
        runs,
        times[0],
        times[times.len() - 1],
        std::fs::metadata(&out).unwrap().len() as f64 / (1 << 20) as f64,
        peaks.iter().copied().fold(0.0, f64::max)
    );
    drop(mesh);
    if !quick {
        // 2 × 2236² floor triangles + the kitchen's: 10.0M.
        let (big, object) = kitchen_with_floor(&root, &data, "kitchen_10m", 2236);
        let out = data.join("inspect_10m.rrd");
        let (secs, peak) = inspect(&big, &object, &out);
        println!(
            "inspect of a 10M-triangle scene ({:.0} MiB of OBJ): {secs:.1} s; recording {:.1} MiB; peak memory {:.0} MiB",
            std::fs::metadata(&big).unwrap().len() as f64 / (1 << 20) as f64,
            std::fs::metadata(&out).unwrap().len() as f64 / (1 << 20) as f64,
            peak
        );
    }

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

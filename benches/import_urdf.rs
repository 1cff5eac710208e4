//! Real environments: importing a URDF environment (load, every link's geometry at the joints'
//! zero, the objects) and labelling one of its parts against a procedural part of the same
//! type (target: within 2× of the procedural one). Runs on the vendored trimmed IAI kitchen;
//! with `MPAO_APARTMENT=…/apartment.urdf` and `MPAO_PACKAGES=DIR` (a checkout of
//! code-iai/iai_maps) it also imports the whole IAI apartment (target: ≤ 10 s).

use criterion::{Criterion, criterion_group, criterion_main};
use mpao::environment::{ImportOptions, import};
use mpao::io::urdf::{LoadOptions, PackagePath, load_urdf_file};
use mpao::pipeline::{Decode, Decoder, prepare};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn import_file(urdf: &Path, packages: &Path) -> usize {
    let opts = LoadOptions {
        package_path: PackagePath::new(&[packages.to_path_buf()], None),
        visuals_without_collision: true,
        skip_unreadable_meshes: true,
        ..LoadOptions::default()
    };
    let model = load_urdf_file(urdf, &opts).unwrap().model;
    let io = ImportOptions::new("bench", regex::Regex::new("(?i)handle").unwrap());
    import(&model, &io).unwrap().objects.len()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn benches(c: &mut Criterion) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let fixture = root.join("tests/fixtures/iai_cabinets");
    let urdf = fixture.join("iai_apartment/urdf/cabinets.urdf");
    let mut g = c.benchmark_group("import_urdf");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("iai_cabinets", |b| b.iter(|| import_file(&urdf, &fixture)));
    if let (Ok(apartment), Ok(packages)) = (std::env::var("MPAO_APARTMENT"), std::env::var("MPAO_PACKAGES")) {
        g.bench_function("iai_apartment", |b| b.iter(|| import_file(Path::new(&apartment), Path::new(&packages))));
    }
    g.finish();

    // One real drawer against one procedural drawer, the default decoder, median of 3.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ds");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_mpao"))
        .args(["import-urdf", urdf.to_str().unwrap(), "--package-path", fixture.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let d = Decode::preset(Decoder::default());
    let robots = d.robots().unwrap();
    let quick = std::env::args().any(|a| a == "--test") || std::env::var("MPAO_BENCH_QUICK").is_ok();
    let runs = if quick { 1 } else { 3 };
    let time = |scene: &Path, object: &Path| {
        let p = prepare(scene, object, d.up).unwrap();
        median(
            (0..runs)
                .map(|_| {
                    let t = Instant::now();
                    d.label(&p.obj, &p.scene, &p.stat, &robots).unwrap();
                    t.elapsed().as_secs_f64()
                })
                .collect(),
        )
    };
    let real = time(
        &out.join("iai_cabinets/scene.obj"),
        &out.join("iai_cabinets/objects/iai_cabinets_01_cabinet1_drawer_middle_joint.json"),
    );
    let ds = root.join("assets/dataset");
    let procedural =
        time(&ds.join("kitchen_000/scene.obj"), &ds.join("kitchen_000/objects/kitchen_000_02_drawer.json"));
    println!(
        "labelling a drawer (full Θ, {} threads, median of {runs}): IAI kitchen {real:.2} s, procedural {procedural:.2} s ({:.2}×)",
        rayon::current_num_threads(),
        real / procedural
    );
}

criterion_group!(import_urdf, benches);
criterion_main!(import_urdf);

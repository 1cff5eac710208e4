//! Real environments: importing a URDF environment (load, every link's geometry at the joints'
//! zero, the objects) and labelling one of its parts against a procedural part of the same
//! type (target: within 2× of the procedural one). Runs on the vendored trimmed IAI kitchen;
//! with `MPAO_APARTMENT=…/apartment.urdf` and `MPAO_PACKAGES=DIR` (a checkout of
//! code-iai/iai_maps) it also imports the whole IAI apartment (target: ≤ 10 s). PartNet-Mobility
//! folders: the fixture in its layout, and with `MPAO_PARTNET_DIRS=DIR:DIR` real ones (SAPIEN's
//! 40147 and 41083): import (target ≤ 2 s) and each imported object labelled beside a procedural
//! object of its type (target: within 2×).

use criterion::{Criterion, criterion_group, criterion_main};
use mpao::environment::{ImportOptions, import};
use mpao::importer::{Request, import_path};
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
    let mut partnet = vec![root.join("tests/fixtures/partnet_like/9001")];
    if let Ok(more) = std::env::var("MPAO_PARTNET_DIRS") {
        partnet.extend(std::env::split_paths(&more));
    }
    for folder in &partnet {
        let name = format!("partnet_{}", folder.file_name().unwrap().to_string_lossy());
        let request = Request::new(folder);
        g.bench_function(&name, |b| b.iter(|| import_path(&request).unwrap().imported.objects.len()));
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
    // Each PartNet object beside the embedded dataset's first object of its type.
    let manifest = mpao::io::dataset::load_manifest(&ds).unwrap().0;
    let procedural_of = |family: mpao::object::Family| {
        manifest.scenes.iter().find_map(|sc| {
            sc.objects.iter().find_map(|rel| {
                let o = mpao::io::object::load_object(&ds.join(rel)).ok()?;
                (o.articulation.family() == family).then(|| (ds.join(&sc.mesh), ds.join(rel)))
            })
        })
    };
    for folder in &partnet {
        let out = dir.path().join(folder.file_name().unwrap());
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_mpao"))
            .args(["import-urdf", folder.to_str().unwrap(), "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let m = mpao::io::dataset::load_manifest(&out).unwrap().0;
        for sc in &m.scenes {
            for rel in &sc.objects {
                let obj = mpao::io::object::load_object(&out.join(rel)).unwrap();
                let Some((pscene, pobj)) = procedural_of(obj.articulation.family()) else { continue };
                let (real, procedural) = (time(&out.join(&sc.mesh), &out.join(rel)), time(&pscene, &pobj));
                println!(
                    "labelling {} ({}, full Θ, median of {runs}): {real:.2} s, procedural {} {procedural:.2} s ({:.2}×)",
                    obj.id,
                    obj.articulation.family().name(),
                    pobj.file_stem().unwrap().to_string_lossy(),
                    real / procedural
                );
            }
        }
    }
}

criterion_group!(import_urdf, benches);
criterion_main!(import_urdf);

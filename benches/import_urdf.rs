//! Real environments: importing a URDF environment (load, every link's geometry at the joints'
//! zero, the objects) and labelling one of its parts against a procedural part of the same
//! type (target: within 2× of the procedural one). Runs on the vendored trimmed IAI kitchen;
//! with `MPAO_APARTMENT=…/apartment.urdf` and `MPAO_PACKAGES=DIR` (a checkout of
//! code-iai/iai_maps) it also imports the whole IAI apartment (target: ≤ 10 s). PartNet-Mobility
//! folders: the fixture in its layout, and with `MPAO_PARTNET_DIRS=DIR:DIR` real ones (SAPIEN's
//! 40147 and 41083): import (target ≤ 2 s) and each imported object labelled beside a procedural
//! object of its type and the median of the embedded objects of its type (target: within 2×).
//!
//! Link count (`links`): URDF chains and stars of 1 000, 10 000 and 100 000 links, loaded as
//! `robot info` loads them (parse, validation, kinematics, collision model) and imported as
//! `import-urdf` imports them: time must grow ~10× per 10× links (targets: 10 000 links ≤ 1 s,
//! 100 000 ≤ 10 s); the ratios are printed at the end.

use criterion::{Criterion, criterion_group, criterion_main};
use mpao::environment::{ImportOptions, import};
use mpao::importer::{Request, import_path};
use mpao::io::urdf::{LoadOptions, PackagePath, load_urdf_file};
use mpao::pipeline::{Decode, Decoder, prepare};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod common;
use common::median;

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

fn benches(c: &mut Criterion) {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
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
            &(0..runs)
                .map(|_| {
                    let t = Instant::now();
                    d.label(&p.obj, &p.scene, &p.stat, &robots).unwrap();
                    t.elapsed().as_secs_f64()
                })
                .collect::<Vec<_>>(),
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
    // Each PartNet object beside the embedded dataset's first object of its type, and beside
    // the median over all the embedded objects of its type (each labelled once, in this run;
    // in a quick run, the first scene's).
    let manifest = mpao::io::dataset::load_manifest(&ds).unwrap().0;
    let mut type_times: std::collections::BTreeMap<&'static str, Vec<f64>> = Default::default();
    for sc in &manifest.scenes[..if quick { 1 } else { manifest.scenes.len() }] {
        for rel in &sc.objects {
            let o = mpao::io::object::load_object(&ds.join(rel)).unwrap();
            let p = prepare(&ds.join(&sc.mesh), &ds.join(rel), d.up).unwrap();
            let t = Instant::now();
            d.label(&p.obj, &p.scene, &p.stat, &robots).unwrap();
            type_times.entry(o.articulation.family().name()).or_default().push(t.elapsed().as_secs_f64());
        }
    }
    let type_median: std::collections::BTreeMap<&str, f64> =
        type_times.into_iter().map(|(k, v)| (k, median(&v))).collect();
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
                let family = obj.articulation.family().name();
                let typical = type_median.get(family).copied().unwrap_or(f64::NAN);
                println!(
                    "labelling {} ({family}, full Θ, median of {runs}): {real:.2} s, procedural {} {procedural:.2} s ({:.2}×), procedural median of the type {typical:.2} s ({:.2}×)",
                    obj.id,
                    pobj.file_stem().unwrap().to_string_lossy(),
                    real / procedural,
                    real / typical
                );
            }
        }
    }
}

/// A URDF of `n` + 1 box links: a chain, or a star (every joint on the root).
fn tree_urdf(n: usize, star: bool) -> String {
    let mut u = String::from(r#"<robot name="tree">"#);
    for i in 0..=n {
        u += &format!(r#"<link name="l{i}"><visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual></link>"#);
    }
    for i in 0..n {
        let parent = if star { 0 } else { i };
        u += &format!(
            r#"<joint name="j{i}" type="revolute"><parent link="l{parent}"/><child link="l{}"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>"#,
            i + 1
        );
    }
    u + "</robot>"
}

fn link_counts(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("links");
    g.sample_size(10).sampling_mode(criterion::SamplingMode::Flat).warm_up_time(Duration::from_millis(100));
    let counts = [1_000, 10_000, 100_000];
    let mut rows = Vec::new();
    let handle = regex::Regex::new(mpao::importer::DEFAULT_HANDLE_PATTERN).unwrap();
    for star in [false, true] {
        let shape = if star { "star" } else { "chain" };
        for &n in &counts {
            let urdf = dir.path().join(format!("{shape}{n}.urdf"));
            std::fs::write(&urdf, tree_urdf(n, star)).unwrap();
            let src = mpao::io::robot::RobotSource { urdf: Some(urdf.clone()), ..Default::default() };
            let io = ImportOptions::new("bench", handle.clone());
            let load = format!("load_{shape}");
            let imp = format!("import_{shape}");
            g.measurement_time(Duration::from_secs(if n >= 100_000 { 60 } else { 5 }));
            g.bench_with_input(criterion::BenchmarkId::new(&load, n), &n, |b, _| {
                b.iter(|| mpao::io::robot::load_robot(&src).unwrap().0.kin.dof())
            });
            let model = load_urdf_file(&urdf, &LoadOptions::default()).unwrap().model;
            g.bench_with_input(criterion::BenchmarkId::new(&imp, n), &n, |b, _| {
                b.iter(|| import(&model, &io).unwrap().skipped.len())
            });
            rows.push((load, n));
            rows.push((imp, n));
        }
    }
    g.finish();
    // Growth per 10× links, from criterion's own medians.
    let median_s = |id: &str, n: usize| -> Option<f64> {
        let p = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join("../criterion/links")
            .join(id)
            .join(n.to_string())
            .join("new/estimates.json");
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()?;
        Some(v["median"]["point_estimate"].as_f64()? / 1e9)
    };
    for (id, n) in rows.iter().filter(|(_, n)| *n > counts[0]) {
        if let (Some(t), Some(prev)) = (median_s(id, *n), median_s(id, n / 10)) {
            println!("links/{id}: {n} links {t:.3} s, {:.1}× the time of {} links", t / prev, n / 10);
        }
    }
}

criterion_group!(import_urdf, benches, link_counts);
criterion_main!(import_urdf);

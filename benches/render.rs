//! Rendering, criterion medians: `view_224`: one 224 × 224 RGB-D view of a 1M-triangle scene
//! (the first embedded kitchen with a finely tessellated floor; target ≤ 100 ms on the 2-core
//! machine), the views of its objects in turn; `release_image`: one of the release's
//! 1920 × 1920 images of the same scene from a `scenes_dict` camera (`mpao import-scale
//! --scenes-dict` renders one per annotated image: 582 for ArtObjSim, target ~20 minutes in
//! all), its bands and yaws in turn. Under `cargo test` (no `--bench`) the scene is small and
//! the release image 192 px.
//! Run: cargo bench --bench render

use criterion::{Criterion, criterion_group, criterion_main};
use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene_mesh};
use mpao::render::{marker_point, render, view_spec};
use std::path::Path;
use std::time::Duration;

mod common;

fn benches(c: &mut Criterion) {
    let quick = !std::env::args().any(|a| a == "--bench");
    let (m, ds) =
        load_manifest(&Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("assets/dataset")).unwrap();
    let s = &m.scenes[0];
    let (mut mesh, _) = load_scene_mesh(&ds.join(&s.mesh), Up::Z).unwrap();
    common::add_tessellated_floor(&mut mesh, if quick { 50 } else { 707 });
    let tris = mesh.triangles.len();
    let scene = mpao::scene::Scene::new(mesh).unwrap();
    let cams: Vec<_> = s
        .objects
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let obj = load_object(&ds.join(o)).unwrap();
            (view_spec(&scene, &obj, k % 4, 1).camera(224), marker_point(&obj))
        })
        .collect();
    let hit = render(&scene, &cams[0].0, &cams[0].1).depth.iter().filter(|d| **d > 0.0).count();
    assert!(hit > 224 * 224 / 2, "the view sees the kitchen: {hit} pixels hit");
    println!("scene: {tris} triangles, {} threads", rayon::current_num_threads());
    let mut g = c.benchmark_group("render");
    g.sample_size(20).measurement_time(Duration::from_secs(10));
    let mut k = 0;
    g.bench_function("view_224", |b| {
        b.iter(|| {
            k = (k + 1) % cams.len();
            render(&scene, &cams[k].0, &cams[k].1)
        })
    });
    // The release's images: a camera in the kitchen (Habitat frame: y up), its bands and yaws.
    let pose = mpao::release::ScenePose { base_position: [1.5, 0.9, -1.2], num_rotations: 6, vertical_angles: vec![] };
    let side = if quick { 192 } else { mpao::release::IMAGE_SIZE };
    use mpao::release::Band;
    let release: Vec<_> = [(Band::Cent, 0), (Band::Top, 1), (Band::Bot, 2), (Band::Cent, 3), (Band::Top, 4)]
        .into_iter()
        .map(|(band, k)| {
            let cam = mpao::release::camera(&pose, band, k, side, mpao::release::QuaternionOrder::WFirst);
            let eye = nalgebra::Point3::from(cam.pose.translation.vector);
            (cam, eye)
        })
        .collect();
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    let mut k = 0;
    g.bench_function(format!("release_image_{side}"), |b| {
        b.iter(|| {
            k = (k + 1) % release.len();
            render(&scene, &release[k].0, &release[k].1)
        })
    });
    g.finish();
}

criterion_group!(render_benches, benches);
criterion_main!(render_benches);

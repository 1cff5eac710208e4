//! One 224 × 224 RGB-D view of a 1M-triangle scene (the first embedded kitchen with a finely
//! tessellated floor), median over 20 renders (target ≤ 100 ms on the 2-core machine); and the
//! release's 1920 × 1920 images of the same scene from a `scenes_dict` camera (`mpao
//! import-scale --scenes-dict` renders one per annotated image: 582 for ArtObjSim, target ~20
//! minutes in all), median over 5 bands and yaws.
//! Run: cargo bench --bench render

use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene_mesh};
use mpao::render::{marker_point, render, view_spec};
use std::path::Path;
use std::time::Instant;

mod common;

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench"); // `cargo test` runs it small
    let (m, ds) =
        load_manifest(&Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("assets/dataset")).unwrap();
    let s = &m.scenes[0];
    let (mut mesh, _) = load_scene_mesh(&ds.join(&s.mesh), Up::Z).unwrap();
    let n: u32 = if quick { 50 } else { 707 };
    common::add_tessellated_floor(&mut mesh, n);
    let tris = mesh.triangles.len();
    let scene = mpao::scene::Scene::new(mesh).unwrap();
    let mut times = Vec::new();
    let mut seen = 0;
    for (k, o) in s.objects.iter().cycle().take(if quick { 2 } else { 20 }).enumerate() {
        let obj = load_object(&ds.join(o)).unwrap();
        let cam = view_spec(&scene, &obj, k % 4, 1).camera(224);
        let t = Instant::now();
        let v = render(&scene, &cam, &marker_point(&obj));
        times.push(t.elapsed().as_secs_f64() * 1e3);
        seen = v.depth.iter().filter(|d| **d > 0.0).count();
    }
    times.sort_by(f64::total_cmp);
    println!(
        "render 224×224 RGB-D, {tris} triangles, {} threads: median {:.1} ms over {} views (min {:.1}, max {:.1}); last view {seen} of 50176 pixels hit",
        rayon::current_num_threads(),
        times[times.len() / 2],
        times.len(),
        times[0],
        times[times.len() - 1]
    );
    // The release's images: a camera in the kitchen (Habitat frame: y up), all bands.
    let pose = mpao::release::ScenePose { base_position: [1.5, 0.9, -1.2], num_rotations: 6, vertical_angles: vec![] };
    let side = if quick { 192 } else { mpao::release::IMAGE_SIZE };
    let mut times = Vec::new();
    for (band, k) in [
        (mpao::release::Band::Cent, 0),
        (mpao::release::Band::Top, 1),
        (mpao::release::Band::Bot, 2),
        (mpao::release::Band::Cent, 3),
        (mpao::release::Band::Top, 4),
    ]
    .into_iter()
    .take(if quick { 1 } else { 5 })
    {
        let cam = mpao::release::camera(&pose, band, k, side, mpao::release::QuaternionOrder::WFirst);
        let eye = nalgebra::Point3::from(cam.pose.translation.vector);
        let t = Instant::now();
        let v = render(&scene, &cam, &eye);
        times.push(t.elapsed().as_secs_f64());
        seen = v.depth.iter().filter(|d| **d > 0.0).count();
    }
    times.sort_by(f64::total_cmp);
    let med = times[times.len() / 2];
    println!(
        "render {side}×{side} (a release image), {tris} triangles: median {med:.2} s over {} images (min {:.2}, max {:.2}); last {seen} of {} pixels hit; 582 images ≈ {:.1} min",
        times.len(),
        times[0],
        times[times.len() - 1],
        side * side,
        582.0 * med / 60.0
    );
}

//! Views: depth of known planes, projection round trips, the marker on the handle, the
//! `render` command's files.

use mpao::generate::builder::MeshBuilder;
use mpao::render::{Camera, ViewShift, marker_point, marker_radius, render, shifted_view_spec, view_spec};
use mpao::scene::Scene;
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use std::process::Command;

/// A 20 m × 20 m wall whose front face is the plane y = `y0`, facing −y.
fn wall(y0: f64) -> Scene {
    let mut b = MeshBuilder::new();
    b.cuboid([-10.0, y0, -10.0], [10.0, y0 + 0.5, 10.0], [200, 100, 50]);
    Scene::new(b.finish()).unwrap()
}

#[test]
fn depth_of_a_plane_at_a_known_distance_is_exact_to_a_millimetre() {
    // Looking straight at the wall from 3 m: every pixel's depth is 3 m.
    let scene = wall(3.0);
    let cam = Camera::look_at(Point3::new(0.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0), 64, 48, 80f64.to_radians());
    let v = render(&scene, &cam, &Point3::new(0.0, 3.0, 0.0));
    assert_eq!(v.depth.len(), 64 * 48);
    for d in &v.depth {
        assert!((*d as f64 - 3.0).abs() < 1e-3, "depth {d}");
    }
    // Looking at it obliquely (down and sideways): every back-projected pixel lies on the
    // plane y = 3, and the depth matches the ray-plane intersection computed here.
    let eye = Point3::new(0.4, 0.5, 1.5);
    let cam = Camera::look_at(eye, Point3::new(-1.0, 3.0, 0.2), 40, 30, 70f64.to_radians());
    let v = render(&scene, &cam, &Point3::new(0.0, 3.0, 0.0));
    let rot = cam.pose.rotation;
    for row in 0..30u32 {
        for col in 0..40u32 {
            let d = v.depth[(row * 40 + col) as usize] as f64;
            let p = cam.back_project(col as f64 + 0.5, row as f64 + 0.5, d);
            assert!((p.y - 3.0).abs() < 1e-3, "pixel ({col}, {row}) back-projects to y = {}", p.y);
            // Independent: the pixel's viewing direction from the intrinsics, intersected with y = 3.
            let dir_cam = Vector3::new((col as f64 + 0.5 - 20.0) / cam.fx, (row as f64 + 0.5 - 15.0) / cam.fy, 1.0);
            let dir = rot * dir_cam;
            let s = (3.0 - eye.y) / dir.y; // the point eye + s · dir has depth s (dir_cam.z = 1)
            assert!((d - s).abs() < 1e-3, "pixel ({col}, {row}): depth {d}, plane at {s}");
        }
    }
    // The colour is the wall's, shaded.
    let c = &v.rgb[0..3];
    assert!(c[0] > c[1] && c[1] > c[2] && c[0] > 100, "{c:?}");
}

#[test]
fn projection_and_back_projection_round_trip() {
    let cam = Camera::look_at(Point3::new(1.0, -2.0, 1.3), Point3::new(0.2, 0.5, 0.7), 224, 224, 85f64.to_radians());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for _ in 0..200 {
        let p = Point3::new(rng.random_range(-2.0..2.0), rng.random_range(0.0..3.0), rng.random_range(0.0..2.0));
        let Some((u, v, d)) = cam.project(&p) else { continue };
        let q = cam.back_project(u, v, d);
        assert!((p - q).norm() < 1e-9, "{p} -> ({u}, {v}, {d}) -> {q}");
    }
    // The image centre looks at the target; the right edge is half the field of view off axis.
    let (u, v, _) = cam.project(&Point3::new(0.2, 0.5, 0.7)).unwrap();
    assert!((u - 112.0).abs() < 1e-9 && (v - 112.0).abs() < 1e-9);
    assert!((cam.fx - 112.0 / (42.5f64.to_radians()).tan()).abs() < 1e-9);
    // z forward, x right, y down: a point above the target projects higher in the image.
    let (_, v_up, _) = cam.project(&Point3::new(0.2, 0.5, 0.9)).unwrap();
    assert!(v_up < 112.0);
}

#[test]
fn the_handle_lands_on_the_marker_pixel_and_is_visible() {
    let root = crate::common::root().join("assets/dataset");
    let (m, ds) = mpao::io::dataset::load_manifest(&root).unwrap();
    let mut checked = 0;
    for s in &m.scenes {
        let (scene, _) = mpao::io::scene_mesh::load_scene(&ds.join(&s.mesh), mpao::io::scene_mesh::Up::Z).unwrap();
        for o in &s.objects {
            let obj = mpao::io::object::load_object(&ds.join(o)).unwrap();
            for k in 0..3 {
                let cam = view_spec(&scene, &obj, k, 9).camera(224);
                let v = render(&scene, &cam, &marker_point(&obj));
                let (mu, mv) = v.marker.unwrap_or_else(|| panic!("{o} view {k}: handle outside the image"));
                let (u, vv, depth) = cam.project(&obj.handle.point).unwrap();
                assert!((mu - u).abs() < 1e-9 && (mv - vv).abs() < 1e-9);
                let i = (vv as usize) * 224 + u as usize;
                assert_eq!(&v.rgb[i * 3..i * 3 + 3], &[255, 0, 0], "{o} view {k}: the handle's pixel is the marker's");
                assert!(marker_radius(&cam) >= 2.0);
                // What the camera sees there is the handle (or the front right behind it), not
                // something in between.
                let seen = v.depth[i] as f64;
                assert!(
                    seen > 0.0 && (seen - depth).abs() < 0.06,
                    "{o} view {k}: depth {seen} at the handle, {depth} expected"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100);
}

#[test]
fn shifted_views_turn_about_the_handle_rise_and_still_see_it() {
    let root = crate::common::root().join("assets/dataset");
    let (m, ds) = mpao::io::dataset::load_manifest(&root).unwrap();
    let bearing = |v: Vector3<f64>| v.y.atan2(v.x);
    let (mut checked, mut unmoved) = (0, 0);
    for s in &m.scenes {
        let (scene, _) = mpao::io::scene_mesh::load_scene(&ds.join(&s.mesh), mpao::io::scene_mesh::Up::Z).unwrap();
        for o in &s.objects {
            let obj = mpao::io::object::load_object(&ds.join(o)).unwrap();
            let p = marker_point(&obj);
            for k in 0..2 {
                let v = view_spec(&scene, &obj, k, 0);
                assert_eq!(shifted_view_spec(&scene, &obj, k, 0, ViewShift::default()), v);
                for (yaw, lift) in [(15.0, 0.3), (-15.0, -0.3)] {
                    let w = shifted_view_spec(&scene, &obj, k, 0, ViewShift { yaw_deg: yaw, lift_m: lift });
                    let (e0, e1) = (Point3::from(v.eye) - p, Point3::from(w.eye) - p);
                    // Turned by the yaw about the handle's vertical (seen from above), whether
                    // or not a blocked line of sight moved the eye closer along it.
                    let turn = (bearing(e1) - bearing(e0) - yaw.to_radians() + 3.0 * std::f64::consts::PI)
                        .rem_euclid(2.0 * std::f64::consts::PI)
                        - std::f64::consts::PI;
                    assert!(turn.abs() < 1e-9, "{o} view {k}: turned {turn} rad off {yaw}°");
                    if (e1.xy().norm() - e0.xy().norm()).abs() < 1e-9 {
                        assert!((e1.z - e0.z - lift).abs() < 1e-9, "{o} view {k}: raised {}", e1.z - e0.z);
                        unmoved += 1;
                    }
                    assert_eq!(w.hfov, v.hfov);
                    let cam = w.camera(96);
                    let seen = render(&scene, &cam, &p);
                    assert!(seen.marker.is_some(), "{o} view {k} shifted {yaw}°, {lift} m: handle outside the image");
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 100 && unmoved > checked / 2, "{checked} views, {unmoved} with a clear line of sight");
}

#[test]
fn render_command_writes_images_depth_and_cameras() {
    let dir = tempfile::tempdir().unwrap();
    let root = crate::common::root().join("assets/dataset/kitchen_000");
    let obj = root.join("objects/kitchen_000_02_drawer.json");
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_mpao"))
            .args(["render", "--scene", root.join("scene.obj").to_str().unwrap(), "--object", obj.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap()
    };
    let out = dir.path().join("views");
    let o = run(&["--out", out.to_str().unwrap(), "--views", "3", "--size", "96", "--seed", "4"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("kitchen_000_02_drawer.views.json")).unwrap()).unwrap();
    assert_eq!((v["format"].as_str(), v["views"].as_array().unwrap().len()), (Some("mpao.views"), 3));
    for view in v["views"].as_array().unwrap() {
        let img = image::open(out.join(view["rgb"].as_str().unwrap())).unwrap();
        assert_eq!((img.width(), img.height()), (96, 96));
        let (shape, depth) = mpao::io::npy::read_npy_f32(&out.join(view["depth"].as_str().unwrap())).unwrap();
        assert_eq!(shape, vec![96, 96]);
        assert!(depth.iter().filter(|d| **d > 0.0).count() > 96 * 96 / 2);
        // The camera in the file reproduces the marker's pixel.
        let m = &view["camera_to_world"];
        let pose: Vec<f64> =
            (0..3).flat_map(|r| (0..4).map(move |c| (r, c))).map(|(r, c)| m[r][c].as_f64().unwrap()).collect();
        let p = mpao::io::object::load_object(&obj).unwrap().handle.point;
        let t = Vector3::new(pose[3], pose[7], pose[11]);
        let rt =
            nalgebra::Matrix3::new(pose[0], pose[1], pose[2], pose[4], pose[5], pose[6], pose[8], pose[9], pose[10])
                .transpose();
        let c = rt * (p.coords - t);
        let f = |k: &str| view[k].as_f64().unwrap();
        let (u, w) = (f("fx") * c.x / c.z + f("cx"), f("fy") * c.y / c.z + f("cy"));
        assert!(
            (u - view["marker_px"][0].as_f64().unwrap()).abs() < 1e-6
                && (w - view["marker_px"][1].as_f64().unwrap()).abs() < 1e-6
        );
    }
    // The file is the typed format: it reads back as `ViewsFile` and writes back the same JSON;
    // every key it has is in the format's section of docs/formats.md.
    let typed: mpao::io::annotation::ViewsFile = serde_json::from_value(v.clone()).unwrap();
    assert_eq!(
        (typed.object.as_deref(), typed.seed, typed.views[2].index, typed.views[0].hfov_deg),
        (Some("kitchen_000_02_drawer"), Some(4), 2, Some(80.0))
    );
    assert_eq!(serde_json::to_value(&typed).unwrap(), v);
    let formats = std::fs::read_to_string(crate::common::root().join("docs/formats.md")).unwrap();
    let section = formats.split("## Views").nth(1).and_then(|s| s.split("\n## ").next()).unwrap();
    let keys = v.as_object().unwrap().keys().chain(v["views"][0].as_object().unwrap().keys());
    let undocumented: Vec<&String> = keys.filter(|k| !section.contains(&format!("\"{k}\""))).collect();
    assert!(undocumented.is_empty(), "mpao.views keys not in docs/formats.md: {undocumented:?}");
    // Bad input: a missing object file is named.
    let o = Command::new(env!("CARGO_BIN_EXE_mpao"))
        .args([
            "render",
            "--scene",
            root.join("scene.obj").to_str().unwrap(),
            "--object",
            "/nonexistent.json",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent.json"));
}

#[test]
fn training_export_holds_the_rendered_views_and_the_labels() {
    let dir = tempfile::tempdir().unwrap();
    let ds = crate::common::root().join("assets/dataset");
    let mpao = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_mpao")).args(args).output().unwrap();
    let labels = dir.path().join("labels");
    let o = mpao(&["label", "--dataset", ds.to_str().unwrap(), "--split", "test", "--out", labels.to_str().unwrap()]);
    assert!(o.status.success());
    let out = dir.path().join("train");
    let args = ["export-training", "--dataset", ds.to_str().unwrap(), "--labels", labels.to_str().unwrap()];
    let o = mpao(
        &[
            &args[..],
            &["--split", "test", "--views", "2", "--size", "64", "--seed", "3", "--out", out.to_str().unwrap()],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["format"], "mpao.training");
    let entries = m["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 4 * 2);
    let e = entries.iter().find(|e| e["object"] == "bathroom_008_03_vanity_door" && e["view"] == 1).unwrap();
    // The target is the labels, candidate by candidate.
    let (shape, target) = mpao::io::npy::read_npy_f32(&out.join(e["label"].as_str().unwrap())).unwrap();
    assert_eq!(shape, vec![40, 11, 16]);
    let l =
        mpao::io::labels::read_labels(&labels.join("bathroom_008/bathroom_008_03_vanity_door.labels.parquet")).unwrap();
    assert!(l.successes > 0);
    for c in &l.candidates {
        assert_eq!(target[c.index.index], c.outcome.success as u8 as f32);
    }
    // The input is what `mpao render` writes for the same view: RGB / 255, depth / 5.
    let views = dir.path().join("views");
    let scene = ds.join("bathroom_008/scene.obj");
    let object = ds.join("bathroom_008/objects/bathroom_008_03_vanity_door.json");
    let o = mpao(&[
        "render",
        "--scene",
        scene.to_str().unwrap(),
        "--object",
        object.to_str().unwrap(),
        "--views",
        "2",
        "--size",
        "64",
        "--seed",
        "3",
        "--out",
        views.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let (shape, input) = mpao::io::npy::read_npy_f32(&out.join(e["input"].as_str().unwrap())).unwrap();
    assert_eq!(shape, vec![4, 64, 64]);
    let img = image::open(views.join("bathroom_008_03_vanity_door_view1.png")).unwrap().to_rgb8();
    let (_, depth) = mpao::io::npy::read_npy_f32(&views.join("bathroom_008_03_vanity_door_view1.depth.npy")).unwrap();
    let n = 64 * 64;
    for (i, px) in img.pixels().enumerate() {
        for c in 0..3 {
            assert_eq!(input[c * n + i], px[c] as f32 / 255.0);
        }
        assert_eq!(input[3 * n + i], (depth[i] / 5.0).clamp(0.0, 1.0));
    }
    assert!(input[..3 * n].iter().any(|&v| v > 0.0) && input[3 * n..].iter().any(|&v| v > 0.0));
}

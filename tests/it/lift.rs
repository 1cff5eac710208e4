//! 2D → 3D lifting: the round trip on rendered views of generated objects (true corners and
//! handle projected, pixel noise, lifted, compared with the truth), and `mpao lift` on files.

use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::lift::{lift_error, project_annotation, round_trip, true_annotation};
use mpao::math::median;
use rand::SeedableRng;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use crate::common;
use common::embedded;

#[test]
fn round_trip_within_a_centimetre_and_two_degrees() {
    let (m, root) = load_manifest(&embedded()).unwrap();
    let mut errs: BTreeMap<mpao::object::Family, Vec<(f64, f64, f64)>> = BTreeMap::new();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    // The val and test splits: every articulation type.
    for s in m.scenes.iter().filter(|s| s.split != mpao::split::Split::Train) {
        let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
        for o in &s.objects {
            let truth = load_object(&root.join(o)).unwrap();
            let (_, view) = mpao::render::render_view(&scene, &truth, 0, 0, 960);
            let (_, _, e) = round_trip(&view.camera, &view.depth, &truth, 1.5, true, &mut rng)
                .unwrap_or_else(|e| panic!("{}: {e}", truth.id));
            errs.entry(truth.articulation.family()).or_default().push((e.corner, e.handle, e.normal));
        }
    }
    assert!(errs.len() >= 3, "{:?}", errs.keys());
    for (fam, v) in &errs {
        let col = |k: usize| median(&v.iter().map(|e| [e.0, e.1, e.2][k]).collect::<Vec<_>>()).unwrap();
        let (c, h, n) = (col(0), col(1), col(2));
        assert!(c <= 0.01 && h <= 0.01 && n <= 2f64.to_radians(), "{fam}: corner {c} m, handle {h} m, normal {n} rad");
    }
}

#[test]
fn lift_command_reads_a_rendered_view_and_names_bad_annotations() {
    let dir = tempfile::tempdir().unwrap();
    let root = embedded();
    let scene = root.join("kitchen_000/scene.obj");
    let object = root.join("kitchen_000/objects/kitchen_000_03_cabinet_door.json");
    let views = dir.path().join("views");
    let mpao = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_mpao")).args(args).output().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let o = mpao(&["render", "--scene", &s(&scene), "--object", &s(&object), "--out", &s(&views), "--size", "640"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let index = views.join("kitchen_000_03_cabinet_door.views.json");
    // The annotation: the true points as the camera of the file sees them (the camera is read
    // back from the file, so a wrong camera convention in render or lift fails here).
    let (cam, _) = mpao::io::annotation::load_camera(&index, 0).unwrap();
    let truth = load_object(&object).unwrap();
    let (face, handle) = project_annotation(&cam, &truth).unwrap();
    let ann = |face: serde_json::Value, articulation: Option<&str>| {
        let mut a = serde_json::json!({
            "format": "mpao.annotation", "version": 1, "width": 640, "height": 640,
            "id": "door", "scene": "kitchen_000", "face": face, "handle": handle,
        });
        if let Some(t) = articulation {
            a["articulation"] = t.into();
        }
        a
    };
    let write = |name: &str, v: &serde_json::Value| {
        let p = dir.path().join(name);
        std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
        p
    };
    let good = write("good.json", &ann(serde_json::json!([face[1], face[3], face[0], face[2]]), None));
    let out = dir.path().join("door.json");
    let report = dir.path().join("report.json");
    let o = mpao(&[
        "lift",
        "--view",
        &s(&index),
        "--view-index",
        "0",
        "--annotation",
        &s(&good),
        "--out",
        &s(&out),
        "--report",
        &s(&report),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lifted = load_object(&out).unwrap();
    // Type guessed: a door hinged on the side away from its handle.
    assert_eq!(lifted.articulation, truth.articulation);
    let e = lift_error(&lifted, &truth);
    assert!(e.corner < 0.005 && e.handle < 0.01 && e.normal < 0.01, "{e:?}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert!(r["fit_residual"].as_f64().unwrap() < 0.002 && r["corner_reprojection"].as_f64().unwrap() < 0.5, "{r}");
    assert_eq!(r["guessed_type"], true);

    // `check` with the view: the lifted object passes the depth and reprojection checks; the
    // same object moved 5 cm off the face fails them.
    let check = |obj: &Path| {
        mpao(&[
            "check",
            "--scene",
            &s(&scene),
            "--object",
            &s(obj),
            "--view",
            &s(&index),
            "--index", // the old name of --view-index, still read
            "0",
            "--annotation",
            &s(&good),
            "--json",
        ])
    };
    let o = check(&out);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = v["checks"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    for n in ["depth_fit", "corners_on_depth", "reprojection", "handle_reprojection"] {
        let c = v["checks"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == n)
            .unwrap_or_else(|| panic!("{n} in {names:?}"));
        assert_eq!(c["verdict"], "pass", "{c}");
    }
    let mut moved: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let n = truth.normal();
    for k in 0..4 {
        for (i, d) in [n.x, n.y, n.z].iter().enumerate() {
            let x = moved["face"][k][i].as_f64().unwrap();
            moved["face"][k][i] = (x + 0.05 * d).into();
        }
    }
    let moved_path = write("moved.json", &moved);
    let o = check(&moved_path);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(o.status.code(), Some(4), "{v}");
    let fit = v["checks"].as_array().unwrap().iter().find(|c| c["name"] == "depth_fit").unwrap();
    assert_eq!(fit["verdict"], "fail", "{fit}");

    // Bad input: named, exit 1, nothing written.
    let three = write("three.json", &ann(serde_json::json!([face[0], face[1], face[2]]), None));
    let outside = write("outside.json", &ann(serde_json::json!([face[0], face[1], face[2], [700.0, 10.0]]), None));
    let bad_type = write("badtype.json", &ann(serde_json::json!(face), Some("sliding")));
    let wrong_size = write("size.json", &{
        let mut a = ann(serde_json::json!(face), None);
        a["width"] = 320.into();
        a
    });
    for (p, says) in [(&three, "face"), (&outside, "outside"), (&bad_type, "sliding"), (&wrong_size, "640")] {
        let bad_out = dir.path().join("bad.json");
        let o = mpao(&["lift", "--view", &s(&index), "--annotation", &s(p), "--out", &s(&bad_out)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(p.file_name().unwrap().to_str().unwrap()) && err.contains(says), "{err}");
        assert!(!bad_out.exists());
    }
}

/// The embedded dataset's cabinet door seen from view 0 at 640 px: camera, depth, truth.
fn door_view() -> (mpao::render::Camera, Vec<f32>, mpao::object::ArticulatedObject) {
    let root = embedded();
    let (scene, _) = load_scene(&root.join("kitchen_000/scene.obj"), Up::Z).unwrap();
    let truth = load_object(&root.join("kitchen_000/objects/kitchen_000_03_cabinet_door.json")).unwrap();
    let (_, view) = mpao::render::render_view(&scene, &truth, 0, 0, 640);
    (view.camera, view.depth, truth)
}

/// `depth` with `f(u, v, d)` applied to the pixels inside the truth's projected face.
fn edit_face(
    cam: &mpao::render::Camera,
    depth: &[f32],
    truth: &mpao::object::ArticulatedObject,
    f: impl Fn(f64, f64, f64, f64) -> f64,
) -> Vec<f32> {
    let (face, _) = project_annotation(cam, truth).unwrap();
    let quad = mpao::lift::order_quad(&face);
    let (lo, hi) = mpao::lift::quad_bounds(&quad);
    let w = cam.width as usize;
    let mut out = depth.to_vec();
    for (i, d) in out.iter_mut().enumerate() {
        let (u, v) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
        if mpao::lift::point_in_quad(&quad, [u, v]) {
            // Row within the face's image box, 0 at the top.
            let t = (v - lo[1]) / (hi[1] - lo[1]);
            *d = f(u, v, t, *d as f64) as f32;
        }
    }
    out
}

/// Seed 31's `kitchen_021_00_freezer` (`generate --scenes 24 --seed 31`) and its view 0 at 960 px.
fn freezer_view() -> (mpao::object::ArticulatedObject, mpao::render::View) {
    let dir = tempfile::tempdir().unwrap();
    let o = common::mpao(&["generate", "--scenes", "24", "--seed", "31", "--out", common::s(dir.path())]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (scene, _) = load_scene(&dir.path().join("kitchen_021/scene.obj"), Up::Z).unwrap();
    let truth = load_object(&dir.path().join("kitchen_021/objects/kitchen_021_00_freezer.json")).unwrap();
    let (_, view) = mpao::render::render_view(&scene, &truth, 0, 0, 960);
    (truth, view)
}

/// Issue 28's case: seed 31's freezer, whose view 0 sees an island's top and a wall's side
/// over half its face. A plain least-squares plane lifted it 90° off (corners 0.88 m away);
/// the plane of the face's orientation with the most support lifts it onto the truth.
#[test]
fn a_half_hidden_face_lifts_onto_its_own_plane() {
    let (truth, view) = freezer_view();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let (_, rep, e) = round_trip(&view.camera, &view.depth, &truth, 0.0, true, &mut rng).unwrap();
    assert!(e.corner < 0.01 && e.normal < 0.01, "{e:?} {rep:?}");
    // More than half of the face is hidden (in front of it), and the lift says so.
    assert!(rep.in_front as f64 > 0.5 * rep.face_pixels as f64, "{rep:?}");
    assert_eq!(rep.refused, None);
}

/// Lifts that go wrong are refused with a named reason: the face's pixels taken over by a
/// parallel occluder (the plane is the occluder's; the face shows behind it), by a wavy surface
/// (no plane holds a fifth of them), or by a steep slope when the annotation has no type (the
/// rectangle then does not reproject onto the clicks).
#[test]
fn lifts_that_go_wrong_are_refused_with_a_reason() {
    use mpao::lift::{Refusal, lift};
    let (cam, depth, truth) = door_view();
    let (_, ok) = lift(&cam, &depth, &true_annotation(&cam, &truth, true).unwrap()).unwrap();
    assert_eq!(ok.refused, None, "{ok:?}");
    // Scaling depth about the eye keeps a plane parallel: the lower 70 % 20 % closer.
    let occluded = edit_face(&cam, &depth, &truth, |_, _, t, d| if t > 0.3 { d * 0.8 } else { d });
    let (_, r) = lift(&cam, &occluded, &true_annotation(&cam, &truth, true).unwrap()).unwrap();
    assert!(matches!(r.refused, Some(Refusal::SeenThrough { behind }) if behind > 0.25), "{r:?}");
    let wavy = edit_face(&cam, &depth, &truth, |u, _, _, d| d * (1.0 + 0.1 * (u / 3.0).sin()));
    let (_, r) = lift(&cam, &wavy, &true_annotation(&cam, &truth, true).unwrap()).unwrap();
    assert!(matches!(r.refused, Some(Refusal::Hidden { visible }) if visible < 0.2), "{r:?}");
    // A slope: depth growing down the face by half its distance.
    let slope = edit_face(&cam, &depth, &truth, |_, _, t, d| d * (0.75 + 0.5 * t));
    let (_, r) = lift(&cam, &slope, &true_annotation(&cam, &truth, false).unwrap()).unwrap();
    assert!(matches!(r.refused, Some(Refusal::Misprojected { .. })), "{r:?}");

    // `mpao lift`: exit 5 (refused), the reason on stderr and in the report, no object written.
    let dir = tempfile::tempdir().unwrap();
    let cam_file = dir.path().join("cam.json");
    let m = mpao::math::matrix_row_major(&cam.pose);
    std::fs::write(
        &cam_file,
        serde_json::json!({"width": cam.width, "height": cam.height, "fx": cam.fx, "fy": cam.fy, "cx": cam.cx,
            "cy": cam.cy, "camera_to_world": m})
        .to_string(),
    )
    .unwrap();
    let d = dir.path().join("occluded.npy");
    mpao::io::npy::write_npy_f32(&d, &[cam.height as u64, cam.width as u64], &occluded).unwrap();
    let a = true_annotation(&cam, &truth, true).unwrap();
    let ann = dir.path().join("door.annotation.json");
    let mut f = serde_json::to_value(&a).unwrap();
    f["format"] = "mpao.annotation".into();
    f["version"] = 1.into();
    f["width"] = cam.width.into();
    f["height"] = cam.height.into();
    std::fs::write(&ann, f.to_string()).unwrap();
    let (out, report) = (dir.path().join("door.json"), dir.path().join("report.json"));
    let run = |depth: &Path| {
        common::mpao(&[
            "lift",
            "--view",
            common::s(&cam_file),
            "--depth",
            common::s(depth),
            "--annotation",
            common::s(&ann),
            "--out",
            common::s(&out),
            "--report",
            common::s(&report),
        ])
    };
    let o = run(&d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(mpao::Exit::Refused.code()), "{err}");
    assert_eq!(mpao::Exit::Refused.code(), 5);
    assert!(err.contains("seen_through") && err.contains("door.annotation.json"), "{err}");
    assert!(!out.exists());
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["refused"]["reason"], "seen_through", "{r}");
    // The same with the true depth: written, exit 0.
    let clean = dir.path().join("clean.npy");
    mpao::io::npy::write_npy_f32(&clean, &[cam.height as u64, cam.width as u64], &depth).unwrap();
    let o = run(&clean);
    assert!(o.status.success() && out.exists(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `check --view`: an object on the wrong plane fails (the depth is not on its face, or seen
/// through it); the true object passes even with half its face hidden by something in front.
#[test]
fn check_view_fails_a_face_on_the_wrong_plane_and_passes_a_hidden_one() {
    use mpao::quality::{Verdict, check_lifted};
    let (cam, depth, truth) = door_view();
    let verdict = |obj: &mpao::object::ArticulatedObject, depth: &[f32], name: &str| {
        let c = check_lifted(obj, &cam, depth, None);
        c.iter().find(|k| k.name == name).unwrap_or_else(|| panic!("{name}")).verdict
    };
    for n in ["depth_fit", "face_visible", "depth_behind"] {
        assert_eq!(verdict(&truth, &depth, n), Verdict::Pass, "{n}");
    }
    // Half hidden by a parallel occluder 20 % closer: still the face's depth where it shows.
    let hidden = edit_face(&cam, &depth, &truth, |_, _, t, d| if t > 0.5 { d * 0.8 } else { d });
    for n in ["depth_fit", "face_visible", "depth_behind"] {
        assert_eq!(verdict(&truth, &hidden, n), Verdict::Pass, "{n} hidden");
    }
    // Issue 28's freezer as the least-squares plane lifted it (mpao 90dc9c4, kept as a
    // fixture): 90° off, it fails against seed 31's view 0; today's lift of it passes.
    let (freezer, view) = freezer_view();
    let old = load_object(&crate::common::root().join("tests/fixtures/freezer_seed31_lift_90dc9c4.json")).unwrap();
    let checks = check_lifted(&old, &view.camera, &view.depth, None);
    for n in ["face_visible", "depth_behind", "depth_fit"] {
        assert_eq!(checks.iter().find(|k| k.name == n).unwrap().verdict, Verdict::Fail, "{n}: {checks:?}");
    }
    let (lifted, _) =
        mpao::lift::lift(&view.camera, &view.depth, &true_annotation(&view.camera, &freezer, true).unwrap()).unwrap();
    let checks = check_lifted(&lifted, &view.camera, &view.depth, None);
    assert_eq!(mpao::quality::overall(&checks), Verdict::Pass, "{checks:?}");
    // Pushed 30 cm back: the depth is in front of it all (hidden) — and pulled 30 cm forward the
    // view sees through it.
    let n = truth.normal().into_inner();
    let mut back = truth.clone();
    let mut front = truth.clone();
    for (b, f) in back.face.iter_mut().zip(front.face.iter_mut()) {
        *b -= n * 0.3;
        *f += n * 0.3;
    }
    back.handle.point -= n * 0.3;
    front.handle.point += n * 0.3;
    assert_eq!(verdict(&back, &depth, "face_visible"), Verdict::Fail);
    assert_eq!(verdict(&front, &depth, "depth_behind"), Verdict::Fail);
}

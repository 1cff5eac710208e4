//! ArtObjSim from the release's files (`mpao import-scale --scenes-dict`), tested without HM3D:
//! an independent Python oracle (numpy, scipy, trimesh in its own venv) writes a y-up GLB
//! scene in Habitat's frame, the release's `.npy` pickles, and a Scale task list of the true
//! faces and handles projected with the release's cameras (scipy's Euler angles, the
//! quaternion read w first by Habitat); the import must lift them back onto the truth.

use mpao::io::pickle::{Py, read_npy_object, read_scenes_dict, read_split};
use mpao::release::{Band, QuaternionOrder, ScenePose, camera, parse_image_name};
use mpao::split::Split;
use nalgebra::{Point3, Vector3};
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common;
use common::{mpao, s};

/// The oracle's venv (numpy, scipy, trimesh), made once.
fn oracle_python() -> PathBuf {
    const PACKAGES: [&str; 3] = ["numpy==2.3.5", "scipy==1.17.1", "trimesh==5.2.5"];
    let ok = |v: &Path| {
        Command::new(v.join("bin/python"))
            .args(["-c", "import numpy, scipy, trimesh"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    common::venv("release-oracle-venv", &PACKAGES, ok).join("bin/python")
}

/// The oracle's files in a fresh folder (once per test process).
fn oracle_files() -> &'static Path {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        let script = crate::common::root().join("tests/oracles/release_scene.py");
        let o = Command::new(oracle_python()).arg(script).arg(d.path()).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let scenes = d.path().join("scenes/00017-abcScene01");
        std::fs::create_dir_all(&scenes).unwrap();
        std::fs::copy(d.path().join("scene.glb"), scenes.join("abcScene01.basis.glb")).unwrap();
        d
    })
    .path()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn numpy_pickles_read_back_exactly() {
    let dir = oracle_files();
    let want = json(&dir.join("pickle.json"));
    let got = read_scenes_dict(&dir.join("pickle.npy")).unwrap();
    assert_eq!(got.len(), 4);
    for (name, w) in want.as_object().unwrap() {
        let g = &got[name];
        let nums = |k: &str| w[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect::<Vec<_>>();
        // Bit for bit: float64 and float32 arrays, lists, tuples, numpy scalars.
        assert_eq!(
            g.base_position.map(f64::to_bits).to_vec(),
            nums("base_position").iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            "{name}"
        );
        assert_eq!(g.vertical_angles, nums("vertical_angles"), "{name}");
        assert_eq!(g.num_rotations as i64, w["num_rotations"].as_i64().unwrap(), "{name}");
    }
    let split = read_split(&dir.join("train_val_test_split.npy")).unwrap();
    let want: Vec<(&str, Split)> =
        vec![("abcScene01", Split::Test), ("otherA", Split::Train), ("otherB", Split::Train), ("otherC", Split::Val)];
    assert_eq!(split.iter().map(|(k, v)| (k.as_str(), *v)).collect::<Vec<_>>(), want);
    // A float32 depth image is no pickle: named.
    let depth = dir.join("depth.npy");
    mpao::io::npy::write_npy_f32(&depth, &[2, 2], &[0.0; 4]).unwrap();
    let e = read_npy_object(&depth).unwrap_err().to_string();
    assert!(e.contains("depth.npy") && e.contains("pickled object array"), "{e}");
    // A truncated pickle: named, no panic.
    let bytes = std::fs::read(dir.join("scenes_dict.npy")).unwrap();
    let cut = dir.join("cut.npy");
    std::fs::write(&cut, &bytes[..bytes.len() - 40]).unwrap();
    let e = read_npy_object(&cut).unwrap_err().to_string();
    assert!(e.contains("cut.npy") && e.contains("pickle"), "{e}");
    assert!(matches!(read_npy_object(&dir.join("scenes_dict.npy")).unwrap(), Py::Dict(_)));
}

/// Only the quaternion read w first gives cameras as the release describes them: upright,
/// `top` looking down 30°, `bot` up 30°, 60° of yaw between neighbours.
#[test]
fn release_cameras_stand_upright_only_when_read_w_first() {
    let pose = ScenePose { base_position: [0.4, 1.05, -0.3], num_rotations: 6, vertical_angles: vec![] };
    let mut upright_as_written = 0;
    for band in [Band::Top, Band::Cent, Band::Bot] {
        let mut headings = Vec::new();
        for k in 0..6 {
            let c = camera(&pose, band, k, 1920, QuaternionOrder::WFirst);
            let r = c.pose.rotation;
            let (forward, image_up) = (r * Vector3::z(), r * -Vector3::y());
            let pitch = forward.z.asin().to_degrees();
            assert!(image_up.z > 0.8, "{band:?} {k}: image up {image_up:?}");
            let want = band.offset_and_pitch().1;
            assert!((pitch - want).abs() < 1e-9, "{band:?} {k}: pitch {pitch} vs {want}");
            // The eye: Habitat (x, y, z) + band height → mpao (x, −z, y).
            let eye = c.pose.translation.vector;
            let dy = band.offset_and_pitch().0;
            assert!((eye - Vector3::new(0.4, 0.3, 1.05 + dy)).norm() < 1e-12, "{eye:?}");
            headings.push(forward.y.atan2(forward.x).to_degrees());
            assert!(c.width == 1920 && (c.fx - 960.0).abs() < 1e-9 && c.cx == 960.0 && c.cy == 960.0, "{c:?}");
            let w = camera(&pose, band, k, 1920, QuaternionOrder::AsWritten);
            upright_as_written += ((w.pose.rotation * -Vector3::y()).z > 0.8) as usize;
        }
        for k in 0..6 {
            let step = (headings[(k + 1) % 6] - headings[k]).rem_euclid(360.0);
            assert!((step - 300.0).abs() < 1e-9 || (step - 60.0).abs() < 1e-9, "{band:?}: {headings:?}");
        }
    }
    assert_eq!(upright_as_written, 0, "read as written, the cameras hang upside down or rolled");
    assert_eq!(
        parse_image_name("abc_def_cent_4.png").map(|n| (n.scene, n.band, n.k)),
        Some(("abc_def".to_string(), Band::Cent, 4))
    );
    assert_eq!(parse_image_name("abc_side_4.png"), None);
}

/// Habitat (y up) → mpao (z up), as `--up y`.
fn z_up(p: &serde_json::Value) -> Point3<f64> {
    let v: Vec<f64> = p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    Point3::new(v[0], -v[2], v[1])
}

fn import(dir: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "import-scale",
        s(&dir.join("scale.json")),
        "--scenes-dict",
        s(&dir.join("scenes_dict.npy")),
        "--scene-dir",
        s(&dir.join("scenes")),
        "--split",
        s(&dir.join("train_val_test_split.npy")),
        "--out",
        s(out),
    ]
    .into_iter()
    .map(str::to_string)
    .collect::<Vec<_>>();
    args.extend(extra.iter().map(|x| x.to_string()));
    mpao(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

#[test]
fn import_from_the_release_files_lifts_onto_the_truth() {
    let dir = oracle_files();
    let truth = json(&dir.join("truth.json"));
    let fronts = truth["fronts"].as_array().unwrap();
    let out = tempfile::tempdir().unwrap();
    let o = import(dir, out.path(), &["--write-views"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = json(&out.path().join("summary.json"));
    assert_eq!(summary["problems_count"], 0, "{}", summary["problems"]);
    let r = &summary["release"];
    // 8 images at 1920 px, 16 sightings of 6 fronts (each seen from cent and top; the third
    // cabinet from two yaws too).
    assert_eq!(
        (r["images_rendered"].as_u64(), r["lifted"].as_u64(), r["objects"].as_u64()),
        (Some(8), Some(16), Some(6)),
        "{r}"
    );
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("; 8 images rendered in ") && said.contains("16 faces lifted (0 refused), 6 parts in 1 scenes"),
        "{said}"
    );
    let ds = mpao::pipeline::Dataset::open(out.path()).unwrap();
    let items = ds.objects(mpao::split::Splits::All).unwrap();
    assert_eq!(items.len(), 6);
    assert_eq!(ds.manifest.scenes[0].split, Split::Test);
    assert_eq!(ds.manifest.scenes[0].up, Some(mpao::io::scene_mesh::Up::Y));
    let mut matched = std::collections::BTreeSet::new();
    for item in &items {
        let obj = ds.load_object(*item).unwrap();
        let (i, f) = fronts
            .iter()
            .enumerate()
            .min_by(|a, b| {
                let d = |f: &serde_json::Value| (z_up(&f["corners"][0]) - obj.face[0]).norm();
                d(a.1).total_cmp(&d(b.1))
            })
            .unwrap();
        let corner = (0..4).map(|k| (z_up(&f["corners"][k]) - obj.face[k]).norm()).fold(0.0, f64::max);
        let handle = (z_up(&f["handle_centre"]) - obj.handle.point).norm();
        assert!(corner < 0.01 && handle < 0.01, "{}: corner {corner} m, handle {handle} m", obj.id);
        let name = f["name"].as_str().unwrap();
        let want = if name.ends_with("drawer") {
            mpao::object::ArticulationType::Prismatic
        } else {
            mpao::object::ArticulationType::VerticalHingeLeft
        };
        assert_eq!(obj.articulation, want, "{name}");
        matched.insert(i);
    }
    assert_eq!(matched.len(), 6, "every front once");
    // The dataset is one the other commands read: its scene loads y-up through the manifest.
    let (scene_mesh, object) = (ds.mesh_path(items[0].scene), ds.root.join(items[0].object));
    let view = out.path().join("views/abcScene01_cent_0.views.json");
    let ann = out.path().join("abcScene01_cent_0/abcScene01_cent_0_f0.annotation.json");
    let obj0 = out.path().join("abcScene01/objects/abcScene01_cent_0_f0.json");
    let o = mpao(&[
        "check",
        "--scene",
        s(&scene_mesh),
        "--up",
        "y",
        "--object",
        s(&obj0),
        "--view",
        s(&view),
        "--annotation",
        s(&ann),
    ]);
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let _ = object;

    // Read as scipy wrote them, the quaternions put the cameras elsewhere: nothing lifts onto
    // the truth (the convention is this test's construction, not a free choice).
    let wrong = tempfile::tempdir().unwrap();
    let o = import(dir, wrong.path(), &["--quaternion-order", "as-written"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ds = mpao::pipeline::Dataset::open(wrong.path()).unwrap();
    if let Ok(items) = ds.objects(mpao::split::Splits::All) {
        for item in items {
            let obj = ds.load_object(item).unwrap();
            let best =
                fronts.iter().map(|f| (z_up(&f["corners"][0]) - obj.face[0]).norm()).fold(f64::INFINITY, f64::min);
            assert!(best > 0.05, "{}: {best} m from a true front", obj.id);
        }
    }
}

#[test]
fn import_reports_missing_scenes_and_bad_files_and_goes_on() {
    let dir = oracle_files();
    let out = tempfile::tempdir().unwrap();
    // An empty scene folder: every face reported, nothing lifted, exit 0.
    let empty = out.path().join("no-scenes");
    std::fs::create_dir_all(&empty).unwrap();
    let o = mpao(&[
        "import-scale",
        s(&dir.join("scale.json")),
        "--scenes-dict",
        s(&dir.join("scenes_dict.npy")),
        "--scene-dir",
        s(&empty),
        "--out",
        s(&out.path().join("a")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = json(&out.path().join("a/summary.json"));
    assert_eq!(summary["problems_count"], 16);
    assert!(summary["problems"][0]["problem"].as_str().unwrap().contains("no mesh of scene abcScene01"), "{summary}");
    assert_eq!(summary["annotations_written"], 16);
    // A scenes dict that is a depth image: named, exit 1, no dataset.
    let depth = out.path().join("not_a_dict.npy");
    mpao::io::npy::write_npy_f32(&depth, &[2, 2], &[0.0; 4]).unwrap();
    let o = mpao(&[
        "import-scale",
        s(&dir.join("scale.json")),
        "--scenes-dict",
        s(&depth),
        "--scene-dir",
        s(&dir.join("scenes")),
        "--out",
        s(&out.path().join("b")),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("not_a_dict.npy"), "{err}");
    assert!(!out.path().join("b/dataset.json").exists());
    // --scenes-dict without --scene-dir: a flag error.
    let o = mpao(&["import-scale", s(&dir.join("scale.json")), "--scenes-dict", s(&depth), "--out", s(out.path())]);
    assert_eq!(o.status.code(), Some(2));
    // A scene past --item-timeout (every scene: none renders in a microsecond): each of its
    // faces records why, the scene is left out of the dataset, the import goes on.
    let o = import(dir, &out.path().join("c"), &["--item-timeout", "0.000001"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = json(&out.path().join("c/summary.json"));
    assert_eq!(summary["release"]["timed_out_scenes"], serde_json::json!(["abcScene01"]), "{summary}");
    assert_eq!(summary["release"]["images_rendered"], 0, "given up before its first image");
    let problems = summary["problems"].as_array().unwrap();
    assert_eq!(problems.len(), 16);
    assert!(problems.iter().all(|p| p["problem"].as_str().unwrap().contains("took longer than")), "{summary}");
    assert!(mpao::io::dataset::load_manifest(&out.path().join("c")).unwrap().0.scenes.is_empty());
    let o = import(dir, &out.path().join("d"), &["--item-timeout", "-5"]);
    assert_eq!(o.status.code(), Some(2));
}

/// HM3D's `.basis.glb` files require a texture extension the gltf crate does not know: the
/// geometry still loads; a required geometry extension (compressed vertices) is named.
#[test]
fn scans_requiring_texture_extensions_load_and_geometry_extensions_are_named() {
    use mpao::io::scene_mesh::{Up, load_scene_mesh};
    let dir = oracle_files();
    let bytes = std::fs::read(dir.join("scene.glb")).unwrap();
    let (plain, _) = load_scene_mesh(&dir.join("scene.glb"), Up::Y).unwrap();
    let with = |ext: &str, name: &str| {
        let glb = gltf::binary::Glb::from_slice(&bytes).unwrap();
        let mut j: serde_json::Value = serde_json::from_slice(&glb.json).unwrap();
        j["extensionsUsed"] = serde_json::json!([ext]);
        j["extensionsRequired"] = serde_json::json!([ext]);
        let mut text = serde_json::to_vec(&j).unwrap();
        while !text.len().is_multiple_of(4) {
            text.push(b' ');
        }
        let out = gltf::binary::Glb {
            header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
            json: std::borrow::Cow::Owned(text),
            bin: glb.bin.clone(),
        };
        let p = dir.join(name);
        std::fs::write(&p, out.to_vec().unwrap()).unwrap();
        p
    };
    let (m, _) = load_scene_mesh(&with("KHR_texture_basisu", "basis.glb"), Up::Y).unwrap();
    assert_eq!((m.triangles.len(), m.positions), (plain.triangles.len(), plain.positions));
    let e = load_scene_mesh(&with("KHR_draco_mesh_compression", "draco.glb"), Up::Y).unwrap_err().to_string();
    assert!(e.contains("draco.glb") && e.contains("KHR_draco_mesh_compression"), "{e}");
}

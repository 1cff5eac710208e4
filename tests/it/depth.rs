//! Depth-image obstacles (`--obstacles depth`): what they hold against the scene they were
//! rendered from, labels that say what they were checked against, and `mpao compare`.

use mpao::candidates::GridSpec;
use mpao::collide::Obstacles;
use mpao::depth::{DEFAULT_VOXEL, DepthSpec};
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::math::Pose;
use nalgebra::{Point3, Vector3};
use parry3d::query::PointQuery;
use std::path::{Path, PathBuf};

use crate::common;
use common::{embedded, mpao, s};

#[test]
fn voxels_lie_on_the_seen_surfaces_and_not_on_the_part() {
    let root = embedded();
    let (scene, _) = load_scene(&root.join("kitchen_000/scene.obj"), Up::Z).unwrap();
    let obj = load_object(&root.join("kitchen_000/objects/kitchen_000_03_cabinet_door.json")).unwrap();
    let grid = GridSpec::default();
    let spec = DepthSpec { views: vec![0], size: 96, seed: 0, voxel: DEFAULT_VOXEL, unseen: mpao::depth::Unseen::Free };
    let d = spec.obstacles(&scene, &obj, &grid).unwrap();
    assert!(d.occupied() > 500, "{d:?}");
    // Every occupied voxel holds a point of the scene's surface: its centre is within half a
    // cube diagonal of a triangle (parry's projection, independent of the depth code).
    let hd = DEFAULT_VOXEL * 0.5 * 3f64.sqrt() + 1e-4;
    for c in d.occupied_centres() {
        let p = parry3d::math::Vector::new(c.x as f32, c.y as f32, c.z as f32);
        let proj = scene.collision().project_local_point(p, false);
        assert!((proj.point - p).length() as f64 <= hd, "voxel at {c:?} is off the surface");
    }
    // The part is not an obstacle (it is simulated): the face centre and the handle are free.
    let ball = parry3d::shape::Ball::new(0.005);
    for p in [obj.center(), obj.handle.point] {
        assert!(d.contact(&Pose::translation(p.x, p.y, p.z), &ball).is_none(), "{p:?}");
    }
    // A wall point beside the part that the camera sees is one.
    let (toward, right) = GridSpec::directions(&obj);
    let beside = obj.center() + right * (obj.width() / 2.0 + 0.15);
    let hit = scene.first_hit(beside + toward * 0.5, -toward, 1.0).map(|(t, _, _)| beside + toward * (0.5 - t));
    let wall = hit.expect("something beside the door");
    let b = parry3d::shape::Ball::new(0.01);
    assert!(d.contact(&Pose::translation(wall.x, wall.y, wall.z), &b).is_some(), "{wall:?}");
    // The upward rays of base placement see the floor from above as facing up.
    let (t, n) = d.ray_hit(Point3::new(beside.x, beside.y, 0.3) + toward * 0.8, -Vector3::z(), 1.0).unwrap();
    assert!((t - 0.29).abs() < 0.011, "{t}");
    assert!(n.z > 0.9, "{n:?}");
}

/// What the modes of `Unseen` make of space the camera did not see, against the scene's own ray
/// caster (parry, not the depth image): random points of the workspace at least 6 cm from every
/// surface and from the part are classified by rays from the eye through a 5 cm ring around
/// them — all clear: seen free; all blocked 6 cm before them: occluded — or by their
/// projection: 5 cm outside the image. (A clear ray that meets no surface at all, for want of a
/// ceiling, is free along its length.)
#[test]
fn unseen_space_is_what_the_mode_says_it_is() {
    use mpao::depth::{Unseen, workspace};
    use rand::{Rng, SeedableRng};
    let root = embedded();
    let (scene, _) = load_scene(&root.join("kitchen_000/scene.obj"), Up::Z).unwrap();
    let obj = load_object(&root.join("kitchen_000/objects/kitchen_000_03_cabinet_door.json")).unwrap();
    let grid = GridSpec::default();
    let size = 224;
    let make = |unseen| {
        let spec = DepthSpec { views: vec![0], size, seed: 0, voxel: DEFAULT_VOXEL, unseen };
        spec.obstacles(&scene, &obj, &grid).unwrap()
    };
    let modes = [make(Unseen::Free), make(Unseen::Occluded), make(Unseen::Unknown)];
    assert_eq!(modes[0].unseen, 0);
    assert!(modes[1].unseen > 10_000 && modes[2].unseen > modes[1].unseen, "{modes:?}");
    // The part is simulated, in every mode: its handle and face centre are free.
    let ball = parry3d::shape::Ball::new(0.005);
    for o in &modes {
        for p in [obj.center(), obj.handle.point] {
            assert!(o.contact(&Pose::translation(p.x, p.y, p.z), &ball).is_none(), "{p:?} in {o:?}");
        }
    }
    // The floor view looks from view 0's eye down at the floor 0.8 m in front of the handle.
    let (v0, fl) = (
        mpao::render::view_spec(&scene, &obj, 0, 0),
        mpao::render::view_spec(&scene, &obj, mpao::render::FLOOR_VIEW, 0),
    );
    assert_eq!(v0.eye, fl.eye);
    let t = Point3::from(fl.target);
    let under = Point3::new(obj.handle.point.x, obj.handle.point.y, 0.0);
    assert!(t.z.abs() < 1e-12 && ((t - under).norm() - 0.8).abs() < 1e-9, "{t:?}");
    assert!((t - under).dot(&obj.normal()) > 0.79, "in front of the face: {t:?}");
    let cam = mpao::render::render_view(&scene, &obj, 0, 0, size).1.camera;
    let eye = Point3::from(cam.pose.translation.vector);
    let (lo, hi) = workspace(&grid, &obj);
    let (plo, phi) = mpao::scene::part_region_bounds(&obj);
    let ball = parry3d::shape::Ball::new(0.002);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut seen = [0usize; 3]; // free, occluded, outside
    for _ in 0..20_000 {
        let p = Point3::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y), rng.random_range(0.0..hi.z));
        let near_part = (0..3).all(|k| p[k] > plo[k] - 0.06 && p[k] < phi[k] + 0.06);
        let q = parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32);
        if near_part || (scene.collision().distance_to_local_point(q, true) as f64) < 0.06 {
            continue;
        }
        let to = p - eye;
        let (a, b) = (to.cross(&Vector3::z()).normalize(), to.cross(&to.cross(&Vector3::z())).normalize());
        let ring: Vec<Point3<f64>> = (0..8)
            .map(|k| k as f64 * std::f64::consts::FRAC_PI_4)
            .map(|t| p + (a * t.cos() + b * t.sin()) * 0.05)
            .collect();
        let blocked = |t: &Point3<f64>, before: f64| {
            let d = t - eye;
            scene.first_hit(eye, d.normalize(), d.norm() - before).is_some()
        };
        let (w, h) = (cam.width as f64, cam.height as f64);
        let outside = match cam.project(&p) {
            None => true,
            Some((u, v, z)) => {
                let m = cam.fx * 0.05 / z + 1.0;
                u < -m || v < -m || u > w + m || v > h + m
            }
        };
        let inside = cam.project(&p).is_some_and(|(u, v, z)| {
            let m = cam.fx * 0.05 / z + 1.0;
            z > 0.3 && u > m && v > m && u < w - m && v < h - m
        });
        let class = if outside {
            2
        } else if inside && ring.iter().chain([&p]).all(|t| !blocked(t, 0.0)) {
            0
        } else if inside && ring.iter().chain([&p]).all(|t| blocked(t, 0.06)) {
            1
        } else {
            continue;
        };
        seen[class] += 1;
        let touch: Vec<bool> =
            modes.iter().map(|o| o.contact(&Pose::translation(p.x, p.y, p.z), &ball).is_some()).collect();
        let want = match class {
            0 => [false, false, false],
            1 => [false, true, true],
            _ => [false, false, true],
        };
        assert_eq!(touch, want, "point {p:?} (class {class}; free, occluded, unknown)");
    }
    assert!(seen.iter().all(|&n| n > 200), "{seen:?}");
}

/// A one-scene dataset with two of the embedded kitchen's objects, split "test".
fn tiny_dataset(dir: &Path) -> PathBuf {
    common::kitchen_000_dataset(dir, &["kitchen_000_02_drawer", "kitchen_000_03_cabinet_door"])
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn depth_labels_say_what_they_were_checked_against_and_compare_counts_the_differences() {
    let dir = tempfile::tempdir().unwrap();
    let ds = tiny_dataset(dir.path());
    let grid = ["--grid-rows", "6", "--grid-cols", "8", "--heights", "0.5,1.0"];
    let (full, depth) = (dir.path().join("full"), dir.path().join("depth"));
    for (out, extra) in [(&full, None), (&depth, Some("depth"))] {
        let mut a = vec!["label", "--dataset", s(&ds), "--split", "test", "--format", "json", "--out", s(out)];
        a.extend(grid);
        if let Some(x) = extra {
            a.extend(["--obstacles", x]);
        }
        let o = mpao(&a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let lf = |dir: &Path, o: &str| json(&dir.join("kitchen_000").join(format!("{o}.labels.json")));
    let (door_full, door_depth) = (lf(&full, "kitchen_000_03_cabinet_door"), lf(&depth, "kitchen_000_03_cabinet_door"));
    assert!(door_full.get("obstacles").is_none(), "full-scene labels keep the old format");
    assert_eq!(door_depth["obstacles"], "depth:0+floor@224px/0.02m/unknown");

    // The comparison, re-counted here from the two label files.
    let cmp = dir.path().join("cmp.json");
    let mut a = vec!["compare", "--dataset", s(&ds), "--reference", s(&full), "--labels", s(&depth)];
    a.extend(["--scorer", "random", "--out", s(&cmp), "--obstacles", "depth"]);
    a.extend(grid);
    let o = mpao(&a);
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let c = json(&cmp);
    let (mut fp, mut fn_) = (0u64, 0u64);
    for obj in ["kitchen_000_02_drawer", "kitchen_000_03_cabinet_door"] {
        let (r, t) = (lf(&full, obj), lf(&depth, obj));
        let ok = |l: &serde_json::Value| -> Vec<bool> {
            l["candidates"].as_array().unwrap().iter().map(|c| c["success"].as_bool().unwrap()).collect()
        };
        let (r, t) = (ok(&r), ok(&t));
        assert_eq!(r.len(), 6 * 8 * 2 * 10);
        let this_fp = r.iter().zip(&t).filter(|(r, t)| **t && !**r).count() as u64;
        let this_fn = r.iter().zip(&t).filter(|(r, t)| !**t && **r).count() as u64;
        let rec = c["objects"].as_array().unwrap().iter().find(|x| x["object"] == obj).unwrap();
        assert_eq!(rec["diff"]["false_feasible"], this_fp, "{obj}");
        assert_eq!(rec["diff"]["false_infeasible"], this_fn, "{obj}");
        assert_eq!(rec["diff"]["test_feasible"], t.iter().filter(|x| **x).count() as u64, "{obj}");
        fp += this_fp;
        fn_ += this_fn;
    }
    let all = c["types"].as_array().unwrap().iter().find(|t| t["type"] == "all").unwrap();
    assert_eq!(all["candidates"]["false_feasible"], fp);
    assert_eq!(all["candidates"]["false_infeasible"], fn_);
    assert_eq!(all["objects"], 2);

    // A search against depth obstacles refuses full-scene labels, naming both settings.
    let scene = ds.join("kitchen_000/scene.obj");
    let object = ds.join("kitchen_000/objects/kitchen_000_03_cabinet_door.json");
    let labels = full.join("kitchen_000/kitchen_000_03_cabinet_door.labels.json");
    let mut a = vec!["search", "--scene", s(&scene), "--object", s(&object), "--scorer", "labels"];
    a.extend(["--labels", s(&labels), "--obstacles", "depth"]);
    a.extend(grid);
    let o = mpao(&a);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("'full'") && err.contains("depth:0"), "{err}");
    // Malformed settings are command-line mistakes.
    for bad in ["depth:", "depth:x", "voxels", "depth:0+"] {
        let o = mpao(&[
            "label",
            "--scene",
            s(&scene),
            "--object",
            s(&object),
            "--out",
            "x.labels.json",
            "--obstacles",
            bad,
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.code() == Some(2) && err.contains("--obstacles"), "{bad}: {err}");
    }
}

/// A `Problem` with `--obstacles depth` checks against the depth voxels, as labelling does: its
/// checker's outcomes equal the labels made against depth, and differ from those against the
/// full scene (the cabinet door has candidates the two disagree on).
#[test]
fn a_problem_checks_against_its_depth_obstacles() {
    use mpao::pipeline::{Decode, prepare};
    let ds = embedded();
    let (scene, object) =
        (ds.join("kitchen_000/scene.obj"), ds.join("kitchen_000/objects/kitchen_000_03_cabinet_door.json"));
    let full = Decode::preset(Default::default());
    let mut depth = full.clone();
    depth.obstacles =
        mpao::depth::ObstacleSource::from_flag("depth", 224, DEFAULT_VOXEL, mpao::depth::Unseen::Unknown).unwrap();
    let p = prepare(&scene, &object, Up::Z).unwrap();
    let robots: std::sync::Arc<[_]> = full.robots().unwrap().into();
    let labels = |d: &Decode| d.label(&p.obj, &p.scene, &p.stat, &robots).unwrap().into_outcomes();
    let (by_full, by_depth) = (labels(&full), labels(&depth));
    assert_ne!(by_full, by_depth, "the door's labels against depth and the full scene differ somewhere");
    let problem = mpao::problem::Problem::new(&depth, &p.scene, p.stat, p.obj, robots).unwrap();
    assert!(problem.depth_drawing().is_some());
    assert_eq!(mpao::labels::label_all(problem.checker()), by_depth);
}

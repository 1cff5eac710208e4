//! `mpao import-scale`: the paper's Scale annotation files → one `mpao.annotation` file per
//! face with a handle and a summary; where the images' cameras and depth are known, the lifted
//! `mpao.object` files. Two ways to know them: `--cameras` (a camera and a depth image per image
//! name, made by the user), or `--scenes-dict` with `--scene-dir` (the release's own camera
//! poses, and the HM3D scene meshes to render each image's depth from): then every face is
//! lifted, the same part seen in several images merged, splits assigned, quality checks run, and
//! an `mpao.dataset` written. Bad tasks, faces, images, scenes and lifts are reported and
//! skipped; the import goes on.

use super::object_progress;
use mpao::Exit;
use mpao::io::annotation::{AnnotationFile, CameraFile};
use mpao::io::dataset::SceneEntry;
use mpao::io::npy::write_npy_f32;
use mpao::io::object::to_file;
use mpao::io::scale::{Task, match_handles, parse_scale, scene_of};
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::io::{check_format, read_json, write_atomic, write_json};
use mpao::lift::{Annotation2d, LiftReport, lift};
use mpao::object::ArticulatedObject;
use mpao::quality::{Verdict, check_object, overall};
use mpao::release::{ImageName, QuaternionOrder, ScenePose, camera, parse_image_name, same_parts};
use mpao::render::Camera;
use mpao::split::Split;
use mpao::{Error, Result};
use serde_json::{Value, json};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scale task lists (`scale_annotations_*.json`).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Cameras and depth images per image file name (`mpao.cameras`, see docs/formats.md).
    #[arg(long, conflicts_with = "scenes_dict")]
    pub cameras: Option<PathBuf>,
    /// The release's `scenes_dict.npy` (camera poses per scene): render every image's depth
    /// from its scene mesh in --scene-dir and write an `mpao.dataset`.
    #[arg(long, requires = "scene_dir")]
    pub scenes_dict: Option<PathBuf>,
    /// Folder of the scene meshes (HM3D GLB, y up): `<scene>.glb`, `<scene>.basis.glb`, or either
    /// inside a folder named `<scene>` or `<number>-<scene>`.
    #[arg(long, requires = "scenes_dict")]
    pub scene_dir: Option<PathBuf>,
    /// The release's `train_val_test_split.npy` (without it every scene is in `test`).
    #[arg(long, requires = "scenes_dict")]
    pub split: Option<PathBuf>,
    /// Only these scenes (comma-separated).
    #[arg(long, value_delimiter = ',', requires = "scenes_dict")]
    pub scenes: Option<Vec<String>>,
    /// Also write each rendered image (PNG, depth .npy, `mpao.views`) under `DIR/views/`, to look
    /// at with `mpao inspect --view` or check with `mpao check --view` (14 MB of depth each).
    #[arg(long, requires = "scenes_dict")]
    pub write_views: bool,
    /// How the release's quaternions become camera rotations: `w-first` (as Habitat read them;
    /// the release's images) or `as-written` (scipy's x, y, z, w; cameras upside down), for
    /// checking the convention on a first scene.
    #[arg(long, default_value = "w-first", requires = "scenes_dict")]
    pub quaternion_order: Order,
    /// Seconds one scene may take (its mesh read, images rendered, faces lifted): one past it
    /// is recorded in summary.json and left out of the dataset, and the import goes on.
    #[arg(long, default_value_t = 300.0, value_parser = super::positive_seconds, requires = "scenes_dict")]
    pub item_timeout: f64,
    /// Folder of the annotations, summary.json and (with --scenes-dict) the dataset.
    #[arg(long)]
    pub out: PathBuf,
    /// Image size the annotations were made on (px; the release's renders are 1920 × 1920).
    #[arg(long, default_value_t = 1920, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(1..))]
    pub width: u32,
    /// Image height the annotations were made on (px).
    #[arg(long, default_value_t = 1920, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(1..))]
    pub height: u32,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Order {
    WFirst,
    AsWritten,
}

/// Where the images' cameras come from.
pub enum Views {
    None,
    Cameras(PathBuf),
    Release {
        scenes_dict: PathBuf,
        scene_dir: PathBuf,
        split: Option<PathBuf>,
        only: Option<BTreeSet<String>>,
        write_views: bool,
        order: QuaternionOrder,
        /// Per scene.
        item_timeout: std::time::Duration,
    },
}

pub struct Config {
    pub files: Vec<PathBuf>,
    pub views: Views,
    pub out: PathBuf,
    pub width: u32,
    pub height: u32,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let views = match (self.cameras, self.scenes_dict, self.scene_dir) {
            (Some(c), _, _) => Views::Cameras(c),
            (None, Some(scenes_dict), Some(scene_dir)) => {
                if self.width != self.height {
                    return Err(Error::flag("--scenes-dict: the release's images are square (--width = --height)"));
                }
                Views::Release {
                    scenes_dict,
                    scene_dir,
                    split: self.split,
                    only: self.scenes.map(|v| v.into_iter().collect()),
                    write_views: self.write_views,
                    order: match self.quaternion_order {
                        Order::WFirst => QuaternionOrder::WFirst,
                        Order::AsWritten => QuaternionOrder::AsWritten,
                    },
                    item_timeout: std::time::Duration::from_secs_f64(self.item_timeout),
                }
            }
            _ => Views::None,
        };
        Ok(Config { files: self.files, views, out: self.out, width: self.width, height: self.height })
    }
}

/// `mpao.cameras` v1: per image file name, its camera (as in `mpao.views`) and depth image
/// (.npy, relative to the cameras file).
#[derive(serde::Deserialize)]
struct CamerasFile {
    format: String,
    version: u32,
    images: BTreeMap<String, CameraFile>,
}

/// One face with its handle, ready to lift.
struct Part {
    file: usize,
    task: usize,
    image: String,
    face: String,
    ann: Annotation2d,
    /// Where its annotation was written.
    dir: PathBuf,
}

/// The problems of an import, each with where it was met.
#[derive(Default)]
struct Problems(Vec<Value>);

impl Problems {
    fn at(&mut self, file: Option<usize>, task: Option<usize>, image: Option<&str>, face: Option<&str>, msg: String) {
        let mut v = json!({ "problem": msg });
        for (k, x) in [("file", file.map(Value::from)), ("task", task.map(Value::from))] {
            if let Some(x) = x {
                v[k] = x;
            }
        }
        for (k, x) in [("image", image), ("face", face)] {
            if let Some(x) = x {
                v[k] = x.into();
            }
        }
        self.0.push(v);
    }

    fn part(&mut self, p: &Part, msg: String) {
        self.at(Some(p.file), Some(p.task), Some(&p.image), Some(&p.face), msg)
    }
}

pub fn run(c: &Config) -> Result<Exit> {
    std::fs::create_dir_all(&c.out).map_err(|e| Error::io(&c.out, e))?;
    let mut problems = Problems::default();
    let (mut listed, mut unreadable, mut faces, mut handles) = (0, 0, 0, 0);
    let mut without_handle = Vec::new();
    let mut unmatched = Vec::new();
    let mut images = BTreeSet::new();
    let mut parts = Vec::new();
    for (fi, file) in c.files.iter().enumerate() {
        let parsed = parse_scale(file, c.width as f64, c.height as f64)?;
        listed += parsed.listed;
        unreadable += parsed.unreadable();
        for p in &parsed.problems {
            problems.at(Some(fi), Some(p.task), p.filename.as_deref(), None, p.message.clone());
            if let (Some(a), Some(last)) = (&p.annotation, problems.0.last_mut()) {
                last["annotation"] = a.as_str().into();
            }
        }
        for t in &parsed.tasks {
            images.insert(t.filename.clone());
            faces += t.faces.len();
            handles += t.handles.len();
            annotations(c, fi, t, &mut parts, &mut without_handle, &mut unmatched)?;
        }
    }
    let written = parts.len();
    let mut summary = json!({
        "format": "mpao.scale_import", "version": 2, "sources": c.files,
        "tasks": listed, "unreadable_tasks": unreadable, "images": images.len(), "faces": faces, "handles": handles,
        "annotations_written": written, "faces_without_handle": without_handle.len(),
        "unmatched_handles": unmatched.len(), "lifted": 0,
    });
    let mut tail = String::new();
    match &c.views {
        Views::None => {}
        Views::Cameras(cams) => {
            let lifted = lift_with_cameras(c, cams, &parts, &mut problems)?;
            summary["lifted"] = lifted.into();
            tail = format!("; {lifted} lifted");
        }
        Views::Release { .. } => {
            let r = import_release(c, &parts, &mut problems)?;
            tail = format!(
                "; {} images rendered in {:.0} s, {} faces lifted ({} refused), {} parts in {} scenes ({} failing a quality check) -> {}",
                r["images_rendered"],
                r["render_seconds"].as_f64().unwrap_or(0.0),
                r["lifted"],
                r["refused"],
                r["objects"],
                r["scenes"],
                r["quality_failed"],
                c.out.join(mpao::io::dataset::MANIFEST).display()
            );
            summary["lifted"] = r["lifted"].clone();
            summary["release"] = r;
        }
    }
    summary["problems_count"] = problems.0.len().into();
    summary["problems"] = Value::Array(problems.0.clone());
    summary["without_handle"] = Value::Array(without_handle.clone());
    summary["unmatched"] = Value::Array(unmatched.clone());
    write_json(&c.out.join("summary.json"), &summary)?;
    println!(
        "{listed} tasks ({unreadable} unreadable; {} images): {faces} faces, {handles} handles; {written} annotations written, {} faces without handle, {} handles matching no face{tail}; {} problems -> {}",
        images.len(),
        without_handle.len(),
        unmatched.len(),
        problems.0.len(),
        c.out.join("summary.json").display()
    );
    Ok(Exit::Ok)
}

/// One task's faces with a handle, as annotation files under `DIR/<image stem>/`.
fn annotations(
    c: &Config,
    file: usize,
    t: &Task,
    parts: &mut Vec<Part>,
    without_handle: &mut Vec<Value>,
    unmatched: &mut Vec<Value>,
) -> Result<()> {
    let quads: Vec<_> = t.faces.iter().map(|(_, q)| *q).collect();
    let lines: Vec<_> = t.handles.iter().map(|(_, l)| *l).collect();
    let owner = match_handles(&quads, &lines);
    // File names come from the task's image name: kept to plain characters, so a name such as
    // `..` or `/x` cannot write outside --out (real names are unchanged).
    let stem = mpao::environment::file_safe(
        Path::new(&t.filename).file_stem().and_then(|s| s.to_str()).unwrap_or(&t.filename),
    );
    for (h, o) in owner.iter().enumerate() {
        if o.is_none() {
            unmatched.push(json!({"image": t.filename, "handle": t.handles[h].0}));
        }
    }
    for (k, (uuid, quad)) in t.faces.iter().enumerate() {
        let Some(h) = owner.iter().position(|o| *o == Some(k)) else {
            without_handle.push(json!({"image": t.filename, "face": uuid}));
            continue;
        };
        let id = format!("{stem}_f{k}");
        let ann = Annotation2d {
            id: id.clone(),
            scene: scene_of(&t.filename),
            face: *quad,
            handle: t.handles[h].1,
            articulation: None,
            category: None,
        };
        let f = AnnotationFile {
            format: mpao::io::annotation::FORMAT.into(),
            version: mpao::io::annotation::VERSION,
            image: Some(t.filename.clone()),
            width: c.width,
            height: c.height,
            part: ann.clone(),
            detection: None,
        };
        let dir = c.out.join(&stem);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        write_json(&dir.join(format!("{id}.annotation.json")), &f)?;
        parts.push(Part { file, task: t.index, image: t.filename.clone(), face: uuid.clone(), ann, dir });
    }
    Ok(())
}

/// Lifts one part; the object checked by the object format's own validation.
fn lift_part(cam: &Camera, depth: &[f32], p: &Part) -> Result<(ArticulatedObject, LiftReport)> {
    let (obj, rep) = lift(cam, depth, &p.ann)?;
    if let Some(why) = rep.refused {
        return Err(Error::geometry(format!("annotation {}", p.ann.id), format!("refused, {why}")));
    }
    mpao::io::object::validate(&to_file(&obj), &p.dir.join(format!("{}.object.json", p.ann.id)))?;
    Ok((obj, rep))
}

/// `--cameras`: each part lifted with its image's camera and depth, written beside its
/// annotation. Returns how many were lifted.
fn lift_with_cameras(c: &Config, cams: &Path, parts: &[Part], problems: &mut Problems) -> Result<usize> {
    let f: CamerasFile = read_json(cams)?;
    check_format(cams, &f.format, f.version, "mpao.cameras", 1)?;
    let mut views: BTreeMap<&str, Option<(Camera, Vec<f32>)>> = BTreeMap::new();
    let mut lifted = 0;
    for p in parts {
        let Some(cf) = f.images.get(&p.image) else { continue };
        let view = views.entry(&p.image).or_insert_with(|| match load_view(cams, cf) {
            Ok(v) => Some(v),
            Err(e) => {
                problems.at(Some(p.file), Some(p.task), Some(&p.image), None, e.to_string());
                None
            }
        });
        let Some((cam, depth)) = view else { continue };
        if (cam.width, cam.height) != (c.width, c.height) {
            problems
                .part(p, format!("camera of {} × {} px for a {} × {} image", cam.width, cam.height, c.width, c.height));
            continue;
        }
        match lift_part(cam, depth, p) {
            Ok((obj, rep)) => {
                write_json(&p.dir.join(format!("{}.object.json", p.ann.id)), &to_file(&obj))?;
                write_json(&p.dir.join(format!("{}.lift.json", p.ann.id)), &rep)?;
                lifted += 1;
            }
            Err(e) => problems.part(p, format!("lift: {e}")),
        }
    }
    Ok(lifted)
}

fn load_view(cams: &Path, cf: &CameraFile) -> Result<(Camera, Vec<f32>)> {
    let cam = cf.camera(cams)?;
    let rel = cf.depth.as_ref().ok_or_else(|| Error::invalid(cams, "depth", "no depth image for this camera"))?;
    let depth = mpao::io::annotation::read_depth(&cams.parent().unwrap_or(Path::new(".")).join(rel), &cam)?;
    Ok((cam, depth))
}

/// The scene mesh of `scene` in `dir`: the first of `<scene>.glb`, `<scene>.basis.glb`, and the
/// same inside `<scene>/` or a folder ending in `-<scene>` (HM3D's `00800-<scene>/`).
pub fn find_scene_mesh(dir: &Path, scene: &str) -> Option<PathBuf> {
    let names = [format!("{scene}.glb"), format!("{scene}.basis.glb")];
    let mut folders = vec![dir.to_path_buf(), dir.join(scene)];
    if let Ok(rd) = std::fs::read_dir(dir) {
        let mut more: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.is_dir() && p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.ends_with(&format!("-{scene}")))
            })
            .collect();
        more.sort();
        folders.extend(more);
    }
    folders.iter().flat_map(|f| names.iter().map(move |n| f.join(n))).find(|p| p.is_file())
}

/// `--scenes-dict`: per scene, its images rendered from the mesh at the release's cameras, its
/// faces lifted, the same part from several images merged (the sighting with the most face
/// pixels on its plane kept), quality-checked, and written as an `mpao.dataset`. Returns the
/// summary's `release` section.
fn import_release(c: &Config, parts: &[Part], problems: &mut Problems) -> Result<Value> {
    let Views::Release { scenes_dict, scene_dir, split, only, write_views, order, item_timeout } = &c.views else {
        unreachable!("import_release without --scenes-dict")
    };
    let poses = mpao::io::pickle::read_scenes_dict(scenes_dict)?;
    let splits = split.as_deref().map(mpao::io::pickle::read_split).transpose()?;
    // Parts per scene, then per image.
    // Per scene, per image: its name's band and rotation, and its parts.
    type Images<'a> = BTreeMap<String, (ImageName, Vec<&'a Part>)>;
    let mut by_scene: BTreeMap<String, Images> = BTreeMap::new();
    for p in parts {
        let Some(name) = parse_image_name(&p.image) else {
            problems.part(p, "image name is not <scene>_<top|cent|bot>_<k>.png: no camera".into());
            continue;
        };
        if only.as_ref().is_some_and(|o| !o.contains(&name.scene)) {
            continue;
        }
        let scene = name.scene.clone();
        by_scene.entry(scene).or_default().entry(p.image.clone()).or_insert_with(|| (name, Vec::new())).1.push(p);
    }
    let root = std::path::absolute(&c.out).map_err(|e| Error::io(&c.out, e))?;
    let mut entries: Vec<SceneEntry> = Vec::new();
    let mut per_scene = Vec::new();
    let (mut rendered, mut lifted_n, mut refused, mut objects_n, mut quality_failed) = (0, 0, 0, 0, 0);
    let mut render_secs = 0.0;
    let mut timed_out = Vec::new();
    let bar = object_progress(by_scene.values().map(BTreeMap::len).sum());
    'scenes: for (scene_name, imgs) in &by_scene {
        let deadline = mpao::error::Deadline::after(*item_timeout);
        let n_parts: usize = imgs.values().map(|(_, ps)| ps.len()).sum();
        let scene_problem = |problems: &mut Problems, msg: String| {
            for (_, ps) in imgs.values() {
                for p in ps {
                    problems.part(p, msg.clone());
                }
            }
        };
        if mpao::environment::file_safe(scene_name) != *scene_name {
            scene_problem(problems, format!("scene name '{scene_name}' is not a plain file name: left out"));
            bar.inc(imgs.len() as u64);
            continue;
        }
        let Some(pose) = poses.get(scene_name) else {
            scene_problem(problems, format!("scene {scene_name} is not in {}", scenes_dict.display()));
            bar.inc(imgs.len() as u64);
            continue;
        };
        check_pose(pose, scene_name, problems);
        let Some(mesh) = find_scene_mesh(scene_dir, scene_name) else {
            scene_problem(problems, format!("no mesh of scene {scene_name} in {}", scene_dir.display()));
            bar.inc(imgs.len() as u64);
            continue;
        };
        bar.set_message(scene_name.clone());
        let scene = match load_scene(&mesh, Up::Y) {
            Ok((s, _)) => s,
            Err(e) => {
                scene_problem(problems, format!("scene mesh: {e}"));
                bar.inc(imgs.len() as u64);
                continue;
            }
        };
        let mut sightings: Vec<(ArticulatedObject, LiftReport, &Part)> = Vec::new();
        for (done, (image, (name, ps))) in imgs.iter().enumerate() {
            if deadline.passed() {
                // Each of the scene's faces records why; the scene is left out.
                scene_problem(problems, deadline.error(&format!("importing scene {scene_name}")).to_string());
                timed_out.push(scene_name.clone());
                bar.inc((imgs.len() - done) as u64);
                continue 'scenes;
            }
            let cam = camera(pose, name.band, name.k, c.width, *order);
            let t = Instant::now();
            // Nothing to mark: the eye itself projects nowhere.
            let eye = nalgebra::Point3::from(cam.pose.translation.vector);
            let view = mpao::render::render(&scene, &cam, &eye);
            render_secs += t.elapsed().as_secs_f64();
            rendered += 1;
            if *write_views {
                write_view(&c.out, image, &view)?;
            }
            for p in ps {
                match lift_part(&cam, &view.depth, p) {
                    Ok((obj, rep)) => {
                        write_json(&p.dir.join(format!("{}.lift.json", p.ann.id)), &rep)?;
                        lifted_n += 1;
                        sightings.push((obj, rep, p));
                    }
                    Err(e) => {
                        refused += 1;
                        problems.part(p, format!("lift: {e}"));
                    }
                }
            }
            bar.inc(1);
        }
        // One part per group of sightings.
        let objs: Vec<&ArticulatedObject> = sightings.iter().map(|s| &s.0).collect();
        let mut ids = Vec::new();
        let mut objects = Vec::new();
        let mut failed_here = Vec::new();
        let groups = same_parts(&objs);
        for g in &groups {
            let best = *g.iter().max_by_key(|&&i| (sightings[i].1.inliers, std::cmp::Reverse(i))).expect("non-empty");
            let (obj, _, p) = &sightings[best];
            let mut obj = obj.clone();
            obj.scene = scene_name.clone();
            let rel = format!("{scene_name}/objects/{}.json", obj.id);
            write_json(&c.out.join(&rel), &to_file(&obj))?;
            let checks = match scene.without_part(&obj) {
                Ok(stat) => check_object(&obj, &scene, &stat),
                Err(e) => {
                    problems.part(p, format!("object {}: {e}", obj.id));
                    Vec::new()
                }
            };
            if overall(&checks) == Verdict::Fail {
                quality_failed += 1;
                let names: Vec<&str> = checks.iter().filter(|k| k.verdict == Verdict::Fail).map(|k| k.name).collect();
                failed_here.push(json!({"object": obj.id, "failed": names}));
                problems.part(p, format!("object {}: quality checks failed: {}", obj.id, names.join(", ")));
            }
            let merged: Vec<&str> = g.iter().map(|&i| sightings[i].2.ann.id.as_str()).collect();
            ids.push(json!({"object": obj.id, "sightings": merged}));
            objects.push(rel);
        }
        objects_n += groups.len();
        let split = match &splits {
            None => Split::Test,
            Some(m) => match m.get(scene_name) {
                Some(s) => *s,
                None => {
                    problems.at(
                        None,
                        None,
                        None,
                        None,
                        format!("scene {scene_name} is in no split of the split file: put in test"),
                    );
                    Split::Test
                }
            },
        };
        let mesh_abs = std::path::absolute(&mesh).map_err(|e| Error::io(&mesh, e))?;
        entries.push(SceneEntry {
            name: scene_name.clone(),
            kind: None,
            split,
            mesh: relative(&mesh_abs, &root),
            up: Some(Up::Y),
            objects,
            real: Vec::new(),
        });
        per_scene.push(json!({
            "scene": scene_name, "split": split, "mesh": mesh.display().to_string(), "images": imgs.len(),
            "faces": n_parts, "lifted": sightings.len(), "parts": groups.len(), "objects": ids, "quality_failed": failed_here,
        }));
    }
    bar.finish_and_clear();
    let generator = format!("mpao import-scale --scenes-dict {}", scenes_dict.display());
    mpao::io::dataset::write_manifest(&c.out, &generator, entries)?;
    Ok(json!({
        "scenes": per_scene.len(), "images_rendered": rendered, "render_seconds": render_secs,
        "lifted": lifted_n, "refused": refused, "objects": objects_n, "quality_failed": quality_failed,
        "timed_out_scenes": timed_out, "per_scene": per_scene,
    }))
}

/// `path` relative to `base` (both absolute), with `..` where needed; the absolute path when
/// they share no root.
fn relative(path: &Path, base: &Path) -> String {
    pathdiff::diff_paths(path, base).unwrap_or_else(|| path.to_path_buf()).to_string_lossy().replace('\\', "/")
}

/// A scene pose that differs from what the release's cameras assume is said, not refused.
fn check_pose(pose: &ScenePose, scene: &str, problems: &mut Problems) {
    let mut a = pose.vertical_angles.clone();
    a.sort_by(f64::total_cmp);
    let release = a.len() == 3 && a.iter().zip([-30.0, 0.0, 30.0]).all(|(x, y)| (x - y).abs() < 1e-6);
    if !a.is_empty() && !release {
        problems.at(
            None,
            None,
            None,
            None,
            format!(
                "scene {scene}: vertical_angles {:?} differ from the release's bands (−30°, 0°, +30°); the bands' pitches are used",
                pose.vertical_angles
            ),
        );
    }
}

/// One rendered image as `DIR/views/<stem>.{png,depth.npy,views.json}`.
fn write_view(out: &Path, image: &str, v: &mpao::render::View) -> Result<()> {
    let stem = mpao::environment::file_safe(Path::new(image).file_stem().and_then(|s| s.to_str()).unwrap_or(image));
    let dir = out.join("views");
    let (png, depth) = (dir.join(format!("{stem}.png")), dir.join(format!("{stem}.depth.npy")));
    mpao::io::create_parent(&png)?;
    write_atomic(&png, &mpao::io::annotation::view_png(v, &png)?)?;
    write_npy_f32(&depth, &[v.camera.height as u64, v.camera.width as u64], &v.depth)?;
    let cam = &v.camera;
    write_json(
        &dir.join(format!("{stem}.views.json")),
        &json!({
            "format": "mpao.views", "version": 1, "image": image,
            "conventions": "camera x right, y down, z forward; camera_to_world row-major 4x4 (mpao's z-up frame); depth: float32 metres along the camera z axis, 0 = no surface",
            "views": [{
                "index": 0, "rgb": format!("{stem}.png"), "depth": format!("{stem}.depth.npy"),
                "width": cam.width, "height": cam.height, "fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy,
                "camera_to_world": mpao::math::matrix_row_major(&cam.pose),
                "pixels_with_depth": v.depth.iter().filter(|d| **d > 0.0).count(),
            }],
        }),
    )
}

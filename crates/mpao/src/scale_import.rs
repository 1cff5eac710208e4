//! The paper's release import (`mpao import-scale`): its Scale annotation files → one
//! `mpao.annotation` file per face with a handle and a summary; where the images' cameras and
//! depth are known, the lifted `mpao.object` files. Two ways to know them: `--cameras` (a camera and a depth image per image
//! name, made by the user), or `--scenes-dict` with `--scene-dir` (the release's own camera
//! poses, and the HM3D scene meshes to render each image's depth from): then every face is
//! lifted, the same part seen in several images merged, splits assigned, quality checks run, and
//! an `mpao.dataset` written. Bad tasks, faces, images, scenes and lifts are reported and
//! skipped; the import goes on.
//!
//! It writes files and prints nothing; what it did is the summary it returns (and writes to
//! `summary.json`), how far it is what it tells a `Progress`.

use crate::Result;
use crate::error::Error;
use crate::io::annotation::{AnnotationFile, CameraFile};
use crate::io::dataset::SceneEntry;
use crate::io::object::to_file;
use crate::io::reports::{
    ImageFace, ImageHandle, MergedObject, QualityFailure, ReleaseImport, ReleaseScene, ScaleImportSummary, ScaleProblem,
};
use crate::io::scale::{Task, match_handles, parse_scale, scene_of};
use crate::io::scene_mesh::{Up, load_scene};
use crate::io::write_json;
use crate::lift::{Annotation2d, LiftReport, lift};
use crate::object::ArticulatedObject;
use crate::quality::{Verdict, check_object, overall};
use crate::release::{ImageName, QuaternionOrder, ScenePose, camera, parse_image_name, same_parts};
use crate::render::Camera;
use crate::split::Split;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How far a long import is: the command line draws it as a progress bar; `()` ignores it.
pub trait Progress {
    /// `total` steps to go (here: images).
    fn start(&self, _total: u64) {}
    /// What is being worked on.
    fn message(&self, _what: &str) {}
    /// `n` more steps done.
    fn advance(&self, _n: u64) {}
    /// All done (or given up).
    fn finish(&self) {}
}

impl Progress for () {}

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

/// What to import and where.
pub struct Request {
    pub files: Vec<PathBuf>,
    pub views: Views,
    pub out: PathBuf,
    pub width: u32,
    pub height: u32,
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
struct Problems(Vec<ScaleProblem>);

impl Problems {
    fn at(&mut self, file: Option<usize>, task: Option<usize>, image: Option<&str>, face: Option<&str>, msg: String) {
        self.0.push(ScaleProblem {
            file,
            task,
            image: image.map(String::from),
            face: face.map(String::from),
            annotation: None,
            problem: msg,
        });
    }

    fn part(&mut self, p: &Part, msg: String) {
        self.at(Some(p.file), Some(p.task), Some(&p.image), Some(&p.face), msg)
    }
}

/// Imports the task lists of `c` into `c.out` (annotations, lifted objects, with the release's
/// views a dataset) and writes `summary.json`; returns that summary (`mpao.scale_import` v2,
/// docs/formats.md). Problems with single tasks, faces, images and scenes are in it; an error
/// is what stops the whole import (an unreadable task list, a folder that cannot be written).
pub fn import(c: &Request, progress: &dyn Progress) -> Result<ScaleImportSummary> {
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
                last.annotation = Some(a.clone());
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
    let (lifted, release) = match &c.views {
        Views::None => (0, None),
        Views::Cameras(cams) => (lift_with_cameras(c, cams, &parts, &mut problems)?, None),
        Views::Release { .. } => {
            let r = import_release(c, &parts, &mut problems, progress)?;
            (r.lifted, Some(r))
        }
    };
    let summary = ScaleImportSummary {
        sources: c.files.iter().map(|f| f.display().to_string()).collect(),
        tasks: listed,
        unreadable_tasks: unreadable,
        images: images.len(),
        faces,
        handles,
        annotations_written: written,
        faces_without_handle: without_handle.len(),
        unmatched_handles: unmatched.len(),
        lifted,
        release,
        problems_count: problems.0.len(),
        problems: problems.0,
        without_handle,
        unmatched,
    };
    crate::io::format::write(&c.out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// One task's faces with a handle, as annotation files under `DIR/<image stem>/`.
fn annotations(
    c: &Request,
    file: usize,
    t: &Task,
    parts: &mut Vec<Part>,
    without_handle: &mut Vec<ImageFace>,
    unmatched: &mut Vec<ImageHandle>,
) -> Result<()> {
    let quads: Vec<_> = t.faces.iter().map(|(_, q)| *q).collect();
    let lines: Vec<_> = t.handles.iter().map(|(_, l)| *l).collect();
    let owner = match_handles(&quads, &lines);
    // File names come from the task's image name: kept to plain characters, so a name such as
    // `..` or `/x` cannot write outside --out (real names are unchanged).
    let stem = crate::environment::file_safe(
        Path::new(&t.filename).file_stem().and_then(|s| s.to_str()).unwrap_or(&t.filename),
    );
    for (h, o) in owner.iter().enumerate() {
        if o.is_none() {
            unmatched.push(ImageHandle { image: t.filename.clone(), handle: t.handles[h].0.clone() });
        }
    }
    for (k, (uuid, quad)) in t.faces.iter().enumerate() {
        let Some(h) = owner.iter().position(|o| *o == Some(k)) else {
            without_handle.push(ImageFace { image: t.filename.clone(), face: uuid.clone() });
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
            format: crate::io::annotation::FORMAT.into(),
            version: crate::io::annotation::VERSION,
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
    crate::io::object::validate(&to_file(&obj), &p.dir.join(format!("{}.object.json", p.ann.id)))?;
    Ok((obj, rep))
}

/// `--cameras`: each part lifted with its image's camera and depth, written beside its
/// annotation. Returns how many were lifted.
fn lift_with_cameras(c: &Request, cams: &Path, parts: &[Part], problems: &mut Problems) -> Result<usize> {
    let f: crate::io::annotation::CamerasFile = crate::io::format::read(cams)?;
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
    let depth = crate::io::annotation::read_depth(&cams.parent().unwrap_or(Path::new(".")).join(rel), &cam)?;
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
fn import_release(
    c: &Request,
    parts: &[Part],
    problems: &mut Problems,
    progress: &dyn Progress,
) -> Result<ReleaseImport> {
    let Views::Release { scenes_dict, scene_dir, split, only, write_views, order, item_timeout } = &c.views else {
        unreachable!("import_release without --scenes-dict")
    };
    let poses = crate::io::pickle::read_scenes_dict(scenes_dict)?;
    let splits = split.as_deref().map(crate::io::pickle::read_split).transpose()?;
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
    progress.start(by_scene.values().map(|i| i.len() as u64).sum());
    'scenes: for (scene_name, imgs) in &by_scene {
        let deadline = crate::error::Deadline::after(*item_timeout);
        let n_parts: usize = imgs.values().map(|(_, ps)| ps.len()).sum();
        let scene_problem = |problems: &mut Problems, msg: String| {
            for (_, ps) in imgs.values() {
                for p in ps {
                    problems.part(p, msg.clone());
                }
            }
        };
        if crate::environment::file_safe(scene_name) != *scene_name {
            scene_problem(problems, format!("scene name '{scene_name}' is not a plain file name: left out"));
            progress.advance(imgs.len() as u64);
            continue;
        }
        let Some(pose) = poses.get(scene_name) else {
            scene_problem(problems, format!("scene {scene_name} is not in {}", scenes_dict.display()));
            progress.advance(imgs.len() as u64);
            continue;
        };
        check_pose(pose, scene_name, problems);
        let Some(mesh) = find_scene_mesh(scene_dir, scene_name) else {
            scene_problem(problems, format!("no mesh of scene {scene_name} in {}", scene_dir.display()));
            progress.advance(imgs.len() as u64);
            continue;
        };
        progress.message(scene_name);
        let scene = match load_scene(&mesh, Up::Y) {
            Ok((s, _)) => s,
            Err(e) => {
                scene_problem(problems, format!("scene mesh: {e}"));
                progress.advance(imgs.len() as u64);
                continue;
            }
        };
        let mut sightings: Vec<(ArticulatedObject, LiftReport, &Part)> = Vec::new();
        for (done, (image, (name, ps))) in imgs.iter().enumerate() {
            if deadline.passed() {
                // Each of the scene's faces records why; the scene is left out.
                scene_problem(problems, deadline.error(&format!("importing scene {scene_name}")).to_string());
                timed_out.push(scene_name.clone());
                progress.advance((imgs.len() - done) as u64);
                continue 'scenes;
            }
            let cam = camera(pose, name.band, name.k, c.width, *order);
            let t = Instant::now();
            // Nothing to mark: the eye itself projects nowhere.
            let eye = nalgebra::Point3::from(cam.pose.translation.vector);
            let view = crate::render::render(&scene, &cam, &eye);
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
            progress.advance(1);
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
                failed_here.push(QualityFailure {
                    object: obj.id.clone(),
                    failed: names.iter().map(|n| n.to_string()).collect(),
                });
                problems.part(p, format!("object {}: quality checks failed: {}", obj.id, names.join(", ")));
            }
            let merged: Vec<&str> = g.iter().map(|&i| sightings[i].2.ann.id.as_str()).collect();
            ids.push(MergedObject {
                object: obj.id.clone(),
                sightings: merged.iter().map(|n| n.to_string()).collect(),
            });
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
        per_scene.push(ReleaseScene {
            scene: scene_name.clone(),
            split,
            mesh: mesh.display().to_string(),
            images: imgs.len(),
            faces: n_parts,
            lifted: sightings.len(),
            parts: groups.len(),
            objects: ids,
            quality_failed: failed_here,
        });
    }
    progress.finish();
    let generator = format!("mpao import-scale --scenes-dict {}", scenes_dict.display());
    crate::io::dataset::write_manifest(&c.out, &generator, entries)?;
    Ok(ReleaseImport {
        scenes: per_scene.len(),
        images_rendered: rendered,
        render_seconds: render_secs,
        lifted: lifted_n,
        refused,
        objects: objects_n,
        quality_failed,
        timed_out_scenes: timed_out,
        per_scene,
    })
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
fn write_view(out: &Path, image: &str, v: &crate::render::View) -> Result<()> {
    let stem = crate::environment::file_safe(Path::new(image).file_stem().and_then(|s| s.to_str()).unwrap_or(image));
    let dir = out.join("views");
    let entry = crate::io::annotation::write_view_images(&dir, &stem, 0, None, v)?;
    let file = crate::io::annotation::ViewsFile {
        image: Some(image.to_string()),
        ..crate::io::annotation::ViewsFile::new(vec![entry])
    };
    write_json(&dir.join(format!("{stem}.views.json")), &file)
}

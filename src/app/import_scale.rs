//! `mpao import-scale`: the paper's Scale annotation files → one `mpao.annotation` file per
//! face with a handle, a summary, and — where the image's camera and depth are given — the
//! lifted `mpao.object` files. Bad tasks, faces and lifts are reported and skipped; the import
//! goes on.

use mpao::io::annotation::{AnnotationFile, CameraFile};
use mpao::io::npy::read_npy_f32;
use mpao::io::object::to_file;
use mpao::io::scale::{match_handles, parse_scale, scene_of};
use mpao::io::{check_format, read_json, write_json};
use mpao::lift::{Annotation2d, lift};
use mpao::{Error, Result};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// A Scale task list (`scale_annotations_*.json`).
    pub file: PathBuf,
    /// Cameras and depth images per image file name (`mpao.cameras`, see docs/formats.md).
    #[arg(long)]
    pub cameras: Option<PathBuf>,
    #[arg(long)]
    pub out: PathBuf,
    /// Image size the annotations were made on (px; the release's renders are 1920 × 1920).
    #[arg(long, default_value_t = 1920, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(1..))]
    pub width: u32,
    #[arg(long, default_value_t = 1920, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(1..))]
    pub height: u32,
}

/// `mpao.cameras` v1: per image file name, its camera (as in `mpao.views`) and depth image
/// (.npy, relative to the cameras file).
#[derive(serde::Deserialize)]
struct CamerasFile {
    format: String,
    version: u32,
    images: BTreeMap<String, CameraFile>,
}

pub fn run(c: &Config) -> Result<i32> {
    let parsed = parse_scale(&c.file, c.width as f64, c.height as f64)?;
    let (tasks, problems) = (&parsed.tasks, &parsed.problems);
    let cameras = match &c.cameras {
        Some(p) => {
            let f: CamerasFile = read_json(p)?;
            check_format(p, &f.format, f.version, "mpao.cameras", 1)?;
            Some((p.clone(), f.images))
        }
        None => None,
    };
    std::fs::create_dir_all(&c.out).map_err(|e| Error::io(&c.out, e))?;
    let mut problems: Vec<serde_json::Value> = problems
        .iter()
        .map(|p| json!({"task": p.task, "image": p.filename, "annotation": p.annotation, "problem": p.message}))
        .collect();
    let (mut faces, mut handles, mut written, mut lifted) = (0, 0, 0, 0);
    let mut without_handle = Vec::new();
    let mut unmatched = Vec::new();
    let mut images = std::collections::BTreeSet::new();
    for t in tasks {
        images.insert(t.filename.clone());
        faces += t.faces.len();
        handles += t.handles.len();
        let quads: Vec<_> = t.faces.iter().map(|(_, q)| *q).collect();
        let lines: Vec<_> = t.handles.iter().map(|(_, l)| *l).collect();
        let owner = match_handles(&quads, &lines);
        let stem = Path::new(&t.filename).file_stem().and_then(|s| s.to_str()).unwrap_or(&t.filename).to_string();
        // The image's camera and depth, when given.
        let view = cameras.as_ref().and_then(|(p, m)| m.get(&t.filename).map(|cf| (p, cf)));
        let view = match view {
            Some((p, cf)) => match load_view(p, cf) {
                Ok(v) => Some(v),
                Err(e) => {
                    problems.push(json!({"task": t.index, "image": t.filename, "problem": e.to_string()}));
                    None
                }
            },
            None => None,
        };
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
            let part = Annotation2d {
                id: id.clone(),
                scene: scene_of(&t.filename),
                face: *quad,
                handle: t.handles[h].1,
                articulation: None,
                category: None,
            };
            let file = AnnotationFile {
                format: mpao::io::annotation::FORMAT.into(),
                version: mpao::io::annotation::VERSION,
                image: Some(t.filename.clone()),
                width: c.width,
                height: c.height,
                part: part.clone(),
            };
            let dir = c.out.join(&stem);
            std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
            write_json(&dir.join(format!("{id}.annotation.json")), &file)?;
            written += 1;
            if let Some((cam, depth)) = &view {
                if (cam.width, cam.height) != (c.width, c.height) {
                    problems.push(json!({"task": t.index, "image": t.filename, "face": uuid,
                        "problem": format!("camera of {} × {} px for a {} × {} image", cam.width, cam.height, c.width, c.height)}));
                    continue;
                }
                let target = dir.join(format!("{id}.object.json"));
                match lift(cam, depth, &part).and_then(|(obj, rep)| {
                    let f = to_file(&obj);
                    mpao::io::object::validate(&f, &target)?;
                    Ok((f, rep))
                }) {
                    Ok((f, rep)) => {
                        write_json(&target, &f)?;
                        write_json(&dir.join(format!("{id}.lift.json")), &rep)?;
                        lifted += 1;
                    }
                    Err(e) => problems.push(
                        json!({"task": t.index, "image": t.filename, "face": uuid, "problem": format!("lift: {e}")}),
                    ),
                }
            }
        }
    }
    let summary = json!({
        "format": "mpao.scale_import", "version": 1, "source": c.file,
        "tasks": parsed.listed, "unreadable_tasks": parsed.unreadable(), "images": images.len(), "faces": faces, "handles": handles,
        "annotations_written": written, "faces_without_handle": without_handle.len(),
        "unmatched_handles": unmatched.len(), "lifted": lifted,
        "problems": problems, "without_handle": without_handle, "unmatched": unmatched,
    });
    write_json(&c.out.join("summary.json"), &summary)?;
    println!(
        "{} tasks ({} unreadable; {} images): {faces} faces, {handles} handles; {written} annotations written, {} faces without handle, {} handles matching no face; {lifted} lifted; {} problems -> {}",
        parsed.listed,
        parsed.unreadable(),
        images.len(),
        without_handle.len(),
        unmatched.len(),
        problems.len(),
        c.out.join("summary.json").display()
    );
    Ok(0)
}

fn load_view(cams: &Path, cf: &CameraFile) -> Result<(mpao::render::Camera, Vec<f32>)> {
    let cam = cf.camera(cams)?;
    let rel = cf.depth.as_ref().ok_or_else(|| Error::invalid(cams, "depth", "no depth image for this camera"))?;
    let path = cams.parent().unwrap_or(Path::new(".")).join(rel);
    let (shape, depth) = read_npy_f32(&path)?;
    if shape != [cam.height as u64, cam.width as u64] {
        return Err(Error::invalid(&path, "shape", format!("{shape:?} for a {} × {} camera", cam.width, cam.height)));
    }
    Ok((cam, depth))
}

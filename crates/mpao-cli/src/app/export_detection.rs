//! `mpao export-detection`: the face and handle detector's training data (`train/detector.py`):
//! per scene of a split, views of each of its objects (marker on that object's handle) rendered
//! at `--render` px and fitted to `--size` (`render::fit_view`, as `detect` fits a view), as one
//! float32 N × 4 × S × S `.npy` of input tensors (`render::input_tensor`), and the true parts
//! each view shows (`detect::targets`: corners, handle ends, family, marked) in
//! `mpao.detection_data` v1 (`index.json`).

use super::object_progress;
use mpao::Exit;
use mpao::detect::targets;
use mpao::io::format;
use mpao::io::npy::write_npy_f32;
use mpao::io::reports::{DetectionData, DetectionScene, DetectionView, SceneError};
use mpao::io::scene_mesh::Up;
use mpao::pipeline::{Dataset, Item, SceneCache};
use mpao::render::{fit_view, input_tensor, render_view};
use mpao::split::Splits;
use mpao::{Error, Result};
use std::path::PathBuf;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Split exported.
    #[arg(long, default_value = "train")]
    pub split: Splits,
    /// Views per object (view 0 straight in front, the others jittered: `render::view_spec`).
    #[arg(long, default_value_t = 2, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub views: usize,
    /// Side of the tensors (the model's input).
    #[arg(long, default_value_t = 256, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(8..=4096))]
    pub size: u32,
    /// Side the views are rendered at before they are fitted to --size.
    #[arg(long, default_value_t = 512, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(8..=8192))]
    pub render: u32,
    /// Seed of the views' cameras.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Up axis of the scene files.
    #[arg(long, default_value = "z")]
    pub up: Up,
    /// Folder of the training data (tensors, parts, manifest).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(c: &Config) -> Result<Exit> {
    let ds = Dataset::open(&c.dataset)?;
    let work = ds.objects(c.split)?;
    std::fs::create_dir_all(&c.out).map_err(|e| Error::io(&c.out, e))?;
    let mut scenes = SceneCache::new(c.up);
    let bar = object_progress(work.len());
    let (mut files, mut failed, mut images) = (Vec::new(), Vec::new(), 0usize);
    for entry in ds.manifest.scenes_of(c.split) {
        let one = (|| -> Result<DetectionScene> {
            let objects: Vec<_> = entry
                .objects
                .iter()
                .map(|o| ds.load_object(Item { scene: entry, object: o }))
                .collect::<Result<_>>()?;
            let scene = scenes.scene(&ds, entry)?;
            let (mut tensors, mut views) = (Vec::new(), Vec::new());
            for obj in &objects {
                bar.set_message(obj.id.clone());
                for k in 0..c.views {
                    let (_, v) = render_view(scene, obj, k, c.seed, c.render);
                    let v = fit_view(&v, c.size);
                    let t = targets(&v.camera, &v.depth, &objects, &obj.id);
                    tensors.extend(input_tensor(&v));
                    views.push(DetectionView { object: obj.id.clone(), view: k, parts: t });
                }
                bar.inc(1);
            }
            let rel = format!("{}.npy", entry.name);
            let n = views.len() as u64;
            write_npy_f32(&c.out.join(&rel), &[n, 4, c.size as u64, c.size as u64], &tensors)?;
            Ok(DetectionScene { scene: entry.name.clone(), inputs: rel, views })
        })();
        match one {
            Ok(v) => {
                images += v.views.len();
                files.push(v);
            }
            Err(e) => {
                bar.println(format!("error: {}: {e}", entry.name));
                failed.push(SceneError { scene: entry.name.clone(), error: e.to_string() });
            }
        }
    }
    bar.finish_and_clear();
    let index = c.out.join("index.json");
    let (n_scenes, n_failed) = (files.len(), failed.len());
    let file = DetectionData {
        dataset: c.dataset.display().to_string(),
        split: c.split.to_string(),
        size: c.size,
        render: c.render,
        views_per_object: c.views,
        seed: c.seed,
        points: "input pixels (x right, y down from the top-left corner); face: corners in image order (top-left first for an upright face); handle: ends, left one first (upper one first for lines steeper than 45°)".into(),
        scenes: files,
        failed,
    };
    format::write(&index, &file)?;
    println!("{images} views of {n_scenes} scenes ({n_failed} failed) -> {}", index.display());
    Ok(if n_failed == 0 { Exit::Ok } else { Exit::BadInput })
}

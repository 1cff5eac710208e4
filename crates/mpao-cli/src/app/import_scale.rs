//! `mpao import-scale`: the paper's Scale annotation files → one `mpao.annotation` file per
//! face with a handle and a summary; with cameras, the lifted objects; with the release's views,
//! an `mpao.dataset` (the import is `mpao::scale_import`).

use super::object_progress;
use mpao::Exit;
use mpao::release::QuaternionOrder;
use mpao::scale_import::{Progress, Request, Views};
use mpao::{Error, Result};
use std::path::PathBuf;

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

pub type Config = Request;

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

/// The import's progress as the batch commands' bar.
struct Bar(indicatif::ProgressBar);

impl Progress for Bar {
    fn start(&self, total: u64) {
        self.0.set_length(total);
    }
    fn message(&self, what: &str) {
        self.0.set_message(what.to_string());
    }
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

pub fn run(c: &Config) -> Result<Exit> {
    let s = mpao::scale_import::import(c, &Bar(object_progress(0)))?;
    let tail = match &s.release {
        None if matches!(c.views, Views::Cameras(_)) => format!("; {} lifted", s.lifted),
        None => String::new(),
        Some(r) => format!(
            "; {} images rendered in {:.0} s, {} faces lifted ({} refused), {} parts in {} scenes ({} failing a quality check) -> {}",
            r.images_rendered,
            r.render_seconds,
            r.lifted,
            r.refused,
            r.objects,
            r.scenes,
            r.quality_failed,
            c.out.join(mpao::io::dataset::MANIFEST).display()
        ),
    };
    println!(
        "{} tasks ({} unreadable; {} images): {} faces, {} handles; {} annotations written, {} faces without handle, {} handles matching no face{tail}; {} problems -> {}",
        s.tasks,
        s.unreadable_tasks,
        s.images,
        s.faces,
        s.handles,
        s.annotations_written,
        s.faces_without_handle,
        s.unmatched_handles,
        s.problems_count,
        c.out.join("summary.json").display()
    );
    Ok(Exit::Ok)
}

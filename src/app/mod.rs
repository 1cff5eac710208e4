//! The commands, one file each. `cli.rs` parses flags into one checked config per command and
//! calls `run` here; what is shared between commands (loading an object in its scene, the
//! decode settings, progress bars) lives in this file.

pub mod arm_configs;
pub mod check;
pub mod compare;
pub mod demo;
pub mod eval;
pub mod export_training;
pub mod failures;
pub mod generate;
pub mod import_scale;
pub mod inspect;
pub mod label;
pub mod lift;
pub mod lift_eval;
pub mod merge;
pub mod overview;
pub mod plan;
pub mod prior;
pub mod render;
pub mod robot;
pub mod score;
pub mod search;
pub mod stats;

use indicatif::{ProgressBar, ProgressStyle};
use mpao::candidates::GridSpec;
use mpao::collide::Obstacles;
use mpao::feasibility::{CheckOptions, Checker, RobotAtHeight};
use mpao::io::dataset::{Manifest, SceneEntry};
use mpao::io::object::load_object;
use mpao::io::robot::{CollisionGeometry, RobotSource};
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::object::ArticulatedObject;
use mpao::scene::Scene;
use mpao::{Error, Result};
use std::path::Path;

/// Where a command's report goes: stdout, unless the recording itself goes there.
pub fn report_stream(sink: &mpao::record::Sink) -> Box<dyn std::io::Write> {
    if sink.is_stdout() { Box::new(std::io::stderr()) } else { Box::new(std::io::stdout()) }
}

/// One line saying where a recording went (`size`: of a file).
pub fn sent(sink: &mpao::record::Sink, size: Option<u64>) -> String {
    match (sink, size) {
        (mpao::record::Sink::File(p), Some(n)) => {
            format!(
                "recording -> {} ({:.1} MiB); open it with: rerun {}",
                p.display(),
                n as f64 / 1048576.0,
                p.display()
            )
        }
        _ => format!("recording sent to {sink}"),
    }
}

/// How candidates are decoded and checked: shared by label, plan, inspect, failures.
#[derive(Debug, Clone)]
pub struct Decode {
    /// Up axis of the scene files.
    pub up: Up,
    pub arms: Vec<Vec<f64>>,
    pub opts: CheckOptions,
    pub grid: GridSpec,
    /// Collision geometry of the Panda.
    pub collision: CollisionGeometry,
    /// The robot (default: the embedded Panda), with `collision` set.
    pub robot: RobotSource,
    /// What plans are checked against.
    pub obstacles: ObstacleSource,
}

/// What plans are checked against: the full static scene, or what depth images show.
#[derive(Debug, Clone, PartialEq)]
pub enum ObstacleSource {
    Full,
    Depth(mpao::depth::DepthSpec),
}

impl ObstacleSource {
    /// The name label files record: `full`, or `depth:K+K@SIZEpx/VOXELm`.
    pub fn name(&self) -> String {
        match self {
            ObstacleSource::Full => "full".into(),
            ObstacleSource::Depth(d) => {
                let v: Vec<String> = d.views.iter().map(|k| k.to_string()).collect();
                format!("depth:{}@{}px/{}m", v.join("+"), d.size, d.voxel)
            }
        }
    }
}

/// The static obstacles of one object: the scene without the part, or depth voxels.
pub enum Static<'s> {
    Full(&'s Scene),
    Depth(mpao::depth::DepthObstacles),
}

impl Static<'_> {
    pub fn as_dyn(&self) -> &dyn Obstacles {
        match self {
            Static::Full(s) => *s,
            Static::Depth(d) => d,
        }
    }

    /// Depth obstacles as the recordings draw them: voxel centres and the voxel side.
    pub fn depth_centres(&self) -> Option<(Vec<nalgebra::Point3<f64>>, f64)> {
        match self {
            Static::Full(_) => None,
            Static::Depth(d) => Some((d.occupied_centres(), d.voxel())),
        }
    }
}

impl Decode {
    /// The robot at every column height of the grid (a URDF robot: as mounted, one height).
    pub fn robots(&self) -> Result<Vec<RobotAtHeight>> {
        mpao::io::robot::robots_for_heights(&self.robot, &self.grid.heights)
    }

    pub fn checker<'a>(
        &'a self,
        obj: &'a ArticulatedObject,
        obstacles: &'a Static<'a>,
        robots: &'a [RobotAtHeight],
    ) -> Result<Checker<'a>> {
        Checker::new(obj, obstacles.as_dyn(), robots, &self.arms, &self.grid, self.opts.clone())
    }

    /// The obstacles plans of `obj` are checked against: `stat` (the scene without the part)
    /// or the depth voxels of views rendered in `full`.
    pub fn obstacles<'s>(&self, full: &Scene, stat: &'s Scene, obj: &ArticulatedObject) -> Result<Static<'s>> {
        match &self.obstacles {
            ObstacleSource::Full => Ok(Static::Full(stat)),
            ObstacleSource::Depth(spec) => spec.obstacles(full, obj, &self.grid).map(Static::Depth).ok_or_else(|| {
                Error::geometry(
                    format!("depth views of {}", obj.id),
                    "no depth pixel inside the robot's workspace outside the part".to_string(),
                )
            }),
        }
    }
}

/// The object, its full scene and the static scene without the part.
pub fn prepare(scene_path: &Path, object_path: &Path, up: Up) -> Result<(ArticulatedObject, Scene, Scene)> {
    let obj = load_object(object_path)?;
    let (scene, _) = load_scene(scene_path, up)?;
    let stat = scene.without_part(&obj).map_err(|e| e.in_file(scene_path))?;
    Ok((obj, scene, stat))
}

/// The progress bar of batch runs over objects.
pub fn object_progress(n: usize) -> ProgressBar {
    let bar = ProgressBar::new(n as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} objects {elapsed_precise} eta {eta} {msg}").expect("style"),
    );
    bar
}

/// A dataset's scenes loaded one at a time as batch runs walk its objects (objects of a scene
/// are listed together, so each scene is loaded once).
#[derive(Default)]
pub struct SceneCache {
    loaded: Option<(String, Scene)>,
}

impl SceneCache {
    pub fn get(&mut self, name: &str, path: &Path, up: Up) -> Result<&Scene> {
        if self.loaded.as_ref().is_none_or(|(n, _)| n != name) {
            self.loaded = Some((name.to_string(), load_scene(path, up)?.0));
        }
        Ok(&self.loaded.as_ref().expect("loaded").1)
    }
}

/// The objects of a split as (scene entry, object path), in manifest order; an error when the
/// split has none.
pub fn split_objects<'a>(m: &'a Manifest, split: &str, dataset: &Path) -> Result<Vec<(&'a SceneEntry, &'a String)>> {
    let work: Vec<_> = m.split(split).flat_map(|s| s.objects.iter().map(move |o| (s, o))).collect();
    if work.is_empty() {
        return Err(Error::usage(format!("split '{split}' of {} has no objects", dataset.display())));
    }
    Ok(work)
}

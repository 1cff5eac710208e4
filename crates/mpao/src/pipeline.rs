//! The pipeline between files and the core: what every command, test, bench (and a Python
//! layer) does to get from a scene and an object on disk to a `Checker` — the decode settings
//! (`Decode`, with the decoder presets), the obstacles plans are checked against, an object
//! prepared in its scene, and a dataset walked object by object with each scene loaded once.
//!
//! It reads files (through `io`) and calls the core; it prints nothing and knows no Rerun.

use crate::candidates::{ArmConfigs, CandidateIndex, GridSpec, LID_OFFSET};
use crate::collide::Obstacles;
use crate::depth::{DepthDrawing, DepthObstacles, ObstacleSource};
use crate::error::{Error, Result};
use crate::feasibility::{CheckOptions, Checker, Plan, RobotAtHeight};
use crate::io::dataset::{Manifest, SceneEntry, load_manifest};
use crate::io::labels::read_matching_labels;
use crate::io::object::load_object;
use crate::io::robot::{CollisionGeometry, RobotSource};
use crate::io::scene_mesh::{Up, load_scene};
use crate::io::trajectory::{PlanFile, SearchInfo};
use crate::labels::{LabelFile, label_file};
use crate::math::matrix_row_major;
use crate::object::ArticulatedObject;
use crate::scene::Scene;
use crate::search::{SearchResult, Try};
use crate::split::Splits;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The decoder and checker presets (`--decoder`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Decoder {
    /// SeqIK through 4 targets per waypoint gap with adaptive refinement, Franka's collision
    /// meshes, toilet lids' grid 0.2 m from their front: the default.
    #[default]
    Dense,
    /// The 10 waypoints only, capsules, lids' grid as far as the others': mpao 0.x's labels.
    Paper,
}

impl Decoder {
    pub fn name(self) -> &'static str {
        match self {
            Decoder::Dense => "dense",
            Decoder::Paper => "paper",
        }
    }

    pub fn options(self) -> CheckOptions {
        match self {
            Decoder::Dense => CheckOptions::dense(),
            Decoder::Paper => CheckOptions::paper(),
        }
    }

    /// A toilet lid's first grid row: for `paper` as any other part's, so its labels stay
    /// those of mpao 0.x.
    pub fn lid_grid_offset(self) -> Option<f64> {
        match self {
            Decoder::Dense => Some(LID_OFFSET),
            Decoder::Paper => None,
        }
    }

    /// The embedded Panda's collision geometry.
    pub fn collision(self) -> CollisionGeometry {
        match self {
            Decoder::Dense => CollisionGeometry::Meshes,
            Decoder::Paper => CollisionGeometry::Capsules,
        }
    }

    /// The paper's base grid with this decoder's lid row.
    pub fn grid(self) -> GridSpec {
        GridSpec { lid_offset: self.lid_grid_offset(), ..GridSpec::default() }
    }
}

impl std::fmt::Display for Decoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// How candidates are decoded and checked: everything a command that decodes plans shares.
#[derive(Debug, Clone)]
pub struct Decode {
    /// Up axis of the scene files.
    pub up: Up,
    pub arms: Vec<Vec<f64>>,
    pub opts: CheckOptions,
    pub grid: GridSpec,
    /// The robot (default: the embedded Panda), with its collision geometry.
    pub robot: RobotSource,
    /// What plans are checked against.
    pub obstacles: ObstacleSource,
    /// Grasps per handle (`--grasps`, `object::grasp`): 1, the paper's, by default.
    pub grasps: usize,
}

impl Decode {
    /// A preset as `label` uses it with no flags: the embedded Panda, the shipped arm
    /// configurations, the paper's grid, the full scene, z up.
    pub fn preset(decoder: Decoder) -> Decode {
        let collision = decoder.collision();
        Decode {
            up: Up::Z,
            arms: ArmConfigs::embedded().configs,
            opts: decoder.options(),
            grid: decoder.grid(),
            robot: RobotSource { collision, ..RobotSource::default() },
            obstacles: ObstacleSource::Full,
            grasps: 1,
        }
    }

    /// The robot's collision geometry (the embedded Panda's; a URDF robot's own elements are
    /// checked as its file gives them).
    pub fn collision(&self) -> CollisionGeometry {
        self.robot.collision
    }

    /// The robot at every column height of the grid (a URDF robot: as mounted, one height).
    pub fn robots(&self) -> Result<Vec<RobotAtHeight>> {
        crate::io::robot::robots_for_heights(&self.robot, &self.grid.heights)
    }

    pub fn checker<'a>(
        &'a self,
        obj: &'a ArticulatedObject,
        obstacles: &'a Static<'a>,
        robots: &'a [RobotAtHeight],
    ) -> Result<Checker<'a>> {
        Checker::new(obj, obstacles.as_dyn(), robots, &self.arms, &self.grid, self.opts.clone())
    }

    /// The checkers of `obj`'s grasps (`grasps` of them, the paper's first): candidate
    /// `g · |Θ| + i` is Θ's candidate i with grasp g.
    pub fn checkers<'a>(
        &'a self,
        obj: &'a ArticulatedObject,
        obstacles: &'a Static<'a>,
        robots: &'a [RobotAtHeight],
    ) -> Result<Vec<Checker<'a>>> {
        self.checker(obj, obstacles, robots)?.grasps(self.grasps)
    }

    /// Candidates with every grasp: `grasps` × |Θ|.
    pub fn count(&self) -> usize {
        self.grasps * self.grid.count(self.arms.len())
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

    /// One object's labels file, checked to describe this decoding's candidates.
    pub fn read_labels(&self, path: &Path, object: &str) -> Result<LabelFile> {
        let l = read_matching_labels(path, object, &self.grid, &self.arms, &self.obstacles)?;
        if l.grasps != self.grasps {
            return Err(Error::invalid(
                path,
                "grasps",
                format!("labels of {} grasps per handle, this decoding has {} (--grasps)", l.grasps, self.grasps),
            ));
        }
        Ok(l)
    }

    /// Labels of every candidate of `obj`, checked against this decoding's obstacles (the scene
    /// without the part, `stat`, or depth voxels of views of `full`).
    pub fn label(
        &self,
        obj: &ArticulatedObject,
        full: &Scene,
        stat: &Scene,
        robots: &[RobotAtHeight],
    ) -> Result<LabelFile> {
        self.label_within(obj, full, stat, robots, None)
    }

    /// `label`, given up with `Error::TimedOut` once `limit` has passed since the start.
    pub fn label_within(
        &self,
        obj: &ArticulatedObject,
        full: &Scene,
        stat: &Scene,
        robots: &[RobotAtHeight],
        limit: Option<std::time::Duration>,
    ) -> Result<LabelFile> {
        let deadline = limit.map(crate::error::Deadline::after);
        let obstacles = self.obstacles(full, stat, obj)?;
        let checkers = self.checkers(obj, &obstacles, robots)?;
        let t = Instant::now();
        let outcomes = crate::labels::label_grasps_within(&checkers, deadline, &obj.id)?;
        let mut l = label_file(&checkers[0], outcomes, t.elapsed().as_secs_f64());
        l.obstacles = self.obstacles.clone();
        Ok(l)
    }
}

/// The static obstacles of one object: the scene without the part, or depth voxels.
pub enum Static<'s> {
    Full(&'s Scene),
    Depth(DepthObstacles),
}

impl Static<'_> {
    pub fn as_dyn(&self) -> &dyn Obstacles {
        match self {
            Static::Full(s) => *s,
            Static::Depth(d) => d,
        }
    }

    /// Depth obstacles as the recordings draw them (`DepthObstacles::drawing`).
    pub fn depth_centres(&self) -> Option<DepthDrawing> {
        match self {
            Static::Full(_) => None,
            Static::Depth(d) => Some(d.drawing()),
        }
    }
}

/// An object in its scene: the object, the full scene (closed part in place, what a camera
/// sees) and the static scene without the part (what plans collide with).
pub struct Prepared {
    pub obj: ArticulatedObject,
    pub scene: Scene,
    pub stat: Scene,
}

/// Loads an object and its scene, and takes the part out of the scene.
pub fn prepare(scene_path: &Path, object_path: &Path, up: Up) -> Result<Prepared> {
    let obj = load_object(object_path)?;
    let (scene, _) = load_scene(scene_path, up)?;
    let stat = scene.without_part(&obj).map_err(|e| e.in_file(scene_path))?;
    Ok(Prepared { obj, scene, stat })
}

/// A dataset on disk: its manifest and the folder its paths are relative to.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub manifest: Manifest,
    pub root: PathBuf,
    /// As the user named it (folder or `dataset.json`), for messages.
    pub path: PathBuf,
}

/// One object of a dataset: its scene entry and its file (relative to the dataset's root).
#[derive(Debug, Clone, Copy)]
pub struct Item<'a> {
    pub scene: &'a SceneEntry,
    pub object: &'a str,
}

impl Dataset {
    pub fn open(path: &Path) -> Result<Dataset> {
        let (manifest, root) = load_manifest(path)?;
        Ok(Dataset { manifest, root, path: path.to_path_buf() })
    }

    /// The objects of `splits`, in manifest order; an error when there are none.
    pub fn objects(&self, splits: Splits) -> Result<Vec<Item<'_>>> {
        let work: Vec<Item> = self
            .manifest
            .scenes_of(splits)
            .flat_map(|s| s.objects.iter().map(move |o| Item { scene: s, object: o.as_str() }))
            .collect();
        if work.is_empty() {
            return Err(Error::mismatch(format!("split '{splits}' of {} has no objects", self.path.display())));
        }
        Ok(work)
    }

    pub fn mesh_path(&self, scene: &SceneEntry) -> PathBuf {
        self.root.join(&scene.mesh)
    }

    pub fn load_object(&self, item: Item) -> Result<ArticulatedObject> {
        load_object(&self.root.join(item.object))
    }
}

/// A dataset's scenes loaded one at a time as batch runs walk its objects (objects of a scene
/// are listed together, so each scene is loaded once).
pub struct SceneCache {
    up: Up,
    loaded: Option<(String, Scene)>,
}

impl SceneCache {
    pub fn new(up: Up) -> SceneCache {
        SceneCache { up, loaded: None }
    }

    /// The scene of a dataset entry.
    pub fn scene(&mut self, ds: &Dataset, entry: &SceneEntry) -> Result<&Scene> {
        if self.loaded.as_ref().is_none_or(|(n, _)| *n != entry.name) {
            self.loaded = Some((entry.name.clone(), load_scene(&ds.mesh_path(entry), entry.up.unwrap_or(self.up))?.0));
        }
        Ok(&self.loaded.as_ref().expect("loaded").1)
    }

    /// An object of the dataset with its full scene and the static scene without its part.
    pub fn prepare(&mut self, ds: &Dataset, item: Item) -> Result<(ArticulatedObject, &Scene, Scene)> {
        let obj = ds.load_object(item)?;
        let scene = self.scene(ds, item.scene)?;
        let stat = scene.without_part(&obj).map_err(|e| e.in_file(ds.mesh_path(item.scene)))?;
        Ok((obj, scene, stat))
    }
}

/// Where labels of a split are missing: an error naming the labels folder, so that a wrong
/// `--labels` says so in one line instead of failing object by object.
pub fn check_labels_present(labels: &Path, work: &[Item]) -> Result<()> {
    let any = work.iter().any(|w| crate::io::labels::find_labels(labels, &w.scene.name, w.object).is_some());
    if any {
        Ok(())
    } else {
        Err(Error::mismatch(format!(
            "{} has no labels of this split's {} objects (run `mpao label --dataset` into it first)",
            labels.display(),
            work.len()
        )))
    }
}

/// The `mpao.plan` document of a decoded plan at the grid candidate it decoded, or off the
/// grid (`candidate` None: a search's `ik-init` try); `search` says where a search found it.
pub fn plan_file(
    checker: &Checker,
    d: &Decode,
    p: &Plan,
    theta0: &[f64],
    candidate: Option<CandidateIndex>,
    search: Option<SearchInfo>,
) -> PlanFile {
    PlanFile {
        object: checker.obj.id.clone(),
        candidate,
        base_pose: matrix_row_major(&p.base),
        column_height: d.grid.heights[p.candidate.height],
        theta0: theta0.to_vec(),
        success: p.outcome.success,
        outcome: p.outcome.clone(),
        waypoints: checker.waypoints.iter().map(matrix_row_major).collect(),
        waypoint_q: p.waypoint_q.clone(),
        substeps: d.opts.substeps,
        refine: d.opts.refine,
        collision_model: format!("{:?}", d.collision()).to_lowercase(),
        target_q: p.target_q.clone(),
        target_s: p.target_s.clone(),
        steps: p.steps.clone(),
        search,
    }
}

/// The plan a search shows and writes: the one found, else the try that got furthest (an
/// off-grid try named by its nearest grid cell), decoded in full — or, for a trajectory
/// checked as given (`imitation`), that trajectory with its checked states; with its try.
/// `checkers` are those the search decoded with, one per grasp (`Checker::grasps`); the plan
/// is decoded with its own grasp's.
pub fn shown_plan(checkers: &[Checker], r: &SearchResult) -> Option<(usize, Plan)> {
    let checker = checkers.first()?;
    let shown = r.found.or_else(|| {
        (0..r.tries.len()).max_by(|&a, &b| r.tries[a].outcome.progress.total_cmp(&r.tries[b].outcome.progress))
    });
    shown.map(|k| {
        let t = &r.tries[k];
        let cand = match t.index {
            Some(i) => checker.grid.unpack(checker.arms.len(), i),
            None => nearest_cell(checker, t),
        };
        match &t.given {
            Some(qs) => (k, given_plan(checker, cand, t, qs)),
            None => (k, crate::feasibility::checker_for(checkers, cand.index).decode_full_at(cand, &t.base, &t.theta0)),
        }
    })
}

/// A trajectory checked as given, as a plan: its configurations are the targets (each at the
/// opening of the path point nearest its tip), its states those the check interpolated.
fn given_plan(checker: &Checker, candidate: CandidateIndex, t: &Try, qs: &[Vec<f64>]) -> Plan {
    let r = checker.check_given(t.height, &t.base, qs);
    let kin = &checker.robots[t.height].robot.kin;
    let o = &checker.opts;
    let target_s = qs
        .iter()
        .map(|q| checker.art.tracking(&(t.base * kin.fk_tip(q)), o.path_translation, o.path_rotation).s)
        .collect();
    Plan {
        candidate,
        base: t.base,
        outcome: r.outcome,
        waypoint_q: qs.to_vec(),
        target_q: qs.to_vec(),
        target_s,
        steps: r.steps,
    }
}

/// The `mpao.plan` document of a search's plan `plan` (try `k` of `r`, by scorer `name`).
pub fn search_plan_file(
    checker: &Checker,
    d: &Decode,
    name: &str,
    r: &SearchResult,
    k: usize,
    plan: &Plan,
) -> PlanFile {
    let t = &r.tries[k];
    let search = SearchInfo {
        scorer: name.to_string(),
        try_: k + 1,
        tries: r.tries.len(),
        found: r.found.is_some(),
        seconds: r.seconds,
        ik_attempts: r.ik_attempts,
    };
    plan_file(checker, d, plan, &t.theta0, t.index.map(|_| plan.candidate), Some(search))
}

/// The grid point nearest an off-grid base (for naming an `ik-init` plan and its tiles).
pub fn nearest_cell(checker: &Checker, t: &Try) -> CandidateIndex {
    let g = checker.grid;
    let p = t.base.translation.vector;
    let mut best = (f64::INFINITY, 0, 0);
    for r in 0..g.rows {
        for c in 0..g.cols {
            let d = (g.base_pose(checker.obj, r, c).translation.vector - p).norm();
            if d < best.0 {
                best = (d, r, c);
            }
        }
    }
    let index = g.index(checker.arms.len(), t.height, 0, best.1, best.2);
    CandidateIndex { index, height: t.height, arm: 0, row: best.1, col: best.2, grasp: 0 }
}

/// A trajectory checked with the method's criteria against `obj` in its scene (`full`, and
/// `stat` without the part), as `check-trajectory` checks it; `source` names it in errors (its
/// file, or what handed it over).
pub fn check_trajectory(
    d: &Decode,
    obj: &ArticulatedObject,
    full: &Scene,
    stat: &Scene,
    t: &crate::io::trajectory::Trajectory,
    source: &Path,
) -> Result<crate::feasibility::TrajectoryReport> {
    let robots = d.robots()?;
    let height = d.grid.heights.iter().position(|h| (h - t.column_height).abs() < 1e-9).ok_or_else(|| {
        Error::invalid(
            source,
            "column_height",
            format!("{}: not one of the column heights {:?} (--heights)", t.column_height, d.grid.heights),
        )
    })?;
    let obstacles = d.obstacles(full, stat, obj)?;
    let checker = d.checker(obj, &obstacles, &robots)?;
    Ok(checker.check_given(height, &t.base, &t.q))
}

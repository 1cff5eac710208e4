//! Joint trajectories to check (`mpao check-trajectory`): an `mpao.trajectory` v1 file — the
//! robot's base pose, its column height and the configurations in order — or an `mpao.plan`
//! file, read as its solved targets (`target_q`), so a plan can be re-checked as it was written.

use super::format::Format;
use crate::candidates::CandidateIndex;
use crate::error::{Error, Result};
use crate::feasibility::{Outcome, StepState};
use crate::math::Pose;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A joint trajectory of the robot standing at `base` on a column `column_height` high.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub base: Pose,
    pub column_height: f64,
    pub q: Vec<Vec<f64>>,
    /// The object it was made for, when the file says.
    pub object: Option<String>,
}

/// A 4 × 4 transform, row-major (the last row 0 0 0 1).
pub type Rows = [[f64; 4]; 4];

/// `mpao.trajectory` v1: joint configurations to check (`mpao check-trajectory`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct TrajectoryFile {
    /// The object it was made for (informational).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object: Option<String>,
    /// The robot's base in the world.
    pub base_pose: Rows,
    /// The column the robot stands on (m), one of the grid's heights.
    pub column_height: f64,
    /// The configurations in order, one value per joint (rad).
    pub q: Vec<Vec<f64>>,
}

impl Format for TrajectoryFile {
    const NAME: &'static str = "mpao.trajectory";
    const VERSION: u32 = 1;
}

/// `mpao.plan` v1: a decoded plan (`mpao plan`, `mpao search --out`, the Python module).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PlanFile {
    pub object: String,
    /// The grid candidate (null for a search's off-grid try).
    pub candidate: Option<CandidateIndex>,
    pub base_pose: Rows,
    pub column_height: f64,
    /// The arm configuration the first waypoint's IK started from.
    pub theta0: Vec<f64>,
    pub success: bool,
    pub outcome: Outcome,
    /// The gripper poses along the handle's path, world frame.
    pub waypoints: Vec<Rows>,
    /// Joint vectors solved at the waypoints.
    pub waypoint_q: Vec<Vec<f64>>,
    pub substeps: usize,
    pub refine: usize,
    /// The robot's collision geometry: `capsules` or `meshes`.
    pub collision_model: String,
    /// Joint vectors at every target solved, waypoints and substeps (what `check-trajectory`
    /// reads of a plan).
    pub target_q: Vec<Vec<f64>>,
    /// The opening fraction of each target.
    pub target_s: Vec<f64>,
    /// Every interpolated state checked.
    pub steps: Vec<StepState>,
    /// Where a search found it (`mpao search`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<SearchInfo>,
}

impl Format for PlanFile {
    const NAME: &'static str = "mpao.plan";
    const VERSION: u32 = 1;
}

/// The search a plan came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SearchInfo {
    /// The scorer that ordered the candidates.
    pub scorer: String,
    /// Which try this plan is (1-based).
    #[serde(rename = "try")]
    pub try_: usize,
    /// Tries made.
    pub tries: usize,
    /// Whether a try succeeded.
    pub found: bool,
    pub seconds: f64,
    /// IK attempts of the search's off-grid tries (0 on the grid).
    pub ik_attempts: usize,
}

/// Reads and checks a trajectory of a robot with `dof` joints: a rigid base pose, a finite
/// column height, at least one configuration, each of `dof` finite values.
pub fn load_trajectory(path: &Path, dof: usize) -> Result<Trajectory> {
    let v: serde_json::Value = super::read_json(path)?;
    trajectory_from_value(&v, path, dof)
}

/// A trajectory document (`mpao.trajectory` or `mpao.plan`) checked as `load_trajectory` checks
/// a file; `path` names it in errors.
pub fn trajectory_from_value(v: &serde_json::Value, path: &Path, dof: usize) -> Result<Trajectory> {
    let format = v.get("format").and_then(|f| f.as_str()).unwrap_or_default();
    let (object, rows, column_height, q, q_key) = if format == PlanFile::NAME {
        let p: PlanFile = super::format::from_value(v.clone(), path)?;
        (Some(p.object), p.base_pose, p.column_height, p.target_q, "target_q")
    } else if format == TrajectoryFile::NAME {
        let t: TrajectoryFile = super::format::from_value(v.clone(), path)?;
        (t.object, t.base_pose, t.column_height, t.q, "q")
    } else {
        return Err(Error::invalid(path, "format", format!("'{format}': expected mpao.trajectory or mpao.plan")));
    };
    let base = crate::math::pose_from_rows(&rows)
        .ok_or_else(|| Error::invalid(path, "base_pose", "not a rigid transform (rotation and translation)"))?;
    if !column_height.is_finite() {
        return Err(Error::invalid(path, "column_height", "expected a finite number (m)"));
    }
    if q.is_empty() {
        return Err(Error::invalid(path, q_key, "no configurations"));
    }
    for (i, c) in q.iter().enumerate() {
        if c.len() != dof {
            return Err(Error::invalid(
                path,
                q_key,
                format!("configuration {i} has {} values, the robot {dof} joints", c.len()),
            ));
        }
        if let Some(j) = c.iter().position(|x| !x.is_finite()) {
            return Err(Error::invalid(path, q_key, format!("configuration {i}, joint {j}: not a finite number")));
        }
    }
    Ok(Trajectory { base, column_height, q, object })
}

/// `mpao.trajectory_check` v1: the report of a checked trajectory (`check-trajectory --out`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TrajectoryCheckFile {
    pub object: String,
    /// The trajectory file checked.
    pub trajectory: String,
    /// Feasible by the method's criteria and within the joint limits.
    pub success: bool,
    pub outcome: Outcome,
    /// The outcome's result: a failure reason or `success`.
    pub reason: String,
    pub configurations: usize,
    /// Interpolated states checked.
    pub states: usize,
    pub goal: GoalCheck,
    pub deviation: DeviationCheck,
    pub collisions: CollisionCheck,
    pub outside_limits: Vec<OutsideLimit>,
    pub steps: Vec<StepState>,
}

impl Format for TrajectoryCheckFile {
    const NAME: &'static str = "mpao.trajectory_check";
    const VERSION: u32 = 1;
}

/// The last configuration's distance from the goal (m, rad) and the tolerance `[m, rad]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GoalCheck {
    pub translation: f64,
    pub rotation: f64,
    pub tolerance: [f64; 2],
}

/// The largest deviation from the handle's path and the states past the tolerance `[m, rad]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DeviationCheck {
    pub max_translation: f64,
    pub max_rotation: f64,
    pub tolerance: [f64; 2],
    pub states_off_path: usize,
    pub first_off_path: Option<usize>,
}

/// States in collision, the first, and each touching pair once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CollisionCheck {
    pub states: usize,
    pub first: Option<usize>,
    pub pairs: Vec<CollisionPair>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CollisionPair {
    /// `self`, `scene` or `part`.
    pub kind: String,
    pub link: String,
    /// The other robot link of a self-collision.
    pub other: Option<String>,
}

/// A configuration outside the robot's joint limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct OutsideLimit {
    pub configuration: usize,
    pub joint: usize,
    pub value: f64,
}

/// The report of a checked trajectory.
pub fn check_report(
    object: &str,
    source: &str,
    t: &Trajectory,
    r: &crate::feasibility::TrajectoryReport,
    opts: &crate::feasibility::CheckOptions,
) -> TrajectoryCheckFile {
    let (max_t, max_r) = r.max_deviation();
    let off_path: Vec<usize> = (0..r.steps.len())
        .filter(|&k| r.steps[k].translation >= opts.path_translation || r.steps[k].rotation >= opts.path_rotation)
        .collect();
    let colliding: Vec<usize> = (0..r.steps.len()).filter(|&k| !r.steps[k].collisions.is_empty()).collect();
    // Each touching pair once: kind, link, other link.
    let pairs: std::collections::BTreeSet<(&str, &str, Option<&str>)> = r
        .steps
        .iter()
        .flat_map(|s| &s.collisions)
        .map(|c| (c.kind.name(), c.link.as_str(), c.other.as_deref()))
        .collect();
    TrajectoryCheckFile {
        object: object.to_string(),
        trajectory: source.to_string(),
        success: r.success(),
        outcome: r.outcome.clone(),
        reason: r.outcome.reason_name().to_string(),
        configurations: t.q.len(),
        states: r.steps.len(),
        goal: GoalCheck {
            translation: r.goal_translation,
            rotation: r.goal_rotation,
            tolerance: [opts.goal_translation, opts.goal_rotation],
        },
        deviation: DeviationCheck {
            max_translation: max_t,
            max_rotation: max_r,
            tolerance: [opts.path_translation, opts.path_rotation],
            states_off_path: off_path.len(),
            first_off_path: off_path.first().copied(),
        },
        collisions: CollisionCheck {
            states: colliding.len(),
            first: colliding.first().copied(),
            pairs: pairs
                .iter()
                .map(|(k, l, o)| CollisionPair { kind: k.to_string(), link: l.to_string(), other: o.map(String::from) })
                .collect(),
        },
        outside_limits: r
            .outside_limits
            .iter()
            .map(|&(configuration, joint, value)| OutsideLimit { configuration, joint, value })
            .collect(),
        steps: r.steps.clone(),
    }
}

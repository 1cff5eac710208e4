//! Joint trajectories to check (`mpao check-trajectory`): an `mpao.trajectory` v1 file — the
//! robot's base pose, its column height and the configurations in order — or an `mpao.plan`
//! file, read as its solved targets (`target_q`), so a plan can be re-checked as it was written.

use crate::error::{Error, Result};
use crate::math::Pose;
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

/// Reads and checks a trajectory of a robot with `dof` joints: a rigid base pose, a finite
/// column height, at least one configuration, each of `dof` finite values.
pub fn load_trajectory(path: &Path, dof: usize) -> Result<Trajectory> {
    let v: serde_json::Value = super::read_json(path)?;
    trajectory_from_value(&v, path, dof)
}

/// A trajectory document (`mpao.trajectory` or `mpao.plan`) checked as `load_trajectory` checks
/// a file; `path` names it in errors.
pub fn trajectory_from_value(v: &serde_json::Value, path: &Path, dof: usize) -> Result<Trajectory> {
    let field = |k: &str| v.get(k).ok_or_else(|| Error::invalid(path, k, "missing"));
    let format = v.get("format").and_then(|f| f.as_str()).unwrap_or_default();
    let q_key = match format {
        "mpao.trajectory" => "q",
        "mpao.plan" => "target_q",
        _ => {
            return Err(Error::invalid(path, "format", format!("'{format}': expected mpao.trajectory or mpao.plan")));
        }
    };
    if v.get("version").and_then(|x| x.as_u64()) != Some(1) {
        return Err(Error::invalid(path, "version", "expected 1"));
    }
    let rows: [[f64; 4]; 4] = serde_json::from_value(field("base_pose")?.clone())
        .map_err(|_| Error::invalid(path, "base_pose", "expected a 4 × 4 matrix, rows"))?;
    let base = crate::math::pose_from_rows(&rows)
        .ok_or_else(|| Error::invalid(path, "base_pose", "not a rigid transform (rotation and translation)"))?;
    let column_height = field("column_height")?
        .as_f64()
        .filter(|h| h.is_finite())
        .ok_or_else(|| Error::invalid(path, "column_height", "expected a finite number (m)"))?;
    let q: Vec<Vec<f64>> = serde_json::from_value(field(q_key)?.clone())
        .map_err(|_| Error::invalid(path, q_key, "expected a list of joint vectors"))?;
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
    let object = v.get("object").and_then(|o| o.as_str()).map(String::from);
    Ok(Trajectory { base, column_height, q, object })
}

/// The `mpao.trajectory_check` v1 report of a checked trajectory (`check-trajectory --out`).
pub fn report_json(
    object: &str,
    source: &str,
    t: &Trajectory,
    r: &crate::feasibility::TrajectoryReport,
    opts: &crate::feasibility::CheckOptions,
) -> serde_json::Value {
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
    serde_json::json!({
        "format": "mpao.trajectory_check", "version": 1,
        "object": object, "trajectory": source,
        "success": r.success(), "outcome": r.outcome, "reason": r.outcome.reason_name(),
        "configurations": t.q.len(), "states": r.steps.len(),
        "goal": {"translation": r.goal_translation, "rotation": r.goal_rotation,
                 "tolerance": [opts.goal_translation, opts.goal_rotation]},
        "deviation": {"max_translation": max_t, "max_rotation": max_r,
                      "tolerance": [opts.path_translation, opts.path_rotation],
                      "states_off_path": off_path.len(), "first_off_path": off_path.first()},
        "collisions": {"states": colliding.len(), "first": colliding.first(),
                       "pairs": pairs.iter().map(|(k, l, o)| serde_json::json!({"kind": k, "link": l, "other": o})).collect::<Vec<_>>()},
        "outside_limits": r.outside_limits.iter().map(|(i, j, v)| serde_json::json!({"configuration": i, "joint": j, "value": v})).collect::<Vec<_>>(),
        "steps": r.steps,
    })
}

/// The `mpao.trajectory` v1 document of a trajectory.
pub fn trajectory_json(t: &Trajectory) -> serde_json::Value {
    serde_json::json!({
        "format": "mpao.trajectory", "version": 1,
        "object": t.object,
        "base_pose": crate::math::matrix_row_major(&t.base),
        "column_height": t.column_height,
        "q": t.q,
    })
}

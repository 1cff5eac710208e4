//! `mpao check-trajectory`: any joint trajectory (a planner's, a network's, a plan file)
//! checked with the method's criteria — goal error, deviation from the handle's path at every
//! interpolated state, collisions — as an `mpao.trajectory_check` v1 report.

use mpao::args::{DecodeArgs, ObjectFiles};
use mpao::feasibility::ContactKind;
use mpao::io::trajectory::load_trajectory;
use mpao::io::write_json;
use mpao::pipeline::{Decode, prepare};
use mpao::{Error, Result};
use serde_json::json;
use std::collections::BTreeSet;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    files: ObjectFiles,
    /// The trajectory: `mpao.trajectory` (base_pose, column_height, q) or an `mpao.plan` file.
    #[arg(long)]
    trajectory: PathBuf,
    /// The report (`mpao.trajectory_check`), every interpolated state included.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        Ok(Config {
            scene: self.files.scene,
            object: self.files.object,
            trajectory: self.trajectory,
            out: self.out,
            decode: self.decode.config()?,
        })
    }
}

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    pub trajectory: PathBuf,
    pub out: Option<PathBuf>,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<i32> {
    let d = &c.decode;
    let robots = d.robots()?;
    let t = load_trajectory(&c.trajectory, robots[0].robot.kin.dof())?;
    let height = d.grid.heights.iter().position(|h| (h - t.column_height).abs() < 1e-9).ok_or_else(|| {
        Error::invalid(
            &c.trajectory,
            "column_height",
            format!("{}: not one of the column heights {:?} (--heights)", t.column_height, d.grid.heights),
        )
    })?;
    let p = prepare(&c.scene, &c.object, d.up)?;
    if let Some(o) = t.object.as_ref().filter(|o| **o != p.obj.id) {
        eprintln!("warning: {} was made for {o}, checked against {}", c.trajectory.display(), p.obj.id);
    }
    let obstacles = d.obstacles(&p.scene, &p.stat, &p.obj)?;
    let checker = d.checker(&p.obj, &obstacles, &robots)?;
    let r = checker.check_given(height, &t.base, &t.q);
    let (max_t, max_r) = r.max_deviation();
    let off_path: Vec<usize> = (0..r.steps.len())
        .filter(|&k| r.steps[k].translation >= d.opts.path_translation || r.steps[k].rotation >= d.opts.path_rotation)
        .collect();
    let colliding: Vec<usize> = (0..r.steps.len()).filter(|&k| !r.steps[k].collisions.is_empty()).collect();
    // Each touching pair once: kind, link, other link.
    let pairs: BTreeSet<(&str, &str, &str)> = r
        .steps
        .iter()
        .flat_map(|s| &s.collisions)
        .map(|c| (c.kind.name(), c.link.as_str(), c.other.as_deref().unwrap_or("")))
        .collect();
    let report = json!({
        "format": "mpao.trajectory_check", "version": 1,
        "object": p.obj.id, "trajectory": c.trajectory.display().to_string(),
        "success": r.success(), "outcome": r.outcome, "reason": r.outcome.reason_name(),
        "configurations": t.q.len(), "states": r.steps.len(),
        "goal": {"translation": r.goal_translation, "rotation": r.goal_rotation,
                 "tolerance": [d.opts.goal_translation, d.opts.goal_rotation]},
        "deviation": {"max_translation": max_t, "max_rotation": max_r,
                      "tolerance": [d.opts.path_translation, d.opts.path_rotation],
                      "states_off_path": off_path.len(), "first_off_path": off_path.first()},
        "collisions": {"states": colliding.len(), "first": colliding.first(),
                       "pairs": pairs.iter().map(|(k, l, o)| json!({"kind": k, "link": l, "other": if o.is_empty() { None } else { Some(o) }})).collect::<Vec<_>>()},
        "outside_limits": r.outside_limits.iter().map(|(i, j, v)| json!({"configuration": i, "joint": j, "value": v})).collect::<Vec<_>>(),
        "steps": r.steps,
    });
    if let Some(out) = &c.out {
        write_json(out, &report)?;
    }
    let verdict =
        if r.success() { "feasible".to_string() } else { format!("not feasible ({})", r.outcome.reason_name()) };
    println!("{}: {} configurations, {} states: {verdict}", p.obj.id, t.q.len(), r.steps.len());
    println!(
        "  goal error {:.4} m, {:.4} rad; max deviation {:.4} m, {:.4} rad ({} states off the path)",
        r.goal_translation,
        r.goal_rotation,
        max_t,
        max_r,
        off_path.len()
    );
    let kinds = |k: ContactKind| pairs.iter().filter(|p| p.0 == k.name()).count();
    println!(
        "  collisions at {} states (self {}, scene {}, part {} pairs); {} joint values outside the limits",
        colliding.len(),
        kinds(ContactKind::SelfPair),
        kinds(ContactKind::Scene),
        kinds(ContactKind::Part),
        r.outside_limits.len()
    );
    if let Some(out) = &c.out {
        println!("report -> {}", out.display());
    }
    Ok(if r.success() { 0 } else { 3 })
}

//! `mpao check-trajectory`: any joint trajectory (a planner's, a network's, a plan file)
//! checked with the method's criteria — goal error, deviation from the handle's path at every
//! interpolated state, collisions — as an `mpao.trajectory_check` v1 report.

use mpao::args::{DecodeArgs, ObjectFiles};
use mpao::feasibility::ContactKind;
use mpao::io::format;
use mpao::io::trajectory::{check_report, load_trajectory};
use mpao::pipeline::{Decode, check_trajectory, prepare};
use mpao::{Exit, Result};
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

pub fn run(c: &Config) -> Result<Exit> {
    let d = &c.decode;
    let dof = d.robots()?[0].robot.kin.dof();
    let t = load_trajectory(&c.trajectory, dof)?;
    let p = prepare(&c.scene, &c.object, d.up)?;
    if let Some(o) = t.object.as_ref().filter(|o| **o != p.obj.id) {
        eprintln!("warning: {} was made for {o}, checked against {}", c.trajectory.display(), p.obj.id);
    }
    let r = check_trajectory(d, &p.obj, &p.scene, &p.stat, &t, &c.trajectory)?;
    let report = check_report(&p.obj.id, &c.trajectory.display().to_string(), &t, &r, &d.opts);
    if let Some(out) = &c.out {
        format::write(out, &report)?;
    }
    let verdict =
        if r.success() { "feasible".to_string() } else { format!("not feasible ({})", r.outcome.reason_name()) };
    println!("{}: {} configurations, {} states: {verdict}", p.obj.id, t.q.len(), r.steps.len());
    let (max_t, max_r) = r.max_deviation();
    println!(
        "  goal error {:.4} m, {:.4} rad; max deviation {:.4} m, {:.4} rad ({} states off the path)",
        r.goal_translation, r.goal_rotation, max_t, max_r, report.deviation.states_off_path
    );
    let kinds = |k: ContactKind| report.collisions.pairs.iter().filter(|p| p.kind == k.name()).count();
    println!(
        "  collisions at {} states (self {}, scene {}, part {} pairs); {} joint values outside the limits",
        report.collisions.states,
        kinds(ContactKind::SelfPair),
        kinds(ContactKind::Scene),
        kinds(ContactKind::Part),
        r.outside_limits.len()
    );
    if let Some(out) = &c.out {
        println!("report -> {}", out.display());
    }
    Ok(if r.success() { Exit::Ok } else { Exit::NoSolution })
}

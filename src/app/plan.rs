//! `mpao plan`: one candidate decoded in full — base pose, waypoint and interpolated joints,
//! deviations, collisions — as an `mpao.plan` v1 file.

use super::args::{DecodeArgs, ObjectFiles};
use mpao::feasibility::{Checker, Plan};
use mpao::io::write_json;
use mpao::math::matrix_row_major;
use mpao::pipeline::{Decode, prepare};
use mpao::{Error, Result};
use serde_json::json;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    files: ObjectFiles,
    #[arg(long)]
    candidate: usize,
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let decode = self.decode.config()?;
        let n = decode.grid.count(decode.arms.len());
        if self.candidate >= n {
            return Err(Error::flag(format!(
                "--candidate {}: there are {n} candidates (0..{})",
                self.candidate,
                n - 1
            )));
        }
        Ok(Config {
            scene: self.files.scene,
            object: self.files.object,
            candidate: self.candidate,
            out: self.out,
            decode,
        })
    }
}

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    pub candidate: usize,
    pub out: PathBuf,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<i32> {
    let p = prepare(&c.scene, &c.object, c.decode.up)?;
    let robots = c.decode.robots()?;
    let obstacles = c.decode.obstacles(&p.scene, &p.stat, &p.obj)?;
    let checker = c.decode.checker(&p.obj, &obstacles, &robots)?;
    let p = checker.decode_full(c.candidate);
    let v = plan_json(&checker, &c.decode, &p, &c.decode.arms[p.candidate.arm], json!({"candidate": p.candidate}));
    write_json(&c.out, &v)?;
    println!(
        "candidate {} {:?}: {}; {} states -> {}",
        c.candidate,
        p.candidate,
        p.outcome.reason_name(),
        p.steps.len(),
        c.out.display()
    );
    Ok(0)
}

/// The `mpao.plan` v1 document of a decoded plan; `strategy` names where it came from (a grid
/// candidate, or a search's off-grid candidate) and is merged in.
pub fn plan_json(
    checker: &Checker,
    d: &Decode,
    p: &Plan,
    theta0: &[f64],
    strategy: serde_json::Value,
) -> serde_json::Value {
    let mut v = json!({
        "format": "mpao.plan", "version": 1,
        "object": checker.obj.id,
        "candidate": p.candidate,
        "base_pose": matrix_row_major(&p.base),
        "column_height": d.grid.heights[p.candidate.height],
        "theta0": theta0,
        "success": p.outcome.success,
        "outcome": p.outcome,
        "waypoints": checker.waypoints.iter().map(matrix_row_major).collect::<Vec<_>>(),
        "waypoint_q": p.waypoint_q,
        "substeps": d.opts.substeps,
        "refine": d.opts.refine,
        "collision_model": format!("{:?}", d.collision()).to_lowercase(),
        "target_q": p.target_q,
        "target_s": p.target_s,
        "steps": p.steps,
    });
    if let (Some(m), serde_json::Value::Object(extra)) = (v.as_object_mut(), strategy) {
        m.extend(extra);
    }
    v
}

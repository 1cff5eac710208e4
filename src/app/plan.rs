//! `mpao plan`: one candidate decoded in full — base pose, waypoint and interpolated joints,
//! deviations, collisions — as an `mpao.plan` v1 file.

use super::{Decode, prepare};
use mpao::io::write_json;
use mpao::math::matrix_row_major;
use mpao::{Error, Result};
use serde_json::json;
use std::path::PathBuf;

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    pub candidate: usize,
    pub out: PathBuf,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<i32> {
    let (obj, _, stat) = prepare(&c.scene, &c.object, c.decode.up)?;
    let robots = c.decode.robots()?;
    let checker = c.decode.checker(&obj, &stat, &robots)?;
    if c.candidate >= checker.count() {
        return Err(Error::usage(format!(
            "--candidate {}: there are {} candidates (0..{})",
            c.candidate,
            checker.count(),
            checker.count() - 1
        )));
    }
    let p = checker.decode_full(c.candidate);
    let v = json!({
        "format": "mpao.plan", "version": 1,
        "object": obj.id,
        "candidate": p.candidate,
        "base_pose": matrix_row_major(&p.base),
        "column_height": c.decode.grid.heights[p.candidate.height],
        "theta0": c.decode.arms[p.candidate.arm],
        "success": p.outcome.success,
        "outcome": p.outcome,
        "waypoints": checker.waypoints.iter().map(matrix_row_major).collect::<Vec<_>>(),
        "waypoint_q": p.waypoint_q,
        "substeps": c.decode.opts.substeps,
        "refine": c.decode.opts.refine,
        "collision_model": format!("{:?}", c.decode.collision).to_lowercase(),
        "target_q": p.target_q,
        "target_s": p.target_s,
        "steps": p.steps,
    });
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

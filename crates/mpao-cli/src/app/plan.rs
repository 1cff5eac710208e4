//! `mpao plan`: one candidate decoded in full — base pose, waypoint and interpolated joints,
//! deviations, collisions — as an `mpao.plan` v1 file.

use mpao::Exit;
use mpao::args::{DecodeArgs, ObjectFiles};
use mpao::io::format;
use mpao::pipeline::{Decode, plan_file, prepare};
use mpao::problem::Problem;
use mpao::{Error, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    files: ObjectFiles,
    /// The candidate's index in Θ (0..7040), as `label` lists them.
    #[arg(long)]
    candidate: usize,
    /// The plan file to write (`mpao.plan`).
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

pub fn run(c: &Config) -> Result<Exit> {
    let p = prepare(&c.scene, &c.object, c.decode.up)?;
    let problem = Problem::new(&c.decode, &p.scene, p.stat, p.obj, c.decode.robots()?.into())?;
    let checker = problem.checker();
    let p = checker.decode_full(c.candidate);
    let v = plan_file(checker, &c.decode, &p, &c.decode.arms[p.candidate.arm], Some(p.candidate), None);
    format::write(&c.out, &v)?;
    println!(
        "candidate {} {:?}: {}; {} states -> {}",
        c.candidate,
        p.candidate,
        p.outcome.reason_name(),
        p.steps.len(),
        c.out.display()
    );
    Ok(Exit::Ok)
}

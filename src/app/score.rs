//! `mpao score`: one scorer's scores of one object's candidates, in index order, as an
//! `mpao.scores` v1 file.

use super::search::{ScorerSpec, input, read_matching_labels};
use super::{Decode, prepare};
use mpao::feasibility::Outcome;
use mpao::io::npy::write_npy_f32;
use mpao::io::write_json;
use mpao::search::order;
use mpao::{Error, Result};
use serde_json::json;
use std::path::PathBuf;

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    pub scorer: ScorerSpec,
    pub labels: Option<PathBuf>,
    /// Also write the exact image tensor an image scorer is given (.npy).
    pub save_input: Option<PathBuf>,
    pub out: PathBuf,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<i32> {
    let d = &c.decode;
    let ScorerSpec::Grid(scorer) = &c.scorer else {
        return Err(Error::usage(
            "ik-init does not score Θ: it makes its own candidates by IK (see them with `mpao search --scorer ik-init`)",
        ));
    };
    let (obj, scene, stat) = prepare(&c.scene, &c.object, d.up)?;
    let labels = c.labels.as_deref().map(|p| read_matching_labels(p, d, &obj.id)).transpose()?;
    let outcomes: Option<Vec<Outcome>> = labels.map(mpao::labels::LabelFile::into_outcomes);
    let robots = d.robots()?;
    let obstacles = d.obstacles(&scene, &stat, &obj)?;
    let checker = d.checker(&obj, &obstacles, &robots)?;
    let inp = input(&checker, &scene, outcomes.as_deref());
    let scores = scorer.score(&inp)?;
    if let Some(p) = &c.save_input {
        let (shape, x) = scorer
            .image_input(&inp)
            .ok_or_else(|| Error::usage(format!("--save-input: {} takes no image", scorer.name())))?;
        write_npy_f32(p, &shape, &x)?;
        println!("input tensor {shape:?} -> {}", p.display());
    }
    let first: Vec<usize> = order(&scores).into_iter().take(5).collect();
    write_json(
        &c.out,
        &json!({
            "format": "mpao.scores", "version": 1,
            "object": obj.id, "scene": obj.scene,
            "scorer": scorer.name(), "inputs": scorer.inputs(&obj),
            "grid": d.grid, "arm_configs": d.arms,
            "scores": scores,
        }),
    )?;
    println!(
        "{}: {} scores from {} -> {} (tried first: {first:?})",
        obj.id,
        scores.len(),
        scorer.name(),
        c.out.display()
    );
    Ok(0)
}

//! `mpao prior`: the paper's "No NN" baseline — per articulation type, each candidate's success
//! rate over a split's labels — as an `mpao.prior` v1 file.

use super::split_objects;
use mpao::io::dataset::load_manifest;
use mpao::io::labels::LabelFormat;
use mpao::io::write_json;
use mpao::object::ArticulationType;
use mpao::search::Prior;
use mpao::{Error, Result};
use std::path::{Path, PathBuf};

pub struct Config {
    pub labels: PathBuf,
    pub dataset: PathBuf,
    pub split: String,
    pub out: PathBuf,
}

/// The labels file of an object in a labels folder: Parquet, else JSON.
pub fn find_labels(dir: &Path, scene: &str, object_rel: &str) -> Option<PathBuf> {
    [LabelFormat::Parquet, LabelFormat::Json]
        .into_iter()
        .map(|f| super::label::labels_path(dir, scene, object_rel, f))
        .find(|p| p.is_file())
}

pub fn run(c: &Config) -> Result<i32> {
    let (m, _) = load_manifest(&c.dataset)?;
    let work = split_objects(&m, &c.split, &c.dataset)?;
    let mut objects: Vec<(ArticulationType, Vec<bool>)> = Vec::new();
    let mut first: Option<(mpao::candidates::GridSpec, Vec<Vec<f64>>)> = None;
    for (s, o) in &work {
        let path = find_labels(&c.labels, &s.name, o).ok_or_else(|| {
            Error::usage(format!("no labels of {o} in {} (run `mpao label --dataset` first)", c.labels.display()))
        })?;
        let l = mpao::io::labels::read_labels(&path)?;
        let t = ArticulationType::ALL
            .into_iter()
            .find(|t| t.name() == l.articulation)
            .ok_or_else(|| Error::invalid(&path, "articulation", format!("unknown type '{}'", l.articulation)))?;
        match &first {
            None => first = Some((l.grid.clone(), l.arm_configs.clone())),
            Some((g, a)) if *g != l.grid || *a != l.arm_configs => {
                return Err(Error::invalid(
                    &path,
                    "grid",
                    "labels of this split were made with different grids or arm configurations",
                ));
            }
            Some(_) => {}
        }
        objects.push((t, l.candidates.iter().map(|c| c.outcome.success).collect()));
    }
    let (grid, arms) = first.expect("split_objects returns at least one object");
    let provenance = format!(
        "mpao {} prior --labels {} --dataset {} --split {}",
        env!("CARGO_PKG_VERSION"),
        c.labels.display(),
        c.dataset.display(),
        c.split
    );
    let prior = Prior::from_labels(&grid, &arms, objects.iter().map(|(t, f)| (*t, f.as_slice())), provenance)?;
    write_json(&c.out, &prior)?;
    println!("prior of {} objects ({} split) -> {}", objects.len(), c.split, c.out.display());
    for (k, r) in &prior.types {
        let solvable = r.rates.iter().filter(|&&v| v > 0.0).count();
        let best = r.rates.iter().copied().fold(0.0f64, f64::max);
        println!("  {k:<22} {:>4} objects, {solvable:>5} candidates ever feasible, best rate {best:.2}", r.objects);
    }
    Ok(0)
}

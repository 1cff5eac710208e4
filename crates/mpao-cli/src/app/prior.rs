//! `mpao prior`: the paper's "No NN" baseline — per articulation type, each candidate's success
//! rate over a split's labels — as an `mpao.prior` v1 file.

use mpao::Exit;
use mpao::io::labels::find_labels;
use mpao::io::write_json;
use mpao::pipeline::{Dataset, check_labels_present};
use mpao::search::Prior;
use mpao::split::Splits;
use mpao::{Error, Result};
use std::path::PathBuf;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// Labels folder (`label --dataset`).
    #[arg(long)]
    pub labels: PathBuf,
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Split whose labels make the prior.
    #[arg(long, default_value = "train")]
    pub split: Splits,
    /// The prior file to write (`mpao.prior`, for --scorer prior:FILE).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(c: &Config) -> Result<Exit> {
    let ds = Dataset::open(&c.dataset)?;
    let work = ds.objects(c.split)?;
    check_labels_present(&c.labels, &work)?;
    let mut objects: Vec<(mpao::object::ArticulationType, Vec<bool>)> = Vec::new();
    let mut first: Option<(mpao::candidates::GridSpec, Vec<Vec<f64>>)> = None;
    for w in &work {
        let path = find_labels(&c.labels, &w.scene.name, w.object).ok_or_else(|| {
            Error::mismatch(format!(
                "no labels of {} in {} (run `mpao label --dataset` first)",
                w.object,
                c.labels.display()
            ))
        })?;
        let l = mpao::io::labels::read_labels(&path)?;
        let t = l.articulation;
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
        // Labels of several grasps give a rate per (candidate, grasp) pair.
        objects.push((t, l.candidates.iter().map(|c| c.outcome.success).collect()));
    }
    let (grid, arms) = first.expect("Dataset::objects returns at least one object");
    let provenance = format!(
        "mpao {} prior --labels {} --dataset {} --split {}",
        env!("CARGO_PKG_VERSION"),
        c.labels.display(),
        c.dataset.display(),
        c.split
    );
    let prior = Prior::from_labels(&grid, &arms, objects.iter().map(|(t, f)| (*t, f.as_slice())), provenance)?;
    write_json(&c.out, &prior)?;
    let grasps = match prior.grasps {
        1 => String::new(),
        k => format!(", rates of (candidate, grasp) pairs for {k} grasps per handle"),
    };
    println!("prior of {} objects ({} split{grasps}) -> {}", objects.len(), c.split, c.out.display());
    for (k, r) in &prior.types {
        let solvable = r.rates.iter().filter(|&&v| v > 0.0).count();
        let best = r.rates.iter().copied().fold(0.0f64, f64::max);
        println!("  {k:<22} {:>4} objects, {solvable:>5} candidates ever feasible, best rate {best:.2}", r.objects);
    }
    Ok(Exit::Ok)
}

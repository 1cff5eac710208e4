//! `mpao merge`: after sharded runs, checks that every object of a split has labels and writes
//! `DIR/index.json`.

use mpao::io::dataset::load_manifest;
use mpao::io::format;
use mpao::io::labels::{LabelFormat, is_done, labels_path};
use mpao::io::reports::{LabelledObject, LabelsIndex};
use mpao::split::Splits;
use mpao::{Exit, Result};
use std::path::PathBuf;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// The labels folder the shards wrote into.
    pub dir: PathBuf,
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Split whose objects must all have labels.
    #[arg(long, default_value = "all")]
    pub split: Splits,
    /// Format of the labels to look for (as `label --format`).
    #[arg(long, value_enum, default_value = "parquet")]
    pub format: LabelFormat,
}

pub fn run(c: &Config) -> Result<Exit> {
    let (m, _) = load_manifest(&c.dataset)?;
    let mut present = Vec::new();
    let mut missing = Vec::new();
    for s in m.scenes_of(c.split) {
        for o in &s.objects {
            let p = labels_path(&c.dir, &s.name, o, c.format);
            if is_done(&p) {
                let rel = p.strip_prefix(&c.dir).unwrap_or(&p).display().to_string();
                present.push(LabelledObject { scene: s.name.clone(), object: o.clone(), labels: rel });
            } else {
                missing.push(o.clone());
            }
        }
    }
    let index = c.dir.join("index.json");
    let (n_present, n_missing) = (present.len(), missing.len());
    let file = LabelsIndex { split: c.split.to_string(), objects: present, missing };
    format::write(&index, &file)?;
    println!("{n_present} objects labeled, {n_missing} missing -> {}", index.display());
    for o in &file.missing {
        println!("  missing: {o}");
    }
    Ok(if file.missing.is_empty() { Exit::Ok } else { Exit::BadInput })
}

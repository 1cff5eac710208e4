//! `mpao merge`: after sharded runs, checks that every object of a split has labels and writes
//! `DIR/index.json`.

use mpao::io::dataset::load_manifest;
use mpao::io::labels::{LabelFormat, is_done, labels_path};
use mpao::io::write_json;
use mpao::split::Splits;
use mpao::{Exit, Result};
use serde_json::json;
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
                present.push(json!({"scene": s.name, "object": o, "labels": rel}));
            } else {
                missing.push(o.clone());
            }
        }
    }
    let index = c.dir.join("index.json");
    write_json(
        &index,
        &json!({"format": "mpao.labels_index", "version": 1, "split": c.split, "objects": present, "missing": missing}),
    )?;
    println!("{} objects labeled, {} missing -> {}", present.len(), missing.len(), index.display());
    for o in &missing {
        println!("  missing: {o}");
    }
    Ok(if missing.is_empty() { Exit::Ok } else { Exit::BadInput })
}

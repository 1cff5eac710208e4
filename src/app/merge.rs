//! `mpao merge`: after sharded runs, checks that every object of a split has labels and writes
//! `DIR/index.json`.

use super::label::{is_done, labels_path};
use mpao::Result;
use mpao::io::dataset::load_manifest;
use mpao::io::labels::LabelFormat;
use mpao::io::write_json;
use serde_json::json;
use std::path::PathBuf;

pub struct Config {
    pub dir: PathBuf,
    pub dataset: PathBuf,
    pub split: String,
    pub format: LabelFormat,
}

pub fn run(c: &Config) -> Result<i32> {
    let (m, _) = load_manifest(&c.dataset)?;
    let mut present = Vec::new();
    let mut missing = Vec::new();
    for s in m.split(&c.split) {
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
    Ok(if missing.is_empty() { 0 } else { 1 })
}

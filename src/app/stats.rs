//! `mpao stats`: success rates over Θ per articulation type and failure reason, from a labels
//! folder (Parquet files are read by their header and `reason` column only).

use mpao::feasibility::{FailureReason, SUCCESS};
use mpao::io::labels::{find_label_files, read_summary};
use mpao::{Error, Result};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::PathBuf;

pub struct Config {
    pub dir: PathBuf,
    pub json: bool,
}

/// Per articulation type.
#[derive(Default)]
struct Totals {
    objects: usize,
    objects_solved: usize,
    candidates: usize,
    successes: usize,
    reasons: BTreeMap<String, usize>,
}

pub fn run(c: &Config) -> Result<i32> {
    let files = find_label_files(&c.dir);
    if files.is_empty() {
        return Err(Error::usage(format!("no *.labels.parquet or *.labels.json under {}", c.dir.display())));
    }
    let mut by: BTreeMap<String, Totals> = BTreeMap::new();
    // A bad file is reported and left out; the others still count (exit code 1 at the end).
    let mut bad = 0;
    for f in &files {
        let s = match read_summary(f) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {e}");
                bad += 1;
                continue;
            }
        };
        let t = by.entry(s.family).or_insert_with(|| Totals {
            reasons: std::iter::once(SUCCESS)
                .chain(FailureReason::ALL.iter().map(|r| r.name()))
                .map(|n| (n.to_string(), 0))
                .collect(),
            ..Totals::default()
        });
        let successes = s.reasons.iter().filter(|r| *r == SUCCESS).count();
        t.objects += 1;
        t.objects_solved += (successes > 0) as usize;
        t.candidates += s.reasons.len();
        t.successes += successes;
        for r in s.reasons {
            *t.reasons.entry(r).or_default() += 1;
        }
    }
    if c.json {
        let v: serde_json::Map<_, _> = by
            .iter()
            .map(|(k, t)| {
                (
                    k.clone(),
                    json!({"objects": t.objects, "objects_with_a_feasible_candidate": t.objects_solved,
                        "candidates": t.candidates, "successes": t.successes,
                        "success_rate": t.successes as f64 / t.candidates as f64, "reasons": t.reasons}),
                )
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v).expect("json"));
        return Ok(if bad > 0 { 1 } else { 0 });
    }
    println!(
        "{:<16} {:>7} {:>14} {:>10} {:>9}   failure reasons (share of candidates)",
        "type", "objects", "any feasible", "candidates", "success"
    );
    for (k, t) in &by {
        let reasons: Vec<String> = t
            .reasons
            .iter()
            .filter(|(n, v)| *n != SUCCESS && **v > 0)
            .map(|(n, v)| format!("{n} {:.1}%", 100.0 * *v as f64 / t.candidates as f64))
            .collect();
        println!(
            "{:<16} {:>7} {:>13.1}% {:>10} {:>8.2}%   {}",
            k,
            t.objects,
            100.0 * t.objects_solved as f64 / t.objects as f64,
            t.candidates,
            100.0 * t.successes as f64 / t.candidates as f64,
            reasons.join(", ")
        );
    }
    if bad > 0 {
        println!("{bad} of {} label files could not be read (see the errors above)", files.len());
    }
    Ok(if bad > 0 { 1 } else { 0 })
}

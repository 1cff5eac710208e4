//! `mpao stats --table2` on the embedded test split's labels: every figure recomputed here
//! from the label files, and the paper's own beside them.

mod common;

use common::{mpao, s};
use std::collections::BTreeMap;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

#[test]
fn table2_figures_follow_from_the_labels_beside_the_papers() {
    let dir = tempfile::tempdir().unwrap();
    let (labels, out) = (dir.path().join("labels"), dir.path().join("t2"));
    let o = mpao(&["label", "--dataset", s(&common::embedded()), "--split", "test", "--out", s(&labels)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = mpao(&["stats", s(&labels), "--table2", "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(std::fs::read_to_string(out.join("table2.md")).unwrap(), md);

    // The label files by type, read here.
    let mut by: BTreeMap<String, Vec<mpao::labels::LabelFile>> = BTreeMap::new();
    for f in mpao::io::labels::find_label_files(&labels) {
        let l = mpao::io::labels::read_labels(&f).unwrap();
        by.entry(l.family.to_string()).or_default().push(l);
    }
    let mut rd = csv::Reader::from_path(out.join("table2.csv")).unwrap();
    let header = rd.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), by.len());
    let col = |r: &csv::StringRecord, name: &str| -> f64 {
        r[header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))].parse().unwrap()
    };
    for r in &rows {
        let files = &by[&r[0]];
        let solved: Vec<_> = files.iter().filter(|l| l.candidates.iter().any(|c| c.outcome.success)).collect();
        assert_eq!(col(r, "objects") as usize, files.len());
        assert_eq!(col(r, "solved") as usize, solved.len());
        assert!((col(r, "success_pct") - 100.0 * solved.len() as f64 / files.len() as f64).abs() < 1e-9);
        let ok: Vec<_> = files.iter().flat_map(|l| &l.candidates).filter(|c| c.outcome.success).collect();
        assert_eq!(col(r, "plans") as usize, ok.len());
        let t = median(ok.iter().map(|c| c.outcome.max_translation).collect());
        assert!((col(r, "translation_median_m") - t).abs() < 1e-12, "{}", &r[0]);
        // A random order's expected tries: simulated here over 2000 shuffles per object.
        let mut rng = 12345u64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            rng
        };
        let sim: Vec<f64> = solved
            .iter()
            .map(|l| {
                let feasible: Vec<bool> = l.candidates.iter().map(|c| c.outcome.success).collect();
                let mut total = 0usize;
                for _ in 0..2000 {
                    let mut idx: Vec<usize> = (0..feasible.len()).collect();
                    for i in (1..idx.len()).rev() {
                        idx.swap(i, (next() % (i as u64 + 1)) as usize);
                    }
                    total += idx.iter().position(|&i| feasible[i]).unwrap() + 1;
                }
                total as f64 / 2000.0
            })
            .collect();
        let (got, want) = (col(r, "initializations_median"), median(sim));
        assert!((got - want).abs() <= 0.1 * want + 1.0, "{}: {got} vs simulated {want}", &r[0]);
        assert!(col(r, "paper_success_pct") > 40.0 && col(r, "paper_seconds") > 9.0);
    }
    assert!(md.contains("| prismatic |") && md.contains("99.1 %"), "{md}");
}

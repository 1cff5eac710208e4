//! `mpao stats --table2` and `--fig5` on the embedded test split's labels: every figure
//! recomputed here from the label files (Table 2 with the paper's own beside it); a deviation
//! failure's whole-path measurement against a full decode of the same plan; label files from
//! before that measurement still read.

use crate::common;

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

/// Labels of the embedded test split with the paper's decoder (deviation failures to measure).
fn paper_labels(dir: &std::path::Path) -> std::path::PathBuf {
    let labels = dir.join("paper");
    let o = mpao(&[
        "label",
        "--dataset",
        s(&common::embedded()),
        "--split",
        "test",
        "--decoder",
        "paper",
        "--out",
        s(&labels),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    labels
}

#[test]
fn a_deviation_failure_records_its_whole_path_as_a_full_decode_measures_it() {
    let dir = tempfile::tempdir().unwrap();
    let labels = paper_labels(dir.path());
    let ds = mpao::pipeline::Dataset::open(&common::embedded()).unwrap();
    let mut checked = 0;
    for item in ds.objects(mpao::split::Splits::Only(mpao::split::Split::Test)).unwrap() {
        let obj = ds.load_object(item).unwrap();
        let file = mpao::io::labels::find_labels(&labels, &item.scene.name, item.object).unwrap();
        let l = mpao::io::labels::read_labels(&file).unwrap();
        for c in l.candidates.iter().filter(|c| c.outcome.reason_name() == "deviation").take(3) {
            let Some(mpao::feasibility::Failure::Deviation { whole: Some(w), .. }) = &c.outcome.failure else {
                panic!("{}: candidate {} has no whole-path measurement", obj.id, c.index.index);
            };
            let plan = dir.path().join("plan.json");
            let o = mpao(&[
                "plan",
                "--scene",
                s(&ds.mesh_path(item.scene)),
                "--object",
                s(&ds.root.join(item.object)),
                "--candidate",
                &c.index.index.to_string(),
                "--decoder",
                "paper",
                "--out",
                s(&plan),
            ]);
            assert!(o.status.success());
            let p: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
            let steps = p["steps"].as_array().unwrap();
            let max = |k: &str| steps.iter().map(|s| s[k].as_f64().unwrap()).fold(0.0, f64::max);
            assert_eq!(w.max_translation, max("translation"), "{} {}", obj.id, c.index.index);
            assert_eq!(w.max_rotation, max("rotation"));
            let free = steps.iter().all(|s| s["collisions"].as_array().unwrap().is_empty());
            assert_eq!(w.collision_free, free);
            checked += 1;
        }
    }
    assert!(checked >= 4, "only {checked} deviation failures checked");
}

#[test]
fn fig5_shares_follow_from_the_labels_and_older_files_are_named_incomplete() {
    let dir = tempfile::tempdir().unwrap();
    let labels = paper_labels(dir.path());
    let out = dir.path().join("f5");
    let o = mpao(&["stats", s(&labels), "--fig5", "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(out.join("fig5.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    // Recomputed here: at the method's 0.01 the plans through IK and collisions are the
    // successes and the collision-free deviation failures below 0.01 in both.
    let mut by: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    for f in mpao::io::labels::find_label_files(&labels) {
        let l = mpao::io::labels::read_labels(&f).unwrap();
        let e = by.entry(l.family.to_string()).or_default();
        for c in &l.candidates {
            match &c.outcome.failure {
                None => {
                    e.0 += 1;
                    e.1 += 1;
                }
                Some(mpao::feasibility::Failure::Deviation { whole: Some(w), .. }) if w.collision_free => {
                    e.1 += 1;
                    e.0 += (w.max_translation < 0.01 && w.max_rotation < 0.01) as usize;
                }
                _ => {}
            }
        }
    }
    let mut rd = csv::Reader::from_path(out.join("fig5.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    for (fam, (within, plans)) in &by {
        let mine: Vec<&csv::StringRecord> = rows.iter().filter(|r| &r[0] == fam).collect();
        assert_eq!(mine.len(), 21, "{fam}");
        let at = mine.iter().find(|r| (r[1].parse::<f64>().unwrap() - 0.01).abs() < 1e-9).unwrap();
        assert_eq!(at[2].parse::<usize>().unwrap(), *plans, "{fam}");
        if *plans > 0 {
            let both: f64 = at[5].parse().unwrap();
            assert!((both - *within as f64 / *plans as f64).abs() < 1e-12, "{fam}: {both} vs {within}/{plans}");
        }
        // Shares never fall as the tolerance grows.
        for w in mine.windows(2) {
            for (k, (a, b)) in w[0].iter().zip(w[1].iter()).enumerate().skip(3) {
                let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
                assert!(a.is_nan() || b >= a, "{fam}: column {k} falls");
            }
        }
    }
    assert!(by.values().any(|(w, p)| w < p), "some plan off the path at 0.01: {by:?}");

    // A file written before the measurement existed (without its columns) still reads, and the
    // figure says its deviation failures are left out.
    let old = dir.path().join("old");
    let devs_of =
        |l: &mpao::labels::LabelFile| l.candidates.iter().filter(|c| c.outcome.reason_name() == "deviation").count();
    let (f, l) = mpao::io::labels::find_label_files(&labels)
        .into_iter()
        .map(|f| {
            let l = mpao::io::labels::read_labels(&f).unwrap();
            (f, l)
        })
        .max_by_key(|(_, l)| devs_of(l))
        .unwrap();
    let devs = devs_of(&l);
    assert!(devs > 0);
    std::fs::create_dir_all(&old).unwrap();
    strip_whole_columns(&f, &old.join(f.file_name().unwrap()));
    let back = mpao::io::labels::read_labels(&old.join(f.file_name().unwrap())).unwrap();
    let mut want = l.clone();
    for c in &mut want.candidates {
        if let Some(mpao::feasibility::Failure::Deviation { whole, .. }) = &mut c.outcome.failure {
            *whole = None;
        }
    }
    assert!(back == want);
    let o = mpao(&["stats", s(&old), "--fig5"]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("{devs} deviation failures carry no whole-path measurement")), "{err}");
}

/// A copy of a Parquet labels file without the whole-path columns (as files before them).
fn strip_whole_columns(from: &std::path::Path, to: &std::path::Path) {
    use parquet::arrow::ArrowWriter;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    use parquet::file::properties::WriterProperties;
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(from).unwrap()).unwrap();
    let kv = b.metadata().file_metadata().key_value_metadata().cloned();
    let batches: Vec<_> = b.build().unwrap().map(|r| r.unwrap()).collect();
    let keep: Vec<usize> = (0..batches[0].num_columns())
        .filter(|&i| !batches[0].schema().field(i).name().starts_with("fail_whole"))
        .collect();
    let batches: Vec<_> = batches.iter().map(|b| b.project(&keep).unwrap()).collect();
    let props = WriterProperties::builder().set_key_value_metadata(kv).build();
    let mut w = ArrowWriter::try_new(std::fs::File::create(to).unwrap(), batches[0].schema(), Some(props)).unwrap();
    for b in &batches {
        w.write(b).unwrap();
    }
    w.close().unwrap();
}

//! The search commands on the embedded dataset's test split: `eval --decode` against the labels,
//! the labels scorer's single try, `prior` against a count by hand, `score`, `search` with
//! ik-init, and bad input.

use mpao::io::labels::read_labels;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

use crate::common;
use common::{embedded, mpao, s};

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// Labels of the embedded test split, made once for all tests of this file.
fn labels() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        let o = mpao(&["label", "--dataset", s(&embedded()), "--split", "test", "--out", s(d.path())]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        d
    })
    .path()
}

fn object(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let scene = embedded().join("bathroom_008");
    (
        scene.join("scene.obj"),
        scene.join("objects").join(format!("{name}.json")),
        labels().join("bathroom_008").join(format!("{name}.labels.parquet")),
    )
}

fn prior_of_test_split(dir: &Path) -> PathBuf {
    let p = dir.join("prior.json");
    let o = mpao(&["prior", "--labels", s(labels()), "--dataset", s(&embedded()), "--split", "test", "--out", s(&p)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    p
}

#[test]
fn eval_decode_agrees_with_the_labels_and_the_labels_scorer_needs_one_try() {
    let dir = tempfile::tempdir().unwrap();
    let prior = prior_of_test_split(dir.path());
    let out = dir.path().join("eval");
    let prior_arg = format!("prior:{}", s(&prior));
    let ds = embedded();
    let args = ["eval", "--dataset", s(&ds), "--split", "test", "--labels", s(labels())];
    let scorers = ["--scorer", "random:5", "--scorer", "labels", "--scorer", &prior_arg];
    let o = mpao(&[&args[..], &scorers[..], &["--decode", "--out", s(&out)]].concat());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("search and labels agree on every try of every object"), "{stdout}");
    let e = json(&out.join("eval.json"));
    assert_eq!(e["disagreements"].as_array().unwrap().len(), 0);
    // The same from the labels alone (no decoding) gives the same tries.
    let quick = dir.path().join("quick");
    let o = mpao(&[&args[..], &scorers[..], &["--out", s(&quick)]].concat());
    assert!(o.status.success());
    let q = json(&quick.join("eval.json"));
    let tries = |v: &serde_json::Value| -> Vec<serde_json::Value> {
        v["objects"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|s| s["results"].as_array().unwrap().iter().map(|r| r["tries"].clone()))
            .collect()
    };
    assert_eq!(tries(&e), tries(&q));
    // The labels scorer: 1 try on each solvable object, none on the others; and solvability is
    // what the label files say.
    let per: BTreeMap<String, &serde_json::Value> = e["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["scorer"].as_str().unwrap().to_string(), &s["results"]))
        .collect();
    let mut solvable = 0;
    for r in per["labels"].as_array().unwrap() {
        let name = r["object"].as_str().unwrap();
        let l = read_labels(&labels().join("bathroom_008").join(format!("{name}.labels.parquet"))).unwrap();
        assert_eq!(r["solvable"].as_bool().unwrap(), l.successes > 0, "{name}");
        if l.successes > 0 {
            solvable += 1;
            assert_eq!(r["tries"], 1, "{name}");
        } else {
            assert!(r["tries"].is_null(), "{name}");
        }
    }
    assert!(solvable >= 2, "the test split has solvable objects");
    // Outputs: table, per-object and curve CSVs, the curves as JSON, a PNG and a recording.
    let table = std::fs::read_to_string(out.join("table.csv")).unwrap();
    assert!(table.starts_with("family,scorer,objects,solvable,solved,solved_percent,median_tries"), "{table}");
    let curves = std::fs::read_to_string(out.join("curves.csv")).unwrap();
    let families = e["table"].as_array().unwrap().len() / 3;
    assert_eq!(curves.lines().count(), 1 + 3 * families * 7040);
    let png = image::open(out.join("curves.png")).unwrap();
    assert_eq!((png.width(), png.height()), (1200, 900));
    assert!(out.join("eval.rrd").is_file());
}

#[test]
fn prior_command_is_the_success_rate_counted_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let p = json(&prior_of_test_split(dir.path()));
    assert_eq!((p["format"].as_str(), p["version"].as_u64()), (Some("mpao.prior"), Some(1)));
    let mut by_type: BTreeMap<String, (usize, Vec<f64>)> = BTreeMap::new();
    for e in std::fs::read_dir(labels().join("bathroom_008")).unwrap().flatten() {
        let l = read_labels(&e.path()).unwrap();
        let t = by_type.entry(l.articulation.name().to_string()).or_insert_with(|| (0, vec![0.0; 7040]));
        t.0 += 1;
        for c in &l.candidates {
            t.1[c.index.index] += c.outcome.success as u8 as f64;
        }
    }
    assert_eq!(p["types"].as_object().unwrap().len(), by_type.len());
    for (k, (n, sums)) in by_type {
        let t = &p["types"][&k];
        assert_eq!(t["objects"].as_u64().unwrap() as usize, n, "{k}");
        let rates: Vec<f64> = t["rates"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let want: Vec<f64> = sums.iter().map(|v| v / n as f64).collect();
        assert_eq!(rates, want, "{k}");
    }
}

#[test]
fn ik_init_finds_a_plan_for_an_embedded_drawer() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, obj, _) = object("bathroom_008_01_drawer");
    let plan = dir.path().join("plan.json");
    let o = mpao(&["search", "--scene", s(&scene), "--object", s(&obj), "--scorer", "ik-init", "--out", s(&plan)]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("ik-init:0 found a feasible plan"), "{stdout}");
    let p = json(&plan);
    assert_eq!(p["format"], "mpao.plan");
    assert_eq!(p["success"], true);
    assert!(p["candidate"].is_null(), "an ik-init base is off the grid");
    assert_eq!(p["search"]["found"], true);
    assert!(p["search"]["ik_attempts"].as_u64().unwrap() >= p["search"]["tries"].as_u64().unwrap());
    assert!(p["steps"].as_array().unwrap().len() > 10);
}

#[test]
fn scores_are_written_in_index_order_and_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, obj, lab) = object("bathroom_008_03_vanity_door");
    let score = |scorer: &str, out: &Path, extra: &[&str]| {
        mpao(
            &[&["score", "--scene", s(&scene), "--object", s(&obj), "--scorer", scorer, "--out", s(out)][..], extra]
                .concat(),
        )
    };
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    assert!(score("random:3", &a, &[]).status.success());
    assert!(score("random:3", &b, &[]).status.success());
    let (ja, jb) = (json(&a), json(&b));
    assert_eq!(ja["scores"], jb["scores"]);
    assert_eq!((ja["format"].as_str(), ja["scorer"].as_str()), (Some("mpao.scores"), Some("random:3")));
    assert_eq!(ja["scores"].as_array().unwrap().len(), 7040);
    assert_eq!(ja["inputs"]["seed"], 3);
    // The labels scorer: 1 where the label file says feasible, else 0.
    let o = score("labels", &a, &[]);
    assert_eq!(o.status.code(), Some(2), "a missing --labels is a command-line mistake");
    assert!(String::from_utf8_lossy(&o.stderr).contains("needs the labels"));
    assert!(score("labels", &a, &["--labels", s(&lab)]).status.success());
    let l = read_labels(&lab).unwrap();
    let want: Vec<f64> = l.candidates.iter().map(|c| c.outcome.success as u8 as f64).collect();
    let got: Vec<f64> = json(&a)["scores"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(got, want);
    // ik-init makes its own candidates: no scores over Θ.
    let o = score("ik-init", &a, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("ik-init makes its own candidates: it does not score"));
}

#[test]
fn bad_scorers_and_priors_are_named_and_a_search_without_a_plan_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, obj, _) = object("bathroom_008_00_toilet_lid");
    let search = |scorer: &str, extra: &[&str]| {
        mpao(&[&["search", "--scene", s(&scene), "--object", s(&obj), "--scorer", scorer][..], extra].concat())
    };
    let err = |o: &Output| String::from_utf8_lossy(&o.stderr).into_owned();
    let o = search("bogus", &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("unknown scorer"), "{}", err(&o));
    let missing = dir.path().join("missing.json");
    let o = search(&format!("prior:{}", s(&missing)), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("missing.json"), "{}", err(&o));
    // A prior whose rates do not fit the grid.
    let bad = dir.path().join("bad.json");
    let p = prior_of_test_split(dir.path());
    let mut v = json(&p);
    v["types"]["prismatic"]["rates"] = serde_json::json!([0.5, 0.5]);
    std::fs::write(&bad, v.to_string()).unwrap();
    let o = search(&format!("prior:{}", s(&bad)), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("bad.json") && err(&o).contains("2 rates"), "{}", err(&o));
    assert!(!err(&o).contains("panicked"));
    // The toilet lid has no feasible candidate: the budget runs out, exit code 3.
    let o = search("random:1", &["--max-tries", "5"]);
    assert_eq!(o.status.code(), Some(3), "{}", err(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("no feasible plan in 5 tries"));
}

#[test]
fn blend_is_the_model_plus_the_weighted_smoothed_prior_log_odds() {
    let dir = tempfile::tempdir().unwrap();
    let prior = prior_of_test_split(dir.path());
    let (scene, obj, _) = object("bathroom_008_03_vanity_door");
    let scores = |scorer: &str| -> (Output, Vec<f64>, serde_json::Value) {
        let out = dir.path().join("scores.json");
        let _ = std::fs::remove_file(&out);
        let o = mpao(&["score", "--scene", s(&scene), "--object", s(&obj), "--scorer", scorer, "--out", s(&out)]);
        if !o.status.success() {
            return (o, vec![], serde_json::Value::Null);
        }
        let j = json(&out);
        let v = j["scores"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        (o, v, j)
    };
    let (_, model, _) = scores("onnx");
    let (_, rates, pj) = scores(&format!("prior:{}", s(&prior)));
    assert_eq!((model.len(), rates.len()), (7040, 7040));
    let ty = pj["inputs"]["rates_of"].as_str().unwrap().to_string();
    let n = json(&prior)["types"][&ty]["objects"].as_f64().unwrap();
    assert!(n >= 1.0, "{ty}");
    // Weight 0 is the model; otherwise the model's logit plus W · ln((s + ½) / (n − s + ½)).
    let (_, zero, _) = scores(&format!("blend:{},0", s(&prior)));
    assert_eq!(zero, model);
    for w in [0.7, 3.0] {
        let (o, blend, bj) = scores(&format!("blend:{},{w}", s(&prior)));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(bj["inputs"]["weight"], w);
        assert_eq!(bj["scorer"].as_str().unwrap(), format!("blend:{},{w}", s(&prior)));
        for i in 0..7040 {
            let s_ = rates[i] * n;
            let want = model[i] + w * ((s_ + 0.5) / (n - s_ + 0.5)).ln();
            assert!((blend[i] - want).abs() <= 1e-9 * want.abs().max(1.0), "candidate {i}: {} vs {want}", blend[i]);
        }
    }
    // `blend` alone: the shipped prior, the default weight and the shipped model, as when each
    // is given as a file.
    let (model_file, prior_file) = (dir.path().join("m.onnx"), dir.path().join("p.json"));
    std::fs::write(&model_file, mpao::search::learned::SHIPPED).unwrap();
    std::fs::write(&prior_file, mpao::search::blend::SHIPPED_PRIOR).unwrap();
    let (_, a, aj) = scores("blend");
    let (_, b, _) =
        scores(&format!("blend:{},{},{}", s(&prior_file), mpao::search::blend::DEFAULT_WEIGHT, s(&model_file)));
    assert_eq!(a, b);
    assert_ne!(a, model);
    assert_eq!(aj["scorer"], "blend");
    assert_eq!(aj["inputs"]["prior"]["prior"], "assets/models/scorer.prior.json");
    // Bad input: a bad weight, a model of another kind, a missing prior.
    let err = |o: &Output| String::from_utf8_lossy(&o.stderr).into_owned();
    let detector = dir.path().join("detector.onnx");
    std::fs::write(&detector, std::fs::read(common::root().join("assets/models/detector.onnx")).unwrap()).unwrap();
    for (arg, code, says) in [
        (format!("blend:{},-1", s(&prior)), 2, "weight W must be a number ≥ 0, not '-1'"),
        (format!("blend:{},NaN", s(&prior)), 2, "not 'NaN'"),
        (format!("blend:{},1,{}", s(&prior), s(&detector)), 1, "detector.onnx"),
        (format!("blend:{}", s(&dir.path().join("none.json"))), 1, "none.json"),
    ] {
        let (o, _, _) = scores(&arg);
        assert_eq!(o.status.code(), Some(code), "{arg}: {}", err(&o));
        assert!(err(&o).contains(says) && !err(&o).contains("panicked"), "{arg}: {}", err(&o));
    }
}

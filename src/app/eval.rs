//! `mpao eval`: every scorer on every object of a split — tries to the first feasible plan, from
//! the labels (or, with `--decode`, by really searching and checking that the search agrees with
//! the labels) — and the paper's table and success-vs-tries curves, written as JSON, CSV, a PNG
//! plot and a Rerun recording.

use super::prior::find_labels;
use super::search::{Budget, ScorerSpec, read_matching_labels, run_search};
use super::{Decode, SceneCache, object_progress, split_objects};
use mpao::feasibility::Outcome;
use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::{write_atomic, write_json};
use mpao::search::eval::{FAMILIES, ObjectResult, Row, curve, rows};
use mpao::search::{ScoreInput, tries_from_labels};
use mpao::{Error, Result};
use serde_json::json;
use std::path::{Path, PathBuf};

pub struct Config {
    pub dataset: PathBuf,
    pub split: String,
    pub labels: PathBuf,
    pub scorers: Vec<ScorerSpec>,
    pub out: PathBuf,
    /// Really search (decode each try) instead of reading the labels.
    pub decode_mode: bool,
    pub budget: Budget,
    pub decode: Decode,
    /// A live sink that also gets the curves' recording.
    pub live: Option<mpao::record::Sink>,
}

/// What went wrong with one object (recorded; the evaluation goes on).
struct Skipped {
    object: String,
    error: String,
}

pub fn run(c: &Config) -> Result<i32> {
    let d = &c.decode;
    let (m, root) = load_manifest(&c.dataset)?;
    let work = split_objects(&m, &c.split, &c.dataset)?;
    let robots = d.robots()?;
    let n = d.grid.count(d.arms.len());
    let mut results: Vec<Vec<ObjectResult>> = c.scorers.iter().map(|_| Vec::new()).collect();
    let mut skipped: Vec<Skipped> = Vec::new();
    let mut disagreements: Vec<String> = Vec::new();
    let mut scenes = SceneCache::default();
    let bar = object_progress(work.len());
    for (s, o) in &work {
        bar.set_message(o.to_string());
        let one = (|| -> Result<()> {
            let path = find_labels(&c.labels, &s.name, o)
                .ok_or_else(|| Error::usage(format!("no labels of {o} in {}", c.labels.display())))?;
            let obj = load_object(&root.join(o))?;
            let l = read_matching_labels(&path, d, &obj.id)?;
            let outcomes: Vec<Outcome> = l.into_outcomes();
            let feasible: Vec<bool> = outcomes.iter().map(|o| o.success).collect();
            let solvable = feasible.iter().any(|&f| f);
            let mesh = root.join(&s.mesh);
            let scene = scenes.get(&s.name, &mesh, d.up)?;
            let stat = scene.without_part(&obj).map_err(|e| e.in_file(&mesh))?;
            let obstacles = d.obstacles(scene, &stat, &obj)?;
            let checker = d.checker(&obj, &obstacles, &robots)?;
            let base = |tries: Option<usize>, tried: usize, seconds: Option<f64>, ik: Option<usize>| ObjectResult {
                object: obj.id.clone(),
                scene: s.name.clone(),
                articulation: obj.articulation.name().into(),
                family: obj.articulation.family().into(),
                solvable,
                tries,
                tried,
                seconds,
                ik_attempts: ik,
            };
            for (k, spec) in c.scorers.iter().enumerate() {
                let r = match spec {
                    ScorerSpec::Grid(scorer) if !c.decode_mode => {
                        let input = ScoreInput {
                            obj: &obj,
                            scene,
                            grid: &d.grid,
                            arm_configs: &d.arms,
                            labels: Some(&outcomes),
                        };
                        let scores = scorer.score(&input)?;
                        let t = tries_from_labels(&scores, &feasible).filter(|&t| t <= c.budget.max_tries);
                        base(t, t.unwrap_or(c.budget.max_tries.min(n)), None, None)
                    }
                    _ => {
                        let run = run_search(spec, &checker, scene, Some(&outcomes), c.budget)?;
                        let r = &run.result;
                        if let Some(scores) = &run.scores {
                            // The search and the labels must agree: every try's outcome is its
                            // label, and the tries counted are those the labels predict.
                            for t in &r.tries {
                                let i = t.index.expect("grid scorers try grid candidates");
                                if t.outcome != outcomes[i] {
                                    disagreements.push(format!(
                                        "{} {}: candidate {i} decoded {} but labelled {}",
                                        obj.id,
                                        spec.short(),
                                        t.outcome.reason_name(),
                                        outcomes[i].reason_name()
                                    ));
                                }
                            }
                            let expect = tries_from_labels(scores, &feasible).filter(|&t| t <= c.budget.max_tries);
                            if expect != r.tries_to_success() {
                                disagreements.push(format!(
                                    "{} {}: search needed {:?} tries, labels say {expect:?}",
                                    obj.id,
                                    spec.short(),
                                    r.tries_to_success()
                                ));
                            }
                        }
                        let ik = matches!(spec, ScorerSpec::IkInit { .. }).then_some(r.ik_attempts);
                        base(r.tries_to_success(), r.tries.len(), Some(r.seconds), ik)
                    }
                };
                results[k].push(r);
            }
            Ok(())
        })();
        if let Err(e) = one {
            bar.println(format!("error: {o}: {e}"));
            skipped.push(Skipped { object: o.to_string(), error: e.to_string() });
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let names: Vec<String> = c.scorers.iter().map(|s| s.short()).collect();
    let table: Vec<Row> = names.iter().zip(&results).flat_map(|(nm, r)| rows(nm, r)).collect();
    print_table(&table, c.decode_mode || c.scorers.iter().any(|s| matches!(s, ScorerSpec::IkInit { .. })));
    write_outputs(c, &names, &results, &table, &skipped, &disagreements)?;
    for dis in disagreements.iter().take(20) {
        eprintln!("disagreement: {dis}");
    }
    if !disagreements.is_empty() {
        eprintln!("{} disagreements between the search and the labels", disagreements.len());
        return Ok(1);
    }
    if c.decode_mode {
        println!("search and labels agree on every try of every object");
    }
    Ok(if skipped.is_empty() { 0 } else { 1 })
}

fn opt<T: std::fmt::Display>(v: Option<T>, prec: usize) -> String {
    v.map(|x| format!("{x:.prec$}")).unwrap_or_else(|| "-".into())
}

fn print_table(table: &[Row], seconds: bool) {
    print!(
        "{:<15} {:<8} {:>7} {:>8} {:>7} {:>8} {:>9} {:>9} {:>8} {:>8}",
        "type", "scorer", "objects", "solvable", "solved", "solved%", "med.tries", "mean", "tries@50", "tries@90"
    );
    println!("{}", if seconds { format!(" {:>8} {:>8}", "med.s", "mean.s") } else { String::new() });
    for r in table {
        print!(
            "{:<15} {:<8} {:>7} {:>8} {:>7} {:>7.1}% {:>9} {:>9} {:>8} {:>8}",
            r.family,
            r.scorer,
            r.objects,
            r.solvable,
            r.solved,
            r.solved_percent,
            opt(r.median_tries, 1),
            opt(r.mean_tries, 1),
            opt(r.tries_at_50, 0),
            opt(r.tries_at_90, 0)
        );
        println!(
            "{}",
            if seconds {
                format!(" {:>8} {:>8}", opt(r.median_seconds, 3), opt(r.mean_seconds, 3))
            } else {
                String::new()
            }
        );
    }
}

fn csv_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::invalid(path, "csv", e.to_string())
}

/// Rows as CSV (via serde) into bytes.
fn csv_bytes<T: serde::Serialize>(path: &Path, rows: impl IntoIterator<Item = T>) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| csv_error(path, e))?;
    }
    w.into_inner().map_err(|e| csv_error(path, e))
}

fn write_outputs(
    c: &Config,
    names: &[String],
    results: &[Vec<ObjectResult>],
    table: &[Row],
    skipped: &[Skipped],
    disagreements: &[String],
) -> Result<()> {
    std::fs::create_dir_all(&c.out).map_err(|e| Error::io(&c.out, e))?;
    let kmax = c.budget.max_tries.min(c.decode.grid.count(c.decode.arms.len())).max(1);
    let families: Vec<&str> =
        FAMILIES.iter().copied().filter(|f| *f == "all" || results.iter().flatten().any(|r| r.family == *f)).collect();
    let curves: Vec<(String, String, Vec<f64>)> = names
        .iter()
        .zip(results)
        .flat_map(|(nm, r)| families.iter().map(move |f| (f.to_string(), nm.clone(), curve(r, f, kmax))))
        .collect();
    let e = |p: &str| c.out.join(p);
    write_json(
        &e("eval.json"),
        &json!({
            "format": "mpao.eval", "version": 1,
            "dataset": c.dataset.display().to_string(), "split": c.split,
            "labels": c.labels.display().to_string(),
            "scorers": c.scorers.iter().map(|s| s.name()).collect::<Vec<_>>(),
            "decode": c.decode_mode, "max_tries": c.budget.max_tries, "ik_attempts": c.budget.ik_attempts,
            "table": table,
            "objects": names.iter().zip(results).map(|(n, r)| json!({"scorer": n, "results": r})).collect::<Vec<_>>(),
            "skipped": skipped.iter().map(|s| json!({"object": s.object, "error": s.error})).collect::<Vec<_>>(),
            "disagreements": disagreements,
        }),
    )?;
    write_json(
        &e("curves.json"),
        &json!({"format": "mpao.eval_curves", "version": 1, "k": "1..=k_max", "k_max": kmax,
                "series": curves.iter().map(|(f, s, v)| json!({"family": f, "scorer": s, "solved_fraction": v})).collect::<Vec<_>>()}),
    )?;
    let p = e("table.csv");
    write_atomic(&p, &csv_bytes(&p, table)?)?;
    let p = e("objects.csv");
    let flat = names.iter().zip(results).flat_map(|(n, r)| {
        r.iter().map(move |o| {
            (n.as_str(), &o.object, &o.scene, &o.family, o.solvable, o.tries, o.tried, o.seconds, o.ik_attempts)
        })
    });
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["scorer", "object", "scene", "family", "solvable", "tries", "tried", "seconds", "ik_attempts"])
        .map_err(|er| csv_error(&p, er))?;
    for r in flat {
        w.serialize(r).map_err(|er| csv_error(&p, er))?;
    }
    write_atomic(&p, &w.into_inner().map_err(|er| csv_error(&p, er))?)?;
    let p = e("curves.csv");
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["family", "scorer", "k", "solved_fraction"]).map_err(|er| csv_error(&p, er))?;
    for (f, s, v) in &curves {
        for (k, x) in v.iter().enumerate() {
            w.serialize((f, s, k + 1, x)).map_err(|er| csv_error(&p, er))?;
        }
    }
    write_atomic(&p, &w.into_inner().map_err(|er| csv_error(&p, er))?)?;
    let series: Vec<mpao::plot::Series> =
        curves.iter().map(|(f, s, v)| mpao::plot::Series { panel: f, name: s, values: v }).collect();
    let name = c.dataset.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let title = format!("{} split of {name}: objects solved vs tries", c.split);
    let png = mpao::plot::success_curves_png(&title, &families, &series, 1200, 900)?;
    write_atomic(&e("curves.png"), &png)?;
    let rc: Vec<mpao::record::Curve> =
        curves.iter().map(|(f, s, v)| mpao::record::Curve { family: f, scorer: s, values: v }).collect();
    mpao::record::write_curves(&e("eval.rrd"), "mpao-eval", &rc)?;
    if let Some(live) = &c.live {
        mpao::record::send_curves(live, "mpao-eval", &rc)?;
        println!("{}", super::sent(live, None));
    }
    println!("-> {} (eval.json, table.csv, objects.csv, curves.csv/json/png, eval.rrd)", c.out.display());
    Ok(())
}

//! `mpao eval`: every scorer on every object of a split — tries to the first feasible plan, from
//! the labels (or, with `--decode`, by really searching and checking that the search agrees with
//! the labels) — and the paper's table and success-vs-tries curves, written as JSON, CSV, a PNG
//! plot and a Rerun recording.

use super::object_progress;
use mpao::Exit;
use mpao::args::{BudgetArgs, DecodeArgs, GraspArgs, ViewerArgs};
use mpao::feasibility::{Outcome, RobotAtHeight};
use mpao::io::format;
use mpao::io::labels::find_labels;
use mpao::io::reports::{Curve, EvalCurves, EvalFile, ScorerResults, SkippedObject as Skipped};
use mpao::io::write_atomic;
use mpao::object::Group;
use mpao::pipeline::{Dataset, Decode, Item, SceneCache, check_labels_present};
use mpao::render::{ImageSource, ViewShift};
use mpao::search::eval::{ObjectResult, Row, curve, rows};
use mpao::search::{Budget, ScoreInput, ScorerSpec, pair_order, run_search_grasps, tries_in};
use mpao::split::Splits;
use mpao::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    dataset: PathBuf,
    /// Split evaluated.
    #[arg(long, default_value = "test")]
    split: Splits,
    /// Labels folder of the dataset (`label --dataset`).
    #[arg(long)]
    labels: PathBuf,
    /// Scorers to compare (repeatable): random[:SEED], prior:FILE, labels, ik-init[:SEED],
    /// onnx[:MODEL.onnx] (the learned scorer; default: the shipped model),
    /// blend[:PRIOR.json[,W[,MODEL.onnx]]] (the learned scorer anchored to a prior;
    /// default: the shipped model and its training prior).
    #[arg(long, required = true)]
    scorer: Vec<String>,
    /// The views image scorers (onnx, imitation) look at, each evaluated on its own (rows
    /// `onnx@v1`, …; `render`'s views with seed 0): e.g. `--scorer-views 0,1,2,3`.
    #[arg(long, value_delimiter = ',', num_args = 1.., default_value = "0")]
    scorer_views: Vec<usize>,
    /// Move those views off where `render` takes them: YAW_DEG,LIFT_M turns each eye about the
    /// vertical through the handle by YAW_DEG (anticlockwise from above) and raises it by
    /// LIFT_M, still aimed where it was (robustness to other cameras): e.g. `--view-shift=15,-0.3`.
    #[arg(long, value_name = "YAW_DEG,LIFT_M", allow_hyphen_values = true)]
    view_shift: Option<String>,
    /// Really search (decode every try, timed) and check that the search agrees with the
    /// labels exactly.
    #[arg(long = "decode")]
    decode_search: bool,
    #[command(flatten)]
    budget: BudgetArgs,
    /// Folder of the results (eval.json, tables, curves, eval.rrd).
    #[arg(long)]
    out: PathBuf,
    /// Also stream the curves' recording live (--connect [URL] or --spawn).
    #[command(flatten)]
    live: ViewerArgs,
    #[command(flatten)]
    grasps: GraspArgs,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let live = self.live.sink()?;
        let decode = Decode { grasps: self.grasps.grasps, ..self.decode.config()? };
        let scorers = self.scorer.iter().map(|s| mpao::io::scorer::parse_scorer(s)).collect::<Result<Vec<_>>>()?;
        let mut names: Vec<String> = scorers.iter().map(|s| s.short()).collect();
        names.sort();
        names.dedup();
        if names.len() != scorers.len() {
            return Err(Error::flag("give each scorer kind once (random, prior, labels, ik-init, onnx)"));
        }
        let mut views = self.scorer_views.clone();
        views.sort_unstable();
        views.dedup();
        if views.len() != self.scorer_views.len() {
            return Err(Error::flag("--scorer-views: give each view once"));
        }
        let view_shift = self.view_shift.as_deref().map(parse_shift).transpose()?.unwrap_or_default();
        Ok(Config {
            dataset: self.dataset,
            split: self.split,
            labels: self.labels,
            scorers,
            scorer_views: self.scorer_views,
            view_shift,
            out: self.out,
            decode_mode: self.decode_search,
            budget: self.budget.budget(&decode),
            decode,
            live,
        })
    }
}

pub struct Config {
    pub dataset: PathBuf,
    pub split: Splits,
    pub labels: PathBuf,
    pub scorers: Vec<ScorerSpec>,
    /// Views image scorers look at, each evaluated on its own.
    pub scorer_views: Vec<usize>,
    /// How far those views are moved off `render`'s.
    pub view_shift: ViewShift,
    pub out: PathBuf,
    /// Really search (decode each try) instead of reading the labels.
    pub decode_mode: bool,
    pub budget: Budget,
    pub decode: Decode,
    /// A live sink that also gets the curves' recording.
    pub live: Option<mpao::record::Sink>,
}

pub fn run(c: &Config) -> Result<Exit> {
    let d = &c.decode;
    let ds = Dataset::open(&c.dataset)?;
    let work = ds.objects(c.split)?;
    check_labels_present(&c.labels, &work)?;
    let robots = d.robots()?;
    let entries = entries(c);
    let mut results: Vec<Vec<ObjectResult>> = entries.iter().map(|_| Vec::new()).collect();
    let mut skipped: Vec<Skipped> = Vec::new();
    let mut disagreements: Vec<String> = Vec::new();
    let mut scenes = SceneCache::new(d.up);
    let bar = object_progress(work.len());
    for &item in &work {
        bar.set_message(item.object.to_string());
        match evaluate(c, &entries, &ds, &mut scenes, item, &robots, &mut disagreements) {
            Ok(per_scorer) => {
                for (k, r) in per_scorer.into_iter().enumerate() {
                    results[k].push(r);
                }
            }
            Err(e) => {
                bar.println(format!("error: {}: {e}", item.object));
                skipped.push(Skipped { object: item.object.to_string(), error: e.to_string() });
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let names: Vec<String> = entries.iter().map(|e| e.name.clone()).collect();
    let table: Vec<Row> = names.iter().zip(&results).flat_map(|(nm, r)| rows(nm, r)).collect();
    print_table(&table, c.decode_mode || c.scorers.iter().any(|s| matches!(s, ScorerSpec::IkInit { .. })));
    write_outputs(c, &names, &results, &table, &skipped, &disagreements)?;
    for dis in disagreements.iter().take(20) {
        eprintln!("disagreement: {dis}");
    }
    if !disagreements.is_empty() {
        eprintln!("{} disagreements between the search and the labels", disagreements.len());
        return Ok(Exit::BadInput);
    }
    if c.decode_mode {
        println!("search and labels agree on every try of every object");
    }
    Ok(if skipped.is_empty() { Exit::Ok } else { Exit::BadInput })
}

/// One row group of the evaluation: a scorer, and the view it looks at if it looks at one.
struct Entry {
    scorer: usize,
    view: usize,
    name: String,
}

/// Every scorer once; with `--scorer-views` other than `0`, image scorers once per view
/// (`onnx@v1`, …).
fn entries(c: &Config) -> Vec<Entry> {
    let several = c.scorer_views != [0];
    let mut out = Vec::new();
    for (i, s) in c.scorers.iter().enumerate() {
        if s.looks_at_image() && several {
            out.extend(c.scorer_views.iter().map(|&k| Entry {
                scorer: i,
                view: k,
                name: format!("{}@v{k}", s.short()),
            }));
        } else {
            out.push(Entry { scorer: i, view: c.scorer_views[0], name: s.short() });
        }
    }
    out
}

/// One object under every entry: tries from its labels, or (`--decode`, `ik-init`) from a
/// real search, whose every try must agree with the labels.
fn evaluate(
    c: &Config,
    entries: &[Entry],
    ds: &Dataset,
    scenes: &mut SceneCache,
    item: Item,
    robots: &[RobotAtHeight],
    disagreements: &mut Vec<String>,
) -> Result<Vec<ObjectResult>> {
    let d = &c.decode;
    let o = item.object;
    let path = find_labels(&c.labels, &item.scene.name, o)
        .ok_or_else(|| Error::mismatch(format!("no labels of {o} in {}", c.labels.display())))?;
    let (obj, scene, stat) = scenes.prepare(ds, item)?;
    let l = d.read_labels(&path, &obj.id)?;
    let outcomes: Vec<Outcome> = l.into_outcomes();
    let feasible: Vec<bool> = outcomes.iter().map(|o| o.success).collect();
    let solvable = feasible.iter().any(|&f| f);
    let obstacles = d.obstacles(scene, &stat, &obj)?;
    let checkers = d.checkers(&obj, &obstacles, robots)?;
    let n = d.count();
    // What a scorer of Θ is given: with several grasps, each candidate's best.
    let theta_labels = mpao::labels::best_of_grasps(&outcomes, checkers[0].count());
    let base = |tries: Option<usize>, tried: usize, seconds: Option<f64>, ik: Option<usize>| ObjectResult {
        object: obj.id.clone(),
        scene: item.scene.name.clone(),
        articulation: obj.articulation,
        family: obj.articulation.family(),
        solvable,
        tries,
        tried,
        seconds,
        ik_attempts: ik,
    };
    let mut out = Vec::new();
    for e in entries {
        let view = if c.view_shift.is_none() {
            ImageSource::Rendered(e.view)
        } else {
            ImageSource::Shifted(e.view, c.view_shift)
        };
        let spec = &c.scorers[e.scorer];
        let r = match spec {
            ScorerSpec::Grid(scorer) if !c.decode_mode => {
                let input = ScoreInput {
                    obj: &obj,
                    scene,
                    grid: &d.grid,
                    arm_configs: &d.arms,
                    labels: Some(&theta_labels),
                    view,
                };
                let scores = scorer.score(&input)?;
                let order = pair_order(&scores, checkers[0].count(), d.grasps)?;
                let t = tries_in(&order, &feasible).filter(|&t| t <= c.budget.max_tries);
                base(t, t.unwrap_or(c.budget.max_tries.min(n)), None, None)
            }
            _ => {
                let run = run_search_grasps(spec, &checkers, scene, Some(&outcomes), view, c.budget)?;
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
                                e.name,
                                t.outcome.reason_name(),
                                outcomes[i].reason_name()
                            ));
                        }
                    }
                    let order = pair_order(scores, checkers[0].count(), d.grasps)?;
                    let expect = tries_in(&order, &feasible).filter(|&t| t <= c.budget.max_tries);
                    if expect != r.tries_to_success() {
                        disagreements.push(format!(
                            "{} {}: search needed {:?} tries, labels say {expect:?}",
                            obj.id,
                            e.name,
                            r.tries_to_success()
                        ));
                    }
                }
                let ik = matches!(spec, ScorerSpec::IkInit { .. }).then_some(r.ik_attempts);
                base(r.tries_to_success(), r.tries.len(), Some(r.seconds), ik)
            }
        };
        out.push(r);
    }
    Ok(out)
}

/// `--view-shift YAW_DEG,LIFT_M`: two finite numbers, the turn within ±90° (beyond it the eye
/// would look at the part's back) and the lift within ±1 m.
fn parse_shift(s: &str) -> Result<ViewShift> {
    let bad =
        || Error::flag(format!("--view-shift {s:?}: give YAW_DEG,LIFT_M, e.g. 15,-0.3 (|yaw| <= 90, |lift| <= 1)"));
    let (a, b) = s.split_once(',').ok_or_else(bad)?;
    let (yaw_deg, lift_m) = (a.trim().parse::<f64>().map_err(|_| bad())?, b.trim().parse::<f64>().map_err(|_| bad())?);
    if !(yaw_deg.abs() <= 90.0 && lift_m.abs() <= 1.0) {
        return Err(bad());
    }
    Ok(ViewShift { yaw_deg, lift_m })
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
            r.family.name(),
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
    let kmax = c.budget.max_tries.min(c.decode.count()).max(1);
    let families: Vec<Group> = Group::ALL
        .into_iter()
        .filter(|&f| f == Group::All || results.iter().flatten().any(|r| f.contains(r.family)))
        .collect();
    let curves: Vec<(String, String, Vec<f64>)> = names
        .iter()
        .zip(results)
        .flat_map(|(nm, r)| families.iter().map(move |&f| (f.to_string(), nm.clone(), curve(r, f, kmax))))
        .collect();
    let e = |p: &str| c.out.join(p);
    let file = EvalFile {
        dataset: c.dataset.display().to_string(),
        split: c.split.to_string(),
        labels: c.labels.display().to_string(),
        scorers: c.scorers.iter().map(|s| s.name()).collect(),
        scorer_views: c.scorer_views.clone(),
        view_shift: (!c.view_shift.is_none()).then_some([c.view_shift.yaw_deg, c.view_shift.lift_m]),
        decode: c.decode_mode,
        max_tries: c.budget.max_tries,
        ik_attempts: c.budget.ik_attempts,
        grasps: c.decode.grasps,
        table: table.to_vec(),
        objects: names
            .iter()
            .zip(results)
            .map(|(n, r)| ScorerResults { scorer: n.clone(), results: r.clone() })
            .collect(),
        skipped: skipped.to_vec(),
        disagreements: disagreements.to_vec(),
    };
    format::write(&e("eval.json"), &file)?;
    let series = curves
        .iter()
        .map(|(f, s, v)| Curve { family: f.clone(), scorer: s.clone(), solved_fraction: v.clone() })
        .collect();
    format::write(&e("curves.json"), &EvalCurves { k: "1..=k_max".into(), k_max: kmax, series })?;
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
    let series: Vec<mpao::io::plot::Series> =
        curves.iter().map(|(f, s, v)| mpao::io::plot::Series { panel: f, name: s, values: v }).collect();
    let name = c.dataset.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let title = format!("{} split of {name}: objects solved vs tries", c.split);
    let panels: Vec<&str> = families.iter().map(|f| f.name()).collect();
    let png = mpao::io::plot::success_curves_png(&title, &panels, &series, 1200, 900)?;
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

//! `mpao stats`: success rates over Θ per articulation type and failure reason, from a labels
//! folder (Parquet files are read by their header and `reason` column only).

use mpao::Exit;
use mpao::feasibility::{FailureReason, SUCCESS};
use mpao::io::labels::{find_label_files, read_summary};
use mpao::object::Family;
use mpao::{Error, Result};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// Folder searched for `*.labels.parquet` / `*.labels.json` (at any depth).
    pub dir: PathBuf,
    /// Print the statistics as JSON.
    #[arg(long)]
    pub json: bool,
    /// Also read every candidate: the reason of the furthest candidate of each unsolved
    /// object, and how far deviation failures miss the path.
    #[arg(long)]
    pub detail: bool,
    /// The paper's Table 2 from the labels (success rate, deviations of successful plans,
    /// initializations and time of a random order) beside the paper's figures, as Markdown.
    #[arg(long)]
    pub table2: bool,
    /// The paper's Fig. 5 from the labels: for the plans that get through IK and collisions,
    /// the share within each deviation tolerance, 0.001 to 0.1 m and rad, per type.
    #[arg(long)]
    pub fig5: bool,
    /// With --table2 / --fig5: also write table2.md and table2.csv / fig5.csv and fig5.png
    /// into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Per articulation type, from full reads (`--detail`).
#[derive(Default)]
struct Detail {
    /// Unsolved objects by the reason of their candidate that got furthest.
    furthest: BTreeMap<String, usize>,
    /// Deviation failures: (translation, rotation) at the first state off the path.
    deviations: Vec<(f64, f64)>,
    /// Successful plans: their largest (translation, rotation) deviation from the path.
    successes: Vec<(f64, f64)>,
    /// Labeling time of each object (s).
    seconds: Vec<f64>,
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { f64::NAN } else { v[((v.len() - 1) as f64 * q).round() as usize] }
}

/// "t50, tq / r50, rq" of (translation, rotation) pairs: medians and the q-quantile; "-" if none.
fn pair_quantiles(pairs: &[(f64, f64)], q: f64) -> String {
    if pairs.is_empty() {
        return "-".to_string();
    }
    let (mut t, mut r): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let (t50, tq) = (quantile(&mut t, 0.5), quantile(&mut t, q));
    let (r50, rq) = (quantile(&mut r, 0.5), quantile(&mut r, q));
    format!("{t50:.4}, {tq:.4} / {r50:.4}, {rq:.4}")
}

impl Detail {
    fn add(&mut self, l: &mpao::labels::LabelFile) {
        if l.successes == 0
            && let Some(best) = l.candidates.iter().max_by(|a, b| {
                a.outcome.progress.total_cmp(&b.outcome.progress).then(b.index.index.cmp(&a.index.index))
            })
        {
            *self.furthest.entry(best.outcome.reason_name().to_string()).or_default() += 1;
        }
        for c in &l.candidates {
            if let Some(mpao::feasibility::Failure::Deviation { translation, rotation, .. }) = &c.outcome.failure {
                self.deviations.push((*translation, *rotation));
            }
            if c.outcome.success {
                self.successes.push((c.outcome.max_translation, c.outcome.max_rotation));
            }
        }
        self.seconds.push(l.seconds);
    }

    fn json(&self) -> serde_json::Value {
        let (mut t, mut r): (Vec<f64>, Vec<f64>) = self.deviations.iter().copied().unzip();
        let (mut st, mut sr): (Vec<f64>, Vec<f64>) = self.successes.iter().copied().unzip();
        let mut secs = self.seconds.clone();
        json!({"unsolved_by_furthest_reason": self.furthest, "deviation_failures": self.deviations.len(),
            "deviation_translation_m": {"median": quantile(&mut t, 0.5), "p90": quantile(&mut t, 0.9)},
            "deviation_rotation_rad": {"median": quantile(&mut r, 0.5), "p90": quantile(&mut r, 0.9)},
            "success_deviation_translation_m": {"median": quantile(&mut st, 0.5), "max": quantile(&mut st, 1.0)},
            "success_deviation_rotation_rad": {"median": quantile(&mut sr, 0.5), "max": quantile(&mut sr, 1.0)},
            "seconds_per_object": {"median": quantile(&mut secs, 0.5), "max": quantile(&mut secs, 1.0)}})
    }
}

/// Per articulation type.
#[derive(Default)]
struct Totals {
    objects: usize,
    objects_solved: usize,
    candidates: usize,
    successes: usize,
    reasons: BTreeMap<String, usize>,
    /// Labels of several grasps per handle (`--grasps`): objects solved with the first k of
    /// them, k = 1, 2, … (the first: the paper's grasp alone).
    solved_with_grasps: Vec<usize>,
}

pub fn run(c: &Config) -> Result<Exit> {
    let files = find_label_files(&c.dir);
    if files.is_empty() {
        return Err(Error::mismatch(format!("no *.labels.parquet or *.labels.json under {}", c.dir.display())));
    }
    // Rows in the paper's order of the types.
    let mut by: BTreeMap<Family, Totals> = BTreeMap::new();
    let mut details: BTreeMap<Family, Detail> = BTreeMap::new();
    let mut table2 = mpao::paper::Table2::default();
    let mut fig5 = mpao::paper::Fig5::default();
    // A bad file is reported and left out; the others still count (exit code 1 at the end).
    let mut bad = 0;
    for f in &files {
        let summary = if c.detail || c.table2 || c.fig5 {
            mpao::io::labels::read_labels(f).map(|l| {
                details.entry(l.family).or_default().add(&l);
                table2.add(&l);
                fig5.add(&l);
                let reasons = l.candidates.iter().map(|c| c.outcome.reason_name().to_string()).collect();
                mpao::io::labels::LabelSummary { family: l.family, reasons, grasps: l.grasps }
            })
        } else {
            read_summary(f)
        };
        let s = match summary {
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
        let n = s.reasons.len() / s.grasps.max(1);
        if t.solved_with_grasps.len() < s.grasps {
            t.solved_with_grasps.resize(s.grasps, 0);
        }
        for k in 1..=s.grasps {
            t.solved_with_grasps[k - 1] += s.reasons[..k * n].iter().any(|r| r == SUCCESS) as usize;
        }
        t.objects += 1;
        t.objects_solved += (successes > 0) as usize;
        t.candidates += s.reasons.len();
        t.successes += successes;
        for r in s.reasons {
            *t.reasons.entry(r).or_default() += 1;
        }
    }
    if c.table2 || c.fig5 {
        if c.table2 {
            write_table2(c, &table2.rows())?;
        }
        if c.fig5 {
            write_fig5(c, &fig5)?;
        }
        if bad > 0 {
            eprintln!("{bad} of {} label files could not be read (see the errors above)", files.len());
        }
        return Ok(if bad > 0 { Exit::BadInput } else { Exit::Ok });
    }
    if c.json {
        let v: serde_json::Map<_, _> = by
            .iter()
            .map(|(k, t)| {
                (
                    k.to_string(),
                    json!({"objects": t.objects, "objects_with_a_feasible_candidate": t.objects_solved,
                        "candidates": t.candidates, "successes": t.successes,
                        "success_rate": t.successes as f64 / t.candidates as f64, "reasons": t.reasons,
                        "objects_solved_with_first_k_grasps": t.solved_with_grasps,
                        "detail": details.get(k).map(Detail::json)}),
                )
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v).expect("json"));
        return Ok(if bad > 0 { Exit::BadInput } else { Exit::Ok });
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
    if by.values().any(|t| t.solved_with_grasps.len() > 1) {
        println!();
        println!(
            "{:<16} {:>7}   objects solved with the first k grasps (docs/grasps.md), k = 1, 2, …",
            "type", "objects"
        );
        for (k, t) in &by {
            let solved: Vec<String> = t
                .solved_with_grasps
                .iter()
                .enumerate()
                .map(|(g, v)| format!("{}: {v}", mpao::object::grasp::GRASP_NAMES.get(g).copied().unwrap_or("?")))
                .collect();
            println!("{:<16} {:>7}   {}", k, t.objects, solved.join(", "));
        }
    }
    if c.detail {
        println!();
        println!(
            "{:<16} {:>9} {:>26}   unsolved objects by the reason of their furthest candidate",
            "type", "deviation", "m / rad at failure (p50, p90)"
        );
        for (k, d) in &details {
            let furthest: Vec<String> = d.furthest.iter().map(|(n, v)| format!("{n} {v}")).collect();
            let dev = pair_quantiles(&d.deviations, 0.9);
            println!("{:<16} {:>9} {:>26}   {}", k, d.deviations.len(), dev, furthest.join(", "));
        }
        println!();
        println!(
            "{:<16} {:>46}   labeling s per object (p50, max)",
            "type", "successful plans' deviation m / rad (p50, max)"
        );
        for (k, d) in &details {
            let mut secs = d.seconds.clone();
            let dev = pair_quantiles(&d.successes, 1.0);
            println!("{:<16} {:>46}   {:.2}, {:.2}", k, dev, quantile(&mut secs, 0.5), quantile(&mut secs, 1.0));
        }
    }
    if bad > 0 {
        println!("{bad} of {} label files could not be read (see the errors above)", files.len());
    }
    Ok(if bad > 0 { Exit::BadInput } else { Exit::Ok })
}

/// Rows as CSV bytes.
fn csv_bytes(records: Vec<Vec<String>>) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in records {
        w.write_record(&r).map_err(|e| Error::output(e.to_string()))?;
    }
    w.into_inner().map_err(|e| Error::output(e.to_string()))
}

/// `--table2`: the table as Markdown on stdout (JSON with --json), and into --out.
fn write_table2(c: &Config, rows: &[mpao::paper::Row]) -> Result<()> {
    let md = mpao::paper::markdown(rows, &format!("the labels in {}", c.dir.display()));
    if c.json {
        println!("{}", serde_json::to_string_pretty(rows).expect("json"));
    } else {
        print!("{md}");
    }
    if let Some(out) = &c.out {
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        mpao::io::write_atomic(&out.join("table2.md"), md.as_bytes())?;
        mpao::io::write_atomic(&out.join("table2.csv"), &csv_bytes(mpao::paper::csv_records(rows))?)?;
        eprintln!("table 2 -> {} (table2.md, table2.csv)", out.display());
    }
    Ok(())
}

/// `--fig5`: the shares per tolerance on stdout (a table at the decades), and into --out as
/// CSV and PNG.
fn write_fig5(c: &Config, fig: &mpao::paper::Fig5) -> Result<()> {
    let points = fig.points();
    if fig.unmeasured > 0 {
        eprintln!(
            "warning: {} deviation failures carry no whole-path measurement (labelled before it was recorded) and are left out; label again for a complete figure",
            fig.unmeasured
        );
    }
    if c.json {
        println!("{}", serde_json::to_string_pretty(&points).expect("json"));
    } else {
        println!(
            "Fig. 5: plans through IK and collisions within a deviation tolerance (translation m / rotation rad / both; objects solved)"
        );
        println!("{:<16} {:>6} {:>30} {:>30} {:>30}", "type", "plans", "0.001", "0.01", "0.1");
        let mut fams: Vec<Family> = points.iter().map(|p| p.family).collect();
        fams.dedup();
        for f in fams {
            let at = |t: f64| {
                points
                    .iter()
                    .find(|p| p.family == f && (p.tolerance - t).abs() < 1e-12 * t.max(1.0) + 1e-12)
                    .map(|p| {
                        let v = |x: f64| if x.is_finite() { format!("{x:.2}") } else { "—".into() };
                        format!("{} / {} / {}; {}", v(p.translation), v(p.rotation), v(p.both), v(p.objects_solved))
                    })
                    .unwrap_or_default()
            };
            let plans = points.iter().find(|p| p.family == f).map(|p| p.plans).unwrap_or(0);
            let ts = mpao::paper::fig5_tolerances();
            println!("{:<16} {:>6} {:>30} {:>30} {:>30}", f, plans, at(ts[0]), at(ts[10]), at(ts[20]));
        }
    }
    if let Some(out) = &c.out {
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let mut rows = vec![
            ["type", "tolerance", "plans", "share_translation", "share_rotation", "share_both", "objects_solved"]
                .map(String::from)
                .to_vec(),
        ];
        for p in &points {
            rows.push(vec![
                p.family.to_string(),
                p.tolerance.to_string(),
                p.plans.to_string(),
                p.translation.to_string(),
                p.rotation.to_string(),
                p.both.to_string(),
                p.objects_solved.to_string(),
            ]);
        }
        mpao::io::write_atomic(&out.join("fig5.csv"), &csv_bytes(rows)?)?;
        let mut fams: Vec<Family> = points.iter().map(|p| p.family).collect();
        fams.dedup();
        let panels: Vec<mpao::io::plot::Panel> = fams
            .iter()
            .map(|f| {
                let mine: Vec<&mpao::paper::Fig5Point> = points.iter().filter(|p| p.family == *f).collect();
                let line = |g: fn(&mpao::paper::Fig5Point) -> f64| mine.iter().map(|p| (p.tolerance, g(p))).collect();
                mpao::io::plot::Panel {
                    title: format!("{} ({} plans)", f.to_string().replace('_', " "), mine[0].plans),
                    lines: vec![
                        ("plans, translation (m)", line(|p| p.translation)),
                        ("plans, rotation (rad)", line(|p| p.rotation)),
                        ("plans, both", line(|p| p.both)),
                        ("objects solved", line(|p| p.objects_solved)),
                    ],
                }
            })
            .collect();
        let title = format!("Success vs deviation tolerance (plans through IK and collisions), {}", c.dir.display());
        let axes = mpao::io::plot::LogAxes {
            title: &title,
            x_desc: "deviation tolerance (m, rad), log scale",
            y_desc: "share",
            range: (0.001, 0.1),
            mark: Some(0.01),
        };
        let png = mpao::io::plot::log_x_panels_png(&axes, &panels, (1200, 900))?;
        mpao::io::write_atomic(&out.join("fig5.png"), &png)?;
        eprintln!("fig. 5 -> {} (fig5.csv, fig5.png)", out.display());
    }
    Ok(())
}

//! `mpao search`: decode one object's candidates in a scorer's order until the first feasible
//! plan; print the tries, write the plan and a recording that plays the search back. Also what
//! `score` and `eval` share: the scorer named on the command line, and one search.

use super::plan::plan_json;
use super::{Decode, prepare};
use mpao::candidates::CandidateIndex;
use mpao::feasibility::{Checker, Outcome};
use mpao::io::labels::read_labels;
use mpao::io::write_json;
use mpao::labels::LabelFile;
use mpao::record::{Inspection, SearchTrace, Tab, send_recording};
use mpao::scene::Scene;
use mpao::search::ik_init::{IkInitOptions, search_ik_init};
use mpao::search::learned::LearnedScorer;
use mpao::search::prior::PriorScorer;
use mpao::search::{LabelsScorer, RandomScorer, ScoreInput, Scorer, SearchResult, search};
use mpao::{Error, Result};
use serde_json::json;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A scorer as named on the command line: `random[:SEED]`, `prior:FILE`, `labels`,
/// `ik-init[:SEED]`, `onnx[:MODEL.onnx]` (default: the shipped model).
pub enum ScorerSpec {
    /// Ranks the candidates of Θ.
    Grid(Box<dyn Scorer>),
    /// The IK baseline: makes its own candidates.
    IkInit { seed: u64 },
}

impl ScorerSpec {
    pub fn parse(s: &str) -> Result<ScorerSpec> {
        let (name, arg) = match s.split_once(':') {
            Some((n, a)) => (n, Some(a)),
            None => (s, None),
        };
        let seed = |what: &str| -> Result<u64> {
            arg.map(|a| {
                a.parse::<u64>().map_err(|_| Error::usage(format!("--scorer {s}: {what} seed must be an integer")))
            })
            .transpose()
            .map(|v| v.unwrap_or(0))
        };
        Ok(match name {
            "random" => ScorerSpec::Grid(Box::new(RandomScorer { seed: seed("the random")? })),
            "labels" if arg.is_none() => ScorerSpec::Grid(Box::new(LabelsScorer)),
            "prior" => {
                let file = arg.filter(|a| !a.is_empty()).ok_or_else(|| {
                    Error::usage(format!("--scorer {s}: give the prior file, prior:FILE (made by `mpao prior`)"))
                })?;
                let prior = mpao::io::prior::read_prior(Path::new(file))?;
                ScorerSpec::Grid(Box::new(PriorScorer { prior, file: file.to_string() }))
            }
            "ik-init" => ScorerSpec::IkInit { seed: seed("the ik-init")? },
            "onnx" => {
                let m = match arg {
                    None | Some("") => LearnedScorer::shipped()?,
                    Some(file) => {
                        let bytes = std::fs::read(file).map_err(|e| Error::io(file, e))?;
                        LearnedScorer::from_bytes(&bytes, file).map_err(|e| Error::invalid(file, "onnx model", e))?
                    }
                };
                ScorerSpec::Grid(Box::new(m))
            }
            _ => {
                return Err(Error::usage(format!(
                    "--scorer {s}: unknown scorer (random[:SEED], prior:FILE, labels, ik-init[:SEED], onnx[:MODEL.onnx])"
                )));
            }
        })
    }

    pub fn name(&self) -> String {
        match self {
            ScorerSpec::Grid(s) => s.name(),
            ScorerSpec::IkInit { seed } => format!("ik-init:{seed}"),
        }
    }

    /// A short name for tables and file names (`random`, `prior`, `labels`, `ik-init`).
    pub fn short(&self) -> String {
        self.name().split(':').next().unwrap_or_default().to_string()
    }
}

/// One object's search: the result and, for grid scorers, the scores it followed.
pub struct SearchRun {
    pub result: SearchResult,
    pub scores: Option<Vec<f64>>,
}

/// Limits of one search.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Candidates decoded at most.
    pub max_tries: usize,
    /// IK attempts at most (`ik-init`).
    pub ik_attempts: usize,
}

/// `scene`: the full scene (closed part in place), what image scorers look at.
pub fn run_search(
    spec: &ScorerSpec,
    checker: &Checker,
    scene: &Scene,
    labels: Option<&[Outcome]>,
    budget: Budget,
) -> Result<SearchRun> {
    match spec {
        ScorerSpec::Grid(s) => {
            let scores = s.score(&input(checker, scene, labels))?;
            Ok(SearchRun { result: search(checker, &scores, budget.max_tries), scores: Some(scores) })
        }
        ScorerSpec::IkInit { seed } => {
            let opts = IkInitOptions::new(budget.ik_attempts, *seed, checker.opts.ik_first.clone());
            Ok(SearchRun { result: search_ik_init(checker, &opts, budget.max_tries), scores: None })
        }
    }
}

pub fn input<'a>(checker: &'a Checker, scene: &'a Scene, labels: Option<&'a [Outcome]>) -> ScoreInput<'a> {
    ScoreInput { obj: checker.obj, scene, grid: checker.grid, arm_configs: checker.arms, labels }
}

/// Reads labels for one object and checks that they were made with this grid and these arm
/// configurations (else they describe other candidates).
pub fn read_matching_labels(path: &Path, d: &Decode, object: &str) -> Result<LabelFile> {
    let l = read_labels(path)?;
    if l.object != object {
        return Err(Error::invalid(path, "object", format!("labels of '{}', not of '{object}'", l.object)));
    }
    if l.grid != d.grid || l.arm_configs != d.arms {
        return Err(Error::invalid(
            path,
            "grid",
            "labels made with another base grid or other arm configurations than this decoding",
        ));
    }
    let want = d.obstacles.name();
    if l.obstacles != want {
        return Err(Error::invalid(
            path,
            "obstacles",
            format!("labels checked against '{}', this decoding against '{want}'", l.obstacles),
        ));
    }
    Ok(l)
}

/// Failure reasons of the failed tries, with counts.
pub fn reason_counts(r: &SearchResult) -> BTreeMap<&'static str, usize> {
    let mut m = BTreeMap::new();
    for t in r.tries.iter().filter(|t| !t.outcome.success) {
        *m.entry(t.outcome.reason_name()).or_default() += 1;
    }
    m
}

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    pub scorer: ScorerSpec,
    pub budget: Budget,
    /// Ground-truth labels of the object: the `labels` scorer's input, and heat maps beside the
    /// scorer's in the recording.
    pub labels: Option<PathBuf>,
    pub plan_out: Option<PathBuf>,
    pub recording: Option<mpao::record::Sink>,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<i32> {
    let d = &c.decode;
    let (obj, scene, stat) = prepare(&c.scene, &c.object, d.up)?;
    let labels = c.labels.as_deref().map(|p| read_matching_labels(p, d, &obj.id)).transpose()?;
    let outcomes: Option<Vec<Outcome>> = labels.map(LabelFile::into_outcomes);
    let robots = d.robots()?;
    let obstacles = d.obstacles(&scene, &stat, &obj)?;
    let depth = obstacles.depth_centres();
    let checker = d.checker(&obj, &obstacles, &robots)?;
    let run = run_search(&c.scorer, &checker, &scene, outcomes.as_deref(), c.budget)?;
    let r = &run.result;
    let name = c.scorer.name();
    let mut say = match &c.recording {
        Some(sink) => super::report_stream(sink),
        None => Box::new(std::io::stdout()),
    };
    match r.found {
        Some(k) => {
            let t = &r.tries[k];
            let what = t.index.map(|i| format!("candidate {i}")).unwrap_or_else(|| "an ik-init candidate".into());
            let _ = writeln!(
                say,
                "{}: {name} found a feasible plan ({what}) after {} tries in {:.2} s",
                obj.id,
                k + 1,
                r.seconds
            );
        }
        None => {
            let _ =
                writeln!(say, "{}: {name}: no feasible plan in {} tries ({:.2} s)", obj.id, r.tries.len(), r.seconds);
        }
    }
    if r.ik_attempts > 0 {
        let _ = writeln!(say, "  {} IK attempts made the {} candidates", r.ik_attempts, r.tries.len());
    }
    for (k, v) in reason_counts(r) {
        let _ = writeln!(say, "  failed tries: {k:<18} {v}");
    }
    // The plan shown and written: the one found, else the try that got furthest.
    let shown = r.found.or_else(|| {
        (0..r.tries.len()).max_by(|&a, &b| r.tries[a].outcome.progress.total_cmp(&r.tries[b].outcome.progress))
    });
    let plan = shown.map(|k| {
        let t = &r.tries[k];
        let cand = match t.index {
            Some(i) => checker.grid.unpack(checker.arms.len(), i),
            None => nearest_cell(&checker, t),
        };
        (k, checker.decode_full_at(cand, &t.base, &t.theta0))
    });
    if let (Some(out), Some((k, p))) = (&c.plan_out, &plan) {
        let t = &r.tries[*k];
        let strategy = json!({
            "candidate": if t.index.is_some() { json!(p.candidate) } else { serde_json::Value::Null },
            "search": {"scorer": name, "try": k + 1, "tries": r.tries.len(), "found": r.found.is_some(),
                       "seconds": r.seconds, "ik_attempts": r.ik_attempts},
        });
        write_json(out, &plan_json(&checker, d, p, &t.theta0, strategy))?;
        let _ = writeln!(say, "plan -> {}", out.display());
    }
    if let Some(out) = &c.recording {
        let checks = mpao::quality::check_object(&obj, &scene, &stat);
        let (_, view) = mpao::render::render_view(&scene, &obj, 0, 0, mpao::render::DEFAULT_SIZE);
        let empty: Vec<Outcome> = Vec::new();
        let trace = SearchTrace {
            scorer: name.clone(),
            scores: run.scores.as_deref(),
            tries: &r.tries,
            found: r.found,
            robots: robots.iter().map(|rh| &rh.robot).collect(),
            seconds: r.seconds,
        };
        let tiles = plan.as_ref().map(|(_, p)| (p.candidate.height, p.candidate.arm));
        let inspection = Inspection {
            title: format!("{} — search with {name}", obj.id),
            scene: &scene.mesh,
            obj: &obj,
            art: &checker.art,
            checks: &checks,
            grid: &d.grid,
            arms: d.arms.len(),
            labels: outcomes.as_deref().unwrap_or(&empty),
            plan: plan.as_ref().map(|(_, p)| (p, &robots[p.candidate.height].robot)),
            tiles,
            path_tolerance: (d.opts.path_translation, d.opts.path_rotation),
            search: Some(trace),
            view: Some(&view),
            obstacles: depth.as_ref().map(|(c, v)| (c.as_slice(), *v)),
            annotation: None,
        };
        let tab = Tab { name: None, prefix: String::new(), inspection };
        let size = send_recording(out, &format!("{}-search", obj.id), &[tab])?;
        let _ = writeln!(say, "{}", super::sent(out, size));
    }
    Ok(if r.found.is_some() { 0 } else { 3 })
}

/// The grid point nearest an off-grid base (for naming an `ik-init` plan and its tiles).
pub fn nearest_cell(checker: &Checker, t: &mpao::search::Try) -> CandidateIndex {
    let g = checker.grid;
    let p = t.base.translation.vector;
    let mut best = (f64::INFINITY, 0, 0);
    for r in 0..g.rows {
        for c in 0..g.cols {
            let d = (g.base_pose(checker.obj, r, c).translation.vector - p).norm();
            if d < best.0 {
                best = (d, r, c);
            }
        }
    }
    let index = g.index(checker.arms.len(), t.height, 0, best.1, best.2);
    CandidateIndex { index, height: t.height, arm: 0, row: best.1, col: best.2 }
}

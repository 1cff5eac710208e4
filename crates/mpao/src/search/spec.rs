//! A scorer as a search uses it: one that ranks Θ, or the IK baseline that makes its own
//! candidates; the limits of a search; and one object's search with either. `io::scorer` reads
//! the names the command line gives (`random:7`, `prior:FILE`, …) into a `ScorerSpec`.

use super::ik_init::{IkInitOptions, search_ik_init};
#[cfg(feature = "onnx")]
use super::imitation::{ImitationModel, search_imitation};
use super::{ScoreInput, Scorer, SearchResult, search_grasps};
use crate::error::Result;
use crate::feasibility::{Checker, Outcome};
use crate::render::ImageSource;
use crate::scene::Scene;
use std::collections::BTreeMap;

/// The scorers by name (`io::scorer::parse_scorer`) that rank Θ (`ScorerSpec::into_grid`), for
/// commands that need a map over it.
pub const GRID_SCORER_NAMES: &str =
    "random[:SEED], prior:FILE, labels, onnx[:MODEL.onnx], blend[:PRIOR.json[,W[,MODEL.onnx]]]";

/// A scorer of a search.
pub enum ScorerSpec {
    /// Ranks the candidates of Θ.
    Grid(Box<dyn Scorer>),
    /// The paper's IK baseline: makes its own candidates (`ik-init[:SEED]`).
    IkInit { seed: u64 },
    /// The pure-learning baseline: a network's own trajectories (`imitation[:MODEL]`).
    #[cfg(feature = "onnx")]
    Imitation(Box<ImitationModel>),
}

impl std::fmt::Debug for ScorerSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ScorerSpec({})", self.name())
    }
}

impl ScorerSpec {
    pub fn name(&self) -> String {
        match self {
            ScorerSpec::Grid(s) => s.name(),
            ScorerSpec::IkInit { seed } => format!("ik-init:{seed}"),
            #[cfg(feature = "onnx")]
            ScorerSpec::Imitation(m) => m.name(),
        }
    }

    /// A short name for tables and file names (`random`, `prior`, `labels`, `ik-init`, `onnx`,
    /// `imitation`).
    pub fn short(&self) -> String {
        match self {
            ScorerSpec::Grid(s) => s.short(),
            ScorerSpec::IkInit { .. } => "ik-init".into(),
            #[cfg(feature = "onnx")]
            ScorerSpec::Imitation(_) => "imitation".into(),
        }
    }

    /// The scorer that ranks Θ; for one that makes its own candidates (`ik-init`,
    /// `imitation`), a flag error saying so and `why` it is needed here.
    pub fn into_grid(self, why: &str) -> Result<Box<dyn Scorer>> {
        match self {
            ScorerSpec::Grid(s) => Ok(s),
            other => Err(crate::error::Error::flag(format!(
                "--scorer {} makes its own candidates: {why} (scorers that rank Θ: {})",
                other.short(),
                GRID_SCORER_NAMES
            ))),
        }
    }

    /// Whether it looks at the object's image (the learned scorer, imitation).
    pub fn looks_at_image(&self) -> bool {
        match self {
            ScorerSpec::Grid(s) => s.looks_at_image(),
            ScorerSpec::IkInit { .. } => false,
            #[cfg(feature = "onnx")]
            ScorerSpec::Imitation(_) => true,
        }
    }

    /// The scorer that ranks Θ, if this is one.
    pub fn grid(&self) -> Option<&dyn Scorer> {
        match self {
            ScorerSpec::Grid(s) => Some(s.as_ref()),
            ScorerSpec::IkInit { .. } => None,
            #[cfg(feature = "onnx")]
            ScorerSpec::Imitation(_) => None,
        }
    }
}

/// Limits of one search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Candidates decoded at most.
    pub max_tries: usize,
    /// IK attempts at most (`ik-init`).
    pub ik_attempts: usize,
}

/// One object's search: the result and, for scorers of Θ, the scores it followed.
#[derive(Debug)]
pub struct SearchRun {
    pub result: SearchResult,
    pub scores: Option<Vec<f64>>,
}

/// What a scorer of the checker's object is given: `scene` is the full scene (closed part in
/// place), where image scorers' views are rendered unless `view` is an image given; `labels`
/// the ground truth, for the `labels` scorer.
pub fn score_input<'a>(
    checker: &'a Checker,
    scene: &'a Scene,
    labels: Option<&'a [Outcome]>,
    view: ImageSource<'a>,
) -> ScoreInput<'a> {
    ScoreInput { obj: checker.obj, scene, grid: checker.grid, arm_configs: checker.arms, labels, view }
}

/// Searches the checker's object with `spec`: candidates decoded in score order (or made by
/// IK) until the first feasible plan or the budget; image scorers look at `view`.
pub fn run_search(
    spec: &ScorerSpec,
    checker: &Checker,
    scene: &Scene,
    labels: Option<&[Outcome]>,
    view: ImageSource,
    budget: Budget,
) -> Result<SearchRun> {
    run_search_grasps(spec, std::slice::from_ref(checker), scene, labels, view, budget)
}

/// `run_search` over every grasp of the handle (`Checker::grasps`, one checker per grasp): a
/// scorer's (candidate, grasp) pairs are tried in `search::pair_order`; `labels` are those of
/// all of them. The baselines that make their own candidates hold the paper's grasp.
pub fn run_search_grasps(
    spec: &ScorerSpec,
    checkers: &[Checker],
    scene: &Scene,
    labels: Option<&[Outcome]>,
    view: ImageSource,
    budget: Budget,
) -> Result<SearchRun> {
    let checker = checkers.first().ok_or_else(|| crate::error::Error::mismatch("no checker to search with"))?;
    if checkers.len() > 1 && spec.grid().is_none() {
        return Err(crate::error::Error::flag(format!(
            "--grasps {}: --scorer {} makes its own candidates with the paper's grasp (--grasps 1)",
            checkers.len(),
            spec.short()
        )));
    }
    match spec {
        ScorerSpec::Grid(s) => {
            // A scorer of Θ sees Θ's labels: with several grasps, a candidate's best.
            let best = labels.map(|l| crate::labels::best_of_grasps(l, checker.count()));
            let labels = best.as_deref();
            let scores = s.score(&score_input(checker, scene, labels, view))?;
            Ok(SearchRun { result: search_grasps(checkers, &scores, budget.max_tries)?, scores: Some(scores) })
        }
        ScorerSpec::IkInit { seed } => {
            let opts = IkInitOptions::new(budget.ik_attempts, *seed, checker.opts.ik_first.clone());
            Ok(SearchRun { result: search_ik_init(checker, &opts, budget.max_tries), scores: None })
        }
        #[cfg(feature = "onnx")]
        ScorerSpec::Imitation(m) => {
            Ok(SearchRun { result: search_imitation(checker, m, scene, view, budget.max_tries)?, scores: None })
        }
    }
}

/// Failure reasons of a search's failed tries, with counts.
pub fn reason_counts(r: &SearchResult) -> BTreeMap<&'static str, usize> {
    let mut m = BTreeMap::new();
    for t in r.tries.iter().filter(|t| !t.outcome.success) {
        *m.entry(t.outcome.reason_name()).or_default() += 1;
    }
    m
}

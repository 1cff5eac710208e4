//! The reports batch commands write (`mpao merge`, `failures`, `eval`, …) as typed formats
//! (`io::format`): what a script reads of a run.

use crate::feasibility::Failure;
use crate::io::format::Format;
use crate::search::eval::{ObjectResult, Row};
use serde::{Deserialize, Serialize};

/// `mpao.labels_index` v1 (`mpao merge DIR`, `DIR/index.json`): the split's objects with labels
/// and those without.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LabelsIndex {
    /// The split checked (`train`, `val`, `test` or `all`).
    pub split: String,
    pub objects: Vec<LabelledObject>,
    /// Object files without (complete) labels.
    pub missing: Vec<String>,
}

impl Format for LabelsIndex {
    const NAME: &'static str = "mpao.labels_index";
    const VERSION: u32 = 1;
}

/// One object with labels: its scene, object file and labels file (relative to the index).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LabelledObject {
    pub scene: String,
    pub object: String,
    pub labels: String,
}

/// `mpao.failures_index` v1 (`mpao failures --out DIR`, `DIR/index.json`): per object its
/// recording and reviewed cases, and the objects that could not be processed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FailuresIndex {
    pub split: String,
    pub objects: Vec<ReviewedObject>,
    pub errors: Vec<ObjectError>,
}

impl Format for FailuresIndex {
    const NAME: &'static str = "mpao.failures_index";
    const VERSION: u32 = 1;
}

/// One reviewed object (also its `.OBJECT.json` beside the recording, which a rerun reuses).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ReviewedObject {
    /// The object's id.
    pub object: String,
    pub scene: String,
    pub articulation: String,
    pub feasible_candidates: usize,
    pub no_feasible_candidate: bool,
    /// The failed candidates nearest to success, one tab each in the recording.
    pub cases: Vec<FailureCase>,
    /// The recording's file name.
    pub file: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FailureCase {
    /// Its candidate index.
    pub candidate: usize,
    /// Its failure reason.
    pub reason: Option<String>,
    pub failure: Option<Failure>,
    pub progress: f64,
}

/// An object a batch command could not process, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ObjectError {
    pub object: String,
    pub scene: String,
    pub error: String,
}

/// `mpao.eval` v1 (`mpao eval --out DIR`, `DIR/eval.json`): what was evaluated, the table, and
/// every object's result under every scorer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct EvalFile {
    pub dataset: String,
    pub split: String,
    /// The labels folder.
    pub labels: String,
    pub scorers: Vec<String>,
    /// The views the learned scorers saw (`--scorer-views`).
    pub scorer_views: Vec<usize>,
    /// Whether searches decoded (`--decode`) instead of ranking through the labels.
    pub decode: bool,
    pub max_tries: usize,
    pub ik_attempts: usize,
    pub table: Vec<Row>,
    pub objects: Vec<ScorerResults>,
    /// Objects left out, and why.
    pub skipped: Vec<SkippedObject>,
    /// Decoded searches whose outcome differed from the labels'.
    pub disagreements: Vec<String>,
}

impl Format for EvalFile {
    const NAME: &'static str = "mpao.eval";
    const VERSION: u32 = 1;
}

/// One scorer's results, object by object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ScorerResults {
    pub scorer: String,
    pub results: Vec<ObjectResult>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SkippedObject {
    pub object: String,
    pub error: String,
}

/// `mpao.eval_curves` v1 (`DIR/curves.json`): per family and scorer, the fraction of objects
/// solved within k tries, k = 1 … `k_max`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct EvalCurves {
    /// Always `1..=k_max`: what the series are indexed by.
    pub k: String,
    pub k_max: usize,
    pub series: Vec<Curve>,
}

impl Format for EvalCurves {
    const NAME: &'static str = "mpao.eval_curves";
    const VERSION: u32 = 1;
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Curve {
    /// An articulation family or `all`.
    pub family: String,
    pub scorer: String,
    /// Entry k − 1: solved within k tries / objects.
    pub solved_fraction: Vec<f64>,
}

//! Labelling, evaluation and baseline runs: the labels and failures indexes, `eval` and its
//! curves, `compare`, `rrt`.

use super::{ObjectError, SkippedObject};
use crate::feasibility::Failure;
use crate::io::format::Format;
use crate::object::Group;
use crate::search::eval::{LabelDiff, ObjectResult, Rechecked, Row};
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
    /// How those views were moved off `render`'s (`--view-shift`): degrees turned about the
    /// handle's vertical, metres raised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view_shift: Option<[f64; 2]>,
    /// Whether searches decoded (`--decode`) instead of ranking through the labels.
    pub decode: bool,
    pub max_tries: usize,
    pub ik_attempts: usize,
    /// Grasps per handle (`--grasps`): tries count (candidate, grasp) pairs.
    #[serde(default = "crate::labels::one", skip_serializing_if = "crate::labels::is_one")]
    pub grasps: usize,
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

/// `mpao.compare` v1 (`mpao compare --out F`): two labellings of the same objects compared
/// candidate by candidate, and searches that trust the test labels re-checked in the reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CompareFile {
    pub split: String,
    pub max_tries: usize,
    /// The reference labels folder.
    pub reference: String,
    /// The test labels folder.
    pub labels: String,
    /// Per articulation family and all.
    pub types: Vec<CompareType>,
    pub objects: Vec<ComparedObject>,
    pub skipped: Vec<SkippedObject>,
}

impl Format for CompareFile {
    const NAME: &'static str = "mpao.compare";
    const VERSION: u32 = 1;
}

/// One family's (or all objects') comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CompareType {
    #[serde(rename = "type")]
    pub family: Group,
    pub objects: usize,
    /// Objects with a feasible candidate in the reference / the test labels.
    pub reference_solved: usize,
    pub test_solved: usize,
    /// The candidates compared, summed.
    pub candidates: LabelDiff,
    pub scorers: Vec<CompareScorer>,
}

/// A scorer's searches on the test labels: plans found, plans valid in the reference, and
/// plans a search on the reference labels finds (objects).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CompareScorer {
    pub scorer: String,
    pub found: usize,
    pub valid: usize,
    pub reference_found: usize,
}

/// One object compared: its candidates and one re-checked search per scorer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ComparedObject {
    pub object: String,
    pub articulation: String,
    pub diff: LabelDiff,
    pub searches: Vec<Rechecked>,
}

/// `mpao.rrt` v1 (`mpao rrt --out F`): RRT-Connect from each object's waypoint IK solutions,
/// its paths checked with the method's criteria.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RrtFile {
    pub split: String,
    /// `waypoints` or `ends`.
    pub connect: String,
    pub seed: u64,
    /// Node spacing (rad).
    pub extend: f64,
    /// Samples per segment at most.
    pub max_samples: usize,
    pub types: Vec<RrtType>,
    pub objects: Vec<RrtObject>,
    pub skipped: Vec<SkippedObject>,
}

impl Format for RrtFile {
    const NAME: &'static str = "mpao.rrt";
    const VERSION: u32 = 1;
}

/// One family's (or all objects') figures; medians and minima are null without a found path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RrtType {
    #[serde(rename = "type")]
    pub family: Group,
    pub objects: usize,
    pub with_waypoints: usize,
    pub found: usize,
    pub feasible: usize,
    pub success_pct: Option<f64>,
    pub median_max_translation: Option<f64>,
    pub median_max_rotation: Option<f64>,
    pub min_max_translation: Option<f64>,
    pub min_max_rotation: Option<f64>,
    pub median_seconds: Option<f64>,
}

/// One object: without a candidate whose every waypoint is solved only `result` says why;
/// otherwise the strategy RRT started from, and when a path was found, its check.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RrtObject {
    pub object: String,
    pub articulation: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub candidate: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub candidate_success: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segments: Option<RrtSegments>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub found: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seconds: Option<f64>,
    /// The found path's check, its fields beside the others.
    #[serde(default, flatten)]
    pub path: Option<RrtPath>,
}

/// Segments connected of those tried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RrtSegments {
    pub connected: usize,
    pub tried: usize,
}

/// A found path checked: the verdict, its size, its largest deviation and its goal error
/// `[m, rad]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RrtPath {
    pub success: bool,
    pub reason: String,
    pub configurations: Option<usize>,
    pub states: usize,
    pub max_translation: Option<f64>,
    pub max_rotation: Option<f64>,
    pub goal: [f64; 2],
}

//! The reports batch commands write (`mpao merge`, `failures`, `eval`, …) as typed formats
//! (`io::format`): what a script reads of a run.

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

/// A finite number, or None (written as null: JSON has no NaN or infinity).
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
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

/// `mpao.urdf_import` v2 (`mpao import-urdf`'s `import.json`, or `import/<scene>.json` of one
/// input of several): what the input was read as, how it was sized and placed, and what became
/// of every movable joint.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ImportReport {
    /// The URDF read.
    pub urdf: String,
    /// `urdf` or `partnet_mobility`.
    pub source: String,
    pub scene: String,
    pub split: crate::split::Split,
    pub base_link: Option<String>,
    pub handle_pattern: String,
    /// The semantic file the parts' labels came from.
    pub semantics: Option<String>,
    /// `meta.json`'s `model_cat`.
    pub model_cat: Option<String>,
    /// World metres per URDF unit.
    pub scale: f64,
    /// Where the scale came from, in words.
    pub scale_source: String,
    /// URDF root frame → world, row-major, the scale included.
    pub urdf_to_world: [[f64; 4]; 4],
    /// The scene's size in the world (m): x, y, z.
    pub extent: [f64; 3],
    pub links: usize,
    pub joints: usize,
    pub movable_joints: usize,
    pub handle_links: usize,
    pub links_without_geometry: usize,
    pub scene_triangles: usize,
    pub imported: Vec<ImportedPart>,
    pub objects_per_type: std::collections::BTreeMap<String, usize>,
    pub imported_per_label: std::collections::BTreeMap<String, usize>,
    pub skipped: Vec<crate::environment::Skipped>,
    pub skipped_per_reason: std::collections::BTreeMap<String, usize>,
    pub skipped_per_label: std::collections::BTreeMap<String, usize>,
    pub unreadable_meshes: Vec<UnreadableMesh>,
    pub warnings: Vec<String>,
}

impl Format for ImportReport {
    const NAME: &'static str = "mpao.urdf_import";
    const VERSION: u32 = 2;
}

/// One imported object: its joint, handle and what it was made.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ImportedPart {
    pub id: String,
    pub joint: String,
    pub handle_link: String,
    pub handle_visual: Option<String>,
    pub label: Option<String>,
    pub articulation: crate::object::ArticulationType,
    pub category: crate::object::Category,
    pub range: f64,
    /// +1 or −1: which way the joint opens.
    pub direction: f64,
    pub handle: crate::object::HandleKind,
    pub synthesized_handle: bool,
    /// The face's width and height (m).
    pub size: [f64; 2],
    /// The part body's triangles.
    pub part_triangles: Option<usize>,
}

/// A mesh that could not be found or read (the rest was imported).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct UnreadableMesh {
    pub element: String,
    pub problem: String,
}

/// `mpao.urdf_import_batch` v1 (`import.json` of several inputs): each input's scene and report,
/// or its error.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ImportBatch {
    pub inputs: Vec<BatchInput>,
}

impl Format for ImportBatch {
    const NAME: &'static str = "mpao.urdf_import_batch";
    const VERSION: u32 = 1;
}

/// One input of a batch: imported (`scene`, `report`, `objects`), or not (`error`; an input with
/// nothing importable has both).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct BatchInput {
    pub input: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
    /// Its report, relative to `import.json`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objects: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// `mpao.detection_data` v1 (`mpao export-detection --out DIR`, `DIR/index.json`): per scene
/// its tensors file and the true parts of each view, in the tensors' pixels.
#[cfg(feature = "onnx")]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DetectionData {
    pub dataset: String,
    pub split: String,
    /// Side of the tensors (px).
    pub size: u32,
    /// Side the views were rendered at (px).
    pub render: u32,
    pub views_per_object: usize,
    pub seed: u64,
    /// The pixel and point conventions, in words.
    pub points: String,
    pub scenes: Vec<DetectionScene>,
    pub failed: Vec<SceneError>,
}

#[cfg(feature = "onnx")]
impl Format for DetectionData {
    const NAME: &'static str = "mpao.detection_data";
    const VERSION: u32 = 1;
}

/// One scene's views: `inputs` its N × 4 × S × S tensors (.npy, relative to the index), views
/// in the same order.
#[cfg(feature = "onnx")]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DetectionScene {
    pub scene: String,
    pub inputs: String,
    pub views: Vec<DetectionView>,
}

/// One view of an object (the marker on its handle) and every part it shows.
#[cfg(feature = "onnx")]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DetectionView {
    pub object: String,
    pub view: usize,
    pub parts: Vec<crate::detect::Detection>,
}

/// A scene a batch command could not process, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SceneError {
    pub scene: String,
    pub error: String,
}

/// `mpao.training` v1 (`mpao export-training --out DIR`, `DIR/manifest.json`): every input
/// tensor with its object and label file, the tensors' shapes and meaning, and the objects that
/// could not be exported.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TrainingData {
    pub dataset: String,
    pub labels: String,
    pub split: String,
    /// Views per object.
    pub views: usize,
    /// Side of the input tensors (px).
    pub size: u32,
    pub seed: u64,
    /// Feasible plans kept per object for the imitation baseline (0: none).
    pub trajectories: usize,
    pub input: TensorInfo,
    pub label: TensorInfo,
    pub waypoints: TensorInfo,
    pub trajectory: TensorInfo,
    pub entries: Vec<TrainingEntry>,
    pub failed: Vec<SkippedObject>,
}

impl Format for TrainingData {
    const NAME: &'static str = "mpao.training";
    const VERSION: u32 = 1;
}

/// What one kind of tensor file holds.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TensorInfo {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<Vec<u64>>,
    pub dtype: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalisation: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub meaning: Option<String>,
}

/// One input tensor (one view of one object) and its label, relative to the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TrainingEntry {
    pub object: String,
    pub scene: String,
    pub split: crate::split::Split,
    pub articulation: String,
    pub family: crate::object::Family,
    pub view: usize,
    pub input: String,
    pub label: String,
    /// Feasible candidates.
    pub positives: usize,
    /// Where the marker is in the view (px), if it is in view.
    pub marker_px: Option<[f64; 2]>,
    /// With `--trajectories`: the waypoints in the view's camera frame and the object's plans.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectories: Option<String>,
}

/// `mpao.scale_import` v2 (`mpao import-scale --out DIR`, `DIR/summary.json`): what the Scale
/// task lists held, what was written and lifted, and every problem met on the way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ScaleImportSummary {
    /// The task lists, in order (`problems[].file` indexes them).
    pub sources: Vec<String>,
    pub tasks: usize,
    pub unreadable_tasks: usize,
    pub images: usize,
    pub faces: usize,
    pub handles: usize,
    pub annotations_written: usize,
    pub faces_without_handle: usize,
    pub unmatched_handles: usize,
    /// Faces lifted (0 without cameras).
    pub lifted: usize,
    /// With the release's views (`--scenes-dict`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub release: Option<ReleaseImport>,
    pub problems_count: usize,
    pub problems: Vec<ScaleProblem>,
    pub without_handle: Vec<ImageFace>,
    pub unmatched: Vec<ImageHandle>,
}

impl Format for ScaleImportSummary {
    const NAME: &'static str = "mpao.scale_import";
    const VERSION: u32 = 2;
}

/// One problem, with where it was met: task list (`file`, an index into `sources`), `task`,
/// `image`, the face's or annotation's uuid.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ScaleProblem {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub face: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub annotation: Option<String>,
    pub problem: String,
}

/// A face (its uuid) of an image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ImageFace {
    pub image: String,
    pub face: String,
}

/// A handle (its uuid) of an image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ImageHandle {
    pub image: String,
    pub handle: String,
}

/// The release's views: images rendered, faces lifted, parts merged, per scene.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ReleaseImport {
    pub scenes: usize,
    pub images_rendered: usize,
    pub render_seconds: f64,
    pub lifted: usize,
    pub refused: usize,
    pub objects: usize,
    pub quality_failed: usize,
    /// Scenes given up at `--item-timeout` (left out of the dataset).
    pub timed_out_scenes: Vec<String>,
    pub per_scene: Vec<ReleaseScene>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ReleaseScene {
    pub scene: String,
    pub split: crate::split::Split,
    pub mesh: String,
    pub images: usize,
    pub faces: usize,
    pub lifted: usize,
    pub parts: usize,
    pub objects: Vec<MergedObject>,
    pub quality_failed: Vec<QualityFailure>,
}

/// An object and the annotations (ids) of its sightings, merged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct MergedObject {
    pub object: String,
    pub sightings: Vec<String>,
}

/// An object and the quality checks it failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct QualityFailure {
    pub object: String,
    pub failed: Vec<String>,
}

/// `mpao.lift_eval` v2 (`mpao lift-eval --out F`): the annotation round trip, per noise level
/// (or the detector) and type, and per object.
#[cfg(feature = "onnx")]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LiftEvalFile {
    /// Side of the rendered view (px).
    pub size: u32,
    /// Seed of the pixel noise.
    pub seed: u64,
    pub table: Vec<LiftEvalRow>,
    pub objects: Vec<LiftRecord>,
}

#[cfg(feature = "onnx")]
impl Format for LiftEvalFile {
    const NAME: &'static str = "mpao.lift_eval";
    const VERSION: u32 = 2;
}

/// One row: a noise level (or the detector) and a type. Errors are medians and maxima over the
/// lifts that did not fail (m, deg; null without any).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LiftEvalRow {
    #[serde(rename = "type")]
    pub family: Group,
    pub objects: usize,
    pub failed: usize,
    pub median_corner_m: Option<f64>,
    pub median_handle_m: Option<f64>,
    pub median_waypoint_m: Option<f64>,
    pub median_normal_deg: Option<f64>,
    pub max_corner_m: Option<f64>,
    pub max_handle_m: Option<f64>,
    pub max_waypoint_m: Option<f64>,
    pub max_normal_deg: Option<f64>,
    /// The click noise (px), without `--detector`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_px: Option<f64>,
    /// `detector` with `--detector`, and the detector's figures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub missed: Option<usize>,
    /// Lifts of the wrong type (`--detector`, `--guess-type`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrong_type: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parts_in_view: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parts_found: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detections: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detections_on_a_part: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub marker_checked: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub marker_right: Option<usize>,
    /// Drawers decoded from their lift and re-checked (`--decode`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drawers: Option<DrawerFigures>,
}

/// Drawers decoded from their lifted annotation: plans found, valid on the true drawer at the
/// method's tolerances, and within 0.05 m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DrawerFigures {
    pub decoded: usize,
    pub found: usize,
    pub valid: usize,
    pub valid_5cm: usize,
}

/// One object at one noise level: the lift's errors and report, or why it failed.
#[cfg(feature = "onnx")]
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LiftRecord {
    pub object: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_px: Option<f64>,
    /// With `--detector`: the face detected under the marker (null: none).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub detection: Option<Option<crate::detect::Detection>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matches: Option<crate::detect::Matches>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<crate::lift::LiftError>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub articulation: Option<crate::object::ArticulationType>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<crate::lift::LiftReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decode: Option<DrawerRecheck>,
}

/// A drawer's plan from its lift, re-checked: found, valid at 0.01 m and 0.05 m, and the
/// strict re-check's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DrawerRecheck {
    pub found: bool,
    pub valid: bool,
    pub valid_5cm: bool,
    pub recheck: String,
}

/// A field that is there, null or not: `Some(None)` for null (absent is None, by `default`).
#[cfg(feature = "onnx")]
fn present<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

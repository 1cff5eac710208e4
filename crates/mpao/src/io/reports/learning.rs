//! What the learned parts are trained and judged on: the training and detection data, and the
//! lift round trip (`lift-eval`).

#[cfg(feature = "onnx")]
use super::SceneError;
use super::SkippedObject;
use crate::io::format::Format;
use crate::object::Group;
use serde::{Deserialize, Serialize};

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

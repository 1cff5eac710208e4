//! The imports' reports: `import-urdf` (one input, and several) and `import-scale`.

use crate::io::format::Format;
use serde::{Deserialize, Serialize};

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

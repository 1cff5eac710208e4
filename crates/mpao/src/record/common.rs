//! What the parts of an inspection's recording share: the inspection being drawn and what it
//! carries (`Inspection`, the environment, a 2D annotation, a search), the outcome classes and
//! their colours, and conversions to Rerun's types. `inspection` logs it, calling on `heatmaps`,
//! `plan` and `urdf_tree`, which read it from here.

use crate::candidates::GridSpec;
use crate::feasibility::{FailureReason, Outcome, Plan, SUCCESS};
use crate::geometry::TriMesh;
use crate::math::Pose;
use crate::object::ArticulatedObject;
use crate::object::articulation::Articulation;
use crate::quality::Check;
use crate::robot::Robot;
use crate::search::Try;

pub use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;

pub type RecResult<T> = Result<T, rerun::RecordingStreamError>;

/// Everything one inspection shows.
pub struct Inspection<'a> {
    pub title: String,
    pub scene: &'a TriMesh,
    pub obj: &'a ArticulatedObject,
    pub art: &'a Articulation,
    pub checks: &'a [Check],
    pub grid: &'a GridSpec,
    pub arms: usize,
    pub labels: &'a [Outcome],
    /// The plan shown, with the robot at its column height.
    pub plan: Option<(&'a Plan, &'a Robot)>,
    /// (height, arm configuration) whose scores colour the base-grid tiles; None: the plan's.
    pub tiles: Option<(usize, usize)>,
    /// The path tolerance in use (m, rad), drawn beside the deviations.
    pub path_tolerance: (f64, f64),
    /// A search to play back on the `try` timeline (`mpao search`); `labels` may then be empty.
    pub search: Option<SearchTrace<'a>>,
    /// The rendered view of the object (what an image scorer sees), shown as a camera in 3D.
    pub view: Option<&'a crate::render::View>,
    /// Depth obstacles the plans were checked against (seen voxels, the surface of unseen space
    /// taken as occupied); None: the full scene.
    pub obstacles: Option<&'a crate::depth::DepthDrawing>,
    /// A 2D annotation on `view`'s image: the clicks, and the object's corners and handle
    /// projected back (None: not on the image).
    pub annotation: Option<AnnotationOverlay>,
    /// An imported environment the scene came from, drawn link by link with the object's joint
    /// moving (record/urdf_tree.rs); None: the scene mesh alone (generated kitchens).
    pub environment: Option<EnvironmentDrawing<'a>>,
}

impl Inspection<'_> {
    /// How many grasps per handle the labels cover (Θ once per grasp, `--grasps`); None when
    /// they are not all of Θ (a search without labels).
    pub fn label_grasps(&self) -> Option<usize> {
        let n = self.grid.count(self.arms);
        (n > 0 && !self.labels.is_empty() && self.labels.len().is_multiple_of(n)).then(|| self.labels.len() / n)
    }

    /// The label of Θ's candidate `i` with its best grasp (`labels::best_grasp`; with one
    /// grasp, its label).
    pub fn best_label(&self, i: usize) -> &Outcome {
        crate::labels::best_grasp(self.labels, self.grid.count(self.arms), i)
    }
}

/// The name of a candidate's grasp, for logs and reports: "" for the paper's when it is the
/// only one.
pub(super) fn grasp_note(grasp: usize, grasps: usize) -> String {
    match (grasp, grasps) {
        (0, 0 | 1) => String::new(),
        (g, _) => format!(", grasp {g} ({})", crate::object::grasp::GRASP_NAMES.get(g).copied().unwrap_or("?")),
    }
}

/// An imported environment in an inspection: its URDF tree and the object's joint in it.
#[derive(Clone, Copy)]
pub struct EnvironmentDrawing<'a> {
    pub env: &'a crate::environment::WorldEnvironment,
    pub object: &'a crate::environment::EnvironmentObject,
}

/// A 2D annotation and the object's reprojection, drawn on the view's image.
#[derive(Debug, Clone, PartialEq)]
pub struct AnnotationOverlay {
    pub clicked: (crate::lift::Quad, crate::lift::Line),
    pub reprojected: Option<(crate::lift::Quad, crate::lift::Line)>,
}

/// What a search tried, for playback.
pub struct SearchTrace<'a> {
    pub scorer: String,
    /// The scorer's score per candidate of Θ (None: a scorer that makes its own candidates).
    pub scores: Option<&'a [f64]>,
    pub tries: &'a [Try],
    pub found: Option<usize>,
    /// The robot at each column height, to draw the arm at θ₀ of each try.
    pub robots: Vec<&'a Robot>,
    pub seconds: f64,
}

/// Scores on the ground truth's scale [0, 1], for maps: scores already in [0, 1] (success
/// rates, probabilities, random ranks) as they are, others (a learned model's logits) through
/// the logistic function, so a scorer's 0.8 means what the labels' would; NaN as 0.
pub fn unit_scores(scores: &[f64]) -> Vec<f32> {
    let unit = scores.iter().filter(|v| v.is_finite()).all(|v| (0.0..=1.0).contains(v));
    let map = |v: f64| if unit { v } else { 1.0 / (1.0 + (-v).exp()) };
    scores.iter().map(|&v| if v.is_nan() { 0.0 } else { map(v).clamp(0.0, 1.0) as f32 }).collect()
}

/// Classes of the reason map (class id = index + 1; 0 = separator): success, then each
/// failure reason in check order, with its colour.
pub const REASON_CLASSES: [(Option<FailureReason>, [u8; 3]); 8] = [
    (None, [40, 200, 80]),
    (Some(FailureReason::BaseInCollision), [90, 90, 90]),
    (Some(FailureReason::IkFailed), [50, 80, 160]),
    (Some(FailureReason::GoalError), [150, 60, 200]),
    (Some(FailureReason::Deviation), [240, 180, 40]),
    (Some(FailureReason::SelfCollision), [250, 120, 200]),
    (Some(FailureReason::SceneCollision), [220, 50, 40]),
    (Some(FailureReason::PartCollision), [240, 110, 20]),
];

pub(super) fn reason_class(o: &Outcome) -> u8 {
    let r = o.failure.as_ref().map(|f| f.reason());
    REASON_CLASSES.iter().position(|(c, _)| *c == r).map(|i| i as u8 + 1).unwrap_or(0)
}

pub(super) fn class_name(c: Option<FailureReason>) -> &'static str {
    c.map(FailureReason::name).unwrap_or(SUCCESS)
}

/// Score of a candidate for maps: 1 for success, else 0.05 + 0.85 × how far it got.
pub fn score(o: &Outcome) -> f32 {
    if o.success { 1.0 } else { (0.05 + 0.85 * o.progress) as f32 }
}

pub(super) fn p3(p: &nalgebra::Point3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

pub(super) fn v3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

pub(super) fn transform(p: &Pose) -> rerun::Transform3D {
    let q = p.rotation.quaternion();
    rerun::Transform3D::from_translation_rotation(
        v3(&p.translation.vector),
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

pub(super) const WHITE: [u8; 4] = [235, 235, 235, 255];
pub(super) const RED: [u8; 4] = [230, 30, 30, 255];

/// Viridis-like ramp for tiles: dark blue (0) to yellow-green (1).
pub(super) fn color_of(s: f32) -> [u8; 4] {
    let stops = [
        (0.0, [68, 1, 84]),
        (0.33, [59, 82, 139]),
        (0.66, [33, 145, 140]),
        (0.9, [94, 201, 98]),
        (1.0, [253, 231, 37]),
    ];
    let s = s.clamp(0.0, 1.0);
    for w in stops.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if s <= b {
            let t = (s - a) / (b - a);
            let mix = |i: usize| (ca[i] as f32 + (cb[i] as f32 - ca[i] as f32) * t) as u8;
            return [mix(0), mix(1), mix(2), 255];
        }
    }
    [253, 231, 37, 255]
}

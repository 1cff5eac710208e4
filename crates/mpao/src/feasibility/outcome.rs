//! What checking a candidate produces: its outcome, the failure with its details, contacts and
//! recorded states. Failure reasons and contact kinds are enums with one name table each, used
//! by labels, stats and recordings alike.

use crate::candidates::CandidateIndex;
use crate::math::Pose;
use serde::{Deserialize, Serialize};

/// Why a candidate failed, in check order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    BaseInCollision,
    IkFailed,
    GoalError,
    Deviation,
    SelfCollision,
    SceneCollision,
    PartCollision,
}

/// The one table of reason names (as in label files, stats and recordings), in check order.
const REASON_NAMES: [(FailureReason, &str); 7] = [
    (FailureReason::BaseInCollision, "base_in_collision"),
    (FailureReason::IkFailed, "ik_failed"),
    (FailureReason::GoalError, "goal_error"),
    (FailureReason::Deviation, "deviation"),
    (FailureReason::SelfCollision, "self_collision"),
    (FailureReason::SceneCollision, "scene_collision"),
    (FailureReason::PartCollision, "part_collision"),
];

/// The name of a candidate that passed every check, beside the failure reasons.
pub const SUCCESS: &str = "success";

impl FailureReason {
    pub const ALL: [FailureReason; 7] = {
        let mut all = [FailureReason::BaseInCollision; 7];
        let mut i = 0;
        while i < 7 {
            all[i] = REASON_NAMES[i].0;
            i += 1;
        }
        all
    };

    pub fn name(self) -> &'static str {
        REASON_NAMES[self as usize].1
    }

    pub fn from_name(name: &str) -> Option<Self> {
        REASON_NAMES.iter().find(|(_, n)| *n == name).map(|(r, _)| *r)
    }
}

/// The name of an outcome's result: its failure reason, or "success".
pub fn result_name(failure: Option<&Failure>) -> &'static str {
    failure.map(|f| f.reason().name()).unwrap_or(SUCCESS)
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Failure {
    BaseInCollision {
        link: String,
        point: [f64; 3],
    },
    IkFailed {
        waypoint: usize,
        position_error: f64,
        rotation_error: f64,
    },
    GoalError {
        translation: f64,
        rotation: f64,
    },
    Deviation {
        step: usize,
        translation: f64,
        rotation: f64,
        /// The whole plan, measured past its first state off the path: what a looser path
        /// tolerance would accept (`stats --fig5`). None in labels made before it was recorded.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        whole: Option<WholePath>,
    },
    SelfCollision {
        step: usize,
        link_a: String,
        link_b: String,
    },
    SceneCollision {
        step: usize,
        link: String,
        point: [f64; 3],
    },
    PartCollision {
        step: usize,
        link: String,
        point: [f64; 3],
    },
}

/// A plan that left the path, measured to its end: its largest deviation over every state and
/// whether any state collides (self, scene, part).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct WholePath {
    pub max_translation: f64,
    pub max_rotation: f64,
    pub collision_free: bool,
}

impl Failure {
    pub fn reason(&self) -> FailureReason {
        match self {
            Failure::BaseInCollision { .. } => FailureReason::BaseInCollision,
            Failure::IkFailed { .. } => FailureReason::IkFailed,
            Failure::GoalError { .. } => FailureReason::GoalError,
            Failure::Deviation { .. } => FailureReason::Deviation,
            Failure::SelfCollision { .. } => FailureReason::SelfCollision,
            Failure::SceneCollision { .. } => FailureReason::SceneCollision,
            Failure::PartCollision { .. } => FailureReason::PartCollision,
        }
    }

    /// A deviation with the whole plan's measurement; any other failure as it is.
    pub fn with_whole(self, w: WholePath) -> Failure {
        match self {
            Failure::Deviation { step, translation, rotation, .. } => {
                Failure::Deviation { step, translation, rotation, whole: Some(w) }
            }
            f => f,
        }
    }

    /// The failure a contact at interpolated state `step` stands for.
    pub fn from_contact(step: usize, c: &Contact) -> Failure {
        match c.kind {
            ContactKind::SelfPair => {
                Failure::SelfCollision { step, link_a: c.link.clone(), link_b: c.other.clone().unwrap_or_default() }
            }
            ContactKind::Part => Failure::PartCollision { step, link: c.link.clone(), point: c.point },
            ContactKind::Scene => Failure::SceneCollision { step, link: c.link.clone(), point: c.point },
        }
    }
}

/// What a candidate's decoding produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Outcome {
    pub success: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<Failure>,
    /// Largest path deviation over the states checked (m, rad).
    pub max_translation: f64,
    pub max_rotation: f64,
    /// Sum over joints of |Δq| along the plan (rad).
    pub joint_path_length: f64,
    /// Interpolated states checked.
    pub states: usize,
    /// How far the plan got before failing, in [0, 1] (1 for a success).
    pub progress: f64,
}

impl Outcome {
    /// Not (yet) a success, no failure named, nothing measured; `progress` so far.
    pub fn unfinished(progress: f64) -> Outcome {
        Outcome {
            success: false,
            failure: None,
            max_translation: 0.0,
            max_rotation: 0.0,
            joint_path_length: 0.0,
            states: 0,
            progress,
        }
    }

    pub fn reason_name(&self) -> &'static str {
        result_name(self.failure.as_ref())
    }
}

/// What a link touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum ContactKind {
    /// Another link of the robot (`Contact::other`).
    #[serde(rename = "self")]
    SelfPair,
    /// The static scene.
    #[serde(rename = "scene")]
    Scene,
    /// The articulating part at its current opening.
    #[serde(rename = "part")]
    Part,
}

impl ContactKind {
    pub fn name(self) -> &'static str {
        match self {
            ContactKind::SelfPair => "self",
            ContactKind::Scene => "scene",
            ContactKind::Part => "part",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Contact {
    pub kind: ContactKind,
    pub link: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub other: Option<String>,
    pub point: [f64; 3],
}

/// One interpolated state of a plan, for `mpao plan` and recordings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StepState {
    pub q: Vec<f64>,
    pub opening: f64,
    pub translation: f64,
    pub rotation: f64,
    /// Links in collision at this state (self, scene or part), with contact points.
    pub collisions: Vec<Contact>,
}

/// Everything a full decode reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub candidate: CandidateIndex,
    pub base: Pose,
    pub outcome: Outcome,
    /// Joint vectors at the waypoints solved.
    pub waypoint_q: Vec<Vec<f64>>,
    /// Joint vectors at every target solved (the waypoints and the substeps between them;
    /// equal to `waypoint_q` without substeps).
    pub target_q: Vec<Vec<f64>>,
    /// The opening fraction of the path target of each `target_q`.
    pub target_s: Vec<f64>,
    /// Every interpolated state (only when asked for: `decode_full`).
    pub steps: Vec<StepState>,
}

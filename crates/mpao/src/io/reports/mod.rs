//! The reports batch commands write (`mpao merge`, `failures`, `eval`, imports, exports, …) as
//! typed formats (`io::format`): what a script reads of a run. `runs`: labelling, evaluation and
//! baseline runs; `imports`: the URDF and Scale imports; `learning`: training and detection
//! data, the lift round trip.

mod imports;
mod learning;
mod runs;

pub use imports::*;
pub use learning::*;
pub use runs::*;

use serde::{Deserialize, Serialize};

/// An object a batch command could not process, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ObjectError {
    pub object: String,
    pub scene: String,
    pub error: String,
}

/// An object left out of a batch, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SkippedObject {
    pub object: String,
    pub error: String,
}

/// A scene a batch command could not process, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SceneError {
    pub scene: String,
    pub error: String,
}

/// A finite number, or None (written as null: JSON has no NaN or infinity).
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

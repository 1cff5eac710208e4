//! mpao: a re-implementation of "Predicting Motion Plans for Articulating Everyday Objects"
//! (Gupta, Shepherd, Gupta; ICRA 2023) as an inspector.
//!
//! Data flows one way: files (`io`) → core structs (`robot`, `geometry`, `object`, `scene`) →
//! computation (kinematics, IK, Sequential IK, labels, searches) → results → recordings
//! (`record`). Reading and writing files is `io`'s (and `record`'s, which writes `.rrd`).

pub mod error;
pub mod geometry;
pub mod guard;
pub mod io;
pub mod math;
pub mod robot;

pub use error::{Error, Exit, Result};
#[cfg(feature = "cli")]
pub mod args;
pub mod candidates;
pub mod collide;
pub mod depth;
#[cfg(feature = "onnx")]
pub mod detect;
pub mod environment;
pub mod feasibility;
pub mod generate;
pub mod importer;
#[cfg(feature = "record")]
pub mod inspect;
pub mod labels;
pub mod lift;
pub mod object;
#[cfg(feature = "onnx")]
pub mod onnx;
pub mod paper;
pub mod pipeline;
pub mod planners;
pub mod quality;
#[cfg(feature = "record")]
pub mod record;
pub mod release;
pub mod render;
pub mod scene;
pub mod search;
pub mod split;

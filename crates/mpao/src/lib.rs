//! mpao: a re-implementation of "Predicting Motion Plans for Articulating Everyday Objects"
//! (Gupta, Shepherd, Gupta; ICRA 2023) as an inspector.
//!
//! Data flows one way: files (`io`) → core structs (`robot`, `geometry`, `object`, `scene`) →
//! computation (kinematics, IK, Sequential IK, labels, searches) → results → recordings
//! (`record`). Reading and writing files is `io`'s (and `record`'s, which writes `.rrd`).
//!
//! One object of the embedded dataset, made in memory, and its 7040 candidate strategies
//! checked (what `mpao label` writes for it):
//!
//! ```
//! use mpao::candidates::{ArmConfigs, GridSpec};
//! use mpao::feasibility::{CheckOptions, Checker};
//! use mpao::generate::{DEFAULT_SEED, Variety, generate_scene_with};
//!
//! let kitchen = generate_scene_with(DEFAULT_SEED, 0, Variety::Classic);
//! let scene = mpao::scene::Scene::new(kitchen.mesh).unwrap();
//! let obj = kitchen.objects.iter().find(|o| o.id == "kitchen_000_04_drawer").unwrap();
//! // The robot plans against the scene without the part it moves.
//! let obstacles = scene.without_part(obj).unwrap();
//! let grid = GridSpec::default();
//! let arms = ArmConfigs::embedded().configs;
//! let robots = mpao::io::robot::panda_robots(&grid.heights).unwrap();
//! let checker = Checker::new(obj, &obstacles, &robots, &arms, &grid, CheckOptions::default()).unwrap();
//! let outcomes = mpao::labels::label_all(&checker);
//! assert_eq!(outcomes.len(), 7040);
//! assert!(outcomes.iter().any(|o| o.success), "the drawer opens from some base pose");
//! ```
//!
//! # Features
//!
//! All on by default (the command line and the Python module use them); a library user who
//! wants the kinematics, checks, labels and searches only turns them off
//! (`default-features = false`, docs/library.md):
//!
//! - `record`: Rerun recordings (`record`, `inspect`);
//! - `onnx`: the learned scorer, the imitation baseline and the detector through tract (`onnx`,
//!   `detect`, `search::learned`, `search::imitation`);
//! - `parquet`: labels as Parquet (without it, JSON labels only);
//! - `plot`: the evaluation's curves as PNG (`io::plot`);
//! - `cli`: the flag groups the commands share (`args`) and clap's value names on option enums.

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
pub mod problem;
pub mod quality;
#[cfg(feature = "record")]
pub mod record;
pub mod release;
pub mod render;
pub mod scale_import;
pub mod scene;
pub mod search;
pub mod split;

//! The integration tests, one binary (one link of the library instead of one per file): each
//! module is one area, run with `cargo test --release --test it [NAME]`; fixtures shared by
//! several are in `common`.

mod common;

mod articulation;
mod book;
mod check_trajectory;
mod cli;
mod cluster;
mod depth;
mod detector;
mod feasibility;
mod formats;
mod franka_description;
mod fuzz;
mod given_view;
mod grasps;
mod hostile;
mod imitation;
mod import_scale;
mod import_urdf;
mod kinematics;
mod kinova;
mod label_cli;
mod label_identity;
mod layers;
mod learned;
mod lift;
mod paper_figures;
mod recordings;
mod release;
mod render;
mod rrt;
mod scenes_and_objects;
mod search;
mod search_cli;
mod slurm;
mod urdf_loading;
mod urdf_standard;
mod viewers;

//! File formats → core structs. Everything here reports bad input as `Error` naming the file.

pub mod mesh;
pub mod urdf;
pub mod robot;

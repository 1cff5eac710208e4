//! The commands, one file each: its flags (`Args`, clap), the checked `Config` they become
//! (`Args::config`), and `run`: library calls and the report. `cli.rs` only dispatches. What
//! several commands share lives in the library (`mpao::pipeline`, `mpao::search`, `mpao::io`);
//! the shared flag groups are `mpao::args` (the Python module parses its keyword arguments with
//! them too); here are only the terminal output helpers below.

pub mod arm_configs;
pub mod check;
pub mod check_trajectory;
pub mod compare;
pub mod demo;
pub mod detect;
pub mod eval;
pub mod export_detection;
pub mod export_training;
pub mod failures;
pub mod generate;
pub mod import_scale;
pub mod import_urdf;
pub mod inspect;
pub mod label;
pub mod lift;
pub mod lift_eval;
pub mod merge;
pub mod overview;
pub mod plan;
pub mod prior;
pub mod render;
pub mod robot;
pub mod rrt;
pub mod score;
pub mod search;
pub mod stats;

use indicatif::{ProgressBar, ProgressStyle};

/// Where a command's report goes: stdout, unless the recording itself goes there.
pub fn report_stream(sink: &mpao::record::Sink) -> Box<dyn std::io::Write> {
    if sink.is_stdout() { Box::new(std::io::stderr()) } else { Box::new(std::io::stdout()) }
}

/// One line saying where a recording went (`size`: of a file).
pub fn sent(sink: &mpao::record::Sink, size: Option<u64>) -> String {
    match (sink, size) {
        (mpao::record::Sink::File(p), Some(n)) => {
            format!(
                "recording -> {} ({:.1} MiB); open it with: rerun {}",
                p.display(),
                n as f64 / 1048576.0,
                p.display()
            )
        }
        _ => format!("recording sent to {sink}"),
    }
}

/// The progress bar of batch runs over objects.
pub fn object_progress(n: usize) -> ProgressBar {
    let bar = ProgressBar::new(n as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} objects {elapsed_precise} eta {eta} {msg}").expect("style"),
    );
    bar
}

/// `--item-timeout`'s value: a positive, finite number of seconds.
pub fn positive_seconds(s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}': expected a positive number of seconds")),
    }
}

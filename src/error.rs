//! Typed errors for user input. Every variant names the file (or `<embedded>`) and what is wrong,
//! so the CLI can print one clear line and exit non-zero instead of panicking.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read at all (missing, permissions, ...).
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },

    /// A file was read but its content is unusable. `what` names the element or field.
    #[error("{}: {what}: {msg}", path.display())]
    Invalid { path: PathBuf, what: String, msg: String },

    /// Geometry that cannot be used, found where no file is known (e.g. a mesh built in
    /// memory); `in_file` names the file once a caller knows it.
    #[error("{what}: {msg}")]
    Geometry { what: String, msg: String },

    /// A request that does not fit the loaded data (unknown frame, wrong joint count, ...).
    #[error("{0}")]
    Usage(String),

    /// Work given up after its time limit (`--item-timeout`), so a batch goes on.
    #[error("{0}")]
    TimedOut(String),

    /// A mistake on the command line itself (a malformed or contradictory flag): exit code 2,
    /// like the ones clap finds.
    #[error("{0}")]
    Flag(String),
}

impl Error {
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io { path: path.as_ref().to_path_buf(), source }
    }

    pub fn invalid(path: impl AsRef<Path>, what: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Invalid { path: path.as_ref().to_path_buf(), what: what.into(), msg: msg.into() }
    }

    pub fn geometry(what: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Geometry { what: what.into(), msg: msg.into() }
    }

    /// A `Geometry` error becomes `Invalid` naming `path`; other errors are kept.
    pub fn in_file(self, path: impl AsRef<Path>) -> Self {
        match self {
            Error::Geometry { what, msg } => Error::Invalid { path: path.as_ref().to_path_buf(), what, msg },
            e => e,
        }
    }

    pub fn usage(msg: impl Into<String>) -> Self {
        Error::Usage(msg.into())
    }

    pub fn flag(msg: impl Into<String>) -> Self {
        Error::Flag(msg.into())
    }

    /// The process exit code of this error: 2 for a command-line mistake, 1 for the rest.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Flag(_) => 2,
            _ => 1,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;

/// One batch item's time limit (`--item-timeout`): started when the item starts, checked
/// between its bounded steps (a candidate, a mesh file, an image), so one pathological item
/// costs at most the limit plus one step.
#[derive(Debug, Clone, Copy)]
pub struct Deadline {
    at: std::time::Instant,
    limit: std::time::Duration,
}

impl Deadline {
    pub fn after(limit: std::time::Duration) -> Self {
        Deadline { at: std::time::Instant::now() + limit, limit }
    }

    pub fn passed(&self) -> bool {
        std::time::Instant::now() > self.at
    }

    /// The error of `work` ("labelling X", "importing Y") given up at this limit.
    pub fn error(&self, work: &str) -> Error {
        Error::TimedOut(format!("{work} took longer than {} s: left out", self.limit.as_secs_f64()))
    }

    /// `Err(self.error(work))` once the limit has passed.
    pub fn check(&self, work: &str) -> Result<()> {
        if self.passed() { Err(self.error(work)) } else { Ok(()) }
    }
}

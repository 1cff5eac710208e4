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

    /// A request that does not fit the loaded data: a frame the robot lacks, a joint count, a
    /// grid or candidate count that differs, labels or objects that are not there.
    #[error("{0}")]
    Mismatch(String),

    /// An output that could not be made (a recording's sink, a plot, a table writer).
    #[error("{0}")]
    Output(String),

    /// The work was done and found nothing to go on with (e.g. no face detected in a view).
    #[error("{0}")]
    Unsolved(String),

    /// A 2D annotation whose lift went wrong (face hidden, seen through, misprojected).
    #[error("{0}")]
    Refused(String),

    /// Work given up after its time limit (`--item-timeout`), so a batch goes on.
    #[error("{0}")]
    TimedOut(String),

    /// A mistake on the command line itself (a malformed, missing or contradictory flag, or a
    /// Python argument standing for one): exit code 2, like the ones clap finds.
    #[error("{0}")]
    Flag(String),

    /// mpao's own consistency check failed, or a part of it built in (a shipped model, a thread
    /// pool) would not start: a bug to report, not bad input.
    #[error("internal error (please report): {0}")]
    Internal(String),
}

/// How a command ends, as its process exit code: one meaning each (docs/commands.md, "Exit
/// codes"). Commands return it; an `Error` maps onto it with `Error::exit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// 0: done.
    Ok = 0,
    /// 1: bad input — a file, a mesh, a model, a request that does not fit the loaded data, an
    /// output that could not be written, work past its time limit. A batch command that left
    /// such items out (each named with its error, the rest done) ends with it too.
    BadInput = 1,
    /// 2: a mistake on the command line (clap's or the flags' own checks).
    Usage = 2,
    /// 3: the work was done and the answer is no: no feasible plan (`search`,
    /// `check-trajectory`), no face kept (`detect`), IK that did not converge (`robot ik`).
    NoSolution = 3,
    /// 4: an annotation quality check failed (`check`).
    CheckFailed = 4,
    /// 5: an annotation that cannot be lifted (`lift`); nothing written.
    Refused = 5,
    /// 70 (sysexits' EX_SOFTWARE): mpao's own fault, `Error::Internal`.
    Internal = 70,
}

impl Exit {
    /// Every exit, in code order (docs/commands.md has a row for each).
    pub const ALL: [Exit; 7] =
        [Exit::Ok, Exit::BadInput, Exit::Usage, Exit::NoSolution, Exit::CheckFailed, Exit::Refused, Exit::Internal];

    /// The process exit code.
    pub fn code(self) -> i32 {
        self as i32
    }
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

    pub fn mismatch(msg: impl Into<String>) -> Self {
        Error::Mismatch(msg.into())
    }

    pub fn output(msg: impl Into<String>) -> Self {
        Error::Output(msg.into())
    }

    pub fn unsolved(msg: impl Into<String>) -> Self {
        Error::Unsolved(msg.into())
    }

    pub fn refused(msg: impl Into<String>) -> Self {
        Error::Refused(msg.into())
    }

    pub fn flag(msg: impl Into<String>) -> Self {
        Error::Flag(msg.into())
    }

    pub fn internal(msg: impl Into<String>) -> Self {
        Error::Internal(msg.into())
    }

    /// How a command that stops with this error ends.
    pub fn exit(&self) -> Exit {
        match self {
            Error::Flag(_) => Exit::Usage,
            Error::Unsolved(_) => Exit::NoSolution,
            Error::Refused(_) => Exit::Refused,
            Error::Internal(_) => Exit::Internal,
            Error::Io { .. }
            | Error::Invalid { .. }
            | Error::Geometry { .. }
            | Error::Mismatch(_)
            | Error::Output(_)
            | Error::TimedOut(_) => Exit::BadInput,
        }
    }

    /// The process exit code of this error (`exit`'s).
    pub fn exit_code(&self) -> i32 {
        self.exit().code()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_exit_code_has_one_meaning_and_a_row_in_the_book() {
        let codes: Vec<i32> = Exit::ALL.iter().map(|e| e.code()).collect();
        assert!(codes.windows(2).all(|w| w[0] < w[1]), "{codes:?}");
        let book = include_str!("../../../docs/commands.md");
        let rows: Vec<i32> = book
            .lines()
            .skip_while(|l| !l.starts_with("**Exit codes**"))
            .filter_map(|l| l.strip_prefix("| ")?.split(' ').next()?.parse().ok())
            .collect();
        assert_eq!(rows, codes, "docs/commands.md's exit code table");
        let cases = [
            (Error::flag("x"), Exit::Usage),
            (Error::mismatch("x"), Exit::BadInput),
            (Error::output("x"), Exit::BadInput),
            (Error::invalid("f", "w", "m"), Exit::BadInput),
            (Error::unsolved("x"), Exit::NoSolution),
            (Error::refused("x"), Exit::Refused),
            (Error::internal("x"), Exit::Internal),
        ];
        for (e, want) in cases {
            assert_eq!(e.exit(), want, "{e}");
        }
    }
}

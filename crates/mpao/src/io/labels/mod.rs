//! Label files: one object's 7040 candidate outcomes (format `mpao.labels` v1, docs/formats.md).
//!
//! Stored as Apache Parquet (`<object>.labels.parquet`, the default): one row per candidate with
//! typed columns (index, grid position, base, result, deviations, failure details), and the
//! object's header (id, scene, type, grid, arm configurations, counts, time) as JSON in the
//! file's key-value metadata under `mpao.labels`. pandas, polars and DuckDB read the rows
//! directly. One object can also be written as JSON (`--format json`), the same content as one
//! document.

use crate::depth::ObstacleSource;
use crate::error::{Error, Result};
use crate::io::{create_parent, write_atomic, write_json};
use crate::labels::LabelFile;
use crate::object::Family;
use std::path::{Path, PathBuf};

#[cfg(feature = "parquet")]
mod parquet;
/// Without the `parquet` feature a Parquet labels file is an error naming it.
#[cfg(not(feature = "parquet"))]
mod parquet {
    use super::LabelSummary;
    use crate::error::{Error, Result};
    use crate::labels::LabelFile;
    use std::path::Path;

    fn missing(path: &Path) -> Error {
        Error::invalid(path, "parquet", "this build of mpao has no Parquet (the `parquet` feature): use JSON labels")
    }
    pub(super) fn bytes(path: &Path, _: &LabelFile) -> Result<Vec<u8>> {
        Err(missing(path))
    }
    pub(super) fn read(path: &Path) -> Result<LabelFile> {
        Err(missing(path))
    }
    pub(super) fn read_summary(path: &Path) -> Result<LabelSummary> {
        Err(missing(path))
    }
}
#[cfg(feature = "parquet")]
pub use parquet::{HEADER_KEY, to_parquet, to_record_batch};

/// How label files are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum LabelFormat {
    #[default]
    Parquet,
    Json,
}

impl LabelFormat {
    pub fn extension(self) -> &'static str {
        match self {
            LabelFormat::Parquet => "labels.parquet",
            LabelFormat::Json => "labels.json",
        }
    }

    /// The format of a file by its name: JSON when it ends with `.json`, else Parquet.
    pub fn of(path: &Path) -> LabelFormat {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => LabelFormat::Json,
            _ => LabelFormat::Parquet,
        }
    }

    /// Whether the file's name marks it as a labels file (`*.labels.parquet`, `*.labels.json`).
    pub fn is_labels_file(path: &Path) -> bool {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        [LabelFormat::Parquet, LabelFormat::Json].iter().any(|f| name.ends_with(&format!(".{}", f.extension())))
    }
}

/// Writes a labels file atomically in the format its name says (`.json`: JSON; anything
/// else, normally `.labels.parquet`: Parquet).
pub fn write_labels(path: &Path, l: &LabelFile) -> Result<()> {
    match LabelFormat::of(path) {
        LabelFormat::Json => write_json(path, l),
        LabelFormat::Parquet => {
            create_parent(path)?;
            write_atomic(path, &parquet::bytes(path, l)?)
        }
    }
}

/// Reads a labels file (Parquet or JSON, by its name), checking format, version and columns.
pub fn read_labels(path: &Path) -> Result<LabelFile> {
    crate::guard::guarded(path, "parquet", || read_labels_unguarded(path))
}

fn read_labels_unguarded(path: &Path) -> Result<LabelFile> {
    if LabelFormat::of(path) == LabelFormat::Json {
        return super::format::read(path);
    }
    parquet::read(path)
}

/// What `stats` needs of one object: its type and each candidate's result name.
pub struct LabelSummary {
    pub family: Family,
    pub reasons: Vec<String>,
    /// Grasps per handle (`--grasps`): the reasons are Θ's once per grasp.
    pub grasps: usize,
}

/// Reads only the header and the `reason` column (Parquet) — what stats over a dataset need.
pub fn read_summary(path: &Path) -> Result<LabelSummary> {
    if LabelFormat::of(path) == LabelFormat::Json {
        let l = read_labels(path)?;
        let reasons = l.candidates.iter().map(|c| c.outcome.reason_name().to_string()).collect();
        return Ok(LabelSummary { family: l.family, reasons, grasps: l.grasps });
    }
    parquet::read_summary(path)
}

/// Every labels file (either format) below `dir`, sorted.
pub fn find_label_files(dir: &Path) -> Vec<PathBuf> {
    crate::io::files_below(dir).into_iter().filter(|p| LabelFormat::is_labels_file(p)).collect()
}

/// `DIR/<scene>/<object file stem>.labels.parquet` (or `.labels.json`): where `label --dataset`
/// writes an object's labels.
pub fn labels_path(dir: &Path, scene: &str, object_rel: &str, format: LabelFormat) -> PathBuf {
    let stem = Path::new(object_rel).file_stem().and_then(|s| s.to_str()).unwrap_or("object");
    dir.join(scene).join(format!("{stem}.{}", format.extension()))
}

/// The labels file of an object in a labels folder: Parquet, else JSON.
pub fn find_labels(dir: &Path, scene: &str, object_rel: &str) -> Option<PathBuf> {
    [LabelFormat::Parquet, LabelFormat::Json]
        .into_iter()
        .map(|f| labels_path(dir, scene, object_rel, f))
        .find(|p| p.is_file())
}

/// A labels file that reads completely counts as done (an interrupted write never does: files
/// are written atomically).
pub fn is_done(p: &Path) -> bool {
    p.is_file() && read_summary(p).is_ok()
}

/// Reads one object's labels and checks that they describe the candidates being decoded: the
/// object, the base grid, the arm configurations and the obstacles they were checked against.
pub fn read_matching_labels(
    path: &Path,
    object: &str,
    grid: &crate::candidates::GridSpec,
    arms: &[Vec<f64>],
    obstacles: &ObstacleSource,
) -> Result<LabelFile> {
    let l = read_labels(path)?;
    if l.object != object {
        return Err(Error::invalid(path, "object", format!("labels of '{}', not of '{object}'", l.object)));
    }
    if l.grid != *grid || l.arm_configs != arms {
        return Err(Error::invalid(
            path,
            "grid",
            "labels made with another base grid or other arm configurations than this decoding",
        ));
    }
    if l.obstacles != *obstacles {
        return Err(Error::invalid(
            path,
            "obstacles",
            format!("labels checked against '{}', this decoding against '{obstacles}'", l.obstacles),
        ));
    }
    Ok(l)
}

impl crate::io::format::Format for crate::labels::LabelFile {
    const NAME: &'static str = crate::labels::FORMAT;
    const VERSION: u32 = crate::labels::VERSION;
    const HEADER_IN_TYPE: bool = true;
}

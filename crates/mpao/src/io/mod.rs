//! File formats → core structs. Everything here reports bad input as `Error` naming the file.

pub mod annotation;
pub mod arm_configs;
pub mod dataset;
pub mod environment;
pub mod format;
pub mod labels;
pub mod limits;
pub mod mesh;
pub mod npy;
pub mod object;
pub mod partnet;
pub mod pickle;
#[cfg(feature = "plot")]
pub mod plot;
pub mod prior;
pub mod reports;
pub mod robot;
pub mod scale;
pub mod scene_mesh;
pub mod scorer;
pub mod trajectory;
pub mod urdf;

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// A temporary file beside `path` (same folder, so the final rename is atomic), removed when
/// dropped unless persisted to `path`. Created with the permissions of a plain new file.
pub fn temp_beside(path: &Path) -> Result<tempfile::NamedTempFile> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let prefix = format!(".{}.", path.file_name().map(|n| n.to_string_lossy()).unwrap_or_default());
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    {
        // tempfile's default is 0600; a result file is as readable as any other (umask applies).
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    b.tempfile_in(dir).map_err(|e| Error::io(dir, e))
}

/// Writes `bytes` to `path` atomically: into a temporary file beside it, renamed over `path`
/// when complete, so an interrupted write never leaves a partial file under the final name.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let mut tmp = temp_beside(path)?;
    tmp.write_all(bytes).and_then(|_| tmp.flush()).map_err(|e| Error::io(tmp.path(), e))?;
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}

/// Writes JSON (one line) atomically, creating the parent folder.
pub fn write_json(path: &Path, v: &impl serde::Serialize) -> Result<()> {
    create_parent(path)?;
    let text = serde_json::to_string(v).map_err(|e| Error::invalid(path, "json", e.to_string()))?;
    write_atomic(path, (text + "\n").as_bytes())
}

/// Creates the folder a file is about to be written into.
pub fn create_parent(path: &Path) -> Result<()> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => std::fs::create_dir_all(d).map_err(|e| Error::io(d, e)),
        None => Ok(()),
    }
}

/// Reads and parses a JSON file.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::invalid(path, "json", e.to_string()))
}

/// Every file below `dir` (any depth), sorted; folders that cannot be read are left out.
pub fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut dirs = vec![dir.to_path_buf()];
    while let Some(d) = dirs.pop() {
        for p in std::fs::read_dir(&d).into_iter().flatten().flatten().map(|e| e.path()) {
            if p.is_dir() { dirs.push(p) } else { out.push(p) }
        }
    }
    out.sort();
    out
}

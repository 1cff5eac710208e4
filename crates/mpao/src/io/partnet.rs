//! PartNet-Mobility object folders (SAPIEN's format) → what the URDF importer needs beside the
//! URDF: each link's semantic label (`semantics.txt`, else `mobility_v2.json`) and the object's
//! category (`meta.json`'s `model_cat`). A folder is `<id>/` with `mobility.urdf`; the
//! dataset's terms forbid redistributing its files, so tests use folders made in its layout.

use crate::environment::{SemanticPart, Semantics};
use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a PartNet-Mobility folder says besides its URDF.
#[derive(Debug, Clone, Default)]
pub struct PartNetInfo {
    pub semantics: Option<Semantics>,
    /// `meta.json`'s `model_cat` (`StorageFurniture`, `Refrigerator`, …).
    pub category: Option<String>,
    /// Files looked for and not found, or found and not used (said in `import.json`).
    pub notes: Vec<String>,
}

/// The URDF of `path`: `path` itself, or `path/mobility.urdf` for a folder.
pub fn urdf_of(path: &Path) -> Result<PathBuf> {
    if path.is_dir() {
        let u = path.join("mobility.urdf");
        if u.is_file() {
            return Ok(u);
        }
        return Err(Error::invalid(path, "folder", "has no mobility.urdf (a PartNet-Mobility object folder has one)"));
    }
    Ok(path.to_path_buf())
}

/// Whether the URDF at `urdf` sits in a PartNet-Mobility folder: it is named `mobility.urdf`,
/// or `semantics.txt` or `mobility_v2.json` lie beside it.
pub fn is_partnet(urdf: &Path) -> bool {
    let dir = urdf.parent().unwrap_or(Path::new("."));
    urdf.file_name().is_some_and(|n| n == "mobility.urdf")
        || dir.join("semantics.txt").is_file()
        || dir.join("mobility_v2.json").is_file()
}

/// Reads the semantic files beside `urdf`. A missing file is a note (the importer falls back to
/// names and geometry); a malformed one is an error naming it.
pub fn read_info(urdf: &Path) -> Result<PartNetInfo> {
    let dir = urdf.parent().unwrap_or(Path::new("."));
    let mut info = PartNetInfo::default();
    let sem = dir.join("semantics.txt");
    let v2 = dir.join("mobility_v2.json");
    if sem.is_file() {
        info.semantics = Some(read_semantics(&sem)?);
    } else if v2.is_file() {
        info.notes.push(format!("{}: not found; the parts' labels are read from mobility_v2.json", sem.display()));
        info.semantics = Some(read_mobility_v2(&v2)?);
    } else {
        info.notes.push(format!(
            "{} and {}: not found; parts are told apart by their names and geometry only",
            sem.display(),
            v2.display()
        ));
    }
    let meta = dir.join("meta.json");
    if meta.is_file() {
        info.category = read_meta(&meta)?;
        if info.category.is_none() {
            info.notes.push(format!("{}: no model_cat", meta.display()));
        }
    } else {
        info.notes.push(format!("{}: not found; the object's category is not known", meta.display()));
    }
    Ok(info)
}

/// `semantics.txt`: one line per link, `link_N <joint kind> <label>`.
pub fn read_semantics(path: &Path) -> Result<Semantics> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut links = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        let [link, joint, label] = words[..] else {
            return Err(Error::invalid(
                path,
                format!("line {}", i + 1),
                format!("expected 'link joint-kind label', got '{}'", truncate(line)),
            ));
        };
        let part = SemanticPart { joint: joint.to_string(), label: label.to_string() };
        if links.insert(link.to_string(), part).is_some() {
            return Err(Error::invalid(path, format!("line {}", i + 1), format!("link '{link}' is listed twice")));
        }
    }
    Ok(Semantics { source: "semantics.txt".into(), links })
}

#[derive(serde::Deserialize)]
struct MobilityEntry {
    id: i64,
    #[serde(default)]
    joint: String,
    #[serde(default)]
    name: String,
}

/// `mobility_v2.json`: a list, one entry per link (`link_<id>`) with its joint kind and name.
pub fn read_mobility_v2(path: &Path) -> Result<Semantics> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let entries: Vec<MobilityEntry> = serde_json::from_str(&text)
        .map_err(|e| Error::invalid(path, "json", format!("not a PartNet-Mobility link list: {e}")))?;
    let mut links = BTreeMap::new();
    for e in entries {
        let part = SemanticPart { joint: e.joint, label: e.name };
        if links.insert(format!("link_{}", e.id), part).is_some() {
            return Err(Error::invalid(path, format!("entry {}", e.id), "listed twice"));
        }
    }
    Ok(Semantics { source: "mobility_v2.json".into(), links })
}

#[derive(serde::Deserialize)]
struct Meta {
    #[serde(default)]
    model_cat: Option<String>,
}

/// `meta.json`'s `model_cat`.
pub fn read_meta(path: &Path) -> Result<Option<String>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let m: Meta =
        serde_json::from_str(&text).map_err(|e| Error::invalid(path, "json", format!("not a meta.json: {e}")))?;
    Ok(m.model_cat.filter(|c| !c.is_empty()))
}

fn truncate(s: &str) -> String {
    if s.chars().count() > 80 { format!("{}…", s.chars().take(80).collect::<String>()) } else { s.to_string() }
}

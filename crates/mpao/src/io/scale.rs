//! The paper's own annotation files: Scale task lists (`scale_annotations_*.json` of the MPAO
//! release). A JSON list of tasks, one per rendered image; per task `metadata.filename`
//! (`<scene>_<band>_<k>.png`) and `response.annotations`: polygons labelled "compartment faces"
//! (4 vertices, the front face of one part) and lines labelled "Handle" (2 vertices), in pixels
//! of the image (x right, y down). Other fields and labels are ignored.
//!
//! Parsing never stops at a bad task: each problem (missing fields, a polygon without 4
//! vertices, a line without 2, a point outside the image) is reported with the task's index and
//! the annotation's uuid, and the task's good annotations are kept.

use crate::error::{Error, Result};
use crate::lift::{Line, Quad};
use serde_json::Value;
use std::path::Path;

pub const FACE_LABEL: &str = "compartment faces";
pub const HANDLE_LABEL: &str = "Handle";

/// One image's annotations.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// Position in the file's list.
    pub index: usize,
    pub filename: String,
    /// Faces with their uuids (or `#k`, the annotation's position in the task, when there is none).
    pub faces: Vec<(String, Quad)>,
    pub handles: Vec<(String, Line)>,
}

/// A problem found while parsing (the task and, where known, the annotation).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub task: usize,
    pub filename: Option<String>,
    pub annotation: Option<String>,
    pub message: String,
}

/// What a Scale file holds: the tasks that could be read, the problems met, and how many tasks
/// the file lists (read or not).
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleFile {
    pub tasks: Vec<Task>,
    pub problems: Vec<Problem>,
    pub listed: usize,
}

impl ScaleFile {
    /// Tasks the file lists that could not be read at all (no file name or no annotations).
    pub fn unreadable(&self) -> usize {
        self.listed - self.tasks.len()
    }
}

/// Every task of a Scale file, and the problems met. Fails only when the file is not a JSON
/// list.
pub fn parse_scale(path: &Path, width: f64, height: f64) -> Result<ScaleFile> {
    let v: Value = super::read_json(path)?;
    let list = v.as_array().ok_or_else(|| Error::invalid(path, "tasks", "expected a JSON list of Scale tasks"))?;
    let mut tasks = Vec::new();
    let mut problems = Vec::new();
    for (i, t) in list.iter().enumerate() {
        let filename = t.pointer("/metadata/filename").and_then(Value::as_str).map(str::to_string);
        let mut problem = |ann: Option<String>, msg: String| {
            problems.push(Problem { task: i, filename: filename.clone(), annotation: ann, message: msg })
        };
        let Some(name) = filename.clone() else {
            problem(None, "no metadata.filename".into());
            continue;
        };
        let Some(anns) = t.pointer("/response/annotations").and_then(Value::as_array) else {
            problem(None, "no response.annotations list".into());
            continue;
        };
        let mut task = Task { index: i, filename: name, faces: Vec::new(), handles: Vec::new() };
        for (k, a) in anns.iter().enumerate() {
            let label = a.get("label").and_then(Value::as_str).unwrap_or("");
            let kind = a.get("type").and_then(Value::as_str).unwrap_or("");
            let uuid = a.get("uuid").and_then(Value::as_str).map(str::to_string).unwrap_or_else(|| format!("#{k}"));
            let want = match (label, kind) {
                (FACE_LABEL, "polygon") => 4,
                (HANDLE_LABEL, "line") => 2,
                (FACE_LABEL | HANDLE_LABEL, other) => {
                    problem(Some(uuid), format!("'{label}' of type '{other}'"));
                    continue;
                }
                _ => continue,
            };
            let pts: Option<Vec<[f64; 2]>> = a.get("vertices").and_then(Value::as_array).map(|vs| {
                vs.iter().filter_map(|p| Some([p.get("x")?.as_f64()?, p.get("y")?.as_f64()?])).collect::<Vec<_>>()
            });
            let n_given = a.get("vertices").and_then(Value::as_array).map(|v| v.len());
            let Some(pts) = pts else {
                problem(Some(uuid), format!("'{label}' without vertices"));
                continue;
            };
            if Some(pts.len()) != n_given {
                problem(Some(uuid), format!("'{label}' has vertices without numeric x and y"));
                continue;
            }
            if pts.len() != want {
                problem(Some(uuid), format!("'{label}' with {} vertices (expected {want})", pts.len()));
                continue;
            }
            if let Some(p) = pts.iter().find(|p| {
                !(p[0].is_finite() && p[1].is_finite()) || p[0] < 0.0 || p[1] < 0.0 || p[0] > width || p[1] > height
            }) {
                problem(
                    Some(uuid),
                    format!("'{label}' point ({}, {}) outside the {width} × {height} image", p[0], p[1]),
                );
                continue;
            }
            if want == 4 {
                task.faces.push((uuid, [pts[0], pts[1], pts[2], pts[3]]));
            } else {
                task.handles.push((uuid, [pts[0], pts[1]]));
            }
        }
        tasks.push(task);
    }
    Ok(ScaleFile { tasks, problems, listed: list.len() })
}

/// The scene of an image name `<scene>_<band>_<k>.png` (band top, cent or bot); the stem when
/// the name has another form.
pub fn scene_of(filename: &str) -> String {
    let stem = Path::new(filename).file_stem().and_then(|s| s.to_str()).unwrap_or(filename);
    let parts: Vec<&str> = stem.rsplitn(3, '_').collect();
    match parts.as_slice() {
        [k, band, scene] if ["top", "cent", "bot"].contains(band) && k.parse::<u32>().is_ok() => scene.to_string(),
        _ => stem.to_string(),
    }
}

fn inside(poly: &Quad, p: [f64; 2]) -> bool {
    crate::lift::point_in_quad(&crate::lift::order_quad(poly), p)
}

fn area(q: &Quad) -> f64 {
    crate::lift::quad_area(&crate::lift::order_quad(q))
}

/// Handle k → the face it belongs to: the face whose polygon contains both ends, else one
/// end; among several, the smallest (nested fronts); None when no face contains an end.
pub fn match_handles(faces: &[Quad], handles: &[Line]) -> Vec<Option<usize>> {
    handles
        .iter()
        .map(|h| {
            let pick = |need: usize| {
                faces
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| h.iter().filter(|p| inside(f, **p)).count() >= need)
                    .min_by(|a, b| area(a.1).total_cmp(&area(b.1)))
                    .map(|(i, _)| i)
            };
            pick(2).or_else(|| pick(1))
        })
        .collect()
}

//! The articulated-object JSON format (documented in docs/formats.md), and its validation into
//! `ArticulatedObject`. Version 1: the annotation (face, handle, axis, range, thickness).
//! Version 2 adds the part's own geometry (`part`: body and handle meshes, OBJ files beside the
//! object file), which imported environments have; version-1 files still read, and files
//! without a part are written as version 1. Unusable input is an error naming the file and
//! field; suspicious-but-usable input is left to the quality checks (`quality`).

use crate::error::{Error, Result};
use crate::geometry::TriMesh;
use crate::object::{ArticulatedObject, ArticulationType, Axis, Category, Handle, HandleKind, PartGeometry};
use nalgebra::{Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub const FORMAT: &str = "mpao.object";
/// The version written for an object without its own geometry (the annotation alone).
pub const VERSION: u32 = 1;
/// The version with the part's own geometry (`part`).
pub const VERSION_PART: u32 = 2;

impl crate::io::format::Format for ObjectFile {
    const NAME: &'static str = FORMAT;
    const VERSION: u32 = VERSION_PART;
    const HEADER_IN_TYPE: bool = true;

    // Version 1 is version 2 without `part`; the type reads both.
    fn reads() -> Vec<u32> {
        vec![VERSION, VERSION_PART]
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ObjectFile {
    pub format: String,
    pub version: u32,
    pub id: String,
    pub scene: String,
    pub category: Category,
    pub articulation: ArticulationType,
    /// Corners bottom-left, bottom-right, top-right, top-left seen from the front (m).
    pub face: [[f64; 3]; 4],
    pub handle: HandleFile,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<AxisFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    /// Version 2: the part's own geometry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<PartFile>,
}

/// The part's own meshes (closed, world coordinates, metres), paths relative to the object
/// file: its body (what the arm must clear, moved by the articulation) and its handle.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct PartFile {
    pub body: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub handle: Option<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HandleFile {
    pub point: [f64; 3],
    pub kind: HandleKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// The part has no handle: the point was made by a rule (the middle of the face's free
    /// edge, slightly inside), and the gripper pinches the part's edge there.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub synthesized: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AxisFile {
    pub origin: [f64; 3],
    pub direction: [f64; 3],
}

pub fn load_object(path: &Path) -> Result<ArticulatedObject> {
    let raw: ObjectFile = crate::io::format::read(path)?;
    let mut obj = validate(&raw, path)?;
    if let Some(p) = &raw.part {
        obj.part = Some(std::sync::Arc::new(load_part(path, p)?));
    }
    Ok(obj)
}

/// Parses an object file's text; a version-2 file's part meshes are not read (`load_object`
/// reads them).
pub fn parse_object(text: &str, path: &Path) -> Result<ArticulatedObject> {
    validate(&crate::io::format::parse(text, path)?, path)
}

/// The part's meshes named by an object file (relative to its folder).
fn load_part(path: &Path, p: &PartFile) -> Result<PartGeometry> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let read = |rel: &str, what: &str| -> Result<TriMesh> {
        crate::io::mesh::load_mesh(&dir.join(rel))
            .map(|(m, _)| m)
            .map_err(|e| Error::invalid(path, format!("part.{what}"), e.to_string()))
    };
    let body = read(&p.body, "body")?;
    let handle = match &p.handle {
        Some(h) => read(h, "handle")?,
        None => TriMesh::default(),
    };
    Ok(PartGeometry { body, handle })
}

fn finite3(path: &Path, field: &str, v: [f64; 3]) -> Result<Vector3<f64>> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::from(v))
    } else {
        Err(Error::invalid(path, field, format!("non-finite value {v:?}")))
    }
}

fn unit(path: &Path, field: &str, v: [f64; 3]) -> Result<Unit<Vector3<f64>>> {
    let v = finite3(path, field, v)?;
    if v.norm() < 1e-9 {
        return Err(Error::invalid(path, field, "zero-length direction"));
    }
    Ok(Unit::new_normalize(v))
}

pub fn validate(raw: &ObjectFile, path: &Path) -> Result<ArticulatedObject> {
    crate::io::format::check_header::<ObjectFile>(path, &raw.format, raw.version)?;
    if raw.part.is_some() && raw.version < VERSION_PART {
        return Err(Error::invalid(path, "part", format!("the part's geometry needs version {VERSION_PART}")));
    }
    if raw.id.trim().is_empty() {
        return Err(Error::invalid(path, "id", "must not be empty"));
    }
    let mut face = [Point3::origin(); 4];
    for (i, c) in raw.face.iter().enumerate() {
        face[i] = Point3::from(finite3(path, &format!("face[{i}]"), *c)?);
    }
    let u = face[1] - face[0];
    let v = face[3] - face[0];
    let area = u.cross(&v).norm();
    // Written so that a NaN area fails too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let bad = !(area > 1e-6) || u.norm() < 1e-3 || v.norm() < 1e-3;
    if bad {
        return Err(Error::invalid(
            path,
            "face",
            format!("degenerate rectangle (area {area:.2e} m², edges {:.4} m and {:.4} m)", u.norm(), v.norm()),
        ));
    }
    let point = Point3::from(finite3(path, "handle.point", raw.handle.point)?);
    let direction = match (raw.handle.kind, raw.handle.direction) {
        (HandleKind::Bar, Some(d)) => Some(unit(path, "handle.direction", d)?),
        (HandleKind::Bar, None) => {
            return Err(Error::invalid(path, "handle.direction", "a bar handle needs its direction"));
        }
        (HandleKind::Knob, _) => None,
    };
    let length = raw.handle.length.unwrap_or(if direction.is_some() { 0.15 } else { 0.03 });
    if !(length.is_finite() && length >= 0.0) {
        return Err(Error::invalid(path, "handle.length", format!("must be a non-negative length, got {length}")));
    }
    let axis = match &raw.axis {
        Some(a) => Some(Axis {
            origin: Point3::from(finite3(path, "axis.origin", a.origin)?),
            direction: unit(path, "axis.direction", a.direction)?,
        }),
        None if raw.articulation == ArticulationType::UpHinge => {
            return Err(Error::invalid(path, "axis", "an up_hinge (toilet lid) needs an annotated axis"));
        }
        None => None,
    };
    if raw.articulation == ArticulationType::Prismatic && axis.is_some() {
        return Err(Error::invalid(
            path,
            "axis",
            "a prismatic part has no hinge axis (it opens along the face normal)",
        ));
    }
    let range = raw.range.unwrap_or(raw.articulation.default_range());
    let max = if raw.articulation.is_hinge() { std::f64::consts::PI } else { 3.0 };
    if !(range.is_finite() && range > 0.0 && range <= max) {
        let unit = if raw.articulation.is_hinge() { "rad" } else { "m" };
        return Err(Error::invalid(path, "range", format!("must be in (0, {max:.3}] {unit}, got {range}")));
    }
    let thickness = raw.thickness.unwrap_or(raw.articulation.default_thickness());
    if !(thickness.is_finite() && thickness > 0.0 && thickness < 3.0) {
        return Err(Error::invalid(path, "thickness", format!("must be a positive length in metres, got {thickness}")));
    }
    let obj = ArticulatedObject {
        id: raw.id.clone(),
        scene: raw.scene.clone(),
        category: raw.category,
        articulation: raw.articulation,
        face,
        handle: Handle { point, kind: raw.handle.kind, direction, length, synthesized: raw.handle.synthesized },
        axis,
        range,
        thickness,
        part: None,
    };
    // A hinge whose handle sits on its own axis cannot be opened by pulling the handle.
    if let Some(a) = obj.axis.or_else(|| obj.edge_axis()) {
        let r =
            (obj.handle.point - a.origin) - a.direction.into_inner() * a.direction.dot(&(obj.handle.point - a.origin));
        if r.norm() < 0.01 {
            return Err(Error::invalid(
                path,
                "handle.point",
                "lies on the hinge axis (the part cannot be pulled open)",
            ));
        }
    }
    Ok(obj)
}

/// The file form of an object (what the generator writes).
pub fn to_file(obj: &ArticulatedObject) -> ObjectFile {
    let p = |p: &Point3<f64>| [p.x, p.y, p.z];
    ObjectFile {
        format: FORMAT.to_string(),
        version: VERSION,
        id: obj.id.clone(),
        scene: obj.scene.clone(),
        category: obj.category,
        articulation: obj.articulation,
        face: obj.face.map(|c| p(&c)),
        handle: HandleFile {
            point: p(&obj.handle.point),
            kind: obj.handle.kind,
            direction: obj.handle.direction.map(|d| [d.x, d.y, d.z]),
            length: Some(obj.handle.length),
            synthesized: obj.handle.synthesized,
        },
        axis: obj
            .axis
            .map(|a| AxisFile { origin: p(&a.origin), direction: [a.direction.x, a.direction.y, a.direction.z] }),
        range: Some(obj.range),
        thickness: Some(obj.thickness),
        part: None,
    }
}

/// The file form of an object whose part meshes are written beside it as `body` (and
/// `handle`): version 2.
pub fn to_file_with_part(obj: &ArticulatedObject, body: &str, handle: Option<&str>) -> ObjectFile {
    ObjectFile {
        version: VERSION_PART,
        part: Some(PartFile { body: body.to_string(), handle: handle.map(str::to_string) }),
        ..to_file(obj)
    }
}

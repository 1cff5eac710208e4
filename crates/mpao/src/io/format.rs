//! The `mpao.*` file formats as types: each is one serde type with its name and version
//! (`Format`), written and read through `write`/`read` here so every writer and reader of a
//! format (the command line, the Python module, the tests) goes through the same type.
//!
//! A document is the type's JSON object with `"format"` and `"version"` added; `read` checks
//! both, turns an older version the type still reads into the current one (`Format::upgrade`),
//! and names the file and the field in every error. With the `schema` feature each format has a
//! JSON Schema (`schemas`), which `docs/schemas/` holds and a test keeps equal to the types and
//! to docs/formats.md.

use crate::error::{Error, Result};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};
use std::path::Path;

/// One `mpao.*` file format.
pub trait Format: Serialize + DeserializeOwned {
    /// Its `format` field, e.g. `"mpao.plan"`.
    const NAME: &'static str;
    /// The version this mpao writes.
    const VERSION: u32;
    /// Whether the type has `format` and `version` fields of its own (the formats typed before
    /// this module); otherwise they are added on writing and taken off on reading.
    const HEADER_IN_TYPE: bool = false;

    /// The versions this mpao reads (the current one, and any `upgrade` turns into it).
    fn reads() -> Vec<u32> {
        vec![Self::VERSION]
    }

    /// Turns a document of an older `version` into the current version's fields; formats that
    /// read no older version keep the default, which refuses it.
    fn upgrade(version: u32, doc: Value) -> std::result::Result<Value, String> {
        let _ = doc;
        Err(format!("version {version} is not supported (this mpao reads {})", Self::VERSION))
    }
}

/// A document of `x`: its fields with `format` and `version`.
pub fn to_value<T: Format>(x: &T) -> Result<Value> {
    let v = serde_json::to_value(x).map_err(|e| Error::mismatch(format!("{}: {e}", T::NAME)))?;
    let Value::Object(fields) = v else {
        return Err(Error::mismatch(format!("{}: not a JSON object", T::NAME)));
    };
    let mut m = Map::new();
    m.insert("format".into(), T::NAME.into());
    m.insert("version".into(), T::VERSION.into());
    m.extend(fields);
    Ok(Value::Object(m))
}

/// Writes `x` to `path` as one line of JSON, atomically (`write_json`).
pub fn write<T: Format>(path: &Path, x: &T) -> Result<()> {
    super::write_json(path, &to_value(x)?)
}

/// Writes `x` to `path` indented, for files people read and edit (an environment, an import
/// report), atomically.
pub fn write_pretty<T: Format>(path: &Path, x: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(&to_value(x)?).map_err(|e| Error::invalid(path, "json", e.to_string()))?;
    super::create_parent(path)?;
    super::write_atomic(path, (text + "\n").as_bytes())
}

/// Reads a `T` document from `path`.
pub fn read<T: Format>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let v = serde_json::from_str(&text)
        .map_err(|e| Error::invalid(path, "json", format!("not an {} file: {e}", T::NAME)))?;
    from_value(v, path)
}

/// A `T` from a parsed document; `path` names it in errors.
pub fn from_value<T: Format>(v: Value, path: &Path) -> Result<T> {
    let Value::Object(mut m) = v else {
        return Err(Error::invalid(path, "json", format!("expected an {} object", T::NAME)));
    };
    let format = m.get("format").and_then(Value::as_str).unwrap_or_default().to_string();
    if format != T::NAME {
        let got = if format.is_empty() { "none".to_string() } else { format!("\"{format}\"") };
        return Err(Error::invalid(path, "format", format!("expected \"{}\", got {got}", T::NAME)));
    }
    let version = m
        .get("version")
        .and_then(Value::as_u64)
        .and_then(|v| u32::try_from(v).ok())
        .ok_or_else(|| Error::invalid(path, "version", "missing: a whole number"))?;
    if !T::HEADER_IN_TYPE {
        m.remove("format");
        m.remove("version");
    }
    let mut doc = Value::Object(m);
    if version != T::VERSION {
        doc = T::upgrade(version, doc).map_err(|msg| Error::invalid(path, "version", msg))?;
        if T::HEADER_IN_TYPE
            && let Value::Object(m) = &mut doc
        {
            m.insert("version".into(), T::VERSION.into());
        }
    }
    serde_json::from_value(doc).map_err(|e| Error::invalid(path, T::NAME, e.to_string()))
}

#[cfg(feature = "schema")]
pub use schema::{FormatSchema, schema_of, schemas};

#[cfg(feature = "schema")]
mod schema {
    use super::Format;
    use serde_json::{Value, json};

    /// One format's JSON Schema.
    #[derive(Debug, Clone)]
    pub struct FormatSchema {
        pub name: &'static str,
        pub version: u32,
        pub schema: Value,
    }

    /// `T`'s JSON Schema (draft 2020-12), `format` and `version` required with their values.
    pub fn schema_of<T: Format + schemars::JsonSchema>() -> FormatSchema {
        let mut s = serde_json::to_value(schemars::schema_for!(T)).unwrap_or_default();
        if let Some(m) = s.as_object_mut() {
            m.insert("title".into(), format!("{} v{}", T::NAME, T::VERSION).into());
            let props = m.entry("properties").or_insert_with(|| json!({}));
            if let Some(p) = props.as_object_mut() {
                p.insert("format".into(), json!({"const": T::NAME}));
                let versions = T::reads();
                let v = if versions.len() == 1 { json!({"const": versions[0]}) } else { json!({"enum": versions}) };
                p.insert("version".into(), v);
            }
            let req = m.entry("required").or_insert_with(|| json!([]));
            if let Some(r) = req.as_array_mut() {
                for k in ["version", "format"] {
                    if !r.iter().any(|x| x == k) {
                        r.insert(0, k.into());
                    }
                }
            }
        }
        FormatSchema { name: T::NAME, version: T::VERSION, schema: s }
    }

    /// Every typed format's schema, sorted by name.
    pub fn schemas() -> Vec<FormatSchema> {
        use crate::io::trajectory::{PlanFile, TrajectoryCheckFile, TrajectoryFile};
        let mut all = vec![
            schema_of::<crate::io::object::ObjectFile>(),
            schema_of::<crate::io::annotation::AnnotationFile>(),
            schema_of::<crate::io::annotation::ViewsFile>(),
            schema_of::<crate::io::dataset::Manifest>(),
            schema_of::<crate::labels::LabelFile>(),
            schema_of::<crate::candidates::ArmConfigs>(),
            schema_of::<crate::search::prior::Prior>(),
            schema_of::<crate::io::annotation::CamerasFile>(),
            schema_of::<crate::io::scorer::ScoresFile>(),
            schema_of::<crate::io::environment::EnvironmentFile>(),
            schema_of::<crate::io::reports::LabelsIndex>(),
            schema_of::<crate::io::reports::FailuresIndex>(),
            schema_of::<crate::io::reports::EvalFile>(),
            schema_of::<crate::io::reports::EvalCurves>(),
            schema_of::<crate::io::reports::CompareFile>(),
            schema_of::<crate::io::reports::RrtFile>(),
            schema_of::<crate::io::reports::ImportReport>(),
            schema_of::<crate::io::reports::ImportBatch>(),
            schema_of::<crate::io::reports::TrainingData>(),
            schema_of::<crate::io::reports::ScaleImportSummary>(),
            schema_of::<PlanFile>(),
            schema_of::<TrajectoryFile>(),
            schema_of::<TrajectoryCheckFile>(),
        ];
        #[cfg(feature = "onnx")]
        all.extend([schema_of::<crate::io::reports::DetectionData>(), schema_of::<crate::io::reports::LiftEvalFile>()]);
        all.sort_by_key(|s| s.name);
        all
    }
}

//! The `mpao.*` file formats as types: each is one serde type with its name and version
//! (`Format`), written and read through `write`/`read` here so every writer and reader of a
//! format (the command line, the Python module, the tests) goes through the same type.
//!
//! A document is the type's JSON object with `"format"` and `"version"` added; `read` checks
//! both, turns an older version the type still reads into the current one (`Format::upgrade`),
//! and names the file and the field in every error. With the `schema` feature each format has a
//! JSON Schema (`schemas`), which `docs/schemas/` holds and a test keeps equal to the types and
//! to docs/formats.md.
//!
//! ```
//! use mpao::io::format::{self, Format};
//! use mpao::io::reports::{Curve, EvalCurves};
//!
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("curves.json");
//! let series = vec![Curve { family: "all".into(), scorer: "prior".into(), solved_fraction: vec![0.5, 1.0] }];
//! format::write(&path, &EvalCurves { k: "1..=k_max".into(), k_max: 2, series })?;
//! let text = std::fs::read_to_string(&path).unwrap();
//! assert!(text.contains(r#""format":"mpao.eval_curves""#) && text.contains(r#""version":1"#));
//! let back: EvalCurves = format::read(&path)?;
//! assert_eq!((back.k_max, back.series[0].solved_fraction[1]), (2, 1.0));
//! // Another format's file is refused, naming it.
//! let err = format::read::<mpao::io::reports::EvalFile>(&path).unwrap_err().to_string();
//! assert!(err.contains("curves.json") && err.contains("expected \"mpao.eval\""), "{err}");
//! # Ok::<(), mpao::Error>(())
//! ```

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
    /// this module): it then reads every version in `reads` itself. Otherwise they are added
    /// on writing and taken off on reading, and an older version goes through `upgrade`.
    const HEADER_IN_TYPE: bool = false;

    /// The versions this mpao reads.
    fn reads() -> Vec<u32> {
        vec![Self::VERSION]
    }

    /// Turns the fields of an older `version` (one of `reads`) into the current version's.
    fn upgrade(version: u32, doc: Value) -> std::result::Result<Value, String> {
        let _ = doc;
        Err(format!("no upgrade from version {version}"))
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
    parse(&text, path)
}

/// A `T` from a document's text; `path` names it in errors.
pub fn parse<T: Format>(text: &str, path: &Path) -> Result<T> {
    let v = serde_json::from_str(text).map_err(|e| {
        use serde_json::error::Category;
        // Say what the file should have been when it is not JSON at all (a mesh, a Parquet file).
        let what = match e.classify() {
            Category::Syntax | Category::Eof => format!("not an {} file (not JSON): {e}", T::NAME),
            _ => format!("not an {} file: {e}", T::NAME),
        };
        Error::invalid(path, "json", what)
    })?;
    from_value(v, path)
}

/// Checks a document's `format` and `version` against what `T` reads (for headers kept outside
/// JSON, e.g. a Parquet file's metadata, and for types that carry their own header fields).
pub fn check_header<T: Format>(path: &Path, format: &str, version: u32) -> Result<()> {
    check_name::<T>(path, format)?;
    check_version::<T>(path, version)
}

fn check_name<T: Format>(path: &Path, format: &str) -> Result<()> {
    if format == T::NAME {
        return Ok(());
    }
    let got = if format.is_empty() { "none".to_string() } else { format!("\"{format}\"") };
    Err(Error::invalid(path, "format", format!("expected \"{}\", got {got}", T::NAME)))
}

fn check_version<T: Format>(path: &Path, version: u32) -> Result<()> {
    let reads = T::reads();
    if reads.contains(&version) {
        return Ok(());
    }
    let list: Vec<String> = reads.iter().map(u32::to_string).collect();
    Err(Error::invalid(
        path,
        "version",
        format!("version {version} is not supported (this mpao reads {})", list.join(" and ")),
    ))
}

/// A `T` from a parsed document; `path` names it in errors.
pub fn from_value<T: Format>(v: Value, path: &Path) -> Result<T> {
    let Value::Object(mut m) = v else {
        return Err(Error::invalid(path, "json", format!("expected an {} object", T::NAME)));
    };
    check_name::<T>(path, m.get("format").and_then(Value::as_str).unwrap_or_default())?;
    let version = m
        .get("version")
        .and_then(Value::as_u64)
        .and_then(|v| u32::try_from(v).ok())
        .ok_or_else(|| Error::invalid(path, "version", "missing: a whole number"))?;
    check_version::<T>(path, version)?;
    if !T::HEADER_IN_TYPE {
        m.remove("format");
        m.remove("version");
    }
    let mut doc = Value::Object(m);
    if version != T::VERSION && !T::HEADER_IN_TYPE {
        doc = T::upgrade(version, doc).map_err(|msg| Error::invalid(path, "version", msg))?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    /// Version 2 of a made-up format; version 1 had no `b`.
    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Two {
        a: u32,
        b: String,
    }

    impl Format for Two {
        const NAME: &'static str = "mpao.test";
        const VERSION: u32 = 2;

        fn reads() -> Vec<u32> {
            vec![1, 2]
        }

        fn upgrade(version: u32, mut doc: Value) -> std::result::Result<Value, String> {
            match (version, doc.as_object_mut()) {
                (1, Some(m)) => {
                    m.insert("b".into(), "from v1".into());
                    Ok(doc)
                }
                _ => Err(format!("no upgrade from version {version}")),
            }
        }
    }

    #[test]
    fn documents_carry_their_header_and_older_versions_upgrade() {
        let p = Path::new("x.json");
        let v = to_value(&Two { a: 3, b: "b".into() }).unwrap();
        assert_eq!(v, serde_json::json!({"format": "mpao.test", "version": 2, "a": 3, "b": "b"}));
        assert_eq!(from_value::<Two>(v, p).unwrap(), Two { a: 3, b: "b".into() });
        let old = serde_json::json!({"format": "mpao.test", "version": 1, "a": 4});
        assert_eq!(from_value::<Two>(old, p).unwrap(), Two { a: 4, b: "from v1".into() });
        let e = from_value::<Two>(serde_json::json!({"format": "mpao.test", "version": 3, "a": 4}), p).unwrap_err();
        assert!(e.to_string().contains("version 3 is not supported (this mpao reads 1 and 2)"), "{e}");
    }

    #[test]
    fn a_format_with_its_own_header_keeps_the_version_read() {
        let text = include_str!("../../../../assets/dataset/kitchen_000/objects/kitchen_000_02_drawer.json");
        let v: Value = serde_json::from_str(text).unwrap();
        assert_eq!(v["version"], 1);
        let o: crate::io::object::ObjectFile = from_value(v.clone(), Path::new("o.json")).unwrap();
        assert_eq!((o.version, o.part.is_none()), (1, true));
        assert_eq!(to_value(&o).unwrap(), v);
    }
}

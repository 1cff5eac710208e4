//! Labels as Apache Parquet (the `parquet` feature): one row per candidate with typed columns,
//! the header as JSON in the key-value metadata.

use super::LabelSummary;
use crate::depth::ObstacleSource;
use crate::error::{Error, Result};
use crate::feasibility::{Failure, FailureReason, Outcome, SUCCESS};
use crate::labels::{CandidateLabel, LabelFile};
use crate::object::{ArticulationType, Category, Family};
use arrow_array::builder::{BooleanBuilder, Float64Builder, StringBuilder, UInt16Builder, UInt32Builder};
use arrow_array::{Array, ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt16Array, UInt32Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::{ProjectionMask, arrow_reader::ArrowReaderMetadata};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::path::Path;
use std::sync::Arc;

/// Key of the header in the Parquet key-value metadata.
pub const HEADER_KEY: &str = "mpao.labels";

/// Everything of a `LabelFile` but the rows: what the Parquet metadata holds.
#[derive(serde::Serialize, serde::Deserialize)]
struct Header {
    format: String,
    version: u32,
    object: String,
    scene: String,
    category: Category,
    articulation: ArticulationType,
    family: Family,
    grid: crate::candidates::GridSpec,
    arm_configs: Vec<Vec<f64>>,
    successes: usize,
    counts: std::collections::BTreeMap<String, usize>,
    seconds: f64,
    #[serde(default, skip_serializing_if = "ObstacleSource::is_full")]
    obstacles: ObstacleSource,
    #[serde(default = "crate::labels::one", skip_serializing_if = "crate::labels::is_one")]
    grasps: usize,
}

/// The column of each row's grasp, in files of more than one grasp per handle (last, so that a
/// file of the paper's one grasp is as before).
const GRASP_COLUMN: &str = "grasp";

/// The row columns, in order; `fail_*` columns are null where the failure has no such field.
fn schema() -> Schema {
    let f = |n: &str, t: DataType, null: bool| Field::new(n, t, null);
    Schema::new(vec![
        f("index", DataType::UInt32, false),
        f("height", DataType::UInt16, false),
        f("arm", DataType::UInt16, false),
        f("row", DataType::UInt16, false),
        f("col", DataType::UInt16, false),
        f("base_x", DataType::Float64, false),
        f("base_y", DataType::Float64, false),
        f("base_yaw", DataType::Float64, false),
        f("success", DataType::Boolean, false),
        f("reason", DataType::Utf8, false),
        f("max_translation", DataType::Float64, false),
        f("max_rotation", DataType::Float64, false),
        f("joint_path_length", DataType::Float64, false),
        f("states", DataType::UInt32, false),
        f("progress", DataType::Float64, false),
        f("fail_waypoint", DataType::UInt32, true),
        f("fail_step", DataType::UInt32, true),
        f("fail_translation", DataType::Float64, true),
        f("fail_rotation", DataType::Float64, true),
        f("fail_position_error", DataType::Float64, true),
        f("fail_rotation_error", DataType::Float64, true),
        f("fail_link", DataType::Utf8, true),
        f("fail_other_link", DataType::Utf8, true),
        f("fail_point_x", DataType::Float64, true),
        f("fail_point_y", DataType::Float64, true),
        f("fail_point_z", DataType::Float64, true),
        f("fail_whole_translation", DataType::Float64, true),
        f("fail_whole_rotation", DataType::Float64, true),
        f("fail_whole_collision_free", DataType::Boolean, true),
    ])
}

/// Columns files written before they existed lack (a deviation's whole-path measurement):
/// read as null.
const OPTIONAL_COLUMNS: [&str; 3] = ["fail_whole_translation", "fail_whole_rotation", "fail_whole_collision_free"];

/// The failure's detail fields, as the `fail_*` columns hold them.
#[derive(Default)]
struct Details<'a> {
    waypoint: Option<usize>,
    step: Option<usize>,
    translation: Option<f64>,
    rotation: Option<f64>,
    position_error: Option<f64>,
    rotation_error: Option<f64>,
    link: Option<&'a str>,
    other: Option<&'a str>,
    point: Option<[f64; 3]>,
    whole: Option<crate::feasibility::WholePath>,
}

fn details(f: &Failure) -> Details<'_> {
    let d = Details::default();
    match f {
        Failure::BaseInCollision { link, point } => Details { link: Some(link), point: Some(*point), ..d },
        Failure::IkFailed { waypoint, position_error, rotation_error } => Details {
            waypoint: Some(*waypoint),
            position_error: Some(*position_error),
            rotation_error: Some(*rotation_error),
            ..d
        },
        Failure::GoalError { translation, rotation } => {
            Details { translation: Some(*translation), rotation: Some(*rotation), ..d }
        }
        Failure::Deviation { step, translation, rotation, whole } => Details {
            step: Some(*step),
            translation: Some(*translation),
            rotation: Some(*rotation),
            whole: *whole,
            ..d
        },
        Failure::SelfCollision { step, link_a, link_b } => {
            Details { step: Some(*step), link: Some(link_a), other: Some(link_b), ..d }
        }
        Failure::SceneCollision { step, link, point } | Failure::PartCollision { step, link, point } => {
            Details { step: Some(*step), link: Some(link), point: Some(*point), ..d }
        }
    }
}

fn header_of(l: &LabelFile) -> Header {
    Header {
        format: l.format.clone(),
        version: l.version,
        object: l.object.clone(),
        scene: l.scene.clone(),
        category: l.category,
        articulation: l.articulation,
        family: l.family,
        grid: l.grid.clone(),
        arm_configs: l.arm_configs.clone(),
        successes: l.successes,
        counts: l.counts.clone(),
        seconds: l.seconds,
        obstacles: l.obstacles.clone(),
        grasps: l.grasps,
    }
}

/// The rows of a labels file as one Arrow record batch.
pub fn to_record_batch(l: &LabelFile) -> RecordBatch {
    let n = l.candidates.len();
    let (mut index, mut states, mut waypoint, mut step) =
        (UInt32Builder::with_capacity(n), UInt32Builder::with_capacity(n), UInt32Builder::new(), UInt32Builder::new());
    let mut grid: [UInt16Builder; 4] = std::array::from_fn(|_| UInt16Builder::with_capacity(n));
    let mut success = BooleanBuilder::with_capacity(n);
    let (mut whole_t, mut whole_r, mut whole_free) =
        (Float64Builder::new(), Float64Builder::new(), BooleanBuilder::new());
    let (mut reason, mut link, mut other) = (StringBuilder::new(), StringBuilder::new(), StringBuilder::new());
    // base_x, base_y, base_yaw, max_translation, max_rotation, joint_path_length, progress,
    // then the nullable translation, rotation, position_error, rotation_error, point x, y, z.
    let mut f: [Float64Builder; 14] = std::array::from_fn(|_| Float64Builder::with_capacity(n));
    for c in &l.candidates {
        let o = &c.outcome;
        index.append_value(c.index.index as u32);
        for (b, v) in grid.iter_mut().zip([c.index.height, c.index.arm, c.index.row, c.index.col]) {
            b.append_value(v as u16);
        }
        for (b, v) in f.iter_mut().zip([
            c.base[0],
            c.base[1],
            c.base[2],
            o.max_translation,
            o.max_rotation,
            o.joint_path_length,
            o.progress,
        ]) {
            b.append_value(v);
        }
        success.append_value(o.success);
        reason.append_value(o.reason_name());
        states.append_value(o.states as u32);
        let d = o.failure.as_ref().map(details).unwrap_or_default();
        waypoint.append_option(d.waypoint.map(|v| v as u32));
        step.append_option(d.step.map(|v| v as u32));
        let p = d.point.map(|p| p.map(Some)).unwrap_or([None; 3]);
        for (b, v) in
            f[7..].iter_mut().zip([d.translation, d.rotation, d.position_error, d.rotation_error, p[0], p[1], p[2]])
        {
            b.append_option(v);
        }
        link.append_option(d.link);
        other.append_option(d.other);
        whole_t.append_option(d.whole.map(|w| w.max_translation));
        whole_r.append_option(d.whole.map(|w| w.max_rotation));
        whole_free.append_option(d.whole.map(|w| w.collision_free));
    }
    let mut fl = f.map(|mut b| Arc::new(b.finish()) as ArrayRef).into_iter();
    let mut g = grid.map(|mut b| Arc::new(b.finish()) as ArrayRef).into_iter();
    let next = |it: &mut dyn Iterator<Item = ArrayRef>| it.next().expect("column");
    let columns: Vec<ArrayRef> = vec![
        Arc::new(index.finish()),
        next(&mut g),
        next(&mut g),
        next(&mut g),
        next(&mut g),
        next(&mut fl),
        next(&mut fl),
        next(&mut fl),
        Arc::new(success.finish()),
        Arc::new(reason.finish()),
        next(&mut fl),
        next(&mut fl),
        next(&mut fl),
        Arc::new(states.finish()),
        next(&mut fl),
        Arc::new(waypoint.finish()),
        Arc::new(step.finish()),
        next(&mut fl),
        next(&mut fl),
        next(&mut fl),
        next(&mut fl),
        Arc::new(link.finish()),
        Arc::new(other.finish()),
        next(&mut fl),
        next(&mut fl),
        next(&mut fl),
        Arc::new(whole_t.finish()),
        Arc::new(whole_r.finish()),
        Arc::new(whole_free.finish()),
    ];
    let mut schema = schema();
    let mut columns = columns;
    if l.grasps > 1 {
        let grasp: arrow_array::UInt16Array = l.candidates.iter().map(|c| Some(c.index.grasp as u16)).collect();
        columns.push(Arc::new(grasp));
        let mut fields: Vec<Field> = schema.fields().iter().map(|f| f.as_ref().clone()).collect();
        fields.push(Field::new(GRASP_COLUMN, DataType::UInt16, false));
        schema = Schema::new(fields);
    }
    RecordBatch::try_new(Arc::new(schema), columns).expect("columns match the schema")
}

/// The Parquet bytes of a labels file, for `write_labels`.
pub(super) fn bytes(_path: &Path, l: &LabelFile) -> Result<Vec<u8>> {
    Ok(to_parquet(l))
}

/// The Parquet bytes of a labels file.
pub fn to_parquet(l: &LabelFile) -> Vec<u8> {
    let header = serde_json::to_string(&header_of(l)).expect("header is plain data");
    let props = WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .set_key_value_metadata(Some(vec![KeyValue::new(HEADER_KEY.to_string(), header)]))
        .build();
    let batch = to_record_batch(l);
    let mut buf = Vec::new();
    let mut w = ArrowWriter::try_new(&mut buf, batch.schema(), Some(props)).expect("valid schema");
    w.write(&batch).expect("in-memory write");
    w.close().expect("in-memory write");
    buf
}

fn open_parquet(path: &Path) -> Result<(std::fs::File, ArrowReaderMetadata, Header)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = ArrowReaderMetadata::load(&file, Default::default())
        .map_err(|e| Error::invalid(path, "parquet", e.to_string()))?;
    let kv = meta.metadata().file_metadata().key_value_metadata();
    let text = kv
        .and_then(|kv| kv.iter().find(|k| k.key == HEADER_KEY))
        .and_then(|k| k.value.clone())
        .ok_or_else(|| Error::invalid(path, HEADER_KEY, "missing: not an mpao labels file"))?;
    let h: Header = serde_json::from_str(&text).map_err(|e| Error::invalid(path, HEADER_KEY, e.to_string()))?;
    crate::io::format::check_header::<LabelFile>(path, &h.format, h.version)?;
    let expected = schema();
    let got = meta.schema();
    for f in expected.fields() {
        match got.field_with_name(f.name()) {
            Ok(g) if g.data_type() == f.data_type() => {}
            Ok(g) => {
                return Err(Error::invalid(
                    path,
                    format!("column '{}'", f.name()),
                    format!("type {} (expected {})", g.data_type(), f.data_type()),
                ));
            }
            Err(_) if OPTIONAL_COLUMNS.contains(&f.name().as_str()) => {}
            Err(_) => return Err(Error::invalid(path, format!("column '{}'", f.name()), "missing")),
        }
    }
    if h.grasps == 0 {
        return Err(Error::invalid(path, "grasps", "0 grasps per handle"));
    }
    if h.grasps > 1 && got.field_with_name(GRASP_COLUMN).map(|g| g.data_type() != &DataType::UInt16).unwrap_or(true) {
        return Err(Error::invalid(
            path,
            format!("column '{GRASP_COLUMN}'"),
            format!("missing or not UInt16 in a file of {} grasps per handle", h.grasps),
        ));
    }
    Ok((file, meta, h))
}

fn column<'a, T: 'static>(path: &Path, b: &'a RecordBatch, name: &str) -> Result<&'a T> {
    b.column_by_name(name)
        .and_then(|c| c.as_any().downcast_ref::<T>())
        .ok_or_else(|| Error::invalid(path, format!("column '{name}'"), "missing or of the wrong type"))
}

/// Reads a Parquet labels file, checking format, version and columns.
pub(super) fn read(path: &Path) -> Result<LabelFile> {
    let (file, meta, h) = open_parquet(path)?;
    let reader = ParquetRecordBatchReaderBuilder::new_with_metadata(file, meta)
        .with_batch_size(1 << 16)
        .build()
        .map_err(|e| Error::invalid(path, "parquet", e.to_string()))?;
    let arms = h.arm_configs.len();
    let mut candidates = Vec::new();
    for batch in reader {
        let b = batch.map_err(|e| Error::invalid(path, "parquet", e.to_string()))?;
        let u32c = |n| column::<UInt32Array>(path, &b, n);
        let u16c = |n| column::<UInt16Array>(path, &b, n);
        let f64c = |n| column::<Float64Array>(path, &b, n);
        let strc = |n| column::<StringArray>(path, &b, n);
        let (index, states, waypoint, step) =
            (u32c("index")?, u32c("states")?, u32c("fail_waypoint")?, u32c("fail_step")?);
        let (height, arm, row, col) = (u16c("height")?, u16c("arm")?, u16c("row")?, u16c("col")?);
        let grasp = if h.grasps > 1 { Some(u16c(GRASP_COLUMN)?) } else { None };
        let success = column::<BooleanArray>(path, &b, "success")?;
        // Absent in older files: no whole-path measurement.
        let optional = |n: &str| b.column_by_name(n).map(|_| column::<Float64Array>(path, &b, n)).transpose();
        let (whole_t, whole_r) = (optional("fail_whole_translation")?, optional("fail_whole_rotation")?);
        let whole_free = b
            .column_by_name("fail_whole_collision_free")
            .map(|_| column::<BooleanArray>(path, &b, "fail_whole_collision_free"))
            .transpose()?;
        let (reason, link, other) = (strc("reason")?, strc("fail_link")?, strc("fail_other_link")?);
        let fl: Vec<&Float64Array> = [
            "base_x",
            "base_y",
            "base_yaw",
            "max_translation",
            "max_rotation",
            "joint_path_length",
            "progress",
            "fail_translation",
            "fail_rotation",
            "fail_position_error",
            "fail_rotation_error",
            "fail_point_x",
            "fail_point_y",
            "fail_point_z",
        ]
        .into_iter()
        .map(f64c)
        .collect::<Result<_>>()?;
        for i in 0..b.num_rows() {
            let row_no = candidates.len();
            let bad = |what: &str| Error::invalid(path, format!("row {row_no}"), what.to_string());
            let opt_f = |a: &Float64Array| (!a.is_null(i)).then(|| a.value(i));
            let opt_u = |a: &UInt32Array| (!a.is_null(i)).then(|| a.value(i) as usize);
            let opt_s = |a: &StringArray| (!a.is_null(i)).then(|| a.value(i).to_string());
            let need_f = |a: &Float64Array, n: &str| opt_f(a).ok_or_else(|| bad(&format!("{n} is null")));
            let need_u = |a: &UInt32Array, n: &str| opt_u(a).ok_or_else(|| bad(&format!("{n} is null")));
            let need_s = |a: &StringArray, n: &str| opt_s(a).ok_or_else(|| bad(&format!("{n} is null")));
            let point = || -> Result<[f64; 3]> {
                Ok([need_f(fl[11], "fail_point_x")?, need_f(fl[12], "fail_point_y")?, need_f(fl[13], "fail_point_z")?])
            };
            let name = reason.value(i);
            let failure = if name == SUCCESS {
                None
            } else {
                let r = FailureReason::from_name(name).ok_or_else(|| bad(&format!("unknown reason '{name}'")))?;
                Some(match r {
                    FailureReason::BaseInCollision => {
                        Failure::BaseInCollision { link: need_s(link, "fail_link")?, point: point()? }
                    }
                    FailureReason::IkFailed => Failure::IkFailed {
                        waypoint: need_u(waypoint, "fail_waypoint")?,
                        position_error: need_f(fl[9], "fail_position_error")?,
                        rotation_error: need_f(fl[10], "fail_rotation_error")?,
                    },
                    FailureReason::GoalError => Failure::GoalError {
                        translation: need_f(fl[7], "fail_translation")?,
                        rotation: need_f(fl[8], "fail_rotation")?,
                    },
                    FailureReason::Deviation => Failure::Deviation {
                        step: need_u(step, "fail_step")?,
                        translation: need_f(fl[7], "fail_translation")?,
                        rotation: need_f(fl[8], "fail_rotation")?,
                        whole: match (whole_t, whole_r, whole_free) {
                            (Some(t), Some(r), Some(c)) if !t.is_null(i) => {
                                if r.is_null(i) || c.is_null(i) {
                                    return Err(bad("a whole-path measurement is incomplete"));
                                }
                                Some(crate::feasibility::WholePath {
                                    max_translation: t.value(i),
                                    max_rotation: r.value(i),
                                    collision_free: c.value(i),
                                })
                            }
                            _ => None,
                        },
                    },
                    FailureReason::SelfCollision => Failure::SelfCollision {
                        step: need_u(step, "fail_step")?,
                        link_a: need_s(link, "fail_link")?,
                        link_b: need_s(other, "fail_other_link")?,
                    },
                    FailureReason::SceneCollision => Failure::SceneCollision {
                        step: need_u(step, "fail_step")?,
                        link: need_s(link, "fail_link")?,
                        point: point()?,
                    },
                    FailureReason::PartCollision => Failure::PartCollision {
                        step: need_u(step, "fail_step")?,
                        link: need_s(link, "fail_link")?,
                        point: point()?,
                    },
                })
            };
            let index = h.grid.unpack(arms, index.value(i) as usize);
            if [index.height, index.arm, index.row, index.col]
                != [height.value(i), arm.value(i), row.value(i), col.value(i)].map(usize::from)
            {
                return Err(bad("index does not match (height, arm, row, col) of the grid in the header"));
            }
            if index.grasp != grasp.map_or(0, |g| usize::from(g.value(i))) || index.grasp >= h.grasps {
                return Err(bad(&format!("index does not match its grasp ({} grasps per handle)", h.grasps)));
            }
            candidates.push(CandidateLabel {
                index,
                base: [fl[0].value(i), fl[1].value(i), fl[2].value(i)],
                outcome: Outcome {
                    success: success.value(i),
                    failure,
                    max_translation: fl[3].value(i),
                    max_rotation: fl[4].value(i),
                    joint_path_length: fl[5].value(i),
                    states: states.value(i) as usize,
                    progress: fl[6].value(i),
                },
            });
        }
    }
    Ok(LabelFile {
        format: h.format,
        version: h.version,
        object: h.object,
        scene: h.scene,
        category: h.category,
        articulation: h.articulation,
        family: h.family,
        grid: h.grid,
        arm_configs: h.arm_configs,
        successes: h.successes,
        counts: h.counts,
        seconds: h.seconds,
        obstacles: h.obstacles,
        grasps: h.grasps,
        candidates,
    })
}

/// Reads only the header and the `reason` column.
pub(super) fn read_summary(path: &Path) -> Result<LabelSummary> {
    let (file, meta, h) = open_parquet(path)?;
    let leaf = meta.parquet_schema().columns().iter().position(|c| c.name() == "reason").expect("schema checked");
    let mask = ProjectionMask::leaves(meta.parquet_schema(), [leaf]);
    let reader = ParquetRecordBatchReaderBuilder::new_with_metadata(file, meta)
        .with_projection(mask)
        .with_batch_size(1 << 16)
        .build()
        .map_err(|e| Error::invalid(path, "parquet", e.to_string()))?;
    let mut reasons = Vec::new();
    for batch in reader {
        let b = batch.map_err(|e| Error::invalid(path, "parquet", e.to_string()))?;
        let r = column::<StringArray>(path, &b, "reason")?;
        reasons.extend(r.iter().map(|v| v.unwrap_or_default().to_string()));
    }
    Ok(LabelSummary { family: h.family, reasons, grasps: h.grasps })
}

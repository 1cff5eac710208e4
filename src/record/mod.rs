//! Rerun recordings: the only module that knows Rerun. It takes core results and logs them
//! (`inspection`: scene, object, quality report, heat maps, an animated plan), lays out the
//! blueprint, and writes `.rrd` files atomically. See the entity layout in README.

mod inspection;

pub use inspection::{Inspection, REASON_CLASSES, log_inspection, score};

use crate::error::{Error, Result};
use rerun::RecordingStream;
use rerun::blueprint::{Horizontal, Spatial2DView, Spatial3DView, Tabs, TextDocumentView, TimeSeriesView, Vertical};
use std::path::Path;

/// One inspection of a recording, under its entity prefix ("" or e.g. "prismatic/").
pub struct Tab<'a> {
    /// The tab's title (None: the recording shows this inspection alone, without tabs).
    pub name: Option<String>,
    pub prefix: String,
    pub inspection: Inspection<'a>,
}

/// The default layout for one inspection under `prefix`.
fn layout(prefix: &str, name: &str) -> Horizontal {
    let e = |s: &str| format!("{prefix}{s}");
    Horizontal::new([
        Spatial3DView::new(format!("{name}: 3D")).with_origin(e("world")).into(),
        Vertical::new([
            Spatial2DView::new("success (heights × arm configurations)")
                .with_origin(e("heatmaps"))
                .with_contents([e("heatmaps/success")])
                .into(),
            Spatial2DView::new("failure reasons")
                .with_origin(e("heatmaps"))
                .with_contents([e("heatmaps/reasons")])
                .into(),
            TimeSeriesView::new("deviation along the plan").with_origin(e("plots")).into(),
            TextDocumentView::new("report").with_origin(e("report")).into(),
        ])
        .into(),
    ])
    .with_column_shares([0.62, 0.38])
}

/// A headless recording to `tmp` with the blueprint embedded, paused on the `step` timeline.
fn open(id: &str, root: rerun::blueprint::ContainerLike, tmp: &Path) -> rerun::RecordingStreamResult<RecordingStream> {
    let bp = rerun::blueprint::Blueprint::new(root).with_auto_views(false).with_time_panel(
        rerun::blueprint::TimePanel::new()
            .with_timeline("step")
            .with_play_state(rerun::blueprint::components::PlayState::Paused),
    );
    // Chunks are cut by size only, never by the clock, so the same logs give the same chunks
    // (and recordings that `rerun rrd compare` accepts) however busy the machine is.
    let batching = rerun::log::ChunkBatcherConfig {
        flush_tick: std::time::Duration::MAX,
        ..rerun::log::ChunkBatcherConfig::DEFAULT
    };
    let rec = rerun::RecordingStreamBuilder::new("mpao")
        .recording_id(id.to_string())
        .send_properties(false)
        .batcher_config(batching)
        .with_blueprint(bp)
        .save(tmp)?;
    rec.set_log_time_enabled(false);
    Ok(rec)
}

/// Writes the inspections to `out` as one recording (id `id`), atomically: log into a
/// temporary file, drop the stream (which writes the footer), then rename. Returns its size.
pub fn write_recording(out: &Path, id: &str, tabs: &[Tab]) -> Result<u64> {
    crate::io::create_parent(out)?;
    let name = out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = out.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let root: rerun::blueprint::ContainerLike = match tabs {
        [t] if t.name.is_none() => layout(&t.prefix, &t.inspection.obj.id).into(),
        _ => Tabs::new(
            tabs.iter()
                .map(|t| {
                    let name = t.name.clone().unwrap_or_else(|| t.inspection.obj.id.clone());
                    layout(&t.prefix, &t.inspection.obj.id).with_name(name).into()
                })
                .collect::<Vec<rerun::blueprint::ContainerLike>>(),
        )
        .into(),
    };
    let failed = |e: rerun::RecordingStreamError| Error::invalid(&tmp, "recording", e.to_string());
    {
        let rec = open(id, root, &tmp).map_err(failed)?;
        let logged = tabs.iter().try_for_each(|t| log_inspection(&rec, &t.prefix, &t.inspection));
        rec.flush_blocking().map_err(|e| Error::invalid(&tmp, "recording", e.to_string()))?;
        drop(rec);
        if let Err(e) = logged {
            let _ = std::fs::remove_file(&tmp);
            return Err(failed(e));
        }
    }
    std::fs::rename(&tmp, out).map_err(|e| Error::io(out, e))?;
    Ok(std::fs::metadata(out).map(|m| m.len()).unwrap_or(0))
}

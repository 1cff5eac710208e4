//! Rerun recordings: the only module that knows Rerun. It takes core results and logs them
//! (`inspection`: scene, object, quality report, heat maps, an animated plan), lays out the
//! blueprint, and writes `.rrd` files atomically. See the entity layout in docs/recordings.md.

mod heatmaps;
mod inspection;
mod overview;
mod plan;

pub use inspection::{
    AnnotationOverlay, EyeControls3D, Inspection, REASON_CLASSES, SearchTrace, eye_of, log_inspection, score,
    unit_scores,
};
pub use overview::{ObjectState, OverviewObject, OverviewScene, state_color};

use crate::error::{Error, Result};
use inspection::RecResult;
use rerun::RecordingStream;
use rerun::blueprint::{
    Horizontal, Spatial2DView, Spatial3DView, Tabs, TextDocumentView, TextLogView, TimeSeriesView, Vertical,
};
use std::path::{Path, PathBuf};
use std::time::Duration;

use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};

/// One inspection of a recording, under its entity prefix ("" or e.g. "prismatic/").
pub struct Tab<'a> {
    /// The tab's title (None: the recording shows this inspection alone, without tabs).
    pub name: Option<String>,
    pub prefix: String,
    pub inspection: Inspection<'a>,
}

/// What a tab's layout depends on besides its prefix and name.
struct Shown<'a> {
    /// A search: its scorer's name and whether it has a map over Θ.
    search: Option<(&'a str, bool)>,
    /// Whether the ground truth's maps are there (all of Θ labelled).
    labels: bool,
}

/// The default layout for one inspection under `prefix`: the 3D view, and beside it the heat
/// maps, each with its colour bar, large enough to read, the rest in tabs below. A search's
/// scorer map goes above the ground truth's, their difference below it, and its log and plots
/// first among the tabs. Also returns the 3D view's blueprint id, for its eye.
fn layout(prefix: &str, name: &str, shown: Shown) -> (Horizontal, String) {
    let e = |s: &str| format!("{prefix}{s}");
    let map = |title: String, entity: &str, legend: &str| -> rerun::blueprint::ContainerLike {
        Spatial2DView::new(title)
            .with_origin(e("heatmaps"))
            .with_contents([
                e(entity),
                e(&format!("heatmaps/legend/{legend}/**")),
                e(&format!("heatmaps/legend/{legend}_margin")),
            ])
            .into()
    };
    let success =
        || map("success (heights × arm configurations; failures: how far they got)".into(), "heatmaps/success", "unit");
    let reasons = map("failure reasons".into(), "heatmaps/reasons", "reasons");
    let deviation = TimeSeriesView::new("deviation along the plan").with_origin(e("plots/deviation")).into();
    let report = TextDocumentView::new("report").with_origin(e("report")).into();
    let mut maps: Vec<rerun::blueprint::ContainerLike> = Vec::new();
    let mut rest: Vec<rerun::blueprint::ContainerLike> = Vec::new();
    match shown.search {
        None if shown.labels => maps.extend([success(), reasons]),
        None => {}
        Some((scorer, has_map)) => {
            if has_map {
                maps.push(map(format!("scorer {scorer}"), "heatmaps/scorer", "unit"));
            }
            if shown.labels {
                maps.push(success());
                if has_map {
                    maps.push(map(format!("{scorer} − ground truth"), "heatmaps/difference", "signed"));
                }
            }
            rest.push(TextLogView::new("tries").with_origin(e("search")).into());
            rest.push(TimeSeriesView::new("score and progress per try").with_origin(e("plots/search")).into());
            if shown.labels {
                rest.push(reasons);
            }
        }
    }
    rest.extend([deviation, report]);
    let n = maps.len() as f32;
    let mut side = maps;
    side.push(Tabs::new(rest).into());
    let shares: Vec<f32> = (0..side.len()).map(|k| if (k as f32) < n { 0.7 / n.max(1.0) } else { 0.3 }).collect();
    let view3d: rerun::blueprint::ContainerLike =
        Spatial3DView::new(format!("{name}: 3D")).with_origin(e("world")).into();
    // The view's blueprint entity (`view/<id>`): where its properties go.
    let path = match &view3d {
        rerun::blueprint::ContainerLike::View(v) => v.blueprint_path().to_string(),
        _ => String::new(),
    };
    let side = Vertical::new(side).with_row_shares(shares);
    (Horizontal::new([view3d, side.into()]).with_column_shares([0.55, 0.45]), path)
}

/// The blueprint's messages, with each 3D view's eye (`EyeControls3D`) logged to the view's
/// property entity `view/<id>/EyeControls3D` of the same blueprint store — where the viewer
/// reads view properties, and where the Python SDK logs them.
fn blueprint_msgs(
    app: &rerun::ApplicationId,
    bp: rerun::blueprint::Blueprint,
    eyes: &[Eye],
) -> rerun::RecordingStreamResult<Option<(Vec<LogMsg>, BlueprintActivationCommand)>> {
    let (collector, storage) = rerun::RecordingStreamBuilder::new(app.clone()).blueprint().memory()?;
    bp.send(&collector, rerun::blueprint::BlueprintActivation { make_active: true, make_default: true })?;
    let _ = collector.flush_blocking();
    let mut cmd = None;
    let mut msgs = Vec::new();
    for m in storage.take() {
        match m {
            LogMsg::BlueprintActivationCommand(c) => cmd = Some(c),
            m => msgs.push(m),
        }
    }
    let Some(cmd) = cmd else { return Ok(None) };
    // Only the blueprint's own store (the collector announces one of its own).
    msgs.retain(|m| *m.store_id() == cmd.blueprint_id);
    let (eye_rec, eye_storage) = rerun::RecordingStreamBuilder::new(app.clone())
        .recording_id(cmd.blueprint_id.recording_id().clone())
        .blueprint()
        .memory()?;
    eye_rec.set_log_time_enabled(false);
    eye_rec.set_time_sequence("blueprint", 0);
    for (view, eye) in eyes.iter().filter(|(v, _)| !v.is_empty()) {
        eye_rec.log(format!("{view}/EyeControls3D"), eye)?;
    }
    let _ = eye_rec.flush_blocking();
    msgs.extend(eye_storage.take().into_iter().filter(|m| matches!(m, LogMsg::ArrowMsg(..))));
    Ok(Some((msgs, cmd)))
}

/// Where a recording goes — the sinks of Rerun's own examples.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sink {
    /// An `.rrd` file, written atomically (a temporary file renamed when complete).
    File(PathBuf),
    /// `.rrd` bytes on stdout, for `| rerun -`.
    Stdout,
    /// A running viewer (or any Rerun gRPC server) at this URL.
    Connect(String),
    /// A viewer started from PATH (`rerun`), then streamed to.
    Spawn,
}

/// The address a viewer started with `rerun` listens on.
pub const DEFAULT_CONNECT_URL: &str = rerun::DEFAULT_CONNECT_URL;

/// How long a live sink may take to accept the whole recording.
const LIVE_FLUSH: Duration = Duration::from_secs(60);

impl std::fmt::Display for Sink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Sink::File(p) => write!(f, "{}", p.display()),
            Sink::Stdout => write!(f, "stdout"),
            Sink::Connect(url) => write!(f, "the viewer at {url}"),
            Sink::Spawn => write!(f, "a spawned viewer"),
        }
    }
}

impl Sink {
    /// Whether the recording's bytes go to stdout (then a command reports on stderr).
    pub fn is_stdout(&self) -> bool {
        *self == Sink::Stdout
    }
}

/// A headless recording stream with the blueprint embedded, paused on `timeline`, opened by
/// `sink` on the builder.
/// The application id of recording `id`: one per recording, because a viewer keeps one
/// blueprint per application id — with one id for all, the viewer 0.41 showed a second mpao
/// recording opened in the same session with the first one's layout (empty views).
/// (Characters an application id cannot hold are replaced by the SDK.)
fn application_id(id: &str) -> rerun::ApplicationId {
    let name = if id.starts_with("mpao") { id.to_string() } else { format!("mpao-{id}") };
    rerun::ApplicationId::try_new(name).unwrap_or_else(|_| rerun::ApplicationId::from("mpao"))
}

fn open(
    id: &str,
    root: rerun::blueprint::ContainerLike,
    eyes: &[Eye],
    timeline: &str,
    sink: impl FnOnce(rerun::RecordingStreamBuilder) -> rerun::RecordingStreamResult<RecordingStream>,
) -> rerun::RecordingStreamResult<RecordingStream> {
    // The side panels start collapsed (a click opens them), so the views get the window.
    use rerun::blueprint::{BlueprintPanel, SelectionPanel, TimePanel, components::PanelState};
    let bp = rerun::blueprint::Blueprint::new(root)
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline(timeline)
                .with_play_state(rerun::blueprint::components::PlayState::Paused),
        );
    // Chunks are cut by size only, never by the clock, so the same logs give the same chunks
    // (and recordings that `rerun rrd compare` accepts) however busy the machine is.
    let batching = rerun::log::ChunkBatcherConfig {
        flush_tick: std::time::Duration::MAX,
        ..rerun::log::ChunkBatcherConfig::DEFAULT
    };
    let app = application_id(id);
    let rec = sink(
        rerun::RecordingStreamBuilder::new(app.clone())
            .recording_id(id.to_string())
            .send_properties(false)
            .batcher_config(batching),
    )?;
    if let Some((msgs, cmd)) = blueprint_msgs(&app, bp, eyes)? {
        rec.send_blueprint(msgs, cmd);
    }
    rec.set_log_time_enabled(false);
    // The name the viewer lists the recording under (the automatic properties stay off: their
    // start time would make recordings differ run to run).
    rec.send_recording_name(id)?;
    Ok(rec)
}

fn shown<'a>(t: &'a Tab) -> Shown<'a> {
    let i = &t.inspection;
    Shown {
        search: i.search.as_ref().map(|s| (s.scorer.as_str(), s.scores.is_some())),
        labels: i.labels.len() == i.grid.count(i.arms),
    }
}

/// A 3D view's blueprint id and where its eye starts.
type Eye = (String, EyeControls3D);

fn layout_of(t: &Tab, eyes: &mut Vec<Eye>) -> Horizontal {
    let (h, id) = layout(&t.prefix, &t.inspection.obj.id, shown(t));
    eyes.push((id, eye_of(&t.inspection)));
    h
}

/// Writes the inspections to `out` as one recording (id `id`), atomically. Returns its size.
pub fn write_recording(out: &Path, id: &str, tabs: &[Tab]) -> Result<u64> {
    Ok(send_recording(&Sink::File(out.to_path_buf()), id, tabs)?.unwrap_or(0))
}

/// Sends the inspections as one recording (id `id`) to `sink`. Returns the size of a file.
pub fn send_recording(sink: &Sink, id: &str, tabs: &[Tab]) -> Result<Option<u64>> {
    let mut eyes = Vec::new();
    let root: rerun::blueprint::ContainerLike = match tabs {
        [t] if t.name.is_none() => layout_of(t, &mut eyes).into(),
        _ => Tabs::new(
            tabs.iter()
                .map(|t| {
                    let name = t.name.clone().unwrap_or_else(|| t.inspection.obj.id.clone());
                    layout_of(t, &mut eyes).with_name(name).into()
                })
                .collect::<Vec<rerun::blueprint::ContainerLike>>(),
        )
        .into(),
    };
    // A search opens on its tries; the plan it found animates on `step`.
    let timeline = if tabs.iter().any(|t| t.inspection.search.is_some()) { "try" } else { "step" };
    deliver(sink, id, root, &eyes, timeline, |rec| {
        tabs.iter().try_for_each(|t| log_inspection(rec, &t.prefix, &t.inspection))
    })
}

/// Opens `sink`, logs, flushes and closes (which writes the footer). A file is logged into a
/// temporary file that is renamed when complete (removed on an error), so a reader never sees
/// half a recording; its size is returned.
fn deliver(
    sink: &Sink,
    id: &str,
    root: rerun::blueprint::ContainerLike,
    eyes: &[Eye],
    timeline: &str,
    log: impl FnOnce(&RecordingStream) -> RecResult<()>,
) -> Result<Option<u64>> {
    if let Sink::File(out) = sink {
        // Removed on any failure (dropped); renamed over `out` once the footer is written.
        crate::io::create_parent(out)?;
        let tmp = crate::io::temp_beside(out)?.into_temp_path();
        let failed = |e: String| Error::invalid(&tmp, "recording", e);
        let rec = open(id, root, eyes, timeline, |b| b.save(&tmp)).map_err(|e| failed(e.to_string()))?;
        let logged = log(&rec);
        let flushed = rec.flush_blocking();
        drop(rec);
        logged.map_err(|e| failed(e.to_string()))?;
        flushed.map_err(|e| failed(e.to_string()))?;
        tmp.persist(out).map_err(|e| Error::io(out, e.error))?;
        return Ok(Some(std::fs::metadata(out).map(|m| m.len()).unwrap_or(0)));
    }
    let failed = |e: String| Error::usage(format!("recording to {sink}: {e}"));
    // The SDK waits for a viewer that is not there; ask the port first.
    if let Sink::Connect(url) = sink
        && let Some(addr) = host_port(url)
    {
        use std::net::ToSocketAddrs;
        let reachable = addr
            .to_socket_addrs()
            .ok()
            .into_iter()
            .flatten()
            .any(|a| std::net::TcpStream::connect_timeout(&a, Duration::from_secs(3)).is_ok());
        if !reachable {
            return Err(failed(format!("nothing listens at {addr} (start a viewer with `rerun`)")));
        }
    }
    let rec = open(id, root, eyes, timeline, |b| match sink {
        Sink::Stdout => b.stdout(),
        Sink::Connect(url) => b.connect_grpc_opts(url.clone()),
        _ => b.spawn(),
    })
    .map_err(|e| failed(e.to_string()))?;
    let logged = log(&rec);
    // A viewer that never answers must not hang the command.
    let flushed = rec.flush_with_timeout(LIVE_FLUSH);
    drop(rec);
    logged.map_err(|e| failed(e.to_string()))?;
    flushed.map_err(|e| failed(format!("{e} (is a viewer listening?)")))?;
    Ok(None)
}

/// `host:port` of a Rerun gRPC URL (`rerun+http://127.0.0.1:9876/proxy`), where it names a port.
fn host_port(url: &str) -> Option<String> {
    let rest = url.split_once("://").map_or(url, |(_, r)| r);
    let authority = rest.split('/').next()?;
    authority.rsplit_once(':').filter(|(_, p)| p.parse::<u16>().is_ok()).map(|_| authority.to_string())
}

/// A dataset's overview (`mpao overview`) to `sink`. Returns the size of a file.
pub fn send_overview(sink: &Sink, id: &str, scenes: &[OverviewScene]) -> Result<Option<u64>> {
    let (root, eye) = overview::overview_layout(scenes);
    let eyes: Vec<Eye> = eye.into_iter().collect();
    deliver(sink, id, root, &eyes, "step", |rec| overview::log_overview(rec, scenes))
}

/// One success curve of an evaluation: fraction of a type's objects solved within k = 1, 2, …
/// tries.
pub struct Curve<'a> {
    pub family: &'a str,
    pub scorer: &'a str,
    pub values: &'a [f64],
}

/// The evaluation's curves as a recording: entity `curves/<family>/<scorer>`, one time series
/// per scorer and articulation type on the `tries` timeline, one view per type.
pub fn write_curves(out: &Path, id: &str, curves: &[Curve]) -> Result<u64> {
    Ok(send_curves(&Sink::File(out.to_path_buf()), id, curves)?.unwrap_or(0))
}

/// The evaluation's curves to `sink` (see `write_curves`). Returns the size of a file.
pub fn send_curves(sink: &Sink, id: &str, curves: &[Curve]) -> Result<Option<u64>> {
    let mut families: Vec<&str> = Vec::new();
    for c in curves {
        if !families.contains(&c.family) {
            families.push(c.family);
        }
    }
    let views: Vec<rerun::blueprint::ContainerLike> = families
        .iter()
        .map(|f| TimeSeriesView::new(format!("{f}: objects solved vs tries")).with_origin(format!("curves/{f}")).into())
        .collect();
    let root: rerun::blueprint::ContainerLike = rerun::blueprint::Grid::new(views).into();
    deliver(sink, id, root, &[], "tries", |rec| {
        curves.iter().try_for_each(|c| -> RecResult<()> {
            let path = format!("curves/{}/{}", c.family, c.scorer);
            rec.log_static(path.clone(), &rerun::SeriesLines::new().with_names([c.scorer]))?;
            let ks = rerun::TimeColumn::new_sequence("tries", (1..=c.values.len()).map(|k| k as i64));
            rec.send_columns(path, [ks], rerun::Scalars::new(c.values.iter().copied()).columns_of_unit_batches()?)
        })
    })
}

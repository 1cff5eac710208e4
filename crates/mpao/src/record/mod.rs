//! Rerun recordings: the only module that knows Rerun. It takes core results and logs them
//! (`inspection`: scene, object, quality report, heat maps, an animated plan), lays out the
//! blueprint, and writes `.rrd` files atomically. See the entity layout in docs/recordings.md.

mod common;
mod heatmaps;
mod inspection;
mod overview;
mod plan;
mod urdf_tree;

pub use common::{
    AnnotationOverlay, EnvironmentDrawing, EyeControls3D, Inspection, REASON_CLASSES, SearchTrace, score, unit_scores,
};
pub use inspection::{eye_of, log_inspection};
pub use overview::{ObjectState, OverviewObject, OverviewScene, state_color};

use crate::error::{Error, Result};
use common::RecResult;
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
    /// Whether an imported environment is drawn link by link (its own 3D view, beside the first).
    environment: bool,
    /// Grasps per handle the labels cover (each has its own success map when more than one).
    grasps: usize,
}

/// The default layout for one inspection under `prefix`: the 3D view with the report under it,
/// and beside them the heat maps, each with its colour bar and kept whole in its panel (`mosaic`:
/// the maps' size in pixels), the rest in tabs below. A search's scorer map goes above the
/// ground truth's, their difference below it, and its log and plots first among the tabs; the
/// deviation plot's axis reaches twice the path `limit` so that its legend (top right) sits
/// above the curves. Also returns the 3D views' blueprint ids, for their eye.
fn layout(
    prefix: &str,
    name: &str,
    robot: Option<&str>,
    shown: Shown,
    mosaic: [f32; 2],
    limit: f64,
    props: &mut Vec<ViewProperty>,
) -> (Horizontal, Vec<String>) {
    use rerun::external::re_sdk_types::blueprint::archetypes::{PlotLegend, ScalarAxis, VisualBounds2D};
    let e = |s: &str| format!("{prefix}{s}");
    let [w, h] = mosaic;
    // The colour bars and the reasons' names sit below the maps (heatmaps.rs), their labels
    // centred on points at the maps' edges: room below and on both sides.
    let bounds = |below: f32| {
        let pad = 0.12 * w as f64;
        let range = rerun::datatypes::Range2D {
            x_range: [-pad, w as f64 + pad].into(),
            y_range: [0.0, (h + below) as f64].into(),
        };
        Property::Bounds(VisualBounds2D::new(range))
    };
    let map = |title: String, entity: &str, legend: &str, props: &mut Vec<ViewProperty>| {
        let view = Spatial2DView::new(title)
            .with_origin(e("heatmaps"))
            .with_contents([
                e(entity),
                e(&format!("heatmaps/legend/{legend}/**")),
                e(&format!("heatmaps/legend/{legend}_margin")),
            ])
            .into();
        with_property(view, bounds(if legend == "reasons" { 24.0 } else { 15.0 }), props)
    };
    let success = |props: &mut Vec<ViewProperty>| {
        let title = match shown.grasps {
            0 | 1 => "success per tile: heights × arm configs".to_string(),
            k => format!("success per tile, best of {k} grasps: heights × arm configs"),
        };
        map(title, "heatmaps/success", "unit", props)
    };
    let reasons = map("failure reasons".into(), "heatmaps/reasons", "reasons", props);
    let deviation = TimeSeriesView::new("deviation along the plan").with_origin(e("plots/deviation")).into();
    let deviation = with_property(
        deviation,
        Property::Legend(PlotLegend::new().with_corner(rerun::blueprint::components::Corner2D::RightTop)),
        props,
    );
    let deviation = with_property(deviation, Property::Axis(ScalarAxis::new().with_range([0.0, 2.0 * limit])), props);
    let report = TextDocumentView::new("report").with_origin(e("report")).into();
    let mut maps: Vec<rerun::blueprint::ContainerLike> = Vec::new();
    let mut rest: Vec<rerun::blueprint::ContainerLike> = Vec::new();
    match shown.search {
        None if shown.labels => {
            let s = success(props);
            maps.extend([s, reasons]);
        }
        None => {}
        Some((scorer, has_map)) => {
            if has_map {
                maps.push(map(format!("scorer {scorer}"), "heatmaps/scorer", "unit", props));
            }
            if shown.labels {
                maps.push(success(props));
                if has_map {
                    maps.push(map(format!("{scorer} − ground truth"), "heatmaps/difference", "signed", props));
                }
            }
            rest.push(TextLogView::new("tries").with_origin(e("search")).into());
            rest.push(TimeSeriesView::new("score and progress per try").with_origin(e("plots/search")).into());
            if shown.labels {
                rest.push(reasons);
            }
        }
    }
    rest.push(deviation);
    if shown.labels && shown.grasps > 1 {
        for k in 0..shown.grasps {
            let name = crate::object::grasp::GRASP_NAMES.get(k).copied().unwrap_or("?");
            rest.push(map(format!("grasp {k}: {name}"), &format!("heatmaps/grasps/{k}/success"), "unit", props));
        }
    }
    let n = maps.len() as f32;
    let mut side = maps;
    side.push(Tabs::new(rest).into());
    let shares: Vec<f32> = (0..side.len()).map(|k| if (k as f32) < n { 0.7 / n.max(1.0) } else { 0.3 }).collect();
    // A lone inspection's 3D view also takes in `/<robot>/**`: where the viewer's URDF importer
    // puts the robot's own URDF dropped in beside it (it lines up: record/urdf_tree.rs).
    let mut contents = vec!["$origin/**".to_string()];
    if let (true, Some(robot)) = (prefix.is_empty(), robot) {
        contents.push(format!("/{}/**", rerun::external::re_log_types::EntityPathPart::new(robot).escaped_string()));
    }
    // An imported environment drawn link by link is the scene mesh again: the first view shows
    // the mesh (cut away so the eye sees in), a second one the environment's URDF tree instead.
    if shown.environment {
        contents.push("- $origin/environment/**".into());
    }
    let view3d: rerun::blueprint::ContainerLike =
        Spatial3DView::new(format!("{name}: 3D")).with_origin(e("world")).with_contents(contents).into();
    let view_path = |v: &rerun::blueprint::ContainerLike| match v {
        rerun::blueprint::ContainerLike::View(v) => v.blueprint_path().to_string(),
        _ => String::new(),
    };
    // The views' blueprint entities (`view/<id>`): where their properties go.
    let mut paths = vec![view_path(&view3d)];
    let view3d = if shown.environment {
        let env: rerun::blueprint::ContainerLike = Spatial3DView::new(format!("{name}: environment as URDF"))
            .with_origin(e("world"))
            .with_contents([
                "$origin/environment/**",
                "$origin/robot/**",
                "$origin/contacts",
                "$origin/collision_snapshot",
                "$origin/ee_path",
                "$origin/desired_path",
                "$origin/object/handle",
                "$origin/object/axis/**",
            ])
            .into();
        paths.push(view_path(&env));
        Tabs::new([view3d, env]).into()
    } else {
        view3d
    };
    // The report under the 3D view, in sight rather than behind a tab.
    let left = Vertical::new([view3d, report]).with_row_shares([0.78, 0.22]);
    let side = Vertical::new(side).with_row_shares(shares);
    (Horizontal::new([left.into(), side.into()]).with_column_shares([0.55, 0.45]), paths)
}

/// The blueprint's messages, with the views' properties (`Property`) logged to their property
/// entities (`view/<id>/EyeControls3D`, …) of the same blueprint store.
fn blueprint_msgs(
    app: &rerun::ApplicationId,
    bp: rerun::blueprint::Blueprint,
    props: &[ViewProperty],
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
    let (prop_rec, prop_storage) = rerun::RecordingStreamBuilder::new(app.clone())
        .recording_id(cmd.blueprint_id.recording_id().clone())
        .blueprint()
        .memory()?;
    prop_rec.set_log_time_enabled(false);
    prop_rec.set_time_sequence("blueprint", 0);
    for (view, p) in props.iter().filter(|(v, _)| !v.is_empty()) {
        match p {
            Property::Eye(x) => prop_rec.log(format!("{view}/EyeControls3D"), x.as_ref())?,
            Property::Bounds(x) => prop_rec.log(format!("{view}/VisualBounds2D"), x)?,
            Property::Legend(x) => prop_rec.log(format!("{view}/PlotLegend"), x)?,
            Property::Axis(x) => prop_rec.log(format!("{view}/ScalarAxis"), x)?,
        }
    }
    let _ = prop_rec.flush_blocking();
    msgs.extend(prop_storage.take().into_iter().filter(|m| matches!(m, LogMsg::ArrowMsg(..))));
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
    props: &[ViewProperty],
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
    // The SDK keeps each thread's time per store id, so a process that records the same object
    // twice (the Python module: a search, then a plain inspection) would carry the first
    // recording's `try` into the second.
    rec.reset_time();
    if let Some((msgs, cmd)) = blueprint_msgs(&app, bp, props)? {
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
        labels: i.label_grasps().is_some(),
        environment: i.environment.is_some(),
        grasps: i.label_grasps().unwrap_or(1),
    }
}

/// A property of one view, logged into the blueprint under the view's blueprint path
/// (`view/<id>/<archetype>`, where the viewer reads a view's properties and the Python SDK logs
/// them): the 0.36 Rust blueprint API sets none of these itself.
enum Property {
    /// Where a 3D view's eye starts.
    Eye(Box<EyeControls3D>),
    /// What a 2D view keeps in sight (a heat map and its colour bar, whatever the panel's shape).
    Bounds(rerun::external::re_sdk_types::blueprint::archetypes::VisualBounds2D),
    Legend(rerun::external::re_sdk_types::blueprint::archetypes::PlotLegend),
    Axis(rerun::external::re_sdk_types::blueprint::archetypes::ScalarAxis),
}

/// A view's blueprint path and one of its properties.
type ViewProperty = (String, Property);

/// `view` with `property` recorded for it.
fn with_property(
    view: rerun::blueprint::ContainerLike,
    property: Property,
    props: &mut Vec<ViewProperty>,
) -> rerun::blueprint::ContainerLike {
    if let rerun::blueprint::ContainerLike::View(v) = &view {
        props.push((v.blueprint_path().to_string(), property));
    }
    view
}

fn layout_of(t: &Tab, props: &mut Vec<ViewProperty>) -> Horizontal {
    let i = &t.inspection;
    let (_, w, h) = heatmaps::mosaic(i.grid, i.arms, |_| 0u8);
    let limit = i.path_tolerance.0.max(i.path_tolerance.1);
    let robot = i.plan.map(|(_, r)| r.model.name.as_str());
    let (layout, ids) = layout(&t.prefix, &i.obj.id, robot, shown(t), [w as f32, h as f32], limit, props);
    for id in ids {
        props.push((id, Property::Eye(Box::new(eye_of(i)))));
    }
    layout
}

/// Writes the inspections to `out` as one recording (id `id`), atomically. Returns its size.
pub fn write_recording(out: &Path, id: &str, tabs: &[Tab]) -> Result<u64> {
    Ok(send_recording(&Sink::File(out.to_path_buf()), id, tabs)?.unwrap_or(0))
}

/// Sends the inspections as one recording (id `id`) to `sink`. Returns the size of a file.
pub fn send_recording(sink: &Sink, id: &str, tabs: &[Tab]) -> Result<Option<u64>> {
    let mut props = Vec::new();
    let root: rerun::blueprint::ContainerLike = match tabs {
        [t] if t.name.is_none() => layout_of(t, &mut props).into(),
        _ => Tabs::new(
            tabs.iter()
                .map(|t| {
                    let name = t.name.clone().unwrap_or_else(|| t.inspection.obj.id.clone());
                    layout_of(t, &mut props).with_name(name).into()
                })
                .collect::<Vec<rerun::blueprint::ContainerLike>>(),
        )
        .into(),
    };
    // A search opens on its tries; the plan it found animates on `step`.
    let timeline = if tabs.iter().any(|t| t.inspection.search.is_some()) { "try" } else { "step" };
    deliver(sink, id, root, &props, timeline, |rec| {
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
    props: &[ViewProperty],
    timeline: &str,
    log: impl FnOnce(&RecordingStream) -> RecResult<()>,
) -> Result<Option<u64>> {
    if let Sink::File(out) = sink {
        // Removed on any failure (dropped); renamed over `out` once the footer is written.
        crate::io::create_parent(out)?;
        let tmp = crate::io::temp_beside(out)?.into_temp_path();
        let failed = |e: String| Error::invalid(&tmp, "recording", e);
        let rec = open(id, root, props, timeline, |b| b.save(&tmp)).map_err(|e| failed(e.to_string()))?;
        let logged = log(&rec);
        let flushed = rec.flush_blocking();
        drop(rec);
        logged.map_err(|e| failed(e.to_string()))?;
        flushed.map_err(|e| failed(e.to_string()))?;
        tmp.persist(out).map_err(|e| Error::io(out, e.error))?;
        return Ok(Some(std::fs::metadata(out).map(|m| m.len()).unwrap_or(0)));
    }
    let failed = |e: String| Error::output(format!("recording to {sink}: {e}"));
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
    // The SDK's own message for a missing viewer is a page of install instructions.
    if *sink == Sink::Spawn && !on_path("rerun") {
        return Err(failed(format!(
            "no `rerun` viewer on PATH (install one: pip install rerun-sdk=={})",
            rerun::build_info().version
        )));
    }
    let rec = open(id, root, props, timeline, |b| match sink {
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

/// Whether an executable `name` is in one of PATH's folders.
fn on_path(name: &str) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::env::var_os("PATH").is_some_and(|p| {
        std::env::split_paths(&p)
            .any(|d| std::fs::metadata(d.join(name)).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0))
    })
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
    let props: Vec<ViewProperty> = eye.into_iter().map(|(v, e)| (v, Property::Eye(Box::new(e)))).collect();
    deliver(sink, id, root, &props, "step", |rec| overview::log_overview(rec, scenes))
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

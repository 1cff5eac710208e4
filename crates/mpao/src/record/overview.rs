//! A whole dataset in one recording (`mpao overview`): every scene side by side, each object
//! coloured by its state with its handle and axis, bar charts per articulation type, and a
//! table of the quality-check failures with markers where they point.

use super::common::RecResult;
use crate::geometry::TriMesh;
use crate::object::ArticulatedObject;
use crate::quality::{Check, Verdict};
use rerun::RecordingStream;
use std::collections::BTreeMap;

/// What is known of an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ObjectState {
    /// At least one feasible candidate.
    Solved,
    /// Labelled, no feasible candidate.
    Unsolved,
    /// No labels given or found.
    Unlabelled,
}

impl ObjectState {
    pub fn name(self) -> &'static str {
        match self {
            ObjectState::Solved => "solved",
            ObjectState::Unsolved => "unsolved",
            ObjectState::Unlabelled => "unlabelled",
        }
    }
}

pub struct OverviewObject<'a> {
    pub obj: &'a ArticulatedObject,
    pub state: ObjectState,
    pub checks: Vec<Check>,
    /// Candidates per result name (`success`, `ik_failed`, …), when labelled.
    pub reasons: BTreeMap<String, usize>,
}

impl OverviewObject<'_> {
    /// A check failed (annotation problem), whatever the labels say.
    pub fn quality_failed(&self) -> bool {
        self.checks.iter().any(|c| c.verdict == Verdict::Fail)
    }
}

pub struct OverviewScene<'a> {
    pub name: String,
    pub mesh: &'a TriMesh,
    /// Where the scene is placed in the overview (m), side by side with the others.
    pub offset: [f64; 3],
    pub objects: Vec<OverviewObject<'a>>,
}

const SOLVED: [u8; 4] = [40, 200, 80, 255];
const UNSOLVED: [u8; 4] = [230, 140, 30, 255];
const UNLABELLED: [u8; 4] = [150, 150, 150, 255];
const QUALITY: [u8; 4] = [230, 30, 30, 255];

/// The colour of an object: red when a quality check failed, else by state.
pub fn state_color(o: &OverviewObject) -> [u8; 4] {
    if o.quality_failed() {
        return QUALITY;
    }
    match o.state {
        ObjectState::Solved => SOLVED,
        ObjectState::Unsolved => UNSOLVED,
        ObjectState::Unlabelled => UNLABELLED,
    }
}

fn at(p: &nalgebra::Point3<f64>, off: [f64; 3]) -> [f32; 3] {
    [(p.x + off[0]) as f32, (p.y + off[1]) as f32, (p.z + off[2]) as f32]
}

pub(super) fn log_overview(rec: &RecordingStream, scenes: &[OverviewScene]) -> RecResult<()> {
    rec.log_static("scenes", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    let mut table = String::from(
        "# Quality-check failures\n\n| scene | object | check | value | detail | marker |\n|---|---|---|---|---|---|\n",
    );
    let mut failures = 0;
    for s in scenes {
        let e = |x: &str| format!("scenes/{}/{x}", s.name);
        let off = s.offset;
        rec.log_static(
            format!("scenes/{}", s.name),
            &rerun::Transform3D::from_translation([off[0] as f32, off[1] as f32, off[2] as f32]),
        )?;
        let mut mesh = rerun::Mesh3D::new(s.mesh.positions.iter().copied())
            .with_triangle_indices(s.mesh.triangles.iter().copied().map(rerun::TriangleIndices::from));
        if let Some(c) = &s.mesh.vertex_colors {
            mesh = mesh.with_vertex_colors(c.iter().map(|c| rerun::Color::from_rgb(c[0], c[1], c[2])));
        }
        rec.log_static(e("mesh"), &mesh)?;
        // The scene's name on its own floor near the front (the eye looks from the south; above
        // the scene it covered the scene behind). Objects' names would crowd a whole dataset.
        if let Some((lo, hi)) = s.mesh.bounds() {
            let mid = [(lo[0] + hi[0]) / 2.0, lo[1] + 0.15 * (hi[1] - lo[1]), 0.02];
            rec.log_static(e("name"), &rerun::Points3D::new([mid]).with_radii([0.01]).with_labels([s.name.clone()]))?;
        }
        // Object geometry is drawn in the scene's own frame (the transform above moves it).
        let zero = [0.0; 3];
        for o in &s.objects {
            let ob = o.obj;
            let color = state_color(o);
            let ring: Vec<[f32; 3]> = [0, 1, 2, 3, 0].iter().map(|&i| at(&ob.face[i], zero)).collect();
            rec.log_static(
                e(&format!("objects/{}/face", ob.id)),
                &rerun::LineStrips3D::new([ring]).with_colors([color]).with_radii([0.012]),
            )?;
            rec.log_static(
                e(&format!("objects/{}/handle", ob.id)),
                &rerun::Points3D::new([at(&ob.handle.point, zero)]).with_colors([color]).with_radii([0.03]),
            )?;
            if let Some(ax) = ob.axis.as_ref() {
                let d = ax.direction.into_inner() * 0.5;
                rec.log_static(
                    e(&format!("objects/{}/axis", ob.id)),
                    &rerun::Arrows3D::from_vectors([[d.x as f32, d.y as f32, d.z as f32]])
                        .with_origins([at(&ax.origin, zero)])
                        .with_colors([[60, 120, 255, 255]]),
                )?;
            }
            for c in o.checks.iter().filter(|c| c.verdict == Verdict::Fail) {
                failures += 1;
                let marker = match c.location {
                    Some(p) => {
                        rec.log_static(
                            e(&format!("objects/{}/quality/{}", ob.id, c.name)),
                            &rerun::Points3D::new([[p[0] as f32, p[1] as f32, p[2] as f32]])
                                .with_colors([QUALITY])
                                .with_radii([0.05])
                                .with_labels([c.name]),
                        )?;
                        format!("`{}`", e(&format!("objects/{}/quality/{}", ob.id, c.name)))
                    }
                    None => "—".into(),
                };
                table.push_str(&format!(
                    "| {} | {} | {} | {:.3} {} | {} | {marker} |\n",
                    s.name,
                    ob.id,
                    c.name,
                    c.value,
                    c.unit,
                    c.detail.replace('|', "/")
                ));
            }
        }
    }
    if failures == 0 {
        table.push_str("| — | — | none failed | | | |\n");
    }
    rec.log_static("quality", &rerun::TextDocument::from_markdown(table))?;

    // Per type: objects solved / unsolved / unlabelled, and the candidates' results, as tables
    // that name their categories (a bar chart's axis would only number them).
    let all: Vec<&OverviewObject> = scenes.iter().flat_map(|s| &s.objects).collect();
    let states = [ObjectState::Solved, ObjectState::Unsolved, ObjectState::Unlabelled];
    let mut objects = String::from("| type | solved | unsolved | unlabelled |\n|---|---|---|---|\n");
    let mut per_type: Vec<(crate::object::Family, BTreeMap<&str, usize>)> = Vec::new();
    for f in crate::object::Family::ALL {
        let of: Vec<&&OverviewObject> = all.iter().filter(|o| o.obj.articulation.family() == f).collect();
        if of.is_empty() {
            continue;
        }
        let [solved, unsolved, unlabelled] = states.map(|st| of.iter().filter(|o| o.state == st).count());
        objects.push_str(&format!("| {f} | {solved} | {unsolved} | {unlabelled} |\n"));
        let mut reasons: BTreeMap<&str, usize> = BTreeMap::new();
        for o in &of {
            for (r, n) in &o.reasons {
                *reasons.entry(r.as_str()).or_default() += n;
            }
        }
        per_type.push((f, reasons));
    }
    rec.log_static("charts/objects", &rerun::TextDocument::from_markdown(objects))?;
    // Candidates: a row per result, a column per type.
    let names: std::collections::BTreeSet<&str> = per_type.iter().flat_map(|(_, r)| r.keys().copied()).collect();
    let mut candidates = format!(
        "| result | {} |\n|---|{}\n",
        per_type.iter().map(|(f, _)| f.to_string()).collect::<Vec<_>>().join(" | "),
        "---|".repeat(per_type.len())
    );
    for n in &names {
        let row: Vec<String> = per_type.iter().map(|(_, r)| r.get(n).copied().unwrap_or(0).to_string()).collect();
        candidates.push_str(&format!("| {n} | {} |\n", row.join(" | ")));
    }
    if names.is_empty() {
        candidates.push_str("| (no labels) |\n");
    }
    rec.log_static("charts/candidates", &rerun::TextDocument::from_markdown(candidates))?;
    Ok(())
}

/// The overview's layout: the scenes in 3D; the tables of objects and results per type; the
/// quality table.
pub(super) fn overview_layout(
    scenes: &[OverviewScene],
) -> (rerun::blueprint::ContainerLike, Option<(String, super::EyeControls3D)>) {
    use rerun::blueprint::{Horizontal, Spatial3DView, TextDocumentView, Vertical};
    let view3d: rerun::blueprint::ContainerLike = Spatial3DView::new("dataset").with_origin("scenes").into();
    let eye = match &view3d {
        rerun::blueprint::ContainerLike::View(v) => eye_over(scenes).map(|e| (v.blueprint_path().to_string(), e)),
        _ => None,
    };
    let root = Horizontal::new([
        view3d,
        Vertical::new([
            TextDocumentView::new("objects per type").with_origin("charts/objects").into(),
            TextDocumentView::new("candidates per type").with_origin("charts/candidates").into(),
            TextDocumentView::new("quality-check failures").with_origin("quality").into(),
        ])
        .with_row_shares([0.3, 0.4, 0.3])
        .into(),
    ])
    .with_column_shares([0.62, 0.38])
    .into();
    (root, eye)
}

/// An eye above the middle of all scenes, looking down at them from the south at about 50°.
fn eye_over(scenes: &[OverviewScene]) -> Option<super::EyeControls3D> {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for s in scenes {
        let (a, b) = s.mesh.bounds()?;
        for k in 0..2 {
            lo[k] = lo[k].min(a[k] as f64 + s.offset[k]);
            hi[k] = hi[k].max(b[k] as f64 + s.offset[k]);
        }
    }
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let size = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    Some(
        super::EyeControls3D::new()
            .with_kind(rerun::blueprint::components::Eye3DKind::Orbital)
            .with_position([c[0] as f32, (c[1] - 0.75 * size) as f32, (0.9 * size) as f32])
            .with_look_target([c[0] as f32, c[1] as f32, 0.0])
            .with_eye_up([0.0, 0.0, 1.0]),
    )
}

//! `mpao inspect`: a recording of one object — scene, object, quality report, heat maps of all
//! candidates and an animated plan (the chosen candidate, or the best). Also the shared step of
//! `demo` and `failures`: label an object and decode the candidates worth showing.

use super::Decode;
use mpao::feasibility::{Outcome, Plan, RobotAtHeight};
use mpao::io::object::load_object;
use mpao::io::scene_mesh::load_scene;
use mpao::labels::label_all;
use mpao::object::ArticulatedObject;
use mpao::object::articulation::Articulation;
use mpao::quality::Check;
use mpao::record::{Inspection, SearchTrace, Sink, Tab, send_recording};
use mpao::scene::Scene;
use mpao::{Error, Result};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    /// Candidate to animate (None: the best).
    pub candidate: Option<usize>,
    /// (height, arm configuration) whose scores colour the base-grid tiles (None: the plan's).
    pub tiles: Option<(usize, usize)>,
    pub sink: Sink,
    pub decode: Decode,
    /// A scorer whose heat maps go beside the ground truth's (`--scorer`).
    pub scorer: Option<super::search::ScorerSpec>,
    /// A camera (views file, index) whose view replaces view 0, and a 2D annotation drawn on it
    /// with the object's reprojection.
    pub view: Option<(PathBuf, usize)>,
    pub annotation: Option<PathBuf>,
}

/// One object's inspection data: labels, checks and chosen plans, ready to record.
pub struct Inspected<'a> {
    pub obj: ArticulatedObject,
    pub scene: &'a Scene,
    pub art: Articulation,
    pub checks: Vec<Check>,
    pub labels: Vec<Outcome>,
    pub plans: Vec<Plan>,
    /// View 0 of the object (what the learned scorer sees).
    pub view: mpao::render::View,
    /// Depth obstacles (voxel centres, side) when plans were checked against them.
    pub depth: Option<(Vec<nalgebra::Point3<f64>>, f64)>,
}

/// Where one plan goes in a recording: tab name (None: no tabs), entity prefix, title.
pub struct Place {
    pub name: Option<String>,
    pub prefix: String,
    pub title: String,
}

impl Inspected<'_> {
    /// The recording's view of plan `k`.
    pub fn tab<'b>(
        &'b self,
        k: usize,
        place: Place,
        robots: &'b [RobotAtHeight],
        d: &'b Decode,
        tiles: Option<(usize, usize)>,
    ) -> Tab<'b> {
        let p = &self.plans[k];
        let Place { name, prefix, title } = place;
        Tab {
            name,
            prefix,
            inspection: Inspection {
                title,
                scene: &self.scene.mesh,
                obj: &self.obj,
                art: &self.art,
                checks: &self.checks,
                grid: &d.grid,
                arms: d.arms.len(),
                labels: &self.labels,
                plan: Some((p, &robots[p.candidate.height].robot)),
                tiles,
                path_tolerance: (d.opts.path_translation, d.opts.path_rotation),
                search: None,
                view: Some(&self.view),
                obstacles: self.depth.as_ref().map(|(c, v)| (c.as_slice(), *v)),
                annotation: None,
            },
        }
    }
}

/// Labels an object and decodes the candidates `pick` chooses from the labels.
pub fn inspect_object<'a>(
    obj: ArticulatedObject,
    scene: &'a Scene,
    robots: &[RobotAtHeight],
    d: &Decode,
    pick: &dyn Fn(&[Outcome]) -> Vec<usize>,
) -> Result<Inspected<'a>> {
    // A scene that cannot lose the part is bad geometry; callers that know its file name it.
    let stat =
        scene.without_part(&obj).map_err(|e| Error::geometry(format!("scene without {}", obj.id), e.to_string()))?;
    let checks = mpao::quality::check_object(&obj, scene, &stat);
    let obstacles = d.obstacles(scene, &stat, &obj)?;
    let depth = obstacles.depth_centres();
    let checker = d.checker(&obj, &obstacles, robots)?;
    let labels = label_all(&checker);
    let plans = pick(&labels).into_iter().map(|i| checker.decode_full(i)).collect();
    let art = checker.art.clone();
    drop(checker);
    let (_, view) = mpao::render::render_view(scene, &obj, 0, 0, mpao::render::DEFAULT_SIZE);
    drop(obstacles);
    Ok(Inspected { obj, scene, art, checks, labels, plans, view, depth })
}

/// The first feasible candidate, else the failure that got furthest.
pub fn best_candidate(labels: &[Outcome]) -> usize {
    labels.iter().position(|o| o.success).unwrap_or_else(|| nearest_failures(labels, 1)[0])
}

/// Failed candidates that got furthest (largest part of the trajectory done), best first.
pub fn nearest_failures(labels: &[Outcome], n: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..labels.len()).filter(|&i| !labels[i].success).collect();
    idx.sort_by(|&a, &b| labels[b].progress.total_cmp(&labels[a].progress).then(a.cmp(&b)));
    idx.truncate(n);
    idx
}

pub fn run(c: &Config) -> Result<i32> {
    let t = Instant::now();
    let d = &c.decode;
    if let Some((h, a)) = c.tiles
        && (h >= d.grid.heights.len() || a >= d.arms.len())
    {
        return Err(Error::usage(format!(
            "--tiles {h},{a}: height index 0..{} and arm configuration 0..{}",
            d.grid.heights.len() - 1,
            d.arms.len() - 1
        )));
    }
    if let Some(k) = c.candidate
        && k >= d.grid.count(d.arms.len())
    {
        return Err(Error::usage(format!("--candidate {k}: there are {} candidates", d.grid.count(d.arms.len()))));
    }
    let obj = load_object(&c.object)?;
    let (sc, _) = load_scene(&c.scene, d.up)?;
    let robots = d.robots()?;
    let mut x = inspect_object(obj, &sc, &robots, d, &|l| vec![c.candidate.unwrap_or_else(|| best_candidate(l))])
        .map_err(|e| e.in_file(&c.scene))?;
    let scored = match &c.scorer {
        Some(super::search::ScorerSpec::Grid(s)) => {
            let input = mpao::search::ScoreInput {
                obj: &x.obj,
                scene: x.scene,
                grid: &d.grid,
                arm_configs: &d.arms,
                labels: Some(&x.labels),
            };
            Some((s.name(), s.score(&input)?))
        }
        Some(super::search::ScorerSpec::IkInit { .. }) => {
            return Err(Error::usage("--scorer ik-init makes its own candidates: it has no map over the grid"));
        }
        None => None,
    };
    // With a scorer, its search plays back on the `try` timeline, and the plan it found is the
    // one shown (unless --candidate names another).
    let searched = match &scored {
        Some((_, scores)) => {
            let stat =
                x.scene.without_part(&x.obj).map_err(|e| Error::geometry("scene without the part", e.to_string()))?;
            let obstacles = d.obstacles(x.scene, &stat, &x.obj)?;
            let checker = d.checker(&x.obj, &obstacles, &robots)?;
            let r = mpao::search::search(&checker, scores, scores.len());
            let found = r.found.and_then(|k| r.tries[k].index).filter(|_| c.candidate.is_none());
            let plan = found.map(|i| checker.decode_full(i));
            drop(checker);
            if let Some(p) = plan {
                x.plans[0] = p;
            }
            Some(r)
        }
        None => None,
    };
    if let Some((file, index)) = &c.view {
        let (cam, _) = mpao::io::annotation::load_camera(file, *index)?;
        x.view = mpao::render::render(x.scene, &cam, &mpao::render::marker_point(&x.obj));
    }
    let overlay = match &c.annotation {
        Some(p) => {
            let a = mpao::io::annotation::load_annotation(p)?;
            let cam = &x.view.camera;
            if (a.width, a.height) != (cam.width, cam.height) {
                return Err(Error::invalid(
                    p,
                    "width",
                    format!("annotated on {} × {} px, the view is {} × {}", a.width, a.height, cam.width, cam.height),
                ));
            }
            Some(mpao::record::AnnotationOverlay {
                clicked: (a.part.face, a.part.handle),
                reprojected: mpao::lift::project_annotation(cam, &x.obj),
            })
        }
        None => None,
    };
    let place = Place { name: None, prefix: String::new(), title: x.obj.id.clone() };
    let mut tab = x.tab(0, place, &robots, d, c.tiles);
    tab.inspection.annotation = overlay;
    if let (Some((name, scores)), Some(r)) = (&scored, &searched) {
        tab.inspection.search = Some(SearchTrace {
            scorer: name.clone(),
            scores: Some(scores),
            tries: &r.tries,
            found: r.found,
            robots: robots.iter().map(|rh| &rh.robot).collect(),
            seconds: r.seconds,
        });
        let what = match r.tries_to_success() {
            Some(k) => format!("found a feasible plan after {k} tries"),
            None => format!("no feasible plan in {} tries", r.tries.len()),
        };
        let _ =
            writeln!(super::report_stream(&c.sink), "{}: search with {name}: {what} ({:.2} s)", x.obj.id, r.seconds);
    }
    let size = send_recording(&c.sink, &x.obj.id, &[tab])?;
    let p = &x.plans[0];
    let _ = writeln!(
        super::report_stream(&c.sink),
        "{}: candidate {} {} ({} steps, {} of {} candidates feasible) in {:.1} s; {}",
        x.obj.id,
        p.candidate.index,
        p.outcome.reason_name(),
        p.steps.len(),
        x.labels.iter().filter(|o| o.success).count(),
        x.labels.len(),
        t.elapsed().as_secs_f64(),
        super::sent(&c.sink, size)
    );
    Ok(0)
}

//! One object inspected: labelled, the plans worth showing decoded, its view rendered, and the
//! recording `mpao inspect` (and `mpao.record` in Python) writes of it. Also the shared step of
//! `demo` and `failures`: label an object and decode the candidates a rule picks.

use crate::feasibility::{Outcome, Plan, RobotAtHeight, checker_for};
use crate::object::ArticulatedObject;
use crate::object::articulation::Articulation;
use crate::pipeline::Decode;
use crate::quality::Check;
use crate::record::{AnnotationOverlay, EnvironmentDrawing, Inspection, SearchTrace, Sink, Tab, send_recording};
use crate::scene::Scene;
use crate::search::{Scorer, SearchResult};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// One object's inspection data: labels, checks and chosen plans, ready to record.
pub struct Inspected<'a> {
    pub obj: ArticulatedObject,
    pub scene: &'a Scene,
    /// The part's articulation with each grasp of the handle (`Decode::grasps` of them).
    pub arts: Vec<Articulation>,
    pub checks: Vec<Check>,
    pub labels: Vec<Outcome>,
    pub plans: Vec<Plan>,
    /// View 0 of the object (what the learned scorer sees).
    pub view: crate::render::View,
    /// Depth obstacles (voxel centres, side) when plans were checked against them.
    pub depth: Option<crate::depth::DepthDrawing>,
    /// The imported environment the scene came from (`io::environment`), when there is one.
    pub environment: Option<crate::environment::WorldEnvironment>,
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
                art: &self.arts[p.candidate.grasp.min(self.arts.len() - 1)],
                checks: &self.checks,
                grid: &d.grid,
                arms: d.arms.len(),
                labels: &self.labels,
                plan: Some((p, &robots[p.candidate.height].robot)),
                tiles,
                path_tolerance: (d.opts.path_translation, d.opts.path_rotation),
                search: None,
                view: Some(&self.view),
                obstacles: self.depth.as_ref(),
                annotation: None,
                environment: self
                    .environment
                    .as_ref()
                    .and_then(|env| env.object(&self.obj.id).map(|object| EnvironmentDrawing { env, object })),
            },
        }
    }
}

/// Labels an object and decodes the candidates `pick` chooses from the labels; `Inspected::tab`
/// is what a recording shows of each.
///
/// ```
/// use mpao::inspect::{Place, best_candidate, inspect_object};
/// use mpao::pipeline::{Decode, Decoder};
/// let kitchen = mpao::generate::generate_scene_with(mpao::generate::DEFAULT_SEED, 0, Default::default());
/// let scene = mpao::scene::Scene::new(kitchen.mesh).unwrap();
/// let obj = kitchen.objects.into_iter().find(|o| o.id == "kitchen_000_04_drawer").unwrap();
/// let d = Decode::preset(Decoder::Dense);
/// let robots = d.robots().unwrap();
/// let seen = inspect_object(obj, &scene, &robots, &d, &|labels| vec![best_candidate(labels)]).unwrap();
/// assert!(seen.plans[0].outcome.success);
/// let place = Place { name: None, prefix: "drawer".into(), title: "kitchen_000_04_drawer".into() };
/// let dir = tempfile::tempdir().unwrap();
/// let rrd = dir.path().join("drawer.rrd");
/// let bytes = mpao::record::write_recording(&rrd, "drawer", &[seen.tab(0, place, &robots, &d, None)]).unwrap();
/// assert_eq!(bytes, std::fs::metadata(&rrd).unwrap().len());
/// ```
pub fn inspect_object<'a>(
    obj: ArticulatedObject,
    scene: &'a Scene,
    robots: &[RobotAtHeight],
    d: &Decode,
    pick: &dyn Fn(&[Outcome]) -> Vec<usize>,
) -> Result<Inspected<'a>> {
    inspect_object_within(obj, scene, robots, d, pick, None)
}

/// `inspect_object`, given up with `Error::TimedOut` when its labelling runs past `limit`.
pub fn inspect_object_within<'a>(
    obj: ArticulatedObject,
    scene: &'a Scene,
    robots: &[RobotAtHeight],
    d: &Decode,
    pick: &dyn Fn(&[Outcome]) -> Vec<usize>,
    limit: Option<std::time::Duration>,
) -> Result<Inspected<'a>> {
    let deadline = limit.map(crate::error::Deadline::after);
    // A scene that cannot lose the part is bad geometry; callers that know its file name it.
    // The whole scene's BVH (its checks and view) is built on the other core meanwhile.
    let (stat, _) = rayon::join(|| scene.without_part(&obj), || scene.collision());
    let stat = stat.map_err(|e| Error::geometry(format!("scene without {}", obj.id), e.to_string()))?;
    let checks = crate::quality::check_object(&obj, scene, &stat);
    let obstacles = d.obstacles(scene, &stat, &obj)?;
    let depth = obstacles.depth_centres();
    let checkers = d.checkers(&obj, &obstacles, robots)?;
    let labels = crate::labels::label_grasps_within(&checkers, deadline, &obj.id)?;
    let plans = pick(&labels).into_iter().map(|i| checker_for(&checkers, i).decode_full(i)).collect();
    let arts = checkers.iter().map(|c| c.art.clone()).collect();
    drop(checkers);
    let (_, view) = crate::render::render_view(scene, &obj, 0, 0, crate::render::DEFAULT_SIZE);
    drop(obstacles);
    Ok(Inspected { obj, scene, arts, checks, labels, plans, view, depth, environment: None })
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

/// What an inspection shows besides the scene, the object and its labels.
#[derive(Default)]
pub struct InspectOptions {
    /// Candidate to animate (None: the best, or the one a scorer's search found).
    pub candidate: Option<usize>,
    /// (height, arm configuration) whose scores colour the base-grid tiles (None: the plan's).
    pub tiles: Option<(usize, usize)>,
    /// A scorer of Θ whose heat maps go beside the ground truth's; its search plays back on the
    /// `try` timeline.
    pub scorer: Option<Box<dyn Scorer>>,
    /// A camera (views file, index) whose view replaces view 0 — the image it names, else the
    /// scene rendered through it — and is what image scorers look at; and a 2D annotation drawn
    /// on it with the object's reprojection.
    pub view: Option<(PathBuf, usize)>,
    pub annotation: Option<PathBuf>,
}

impl InspectOptions {
    /// The candidate and tiles named exist in `d`'s grid.
    pub fn check(&self, d: &Decode) -> Result<()> {
        if let Some((h, a)) = self.tiles.filter(|&(h, a)| h >= d.grid.heights.len() || a >= d.arms.len()) {
            return Err(Error::flag(format!(
                "--tiles {h},{a}: height index 0..{} and arm configuration 0..{}",
                d.grid.heights.len() - 1,
                d.arms.len() - 1
            )));
        }
        let n = d.count();
        if let Some(k) = self.candidate.filter(|&k| k >= n) {
            let grasps =
                if d.grasps > 1 { format!(" ({} grasps × {})", d.grasps, n / d.grasps) } else { String::new() };
            return Err(Error::flag(format!("--candidate {k}: there are {n} candidates{grasps}")));
        }
        Ok(())
    }
}

/// `HEIGHT,ARM` indices (`--tiles`).
pub fn parse_tiles(t: &str) -> Result<(usize, usize)> {
    let bad = || Error::flag(format!("--tiles {t}: expected HEIGHT,ARM indices"));
    let v: Vec<usize> = t.split(',').map(|x| x.trim().parse().map_err(|_| bad())).collect::<Result<_>>()?;
    let [h, a] = v[..] else { return Err(bad()) };
    Ok((h, a))
}

/// What an inspection found and where its recording went.
#[derive(Debug, Clone)]
pub struct InspectReport {
    pub object: String,
    /// The plan shown: candidate index, outcome, interpolated states.
    pub candidate: usize,
    /// Its grasp of the handle: index and name (`object::grasp`).
    pub grasp: String,
    pub reason: String,
    pub steps: usize,
    pub feasible: usize,
    pub candidates: usize,
    /// The scorer's search: name, tries to the first feasible plan (None: none in all tries),
    /// tries made, seconds.
    pub search: Option<(String, Option<usize>, usize, f64)>,
    /// The recording's size, when it went to a file.
    pub size: Option<u64>,
}

/// Labels `obj` in `scene` (read from `scene_file`, named in errors), decodes the plan to show,
/// and sends the inspection's recording to `sink`.
pub fn record_inspection(
    obj: ArticulatedObject,
    scene: &Scene,
    scene_file: &Path,
    d: &Decode,
    o: &InspectOptions,
    sink: &Sink,
) -> Result<InspectReport> {
    let robots = d.robots()?;
    // Read before labelling, so a broken file fails at once.
    let environment = crate::io::environment::load_environment(scene_file)?;
    let mut x = inspect_object(obj, scene, &robots, d, &|l| vec![o.candidate.unwrap_or_else(|| best_candidate(l))])
        .map_err(|e| e.in_file(scene_file))?;
    x.environment = environment;
    // With a scorer, its search plays back on the `try` timeline, and the plan it found is the
    // one shown (unless a candidate is named).
    // A given view is shown, and image scorers look at it: the image it names, else the scene
    // rendered through its camera.
    if let Some((file, index)) = &o.view {
        x.view = match crate::io::annotation::load_image(file, *index)? {
            (_, Some(image)) => image,
            (cam, None) => crate::render::render(x.scene, &cam, &crate::render::marker_point(&x.obj)),
        };
    }
    let searched = match &o.scorer {
        Some(s) => Some(scorer_search(&mut x, s.as_ref(), &robots, d, o.candidate.is_none(), o.view.is_some())?),
        None => None,
    };
    let overlay = o.annotation.as_deref().map(|p| annotation_overlay(p, &x)).transpose()?;
    let place = Place { name: None, prefix: String::new(), title: x.obj.id.clone() };
    let mut tab = x.tab(0, place, &robots, d, o.tiles);
    tab.inspection.annotation = overlay;
    if let Some((name, scores, r)) = &searched {
        tab.inspection.search = Some(SearchTrace {
            scorer: name.clone(),
            scores: Some(scores),
            tries: &r.tries,
            found: r.found,
            robots: robots.iter().map(|rh| &rh.robot).collect(),
            seconds: r.seconds,
        });
    }
    let size = send_recording(sink, &x.obj.id, &[tab])?;
    let p = &x.plans[0];
    Ok(InspectReport {
        object: x.obj.id.clone(),
        candidate: p.candidate.index,
        grasp: format!("{}, {}", p.candidate.grasp, crate::object::grasp::GRASP_NAMES[p.candidate.grasp]),
        reason: p.outcome.reason_name().to_string(),
        steps: p.steps.len(),
        feasible: x.labels.iter().filter(|o| o.success).count(),
        candidates: x.labels.len(),
        search: searched.map(|(name, _, r)| (name, r.tries_to_success(), r.tries.len(), r.seconds)),
        size,
    })
}

/// The scorer's scores of the inspected object and its search through them; the plan it found
/// replaces the one shown when `show_found`. Image scorers look at the view shown when
/// `given_view`, else at view 0.
fn scorer_search(
    x: &mut Inspected,
    s: &dyn Scorer,
    robots: &[RobotAtHeight],
    d: &Decode,
    show_found: bool,
    given_view: bool,
) -> Result<(String, Vec<f64>, SearchResult)> {
    let input = crate::search::ScoreInput {
        obj: &x.obj,
        scene: x.scene,
        grid: &d.grid,
        arm_configs: &d.arms,
        labels: Some(&x.labels),
        view: if given_view { crate::render::ImageSource::Given(&x.view) } else { Default::default() },
    };
    let scores = s.score(&input)?;
    let stat = x.scene.without_part(&x.obj).map_err(|e| Error::geometry("scene without the part", e.to_string()))?;
    let obstacles = d.obstacles(x.scene, &stat, &x.obj)?;
    let checkers = d.checkers(&x.obj, &obstacles, robots)?;
    let r = crate::search::search_grasps(&checkers, &scores, d.count())?;
    let found = r.found.and_then(|k| r.tries[k].index).filter(|_| show_found);
    let plan = found.map(|i| checker_for(&checkers, i).decode_full(i));
    drop(checkers);
    if let Some(p) = plan {
        x.plans[0] = p;
    }
    Ok((s.name(), scores, r))
}

/// A 2D annotation drawn on the inspected view, with the object projected back into it.
fn annotation_overlay(p: &Path, x: &Inspected) -> Result<AnnotationOverlay> {
    let a = crate::io::annotation::load_annotation(p)?;
    let cam = &x.view.camera;
    if (a.width, a.height) != (cam.width, cam.height) {
        return Err(Error::invalid(
            p,
            "width",
            format!("annotated on {} × {} px, the view is {} × {}", a.width, a.height, cam.width, cam.height),
        ));
    }
    Ok(AnnotationOverlay {
        clicked: (a.part.face, a.part.handle),
        reprojected: crate::lift::project_annotation(cam, &x.obj),
    })
}

//! `mpao inspect`: a recording of one object — scene, object, quality report, heat maps of all
//! candidates and an animated plan (the chosen candidate, or the best). Also the shared step of
//! `demo` and `failures`: label an object and decode the candidates worth showing.

use super::args::{DecodeArgs, LiveArgs, ObjectFiles};
use mpao::feasibility::{Outcome, Plan, RobotAtHeight};
use mpao::io::object::load_object;
use mpao::io::scene_mesh::load_scene;
use mpao::labels::label_all;
use mpao::object::ArticulatedObject;
use mpao::object::articulation::Articulation;
use mpao::pipeline::Decode;
use mpao::quality::Check;
use mpao::record::{AnnotationOverlay, Inspection, SearchTrace, Sink, Tab, send_recording};
use mpao::scene::Scene;
use mpao::search::{Scorer, SearchResult};
use mpao::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    files: ObjectFiles,
    /// Candidate to animate (default: the first feasible, else the failure nearest to success).
    #[arg(long)]
    candidate: Option<usize>,
    /// Colour the base-grid tiles for this column-height index and arm configuration,
    /// e.g. 1,4 (default: the plan's).
    #[arg(long, value_name = "HEIGHT,ARM")]
    tiles: Option<String>,
    /// Heat maps of this scorer beside the ground truth's: random[:SEED], prior:FILE,
    /// onnx[:MODEL.onnx] (the learned scorer; default: the shipped model).
    #[arg(long)]
    scorer: Option<String>,
    /// The recording file (or stream it live: --connect, --spawn, --stdout).
    #[arg(short, long, visible_alias = "save")]
    out: Option<PathBuf>,
    #[command(flatten)]
    live: LiveArgs,
    /// Show this camera's view (a `mpao.views` file, view --view-index, or one camera)
    /// instead of view 0.
    #[arg(long)]
    view: Option<PathBuf>,
    #[arg(long, default_value_t = 0, requires = "view")]
    view_index: usize,
    /// A 2D annotation (`mpao.annotation`) drawn on the view with the object projected back.
    #[arg(long)]
    annotation: Option<PathBuf>,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let sink = self.live.required(self.out, "inspect")?;
        let decode = self.decode.config()?;
        let tiles = match &self.tiles {
            Some(t) => {
                let bad = || Error::flag(format!("--tiles {t}: expected HEIGHT,ARM indices"));
                let v: Vec<usize> = t.split(',').map(|x| x.trim().parse().map_err(|_| bad())).collect::<Result<_>>()?;
                let [h, a] = v[..] else { return Err(bad()) };
                if h >= decode.grid.heights.len() || a >= decode.arms.len() {
                    return Err(Error::flag(format!(
                        "--tiles {h},{a}: height index 0..{} and arm configuration 0..{}",
                        decode.grid.heights.len() - 1,
                        decode.arms.len() - 1
                    )));
                }
                Some((h, a))
            }
            None => None,
        };
        let n = decode.grid.count(decode.arms.len());
        if let Some(k) = self.candidate.filter(|&k| k >= n) {
            return Err(Error::flag(format!("--candidate {k}: there are {n} candidates")));
        }
        let scorer = match self.scorer.as_deref().map(mpao::io::scorer::parse_scorer).transpose()? {
            Some(mpao::search::ScorerSpec::Grid(s)) => Some(s),
            Some(mpao::search::ScorerSpec::IkInit { .. }) => {
                return Err(Error::flag("--scorer ik-init makes its own candidates: it has no map over the grid"));
            }
            None => None,
        };
        Ok(Config {
            scene: self.files.scene,
            object: self.files.object,
            candidate: self.candidate,
            tiles,
            sink,
            decode,
            scorer,
            view: self.view.map(|v| (v, self.view_index)),
            annotation: self.annotation,
        })
    }
}

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    /// Candidate to animate (None: the best).
    pub candidate: Option<usize>,
    /// (height, arm configuration) whose scores colour the base-grid tiles (None: the plan's).
    pub tiles: Option<(usize, usize)>,
    pub sink: Sink,
    pub decode: Decode,
    /// A scorer of Θ whose heat maps go beside the ground truth's (`--scorer`).
    pub scorer: Option<Box<dyn Scorer>>,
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
    let obj = load_object(&c.object)?;
    let (sc, _) = load_scene(&c.scene, d.up)?;
    let robots = d.robots()?;
    let mut x = inspect_object(obj, &sc, &robots, d, &|l| vec![c.candidate.unwrap_or_else(|| best_candidate(l))])
        .map_err(|e| e.in_file(&c.scene))?;
    // With a scorer, its search plays back on the `try` timeline, and the plan it found is the
    // one shown (unless --candidate names another).
    let searched = match &c.scorer {
        Some(s) => Some(scorer_search(&mut x, s.as_ref(), &robots, d, c.candidate.is_none())?),
        None => None,
    };
    if let Some((file, index)) = &c.view {
        let (cam, _) = mpao::io::annotation::load_camera(file, *index)?;
        x.view = mpao::render::render(x.scene, &cam, &mpao::render::marker_point(&x.obj));
    }
    let overlay = c.annotation.as_deref().map(|p| annotation_overlay(p, &x)).transpose()?;
    let place = Place { name: None, prefix: String::new(), title: x.obj.id.clone() };
    let mut tab = x.tab(0, place, &robots, d, c.tiles);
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

/// The scorer's scores of the inspected object and its search through them; the plan it found
/// replaces the one shown when `show_found`.
fn scorer_search(
    x: &mut Inspected,
    s: &dyn Scorer,
    robots: &[RobotAtHeight],
    d: &Decode,
    show_found: bool,
) -> Result<(String, Vec<f64>, SearchResult)> {
    let input = mpao::search::ScoreInput {
        obj: &x.obj,
        scene: x.scene,
        grid: &d.grid,
        arm_configs: &d.arms,
        labels: Some(&x.labels),
    };
    let scores = s.score(&input)?;
    let stat = x.scene.without_part(&x.obj).map_err(|e| Error::geometry("scene without the part", e.to_string()))?;
    let obstacles = d.obstacles(x.scene, &stat, &x.obj)?;
    let checker = d.checker(&x.obj, &obstacles, robots)?;
    let r = mpao::search::search(&checker, &scores, scores.len());
    let found = r.found.and_then(|k| r.tries[k].index).filter(|_| show_found);
    let plan = found.map(|i| checker.decode_full(i));
    drop(checker);
    if let Some(p) = plan {
        x.plans[0] = p;
    }
    Ok((s.name(), scores, r))
}

/// A 2D annotation drawn on the inspected view, with the object projected back into it.
fn annotation_overlay(p: &Path, x: &Inspected) -> Result<AnnotationOverlay> {
    let a = mpao::io::annotation::load_annotation(p)?;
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
        reprojected: mpao::lift::project_annotation(cam, &x.obj),
    })
}

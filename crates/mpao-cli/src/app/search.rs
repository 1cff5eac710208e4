//! `mpao search`: decode one object's candidates in a scorer's order until the first feasible
//! plan; print the tries, write the plan and a recording that plays the search back.

use mpao::args::{BudgetArgs, DecodeArgs, GivenViewArgs, GraspArgs, LiveArgs, ObjectFiles};
use mpao::feasibility::{Outcome, Plan, checker_for};
use mpao::labels::LabelFile;
use mpao::pipeline::{Decode, prepare, search_plan_file, shown_plan};
use mpao::problem::Problem;
use mpao::record::{Inspection, SearchTrace, Tab, send_recording};
use mpao::search::{Budget, ScorerSpec, SearchRun, reason_counts, run_search_grasps};
use mpao::{Exit, Result};
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    files: ObjectFiles,
    /// random[:SEED], prior:FILE, labels, ik-init[:SEED], onnx[:MODEL.onnx] (the learned scorer;
    /// default: the shipped model), blend[:PRIOR.json[,W[,MODEL.onnx]]] (the learned scorer
    /// anchored to a prior; default: the shipped model and its training prior),
    /// imitation[:MODEL.onnx] (the pure-learning baseline).
    #[arg(long)]
    scorer: String,
    #[command(flatten)]
    budget: BudgetArgs,
    /// The object's labels file: heat maps beside the scorer's (and the labels scorer's input).
    #[arg(long)]
    labels: Option<PathBuf>,
    /// Write the plan found (mpao.plan; if none, the try that got furthest).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write a recording that plays the search back (`try` timeline) and animates the plan.
    #[arg(short = 'o', long = "recording", visible_alias = "save")]
    recording: Option<PathBuf>,
    #[command(flatten)]
    live: LiveArgs,
    #[command(flatten)]
    view: GivenViewArgs,
    #[command(flatten)]
    grasps: GraspArgs,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let recording = self.live.sink(self.recording)?;
        let decode = Decode { grasps: self.grasps.grasps, ..self.decode.config()? };
        Ok(Config {
            scene: self.files.scene,
            object: self.files.object,
            scorer: mpao::io::scorer::parse_scorer(&self.scorer)?,
            budget: self.budget.budget(&decode),
            labels: self.labels,
            plan_out: self.out,
            recording,
            view: self.view.load()?,
            decode,
        })
    }
}

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    pub scorer: ScorerSpec,
    pub budget: Budget,
    /// Ground-truth labels of the object: the `labels` scorer's input, and heat maps beside the
    /// scorer's in the recording.
    pub labels: Option<PathBuf>,
    pub plan_out: Option<PathBuf>,
    pub recording: Option<mpao::record::Sink>,
    /// The image image scorers look at (None: view 0 rendered).
    pub view: Option<mpao::render::View>,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<Exit> {
    let d = &c.decode;
    let p = prepare(&c.scene, &c.object, d.up)?;
    let labels = c.labels.as_deref().map(|l| d.read_labels(l, &p.obj.id)).transpose()?;
    let outcomes: Option<Vec<Outcome>> = labels.map(LabelFile::into_outcomes);
    let scene = p.scene;
    let problem = Problem::new(d, &scene, p.stat, p.obj, d.robots()?.into())?;
    let checkers = problem.checkers();
    let image = c.view.as_ref().map_or_else(Default::default, mpao::render::ImageSource::Given);
    let run = run_search_grasps(&c.scorer, checkers, &scene, outcomes.as_deref(), image, c.budget)?;
    let r = &run.result;
    let name = c.scorer.name();
    let mut say = match &c.recording {
        Some(sink) => super::report_stream(sink),
        None => Box::new(std::io::stdout()),
    };
    let _ = writeln!(say, "{}", summary(&problem.obj().id, &name, r, d));
    for (k, v) in reason_counts(r) {
        let _ = writeln!(say, "  failed tries: {k:<18} {v}");
    }
    let plan = shown_plan(checkers, r);
    if let (Some(out), Some((k, plan))) = (&c.plan_out, &plan) {
        let checker = checker_for(checkers, plan.candidate.index);
        mpao::io::format::write(out, &search_plan_file(checker, d, &name, r, *k, plan))?;
        let _ = writeln!(say, "plan -> {}", out.display());
    }
    if let Some(out) = &c.recording {
        let environment = mpao::io::environment::load_environment(&c.scene)?;
        let shown =
            Shown { scene: &scene, problem: &problem, view: c.view.as_ref(), environment: environment.as_ref() };
        let size = record(out, d, &shown, &name, &run, outcomes.as_deref(), plan.as_ref().map(|(_, p)| p))?;
        let _ = writeln!(say, "{}", super::sent(out, size));
    }
    Ok(if r.found.is_some() { Exit::Ok } else { Exit::NoSolution })
}

/// The report's first lines: what the search found, after how many tries, in what time.
fn summary(id: &str, name: &str, r: &mpao::search::SearchResult, d: &Decode) -> String {
    let n = d.grid.count(d.arms.len());
    let mut s = match r.found {
        Some(k) => {
            let t = &r.tries[k];
            let grasp = |i: usize| match d.grasps {
                1 => String::new(),
                _ => format!(", grasp {} ({})", i / n, mpao::object::grasp::GRASP_NAMES[i / n]),
            };
            let what = t
                .index
                .map(|i| format!("candidate {i}{}", grasp(i)))
                .unwrap_or_else(|| "a candidate off the grid".into());
            format!("{id}: {name} found a feasible plan ({what}) after {} tries in {:.2} s", k + 1, r.seconds)
        }
        None => format!("{id}: {name}: no feasible plan in {} tries ({:.2} s)", r.tries.len(), r.seconds),
    };
    if r.ik_attempts > 0 {
        s += &format!("\n  {} IK attempts made the {} candidates", r.ik_attempts, r.tries.len());
    }
    s
}

/// What a search's recording is made of.
struct Shown<'a> {
    /// The scene with the part in place.
    scene: &'a mpao::scene::Scene,
    problem: &'a Problem,
    /// The image the scorer was given (None: view 0 rendered).
    view: Option<&'a mpao::render::View>,
    /// The imported environment the scene came from, when there is one.
    environment: Option<&'a mpao::environment::WorldEnvironment>,
}

/// The recording of a search: the `try` timeline steps through the tries, `step` animates the
/// plan shown; the view shown is the one the scorer was given (default view 0).
fn record(
    out: &mpao::record::Sink,
    d: &Decode,
    x: &Shown,
    name: &str,
    run: &SearchRun,
    labels: Option<&[Outcome]>,
    plan: Option<&Plan>,
) -> Result<Option<u64>> {
    let (obj, scene, parts) = (x.problem.obj(), x.scene, x.problem.parts());
    let r = &run.result;
    let checks = mpao::quality::check_object(obj, scene, &parts.stat);
    let view =
        x.view.cloned().unwrap_or_else(|| mpao::render::render_view(scene, obj, 0, 0, mpao::render::DEFAULT_SIZE).1);
    let depth = x.problem.depth_drawing();
    let trace = SearchTrace {
        scorer: name.to_string(),
        scores: run.scores.as_deref(),
        tries: &r.tries,
        found: r.found,
        robots: parts.robots.iter().map(|rh| &rh.robot).collect(),
        seconds: r.seconds,
    };
    let inspection = Inspection {
        title: format!("{} — search with {name}", obj.id),
        scene: &scene.mesh,
        obj,
        art: &checker_for(x.problem.checkers(), plan.map_or(0, |p| p.candidate.index)).art,
        checks: &checks,
        grid: &d.grid,
        arms: d.arms.len(),
        labels: labels.unwrap_or(&[]),
        plan: plan.map(|p| (p, &parts.robots[p.candidate.height].robot)),
        tiles: plan.map(|p| (p.candidate.height, p.candidate.arm)),
        path_tolerance: (d.opts.path_translation, d.opts.path_rotation),
        search: Some(trace),
        view: Some(&view),
        obstacles: depth.as_ref(),
        annotation: None,
        environment: x
            .environment
            .and_then(|env| env.object(&obj.id).map(|object| mpao::record::EnvironmentDrawing { env, object })),
    };
    let tab = Tab { name: None, prefix: String::new(), inspection };
    send_recording(out, &format!("{}-search", obj.id), &[tab])
}

//! `mpao._mpao`: the extension module under the `mpao` Python package (python/mpao). A thin
//! layer over the library: files are read, candidates decoded and recordings written by the
//! same calls the commands make; decode settings are the commands' own flags, parsed by the
//! same clap groups (`mpao::args`), so a bad value fails with the command line's message.
//!
//! What crosses into Python is plain: bytes (Parquet, pixels), JSON text and lists; the package
//! around it turns them into pyarrow tables, numpy arrays and dicts. Long work runs with the
//! interpreter released (`Python::detach`).

use clap::Parser;
use mpao::args::{BudgetArgs, DecodeArgs, GraspArgs};
use mpao::feasibility::Outcome;
use mpao::inspect::{InspectOptions, parse_tiles, record_inspection};
use mpao::io::format;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::object::ArticulatedObject;
use mpao::pipeline::{Dataset, Decode, plan_file, search_plan_file, shown_plan};
use mpao::record::Sink;
use mpao::scene::Scene;
use mpao::search::{ScoreInput, Scorer, ScorerSpec, run_search_grasps, score_input};
use mpao::split::Splits;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use serde_json::json;
use std::path::PathBuf;

mod checker;
use checker::PyStateChecker;

create_exception!(
    mpao,
    MpaoError,
    PyException,
    "An error of mpao, with the command line's message; `exit_code` is the command's exit code for it."
);

/// The library's error as `MpaoError`, its message as the command line prints it (after
/// "error: ") and the exit code the command would return.
fn err(e: mpao::Error) -> PyErr {
    let code = e.exit_code();
    let pe = MpaoError::new_err(e.to_string());
    Python::attach(|py| {
        let _ = pe.value(py).setattr("exit_code", code);
    });
    pe
}

type Res<T> = PyResult<T>;

fn ok<T>(r: mpao::Result<T>) -> Res<T> {
    r.map_err(err)
}

/// The decode flags of the commands (`--decoder paper`, `--obstacles depth`, …) as one checked
/// `Decode`; and the search budget flags beside them.
#[derive(Parser, Debug)]
// Negative numbers are values (as on the command line): `goal_tol_m=-1` is an invalid value.
#[command(name = "mpao", no_binary_name = true, disable_help_flag = true, allow_negative_numbers = true)]
struct Flags {
    #[command(flatten)]
    decode: DecodeArgs,
    #[command(flatten)]
    grasps: GraspArgs,
    #[command(flatten)]
    budget: BudgetArgs,
}

fn flags(argv: &[String]) -> Res<(Decode, BudgetArgs)> {
    let f = Flags::try_parse_from(argv).map_err(|e| {
        // clap's message as the CLI prints it, without "error: " and the usage lines after it,
        // naming keyword arguments as Python spells them.
        let text = e.to_string();
        let lines: Vec<&str> = text.lines().take_while(|l| !l.trim().is_empty()).collect();
        err(mpao::Error::flag(as_keywords(lines.join("\n").trim_start_matches("error: "))))
    })?;
    let d = Decode { grasps: f.grasps.grasps, ..ok(f.decode.config())? };
    Ok((d, f.budget))
}

/// clap's message about flags made from keyword arguments (`_flag_args` in `mpao/__init__.py`
/// writes `x_y=v` as `--x-y=v`), with each quoted flag as its keyword: "unexpected argument
/// '--x-y' found" reads "unexpected keyword argument 'x_y' found", "for '--x-y <X_Y>'" reads
/// "for 'x_y'".
fn as_keywords(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(i) = rest.find("'--") {
        out.push_str(&rest[..i + 1]);
        let after = &rest[i + 3..];
        // A flag where clap names one; a value that starts with "--" stays as given.
        if !["for ", "argument ", "with "].iter().any(|w| rest[..i].ends_with(w)) {
            out.push_str("--");
            rest = after;
            continue;
        }
        let end = after.find('\'').unwrap_or(after.len());
        let name = after[..end].split([' ', '=']).next().unwrap_or_default();
        out.push_str(&name.replace('-', "_"));
        rest = &after[end..];
    }
    out.push_str(rest);
    if out.starts_with("unexpected argument '") {
        out = out.replacen("unexpected argument", "unexpected keyword argument", 1);
    }
    out
}

/// A scene mesh, loaded once and shared by every call (its collision structure built on first use).
#[pyclass(frozen, name = "Scene", module = "mpao")]
struct PyScene {
    scene: Scene,
    path: PathBuf,
    up: Up,
}

#[pymethods]
impl PyScene {
    /// Loads a scene mesh (OBJ, STL, GLB/glTF); `up` is its up axis ("z", or "y" for HM3D and glTF sources).
    #[new]
    #[pyo3(signature = (path, up = "z"))]
    fn new(py: Python<'_>, path: PathBuf, up: &str) -> Res<Self> {
        let up: Up = up.parse().map_err(|e: String| err(mpao::Error::flag(format!("--up {e}"))))?;
        let scene = ok(py.detach(|| load_scene(&path, up)))?.0;
        Ok(PyScene { scene, path, up })
    }

    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    #[getter]
    fn up(&self) -> &'static str {
        match self.up {
            Up::Z => "z",
            Up::Y => "y",
        }
    }

    /// Number of triangles of the mesh.
    #[getter]
    fn triangles(&self) -> usize {
        self.scene.mesh.triangles.len()
    }

    fn __repr__(&self) -> String {
        format!("mpao.Scene('{}', {} triangles)", self.path.display(), self.triangles())
    }
}

/// An articulated object (`mpao.object` file).
#[pyclass(frozen, name = "Object", module = "mpao")]
struct PyObj {
    obj: ArticulatedObject,
    path: PathBuf,
}

#[pymethods]
impl PyObj {
    #[new]
    fn new(path: PathBuf) -> Res<Self> {
        let obj = ok(mpao::io::object::load_object(&path))?;
        Ok(PyObj { obj, path })
    }

    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    #[getter]
    fn id(&self) -> String {
        self.obj.id.clone()
    }

    /// The name of the scene it belongs to.
    #[getter]
    fn scene(&self) -> String {
        self.obj.scene.clone()
    }

    /// Category: drawer, cabinet_door, wall_cabinet, fridge, freezer, oven, dishwasher,
    /// microwave, vanity_door, toilet_lid or other.
    #[getter]
    fn category(&self) -> &'static str {
        self.obj.category.name()
    }

    /// Articulation: prismatic, vertical_hinge_left, vertical_hinge_right, down_hinge or up_hinge.
    #[getter]
    fn articulation(&self) -> &'static str {
        self.obj.articulation.name()
    }

    /// The paper's type: prismatic, vertical_hinge, down_hinge or up_hinge.
    #[getter]
    fn family(&self) -> String {
        self.obj.articulation.family().name().to_string()
    }

    /// The object as its file would write it (JSON text).
    fn to_json(&self) -> String {
        serde_json::to_string(&mpao::io::object::to_file(&self.obj)).unwrap_or_default()
    }

    fn __repr__(&self) -> String {
        format!("mpao.Object('{}', {})", self.obj.id, self.obj.articulation.family().name())
    }
}

/// A dataset (`dataset.json` or its folder).
#[pyclass(frozen, name = "Dataset", module = "mpao")]
struct PyDataset {
    ds: Dataset,
}

#[pymethods]
impl PyDataset {
    /// `path`: a `dataset.json` or its folder; none: the embedded dataset (the clone's
    /// `assets/dataset`), written once under the cache folder (`$MPAO_CACHE_DIR`, else
    /// `$XDG_CACHE_HOME/mpao` or `~/.cache/mpao`).
    #[new]
    #[pyo3(signature = (path = None))]
    fn new(py: Python<'_>, path: Option<PathBuf>) -> Res<Self> {
        ok(py.detach(|| {
            let path = match path {
                Some(p) => p,
                None => mpao::io::dataset::embedded_dataset_in(&mpao::io::dataset::default_cache_dir())?,
            };
            Ok(PyDataset { ds: Dataset::open(&path)? })
        }))
    }

    /// The folder its paths are relative to.
    #[getter]
    fn root(&self) -> PathBuf {
        self.ds.root.clone()
    }

    /// The objects of a split ("train", "val", "test" or "all"), in
    /// manifest order: (scene name, scene mesh path, object file path).
    #[pyo3(signature = (split = "all"))]
    fn objects(&self, split: &str) -> Res<Vec<(String, PathBuf, PathBuf)>> {
        let splits: Splits = split.parse().map_err(|e: String| err(mpao::Error::flag(format!("--split {e}"))))?;
        let items = ok(self.ds.objects(splits))?;
        Ok(items
            .iter()
            .map(|i| (i.scene.name.clone(), self.ds.mesh_path(i.scene), self.ds.root.join(i.object)))
            .collect())
    }
}

/// A robot as the decode flags describe it (`urdf`, `srdf`, `package_path`, `base_link`,
/// `collision_model`; none: the embedded Franka Panda), mounted at its first column height.
#[pyclass(frozen, name = "Robot", module = "mpao")]
struct PyRobot {
    robot: mpao::robot::Robot,
    flags: Vec<String>,
}

#[pymethods]
impl PyRobot {
    #[new]
    fn new(flags: Vec<String>) -> Res<Self> {
        let (d, _) = self::flags(&flags)?;
        let robots = ok(d.robots())?;
        let robot =
            robots.into_iter().next().map(|r| r.robot).ok_or_else(|| err(mpao::Error::mismatch("no column height")))?;
        Ok(PyRobot { robot, flags })
    }

    /// The decode flags it was made from.
    #[getter]
    fn flags(&self) -> Vec<String> {
        self.flags.clone()
    }

    #[getter]
    fn name(&self) -> String {
        self.robot.model.name.clone()
    }

    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.robot.kin.joints().iter().map(|j| j.name.clone()).collect()
    }

    #[getter]
    fn lower(&self) -> Vec<f64> {
        self.robot.kin.lower()
    }

    #[getter]
    fn upper(&self) -> Vec<f64> {
        self.robot.kin.upper()
    }

    #[getter]
    fn base_link(&self) -> String {
        self.robot.kin.base_name().to_string()
    }

    #[getter]
    fn tip_link(&self) -> String {
        self.robot.kin.tip_name().to_string()
    }

    /// The tip's pose in the base frame at joints `q`: 4 × 4, rows.
    fn fk(&self, q: Vec<f64>) -> Res<[[f64; 4]; 4]> {
        let n = self.robot.kin.dof();
        if q.len() != n || q.iter().any(|v| !v.is_finite()) {
            return Err(err(mpao::Error::mismatch(format!("q: expected {n} finite joint values, got {}", q.len()))));
        }
        Ok(mpao::math::matrix_row_major(&self.robot.kin.fk_tip(&q)))
    }
}

/// Runs `f` on `threads` worker threads (None: rayon's global pool, one per core).
fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Res<T> {
    match threads {
        None => Ok(f()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| err(mpao::Error::internal(e.to_string())))?;
            Ok(pool.install(f))
        }
    }
}

/// The labels of every candidate, as the Parquet bytes `mpao label` writes.
#[pyfunction]
#[pyo3(signature = (scene, obj, flags, threads = None))]
fn label<'py>(
    py: Python<'py>,
    scene: &PyScene,
    obj: &PyObj,
    flags: Vec<String>,
    threads: Option<usize>,
) -> Res<Bound<'py, PyBytes>> {
    let (d, _) = self::flags(&flags)?;
    let bytes = py.detach(|| {
        with_threads(threads, || {
            let stat = scene.scene.without_part(&obj.obj).map_err(|e| e.in_file(&scene.path))?;
            let robots = d.robots()?;
            let l = d.label(&obj.obj, &scene.scene, &stat, &robots)?;
            Ok(mpao::io::labels::to_parquet(&l))
        })
    })?;
    Ok(PyBytes::new(py, &ok(bytes)?))
}

/// One candidate decoded in full: the `mpao.plan` document of `mpao plan` (JSON text).
#[pyfunction]
fn plan(py: Python<'_>, scene: &PyScene, obj: &PyObj, candidate: usize, flags: Vec<String>) -> Res<String> {
    let (d, _) = self::flags(&flags)?;
    let n = d.count();
    if candidate >= n {
        return Err(err(mpao::Error::flag(format!(
            "--candidate {candidate}: there are {n} candidates (0..{})",
            n - 1
        ))));
    }
    ok(py.detach(|| {
        let problem = problem_of(&d, scene, obj)?;
        let checker = mpao::feasibility::checker_for(problem.checkers(), candidate);
        let p = checker.decode_full(candidate);
        let v = plan_file(checker, &d, &p, &d.arms[p.candidate.arm], Some(p.candidate), None);
        Ok(format::to_value(&v)?.to_string())
    }))
}

/// View k of the object in its scene as `mpao render` draws it: RGB bytes (row-major, 3 per
/// pixel), depth as little-endian float32 bytes, and the view's `mpao.views` entry (JSON).
#[pyfunction]
#[pyo3(signature = (scene, obj, view = 0, seed = 0, size = mpao::render::DEFAULT_SIZE))]
fn render<'py>(
    py: Python<'py>,
    scene: &PyScene,
    obj: &PyObj,
    view: usize,
    seed: u64,
    size: u32,
) -> Res<(Bound<'py, PyBytes>, Bound<'py, PyBytes>, String)> {
    if !(8..=4096).contains(&size) {
        return Err(err(mpao::Error::flag(format!("--size {size}: expected 8 to 4096 pixels"))));
    }
    let (spec, v) = py.detach(|| mpao::render::render_view(&scene.scene, &obj.obj, view, seed, size));
    let stem = format!("{}_view{view}", obj.obj.id);
    let entry =
        mpao::io::annotation::view_entry(view, Some(&spec), &v, &format!("{stem}.png"), &format!("{stem}.depth.npy"));
    let depth: Vec<u8> = v.depth.iter().flat_map(|d| d.to_le_bytes()).collect();
    let entry = serde_json::to_string(&entry).expect("a views entry is plain data");
    Ok((PyBytes::new(py, &v.rgb), PyBytes::new(py, &depth), entry))
}

/// The candidates of Θ: (index, height index, arm configuration, row, column, column height,
/// base x, base y, base yaw), in index order.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn candidates(obj: &PyObj, flags: Vec<String>) -> Res<Vec<(usize, usize, usize, usize, usize, f64, f64, f64, f64)>> {
    let (d, _) = self::flags(&flags)?;
    let n = d.grid.count(d.arms.len());
    Ok((0..n)
        .map(|i| {
            let c = d.grid.unpack(d.arms.len(), i);
            let b = d.grid.base_pose(&obj.obj, c.row, c.col);
            let t = b.translation.vector;
            let yaw = b.rotation.euler_angles().2;
            (i, c.height, c.arm, c.row, c.col, d.grid.heights[c.height], t.x, t.y, yaw)
        })
        .collect())
}

/// Scores given by the caller (a Python callable's or an array's), as a scorer of Θ.
struct Given {
    name: String,
    scores: Vec<f64>,
}

impl Scorer for Given {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn inputs(&self, _obj: &ArticulatedObject) -> serde_json::Value {
        json!({"given": self.scores.len()})
    }
    fn score(&self, input: &ScoreInput) -> mpao::Result<Vec<f64>> {
        let n = input.grid.count(input.arm_configs.len());
        if self.scores.len() != n {
            return Err(mpao::Error::mismatch(format!(
                "scorer {}: {} scores given, there are {n} candidates",
                self.name,
                self.scores.len()
            )));
        }
        if let Some(i) = self.scores.iter().position(|s| s.is_nan()) {
            return Err(mpao::Error::mismatch(format!("scorer {}: score {i} is NaN", self.name)));
        }
        Ok(self.scores.clone())
    }
}

/// A scorer's name (as the command line takes it) or given scores.
fn scorer_spec(scorer: Option<&str>, scores: Option<Vec<f64>>, name: &str) -> Res<ScorerSpec> {
    match (scorer, scores) {
        (Some(s), None) => ok(mpao::io::scorer::parse_scorer(s)),
        (None, Some(scores)) => Ok(ScorerSpec::Grid(Box::new(Given { name: name.to_string(), scores }))),
        _ => Err(err(mpao::Error::flag("give a scorer's name or its scores"))),
    }
}

/// A joint trajectory (an `mpao.trajectory` or `mpao.plan` document, JSON text) checked with the
/// method's criteria, as `mpao check-trajectory` checks it: its `mpao.trajectory_check` report.
#[pyfunction]
fn check_trajectory(py: Python<'_>, scene: &PyScene, obj: &PyObj, trajectory: &str, flags: Vec<String>) -> Res<String> {
    let (d, _) = self::flags(&flags)?;
    let source = std::path::Path::new("<trajectory>");
    let v: serde_json::Value =
        serde_json::from_str(trajectory).map_err(|e| err(mpao::Error::invalid(source, "json", e.to_string())))?;
    ok(py.detach(|| {
        let dof = d.robots()?[0].robot.kin.dof();
        let t = mpao::io::trajectory::trajectory_from_value(&v, source, dof)?;
        let stat = scene.scene.without_part(&obj.obj).map_err(|e| e.in_file(&scene.path))?;
        let r = mpao::pipeline::check_trajectory(&d, &obj.obj, &scene.scene, &stat, &t, source)?;
        let report = mpao::io::trajectory::check_report(&obj.obj.id, "<trajectory>", &t, &r, &d.opts);
        Ok(format::to_value(&report)?.to_string())
    }))
}

/// One scorer's scores of the candidates, in index order (as `mpao score`).
#[pyfunction]
#[pyo3(signature = (scene, obj, scorer, flags, labels = None))]
fn score(
    py: Python<'_>,
    scene: &PyScene,
    obj: &PyObj,
    scorer: &str,
    flags: Vec<String>,
    labels: Option<PathBuf>,
) -> Res<Vec<f64>> {
    let (d, _) = self::flags(&flags)?;
    let s = ok(mpao::io::scorer::parse_scorer(scorer)
        .and_then(|spec| spec.into_grid("it does not score Θ (see its tries with `search`)")))?;
    ok(py.detach(|| {
        let outcomes = labels_of(&d, labels.as_deref(), &obj.obj)?;
        let problem = problem_of(&d, scene, obj)?;
        s.score(&score_input(problem.checker(), &scene.scene, outcomes.as_deref(), Default::default()))
    }))
}

/// The planning problem of `obj` in `scene` as `d` decodes it.
fn problem_of(d: &Decode, scene: &PyScene, obj: &PyObj) -> mpao::Result<mpao::problem::Problem> {
    let stat = scene.scene.without_part(&obj.obj).map_err(|e| e.in_file(&scene.path))?;
    mpao::problem::Problem::new(d, &scene.scene, stat, obj.obj.clone(), d.robots()?.into())
}

fn labels_of(
    d: &Decode,
    labels: Option<&std::path::Path>,
    obj: &ArticulatedObject,
) -> mpao::Result<Option<Vec<Outcome>>> {
    labels.map(|l| d.read_labels(l, &obj.id).map(mpao::labels::LabelFile::into_outcomes)).transpose()
}

/// A search through the candidates in a scorer's order until the first feasible plan (as
/// `mpao search`): JSON with the tries, what was found and the plan shown (`mpao.plan`).
#[pyfunction]
#[pyo3(signature = (scene, obj, flags, scorer = None, scores = None, name = "python", labels = None))]
#[allow(clippy::too_many_arguments)]
fn search(
    py: Python<'_>,
    scene: &PyScene,
    obj: &PyObj,
    flags: Vec<String>,
    scorer: Option<&str>,
    scores: Option<Vec<f64>>,
    name: &str,
    labels: Option<PathBuf>,
) -> Res<String> {
    let (d, budget) = self::flags(&flags)?;
    let spec = scorer_spec(scorer, scores, name)?;
    let budget = budget.budget(&d);
    ok(py.detach(|| {
        let outcomes = labels_of(&d, labels.as_deref(), &obj.obj)?;
        let problem = problem_of(&d, scene, obj)?;
        let checkers = problem.checkers();
        let theta = checkers[0].count();
        let run = run_search_grasps(&spec, checkers, &scene.scene, outcomes.as_deref(), Default::default(), budget)?;
        let r = &run.result;
        let name = spec.name();
        let plan = match shown_plan(checkers, r) {
            Some((k, p)) => {
                let checker = mpao::feasibility::checker_for(checkers, p.candidate.index);
                Some(format::to_value(&search_plan_file(checker, &d, &name, r, k, &p))?)
            }
            None => None,
        };
        let tries: Vec<_> = r
            .tries
            .iter()
            .map(|t| {
                json!({"index": t.index, "grasp": t.index.map(|i| i / theta), "height": t.height, "arm": t.arm, "score": t.score,
                       "success": t.outcome.success, "reason": t.outcome.reason_name(),
                       "progress": t.outcome.progress})
            })
            .collect();
        Ok(json!({
            "object": obj.obj.id, "scorer": name,
            "success": r.found.is_some(), "found_at": r.found, "tries_to_success": r.tries_to_success(),
            "seconds": r.seconds, "ik_attempts": r.ik_attempts,
            "tries": tries, "scores": run.scores, "plan": plan,
        })
        .to_string())
    }))
}

/// The recording `mpao inspect` writes, to the file `out`: JSON of what it showed.
#[pyfunction]
#[pyo3(signature = (scene, obj, out, flags, candidate = None, tiles = None, scorer = None, view = None, view_index = 0, annotation = None))]
#[allow(clippy::too_many_arguments)]
fn record(
    py: Python<'_>,
    scene: &PyScene,
    obj: &PyObj,
    out: PathBuf,
    flags: Vec<String>,
    candidate: Option<usize>,
    tiles: Option<&str>,
    scorer: Option<&str>,
    view: Option<PathBuf>,
    view_index: usize,
    annotation: Option<PathBuf>,
) -> Res<String> {
    let (d, _) = self::flags(&flags)?;
    let scorer = match scorer.map(mpao::io::scorer::parse_scorer).transpose().map_err(err)? {
        Some(spec) => Some(spec.into_grid("it has no map over the grid").map_err(err)?),
        None => None,
    };
    let options = InspectOptions {
        candidate,
        tiles: tiles.map(parse_tiles).transpose().map_err(err)?,
        scorer,
        view: view.map(|v| (v, view_index)),
        annotation,
    };
    ok(options.check(&d))?;
    let sink = Sink::File(out);
    let r = ok(py.detach(|| record_inspection(obj.obj.clone(), &scene.scene, &scene.path, &d, &options, &sink)))?;
    Ok(json!({
        "object": r.object, "candidate": r.candidate, "reason": r.reason, "steps": r.steps,
        "feasible": r.feasible, "candidates": r.candidates, "bytes": r.size,
        "search": r.search.map(|(name, found, tries, secs)| json!({"scorer": name, "tries_to_success": found, "tries": tries, "seconds": secs})),
    })
    .to_string())
}

/// A procedural dataset of kitchens and bathrooms written to `out` (as `mpao generate`; the
/// embedded dataset is scenes 9, seed 7; `variety` "classic", "varied", "shifted" or "wide").
#[pyfunction]
#[pyo3(signature = (out, scenes = 4, seed = 0, variety = "classic"))]
fn generate(py: Python<'_>, out: PathBuf, scenes: usize, seed: u64, variety: &str) -> Res<PyDataset> {
    if scenes == 0 {
        return Err(err(mpao::Error::flag("--scenes 0: expected at least 1")));
    }
    let variety: mpao::generate::Variety = variety.parse().map_err(err)?;
    ok(py.detach(|| {
        let (generated, how) = mpao::generate::generate_dataset(scenes, seed, variety);
        mpao::io::dataset::write_dataset(&out, &generated, &how)?;
        Ok(PyDataset { ds: Dataset::open(&out)? })
    }))
}

/// The version of mpao this module was built from.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _mpao(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("MpaoError", m.py().get_type::<MpaoError>())?;
    m.add("DEFAULT_SIZE", mpao::render::DEFAULT_SIZE)?;
    m.add_class::<PyScene>()?;
    m.add_class::<PyObj>()?;
    m.add_class::<PyDataset>()?;
    m.add_class::<PyRobot>()?;
    m.add_class::<PyStateChecker>()?;
    m.add_function(wrap_pyfunction!(label, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(candidates, m)?)?;
    m.add_function(wrap_pyfunction!(check_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(score, m)?)?;
    m.add_function(wrap_pyfunction!(search, m)?)?;
    m.add_function(wrap_pyfunction!(record, m)?)?;
    m.add_function(wrap_pyfunction!(generate, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}

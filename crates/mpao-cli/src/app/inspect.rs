//! `mpao inspect`: a recording of one object — scene, object, quality report, heat maps of all
//! candidates and an animated plan (the chosen candidate, or the best); `mpao::inspect` does
//! the work.

use mpao::args::{DecodeArgs, GraspArgs, LiveArgs, ObjectFiles};
use mpao::inspect::{InspectOptions, record_inspection};
use mpao::io::object::load_object;
use mpao::io::scene_mesh::load_scene;
use mpao::pipeline::Decode;
use mpao::record::Sink;
use mpao::{Exit, Result};
use std::io::Write;
use std::path::PathBuf;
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
    /// Heat maps of this scorer beside the ground truth's: random[:SEED], prior:FILE, labels,
    /// onnx[:MODEL.onnx] (the learned scorer; default: the shipped model),
    /// blend[:PRIOR.json[,W[,MODEL.onnx]]] (the learned scorer anchored to a prior;
    /// default: the shipped model and its training prior).
    #[arg(long)]
    scorer: Option<String>,
    /// The recording file (or stream it live: --connect, --spawn, --stdout).
    #[arg(short, long, visible_aliases = ["recording", "save"])]
    out: Option<PathBuf>,
    #[command(flatten)]
    live: LiveArgs,
    /// Show this camera's view (a `mpao.views` file, view --view-index, or one camera)
    /// instead of view 0: the image it names (rgb + depth), else the scene rendered through
    /// it; image scorers (--scorer onnx) look at it too.
    #[arg(long)]
    view: Option<PathBuf>,
    /// Which view of the --view file.
    #[arg(long, default_value_t = 0, requires = "view")]
    view_index: usize,
    /// A 2D annotation (`mpao.annotation`) drawn on the view with the object projected back.
    #[arg(long)]
    annotation: Option<PathBuf>,
    #[command(flatten)]
    grasps: GraspArgs,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let sink = self.live.required(self.out, "inspect")?;
        let decode = Decode { grasps: self.grasps.grasps, ..self.decode.config()? };
        let tiles = self.tiles.as_deref().map(mpao::inspect::parse_tiles).transpose()?;
        let scorer = match self.scorer.as_deref().map(mpao::io::scorer::parse_scorer).transpose()? {
            Some(spec) => Some(spec.into_grid("it has no map over the grid")?),
            None => None,
        };
        let options = InspectOptions {
            candidate: self.candidate,
            tiles,
            scorer,
            view: self.view.map(|v| (v, self.view_index)),
            annotation: self.annotation,
        };
        options.check(&decode)?;
        Ok(Config { scene: self.files.scene, object: self.files.object, sink, decode, options })
    }
}

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    pub sink: Sink,
    pub decode: Decode,
    pub options: InspectOptions,
}

pub fn run(c: &Config) -> Result<Exit> {
    let t = Instant::now();
    let obj = load_object(&c.object)?;
    let (sc, _) = load_scene(&c.scene, c.decode.up)?;
    let r = record_inspection(obj, &sc, &c.scene, &c.decode, &c.options, &c.sink)?;
    let mut say = super::report_stream(&c.sink);
    if let Some((name, found, tries, secs)) = &r.search {
        let what = match found {
            Some(k) => format!("found a feasible plan after {k} tries"),
            None => format!("no feasible plan in {tries} tries"),
        };
        let _ = writeln!(say, "{}: search with {name}: {what} ({secs:.2} s)", r.object);
    }
    let _ = writeln!(
        say,
        "{}: candidate {}{} {} ({} steps, {} of {} candidates feasible) in {:.1} s; {}",
        r.object,
        r.candidate,
        match c.decode.grasps {
            1 => String::new(),
            _ => format!(" (grasp {})", r.grasp),
        },
        r.reason,
        r.steps,
        r.feasible,
        r.candidates,
        t.elapsed().as_secs_f64(),
        super::sent(&c.sink, r.size)
    );
    Ok(Exit::Ok)
}

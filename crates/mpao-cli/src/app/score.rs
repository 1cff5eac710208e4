//! `mpao score`: one scorer's scores of one object's candidates, in index order, as an
//! `mpao.scores` v1 file.

use mpao::Exit;
use mpao::args::{DecodeArgs, GivenViewArgs, ObjectFiles};
use mpao::feasibility::Outcome;
use mpao::io::format;
use mpao::io::npy::write_npy_f32;
use mpao::io::scorer::ScoresFile;
use mpao::pipeline::{Decode, prepare};
use mpao::problem::Problem;
use mpao::search::{Scorer, order, score_input};
use mpao::{Error, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    files: ObjectFiles,
    /// random[:SEED], prior:FILE, labels, onnx[:MODEL.onnx] (the learned scorer; default: the shipped model),
    /// blend[:PRIOR.json[,W[,MODEL.onnx]]] (the learned scorer anchored to a prior;
    /// default: the shipped model and its training prior).
    #[arg(long)]
    scorer: String,
    /// The object's labels file (input of the labels scorer).
    #[arg(long)]
    labels: Option<PathBuf>,
    /// Also write the exact input tensor an image scorer (learned) is given, as .npy.
    #[arg(long)]
    save_input: Option<PathBuf>,
    /// The scores file to write (`mpao.scores`, 7040 in index order).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    view: GivenViewArgs,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let scorer = mpao::io::scorer::parse_scorer(&self.scorer)?
            .into_grid("it does not score Θ (see its tries with `mpao search`)")?;
        Ok(Config {
            scene: self.files.scene,
            object: self.files.object,
            scorer,
            labels: self.labels,
            save_input: self.save_input,
            out: self.out,
            view: self.view.load()?,
            decode: self.decode.config()?,
        })
    }
}

pub struct Config {
    pub scene: PathBuf,
    pub object: PathBuf,
    pub scorer: Box<dyn Scorer>,
    pub labels: Option<PathBuf>,
    /// Also write the exact image tensor an image scorer is given (.npy).
    pub save_input: Option<PathBuf>,
    pub out: PathBuf,
    /// The image image scorers look at (None: view 0 rendered).
    pub view: Option<mpao::render::View>,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<Exit> {
    let d = &c.decode;
    let scorer = &c.scorer;
    let p = prepare(&c.scene, &c.object, d.up)?;
    let labels = c.labels.as_deref().map(|l| d.read_labels(l, &p.obj.id)).transpose()?;
    let outcomes: Option<Vec<Outcome>> = labels.map(mpao::labels::LabelFile::into_outcomes);
    let scene = &p.scene;
    let problem = Problem::new(d, scene, p.stat, p.obj, d.robots()?.into())?;
    let obj = problem.obj();
    let image = c.view.as_ref().map_or_else(Default::default, mpao::render::ImageSource::Given);
    let inp = score_input(problem.checker(), scene, outcomes.as_deref(), image);
    let scores = scorer.score(&inp)?;
    if let Some(p) = &c.save_input {
        let (shape, x) = scorer
            .image_input(&inp)
            .ok_or_else(|| Error::flag(format!("--save-input: {} takes no image", scorer.name())))?;
        write_npy_f32(p, &shape, &x)?;
        println!("input tensor {shape:?} -> {}", p.display());
    }
    let first: Vec<usize> = order(&scores).into_iter().take(5).collect();
    let file = ScoresFile {
        object: obj.id.clone(),
        scene: obj.scene.clone(),
        scorer: scorer.name(),
        inputs: scorer.inputs(obj),
        grid: d.grid.clone(),
        arm_configs: d.arms.clone(),
        scores: scores.iter().map(|&s| mpao::io::reports::finite(s)).collect(),
    };
    format::write(&c.out, &file)?;
    println!(
        "{}: {} scores from {} -> {} (tried first: {first:?})",
        obj.id,
        scores.len(),
        scorer.name(),
        c.out.display()
    );
    Ok(Exit::Ok)
}

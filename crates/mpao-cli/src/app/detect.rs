//! `mpao detect`: the face and handle detector (`mpao::detect`) on one view of a `mpao.views`
//! file: one `mpao.annotation` per detected face (its score, marker probability and the model
//! in `detection`), typed by the detected family, ready for `mpao lift` and `inspect
//! --annotation`.

use mpao::Exit;
use mpao::detect::{Detection, marked};
use mpao::io::annotation::{AnnotationFile, DetectionInfo, FORMAT, VERSION, load_view};
use mpao::io::write_json;
use mpao::{Error, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The image: a `mpao.views` file (`mpao render`) whose view names an RGB PNG and a depth
    /// `.npy`.
    #[arg(long)]
    view: PathBuf,
    /// Which view of the --view file.
    #[arg(long, default_value_t = 0)]
    view_index: usize,
    /// An ONNX detector (default: the shipped `assets/models/detector.onnx`).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Keep only the face the paper's marker is on (its marker probability at least 0.5; exit 3
    /// when there is none).
    #[arg(long)]
    marker: bool,
    /// Faces whose centre probability is below this are not reported.
    #[arg(long, default_value_t = mpao::detect::CENTRE_THRESHOLD)]
    min_score: f64,
    /// Folder for one `mpao.annotation` per detected face.
    #[arg(long)]
    out: PathBuf,
}

pub struct Config {
    pub view: PathBuf,
    pub view_index: usize,
    pub model: Option<PathBuf>,
    pub marker: bool,
    pub min_score: f64,
    pub out: PathBuf,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        if !(self.min_score > 0.0 && self.min_score < 1.0) {
            return Err(Error::flag("--min-score: a probability strictly between 0 and 1"));
        }
        Ok(Config {
            view: self.view,
            view_index: self.view_index,
            model: self.model,
            marker: self.marker,
            min_score: self.min_score,
            out: self.out,
        })
    }
}

pub fn run(c: &Config) -> Result<Exit> {
    let det = mpao::io::scorer::load_detector(c.model.as_deref())?;
    let view = load_view(&c.view, c.view_index)?;
    let all = det.detect(&view, c.min_score)?;
    let kept: Vec<&Detection> = if c.marker { marked(&all).into_iter().collect() } else { all.iter().collect() };
    if kept.is_empty() {
        let what = if c.marker { " under the marker" } else { "" };
        eprintln!(
            "error: {}: view {}: no face detected{what} (score ≥ {})",
            c.view.display(),
            c.view_index,
            c.min_score
        );
        return Ok(Exit::NoSolution);
    }
    std::fs::create_dir_all(&c.out).map_err(|e| Error::io(&c.out, e))?;
    let stem = c.view.file_name().and_then(|n| n.to_str()).unwrap_or("view").trim_end_matches(".json");
    let stem = stem.trim_end_matches(".views");
    let scene = mpao::io::read_json::<serde_json::Value>(&c.view)?
        .get("scene")
        .and_then(|s| s.as_str())
        .unwrap_or_default()
        .to_string();
    for (i, d) in kept.iter().enumerate() {
        let id = format!("{stem}_v{}_det{i}", c.view_index);
        let file = AnnotationFile {
            format: FORMAT.into(),
            version: VERSION,
            image: c.view.file_name().map(|n| format!("{} view {}", n.to_string_lossy(), c.view_index)),
            width: view.camera.width,
            height: view.camera.height,
            part: d.annotation(&id, &scene),
            detection: Some(DetectionInfo { score: d.score, marked: d.marked, model: det.file.clone() }),
        };
        let path = c.out.join(format!("{id}.annotation.json"));
        write_json(&path, &file)?;
        println!(
            "{id}: {} (score {:.2}, marker {:.2}) -> {}",
            d.articulation().name(),
            d.score,
            d.marked,
            path.display()
        );
    }
    Ok(Exit::Ok)
}

//! Scorers by name, as the command line gives them: `random[:SEED]`, `prior:FILE`, `labels`,
//! `ik-init[:SEED]`, `onnx[:MODEL.onnx]` (default: the shipped model), `imitation[:MODEL.onnx]`
//! (the pure-learning baseline; default: its shipped model), `blend[:PRIOR.json[,W[,MODEL.onnx]]]`
//! (the learned scorer anchored to a prior; default: the shipped model and its training prior).
//! Reads the files they name.

use crate::error::{Error, Result};
#[cfg(feature = "onnx")]
use crate::search::imitation::ImitationModel;
#[cfg(feature = "onnx")]
use crate::search::learned::LearnedScorer;
use crate::search::prior::PriorScorer;
use crate::search::{LabelsScorer, RandomScorer, ScorerSpec};
use std::path::Path;

/// The names `parse_scorer` takes, for messages.
pub const SCORER_NAMES: &str = "random[:SEED], prior:FILE, labels, ik-init[:SEED], onnx[:MODEL.onnx], \
     imitation[:MODEL.onnx], blend[:PRIOR.json[,W[,MODEL.onnx]]]";
/// Those of them that rank Θ.
pub use crate::search::GRID_SCORER_NAMES;

/// A scorer from its name. A malformed name is an `Error::Flag` (a command-line mistake); a
/// file it names that cannot be read is an error naming the file.
pub fn parse_scorer(s: &str) -> Result<ScorerSpec> {
    let (name, arg) = match s.split_once(':') {
        Some((n, a)) => (n, Some(a)),
        None => (s, None),
    };
    let seed = |what: &str| -> Result<u64> {
        arg.map(|a| a.parse::<u64>().map_err(|_| Error::flag(format!("--scorer {s}: {what} seed must be an integer"))))
            .transpose()
            .map(|v| v.unwrap_or(0))
    };
    Ok(match name {
        "random" => ScorerSpec::Grid(Box::new(RandomScorer { seed: seed("the random")? })),
        "labels" if arg.is_none() => ScorerSpec::Grid(Box::new(LabelsScorer)),
        "prior" => ScorerSpec::Grid(Box::new(prior_scorer(s, arg)?)),
        "ik-init" => ScorerSpec::IkInit { seed: seed("the ik-init")? },
        #[cfg(feature = "onnx")]
        "onnx" => {
            let m = match arg {
                None | Some("") => LearnedScorer::shipped()?,
                Some(file) => model_file(file, LearnedScorer::from_bytes)?,
            };
            ScorerSpec::Grid(Box::new(m))
        }
        #[cfg(feature = "onnx")]
        "blend" => ScorerSpec::Grid(Box::new(blend_scorer(s, arg)?)),
        #[cfg(feature = "onnx")]
        "imitation" => {
            let m = match arg {
                None | Some("") => ImitationModel::shipped()?,
                Some(file) => model_file(file, ImitationModel::from_bytes)?,
            };
            ScorerSpec::Imitation(Box::new(m))
        }
        #[cfg(not(feature = "onnx"))]
        "onnx" | "imitation" | "blend" => {
            return Err(Error::flag(format!(
                "--scorer {s}: this build of mpao has no ONNX models (the `onnx` feature)"
            )));
        }
        _ => return Err(Error::flag(format!("--scorer {s}: unknown scorer ({SCORER_NAMES})"))),
    })
}

/// `prior:FILE`: the file read and checked.
fn prior_scorer(s: &str, file: Option<&str>) -> Result<PriorScorer> {
    let file = file
        .filter(|a| !a.is_empty())
        .ok_or_else(|| Error::flag(format!("--scorer {s}: give the prior file, prior:FILE (made by `mpao prior`)")))?;
    let prior = crate::io::prior::read_prior(Path::new(file))?;
    Ok(PriorScorer { prior, file: file.to_string() })
}

#[cfg(feature = "onnx")]
/// `blend[:PRIOR.json[,W[,MODEL.onnx]]]`: the prior (default: the shipped model's), the weight of
/// its log-odds (finite, ≥ 0; default `blend::DEFAULT_WEIGHT`) and the model (default: the
/// shipped one).
fn blend_scorer(s: &str, arg: Option<&str>) -> Result<crate::search::blend::BlendScorer> {
    use crate::search::blend;
    let arg = arg.unwrap_or_default();
    let mut parts = arg.splitn(3, ',');
    let prior = match parts.next() {
        None | Some("") => crate::io::prior::shipped_prior()?,
        file => prior_scorer(s, file)?,
    };
    let weight = match parts.next() {
        None | Some("") => blend::DEFAULT_WEIGHT,
        Some(w) => w
            .parse::<f64>()
            .ok()
            .filter(|w| w.is_finite() && *w >= 0.0)
            .ok_or_else(|| Error::flag(format!("--scorer {s}: the weight W must be a number ≥ 0, not '{w}'")))?,
    };
    let model = match parts.next() {
        None | Some("") => LearnedScorer::shipped()?,
        Some(file) => model_file(file, LearnedScorer::from_bytes)?,
    };
    Ok(blend::BlendScorer { arg: arg.to_string(), prior, model, weight })
}

#[cfg(feature = "onnx")]
/// An ONNX model file, read and checked by the model's own loader.
fn model_file<M>(file: &str, load: fn(&[u8], &str) -> std::result::Result<M, String>) -> Result<M> {
    let bytes = std::fs::read(file).map_err(|e| Error::io(file, e))?;
    load(&bytes, file).map_err(|e| Error::invalid(file, "onnx model", e))
}

#[cfg(feature = "onnx")]
/// The detector a `--model`/`--detector` flag names: a file, or the shipped one.
pub fn load_detector(model: Option<&std::path::Path>) -> Result<crate::detect::Detector> {
    match model {
        None => crate::detect::Detector::shipped(),
        Some(p) => {
            let bytes = std::fs::read(p).map_err(|e| Error::io(p, e))?;
            crate::detect::Detector::from_bytes(&bytes, &p.display().to_string())
                .map_err(|e| Error::invalid(p, "model", e))
        }
    }
}

/// `mpao.scores` v1: one scorer's scores of one object's candidates (`mpao score`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ScoresFile {
    pub object: String,
    pub scene: String,
    /// The scorer's name as given (`random:3`, `onnx`, …).
    pub scorer: String,
    /// What the scorer read of the object (its seed, model, view), as it reports it.
    pub inputs: serde_json::Value,
    pub grid: crate::candidates::GridSpec,
    pub arm_configs: Vec<Vec<f64>>,
    /// One score per candidate in index order (null: not a number, tried last).
    pub scores: Vec<Option<f64>>,
}

impl crate::io::format::Format for ScoresFile {
    const NAME: &'static str = "mpao.scores";
    const VERSION: u32 = 1;
}

impl ScoresFile {
    /// The scores, NaN where the file has null.
    pub fn values(&self) -> Vec<f64> {
        self.scores.iter().map(|s| s.unwrap_or(f64::NAN)).collect()
    }
}

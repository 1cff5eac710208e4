//! The learned scorer anchored to the prior (`blend[:PRIOR.json[,W[,MODEL.onnx]]]`): each
//! candidate's score is the model's logit plus W times the prior's log-odds for the object's
//! type (`PriorScorer::log_odds`), a product of the two as experts. The model sees the image
//! but not the type and has only seen generated geometry; the prior knows the type and is
//! blind to the object. Where the image says little (real fronts unlike the training ones),
//! the model's logits are flat-ish and the prior's order leads; where the model is sure, it
//! overrides. W (`DEFAULT_WEIGHT` unless given) was chosen on a tuning set, docs/learned.md.
//! Without a prior file it is the shipped model's own training prior
//! (`assets/models/scorer.prior.json`, embedded), without a model the shipped model.
//!
//! A prior of K grasps per handle has K · |Θ| rates: the model's logit of a candidate is added
//! to each of its grasps.

use super::learned::LearnedScorer;
use super::prior::PriorScorer;
use super::{ScoreInput, Scorer};
use crate::error::{Error, Result};
use crate::object::ArticulatedObject;

/// The weight of the prior's log-odds when none is given (docs/learned.md, "Anchored to the
/// prior": the best of a sweep on a tuning set that no figure is reported on).
pub const DEFAULT_WEIGHT: f64 = 4.0;

/// The shipped model's training prior (its train split's success rates, an `mpao.prior` file
/// read by `io::prior::shipped_prior`) and its name.
pub const SHIPPED_PRIOR: &str = include_str!("../../../../assets/models/scorer.prior.json");
pub const SHIPPED_PRIOR_NAME: &str = "assets/models/scorer.prior.json";

pub struct BlendScorer {
    /// The argument as given after `blend:` (for the name).
    pub arg: String,
    pub prior: PriorScorer,
    pub model: LearnedScorer,
    pub weight: f64,
}

/// The blended scores from the model's logits (|Θ|) and the prior's log-odds (|Θ|, or K · |Θ| for
/// K grasps: the logit of candidate i goes to each of its pairs g · |Θ| + i); None when the
/// lengths do not fit.
pub fn combine(logits: &[f64], log_odds: &[f64], weight: f64) -> Option<Vec<f64>> {
    let n = logits.len();
    (n > 0 && log_odds.len().is_multiple_of(n))
        .then(|| log_odds.iter().enumerate().map(|(j, lo)| logits[j % n] + weight * lo).collect())
}

impl Scorer for BlendScorer {
    fn name(&self) -> String {
        if self.arg.is_empty() { "blend".into() } else { format!("blend:{}", self.arg) }
    }
    fn inputs(&self, obj: &ArticulatedObject) -> serde_json::Value {
        serde_json::json!({"weight": self.weight, "model": self.model.inputs(obj), "prior": self.prior.inputs(obj)})
    }
    fn score(&self, input: &ScoreInput) -> Result<Vec<f64>> {
        let log_odds = self.prior.log_odds(input)?;
        let logits = self.model.score(input)?;
        combine(&logits, &log_odds, self.weight).ok_or_else(|| {
            Error::mismatch(format!(
                "model {} scores {} candidates, prior {} has {} rates",
                self.model.file,
                logits.len(),
                self.prior.file,
                log_odds.len()
            ))
        })
    }
    fn looks_at_image(&self) -> bool {
        true
    }
    fn image_input(&self, input: &ScoreInput) -> Option<(Vec<u64>, Vec<f32>)> {
        self.model.image_input(input)
    }
}

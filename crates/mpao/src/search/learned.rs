//! The learned scorer (`onnx[:MODEL.onnx]`): an ONNX model run by tract on the CPU. It takes
//! view 0 of the object (`render::view_spec`, the closed part in place, the paper's marker on
//! the handle) as a 1 × 4 × S × S float32 tensor (`render::input_tensor`: RGB 0–1, depth / 5 m)
//! and returns 7040 logits — shape 1 × 7040 or 1 × 40 × 11 × 16, in candidate index order —
//! which are the scores. S is read from the model's input. Without a file it is the model
//! shipped in `assets/models/scorer.onnx` (embedded; trained by `train/train.py`, its card in
//! `assets/models/scorer.json`).

use super::{ScoreInput, Scorer};
use crate::error::{Error, Result};
use crate::object::ArticulatedObject;
use crate::onnx::{Plan, image_model, run_image};
use crate::render::input_tensor;

/// The shipped model's bytes and the name it is known by.
pub const SHIPPED: &[u8] = include_bytes!("../../../../assets/models/scorer.onnx");
pub const SHIPPED_NAME: &str = "assets/models/scorer.onnx";

pub struct LearnedScorer {
    /// The model file, for names and error messages.
    pub file: String,
    /// Side of the square input image (pixels).
    pub size: u32,
    /// The model embedded in the binary (named `onnx`, not `onnx:FILE`).
    pub shipped: bool,
    plan: Plan,
}

impl std::fmt::Debug for LearnedScorer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LearnedScorer").field("file", &self.file).field("size", &self.size).finish()
    }
}

impl LearnedScorer {
    /// Loads a model from its bytes; `Err` says what is wrong with it (not ONNX, an input that is
    /// not 1 × 4 × S × S float32, an output without 7040 values, an operator tract lacks).
    pub fn from_bytes(bytes: &[u8], file: &str) -> std::result::Result<LearnedScorer, String> {
        let (size, plan) = image_model(bytes, 1)?;
        let out = plan.model().output_fact(0).map_err(|e| e.to_string())?;
        let n: Option<usize> = out.shape.as_concrete().map(|d| d.iter().product());
        if n != Some(7040) {
            return Err(format!("output shape {:?}: expected 7040 values (1 × 40 × 11 × 16)", out.shape));
        }
        Ok(LearnedScorer { file: file.to_string(), size, shipped: false, plan })
    }

    /// The shipped model (`onnx` without a file).
    pub fn shipped() -> Result<LearnedScorer> {
        let mut m = LearnedScorer::from_bytes(SHIPPED, SHIPPED_NAME)
            .map_err(|e| Error::internal(format!("the shipped model {SHIPPED_NAME}: {e}")))?;
        m.shipped = true;
        Ok(m)
    }

    /// The input the model is given for an object: its image (view 0 rendered in its scene
    /// unless another is given) at the model's size.
    pub fn input(&self, input: &ScoreInput) -> Vec<f32> {
        input_tensor(&input.view.view(input.scene, input.obj, self.size))
    }

    /// The model's 7040 outputs for an input tensor (1 × 4 × S × S values).
    pub fn run(&self, x: &[f32]) -> Result<Vec<f32>> {
        run_image(&self.plan, self.size, &self.file, x)
    }
}

impl Scorer for LearnedScorer {
    fn name(&self) -> String {
        if self.shipped { "onnx".into() } else { format!("onnx:{}", self.file) }
    }
    fn inputs(&self, obj: &ArticulatedObject) -> serde_json::Value {
        serde_json::json!({"model": self.file, "size": self.size, "object": obj.id,
                           "input": "the image (view 0 unless given, its centred square at the model's size): rgb / 255, depth_m / 5 clipped to [0, 1]"})
    }
    fn score(&self, input: &ScoreInput) -> Result<Vec<f64>> {
        let n = input.grid.count(input.arm_configs.len());
        if n != 7040 {
            return Err(Error::mismatch(format!("model {} scores 7040 candidates, the grid has {n}", self.file)));
        }
        Ok(self.run(&self.input(input))?.into_iter().map(f64::from).collect())
    }
    fn looks_at_image(&self) -> bool {
        true
    }
    fn image_input(&self, input: &ScoreInput) -> Option<(Vec<u64>, Vec<f32>)> {
        let s = self.size as u64;
        Some((vec![1, 4, s, s], self.input(input)))
    }
}

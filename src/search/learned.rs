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
use crate::render::input_tensor;
use tract_onnx::prelude::*;
use tract_onnx::tract_hir::infer::Factoid;

pub(crate) type Plan = std::sync::Arc<TypedRunnableModel>;

/// The shipped model's bytes and the name it is known by.
pub const SHIPPED: &[u8] = include_bytes!("../../assets/models/scorer.onnx");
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

/// An ONNX model with one square RGB-D image input (1 × 4 × S × S float32, S a multiple of
/// `multiple`) and one output, optimised for that input: S and the runnable plan. `Err` says what
/// is wrong (not ONNX, other inputs or outputs, another input shape, an operator tract lacks).
/// The learned scorer's and the detector's loading.
pub(crate) fn image_model(bytes: &[u8], multiple: usize) -> std::result::Result<(u32, Plan), String> {
    // tract's reader and optimiser assert on malformed models: a panic is an error here.
    crate::io::guard::catch(|| image_model_unguarded(bytes, multiple))
        .map_err(|m| format!("not a usable ONNX model (tract failed on it: {m})"))?
}

fn image_model_unguarded(bytes: &[u8], multiple: usize) -> std::result::Result<(u32, Plan), String> {
    let model =
        tract_onnx::onnx().model_for_read(&mut &bytes[..]).map_err(|e| format!("not a readable ONNX model: {e}"))?;
    if model.inputs.len() != 1 || model.outputs.len() != 1 {
        return Err(format!(
            "expected 1 input and 1 output, the model has {} and {}",
            model.inputs.len(),
            model.outputs.len()
        ));
    }
    let fact = model.input_fact(0).map_err(|e| e.to_string())?;
    let dims: Option<Vec<i64>> =
        fact.shape.concretize().and_then(|d| d.iter().map(|x| x.to_i64().ok()).collect::<Option<Vec<i64>>>());
    let size = match dims.as_deref() {
        Some([1 | -1, 4, h, w]) if h == w && *h > 0 && (*h as usize).is_multiple_of(multiple) => *h as u32,
        Some(d) => {
            let of = if multiple > 1 { format!(", S a multiple of {multiple}") } else { String::new() };
            return Err(format!("input shape {d:?}: expected [1, 4, S, S] (RGB + depth, square{of})"));
        }
        None => return Err("the model's input has no fixed shape: expected [1, 4, S, S]".into()),
    };
    let s = size as usize;
    let plan = model
        .with_input_fact(0, f32::fact([1, 4, s, s]).into())
        .and_then(|m| m.into_optimized())
        .and_then(|m| m.into_runnable())
        .map_err(|e| format!("tract cannot run it: {e}"))?;
    Ok((size, plan))
}

/// An image model's output (flattened) for one input tensor of 1 × 4 × `size` × `size` values.
pub(crate) fn run_image(plan: &Plan, size: u32, file: &str, x: &[f32]) -> Result<Vec<f32>> {
    let s = size as usize;
    let failed = |e: TractError| Error::invalid(file, "model", e.to_string());
    let t = Tensor::from_shape(&[1, 4, s, s], x).map_err(failed)?;
    let out = plan.run(tvec![t.into()]).map_err(failed)?;
    let v = out[0].to_plain_array_view::<f32>().map_err(failed)?;
    Ok(v.iter().copied().collect())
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

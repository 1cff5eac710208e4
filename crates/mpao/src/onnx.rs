//! ONNX models run by tract on the CPU, for every model kind (the learned scorer, the imitation
//! model, the detector): reading a model without letting tract's assertions on malformed files
//! become panics, checking its inputs and outputs, optimising it for fixed input shapes, and
//! running it on f32 tensors. What each model means is its own module's.

use crate::error::{Error, Result};
use tract_onnx::prelude::*;
use tract_onnx::tract_hir::infer::Factoid;

/// A model optimised for its input shapes, ready to run.
pub type Plan = std::sync::Arc<TypedRunnableModel>;

/// A model as read, before its input shapes are fixed.
pub type Model = InferenceModel;

/// `f` with tract's panics (its reader and optimiser assert on malformed models) as errors.
pub fn guarded<T>(f: impl FnOnce() -> std::result::Result<T, String>) -> std::result::Result<T, String> {
    crate::guard::catch(f).map_err(|m| format!("not a usable ONNX model (tract failed on it: {m})"))?
}

/// Reads a model (call inside `guarded`); `Err` says what is wrong: not ONNX, or another count
/// of inputs and outputs than `inputs` and `outputs` (`expected` names them for the message).
pub fn read(bytes: &[u8], inputs: usize, outputs: usize, expected: &str) -> std::result::Result<Model, String> {
    let model =
        tract_onnx::onnx().model_for_read(&mut &bytes[..]).map_err(|e| format!("not a readable ONNX model: {e}"))?;
    if model.inputs.len() != inputs || model.outputs.len() != outputs {
        return Err(format!("expected {expected}, the model has {} and {}", model.inputs.len(), model.outputs.len()));
    }
    Ok(model)
}

/// The shape of input `i` as the model gives it (None: not fixed).
pub fn input_dims(model: &Model, i: usize) -> std::result::Result<Option<Vec<i64>>, String> {
    let fact = model.input_fact(i).map_err(|e| e.to_string())?;
    Ok(fact.shape.concretize().and_then(|d| d.iter().map(|x| x.to_i64().ok()).collect()))
}

/// The side S of a square RGB-D image input [1, 4, S, S] (a batch of 1 or free), when `dims` is
/// one and S is a positive multiple of `multiple`.
pub fn image_side(dims: Option<&[i64]>, multiple: usize) -> Option<usize> {
    match dims {
        Some([1 | -1, 4, h, w]) if h == w && *h > 0 && (*h as usize).is_multiple_of(multiple) => Some(*h as usize),
        _ => None,
    }
}

/// The model optimised for float32 inputs of these shapes; `Err` is tract's reason.
pub fn optimise(model: Model, shapes: &[&[usize]]) -> std::result::Result<Plan, String> {
    let mut m = model;
    for (i, s) in shapes.iter().enumerate() {
        m = m.with_input_fact(i, f32::fact(*s).into()).map_err(|e| e.to_string())?;
    }
    m.into_optimized().and_then(|m| m.into_runnable()).map_err(|e| e.to_string())
}

/// The fixed shape of output `i` of an optimised model (None: not fixed).
pub fn output_dims(plan: &Plan, i: usize) -> std::result::Result<Option<Vec<usize>>, String> {
    let f = plan.model().output_fact(i).map_err(|e| e.to_string())?;
    Ok(f.shape.as_concrete().map(|d| d.to_vec()))
}

/// The model's outputs (flattened) for its inputs, each given with its shape; an error names the
/// model's `file`.
pub fn run(plan: &Plan, file: &str, inputs: &[(&[usize], &[f32])]) -> Result<Vec<Vec<f32>>> {
    let failed = |e: TractError| Error::invalid(file, "model", e.to_string());
    let mut tensors = TVec::new();
    for (shape, x) in inputs {
        tensors.push(Tensor::from_shape(shape, x).map_err(failed)?.into());
    }
    let out = plan.run(tensors).map_err(failed)?;
    out.iter().map(|o| Ok(o.to_plain_array_view::<f32>().map_err(failed)?.iter().copied().collect())).collect()
}

/// An ONNX model with one square RGB-D image input (1 × 4 × S × S float32, S a multiple of
/// `multiple`) and one output, optimised for that input: S and the runnable plan. `Err` says what
/// is wrong (not ONNX, other inputs or outputs, another input shape, an operator tract lacks).
/// The learned scorer's and the detector's loading.
pub fn image_model(bytes: &[u8], multiple: usize) -> std::result::Result<(u32, Plan), String> {
    guarded(|| {
        let model = read(bytes, 1, 1, "1 input and 1 output")?;
        let dims = input_dims(&model, 0)?;
        let Some(s) = image_side(dims.as_deref(), multiple) else {
            return Err(match dims {
                Some(d) => {
                    let of = if multiple > 1 { format!(", S a multiple of {multiple}") } else { String::new() };
                    format!("input shape {d:?}: expected [1, 4, S, S] (RGB + depth, square{of})")
                }
                None => "the model's input has no fixed shape: expected [1, 4, S, S]".into(),
            });
        };
        let plan = optimise(model, &[&[1, 4, s, s]]).map_err(|e| format!("tract cannot run it: {e}"))?;
        Ok((s as u32, plan))
    })
}

/// An image model's output (flattened) for one input tensor of 1 × 4 × `size` × `size` values.
pub fn run_image(plan: &Plan, size: u32, file: &str, x: &[f32]) -> Result<Vec<f32>> {
    let s = size as usize;
    Ok(run(plan, file, &[(&[1, 4, s, s], x)])?.swap_remove(0))
}

//! The paper's pure-learning baseline (`imitation[:MODEL.onnx]`): a network that looks at the
//! image with the marker and the 10 waypoints in the camera frame and outputs K joint
//! trajectories (a base and 10 configurations each) with a predicted loss per trajectory. Its
//! tries are those trajectories, lowest predicted loss first, each joint-interpolated at the
//! method's step and checked by the same checker as a decoded plan (`Checker::check_given`) —
//! no SeqIK. Trained by `train/imitation.py` (Hungarian matching against the feasible plans of
//! the labels); without a file it is the model shipped in `assets/models/imitation.onnx`.
//!
//! The model's contract (ONNX, run by tract):
//! - input `image`: float32 1 × 4 × S × S, view 0 as the learned scorer sees it
//!   (`render::input_tensor`);
//! - input `waypoints`: float32 1 × 10 × 9, each waypoint in the camera frame: position (m),
//!   then the first two columns of its rotation ([`waypoint_tensor`]);
//! - output `trajectories`: float32 1 × K × (3 + 10 · dof): base grid row and column
//!   (fractional, `GridSpec::base_pose_at`), column height (m), then the 10 configurations (rad);
//! - output `losses`: float32 1 × K, the predicted loss of each (lower is tried first).
//!
//! A predicted configuration outside the joint limits is clamped to them (a controller would
//! refuse it otherwise), and the column height is the grid's nearest.

use super::{SearchResult, Try};
use crate::error::{Error, Result};
use crate::feasibility::Checker;
use crate::math::Pose;
use crate::onnx;
use crate::render::{Camera, ImageSource, input_tensor};
use crate::scene::Scene;
use std::time::Instant;

/// Waypoints the model takes.
pub const WAYPOINTS: usize = 10;
/// Numbers per waypoint in the model's input: position, then two rotation columns.
pub const WAYPOINT_FEATURES: usize = 9;

/// One predicted trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Predicted {
    /// Base on the grid, fractional (row, column).
    pub row: f64,
    pub col: f64,
    /// Column height (m) as predicted.
    pub height_m: f64,
    /// The configurations, as predicted (not clamped).
    pub qs: Vec<Vec<f64>>,
    pub loss: f64,
}

pub struct ImitationModel {
    pub file: String,
    pub size: u32,
    /// Trajectories per image.
    pub k: usize,
    pub dof: usize,
    pub shipped: bool,
    plan: onnx::Plan,
}

impl std::fmt::Debug for ImitationModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImitationModel")
            .field("file", &self.file)
            .field("size", &self.size)
            .field("k", &self.k)
            .finish()
    }
}

/// The shipped model's bytes and the name it is known by.
pub const SHIPPED: &[u8] = include_bytes!("../../../../assets/models/imitation.onnx");
pub const SHIPPED_NAME: &str = "assets/models/imitation.onnx";

impl ImitationModel {
    /// Loads a model from its bytes; `Err` says what is wrong with it.
    pub fn from_bytes(bytes: &[u8], file: &str) -> std::result::Result<ImitationModel, String> {
        onnx::guarded(|| Self::from_bytes_unguarded(bytes, file))
    }

    fn from_bytes_unguarded(bytes: &[u8], file: &str) -> std::result::Result<ImitationModel, String> {
        let model = onnx::read(bytes, 2, 2, "2 inputs (image, waypoints) and 2 outputs (trajectories, losses)")?;
        let dims = onnx::input_dims(&model, 0)?;
        let Some(size) = onnx::image_side(dims.as_deref(), 1) else {
            return Err(format!("input 0 (image) shape {:?}: expected [1, 4, S, S]", dims.as_deref()));
        };
        let wp = [1, WAYPOINTS, WAYPOINT_FEATURES];
        let plan = onnx::optimise(model, &[&[1, 4, size, size], &wp])
            .map_err(|e| format!("tract cannot run it (inputs [1, 4, {size}, {size}] and {wp:?}): {e}"))?;
        let shape = |i: usize| -> std::result::Result<Vec<usize>, String> {
            onnx::output_dims(&plan, i)?.ok_or_else(|| format!("output {i} has no fixed shape"))
        };
        let (t, l) = (shape(0)?, shape(1)?);
        let (k, width) = match (t.as_slice(), l.as_slice()) {
            ([1, k, w], [1, k2]) if k == k2 && *k > 0 => (*k, *w),
            _ => return Err(format!("outputs {t:?} and {l:?}: expected [1, K, 3 + 10 · dof] and [1, K]")),
        };
        if width <= 3 || (width - 3) % WAYPOINTS != 0 {
            return Err(format!("output 0 has {width} values per trajectory: expected 3 + 10 · dof"));
        }
        Ok(ImitationModel {
            file: file.into(),
            size: size as u32,
            k,
            dof: (width - 3) / WAYPOINTS,
            shipped: false,
            plan,
        })
    }

    /// The shipped model (`imitation` without a file).
    pub fn shipped() -> Result<ImitationModel> {
        let mut m = ImitationModel::from_bytes(SHIPPED, SHIPPED_NAME)
            .map_err(|e| Error::internal(format!("the shipped model {SHIPPED_NAME}: {e}")))?;
        m.shipped = true;
        Ok(m)
    }

    pub fn name(&self) -> String {
        if self.shipped { "imitation".into() } else { format!("imitation:{}", self.file) }
    }

    /// Runs the model on an image tensor and a waypoint tensor: (trajectories, losses) as the
    /// model gives them.
    pub fn run(&self, image: &[f32], waypoints: &[f32]) -> Result<(Vec<f32>, Vec<f32>)> {
        let s = self.size as usize;
        let inputs: [(&[usize], &[f32]); 2] = [(&[1, 4, s, s], image), (&[1, WAYPOINTS, WAYPOINT_FEATURES], waypoints)];
        let mut out = onnx::run(&self.plan, &self.file, &inputs)?.into_iter();
        match (out.next(), out.next()) {
            (Some(t), Some(l)) => Ok((t, l)),
            _ => Err(Error::invalid(&self.file, "model", "expected 2 outputs (trajectories, losses)")),
        }
    }

    /// The model's inputs for the checker's object in `scene` (closed part in place): the image
    /// (view 0 unless given) and the waypoints in its camera's frame.
    pub fn inputs(&self, checker: &Checker, scene: &Scene, image: ImageSource) -> Result<(Vec<f32>, Vec<f32>)> {
        if checker.waypoints.len() != WAYPOINTS {
            return Err(Error::mismatch(format!(
                "model {} takes {WAYPOINTS} waypoints, {} has {}",
                self.file,
                checker.obj.id,
                checker.waypoints.len()
            )));
        }
        let view = image.view(scene, checker.obj, self.size);
        Ok((input_tensor(&view), waypoint_tensor(&view.camera, &checker.waypoints)))
    }

    /// The K trajectories the model predicts, in its output order.
    pub fn predict(&self, checker: &Checker, scene: &Scene, image: ImageSource) -> Result<Vec<Predicted>> {
        let dof = checker.robots[0].robot.kin.dof();
        if dof != self.dof {
            return Err(Error::mismatch(format!(
                "model {} predicts {} joints, the robot has {dof}",
                self.file, self.dof
            )));
        }
        let (x, wp) = self.inputs(checker, scene, image)?;
        let (t, l) = self.run(&x, &wp)?;
        let width = 3 + WAYPOINTS * dof;
        Ok(t.chunks(width)
            .zip(l)
            .map(|(x, loss)| Predicted {
                row: x[0] as f64,
                col: x[1] as f64,
                height_m: x[2] as f64,
                qs: x[3..].chunks(dof).map(|q| q.iter().map(|&v| v as f64).collect()).collect(),
                loss: loss as f64,
            })
            .collect())
    }
}

/// Waypoints in the camera frame, 10 × 9 float32: position (m), then the first two columns of
/// the rotation (a continuous encoding of it).
pub fn waypoint_tensor(camera: &Camera, waypoints: &[Pose]) -> Vec<f32> {
    let inv = camera.pose.inverse();
    waypoints
        .iter()
        .flat_map(|w| {
            let p = inv * w;
            let r = p.rotation.to_rotation_matrix();
            let m = r.matrix();
            let t = p.translation.vector;
            [t.x, t.y, t.z, m[(0, 0)], m[(1, 0)], m[(2, 0)], m[(0, 1)], m[(1, 1)], m[(2, 1)]]
        })
        .map(|v| v as f32)
        .collect()
}

/// A predicted trajectory as the robot runs it: the nearest column height of the grid, the
/// base at the predicted grid coordinates, the configurations clamped to the joint limits.
pub fn placed(checker: &Checker, p: &Predicted) -> (usize, Pose, Vec<Vec<f64>>) {
    let heights = &checker.grid.heights;
    let height = (0..heights.len())
        .min_by(|&a, &b| (heights[a] - p.height_m).abs().total_cmp(&(heights[b] - p.height_m).abs()))
        .unwrap_or(0);
    let base = checker.grid.base_pose_at(checker.obj, p.row, p.col, 0.0);
    let kin = &checker.robots[height].robot.kin;
    let (lo, hi) = (kin.lower(), kin.upper());
    let qs = p.qs.iter().map(|q| q.iter().enumerate().map(|(j, v)| v.clamp(lo[j], hi[j])).collect()).collect();
    (height, base, qs)
}

/// The search of the imitation baseline: the predicted trajectories, lowest predicted loss
/// first (ties by output order), each checked as given, until the first feasible one or
/// `max_tries`.
pub fn search_imitation(
    checker: &Checker,
    model: &ImitationModel,
    scene: &Scene,
    image: ImageSource,
    max_tries: usize,
) -> Result<SearchResult> {
    let t = Instant::now();
    let preds = model.predict(checker, scene, image)?;
    let mut ord: Vec<usize> = (0..preds.len()).collect();
    let key = |i: usize| if preds[i].loss.is_nan() { f64::INFINITY } else { preds[i].loss };
    ord.sort_by(|&a, &b| key(a).total_cmp(&key(b)).then(a.cmp(&b)));
    let mut tries = Vec::new();
    let mut found = None;
    for &i in ord.iter().take(max_tries) {
        let (height, base, qs) = placed(checker, &preds[i]);
        let report = checker.check_given(height, &base, &qs);
        let ok = report.success();
        tries.push(Try {
            index: None,
            height,
            arm: None,
            base,
            theta0: qs[0].clone(),
            score: -preds[i].loss,
            outcome: report.outcome,
            given: Some(qs),
        });
        if ok {
            found = Some(tries.len() - 1);
            break;
        }
    }
    Ok(SearchResult { tries, found, ik_attempts: 0, seconds: t.elapsed().as_secs_f64() })
}

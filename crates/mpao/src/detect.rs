//! The face and handle detector: from one RGB-D view (the paper's marker drawn on one handle),
//! every articulated part's face (4 corners), handle (2 ends), family and whether the marker is
//! on it — the 2D annotation a person would click, for `lift`. An ONNX model (CenterNet-style
//! key-point heat maps, trained by `train/detector.py`) run by tract; the shipped one is
//! `assets/models/detector.onnx` (card: `assets/models/detector.json`).
//!
//! Model. Input 1 × 4 × S × S (`render::input_tensor` of the view fitted to S, `fit_view`).
//! Output 1 × `CHANNELS` × S/`STRIDE` × S/`STRIDE`, per output cell:
//! - `CH_CENTRE`..+4: logits of a face centre (the mean of its 4 corners) in this cell, per
//!   family (`FAMILIES`);
//! - `CH_MARKED`: logit that the face centred here carries the marker;
//! - `CH_REG`..+12: from the cell's centre to each key point (`KEYPOINTS`: the corners in image
//!   order — `lift::order_quad`: top-left first for an upright face — then the handle's ends,
//!   left one first, upper one first for an upright bar), in input pixels / `REG_SCALE`;
//! - `CH_KP`..+6: logits of each key point in this cell;
//! - `CH_KP_OFF`..+12: where in its cell each key point lies (x, y in 0–1).
//!
//! Decoding (`decode`): centres are local maxima (3 × 3) of the best family's probability above
//! a threshold; each key point is first where the centre regresses it, then moved to the
//! strongest peak of its own heat map within `SNAP_CELLS` of that (its sub-cell offset added),
//! where that peak is above `KP_THRESHOLD` — the heat maps are sharper than a regression over
//! half a face.

use crate::error::{Error, Result};
use crate::lift::{Annotation2d, Line, Quad, order_quad, project_annotation};
use crate::object::{ArticulatedObject, ArticulationType, Family};
use crate::onnx::{Plan, image_model, run_image};
use crate::render::{Camera, View, fit_view, input_tensor};
use serde::Serialize;

pub const STRIDE: usize = 4;
pub const FAMILIES: [Family; 4] = [Family::Prismatic, Family::VerticalHinge, Family::DownHinge, Family::UpHinge];
pub const KEYPOINTS: usize = 6;
pub const CH_CENTRE: usize = 0;
pub const CH_MARKED: usize = 4;
pub const CH_REG: usize = 5;
pub const CH_KP: usize = CH_REG + 2 * KEYPOINTS;
pub const CH_KP_OFF: usize = CH_KP + KEYPOINTS;
pub const CHANNELS: usize = CH_KP_OFF + 2 * KEYPOINTS;
pub const REG_SCALE: f64 = 32.0;
/// Centre probability above which a face is reported (before `--min-score`).
pub const CENTRE_THRESHOLD: f64 = 0.3;
pub const KP_THRESHOLD: f64 = 0.1;
pub const SNAP_CELLS: i64 = 2;

/// The shipped model's bytes and the name it is known by.
pub const SHIPPED: &[u8] = include_bytes!("../../../assets/models/detector.onnx");
pub const SHIPPED_NAME: &str = "assets/models/detector.onnx";

/// One part as the detector (or the truth, for training) sees it in an image: image points in
/// that image's pixels.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Detection {
    /// Centre probability (0–1); 1 for a true target.
    pub score: f64,
    pub family: Family,
    /// Probability that the marker is on this part's handle (1 or 0 for a true target).
    pub marked: f64,
    /// Corners in image order (`lift::order_quad`).
    pub face: Quad,
    /// Handle ends, ordered (`order_line`).
    pub handle: Line,
}

/// The handle's ends in the detector's order: left one first; for a line steeper than 45°,
/// upper one first.
pub fn order_line(l: &Line) -> Line {
    let (dx, dy) = (l[1][0] - l[0][0], l[1][1] - l[0][1]);
    let swap = if dx.abs() >= dy.abs() { dx < 0.0 } else { dy < 0.0 };
    if swap { [l[1], l[0]] } else { *l }
}

/// The true parts a view shows (the detector's training targets): each object whose face centre
/// lies inside the image and whose face the depth image sees (at least 2 of 5 points — the
/// centre and halfway to each corner — within 3 cm of the face); `marked` is the id of the
/// object under the marker.
pub fn targets(cam: &Camera, depth: &[f32], objects: &[ArticulatedObject], marked: &str) -> Vec<Detection> {
    let (w, h) = (cam.width as usize, cam.height as usize);
    let mut out = Vec::new();
    for obj in objects {
        let Some((face, handle)) = project_annotation(cam, obj) else { continue };
        let c3 = obj.face.iter().fold(nalgebra::Vector3::zeros(), |s, p| s + p.coords) / 4.0;
        let probes = std::iter::once(c3).chain(obj.face.iter().map(|p| (p.coords + c3) / 2.0));
        let seen = probes
            .filter(|p| {
                let Some((u, v, z)) = cam.project(&nalgebra::Point3::from(*p)) else { return false };
                if u < 0.0 || v < 0.0 || u >= w as f64 || v >= h as f64 {
                    return false;
                }
                let d = depth[v as usize * w + u as usize] as f64;
                d > 0.0 && (d - z).abs() <= 0.03
            })
            .count();
        let q = order_quad(&face);
        let centre = quad_centre(&q);
        if seen < 2 || centre[0] < 0.0 || centre[1] < 0.0 || centre[0] >= w as f64 || centre[1] >= h as f64 {
            continue;
        }
        out.push(Detection {
            score: 1.0,
            family: obj.articulation.family(),
            marked: (obj.id == marked) as u8 as f64,
            face: q,
            handle: order_line(&handle),
        });
    }
    out
}

pub fn quad_centre(q: &Quad) -> [f64; 2] {
    q.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0] / 4.0, a[1] + p[1] / 4.0])
}

fn sigmoid(x: f32) -> f64 {
    1.0 / (1.0 + (-x as f64).exp())
}

/// The detections in a model output (`CHANNELS` × n × n, row-major, for an input of n ·
/// `STRIDE` pixels), in input pixels, best first; centres below `min_score` are dropped.
pub fn decode(out: &[f32], n: usize, min_score: f64) -> Vec<Detection> {
    let at = |c: usize, y: usize, x: usize| out[(c * n + y) * n + x];
    let centre = |y: usize, x: usize| {
        (0..FAMILIES.len())
            .map(|f| (f, sigmoid(at(CH_CENTRE + f, y, x))))
            .fold((0, 0.0), |b, c| if c.1 > b.1 { c } else { b })
    };
    let mut found = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let (f, p) = centre(y, x);
            if p < min_score.max(f64::MIN_POSITIVE) {
                continue;
            }
            let peak = (y.saturating_sub(1)..(y + 2).min(n))
                .all(|yy| (x.saturating_sub(1)..(x + 2).min(n)).all(|xx| (yy, xx) == (y, x) || centre(yy, xx).1 <= p));
            if !peak {
                continue;
            }
            let s = STRIDE as f64;
            let (cx, cy) = ((x as f64 + 0.5) * s, (y as f64 + 0.5) * s);
            let mut kp = [[0.0; 2]; KEYPOINTS];
            for (k, p) in kp.iter_mut().enumerate() {
                let guess = [
                    cx + at(CH_REG + 2 * k, y, x) as f64 * REG_SCALE,
                    cy + at(CH_REG + 2 * k + 1, y, x) as f64 * REG_SCALE,
                ];
                *p = snap(out, n, k, guess);
            }
            found.push(Detection {
                score: p,
                family: FAMILIES[f],
                marked: sigmoid(at(CH_MARKED, y, x)),
                face: [kp[0], kp[1], kp[2], kp[3]],
                handle: [kp[4], kp[5]],
            });
        }
    }
    found.sort_by(|a, b| b.score.total_cmp(&a.score));
    found
}

/// Key point `k` moved from `guess` (input pixels) to its heat map's strongest peak near it.
fn snap(out: &[f32], n: usize, k: usize, guess: [f64; 2]) -> [f64; 2] {
    let at = |c: usize, y: usize, x: usize| out[(c * n + y) * n + x];
    let s = STRIDE as f64;
    let (gx, gy) = ((guess[0] / s).floor() as i64, (guess[1] / s).floor() as i64);
    let mut best: Option<(f64, usize, usize)> = None;
    for y in gy - SNAP_CELLS..=gy + SNAP_CELLS {
        for x in gx - SNAP_CELLS..=gx + SNAP_CELLS {
            if y < 0 || x < 0 || y >= n as i64 || x >= n as i64 {
                continue;
            }
            let (y, x) = (y as usize, x as usize);
            let p = sigmoid(at(CH_KP + k, y, x));
            if p >= KP_THRESHOLD && best.is_none_or(|b| p > b.0) {
                best = Some((p, y, x));
            }
        }
    }
    match best {
        Some((_, y, x)) => [
            (x as f64 + (at(CH_KP_OFF + 2 * k, y, x) as f64).clamp(0.0, 1.0)) * s,
            (y as f64 + (at(CH_KP_OFF + 2 * k + 1, y, x) as f64).clamp(0.0, 1.0)) * s,
        ],
        None => guess,
    }
}

impl Detection {
    /// The articulation type the family and the handle imply: a door hinges on the side away
    /// from its handle (along the face's top edge in the image).
    pub fn articulation(&self) -> ArticulationType {
        match self.family {
            Family::Prismatic => ArticulationType::Prismatic,
            Family::DownHinge => ArticulationType::DownHinge,
            Family::UpHinge => ArticulationType::UpHinge,
            Family::VerticalHinge => {
                let c = quad_centre(&self.face);
                let right = [self.face[1][0] - self.face[0][0], self.face[1][1] - self.face[0][1]];
                let m = [(self.handle[0][0] + self.handle[1][0]) / 2.0, (self.handle[0][1] + self.handle[1][1]) / 2.0];
                if (m[0] - c[0]) * right[0] + (m[1] - c[1]) * right[1] < 0.0 {
                    ArticulationType::VerticalHingeRight
                } else {
                    ArticulationType::VerticalHingeLeft
                }
            }
        }
    }

    /// As a 2D annotation for `lift`, typed by the detection.
    pub fn annotation(&self, id: &str, scene: &str) -> Annotation2d {
        Annotation2d {
            id: id.to_string(),
            scene: scene.to_string(),
            face: self.face,
            handle: self.handle,
            articulation: Some(self.articulation()),
            category: None,
        }
    }
}

pub struct Detector {
    /// The model file, for names and error messages.
    pub file: String,
    /// Side of the square input image (pixels).
    pub size: u32,
    plan: Plan,
}

impl std::fmt::Debug for Detector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Detector").field("file", &self.file).field("size", &self.size).finish()
    }
}

impl Detector {
    /// Loads a model from its bytes; `Err` says what is wrong with it (not ONNX, an input that is
    /// not 1 × 4 × S × S float32 with S a multiple of `STRIDE`, an output that is not 1 ×
    /// `CHANNELS` × S/`STRIDE` × S/`STRIDE`, an operator tract lacks).
    pub fn from_bytes(bytes: &[u8], file: &str) -> std::result::Result<Detector, String> {
        let (size, plan) = image_model(bytes, STRIDE)?;
        let s = size as usize;
        let out = plan.model().output_fact(0).map_err(|e| e.to_string())?;
        let want = [1, CHANNELS, s / STRIDE, s / STRIDE];
        if out.shape.as_concrete() != Some(&want[..]) {
            return Err(format!("output shape {:?}: expected {want:?}", out.shape));
        }
        Ok(Detector { file: file.to_string(), size, plan })
    }

    /// The shipped model.
    pub fn shipped() -> Result<Detector> {
        Detector::from_bytes(SHIPPED, SHIPPED_NAME)
            .map_err(|e| Error::internal(format!("the shipped model {SHIPPED_NAME}: {e}")))
    }

    /// The model's raw output for an input tensor (1 × 4 × S × S values).
    pub fn run(&self, x: &[f32]) -> Result<Vec<f32>> {
        run_image(&self.plan, self.size, &self.file, x)
    }

    /// The parts a view shows, in the view's own pixels, best first. The model sees the view's
    /// centred square fitted to its size; detections outside that square cannot be.
    pub fn detect(&self, view: &View, min_score: f64) -> Result<Vec<Detection>> {
        let fitted = fit_view(view, self.size);
        let out = self.run(&input_tensor(&fitted))?;
        // `fit_view`'s crop: the centred square (integer offsets), scaled.
        let (w, h) = (view.camera.width, view.camera.height);
        let side = w.min(h);
        let (ox, oy) = (((w - side) / 2) as f64, ((h - side) / 2) as f64);
        let scale = side as f64 / self.size as f64;
        Ok(decode(&out, self.size as usize / STRIDE, min_score)
            .into_iter()
            .map(|d| {
                let f =
                    |p: [f64; 2]| [(p[0] * scale + ox).clamp(0.0, w as f64), (p[1] * scale + oy).clamp(0.0, h as f64)];
                Detection { face: d.face.map(f), handle: d.handle.map(f), ..d }
            })
            .collect())
    }
}

/// How detections match the true parts of a view (`targets`): a part is found when a
/// detection's centre lies inside its face, a detection is on a part when its centre lies inside
/// one; the marker is right when the most likely marked detection lies inside the marked part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Matches {
    pub parts: usize,
    pub found: usize,
    pub detections: usize,
    pub on_part: usize,
    /// None when no part is marked or nothing was detected.
    pub marker_right: Option<bool>,
}

pub fn matches(dets: &[Detection], truth: &[Detection]) -> Matches {
    let inside = |d: &Detection, t: &Detection| crate::lift::point_in_quad(&order_quad(&t.face), quad_centre(&d.face));
    let marked_truth = truth.iter().find(|t| t.marked > 0.5);
    Matches {
        parts: truth.len(),
        found: truth.iter().filter(|t| dets.iter().any(|d| inside(d, t))).count(),
        detections: dets.len(),
        on_part: dets.iter().filter(|d| truth.iter().any(|t| inside(d, t))).count(),
        marker_right: marked_truth.zip(marked(dets)).map(|(t, d)| inside(d, t)),
    }
}

/// Marker probability a detection needs to be the face under the marker.
pub const MARKED_THRESHOLD: f64 = 0.5;

/// The detection the marker is on: the most likely marked one, when it is likely
/// (`MARKED_THRESHOLD`); none otherwise — a face the marker is not on must not stand in for it.
pub fn marked(dets: &[Detection]) -> Option<&Detection> {
    dets.iter().max_by(|a, b| a.marked.total_cmp(&b.marked)).filter(|d| d.marked >= MARKED_THRESHOLD)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model output (n × n cells) that says exactly `parts`: centre logits at their centre
    /// cells, regressions to every key point, key-point logits and sub-cell offsets.
    fn encode(parts: &[Detection], n: usize, with_heat: bool) -> Vec<f32> {
        let mut out = vec![-12.0f32; CHANNELS * n * n];
        let idx = |c: usize, y: usize, x: usize| (c * n + y) * n + x;
        for c in [CH_REG, CH_KP_OFF] {
            for k in 0..2 * KEYPOINTS {
                for i in 0..n * n {
                    out[(c + k) * n * n + i] = 0.0;
                }
            }
        }
        let s = STRIDE as f64;
        for p in parts {
            let c = quad_centre(&p.face);
            let (x, y) = ((c[0] / s) as usize, (c[1] / s) as usize);
            let f = FAMILIES.iter().position(|f| *f == p.family).unwrap();
            out[idx(CH_CENTRE + f, y, x)] = 3.0;
            out[idx(CH_MARKED, y, x)] = if p.marked > 0.5 { 4.0 } else { -4.0 };
            let kps: Vec<[f64; 2]> = p.face.iter().chain(&p.handle).copied().collect();
            for (k, q) in kps.iter().enumerate() {
                out[idx(CH_REG + 2 * k, y, x)] = ((q[0] - (x as f64 + 0.5) * s) / REG_SCALE) as f32;
                out[idx(CH_REG + 2 * k + 1, y, x)] = ((q[1] - (y as f64 + 0.5) * s) / REG_SCALE) as f32;
                if with_heat {
                    let (kx, ky) = ((q[0] / s).floor() as usize, (q[1] / s).floor() as usize);
                    out[idx(CH_KP + k, ky, kx)] = 2.0;
                    out[idx(CH_KP_OFF + 2 * k, ky, kx)] = (q[0] / s - kx as f64) as f32;
                    out[idx(CH_KP_OFF + 2 * k + 1, ky, kx)] = (q[1] / s - ky as f64) as f32;
                }
            }
        }
        out
    }

    fn part(x0: f64, y0: f64, w: f64, h: f64, family: Family, marked: f64, handle_x: f64) -> Detection {
        Detection {
            score: 1.0,
            family,
            marked,
            face: [[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]],
            handle: [[handle_x - 5.3, y0 + 10.2], [handle_x + 5.1, y0 + 10.7]],
        }
    }

    #[test]
    fn decoding_an_encoded_output_gives_back_its_parts() {
        let n = 32;
        let parts = [
            part(10.3, 12.7, 50.2, 30.1, Family::Prismatic, 0.0, 35.0),
            part(70.9, 20.2, 30.4, 80.6, Family::VerticalHinge, 1.0, 95.0),
        ];
        for heat in [true, false] {
            let got = decode(&encode(&parts, n, heat), n, CENTRE_THRESHOLD);
            assert_eq!(got.len(), 2, "heat maps {heat}");
            for p in &parts {
                let d = got.iter().find(|d| d.family == p.family).expect("family found");
                for (a, b) in d.face.iter().chain(&d.handle).zip(p.face.iter().chain(&p.handle)) {
                    assert!((a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4, "{a:?} vs {b:?} (heat {heat})");
                }
                assert!((d.score - 1.0 / (1.0 + (-3.0f64).exp())).abs() < 1e-9);
            }
            assert_eq!(marked(&got).unwrap().family, Family::VerticalHinge);
        }
        // Below the threshold nothing is reported.
        assert!(decode(&encode(&parts, n, true), n, 0.99).is_empty());
    }

    #[test]
    fn key_points_snap_to_their_heat_map_peaks_not_further_than_the_snap_radius() {
        let n = 32;
        let p = part(20.0, 20.0, 60.0, 40.0, Family::Prismatic, 1.0, 50.0);
        let mut out = encode(std::slice::from_ref(&p), n, true);
        // The centre's regression of corner 0 is 1.5 cells off: the heat map puts it back.
        let c = quad_centre(&p.face);
        let (x, y) = ((c[0] / 4.0) as usize, (c[1] / 4.0) as usize);
        out[(CH_REG * n + y) * n + x] += (1.5 * STRIDE as f64 / REG_SCALE) as f32;
        let d = &decode(&out, n, CENTRE_THRESHOLD)[0];
        assert!((d.face[0][0] - 20.0).abs() < 1e-4, "{:?}", d.face[0]);
        // 4 cells off is beyond the snap radius: the regression stands.
        out[(CH_REG * n + y) * n + x] += (2.5 * STRIDE as f64 / REG_SCALE) as f32;
        let d = &decode(&out, n, CENTRE_THRESHOLD)[0];
        assert!((d.face[0][0] - 36.0).abs() < 1e-4, "{:?}", d.face[0]);
    }

    #[test]
    fn doors_hinge_away_from_their_handle_and_lines_are_ordered() {
        let right = part(0.0, 0.0, 40.0, 100.0, Family::VerticalHinge, 0.0, 35.0);
        let left = part(0.0, 0.0, 40.0, 100.0, Family::VerticalHinge, 0.0, 5.0);
        assert_eq!(right.articulation(), ArticulationType::VerticalHingeLeft);
        assert_eq!(left.articulation(), ArticulationType::VerticalHingeRight);
        assert_eq!(order_line(&[[5.0, 1.0], [1.0, 2.0]]), [[1.0, 2.0], [5.0, 1.0]]);
        assert_eq!(order_line(&[[1.0, 9.0], [2.0, 1.0]]), [[2.0, 1.0], [1.0, 9.0]]);
        let a = right.annotation("x", "s");
        assert_eq!(a.articulation, Some(ArticulationType::VerticalHingeLeft));
    }
}

//! Lifts checked against the truth: an object's annotation as a camera sees it, the true
//! annotation of a view, a lift's errors against the object it should give, and the round trip.

use super::*;

/// The image points of an object's annotation as a camera sees them: the 4 face corners (in
/// the face's order) and the handle's ends (a knob's or lid tip's: the point twice). None when
/// a point is behind the camera.
pub fn project_annotation(cam: &Camera, obj: &ArticulatedObject) -> Option<(Quad, Line)> {
    let px = |p: &Point3<f64>| cam.project(p).map(|(u, v, _)| [u, v]);
    let face = [px(&obj.face[0])?, px(&obj.face[1])?, px(&obj.face[2])?, px(&obj.face[3])?];
    let (a, b) = match (obj.handle.direction, obj.articulation) {
        (Some(d), t) if t != ArticulationType::UpHinge => {
            let h = d.into_inner() * (obj.handle.length / 2.0);
            (obj.handle.point - h, obj.handle.point + h)
        }
        _ => {
            // A lid's tip: the edge point above it, on the top; a knob: its centre.
            let p = if obj.articulation == ArticulationType::UpHinge {
                obj.handle.point + obj.normal().into_inner() * (obj.thickness / 2.0)
            } else {
                obj.handle.point
            };
            let s = obj.u().normalize() * 0.01;
            (p - s, p + s)
        }
    };
    Some((face, [px(&a)?, px(&b)?]))
}

/// The annotation a perfect annotator clicks for an object on a camera's image: its projected
/// corners (in the face's order) and handle ends (`project_annotation`), with the object's type
/// and category when `typed` (an image alone lacks them). None when a point is behind the camera.
pub fn true_annotation(cam: &Camera, truth: &ArticulatedObject, typed: bool) -> Option<Annotation2d> {
    let (face, handle) = project_annotation(cam, truth)?;
    Some(Annotation2d {
        id: truth.id.clone(),
        scene: truth.scene.clone(),
        face,
        handle,
        articulation: typed.then_some(truth.articulation),
        category: typed.then_some(truth.category),
    })
}

/// How far a lifted object is from the truth: mean corner distance (corners compared in the
/// face's order, so a wrongly ordered face counts), handle point distance (m), angle between
/// the normals (rad), and the mean distance of the `NUM_WAYPOINTS` waypoints (the grasp's path
/// from closed to open, the lifted object's range its own: a lift keeps the truth's) — the
/// paper's "waypoint error".
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LiftError {
    pub corner: f64,
    pub handle: f64,
    pub normal: f64,
    pub waypoint: f64,
}

pub fn lift_error(lifted: &ArticulatedObject, truth: &ArticulatedObject) -> LiftError {
    use crate::object::articulation::{Articulation, NUM_WAYPOINTS};
    let corner = lifted.face.iter().zip(&truth.face).map(|(a, b)| (a - b).norm()).sum::<f64>() / 4.0;
    let (a, b) =
        (Articulation::new(lifted).waypoints(NUM_WAYPOINTS), Articulation::new(truth).waypoints(NUM_WAYPOINTS));
    let waypoint = a.iter().zip(&b).map(|(p, q)| (p.translation.vector - q.translation.vector).norm()).sum::<f64>()
        / NUM_WAYPOINTS as f64;
    LiftError {
        corner,
        handle: (lifted.handle.point - truth.handle.point).norm(),
        normal: lifted.normal().dot(&truth.normal()).clamp(-1.0, 1.0).acos(),
        waypoint,
    }
}

/// The round trip of the paper's annotation process on a rendered view: the true corners and
/// handle projected into the image, each coordinate moved by up to `noise` px (uniform, from
/// `rng`), lifted with the given type (the annotation tool asks for it), compared with the
/// truth. Corners are passed in a rotated order, as clicks come in any order. The opening range
/// and thickness, which no image shows, are the truth's (the dataset adds them, as the type);
/// with `typed` false the annotation carries no type and `lift` guesses it.
pub fn round_trip(
    cam: &Camera,
    depth: &[f32],
    truth: &ArticulatedObject,
    noise: f64,
    typed: bool,
    rng: &mut impl rand::Rng,
) -> Result<(ArticulatedObject, LiftReport, LiftError)> {
    let mut a = true_annotation(cam, truth, typed).ok_or_else(|| bad(&truth.id, "a point is behind the camera"))?;
    let mut jitter = |p: [f64; 2]| {
        let n = |x: f64, rng: &mut dyn rand::RngCore| {
            let r = if noise > 0.0 { rand::Rng::random_range(rng, -noise..=noise) } else { 0.0 };
            x + r
        };
        [n(p[0], rng), n(p[1], rng)]
    };
    let (face, handle) = (a.face, a.handle);
    a.face = [jitter(face[2]), jitter(face[3]), jitter(face[0]), jitter(face[1])];
    a.handle = [jitter(handle[0]), jitter(handle[1])];
    let (mut obj, report) = lift(cam, depth, &a)?;
    if let Some(r) = report.refused {
        return Err(bad(&truth.id, format!("lift refused: {r}")));
    }
    obj.range = truth.range;
    obj.thickness = truth.thickness;
    let err = lift_error(&obj, truth);
    Ok((obj, report, err))
}

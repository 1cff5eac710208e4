//! 2D → 3D lifting of an annotation (a face polygon and a handle line clicked on an image) with
//! the image's depth and camera, into an articulated object — the way the paper's dataset was
//! made, and the path from a detector's output (face mask, handle key points) to waypoints.
//!
//! Steps (`lift`):
//! 1. The 4 clicked corners are put in order around their centroid (clicks come in any order).
//!    Face pixels: pixel centres inside that quadrilateral, with depth, farther than 4 px from
//!    the handle line (the handle stands off the face).
//! 2. Their back-projected points get a plane: the one through three of them that most points lie
//!    within 1 cm of (RANSAC, 400 draws, seeded by the point count), among planes of the
//!    annotation's orientation (fronts within 25° of vertical, lids of horizontal; without a type
//!    a vertical one unless another has twice its support); then a total-least-squares fit
//!    (smallest eigenvector of the covariance) refitted 3 times on the points within 1 cm
//!    (inliers). A least-squares fit of all points would average the face with what stands in
//!    front of it (an island's top, a wall's side) into a plane of neither.
//! 3. A normal within 15° of horizontal is made horizontal (fronts are vertical), one within 15°
//!    of vertical is made vertical (lids), and it is turned towards the camera.
//! 4. Corners: each clicked corner's camera ray meets the plane (no step inwards: the plane
//!    comes from the interior pixels, the corner ray from the click itself).
//! 5. Made rectangular: in-plane axes "up" (world z in the plane; for a horizontal face, away
//!    from the camera, turned to the quadrilateral's edges) and "right" = up × normal; centre =
//!    the corners' mean, half extents = the mean distance of the corners from it along each
//!    axis; corners written bottom-left, bottom-right, top-right, top-left (`object` module).
//! 6. Type, when the annotation lacks it: width / height > 1.1 → drawer (prismatic); < 0.9 →
//!    door (vertical hinge on the side farther from the handle); in between by the handle: off
//!    centre sideways by more than a quarter of the width → door, else drawer.
//! 7. Handle: its standoff is the median height above the plane of the depth points at 25, 50
//!    and 75 % along the line (those at least 3 mm in front of the face; 3 cm when none is);
//!    the end rays meet the plane moved out by it; point = their midpoint, direction and length
//!    from them (shorter than 4 cm: a knob; within 10° of the face's horizontal or vertical:
//!    made parallel to it). Lids: the tip — the line's midpoint on the top, half the lid's
//!    thickness down.
//! 8. Hinge axis: for doors and down-hinges the face edge (implied); lids: the back edge.
//!
//! The report gives the plane's fit residual (RMS over inliers), the face pixels in front of and
//! behind the plane, and the reprojection error of the rectangle's corners and of the handle's
//! ends against the clicks (RMS, px); and refuses the lift (`Refusal`) when those numbers show
//! it went wrong: the face mostly hidden, the depth seeing through the plane, or the rectangle
//! not reprojecting onto the clicks.

use crate::error::{Error, Result};
use crate::object::{ArticulatedObject, ArticulationType, Axis, Category, Handle, HandleKind};
use crate::render::Camera;
use nalgebra::{Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};

mod check;
mod plane;
mod quad;

pub use check::{LiftError, lift_error, project_annotation, round_trip, true_annotation};
use plane::{Facing, Plane, fit, ransac};
use quad::{inside, seg_dist};
pub use quad::{order_quad, point_in_quad, quad_area, quad_bounds};

/// 4 image points (px).
pub type Quad = [[f64; 2]; 4];
/// 2 image points (px).
pub type Line = [[f64; 2]; 2];

/// One part as clicked on an image (pixel coordinates, continuous: x right, y down from the
/// top-left corner of the image).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Annotation2d {
    pub id: String,
    pub scene: String,
    /// The face polygon's 4 corners, in any order.
    pub face: [[f64; 2]; 4],
    /// The handle line's two ends.
    pub handle: [[f64; 2]; 2],
    /// Articulation type and hinge side (2D annotations lack them; guessed when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub articulation: Option<ArticulationType>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub category: Option<Category>,
}

/// How well the lift went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LiftReport {
    /// Face pixels with depth, and how many of their points the plane kept (within 1 cm).
    pub face_pixels: usize,
    pub inliers: usize,
    /// RMS distance of the inliers from the plane (m).
    pub fit_residual: f64,
    /// Face pixels whose points lie more than 2 cm in front of the plane (towards the camera):
    /// something stands between the camera and the face.
    pub in_front: usize,
    /// Face pixels whose points lie more than 2 cm behind the plane: the depth sees past the
    /// face there (a polygon spilling over the face's edge, or a plane that is not the face's).
    pub behind: usize,
    /// Angle between the fitted normal and the one used (made horizontal or vertical), deg.
    pub snap_deg: f64,
    /// RMS image distance between the rectangle's corners and the clicked ones (px).
    pub corner_reprojection: f64,
    /// RMS image distance between the lifted handle's ends and the clicked ones (px).
    pub handle_reprojection: f64,
    /// Width / height of the rectangle.
    pub aspect: f64,
    /// The articulation type was guessed (not given).
    pub guessed_type: bool,
    /// Handle standoff used (m) and whether it was measured (else the 3 cm default).
    pub handle_standoff: f64,
    pub standoff_measured: bool,
    /// Why the lift must not be used (`Refusal`), when it must not; the object is still made,
    /// for inspection, but `mpao lift` does not write it and the importers and `lift-eval`
    /// count it as failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refused: Option<Refusal>,
}

/// A lift that went wrong in a way its own numbers show. Thresholds from the round trip on
/// generated datasets (`lift-eval --split all --noise 0,2,5,10`, seeds 31 and 47, 3020 lifts,
/// 960 px): lifts within 5 cm of the truth had ≥ 44 % of their face pixels on the plane, ≤ 13 %
/// behind it and corner reprojection ≤ 9.9 px (at 10 px click noise); each threshold is about
/// twice the worst of those.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum Refusal {
    /// Under `MIN_VISIBLE` of the face pixels lie on the plane: the face is mostly hidden (or
    /// not planar), and the plane rests on a sliver.
    Hidden { visible: f64 },
    /// Over `MAX_BEHIND` of the face pixels lie more than 2 cm behind the plane: the depth sees
    /// through it, so the plane is something in front of the face (an occluder's).
    SeenThrough { behind: f64 },
    /// The rectangle's corners reproject more than `MAX_REPROJECTION` of the image's side from
    /// the clicks: the plane is tilted against the face (a face seen on the wrong plane is no
    /// rectangle).
    Misprojected { rms_px: f64, limit_px: f64 },
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::Hidden { visible } => write!(
                f,
                "hidden: only {:.0} % of the face's pixels lie on its plane (at least {:.0} % needed)",
                visible * 100.0,
                MIN_VISIBLE * 100.0
            ),
            Refusal::SeenThrough { behind } => write!(
                f,
                "seen_through: {:.0} % of the face's pixels lie more than 2 cm behind its plane (at most {:.0} %): the plane is something in front of the face",
                behind * 100.0,
                MAX_BEHIND * 100.0
            ),
            Refusal::Misprojected { rms_px, limit_px } => write!(
                f,
                "misprojected: the face's corners reproject {rms_px:.1} px RMS from the clicks (at most {limit_px:.1} px): its plane is tilted against the face"
            ),
        }
    }
}

/// Refusal thresholds (see `Refusal`).
pub const MIN_VISIBLE: f64 = 0.2;
pub const MAX_BEHIND: f64 = 0.25;
/// As a fraction of the image's larger side (19 px at 960 px, 38 px at 1920 px).
pub const MAX_REPROJECTION: f64 = 0.02;

impl LiftReport {
    /// The refusal these numbers call for, if any (first: hidden, seen through, misprojected).
    pub fn judge(&self, image_side: u32) -> Option<Refusal> {
        let n = self.face_pixels.max(1) as f64;
        let visible = self.inliers as f64 / n;
        let behind = self.behind as f64 / n;
        let limit_px = MAX_REPROJECTION * image_side as f64;
        if visible < MIN_VISIBLE {
            Some(Refusal::Hidden { visible })
        } else if behind > MAX_BEHIND {
            Some(Refusal::SeenThrough { behind })
        } else if self.corner_reprojection > limit_px {
            Some(Refusal::Misprojected { rms_px: self.corner_reprojection, limit_px })
        } else {
            None
        }
    }
}

/// Inlier distance of the plane fit (m).
pub const INLIER: f64 = 0.01;
/// Face pixels this close to the handle line (px) are left out of the fit.
const HANDLE_MARGIN_PX: f64 = 4.0;
/// Depth points at least this far in front of the face (m) are on the handle.
const ON_HANDLE: f64 = 0.003;
const DEFAULT_STANDOFF: f64 = 0.03;
/// Face points this far in front of (behind) the plane, m, belong to something hiding the face
/// (something seen past it).
pub const IN_FRONT: f64 = 0.02;

fn bad(what: &str, msg: impl Into<String>) -> Error {
    Error::geometry(format!("annotation {what}"), msg.into())
}

/// The ray of image point (u, v) (continuous): eye and unit direction.
fn ray(cam: &Camera, u: f64, v: f64) -> (Point3<f64>, Vector3<f64>) {
    let eye = Point3::from(cam.pose.translation.vector);
    (eye, (cam.back_project(u, v, 1.0) - eye).normalize())
}

/// The handle's width across its line (m): at 25, 50 and 75 % along it, the extent of the
/// pixels on either side (0.5 px steps, up to 20 px) whose points stand at least `ON_HANDLE` off
/// the face, measured between their points; the median. 0 when none is found.
fn handle_width(cam: &Camera, depth: &[f32], plane: &Plane, line: &[[f64; 2]; 2]) -> f64 {
    let (w, h) = (cam.width as usize, cam.height as usize);
    let (p, q) = (line[0], line[1]);
    let len = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
    if len < 1e-9 {
        return 0.0;
    }
    let perp = [-(q[1] - p[1]) / len, (q[0] - p[0]) / len];
    let point = |x: f64, y: f64| -> Option<Point3<f64>> {
        if x < 0.0 || y < 0.0 {
            return None;
        }
        let (u, v) = (x.floor() as usize, y.floor() as usize);
        if u >= w || v >= h {
            return None;
        }
        let d = depth[v * w + u] as f64;
        let pt = cam.back_project(u as f64 + 0.5, v as f64 + 0.5, d);
        (d > 0.0 && plane.dist(&pt) >= ON_HANDLE && plane.dist(&pt) < 0.2).then_some(pt)
    };
    let mut widths: Vec<f64> = [0.25, 0.5, 0.75]
        .iter()
        .filter_map(|t| {
            let (x, y) = (p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t);
            point(x, y)?;
            let walk = |sign: f64| {
                let mut last = None;
                for k in 0..=40 {
                    let s = sign * k as f64 * 0.5;
                    match point(x + perp[0] * s, y + perp[1] * s) {
                        Some(pt) => last = Some(pt),
                        None => break,
                    }
                }
                last
            };
            let (a, b) = (walk(-1.0)?, walk(1.0)?);
            let d = b - a;
            // Across the bar, in the face plane; plus one pixel's footprint (the pixels at the
            // two edges are counted from their centres).
            let across = (d - plane.n * plane.n.dot(&d)).norm();
            let pixel = (cam.pose.inverse() * a).z / cam.fx;
            Some(across + pixel)
        })
        .collect();
    if widths.is_empty() {
        return 0.0;
    }
    widths.sort_by(f64::total_cmp);
    widths[widths.len() / 2]
}

/// Lifts one annotated part. `depth`: row-major metres along the camera z axis, 0 = none.
pub fn lift(cam: &Camera, depth: &[f32], a: &Annotation2d) -> Result<(ArticulatedObject, LiftReport)> {
    let (w, h) = (cam.width as usize, cam.height as usize);
    if depth.len() != w * h {
        return Err(bad("depth", format!("{} values for a {w} × {h} camera", depth.len())));
    }
    let all: Vec<[f64; 2]> = a.face.iter().chain(&a.handle).copied().collect();
    for p in &all {
        if !(p[0].is_finite() && p[1].is_finite()) || p[0] < 0.0 || p[1] < 0.0 || p[0] > w as f64 || p[1] > h as f64 {
            return Err(bad(&a.id, format!("point ({}, {}) outside the {w} × {h} image", p[0], p[1])));
        }
    }
    let quad = order_quad(&a.face);
    let area = quad_area(&quad);
    if area < 16.0 {
        return Err(bad(&a.id, format!("face polygon of {area:.1} px² (degenerate)")));
    }
    // 1. Face pixels.
    let (lo, hi) = quad_bounds(&quad);
    let mut pts = Vec::new();
    for v in (lo[1].floor().max(0.0) as usize)..(hi[1].ceil() as usize).min(h) {
        for u in (lo[0].floor().max(0.0) as usize)..(hi[0].ceil() as usize).min(w) {
            let (x, y) = (u as f64 + 0.5, v as f64 + 0.5);
            let d = depth[v * w + u] as f64;
            if d > 0.0
                && d.is_finite()
                && inside(&quad, x, y)
                && seg_dist([x, y], a.handle[0], a.handle[1]) > HANDLE_MARGIN_PX
            {
                pts.push(cam.back_project(x, y, d));
            }
        }
    }
    if pts.len() < 10 {
        return Err(bad(&a.id, format!("only {} face pixels with depth (at least 10 needed)", pts.len())));
    }
    // 2. Robust plane: the best-supported plane of the face's orientation (RANSAC), then the
    // least-squares refits on its inliers. A plain fit of all points averages the face with
    // what stands in front of it (an island top, a wall's side) into a plane of neither.
    let facing = Facing::of(a.articulation);
    let plane = match facing {
        Facing::Any => {
            // Without a type: a vertical plane unless another has more than twice its support
            // (the guess below only ever makes fronts; a lid seen from above keeps its top).
            match ransac(&pts, [Facing::Front, Facing::Any]) {
                [Some(f), Some(a)] if 2 * f.0 >= a.0 => Some(f),
                [_, a] => a,
            }
        }
        facing => ransac(&pts, [facing])[0],
    };
    let mut plane = plane
        .map(|(_, p)| p)
        .ok_or_else(|| bad(&a.id, format!("no plane {} among the {} face pixels", facing.describe(), pts.len())))?;
    let mut inl: Vec<Point3<f64>> = pts.clone();
    for _ in 0..3 {
        inl = pts.iter().filter(|p| plane.dist(p).abs() <= INLIER).copied().collect();
        if inl.len() < 10 {
            return Err(bad(&a.id, format!("the face pixels are not planar ({} within 1 cm of a plane)", inl.len())));
        }
        plane = fit(&inl);
    }
    // 3. Snap and orient.
    let eye = Point3::from(cam.pose.translation.vector);
    let centroid = Point3::from(inl.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / inl.len() as f64);
    let mut n = plane.n;
    let horizontal_face = n.z.abs() > 15f64.to_radians().cos();
    if n.z.abs() < 15f64.to_radians().sin() {
        n.z = 0.0;
        n = n.normalize();
    } else if horizontal_face {
        n = Vector3::z() * n.z.signum();
    }
    if n.dot(&(eye - centroid)) < 0.0 {
        n = -n;
    }
    let snap_deg = n.dot(&plane.n).abs().clamp(0.0, 1.0).acos().to_degrees();
    plane = Plane { n, d: n.dot(&centroid.coords) };
    let in_front = pts.iter().filter(|p| plane.dist(p) > IN_FRONT).count();
    let behind = pts.iter().filter(|p| plane.dist(p) < -IN_FRONT).count();
    let fit_residual = (inl.iter().map(|p| plane.dist(p).powi(2)).sum::<f64>() / inl.len() as f64).sqrt();
    // 4. Corners on the plane.
    let mut corners = Vec::with_capacity(4);
    for c in &quad {
        let (o, d) = ray(cam, c[0], c[1]);
        corners.push(plane.hit(&o, &d).ok_or_else(|| bad(&a.id, "a corner's ray misses the face plane"))?);
    }
    // 5. Rectangle.
    let centre = Point3::from(corners.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / 4.0);
    let up = if horizontal_face {
        let away = centre - eye;
        let away = (away - n * n.dot(&away)).try_normalize(1e-9).unwrap_or_else(|| n.cross(&Vector3::x()).normalize());
        // Turn to the quadrilateral's edges: the mean edge angle modulo 90°.
        let right0 = away.cross(&n);
        let (mut s4, mut c4) = (0.0, 0.0);
        for i in 0..4 {
            let e = corners[(i + 1) % 4] - corners[i];
            let ang = e.dot(&right0).atan2(e.dot(&away));
            s4 += (4.0 * ang).sin() * e.norm();
            c4 += (4.0 * ang).cos() * e.norm();
        }
        let t = s4.atan2(c4) / 4.0;
        (away * t.cos() + right0 * t.sin()).normalize()
    } else {
        let z = Vector3::z();
        (z - n * n.dot(&z)).normalize()
    };
    let right = up.cross(&n);
    let hw = corners.iter().map(|c| (c - centre).dot(&right).abs()).sum::<f64>() / 4.0;
    let hh = corners.iter().map(|c| (c - centre).dot(&up).abs()).sum::<f64>() / 4.0;
    if hw < 0.01 || hh < 0.01 {
        return Err(bad(&a.id, format!("face of {:.3} × {:.3} m (degenerate)", 2.0 * hw, 2.0 * hh)));
    }
    let face = [
        centre - right * hw - up * hh,
        centre + right * hw - up * hh,
        centre + right * hw + up * hh,
        centre - right * hw + up * hh,
    ];
    let aspect = hw / hh;
    // 7 (first): the handle's ends, needed for the type guess.
    let on_handle: Vec<f64> = [0.25, 0.5, 0.75]
        .iter()
        .filter_map(|t| {
            let (p, q) = (a.handle[0], a.handle[1]);
            let (x, y) = (p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t);
            let (u, v) = ((x.floor() as usize).min(w - 1), (y.floor() as usize).min(h - 1));
            let d = depth[v * w + u] as f64;
            (d > 0.0).then(|| plane.dist(&cam.back_project(x, y, d))).filter(|s| *s >= ON_HANDLE && *s < 0.2)
        })
        .collect();
    // A lid's "handle" is its front edge, on the top itself.
    let lid = a.articulation == Some(ArticulationType::UpHinge);
    let standoff_measured = !on_handle.is_empty() && !lid;
    let standoff = if lid {
        0.0
    } else if standoff_measured {
        let mut s = on_handle.clone();
        s.sort_by(f64::total_cmp);
        s[s.len() / 2]
    } else {
        DEFAULT_STANDOFF
    };
    // The depth sees the handle's front; its centre line lies half its thickness behind,
    // taken as its width across the line in the image (a round or square bar).
    let half_thickness = if standoff_measured { handle_width(cam, depth, &plane, &a.handle) / 2.0 } else { 0.0 };
    let standoff = (standoff - half_thickness).max(0.0);
    let out = Plane { n, d: plane.d + standoff };
    let mut ends = Vec::with_capacity(2);
    for e in &a.handle {
        let (o, d) = ray(cam, e[0], e[1]);
        ends.push(out.hit(&o, &d).ok_or_else(|| bad(&a.id, "a handle end's ray misses the face"))?);
    }
    let mid = Point3::from((ends[0].coords + ends[1].coords) / 2.0);
    // 6. Type.
    let side = (mid - centre).dot(&right);
    let guessed_type = a.articulation.is_none();
    let articulation = a.articulation.unwrap_or({
        let door = aspect < 0.9 || (aspect <= 1.1 && side.abs() > hw / 2.0);
        match (door, side < 0.0) {
            (false, _) => ArticulationType::Prismatic,
            // Handle on the left: hinge on the right.
            (true, true) => ArticulationType::VerticalHingeRight,
            (true, false) => ArticulationType::VerticalHingeLeft,
        }
    });
    let category = a.category.unwrap_or(match articulation {
        ArticulationType::Prismatic => Category::Drawer,
        ArticulationType::VerticalHingeLeft | ArticulationType::VerticalHingeRight => Category::CabinetDoor,
        ArticulationType::DownHinge => Category::Oven,
        ArticulationType::UpHinge => Category::ToiletLid,
    });
    let thickness = articulation.default_thickness();
    // 7. Handle.
    let handle = if articulation == ArticulationType::UpHinge {
        let top = ends.iter().map(|e| e - n * standoff).fold(Vector3::zeros(), |s, p| s + p.coords) / 2.0;
        Handle {
            point: Point3::from(top) - n * (thickness / 2.0),
            kind: HandleKind::Knob,
            direction: None,
            length: 0.0,
            synthesized: false,
        }
    } else {
        let d = ends[1] - ends[0];
        let d = d - n * n.dot(&d);
        let length = d.norm();
        // Bars run along the face's edges (horizontal or vertical on fronts): within 10° of
        // one, the bar is made parallel to it, as the normal is made horizontal.
        let d = [right, up]
            .iter()
            .find(|a| d.normalize().dot(a).abs() > 10f64.to_radians().cos())
            .map(|a| *a * d.dot(a).signum() * length)
            .unwrap_or(d);
        if length < 0.04 {
            Handle { point: mid, kind: HandleKind::Knob, direction: None, length: 0.0, synthesized: false }
        } else {
            Handle {
                point: mid,
                kind: HandleKind::Bar,
                direction: Some(Unit::new_normalize(d)),
                length,
                synthesized: false,
            }
        }
    };
    // 8. Axis.
    let axis = (articulation == ArticulationType::UpHinge)
        .then(|| Axis { origin: face[3], direction: Unit::new_normalize(face[2] - face[3]) });
    let obj = ArticulatedObject {
        id: a.id.clone(),
        scene: a.scene.clone(),
        category,
        articulation,
        face,
        handle,
        axis,
        range: articulation.default_range(),
        thickness,
        part: None,
    };
    // Reprojection against the clicks (each click to the nearest lifted corner).
    let px = |p: &Point3<f64>| cam.project(p).map(|(u, v, _)| [u, v]);
    let mut sq = 0.0;
    for c in &quad {
        let best = face
            .iter()
            .filter_map(px)
            .map(|q| (q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2))
            .fold(f64::INFINITY, f64::min);
        sq += best;
    }
    let corner_reprojection = (sq / 4.0).sqrt();
    let mut hs = 0.0;
    for (e, c) in ends.iter().zip(&a.handle) {
        let q = px(e).unwrap_or([f64::INFINITY; 2]);
        hs += (q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2);
    }
    let mut report = LiftReport {
        face_pixels: pts.len(),
        inliers: inl.len(),
        fit_residual,
        in_front,
        behind,
        snap_deg,
        corner_reprojection,
        handle_reprojection: (hs / 2.0).sqrt(),
        aspect,
        guessed_type,
        handle_standoff: standoff,
        standoff_measured,
        refused: None,
    };
    report.refused = report.judge(cam.width.max(cam.height));
    Ok((obj, report))
}

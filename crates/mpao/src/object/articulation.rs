//! Kinematic simulation of an articulated part: its rigid motion over the opening fraction
//! s ∈ [0, 1], its collision geometry, the handle's continuous 6-D path w(s), the waypoints
//! sampled from it, and the distance of any end-effector pose to that path.
//!
//! Hinges turn about `axis` in the sense that moves the handle towards the outward normal first
//! (doors swing towards the robot, lids lift). The gripper grasps the handle with its approach
//! axis (z) pointing into the face (−n), its x axis along the bar and the fingers (y) closing
//! across it, and keeps that pose relative to the moving part.

use super::{ArticulatedObject, ArticulationType, Axis, HandleKind};
use crate::math::{Pose, pose_distance};
use nalgebra::{Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

/// Number of waypoints the method uses.
pub const NUM_WAYPOINTS: usize = 10;

/// The part's collision geometry at the closed state, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum PartShape {
    /// A box: pose of its centre (axes u, v, n of the face) and half extents.
    Slab { pose: Pose, half_extents: Vector3<f64> },
    /// A convex plate given by its corner points (a toilet lid: straight back, rounded front).
    Plate { points: Vec<Point3<f64>> },
    /// The part's own body mesh (world coordinates when closed), placed by `pose`.
    Mesh { pose: Pose, part: std::sync::Arc<super::PartGeometry> },
}

/// Motion of a part, ready to evaluate: closed geometry, grasp pose, and the rigid motion.
#[derive(Debug, Clone)]
pub struct Articulation {
    pub kind: ArticulationType,
    pub range: f64,
    /// Signed hinge axis (turning about it by +angle opens), None for prismatic parts.
    pub axis: Option<Axis>,
    /// Opening direction of a prismatic part (the face normal).
    pub normal: Unit<Vector3<f64>>,
    /// Gripper pose at the handle when closed: w(0).
    pub grasp: Pose,
    /// Which of the handle's grasps `grasp` is (`super::grasp`; the paper's: 0).
    pub grasp_index: usize,
    pub shape: PartShape,
}

/// Distance of a pose to the handle path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathDistance {
    /// Opening fraction of the nearest path point.
    pub s: f64,
    pub translation: f64,
    pub rotation: f64,
}

impl PathDistance {
    /// The larger of its distances as a fraction of its tolerance: what tracking minimises,
    /// and at or above 1 exactly when a distance reaches its tolerance.
    pub fn ratio(&self, tol_t: f64, tol_r: f64) -> f64 {
        (self.translation / tol_t).max(self.rotation / tol_r)
    }
}

impl Articulation {
    pub fn new(obj: &ArticulatedObject) -> Self {
        let n = obj.normal();
        let axis = if obj.articulation.is_hinge() {
            let a = obj.axis.or_else(|| obj.edge_axis()).expect("validated: hinges have an axis");
            // Turn the sense so the handle moves out of the face first.
            let vel = a.direction.cross(&(obj.handle.point - a.origin));
            let dir = if vel.dot(&n) < 0.0 { -a.direction } else { a.direction };
            Some(Axis { origin: a.origin, direction: dir })
        } else {
            None
        };
        Articulation {
            kind: obj.articulation,
            range: obj.range,
            axis,
            normal: n,
            grasp: grasp_pose(obj),
            grasp_index: 0,
            shape: part_shape(obj),
        }
    }

    /// The articulation with grasp `g` of the handle (`super::grasp`) instead of the paper's:
    /// the same motion, the gripper held at that grasp's offset from the paper's grasp pose.
    pub fn with_grasp(obj: &ArticulatedObject, g: usize) -> crate::error::Result<Self> {
        let mut art = Articulation::new(obj);
        if g > 0 {
            let x = art.grasp.rotation * Vector3::x();
            art.grasp *= super::grasp::grasp(obj, &x, g)?.offset();
            art.grasp_index = g;
        }
        Ok(art)
    }

    /// Rigid motion that takes the closed part to opening `s` (clamped to [0, 1]).
    pub fn motion(&self, s: f64) -> Pose {
        let s = s.clamp(0.0, 1.0);
        match self.axis {
            None => Pose::from_parts(
                Translation3::from(self.normal.into_inner() * (s * self.range)),
                UnitQuaternion::identity(),
            ),
            Some(a) => {
                let rot = UnitQuaternion::from_axis_angle(&a.direction, s * self.range);
                let o = a.origin.coords;
                // x -> R (x - o) + o
                Pose::from_parts(Translation3::from(o - rot * o), rot)
            }
        }
    }

    /// Gripper pose on the handle path at opening `s` ∈ [0, 1]: w(s).
    ///
    /// A drawer facing −y pulls out along its face normal, so the grasp moves by `s · range`
    /// towards the robot and keeps its orientation:
    ///
    /// ```
    /// use mpao::object::articulation::Articulation;
    /// use mpao::object::{ArticulatedObject, ArticulationType, Category, Handle, HandleKind};
    /// use nalgebra::{Point3, Vector3};
    /// let drawer = ArticulatedObject {
    ///     id: "drawer".into(),
    ///     scene: "doc".into(),
    ///     category: Category::Drawer,
    ///     articulation: ArticulationType::Prismatic,
    ///     face: [[-0.2, 1.0, 0.5], [0.2, 1.0, 0.5], [0.2, 1.0, 0.7], [-0.2, 1.0, 0.7]].map(Point3::from),
    ///     handle: Handle { point: Point3::new(0.0, 0.96, 0.63), kind: HandleKind::Bar, direction: Some(Vector3::x_axis()), length: 0.2, synthesized: false },
    ///     axis: None,
    ///     range: 0.25,
    ///     thickness: 0.4,
    ///     part: None,
    /// };
    /// let art = Articulation::new(&drawer);
    /// let (w0, w1) = (art.path(0.0), art.path(1.0));
    /// let moved = w1.translation.vector - w0.translation.vector;
    /// assert!((moved - Vector3::new(0.0, -0.25, 0.0)).norm() < 1e-12);
    /// assert!(w0.rotation.angle_to(&w1.rotation) < 1e-12);
    /// ```
    pub fn path(&self, s: f64) -> Pose {
        self.motion(s) * self.grasp
    }

    /// The opening fractions of the waypoints: evenly spaced from closed (grasp) to fully open.
    pub fn waypoint_fractions(n: usize) -> Vec<f64> {
        (0..n).map(|k| if n > 1 { k as f64 / (n - 1) as f64 } else { 1.0 }).collect()
    }

    /// The `n` waypoints w_1..w_n (w_1 = grasp at closed, w_n = fully open).
    pub fn waypoints(&self, n: usize) -> Vec<Pose> {
        Self::waypoint_fractions(n).into_iter().map(|s| self.path(s)).collect()
    }

    /// Distance of `pose` to the path: the nearest path point by translation, and the rotation
    /// between `pose` and the path's pose there.
    pub fn path_distance(&self, pose: &Pose) -> PathDistance {
        let p = Point3::from(pose.translation.vector);
        let s = match self.axis {
            None => {
                let d = (p - Point3::from(self.grasp.translation.vector)).dot(&self.normal);
                if self.range > 0.0 { (d / self.range).clamp(0.0, 1.0) } else { 0.0 }
            }
            Some(a) => {
                let h = Point3::from(self.grasp.translation.vector);
                let ax = a.direction.into_inner();
                let r0 = (h - a.origin) - ax * ax.dot(&(h - a.origin));
                let rp = (p - a.origin) - ax * ax.dot(&(p - a.origin));
                if r0.norm() < 1e-12 || rp.norm() < 1e-12 || self.range <= 0.0 {
                    0.0
                } else {
                    let phi = ax.dot(&r0.cross(&rp)).atan2(r0.dot(&rp));
                    if (0.0..=self.range).contains(&phi) {
                        phi / self.range
                    } else {
                        // Outside the arc: the nearer end by angle (both ways round).
                        let to_start = phi.abs();
                        let to_end = {
                            let d = (phi - self.range).rem_euclid(std::f64::consts::TAU);
                            d.min(std::f64::consts::TAU - d)
                        };
                        if to_start <= to_end { 0.0 } else { 1.0 }
                    }
                }
            }
        };
        let (translation, rotation) = self.distance_at(pose, s);
        PathDistance { s, translation, rotation }
    }

    /// Distance of `pose` to the path point w(s) (translation, rotation).
    pub fn distance_at(&self, pose: &Pose, s: f64) -> (f64, f64) {
        pose_distance(pose, &self.path(s))
    }

    /// Tracking error against tolerances: is there one path point w(s) within both `tol_t` (m)
    /// and `tol_r` (rad) of `pose`? Searches s near the translation-nearest point for the s
    /// minimising max(translation / tol_t, rotation / tol_r) and reports that point.
    pub fn tracking(&self, pose: &Pose, tol_t: f64, tol_r: f64) -> PathDistance {
        self.tracking_from(self.path_distance(pose), pose, tol_t, tol_r)
    }

    /// How far from `near.s` the opening `tracking` reports can lie, from `near` alone (None
    /// where this gives no bound, and where `near.s` is not a number). The search reports `near` or a point w(s) within
    /// `f · tol_t` of the pose, f = max(translation / tol_t, rotation / tol_r) at `near` (it only
    /// reports a point whose f is smaller); both points are then within that plus
    /// `near.translation` of each other (triangle inequality). A prismatic path's points lie
    /// `range · |Δs|` apart; a hinge's grasp point runs on a circle of radius ρ, whose chord for
    /// a turn |Δθ| ≤ π is 2ρ sin(|Δθ| / 2) ≥ (2 / π) ρ |Δθ|, and the search keeps the turn
    /// below `range · half`, which must then be at most π. Margins cover the rounding.
    pub fn tracking_window(&self, near: &PathDistance, tol_t: f64, tol_r: f64) -> Option<f64> {
        let f = near.ratio(tol_t, tol_r);
        let apart = f * tol_t * (1.0 + 1e-9) + near.translation + 1e-9;
        let (speed, half) = (self.path_speed(), self.search_half(tol_t));
        let w = match self.axis {
            None => apart / self.range,
            Some(_) if self.range * half <= std::f64::consts::PI => std::f64::consts::FRAC_PI_2 * apart / speed,
            Some(_) => return None,
        };
        let w = w * (1.0 + 1e-9) + 1e-12;
        (w.is_finite() && near.s.is_finite()).then_some(w)
    }

    /// Speed of the grasp point along the path (m per unit s).
    fn path_speed(&self) -> f64 {
        match self.axis {
            None => self.range,
            Some(a) => {
                let h = self.grasp.translation.vector;
                let d = h - a.origin.coords;
                (d - a.direction.into_inner() * a.direction.dot(&d)).norm() * self.range
            }
        }
    }

    /// Half the width of tracking's search interval: how far s can move while staying within
    /// 2 tol_t of the path.
    fn search_half(&self, tol_t: f64) -> f64 {
        (2.0 * tol_t / self.path_speed().max(1e-9)).min(0.5)
    }

    /// `tracking` from `near`, the translation-nearest point (`path_distance(pose)`).
    pub fn tracking_from(&self, near: PathDistance, pose: &Pose, tol_t: f64, tol_r: f64) -> PathDistance {
        // A prismatic path keeps the grasp's orientation at every s (the motion's rotation is
        // the identity, whatever s), so its rotation error is one value: the nearest point's,
        // the same bits distance_at gives at any s. Where that ratio is the larger one at the
        // nearest point, no s has a smaller max(translation / tol_t, rotation / tol_r), and the
        // search below could only report `near`.
        let fixed_rotation = self.axis.is_none().then_some(near.rotation);
        if fixed_rotation.is_some_and(|r| r / tol_r >= near.translation / tol_t) {
            return near;
        }
        let half = self.search_half(tol_t);
        // A prismatic path's translation at s is the grasp's slid along the normal: `path(s)`
        // composes the same sum (an identity rotation turns the grasp's offset into itself, up
        // to the sign of a zero, which no norm sees), without composing the rotations.
        let (n, g) = (self.normal.into_inner(), self.grasp.translation.vector);
        let at = |s: f64| -> (f64, f64, f64) {
            let (t, r) = match fixed_rotation {
                Some(r) => ((pose.translation.vector - (n * (s.clamp(0.0, 1.0) * self.range) + g)).norm(), r),
                None => self.distance_at(pose, s),
            };
            ((t / tol_t).max(r / tol_r), t, r)
        };
        // Golden-section search on [s* - half, s* + half] within [0, 1]; each point's
        // distances are kept, not evaluated again.
        let (mut lo, mut hi) = ((near.s - half).max(0.0), (near.s + half).min(1.0));
        let g = 0.618_033_988_749_895;
        let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (at(x1), at(x2));
        for _ in 0..30 {
            if f1.0 <= f2.0 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - g * (hi - lo);
                f1 = at(x1);
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + g * (hi - lo);
                f2 = at(x2);
            }
        }
        let (s_best, f_best) = if f1.0 <= f2.0 { (x1, f1) } else { (x2, f2) };
        let f_near = near.ratio(tol_t, tol_r);
        if f_best.0 < f_near { PathDistance { s: s_best, translation: f_best.1, rotation: f_best.2 } } else { near }
    }

    /// Whether `tracking(pose, tol_t, tol_r)` reports a point within half of both tolerances
    /// — the same answer, without the search when the translation-nearest point already is:
    /// tracking then reports that point or one whose larger ratio to the tolerances is smaller
    /// still, so below ½ on both (halving is exact and rounding monotone, so a ratio rounded
    /// below ½ belongs to a distance below half the tolerance).
    pub fn tracks_within_half(&self, pose: &Pose, tol_t: f64, tol_r: f64) -> bool {
        let within = |d: &PathDistance| d.translation <= 0.5 * tol_t && d.rotation <= 0.5 * tol_r;
        let near = self.path_distance(pose);
        within(&near) || within(&self.tracking_from(near, pose, tol_t, tol_r))
    }

    /// The part's shape moved to opening `s`.
    pub fn shape_at(&self, s: f64) -> PartShape {
        let m = self.motion(s);
        match &self.shape {
            PartShape::Slab { pose, half_extents } => PartShape::Slab { pose: m * pose, half_extents: *half_extents },
            PartShape::Plate { points } => PartShape::Plate { points: points.iter().map(|p| m * p).collect() },
            PartShape::Mesh { pose, part } => PartShape::Mesh { pose: m * pose, part: part.clone() },
        }
    }
}

/// The face frame: x along u (right), y along v (up), z along n (out), at the face centre.
pub fn face_frame(obj: &ArticulatedObject) -> Pose {
    let x = obj.u().normalize();
    let z = obj.normal().into_inner();
    let y = z.cross(&x);
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Pose::from_parts(Translation3::from(obj.center().coords), UnitQuaternion::from_rotation_matrix(&rot))
}

/// w(0): TCP at the handle point, z into the face, x along the bar (pointing right or up), y
/// across it. Knobs: x along the face's up direction, so fingers close sideways. Lids and
/// synthesized interaction points (no handle): the part's edge pinched, see below.
pub fn grasp_pose(obj: &ArticulatedObject) -> Pose {
    let u = obj.u().normalize();
    let v = obj.v().normalize();
    if obj.articulation == ArticulationType::UpHinge {
        // A lid is pinched at its tip: approach horizontally from the front (along v, towards
        // the hinge), x along the front edge, fingers closing vertically across the lid.
        let z = v;
        let x = u;
        let y = z.cross(&x);
        let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
        return Pose::from_parts(
            Translation3::from(obj.handle.point.coords),
            UnitQuaternion::from_rotation_matrix(&rot),
        );
    }
    if obj.handle.synthesized {
        // No handle: the fingers pinch the part's free edge, approaching along the face towards
        // its middle, x along the edge (pointing up or right), closing across the part.
        let n = obj.normal().into_inner();
        let inward = obj.center() - obj.handle.point;
        let z = inward - n * n.dot(&inward);
        if z.norm() > 1e-9 {
            let z = z.normalize();
            let mut x = n.cross(&z);
            let reference = if x.dot(&v).abs() >= x.dot(&u).abs() { v } else { u };
            if x.dot(&reference) < 0.0 {
                x = -x;
            }
            let y = z.cross(&x);
            let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
            return Pose::from_parts(
                Translation3::from(obj.handle.point.coords),
                UnitQuaternion::from_rotation_matrix(&rot),
            );
        }
    }
    let z = -obj.normal().into_inner();
    let bar = match (obj.handle.kind, obj.handle.direction) {
        (HandleKind::Bar, Some(d)) => d.into_inner(),
        _ => v,
    };
    // Bar direction in the face plane; sign: pointing up (v) for vertical bars, right (u) else.
    let mut x = (bar - z * z.dot(&bar)).normalize();
    let reference = if x.dot(&v).abs() >= x.dot(&u).abs() { v } else { u };
    if x.dot(&reference) < 0.0 {
        x = -x;
    }
    let y = z.cross(&x);
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Pose::from_parts(Translation3::from(obj.handle.point.coords), UnitQuaternion::from_rotation_matrix(&rot))
}

/// Closed-state collision geometry: the part's own body where it is known, else a slab (doors,
/// drawer boxes) behind the face, or a lid plate.
pub fn part_shape(obj: &ArticulatedObject) -> PartShape {
    if let Some(part) = &obj.part {
        return PartShape::Mesh { pose: Pose::identity(), part: part.clone() };
    }
    let frame = face_frame(obj);
    let t = obj.thickness;
    if obj.articulation == ArticulationType::UpHinge {
        // Lid outline in face coordinates: straight back edge, front half a semi-ellipse.
        let (w, h) = (obj.width(), obj.height());
        let mut outline = vec![(-w / 2.0, h / 2.0), (w / 2.0, h / 2.0)];
        let k = 12;
        for i in 0..=k {
            let a = std::f64::consts::PI * i as f64 / k as f64; // 0..pi, right to left via front
            outline.push(((w / 2.0) * a.cos(), -(h / 2.0) * a.sin()));
        }
        let points = outline
            .iter()
            .flat_map(|&(x, y)| [frame * Point3::new(x, y, 0.0), frame * Point3::new(x, y, -t)])
            .collect();
        return PartShape::Plate { points };
    }
    let pose = frame * Translation3::new(0.0, 0.0, -t / 2.0);
    PartShape::Slab { pose, half_extents: Vector3::new(obj.width() / 2.0, obj.height() / 2.0, t / 2.0) }
}

//! Decoding a candidate (base pose, θ₀) into a motion plan with Sequential IK, and checking it:
//! goal reached, tracking of the handle's path at every interpolated state, and collisions
//! (self, static scene, the articulating part at its current opening).
//!
//! Stages, cheapest and most decisive first, each a method returning `Result<_, Failure>` (or
//! the first failure it found): `place_base` (column footprint and the frames fixed to the
//! base against the obstacles), `seq_ik`, `goal`, `tracking` (path deviation over all
//! interpolated states), `collisions` (state by state: self, part, scene). `decode_at` composes
//! them; the first failure is the reason. A `Recorder` decides whether every interpolated state
//! is kept (and checking goes on past the first failure, for display) or not.
//!
//! Allowed contact: the handle is not part of the part's collision geometry — the fingers'
//! contact with it is the grasp. Every link, fingers included, must clear the part's body (slab
//! or lid plate), except that for a toilet lid the gripper pinches the lid itself, so its
//! frames are not checked against it.

mod contacts;
mod given;
mod outcome;
mod seqik;
mod tracking;

pub use given::{TrajectoryReport, interpolate};
pub use outcome::{
    Contact, ContactKind, Failure, FailureReason, Outcome, Plan, SUCCESS, StepState, WholePath, result_name,
};
pub use seqik::Solved;
pub use tracking::Tracking;

use crate::candidates::{CandidateIndex, GridSpec};
use crate::collide::{Obstacles, ParryModel, part_colliders, shape_bounds};
use crate::error::{Error, Result};
use crate::math::Pose;
use crate::object::articulation::{Articulation, NUM_WAYPOINTS, PathDistance};
use crate::object::{ArticulatedObject, ArticulationType};
use crate::robot::Robot;
use crate::robot::ik::{IkOptions, IkWorkspace};
use crate::robot::reach::Reach;
use nalgebra::{Point3, Vector3};
use parry3d::shape::SharedShape;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckOptions {
    /// Goal tolerance (m, rad).
    pub goal_translation: f64,
    pub goal_rotation: f64,
    /// Path tracking tolerance at every interpolated state (m, rad).
    pub path_translation: f64,
    pub path_rotation: f64,
    /// Largest joint step of the linear interpolation (rad).
    pub max_joint_step: f64,
    /// IK of the first waypoint, from θ₀.
    pub ik_first: IkOptions,
    /// IK of the following waypoints, each warm-started from the previous solution.
    pub ik: IkOptions,
    /// Dense tracking: SeqIK also solves `substeps − 1` targets on the handle's path between
    /// consecutive waypoints, so joint-linear interpolation runs between close solutions.
    /// 1 is the paper's decoder (the 10 waypoints only).
    #[serde(default = "one")]
    pub substeps: usize,
    /// Adaptive refinement, up to this many bisections of a segment between consecutive
    /// targets (0: off). A segment is halved — a target solved at its middle on the handle's
    /// path, warm-started from its start — when the solve to its end does not converge, or
    /// when the middle of the joint-linear motion to the solution misses the path by more
    /// than half the tracking tolerance. The checks are unchanged: they judge whatever the
    /// decoder returns.
    #[serde(default)]
    pub refine: usize,
}

fn one() -> usize {
    1
}

impl CheckOptions {
    /// The paper's decoder: SeqIK through the 10 waypoints only (the `Default`).
    pub fn paper() -> Self {
        Self::default()
    }

    /// The tool's default decoder (`--decoder dense`): 4 targets per waypoint gap and up to 3
    /// adaptive bisections; the same tolerances and checks as `paper`.
    pub fn dense() -> Self {
        CheckOptions { substeps: 4, refine: 3, ..Self::default() }
    }
}

impl Default for CheckOptions {
    /// The paper's tolerances: 0.01 m / 0.01 rad, 0.01 rad per joint step; the paper's decoder.
    fn default() -> Self {
        CheckOptions {
            goal_translation: 0.01,
            goal_rotation: 0.01,
            path_translation: 0.01,
            path_rotation: 0.01,
            max_joint_step: 0.01,
            ik_first: IkOptions { max_iterations: 300, stall_window: 40, restarts: 0, ..IkOptions::default() },
            ik: IkOptions { max_iterations: 100, restarts: 0, ..IkOptions::default() },
            substeps: 1,
            refine: 0,
        }
    }
}

/// A robot at one column height with its shapes converted for collision queries.
pub struct RobotAtHeight {
    pub robot: Robot,
    pub shapes: ParryModel,
    /// The exact shapes inside `shapes`, when the model has them: they confirm each contact.
    pub exact: Option<ParryModel>,
    /// The arm's reach bound, to skip first solves that cannot converge (None: no bound).
    pub reach: Option<Reach>,
    /// Per frame: a bounding sphere (centre in the frame, radius) of its exact shapes, for the
    /// self pairs' clearance certificates (empty without exact shapes).
    exact_spheres: Vec<Option<Sphere>>,
}

impl RobotAtHeight {
    pub fn new(robot: Robot) -> Self {
        let shapes = ParryModel::new(&robot.collision);
        let exact = ParryModel::exact(&robot.collision);
        let reach = robot.kin.reach();
        let exact_spheres =
            exact.as_ref().map(|ex| ex.frames.iter().map(|f| frame_sphere(f)).collect()).unwrap_or_default();
        RobotAtHeight { robot, shapes, exact, reach, exact_spheres }
    }

    /// A contact of frame `fi`'s enclosing shapes with the obstacles, confirmed by its exact
    /// shapes when there are any.
    fn frame_contact(&self, fi: usize, pose: &Pose, obstacles: &dyn Obstacles) -> Option<[f64; 3]> {
        match &self.exact {
            Some(ex) => {
                self.shapes.frame_intersects(fi, pose, obstacles).then(|| ex.frame_contact(fi, pose, obstacles))?
            }
            None => self.shapes.frame_contact(fi, pose, obstacles),
        }
    }
}

/// Where the states of a decode go. `FirstFailure` keeps nothing and stops at the first
/// failure (labels); `Steps` keeps every interpolated state with all its contacts and checks
/// on past the first failure (plans, recordings).
pub trait Recorder {
    /// Check every state, not only up to the first failure.
    const ALL: bool;
    /// State `make()` was reached (called in order; `make` runs only when kept).
    fn state(&mut self, make: impl FnOnce() -> StepState);
    /// The contacts of state `step`.
    fn contacts(&mut self, step: usize, contacts: Vec<Contact>);
}

/// Keeps nothing: the fast path.
pub struct FirstFailure;

impl Recorder for FirstFailure {
    const ALL: bool = false;
    fn state(&mut self, _: impl FnOnce() -> StepState) {}
    fn contacts(&mut self, _: usize, _: Vec<Contact>) {}
}

/// Keeps every interpolated state.
#[derive(Debug, Default)]
pub struct Steps(pub Vec<StepState>);

impl Recorder for Steps {
    const ALL: bool = true;
    fn state(&mut self, make: impl FnOnce() -> StepState) {
        self.0.push(make());
    }
    fn contacts(&mut self, step: usize, contacts: Vec<Contact>) {
        if let Some(s) = self.0.get_mut(step) {
            s.collisions = contacts;
        }
    }
}

/// Per-object checking context, shared read-only by all candidates (threads).
#[derive(Clone)]
pub struct Checker<'a> {
    pub obj: &'a ArticulatedObject,
    pub art: Articulation,
    /// The 10 waypoints w_1..w_10.
    pub waypoints: Vec<Pose>,
    /// What SeqIK solves, in order: the waypoints and, with `substeps` K > 1, K − 1 path
    /// points between each pair; waypoint t is target `t · K`.
    pub targets: Vec<Pose>,
    /// The opening fraction of each target (waypoint t: `waypoint_fractions[t]`, exactly).
    pub fractions: Vec<f64>,
    pub obstacles: &'a dyn Obstacles,
    pub robots: &'a [RobotAtHeight],
    pub arms: &'a [Vec<f64>],
    pub grid: &'a GridSpec,
    pub opts: CheckOptions,
    /// Frames that may touch the part (the gripper, for lids and parts without a handle).
    part_exempt: Vec<bool>,
    /// The part's collision shape at 64 openings, precomputed.
    part_shapes: Vec<(Pose, SharedShape)>,
    /// A bounding sphere (centre, radius) of each of them, to skip links far from the part.
    part_spheres: Vec<Sphere>,
    /// For a slab part (a box), at each of them: the inverse of its pose and its half extents,
    /// for the face test of `state_contacts`; None for other part shapes.
    part_slabs: Vec<Option<(Pose, Vector3<f64>)>>,
    /// Per robot height, per frame: a bounding sphere (centre in the frame, radius) of its
    /// collision shapes, to skip self pairs that are far apart.
    bounds: Vec<Vec<Option<Sphere>>>,
    /// Per frame: whether all its shapes are capsules or spheres, so that `enclosing` is the
    /// shapes themselves, for the closed-form self-collision test.
    capsules: Vec<bool>,
    /// Per robot height, per frame: capsules (segment in the frame, radius) that enclose its
    /// shapes when all of them are capsules, spheres or cylinders (a cylinder lies inside the
    /// capsule on its axis with its radius), to skip pairs that cannot touch.
    enclosing: Vec<Vec<Option<Vec<Capsule>>>>,
    /// Alongside `enclosing`, for each cylinder: the pose of its bounding box in the frame and
    /// its half extents (a capsule beyond one of the box's faces cannot touch the cylinder).
    cylinder_boxes: Vec<Vec<Vec<Option<CylinderBox>>>>,
}

pub(super) const PART_SAMPLES: usize = 64;

/// Among the checkers of every grasp (`Checker::grasps`, the paper's first), the one that
/// decodes candidate `index`: grasp `index / |Θ|` (`GridSpec::with_grasp`).
pub fn checker_for<'c, 'a>(checkers: &'c [Checker<'a>], index: usize) -> &'c Checker<'a> {
    let g = index / checkers[0].count().max(1);
    &checkers[g.min(checkers.len() - 1)]
}

/// The waypoints, the SeqIK targets (with `substeps` K > 1, K − 1 path points between each
/// pair of waypoints) and each target's opening fraction.
fn path_targets(art: &Articulation, substeps: usize) -> (Vec<Pose>, Vec<Pose>, Vec<f64>) {
    let waypoints = art.waypoints(NUM_WAYPOINTS);
    let fractions = Articulation::waypoint_fractions(NUM_WAYPOINTS);
    let mut target_s = vec![fractions[0]];
    for w in fractions.windows(2) {
        target_s.extend((1..substeps).map(|j| w[0] + (w[1] - w[0]) * j as f64 / substeps as f64));
        target_s.push(w[1]);
    }
    let targets = target_s.iter().map(|&s| art.path(s)).collect();
    (waypoints, targets, target_s)
}

/// The precomputed part sample the collision check uses for `opening`: the nearest one.
pub(super) fn part_sample(opening: f64) -> usize {
    (opening.clamp(0.0, 1.0) * PART_SAMPLES as f64).round() as usize
}

/// A bounding sphere: centre and radius.
type Sphere = (Point3<f64>, f64);
/// A capsule: segment end points and radius.
type Capsule = (Point3<f64>, Point3<f64>, f64);
/// A cylinder's bounding box: its pose in the frame and its half extents.
type CylinderBox = (Pose, Vector3<f64>);

/// Capsules (segment in the frame, radius) enclosing a frame's shapes, when every one is a
/// capsule, a sphere or a cylinder (z-axis, centred: the capsule on its axis with its radius
/// contains it); None for any other shape.
fn enclosing_capsules(shapes: &[crate::geometry::PlacedShape]) -> Option<Vec<Capsule>> {
    use crate::geometry::Shape;
    shapes
        .iter()
        .map(|s| match &s.shape {
            Shape::Capsule { a, b, radius } => Some((s.origin * a, s.origin * b, *radius)),
            Shape::Sphere { radius } => {
                let c = s.origin * Point3::origin();
                Some((c, c, *radius))
            }
            Shape::Cylinder { radius, half_length } => Some((
                s.origin * Point3::new(0.0, 0.0, -half_length),
                s.origin * Point3::new(0.0, 0.0, *half_length),
                *radius,
            )),
            _ => None,
        })
        .collect()
}

/// A bounding sphere (centre in the frame, radius) of a frame's shapes (None: it has none).
fn frame_sphere(shapes: &[(Pose, SharedShape)]) -> Option<Sphere> {
    let mut it = shapes.iter().map(|(o, sh)| shape_bounds(o, sh.as_ref()));
    let (mut lo, mut hi) = it.next()?;
    for (a, b) in it {
        lo = lo.inf(&a);
        hi = hi.sup(&b);
    }
    Some(bounding_sphere((lo, hi)))
}

/// A bounding sphere (centre, radius) of an axis-aligned box, grown a little so that a sphere
/// test never skips a touching pair.
fn bounding_sphere((lo, hi): (Point3<f64>, Point3<f64>)) -> Sphere {
    let c = nalgebra::center(&lo, &hi);
    (c, (hi - lo).norm() * 0.5 * 1.001 + 1e-4)
}

impl<'a> Checker<'a> {
    /// Fails when the robots are missing, disagree on their joints, or an arm configuration
    /// does not fit them.
    pub fn new(
        obj: &'a ArticulatedObject,
        obstacles: &'a dyn Obstacles,
        robots: &'a [RobotAtHeight],
        arms: &'a [Vec<f64>],
        grid: &'a GridSpec,
        opts: CheckOptions,
    ) -> Result<Self> {
        let first = robots.first().ok_or_else(|| Error::mismatch("no robot to decode with"))?;
        let dof = first.robot.kin.dof();
        if robots.len() != grid.heights.len() {
            return Err(Error::mismatch(format!(
                "{} robots for {} column heights of the grid",
                robots.len(),
                grid.heights.len()
            )));
        }
        if let Some(r) = robots.iter().find(|r| r.robot.kin.dof() != dof) {
            return Err(Error::mismatch(format!(
                "robot '{}' has {} joints, not {dof}",
                r.robot.model.name,
                r.robot.kin.dof()
            )));
        }
        if let Some((i, a)) = arms.iter().enumerate().find(|(_, a)| a.len() != dof) {
            return Err(Error::mismatch(format!(
                "arm configuration {i} has {} joint values, the robot has {dof} joints",
                a.len()
            )));
        }
        if opts.substeps == 0 {
            return Err(Error::flag("substeps must be at least 1"));
        }
        let art = Articulation::new(obj);
        let (waypoints, targets, target_s) = path_targets(&art, opts.substeps);
        // A lid, and a part without a handle, is pinched at its edge: the fingers touch it.
        let pinched = obj.articulation == ArticulationType::UpHinge || obj.handle.synthesized;
        let part_exempt = first.robot.gripper.iter().map(|&g| pinched && g).collect();
        let samples: Vec<f64> = (0..=PART_SAMPLES).map(|k| k as f64 / PART_SAMPLES as f64).collect();
        let part_shapes: Vec<(Pose, SharedShape)> = part_colliders(&art, &samples, 0.0);
        let part_spheres =
            part_shapes.iter().map(|(pose, shape)| bounding_sphere(shape_bounds(pose, shape.as_ref()))).collect();
        let part_slabs = part_shapes
            .iter()
            .map(|(pose, shape)| {
                shape.as_cuboid().map(|c| {
                    let h = c.half_extents;
                    (pose.inverse(), Vector3::new(h.x as f64, h.y as f64, h.z as f64))
                })
            })
            .collect();
        let bounds =
            robots.iter().map(|rh| rh.shapes.frames.iter().map(|shapes| frame_sphere(shapes)).collect()).collect();
        let capsules = first
            .robot
            .collision
            .frames
            .iter()
            .map(|shapes| {
                shapes.iter().all(|s| {
                    matches!(s.shape, crate::geometry::Shape::Capsule { .. } | crate::geometry::Shape::Sphere { .. })
                })
            })
            .collect();
        let enclosing =
            robots.iter().map(|rh| rh.robot.collision.frames.iter().map(|f| enclosing_capsules(f)).collect()).collect();
        let cylinder_boxes = robots
            .iter()
            .map(|rh| {
                rh.robot
                    .collision
                    .frames
                    .iter()
                    .map(|shapes| {
                        shapes
                            .iter()
                            .map(|s| match s.shape {
                                crate::geometry::Shape::Cylinder { radius, half_length } => {
                                    Some((s.origin, Vector3::new(radius, radius, half_length)))
                                }
                                _ => None,
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        Ok(Checker {
            obj,
            art,
            waypoints,
            targets,
            fractions: target_s,
            obstacles,
            robots,
            arms,
            grid,
            opts,
            part_exempt,
            part_shapes,
            part_spheres,
            part_slabs,
            bounds,
            capsules,
            enclosing,
            cylinder_boxes,
        })
    }

    /// This checker for grasp `g` of the handle (`object::grasp`): its candidates are Θ held
    /// that way, indices `g · count .. (g + 1) · count` ([`Checker::indices`]). An error when
    /// the handle has no such grasp (too short to hold along it).
    pub fn with_grasp(&self, g: usize) -> Result<Checker<'a>> {
        let art = Articulation::with_grasp(self.obj, g)?;
        let (waypoints, targets, fractions) = path_targets(&art, self.opts.substeps);
        Ok(Checker { art, waypoints, targets, fractions, ..self.clone() })
    }

    /// The checkers of the first `k` grasps (`--grasps K`): this one's paper grasp, then the
    /// others in table order.
    pub fn grasps(&self, k: usize) -> Result<Vec<Checker<'a>>> {
        crate::object::grasp::check_count(k)?;
        (0..k).map(|g| self.with_grasp(g)).collect()
    }

    /// The candidates of Θ (one grasp's).
    pub fn count(&self) -> usize {
        self.grid.count(self.arms.len())
    }

    /// Which grasp of the handle this checker holds (`object::grasp`; the paper's: 0).
    pub fn grasp(&self) -> usize {
        self.art.grasp_index
    }

    /// The indices of this grasp's candidates: Θ's, offset by the grasp (`GridSpec::with_grasp`).
    pub fn indices(&self) -> std::ops::Range<usize> {
        let first = self.grid.with_grasp(self.arms.len(), self.grasp(), 0);
        first..first + self.count()
    }

    /// Decodes and checks candidate `index` (fast path: no per-step record); it must be one of
    /// this grasp's (`indices`).
    pub fn decode(&self, index: usize, ws: &mut IkWorkspace) -> Outcome {
        let c = self.grid.unpack(self.arms.len(), index);
        debug_assert_eq!(c.grasp, self.grasp(), "candidate {index} is not of grasp {}", self.grasp());
        let base = self.grid.base_pose(self.obj, c.row, c.col);
        self.decode_at(c.height, &base, &self.arms[c.arm], ws, &mut FirstFailure).0
    }

    /// Decodes and checks candidate `index`, recording every interpolated state (collisions at
    /// every state, not only the first).
    pub fn decode_full(&self, index: usize) -> Plan {
        let c = self.grid.unpack(self.arms.len(), index);
        let base = self.grid.base_pose(self.obj, c.row, c.col);
        self.decode_full_at(c, &base, &self.arms[c.arm])
    }

    /// Decodes a strategy in full (as `decode_full`): the robot at column height
    /// `c.height` standing at `base` with θ₀ = `theta0`; `c` names it in the plan (for a
    /// strategy off the grid, the nearest grid point).
    pub fn decode_full_at(&self, c: CandidateIndex, base: &Pose, theta0: &[f64]) -> Plan {
        let mut ws = IkWorkspace::new(self.robots[0].robot.kin.dof());
        let mut steps = Steps::default();
        let (outcome, solved) = self.decode_at(c.height, base, theta0, &mut ws, &mut steps);
        let wf = Articulation::waypoint_fractions(NUM_WAYPOINTS);
        let waypoint_q =
            solved.q.iter().zip(&solved.s).filter(|(_, s)| wf.contains(s)).map(|(q, _)| q.clone()).collect();
        Plan { candidate: c, base: *base, outcome, waypoint_q, target_q: solved.q, target_s: solved.s, steps: steps.0 }
    }

    /// Decodes a strategy — the robot at column height `height` standing at `base`, θ₀ =
    /// `theta0` — through every stage. Returns the outcome and the joint vectors at the
    /// targets solved (the waypoints, the substeps and refinements between them) with their
    /// opening fractions.
    pub fn decode_at<R: Recorder>(
        &self,
        height: usize,
        base: &Pose,
        theta0: &[f64],
        ws: &mut IkWorkspace,
        rec: &mut R,
    ) -> (Outcome, Solved) {
        let mut out = Outcome::unfinished(0.0);
        if let Err(f) = self.place_base(height, base) {
            out.failure = Some(f);
            return (out, Solved::default());
        }
        let solved = match self.seq_ik(height, base, theta0, ws) {
            Ok(solved) => solved,
            Err((f, reached)) => {
                if let Failure::IkFailed { waypoint, .. } = f {
                    out.progress = 0.5 * waypoint as f64 / NUM_WAYPOINTS as f64;
                }
                out.failure = Some(f);
                // For display: the arm through the waypoints it reached and its best attempt at
                // the failing one (no collision checks; the plan already failed).
                if R::ALL {
                    let kin = &self.robots[height].robot.kin;
                    for q in interpolate(&reached.q, self.opts.max_joint_step) {
                        let d = self.track(&(base * kin.fk_tip(&q)));
                        rec.state(|| StepState {
                            q,
                            opening: d.s,
                            translation: d.translation,
                            rotation: d.rotation,
                            collisions: Vec::new(),
                        });
                    }
                }
                return (out, reached);
            }
        };
        let out = self.check_trajectory(height, base, &solved.q, rec);
        (out, solved)
    }

    /// Stages 3–5 on a solved trajectory (joint vectors at the targets, θ₀'s solve first): the
    /// goal, the path tracking and the collisions of its interpolated states. Also re-checks a
    /// trajectory decoded for another annotation of this part against this one.
    pub fn check_trajectory<R: Recorder>(&self, height: usize, base: &Pose, qs: &[Vec<f64>], rec: &mut R) -> Outcome {
        let mut out = Outcome::unfinished(0.5);
        if let Err(f) = self.goal(height, base, qs) {
            out.failure = Some(f);
            return out;
        }
        out.joint_path_length =
            qs.windows(2).map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).abs()).sum::<f64>()).sum();
        let states = interpolate(qs, self.opts.max_joint_step);
        let tr = if R::ALL {
            self.tracking(height, base, &states, rec)
        } else {
            self.tracking_as_needed(height, base, &states, true)
        };
        out.max_translation = tr.max_translation;
        out.max_rotation = tr.max_rotation;
        let at = |k: usize| 0.5 + 0.5 * k as f64 / states.len() as f64;
        if let Some((k, _)) = &tr.deviation {
            out.states = k + 1;
            out.progress = at(*k);
            if !R::ALL {
                // The outcome is the first state off the path; the rest of the plan is measured
                // for looser tolerances (Fig. 5), without changing any of the outcome's fields.
                let whole = self.whole_path(height, base, &states);
                out.failure = tr.deviation.map(|(_, f)| f.with_whole(whole));
                return out;
            }
        }
        let collision = self.collisions(height, base, &states, &tr.openings, rec);
        if let Some((k, _)) = &collision
            && tr.deviation.is_none()
        {
            out.states = k + 1;
            out.progress = at(*k);
        }
        let whole = WholePath {
            max_translation: tr.max_translation,
            max_rotation: tr.max_rotation,
            collision_free: collision.is_none(),
        };
        out.failure = tr.deviation.map(|(_, f)| f.with_whole(whole)).or(collision.map(|(_, f)| f));
        out.success = out.failure.is_none();
        if out.success {
            out.states = states.len();
            out.progress = 1.0;
        }
        out
    }

    /// A plan off the path measured to its end: its largest deviation over every state and
    /// whether it is free of collisions.
    fn whole_path(&self, height: usize, base: &Pose, states: &[Vec<f64>]) -> WholePath {
        let tr = self.tracking_as_needed(height, base, states, false);
        let collision_free = self.collisions(height, base, states, &tr.openings, &mut FirstFailure).is_none();
        WholePath { max_translation: tr.max_translation, max_rotation: tr.max_rotation, collision_free }
    }

    /// Stage 1, base placement. Vertical rays go up from the floor at the column's centre and
    /// rim: the first surface above must not face up (then the column stands inside a solid, a
    /// counter, and touches no surface), nor hang lower than where the arm always is. Then the
    /// frames fixed to the base (column, link0) at the home pose against the obstacles.
    pub fn place_base(&self, height: usize, base: &Pose) -> std::result::Result<(), Failure> {
        let rh = &self.robots[height];
        let kin = &rh.robot.kin;
        if let Some(fp) = rh.robot.footprint {
            let b = base.translation.vector;
            let r = fp.radius * 0.9;
            for (dx, dy) in [(0.0, 0.0), (r, 0.0), (-r, 0.0), (0.0, r), (0.0, -r)] {
                let o = Point3::new(b.x + dx, b.y + dy, 0.03);
                if let Some((t, n)) = self.obstacles.ray_hit(o, nalgebra::Vector3::z(), 3.0)
                    && (n.z > 0.1 || t < fp.mount_height + fp.clear_above_mount)
                {
                    return Err(Failure::BaseInCollision { link: kin.base_name().into(), point: [o.x, o.y, o.z + t] });
                }
            }
        }
        let home = kin.fk_all(&rh.robot.home);
        for (fi, name) in kin.frame_names().enumerate().filter(|(fi, _)| rh.robot.fixed[*fi]) {
            if let Some(p) = rh.frame_contact(fi, &(base * home[fi]), self.obstacles) {
                return Err(Failure::BaseInCollision { link: name.to_string(), point: p });
            }
        }
        Ok(())
    }

    /// Stage 3, the last waypoint's joint vector reaches the goal within the goal tolerance.
    pub fn goal(&self, height: usize, base: &Pose, qs: &[Vec<f64>]) -> std::result::Result<(), Failure> {
        let kin = &self.robots[height].robot.kin;
        let (Some(last), Some(goal)) = (qs.last(), self.waypoints.last()) else {
            return Err(Failure::GoalError { translation: f64::INFINITY, rotation: f64::INFINITY });
        };
        let (gt, gr) = crate::math::pose_distance(&(base * kin.fk_tip(last)), goal);
        if gt > self.opts.goal_translation || gr > self.opts.goal_rotation {
            return Err(Failure::GoalError { translation: gt, rotation: gr });
        }
        Ok(())
    }
}

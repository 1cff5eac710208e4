//! Decoding a candidate (base pose, θ₀) into a motion plan with Sequential IK, and checking it:
//! goal reached, tracking of the handle's path at every interpolated state, and collisions
//! (self, static scene, the articulating part at its current opening).
//!
//! Order of checks, cheapest and most decisive first: base placement (column and link0 against
//! the static scene), SeqIK, goal, path deviation over all interpolated states, then collisions
//! state by state (self, part, scene). The first failure is the reason.
//!
//! Allowed contact: the handle is not part of the part's collision geometry — the fingers'
//! contact with it is the grasp. Every link, fingers included, must clear the part's body (slab
//! or lid plate), except that for a toilet lid the fingers pinch the lid itself, so they are not
//! checked against it.

use crate::candidates::{CandidateIndex, GridSpec};
use crate::geometry::segment_closest;
use crate::math::Pose;
use crate::object::articulation::{Articulation, NUM_WAYPOINTS};
use crate::object::{ArticulatedObject, ArticulationType};
use crate::robot::Robot;
use crate::robot::collision::{ParryModel, parry_pose};
use crate::robot::ik::{IkOptions, IkWorkspace, seq_ik_with};
use crate::scene::{Scene, part_collider};
use nalgebra::Point3;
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
}

impl Default for CheckOptions {
    /// The paper's tolerances: 0.01 m / 0.01 rad, 0.01 rad per joint step.
    fn default() -> Self {
        CheckOptions {
            goal_translation: 0.01,
            goal_rotation: 0.01,
            path_translation: 0.01,
            path_rotation: 0.01,
            max_joint_step: 0.01,
            ik_first: IkOptions { max_iterations: 300, stall_window: 40, restarts: 0, ..IkOptions::default() },
            ik: IkOptions { max_iterations: 100, restarts: 0, ..IkOptions::default() },
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Failure {
    BaseInCollision { link: String, point: [f64; 3] },
    IkFailed { waypoint: usize, position_error: f64, rotation_error: f64 },
    GoalError { translation: f64, rotation: f64 },
    Deviation { step: usize, translation: f64, rotation: f64 },
    SelfCollision { step: usize, link_a: String, link_b: String },
    SceneCollision { step: usize, link: String, point: [f64; 3] },
    PartCollision { step: usize, link: String, point: [f64; 3] },
}

impl Failure {
    pub fn reason(&self) -> &'static str {
        match self {
            Failure::BaseInCollision { .. } => "base_in_collision",
            Failure::IkFailed { .. } => "ik_failed",
            Failure::GoalError { .. } => "goal_error",
            Failure::Deviation { .. } => "deviation",
            Failure::SelfCollision { .. } => "self_collision",
            Failure::SceneCollision { .. } => "scene_collision",
            Failure::PartCollision { .. } => "part_collision",
        }
    }

    pub const REASONS: [&'static str; 7] = [
        "base_in_collision",
        "ik_failed",
        "goal_error",
        "deviation",
        "self_collision",
        "scene_collision",
        "part_collision",
    ];
}

/// What a candidate's decoding produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    pub success: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<Failure>,
    /// Largest path deviation over the states checked (m, rad).
    pub max_translation: f64,
    pub max_rotation: f64,
    /// Sum over joints of |Δq| along the plan (rad).
    pub joint_path_length: f64,
    /// Interpolated states checked.
    pub states: usize,
    /// How far the plan got before failing, in [0, 1] (1 for a success).
    pub progress: f64,
}

/// One interpolated state of a plan, for `mpao plan` and recordings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepState {
    pub q: Vec<f64>,
    pub opening: f64,
    pub translation: f64,
    pub rotation: f64,
    /// Links in collision at this state (self, scene or part), with contact points.
    pub collisions: Vec<Contact>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    pub kind: String,
    pub link: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub other: Option<String>,
    pub point: [f64; 3],
}

/// Everything a full decode reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub candidate: CandidateIndex,
    pub base: Pose,
    pub outcome: Outcome,
    /// Joint vectors at the waypoints solved.
    pub waypoint_q: Vec<Vec<f64>>,
    /// Every interpolated state (only when asked for: `decode_full`).
    pub steps: Vec<StepState>,
}

/// One robot per column height with its parry shapes.
pub struct RobotAtHeight {
    pub robot: Robot,
    pub shapes: ParryModel,
}

/// Per-object checking context, shared read-only by all candidates (threads).
pub struct Checker<'a> {
    pub obj: &'a ArticulatedObject,
    pub art: Articulation,
    pub waypoints: Vec<Pose>,
    pub scene: &'a Scene,
    pub robots: &'a [RobotAtHeight],
    pub arms: &'a [Vec<f64>],
    pub grid: &'a GridSpec,
    pub opts: CheckOptions,
    /// Frames that may touch the part (fingers, for lids).
    part_exempt: Vec<bool>,
    /// The part's collision shape at 64 openings, precomputed.
    part_shapes: Vec<(Pose, SharedShape)>,
    /// A bounding sphere (centre, radius) of each of them, to skip links far from the part.
    part_spheres: Vec<(Point3<f64>, f64)>,
    /// Frames that move with the joints; the others (column, link0) are checked against the
    /// scene once, at base placement, not at every state.
    moving: Vec<bool>,
    /// Per robot height, per frame: a bounding sphere (centre in the frame, radius) of its
    /// collision shapes, to skip self pairs that are far apart.
    bounds: Vec<Vec<Option<(Point3<f64>, f64)>>>,
    /// Per frame: its shapes as capsules (segment in the frame, radius) when all of them are
    /// capsules or spheres, for the closed-form self-collision test.
    capsules: Vec<Option<Vec<(Point3<f64>, Point3<f64>, f64)>>>,
}

const PART_SAMPLES: usize = 64;

impl<'a> Checker<'a> {
    pub fn new(
        obj: &'a ArticulatedObject,
        scene: &'a Scene,
        robots: &'a [RobotAtHeight],
        arms: &'a [Vec<f64>],
        grid: &'a GridSpec,
        opts: CheckOptions,
    ) -> Self {
        let art = Articulation::new(obj);
        let waypoints = art.waypoints(NUM_WAYPOINTS);
        let kin = &robots[0].robot.kin;
        let part_exempt =
            kin.frame_names().map(|n| obj.articulation == ArticulationType::UpHinge && n.contains("finger")).collect();
        let part_shapes: Vec<(Pose, SharedShape)> =
            (0..=PART_SAMPLES).map(|k| part_collider(&art, k as f64 / PART_SAMPLES as f64, 0.0)).collect();
        let part_spheres = part_shapes
            .iter()
            .map(|(pose, shape)| {
                let aabb = shape.compute_aabb(&parry_pose(pose));
                let (c, h) = (aabb.center(), aabb.half_extents());
                (Point3::new(c.x as f64, c.y as f64, c.z as f64), (h.length() as f64) * 1.001 + 1e-4)
            })
            .collect();
        let moving = (0..kin.frame_names().count()).map(|i| kin.frame_moves(i)).collect();
        let bounds = robots
            .iter()
            .map(|rh| {
                rh.shapes
                    .frames
                    .iter()
                    .map(|shapes| {
                        let mut it = shapes.iter().map(|(o, sh)| sh.compute_aabb(&parry_pose(o)));
                        let first = it.next()?;
                        let (mut lo, mut hi) = (first.mins, first.maxs);
                        for a in it {
                            lo = lo.min(a.mins);
                            hi = hi.max(a.maxs);
                        }
                        let c = (lo + hi) * 0.5;
                        let r = ((hi - lo) * 0.5).length() as f64;
                        Some((Point3::new(c.x as f64, c.y as f64, c.z as f64), r * 1.001 + 1e-4))
                    })
                    .collect()
            })
            .collect();
        let capsules = robots[0]
            .robot
            .collision
            .frames
            .iter()
            .map(|shapes| {
                shapes
                    .iter()
                    .map(|s| match &s.shape {
                        crate::geometry::Shape::Capsule { a, b, radius } => Some((s.origin * a, s.origin * b, *radius)),
                        crate::geometry::Shape::Sphere { radius } => {
                            let c = s.origin * Point3::origin();
                            Some((c, c, *radius))
                        }
                        _ => None,
                    })
                    .collect::<Option<Vec<_>>>()
            })
            .collect();
        Checker {
            obj,
            art,
            waypoints,
            scene,
            robots,
            arms,
            grid,
            opts,
            part_exempt,
            part_shapes,
            part_spheres,
            moving,
            bounds,
            capsules,
        }
    }

    pub fn count(&self) -> usize {
        self.grid.count(self.arms.len())
    }

    /// Decodes and checks candidate `index` (fast path: no per-step record).
    pub fn decode(&self, index: usize, ws: &mut IkWorkspace) -> Outcome {
        self.run(index, ws, None).0
    }

    /// Decodes and checks candidate `index`, recording every interpolated state (collisions at
    /// every state, not only the first).
    pub fn decode_full(&self, index: usize) -> Plan {
        let mut ws = IkWorkspace::new(self.robots[0].robot.kin.dof());
        let mut steps = Vec::new();
        let (outcome, waypoint_q, base) = self.run(index, &mut ws, Some(&mut steps));
        Plan { candidate: self.grid.unpack(self.arms.len(), index), base, outcome, waypoint_q, steps }
    }

    fn run(
        &self,
        index: usize,
        ws: &mut IkWorkspace,
        mut record: Option<&mut Vec<StepState>>,
    ) -> (Outcome, Vec<Vec<f64>>, Pose) {
        let c = self.grid.unpack(self.arms.len(), index);
        let rh = &self.robots[c.height];
        let kin = &rh.robot.kin;
        let base = self.grid.base_pose(self.obj, c.row, c.col);
        let mut out = Outcome {
            success: false,
            failure: None,
            max_translation: 0.0,
            max_rotation: 0.0,
            joint_path_length: 0.0,
            states: 0,
            progress: 0.0,
        };

        // 1. Base placement, by vertical rays up from the floor at the column's centre and rim:
        // the first surface above must not face up (then the column stands inside a solid, a
        // counter, and touches no surface), nor be lower than the top of link1 (0.45 m above
        // the mount), which stands there in every configuration. Then the column and link0 at
        // the ready pose against the static scene.
        let mount = self.grid.heights[c.height];
        let b = base.translation.vector;
        let r = crate::panda::COLUMN_RADIUS * 0.9;
        for (dx, dy) in [(0.0, 0.0), (r, 0.0), (-r, 0.0), (0.0, r), (0.0, -r)] {
            let o = Point3::new(b.x + dx, b.y + dy, 0.03);
            if let Some((t, n)) = self.scene.ray_hit(o, nalgebra::Vector3::z(), 3.0)
                && (n.z > 0.1 || t < mount + 0.45)
            {
                out.failure = Some(Failure::BaseInCollision { link: "column".into(), point: [o.x, o.y, o.z + t] });
                return (out, Vec::new(), base);
            }
        }
        let home = kin.fk_all(&rh.robot.home);
        for (fi, name) in kin.frame_names().enumerate().take(2) {
            if let Some(p) = self.link_scene_contact(rh, fi, &(base * home[fi])) {
                out.failure = Some(Failure::BaseInCollision { link: name.to_string(), point: p });
                return (out, Vec::new(), base);
            }
        }

        // 2. SeqIK through the waypoints, in the base frame.
        let inv = base.inverse();
        let targets: Vec<Pose> = self.waypoints.iter().map(|w| inv * w).collect();
        let seq = seq_ik_with(kin, &self.arms[c.arm], &targets, &self.opts.ik_first, &self.opts.ik, ws);
        if let Some(t) = seq.first_failure {
            let w = &seq.waypoints[t];
            out.failure = Some(Failure::IkFailed {
                waypoint: t,
                position_error: w.position_error,
                rotation_error: w.rotation_error,
            });
            out.progress = 0.5 * t as f64 / NUM_WAYPOINTS as f64;
            // For display: the arm through the waypoints it reached and its best attempt at the
            // failing one (no collision checks; the plan already failed).
            if let Some(rec) = record {
                for q in interpolate(&seq.solutions, self.opts.max_joint_step) {
                    let d = self.art.tracking(
                        &(base * kin.fk_tip(&q)),
                        self.opts.path_translation,
                        self.opts.path_rotation,
                    );
                    rec.push(StepState {
                        q,
                        opening: d.s,
                        translation: d.translation,
                        rotation: d.rotation,
                        collisions: Vec::new(),
                    });
                }
            }
            return (out, seq.solutions, base);
        }
        let qs = seq.solutions;

        // 3. Goal.
        let (gt, gr) = crate::math::pose_distance(
            &(base * kin.fk_tip(&qs[qs.len() - 1])),
            &self.waypoints[self.waypoints.len() - 1],
        );
        if gt > self.opts.goal_translation || gr > self.opts.goal_rotation {
            out.failure = Some(Failure::GoalError { translation: gt, rotation: gr });
            out.progress = 0.5;
            return (out, qs, base);
        }

        // 4. Interpolated states and their path deviation.
        out.joint_path_length =
            qs.windows(2).map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).abs()).sum::<f64>()).sum();
        let states = interpolate(&qs, self.opts.max_joint_step);
        let mut openings = Vec::with_capacity(states.len());
        let record_all = record.is_some();
        let mut deviation: Option<Failure> = None;
        for (k, q) in states.iter().enumerate() {
            let d = self.art.tracking(&(base * kin.fk_tip(q)), self.opts.path_translation, self.opts.path_rotation);
            out.max_translation = out.max_translation.max(d.translation);
            out.max_rotation = out.max_rotation.max(d.rotation);
            openings.push(d.s);
            if deviation.is_none()
                && (d.translation >= self.opts.path_translation || d.rotation >= self.opts.path_rotation)
            {
                deviation = Some(Failure::Deviation { step: k, translation: d.translation, rotation: d.rotation });
                out.states = k + 1;
                out.progress = 0.5 + 0.5 * k as f64 / states.len() as f64;
                if !record_all {
                    out.failure = deviation;
                    return (out, qs, base);
                }
            }
            if let Some(rec) = record.as_deref_mut() {
                rec.push(StepState {
                    q: q.clone(),
                    opening: d.s,
                    translation: d.translation,
                    rotation: d.rotation,
                    collisions: Vec::new(),
                });
            }
        }

        // 5. Collisions, state by state.
        let mut poses = Vec::new();
        let mut first: Option<Failure> = None;
        for (k, q) in states.iter().enumerate() {
            kin.fk_all_into(q, &mut poses);
            for p in poses.iter_mut() {
                *p = base * *p;
            }
            let contacts = self.state_contacts(c.height, &poses, openings[k], record_all);
            if let Some(c0) = contacts.first()
                && first.is_none()
            {
                first = Some(match c0.kind.as_str() {
                    "self" => Failure::SelfCollision {
                        step: k,
                        link_a: c0.link.clone(),
                        link_b: c0.other.clone().unwrap_or_default(),
                    },
                    "part" => Failure::PartCollision { step: k, link: c0.link.clone(), point: c0.point },
                    _ => Failure::SceneCollision { step: k, link: c0.link.clone(), point: c0.point },
                });
                if deviation.is_none() {
                    out.progress = 0.5 + 0.5 * k as f64 / states.len() as f64;
                    out.states = k + 1;
                }
                if !record_all {
                    out.failure = first;
                    return (out, qs, base);
                }
            }
            if let Some(rec) = record.as_deref_mut() {
                rec[k].collisions = contacts;
            }
        }
        out.failure = deviation.or(first);
        out.success = out.failure.is_none();
        if out.success {
            out.states = states.len();
            out.progress = 1.0;
        }
        (out, qs, base)
    }

    /// The first contact of one robot state (self, part at `opening`, scene), if any: the
    /// per-state collision check of the plan checker, for benchmarks and tools.
    pub fn state_contact(&self, height: usize, base: &Pose, q: &[f64], opening: f64) -> Option<Contact> {
        let rh = &self.robots[height];
        let mut poses = rh.robot.kin.fk_all(q);
        for p in poses.iter_mut() {
            *p = base * *p;
        }
        self.state_contacts(height, &poses, opening, false).into_iter().next()
    }

    fn link_scene_contact(&self, rh: &RobotAtHeight, frame: usize, pose: &Pose) -> Option<[f64; 3]> {
        for (o, shape) in &rh.shapes.frames[frame] {
            if let Some(p) = self.scene.contact(&(pose * o), shape.as_ref()) {
                return Some([p.x, p.y, p.z]);
            }
        }
        None
    }

    /// Contacts at one state: self pairs, the part at `opening`, the static scene. With `all`
    /// false it stops at the first.
    fn state_contacts(&self, height: usize, poses: &[Pose], opening: f64, all: bool) -> Vec<Contact> {
        let rh = &self.robots[height];
        let kin = &rh.robot.kin;
        let names: Vec<&str> = if all { kin.frame_names().collect() } else { Vec::new() };
        let name = |i: usize| -> String {
            if all { names[i].to_string() } else { kin.frame_names().nth(i).unwrap_or("").to_string() }
        };
        let mut out = Vec::new();
        // Self: closed form for capsule pairs (segment distance against the radii), parry else.
        // World capsules of every frame in one buffer (one allocation per state).
        let mut flat: Vec<(Point3<f64>, Point3<f64>, f64)> = Vec::with_capacity(32);
        let mut ranges = [None::<(usize, usize)>; 32];
        for (fi, caps) in self.capsules.iter().enumerate().take(32) {
            if let Some(caps) = caps {
                let start = flat.len();
                flat.extend(caps.iter().map(|(a, b, r)| (poses[fi] * a, poses[fi] * b, *r)));
                ranges[fi] = Some((start, flat.len()));
            }
        }
        let seg = |fi: usize| ranges.get(fi).copied().flatten().map(|(a, b)| &flat[a..b]);
        let bounds = &self.bounds[height];
        for &(a, b) in &rh.robot.collision.self_pairs {
            // Bounding spheres apart: no contact possible.
            if let (Some((ca, ra)), Some((cb, rb))) = (bounds[a], bounds[b])
                && (poses[a] * ca - poses[b] * cb).norm() > ra + rb
            {
                continue;
            }
            if let (Some(ca), Some(cb)) = (seg(a), seg(b)) {
                let hit = ca.iter().find_map(|(a0, a1, ra)| {
                    cb.iter().find_map(|(b0, b1, rb)| {
                        let (p, q) = segment_closest(a0, a1, b0, b1);
                        ((p - q).norm() < ra + rb).then(|| {
                            let m = p + (q - p) * (ra / (ra + rb));
                            [m.x, m.y, m.z]
                        })
                    })
                });
                if let Some(p) = hit {
                    out.push(Contact { kind: "self".into(), link: name(a), other: Some(name(b)), point: p });
                    if !all {
                        return out;
                    }
                }
                continue;
            }
            if let Some(p) = rh.shapes.pair_contact(a, b, poses) {
                out.push(Contact { kind: "self".into(), link: name(a), other: Some(name(b)), point: p });
                if !all {
                    return out;
                }
            }
        }
        // The part at its opening (nearest precomputed sample); links whose capsules all lie
        // outside the part's bounding sphere are skipped.
        let sample = (opening.clamp(0.0, 1.0) * PART_SAMPLES as f64).round() as usize;
        let (ppose, pshape) = &self.part_shapes[sample];
        let (pc, pr) = self.part_spheres[sample];
        let pp = parry_pose(ppose);
        for (fi, shapes) in rh.shapes.frames.iter().enumerate() {
            if self.part_exempt[fi] {
                continue;
            }
            if let Some(caps) = seg(fi)
                && caps.iter().all(|(a, b, r)| {
                    let (q, _) = segment_closest(a, b, &pc, &pc);
                    (q - pc).norm() > pr + r
                })
            {
                continue;
            }
            for (o, s) in shapes {
                let lp = parry_pose(&(poses[fi] * o));
                if parry3d::query::intersection_test(&pp, pshape.as_ref(), &lp, s.as_ref())
                    .is_ok_and(|r| r.intersecting)
                {
                    let c = parry3d::query::contact(&pp, pshape.as_ref(), &lp, s.as_ref(), 0.0).ok().flatten();
                    let p = c.map(|c| [c.point1.x as f64, c.point1.y as f64, c.point1.z as f64]).unwrap_or([0.0; 3]);
                    out.push(Contact { kind: "part".into(), link: name(fi), other: None, point: p });
                    if !all {
                        return out;
                    }
                    break;
                }
            }
        }
        // The static scene (frames fixed to the base were checked at placement).
        for fi in 0..rh.shapes.frames.len() {
            if !self.moving[fi] {
                continue;
            }
            if let Some(p) = self.link_scene_contact(rh, fi, &poses[fi]) {
                out.push(Contact { kind: "scene".into(), link: name(fi), other: None, point: p });
                if !all {
                    return out;
                }
            }
        }
        out
    }
}

/// Robots for every column height of the grid (the embedded Panda).
pub fn panda_robots(grid: &GridSpec) -> crate::Result<Vec<RobotAtHeight>> {
    grid.heights
        .iter()
        .map(|&h| {
            let (robot, _) = crate::io::robot::load_robot(&crate::io::robot::RobotSource {
                base_height: Some(h),
                ..Default::default()
            })?;
            let shapes = ParryModel::new(&robot.collision);
            Ok(RobotAtHeight { robot, shapes })
        })
        .collect()
}

/// Joint-space linear interpolation through `qs` such that no joint moves more than `step` (rad)
/// between consecutive states; starts with `qs[0]` and ends with the last.
pub fn interpolate(qs: &[Vec<f64>], step: f64) -> Vec<Vec<f64>> {
    let mut states: Vec<Vec<f64>> = qs.first().cloned().into_iter().collect();
    for w in qs.windows(2) {
        let dmax = w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let n = ((dmax / step).ceil() as usize).max(1);
        for k in 1..=n {
            let t = k as f64 / n as f64;
            states.push(w[0].iter().zip(&w[1]).map(|(a, b)| a + (b - a) * t).collect());
        }
    }
    states
}

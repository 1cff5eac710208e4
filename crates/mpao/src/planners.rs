//! Classical planners the paper compares with: RRT-Connect (the `rrt` crate's dual tree) in the
//! robot's joint space, between IK solutions of the waypoints, with mpao's collision checks. Its
//! paths are then checked as any trajectory is (`Checker::check_given`): the paper finds that
//! RRT-Connect always finds a path but never tracks the handle.
//!
//! A state is free when it is within the joint limits and has no contact (self, scene, and the
//! part at the opening of the path point nearest the hand). The tree's nodes are `extend` apart
//! (rad, Euclidean over the joints; the crate's path leaves out the two nodes where the trees
//! met, so there two nodes are up to 3 × extend apart); the path found is checked again at the
//! method's 0.01 rad, every interpolated state for collisions too.

use crate::feasibility::{Checker, TrajectoryReport};
use crate::math::Pose;
use crate::object::articulation::Articulation;
use crate::robot::kinematics::Kinematics;
use nalgebra::{DMatrix, Matrix6xX, Vector6};
use rand::{Rng, SeedableRng};
use std::cell::RefCell;
use std::time::Instant;

/// Which configurations RRT-Connect joins.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Connect {
    /// Each waypoint's IK solution to the next (9 plans, concatenated).
    Waypoints,
    /// The first waypoint's solution to the last only.
    Ends,
}

#[derive(Debug, Clone, Copy)]
pub struct RrtOptions {
    /// Seed of the random samples (one generator per object and segment).
    pub seed: u64,
    /// Node spacing (rad, Euclidean over the joints).
    pub extend: f64,
    /// Samples per segment before giving up.
    pub max_samples: usize,
}

impl Default for RrtOptions {
    fn default() -> Self {
        RrtOptions { seed: 0, extend: 0.05, max_samples: 20_000 }
    }
}

/// What one RRT-Connect run gave.
#[derive(Debug, Clone)]
pub struct RrtResult {
    /// The configurations of the path found (None: a segment was not connected).
    pub path: Option<Vec<Vec<f64>>>,
    /// Segments connected, of those tried.
    pub segments: (usize, usize),
    pub seconds: f64,
    /// The path checked with the method's criteria.
    pub report: Option<TrajectoryReport>,
}

/// RRT-Connect from configuration to configuration of `targets` (the waypoints' IK solutions,
/// in order) for the robot at column height `height` standing at `base`.
pub fn rrt_connect(
    checker: &Checker,
    height: usize,
    base: &Pose,
    targets: &[Vec<f64>],
    connect: Connect,
    opts: &RrtOptions,
) -> RrtResult {
    let t = Instant::now();
    let kin = &checker.robots[height].robot.kin;
    let (lo, hi) = (kin.lower(), kin.upper());
    let is_free = |q: &[f64]| checker.state_free(height, base, q, None);
    let ends: Vec<&Vec<f64>> = match connect {
        Connect::Waypoints => targets.iter().collect(),
        Connect::Ends => targets.first().into_iter().chain(targets.last()).collect(),
    };
    let mut path: Vec<Vec<f64>> = ends.first().map(|q| vec![(*q).clone()]).unwrap_or_default();
    let tried = ends.len().saturating_sub(1);
    let mut connected = 0;
    for (k, w) in ends.windows(2).enumerate() {
        let rng = RefCell::new(rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed ^ ((k as u64 + 1) << 32)));
        let sample = || lo.iter().zip(&hi).map(|(l, h)| rng.borrow_mut().random_range(*l..=*h)).collect::<Vec<f64>>();
        // The crate takes both ends as given; a segment from or to a state in contact is none.
        if !is_free(w[0]) || !is_free(w[1]) {
            break;
        }
        match rrt::dual_rrt_connect(w[0], w[1], is_free, sample, opts.extend, opts.max_samples) {
            Ok(seg) => {
                connected += 1;
                // The segment starts at w[0], already in the path.
                path.extend(seg.into_iter().skip(1));
            }
            Err(_) => break,
        }
    }
    let ok = connected == tried && !path.is_empty();
    let report = ok.then(|| checker.check_given(height, base, &path));
    RrtResult { path: ok.then_some(path), segments: (connected, tried), seconds: t.elapsed().as_secs_f64(), report }
}

/// The constraint "the tip holds the handle at opening s" at x = (q, s), for the robot `kin`
/// standing at `base`, as a planner on the constraint's manifold needs it (the constrained
/// planner baseline calls it through the Python module): F(x) (6: the tip's position minus the
/// path point's, in the world; the rotation vector from the path's orientation to the tip's, in
/// the path's frame) and its Jacobian (6 × (dof + 1); the joints' columns from the robot's
/// geometric Jacobian, the last from the path's derivative in s). `s` is clamped to [0, 1].
///
/// The embedded Panda at its ready pose, against a drawer in front of it:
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
///     face: [[0.4, 0.2, 0.8], [0.4, -0.2, 0.8], [0.4, -0.2, 1.0], [0.4, 0.2, 1.0]].map(Point3::from),
///     handle: Handle { point: Point3::new(0.37, 0.0, 0.9), kind: HandleKind::Bar, direction: Some(Vector3::y_axis()), length: 0.2, synthesized: false },
///     axis: None,
///     range: 0.25,
///     thickness: 0.4,
///     part: None,
/// };
/// let art = Articulation::new(&drawer);
/// let (panda, _) = mpao::io::robot::load_robot(&Default::default()).unwrap();
/// let base = mpao::math::Pose::identity();
/// let q = mpao::robot::panda::READY;
/// let (f, j) = mpao::planners::holding_constraint(&panda.kin, &base, &art, &q, 0.5);
/// assert_eq!((j.nrows(), j.ncols()), (6, 8));
/// // The first three values: where the tip is, minus where the path wants it at s = 0.5.
/// let gap = panda.kin.fk_tip(&q).translation.vector - art.path(0.5).translation.vector;
/// assert!((f.fixed_rows::<3>(0) - gap).norm() < 1e-12);
/// // Opening the drawer moves the path point out along the face normal (−x): F grows along x.
/// assert!((j[(0, 7)] - 0.25).abs() < 1e-6, "{}", j[(0, 7)]);
/// ```
pub fn holding_constraint(
    kin: &Kinematics,
    base: &Pose,
    art: &Articulation,
    q: &[f64],
    s: f64,
) -> (Vector6<f64>, DMatrix<f64>) {
    let n = kin.dof();
    let s = s.clamp(0.0, 1.0);
    let mut jb = Matrix6xX::zeros(n);
    let tip = base * kin.fk_jacobian(q, &mut jb);
    let target = art.path(s);
    let rb = base.rotation.to_rotation_matrix();
    let dp = tip.translation.vector - target.translation.vector;
    let e = (target.rotation.inverse() * tip.rotation).scaled_axis();
    // d log(E) for E = R_path^T R_tip: a turn ω of the tip (world) is E·exp(R_tip^T ω), a turn
    // η of the path point (its frame) is exp(-η)·E; the inverse right and left Jacobians of
    // SO(3) at e map them onto e.
    let (jr_inv, jl_inv) = crate::math::so3_inverse_jacobians(&e);
    let tip_inv = tip.rotation.inverse().to_rotation_matrix();
    let mut j = DMatrix::<f64>::zeros(6, n + 1);
    for k in 0..n {
        let v = rb * jb.fixed_view::<3, 1>(0, k).into_owned();
        let w = jr_inv * (tip_inv * (rb * jb.fixed_view::<3, 1>(3, k).into_owned()));
        j.fixed_view_mut::<3, 1>(0, k).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, k).copy_from(&w);
    }
    // d/ds by central differences of the path, inside [0, 1].
    let h = 1e-5;
    let (a, b) = ((s - h).max(0.0), (s + h).min(1.0));
    let (pa, pb) = (art.path(a), art.path(b));
    let dv = (pb.translation.vector - pa.translation.vector) / (b - a);
    let eta = (pa.rotation.inverse() * pb.rotation).scaled_axis() / (b - a);
    j.fixed_view_mut::<3, 1>(0, n).copy_from(&(-dv));
    j.fixed_view_mut::<3, 1>(3, n).copy_from(&(jl_inv * (-eta)));
    (Vector6::new(dp.x, dp.y, dp.z, e.x, e.y, e.z), j)
}

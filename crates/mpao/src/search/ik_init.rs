//! The paper's IK baseline: instead of ranking Θ, solve inverse kinematics for the base and the
//! arm together — base position on the floor and yaw, at each column height, plus the 7 joints —
//! so that the gripper reaches the first waypoint, from random seeds. Each converged solution is
//! a candidate (the base fixed where IK put it, θ₀ = the arm's solution), decoded by SeqIK and
//! checked like any other. Its tries count decoded candidates, as for the grid scorers; the IK
//! attempts that did not converge are counted apart.
//!
//! Seeds: attempt j (from 0) uses column height j mod 4, a base drawn uniformly over the grid's
//! rectangle facing the object, and a uniform in-limit arm configuration, from a generator
//! seeded with (seed, object id, j) — the same candidates on any thread count. The solve keeps
//! the base inside the grid's rectangle (the region Θ covers) and within ±60° of facing the
//! object.

use super::{SearchResult, Try, decode_strategy, fnv1a};
use crate::feasibility::{Checker, Outcome};
use crate::math::{Pose, pose_error};
use crate::robot::ik::{IkOptions, IkWorkspace, random_configuration};
use crate::robot::kinematics::Kinematics;
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::time::Instant;

/// Largest turn away from facing the object (rad).
pub const MAX_YAW: f64 = std::f64::consts::FRAC_PI_3;

#[derive(Debug, Clone, PartialEq)]
pub struct IkInitOptions {
    /// IK attempts allowed (each from its own seed).
    pub attempts: usize,
    pub seed: u64,
    /// The solve: tolerances, iterations (the decoder's first-waypoint options by default).
    pub ik: IkOptions,
}

impl IkInitOptions {
    pub fn new(attempts: usize, seed: u64, ik: IkOptions) -> Self {
        IkInitOptions { attempts, seed, ik }
    }
}

/// A base + arm solution: grid coordinates (fractional row, col), yaw from facing, joints.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseArm {
    pub height: usize,
    pub row: f64,
    pub col: f64,
    pub yaw: f64,
    pub q: Vec<f64>,
}

/// The seed of attempt `j`.
pub fn seed_of(checker: &Checker, opts: &IkInitOptions, j: usize) -> BaseArm {
    let mut rng =
        ChaCha8Rng::seed_from_u64(opts.seed ^ fnv1a(&checker.obj.id) ^ (j as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let g = checker.grid;
    let height = j % g.heights.len();
    let row = rng.random_range(0.0..=(g.rows - 1) as f64);
    let col = rng.random_range(0.0..=(g.cols - 1) as f64);
    let q = random_configuration(&checker.robots[height].robot.kin, &mut rng);
    BaseArm { height, row, col, yaw: 0.0, q }
}

/// The base pose and tool pose (world) of a base + arm state, and the arm's Jacobian in the
/// base frame.
pub fn tip_and_arm_jacobian(
    checker: &Checker,
    kin: &Kinematics,
    s: &BaseArm,
    jac_arm: &mut Matrix6xX<f64>,
) -> (Pose, Pose) {
    let base = checker.grid.base_pose_at(checker.obj, s.row, s.col, s.yaw);
    let tip = base * kin.fk_jacobian(&s.q, jac_arm);
    (base, tip)
}

/// The tool's Jacobian over (row, col, yaw, q) in the world frame (rows: linear, angular
/// velocity): row and col move the base along the grid's directions by one spacing per unit,
/// yaw turns it about the vertical through its origin, the joints act as in the base frame.
pub fn base_arm_jacobian(checker: &Checker, base: &Pose, tip: &Pose, jac_arm: &Matrix6xX<f64>) -> DMatrix<f64> {
    let g = checker.grid;
    let n = jac_arm.ncols();
    let (h, right) = crate::candidates::GridSpec::directions(checker.obj);
    let mut j = DMatrix::<f64>::zeros(6, 3 + n);
    let r = base.rotation;
    let z = Vector3::z();
    let lever = z.cross(&(tip.translation.vector - base.translation.vector));
    let cols: [(Vector3<f64>, Vector3<f64>); 3] =
        [(h * g.spacing, Vector3::zeros()), (right * g.spacing, Vector3::zeros()), (lever, z)];
    for (c, (lin, ang)) in cols.iter().enumerate() {
        for k in 0..3 {
            j[(k, c)] = lin[k];
            j[(k + 3, c)] = ang[k];
        }
    }
    for c in 0..n {
        let lin = r * Vector3::new(jac_arm[(0, c)], jac_arm[(1, c)], jac_arm[(2, c)]);
        let ang = r * Vector3::new(jac_arm[(3, c)], jac_arm[(4, c)], jac_arm[(5, c)]);
        for k in 0..3 {
            j[(k, 3 + c)] = lin[k];
            j[(k + 3, 3 + c)] = ang[k];
        }
    }
    j
}

/// Damped least squares over (row, col, yaw, q) to put the tip on `target`; the base stays in
/// the grid's rectangle and within `MAX_YAW`. Returns the best state and whether it converged.
pub fn solve_base_arm(
    checker: &Checker,
    kin: &Kinematics,
    target: &Pose,
    start: BaseArm,
    ik: &IkOptions,
) -> (BaseArm, bool) {
    let g = checker.grid;
    let n = kin.dof();
    let mut jac_arm = Matrix6xX::zeros(n);
    let mut s = start;
    kin.clamp(&mut s.q);
    let w = ik.rotation_weight;
    let weights = Vector6::new(1.0, 1.0, 1.0, w, w, w);
    let mut best = (f64::INFINITY, s.clone());
    let mut stall = 0;
    for _ in 0..=ik.max_iterations {
        let (base, tip) = tip_and_arm_jacobian(checker, kin, &s, &mut jac_arm);
        let e = pose_error(target, &tip);
        let (pe, re) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        if pe <= ik.tol_position && re <= ik.tol_rotation {
            return (s, true);
        }
        let we = e.component_mul(&weights);
        let cost = 0.5 * we.dot(&we);
        if cost < best.0 {
            if cost < 0.98 * best.0 {
                stall = 0;
            }
            best = (cost, s.clone());
        } else {
            stall += 1;
            if stall >= ik.stall_window {
                break;
            }
        }
        let mut j = base_arm_jacobian(checker, &base, &tip, &jac_arm);
        for rr in 0..6 {
            for c in 0..3 + n {
                j[(rr, c)] *= weights[rr];
            }
        }
        let mut a = &j * j.transpose();
        for d in 0..6 {
            a[(d, d)] += cost + ik.min_damping;
        }
        let Some(ch) = a.cholesky() else { break };
        let dx: DVector<f64> = j.transpose() * ch.solve(&DVector::from_column_slice(we.as_slice()));
        s.row = (s.row + dx[0]).clamp(0.0, (g.rows - 1) as f64);
        s.col = (s.col + dx[1]).clamp(0.0, (g.cols - 1) as f64);
        s.yaw = (s.yaw + dx[2]).clamp(-MAX_YAW, MAX_YAW);
        for (k, v) in s.q.iter_mut().enumerate() {
            *v += dx[3 + k];
        }
        kin.clamp(&mut s.q);
    }
    (best.1, false)
}

/// The search with `ik-init` candidates: attempts in seed order, each converged solution
/// decoded, until the first success, `max_tries` decoded candidates or `opts.attempts` attempts.
/// Attempts run a few at a time in parallel; the first success in attempt order wins.
pub fn search_ik_init(checker: &Checker, opts: &IkInitOptions, max_tries: usize) -> SearchResult {
    let t = Instant::now();
    let dof = checker.robots[0].robot.kin.dof();
    let target = checker.targets[0];
    let batch = rayon::current_num_threads().max(1);
    let mut tries = Vec::new();
    let mut found = None;
    let mut attempts = 0;
    'outer: while attempts < opts.attempts && tries.len() < max_tries {
        let js: Vec<usize> = (attempts..(attempts + batch).min(opts.attempts)).collect();
        let results: Vec<Option<(BaseArm, Outcome)>> = js
            .par_iter()
            .map_init(
                || IkWorkspace::new(dof),
                |ws, &j| {
                    let start = seed_of(checker, opts, j);
                    let kin = &checker.robots[start.height].robot.kin;
                    let (sol, ok) = solve_base_arm(checker, kin, &target, start, &opts.ik);
                    ok.then(|| {
                        let base = checker.grid.base_pose_at(checker.obj, sol.row, sol.col, sol.yaw);
                        let out = decode_strategy(checker, sol.height, &base, &sol.q, ws);
                        (sol, out)
                    })
                },
            )
            .collect();
        for r in results {
            attempts += 1;
            let Some((sol, outcome)) = r else { continue };
            let ok = outcome.success;
            tries.push(Try {
                index: None,
                height: sol.height,
                arm: None,
                base: checker.grid.base_pose_at(checker.obj, sol.row, sol.col, sol.yaw),
                theta0: sol.q,
                score: 1.0,
                outcome,
                given: None,
            });
            if ok {
                found = Some(tries.len() - 1);
                break 'outer;
            }
            if tries.len() >= max_tries {
                break 'outer;
            }
        }
    }
    SearchResult { tries, found, ik_attempts: attempts, seconds: t.elapsed().as_secs_f64() }
}

//! Inverse kinematics: Levenberg–Marquardt on the full 6-D pose error with joint limits, seeded
//! random restarts for cold solves, and Sequential IK (each waypoint warm-started from the last).
//!
//! The damping follows Sugihara (2011): lambda = E + lambda_min with E the weighted squared
//! error, so steps are cautious far from the target and Gauss–Newton-fast close to it.

use super::kinematics::Kinematics;
use crate::math::{Pose, pose_error};
use nalgebra::{Matrix6, Matrix6xX, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkOptions {
    /// Converged when the tip is within this distance of the target (m)...
    pub tol_position: f64,
    /// ...and within this angle (rad).
    pub tol_rotation: f64,
    /// Iteration cap of one local solve.
    pub max_iterations: usize,
    /// Extra attempts from random configurations after the seed fails (cold solves only).
    pub restarts: usize,
    /// Seed of the random restarts.
    pub seed: u64,
    /// Weight of the rotation error (per rad) against the position error (per m).
    pub rotation_weight: f64,
    /// Smallest damping, keeps steps bounded at singularities.
    pub min_damping: f64,
    /// A solve stops early after this many iterations without a 2 % error decrease.
    pub stall_window: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            tol_position: 1e-4,
            tol_rotation: 1e-4,
            max_iterations: 100,
            restarts: 50,
            seed: 0,
            rotation_weight: 0.5,
            min_damping: 1e-6,
            stall_window: 12,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkSolution {
    pub q: Vec<f64>,
    pub converged: bool,
    /// Remaining translation error (m) and rotation error (rad) at `q`.
    pub position_error: f64,
    pub rotation_error: f64,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// Local solves run (1 = the seed alone).
    pub attempts: usize,
}

/// Reusable buffers, so hot loops (SeqIK over thousands of candidates) do not allocate.
pub struct IkWorkspace {
    jac: Matrix6xX<f64>,
    q: Vec<f64>,
    best: Vec<f64>,
    dq: Vec<f64>,
}

impl IkWorkspace {
    pub fn new(dof: usize) -> Self {
        IkWorkspace { jac: Matrix6xX::zeros(dof), q: vec![0.0; dof], best: vec![0.0; dof], dq: vec![0.0; dof] }
    }
}

/// Outcome of one local solve; `ws.best` holds the best configuration found.
#[derive(Debug, Clone, Copy)]
struct Local {
    converged: bool,
    position_error: f64,
    rotation_error: f64,
    iterations: usize,
}

fn local_solve(kin: &Kinematics, target: &Pose, seed: &[f64], opts: &IkOptions, ws: &mut IkWorkspace) -> Local {
    ws.q.copy_from_slice(seed);
    kin.clamp(&mut ws.q);
    let w = opts.rotation_weight;
    let weights = Vector6::new(1.0, 1.0, 1.0, w, w, w);
    let mut best = (f64::INFINITY, 0.0, 0.0);
    let mut stall = 0;
    for it in 0..=opts.max_iterations {
        let tip = kin.fk_jacobian(&ws.q, &mut ws.jac);
        let e = pose_error(target, &tip);
        let (pe, re) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        let we = e.component_mul(&weights);
        let cost = 0.5 * we.dot(&we);
        if cost < best.0 {
            if cost < 0.98 * best.0 {
                stall = 0;
            }
            best = (cost, pe, re);
            ws.best.copy_from_slice(&ws.q);
        } else {
            stall += 1;
        }
        if pe <= opts.tol_position && re <= opts.tol_rotation {
            ws.best.copy_from_slice(&ws.q);
            return Local { converged: true, position_error: pe, rotation_error: re, iterations: it };
        }
        if it == opts.max_iterations || stall >= opts.stall_window {
            return Local { converged: false, position_error: best.1, rotation_error: best.2, iterations: it };
        }
        // Weighted Jacobian rows; solve (J J^T + lambda I) y = e, dq = J^T y.
        for col in ws.jac.as_mut_slice().chunks_exact_mut(6) {
            for (v, w) in col.iter_mut().zip(weights.iter()) {
                *v *= w;
            }
        }
        let lambda = cost + opts.min_damping;
        let mut a = jjt(&ws.jac);
        for d in 0..6 {
            a[(d, d)] += lambda;
        }
        let Some(ch) = a.cholesky() else {
            return Local { converged: false, position_error: best.1, rotation_error: best.2, iterations: it };
        };
        jt_mul(&ws.jac, &ch.solve(&we), &mut ws.dq);
        let dq = &mut ws.dq;
        // Joints resting on a limit that the step pushes further out are frozen for this step
        // and the step is re-solved without them, so the other joints take up the motion
        // (a plain clamp would stall here).
        let mut frozen = false;
        for (c, j) in kin.joints().iter().enumerate() {
            let q = ws.q[c];
            if (q <= j.lower && dq[c] < 0.0) || (q >= j.upper && dq[c] > 0.0) {
                ws.jac.as_mut_slice()[6 * c..6 * c + 6].fill(0.0);
                frozen = true;
            }
        }
        if frozen {
            let mut a = jjt(&ws.jac);
            for d in 0..6 {
                a[(d, d)] += lambda;
            }
            if let Some(ch) = a.cholesky() {
                jt_mul(&ws.jac, &ch.solve(&we), dq);
            }
        }
        for (k, v) in ws.q.iter_mut().enumerate() {
            *v += dq[k];
        }
        kin.clamp(&mut ws.q);
    }
    unreachable!("the loop returns at it == max_iterations")
}

/// J Jᵀ, bit for bit what nalgebra's product gives, without its allocation and packing: a
/// dynamic-width product goes through matrixmultiply, whose x86-64 kernels with FMA (AVX2's
/// 8×4 and AVX-512's 8×8 tiles alike) sum each entry as fused multiply-adds over the columns in
/// order from zero, then scale by α = 1 and store it as it is (β = 0: a partial tile is copied,
/// not added). On any other CPU nalgebra's product itself runs, so every machine keeps its own
/// results. Tested against nalgebra's product in this module's tests.
pub fn jjt(j: &Matrix6xX<f64>) -> Matrix6<f64> {
    #[cfg(target_arch = "x86_64")]
    if vector_kernel() {
        // SAFETY: `jjt_fma` needs AVX2 and FMA, and `vector_kernel` found both on this CPU.
        #[allow(unsafe_code)]
        return unsafe { jjt_fma(j) };
    }
    j * j.transpose()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn jjt_fma(j: &Matrix6xX<f64>) -> Matrix6<f64> {
    use std::arch::x86_64::{_mm_fmadd_pd, _mm_loadu_pd, _mm_set1_pd, _mm_setzero_pd, _mm_storeu_pd};
    use std::arch::x86_64::{_mm256_fmadd_pd, _mm256_loadu_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_storeu_pd};
    // Column by column of J, its outer product added into all 36 entries (rows 0–3 and 4–5 of
    // each output column as one 4- and one 2-lane vector): every lane is one fused
    // multiply-add, so entry (r, c) sums j_rl j_cl over l in order from zero, as the kernel
    // does, and (c, r) sums the same exact products (a fused product does not round): the
    // upper triangle's value mirrored, as the kernel stores it.
    let mut lo = [_mm256_setzero_pd(); 6];
    let mut hi = [_mm_setzero_pd(); 6];
    for col in j.as_slice().chunks_exact(6) {
        // SAFETY: `col` holds 6 values: lanes 0–3 and 4–5 are in bounds.
        #[allow(unsafe_code)]
        let (a, b) = unsafe { (_mm256_loadu_pd(col.as_ptr()), _mm_loadu_pd(col.as_ptr().add(4))) };
        for c in 0..6 {
            lo[c] = _mm256_fmadd_pd(a, _mm256_set1_pd(col[c]), lo[c]);
            hi[c] = _mm_fmadd_pd(b, _mm_set1_pd(col[c]), hi[c]);
        }
    }
    let mut out = Matrix6::zeros();
    for (c, o) in out.as_mut_slice().chunks_exact_mut(6).enumerate() {
        // SAFETY: `o` is one output column of 6 values.
        #[allow(unsafe_code)]
        unsafe {
            _mm256_storeu_pd(o.as_mut_ptr(), lo[c]);
            _mm_storeu_pd(o.as_mut_ptr().add(4), hi[c]);
        }
    }
    out
}

/// Whether `jjt_fma` may run here: where matrixmultiply's fused kernel runs (whose bits it
/// gives) and the CPU has AVX2 (its target features).
#[cfg(target_arch = "x86_64")]
fn vector_kernel() -> bool {
    fma_kernel() && is_x86_feature_detected!("avx2")
}

/// Whether matrixmultiply runs one of its fused multiply-add kernels on this CPU (its own
/// selection rule: AVX-512F first, then FMA with AVX2; plain AVX and the fallback multiply and
/// add apart, so they keep nalgebra's product).
#[cfg(target_arch = "x86_64")]
fn fma_kernel() -> bool {
    use std::sync::OnceLock;
    static FMA: OnceLock<bool> = OnceLock::new();
    *FMA.get_or_init(|| {
        is_x86_feature_detected!("fma") && (is_x86_feature_detected!("avx512f") || is_x86_feature_detected!("avx2"))
    })
}

/// `out` = Jᵀ y, bit for bit nalgebra's `j.transpose() * y` (its matrix–vector product sums
/// column by column: entry i is ((Jᵀ_i0 y_0 + Jᵀ_i1 y_1) + …), plain multiplies and adds), without
/// allocating the transpose.
pub fn jt_mul(j: &Matrix6xX<f64>, y: &Vector6<f64>, out: &mut [f64]) {
    for (c, o) in out.iter_mut().enumerate() {
        let mut acc = j[(0, c)] * y[0];
        for r in 1..6 {
            acc += j[(r, c)] * y[r];
        }
        *o = acc;
    }
}

/// One local solve from `seed` (a warm start). Deterministic.
pub fn solve(kin: &Kinematics, target: &Pose, seed: &[f64], opts: &IkOptions) -> IkSolution {
    let mut ws = IkWorkspace::new(kin.dof());
    solve_in(kin, target, seed, opts, &mut ws)
}

pub fn solve_in(kin: &Kinematics, target: &Pose, seed: &[f64], opts: &IkOptions, ws: &mut IkWorkspace) -> IkSolution {
    let r = local_solve(kin, target, seed, opts, ws);
    IkSolution {
        q: ws.best.clone(),
        converged: r.converged,
        position_error: r.position_error,
        rotation_error: r.rotation_error,
        iterations: r.iterations,
        attempts: 1,
    }
}

/// A cold solve: from `seed`, then from up to `opts.restarts` random in-limit configurations drawn
/// from a generator seeded with `opts.seed`. Returns the first converged solution, or the best.
pub fn solve_with_restarts(kin: &Kinematics, target: &Pose, seed: &[f64], opts: &IkOptions) -> IkSolution {
    let mut ws = IkWorkspace::new(kin.dof());
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut start = seed.to_vec();
    let mut total = 0;
    let mut best: Option<IkSolution> = None;
    for attempt in 0..=opts.restarts {
        if attempt > 0 {
            start = random_configuration(kin, &mut rng);
        }
        let r = local_solve(kin, target, &start, opts, &mut ws);
        total += r.iterations;
        let better = best.as_ref().is_none_or(|b| {
            r.position_error + opts.rotation_weight * r.rotation_error
                < b.position_error + opts.rotation_weight * b.rotation_error
        });
        if r.converged || better {
            best = Some(IkSolution {
                q: ws.best.clone(),
                converged: r.converged,
                position_error: r.position_error,
                rotation_error: r.rotation_error,
                iterations: total,
                attempts: attempt + 1,
            });
        }
        if r.converged {
            break;
        }
    }
    let mut b = best.expect("at least one attempt");
    b.iterations = total;
    b
}

/// Uniform in the joint limits; continuous joints in [-pi, pi].
pub fn random_configuration(kin: &Kinematics, rng: &mut impl Rng) -> Vec<f64> {
    kin.joints()
        .iter()
        .map(|j| {
            let (lo, hi) = (j.lower.max(-std::f64::consts::PI), j.upper.min(std::f64::consts::PI));
            if hi > lo { rng.random_range(lo..=hi) } else { lo }
        })
        .collect()
}

/// Per-waypoint outcome of Sequential IK.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WaypointSolve {
    pub converged: bool,
    pub position_error: f64,
    pub rotation_error: f64,
    pub iterations: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeqIkResult {
    /// Joint vectors of the waypoints solved so far (up to and including a failed one).
    pub solutions: Vec<Vec<f64>>,
    pub waypoints: Vec<WaypointSolve>,
    /// Index (0-based) of the first waypoint that did not converge; None when all did.
    pub first_failure: Option<usize>,
}

impl SeqIkResult {
    pub fn succeeded(&self) -> bool {
        self.first_failure.is_none()
    }
}

/// Sequential IK: waypoint t is solved from the solution of t-1, the first from `theta0`. The
/// initialization is the strategy, so no random restarts happen here; it stops at the first
/// waypoint that does not converge.
pub fn seq_ik(kin: &Kinematics, theta0: &[f64], targets: &[Pose], opts: &IkOptions) -> SeqIkResult {
    let mut ws = IkWorkspace::new(kin.dof());
    seq_ik_in(kin, theta0, targets, opts, &mut ws)
}

pub fn seq_ik_in(
    kin: &Kinematics,
    theta0: &[f64],
    targets: &[Pose],
    opts: &IkOptions,
    ws: &mut IkWorkspace,
) -> SeqIkResult {
    let mut out =
        SeqIkResult { solutions: Vec::with_capacity(targets.len()), waypoints: Vec::new(), first_failure: None };
    let mut seed = theta0.to_vec();
    for (t, target) in targets.iter().enumerate() {
        let r = local_solve(kin, target, &seed, opts, ws);
        out.solutions.push(ws.best.clone());
        out.waypoints.push(WaypointSolve {
            converged: r.converged,
            position_error: r.position_error,
            rotation_error: r.rotation_error,
            iterations: r.iterations,
        });
        if !r.converged {
            out.first_failure = Some(t);
            break;
        }
        seed.copy_from_slice(&ws.best);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand-written products must be nalgebra's bit for bit, or labels would change.
    #[test]
    fn products_are_nalgebras_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [1, 6, 7, 9] {
            for _ in 0..20000 {
                let scale = 10f64.powi(rng.random_range(-6..3));
                let mut j = Matrix6xX::from_fn(n, |_, _| rng.random_range(-1.0..1.0) * scale);
                // Frozen joints' columns are zeroed in the solver: products with zeros too.
                if rng.random_bool(0.3) {
                    j.column_mut(rng.random_range(0..n)).fill(0.0);
                }
                let y = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
                let (a, b) = (jjt(&j), &j * j.transpose());
                assert!(a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "J Jᵀ differs:\n{a}\n{b}");
                // The hand-written kernel itself, where this CPU runs it (jjt above may be
                // nalgebra's own product here).
                #[cfg(target_arch = "x86_64")]
                if vector_kernel() {
                    // SAFETY: vector_kernel found AVX2 and FMA on this CPU.
                    #[allow(unsafe_code)]
                    let f = unsafe { jjt_fma(&j) };
                    assert!(f.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "FMA J Jᵀ differs");
                }
                let mut dq = vec![0.0; n];
                jt_mul(&j, &y, &mut dq);
                let want = j.transpose() * y;
                assert!(dq.iter().zip(want.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "Jᵀ y differs");
            }
        }
    }
}

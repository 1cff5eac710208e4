//! An exact outer bound of where a revolute chain can put its tool: a point on the first joint's
//! axis (the shoulder, fixed in the base frame) and a point on the last joint's axis (the wrist,
//! fixed in the tip frame) are never farther apart than the chain's length between the axes.
//!
//! Why it holds: a point on joint i's axis does not move when joint i turns, so it is fixed in
//! both the link before and the link after that joint. Two such points on consecutive axes are
//! then fixed in one link, at a constant distance whatever the configuration (and whatever the
//! joint limits). The triangle inequality over the chain of points bounds the shoulder–wrist
//! distance by the sum of those constants. Where the points lie on their axes is free; any
//! choice gives a valid bound, and the one here is made short by minimising the sum.
//!
//! IK uses it to skip a solve that cannot converge: a solution within (`tol_position`,
//! `tol_rotation`) of a target puts the wrist within `tol_position + tol_rotation · r` of the
//! target's wrist point (r: the wrist's distance from the tool frame), so a target whose wrist
//! point lies farther than the chain's length plus that slack from the shoulder fails whatever
//! the seed, the iteration cap or the damping.

use crate::math::Pose;
use nalgebra::{Point3, Vector3};

/// The bound of one chain (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// The point on the first axis, in the base frame.
    pub shoulder: Point3<f64>,
    /// The point on the last axis, in the tip frame.
    pub wrist: Point3<f64>,
    /// The largest shoulder–wrist distance any configuration can have (m).
    pub length: f64,
}

/// Slack for rounding in forward kinematics and in the convergence test (m); far above the
/// ~1e-15 m of either, far below any distance that matters.
const ROUNDING: f64 = 1e-9;

impl Reach {
    /// The bound for a chain of revolute joints: `steps` are each joint's fixed origin (from the
    /// previous joint's frame) and its unit axis (in its own frame), `tip_offset` the tip frame
    /// in the last joint's frame. None for an empty chain.
    pub fn of_revolute_chain(steps: &[(Pose, Vector3<f64>)], tip_offset: &Pose) -> Option<Reach> {
        let n = steps.len();
        if n == 0 {
            return None;
        }
        // Segment i joins the point t_i·a_i of axis i (its own frame) and the point
        // u_i + b_i·t_{i+1} of axis i + 1 (the same frame).
        let segs: Vec<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> = (0..n - 1)
            .map(|i| {
                let (o, a_next) = &steps[i + 1];
                (steps[i].1, o.translation.vector, o.rotation * a_next)
            })
            .collect();
        let seg_len = |i: usize, t: &[f64]| {
            let (a, u, b) = &segs[i];
            (u + b * t[i + 1] - a * t[i]).norm()
        };
        let total = |t: &[f64]| (0..n - 1).map(|i| seg_len(i, t)).sum::<f64>();
        // Start each point at the foot of the common perpendicular with the next axis, then
        // coordinate descent: each t_i moves only its two segments, a convex function of t_i,
        // minimised by golden-section search.
        let mut t = vec![0.0; n];
        for i in 0..n - 1 {
            let (a, u, b) = &segs[i];
            let ab = a.dot(b);
            let den = 1.0 - ab * ab;
            if den > 1e-9 {
                // Minimise |u + b s − a r| over r (this axis) and s (the next).
                let (au, bu) = (a.dot(u), b.dot(u));
                t[i] = (au - ab * bu) / den;
            } else {
                t[i] = a.dot(u);
            }
        }
        let local = |t: &[f64], i: usize| -> f64 {
            let mut s = 0.0;
            if i > 0 {
                s += seg_len(i - 1, t);
            }
            if i + 1 < n {
                s += seg_len(i, t);
            }
            s
        };
        for _sweep in 0..60 {
            for i in 0..n {
                let (mut lo, mut hi) = (t[i] - 2.0, t[i] + 2.0);
                let g = 0.5 * (5f64.sqrt() - 1.0);
                let mut tt = t.clone();
                let f = |x: f64, tt: &mut Vec<f64>| {
                    tt[i] = x;
                    local(tt, i)
                };
                for _ in 0..80 {
                    let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                    if f(x1, &mut tt) <= f(x2, &mut tt) {
                        hi = x2;
                    } else {
                        lo = x1;
                    }
                }
                let x = 0.5 * (lo + hi);
                let before = local(&t, i);
                if f(x, &mut tt) < before {
                    t[i] = x;
                }
            }
        }
        let (o0, a0) = &steps[0];
        let shoulder = o0 * Point3::from(a0 * t[0]);
        let wrist = tip_offset.inverse() * Point3::from(steps[n - 1].1 * t[n - 1]);
        Some(Reach { shoulder, wrist, length: total(&t) })
    }

    /// How far (m) the wrist point of `target` (a tip pose in the base frame) lies beyond what
    /// any configuration within (`tol_position`, `tol_rotation`) of it could reach; positive:
    /// no such configuration exists.
    pub fn excess(&self, target: &Pose, tol_position: f64, tol_rotation: f64) -> f64 {
        let d = (target * self.wrist - self.shoulder).norm();
        let slack = tol_position + tol_rotation * self.wrist.coords.norm() + ROUNDING;
        d - (self.length + slack)
    }
}

//! Stage 2 of the checker: Sequential IK through the handle's path from θ₀, each target
//! warm-started from the previous solution, with adaptive refinement of segments where the
//! solve fails or the joint-linear motion leaves the path.

use super::{Checker, Failure};
use crate::math::Pose;
use crate::robot::ik::{IkWorkspace, solve_in};

/// The joint vectors SeqIK solved, in order, and the opening fraction of the path target each
/// one reached (waypoint t at exactly `Articulation::waypoint_fractions(10)[t]`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Solved {
    pub q: Vec<Vec<f64>>,
    pub s: Vec<f64>,
}

/// A piece of the handle's path between two targets, at bisection depth `depth`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Segment {
    sa: f64,
    sb: f64,
    /// The path pose at `sb` (world).
    target: Pose,
    depth: usize,
}

impl Checker<'_> {
    /// Stage 2, Sequential IK through the targets (in the base frame) from θ₀, with adaptive
    /// refinement when `refine` > 0. On failure also what was reached, the failing target's
    /// best attempt last; the failure names the waypoint being approached (a target between
    /// waypoints t − 1 and t counts as t).
    pub fn seq_ik(
        &self,
        height: usize,
        base: &Pose,
        theta0: &[f64],
        ws: &mut IkWorkspace,
    ) -> std::result::Result<Solved, (Failure, Solved)> {
        let kin = &self.robots[height].robot.kin;
        let inv = base.inverse();
        let mut out = Solved { q: Vec::with_capacity(self.targets.len()), s: Vec::with_capacity(self.targets.len()) };
        let failed = |t: usize, e: (f64, f64)| Failure::IkFailed {
            waypoint: t.div_ceil(self.opts.substeps),
            position_error: e.0,
            rotation_error: e.1,
        };
        let first = inv * self.targets[0];
        // A first target beyond the arm's reach fails whatever the solve does (robot::reach):
        // its error is the bound's, how far the target's wrist point lies beyond the reach.
        let o = &self.opts.ik_first;
        if let Some(excess) = self.robots[height].reach.map(|r| r.excess(&first, o.tol_position, o.tol_rotation))
            && excess > 0.0
        {
            out.q.push(theta0.to_vec());
            out.s.push(self.fractions[0]);
            return Err((failed(0, (excess, 0.0)), out));
        }
        let r = solve_in(kin, &first, theta0, o, ws);
        out.q.push(r.q);
        out.s.push(self.fractions[0]);
        if !r.converged {
            return Err((failed(0, (r.position_error, r.rotation_error)), out));
        }
        for t in 1..self.targets.len() {
            let seg = Segment { sa: self.fractions[t - 1], sb: self.fractions[t], target: self.targets[t], depth: 0 };
            if let Err(e) = self.solve_segment(height, base, &inv, seg, &mut out, ws) {
                return Err((failed(t, e), out));
            }
        }
        Ok(out)
    }

    /// Solves from the last joint vector of `out` to the segment's end, halving the segment
    /// while the solve fails or the joint-linear motion's middle misses the path (see
    /// `CheckOptions::refine`); appends what it solved. On failure the best attempt is
    /// appended and its remaining errors returned.
    fn solve_segment(
        &self,
        height: usize,
        base: &Pose,
        inv: &Pose,
        seg: Segment,
        out: &mut Solved,
        ws: &mut IkWorkspace,
    ) -> std::result::Result<(), (f64, f64)> {
        let kin = &self.robots[height].robot.kin;
        let qa = out.q.last().expect("the first target is solved");
        let r = solve_in(kin, &(inv * seg.target), qa, &self.opts.ik, ws);
        let refine = seg.depth < self.opts.refine;
        if r.converged {
            let on_path = !refine || {
                let mid: Vec<f64> = qa.iter().zip(&r.q).map(|(a, b)| 0.5 * (a + b)).collect();
                let o = &self.opts;
                self.art.tracks_within_half(&(base * kin.fk_tip(&mid)), o.path_translation, o.path_rotation)
            };
            if on_path {
                out.q.push(r.q);
                out.s.push(seg.sb);
                return Ok(());
            }
        } else if !refine {
            out.q.push(r.q);
            out.s.push(seg.sb);
            return Err((r.position_error, r.rotation_error));
        }
        let sm = 0.5 * (seg.sa + seg.sb);
        let n = out.q.len();
        let halves = self
            .solve_segment(
                height,
                base,
                inv,
                Segment { sb: sm, target: self.art.path(sm), depth: seg.depth + 1, ..seg },
                out,
                ws,
            )
            .and_then(|()| {
                self.solve_segment(height, base, inv, Segment { sa: sm, depth: seg.depth + 1, ..seg }, out, ws)
            });
        match halves {
            Ok(()) => Ok(()),
            // The direct solution converged: keep it and let the tracking stage judge.
            Err(_) if r.converged => {
                out.q.truncate(n);
                out.s.truncate(n);
                out.q.push(r.q);
                out.s.push(seg.sb);
                Ok(())
            }
            Err(e) => Err(e),
        }
    }
}

//! Given trajectories (a planner's, a network's) checked with the method's criteria, every
//! stage measured: what `check-trajectory` reports.

use super::*;

/// A given joint trajectory checked with the method's criteria, everything measured (not
/// stopping at the first failure): what `check-trajectory` reports.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryReport {
    /// The method's verdict, as for a decoded plan: base placement, goal, tracking and
    /// collisions, in check order.
    pub outcome: Outcome,
    /// The last configuration's distance from the goal, the last waypoint (m, rad).
    pub goal_translation: f64,
    pub goal_rotation: f64,
    /// Configurations outside the robot's joint limits: (configuration, joint, value).
    pub outside_limits: Vec<(usize, usize, f64)>,
    /// Every interpolated state (at most `max_joint_step` apart): joints, opening, deviation
    /// from the handle's path, contacts.
    pub steps: Vec<StepState>,
}

impl TrajectoryReport {
    /// Feasible by the method's criteria and within the joint limits.
    pub fn success(&self) -> bool {
        self.outcome.success && self.outside_limits.is_empty()
    }

    /// Largest deviation from the handle's path over every state (m, rad).
    pub fn max_deviation(&self) -> (f64, f64) {
        self.steps.iter().fold((0.0, 0.0), |(t, r), s| (f64::max(t, s.translation), f64::max(r, s.rotation)))
    }
}

impl Checker<'_> {
    /// Checks configurations `qs` (the robot at column height `height` standing at `base`) as a
    /// decoded plan's targets are checked: interpolated at `max_joint_step`, the goal, every
    /// state against the handle's path and for collisions. Unlike decoding, every stage is
    /// measured even after one fails, so the report shows all that is wrong.
    pub fn check_given(&self, height: usize, base: &Pose, qs: &[Vec<f64>]) -> TrajectoryReport {
        let kin = &self.robots[height].robot.kin;
        let (lo, hi) = (kin.lower(), kin.upper());
        let outside_limits = qs
            .iter()
            .enumerate()
            .flat_map(|(i, q)| {
                q.iter().enumerate().filter(|&(j, &v)| v < lo[j] || v > hi[j]).map(move |(j, &v)| (i, j, v))
            })
            .collect();
        let (goal_translation, goal_rotation) = match (qs.last(), self.waypoints.last()) {
            (Some(q), Some(g)) => crate::math::pose_distance(&(base * kin.fk_tip(q)), g),
            _ => (f64::INFINITY, f64::INFINITY),
        };
        let mut steps = Steps::default();
        let outcome = match self.place_base(height, base) {
            Err(f) => Outcome { failure: Some(f), ..Outcome::unfinished(0.0) },
            Ok(()) => self.check_trajectory(height, base, qs, &mut steps),
        };
        // Decoding stops before the path at a failed base or goal; measure the path anyway.
        if steps.0.is_empty() && !qs.is_empty() {
            let states = interpolate(qs, self.opts.max_joint_step);
            let tr = self.tracking(height, base, &states, &mut steps);
            self.collisions(height, base, &states, &tr.openings, &mut steps);
        }
        TrajectoryReport { outcome, goal_translation, goal_rotation, outside_limits, steps: steps.0 }
    }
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

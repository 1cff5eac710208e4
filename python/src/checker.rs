//! `StateChecker`: the method's per-state checks of one object for a planner outside mpao, an
//! owned `mpao::problem::Problem` and the robot's placement.

use crate::{PyObj, PyScene, Res, err, flags, ok};
use mpao::feasibility::{Checker, RobotAtHeight};
use mpao::problem::Problem;
use pyo3::prelude::*;

/// The robots and where the one checked stands.
struct Owned<'a> {
    robots: &'a [RobotAtHeight],
    height: usize,
    base: mpao::math::Pose,
}

/// The method's per-state checks for one object, the robot standing at one base: what a
/// planner outside mpao (e.g. OMPL, `baselines/constrained_planner.py`) calls for every state
/// it samples. Built once (the part's collision shapes, the depth voxels with `--obstacles
/// depth`); each call is one forward kinematics and one collision query.
#[pyclass(frozen, name = "StateChecker", module = "mpao")]
pub(crate) struct PyStateChecker {
    problem: Problem,
    height: usize,
    base: mpao::math::Pose,
}

fn pose_arg(m: [[f64; 4]; 4], what: &str) -> Res<mpao::math::Pose> {
    mpao::math::pose_from_rows(&m)
        .ok_or_else(|| err(mpao::Error::flag(format!("{what}: not a rigid 4 × 4 transform (rows)"))))
}

impl PyStateChecker {
    fn with<T>(&self, f: impl FnOnce(&Owned, &Checker) -> T) -> T {
        let o = Owned { robots: &self.problem.parts().robots, height: self.height, base: self.base };
        f(&o, self.problem.checker())
    }

    fn joints(&self, q: &[f64]) -> Res<()> {
        let n = self.with(|o, _| o.robots[o.height].robot.kin.dof());
        if q.len() != n || q.iter().any(|v| !v.is_finite()) {
            return Err(err(mpao::Error::mismatch(format!("q: expected {n} finite joint values, got {}", q.len()))));
        }
        Ok(())
    }
}

#[pymethods]
impl PyStateChecker {
    /// The checks of `obj` in `scene` (decode flags as the commands', e.g. `--obstacles depth`)
    /// for the robot at column height index `height` standing at `base` (4 × 4, world).
    #[new]
    fn new(
        py: Python<'_>,
        scene: &PyScene,
        obj: &PyObj,
        height: usize,
        base: [[f64; 4]; 4],
        flags: Vec<String>,
    ) -> Res<Self> {
        let (decode, _) = self::flags(&flags)?;
        let base = pose_arg(base, "base")?;
        if height >= decode.grid.heights.len() {
            return Err(err(mpao::Error::flag(format!(
                "height {height}: the grid has {} column heights",
                decode.grid.heights.len()
            ))));
        }
        ok(py.detach(|| Ok(PyStateChecker { problem: crate::problem_of(&decode, scene, obj)?, height, base })))
    }

    /// The tip's pose in the world at joints `q` (4 × 4, rows).
    fn tip(&self, q: Vec<f64>) -> Res<[[f64; 4]; 4]> {
        self.joints(&q)?;
        Ok(self.with(|o, _| mpao::math::matrix_row_major(&(o.base * o.robots[o.height].robot.kin.fk_tip(&q)))))
    }

    /// The grasp pose on the handle's path at opening fraction `s` (0 closed, 1 open): where
    /// the tip must be (4 × 4, rows).
    fn path(&self, s: f64) -> Res<[[f64; 4]; 4]> {
        if !(0.0..=1.0).contains(&s) {
            return Err(err(mpao::Error::flag(format!("s = {s}: expected an opening fraction in [0, 1]"))));
        }
        Ok(self.with(|_, c| mpao::math::matrix_row_major(&c.art.path(s))))
    }

    /// The tip's tracking of the path at `q`: (s of the nearest path point, translation m,
    /// rotation rad), as the method measures a state's deviation.
    fn tracking(&self, q: Vec<f64>) -> Res<(f64, f64, f64)> {
        self.joints(&q)?;
        Ok(self.with(|o, c| {
            let tip = o.base * o.robots[o.height].robot.kin.fk_tip(&q);
            let d = c.art.tracking(&tip, c.opts.path_translation, c.opts.path_rotation);
            (d.s, d.translation, d.rotation)
        }))
    }

    /// The constraint "the tip holds the handle at opening s" at x = (q, s), as a planner on the
    /// constraint's manifold needs it: F(x) (6: the tip's position minus the path point's, in
    /// the world; the rotation vector from the path's orientation to the tip's, in the path's
    /// frame) and its Jacobian (6 × (dof + 1); the joints' columns from the robot's geometric
    /// Jacobian, the last from the path's derivative in s).
    fn constraint(&self, x: Vec<f64>) -> Res<(Vec<f64>, Vec<Vec<f64>>)> {
        let n = self.with(|o, _| o.robots[o.height].robot.kin.dof());
        if x.len() != n + 1 || x.iter().any(|v| !v.is_finite()) {
            return Err(err(mpao::Error::mismatch(format!(
                "x: expected {} finite values (joints, s), got {}",
                n + 1,
                x.len()
            ))));
        }
        Ok(self.with(|o, c| {
            let kin = &o.robots[o.height].robot.kin;
            let (f, j) = mpao::planners::holding_constraint(kin, &o.base, &c.art, &x[..n], x[n]);
            (f.iter().copied().collect(), (0..6).map(|r| j.row(r).iter().copied().collect()).collect())
        }))
    }

    /// Whether `q` is within the joint limits and touches nothing: itself, the scene, and the
    /// part at opening `s` (default: the opening of the path point nearest the tip).
    #[pyo3(signature = (q, s = None))]
    fn free(&self, q: Vec<f64>, s: Option<f64>) -> Res<bool> {
        self.joints(&q)?;
        Ok(self.with(|o, c| c.state_free(o.height, &o.base, &q, s)))
    }
}

//! The robot core: description (model), kinematics, IK and the collision model. Pure
//! computation on plain data; loading lives in `io::urdf`.

pub mod collision;
pub mod ik;
pub mod kinematics;
pub mod model;

pub use kinematics::{ChainJoint, Kinematics};
pub use model::RobotModel;

use crate::error::{Error, Result};
use collision::CollisionModel;

/// A robot ready for computation: its description, the chain used for IK, its collision model
/// and the configuration cold IK starts from.
#[derive(Debug, Clone)]
pub struct Robot {
    pub model: RobotModel,
    pub kin: Kinematics,
    pub collision: CollisionModel,
    /// Start of cold IK solves (the Panda's "ready" pose, or mid-range for other robots).
    pub home: Vec<f64>,
}

impl Robot {
    /// `base` and `tip` default to the model's root and its tool frame (see
    /// `RobotModel::default_tip`); movable joints off the chain are held at `held` values.
    pub fn new(
        model: RobotModel,
        base: Option<&str>,
        tip: Option<&str>,
        home: Option<Vec<f64>>,
        held: &dyn Fn(&str) -> Option<f64>,
    ) -> Result<Self> {
        let base = base.map(str::to_string).unwrap_or_else(|| model.links[model.root].name.clone());
        let tip = tip.map(str::to_string).unwrap_or_else(|| model.links[model.default_tip()].name.clone());
        let kin = Kinematics::new(&model, &base, &tip, held)?;
        if kin.dof() == 0 {
            return Err(Error::usage(format!("the chain from '{base}' to '{tip}' has no movable joints")));
        }
        let home = match home {
            Some(h) if h.len() == kin.dof() => {
                let mut h = h;
                kin.clamp(&mut h);
                h
            }
            _ => kin
                .joints()
                .iter()
                .map(|j| if j.lower.is_finite() && j.upper.is_finite() { 0.5 * (j.lower + j.upper) } else { 0.0 })
                .collect(),
        };
        let collision = CollisionModel::new(&model, &kin);
        Ok(Robot { model, kin, collision, home })
    }
}

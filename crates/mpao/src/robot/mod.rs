//! The robot core: description (model), kinematics, IK and the collision model. Pure
//! computation on plain data; loading lives in `io::urdf`.

pub mod collision;
pub mod ik;
pub mod kinematics;
pub mod model;
pub mod panda;
pub mod reach;

pub use kinematics::{ChainJoint, Kinematics};
pub use model::RobotModel;

use crate::error::{Error, Result};
use collision::CollisionModel;

/// How a robot stands on the floor, for the base-placement check of plans: rays go up from
/// the floor at the centre and rim of its footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Radius of the column (m).
    pub radius: f64,
    /// Height of the arm's mount above the floor (m).
    pub mount_height: f64,
    /// How far above the mount (m) the arm stands in every configuration (the Panda: the top
    /// of link1, 0.45 m): nothing may hang over the column lower than that.
    pub clear_above_mount: f64,
}

/// A robot ready for computation: its description, the chain used for IK, its collision model
/// and the configuration cold IK starts from.
#[derive(Debug, Clone)]
pub struct Robot {
    pub model: RobotModel,
    pub kin: Kinematics,
    pub collision: CollisionModel,
    /// Start of cold IK solves (the Panda's "ready" pose, or mid-range for other robots).
    pub home: Vec<f64>,
    /// Where it stands (None: no column to place, e.g. a URDF whose base is the floor).
    pub footprint: Option<Footprint>,
    /// Per kinematic frame (`Kinematics::frame_names`): fixed to the base (never moves with q).
    pub fixed: Vec<bool>,
    /// Per kinematic frame: part of the gripper, i.e. moved by a joint off the chain (fingers,
    /// held open), or below one. Grippers may touch what they grasp.
    pub gripper: Vec<bool>,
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
            return Err(Error::mismatch(format!("the chain from '{base}' to '{tip}' has no movable joints")));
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
        let fixed = kin.moving_frames().into_iter().map(|m| !m).collect();
        let gripper = kin.held_frames();
        Ok(Robot { model, kin, collision, home, footprint: None, fixed, gripper })
    }
}

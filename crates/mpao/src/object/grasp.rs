//! The grasps `--grasps K` offers per handle (docs/grasps.md): the paper's one grasp (the TCP at
//! the handle point, [`super::articulation::grasp_pose`]) and K − 1 more, each a fixed offset of
//! the gripper in its own frame at that grasp (x along the bar, y across it, z into the face).
//!
//! The set is one table in order, so grasp g is the same grasp whatever K: K = 1 is the paper,
//! and labels with K grasps contain those with fewer. Row by row, and why:
//!
//! 0. `paper`: the TCP at the handle point.
//! 1. `fingertips`: the TCP [`FINGERTIP_DEPTH`] back out of the face. The Panda's finger pads
//!    reach 9.5 mm past the TCP, so a bar standing about a centimetre off its front is touched
//!    by the fingertips in the paper's grasp; held this far out, between the pads' outer ends.
//! 2. `flipped`: the paper's grasp with the hand turned half a turn about its approach axis (the
//!    fingers are symmetric, so it holds the handle the same way, with the wrist on its other
//!    joint-7 branch).
//! 3. `fingertips_flipped`: both.
//! 4. / 5. `along_minus` / `along_plus`: the fingertip grasp moved a quarter of the handle's
//!    straight length along it (to the left or down, then to the right or up); the fingers
//!    (22 mm wide) must stay on it, so the handle must be at least [`MIN_ALONG_LENGTH`] long.
//!    A knob, round, has no length to move along: there these are the fingertip grasp turned a
//!    quarter turn either way (the fingers closing vertically).
//!
//! A fuller wrap (the TCP deeper than the paper's) is not offered: it brings the fingers nearer
//! the face and the hand further from the robot, so it can only add collisions and reach.

use super::{ArticulatedObject, ArticulationType, HandleKind};
use crate::error::{Error, Result};
use crate::math::Pose;
use nalgebra::{Translation3, UnitQuaternion, Vector3};

/// The most grasps per handle: the rows of the table.
pub const MAX_GRASPS: usize = 6;

/// How far the fingertip grasps hold the TCP back out of the face (m).
pub const FINGERTIP_DEPTH: f64 = 0.007;

/// The finger pads' width along the bar (franka_description's finger boxes, 22 mm).
pub const FINGER_WIDTH: f64 = 0.022;

/// The shortest straight handle the grasps along it fit on: a quarter of it from the centre and
/// half a finger further still on it.
pub const MIN_ALONG_LENGTH: f64 = 2.0 * FINGER_WIDTH;

/// A lid's rounded front counts as straight where it stays within this of the tip's tangent (m).
pub const LID_RIM_TOLERANCE: f64 = 0.002;

/// The names of the grasps, in table order (what labels and recordings call them).
pub const GRASP_NAMES: [&str; MAX_GRASPS] =
    ["paper", "fingertips", "flipped", "fingertips_flipped", "along_minus", "along_plus"];

/// One grasp of a handle: the gripper's offset in its own frame at the paper's grasp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    /// Row of the table.
    pub index: usize,
    /// Along the bar (the gripper's x), m.
    pub along: f64,
    /// Back out of the face (against the approach axis z), m.
    pub back: f64,
    /// Turn about the approach axis, rad.
    pub turn: f64,
}

impl Grasp {
    /// The paper's grasp.
    pub const PAPER: Grasp = Grasp { index: 0, along: 0.0, back: 0.0, turn: 0.0 };

    pub fn name(&self) -> &'static str {
        GRASP_NAMES[self.index]
    }

    /// The offset as a pose in the gripper's frame: moved, then turned.
    pub fn offset(&self) -> Pose {
        Pose::from_parts(
            Translation3::new(self.along, 0.0, -self.back),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.turn),
        )
    }
}

/// A `--grasps` count: 1 ..= [`MAX_GRASPS`].
pub fn check_count(k: usize) -> Result<usize> {
    if (1..=MAX_GRASPS).contains(&k) {
        Ok(k)
    } else {
        Err(Error::flag(format!("--grasps {k}: 1 (the paper's grasp) to {MAX_GRASPS} grasps per handle")))
    }
}

/// The straight length of what the fingers hold, along the gripper's x (m): a bar's length, a
/// pinched edge's extent, the part of a lid's rounded front near its tip; None for a knob.
pub fn straight_length(obj: &ArticulatedObject, x: &Vector3<f64>) -> Option<f64> {
    if obj.articulation == ArticulationType::UpHinge {
        // The front is a half ellipse, semi-axes w/2 across and h/2 deep (articulation::part_shape):
        // within x of the tip it recedes by (h/2)(1 − √(1 − (2x/w)²)).
        let (w, h) = (obj.width(), obj.height());
        let c = (1.0 - 2.0 * LID_RIM_TOLERANCE / h.max(1e-9)).clamp(0.0, 1.0);
        return Some(w * (1.0 - c * c).sqrt());
    }
    if obj.handle.synthesized {
        let along: Vec<f64> = obj.face.iter().map(|p| p.coords.dot(x)).collect();
        let (lo, hi) = along.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        return Some(hi - lo);
    }
    match obj.handle.kind {
        HandleKind::Bar => Some(obj.handle.length),
        HandleKind::Knob => None,
    }
}

/// Grasp `g` of `obj`'s handle, whose paper grasp has its x axis along `x` (world).
pub fn grasp(obj: &ArticulatedObject, x: &Vector3<f64>, g: usize) -> Result<Grasp> {
    let quarter = std::f64::consts::FRAC_PI_2;
    let half = std::f64::consts::PI;
    let along = |sign: f64| -> Result<Grasp> {
        match straight_length(obj, x) {
            None => Ok(Grasp { index: g, along: 0.0, back: FINGERTIP_DEPTH, turn: sign * quarter }),
            Some(l) if l >= MIN_ALONG_LENGTH => {
                Ok(Grasp { index: g, along: sign * l / 4.0, back: FINGERTIP_DEPTH, turn: 0.0 })
            }
            Some(l) => Err(Error::geometry(
                format!("grasp {g} ({}) of {}", GRASP_NAMES[g], obj.id),
                format!(
                    "its handle is {:.1} cm long; grasps along it need {:.1} cm (use --grasps 4 or fewer)",
                    l * 100.0,
                    MIN_ALONG_LENGTH * 100.0
                ),
            )),
        }
    };
    match g {
        0 => Ok(Grasp::PAPER),
        1 => Ok(Grasp { index: 1, back: FINGERTIP_DEPTH, ..Grasp::PAPER }),
        2 => Ok(Grasp { index: 2, turn: half, ..Grasp::PAPER }),
        3 => Ok(Grasp { index: 3, back: FINGERTIP_DEPTH, turn: half, ..Grasp::PAPER }),
        4 => along(-1.0),
        5 => along(1.0),
        _ => Err(Error::flag(format!("grasp {g}: there are {MAX_GRASPS} grasps per handle (0..{})", MAX_GRASPS - 1))),
    }
}

//! A robot description as plain data: links, joints and the tree they form. Built from URDF by
//! `io::urdf`, validated there; kinematics (`Kinematics`) is derived from it.

use crate::geometry::PlacedShape;
use crate::math::Pose;
use nalgebra::{Unit, Vector3};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    /// Revolute without limits.
    Continuous,
    Prismatic,
    Fixed,
}

impl JointKind {
    pub fn is_movable(self) -> bool {
        !matches!(self, JointKind::Fixed)
    }

    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
}

/// `q_this = multiplier * q_joint + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    pub parent: usize,
    pub child: usize,
    /// Pose of the child link frame in the parent link frame at q = 0.
    pub origin: Pose,
    pub axis: Unit<Vector3<f64>>,
    /// (lower, upper); infinite for continuous joints.
    pub limits: (f64, f64),
    pub mimic: Option<Mimic>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    pub visuals: Vec<PlacedShape>,
    pub collisions: Vec<PlacedShape>,
}

/// A validated tree: every link but the root has exactly one parent joint.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    pub name: String,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    pub root: usize,
    /// Link pairs never checked against each other for self-collision (by name, unordered),
    /// beyond the adjacent pairs that are always excluded.
    pub disabled_collisions: Vec<(String, String, String)>,
}

/// Name of the link `RobotModel::mounted` adds under a robot's root.
pub const MOUNT_LINK: &str = "mpao_mount";

impl RobotModel {
    /// The robot with its root `height` m above a new root link on the floor (`MOUNT_LINK`,
    /// without geometry: the pedestal of a URDF that does not model its own).
    pub fn mounted(mut self, height: f64) -> Self {
        let child = self.root;
        self.links.push(Link { name: MOUNT_LINK.into(), visuals: Vec::new(), collisions: Vec::new() });
        self.root = self.links.len() - 1;
        self.joints.push(Joint {
            name: format!("{MOUNT_LINK}_joint"),
            kind: JointKind::Fixed,
            parent: self.root,
            child,
            origin: Pose::translation(0.0, 0.0, height),
            axis: Vector3::z_axis(),
            limits: (0.0, 0.0),
            mimic: None,
        });
        self
    }

    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The joint whose child is `link`, if any (a scan: for many links use `parent_joints`).
    pub fn parent_joint(&self, link: usize) -> Option<usize> {
        self.joints.iter().position(|j| j.child == link)
    }

    /// Each link's parent joint, by link index.
    pub fn parent_joints(&self) -> Vec<Option<usize>> {
        let mut up = vec![None; self.links.len()];
        for (i, j) in self.joints.iter().enumerate() {
            up[j.child] = Some(i);
        }
        up
    }

    /// Each link's child joints, by link index, in file order.
    pub fn child_joints(&self) -> Vec<Vec<usize>> {
        let mut down = vec![Vec::new(); self.links.len()];
        for (i, j) in self.joints.iter().enumerate() {
            down[j.parent].push(i);
        }
        down
    }

    /// Default tip: the deepest link, preferring a name that says it is a tool frame.
    pub fn default_tip(&self) -> usize {
        for hint in ["tcp", "tool0", "ee_link", "end_effector"] {
            if let Some(i) = self.links.iter().position(|l| l.name.ends_with(hint)) {
                return i;
            }
        }
        // Depths from the root down, each link once (a validated model is a tree).
        let down = self.child_joints();
        let mut depth = vec![0usize; self.links.len()];
        let mut stack = vec![self.root];
        while let Some(l) = stack.pop() {
            for &j in &down[l] {
                let c = self.joints[j].child;
                depth[c] = depth[l] + 1;
                stack.push(c);
            }
        }
        (0..self.links.len()).max_by_key(|&l| (depth[l], std::cmp::Reverse(l))).unwrap_or(self.root)
    }
}

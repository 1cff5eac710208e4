//! The robot's collision model: shapes per kinematic frame and the link pairs that are checked
//! against each other for self-collision.
//!
//! Excluded from self-collision: (1) adjacent links — a frame and its nearest ancestor that has
//! collision geometry (frames without geometry, such as a flange or TCP, are skipped over), since
//! their shapes overlap at the joint by construction; (2) pairs the description disables (SRDF
//! `disable_collisions`), e.g. links that can never touch.

use super::kinematics::Kinematics;
use super::model::RobotModel;
use crate::geometry::PlacedShape;

#[derive(Debug, Clone, PartialEq)]
pub struct ExcludedPair {
    pub a: usize,
    pub b: usize,
    pub reason: String,
}

#[derive(Debug, Clone)]
pub struct CollisionModel {
    /// Shapes of each kinematic frame (index = `Kinematics` frame index).
    pub frames: Vec<Vec<PlacedShape>>,
    /// Frame pairs (a < b) checked for self-collision.
    pub self_pairs: Vec<(usize, usize)>,
    pub excluded: Vec<ExcludedPair>,
    /// Exact shapes per frame that `frames` enclose, when the model has them (the Panda's convex
    /// meshes inside its capsules): a contact of the enclosing shapes counts only if these
    /// touch too, so the fast shapes are the broad phase and the exact ones decide.
    pub exact: Option<Vec<Vec<PlacedShape>>>,
}

impl CollisionModel {
    pub fn new(model: &RobotModel, kin: &Kinematics) -> Self {
        let n = kin.frame_names().count();
        let frames: Vec<Vec<PlacedShape>> = (0..n).map(|i| model.links[kin.frame_link(i)].collisions.clone()).collect();
        let has = |i: usize| !frames[i].is_empty();
        let geometric_parent = |mut i: usize| {
            while let Some(p) = kin.frame_parent(i) {
                if has(p) {
                    return Some(p);
                }
                i = p;
            }
            None
        };
        let name = |i: usize| model.links[kin.frame_link(i)].name.as_str();
        let mut self_pairs = Vec::new();
        let mut excluded = Vec::new();
        for a in (0..n).filter(|&i| has(i)) {
            for b in (a + 1..n).filter(|&i| has(i)) {
                let reason = if geometric_parent(b) == Some(a) || geometric_parent(a) == Some(b) {
                    Some("adjacent".to_string())
                } else {
                    model
                        .disabled_collisions
                        .iter()
                        .find(|(x, y, _)| (x == name(a) && y == name(b)) || (x == name(b) && y == name(a)))
                        .map(|(_, _, r)| if r.is_empty() { "disabled".to_string() } else { r.clone() })
                };
                match reason {
                    Some(reason) => excluded.push(ExcludedPair { a, b, reason }),
                    None => self_pairs.push((a, b)),
                }
            }
        }
        CollisionModel { frames, self_pairs, excluded, exact: None }
    }

    pub fn num_shapes(&self) -> usize {
        self.frames.iter().map(Vec::len).sum()
    }
}

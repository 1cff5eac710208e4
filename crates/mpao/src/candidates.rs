//! The candidate set Θ: base positions on a grid in front of the object's face at four column
//! heights, times a set of arm configurations (the IK initialisations θ₀).
//!
//! Grid: `rows` × `cols` points, `spacing` apart. Rows run away from the face along the
//! horizontal approach direction h (the face normal made horizontal; for a toilet lid, the
//! direction from its hinge to its front edge): row r lies `offset + r · spacing` in front of
//! the face plane (default 0.3 + 0.1 r m; toilet lids 0.2 + 0.1 r m, see [`LID_OFFSET`]).
//! Columns run sideways, centred on the handle: column c lies `(c − (cols − 1)/2) · spacing`
//! to the right of it (seen from the robot). Bases stand on the
//! floor (z = 0) and face the object (base x axis along −h).
//!
//! Index ↔ (height, arm, row, col): `index = ((height · arms + arm) · rows + row) · cols + col`;
//! heat-map channel = `height · arms + arm`.

use crate::math::Pose;
use crate::object::{ArticulatedObject, ArticulationType};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GridSpec {
    pub rows: usize,
    pub cols: usize,
    pub spacing: f64,
    /// Distance of the first row from the face plane (m).
    pub offset: f64,
    /// The first row's distance for toilet lids (up-hinges); None: `offset`, as in mpao 0.x
    /// (`--decoder paper`), whose label files have no such field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lid_offset: Option<f64>,
    /// Column heights (m).
    pub heights: Vec<f64>,
    /// Extra yaw added to "facing the object" (rad).
    pub yaw_offset: f64,
}

/// Equal when they place the same bases: a lid offset of None is `offset` (files of mpao 0.x
/// match `--lid-grid-offset` equal to their `--grid-offset`).
///
/// ```
/// use mpao::candidates::GridSpec;
/// let old = GridSpec { lid_offset: None, ..GridSpec::default() };
/// assert_eq!(old, GridSpec { lid_offset: Some(0.3), ..GridSpec::default() });
/// assert_ne!(old, GridSpec::default()); // lids 0.2 m from the front
/// assert_ne!(old, GridSpec { offset: 0.2, ..old.clone() });
/// ```
impl PartialEq for GridSpec {
    fn eq(&self, o: &Self) -> bool {
        (self.rows, self.cols, self.spacing, self.offset, &self.heights, self.yaw_offset)
            == (o.rows, o.cols, o.spacing, o.offset, &o.heights, o.yaw_offset)
            && self.lid_offset.unwrap_or(self.offset) == o.lid_offset.unwrap_or(o.offset)
    }
}

/// Distance of a toilet lid's first row from its front edge (m), by default. A lid's tip moves
/// away from the robot by the lid's length (0.42–0.48 m) as it opens, and from 0.3 m no base of
/// the grid reaches the opened tip (docs/labels.md); a door's or drawer's handle
/// comes towards the robot instead. At 0.2 m the column (radius 0.1 m; its footprint is checked
/// against the scene) still stands clear of the toilet.
pub const LID_OFFSET: f64 = 0.2;

impl Default for GridSpec {
    /// The paper's grid: 1.0 m × 1.5 m at 0.1 m (11 × 16), heights 0.25, 0.5, 1.0, 1.5 m; its
    /// first row 0.3 m in front of the face, [`LID_OFFSET`] for toilet lids.
    fn default() -> Self {
        GridSpec {
            rows: 11,
            cols: 16,
            spacing: 0.1,
            offset: 0.3,
            lid_offset: Some(LID_OFFSET),
            heights: vec![0.25, 0.5, 1.0, 1.5],
            yaw_offset: 0.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CandidateIndex {
    pub index: usize,
    pub height: usize,
    pub arm: usize,
    pub row: usize,
    pub col: usize,
    /// The handle's grasp (`--grasps`, `object::grasp`; 0, the paper's, is not written).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub grasp: usize,
}

fn is_zero(g: &usize) -> bool {
    *g == 0
}

impl GridSpec {
    pub fn count(&self, arms: usize) -> usize {
        self.heights.len() * arms * self.rows * self.cols
    }

    /// The index of (height, arm, row, col) for `arms` arm configurations; `unpack` inverts it.
    ///
    /// ```
    /// use mpao::candidates::GridSpec;
    /// let g = GridSpec::default(); // the paper's: 4 heights, 11 × 16 bases
    /// assert_eq!(g.count(10), 7040);
    /// let i = g.index(10, 2, 3, 4, 5);
    /// assert_eq!(i, ((2 * 10 + 3) * 11 + 4) * 16 + 5);
    /// let c = g.unpack(10, i);
    /// assert_eq!((c.height, c.arm, c.row, c.col), (2, 3, 4, 5));
    /// ```
    pub fn index(&self, arms: usize, height: usize, arm: usize, row: usize, col: usize) -> usize {
        ((height * arms + arm) * self.rows + row) * self.cols + col
    }

    pub fn unpack(&self, arms: usize, index: usize) -> CandidateIndex {
        let col = index % self.cols;
        let row = (index / self.cols) % self.rows;
        let ha = index / (self.cols * self.rows);
        let heights = self.heights.len().max(1);
        CandidateIndex { index, height: (ha / arms) % heights, arm: ha % arms, row, col, grasp: ha / arms / heights }
    }

    /// The index of candidate `i` of Θ held with grasp `g`: with K grasps the candidates are
    /// Θ once per grasp, grasp-major (`g · count + i`), so grasp 0's are Θ's own indices.
    ///
    /// ```
    /// use mpao::candidates::GridSpec;
    /// let g = GridSpec::default();
    /// let i = g.with_grasp(10, 2, 1234);
    /// assert_eq!(i, 2 * 7040 + 1234);
    /// let c = g.unpack(10, i);
    /// assert_eq!((c.grasp, c.index), (2, i));
    /// assert_eq!(g.unpack(10, 1234), mpao::candidates::CandidateIndex { index: 1234, grasp: 0, ..c });
    /// ```
    pub fn with_grasp(&self, arms: usize, g: usize, i: usize) -> usize {
        g * self.count(arms) + i
    }

    /// Horizontal approach direction h (unit) and the lateral direction (to the robot's right
    /// when facing the object) for an object.
    pub fn directions(obj: &ArticulatedObject) -> (Vector3<f64>, Vector3<f64>) {
        let n = obj.normal().into_inner();
        let mut h = Vector3::new(n.x, n.y, 0.0);
        if obj.articulation == ArticulationType::UpHinge || h.norm() < 0.3 {
            let v = -obj.v();
            h = Vector3::new(v.x, v.y, 0.0);
        }
        let h = h.normalize();
        let right = (-h).cross(&Vector3::z());
        (h, right)
    }

    /// Distance of the first row from the face plane for this object (m).
    pub fn first_row(&self, obj: &ArticulatedObject) -> f64 {
        match (obj.articulation, self.lid_offset) {
            (ArticulationType::UpHinge, Some(d)) => d,
            _ => self.offset,
        }
    }

    /// The base pose (floor, facing the object) of grid point (row, col).
    pub fn base_pose(&self, obj: &ArticulatedObject, row: usize, col: usize) -> Pose {
        self.base_pose_at(obj, row as f64, col as f64, 0.0)
    }

    /// The base pose at fractional grid coordinates, turned `yaw` (rad, counter-clockwise seen
    /// from above) from facing the object: what `ik-init` solves for between grid points.
    pub fn base_pose_at(&self, obj: &ArticulatedObject, row: f64, col: f64, yaw: f64) -> Pose {
        let (h, right) = Self::directions(obj);
        let p = obj.handle.point;
        // Distance along h is measured from the face plane through the handle's foot.
        let face_point = obj.face[0];
        let along = (p - face_point).dot(&h);
        let d = self.first_row(obj) + row * self.spacing - along;
        let lateral = (col - (self.cols as f64 - 1.0) / 2.0) * self.spacing;
        let pos = Vector3::new(p.x, p.y, 0.0) + h * d + right * lateral;
        let yaw = (-h.y).atan2(-h.x) + self.yaw_offset + yaw;
        Pose::from_parts(Translation3::from(pos), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw))
    }
}

/// The arm configurations (θ₀ candidates), in chain order of the Panda.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ArmConfigs {
    pub format: String,
    pub version: u32,
    /// How they were made (command, seed, dataset).
    pub provenance: String,
    pub configs: Vec<Vec<f64>>,
}

pub const ARM_CONFIGS_FORMAT: &str = "mpao.arm_configs";
pub const ARM_CONFIGS_VERSION: u32 = 1;

impl ArmConfigs {
    /// The shipped set (assets/arm_configs.json).
    pub fn embedded() -> Self {
        serde_json::from_str(include_str!("../../../assets/arm_configs.json"))
            .expect("assets/arm_configs.json is valid")
    }
}

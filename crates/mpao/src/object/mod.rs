//! Articulated objects: what an annotation says (`ArticulatedObject`, plain validated data) and
//! how the part moves (`articulation`: part pose, handle path, waypoints, path distance).
//!
//! Face convention: corners `c0..c3` are bottom-left, bottom-right, top-right, top-left as seen
//! by someone standing in front of the part; `u = c1 - c0` (to the right), `v = c3 - c0` (up),
//! outward normal `n = u × v` (towards the viewer, where the robot stands). For a toilet lid
//! the face is the lid's top: `c0, c1` the front edge, `n` up.

pub mod articulation;
pub mod grasp;

use crate::geometry::TriMesh;
use nalgebra::{Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Category {
    Drawer,
    CabinetDoor,
    WallCabinet,
    Fridge,
    Freezer,
    Oven,
    Dishwasher,
    Microwave,
    VanityDoor,
    ToiletLid,
    /// A part whose kind is not known (an imported environment's part with an unspoken name).
    Other,
}

impl Category {
    pub const ALL: [Category; 11] = [
        Category::Drawer,
        Category::CabinetDoor,
        Category::WallCabinet,
        Category::Fridge,
        Category::Freezer,
        Category::Oven,
        Category::Dishwasher,
        Category::Microwave,
        Category::VanityDoor,
        Category::ToiletLid,
        Category::Other,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Category::Drawer => "drawer",
            Category::CabinetDoor => "cabinet_door",
            Category::WallCabinet => "wall_cabinet",
            Category::Fridge => "fridge",
            Category::Freezer => "freezer",
            Category::Oven => "oven",
            Category::Dishwasher => "dishwasher",
            Category::Microwave => "microwave",
            Category::VanityDoor => "vanity_door",
            Category::ToiletLid => "toilet_lid",
            Category::Other => "other",
        }
    }

    /// Plausible face size (width and height, m) for the size check.
    pub fn size_range(self) -> (f64, f64) {
        match self {
            Category::Drawer => (0.08, 1.2),
            Category::CabinetDoor | Category::WallCabinet | Category::VanityDoor => (0.15, 1.2),
            Category::Fridge | Category::Freezer => (0.3, 2.0),
            Category::Oven | Category::Dishwasher | Category::Microwave => (0.2, 1.0),
            Category::ToiletLid => (0.25, 0.6),
            Category::Other => (0.05, 2.5),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ArticulationType {
    /// Pulls out along the face normal (drawers).
    Prismatic,
    /// Rotates about the face's left edge (c0–c3), vertical.
    VerticalHingeLeft,
    /// Rotates about the face's right edge (c1–c2), vertical.
    VerticalHingeRight,
    /// Rotates about the face's bottom edge (c0–c1), horizontal: ovens, dishwashers.
    DownHinge,
    /// Rotates upwards about an annotated horizontal axis: toilet lids.
    UpHinge,
}

impl ArticulationType {
    pub const ALL: [ArticulationType; 5] = [
        ArticulationType::Prismatic,
        ArticulationType::VerticalHingeLeft,
        ArticulationType::VerticalHingeRight,
        ArticulationType::DownHinge,
        ArticulationType::UpHinge,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ArticulationType::Prismatic => "prismatic",
            ArticulationType::VerticalHingeLeft => "vertical_hinge_left",
            ArticulationType::VerticalHingeRight => "vertical_hinge_right",
            ArticulationType::DownHinge => "down_hinge",
            ArticulationType::UpHinge => "up_hinge",
        }
    }

    /// The paper's four types (left and right vertical hinges are one type there).
    pub fn family(self) -> Family {
        match self {
            ArticulationType::Prismatic => Family::Prismatic,
            ArticulationType::VerticalHingeLeft | ArticulationType::VerticalHingeRight => Family::VerticalHinge,
            ArticulationType::DownHinge => Family::DownHinge,
            ArticulationType::UpHinge => Family::UpHinge,
        }
    }

    /// Thickness of a door or lid, depth of a drawer (m), where an annotation gives none.
    pub fn default_thickness(self) -> f64 {
        match self {
            ArticulationType::Prismatic => 0.4,
            _ => 0.02,
        }
    }

    pub fn is_hinge(self) -> bool {
        self != ArticulationType::Prismatic
    }

    /// Default opening: travel (m) for prismatic parts, angle (rad) for hinges.
    pub fn default_range(self) -> f64 {
        match self {
            ArticulationType::Prismatic => 0.3,
            ArticulationType::VerticalHingeLeft | ArticulationType::VerticalHingeRight => std::f64::consts::FRAC_PI_2,
            ArticulationType::DownHinge => std::f64::consts::FRAC_PI_2,
            ArticulationType::UpHinge => 1.6,
        }
    }
}

impl std::fmt::Display for ArticulationType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

impl std::fmt::Display for Category {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// The paper's four articulation types, the rows of its Table 2: left and right vertical hinges
/// are one type there.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Family {
    Prismatic,
    VerticalHinge,
    DownHinge,
    UpHinge,
}

impl Family {
    /// In the paper's order.
    pub const ALL: [Family; 4] = [Family::Prismatic, Family::VerticalHinge, Family::DownHinge, Family::UpHinge];

    pub fn name(self) -> &'static str {
        match self {
            Family::Prismatic => "prismatic",
            Family::VerticalHinge => "vertical_hinge",
            Family::DownHinge => "down_hinge",
            Family::UpHinge => "up_hinge",
        }
    }

    pub fn from_name(name: &str) -> Option<Family> {
        Family::ALL.into_iter().find(|f| f.name() == name)
    }
}

impl std::fmt::Display for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// A row of a per-type table: one family, or every object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Group {
    Family(Family),
    All,
}

impl Group {
    /// The families in the paper's order, then all.
    pub const ALL: [Group; 5] = [
        Group::Family(Family::Prismatic),
        Group::Family(Family::VerticalHinge),
        Group::Family(Family::DownHinge),
        Group::Family(Family::UpHinge),
        Group::All,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Group::Family(f) => f.name(),
            Group::All => "all",
        }
    }

    /// Whether an object of `family` belongs to this row.
    pub fn contains(self, family: Family) -> bool {
        match self {
            Group::Family(f) => f == family,
            Group::All => true,
        }
    }

    /// The rows an object of `family` is counted in: its family's and all.
    pub fn of(family: Family) -> [Group; 2] {
        [Group::Family(family), Group::All]
    }
}

impl std::fmt::Display for Group {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

// Tables and files write a row by its name ("prismatic", …, "all").
impl Serialize for Group {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

#[cfg(feature = "schema")]
impl schemars::JsonSchema for Group {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Group".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let names: Vec<&str> = Group::ALL.iter().map(|g| g.name()).collect();
        schemars::json_schema!({"type": "string", "enum": names, "description": "An articulation family, or all of them."})
    }
}

impl<'de> Deserialize<'de> for Group {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Group::ALL.into_iter().find(|g| g.name() == s).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown type '{s}' (prismatic, vertical_hinge, down_hinge, up_hinge, all)"
            ))
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum HandleKind {
    /// A bar grasped across; `direction` is its long axis.
    Bar,
    /// A knob (or a lid's edge): grasped with the fingers closing horizontally.
    Knob,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Handle {
    pub point: Point3<f64>,
    pub kind: HandleKind,
    /// Long axis of a bar (unit); None for knobs.
    pub direction: Option<Unit<Vector3<f64>>>,
    /// Bar length (m), for drawing and checks.
    pub length: f64,
    /// No handle was found on the part: `point` was made by a rule (the free edge's middle,
    /// see `environment::synthesized_handle`), and the gripper pinches the part's edge there.
    pub synthesized: bool,
}

/// A hinge axis: a point on it and its direction (unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    pub origin: Point3<f64>,
    pub direction: Unit<Vector3<f64>>,
}

/// A part's own geometry, closed, in world coordinates (a real environment's moving links):
/// its body, which the arm must clear and which the articulation moves, and its handle, which
/// the fingers touch. Both are in the scene mesh too (closed), as a camera sees them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PartGeometry {
    pub body: TriMesh,
    pub handle: TriMesh,
}

/// One articulated part of a scene, validated (see `io::object`).
#[derive(Debug, Clone, PartialEq)]
pub struct ArticulatedObject {
    pub id: String,
    pub scene: String,
    pub category: Category,
    pub articulation: ArticulationType,
    pub face: [Point3<f64>; 4],
    pub handle: Handle,
    /// For hinges: the rotation axis (derived from the face edge unless given explicitly).
    pub axis: Option<Axis>,
    /// Travel (m) or angle (rad) at full opening.
    pub range: f64,
    /// Thickness of a door or lid, depth of a drawer (m): the part extends this far behind the face.
    pub thickness: f64,
    /// The part's own geometry, when known (imported environments); else its body is the slab
    /// (or a lid's plate) behind the face.
    pub part: Option<std::sync::Arc<PartGeometry>>,
}

impl ArticulatedObject {
    /// The object moved, turned and scaled by `t` (a real object placed in a generated room):
    /// every point and its part's meshes mapped, lengths (a slide's range too) scaled.
    pub fn transformed(&self, t: &nalgebra::Similarity3<f64>) -> Self {
        let s = t.scaling();
        let rot = |v: &Unit<Vector3<f64>>| Unit::new_normalize(t.isometry.rotation * v.into_inner());
        let mesh = |m: &crate::geometry::TriMesh| m.clone().similar(t);
        ArticulatedObject {
            face: self.face.map(|p| t * p),
            handle: Handle {
                point: t * self.handle.point,
                direction: self.handle.direction.as_ref().map(rot),
                length: self.handle.length * s,
                ..self.handle.clone()
            },
            axis: self.axis.map(|a| Axis { origin: t * a.origin, direction: rot(&a.direction) }),
            range: if self.articulation.is_hinge() { self.range } else { self.range * s },
            thickness: self.thickness * s,
            part: self
                .part
                .as_ref()
                .map(|p| std::sync::Arc::new(PartGeometry { body: mesh(&p.body), handle: mesh(&p.handle) })),
            ..self.clone()
        }
    }

    pub fn u(&self) -> Vector3<f64> {
        self.face[1] - self.face[0]
    }

    pub fn v(&self) -> Vector3<f64> {
        self.face[3] - self.face[0]
    }

    /// Outward unit normal of the face (see the module doc).
    pub fn normal(&self) -> Unit<Vector3<f64>> {
        Unit::new_normalize(self.u().cross(&self.v()))
    }

    pub fn center(&self) -> Point3<f64> {
        Point3::from((self.face[0].coords + self.face[1].coords + self.face[2].coords + self.face[3].coords) / 4.0)
    }

    pub fn width(&self) -> f64 {
        0.5 * ((self.face[1] - self.face[0]).norm() + (self.face[2] - self.face[3]).norm())
    }

    pub fn height(&self) -> f64 {
        0.5 * ((self.face[3] - self.face[0]).norm() + (self.face[2] - self.face[1]).norm())
    }

    /// The axis implied by the face edge for rectangular hinged parts.
    pub fn edge_axis(&self) -> Option<Axis> {
        let up = Unit::new_normalize(self.v());
        let right = Unit::new_normalize(self.u());
        match self.articulation {
            ArticulationType::VerticalHingeLeft => Some(Axis { origin: self.face[0], direction: up }),
            ArticulationType::VerticalHingeRight => Some(Axis { origin: self.face[1], direction: up }),
            ArticulationType::DownHinge => Some(Axis { origin: self.face[0], direction: right }),
            ArticulationType::Prismatic | ArticulationType::UpHinge => None,
        }
    }
}

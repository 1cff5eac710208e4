//! Real articulated environments — a URDF tree of links and joints (lab kitchens, simulator
//! exports, PartNet-Mobility objects: drawers as prismatic joints, doors and flaps as revolute
//! joints, handles as child links or as named visual elements of the moving link) — turned into
//! mpao's scene and objects: the scene is every link's geometry at the joints' zero positions,
//! scaled and placed, and each movable joint of a door, drawer, lid or flap becomes an
//! `ArticulatedObject` with the part's own geometry (a part without any handle gets a
//! synthesized interaction point). What the dataset says a link is (`Semantics`) keeps knobs,
//! wheels and buttons out. Every joint that does not become an object is listed with its
//! reason. Pure computation on the loaded model (`io::urdf` and `io::partnet` read files).
//!
//! Conventions, from the joint: the part opens in the direction its limits allow from zero; the
//! face normal is the direction the handle starts to move in (for a hinged part, its own
//! plane's normal turned that way), so mpao's hinge sense and the URDF's agree; the face is the
//! front rectangle of the part's body (its links without the handles) on that side; the hinge
//! axis is the joint's own axis.

use crate::geometry::{PlacedShape, Shape, TriMesh};
use crate::math::Pose;
use crate::object::{ArticulatedObject, ArticulationType, Axis, Category, Handle, HandleKind, PartGeometry};
use crate::robot::model::{JointKind, RobotModel};
use nalgebra::{Point3, Unit, Vector3};
use std::collections::HashMap;
use std::sync::Arc;

mod part;
mod tree;
mod world;

use part::*;
pub use part::{SYNTHESIZED_INSET, guess_category, synthesized_handle};
pub use tree::link_poses;
use tree::*;
pub use world::{EnvironmentObject, WORLD_LINK, WorldEnvironment, world_model};

/// How big the environment is made: its URDF's units as metres times a factor, or scaled so
/// that its geometry stands this tall (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Size {
    Scale(f64),
    Height(f64),
}

/// What a dataset's own files say a link is (PartNet-Mobility's `semantics.txt` or
/// `mobility_v2.json`): the kind of its joint (`hinge`, `slider`, `static`, …) and its label
/// (`door`, `drawer`, `knob`, `wheel`, …).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct SemanticPart {
    pub joint: String,
    pub label: String,
}

/// Semantic labels per link name, and the file they came from (named in skip reasons).
#[derive(Debug, Clone, Default)]
pub struct Semantics {
    pub source: String,
    pub links: std::collections::BTreeMap<String, SemanticPart>,
}

/// Labels (and link or joint names) of parts a robot opens by pulling: a word `door`
/// (`door`, `rotation_door`, `door1`), `drawer`, `lid` or `flap`. Every other label (knob,
/// button, wheel, caster, rotation_tray, shelf, …) is not an object.
pub fn is_openable_label(label: &str) -> bool {
    label
        .to_ascii_lowercase()
        .split(|c: char| !c.is_ascii_alphabetic())
        .any(|w| matches!(w, "door" | "doors" | "drawer" | "drawers" | "lid" | "flap"))
}

/// What to import and where the environment stands.
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// Scene name (object ids start with it).
    pub scene: String,
    /// Links whose name matches are handles; so are visual elements whose name matches
    /// (PartNet-Mobility's `handle-15`: a handle that is part of the moving link).
    pub handle: regex::Regex,
    /// The link placed at `pose` (default: the root).
    pub base_link: Option<String>,
    /// Pose of the base link in the world (z up); with `on_floor`, of the geometry's bottom
    /// centre.
    pub pose: Pose,
    /// The environment's size (scaled about the base link's origin).
    pub size: Size,
    /// Stand the geometry on the floor: its bounding box's bottom centre at `pose`.
    pub on_floor: bool,
    /// What the dataset's files say each link is; parts they label as not openable are left out.
    pub semantics: Option<Semantics>,
    /// A door, drawer or lid without any handle geometry gets a synthesized interaction point
    /// (see `synthesized_handle`); otherwise it is left out (`no_handle`).
    pub synthesize_handles: bool,
    /// A word naming what the environment is (PartNet-Mobility's `model_cat`), used with the
    /// joint's and links' names to guess each object's category.
    pub category_hint: Option<String>,
}

impl ImportOptions {
    /// The defaults for a scene named `scene`: handles by name, the root at the origin, the
    /// file's own size, handles synthesized where a door or drawer has none.
    pub fn new(scene: &str, handle: regex::Regex) -> Self {
        ImportOptions {
            scene: scene.to_string(),
            handle,
            base_link: None,
            pose: Pose::identity(),
            size: Size::Scale(1.0),
            on_floor: false,
            semantics: None,
            synthesize_handles: true,
            category_hint: None,
        }
    }
}

/// Why a movable joint did not become an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SkipReason {
    /// No link moved by it matches the handle pattern (and none was synthesized).
    NoHandle,
    /// It mimics another joint (it moves with that one, and is part of its object if any).
    MimicSlave,
    /// Its part does not move rigidly with it alone: another movable joint lies between it and
    /// its handle, or a joint mimicking it moves the part too.
    DeeperChain,
    /// The part without its handle is too small to be a door, drawer or lid (a knob, a tap).
    KnobSized,
    /// A revolute joint whose axis is neither within 20° of vertical nor of horizontal.
    Axis,
    /// Its limits allow no motion from zero.
    NoMotion,
    /// The handle is not on the side the part opens towards.
    HandleBehind,
    /// The dataset's semantic files label the part as something that is not opened (a knob,
    /// wheel, button, tray…); the label is in the detail and in `Skipped::label`.
    NotOpenable,
}

impl SkipReason {
    pub const ALL: [SkipReason; 8] = [
        SkipReason::NoHandle,
        SkipReason::MimicSlave,
        SkipReason::DeeperChain,
        SkipReason::KnobSized,
        SkipReason::Axis,
        SkipReason::NoMotion,
        SkipReason::HandleBehind,
        SkipReason::NotOpenable,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SkipReason::NoHandle => "no_handle",
            SkipReason::MimicSlave => "mimic_slave",
            SkipReason::DeeperChain => "chain_deeper_than_one_movable_joint",
            SkipReason::KnobSized => "knob_sized_part",
            SkipReason::Axis => "axis_neither_vertical_nor_horizontal",
            SkipReason::NoMotion => "no_motion_allowed",
            SkipReason::HandleBehind => "handle_behind_the_opening_side",
            SkipReason::NotOpenable => "not_openable",
        }
    }
}

impl serde::Serialize for SkipReason {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for SkipReason {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        SkipReason::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown skip reason '{s}'")))
    }
}

#[cfg(feature = "schema")]
impl schemars::JsonSchema for SkipReason {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SkipReason".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let names: Vec<&str> = SkipReason::ALL.iter().map(|r| r.name()).collect();
        schemars::json_schema!({"type": "string", "enum": names, "description": "Why a joint was not imported."})
    }
}

/// A joint not imported.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Skipped {
    pub joint: String,
    pub reason: SkipReason,
    pub detail: String,
    /// The part's semantic label, where the dataset gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

/// One imported object and where it came from.
#[derive(Debug, Clone)]
pub struct ImportedObject {
    pub object: ArticulatedObject,
    pub joint: String,
    /// The link the handle is fixed to (for a synthesized interaction point: the part's link).
    pub handle_link: String,
    /// The handle's visual element, when the handle is one (PartNet-Mobility's `handle-15`).
    pub handle_visual: Option<String>,
    /// +1 when the part opens towards the joint's positive values, −1 towards negative ones.
    pub sign: f64,
    /// The part's semantic label, where the dataset gives one.
    pub label: Option<String>,
}

/// The environment as mpao sees it.
#[derive(Debug, Clone)]
pub struct Imported {
    /// Every link's geometry at the joints' zero positions (world, z up), parts closed.
    pub scene: TriMesh,
    pub objects: Vec<ImportedObject>,
    pub skipped: Vec<Skipped>,
    /// Links matching the handle pattern, and links with handle visuals.
    pub handle_links: usize,
    /// Links with geometry, and without.
    pub links_with_geometry: usize,
    pub links_without_geometry: usize,
    /// URDF (root frame) coordinates → world: rotation and translation with the uniform scale
    /// applied, row-major.
    pub urdf_to_world: [[f64; 4]; 4],
    /// The scale applied (world metres per URDF unit).
    pub scale: f64,
    /// The scene's extents in the world after scaling (m): x, y, z.
    pub extent: [f64; 3],
    /// What was noticed but not fatal (semantic files that name links the URDF lacks, …).
    pub warnings: Vec<String>,
}

/// A name as a file name: ASCII letters, digits, `_` and `-` kept, everything else `_`, at
/// most 80 characters (names come from input files: joints, links, robots).
pub fn file_safe(name: &str) -> String {
    let s: String = name
        .chars()
        .take(80)
        .map(|ch| if ch.is_ascii_alphanumeric() || ch == '_' || ch == '-' { ch } else { '_' })
        .collect();
    if s.is_empty() { "environment".into() } else { s }
}

/// Typical heights (m) of whole objects by PartNet-Mobility category (`meta.json`'s
/// `model_cat`), which set an imported object's scale when no `--scale` or `--height` is given:
/// PartNet-Mobility's geometry is normalized (about 1–1.5 units across whatever the object).
/// Kitchen sizes where a category spans several: a storage furniture is a base cabinet, an oven
/// a freestanding range, a refrigerator a full-height one.
pub const TYPICAL_HEIGHTS: &[(&str, f64)] = &[
    ("Refrigerator", 1.75),
    ("Microwave", 0.30),
    ("Oven", 0.90),
    ("Dishwasher", 0.85),
    ("StorageFurniture", 0.90),
    ("WashingMachine", 0.85),
    ("Toilet", 0.75),
    ("Table", 0.75),
    ("Safe", 0.50),
    ("TrashCan", 0.65),
    ("Box", 0.30),
    ("Door", 2.00),
    ("Window", 1.20),
    ("Suitcase", 0.65),
    ("Cart", 0.90),
    ("KitchenPot", 0.20),
    ("Kettle", 0.25),
    ("CoffeeMachine", 0.35),
    ("Toaster", 0.20),
    ("Bucket", 0.30),
];

/// The typical height of a category (case and spaces ignored), if the table has it.
pub fn typical_height(category: &str) -> Option<f64> {
    let key = |s: &str| s.chars().filter(|c| c.is_alphanumeric()).collect::<String>().to_ascii_lowercase();
    let k = key(category);
    TYPICAL_HEIGHTS.iter().find(|(c, _)| key(c) == k).map(|&(_, h)| h)
}

/// A part smaller than this in both face directions is knob-sized (m).
pub const MIN_PART: f64 = 0.08;
/// A bar handle is at least this long, and this many times longer than it is wide.
const MIN_BAR: f64 = 0.04;
const BAR_RATIO: f64 = 2.5;
/// How far from vertical (or horizontal) a hinge axis may be.
const AXIS_TOLERANCE_DEG: f64 = 20.0;
const GREY: [u8; 3] = [180, 180, 180];

/// Imports the environment: its scene, its objects, and every movable joint left out.
pub fn import(model: &RobotModel, opts: &ImportOptions) -> Result<Imported, String> {
    let base = match &opts.base_link {
        Some(b) => model.link_index(b).ok_or_else(|| format!("--base-link '{b}' is not a link of '{}'", model.name))?,
        None => model.root,
    };
    let mut warnings = Vec::new();
    let semantic = |l: usize| opts.semantics.as_ref().and_then(|s| s.links.get(&model.links[l].name));
    if let Some(sem) = &opts.semantics {
        let missing: Vec<&str> =
            sem.links.keys().filter(|n| model.link_index(n).is_none()).map(String::as_str).collect();
        if !missing.is_empty() {
            warnings.push(format!("{}: names links the URDF lacks: {}", sem.source, missing.join(", ")));
        }
    }
    let is_handle_link =
        |l: usize| opts.handle.is_match(&model.links[l].name) || semantic(l).is_some_and(|p| p.label == "handle");
    // Without scaling or a floor offset, the user's pose goes into the link poses (the exact
    // composition an unscaled import always had); else it is part of the affine map after them.
    let plain = opts.size == Size::Scale(1.0) && !opts.on_floor;
    let poses = link_poses(model, base, &if plain { opts.pose } else { Pose::identity() });
    let geometry: Vec<LinkGeometry> =
        (0..model.links.len()).map(|l| link_geometry(model, l, &poses[l], &opts.handle, is_handle_link(l))).collect();
    let bounds = geometry
        .iter()
        .flat_map(|g| std::iter::once(&g.body).chain(g.handles.iter().map(|(_, h)| h)))
        .filter_map(TriMesh::bounds)
        .map(|(lo, hi)| (lo.map(f64::from), hi.map(f64::from)))
        .reduce(|(a, b), (c, d)| (std::array::from_fn(|k| a[k].min(c[k])), std::array::from_fn(|k| b[k].max(d[k]))));
    let scale = match opts.size {
        Size::Scale(s) => s,
        Size::Height(h) => match bounds {
            Some((lo, hi)) if hi[2] - lo[2] > 1e-9 => h / (hi[2] - lo[2]),
            _ => return Err(format!("'{}' has no height to scale to {h} m (no geometry)", model.name)),
        },
    };
    if !(scale.is_finite() && scale > 0.0) {
        return Err(format!("scale {scale}: must be positive and finite"));
    }
    let placement = if plain {
        Placement { affine: None }
    } else {
        let floor = match (opts.on_floor, bounds) {
            (true, Some((lo, hi))) => Vector3::new(-(lo[0] + hi[0]) / 2.0, -(lo[1] + hi[1]) / 2.0, -lo[2]) * scale,
            _ => Vector3::zeros(),
        };
        let scaled = nalgebra::Similarity3::from_parts(nalgebra::Translation3::from(floor), Default::default(), scale);
        Placement { affine: Some(opts.pose * scaled) }
    };
    let geometry: Vec<LinkGeometry> = geometry
        .into_iter()
        .map(|g| LinkGeometry {
            body: placement.mesh(g.body),
            handles: g.handles.into_iter().map(|(n, m)| (n, placement.mesh(m))).collect(),
        })
        .collect();
    let mut scene = TriMesh::default();
    for g in &geometry {
        scene.append(&g.body);
        for (_, h) in &g.handles {
            scene.append(h);
        }
    }
    let extent = scene.bounds().map_or([0.0; 3], |(lo, hi)| [0, 1, 2].map(|k| (hi[k] - lo[k]) as f64));
    let has_geometry =
        |g: &LinkGeometry| !g.body.triangles.is_empty() || g.handles.iter().any(|(_, h)| !h.triangles.is_empty());
    let with_geometry = geometry.iter().filter(|g| has_geometry(g)).count();
    let carries_handle = |l: usize| is_handle_link(l) || !geometry[l].handles.is_empty();
    let tree = Tree::new(model, carries_handle);
    // The first joint that mimics each joint.
    let mut mimicked_by: HashMap<&str, &str> = HashMap::new();
    for s in &model.joints {
        if let Some(m) = &s.mimic {
            mimicked_by.entry(m.joint.as_str()).or_insert(s.name.as_str());
        }
    }
    let mut objects = Vec::new();
    let mut skipped = Vec::new();
    for (ji, j) in model.joints.iter().enumerate().filter(|(_, j)| j.kind.is_movable()) {
        let sem = semantic(j.child);
        let label = sem.map(|p| p.label.clone());
        let skip = |reason: SkipReason, detail: String| Skipped {
            joint: j.name.clone(),
            reason,
            detail,
            label: label.clone(),
        };
        if let Some(m) = &j.mimic {
            skipped.push(skip(SkipReason::MimicSlave, format!("mimics '{}'", m.joint)));
            continue;
        }
        if let (Some(p), Some(sem_file)) = (sem, &opts.semantics)
            && !is_openable_label(&p.label)
        {
            skipped.push(skip(
                SkipReason::NotOpenable,
                format!(
                    "{}: '{} {} {}' is not a door, drawer, lid or flap",
                    sem_file.source, model.links[j.child].name, p.joint, p.label
                ),
            ));
            continue;
        }
        if let Some(slave) = mimicked_by.get(j.name.as_str()) {
            skipped.push(skip(SkipReason::DeeperChain, format!("joint '{slave}' mimics it and moves the part too")));
            continue;
        }
        // Handles rigidly on the part (no other movable joint between).
        let rigid = tree.rigid_carriers(j.child);
        let names = {
            let mut v = vec![j.name.clone(), model.links[j.child].name.clone()];
            v.extend(label.clone());
            v.extend(opts.category_hint.clone());
            v
        };
        let openable =
            label.as_deref().is_some_and(is_openable_label) || names[..2].iter().any(|n| is_openable_label(n));
        if rigid.is_empty() {
            if let Some((h, via)) = tree.first_carrier(model, j.child)
                && !(opts.synthesize_handles && openable)
            {
                skipped.push(skip(
                    SkipReason::DeeperChain,
                    format!(
                        "movable joint '{}' lies between it and its handle '{}'",
                        model.joints[via.unwrap_or(ji)].name,
                        model.links[h].name
                    ),
                ));
                continue;
            }
            if !(opts.synthesize_handles && openable) {
                skipped.push(skip(SkipReason::NoHandle, "no link it moves matches the handle pattern".into()));
                continue;
            }
        }
        let mut groups = Vec::new();
        for &l in rigid {
            // A handle link has one group (empty without geometry: its origin is the point).
            for (name, mesh) in &geometry[l].handles {
                groups.push(HandleGroup { link: l, visual: name, mesh });
            }
        }
        let below = subtree(model, &tree.down, j.child);
        let ctx =
            PartContext { model, ji, below: &below, geometry: &geometry, poses: &poses, placement: &placement, scale };
        match object_of(&ctx, &groups, opts, &names, objects.len()) {
            Ok(mut o) => {
                o.label = label.clone();
                objects.push(o)
            }
            Err((reason, detail)) => skipped.push(skip(reason, detail)),
        }
    }
    let root = poses[model.root].to_homogeneous();
    let full = placement.affine.map_or(root, |a| a.to_homogeneous() * root);
    Ok(Imported {
        scene,
        objects,
        skipped,
        handle_links: (0..model.links.len()).filter(|&l| carries_handle(l)).count(),
        links_with_geometry: with_geometry,
        links_without_geometry: model.links.len() - with_geometry,
        urdf_to_world: std::array::from_fn(|r| std::array::from_fn(|c| full[(r, c)])),
        scale,
        extent,
        warnings,
    })
}

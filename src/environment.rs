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

/// A joint not imported.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Skipped {
    pub joint: String,
    pub reason: SkipReason,
    pub detail: String,
    /// The part's semantic label, where the dataset gives one.
    #[serde(skip_serializing_if = "Option::is_none")]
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

/// World pose of every link at the joints' zero positions, the base link at `pose`.
pub fn link_poses(model: &RobotModel, base: usize, pose: &Pose) -> Vec<Pose> {
    let mut fk = vec![Pose::identity(); model.links.len()];
    // Parents before children: walk from the root.
    let down = model.child_joints();
    let mut stack = vec![model.root];
    while let Some(l) = stack.pop() {
        for j in down[l].iter().map(|&j| &model.joints[j]) {
            fk[j.child] = fk[l] * j.origin;
            stack.push(j.child);
        }
    }
    let to_world = pose * fk[base].inverse();
    fk.iter().map(|p| to_world * p).collect()
}

/// A link's geometry, split into its body and its handle visuals (the link itself is not a
/// handle link): the body from its collision elements, else its visuals; the handle from the
/// visuals whose name matches the pattern, with the collision elements that repeat them (same
/// mesh, same origin, as PartNet-Mobility writes one collision per visual) left out of the body.
/// Coloured by the link's first visual material, else the mesh's own colours, else grey.
struct LinkGeometry {
    body: TriMesh,
    /// Per handle visual name (one handle may be several meshes of one name): its triangles.
    handles: Vec<(String, TriMesh)>,
}

fn link_geometry(
    model: &RobotModel,
    link: usize,
    pose: &Pose,
    handle: &regex::Regex,
    whole_handle: bool,
) -> LinkGeometry {
    let l = &model.links[link];
    let rgb = |c: [f32; 4]| [c[0], c[1], c[2]].map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
    let material = l.visuals.iter().find_map(|v| v.rgba).map(rgb);
    let mesh_of = |s: &PlacedShape| {
        let mut m = s.shape.triangles().transformed(&(pose * s.origin));
        let n = m.positions.len();
        m.vertex_colors = match (material, m.vertex_colors.take()) {
            (Some(c), _) => Some(vec![c; n]),
            (None, Some(c)) => Some(c),
            (None, None) => Some(vec![GREY; n]),
        };
        m
    };
    let named = |s: &PlacedShape| !whole_handle && s.name.as_deref().is_some_and(|n| handle.is_match(n));
    let handle_visuals: Vec<&PlacedShape> = l.visuals.iter().filter(|v| named(v)).collect();
    let same = |a: &PlacedShape, b: &PlacedShape| match (&a.shape, &b.shape) {
        (Shape::Mesh { source: x, .. }, Shape::Mesh { source: y, .. }) => x == y && a.origin == b.origin,
        (x, y) => x == y && a.origin == b.origin,
    };
    let mut body = TriMesh::default();
    let mut handles: Vec<(String, TriMesh)> = Vec::new();
    let mut add_handle = |name: &str, m: &TriMesh| match handles.iter_mut().find(|(n, _)| n == name) {
        Some((_, h)) => h.append(m),
        None => handles.push((name.to_string(), m.clone())),
    };
    if l.collisions.is_empty() {
        for v in &l.visuals {
            match named(v) {
                true => add_handle(v.name.as_deref().unwrap_or(""), &mesh_of(v)),
                false => body.append(&mesh_of(v)),
            }
        }
    } else {
        let mut covered = vec![false; handle_visuals.len()];
        for c in &l.collisions {
            let twin = handle_visuals.iter().position(|v| same(v, c));
            match (twin, named(c)) {
                (Some(k), _) => {
                    covered[k] = true;
                    add_handle(handle_visuals[k].name.as_deref().unwrap_or(""), &mesh_of(c));
                }
                (None, true) => add_handle(c.name.as_deref().unwrap_or(""), &mesh_of(c)),
                (None, false) => body.append(&mesh_of(c)),
            }
        }
        // Handle visuals without a collision twin still say where the handle is.
        for (v, _) in handle_visuals.iter().zip(&covered).filter(|(_, c)| !**c) {
            add_handle(v.name.as_deref().unwrap_or(""), &mesh_of(v));
        }
    }
    if whole_handle {
        // A handle link: all of it is the handle (body first so the scene keeps its order).
        return LinkGeometry { body: TriMesh::default(), handles: vec![(String::new(), body)] };
    }
    LinkGeometry { body, handles }
}

/// Links below `link` (itself included), and for each whether a movable joint lies between;
/// `down` is the model's `child_joints`.
fn subtree(model: &RobotModel, down: &[Vec<usize>], link: usize) -> Vec<(usize, Option<usize>)> {
    let mut out = vec![(link, None)];
    let mut k = 0;
    while k < out.len() {
        let (l, moved) = out[k];
        for &ji in &down[l] {
            let j = &model.joints[ji];
            let m = if j.kind.is_movable() { moved.or(Some(ji)) } else { moved };
            out.push((j.child, m));
        }
        k += 1;
    }
    out
}

/// The tree's structure as each movable joint's questions need it, built in a few linear
/// passes so that import stays linear in the links (a subtree per joint would be quadratic on
/// a long chain): the rigid groups (links joined by fixed joints; a movable joint's child
/// starts a new one) and, per link, the first handle carrier below it in breadth-first order.
struct Tree {
    down: Vec<Vec<usize>>,
    /// Links in breadth-first order from the root, and each link's place in it.
    order: Vec<usize>,
    rank: Vec<usize>,
    /// Per link: the first link of its rigid group.
    group: Vec<usize>,
    /// Per group (by its first link): the handle carriers in it, breadth-first.
    carriers_in: Vec<Vec<usize>>,
    /// Per group: the movable joints that leave it.
    exits: Vec<Vec<usize>>,
    /// Per link: the rank of the first carrier in its subtree (`usize::MAX`: none).
    first_carrier: Vec<usize>,
    /// Depth-first entry and exit times: `b` is below `a` when `tin[a] <= tin[b] < tout[a]`.
    tin: Vec<usize>,
    tout: Vec<usize>,
}

impl Tree {
    fn new(model: &RobotModel, carries_handle: impl Fn(usize) -> bool) -> Self {
        let n = model.links.len();
        let down = model.child_joints();
        let mut order = vec![model.root];
        let mut group = vec![model.root; n];
        let mut k = 0;
        while k < order.len() {
            let l = order[k];
            for &ji in &down[l] {
                let j = &model.joints[ji];
                group[j.child] = if j.kind.is_movable() { j.child } else { group[l] };
                order.push(j.child);
            }
            k += 1;
        }
        let mut rank = vec![0; n];
        for (r, &l) in order.iter().enumerate() {
            rank[l] = r;
        }
        let mut carriers_in = vec![Vec::new(); n];
        for &l in &order {
            if carries_handle(l) {
                carriers_in[group[l]].push(l);
            }
        }
        let mut exits = vec![Vec::new(); n];
        for (ji, j) in model.joints.iter().enumerate() {
            if j.kind.is_movable() {
                exits[group[j.parent]].push(ji);
            }
        }
        let mut first_carrier = vec![usize::MAX; n];
        for &l in order.iter().rev() {
            let own = if carries_handle(l) { rank[l] } else { usize::MAX };
            let below = down[l].iter().map(|&j| first_carrier[model.joints[j].child]).min().unwrap_or(usize::MAX);
            first_carrier[l] = own.min(below);
        }
        let (mut tin, mut tout) = (vec![0; n], vec![0; n]);
        let mut clock = 0;
        let mut stack = vec![(model.root, false)];
        while let Some((l, done)) = stack.pop() {
            if done {
                tout[l] = clock;
                continue;
            }
            tin[l] = clock;
            clock += 1;
            stack.push((l, true));
            stack.extend(down[l].iter().map(|&j| (model.joints[j].child, false)));
        }
        Tree { down, order, rank, group, carriers_in, exits, first_carrier, tin, tout }
    }

    /// The handle carriers below `link` (itself included) with no movable joint between, for
    /// the child of a movable joint (the first link of its group), breadth-first.
    fn rigid_carriers(&self, link: usize) -> &[usize] {
        if self.group[link] == link { &self.carriers_in[link] } else { &[] }
    }

    /// The first carrier below `link` in breadth-first order and the movable joint below
    /// `link` that it lies beyond (None when it is rigidly on `link`'s group).
    fn first_carrier(&self, model: &RobotModel, link: usize) -> Option<(usize, Option<usize>)> {
        let r = self.first_carrier[link];
        let h = *self.order.get(r)?;
        let below = |a: usize| self.tin[a] <= self.tin[h] && self.tin[h] < self.tout[a];
        let via = self.exits[self.group[link]].iter().copied().find(|&j| below(model.joints[j].child));
        debug_assert_eq!(self.rank[h], r);
        Some((h, via))
    }
}

/// A handle candidate: the link it is fixed to, its visual's name (empty for a handle link),
/// and its geometry (in the world).
struct HandleGroup<'a> {
    link: usize,
    visual: &'a str,
    mesh: &'a TriMesh,
}

/// Where the URDF's geometry goes: `iso` places each link (composed exactly as the poses are);
/// `affine` (scale, floor offset and the user's pose), when there is one, maps the result.
struct Placement {
    affine: Option<nalgebra::Similarity3<f64>>,
}

impl Placement {
    fn point(&self, p: Point3<f64>) -> Point3<f64> {
        self.affine.map_or(p, |a| a * p)
    }
    fn vector(&self, v: Vector3<f64>) -> Vector3<f64> {
        self.affine.map_or(v, |a| a.isometry.rotation * v)
    }
    fn mesh(&self, m: TriMesh) -> TriMesh {
        match &self.affine {
            Some(a) => m.similar(a),
            None => m,
        }
    }
}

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

/// Principal axes of points: (centre of their bounds along the axes, axes longest first,
/// extents along them).
fn principal(points: &[Point3<f64>]) -> (Point3<f64>, [Vector3<f64>; 3], [f64; 3]) {
    let n = points.len().max(1) as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut cov = nalgebra::Matrix3::zeros();
    for p in points {
        let d = p.coords - mean;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov / n);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let axes = order.map(|k| eig.eigenvectors.column(k).into_owned());
    let mut centre = Vector3::zeros();
    let mut ext = [0.0; 3];
    for k in 0..3 {
        let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let x = p.coords.dot(&axes[k]);
            (lo.min(x), hi.max(x))
        });
        ext[k] = (hi - lo).max(0.0);
        centre += axes[k] * (lo + hi) / 2.0;
    }
    (Point3::from(centre), axes, ext)
}

/// The direction perpendicular to `axis` along which `points` are thinnest (to 0.1°): a door's
/// or lid's plane normal, up to sign.
fn thinnest_across(points: &[Point3<f64>], axis: &Unit<Vector3<f64>>) -> Vector3<f64> {
    let a = axis.into_inner();
    let e1 = (if a.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).cross(&a).normalize();
    let e2 = a.cross(&e1);
    let plane: Vec<(f64, f64)> = points.iter().map(|p| (p.coords.dot(&e1), p.coords.dot(&e2))).collect();
    let width = |t: f64| {
        let (c, s) = (t.cos(), t.sin());
        let (lo, hi) = plane.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(x, y)| {
            let d = x * c + y * s;
            (lo.min(d), hi.max(d))
        });
        hi - lo
    };
    // A coarse scan over half a turn, then a fine one around its best.
    let best = |from: f64, step: f64, n: usize| {
        (0..n).map(|k| from + step * k as f64).min_by(|&x, &y| width(x).total_cmp(&width(y))).unwrap_or(0.0)
    };
    let coarse = best(0.0, std::f64::consts::PI / 180.0, 180);
    let t = best(coarse - 1f64.to_radians(), 0.1f64.to_radians(), 21);
    e1 * t.cos() + e2 * t.sin()
}

fn points(m: &TriMesh) -> Vec<Point3<f64>> {
    m.positions.iter().map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect()
}

/// Category from the names of the joint and its links (`drawer`, `door`, `oven`, …).
pub fn guess_category(names: &[&str], articulation: ArticulationType) -> Category {
    let text = names.join(" ").to_lowercase();
    let has = |w: &str| text.contains(w);
    if has("toilet") || has("lid") {
        Category::ToiletLid
    } else if has("dishwasher") {
        Category::Dishwasher
    } else if has("oven") {
        Category::Oven
    } else if has("microwave") {
        Category::Microwave
    } else if has("freezer") {
        Category::Freezer
    } else if has("fridge") || has("refrigerator") {
        Category::Fridge
    } else if has("drawer") {
        Category::Drawer
    } else if has("vanity") {
        Category::VanityDoor
    } else if has("wall") && has("cabinet") {
        Category::WallCabinet
    } else if has("door") || has("cabinet") || has("wardrobe") || has("cupboard") {
        Category::CabinetDoor
    } else if articulation == ArticulationType::Prismatic {
        Category::Drawer
    } else {
        Category::Other
    }
}

/// What `object_of` reads of the environment.
struct PartContext<'a> {
    model: &'a RobotModel,
    ji: usize,
    below: &'a [(usize, Option<usize>)],
    geometry: &'a [LinkGeometry],
    poses: &'a [Pose],
    placement: &'a Placement,
    scale: f64,
}

/// How far a synthesized interaction point lies inside the face from its free edge (m), at
/// most a quarter of the face's size across that edge.
pub const SYNTHESIZED_INSET: f64 = 0.02;

/// Where a robot takes a door, drawer or lid that has no handle: on its front face, at the
/// middle of the edge farthest from the hinge axis (a drawer's, or a part without an axis: its
/// top edge; a lid's: its front edge), `SYNTHESIZED_INSET` inside the face. `face` is
/// counter-clockwise seen from the front (u right, v up); returns the point and the edge's
/// inward direction in the face plane.
pub fn synthesized_handle(face: &[Point3<f64>; 4], axis: Option<&Axis>) -> (Point3<f64>, Vector3<f64>) {
    let centre = Point3::from(face.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / 4.0);
    let edges = [(face[0], face[1]), (face[1], face[2]), (face[2], face[3]), (face[3], face[0])];
    let mid = |(a, b): (Point3<f64>, Point3<f64>)| Point3::from((a.coords + b.coords) / 2.0);
    let distance = |p: Point3<f64>| match axis {
        Some(ax) => {
            let d = p - ax.origin;
            (d - ax.direction.into_inner() * ax.direction.dot(&d)).norm()
        }
        // No axis (a drawer): the top edge.
        None => p.z,
    };
    let far = edges.iter().copied().max_by(|a, b| distance(mid(*a)).total_cmp(&distance(mid(*b)))).unwrap_or(edges[2]);
    let m = mid(far);
    let inward = centre - m;
    let across = inward.norm();
    if across < 1e-12 {
        return (m, Vector3::zeros());
    }
    let dir = inward / across;
    (m + dir * SYNTHESIZED_INSET.min(across / 2.0), dir)
}

/// The object of movable joint `ctx.ji` with its rigidly attached handle candidates `groups`
/// (none: a synthesized interaction point).
fn object_of(
    ctx: &PartContext,
    groups: &[HandleGroup],
    opts: &ImportOptions,
    names: &[String],
    k: usize,
) -> Result<ImportedObject, (SkipReason, String)> {
    let (model, placement) = (ctx.model, ctx.placement);
    let j = &model.joints[ctx.ji];
    let joint_pose = ctx.poses[j.parent] * j.origin;
    let axis = Unit::new_normalize(placement.vector(joint_pose.rotation * j.axis.into_inner()));
    let origin = placement.point(Point3::from(joint_pose.translation.vector));
    // The direction the limits allow from zero, and how far (a slide scales with the model).
    let (lo, hi) = j.limits;
    let unit = if j.kind == JointKind::Prismatic { ctx.scale } else { 1.0 };
    let (sign, limit) = match j.kind {
        JointKind::Continuous => (1.0, None),
        _ if hi > 1e-9 => (1.0, Some(hi * unit)),
        _ if lo < -1e-9 => (-1.0, Some(-lo * unit)),
        _ => return Err((SkipReason::NoMotion, format!("limits [{lo}, {hi}] allow no motion from zero"))),
    };
    // The part: the links it moves, without the handles (those are the handle).
    let mut body = TriMesh::default();
    let mut grip = TriMesh::default();
    for &(l, _) in ctx.below {
        body.append(&ctx.geometry[l].body);
        for (_, h) in &ctx.geometry[l].handles {
            grip.append(h);
        }
    }
    if body.triangles.is_empty() {
        return Err((SkipReason::KnobSized, "the part has no geometry but its handle".into()));
    }
    let bp = points(&body);
    let (body_centre, _, _) = principal(&bp);
    let point_of = |g: &HandleGroup| {
        if g.mesh.positions.is_empty() {
            vec![placement.point(Point3::from(ctx.poses[g.link].translation.vector))]
        } else {
            points(g.mesh)
        }
    };
    // Of several handles on one part: a hinged part's farthest from its axis, else the
    // largest (a drawer's bar rather than a decorative knob), the first of equals.
    let off_axis = |p: &Point3<f64>| {
        let d = p - origin;
        (d - axis.into_inner() * axis.dot(&d)).norm()
    };
    let chosen = groups
        .iter()
        .map(|g| {
            let pts = point_of(g);
            let (c, ax, ext) = principal(&pts);
            (g, c, ax, ext)
        })
        .fold(None::<(&HandleGroup, Point3<f64>, [Vector3<f64>; 3], [f64; 3])>, |best, cand| {
            let key = |c: &(&HandleGroup, Point3<f64>, [Vector3<f64>; 3], [f64; 3])| {
                if j.kind == JointKind::Prismatic { c.3[0] } else { off_axis(&c.1) }
            };
            match best {
                Some(b) if key(&b) >= key(&cand) - 1e-9 => Some(b),
                _ => Some(cand),
            }
        });
    // Where the part is pulled from: the handle, or (none) the part's middle until the face
    // is known.
    let hc = chosen.as_ref().map_or(body_centre, |c| c.1);
    // The axis point nearest the handle: which side of it the handle is.
    let foot = origin + axis.into_inner() * axis.dot(&(hc - origin));
    // The face normal: where the handle starts to go; for a hinged part, its own plane's
    // normal (its thinnest direction across the axis) turned that way, so that the face is
    // the part's front and not tilted by how far the handle stands off the axis.
    let n = match j.kind {
        JointKind::Prismatic => axis.into_inner() * sign,
        _ => {
            let v = (axis.into_inner() * sign).cross(&(hc - origin));
            if v.norm() < 1e-6 {
                return Err((SkipReason::HandleBehind, "the handle lies on the hinge axis".into()));
            }
            let motion = v.normalize();
            let thin = thinnest_across(&bp, &axis);
            let t = if thin.dot(&motion) < 0.0 { -thin } else { thin };
            // A part that is not a plate across its motion (a thick block) keeps the motion.
            if t.dot(&motion) > std::f64::consts::FRAC_1_SQRT_2 { t } else { motion }
        }
    };
    let articulation = match j.kind {
        JointKind::Prismatic => ArticulationType::Prismatic,
        _ => {
            let tilt = axis.dot(&Vector3::z()).abs().clamp(0.0, 1.0).acos().to_degrees();
            if tilt <= AXIS_TOLERANCE_DEG {
                // Left hinge: the axis on the left of the handle, seen from the front.
                let u = Vector3::z().cross(&n);
                if (foot - hc).dot(&u) < 0.0 {
                    ArticulationType::VerticalHingeLeft
                } else {
                    ArticulationType::VerticalHingeRight
                }
            } else if tilt >= 90.0 - AXIS_TOLERANCE_DEG {
                if foot.z < hc.z { ArticulationType::DownHinge } else { ArticulationType::UpHinge }
            } else {
                return Err((SkipReason::Axis, format!("axis {tilt:.0}° from vertical")));
            }
        }
    };
    // Face frame: n out, v up (a lid: towards its hinge), u = v × n to the right.
    let v = match articulation {
        ArticulationType::UpHinge => {
            let d = foot - hc;
            d - n * n.dot(&d)
        }
        _ => {
            let up = Vector3::z() - n * n.z;
            if up.norm() > 0.1 { up } else { Vector3::x() - n * n.x }
        }
    }
    .normalize();
    let u = v.cross(&n);
    let range = |d: &Vector3<f64>| {
        bp.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let x = p.coords.dot(d);
            (lo.min(x), hi.max(x))
        })
    };
    let ((a0, a1), (b0, b1), (c0, c1)) = (range(&u), range(&v), range(&n));
    if a1 - a0 < MIN_PART && b1 - b0 < MIN_PART {
        return Err((
            SkipReason::KnobSized,
            format!("part {:.3} m × {:.3} m across its face (at least {MIN_PART} m one way)", a1 - a0, b1 - b0),
        ));
    }
    if chosen.is_some() && hc.coords.dot(&n) < (c0 + c1) / 2.0 {
        return Err((SkipReason::HandleBehind, "the handle is behind the part's middle along its opening".into()));
    }
    let corner = |a: f64, b: f64| Point3::from(u * a + v * b + n * c1);
    let face = [corner(a0, b0), corner(a1, b0), corner(a1, b1), corner(a0, b1)];
    let hinge = articulation.is_hinge().then_some(Axis { origin, direction: axis });
    let handle = match &chosen {
        Some((_, hc, haxes, hext)) => {
            let kind =
                if hext[0] >= MIN_BAR && hext[0] >= BAR_RATIO * hext[1] { HandleKind::Bar } else { HandleKind::Knob };
            Handle {
                point: *hc,
                kind,
                direction: (kind == HandleKind::Bar).then(|| Unit::new_normalize(haxes[0])),
                length: if kind == HandleKind::Bar { hext[0] } else { hext[0].max(0.01) },
                synthesized: false,
            }
        }
        None => {
            let (point, _) = synthesized_handle(&face, hinge.as_ref());
            Handle { point, kind: HandleKind::Knob, direction: None, length: 0.01, synthesized: true }
        }
    };
    let max_range = if articulation.is_hinge() { std::f64::consts::PI } else { 3.0 };
    let range_val = limit.unwrap_or(articulation.default_range()).min(max_range);
    let handle_link = chosen.as_ref().map_or(j.child, |c| c.0.link);
    let mut all: Vec<&str> = names.iter().map(String::as_str).collect();
    all.push(model.links[handle_link].name.as_str());
    let object = ArticulatedObject {
        // A joint's name is input (`a/../../x`): the id names files, so it is made file-safe.
        id: format!("{}_{k:02}_{}", file_safe(&opts.scene), file_safe(&j.name)),
        scene: opts.scene.clone(),
        category: guess_category(&all, articulation),
        articulation,
        face,
        handle,
        axis: hinge,
        range: range_val,
        thickness: (c1 - c0).clamp(0.01, 2.9),
        part: Some(Arc::new(PartGeometry { body, handle: grip })),
    };
    Ok(ImportedObject {
        object,
        joint: j.name.clone(),
        handle_link: model.links[handle_link].name.clone(),
        handle_visual: chosen.as_ref().map(|c| c.0.visual).filter(|v| !v.is_empty()).map(str::to_string),
        sign,
        label: None,
    })
}

/// Name of the root link `world_model` adds (`world` itself is a common link name in URDFs).
pub const WORLD_LINK: &str = "mpao_world";

/// The environment as a URDF tree in the world, at real size: `model` scaled by `scale` about
/// its root frame, under a new root link `WORLD_LINK` whose fixed joint places it by
/// `urdf_to_world` (`Imported`'s; its rotation and translation, the scale taken out), so every
/// link's geometry at the joints' zero lies where the scene has it. Slides' limits scale with
/// the model; angles do not. What `import-urdf` writes as `scene.urdf` beside `scene.obj`.
pub fn world_model(model: &RobotModel, urdf_to_world: &[[f64; 4]; 4], scale: f64) -> RobotModel {
    let m = nalgebra::Matrix4::from_fn(|r, c| urdf_to_world[r][c]);
    let rot = nalgebra::Rotation3::from_matrix(&(m.fixed_view::<3, 3>(0, 0) / scale).into_owned());
    let place = Pose::from_parts(nalgebra::Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), rot.into());
    let s = scale;
    let pose = |p: &Pose| Pose::from_parts((p.translation.vector * s).into(), p.rotation);
    let shape = |p: &PlacedShape| {
        let shape = match &p.shape {
            Shape::Sphere { radius } => Shape::Sphere { radius: radius * s },
            Shape::Capsule { a, b, radius } => Shape::Capsule { a: a * s, b: b * s, radius: radius * s },
            Shape::Cuboid { half_extents } => Shape::Cuboid { half_extents: half_extents * s },
            Shape::Cylinder { radius, half_length } => {
                Shape::Cylinder { radius: radius * s, half_length: half_length * s }
            }
            Shape::Mesh { mesh, source } => {
                Shape::Mesh { mesh: Arc::new((**mesh).clone().scaled([s; 3])), source: source.clone() }
            }
        };
        PlacedShape { origin: pose(&p.origin), shape, rgba: p.rgba, name: p.name.clone() }
    };
    let mut out = model.clone();
    for l in &mut out.links {
        l.visuals = l.visuals.iter().map(shape).collect();
        l.collisions = l.collisions.iter().map(shape).collect();
    }
    for j in &mut out.joints {
        j.origin = pose(&j.origin);
        if j.kind == JointKind::Prismatic {
            j.limits = (j.limits.0 * s, j.limits.1 * s);
            if let Some(m) = &mut j.mimic {
                m.offset *= s;
            }
        }
    }
    let child = out.root;
    out.links.push(crate::robot::model::Link { name: WORLD_LINK.into(), visuals: Vec::new(), collisions: Vec::new() });
    out.root = out.links.len() - 1;
    out.joints.push(crate::robot::model::Joint {
        name: format!("{WORLD_LINK}_joint"),
        kind: JointKind::Fixed,
        parent: out.root,
        child,
        origin: place,
        axis: Vector3::z_axis(),
        limits: (0.0, 0.0),
        mimic: None,
    });
    out
}

/// An imported environment at real size in the world (`world_model`, as `scene.urdf` holds it)
/// and the joint that moves each of its objects: what recordings draw link by link.
#[derive(Debug, Clone)]
pub struct WorldEnvironment {
    /// The URDF file it was read from (`scene.urdf`).
    pub urdf: std::path::PathBuf,
    pub model: RobotModel,
    pub objects: Vec<EnvironmentObject>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentObject {
    pub id: String,
    /// Index into the model's joints.
    pub joint: usize,
    /// +1 when the part opens towards the joint's positive values, −1 towards negative ones.
    pub sign: f64,
}

impl WorldEnvironment {
    pub fn object(&self, id: &str) -> Option<&EnvironmentObject> {
        self.objects.iter().find(|o| o.id == id)
    }
}

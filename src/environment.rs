//! Real articulated environments — a URDF tree of links and joints (lab kitchens, simulator
//! exports: drawers as prismatic joints, doors and flaps as revolute joints, handles as child
//! links) — turned into mpao's scene and objects: the scene is every link's geometry at the
//! joints' zero positions, and each movable joint whose moving links carry a handle becomes an
//! `ArticulatedObject` with the part's own geometry. Every joint that does not become an object
//! is listed with its reason. Pure computation on the loaded model (`io::urdf` reads files).
//!
//! Conventions, from the joint: the part opens in the direction its limits allow from zero; the
//! face normal is the direction the handle starts to move in (so mpao's hinge sense and the
//! URDF's agree); the face is the front rectangle of the part's body (its links without the
//! handle) on that side; the hinge axis is the joint's own axis.

use crate::geometry::TriMesh;
use crate::math::Pose;
use crate::object::{ArticulatedObject, ArticulationType, Axis, Category, Handle, HandleKind, PartGeometry};
use crate::robot::model::{JointKind, RobotModel};
use nalgebra::{Point3, Unit, Vector3};
use std::sync::Arc;

/// What to import and where the environment stands.
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// Scene name (object ids start with it).
    pub scene: String,
    /// Links whose name matches are handles.
    pub handle: regex::Regex,
    /// The link placed at `pose` (default: the root).
    pub base_link: Option<String>,
    /// Pose of the base link in the world (z up).
    pub pose: Pose,
}

/// Why a movable joint did not become an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SkipReason {
    /// No link moved by it matches the handle pattern.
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
}

/// One imported object and where it came from.
#[derive(Debug, Clone)]
pub struct ImportedObject {
    pub object: ArticulatedObject,
    pub joint: String,
    pub handle_link: String,
    /// +1 when the part opens towards the joint's positive values, −1 towards negative ones.
    pub sign: f64,
}

/// The environment as mpao sees it.
#[derive(Debug, Clone)]
pub struct Imported {
    /// Every link's geometry at the joints' zero positions (world, z up), parts closed.
    pub scene: TriMesh,
    pub objects: Vec<ImportedObject>,
    pub skipped: Vec<Skipped>,
    /// Links matching the handle pattern.
    pub handle_links: usize,
    /// Links with geometry, and without.
    pub links_with_geometry: usize,
    pub links_without_geometry: usize,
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
    let mut stack = vec![model.root];
    while let Some(l) = stack.pop() {
        for j in model.joints.iter().filter(|j| j.parent == l) {
            fk[j.child] = fk[l] * j.origin;
            stack.push(j.child);
        }
    }
    let to_world = pose * fk[base].inverse();
    fk.iter().map(|p| to_world * p).collect()
}

/// A link's geometry in world coordinates: its collision elements, else its visuals; coloured
/// by its first visual's material, else by the mesh's own colours, else grey.
fn link_mesh(model: &RobotModel, link: usize, pose: &Pose) -> TriMesh {
    let l = &model.links[link];
    let shapes = if l.collisions.is_empty() { &l.visuals } else { &l.collisions };
    let rgb = |c: [f32; 4]| [c[0], c[1], c[2]].map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
    let material = l.visuals.iter().find_map(|v| v.rgba).map(rgb);
    let mut out = TriMesh::default();
    for s in shapes {
        let mut m = s.shape.triangles().transformed(&(pose * s.origin));
        let n = m.positions.len();
        m.vertex_colors = match (material, m.vertex_colors.take()) {
            (Some(c), _) => Some(vec![c; n]),
            (None, Some(c)) => Some(c),
            (None, None) => Some(vec![GREY; n]),
        };
        out.append(&m);
    }
    out
}

/// Links below `link` (itself included), and for each whether a movable joint lies between.
fn subtree(model: &RobotModel, link: usize) -> Vec<(usize, Option<usize>)> {
    let mut out = vec![(link, None)];
    let mut k = 0;
    while k < out.len() {
        let (l, moved) = out[k];
        for (ji, j) in model.joints.iter().enumerate().filter(|(_, j)| j.parent == l) {
            let m = if j.kind.is_movable() { moved.or(Some(ji)) } else { moved };
            out.push((j.child, m));
        }
        k += 1;
    }
    out
}

/// Imports the environment: its scene, its objects, and every movable joint left out.
pub fn import(model: &RobotModel, opts: &ImportOptions) -> Result<Imported, String> {
    let base = match &opts.base_link {
        Some(b) => model.link_index(b).ok_or_else(|| format!("--base-link '{b}' is not a link of '{}'", model.name))?,
        None => model.root,
    };
    let poses = link_poses(model, base, &opts.pose);
    let meshes: Vec<TriMesh> = (0..model.links.len()).map(|l| link_mesh(model, l, &poses[l])).collect();
    let mut scene = TriMesh::default();
    for m in &meshes {
        scene.append(m);
    }
    let with_geometry = meshes.iter().filter(|m| !m.triangles.is_empty()).count();
    let is_handle = |l: usize| opts.handle.is_match(&model.links[l].name);
    let mut objects = Vec::new();
    let mut skipped = Vec::new();
    for (ji, j) in model.joints.iter().enumerate().filter(|(_, j)| j.kind.is_movable()) {
        let skip = |reason: SkipReason, detail: String| Skipped { joint: j.name.clone(), reason, detail };
        let below = subtree(model, j.child);
        let handles: Vec<&(usize, Option<usize>)> = below.iter().filter(|(l, _)| is_handle(*l)).collect();
        if let Some(m) = &j.mimic {
            skipped.push(skip(SkipReason::MimicSlave, format!("mimics '{}'", m.joint)));
            continue;
        }
        if handles.is_empty() {
            skipped.push(skip(SkipReason::NoHandle, "no link it moves matches the handle pattern".into()));
            continue;
        }
        // The handle rigidly on the part (no other movable joint between), nearest the joint.
        let Some(&&(handle, _)) = handles.iter().find(|(_, moved)| moved.is_none()) else {
            let (h, via) = handles[0];
            skipped.push(skip(
                SkipReason::DeeperChain,
                format!(
                    "movable joint '{}' lies between it and its handle '{}'",
                    model.joints[via.unwrap_or(ji)].name,
                    model.links[*h].name
                ),
            ));
            continue;
        };
        if let Some(slave) = model.joints.iter().find(|s| s.mimic.as_ref().is_some_and(|m| m.joint == j.name)) {
            skipped.push(skip(
                SkipReason::DeeperChain,
                format!("joint '{}' mimics it and moves the part too", slave.name),
            ));
            continue;
        }
        match object_of(model, ji, handle, &below, &meshes, &poses, opts, &is_handle, objects.len()) {
            Ok(o) => objects.push(o),
            Err((reason, detail)) => skipped.push(skip(reason, detail)),
        }
    }
    Ok(Imported {
        scene,
        objects,
        skipped,
        handle_links: (0..model.links.len()).filter(|&l| is_handle(l)).count(),
        links_with_geometry: with_geometry,
        links_without_geometry: model.links.len() - with_geometry,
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

/// The object of movable joint `ji` with its handle link `handle`.
#[allow(clippy::too_many_arguments)]
fn object_of(
    model: &RobotModel,
    ji: usize,
    handle: usize,
    below: &[(usize, Option<usize>)],
    meshes: &[TriMesh],
    poses: &[Pose],
    opts: &ImportOptions,
    is_handle: &dyn Fn(usize) -> bool,
    k: usize,
) -> Result<ImportedObject, (SkipReason, String)> {
    let j = &model.joints[ji];
    let joint_pose = poses[j.parent] * j.origin;
    let axis = Unit::new_normalize(joint_pose.rotation * j.axis.into_inner());
    let origin = Point3::from(joint_pose.translation.vector);
    // The direction the limits allow from zero, and how far.
    let (lo, hi) = j.limits;
    let (sign, limit) = match j.kind {
        JointKind::Continuous => (1.0, None),
        _ if hi > 1e-9 => (1.0, Some(hi)),
        _ if lo < -1e-9 => (-1.0, Some(-lo)),
        _ => return Err((SkipReason::NoMotion, format!("limits [{lo}, {hi}] allow no motion from zero"))),
    };
    // The part: the links it moves but the handle links (those are the handle).
    let mut body = TriMesh::default();
    let mut grip = TriMesh::default();
    for &(l, _) in below {
        if is_handle(l) {
            grip.append(&meshes[l]);
        } else {
            body.append(&meshes[l]);
        }
    }
    if body.triangles.is_empty() {
        return Err((SkipReason::KnobSized, "the part has no geometry but its handle".into()));
    }
    let hp = if meshes[handle].positions.is_empty() {
        vec![Point3::from(poses[handle].translation.vector)]
    } else {
        points(&meshes[handle])
    };
    let (hc, haxes, hext) = principal(&hp);
    // The axis point nearest the handle: which side of it the handle is.
    let foot = origin + axis.into_inner() * axis.dot(&(hc - origin));
    // The face normal: where the handle starts to go.
    let n = match j.kind {
        JointKind::Prismatic => axis.into_inner() * sign,
        _ => {
            let v = (axis.into_inner() * sign).cross(&(hc - origin));
            if v.norm() < 1e-6 {
                return Err((SkipReason::HandleBehind, "the handle lies on the hinge axis".into()));
            }
            v.normalize()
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
    let bp = points(&body);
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
    if hc.coords.dot(&n) < (c0 + c1) / 2.0 {
        return Err((SkipReason::HandleBehind, "the handle is behind the part's middle along its opening".into()));
    }
    let corner = |a: f64, b: f64| Point3::from(u * a + v * b + n * c1);
    let face = [corner(a0, b0), corner(a1, b0), corner(a1, b1), corner(a0, b1)];
    let kind = if hext[0] >= MIN_BAR && hext[0] >= BAR_RATIO * hext[1] { HandleKind::Bar } else { HandleKind::Knob };
    let max_range = if articulation.is_hinge() { std::f64::consts::PI } else { 3.0 };
    let range_val = limit.unwrap_or(articulation.default_range()).min(max_range);
    let handle_name = model.links[handle].name.as_str();
    let names = [j.name.as_str(), model.links[j.child].name.as_str(), handle_name];
    let object = ArticulatedObject {
        id: format!("{}_{k:02}_{}", opts.scene, j.name),
        scene: opts.scene.clone(),
        category: guess_category(&names, articulation),
        articulation,
        face,
        handle: Handle {
            point: hc,
            kind,
            direction: (kind == HandleKind::Bar).then(|| Unit::new_normalize(haxes[0])),
            length: if kind == HandleKind::Bar { hext[0] } else { hext[0].max(0.01) },
        },
        axis: articulation.is_hinge().then_some(Axis { origin, direction: axis }),
        range: range_val,
        thickness: (c1 - c0).clamp(0.01, 2.9),
        part: Some(Arc::new(PartGeometry { body, handle: grip })),
    };
    Ok(ImportedObject { object, joint: j.name.clone(), handle_link: handle_name.to_string(), sign })
}

//! URDF (and SRDF) files → `RobotModel`.
//!
//! Two passes: roxmltree first checks the XML itself and the structure (element names, joint
//! types, link references) so errors can name the line and element; urdf-rs then gives the typed
//! description, which is validated (finite numbers, limits, one tree) and turned into the model.
//! Mesh filenames are resolved relative to the URDF, as absolute paths, `file://` URIs, or
//! `package://NAME/...` through the package search path (see `PackagePath`). What real files
//! omit or write otherwise (limits without effort/velocity, vectors with commas, a mimic on a
//! fixed joint) is read and returned as a warning (`precheck`).

use crate::error::{Error, Result};
use crate::geometry::{PlacedShape, Shape, TriMesh};
use crate::io::mesh;
use crate::io::scene_mesh::{Up, load_scene_mesh};
use crate::math::{Pose, pose_from_xyz_rpy};
use crate::robot::model::{Joint, JointKind, Link, Mimic, RobotModel};
use nalgebra::{Point3, Unit, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Directories searched for `package://NAME/...`: the `--package-path` entries first, then
/// `ROS_PACKAGE_PATH`. In each directory D, package NAME is `D/NAME`, or D itself when D is
/// named NAME, or a folder named NAME up to three levels below D (as ROS crawls the path).
#[derive(Debug, Clone, Default)]
pub struct PackagePath {
    pub dirs: Vec<PathBuf>,
}

impl PackagePath {
    pub fn new(explicit: &[PathBuf], ros_package_path: Option<&str>) -> Self {
        let mut dirs = explicit.to_vec();
        if let Some(env) = ros_package_path {
            dirs.extend(std::env::split_paths(env).filter(|p| !p.as_os_str().is_empty()));
        }
        PackagePath { dirs }
    }

    /// `explicit` plus the `ROS_PACKAGE_PATH` environment variable.
    pub fn from_env(explicit: &[PathBuf]) -> Self {
        Self::new(explicit, std::env::var("ROS_PACKAGE_PATH").ok().as_deref())
    }

    pub fn find_package(&self, name: &str) -> Option<PathBuf> {
        for d in &self.dirs {
            if d.file_name().is_some_and(|n| n == name) && d.is_dir() {
                return Some(d.clone());
            }
            let direct = d.join(name);
            if direct.is_dir() {
                return Some(direct);
            }
        }
        self.dirs.iter().find_map(|d| find_dir_named(d, name, 3))
    }
}

fn find_dir_named(dir: &Path, name: &str, depth: usize) -> Option<PathBuf> {
    if depth == 0 {
        return None;
    }
    let mut entries: Vec<_> = std::fs::read_dir(dir).ok()?.flatten().map(|e| e.path()).filter(|p| p.is_dir()).collect();
    entries.sort(); // deterministic choice when a name occurs twice
    if let Some(hit) = entries.iter().find(|p| p.file_name().is_some_and(|n| n == name)) {
        return Some(hit.clone());
    }
    entries.iter().find_map(|p| find_dir_named(p, name, depth - 1))
}

#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    pub package_path: PackagePath,
    /// Load visual meshes (collision meshes are always loaded).
    pub visual_meshes: bool,
    /// Load the visual meshes of links without collision elements (their only geometry), even
    /// when `visual_meshes` is off.
    pub visuals_without_collision: bool,
    /// A mesh that cannot be found or read is left out and named in `LoadedRobot::skipped`
    /// instead of failing the load (an environment stays usable without one cupboard's mesh).
    pub skip_unreadable_meshes: bool,
    /// Visual meshes whose `name` matches are loaded even when `visual_meshes` is off (handles
    /// that are visual elements of the moving link, as in PartNet-Mobility's `handle-15`).
    pub visual_names: Option<regex::Regex>,
    /// glTF link meshes are y-up by the glTF standard (as Blender and Habitat write them) and
    /// are turned to the URDF's z up, (x, y, z) → (x, −z, y); true takes their coordinates as
    /// they are.
    pub gltf_keep_axes: bool,
    /// Given up with `Error::TimedOut` once this passes (checked before each link's geometry,
    /// whose mesh reads are bounded by the triangle budget).
    pub deadline: Option<crate::error::Deadline>,
}

/// A loaded robot and what was noticed but not fatal (e.g. visual meshes in formats not read).
#[derive(Debug, Clone)]
pub struct LoadedRobot {
    pub model: RobotModel,
    pub warnings: Vec<String>,
    /// Meshes left out (`LoadOptions::skip_unreadable_meshes`): the element and why.
    pub skipped: Vec<(String, String)>,
}

/// A cylinder with a sphere of its radius centred on each end cap is a capsule: the form in
/// which a URDF 1.0 (no `<capsule>` in ROS's urdfdom or pinocchio) writes one, as the shipped
/// Panda's does. Merged back into one capsule (the same solid, one closed-form distance test
/// instead of three shapes); anything else is left as it is.
fn merge_capsules(shapes: &mut Vec<PlacedShape>) {
    const TOL: f64 = 1e-7; // m: far above the printed digits' rounding, far below any link's size
    let mut used = vec![false; shapes.len()];
    let mut merged = Vec::new();
    for k in 0..shapes.len() {
        let Shape::Cylinder { radius, half_length } = shapes[k].shape else { continue };
        if half_length < TOL {
            continue;
        }
        let (a, b) = (Point3::new(0.0, 0.0, -half_length), Point3::new(0.0, 0.0, half_length));
        let sphere_at = |c: Point3<f64>, used: &[bool]| {
            (0..shapes.len()).find(|&i| {
                !used[i]
                    && matches!(shapes[i].shape, Shape::Sphere { radius: r } if (r - radius).abs() < TOL)
                    && (shapes[i].origin.translation.vector - c.coords).norm() < TOL
            })
        };
        let Some(i) = sphere_at(shapes[k].origin * a, &used) else { continue };
        used[i] = true;
        let Some(j) = sphere_at(shapes[k].origin * b, &used) else {
            used[i] = false;
            continue;
        };
        used[j] = true;
        merged.push((k, Shape::Capsule { a, b, radius }));
    }
    for (k, shape) in merged {
        shapes[k].shape = shape;
    }
    let mut used = used.into_iter();
    shapes.retain(|_| !used.next().unwrap_or(false));
}

pub fn load_urdf_file(path: &Path, opts: &LoadOptions) -> Result<LoadedRobot> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse_urdf(&text, path, &dir, opts)
}

/// Parses URDF text; `path` names it in errors, `dir` anchors relative mesh paths.
pub fn parse_urdf(text: &str, path: &Path, dir: &Path, opts: &LoadOptions) -> Result<LoadedRobot> {
    let (text, tolerated) = precheck(text, path)?;
    let urdf = crate::guard::guarded(path, "urdf", || {
        urdf_rs::read_from_string(&text).map_err(|e| Error::invalid(path, "urdf", e.to_string()))
    })?;
    let mut loader = MeshLoader { path, dir, opts, cache: HashMap::new(), warnings: tolerated, skipped: Vec::new() };

    let mut links = Vec::with_capacity(urdf.links.len());
    let mut index = HashMap::new();
    for l in &urdf.links {
        if let Some(d) = &opts.deadline {
            d.check(&format!("loading {}", path.display()))?;
        }
        if index.insert(l.name.clone(), links.len()).is_some() {
            return Err(Error::invalid(path, format!("link '{}'", l.name), "defined twice"));
        }
        let what = |kind: &str, i: usize| format!("link '{}' {kind} {}", l.name, i + 1);
        let mut collisions = Vec::new();
        for (i, c) in l.collision.iter().enumerate() {
            let w = what("collision", i);
            let origin = pose(path, &w, &c.origin)?;
            if let Some(shape) = loader.shape_or_skip(&w, &c.geometry, true)? {
                collisions.push(PlacedShape { origin, shape, rgba: None, name: c.name.clone() });
            }
        }
        let mut visuals = Vec::new();
        let visual_meshes = opts.visual_meshes || (opts.visuals_without_collision && l.collision.is_empty());
        for (i, v) in l.visual.iter().enumerate() {
            let w = what("visual", i);
            let origin = pose(path, &w, &v.origin)?;
            let wanted = opts.visual_names.as_ref().is_some_and(|re| v.name.as_deref().is_some_and(|n| re.is_match(n)));
            if !visual_meshes && !wanted && matches!(v.geometry, urdf_rs::Geometry::Mesh { .. }) {
                continue;
            }
            let rgba = v.material.as_ref().and_then(|m| m.color.as_ref()).map(|c| c.rgba.0.map(|x| x as f32));
            if let Some(shape) = loader.shape_or_skip(&w, &v.geometry, false)? {
                visuals.push(PlacedShape { origin, shape, rgba, name: v.name.clone() });
            }
        }
        merge_capsules(&mut collisions);
        merge_capsules(&mut visuals);
        links.push(Link { name: l.name.clone(), visuals, collisions });
    }
    let mut warnings = std::mem::take(&mut loader.warnings);
    let skipped = std::mem::take(&mut loader.skipped);
    let mut stale_mimics = Vec::new();

    let mut joints = Vec::with_capacity(urdf.joints.len());
    let mut joint_names = HashMap::new();
    let mut has_parent = vec![None::<String>; links.len()];
    for j in &urdf.joints {
        let w = format!("joint '{}'", j.name);
        if joint_names.insert(j.name.clone(), ()).is_some() {
            return Err(Error::invalid(path, w, "defined twice"));
        }
        let link = |name: &str, role: &str| {
            index
                .get(name)
                .copied()
                .ok_or_else(|| Error::invalid(path, &w, format!("{role} link '{name}' is not defined")))
        };
        let parent = link(&j.parent.link, "parent")?;
        let child = link(&j.child.link, "child")?;
        if let Some(other) = &has_parent[child] {
            return Err(Error::invalid(
                path,
                &w,
                format!("link '{}' already has parent joint '{other}' (a URDF must be a tree)", j.child.link),
            ));
        }
        has_parent[child] = Some(j.name.clone());
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            ref other => {
                return Err(Error::invalid(
                    path,
                    &w,
                    format!("joint type '{other:?}' is not supported (revolute, continuous, prismatic, fixed)")
                        .to_lowercase(),
                ));
            }
        };
        let origin = pose(path, &w, &j.origin)?;
        let axis_v = Vector3::from(j.axis.xyz.0);
        let axis = if kind.is_movable() {
            if !finite(&j.axis.xyz.0) || axis_v.norm() < 1e-9 {
                return Err(Error::invalid(
                    path,
                    format!("{w} axis"),
                    format!("must be a finite non-zero vector, got {:?}", j.axis.xyz.0),
                ));
            }
            Unit::new_normalize(axis_v)
        } else {
            Vector3::z_axis()
        };
        let limits = match kind {
            JointKind::Revolute | JointKind::Prismatic => {
                let (lo, hi) = (j.limit.lower, j.limit.upper);
                if !lo.is_finite() || !hi.is_finite() || lo > hi {
                    return Err(Error::invalid(
                        path,
                        format!("{w} limit"),
                        format!("needs finite lower <= upper, got lower={lo} upper={hi}"),
                    ));
                }
                (lo, hi)
            }
            JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            JointKind::Fixed => (0.0, 0.0),
        };
        let mimic = match &j.mimic {
            // A fixed joint cannot follow another: a stale <mimic> (cabinet assets keep them
            // after a joint was fixed) is dropped, so the joints behind it are not tied to it.
            Some(_) if kind == JointKind::Fixed => {
                stale_mimics.push(j.name.clone());
                None
            }
            Some(m) => {
                let (mult, off) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
                if !mult.is_finite() || !off.is_finite() {
                    return Err(Error::invalid(path, format!("{w} mimic"), "multiplier and offset must be finite"));
                }
                Some(Mimic { joint: m.joint.clone(), multiplier: mult, offset: off })
            }
            None => None,
        };
        joints.push(Joint { name: j.name.clone(), kind, parent, child, origin, axis, limits, mimic });
    }

    if !stale_mimics.is_empty() {
        warnings.push(format!(
            "{}: <mimic> on {} fixed joint(s) ignored (a fixed joint does not move): {}",
            path.display(),
            stale_mimics.len(),
            names_list(&stale_mimics)
        ));
    }
    // Mimic references exist and do not loop: each chain is followed once (joints already
    // known to end well stop the walk), so the check is linear in the joints.
    let by_name: HashMap<&str, usize> = joints.iter().enumerate().map(|(i, j)| (j.name.as_str(), i)).collect();
    let mut settled = vec![false; joints.len()];
    // The walk that last passed each joint (start + 1), for the cycle test.
    let mut on_walk = vec![0usize; joints.len()];
    for (start, j) in joints.iter().enumerate() {
        let mut walk = vec![start];
        on_walk[start] = start + 1;
        let mut cur = j;
        while let Some(m) = &cur.mimic {
            let Some(&next) = by_name.get(m.joint.as_str()) else {
                return Err(Error::invalid(
                    path,
                    format!("joint '{}' mimic", cur.name),
                    format!("mimicked joint '{}' is not defined", m.joint),
                ));
            };
            if settled[next] {
                break;
            }
            if on_walk[next] == start + 1 {
                return Err(Error::invalid(path, format!("joint '{}' mimic", j.name), "mimic references form a cycle"));
            }
            walk.push(next);
            on_walk[next] = start + 1;
            cur = &joints[next];
        }
        for i in walk {
            settled[i] = true;
        }
    }

    if links.is_empty() {
        return Err(Error::invalid(path, "robot", "has no links"));
    }
    let roots: Vec<usize> = (0..links.len()).filter(|&i| has_parent[i].is_none()).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(Error::invalid(path, "joints", "every link has a parent: the joints form a cycle")),
        many => {
            let names: Vec<_> = many.iter().map(|&i| links[i].name.as_str()).collect();
            return Err(Error::invalid(
                path,
                "links",
                format!("the links do not form one tree: {} have no parent joint ({})", many.len(), names.join(", ")),
            ));
        }
    };
    let model = RobotModel { name: urdf.name, links, joints, root, disabled_collisions: Vec::new() };
    // With one root and one parent per link, the links the root reaches are the tree; any other
    // sits on a cycle. One pass over the joints by parent.
    let below = model.child_joints();
    let mut reached = vec![false; model.links.len()];
    reached[root] = true;
    let mut queue = vec![root];
    while let Some(l) = queue.pop() {
        for c in below[l].iter().map(|&j| model.joints[j].child) {
            if !reached[c] {
                reached[c] = true;
                queue.push(c);
            }
        }
    }
    if let Some(l) = reached.iter().position(|r| !r) {
        return Err(Error::invalid(path, format!("link '{}'", model.links[l].name), "is on a cycle of joints"));
    }
    Ok(LoadedRobot { model, warnings, skipped })
}

/// SRDF `<disable_collisions link1 link2 reason>` entries, checked against the model's links.
pub fn parse_srdf_disabled(text: &str, path: &Path, model: &RobotModel) -> Result<Vec<(String, String, String)>> {
    let doc = crate::io::limits::parse_xml(text, path)?;
    let links: std::collections::HashSet<&str> = model.links.iter().map(|l| l.name.as_str()).collect();
    let mut out = Vec::new();
    for n in doc.descendants().filter(|n| n.has_tag_name("disable_collisions")) {
        // The line is found by scanning from the file's start: only for an error.
        let at = || format!("line {}: disable_collisions", doc.text_pos_at(n.range().start).row);
        let get = |a: &str| {
            n.attribute(a)
                .map(str::to_string)
                .ok_or_else(|| Error::invalid(path, at(), format!("missing attribute '{a}'")))
        };
        let (a, b) = (get("link1")?, get("link2")?);
        for l in [&a, &b] {
            if !links.contains(l.as_str()) {
                return Err(Error::invalid(path, at(), format!("link '{l}' is not in the robot")));
            }
        }
        out.push((a, b, n.attribute("reason").unwrap_or("").to_string()));
    }
    Ok(out)
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn pose(path: &Path, what: &str, p: &urdf_rs::Pose) -> Result<Pose> {
    if !finite(&p.xyz.0) || !finite(&p.rpy.0) {
        return Err(Error::invalid(
            path,
            format!("{what} origin"),
            format!("non-finite xyz {:?} / rpy {:?}", p.xyz.0, p.rpy.0),
        ));
    }
    Ok(pose_from_xyz_rpy(p.xyz.0, p.rpy.0))
}

/// Up to five names, then how many more.
fn names_list(names: &[String]) -> String {
    let mut s = names.iter().take(5).cloned().collect::<Vec<_>>().join(", ");
    if names.len() > 5 {
        s += &format!(" and {} more", names.len() - 5);
    }
    s
}

/// Attributes holding space-separated numbers, which some exporters write with commas.
const VECTOR_ATTRIBUTES: &[&str] = &["xyz", "rpy", "scale", "size", "rgba"];

/// Structure checks on the raw XML, with line numbers, before the typed parse; and what real
/// files omit or write otherwise, made readable for urdf-rs and returned as warnings: a
/// `<limit>` without `effort`/`velocity` (PartNet-Mobility writes only lower and upper; mpao
/// uses neither) gets zeros, and vectors written with commas (`scale="1.0, 1.0, 1.0"`) get
/// spaces. The text is returned unchanged when nothing needed it.
fn precheck(text: &str, path: &Path) -> Result<(String, Vec<String>)> {
    let doc = crate::io::limits::parse_xml(text, path)?;
    let root = doc.root_element();
    if !root.has_tag_name("robot") {
        return Err(Error::invalid(
            path,
            "xml",
            format!("root element is <{}>, expected <robot>", root.tag_name().name()),
        ));
    }
    let line = |n: &roxmltree::Node| doc.text_pos_at(n.range().start).row;
    // (byte offset, bytes replaced, replacement), applied from the end.
    let mut edits: Vec<(usize, usize, String)> = Vec::new();
    let mut no_rates = Vec::new();
    for n in root.children().filter(|n| n.is_element()) {
        let tag = n.tag_name().name();
        if tag != "link" && tag != "joint" {
            continue;
        }
        let Some(name) = n.attribute("name") else {
            return Err(Error::invalid(path, format!("line {}: <{tag}>", line(&n)), "missing attribute 'name'"));
        };
        if tag == "joint" {
            // The line is found by scanning from the file's start: only for an error.
            let w = || format!("line {}: joint '{name}'", line(&n));
            match n.attribute("type") {
                None => return Err(Error::invalid(path, w(), "missing attribute 'type'")),
                Some("revolute" | "continuous" | "prismatic" | "fixed" | "floating" | "planar" | "spherical") => {}
                Some(t) => {
                    return Err(Error::invalid(
                        path,
                        w(),
                        format!("unknown joint type '{t}' (expected revolute, continuous, prismatic or fixed)"),
                    ));
                }
            }
            for role in ["parent", "child"] {
                let link = n.children().find(|c| c.has_tag_name(role)).and_then(|c| c.attribute("link"));
                if link.is_none() {
                    return Err(Error::invalid(path, w(), format!("missing <{role} link=\"...\"/>")));
                }
            }
            let kind = n.attribute("type").unwrap_or("");
            let limit = n.children().find(|c| c.has_tag_name("limit"));
            if matches!(kind, "revolute" | "prismatic") && limit.is_none() {
                return Err(Error::invalid(path, w(), format!("a {kind} joint needs a <limit> element")));
            }
            if let Some(l) = limit {
                let missing: String = ["effort", "velocity"]
                    .iter()
                    .filter(|a| l.attribute(**a).is_none())
                    .map(|a| format!(" {a}=\"0\""))
                    .collect();
                if !missing.is_empty() {
                    // Right after the tag's name: `<limit` + the attributes.
                    let at =
                        l.range().start + 1 + text[l.range().start + 1..].find(|c: char| !is_name_char(c)).unwrap_or(0);
                    edits.push((at, 0, missing));
                    no_rates.push(name.to_string());
                }
            }
        }
    }
    let mut commas = 0;
    for n in doc.descendants().filter(|n| n.is_element()) {
        for a in n.attributes() {
            if VECTOR_ATTRIBUTES.contains(&a.name()) && a.value().contains(',') {
                let r = a.range_value();
                // The raw text (entities and all) with each comma a space: only separators change.
                edits.push((r.start, r.len(), text[r.clone()].replace(',', " ")));
                commas += 1;
            }
        }
    }
    let mut warnings = Vec::new();
    if !no_rates.is_empty() {
        warnings.push(format!(
            "{}: <limit> without effort/velocity on {} joint(s), read as 0 (mpao uses neither): {}",
            path.display(),
            no_rates.len(),
            names_list(&no_rates)
        ));
    }
    if commas > 0 {
        warnings.push(format!("{}: {commas} vector attribute(s) written with commas, read as spaces", path.display()));
    }
    if edits.is_empty() {
        return Ok((text.to_string(), warnings));
    }
    // One pass over the text (replacing in place would move the rest of it once per edit).
    edits.sort_by_key(|e| e.0);
    let mut out = String::with_capacity(text.len() + edits.iter().map(|e| e.2.len()).sum::<usize>());
    let mut from = 0;
    for (at, len, with) in edits {
        out.push_str(&text[from..at]);
        out.push_str(&with);
        from = at + len;
    }
    out.push_str(&text[from..]);
    Ok((out, warnings))
}

fn is_name_char(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | ':')
}

struct MeshLoader<'a> {
    path: &'a Path,
    dir: &'a Path,
    opts: &'a LoadOptions,
    cache: HashMap<PathBuf, Arc<TriMesh>>,
    warnings: Vec<String>,
    skipped: Vec<(String, String)>,
}

impl MeshLoader<'_> {
    /// `shape`, where a mesh that cannot be found or read is skipped (and named) when the
    /// options say so.
    fn shape_or_skip(&mut self, what: &str, g: &urdf_rs::Geometry, required: bool) -> Result<Option<Shape>> {
        match self.shape(what, g, required) {
            Err(e) if self.opts.skip_unreadable_meshes && matches!(g, urdf_rs::Geometry::Mesh { .. }) => {
                self.skipped.push((what.to_string(), e.to_string()));
                Ok(None)
            }
            r => r,
        }
    }

    fn shape(&mut self, what: &str, g: &urdf_rs::Geometry, required: bool) -> Result<Option<Shape>> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(Error::invalid(
                    self.path,
                    format!("{what} geometry"),
                    format!("{name} must be positive and finite, got {v}"),
                ))
            }
        };
        Ok(Some(match g {
            urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: positive("radius", *radius)? },
            urdf_rs::Geometry::Box { size } => {
                let s = [
                    positive("box size x", size[0])?,
                    positive("box size y", size[1])?,
                    positive("box size z", size[2])?,
                ];
                Shape::Cuboid { half_extents: Vector3::new(s[0], s[1], s[2]) / 2.0 }
            }
            urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                radius: positive("radius", *radius)?,
                half_length: positive("length", *length)? / 2.0,
            },
            urdf_rs::Geometry::Capsule { radius, length } => {
                let r = positive("radius", *radius)?;
                let l = if *length == 0.0 { 0.0 } else { positive("length", *length)? };
                Shape::Capsule { a: Point3::new(0.0, 0.0, -l / 2.0), b: Point3::new(0.0, 0.0, l / 2.0), radius: r }
            }
            urdf_rs::Geometry::Mesh { filename, scale } => {
                let file = self.resolve(what, filename)?;
                let gltf = matches!(
                    file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref(),
                    Some("glb" | "gltf")
                );
                if !gltf && !mesh::is_supported(&file) {
                    if required {
                        return Err(Error::invalid(
                            self.path,
                            format!("{what} mesh"),
                            format!("'{filename}': only STL, OBJ, COLLADA and glTF collision meshes are supported"),
                        ));
                    }
                    self.warnings.push(format!(
                        "{}: {what}: visual mesh '{filename}' skipped (only STL, OBJ, COLLADA and glTF are read)",
                        self.path.display()
                    ));
                    return Ok(None);
                }
                let s = scale.map(|s| s.0).unwrap_or([1.0; 3]);
                if !finite(&s) || s.contains(&0.0) {
                    return Err(Error::invalid(self.path, format!("{what} mesh"), format!("bad scale {s:?}")));
                }
                let key = file.clone();
                let base = match self.cache.get(&key) {
                    Some(m) => m.clone(),
                    None => {
                        let loaded = if gltf {
                            let up = if self.opts.gltf_keep_axes { Up::Z } else { Up::Y };
                            load_scene_mesh(&file, up)
                        } else {
                            mesh::load_mesh(&file)
                        };
                        let (m, _) = loaded.map_err(|e| {
                            Error::invalid(self.path, format!("{what} mesh '{filename}'"), e.to_string())
                        })?;
                        let m = Arc::new(m);
                        self.cache.insert(key, m.clone());
                        m
                    }
                };
                let mesh = if s == [1.0; 3] { base } else { Arc::new((*base).clone().scaled(s)) };
                Shape::Mesh { mesh, source: file.display().to_string() }
            }
        }))
    }

    fn resolve(&self, what: &str, filename: &str) -> Result<PathBuf> {
        let err = |msg: String| Error::invalid(self.path, format!("{what} mesh"), msg);
        let file = if let Some(rest) = filename.strip_prefix("package://") {
            let (pkg, sub) = rest.split_once('/').unwrap_or((rest, ""));
            let root = self.opts.package_path.find_package(pkg).or_else(|| {
                // Fall back to an ancestor of the URDF named like the package (a package's own
                // URDF usually lives inside it).
                self.dir.ancestors().find(|a| a.file_name().is_some_and(|n| n == pkg)).map(Path::to_path_buf)
            });
            match root {
                Some(r) => r.join(sub),
                None => {
                    return Err(err(format!(
                        "'{filename}': package '{pkg}' not found (searched --package-path and ROS_PACKAGE_PATH: {})",
                        if self.opts.package_path.dirs.is_empty() {
                            "none given".to_string()
                        } else {
                            self.opts
                                .package_path
                                .dirs
                                .iter()
                                .map(|d| d.display().to_string())
                                .collect::<Vec<_>>()
                                .join(", ")
                        }
                    )));
                }
            }
        } else if let Some(abs) = filename.strip_prefix("file://") {
            PathBuf::from(abs)
        } else {
            let p = Path::new(filename);
            if p.is_absolute() { p.to_path_buf() } else { self.dir.join(p) }
        };
        if !file.is_file() {
            return Err(err(format!("'{filename}': file not found ({})", file.display())));
        }
        Ok(file)
    }
}

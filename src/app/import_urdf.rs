//! `mpao import-urdf`: an articulated environment described as URDF (a lab kitchen, a
//! simulator export) → a one-scene `mpao.dataset` every command reads: the scene at the joints'
//! zero positions, one `mpao.object` (v2, with the part's own meshes) per movable joint whose
//! moving links carry a handle, and `import.json` listing what was imported and everything left
//! out with its reason.

use mpao::args::Floats;
use mpao::environment::Size;
use mpao::importer::{Outcome, Request, import_path};
use mpao::io::write_json;
use mpao::math::Pose;
use mpao::split::Split;
use mpao::{Error, Result};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use mpao::importer::DEFAULT_HANDLE_PATTERN;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The environment's URDF (xacro expanded), or a PartNet-Mobility object folder (with its
    /// mobility.urdf, semantics.txt, mobility_v2.json, meta.json).
    urdf: PathBuf,
    /// Directory searched for package://NAME/... (repeatable; ROS_PACKAGE_PATH is searched after).
    #[arg(long = "package-path", value_name = "DIR")]
    package_path: Vec<PathBuf>,
    /// The link placed at --pose (default: the URDF's root).
    #[arg(long)]
    base_link: Option<String>,
    /// Where the base link stands (a PartNet-Mobility object: its bottom centre): x,y,z (m)
    /// and yaw (rad) about z.
    #[arg(long, value_name = "X,Y,Z,YAW", allow_hyphen_values = true)]
    pose: Option<Floats>,
    /// Links and visual elements whose name matches this regular expression are handles.
    #[arg(long, default_value = DEFAULT_HANDLE_PATTERN)]
    handle_pattern: String,
    /// World metres per URDF unit (default: 1, or for a PartNet-Mobility object the typical
    /// height of its category, see --height).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "height")]
    scale: Option<f64>,
    /// Scale the object so that it stands this tall (m).
    #[arg(long, allow_hyphen_values = true)]
    height: Option<f64>,
    /// Leave out doors, drawers and lids that have no handle, instead of giving them a
    /// synthesized interaction point (the middle of the face's free edge).
    #[arg(long)]
    no_synthesized_handles: bool,
    /// Take glTF link meshes' coordinates as they are (default: glTF's y up turned to z up).
    #[arg(long)]
    gltf_keep_axes: bool,
    /// Scene name (default: the URDF's robot name; a PartNet-Mobility folder: partnet_<folder>).
    #[arg(long)]
    name: Option<String>,
    /// The split the scene is put in (an imported environment is usually evaluated, not trained on).
    #[arg(long, value_enum, default_value = "test")]
    split: Split,
    #[arg(long)]
    out: PathBuf,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        if self.handle_pattern.is_empty() {
            return Err(Error::flag("--handle-pattern: give a pattern (an empty one matches every link)"));
        }
        let handle = regex::Regex::new(&self.handle_pattern)
            .map_err(|e| Error::flag(format!("--handle-pattern '{}': {e}", self.handle_pattern)))?;
        let pose = match self.pose.map(|p| p.0) {
            None => None,
            Some(v) if v.len() == 4 => Some(Pose::from_parts(
                nalgebra::Translation3::new(v[0], v[1], v[2]),
                nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), v[3]),
            )),
            Some(v) => return Err(Error::flag(format!("--pose: expected x,y,z,yaw (4 values), got {}", v.len()))),
        };
        for (flag, v) in [("--scale", self.scale), ("--height", self.height)] {
            if let Some(x) = v
                && !(x.is_finite() && x > 0.0)
            {
                return Err(Error::flag(format!("{flag} {x}: must be a positive number")));
            }
        }
        if let Some(n) = &self.name
            && (n.is_empty() || n.contains(['/', '\\']))
        {
            return Err(Error::flag(format!("--name '{n}': a scene name is a plain file name")));
        }
        let size = match (self.scale, self.height) {
            (Some(s), _) => Some(Size::Scale(s)),
            (_, Some(h)) => Some(Size::Height(h)),
            _ => None,
        };
        let request = Request {
            path: self.urdf,
            package_paths: self.package_path,
            base_link: self.base_link,
            pose,
            handle,
            size,
            synthesize_handles: !self.no_synthesized_handles,
            gltf_keep_axes: self.gltf_keep_axes,
            name: self.name,
        };
        Ok(Config { request, split: self.split, out: self.out })
    }
}

/// What to import (the library's request) and where the dataset goes.
pub struct Config {
    pub request: Request,
    pub split: Split,
    pub out: PathBuf,
}

pub fn run(c: &Config) -> Result<i32> {
    let t = Instant::now();
    let Outcome { urdf, is_partnet, semantics, category, scene, loaded, imported, scale_source, warnings } =
        import_path(&c.request)?;
    let model = &loaded.model;
    let objects: Vec<_> = imported.objects.iter().map(|o| o.object.clone()).collect();
    let mut by_reason: BTreeMap<&str, usize> = BTreeMap::new();
    let mut by_label: BTreeMap<&str, usize> = BTreeMap::new();
    for s in &imported.skipped {
        *by_reason.entry(s.reason.name()).or_default() += 1;
        if let Some(l) = &s.label {
            *by_label.entry(l.as_str()).or_default() += 1;
        }
    }
    let mut by_type: BTreeMap<&str, usize> = BTreeMap::new();
    let mut imported_by_label: BTreeMap<&str, usize> = BTreeMap::new();
    for o in &imported.objects {
        *by_type.entry(o.object.articulation.family().name()).or_default() += 1;
        if let Some(l) = &o.label {
            *imported_by_label.entry(l.as_str()).or_default() += 1;
        }
    }
    let report = json!({
        "format": "mpao.urdf_import", "version": 2,
        "urdf": urdf, "source": if is_partnet { "partnet_mobility" } else { "urdf" },
        "scene": scene, "split": c.split, "base_link": c.request.base_link,
        "handle_pattern": c.request.handle.as_str(),
        "semantics": semantics.as_ref().map(|s| s.source.clone()),
        "model_cat": category,
        "scale": imported.scale, "scale_source": scale_source,
        "urdf_to_world": imported.urdf_to_world,
        "extent": imported.extent,
        "links": model.links.len(), "joints": model.joints.len(),
        "movable_joints": model.joints.iter().filter(|j| j.kind.is_movable()).count(),
        "handle_links": imported.handle_links,
        "links_without_geometry": imported.links_without_geometry,
        "scene_triangles": imported.scene.triangles.len(),
        "imported": imported.objects.iter().map(|o| json!({
            "id": o.object.id, "joint": o.joint, "handle_link": o.handle_link,
            "handle_visual": o.handle_visual, "label": o.label,
            "articulation": o.object.articulation, "category": o.object.category,
            "range": o.object.range, "direction": o.sign,
            "handle": o.object.handle.kind, "synthesized_handle": o.object.handle.synthesized,
            "size": [o.object.width(), o.object.height()],
            "part_triangles": o.object.part.as_ref().map(|p| p.body.triangles.len()),
        })).collect::<Vec<_>>(),
        "objects_per_type": by_type,
        "imported_per_label": imported_by_label,
        "skipped": imported.skipped,
        "skipped_per_reason": by_reason,
        "skipped_per_label": by_label,
        "unreadable_meshes": loaded.skipped.iter().map(|(what, why)| json!({"element": what, "problem": why})).collect::<Vec<_>>(),
        "warnings": warnings,
    });
    std::fs::create_dir_all(&c.out).map_err(|e| Error::io(&c.out, e))?;
    write_json(&c.out.join("import.json"), &report)?;
    for (what, why) in &loaded.skipped {
        eprintln!("warning: {what}: left out: {why}");
    }
    for w in warnings.iter().filter(|w| !loaded.warnings.contains(w)) {
        eprintln!("warning: {w}");
    }
    if objects.is_empty() {
        let why = if imported.handle_links == 0 && !c.request.synthesize_handles {
            format!("no link matches --handle-pattern '{}'", c.request.handle.as_str())
        } else {
            format!("every movable joint was left out ({by_reason:?})")
        };
        eprintln!("error: {}: nothing importable: {why}; see {}", urdf.display(), c.out.join("import.json").display());
        return Ok(1);
    }
    let generator = format!("mpao import-urdf {}", c.request.path.display());
    mpao::io::dataset::write_scene_with_parts(&c.out, &scene, c.split, &imported.scene, &objects, &generator)?;
    let e = imported.extent;
    println!(
        "{}: {} links, {} movable joints: {} objects imported ({}), {} left out ({}); {:.2} × {:.2} × {:.2} m (scale {:.4}), {} scene triangles -> {} in {:.1} s",
        urdf.display(),
        model.links.len(),
        model.joints.iter().filter(|j| j.kind.is_movable()).count(),
        objects.len(),
        by_type.iter().map(|(k, v)| format!("{v} {k}")).collect::<Vec<_>>().join(", "),
        imported.skipped.len(),
        by_reason.iter().map(|(k, v)| format!("{v} {k}")).collect::<Vec<_>>().join(", "),
        e[0],
        e[1],
        e[2],
        imported.scale,
        imported.scene.triangles.len(),
        c.out.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(0)
}

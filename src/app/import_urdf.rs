//! `mpao import-urdf`: an articulated environment described as URDF (a lab kitchen, a
//! simulator export) → a one-scene `mpao.dataset` every command reads: the scene at the joints'
//! zero positions, one `mpao.object` (v2, with the part's own meshes) per movable joint whose
//! moving links carry a handle, and `import.json` listing what was imported and everything left
//! out with its reason.

use mpao::args::Floats;
use mpao::environment::{ImportOptions, import};
use mpao::io::urdf::{LoadOptions, PackagePath, load_urdf_file};
use mpao::io::write_json;
use mpao::math::Pose;
use mpao::split::Split;
use mpao::{Error, Result};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

/// Handle links by default: names containing "handle", any case.
pub const DEFAULT_HANDLE_PATTERN: &str = "(?i)handle";

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The environment's URDF (xacro expanded).
    urdf: PathBuf,
    /// Directory searched for package://NAME/... (repeatable; ROS_PACKAGE_PATH is searched after).
    #[arg(long = "package-path", value_name = "DIR")]
    package_path: Vec<PathBuf>,
    /// The link placed at --pose (default: the URDF's root).
    #[arg(long)]
    base_link: Option<String>,
    /// Where the base link stands: x,y,z (m) and yaw (rad) about z.
    #[arg(long, value_name = "X,Y,Z,YAW", allow_hyphen_values = true)]
    pose: Option<Floats>,
    /// Links whose name matches this regular expression are handles.
    #[arg(long, default_value = DEFAULT_HANDLE_PATTERN)]
    handle_pattern: String,
    /// Scene name (default: the URDF's robot name).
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
            None => Pose::identity(),
            Some(v) if v.len() == 4 => Pose::from_parts(
                nalgebra::Translation3::new(v[0], v[1], v[2]),
                nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), v[3]),
            ),
            Some(v) => return Err(Error::flag(format!("--pose: expected x,y,z,yaw (4 values), got {}", v.len()))),
        };
        if let Some(n) = &self.name
            && (n.is_empty() || n.contains(['/', '\\']))
        {
            return Err(Error::flag(format!("--name '{n}': a scene name is a plain file name")));
        }
        Ok(Config {
            urdf: self.urdf,
            package_paths: self.package_path,
            base_link: self.base_link,
            pose,
            handle,
            name: self.name,
            split: self.split,
            out: self.out,
        })
    }
}

pub struct Config {
    pub urdf: PathBuf,
    pub package_paths: Vec<PathBuf>,
    pub base_link: Option<String>,
    pub pose: Pose,
    pub handle: regex::Regex,
    pub name: Option<String>,
    pub split: Split,
    pub out: PathBuf,
}

pub fn run(c: &Config) -> Result<i32> {
    let t = Instant::now();
    // Collision geometry, visual meshes where a link has no collision element; a mesh that
    // cannot be read is named in import.json, the rest imported.
    let opts = LoadOptions {
        package_path: PackagePath::from_env(&c.package_paths),
        visual_meshes: false,
        visuals_without_collision: true,
        skip_unreadable_meshes: true,
    };
    let loaded = load_urdf_file(&c.urdf, &opts)?;
    let model = &loaded.model;
    let scene = c.name.clone().unwrap_or_else(|| sanitize(&model.name));
    let io =
        ImportOptions { scene: scene.clone(), handle: c.handle.clone(), base_link: c.base_link.clone(), pose: c.pose };
    let imported = import(model, &io).map_err(Error::flag)?;
    let objects: Vec<_> = imported.objects.iter().map(|o| o.object.clone()).collect();
    let mut by_reason: BTreeMap<&str, usize> = BTreeMap::new();
    for s in &imported.skipped {
        *by_reason.entry(s.reason.name()).or_default() += 1;
    }
    let mut by_type: BTreeMap<&str, usize> = BTreeMap::new();
    for o in &objects {
        *by_type.entry(o.articulation.family().name()).or_default() += 1;
    }
    let report = json!({
        "format": "mpao.urdf_import", "version": 1,
        "urdf": c.urdf, "scene": scene, "split": c.split, "base_link": c.base_link,
        "handle_pattern": c.handle.as_str(),
        "links": model.links.len(), "joints": model.joints.len(),
        "movable_joints": model.joints.iter().filter(|j| j.kind.is_movable()).count(),
        "handle_links": imported.handle_links,
        "links_without_geometry": imported.links_without_geometry,
        "scene_triangles": imported.scene.triangles.len(),
        "imported": imported.objects.iter().map(|o| json!({
            "id": o.object.id, "joint": o.joint, "handle_link": o.handle_link,
            "articulation": o.object.articulation, "category": o.object.category,
            "range": o.object.range, "direction": o.sign,
            "handle": o.object.handle.kind, "part_triangles": o.object.part.as_ref().map(|p| p.body.triangles.len()),
        })).collect::<Vec<_>>(),
        "objects_per_type": by_type,
        "skipped": imported.skipped,
        "skipped_per_reason": by_reason,
        "unreadable_meshes": loaded.skipped.iter().map(|(what, why)| json!({"element": what, "problem": why})).collect::<Vec<_>>(),
        "warnings": loaded.warnings,
    });
    std::fs::create_dir_all(&c.out).map_err(|e| Error::io(&c.out, e))?;
    write_json(&c.out.join("import.json"), &report)?;
    for (what, why) in &loaded.skipped {
        eprintln!("warning: {what}: left out: {why}");
    }
    if objects.is_empty() {
        let why = if imported.handle_links == 0 {
            format!("no link matches --handle-pattern '{}'", c.handle.as_str())
        } else {
            format!("every movable joint was left out ({by_reason:?})")
        };
        eprintln!(
            "error: {}: nothing importable: {why}; see {}",
            c.urdf.display(),
            c.out.join("import.json").display()
        );
        return Ok(1);
    }
    let generator = format!("mpao import-urdf {}", c.urdf.display());
    mpao::io::dataset::write_scene_with_parts(&c.out, &scene, c.split, &imported.scene, &objects, &generator)?;
    println!(
        "{}: {} links, {} movable joints: {} objects imported ({}), {} left out ({}); {} scene triangles -> {} in {:.1} s",
        c.urdf.display(),
        model.links.len(),
        model.joints.iter().filter(|j| j.kind.is_movable()).count(),
        objects.len(),
        by_type.iter().map(|(k, v)| format!("{v} {k}")).collect::<Vec<_>>().join(", "),
        imported.skipped.len(),
        by_reason.iter().map(|(k, v)| format!("{v} {k}")).collect::<Vec<_>>().join(", "),
        imported.scene.triangles.len(),
        c.out.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(0)
}

/// A robot name as a scene (folder) name.
fn sanitize(name: &str) -> String {
    let s: String =
        name.chars().map(|ch| if ch.is_ascii_alphanumeric() || ch == '_' || ch == '-' { ch } else { '_' }).collect();
    if s.is_empty() { "environment".into() } else { s }
}

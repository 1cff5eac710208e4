//! An articulated environment's files → imported scene and objects: a URDF, or a
//! PartNet-Mobility folder with its semantic files, loaded (`io::urdf`, `io::partnet`), sized
//! and imported (`environment`). What `import-urdf` reports and what `generate --objects`
//! places in kitchens.

use crate::environment::{ImportOptions, Imported, Semantics, Size, file_safe, import, typical_height};
use crate::error::{Error, Result};
use crate::io::partnet;
use crate::io::reports::{ImportReport, ImportedPart, UnreadableMesh};
use crate::io::urdf::{LoadOptions, LoadedRobot, PackagePath, load_urdf_file};
use crate::math::Pose;
use std::path::{Path, PathBuf};

/// Handles by default: links, or visual elements, whose name contains one of these words.
pub const DEFAULT_HANDLE_PATTERN: &str = "(?i)handle|knob|nob|pull";

/// What to import and how.
#[derive(Debug, Clone)]
pub struct Request {
    /// The URDF, or a PartNet-Mobility folder.
    pub path: PathBuf,
    pub package_paths: Vec<PathBuf>,
    pub base_link: Option<String>,
    /// Where the base link stands (a PartNet-Mobility object: its bottom centre).
    pub pose: Option<Pose>,
    pub handle: regex::Regex,
    /// None: the file's own units, or a PartNet-Mobility object's typical height.
    pub size: Option<Size>,
    pub synthesize_handles: bool,
    pub gltf_keep_axes: bool,
    /// Scene name (default: the robot's name; a PartNet-Mobility folder: `partnet_<folder>`).
    pub name: Option<String>,
    /// Given up with `Error::TimedOut` once this much time has passed since the start.
    pub time_limit: Option<std::time::Duration>,
}

impl Request {
    /// The defaults for `path`: handles by the default pattern, synthesized where missing.
    pub fn new(path: &Path) -> Self {
        Request {
            path: path.to_path_buf(),
            package_paths: Vec::new(),
            base_link: None,
            pose: None,
            handle: regex::Regex::new(DEFAULT_HANDLE_PATTERN).expect("the default pattern is valid"),
            size: None,
            synthesize_handles: true,
            gltf_keep_axes: false,
            name: None,
            time_limit: None,
        }
    }
}

/// An import and where it came from.
#[derive(Debug)]
pub struct Outcome {
    /// The URDF read (a folder's `mobility.urdf`).
    pub urdf: PathBuf,
    pub is_partnet: bool,
    pub semantics: Option<Semantics>,
    /// `meta.json`'s `model_cat`.
    pub category: Option<String>,
    pub scene: String,
    pub loaded: LoadedRobot,
    pub imported: Imported,
    /// Where the scale came from, in words.
    pub scale_source: String,
    /// Everything noticed but not fatal: the loader's, the semantic files', the importer's.
    pub warnings: Vec<String>,
}

/// Loads and imports `r.path`. Errors name the file.
pub fn import_path(r: &Request) -> Result<Outcome> {
    let urdf = partnet::urdf_of(&r.path)?;
    let is_partnet = partnet::is_partnet(&urdf);
    let info = if is_partnet { partnet::read_info(&urdf)? } else { Default::default() };
    // Collision geometry, visual meshes where a link has no collision element and handle
    // visuals; a mesh that cannot be read is named in the outcome, the rest imported.
    let opts = LoadOptions {
        package_path: PackagePath::from_env(&r.package_paths),
        visual_meshes: false,
        visuals_without_collision: true,
        skip_unreadable_meshes: true,
        visual_names: Some(r.handle.clone()),
        gltf_keep_axes: r.gltf_keep_axes,
        // Checked while loading, which dominates; the assembly after it is linear in links
        // and triangles.
        deadline: r.time_limit.map(crate::error::Deadline::after),
    };
    let loaded = load_urdf_file(&urdf, &opts)?;
    let folder = urdf
        .parent()
        .and_then(|d| d.canonicalize().ok())
        .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()));
    let scene = r.name.clone().unwrap_or_else(|| match (is_partnet, &folder) {
        (true, Some(f)) => file_safe(&format!("partnet_{f}")),
        _ => file_safe(&loaded.model.name),
    });
    let mut warnings = loaded.warnings.clone();
    warnings.extend(info.notes.iter().cloned());
    // A PartNet-Mobility object is normalized: its category's typical height makes it real-size.
    let (size, scale_source) = match (r.size, &info.category) {
        (Some(Size::Scale(s)), _) => (Size::Scale(s), format!("--scale {s}")),
        (Some(Size::Height(h)), _) => (Size::Height(h), format!("--height {h}")),
        (None, Some(cat)) if is_partnet => match typical_height(cat) {
            Some(h) => (Size::Height(h), format!("typical height of {cat} ({h} m, docs/formats.md)")),
            None => {
                warnings.push(format!(
                    "{}: category '{cat}' is not in the size table: scale 1 (the file's own units); give --height or --scale",
                    urdf.display()
                ));
                (Size::Scale(1.0), format!("scale 1: category '{cat}' not in the size table"))
            }
        },
        (None, None) if is_partnet => {
            warnings.push(format!(
                "{}: no category (meta.json): scale 1 (the file's own units); give --height or --scale",
                urdf.display()
            ));
            (Size::Scale(1.0), "scale 1: no category".to_string())
        }
        _ => (Size::Scale(1.0), "the file's own units".to_string()),
    };
    let mut io = ImportOptions::new(&scene, r.handle.clone());
    io.base_link = r.base_link.clone();
    io.pose = r.pose.unwrap_or_else(Pose::identity);
    io.size = size;
    io.on_floor = is_partnet;
    io.semantics = info.semantics.clone();
    io.synthesize_handles = r.synthesize_handles;
    io.category_hint = info.category.clone();
    let imported = import(&loaded.model, &io).map_err(|e| Error::invalid(&urdf, "import", e))?;
    warnings.extend(imported.warnings.iter().cloned());
    Ok(Outcome {
        urdf,
        is_partnet,
        semantics: info.semantics,
        category: info.category,
        scene,
        loaded,
        imported,
        scale_source,
        warnings,
    })
}

/// The `mpao.urdf_import` report of an import `o` of `r` into `split`.
pub fn report(o: &Outcome, r: &Request, split: crate::split::Split) -> ImportReport {
    use std::collections::BTreeMap;
    let (model, imported) = (&o.loaded.model, &o.imported);
    let count = |names: &mut dyn Iterator<Item = String>| {
        let mut m: BTreeMap<String, usize> = BTreeMap::new();
        for n in names {
            *m.entry(n).or_default() += 1;
        }
        m
    };
    ImportReport {
        urdf: o.urdf.display().to_string(),
        source: if o.is_partnet { "partnet_mobility" } else { "urdf" }.into(),
        scene: o.scene.clone(),
        split,
        base_link: r.base_link.clone(),
        handle_pattern: r.handle.as_str().to_string(),
        semantics: o.semantics.as_ref().map(|s| s.source.clone()),
        model_cat: o.category.clone(),
        scale: imported.scale,
        scale_source: o.scale_source.clone(),
        urdf_to_world: imported.urdf_to_world,
        extent: imported.extent,
        links: model.links.len(),
        joints: model.joints.len(),
        movable_joints: model.joints.iter().filter(|j| j.kind.is_movable()).count(),
        handle_links: imported.handle_links,
        links_without_geometry: imported.links_without_geometry,
        scene_triangles: imported.scene.triangles.len(),
        imported: imported
            .objects
            .iter()
            .map(|p| ImportedPart {
                id: p.object.id.clone(),
                joint: p.joint.clone(),
                handle_link: p.handle_link.clone(),
                handle_visual: p.handle_visual.clone(),
                label: p.label.clone(),
                articulation: p.object.articulation,
                category: p.object.category,
                range: p.object.range,
                direction: p.sign,
                handle: p.object.handle.kind,
                synthesized_handle: p.object.handle.synthesized,
                size: [p.object.width(), p.object.height()],
                part_triangles: p.object.part.as_ref().map(|g| g.body.triangles.len()),
            })
            .collect(),
        objects_per_type: count(&mut imported.objects.iter().map(|p| p.object.articulation.family().name().into())),
        imported_per_label: count(&mut imported.objects.iter().filter_map(|p| p.label.clone())),
        skipped: imported.skipped.clone(),
        skipped_per_reason: count(&mut imported.skipped.iter().map(|s| s.reason.name().into())),
        skipped_per_label: count(&mut imported.skipped.iter().filter_map(|s| s.label.clone())),
        unreadable_meshes: o
            .loaded
            .skipped
            .iter()
            .map(|(element, problem)| UnreadableMesh { element: element.clone(), problem: problem.clone() })
            .collect(),
        warnings: o.warnings.clone(),
    }
}

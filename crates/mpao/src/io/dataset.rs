//! Datasets on disk (format `mpao.dataset` v1, docs/formats.md): one folder per scene with
//! `scene.obj` + `scene.mtl` and `objects/*.json`, and `dataset.json` listing scenes, splits and
//! objects. Writing goes through temp files and renames, so a crash never leaves a half file.

use crate::error::{Error, Result};
use crate::generate::{GeneratedScene, RoomKind};
use crate::geometry::TriMesh;
use crate::io::object::to_file;
use crate::io::write_atomic;
pub use crate::split::{Split, Splits};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub const FORMAT: &str = "mpao.dataset";
pub const VERSION: u32 = 1;
pub const MANIFEST: &str = "dataset.json";

impl crate::io::format::Format for Manifest {
    const NAME: &'static str = FORMAT;
    const VERSION: u32 = VERSION;
    const HEADER_IN_TYPE: bool = true;
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: String,
    pub version: u32,
    /// How it was made, e.g. "mpao generate --scenes 4 --seed 7".
    #[serde(default)]
    pub generator: String,
    pub scenes: Vec<SceneEntry>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SceneEntry {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<RoomKind>,
    pub split: Split,
    /// Paths relative to the manifest's folder.
    pub mesh: String,
    /// Up axis of the mesh file when it is not z (`y`: HM3D / Habitat scenes imported by
    /// `mpao import-scale`); commands read it instead of their `--up`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up: Option<crate::io::scene_mesh::Up>,
    pub objects: Vec<String>,
    /// Which objects are real ones placed in the generated room (`generate --objects`): the
    /// object's id, the file or folder it was imported from, its joint there.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub real: Vec<crate::generate::real::RealEntry>,
}

impl Manifest {
    /// The scenes of `splits`, in manifest order.
    pub fn scenes_of(&self, splits: Splits) -> impl Iterator<Item = &SceneEntry> {
        self.scenes.iter().filter(move |s| splits.contains(s.split))
    }
}

pub fn load_manifest(dir_or_file: &Path) -> Result<(Manifest, PathBuf)> {
    let file = if dir_or_file.is_dir() { dir_or_file.join(MANIFEST) } else { dir_or_file.to_path_buf() };
    let m: Manifest = crate::io::format::read(&file)?;
    let root = file.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok((m, root))
}

/// OBJ text with one material per colour (MTL diffuse), 0.1 mm precision.
pub fn obj_text(mesh: &TriMesh, mtl_name: &str) -> (String, String) {
    let mut obj = String::with_capacity(mesh.positions.len() * 32 + mesh.triangles.len() * 24);
    let _ = writeln!(obj, "# written by mpao\nmtllib {mtl_name}");
    for p in &mesh.positions {
        let _ = writeln!(obj, "v {:.4} {:.4} {:.4}", p[0], p[1], p[2]);
    }
    let mut groups: BTreeMap<[u8; 3], Vec<usize>> = BTreeMap::new();
    for (i, t) in mesh.triangles.iter().enumerate() {
        let c = mesh.vertex_colors.as_ref().map(|c| c[t[0] as usize]).unwrap_or([180, 180, 180]);
        groups.entry(c).or_default().push(i);
    }
    let mut mtl = String::from("# written by mpao\n");
    for (c, tris) in &groups {
        let name = format!("c{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
        let _ = writeln!(
            mtl,
            "newmtl {name}\nKd {:.4} {:.4} {:.4}\n",
            c[0] as f32 / 255.0,
            c[1] as f32 / 255.0,
            c[2] as f32 / 255.0
        );
        let _ = writeln!(obj, "usemtl {name}");
        for &i in tris {
            let t = mesh.triangles[i];
            let _ = writeln!(obj, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
        }
    }
    (obj, mtl)
}

/// Writes scenes into `out` and the manifest (last, so a complete manifest means a complete
/// dataset).
pub fn write_dataset(out: &Path, scenes: &[GeneratedScene], generator: &str) -> Result<Manifest> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let n = scenes.len();
    let mut entries = Vec::new();
    for (i, s) in scenes.iter().enumerate() {
        let objects = write_scene(out, &s.name, &s.mesh, &s.objects)?;
        entries.push(SceneEntry {
            name: s.name.clone(),
            kind: Some(s.kind),
            split: crate::generate::split_of(i, n),
            mesh: format!("{}/scene.obj", s.name),
            up: None,
            objects,
            real: s.real.clone(),
        });
    }
    write_manifest(out, generator, entries)
}

/// The embedded dataset (`mpao generate` with the default scenes and seed, as the clone's
/// `assets/dataset`) on disk under `cache`, written there when missing: generated (a few tens of
/// ms) into a fresh folder, then kept under a name made from its content (`dataset-<hash>`), so a
/// build whose generator changed writes its own and processes racing to write it agree.
///
/// ```
/// let cache = tempfile::tempdir().unwrap();
/// let dir = mpao::io::dataset::embedded_dataset_in(cache.path()).unwrap();
/// let (manifest, _) = mpao::io::dataset::load_manifest(&dir).unwrap();
/// assert_eq!(manifest.scenes.len(), mpao::generate::DEFAULT_SCENES);
/// // A second call finds it there.
/// assert_eq!(mpao::io::dataset::embedded_dataset_in(cache.path()).unwrap(), dir);
/// ```
pub fn embedded_dataset_in(cache: &Path) -> Result<PathBuf> {
    use std::hash::Hasher;
    std::fs::create_dir_all(cache).map_err(|e| Error::io(cache, e))?;
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    let tmp = cache.join(format!(".dataset-{}-{nanos}.tmp", std::process::id()));
    let (scenes, how) = crate::generate::generate_dataset(
        crate::generate::DEFAULT_SCENES,
        crate::generate::DEFAULT_SEED,
        crate::generate::Variety::Classic,
    );
    let written = write_dataset(&tmp, &scenes, &how).and_then(|_| {
        // Every file, by relative path, in a fixed order.
        let mut h = std::hash::DefaultHasher::new();
        for f in &crate::io::files_below(&tmp) {
            h.write(f.strip_prefix(&tmp).unwrap_or(f).to_string_lossy().as_bytes());
            h.write(&std::fs::read(f).map_err(|e| Error::io(f, e))?);
        }
        Ok(cache.join(format!("dataset-{:016x}", h.finish())))
    });
    let dir = match written {
        Ok(dir) => dir,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    if dir.join(MANIFEST).is_file() {
        // This content is there already (an earlier call).
        let _ = std::fs::remove_dir_all(&tmp);
    } else if let Err(e) = std::fs::rename(&tmp, &dir) {
        let _ = std::fs::remove_dir_all(&tmp);
        // A racing process may have kept the same content first.
        if !dir.join(MANIFEST).is_file() {
            return Err(Error::io(&dir, e));
        }
    }
    Ok(dir)
}

/// Where mpao keeps files it makes for itself (the embedded dataset for `mpao.Dataset()`):
/// `$MPAO_CACHE_DIR`, else `$XDG_CACHE_HOME/mpao`, else `~/.cache/mpao`, else the temporary
/// folder's `mpao`.
pub fn default_cache_dir() -> PathBuf {
    let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    env("MPAO_CACHE_DIR")
        .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("mpao")))
        .or_else(|| env("HOME").map(|d| d.join(".cache/mpao")))
        .unwrap_or_else(|| std::env::temp_dir().join("mpao"))
}

/// One scene's files in `out`: `<name>/scene.obj` with its `scene.mtl`, and each object's file
/// `<name>/objects/<id>.json` — version 2 with its part's meshes beside it (`<id>.body.obj`,
/// `<id>.handle.obj`) when it has them. Returns the objects' paths relative to `out`.
fn write_scene(
    out: &Path,
    name: &str,
    mesh: &TriMesh,
    objects: &[crate::object::ArticulatedObject],
) -> Result<Vec<String>> {
    // Scene names and object ids become paths under `out`: plain file names only, so that no
    // name taken from an input file writes elsewhere.
    let plain = |s: &str| !s.is_empty() && s != "." && s != ".." && !s.contains(['/', '\\', '\0']) && s.len() <= 200;
    if !plain(name) {
        return Err(Error::invalid(out, format!("scene '{name}'"), "a scene name must be a plain file name"));
    }
    if let Some(o) = objects.iter().find(|o| !plain(&o.id)) {
        return Err(Error::invalid(out, format!("object '{}'", o.id), "an object id must be a plain file name"));
    }
    let dir = out.join(name);
    let objects_dir = dir.join("objects");
    std::fs::create_dir_all(&objects_dir).map_err(|e| Error::io(&dir, e))?;
    let (obj, mtl) = obj_text(mesh, "scene.mtl");
    write_atomic(&dir.join("scene.mtl"), mtl.as_bytes())?;
    write_atomic(&dir.join("scene.obj"), obj.as_bytes())?;
    let mut rels = Vec::new();
    for o in objects {
        let file = match &o.part {
            Some(p) => {
                let (body, handle) = (format!("{}.body.obj", o.id), format!("{}.handle.obj", o.id));
                write_atomic(&objects_dir.join(&body), plain_obj_text(&p.body).as_bytes())?;
                let with_handle = !p.handle.triangles.is_empty();
                if with_handle {
                    write_atomic(&objects_dir.join(&handle), plain_obj_text(&p.handle).as_bytes())?;
                }
                crate::io::object::to_file_with_part(o, &body, with_handle.then_some(handle.as_str()))
            }
            None => to_file(o),
        };
        let rel = format!("{name}/objects/{}.json", o.id);
        let text = serde_json::to_string_pretty(&file).expect("object json") + "\n";
        write_atomic(&out.join(&rel), text.as_bytes())?;
        rels.push(rel);
    }
    Ok(rels)
}

/// The manifest, written last: a complete manifest means a complete dataset.
pub fn write_manifest(out: &Path, generator: &str, scenes: Vec<SceneEntry>) -> Result<Manifest> {
    let m = Manifest { format: FORMAT.into(), version: VERSION, generator: generator.into(), scenes };
    let text = serde_json::to_string_pretty(&m).expect("manifest json") + "\n";
    write_atomic(&out.join(MANIFEST), text.as_bytes())?;
    Ok(m)
}

/// OBJ text of a mesh without materials, at the precision of `obj_text` (so a part's file and
/// the scene's share positions bit for bit when read back).
pub fn plain_obj_text(mesh: &TriMesh) -> String {
    let mut obj = String::with_capacity(mesh.positions.len() * 32 + mesh.triangles.len() * 24);
    let _ = writeln!(obj, "# written by mpao");
    for p in &mesh.positions {
        let _ = writeln!(obj, "v {:.4} {:.4} {:.4}", p[0], p[1], p[2]);
    }
    for t in &mesh.triangles {
        let _ = writeln!(obj, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    obj
}

/// One scene with its objects, each with its own part meshes beside its file (`mpao.object`
/// v2), as a one-scene dataset in `out`: `<scene>/scene.obj`, `<scene>/objects/<id>.json`,
/// `<id>.body.obj`, `<id>.handle.obj`, then the manifest (last: a complete manifest means a
/// complete dataset).
pub fn write_scene_with_parts(
    out: &Path,
    scene: &str,
    split: crate::split::Split,
    mesh: &TriMesh,
    objects: &[crate::object::ArticulatedObject],
    generator: &str,
) -> Result<Manifest> {
    let entry = write_scene_entry(out, scene, split, mesh, objects)?;
    write_manifest(out, generator, vec![entry])
}

/// One scene with its objects and their part meshes written into `out` (as
/// `write_scene_with_parts`), without the manifest: its entry, for a manifest of several.
pub fn write_scene_entry(
    out: &Path,
    scene: &str,
    split: crate::split::Split,
    mesh: &TriMesh,
    objects: &[crate::object::ArticulatedObject],
) -> Result<SceneEntry> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let objects = write_scene(out, scene, mesh, objects)?;
    Ok(SceneEntry {
        name: scene.to_string(),
        kind: None,
        split,
        mesh: format!("{scene}/scene.obj"),
        up: None,
        objects,
        real: Vec::new(),
    })
}

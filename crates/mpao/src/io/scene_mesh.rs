//! Scene mesh files → `TriMesh` in the z-up world frame: OBJ (with MTL colours) and STL through
//! `io::mesh`, and glTF 2.0 (`.glb`, or `.gltf` with external buffers) through the gltf crate,
//! with node transforms applied and each primitive's base colour as vertex colour. Real scans
//! (HM3D, Habitat) are y-up: `Up::Y` turns them to z-up, (x, y, z) → (x, −z, y).

use crate::error::{Error, Result};
use crate::geometry::TriMesh;
use crate::io::mesh::{self, MeshRepairs};
use nalgebra::{Matrix4, Point3};
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum Up {
    #[default]
    Z,
    Y,
}

impl std::str::FromStr for Up {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "z" | "Z" => Ok(Up::Z),
            "y" | "Y" => Ok(Up::Y),
            _ => Err(format!("'{s}': expected y or z")),
        }
    }
}

pub fn load_scene_mesh(path: &Path, up: Up) -> Result<(TriMesh, MeshRepairs)> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let (mut m, rep) = match ext.as_str() {
        "glb" | "gltf" => mesh::finish_checked(path, crate::guard::guarded(path, "glTF", || load_gltf(path))?)?,
        _ => mesh::load_mesh(path)?,
    };
    if up == Up::Y {
        for p in &mut m.positions {
            *p = [p[0], -p[2], p[1]];
        }
    }
    Ok((m, rep))
}

/// Required glTF extensions that only change how textures are stored: a scene's geometry reads
/// the same without them.
const TEXTURE_ONLY_EXTENSIONS: &[&str] =
    &["KHR_texture_basisu", "EXT_texture_webp", "EXT_texture_avif", "GOOGLE_texture_basis", "KHR_materials_unlit"];

fn load_gltf(path: &Path) -> Result<TriMesh> {
    let bad = |msg: String| Error::invalid(path, "gltf", msg);
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let gltf = match gltf::Gltf::from_slice(&bytes) {
        Ok(g) => g,
        // Scans (HM3D's `.basis.glb`) may require texture extensions the gltf crate does not
        // know; geometry is all mpao reads, so those are let through. Geometry extensions
        // (compressed or quantized vertices) are not: their positions would not be read.
        Err(gltf::Error::Validation(errs))
            if errs.iter().all(|(p, e)| {
                *e == gltf::json::validation::Error::Unsupported && p.as_str().starts_with("extensionsRequired")
            }) =>
        {
            let g =
                gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| bad(format!("malformed glTF: {e}")))?;
            let required = &g.document.as_json().extensions_required;
            if let Some(x) = required.iter().find(|x| !TEXTURE_ONLY_EXTENSIONS.contains(&x.as_str())) {
                return Err(bad(format!(
                    "requires the glTF extension {x}, which mpao cannot read (decompress the file first)"
                )));
            }
            g
        }
        Err(e) => return Err(bad(format!("malformed glTF: {e}"))),
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut buffers = Vec::new();
    for b in gltf.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| bad("GLB without its binary chunk".into()))?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                return Err(bad("embedded data: URIs are not supported; use .glb".into()));
            }
            gltf::buffer::Source::Uri(uri) => {
                let f = dir.join(uri);
                std::fs::read(&f).map_err(|e| Error::io(&f, e))?
            }
        };
        if data.len() < b.length() {
            return Err(bad(format!("buffer {} is truncated ({} of {} bytes)", b.index(), data.len(), b.length())));
        }
        buffers.push(data);
    }
    let mut out = TriMesh { vertex_colors: Some(Vec::new()), ..Default::default() };
    let scene = gltf.default_scene().or_else(|| gltf.scenes().next()).ok_or_else(|| bad("no scene".into()))?;
    let mut stack: Vec<(gltf::Node, Matrix4<f32>)> = scene.nodes().map(|n| (n, Matrix4::identity())).collect();
    // A glTF node has one parent at most; a node met twice would be a cycle (a hang) or shared
    // instancing that multiplies the scene, so each node is read once.
    let mut seen = vec![false; gltf.nodes().len()];
    let budget = crate::io::limits::mesh_triangles();
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut seen[node.index()], true) {
            return Err(bad(format!(
                "node {} appears twice in the scene's node tree (a cycle, or a node with two parents)",
                node.index()
            )));
        }
        let local = Matrix4::from(node.transform().matrix());
        let world = parent * local;
        if let Some(m) = node.mesh() {
            for prim in m.primitives() {
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    continue;
                }
                let reader = prim.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()));
                let Some(pos) = reader.read_positions() else { continue };
                let indices = reader.read_indices().map(|ix| ix.into_u32());
                // Counted before anything of the primitive is read.
                let added = indices.as_ref().map_or(pos.len(), |ix| ix.len()) / 3;
                if out.triangles.len() + added > budget {
                    return Err(crate::io::limits::too_many_triangles(path, out.triangles.len() + added));
                }
                let base = out.positions.len() as u32;
                let c = prim.material().pbr_metallic_roughness().base_color_factor();
                let rgb = [c[0], c[1], c[2]].map(|x| (linear_to_srgb(x) * 255.0).round() as u8);
                let mut count = 0u32;
                for p in pos {
                    let w = world.transform_point(&Point3::new(p[0], p[1], p[2]));
                    out.positions.push([w.x, w.y, w.z]);
                    out.vertex_colors.as_mut().unwrap().push(rgb);
                    count += 1;
                }
                match indices {
                    Some(ix) => {
                        let ix: Vec<u32> = ix.collect();
                        for t in ix.chunks_exact(3) {
                            if t.iter().any(|&i| i >= count) {
                                return Err(bad(format!("mesh {}: index out of range", m.index())));
                            }
                            out.triangles.push([t[0] + base, t[1] + base, t[2] + base]);
                        }
                    }
                    None => {
                        for k in 0..count / 3 {
                            out.triangles.push([base + 3 * k, base + 3 * k + 1, base + 3 * k + 2]);
                        }
                    }
                }
            }
        }
        for child in node.children() {
            stack.push((child, world));
        }
    }
    Ok(out)
}

fn linear_to_srgb(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.0031308 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 }
}

/// Loads a scene file and builds its collision structure.
///
/// ```
/// use mpao::io::scene_mesh::{Up, load_scene};
/// let kitchen = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/dataset/kitchen_000"));
/// let (scene, _repairs) = load_scene(&kitchen.join("scene.obj"), Up::Z).unwrap();
/// assert!(scene.mesh.triangles.len() > 1000);
/// let drawer = mpao::io::object::load_object(&kitchen.join("objects/kitchen_000_04_drawer.json")).unwrap();
/// assert_eq!(drawer.id, "kitchen_000_04_drawer");
/// // A file that is not there is an error naming it.
/// let e = load_scene(&kitchen.join("no_such_scene.obj"), Up::Z).err().unwrap();
/// assert!(e.to_string().contains("no_such_scene.obj"), "{e}");
/// ```
pub fn load_scene(path: &Path, up: Up) -> Result<(crate::scene::Scene, MeshRepairs)> {
    let (mesh, rep) = load_scene_mesh(path, up)?;
    let scene = crate::scene::Scene::new(mesh).map_err(|e| e.in_file(path))?;
    Ok((scene, rep))
}

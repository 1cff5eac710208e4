//! Mesh files → `TriMesh`: OBJ (tobj, MTL diffuse colours become vertex colours), STL (binary
//! and ASCII) and COLLADA `.dae` (both through mesh-loader, the loader of urdf-viz/openrr;
//! COLLADA's unit is applied, material diffuse colours become vertex colours). Bad input is an
//! error naming the file; degenerate triangles (repeated or collinear corners) are dropped and
//! counted, since scans contain many.

use crate::error::{Error, Result};
use crate::geometry::TriMesh;
use std::path::Path;

/// What loading repaired, for callers that report it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MeshRepairs {
    pub degenerate_triangles_dropped: usize,
}

/// Loads an OBJ, STL or COLLADA file by extension.
pub fn load_mesh(path: &Path) -> Result<(TriMesh, MeshRepairs)> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let mesh = match ext.as_str() {
        "obj" => crate::guard::guarded(path, "OBJ", || load_obj(path))?,
        "stl" | "dae" => load_with_mesh_loader(path, &ext)?,
        other => {
            return Err(Error::invalid(
                path,
                "mesh",
                format!("unsupported mesh format '.{other}' (supported: .obj, .stl, .dae)"),
            ));
        }
    };
    finish(path, mesh)
}

/// True when `load_mesh` can read files with this path's extension.
pub fn is_supported(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref(),
        Some("obj" | "stl" | "dae")
    )
}

fn load_obj(path: &Path) -> Result<TriMesh> {
    let opts = tobj::LoadOptions { single_index: true, triangulate: true, ignore_points: true, ignore_lines: true };
    let (models, materials) = match tobj::load_obj(path, &opts) {
        Ok(r) => r,
        Err(tobj::LoadError::OpenFileFailed) => {
            return Err(Error::io(
                path,
                std::fs::File::open(path).err().unwrap_or_else(|| std::io::Error::other("cannot open")),
            ));
        }
        Err(e) => return Err(Error::invalid(path, "obj", format!("malformed OBJ: {e}"))),
    };
    // A missing or broken MTL only loses colours.
    let materials = materials.unwrap_or_default();
    let any_color = models.iter().any(|m| !m.mesh.vertex_color.is_empty() || m.mesh.material_id.is_some());
    let mut parts = Parts::new(any_color);
    for m in &models {
        let mesh = &m.mesh;
        let nv = mesh.positions.len() / 3;
        let mat = mesh.material_id.and_then(|i| materials.get(i)).and_then(|m| m.diffuse).unwrap_or([0.7, 0.7, 0.7]);
        let color = |k: usize| {
            if mesh.vertex_color.len() == nv * 3 {
                [mesh.vertex_color[3 * k], mesh.vertex_color[3 * k + 1], mesh.vertex_color[3 * k + 2]]
            } else {
                mat
            }
        };
        let positions = mesh.positions.chunks_exact(3).map(|v| [v[0], v[1], v[2]]);
        let faces = mesh.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]);
        parts.add(path, &format!("object '{}'", m.name), positions, color, faces)?;
    }
    Ok(parts.finish())
}

/// Loads STL or COLLADA bytes (`ext` "stl" or "dae") named `path` in errors: meshes embedded in
/// the binary.
pub fn load_mesh_bytes(bytes: &[u8], path: &Path, ext: &str) -> Result<(TriMesh, MeshRepairs)> {
    finish(path, mesh_loader_slice(bytes, path, ext)?)
}

fn load_with_mesh_loader(path: &Path, ext: &str) -> Result<TriMesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    mesh_loader_slice(&bytes, path, ext)
}

fn mesh_loader_slice(bytes: &[u8], path: &Path, ext: &str) -> Result<TriMesh> {
    if ext == "dae" {
        check_collada(bytes, path)?;
    }
    crate::guard::guarded(path, &ext.to_ascii_uppercase(), || read_with_mesh_loader(bytes, path, ext))
}

fn read_with_mesh_loader(bytes: &[u8], path: &Path, ext: &str) -> Result<TriMesh> {
    let loader = mesh_loader::Loader::default();
    let scene = if ext == "stl" {
        loader.load_stl_from_slice(bytes, path)
    } else {
        loader.load_collada_from_slice(bytes, path)
    }
    .map_err(|e| Error::invalid(path, ext, format!("malformed {}: {e}", ext.to_ascii_uppercase())))?;
    // COLLADA materials are listed one per mesh; colours are kept only when some mesh has one.
    let per_mesh = scene.materials.len() == scene.meshes.len();
    let color_of = |i: usize| per_mesh.then(|| scene.materials[i].color.diffuse).flatten();
    let any_color = (0..scene.meshes.len()).any(|i| color_of(i).is_some() || !scene.meshes[i].colors[0].is_empty());
    let mut parts = Parts::new(any_color);
    for (mi, m) in scene.meshes.iter().enumerate() {
        let mat = color_of(mi).unwrap_or([0.7, 0.7, 0.7, 1.0]);
        let color = |k: usize| {
            let c = m.colors[0].get(k).copied().unwrap_or(mat);
            [c[0], c[1], c[2]]
        };
        parts.add(path, &format!("mesh '{}'", m.name), m.vertices.iter().copied(), color, m.faces.iter().copied())?;
    }
    Ok(parts.finish())
}

/// What mesh-loader's COLLADA reader would be asked to allocate, checked against the file first:
/// it reserves room for the `count` an array or primitive claims before reading its values (a
/// `<triangles count="4000000000">` asks for ~190 GB and aborts the process), and walks the
/// element tree recursively. A claim is refused when the text that should hold it is too short
/// (every value takes a character and a separator), and nesting past `limits::MAX_XML_DEPTH`.
fn check_collada(bytes: &[u8], path: &Path) -> Result<()> {
    let text = std::str::from_utf8(bytes).map_err(|e| Error::invalid(path, "dae", format!("not UTF-8 text: {e}")))?;
    let doc = crate::io::limits::parse_xml(text, path)?;
    let len = |t: Option<&str>| t.map_or(0, |t| t.trim().len()) as u64;
    for n in doc.descendants().filter(|n| n.is_element()) {
        let Some(count) = n.attribute("count").and_then(|c| c.trim().parse::<u64>().ok()) else { continue };
        let tag = n.tag_name().name();
        let kids = || n.children().filter(|c| c.is_element());
        // (values claimed, characters that hold them)
        let mut claims = Vec::new();
        if tag.ends_with("_array") {
            claims.push((count, len(n.text())));
        } else if matches!(
            tag,
            "triangles" | "lines" | "polylist" | "polygons" | "linestrips" | "tristrips" | "trifans"
        ) {
            let stride = 1 + kids()
                .filter(|c| c.has_tag_name("input"))
                .filter_map(|c| c.attribute("offset")?.trim().parse::<u64>().ok())
                .max()
                .unwrap_or(0);
            let p = kids().filter(|c| c.has_tag_name("p")).map(|c| len(c.text()) + 2).sum::<u64>();
            let vcount = kids().find(|c| c.has_tag_name("vcount")).and_then(|c| c.text());
            match tag {
                "triangles" => claims.push((count.saturating_mul(3 * stride), p)),
                "lines" => claims.push((count.saturating_mul(2 * stride), p)),
                "polylist" => {
                    let corners = vcount.unwrap_or("").split_whitespace().filter_map(|v| v.parse::<u64>().ok());
                    claims.push((count, len(vcount)));
                    claims.push((corners.fold(0, u64::saturating_add).saturating_mul(stride), p));
                }
                _ => claims.push((count, p)),
            }
        }
        if let Some((claimed, room)) = claims.into_iter().find(|&(claimed, room)| claimed > room / 2 + 1) {
            let line = doc.text_pos_at(n.range().start).row;
            return Err(Error::invalid(
                path,
                format!("line {line}: <{tag}>"),
                format!("count=\"{count}\" claims {claimed} values, more than its {room} characters of data can hold"),
            ));
        }
    }
    Ok(())
}

/// Parts of a file (OBJ models, COLLADA meshes) gathered into one mesh: positions appended,
/// faces re-indexed, per-vertex colours kept when any part has colour.
struct Parts {
    out: TriMesh,
    colors: Option<Vec<[u8; 3]>>,
}

impl Parts {
    fn new(any_color: bool) -> Self {
        Parts { out: TriMesh::default(), colors: any_color.then(Vec::new) }
    }

    /// `color(k)`: linear RGB in [0, 1] of the part's vertex k.
    fn add(
        &mut self,
        path: &Path,
        what: &str,
        positions: impl Iterator<Item = [f32; 3]>,
        color: impl Fn(usize) -> [f32; 3],
        faces: impl Iterator<Item = [u32; 3]>,
    ) -> Result<()> {
        let base = self.out.positions.len() as u32;
        self.out.positions.extend(positions);
        let nv = self.out.positions.len() - base as usize;
        if let Some(colors) = &mut self.colors {
            colors.extend((0..nv).map(|k| color(k).map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8)));
        }
        let budget = crate::io::limits::mesh_triangles();
        for f in faces {
            if f.iter().any(|&i| i as usize >= nv) {
                return Err(Error::invalid(path, what, "face index out of range"));
            }
            if self.out.triangles.len() >= budget {
                return Err(crate::io::limits::too_many_triangles(path, budget + 1));
            }
            self.out.triangles.push(f.map(|i| i + base));
        }
        Ok(())
    }

    fn finish(mut self) -> TriMesh {
        self.out.vertex_colors = self.colors;
        self.out
    }
}

/// Validation for meshes read elsewhere (glTF): the same checks as `load_mesh`.
pub fn finish_checked(path: &Path, mesh: TriMesh) -> Result<(TriMesh, MeshRepairs)> {
    finish(path, mesh)
}

/// Shared validation: finite coordinates, at least one usable triangle; drops degenerate ones.
fn finish(path: &Path, mut mesh: TriMesh) -> Result<(TriMesh, MeshRepairs)> {
    if let Some(i) = mesh.positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(Error::invalid(path, format!("vertex {}", i + 1), "coordinate is NaN or infinite"));
    }
    let before = mesh.triangles.len();
    let pos = &mesh.positions;
    mesh.triangles.retain(|t| !is_degenerate(pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]));
    let dropped = before - mesh.triangles.len();
    if mesh.triangles.is_empty() {
        let why = if before == 0 { "no triangles (empty or truncated file?)" } else { "every triangle is degenerate" };
        return Err(Error::invalid(path, "mesh", why));
    }
    Ok((mesh, MeshRepairs { degenerate_triangles_dropped: dropped }))
}

/// Zero-area triangle (within f32 precision relative to its size).
pub fn is_degenerate(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> bool {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let area2 = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let scale = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).max(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    // Written so that NaN areas count as degenerate.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let degenerate = !(area2 > 1e-7 * scale) || scale == 0.0;
    degenerate
}

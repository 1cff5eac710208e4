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
        "obj" => load_obj(path)?,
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
    let mut out = TriMesh::default();
    let any_color = models.iter().any(|m| !m.mesh.vertex_color.is_empty() || m.mesh.material_id.is_some());
    let mut colors: Vec<[u8; 3]> = Vec::new();
    for m in &models {
        let mesh = &m.mesh;
        let base = out.positions.len() as u32;
        let nv = mesh.positions.len() / 3;
        for v in mesh.positions.chunks_exact(3) {
            out.positions.push([v[0], v[1], v[2]]);
        }
        if any_color {
            let mat = mesh.material_id.and_then(|i| materials.get(i)).and_then(|m| m.diffuse);
            for k in 0..nv {
                let c = if mesh.vertex_color.len() == nv * 3 {
                    [mesh.vertex_color[3 * k], mesh.vertex_color[3 * k + 1], mesh.vertex_color[3 * k + 2]]
                } else {
                    mat.unwrap_or([0.7, 0.7, 0.7])
                };
                colors.push(c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8));
            }
        }
        for t in mesh.indices.chunks_exact(3) {
            if t.iter().any(|&i| i as usize >= nv) {
                return Err(Error::invalid(path, format!("object '{}'", m.name), "face index out of range"));
            }
            out.triangles.push([t[0] + base, t[1] + base, t[2] + base]);
        }
    }
    if any_color {
        out.vertex_colors = Some(colors);
    }
    Ok(out)
}

fn load_with_mesh_loader(path: &Path, ext: &str) -> Result<TriMesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let loader = mesh_loader::Loader::default();
    let scene = if ext == "stl" {
        loader.load_stl_from_slice(&bytes, path)
    } else {
        loader.load_collada_from_slice(&bytes, path)
    }
    .map_err(|e| Error::invalid(path, ext, format!("malformed {}: {e}", ext.to_ascii_uppercase())))?;
    let mut out = TriMesh::default();
    // COLLADA materials are listed one per mesh; colours are kept only when some mesh has one.
    let per_mesh = scene.materials.len() == scene.meshes.len();
    let color_of = |i: usize| per_mesh.then(|| scene.materials[i].color.diffuse).flatten();
    let any_color = (0..scene.meshes.len()).any(|i| color_of(i).is_some() || !scene.meshes[i].colors[0].is_empty());
    let mut colors: Vec<[u8; 3]> = Vec::new();
    for (mi, m) in scene.meshes.iter().enumerate() {
        let base = out.positions.len() as u32;
        let nv = m.vertices.len();
        out.positions.extend_from_slice(&m.vertices);
        if any_color {
            let mat = color_of(mi).unwrap_or([0.7, 0.7, 0.7, 1.0]);
            for k in 0..nv {
                let c = m.colors[0].get(k).copied().unwrap_or(mat);
                colors.push([c[0], c[1], c[2]].map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8));
            }
        }
        for f in &m.faces {
            if f.iter().any(|&i| i as usize >= nv) {
                return Err(Error::invalid(path, format!("mesh '{}'", m.name), "face index out of range"));
            }
            out.triangles.push([f[0] + base, f[1] + base, f[2] + base]);
        }
    }
    if any_color {
        out.vertex_colors = Some(colors);
    }
    Ok(out)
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

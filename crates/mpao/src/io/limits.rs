//! Limits on what input files may ask of mpao, checked before the work or allocation they would
//! cause, so a hostile or broken file is an error naming it, never a stack overflow, a hang or
//! an out-of-memory abort. docs/formats.md lists them.
//!
//! Nesting depth: the crates below recurse once per level (urdf-rs's element conversion,
//! serde-pickle's value conversion, mesh-loader's COLLADA node tree) without a limit of their
//! own, so depth is measured first with parsers that do not recurse (roxmltree builds its tree
//! iteratively; pickles are scanned here) and refused past these limits, far beyond any real
//! file (a URDF is ~5 levels deep, the MPAO release's pickles 6). serde_json stops at 128 levels
//! by itself, which covers the JSON formats and glTF.

use crate::error::{Error, Result};
use std::path::Path;

/// Deepest XML element nesting read (URDF, SRDF, COLLADA).
pub const MAX_XML_DEPTH: usize = 256;

/// Deepest nesting of containers in a pickle.
pub const MAX_PICKLE_DEPTH: usize = 256;

/// Most values a pickle may expand to: values shared through the pickle memo are copied on
/// reading, so a small file can describe an exponentially large value (a "pickle bomb").
/// 20 M values are ~1 GB in memory; the release's largest pickle has ~60 k.
pub const MAX_PICKLE_VALUES: u64 = 20_000_000;

/// Environment variable that raises (or lowers) `DEFAULT_MESH_TRIANGLES`.
pub const MESH_TRIANGLES_VAR: &str = "MPAO_MAX_TRIANGLES";

/// Most triangles one mesh file (or glTF scene with its instances) may produce: 50 M triangles
/// are ~1.2 GB with their vertices, five times the largest HM3D scene. A scene that needs more
/// sets `MPAO_MAX_TRIANGLES`.
pub const DEFAULT_MESH_TRIANGLES: usize = 50_000_000;

/// The triangle budget in force: `MPAO_MAX_TRIANGLES` when set to a number, else the default.
pub fn mesh_triangles() -> usize {
    std::env::var(MESH_TRIANGLES_VAR).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(DEFAULT_MESH_TRIANGLES)
}

/// The error for a mesh over the triangle budget.
pub fn too_many_triangles(path: &Path, count: usize) -> Error {
    let budget = mesh_triangles();
    Error::invalid(
        path,
        "mesh",
        format!("{count} or more triangles, over the budget of {budget} (set {MESH_TRIANGLES_VAR} to raise it)"),
    )
}

/// Parses XML with roxmltree and refuses documents nested deeper than `MAX_XML_DEPTH`.
pub fn parse_xml<'a>(text: &'a str, path: &Path) -> Result<roxmltree::Document<'a>> {
    let doc =
        roxmltree::Document::parse(text).map_err(|e| Error::invalid(path, "xml", format!("malformed XML: {e}")))?;
    check_xml_depth(&doc, path)?;
    Ok(doc)
}

/// Refuses a document whose elements nest deeper than `MAX_XML_DEPTH`, naming the line where
/// the limit is passed. Linear in the nodes: each node's depth is its parent's plus one, in
/// document order (parents come first).
pub fn check_xml_depth(doc: &roxmltree::Document, path: &Path) -> Result<()> {
    let mut depth = vec![0u32; doc.descendants().count() + 1];
    for n in doc.descendants() {
        let d = n.parent().map_or(0, |p| depth[p.id().get_usize()] + 1);
        depth[n.id().get_usize()] = d;
        if d as usize > MAX_XML_DEPTH {
            let line = doc.text_pos_at(n.range().start).row;
            return Err(Error::invalid(
                path,
                format!("line {line}"),
                format!("elements nested more than {MAX_XML_DEPTH} levels deep"),
            ));
        }
    }
    Ok(())
}

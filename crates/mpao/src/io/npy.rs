//! NumPy `.npy` files (npyz): depth images and training tensors, float32, C order.

use crate::error::{Error, Result};
use npyz::WriterBuilder;
use std::path::Path;

/// The bytes of a float32 array of `shape`.
pub fn npy_f32(shape: &[u64], data: &[f32]) -> std::io::Result<Vec<u8>> {
    let mut buf = Vec::new();
    let mut w = npyz::WriteOptions::new().default_dtype().shape(shape).writer(&mut buf).begin_nd()?;
    w.extend(data.iter().copied())?;
    w.finish()?;
    Ok(buf)
}

/// Writes a float32 array atomically.
pub fn write_npy_f32(path: &Path, shape: &[u64], data: &[f32]) -> Result<()> {
    let bytes = npy_f32(shape, data).map_err(|e| Error::invalid(path, "npy", e.to_string()))?;
    crate::io::create_parent(path)?;
    crate::io::write_atomic(path, &bytes)
}

/// Reads a float32 array: its shape and values.
pub fn read_npy_f32(path: &Path) -> Result<(Vec<u64>, Vec<f32>)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    // npyz's header parser takes time exponential in the header's nesting (a fuzzed header of
    // nested `{` ran for minutes); a real header is a flat dict with a shape tuple (structured
    // dtypes: lists of tuples), so anything nested deeper is refused before it is parsed.
    let depth = header_depth(&bytes);
    if depth > MAX_HEADER_DEPTH {
        return Err(Error::invalid(path, "npy", format!("header nests {depth} deep (at most {MAX_HEADER_DEPTH})")));
    }
    let npy = npyz::NpyFile::new(&bytes[..]).map_err(|e| Error::invalid(path, "npy", e.to_string()))?;
    let shape = npy.shape().to_vec();
    let data = npy.into_vec::<f32>().map_err(|e| Error::invalid(path, "npy", e.to_string()))?;
    Ok((shape, data))
}

const MAX_HEADER_DEPTH: usize = 8;

/// A `.npy` file's header text and the offset its data starts at: the magic, the format version
/// (1, 2 or 3) and the header's length checked, nothing parsed.
pub(crate) fn split_header(bytes: &[u8]) -> std::result::Result<(&[u8], usize), String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not a NumPy .npy file (no \\x93NUMPY magic)".into());
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(format!(".npy format version {v} is not supported")),
    };
    let header = bytes.get(start..start + len).ok_or("header runs past the end of the file")?;
    Ok((header, start + len))
}

/// The deepest nesting of brackets in a `.npy` header (0 where there is no header to read: npyz
/// then says what is wrong; a header cut short by the file's end counts up to there).
fn header_depth(bytes: &[u8]) -> usize {
    let header = match split_header(bytes) {
        Ok((header, _)) => header,
        Err(_) if bytes.starts_with(b"\x93NUMPY") => bytes.get(10..).unwrap_or_default(),
        Err(_) => return 0,
    };
    let (mut depth, mut deepest) = (0usize, 0usize);
    for &c in header {
        match c {
            b'{' | b'[' | b'(' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            b'}' | b']' | b')' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    deepest
}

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
    let npy = npyz::NpyFile::new(&bytes[..]).map_err(|e| Error::invalid(path, "npy", e.to_string()))?;
    let shape = npy.shape().to_vec();
    let data = npy.into_vec::<f32>().map_err(|e| Error::invalid(path, "npy", e.to_string()))?;
    Ok((shape, data))
}

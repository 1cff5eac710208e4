//! The prior file (`mpao.prior` v1): per articulation type, each candidate's success rate over
//! a training split.

use crate::error::{Error, Result};
use crate::io::{check_format, read_json};
use crate::search::prior::{FORMAT, Prior, VERSION};
use std::path::Path;

/// Reads and checks a prior file.
pub fn read_prior(path: &Path) -> Result<Prior> {
    let p: Prior = read_json(path)?;
    check_format(path, &p.format, p.version, FORMAT, VERSION)?;
    p.validate().map_err(|m| Error::invalid(path, "prior", m))?;
    Ok(p)
}

impl crate::io::format::Format for crate::search::prior::Prior {
    const NAME: &'static str = crate::search::prior::FORMAT;
    const VERSION: u32 = crate::search::prior::VERSION;
    const HEADER_IN_TYPE: bool = true;
}

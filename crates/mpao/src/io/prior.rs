//! The prior file (`mpao.prior` v1): per articulation type, each candidate's success rate over
//! a training split.

use crate::error::{Error, Result};
use crate::io::format;
use crate::search::prior::Prior;
use std::path::Path;

/// Reads and checks a prior file.
pub fn read_prior(path: &Path) -> Result<Prior> {
    let p: Prior = format::read(path)?;
    p.validate().map_err(|m| Error::invalid(path, "prior", m))?;
    Ok(p)
}

/// Parses and checks a prior file's text; `name` stands for the file in messages.
pub fn parse_prior(text: &str, name: &Path) -> Result<Prior> {
    let p: Prior = format::parse(text, name)?;
    p.validate().map_err(|m| Error::invalid(name, "prior", m))?;
    Ok(p)
}

impl crate::io::format::Format for crate::search::prior::Prior {
    const NAME: &'static str = crate::search::prior::FORMAT;
    const VERSION: u32 = crate::search::prior::VERSION;
    const HEADER_IN_TYPE: bool = true;
}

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

/// The shipped model's training prior (`search::blend::SHIPPED_PRIOR`, embedded) as a scorer.
#[cfg(feature = "onnx")]
pub fn shipped_prior() -> Result<crate::search::prior::PriorScorer> {
    use crate::search::blend::{SHIPPED_PRIOR, SHIPPED_PRIOR_NAME};
    let prior: Prior = format::parse(SHIPPED_PRIOR, Path::new(SHIPPED_PRIOR_NAME))?;
    prior.validate().map_err(|m| Error::internal(format!("the shipped prior {SHIPPED_PRIOR_NAME}: {m}")))?;
    Ok(crate::search::prior::PriorScorer { prior, file: SHIPPED_PRIOR_NAME.into() })
}

impl crate::io::format::Format for crate::search::prior::Prior {
    const NAME: &'static str = crate::search::prior::FORMAT;
    const VERSION: u32 = crate::search::prior::VERSION;
    const HEADER_IN_TYPE: bool = true;
}

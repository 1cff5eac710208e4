//! Arm configuration files (`mpao.arm_configs` v1, docs/formats.md): the θ₀ candidates.

use crate::candidates::ArmConfigs;
use crate::error::{Error, Result};
use crate::io::format;
use std::path::Path;

/// The shipped set (None) or a file's, checked: format, version, a non-empty list of finite
/// joint vectors of `dof` values each.
pub fn load_arm_configs(path: Option<&Path>, dof: usize) -> Result<Vec<Vec<f64>>> {
    let Some(p) = path else { return Ok(ArmConfigs::embedded().configs) };
    let a: ArmConfigs = format::read(p)?;
    if a.configs.is_empty() {
        return Err(Error::invalid(p, "configs", "the list is empty"));
    }
    for (i, c) in a.configs.iter().enumerate() {
        if c.len() != dof || c.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid(p, format!("configs[{i}]"), format!("expected {dof} finite joint values")));
        }
    }
    Ok(a.configs)
}

impl crate::io::format::Format for crate::candidates::ArmConfigs {
    const NAME: &'static str = crate::candidates::ARM_CONFIGS_FORMAT;
    const VERSION: u32 = crate::candidates::ARM_CONFIGS_VERSION;
    const HEADER_IN_TYPE: bool = true;
}

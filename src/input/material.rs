//! The `[material]` section: gear material of a physical design.

use serde::{Deserialize, Serialize};

use super::common::*;
use crate::error::{Result, check_positive};

/// Gear material (isotropic, linear elastic).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaterialSpec {
    /// Young's modulus E, MPa (N/mm^2), > 0.
    pub youngs_modulus_mpa: f64,
    /// Poisson's ratio nu, in (0, 0.5).
    pub poisson: f64,
    /// Density, kg/m^3, > 0.
    pub density_kg_m3: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMaterial {
    pub(super) youngs_modulus_mpa: f64,
    pub(super) poisson: f64,
    pub(super) density_kg_m3: f64,
}

pub(super) fn check_material(m: RawMaterial) -> Result<MaterialSpec> {
    Ok(MaterialSpec {
        youngs_modulus_mpa: check_positive("material.youngs_modulus_mpa", m.youngs_modulus_mpa)?,
        poisson: check_interval("material.poisson", m.poisson, (0.0, false), (0.5, false))?,
        density_kg_m3: check_positive("material.density_kg_m3", m.density_kg_m3)?,
    })
}

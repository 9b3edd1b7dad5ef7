//! The `[material]` section: gear material of a physical design.

use serde::{Deserialize, Serialize};

use super::common::*;
use crate::error::{Result, check_positive};

/// Gear material (isotropic, linear elastic). Every key defaults to steel
/// ([`MaterialSpec::STEEL`]), and the whole `[material]` section may be left out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaterialSpec {
    /// Young's modulus E, MPa (N/mm^2), > 0.
    pub youngs_modulus_mpa: f64,
    /// Poisson's ratio nu, in (0, 0.5).
    pub poisson: f64,
    /// Density, kg/m^3, > 0.
    pub density_kg_m3: f64,
}

impl MaterialSpec {
    /// Steel: E = 206,000 MPa, nu = 0.3, rho = 7850 kg/m^3 (the ISO 6336
    /// reference values for steel gears).
    pub const STEEL: MaterialSpec = MaterialSpec {
        youngs_modulus_mpa: 2.06e5,
        poisson: 0.3,
        density_kg_m3: 7850.0,
    };
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMaterial {
    pub(super) youngs_modulus_mpa: Option<f64>,
    pub(super) poisson: Option<f64>,
    pub(super) density_kg_m3: Option<f64>,
}

/// The checked `[material]` section; steel where a key (or the section) is absent.
pub(super) fn check_material(raw: Option<RawMaterial>) -> Result<MaterialSpec> {
    let d = MaterialSpec::STEEL;
    let Some(m) = raw else { return Ok(d) };
    Ok(MaterialSpec {
        youngs_modulus_mpa: check_positive(
            "material.youngs_modulus_mpa",
            m.youngs_modulus_mpa.unwrap_or(d.youngs_modulus_mpa),
        )?,
        poisson: check_interval(
            "material.poisson",
            m.poisson.unwrap_or(d.poisson),
            (0.0, false),
            (0.5, false),
        )?,
        density_kg_m3: check_positive(
            "material.density_kg_m3",
            m.density_kg_m3.unwrap_or(d.density_kg_m3),
        )?,
    })
}

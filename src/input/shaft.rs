//! The `[shaft]` section: the intermediate shaft of a physical design.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::common::*;
use super::material::MaterialSpec;
use crate::error::{Result, check_positive};

/// Intermediate shaft (between gears 2 and 3).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShaftSpec {
    /// Torsional stiffness k_n, N m/rad, > 0. Given directly
    /// (`torsional_stiffness_nm_per_rad`) or computed from a solid round
    /// shaft, k_n = G pi d^4 / (32 L) with G = E / (2 (1 + nu)), from
    /// `diameter_mm` and `length_mm`.
    pub torsional_stiffness_nm_per_rad: f64,
    /// Shaft damping ratio c_n / (2 sqrt(k_n J_eq)), in [0, 10).
    pub damping_ratio: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawShaft {
    pub(super) torsional_stiffness_nm_per_rad: Option<f64>,
    pub(super) diameter_mm: Option<f64>,
    pub(super) length_mm: Option<f64>,
    pub(super) damping_ratio: f64,
}

pub(super) fn check_shaft(
    s: RawShaft,
    material: &MaterialSpec,
    origin: &Path,
) -> Result<ShaftSpec> {
    let damping_ratio = check_damping("shaft.damping_ratio", s.damping_ratio)?;
    let torsional_stiffness_nm_per_rad =
        match (s.torsional_stiffness_nm_per_rad, s.diameter_mm, s.length_mm) {
            (Some(k), None, None) => check_positive("shaft.torsional_stiffness_nm_per_rad", k)?,
            (None, Some(d), Some(l)) => {
                let d = check_positive("shaft.diameter_mm", d)?;
                let l = check_positive("shaft.length_mm", l)?;
                let g_mpa = material.youngs_modulus_mpa / (2.0 * (1.0 + material.poisson));
                // N mm/rad -> N m/rad.
                g_mpa * std::f64::consts::PI * d.powi(4) / (32.0 * l) * 1e-3
            }
            (Some(_), _, _) => {
                return Err(structural(
                    origin,
                    "shaft given two ways: give either `shaft.torsional_stiffness_nm_per_rad` or \
                 `shaft.diameter_mm` + `shaft.length_mm`, not both",
                ));
            }
            (None, Some(_), None) => {
                return Err(missing(
                    origin,
                    "shaft.length_mm",
                    "needed with shaft.diameter_mm",
                ));
            }
            (None, None, Some(_)) => {
                return Err(missing(
                    origin,
                    "shaft.diameter_mm",
                    "needed with shaft.length_mm",
                ));
            }
            (None, None, None) => {
                return Err(missing(
                    origin,
                    "shaft.torsional_stiffness_nm_per_rad",
                    "or give shaft.diameter_mm + shaft.length_mm",
                ));
            }
        };
    Ok(ShaftSpec {
        torsional_stiffness_nm_per_rad,
        damping_ratio,
    })
}

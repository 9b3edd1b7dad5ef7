//! The `[gears]` section: gear geometry of a physical design.

use serde::{Deserialize, Serialize};

use super::common::*;
use crate::error::{Error, Result, check_positive, check_range};

/// Gear geometry (standard full-depth involute teeth: addendum 1 m,
/// dedendum 1.25 m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GearsSpec {
    /// Module per stage [m_12, m_34], mm, > 0.
    pub module_mm: [f64; 2],
    /// Pressure angle alpha, degrees, in [10, 35]; default 20 (ISO 53 basic rack).
    pub pressure_angle_deg: f64,
    /// Face width per stage [b_12, b_34], mm, > 0.
    pub face_width_mm: [f64; 2],
    /// Profile shift coefficients x1..x4 (in modules), each in [-1, 1];
    /// default all 0.
    pub profile_shift: [f64; 4],
    /// Hub bore diameters of gears 1..4, mm, each > 0 and below the gear's
    /// root diameter m (z - 2.5 + 2x).
    pub bore_diameter_mm: [f64; 4],
    /// Polar mass moments of inertia J1..J4, kg mm^2, each > 0; `None` means
    /// "compute from the blank geometry and density".
    pub inertia_kg_mm2: Option<[f64; 4]>,
}

/// Pressure angle of the ISO 53 basic rack, degrees: the default of
/// `gears.pressure_angle_deg`.
pub const DEFAULT_PRESSURE_ANGLE_DEG: f64 = 20.0;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGears {
    pub(super) module_mm: Vec<f64>,
    pub(super) pressure_angle_deg: Option<f64>,
    pub(super) face_width_mm: Vec<f64>,
    pub(super) profile_shift: Option<Vec<f64>>,
    pub(super) bore_diameter_mm: Vec<f64>,
    pub(super) inertia_kg_mm2: Option<Vec<f64>>,
}

pub(super) fn check_gears(g: RawGears, teeth: &[u32; 4]) -> Result<GearsSpec> {
    let module_mm = each::<2>("gears.module_mm", g.module_mm, check_positive)?;
    let pressure_angle_deg = check_range(
        "gears.pressure_angle_deg",
        g.pressure_angle_deg.unwrap_or(DEFAULT_PRESSURE_ANGLE_DEG),
        10.0,
        35.0,
    )?;
    let face_width_mm = each::<2>("gears.face_width_mm", g.face_width_mm, check_positive)?;
    let profile_shift = each::<4>(
        "gears.profile_shift",
        g.profile_shift.unwrap_or(vec![0.0; 4]),
        |f, v| check_range(f, v, -1.0, 1.0),
    )?;
    let bore_diameter_mm = each::<4>("gears.bore_diameter_mm", g.bore_diameter_mm, check_positive)?;
    for (i, &bore) in bore_diameter_mm.iter().enumerate() {
        // Standard dedendum 1.25 m: root diameter m (z - 2.5 + 2x).
        let m = module_mm[i / 2];
        let root = m * (f64::from(teeth[i]) - 2.5 + 2.0 * profile_shift[i]);
        if bore >= root {
            return Err(Error::invalid(
                format!("gears.bore_diameter_mm[{i}]"),
                bore,
                format!(
                    "a number in (0, {root}): below the root diameter of gear {} \
                     (m (z - 2.5 + 2x), mm)",
                    i + 1
                ),
            ));
        }
    }
    let inertia_kg_mm2 = g
        .inertia_kg_mm2
        .map(|v| each::<4>("gears.inertia_kg_mm2", v, check_positive))
        .transpose()?;
    Ok(GearsSpec {
        module_mm,
        pressure_angle_deg,
        face_width_mm,
        profile_shift,
        bore_diameter_mm,
        inertia_kg_mm2,
    })
}

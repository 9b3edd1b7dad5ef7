//! The `[operating]` section: load and operating band.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::common::*;
use crate::error::{Result, check_positive};

/// Operating band. Exactly one field is `Some` for a physical design
/// (`speed_rpm`); a dimensionless design has `speed_rpm = None` and an
/// optional `omega1`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Operating {
    /// Dimensionless stage-1 mesh frequency band [lo, hi] (Omega1 = w_mesh1 /
    /// w_n), 0 < lo <= hi; `[operating] omega1`. Dimensionless form only.
    pub omega1: Option<[f64; 2]>,
    /// Input (gear 1) speed band [lo, hi], rpm, 0 < lo <= hi;
    /// `[operating] input_speed_rpm`. Physical form only (required there).
    pub speed_rpm: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOperating {
    pub(super) omega1: Option<Vec<f64>>,
    pub(super) input_torque_nm: Option<f64>,
    pub(super) input_speed_rpm: Option<Vec<f64>>,
}

pub(super) fn check_operating_dimensionless(
    raw: Option<RawOperating>,
    origin: &Path,
) -> Result<Operating> {
    let Some(op) = raw else {
        return Ok(Operating {
            omega1: None,
            speed_rpm: None,
        });
    };
    for (key, present) in [
        ("input_torque_nm", op.input_torque_nm.is_some()),
        ("input_speed_rpm", op.input_speed_rpm.is_some()),
    ] {
        if present {
            return Err(structural(
                origin,
                format!(
                    "key `operating.{key}` belongs to the physical form; a dimensionless \
                     design gives its load as dimensionless.f1/f2 and its band as \
                     operating.omega1"
                ),
            ));
        }
    }
    Ok(Operating {
        omega1: op
            .omega1
            .map(|v| check_band("operating.omega1", v))
            .transpose()?,
        speed_rpm: None,
    })
}

pub(super) fn check_operating_physical(
    raw: Option<RawOperating>,
    origin: &Path,
) -> Result<(f64, Operating)> {
    let why = "required in physical form";
    let op = raw.ok_or_else(|| {
        structural(
            origin,
            "missing section [operating]: a physical design needs operating.input_torque_nm \
             and operating.input_speed_rpm",
        )
    })?;
    if op.omega1.is_some() {
        return Err(structural(
            origin,
            "key `operating.omega1` belongs to the dimensionless form; a physical design \
             gives its band as operating.input_speed_rpm",
        ));
    }
    let torque = op
        .input_torque_nm
        .ok_or_else(|| missing(origin, "operating.input_torque_nm", why))?;
    let speed = op
        .input_speed_rpm
        .ok_or_else(|| missing(origin, "operating.input_speed_rpm", why))?;
    Ok((
        check_positive("operating.input_torque_nm", torque)?,
        Operating {
            omega1: None,
            speed_rpm: Some(check_band("operating.input_speed_rpm", speed)?),
        },
    ))
}

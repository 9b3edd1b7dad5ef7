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
    /// `[operating] input_speed_rpm` (a single speed may be written as a
    /// number: lo = hi). Physical form only (required there).
    pub speed_rpm: Option<[f64; 2]>,
    /// Input power P, kW, when the load was given as `input_power_kw`
    /// instead of `input_torque_nm`: the torque is then the constant torque
    /// that transmits P at the top speed of the band,
    /// T1 = P / (2 pi n_hi / 60). `None` when the torque was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_power_kw: Option<f64>,
}

/// Largest accepted input torque, N m (the largest gear drives, mills and
/// wind turbines, carry about 1e7 N m).
pub const INPUT_TORQUE_NM_MAX: f64 = 1e9;

/// Largest accepted input power, kW (a plausibility range is checked
/// separately; this only keeps the torque finite and meaningful).
pub const INPUT_POWER_KW_MAX: f64 = 1e6;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOperating {
    pub(super) omega1: Option<OneOrList>,
    pub(super) input_torque_nm: Option<f64>,
    pub(super) input_power_kw: Option<f64>,
    pub(super) input_speed_rpm: Option<OneOrList>,
}

/// A band `[lo, hi]`, or a single value `x` meaning `[x, x]`.
fn check_band_or_value(field: &str, v: OneOrList) -> Result<[f64; 2]> {
    match v {
        OneOrList::One(x) => {
            let x = check_positive(field, x)?;
            Ok([x, x])
        }
        OneOrList::List(v) => check_band(field, v),
    }
}

pub(super) fn check_operating_dimensionless(
    raw: Option<RawOperating>,
    origin: &Path,
) -> Result<Operating> {
    let Some(op) = raw else {
        return Ok(Operating {
            omega1: None,
            speed_rpm: None,
            input_power_kw: None,
        });
    };
    for (key, present) in [
        ("input_torque_nm", op.input_torque_nm.is_some()),
        ("input_power_kw", op.input_power_kw.is_some()),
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
            .map(|v| {
                let band = check_band_or_value("operating.omega1", v)?;
                check_interval("operating.omega1[1]", band[1], (0.0, false), (100.0, true))?;
                Ok::<_, crate::error::Error>(band)
            })
            .transpose()?,
        speed_rpm: None,
        input_power_kw: None,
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
             (or operating.input_power_kw) and operating.input_speed_rpm",
        )
    })?;
    if op.omega1.is_some() {
        return Err(structural(
            origin,
            "key `operating.omega1` belongs to the dimensionless form; a physical design \
             gives its band as operating.input_speed_rpm",
        ));
    }
    let speed = op
        .input_speed_rpm
        .ok_or_else(|| missing(origin, "operating.input_speed_rpm", why))?;
    let speed_rpm = check_band_or_value("operating.input_speed_rpm", speed)?;
    let (torque_nm, input_power_kw) = match (op.input_torque_nm, op.input_power_kw) {
        (Some(t), None) => (
            check_interval(
                "operating.input_torque_nm",
                t,
                (0.0, false),
                (INPUT_TORQUE_NM_MAX, true),
            )?,
            None,
        ),
        (None, Some(p)) => {
            let p = check_interval(
                "operating.input_power_kw",
                p,
                (0.0, false),
                (INPUT_POWER_KW_MAX, true),
            )?;
            // T = P / w at the top speed, N m (P in W, w in rad/s).
            let w_hi = speed_rpm[1] * std::f64::consts::TAU / 60.0;
            (p * 1e3 / w_hi, Some(p))
        }
        (Some(_), Some(_)) => {
            return Err(structural(
                origin,
                "load given two ways: give either `operating.input_torque_nm` or \
                 `operating.input_power_kw` (the torque that transmits it at the top speed), \
                 not both",
            ));
        }
        (None, None) => {
            return Err(missing(
                origin,
                "operating.input_torque_nm",
                "required in physical form, or give operating.input_power_kw",
            ));
        }
    };
    Ok((
        torque_nm,
        Operating {
            omega1: None,
            speed_rpm: Some(speed_rpm),
            input_power_kw,
        },
    ))
}

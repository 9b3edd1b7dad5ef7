//! The `[[load_case]]` tables: the operating conditions a design is judged
//! over (docs/model.md section 24).

use serde::{Deserialize, Serialize};

use super::common::*;
use super::operating::{INPUT_TORQUE_NM_MAX, InputTorque, Operating, TorqueCurve, check_points};
use crate::error::{Error, Result};

/// Most load cases of a design: each is a full check of its own.
pub const MAX_LOAD_CASES: usize = 8;

/// Largest `weight` of a load case.
pub const LOAD_CASE_WEIGHT_MAX: f64 = 1e6;

/// Range of `torque_pct`, % of the full-load torque (magnitude).
pub const LOAD_CASE_PCT_RANGE: (f64, f64) = (0.0, 200.0);

/// One operating condition of a design (`[[load_case]]`).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct LoadCase {
    /// The case's name in reports, unique within the design.
    pub name: String,
    /// The input torque's magnitude over the case's band.
    pub torque: CaseTorque,
    /// Whether the torque is negative: coast (regenerative braking), the
    /// other flank with its own modifications (docs/model.md section 24).
    pub coast: bool,
    /// The case's input speed range, rpm, inside the design's band;
    /// `None`: the whole band.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_range_rpm: Option<[f64; 2]>,
    /// Share of the combined objective (operating time or concern), > 0;
    /// the weights are normalised by their sum.
    pub weight: f64,
}

/// The torque of a load case, as magnitudes (the sign is
/// [`LoadCase::coast`]).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum CaseTorque {
    /// One torque over the case's band, N m (`torque_nm`).
    Constant {
        /// |T1|, N m.
        torque_nm: f64,
    },
    /// A percentage of the design's full-load torque at each speed
    /// (`torque_pct`): of its constant torque or of its curve.
    FullLoadPct {
        /// |T1| as a percentage of the full-load torque, %.
        pct: f64,
    },
    /// A curve of its own (`torque_curve_nm`, points `[rpm, N m]`).
    Curve {
        /// The points `[input rpm, |T1| N m]`, rpm ascending.
        points: Vec<[f64; 2]>,
    },
}

impl LoadCase {
    /// The case a design without `[[load_case]]` tables is judged at: its
    /// full-load torque, drive flank, whole band, weight 1.
    pub fn full_load() -> LoadCase {
        LoadCase {
            name: "full load".to_string(),
            torque: CaseTorque::FullLoadPct { pct: 100.0 },
            coast: false,
            speed_range_rpm: None,
            weight: 1.0,
        }
    }

    /// The torque in words: "340 N m", "30 % of full load", "a curve of
    /// 3 points", with "coast, " before it on the coast flank.
    pub fn torque_words(&self) -> String {
        let t = match &self.torque {
            CaseTorque::Constant { torque_nm } => format!("{torque_nm} N m"),
            CaseTorque::FullLoadPct { pct } => format!("{pct} % of full load"),
            CaseTorque::Curve { points } => format!("a curve of {} points", points.len()),
        };
        if self.coast {
            format!("coast, -{t}")
        } else {
            format!("drive, {t}")
        }
    }

    /// The operating conditions of this case on a design whose own are
    /// `op` and whose design torque is `design_torque_nm` (N m): the band
    /// (the case's range), the torque magnitudes and the design torque of
    /// the case (the largest over its band).
    pub fn operating(&self, op: &Operating) -> (f64, Operating) {
        let mut out = op.clone();
        if let Some(r) = self.speed_range_rpm {
            out.speed_rpm = Some(r);
        }
        let scale = |f: f64| -> InputTorque {
            match &op.torque {
                Some(InputTorque::Constant(t)) => InputTorque::Constant(t * f),
                Some(InputTorque::Curve(TorqueCurve::Points { points })) => {
                    InputTorque::Curve(TorqueCurve::Points {
                        points: points.iter().map(|p| [p[0], p[1] * f]).collect(),
                    })
                }
                Some(InputTorque::Curve(TorqueCurve::Motor {
                    peak_torque_nm,
                    base_speed_rpm,
                    power_kw,
                })) => InputTorque::Curve(TorqueCurve::Motor {
                    peak_torque_nm: peak_torque_nm * f,
                    base_speed_rpm: *base_speed_rpm,
                    power_kw: power_kw * f,
                }),
                None => InputTorque::Constant(f64::NAN),
            }
        };
        let (torque, power) = match &self.torque {
            CaseTorque::Constant { torque_nm } => (InputTorque::Constant(*torque_nm), None),
            CaseTorque::FullLoadPct { pct } => {
                let f = pct / 100.0;
                (scale(f), op.input_power_kw.map(|p| p * f))
            }
            CaseTorque::Curve { points } => (
                InputTorque::Curve(TorqueCurve::Points {
                    points: points.clone(),
                }),
                None,
            ),
        };
        out.torque = Some(torque);
        out.input_power_kw = power;
        (out.max_torque_in_band_nm(), out)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLoadCase {
    name: String,
    torque_nm: Option<f64>,
    torque_pct: Option<f64>,
    torque_curve_nm: Option<Vec<Vec<f64>>>,
    speed_range_rpm: Option<Vec<f64>>,
    weight: Option<f64>,
}

/// The checked load cases of a design whose band is `band_rpm` (`None`: a
/// dimensionless design, which takes none): at most [`MAX_LOAD_CASES`],
/// names unique, exactly one torque key each.
pub(super) fn check_load_cases(
    raw: Option<Vec<RawLoadCase>>,
    band_rpm: Option<[f64; 2]>,
) -> Result<Vec<LoadCase>> {
    let Some(raw) = raw else {
        return Ok(Vec::new());
    };
    let Some(band) = band_rpm else {
        return Err(Error::invalid(
            "load_case",
            format!("{} tables", raw.len()),
            "no [[load_case]] in a dimensionless design (a load case is a torque in N m on \
             the physical design)",
        ));
    };
    if raw.is_empty() || raw.len() > MAX_LOAD_CASES {
        return Err(Error::invalid(
            "load_case",
            format!("{} tables", raw.len()),
            format!("1 to {MAX_LOAD_CASES} [[load_case]] tables (each is a check of its own)"),
        ));
    }
    let mut out: Vec<LoadCase> = Vec::with_capacity(raw.len());
    for (i, r) in raw.into_iter().enumerate() {
        let f = |key: &str| format!("load_case[{i}].{key}");
        let name = r.name.trim().to_string();
        if name.is_empty() || name.len() > 64 {
            return Err(Error::invalid(
                f("name"),
                format!("{:?}", r.name),
                "a non-empty name of at most 64 characters",
            ));
        }
        if out.iter().any(|c| c.name == name) {
            return Err(Error::invalid(
                f("name"),
                format!("{name:?}"),
                "a name no other load case has",
            ));
        }
        let given: Vec<&str> = [
            ("torque_nm", r.torque_nm.is_some()),
            ("torque_pct", r.torque_pct.is_some()),
            ("torque_curve_nm", r.torque_curve_nm.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, p)| p.then_some(k))
        .collect();
        if given.len() != 1 {
            return Err(Error::invalid(
                f("torque_nm"),
                if given.is_empty() {
                    "none of torque_nm, torque_pct, torque_curve_nm".to_string()
                } else {
                    given.join(" and ")
                },
                "exactly one of torque_nm (N m), torque_pct (% of the full-load torque) or \
                 torque_curve_nm ([[rpm, N m], ...]); negative = coast",
            ));
        }
        let speed_range_rpm = match r.speed_range_rpm {
            None => None,
            Some(v) => {
                let range = check_band(&f("speed_range_rpm"), v)?;
                if range[0] < band[0] || range[1] > band[1] {
                    return Err(Error::invalid(
                        f("speed_range_rpm"),
                        fmt_list(&range),
                        format!(
                            "a range inside the band operating.input_speed_rpm = [{}, {}] rpm",
                            band[0], band[1]
                        ),
                    ));
                }
                Some(range)
            }
        };
        let case_band = speed_range_rpm.unwrap_or(band);
        let nonzero = |key: &str, v: f64, max: f64| -> Result<f64> {
            if v.is_finite() && v != 0.0 && v.abs() <= max {
                Ok(v)
            } else {
                Err(Error::invalid(
                    f(key),
                    v,
                    format!("a number in [-{max}, 0) (coast) or (0, {max}] (drive)"),
                ))
            }
        };
        let (torque, coast) = if let Some(t) = r.torque_nm {
            let t = nonzero("torque_nm", t, INPUT_TORQUE_NM_MAX)?;
            (CaseTorque::Constant { torque_nm: t.abs() }, t < 0.0)
        } else if let Some(p) = r.torque_pct {
            let p = nonzero("torque_pct", p, LOAD_CASE_PCT_RANGE.1)?;
            (CaseTorque::FullLoadPct { pct: p.abs() }, p < 0.0)
        } else {
            let pts = r.torque_curve_nm.unwrap_or_default();
            // One sign over the curve: the first point's.
            let coast = pts
                .first()
                .and_then(|p| p.get(1))
                .is_some_and(|&t| t < 0.0);
            let sign = if coast { -1.0 } else { 1.0 };
            let abs: Vec<Vec<f64>> = pts
                .iter()
                .map(|p| p.iter().enumerate().map(|(k, &v)| if k == 1 { v * sign } else { v }).collect())
                .collect();
            let field = f("torque_curve_nm");
            let TorqueCurve::Points { points } = check_points(&field, &abs, case_band)
                .map_err(|e| with_sign_hint(e, coast))?
            else {
                unreachable!("check_points returns points")
            };
            (CaseTorque::Curve { points }, coast)
        };
        let weight = match r.weight {
            None => 1.0,
            Some(w) => check_interval(
                &f("weight"),
                w,
                (0.0, false),
                (LOAD_CASE_WEIGHT_MAX, true),
            )?,
        };
        out.push(LoadCase {
            name,
            torque,
            coast,
            speed_range_rpm,
            weight,
        });
    }
    Ok(out)
}

/// A curve error of a coast curve (read negated) says that every torque of
/// it has the first point's sign.
fn with_sign_hint(e: Error, coast: bool) -> Error {
    match e {
        Error::Invalid {
            field,
            value,
            expected,
        } if coast => Error::Invalid {
            field,
            value: format!("{value} (read negated: the first point's torque is negative)"),
            expected: format!("{expected}; every torque of a curve has one sign"),
        },
        other => other,
    }
}

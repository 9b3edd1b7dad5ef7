//! The `[[load_case]]` tables: the operating conditions a design is judged
//! over (docs/model.md section 24).

use serde::{Deserialize, Serialize};

use super::common::*;
use super::duty_cycle::{DutyCycle, read_duty_cycle};
use super::operating::{INPUT_TORQUE_NM_MAX, InputTorque, Operating, TorqueCurve, check_points};
use crate::error::{Error, Result};
use std::path::Path;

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
    /// The case's time share over the input speed, `[rpm, weight]`
    /// (`speed_weights`, or from its duty cycle): linear between the
    /// points, 0 outside; `None`: every speed of its band alike.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_weights: Option<Vec<[f64; 2]>>,
    /// The duty cycle the case was read from (`duty_cycle_csv`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duty_cycle: Option<DutyCycle>,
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
            speed_weights: None,
            duty_cycle: None,
        }
    }

    /// The torque in words: "340 N m", "30 % of full load", "a curve of
    /// 3 points", with "coast, " before it on the coast flank.
    pub fn torque_words(&self) -> String {
        let t = match &self.torque {
            CaseTorque::Constant { torque_nm } => format!("{torque_nm} N m"),
            CaseTorque::FullLoadPct { pct } => format!("{pct} % of full load"),
            CaseTorque::Curve { points } if self.duty_cycle.is_some() => {
                format!("the duty cycle's mean torque at {} speeds", points.len())
            }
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
        out.speed_weights = self.speed_weights.clone();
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
    speed_weights: Option<Vec<Vec<f64>>>,
    duty_cycle_csv: Option<String>,
    flank: Option<String>,
}

/// The checked load cases of a design whose band is `band_rpm` (`None`: a
/// dimensionless design, which takes none): at most [`MAX_LOAD_CASES`],
/// names unique, exactly one torque key each.
pub(super) fn check_load_cases(
    raw: Option<Vec<RawLoadCase>>,
    band_rpm: Option<[f64; 2]>,
    origin: &Path,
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
        let csv = r.duty_cycle_csv.is_some();
        if given.len() > 1 || (given.is_empty() && !csv) {
            return Err(Error::invalid(
                f("torque_nm"),
                if given.is_empty() {
                    "none of torque_nm, torque_pct, torque_curve_nm".to_string()
                } else {
                    given.join(" and ")
                },
                "exactly one of torque_nm (N m), torque_pct (% of the full-load torque) or \
                 torque_curve_nm ([[rpm, N m], ...]), negative = coast; or duty_cycle_csv with \
                 flank",
            ));
        }
        if r.speed_weights.is_some() && csv {
            return Err(Error::invalid(
                f("speed_weights"),
                "given with duty_cycle_csv",
                "one of speed_weights and duty_cycle_csv (the duty cycle gives the weights)",
            ));
        }
        let flank_coast = match (r.flank.as_deref(), csv && given.is_empty()) {
            (None, false) => None,
            (Some("drive"), true) => Some(false),
            (Some("coast"), true) => Some(true),
            (None, true) => {
                return Err(Error::invalid(
                    f("flank"),
                    "missing",
                    "\"drive\" or \"coast\": which samples of the duty cycle the case takes \
                     (torque_nm > 0 or < 0)",
                ));
            }
            (Some(w), true) => {
                return Err(Error::invalid(
                    f("flank"),
                    format!("{w:?}"),
                    "\"drive\" or \"coast\"",
                ));
            }
            (Some(w), false) => {
                return Err(Error::invalid(
                    f("flank"),
                    format!("{w:?}"),
                    "no flank key but with duty_cycle_csv and no torque key (the torque's sign \
                     is the flank)",
                ));
            }
        };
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
            (Some(CaseTorque::Constant { torque_nm: t.abs() }), t < 0.0)
        } else if let Some(p) = r.torque_pct {
            let p = nonzero("torque_pct", p, LOAD_CASE_PCT_RANGE.1)?;
            (Some(CaseTorque::FullLoadPct { pct: p.abs() }), p < 0.0)
        } else if let Some(pts) = r.torque_curve_nm {
            // One sign over the curve: the first point's.
            let coast = pts.first().and_then(|p| p.get(1)).is_some_and(|&t| t < 0.0);
            let sign = if coast { -1.0 } else { 1.0 };
            let abs: Vec<Vec<f64>> = pts
                .iter()
                .map(|p| {
                    p.iter()
                        .enumerate()
                        .map(|(k, &v)| if k == 1 { v * sign } else { v })
                        .collect()
                })
                .collect();
            let field = f("torque_curve_nm");
            let TorqueCurve::Points { points } =
                check_points(&field, &abs, case_band).map_err(|e| with_sign_hint(e, coast))?
            else {
                unreachable!("check_points returns points")
            };
            (Some(CaseTorque::Curve { points }), coast)
        } else {
            (None, flank_coast.unwrap_or(false))
        };
        let (torque, speed_weights, duty_cycle) = match &r.duty_cycle_csv {
            Some(file) => {
                let d = read_duty_cycle(&f("duty_cycle_csv"), file, origin, case_band, coast)?;
                let torque = torque.unwrap_or_else(|| {
                    if case_band[0] == case_band[1] {
                        CaseTorque::Constant {
                            torque_nm: d.torque[0][1],
                        }
                    } else {
                        CaseTorque::Curve { points: d.torque }
                    }
                });
                (torque, Some(d.weights), Some(d.summary))
            }
            None => {
                let torque = torque.expect("a torque key without a duty cycle");
                let w = r
                    .speed_weights
                    .map(|w| check_speed_weights(&f("speed_weights"), &w, case_band))
                    .transpose()?;
                (torque, w, None)
            }
        };
        let weight = match r.weight {
            None => 1.0,
            Some(w) => check_interval(&f("weight"), w, (0.0, false), (LOAD_CASE_WEIGHT_MAX, true))?,
        };
        out.push(LoadCase {
            name,
            torque,
            coast,
            speed_range_rpm,
            weight,
            speed_weights,
            duty_cycle,
        });
    }
    Ok(out)
}

/// Most points of `speed_weights`.
pub const SPEED_WEIGHTS_MAX_POINTS: usize = 1000;

/// `speed_weights` named `field`: 2 to [`SPEED_WEIGHTS_MAX_POINTS`] pairs
/// `[rpm, weight]`, rpm >= 0 strictly ascending, weights in [0, 1e9], some
/// weight > 0 inside the case's band `band` (rpm).
fn check_speed_weights(field: &str, points: &[Vec<f64>], band: [f64; 2]) -> Result<Vec<[f64; 2]>> {
    if !(2..=SPEED_WEIGHTS_MAX_POINTS).contains(&points.len()) {
        return Err(Error::invalid(
            field,
            format!("{} points", points.len()),
            format!("2 to {SPEED_WEIGHTS_MAX_POINTS} points [rpm, weight]"),
        ));
    }
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let [rpm, w]: [f64; 2] = p.as_slice().try_into().map_err(|_| {
            Error::invalid(
                format!("{field}[{i}]"),
                fmt_list(p),
                "a pair [input speed rpm, weight]",
            )
        })?;
        let rpm = check_interval(&format!("{field}[{i}][0]"), rpm, (0.0, true), (1e9, true))?;
        let w = check_interval(&format!("{field}[{i}][1]"), w, (0.0, true), (1e9, true))?;
        if let Some(prev) = out.last()
            && rpm <= prev[0]
        {
            return Err(Error::invalid(
                format!("{field}[{i}][0]"),
                rpm,
                format!("an input speed above the previous point's {} rpm", prev[0]),
            ));
        }
        out.push([rpm, w]);
    }
    // Some weight inside the band: at a point, or on a segment that
    // overlaps it with a positive end.
    let inside = out.windows(2).any(|s| {
        let ([a, wa], [b, wb]) = (s[0], s[1]);
        b >= band[0] && a <= band[1] && (wa > 0.0 || wb > 0.0)
    });
    if !inside {
        return Err(Error::invalid(
            field,
            fmt_list(&out.iter().flatten().copied().collect::<Vec<_>>()),
            format!(
                "some weight > 0 inside the case's band [{}, {}] rpm",
                band[0], band[1]
            ),
        ));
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

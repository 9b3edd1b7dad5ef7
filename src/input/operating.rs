//! The `[operating]` section: load and operating band.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::common::*;
use crate::error::{Error, Result, check_non_negative, check_positive};

/// Operating band and load. For a physical design `speed_rpm` and `torque`
/// are `Some`; a dimensionless design has `speed_rpm = None`, `torque =
/// None` and an optional `omega1`.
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
    /// alone instead of `input_torque_nm`: the torque is then the constant
    /// torque that transmits P at the top speed of the band,
    /// T1 = P / (2 pi n_hi / 60). `None` when the torque was given, and for
    /// a torque curve (whose power, if any, is in [`TorqueCurve::Motor`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_power_kw: Option<f64>,
    /// The input torque over the band (physical form): constant, or a
    /// curve of the input speed (docs/model.md section 21). Serialised only
    /// for a curve, so a constant-torque design serialises as before.
    #[serde(skip_serializing_if = "InputTorque::is_not_curve")]
    pub torque: Option<InputTorque>,
    /// A load case's time share over the input speed (docs/model.md
    /// section 24): points `[rpm, weight]`, rpm ascending, weights >= 0,
    /// linear between the points and 0 outside them; the band objective
    /// weights each speed by it. `None` (every speed alike) but in a load
    /// case's design with `speed_weights` or a duty cycle.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_weights: Option<Vec<[f64; 2]>>,
}

/// The input torque T1 on gear 1 against the input speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputTorque {
    /// One torque over the whole band, N m (`input_torque_nm`, or
    /// `input_power_kw` alone at the top speed).
    Constant(f64),
    /// A torque that varies with the speed.
    Curve(TorqueCurve),
}

impl InputTorque {
    /// The torque at input speed `rpm`, N m.
    pub fn at_rpm(&self, rpm: f64) -> f64 {
        match self {
            InputTorque::Constant(t) => *t,
            InputTorque::Curve(c) => c.torque_at_rpm(rpm),
        }
    }

    /// serde's skip test of [`Operating::torque`]: absent or constant.
    fn is_not_curve(t: &Option<InputTorque>) -> bool {
        !matches!(t, Some(InputTorque::Curve(_)))
    }
}

/// A full-load torque curve of the input speed (docs/model.md section 21).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum TorqueCurve {
    /// Points `[rpm, N m]`, rpm strictly ascending (>= 0), torque in (0,
    /// 1e9] N m (`torque_curve_nm`): linear interpolation between
    /// neighbouring points; the band lies inside the first and last rpm.
    Points {
        /// The points `[input speed rpm, input torque N m]`.
        points: Vec<[f64; 2]>,
    },
    /// An electric motor (`peak_torque_nm`, `base_speed_rpm`, optional
    /// `input_power_kw`): `T = T_peak` up to the base speed `n_b`, `T = P
    /// / (2 pi n / 60)` above it, with `P` at most (default equal to) the
    /// peak torque's power at the base speed, `T_peak 2 pi n_b / 60`.
    Motor {
        /// Peak (constant) torque up to the base speed, N m.
        peak_torque_nm: f64,
        /// Base speed, input rpm: the end of the constant-torque range.
        base_speed_rpm: f64,
        /// Constant power above the base speed, kW.
        power_kw: f64,
    },
}

impl TorqueCurve {
    /// The input torque at input speed `rpm`, N m: the linear interpolation
    /// of the points (exactly a point's torque at its rpm; the end points'
    /// torques beyond the ends, which a checked design's band never
    /// reaches), or the motor's `T_peak` / `P / omega`.
    pub fn torque_at_rpm(&self, rpm: f64) -> f64 {
        match self {
            TorqueCurve::Points { points } => {
                let k = points.partition_point(|p| p[0] <= rpm);
                if k == 0 {
                    return points[0][1];
                }
                let [r0, t0] = points[k - 1];
                if k == points.len() || rpm == r0 {
                    return t0;
                }
                let [r1, t1] = points[k];
                t0 + (rpm - r0) / (r1 - r0) * (t1 - t0)
            }
            TorqueCurve::Motor {
                peak_torque_nm,
                base_speed_rpm,
                power_kw,
            } => {
                if rpm <= *base_speed_rpm {
                    *peak_torque_nm
                } else {
                    // T = P / w, N m (P in W, w in rad/s), as input_power_kw.
                    power_kw * 1e3 / (rpm * std::f64::consts::TAU / 60.0)
                }
            }
        }
    }

    /// The speeds (rpm) where the curve changes its rule: the interior
    /// points, or the base speed.
    fn knees_rpm(&self) -> Vec<f64> {
        match self {
            TorqueCurve::Points { points } => points.iter().map(|p| p[0]).collect(),
            TorqueCurve::Motor { base_speed_rpm, .. } => vec![*base_speed_rpm],
        }
    }
}

/// The piecewise-linear function through `points` (`[x, y]`, x strictly
/// ascending) at `x`: linear between the points, exactly a point's `y` at
/// its `x`, 0 outside them (speed weights: no time there).
pub fn linear_zero_outside(points: &[[f64; 2]], x: f64) -> f64 {
    let k = points.partition_point(|p| p[0] <= x);
    if k == 0 {
        return 0.0;
    }
    let [x0, y0] = points[k - 1];
    if x == x0 {
        return y0;
    }
    if k == points.len() {
        return 0.0;
    }
    let [x1, y1] = points[k];
    y0 + (x - x0) / (x1 - x0) * (y1 - y0)
}

/// Largest number of points of `torque_curve_nm`.
pub const TORQUE_CURVE_MAX_POINTS: usize = 1000;

impl Operating {
    /// The speed weight at input speed `rpm` ([`Operating::speed_weights`]):
    /// linear between the points, 0 outside them; 1 without weights.
    pub fn speed_weight_at_rpm(&self, rpm: f64) -> f64 {
        self.speed_weights
            .as_ref()
            .map_or(1.0, |w| linear_zero_outside(w, rpm))
    }

    /// The input torque T1 at input speed `rpm` (N m on the input shaft):
    /// the constant torque, or the curve's. NaN for a dimensionless design
    /// (its load is `f1`, `f2`).
    pub fn torque_at_rpm(&self, rpm: f64) -> f64 {
        self.torque.as_ref().map_or(f64::NAN, |t| t.at_rpm(rpm))
    }

    /// Whether the torque is the same at every speed (no curve; also a
    /// dimensionless design, whose loads are fixed).
    pub fn torque_is_constant(&self) -> bool {
        !matches!(self.torque, Some(InputTorque::Curve(_)))
    }

    /// The torque curve, when the design gives one.
    pub fn torque_curve(&self) -> Option<&TorqueCurve> {
        match &self.torque {
            Some(InputTorque::Curve(c)) => Some(c),
            _ => None,
        }
    }

    /// `(rpm, N m)` at the band's ends and at every speed inside the band
    /// where the curve changes its rule (its points; the motor's base
    /// speed), ascending and without repeats: where a rating that is
    /// monotone in the torque between them takes its worst case (between
    /// the motor's base speed and the top speed the torque is `P / omega`,
    /// not linear). One point for a single-speed band; empty for a
    /// dimensionless design.
    pub fn torque_points_in_band(&self) -> Vec<(f64, f64)> {
        let (Some(t), Some([lo, hi])) = (&self.torque, self.speed_rpm) else {
            return Vec::new();
        };
        let mut rpm = vec![lo];
        if let InputTorque::Curve(c) = t {
            rpm.extend(c.knees_rpm().into_iter().filter(|&n| n > lo && n < hi));
        }
        if hi > lo {
            rpm.push(hi);
        }
        rpm.into_iter().map(|n| (n, t.at_rpm(n))).collect()
    }

    /// The largest input torque over the band, N m (the constant torque;
    /// NaN for a dimensionless design): the design torque of a curve
    /// ([`super::PhysicalSpec::torque_nm`]).
    pub fn max_torque_in_band_nm(&self) -> f64 {
        self.torque_points_in_band()
            .iter()
            .map(|p| p.1)
            .fold(f64::NAN, f64::max)
    }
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
    pub(super) torque_curve_nm: Option<Vec<Vec<f64>>>,
    pub(super) peak_torque_nm: Option<f64>,
    pub(super) base_speed_rpm: Option<f64>,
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
            torque: None,
            speed_weights: None,
        });
    };
    for (key, present) in [
        ("input_torque_nm", op.input_torque_nm.is_some()),
        ("input_power_kw", op.input_power_kw.is_some()),
        ("input_speed_rpm", op.input_speed_rpm.is_some()),
        ("torque_curve_nm", op.torque_curve_nm.is_some()),
        ("peak_torque_nm", op.peak_torque_nm.is_some()),
        ("base_speed_rpm", op.base_speed_rpm.is_some()),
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
        torque: None,
        speed_weights: None,
    })
}

pub(super) fn check_operating_physical(
    raw: Option<RawOperating>,
    origin: &Path,
) -> Result<(f64, Operating)> {
    let why = "required in physical form";
    let mut op = raw.ok_or_else(|| {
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
        .take()
        .ok_or_else(|| missing(origin, "operating.input_speed_rpm", why))?;
    let speed_rpm = check_band_or_value("operating.input_speed_rpm", speed)?;
    let (torque, input_power_kw) = check_load(&op, speed_rpm, origin)?;
    let operating = Operating {
        omega1: None,
        speed_rpm: Some(speed_rpm),
        input_power_kw,
        torque: Some(torque),
        speed_weights: None,
    };
    Ok((operating.max_torque_in_band_nm(), operating))
}

/// The load of a physical `[operating]` section over the band `band`
/// (rpm): exactly one of `input_torque_nm`, `input_power_kw` (alone),
/// `torque_curve_nm`, or `peak_torque_nm` + `base_speed_rpm` (with an
/// optional `input_power_kw`). Returns the torque and the power of the
/// power-alone form.
fn check_load(
    op: &RawOperating,
    band: [f64; 2],
    origin: &Path,
) -> Result<(InputTorque, Option<f64>)> {
    let motor = op.peak_torque_nm.is_some() || op.base_speed_rpm.is_some();
    let ways: Vec<&str> = [
        ("`operating.input_torque_nm`", op.input_torque_nm.is_some()),
        (
            "`operating.input_power_kw`",
            op.input_power_kw.is_some() && !motor,
        ),
        ("`operating.torque_curve_nm`", op.torque_curve_nm.is_some()),
        ("`operating.peak_torque_nm` + `base_speed_rpm`", motor),
    ]
    .into_iter()
    .filter_map(|(k, given)| given.then_some(k))
    .collect();
    if ways.len() > 1 {
        return Err(structural(
            origin,
            format!(
                "load given {} ways ({}): give exactly one (not both) of \
                 `operating.input_torque_nm`, \
                 `operating.input_power_kw` (the constant torque that transmits it at the top \
                 speed), `operating.torque_curve_nm`, or `operating.peak_torque_nm` + \
                 `operating.base_speed_rpm` (with an optional `operating.input_power_kw` above \
                 the base speed)",
                ways.len(),
                ways.join(", ")
            ),
        ));
    }
    let torque =
        |field: &str, t: f64| check_interval(field, t, (0.0, false), (INPUT_TORQUE_NM_MAX, true));
    let power = |p: f64| {
        check_interval(
            "operating.input_power_kw",
            p,
            (0.0, false),
            (INPUT_POWER_KW_MAX, true),
        )
    };
    if let Some(t) = op.input_torque_nm {
        return Ok((
            InputTorque::Constant(torque("operating.input_torque_nm", t)?),
            None,
        ));
    }
    if let Some(points) = &op.torque_curve_nm {
        let curve = check_points("operating.torque_curve_nm", points, band)?;
        return Ok((InputTorque::Curve(curve), None));
    }
    if motor {
        let (Some(t), Some(n)) = (op.peak_torque_nm, op.base_speed_rpm) else {
            let (has, lacks) = if op.peak_torque_nm.is_some() {
                ("peak_torque_nm", "operating.base_speed_rpm")
            } else {
                ("base_speed_rpm", "operating.peak_torque_nm")
            };
            return Err(missing(
                origin,
                lacks,
                &format!("a motor curve gives operating.{has} together with it"),
            ));
        };
        let peak = torque("operating.peak_torque_nm", t)?;
        let base = check_positive("operating.base_speed_rpm", n)?;
        // The peak torque's power at the base speed, kW.
        let corner_kw = peak * (base * std::f64::consts::TAU / 60.0) / 1e3;
        let power_kw = match op.input_power_kw {
            None => corner_kw,
            Some(p) => {
                let p = power(p)?;
                if p > corner_kw * (1.0 + 1e-12) {
                    return Err(Error::invalid(
                        "operating.input_power_kw",
                        p,
                        format!(
                            "a power in (0, {corner_kw}] kW: at most the peak torque's power at \
                             the base speed, peak_torque_nm 2 pi base_speed_rpm / 60 (above \
                             the base speed the torque would exceed the peak)"
                        ),
                    ));
                }
                p
            }
        };
        let curve = TorqueCurve::Motor {
            peak_torque_nm: peak,
            base_speed_rpm: base,
            power_kw,
        };
        return Ok((InputTorque::Curve(curve), None));
    }
    if let Some(p) = op.input_power_kw {
        let p = power(p)?;
        // T = P / w at the top speed, N m (P in W, w in rad/s).
        let w_hi = band[1] * std::f64::consts::TAU / 60.0;
        return Ok((InputTorque::Constant(p * 1e3 / w_hi), Some(p)));
    }
    Err(missing(
        origin,
        "operating.input_torque_nm",
        "required in physical form, or give operating.input_power_kw, \
         operating.torque_curve_nm, or operating.peak_torque_nm + operating.base_speed_rpm",
    ))
}

/// The points of a torque curve named `field` (`operating.torque_curve_nm`,
/// a load case's): 2 to [`TORQUE_CURVE_MAX_POINTS`] pairs `[rpm, N m]`,
/// rpm >= 0 strictly ascending, torque in (0, 1e9], the band `band` (rpm)
/// inside the first and the last rpm.
pub(super) fn check_points(
    field: &str,
    points: &[Vec<f64>],
    band: [f64; 2],
) -> Result<TorqueCurve> {
    if !(2..=TORQUE_CURVE_MAX_POINTS).contains(&points.len()) {
        return Err(Error::invalid(
            field,
            format!("{} points", points.len()),
            format!(
                "2 to {TORQUE_CURVE_MAX_POINTS} points [rpm, N m] (a constant torque is \
                 operating.input_torque_nm)"
            ),
        ));
    }
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let [rpm, t]: [f64; 2] = p.as_slice().try_into().map_err(|_| {
            Error::invalid(
                format!("{field}[{i}]"),
                fmt_list(p),
                "a pair [input speed rpm, input torque N m]",
            )
        })?;
        let rpm = check_non_negative(&format!("{field}[{i}][0]"), rpm)?;
        let t = check_interval(
            &format!("{field}[{i}][1]"),
            t,
            (0.0, false),
            (INPUT_TORQUE_NM_MAX, true),
        )?;
        if let Some(prev) = out.last()
            && rpm <= prev[0]
        {
            return Err(Error::invalid(
                format!("{field}[{i}][0]"),
                rpm,
                format!(
                    "an input speed above the previous point's {} rpm (the points ascend in rpm)",
                    prev[0]
                ),
            ));
        }
        out.push([rpm, t]);
    }
    let (first, last) = (out[0][0], out[out.len() - 1][0]);
    if band[0] < first || band[1] > last {
        return Err(Error::invalid(
            field,
            format!("points from {first} to {last} rpm"),
            format!(
                "points that cover the band [{}, {}] rpm (the \
                 curve is not extrapolated)",
                band[0], band[1]
            ),
        ));
    }
    Ok(TorqueCurve::Points { points: out })
}

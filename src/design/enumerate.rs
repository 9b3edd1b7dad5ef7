//! Exhaustive enumeration of two-stage tooth sets `(z1, z2, z3, z4)`.
//!
//! Stage 1 is gear 1 (input pinion) driving gear 2; stage 2 is gear 3
//! driving gear 4; gears 2 and 3 share the intermediate shaft. The overall
//! ratio is `i = (z2 / z1) (z4 / z3)` (speed in / speed out, > 1 for a
//! reducer). A set is kept when
//!
//! * `|i - I| / I <= tol`, decided in exact integer arithmetic:
//!   `|z2 z4 D - N z1 z3| tol_D <= tol_N N z1 z3` with `I = N / D` and
//!   `tol = tol_N / tol_D` (no rounding at the boundary);
//! * every tooth count is in [`EnumerateSettings::teeth`];
//! * each stage ratio `u1 = z2 / z1`, `u2 = z4 / z3` is in
//!   [`EnumerateSettings::stage_ratio`];
//! * no gear is undercut ([`Gear::undercut`]) unless
//!   [`EnumerateSettings::allow_undercut`]: an undercut gear is cured by the
//!   smallest positive profile shift (a multiple of 0.01) that clears it,
//!   with the mate shifted by the opposite amount (an x-zero, "V-zero" pair:
//!   working centre distance and pressure angle unchanged), provided the
//!   mate stays free of undercut (at 20 deg the limit is 17.097 teeth, so a
//!   17-tooth pinion gets x = 0.01, and a pair with both gears undercut,
//!   such as 17:17, is rejected);
//! * the transverse contact ratio ([`Mesh::contact_ratio`]) of each stage is
//!   at least [`EnumerateSettings::min_contact_ratio`], and neither stage has
//!   involute interference ([`Mesh::interference`]).
//!
//! Contact ratio, undercut and interference do not depend on the module,
//! so the stage checks use module 1 and hold for any module.
//!
//! The search loops `z1`, `z2`, `z3` and solves the tolerance inequality for
//! the admissible `z4` interval directly; stage checks are computed once per
//! `(pinion, wheel)` pair into a table, so the whole space 12..150 takes a
//! fraction of a second.

use crate::error::{Error, Result, check_range};
use crate::geometry::{Gear, Mesh};
use crate::phasing::{PhasingRule, gcd};
use serde::Serialize;
use std::fmt;

/// Largest numerator or denominator accepted in a [`Rational`] (10^15):
/// keeps every product in the exact tolerance test inside `u128` for tooth
/// counts up to [`MAX_TEETH`].
pub const MAX_RATIONAL_TERM: u64 = 1_000_000_000_000_000;

/// Largest tooth count the enumeration accepts.
pub const MAX_TEETH: u32 = 1000;

/// A non-negative exact fraction `num / den`, used for the target ratio and
/// the relative tolerance so that the acceptance test has no rounding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct Rational {
    /// Numerator.
    pub num: u64,
    /// Denominator (> 0 in a valid value).
    pub den: u64,
}

impl Rational {
    /// `num / den` reduced to lowest terms (`den` must be > 0; a zero
    /// denominator is kept as is and rejected by [`EnumerateSettings::check`]).
    pub fn new(num: u64, den: u64) -> Rational {
        let g = gcd(num, den);
        if g > 1 {
            Rational {
                num: num / g,
                den: den / g,
            }
        } else {
            Rational { num, den }
        }
    }

    /// Parse a non-negative decimal exactly, reduced to lowest terms:
    /// `"2.57"` -> 257/100, `"3"` -> 3/1, `"0.010"` -> 1/100, `".5"` -> 1/2.
    /// A decimal exponent is accepted (`"1e-2"` -> 1/100, `"2.5E1"` -> 25/1).
    /// Signs, `inf`/`nan`, and values whose reduced numerator or denominator
    /// exceeds [`MAX_RATIONAL_TERM`] are rejected; errors name `field`.
    pub fn parse_decimal(field: &str, s: &str) -> Result<Rational> {
        const EXPECTED: &str = "a non-negative decimal such as 2.57, 3 or 1e-2 \
                                (at most 15 significant digits)";
        let bad = || Error::invalid(field, format!("{s:?}"), EXPECTED);
        let t = s.trim();
        let (mantissa, exponent) = match t.find(['e', 'E']) {
            Some(k) => {
                let e = &t[k + 1..];
                let digits = e.strip_prefix(['+', '-']).unwrap_or(e);
                if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
                    return Err(bad());
                }
                (&t[..k], e.parse::<i32>().map_err(|_| bad())?)
            }
            None => (t, 0),
        };
        let (int_part, frac_part) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        let all_digits = |p: &str| p.bytes().all(|b| b.is_ascii_digit());
        if int_part.len() + frac_part.len() == 0 || !all_digits(int_part) || !all_digits(frac_part)
        {
            return Err(bad());
        }
        // Drop leading zeros so that "0.000001" does not count as 7 digits.
        let digits = format!("{int_part}{frac_part}");
        let digits = digits.trim_start_matches('0');
        let mut num: u64 = if digits.is_empty() {
            0
        } else {
            digits.parse().map_err(|_| bad())?
        };
        let scale = exponent - i32::try_from(frac_part.len()).map_err(|_| bad())?;
        let mut den: u64 = 1;
        let pow10 = |k: i32| 10u64.checked_pow(k.unsigned_abs()).ok_or_else(bad);
        if num != 0 {
            if scale >= 0 {
                num = num.checked_mul(pow10(scale)?).ok_or_else(bad)?;
            } else {
                // Cancel trailing zeros first so "1.500" stays small.
                let mut scale = scale;
                while scale < 0 && num.is_multiple_of(10) {
                    num /= 10;
                    scale += 1;
                }
                den = pow10(scale)?;
            }
        }
        let r = Rational::new(num, den);
        if r.num > MAX_RATIONAL_TERM || r.den > MAX_RATIONAL_TERM {
            return Err(bad());
        }
        Ok(r)
    }

    /// The value as `f64` (nearest double to `num / den` for terms below 2^53).
    pub fn to_f64(&self) -> f64 {
        self.num as f64 / self.den as f64
    }
}

impl fmt::Display for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

/// What to enumerate and which classic filters to apply (module docs).
/// Build with [`EnumerateSettings::new`] and adjust the public fields;
/// [`enumerate`] validates them with [`EnumerateSettings::check`].
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct EnumerateSettings {
    /// Target overall ratio `I = (z2 / z1)(z4 / z3)`, exact (> 0).
    pub ratio: Rational,
    /// Relative tolerance on the overall ratio, `|i - I| / I <= tolerance`,
    /// exact, in `[0, 1)` (default 1/100). Zero asks for the exact ratio.
    pub tolerance: Rational,
    /// Inclusive tooth-count bounds `(lo, hi)` for all four gears,
    /// `5 <= lo <= hi <= 1000` (default `(17, 150)`, the undercut-free range
    /// of 20 deg full-depth teeth).
    pub teeth: (u32, u32),
    /// Inclusive bounds `(lo, hi)` on each stage ratio `u1 = z2 / z1` and
    /// `u2 = z4 / z3` (dimensionless, `0 < lo <= hi`; default `(1.0, 7.0)`).
    pub stage_ratio: (f64, f64),
    /// Accept undercut gears as cut (zero profile shift) instead of curing
    /// them by profile shift (default `false`).
    pub allow_undercut: bool,
    /// Minimum transverse contact ratio of each stage, in `[1, 2.5]`
    /// (default 1.2).
    pub min_contact_ratio: f64,
    /// Generating pressure angle, deg, in `[10, 35]` (default 20).
    pub pressure_angle_deg: f64,
}

impl EnumerateSettings {
    /// Defaults for target ratio `ratio`: tolerance 1/100, teeth 17..=150,
    /// stage ratios in [1, 7], no undercut, contact ratio >= 1.2, 20 deg.
    pub fn new(ratio: Rational) -> Self {
        EnumerateSettings {
            ratio,
            tolerance: Rational { num: 1, den: 100 },
            teeth: (17, 150),
            stage_ratio: (1.0, 7.0),
            allow_undercut: false,
            min_contact_ratio: 1.2,
            pressure_angle_deg: 20.0,
        }
    }

    /// Validate every field; the error names the field (`ratio`,
    /// `tolerance`, `teeth`, `stage_ratio`, `min_contact_ratio`,
    /// `pressure_angle_deg`), the value and the valid range.
    pub fn check(&self) -> Result<()> {
        let terms_ok = |r: &Rational| r.num <= MAX_RATIONAL_TERM && r.den <= MAX_RATIONAL_TERM;
        let r = self.ratio;
        if r.num == 0 || r.den == 0 || !terms_ok(&r) {
            return Err(Error::invalid(
                "ratio",
                r,
                format!("a ratio > 0 with numerator and denominator <= {MAX_RATIONAL_TERM}"),
            ));
        }
        let t = self.tolerance;
        if t.den == 0 || t.num >= t.den || !terms_ok(&t) {
            return Err(Error::invalid(
                "tolerance",
                t,
                format!(
                    "a relative tolerance in [0, 1) with numerator and denominator <= {MAX_RATIONAL_TERM}"
                ),
            ));
        }
        let (lo, hi) = self.teeth;
        if lo < 5 || lo > hi || hi > MAX_TEETH {
            return Err(Error::invalid(
                "teeth",
                format!("[{lo}, {hi}]"),
                format!("integer bounds with 5 <= lo <= hi <= {MAX_TEETH}"),
            ));
        }
        let (ulo, uhi) = self.stage_ratio;
        if !(ulo.is_finite() && uhi.is_finite() && ulo > 0.0 && ulo <= uhi) {
            return Err(Error::invalid(
                "stage_ratio",
                format!("[{ulo}, {uhi}]"),
                "finite bounds with 0 < lo <= hi",
            ));
        }
        check_range("min_contact_ratio", self.min_contact_ratio, 1.0, 2.5)?;
        check_range("pressure_angle_deg", self.pressure_angle_deg, 10.0, 35.0)?;
        self.check_reachable()
    }

    /// The target band `I (1 +/- tolerance)` must meet the overall ratios
    /// the bounds allow: each stage ratio lies in `[max(lo_u, lo_z / hi_z),
    /// min(hi_u, hi_z / lo_z)]`, so the overall ratio lies within that
    /// interval squared.
    fn check_reachable(&self) -> Result<()> {
        let (zlo, zhi) = (f64::from(self.teeth.0), f64::from(self.teeth.1));
        let (ulo, uhi) = self.stage_ratio;
        let (smin, smax) = (ulo.max(zlo / zhi), uhi.min(zhi / zlo));
        let target = self.ratio.num as f64 / self.ratio.den as f64;
        let t = self.tolerance.num as f64 / self.tolerance.den as f64;
        let (lo, hi) = (target * (1.0 - t), target * (1.0 + t));
        if smin > smax || hi < smin * smin || lo > smax * smax {
            return Err(Error::invalid(
                "ratio",
                self.ratio,
                format!(
                    "a ratio the bounds can reach: stage ratios {:.4}..{:.4} (stage_ratio [{ulo}, {uhi}], \
                     teeth [{zlo}, {zhi}]) give overall ratios {:.4}..{:.4}",
                    smin,
                    smax,
                    smin * smin,
                    smax * smax
                ),
            ));
        }
        Ok(())
    }
}

/// One admissible tooth set with its ratio, phasing and mesh facts.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ToothSet {
    /// Tooth counts `[z1, z2, z3, z4]`: stage 1 is gear 1 driving gear 2,
    /// stage 2 is gear 3 driving gear 4; gears 2 and 3 share a shaft.
    pub teeth: [u32; 4],
    /// Overall ratio `i = z2 z4 / (z1 z3)` (dimensionless).
    pub ratio: f64,
    /// Signed relative ratio error `(i - I) / I` (positive: slower output
    /// than the target), computed from the exact integer residual.
    pub ratio_error: f64,
    /// Phasing range `Phi_2 = gcd(z2, z3) / z2` (fraction of a stage-2 mesh
    /// cycle; see [`PhasingRule`]): 1 means the stage phasing is fully
    /// adjustable, small values mean phasing hardly matters.
    pub phasing_range: f64,
    /// Hunting-tooth flags `[gcd(z1, z2) == 1, gcd(z3, z4) == 1]`: every
    /// tooth of the pinion meets every tooth of the wheel.
    pub hunting: [bool; 2],
    /// Transverse contact ratios `[eps1, eps2]` of the two stages
    /// (dimensionless, with the profile shifts below).
    pub contact_ratio: [f64; 2],
    /// Profile shift coefficients `[x1, x2, x3, x4]`, in modules; each
    /// stage's pair sums to zero (V-zero), all zero unless a gear needed
    /// curing of undercut.
    pub profile_shift: [f64; 4],
    /// Stage ratios `[u1, u2] = [z2 / z1, z4 / z3]` (dimensionless).
    pub stage_ratio: [f64; 2],
}

/// Stage facts of one admissible `(pinion, wheel)` pair.
#[derive(Debug, Clone, Copy)]
struct StagePair {
    contact_ratio: f64,
    shift_pinion: f64,
    shift_wheel: f64,
}

/// Admissible stage pairs over the teeth range, row = driving gear,
/// column = driven gear.
struct StageTable {
    lo: u32,
    n: usize,
    cells: Vec<Option<StagePair>>,
}

impl StageTable {
    fn build(s: &EnumerateSettings) -> StageTable {
        let (lo, hi) = s.teeth;
        let n = (hi - lo + 1) as usize;
        let mut cells = Vec::with_capacity(n * n);
        for zp in lo..=hi {
            for zw in lo..=hi {
                let u = f64::from(zw) / f64::from(zp);
                let ok = u >= s.stage_ratio.0 && u <= s.stage_ratio.1;
                cells.push(if ok { stage_pair(zp, zw, s) } else { None });
            }
        }
        StageTable { lo, n, cells }
    }

    fn get(&self, zp: u32, zw: u32) -> Option<StagePair> {
        self.cells[(zp - self.lo) as usize * self.n + (zw - self.lo) as usize]
    }
}

/// Undercut cure, filters and contact ratio of one stage (module 1).
fn stage_pair(zp: u32, zw: u32, s: &EnumerateSettings) -> Option<StagePair> {
    let alpha = s.pressure_angle_deg;
    let gear = |z, x| Gear::new(z, 1.0, alpha, x).ok();
    let (xp, xw) = if s.allow_undercut {
        (0.0, 0.0)
    } else {
        match (gear(zp, 0.0)?.undercut(), gear(zw, 0.0)?.undercut()) {
            (false, false) => (0.0, 0.0),
            (true, false) => {
                let x = cure_shift(zp, alpha)?;
                (x, -x)
            }
            // Only possible for a stage ratio below 1: cure the smaller wheel.
            (false, true) => {
                let x = cure_shift(zw, alpha)?;
                (-x, x)
            }
            // An x-zero shift cannot clear both gears.
            (true, true) => return None,
        }
    };
    let pinion = gear(zp, xp)?;
    let wheel = gear(zw, xw)?;
    if !s.allow_undercut && (pinion.undercut() || wheel.undercut()) {
        return None;
    }
    let mesh = Mesh::new(pinion, wheel).ok()?;
    if mesh.interference || mesh.contact_ratio < s.min_contact_ratio {
        return None;
    }
    Some(StagePair {
        contact_ratio: mesh.contact_ratio,
        shift_pinion: xp,
        shift_wheel: xw,
    })
}

/// Smallest profile shift, a multiple of 0.01 modules, that frees a `z`-tooth
/// gear of undercut: `x >= 1 - z sin^2(alpha) / 2` rounded up. `None` when
/// no shift up to 1 gives a valid, undercut-free gear (pointed tip).
fn cure_shift(z: u32, pressure_angle_deg: f64) -> Option<f64> {
    let sin = pressure_angle_deg.to_radians().sin();
    let exact = 1.0 - f64::from(z) * sin * sin / 2.0;
    // The formula's rounding is confirmed against Gear::undercut itself.
    let start = ((exact * 100.0 - 1e-9).ceil().max(0.0)) as i32;
    (start..=100).find_map(|k| {
        let x = f64::from(k) / 100.0;
        let g = Gear::new(z, 1.0, pressure_angle_deg, x).ok()?;
        (!g.undercut()).then_some(x)
    })
}

/// Exact tolerance test `|z2 z4 D - N z1 z3| tol_D <= tol_N N z1 z3`
/// (terms bounded by [`EnumerateSettings::check`], so no `u128` overflow).
fn within_tolerance(teeth: [u32; 4], ratio: Rational, tolerance: Rational) -> bool {
    let [z1, z2, z3, z4] = teeth.map(u128::from);
    let (n, d) = (u128::from(ratio.num), u128::from(ratio.den));
    let residual = (z2 * z4 * d).abs_diff(n * z1 * z3);
    residual * u128::from(tolerance.den) <= u128::from(tolerance.num) * n * z1 * z3
}

/// Every tooth set admitted by `s` (module docs), ordered by `|ratio_error|`
/// ascending (compared exactly), then by `teeth` lexicographically.
/// Invalid settings are an error naming the field; an empty list is a
/// legitimate answer. [`enumerate_sorted`] gives the same sets without
/// building them all at once.
pub fn enumerate(s: &EnumerateSettings) -> Result<Vec<ToothSet>> {
    Ok(enumerate_sorted(s)?.iter().collect())
}

/// The admitted sets of [`enumerate`], sorted, each built into a
/// [`ToothSet`] only when iterated: 32 bytes per set instead of a full
/// record, for streaming large enumerations.
pub struct Enumeration {
    found: Vec<Candidate>,
    table: StageTable,
    ratio: Rational,
}

impl Enumeration {
    /// Number of sets.
    pub fn len(&self) -> usize {
        self.found.len()
    }

    /// Whether no set was admitted.
    pub fn is_empty(&self) -> bool {
        self.found.is_empty()
    }

    /// The sets in [`enumerate`]'s order.
    pub fn iter(&self) -> impl Iterator<Item = ToothSet> + '_ {
        self.found
            .iter()
            .map(|c| tooth_set(c.teeth, self.ratio, &self.table))
    }
}

/// Bytes held per admitted set by [`enumerate_sorted`] (the sort key and
/// teeth), and by [`enumerate`] (plus the full record).
pub const BYTES_PER_SORTED_SET: u64 = std::mem::size_of::<Candidate>() as u64;

/// Bytes of one [`ToothSet`] record.
pub const BYTES_PER_SET: u64 = std::mem::size_of::<ToothSet>() as u64;

/// Sorted admitted sets of `s` (see [`enumerate`] and [`Enumeration`]).
pub fn enumerate_sorted(s: &EnumerateSettings) -> Result<Enumeration> {
    s.check()?;
    let table = StageTable::build(s);
    let (lo, hi) = s.teeth;
    let (n, d) = (u128::from(s.ratio.num), u128::from(s.ratio.den));
    let (tn, td) = (u128::from(s.tolerance.num), u128::from(s.tolerance.den));
    // Candidates are kept small for the sort; sets are built afterwards.
    let mut found: Vec<Candidate> = Vec::new();
    for z1 in lo..=hi {
        for z2 in lo..=hi {
            if table.get(z1, z2).is_none() {
                continue;
            }
            // z4 interval from |a z4 - b| td <= tn b, with a = z2 D, b = N z1 z3:
            // b (td - tn) <= a td z4 <= b (td + tn).
            let a = u128::from(z2) * d;
            let a_td = a * td;
            for z3 in lo..=hi {
                let b = n * u128::from(z1 * z3);
                let z4_min = (b * (td - tn)).div_ceil(a_td);
                if z4_min > u128::from(hi) {
                    break; // grows with z3
                }
                let z4_max = b * (td + tn) / a_td;
                let first = z4_min.max(u128::from(lo)) as u32;
                let last = z4_max.min(u128::from(hi)) as u32;
                for z4 in first..=last {
                    if table.get(z3, z4).is_some() {
                        let teeth = [z1, z2, z3, z4];
                        debug_assert!(within_tolerance(teeth, s.ratio, s.tolerance));
                        found.push(Candidate {
                            residual: (a * u128::from(z4)).abs_diff(b),
                            teeth,
                        });
                    }
                }
            }
        }
    }
    // |ratio_error| = residual / (N z1 z3); N cancels in the cross product.
    let q = |c: &Candidate| u128::from(c.teeth[0] * c.teeth[2]);
    found.sort_unstable_by(|x, y| {
        (x.residual * q(y))
            .cmp(&(y.residual * q(x)))
            .then_with(|| x.teeth.cmp(&y.teeth))
    });
    Ok(Enumeration {
        found,
        table,
        ratio: s.ratio,
    })
}

/// Estimated number of sets [`enumerate`] admits, before enumerating, in
/// O(n^2) for n tooth counts: for every stage 1 `(z1, z2)` within the stage
/// ratio bounds, the `(z3, z4)` area where `z4 / z3` meets the overall
/// tolerance and the stage ratio bounds, `z3` and `z4` in the teeth range
/// (each widened by half a tooth). The mesh filters (undercut, contact
/// ratio, interference) are not applied; they remove few sets, and the
/// estimate is within a few per cent of the count (881,236 against the
/// 886,051 sets of 2.57 +/- 1 % over 17..150); an exact ratio (tolerance
/// 0) estimates 0.
/// Invalid settings are an error naming the field.
pub fn estimate_sets(s: &EnumerateSettings) -> Result<f64> {
    s.check()?;
    let (lo, hi) = s.teeth;
    let (l, h) = (f64::from(lo) - 0.5, f64::from(hi) + 0.5);
    let target = s.ratio.to_f64();
    let tol = s.tolerance.to_f64();
    let (ulo, uhi) = s.stage_ratio;
    let mut total = 0.0;
    for z1 in lo..=hi {
        for z2 in lo..=hi {
            let u1 = f64::from(z2) / f64::from(z1);
            if u1 < ulo || u1 > uhi {
                continue;
            }
            let r = target / u1;
            let (p, q) = ((r * (1.0 - tol)).max(ulo), (r * (1.0 + tol)).min(uhi));
            if p <= q {
                total += band_area(p, q, l, h);
            }
        }
    }
    Ok(total)
}

/// Area of `{(x, y): l <= x <= h, l <= y <= h, p x <= y <= q x}` for
/// `0 < p <= q`: the integral over `x` of the concave piecewise-linear
/// `max(0, min(q x, h) - max(p x, l))`, exact by the trapezoid rule between
/// its breakpoints.
fn band_area(p: f64, q: f64, l: f64, h: f64) -> f64 {
    let f = |x: f64| (q * x).min(h) - (p * x).max(l);
    let mut xs = [l, h, h / q, l / p, l / q, h / p];
    for x in &mut xs {
        *x = x.clamp(l, h);
    }
    xs.sort_by(f64::total_cmp);
    xs.windows(2)
        .map(|w| 0.5 * (w[1] - w[0]) * (f(w[0]).max(0.0) + f(w[1]).max(0.0)))
        .sum()
}

/// An accepted tooth set before sorting: `residual = |z2 z4 D - N z1 z3|`.
struct Candidate {
    residual: u128,
    teeth: [u32; 4],
}

/// The full record of an accepted set (both stages are in `table`).
fn tooth_set(teeth: [u32; 4], ratio: Rational, table: &StageTable) -> ToothSet {
    let [z1, z2, z3, z4] = teeth;
    let stage1 = table.get(z1, z2).expect("accepted stage 1");
    let stage2 = table.get(z3, z4).expect("accepted stage 2");
    let zz = u128::from(z2 * z4) * u128::from(ratio.den);
    let b = u128::from(ratio.num) * u128::from(z1 * z3);
    let residual = zz.abs_diff(b) as f64;
    let signed = if zz >= b { residual } else { -residual };
    ToothSet {
        teeth,
        ratio: f64::from(z2 * z4) / f64::from(z1 * z3),
        ratio_error: signed / b as f64,
        phasing_range: PhasingRule::new(z2, z3).phasing_range,
        hunting: [
            gcd(u64::from(z1), u64::from(z2)) == 1,
            gcd(u64::from(z3), u64::from(z4)) == 1,
        ],
        contact_ratio: [stage1.contact_ratio, stage2.contact_ratio],
        profile_shift: [
            stage1.shift_pinion,
            stage1.shift_wheel,
            stage2.shift_pinion,
            stage2.shift_wheel,
        ],
        stage_ratio: [f64::from(z2) / f64::from(z1), f64::from(z4) / f64::from(z3)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;
    use std::time::Instant;

    fn settings(ratio: &str) -> EnumerateSettings {
        EnumerateSettings::new(Rational::parse_decimal("ratio", ratio).unwrap())
    }

    fn field(e: Error) -> String {
        match e {
            Error::Invalid { field, .. } => field,
            other => panic!("{other}"),
        }
    }

    /// Naive reference for one stage, written independently of
    /// `stage_pair`: search the pinion shift upwards in 0.01 steps.
    fn naive_stage(zp: u32, zw: u32, s: &EnumerateSettings) -> Option<(f64, f64, f64)> {
        let u = zw as f64 / zp as f64;
        if u < s.stage_ratio.0 || u > s.stage_ratio.1 {
            return None;
        }
        let a = s.pressure_angle_deg;
        let mut x = 0.0;
        if !s.allow_undercut {
            x = (0..=100)
                .map(|k| k as f64 / 100.0)
                .find(|&x| Gear::new(zp, 1.0, a, x).is_ok_and(|g| !g.undercut()))?;
        }
        let p = Gear::new(zp, 1.0, a, x).ok()?;
        let w = Gear::new(zw, 1.0, a, -x).ok()?;
        if !s.allow_undercut && w.undercut() {
            return None;
        }
        let m = Mesh::new(p, w).ok()?;
        (!m.interference && m.contact_ratio >= s.min_contact_ratio).then_some((
            m.contact_ratio,
            x,
            -x,
        ))
    }

    /// Naive 4-nested loop with an f64 ratio test (stage ratios >= 1 only).
    fn brute_force(s: &EnumerateSettings) -> BTreeMap<[u32; 4], ToothSet> {
        let (lo, hi) = s.teeth;
        let target = s.ratio.to_f64();
        let tol = s.tolerance.to_f64();
        let mut out = BTreeMap::new();
        for z1 in lo..=hi {
            for z2 in lo..=hi {
                for z3 in lo..=hi {
                    for z4 in lo..=hi {
                        let i = (z2 as f64 / z1 as f64) * (z4 as f64 / z3 as f64);
                        if ((i - target) / target).abs() > tol {
                            continue;
                        }
                        let (Some(a), Some(b)) = (naive_stage(z1, z2, s), naive_stage(z3, z4, s))
                        else {
                            continue;
                        };
                        let g = |p: u32, q: u32| crate::phasing::gcd(p as u64, q as u64);
                        out.insert(
                            [z1, z2, z3, z4],
                            ToothSet {
                                teeth: [z1, z2, z3, z4],
                                ratio: i,
                                ratio_error: (i - target) / target,
                                phasing_range: g(z2, z3) as f64 / z2 as f64,
                                hunting: [g(z1, z2) == 1, g(z3, z4) == 1],
                                contact_ratio: [a.0, b.0],
                                profile_shift: [a.1, a.2, b.1, b.2],
                                stage_ratio: [z2 as f64 / z1 as f64, z4 as f64 / z3 as f64],
                            },
                        );
                    }
                }
            }
        }
        out
    }

    #[test]
    fn matches_brute_force_on_a_small_space() {
        let mut s = settings("2.57");
        s.teeth = (17, 40);
        let fast = enumerate(&s).unwrap();
        let slow = brute_force(&s);
        eprintln!(
            "ratio 2.57, teeth 17..40: {} sets (brute force {})",
            fast.len(),
            slow.len()
        );
        assert!(!fast.is_empty());
        assert_eq!(fast.len(), slow.len());
        for set in &fast {
            let want = &slow[&set.teeth];
            assert_eq!(set.hunting, want.hunting, "{:?}", set.teeth);
            assert_eq!(set.profile_shift, want.profile_shift, "{:?}", set.teeth);
            assert_eq!(set.contact_ratio, want.contact_ratio, "{:?}", set.teeth);
            assert_eq!(set.stage_ratio, want.stage_ratio, "{:?}", set.teeth);
            assert_eq!(set.phasing_range, want.phasing_range, "{:?}", set.teeth);
            assert!((set.ratio - want.ratio).abs() < 1e-12);
            assert!((set.ratio_error - want.ratio_error).abs() < 1e-12);
        }
        // 17 teeth are marginally undercut at x = 0 (limit 17.097): cured by 0.01.
        assert!(
            fast.iter()
                .any(|t| t.teeth[0] == 17 && t.profile_shift[..2] == [0.01, -0.01])
        );
    }

    #[test]
    fn output_is_sorted_by_error_then_teeth() {
        let mut s = settings("2.57");
        s.teeth = (17, 60);
        let sets = enumerate(&s).unwrap();
        // Exact key: |ratio_error| = |z2 z4 - 2.57 z1 z3| / (2.57 z1 z3).
        let key = |t: &ToothSet| {
            let [z1, z2, z3, z4] = t.teeth.map(i64::from);
            ((100 * z2 * z4 - 257 * z1 * z3).abs(), z1 * z3)
        };
        for w in sets.windows(2) {
            let ((ra, qa), (rb, qb)) = (key(&w[0]), key(&w[1]));
            assert!((ra * qb, w[0].teeth) < (rb * qa, w[1].teeth), "{w:?}");
            assert!(w[0].ratio_error.abs() <= w[1].ratio_error.abs() * (1.0 + 1e-12));
        }
        // Ties in |ratio_error| exist and are ordered by teeth.
        assert!(
            sets.windows(2)
                .any(|w| key(&w[0]).0 * key(&w[1]).1 == key(&w[1]).0 * key(&w[0]).1)
        );
        assert_eq!(sets, enumerate(&s).unwrap());
    }

    #[test]
    fn exact_ratio_with_zero_tolerance() {
        let mut s = settings("4");
        s.tolerance = Rational::new(0, 1);
        s.teeth = (17, 80);
        let sets = enumerate(&s).unwrap();
        for t in &sets {
            let [z1, z2, z3, z4] = t.teeth;
            assert_eq!(z2 * z4, 4 * z1 * z3, "{:?}", t.teeth);
            assert_eq!(t.ratio_error, 0.0);
            assert_eq!(t.ratio, 4.0);
        }
        let set = sets.iter().find(|t| t.teeth == [20, 40, 20, 40]).unwrap();
        assert_eq!(set.hunting, [false, false]);
        assert_eq!(set.phasing_range, 0.5);
        // Exact sets are ordered by teeth alone.
        assert!(sets.windows(2).all(|w| w[0].teeth < w[1].teeth));
    }

    #[test]
    fn tolerance_boundary_is_exact() {
        // (50, 101, 20, 20): i = 2.02 = 2 (1 + 1/100). In f64, 2.02/2 - 1 is
        // 0.010000000000000009 > 0.01, so a float test would drop it.
        // (50, 99, 20, 20): i = 1.98 = 2 (1 - 1/100).
        let mut s = settings("2");
        s.teeth = (17, 120);
        let sets = enumerate(&s).unwrap();
        let has = |sets: &[ToothSet], teeth| sets.iter().any(|t| t.teeth == teeth);
        assert!(has(&sets, [50, 101, 20, 20]));
        assert!(has(&sets, [50, 99, 20, 20]));
        assert!(within_tolerance([50, 101, 20, 20], s.ratio, s.tolerance));
        // Just above the tolerance: a tighter tolerance or a moved target.
        s.tolerance = Rational::new(99_999_999, 10_000_000_000);
        let tighter = enumerate(&s).unwrap();
        assert!(!has(&tighter, [50, 101, 20, 20]));
        assert!(!has(&tighter, [50, 99, 20, 20]));
        let mut s = settings("2.00001");
        s.teeth = (17, 120);
        let moved = enumerate(&s).unwrap();
        assert!(!has(&moved, [50, 99, 20, 20]));
        assert!(has(&moved, [50, 101, 20, 20]));
    }

    #[test]
    fn hunting_and_phasing_of_the_paper_set() {
        // Paper Table 2: z = (21, 40, 20, 27), i = 1080/420 = 2.5714.
        let sets = enumerate(&settings("2.57")).unwrap();
        let t = sets.iter().find(|t| t.teeth == [21, 40, 20, 27]).unwrap();
        assert_eq!(t.hunting, [true, true]);
        assert_eq!(t.phasing_range, 0.5);
        assert_eq!(t.profile_shift, [0.0; 4]);
        assert!((t.ratio - 1080.0 / 420.0).abs() < 1e-15);
        assert!((t.ratio_error - (1080.0 / 420.0 / 2.57 - 1.0)).abs() < 1e-15);
        assert!((t.contact_ratio[0] - 1.6413).abs() < 1e-4);
        assert!((t.contact_ratio[1] - 1.5933).abs() < 1e-4);
        let other = sets.iter().find(|t| t.teeth == [20, 40, 21, 27]).unwrap();
        assert_eq!(other.hunting, [false, false]);
        assert_eq!(other.phasing_range, 1.0 / 40.0);
    }

    #[test]
    fn undercut_is_cured_by_profile_shift_or_excluded() {
        let mut s = settings("2.57");
        s.teeth = (12, 60);
        let sets = enumerate(&s).unwrap();
        let mut small = 0;
        for t in &sets {
            for stage in 0..2 {
                let (zp, zw) = (t.teeth[2 * stage], t.teeth[2 * stage + 1]);
                let (xp, xw) = (t.profile_shift[2 * stage], t.profile_shift[2 * stage + 1]);
                assert_eq!(xp, -xw);
                if zp < 18 {
                    small += 1;
                    assert!(xp > 0.0, "{:?}", t.teeth);
                    let exact = 1.0 - zp as f64 * 20f64.to_radians().sin().powi(2) / 2.0;
                    assert!(xp >= exact && xp < exact + 0.01 + 1e-12, "{zp}: {xp}");
                } else {
                    assert_eq!(xp, 0.0);
                }
                let p = Gear::new(zp, 1.0, 20.0, xp).unwrap();
                let w = Gear::new(zw, 1.0, 20.0, xw).unwrap();
                assert!(!p.undercut() && !w.undercut());
            }
        }
        assert!(small > 0);
        assert!(sets.iter().any(|t| t.teeth[0] == 12 || t.teeth[2] == 12));

        s.allow_undercut = true;
        let sets = enumerate(&s).unwrap();
        assert!(sets.iter().all(|t| t.profile_shift == [0.0; 4]));
        assert!(sets.iter().any(|t| t.teeth[0] < 17 || t.teeth[2] < 17));
        // Interference still applies: 12 teeth against 60 (module geometry test).
        assert!(!sets.iter().any(|t| t.teeth[..2] == [12, 60]));
    }

    #[test]
    fn bad_settings_name_the_field() {
        let base = settings("2.57");
        let mut cases: Vec<(EnumerateSettings, &str)> = Vec::new();
        let mut s = base.clone();
        s.ratio = Rational::new(0, 1);
        cases.push((s, "ratio"));
        let mut s = base.clone();
        s.ratio = Rational { num: 3, den: 0 };
        cases.push((s, "ratio"));
        let mut s = base.clone();
        s.tolerance = Rational::new(1, 1);
        cases.push((s, "tolerance"));
        let mut s = base.clone();
        s.tolerance = Rational { num: 0, den: 0 };
        cases.push((s, "tolerance"));
        for teeth in [(4, 150), (60, 50), (17, 1001)] {
            let mut s = base.clone();
            s.teeth = teeth;
            cases.push((s, "teeth"));
        }
        for stage_ratio in [
            (0.0, 7.0),
            (3.0, 2.0),
            (1.0, f64::INFINITY),
            (f64::NAN, 2.0),
        ] {
            let mut s = base.clone();
            s.stage_ratio = stage_ratio;
            cases.push((s, "stage_ratio"));
        }
        for eps in [0.9, 2.6, f64::NAN] {
            let mut s = base.clone();
            s.min_contact_ratio = eps;
            cases.push((s, "min_contact_ratio"));
        }
        let mut s = base.clone();
        s.pressure_angle_deg = 40.0;
        cases.push((s, "pressure_angle_deg"));
        for (s, want) in cases {
            assert_eq!(field(enumerate(&s).unwrap_err()), want, "{s:?}");
        }
        assert!(base.check().is_ok());
        // Regression: ratio 60 with stage ratios up to 7 gave an empty
        // result (and an empty report) instead of naming the reachable range.
        let mut s = settings("60");
        match enumerate(&s).unwrap_err() {
            Error::Invalid {
                field, expected, ..
            } => {
                assert_eq!(field, "ratio");
                assert!(expected.contains("1.0000..49.0000"), "{expected}");
            }
            other => panic!("{other}"),
        }
        s.stage_ratio = (1.0, 8.0);
        assert!(s.check().is_ok());
        assert!(settings("49").check().is_ok());
        let mut s = settings("2.57");
        s.stage_ratio = (1.0, 1.5);
        assert_eq!(field(s.check().unwrap_err()), "ratio");
    }

    #[test]
    fn parse_decimal_is_exact() {
        let p = |s| Rational::parse_decimal("ratio", s).unwrap();
        assert_eq!(p("2.57"), Rational { num: 257, den: 100 });
        assert_eq!(p("3"), Rational { num: 3, den: 1 });
        assert_eq!(p(" 0.010 "), Rational { num: 1, den: 100 });
        assert_eq!(p(".5"), Rational { num: 1, den: 2 });
        assert_eq!(p("5."), Rational { num: 5, den: 1 });
        assert_eq!(p("1e-2"), Rational { num: 1, den: 100 });
        assert_eq!(p("2.5E1"), Rational { num: 25, den: 1 });
        assert_eq!(p("1.500e+0"), Rational { num: 3, den: 2 });
        assert_eq!(p("0"), Rational { num: 0, den: 1 });
        assert_eq!(
            p("0.000001"),
            Rational {
                num: 1,
                den: 1_000_000
            }
        );
        assert_eq!(p("2.57").to_f64(), 2.57);
        for bad in [
            "",
            ".",
            "abc",
            "-1",
            "+1",
            "1.2.3",
            "1e",
            "1e-",
            "1e2.5",
            "inf",
            "NaN",
            "1,5",
            "1e999",
            "0.0000000000000001",
            "1234567890123456",
        ] {
            let e = Rational::parse_decimal("tolerance", bad).unwrap_err();
            assert_eq!(field(e), "tolerance", "{bad:?}");
        }
    }

    #[test]
    fn whole_space_timing() {
        for (teeth, label) in [
            ((17, 150), "17..150 default filters"),
            ((12, 150), "12..150"),
        ] {
            let mut s = settings("2.57");
            s.teeth = teeth;
            let start = Instant::now();
            let sets = enumerate(&s).unwrap();
            let elapsed = start.elapsed();
            eprintln!(
                "enumerate ratio 2.57, teeth {label}: {} sets in {:.3} s",
                sets.len(),
                elapsed.as_secs_f64()
            );
            assert!(!sets.is_empty());
            assert!(sets.iter().all(|t| t.ratio_error.abs() <= 0.01));
        }
    }

    #[test]
    fn estimate_is_near_the_count_and_above_it() {
        for (ratio, tol, teeth) in [
            ("2.57", 1, (17, 150)),
            ("2.57", 5, (17, 60)),
            ("9.3", 1, (12, 120)),
            ("1.5", 2, (20, 90)),
        ] {
            let mut s = settings(ratio);
            s.tolerance = Rational::new(tol, 100);
            s.teeth = teeth;
            let count = enumerate_sorted(&s).unwrap().len() as f64;
            let est = estimate_sets(&s).unwrap();
            eprintln!("{ratio} +/- {tol} %, teeth {teeth:?}: {count} sets, estimate {est:.0}");
            assert!(
                est >= 0.95 * count && est <= 1.5 * count,
                "{est} vs {count}"
            );
        }
        // The huge spaces are estimated at once.
        let mut s = settings("2.57");
        s.teeth = (5, 1000);
        let start = Instant::now();
        assert!(estimate_sets(&s).unwrap() > 1e8);
        assert!(start.elapsed().as_secs_f64() < 2.0);
    }
}

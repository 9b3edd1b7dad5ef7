//! ISO 1328-1:1995 accuracy grades -> tooth deviations, and a static
//! transmission-error amplitude per mesh.
//!
//! # Edition and formulas
//!
//! ISO 1328-1:1995 (grades 0..12). Grade-5 values, um, with `d` and `m` in mm:
//!
//! * single pitch deviation `f_pt = 0.3 (m + 0.4 sqrt(d)) + 4`,
//! * total profile deviation `F_alpha = 3.2 sqrt(m) + 0.22 sqrt(d) + 0.7`,
//! * profile form deviation `f_falpha = 2.5 sqrt(m) + 0.17 sqrt(d) + 0.5`,
//!
//! multiplied by the step factor `2^((Q - 5) / 2)` for grade `Q`. As in the
//! standard's tables, `d` and `m` are the geometric means of the range
//! bounds they fall in (d: 5/20/50/125/280/560/1000/1600/2500/4000/6000/
//! 8000/10000 mm; m: 0.5/2/3.5/6/10/16/25/40/70 mm; a value on a bound
//! belongs to the lower range), and the unrounded result is rounded by the
//! 1995 rule: above 10 um to the nearest 1 um, from 5 to 10 um to the
//! nearest 0.5 um, below 5 um to the nearest 0.1 um. The 2013 edition
//! (continuous formulas in `d` and `m`, grades 1..11) is not implemented.

use crate::error::{Error, Result, check_range};
use serde::Serialize;

/// Bounds of the reference-diameter ranges of ISO 1328-1:1995, mm.
const DIAMETER_BOUNDS_MM: [f64; 13] = [
    5.0, 20.0, 50.0, 125.0, 280.0, 560.0, 1000.0, 1600.0, 2500.0, 4000.0, 6000.0, 8000.0, 10000.0,
];
/// Bounds of the module ranges of ISO 1328-1:1995, mm.
const MODULE_BOUNDS_MM: [f64; 9] = [0.5, 2.0, 3.5, 6.0, 10.0, 16.0, 25.0, 40.0, 70.0];

/// An ISO 1328-1:1995 accuracy grade `Q` in 0..=12 (0 finest).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct QualityGrade(u8);

impl QualityGrade {
    /// Check `grade` (0..=12); the error names `accuracy_grade`.
    pub fn new(grade: u8) -> Result<QualityGrade> {
        if grade <= 12 {
            Ok(QualityGrade(grade))
        } else {
            Err(Error::invalid(
                "accuracy_grade",
                grade,
                "an ISO 1328-1:1995 grade in 0..=12",
            ))
        }
    }

    /// The grade number `Q`.
    pub fn get(self) -> u8 {
        self.0
    }

    /// Step factor `2^((Q - 5) / 2)` relative to grade 5.
    pub fn step_factor(self) -> f64 {
        2f64.powf((f64::from(self.0) - 5.0) / 2.0)
    }
}

/// Size of one gear for the tolerance formulas: reference diameter `d` and
/// module `m`, within the 1995 edition's ranges.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct ToothSize {
    /// Reference diameter `d`, mm, in [5, 10000].
    pub reference_diameter_mm: f64,
    /// Normal module `m_n`, mm, in [0.5, 70].
    pub module_mm: f64,
}

impl ToothSize {
    /// Check the ranges; errors name `reference_diameter_mm` / `module_mm`.
    pub fn new(reference_diameter_mm: f64, module_mm: f64) -> Result<ToothSize> {
        check_range("reference_diameter_mm", reference_diameter_mm, 5.0, 10000.0)?;
        check_range("module_mm", module_mm, 0.5, 70.0)?;
        Ok(ToothSize {
            reference_diameter_mm,
            module_mm,
        })
    }

    /// `(d, m)` replaced by the geometric means of their table ranges, mm.
    fn table_means(&self) -> (f64, f64) {
        (
            range_mean(&DIAMETER_BOUNDS_MM, self.reference_diameter_mm),
            range_mean(&MODULE_BOUNDS_MM, self.module_mm),
        )
    }
}

/// Geometric mean of the range `(lo, hi]` of `bounds` holding `value`
/// (the first range also holds its lower bound).
fn range_mean(bounds: &[f64], value: f64) -> f64 {
    let k = bounds[1..]
        .iter()
        .position(|&hi| value <= hi)
        .unwrap_or(bounds.len() - 2);
    (bounds[k] * bounds[k + 1]).sqrt()
}

/// ISO 1328-1:1995 rounding of a tolerance in um: > 10 to 1, [5, 10] to 0.5,
/// < 5 to 0.1.
pub fn round_iso1328_um(value_um: f64) -> f64 {
    let step = if value_um > 10.0 {
        1.0
    } else if value_um >= 5.0 {
        0.5
    } else {
        0.1
    };
    (value_um / step).round() * step
}

/// Single pitch deviation (tolerance) `f_pt`, um, of grade `grade` for a
/// gear of size `size` (module docs).
pub fn single_pitch_f_pt_um(grade: QualityGrade, size: &ToothSize) -> f64 {
    let (d, m) = size.table_means();
    round_iso1328_um((0.3 * (m + 0.4 * d.sqrt()) + 4.0) * grade.step_factor())
}

/// Profile form deviation (tolerance) `f_falpha`, um (module docs).
pub fn profile_form_f_falpha_um(grade: QualityGrade, size: &ToothSize) -> f64 {
    let (d, m) = size.table_means();
    round_iso1328_um((2.5 * m.sqrt() + 0.17 * d.sqrt() + 0.5) * grade.step_factor())
}

/// Total profile deviation (tolerance) `F_alpha`, um (module docs).
pub fn total_profile_big_f_alpha_um(grade: QualityGrade, size: &ToothSize) -> f64 {
    let (d, m) = size.table_means();
    round_iso1328_um((3.2 * m.sqrt() + 0.22 * d.sqrt() + 0.7) * grade.step_factor())
}

/// Static transmission-error amplitude of one mesh, um:
/// `e = (f_pt,pinion + f_pt,wheel) / 2`, both gears of grade `grade`.
///
/// Why this combination: a single pitch deviation shifts the following
/// tooth pair's contact along the line of action by that deviation, so at
/// each tooth hand-over the loaded transmission error steps by up to
/// `f_pt1 + f_pt2` (the two gears' deviations add in the worst case). A
/// step of that peak-to-peak size is modelled as a mesh-frequency
/// excitation of amplitude half the sum. It is a tolerance-limit (worst
/// case) figure: measured gears usually sit below their tolerance and the
/// two deviations rarely align, so it overstates the typical excitation
/// (a root-sum-square `sqrt(f_pt1^2 + f_pt2^2) / 2` would be ~30 % lower
/// for equal gears). Profile form deviations `f_falpha` are not added: they
/// shape the higher harmonics within one mesh cycle rather than the
/// pitch-to-pitch step.
pub fn static_te_um_from_quality(
    grade: QualityGrade,
    pinion: &ToothSize,
    wheel: &ToothSize,
) -> f64 {
    0.5 * (single_pitch_f_pt_um(grade, pinion) + single_pitch_f_pt_um(grade, wheel))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn q(g: u8) -> QualityGrade {
        QualityGrade::new(g).unwrap()
    }

    #[test]
    fn single_pitch_matches_the_printed_table() {
        // ISO 1328-1:1995 table of f_pt, 50 < d <= 125 mm, 2 < m <= 3.5 mm:
        // grades 5..10 read 6.0, 8.5, 12, 17, 23, 33 um.
        let s = ToothSize::new(60.0, 3.0).unwrap();
        let got: Vec<f64> = (5..=10).map(|g| single_pitch_f_pt_um(q(g), &s)).collect();
        assert_eq!(got, vec![6.0, 8.5, 12.0, 17.0, 23.0, 33.0]);
        // Same cell for any d, m inside it.
        let s2 = ToothSize::new(120.0, 2.5).unwrap();
        assert_eq!(single_pitch_f_pt_um(q(7), &s2), 12.0);
    }

    #[test]
    fn profile_deviations_by_hand() {
        // Cell 50 < d <= 125, 2 < m <= 3.5: d = sqrt(50*125) = 79.057,
        // m = sqrt(7) = 2.6458, sqrt(d) = 8.8914, sqrt(m) = 1.6266.
        // f_falpha,5 = 2.5*1.6266 + 0.17*8.8914 + 0.5 = 6.0780 -> grade 6:
        // 6.0780*1.41421 = 8.596 -> 8.5 (0.5 step).
        // F_alpha,5 = 3.2*1.6266 + 0.22*8.8914 + 0.7 = 7.8612 -> grade 7:
        // 7.8612*2 = 15.72 -> 16.
        let s = ToothSize::new(60.0, 3.0).unwrap();
        assert_eq!(profile_form_f_falpha_um(q(6), &s), 8.5);
        assert_eq!(total_profile_big_f_alpha_um(q(7), &s), 16.0);
        // Below 5 um the step is 0.1: f_falpha grade 3 = 6.078/2 = 3.039 -> 3.0.
        assert_relative_eq!(profile_form_f_falpha_um(q(3), &s), 3.0, epsilon = 1e-12);
    }

    #[test]
    fn rounding_rule() {
        assert_eq!(round_iso1328_um(10.6), 11.0);
        assert_eq!(round_iso1328_um(7.3), 7.5);
        assert_eq!(round_iso1328_um(7.2), 7.0);
        assert_relative_eq!(round_iso1328_um(3.04), 3.0, epsilon = 1e-12);
    }

    #[test]
    fn static_te_is_half_the_sum_of_pitch_deviations() {
        // Grade 6, m = 3: pinion d = 60 (8.5 um), wheel d = 150
        // (125 < d <= 280: d = 187.08, 0.3 (2.6458 + 0.4*13.678) + 4 = 6.4351,
        // *1.41421 = 9.101 -> 9.0 um). e = (8.5 + 9.0) / 2 = 8.75 um.
        let p = ToothSize::new(60.0, 3.0).unwrap();
        let w = ToothSize::new(150.0, 3.0).unwrap();
        assert_relative_eq!(static_te_um_from_quality(q(6), &p, &w), 8.75);
        assert!(static_te_um_from_quality(q(8), &p, &w) > static_te_um_from_quality(q(6), &p, &w));
    }

    #[test]
    fn bad_input_names_the_field() {
        let field = |e: Error| match e {
            Error::Invalid { field, .. } => field,
            other => panic!("{other}"),
        };
        assert_eq!(field(QualityGrade::new(13).unwrap_err()), "accuracy_grade");
        assert_eq!(
            field(ToothSize::new(2.0, 1.0).unwrap_err()),
            "reference_diameter_mm"
        );
        assert_eq!(
            field(ToothSize::new(50.0, f64::NAN).unwrap_err()),
            "module_mm"
        );
    }
}

//! Gear sizing: module and face width per stage for a fixed tooth set, as a
//! geometric program solved by clarabel, then snapped to ISO 54 modules.
//!
//! # Model
//!
//! Stage `s` (1 or 2) has pinion teeth `z_p`, wheel teeth `z_w`, module `m`
//! (mm), face width `b` (mm, same for both gears) and pinion torque `T`
//! (N mm): stage 1 carries the input torque `T1` on gear 1, stage 2 carries
//! `T1 z2 / z1` on gear 3 (losses neglected). Standard teeth, `x = 0`.
//!
//! * Tangential load `F_t = 2 T / d_p`, N, with `d_p = m z_p`.
//! * Tooth-root bending (ISO 6336-3, simplified):
//!   `sigma_F = K F_t / (b m) Y_FS <= sigma_FP`, with the combined form and
//!   stress-correction factor `Y_FS = 3.4 + 13.2 / z` ([`form_stress_factor`]),
//!   checked for the pinion and, with the same `F_t`, the wheel.
//! * Contact (ISO 6336-2, simplified):
//!   `sigma_H = Z_E Z_H Z_eps sqrt(K F_t / (d_p b) (u + 1) / u) <= sigma_HP`,
//!   `u = z_w / z_p`, with [`elasticity_factor`], [`zone_factor`] and
//!   [`contact_ratio_factor`] (the contact ratio of an `x = 0` pair does not
//!   depend on the module).
//! * `b / m` in `face_width_to_module`, `m` in `module_mm`, `b` in
//!   `face_width_mm`, centre distance `a = m (z_p + z_w) / 2 <=
//!   centre_distance_max_mm` (optional).
//! * Mass of the stage: both gears as solid pitch-circle discs,
//!   `rho pi / 4 b m^2 (z_p^2 + z_w^2)`.
//!
//! `K = load_factor` lumps the application and dynamic factors and is used
//! for both stresses.
//!
//! # Why a linear program in clarabel
//!
//! Every limit above is a monomial in `(m, b)` and so is the objective, so
//! in `(ln m, ln b)` the geometric program is a linear program: bending and
//! contact become `2 ln m + ln b >= ln C`, the ranges become bounds and the
//! ratio becomes `ln lo <= ln b - ln m <= ln hi`. A posynomial constraint
//! (e.g. a sum of centre distances) would need exponential cones
//! (log-sum-exp); ours reduce to linear ones, so clarabel only sees a
//! nonnegative cone. The two stages share no variable or constraint, so each
//! is its own small problem ([`size_train`] calls `size_stage` twice); that
//! also lets an infeasibility be reported per stage. The overall envelope
//! `a1 + a2 <= A_max` is not a monomial and is only checked after snapping.
//!
//! Objective and stresses all depend on `m^2 b` only, so the mass optimum is
//! a whole segment `m^2 b = C` (where stresses bind). The tie is broken by a
//! second LP: the smallest module (hence the smallest centre distance) whose
//! mass is within `1e-7` (relative) of the optimum. That point usually has
//! `b / m` at its maximum, and snapping the module *up* then lowers `b / m`.
//!
//! # Snapping
//!
//! The module goes to the smallest value of [`ISO54_MODULES_MM`] that is
//! `>=` the continuous optimum and `>= m_min`. For that module the face
//! width is the smallest one satisfying bending, contact, `b / m >= lo` and
//! `b >= b_min`, rounded up to a multiple of 0.5 mm (clamped to the upper
//! limit `min(b_max, hi m)` when only the rounding would break it). If
//! `b / m > hi`, `b > b_max` or `a > a_max`, the next preferred module is
//! tried. Every limit of the snapped design is re-checked with the forward
//! stress formulas.

use crate::error::{Error, Result, check_positive, check_range};
use crate::geometry::{Gear, Mesh};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use serde::Serialize;
use std::f64::consts::PI;

/// Preferred modules, mm, ascending: ISO 54 first and second choice from 1 to
/// 25 mm (second-choice 6.5 mm, "to be avoided", is left out), extended below
/// 1 mm with the first (0.5, 0.6, 0.8) and second (0.55, 0.7, 0.75, 0.9)
/// choices of JIS B 1701-2, which keeps ISO 54's values above 1 mm.
pub const ISO54_MODULES_MM: &[f64] = &[
    0.5, 0.55, 0.6, 0.7, 0.75, 0.8, 0.9, 1.0, 1.125, 1.25, 1.375, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75,
    3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 14.0, 16.0, 18.0, 20.0,
    22.0, 25.0,
];

/// Relative tolerance for the clarabel (continuous) design's limits.
const CONTINUOUS_TOL: f64 = 1e-6;
/// Relative tolerance for the snapped design's limits (float rounding only).
const SNAPPED_TOL: f64 = 1e-9;
/// Mass slack of the tie-breaking LP, in `ln(mass)`.
const TIE_BREAK_SLACK: f64 = 1e-7;
/// Face widths of the snapped design are multiples of this, mm.
const FACE_WIDTH_STEP_MM: f64 = 0.5;

/// Design limits and material data for [`size_train`]. Stresses in MPa,
/// lengths in mm.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SizingLimits {
    /// Permissible tooth-root bending stress `sigma_FP`, MPa (default 300).
    pub allowable_bending_mpa: f64,
    /// Permissible contact stress `sigma_HP`, MPa (default 1200).
    pub allowable_contact_mpa: f64,
    /// Load factor `K` = application factor x dynamic factor estimate,
    /// dimensionless, >= 1 (default 1.5). Multiplies `F_t` in both stresses.
    pub load_factor: f64,
    /// Allowed range `(lo, hi)` of face width over module `b / m`
    /// (default (6, 14)).
    pub face_width_to_module: (f64, f64),
    /// Allowed module range `(m_min, m_max)`, mm (default (0.5, 20)).
    pub module_mm: (f64, f64),
    /// Allowed face width range `(b_min, b_max)`, mm (default (5, 200)).
    pub face_width_mm: (f64, f64),
    /// Largest centre distance of each stage, `a_s = m (z_p + z_w) / 2`, mm
    /// (default none).
    pub centre_distance_max_mm: Option<f64>,
    /// Largest sum of the two centre distances `a1 + a2`, mm (default none).
    /// Not a monomial: checked on the snapped design only.
    pub centre_distance_sum_max_mm: Option<f64>,
    /// Young's modulus `E` of both gears, MPa (default 206 000, steel).
    pub youngs_modulus_mpa: f64,
    /// Poisson's ratio `nu` of both gears (default 0.3).
    pub poisson: f64,
    /// Density `rho`, kg/m^3 (default 7850, steel).
    pub density_kg_m3: f64,
    /// Reference pressure angle `alpha`, deg (default 20).
    pub pressure_angle_deg: f64,
}

impl Default for SizingLimits {
    fn default() -> Self {
        SizingLimits {
            allowable_bending_mpa: 300.0,
            allowable_contact_mpa: 1200.0,
            load_factor: 1.5,
            face_width_to_module: (6.0, 14.0),
            module_mm: (0.5, 20.0),
            face_width_mm: (5.0, 200.0),
            centre_distance_max_mm: None,
            centre_distance_sum_max_mm: None,
            youngs_modulus_mpa: 206_000.0,
            poisson: 0.3,
            density_kg_m3: 7850.0,
            pressure_angle_deg: 20.0,
        }
    }
}

/// Check that `(lo, hi)` is an ordered pair of finite positive numbers.
fn check_pair(field: &str, (lo, hi): (f64, f64)) -> Result<()> {
    check_positive(&format!("{field}.0"), lo)?;
    check_positive(&format!("{field}.1"), hi)?;
    if lo > hi {
        return Err(Error::invalid(
            field,
            format!("({lo}, {hi})"),
            "a range (lo, hi) with lo <= hi",
        ));
    }
    Ok(())
}

impl SizingLimits {
    /// Validate every field; the error names the field (`module_mm`,
    /// `face_width_to_module.0`, ...), its value and the valid range.
    pub fn check(&self) -> Result<()> {
        check_positive("allowable_bending_mpa", self.allowable_bending_mpa)?;
        check_positive("allowable_contact_mpa", self.allowable_contact_mpa)?;
        check_range("load_factor", self.load_factor, 1.0, 100.0)?;
        check_pair("face_width_to_module", self.face_width_to_module)?;
        check_pair("module_mm", self.module_mm)?;
        check_pair("face_width_mm", self.face_width_mm)?;
        if let Some(a) = self.centre_distance_max_mm {
            check_positive("centre_distance_max_mm", a)?;
        }
        if let Some(a) = self.centre_distance_sum_max_mm {
            check_positive("centre_distance_sum_max_mm", a)?;
        }
        check_positive("youngs_modulus_mpa", self.youngs_modulus_mpa)?;
        if !(self.poisson.is_finite() && (0.0..0.5).contains(&self.poisson)) {
            return Err(Error::invalid(
                "poisson",
                self.poisson,
                "a number in [0, 0.5)",
            ));
        }
        check_positive("density_kg_m3", self.density_kg_m3)?;
        check_range("pressure_angle_deg", self.pressure_angle_deg, 10.0, 35.0)?;
        Ok(())
    }
}

/// Size and stresses of one stage.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct StageSize {
    /// Module `m`, mm.
    pub module_mm: f64,
    /// Face width `b` (both gears), mm.
    pub face_width_mm: f64,
    /// Centre distance `a = m (z_p + z_w) / 2`, mm.
    pub centre_distance_mm: f64,
    /// Tooth-root bending stress `[pinion, wheel]`, MPa.
    pub bending_stress_mpa: [f64; 2],
    /// Contact stress `sigma_H`, MPa.
    pub contact_stress_mpa: f64,
    /// Mass of the stage's two gears as solid pitch-circle discs, kg.
    pub mass_kg: f64,
}

/// Result of [`size_train`]: a design, or why none satisfies the limits.
// Returned once per call, never stored in bulk: boxing `Sized` would only
// complicate the API.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub enum SizingOutcome {
    /// Both stages sized.
    Sized {
        /// The clarabel optimum per stage (continuous module and width).
        continuous: [StageSize; 2],
        /// The buildable design: ISO 54 module, width a multiple of 0.5 mm.
        snapped: [StageSize; 2],
        /// Total mass of the snapped design's four gears, kg.
        mass_kg: f64,
    },
    /// No design satisfies the limits; `reason` names the stage and the
    /// binding limit.
    Infeasible {
        /// E.g. `stage 1: contact stress needs b >= 212 mm at m = 20 mm
        /// (module_mm max), above face_width_mm max 200 mm`.
        reason: String,
    },
}

/// Elasticity factor `Z_E = sqrt(E / (2 pi (1 - nu^2)))`, sqrt(MPa), for two
/// gears of the same material (`E` in MPa): 189.8 for steel.
pub fn elasticity_factor(youngs_modulus_mpa: f64, poisson: f64) -> f64 {
    (youngs_modulus_mpa / (2.0 * PI * (1.0 - poisson * poisson))).sqrt()
}

/// Zone factor `Z_H = sqrt(2 / (cos^2(alpha) tan(alpha)))` of a spur pair
/// without profile shift (`alpha` in deg): 2.495 at 20 deg.
pub fn zone_factor(pressure_angle_deg: f64) -> f64 {
    let a = pressure_angle_deg.to_radians();
    (2.0 / (a.cos().powi(2) * a.tan())).sqrt()
}

/// Contact ratio factor of spur gears `Z_eps = sqrt((4 - eps_alpha) / 3)`.
pub fn contact_ratio_factor(contact_ratio: f64) -> f64 {
    ((4.0 - contact_ratio) / 3.0).sqrt()
}

/// Combined tooth form and stress-correction factor for the standard rack
/// and `x = 0`, `Y_FS = 3.4 + 13.2 / z` (dimensionless).
pub fn form_stress_factor(teeth: f64) -> f64 {
    3.4 + 13.2 / teeth
}

/// Names of the four stress limits, in the order of [`Stage::required_m2b`]
/// (the simplified model has one contact stress for both gears).
const STRESS_NAMES: [&str; 4] = [
    "bending stress (pinion)",
    "bending stress (wheel)",
    "contact stress",
    "contact stress",
];

/// Names of the four stress limits of the rated model (ISO 6336).
const RATED_STRESS_NAMES: [&str; 4] = [
    "bending stress sigma_F (pinion)",
    "bending stress sigma_F (wheel)",
    "contact stress sigma_H (pinion)",
    "contact stress sigma_H (wheel)",
];

/// Stresses of one stage at a trial geometry from a load-capacity rating
/// (ISO 6336, [`crate::design::rate::SizingRater`]), with the permissible
/// values that the minimum safety factors give. Index 0 pinion, 1 wheel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct RatedStresses {
    /// Root stress `sigma_F`, MPa.
    pub bending_mpa: [f64; 2],
    /// Permissible root stress `sigma_FP = sigma_Flim Y_ST ... / S_Fmin`, MPa.
    pub bending_permissible_mpa: [f64; 2],
    /// Contact stress `sigma_H` (with `Z_B`, `Z_D`), MPa.
    pub contact_mpa: [f64; 2],
    /// Permissible contact stress `sigma_HP = sigma_Hlim ... / S_Hmin`, MPa.
    pub contact_permissible_mpa: [f64; 2],
}

impl RatedStresses {
    /// Every stress within its permissible value (relative tolerance `tol`).
    pub fn pass(&self, tol: f64) -> bool {
        (0..2).all(|i| {
            self.bending_mpa[i] <= self.bending_permissible_mpa[i] * (1.0 + tol)
                && self.contact_mpa[i] <= self.contact_permissible_mpa[i] * (1.0 + tol)
        })
    }
}

/// How a [`Stage`] computes its stresses from `(m, b)`.
#[derive(Debug, Clone, Copy)]
enum StressModel {
    /// The simplified formulas of the module docs with `[limits]`.
    Simplified,
    /// Rated stresses frozen at a reference geometry: every rating factor
    /// is held, so `sigma_F,i = bending[i] / (m^2 b)` (MPa mm^3) and
    /// `sigma_H,i = sqrt(contact[i] / (m^2 b))` (MPa^2 mm^3), against
    /// `permissible` `[sigma_FP pinion, sigma_FP wheel, sigma_HP pinion,
    /// sigma_HP wheel]`, MPa.
    Frozen {
        bending: [f64; 2],
        contact: [f64; 2],
        permissible: [f64; 4],
    },
}

/// One stage's loads and constants; lengths mm, torque N mm.
#[derive(Debug, Clone)]
struct Stage {
    /// 1 or 2, for messages.
    index: usize,
    pinion_teeth: f64,
    wheel_teeth: f64,
    pinion_torque_nmm: f64,
    /// `Z_E Z_H Z_eps`, sqrt(MPa) (simplified model).
    contact_factor: f64,
    /// Stress formulas.
    model: StressModel,
}

impl Stage {
    fn new(
        index: usize,
        pinion: u32,
        wheel: u32,
        torque_nmm: f64,
        l: &SizingLimits,
    ) -> Result<Stage> {
        let gear = |z| Gear::new(z, 1.0, l.pressure_angle_deg, 0.0);
        let eps = Mesh::new(gear(pinion)?, gear(wheel)?)?.contact_ratio;
        Ok(Stage {
            index,
            pinion_teeth: f64::from(pinion),
            wheel_teeth: f64::from(wheel),
            pinion_torque_nmm: torque_nmm,
            contact_factor: elasticity_factor(l.youngs_modulus_mpa, l.poisson)
                * zone_factor(l.pressure_angle_deg)
                * contact_ratio_factor(eps),
            model: StressModel::Simplified,
        })
    }

    /// Freeze the rated stresses `r` found at `(m, b)` into the model.
    fn freeze(&mut self, m: f64, b: f64, r: &RatedStresses) {
        let m2b = m * m * b;
        self.model = StressModel::Frozen {
            bending: r.bending_mpa.map(|s| s * m2b),
            contact: r.contact_mpa.map(|s| s * s * m2b),
            permissible: [
                r.bending_permissible_mpa[0],
                r.bending_permissible_mpa[1],
                r.contact_permissible_mpa[0],
                r.contact_permissible_mpa[1],
            ],
        };
    }

    /// Names of the limits of [`Stage::required_m2b`].
    fn stress_names(&self) -> &'static [&'static str; 4] {
        match self.model {
            StressModel::Simplified => &STRESS_NAMES,
            StressModel::Frozen { .. } => &RATED_STRESS_NAMES,
        }
    }

    /// Permissible values `[bending pinion, bending wheel, contact pinion,
    /// contact wheel]`, MPa, with the design-file key they come from.
    fn permissible(&self, l: &SizingLimits) -> ([f64; 4], [&'static str; 4]) {
        match self.model {
            StressModel::Simplified => (
                [
                    l.allowable_bending_mpa,
                    l.allowable_bending_mpa,
                    l.allowable_contact_mpa,
                    l.allowable_contact_mpa,
                ],
                [
                    "allowable_bending_mpa",
                    "allowable_bending_mpa",
                    "allowable_contact_mpa",
                    "allowable_contact_mpa",
                ],
            ),
            StressModel::Frozen { permissible, .. } => (
                permissible,
                [
                    "sigma_FP (pinion)",
                    "sigma_FP (wheel)",
                    "sigma_HP (pinion)",
                    "sigma_HP (wheel)",
                ],
            ),
        }
    }

    /// `F_t = 2 T / (m z_p)`, N.
    fn tangential_load_n(&self, m: f64) -> f64 {
        2.0 * self.pinion_torque_nmm / (m * self.pinion_teeth)
    }

    /// `[pinion, wheel]` root stress, MPa.
    fn bending_stress_mpa(&self, l: &SizingLimits, m: f64, b: f64) -> [f64; 2] {
        match self.model {
            StressModel::Simplified => {
                let s = l.load_factor * self.tangential_load_n(m) / (b * m);
                [
                    s * form_stress_factor(self.pinion_teeth),
                    s * form_stress_factor(self.wheel_teeth),
                ]
            }
            StressModel::Frozen { bending, .. } => bending.map(|c| c / (m * m * b)),
        }
    }

    /// `[pinion, wheel]` contact stress, MPa (equal in the simplified model).
    fn contact_stresses_mpa(&self, l: &SizingLimits, m: f64, b: f64) -> [f64; 2] {
        match self.model {
            StressModel::Simplified => {
                let u = self.wheel_teeth / self.pinion_teeth;
                let d = m * self.pinion_teeth;
                let s = self.contact_factor
                    * (l.load_factor * self.tangential_load_n(m) / (d * b) * (u + 1.0) / u).sqrt();
                [s, s]
            }
            StressModel::Frozen { contact, .. } => contact.map(|c| (c / (m * m * b)).sqrt()),
        }
    }

    /// The larger contact stress of the pair, MPa.
    fn contact_stress_mpa(&self, l: &SizingLimits, m: f64, b: f64) -> f64 {
        let [p, w] = self.contact_stresses_mpa(l, m, b);
        p.max(w)
    }

    fn centre_distance_mm(&self, m: f64) -> f64 {
        m * (self.pinion_teeth + self.wheel_teeth) / 2.0
    }

    /// Module at which `a = a_max`, mm.
    fn module_at_centre_distance(&self, a: f64) -> f64 {
        2.0 * a / (self.pinion_teeth + self.wheel_teeth)
    }

    fn mass_kg(&self, l: &SizingLimits, m: f64, b: f64) -> f64 {
        let zz = self.pinion_teeth.powi(2) + self.wheel_teeth.powi(2);
        l.density_kg_m3 * PI / 4.0 * b * m * m * zz * 1e-9
    }

    /// Lower bounds on `m^2 b` (mm^3) from the four stress limits
    /// ([`Stage::stress_names`] order): the stresses solved for `m^2 b`.
    fn required_m2b(&self, l: &SizingLimits) -> [f64; 4] {
        match self.model {
            StressModel::Simplified => {
                let kt2 = 2.0 * l.load_factor * self.pinion_torque_nmm;
                let bend =
                    |z| kt2 * form_stress_factor(z) / (self.pinion_teeth * l.allowable_bending_mpa);
                let u = self.wheel_teeth / self.pinion_teeth;
                let contact = kt2 * (u + 1.0) / u
                    * (self.contact_factor / l.allowable_contact_mpa).powi(2)
                    / self.pinion_teeth.powi(2);
                [
                    bend(self.pinion_teeth),
                    bend(self.wheel_teeth),
                    contact,
                    contact,
                ]
            }
            StressModel::Frozen {
                bending,
                contact,
                permissible: p,
            } => [
                bending[0] / p[0],
                bending[1] / p[1],
                contact[0] / (p[2] * p[2]),
                contact[1] / (p[3] * p[3]),
            ],
        }
    }

    /// The largest of [`Stage::required_m2b`] and the name of its limit.
    fn binding_stress(&self, l: &SizingLimits) -> (f64, &'static str) {
        let c = self.required_m2b(l);
        let k = (0..4).fold(0, |k, i| if c[i] > c[k] { i } else { k });
        (c[k], self.stress_names()[k])
    }

    fn evaluate(&self, l: &SizingLimits, m: f64, b: f64) -> StageSize {
        StageSize {
            module_mm: m,
            face_width_mm: b,
            centre_distance_mm: self.centre_distance_mm(m),
            bending_stress_mpa: self.bending_stress_mpa(l, m, b),
            contact_stress_mpa: self.contact_stress_mpa(l, m, b),
            mass_kg: self.mass_kg(l, m, b),
        }
    }

    /// The first limit `size` violates by more than `tol` (relative), with
    /// the forward formulas.
    fn violation(&self, l: &SizingLimits, size: &StageSize, tol: f64) -> Option<String> {
        let (m, b) = (size.module_mm, size.face_width_mm);
        let above = |v: f64, max: f64| v > max * (1.0 + tol);
        let below = |v: f64, min: f64| v < min * (1.0 - tol);
        let s = self.index;
        let contact = self.contact_stresses_mpa(l, m, b);
        let stresses = [
            size.bending_stress_mpa[0],
            size.bending_stress_mpa[1],
            contact[0],
            contact[1],
        ];
        let (allowed, keys) = self.permissible(l);
        for k in 0..4 {
            if above(stresses[k], allowed[k]) {
                return Some(format!(
                    "stage {s}: {} {} MPa above {} {}",
                    self.stress_names()[k],
                    fmt(stresses[k]),
                    keys[k],
                    fmt(allowed[k])
                ));
            }
        }
        let (lo, hi) = l.face_width_to_module;
        if below(b / m, lo) || above(b / m, hi) {
            return Some(format!(
                "stage {s}: b/m = {} outside face_width_to_module [{lo}, {hi}]",
                fmt(b / m)
            ));
        }
        let (m_min, m_max) = l.module_mm;
        if below(m, m_min) || above(m, m_max) {
            return Some(format!(
                "stage {s}: m = {} mm outside module_mm [{m_min}, {m_max}]",
                fmt(m)
            ));
        }
        let (b_min, b_max) = l.face_width_mm;
        if below(b, b_min) || above(b, b_max) {
            return Some(format!(
                "stage {s}: b = {} mm outside face_width_mm [{b_min}, {b_max}]",
                fmt(b)
            ));
        }
        if let Some(a_max) = l.centre_distance_max_mm
            && above(size.centre_distance_mm, a_max)
        {
            return Some(format!(
                "stage {s}: a = {} mm above centre_distance_max_mm {a_max}",
                fmt(size.centre_distance_mm)
            ));
        }
        None
    }

    /// Rows `(coefficients, rhs)` of `A [ln m, ln b] <= rhs`.
    fn lp_rows(&self, l: &SizingLimits) -> Vec<([f64; 2], f64)> {
        let mut rows: Vec<([f64; 2], f64)> = self
            .required_m2b(l)
            .iter()
            .map(|c| ([-2.0, -1.0], -c.ln()))
            .collect();
        let (lo, hi) = l.face_width_to_module;
        let (m_min, m_max) = l.module_mm;
        let (b_min, b_max) = l.face_width_mm;
        rows.extend([
            ([-1.0, 1.0], hi.ln()),
            ([1.0, -1.0], -lo.ln()),
            ([-1.0, 0.0], -m_min.ln()),
            ([1.0, 0.0], m_max.ln()),
            ([0.0, -1.0], -b_min.ln()),
            ([0.0, 1.0], b_max.ln()),
        ]);
        if let Some(a) = l.centre_distance_max_mm {
            rows.push(([1.0, 0.0], self.module_at_centre_distance(a).ln()));
        }
        rows
    }

    /// Why the continuous problem has no solution, from its structure: the
    /// feasible modules are bounded by ranges, ratio and `a_max`, and
    /// `m^2 b` is largest at the largest feasible `m` with the largest
    /// allowed `b`. `None` when it is feasible.
    fn diagnose(&self, l: &SizingLimits) -> Option<String> {
        let (lo, hi) = l.face_width_to_module;
        let (m_min, m_max) = l.module_mm;
        let (b_min, b_max) = l.face_width_mm;
        let s = self.index;
        let mut uppers = vec![
            (m_max, "module_mm max".to_string()),
            (
                b_max / lo,
                format!("face_width_mm max {b_max} / face_width_to_module min {lo}"),
            ),
        ];
        if let Some(a) = l.centre_distance_max_mm {
            uppers.push((
                self.module_at_centre_distance(a),
                format!("centre_distance_max_mm {a}"),
            ));
        }
        let lowers = [
            (m_min, "module_mm min".to_string()),
            (
                b_min / hi,
                format!("face_width_mm min {b_min} / face_width_to_module max {hi}"),
            ),
        ];
        let min_by = |v: &[(f64, String)]| {
            v.iter()
                .cloned()
                .fold((f64::INFINITY, String::new()), |a, x| {
                    if x.0 < a.0 { x } else { a }
                })
        };
        let (m_up, up_name) = min_by(&uppers);
        let (m_low, low_name) = lowers
            .iter()
            .cloned()
            .fold((0.0, String::new()), |a, x| if x.0 > a.0 { x } else { a });
        if m_low > m_up * (1.0 + SNAPPED_TOL) {
            return Some(format!(
                "stage {s}: {low_name} needs m >= {} mm but {up_name} allows m <= {} mm",
                fmt(m_low),
                fmt(m_up)
            ));
        }
        let (b_top, b_name) = if b_max <= hi * m_up {
            (b_max, format!("face_width_mm max {b_max}"))
        } else {
            (hi * m_up, format!("face_width_to_module max {hi} x m"))
        };
        let (c, stress) = self.binding_stress(l);
        let b_needed = c / (m_up * m_up);
        (b_needed > b_top * (1.0 + SNAPPED_TOL)).then(|| {
            format!(
                "stage {s}: {stress} needs b >= {} mm at m = {} mm ({up_name}), above {b_name} = {} mm",
                fmt(b_needed),
                fmt(m_up),
                fmt(b_top)
            )
        })
    }
}

/// Solve `min q . x` s.t. `A x <= rhs` (two variables) with clarabel.
/// Returns the status and `x`.
fn solve_lp(
    q: [f64; 2],
    rows: &[([f64; 2], f64)],
) -> std::result::Result<(SolverStatus, [f64; 2]), String> {
    let p = CscMatrix::<f64>::zeros((2, 2));
    let a = CscMatrix::from(rows.iter().map(|r| &r.0));
    let rhs: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let cones = [NonnegativeConeT(rows.len())];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| format!("clarabel settings: {e}"))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, settings)
        .map_err(|e| format!("clarabel setup: {e}"))?;
    solver.solve();
    let x = &solver.solution.x;
    Ok((solver.solution.status, [x[0], x[1]]))
}

/// Continuous optimum of one stage: minimum mass, then the smallest module
/// at that mass (see the module docs). `Err` holds the infeasibility reason.
fn solve_continuous(stage: &Stage, l: &SizingLimits) -> std::result::Result<StageSize, String> {
    let s = stage.index;
    let mut rows = stage.lp_rows(l);
    // ln(mass) = 2 ln m + ln b + const.
    let (status, x) = solve_lp([2.0, 1.0], &rows)?;
    match status {
        SolverStatus::Solved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(stage.diagnose(l).unwrap_or_else(|| {
                format!("stage {s}: clarabel reports the limits infeasible ({status:?})")
            }));
        }
        other => return Err(format!("stage {s}: clarabel stopped with status {other:?}")),
    }
    rows.push(([2.0, 1.0], 2.0 * x[0] + x[1] + TIE_BREAK_SLACK));
    let (status, y) = solve_lp([1.0, 0.0], &rows)?;
    // The first point is feasible for the second LP, so fall back to it.
    let x = if status == SolverStatus::Solved { y } else { x };
    let size = stage.evaluate(l, x[0].exp(), x[1].exp());
    match stage.violation(l, &size, CONTINUOUS_TOL) {
        Some(v) => Err(format!("clarabel optimum fails a limit: {v}")),
        None => Ok(size),
    }
}

/// Smallest face width (mm) at module `m` meeting stresses, `b / m >= lo`
/// and `b >= b_min`, unrounded.
fn minimum_face_width(stage: &Stage, l: &SizingLimits, m: f64) -> f64 {
    let (c, _) = stage.binding_stress(l);
    (c / (m * m))
        .max(l.face_width_to_module.0 * m)
        .max(l.face_width_mm.0)
}

/// Snap the continuous module `m_cont` (mm) up the ISO 54 series (module
/// docs). `Err` holds the reason when no preferred module fits.
fn snap(stage: &Stage, l: &SizingLimits, m_cont: f64) -> std::result::Result<StageSize, String> {
    let s = stage.index;
    let (lo, hi) = l.face_width_to_module;
    let (m_min, m_max) = l.module_mm;
    let b_max = l.face_width_mm.1;
    let start = m_min.max(m_cont * (1.0 - CONTINUOUS_TOL));
    let mut tried: Option<(f64, f64, String)> = None;
    for &m in ISO54_MODULES_MM
        .iter()
        .filter(|&&m| m >= start && m <= m_max)
    {
        let b_req = minimum_face_width(stage, l, m);
        let b_top = b_max.min(hi * m);
        let mut b = (b_req / FACE_WIDTH_STEP_MM).ceil() * FACE_WIDTH_STEP_MM;
        if b > b_top && b_req <= b_top {
            b = b_top;
        }
        let a = stage.centre_distance_mm(m);
        let first = tried.as_ref().map_or(m, |t| t.0);
        let (why, hopeless) = if let Some(a_max) = l.centre_distance_max_mm.filter(|&x| a > x) {
            (
                format!("a = {} mm above centre_distance_max_mm {a_max}", fmt(a)),
                true,
            )
        } else if b > b_max {
            // b >= lo m grows with m: larger modules cannot help once lo binds.
            (
                format!("b = {} mm above face_width_mm max {b_max}", fmt(b_req)),
                lo * m > b_max,
            )
        } else if b > hi * m {
            (
                format!(
                    "b/m = {} above face_width_to_module max {hi}",
                    fmt(b_req / m)
                ),
                false,
            )
        } else {
            let size = stage.evaluate(l, m, b);
            return match stage.violation(l, &size, SNAPPED_TOL) {
                None => Ok(size),
                Some(v) => Err(format!("snapped design fails a limit: {v}")),
            };
        };
        tried = Some((first, m, why));
        if hopeless {
            break;
        }
    }
    Err(match tried {
        None => format!(
            "stage {s}: no ISO 54 module in [{}, {m_max}] mm (module_mm max {m_max})",
            fmt(start)
        ),
        Some((first, last, why)) => format!(
            "stage {s}: no ISO 54 module from {first} to {last} mm fits; at m = {last} mm: {why}"
        ),
    })
}

/// Continuous and snapped size of one stage; `Err` holds the reason it is
/// infeasible. Wraps the clarabel calls.
fn size_stage(
    stage: &Stage,
    l: &SizingLimits,
) -> std::result::Result<(StageSize, StageSize), String> {
    let continuous = solve_continuous(stage, l)?;
    let snapped = snap(stage, l, continuous.module_mm)?;
    Ok((continuous, snapped))
}

/// Validate the inputs shared by [`size_train`] and [`size_train_rated`].
fn check_inputs(teeth: [u32; 4], input_torque_nm: f64, limits: &SizingLimits) -> Result<()> {
    limits.check()?;
    check_positive("input_torque_nm", input_torque_nm)?;
    for (i, &z) in teeth.iter().enumerate() {
        if z < 5 {
            return Err(Error::invalid(format!("teeth[{i}]"), z, "an integer >= 5"));
        }
    }
    Ok(())
}

/// Size a two-stage reducer with tooth set `teeth = [z1, z2, z3, z4]`
/// (stage 1: gear 1 drives gear 2; stage 2: gear 3 drives gear 4; each at
/// least 5) and input torque `input_torque_nm` (N m, > 0, on gear 1), for
/// minimum gear mass under `limits` (model and method in the module docs).
///
/// `Err` only for bad input (the error names the field: `teeth[i]`,
/// `input_torque_nm` or a [`SizingLimits`] field); limits that no design
/// meets give [`SizingOutcome::Infeasible`].
pub fn size_train(
    teeth: [u32; 4],
    input_torque_nm: f64,
    limits: &SizingLimits,
) -> Result<SizingOutcome> {
    check_inputs(teeth, input_torque_nm, limits)?;
    let [z1, z2, z3, z4] = teeth;
    let t1 = input_torque_nm * 1e3;
    let stages = [
        Stage::new(1, z1, z2, t1, limits)?,
        Stage::new(2, z3, z4, t1 * f64::from(z2) / f64::from(z1), limits)?,
    ];
    let mut sized = Vec::with_capacity(2);
    for stage in &stages {
        match size_stage(stage, limits) {
            Ok(pair) => sized.push(pair),
            Err(reason) => return Ok(SizingOutcome::Infeasible { reason }),
        }
    }
    let (c2, s2) = sized.pop().expect("two stages");
    let (c1, s1) = sized.pop().expect("two stages");
    if let Some(sum_max) = limits.centre_distance_sum_max_mm {
        let sum = s1.centre_distance_mm + s2.centre_distance_mm;
        if sum > sum_max * (1.0 + SNAPPED_TOL) {
            return Ok(SizingOutcome::Infeasible {
                reason: format!(
                    "envelope: a1 + a2 = {} + {} = {} mm above centre_distance_sum_max_mm {sum_max} \
                     (each stage at the smallest ISO 54 module that fits it)",
                    fmt(s1.centre_distance_mm),
                    fmt(s2.centre_distance_mm),
                    fmt(sum)
                ),
            });
        }
    }
    let mass_kg = s1.mass_kg + s2.mass_kg;
    Ok(SizingOutcome::Sized {
        continuous: [c1, c2],
        snapped: [s1, s2],
        mass_kg,
    })
}

/// Largest number of rating fixed-point iterations per stage in
/// [`size_train_rated`].
pub const MAX_RATING_ITERATIONS: usize = 12;

/// How the rated sizing of one stage settled.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct RatedStage {
    /// Continuous optimum with the factors of the final geometry.
    pub continuous: StageSize,
    /// The snapped design.
    pub snapped: StageSize,
    /// The rated stresses of the snapped design (its own factors).
    pub stresses: RatedStresses,
    /// Fixed-point iterations (ratings of trial geometries).
    pub iterations: usize,
}

/// One stage sized with a rating: the fixed point "rate at a geometry, size
/// with those factors, snap" (see [`size_train_rated`]). `Err` holds the
/// infeasibility reason.
fn size_stage_rated<F>(
    stage: &mut Stage,
    l: &SizingLimits,
    rate: &F,
) -> Result<std::result::Result<RatedStage, String>>
where
    F: Fn(usize, f64, f64) -> Result<RatedStresses>,
{
    let s = stage.index;
    // Start in the middle of the allowed ranges; the factors depend only
    // weakly on the size, so the second rating is already close.
    let (m_min, m_max) = l.module_mm;
    let (lo, hi) = l.face_width_to_module;
    let mut m = (m_min * m_max).sqrt();
    let mut b = ((lo * hi).sqrt() * m).clamp(l.face_width_mm.0, l.face_width_mm.1);
    // Geometries rated so far: (m, b, stresses, came from a snapping).
    let mut seen: Vec<(f64, f64, RatedStresses, bool)> = Vec::new();
    let mut snapped_here = false;
    let mut last_reason = String::new();
    for it in 1..=MAX_RATING_ITERATIONS {
        let r = rate(s - 1, m, b)?;
        stage.freeze(m, b, &r);
        seen.push((m, b, r, snapped_here));
        match size_stage(stage, l) {
            Err(reason) => {
                // The factors at this trial geometry make the stage
                // infeasible; trial geometries are only starting points,
                // so a reason is final once it comes from a snapped design.
                last_reason = reason;
                if it > 1 {
                    break;
                }
                // From the start point: retry from the largest allowed size.
                let top = m_max.min(
                    l.centre_distance_max_mm
                        .map_or(f64::INFINITY, |a| stage.module_at_centre_distance(a)),
                );
                let (nm, nb) = (top, (hi * top).min(l.face_width_mm.1));
                if (nm, nb) == (m, b) {
                    break;
                }
                (m, b) = (nm, nb);
                snapped_here = false;
            }
            Ok((continuous, snapped)) => {
                let (sm, sb) = (snapped.module_mm, snapped.face_width_mm);
                if sm == m && sb == b {
                    return Ok(Ok(RatedStage {
                        continuous,
                        snapped,
                        stresses: r,
                        iterations: it,
                    }));
                }
                if seen.iter().any(|g| g.0 == sm && g.1 == sb) {
                    // A cycle: the lightest rated geometry that passes its
                    // own rating is the answer.
                    break;
                }
                (m, b) = (sm, sb);
                snapped_here = true;
            }
        }
    }
    // Not settled: take the lightest trial geometry that passes its own
    // rating and the other limits.
    let mut best: Option<RatedStage> = None;
    for (m, b, r, from_snap) in &seen {
        if !from_snap || !r.pass(SNAPPED_TOL) {
            continue;
        }
        stage.freeze(*m, *b, r);
        let size = stage.evaluate(l, *m, *b);
        if stage.violation(l, &size, SNAPPED_TOL).is_some() {
            continue;
        }
        if best
            .as_ref()
            .is_none_or(|x| size.mass_kg < x.snapped.mass_kg)
        {
            best = Some(RatedStage {
                continuous: size.clone(),
                snapped: size,
                stresses: *r,
                iterations: seen.len(),
            });
        }
    }
    Ok(match best {
        Some(b) => Ok(b),
        None if !last_reason.is_empty() => Err(format!("{last_reason} (ISO 6336 rating)")),
        None => Err(format!(
            "stage {s}: the ISO 6336 factors did not settle in {MAX_RATING_ITERATIONS} sizings \
             and no rated geometry passes"
        )),
    })
}

/// Result of [`size_train_rated`].
// Returned once per call, never stored in bulk (as `SizingOutcome`).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub enum RatedOutcome {
    /// Both stages sized and passing their rating.
    Sized {
        /// Per stage.
        stages: [RatedStage; 2],
        /// Total mass of the four gears, kg.
        mass_kg: f64,
    },
    /// No design satisfies the limits; the reason names the stage and the
    /// binding limit.
    Infeasible {
        /// E.g. `stage 2: bending stress sigma_F (pinion) needs b >= ...`.
        reason: String,
    },
}

/// [`size_train`] with the stresses of a load-capacity rating instead of
/// the simplified formulas and `[limits]` allowables: `rate(stage, m, b)`
/// (stage 0 or 1, module and face width in mm) returns the rated stresses
/// and their permissible values at that geometry.
///
/// Every rating factor (form factors, `Z_B`, `K_Halpha`, ...) is held at
/// a trial geometry, which makes the stresses monomials in `(m, b)` again:
/// `sigma_F ~ 1 / (m^2 b)`, `sigma_H ~ 1 / sqrt(m^2 b)`. The linear program
/// and the snapping of the module docs then give the next geometry, which is
/// rated in turn, until the snapped geometry repeats (its own rating then
/// passes by construction). A cycle or [`MAX_RATING_ITERATIONS`] without a
/// repeat ends with the lightest rated geometry that passes its own rating.
/// The ranges, the ratio `b / m` and the centre distances are as in
/// [`size_train`]; `allowable_*_mpa` and `load_factor` are not used.
pub fn size_train_rated<F>(
    teeth: [u32; 4],
    input_torque_nm: f64,
    limits: &SizingLimits,
    rate: F,
) -> Result<RatedOutcome>
where
    F: Fn(usize, f64, f64) -> Result<RatedStresses>,
{
    check_inputs(teeth, input_torque_nm, limits)?;
    let [z1, z2, z3, z4] = teeth;
    let t1 = input_torque_nm * 1e3;
    let mut stages = [
        Stage::new(1, z1, z2, t1, limits)?,
        Stage::new(2, z3, z4, t1 * f64::from(z2) / f64::from(z1), limits)?,
    ];
    let mut sized = Vec::with_capacity(2);
    for stage in &mut stages {
        match size_stage_rated(stage, limits, &rate)? {
            Ok(r) => sized.push(r),
            Err(reason) => return Ok(RatedOutcome::Infeasible { reason }),
        }
    }
    let s2 = sized.pop().expect("two stages");
    let s1 = sized.pop().expect("two stages");
    if let Some(sum_max) = limits.centre_distance_sum_max_mm {
        let sum = s1.snapped.centre_distance_mm + s2.snapped.centre_distance_mm;
        if sum > sum_max * (1.0 + SNAPPED_TOL) {
            return Ok(RatedOutcome::Infeasible {
                reason: format!(
                    "envelope: a1 + a2 = {} mm above centre_distance_sum_max_mm {sum_max}",
                    fmt(sum)
                ),
            });
        }
    }
    let mass_kg = s1.snapped.mass_kg + s2.snapped.mass_kg;
    Ok(RatedOutcome::Sized {
        stages: [s1, s2],
        mass_kg,
    })
}

/// `x` to 4 significant digits, trailing zeros dropped.
fn fmt(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return x.to_string();
    }
    let decimals = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const TEETH: [u32; 4] = [21, 40, 20, 27];

    fn stages(l: &SizingLimits) -> [Stage; 2] {
        [
            Stage::new(1, 21, 40, 100e3, l).unwrap(),
            Stage::new(2, 20, 27, 100e3 * 40.0 / 21.0, l).unwrap(),
        ]
    }

    fn sized(
        teeth: [u32; 4],
        torque: f64,
        l: &SizingLimits,
    ) -> ([StageSize; 2], [StageSize; 2], f64) {
        match size_train(teeth, torque, l).unwrap() {
            SizingOutcome::Sized {
                continuous,
                snapped,
                mass_kg,
            } => (continuous, snapped, mass_kg),
            other => panic!("{other:?}"),
        }
    }

    fn infeasible(l: &SizingLimits) -> String {
        match size_train(TEETH, 100.0, l).unwrap() {
            SizingOutcome::Infeasible { reason } => reason,
            other => panic!("{other:?}"),
        }
    }

    fn field(e: Error) -> String {
        match e {
            Error::Invalid { field, .. } => field,
            other => panic!("{other}"),
        }
    }

    /// Lightest grid point (log-spaced, `n` x `n`) meeting every limit.
    fn brute_force(stage: &Stage, l: &SizingLimits, n: usize) -> f64 {
        let (m0, m1) = l.module_mm;
        let (b0, b1) = l.face_width_mm;
        let at = |lo: f64, hi: f64, i: usize| lo * (hi / lo).powf(i as f64 / (n - 1) as f64);
        let mut best = f64::INFINITY;
        for i in 0..n {
            let m = at(m0, m1, i);
            for j in 0..n {
                let size = stage.evaluate(l, m, at(b0, b1, j));
                if size.mass_kg < best && stage.violation(l, &size, 0.0).is_none() {
                    best = size.mass_kg;
                }
            }
        }
        best
    }

    #[test]
    fn hand_checked_factors_and_stresses() {
        assert_relative_eq!(elasticity_factor(206_000.0, 0.3), 189.8, epsilon = 0.05);
        assert_relative_eq!(zone_factor(20.0), 2.495, epsilon = 5e-4);
        assert_relative_eq!(contact_ratio_factor(1.0), 1.0);
        assert_relative_eq!(form_stress_factor(20.0), 4.06, epsilon = 1e-12);
        // T = 100 N m, z1 = 21, m = 2, b = 20: F_t = 2e5 / 42 = 4761.9 N,
        // sigma_F = 1.5 * 4761.9 / 40 * (3.4 + 13.2 / 21) = 719.39 MPa.
        let l = SizingLimits::default();
        let s = &stages(&l)[0];
        let [p, w] = s.bending_stress_mpa(&l, 2.0, 20.0);
        assert_relative_eq!(p, 719.39, epsilon = 0.01);
        assert_relative_eq!(w, 1.5 * 4761.905 / 40.0 * 3.73, epsilon = 0.01);
        // sigma_H = Z_E Z_H Z_eps sqrt(1.5 * 4761.9 / (42 * 20) * 61 / 40),
        // eps = 1.6413 (geometry tests) -> Z_eps = 0.88670.
        let zeps = ((4.0 - 1.6413f64) / 3.0).sqrt();
        let expected = 189.81 * 2.4946 * zeps * (1.5f64 * 4761.905 / 840.0 * 61.0 / 40.0).sqrt();
        assert_relative_eq!(
            s.contact_stress_mpa(&l, 2.0, 20.0),
            expected,
            max_relative = 2e-4
        );
        // Required m^2 b reproduces the allowable stress exactly.
        let c = s.required_m2b(&l);
        let m = 3.0;
        assert_relative_eq!(
            s.bending_stress_mpa(&l, m, c[0] / 9.0)[0],
            300.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            s.bending_stress_mpa(&l, m, c[1] / 9.0)[1],
            300.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            s.contact_stress_mpa(&l, m, c[2] / 9.0),
            1200.0,
            max_relative = 1e-12
        );
    }

    #[test]
    fn design_reference_case_is_feasible_and_optimal() {
        let l = SizingLimits::default();
        let (continuous, snapped, mass) = sized(TEETH, 100.0, &l);
        for (stage, (c, s)) in stages(&l).iter().zip(continuous.iter().zip(&snapped)) {
            assert_eq!(stage.violation(&l, c, CONTINUOUS_TOL), None);
            assert_eq!(stage.violation(&l, s, SNAPPED_TOL), None);
            let grid = brute_force(stage, &l, 2000);
            assert!(
                c.mass_kg <= grid * (1.0 + 1e-6),
                "{} vs grid {grid}",
                c.mass_kg
            );
            assert!(
                c.mass_kg >= grid * (1.0 - 0.005),
                "{} vs grid {grid}",
                c.mass_kg
            );
            // Bending of the pinion binds: it sits at the allowable value.
            assert_relative_eq!(c.bending_stress_mpa[0], 300.0, max_relative = 1e-6);
            assert!(ISO54_MODULES_MM.contains(&s.module_mm));
            assert!(s.module_mm >= c.module_mm * (1.0 - 1e-6));
            assert!(s.mass_kg >= c.mass_kg * (1.0 - 1e-6));
            assert_relative_eq!(s.face_width_mm % FACE_WIDTH_STEP_MM, 0.0);
        }
        assert_relative_eq!(mass, snapped[0].mass_kg + snapped[1].mass_kg);
    }

    #[test]
    fn design_stage_two_carries_the_intermediate_torque() {
        let l = SizingLimits::default();
        let (_, snapped, _) = sized(TEETH, 100.0, &l);
        let s = &snapped[1];
        let ft = 2.0 * 100e3 * 40.0 / 21.0 / (s.module_mm * 20.0);
        let sigma = 1.5 * ft / (s.face_width_mm * s.module_mm) * form_stress_factor(20.0);
        assert_relative_eq!(s.bending_stress_mpa[0], sigma, max_relative = 1e-12);
    }

    #[test]
    fn design_other_binding_limits() {
        // Contact binds for a soft allowable; the optimum sits on it.
        let l = SizingLimits {
            allowable_contact_mpa: 700.0,
            ..SizingLimits::default()
        };
        let (c, s, _) = sized(TEETH, 100.0, &l);
        for (stage, (c, s)) in stages(&l).iter().zip(c.iter().zip(&s)) {
            assert_relative_eq!(c.contact_stress_mpa, 700.0, max_relative = 1e-6);
            assert!(c.mass_kg <= brute_force(stage, &l, 600) * (1.0 + 1e-6));
            assert_eq!(stage.violation(&l, s, SNAPPED_TOL), None);
        }
        // A per-stage centre distance cap moves the module to the cap.
        let l = SizingLimits {
            centre_distance_max_mm: Some(60.0),
            face_width_to_module: (6.0, 40.0),
            ..SizingLimits::default()
        };
        let (c, s, _) = sized(TEETH, 100.0, &l);
        for (stage, (c, s)) in stages(&l).iter().zip(c.iter().zip(&s)) {
            assert!(c.centre_distance_mm <= 60.0 * (1.0 + 1e-6));
            assert!(s.centre_distance_mm <= 60.0);
            assert!(c.mass_kg <= brute_force(stage, &l, 600) * (1.0 + 1e-6));
        }
    }

    #[test]
    fn design_infeasible_limits_name_the_limit() {
        let l = SizingLimits {
            allowable_contact_mpa: 50.0,
            module_mm: (0.5, 2.0),
            ..SizingLimits::default()
        };
        let r = infeasible(&l);
        assert!(r.starts_with("stage 1: contact stress needs b >= "), "{r}");
        assert!(r.contains("module_mm max"), "{r}");

        let l = SizingLimits {
            centre_distance_max_mm: Some(20.0),
            ..SizingLimits::default()
        };
        let r = infeasible(&l);
        assert!(
            r.starts_with("stage 1: bending stress (pinion) needs"),
            "{r}"
        );
        assert!(r.contains("centre_distance_max_mm 20"), "{r}");

        let l = SizingLimits {
            centre_distance_max_mm: Some(10.0),
            ..SizingLimits::default()
        };
        let r = infeasible(&l);
        assert!(
            r.contains("module_mm min needs m >= 0.5 mm but centre_distance_max_mm"),
            "{r}"
        );

        // Continuous optimum fits, but no preferred module lies in [m_cont, m_max].
        let l = SizingLimits {
            module_mm: (0.5, 2.4),
            ..SizingLimits::default()
        };
        let r = infeasible(&l);
        assert!(r.starts_with("stage 1: no ISO 54 module"), "{r}");

        let l = SizingLimits {
            centre_distance_sum_max_mm: Some(100.0),
            ..SizingLimits::default()
        };
        let r = infeasible(&l);
        assert!(r.contains("centre_distance_sum_max_mm 100"), "{r}");
    }

    #[test]
    fn design_diagnosis_agrees_with_clarabel() {
        let base = SizingLimits::default();
        for contact in [50.0, 200.0, 400.0, 800.0, 1200.0] {
            for m_max in [1.0, 2.0, 5.0, 20.0] {
                for a_max in [None, Some(40.0), Some(80.0)] {
                    let l = SizingLimits {
                        allowable_contact_mpa: contact,
                        module_mm: (0.5, m_max),
                        centre_distance_max_mm: a_max,
                        ..base.clone()
                    };
                    for stage in stages(&l) {
                        let solved = solve_continuous(&stage, &l);
                        let diag = stage.diagnose(&l);
                        assert_eq!(solved.is_err(), diag.is_some(), "{solved:?} {diag:?}");
                        if let (Err(r), Some(d)) = (&solved, &diag) {
                            assert_eq!(r, d);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn design_bad_input_names_the_field() {
        let bad = |f: fn(&mut SizingLimits)| {
            let mut l = SizingLimits::default();
            f(&mut l);
            field(size_train(TEETH, 100.0, &l).unwrap_err())
        };
        assert_eq!(
            bad(|l| l.allowable_bending_mpa = -300.0),
            "allowable_bending_mpa"
        );
        assert_eq!(
            bad(|l| l.allowable_contact_mpa = 0.0),
            "allowable_contact_mpa"
        );
        assert_eq!(bad(|l| l.load_factor = 0.5), "load_factor");
        assert_eq!(
            bad(|l| l.face_width_to_module = (14.0, 6.0)),
            "face_width_to_module"
        );
        assert_eq!(bad(|l| l.module_mm = (5.0, 1.0)), "module_mm");
        assert_eq!(bad(|l| l.face_width_mm = (-1.0, 10.0)), "face_width_mm.0");
        assert_eq!(
            bad(|l| l.centre_distance_max_mm = Some(f64::NAN)),
            "centre_distance_max_mm"
        );
        assert_eq!(bad(|l| l.poisson = 0.5), "poisson");
        assert_eq!(bad(|l| l.pressure_angle_deg = 45.0), "pressure_angle_deg");
        let l = SizingLimits::default();
        assert!(l.check().is_ok());
        assert_eq!(
            field(size_train(TEETH, -1.0, &l).unwrap_err()),
            "input_torque_nm"
        );
        assert_eq!(
            field(size_train([21, 40, 4, 27], 100.0, &l).unwrap_err()),
            "teeth[2]"
        );
    }

    #[test]
    fn design_preferred_modules_ascend() {
        assert_eq!(ISO54_MODULES_MM.first(), Some(&0.5));
        assert_eq!(ISO54_MODULES_MM.last(), Some(&25.0));
        assert!(ISO54_MODULES_MM.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(fmt(212.345), "212.3");
        assert_eq!(fmt(20.0), "20");
        assert_eq!(fmt(2.39312), "2.393");
    }

    /// The simplified stresses of the module docs written out as a rating
    /// (independently of `Stage`): `K` may depend on the module.
    fn simplified_rating(
        l: &SizingLimits,
        k: impl Fn(f64) -> f64,
    ) -> impl Fn(usize, f64, f64) -> Result<RatedStresses> {
        let ze = elasticity_factor(l.youngs_modulus_mpa, l.poisson);
        let zh = zone_factor(l.pressure_angle_deg);
        let (fb, fc) = (l.allowable_bending_mpa, l.allowable_contact_mpa);
        move |s, m, b| {
            let (zp, zw, t) = if s == 0 {
                (21.0, 40.0, 100e3)
            } else {
                (20.0, 27.0, 100e3 * 40.0 / 21.0)
            };
            let eps = Mesh::new(
                Gear::new(zp as u32, 1.0, 20.0, 0.0)?,
                Gear::new(zw as u32, 1.0, 20.0, 0.0)?,
            )?
            .contact_ratio;
            let ft = 2.0 * t / (m * zp);
            let u = zw / zp;
            let sh = ze
                * zh
                * contact_ratio_factor(eps)
                * (k(m) * ft / (m * zp * b) * (u + 1.0) / u).sqrt();
            Ok(RatedStresses {
                bending_mpa: [zp, zw].map(|z| k(m) * ft / (b * m) * form_stress_factor(z)),
                bending_permissible_mpa: [fb, fb],
                contact_mpa: [sh, sh],
                contact_permissible_mpa: [fc, fc],
            })
        }
    }

    fn rated(l: &SizingLimits, k: impl Fn(f64) -> f64) -> [RatedStage; 2] {
        match size_train_rated(TEETH, 100.0, l, simplified_rating(l, k)).unwrap() {
            RatedOutcome::Sized { stages, mass_kg } => {
                assert_relative_eq!(
                    mass_kg,
                    stages[0].snapped.mass_kg + stages[1].snapped.mass_kg
                );
                stages
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn rated_sizing_with_constant_factors_is_the_simplified_sizing() {
        // Constant factors: the first rated geometry fixes the stresses
        // exactly, so the fixed point is reached at the second rating and
        // equals the simplified sizing (module, width, stresses).
        let l = SizingLimits::default();
        let (_, snapped, _) = sized(TEETH, 100.0, &l);
        let r = rated(&l, |_| l.load_factor);
        #[allow(clippy::needless_range_loop)]
        for s in 0..2 {
            assert_eq!(r[s].snapped.module_mm, snapped[s].module_mm);
            assert_eq!(r[s].snapped.face_width_mm, snapped[s].face_width_mm);
            assert_relative_eq!(
                r[s].snapped.bending_stress_mpa[0],
                snapped[s].bending_stress_mpa[0],
                max_relative = 1e-9
            );
            assert_eq!(r[s].iterations, 2);
            assert!(r[s].stresses.pass(1e-12));
        }
    }

    #[test]
    fn rated_sizing_settles_where_its_own_rating_passes() {
        // A load factor growing with the module (as K_v and K_Halpha do):
        // the fixed point passes with the factor of its own module, and the
        // next smaller preferred module at the largest allowed width fails.
        let l = SizingLimits::default();
        let k = |m: f64| 1.2 + 0.15 * m;
        let r = rated(&l, k);
        let rate = simplified_rating(&l, k);
        for (s, stage) in r.iter().enumerate() {
            let (m, b) = (stage.snapped.module_mm, stage.snapped.face_width_mm);
            let own = rate(s, m, b).unwrap();
            assert_eq!(own, stage.stresses);
            assert!(own.pass(1e-12), "{own:?}");
            let smaller = ISO54_MODULES_MM
                .iter()
                .rev()
                .find(|&&x| x < m)
                .copied()
                .unwrap();
            let widest = (l.face_width_to_module.1 * smaller).min(l.face_width_mm.1);
            assert!(!rate(s, smaller, widest).unwrap().pass(0.0));
        }
    }

    #[test]
    fn rated_sizing_names_the_rated_limit_when_infeasible() {
        let l = SizingLimits {
            module_mm: (0.5, 1.0),
            ..SizingLimits::default()
        };
        match size_train_rated(TEETH, 100.0, &l, simplified_rating(&l, |_| 4.0)).unwrap() {
            RatedOutcome::Infeasible { reason } => {
                assert!(
                    reason.starts_with("stage 1: bending stress sigma_F (pinion) needs"),
                    "{reason}"
                );
                assert!(reason.contains("module_mm max"), "{reason}");
                assert!(reason.ends_with("(ISO 6336 rating)"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }

    /// Prints the reference case (run with `--nocapture`).
    #[test]
    fn design_reference_case_report() {
        let l = SizingLimits::default();
        let t = std::time::Instant::now();
        let out = size_train(TEETH, 100.0, &l).unwrap();
        let elapsed = t.elapsed();
        println!("{out:#?}\nsize_train took {elapsed:?}");
        for stage in stages(&l) {
            let c = stage.required_m2b(&l);
            println!(
                "stage {}: required m^2 b {c:?} -> {:?}",
                stage.index,
                stage.binding_stress(&l)
            );
        }
    }
}

//! The stresses of one stage as functions of module and face width: the
//! simplified ISO 6336 formulas, or a full rating frozen at a reference
//! geometry.

use super::*;
use crate::error::Result;
use crate::geometry::{Gear, Mesh};
use serde::Serialize;
use std::f64::consts::PI;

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
pub(super) const STRESS_NAMES: [&str; 4] = [
    "bending stress (pinion)",
    "bending stress (wheel)",
    "contact stress",
    "contact stress",
];

/// Names of the four stress limits of the rated model (ISO 6336).
pub(super) const RATED_STRESS_NAMES: [&str; 4] = [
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
pub(super) enum StressModel {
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
pub(super) struct Stage {
    /// 1 or 2, for messages.
    pub(super) index: usize,
    pub(super) pinion_teeth: f64,
    pub(super) wheel_teeth: f64,
    pub(super) pinion_torque_nmm: f64,
    /// `Z_E Z_H Z_eps`, sqrt(MPa) (simplified model).
    pub(super) contact_factor: f64,
    /// Stress formulas.
    pub(super) model: StressModel,
    /// Reference helix angle, degrees (0: spur), and its cosine: the
    /// module `m` of the sizing is the normal module, `d = z m / cos(beta)`.
    pub(super) helix_deg: f64,
    pub(super) cos_beta: f64,
}

impl Stage {
    pub(super) fn new(
        index: usize,
        pinion: u32,
        wheel: u32,
        torque_nmm: f64,
        l: &SizingLimits,
        helix_deg: f64,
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
            helix_deg,
            cos_beta: helix_deg.to_radians().cos(),
        })
    }

    /// Freeze the rated stresses `r` found at `(m, b)` into the model.
    pub(super) fn freeze(&mut self, m: f64, b: f64, r: &RatedStresses) {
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
    pub(super) fn stress_names(&self) -> &'static [&'static str; 4] {
        match self.model {
            StressModel::Simplified => &STRESS_NAMES,
            StressModel::Frozen { .. } => &RATED_STRESS_NAMES,
        }
    }

    /// Permissible values `[bending pinion, bending wheel, contact pinion,
    /// contact wheel]`, MPa, with the design-file key they come from.
    pub(super) fn permissible(&self, l: &SizingLimits) -> ([f64; 4], [&'static str; 4]) {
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
    pub(super) fn tangential_load_n(&self, m: f64) -> f64 {
        2.0 * self.pinion_torque_nmm * self.cos_beta / (m * self.pinion_teeth)
    }

    /// `[pinion, wheel]` root stress, MPa.
    pub(super) fn bending_stress_mpa(&self, l: &SizingLimits, m: f64, b: f64) -> [f64; 2] {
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
    pub(super) fn contact_stresses_mpa(&self, l: &SizingLimits, m: f64, b: f64) -> [f64; 2] {
        match self.model {
            StressModel::Simplified => {
                let u = self.wheel_teeth / self.pinion_teeth;
                let d = m * self.pinion_teeth / self.cos_beta;
                let s = self.contact_factor
                    * (l.load_factor * self.tangential_load_n(m) / (d * b) * (u + 1.0) / u).sqrt();
                [s, s]
            }
            StressModel::Frozen { contact, .. } => contact.map(|c| (c / (m * m * b)).sqrt()),
        }
    }

    /// The larger contact stress of the pair, MPa.
    pub(super) fn contact_stress_mpa(&self, l: &SizingLimits, m: f64, b: f64) -> f64 {
        let [p, w] = self.contact_stresses_mpa(l, m, b);
        p.max(w)
    }

    /// Centre distance `a = m_n (z_p + z_w) / (2 cos(beta))`, mm, of normal
    /// module `m` (mm).
    pub(super) fn centre_distance_mm(&self, m: f64) -> f64 {
        m * (self.pinion_teeth + self.wheel_teeth) / (2.0 * self.cos_beta)
    }

    /// Normal module at which `a = a_max`, mm.
    pub(super) fn module_at_centre_distance(&self, a: f64) -> f64 {
        2.0 * a * self.cos_beta / (self.pinion_teeth + self.wheel_teeth)
    }

    /// Mass of both gears as solid discs of the reference diameters `d = z
    /// m_n / cos(beta)`, kg.
    pub(super) fn mass_kg(&self, l: &SizingLimits, m: f64, b: f64) -> f64 {
        let zz = self.pinion_teeth.powi(2) + self.wheel_teeth.powi(2);
        l.density_kg_m3 * PI / 4.0 * b * m * m * zz * 1e-9 / (self.cos_beta * self.cos_beta)
    }

    /// Lower bounds on `m^2 b` (mm^3) from the four stress limits
    /// ([`Stage::stress_names`] order): the stresses solved for `m^2 b`.
    pub(super) fn required_m2b(&self, l: &SizingLimits) -> [f64; 4] {
        match self.model {
            StressModel::Simplified => {
                // F_t = 2 T cos(beta) / (z m), d = z m / cos(beta).
                let kt2 = 2.0 * l.load_factor * self.pinion_torque_nmm * self.cos_beta;
                let bend =
                    |z| kt2 * form_stress_factor(z) / (self.pinion_teeth * l.allowable_bending_mpa);
                let u = self.wheel_teeth / self.pinion_teeth;
                let contact = kt2 * self.cos_beta * (u + 1.0) / u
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
    pub(super) fn binding_stress(&self, l: &SizingLimits) -> (f64, &'static str) {
        let c = self.required_m2b(l);
        let k = (0..4).fold(0, |k, i| if c[i] > c[k] { i } else { k });
        (c[k], self.stress_names()[k])
    }

    pub(super) fn evaluate(&self, l: &SizingLimits, m: f64, b: f64) -> StageSize {
        StageSize {
            module_mm: m,
            face_width_mm: b,
            centre_distance_mm: self.centre_distance_mm(m),
            bending_stress_mpa: self.bending_stress_mpa(l, m, b),
            contact_stress_mpa: self.contact_stress_mpa(l, m, b),
            mass_kg: self.mass_kg(l, m, b),
            helix_angle_deg: self.helix_deg,
        }
    }

    /// The first limit `size` violates by more than `tol` (relative), with
    /// the forward formulas.
    pub(super) fn violation(&self, l: &SizingLimits, size: &StageSize, tol: f64) -> Option<String> {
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
    pub(super) fn lp_rows(&self, l: &SizingLimits) -> Vec<([f64; 2], f64)> {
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
    pub(super) fn diagnose(&self, l: &SizingLimits) -> Option<String> {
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

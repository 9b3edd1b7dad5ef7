//! Where an operating band sits relative to the resonances.
//!
//! The linearised mean system (both meshes in contact, mean stiffness) has
//! natural frequencies `w_j` (rad per unit tau). Stage i excites at its mesh
//! frequency `Omega_i` and its harmonics (`Omega1` for stage 1,
//! `Omega2 = Omega1 z3 / z2` for stage 2). The classic resonance conditions:
//! primary `Omega_i = w_j`, super-harmonic `2 Omega_i = w_j` and
//! `3 Omega_i = w_j` (paper: `w11/2`, `w11/3`), sub-harmonic
//! `Omega_i = 2 w_j` (parametric, paper: `2 w11`).

use crate::model::GearTrain;
use serde::Serialize;

/// One resonance condition, expressed as the stage-1 mesh frequency where it holds.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Crossing {
    /// Mode number (1 = lowest natural frequency).
    pub mode: usize,
    /// Natural frequency of the mode (rad per unit tau).
    pub natural_frequency: f64,
    /// Exciting stage (1 or 2).
    pub stage: u8,
    /// `primary`, `super-harmonic 1/2`, `super-harmonic 1/3` or `sub-harmonic 2`.
    pub kind: String,
    /// Stage-1 dimensionless mesh frequency where the condition holds.
    pub omega1: f64,
    /// Input speed (rpm) where it holds, for physical designs.
    pub speed_rpm: Option<f64>,
    /// Whether it lies inside the operating band.
    pub in_band: bool,
}

/// All resonance conditions of `train`, with those inside `band` (Omega1) flagged,
/// sorted by `omega1`.
pub fn crossings(train: &GearTrain, band: [f64; 2]) -> Vec<Crossing> {
    let modal = train.coefficients().modal();
    let ratio = train.teeth[2] as f64 / train.teeth[1] as f64; // Omega2 / Omega1
    let kinds: [(&str, f64); 4] = [
        ("primary", 1.0),
        ("super-harmonic 1/2", 0.5),
        ("super-harmonic 1/3", 1.0 / 3.0),
        ("sub-harmonic 2", 2.0),
    ];
    let mut out = Vec::new();
    for (j, &w) in modal.natural_frequencies.iter().enumerate() {
        for stage in [1u8, 2] {
            for (kind, factor) in kinds {
                // Omega_i = factor * w  ->  Omega1 = factor * w / (Omega_i / Omega1).
                let omega1 = factor * w / if stage == 1 { 1.0 } else { ratio };
                out.push(Crossing {
                    mode: j + 1,
                    natural_frequency: w,
                    stage,
                    kind: kind.to_string(),
                    omega1,
                    speed_rpm: train.physical.as_ref().map(|p| p.rpm_from_omega1(omega1)),
                    in_band: omega1 >= band[0] && omega1 <= band[1],
                });
            }
        }
    }
    out.sort_by(|a, b| {
        a.omega1
            .total_cmp(&b.omega1)
            .then(a.mode.cmp(&b.mode))
            .then(a.stage.cmp(&b.stage))
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::GearTrain;
    use crate::stiffness::FourierShape;

    #[test]
    fn paper_design_band_crosses_the_stage_1_primary_resonance() {
        let mut t = GearTrain::paper(40, 20, 0.08);
        t.shapes = [FourierShape::constant(), FourierShape::constant()];
        let c = crossings(&t, [0.2, 2.2]);
        assert_eq!(c.len(), 3 * 2 * 4);
        let primary1: Vec<&Crossing> = c
            .iter()
            .filter(|x| x.stage == 1 && x.kind == "primary" && x.in_band)
            .collect();
        // The stage-1 mode near w11 = 1 is inside [0.2, 2.2].
        assert!(
            primary1.iter().any(|x| (x.omega1 - 1.0).abs() < 0.05),
            "{primary1:?}"
        );
        // Stage 2 runs at half the stage-1 mesh frequency: its primary
        // resonance with the same mode needs twice the Omega1.
        let p2 = c
            .iter()
            .find(|x| x.stage == 2 && x.kind == "primary" && x.mode == primary1[0].mode)
            .unwrap();
        assert!((p2.omega1 - 2.0 * primary1[0].omega1).abs() < 1e-12);
        assert!(c.windows(2).all(|w| w[0].omega1 <= w[1].omega1));
    }
}

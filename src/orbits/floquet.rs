//! Floquet multipliers of a periodic orbit and what their crossing of the
//! unit circle means.
//!
//! The multipliers are the eigenvalues of the monodromy matrix (the
//! derivative of the period map at the orbit). An orbit is **stable** when
//! every multiplier lies strictly inside the unit circle, `max |mu| < 1`
//! (asymptotically stable: a perturbation shrinks by `max |mu|` per
//! period); otherwise it is unstable. Along a branch, stability is lost
//! or gained where a multiplier crosses the circle: at `+1` (a fold of the
//! branch, the saddle-node where a stable and an unstable orbit meet), at
//! `-1` (period doubling: an orbit of twice the period branches off), or as
//! a complex pair (Neimark-Sacker: a torus, quasi-periodic motion).

use super::flow::Mat;
use nalgebra::{Complex, DMatrix};
use serde::Serialize;

/// Multipliers with `|Im mu|` at most this fraction of `|mu|` (and at most
/// this absolutely) count as real.
pub const REAL_TOL: f64 = 1e-9;

/// Eigenvalues of the monodromy matrix `m`, ordered by decreasing modulus,
/// then by decreasing real part, then by decreasing imaginary part (a
/// fixed order, so output is deterministic). Imaginary parts below
/// [`REAL_TOL`] are set to zero.
pub fn multipliers<const N: usize>(m: &Mat<N>) -> Vec<Complex<f64>> {
    let d = DMatrix::from_iterator(N, N, m.iter().copied());
    let mut mu: Vec<Complex<f64>> = d
        .complex_eigenvalues()
        .iter()
        .map(|z| {
            if z.im.abs() <= REAL_TOL * z.norm().max(1.0) {
                Complex::new(z.re, 0.0)
            } else {
                *z
            }
        })
        .collect();
    mu.sort_by(|a, b| {
        b.norm()
            .total_cmp(&a.norm())
            .then(b.re.total_cmp(&a.re))
            .then(b.im.total_cmp(&a.im))
    });
    mu
}

/// The precise stability test: `max |mu| < 1`.
pub fn is_stable(mu: &[Complex<f64>]) -> bool {
    mu.iter().all(|z| z.norm() < 1.0)
}

/// Largest modulus of the multipliers (the growth of a perturbation per period).
pub fn spectral_radius(mu: &[Complex<f64>]) -> f64 {
    mu.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// How an orbit loses (or gains) stability between two points of a branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Crossing {
    /// A real multiplier through `+1`: a fold (saddle-node) of the branch.
    Fold,
    /// A real multiplier through `-1`: period doubling.
    PeriodDoubling,
    /// A complex pair through the unit circle: Neimark-Sacker (torus).
    NeimarkSacker,
}

impl Crossing {
    /// The JSON/CSV name: `fold`, `period-doubling`, `neimark-sacker`.
    pub fn name(self) -> &'static str {
        match self {
            Crossing::Fold => "fold",
            Crossing::PeriodDoubling => "period-doubling",
            Crossing::NeimarkSacker => "neimark-sacker",
        }
    }
}

/// Multipliers outside the unit circle, by kind: `[real > 0, real < 0, complex]`.
pub fn unstable_counts(mu: &[Complex<f64>]) -> [usize; 3] {
    let mut c = [0; 3];
    for z in mu.iter().filter(|z| z.norm() >= 1.0) {
        if z.im != 0.0 {
            c[2] += 1;
        } else if z.re > 0.0 {
            c[0] += 1;
        } else {
            c[1] += 1;
        }
    }
    c
}

/// Test function of period doubling: `det(M + I) = prod (1 + mu)` (real;
/// it changes sign where a real multiplier crosses `-1`).
pub fn pd_test(mu: &[Complex<f64>]) -> f64 {
    mu.iter()
        .fold(Complex::new(1.0, 0.0), |acc, z| acc * (1.0 + z))
        .re
}

/// Test function of a Neimark-Sacker crossing: `|mu| - 1` of the complex
/// multiplier closest to the unit circle, `None` without complex multipliers.
pub fn ns_test(mu: &[Complex<f64>]) -> Option<f64> {
    mu.iter()
        .filter(|z| z.im != 0.0)
        .map(|z| z.norm() - 1.0)
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_block_matrix_in_fixed_order() {
        // Rotation-scaling block (0.6 +- 0.9i, |mu| = 1.0817) and two reals.
        #[rustfmt::skip]
        let m = Mat::<4>::new(
            0.6, -0.9, 0.0, 0.0,
            0.9, 0.6, 0.0, 0.0,
            0.0, 0.0, -1.2, 0.0,
            0.0, 0.0, 0.0, 0.3,
        );
        let mu = multipliers(&m);
        assert!((mu[0].re + 1.2).abs() < 1e-12 && mu[0].im == 0.0, "{mu:?}");
        assert!((mu[1] - Complex::new(0.6, 0.9)).norm() < 1e-12, "{mu:?}");
        assert!((mu[2] - Complex::new(0.6, -0.9)).norm() < 1e-12, "{mu:?}");
        assert!((mu[3].re - 0.3).abs() < 1e-12);
        assert!(!is_stable(&mu));
        assert_eq!(unstable_counts(&mu), [0, 1, 2]);
        // det(M + I) = |1.6 + 0.9i|^2 (-0.2) (1.3) < 0.
        assert!((pd_test(&mu) - (1.6f64.powi(2) + 0.81) * -0.2 * 1.3).abs() < 1e-12);
        assert!((ns_test(&mu).unwrap() - (0.36f64 + 0.81).sqrt() + 1.0).abs() < 1e-12);
        assert!(is_stable(&multipliers(&(m * 0.5))));
    }
}

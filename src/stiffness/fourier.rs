//! Truncated Fourier series of the mesh-stiffness shape (paper eq. 1).

use crate::error::{Error, Result};
use serde::Serialize;
use std::f64::consts::PI;

thread_local! {
    /// Inverse FFT plans per length, reused across the simulations of a
    /// thread. Each length is planned by a fresh planner: a shared planner
    /// reuses sub-plans cached for other lengths, so the algorithm (and the
    /// rounding) for a length would depend on which lengths the thread
    /// planned before, i.e. on the thread layout.
    static FFT_PLANS: std::cell::RefCell<
        std::collections::HashMap<usize, std::sync::Arc<dyn rustfft::Fft<f64>>>,
    > = std::cell::RefCell::new(std::collections::HashMap::new());
}

/// The inverse FFT of length `m` (see [`FFT_PLANS`]).
fn inverse_fft(m: usize) -> std::sync::Arc<dyn rustfft::Fft<f64>> {
    FFT_PLANS.with(|plans| {
        plans
            .borrow_mut()
            .entry(m)
            .or_insert_with(|| rustfft::FftPlanner::new().plan_fft_inverse(m))
            .clone()
    })
}

/// Mean-one, 1-periodic shape `g(psi) = 1 + sum_{s=1}^{S} a_s cos(2 pi s psi) + b_s sin(2 pi s psi)`,
/// `psi` in mesh cycles. Dimensionless. `S = a.len() = b.len()`; `S = 0` is a
/// constant stiffness.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FourierShape {
    /// Cosine coefficients `a_1..a_S` (relative to the mean).
    pub a: Vec<f64>,
    /// Sine coefficients `b_1..b_S` (relative to the mean).
    pub b: Vec<f64>,
}

impl FourierShape {
    /// The constant shape `g = 1`.
    pub fn constant() -> Self {
        FourierShape {
            a: vec![],
            b: vec![],
        }
    }

    /// Explicit coefficients; `a` and `b` must have equal length and be finite.
    pub fn new(a: Vec<f64>, b: Vec<f64>) -> Result<Self> {
        if a.len() != b.len() {
            return Err(Error::invalid(
                "stiffness.b",
                format!("{} coefficients", b.len()),
                format!("as many coefficients as stiffness.a ({})", a.len()),
            ));
        }
        if let Some((i, v)) = a.iter().chain(&b).enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::invalid(
                format!("stiffness coefficient {i}"),
                v,
                "a finite number",
            ));
        }
        Ok(FourierShape { a, b })
    }

    /// Number of harmonics S.
    pub fn harmonics(&self) -> usize {
        self.a.len()
    }

    /// Rectangular wave from the contact ratio `eps` (in (1, 2]) and the
    /// double-to-single pair stiffness ratio `r = k_d / k_s` (>= 1), truncated
    /// to `harmonics` terms. With `d = eps - 1` and relative pulse height
    /// `D = (k_d - k_s) / k_m = (r - 1) / (1 + (r - 1) d)`:
    /// `a_s = D sin(2 pi s d) / (pi s)`, `b_s = D (1 - cos(2 pi s d)) / (pi s)`.
    pub fn rectangular(
        contact_ratio: f64,
        double_to_single: f64,
        harmonics: usize,
    ) -> Result<Self> {
        let (d, height) = rectangular_pulse(contact_ratio, double_to_single)?;
        let (a, b) = (1..=harmonics)
            .map(|s| {
                let s = s as f64;
                let x = 2.0 * PI * s * d;
                (
                    height * x.sin() / (PI * s),
                    height * (1.0 - x.cos()) / (PI * s),
                )
            })
            .unzip();
        Ok(FourierShape { a, b })
    }

    /// Least-squares (equivalently DFT) fit of `harmonics` terms to `samples`
    /// of a shape taken at `psi_j = j / n`, `j = 0..n`. The samples are
    /// normalised by their mean first, so any positive curve (N/m) will do.
    /// Needs `n > 2 harmonics`.
    pub fn fit(samples: &[f64], harmonics: usize) -> Result<Self> {
        let n = samples.len();
        if n <= 2 * harmonics {
            return Err(Error::invalid(
                "stiffness.harmonics",
                harmonics,
                format!("fewer than half the number of curve samples ({n})"),
            ));
        }
        let mean = samples.iter().sum::<f64>() / n as f64;
        if !(mean.is_finite() && mean > 0.0) {
            return Err(Error::invalid(
                "stiffness curve mean",
                mean,
                "a finite number > 0",
            ));
        }
        let mut a = Vec::with_capacity(harmonics);
        let mut b = Vec::with_capacity(harmonics);
        for s in 1..=harmonics {
            let (mut ca, mut cb) = (0.0, 0.0);
            for (j, &v) in samples.iter().enumerate() {
                let x = 2.0 * PI * (s * j) as f64 / n as f64;
                ca += v * x.cos();
                cb += v * x.sin();
            }
            a.push(2.0 * ca / (n as f64 * mean));
            b.push(2.0 * cb / (n as f64 * mean));
        }
        Ok(FourierShape { a, b })
    }

    /// Evaluate `g(psi)`; `psi` in cycles (any real).
    pub fn eval(&self, psi: f64) -> f64 {
        self.eval_with_cos(psi).0
    }

    /// `(g(psi), cos(2 pi psi))` from one `sin_cos`: the shape and the
    /// first-harmonic cosine that drives the transmission error.
    pub fn eval_with_cos(&self, psi: f64) -> (f64, f64) {
        let x = 2.0 * PI * psi;
        let (s1, c1) = x.sin_cos();
        // Angle-addition recurrence: one sin/cos for all harmonics.
        let (mut c, mut s) = (c1, s1);
        let mut g = 1.0;
        for (a, b) in self.a.iter().zip(&self.b) {
            g += a * c + b * s;
            (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
        }
        (g, c1)
    }

    /// `g` on the uniform grid `psi_k = k / m - offset`, `k = 0..m`. Long
    /// series go through one inverse FFT of length `m` (harmonics above
    /// `m / 2` alias exactly onto their bins, so any `S` is fine): `O(m log
    /// m)` instead of `O(m S)`. Short series (`S <= 16`) are summed directly,
    /// as [`FourierShape::eval`] does.
    pub fn eval_grid(&self, m: usize, offset: f64) -> Vec<f64> {
        if self.a.len() <= 16 || m < 2 {
            return self.eval_grid_direct(m, offset);
        }
        use rustfft::num_complex::Complex;
        let mut bins = vec![Complex::new(0.0, 0.0); m];
        for (k, (a, b)) in self.a.iter().zip(&self.b).enumerate() {
            let s = k + 1;
            // a cos(x) + b sin(x) = Re((a - i b) e^{i x}), x = 2 pi s (k/m - offset).
            let (sn, cs) = (-2.0 * PI * (s as f64) * offset).sin_cos();
            bins[s % m] += Complex::new(*a, -*b) * Complex::new(cs, sn);
        }
        inverse_fft(m).process(&mut bins);
        bins.iter().map(|c| 1.0 + c.re).collect()
    }

    /// [`FourierShape::eval`] at `psi_k = k / m - offset`, `k = 0..m`, with
    /// the same operations per point, eight points at a time so that their
    /// harmonic recurrences (one dependency chain per point) run side by
    /// side: bit-identical to evaluating the points one by one.
    fn eval_grid_direct(&self, m: usize, offset: f64) -> Vec<f64> {
        const W: usize = 8;
        let psi = |k: usize| k as f64 / m as f64 - offset;
        let mut out = Vec::with_capacity(m);
        let mut k0 = 0;
        while k0 + W <= m {
            let (mut s1, mut c1) = ([0.0; W], [0.0; W]);
            for l in 0..W {
                (s1[l], c1[l]) = (2.0 * PI * psi(k0 + l)).sin_cos();
            }
            let (mut c, mut s) = (c1, s1);
            let mut g = [1.0; W];
            for (a, b) in self.a.iter().zip(&self.b) {
                for l in 0..W {
                    g[l] += a * c[l] + b * s[l];
                    (c[l], s[l]) = (c[l] * c1[l] - s[l] * s1[l], s[l] * c1[l] + c[l] * s1[l]);
                }
            }
            out.extend_from_slice(&g);
            k0 += W;
        }
        out.extend((k0..m).map(|k| self.eval(psi(k))));
        out
    }

    /// RMS of `g_fit(psi_j) - g_true(psi_j)` over mean-normalised `samples`
    /// at `psi_j = j / n` (dimensionless, relative to the mean).
    pub fn rms_error(&self, samples: &[f64]) -> f64 {
        let n = samples.len() as f64;
        let mean = samples.iter().sum::<f64>() / n;
        let ss: f64 = samples
            .iter()
            .enumerate()
            .map(|(j, &v)| (self.eval(j as f64 / n) - v / mean).powi(2))
            .sum();
        (ss / n).sqrt()
    }
}

/// A mean-one, 1-periodic stiffness shape given by `n` samples at
/// `psi_j = j / n`, evaluated by periodic linear interpolation: the curve a
/// truncated [`FourierShape`] approximates (the potential-energy curve, or
/// the exact rectangular wave). Dimensionless.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampledShape {
    /// Samples over one cycle, normalised to mean one.
    pub samples: Vec<f64>,
}

impl SampledShape {
    /// From any positive curve over one cycle (N/m or relative), at least
    /// two samples; normalised by its mean.
    pub fn new(curve: &[f64]) -> Result<Self> {
        let n = curve.len();
        let mean = curve.iter().sum::<f64>() / n.max(1) as f64;
        if n < 2 || !(mean.is_finite() && mean > 0.0) {
            return Err(Error::invalid(
                "stiffness curve",
                format!("{n} samples with mean {mean}"),
                "at least 2 samples with a finite mean > 0",
            ));
        }
        Ok(SampledShape {
            samples: curve.iter().map(|v| v / mean).collect(),
        })
    }

    /// `g(psi)` by linear interpolation; `psi` in cycles (any real).
    pub fn eval(&self, psi: f64) -> f64 {
        let n = self.samples.len();
        let x = psi.rem_euclid(1.0) * n as f64;
        let i = (x.floor() as usize).min(n - 1);
        let t = x - i as f64;
        let j = if i + 1 == n { 0 } else { i + 1 };
        self.samples[i] + t * (self.samples[j] - self.samples[i])
    }
}

/// Validate the rectangular-wave inputs and return `(d, D)`: pulse width
/// `d = eps - 1` and relative height `D`.
pub fn rectangular_pulse(contact_ratio: f64, double_to_single: f64) -> Result<(f64, f64)> {
    if !(contact_ratio.is_finite() && contact_ratio > 1.0 && contact_ratio <= 2.0) {
        return Err(Error::invalid(
            "stiffness.contact_ratio",
            contact_ratio,
            "a number in (1, 2] (spur gears need at least one pair in contact)",
        ));
    }
    if !(double_to_single.is_finite() && (1.0..=10.0).contains(&double_to_single)) {
        return Err(Error::invalid(
            "stiffness.double_to_single",
            double_to_single,
            "a number in [1, 10]",
        ));
    }
    let d = contact_ratio - 1.0;
    let r = double_to_single;
    Ok((d, (r - 1.0) / (1.0 + (r - 1.0) * d)))
}

/// Samples of the exact rectangular shape (mean one) at `psi_j = j / n`.
pub fn rectangular_samples(
    contact_ratio: f64,
    double_to_single: f64,
    n: usize,
) -> Result<Vec<f64>> {
    let (d, height) = rectangular_pulse(contact_ratio, double_to_single)?;
    let base = 1.0 - height * d;
    Ok((0..n)
        .map(|j| {
            let psi = j as f64 / n as f64;
            if psi < d { base + height } else { base }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (recommend's JSON differed between 1 and 2 threads in the
    /// 14th digit): the table of one length is bit-identical whatever
    /// lengths the thread planned before.
    #[test]
    fn eval_grid_does_not_depend_on_the_threads_history() {
        let shape = FourierShape::rectangular(1.64, 1.7, 60).unwrap();
        let lengths = [
            1536, 3072, 768, 2304, 4608, 1152, 6144, 960, 3840, 1920, 7680,
        ];
        let fresh: Vec<Vec<f64>> = lengths
            .iter()
            .map(|&m| {
                std::thread::spawn(move || {
                    FourierShape::rectangular(1.64, 1.7, 60)
                        .unwrap()
                        .eval_grid(m, 0.3)
                })
                .join()
                .unwrap()
            })
            .collect();
        // One thread, all lengths in turn (each after the others).
        let mut again: Vec<Vec<f64>> = Vec::new();
        std::thread::spawn(move || {
            for &m in lengths.iter().rev() {
                shape.eval_grid(m, 0.3);
            }
            lengths.iter().map(|&m| shape.eval_grid(m, 0.3)).collect()
        })
        .join()
        .map(|v: Vec<Vec<f64>>| again = v)
        .unwrap();
        for (a, b) in fresh.iter().zip(&again) {
            assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
    }

    #[test]
    fn rectangular_matches_dft_of_exact_wave() {
        let n = 1 << 14;
        let exact = rectangular_samples(1.64, 1.7, n).unwrap();
        let mean = exact.iter().sum::<f64>() / n as f64;
        assert!((mean - 1.0).abs() < 1e-3);
        let closed = FourierShape::rectangular(1.64, 1.7, 7).unwrap();
        let fitted = FourierShape::fit(&exact, 7).unwrap();
        for s in 0..7 {
            assert!((closed.a[s] - fitted.a[s]).abs() < 2e-3, "a{}", s + 1);
            assert!((closed.b[s] - fitted.b[s]).abs() < 2e-3, "b{}", s + 1);
        }
    }

    #[test]
    fn eval_recurrence_matches_direct_sum() {
        let f = FourierShape::rectangular(1.59, 1.7, 9).unwrap();
        for k in 0..50 {
            let psi = k as f64 * 0.0731 - 1.3;
            let direct: f64 = 1.0
                + (1..=9)
                    .map(|s| {
                        let x = 2.0 * PI * s as f64 * psi;
                        f.a[s - 1] * x.cos() + f.b[s - 1] * x.sin()
                    })
                    .sum::<f64>();
            assert!((f.eval(psi) - direct).abs() < 1e-13);
        }
    }

    #[test]
    fn fit_error_shrinks_with_harmonics() {
        let exact = rectangular_samples(1.64, 1.7, 4096).unwrap();
        let e7 = FourierShape::rectangular(1.64, 1.7, 7)
            .unwrap()
            .rms_error(&exact);
        let e31 = FourierShape::rectangular(1.64, 1.7, 31)
            .unwrap()
            .rms_error(&exact);
        assert!(e31 < e7 && e7 < 0.2, "{e7} {e31}");
    }

    #[test]
    fn grid_evaluation_by_fft_matches_the_direct_sum() {
        let f = FourierShape::rectangular(1.62, 1.7, 300).unwrap();
        for (m, offset) in [(1000, 0.0), (401, 0.3137), (64, 0.9)] {
            let grid = f.eval_grid(m, offset);
            for (k, g) in grid.iter().enumerate() {
                let direct = f.eval(k as f64 / m as f64 - offset);
                assert!((g - direct).abs() < 1e-11, "m {m} k {k}: {g} vs {direct}");
            }
        }
    }

    #[test]
    fn short_series_grid_is_the_pointwise_evaluation_bit_for_bit() {
        // Up to 16 harmonics the grid is summed directly, 8 points at a time;
        // every point must be exactly `eval` (the tables of the scalar and
        // lane paths depend on it), also in the remainder after the last 8.
        for harmonics in [1, 7, 16] {
            let f = FourierShape::rectangular(1.64, 1.7, harmonics).unwrap();
            for (m, offset) in [(1, 0.0), (7, 0.25), (8, 0.1), (13, 0.3137), (800, 0.47)] {
                let grid = f.eval_grid(m, offset);
                assert_eq!(grid.len(), m);
                for (k, g) in grid.iter().enumerate() {
                    let point = f.eval(k as f64 / m as f64 - offset);
                    assert_eq!(
                        g.to_bits(),
                        point.to_bits(),
                        "{harmonics} harmonics, m {m}, k {k}: {g} vs {point}"
                    );
                }
            }
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(FourierShape::rectangular(0.9, 1.7, 7).is_err());
        assert!(FourierShape::rectangular(1.5, 0.5, 7).is_err());
        assert!(FourierShape::new(vec![0.1], vec![]).is_err());
    }
}

//! Adaptive Dormand-Prince 5(4) with FSAL and the standard error control
//! (Hairer, Norsett & Wanner, *Solving ODEs I*, II.4), used to cross-check
//! the fixed-step RK4 results.

use super::System;
use crate::error::{Error, Result};

/// Tolerances and limits of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoPriSettings {
    /// Relative tolerance per step (dimensionless).
    pub rtol: f64,
    /// Absolute tolerance per step (state units).
    pub atol: f64,
    /// First trial step (time units).
    pub h_init: f64,
    /// Largest step allowed (time units); `f64::INFINITY` for none.
    pub h_max: f64,
    /// Give up after this many accepted + rejected steps in one `advance`.
    pub max_steps: u64,
}

impl Default for DoPriSettings {
    fn default() -> Self {
        DoPriSettings {
            rtol: 1e-10,
            atol: 1e-12,
            h_init: 1e-3,
            h_max: f64::INFINITY,
            max_steps: 10_000_000,
        }
    }
}

/// Step counts of the adaptive integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DoPriStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
}

/// Dormand-Prince 5(4) integrator state: the step size carried between
/// calls and the step statistics.
#[derive(Debug, Clone)]
pub struct DoPri {
    settings: DoPriSettings,
    h: f64,
    /// Step statistics so far.
    pub stats: DoPriStats,
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// Fifth-order weights (also row 7 of A: first same as last).
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// Difference between the fifth- and fourth-order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl DoPri {
    /// A new integrator; validates the tolerances.
    pub fn new(settings: DoPriSettings) -> Result<Self> {
        for (name, v) in [
            ("rtol", settings.rtol),
            ("atol", settings.atol),
            ("h_init", settings.h_init),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    format!("dopri.{name}"),
                    v,
                    "a finite number > 0",
                ));
            }
        }
        if settings.h_max.is_nan() || settings.h_max <= 0.0 {
            return Err(Error::invalid(
                "dopri.h_max",
                settings.h_max,
                "a number > 0",
            ));
        }
        Ok(DoPri {
            settings,
            h: settings.h_init.min(settings.h_max),
            stats: DoPriStats::default(),
        })
    }

    /// Integrate `y` from `t0` to exactly `t1 > t0`, adapting the step.
    /// The last step is shortened to land on `t1`; the step size proposed
    /// before that shortening is kept for the next call.
    pub fn advance<const N: usize, S: System<N>>(
        &mut self,
        sys: &S,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
    ) -> Result<()> {
        let mut t = t0;
        let mut k = [[0.0; N]; 7];
        let mut tmp = [0.0; N];
        let mut y5 = [0.0; N];
        sys.rhs(t, y, &mut k[0]);
        let mut steps = 0u64;
        while t < t1 {
            steps += 1;
            if steps > self.settings.max_steps {
                return Err(Error::Diverged {
                    tau: t,
                    step: steps,
                    limit: self.settings.max_steps as f64,
                    at: None,
                });
            }
            let last = t + self.h >= t1;
            let h = if last { t1 - t } else { self.h };
            let stage = |row: &[f64], k: &[[f64; N]; 7], tmp: &mut [f64; N]| {
                for i in 0..N {
                    let mut acc = 0.0;
                    for (j, a) in row.iter().enumerate() {
                        acc += a * k[j][i];
                    }
                    tmp[i] = y[i] + h * acc;
                }
            };
            stage(&A2, &k, &mut tmp);
            sys.rhs(t + C[1] * h, &tmp, &mut k[1]);
            stage(&A3, &k, &mut tmp);
            sys.rhs(t + C[2] * h, &tmp, &mut k[2]);
            stage(&A4, &k, &mut tmp);
            sys.rhs(t + C[3] * h, &tmp, &mut k[3]);
            stage(&A5, &k, &mut tmp);
            sys.rhs(t + C[4] * h, &tmp, &mut k[4]);
            stage(&A6, &k, &mut tmp);
            sys.rhs(t + C[5] * h, &tmp, &mut k[5]);
            stage(&B, &k, &mut y5);
            sys.rhs(t + h, &y5, &mut k[6]);
            let mut err2 = 0.0;
            for i in 0..N {
                let mut e = 0.0;
                for (j, ej) in E.iter().enumerate() {
                    e += ej * k[j][i];
                }
                let scale = self.settings.atol + self.settings.rtol * y[i].abs().max(y5[i].abs());
                err2 += (h * e / scale).powi(2);
            }
            let err = (err2 / N as f64).sqrt();
            if !err.is_finite() {
                return Err(Error::Diverged {
                    tau: t,
                    step: steps,
                    limit: f64::MAX,
                    at: None,
                });
            }
            let factor = (0.9 * err.powf(-0.2)).clamp(0.2, 5.0);
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                *y = y5;
                k[0] = k[6];
                self.stats.accepted += 1;
                if !last {
                    self.h = (h * factor).min(self.settings.h_max);
                }
            } else {
                self.stats.rejected += 1;
                self.h = h * factor.min(1.0);
                if self.h < 1e-14 * t1.abs().max(1.0) {
                    return Err(Error::Diverged {
                        tau: t,
                        step: steps,
                        limit: self.h,
                        at: None,
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl System<2> for Decay {
        fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
    }

    #[test]
    fn harmonic_oscillator_to_tolerance() {
        let mut solver = DoPri::new(DoPriSettings {
            rtol: 1e-11,
            atol: 1e-13,
            ..Default::default()
        })
        .unwrap();
        let mut y = [1.0, 0.0];
        let mut t = 0.0;
        for _ in 0..100 {
            solver.advance(&Decay, t, t + 0.1, &mut y).unwrap();
            t += 0.1;
        }
        assert!((y[0] - t.cos()).abs() < 1e-9, "{}", y[0] - t.cos());
        assert!((y[1] + t.sin()).abs() < 1e-9);
        assert!(solver.stats.accepted > 10);
    }

    #[test]
    fn rejects_bad_tolerance() {
        assert!(
            DoPri::new(DoPriSettings {
                rtol: -1.0,
                ..Default::default()
            })
            .is_err()
        );
    }
}

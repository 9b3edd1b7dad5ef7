//! Mesh-order amplitudes of the measurement window (docs/model.md section
//! 23): the Fourier coefficients of the kinematic dynamic transmission error
//! and of the dynamic mesh force of each stage at its mesh frequency and
//! harmonics, from the window's sums per table row.
//!
//! The excitation table covers one system period, `N = N_p T_sys` full
//! steps, in which stage 1 meshes `T_sys` times and stage 2 `T_sys z3 / z2`
//! times, both whole numbers. A window of whole system periods visits every
//! row equally often, so the window's discrete Fourier coefficient at a
//! frequency of `k` cycles per system period is that of the per-row sums:
//! the window adds each step's value into its row (four additions per step),
//! and one transform of `N` rows per bin follows at the end.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::model::GearTrain;
use crate::settings::{MAX_ORDERS, SimSettings};

/// The quantities summed per row, in this order: kinematic DTE of stage 1
/// and 2 (units `b_n`), mesh force of stage 1 and 2 (units `k_im b_n`).
pub(crate) const ROW_QUANTITIES: usize = 4;

/// Amplitude of one mesh order of one stage over a steady window:
/// `x(t) = mean + sum_h A_h cos(h w_m t + phase_h)`, `A_h` the single-sided
/// (peak) amplitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrderAmplitude {
    /// Stage, 1 or 2.
    pub stage: u8,
    /// Harmonic of the stage's mesh frequency, 1 for the mesh frequency.
    pub order: u32,
    /// The order in input-shaft orders (multiples of the input speed):
    /// `order z1` for stage 1, `order z1 z3 / z2` for stage 2.
    pub input_order: f64,
    /// Amplitude of the kinematic dynamic transmission error (units `b_n`).
    pub dte: f64,
    /// Amplitude of the dynamic mesh force (units `k_im b_n`).
    pub force: f64,
    /// Frequency of the order at this speed (Hz), physical designs only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
    /// [`OrderAmplitude::dte`] in um, physical designs only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dte_um: Option<f64>,
    /// [`OrderAmplitude::dte_um`] in dB re 1 um ([`db`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dte_db: Option<f64>,
    /// [`OrderAmplitude::force`] in N, physical designs only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_n: Option<f64>,
    /// [`OrderAmplitude::force_n`] in dB re 1 N ([`db`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_db: Option<f64>,
}

/// Lowest level [`db`] reports, dB (an amplitude of 1e-12 of the
/// reference): an order the response does not carry at all is this, not
/// minus infinity.
pub const DB_FLOOR: f64 = -240.0;

/// `20 log10(amplitude / reference)` in dB, at least [`DB_FLOOR`]; a NaN
/// stays NaN (`f64::max` would turn it into the floor).
pub fn db(amplitude: f64, reference: f64) -> f64 {
    let level = 20.0 * (amplitude / reference).log10();
    if level.is_nan() {
        level
    } else {
        level.max(DB_FLOOR)
    }
}

/// Fill in the physical fields of `orders` (from the train's physical
/// scales at `omega1`): um and N, dB re 1 um and 1 N, the frequency in Hz.
/// Dimensionless trains keep them empty.
pub(crate) fn in_engineering_units(orders: &mut [OrderAmplitude], train: &GearTrain, omega1: f64) {
    let Some(p) = train.physical.as_ref() else {
        return;
    };
    let input_hz = p.rpm_from_omega1(omega1) / 60.0;
    for o in orders {
        let s = o.stage as usize - 1;
        let um = o.dte * p.b_n_m * 1e6;
        let n = p.mesh_force_n(s, o.force);
        o.frequency_hz = Some(o.input_order * input_hz);
        o.dte_um = Some(um);
        o.dte_db = Some(db(um, 1.0));
        o.force_n = Some(n);
        o.force_db = Some(db(n, 1.0));
    }
}

/// Check [`SimSettings::orders`] against the step plan: at most
/// [`MAX_ORDERS`], and every order below the Nyquist frequency of the step
/// (`h f_m < N_p / 2` steps per mesh period of stage 1, `h z3 / z2 < N_p /
/// 2` for stage 2).
pub(crate) fn check_orders(train: &GearTrain, n_p: u32, settings: &SimSettings) -> Result<()> {
    let h = settings.orders;
    if h > MAX_ORDERS {
        return Err(Error::invalid(
            "orders",
            h,
            format!("an integer in 0..={MAX_ORDERS}"),
        ));
    }
    let ratio = (train.teeth[2] as f64 / train.teeth[1] as f64).max(1.0);
    if h > 0 && 2.0 * h as f64 * ratio >= n_p as f64 {
        return Err(Error::invalid(
            "orders",
            h,
            format!(
                "orders below the step's Nyquist frequency: at most {} with {n_p} steps \
                 per mesh period (raise steps_per_period)",
                ((n_p as f64 / (2.0 * ratio)).ceil() as u32).saturating_sub(1)
            ),
        ));
    }
    Ok(())
}

/// Cycles per system period of the mesh frequency of each stage:
/// `[T_sys, T_sys z3 / z2]`.
pub(crate) fn mesh_cycles(train: &GearTrain) -> [u64; 2] {
    let rule = train.phasing();
    let sys = rule.system_period_mesh_cycles as u64;
    [sys, sys * train.teeth[2] as u64 / train.teeth[1] as u64]
}

/// The amplitudes of orders `1..=orders` of both stages from the per-row
/// sums `rows` of a window of `samples` steps (whole system periods).
pub(crate) fn amplitudes(
    rows: &[[f64; ROW_QUANTITIES]],
    samples: u64,
    cycles: [u64; 2],
    teeth: [u32; 4],
    orders: u32,
) -> Vec<OrderAmplitude> {
    let per_input = [
        teeth[0] as f64,
        teeth[0] as f64 * teeth[2] as f64 / teeth[1] as f64,
    ];
    let n = rows.len();
    let mut out = Vec::with_capacity(2 * orders as usize);
    if n == 0 || samples == 0 {
        return out;
    }
    // The mean of each quantity is removed first: it does not enter the
    // bins of nonzero frequency, but its rounding would.
    let mean: [f64; ROW_QUANTITIES] =
        std::array::from_fn(|q| rows.iter().map(|r| r[q]).sum::<f64>() / n as f64);
    for (s, &c) in cycles.iter().enumerate() {
        for h in 1..=orders {
            let k = (h as u64 * c) % n as u64;
            let [dte, force] = bin(rows, &mean, [s, 2 + s], k as usize);
            let scale = 2.0 / samples as f64;
            out.push(OrderAmplitude {
                stage: s as u8 + 1,
                order: h,
                input_order: h as f64 * per_input[s],
                dte: dte * scale,
                force: force * scale,
                frequency_hz: None,
                dte_um: None,
                dte_db: None,
                force_n: None,
                force_db: None,
            });
        }
    }
    out
}

/// `|sum_r (x_r - mean) exp(-2 pi i k r / n)|` of the two quantities `qs`,
/// the twiddles by a rotation re-set from the exact angle every 64 rows.
fn bin(
    rows: &[[f64; ROW_QUANTITIES]],
    mean: &[f64; ROW_QUANTITIES],
    qs: [usize; 2],
    k: usize,
) -> [f64; 2] {
    let n = rows.len();
    let angle = |m: usize| -2.0 * std::f64::consts::PI * m as f64 / n as f64;
    let (ds, dc) = angle(k).sin_cos();
    let mut acc = [[0.0f64; 2]; 2];
    let (mut s, mut c) = (0.0f64, 1.0f64);
    for (r, row) in rows.iter().enumerate() {
        if r % 64 == 0 {
            (s, c) = angle((k * r) % n).sin_cos();
        }
        // Plain products and sums: a `mul_add` in a function not compiled
        // with FMA calls the runtime's software fma, many times slower.
        for (a, &q) in acc.iter_mut().zip(&qs) {
            let x = row[q] - mean[q];
            a[0] += x * c;
            a[1] += x * s;
        }
        (s, c) = (s * dc + c * ds, c * dc - s * ds);
    }
    acc.map(|[re, im]| re.hypot(im))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sampled_cosine_gives_its_amplitude_in_its_bin_only() {
        // One system period of 700 rows holding 5 cycles of a cosine and 10
        // of a sine, each row summed over 3 visits.
        let n = 700;
        let rows: Vec<[f64; 4]> = (0..n)
            .map(|r| {
                let t = r as f64 / n as f64 * 2.0 * std::f64::consts::PI;
                let x = 2.0 + 0.3 * (5.0 * t + 0.4).cos() + 0.05 * (10.0 * t).sin();
                [x, 0.0, 3.0 * x, 0.0]
            })
            .collect();
        let rows3: Vec<[f64; 4]> = rows.iter().map(|r| r.map(|v| 3.0 * v)).collect();
        let a = amplitudes(&rows3, 3 * n as u64, [5, 7], [10, 20, 20, 40], 2);
        assert_eq!(a[1].input_order, 20.0);
        assert_eq!(a[3].input_order, 20.0);
        assert_eq!(a.len(), 4);
        assert!((a[0].dte - 0.3).abs() < 1e-12, "{a:?}");
        assert!((a[0].force - 0.9).abs() < 1e-12, "{a:?}");
        assert!((a[1].dte - 0.05).abs() < 1e-12, "{a:?}");
        // Stage 2 reads the other columns (zero) and other bins.
        assert!(a[2].dte < 1e-12 && a[3].force < 1e-12, "{a:?}");
    }

    #[test]
    fn levels_are_floored_but_a_nan_stays_nan() {
        assert_eq!(db(10.0, 1.0), 20.0);
        assert_eq!(db(0.0, 1.0), DB_FLOOR);
        assert!(db(f64::NAN, 1.0).is_nan());
    }
}

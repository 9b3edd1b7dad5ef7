//! Settings and limits shared by the input, the model and the analysis:
//! how one simulation is stepped and measured ([`SimSettings`]) and the hard
//! limits of what gearopt accepts (largest speed, steps per mesh period,
//! design-file size).
//!
//! This module sits low in the layers (only [`crate::error`] below it) so
//! that the design-file parser, the model builder and the integrators read
//! the same definitions without depending on each other.

use serde::Serialize;

/// Largest dimensionless stage-1 mesh frequency Omega1 the solver accepts
/// (100 times the characteristic frequency w_n).
pub const MAX_OMEGA1: f64 = 100.0;

/// Most RK4 steps per mesh period (the documented maximum of
/// `steps_per_period`, also for `auto`).
pub const MAX_STEPS_PER_PERIOD: u32 = 100_000;

/// Largest design file read, bytes (1 MB; the shipped designs are < 4 kB).
pub const MAX_DESIGN_FILE_BYTES: u64 = 1_000_000;

/// Steps per stage-1 mesh period `Tp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StepsPerPeriod {
    /// Exactly this many.
    Fixed(u32),
    /// The smallest integer >= 200 with `h <= T_nat_min / 50` (docs/model.md
    /// section 10), at most 100,000; a design that needs more is an input
    /// error (see [`crate::analysis::response::Plan::new`]).
    Auto,
}

/// Transient length before the measurement window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Transient {
    /// This many `Tp`, rounded up to whole system periods.
    Fixed(u32),
    /// At least `ln(1 / tol) / sigma` (sigma the slowest decay rate of the
    /// linearised mean system), capped, stopping earlier once the Poincare
    /// points have converged to `tol`.
    Auto,
}

/// Settings of one simulation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct SimSettings {
    /// Step control.
    pub steps_per_period: StepsPerPeriod,
    /// Transient control.
    pub transient: Transient,
    /// Measurement window in `Tp`, rounded up to whole system periods.
    pub measure_periods: u32,
    /// Relative tolerance of the automatic transient (and of its early stop).
    pub transient_tol: f64,
    /// Cap of the automatic transient in `Tp`.
    pub transient_cap_periods: u32,
    /// Relative tolerance for two Poincare points to count as equal when
    /// labelling the period.
    pub period_tol: f64,
    /// Largest period (in system periods) that gets a label; longer is aperiodic.
    pub max_period: u32,
    /// Start time of the run in whole `Tp` (tau0 = k Tp); 0 normally. A run at
    /// `phi2` started `k Tp` late is the image of a run at
    /// `phi2 - k z3 / z2 (mod 1)` started at 0 (docs/model.md section 16).
    pub start_offset_tp: u64,
    /// Shorten the window of a converged periodic response: when the
    /// automatic transient has converged onto an orbit of `p` system
    /// periods, measure over the fewest whole orbits covering at least
    /// [`PERIODIC_WINDOW_MIN_TP`] (at most `measure_periods`). The RMS over
    /// any whole number of periods of a periodic orbit is the same, so only
    /// the cost changes; responses that did not converge keep the full
    /// window. Used by the advisor's band objective; off by default.
    pub periodic_window: bool,
    /// Extrapolate the automatic transient to its limit (docs/model.md
    /// section 22): once the Poincare points one system period apart
    /// contract, a recurrence of order 1 or 2 fitted to five of them gives
    /// the limit they approach, and the transient goes on from there until
    /// the unchanged residual test certifies it. The same steady states to
    /// the transient tolerance in fewer periods. Used by the advisor's band
    /// objective; off by default (so `simulate` and `sweep` integrate the
    /// transient as it comes).
    #[serde(default)]
    pub extrapolate_transient: bool,
    /// Mesh orders `1..=orders` of each stage whose amplitudes (dynamic
    /// transmission error and dynamic mesh force) the window measures
    /// (docs/model.md section 23); 0 (the default) measures none, at no
    /// cost. At most [`MAX_ORDERS`].
    #[serde(default, skip_serializing_if = "is_zero")]
    pub orders: u32,
}

/// Whether `n` is 0 (none measured: left out of JSON, so outputs without
/// orders are those of before).
fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// Largest [`SimSettings::orders`].
pub const MAX_ORDERS: u32 = 12;

/// Shortest window of [`SimSettings::periodic_window`], in `Tp`.
pub const PERIODIC_WINDOW_MIN_TP: u64 = 10;

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            steps_per_period: StepsPerPeriod::Fixed(200),
            transient: Transient::Auto,
            measure_periods: 50,
            transient_tol: 1e-6,
            transient_cap_periods: 3000,
            period_tol: 1e-5,
            max_period: 8,
            start_offset_tp: 0,
            periodic_window: false,
            extrapolate_transient: false,
            orders: 0,
        }
    }
}

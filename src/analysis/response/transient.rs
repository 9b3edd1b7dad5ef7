//! The transient schedule shared by the scalar and the lane path: fixed or
//! automatic length, early stop on converged Poincare points, and the window
//! length that follows.

use super::accel::{FIT_POINTS, extrapolate};
use super::convergence::{
    BLOCK, EXTRAPOLATED_ROUNDING_FLOOR, ROUNDING_FLOOR, ResidualTracker, rel_dist,
};
use super::{Plan, TransientReport};
use crate::settings::{PERIODIC_WINDOW_MIN_TP, SimSettings, Transient};
use std::f64::consts::PI;

/// Transient and window lengths of one run at one speed, shared by
/// [`simulate`] and the lane path so both follow exactly the same rules.
///
/// Fixed transients run exactly their length, rounded up to whole system
/// periods. The automatic one runs to the linear estimate
/// `ln(1/tol)/sigma`, stops earlier once the Poincare points have
/// converged, and past the estimate keeps going (up to the cap) only while
/// they still contract towards convergence.
pub(crate) struct Schedule {
    auto: bool,
    target_tp: u64,
    cap_tp: u64,
    sys_tp: u64,
    /// Poincare points per system period in the convergence test.
    stride: usize,
    /// Steps of one transient chunk (one Poincare point).
    pub(crate) chunk_steps: u64,
    chunk_tp: u64,
    /// Steps of one system period (one window chunk).
    pub(crate) sys_steps: u64,
    max_p: usize,
    rho: f64,
    tol: f64,
    full_tp: u64,
    periodic_window: bool,
    extrapolate: bool,
}

impl Schedule {
    /// `Tp` per system period.
    pub(crate) fn sys_tp(&self) -> u64 {
        self.sys_tp
    }

    /// The automatic transient's expected length with extrapolation, `Tp`
    /// (for the work estimates of `analysis::budget`): about three jumps,
    /// each from [`FIT_POINTS`] system periods and each cutting the
    /// distance to the orbit by about two of the six decades of the default
    /// tolerance (as measured on the shipped designs), then the residual
    /// test's two blocks of chunks and one lag.
    pub(crate) fn expected_extrapolated_tp(&self) -> u64 {
        EXPECTED_JUMPS * FIT_POINTS as u64 * self.sys_tp
            + 2 * BLOCK as u64 * self.chunk_tp
            + self.sys_tp
    }

    /// The residual test's rounding floor.
    fn floor(&self) -> f64 {
        if self.extrapolate {
            EXTRAPOLATED_ROUNDING_FLOOR
        } else {
            ROUNDING_FLOOR
        }
    }

    pub(crate) fn new(plan: &Plan, settings: &SimSettings, omega1: f64) -> Self {
        let n_p = plan.n_p as u64;
        let tp_tau = 2.0 * PI / omega1;
        let rho = (-plan.sigma * plan.sys_tp as f64 * tp_tau).exp();
        let max_p = settings.max_period as usize;
        let (auto, target_tp, cap_tp) = match settings.transient {
            Transient::Fixed(n) => {
                let n = plan.whole_systems(n as u64);
                (false, n, n)
            }
            Transient::Auto => {
                let cap = plan.whole_systems(settings.transient_cap_periods as u64);
                let need = if plan.sigma > 0.0 {
                    ((1.0 / settings.transient_tol).ln() / plan.sigma / tp_tau).ceil()
                } else {
                    f64::INFINITY
                };
                let need = if need < cap as f64 {
                    plan.whole_systems(need as u64)
                } else {
                    cap
                };
                (true, need.min(cap), cap)
            }
        };
        // With `periodic_window` (the advisor's objective) and long system
        // periods (at least 2 BLOCK mesh periods, where the per-system-period
        // test would need 2 BLOCK + 1 system periods at least), test
        // convergence on one point per mesh period, compared with the same
        // phase a system period earlier; the transient still ends on a
        // whole system period, so the window and the final state keep their
        // phase.
        let stride = if settings.periodic_window && auto && plan.sys_tp >= 3 {
            plan.sys_tp as usize
        } else {
            1
        };
        let sys_steps = n_p * plan.sys_tp as u64;
        let (chunk_steps, chunk_tp) = if stride > 1 {
            (n_p, 1)
        } else {
            (sys_steps, plan.sys_tp as u64)
        };
        Schedule {
            auto,
            target_tp,
            cap_tp,
            sys_tp: plan.sys_tp as u64,
            stride,
            chunk_steps,
            chunk_tp,
            sys_steps,
            max_p,
            rho,
            tol: settings.transient_tol,
            full_tp: plan.whole_systems(settings.measure_periods.max(1) as u64),
            periodic_window: settings.periodic_window,
            extrapolate: auto && settings.extrapolate_transient,
        }
    }
}

/// Largest relative distance between the newest two system-period points
/// at which the transient extrapolates: closer to the orbit than this the
/// map is linear to the fit's accuracy.
const MAX_JUMP_DISTANCE: f64 = 1e-2;

/// Whether every system-period distance of `x` is below the one before
/// (by 0.1 %): the points contract towards one point of the map.
fn contracting(x: &[[f64; 6]; FIT_POINTS]) -> bool {
    let d: [f64; FIT_POINTS - 1] = std::array::from_fn(|i| rel_dist(&x[i + 1], &x[i]));
    d.windows(2).all(|w| w[1] <= 0.999 * w[0])
}

/// Jumps of a typical extrapolated transient
/// ([`Schedule::expected_extrapolated_tp`]).
const EXPECTED_JUMPS: u64 = 3;

/// Largest number of extrapolations ([`super::accel`]) per transient.
const MAX_JUMPS: u32 = 4;

/// The transient of one run: its Poincare points and convergence estimate.
pub(crate) struct TransientState {
    points: ResidualTracker,
    res: f64,
    res_p: usize,
    done_tp: u64,
    /// The newest whole-system-period points since the start or the last
    /// extrapolation, oldest first (`sys_n` of them).
    sys: Box<[[f64; 6]; FIT_POINTS]>,
    sys_n: usize,
    jumps: u32,
    /// The transient does not stop on its linear estimate before this
    /// (`Tp`): after an extrapolation, the residual test needs its blocks
    /// of points again.
    hold_tp: u64,
}

impl TransientState {
    /// A transient starting from `y0`.
    pub(crate) fn new(s: &Schedule, y0: &[f64; 6]) -> Self {
        let mut points = ResidualTracker::new(s.max_p, s.rho, s.stride, s.floor());
        points.push(y0, true);
        let mut sys = Box::new([[0.0; 6]; FIT_POINTS]);
        sys[0] = *y0;
        TransientState {
            points,
            res: f64::INFINITY,
            res_p: 0,
            done_tp: 0,
            sys,
            sys_n: 1,
            jumps: 0,
            hold_tp: 0,
        }
    }

    /// Whether another chunk of [`Schedule::chunk_steps`] is to be run.
    pub(crate) fn wants_more(&self, s: &Schedule) -> bool {
        if self.done_tp >= s.cap_tp {
            return false;
        }
        let whole = self.done_tp.is_multiple_of(s.sys_tp);
        if whole && self.done_tp >= s.target_tp.max(self.hold_tp) && !self.res.is_finite() {
            return false;
        }
        !(whole && s.auto && self.res <= s.tol)
    }

    /// Record the state `y` at the end of a chunk. A fixed transient never
    /// stops on its residual, so only its final residual is evaluated.
    /// Returns the state to go on from instead of `y` when the automatic
    /// transient extrapolates to its limit ([`super::accel`]): at a whole
    /// system period, not yet converged, from [`FIT_POINTS`] system-period
    /// points since the start or the last extrapolation, at most
    /// [`MAX_JUMPS`] times, and only where the cap leaves the residual
    /// test room to certify the new start (two blocks of points and the
    /// lags; the stop on the linear estimate waits for them too).
    pub(crate) fn push(&mut self, s: &Schedule, y: &[f64; 6]) -> Option<[f64; 6]> {
        self.done_tp += s.chunk_tp;
        // A fixed transient evaluates its residual once, at its end, on the
        // distances of its last 2 BLOCK points only.
        let left = (s.cap_tp - self.done_tp.min(s.cap_tp)) / s.chunk_tp;
        self.points.push(y, s.auto || left < 2 * BLOCK as u64);
        if s.auto || self.done_tp >= s.cap_tp {
            (self.res, self.res_p) = self.points.residual();
        }
        if !(s.extrapolate && self.done_tp.is_multiple_of(s.sys_tp)) {
            return None;
        }
        if self.sys_n == FIT_POINTS {
            self.sys.rotate_left(1);
            self.sys_n -= 1;
        }
        self.sys[self.sys_n] = *y;
        self.sys_n += 1;
        // Room to certify a new start: two blocks and the longest lag.
        let certify_tp = (2 * BLOCK as u64 * s.chunk_tp) + s.max_p as u64 * s.sys_tp;
        // Only once the points contract, each system-period distance below
        // the one before or the residual test seeing them contract towards
        // an orbit of one system period, and close to it: not while the
        // state is still swinging over from another branch, where a fit
        // of the first points once aimed at the orbit that had just
        // vanished (the run-up of the spur reducer at Omega1 = 0.3632).
        let approaching = || contracting(&self.sys) || (self.res.is_finite() && self.res_p == 1);
        if self.res <= s.tol
            || self.sys_n < FIT_POINTS
            || !approaching()
            || self.jumps >= MAX_JUMPS
            || self.done_tp + certify_tp > s.cap_tp
        {
            return None;
        }
        // The residual test's bound on the distance to the limit, from the
        // newest system-period distance and the linear contraction.
        let d = rel_dist(&self.sys[FIT_POINTS - 1], &self.sys[FIT_POINTS - 2]);
        let near = d <= MAX_JUMP_DISTANCE && s.rho < 1.0;
        if !near {
            return None;
        }
        let x = extrapolate(&self.sys, d / (1.0 - s.rho))?;
        self.jumps += 1;
        self.points = ResidualTracker::new(s.max_p, s.rho, s.stride, s.floor());
        self.points.push(&x, true);
        (self.res, self.res_p) = (f64::INFINITY, 0);
        self.sys[0] = x;
        self.sys_n = 1;
        self.hold_tp = self.done_tp + certify_tp;
        Some(x)
    }

    /// The report of the finished transient.
    pub(crate) fn report(&self, s: &Schedule) -> TransientReport {
        TransientReport {
            mode: if s.auto { "auto" } else { "fixed" },
            periods: self.done_tp,
            target_periods: s.target_tp,
            converged: self.res <= s.tol,
            residual: self.res.is_finite().then_some(self.res),
        }
    }

    /// Window length in `Tp` after the finished transient: the full
    /// window, or with [`SimSettings::periodic_window`] on a converged
    /// orbit the fewest whole orbits covering [`PERIODIC_WINDOW_MIN_TP`].
    pub(crate) fn measure_tp(&self, s: &Schedule) -> u64 {
        if s.periodic_window && self.res <= s.tol && self.res_p > 0 {
            let orbit = self.res_p as u64 * s.sys_tp;
            (PERIODIC_WINDOW_MIN_TP.div_ceil(orbit) * orbit).min(s.full_tp.max(orbit))
        } else {
            s.full_tp
        }
    }
}

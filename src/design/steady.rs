//! Steady states of the band objective as periodic orbits (issue 11, item
//! 5): Newton shooting instead of waiting for a lightly damped transient,
//! with the integration as the fallback (docs/advice.md section 1a,
//! docs/orbits.md "Where it is used").
//!
//! **What is computed.** Every point of the objective's continuation sweeps
//! (one `(phi2, Omega1, branch)`) is started from a state: the design's
//! initial state, or the previous speed's final state. The integration
//! ([`crate::analysis::simulate`]) runs the automatic transient from it,
//! then measures a window of whole system periods. Here the same point is
//! instead:
//!
//! 1. **shot**: the orbit of one system period `T_sys` (or of the period
//!    the integration labelled at the line's previous point, up to
//!    [`MAX_PERIOD`]) is solved by single Newton shooting on the point's own
//!    RK4 map ([`crate::orbits::shoot`], from the start state integrated
//!    over [`SEED_TP`] mesh periods, at most [`MAX_NEWTON`] iterations) and
//!    kept only if the relative mismatch reached `1e-10` and every Floquet
//!    multiplier lies inside the unit circle (`max |mu| < 1`,
//!    [`crate::orbits::is_stable`]);
//! 2. **checked**: it must be the orbit the transient from the start state
//!    goes to, not another attractor (coexisting orbits near a resonance).
//!    Either the trajectory provably stays in the orbit's contact regime
//!    ([`stays_in_contact_regime`]: an orbit without contact changes and a
//!    predicted deviation inside its contact margin), or the trajectory is
//!    followed until it is within [`CLOSE`] of the orbit while following
//!    the orbit's linearisation ([`in_linear_neighbourhood`]), at most for
//!    the automatic transient's own linear estimate;
//! 3. **measured**: the measurement window of the integration is run from
//!    the orbit's start state over one orbit: the same code, so every
//!    observable (RMS, mesh-force statistics, DTE, separation) is the
//!    quantity the integration measures over whole orbits once its
//!    transient has died out (over any whole number of orbits the window
//!    statistics are the same), to the orbit's `1e-10` instead of the
//!    transient's tolerance.
//!
//! A point whose orbit is not accepted ([`Rejection`]: no convergence, as
//! for a quasi-periodic or chaotic response; an unstable orbit; a
//! trajectory heading elsewhere) is integrated exactly as before from the
//! same start state, bit-identical to the integration's point
//! ([`Source::Fallback`]). After an integrated point that did not settle on
//! an orbit (aperiodic), the line's next point is integrated without an
//! attempt ([`Source::Skipped`]). Continuation carries the final state
//! either way: the orbit's start state after whole orbits, or the
//! integration's final state.
//!
//! **Deterministic.** Each continuation line (one phasing) depends only on
//! its own points; lines walk the speeds together, shooting in parallel
//! and integrating the rejected points in SIMD lanes (bit-identical to one
//! simulation each), so the result depends neither on the thread count nor
//! on the lane grouping.
//!
//! **When.** [`crate::input::SteadyState::Auto`] (the default of `[advisor]
//! steady_state`) shoots on lightly damped designs, where the automatic
//! transient's linear estimate averaged over the band is at least
//! [`AUTO_MIN_SYSTEM_PERIODS`] system periods ([`auto_uses_orbits`],
//! measurements in BENCHMARKS.md).

use crate::analysis::lanes::{self, Isa};
use crate::analysis::response::{Period, Plan, Response, TransientReport, simulate};
use crate::analysis::sweep::{Direction, Progress, Sweep, SweepPoint};
use crate::error::Result;
use crate::model::GearTrain;
use crate::orbits::flow::{advance, advance_variational};
use crate::orbits::{GearFlow, Method, ShootingSettings, is_stable, multipliers, shoot};
use crate::par::try_map_in_order;
use crate::settings::SimSettings;
use crate::settings::{StepsPerPeriod, Transient};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// How one point of an evaluation was found ([`Source::Integration`] by
/// default, also when read from a record written before sources existed).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// Integrated (the objective does not shoot).
    #[default]
    Integration,
    /// A stable periodic orbit found by shooting, measured over whole orbits.
    Orbit,
    /// Shooting found no acceptable orbit; integrated from the same start.
    Fallback,
    /// Integrated without a shooting attempt: the line's previous point was
    /// an integrated response that did not settle on an orbit (aperiodic).
    Skipped,
}

impl Source {
    /// Whether this is [`Source::Integration`] (serde's skip test).
    pub fn is_integration(&self) -> bool {
        *self == Source::Integration
    }
}

/// Length of the seed integration before Newton, in `Tp` (rounded up to
/// whole system periods).
pub const SEED_TP: u64 = 4;

/// Newton iterations of one shooting attempt (from the previous speed's
/// state a stable orbit converges in 1-3: the map is piecewise affine; a
/// point without an orbit should not cost more than the integration it
/// falls back to).
pub const MAX_NEWTON: usize = 12;

/// Transitions of the seed's last Poincare points that
/// [`in_linear_neighbourhood`] checks.
pub const LINEAR_CHECKS: usize = 3;

/// Largest relative one-period prediction error of the orbit's
/// linearisation on the seed's last Poincare points (see
/// [`in_linear_neighbourhood`]).
pub const LINEAR_TOL: f64 = 0.1;

/// The seed must come within this relative distance of the orbit,
/// `||p - y||_inf <= CLOSE ||y||_inf`, before the orbit is accepted (see
/// [`in_linear_neighbourhood`]).
pub const CLOSE: f64 = 1e-2;

/// Whether the last [`LINEAR_CHECKS`] orbit transitions of the trajectory
/// `seed` (its Poincare points, one per orbit period) follow the
/// linearisation of the orbit through `y` with monodromy matrix `m`,
/// `||(p_{k+1} - y) - M (p_k - y)||_inf <= LINEAR_TOL ||p_k - y||_inf` (plus
/// rounding), and its last point lies within [`CLOSE`] of `y`. A
/// trajectory that has come this close to a stable orbit while following
/// its linearised dynamics is on its way to that orbit, as the transient
/// would find; one on its way to another attractor (coexisting orbits near
/// a resonance, a subharmonic, chaotic motion) does not pass.
pub fn in_linear_neighbourhood(seed: &[[f64; 6]], y: &[f64; 6], m: &crate::orbits::Mat<6>) -> bool {
    let scale = y.iter().map(|v| v.abs()).fold(1e-9, f64::max);
    let n = seed.len();
    let dev = |k: usize| nalgebra::Vector6::from_fn(|i, _| seed[k][i] - y[i]);
    n > LINEAR_CHECKS
        && dev(n - 1).amax() <= CLOSE * scale
        && (n - 1 - LINEAR_CHECKS..n - 1).all(|k| {
            let (e0, e1) = (dev(k), dev(k + 1));
            (e1 - m * e0).amax() <= LINEAR_TOL * e0.amax() + 1e-9 * scale
        })
}

/// [`crate::input::SteadyState::Auto`] shoots when the automatic transient's linear
/// estimate, averaged over the band, is at least this many system periods.
/// Measured (BENCHMARKS.md, single thread, objective alone): 0.6-1.0 times
/// the integration's speed at 100 (designs/spur-reducer.toml), 1.2-1.8 at
/// 66-319 (paper-table2, paper-40-20), 1.5-2.7 from 281 up on periodic
/// designs, 1.1 on a lightly damped one with chaotic stretches; a whole
/// `check` 1.8 times faster at 637 (paper-20-20) and 4.2 at 666 (a lightly
/// damped Table 2 train). The rule keeps the integration unless the gain
/// is clear.
pub const AUTO_MIN_SYSTEM_PERIODS: f64 = 400.0;

/// Speeds of [`mean_transient_periods`]'s average, uniform over the band.
pub const AUTO_SAMPLES: usize = 33;

/// The automatic transient's linear estimate `ln(1/tol) / sigma` (in whole
/// system periods, capped at `transient_cap_periods`; a fixed transient as
/// given), averaged over [`AUTO_SAMPLES`] speeds uniform over the band
/// `[lo, hi]` (Omega1), in system periods `T_sys`. The band, not the
/// objective's grid, so every grid of a design decides alike.
pub fn mean_transient_periods(train: &GearTrain, band: [f64; 2], settings: &SimSettings) -> f64 {
    let sigma = train.coefficients().modal().slowest_decay_rate;
    let sys = train.phasing().system_period_mesh_cycles as f64;
    let whole = |tp: f64| (tp / sys).ceil();
    let cap = whole(settings.transient_cap_periods as f64);
    let transient = |w: f64| match settings.transient {
        Transient::Fixed(n) => whole(n as f64),
        Transient::Auto if sigma > 0.0 => {
            let tp_tau = 2.0 * PI / w;
            whole((1.0 / settings.transient_tol).ln() / sigma / tp_tau).min(cap)
        }
        Transient::Auto => cap,
    };
    let [lo, hi] = band;
    (0..AUTO_SAMPLES)
        .map(|k| transient(lo + (hi - lo) * k as f64 / (AUTO_SAMPLES - 1) as f64))
        .sum::<f64>()
        / AUTO_SAMPLES as f64
}

/// Whether [`crate::input::SteadyState::Auto`] shoots for `train` on the band `[lo, hi]`
/// (Omega1) with `settings`: when the transient is automatic (a fixed
/// transient defines the objective by its length, which an orbit does not
/// reproduce), the runs start at tau = 0, and [`mean_transient_periods`] is
/// at least [`AUTO_MIN_SYSTEM_PERIODS`] (lightly damped designs).
pub fn auto_uses_orbits(train: &GearTrain, band: [f64; 2], settings: &SimSettings) -> bool {
    settings.transient == Transient::Auto
        && settings.start_offset_tp == 0
        && mean_transient_periods(train, band, settings) >= AUTO_MIN_SYSTEM_PERIODS
}

/// How the points of an evaluation were found, when the objective shoots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct SteadyCounts {
    /// Points found as stable periodic orbits ([`Source::Orbit`]).
    pub orbits: usize,
    /// Points integrated after a rejected orbit ([`Source::Fallback`]).
    pub fallbacks: usize,
    /// Points integrated without an attempt ([`Source::Skipped`]).
    pub skipped: usize,
}

/// Why shooting gave no acceptable orbit at a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rejection {
    /// The settings or the point are outside what shooting handles (a
    /// start offset, an invalid speed or phasing: the integration reports it).
    NotApplicable,
    /// The seed integration diverged.
    Diverged,
    /// Newton did not reach the `1e-10` mismatch within [`MAX_NEWTON`]
    /// iterations (no periodic orbit of one system period nearby:
    /// quasi-periodic, chaotic or subharmonic response).
    NotConverged,
    /// The orbit has a Floquet multiplier on or outside the unit circle.
    Unstable,
    /// The seed does not follow the orbit's linearisation
    /// ([`in_linear_neighbourhood`]): it may be heading elsewhere.
    Elsewhere,
}

/// The orbit of one point, measured as the integration measures its window,
/// or `None` when shooting finds no acceptable orbit (see the module docs).
/// `period` is the orbit's period in system periods (1 normally; the
/// integration's label of the previous point when that was a subharmonic).
pub fn orbit_point(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    settings: &SimSettings,
    start: &[f64; 6],
    period: u32,
) -> Option<Response> {
    try_orbit(train, omega1, phi2, settings, start, period).ok()
}

/// [`orbit_point`] with the reason of a rejection.
pub fn try_orbit(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    settings: &SimSettings,
    start: &[f64; 6],
    period: u32,
) -> std::result::Result<Response, Rejection> {
    use Rejection::*;
    if settings.start_offset_tp != 0 || period == 0 || period > MAX_PERIOD {
        return Err(NotApplicable);
    }
    let plan = Plan::new(train, omega1, settings).map_err(|_| NotApplicable)?;
    let flow = GearFlow::new(train, omega1, phi2, plan.n_p).map_err(|_| NotApplicable)?;
    let orbit_tp = period as u64 * plan.sys_tp as u64;
    let orbit_steps = (orbit_tp * plan.n_p as u64) as usize;
    // Seed: whole orbits, at least SEED_TP and LINEAR_CHECKS + 1 orbits.
    let orbits = SEED_TP.div_ceil(orbit_tp);
    let mut seed = vec![*start];
    for _ in 0..orbits {
        let mut y = seed[seed.len() - 1];
        advance(&flow, 0, orbit_steps, &mut y, None);
        if !y.iter().all(|v| v.is_finite() && v.abs() < DIVERGENCE) {
            return Err(Diverged);
        }
        seed.push(y);
    }
    let orbit = shoot(
        &flow,
        &seed[seed.len() - 1],
        &ShootingSettings {
            max_iter: MAX_NEWTON,
            method: Method::Single,
            period: period as usize,
            ..ShootingSettings::default()
        },
    );
    if !orbit.converged {
        return Err(NotConverged);
    }
    let monodromy = orbit.eval.monodromy();
    if !is_stable(&multipliers(&monodromy)) {
        return Err(Unstable);
    }
    let y = orbit.y0();
    // Follow the trajectory from the seed until it is close to the orbit
    // (at most the linear transient estimate; a trajectory that moves away
    // or stalls is heading elsewhere).
    let scale = y.iter().map(|v| v.abs()).fold(1e-9, f64::max);
    let dist = |p: &[f64; 6]| {
        p.iter()
            .zip(&y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let budget = tracking_budget(&plan, settings, omega1) / orbit_tp;
    let far = FAR * dist(&seed[seed.len() - 1]).max(CLOSE * scale);
    let mut tracked = 0u64;
    let certified = stays_in_contact_regime(
        &flow,
        &y,
        &monodromy,
        &seed[seed.len() - 1],
        train.coefficients().backlash,
        orbit_steps,
    );
    while !certified && !in_linear_neighbourhood(&seed, &y, &monodromy) {
        if tracked >= budget || dist(&seed[seed.len() - 1]) > far {
            return Err(Elsewhere);
        }
        let mut p = seed[seed.len() - 1];
        advance(&flow, 0, orbit_steps, &mut p, None);
        seed.push(p);
        tracked += 1;
    }
    let orbits = orbits + tracked;
    // The integration's window over one orbit: over any whole number of
    // orbits (the integration's periodic window covers 10 Tp) every
    // statistic of the window is the same, to the rounding of the sums.
    let window = orbit_tp;
    let measure = SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(plan.n_p),
        transient: Transient::Fixed(0),
        measure_periods: window as u32,
        periodic_window: false,
        ..*settings
    };
    let mut r = simulate(train, omega1, phi2, &measure, &y, None).map_err(|_| Diverged)?;
    r.transient = TransientReport {
        mode: "orbit",
        periods: orbits * orbit_tp,
        target_periods: 0,
        converged: true,
        residual: Some(orbit.eval.rel),
    };
    Ok(r)
}

/// Share of the orbit's contact margin that the predicted deviation may
/// use in [`stays_in_contact_regime`] (the rest covers the RK4 stage
/// arguments between the steps).
pub const MARGIN_SHARE: f64 = 0.5;

/// Whether the trajectory from `p` provably converges to the orbit through
/// `y` (monodromy `m`, `steps` RK4 steps per orbit) without a contact
/// change: the orbit keeps every mesh on one side of its backlash corners
/// throughout (no separation or contact change on the orbit, so the map is
/// affine near it), and the deviation `delta(t) = Phi(t) M^k (p - y)`
/// predicted by the linearisation stays inside that margin for every
/// `k >= 0` and every step `t` of the orbit, with `Phi(t)` the fundamental
/// matrix along the orbit: `max_t ||row_i Phi(t)||_1 max_k ||M^k e||_inf
/// <= MARGIN_SHARE min_t ||q_i(t)| - b_i|` for both meshes. Then the
/// dynamics of the deviation are exactly those linearised ones and the
/// transient converges onto this orbit; the trajectory need not be
/// followed. Orbits with a contact change (tooth separation) are not
/// certified this way ([`in_linear_neighbourhood`] decides).
pub fn stays_in_contact_regime(
    flow: &GearFlow,
    y: &[f64; 6],
    m: &crate::orbits::Mat<6>,
    p: &[f64; 6],
    backlash: [f64; 2],
    steps: usize,
) -> bool {
    let e = nalgebra::Vector6::from_fn(|i, _| p[i] - y[i]);
    let mut v = e;
    let mut peak = e.amax();
    let mut k = 0;
    while v.amax() > 1e-6 * peak.max(f64::MIN_POSITIVE) {
        if k >= 1_000_000 {
            return false;
        }
        v = m * v;
        peak = peak.max(v.amax());
        k += 1;
    }
    let mut z = *y;
    let mut phi = crate::orbits::Mat::<6>::identity();
    let mut gain = [1.0f64; 2];
    let mut margin = [f64::INFINITY; 2];
    let side = |q: f64, b: f64| (q > b, q < -b);
    let start = [side(y[0], backlash[0]), side(y[1], backlash[1])];
    for i in 0..2 {
        margin[i] = (y[i].abs() - backlash[i]).abs();
    }
    for st in 0..steps {
        phi = advance_variational(flow, 2 * st, 1, &mut z, None) * phi;
        for i in 0..2 {
            if side(z[i], backlash[i]) != start[i] {
                return false;
            }
            margin[i] = margin[i].min((z[i].abs() - backlash[i]).abs());
            gain[i] = gain[i].max(phi.row(i).iter().map(|x| x.abs()).sum());
        }
    }
    (0..2).all(|i| gain[i] * peak <= MARGIN_SHARE * margin[i])
}

/// A trajectory that moves this many times farther from the orbit than
/// where tracking started is heading elsewhere.
pub const FAR: f64 = 10.0;

/// Most `Tp` the trajectory is followed towards an orbit: the automatic
/// transient's linear estimate `ln(1/tol)/sigma` (capped), which the
/// integration would need anyway; a fixed transient's length.
fn tracking_budget(plan: &Plan, settings: &SimSettings, omega1: f64) -> u64 {
    let cap = plan.whole_systems(settings.transient_cap_periods as u64);
    match settings.transient {
        Transient::Fixed(n) => plan.whole_systems(n as u64),
        Transient::Auto if plan.sigma > 0.0 => {
            let tp_tau = 2.0 * PI / omega1;
            let need = (1.0 / settings.transient_tol).ln() / plan.sigma / tp_tau;
            if need < cap as f64 {
                plan.whole_systems(need.ceil() as u64)
            } else {
                cap
            }
        }
        Transient::Auto => cap,
    }
}

/// Largest orbit period (system periods) shooting is tried for.
pub const MAX_PERIOD: u32 = 4;

/// State magnitude beyond which the seed counts as diverged (the
/// integration's own divergence limit).
const DIVERGENCE: f64 = 1e8;

/// What the next point of a continuation line tries: shooting with this
/// period, or (`None`) the integration directly. After an orbit, the same
/// period; after an integrated point, the period the integration labelled
/// when its transient converged onto an orbit of at most [`MAX_PERIOD`]
/// system periods, else (an aperiodic, chaotic or quasi-periodic response,
/// or one still drifting at the cap) none: the next point is integrated
/// too, as the response there is most likely aperiodic as well, until an
/// integrated point converges again.
fn next_attempt(r: &Response, source: Source, period: u32) -> Option<u32> {
    match (source, r.period) {
        (Source::Orbit, _) => Some(period),
        (_, Period::Periodic(k)) if r.transient.converged && k <= MAX_PERIOD => Some(k),
        _ => None,
    }
}

/// [`crate::analysis::sweep::sweep`] with every point found by
/// [`orbit_point`] where it is accepted, by the integration otherwise; the
/// same output order (by `phi2`, then direction, then sweep order), with
/// the source of every point.
///
/// The continuation lines (one per phasing) walk the speeds together: at
/// each speed the lines that try shooting do so in parallel, then the
/// points without an accepted orbit are integrated together in SIMD lanes
/// ([`lanes::simulate_group`], bit-identical to one simulation per point).
/// Each line's points depend only on that line, so the result does not
/// depend on the thread count or the lane grouping. A line whose point
/// fails ends there; the first failing phasing in input order is the error.
pub fn sweep_orbits(
    train: &GearTrain,
    omegas: &[f64],
    phis: &[f64],
    mode: Sweep,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
) -> Result<(Vec<SweepPoint>, Vec<Source>)> {
    let isa = Isa::detect();
    let threads = lanes::free_threads();
    let n = phis.len();
    let mut lines: Vec<Result<Vec<(SweepPoint, Source)>>> =
        (0..n).map(|_| Ok(Vec::new())).collect();
    let mut state = vec![*y0; n];
    let mut attempt: Vec<Option<u32>> = vec![Some(1); n];
    for &d in mode.directions() {
        let order: Vec<f64> = match d {
            Direction::Down => omegas.iter().rev().copied().collect(),
            _ => omegas.to_vec(),
        };
        for &w in &order {
            let active: Vec<usize> = (0..n).filter(|&k| lines[k].is_ok()).collect();
            if active.is_empty() {
                break;
            }
            let starts: Vec<[f64; 6]> = active
                .iter()
                .map(|&k| {
                    if d == Direction::Independent {
                        *y0
                    } else {
                        state[k]
                    }
                })
                .collect();
            let tries: Vec<Option<u32>> = active
                .iter()
                .map(|&k| {
                    if d == Direction::Independent {
                        Some(1)
                    } else {
                        attempt[k]
                    }
                })
                .collect();
            let orbits: Vec<Option<Response>> = active
                .par_iter()
                .zip(&starts)
                .zip(&tries)
                .map(|((&k, y), t)| t.and_then(|p| orbit_point(train, w, phis[k], settings, y, p)))
                .collect();
            // The rest in lane groups.
            let rest: Vec<usize> = (0..active.len()).filter(|&i| orbits[i].is_none()).collect();
            let sizes = lanes::group_sizes(rest.len(), isa, threads);
            let firsts = lanes::group_starts(&sizes);
            let sims: Vec<Vec<Result<Response>>> =
                try_map_in_order(firsts.par_iter().zip(&sizes), |(&first, &m)| {
                    let idx = &rest[first..first + m];
                    let ps: Vec<f64> = idx.iter().map(|&i| phis[active[i]]).collect();
                    let ys: Vec<[f64; 6]> = idx.iter().map(|&i| starts[i]).collect();
                    lanes::simulate_group(train, w, &ps, settings, &ys, isa)
                })?;
            let mut sims = sims.into_iter().flatten();
            for (i, (&k, orbit)) in active.iter().zip(orbits).enumerate() {
                let (r, source) = match orbit {
                    Some(r) => (Ok(r), Source::Orbit),
                    None => (
                        sims.next().expect("one simulation per rejected point"),
                        if tries[i].is_some() {
                            Source::Fallback
                        } else {
                            Source::Skipped
                        },
                    ),
                };
                match r {
                    Ok(r) => {
                        state[k] = r.final_state;
                        attempt[k] = next_attempt(&r, source, tries[i].unwrap_or(1));
                        if let Ok(v) = &mut lines[k] {
                            v.push((SweepPoint::new(&r, d), source));
                        }
                    }
                    Err(e) => lines[k] = Err(e),
                }
            }
            progress(active.len() as u64);
        }
    }
    let mut points = Vec::with_capacity(n * omegas.len() * mode.directions().len());
    let mut sources = Vec::with_capacity(points.capacity());
    for line in lines {
        for (p, s) in line? {
            points.push(p);
            sources.push(s);
        }
    }
    Ok((points, sources))
}

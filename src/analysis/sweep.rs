//! Frequency sweeps (with or without continuation), phasing maps and the
//! phasing benefit ("percentage decline", paper Figs. 8-11 and 16).
//!
//! Parallelism is at the sweep level only: independent points, or whole
//! continuation lines, run on rayon's pool and are collected in input order,
//! so the output does not depend on the number of threads.
//!
//! Every point runs in SIMD lanes ([`super::lanes`]): the phasings of one
//! speed are grouped into lanes (continuation lines walk the speeds
//! together, each lane from its own previous state) and rayon runs the
//! groups. The results are bit-identical to one scalar
//! simulation per point ([`sweep_scalar`]), so the output does not depend on
//! the lane count or the instruction set either.

use super::lanes::{self, Isa};
use super::response::{Dofs, OrderAmplitude, Period, Response, simulate};
use crate::error::Unbounded;
use crate::error::{Error, Result};
use crate::model::GearTrain;
use crate::par::try_map_in_order;
use crate::settings::SimSettings;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How consecutive frequencies are started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Every point starts from the design's initial state.
    Independent,
    /// Ascending `Omega1`, each point starting from the previous final state.
    Up,
    /// Descending `Omega1`, each point starting from the previous final state.
    Down,
}

/// Which sweeps to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sweep {
    /// Independent points.
    Independent,
    /// Continuation upwards.
    Up,
    /// Continuation downwards.
    Down,
    /// Continuation upwards, then downwards.
    Both,
}

impl Sweep {
    /// The directions run, in order.
    pub(crate) fn directions(self) -> &'static [Direction] {
        match self {
            Sweep::Independent => &[Direction::Independent],
            Sweep::Up => &[Direction::Up],
            Sweep::Down => &[Direction::Down],
            Sweep::Both => &[Direction::Up, Direction::Down],
        }
    }
}

/// One point of a sweep: the response summary that sweeps report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// Stage-1 dimensionless mesh frequency.
    pub omega1: f64,
    /// Stage-2 phasing (cycles).
    pub phi2: f64,
    /// How the point was started.
    pub direction: Direction,
    /// RMS of the six states over the window.
    pub rms: Dofs,
    /// Period label in system periods.
    pub period: Period,
    /// Fraction of the window with tooth separation, per stage.
    pub separation_fraction: [f64; 2],
    /// Fraction of the window with back-side contact, per stage.
    pub backside_fraction: [f64; 2],
    /// Transient used (Tp).
    pub transient_periods: u64,
    /// Whether the transient converged to its tolerance.
    pub converged: bool,
    /// RMS of the dimensionless mesh force per stage.
    pub mesh_force_rms: [f64; 2],
    /// Largest dimensionless mesh force per stage.
    pub mesh_force_max: [f64; 2],
    /// Mean dimensionless mesh force per stage (equals the static mesh force
    /// in a steady state).
    pub mesh_force_mean: [f64; 2],
    /// Standard deviation of the dimensionless mesh force per stage (the
    /// dynamic mesh force).
    pub mesh_force_std_dev: [f64; 2],
    /// Mesh deflection per stage about its mean, `std(q_i)` (units `b_n`).
    pub deflection_std_dev: [f64; 2],
    /// Kinematic dynamic transmission error per stage about its mean (units `b_n`).
    pub dte_std_dev: [f64; 2],
    /// Input torque T1 of this speed, N m: only for a design with a torque
    /// curve (omitted otherwise, so constant-torque outputs are unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_torque_nm: Option<f64>,
    /// Amplitudes of the mesh orders of both stages (dimensionless; empty
    /// when the sweep measures none, see `SimSettings::orders`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub orders: Vec<OrderAmplitude>,
}

impl SweepPoint {
    pub(crate) fn new(r: &Response, direction: Direction) -> Self {
        SweepPoint {
            omega1: r.omega1,
            phi2: r.phi2,
            direction,
            rms: r.rms,
            period: r.period,
            separation_fraction: r.separation_fraction,
            backside_fraction: r.backside_fraction,
            transient_periods: r.transient.periods,
            converged: r.transient.converged,
            mesh_force_rms: r.mesh_force_rms,
            mesh_force_max: r.mesh_force_max,
            mesh_force_mean: r.mesh_force_mean,
            mesh_force_std_dev: r.mesh_force_std_dev,
            deflection_std_dev: [r.std_dev.q1, r.std_dev.q2],
            dte_std_dev: r.dte_std_dev,
            input_torque_nm: r.input_torque_nm,
            orders: r.orders.clone(),
        }
    }
}

/// Progress callback: called with the number of simulations just finished.
pub type Progress<'a> = &'a (dyn Fn(u64) + Sync);

/// Check a list of sweep values.
fn check_values(field: &str, v: &[f64]) -> Result<()> {
    if v.is_empty() {
        return Err(Error::invalid(
            field,
            "an empty range",
            "at least one value",
        ));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(Error::invalid(field, x, "finite values"));
    }
    Ok(())
}

/// A point of a map ([`sweep_map`]): its response summary, or the finding
/// that the response grows without bound there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapPoint {
    /// A bounded response.
    Bounded(SweepPoint),
    /// The response grows without bound: no steady state to measure.
    Unbounded(UnboundedPoint),
}

/// A point of a map whose response grows without bound (a divergence that
/// a finer step confirmed, [`Unbounded`]). On a continuation line it is the
/// line's last point: there is no state to start the next speed from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnboundedPoint {
    /// How the point was started.
    pub direction: Direction,
    /// The divergence, with both steps and the start state.
    #[serde(flatten)]
    pub finding: Unbounded,
}

impl MapPoint {
    /// Stage-1 dimensionless mesh frequency of the point.
    pub fn omega1(&self) -> f64 {
        match self {
            MapPoint::Bounded(p) => p.omega1,
            MapPoint::Unbounded(u) => u.finding.omega1,
        }
    }

    /// Stage-2 phasing (cycles) of the point.
    pub fn phi2(&self) -> f64 {
        match self {
            MapPoint::Bounded(p) => p.phi2,
            MapPoint::Unbounded(u) => u.finding.phi2,
        }
    }
}

/// What a sweep does at a point whose response grows without bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OnUnbounded {
    /// The sweep fails with the divergence ([`sweep`]).
    Fail,
    /// The point is marked and its line ends there; the other lines run on
    /// ([`sweep_map`]).
    Mark,
}

/// A line of a sweep as run: its points, and the error that ended it
/// early with the direction it was run in (its other lines, in the
/// direction after it, were not run). An independent point is a line of
/// one point.
struct LineOut {
    points: Vec<SweepPoint>,
    end: Option<(Direction, Error)>,
}

impl LineOut {
    fn new() -> Self {
        LineOut {
            points: Vec::new(),
            end: None,
        }
    }
}

/// Whether `e` ends only its own line under `on` (a confirmed unbounded
/// response that a map marks), rather than the sweep.
fn ends_only_its_line(on: OnUnbounded, e: &Error) -> bool {
    on == OnUnbounded::Mark && Unbounded::from_error(e).is_some()
}

/// One continuation line (or the independent points of one `phi2`), with
/// the final state of its last point, ended by the first point that fails.
#[allow(clippy::too_many_arguments)]
fn line(
    train: &GearTrain,
    omegas: &[f64],
    phi2: f64,
    direction: Direction,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
    out: &mut LineOut,
) -> [f64; 6] {
    let order: Vec<f64> = match direction {
        Direction::Down => omegas.iter().rev().copied().collect(),
        _ => omegas.to_vec(),
    };
    let mut state = *y0;
    for &w in &order {
        let start = if direction == Direction::Independent {
            y0
        } else {
            &state
        };
        match simulate(train, w, phi2, settings, start, None) {
            Ok(r) => {
                state = r.final_state;
                out.points.push(SweepPoint::new(&r, direction));
                progress(1);
            }
            Err(e) => {
                out.end = Some((direction, e));
                break;
            }
        }
    }
    state
}

/// Sweep `Omega1` over `omegas` (in the given order, ascending expected for
/// continuation) for every `phi2` in `phis`. Output order: by `phi2`, then by
/// direction (up before down), then in sweep order of that direction.
///
/// [`Sweep::Both`] is one continuation chain per `phi2`: the run-up starts
/// from `y0` at the lowest speed, the run-down from the run-up's last state
/// at the highest speed, as a vehicle runs the band up and back down.
///
/// The points of one speed run in SIMD lanes (independent points, or the
/// continuation lines of several phasings walking the speeds together),
/// with results bit-identical to [`sweep_scalar`].
///
/// The error is that of the first failing point in output order, a
/// response that grows without bound included ([`sweep_map`] marks those
/// instead).
pub fn sweep(
    train: &GearTrain,
    omegas: &[f64],
    phis: &[f64],
    mode: Sweep,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
) -> Result<Vec<SweepPoint>> {
    let lines = sweep_with(
        train,
        omegas,
        phis,
        mode,
        settings,
        y0,
        progress,
        true,
        OnUnbounded::Fail,
    )?;
    points_of(lines)
}

/// [`sweep`] with one scalar simulation per point: the reference the lane
/// path must match bit for bit (same arguments, same output).
pub fn sweep_scalar(
    train: &GearTrain,
    omegas: &[f64],
    phis: &[f64],
    mode: Sweep,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
) -> Result<Vec<SweepPoint>> {
    let lines = sweep_with(
        train,
        omegas,
        phis,
        mode,
        settings,
        y0,
        progress,
        false,
        OnUnbounded::Fail,
    )?;
    points_of(lines)
}

/// [`sweep`] as a map: a point whose response grows without bound (a
/// divergence that a finer step confirmed) is marked
/// ([`MapPoint::Unbounded`]) instead of failing the sweep. An independent
/// point stands alone; on a continuation line it is the line's last point
/// (there is no state to go on from: with [`Sweep::Both`] the run-down of
/// that phasing is not run either), and the other lines run on. Every
/// other error (a step too coarse, a divergence that a finer step does not
/// confirm) fails the sweep as in [`sweep`]. Same order and lanes as
/// [`sweep`], the points grouped by line: one vector per phasing of a
/// continuation sweep (its directions in order), one per point of an
/// independent one.
pub fn sweep_map(
    train: &GearTrain,
    omegas: &[f64],
    phis: &[f64],
    mode: Sweep,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
) -> Result<Vec<Vec<MapPoint>>> {
    let lines = sweep_with(
        train,
        omegas,
        phis,
        mode,
        settings,
        y0,
        progress,
        true,
        OnUnbounded::Mark,
    )?;
    map_points_of(lines)
}

/// [`sweep_map`] with one scalar simulation per point (the reference of
/// the lane path, bit for bit).
pub fn sweep_map_scalar(
    train: &GearTrain,
    omegas: &[f64],
    phis: &[f64],
    mode: Sweep,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
) -> Result<Vec<Vec<MapPoint>>> {
    let lines = sweep_with(
        train,
        omegas,
        phis,
        mode,
        settings,
        y0,
        progress,
        false,
        OnUnbounded::Mark,
    )?;
    map_points_of(lines)
}

/// The points of the lines in order; the first error in that order fails.
fn points_of(lines: Vec<LineOut>) -> Result<Vec<SweepPoint>> {
    let mut out = Vec::new();
    for l in lines {
        if let Some((_, e)) = l.end {
            return Err(e);
        }
        out.extend(l.points);
    }
    Ok(out)
}

/// The points of each line in order, a line's confirmed unbounded end
/// marked after its points; the first other error in that order fails.
fn map_points_of(lines: Vec<LineOut>) -> Result<Vec<Vec<MapPoint>>> {
    let mut out = Vec::with_capacity(lines.len());
    for l in lines {
        let mut v: Vec<MapPoint> = l.points.into_iter().map(MapPoint::Bounded).collect();
        if let Some((direction, e)) = l.end {
            match Unbounded::from_error(&e) {
                Some(finding) => v.push(MapPoint::Unbounded(UnboundedPoint { direction, finding })),
                None => return Err(e),
            }
        }
        out.push(v);
    }
    Ok(out)
}

/// The lines of a sweep in output order (one per independent point, one
/// per phasing of a continuation sweep). Under [`OnUnbounded::Fail`] the
/// lines after the first failing one in output order may be cut short
/// (their results come after its error); under [`OnUnbounded::Mark`] so
/// may those after the first failure that is not a confirmed unbounded
/// response.
#[allow(clippy::too_many_arguments)]
fn sweep_with(
    train: &GearTrain,
    omegas: &[f64],
    phis: &[f64],
    mode: Sweep,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
    use_lanes: bool,
    on: OnUnbounded,
) -> Result<Vec<LineOut>> {
    check_values("omega1", omegas)?;
    check_values("phi2", phis)?;
    if use_lanes {
        return if mode == Sweep::Independent {
            independent_lanes(train, omegas, phis, settings, y0, progress)
        } else {
            continuation_lanes(train, omegas, phis, mode, settings, y0, progress, on)
        };
    }
    if mode == Sweep::Independent {
        // Every point is independent: parallelise over points, not lines.
        let points: Vec<(f64, f64)> = phis
            .iter()
            .flat_map(|&p| omegas.iter().map(move |&w| (p, w)))
            .collect();
        return Ok(points
            .par_iter()
            .map(|&(p, w)| {
                let mut out = LineOut::new();
                match simulate(train, w, p, settings, y0, None) {
                    Ok(r) => {
                        out.points.push(SweepPoint::new(&r, Direction::Independent));
                        progress(1);
                    }
                    Err(e) => out.end = Some((Direction::Independent, e)),
                }
                out
            })
            .collect());
    }
    // Once a phasing has failed (beyond what `on` marks), the phasings
    // after it in output order may stop, as in the lanes.
    let first_failed = std::sync::atomic::AtomicUsize::new(usize::MAX);
    Ok(phis
        .par_iter()
        .enumerate()
        .map(|(i, &p)| {
            let mut out = LineOut::new();
            if i > first_failed.load(std::sync::atomic::Ordering::Relaxed) {
                return out;
            }
            let mut start = *y0;
            for &d in mode.directions() {
                start = line(train, omegas, p, d, settings, &start, progress, &mut out);
                if let Some((_, e)) = &out.end {
                    if !ends_only_its_line(on, e) {
                        first_failed.fetch_min(i, std::sync::atomic::Ordering::Relaxed);
                    }
                    break;
                }
            }
            out
        })
        .collect())
}

/// The independent points of [`sweep`] in lanes: for each speed the phasings
/// in groups of [`lanes::group_sizes`], rayon over the groups, output by
/// `phi2`, then `omega1`, one line per point.
fn independent_lanes(
    train: &GearTrain,
    omegas: &[f64],
    phis: &[f64],
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
) -> Result<Vec<LineOut>> {
    let isa = Isa::detect();
    let threads = lanes::free_threads();
    let sizes = lanes::group_sizes(phis.len(), isa, threads.div_ceil(omegas.len()));
    // (speed index, first phasing index, phasing count)
    let groups: Vec<(usize, usize, usize)> = (0..omegas.len())
        .flat_map(|i| {
            sizes.iter().scan(0, move |start, &n| {
                let g = (i, *start, n);
                *start += n;
                Some(g)
            })
        })
        .collect();
    let results: Vec<Vec<Result<Response>>> =
        try_map_in_order(groups.par_iter(), |&(i, start, n)| {
            let r = lanes::simulate_group(
                train,
                omegas[i],
                &phis[start..start + n],
                settings,
                &vec![*y0; n],
                isa,
            );
            progress(n as u64);
            r
        })?;
    let mut slots: Vec<Option<Result<Response>>> =
        (0..omegas.len() * phis.len()).map(|_| None).collect();
    for (&(i, start, _), rs) in groups.iter().zip(results) {
        for (k, r) in rs.into_iter().enumerate() {
            slots[(start + k) * omegas.len() + i] = Some(r);
        }
    }
    Ok(slots
        .into_iter()
        .map(|s| {
            let mut out = LineOut::new();
            match s.expect("every point belongs to one group") {
                Ok(r) => out.points.push(SweepPoint::new(&r, Direction::Independent)),
                Err(e) => out.end = Some((Direction::Independent, e)),
            }
            out
        })
        .collect())
}

/// The continuation lines of [`sweep`] in lanes: the phasings in groups of
/// [`lanes::group_sizes`] walk the speed sequence together (rayon over the
/// groups), each lane starting every speed from its own previous final
/// state. A phasing whose point fails leaves its group (its line ends there,
/// as the scalar line does); once a phasing has failed beyond what `on`
/// marks, the lines after it in output order stop, those before it run on.
#[allow(clippy::too_many_arguments)]
fn continuation_lanes(
    train: &GearTrain,
    omegas: &[f64],
    phis: &[f64],
    mode: Sweep,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
    on: OnUnbounded,
) -> Result<Vec<LineOut>> {
    let isa = Isa::detect();
    let sizes = lanes::group_sizes(phis.len(), isa, lanes::free_threads());
    let starts = lanes::group_starts(&sizes);
    let first_failed = std::sync::atomic::AtomicUsize::new(usize::MAX);
    let per_group: Vec<Vec<LineOut>> =
        try_map_in_order(starts.par_iter().zip(&sizes), |(&first, &n)| {
            let group = &phis[first..first + n];
            let mut lines: Vec<LineOut> = (0..n).map(|_| LineOut::new()).collect();
            let mut state = vec![*y0; n];
            for &d in mode.directions() {
                let order: Vec<f64> = match d {
                    Direction::Down => omegas.iter().rev().copied().collect(),
                    _ => omegas.to_vec(),
                };
                for &w in &order {
                    let stop = first_failed.load(std::sync::atomic::Ordering::Relaxed);
                    let active: Vec<usize> = (0..n)
                        .filter(|&k| lines[k].end.is_none() && first + k < stop)
                        .collect();
                    if active.is_empty() {
                        break;
                    }
                    let ps: Vec<f64> = active.iter().map(|&k| group[k]).collect();
                    let ys: Vec<[f64; 6]> = active.iter().map(|&k| state[k]).collect();
                    let rs = lanes::simulate_group(train, w, &ps, settings, &ys, isa)?;
                    for (&k, r) in active.iter().zip(rs) {
                        match r {
                            Ok(r) => {
                                state[k] = r.final_state;
                                lines[k].points.push(SweepPoint::new(&r, d));
                            }
                            Err(e) => {
                                if !ends_only_its_line(on, &e) {
                                    first_failed
                                        .fetch_min(first + k, std::sync::atomic::Ordering::Relaxed);
                                }
                                lines[k].end = Some((d, e));
                            }
                        }
                    }
                    progress(active.len() as u64);
                }
            }
            Ok(lines)
        })?;
    Ok(per_group.into_iter().flatten().collect())
}

/// The continuation sweeps of one phasing `phi2` on the speeds `coarse`
/// and on `fine`, the same band with every interval halved
/// (`fine[2 i] == coarse[i]`): `(sweep(coarse), sweep(fine))` with the
/// arguments of [`sweep`], bit for bit, in one thread. The points of the
/// two lines at a shared speed run side by side in a lane group (the same
/// speed and phasing, each from its own previous state), the fine line's
/// midpoints alone; a line that fails stops there, the other runs on.
/// With speeds that do not interleave so, or independent points, it is
/// the two sweeps one after the other.
#[allow(clippy::too_many_arguments)]
pub fn sweep_pair(
    train: &GearTrain,
    coarse: &[f64],
    fine: &[f64],
    phi2: f64,
    mode: Sweep,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
) -> (Result<Vec<SweepPoint>>, Result<Vec<SweepPoint>>) {
    let interleaved = !coarse.is_empty()
        && fine.len() == 2 * coarse.len() - 1
        && coarse
            .iter()
            .enumerate()
            .all(|(i, w)| w.to_bits() == fine[2 * i].to_bits());
    let checked = check_values("omega1", fine)
        .and_then(|_| check_values("omega1", coarse))
        .and_then(|_| check_values("phi2", &[phi2]));
    if !interleaved || mode == Sweep::Independent || checked.is_err() {
        let one = |w: &[f64]| sweep(train, w, &[phi2], mode, settings, y0, progress);
        return (one(coarse), one(fine));
    }
    let isa = Isa::detect();
    // Per line: its points so far (or its error) and its last state.
    let mut lines: [(Result<Vec<SweepPoint>>, [f64; 6]); 2] =
        [(Ok(Vec::new()), *y0), (Ok(Vec::new()), *y0)];
    for &d in mode.directions() {
        let order = |v: &[f64]| -> Vec<f64> {
            match d {
                Direction::Down => v.iter().rev().copied().collect(),
                _ => v.to_vec(),
            }
        };
        let (c, f) = (order(coarse), order(fine));
        for (j, &w) in f.iter().enumerate() {
            // The lines still running at this speed: the fine one at every
            // speed, the coarse one at the shared ones.
            let active: Vec<usize> = [0, 1]
                .into_iter()
                .filter(|&k| lines[k].0.is_ok() && (k == 1 || j % 2 == 0))
                .collect();
            if active.is_empty() {
                break;
            }
            debug_assert!(active.iter().all(|&k| k == 1 || c[j / 2] == w));
            let ys: Vec<[f64; 6]> = active.iter().map(|&k| lines[k].1).collect();
            // Only misuse fails the call itself: one or two phasings with a
            // state each, on the instruction set this CPU reports.
            let rs = lanes::simulate_group(train, w, &vec![phi2; active.len()], settings, &ys, isa)
                .expect("a valid lane call");
            for (&k, r) in active.iter().zip(rs) {
                match r {
                    Ok(r) => {
                        lines[k].1 = r.final_state;
                        if let Ok(v) = &mut lines[k].0 {
                            v.push(SweepPoint::new(&r, d));
                        }
                    }
                    Err(e) => lines[k].0 = Err(e),
                }
            }
            progress(active.len() as u64);
        }
    }
    let [(c, _), (f, _)] = lines;
    (c, f)
}

/// Best and worst phasing at one speed, per measure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeclineMeasure {
    /// Largest value over the phasing grid.
    pub max: f64,
    /// `phi2` of the largest value (the worst phasing).
    pub worst_phi2: f64,
    /// Smallest value over the phasing grid.
    pub min: f64,
    /// `phi2` of the smallest value (the best phasing).
    pub best_phi2: f64,
    /// Value at `phi2 = 0`, the as-drawn mounting.
    pub at_zero: f64,
    /// Percentage decline `(max - min) / max * 100` (paper Figs. 11, 16).
    pub decline_pct: f64,
    /// Gain of the best phasing against `phi2 = 0`: `(J(0) - min) / J(0) * 100`.
    pub gain_vs_zero_pct: f64,
}

impl DeclineMeasure {
    /// The measure of `values[k]` taken at `phis[k]` (`phis[0] = 0`, the
    /// as-drawn mounting). Both slices non-empty and of equal length.
    pub fn new(phis: &[f64], values: &[f64]) -> Self {
        let (mut imax, mut imin) = (0, 0);
        for (i, v) in values.iter().enumerate() {
            if *v > values[imax] {
                imax = i;
            }
            if *v < values[imin] {
                imin = i;
            }
        }
        let (max, min, at_zero) = (values[imax], values[imin], values[0]);
        let pct = |a: f64, b: f64| if a > 0.0 { (a - b) / a * 100.0 } else { 0.0 };
        DeclineMeasure {
            max,
            worst_phi2: phis[imax],
            min,
            best_phi2: phis[imin],
            at_zero,
            decline_pct: pct(max, min),
            gain_vs_zero_pct: pct(at_zero, min),
        }
    }
}

/// Phasing benefit at one speed, for each of the six RMS values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decline {
    /// Stage-1 dimensionless mesh frequency.
    pub omega1: f64,
    /// Per state, in the order `q1, q2, q3, dq1, dq2, dq3`.
    pub q1: DeclineMeasure,
    /// See `q1`.
    pub q2: DeclineMeasure,
    /// See `q1`.
    pub q3: DeclineMeasure,
    /// See `q1`.
    pub dq1: DeclineMeasure,
    /// See `q1`.
    pub dq2: DeclineMeasure,
    /// See `q1`.
    pub dq3: DeclineMeasure,
}

/// `n` phasing values evenly over `[0, Phi_2)`: `k Phi_2 / n`.
pub fn phasing_grid(train: &GearTrain, n: usize) -> Vec<f64> {
    let range = train.phasing().phasing_range;
    (0..n).map(|k| k as f64 * range / n as f64).collect()
}

/// For each `Omega1`, the worst and best `phi2` over [`phasing_grid`]`(n)`
/// (independent runs from `y0`) and the declines.
pub fn decline(
    train: &GearTrain,
    omegas: &[f64],
    n_phi: usize,
    settings: &SimSettings,
    y0: &[f64; 6],
    progress: Progress,
) -> Result<Vec<Decline>> {
    if n_phi < 2 {
        return Err(Error::invalid("phi2-points", n_phi, "an integer >= 2"));
    }
    let phis = phasing_grid(train, n_phi);
    let points = sweep(
        train,
        omegas,
        &phis,
        Sweep::Independent,
        settings,
        y0,
        progress,
    )?;
    // Points are ordered by phi2, then omega1.
    Ok(omegas
        .iter()
        .enumerate()
        .map(|(i, &w)| {
            let col: Vec<[f64; 6]> = (0..n_phi)
                .map(|k| points[k * omegas.len() + i].rms.to_array())
                .collect();
            let m = |d: usize| {
                DeclineMeasure::new(&phis, &col.iter().map(|r| r[d]).collect::<Vec<_>>())
            };
            Decline {
                omega1: w,
                q1: m(0),
                q2: m(1),
                q3: m(2),
                dq1: m(3),
                dq2: m(4),
                dq3: m(5),
            }
        })
        .collect())
}

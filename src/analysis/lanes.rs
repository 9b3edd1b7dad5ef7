//! Lane integrator: `L` independent simulations of one speed advanced by one
//! RK4 kernel in SIMD lanes (issue 10).
//!
//! The scalar fast path ([`super::response`]) is bound by the latency of the
//! RK4 dependency chain, not by the instruction count, so simulations that
//! share a speed (same step `h`, same table length and step counts: the
//! phasings of one `Omega1`) can run side by side in vector lanes almost for
//! free. The state is structure-of-arrays, `y[i][l]` state `i` of lane `l`;
//! the excitation tables of the lanes are interleaved row by row
//! (`table[j][c][l]`), so one row of all lanes is one run of vector loads.
//!
//! **Exact.** Each lane performs exactly the floating-point operations of
//! the scalar path in the same order (the loops over lanes hold the scalar
//! expressions; Rust never reassociates, and the fused multiply-adds are
//! the model's own `mul_add`s, see [`crate::model::derivative`]), the
//! backlash is the same compare-select per lane, and the transient report,
//! window statistics, Poincare points, period labels and divergence errors
//! are produced by the same functions as [`super::response::simulate`]. Lane
//! `l`'s result is therefore bit-identical to `simulate` at `phis[l]`, for
//! every lane width and instruction set (asserted by `tests/lanes.rs`).
//!
//! **Dispatch.** The generic kernel is compiled for AVX2 and for the
//! baseline (SSE2); the 4- and 8-lane kernels for AVX2 are written with
//! intrinsics in `lanes/avx2.rs` (the generic code compiled for AVX2 spilled
//! stage values on the RK4 dependency chain; AVX2 machines run 1- and 2-lane
//! groups in the generic kernel), the 8-lane kernel for AVX-512F in
//! `lanes/avx512.rs` (compiled from the generic code, LLVM turned its
//! loops into masked gathers and scatters, four times slower than AVX2), and
//! AVX-512F machines run narrower groups in the generic AVX2 kernel.
//! [`Isa::detect`] picks the widest instruction set the CPU has at run time;
//! other architectures get the baseline only. The AVX2 and AVX-512 kernels
//! are compiled with FMA (required by `Isa::is_supported`), the baseline one
//! twice, with FMA for CPUs that have it and without (each `mul_add` then
//! the runtime's correctly rounded software `fma`: the same bits, slowly). Only
//! the model's `mul_add`s are fused: LLVM contracts no `a * b + c` itself.
//!
//! **Every setting.** Each lane follows the scalar run's schedule on its
//! own (fixed or automatic transient, full or periodic window), so lanes
//! finish at different times: the group runs until its last lane ends, the
//! finished ones riding along, their results taken when they finished
//! (masked, not refilled: the lanes of a group share the table position).

// Index loops over states and lanes keep each lane's expressions literally
// those of the scalar path.
#![allow(clippy::needless_range_loop)]

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;

use super::response::orders::ROW_QUANTITIES;
use super::response::{
    Observables, Plan, Response, Schedule, Tabulated, TransientReport, TransientState, WindowEnd,
    WindowSums, check_finite, locate, order_rows, response_of, simulate,
};

use crate::error::{Error, Result};
use crate::model::pieces::{LawKind, PieceRow};
use crate::model::row::TableRow;
use crate::model::{Coefficients, Excitation, GearTrain};
use crate::settings::SimSettings;

/// Instruction set of the lane kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// The target's baseline (SSE2 on x86-64): two f64 per vector register.
    Baseline,
    /// AVX2 (x86-64): four f64 per register.
    Avx2,
    /// AVX-512F (x86-64): eight f64 per register.
    Avx512,
}

impl Isa {
    /// The widest instruction set this CPU supports.
    pub fn detect() -> Isa {
        [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .find(|i| i.is_supported())
            .unwrap_or(Isa::Baseline)
    }

    /// Whether this CPU can run the kernel compiled for `self`.
    pub fn is_supported(self) -> bool {
        match self {
            Isa::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx2")
                    && is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The instruction set's usual name: "AVX-512F", "AVX2" or "baseline".
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2 => "AVX2",
            Isa::Avx512 => "AVX-512F",
        }
    }

    /// Every instruction set this CPU supports, narrowest first.
    pub fn supported() -> Vec<Isa> {
        [Isa::Baseline, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|i| i.is_supported())
            .collect()
    }

    /// Lane count of the full groups [`group_sizes`] forms for this
    /// instruction set (simulations per kernel call): 8 for AVX-512F (one
    /// register per state); 4 for AVX2, whose 8-lane kernel (two registers
    /// per state) took as long per simulation-step as the 4-lane one on a
    /// Zen 3 core, so smaller groups cost nothing there and leave fewer
    /// finished lanes riding along; 4 for the baseline, whose 16 two-lane
    /// registers spill at 8 lanes (BENCHMARKS.md).
    pub fn lanes(self) -> usize {
        match self {
            Isa::Baseline | Isa::Avx2 => 4,
            Isa::Avx512 => 8,
        }
    }
}

/// Split `n` simulations of one speed into groups for [`simulate_group`]:
/// full groups of `isa.lanes()` and the remainder as one group (which then
/// runs in the narrowest kernel that holds it); when that gives fewer than
/// `min_groups` (at most `n`) groups, so that not every thread has work,
/// `min_groups` groups of sizes as equal as possible (larger first).
pub fn group_sizes(n: usize, isa: Isa, min_groups: usize) -> Vec<usize> {
    let w = isa.lanes();
    let g = min_groups.min(n);
    if n.div_ceil(w) >= g {
        let mut out = vec![w; n / w];
        if !n.is_multiple_of(w) {
            out.push(n % w);
        }
        return out;
    }
    (0..g).map(|k| n / g + usize::from(k < n % g)).collect()
}

/// Jobs of an outer parallel loop in flight ([`OuterJob`]).
static OUTER_JOBS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// One job of an outer parallel loop whose jobs each run their own sweeps
/// on the same thread pool (the candidates of `recommend`). While several
/// are in flight, the pool is busy with them, so a sweep inside one splits
/// its simulations into fewer, fuller lane groups ([`free_threads`]): two
/// phasings share a 2-lane kernel instead of taking two threads on the
/// scalar path. Only the grouping changes, never a result (lanes are
/// bit-identical to the scalar path). The mark ends when this is dropped.
pub struct OuterJob(());

impl OuterJob {
    /// Mark one job as in flight.
    pub fn start() -> OuterJob {
        OUTER_JOBS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        OuterJob(())
    }
}

impl Drop for OuterJob {
    fn drop(&mut self) {
        OUTER_JOBS.fetch_sub(1, std::sync::atomic::Ordering::Relaxed);
    }
}

/// Threads of the pool one sweep may spread its lane groups over: all of
/// them, or their share among the [`OuterJob`]s in flight (at least 1).
pub fn free_threads() -> usize {
    let n = rayon::current_num_threads();
    match OUTER_JOBS.load(std::sync::atomic::Ordering::Relaxed) {
        0 | 1 => n,
        jobs => (n / jobs).max(1),
    }
}

/// `rayon::join(a, b)` with each side marked as an [`OuterJob`] while it
/// runs: for a job beside a long sequential one (the band's periodic-orbit
/// branch beside `check`), so that while both run the sweeps of the other
/// form lane groups for the one free thread instead of scalar runs that
/// queue behind the sequential job. Only the grouping changes, never a
/// result.
pub fn join_jobs<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    rayon::join(
        || {
            let _job = OuterJob::start();
            a()
        },
        || {
            let _job = OuterJob::start();
            b()
        },
    )
}

/// Index of the first simulation of each group of `sizes`.
pub fn group_starts(sizes: &[usize]) -> Vec<usize> {
    sizes
        .iter()
        .scan(0, |next, &n| {
            let k = *next;
            *next += n;
            Some(k)
        })
        .collect()
}

/// Simulate up to 8 phasings (cycles) of one speed Omega1: one phasing by
/// the scalar [`simulate`] (a lane kernel with one real lane is slower),
/// two in 2 lanes, more with [`simulate_lanes`] at 4 lanes (up to 4
/// phasings) or 8. See
/// [`simulate_lanes`] for the arguments and the result.
pub fn simulate_group(
    train: &GearTrain,
    omega1: f64,
    phis: &[f64],
    settings: &SimSettings,
    y0s: &[[f64; 6]],
    isa: Isa,
) -> Result<Vec<Result<Response>>> {
    if phis.len() == 1 && y0s.len() == 1 {
        Ok(vec![simulate(
            train, omega1, phis[0], settings, &y0s[0], None,
        )])
    } else if phis.len() == 2 {
        simulate_lanes::<2>(train, omega1, phis, settings, y0s, isa)
    } else if phis.len() <= 4 {
        simulate_lanes::<4>(train, omega1, phis, settings, y0s, isa)
    } else {
        simulate_lanes::<8>(train, omega1, phis, settings, y0s, isa)
    }
}

/// [`simulate_group`] for lanes with their own trains that differ at most
/// in the transmission-error amplitudes `e1`, `e2` (which enter only the
/// excitation table): `trains[k]` at `phis[k]`, bit-identical to
/// `simulate(trains[k], omega1, phis[k], settings, &y0s[k], None)`. Used by
/// bifurcation diagrams over `e`.
///
/// # Errors
/// As [`simulate_lanes`], and trains that differ in anything but `e1`, `e2`,
/// or a count other than one per phasing.
pub fn simulate_group_of(
    trains: &[&GearTrain],
    omega1: f64,
    phis: &[f64],
    settings: &SimSettings,
    y0s: &[[f64; 6]],
    isa: Isa,
) -> Result<Vec<Result<Response>>> {
    if phis.is_empty() || trains.len() != phis.len() {
        return Err(Error::invalid(
            "trains",
            format!("{} trains", trains.len()),
            format!("one per phasing ({})", phis.len()),
        ));
    }
    let first = trains[0];
    let same = |t: &GearTrain| {
        let mut u = t.clone();
        u.params.e1 = first.params.e1;
        u.params.e2 = first.params.e2;
        u == *first
    };
    if let Some(k) = trains.iter().position(|t| !same(t)) {
        return Err(Error::invalid(
            "trains",
            format!("train {k} differs from train 0 beyond e1, e2"),
            "trains that differ at most in the transmission-error amplitudes",
        ));
    }
    if phis.len() == 1 {
        return simulate_group(first, omega1, phis, settings, y0s, isa);
    }
    check_call(if phis.len() <= 4 { 4 } else { 8 }, phis, y0s, isa)?;
    let at: Vec<std::borrow::Cow<GearTrain>> = trains
        .iter()
        .map(|t| t.at_omega1(omega1))
        .collect::<Result<_>>()?;
    let trains: Vec<&GearTrain> = at.iter().map(|t| &**t).collect();
    let trains = &trains[..];
    Ok(if phis.len() <= 4 {
        run_lanes_of::<4>(trains, omega1, phis, settings, y0s, isa)
    } else {
        run_lanes_of::<8>(trains, omega1, phis, settings, y0s, isa)
    })
}

/// Simulate `train` at `omega1` (dimensionless stage-1 mesh frequency
/// Omega1) for each stage-2 phasing `phis[k]` (cycles, in `[0, 1)`) from
/// state `y0s[k]` (`[q1, q2, q3, q1', q2', q3']`, units `b_n` and `b_n` per
/// unit tau), in `L` lanes of one kernel with instruction set `isa`. Element `k` of the result is bit-identical to
/// `simulate(train, omega1, phis[k], settings, &y0s[k], None)`, including
/// its error (an invalid `phi2`, an invalid `omega1`, or the divergence
/// with its step and tau). Fewer than `L` phasings leave lanes empty: they
/// are padded with a copy and discarded.
///
/// # Errors
/// Only misuse is an error of the call itself: `phis` empty or longer than
/// `L`, `y0s` of another length, `L` not 2, 4 or 8, or `isa` not supported by
/// this CPU ([`Isa::is_supported`]).
pub fn simulate_lanes<const L: usize>(
    train: &GearTrain,
    omega1: f64,
    phis: &[f64],
    settings: &SimSettings,
    y0s: &[[f64; 6]],
    isa: Isa,
) -> Result<Vec<Result<Response>>> {
    check_call(L, phis, y0s, isa)?;
    let train = &*train.at_omega1(omega1)?;
    Ok(run_lanes_of::<L>(
        &vec![train; phis.len()],
        omega1,
        phis,
        settings,
        y0s,
        isa,
    ))
}

/// [`run_lanes`] with the rows of the trains' mesh-force law (every train
/// of one call has the same law).
fn run_lanes_of<const L: usize>(
    trains: &[&GearTrain],
    omega1: f64,
    phis: &[f64],
    settings: &SimSettings,
    y0s: &[[f64; 6]],
    isa: Isa,
) -> Vec<Result<Response>> {
    match trains[0].law_kind() {
        LawKind::Smooth => run_lanes::<Excitation, L>(trains, omega1, phis, settings, y0s, isa),
        LawKind::Pieces21 => {
            run_lanes::<PieceRow<2, 1>, L>(trains, omega1, phis, settings, y0s, isa)
        }
        LawKind::Pieces42 => {
            run_lanes::<PieceRow<4, 2>, L>(trains, omega1, phis, settings, y0s, isa)
        }
    }
}

/// The misuse checks of [`simulate_lanes`] at `l` lanes.
fn check_call(l: usize, phis: &[f64], y0s: &[[f64; 6]], isa: Isa) -> Result<()> {
    if l != 2 && l != 4 && l != 8 {
        return Err(Error::invalid("lanes", l, "2, 4 or 8"));
    }
    if phis.is_empty() || phis.len() > l {
        return Err(Error::invalid(
            "phis",
            format!("{} phasings", phis.len()),
            format!("1 to {l} phasings"),
        ));
    }
    if y0s.len() != phis.len() {
        return Err(Error::invalid(
            "y0s",
            format!("{} states", y0s.len()),
            format!("one per phasing ({})", phis.len()),
        ));
    }
    if !isa.is_supported() {
        return Err(Error::invalid(
            "isa",
            format!("{isa:?}"),
            format!("one this CPU supports: {:?}", Isa::supported()),
        ));
    }
    Ok(())
}

/// Lane `l` of a structure-of-arrays value.
fn lane<const N: usize, const L: usize>(v: &[[f64; L]; N], l: usize) -> [f64; N] {
    std::array::from_fn(|i| v[i][l])
}

/// [`super::response::Moments`] of `L` lanes.
#[derive(Clone, Copy)]
struct LaneMoments<const N: usize, const L: usize> {
    shift: [[f64; L]; N],
    sum: [[f64; L]; N],
    sum_sq: [[f64; L]; N],
    lo: [[f64; L]; N],
    hi: [[f64; L]; N],
}

impl<const N: usize, const L: usize> LaneMoments<N, L> {
    fn new() -> Self {
        LaneMoments {
            shift: [[0.0; L]; N],
            sum: [[0.0; L]; N],
            sum_sq: [[0.0; L]; N],
            lo: [[f64::INFINITY; L]; N],
            hi: [[f64::NEG_INFINITY; L]; N],
        }
    }

    /// The scalar `Moments::push`, lane by lane.
    #[inline(always)]
    fn push(&mut self, y: &[[f64; L]; N]) {
        for i in 0..N {
            for l in 0..L {
                let x = y[i][l];
                let d = x - self.shift[i][l];
                self.sum[i][l] += d;
                self.sum_sq[i][l] = d.mul_add(d, self.sum_sq[i][l]);
                self.lo[i][l] = if x < self.lo[i][l] { x } else { self.lo[i][l] };
                self.hi[i][l] = if x > self.hi[i][l] { x } else { self.hi[i][l] };
            }
        }
    }

    /// The scalar `Moments::push` of quantity `i`, lane by lane, for the `n`
    /// values `x(t)` in step order (the moments kept in locals over the
    /// block; the scalar operations per lane in its order).
    #[inline(always)]
    fn push_block(&mut self, i: usize, n: usize, x: impl Fn(usize) -> [f64; L]) {
        let shift = self.shift[i];
        let (mut sum, mut sum_sq) = (self.sum[i], self.sum_sq[i]);
        let (mut lo, mut hi) = (self.lo[i], self.hi[i]);
        for t in 0..n {
            let x = x(t);
            for l in 0..L {
                let d = x[l] - shift[l];
                sum[l] += d;
                sum_sq[l] = d.mul_add(d, sum_sq[l]);
                lo[l] = if x[l] < lo[l] { x[l] } else { lo[l] };
                hi[l] = if x[l] > hi[l] { x[l] } else { hi[l] };
            }
        }
        self.sum[i] = sum;
        self.sum_sq[i] = sum_sq;
        self.lo[i] = lo;
        self.hi[i] = hi;
    }

    fn set_lane(&mut self, l: usize, m: &super::response::Moments<N>) {
        for i in 0..N {
            self.shift[i][l] = m.shift[i];
            self.sum[i][l] = m.sum[i];
            self.sum_sq[i][l] = m.sum_sq[i];
            self.lo[i][l] = m.lo[i];
            self.hi[i][l] = m.hi[i];
        }
    }

    fn get_lane(&self, l: usize) -> super::response::Moments<N> {
        super::response::Moments {
            shift: lane(&self.shift, l),
            sum: lane(&self.sum, l),
            sum_sq: lane(&self.sum_sq, l),
            lo: lane(&self.lo, l),
            hi: lane(&self.hi, l),
        }
    }
}

/// [`WindowSums`] of `L` lanes with the observables' constants.
struct LaneSums<const L: usize> {
    obs: Observables,
    states: LaneMoments<6, L>,
    sep: [[u64; L]; 2],
    back: [[u64; L]; 2],
    forces: LaneMoments<2, L>,
    dte: LaneMoments<2, L>,
    /// [`WindowSums::rows`] of the lanes, per row `[dte1, dte2, force1,
    /// force2]` of each lane.
    rows: Option<Vec<[[f64; L]; ROW_QUANTITIES]>>,
}

impl<const L: usize> LaneSums<L> {
    /// Load lane `l` with the scalar sums `s`.
    fn set_lane(&mut self, l: usize, s: &WindowSums) {
        self.states.set_lane(l, &s.states);
        self.forces.set_lane(l, &s.forces);
        self.dte.set_lane(l, &s.dte);
        if let (Some(rows), Some(src)) = (self.rows.as_mut(), s.rows.as_ref()) {
            for (row, x) in rows.iter_mut().zip(src) {
                for q in 0..ROW_QUANTITIES {
                    row[q][l] = x[q];
                }
            }
        }
        for st in 0..2 {
            self.sep[st][l] = s.sep[st];
            self.back[st][l] = s.back[st];
        }
    }

    /// The scalar sums of lane `l`.
    fn get_lane(&self, l: usize) -> WindowSums {
        WindowSums {
            states: self.states.get_lane(l),
            sep: [self.sep[0][l], self.sep[1][l]],
            back: [self.back[0][l], self.back[1][l]],
            forces: self.forces.get_lane(l),
            dte: self.dte.get_lane(l),
            rows: self
                .rows
                .as_ref()
                .map(|rows| rows.iter().map(|row| row.map(|q| q[l])).collect()),
        }
    }

    /// Add the values `v` (per quantity, per lane) of a step that ended at
    /// half-step row `j` into the row sums, when orders are measured.
    #[inline(always)]
    fn add_rows(&mut self, j: usize, v: &[[f64; L]; ROW_QUANTITIES]) {
        if let Some(rows) = self.rows.as_mut() {
            let row = &mut rows[j / 2];
            for q in 0..ROW_QUANTITIES {
                for l in 0..L {
                    row[q][l] += v[q][l];
                }
            }
        }
    }

    /// The observation of the scalar window loop, lane by lane, after a
    /// step that ended at excitation row `ex`.
    #[inline(always)]
    fn observe<R: TableRow>(
        &mut self,
        y: &[[f64; L]; 6],
        ex: &R::Lanes<L>,
        imposed: &[[f64; L]; 2],
        j: usize,
    ) {
        self.states.push(y);
        let b = self.obs.backlash;
        let mut w = [[0.0; L]; 2];
        let mut k = [[0.0; L]; 2];
        let e = [
            R::elastic_lanes(&self.obs.c, 0, &y[0], ex),
            R::elastic_lanes(&self.obs.c, 1, &y[1], ex),
        ];
        for l in 0..L {
            for s in 0..2 {
                self.sep[s][l] += (y[s][l].abs() <= b[s]) as u64;
                self.back[s][l] += (y[s][l] < -b[s]) as u64;
            }
            // Observables::force and ::kinematic, inlined per lane.
            w[0][l] = e[0][l] + self.obs.dw[0] * y[3][l];
            w[1][l] = e[1][l] + self.obs.dw[1] * y[4][l];
            k[0][l] = y[0][l] + imposed[0][l];
            k[1][l] = y[1][l] + imposed[1][l];
        }
        self.forces.push(&w);
        self.dte.push(&k);
        self.add_rows(j, &[k[0], k[1], w[0], w[1]]);
    }

    /// [`Self::observe`] over a block of steps: `ys[t]` is the state after step `t`, which ended at
    /// excitation row `table[rows[t]]`. Each quantity takes the block in
    /// step order, so every lane's sums see the operations of
    /// [`Self::observe`] in its order (the quantities are independent of one
    /// another); the sums stay in registers over the block instead of going
    /// through memory at every step.
    #[inline(always)]
    fn observe_block<R: TableRow>(
        &mut self,
        ys: &[[[f64; L]; 6]],
        rows: &[usize],
        table: &[R::Lanes<L>],
        imposed: &[[[f64; L]; 2]],
    ) {
        let n = ys.len();
        debug_assert_eq!(rows.len(), n);
        for i in 0..6 {
            self.states.push_block(i, n, |t| ys[t][i]);
        }
        let b = self.obs.backlash;
        for s in 0..2 {
            let (mut sep, mut back) = (self.sep[s], self.back[s]);
            for y in ys {
                for l in 0..L {
                    sep[l] += (y[s][l].abs() <= b[s]) as u64;
                    back[l] += (y[s][l] < -b[s]) as u64;
                }
            }
            self.sep[s] = sep;
            self.back[s] = back;
        }
        let dw = self.obs.dw;
        // Observables::force and ::kinematic, inlined per lane: the block's
        // values first, then each quantity's moments over them.
        let mut v = [[[0.0; L]; ROW_QUANTITIES]; OBSERVE_BLOCK];
        for (t, vt) in v.iter_mut().enumerate().take(n) {
            let (y, ex) = (&ys[t], &table[rows[t]]);
            for s in 0..2 {
                let e = R::elastic_lanes(&self.obs.c, s, &y[s], ex);
                vt[2 + s] = core::array::from_fn(|l| e[l] + dw[s] * y[3 + s][l]);
                let im = &imposed[rows[t]][s];
                vt[s] = core::array::from_fn(|l| y[s][l] + im[l]);
            }
        }
        for s in 0..2 {
            self.forces.push_block(s, n, |t| v[t][2 + s]);
            self.dte.push_block(s, n, |t| v[t][s]);
        }
        if self.rows.is_some() {
            for t in 0..n {
                self.add_rows(rows[t], &v[t]);
            }
        }
    }
}

/// Steps of the window whose states a kernel keeps before the window
/// statistics take them ([`LaneSums::observe_block`]).
const OBSERVE_BLOCK: usize = 16;

/// One RK4 step of `L` lanes: the scalar `response::step`, lane by lane.
#[inline(always)]
fn lane_step<R: TableRow, const L: usize>(
    c: &Coefficients,
    h: f64,
    y: &mut [[f64; L]; 6],
    ex0: &R::Lanes<L>,
    exh: &R::Lanes<L>,
    ex1: &R::Lanes<L>,
) {
    let half_h = 0.5 * h;
    let k1 = R::derivative_lanes(c, y, ex0);
    let mut t = [[0.0; L]; 6];
    for i in 0..6 {
        for l in 0..L {
            t[i][l] = half_h.mul_add(k1[i][l], y[i][l]);
        }
    }
    let k2 = R::derivative_lanes(c, &t, exh);
    for i in 0..6 {
        for l in 0..L {
            t[i][l] = half_h.mul_add(k2[i][l], y[i][l]);
        }
    }
    let k3 = R::derivative_lanes(c, &t, exh);
    for i in 0..6 {
        for l in 0..L {
            t[i][l] = h.mul_add(k3[i][l], y[i][l]);
        }
    }
    let k4 = R::derivative_lanes(c, &t, ex1);
    let h6 = h / 6.0;
    for i in 0..6 {
        for l in 0..L {
            y[i][l] = h6.mul_add(
                2.0f64.mul_add(k2[i][l] + k3[i][l], k1[i][l]) + k4[i][l],
                y[i][l],
            );
        }
    }
}

/// The integrator of one lane group: interleaved table, position, states.
struct LaneRunner<'a, R: TableRow, const L: usize> {
    c: Coefficients,
    h: f64,
    table: &'a [R::Lanes<L>],
    /// The imposed error of each row and lane ([`Observables::imposed`]):
    /// computed once per row here instead of at every window step, the same
    /// operations on the same values, so the same bits.
    imposed: &'a [[[f64; L]; 2]],
    /// Half-step index into the table (even: at a full step).
    j: usize,
    y: [[f64; L]; 6],
}

/// One step of the group from half step `j`, `j` moved on. A function, not
/// a closure inside [`advance`]: a closure called out of line is one copy
/// shared by every compiled kernel (without their target features, FMA
/// included), a function marked `inline(always)` is compiled into each.
#[inline(always)]
fn group_step<R: TableRow, const L: usize>(
    r: &LaneRunner<'_, R, L>,
    y: &mut [[f64; L]; 6],
    j: &mut usize,
) {
    let len = r.table.len();
    let mut j1 = *j + 2;
    if j1 >= len {
        j1 -= len;
    }
    lane_step::<R, L>(&r.c, r.h, y, &r.table[*j], &r.table[*j + 1], &r.table[j1]);
    *j = j1;
}

/// The kernel: advance `n` steps, observing each into `sums` when `OBSERVE`
/// (in blocks of [`OBSERVE_BLOCK`] steps when `BLOCKED`, else after every
/// step; the same sums either way).
#[inline(always)]
fn advance<R: TableRow, const L: usize, const OBSERVE: bool, const BLOCKED: bool>(
    r: &mut LaneRunner<'_, R, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    let mut y = r.y;
    let mut j = r.j;
    if OBSERVE && !BLOCKED {
        for _ in 0..n {
            group_step(r, &mut y, &mut j);
            sums.observe::<R>(&y, &r.table[j], &r.imposed[j], j);
        }
    } else if OBSERVE {
        // The window: blocks of steps, their states kept, then observed
        // (the observation does not feed back into the steps).
        let mut ys = [[[0.0; L]; 6]; OBSERVE_BLOCK];
        let mut rows = [0usize; OBSERVE_BLOCK];
        let mut left = n;
        while left > 0 {
            let m = left.min(OBSERVE_BLOCK as u64) as usize;
            for t in 0..m {
                group_step(r, &mut y, &mut j);
                ys[t] = y;
                rows[t] = j;
            }
            sums.observe_block::<R>(&ys[..m], &rows[..m], r.table, r.imposed);
            left -= m as u64;
        }
    } else {
        for _ in 0..n {
            group_step(r, &mut y, &mut j);
        }
    }
    r.y = y;
    r.j = j;
}

/// [`advance`] compiled for AVX2, the window observed in blocks (faster
/// there: fewer spills and no sums through memory at every step).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn advance_avx2<R: TableRow, const L: usize, const OBSERVE: bool>(
    r: &mut LaneRunner<'_, R, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    advance::<R, L, OBSERVE, true>(r, n, sums)
}

/// [`advance`] for the target's baseline, the window observed after every
/// step (in blocks it ran about 15 % slower at 2 lanes with SSE2, BENCHMARKS.md).
#[inline(never)]
fn advance_baseline<R: TableRow, const L: usize, const OBSERVE: bool>(
    r: &mut LaneRunner<'_, R, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    advance::<R, L, OBSERVE, false>(r, n, sums)
}

/// [`advance_baseline`] compiled with FMA (the baseline's vectors with the
/// hardware's fused multiply-add in place of the runtime's software `fma`; same
/// results).
///
/// # Safety
/// The CPU must support FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn advance_baseline_fma<R: TableRow, const L: usize, const OBSERVE: bool>(
    r: &mut LaneRunner<'_, R, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    advance::<R, L, OBSERVE, false>(r, n, sums)
}

/// A table row the lane kernels run: the generic kernel of [`advance`]
/// compiled for each instruction set, or a kernel written by hand for it
/// ([`LaneKernel::hand`]).
trait LaneKernel: Tabulated {
    /// Run `n` steps in a hand-written kernel of `isa` when there is one
    /// (`true`), else do nothing (`false`).
    fn hand<const L: usize, const OBSERVE: bool>(
        isa: Isa,
        r: &mut LaneRunner<'_, Self, L>,
        n: u64,
        sums: &mut LaneSums<L>,
    ) -> bool;
}

/// The rows with hand-written AVX2 and AVX-512 kernels: every [`TableRow`]
/// the lanes run (the smooth law and the contact law's pieces).
#[cfg(target_arch = "x86_64")]
impl<R: Tabulated + avx2::Avx2Row + avx512::Avx512Row> LaneKernel for R {
    fn hand<const L: usize, const OBSERVE: bool>(
        isa: Isa,
        r: &mut LaneRunner<'_, Self, L>,
        n: u64,
        sums: &mut LaneSums<L>,
    ) -> bool {
        match isa {
            // SAFETY: `simulate_lanes` rejects an `isa` the CPU does not support.
            Isa::Avx512 if L == 8 => unsafe { avx512::advance::<Self, L, OBSERVE>(r, n, sums) },
            // SAFETY: as above (`avx2::advance` takes 4 or 8 lanes).
            Isa::Avx2 if L == 4 || L == 8 => unsafe {
                avx2::advance::<Self, L, OBSERVE>(r, n, sums)
            },
            _ => return false,
        }
        true
    }
}

/// Off x86-64 there are no hand-written kernels: every row runs the
/// generic one.
#[cfg(not(target_arch = "x86_64"))]
impl<R: Tabulated> LaneKernel for R {
    fn hand<const L: usize, const OBSERVE: bool>(
        _isa: Isa,
        _r: &mut LaneRunner<'_, Self, L>,
        _n: u64,
        _sums: &mut LaneSums<L>,
    ) -> bool {
        false
    }
}

/// [`advance`] with the kernel of `isa`, which the caller has checked with
/// [`Isa::is_supported`].
fn dispatch<R: LaneKernel, const L: usize, const OBSERVE: bool>(
    isa: Isa,
    r: &mut LaneRunner<'_, R, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    if R::hand::<L, OBSERVE>(isa, r, n, sums) {
        return;
    }
    match isa {
        // SAFETY: as above (`Isa::is_supported` requires AVX2 with AVX-512F).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 | Isa::Avx2 => unsafe { advance_avx2::<R, L, OBSERVE>(r, n, sums) },
        // SAFETY: the CPU has FMA (checked in the guard).
        #[cfg(target_arch = "x86_64")]
        _ if crate::model::fma_in_hardware() => unsafe {
            advance_baseline_fma::<R, L, OBSERVE>(r, n, sums)
        },
        _ => advance_baseline::<R, L, OBSERVE>(r, n, sums),
    }
}

/// Per-lane bookkeeping around the kernel: step count, divergence checks.
struct Group<'a, R: TableRow, const L: usize> {
    runner: LaneRunner<'a, R, L>,
    isa: Isa,
    n_p: u64,
    steps: u64,
    /// `Some(error)` once a lane has diverged.
    failed: [Option<Error>; L],
}

impl<R: LaneKernel, const L: usize> Group<'_, R, L> {
    /// Advance `n` steps with the scalar path's divergence check after every
    /// `n_p`-th step, lane by lane. A diverged lane gets the scalar error and
    /// a zero state (its results are dropped; zeros keep it tame).
    fn run<const OBSERVE: bool>(&mut self, n: u64, sums: &mut LaneSums<L>) {
        let mut left = n;
        while left > 0 {
            let m = left.min(self.n_p - self.steps % self.n_p);
            dispatch::<R, L, OBSERVE>(self.isa, &mut self.runner, m, sums);
            self.steps += m;
            left -= m;
            if self.steps.is_multiple_of(self.n_p) {
                for l in 0..L {
                    if self.failed[l].is_some() {
                        continue;
                    }
                    let y = lane(&self.runner.y, l);
                    if let Err(e) = check_finite(&y, self.steps as f64 * self.runner.h, self.steps)
                    {
                        self.failed[l] = Some(e);
                        for i in 0..6 {
                            self.runner.y[i][l] = 0.0;
                        }
                    }
                }
            }
        }
    }
}

/// Where one simulation stands.
enum Stage {
    /// In its transient, `left` steps before the end of the current chunk.
    Transient { state: TransientState, left: u64 },
    /// In its window of `measure_tp`, `chunks` system periods still to run
    /// (the current one included) and `left` steps before the end of the
    /// current one.
    Window {
        transient: TransientReport,
        measure_tp: u64,
        poincare: Vec<[f64; 6]>,
        chunks: u64,
        left: u64,
    },
    /// Finished.
    Done,
}

/// One simulation moving between lane groups: its output slot, state and
/// stage, its window sums while in the window, and its excitation table
/// once a group has built it (taken from the group's interleaved table
/// when the simulation moves on; built afresh otherwise).
struct Job<R> {
    slot: usize,
    y: [f64; 6],
    stage: Stage,
    sums: Option<WindowSums>,
    table: Option<Vec<R>>,
}

/// What every group of one call shares: the run's constants and the train
/// of each simulation.
struct Ctx<'a, R: Tabulated> {
    train: &'a GearTrain,
    trains: &'a [&'a GearTrain],
    omega1: f64,
    phis: &'a [f64],
    settings: &'a SimSettings,
    plan: Plan,
    schedule: Schedule,
    /// What every lane's table shares (the stage-1 rows).
    stage1: R::Shared,
    isa: Isa,
}

/// Kernel width for `active` simulations: 1, 2, 4 or 8 (two lanes in a
/// 4-lane kernel would stream a padded table twice their size).
fn width(active: usize) -> usize {
    match active {
        0 | 1 => 1,
        2 => 2,
        3 | 4 => 4,
        _ => 8,
    }
}

/// The lane path of [`simulate_lanes`] (arguments checked).
///
/// Every simulation follows the scalar run's schedule ([`Schedule`],
/// [`TransientState`]) on its own: the kernel advances all lanes to the
/// nearest chunk end of any lane (chunks are whole mesh periods), then each
/// lane at a chunk end takes the scalar path's next decision. The window
/// sums are observed for every lane while any lane is in its window; a
/// lane's sums are reset when its window starts, so what it observed before
/// does not count. When simulations finish, the rest move to a narrower
/// kernel (8 lanes, 4, 2, then 1 when one is left), so a long transient does
/// not hold a wide group: the lanes share the table position and the step
/// count, which moving keeps, and the operations per lane do not depend on
/// the width, so the results do not either.
fn run_lanes<R: LaneKernel, const L: usize>(
    trains: &[&GearTrain],
    omega1: f64,
    phis: &[f64],
    settings: &SimSettings,
    y0s: &[[f64; 6]],
    isa: Isa,
) -> Vec<Result<Response>> {
    let train = trains[0];
    // The per-simulation input errors of `simulate`, in its order.
    let mut out: Vec<Option<Result<Response>>> = phis
        .iter()
        .map(|&p| {
            if !(p.is_finite() && (0.0..1.0).contains(&p)) {
                return Some(Err(Error::invalid("phi2", p, "a number in [0, 1)")));
            }
            Plan::new(train, omega1, settings).err().map(Err)
        })
        .collect();
    if out.iter().all(|o| o.is_some()) {
        return out.into_iter().flatten().collect();
    }
    let plan = Plan::new(train, omega1, settings).expect("checked above");
    let schedule = Schedule::new(&plan, settings, omega1);
    let ctx = Ctx {
        train,
        trains,
        omega1,
        phis,
        settings,
        stage1: R::shared(train, &plan),
        plan,
        schedule,
        isa,
    };
    let mut jobs: Vec<Job<R>> = (0..phis.len())
        .filter(|&k| out[k].is_none())
        .map(|k| Job {
            slot: k,
            y: y0s[k],
            stage: Stage::Transient {
                state: TransientState::new(&ctx.schedule, &y0s[k]),
                left: 0,
            },
            sums: None,
            table: None,
        })
        .collect();
    let n_p = plan.n_p as u64;
    // Rows of every table: the half steps of one system period.
    let len = 2 * n_p * plan.sys_tp as u64;
    let mut j = ((2 * n_p * settings.start_offset_tp) % len) as usize;
    let mut steps = 0;
    let mut w = L;
    while !jobs.is_empty() {
        jobs = match w {
            8 => run_group::<R, 8>(&ctx, jobs, &mut j, &mut steps, &mut out),
            4 => run_group::<R, 4>(&ctx, jobs, &mut j, &mut steps, &mut out),
            2 => run_group::<R, 2>(&ctx, jobs, &mut j, &mut steps, &mut out),
            _ => run_group::<R, 1>(&ctx, jobs, &mut j, &mut steps, &mut out),
        };
        w = width(jobs.len());
    }
    out.into_iter()
        .enumerate()
        .map(|(k, o)| {
            o.expect("every simulation has a result")
                .map_err(|e| locate(e, trains[k], omega1, phis[k], settings, &y0s[k]))
        })
        .collect()
}

/// Run `jobs` (at most `L`) in one `L`-lane group from table position `j`
/// after `steps` steps, writing finished results into `out`, until all
/// finished (empty result) or so few are left that a narrower kernel
/// fits: then the unfinished ones are returned, with `j` and `steps`
/// where the group stopped. Padding lanes run a copy of the first job.
fn run_group<R: LaneKernel, const L: usize>(
    ctx: &Ctx<'_, R>,
    jobs: Vec<Job<R>>,
    j: &mut usize,
    steps: &mut u64,
    out: &mut [Option<Result<Response>>],
) -> Vec<Job<R>> {
    debug_assert!(!jobs.is_empty() && jobs.len() <= L);
    let n = jobs.len();
    // Interleaved table of the lanes, one scalar table at a time (kept
    // scalar tables of all lanes would double the memory the kernel
    // streams through); padding lanes copy lane 0.
    let rows = 2 * ctx.plan.n_p as usize * ctx.plan.sys_tp as usize;
    let mut table: Vec<R::Lanes<L>> = vec![R::zero_lanes::<L>(); rows];
    let mut jobs = jobs;
    for (l, job) in jobs.iter_mut().enumerate() {
        let k = job.slot;
        match job.table.take() {
            Some(t) => table
                .iter_mut()
                .zip(&t)
                .for_each(|(row, ex)| R::put_lane(row, l, ex)),
            None => R::rows(
                ctx.trains[k],
                ctx.omega1,
                ctx.phis[k],
                &ctx.plan,
                &ctx.stage1,
                |j, ex| R::put_lane(&mut table[j], l, &ex),
            ),
        }
    }
    for row in table.iter_mut() {
        let first = R::get_lane(row, 0);
        for l in n..L {
            R::put_lane(row, l, &first);
        }
    }
    let obs = Observables::new(ctx.train, ctx.omega1);
    let imposed: Vec<[[f64; L]; 2]> = table
        .iter()
        .map(|row| {
            let e: [[f64; 2]; L] = core::array::from_fn(|l| obs.imposed(&R::get_lane(row, l)));
            core::array::from_fn(|s| core::array::from_fn(|l| e[l][s]))
        })
        .collect();
    let mut y = [[0.0; L]; 6];
    let mut sums = LaneSums {
        obs,
        states: LaneMoments::new(),
        sep: [[0; L]; 2],
        back: [[0; L]; 2],
        forces: LaneMoments::new(),
        dte: LaneMoments::new(),
        rows: {
            let n_rows = order_rows(&ctx.plan, ctx.settings);
            (n_rows > 0).then(|| vec![[[0.0; L]; ROW_QUANTITIES]; n_rows])
        },
    };
    let mut slots = [0; L];
    let mut stages: [Stage; L] = std::array::from_fn(|_| Stage::Done);
    for (l, job) in jobs.into_iter().enumerate() {
        slots[l] = job.slot;
        for i in 0..6 {
            y[i][l] = job.y[i];
        }
        if let Some(s) = &job.sums {
            sums.set_lane(l, s);
        }
        stages[l] = job.stage;
    }
    for l in n..L {
        for i in 0..6 {
            y[i][l] = y[i][0];
        }
    }
    let mut g: Group<'_, R, L> = Group {
        runner: LaneRunner {
            c: ctx.train.coefficients(),
            h: ctx.plan.h,
            table: &table,
            imposed: &imposed,
            j: *j,
            y,
        },
        isa: ctx.isa,
        n_p: ctx.plan.n_p as u64,
        steps: *steps,
        failed: std::array::from_fn(|_| None),
    };
    let schedule = &ctx.schedule;
    loop {
        // Decisions at chunk ends, as the scalar path takes them.
        for l in 0..L {
            // A finished or padding lane may diverge riding along: ignored.
            if let Some(e) = g.failed[l].take() {
                if !matches!(stages[l], Stage::Done) {
                    out[slots[l]] = Some(Err(e));
                    stages[l] = Stage::Done;
                }
                continue;
            }
            let y = lane(&g.runner.y, l);
            stages[l] = match std::mem::replace(&mut stages[l], Stage::Done) {
                Stage::Transient { state, left } if left > 0 => Stage::Transient { state, left },
                Stage::Transient { state, .. } if state.wants_more(schedule) => Stage::Transient {
                    state,
                    left: schedule.chunk_steps,
                },
                Stage::Transient { state, .. } => {
                    // The window starts: fresh sums from this lane's state.
                    let e = R::get_lane(&g.runner.table[g.runner.j], l);
                    let n_rows = order_rows(&ctx.plan, ctx.settings);
                    sums.set_lane(l, &WindowSums::new(&sums.obs, &y, &e, n_rows));
                    let measure_tp = state.measure_tp(schedule);
                    let chunks = measure_tp / schedule.sys_tp();
                    let mut poincare = Vec::with_capacity(chunks as usize + 1);
                    poincare.push(y);
                    Stage::Window {
                        transient: state.report(schedule),
                        measure_tp,
                        poincare,
                        chunks,
                        left: schedule.sys_steps,
                    }
                }
                Stage::Window {
                    transient,
                    measure_tp,
                    poincare,
                    chunks,
                    left,
                } if left > 0 || chunks > 1 => Stage::Window {
                    transient,
                    measure_tp,
                    poincare,
                    chunks: if left > 0 { chunks } else { chunks - 1 },
                    left: if left > 0 { left } else { schedule.sys_steps },
                },
                Stage::Window {
                    transient,
                    measure_tp,
                    poincare,
                    ..
                } => {
                    let end = WindowEnd {
                        transient,
                        measure_tp,
                        sums: sums.get_lane(l),
                        poincare,
                        final_state: y,
                        steps: g.steps,
                    };
                    out[slots[l]] = Some(response_of(
                        ctx.train,
                        ctx.omega1,
                        ctx.phis[slots[l]],
                        &ctx.plan,
                        ctx.settings,
                        end,
                    ));
                    Stage::Done
                }
                Stage::Done => Stage::Done,
            };
        }
        let active = stages.iter().filter(|s| !matches!(s, Stage::Done)).count();
        if active == 0 || width(active) < L {
            *j = g.runner.j;
            *steps = g.steps;
            let left: Vec<usize> = (0..L)
                .filter(|&l| !matches!(stages[l], Stage::Done))
                .collect();
            return left
                .into_iter()
                .map(|l| {
                    let stage = std::mem::replace(&mut stages[l], Stage::Done);
                    let sums = matches!(stage, Stage::Window { .. }).then(|| sums.get_lane(l));
                    let column = table.iter().map(|row| R::get_lane(row, l)).collect();
                    Job {
                        slot: slots[l],
                        y: lane(&g.runner.y, l),
                        stage,
                        sums,
                        table: Some(column),
                    }
                })
                .collect();
        }
        // Advance every lane to the nearest chunk end.
        let m = stages
            .iter()
            .filter_map(|s| match s {
                Stage::Transient { left, .. } | Stage::Window { left, .. } => Some(*left),
                Stage::Done => None,
            })
            .min()
            .expect("a lane is active");
        if stages.iter().any(|s| matches!(s, Stage::Window { .. })) {
            g.run::<true>(m, &mut sums);
        } else {
            g.run::<false>(m, &mut sums);
        }
        for (l, s) in stages.iter_mut().enumerate() {
            match s {
                Stage::Transient { state, left } => {
                    *left -= m;
                    // An extrapolating transient may go on from another state.
                    if *left == 0
                        && g.failed[l].is_none()
                        && let Some(x) = state.push(schedule, &lane(&g.runner.y, l))
                    {
                        for (v, &xk) in g.runner.y.iter_mut().zip(&x) {
                            v[l] = xk;
                        }
                    }
                }
                Stage::Window { poincare, left, .. } => {
                    *left -= m;
                    if *left == 0 && g.failed[l].is_none() {
                        poincare.push(lane(&g.runner.y, l));
                    }
                }
                Stage::Done => {}
            }
        }
    }
}

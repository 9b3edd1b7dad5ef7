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
//! expressions; Rust neither reassociates nor contracts to FMA), the
//! backlash is the same compare-select per lane, and the transient report,
//! window statistics, Poincare points, period labels and divergence errors
//! are produced by the same functions as [`super::response::simulate`]. Lane
//! `l`'s result is therefore bit-identical to `simulate` at `phis[l]`, for
//! every lane width and instruction set (asserted by `tests/lanes.rs`).
//!
//! **Dispatch.** The kernel is compiled three times on x86-64: for
//! AVX-512F, for AVX2 and for the baseline (SSE2), and [`Isa::detect`] picks
//! the widest one the CPU has at run time; other architectures get the
//! baseline only. FMA is never enabled explicitly; AVX-512F implies it in
//! LLVM, but without contraction flags no `a * b + c` is fused.
//!
//! **Scope.** Lanes run fixed transients ([`Transient::Fixed`]) without
//! [`SimSettings::periodic_window`]: all lanes then integrate the same
//! number of steps. Other settings (the automatic transient, whose lanes
//! stop at different times) fall back to one scalar [`simulate`] per lane,
//! with the same results.

// Index loops over states and lanes keep each lane's expressions literally
// those of the scalar path.
#![allow(clippy::needless_range_loop)]

use super::response::{
    BLOCK, Observables, Plan, Response, SimSettings, Transient, TransientReport, WindowEnd,
    WindowSums, check_finite, excitation_table, residual, response_of, simulate,
};
use crate::error::{Error, Result};
use crate::model::{Coefficients, GearTrain, derivative_lanes};
use std::f64::consts::PI;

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
            Isa::Avx2 => is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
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
    /// register per state) and AVX2 (two registers per state still hide
    /// more of the RK4 latency than one), 4 for the baseline, whose 16
    /// two-lane registers spill at 8 lanes (BENCHMARKS.md).
    pub fn lanes(self) -> usize {
        match self {
            Isa::Baseline => 4,
            Isa::Avx2 | Isa::Avx512 => 8,
        }
    }
}

/// Whether [`simulate_lanes`] runs `settings` in lanes (fixed transient, no
/// periodic window) rather than one scalar simulation per lane.
pub fn applies(settings: &SimSettings) -> bool {
    matches!(settings.transient, Transient::Fixed(_)) && !settings.periodic_window
}

/// Split `n` simulations of one speed into groups for [`simulate_group`]:
/// full groups of `isa.lanes()`, then the remainder as one group (run at 4
/// lanes when it has at most 4, so at most 3 lanes are padding).
pub fn group_sizes(n: usize, isa: Isa) -> Vec<usize> {
    let w = isa.lanes();
    let mut out = vec![w; n / w];
    if !n.is_multiple_of(w) {
        out.push(n % w);
    }
    out
}

/// Simulate up to 8 phasings (cycles) of one speed Omega1 with
/// [`simulate_lanes`] at 4 lanes (for up to 4 phasings) or 8. See [`simulate_lanes`] for the arguments
/// and the result.
pub fn simulate_group(
    train: &GearTrain,
    omega1: f64,
    phis: &[f64],
    settings: &SimSettings,
    y0s: &[[f64; 6]],
    isa: Isa,
) -> Result<Vec<Result<Response>>> {
    if phis.len() <= 4 {
        simulate_lanes::<4>(train, omega1, phis, settings, y0s, isa)
    } else {
        simulate_lanes::<8>(train, omega1, phis, settings, y0s, isa)
    }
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
/// Settings outside [`applies`] run one scalar [`simulate`] per phasing.
///
/// # Errors
/// Only misuse is an error of the call itself: `phis` empty or longer than
/// `L`, `y0s` of another length, `L` not 4 or 8, or `isa` not supported by
/// this CPU ([`Isa::is_supported`]).
pub fn simulate_lanes<const L: usize>(
    train: &GearTrain,
    omega1: f64,
    phis: &[f64],
    settings: &SimSettings,
    y0s: &[[f64; 6]],
    isa: Isa,
) -> Result<Vec<Result<Response>>> {
    if L != 4 && L != 8 {
        return Err(Error::invalid("lanes", L, "4 or 8"));
    }
    if phis.is_empty() || phis.len() > L {
        return Err(Error::invalid(
            "phis",
            format!("{} phasings", phis.len()),
            format!("1 to {L} phasings"),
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
    if !applies(settings) {
        return Ok(phis
            .iter()
            .zip(y0s)
            .map(|(&p, y0)| simulate(train, omega1, p, settings, y0, None))
            .collect());
    }
    Ok(run_lanes::<L>(train, omega1, phis, settings, y0s, isa))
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
                self.sum_sq[i][l] += d * d;
                self.lo[i][l] = if x < self.lo[i][l] { x } else { self.lo[i][l] };
                self.hi[i][l] = if x > self.hi[i][l] { x } else { self.hi[i][l] };
            }
        }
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
}

impl<const L: usize> LaneSums<L> {
    /// The observation of the scalar window loop, lane by lane, after a
    /// step that ended at excitation row `ex`.
    #[inline(always)]
    fn observe(&mut self, y: &[[f64; L]; 6], ex: &[[f64; L]; 8]) {
        self.states.push(y);
        let b = self.obs.backlash;
        let mut w = [[0.0; L]; 2];
        let mut k = [[0.0; L]; 2];
        for l in 0..L {
            for s in 0..2 {
                self.sep[s][l] += (y[s][l].abs() <= b[s]) as u64;
                self.back[s][l] += (y[s][l] < -b[s]) as u64;
            }
            // Observables::force and ::kinematic, inlined per lane.
            w[0][l] = ex[6][l] * crate::model::backlash(y[0][l], b[0]) + self.obs.dw[0] * y[3][l];
            w[1][l] = ex[7][l] * crate::model::backlash(y[1][l], b[1]) + self.obs.dw[1] * y[4][l];
            k[0][l] = y[0][l] + (ex[2][l] - self.obs.load[0]) / self.obs.omega_sq[0];
            k[1][l] = y[1][l] + (ex[5][l] - self.obs.load[1]) / self.obs.omega_sq[1];
        }
        self.forces.push(&w);
        self.dte.push(&k);
    }
}

/// One RK4 step of `L` lanes: the scalar `response::step`, lane by lane.
#[inline(always)]
fn lane_step<const L: usize>(
    c: &Coefficients,
    h: f64,
    y: &mut [[f64; L]; 6],
    ex0: &[[f64; L]; 8],
    exh: &[[f64; L]; 8],
    ex1: &[[f64; L]; 8],
) {
    let k1 = derivative_lanes(c, y, ex0);
    let mut t = [[0.0; L]; 6];
    for i in 0..6 {
        for l in 0..L {
            t[i][l] = y[i][l] + 0.5 * h * k1[i][l];
        }
    }
    let k2 = derivative_lanes(c, &t, exh);
    for i in 0..6 {
        for l in 0..L {
            t[i][l] = y[i][l] + 0.5 * h * k2[i][l];
        }
    }
    let k3 = derivative_lanes(c, &t, exh);
    for i in 0..6 {
        for l in 0..L {
            t[i][l] = y[i][l] + h * k3[i][l];
        }
    }
    let k4 = derivative_lanes(c, &t, ex1);
    let h6 = h / 6.0;
    for i in 0..6 {
        for l in 0..L {
            y[i][l] += h6 * (k1[i][l] + 2.0 * (k2[i][l] + k3[i][l]) + k4[i][l]);
        }
    }
}

/// The integrator of one lane group: interleaved table, position, states.
struct LaneRunner<'a, const L: usize> {
    c: Coefficients,
    h: f64,
    table: &'a [[[f64; L]; 8]],
    /// Half-step index into the table (even: at a full step).
    j: usize,
    y: [[f64; L]; 6],
}

/// The kernel: advance `n` steps, observing each into `sums` when `OBSERVE`.
#[inline(always)]
fn advance<const L: usize, const OBSERVE: bool>(
    r: &mut LaneRunner<'_, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    let len = r.table.len();
    let mut y = r.y;
    let mut j = r.j;
    for _ in 0..n {
        let mut j1 = j + 2;
        if j1 >= len {
            j1 -= len;
        }
        lane_step(
            &r.c,
            r.h,
            &mut y,
            &r.table[j],
            &r.table[j + 1],
            &r.table[j1],
        );
        j = j1;
        if OBSERVE {
            sums.observe(&y, &r.table[j1]);
        }
    }
    r.y = y;
    r.j = j;
}

/// [`advance`] compiled for AVX-512F.
///
/// # Safety
/// The CPU must support AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn advance_avx512<const L: usize, const OBSERVE: bool>(
    r: &mut LaneRunner<'_, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    advance::<L, OBSERVE>(r, n, sums)
}

/// [`advance`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_avx2<const L: usize, const OBSERVE: bool>(
    r: &mut LaneRunner<'_, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    advance::<L, OBSERVE>(r, n, sums)
}

/// [`advance`] for the target's baseline.
#[inline(never)]
fn advance_baseline<const L: usize, const OBSERVE: bool>(
    r: &mut LaneRunner<'_, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    advance::<L, OBSERVE>(r, n, sums)
}

/// [`advance`] with the kernel of `isa`, which the caller has checked with
/// [`Isa::is_supported`].
fn dispatch<const L: usize, const OBSERVE: bool>(
    isa: Isa,
    r: &mut LaneRunner<'_, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    match isa {
        // SAFETY: `simulate_lanes` rejects an `isa` the CPU does not support.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { advance_avx512::<L, OBSERVE>(r, n, sums) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { advance_avx2::<L, OBSERVE>(r, n, sums) },
        _ => advance_baseline::<L, OBSERVE>(r, n, sums),
    }
}

/// Per-lane bookkeeping around the kernel: step count, divergence checks.
struct Group<'a, const L: usize> {
    runner: LaneRunner<'a, L>,
    isa: Isa,
    n_p: u64,
    steps: u64,
    /// `Some(error)` once a lane has diverged.
    failed: [Option<Error>; L],
}

impl<const L: usize> Group<'_, L> {
    /// Advance `n` steps with the scalar path's divergence check after every
    /// `n_p`-th step, lane by lane. A diverged lane gets the scalar error and
    /// a zero state (its results are dropped; zeros keep it tame).
    fn run<const OBSERVE: bool>(&mut self, n: u64, sums: &mut LaneSums<L>) {
        let mut left = n;
        while left > 0 {
            let m = left.min(self.n_p - self.steps % self.n_p);
            dispatch::<L, OBSERVE>(self.isa, &mut self.runner, m, sums);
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

/// The lane path of [`simulate_lanes`] (arguments checked, settings in [`applies`]).
fn run_lanes<const L: usize>(
    train: &GearTrain,
    omega1: f64,
    phis: &[f64],
    settings: &SimSettings,
    y0s: &[[f64; 6]],
    isa: Isa,
) -> Vec<Result<Response>> {
    let n = phis.len();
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
    let Some(src) = out.iter().position(|o| o.is_none()) else {
        return out.into_iter().flatten().collect();
    };
    let plan = Plan::new(train, omega1, settings).expect("checked above");
    let Transient::Fixed(transient_tp) = settings.transient else {
        unreachable!("simulate_lanes runs lanes only for fixed transients")
    };
    // Lane l runs simulation `who[l]`: its own, or a copy of `src` as padding.
    let who: [usize; L] = std::array::from_fn(|l| if l < n && out[l].is_none() { l } else { src });
    let real: [bool; L] = std::array::from_fn(|l| l < n && out[l].is_none());

    // Interleaved table, built lane by lane from the scalar tables.
    let n_p = plan.n_p as u64;
    let mut table: Vec<[[f64; L]; 8]> = Vec::new();
    for l in 0..L {
        if !real[l] {
            continue;
        }
        let t = excitation_table(train, omega1, phis[l], &plan);
        if table.is_empty() {
            table = vec![[[0.0; L]; 8]; t.len()];
        }
        for (row, ex) in table.iter_mut().zip(&t) {
            for c in 0..8 {
                row[c][l] = ex[c];
            }
        }
    }
    for l in (0..L).filter(|&l| who[l] != l) {
        for row in table.iter_mut() {
            for c in 0..8 {
                row[c][l] = row[c][src];
            }
        }
    }
    let j0 = ((2 * n_p * settings.start_offset_tp) % table.len() as u64) as usize;
    let mut y = [[0.0; L]; 6];
    for (l, &k) in who.iter().enumerate() {
        for i in 0..6 {
            y[i][l] = y0s[k][i];
        }
    }
    let obs = Observables::new(train, omega1);
    let mut sums = LaneSums {
        obs,
        states: LaneMoments::new(),
        sep: [[0; L]; 2],
        back: [[0; L]; 2],
        forces: LaneMoments::new(),
        dte: LaneMoments::new(),
    };
    let mut g = Group {
        runner: LaneRunner {
            c: train.coefficients(),
            h: plan.h,
            table: &table,
            j: j0,
            y,
        },
        isa,
        n_p,
        steps: 0,
        failed: std::array::from_fn(|_| None),
    };

    // Transient: the scalar loop of a fixed transient (stride 1, one
    // Poincare point per system period, ends exactly at the rounded length).
    // Its residual is evaluated once at the end, on the same last points the
    // scalar loop's final evaluation sees; in fixed mode the residual never
    // ends the loop early.
    let sys_tp = plan.sys_tp as u64;
    let sys_steps = n_p * sys_tp;
    let target_tp = plan.whole_systems(transient_tp as u64);
    let max_p = settings.max_period as usize;
    let keep = 2 * BLOCK + max_p;
    let mut points: [std::collections::VecDeque<[f64; 6]>; L] =
        std::array::from_fn(|_| std::collections::VecDeque::with_capacity(keep + 1));
    for (l, p) in points.iter_mut().enumerate() {
        p.push_back(lane(&g.runner.y, l));
    }
    let mut done_tp = 0;
    while done_tp < target_tp {
        g.run::<false>(sys_steps, &mut sums);
        done_tp += sys_tp;
        for (l, p) in points.iter_mut().enumerate() {
            p.push_back(lane(&g.runner.y, l));
            if p.len() > keep {
                p.pop_front();
            }
        }
    }
    let tp_tau = 2.0 * PI / omega1;
    let rho = (-plan.sigma * plan.sys_tp as f64 * tp_tau).exp();
    let transients: [TransientReport; L] = std::array::from_fn(|l| {
        let res = if done_tp > 0 {
            residual(points[l].make_contiguous(), max_p, rho, 1).0
        } else {
            f64::INFINITY
        };
        TransientReport {
            mode: "fixed",
            periods: done_tp,
            target_periods: target_tp,
            converged: res <= settings.transient_tol,
            residual: res.is_finite().then_some(res),
        }
    });

    // Measurement window (periodic_window is off: the full window).
    let measure_tp = plan.whole_systems(settings.measure_periods.max(1) as u64);
    let ex = &table[g.runner.j];
    for l in 0..L {
        let y = lane(&g.runner.y, l);
        let e = lane(ex, l);
        let s = WindowSums::new(&sums.obs, &y, &e);
        sums.states.set_lane(l, &s.states);
        sums.forces.set_lane(l, &s.forces);
        sums.dte.set_lane(l, &s.dte);
    }
    let mut poincare: [Vec<[f64; 6]>; L] = std::array::from_fn(|l| {
        let mut v = Vec::with_capacity((measure_tp / sys_tp + 1) as usize);
        v.push(lane(&g.runner.y, l));
        v
    });
    for _ in 0..measure_tp / sys_tp {
        g.run::<true>(sys_steps, &mut sums);
        for (l, p) in poincare.iter_mut().enumerate() {
            p.push(lane(&g.runner.y, l));
        }
    }

    let Group {
        runner,
        steps,
        mut failed,
        ..
    } = g;
    for (l, poincare) in poincare.into_iter().enumerate() {
        if !real[l] {
            continue;
        }
        out[l] = Some(match failed[l].take() {
            Some(e) => Err(e),
            None => {
                let end = WindowEnd {
                    transient: transients[l],
                    measure_tp,
                    sums: WindowSums {
                        states: sums.states.get_lane(l),
                        sep: [sums.sep[0][l], sums.sep[1][l]],
                        back: [sums.back[0][l], sums.back[1][l]],
                        forces: sums.forces.get_lane(l),
                        dte: sums.dte.get_lane(l),
                    },
                    poincare,
                    final_state: lane(&runner.y, l),
                    steps,
                };
                response_of(train, omega1, phis[l], &plan, settings, end)
            }
        });
    }
    out.into_iter()
        .map(|o| o.expect("every simulation has a result"))
        .collect()
}

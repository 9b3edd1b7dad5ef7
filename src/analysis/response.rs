//! One steady-state simulation at `(Omega1, phi2)` with fixed-step RK4.
//!
//! Fast path: with `h = Tp / N_p` every RK4 stage time is a multiple of
//! `h / 2`, so the stiffness shapes and excitations of both stages repeat
//! after `2 N_p z2 / gcd(z2, z3)` half steps (one system period). They are
//! tabulated once per run and the inner loop does no trigonometry, no
//! allocation and no dynamic dispatch. [`simulate_reference`] integrates the
//! same problem through the generic [`crate::solve::System`] path as the reference that
//! the fast path must match.

/// Largest dimensionless stage-1 mesh frequency Omega1 the solver accepts
/// (100 times the characteristic frequency w_n).
pub const MAX_OMEGA1: f64 = 100.0;

use crate::error::{Error, Repeat, Result};
use crate::model::{Coefficients, Excitation, GearTrain, derivative_fused};
use crate::solve::{DoPri, DoPriSettings, rk4_step};
use serde::Serialize;
use std::f64::consts::PI;

/// Steps per stage-1 mesh period `Tp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StepsPerPeriod {
    /// Exactly this many.
    Fixed(u32),
    /// The smallest integer >= 200 with `h <= T_nat_min / 50` (MODEL.md
    /// section 5), at most 100,000; a design that needs more is an input
    /// error (see [`Plan::new`]).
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
    /// `phi2 - k z3 / z2 (mod 1)` started at 0 (MODEL.md section 6).
    pub start_offset_tp: u64,
    /// Shorten the window of a converged periodic response: when the
    /// automatic transient has converged onto an orbit of `p` system
    /// periods, measure over the fewest whole orbits covering at least
    /// [`PERIODIC_WINDOW_MIN_TP`] (at most `measure_periods`). The RMS over
    /// any whole number of periods of a periodic orbit is the same, so only
    /// the cost changes; responses that did not converge keep the full
    /// window. Used by the advisor's band objective; off by default.
    pub periodic_window: bool,
}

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
        }
    }
}

/// Period of the steady response, in system periods `T_sys`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Period {
    /// Repeats after this many system periods.
    Periodic(u32),
    /// No period up to the largest label tried.
    Aperiodic,
    /// The window holds too few system periods to tell.
    Undetermined,
}

impl std::fmt::Display for Period {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Period::Periodic(n) => write!(f, "{n}T"),
            Period::Aperiodic => f.write_str("aperiodic"),
            Period::Undetermined => f.write_str("undetermined"),
        }
    }
}

impl Serialize for Period {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl std::str::FromStr for Period {
    type Err = String;

    /// The [`Display`](std::fmt::Display) form: `3T`, `aperiodic`, `undetermined`.
    fn from_str(t: &str) -> std::result::Result<Self, String> {
        match t {
            "aperiodic" => Ok(Period::Aperiodic),
            "undetermined" => Ok(Period::Undetermined),
            _ => t
                .strip_suffix('T')
                .and_then(|n| n.parse().ok())
                .map(Period::Periodic)
                .ok_or_else(|| format!("not a period label: {t:?}")),
        }
    }
}

impl<'de> serde::Deserialize<'de> for Period {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let t = String::deserialize(d)?;
        t.parse().map_err(serde::de::Error::custom)
    }
}

/// Per-DOF statistic of `[q1, q2, q3, q1', q2', q3']`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Dofs {
    /// Stage-1 dynamic transmission error `q1`.
    pub q1: f64,
    /// Stage-2 dynamic transmission error `q2`.
    pub q2: f64,
    /// Intermediate-shaft twist `q3`.
    pub q3: f64,
    /// Velocity `q1'`.
    pub dq1: f64,
    /// Velocity `q2'`.
    pub dq2: f64,
    /// Velocity `q3'`.
    pub dq3: f64,
}

impl Dofs {
    fn from(a: [f64; 6]) -> Self {
        Dofs {
            q1: a[0],
            q2: a[1],
            q3: a[2],
            dq1: a[3],
            dq2: a[4],
            dq3: a[5],
        }
    }
    /// As an array in state order.
    pub fn to_array(&self) -> [f64; 6] {
        [self.q1, self.q2, self.q3, self.dq1, self.dq2, self.dq3]
    }
}

/// How the transient was handled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TransientReport {
    /// `fixed` or `auto`.
    pub mode: &'static str,
    /// Transient actually integrated, in `Tp`.
    pub periods: u64,
    /// Target length for `auto` (`ln(1/tol)/sigma` rounded up, capped), in `Tp`.
    pub target_periods: u64,
    /// Whether the Poincare points had converged to the tolerance when it ended
    /// (always evaluated, also for fixed transients).
    pub converged: bool,
    /// Estimated remaining relative error of the Poincare point at its end;
    /// `None` when the points were not contracting (chaotic, quasi-periodic,
    /// or a period above the largest label).
    pub residual: Option<f64>,
}

/// Result of one simulation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Response {
    /// Stage-1 dimensionless mesh frequency.
    pub omega1: f64,
    /// Stage-2 phasing (cycles).
    pub phi2: f64,
    /// `Phi_2 = gcd(z2, z3) / z2`.
    pub phasing_range: f64,
    /// Steps per `Tp` used.
    pub steps_per_period: u32,
    /// System period in `Tp`.
    pub system_period_tp: u32,
    /// Transient handling.
    pub transient: TransientReport,
    /// Measurement window in `Tp`.
    pub measure_periods: u64,
    /// RMS `sqrt(mean(x^2))` over the states after each step of the window.
    pub rms: Dofs,
    /// Mean over the window.
    pub mean: Dofs,
    /// Standard deviation over the window (RMS about the mean).
    pub std_dev: Dofs,
    /// Peak-to-peak over the window.
    pub peak_to_peak: Dofs,
    /// Fraction of the window with tooth separation (`|q_i| <= b_i`), per stage.
    pub separation_fraction: [f64; 2],
    /// Fraction of the window with back-side contact (`q_i < -b_i`), per stage.
    pub backside_fraction: [f64; 2],
    /// RMS of the dimensionless mesh force per stage (units `k_im b_n`).
    pub mesh_force_rms: [f64; 2],
    /// Mean of the dimensionless mesh force per stage.
    pub mesh_force_mean: [f64; 2],
    /// Standard deviation of the dimensionless mesh force per stage (the
    /// dynamic part about the mean).
    pub mesh_force_std_dev: [f64; 2],
    /// Largest dimensionless mesh force per stage over the window.
    pub mesh_force_max: [f64; 2],
    /// Kinematic dynamic transmission error per stage about its mean (units
    /// `b_n`): the standard deviation of `q_i + e_i cos(2 pi psi_i)`, the
    /// relative displacement of the pitch points along the line of action
    /// including the imposed (static) transmission error. `std_dev.q1`,
    /// `std_dev.q2` are the mesh deflections, which exclude it.
    pub dte_std_dev: [f64; 2],
    /// Peak-to-peak of the kinematic dynamic transmission error per stage (units `b_n`).
    pub dte_peak_to_peak: [f64; 2],
    /// Period of the steady response in system periods.
    pub period: Period,
    /// Poincare points (one per system period) over the window, start included.
    #[serde(skip)]
    pub poincare: Vec<[f64; 6]>,
    /// State at the end of the window (for continuation).
    pub final_state: [f64; 6],
}

/// Optional time history of the measurement window.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct History {
    /// Rows `[tau, q1, q2, q3, q1', q2', q3', w1, w2]`, one per step.
    pub rows: Vec<[f64; 9]>,
}

impl History {
    /// Column names of [`History::rows`] (mesh forces in units of `k_im b_n`).
    pub const COLUMNS: [&'static str; 9] = [
        "tau",
        "q1",
        "q2",
        "q3",
        "dq1",
        "dq2",
        "dq3",
        "mesh_force1",
        "mesh_force2",
    ];
}

/// Receiver of the time history of a measurement window, one row per step
/// (a [`History`] keeps them; a writer can stream them out).
pub trait HistorySink {
    /// One row `[tau, q1, q2, q3, q1', q2', q3', w1, w2]` ([`History::COLUMNS`]).
    fn row(&mut self, row: &[f64; 9]);
}

impl HistorySink for History {
    fn row(&mut self, row: &[f64; 9]) {
        self.rows.push(*row);
    }
}

/// Resolved step and window sizes of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Steps per `Tp`.
    pub n_p: u32,
    /// `Tp` per system period.
    pub sys_tp: u32,
    /// Step size in tau.
    pub h: f64,
    /// Slowest decay rate of the linearised mean system (per unit tau).
    pub sigma: f64,
}

impl Plan {
    /// Resolve the step for `omega1`. The automatic rule never exceeds
    /// [`super::budget::MAX_STEPS_PER_PERIOD`]: a design whose physics needs
    /// more is an input error naming the speed and the inputs behind it.
    pub fn new(train: &GearTrain, omega1: f64, settings: &SimSettings) -> Result<Plan> {
        Self::with_modal(train, &train.coefficients().modal(), omega1, settings)
    }

    /// [`Plan::new`] with the train's modal facts already computed.
    pub fn with_modal(
        train: &GearTrain,
        modal: &crate::model::Modal,
        omega1: f64,
        settings: &SimSettings,
    ) -> Result<Plan> {
        if !(omega1.is_finite() && omega1 > 0.0 && omega1 <= MAX_OMEGA1) {
            return Err(Error::invalid("omega1", omega1, "a number in (0, 100]"));
        }
        let n_p = match settings.steps_per_period {
            StepsPerPeriod::Fixed(n) => n,
            StepsPerPeriod::Auto => {
                let need = (50.0 * modal.max_natural_frequency / omega1).ceil();
                if !need.is_finite() || need > super::budget::MAX_STEPS_PER_PERIOD as f64 {
                    return Err(super::budget::auto_steps_error(
                        train,
                        omega1,
                        modal.max_natural_frequency,
                        need,
                    ));
                }
                (need as u32).max(200)
            }
        };
        if n_p < 4 {
            return Err(Error::invalid("steps_per_period", n_p, "an integer >= 4"));
        }
        let sys_tp = train.phasing().system_period_mesh_cycles;
        Ok(Plan {
            n_p,
            sys_tp,
            h: 2.0 * PI / (omega1 * n_p as f64),
            sigma: modal.slowest_decay_rate,
        })
    }

    /// Round `tp` mesh periods up to whole system periods.
    pub fn whole_systems(&self, tp: u64) -> u64 {
        tp.div_ceil(self.sys_tp as u64) * self.sys_tp as u64
    }
}

/// The stage-1 grids of an excitation table: the stiffness shape and
/// `cos(2 pi psi1)` at the half steps of one mesh period. They depend only on
/// the stage-1 shape and the plan's steps per mesh period, so the phasings of
/// one speed (and trains that differ only in `e1`, `e2`) share them.
pub(crate) struct Stage1Grid {
    /// Shape `g1(psi1)`, mean one.
    shape: Vec<f64>,
    /// `cos(2 pi psi1)`.
    cos: Vec<f64>,
}

impl Stage1Grid {
    /// The grids of `train` (stage-1 shape) for `plan`.
    pub(crate) fn new(train: &GearTrain, plan: &Plan) -> Self {
        let half_steps = 2 * plan.n_p as usize;
        Stage1Grid {
            shape: train.shapes[0].eval_grid(half_steps, 0.0),
            cos: cos_grid(half_steps, 0.0),
        }
    }
}

/// Excitation table over one system period, at every half step:
/// `[kap1, F1 + e1 Omega1^2 cos(2 pi psi1), kap2, F2 + e2 Omega2^2 cos(2 pi psi2)]`.
pub(crate) fn excitation_table(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    plan: &Plan,
) -> Vec<Excitation> {
    let mut out = Vec::with_capacity(2 * plan.n_p as usize * plan.sys_tp as usize);
    excitation_rows(
        train,
        omega1,
        phi2,
        plan,
        &Stage1Grid::new(train, plan),
        |_, row| out.push(row),
    );
    out
}

/// The rows of [`excitation_table`] in order, handed to `sink(j, row)`, with
/// the stage-1 grids `s1` of `Stage1Grid::new(train, plan)` (same values,
/// computed once for many phasings).
pub(crate) fn excitation_rows(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    plan: &Plan,
    s1: &Stage1Grid,
    mut sink: impl FnMut(usize, Excitation),
) {
    let c = train.coefficients();
    let [_z1, z2, z3, _z4] = train.teeth.map(|z| z as u64);
    let half_steps = 2 * plan.n_p as u64;
    let len = half_steps * plan.sys_tp as u64;
    let p = &train.params;
    let omega2 = train.omega2(omega1);
    let (e1, e2) = (p.e1 * omega1 * omega1, p.e2 * omega2 * omega2);
    // Stage 1 repeats every mesh period: one value per half step of Tp.
    debug_assert_eq!(s1.shape.len(), half_steps as usize);
    let stage1: Vec<[f64; 2]> = s1
        .cos
        .iter()
        .zip(&s1.shape)
        .map(|(c, g)| [*g, p.f1 + e1 * c])
        .collect();
    // psi1 = j / (2 N_p) exactly; psi2 = psi1 z3 / z2 - phi2 takes the
    // values k d / M - phi2, M = 2 N_p z2, d = gcd(z3, M): reduced with
    // integer arithmetic so the table is exact to rounding, and evaluated
    // once per distinct value.
    let big_m = half_steps * z2;
    let d = crate::phasing::gcd(z3, big_m);
    let m2 = (big_m / d) as usize;
    let g2 = train.shapes[1].eval_grid(m2, phi2);
    let stage2: Vec<[f64; 2]> = cos_grid(m2, phi2)
        .into_iter()
        .zip(&g2)
        .map(|(c, g)| [*g, p.f2 + e2 * c])
        .collect();
    let curves = train.curves.as_ref().map(|cv| {
        let k1: Vec<f64> = (0..half_steps)
            .map(|j| cv[0].eval(j as f64 / half_steps as f64))
            .collect();
        let k2: Vec<f64> = (0..m2)
            .map(|k| cv[1].eval(k as f64 / m2 as f64 - phi2))
            .collect();
        (k1, k2)
    });
    // Row j uses stage-1 value j mod 2 N_p and stage-2 value
    // (j z3 mod M) / d = j (z3 / d) mod m2, advanced without divisions.
    let step2 = ((z3 / d) % m2 as u64) as usize;
    let (mut i1, mut i2) = (0usize, 0usize);
    for j in 0..len as usize {
        let ([g1, x1], [g2, x2]) = (stage1[i1], stage2[i2]);
        let mut row = c.excitation(g1, x1, g2, x2);
        // Forces with the curve behind the series (see GearTrain::curves).
        if let Some((k1, k2)) = &curves {
            row[6] = k1[i1];
            row[7] = k2[i2];
        }
        sink(j, row);
        i1 += 1;
        if i1 == half_steps as usize {
            i1 = 0;
        }
        i2 += step2;
        if i2 >= m2 {
            i2 -= m2;
        }
    }
}

/// `cos(2 pi (k / m - offset))` for `k = 0..m`: exact `sin_cos` every 64
/// values, a rotation in between (relative error below 1e-14).
fn cos_grid(m: usize, offset: f64) -> Vec<f64> {
    const RESEED: usize = 64;
    let (sd, cd) = (2.0 * PI / m as f64).sin_cos();
    let mut out = Vec::with_capacity(m);
    let (mut c, mut s) = (1.0, 0.0);
    for k in 0..m {
        if k % RESEED == 0 {
            (s, c) = (2.0 * PI * (k as f64 / m as f64 - offset)).sin_cos();
        }
        out.push(c);
        (c, s) = (c * cd - s * sd, s * cd + c * sd);
    }
    out
}

/// One RK4 step of eq. 10 with tabulated excitations at `t`, `t + h/2`, `t + h`.
///
/// The stage states and the update are fused multiply-adds, in this order
/// (every lane kernel performs the same operations):
/// `t = fma(h/2, k1, y)`, `fma(h/2, k2, y)`, `fma(h, k3, y)`, then
/// `y = fma(h/6, fma(2, k2 + k3, k1) + k4, y)`; the derivatives are
/// [`derivative_fused`]. Compiled into an FMA copy of the loop where the
/// CPU has FMA ([`Runner::run`]).
#[inline(always)]
fn step(
    c: &Coefficients,
    h: f64,
    y: &mut [f64; 6],
    ex0: &Excitation,
    exh: &Excitation,
    ex1: &Excitation,
) {
    let half_h = 0.5 * h;
    let k1 = derivative_fused(c, y, ex0);
    let mut t = [0.0; 6];
    for i in 0..6 {
        t[i] = half_h.mul_add(k1[i], y[i]);
    }
    let k2 = derivative_fused(c, &t, exh);
    for i in 0..6 {
        t[i] = half_h.mul_add(k2[i], y[i]);
    }
    let k3 = derivative_fused(c, &t, exh);
    for i in 0..6 {
        t[i] = h.mul_add(k3[i], y[i]);
    }
    let k4 = derivative_fused(c, &t, ex1);
    let h6 = h / 6.0;
    for i in 0..6 {
        y[i] = h6.mul_add(2.0f64.mul_add(k2[i] + k3[i], k1[i]) + k4[i], y[i]);
    }
}

pub(crate) const DIVERGENCE_LIMIT: f64 = 1e8;

pub(crate) fn check_finite(y: &[f64; 6], tau: f64, step: u64) -> Result<()> {
    if y.iter()
        .all(|v| v.is_finite() && v.abs() < DIVERGENCE_LIMIT)
    {
        Ok(())
    } else {
        Err(Error::Diverged {
            tau,
            step,
            limit: DIVERGENCE_LIMIT,
            at: None,
        })
    }
}

/// What [`Runner::run`] does after every step with the new state and the
/// excitation row at its time. A trait with an `inline(always)` method, not
/// a closure: a closure is compiled out of line, once, without the FMA copy's
/// target features (its `mul_add`s would be the runtime's software `fma`),
/// while this method is compiled into each copy of the loop.
trait StepObserver {
    /// Observe the state `y` after a step, `ex` the excitation at its time.
    fn observe(&mut self, y: &[f64; 6], ex: &Excitation);
}

/// The transient: nothing observed.
struct Unobserved;

impl StepObserver for Unobserved {
    #[inline(always)]
    fn observe(&mut self, _: &[f64; 6], _: &Excitation) {}
}

/// The measurement window: the sums of [`WindowSums`] and, when asked, the
/// time history.
struct WindowObserver<'a, 'h> {
    obs: &'a Observables,
    sums: &'a mut WindowSums,
    hist: Option<&'a mut (dyn HistorySink + 'h)>,
    /// Tau of the window's first row.
    tau0: f64,
    /// Step (tau units).
    h: f64,
    /// History rows written.
    rows: u64,
}

impl StepObserver for WindowObserver<'_, '_> {
    #[inline(always)]
    fn observe(&mut self, y: &[f64; 6], ex: &Excitation) {
        let (sums, b) = (&mut *self.sums, self.obs.backlash);
        sums.states.push(y);
        for s in 0..2 {
            sums.sep[s] += (y[s].abs() <= b[s]) as u64;
            sums.back[s] += (y[s] < -b[s]) as u64;
        }
        let w = self.obs.force(y, ex);
        sums.forces.push(&w);
        sums.dte.push(&self.obs.kinematic(y, ex));
        if let Some(hst) = self.hist.as_deref_mut() {
            self.rows += 1;
            let tau = self.tau0 + self.rows as f64 * self.h;
            hst.row(&[tau, y[0], y[1], y[2], y[3], y[4], y[5], w[0], w[1]]);
        }
    }
}

/// The fixed-step integrator of one run: table, position, state.
struct Runner<'a> {
    c: Coefficients,
    h: f64,
    table: &'a [Excitation],
    /// Half-step index into the table (even: at a full step).
    j: usize,
    steps: u64,
    y: [f64; 6],
}

impl Runner<'_> {
    /// Advance `n` steps, calling `observe.observe(y, ex)` after each with
    /// the excitation at the new time. Runs the loop compiled with FMA when
    /// the CPU has it (same results, see [`step`]).
    #[inline(always)]
    fn run(&mut self, n: u64, n_p: u64, observe: &mut impl StepObserver) -> Result<()> {
        #[cfg(target_arch = "x86_64")]
        if crate::model::fma_in_hardware() {
            // SAFETY: the CPU has FMA (checked above).
            return unsafe { self.run_fma(n, n_p, observe) };
        }
        self.run_loop(n, n_p, observe)
    }

    /// [`Runner::run_loop`] compiled with the FMA extension.
    ///
    /// # Safety
    /// The CPU must support FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    unsafe fn run_fma(&mut self, n: u64, n_p: u64, observe: &mut impl StepObserver) -> Result<()> {
        self.run_loop(n, n_p, observe)
    }

    /// The loop of [`Runner::run`].
    #[inline(always)]
    fn run_loop(&mut self, n: u64, n_p: u64, observe: &mut impl StepObserver) -> Result<()> {
        let len = self.table.len();
        for _ in 0..n {
            let j0 = self.j;
            let jh = j0 + 1;
            let mut j1 = j0 + 2;
            if j1 >= len {
                j1 -= len;
            }
            step(
                &self.c,
                self.h,
                &mut self.y,
                &self.table[j0],
                &self.table[jh],
                &self.table[j1],
            );
            self.j = j1;
            self.steps += 1;
            observe.observe(&self.y, &self.table[j1]);
            if self.steps.is_multiple_of(n_p) {
                check_finite(&self.y, self.steps as f64 * self.h, self.steps)?;
            }
        }
        Ok(())
    }
}

/// Running sums of a window, shifted by its first value `c` so the standard
/// deviation has no cancellation; the RMS follows exactly as
/// `mean(x^2) = c^2 + 2 c mean(x - c) + mean((x - c)^2)`.
pub(crate) struct Moments<const N: usize> {
    pub(crate) shift: [f64; N],
    pub(crate) sum: [f64; N],
    pub(crate) sum_sq: [f64; N],
    pub(crate) lo: [f64; N],
    pub(crate) hi: [f64; N],
}

impl<const N: usize> Moments<N> {
    fn new(shift: [f64; N]) -> Self {
        Moments {
            shift,
            sum: [0.0; N],
            sum_sq: [0.0; N],
            lo: [f64::INFINITY; N],
            hi: [f64::NEG_INFINITY; N],
        }
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // parallel arrays, one index
    fn push(&mut self, y: &[f64; N]) {
        for i in 0..N {
            let d = y[i] - self.shift[i];
            self.sum[i] += d;
            self.sum_sq[i] = d.mul_add(d, self.sum_sq[i]);
            self.lo[i] = if y[i] < self.lo[i] { y[i] } else { self.lo[i] };
            self.hi[i] = if y[i] > self.hi[i] { y[i] } else { self.hi[i] };
        }
    }

    fn rms(&self, n: f64) -> [f64; N] {
        std::array::from_fn(|i| {
            let c = self.shift[i];
            (c * c + 2.0 * c * self.sum[i] / n + self.sum_sq[i] / n)
                .max(0.0)
                .sqrt()
        })
    }

    fn mean(&self, n: f64) -> [f64; N] {
        std::array::from_fn(|i| self.shift[i] + self.sum[i] / n)
    }

    fn std_dev(&self, n: f64) -> [f64; N] {
        std::array::from_fn(|i| {
            let m = self.sum[i] / n;
            (self.sum_sq[i] / n - m * m).max(0.0).sqrt()
        })
    }
}

/// Relative distance between two Poincare points (infinity norm over the
/// larger point's infinity norm, floored at 1e-9).
fn rel_dist(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let s = a.iter().chain(b).map(|x| x.abs()).fold(1e-9, f64::max);
    d / s
}

/// Comparisons per block in the convergence test of the Poincare points.
pub(crate) const BLOCK: usize = 4;

/// Relative Poincare distances below this count as converged to rounding
/// (accumulated round-off of thousands of steps sits around 1e-13..1e-12).
const ROUNDING_FLOOR: f64 = 1e-12;

/// Estimated remaining relative error of the newest Poincare point, for
/// the smallest period `p <= max_p` that fits, or infinity when none does.
/// With `d_k` the distance between points `k` and `k - p`, the newest block
/// of [`BLOCK`] distances must not exceed the block before it (the points
/// contract; blocks rather than single steps because the slow modes are
/// oscillatory, so single distances need not shrink monotonically). With
/// the linear contraction `rho = exp(-sigma p T_sys)` per `p` system
/// periods, the distance to the limit is then at most `max(block) / (1 - rho)`.
///
/// `stride` is the number of points per system period: 1 for one point per
/// system period; `T_sys / Tp` for one point per mesh period, where point
/// `k` is compared with point `k - p stride`, the same phase `p` system
/// periods earlier (the same bound holds phase by phase), so the test can
/// decide after about one system period plus `2 BLOCK` mesh periods
/// instead of `2 BLOCK + p` system periods.
#[cfg(test)]
pub(crate) fn residual(
    points: &[[f64; 6]],
    max_p: usize,
    rho_per_sys: f64,
    stride: usize,
) -> (f64, usize) {
    let n = points.len();
    let mut best = (f64::INFINITY, 0);
    for p in 1..=max_p {
        let lag = p * stride;
        if n < 2 * BLOCK + lag {
            break;
        }
        let block = |end: usize| {
            (end - BLOCK..end)
                .map(|k| rel_dist(&points[k], &points[k - lag]))
                .fold(0.0, f64::max)
        };
        let recent = block(n);
        let older = block(n - BLOCK);
        let rho = rho_per_sys.powi(p as i32);
        // Shrinking (by more than 0.1 % per block, which rejects a steady
        // drift), or already at rounding level.
        if (recent <= 0.999 * older || recent <= ROUNDING_FLOOR) && rho < 1.0 {
            let r = recent / (1.0 - rho);
            if r < best.0 {
                best = (r, p);
            }
        }
    }
    best
}

/// [`residual`] kept up to date as points arrive: each new point's
/// distance to the point one lag earlier is computed once per lag and
/// kept for the two blocks the test reads, instead of recomputing
/// `2 BLOCK` distances per lag over the whole window at every point. The
/// values are the same distances in the same order, so the result is
/// bit-identical to [`residual`] over the last `2 BLOCK + max_p stride`
/// points (asserted by a unit test).
pub(crate) struct ResidualTracker {
    max_p: usize,
    stride: usize,
    rho: f64,
    /// Ring of the newest `cap` points.
    points: Vec<[f64; 6]>,
    cap: usize,
    /// Points pushed so far.
    total: usize,
    /// Per lag `p`: ring of the newest `2 BLOCK` distances, indexed by the
    /// newer point's count modulo `2 BLOCK`.
    dist: Vec<[f64; 2 * BLOCK]>,
}

impl ResidualTracker {
    /// An empty tracker for periods up to `max_p`, `stride` points per
    /// system period and contraction `rho_per_sys` per system period.
    pub(crate) fn new(max_p: usize, rho_per_sys: f64, stride: usize) -> Self {
        let cap = 2 * BLOCK + max_p * stride + 1;
        ResidualTracker {
            max_p,
            stride,
            rho: rho_per_sys,
            points: Vec::with_capacity(cap),
            cap,
            total: 0,
            dist: vec![[0.0; 2 * BLOCK]; max_p],
        }
    }

    /// Add the newest point. `distances: false` skips its distances, for a
    /// point whose distances no later [`ResidualTracker::residual`] reads
    /// (one more than `2 BLOCK` points before the last evaluation).
    pub(crate) fn push(&mut self, y: &[f64; 6], distances: bool) {
        let k = self.total;
        for p in (1..=self.max_p).take_while(|_| distances) {
            let lag = p * self.stride;
            if k < lag {
                break;
            }
            let old = &self.points[(k - lag) % self.cap];
            self.dist[p - 1][k % (2 * BLOCK)] = rel_dist(y, old);
        }
        if self.points.len() < self.cap {
            self.points.push(*y);
        } else {
            self.points[k % self.cap] = *y;
        }
        self.total += 1;
    }

    /// [`residual`] of the points so far.
    pub(crate) fn residual(&self) -> (f64, usize) {
        let n = self.total;
        let mut best = (f64::INFINITY, 0);
        for p in 1..=self.max_p {
            let lag = p * self.stride;
            if n < 2 * BLOCK + lag {
                break;
            }
            let d = &self.dist[p - 1];
            let block = |end: usize| {
                (end - BLOCK..end)
                    .map(|k| d[k % (2 * BLOCK)])
                    .fold(0.0, f64::max)
            };
            let recent = block(n);
            let older = block(n - BLOCK);
            let rho = self.rho.powi(p as i32);
            if (recent <= 0.999 * older || recent <= ROUNDING_FLOOR) && rho < 1.0 {
                let r = recent / (1.0 - rho);
                if r < best.0 {
                    best = (r, p);
                }
            }
        }
        best
    }
}

/// Period label from the Poincare points of the window.
fn period_of(points: &[[f64; 6]], tol: f64, max_p: u32) -> Period {
    let n = points.len();
    let max_checkable = (n.saturating_sub(1) / 2).max(if n >= 2 { 1 } else { 0 });
    for p in 1..=(max_p as usize).min(max_checkable) {
        if (p..n).all(|k| rel_dist(&points[k], &points[k - p]) <= tol) {
            return Period::Periodic(p as u32);
        }
    }
    if max_checkable >= max_p as usize {
        Period::Aperiodic
    } else {
        Period::Undetermined
    }
}

/// RK4 steps taken by [`simulate`] and the lane path in this process (all threads).
static RK4_STEPS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// RK4 steps (transient and window) taken by [`simulate`] in this process
/// so far, over all threads: one relaxed atomic add per simulation. The
/// difference across a run is the run's real step count when nothing else
/// simulates meanwhile (how the command line reports the actual work
/// against its estimate).
pub fn rk4_steps_taken() -> u64 {
    RK4_STEPS.load(std::sync::atomic::Ordering::Relaxed)
}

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
}

impl Schedule {
    /// `Tp` per system period.
    pub(crate) fn sys_tp(&self) -> u64 {
        self.sys_tp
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
        }
    }
}

/// The transient of one run: its Poincare points and convergence estimate.
pub(crate) struct TransientState {
    points: ResidualTracker,
    res: f64,
    res_p: usize,
    done_tp: u64,
}

impl TransientState {
    /// A transient starting from `y0`.
    pub(crate) fn new(s: &Schedule, y0: &[f64; 6]) -> Self {
        let mut points = ResidualTracker::new(s.max_p, s.rho, s.stride);
        points.push(y0, true);
        TransientState {
            points,
            res: f64::INFINITY,
            res_p: 0,
            done_tp: 0,
        }
    }

    /// Whether another chunk of [`Schedule::chunk_steps`] is to be run.
    pub(crate) fn wants_more(&self, s: &Schedule) -> bool {
        if self.done_tp >= s.cap_tp {
            return false;
        }
        let whole = self.done_tp.is_multiple_of(s.sys_tp);
        if whole && self.done_tp >= s.target_tp && !self.res.is_finite() {
            return false;
        }
        !(whole && s.auto && self.res <= s.tol)
    }

    /// Record the state `y` at the end of a chunk. A fixed transient never
    /// stops on its residual, so only its final residual is evaluated.
    pub(crate) fn push(&mut self, s: &Schedule, y: &[f64; 6]) {
        self.done_tp += s.chunk_tp;
        // A fixed transient evaluates its residual once, at its end, on the
        // distances of its last 2 BLOCK points only.
        let left = (s.cap_tp - self.done_tp.min(s.cap_tp)) / s.chunk_tp;
        self.points.push(y, s.auto || left < 2 * BLOCK as u64);
        if s.auto || self.done_tp >= s.cap_tp {
            (self.res, self.res_p) = self.points.residual();
        }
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

/// The step plan and the excitation table that [`simulate`] integrates at
/// `(omega1, phi2)` (one [`Excitation`] row per half step over one system
/// period, row `2 k` at step `k`), for baselines outside the crate such as
/// the plain C loop of `benches/c/`.
///
/// # Errors
/// As [`simulate`]: `phi2` outside `[0, 1)`, an invalid `omega1` or step.
pub fn run_table(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    settings: &SimSettings,
) -> Result<(Plan, Vec<Excitation>)> {
    if !(phi2.is_finite() && (0.0..1.0).contains(&phi2)) {
        return Err(Error::invalid("phi2", phi2, "a number in [0, 1)"));
    }
    let plan = Plan::new(train, omega1, settings)?;
    let table = excitation_table(train, omega1, phi2, &plan);
    Ok((plan, table))
}

/// Simulate `train` at `(omega1, phi2)` from state `y0` (tau = 0) and return
/// the steady-state measures. `history`, when given, receives every step of
/// the measurement window. A divergence error ([`Error::Diverged`]) names
/// `omega1`, `phi2` and `y0`.
pub fn simulate(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    settings: &SimSettings,
    y0: &[f64; 6],
    history: Option<&mut dyn HistorySink>,
) -> Result<Response> {
    simulate_here(train, omega1, phi2, settings, y0, history)
        .map_err(|e| locate(e, train, omega1, phi2, settings, y0))
}

/// `e` with the simulation it came from ([`Error::at_point`]): a
/// divergence is run again from `y0` with a finer step, at least twice the
/// steps per mesh period and at least the automatic rule's 50 steps per
/// period of the fastest natural mode (MODEL.md section 5), and the error
/// says whether that diverged too (the model's response) or stayed bounded
/// (the step's fault); not run when the start state is already outside
/// the bound or the rule would ask for more than
/// [`super::budget::MAX_STEPS_PER_PERIOD`]. Every other error is returned
/// unchanged. Used by the scalar and the lane path alike.
pub(crate) fn locate(
    e: Error,
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    settings: &SimSettings,
    y0: &[f64; 6],
) -> Error {
    if !matches!(e, Error::Diverged { at: None, .. }) {
        return e;
    }
    let inside = y0
        .iter()
        .all(|v| v.is_finite() && v.abs() < DIVERGENCE_LIMIT);
    // Steps per mesh period that resolve the fastest natural period 50
    // times, as the automatic rule.
    let resolving = (50.0 * train.coefficients().modal().max_natural_frequency / omega1).ceil();
    let max = super::budget::MAX_STEPS_PER_PERIOD;
    let repeat = match Plan::new(train, omega1, settings) {
        Ok(plan) if inside && resolving.is_finite() && resolving <= max as f64 => {
            let n = plan.n_p;
            let n2 = n.saturating_mul(2).max(resolving as u32);
            let finer = SimSettings {
                steps_per_period: StepsPerPeriod::Fixed(n2),
                ..*settings
            };
            match simulate_here(train, omega1, phi2, &finer, y0, None) {
                Err(Error::Diverged { tau, .. }) => Repeat::Diverged {
                    steps_per_period: [n, n2],
                    tau,
                },
                Ok(_) => Repeat::Bounded {
                    steps_per_period: [n, n2],
                },
                Err(_) => Repeat::NotRun,
            }
        }
        _ => Repeat::NotRun,
    };
    let rpm = train.physical.as_ref().map(|p| p.rpm_from_omega1(omega1));
    e.at_point(omega1, rpm, phi2, y0, repeat)
}

/// [`simulate`] without the operating point in a divergence error.
fn simulate_here(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    settings: &SimSettings,
    y0: &[f64; 6],
    history: Option<&mut dyn HistorySink>,
) -> Result<Response> {
    if !(phi2.is_finite() && (0.0..1.0).contains(&phi2)) {
        return Err(Error::invalid("phi2", phi2, "a number in [0, 1)"));
    }
    let plan = Plan::new(train, omega1, settings)?;
    let table = excitation_table(train, omega1, phi2, &plan);
    let n_p = plan.n_p as u64;
    let sys_steps = n_p * plan.sys_tp as u64;
    let j0 = ((2 * n_p * settings.start_offset_tp) % table.len() as u64) as usize;
    let mut r = Runner {
        c: train.coefficients(),
        h: plan.h,
        table: &table,
        j: j0,
        steps: 0,
        y: *y0,
    };

    // Transient, one chunk (a system period, or a mesh period with a
    // stride) at a time, with Poincare points.
    let schedule = Schedule::new(&plan, settings, omega1);
    let mut tr = TransientState::new(&schedule, &r.y);
    while tr.wants_more(&schedule) {
        r.run(schedule.chunk_steps, n_p, &mut Unobserved)?;
        tr.push(&schedule, &r.y);
    }
    let transient = tr.report(&schedule);
    let measure_tp = tr.measure_tp(&schedule);

    // Measurement window.
    let obs = Observables::new(train, omega1);
    let mut sums = WindowSums::new(&obs, &r.y, &table[r.j]);
    let mut poincare = Vec::with_capacity((measure_tp / plan.sys_tp as u64 + 1) as usize);
    poincare.push(r.y);
    let tau0 = (settings.start_offset_tp * n_p + r.steps) as f64 * plan.h;
    let mut window = WindowObserver {
        obs: &obs,
        sums: &mut sums,
        hist: history,
        tau0,
        h: plan.h,
        rows: 0,
    };
    for _ in 0..measure_tp / plan.sys_tp as u64 {
        r.run(sys_steps, n_p, &mut window)?;
        poincare.push(r.y);
    }
    let end = WindowEnd {
        transient,
        measure_tp,
        sums,
        poincare,
        final_state: r.y,
        steps: r.steps,
    };
    response_of(train, omega1, phi2, &plan, settings, end)
}

/// Per-step observables of the measurement window, shared by the scalar and
/// the lane path so both evaluate the same expressions.
pub(crate) struct Observables {
    /// Half backlash per stage (units `b_n`).
    pub(crate) backlash: [f64; 2],
    /// `c_ii / k_ii`, the damping part of the mesh force per unit velocity.
    pub(crate) dw: [f64; 2],
    /// Static loads `[F1, F2]`.
    pub(crate) load: [f64; 2],
    /// `[Omega1^2, Omega2^2]`.
    pub(crate) omega_sq: [f64; 2],
}

impl Observables {
    pub(crate) fn new(train: &GearTrain, omega1: f64) -> Self {
        let c = train.coefficients();
        let p = &train.params;
        Observables {
            backlash: c.backlash,
            dw: [c.c11 / c.k11, c.c22 / c.k22],
            load: [p.f1, p.f2],
            omega_sq: [omega1 * omega1, train.omega2(omega1).powi(2)],
        }
    }

    /// Dimensionless mesh forces `kap_i f(q_i) + (c_ii / k_ii) q_i'`.
    #[inline(always)]
    pub(crate) fn force(&self, y: &[f64; 6], ex: &Excitation) -> [f64; 2] {
        let b = self.backlash;
        [
            ex[6] * crate::model::backlash(y[0], b[0]) + self.dw[0] * y[3],
            ex[7] * crate::model::backlash(y[1], b[1]) + self.dw[1] * y[4],
        ]
    }

    /// Kinematic DTE `q_i + e_i cos(2 pi psi_i)`, the imposed error taken
    /// from the table's load-plus-error column `x_i = F_i + e_i Omega_i^2 cos(2 pi psi_i)`.
    #[inline(always)]
    pub(crate) fn kinematic(&self, y: &[f64; 6], ex: &Excitation) -> [f64; 2] {
        let e = self.imposed(ex);
        [y[0] + e[0], y[1] + e[1]]
    }

    /// The imposed error `e_i cos(2 pi psi_i) = (x_i - F_i) / Omega_i^2` of
    /// the excitation row `ex` (the part of [`Self::kinematic`] that does
    /// not depend on the state; the lane kernels tabulate it per row).
    #[inline(always)]
    pub(crate) fn imposed(&self, ex: &Excitation) -> [f64; 2] {
        [
            (ex[2] - self.load[0]) / self.omega_sq[0],
            (ex[5] - self.load[1]) / self.omega_sq[1],
        ]
    }
}

/// Running sums of one measurement window.
pub(crate) struct WindowSums {
    pub(crate) states: Moments<6>,
    /// Steps with tooth separation, per stage.
    pub(crate) sep: [u64; 2],
    /// Steps with back-side contact, per stage.
    pub(crate) back: [u64; 2],
    pub(crate) forces: Moments<2>,
    pub(crate) dte: Moments<2>,
}

impl WindowSums {
    /// Empty sums shifted by the window's first state `y` (excitation `ex`).
    pub(crate) fn new(obs: &Observables, y: &[f64; 6], ex: &Excitation) -> Self {
        WindowSums {
            states: Moments::new(*y),
            sep: [0; 2],
            back: [0; 2],
            forces: Moments::new(obs.force(y, ex)),
            dte: Moments::new(obs.kinematic(y, ex)),
        }
    }
}

/// Everything a finished run hands to [`response_of`].
pub(crate) struct WindowEnd {
    pub(crate) transient: TransientReport,
    /// Window length in `Tp`.
    pub(crate) measure_tp: u64,
    pub(crate) sums: WindowSums,
    pub(crate) poincare: Vec<[f64; 6]>,
    pub(crate) final_state: [f64; 6],
    /// Steps integrated (transient and window).
    pub(crate) steps: u64,
}

/// The response of a finished run, or the divergence its RMS reveals.
pub(crate) fn response_of(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    plan: &Plan,
    settings: &SimSettings,
    end: WindowEnd,
) -> Result<Response> {
    let WindowEnd {
        transient,
        measure_tp,
        sums,
        poincare,
        final_state,
        steps,
    } = end;
    // Every simulation, scalar or in a lane, ends here: count its steps.
    RK4_STEPS.fetch_add(steps, std::sync::atomic::Ordering::Relaxed);
    let WindowSums {
        states,
        sep,
        back,
        forces,
        dte,
    } = sums;
    let total = measure_tp * plan.n_p as u64;
    let n = total as f64;
    let rms = states.rms(n);
    if !rms.iter().all(|v| v.is_finite()) {
        return Err(Error::Diverged {
            tau: steps as f64 * plan.h,
            step: steps,
            limit: DIVERGENCE_LIMIT,
            at: None,
        });
    }
    Ok(Response {
        omega1,
        phi2,
        phasing_range: train.phasing().phasing_range,
        steps_per_period: plan.n_p,
        system_period_tp: plan.sys_tp,
        transient,
        measure_periods: measure_tp,
        rms: Dofs::from(rms),
        mean: Dofs::from(states.mean(n)),
        std_dev: Dofs::from(states.std_dev(n)),
        peak_to_peak: Dofs::from(std::array::from_fn(|i| states.hi[i] - states.lo[i])),
        separation_fraction: sep.map(|s| s as f64 / n),
        backside_fraction: back.map(|s| s as f64 / n),
        mesh_force_rms: forces.rms(n),
        mesh_force_mean: forces.mean(n),
        mesh_force_std_dev: forces.std_dev(n),
        mesh_force_max: forces.hi,
        dte_std_dev: dte.std_dev(n),
        dte_peak_to_peak: std::array::from_fn(|i| dte.hi[i] - dte.lo[i]),
        period: period_of(&poincare, settings.period_tol, settings.max_period),
        poincare,
        final_state,
    })
}

/// Which integrator the reference path uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// Generic RK4 with the series evaluated from the time at every stage.
    Rk4,
    /// Adaptive Dormand-Prince 5(4) at the given settings, sampled at the
    /// same step times as RK4.
    DoPri(DoPriSettings),
}

/// Fixed run lengths of a reference run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Windows {
    /// Steps per `Tp` (the sampling step of the RMS).
    pub n_p: u32,
    /// Transient in `Tp`, rounded up to whole system periods.
    pub transient_tp: u64,
    /// Measurement window in `Tp`, rounded up to whole system periods.
    pub measure_tp: u64,
}

/// RMS of `[q1..q3']` over the window, computed through the generic
/// [`crate::solve::System`] path (no tables) with fixed lengths, sampled
/// after every `h = Tp / n_p`. The reference for the fast path and for
/// RK4-vs-adaptive checks.
pub fn simulate_reference(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    windows: Windows,
    y0: &[f64; 6],
    method: Reference,
) -> Result<[f64; 6]> {
    let Windows {
        n_p,
        transient_tp,
        measure_tp,
    } = windows;
    let sys = train.system(omega1, phi2);
    let sys_tp = train.phasing().system_period_mesh_cycles as u64;
    let round = |tp: u64| tp.div_ceil(sys_tp) * sys_tp;
    let n_tr = round(transient_tp) * n_p as u64;
    let n_me = round(measure_tp) * n_p as u64;
    let h = 2.0 * PI / (omega1 * n_p as f64);
    let mut y = *y0;
    let mut sum2 = [0.0; 6];
    let mut dopri = match method {
        Reference::DoPri(s) => Some(DoPri::new(DoPriSettings {
            h_max: h,
            h_init: h.min(s.h_init),
            ..s
        })?),
        Reference::Rk4 => None,
    };
    for k in 0..n_tr + n_me {
        let t = k as f64 * h;
        match dopri.as_mut() {
            Some(d) => d.advance(&sys, t, (k + 1) as f64 * h, &mut y)?,
            None => rk4_step(&sys, t, h, &mut y),
        }
        if k >= n_tr {
            for i in 0..6 {
                sum2[i] += y[i] * y[i];
            }
        }
    }
    Ok(sum2.map(|s| (s / n_me as f64).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq(n: usize, f: impl Fn(usize) -> f64) -> Vec<[f64; 6]> {
        (0..n).map(|k| [f(k), 1.0, 2.0, 0.0, 0.0, 0.0]).collect()
    }

    #[test]
    fn period_labels_of_synthetic_sections() {
        assert_eq!(period_of(&seq(26, |_| 1.5), 1e-5, 8), Period::Periodic(1));
        assert_eq!(
            period_of(&seq(26, |k| [1.0, 2.0][k % 2]), 1e-5, 8),
            Period::Periodic(2)
        );
        assert_eq!(
            period_of(&seq(26, |k| [1.0, 2.0, 1.5, 3.0][k % 4]), 1e-5, 8),
            Period::Periodic(4)
        );
        assert_eq!(
            period_of(&seq(26, |k| [1.0, 2.0, 3.0][k % 3]), 1e-5, 8),
            Period::Periodic(3)
        );
        // Logistic map at r = 4: chaotic, no period up to 8.
        let mut x = 0.3;
        let chaotic: Vec<[f64; 6]> = (0..40)
            .map(|_| {
                x = 4.0 * x * (1.0 - x);
                [x, 1.0, 2.0, 0.0, 0.0, 0.0]
            })
            .collect();
        assert_eq!(period_of(&chaotic, 1e-5, 8), Period::Aperiodic);
        // Too short a window to rule out periods up to 8.
        assert_eq!(period_of(&chaotic[..6], 1e-5, 8), Period::Undetermined);
    }

    #[test]
    fn kinematic_dte_is_the_imposed_error_in_the_quasi_static_limit() {
        // Constant stiffness, full contact, a speed far below every natural
        // frequency: the mesh deflection stays at its static value, so the
        // kinematic DTE u + e(t) is the imposed error e cos(2 pi psi), whose
        // standard deviation is e / sqrt(2); the deflection hardly moves.
        let mut t = crate::model::GearTrain::paper(40, 20, 0.08);
        t.shapes = [
            crate::stiffness::FourierShape::constant(),
            crate::stiffness::FourierShape::constant(),
        ];
        t.params.f1 = 3.0;
        t.params.f2 = 3.0;
        let s = SimSettings {
            steps_per_period: StepsPerPeriod::Auto,
            measure_periods: 4,
            ..SimSettings::default()
        };
        let r = simulate(&t, 0.02, 0.1, &s, &[0.0; 6], None).unwrap();
        for (st, e) in [(0, t.params.e1), (1, t.params.e2)] {
            let want = e / 2f64.sqrt();
            assert!(
                (r.dte_std_dev[st] / want - 1.0).abs() < 2e-3,
                "stage {}: {} vs {want}",
                st + 1,
                r.dte_std_dev[st]
            );
            assert!(r.separation_fraction[st] == 0.0);
        }
        assert!(r.std_dev.q1 < 1e-2 * r.dte_std_dev[0], "{:?}", r.std_dev);
    }

    #[test]
    fn cosine_grid_matches_the_direct_values() {
        for (m, offset) in [(1, 0.0), (400, 0.0), (48_001, 0.3137), (97, -0.2)] {
            let g = cos_grid(m, offset);
            assert_eq!(g.len(), m);
            for (k, c) in g.iter().enumerate() {
                let direct = (2.0 * PI * (k as f64 / m as f64 - offset)).cos();
                assert!((c - direct).abs() < 1e-13, "m {m} k {k}: {c} vs {direct}");
            }
        }
    }

    #[test]
    fn the_tracker_equals_the_residual_of_the_window() {
        // Oscillating, contracting, growing and stalling sequences, with
        // NaN, for strides 1 and 3 and periods 1 to 8.
        let mut x = 0.37_f64;
        let mut next = || {
            x = (x * 3.9 * (1.0 - x)).clamp(1e-9, 1.0 - 1e-9);
            x
        };
        let mut finite = 0;
        for (stride, max_p) in [(1, 8), (3, 8), (1, 1), (5, 3)] {
            let keep = 2 * BLOCK + max_p * stride;
            let mut t = ResidualTracker::new(max_p, 0.7, stride);
            let mut window = std::collections::VecDeque::new();
            for k in 0..200 {
                let scale = if k < 80 {
                    0.9f64.powi(k)
                } else {
                    1e-3 * k as f64
                };
                let mut y = [0.0; 6];
                for (i, v) in y.iter_mut().enumerate() {
                    *v = 1.0 + scale * (next() - 0.5) * (i + 1) as f64;
                }
                if k == 150 {
                    y[2] = f64::NAN;
                }
                t.push(&y, true);
                window.push_back(y);
                if window.len() > keep {
                    window.pop_front();
                }
                let want = residual(window.make_contiguous(), max_p, 0.7, stride);
                let got = t.residual();
                finite += usize::from(got.0.is_finite());
                assert_eq!(
                    (got.0.to_bits(), got.1),
                    (want.0.to_bits(), want.1),
                    "k {k} stride {stride}"
                );
            }
        }
        // Both outcomes occur (else the comparison shows little).
        assert!(finite > 50 && finite < 700, "{finite} finite of 800");
    }

    #[test]
    fn residual_of_a_geometric_approach() {
        // Points approach 1 as 1 + 0.5^k: contraction 0.5 per system period.
        let pts = seq(20, |k| 1.0 + 0.5f64.powi(k as i32));
        let (r, p) = residual(&pts, 4, 0.5, 1);
        assert_eq!(p, 1);
        // True distance of the newest point to the limit, relative to the
        // point's size (2). The estimate is safe and conservative by at most
        // rho^-(BLOCK - 1) (block maximum) times 2 (the 1 / (1 - rho) bound).
        let truth = 0.5f64.powi(19) / 2.0;
        assert!(
            r >= truth && r <= 2.0 * 0.5f64.powi(-(BLOCK as i32 - 1)) * truth,
            "{r:e} vs {truth:e}"
        );
        // Growing distances are not trusted.
        let away = seq(20, |k| 1.0 + 0.01 * k as f64);
        assert!(residual(&away, 4, 0.5, 1).0.is_infinite());
    }
}

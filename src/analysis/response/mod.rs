//! One steady-state simulation at `(Omega1, phi2)` with fixed-step RK4.
//!
//! Fast path: with `h = Tp / N_p` every RK4 stage time is a multiple of
//! `h / 2`, so the stiffness shapes and excitations of both stages repeat
//! after `2 N_p z2 / gcd(z2, z3)` half steps (one system period). They are
//! tabulated once per run (`table`) and the inner loop (`stepper`) does
//! no trigonometry, no allocation and no dynamic dispatch.
//! [`simulate_reference`] integrates the same problem through the generic
//! [`crate::solve::System`] path as the reference that the fast path must
//! match.
//!
//! One idea per file, each used by the scalar run here and by the lane
//! integrator ([`super::lanes`]) alike: the step plan (`plan`), the
//! excitation table (`table`), the RK4 step and its loop (`stepper`),
//! the transient schedule (`transient`) and its convergence test and
//! period label (`convergence`), the window's observables and sums
//! (`window`), the repetition of a divergence with a finer step
//! (`divergence`) and the reference path (`reference`).

mod accel;
mod convergence;
mod divergence;
pub(crate) mod orders;
mod plan;
mod reference;
mod stepper;
mod table;
mod transient;
mod window;

pub(crate) use divergence::locate;
pub(crate) use orders::check_orders;
pub use orders::{DB_FLOOR, OrderAmplitude, db};
pub use plan::Plan;
pub use reference::{Reference, Windows, simulate_reference};
pub(crate) use stepper::check_finite;
pub(crate) use table::Tabulated;
pub(crate) use transient::{Schedule, TransientState};
pub(crate) use window::{Moments, Observables, WindowEnd, WindowSums, order_rows, response_of};

use crate::error::{Error, Result};
use crate::model::pieces::{LawKind, PieceRow};
use crate::model::{Excitation, GearTrain};
use crate::settings::SimSettings;
use serde::Serialize;
use stepper::{Runner, Unobserved};
use window::WindowObserver;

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

impl From<[f64; 6]> for Dofs {
    /// The six coordinates in state order `[q1, q2, q3, q1', q2', q3']`.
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
}

impl Dofs {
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
#[non_exhaustive]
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
    /// Amplitudes of the mesh orders `1..=SimSettings::orders` of both
    /// stages, stage 1 first (empty when no orders are measured).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub orders: Vec<OrderAmplitude>,
    /// Input torque T1 of this speed, N m: only for a design with a torque
    /// curve (omitted otherwise, so constant-torque outputs are unchanged).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_torque_nm: Option<f64>,
    /// Poincare points (one per system period) over the window, start included.
    #[serde(skip)]
    pub poincare: Vec<[f64; 6]>,
    /// State at the end of the window (for continuation).
    pub final_state: [f64; 6],
}

/// Optional time history of the measurement window.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct History {
    /// Rows `[tau, q1, q2, q3, q1', q2', q3', w1, w2, dte1, dte2]`, one per
    /// step ([`History::COLUMNS`]).
    pub rows: Vec<[f64; HISTORY_COLUMNS]>,
}

impl History {
    /// Column names of [`History::rows`]: the states (units `b_n`, per unit
    /// tau), the mesh forces (units `k_im b_n`) and the kinematic dynamic
    /// transmission errors `q_i + e_i cos(2 pi psi_i)` (units `b_n`).
    pub const COLUMNS: [&'static str; HISTORY_COLUMNS] = [
        "tau",
        "q1",
        "q2",
        "q3",
        "dq1",
        "dq2",
        "dq3",
        "mesh_force1",
        "mesh_force2",
        "dte1",
        "dte2",
    ];
}

/// Numbers in one row of a [`History`].
pub const HISTORY_COLUMNS: usize = 11;

/// Receiver of the time history of a measurement window, one row per step
/// (a [`History`] keeps them; a writer can stream them out).
pub trait HistorySink {
    /// One row `[tau, q1, q2, q3, q1', q2', q3', w1, w2, dte1, dte2]`
    /// ([`History::COLUMNS`]).
    fn row(&mut self, row: &[f64; HISTORY_COLUMNS]);
}

impl HistorySink for History {
    fn row(&mut self, row: &[f64; HISTORY_COLUMNS]) {
        self.rows.push(*row);
    }
}

/// RK4 steps taken by [`simulate`] and the lane path in this process (all threads).
pub(super) static RK4_STEPS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// RK4 steps (transient and window) taken by [`simulate`] in this process
/// so far, over all threads: one relaxed atomic add per simulation. The
/// difference across a run is the run's real step count when nothing else
/// simulates meanwhile (how the command line reports the actual work
/// against its estimate).
pub fn rk4_steps_taken() -> u64 {
    RK4_STEPS.load(std::sync::atomic::Ordering::Relaxed)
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
    let train = &*train.at_omega1(omega1)?;
    let plan = Plan::new(train, omega1, settings)?;
    let table = Excitation::table(train, omega1, phi2, &plan);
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

/// [`simulate`] without the operating point in a divergence error.
pub(super) fn simulate_here(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    settings: &SimSettings,
    y0: &[f64; 6],
    history: Option<&mut dyn HistorySink>,
) -> Result<Response> {
    // A torque curve: the train at this speed's torque (itself otherwise).
    let train = &*train.at_omega1(omega1)?;
    match train.law_kind() {
        LawKind::Smooth => simulate_law::<Excitation>(train, omega1, phi2, settings, y0, history),
        LawKind::Pieces21 => {
            simulate_law::<PieceRow<2, 1>>(train, omega1, phi2, settings, y0, history)
        }
        LawKind::Pieces42 => {
            simulate_law::<PieceRow<4, 2>>(train, omega1, phi2, settings, y0, history)
        }
    }
}

/// [`simulate_here`] with the rows of law `R` (the train's).
fn simulate_law<R: Tabulated>(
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
    let table = R::table(train, omega1, phi2, &plan);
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
        if let Some(x) = tr.push(&schedule, &r.y) {
            r.y = x;
        }
    }
    let transient = tr.report(&schedule);
    let measure_tp = tr.measure_tp(&schedule);

    // Measurement window.
    let obs = Observables::new(train, omega1);
    let mut sums = WindowSums::new(&obs, &r.y, &table[r.j], order_rows(&plan, settings));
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

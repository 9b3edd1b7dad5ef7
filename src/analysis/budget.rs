//! Work estimates and budgets: every run is bounded before it starts.
//!
//! Before any integration the planners resolve each simulation's step and
//! window ([`Plan`]), so the work of a run is known up front: simulations,
//! RK4 steps, peak memory (excitation tables per thread, results held,
//! buffered output) and output bytes. [`Budget::check`] compares a [`Work`]
//! with the limits; the command line refuses a run above them (exit code 2,
//! naming the flag, the estimate and the budget) unless told to go beyond.
//!
//! The estimates use the linear estimate of the automatic transient
//! (`ln(1/tol) / sigma`, capped); a run that keeps contracting past it may
//! take up to `transient_cap_periods`, still bounded.

use super::lanes::Isa;
use super::response::Plan;
use crate::error::{Error, Result};
use crate::model::{Excitation, GearTrain, Modal};
use crate::settings::MAX_STEPS_PER_PERIOD;
use crate::settings::{SimSettings, Transient};
use serde::Serialize;

/// Measured cost of one RK4 step of the tabulated integrator on the scalar
/// path, ns, single thread (BENCHMARKS.md: 35-50 ns on the project's
/// machines). Used only to turn a step count into an approximate time: the
/// upper end of the estimate (work that runs one simulation at a time).
pub const NS_PER_STEP: f64 = 36.0;

/// Measured cost of one simulation-step in the full lane groups of `isa`,
/// ns, single thread (BENCHMARKS.md, issue 10: AVX-512F 8 lanes 6.5 ns on
/// Zen 5; AVX2 8 lanes 8.3 ns on Zen 5 and 13.8 ns on Zen 2, 4 lanes by
/// hand 8.1-9.7 ns on Zen 3; the baseline's 4 lanes 12-22 ns). The lower end of the time estimate (bulk work, all
/// in lanes); like [`NS_PER_STEP`] only for display.
pub fn ns_per_lane_step(isa: Isa) -> f64 {
    match isa {
        Isa::Avx512 => 6.5,
        Isa::Avx2 => 10.0,
        Isa::Baseline => 20.0,
    }
}

/// Default step budget of one run: 5e10 RK4 steps, about 30 minutes on one
/// core at [`NS_PER_STEP`] (the built-in `recommend --ratio 2.57` took
/// 1.89e10 steps in 113 s on two Zen 5 cores, BENCHMARKS.md).
pub const DEFAULT_MAX_STEPS: u64 = 50_000_000_000;

/// Fraction of the machine's total memory a run may plan to use.
pub const MEMORY_FRACTION: f64 = 0.5;

/// Total memory assumed when `/proc/meminfo` cannot be read, bytes (4 GiB).
pub const FALLBACK_TOTAL_MEMORY_BYTES: u64 = 4 << 30;

/// Default budget of the bytes one run writes (files and standard output
/// together), 4 GiB.
pub const DEFAULT_MAX_OUTPUT_BYTES: u64 = 4 << 30;

/// Default budget of tooth sets one enumeration may produce: 1e7, ten
/// times the built-in 2.57 +/- 1 % over 17..150 (886,051 sets), about 3 s
/// and 0.6 GB.
pub const DEFAULT_MAX_SETS: u64 = 10_000_000;

/// Total memory of the machine, bytes: `MemTotal` of `/proc/meminfo`, else
/// [`FALLBACK_TOTAL_MEMORY_BYTES`].
pub fn total_memory_bytes() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kb * 1024)
        })
        .unwrap_or(FALLBACK_TOTAL_MEMORY_BYTES)
}

/// Estimated work of a run, before it starts.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Work {
    /// Simulations (integrations of one operating point).
    pub simulations: u64,
    /// RK4 steps over all simulations: the expected count (every
    /// automatic transient ends at its linear estimate, every converged
    /// periodic response has the short window). The budget is checked on
    /// it.
    pub steps: u64,
    /// RK4 steps at most for the same simulations: every automatic
    /// transient runs to its cap (`numerics.transient_cap_periods`) and
    /// every window is the full one. Responses that do not settle
    /// (quasi-periodic, chaotic, slowly decaying) run to the cap, so a run
    /// lies between `steps` and this.
    pub steps_max: u64,
    /// Peak memory, bytes: tables of the simulations in flight, results
    /// held, buffered output.
    pub memory_bytes: u64,
    /// Bytes written to files and standard output.
    pub output_bytes: u64,
    /// Tooth sets enumerated (enumeration only, else 0).
    pub sets: u64,
}

impl Work {
    /// Approximate wall time, s, on `threads` threads at [`NS_PER_STEP`]
    /// (integration only, every step on the scalar path: the upper end).
    pub fn seconds(&self, threads: usize) -> f64 {
        self.steps as f64 * NS_PER_STEP * 1e-9 / threads.max(1) as f64
    }

    /// Approximate wall time, s, on `threads` threads if every step runs
    /// in the lanes of `isa` ([`ns_per_lane_step`]: the lower end).
    pub fn seconds_in_lanes(&self, threads: usize, isa: Isa) -> f64 {
        self.steps as f64 * ns_per_lane_step(isa) * 1e-9 / threads.max(1) as f64
    }

    /// Wall time, s, on `threads` threads of [`Work::steps_max`] on the
    /// scalar path: the most the integration can take at [`NS_PER_STEP`].
    pub fn seconds_max(&self, threads: usize) -> f64 {
        self.steps_max as f64 * NS_PER_STEP * 1e-9 / threads.max(1) as f64
    }

    /// Sum of two runs done one after the other: counts add, memory is the
    /// larger peak.
    pub fn then(self, o: Work) -> Work {
        Work {
            simulations: self.simulations.saturating_add(o.simulations),
            steps: self.steps.saturating_add(o.steps),
            steps_max: self.steps_max.saturating_add(o.steps_max),
            memory_bytes: self.memory_bytes.max(o.memory_bytes),
            output_bytes: self.output_bytes.saturating_add(o.output_bytes),
            sets: self.sets.saturating_add(o.sets),
        }
    }

    /// The work repeated `n` times one after the other.
    pub fn times(self, n: u64) -> Work {
        Work {
            simulations: self.simulations.saturating_mul(n),
            steps: self.steps.saturating_mul(n),
            steps_max: self.steps_max.saturating_mul(n),
            memory_bytes: self.memory_bytes,
            output_bytes: self.output_bytes.saturating_mul(n),
            sets: self.sets.saturating_mul(n),
        }
    }
}

/// Which limit an estimate exceeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resource {
    /// RK4 steps (time).
    Steps,
    /// Peak memory, bytes.
    Memory,
    /// Output bytes.
    Output,
    /// Tooth sets of an enumeration.
    Sets,
}

/// An estimate above its budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exceeded {
    /// The limit concerned.
    pub resource: Resource,
    /// The estimate (steps, bytes or sets).
    pub estimate: u64,
    /// The budget in the same unit.
    pub budget: u64,
}

/// Limits of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Budget {
    /// Most RK4 steps ([`DEFAULT_MAX_STEPS`]).
    pub max_steps: u64,
    /// Most planned memory, bytes ([`MEMORY_FRACTION`] of the machine).
    pub max_memory_bytes: u64,
    /// Most output bytes ([`DEFAULT_MAX_OUTPUT_BYTES`]).
    pub max_output_bytes: u64,
    /// Most enumerated tooth sets ([`DEFAULT_MAX_SETS`]).
    pub max_sets: u64,
}

impl Default for Budget {
    /// The documented defaults, with the memory of this machine.
    fn default() -> Self {
        Budget {
            max_steps: DEFAULT_MAX_STEPS,
            max_memory_bytes: (total_memory_bytes() as f64 * MEMORY_FRACTION) as u64,
            max_output_bytes: DEFAULT_MAX_OUTPUT_BYTES,
            max_sets: DEFAULT_MAX_SETS,
        }
    }
}

impl Budget {
    /// No limits (`--force`).
    pub fn unlimited() -> Self {
        Budget {
            max_steps: u64::MAX,
            max_memory_bytes: u64::MAX,
            max_output_bytes: u64::MAX,
            max_sets: u64::MAX,
        }
    }

    /// The first limit `w` exceeds (sets, memory, steps, output), if any.
    pub fn check(&self, w: &Work) -> Option<Exceeded> {
        [
            (Resource::Sets, w.sets, self.max_sets),
            (Resource::Memory, w.memory_bytes, self.max_memory_bytes),
            (Resource::Steps, w.steps, self.max_steps),
            (Resource::Output, w.output_bytes, self.max_output_bytes),
        ]
        .into_iter()
        .find(|&(_, e, b)| e > b)
        .map(|(resource, estimate, budget)| Exceeded {
            resource,
            estimate,
            budget,
        })
    }
}

/// The automatic step rule with the train's modal facts computed once
/// (a 6x6 eigenproblem), for planning many speeds.
#[derive(Debug, Clone)]
pub struct Planner<'a> {
    train: &'a GearTrain,
    modal: Modal,
}

impl<'a> Planner<'a> {
    /// Planner of `train`.
    pub fn new(train: &'a GearTrain) -> Self {
        Planner {
            train,
            modal: train.coefficients().modal(),
        }
    }

    /// The [`Plan`] of one simulation at `omega1` (as [`Plan::new`]).
    pub fn plan(&self, omega1: f64, settings: &SimSettings) -> Result<Plan> {
        Plan::with_modal(self.train, &self.modal, omega1, settings)
    }

    /// Work of one simulation at `omega1` (see [`SimWork`]).
    pub fn simulation(&self, omega1: f64, settings: &SimSettings) -> Result<SimWork> {
        let plan = self.plan(omega1, settings)?;
        Ok(SimWork::of(self.train, omega1, &plan, settings))
    }
}

/// Planned lengths and cost of one simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimWork {
    /// Steps per `Tp`.
    pub steps_per_period: u32,
    /// Transient, `Tp` (the automatic transient's linear estimate).
    pub transient_tp: u64,
    /// Measurement window, `Tp` (whole system periods; with
    /// `periodic_window` the shortened window of a converged response).
    pub measure_tp: u64,
    /// RK4 steps of transient and window.
    pub steps: u64,
    /// RK4 steps at most: the transient to its cap (an automatic one that
    /// does not converge), the longest window (the full one, or the
    /// fewest whole orbits of the longest detected period covering the
    /// short window).
    pub steps_max: u64,
    /// Peak bytes of the excitation table and its building grids.
    pub table_bytes: u64,
}

impl SimWork {
    /// The cost of [`super::simulate`] with `plan` (module doc).
    pub fn of(train: &GearTrain, omega1: f64, plan: &Plan, settings: &SimSettings) -> SimWork {
        let (transient_tp, transient_max) = match settings.transient {
            Transient::Fixed(n) => {
                let n = plan.whole_systems(n as u64);
                (n, n)
            }
            Transient::Auto => {
                let cap = plan.whole_systems(settings.transient_cap_periods as u64);
                let tp_tau = 2.0 * std::f64::consts::PI / omega1;
                let need = if plan.sigma > 0.0 {
                    ((1.0 / settings.transient_tol).ln() / plan.sigma / tp_tau).ceil()
                } else {
                    f64::INFINITY
                };
                let expected = if need < cap as f64 {
                    plan.whole_systems(need as u64).min(cap)
                } else {
                    cap
                };
                // An extrapolating transient jumps to its limit (docs/model.md
                // section 22) once its points contract.
                let expected = if settings.extrapolate_transient {
                    let schedule = crate::analysis::response::Schedule::new(plan, settings, omega1);
                    expected.min(plan.whole_systems(schedule.expected_extrapolated_tp()))
                } else {
                    expected
                };
                (expected, cap)
            }
        };
        let full = plan.whole_systems(settings.measure_periods.max(1) as u64);
        // A converged periodic response is measured over >= 10 Tp only.
        let measure_tp = if settings.periodic_window {
            plan.whole_systems(crate::settings::PERIODIC_WINDOW_MIN_TP)
                .min(full)
        } else {
            full
        };
        // A periodic window covers whole orbits: at most `max_period`
        // system periods when the orbit is longer than the full window.
        let measure_max = if settings.periodic_window {
            full.max((settings.max_period.max(1) as u64).saturating_mul(plan.sys_tp as u64))
        } else {
            full
        };
        let n_p = plan.n_p as u64;
        SimWork {
            steps_per_period: plan.n_p,
            transient_tp,
            measure_tp,
            steps: (transient_tp + measure_tp).saturating_mul(n_p),
            steps_max: transient_max
                .saturating_add(measure_max)
                .saturating_mul(n_p),
            // The window's order sums beside the table.
            table_bytes: table_bytes(train, plan).saturating_add(order_bytes(plan, settings)),
        }
    }
}

/// Bytes of the window's per-row order sums of `plan` when `settings`
/// measures mesh orders (four numbers per full step of a system period).
pub fn order_bytes(plan: &Plan, settings: &SimSettings) -> u64 {
    crate::analysis::response::order_rows(plan, settings) as u64
        * (crate::analysis::response::orders::ROW_QUANTITIES * std::mem::size_of::<f64>()) as u64
}

/// Peak bytes of building the excitation table of `plan`: the table
/// (`2 N_p T_sys` rows of 64 bytes for the smooth law, of the contact law's
/// piece rows otherwise) plus the stage grids it is built from (`2 N_p` and
/// up to `2 N_p z2` values, with their FFT buffers). The contact law's own
/// piece grids are built once per train and not counted here.
pub fn table_bytes(train: &GearTrain, plan: &Plan) -> u64 {
    use crate::model::pieces::{LawKind, PieceRow};
    let half = 2 * plan.n_p as u64;
    let rows = half.saturating_mul(plan.sys_tp as u64);
    let row_bytes = match train.law_kind() {
        LawKind::Smooth => std::mem::size_of::<Excitation>(),
        LawKind::Pieces21 => std::mem::size_of::<PieceRow<2, 1>>(),
        LawKind::Pieces42 => std::mem::size_of::<PieceRow<4, 2>>(),
    } as u64;
    let [_, z2, z3, _] = train.teeth.map(u64::from);
    let m2 = half.saturating_mul(z2) / crate::phasing::gcd(z3, half.saturating_mul(z2)).max(1);
    // Grid values: shape, cosine, load column, curve, complex FFT buffers.
    const GRID_BYTES: u64 = 72;
    rows.saturating_mul(row_bytes)
        .saturating_add((m2 + half).saturating_mul(GRID_BYTES))
}

/// Work of a sweep of `omegas` for `phis` phasings, `lines` branches each
/// (1, or 2 for up and down), on `threads` threads: the sum of the
/// simulations' steps; memory the largest tables of `threads` simulations
/// in flight plus `point_bytes.0` held per point; output `point_bytes.1`
/// per point. An invalid speed is the planner's
/// error naming it.
pub fn sweep_work(
    train: &GearTrain,
    omegas: &[f64],
    phis: usize,
    lines: usize,
    settings: &SimSettings,
    threads: usize,
    point_bytes: (u64, u64),
) -> Result<Work> {
    let (bytes_per_point, out_bytes_per_point) = point_bytes;
    let planner = Planner::new(train);
    let (mut steps, mut steps_max, mut table) = (0u64, 0u64, 0u64);
    for &w in omegas {
        let s = planner.simulation(w, settings)?;
        steps = steps.saturating_add(s.steps);
        steps_max = steps_max.saturating_add(s.steps_max);
        table = table.max(s.table_bytes);
    }
    let per_speed = (phis as u64).saturating_mul(lines as u64);
    let points = (omegas.len() as u64).saturating_mul(per_speed);
    Ok(Work {
        simulations: points,
        steps: steps.saturating_mul(per_speed),
        steps_max: steps_max.saturating_mul(per_speed),
        memory_bytes: table
            .saturating_mul(threads.max(1) as u64)
            .saturating_add(points.saturating_mul(bytes_per_point)),
        output_bytes: points.saturating_mul(out_bytes_per_point),
        sets: 0,
    })
}

/// Planned work of [`super::lyapunov::gear_lyapunov`] over `measure_tp`
/// (renormalisation run after the transient, in `Tp`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LyapunovWork {
    /// Renormalisations: `measure_tp` in whole system periods, at least 2
    /// (one entry of the convergence history each).
    pub renormalisations: u64,
    /// RK4 steps: the reference and the perturbed trajectory over the
    /// renormalisations (`2 K T_sys N_p`).
    pub steps: u64,
    /// Peak bytes of its excitation table ([`table_bytes`]).
    pub table_bytes: u64,
}

impl LyapunovWork {
    /// The work of `gear_lyapunov` at `omega1` with `steps_per_period`
    /// steps per `Tp` (no transient of its own), for `measure_tp` Tp.
    pub fn of(
        train: &GearTrain,
        omega1: f64,
        steps_per_period: u32,
        measure_tp: u64,
    ) -> Result<LyapunovWork> {
        let fixed = SimSettings {
            steps_per_period: crate::settings::StepsPerPeriod::Fixed(steps_per_period),
            ..SimSettings::default()
        };
        let plan = Plan::new(train, omega1, &fixed)?;
        let sys_tp = plan.sys_tp as u64;
        let renormalisations = measure_tp.div_ceil(sys_tp).max(2);
        Ok(LyapunovWork {
            renormalisations,
            steps: renormalisations
                .saturating_mul(sys_tp)
                .saturating_mul(plan.n_p as u64)
                .saturating_mul(2),
            table_bytes: table_bytes(train, &plan),
        })
    }
}

/// Bytes per Poincare point of a bifurcation diagram: the two values
/// held until the end (`held`, bytes) and what the outputs take per point
/// (`output`, bytes: the CSV row, and the JSON when printed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointBytes {
    /// Held in memory per point, bytes.
    pub held: u64,
    /// Written per point, bytes.
    pub output: u64,
}

/// Work of [`super::bifurcation::bifurcation`] over `values` of `param` on
/// `threads` threads: per value one simulation with a window of
/// `s.points` system periods (and, with `s.lyapunov_periods`, the exponent's
/// run after it); memory the largest tables and Poincare buffers of
/// `threads` values in flight plus `bytes.held` per Poincare point kept;
/// output `bytes.output` per point. An invalid value or speed is the error
/// the run would give.
pub fn bifurcation_work(
    train: &GearTrain,
    param: super::bifurcation::Param,
    values: &[f64],
    s: &super::bifurcation::BifurcationSettings,
    threads: usize,
    bytes: PointBytes,
) -> Result<Work> {
    use super::bifurcation::Param;
    let sys_tp = train.phasing().system_period_mesh_cycles;
    let sim = SimSettings {
        measure_periods: s.points.saturating_mul(sys_tp),
        ..s.sim
    };
    let base = Planner::new(train);
    let (mut steps, mut steps_max, mut in_flight) = (0u64, 0u64, 0u64);
    for &v in values {
        let (t, w, _) = param.apply(train, s.omega1, s.phi2, v)?;
        // Only the damping changes the modal facts (the step rule, sigma).
        let own;
        let planner = if param == Param::Zeta {
            own = Planner::new(&t);
            &own
        } else {
            &base
        };
        let one = planner.simulation(w, &sim)?;
        steps = steps.saturating_add(one.steps);
        steps_max = steps_max.saturating_add(one.steps_max);
        // The simulation's Poincare states (6 values per system period).
        let poincare = (one.measure_tp / sys_tp as u64 + 1).saturating_mul(48);
        let mut peak = one.table_bytes.saturating_add(poincare);
        if let Some(n) = s.lyapunov_periods {
            let l = LyapunovWork::of(&t, w, one.steps_per_period, n)?;
            steps = steps.saturating_add(l.steps);
            steps_max = steps_max.saturating_add(l.steps);
            peak = peak.max(
                l.table_bytes
                    .saturating_add(l.renormalisations.saturating_mul(16)),
            );
        }
        in_flight = in_flight.max(peak);
    }
    let points = (values.len() as u64).saturating_mul(s.points as u64);
    Ok(Work {
        simulations: values.len() as u64,
        steps,
        steps_max,
        memory_bytes: in_flight
            .saturating_mul(threads.max(1) as u64)
            .saturating_add(points.saturating_mul(bytes.held)),
        output_bytes: points.saturating_mul(bytes.output),
        sets: 0,
    })
}

/// The error of an automatic step count above [`MAX_STEPS_PER_PERIOD`]:
/// names `numerics.steps_per_period`, the speed and, for a physical
/// design, the inputs that set the highest natural frequency.
pub(crate) fn auto_steps_error(train: &GearTrain, omega1: f64, w_max: f64, need: f64) -> Error {
    let cause = match &train.physical {
        Some(p) => {
            let i = &p.inputs;
            format!(
                "the highest natural frequency is {:.4e} times the stage-1 mesh frequency at {:.0} rpm: \
                 an extreme stiffness or inertia (mesh stiffness {:.4e} / {:.4e} N/m from \
                 gears.face_width_mm and gears.module_mm, shaft stiffness {:.4e} N m/rad from \
                 shaft.torsional_stiffness_nm_per_rad or shaft.diameter_mm and shaft.length_mm, \
                 inertias {:.4e} / {:.4e} / {:.4e} / {:.4e} kg m^2 from gears.inertia_kg_mm2 or the \
                 blanks) or a very low speed (operating.input_speed_rpm)",
                w_max / omega1,
                p.rpm_from_omega1(omega1),
                i.mesh_stiffness_n_per_m[0],
                i.mesh_stiffness_n_per_m[1],
                i.shaft_stiffness_nm_per_rad,
                i.inertia_kg_m2[0],
                i.inertia_kg_m2[1],
                i.inertia_kg_m2[2],
                i.inertia_kg_m2[3],
            )
        }
        None => format!(
            "the highest natural frequency {w_max:.6} per tau is {:.4e} times Omega1 = {omega1}: \
             a very low omega1 or an extreme dimensionless group",
            w_max / omega1
        ),
    };
    Error::invalid(
        "numerics.steps_per_period",
        format!("auto ({need:.0} steps per mesh period)"),
        format!(
            "at most {MAX_STEPS_PER_PERIOD} steps per mesh period (50 per period of the highest \
             natural frequency); {cause}"
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::simulate;

    #[test]
    fn budget_names_the_first_limit_exceeded() {
        let b = Budget {
            max_steps: 100,
            max_memory_bytes: 1000,
            max_output_bytes: 10,
            max_sets: 5,
        };
        let mut w = Work {
            steps: 50,
            memory_bytes: 500,
            ..Work::default()
        };
        assert_eq!(b.check(&w), None);
        w.steps = 101;
        assert_eq!(b.check(&w).unwrap().resource, Resource::Steps);
        w.memory_bytes = 1001;
        assert_eq!(b.check(&w).unwrap().resource, Resource::Memory);
        assert_eq!(Budget::unlimited().check(&w), None);
        assert!(total_memory_bytes() > 1 << 20);
    }

    #[test]
    fn estimated_steps_match_a_fixed_run() {
        // 40/20: system period 2 Tp; 150 Tp + 50 Tp at 200 steps/Tp.
        let t = GearTrain::paper(40, 20, 0.08);
        let s = SimSettings {
            transient: Transient::Fixed(151),
            measure_periods: 49,
            ..SimSettings::default()
        };
        let w = Planner::new(&t).simulation(0.9, &s).unwrap();
        let r = simulate(&t, 0.9, 0.1, &s, &[0.0; 6], None).unwrap();
        assert_eq!(w.transient_tp, r.transient.periods);
        assert_eq!(w.measure_tp, r.measure_periods);
        assert_eq!(
            w.steps,
            (r.transient.periods + r.measure_periods) * r.steps_per_period as u64
        );
        // Auto: the estimate is the linear target of the run.
        let a = SimSettings::default();
        let w = Planner::new(&t).simulation(0.9, &a).unwrap();
        let r = simulate(&t, 0.9, 0.1, &a, &[0.0; 6], None).unwrap();
        assert_eq!(w.transient_tp, r.transient.target_periods);
    }

    #[test]
    fn most_steps_bound_every_run_and_are_reached_at_the_cap() {
        // 40/20 at a speed where the response settles: the run takes more
        // than the expected steps only up to the most.
        let t = GearTrain::paper(40, 20, 0.08);
        let run_steps = |r: &crate::analysis::Response| {
            (r.transient.periods + r.measure_periods) * r.steps_per_period as u64
        };
        for periodic_window in [false, true] {
            let s = SimSettings {
                periodic_window,
                ..SimSettings::default()
            };
            for w in [0.5, 0.9, 1.3] {
                let e = Planner::new(&t).simulation(w, &s).unwrap();
                let r = simulate(&t, w, 0.1, &s, &[0.0; 6], None).unwrap();
                assert!(e.steps <= e.steps_max);
                assert!(run_steps(&r) <= e.steps_max, "omega1 {w}");
            }
        }
        // A tolerance no response meets: the transient runs to its cap and
        // the window is the full one, which is the most exactly. The
        // linear estimate is the cap here too, so the expected steps fall
        // short only by the window a converged periodic response has.
        for periodic_window in [false, true] {
            let s = SimSettings {
                periodic_window,
                transient_tol: 1e-300,
                transient_cap_periods: 41,
                ..SimSettings::default()
            };
            let e = Planner::new(&t).simulation(0.9, &s).unwrap();
            let r = simulate(&t, 0.9, 0.1, &s, &[0.0; 6], None).unwrap();
            assert_eq!(r.transient.periods, 42);
            assert_eq!(run_steps(&r), e.steps_max);
            assert_eq!(e.transient_tp, 42);
            if periodic_window {
                assert!(e.steps < e.steps_max);
            } else {
                assert_eq!(e.steps, e.steps_max);
            }
        }
    }

    #[test]
    fn lyapunov_estimate_matches_its_run() {
        // 40/21: a 40-Tp system period; 50 Tp are 2 renormalisations.
        let t = GearTrain::paper(40, 21, 0.08);
        assert_eq!(t.phasing().system_period_mesh_cycles, 40);
        let w = LyapunovWork::of(&t, 0.9, 64, 50).unwrap();
        let l =
            crate::analysis::lyapunov::gear_lyapunov(&t, 0.9, 0.0, 64, &[0.0; 6], 0, 50).unwrap();
        assert_eq!(w.renormalisations, l.history.len() as u64);
        assert_eq!(w.steps, 2 * 2 * 40 * 64);
        // 40/20: a 2-Tp system period; 51 Tp are 26; at least 2.
        let t = GearTrain::paper(40, 20, 0.08);
        assert_eq!(
            LyapunovWork::of(&t, 0.9, 64, 51).unwrap().renormalisations,
            26
        );
        assert_eq!(
            LyapunovWork::of(&t, 0.9, 64, 1).unwrap().renormalisations,
            2
        );
    }

    #[test]
    fn bifurcation_estimate_counts_every_value() {
        use crate::analysis::bifurcation::{BifurcationSettings, Param, bifurcation};
        let t = GearTrain::paper(40, 20, 0.08);
        let s = BifurcationSettings {
            sim: SimSettings {
                transient: Transient::Fixed(20),
                ..SimSettings::default()
            },
            points: 7,
            omega1: 0.9,
            phi2: 0.0,
            lyapunov_periods: Some(10),
        };
        let values = [0.0, 0.1, 0.2];
        let bytes = PointBytes {
            held: 16,
            output: 100,
        };
        let w = bifurcation_work(&t, Param::Phi2, &values, &s, 2, bytes).unwrap();
        let pts = bifurcation(&t, Param::Phi2, &values, &s, &[0.0; 6], &|_| {}).unwrap();
        // Transient 20 Tp, window 7 system periods of 2 Tp, then the
        // exponent: 5 renormalisations of 2 Tp for both trajectories.
        assert!(pts.iter().all(|p| p.transient_periods == 20));
        assert_eq!(w.steps, 3 * ((20 + 14) * 200 + 2 * 5 * 2 * 200));
        assert_eq!(w.simulations, 3);
        assert_eq!(w.output_bytes, 3 * 7 * 100);
        let held: u64 = pts.iter().map(|p| p.poincare_q1.len() as u64).sum();
        assert_eq!(held, 3 * 7);
        // The damping parameter is planned with each value's own train.
        assert!(bifurcation_work(&t, Param::Zeta, &[0.05, 20.0], &s, 1, bytes).is_err());
    }
}

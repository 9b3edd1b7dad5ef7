//! The measurement window: per-step observables (mesh forces, kinematic
//! transmission error), running sums, and the [`Response`] they give.

use super::convergence::period_of;
use super::orders::{ROW_QUANTITIES, amplitudes, in_engineering_units, mesh_cycles};
use super::stepper::{DIVERGENCE_LIMIT, StepObserver};
use super::{Dofs, HistorySink, Plan, RK4_STEPS, Response, TransientReport};
use crate::error::{Error, Result};
use crate::model::row::TableRow;
use crate::model::{Coefficients, GearTrain};
use crate::settings::SimSettings;

/// The measurement window: the sums of [`WindowSums`] and, when asked, the
/// time history.
pub(super) struct WindowObserver<'a, 'h> {
    pub(super) obs: &'a Observables,
    pub(super) sums: &'a mut WindowSums,
    pub(super) hist: Option<&'a mut (dyn HistorySink + 'h)>,
    /// Tau of the window's first row.
    pub(super) tau0: f64,
    /// Step (tau units).
    pub(super) h: f64,
    /// History rows written.
    pub(super) rows: u64,
}

impl<R: TableRow> StepObserver<R> for WindowObserver<'_, '_> {
    #[inline(always)]
    fn observe(&mut self, y: &[f64; 6], ex: &R, j: usize) {
        let (sums, b) = (&mut *self.sums, self.obs.backlash);
        sums.states.push(y);
        for s in 0..2 {
            sums.sep[s] += (y[s].abs() <= b[s]) as u64;
            sums.back[s] += (y[s] < -b[s]) as u64;
        }
        let w = self.obs.force(y, ex);
        sums.forces.push(&w);
        let k = self.obs.kinematic(y, ex);
        sums.dte.push(&k);
        if let Some(rows) = sums.rows.as_mut() {
            add_row(&mut rows[j / 2], [k[0], k[1], w[0], w[1]]);
        }
        if let Some(hst) = self.hist.as_deref_mut() {
            self.rows += 1;
            let tau = self.tau0 + self.rows as f64 * self.h;
            hst.row(&[
                tau, y[0], y[1], y[2], y[3], y[4], y[5], w[0], w[1], k[0], k[1],
            ]);
        }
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

/// Per-step observables of the measurement window, shared by the scalar and
/// the lane path so both evaluate the same expressions.
pub(crate) struct Observables {
    /// The coefficients of eq. 10 (the rows' forces need the backlash).
    pub(crate) c: Coefficients,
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
            c,
            backlash: c.backlash,
            dw: [c.c11 / c.k11, c.c22 / c.k22],
            load: [p.f1, p.f2],
            omega_sq: [omega1 * omega1, train.omega2(omega1).powi(2)],
        }
    }

    /// Dimensionless mesh forces `w_i(q_i) + (c_ii / k_ii) q_i'`, `w_i` the
    /// row's elastic force (`kap_i f(q_i)` for the smooth law).
    #[inline(always)]
    pub(crate) fn force<R: TableRow>(&self, y: &[f64; 6], ex: &R) -> [f64; 2] {
        let w = ex.elastic(&self.c, [y[0], y[1]]);
        [w[0] + self.dw[0] * y[3], w[1] + self.dw[1] * y[4]]
    }

    /// Kinematic DTE `q_i + e_i cos(2 pi psi_i)`, the imposed error taken
    /// from the table's load-plus-error column `x_i = F_i + e_i Omega_i^2 cos(2 pi psi_i)`.
    #[inline(always)]
    pub(crate) fn kinematic<R: TableRow>(&self, y: &[f64; 6], ex: &R) -> [f64; 2] {
        let e = self.imposed(ex);
        [y[0] + e[0], y[1] + e[1]]
    }

    /// The imposed error `e_i cos(2 pi psi_i) = (x_i - F_i) / Omega_i^2` of
    /// the excitation row `ex` (the part of [`Self::kinematic`] that does
    /// not depend on the state; the lane kernels tabulate it per row).
    #[inline(always)]
    pub(crate) fn imposed<R: TableRow>(&self, ex: &R) -> [f64; 2] {
        let x = ex.load();
        [
            (x[0] - self.load[0]) / self.omega_sq[0],
            (x[1] - self.load[1]) / self.omega_sq[1],
        ]
    }
}

/// Add one step's `[dte1, dte2, force1, force2]` into its row's sums.
#[inline(always)]
fn add_row(row: &mut [f64; ROW_QUANTITIES], v: [f64; ROW_QUANTITIES]) {
    for (a, x) in row.iter_mut().zip(v) {
        *a += x;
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
    /// Per full-step row of the table (one system period), the sums of
    /// `[dte1, dte2, force1, force2]` over the window's visits, when mesh
    /// orders are measured ([`SimSettings::orders`] > 0).
    pub(crate) rows: Option<Vec<[f64; ROW_QUANTITIES]>>,
}

impl WindowSums {
    /// Empty sums shifted by the window's first state `y` (excitation `ex`),
    /// with `n_rows` rows of order sums (none when 0).
    pub(crate) fn new<R: TableRow>(obs: &Observables, y: &[f64; 6], ex: &R, n_rows: usize) -> Self {
        WindowSums {
            states: Moments::new(*y),
            sep: [0; 2],
            back: [0; 2],
            forces: Moments::new(obs.force(y, ex)),
            dte: Moments::new(obs.kinematic(y, ex)),
            rows: (n_rows > 0).then(|| vec![[0.0; ROW_QUANTITIES]; n_rows]),
        }
    }
}

/// Rows of order sums a window of `plan` keeps: one per full step of the
/// system period when `settings` asks for orders, else none.
pub(crate) fn order_rows(plan: &Plan, settings: &SimSettings) -> usize {
    if settings.orders > 0 {
        plan.n_p as usize * plan.sys_tp as usize
    } else {
        0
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
        rows,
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
        orders: rows.map_or_else(Vec::new, |r| {
            let mut a = amplitudes(&r, total, mesh_cycles(train), train.teeth, settings.orders);
            in_engineering_units(&mut a, train, omega1);
            a
        }),
        input_torque_nm: train
            .torque
            .as_ref()
            .and(train.physical.as_ref())
            .map(|p| p.inputs.input_torque_nm),
        poincare,
        final_state,
    })
}

#[cfg(test)]
mod tests {
    use crate::analysis::response::simulate;
    use crate::settings::{SimSettings, StepsPerPeriod};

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
}

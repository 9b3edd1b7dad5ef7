//! The fixed-step RK4 step over the tabulated excitation, the divergence
//! check and the loop that advances one run.

use crate::error::{Error, Result};
use crate::model::Coefficients;
use crate::model::row::TableRow;

/// One RK4 step of eq. 10 with tabulated excitations at `t`, `t + h/2`, `t + h`.
///
/// The stage states and the update are fused multiply-adds, in this order
/// (every lane kernel performs the same operations):
/// `t = fma(h/2, k1, y)`, `fma(h/2, k2, y)`, `fma(h, k3, y)`, then
/// `y = fma(h/6, fma(2, k2 + k3, k1) + k4, y)`; the derivatives are
/// [`derivative_fused`]. Compiled into an FMA copy of the loop where the
/// CPU has FMA ([`Runner::run`]).
#[inline(always)]
pub(super) fn step<R: TableRow>(
    c: &Coefficients,
    h: f64,
    y: &mut [f64; 6],
    ex0: &R,
    exh: &R,
    ex1: &R,
) {
    let half_h = 0.5 * h;
    let k1 = ex0.derivative(c, y);
    let mut t = [0.0; 6];
    for i in 0..6 {
        t[i] = half_h.mul_add(k1[i], y[i]);
    }
    let k2 = exh.derivative(c, &t);
    for i in 0..6 {
        t[i] = half_h.mul_add(k2[i], y[i]);
    }
    let k3 = exh.derivative(c, &t);
    for i in 0..6 {
        t[i] = h.mul_add(k3[i], y[i]);
    }
    let k4 = ex1.derivative(c, &t);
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
pub(super) trait StepObserver<R> {
    /// Observe the state `y` after a step, `ex` the table row at its time,
    /// `j` that row's (half-step) index.
    fn observe(&mut self, y: &[f64; 6], ex: &R, j: usize);
}

/// The transient: nothing observed.
pub(super) struct Unobserved;

impl<R> StepObserver<R> for Unobserved {
    #[inline(always)]
    fn observe(&mut self, _: &[f64; 6], _: &R, _: usize) {}
}

/// The fixed-step integrator of one run: table, position, state.
pub(super) struct Runner<'a, R> {
    pub(super) c: Coefficients,
    pub(super) h: f64,
    pub(super) table: &'a [R],
    /// Half-step index into the table (even: at a full step).
    pub(super) j: usize,
    pub(super) steps: u64,
    pub(super) y: [f64; 6],
}

impl<R: TableRow> Runner<'_, R> {
    /// Advance `n` steps, calling `observe.observe(y, ex)` after each with
    /// the excitation at the new time. Runs the loop compiled with FMA when
    /// the CPU has it (same results, see [`step`]).
    #[inline(always)]
    pub(super) fn run(
        &mut self,
        n: u64,
        n_p: u64,
        observe: &mut impl StepObserver<R>,
    ) -> Result<()> {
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
    unsafe fn run_fma(
        &mut self,
        n: u64,
        n_p: u64,
        observe: &mut impl StepObserver<R>,
    ) -> Result<()> {
        self.run_loop(n, n_p, observe)
    }

    /// The loop of [`Runner::run`].
    #[inline(always)]
    fn run_loop(&mut self, n: u64, n_p: u64, observe: &mut impl StepObserver<R>) -> Result<()> {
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
            observe.observe(&self.y, &self.table[j1], j1);
            if self.steps.is_multiple_of(n_p) {
                check_finite(&self.y, self.steps as f64 * self.h, self.steps)?;
            }
        }
        Ok(())
    }
}

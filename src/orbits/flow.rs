//! Periodically forced vector fields on the fixed RK4 grid, and their
//! integration together with the variational equations.
//!
//! A [`Flow`] is sampled only at the half steps `t_j = j h / 2` of a
//! fixed-step classical RK4 (every stage time is one of them), so the gear
//! train can serve it from the same excitation table as
//! [`crate::analysis::simulate`]. [`advance`] integrates the state alone;
//! [`advance_variational`] integrates the state and the `N x N` fundamental
//! matrix `Phi` with the *same* RK4 stages:
//!
//! ```text
//! k1 = f(t, y)                     K1 = J(t, y) Phi
//! k2 = f(t + h/2, y + h/2 k1)      K2 = J(t + h/2, y + h/2 k1) (Phi + h/2 K1)
//! k3 = f(t + h/2, y + h/2 k2)      K3 = J(t + h/2, y + h/2 k2) (Phi + h/2 K2)
//! k4 = f(t + h, y + h k3)          K4 = J(t + h, y + h k3) (Phi + h K3)
//! y += h/6 (k1 + 2 (k2 + k3) + k4)  Phi += h/6 (K1 + 2 (K2 + K3) + K4)
//! ```
//!
//! which is the exact derivative of the discrete RK4 map with respect to
//! the start state wherever `J` is the derivative of `f` at every stage's
//! argument. For the gear train `f` is piecewise linear in `q1`, `q2`
//! (backlash) and its Jacobian piecewise constant: the slope of the
//! backlash function is taken at each stage's own argument, so a contact
//! change inside a step is seen by the stages on either side of it and the
//! matrix is the exact Jacobian of the map that is actually iterated. It
//! fails only on the measure-zero set where a stage argument sits exactly on
//! a corner `|q| = b` (the one-sided slope 0 is used there, the value the
//! branch-free backlash selects). No event location is done: the orbit is
//! the orbit of the RK4 map, whose accuracy against the exact ODE is that of
//! RK4 over a non-smooth right-hand side (first-order local error at a
//! crossing step, see docs/orbits.md), the same as for every simulation.

use crate::error::Result;
use nalgebra::SMatrix;

/// An `N x N` matrix of `f64` (Jacobians, fundamental matrices).
pub type Mat<const N: usize> = SMatrix<f64, N, N>;

/// A periodically forced vector field `y' = f(t, y)` sampled at the half
/// steps `t_j = j h / 2` of fixed-step RK4 (`j` counted from the start of an
/// orbit, `h` in the system's time unit).
///
/// The forcing period is `segments() * segment_steps()` steps; shooting over
/// `k` forcing periods uses `k * segments()` natural segments for multiple
/// shooting. Implementations wrap `j` modulo their own period.
pub trait Flow<const N: usize> {
    /// Step size `h` (time units of the system; dimensionless tau for the gear train).
    fn step(&self) -> f64;
    /// RK4 steps per natural segment (one mesh period `Tp` for the gear train).
    fn segment_steps(&self) -> usize;
    /// Natural segments per forcing period (`T_sys / Tp` for the gear train).
    fn segments(&self) -> usize;
    /// `f(t_j, y)` at half step `j`.
    fn field(&self, j: usize, y: &[f64; N]) -> [f64; N];
    /// The Jacobian `df/dy (t_j, y)` at half step `j` (for a piecewise-smooth
    /// field, the one-sided derivative of the piece `y` lies in).
    fn jacobian(&self, j: usize, y: &[f64; N]) -> Mat<N>;
    /// `J(t_j, y) phi`, the product the variational equations need; by
    /// default through [`Flow::jacobian`], overridden where the Jacobian's
    /// structure makes the product cheaper.
    #[inline(always)]
    fn jacobian_times(&self, j: usize, y: &[f64; N], phi: &Mat<N>) -> Mat<N> {
        self.jacobian(j, y) * phi
    }
    /// RK4 steps of one forcing period.
    fn period_steps(&self) -> usize {
        self.segments() * self.segment_steps()
    }
}

/// A one-parameter family of [`Flow`]s (the parameter of continuation:
/// `Omega1` for the gear train, a forcing frequency or amplitude for the
/// test oscillators).
pub trait Family<const N: usize> {
    /// The flow at one parameter value.
    type Flow: Flow<N>;
    /// The flow at parameter `p`; an input error outside the family's domain.
    fn flow(&self, p: f64) -> Result<Self::Flow>;
}

/// Running statistics of the states after each step (as
/// [`crate::analysis::simulate`] measures its window).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats<const N: usize> {
    /// Steps accumulated.
    pub n: u64,
    /// Sum of `y_i^2`.
    pub sum_sq: [f64; N],
    /// Sum of `y_i`.
    pub sum: [f64; N],
    /// Smallest value per coordinate.
    pub lo: [f64; N],
    /// Largest value per coordinate.
    pub hi: [f64; N],
}

impl<const N: usize> Default for Stats<N> {
    fn default() -> Self {
        Stats {
            n: 0,
            sum_sq: [0.0; N],
            sum: [0.0; N],
            lo: [f64::INFINITY; N],
            hi: [f64::NEG_INFINITY; N],
        }
    }
}

impl<const N: usize> Stats<N> {
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // parallel arrays, one index
    fn push(&mut self, y: &[f64; N]) {
        self.n += 1;
        for i in 0..N {
            self.sum_sq[i] += y[i] * y[i];
            self.sum[i] += y[i];
            self.lo[i] = self.lo[i].min(y[i]);
            self.hi[i] = self.hi[i].max(y[i]);
        }
    }

    /// Add the statistics of another stretch.
    #[allow(clippy::needless_range_loop)] // parallel arrays, one index
    pub fn merge(&mut self, o: &Stats<N>) {
        self.n += o.n;
        for i in 0..N {
            self.sum_sq[i] += o.sum_sq[i];
            self.sum[i] += o.sum[i];
            self.lo[i] = self.lo[i].min(o.lo[i]);
            self.hi[i] = self.hi[i].max(o.hi[i]);
        }
    }

    /// Root mean square `sqrt(mean(y_i^2))` per coordinate.
    pub fn rms(&self) -> [f64; N] {
        let n = self.n.max(1) as f64;
        std::array::from_fn(|i| (self.sum_sq[i] / n).sqrt())
    }

    /// Mean per coordinate.
    pub fn mean(&self) -> [f64; N] {
        let n = self.n.max(1) as f64;
        std::array::from_fn(|i| self.sum[i] / n)
    }

    /// Half the peak-to-peak range per coordinate (the amplitude about the
    /// centre of the range).
    pub fn amplitude(&self) -> [f64; N] {
        std::array::from_fn(|i| 0.5 * (self.hi[i] - self.lo[i]))
    }
}

/// Advance `y` by `steps` RK4 steps from half step `j0`, accumulating the
/// states after each step into `stats` when given. The state arithmetic is
/// operation for operation that of [`crate::analysis::simulate`]'s
/// stepper (its fused multiply-adds included, run in an FMA-compiled copy
/// where the CPU has FMA), so a gear orbit reproduces its samples bit for
/// bit.
pub fn advance<const N: usize, F: Flow<N>>(
    flow: &F,
    j0: usize,
    steps: usize,
    y: &mut [f64; N],
    stats: Option<&mut Stats<N>>,
) {
    #[cfg(target_arch = "x86_64")]
    if crate::model::fma_in_hardware() {
        // SAFETY: the CPU has FMA (checked above).
        return unsafe { advance_fma(flow, j0, steps, y, stats) };
    }
    advance_loop(flow, j0, steps, y, stats)
}

/// [`advance_loop`] compiled with the FMA extension.
///
/// # Safety
/// The CPU must support FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn advance_fma<const N: usize, F: Flow<N>>(
    flow: &F,
    j0: usize,
    steps: usize,
    y: &mut [f64; N],
    stats: Option<&mut Stats<N>>,
) {
    advance_loop(flow, j0, steps, y, stats)
}

/// The loop of [`advance`].
#[inline(always)]
fn advance_loop<const N: usize, F: Flow<N>>(
    flow: &F,
    j0: usize,
    steps: usize,
    y: &mut [f64; N],
    mut stats: Option<&mut Stats<N>>,
) {
    let h = flow.step();
    let (half_h, h6) = (0.5 * h, h / 6.0);
    let mut t = [0.0; N];
    for s in 0..steps {
        let j = j0 + 2 * s;
        let k1 = flow.field(j, y);
        for i in 0..N {
            t[i] = half_h.mul_add(k1[i], y[i]);
        }
        let k2 = flow.field(j + 1, &t);
        for i in 0..N {
            t[i] = half_h.mul_add(k2[i], y[i]);
        }
        let k3 = flow.field(j + 1, &t);
        for i in 0..N {
            t[i] = h.mul_add(k3[i], y[i]);
        }
        let k4 = flow.field(j + 2, &t);
        for i in 0..N {
            y[i] = h6.mul_add(2.0f64.mul_add(k2[i] + k3[i], k1[i]) + k4[i], y[i]);
        }
        if let Some(st) = stats.as_deref_mut() {
            st.push(y);
        }
    }
}

/// [`advance`] with the variational equations: returns the derivative of
/// the end state with respect to the start state (the RK4 map's Jacobian,
/// see the module docs), starting from the identity. The states take the
/// operations of [`advance`].
pub fn advance_variational<const N: usize, F: Flow<N>>(
    flow: &F,
    j0: usize,
    steps: usize,
    y: &mut [f64; N],
    stats: Option<&mut Stats<N>>,
) -> Mat<N> {
    #[cfg(target_arch = "x86_64")]
    if crate::model::fma_in_hardware() {
        // SAFETY: the CPU has FMA (checked above).
        return unsafe { advance_variational_fma(flow, j0, steps, y, stats) };
    }
    advance_variational_loop(flow, j0, steps, y, stats)
}

/// [`advance_variational_loop`] compiled with the FMA extension.
///
/// # Safety
/// The CPU must support FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn advance_variational_fma<const N: usize, F: Flow<N>>(
    flow: &F,
    j0: usize,
    steps: usize,
    y: &mut [f64; N],
    stats: Option<&mut Stats<N>>,
) -> Mat<N> {
    advance_variational_loop(flow, j0, steps, y, stats)
}

/// The loop of [`advance_variational`].
#[inline(always)]
fn advance_variational_loop<const N: usize, F: Flow<N>>(
    flow: &F,
    j0: usize,
    steps: usize,
    y: &mut [f64; N],
    mut stats: Option<&mut Stats<N>>,
) -> Mat<N> {
    let h = flow.step();
    let (half_h, h6) = (0.5 * h, h / 6.0);
    let mut phi = Mat::<N>::identity();
    let mut t = [0.0; N];
    for s in 0..steps {
        let j = j0 + 2 * s;
        let k1 = flow.field(j, y);
        let m1 = flow.jacobian_times(j, y, &phi);
        for i in 0..N {
            t[i] = half_h.mul_add(k1[i], y[i]);
        }
        let k2 = flow.field(j + 1, &t);
        let m2 = flow.jacobian_times(j + 1, &t, &(phi + m1 * (0.5 * h)));
        for i in 0..N {
            t[i] = half_h.mul_add(k2[i], y[i]);
        }
        let k3 = flow.field(j + 1, &t);
        let m3 = flow.jacobian_times(j + 1, &t, &(phi + m2 * (0.5 * h)));
        for i in 0..N {
            t[i] = h.mul_add(k3[i], y[i]);
        }
        let k4 = flow.field(j + 2, &t);
        let m4 = flow.jacobian_times(j + 2, &t, &(phi + m3 * h));
        for i in 0..N {
            y[i] = h6.mul_add(2.0f64.mul_add(k2[i] + k3[i], k1[i]) + k4[i], y[i]);
        }
        phi += (m1 + (m2 + m3) * 2.0 + m4) * h6;
        if let Some(st) = stats.as_deref_mut() {
            st.push(y);
        }
    }
    phi
}

//! Pseudo-arclength continuation of a branch of periodic orbits in one
//! parameter `p`, with step-size control, fold, period-doubling and
//! Neimark-Sacker points located on the branch.
//!
//! Unknowns `x = (X, p)`: the segment start states `X` of (single or
//! multiple) shooting and the parameter. With `G(X, p)` the shooting
//! mismatch, a branch is the curve `G = 0`. From a point `x_a` with unit
//! tangent `t_a` (`[G_X G_p] t_a = 0`), the predictor is `x_a + ds t_a` and
//! the corrector solves by Newton
//!
//! ```text
//! G(X, p) = 0,    <t_a, x - x_a> = ds
//! ```
//!
//! whose bordered Jacobian `[G_X G_p; t_a^T]` stays regular at a fold (where
//! `G_X` alone is singular), so the branch is followed around the fold into
//! the unstable part and out again. `G_X` comes from the variational
//! equations, `G_p` from a central difference of the period map in `p`.
//! The inner product weights each state component by `1/m` (m segments),
//! so `ds` means the same for single and multiple shooting.
//!
//! **Step control.** The step grows by 1.5 after a corrector that needed at
//! most 2 iterations, shrinks by 0.6 after one that needed 5 or more, is
//! halved after a failed corrector or a tangent that turned by more than
//! `max_turn`, and stays in `[ds_min, ds_max]`; below `ds_min` the branch
//! ends (reported, not an error).
//!
//! **Errors and failed correctors.** A corrector fails (and the step is
//! halved) when Newton does not converge, meets a singular matrix or a
//! non-finite state, or when an iterate outside the parameter range lies
//! outside the family's domain as well. Every parameter inside the range
//! must have a flow: both ends are checked before the start, and a flow
//! error at a parameter inside the range is returned as the error it is,
//! never taken for the end of the branch. Where the range ends at the edge
//! of the domain, `G_p` is a one-sided difference there, and a corrector
//! that ran past the edge is replaced by the solve at the bound.
//!
//! **Special points.** Between two accepted points a fold is a sign change
//! of the tangent's `p` component, a period doubling a sign change of
//! `det(M + I)`, a Neimark-Sacker crossing a sign change of `|mu| - 1` of
//! the complex multiplier nearest the unit circle. Each is located by
//! Illinois regula falsi on the arclength `s` (every trial point corrected
//! onto the branch), to `|Delta s| <= 1e-10` relative to the step, which
//! puts a fold's `p` within `O(Delta s^2)` of the turning point.

use super::floquet::{Crossing, is_stable, multipliers, ns_test, pd_test};
use super::flow::{Family, Flow, Mat};
use super::shooting::{
    self, Eval, GROWTH_LIMIT, Method, ShootingSettings, evaluate, flatten, growth, segment_states,
};
use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

/// Settings of a continuation run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContinuationSettings {
    /// Shooting tolerance, method and orbit period (in forcing periods).
    pub shooting: ShootingSettings,
    /// First step (weighted arclength).
    pub ds_init: f64,
    /// Smallest step; below it the branch ends.
    pub ds_min: f64,
    /// Largest step.
    pub ds_max: f64,
    /// Largest turn of the tangent between two points (radians).
    pub max_turn: f64,
    /// Most points on the branch (the start included).
    pub max_points: usize,
    /// Most Newton iterations of one corrector.
    pub max_corrector_iter: usize,
    /// Relative step of the central difference in `p`.
    pub fd_rel: f64,
}

impl Default for ContinuationSettings {
    fn default() -> Self {
        ContinuationSettings {
            shooting: ShootingSettings::default(),
            ds_init: 0.01,
            ds_min: 1e-9,
            ds_max: 0.1,
            max_turn: 0.15,
            max_points: 2000,
            max_corrector_iter: 8,
            fd_rel: 2e-6,
        }
    }
}

/// One orbit on a branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchPoint<const N: usize> {
    /// Continuation parameter (`Omega1` for the gear train).
    pub param: f64,
    /// State at the start of the forcing period (excitation phase 0).
    #[serde(skip)]
    pub y0: [f64; N],
    /// Floquet multipliers, by decreasing modulus ([`multipliers`]).
    #[serde(skip)]
    pub multipliers: Vec<Complex<f64>>,
    /// `max |mu| < 1`.
    pub stable: bool,
    /// RMS of every state over the orbit (states after each RK4 step).
    #[serde(skip)]
    pub rms: [f64; N],
    /// Mean of every state over the orbit.
    #[serde(skip)]
    pub mean: [f64; N],
    /// Half the peak-to-peak range of every state over the orbit.
    #[serde(skip)]
    pub amplitude: [f64; N],
    /// Relative shooting mismatch at the solution.
    pub residual: f64,
    /// `dp/ds`, the parameter component of the unit tangent.
    pub tangent_param: f64,
    /// Shooting segments used (1 = single shooting).
    pub segments: usize,
}

/// A located special point: a change of stability along the branch.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecialPoint<const N: usize> {
    /// Fold, period doubling or Neimark-Sacker.
    pub kind: Crossing,
    /// Index of the branch point just before it.
    pub after: usize,
    /// The orbit at the special point.
    pub point: BranchPoint<N>,
}

/// Why a branch ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "reason")]
pub enum BranchEnd {
    /// The branch left the parameter range (its last point lies on the bound).
    Range,
    /// The point limit was reached.
    MaxPoints,
    /// The corrector failed down to the smallest step at this parameter.
    StepTooSmall {
        /// Parameter of the last point.
        param: f64,
    },
    /// No periodic orbit was found at the start.
    NoStartOrbit {
        /// Relative mismatch reached.
        residual: f64,
    },
}

/// A branch of periodic orbits in branch order.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch<const N: usize> {
    /// The orbits, in branch order.
    pub points: Vec<BranchPoint<N>>,
    /// The special points, in branch order.
    pub special: Vec<SpecialPoint<N>>,
    /// Why it ended.
    pub end: BranchEnd,
    /// RK4 steps integrated with the variational equations.
    pub variational_steps: u64,
    /// RK4 steps integrated for the state only (parameter differences).
    pub state_steps: u64,
}

/// Fraction of [`ContinuationSettings::max_turn`] the step control aims
/// the next step's tangent turn at.
pub const TURN_TARGET: f64 = 0.6;

/// Largest ratio of successive relative mismatches a chord iteration of
/// the corrector may reach; a slower one switches to Newton's method.
pub const CHORD_CONTRACTION: f64 = 0.1;

/// A converged point of the extended system, with what the next step needs.
#[derive(Clone)]
struct Node<const N: usize> {
    xs: Vec<[f64; N]>,
    p: f64,
    eval: Eval<N>,
    tangent: DVector<f64>,
    /// Corrector iterations for the step control: Newton steps, plus
    /// chord steps counted two for one (a chord step reduces the mismatch
    /// by at least [`CHORD_CONTRACTION`], a Newton step near the branch by
    /// about its square).
    iterations: usize,
    /// The extended Jacobian `[G_X G_p]` at the point (`None` where it was
    /// not computed): the next corrector's chord.
    jac: Option<DMatrix<f64>>,
}

struct Runner<'a, const N: usize, Fam: Family<N>> {
    family: &'a Fam,
    settings: ContinuationSettings,
    /// RK4 steps of one orbit.
    steps: usize,
    var_steps: u64,
    state_steps: u64,
    /// The parameter range, inside which every flow must exist.
    range: [f64; 2],
    /// The last parameter outside the range where the family has no flow
    /// (a corrector iterate past the edge of its domain).
    outside_domain: Option<f64>,
}

impl<const N: usize, Fam: Family<N>> Runner<'_, N, Fam> {
    /// Weights of the inner product for `m` segments.
    fn weighted(&self, v: &DVector<f64>) -> DVector<f64> {
        let n = v.len() - 1;
        let m = (n / N).max(1) as f64;
        let mut w = v.clone();
        for i in 0..n {
            w[i] /= m;
        }
        w
    }

    fn dot(&self, a: &DVector<f64>, b: &DVector<f64>) -> f64 {
        self.weighted(a).dot(b)
    }

    fn to_vector(xs: &[[f64; N]], p: f64) -> DVector<f64> {
        let mut v = flatten(xs).resize_vertically(N * xs.len() + 1, 0.0);
        v[N * xs.len()] = p;
        v
    }

    fn from_vector(v: &DVector<f64>) -> (Vec<[f64; N]>, f64) {
        let m = (v.len() - 1) / N;
        let xs = (0..m)
            .map(|i| std::array::from_fn(|k| v[N * i + k]))
            .collect();
        (xs, v[N * m])
    }

    /// The flow at `p`: the family's error at a parameter inside the range
    /// (where every flow must exist); `None` outside the range where the
    /// family has none (past the edge of its domain, recorded).
    fn flow_at(&mut self, p: f64) -> crate::Result<Option<Fam::Flow>> {
        match self.family.flow(p) {
            Ok(f) => Ok(Some(f)),
            Err(e) if p >= self.range[0] && p <= self.range[1] => Err(e),
            Err(_) => {
                self.outside_domain = Some(p);
                Ok(None)
            }
        }
    }

    /// Mismatch and Jacobian `[G_X G_p]` at `(xs, p)`; `None` (a failed
    /// corrector) for a non-finite state or a `p` outside the range and the
    /// family's domain; `G_p` one-sided where one neighbour `p +- d` is
    /// outside both. An error for a parameter inside the range without a flow.
    fn linearise(
        &mut self,
        xs: &[[f64; N]],
        p: f64,
    ) -> crate::Result<Option<(Eval<N>, DMatrix<f64>)>> {
        let Some(flow) = self.flow_at(p)? else {
            return Ok(None);
        };
        let e = evaluate(&flow, xs, self.steps, true);
        self.var_steps += self.steps as u64;
        if !e.rel.is_finite() {
            return Ok(None);
        }
        let d = self.settings.fd_rel * p.abs().max(1e-3);
        let (fp, fm) = (self.flow_at(p + d)?, self.flow_at(p - d)?);
        let mut side = |f: &Option<Fam::Flow>| {
            f.as_ref().map(|f| {
                self.state_steps += self.steps as u64;
                flatten(&evaluate(f, xs, self.steps, false).mismatch)
            })
        };
        let (gplus, gminus) = (side(&fp), side(&fm));
        let gp = match (gplus, gminus) {
            (Some(a), Some(b)) => (a - b) / (2.0 * d),
            (Some(a), None) => (a - flatten(&e.mismatch)) / d,
            (None, Some(b)) => (flatten(&e.mismatch) - b) / d,
            (None, None) => return Ok(None),
        };
        let gx = shooting::jacobian(&e);
        let n = gx.nrows();
        let mut j = gx.resize_horizontally(n + 1, 0.0);
        j.set_column(n, &gp);
        if !j.iter().all(|v| v.is_finite()) {
            return Ok(None);
        }
        Ok(Some((e, j)))
    }

    /// Unit tangent of `jac`, oriented by `reference` (`<reference, t> > 0`).
    fn tangent(&self, jac: &DMatrix<f64>, reference: &DVector<f64>) -> Option<DVector<f64>> {
        let n = jac.nrows();
        let mut b = jac.clone().resize_vertically(n + 1, 0.0);
        let row = self.weighted(reference);
        for k in 0..=n {
            b[(n, k)] = row[k];
        }
        let mut e = DVector::zeros(n + 1);
        e[n] = 1.0;
        let z = b.lu().solve(&e)?;
        let norm = self.dot(&z, &z).sqrt();
        (norm.is_finite() && norm > 0.0).then(|| z / norm)
    }

    /// Newton on `G = 0, <row, x> = value` from `guess`; the tangent of the
    /// result is oriented by `reference`. `None` when the corrector fails,
    /// an error from [`Runner::linearise`]. With `chord` (the previous
    /// point's `[G_X G_p]`) the first iterations are chord steps, one
    /// integration of the state each instead of the variational equations
    /// and two parameter neighbours (about a fifth of the cost); the
    /// accepted point is always linearised itself (its tangent,
    /// multipliers and the next chord), to the same tolerance.
    fn correct(
        &mut self,
        guess: DVector<f64>,
        row: &DVector<f64>,
        value: f64,
        reference: &DVector<f64>,
        chord: Option<&DMatrix<f64>>,
    ) -> crate::Result<Option<Node<N>>> {
        let mut x = guess;
        let mut chord = chord.filter(|j| j.ncols() == x.len()).cloned();
        let mut last = f64::INFINITY;
        let mut chord_steps = 0;
        for it in 0..=self.settings.max_corrector_iter {
            let (xs, p) = Self::from_vector(&x);
            // Chord iterations (the previous point's Jacobian, one state
            // integration each) while they contract by CHORD_CONTRACTION
            // per step; the variational linearisation where it converged
            // (for its tangent and multipliers) or where the chord is slow.
            if let Some(j) = &chord {
                let Some(e) = self.mismatch(&xs, p)? else {
                    return Ok(None);
                };
                if e.rel <= self.settings.shooting.tol || e.rel > CHORD_CONTRACTION * last {
                    chord = None;
                } else {
                    last = e.rel;
                    if it == self.settings.max_corrector_iter {
                        break;
                    }
                    let Some(dx) = Self::newton_step(j, &e, row, &x, value) else {
                        return Ok(None);
                    };
                    x += dx;
                    chord_steps += 1;
                    continue;
                }
            }
            let Some((e, jac)) = self.linearise(&xs, p)? else {
                return Ok(None);
            };
            if e.rel <= self.settings.shooting.tol {
                let Some(tangent) = self.tangent(&jac, reference) else {
                    return Ok(None);
                };
                return Ok(Some(Node {
                    xs,
                    p,
                    eval: e,
                    tangent,
                    iterations: it - chord_steps + chord_steps.div_ceil(2),
                    jac: Some(jac),
                }));
            }
            if it == self.settings.max_corrector_iter {
                break;
            }
            let Some(dx) = Self::newton_step(&jac, &e, row, &x, value) else {
                return Ok(None);
            };
            x += dx;
        }
        Ok(None)
    }

    /// The step `dx` of `[jac; row] dx = -[G; <row, x> - value]`; `None`
    /// for a singular or non-finite solve.
    fn newton_step(
        jac: &DMatrix<f64>,
        e: &Eval<N>,
        row: &DVector<f64>,
        x: &DVector<f64>,
        value: f64,
    ) -> Option<DVector<f64>> {
        let n = x.len() - 1;
        let mut b = jac.clone().resize_vertically(n + 1, 0.0);
        for k in 0..=n {
            b[(n, k)] = row[k];
        }
        let mut rhs = flatten(&e.mismatch).resize_vertically(n + 1, 0.0);
        rhs[n] = row.dot(x) - value;
        let dx = b.lu().solve(&(-rhs))?;
        dx.iter().all(|v| v.is_finite()).then_some(dx)
    }

    /// The shooting mismatch at `(xs, p)` from the state alone (no
    /// variational equations); `None` as in [`Runner::linearise`].
    fn mismatch(&mut self, xs: &[[f64; N]], p: f64) -> crate::Result<Option<Eval<N>>> {
        let Some(flow) = self.flow_at(p)? else {
            return Ok(None);
        };
        let e = evaluate(&flow, xs, self.steps, false);
        self.state_steps += self.steps as u64;
        Ok(e.rel.is_finite().then_some(e))
    }

    /// Corrected point at arclength `sigma` from `a` along `a`'s tangent.
    fn at_arclength(&mut self, a: &Node<N>, sigma: f64) -> crate::Result<Option<Node<N>>> {
        let xa = Self::to_vector(&a.xs, a.p);
        let row = self.weighted(&a.tangent);
        let value = row.dot(&xa) + sigma;
        let guess = &xa + &a.tangent * sigma;
        let t = a.tangent.clone();
        self.correct(guess, &row, value, &t, a.jac.as_ref())
    }

    /// Corrected point with `p = bound`, from a linear interpolation of `a`,
    /// `b`; from `a`'s states at `p = bound` when both have the same `p`.
    fn at_param(&mut self, a: &Node<N>, b: &Node<N>, bound: f64) -> crate::Result<Option<Node<N>>> {
        let (xa, xb) = (Self::to_vector(&a.xs, a.p), Self::to_vector(&b.xs, b.p));
        let guess = if b.p == a.p {
            let mut g = xa.clone();
            g[xa.len() - 1] = bound;
            g
        } else {
            let w = ((bound - a.p) / (b.p - a.p)).clamp(0.0, 1.0);
            &xa * (1.0 - w) + &xb * w
        };
        let mut row = DVector::zeros(xa.len());
        row[xa.len() - 1] = 1.0;
        let t = a.tangent.clone();
        self.correct(guess, &row, bound, &t, a.jac.as_ref())
    }

    /// Zero of `f` on the branch between `a` (arclength 0, value `fa`) and
    /// arclength `sb` (value `fb`, opposite sign): Illinois regula falsi.
    fn locate(
        &mut self,
        a: &Node<N>,
        sb: f64,
        fa: f64,
        fb: f64,
        f: &dyn Fn(&Node<N>) -> Option<f64>,
    ) -> crate::Result<Option<Node<N>>> {
        let (mut s0, mut f0, mut s1, mut f1) = (0.0, fa, sb, fb);
        let mut best: Option<(f64, Node<N>)> = None;
        let mut side = 0i32;
        for _ in 0..60 {
            let s = (s0 * f1 - s1 * f0) / (f1 - f0);
            let s = if s.is_finite() && s > s0.min(s1) && s < s0.max(s1) {
                s
            } else {
                0.5 * (s0 + s1)
            };
            let Some(node) = self.at_arclength(a, s)? else {
                return Ok(None);
            };
            let Some(fs) = f(&node) else {
                return Ok(None);
            };
            if best.as_ref().is_none_or(|(fb, _)| fs.abs() < fb.abs()) {
                best = Some((fs, node));
            }
            if fs == 0.0 || (s1 - s0).abs() <= 1e-10 * sb.abs() {
                break;
            }
            if fs.signum() == f0.signum() {
                (s0, f0) = (s, fs);
                if side == -1 {
                    f1 *= 0.5;
                }
                side = -1;
            } else {
                (s1, f1) = (s, fs);
                if side == 1 {
                    f0 *= 0.5;
                }
                side = 1;
            }
            if (s1 - s0).abs() <= 1e-10 * sb.abs() {
                break;
            }
        }
        Ok(best.map(|(_, n)| n))
    }

    /// The turning point of `p` on the branch between `a` (arclength 0)
    /// and arclength `sb`: golden-section search for the extremum of `p(s)`
    /// to `1e-5 sb` in `s`, so `p` is within `O((1e-5 sb)^2)` of the fold.
    /// (`p(s)` is continuous while `dp/ds` jumps slightly wherever an RK4
    /// stage of the orbit changes contact state, so the extremum of `p`,
    /// not a zero of `dp/ds`, defines the fold of the discrete map.)
    fn locate_fold(&mut self, a: &Node<N>, sb: f64) -> crate::Result<Option<Node<N>>> {
        let sign = a.tangent[a.tangent.len() - 1].signum();
        let r = 0.5 * (5f64.sqrt() - 1.0);
        let (mut lo, mut hi) = (0.0, sb);
        let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
        let (Some(mut n1), Some(mut n2)) = (self.at_arclength(a, x1)?, self.at_arclength(a, x2)?)
        else {
            return Ok(None);
        };
        for _ in 0..60 {
            if hi - lo <= 1e-5 * sb {
                break;
            }
            if sign * n1.p > sign * n2.p {
                (hi, x2, n2) = (x2, x1, n1);
                x1 = hi - r * (hi - lo);
                let Some(n) = self.at_arclength(a, x1)? else {
                    return Ok(None);
                };
                n1 = n;
            } else {
                (lo, x1, n1) = (x1, x2, n2);
                x2 = lo + r * (hi - lo);
                let Some(n) = self.at_arclength(a, x2)? else {
                    return Ok(None);
                };
                n2 = n;
            }
        }
        Ok(Some(if sign * n1.p > sign * n2.p { n1 } else { n2 }))
    }

    fn point(&self, node: &Node<N>) -> BranchPoint<N> {
        let m = node.eval.monodromy();
        let mu = multipliers(&m);
        BranchPoint {
            param: node.p,
            y0: node.xs[0],
            stable: is_stable(&mu),
            multipliers: mu,
            rms: node.eval.stats.rms(),
            mean: node.eval.stats.mean(),
            amplitude: node.eval.stats.amplitude(),
            residual: node.eval.rel,
            tangent_param: node.tangent[node.tangent.len() - 1],
            segments: node.xs.len(),
        }
    }

    /// The special points between accepted nodes `a` and `b`, located and
    /// in branch order.
    fn specials(
        &mut self,
        a: &Node<N>,
        b: &Node<N>,
        after: usize,
    ) -> crate::Result<Vec<SpecialPoint<N>>> {
        let xa = Self::to_vector(&a.xs, a.p);
        let xb = Self::to_vector(&b.xs, b.p);
        let sb = self.dot(&a.tangent, &(&xb - &xa));
        let (mu_a, mu_b) = (mu_of(&a.eval), mu_of(&b.eval));
        let mut found: Vec<(f64, Crossing, Node<N>)> = Vec::new();
        let tp = |n: &Node<N>| n.tangent[n.tangent.len() - 1];
        let sign_change = |x: f64, y: f64| x != 0.0 && y != 0.0 && x.signum() != y.signum();
        // Fold: dp/ds changes sign.
        if sign_change(tp(a), tp(b))
            && let Some(n) = self.locate_fold(a, sb)?
        {
            found.push((
                self.dot(&a.tangent, &(Self::to_vector(&n.xs, n.p) - &xa)),
                Crossing::Fold,
                n,
            ));
        }
        let (pa, pb) = (pd_test(&mu_a), pd_test(&mu_b));
        if sign_change(pa, pb)
            && let Some(n) = self.locate(a, sb, pa, pb, &|n| Some(pd_test(&mu_of(&n.eval))))?
        {
            found.push((
                self.dot(&a.tangent, &(Self::to_vector(&n.xs, n.p) - &xa)),
                Crossing::PeriodDoubling,
                n,
            ));
        }
        if let (Some(na), Some(nb)) = (ns_test(&mu_a), ns_test(&mu_b))
            && sign_change(na, nb)
            && let Some(n) = self.locate(a, sb, na, nb, &|n| ns_test(&mu_of(&n.eval)))?
        {
            found.push((
                self.dot(&a.tangent, &(Self::to_vector(&n.xs, n.p) - &xa)),
                Crossing::NeimarkSacker,
                n,
            ));
        }
        found.sort_by(|x, y| x.0.total_cmp(&y.0));
        Ok(found
            .into_iter()
            .map(|(_, kind, n)| SpecialPoint {
                kind,
                after,
                point: self.point(&n),
            })
            .collect())
    }

    /// Re-shoot `node` over the natural segments (Auto switching to
    /// multiple shooting), keeping the tangent's orientation.
    fn reshoot_multiple(&mut self, node: &Node<N>) -> crate::Result<Option<Node<N>>> {
        let Some(flow) = self.flow_at(node.p)? else {
            return Ok(None);
        };
        let m = shooting::multiple_segments(&flow, self.settings.shooting.period.max(1));
        if m <= 1 {
            return Ok(None);
        }
        let xs = segment_states(&flow, &node.xs[0], self.steps, m);
        self.state_steps += self.steps as u64;
        let mut reference = DVector::zeros(N * m + 1);
        for k in 0..N {
            reference[k] = node.tangent[k];
        }
        reference[N * m] = node.tangent[node.tangent.len() - 1];
        let guess = Self::to_vector(&xs, node.p);
        let mut row = DVector::zeros(N * m + 1);
        row[N * m] = 1.0;
        self.correct(guess, &row, node.p, &reference, None)
    }
}

fn mu_of<const N: usize>(e: &Eval<N>) -> Vec<Complex<f64>> {
    multipliers(&e.monodromy())
}

/// Continue the branch of orbits of `family` through the orbit near
/// `y_guess` at `p_range[0]`, towards increasing `p`, until it leaves
/// `p_range` (at either end), reaches the point limit, or the step falls
/// below `ds_min`.
pub fn continue_branch<const N: usize, Fam: Family<N>>(
    family: &Fam,
    p_range: [f64; 2],
    y_guess: &[f64; N],
    settings: &ContinuationSettings,
) -> crate::Result<Branch<N>> {
    let [lo, _] = check_range(family, p_range)?;
    let flow = family.flow(lo)?;
    let k = settings.shooting.period.max(1);
    let mut run = Runner {
        family,
        settings: *settings,
        steps: k * flow.period_steps(),
        var_steps: 0,
        state_steps: 0,
        range: p_range,
        outside_domain: None,
    };
    let orbit = shooting::shoot(&flow, y_guess, &settings.shooting);
    run.var_steps += (orbit.iterations as u64 + 2) * run.steps as u64;
    let empty = |end, run: &Runner<N, Fam>| Branch {
        points: Vec::new(),
        special: Vec::new(),
        end,
        variational_steps: run.var_steps,
        state_steps: run.state_steps,
    };
    if !orbit.converged {
        return Ok(empty(
            BranchEnd::NoStartOrbit {
                residual: orbit.eval.rel,
            },
            &run,
        ));
    }
    let m0 = orbit.states.len();
    let mut up = DVector::zeros(N * m0 + 1);
    up[N * m0] = 1.0;
    let guess = Runner::<N, Fam>::to_vector(&orbit.states, lo);
    let Some(cur) = run.correct(guess, &up.clone(), lo, &up, None)? else {
        return Ok(empty(
            BranchEnd::NoStartOrbit {
                residual: orbit.eval.rel,
            },
            &run,
        ));
    };
    trace(&mut run, cur)
}

/// `p_range` as `[lo, hi]`: finite, `lo < hi`, and a flow of `family` at
/// both ends (the family's error otherwise, e.g. a speed out of range).
fn check_range<const N: usize, Fam: Family<N>>(
    family: &Fam,
    p_range: [f64; 2],
) -> crate::Result<[f64; 2]> {
    let [lo, hi] = p_range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(crate::Error::invalid(
            "parameter range",
            format!("{lo}:{hi}"),
            "A:B with finite A < B",
        ));
    }
    family.flow(lo)?;
    family.flow(hi)?;
    Ok(p_range)
}

/// Follow the branch from the converged node `cur` along its tangent until
/// it leaves the runner's range `[lo, hi]`, reaches the point limit or the
/// step underflows; an error only from a parameter inside the range without
/// a flow ([`Runner::flow_at`]).
fn trace<const N: usize, Fam: Family<N>>(
    run: &mut Runner<'_, N, Fam>,
    mut cur: Node<N>,
) -> crate::Result<Branch<N>> {
    let [lo, hi] = run.range;
    let mut points = vec![run.point(&cur)];
    let mut special = Vec::new();
    let mut ds = run
        .settings
        .ds_init
        .clamp(run.settings.ds_min, run.settings.ds_max);
    let cos_turn = run.settings.max_turn.cos();
    let end = loop {
        if points.len() >= run.settings.max_points {
            break BranchEnd::MaxPoints;
        }
        run.outside_domain = None;
        let attempt = run.at_arclength(&cur, ds)?;
        // (the corrected point, whether it is the solve at a bound)
        let solved = match (attempt, run.outside_domain.take()) {
            (Some(next), _) => {
                if run.dot(&cur.tangent, &next.tangent) < cos_turn && ds > 2.0 * run.settings.ds_min
                {
                    ds *= 0.5;
                    continue;
                }
                if next.p > hi || next.p < lo {
                    let bound = if next.p > hi { hi } else { lo };
                    run.at_param(&cur, &next, bound)?.map(|b| (b, true))
                } else {
                    Some((next, false))
                }
            }
            // The corrector ran past the end of the range into parameters
            // without a flow (the range ends at the edge of the family's
            // domain): solve at that end instead.
            (None, Some(p)) => {
                let bound = if p > hi { hi } else { lo };
                run.at_param(&cur, &cur, bound)?.map(|b| (b, true))
            }
            (None, None) => None,
        };
        let ds_taken = ds;
        let Some((next, out)) = solved else {
            ds *= 0.5;
            if ds < run.settings.ds_min {
                break BranchEnd::StepTooSmall { param: cur.p };
            }
            continue;
        };
        let found = run.specials(&cur, &next, points.len() - 1)?;
        special.extend(found);
        // The tangent's turn over this step, for the next step's length.
        let turn = run.dot(&cur.tangent, &next.tangent).clamp(-1.0, 1.0).acos();
        points.push(run.point(&next));
        if out {
            break BranchEnd::Range;
        }
        ds = if next.iterations <= 2 {
            ds * 1.5
        } else if next.iterations >= 5 {
            ds * 0.6
        } else {
            ds
        };
        // At most TURN_TARGET of the largest turn expected over the next
        // step (the turn grows about linearly with the step), so steps are
        // not lengthened into a turn that rejects them.
        if turn > 0.0 {
            ds = ds.min(ds_taken * TURN_TARGET * run.settings.max_turn / turn);
        }
        ds = ds.clamp(run.settings.ds_min, run.settings.ds_max);
        cur = next;
        if run.settings.shooting.method == Method::Auto
            && cur.xs.len() == 1
            && growth(&cur.eval.monodromy()) > GROWTH_LIMIT
            && let Some(multi) = run.reshoot_multiple(&cur)?
        {
            cur = multi;
        }
    };
    Ok(Branch {
        points,
        special,
        end,
        variational_steps: run.var_steps,
        state_steps: run.state_steps,
    })
}

/// Monodromy matrix of a branch point's orbit is not kept; this helper
/// recomputes the orbit's monodromy at `p` from `y0` (single shooting).
pub fn monodromy_at<const N: usize, Fam: Family<N>>(
    family: &Fam,
    p: f64,
    y0: &[f64; N],
    period: usize,
) -> crate::Result<Mat<N>> {
    let flow = family.flow(p)?;
    let e = evaluate(&flow, &[*y0], period.max(1) * flow.period_steps(), true);
    Ok(e.monodromy())
}

/// Branch switching at a period doubling: the branch of orbits of twice
/// the period that bifurcates at `pd` (a special point of a branch computed
/// with `settings`), continued over `p_range`.
///
/// At the period doubling the period-`k` orbit has a multiplier `-1` with
/// eigenvector `v`; seen as an orbit of period `2k` it has the multiplier
/// `+1` twice (a branch point). The new branch leaves it along `v`: the
/// first point is corrected at arclength `ds_init` along `v` made
/// orthogonal to the period-`k` branch's tangent, so the corrector cannot
/// fall back onto that branch to first order (a first point that one
/// period k closes is rejected, and smaller steps and the other side are
/// tried); from there the branch is continued as any other (its first point
/// is the first orbit off the bifurcation). Continuation passes through
/// branch points as through regular points: a doubled branch that ends on
/// another period doubling may continue along the period-k orbits there.
pub fn switch_at_period_doubling<const N: usize, Fam: Family<N>>(
    family: &Fam,
    pd: &SpecialPoint<N>,
    p_range: [f64; 2],
    settings: &ContinuationSettings,
) -> crate::Result<Branch<N>> {
    if pd.kind != Crossing::PeriodDoubling {
        return Err(crate::Error::invalid(
            "special point",
            pd.kind.name(),
            "a period-doubling point",
        ));
    }
    check_range(family, p_range)?;
    let k = settings.shooting.period.max(1);
    let p = pd.point.param;
    let flow = family.flow(p)?;
    let steps_k = k * flow.period_steps();
    // The period-k branch's tangent at the point (not singular there: the
    // multiplier is -1, not +1), and the eigenvector of the multiplier -1.
    let mut run_k = Runner {
        family,
        settings: *settings,
        steps: steps_k,
        var_steps: 0,
        state_steps: 0,
        range: [p, p],
        outside_domain: None,
    };
    let mut e_p = DVector::zeros(N + 1);
    e_p[N] = 1.0;
    let guess = Runner::<N, Fam>::to_vector(&[pd.point.y0], p);
    let no_switch = |why: &str| crate::Error::invalid("period doubling", p, why.to_string());
    let node_k = run_k
        .correct(guess, &e_p.clone(), p, &e_p, None)?
        .ok_or_else(|| no_switch("a point where the period-k orbit converges"))?;
    let m = node_k.eval.monodromy();
    let a = DMatrix::from_iterator(N, N, (m + Mat::<N>::identity()).iter().copied());
    let svd = a.svd(false, true);
    let vt = svd
        .v_t
        .as_ref()
        .ok_or_else(|| no_switch("a solvable eigenproblem"))?;
    let imin = (0..N)
        .min_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]))
        .unwrap_or(0);
    let v: [f64; N] = std::array::from_fn(|c| vt[(imin, c)]);
    // The period-2k problem, with as many segments per period as before.
    let s2 = ContinuationSettings {
        shooting: ShootingSettings {
            period: 2 * k,
            ..settings.shooting
        },
        ..*settings
    };
    let steps = 2 * steps_k;
    let m2 = if pd.point.segments == 1 {
        1
    } else {
        shooting::multiple_segments(&flow, 2 * k)
    };
    let mut run = Runner {
        family,
        settings: s2,
        steps,
        var_steps: run_k.var_steps,
        state_steps: run_k.state_steps,
        range: p_range,
        outside_domain: None,
    };
    let y0 = node_k.xs[0];
    let xs = segment_states(&flow, &y0, steps, m2);
    // Directions in the 2k unknowns: the eigenvector (segment states by a
    // difference of the segment map) and the period-k branch's tangent.
    let delta = 1e-7 * y0.iter().fold(1.0, |s: f64, x| s.max(x.abs()));
    let extend = |dir: &[f64; N], dp: f64| -> crate::Result<DVector<f64>> {
        let f = family.flow(p + delta * dp)?;
        let y: [f64; N] = std::array::from_fn(|i| y0[i] + delta * dir[i]);
        let moved = segment_states(&f, &y, steps, m2);
        let mut d = (Runner::<N, Fam>::to_vector(&moved, p + delta * dp)
            - Runner::<N, Fam>::to_vector(&xs, p))
            / delta;
        if m2 == 1 {
            // Single shooting: the unknowns are exactly (y0, p).
            for i in 0..N {
                d[i] = dir[i];
            }
            d[N] = dp;
        }
        Ok(d)
    };
    let tk = &node_k.tangent;
    let t1 = extend(&std::array::from_fn(|i| tk[i]), tk[N])?;
    let mut d = extend(&v, 0.0)?;
    let t1n = t1.clone() / run.dot(&t1, &t1).sqrt();
    d -= &t1n * run.dot(&d, &t1n);
    let norm = run.dot(&d, &d).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(no_switch("an eigenvector off the period-k branch"));
    }
    let anchor = Node {
        eval: evaluate(&flow, &xs, steps, false),
        xs,
        p,
        tangent: d / norm,
        iterations: 0,
        jac: None,
    };
    // The corrector may fall back onto the period-k branch where that curves
    // strongly (it meets the hyperplane again at second order): accept only
    // an orbit that one period k does not close, trying smaller steps and
    // the other side.
    let closes_in_k = |node: &Node<N>| -> crate::Result<bool> {
        let f = family.flow(node.p)?;
        Ok(evaluate(&f, &[node.xs[0]], steps_k, false).rel < 1e-6)
    };
    let mut first = None;
    'tries: for scale in [1.0, 0.1, 0.01] {
        for sign in [1.0, -1.0] {
            let mut anchor_s = anchor.clone();
            anchor_s.tangent *= sign;
            if let Some(node) = run.at_arclength(&anchor_s, scale * settings.ds_init)?
                && !closes_in_k(&node)?
            {
                first = Some(node);
                break 'tries;
            }
        }
    }
    let first = first.ok_or_else(|| no_switch("a period-2k orbit near the bifurcation"))?;
    trace(&mut run, first)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

    /// `x'' + 2 zeta w x' + w^2 x = F cos t` on `n` RK4 steps per period
    /// `2 pi`, as a family in the amplitude `F`: its orbits lie on a straight
    /// branch. The family has flows for `F` in `domain` only; inside
    /// `broken` its flow is an error of another kind (a table that cannot be
    /// built), and above `diverges` its field is NaN (no periodic orbit).
    struct Forced {
        domain: [f64; 2],
        broken: Option<[f64; 2]>,
        diverges: f64,
    }

    struct Osc {
        force: f64,
        nan: bool,
    }

    const W: f64 = 1.7;
    const ZETA: f64 = 0.05;
    const STEPS: usize = 64;

    impl Flow<2> for Osc {
        fn step(&self) -> f64 {
            2.0 * std::f64::consts::PI / STEPS as f64
        }
        fn segment_steps(&self) -> usize {
            STEPS
        }
        fn segments(&self) -> usize {
            1
        }
        fn field(&self, j: usize, y: &[f64; 2]) -> [f64; 2] {
            if self.nan {
                return [f64::NAN; 2];
            }
            let t = j as f64 * 0.5 * self.step();
            [
                y[1],
                self.force * t.cos() - 2.0 * ZETA * W * y[1] - W * W * y[0],
            ]
        }
        fn jacobian(&self, _j: usize, _y: &[f64; 2]) -> Mat<2> {
            Mat::<2>::new(0.0, 1.0, -W * W, -2.0 * ZETA * W)
        }
    }

    impl Family<2> for Forced {
        type Flow = Osc;
        fn flow(&self, p: f64) -> crate::Result<Osc> {
            if !(p >= self.domain[0] && p <= self.domain[1]) {
                return Err(Error::invalid(
                    "force",
                    p,
                    format!("a number in [{}, {}]", self.domain[0], self.domain[1]),
                ));
            }
            if let Some([a, b]) = self.broken
                && p > a
                && p < b
            {
                return Err(Error::invalid("excitation table", p, "a table that fits"));
            }
            Ok(Osc {
                force: p,
                nan: p > self.diverges,
            })
        }
    }

    fn family() -> Forced {
        Forced {
            domain: [0.0, 2.0],
            broken: None,
            diverges: f64::INFINITY,
        }
    }

    fn branch(f: &Forced, range: [f64; 2]) -> crate::Result<Branch<2>> {
        continue_branch(f, range, &[0.0, 0.0], &ContinuationSettings::default())
    }

    #[test]
    fn a_range_inside_the_domain_ends_on_its_bound() {
        let b = branch(&family(), [0.2, 1.5]).unwrap();
        assert_eq!(b.end, BranchEnd::Range);
        assert_eq!(b.points.first().unwrap().param, 0.2);
        assert_eq!(b.points.last().unwrap().param, 1.5);
        assert!(b.points.iter().all(|p| p.stable && p.residual <= 1e-10));
    }

    /// A range that ends on the edge of the family's domain reaches it: the
    /// parameter difference there is one-sided, and a corrector past the
    /// edge gives way to the solve at the bound. (Both used to fail quietly
    /// on the flow error beyond the edge: the branch ended "step too small"
    /// just short of 2.0.)
    #[test]
    fn a_range_that_ends_on_the_edge_of_the_domain_reaches_it() {
        let b = branch(&family(), [0.2, 2.0]).unwrap();
        assert_eq!(
            b.end,
            BranchEnd::Range,
            "last at {}",
            b.points.last().unwrap().param
        );
        assert_eq!(b.points.last().unwrap().param, 2.0);
        let b = branch(&family(), [0.0, 1.0]).unwrap();
        assert_eq!(b.end, BranchEnd::Range);
        assert_eq!(b.points.first().unwrap().param, 0.0);
    }

    /// A parameter of the range without a flow is the family's error, not
    /// the end of the branch (it used to end "step too small" before 0.9
    /// with exit 0, as if no periodic orbit existed there).
    #[test]
    fn a_flow_error_inside_the_range_is_returned() {
        let f = Forced {
            broken: Some([0.9, 1.0]),
            ..family()
        };
        let e = branch(&f, [0.2, 1.5]).unwrap_err();
        assert!(e.to_string().contains("invalid excitation table"), "{e}");
        // Both ends are checked before any work.
        let e = branch(&family(), [0.2, 3.0]).unwrap_err();
        assert!(e.to_string().contains("invalid force = 3"), "{e}");
        let e = branch(&family(), [-1.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("invalid force = -1"), "{e}");
    }

    /// Where no periodic orbit exists the corrector fails down to the
    /// smallest step: the documented end of a branch, reported as data.
    #[test]
    fn no_nearby_orbit_ends_the_branch_as_data() {
        let f = Forced {
            diverges: 1.0,
            ..family()
        };
        let b = branch(&f, [0.2, 1.5]).unwrap();
        let BranchEnd::StepTooSmall { param } = b.end else {
            panic!("{:?}", b.end);
        };
        assert!(param <= 1.0 && param > 0.99, "{param}");
        assert!(b.points.iter().all(|p| p.param <= 1.0));
    }
}

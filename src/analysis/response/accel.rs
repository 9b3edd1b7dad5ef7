//! Extrapolation of the automatic transient to its limit (docs/model.md
//! section 22): the Poincare points one system period apart approach the
//! steady state geometrically, at the rate of the slowest modes once the
//! faster ones have died out. Their differences then obey a linear
//! recurrence of order 1 (one real mode) or 2 (a pair), fitted by least
//! squares, whose fixed point is the limit the integration would reach
//! after many more periods. The transient jumps there and goes on, so the
//! steady state is still certified by the unchanged residual test of
//! `convergence`; a fit that does not hold, a recurrence that does not
//! contract or a limit beyond the test's own bound on the distance to the
//! limit is not used.

use super::convergence::rel_dist;

/// System-period points a fit reads (four differences: two equations of
/// each of two lags for the recurrence of order 2).
pub(crate) const FIT_POINTS: usize = 5;

/// Largest relative residual of the fitted recurrence: the differences
/// must follow it to within this fraction, or the faster modes have not
/// died out yet.
const FIT_TOL: f64 = 0.05;

/// Largest modulus of a fitted root: the recurrence must contract.
const MAX_ROOT: f64 = 0.999;

/// The extrapolated limit of the system-period points `x` (oldest first,
/// [`FIT_POINTS`] of them), or `None` when no recurrence of order 1 or 2
/// fits them (module docs). `bound` is the largest relative distance
/// (as [`rel_dist`]) from the newest point that the limit may lie at: the
/// residual test's bound on the distance to the limit.
pub(crate) fn extrapolate(x: &[[f64; 6]; FIT_POINTS], bound: f64) -> Option<[f64; 6]> {
    let u: [[f64; 6]; FIT_POINTS - 1] = std::array::from_fn(|i| sub(&x[i + 1], &x[i]));
    let limit = order_one(&u, &x[FIT_POINTS - 1]).or_else(|| {
        order_two(
            &u,
            &x[FIT_POINTS - 1],
            &x[FIT_POINTS - 2],
            &x[FIT_POINTS - 3],
        )
    })?;
    let finite = limit.iter().all(|v| v.is_finite());
    (finite && rel_dist(&limit, &x[FIT_POINTS - 1]) <= bound).then_some(limit)
}

/// `u_{i+1} = lambda u_i` over the last three differences: the limit
/// `x_n + lambda / (1 - lambda) u_{n-1}`.
fn order_one(u: &[[f64; 6]; FIT_POINTS - 1], last: &[f64; 6]) -> Option<[f64; 6]> {
    let (mut num, mut den, mut rhs) = (0.0, 0.0, 0.0);
    for j in 1..FIT_POINTS - 2 {
        num += dot(&u[j + 1], &u[j]);
        den += dot(&u[j], &u[j]);
        rhs += dot(&u[j + 1], &u[j + 1]);
    }
    // (Comparisons written so that NaN fails them.)
    let spans = den > 0.0;
    if !spans {
        return None;
    }
    let lambda = num / den;
    // Residual of the fit: |b|^2 - lambda^2 |a|^2 (least squares).
    let res2 = (rhs - lambda * num).max(0.0);
    if !(res2 <= FIT_TOL * FIT_TOL * rhs && lambda.abs() <= MAX_ROOT) {
        return None;
    }
    let g = lambda / (1.0 - lambda);
    let d = &u[FIT_POINTS - 2];
    Some(std::array::from_fn(|k| last[k] + g * d[k]))
}

/// `u_{i+2} + a1 u_{i+1} + a0 u_i = 0` over the four differences: the limit
/// `(x_n + a1 x_{n-1} + a0 x_{n-2}) / (1 + a1 + a0)`.
fn order_two(
    u: &[[f64; 6]; FIT_POINTS - 1],
    last: &[f64; 6],
    prev: &[f64; 6],
    prev2: &[f64; 6],
) -> Option<[f64; 6]> {
    // Columns c0 = [u0; u1], c1 = [u1; u2]; right-hand side b = -[u2; u3].
    let (mut g00, mut g01, mut g11, mut h0, mut h1, mut bb) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for j in 0..2 {
        let (c0, c1, b) = (&u[j], &u[j + 1], &u[j + 2]);
        g00 += dot(c0, c0);
        g01 += dot(c0, c1);
        g11 += dot(c1, c1);
        h0 -= dot(c0, b);
        h1 -= dot(c1, b);
        bb += dot(b, b);
    }
    let det = g00 * g11 - g01 * g01;
    let independent = det > 1e-12 * g00 * g11;
    if !independent {
        return None;
    }
    let a0 = (h0 * g11 - h1 * g01) / det;
    let a1 = (g00 * h1 - g01 * h0) / det;
    // Least-squares residual |b|^2 - a . h.
    let res2 = (bb - (a0 * h0 + a1 * h1)).max(0.0);
    let holds = res2 <= FIT_TOL * FIT_TOL * bb;
    if !holds {
        return None;
    }
    let disc = a1 * a1 - 4.0 * a0;
    let root = if disc < 0.0 {
        a0.sqrt()
    } else {
        (a1.abs() + disc.sqrt()) / 2.0
    };
    let p1 = 1.0 + a1 + a0;
    let contracts = root <= MAX_ROOT && p1 > 0.0;
    if !contracts {
        return None;
    }
    Some(std::array::from_fn(|k| {
        (last[k] + a1 * prev[k] + a0 * prev2[k]) / p1
    }))
}

fn sub(a: &[f64; 6], b: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|k| a[k] - b[k])
}

fn dot(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points `x* + sum_m c_m lambda_m^k` of a linear map with the given
    /// modes (complex pairs as rotation-contractions).
    fn points(limit: [f64; 6], rho: f64, turn: f64, fast: f64) -> [[f64; 6]; FIT_POINTS] {
        std::array::from_fn(|k| {
            let k = k as f64;
            let (c, s) = ((turn * k).cos(), (turn * k).sin());
            let r = rho.powf(k);
            // A third mode (none when `fast` is 0).
            let f = if fast > 0.0 { fast.powf(k) } else { 0.0 };
            [
                limit[0] + 1e-2 * r * c + 5e-3 * f,
                limit[1] + 1e-2 * r * s,
                limit[2] - 2e-3 * r * c,
                limit[3] + 5e-3 * r * (c + s),
                limit[4],
                limit[5] + 3e-3 * r * s - 5e-3 * f,
            ]
        })
    }

    #[test]
    fn a_slow_pair_extrapolates_to_its_limit() {
        let limit = [1.0, -0.5, 0.25, 0.1, 2.0, -1.0];
        let x = points(limit, 0.97, 0.4, 0.0);
        let e = extrapolate(&x, 1.0).expect("a pair fits");
        assert!(rel_dist(&e, &limit) < 1e-12, "{e:?}");
        // One real mode.
        let x = points(limit, 0.95, 0.0, 0.0);
        let e = extrapolate(&x, 1.0).expect("a mode fits");
        assert!(rel_dist(&e, &limit) < 1e-12, "{e:?}");
    }

    #[test]
    fn a_fit_that_does_not_hold_or_a_far_limit_is_refused() {
        let limit = [1.0, -0.5, 0.25, 0.1, 2.0, -1.0];
        // A third, faster mode still present: no recurrence of order 2 fits.
        let x = points(limit, 0.97, 0.4, 0.6);
        assert!(extrapolate(&x, 1.0).is_none());
        // A limit beyond the bound.
        let x = points(limit, 0.97, 0.4, 0.0);
        let far = rel_dist(&limit, &x[FIT_POINTS - 1]);
        assert!(extrapolate(&x, 0.5 * far).is_none());
        // Growing points do not contract.
        let x = points(limit, 1.05, 0.4, 0.0);
        assert!(extrapolate(&x, 1e9).is_none());
        // Converged points: nothing to fit.
        let x = [limit; FIT_POINTS];
        assert!(extrapolate(&x, 1.0).is_none());
    }
}

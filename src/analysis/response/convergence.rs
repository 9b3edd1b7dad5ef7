//! Convergence of the Poincare points (the residual of the automatic
//! transient) and the period label of a window.

use super::Period;

/// Relative distance between two Poincare points (infinity norm over the
/// larger point's infinity norm, floored at 1e-9).
pub(super) fn rel_dist(a: &[f64; 6], b: &[f64; 6]) -> f64 {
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
pub(crate) const ROUNDING_FLOOR: f64 = 1e-12;

/// [`ROUNDING_FLOOR`] of a transient that extrapolates (`super::accel`):
/// an extrapolation can land the points within the round-off of the
/// integration itself, which over a long system period (the e-axle's 61
/// `Tp` of about 300 steps each) sits at 1e-11 and need not contract, so
/// the residual test would never see them converge; four orders of
/// magnitude below the default tolerance, a drift of this size changes no
/// reported figure.
pub(crate) const EXTRAPOLATED_ROUNDING_FLOOR: f64 = 1e-10;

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
    /// Distances below this count as converged to rounding.
    floor: f64,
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
    /// system period, contraction `rho_per_sys` per system period and the
    /// rounding floor `floor` ([`ROUNDING_FLOOR`] or
    /// [`EXTRAPOLATED_ROUNDING_FLOOR`]).
    pub(crate) fn new(max_p: usize, rho_per_sys: f64, stride: usize, floor: f64) -> Self {
        let cap = 2 * BLOCK + max_p * stride + 1;
        ResidualTracker {
            max_p,
            floor,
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
            if (recent <= 0.999 * older || recent <= self.floor) && rho < 1.0 {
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
pub(super) fn period_of(points: &[[f64; 6]], tol: f64, max_p: u32) -> Period {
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
            let mut t = ResidualTracker::new(max_p, 0.7, stride, ROUNDING_FLOOR);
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

//! Phasing search: the best and worst `phi2` over one phasing range with the
//! full dynamic model as the objective.
//!
//! The objective is multimodal in `phi2` (paper Figs. 2, 15, 17), so the
//! search is a coarse parallel grid over `[0, Phi_2)` followed by Brent's
//! bracketed 1-D method (argmin's `BrentOpt`) in the cells around the best
//! grid points (local minima of the periodic grid). Every measure is periodic
//! with period `Phi_2`, so brackets may cross the ends of the range; results
//! are reduced back into `[0, Phi_2)`.

use super::objective::{BandEval, BandObjective};
use crate::analysis::sweep::Progress;
use crate::error::{Error, Result};
use crate::model::GearTrain;
use crate::par::try_map_in_order;
use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentOpt;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Search controls.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct SearchSettings {
    /// Grid points over one period.
    pub grid_points: usize,
    /// Local minima of the grid refined by Brent's method (the maximum too);
    /// 0 evaluates the grid only (a coarse screen).
    pub refine: usize,
    /// Absolute tolerance of Brent's method, as a fraction of the period.
    pub xtol: f64,
    /// Iteration cap of each Brent run.
    pub max_iters: u64,
}

impl Default for SearchSettings {
    fn default() -> Self {
        SearchSettings {
            grid_points: 16,
            refine: 2,
            xtol: 1e-3,
            max_iters: 40,
        }
    }
}

impl SearchSettings {
    /// Validate.
    pub fn check(&self) -> Result<()> {
        if self.grid_points < 3 {
            return Err(Error::invalid(
                "grid_points",
                self.grid_points,
                "an integer >= 3",
            ));
        }
        if !(self.xtol.is_finite() && self.xtol > 0.0 && self.xtol < 0.5) {
            return Err(Error::invalid("xtol", self.xtol, "a number in (0, 0.5)"));
        }
        Ok(())
    }
}

/// Result of a periodic 1-D minimisation (and maximisation).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct PeriodicOptimum {
    /// Argument of the smallest value found, in `[0, period)`.
    pub best_x: f64,
    /// Smallest value found.
    pub best: f64,
    /// Argument of the largest value found, in `[0, period)`.
    pub worst_x: f64,
    /// Largest value found.
    pub worst: f64,
    /// Value at `x = 0`.
    pub at_zero: f64,
    /// The coarse grid `(x, f(x))`, ascending in `x`, plus every refined evaluation.
    pub evaluations: Vec<(f64, f64)>,
}

/// The objective of one Brent run replayed from its start: the values its
/// earlier requests got, in call order; the first call beyond them is its
/// next request, noted in `ask` (and the run stopped there).
struct Replay<'a> {
    seen: &'a [(f64, f64)],
    sign: f64,
    calls: &'a AtomicUsize,
    ask: &'a Mutex<Option<f64>>,
}

impl CostFunction for Replay<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> std::result::Result<f64, argmin::core::Error> {
        let k = self.calls.fetch_add(1, Ordering::Relaxed);
        match self.seen.get(k) {
            Some(&(seen_x, v)) => {
                // Brent is deterministic: a replay asks what the run asked.
                assert_eq!(seen_x.to_bits(), x.to_bits(), "Brent replay diverged");
                Ok(self.sign * v)
            }
            None => {
                *self.ask.lock().expect("ask lock") = Some(*x);
                Err(argmin::core::Error::msg("evaluation pending"))
            }
        }
    }
}

/// One Brent run on `sign * f` in `[a, b]`, replayed against the values
/// `seen` of its earlier requests: `Some(x)` when it asks for `f(x)` next,
/// `None` when it has finished.
fn replay(
    (sign, a, b): (f64, f64, f64),
    s: &SearchSettings,
    period: f64,
    seen: &[(f64, f64)],
) -> Result<Option<f64>> {
    let calls = AtomicUsize::new(0);
    let ask = Mutex::new(None);
    let problem = Replay {
        seen,
        sign,
        calls: &calls,
        ask: &ask,
    };
    let solver = BrentOpt::new(a, b).set_tolerance(1e-8, s.xtol * period);
    let res = Executor::new(problem, solver)
        .configure(|st| st.max_iters(s.max_iters))
        .run()
        .map(drop);
    let asked = *ask.lock().expect("ask lock");
    match (res, asked) {
        (Err(_), Some(x)) => Ok(Some(x)),
        (Ok(_), _) => Ok(None),
        (Err(e), None) => Err(Error::invalid(
            "phasing search",
            e,
            "a converging Brent search",
        )),
    }
}

/// Brent runs `runs` (`(sign, a, b)`: minimise `sign * f` in `[a, b]`) in
/// lockstep: each round every unfinished run is replayed up to its next
/// request, and the requests of the round are evaluated together by
/// `batch` (one value per argument, in order), so a batch can run its
/// arguments side by side (the phasings of one sweep in SIMD lanes). Each
/// run sees the values `f` gives it, so it takes the path it takes alone.
/// Returns every evaluation `(x, f(x))` of every run, run by run in call
/// order.
fn brent_lockstep(
    batch: &(dyn Fn(&[f64]) -> Result<Vec<f64>> + Sync),
    runs: &[(f64, f64, f64)],
    s: &SearchSettings,
    period: f64,
) -> Result<Vec<(f64, f64)>> {
    let mut seen: Vec<Vec<(f64, f64)>> = vec![Vec::new(); runs.len()];
    let mut done = vec![false; runs.len()];
    loop {
        let mut asks: Vec<(usize, f64)> = Vec::new();
        for (r, &run) in runs.iter().enumerate() {
            if done[r] {
                continue;
            }
            match replay(run, s, period, &seen[r])? {
                Some(x) => asks.push((r, x)),
                None => done[r] = true,
            }
        }
        if asks.is_empty() {
            return Ok(seen.into_iter().flatten().collect());
        }
        let xs: Vec<f64> = asks.iter().map(|a| a.1).collect();
        let values = batch(&xs)?;
        for (&(r, x), v) in asks.iter().zip(values) {
            seen[r].push((x, v));
        }
    }
}

/// Minimise and maximise the `period`-periodic `f` over one period: a
/// parallel grid of `s.grid_points` values `k period / n`, then Brent in the
/// cells `[x_{k-1}, x_{k+1}]` around the `s.refine` lowest local minima of the
/// grid and around its maximum. Deterministic: the grid is evaluated in
/// parallel but collected in order, and the refinements run in a fixed order.
pub fn optimise_periodic(
    f: &(dyn Fn(f64) -> Result<f64> + Sync),
    period: f64,
    s: &SearchSettings,
) -> Result<PeriodicOptimum> {
    s.check()?;
    if !(period.is_finite() && period > 0.0) {
        return Err(Error::invalid("period", period, "a number > 0"));
    }
    let xs = periodic_grid(period, s.grid_points);
    let values = try_map_in_order(xs.par_iter(), |&x| f(x))?;
    optimise_periodic_from(f, period, s, &values)
}

/// The grid `k period / n`, `k = 0..n`.
pub fn periodic_grid(period: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| k as f64 * period / n as f64).collect()
}

/// [`optimise_periodic`] with the grid values `values` at
/// [`periodic_grid`]`(period, values.len())` already known. The Brent runs
/// around the minima and the maximum run in lockstep, the evaluations of
/// each round in parallel; each run is deterministic.
pub fn optimise_periodic_from(
    f: &(dyn Fn(f64) -> Result<f64> + Sync),
    period: f64,
    s: &SearchSettings,
    values: &[f64],
) -> Result<PeriodicOptimum> {
    let batch = |xs: &[f64]| try_map_in_order(xs.par_iter(), |&x| f(x));
    optimise_periodic_batched(&batch, period, s, values)
}

/// [`optimise_periodic_from`] with the evaluations of each round of the
/// Brent runs (one per unfinished run) made together by `batch`, which
/// returns one value per argument, in order: results equal those of `f`
/// evaluated one argument at a time.
pub fn optimise_periodic_batched(
    batch: &(dyn Fn(&[f64]) -> Result<Vec<f64>> + Sync),
    period: f64,
    s: &SearchSettings,
    values: &[f64],
) -> Result<PeriodicOptimum> {
    let n = values.len();
    if n < 3 {
        return Err(Error::invalid("grid_points", n, "an integer >= 3"));
    }
    let xs = periodic_grid(period, n);
    let cell = period / n as f64;
    // Local minima of the periodic grid, lowest first (ties by index).
    let mut minima: Vec<usize> = (0..n)
        .filter(|&k| values[k] <= values[(k + n - 1) % n] && values[k] <= values[(k + 1) % n])
        .collect();
    minima.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    let kmax = (0..n).fold(0, |a, k| if values[k] > values[a] { k } else { a });
    // refine = 0 is a coarse screen: the grid only.
    let runs: Vec<(f64, f64, f64)> = if s.refine > 0 {
        minima
            .iter()
            .take(s.refine)
            .map(|&k| (1.0, k))
            .chain(std::iter::once((-1.0, kmax)))
            .map(|(sign, k)| (sign, xs[k] - cell, xs[k] + cell))
            .collect()
    } else {
        Vec::new()
    };
    // Every evaluation of the runs is kept; the extremes are read from
    // them with the grid below, so the runs' own results are not needed.
    let log = brent_lockstep(batch, &runs, s, period)?;
    let reduce = |x: f64| {
        let r = x.rem_euclid(period);
        if r >= period { 0.0 } else { r }
    };
    let mut evaluations: Vec<(f64, f64)> = xs.iter().copied().zip(values.iter().copied()).collect();
    let mut extra: Vec<(f64, f64)> = log.into_iter().map(|(x, v)| (reduce(x), v)).collect();
    // Sorted, as the grid is, for the report.
    extra.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    evaluations.extend(extra);
    // The extremes of every evaluation, grid first (ties keep the earlier):
    // a run towards one extremum can pass a point beyond the other (a
    // narrow peak beside the minimum), so the runs aimed at an extremum do
    // not bound it alone.
    let e0 = evaluations[0];
    let (best, worst) = evaluations.iter().fold((e0, e0), |(b, w), &e| {
        (if e.1 < b.1 { e } else { b }, if e.1 > w.1 { e } else { w })
    });
    Ok(PeriodicOptimum {
        best_x: reduce(best.0),
        best: best.1,
        worst_x: reduce(worst.0),
        worst: worst.1,
        at_zero: values[0],
        evaluations,
    })
}

/// The phasing search of one design on one band objective.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct PhaseSearch {
    /// Phasing range `Phi_2`.
    pub phasing_range: f64,
    /// Optimum and worst phasing with their objective values.
    pub optimum: PeriodicOptimum,
    /// `(J_worst - J_best) / J_worst * 100`.
    pub reduction_vs_worst_pct: f64,
    /// `(J(0) - J_best) / J(0) * 100`: the gain over the as-drawn mounting.
    pub reduction_vs_zero_pct: f64,
    /// Objective evaluations (each is one sweep of the band per direction).
    pub evaluations: usize,
    /// Every evaluation, ascending in `phi2` (reduced into `[0, Phi_2)`).
    #[serde(skip)]
    pub evals: Vec<BandEval>,
    /// Largest spread over the evaluated phasings at any single speed of the
    /// branch-averaged weighted RMS, `max_k (max - min) / max * 100` (%).
    pub max_speed_spread_pct: f64,
}

impl PhaseSearch {
    /// The evaluation at the best phasing.
    pub fn best_eval(&self) -> &BandEval {
        self.pick(self.optimum.best)
    }

    /// The evaluation at the worst phasing.
    pub fn worst_eval(&self) -> &BandEval {
        self.pick(self.optimum.worst)
    }

    /// The evaluation at `phi2 = 0` (the as-drawn mounting).
    pub fn zero_eval(&self) -> &BandEval {
        self.evals
            .iter()
            .find(|e| e.phi2 == 0.0)
            .unwrap_or(&self.evals[0])
    }

    fn pick(&self, value: f64) -> &BandEval {
        self.evals
            .iter()
            .min_by(|a, b| {
                (a.value - value)
                    .abs()
                    .total_cmp(&(b.value - value).abs())
                    .then(a.phi2.total_cmp(&b.phi2))
            })
            .expect("a search evaluates at least the grid")
    }
}

/// Search `phi2` over `[0, Phi_2)` for `train` with `objective`, given the
/// evaluations `grid` at [`periodic_grid`]`(Phi_2, grid.len())` (from the
/// speed-grid refinement): Brent around the grid's minima and maximum.
pub fn search_phase(
    train: &GearTrain,
    objective: &BandObjective,
    grid: Vec<BandEval>,
    s: &SearchSettings,
    y0: &[f64; 6],
    progress: Progress,
) -> Result<PhaseSearch> {
    s.check()?;
    let range = train.phasing().phasing_range;
    let values: Vec<f64> = grid.iter().map(|e| e.value).collect();
    let record = Mutex::new(grid);
    // One round of the Brent runs is one sweep of its phasings, which run
    // side by side in lanes (results as one evaluation per phasing).
    let batch = |phis: &[f64]| -> Result<Vec<f64>> {
        let reduced: Vec<f64> = phis.iter().map(|p| p.rem_euclid(range)).collect();
        let evals = objective.eval_many(train, &reduced, y0, progress)?;
        let values = evals.iter().map(|e| e.value).collect();
        record.lock().expect("record lock").extend(evals);
        Ok(values)
    };
    let opt = optimise_periodic_batched(&batch, range, s, &values)?;
    let pct = |a: f64, b: f64| if a > 0.0 { (a - b) / a * 100.0 } else { 0.0 };
    let mut evals = record.into_inner().expect("record lock");
    evals.sort_by(|a, b| a.phi2.total_cmp(&b.phi2).then(a.value.total_cmp(&b.value)));
    let means: Vec<Vec<f64>> = evals.iter().map(BandEval::mean).collect();
    let max_speed_spread_pct = (0..objective.speeds.len())
        .map(|k| {
            let (lo, hi) = means
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(v[k]), h.max(v[k]))
                });
            pct(hi, lo)
        })
        .fold(0.0, f64::max);
    Ok(PhaseSearch {
        phasing_range: range,
        reduction_vs_worst_pct: pct(opt.worst, opt.best),
        reduction_vs_zero_pct: pct(opt.at_zero, opt.best),
        evaluations: opt.evaluations.len(),
        optimum: opt,
        evals,
        max_speed_spread_pct,
    })
}

/// Phasings reachable with `positions` key or spline positions: gear 3 can
/// be clocked by whole multiples of `360 / positions` degrees, which is
/// `k z3 / positions` of its pitch; reduced into `[0, Phi_2)`, sorted, unique.
pub fn achievable_phasings(z3: u32, positions: u32, phasing_range: f64) -> Vec<f64> {
    let mut v: Vec<f64> = (0..positions)
        .map(|k| {
            let phi = (k as f64 * z3 as f64 / positions as f64).rem_euclid(1.0);
            let r = phi.rem_euclid(phasing_range);
            if (phasing_range - r) < 1e-12 { 0.0 } else { r }
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn finds_the_optimum_of_a_multimodal_periodic_function() {
        let period = 0.2;
        // Three unequal minima per period; the global one is not on the grid.
        let f = |x: f64| -> Result<f64> {
            let t = 2.0 * PI * x / period;
            Ok(1.0 + 0.3 * t.cos() + 0.12 * (3.0 * t + 1.0).cos() + 0.05 * (5.0 * t + 0.3).sin())
        };
        let fine: Vec<(f64, f64)> = (0..200_000)
            .map(|k| {
                let x = k as f64 * period / 200_000.0;
                (x, f(x).unwrap())
            })
            .collect();
        let truth_min = fine
            .iter()
            .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { *b } else { a });
        let truth_max = fine.iter().fold(
            (0.0, f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { *b } else { a },
        );
        let s = SearchSettings {
            grid_points: 12,
            refine: 3,
            xtol: 1e-5,
            max_iters: 100,
        };
        let o = optimise_periodic(&f, period, &s).unwrap();
        assert!(
            (o.best - truth_min.1).abs() < 1e-9,
            "{} vs {}",
            o.best,
            truth_min.1
        );
        assert!(
            (o.best_x - truth_min.0).abs() < 1e-4 * period,
            "{} vs {}",
            o.best_x,
            truth_min.0
        );
        assert!((o.worst - truth_max.1).abs() < 1e-9);
        assert!((o.at_zero - f(0.0).unwrap()).abs() < 1e-15);
    }

    /// A cost function that logs every evaluation (one Brent run alone).
    struct Logged<'a> {
        f: &'a dyn Fn(f64) -> f64,
        sign: f64,
        log: &'a Mutex<Vec<(f64, f64)>>,
    }

    impl CostFunction for Logged<'_> {
        type Param = f64;
        type Output = f64;
        fn cost(&self, x: &f64) -> std::result::Result<f64, argmin::core::Error> {
            let v = (self.f)(*x);
            self.log.lock().unwrap().push((*x, v));
            Ok(self.sign * v)
        }
    }

    #[test]
    fn brent_runs_in_lockstep_take_the_paths_they_take_alone() {
        let period = 0.2;
        let f = |x: f64| {
            let t = 2.0 * PI * x / period;
            1.0 + 0.3 * t.cos() + 0.12 * (3.0 * t + 1.0).cos() + 0.05 * (5.0 * t + 0.3).sin()
        };
        let s = SearchSettings::default();
        let runs = [
            (1.0, 0.07, 0.12),
            (1.0, -0.03, 0.02),
            (-1.0, 0.15, 0.21),
            (1.0, 0.0, 0.05),
        ];
        // Each run alone, with argmin driving it.
        let mut alone = Vec::new();
        for &(sign, a, b) in &runs {
            let log = Mutex::new(Vec::new());
            let problem = Logged {
                f: &f,
                sign,
                log: &log,
            };
            let solver = BrentOpt::new(a, b).set_tolerance(1e-8, s.xtol * period);
            Executor::new(problem, solver)
                .configure(|st| st.max_iters(s.max_iters))
                .run()
                .unwrap();
            alone.extend(log.into_inner().unwrap());
        }
        // In lockstep: the same evaluations, bit for bit and in the same
        // order per run, at most one per unfinished run and round.
        let rounds = Mutex::new(Vec::new());
        let batch = |xs: &[f64]| -> Result<Vec<f64>> {
            rounds.lock().unwrap().push(xs.len());
            Ok(xs.iter().map(|&x| f(x)).collect())
        };
        let together = brent_lockstep(&batch, &runs, &s, period).unwrap();
        let bits = |v: &[(f64, f64)]| -> Vec<(u64, u64)> {
            v.iter().map(|(x, y)| (x.to_bits(), y.to_bits())).collect()
        };
        assert_eq!(bits(&together), bits(&alone));
        let rounds = rounds.into_inner().unwrap();
        assert!(rounds.iter().all(|&n| (1..=runs.len()).contains(&n)));
        assert_eq!(rounds.iter().sum::<usize>(), alone.len());
        assert!(rounds[0] == runs.len() && rounds.len() < alone.len());
        // An error of the objective is the search's error.
        let failing = |_: &[f64]| -> Result<Vec<f64>> { Err(Error::invalid("x", 1, "fine")) };
        assert!(brent_lockstep(&failing, &runs, &s, period).is_err());
    }

    #[test]
    fn the_extremes_bound_every_evaluation() {
        // A narrow peak beside the minimum (as J can wiggle in phi_2 at low
        // speeds): the run towards the minimum meets a point above the
        // grid's maximum, which must become the worst phasing.
        let s = SearchSettings {
            grid_points: 12,
            refine: 1,
            xtol: 1e-4,
            max_iters: 100,
        };
        let smooth = |x: f64| 1.0 + 0.1 * (2.0 * PI * x).cos();
        let plain = optimise_periodic(&|x| Ok(smooth(x)), 1.0, &s).unwrap();
        // One of the first points the minimum's run tries (a golden-section
        // point of its cell, the farthest from the minimum at 0.5).
        let x_peak = plain.evaluations[12..]
            .iter()
            .map(|&(x, _)| x)
            .filter(|x| (x - 0.5).abs() < 1.0 / 12.0)
            .fold(0.5_f64, |a, x| {
                if (x - 0.5).abs() > (a - 0.5).abs() {
                    x
                } else {
                    a
                }
            });
        let f = move |x: f64| -> Result<f64> {
            Ok(smooth(x) + 0.5 * (-((x - x_peak) / 2e-3).powi(2)).exp())
        };
        let o = optimise_periodic(&f, 1.0, &s).unwrap();
        assert!(
            o.evaluations.iter().any(|&(_, v)| v > 1.2),
            "the peak was not met"
        );
        for &(x, v) in &o.evaluations {
            assert!(
                o.best <= v && v <= o.worst,
                "{v} at {x} outside [{}, {}]",
                o.best,
                o.worst
            );
        }
        assert_eq!(f(o.worst_x).unwrap(), o.worst);
        assert_eq!(f(o.best_x).unwrap(), o.best);
    }

    #[test]
    fn errors_of_the_objective_surface() {
        let f = |x: f64| -> Result<f64> {
            if x > 0.05 {
                Err(Error::invalid("x", x, "small"))
            } else {
                Ok(x)
            }
        };
        assert!(optimise_periodic(&f, 0.2, &SearchSettings::default()).is_err());
        assert!(
            optimise_periodic(
                &|x| Ok(x),
                0.2,
                &SearchSettings {
                    grid_points: 2,
                    ..Default::default()
                }
            )
            .is_err()
        );
    }

    #[test]
    fn achievable_positions() {
        // 40/20: Phi_2 = 0.5; 6 spline teeth on a 20-tooth gear: k 20/6 = k 3.333 -> frac 0, 1/3, 2/3 -> mod 0.5: 0, 1/6, 1/3.
        let v = achievable_phasings(20, 6, 0.5);
        assert_eq!(v.len(), 3);
        assert!((v[1] - 1.0 / 6.0).abs() < 1e-12 && (v[2] - 1.0 / 3.0).abs() < 1e-12);
        // A key (one position) gives only phi2 = 0.
        assert_eq!(achievable_phasings(20, 1, 0.5), vec![0.0]);
    }
}

//! The band objective of the phasing advice, defined once (docs/advice.md).
//!
//! `J(phi2) = mean over the speeds k of the band and over the sweep
//! directions d of sum_i w_i RMS_i(Omega1_k, phi2, d)`, with the RMS of the
//! six states `[q1, q2, q3, q1', q2', q3']` over each point's measurement
//! window and the design's weights `w_i`. The sweeps are continuation
//! sweeps: each speed starts from the previous speed's final state; the
//! run-up starts from the design's initial state at the lowest speed, the
//! run-down from the run-up's last state at the highest speed
//! ([`Directions::Both`], the default). `Up` and `Down` use one branch,
//! `Independent` starts every point from the initial state (the first
//! release's objective).
//!
//! The speeds are uniform in input rpm (equivalently in `Omega1`, which is
//! proportional to it), both band ends included. [`converge_grid`] refines
//! them (every interval halved, so each grid contains the previous one)
//! until `J` and the reduction against the worst phasing stop moving.

use crate::analysis::lanes;
use crate::analysis::response::OrderAmplitude;
use crate::analysis::sweep::{Direction, Progress, Sweep, SweepPoint, sweep, sweep_pair};
use crate::design::memo;
use crate::design::steady::{self, Source};
use crate::error::{Error, Result};
use crate::input::{
    Directions, ObjectiveSpec, OrderAggregate, OrderObjective, OrderQuantity, SteadyState,
};
use crate::model::GearTrain;
use crate::settings::SimSettings;
use serde::Serialize;

/// The sweep that realises `d`.
pub fn sweep_of(d: Directions) -> Sweep {
    match d {
        Directions::Both => Sweep::Both,
        Directions::Up => Sweep::Up,
        Directions::Down => Sweep::Down,
        Directions::Independent => Sweep::Independent,
    }
}

/// One speed of one branch of an evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct BranchPoint {
    /// Stage-1 dimensionless mesh frequency.
    pub omega1: f64,
    /// Weighted RMS `sum_i w_i RMS_i` (dimensionless).
    pub value: f64,
    /// RMS of the six states `[q1, q2, q3, q1', q2', q3']`.
    pub rms: [f64; 6],
    /// Dynamic mesh force per stage (standard deviation, units `k_im b_n`).
    pub mesh_force_std_dev: [f64; 2],
    /// Mesh deflection per stage about its mean (units `b_n`).
    pub deflection_std_dev: [f64; 2],
    /// Kinematic dynamic transmission error per stage about its mean (units `b_n`).
    pub dte_std_dev: [f64; 2],
    /// Largest dimensionless mesh force per stage over the window (units `k_im b_n`).
    pub mesh_force_max: [f64; 2],
    /// Mean dimensionless mesh force per stage (the static mesh force).
    pub mesh_force_mean: [f64; 2],
    /// Fraction of the window with tooth separation, per stage.
    pub contact_loss: [f64; 2],
    /// Whether the point's transient converged to its tolerance (always
    /// for an orbit).
    pub converged: bool,
    /// How the steady state was found (omitted from JSON for the integration).
    #[serde(default, skip_serializing_if = "Source::is_integration")]
    pub source: Source,
    /// The mesh-order amplitudes of the point (an order objective's; empty
    /// and omitted from JSON otherwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub orders: Vec<OrderAmplitude>,
}

impl BranchPoint {
    fn new(p: &SweepPoint, weights: &[f64; 6], measure: &Measure) -> Self {
        BranchPoint {
            omega1: p.omega1,
            value: match measure {
                Measure::Rms => weighted(&p.rms.to_array(), weights),
                Measure::Orders(m) => m.level(&p.orders),
            },
            orders: match measure {
                Measure::Rms => Vec::new(),
                Measure::Orders(_) => p.orders.clone(),
            },
            rms: p.rms.to_array(),
            mesh_force_std_dev: p.mesh_force_std_dev,
            deflection_std_dev: p.deflection_std_dev,
            dte_std_dev: p.dte_std_dev,
            mesh_force_max: p.mesh_force_max,
            mesh_force_mean: p.mesh_force_mean,
            contact_loss: p.separation_fraction,
            converged: p.converged,
            source: Source::Integration,
        }
    }

    /// Dynamic factor per stage: largest over mean (= static) mesh force; 1
    /// for an unloaded mesh.
    pub fn dynamic_factor(&self) -> [f64; 2] {
        std::array::from_fn(|s| {
            if self.mesh_force_mean[s] > 0.0 {
                self.mesh_force_max[s] / self.mesh_force_mean[s]
            } else {
                1.0
            }
        })
    }
}

/// What a band objective measures at each point and how it combines the
/// points (docs/advice.md section 1b).
#[derive(Debug, Clone, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Measure {
    /// `sum_i w_i RMS_i`, averaged over the speeds and branches (default).
    #[default]
    Rms,
    /// Mesh-order levels.
    Orders(OrderMeasure),
}

impl Measure {
    /// Whether this is [`Measure::Rms`] (serde's skip test: an RMS objective
    /// serialises as before).
    pub fn is_rms(&self) -> bool {
        *self == Measure::Rms
    }

    /// The measure of a design's `[advisor] objective` on `band` (Omega1)
    /// of `train`: the speed range converted to Omega1, refused on a
    /// dimensionless design or outside the band.
    pub fn of(spec: &ObjectiveSpec, train: &GearTrain, band: [f64; 2]) -> Result<Measure> {
        let ObjectiveSpec::Orders(o) = spec else {
            return Ok(Measure::Rms);
        };
        let omega_range = match o.speed_range_rpm {
            None => None,
            Some([lo, hi]) => {
                let Some(p) = train.physical.as_ref() else {
                    return Err(Error::invalid(
                        "advisor.speed_range_rpm",
                        format!("[{lo}, {hi}]"),
                        "a physical design (a dimensionless one has no rpm)",
                    ));
                };
                let range = [p.omega1_from_rpm(lo), p.omega1_from_rpm(hi)];
                if range[1] < band[0] || range[0] > band[1] {
                    return Err(Error::invalid(
                        "advisor.speed_range_rpm",
                        format!("[{lo}, {hi}]"),
                        format!(
                            "a range overlapping the operating band [{}, {}] rpm",
                            p.rpm_from_omega1(band[0]),
                            p.rpm_from_omega1(band[1])
                        ),
                    ));
                }
                Some(range)
            }
        };
        Ok(Measure::Orders(OrderMeasure {
            spec: o.clone(),
            omega_range,
        }))
    }

    /// The highest mesh order it needs measured (0 for none).
    pub fn max_order(&self) -> u32 {
        match self {
            Measure::Rms => 0,
            Measure::Orders(m) => m.spec.max_order(),
        }
    }

    /// Whether the point at `omega1` counts (inside the speed range).
    fn counts(&self, omega1: f64) -> bool {
        match self {
            Measure::Orders(OrderMeasure {
                omega_range: Some([lo, hi]),
                ..
            }) => omega1 >= *lo && omega1 <= *hi,
            _ => true,
        }
    }

    /// `J` of the counted points' values: their mean (RMS), their largest
    /// (order peak) or the square root of their mean square (order energy).
    fn combine(&self, values: impl Iterator<Item = f64>) -> f64 {
        let (mut n, mut sum, mut sum_sq, mut max) = (0usize, 0.0, 0.0, 0.0f64);
        for v in values {
            n += 1;
            sum += v;
            sum_sq += v * v;
            max = max_keeping_nan(max, v);
        }
        if n == 0 {
            return 0.0;
        }
        match self {
            Measure::Rms => sum / n as f64,
            Measure::Orders(m) => match m.spec.aggregate {
                OrderAggregate::Peak => max,
                OrderAggregate::Energy => (sum_sq / n as f64).sqrt(),
            },
        }
    }
}

impl Measure {
    /// [`Measure::combine`] of `(value, weight)` pairs: the weighted mean
    /// (RMS), the largest of the points that weigh more than 0 (order
    /// peak) or the root of the weighted mean square (order energy).
    fn combine_weighted(&self, points: impl Iterator<Item = (f64, f64)>) -> f64 {
        let (mut total, mut sum, mut sum_sq, mut max) = (0.0, 0.0, 0.0, 0.0f64);
        for (v, w) in points {
            if w <= 0.0 {
                continue;
            }
            total += w;
            sum += w * v;
            sum_sq += w * v * v;
            max = max_keeping_nan(max, v);
        }
        if total == 0.0 {
            return 0.0;
        }
        match self {
            Measure::Rms => sum / total,
            Measure::Orders(m) => match m.spec.aggregate {
                OrderAggregate::Peak => max,
                OrderAggregate::Energy => (sum_sq / total).sqrt(),
            },
        }
    }
}

/// The larger of `a` and `b`, NaN when either is (`f64::max` would drop a
/// NaN and report the other).
fn max_keeping_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// An order objective resolved for one train: the design's settings and
/// the speeds that count as Omega1.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct OrderMeasure {
    /// The design's `[advisor]` order objective.
    #[serde(flatten)]
    pub spec: OrderObjective,
    /// The speeds that count, Omega1 `[lo, hi]` (all when `None`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub omega_range: Option<[f64; 2]>,
}

impl OrderMeasure {
    /// One point's level of the chosen orders and stages: the largest
    /// amplitude (peak) or the root of their summed squares (energy), in um
    /// or N for a physical design (so that the stages add in one unit),
    /// else in `b_n` or `k_im b_n`.
    pub fn level(&self, orders: &[OrderAmplitude]) -> f64 {
        let chosen = orders
            .iter()
            .filter(|o| self.spec.stages.contains(&o.stage) && self.spec.orders.contains(&o.order))
            .map(|o| match self.spec.quantity {
                OrderQuantity::Dte => o.dte_um.unwrap_or(o.dte),
                OrderQuantity::Force => o.force_n.unwrap_or(o.force),
            });
        match self.spec.aggregate {
            OrderAggregate::Peak => chosen.fold(0.0, max_keeping_nan),
            OrderAggregate::Energy => chosen.map(|a| a * a).sum::<f64>().sqrt(),
        }
    }

    /// The objective in words, e.g. "orders 1 and 2 of stages 1 and 2,
    /// dynamic mesh force, peak over 2000-16000 rpm", `band` the speeds
    /// that count as text.
    pub fn phrase(&self, band: &str) -> String {
        let list = |v: Vec<String>| match v.len() {
            1 => v[0].clone(),
            n => format!("{} and {}", v[..n - 1].join(", "), v[n - 1]),
        };
        let orders = list(self.spec.orders.iter().map(u32::to_string).collect());
        let stages = list(self.spec.stages.iter().map(u8::to_string).collect());
        format!(
            "order{} {orders} of stage{} {stages}, {}, {} over {band}",
            if self.spec.orders.len() > 1 { "s" } else { "" },
            if self.spec.stages.len() > 1 { "s" } else { "" },
            self.spec.quantity.words(),
            match self.spec.aggregate {
                OrderAggregate::Peak => "peak",
                OrderAggregate::Energy => "energy mean",
            }
        )
    }

    /// The unit of [`OrderMeasure::level`] and its dB reference.
    pub fn unit(&self, physical: bool) -> &'static str {
        match (self.spec.quantity, physical) {
            (OrderQuantity::Dte, true) => "um",
            (OrderQuantity::Force, true) => "N",
            (OrderQuantity::Dte, false) => "b_n",
            (OrderQuantity::Force, false) => "k_m b_n",
        }
    }
}

/// A reduction of a level by `pct` % as dB: `-20 log10(1 - pct / 100)`
/// (an increase for a negative `pct`).
pub fn db_of_reduction(pct: f64) -> f64 {
    -20.0 * (1.0 - pct / 100.0).max(1e-12).log10()
}

/// The uncertainty in dB of a reduction of `pct` % +/- `pp` percentage
/// points: the larger distance from its dB to the dB of either end.
pub fn db_uncertainty(pct: f64, pp: f64) -> f64 {
    let mid = db_of_reduction(pct);
    (db_of_reduction(pct + pp) - mid).max(mid - db_of_reduction(pct - pp))
}

/// `sum_i w_i x_i`.
pub fn weighted(rms: &[f64; 6], weights: &[f64; 6]) -> f64 {
    rms.iter().zip(weights).map(|(v, w)| v * w).sum()
}

/// The objective at one phasing, with every branch.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct BandEval {
    /// Phasing (cycles).
    pub phi2: f64,
    /// The branches in the order run (up before down), each in ascending speed.
    pub branches: Vec<(Direction, Vec<BranchPoint>)>,
    /// `J`: mean of the weighted RMS over speeds and branches.
    pub value: f64,
}

impl BandEval {
    /// Per speed, the worse (larger) weighted RMS of the branches: the high
    /// branch a reviewer must plan for.
    pub fn worse(&self) -> Vec<f64> {
        self.per_speed(f64::max)
    }

    /// Per speed, the mean weighted RMS over the branches.
    pub fn mean(&self) -> Vec<f64> {
        let n = self.branches.len() as f64;
        self.per_speed(|a, b| a + b)
            .into_iter()
            .map(|v| v / n)
            .collect()
    }

    fn per_speed(&self, f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
        let first = &self.branches[0].1;
        (0..first.len())
            .map(|k| {
                self.branches[1..]
                    .iter()
                    .fold(first[k].value, |acc, (_, b)| f(acc, b[k].value))
            })
            .collect()
    }

    /// Every point of every branch.
    pub fn points(&self) -> impl Iterator<Item = &BranchPoint> {
        self.branches.iter().flat_map(|(_, b)| b.iter())
    }

    /// Points whose transient did not converge.
    pub fn unconverged(&self) -> usize {
        self.points().filter(|p| !p.converged).count()
    }

    /// Points found as `source` (see [`crate::design::steady`]).
    pub fn count(&self, source: Source) -> usize {
        self.points().filter(|p| p.source == source).count()
    }

    /// The points by source when the objective shot them, `None` when
    /// every point was integrated by an objective that does not shoot.
    pub fn steady_counts(&self) -> Option<steady::SteadyCounts> {
        (self.count(Source::Integration) < self.points().count()).then(|| steady::SteadyCounts {
            orbits: self.count(Source::Orbit),
            fallbacks: self.count(Source::Fallback),
            skipped: self.count(Source::Skipped),
        })
    }

    /// Largest dynamic factor per stage over the band and the branches, with
    /// the `Omega1` where it occurs.
    pub fn max_dynamic_factor(&self) -> [(f64, f64); 2] {
        std::array::from_fn(|s| {
            self.points()
                .map(|p| (p.dynamic_factor()[s], p.omega1))
                .fold(
                    (f64::NEG_INFINITY, 0.0),
                    |a, b| if b.0 > a.0 { b } else { a },
                )
        })
    }

    /// Largest contact-loss fraction per stage over the band and the branches.
    pub fn max_contact_loss(&self) -> [f64; 2] {
        std::array::from_fn(|s| self.points().map(|p| p.contact_loss[s]).fold(0.0, f64::max))
    }

    /// Largest contact-loss fraction per stage with the `Omega1` where it
    /// first occurs (0 and the first speed when the teeth never separate).
    pub fn max_contact_loss_at(&self) -> [(f64, f64); 2] {
        std::array::from_fn(|s| {
            let first = self.points().next().map_or(0.0, |p| p.omega1);
            self.points()
                .map(|p| (p.contact_loss[s], p.omega1))
                .fold((0.0, first), |a, b| if b.0 > a.0 { b } else { a })
        })
    }

    /// Largest relative difference between the branches at any speed,
    /// `(max - min) / max` (0 with one branch): where coexisting solutions show.
    pub fn hysteresis(&self) -> Vec<f64> {
        let hi = self.per_speed(f64::max);
        let lo = self.per_speed(f64::min);
        hi.iter()
            .zip(&lo)
            .map(|(h, l)| if *h > 0.0 { (h - l) / h } else { 0.0 })
            .collect()
    }
}

/// The band objective: speeds, weights, directions and the simulation settings.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct BandObjective {
    /// Stage-1 dimensionless mesh frequencies, ascending, uniform, both band ends.
    pub speeds: Vec<f64>,
    /// Weights of the six RMS values.
    pub weights: [f64; 6],
    /// Sweep directions.
    pub directions: Directions,
    /// Simulation settings of every point.
    pub settings: SimSettings,
    /// How the steady states are found, resolved: `integrate` (what
    /// [`BandObjective::uniform`] gives; omitted from JSON) or `shooting`
    /// ([`BandObjective::with_steady_state`]).
    #[serde(
        default = "SteadyState::integrate",
        skip_serializing_if = "SteadyState::is_integrate"
    )]
    pub steady_state: SteadyState,
    /// What each point contributes and how the band combines the points:
    /// the weighted RMS (default, omitted from JSON) or mesh-order levels
    /// ([`BandObjective::with_measure`]).
    #[serde(default, skip_serializing_if = "Measure::is_rms")]
    pub measure: Measure,
    /// A load case's time share over the speed (docs/advice.md section
    /// 1c): points `[Omega1, weight]`, ascending, linear between them and 0
    /// outside; `J` weights each speed by it ([`BandObjective::with_speed_weights`]).
    /// `None` (omitted from JSON): every speed alike.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_weights: Option<Vec<[f64; 2]>>,
}

/// Default weights: RMS of `q1'` and `q2'` (the paper's vibration intensity).
pub const DEFAULT_WEIGHTS: [f64; 6] = [0.0, 0.0, 0.0, 1.0, 1.0, 0.0];

impl BandObjective {
    /// `n` speeds uniform over `band = [lo, hi]` (Omega1), both ends; the
    /// middle only for `n = 1` or a single-speed band.
    pub fn uniform(
        band: [f64; 2],
        n: usize,
        weights: [f64; 6],
        directions: Directions,
        settings: SimSettings,
    ) -> Result<Self> {
        let [lo, hi] = band;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
            return Err(Error::invalid(
                "operating band (Omega1)",
                format!("[{lo}, {hi}]"),
                "0 < lo <= hi",
            ));
        }
        if n == 0 {
            return Err(Error::invalid("advisor.speeds", 0, "an integer >= 1"));
        }
        if weights.iter().any(|w| !w.is_finite() || *w < 0.0) || weights.iter().all(|w| *w == 0.0) {
            return Err(Error::invalid(
                "advisor.weights",
                format!("{weights:?}"),
                "six finite weights >= 0, not all zero",
            ));
        }
        // Converged periodic points are measured over whole orbits only,
        // and their transients extrapolate to the orbit.
        let settings = SimSettings {
            periodic_window: true,
            extrapolate_transient: true,
            ..settings
        };
        let speeds = if n == 1 || lo == hi {
            vec![0.5 * (lo + hi)]
        } else {
            (0..n)
                .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                .collect()
        };
        // At one speed every direction is the same simulation from the
        // initial state (a run-down from the run-up's last state would only
        // continue the same orbit), so it runs once.
        let directions = if speeds.len() == 1 {
            Directions::Independent
        } else {
            directions
        };
        Ok(BandObjective {
            speeds,
            weights,
            directions,
            settings,
            steady_state: SteadyState::Integrate,
            measure: Measure::Rms,
            speed_weights: None,
        })
    }

    /// The same objective with the speeds weighted by `points` (`[Omega1,
    /// weight]`, ascending, weights >= 0): at least one counted speed of
    /// the grid must weigh more than 0.
    pub fn with_speed_weights(mut self, points: Vec<[f64; 2]>) -> Result<Self> {
        self.speed_weights = Some(points);
        if !self
            .speeds
            .iter()
            .any(|&w| self.measure.counts(w) && self.speed_weight(w) > 0.0)
        {
            return Err(Error::invalid(
                "load_case.speed_weights",
                "no weight at the objective's speeds",
                "weights > 0 at some speed of the case's band (and of advisor.speed_range_rpm)",
            ));
        }
        Ok(self)
    }

    /// The weight of the speed `omega1` (1 without speed weights).
    pub fn speed_weight(&self, omega1: f64) -> f64 {
        self.speed_weights
            .as_ref()
            .map_or(1.0, |w| crate::input::linear_zero_outside(w, omega1))
    }

    /// The same objective measuring `measure`: an order measure has the
    /// windows sum its orders (`SimSettings::orders`), and at least one
    /// speed of the grid must count.
    pub fn with_measure(mut self, measure: Measure) -> Result<Self> {
        self.settings.orders = measure.max_order();
        if !self.speeds.iter().any(|&w| measure.counts(w)) {
            return Err(Error::invalid(
                "advisor.speed_range_rpm",
                "no speed of the grid",
                "a range that holds at least one speed of the objective's grid (widen it, or \
                 set more advisor.speeds)",
            ));
        }
        self.measure = measure;
        Ok(self)
    }

    /// The same objective finding its steady states as `mode` says:
    /// `auto` resolved for `train` on this band
    /// ([`steady::auto_uses_orbits`]), `integrate` or `shooting` as given.
    pub fn with_steady_state(mut self, mode: SteadyState, train: &GearTrain) -> Self {
        let shoot = match mode {
            SteadyState::Auto => steady::auto_uses_orbits(train, self.band(), &self.settings),
            SteadyState::Integrate => false,
            SteadyState::Shooting => true,
        };
        self.steady_state = if shoot {
            SteadyState::Shooting
        } else {
            SteadyState::Integrate
        };
        self
    }

    /// The band `[lo, hi]` (Omega1).
    pub fn band(&self) -> [f64; 2] {
        [self.speeds[0], self.speeds[self.speeds.len() - 1]]
    }

    /// The same objective with every speed interval halved (`2 n - 1`
    /// speeds, containing the current ones).
    pub fn refined(&self) -> Self {
        let n = self.speeds.len();
        let mut o = self.clone();
        if n >= 2 {
            o.speeds = (0..2 * n - 1)
                .map(|i| {
                    if i % 2 == 0 {
                        self.speeds[i / 2]
                    } else {
                        0.5 * (self.speeds[i / 2] + self.speeds[i / 2 + 1])
                    }
                })
                .collect();
        }
        o
    }

    /// Simulations per evaluation.
    pub fn simulations(&self) -> usize {
        let branches = if self.directions == Directions::Both {
            2
        } else {
            1
        };
        branches * self.speeds.len()
    }

    /// Evaluate every branch at `phi2` (reduced into `[0, 1)`) for `train`
    /// from the initial state `y0`.
    pub fn eval(
        &self,
        train: &GearTrain,
        phi2: f64,
        y0: &[f64; 6],
        progress: Progress,
    ) -> Result<BandEval> {
        let mut e = self.eval_many(train, &[phi2], y0, progress)?;
        Ok(e.remove(0))
    }

    /// [`BandObjective::eval`] at each of `phis`, in order: one sweep of
    /// all phasings, whose continuation lines run side by side in SIMD
    /// lanes (results identical to one evaluation per phasing).
    pub fn eval_many(
        &self,
        train: &GearTrain,
        phis: &[f64],
        y0: &[f64; 6],
        progress: Progress,
    ) -> Result<Vec<BandEval>> {
        let reduced: Vec<f64> = phis.iter().map(|&p| reduced_phasing(p)).collect();
        memo::remembered(self, train, y0, &reduced, progress, |missing| {
            self.eval_reduced(train, missing, y0, progress)
        })
    }

    /// [`BandObjective::eval_many`] at phasings already reduced into
    /// `[0, 1)`, integrated (nothing remembered).
    fn eval_reduced(
        &self,
        train: &GearTrain,
        reduced: &[f64],
        y0: &[f64; 6],
        progress: Progress,
    ) -> Result<Vec<BandEval>> {
        // An order measure reads orders the windows must measure (what
        // `with_measure` sets; a hand-built objective may not).
        if self.settings.orders < self.measure.max_order() {
            return Err(Error::invalid(
                "orders",
                self.settings.orders,
                format!(
                    "at least {} for the objective's orders (BandObjective::with_measure sets it)",
                    self.measure.max_order()
                ),
            ));
        }
        let (pts, sources) = if self.steady_state == SteadyState::Shooting {
            steady::sweep_orbits(
                train,
                &self.speeds,
                reduced,
                sweep_of(self.directions),
                &self.settings,
                y0,
                progress,
            )?
        } else {
            let pts = sweep(
                train,
                &self.speeds,
                reduced,
                sweep_of(self.directions),
                &self.settings,
                y0,
                progress,
            )?;
            let sources = vec![Source::Integration; pts.len()];
            (pts, sources)
        };
        Ok(self.evals_from(reduced, &pts, &sources))
    }

    /// The evaluations at the phasings `reduced` (in `[0, 1)`) from their
    /// sweep points `pts` (by phasing, then direction, then sweep order)
    /// and how each was found.
    fn evals_from(&self, reduced: &[f64], pts: &[SweepPoint], sources: &[Source]) -> Vec<BandEval> {
        let n = self.speeds.len();
        let per_phi = pts.len() / reduced.len().max(1);
        reduced
            .iter()
            .zip(
                pts.chunks(per_phi.max(1))
                    .zip(sources.chunks(per_phi.max(1))),
            )
            .map(|(&phi, (pts, sources))| {
                let mut branches = Vec::new();
                for (chunk, src) in pts.chunks(n).zip(sources.chunks(n)) {
                    let dir = chunk[0].direction;
                    let mut b: Vec<BranchPoint> = chunk
                        .iter()
                        .zip(src)
                        .map(|(p, &source)| BranchPoint {
                            source,
                            ..BranchPoint::new(p, &self.weights, &self.measure)
                        })
                        .collect();
                    if dir == Direction::Down {
                        b.reverse();
                    }
                    branches.push((dir, b));
                }
                let value = match self.measure {
                    // Speed weights: every measure on the weighted points.
                    _ if self.speed_weights.is_some() => self.measure.combine_weighted(
                        branches
                            .iter()
                            .flat_map(|(_, b)| b.iter())
                            .filter(|p| self.measure.counts(p.omega1))
                            .map(|p| (p.value, self.speed_weight(p.omega1))),
                    ),
                    // Summed and divided as before (the same bits).
                    Measure::Rms => {
                        let total: f64 = branches
                            .iter()
                            .flat_map(|(_, b)| b.iter().map(|p| p.value))
                            .sum();
                        total / (branches.len() * n) as f64
                    }
                    _ => self.measure.combine(
                        branches
                            .iter()
                            .flat_map(|(_, b)| b.iter())
                            .filter(|p| self.measure.counts(p.omega1))
                            .map(|p| p.value),
                    ),
                };
                BandEval {
                    phi2: phi,
                    branches,
                    value,
                }
            })
            .collect()
    }

    /// `(self.eval(..), self.refined().eval(..))` at one phasing, bit for
    /// bit: with the integration, the two continuation lines walk their
    /// shared speeds side by side in lanes ([`sweep_pair`]) on one thread
    /// when the pool is busy with other jobs ([`lanes::free_threads`]);
    /// else the two evaluations run in parallel.
    pub fn eval_with_refined(
        &self,
        train: &GearTrain,
        phi2: f64,
        y0: &[f64; 6],
        progress: Progress,
    ) -> (Result<BandEval>, Result<BandEval>) {
        let fine = self.refined();
        let phi = reduced_phasing(phi2);
        // A remembered evaluation of either: each by itself (the other
        // integrates alone), as in parallel.
        let remembered = memo::holds(self, train, y0, phi) || memo::holds(&fine, train, y0, phi);
        if self.steady_state == SteadyState::Shooting || lanes::free_threads() >= 2 || remembered {
            return rayon::join(
                || self.eval(train, phi2, y0, progress),
                || fine.eval(train, phi2, y0, progress),
            );
        }
        let (c, f) = sweep_pair(
            train,
            &self.speeds,
            &fine.speeds,
            phi,
            sweep_of(self.directions),
            &self.settings,
            y0,
            progress,
        );
        let one = |o: &BandObjective, pts: Result<Vec<SweepPoint>>| -> Result<BandEval> {
            let pts = pts?;
            let sources = vec![Source::Integration; pts.len()];
            let e = o.evals_from(&[phi], &pts, &sources).remove(0);
            memo::remember(o, train, y0, phi, &e);
            Ok(e)
        };
        (one(self, c), one(&fine, f))
    }

    /// `J(phi2)`.
    pub fn value(&self, train: &GearTrain, phi2: f64, y0: &[f64; 6]) -> Result<f64> {
        Ok(self.eval(train, phi2, y0, &|_| {})?.value)
    }
}

/// `phi2` reduced into `[0, 1)` (a value that rounds up to 1 is 0).
fn reduced_phasing(phi2: f64) -> f64 {
    let p = phi2.rem_euclid(1.0);
    if p >= 1.0 { 0.0 } else { p }
}

/// Controls of the speed-grid refinement (`[advisor]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct GridSettings {
    /// A fixed speed count (`advisor.speeds`): no refinement.
    pub fixed: Option<usize>,
    /// Stop when `J` at every phasing of the grid changes by at most this
    /// much on refinement (%, relative).
    pub objective_tol_pct: f64,
    /// ... and the grid reduction against the worst phasing by at most this
    /// much (percentage points).
    pub reduction_tol_pp: f64,
    /// Largest speed count tried.
    pub max_speeds: usize,
}

impl Default for GridSettings {
    fn default() -> Self {
        GridSettings {
            fixed: None,
            objective_tol_pct: 0.5,
            reduction_tol_pp: 0.5,
            max_speeds: 513,
        }
    }
}

/// Fewest speeds of the automatic grid.
pub const MIN_SPEEDS: usize = 17;
/// Most speeds of the automatic starting grid.
pub const MAX_START_SPEEDS: usize = 65;

/// Starting speed count of the refinement: at least [`MIN_SPEEDS`], and
/// enough that every resonance condition inside the band (`conditions`,
/// Omega1) lies between samples of its own, i.e. the spacing is at most half
/// the smallest gap between neighbouring conditions and the band ends, up to
/// [`MAX_START_SPEEDS`] (refinement goes on from there).
pub fn start_speeds(band: [f64; 2], conditions: &[f64]) -> usize {
    let [lo, hi] = band;
    if hi <= lo {
        return 1;
    }
    let mut marks: Vec<f64> = conditions
        .iter()
        .copied()
        .filter(|w| *w > lo && *w < hi)
        .collect();
    marks.push(lo);
    marks.push(hi);
    marks.sort_by(f64::total_cmp);
    let gap = marks
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|g| *g > 1e-9 * (hi - lo))
        .fold(hi - lo, f64::min);
    let n = ((hi - lo) / (0.5 * gap)).ceil() as usize + 1;
    n.clamp(MIN_SPEEDS, MAX_START_SPEEDS)
}

/// One refinement step: the best and worst phasing of the coarse grid's
/// phasing grid, evaluated on the coarse grid and on the grid with every
/// interval halved.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct GridLevel {
    /// Speeds of the coarse grid.
    pub speeds: usize,
    /// Speeds of the finer grid.
    pub finer_speeds: usize,
    /// The two phasings compared (best and worst of the coarse phasing grid).
    pub phi2: [f64; 2],
    /// `J` at them on the coarse grid.
    pub values: [f64; 2],
    /// `J` at them on the finer grid.
    pub finer_values: [f64; 2],
    /// `(J(worst) - J(best)) / J(worst) * 100` on the coarse grid (%).
    pub reduction_pct: f64,
    /// Largest relative change of `J` at the two phasings (%).
    pub change_objective_pct: f64,
    /// Change of the reduction (pp).
    pub change_reduction_pp: f64,
}

/// The refined grid and its evaluations at the phasing grid.
#[derive(Debug, Clone)]
pub struct ConvergedGrid {
    /// The objective on the chosen grid: the coarse grid of the last
    /// refinement step, whose error the finer grid measured.
    pub objective: BandObjective,
    /// Evaluations at the phasing grid on the chosen grid.
    pub evals: Vec<BandEval>,
    /// Every refinement step, coarsest first (the last one checks the chosen grid).
    pub levels: Vec<GridLevel>,
    /// Whether the tolerances were met.
    pub converged: bool,
    /// Why the refinement stopped, in words.
    pub reason: String,
}

/// `(J_hi - J_lo) / J_hi * 100`, 0 for `J_hi <= 0`.
pub fn reduction_pct(worst: f64, best: f64) -> f64 {
    if worst > 0.0 {
        (worst - best) / worst * 100.0
    } else {
        0.0
    }
}

/// Relative change of `b` against `a` (%).
fn rel_change(a: f64, b: f64) -> f64 {
    if a.abs() > 0.0 {
        (b - a).abs() / a.abs() * 100.0
    } else {
        0.0
    }
}

/// Evaluate the phasings `phis` (in parallel, in SIMD lanes) on `objective`.
pub fn eval_all(
    objective: &BandObjective,
    train: &GearTrain,
    phis: &[f64],
    y0: &[f64; 6],
    progress: Progress,
) -> Result<Vec<BandEval>> {
    if phis.is_empty() {
        return Ok(Vec::new());
    }
    objective.eval_many(train, phis, y0, progress)
}

/// Indices of the smallest and the largest value (first on ties).
fn extremes(values: &[f64]) -> (usize, usize) {
    let lo = (0..values.len()).fold(0, |a, k| if values[k] < values[a] { k } else { a });
    let hi = (0..values.len()).fold(0, |a, k| if values[k] > values[a] { k } else { a });
    (lo, hi)
}

/// Refine the speed grid of `start`. On a grid of `n` speeds the whole
/// phasing grid `phis` is evaluated; its best and worst phasings are then
/// evaluated on the grid with every interval halved (`2 n - 1` speeds).
/// When `J` there changes by at most `g.objective_tol_pct` and the
/// reduction between them by at most `g.reduction_tol_pp`, the `n`-speed
/// grid is chosen (its error is what the finer grid measured); otherwise the
/// finer grid becomes the next `n`. Stops unconverged when the finer grid
/// would exceed `g.max_speeds`. With `g.fixed` the grid is evaluated once
/// and not refined.
pub fn converge_grid(
    start: BandObjective,
    train: &GearTrain,
    phis: &[f64],
    y0: &[f64; 6],
    g: &GridSettings,
    progress: Progress,
) -> Result<ConvergedGrid> {
    let mut objective = start;
    let mut levels: Vec<GridLevel> = Vec::new();
    let mut evals = eval_all(&objective, train, phis, y0, progress)?;
    loop {
        let values: Vec<f64> = evals.iter().map(|e| e.value).collect();
        let (kb, kw) = extremes(&values);
        let pair = [phis[kb], phis[kw]];
        let here = [values[kb], values[kw]];
        let n = objective.speeds.len();
        if let Some(fixed) = g.fixed {
            return Ok(ConvergedGrid {
                objective,
                evals,
                levels,
                converged: false,
                reason: format!("fixed speed count (advisor.speeds = {fixed}), not refined"),
            });
        }
        if n < 2 {
            return Ok(ConvergedGrid {
                objective,
                evals,
                levels,
                converged: true,
                reason: "a single speed: the band objective is exact, nothing to refine".into(),
            });
        }
        if 2 * n - 1 > g.max_speeds {
            return Ok(ConvergedGrid {
                objective,
                evals,
                levels,
                converged: false,
                reason: format!(
                    "not converged: the next grid ({} speeds) exceeds advisor.max_speeds = {}",
                    2 * n - 1,
                    g.max_speeds
                ),
            });
        }
        let finer = objective.refined();
        let check = eval_all(&finer, train, &pair, y0, progress)?;
        let there = [check[0].value, check[1].value];
        let dj = rel_change(there[0], here[0]).max(rel_change(there[1], here[1]));
        let dr = (reduction_pct(there[1], there[0]) - reduction_pct(here[1], here[0])).abs();
        levels.push(GridLevel {
            speeds: n,
            finer_speeds: finer.speeds.len(),
            phi2: pair,
            values: here,
            finer_values: there,
            reduction_pct: reduction_pct(here[1], here[0]),
            change_objective_pct: dj,
            change_reduction_pp: dr,
        });
        if dj <= g.objective_tol_pct && dr <= g.reduction_tol_pp {
            return Ok(ConvergedGrid {
                objective,
                evals,
                levels,
                converged: true,
                reason: format!(
                    "converged: {n} speeds; {} speeds change J by at most {dj:.3} % and the \
                     reduction by {dr:.3} pp (tolerances {} %, {} pp)",
                    finer.speeds.len(),
                    g.objective_tol_pct,
                    g.reduction_tol_pp
                ),
            });
        }
        // The finer grid becomes the next level: the whole phasing grid on it,
        // reusing the two evaluations just made.
        let rest: Vec<f64> = phis
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != kb && *k != kw)
            .map(|(_, p)| *p)
            .collect();
        let mut more = eval_all(&finer, train, &rest, y0, progress)?.into_iter();
        let mut check = check.into_iter();
        let (cb, cw) = (check.next(), check.next());
        let mut next = Vec::with_capacity(phis.len());
        for k in 0..phis.len() {
            next.push(if k == kb {
                cb.clone().expect("best evaluated")
            } else if k == kw {
                cw.clone().expect("worst evaluated")
            } else {
                more.next().expect("evaluated")
            });
        }
        evals = next;
        objective = finer;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obj(n: usize) -> BandObjective {
        BandObjective::uniform(
            [0.5, 1.5],
            n,
            DEFAULT_WEIGHTS,
            Directions::Both,
            SimSettings::default(),
        )
        .unwrap()
    }

    #[test]
    fn refinement_keeps_every_speed_and_halves_intervals() {
        let o = obj(5);
        let r = o.refined();
        assert_eq!(r.speeds.len(), 9);
        for (k, w) in o.speeds.iter().enumerate() {
            assert_eq!(r.speeds[2 * k], *w);
        }
        assert!((r.speeds[1] - 0.625).abs() < 1e-15);
        assert_eq!(r.band(), o.band());
    }

    #[test]
    fn start_grid_separates_close_conditions() {
        // Two conditions 0.02 apart in a band of width 1: spacing <= 0.01.
        let n = start_speeds([0.5, 1.5], &[0.9, 0.92]);
        assert!((1.0 / (n - 1) as f64) <= 0.01 + 1e-12 || n == MAX_START_SPEEDS);
        assert_eq!(start_speeds([0.5, 1.5], &[]), MIN_SPEEDS);
        // Conditions outside the band do not count.
        assert_eq!(start_speeds([0.5, 1.5], &[0.1, 3.0]), MIN_SPEEDS);
    }

    #[test]
    fn directions_words_round_trip() {
        for d in [
            Directions::Both,
            Directions::Up,
            Directions::Down,
            Directions::Independent,
        ] {
            assert_eq!(Directions::parse(d.name()), Some(d));
        }
        assert_eq!(Directions::parse("sideways"), None);
    }

    #[test]
    fn bad_objectives_are_errors() {
        let s = SimSettings::default();
        assert!(BandObjective::uniform([0.0, 1.0], 5, DEFAULT_WEIGHTS, Directions::Up, s).is_err());
        assert!(BandObjective::uniform([0.5, 1.0], 0, DEFAULT_WEIGHTS, Directions::Up, s).is_err());
        assert!(BandObjective::uniform([0.5, 1.0], 5, [0.0; 6], Directions::Up, s).is_err());
    }
}

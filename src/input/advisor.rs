//! The `[advisor]` section: the phasing screen and search settings.

use serde::{Deserialize, Serialize};

use super::common::*;
use crate::error::{Error, Result};

/// Which sweeps the objective averages over (`[advisor] directions`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Directions {
    /// Run-up, then run-down from the run-up's last state (default).
    Both,
    /// Run-up only.
    Up,
    /// Run-down only, from the initial state at the highest speed.
    Down,
    /// Every speed from the initial state (no continuation).
    Independent,
}

impl Directions {
    /// The word of the design file.
    pub fn name(self) -> &'static str {
        match self {
            Directions::Both => "both",
            Directions::Up => "up",
            Directions::Down => "down",
            Directions::Independent => "independent",
        }
    }

    /// Parse the design file's word.
    pub fn parse(word: &str) -> Option<Self> {
        [
            Directions::Both,
            Directions::Up,
            Directions::Down,
            Directions::Independent,
        ]
        .into_iter()
        .find(|d| d.name() == word)
    }
}

/// How the objective finds a steady state (`[advisor] steady_state`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SteadyState {
    /// Shooting where the cost model says it is faster (default), else integration.
    Auto,
    /// Always the integration (automatic transient, then the window).
    Integrate,
    /// Shooting at every point, the integration as the fallback.
    Shooting,
}

impl SteadyState {
    /// The word of the design file.
    pub fn name(self) -> &'static str {
        match self {
            SteadyState::Auto => "auto",
            SteadyState::Integrate => "integrate",
            SteadyState::Shooting => "shooting",
        }
    }

    /// Parse the design file's word.
    pub fn parse(word: &str) -> Option<Self> {
        [
            SteadyState::Auto,
            SteadyState::Integrate,
            SteadyState::Shooting,
        ]
        .into_iter()
        .find(|d| d.name() == word)
    }

    /// Whether this is [`SteadyState::Integrate`] (serde's skip test: an
    /// objective that integrates serialises as before).
    pub fn is_integrate(&self) -> bool {
        *self == SteadyState::Integrate
    }

    /// Whether this is [`SteadyState::Auto`].
    pub fn is_auto(&self) -> bool {
        *self == SteadyState::Auto
    }

    /// [`SteadyState::Integrate`] (serde's default of a resolved
    /// objective: one written before the setting existed integrated).
    pub fn integrate() -> Self {
        SteadyState::Integrate
    }
}

/// How `recommend` orders the candidates that share a rating verdict
/// (`[advisor] rank_by`; docs/sizing.md "Ranking").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RankBy {
    /// Pareto layers of (vibration, mass), lightest first within a layer
    /// (default): no set ranks below one that is both heavier and louder.
    Pareto,
    /// Vibration first, then mass.
    Vibration,
    /// Mass first, then vibration.
    Mass,
}

impl RankBy {
    /// The word of the design file.
    pub fn name(self) -> &'static str {
        match self {
            RankBy::Pareto => "pareto",
            RankBy::Vibration => "vibration",
            RankBy::Mass => "mass",
        }
    }

    /// Parse the design file's word.
    pub fn parse(word: &str) -> Option<Self> {
        [RankBy::Pareto, RankBy::Vibration, RankBy::Mass]
            .into_iter()
            .find(|d| d.name() == word)
    }

    /// Whether this is the default, [`RankBy::Pareto`] (serde's skip test).
    pub fn is_pareto(&self) -> bool {
        *self == RankBy::Pareto
    }
}

/// Which signal an order objective measures (`[advisor] quantity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OrderQuantity {
    /// The kinematic dynamic transmission error (um; `b_n`).
    Dte,
    /// The dynamic mesh force (N; `k_im b_n`, default).
    Force,
}

impl OrderQuantity {
    /// The word of the design file.
    pub fn name(self) -> &'static str {
        match self {
            OrderQuantity::Dte => "dte",
            OrderQuantity::Force => "force",
        }
    }

    /// What it is, in words.
    pub fn words(self) -> &'static str {
        match self {
            OrderQuantity::Dte => "dynamic transmission error",
            OrderQuantity::Force => "dynamic mesh force",
        }
    }
}

/// How an order objective combines the levels over the band.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrderAggregate {
    /// The largest level over the speeds, branches and chosen orders
    /// (`"order-peak"`).
    Peak,
    /// The energy mean over the speeds and branches of the chosen orders'
    /// combined level (`"order-energy"`).
    Energy,
}

/// An objective of mesh-order levels (`[advisor] objective = "order-peak"`
/// or `"order-energy"`; docs/advice.md section 1b).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct OrderObjective {
    /// Peak or energy mean over the band.
    pub aggregate: OrderAggregate,
    /// The signal whose orders count.
    pub quantity: OrderQuantity,
    /// The mesh orders that count (each in 1..=12; default `[1, 2]`).
    pub orders: Vec<u32>,
    /// The stages whose orders count (`[1, 2]` by default).
    pub stages: Vec<u8>,
    /// Input speeds where the noise is heard, rpm `[lo, hi]` (physical
    /// designs; default the whole band): only the points in it count, the
    /// sweeps still run the whole band.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_range_rpm: Option<[f64; 2]>,
}

impl OrderObjective {
    /// The highest order it needs measured (`orders` is never empty).
    pub fn max_order(&self) -> u32 {
        self.orders.iter().copied().max().unwrap_or(0)
    }
}

/// What the band objective measures (`[advisor] objective`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum ObjectiveSpec {
    /// The weighted RMS of the states (`"rms"`, default).
    #[default]
    Rms,
    /// Mesh-order levels.
    #[serde(rename = "orders")]
    Orders(OrderObjective),
}

impl ObjectiveSpec {
    /// The design file's word: `rms`, `order-peak` or `order-energy`.
    pub fn name(&self) -> &'static str {
        match self {
            ObjectiveSpec::Rms => "rms",
            ObjectiveSpec::Orders(o) => match o.aggregate {
                OrderAggregate::Peak => "order-peak",
                OrderAggregate::Energy => "order-energy",
            },
        }
    }

    /// Whether this is the default, [`ObjectiveSpec::Rms`].
    pub fn is_rms(&self) -> bool {
        *self == ObjectiveSpec::Rms
    }
}

/// Settings of the phasing screen and search (`[advisor]`). The objective
/// they define is documented in docs/advice.md.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdvisorSpec {
    /// Speeds over the operating band in the objective: `None` (`"auto"`,
    /// default) refines a uniform grid until the objective converges; an
    /// integer in [1, 2049] fixes the count (no refinement).
    pub speeds: Option<usize>,
    /// Sweep directions of the objective: `"both"` (default: run-up, then
    /// run-down from its last state), `"up"`, `"down"` or `"independent"`
    /// (every speed from the initial state).
    pub directions: Directions,
    /// Convergence tolerance of the speed-grid refinement on the objective,
    /// % (relative), in (0, 100]; default 0.5.
    pub objective_tol_pct: f64,
    /// Convergence tolerance on the reduction against the worst phasing,
    /// percentage points, in (0, 100]; default 0.5.
    pub reduction_tol_pp: f64,
    /// Largest speed count of the refinement, in [3, 2049]; default 513.
    pub max_speeds: usize,
    /// Rank hunting-tooth sets (gcd(z1, z2) = gcd(z3, z4) = 1) first among
    /// sets within `tie_tolerance_pct` of each other in vibration and mass;
    /// default true.
    pub prefer_hunting: bool,
    /// Relative tie tolerance of vibration and mass for `prefer_hunting`, %,
    /// in [0, 100]; default 1.
    pub tie_tolerance_pct: f64,
    /// Weights of the RMS of `[q1, q2, q3, q1', q2', q3']` in the objective,
    /// each in [0, 1e6] (only their ratios matter), not all 0; default
    /// `[0, 0, 0, 1, 1, 0]` (both mesh velocities).
    pub weights: [f64; 6],
    /// gcd-rule threshold: phasing matters when `Phi_2 >= threshold`, in (0, 1]; default 0.05.
    pub threshold: f64,
    /// Measured spread (%) above which phasing is said to matter, in (0, 100]; default 1.
    pub spread_threshold_pct: f64,
    /// Grid points of the phasing search over one range, in [3, 1000]; default 12.
    pub grid_points: usize,
    /// Mounting tolerance of gear 3 on its shaft, degrees, in [0, 10]; default 0.5.
    pub mounting_tolerance_deg: f64,
    /// How the objective finds each steady state: `"auto"` (default: Newton
    /// shooting for periodic orbits where the cost model says it is faster
    /// than the automatic transient, i.e. lightly damped designs),
    /// `"integrate"` (always the integration) or `"shooting"` (always
    /// shooting, the integration as the fallback where no stable periodic
    /// orbit exists); docs/advice.md section 1a. Omitted from JSON at its default.
    #[serde(skip_serializing_if = "SteadyState::is_auto")]
    pub steady_state: SteadyState,
    /// How `recommend` ranks candidates with the same rating verdict:
    /// `"pareto"` (default), `"vibration"` or `"mass"` ([`RankBy`]).
    /// Omitted from JSON at its default.
    #[serde(skip_serializing_if = "RankBy::is_pareto")]
    pub rank_by: RankBy,
    /// What the band objective measures: the weighted RMS (`"rms"`,
    /// default) or mesh-order levels (`"order-peak"`, `"order-energy"`,
    /// with `quantity`, `orders`, `stages`, `speed_range_rpm`). Omitted
    /// from JSON at its default.
    #[serde(skip_serializing_if = "ObjectiveSpec::is_rms")]
    pub objective: ObjectiveSpec,
}

impl Default for AdvisorSpec {
    fn default() -> Self {
        AdvisorSpec {
            speeds: None,
            directions: Directions::Both,
            objective_tol_pct: 0.5,
            reduction_tol_pp: 0.5,
            max_speeds: 513,
            prefer_hunting: true,
            tie_tolerance_pct: 1.0,
            weights: [0.0, 0.0, 0.0, 1.0, 1.0, 0.0],
            threshold: 0.05,
            spread_threshold_pct: 1.0,
            grid_points: 12,
            mounting_tolerance_deg: 0.5,
            steady_state: SteadyState::Auto,
            rank_by: RankBy::Pareto,
            objective: ObjectiveSpec::Rms,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAdvisor {
    pub(super) speeds: Option<IntOrWord>,
    pub(super) directions: Option<String>,
    pub(super) objective_tol_pct: Option<f64>,
    pub(super) reduction_tol_pp: Option<f64>,
    pub(super) max_speeds: Option<i64>,
    pub(super) prefer_hunting: Option<bool>,
    pub(super) tie_tolerance_pct: Option<f64>,
    pub(super) weights: Option<Vec<f64>>,
    pub(super) threshold: Option<f64>,
    pub(super) spread_threshold_pct: Option<f64>,
    pub(super) grid_points: Option<i64>,
    pub(super) mounting_tolerance_deg: Option<f64>,
    pub(super) steady_state: Option<String>,
    pub(super) rank_by: Option<String>,
    pub(super) objective: Option<String>,
    pub(super) quantity: Option<String>,
    pub(super) orders: Option<Vec<i64>>,
    pub(super) stages: Option<Vec<i64>>,
    pub(super) speed_range_rpm: Option<Vec<f64>>,
}

/// The objective of `[advisor]`: its kind and, for an order objective, the
/// signal, orders, stages and speed range; the order keys are refused with
/// the RMS objective (they would be ignored).
fn check_objective(r: &RawAdvisor) -> Result<ObjectiveSpec> {
    let aggregate = match r.objective.as_deref() {
        None | Some("rms") => None,
        Some("order-peak") => Some(OrderAggregate::Peak),
        Some("order-energy") => Some(OrderAggregate::Energy),
        Some(w) => {
            return Err(Error::invalid(
                "advisor.objective",
                format!("{w:?}"),
                "one of \"rms\", \"order-peak\", \"order-energy\"",
            ));
        }
    };
    let Some(aggregate) = aggregate else {
        for (field, given) in [
            ("advisor.quantity", r.quantity.is_some()),
            ("advisor.orders", r.orders.is_some()),
            ("advisor.stages", r.stages.is_some()),
            ("advisor.speed_range_rpm", r.speed_range_rpm.is_some()),
        ] {
            if given {
                return Err(Error::invalid(
                    field,
                    "given",
                    "only with objective = \"order-peak\" or \"order-energy\" (the RMS \
                     objective has no orders)",
                ));
            }
        }
        return Ok(ObjectiveSpec::Rms);
    };
    let quantity = match r.quantity.as_deref() {
        None | Some("force") => OrderQuantity::Force,
        Some("dte") => OrderQuantity::Dte,
        Some(w) => {
            return Err(Error::invalid(
                "advisor.quantity",
                format!("{w:?}"),
                "one of \"force\", \"dte\"",
            ));
        }
    };
    let list = |field: &str, v: &Option<Vec<i64>>, dflt: &[u32], hi: u32| -> Result<Vec<u32>> {
        let Some(v) = v else { return Ok(dflt.to_vec()) };
        if v.is_empty() {
            return Err(Error::invalid(field, "[]", "a non-empty list"));
        }
        let mut out: Vec<u32> = Vec::with_capacity(v.len());
        for &x in v {
            let x = check_int(field, x, (1, hi))?;
            if out.contains(&x) {
                return Err(Error::invalid(field, format!("{v:?}"), "no value twice"));
            }
            out.push(x);
        }
        out.sort_unstable();
        Ok(out)
    };
    let orders = list(
        "advisor.orders",
        &r.orders,
        &[1, 2],
        crate::settings::MAX_ORDERS,
    )?;
    let stages = list("advisor.stages", &r.stages, &[1, 2], 2)?
        .into_iter()
        .map(|s| s as u8)
        .collect();
    let speed_range_rpm = match &r.speed_range_rpm {
        None => None,
        Some(v) => {
            let [lo, hi] = each::<2>("advisor.speed_range_rpm", v.clone(), |f, x| {
                check_interval(f, x, (0.0, false), (1e7, true))
            })?;
            if lo >= hi {
                return Err(Error::invalid(
                    "advisor.speed_range_rpm",
                    format!("[{lo}, {hi}]"),
                    "[lo, hi] with lo < hi",
                ));
            }
            Some([lo, hi])
        }
    };
    Ok(ObjectiveSpec::Orders(OrderObjective {
        aggregate,
        quantity,
        orders,
        stages,
        speed_range_rpm,
    }))
}

/// Largest weight of `advisor.weights`: only the ratios of the weights
/// matter, and the bound keeps their weighted sum of RMS values finite.
pub const MAX_WEIGHT: f64 = 1e6;

pub(super) fn check_advisor(raw: Option<RawAdvisor>) -> Result<AdvisorSpec> {
    let d = AdvisorSpec::default();
    let Some(r) = raw else { return Ok(d) };
    let objective = check_objective(&r)?;
    let weights = match r.weights {
        None => d.weights,
        Some(w) => {
            // Only the ratios matter; the bound keeps the weighted sum finite.
            let w = each::<6>("advisor.weights", w, |f, v| {
                check_interval(f, v, (0.0, true), (MAX_WEIGHT, true))
            })?;
            if w.iter().all(|x| *x == 0.0) {
                return Err(Error::invalid(
                    "advisor.weights",
                    format!("{w:?}"),
                    "at least one weight > 0",
                ));
            }
            w
        }
    };
    let pct = |field: &str, v: Option<f64>, dflt: f64| -> Result<f64> {
        v.map(|v| check_interval(field, v, (0.0, false), (100.0, true)))
            .transpose()
            .map(|v| v.unwrap_or(dflt))
    };
    let directions = match r.directions {
        None => d.directions,
        Some(w) => Directions::parse(&w).ok_or_else(|| {
            Error::invalid(
                "advisor.directions",
                format!("{w:?}"),
                "one of \"both\", \"up\", \"down\", \"independent\"",
            )
        })?,
    };
    let steady_state = match r.steady_state {
        None => d.steady_state,
        Some(w) => SteadyState::parse(&w).ok_or_else(|| {
            Error::invalid(
                "advisor.steady_state",
                format!("{w:?}"),
                "one of \"auto\", \"integrate\", \"shooting\"",
            )
        })?,
    };
    let rank_by = match r.rank_by {
        None => d.rank_by,
        Some(w) => RankBy::parse(&w).ok_or_else(|| {
            Error::invalid(
                "advisor.rank_by",
                format!("{w:?}"),
                "one of \"pareto\", \"vibration\", \"mass\"",
            )
        })?,
    };
    Ok(AdvisorSpec {
        objective,
        steady_state,
        rank_by,
        speeds: match r.speeds {
            None => d.speeds,
            Some(v) => int_or_auto("advisor.speeds", v, (1, 2049))?.map(|v| v as usize),
        },
        directions,
        objective_tol_pct: pct(
            "advisor.objective_tol_pct",
            r.objective_tol_pct,
            d.objective_tol_pct,
        )?,
        reduction_tol_pp: pct(
            "advisor.reduction_tol_pp",
            r.reduction_tol_pp,
            d.reduction_tol_pp,
        )?,
        prefer_hunting: r.prefer_hunting.unwrap_or(d.prefer_hunting),
        tie_tolerance_pct: r
            .tie_tolerance_pct
            .map(|v| check_interval("advisor.tie_tolerance_pct", v, (0.0, true), (100.0, true)))
            .transpose()?
            .unwrap_or(d.tie_tolerance_pct),
        max_speeds: r
            .max_speeds
            .map(|v| check_int("advisor.max_speeds", v, (3, 2049)))
            .transpose()?
            .map_or(d.max_speeds, |v| v as usize),
        weights,
        threshold: r
            .threshold
            .map(|v| check_interval("advisor.threshold", v, (0.0, false), (1.0, true)))
            .transpose()?
            .unwrap_or(d.threshold),
        spread_threshold_pct: r
            .spread_threshold_pct
            .map(|v| {
                check_interval(
                    "advisor.spread_threshold_pct",
                    v,
                    (0.0, false),
                    (100.0, true),
                )
            })
            .transpose()?
            .unwrap_or(d.spread_threshold_pct),
        grid_points: r
            .grid_points
            .map(|v| check_int("advisor.grid_points", v, (3, 1000)))
            .transpose()?
            .map_or(d.grid_points, |v| v as usize),
        mounting_tolerance_deg: r
            .mounting_tolerance_deg
            .map(|v| {
                check_interval(
                    "advisor.mounting_tolerance_deg",
                    v,
                    (0.0, true),
                    (10.0, true),
                )
            })
            .transpose()?
            .unwrap_or(d.mounting_tolerance_deg),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_round_trip() {
        for s in [
            SteadyState::Auto,
            SteadyState::Integrate,
            SteadyState::Shooting,
        ] {
            assert_eq!(SteadyState::parse(s.name()), Some(s));
        }
        assert_eq!(SteadyState::parse("guess"), None);
    }
}

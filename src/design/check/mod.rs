//! Does phasing matter for a design? The converged band objective
//! ([`super::objective`], docs/advice.md), the phasing search on it, the
//! numerical uncertainty of the gain, the loss within the mounting
//! tolerance, and the verdict and decision that weigh them.
//!
//! Flow: a uniform speed grid refined until the objective at the phasing
//! grid stops moving ([`converge_grid`]) -> Brent around the grid's minima
//! and maximum on the final grid ([`search_phase`]) -> in parallel: the
//! optimum and the worst phasing with doubled stiffness resolution (and, for
//! a fixed speed count, on a grid twice as dense), the objective at the
//! optimum +/- the mounting tolerance and at the mounting angle rounded to
//! the manufacturable resolution -> the verdict: phasing matters when the
//! reduction against the worst mounting exceeds the spread threshold, the
//! numerical uncertainty of the reduction and the loss within the
//! tolerance, all three.
//!
//! One idea per file: the work estimates ([`work`]), the loads over the
//! band (`loads`), the mounting angle of a phasing ([`mounting`]) and the
//! decision sentence (`decision`).

mod cases;
mod decision;
mod loads;
pub mod mounting;
pub mod verdict;
pub mod work;

pub use cases::LoadCaseResult;
use decision::*;
pub use loads::band_loads;
use loads::*;
pub use mounting::Mounting;
use mounting::mounting_of;
pub use verdict::{RatingStatus, RatingVerdict, iso_rating_words, rating_verdict};
pub use work::{ESTIMATE_BRENT_EVALS, ESTIMATE_LEVELS, band_loads_work, check_work, work_estimate};

use crate::analysis::response::Plan;
use crate::analysis::sweep::Progress;
use crate::design::objective::{
    BandEval, BandObjective, GridLevel, GridSettings, Measure, converge_grid, db_of_reduction,
    db_uncertainty, start_speeds,
};
use crate::design::resonance::{Crossing, crossings};
use crate::design::search::{
    PeriodicOptimum, PhaseSearch, SearchSettings, achievable_phasings, optimise_periodic_batched,
    periodic_grid, search_phase,
};
use crate::error::{Error, Result};
use crate::input::{Design, Harmonics, StiffnessSpec};
use crate::model::GearTrain;
use crate::model::build::{train_from_design, with_harmonics, with_slices};
use crate::settings::{SimSettings, StepsPerPeriod};
use serde::Serialize;

/// A mounting position reachable with the design's key or spline.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Achievable {
    /// Phasing (cycles), in `[0, Phi_2)`.
    pub phi2: f64,
    /// Turn of gear 3 from its `phi2 = 0` position, forward direction of
    /// rotation (degrees, in `[0, period)`).
    pub mounting_angle_deg: f64,
    /// Objective value there.
    pub objective: f64,
    /// `(J(0) - J) / J(0) * 100`.
    pub reduction_vs_zero_pct: f64,
}

/// The objective over the mounting tolerance band around the optimum.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Sensitivity {
    /// Mounting tolerance (degrees).
    pub tolerance_deg: f64,
    /// The same tolerance as a phasing change (cycles): `tol z3 / 360`.
    pub tolerance_phi2: f64,
    /// Objective at the rounded mounting minus the tolerance, at it, and
    /// plus the tolerance (the loss also weighs the points between).
    pub objective: [f64; 3],
    /// Largest loss against the optimum within the band (%).
    pub worst_loss_pct: f64,
}

/// How the objective was discretised and how far it is converged
/// (`check --json`'s `objective`).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ObjectiveSummary {
    /// What the objective measures: `rms`, `order-peak` or `order-energy`
    /// (`[advisor] objective`).
    pub kind: String,
    /// An order objective in words (what counts, over which speeds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub describe: Option<String>,
    /// The unit of an order objective's `J` (um, N; `b_n`, `k_m b_n` for a
    /// dimensionless design); its reductions are also given in dB.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// Number of speeds of the final grid.
    pub speeds: usize,
    /// The speeds as input rpm (physical designs).
    pub speed_rpm: Option<Vec<f64>>,
    /// The speeds as Omega1.
    pub omega1: Vec<f64>,
    /// Sweep directions.
    pub directions: String,
    /// Fourier harmonics of the stiffness per stage seen by the integrator.
    pub stiffness: [usize; 2],
    /// `auto` (chosen from the band, refined in the resolution check),
    /// `fixed` (as given) or `coefficients` (explicit series).
    pub stiffness_mode: String,
    /// RK4 steps per mesh period: the setting.
    pub steps_per_period: StepsPerPeriod,
    /// Steps per mesh period at the lowest and the highest speed.
    pub steps_per_period_range: [u32; 2],
    /// Whether the speed grid met its tolerances.
    pub converged: bool,
    /// Why the refinement stopped.
    pub stop_reason: String,
    /// The refinement steps, coarsest first.
    pub levels: Vec<GridLevel>,
    /// Relative change of `J` at the optimum on a grid twice as dense (%).
    pub grid_change_pct: f64,
    /// Change of the reduction on a grid twice as dense (pp).
    pub grid_change_reduction_pp: f64,
    /// Relative change of `J` at the optimum with doubled stiffness
    /// resolution (%); `None` when the stiffness is fixed by the design.
    pub stiffness_change_pct: Option<f64>,
    /// Change of the reduction with doubled stiffness resolution (pp).
    pub stiffness_change_reduction_pp: Option<f64>,
    /// Numerical uncertainty of `J` (%): grid change plus stiffness change.
    pub uncertainty_pct: f64,
    /// Numerical uncertainty of the reduction (pp).
    pub uncertainty_reduction_pp: f64,
    /// Points of the optimum's evaluation whose transient did not converge.
    pub unconverged_points: usize,
    /// How the optimum's points were found when the objective shoots
    /// periodic orbits (`[advisor] steady_state`, docs/advice.md section
    /// 1a); omitted when it integrates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_states: Option<crate::design::steady::SteadyCounts>,
    /// The objective's definition (weights, directions, speeds, settings).
    pub definition: BandObjective,
}

impl ObjectiveSummary {
    /// "2 points of the optimum's sweeps did not reach their transient
    /// tolerance" (`None` when every point did).
    pub fn unconverged_words(&self) -> Option<String> {
        match self.unconverged_points {
            0 => None,
            1 => {
                Some("1 point of the optimum's sweeps did not reach its transient tolerance".into())
            }
            n => Some(format!(
                "{n} points of the optimum's sweeps did not reach their transient tolerance"
            )),
        }
    }
}

/// Where the run-up and run-down branches differ (coexisting solutions).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Hysteresis {
    /// Largest relative difference between the branches at any speed, at
    /// the optimum (%).
    pub max_difference_pct: f64,
    /// Input speed (rpm; Omega1 for dimensionless designs) where it occurs.
    pub at_speed: f64,
    /// Speed intervals `[lo, hi]` (rpm, or Omega1) where the branches differ
    /// by more than 5 %.
    pub intervals: Vec<[f64; 2]>,
}

/// The weighted RMS per speed at the optimum, per branch and the worse of
/// them (the high branch a reviewer must plan for).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Branches {
    /// Speeds (Omega1), ascending.
    pub omega1: Vec<f64>,
    /// The same as input rpm (physical designs).
    pub speed_rpm: Option<Vec<f64>>,
    /// Each branch: its direction and the weighted RMS per speed.
    pub branches: Vec<(crate::analysis::sweep::Direction, Vec<f64>)>,
    /// Per speed, the larger weighted RMS of the branches.
    pub worse: Vec<f64>,
}

/// Dynamic loads over the band, both branches, at the optimum.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Loads {
    /// Largest dynamic factor (largest over static mesh force) per stage,
    /// over the chosen speed grid and the grid twice as dense.
    pub dynamic_factor: [f64; 2],
    /// Speed where it occurs per stage (rpm, or Omega1).
    pub dynamic_factor_at: [f64; 2],
    /// Relative change of the largest dynamic factor per stage between the
    /// chosen speed grid and the grid twice as dense (%): the figure's
    /// resolution uncertainty (the larger of the two is reported).
    pub dynamic_factor_grid_change_pct: [f64; 2],
    /// Largest fraction of a window with tooth separation, per stage.
    pub contact_loss: [f64; 2],
    /// Speed where it occurs per stage (rpm, or Omega1; the first speed of
    /// the band when the teeth never separate).
    #[serde(default)]
    pub contact_loss_at: [f64; 2],
    /// On a torque curve, per stage the point of the band where the input
    /// torque times the model's dynamic factor is largest: where the
    /// stresses are (the rating's point). `None` at constant torque.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve_point: Option<[CurvePoint; 2]>,
}

/// The point of a torque curve where a stage's stresses are largest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct CurvePoint {
    /// Input speed, rpm.
    pub input_rpm: f64,
    /// Input torque there, N m.
    pub input_torque_nm: f64,
    /// The model's dynamic factor of the stage there.
    pub k_v: f64,
}

/// A natural frequency of the linearised mean system.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct NaturalFrequency {
    /// Mode number (1 = lowest).
    pub mode: usize,
    /// Rad per unit tau.
    pub per_tau: f64,
    /// Hz (physical designs).
    pub hz: Option<f64>,
    /// Input speed whose stage-1 mesh frequency equals it (rpm, physical designs).
    pub stage1_primary_rpm: Option<f64>,
}

/// The answer of `gearopt check`.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct CheckReport {
    /// Design name.
    pub design: String,
    /// Teeth `[z1, z2, z3, z4]`.
    pub teeth: [u32; 4],
    /// `Phi_2 = gcd(z2, z3) / z2`.
    pub phasing_range: f64,
    /// gcd-rule threshold.
    pub threshold: f64,
    /// The rule's verdict: `Phi_2 >= threshold`.
    pub rule_matters: bool,
    /// Largest spread at a single speed of the band (information), `(max -
    /// min) / max * 100` of the branch-averaged weighted RMS over the
    /// evaluated phasings (%).
    pub spread_pct: f64,
    /// Spread threshold of the verdict (%).
    pub spread_threshold_pct: f64,
    /// The verdict: the reduction against the worst mounting exceeds the
    /// spread threshold, the numerical uncertainty of the reduction and the
    /// loss within the mounting tolerance.
    pub matters: bool,
    /// Whether the rule and the verdict disagree.
    pub rule_is_wrong: bool,
    /// Best phasing found (cycles), in `[0, Phi_2)`.
    pub optimal_phi2: f64,
    /// Worst phasing found (cycles).
    pub worst_phi2: f64,
    /// `(J_worst - J_best) / J_worst * 100`.
    pub reduction_vs_worst_pct: f64,
    /// `(J(0) - J_best) / J(0) * 100` (the as-drawn mounting).
    pub reduction_vs_zero_pct: f64,
    /// Numerical uncertainty of both reductions (pp).
    pub uncertainty_pp: f64,
    /// An order objective's reduction against the worst phasing in dB
    /// (`20 log10(J_worst / J_best)`); omitted for the RMS objective.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reduction_vs_worst_db: Option<f64>,
    /// The same against phi2 = 0 (as drawn), dB.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reduction_vs_zero_db: Option<f64>,
    /// The uncertainty of the reductions in dB.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty_db: Option<f64>,
    /// The tolerance loss in dB.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance_loss_db: Option<f64>,
    /// Largest loss against the optimum within the mounting tolerance (%).
    pub tolerance_loss_pct: f64,
    /// Manufacturable resolution of the mounting angle (degrees): the
    /// spline pitch `360 / positions` or the mounting tolerance.
    pub resolution_deg: f64,
    /// Recommended mounting angle (degrees, rounded to the resolution) when
    /// phasing matters: the drawing dimension from a tooth centreline of
    /// gear 2 to one of gear 3 when the layout angle is known, else the turn
    /// of gear 3 from its `phi2 = 0` position; both measured in the forward
    /// direction of rotation of the intermediate shaft (docs/mounting-datum.md).
    pub mounting_angle_deg: Option<f64>,
    /// The rounded mounting of the optimum, with its reference.
    pub mounting: Mounting,
    /// Phasing of the rounded mounting angle.
    pub mounting_phi2: Option<f64>,
    /// Reduction against the worst mounting at the rounded angle (%).
    pub mounting_reduction_pct: Option<f64>,
    /// Objective at the mounting a reviewer would use: the rounded angle
    /// when phasing matters, else the as-drawn `phi2 = 0`.
    pub mounting_objective: f64,
    /// One or two sentences a reviewer can act on.
    pub decision: String,
    /// Operating band (Omega1).
    pub band_omega1: [f64; 2],
    /// Operating band (rpm), physical designs.
    pub band_rpm: Option<[f64; 2]>,
    /// Discretisation and convergence of the objective.
    pub objective: ObjectiveSummary,
    /// The phasing search on the final grid.
    pub search: PhaseSearch,
    /// Positions reachable with `[phasing] positions`, when given.
    pub achievable: Option<Vec<Achievable>>,
    /// The objective over the mounting tolerance.
    pub sensitivity: Sensitivity,
    /// Run-up against run-down at the optimum.
    pub hysteresis: Hysteresis,
    /// The weighted RMS per speed and branch at the optimum.
    pub at_optimum: Branches,
    /// Dynamic loads at the optimum.
    pub loads: Loads,
    /// ISO 6336 rating of both stages with the model's dynamic factor
    /// (designs with a `[rating]` section).
    pub rating: Option<crate::design::rate::Rating>,
    /// The verdict on the rating (designs with a `[rating]` section): pass,
    /// not converged, not rated (teeth separate) or fail.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rating_verdict: Option<RatingVerdict>,
    /// Natural frequencies of the linearised mean system.
    pub natural_frequencies: Vec<NaturalFrequency>,
    /// Resonance conditions, with those in the band flagged.
    pub resonances: Vec<Crossing>,
    /// The tooth contact at the design torque (physical designs): contact
    /// ratios, axial forces, loaded TE, the design's relief against the
    /// optimal one (docs/model.md section 19). Absent in records written
    /// before it existed.
    #[serde(default)]
    pub tooth_contact: Option<crate::design::te::ToothContact>,
    /// Every load case's result (docs/model.md section 24), one entry for a
    /// design without `[[load_case]]` tables (its full-load drive case);
    /// with several cases the figures above are those of the combined
    /// objective. Absent in records written before it existed.
    #[serde(default)]
    pub load_cases: Vec<LoadCaseResult>,
}

/// The operating band of a design in Omega1 (and rpm for physical designs).
pub fn band_of(design: &Design, train: &GearTrain) -> Result<([f64; 2], Option<[f64; 2]>)> {
    match (
        &train.physical,
        design.operating.speed_rpm,
        design.operating.omega1,
    ) {
        (Some(p), Some(rpm), _) => Ok((rpm.map(|r| p.omega1_from_rpm(r)), Some(rpm))),
        (_, _, Some(band)) => Ok((band, None)),
        _ => Err(Error::invalid(
            "operating",
            "no band",
            "[operating] input_speed_rpm (physical) or omega1 = [lo, hi] (dimensionless)",
        )),
    }
}

/// The search settings of a design's `[advisor]`: its grid, but no finer
/// than half the manufacturable resolution (at least 4 points: a
/// mounting-angle period of 1.5 deg at a resolution of 0.5 deg has 3
/// distinguishable positions), and a Brent tolerance of a quarter of the
/// resolution (finer is not machinable), within `[1e-3, 0.1]` of the
/// phasing range.
pub fn search_settings(design: &Design, train: &GearTrain) -> SearchSettings {
    let rule = train.phasing();
    let range = rule.phasing_range;
    let res = resolution_deg(design);
    let res_phi = res * design.teeth[2] as f64 / 360.0;
    let resolvable = (2.0 * rule.mounting_angle_period_deg / res).ceil() as usize;
    SearchSettings {
        grid_points: design.advisor.grid_points.min(resolvable.max(4)),
        xtol: (0.25 * res_phi / range).clamp(1e-3, 0.1),
        ..SearchSettings::default()
    }
}

/// Manufacturable resolution of the mounting angle (degrees): the spline
/// pitch `360 / positions` when `[phasing] positions` is given, else the
/// mounting tolerance, else 0.1 deg.
pub fn resolution_deg(design: &Design) -> f64 {
    match design.spline_positions {
        Some(n) => 360.0 / n as f64,
        None if design.advisor.mounting_tolerance_deg > 0.0 => {
            design.advisor.mounting_tolerance_deg
        }
        None => 0.1,
    }
}

/// Speed-grid controls from the design's `[advisor]`.
pub fn grid_settings(design: &Design) -> GridSettings {
    let a = &design.advisor;
    GridSettings {
        fixed: a.speeds,
        objective_tol_pct: a.objective_tol_pct,
        reduction_tol_pp: a.reduction_tol_pp,
        max_speeds: a.max_speeds,
    }
}

/// The starting objective of a design: its band, weights and directions on
/// the fixed speed count or the resonance-separating start grid.
pub fn start_objective(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
) -> Result<BandObjective> {
    let (band, _) = band_of(design, train)?;
    let adv = &design.advisor;
    let n = match adv.speeds {
        Some(n) => n,
        None => {
            let marks: Vec<f64> = crossings(train, band)
                .iter()
                .filter(|c| c.in_band)
                .map(|c| c.omega1)
                .collect();
            start_speeds(band, &marks)
        }
    };
    let o = BandObjective::uniform(band, n, adv.weights, adv.directions, *settings)?
        .with_steady_state(adv.steady_state, train)
        .with_measure(Measure::of(&adv.objective, train, band)?)?;
    // A load case's time share over the speed (docs/model.md section 24).
    match (&design.operating.speed_weights, train.physical.as_ref()) {
        (Some(w), Some(p)) => {
            o.with_speed_weights(w.iter().map(|&[n, x]| [p.omega1_from_rpm(n), x]).collect())
        }
        _ => Ok(o),
    }
}

/// Points at which the objective is evaluated across the tolerance band of
/// the drawn mounting (rounded angle +/- tolerance), odd so that the rounded
/// angle is the middle one.
const TOLERANCE_SAMPLES: usize = 9;

/// Check one design: converge the band objective, search the phasing, and
/// weigh the gain against its uncertainty and the mounting tolerance.
pub fn check_design(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
    progress: Progress,
) -> Result<CheckReport> {
    let s = search_settings(design, train);
    check_design_with(design, train, settings, &s, progress)
}

/// The stiffness resolution of a train: harmonics per stage and the mode.
pub(super) fn stiffness_of(design: &Design, train: &GearTrain) -> ([usize; 2], &'static str) {
    if let Some(law) = &train.law {
        return (law.slices, "slices");
    }
    let spec = match &design.form {
        crate::input::DesignForm::Physical(p) => &p.stiffness,
        crate::input::DesignForm::Dimensionless(d) => &d.stiffness,
    };
    let mode = match spec {
        StiffnessSpec::Rectangular { harmonics, .. }
        | StiffnessSpec::PotentialEnergy { harmonics, .. } => match harmonics {
            Harmonics::Auto | Harmonics::AutoWith(_) => "auto",
            Harmonics::Fixed(_) => "fixed",
        },
        StiffnessSpec::Fourier { .. } => "coefficients",
    };
    (
        [train.shapes[0].harmonics(), train.shapes[1].harmonics()],
        mode,
    )
}

pub(super) fn pct(a: f64, b: f64) -> f64 {
    if a > 0.0 { (a - b) / a * 100.0 } else { 0.0 }
}

/// Check one design with explicit search settings (`refine = 0` for a
/// coarse screen of the grid only).
pub fn check_design_with(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
    s: &SearchSettings,
    progress: Progress,
) -> Result<CheckReport> {
    s.check()?;
    if !design.load_cases.is_empty() {
        return cases::check_cases(design, train, settings, s, progress);
    }
    let rule = train.phasing();
    let range = rule.phasing_range;
    let adv = &design.advisor;
    let y0 = &design.initial_state;
    let (band, band_rpm) = band_of(design, train)?;
    let to_x = |w: f64| train.physical.as_ref().map_or(w, |p| p.rpm_from_omega1(w));

    // 1. The speed grid, refined at the phasing grid.
    let phis = periodic_grid(range, s.grid_points);
    let start = start_objective(design, train, settings)?;
    let grid = converge_grid(start, train, &phis, y0, &grid_settings(design), progress)?;

    // 2. Brent on the final grid.
    let search = search_phase(train, &grid.objective, grid.evals, s, y0, progress)?;
    let o = search.optimum.clone();

    // 3. Resolution checks, tolerance and rounding, in parallel.
    let res = resolution_deg(design);
    let mounting = mounting_of(design, train, o.best_x, res)?;
    let rounded_phi = mounting.phi2;
    let checks = resolution_checks(design, train, &grid.objective, &o, rounded_phi, progress)?;
    // 4. The verdict and the decision.
    let Judged {
        reduction,
        grid: (grid_dj, grid_dr),
        stiffness: (stiff_dj, stiff_dr),
        uncertainty_pct,
        uncertainty_pp,
        sensitivity,
        at_round,
        matters,
        mounting_reduction,
    } = checks.judge(design, &o, rounded_phi, range);
    let rule_matters = rule.matters(adv.threshold);
    let band_words = match band_rpm {
        Some([lo, hi]) => format!("{lo:.0}-{hi:.0} rpm"),
        None => format!("Omega1 {:.4}-{:.4}", band[0], band[1]),
    };
    let order_words = match &grid.objective.measure {
        Measure::Orders(m) => {
            let counted = match m.omega_range {
                Some([lo, hi]) => match train.physical.as_ref() {
                    Some(p) => format!(
                        "{:.0}-{:.0} rpm",
                        p.rpm_from_omega1(lo),
                        p.rpm_from_omega1(hi)
                    ),
                    None => format!("Omega1 {lo:.4}-{hi:.4}"),
                },
                None => band_words.clone(),
            };
            Some(m.phrase(&counted))
        }
        Measure::Rms => None,
    };
    let decision = decision_text(&DecisionInputs {
        order: order_words.clone(),
        matters,
        rule_matters,
        reduction,
        uncertainty_pp,
        tolerance_loss_pct: sensitivity.worst_loss_pct,
        spread_threshold_pct: adv.spread_threshold_pct,
        mounting: mounting.clone(),
        resolution_deg: res,
        tolerance_deg: adv.mounting_tolerance_deg,
        mounting_reduction,
        converged: grid.converged,
    });
    let achievable = design.spline_positions.map(|_| {
        achievable_of(
            train,
            &checks.reachable,
            &checks.reachable_values,
            o.at_zero,
        )
    });
    let best_eval = search.best_eval().clone();
    let loads = with_curve_point(
        loads_of(&best_eval, &checks.fine_best, &to_x),
        design,
        train,
        [&best_eval, &checks.fine_best],
    );
    let (harmonics, stiffness_mode) = stiffness_of(design, train);
    let is_order = order_words.is_some();
    let db = |x: f64| is_order.then(|| db_of_reduction(x));
    let summary = ObjectiveSummary {
        kind: design.advisor.objective.name().to_string(),
        describe: order_words,
        unit: match &grid.objective.measure {
            Measure::Orders(m) => Some(m.unit(train.physical.is_some()).to_string()),
            Measure::Rms => None,
        },
        speeds: grid.objective.speeds.len(),
        speed_rpm: train.physical.as_ref().map(|p| {
            let speeds = grid.objective.speeds.iter();
            speeds.map(|w| p.rpm_from_omega1(*w)).collect()
        }),
        omega1: grid.objective.speeds.clone(),
        directions: grid.objective.directions.name().to_string(),
        stiffness: harmonics,
        stiffness_mode: stiffness_mode.to_string(),
        steps_per_period: settings.steps_per_period,
        steps_per_period_range: band.map(|w| Plan::new(train, w, settings).map_or(0, |p| p.n_p)),
        converged: grid.converged,
        stop_reason: grid.reason,
        levels: grid.levels,
        grid_change_pct: grid_dj,
        grid_change_reduction_pp: grid_dr,
        stiffness_change_pct: stiff_dj,
        stiffness_change_reduction_pp: stiff_dr,
        uncertainty_pct,
        uncertainty_reduction_pp: uncertainty_pp,
        unconverged_points: best_eval.unconverged(),
        steady_states: best_eval.steady_counts(),
        definition: grid.objective.clone(),
    };
    let rating = crate::design::rate::rate_design(design, &loads)?;
    let verdict = rating_verdict(design, rating.as_ref(), &loads)?;
    let mut report = CheckReport {
        design: design.name.clone(),
        teeth: design.teeth,
        phasing_range: range,
        threshold: adv.threshold,
        rule_matters,
        spread_pct: search.max_speed_spread_pct,
        spread_threshold_pct: adv.spread_threshold_pct,
        matters,
        rule_is_wrong: matters != rule_matters,
        optimal_phi2: o.best_x,
        worst_phi2: o.worst_x,
        reduction_vs_worst_pct: reduction,
        reduction_vs_zero_pct: search.reduction_vs_zero_pct,
        uncertainty_pp,
        reduction_vs_worst_db: db(reduction),
        reduction_vs_zero_db: db(search.reduction_vs_zero_pct),
        uncertainty_db: is_order.then(|| db_uncertainty(reduction, uncertainty_pp)),
        tolerance_loss_db: db(sensitivity.worst_loss_pct),
        tolerance_loss_pct: sensitivity.worst_loss_pct,
        resolution_deg: res,
        mounting_angle_deg: matters.then_some(mounting.angle_deg),
        mounting: mounting.clone(),
        mounting_phi2: matters.then_some(rounded_phi),
        mounting_reduction_pct: matters.then_some(mounting_reduction),
        mounting_objective: if matters { at_round } else { o.at_zero },
        band_omega1: band,
        band_rpm,
        objective: summary,
        search,
        achievable,
        sensitivity,
        hysteresis: hysteresis_of(&best_eval, &to_x),
        at_optimum: branches_of(train, &best_eval),
        decision: with_verdict(decision, verdict.as_ref()),
        rating,
        rating_verdict: verdict,
        loads,
        natural_frequencies: natural_frequencies_of(train),
        resonances: crossings(train, band),
        tooth_contact: crate::design::te::tooth_contact(design)?,
        load_cases: Vec::new(),
    };
    report.load_cases = vec![cases::single_case(design, train, &report)];
    Ok(report)
}

/// The objective evaluations behind the uncertainty and the tolerance
/// loss of an optimum (step 3 of [`check_design_with`]).
struct ResolutionChecks {
    /// J at [`TOLERANCE_SAMPLES`] phasings across the drawn mounting's
    /// tolerance band (its ends first and last, the rounded angle in the
    /// middle).
    tolerance_band: Vec<f64>,
    /// J at the optimum and at the worst phasing with the stiffness
    /// resolution doubled (automatic harmonics only).
    doubled_stiffness: Option<[f64; 2]>,
    /// J at the optimum and the worst phasing on the grid twice as dense.
    dense_grid: [f64; 2],
    /// The optimum's evaluation on the grid twice as dense (its loads).
    fine_best: BandEval,
    /// The phasings the design's spline reaches, and J at each.
    reachable: Vec<f64>,
    /// See `reachable`.
    reachable_values: Vec<f64>,
}

/// The verdict's figures of an optimum from its resolution checks
/// ([`ResolutionChecks::judge`]).
struct Judged {
    /// Reduction against the worst phasing, %.
    reduction: f64,
    /// Change of J (%) and of the reduction (pp) on the grid twice as dense.
    grid: (f64, f64),
    /// The same with the stiffness resolution doubled, when it was run.
    stiffness: (Option<f64>, Option<f64>),
    /// Uncertainty of J, %.
    uncertainty_pct: f64,
    /// Uncertainty of the reductions, pp.
    uncertainty_pp: f64,
    /// The loss within the mounting tolerance.
    sensitivity: Sensitivity,
    /// J at the rounded mounting.
    at_round: f64,
    /// The verdict: the reduction exceeds the threshold, the uncertainty
    /// and the tolerance loss.
    matters: bool,
    /// Reduction against the worst phasing at the rounded mounting, %.
    mounting_reduction: f64,
}

impl ResolutionChecks {
    /// The verdict's figures of the optimum `o` (phasing range `range`)
    /// whose drawn mounting is `rounded_phi` (docs/advice.md sections 4-5).
    fn judge(&self, design: &Design, o: &PeriodicOptimum, rounded_phi: f64, range: f64) -> Judged {
        let adv = &design.advisor;
        let reduction = pct(o.worst, o.best);
        let grid = self.grid_change(o);
        let stiffness = self.stiffness_change(o).unzip();
        let uncertainty_pct = grid.0 + stiffness.0.unwrap_or(0.0);
        let uncertainty_pp = grid.1 + stiffness.1.unwrap_or(0.0);
        let sensitivity = self.sensitivity(design, o, rounded_phi, range);
        let at_round = self.tolerance_band[TOLERANCE_SAMPLES / 2];
        let bar = adv
            .spread_threshold_pct
            .max(uncertainty_pp)
            .max(sensitivity.worst_loss_pct);
        Judged {
            reduction,
            grid,
            stiffness,
            uncertainty_pct,
            uncertainty_pp,
            sensitivity,
            at_round,
            matters: reduction > bar,
            mounting_reduction: pct(o.worst, at_round),
        }
    }

    /// Change of J at the optimum (%) and of the reduction against the
    /// worst phasing (percentage points) on the grid twice as dense.
    fn grid_change(&self, o: &PeriodicOptimum) -> (f64, f64) {
        change(self.dense_grid, o)
    }

    /// The same with the stiffness resolution doubled, when it was run.
    fn stiffness_change(&self, o: &PeriodicOptimum) -> Option<(f64, f64)> {
        self.doubled_stiffness.map(|v| change(v, o))
    }

    /// The loss within the mounting tolerance: the largest J of the
    /// tolerance band against the optimum; a band that reaches the worst
    /// phasing loses the whole spread.
    fn sensitivity(
        &self,
        design: &Design,
        o: &PeriodicOptimum,
        rounded_phi: f64,
        range: f64,
    ) -> Sensitivity {
        let adv = &design.advisor;
        let dphi = tolerance_phi2(design);
        let gap = (o.worst_x - rounded_phi).rem_euclid(range);
        let worst_in_band = if gap.min(range - gap) <= dphi {
            o.worst
        } else {
            f64::NEG_INFINITY
        };
        let band = &self.tolerance_band;
        let band_max = band.iter().copied().fold(worst_in_band, f64::max);
        let loss = (band_max - o.best) / o.best.max(f64::MIN_POSITIVE) * 100.0;
        Sensitivity {
            tolerance_deg: adv.mounting_tolerance_deg,
            tolerance_phi2: dphi,
            objective: [band[0], o.best, band[TOLERANCE_SAMPLES - 1]],
            worst_loss_pct: loss.max(0.0),
        }
    }
}

/// Change of J at the optimum (%) and of the reduction (pp) when the best
/// and worst phasings evaluate to `[best, worst]` under a finer resolution.
fn change([b2, w2]: [f64; 2], o: &PeriodicOptimum) -> (f64, f64) {
    (
        (b2 - o.best).abs() / o.best.max(f64::MIN_POSITIVE) * 100.0,
        (pct(w2, b2) - pct(o.worst, o.best)).abs(),
    )
}

/// The mounting tolerance as a phasing (cycles): `tol z3 / 360`.
fn tolerance_phi2(design: &Design) -> f64 {
    design.advisor.mounting_tolerance_deg * design.teeth[2] as f64 / 360.0
}

/// Step 3 of [`check_design_with`]: J across the drawn mounting's
/// tolerance band, at the optimum and the worst phasing with doubled
/// stiffness resolution and on the grid twice as dense, and at every
/// phasing the spline reaches; the phasings of one objective and train run
/// together in lanes.
fn resolution_checks(
    design: &Design,
    train: &GearTrain,
    objective: &BandObjective,
    o: &PeriodicOptimum,
    rounded_phi: f64,
    progress: Progress,
) -> Result<ResolutionChecks> {
    let y0 = &design.initial_state;
    let (harmonics, stiffness_mode) = stiffness_of(design, train);
    // The resolution of the mesh force: twice the harmonics of an
    // automatic Fourier series, twice the slices of a contact law.
    let doubled = match stiffness_mode {
        "auto" => {
            let h = harmonics[0].max(harmonics[1]);
            Some(train_from_design(&with_harmonics(design, 2 * h))?)
        }
        "slices" => {
            let n = harmonics[0].max(harmonics[1]) as u32;
            Some(train_from_design(&with_slices(design, 2 * n))?)
        }
        _ => None,
    };
    let fine = objective.refined();
    let dphi = tolerance_phi2(design);
    // The drawn mounting is the rounded angle, built within +/- the
    // tolerance: J on TOLERANCE_SAMPLES points across that band (its ends,
    // the rounded angle itself in the middle). The objective need not be
    // smooth in phi_2 (at low speeds it can wiggle on a scale finer than
    // the tolerance), so the ends alone do not bound the loss.
    let half = (TOLERANCE_SAMPLES / 2) as f64;
    let band: Vec<f64> = (0..TOLERANCE_SAMPLES)
        .map(|i| (rounded_phi + (i as f64 - half) / half * dphi).rem_euclid(1.0))
        .collect();
    let reachable = design
        .spline_positions
        .map(|n| achievable_phasings(design.teeth[2], n, train.phasing().phasing_range))
        .unwrap_or_default();
    let mut on_grid = band.clone();
    on_grid.extend(&reachable);
    let pair = [o.best_x, o.worst_x];
    let values = |e: Vec<BandEval>| e.into_iter().map(|e| e.value).collect::<Vec<f64>>();
    let grid_values = values(objective.eval_many(train, &on_grid, y0, progress)?);
    let doubled_stiffness = match &doubled {
        Some(t2) => Some(values(objective.eval_many(t2, &pair, y0, progress)?)),
        None => None,
    };
    let mut dense = fine.eval_many(train, &pair, y0, progress)?;
    let dense_grid = [dense[0].value, dense[1].value];
    let fine_best = dense.swap_remove(0);
    Ok(ResolutionChecks {
        tolerance_band: grid_values[..TOLERANCE_SAMPLES].to_vec(),
        doubled_stiffness: doubled_stiffness.map(|v| [v[0], v[1]]),
        dense_grid,
        fine_best,
        reachable_values: grid_values[TOLERANCE_SAMPLES..].to_vec(),
        reachable,
    })
}

/// The reachable spline positions with their J, best first.
fn achievable_of(
    train: &GearTrain,
    reachable: &[f64],
    values: &[f64],
    at_zero: f64,
) -> Vec<Achievable> {
    let rule = train.phasing();
    let mut out: Vec<Achievable> = reachable
        .iter()
        .zip(values)
        .map(|(&phi, &j)| Achievable {
            phi2: phi,
            mounting_angle_deg: (-phi * rule.mounting_angle_per_unit_phi2_deg)
                .rem_euclid(rule.mounting_angle_period_deg),
            objective: j,
            reduction_vs_zero_pct: pct(at_zero, j),
        })
        .collect();
    out.sort_by(|a, b| {
        a.objective
            .total_cmp(&b.objective)
            .then(a.phi2.total_cmp(&b.phi2))
    });
    out
}

/// The objective per branch at the optimum, speeds in rpm beside Omega1.
fn branches_of(train: &GearTrain, best: &BandEval) -> Branches {
    let omegas: Vec<f64> = best.branches[0].1.iter().map(|p| p.omega1).collect();
    Branches {
        speed_rpm: train
            .physical
            .as_ref()
            .map(|p| omegas.iter().map(|w| p.rpm_from_omega1(*w)).collect()),
        omega1: omegas,
        branches: best
            .branches
            .iter()
            .map(|(d, b)| (*d, b.iter().map(|p| p.value).collect()))
            .collect(),
        worse: best.worse(),
    }
}

/// The natural frequencies of the linearised mean system, in Hz and as
/// the stage-1 primary resonance speed for a physical design.
fn natural_frequencies_of(train: &GearTrain) -> Vec<NaturalFrequency> {
    let modal = train.coefficients().modal();
    modal
        .natural_frequencies
        .iter()
        .enumerate()
        .map(|(j, &w)| NaturalFrequency {
            mode: j + 1,
            per_tau: w,
            hz: train
                .physical
                .as_ref()
                .map(|p| w * p.w_n_rad_s / (2.0 * std::f64::consts::PI)),
            stage1_primary_rpm: train.physical.as_ref().map(|p| p.rpm_from_omega1(w)),
        })
        .collect()
}

/// The decision with the rating's verdict: after it when the gears pass,
/// before it otherwise (a design that cannot be signed leads with that).
fn with_verdict(decision: String, verdict: Option<&RatingVerdict>) -> String {
    match verdict {
        Some(v) if v.status.is_pass() => format!("{decision} {}", v.text),
        Some(v) => format!("{} {decision}", v.text),
        None => decision,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(reduction: f64, unc: f64, tol: f64) -> DecisionInputs {
        DecisionInputs {
            order: None,
            matters: reduction > 1.0_f64.max(unc).max(tol),
            rule_matters: true,
            reduction,
            uncertainty_pp: unc,
            tolerance_loss_pct: tol,
            spread_threshold_pct: 1.0,
            mounting: Mounting {
                reference: "relative".into(),
                angle_deg: 8.5,
                phi2: 0.0,
                period_deg: 9.0,
                note: String::new(),
                datum: None,
            },
            resolution_deg: 0.5,
            tolerance_deg: 0.5,
            mounting_reduction: reduction - 0.1,
            converged: true,
        }
    }

    #[test]
    fn decision_sentences_name_the_reason() {
        let yes = decision_text(&inputs(2.9, 0.3, 0.4));
        assert!(
            yes.starts_with("Mount gear 3 turned 8.5 deg +/- 0.5 deg"),
            "{yes}"
        );
        assert!(yes.contains("2.8 % +/- 0.3 %"), "{yes}");
        let small = decision_text(&inputs(0.18, 0.05, 0.1));
        assert!(
            small.contains("any mounting will do") && small.contains("threshold"),
            "{small}"
        );
        let tol = decision_text(&inputs(1.5, 0.2, 1.9));
        assert!(tol.contains("mounting tolerance can cost"), "{tol}");
        let unc = decision_text(&inputs(1.5, 2.0, 0.1));
        assert!(unc.contains("numerical uncertainty"), "{unc}");
        // An order objective: named, and its gain in dB first (2.8 % of the
        // level is 0.25 dB; 0.3 pp around it 0.03 dB).
        let order = |r, u, t| {
            decision_text(&DecisionInputs {
                order: Some(
                    "order 1 of stage 1, dynamic mesh force, peak over 2000-16000 rpm".into(),
                ),
                ..inputs(r, u, t)
            })
        };
        let yes = order(2.9, 0.3, 0.4);
        assert!(
            yes.contains("order 1 of stage 1, dynamic mesh force, peak over 2000-16000 rpm: 0.25 dB +/- 0.03 dB below the worst mounting (2.8 % +/- 0.3 %"),
            "{yes}"
        );
        let no = order(0.18, 0.05, 0.1);
        assert!(
            no.contains("gains only 0.02 dB (0.18 % of the level)"),
            "{no}"
        );
    }

    #[test]
    fn reductions_in_db_are_level_ratios() {
        // Half the level is 6.02 dB; a 10 % reduction 0.915 dB, +/- 1 pp
        // about 0.1 dB; an increase is negative.
        assert!((db_of_reduction(50.0) - 20.0 * 2f64.log10()).abs() < 1e-12);
        assert!((db_of_reduction(10.0) - 0.915_149).abs() < 1e-6);
        assert!(
            (db_uncertainty(10.0, 1.0) - (db_of_reduction(11.0) - db_of_reduction(10.0))).abs()
                < 1e-12
        );
        assert!(db_of_reduction(-10.0) < 0.0);
    }
}

//! `recommend`: from a target ratio to ranked, sized, phased tooth sets.
//!
//! Pipeline: enumerate tooth sets ([`super::enumerate`]) -> size each with
//! the geometric program ([`super::sizing`]), dropping infeasible sets with
//! their reason -> keep the `pool` lightest feasible sets for the dynamics ->
//! for each, the gcd screen: `Phi_2 >= threshold` gets the full phasing
//! search ([`super::check`]); the others get a coarse measurement of the
//! spread only (any mounting angle will do, unless the measurement says the
//! rule is wrong) -> rank.
//!
//! Ranking (`rank.rs`): the rating status first (sets that pass rank before
//! those not converged, not rated because their teeth separate, and
//! failing); then `[advisor] rank_by`: `pareto` (default; Pareto layers of
//! vibration and mass, lightest first within a layer), `vibration` or
//! `mass`. Vibration is the band-averaged weighted RMS velocity of the
//! dynamic transmission errors at the reviewer's mounting, `J b_n w_n`
//! (m/s); then |ratio error| and the teeth (deterministic tie-break).
//!
//! One idea per file: the screening of the enumerated sets before the
//! dynamics (`screen`: sizing limits, the mass lower bound, the hunting
//! order), the closed sizing loop with the model's dynamic factor
//! ([`sizing_loop`]) and the work estimates ([`work`]).

mod rank;
mod screen;
pub mod sizing_loop;
pub mod work;

pub use rank::pareto_layers;
use rank::{fails, rank};
use screen::*;
pub use screen::{candidate_design, hunting_first, mass_lower_bound, sizing_limits};
use sizing_loop::*;
pub use sizing_loop::{LoopStep, MAX_LOOP_CHECKS, MAX_LOOP_SIZINGS, SizingLoop};
pub use work::{ESTIMATE_LOOP_BANDS, analysis_work, set_work};

use crate::analysis::sweep::Progress;
use crate::design::check::{CheckReport, check_design};
use crate::design::enumerate::{EnumerateSettings, ToothSet, enumerate};
use crate::design::objective::{Measure, weighted};
use crate::design::rate::SizingKv;
use crate::design::sizing::{SizingLimits, SizingOutcome, StageSize, size_train};
use crate::error::{Error, Result};
use crate::input::{Design, DesignForm};
use crate::model::GearTrain;
use crate::model::build::{settings_from, train_from_design};
use crate::par::try_map_in_order;
use crate::settings::SimSettings;
use rayon::prelude::*;
use serde::Serialize;

/// Settings of a recommendation.
#[derive(Debug, Clone, PartialEq)]
pub struct RecommendSettings {
    /// Enumeration settings (target ratio, tolerance, filters).
    pub enumerate: EnumerateSettings,
    /// Feasible sets where the gcd rule says phasing matters (lightest first)
    /// analysed with the dynamic model and the phasing search.
    pub pool: usize,
    /// Feasible sets the gcd rule calls negligible (lightest first) analysed
    /// too, as references: phasing-free alternatives, measured for the rule.
    pub references: usize,
}

/// One ranked candidate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// Rank, 1 = best.
    pub rank: usize,
    /// Teeth `[z1, z2, z3, z4]`.
    pub teeth: [u32; 4],
    /// Overall ratio `(z2/z1)(z4/z3)`.
    pub ratio: f64,
    /// `(i - I) / I`.
    pub ratio_error: f64,
    /// `Phi_2 = gcd(z2, z3) / z2`.
    pub phasing_range: f64,
    /// Verdict of the gcd rule.
    pub rule_matters: bool,
    /// The verdict on the converged objective (see `CheckReport::matters`).
    pub phasing_matters: bool,
    /// The same verdict under the key `check --json` uses.
    pub matters: bool,
    /// Measured largest spread at one speed (%, information).
    pub spread_pct: f64,
    /// Best phasing found (cycles).
    pub optimal_phi2: f64,
    /// Worst phasing found (cycles).
    pub worst_phi2: f64,
    /// Recommended mounting angle of gear 3 from its `phi2 = 0` position,
    /// rounded to the manufacturable resolution (degrees), when phasing matters.
    pub mounting_angle_deg: Option<f64>,
    /// Reduction of the optimum against the worst phasing (%).
    pub reduction_vs_worst_pct: f64,
    /// Reduction of the optimum against phi2 = 0 (%).
    pub reduction_vs_zero_pct: f64,
    /// Numerical uncertainty of the reductions (pp).
    pub uncertainty_pp: f64,
    /// Largest loss within the mounting tolerance (%).
    pub tolerance_loss_pct: f64,
    /// The decision sentence.
    pub decision: String,
    /// Every load case's result (docs/advice.md section 1c) when the base
    /// design has `[[load_case]]` tables; omitted otherwise (the one
    /// full-load case is the candidate itself).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub load_cases: Vec<crate::design::check::LoadCaseResult>,
    /// Discretisation and convergence of the candidate's objective.
    pub objective: crate::design::check::ObjectiveSummary,
    /// ISO 6336 rating of both stages with the model's dynamic factor (base
    /// designs with a `[rating]` section), at the final geometry of the
    /// sizing loop.
    pub rating: Option<crate::design::rate::Rating>,
    /// The sizing loop (size with ISO `K_v`, run the dynamics, re-size with
    /// the model's `K_v`, ...): base designs with a `[rating]` section.
    pub sizing_loop: Option<SizingLoop>,
    /// Vibration at the mounting a reviewer would use (the rounded optimum
    /// when phasing matters, else as drawn), `J b_n w_n` (m/s): the
    /// weighted RMS of the states (with an order objective, that of the
    /// optimum phasing's points).
    pub vibration_m_s: f64,
    /// An order objective's `J` at that mounting, in the objective's unit
    /// (`objective.unit`: N, um): what ranks the candidates in its place of
    /// `vibration_m_s`. Omitted with the RMS objective.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective_level: Option<f64>,
    /// Module per stage (mm), snapped to ISO 54: the normal module `m_n`
    /// of a helical stage.
    pub module_mm: [f64; 2],
    /// Helix angle `beta` per stage at the reference circle (degrees; 0 =
    /// spur): sized within `[limits] helix_angle_deg` when the base design
    /// gives that range, else the base design's.
    pub helix_angle_deg: [f64; 2],
    /// Face width per stage (mm).
    pub face_width_mm: [f64; 2],
    /// Centre distance per stage (mm).
    pub centre_distance_mm: [f64; 2],
    /// Profile shifts `x1..x4`.
    pub profile_shift: [f64; 4],
    /// Hunting-tooth flags per stage.
    pub hunting: [bool; 2],
    /// Contact ratio per stage.
    pub contact_ratio: [f64; 2],
    /// Gear mass (kg), solid pitch-circle discs.
    pub mass_kg: f64,
    /// A phasing-free reference (the gcd rule calls phasing negligible).
    pub reference: bool,
    /// The rating verdict (`pass`, `not-converged`, `not-rated`, `fail`;
    /// base designs with a `[rating]` section).
    pub rating_status: Option<crate::design::check::RatingStatus>,
    /// Pareto layer of (vibration, mass) among the candidates of the same
    /// rating status (0 = the front: no other set is both lighter and
    /// quieter).
    pub pareto_layer: usize,
    /// Stresses after snapping: bending (pinion, wheel) and contact, MPa, per stage.
    #[serde(skip)]
    pub stages: [StageSize; 2],
    /// The candidate as a design (base design with these teeth and sizes).
    #[serde(skip)]
    pub design: Design,
    /// The phasing check.
    #[serde(skip)]
    pub check: CheckReport,
}

impl Candidate {
    /// What ranks the candidate's vibration: the order objective's level
    /// when the design chose one, else `vibration_m_s`.
    pub fn ranking_level(&self) -> f64 {
        self.objective_level.unwrap_or(self.vibration_m_s)
    }
}

/// A tooth set dropped by sizing, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Dropped {
    /// Teeth.
    pub teeth: [u32; 4],
    /// Why.
    pub reason: String,
}

/// One selection of the sets to analyse: sized with one dynamic factor.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Selection {
    /// The `K_v` per stage the sets were sized with: `None` for ISO 6336-1
    /// method B (the first selection), else the largest the dynamic model
    /// found in the earlier selection's candidates.
    pub k_v: Option<[f64; 2]>,
    /// Sets feasible with it.
    pub feasible: usize,
    /// Sets analysed (the lightest feasible not analysed before).
    pub analysed: usize,
    /// Of those, the sets that pass their rating after the loop.
    pub passing: usize,
    /// Why the first infeasible sets were dropped (up to 3).
    pub examples: Vec<String>,
    /// No set left unsized by the mass-bound cut can be lighter than the
    /// heaviest set analysed in this selection ([`SizingCut`]).
    pub cut_proven: bool,
}

/// The whole recommendation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recommendation {
    /// Tooth sets enumerated.
    pub enumerated: usize,
    /// Sets sized exactly (the lightest by the continuous lower bound).
    pub sized: usize,
    /// Sets that passed sizing.
    pub feasible: usize,
    /// Dropped sets (first 50) with reasons.
    pub dropped: Vec<Dropped>,
    /// Number of dropped sets in all.
    pub dropped_count: usize,
    /// Candidates in rank order.
    pub candidates: Vec<Candidate>,
    /// Analysed sets dropped because the model's response on their band
    /// grows without bound (a divergence a finer step repeats), in
    /// analysis order.
    pub unbounded: Vec<Dropped>,
    /// The selections of sets analysed (a second one, sized with the
    /// model's `K_v`, when no set of the first passes its rating).
    pub selections: Vec<Selection>,
    /// Whether the sizing's cut by the mass lower bound is safe.
    pub cut: SizingCut,
    /// The ranking rule used (`[advisor] rank_by` of the base design).
    pub rank_by: crate::input::RankBy,
    /// Seconds spent per phase `[enumeration, sizing, dynamics]` (not in reports).
    #[serde(skip)]
    pub timing_s: [f64; 3],
}

/// The result of analysing one chosen set: its final geometry, full check
/// and sizing loop ([`SetAnalysis::Analysed`]); [`Prepared::finish`] turns
/// it into a [`Candidate`].
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Analysed {
    /// Final sizes per stage.
    pub sizes: [StageSize; 2],
    /// Final gear mass (kg).
    pub mass_kg: f64,
    /// The full check (or the screen) of the final geometry.
    pub check: CheckReport,
    /// The check's objective evaluations (`check.search.evals`, which the
    /// check's own serialization leaves out).
    pub evals: Vec<crate::design::objective::BandEval>,
    /// The sizing loop (base designs with a `[rating]` section).
    pub sizing_loop: Option<SizingLoop>,
}

/// What analysing one chosen set gave: its analysis, or an unbounded
/// response of the model on its band (a divergence that a finer step
/// repeats), for which the set is dropped. This is what a shard of
/// `recommend --shard` stores per set.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub enum SetAnalysis {
    /// The set's final geometry, full check and sizing loop.
    Analysed(Box<Analysed>),
    /// A simulation of the set's band grew without bound.
    Unbounded(Box<crate::error::Unbounded>),
}

/// A recommendation up to the dynamics: the tooth sets enumerated, the
/// lightest sized, and the first selection of sets to analyse
/// (`Prepared::chosen`). Deterministic: every shard of a sharded run
/// prepares the same.
pub struct Prepared<'a> {
    base: &'a Design,
    s: &'a RecommendSettings,
    sets: Vec<ToothSet>,
    limits: SizingLimits,
    bounds: Vec<(f64, usize)>,
    n_size: usize,
    feasible: Vec<Feasible>,
    dropped: Vec<Dropped>,
    settings: SimSettings,
    chosen: Vec<Feasible>,
    cut: SizingCut,
    t: [std::time::Instant; 3],
}

/// Whether sizing only the lightest sets by their mass lower bound could
/// have left out a set lighter than one analysed (docs/sizing.md).
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct SizingCut {
    /// Sets sized exactly.
    pub sized: usize,
    /// Sets enumerated.
    pub sets: usize,
    /// Mass lower bound of the first set left unsized, kg (`None`: every
    /// set was sized, or the rest cannot fit the limits).
    pub first_unsized_bound_kg: Option<f64>,
    /// Mass of the heaviest set of the first selection, kg.
    pub heaviest_chosen_kg: f64,
    /// The first unsized set's bound is above the heaviest chosen set (or
    /// every set was sized): no set left out can be lighter than one chosen.
    pub proven: bool,
    /// Times the cut was doubled to reach that.
    pub widened: usize,
}

impl<'a> Prepared<'a> {
    /// Enumerate, bound, size and choose the first selection.
    pub fn new(base: &'a Design, s: &'a RecommendSettings) -> Result<Self> {
        let DesignForm::Physical(p) = &base.form else {
            return Err(Error::invalid(
                "design",
                "dimensionless",
                "a physical base design (recommend sizes real gears)",
            ));
        };
        let t0 = std::time::Instant::now();
        let sets = enumerate(&s.enumerate)?;
        let t1 = std::time::Instant::now();
        let limits = sizing_limits(&base.limits, p);
        limits.check()?;
        // Size exactly only the sets that can be light: the lightest by the
        // continuous lower bound (all sets), then the clarabel GP and
        // snapping. With a rating, the bound uses its permissible stresses
        // and K_A K_Hbeta (K_v = 1, Y_F Y_S by the tip-load fit, Z_B = 1:
        // still a bound), so that it orders the sets as the rated sizing
        // will.
        let bound_limits = match &base.rating {
            Some(r) => SizingLimits {
                allowable_bending_mpa: r
                    .sigma_flim_mpa
                    .iter()
                    .fold(f64::INFINITY, |a, &x| a.min(2.0 * x / r.s_fmin)),
                allowable_contact_mpa: r
                    .sigma_hlim_mpa
                    .iter()
                    .fold(f64::INFINITY, |a, &x| a.min(x / r.s_hmin)),
                load_factor: r.application_factor * r.face_load_factor,
                ..limits.clone()
            },
            None => limits.clone(),
        };
        let mut bounds: Vec<(f64, usize)> = sets
            .par_iter()
            .enumerate()
            .map(|(i, set)| (mass_lower_bound(set, p.torque_nm, &bound_limits), i))
            .collect();
        bounds.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let n_size = ((s.pool + s.references) * SIZE_FACTOR)
            .max(SIZE_MIN)
            .min(bounds.len());
        let mut prepared = Prepared {
            base,
            s,
            sets,
            limits,
            bounds,
            n_size,
            feasible: Vec::new(),
            dropped: Vec::new(),
            settings: settings_from(&base.numerics),
            chosen: Vec::new(),
            cut: SizingCut::default(),
            t: [t0, t1, t1],
        };
        let (mut feasible, mut dropped) = prepared.size_sets([SizingKv::Iso; 2], 0)?;
        let mut chosen = prepared.choose(&feasible, &[]);
        // The cut is safe when the first set left unsized has a mass lower
        // bound above the heaviest chosen set (the bound holds for every
        // K_v >= 1, so also for the model's): widen it until it is, or
        // until every set is sized.
        let mut widened = 0;
        loop {
            let heaviest = chosen.iter().map(|c| c.2).fold(0.0, f64::max);
            let next = prepared.bounds.get(prepared.n_size).map(|b| b.0);
            let proven = next.is_none_or(|b| b > heaviest);
            if proven || prepared.n_size == prepared.bounds.len() {
                prepared.cut = SizingCut {
                    sized: prepared.n_size,
                    sets: prepared.bounds.len(),
                    first_unsized_bound_kg: next.filter(|b| b.is_finite()),
                    heaviest_chosen_kg: heaviest,
                    proven,
                    widened,
                };
                break;
            }
            let from = prepared.n_size;
            prepared.n_size = (2 * prepared.n_size).min(prepared.bounds.len());
            widened += 1;
            let (more, more_dropped) = prepared.size_sets([SizingKv::Iso; 2], from)?;
            feasible.extend(more);
            feasible.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.teeth.cmp(&b.0.teeth)));
            dropped.extend(more_dropped);
            chosen = prepared.choose(&feasible, &[]);
        }
        prepared.chosen = chosen;
        prepared.feasible = feasible;
        prepared.dropped = dropped;
        prepared.t[2] = std::time::Instant::now();
        Ok(prepared)
    }

    /// Teeth of the first selection's sets, in analysis order.
    pub fn chosen_teeth(&self) -> Vec<[u32; 4]> {
        self.chosen.iter().map(|c| c.0.teeth).collect()
    }

    /// Estimated RK4 steps of analysing each set of the first selection
    /// (one check of its first sizing; the sizing loop may add more).
    pub fn costs(&self) -> Result<Vec<f64>> {
        try_map_in_order(self.chosen.par_iter(), |(set, sizes, _)| {
            let design = candidate_design(self.base, set, sizes)?;
            let train = train_from_design(&design)?;
            Ok(crate::design::check::check_work(&design, &train, &self.settings, 1)?.steps as f64)
        })
    }

    /// Size the sets `bounds[from..n_size]` with `kv`: the feasible ones
    /// (lightest first) and the dropped ones with their reasons.
    fn size_sets(&self, kv: [SizingKv; 2], from: usize) -> Result<(Vec<Feasible>, Vec<Dropped>)> {
        let (base, limits) = (self.base, &self.limits);
        let DesignForm::Physical(p) = &base.form else {
            unreachable!("checked in Prepared::new")
        };
        let outcomes: Vec<(usize, SizeResult)> =
            try_map_in_order(self.bounds[from..self.n_size].par_iter(), |&(_, i)| {
                let set = &self.sets[i];
                Ok((
                    i,
                    match base.rating {
                        Some(_) => size_rated(base, set, limits, kv)?,
                        None => match size_train(set.teeth, p.torque_nm, limits)? {
                            SizingOutcome::Sized {
                                snapped, mass_kg, ..
                            } => Ok((snapped, mass_kg)),
                            SizingOutcome::Infeasible { reason } => Err(reason),
                        },
                    },
                ))
            })?;
        let mut feasible = Vec::new();
        let mut dropped = Vec::new();
        for (i, outcome) in outcomes {
            match outcome {
                Ok((snapped, mass_kg)) => feasible.push((self.sets[i].clone(), snapped, mass_kg)),
                Err(reason) => dropped.push(Dropped {
                    teeth: self.sets[i].teeth,
                    reason,
                }),
            }
        }
        feasible.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.teeth.cmp(&b.0.teeth)));
        Ok((feasible, dropped))
    }

    fn choose(&self, feasible: &[Feasible], skip: &[[u32; 4]]) -> Vec<Feasible> {
        let threshold = self.base.advisor.threshold;
        let fresh = |f: &&Feasible| !skip.contains(&f.0.teeth);
        feasible
            .iter()
            .filter(fresh)
            .filter(|f| f.0.phasing_range >= threshold)
            .take(self.s.pool)
            .chain(
                feasible
                    .iter()
                    .filter(fresh)
                    .filter(|f| f.0.phasing_range < threshold)
                    .take(self.s.references),
            )
            .cloned()
            .collect()
    }

    /// Analyse the first selection's sets `range` (in parallel, collected
    /// in order): the sizing loop and the full check of each.
    pub fn analyse(
        &self,
        range: std::ops::Range<usize>,
        progress: Progress,
    ) -> Result<Vec<SetAnalysis>> {
        self.analyse_sets(&self.chosen[range], progress)
    }

    fn analyse_sets(&self, chosen: &[Feasible], progress: Progress) -> Result<Vec<SetAnalysis>> {
        try_map_in_order(chosen.par_iter(), |f| match self.analyse_set(f, progress) {
            Ok(a) => Ok(SetAnalysis::Analysed(Box::new(a))),
            Err(Error::Unbounded(u)) => Ok(SetAnalysis::Unbounded(u)),
            Err(e) => Err(e),
        })
    }

    /// The sizing loop and the full check of one chosen set; a confirmed
    /// unbounded response is [`Error::Unbounded`].
    fn analyse_set(&self, (set, sizes, mass): &Feasible, progress: Progress) -> Result<Analysed> {
        let (base, settings) = (self.base, &self.settings);
        // The sets share the pool: their sweeps form fuller lane groups
        // while several are in flight.
        let _job = crate::analysis::lanes::OuterJob::start();
        let full_check = |design: &Design, train: &GearTrain| {
            if set.phasing_range >= base.advisor.threshold {
                check_design(design, train, settings, progress)
            } else {
                screen(design, train, settings, progress)
            }
            .map_err(|e| e.as_finding())
        };
        let (sizes, mass_kg, check, sizing_loop) = if base.rating.is_some() {
            let l = close_loop(
                base,
                set,
                sizes,
                *mass,
                &self.limits,
                settings,
                &full_check,
                progress,
            )?;
            (l.sizes, l.mass_kg, l.check, Some(l.summary))
        } else {
            let design = candidate_design(base, set, sizes)?;
            let train = train_from_design(&design)?;
            let check = full_check(&design, &train)?;
            (sizes.clone(), *mass, check, None)
        };
        Ok(Analysed {
            sizes,
            mass_kg,
            evals: check.search.evals.clone(),
            check,
            sizing_loop,
        })
    }

    /// The candidates of the sets `chosen` from their analyses (in order);
    /// a set whose band holds an unbounded response joins `unbounded`.
    fn candidates(
        &self,
        chosen: &[Feasible],
        analyses: Vec<SetAnalysis>,
        unbounded: &mut Vec<Dropped>,
    ) -> Result<Vec<Candidate>> {
        let mut out = Vec::new();
        for (f, a) in chosen.iter().zip(analyses) {
            match a {
                SetAnalysis::Analysed(a) => out.push(self.candidate(f, *a)?),
                SetAnalysis::Unbounded(u) => unbounded.push(Dropped {
                    teeth: f.0.teeth,
                    reason: u.reason(),
                }),
            }
        }
        Ok(out)
    }

    /// The candidate of set `f` from its analysis.
    fn candidate(&self, f: &Feasible, a: Analysed) -> Result<Candidate> {
        let set = &f.0;
        let Analysed {
            sizes,
            mass_kg: mass,
            mut check,
            evals,
            sizing_loop,
        } = a;
        check.search.evals = evals;
        let design = candidate_design(self.base, set, &sizes)?;
        let train = train_from_design(&design)?;
        let sc = train.physical.as_ref().expect("physical candidate");
        let matters = check.matters;
        Ok(Candidate {
            rank: 0,
            teeth: set.teeth,
            ratio: set.ratio,
            ratio_error: set.ratio_error,
            phasing_range: set.phasing_range,
            rule_matters: check.rule_matters,
            phasing_matters: matters,
            matters,
            spread_pct: check.spread_pct,
            optimal_phi2: check.optimal_phi2,
            worst_phi2: check.worst_phi2,
            mounting_angle_deg: check.mounting_angle_deg,
            reduction_vs_worst_pct: check.reduction_vs_worst_pct,
            reduction_vs_zero_pct: check.reduction_vs_zero_pct,
            uncertainty_pp: check.uncertainty_pp,
            tolerance_loss_pct: check.tolerance_loss_pct,
            decision: check.decision.clone(),
            load_cases: if check.load_cases.len() > 1 || !design.load_cases.is_empty() {
                check.load_cases.clone()
            } else {
                Vec::new()
            },
            objective: check.objective.clone(),
            rating: check.rating.clone(),
            sizing_loop,
            vibration_m_s: match &check.objective.definition.measure {
                Measure::Rms => check.mounting_objective,
                Measure::Orders(_) => {
                    let best = check.search.best_eval();
                    let w = &check.objective.definition.weights;
                    let n = best.points().count().max(1) as f64;
                    best.points().map(|p| weighted(&p.rms, w)).sum::<f64>() / n
                }
            } * sc.b_n_m
                * sc.w_n_rad_s,
            objective_level: match &check.objective.definition.measure {
                Measure::Rms => None,
                Measure::Orders(_) => Some(check.mounting_objective),
            },
            module_mm: [sizes[0].module_mm, sizes[1].module_mm],
            helix_angle_deg: match &design.form {
                crate::input::DesignForm::Physical(p) => p.gears.helix_angle_deg,
                crate::input::DesignForm::Dimensionless(_) => [0.0; 2],
            },
            face_width_mm: [sizes[0].face_width_mm, sizes[1].face_width_mm],
            centre_distance_mm: [sizes[0].centre_distance_mm, sizes[1].centre_distance_mm],
            profile_shift: set.profile_shift,
            hunting: set.hunting,
            contact_ratio: set.contact_ratio,
            mass_kg: mass,
            reference: set.phasing_range < self.base.advisor.threshold,
            rating_status: check.rating_verdict.as_ref().map(|v| v.status),
            pareto_layer: 0,
            stages: sizes,
            design,
            check,
        })
    }

    /// The recommendation from the analyses of the first selection (in
    /// order): a second selection sized with the model's `K_v` when no set
    /// of the first passes its rating (analysed here), then the ranking.
    pub fn finish(self, first: Vec<SetAnalysis>, progress: Progress) -> Result<Recommendation> {
        assert_eq!(
            first.len(),
            self.chosen.len(),
            "one analysis per chosen set"
        );
        let base = self.base;
        let mut unbounded = Vec::new();
        let mut candidates = self.candidates(&self.chosen, first, &mut unbounded)?;
        let mut dropped = self.dropped.clone();
        let mut selections = vec![Selection {
            k_v: None,
            feasible: self.feasible.len(),
            analysed: self.chosen.len(),
            passing: candidates.iter().filter(|c| !fails(c)).count(),
            examples: Vec::new(),
            cut_proven: self.cut.proven,
        }];
        // No set sized with ISO's K_v passes its stresses with the model's:
        // size every set again with the largest K_v the dynamics found, and
        // analyse the lightest of those that were not analysed yet (sets
        // not rated because their teeth separate do not call for it: a
        // larger K_v does not close the contact).
        let stress_fails = |c: &Candidate| c.rating.as_ref().is_some_and(|r| !r.pass);
        if base.rating.is_some() && !candidates.is_empty() && candidates.iter().all(stress_fails) {
            let kv: [SizingKv; 2] = std::array::from_fn(|st| {
                let (k_v, at_rpm) = candidates
                    .iter()
                    .map(|c| {
                        (
                            c.check.loads.dynamic_factor[st],
                            c.check.loads.dynamic_factor_at[st],
                        )
                    })
                    .fold((1.0, 0.0), |a, x| if x.0 > a.0 { x } else { a });
                SizingKv::Model { k_v, at_rpm }
            });
            let (feasible2, dropped2) = self.size_sets(kv, 0)?;
            let seen: Vec<[u32; 4]> = candidates
                .iter()
                .map(|c| c.teeth)
                .chain(unbounded.iter().map(|d| d.teeth))
                .collect();
            let chosen2 = self.choose(&feasible2, &seen);
            let heaviest2 = chosen2.iter().map(|c| c.2).fold(0.0, f64::max);
            let cut_proven = self.bounds.get(self.n_size).is_none_or(|b| b.0 > heaviest2);
            let analysed2 = self.analyse_sets(&chosen2, progress)?;
            let more = self.candidates(&chosen2, analysed2, &mut unbounded)?;
            selections.push(Selection {
                k_v: Some(kv_values(&kv)),
                feasible: feasible2.len(),
                analysed: chosen2.len(),
                passing: more.iter().filter(|c| !fails(c)).count(),
                examples: dropped2
                    .iter()
                    .take(3)
                    .map(|d| format!("{:?}: {}", d.teeth, d.reason))
                    .collect(),
                cut_proven,
            });
            candidates.extend(more);
        }
        // Sets that pass their rating rank before those that cannot be
        // signed; then the rule of `[advisor] rank_by` (rank.rs).
        let layers = rank(&mut candidates, base.advisor.rank_by);
        for (c, l) in candidates.iter_mut().zip(layers) {
            c.pareto_layer = l;
        }
        if base.advisor.prefer_hunting {
            // Failing sets carry an infinite vibration key, so a hunting set
            // never moves across the pass/fail boundary.
            let keys: Vec<(f64, f64, bool)> = candidates
                .iter()
                .map(|c| {
                    let v = if fails(c) {
                        f64::INFINITY
                    } else {
                        c.ranking_level()
                    };
                    (v, c.mass_kg, c.hunting[0] && c.hunting[1])
                })
                .collect();
            let order = hunting_first(&keys, base.advisor.tie_tolerance_pct / 100.0);
            let mut slots: Vec<Option<Candidate>> = candidates.into_iter().map(Some).collect();
            candidates = order
                .iter()
                .map(|&k| slots[k].take().expect("a permutation"))
                .collect();
        }
        for (i, c) in candidates.iter_mut().enumerate() {
            c.rank = i + 1;
        }
        let t3 = std::time::Instant::now();
        let [t0, t1, t2] = self.t;
        let dropped_count = dropped.len();
        dropped.truncate(50);
        Ok(Recommendation {
            enumerated: self.sets.len(),
            sized: self.n_size,
            feasible: self.feasible.len(),
            dropped,
            dropped_count,
            candidates,
            unbounded,
            selections,
            rank_by: base.advisor.rank_by,
            cut: self.cut.clone(),
            timing_s: [
                (t1 - t0).as_secs_f64(),
                (t2 - t1).as_secs_f64(),
                (t3 - t2).as_secs_f64(),
            ],
        })
    }
}

/// Run the pipeline on a physical base design: [`Prepared::new`], the
/// analysis of the first selection, [`Prepared::finish`].
pub fn recommend(
    base: &Design,
    s: &RecommendSettings,
    progress: Progress,
) -> Result<Recommendation> {
    let prepared = Prepared::new(base, s)?;
    let first = prepared.analyse(0..prepared.chosen.len(), progress)?;
    prepared.finish(first, progress)
}

#[cfg(test)]
mod tests {
    use super::hunting_first;

    /// Regression: with `allowable_bending_mpa = 5000` the bound ignored the
    /// geometric limits, so the 200 "lightest" sets were huge tooth counts
    /// that no module fits ("200 sized, 0 feasible").
    #[test]
    fn mass_bound_respects_the_geometric_limits() {
        use super::mass_lower_bound;
        use crate::design::enumerate::{EnumerateSettings, Rational, enumerate};
        use crate::design::sizing::SizingLimits;
        let l = SizingLimits {
            allowable_bending_mpa: 5000.0,
            allowable_contact_mpa: 5000.0,
            face_width_to_module: (8.0, 16.0),
            module_mm: (1.0, 4.0),
            face_width_mm: (8.0, 40.0),
            centre_distance_max_mm: Some(110.0),
            ..SizingLimits::default()
        };
        let s = EnumerateSettings::new(Rational::parse_decimal("ratio", "2.57").unwrap());
        let sets = enumerate(&s).unwrap();
        let find = |t: [u32; 4]| sets.iter().find(|x| x.teeth == t).unwrap();
        // 122/149/72/150 needs m <= 2 a / (z3 + z4) = 0.99 mm < m_min.
        assert_eq!(
            mass_lower_bound(find([122, 149, 72, 150]), 120.0, &l),
            f64::INFINITY
        );
        let small = mass_lower_bound(find([19, 25, 20, 39]), 120.0, &l);
        assert!(small.is_finite() && small > 0.0);
        // The bound is at least the mass of the smallest allowed gears.
        let z: [f64; 4] = [19.0, 25.0, 20.0, 39.0];
        let least = 7850.0
            * std::f64::consts::FRAC_PI_4
            * 8.0
            * (z.iter().map(|v| v * v).sum::<f64>())
            * 1e-9;
        assert!(small >= least * (1.0 - 1e-12), "{small} vs {least}");
    }

    #[test]
    fn hunting_sets_move_up_only_within_the_tie_tolerance() {
        // (vibration, mass, hunting) in rank order.
        let keys = [
            (1.000, 3.00, false),
            (1.005, 3.01, true), // within 1 % of rank 1: moves up
            (1.020, 3.00, false),
            (1.100, 3.00, true), // 10 % worse: stays
        ];
        assert_eq!(hunting_first(&keys, 0.01), vec![1, 0, 2, 3]);
        assert_eq!(hunting_first(&keys, 0.0), vec![0, 1, 2, 3]);
        // A mass outside the tolerance blocks the swap.
        let keys = [(1.0, 3.0, false), (1.0, 3.5, true)];
        assert_eq!(hunting_first(&keys, 0.01), vec![0, 1]);
    }
}

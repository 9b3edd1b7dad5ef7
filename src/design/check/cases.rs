//! The check over a design's load cases (docs/model.md section 24,
//! docs/advice.md section 1c): each case checked on its own train (its
//! torque, band and, on the coast flank, the mirrored flanks), then the
//! combined objective `J = sum_c s_c J_c` (shares `s_c` = the weights over
//! their sum) searched, its uncertainty and tolerance loss measured with the
//! same rules from the cases' own resolution checks, and the decision told
//! where the best mounting of one case is worse than as drawn for another.

use super::*;
use crate::input::LoadCase;

/// One load case's result in a check.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct LoadCaseResult {
    /// The case's name.
    pub name: String,
    /// Its weight as written (default 1).
    pub weight: f64,
    /// Its share of the combined objective: the weight over the weights'
    /// sum.
    pub share: f64,
    /// The torque in words (`drive, 30 % of full load`, `coast, -120 N m`).
    pub torque: String,
    /// The signed input torque T1 when it is one torque over the case's
    /// band, N m (negative: coast); `None` for a curve.
    pub torque_nm: Option<f64>,
    /// The signed input torque T1 at the ends of the case's band, N m.
    pub torque_range_nm: [f64; 2],
    /// Whether the case loads the coast flank (negative torque).
    pub coast: bool,
    /// The loaded flank: `"drive"` or `"coast"`.
    pub loaded_flank: String,
    /// The case's input speed band, rpm.
    pub band_rpm: [f64; 2],
    /// Signed static mesh forces of both stages at the case's largest
    /// torque, N (negative: contact on the coast flank, `u < -b`).
    pub static_mesh_force_n: [f64; 2],
    /// The case's own optimum (cycles).
    pub optimal_phi2: f64,
    /// The case's own worst phasing (cycles).
    pub worst_phi2: f64,
    /// The case's own reduction against its worst phasing, %.
    pub reduction_vs_worst_pct: f64,
    /// The same in dB (order objectives).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reduction_vs_worst_db: Option<f64>,
    /// The case's own gain of its optimum over as drawn, %.
    pub reduction_vs_zero_pct: f64,
    /// Numerical uncertainty of the case's reductions, pp.
    pub uncertainty_pp: f64,
    /// The same in dB (order objectives).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty_db: Option<f64>,
    /// Whether phasing matters for this case alone.
    pub matters: bool,
    /// The case's objective as drawn (`phi2 = 0`).
    pub objective_as_drawn: f64,
    /// The case's objective at the mounting the check recommends (the
    /// rounded combined optimum when phasing matters, else as drawn).
    pub objective_at_mounting: f64,
    /// The recommended mounting against as drawn for this case:
    /// `(J(0) - J(mounting)) / J(0) * 100`, %; negative: worse than as
    /// drawn.
    pub mounting_vs_drawn_pct: f64,
    /// The same in dB (order objectives).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mounting_vs_drawn_db: Option<f64>,
    /// Largest fraction of the time with tooth separation at the case's
    /// optimum, per stage.
    pub max_contact_loss: [f64; 2],
    /// The case's own decision sentence.
    pub decision: String,
    /// Whether J weights the case's speeds by its time share
    /// (`speed_weights` or a duty cycle).
    pub speed_weighted: bool,
    /// The duty cycle the case was read from, when it was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duty_cycle: Option<crate::input::duty_cycle::DutyCycle>,
    /// Whether this is the reference case (the largest torque, first of
    /// equals): the combined report's loads, rating and per-speed figures
    /// are its own at the combined optimum.
    pub reference: bool,
}

/// A load case checked on its own.
struct CaseRun {
    case: LoadCase,
    design: Design,
    train: GearTrain,
    report: CheckReport,
}

/// The signed static mesh forces (N) and the torques at the band's ends
/// (N m) of a case's train.
fn case_loads(case: &LoadCase, d: &Design, train: &GearTrain) -> ([f64; 2], [f64; 2]) {
    let sign = if case.coast { -1.0 } else { 1.0 };
    let forces = train.physical.as_ref().map_or([f64::NAN; 2], |p| {
        p.static_mesh_forces_n().map(|f| sign * f)
    });
    let band = d.operating.speed_rpm.unwrap_or([f64::NAN; 2]);
    (forces, band.map(|n| sign * d.operating.torque_at_rpm(n)))
}

/// The entry of a case whose report is `r`, with the shares `share` and
/// the objective at the recommended mounting `at_mounting`.
fn case_result(run: &CaseRun, share: f64, at_mounting: f64, reference: bool) -> LoadCaseResult {
    let (case, r) = (&run.case, &run.report);
    let (forces, range) = case_loads(case, &run.design, &run.train);
    let is_order = r.reduction_vs_worst_db.is_some();
    let db = |x: f64| is_order.then(|| db_of_reduction(x));
    let drawn = r.search.optimum.at_zero;
    let vs = pct(drawn, at_mounting);
    let constant = matches!(
        run.design.operating.torque,
        Some(crate::input::InputTorque::Constant(_))
    );
    LoadCaseResult {
        name: case.name.clone(),
        weight: case.weight,
        share,
        torque: case.torque_words(),
        torque_nm: constant.then_some(range[0]),
        torque_range_nm: range,
        coast: case.coast,
        loaded_flank: if case.coast { "coast" } else { "drive" }.to_string(),
        band_rpm: run.design.operating.speed_rpm.unwrap_or([f64::NAN; 2]),
        static_mesh_force_n: forces,
        optimal_phi2: r.optimal_phi2,
        worst_phi2: r.worst_phi2,
        reduction_vs_worst_pct: r.reduction_vs_worst_pct,
        reduction_vs_worst_db: r.reduction_vs_worst_db,
        reduction_vs_zero_pct: r.reduction_vs_zero_pct,
        uncertainty_pp: r.uncertainty_pp,
        uncertainty_db: r.uncertainty_db,
        matters: r.matters,
        objective_as_drawn: drawn,
        objective_at_mounting: at_mounting,
        mounting_vs_drawn_pct: vs,
        mounting_vs_drawn_db: db(vs),
        max_contact_loss: r.search.best_eval().max_contact_loss(),
        decision: r.decision.clone(),
        speed_weighted: case.speed_weights.is_some(),
        duty_cycle: case.duty_cycle.clone(),
        reference,
    }
}

/// The one entry of a design without load cases: the full-load drive case
/// of the report itself.
pub(super) fn single_case(design: &Design, train: &GearTrain, r: &CheckReport) -> LoadCaseResult {
    let run = CaseRun {
        case: LoadCase::full_load(),
        design: design.clone(),
        train: train.clone(),
        report: r.clone(),
    };
    case_result(&run, 1.0, r.mounting_objective, true)
}

/// Index of the reference case: the largest design torque (first among
/// equals), whose train gives the combined report's loads and rating.
fn reference(runs: &[CaseRun]) -> usize {
    let torque = |r: &CaseRun| match &r.design.form {
        crate::input::DesignForm::Physical(p) => p.torque_nm,
        crate::input::DesignForm::Dimensionless(_) => 0.0,
    };
    (0..runs.len()).fold(0, |a, k| {
        if torque(&runs[k]) > torque(&runs[a]) {
            k
        } else {
            a
        }
    })
}

/// Check `design` over its load cases (module docs). `train` is the
/// design's own (its full-load drive train): it gives the phasing rule and
/// the mounting datum, which do not depend on the load.
pub(super) fn check_cases(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
    s: &SearchSettings,
    progress: Progress,
) -> Result<CheckReport> {
    let y0 = &design.initial_state;
    let range = train.phasing().phasing_range;
    let total: f64 = design.load_cases.iter().map(|c| c.weight).sum();
    // 1. Every case on its own.
    let mut runs = Vec::with_capacity(design.load_cases.len());
    for case in &design.load_cases {
        let d = design.for_load_case(case)?;
        let t = train_from_design(&d)?;
        let report =
            check_design_with(&d, &t, settings, s, progress).map_err(|e| in_case(e, &case.name))?;
        runs.push(CaseRun {
            case: case.clone(),
            design: d,
            train: t,
            report,
        });
    }
    let shares: Vec<f64> = runs.iter().map(|r| r.case.weight / total).collect();
    let k_ref = reference(&runs);
    let objective = |r: &CaseRun| r.report.objective.definition.clone();
    let objectives: Vec<BandObjective> = runs.iter().map(objective).collect();

    // 2. The combined objective on the phasing grid (each case's converged
    // grid values) and Brent on it; the reference case's evaluations are
    // kept for its loads at the optimum.
    let grid = periodic_grid(range, s.grid_points);
    let mut values = vec![0.0; grid.len()];
    for (run, share) in runs.iter().zip(&shares) {
        for (k, &phi) in grid.iter().enumerate() {
            let e = run
                .report
                .search
                .evals
                .iter()
                .find(|e| e.phi2 == phi)
                .ok_or_else(|| Error::invalid("load_case", &run.case.name, "a grid evaluation"))?;
            values[k] += share * e.value;
        }
    }
    let combined = |phis: &[f64]| -> Result<(Vec<f64>, Vec<BandEval>)> {
        let mut v = vec![0.0; phis.len()];
        let mut kept = Vec::new();
        for (k, (run, share)) in runs.iter().zip(&shares).enumerate() {
            let evals = objectives[k].eval_many(&run.train, phis, y0, progress)?;
            for (acc, e) in v.iter_mut().zip(&evals) {
                *acc += share * e.value;
            }
            if k == k_ref {
                kept = evals;
            }
        }
        Ok((v, kept))
    };
    let record = std::sync::Mutex::new(Vec::<BandEval>::new());
    let batch = |phis: &[f64]| -> Result<Vec<f64>> {
        let reduced: Vec<f64> = phis.iter().map(|p| p.rem_euclid(range)).collect();
        let (v, mut kept) = combined(&reduced)?;
        for (e, &j) in kept.iter_mut().zip(&v) {
            e.value = j;
        }
        record.lock().expect("record lock").extend(kept);
        Ok(v)
    };
    let o = optimise_periodic_batched(&batch, range, s, &values)?;

    // 3. The cases' resolution checks at the combined optimum, combined.
    let res = resolution_deg(design);
    let mounting = mounting_of(design, train, o.best_x, res)?;
    let rounded_phi = mounting.phi2;
    let mut checks: Vec<ResolutionChecks> = Vec::with_capacity(runs.len());
    for (k, run) in runs.iter().enumerate() {
        checks.push(resolution_checks(
            &run.design,
            &run.train,
            &objectives[k],
            &o,
            rounded_phi,
            progress,
        )?);
    }
    let sum = |f: &dyn Fn(&ResolutionChecks) -> Vec<f64>| -> Vec<f64> {
        let mut acc: Vec<f64> = Vec::new();
        for (c, share) in checks.iter().zip(&shares) {
            let v = f(c);
            if acc.is_empty() {
                acc = vec![0.0; v.len()];
            }
            // The same phasings in every case (the same teeth and tolerance).
            assert_eq!(acc.len(), v.len(), "resolution checks of unequal length");
            for (a, x) in acc.iter_mut().zip(v) {
                *a += share * x;
            }
        }
        acc
    };
    let doubled = checks
        .iter()
        .all(|c| c.doubled_stiffness.is_some())
        .then(|| sum(&|c| c.doubled_stiffness.map_or(vec![0.0; 2], |v| v.to_vec())));
    let both = |v: Vec<f64>| [v[0], v[1]];
    let mut fine_best = checks[k_ref].fine_best.clone();
    let dense = both(sum(&|c| c.dense_grid.to_vec()));
    fine_best.value = dense[0];
    let joint = ResolutionChecks {
        tolerance_band: sum(&|c| c.tolerance_band.clone()),
        doubled_stiffness: doubled.map(both),
        dense_grid: dense,
        fine_best,
        reachable: checks[0].reachable.clone(),
        reachable_values: sum(&|c| c.reachable_values.clone()),
    };

    // 4. The combined verdict, as for one case.
    let adv = &design.advisor;
    let rule = train.phasing();
    let rule_matters = rule.matters(adv.threshold);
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
    } = joint.judge(design, &o, rounded_phi, range);
    let base = &runs[k_ref].report;
    let order = base
        .objective
        .describe
        .clone()
        .map(|d| format!("{d}, weighted over {} load cases", runs.len()));
    let all_converged = runs.iter().all(|r| r.report.objective.converged);
    let decision = decision_text(&DecisionInputs {
        order: order.clone(),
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
        converged: all_converged,
    });

    // 5. Every case at the recommended mounting and at the others' optima.
    let at_mounting: Vec<f64> = checks
        .iter()
        .zip(&runs)
        .map(|(c, r)| {
            if matters {
                c.tolerance_band[TOLERANCE_SAMPLES / 2]
            } else {
                r.report.search.optimum.at_zero
            }
        })
        .collect();
    let entries: Vec<LoadCaseResult> = runs
        .iter()
        .zip(&shares)
        .zip(&at_mounting)
        .enumerate()
        .map(|(k, ((r, &sh), &j))| case_result(r, sh, j, k == k_ref))
        .collect();
    // A case's own optimum is a mounting someone would choose when its
    // phasing matters; it is called worse than as drawn for another case
    // when it loses more there than that case's uncertainty and the
    // verdict's threshold (a smaller loss is no finding).
    let mut warnings = Vec::new();
    for (b, rb) in runs.iter().enumerate() {
        let chosen: Vec<usize> = (0..runs.len())
            .filter(|&a| a != b && runs[a].report.matters)
            .collect();
        if chosen.is_empty() {
            continue;
        }
        let phis: Vec<f64> = chosen
            .iter()
            .map(|&a| runs[a].report.optimal_phi2)
            .collect();
        let evals = objectives[b].eval_many(&rb.train, &phis, y0, progress)?;
        let drawn = rb.report.search.optimum.at_zero;
        let bar = rb.report.uncertainty_pp.max(adv.spread_threshold_pct);
        for (&a, e) in chosen.iter().zip(evals) {
            let loss = -pct(drawn, e.value);
            if loss > bar {
                warnings.push(format!(
                    "the best mounting for {:?} alone (phi_2 = {:.3}) is {} worse than as drawn for {:?}",
                    runs[a].case.name,
                    runs[a].report.optimal_phi2,
                    amount(loss, rb.report.uncertainty_pp, order.is_some()),
                    rb.case.name
                ));
            }
        }
    }
    let per_case: Vec<String> = entries
        .iter()
        .map(|e| {
            let own = if order.is_some() {
                format!(
                    "{:.2} dB +/- {:.2} dB",
                    db_of_reduction(e.reduction_vs_worst_pct),
                    db_uncertainty(e.reduction_vs_worst_pct, e.uncertainty_pp)
                )
            } else {
                format!("{:.2} % +/- {:.2} %", e.reduction_vs_worst_pct, e.uncertainty_pp)
            };
            let at = if matters {
                let within = e.mounting_vs_drawn_pct.abs() <= e.uncertainty_pp;
                format!(
                    "; this mounting against as drawn {}{}",
                    signed_amount(e.mounting_vs_drawn_pct, e.uncertainty_pp, order.is_some()),
                    if within { ", within the uncertainty" } else { "" }
                )
            } else {
                String::new()
            };
            format!(
                "{} ({:.0} % of J, {}, {:.0}-{:.0} rpm): its own best mounting {own} below its worst \
                 (phasing {}){at}",
                e.name,
                100.0 * e.share,
                e.torque,
                e.band_rpm[0],
                e.band_rpm[1],
                if e.matters { "matters" } else { "does not matter" },
            )
        })
        .collect();
    let mut cases_text = format!(
        " Judged over {} load cases, J weighted by their shares: {}.",
        runs.len(),
        per_case.join("; ")
    );
    if !warnings.is_empty() {
        cases_text.push_str(&format!(" Caution: {}.", warnings.join("; ")));
    }

    // 6. The report: the combined figures, the reference case's train for
    // what one train describes (loads, rating, branches at the optimum).
    let mut evals = record.into_inner().expect("record lock");
    for (k, &phi) in grid.iter().enumerate() {
        if let Some(e) = base.search.evals.iter().find(|e| e.phi2 == phi) {
            let mut e = e.clone();
            e.value = values[k];
            evals.push(e);
        }
    }
    evals.sort_by(|a, b| a.phi2.total_cmp(&b.phi2).then(a.value.total_cmp(&b.value)));
    let search = PhaseSearch {
        phasing_range: range,
        reduction_vs_worst_pct: reduction,
        reduction_vs_zero_pct: pct(o.at_zero, o.best),
        evaluations: o.evaluations.len(),
        optimum: o.clone(),
        evals,
        max_speed_spread_pct: runs
            .iter()
            .map(|r| r.report.search.max_speed_spread_pct)
            .fold(0.0, f64::max),
    };
    let run_ref = &runs[k_ref];
    let to_x = |w: f64| {
        run_ref
            .train
            .physical
            .as_ref()
            .map_or(w, |p| p.rpm_from_omega1(w))
    };
    let best_eval = search.best_eval().clone();
    let loads = with_curve_point(
        loads_of(&best_eval, &joint.fine_best, &to_x),
        &run_ref.design,
        &run_ref.train,
        [&best_eval, &joint.fine_best],
    );
    let rating = crate::design::rate::rate_design(&run_ref.design, &loads)?;
    let verdict = rating_verdict(&run_ref.design, rating.as_ref(), &loads)?;
    let is_order = order.is_some();
    let db = |x: f64| is_order.then(|| db_of_reduction(x));
    let mut summary = base.objective.clone();
    summary.describe = order;
    summary.converged = all_converged;
    summary.grid_change_pct = grid_dj;
    summary.grid_change_reduction_pp = grid_dr;
    summary.stiffness_change_pct = stiff_dj;
    summary.stiffness_change_reduction_pp = stiff_dr;
    summary.uncertainty_pct = uncertainty_pct;
    summary.uncertainty_reduction_pp = uncertainty_pp;
    let achievable = design
        .spline_positions
        .map(|_| achievable_of(train, &joint.reachable, &joint.reachable_values, o.at_zero));
    Ok(CheckReport {
        design: design.name.clone(),
        rule_matters,
        spread_pct: search.max_speed_spread_pct,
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
        objective: summary,
        achievable,
        sensitivity,
        hysteresis: hysteresis_of(&best_eval, &to_x),
        at_optimum: branches_of(&run_ref.train, &best_eval),
        decision: with_verdict(format!("{decision}{cases_text}"), verdict.as_ref()),
        rating,
        rating_verdict: verdict,
        loads,
        search,
        load_cases: entries,
        ..base.clone()
    })
}

/// A loss `x` % (uncertainty `u` pp) in words, in dB first for an order
/// objective.
fn amount(x: f64, u: f64, db: bool) -> String {
    if db {
        format!(
            "{:.2} dB +/- {:.2} dB ({x:.1} % +/- {u:.1} %)",
            -db_of_reduction(-x),
            db_uncertainty(-x, u)
        )
    } else {
        format!("{x:.1} % +/- {u:.1} %")
    }
}

/// A signed change against as drawn: a reduction `x` % as "-x %" (less)
/// and an increase as "+x %"; in dB for an order objective (negative:
/// quieter).
fn signed_amount(x: f64, u: f64, db: bool) -> String {
    if db {
        format!(
            "{:+.2} dB +/- {:.2} dB",
            -db_of_reduction(x) + 0.0,
            db_uncertainty(x, u)
        )
    } else {
        format!("{:+.1} % +/- {u:.1} %", -x + 0.0)
    }
}

/// An error of one case's check, named with the case.
fn in_case(e: Error, name: &str) -> Error {
    match e {
        Error::Invalid {
            field,
            value,
            expected,
        } => Error::Invalid {
            field: format!("{field} (load case {name:?})"),
            value,
            expected,
        },
        other => other,
    }
}

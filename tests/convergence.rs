//! Advice that survives refinement (docs/advice.md): the converged band
//! objective of the spur reducer against a denser grid with doubled stiffness
//! resolution and a fine phasing grid; stiffness resolution at every speed
//! of the shipped designs' bands; the verdict against the mounting
//! tolerance; run-up and run-down branches.

use gearopt::analysis::simulate;
use gearopt::analysis::sweep::Direction;
use gearopt::design::check::check_design;
use gearopt::design::objective::eval_all;
use gearopt::input::{Design, load_design};
use gearopt::model::GearTrain;
use gearopt::model::build::{settings_from, train_from_design, with_harmonics};
use gearopt::settings::SimSettings;
use std::path::Path;

fn design(name: &str) -> Design {
    load_design(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("designs")
            .join(name),
    )
    .unwrap()
}

#[test]
fn spur_reducer_advice_survives_refinement() {
    let d = design("spur-reducer.toml");
    let train = train_from_design(&d).unwrap();
    let settings = settings_from(&d.numerics);
    let r = check_design(&d, &train, &settings, &|_| {}).unwrap();
    let o = &r.search.optimum;
    let u = r.objective.uncertainty_pct;
    assert!(r.objective.converged, "{}", r.objective.stop_reason);
    assert!(u > 0.0 && u < 1.0, "uncertainty {u} %");

    // A grid twice as dense with twice the harmonics, at the reported optimum.
    let h = train.shapes[0].harmonics();
    let fine_train = train_from_design(&with_harmonics(&d, 2 * h)).unwrap();
    assert_eq!(fine_train.shapes[0].harmonics(), 2 * h);
    let fine = r.objective.definition.refined();
    let again = fine.value(&fine_train, o.best_x, &d.initial_state).unwrap();
    let change = (again - o.best).abs() / o.best * 100.0;
    assert!(
        change <= u,
        "refined J at the optimum moved {change:.4} %, reported uncertainty {u:.4} %"
    );

    // No phasing of a fine grid beats the optimum by more than the uncertainty.
    let range = r.phasing_range;
    let phis: Vec<f64> = (0..36).map(|k| k as f64 * range / 36.0).collect();
    let evals = eval_all(
        &r.objective.definition,
        &train,
        &phis,
        &d.initial_state,
        &|_| {},
    )
    .unwrap();
    let best_fine = evals.iter().map(|e| e.value).fold(f64::INFINITY, f64::min);
    assert!(
        best_fine >= o.best * (1.0 - u / 100.0),
        "a fine-grid phasing gives {best_fine}, the optimum {} (uncertainty {u} %)",
        o.best
    );

    // The converged gain clears the bar, so the verdict is yes.
    let bar = r
        .spread_threshold_pct
        .max(r.uncertainty_pp)
        .max(r.tolerance_loss_pct);
    assert!(r.reduction_vs_worst_pct > bar, "{r:?}");
    // The rating verdict may lead (the teeth of this design separate).
    assert!(r.matters && r.decision.contains("Mount gear 3"));
    // The layout angle of the design gives the absolute drawing dimension.
    assert_eq!(r.mounting.reference, "absolute");
    assert!(r.mounting.angle_deg >= 0.0 && r.mounting.angle_deg < r.mounting.period_deg);

    // Hysteresis: J uses both branches, which differ where the continuation
    // sweeps find coexisting solutions.
    let e = r.search.best_eval();
    assert_eq!(e.branches.len(), 2);
    assert_eq!(e.branches[0].0, Direction::Up);
    assert_eq!(e.branches[1].0, Direction::Down);
    let n = e.branches[0].1.len();
    let mean = e
        .branches
        .iter()
        .flat_map(|(_, b)| b.iter().map(|p| p.value))
        .sum::<f64>()
        / (2 * n) as f64;
    assert!((mean - e.value).abs() <= 1e-12 * e.value);
    let diff = e.hysteresis();
    let max = diff.iter().copied().fold(0.0, f64::max);
    assert!(max > 0.2, "largest branch difference {max}");
    assert!(!r.hysteresis.intervals.is_empty());
    // Away from the coexistence intervals the branches agree closely.
    let agree = diff.iter().filter(|v| **v < 1e-3).count();
    assert!(agree > n / 2, "{agree} of {n} speeds agree");
    let up_only: f64 = e.branches[0].1.iter().map(|p| p.value).sum::<f64>() / n as f64;
    assert!((up_only - e.value).abs() > 1e-4 * e.value);
}

/// RMS, dynamic mesh force and dynamic factor at `rpm` with `train`.
fn figures(train: &GearTrain, rpm: f64, settings: &SimSettings) -> Vec<f64> {
    let p = train.physical.as_ref().unwrap();
    let r = simulate(
        train,
        p.omega1_from_rpm(rpm),
        0.0,
        settings,
        &[0.0; 6],
        None,
    )
    .unwrap();
    let fs = p.static_mesh_forces_n();
    vec![
        r.rms.q1,
        r.rms.q2,
        r.rms.dq1,
        r.rms.dq2,
        r.mesh_force_std_dev[0],
        r.mesh_force_std_dev[1],
        p.mesh_force_n(0, r.mesh_force_max[0]) / fs[0],
        p.mesh_force_n(1, r.mesh_force_max[1]) / fs[1],
    ]
}

#[test]
fn doubling_the_stiffness_resolution_changes_little_at_every_band_speed() {
    for name in ["spur-reducer.toml", "paper-table2.toml"] {
        let d = design(name);
        let train = train_from_design(&d).unwrap();
        let h = train.shapes[0].harmonics();
        let doubled = train_from_design(&with_harmonics(&d, 2 * h)).unwrap();
        let settings = settings_from(&d.numerics);
        let [lo, hi] = d.operating.speed_rpm.unwrap();
        let mut worst = [0.0f64; 8];
        for k in 0..8 {
            let rpm = lo + (hi - lo) * k as f64 / 7.0;
            let a = figures(&train, rpm, &settings);
            let b = figures(&doubled, rpm, &settings);
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                let rel = (x - y).abs() / x.abs().max(y.abs());
                worst[i] = worst[i].max(rel);
                assert!(
                    rel < 0.01,
                    "{name} at {rpm} rpm, figure {i}: {x} with {h} harmonics, {y} with {}",
                    2 * h
                );
            }
        }
        // Recorded in BENCHMARKS.md (run with --nocapture).
        eprintln!(
            "{name}: S = {h} -> {}: largest relative change over 8 speeds of RMS q1, q2, q1', q2', \
             dynamic mesh force 1, 2, dynamic factor 1, 2: {:?}",
            2 * h,
            worst.map(|w| format!("{w:.1e}"))
        );
    }
}

#[test]
fn low_speed_harmonics_reach_the_natural_frequencies() {
    // The first release's 15 harmonics cut off the excitation of the
    // natural frequencies at 1000 rpm on the Table 2 train (dynamic mesh
    // force 187 N against about 440 N converged).
    let d = design("paper-table2.toml");
    let train = train_from_design(&d).unwrap();
    let settings = settings_from(&d.numerics);
    let p = train.physical.as_ref().unwrap();
    let w_max = train.coefficients().modal().max_natural_frequency;
    let lo = p.omega1_from_rpm(1000.0);
    assert!(train.shapes[0].harmonics() as f64 * lo >= 8.0 * w_max);
    let auto = figures(&train, 1000.0, &settings);
    let coarse = figures(
        &train_from_design(&with_harmonics(&d, 15)).unwrap(),
        1000.0,
        &settings,
    );
    let force_auto = p.mesh_force_n(0, auto[4]);
    let force_15 = p.mesh_force_n(0, coarse[4]);
    assert!(force_auto > 400.0 && force_auto < 480.0, "{force_auto} N");
    assert!(
        force_15 < 0.6 * force_auto,
        "{force_15} N vs {force_auto} N"
    );
}

#[test]
fn verdict_is_false_when_the_tolerance_costs_more_than_the_gain() {
    // The spur reducer with a mounting tolerance of 6 deg against a
    // mounting-angle period of 9 deg: within it the mounting can land on the
    // worst phasing, so the tolerance costs the whole gain.
    let mut d = design("spur-reducer.toml");
    d.advisor.mounting_tolerance_deg = 6.0;
    d.advisor.speeds = Some(33);
    let train = train_from_design(&d).unwrap();
    let r = check_design(&d, &train, &settings_from(&d.numerics), &|_| {}).unwrap();
    assert!(
        r.tolerance_loss_pct > r.reduction_vs_worst_pct,
        "loss {} vs gain {}",
        r.tolerance_loss_pct,
        r.reduction_vs_worst_pct
    );
    assert!(r.rule_matters, "the gcd rule alone says it matters");
    assert!(!r.matters);
    assert!(r.mounting_angle_deg.is_none());
    assert!(
        r.decision.contains("Phasing does not matter")
            && r.decision.contains("mounting tolerance can cost"),
        "{}",
        r.decision
    );
    assert!(!r.objective.converged && r.objective.stop_reason.contains("fixed"));
}

//! The objective the user chooses (issue 29, docs/advice.md section 1b):
//! the RMS objective and the order-peak objective each find the optimum of
//! their own objective, checked on a fine phasing grid; the order keys are
//! validated; the RMS objective's advice is unchanged by their existence.

use gearopt::design::check::{CheckReport, check_design, search_settings, start_objective};
use gearopt::input::{Design, DesignOverride, parse_design_with};
use gearopt::model::build::{settings_from, train_from_design};
use std::path::Path;

fn spur(sets: &[&str]) -> gearopt::Result<Design> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let sets: Vec<DesignOverride> = sets
        .iter()
        .map(|s| DesignOverride::parse(s).unwrap())
        .collect();
    parse_design_with(&text, &path, &sets)
}

/// The check of `design`, its own objective (the converged grid) at `n`
/// phasings evenly over one phasing range, and its search's phasing
/// tolerance (a fraction of the range).
fn checked_and_fine(design: &Design, n: usize) -> (CheckReport, Vec<(f64, f64)>, f64) {
    let train = train_from_design(design).unwrap();
    let settings = settings_from(&design.numerics);
    let r = check_design(design, &train, &settings, &|_| {}).unwrap();
    let range = train.phasing().phasing_range;
    let phis: Vec<f64> = (0..n).map(|k| k as f64 * range / n as f64).collect();
    let objective = &r.objective.definition;
    let evals = objective
        .eval_many(&train, &phis, &design.initial_state, &|_| {})
        .unwrap();
    let fine = phis
        .iter()
        .zip(&evals)
        .map(|(&p, e)| (p, e.value))
        .collect();
    (r, fine, search_settings(design, &train).xtol)
}

/// J at the reported optimum is no worse than the best of the fine grid,
/// within the reported uncertainty plus what the search's phasing
/// tolerance can cost on the grid's steepest slope.
fn assert_optimum_of_its_own(r: &CheckReport, fine: &[(f64, f64)], xtol: f64, what: &str) {
    let best_fine = fine.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let j_best = r.search.optimum.best;
    let step = fine[1].0 - fine[0].0;
    let slope = fine
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).abs() / step)
        .fold(0.0, f64::max);
    // Brent's tolerance, a fraction of the phasing range.
    let slack = slope * xtol * r.phasing_range;
    let allowed = best_fine * (1.0 + r.objective.uncertainty_pct / 100.0) + slack;
    assert!(
        j_best <= allowed,
        "{what}: J at phi2 = {} is {j_best}, the fine grid reaches {best_fine} (allowed {allowed}; {fine:?})",
        r.optimal_phi2
    );
    // And the worst: the fine grid does not exceed it by more than the same.
    let worst_fine = fine.iter().map(|p| p.1).fold(0.0, f64::max);
    let j_worst = r.search.optimum.worst;
    assert!(
        worst_fine <= j_worst * (1.0 + r.objective.uncertainty_pct / 100.0) + slack,
        "{what}: worst {j_worst} vs the fine grid's {worst_fine}"
    );
}

#[test]
fn rms_and_order_peak_each_find_their_own_optimum() {
    let rms = spur(&[]).unwrap();
    let peak = spur(&["advisor.objective=\"order-peak\"", "advisor.orders=[1]"]).unwrap();
    let (r_rms, fine_rms, xtol_rms) = checked_and_fine(&rms, 32);
    let (r_peak, fine_peak, xtol_peak) = checked_and_fine(&peak, 32);
    assert_eq!(r_rms.objective.kind, "rms");
    assert_eq!(r_peak.objective.kind, "order-peak");
    assert!(r_rms.reduction_vs_worst_db.is_none());
    let db = r_peak.reduction_vs_worst_db.unwrap();
    assert!(
        (db + 20.0 * (1.0 - r_peak.reduction_vs_worst_pct / 100.0).log10()).abs() < 1e-9,
        "{db} dB vs {} %",
        r_peak.reduction_vs_worst_pct
    );
    assert!(
        r_peak.decision.contains("dynamic mesh force, peak over"),
        "{}",
        r_peak.decision
    );
    assert_optimum_of_its_own(&r_rms, &fine_rms, xtol_rms, "rms");
    assert_optimum_of_its_own(&r_peak, &fine_peak, xtol_peak, "order-peak");
    // The two objectives are different functions of phi_2 (their optima may
    // or may not coincide; the closing note reports what they are).
    let rel: Vec<f64> = fine_rms
        .iter()
        .zip(&fine_peak)
        .map(|(a, b)| b.1 / a.1)
        .collect();
    let spread = rel.iter().fold(0.0f64, |m, v| m.max(*v))
        / rel.iter().fold(f64::INFINITY, |m, v| m.min(*v));
    assert!(spread > 1.001, "{rel:?}");
    eprintln!(
        "rms optimum phi2 {} ({} % vs worst), order-peak optimum {} ({} dB)",
        r_rms.optimal_phi2, r_rms.reduction_vs_worst_pct, r_peak.optimal_phi2, db
    );
}

#[test]
fn order_keys_are_checked_with_their_field_and_range() {
    let err = |sets: &[&str]| -> String {
        match spur(sets) {
            Err(e) => e.to_string(),
            Ok(d) => {
                let t = train_from_design(&d).unwrap();
                start_objective(&d, &t, &settings_from(&d.numerics))
                    .err()
                    .map(|e| e.to_string())
                    .unwrap_or_default()
            }
        }
    };
    for (sets, field, words) in [
        (
            &["advisor.objective=\"loudness\""][..],
            "advisor.objective",
            "order-peak",
        ),
        (
            &["advisor.quantity=\"dte\""][..],
            "advisor.quantity",
            "only with objective",
        ),
        (
            &["advisor.orders=[1]"][..],
            "advisor.orders",
            "only with objective",
        ),
        (
            &[
                "advisor.objective=\"order-peak\"",
                "advisor.quantity=\"torque\"",
            ][..],
            "advisor.quantity",
            "\"dte\"",
        ),
        (
            &["advisor.objective=\"order-peak\"", "advisor.orders=[0]"][..],
            "advisor.orders",
            "12",
        ),
        (
            &["advisor.objective=\"order-peak\"", "advisor.orders=[13]"][..],
            "advisor.orders",
            "12",
        ),
        (
            &["advisor.objective=\"order-peak\"", "advisor.orders=[1, 1]"][..],
            "advisor.orders",
            "twice",
        ),
        (
            &["advisor.objective=\"order-peak\"", "advisor.orders=[]"][..],
            "advisor.orders",
            "non-empty",
        ),
        (
            &["advisor.objective=\"order-energy\"", "advisor.stages=[3]"][..],
            "advisor.stages",
            "2",
        ),
        (
            &[
                "advisor.objective=\"order-energy\"",
                "advisor.speed_range_rpm=[9000, 8000]",
            ][..],
            "advisor.speed_range_rpm",
            "lo < hi",
        ),
        (
            &[
                "advisor.objective=\"order-energy\"",
                "advisor.speed_range_rpm=[30000, 40000]",
            ][..],
            "advisor.speed_range_rpm",
            "overlapping the operating band",
        ),
    ] {
        let e = err(sets);
        assert!(e.contains(field) && e.contains(words), "{sets:?}: {e}");
    }
    // A speed range on a dimensionless design has no rpm.
    let text = gearopt::input::BUILTIN_PAPER_DESIGN;
    let d = parse_design_with(
        text,
        Path::new("<built-in>"),
        &[
            DesignOverride::parse("advisor.objective=\"order-peak\"").unwrap(),
            DesignOverride::parse("advisor.speed_range_rpm=[1000, 2000]").unwrap(),
        ],
    )
    .unwrap();
    let t = train_from_design(&d).unwrap();
    let e = start_objective(&d, &t, &settings_from(&d.numerics))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("advisor.speed_range_rpm") && e.contains("dimensionless"),
        "{e}"
    );
}

#[test]
fn the_review_of_an_order_objective_names_it_and_draws_the_orders() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.md");
    let status = assert_cmd::Command::cargo_bin("gearopt")
        .unwrap()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "report",
            "designs/spur-reducer.toml",
            "--set",
            "advisor.objective=\"order-energy\"",
            "--set",
            "advisor.speed_range_rpm=[6000, 12000]",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let md = std::fs::read_to_string(&out).unwrap();
    for words in [
        "orders 1 and 2 of stages 1 and 2, dynamic mesh force, energy mean over 6000-12000 rpm",
        "dB below the worst mounting",
        "(order-energy; levels in N, reductions in dB)",
        "![mesh orders against speed](r_orders_vs_speed.svg)",
    ] {
        assert!(md.contains(words), "{words}");
    }
    let svg = std::fs::read_to_string(dir.path().join("r_orders_vs_speed.svg")).unwrap();
    assert!(svg.contains("stage 1 mesh orders against speed") && svg.contains("dB re 1 N"));
    assert!(svg.contains("resonance conditions"));
    let phi = std::fs::read_to_string(dir.path().join("r_objective_vs_phi2.svg")).unwrap();
    assert!(phi.contains("J (order-energy, N)"));
}

#[test]
fn an_order_measure_without_its_orders_measured_is_refused() {
    // A hand-built objective whose windows do not measure the orders its
    // measure reads: an error naming `orders`, not a J of zeros.
    let d = spur(&["advisor.objective=\"order-peak\"", "advisor.orders=[2]"]).unwrap();
    let t = train_from_design(&d).unwrap();
    let mut o = start_objective(&d, &t, &settings_from(&d.numerics)).unwrap();
    assert_eq!(o.settings.orders, 2);
    o.settings.orders = 1;
    let e = o
        .eval(&t, 0.1, &d.initial_state, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("orders") && e.contains("at least 2"), "{e}");
}

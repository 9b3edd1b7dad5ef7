//! An unbounded response is a finding when a finer step repeats it, and a
//! failure of the run when it does not: the library's confirmation, and
//! `check` / `report` of the shipped chaos-study design through the binary.

mod common;

use assert_cmd::Command;
use common::{fixed, gearopt_json, paper_train};
use gearopt::Error;
use gearopt::analysis::simulate;
use gearopt::analysis::unbounded::confirm;

#[test]
fn negative_damping_is_confirmed_with_half_the_step() {
    // Negative damping: the response grows at any step.
    let t = paper_train(40, 20, -0.03);
    let s = fixed(400, 10, 50);
    let y0 = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
    let e = simulate(&t, 1.2, 0.2, &s, &y0, None).unwrap_err();
    let u = confirm(&t, &s, &e)
        .unwrap()
        .expect("a finer step diverges too");
    assert_eq!((u.omega1, u.phi2), (1.2, 0.2));
    assert_eq!(u.steps_per_period, [50, 100]);
    assert_eq!(u.start_state, y0);
    assert_eq!(u.input_rpm, None);
    let tp = std::f64::consts::TAU / 1.2;
    let Error::Diverged { tau, .. } = e else {
        panic!("not a divergence: {e}")
    };
    assert_eq!(u.diverged_at_tau[0], tau);
    // The same growth crosses the bound at about the same time: within 5 %
    // (RK4's error in the growth rate at 50 steps per period moves it by
    // 2 of 74 periods; the bound is checked once per period).
    assert!(
        (u.diverged_at_tau[1] - tau).abs() <= 0.05 * tau,
        "{:?}",
        u.diverged_at_tau
    );
    // At the end of a whole mesh period.
    let periods = u.diverged_at_tp[0];
    assert!((periods - tau / tp).abs() < 1e-9 && (periods - periods.round()).abs() < 1e-6);
    assert!(u.decision().starts_with("No phasing advice"));
    assert!(
        u.evidence().contains("50 steps per T_p"),
        "{}",
        u.evidence()
    );
}

#[test]
fn a_divergence_of_the_step_is_not_a_finding() {
    // 6 steps per mesh period at Omega1 = 0.3 is beyond RK4's stability
    // limit; 12 is within it: the integrator's failure, not the model's.
    let t = paper_train(40, 20, 0.08);
    let s = fixed(20, 10, 6);
    let e = simulate(&t, 0.3, 0.1, &s, &[0.0; 6], None).unwrap_err();
    assert!(matches!(e, Error::Diverged { at: Some(_), .. }), "{e}");
    assert!(simulate(&t, 0.3, 0.1, &fixed(20, 10, 12), &[0.0; 6], None).is_ok());
    assert_eq!(confirm(&t, &s, &e).unwrap(), None);
    // Any other error is not one either.
    let other = Error::invalid("phi2", 1.5, "a number in [0, 1)");
    assert_eq!(confirm(&t, &s, &other).unwrap(), None);
}

#[test]
fn check_and_report_of_the_chaos_study_state_the_finding() {
    // The shipped chaos-study design (e = 0.3, zeta = 0.02) has no bounded
    // response on its band's sweep at Omega1 = 0.98125.
    let v = gearopt_json(&["check", "designs/paper-chaos.toml"]);
    let u = &v["unbounded"];
    assert_eq!(u["omega1"], 0.98125);
    assert_eq!(u["steps_per_period"], serde_json::json!([200, 400]));
    assert!(
        v["decision"]
            .as_str()
            .unwrap()
            .starts_with("No phasing advice")
    );
    let table = Command::cargo_bin("gearopt")
        .unwrap()
        .args(["check", "designs/paper-chaos.toml", "--quiet"])
        .output()
        .unwrap();
    assert!(table.status.success());
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(
        text.lines()
            .nth(1)
            .unwrap()
            .starts_with("  Decision: No phasing advice"),
        "{text}"
    );

    let dir = tempfile::tempdir().unwrap();
    let md = dir.path().join("review.md");
    let r = gearopt_json(&[
        "report",
        "designs/paper-chaos.toml",
        "--out",
        md.to_str().unwrap(),
    ]);
    assert_eq!(r["unbounded"], v["unbounded"]);
    assert_eq!(r["files"], serde_json::json!(["review.md"]));
    let text = std::fs::read_to_string(&md).unwrap();
    let sections: Vec<&str> = text.lines().filter(|l| l.starts_with("## ")).collect();
    assert_eq!(
        sections,
        [
            "## Decision",
            "## Unbounded response",
            "## Inputs and assumptions"
        ]
    );
    assert!(!text.contains("NaN"));
}

//! A divergence is run again with a finer step: an unbounded response is
//! a finding when the repetition diverges too, and a failure of the step
//! when it does not; `check` / `report` of the shipped chaos-study design
//! through the binary.

mod common;

use assert_cmd::Command;
use common::{fixed, gearopt_json, paper_train};
use gearopt::Error;
use gearopt::analysis::simulate;
use gearopt::error::Repeat;
use gearopt::error::Unbounded;

#[test]
fn negative_damping_is_confirmed_with_a_finer_step() {
    // Negative damping: the response grows at any step.
    let t = paper_train(40, 20, -0.03);
    let s = fixed(400, 10, 50);
    let y0 = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
    let e = simulate(&t, 1.2, 0.2, &s, &y0, None).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("the response grows without bound for Omega1 = 1.2, phi2 = 0.2: "),
        "{e}"
    );
    let u = Unbounded::from_error(&e).expect("a finer step diverges too");
    assert_eq!((u.omega1, u.phi2), (1.2, 0.2));
    // Twice the steps, and at least 50 per period of the fastest mode.
    let fastest = t.coefficients().modal().max_natural_frequency;
    assert_eq!(u.steps_per_period[0], 50);
    assert!(u.steps_per_period[1] >= 100);
    assert!(u.steps_per_period[1] as f64 >= 50.0 * fastest / 1.2);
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
    // limit; the repetition's step is within it: the integrator's
    // failure, not the model's.
    let t = paper_train(40, 20, 0.08);
    let s = fixed(20, 10, 6);
    let e = simulate(&t, 0.3, 0.1, &s, &[0.0; 6], None).unwrap_err();
    let Error::Diverged { at: Some(o), .. } = &e else {
        panic!("not a located divergence: {e}")
    };
    let Repeat::Bounded { steps_per_period } = o.repeat else {
        panic!("{e}")
    };
    assert_eq!(steps_per_period[0], 6);
    // The repetition's step is the one the message advises.
    let n2 = steps_per_period[1];
    assert!(simulate(&t, 0.3, 0.1, &fixed(20, 10, n2), &[0.0; 6], None).is_ok());
    assert!(
        e.to_string().ends_with(&format!(
            "set steps_per_period to \"auto\" or to at least {n2}"
        )),
        "{e}"
    );
    assert_eq!(Unbounded::from_error(&e), None);
    // Any other error is not one either.
    let other = Error::invalid("phi2", 1.5, "a number in [0, 1)");
    assert_eq!(Unbounded::from_error(&other), None);
    // A start state outside the bound: nothing to repeat.
    let far = [1e9, 0.0, 0.0, 0.0, 0.0, 0.0];
    let e = simulate(&t, 0.3, 0.1, &fixed(20, 10, 200), &far, None).unwrap_err();
    assert!(
        matches!(&e, Error::Diverged { at: Some(o), .. } if o.repeat == Repeat::NotRun),
        "{e}"
    );
    assert_eq!(Unbounded::from_error(&e), None);
}

#[test]
fn check_and_report_of_the_chaos_study_state_the_finding() {
    // The shipped chaos-study design (e = 0.3, zeta = 0.02) has no bounded
    // response on its band's sweep at Omega1 = 0.98125.
    let design = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/paper-chaos.toml");
    let v = gearopt_json(&["check", design]);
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
        .args(["check", design, "--quiet"])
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
    let r = gearopt_json(&["report", design, "--out", md.to_str().unwrap()]);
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

#[test]
fn recommend_drops_the_sets_whose_band_is_unbounded() {
    use gearopt::design::enumerate::{EnumerateSettings, Rational};
    use gearopt::design::recommend::{Prepared, RecommendSettings, SetAnalysis};
    use gearopt::report::recommendation::{ReportMeta, recommendation_report};
    let base = gearopt::input::parse_design(
        gearopt::input::BUILTIN_SPUR_REDUCER,
        std::path::Path::new("designs/spur-reducer.toml"),
    )
    .unwrap();
    let s = RecommendSettings {
        enumerate: EnumerateSettings::new(Rational::new(257, 100)),
        pool: 2,
        references: 1,
    };
    let prepared = Prepared::new(&base, &s).unwrap();
    let teeth = prepared.chosen_teeth();
    assert_eq!(teeth.len(), 3);
    // A confirmed divergence (negative damping) stands for the analysis of
    // every set (a mixed run is in the closing note of the change: it costs
    // minutes).
    let t = paper_train(40, 20, -0.03);
    let e = simulate(&t, 1.2, 0.2, &fixed(400, 10, 50), &[1.0; 6], None).unwrap_err();
    let u = Unbounded::from_error(&e).unwrap();
    let first = teeth
        .iter()
        .map(|_| SetAnalysis::Unbounded(Box::new(u.clone())))
        .collect();
    let rec = prepared.finish(first, &|_| {}).unwrap();
    assert!(rec.candidates.is_empty());
    let dropped: Vec<[u32; 4]> = rec.unbounded.iter().map(|d| d.teeth).collect();
    assert_eq!(dropped, teeth);
    assert!(rec.unbounded.iter().all(|d| d.reason == u.reason()));
    assert!(
        u.reason()
            .starts_with("the model's response grows without bound at Omega1 = 1.2"),
        "{}",
        u.reason()
    );
    let files = recommendation_report(
        &base,
        &rec,
        ReportMeta {
            ratio: "2.57",
            filters: "defaults",
            top: 1,
            command: "test",
            stem: "rec",
        },
        &|_| {},
    )
    .unwrap();
    let md = &files.iter().find(|f| f.name == "rec.md").unwrap().text;
    assert!(
        md.contains("## Decision\n\nNo recommendation: the model's response grows without bound"),
        "{md}"
    );
    assert!(md.contains("**Dropped after analysis** (3 set(s))"), "{md}");
    assert!(md.contains(&format!("- {:?}: {}", teeth[1], u.reason())));
    assert!(!md.contains("NaN"));
}

/// The spur reducer with 0.1 % mesh damping and teeth 23/33/18/32: on its
/// run-up from 9000 rpm in steps of 250 rpm the response at phi2 = 0.1
/// grows without bound at 11000 rpm (found with `gearopt sweep`), that at
/// phi2 = 0 and 0.05 stays bounded.
const WEAK: [&str; 2] = ["mesh.damping_ratio=[0.001,0.001]", "teeth=[23,33,18,32]"];

fn weakly_damped() -> (gearopt::input::Design, gearopt::model::GearTrain) {
    use gearopt::input::{DesignOverride, load_design_with};
    let sets: Vec<DesignOverride> = WEAK
        .iter()
        .map(|s| DesignOverride::parse(s).unwrap())
        .collect();
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml");
    let d = load_design_with(&p, &sets).unwrap();
    let t = gearopt::model::build::train_from_design(&d).unwrap();
    (d, t)
}

/// `Omega1` of the input speeds `a, a + step, ..., b` (rpm).
fn rpm_speeds(t: &gearopt::model::GearTrain, a: f64, b: f64, step: f64) -> Vec<f64> {
    let p = t.physical.as_ref().unwrap();
    let n = ((b - a) / step).round() as usize;
    (0..=n)
        .map(|i| p.omega1_from_rpm(a + i as f64 * step))
        .collect()
}

#[test]
fn a_map_marks_an_unbounded_point_and_ends_only_its_line() {
    use gearopt::analysis::sweep::{
        Direction, MapPoint, Sweep, sweep, sweep_map, sweep_map_scalar,
    };
    let (d, t) = weakly_damped();
    let s = gearopt::model::build::settings_from(&d.numerics);
    let omegas = rpm_speeds(&t, 9000.0, 12000.0, 250.0);
    let phis = [0.0, 0.05, 0.1];
    let y0 = d.initial_state;
    let lines = sweep_map(&t, &omegas, &phis, Sweep::Both, &s, &y0, &|_| {}).unwrap();
    // The lanes equal one scalar simulation per point.
    let scalar = sweep_map_scalar(&t, &omegas, &phis, Sweep::Both, &s, &y0, &|_| {}).unwrap();
    assert_eq!(lines, scalar);
    assert_eq!(lines.len(), 3);
    // phi2 = 0 and 0.05 run up and down in full.
    for line in &lines[..2] {
        assert_eq!(line.len(), 2 * omegas.len());
        assert!(line.iter().all(|m| matches!(m, MapPoint::Bounded(_))));
    }
    // phi2 = 0.1: eight bounded speeds up to 10750 rpm, then the unbounded
    // point at 11000 rpm ends the line (no run-down).
    let last = &lines[2];
    assert_eq!(last.len(), 9, "{last:?}");
    assert!(last[..8].iter().all(|m| matches!(m, MapPoint::Bounded(_))));
    let MapPoint::Unbounded(u) = &last[8] else {
        panic!("{:?}", last[8])
    };
    assert_eq!(u.direction, Direction::Up);
    assert_eq!((u.finding.omega1, u.finding.phi2), (omegas[8], 0.1));
    assert!((u.finding.input_rpm.unwrap() - 11000.0).abs() < 1e-6);
    assert!(u.finding.steps_per_period[1] >= 2 * u.finding.steps_per_period[0]);
    // The marking does not disturb the other lines: they are the sweep of
    // their phasings alone, point for point.
    let alone = sweep(&t, &omegas, &phis[..2], Sweep::Both, &s, &y0, &|_| {}).unwrap();
    let marked: Vec<_> = lines[..2]
        .iter()
        .flatten()
        .map(|m| match m {
            MapPoint::Bounded(p) => p.clone(),
            MapPoint::Unbounded(_) => unreachable!(),
        })
        .collect();
    assert_eq!(marked, alone);
    // `sweep` itself fails with that divergence, named in rpm.
    let e = sweep(&t, &omegas, &phis, Sweep::Both, &s, &y0, &|_| {}).unwrap_err();
    assert!(
        e.to_string().starts_with(
            "the response grows without bound for 11000 rpm (Omega1 = 0.39632), phi2 = 0.1: "
        ),
        "{e}"
    );
    assert_eq!(Unbounded::from_error(&e).as_ref(), Some(&u.finding));
}

#[test]
fn independent_points_are_marked_one_by_one() {
    use gearopt::analysis::sweep::{MapPoint, Sweep, sweep_map, sweep_map_scalar};
    let (d, t) = weakly_damped();
    let s = gearopt::model::build::settings_from(&d.numerics);
    // Every point from the state the run-up of phi2 = 0.1 reached at
    // 10750 rpm: at 11000 rpm the response grows without bound for every
    // phasing, at the speeds beside it it settles.
    let up = rpm_speeds(&t, 9000.0, 12000.0, 250.0);
    let lines = sweep_map(&t, &up, &[0.1], Sweep::Up, &s, &d.initial_state, &|_| {}).unwrap();
    let Some(MapPoint::Unbounded(u)) = lines[0].last() else {
        panic!("{:?}", lines[0].last())
    };
    let y0 = u.finding.start_state;
    let omegas = rpm_speeds(&t, 10750.0, 11250.0, 250.0);
    let phis = [0.0, 0.05, 0.1];
    let map = sweep_map(&t, &omegas, &phis, Sweep::Independent, &s, &y0, &|_| {}).unwrap();
    let scalar =
        sweep_map_scalar(&t, &omegas, &phis, Sweep::Independent, &s, &y0, &|_| {}).unwrap();
    assert_eq!(map, scalar);
    // One line per point, phi2-major.
    assert_eq!(map.len(), 9);
    for (i, line) in map.iter().enumerate() {
        assert_eq!(line.len(), 1);
        let m = &line[0];
        assert_eq!((m.omega1(), m.phi2()), (omegas[i % 3], phis[i / 3]));
        assert_eq!(matches!(m, MapPoint::Unbounded(_)), i % 3 == 1, "{m:?}");
    }
}

#[test]
fn sweep_maps_the_unbounded_points_in_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map");
    let design = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/spur-reducer.toml");
    let mut args = vec!["sweep", design];
    for s in WEAK {
        args.extend(["--set", s]);
    }
    args.extend(["--speed-rpm", "9000:12000:250", "--phi2", "0:0.1:0.05"]);
    args.extend(["--direction", "both", "--out", out.to_str().unwrap()]);
    let v = gearopt_json(&args);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 2 * 13 + 2 * 13 + 8);
    let unbounded = v["unbounded"].as_array().unwrap();
    assert_eq!(unbounded.len(), 1, "{unbounded:?}");
    let u = &unbounded[0];
    assert_eq!(u["direction"], "up");
    assert_eq!(u["phi2"], 0.1);
    assert!((u["input_rpm"].as_f64().unwrap() - 11000.0).abs() < 1e-6);
    assert_eq!(u["steps_per_period"][0], 200);
    // The CSV: a row with the period label `unbounded` and no values, and
    // no run-down of phi2 = 0.1.
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), points.len() + 1);
    let marked: Vec<&&str> = rows.iter().filter(|r| r.contains("unbounded")).collect();
    assert_eq!(marked.len(), 1);
    assert!(
        marked[0].contains(",0.1,up,,,,,,,unbounded,,,,,,"),
        "{}",
        marked[0]
    );
    // Every value cell after the label empty, as many as the header has.
    let header = csv.lines().next().unwrap();
    assert_eq!(marked[0].split(',').count(), header.split(',').count());
    assert!(
        marked[0].split(',').skip(11).all(str::is_empty),
        "{}",
        marked[0]
    );
    assert!(!rows.iter().any(|r| r.contains(",0.1,down,")));
    // The maps say what their blank cells are.
    let svg = std::fs::read_to_string(out.join("map_dq1_up.svg")).unwrap();
    assert!(svg.contains("white: 1 unbounded"));
    // The table names the finding and the phasing without a run-down.
    let text = Command::cargo_bin("gearopt")
        .unwrap()
        .args(&args)
        .arg("--quiet")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(text).unwrap();
    assert!(
        text.contains("(61 points, 1 of them with an unbounded response;"),
        "{text}"
    );
    assert!(
        text.contains("0.1          up unbounded: left |state| < 1e8 in mesh period"),
        "{text}"
    );
    assert!(
        text.contains(
            "phi2 = 0.1      no comparison: the run-up is unbounded at 0.396321 (11000 rpm)"
        ),
        "{text}"
    );
}

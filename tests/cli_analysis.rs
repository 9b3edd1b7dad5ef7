//! The analysis commands through the real binary: JSON shape, files written,
//! determinism.

mod common;

use assert_cmd::Command;
use common::gearopt_json as json;

fn gearopt() -> Command {
    Command::cargo_bin("gearopt").unwrap()
}

#[test]
fn sweep_json_and_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let v = json(&[
        "sweep",
        "--omega1",
        "0.4:0.6:0.1",
        "--direction",
        "both",
        "--out",
        out,
    ]);
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 6);
    assert_eq!(pts[0]["direction"], "up");
    assert_eq!(pts[3]["direction"], "down");
    assert!(
        (pts[3]["omega1"].as_f64().unwrap() - 0.6).abs() < 1e-12,
        "down starts at the top"
    );
    for key in ["q1", "q2", "q3", "dq1", "dq2", "dq3"] {
        assert!(pts[0]["rms"][key].as_f64().unwrap().is_finite());
    }
    assert!(pts[0]["period"].is_string());
    for f in ["sweep.csv", "sweep_q1.svg", "sweep_q2.svg", "sweep_q3.svg"] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    // A phasing map writes heat maps.
    json(&[
        "sweep",
        "--omega1",
        "0.4:0.6:0.1",
        "--phi2",
        "0:0.2:0.1",
        "--out",
        out,
    ]);
    assert!(dir.path().join("map_dq1.svg").is_file());
}

#[test]
fn sweep_output_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let run = || {
        gearopt()
            .args([
                "sweep",
                "--omega1",
                "0.5:0.9:0.1",
                "--phi2",
                "0:0.25:0.25",
                "--direction",
                "up",
                "--json",
                "--quiet",
            ])
            .args(["--out", out])
            .output()
            .unwrap()
            .stdout
    };
    let a = run();
    let csv_a = std::fs::read(dir.path().join("sweep.csv")).unwrap();
    let b = run();
    let csv_b = std::fs::read(dir.path().join("sweep.csv")).unwrap();
    assert_eq!(a, b);
    assert_eq!(csv_a, csv_b);
}

#[test]
fn decline_bifurcation_lyapunov() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let v = json(&[
        "decline",
        "--omega1",
        "0.5",
        "--phi2-points",
        "4",
        "--out",
        out,
    ]);
    let p = &v["points"][0];
    assert!(p["dq1"]["decline_pct"].as_f64().unwrap() >= 0.0);
    assert!(p["dq1"]["best_phi2"].as_f64().unwrap() < 0.5);
    assert!(dir.path().join("decline.svg").is_file());

    let v = json(&[
        "bifurcation",
        "--param",
        "phi2",
        "--range",
        "0:0.2:0.1",
        "--omega1",
        "0.5",
        "--points",
        "10",
        "--out",
        out,
    ]);
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 3);
    assert_eq!(pts[0]["poincare_q1"].as_array().unwrap().len(), 10);
    assert!(dir.path().join("bifurcation.svg").is_file());

    let v = json(&[
        "lyapunov",
        "--omega1",
        "0.5",
        "--phi2",
        "0.1",
        "--periods",
        "400",
    ]);
    assert!(v["lle"].as_f64().unwrap() < 0.0, "periodic point: {v}");
    assert!(v["lle_second_half"].as_f64().unwrap().is_finite());

    let v = json(&["portrait", "--omega1", "0.5", "--phi2", "0.1", "--out", out]);
    assert_eq!(v["period"], "1T");
    assert!(dir.path().join("portrait_q1.svg").is_file());
}

#[test]
fn bad_ranges_are_usage_errors() {
    for args in [
        vec!["sweep", "--omega1", "1:0:0.1"],
        vec!["sweep", "--omega1", "0:1:0"],
        vec!["sweep", "--omega1", "0.5", "--phi2", "0:1.5:0.5"],
        vec![
            "bifurcation",
            "--param",
            "zeta",
            "--range",
            "-0.1:0.1:0.1",
            "--omega1",
            "0.5",
        ],
        vec!["decline", "--omega1", "abc"],
    ] {
        let out = gearopt()
            .args(&args)
            .arg("--quiet")
            .arg("--out")
            .arg(std::env::temp_dir().join("gearopt-bad"))
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn check_agrees_with_the_gcd_rule_on_40_20_and_40_21() {
    let root = env!("CARGO_MANIFEST_DIR");
    let v = json(&["check"]);
    assert_eq!(v["phasing_range"], 0.5);
    assert_eq!(v["rule_matters"], true);
    assert_eq!(v["matters"], true, "{}", v["spread_pct"]);
    let phi = v["optimal_phi2"].as_f64().unwrap();
    assert!((0.0..0.5).contains(&phi));
    // Relative mounting (no layout angle in a dimensionless design): gear 3
    // turns by -phi 360/z3 (mod 9 deg) in the forward sense, rounded to the
    // 0.5 deg tolerance.
    assert_eq!(v["mounting"]["reference"], "relative");
    let angle = v["mounting_angle_deg"].as_f64().unwrap();
    assert!((0.0..9.0).contains(&angle));
    let off = (angle + phi * 18.0).rem_euclid(9.0);
    assert!(off.min(9.0 - off) <= 0.25 + 1e-9, "{angle} vs phi {phi}");
    assert!(v["decision"].as_str().unwrap().starts_with("Mount gear 3"));
    let v = json(&["check", &format!("{root}/designs/paper-table3-40-21.toml")]);
    assert_eq!(v["phasing_range"], 0.025);
    assert_eq!(v["rule_matters"], false);
    assert_eq!(v["matters"], false);
    assert!(v["spread_pct"].as_f64().unwrap() < 1.0);
    assert!(v["mounting_angle_deg"].is_null());
    assert!(
        v["decision"]
            .as_str()
            .unwrap()
            .contains("any mounting will do")
    );
}

#[test]
fn check_is_deterministic() {
    let a = gearopt()
        .args(["check", "--json", "--quiet"])
        .output()
        .unwrap()
        .stdout;
    let b = gearopt()
        .args(["check", "--json", "--quiet"])
        .output()
        .unwrap()
        .stdout;
    assert_eq!(a, b);
}

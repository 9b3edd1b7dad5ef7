//! Regression tests for defects of issue 9 found by a new user: each failed
//! before its fix.

use assert_cmd::Command;
use std::path::Path;

fn gearopt() -> Command {
    Command::cargo_bin("gearopt").unwrap()
}

fn ev_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml"))
        .unwrap()
}

/// The spur reducer at one speed (1500 rpm) in a temporary folder: checks in
/// a fraction of a second.
fn fixed_speed_design() -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let design = dir.path().join("fixed.toml");
    std::fs::write(
        &design,
        ev_text().replace(
            "input_speed_rpm = [2000.0, 16000.0]",
            "input_speed_rpm = [1500.0, 1500.0]",
        ),
    )
    .unwrap();
    (dir, design)
}

/// `report` on a fixed-speed design failed with an internal plotting error
/// (`invalid xs[1] = 1500`).
#[test]
fn report_on_a_fixed_speed_design() {
    let (dir, design) = fixed_speed_design();
    let out = dir.path().join("rev.md");
    gearopt()
        .args([
            "report",
            design.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .assert()
        .success();
    let md = std::fs::read_to_string(&out).unwrap();
    assert!(md.contains("One operating speed"), "{md}");
    assert!(md.starts_with("# "), "{md}");
}

/// The input hash (and the command printed in the report) changed when only
/// `--quiet` was added.
#[test]
fn quiet_does_not_change_the_report() {
    let (dir, design) = fixed_speed_design();
    let run = |quiet: bool| {
        let out = dir.path().join("rev.md");
        let mut cmd = gearopt();
        cmd.args([
            "report",
            design.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        if quiet {
            cmd.arg("--quiet");
        }
        cmd.assert().success();
        std::fs::read(&out).unwrap()
    };
    assert_eq!(run(false), run(true));
}

/// `recommend --ratio 60` wrote an empty report with exit 0: 7 x 7 = 49 is
/// the largest ratio the default stage bounds allow.
#[test]
fn unreachable_ratio_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rec.md");
    let o = gearopt()
        .args([
            "recommend",
            "--ratio",
            "60",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("ratio") && err.contains("49.0000"), "{err}");
    assert!(!out.exists());
    let o = gearopt()
        .args(["enumerate", "--ratio", "60"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// The default outputs go to the untracked `gearopt-out/`, not over the
/// committed example reports.
#[test]
fn default_outputs_are_untracked() {
    for cmd in ["recommend", "report", "reproduce"] {
        let o = gearopt().args([cmd, "--help"]).output().unwrap();
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(help.contains("[default: gearopt-out/"), "{cmd}: {help}");
    }
    let ignore =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(".gitignore")).unwrap();
    assert!(ignore.lines().any(|l| l.trim() == "/gearopt-out/"));
}

/// The README promised `--json` on every command that prints results;
/// `report` rejected it.
#[test]
fn report_prints_its_data_as_json() {
    let (dir, design) = fixed_speed_design();
    let out = dir.path().join("rev.md");
    let o = gearopt()
        .args([
            "report",
            design.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["report"], out.to_str().unwrap());
    assert!(v["files"].as_array().unwrap().iter().any(|f| f == "rev.md"));
    assert!(v["check"]["decision"].is_string());
    assert!(v["check"]["rating"]["stages"].is_array());
    // The data is the report's: the same decision as its first section.
    let md = std::fs::read_to_string(&out).unwrap();
    assert!(md.contains(v["check"]["decision"].as_str().unwrap()));
}

/// A design name went raw into the Markdown (a newline and HTML became a
/// heading and markup).
#[test]
fn design_names_are_escaped_in_reports() {
    let dir = tempfile::tempdir().unwrap();
    let design = dir.path().join("fixed.toml");
    std::fs::write(
        &design,
        ev_text()
            .replace(
                "input_speed_rpm = [2000.0, 16000.0]",
                "input_speed_rpm = [1500.0, 1500.0]",
            )
            .replace(
                "name = \"Spur reducer, 2 stages, 120 N m, 2000-16000 rpm\"",
                "name = \"EV\\n# <img src=x onerror=alert(1)>\"",
            ),
    )
    .unwrap();
    let out = dir.path().join("rev.md");
    gearopt()
        .args([
            "report",
            design.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .assert()
        .success();
    let md = std::fs::read_to_string(&out).unwrap();
    assert!(!md.contains("<img"), "{md}");
    assert!(md.starts_with("# Design review: EV \\# &lt;img"), "{md}");
}

/// Unit slips passed validation and produced confident reports; now they
/// warn (or are refused with `--strict`, and by `recommend`).
#[test]
fn unit_slips_warn_and_strict_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let design = dir.path().join("slip.toml");
    std::fs::write(
        &design,
        ev_text().replace(
            "face_width_mm = [20.0, 24.0]",
            "face_width_mm = [0.04, 0.05]",
        ),
    )
    .unwrap();
    let d = design.to_str().unwrap();
    let o = gearopt().args(["stiffness", d]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("gears.face_width_mm[0]"),
        "{err}"
    );
    assert!(err.contains("metres typed as mm"), "{err}");
    let o = gearopt()
        .args(["stiffness", d, "--strict"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--strict"));
    let out = dir.path().join("rec.md");
    let o = gearopt()
        .args([
            "recommend",
            "--ratio",
            "2.57",
            "--design",
            d,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("--allow-implausible"));
    // The examples stay quiet.
    let o = gearopt()
        .args([
            "stiffness",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("designs/spur-reducer.toml")
                .to_str()
                .unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"));
}

/// At a single low speed the objective wiggles in phi_2 on a scale finer
/// than the mounting tolerance. `check` measured the tolerance loss at the
/// band's ends only (0.31 %) while J at the rounded mounting itself was
/// 1.0 % above the optimum, and a Brent run had met a phasing worse than
/// the reported worst: it recommended a mounting whose gain was within the
/// tolerance. Now the loss covers the drawn mounting and the extremes cover
/// every evaluation.
#[test]
fn tolerance_loss_covers_the_drawn_mounting() {
    use gearopt::input::template::{TemplateKind, design_template};
    let dir = tempfile::tempdir().unwrap();
    let design = dir.path().join("industrial.toml");
    let text = design_template(TemplateKind::Industrial)
        .replace("module_mm = [3.0, 4.5]", "module_mm = [3.0, 4.0]");
    std::fs::write(&design, text).unwrap();
    let out = gearopt()
        .args(["check", "--json", "--quiet"])
        .arg(&design)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let o = &v["search"]["optimum"];
    let (best, worst) = (o["best"].as_f64().unwrap(), o["worst"].as_f64().unwrap());
    for e in o["evaluations"].as_array().unwrap() {
        let j = e[1].as_f64().unwrap();
        assert!(best <= j && j <= worst, "{j} outside [{best}, {worst}]");
    }
    let loss = v["tolerance_loss_pct"].as_f64().unwrap();
    let j_drawn = v["sensitivity"]["objective"][1].as_f64().unwrap();
    assert!(
        j_drawn <= best * (1.0 + loss / 100.0) * (1.0 + 1e-12),
        "J at the rounded mounting {j_drawn} above best {best} by more than the loss {loss} %"
    );
    // The gain does not survive the tolerance: no mounting is recommended.
    let reduction = v["reduction_vs_worst_pct"].as_f64().unwrap();
    assert!(loss > reduction, "loss {loss} %, reduction {reduction} %");
    assert_eq!(v["matters"], false);
    assert!(
        v["decision"]
            .as_str()
            .unwrap()
            .contains("Phasing does not matter")
    );
}

/// Run `simulate` on Table 2 with one override; (exit code, stderr).
fn simulate_with(set: &str) -> (Option<i32>, String) {
    let table2 = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/paper-table2.toml");
    let out = gearopt()
        .args(["simulate", "--quiet", "--set", set])
        .arg(&table2)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Errors named keys the user never wrote: huge weights gave "invalid phi2
/// = NaN"; a module of 1e9 mm or a bore of 1e-12 mm "invalid omega1 =
/// ...". Now each names the user's field (and the design values behind the
/// derived quantity).
#[test]
fn errors_name_the_field_the_user_wrote() {
    let (code, err) = simulate_with("advisor.weights=[0,0,0,1e308,1e308,0]");
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("advisor.weights[3]") && !err.contains("phi2"),
        "{err}"
    );

    let (code, err) = simulate_with("gears.module_mm=[1e9,3.0]");
    assert_eq!(code, Some(2), "{err}");
    assert!(!err.contains("invalid omega1"), "{err}");
    assert!(
        err.contains("invalid gears.module_mm[0] = 1000000000"),
        "{err}"
    );

    // A bore below the fillet fit's range is a stiff hub (issue 26): the
    // fit is evaluated at the end of its range and a warning names the bore.
    let (code, err) = simulate_with("gears.bore_diameter_mm=[1e-12,30.0,20.0,25.0]");
    assert_eq!(code, Some(0), "{err}");
    assert!(!err.contains("invalid omega1"), "{err}");
    assert!(
        err.contains("gears.bore_diameter_mm[0]") && err.contains("stiff hub"),
        "{err}"
    );

    let (code, err) = simulate_with("shaft.torsional_stiffness_nm_per_rad=1e30");
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("shaft.torsional_stiffness_nm_per_rad"),
        "{err}"
    );
}

/// A million-element `teeth` array was echoed back as a 4 MB message (the
/// 1 MB file limit now stops that one first; 200,000 elements still fit).
#[test]
fn huge_values_are_not_echoed() {
    let dir = tempfile::tempdir().unwrap();
    let design = dir.path().join("huge.toml");
    // `check` on the spur reducer with `teeth` replaced by `items`: (exit, stderr).
    let check_with_teeth = |items: &str| {
        let text = ev_text().replace("teeth = [25, 40, 20, 32]", &format!("teeth = [{items}]"));
        std::fs::write(&design, &text).unwrap();
        let out = gearopt()
            .args(["check", "--quiet"])
            .arg(&design)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (code, err) = check_with_teeth(&vec!["21"; 200_000].join(", "));
    assert_eq!(code, Some(2));
    assert!(err.len() < 2000, "{} bytes", err.len());
    assert!(err.contains("teeth") && err.contains("got 200000"), "{err}");
    // A type error inside the same array: toml quotes the line, cut too.
    let (code, err) = check_with_teeth(&vec!["21.5"; 150_000].join(", "));
    assert_eq!(code, Some(2));
    assert!(err.len() < 4000, "{} bytes", err.len());
}

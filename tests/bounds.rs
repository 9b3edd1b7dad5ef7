//! Every run is bounded before it starts (issue 9, bounded work): work
//! estimated up front and refused above its budget with exit code 2,
//! naming the flag or field, the estimate and the budget; `--dry-run`;
//! `--force` and `--max-steps`; the automatic step rule at its documented
//! maximum; bounded design-file reading; streamed outputs byte-identical to
//! the buffered ones. Each refusal must come fast (these inputs used to
//! abort with "memory allocation failed" or run without end).

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn design(name: &str) -> PathBuf {
    root().join("designs").join(name)
}

struct Run {
    what: String,
    code: Option<i32>,
    stdout: String,
    stderr: String,
    /// What the run left in its working folder (a fresh temporary folder,
    /// where relative output paths of the arguments land).
    left: Vec<String>,
}

fn run(args: &[&str]) -> Run {
    let cwd = tempfile::tempdir().expect("a temporary folder");
    let out = Command::cargo_bin("gearopt")
        .expect("gearopt binary")
        .current_dir(cwd.path())
        .args(args)
        .timeout(Duration::from_secs(60))
        .output()
        .expect("running gearopt");
    let mut left: Vec<String> = std::fs::read_dir(cwd.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    Run {
        what: format!("gearopt {}", args.join(" ")),
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        left,
    }
}

/// Exit 2 (the 60 s timeout only guards against a hang), nothing on
/// stdout, every word of `words` on stderr, and nothing written (relative
/// output paths in `args` would land in the run's empty working folder).
fn refused(args: &[&str], words: &[&str]) {
    let r = run(args);
    assert_eq!(r.code, Some(2), "{}: {}", r.what, r.stderr);
    assert!(r.stdout.is_empty(), "{}: stdout {}", r.what, r.stdout);
    for w in words {
        assert!(r.stderr.contains(w), "{}: no `{w}` in {}", r.what, r.stderr);
    }
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert!(r.left.is_empty(), "{}: wrote {:?}", r.what, r.left);
}

#[test]
fn huge_enumerations_are_refused_before_they_start() {
    for (args, flag) in [
        (
            &["enumerate", "--ratio", "2.57", "--tolerance", "0.99"][..],
            "--tolerance 0.99",
        ),
        (
            &["enumerate", "--ratio", "2.57", "--teeth", "5:1000"][..],
            "--teeth 5:1000",
        ),
        (
            &["enumerate", "--ratio", "2.57", "--tolerance", "0.5"][..],
            "--tolerance 0.5",
        ),
        (
            &[
                "enumerate",
                "--ratio",
                "2.57",
                "--tolerance",
                "0.5",
                "--json",
            ][..],
            "--tolerance 0.5",
        ),
    ] {
        refused(args, &[flag, "tooth sets", "budget of 1e7 sets", "--force"]);
    }
}

#[test]
fn huge_sweeps_are_refused_before_they_start() {
    // A 666,667 x 500,001 grid: the point list alone would need terabytes.
    refused(
        &[
            "sweep",
            "--omega1",
            "0.2:2.2:0.000003",
            "--phi2",
            "0:0.5:0.000001",
            "--out",
            "bounds-sweep-grid",
        ],
        &[
            "--omega1 0.2:2.2:0.000003",
            "--phi2 0:0.5:0.000001",
            "memory budget",
        ],
    );
    // A million speeds: memory fits, time does not.
    refused(
        &[
            "sweep",
            "--omega1",
            "0.2:2.199998:0.000002",
            "--out",
            "bounds-sweep-million",
        ],
        &[
            "1000000 speeds",
            "RK4 steps",
            "step budget of 5.000e10",
            "--max-steps",
        ],
    );
}

#[test]
fn huge_single_simulations_are_refused_before_they_start() {
    // The largest legal numerics: 2e11 steps.
    refused(
        &[
            "simulate",
            "--steps-per-period",
            "100000",
            "--transient-periods",
            "1000000",
            "--measure-periods",
            "1000000",
        ],
        &["100000 steps/Tp", "RK4 steps", "step budget"],
    );
    // A huge window into a CSV: 2e8 rows.
    refused(
        &[
            "simulate",
            "--measure-periods",
            "1000000",
            "--csv",
            "bounds-huge.csv",
        ],
        &["CSV rows", "of output", "output budget"],
    );
    // A 1000-Tp system period at 1e5 steps/Tp: a 2e8-row excitation table.
    let table2 = design("paper-table2.toml");
    refused(
        &[
            "simulate",
            table2.to_str().unwrap(),
            "--set",
            "teeth=[21,1000,999,27]",
            "--steps-per-period",
            "100000",
        ],
        &[
            "100000 steps/Tp",
            "of memory",
            "memory budget",
            "--max-memory-mb",
        ],
    );
}

#[test]
fn the_automatic_step_count_respects_its_maximum() {
    // Extreme face widths need millions of steps per mesh period: an input
    // error naming the setting and the inputs behind it, not a silent run.
    let table2 = design("paper-table2.toml");
    refused(
        &[
            "simulate",
            table2.to_str().unwrap(),
            "--set",
            "gears.face_width_mm=[1e9,1e9]",
        ],
        &[
            "numerics.steps_per_period = auto",
            "at most 100000 steps per mesh period",
            "gears.face_width_mm",
        ],
    );
    let ev = design("spur-reducer.toml");
    refused(
        &[
            "check",
            ev.to_str().unwrap(),
            "--set",
            "gears.face_width_mm=[1e-6,1e-6]",
        ],
        &["numerics.steps_per_period = auto", "at most 100000"],
    );
    // Within the maximum the automatic count is used as before.
    let r = run(&[
        "simulate",
        ev.to_str().unwrap(),
        "--speed-rpm",
        "2000",
        "--transient-periods",
        "0",
        "--measure-periods",
        "1",
        "--json",
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["steps_per_period"], 839);
}

#[test]
fn an_unreachable_transient_tolerance_is_rejected_with_its_range() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(design("paper-40-20.toml"))
        .unwrap()
        .replace(
            "measure_periods = 50",
            "measure_periods = 50\ntransient_tol = 1e-300",
        );
    let path = dir.path().join("tiny-tol.toml");
    std::fs::write(&path, text).unwrap();
    refused(
        &[
            "sweep",
            path.to_str().unwrap(),
            "--omega1",
            "0.5",
            "--out",
            "bounds-tol",
        ],
        &["numerics.transient_tol = 1e-300", "[1e-12, 0.1]"],
    );
    refused(
        &["check", path.to_str().unwrap()],
        &["numerics.transient_tol = 1e-300"],
    );
}

#[test]
fn design_files_are_read_with_a_bound() {
    refused(
        &["simulate", "/dev/urandom"],
        &["/dev/urandom", "not a regular file"],
    );
    refused(
        &["check", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
    );
    let dir = tempfile::tempdir().unwrap();
    refused(
        &["simulate", dir.path().to_str().unwrap()],
        &["not a regular file"],
    );
    // A regular file above 1 MB (a valid design padded with comments).
    let mut text = std::fs::read_to_string(design("paper-40-20.toml")).unwrap();
    while text.len() <= 1_000_000 {
        text.push_str("# padding padding padding padding padding padding padding padding\n");
    }
    let big = dir.path().join("big.toml");
    std::fs::write(&big, text).unwrap();
    refused(
        &["simulate", big.to_str().unwrap()],
        &["big.toml", "at most 1000000 bytes"],
    );
}

#[test]
fn dry_runs_print_the_estimate_and_compute_nothing() {
    let r = run(&[
        "sweep",
        "--omega1",
        "0.2:2.2:0.01",
        "--out",
        "bounds-dry-sweep",
        "--dry-run",
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.left.is_empty(), "a dry run wrote {:?}", r.left);
    for w in [
        "201 simulations",
        "RK4 steps",
        "ns per step",
        "memory",
        "within",
    ] {
        assert!(r.stdout.contains(w), "no `{w}` in {}", r.stdout);
    }
    // Above the budget a dry run still answers, and says so.
    let r = run(&[
        "sweep",
        "--omega1",
        "0.2:2.2:0.01",
        "--max-steps",
        "1000",
        "--dry-run",
        "--json",
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["simulations"], 201);
    assert_eq!(v["within_budget"], false);
    assert!(v["steps"].as_u64().unwrap() > 201 * 200 * 50);
    assert!(v["seconds"].as_f64().unwrap() > 0.0);
    assert!(v["steps_max"].as_u64().unwrap() >= v["steps"].as_u64().unwrap());
    // An advisor run's transients are automatic: the most (every one to
    // its cap, the sizing loop at its bounds) is stated beside the
    // expected steps, in the text and in JSON.
    let r = run(&["recommend", "--ratio", "2.57", "--dry-run", "--json"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let (steps, most) = (
        v["steps"].as_u64().unwrap(),
        v["steps_max"].as_u64().unwrap(),
    );
    assert!(most > 10 * steps, "steps {steps}, steps_max {most}");
    assert!(v["seconds_max"].as_f64().unwrap() > v["seconds"].as_f64().unwrap());
    for args in [
        &["recommend", "--ratio", "2.57", "--dry-run"][..],
        &["reproduce", "--dry-run"][..],
    ] {
        let r = run(args);
        assert_eq!(r.code, Some(0), "{}: {}", r.what, r.stderr);
        assert!(r.stdout.contains("simulations"), "{}", r.stdout);
        // Not even the default output folder (gearopt-out/).
        assert!(r.left.is_empty(), "{}: wrote {:?}", r.what, r.left);
    }
    let r = run(&["recommend", "--ratio", "2.57", "--dry-run"]);
    assert!(
        r.stdout
            .contains("with every automatic transient run to its cap"),
        "{}",
        r.stdout
    );
}

#[test]
fn budget_flags_refuse_and_force() {
    refused(
        &["simulate", "--omega1", "0.9", "--max-steps", "1000"],
        &["step budget of 1.000e3", "--max-steps"],
    );
    refused(
        &[
            "simulate",
            "--omega1",
            "0.9",
            "--max-memory-mb",
            "1",
            "--steps-per-period",
            "100000",
        ],
        &["memory budget of 1.0 MB"],
    );
    let r = run(&[
        "simulate",
        "--omega1",
        "0.9",
        "--max-steps",
        "1000",
        "--force",
        "--transient-periods",
        "10",
        "--measure-periods",
        "2",
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
}

#[test]
fn streamed_outputs_match_the_buffered_ones() {
    // enumerate --json streams set by set: the same bytes as the pretty array.
    let mut s = gearopt::design::enumerate::EnumerateSettings::new(
        gearopt::design::enumerate::Rational::parse_decimal("ratio", "2.57").unwrap(),
    );
    s.teeth = (17, 45);
    let want = serde_json::to_string_pretty(&gearopt::design::enumerate::enumerate(&s).unwrap())
        .unwrap()
        + "\n";
    let r = run(&["enumerate", "--ratio", "2.57", "--teeth", "17:45", "--json"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(want.len() > 1000);
    assert_eq!(r.stdout, want);
    let r = run(&["enumerate", "--ratio", "2.57", "--limit", "0", "--json"]);
    assert_eq!(r.stdout, "[]\n");
    // simulate --csv streams rows: the same bytes as portrait's buffered
    // history of the same simulation.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("h.csv");
    let common = ["--omega1", "0.9", "--phi2", "0.1", "--measure-periods", "4"];
    let mut args = vec!["simulate", "--csv", csv.to_str().unwrap()];
    args.extend(common);
    let r = run(&args);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let mut args = vec!["portrait", "--out", dir.path().to_str().unwrap()];
    args.extend(common);
    let r = run(&args);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let streamed = std::fs::read_to_string(&csv).unwrap();
    let buffered = std::fs::read_to_string(dir.path().join("portrait.csv")).unwrap();
    assert!(streamed.lines().count() > 800);
    assert_eq!(streamed, buffered);
    // And to standard output in place of the table.
    let mut args = vec!["simulate", "--csv", "-"];
    args.extend(common);
    assert_eq!(run(&args).stdout, buffered);
}

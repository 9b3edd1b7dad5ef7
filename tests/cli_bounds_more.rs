//! More of issue 9 (bounded work, outputs): recommend's progress without a
//! guessed total, budgets of `bifurcation`, `portrait` and `lyapunov`, the
//! bounded phase portrait, streamed sweep and decline outputs byte-identical
//! to the buffered ones, `--out -` on commands that write a folder, and
//! `check`'s estimate against its real work.

mod common;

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
}

fn run_in(dir: &Path, args: &[&str]) -> Run {
    let out = Command::cargo_bin("gearopt")
        .expect("gearopt binary")
        .current_dir(dir)
        .args(args)
        .timeout(Duration::from_secs(120))
        .output()
        .expect("running gearopt");
    Run {
        what: format!("gearopt {}", args.join(" ")),
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// `gearopt ARGS` in a fresh temporary folder (default outputs land there,
/// never in the working tree).
fn run(args: &[&str]) -> Run {
    let cwd = tempfile::tempdir().unwrap();
    run_in(cwd.path(), args)
}

fn ok(args: &[&str]) -> Run {
    let r = run(args);
    assert_eq!(r.code, Some(0), "{}: {}", r.what, r.stderr);
    r
}

/// Exit 2, nothing on stdout, every word of `words` on stderr.
fn refused(args: &[&str], words: &[&str]) {
    let r = run(args);
    assert_eq!(r.code, Some(2), "{}: {}", r.what, r.stderr);
    assert!(r.stdout.is_empty(), "{}: stdout {}", r.what, r.stdout);
    for w in words {
        assert!(r.stderr.contains(w), "{}: no `{w}` in {}", r.what, r.stderr);
    }
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
}

/// Run gearopt with its stderr on a pseudo-terminal (so that progress is
/// drawn, 200 columns wide) and return everything drawn there, with its
/// exit code.
#[cfg(target_os = "linux")]
fn stderr_on_a_terminal(args: &[&str]) -> (Option<i32>, String) {
    use std::io::Read;
    use std::os::fd::{FromRawFd, OwnedFd};
    let (mut main, mut sub) = (0, 0);
    let size = libc::winsize {
        ws_row: 50,
        ws_col: 200,
        ws_xpixel: 0,
        ws_ypixel: 0,
    };
    // SAFETY: valid out-pointers; no name buffer; default terminal settings.
    let rc = unsafe {
        libc::openpty(
            &mut main,
            &mut sub,
            std::ptr::null_mut(),
            std::ptr::null(),
            &size,
        )
    };
    assert_eq!(rc, 0, "openpty: {}", std::io::Error::last_os_error());
    // SAFETY: openpty returned two open descriptors that nothing else owns.
    let (main, sub) = unsafe { (OwnedFd::from_raw_fd(main), OwnedFd::from_raw_fd(sub)) };
    let cwd = tempfile::tempdir().unwrap();
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_gearopt"));
    cmd.current_dir(cwd.path())
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::from(sub));
    let mut child = cmd.spawn().expect("running gearopt");
    // The parent's copy of the terminal's other end went into `cmd`.
    drop(cmd);
    let reader = std::thread::spawn(move || {
        let mut file = std::fs::File::from(main);
        let mut bytes = Vec::new();
        let mut buf = [0u8; 4096];
        // Reading ends with EIO once the child has closed its end.
        while let Ok(n) = file.read(&mut buf) {
            if n == 0 {
                break;
            }
            bytes.extend_from_slice(&buf[..n]);
        }
        bytes
    });
    let status = child.wait().expect("waiting for gearopt");
    let bytes = reader.join().expect("reader");
    (status.code(), String::from_utf8_lossy(&bytes).into_owned())
}

/// Regression (issue 9): recommend's bar had a guessed total (it stopped at
/// about 62 %) and an ETA ("4m left" for a 7 s job). The work depends on
/// the sizing loop and the grid refinement: stages and counts, no total.
#[cfg(target_os = "linux")]
#[test]
fn recommend_progress_shows_stages_and_counts_without_a_guessed_total() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rec.md");
    let mut args = vec![
        "recommend",
        "--ratio",
        "2.57",
        "--design",
        concat!(env!("CARGO_MANIFEST_DIR"), "/designs/spur-reducer.toml"),
        "--teeth",
        "17:40",
        "--pool",
        "1",
        "--references",
        "0",
        "--top",
        "1",
        "--set",
        "advisor.speeds=5",
        "--set",
        "advisor.grid_points=4",
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, drawn) = stderr_on_a_terminal(&args);
    assert_eq!(code, Some(0), "{drawn}");
    // No time left, no percentage, no `done/total`.
    assert!(!drawn.contains(" left"), "an ETA: {drawn}");
    assert!(!drawn.contains('%'), "a percentage: {drawn}");
    let counts = drawn
        .split(|c: char| c.is_whitespace())
        .filter(|w| {
            let mut parts = w.split('/');
            parts.next().is_some_and(|a| a.parse::<u64>().is_ok())
                && parts.next().is_some_and(|b| b.parse::<u64>().is_ok())
        })
        .count();
    assert_eq!(counts, 0, "a done/total count: {drawn}");
    for w in [
        "recommend: analysing",
        "simulations",
        "recommend: writing the report",
    ] {
        assert!(drawn.contains(w), "no `{w}` drawn: {drawn}");
    }
    assert!(out.exists());
    // Hidden with --quiet, even on a terminal ...
    args.push("--quiet");
    let (code, drawn) = stderr_on_a_terminal(&args);
    assert_eq!(code, Some(0), "{drawn}");
    assert!(
        !drawn.contains("simulations"),
        "drawn with --quiet: {drawn}"
    );
    // ... and when stderr is not a terminal.
    args.pop();
    let r = ok(&args);
    assert!(!r.stderr.contains("simulations,"), "{}", r.stderr);
}

/// Regression (issue 9): bifurcation, portrait and lyapunov started any
/// request (terabytes of Poincare points, a 36 GB history, 2e12 steps).
#[test]
fn chaos_commands_refuse_huge_work_before_they_start() {
    let dir = tempfile::tempdir().unwrap();
    let bf = dir.path().join("bf");
    refused(
        &[
            "bifurcation",
            "--param",
            "phi2",
            "--range",
            "0:0.4999:0.000001",
            "--points",
            "100000",
            "--out",
            bf.to_str().unwrap(),
        ],
        &[
            "--range 0:0.4999:0.000001 (499901 values) x --points 100000",
            "GB of memory",
            "memory budget",
            "--max-memory-mb",
        ],
    );
    assert!(!bf.exists(), "a refused run created {}", bf.display());
    let pt = dir.path().join("pt");
    refused(
        &[
            "portrait",
            "--measure-periods",
            "1000000",
            "--out",
            pt.to_str().unwrap(),
        ],
        &[
            "portrait",
            "window 1000000 Tp",
            "200000000 CSV rows",
            "GB of output",
            "output budget",
            "--force",
        ],
    );
    assert!(!pt.exists());
    refused(
        &[
            "lyapunov",
            "--periods",
            "10000000",
            "--steps-per-period",
            "100000",
        ],
        &[
            "lyapunov",
            "--periods 10000000",
            "RK4 steps",
            "step budget of 5.000e10",
            "--max-steps",
        ],
    );
    refused(
        &[
            "lyapunov",
            "--periods",
            "100",
            "--csv",
            dir.path().join("l.csv").to_str().unwrap(),
            "--max-memory-mb",
            "1",
            "--steps-per-period",
            "100000",
        ],
        &["memory budget of 1.0 MB", "--max-memory-mb"],
    );
    assert!(!dir.path().join("l.csv").exists());
}

#[test]
fn chaos_budget_flags_dry_run_and_force() {
    let dir = tempfile::tempdir().unwrap();
    // 40/20 (system period 2 Tp) at 100 steps/Tp: transient 10 Tp, window
    // 2 Tp, then 10 renormalisations of 2 Tp for two trajectories.
    let fixed = [
        "--omega1",
        "0.9",
        "--steps-per-period",
        "100",
        "--transient-periods",
        "10",
        "--measure-periods",
        "2",
    ];
    let mut args = vec!["lyapunov", "--periods", "20", "--dry-run", "--json"];
    args.extend(fixed);
    let v: serde_json::Value = serde_json::from_str(&ok(&args).stdout).unwrap();
    assert_eq!(v["command"], "lyapunov");
    assert_eq!(v["steps"], 12 * 100 + 2 * 10 * 2 * 100);
    assert_eq!(v["within_budget"], true);
    // Portrait: the simulation's steps, its CSV rows.
    let pt = dir.path().join("pt");
    let mut args = vec![
        "portrait",
        "--dry-run",
        "--json",
        "--out",
        pt.to_str().unwrap(),
    ];
    args.extend(fixed);
    let v: serde_json::Value = serde_json::from_str(&ok(&args).stdout).unwrap();
    assert_eq!(v["steps"], 12 * 100);
    assert!(v["output_bytes"].as_u64().unwrap() > 200 * 100);
    assert!(!pt.exists(), "a dry run created {}", pt.display());
    // Bifurcation: one simulation per value, --points system periods each.
    let bf = dir.path().join("bf");
    let mut args = vec![
        "bifurcation",
        "--param",
        "phi2",
        "--range",
        "0:0.4:0.1",
        "--points",
        "3",
        "--dry-run",
        "--out",
        bf.to_str().unwrap(),
    ];
    args.extend(&fixed[2..]);
    let r = ok(&args);
    assert!(r.stdout.contains("5 simulations"), "{}", r.stdout);
    assert!(r.stdout.contains("within"), "{}", r.stdout);
    assert!(!bf.exists());
    // The budget flags refuse and --force goes beyond.
    let mut args = vec!["bifurcation", "--param", "phi2", "--range", "0:0.4:0.1"];
    args.extend(["--points", "3", "--out", bf.to_str().unwrap()]);
    args.extend(&fixed[2..]);
    args.extend(["--max-steps", "1000"]);
    refused(&args, &["step budget of 1.000e3", "--max-steps"]);
    args.push("--force");
    ok(&args);
    assert!(bf.join("bifurcation.csv").exists());
}

/// The largest orbit polyline of an SVG, in points.
fn longest_polyline(svg: &str) -> usize {
    svg.split("points=\"")
        .skip(1)
        .map(|rest| {
            rest.split('"')
                .next()
                .unwrap_or("")
                .split_whitespace()
                .count()
        })
        .max()
        .unwrap_or(0)
}

/// Regression (issue 9): the phase portrait kept and drew every step of the
/// window. The CSV is streamed (every step), the plots draw at most 100,000
/// orbit points.
#[test]
fn the_phase_portrait_is_streamed_and_its_plot_bounded() {
    let dir = tempfile::tempdir().unwrap();
    // 7,000 Tp at 16 steps: 112,000 rows.
    let common = [
        "--omega1",
        "0.9",
        "--steps-per-period",
        "16",
        "--transient-periods",
        "0",
        "--measure-periods",
        "7000",
    ];
    let mut args = vec!["portrait", "--out", dir.path().to_str().unwrap()];
    args.extend(common);
    ok(&args);
    let csv = std::fs::read_to_string(dir.path().join("portrait.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 112_000);
    let svg = std::fs::read_to_string(dir.path().join("portrait_q1.svg")).unwrap();
    let drawn = longest_polyline(&svg);
    assert!(
        (50_000..=100_001).contains(&drawn),
        "{drawn} orbit points drawn"
    );
    // The same rows as simulate's streamed history.
    let h = dir.path().join("h.csv");
    let mut args = vec!["simulate", "--csv", h.to_str().unwrap()];
    args.extend(common);
    ok(&args);
    assert_eq!(std::fs::read_to_string(&h).unwrap(), csv);
    // A short window is drawn whole, as before.
    let small = dir.path().join("small");
    ok(&[
        "portrait",
        "--omega1",
        "0.9",
        "--measure-periods",
        "4",
        "--out",
        small.to_str().unwrap(),
    ]);
    let svg = std::fs::read_to_string(small.join("portrait_q1.svg")).unwrap();
    assert!(longest_polyline(&svg) >= 800, "{}", longest_polyline(&svg));
}

/// The sweep and decline CSV and JSON as the buffered code wrote them
/// (kept here as the reference), from the library's results.
mod reference {
    use gearopt::analysis::sweep::{Decline, Direction, SweepPoint};
    use std::fmt::Write as _;

    fn direction_name(d: Direction) -> &'static str {
        match d {
            Direction::Independent => "independent",
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }

    /// The CSV of a dimensionless design (empty `speed_rpm`) with `orders`
    /// mesh orders.
    pub fn sweep_csv(points: &[SweepPoint], orders: u32) -> String {
        let mut s = format!(
            "omega1,speed_rpm,phi2,direction,rms_q1,rms_q2,rms_q3,rms_dq1,rms_dq2,rms_dq3,period,\
             separation1,separation2,backside1,backside2,transient_periods,converged{}\n",
            super::common::order_header(orders)
        );
        for p in points {
            let r = p.rms.to_array();
            let _ = writeln!(
                s,
                // speed_rpm is empty for a dimensionless design.
                "{},,{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}{}",
                p.omega1,
                p.phi2,
                direction_name(p.direction),
                r[0],
                r[1],
                r[2],
                r[3],
                r[4],
                r[5],
                p.period,
                p.separation_fraction[0],
                p.separation_fraction[1],
                p.backside_fraction[0],
                p.backside_fraction[1],
                p.transient_periods,
                p.converged,
                super::common::order_cells(p, orders)
            );
        }
        s
    }

    pub fn decline_csv(rows: &[Decline]) -> String {
        let mut s = String::from("omega1,speed_rpm");
        for d in ["q1", "q2", "q3", "dq1", "dq2", "dq3"] {
            for f in [
                "max",
                "worst_phi2",
                "min",
                "best_phi2",
                "at_zero",
                "decline_pct",
                "gain_vs_zero_pct",
            ] {
                let _ = write!(s, ",{d}_{f}");
            }
        }
        s.push('\n');
        for r in rows {
            let _ = write!(s, "{},", r.omega1);
            for m in [&r.q1, &r.q2, &r.q3, &r.dq1, &r.dq2, &r.dq3] {
                let _ = write!(
                    s,
                    ",{},{},{},{},{},{},{}",
                    m.max,
                    m.worst_phi2,
                    m.min,
                    m.best_phi2,
                    m.at_zero,
                    m.decline_pct,
                    m.gain_vs_zero_pct
                );
            }
            s.push('\n');
        }
        s
    }

    #[derive(serde::Serialize)]
    pub struct PointOut<'a> {
        #[serde(flatten)]
        pub point: &'a SweepPoint,
        pub speed_rpm: Option<f64>,
    }

    #[derive(serde::Serialize)]
    pub struct SweepOut<'a> {
        pub design: &'a str,
        pub points: Vec<PointOut<'a>>,
        /// The points whose response grows without bound.
        pub unbounded: Vec<gearopt::analysis::sweep::UnboundedPoint>,
    }

    #[derive(serde::Serialize)]
    pub struct Row<'a> {
        #[serde(flatten)]
        pub row: &'a Decline,
        pub speed_rpm: Option<f64>,
    }

    #[derive(serde::Serialize)]
    pub struct DeclineOut<'a> {
        pub design: &'a str,
        pub phasing_range: f64,
        pub phi2_points: usize,
        pub points: Vec<Row<'a>>,
    }
}

/// sweep and decline write their CSV and JSON as they serialise them: the
/// same bytes as the buffered text of the library's results.
#[test]
fn streamed_sweep_and_decline_outputs_match_the_buffered_ones() {
    use gearopt::analysis::sweep::{Sweep, decline, sweep};
    use gearopt::input::{BUILTIN_PAPER_DESIGN, parse_design_with};
    use gearopt::model::build::{settings_from, train_from_design};
    let design = parse_design_with(BUILTIN_PAPER_DESIGN, Path::new("<built-in>"), &[]).unwrap();
    let train = train_from_design(&design).unwrap();
    let settings = settings_from(&design.numerics);
    let omegas: Vec<f64> = (0..5).map(|k| 0.5 + k as f64 * 0.25).collect();
    let phis = [0.0, 0.1, 0.2];
    let y0 = &design.initial_state;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let r = ok(&[
        "sweep",
        "--omega1",
        "0.5:1.5:0.25",
        "--phi2",
        "0:0.2:0.1",
        "--direction",
        "both",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    // The sweep measures 3 mesh orders unless told otherwise.
    let with_orders = gearopt::settings::SimSettings {
        orders: 3,
        ..settings
    };
    let points = sweep(
        &train,
        &omegas,
        &phis,
        Sweep::Both,
        &with_orders,
        y0,
        &|_| {},
    )
    .unwrap();
    assert_eq!(points.len(), 30);
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv, reference::sweep_csv(&points, 3));
    let want = serde_json::to_string_pretty(&reference::SweepOut {
        design: &design.name,
        points: points
            .iter()
            .map(|p| reference::PointOut {
                point: p,
                speed_rpm: None,
            })
            .collect(),
        unbounded: Vec::new(),
    })
    .unwrap()
        + "\n";
    assert_eq!(r.stdout, want);

    let out = dir.path().join("decline");
    let r = ok(&[
        "decline",
        "--omega1",
        "0.5:1.5:0.25",
        "--phi2-points",
        "4",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let rows = decline(&train, &omegas, 4, &settings, y0, &|_| {}).unwrap();
    let csv = std::fs::read_to_string(out.join("decline.csv")).unwrap();
    assert_eq!(csv, reference::decline_csv(&rows));
    let want = serde_json::to_string_pretty(&reference::DeclineOut {
        design: &design.name,
        phasing_range: train.phasing().phasing_range,
        phi2_points: 4,
        points: rows
            .iter()
            .map(|r| reference::Row {
                row: r,
                speed_rpm: None,
            })
            .collect(),
    })
    .unwrap()
        + "\n";
    assert_eq!(r.stdout, want);
}

/// Regression (issue 9): `--out -` on a command that writes a folder made
/// a folder named `-`. A usage error naming the flag; nothing created.
#[test]
fn folder_outputs_refuse_standard_output() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["sweep", "--omega1", "0.9", "--out", "-"][..],
        &["decline", "--omega1", "0.9", "--out", "-"][..],
        &[
            "bifurcation",
            "--param",
            "phi2",
            "--range",
            "0:0.1:0.1",
            "--out",
            "-",
        ][..],
        &["portrait", "--out", "-"][..],
        &["reproduce", "--out", "-"][..],
        &["portrait", "--out", "/dev/stdout"][..],
    ] {
        let r = run_in(dir.path(), args);
        assert_eq!(r.code, Some(2), "{}: {}", r.what, r.stderr);
        let flag = format!("--out {}", args[args.len() - 1]);
        for w in [flag.as_str(), "a folder is expected", "not standard output"] {
            assert!(r.stderr.contains(w), "{}: no `{w}` in {}", r.what, r.stderr);
        }
        assert!(r.stdout.is_empty(), "{}: {}", r.what, r.stdout);
    }
    for args in [
        &["report", "--out", "-"][..],
        &["recommend", "--ratio", "2.57", "--out", "-"][..],
    ] {
        let r = run_in(dir.path(), args);
        assert_eq!(r.code, Some(2), "{}: {}", r.what, r.stderr);
        for w in ["--out -", ".md", "not standard output"] {
            assert!(r.stderr.contains(w), "{}: no `{w}` in {}", r.what, r.stderr);
        }
    }
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "created {left:?}");
}

/// `gearopt: check of NAME: N simulations, X RK4 steps in T s (estimated M
/// simulations, Y steps, at most Z)` -> (N, X, M, Y, Z).
fn check_summary(stderr: &str) -> (f64, f64, f64, f64, f64) {
    let line = stderr
        .lines()
        .find(|l| l.starts_with("gearopt: check of"))
        .unwrap_or_else(|| panic!("no summary in {stderr}"));
    let nums: Vec<f64> = line
        .split(|c: char| c.is_whitespace() || c == '(' || c == ')' || c == ',')
        .filter_map(|w| w.parse::<f64>().ok())
        .collect();
    // Name numbers first; the last six are N, X, T, M, Y, Z.
    let k = nums.len();
    assert!(k >= 6, "{line}");
    (
        nums[k - 6],
        nums[k - 5],
        nums[k - 3],
        nums[k - 2],
        nums[k - 1],
    )
}

/// Regression (issue 9 review): check's estimate was 2-3 times its real
/// work. The real steps (counted by the simulations) and the estimate
/// agree within a factor 1.5 on a design whose grid refines twice.
#[test]
fn the_check_estimate_is_within_a_factor_of_its_real_work() {
    let table2 = design("paper-table2.toml");
    let r = ok(&["check", table2.to_str().unwrap()]);
    let (sims, steps, est_sims, est_steps, most) = check_summary(&r.stderr);
    assert!(sims > 100.0 && steps > 1e6, "{}", r.stderr);
    // The most (every transient to its cap) bounds the real steps.
    assert!(steps <= most && est_steps < most, "{}", r.stderr);
    for (what, est, real) in [("simulations", est_sims, sims), ("steps", est_steps, steps)] {
        let ratio = est / real;
        assert!(
            (1.0 / 1.5..=1.5).contains(&ratio),
            "{what}: estimated {est}, real {real} (ratio {ratio:.2}): {}",
            r.stderr
        );
    }
    // --dry-run prints the same estimate and computes nothing.
    let d = ok(&["check", table2.to_str().unwrap(), "--dry-run", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&d.stdout).unwrap();
    assert_eq!(v["command"], "check");
    assert_eq!(v["simulations"].as_f64().unwrap(), est_sims);
    // --quiet prints no summary (a small grid for speed).
    let q = ok(&[
        "check",
        table2.to_str().unwrap(),
        "--set",
        "advisor.speeds=3",
        "--set",
        "advisor.grid_points=3",
        "--quiet",
        "--json",
    ]);
    assert!(!q.stderr.contains("RK4 steps"), "{}", q.stderr);
}

//! The motor's torque curve (issue 27, item 4): each speed of a sweep runs
//! at its own input torque, and nothing changes for a constant torque.

mod common;

use common::{fixed, gearopt_json};
use gearopt::analysis::sweep::{Sweep, SweepPoint, sweep};
use gearopt::analysis::{Response, simulate};
use gearopt::input::{Design, DesignForm, load_design, parse_design};
use gearopt::model::GearTrain;
use gearopt::model::build::{physical_stages, train_from_design};
use gearopt::model::contact::{PIECE_TOL, piece_law};
use gearopt::model::pieces::PieceLaw;
use gearopt::model::torque::REFIT_RATIO;
use std::borrow::Cow;
use std::path::{Path, PathBuf};

fn path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn design(rel: &str) -> Design {
    load_design(&path(rel)).unwrap()
}

/// `rel`'s text with its `[operating]` load line(s) `from` replaced by `to`.
fn edited(rel: &str, from: &str, to: &str) -> Design {
    let text = std::fs::read_to_string(path(rel)).unwrap();
    assert_eq!(text.matches(from).count(), 1, "`{from}` once in {rel}");
    parse_design(&text.replacen(from, to, 1), Path::new("edited.toml")).unwrap()
}

const EV: &str = "designs/spur-reducer.toml";
const MOTOR: &str = "tests/fixtures/torque-curve.toml";
const MOTOR_LOAD: &str = "peak_torque_nm = 120.0\nbase_speed_rpm = 8000.0\n";

/// Input speeds (rpm) as `Omega1` of `train`.
fn omegas(train: &GearTrain, rpm: &[f64]) -> Vec<f64> {
    let p = train.physical.as_ref().unwrap();
    rpm.iter().map(|&n| p.omega1_from_rpm(n)).collect()
}

/// A short continuation run-up over `rpm`.
fn run_up(train: &GearTrain, rpm: &[f64]) -> Vec<SweepPoint> {
    let settings = fixed(60, 20, 64);
    sweep(
        train,
        &omegas(train, rpm),
        &[0.0],
        Sweep::Up,
        &settings,
        &[0.0; 6],
        &|_| {},
    )
    .unwrap()
}

/// The bits of what a sweep point measured (the torque column aside).
fn bits(p: &SweepPoint) -> Vec<u64> {
    let mut q = p.clone();
    q.input_torque_nm = None;
    serde_json::to_value(&q)
        .unwrap()
        .to_string()
        .bytes()
        .map(u64::from)
        .collect()
}

fn response_bits(r: &Response) -> Vec<u64> {
    r.rms
        .to_array()
        .iter()
        .chain(&r.final_state)
        .chain(&r.mesh_force_max)
        .chain(&r.mesh_force_mean)
        .chain(&r.mesh_force_std_dev)
        .map(|v| v.to_bits())
        .collect()
}

const RPM: [f64; 7] = [2500.0, 5500.0, 7500.0, 8500.0, 11000.0, 13500.0, 15500.0];

#[test]
fn a_constant_torque_train_is_its_own_train_at_every_speed() {
    let t = train_from_design(&design(EV));
    let t = t.unwrap();
    assert!(t.torque.is_none());
    for w in omegas(&t, &RPM) {
        assert!(matches!(t.at_omega1(w).unwrap(), Cow::Borrowed(_)));
        assert_eq!(t.input_torque_nm_at(w), Some(120.0));
    }
    let pts = run_up(&t, &RPM);
    assert!(pts.iter().all(|p| p.input_torque_nm.is_none()));
    // And the JSON says nothing of a torque (byte-identical outputs).
    let json = serde_json::to_string(&pts).unwrap();
    assert!(!json.contains("input_torque_nm"));
}

#[test]
fn a_flat_curve_is_the_constant_torque_bit_for_bit() {
    let constant = train_from_design(&design(EV)).unwrap();
    let flat = train_from_design(&edited(
        EV,
        "input_torque_nm = 120.0\n",
        "torque_curve_nm = [[1000.0, 120.0], [20000.0, 120.0]]\n",
    ))
    .unwrap();
    assert!(flat.torque.is_some());
    assert_eq!(flat.params, constant.params);
    let (a, b) = (run_up(&constant, &RPM), run_up(&flat, &RPM));
    for (p, q) in a.iter().zip(&b) {
        assert_eq!(bits(p), bits(q), "at Omega1 {}", p.omega1);
        assert_eq!(q.input_torque_nm, Some(120.0));
    }
}

#[test]
fn the_motor_form_is_its_point_curve() {
    let motor = train_from_design(&design(MOTOR)).unwrap();
    let sc = motor.physical.as_ref().unwrap();
    // The speeds the sweep runs at, as the curve sees them (rpm of Omega1).
    let ws = omegas(&motor, &RPM);
    let at: Vec<f64> = ws.iter().map(|&w| sc.rpm_from_omega1(w)).collect();
    let d = design(MOTOR);
    let mut points = vec![(0.0, 120.0), (8000.0, 120.0)];
    points.extend(
        at.iter()
            .filter(|&&n| n > 8000.0)
            .map(|&n| (n, d.operating.torque_at_rpm(n))),
    );
    points.push((16000.0, d.operating.torque_at_rpm(16000.0)));
    let text: Vec<String> = points
        .iter()
        .map(|(n, t)| format!("[{n:?}, {t:?}]"))
        .collect();
    let pointwise = train_from_design(&edited(
        MOTOR,
        MOTOR_LOAD,
        &format!("torque_curve_nm = [{}]\n", text.join(", ")),
    ))
    .unwrap();
    for &w in &ws {
        assert_eq!(
            motor.input_torque_nm_at(w).unwrap().to_bits(),
            pointwise.input_torque_nm_at(w).unwrap().to_bits()
        );
    }
    let settings = fixed(60, 20, 64);
    let run =
        |t: &GearTrain| sweep(t, &ws, &[0.0], Sweep::Up, &settings, &[0.0; 6], &|_| {}).unwrap();
    assert_eq!(run(&motor), run(&pointwise));
}

#[test]
fn the_static_mesh_forces_follow_the_curve() {
    let d = design(MOTOR);
    let DesignForm::Physical(p) = &d.form else {
        panic!("physical")
    };
    let stages = physical_stages(d.teeth, p).unwrap();
    let db = [
        2.0 * stages[0].mesh.pinion.base_radius_mm * 1e-3,
        2.0 * stages[0].mesh.wheel.base_radius_mm * 1e-3,
        2.0 * stages[1].mesh.pinion.base_radius_mm * 1e-3,
    ];
    let t = train_from_design(&d).unwrap();
    let sc = t.physical.as_ref().unwrap();
    let pts = run_up(&t, &RPM);
    for (p, &w) in pts.iter().zip(&omegas(&t, &RPM)) {
        let n = sc.rpm_from_omega1(w);
        let torque = d.operating.torque_at_rpm(n);
        assert_eq!(p.input_torque_nm, Some(torque));
        // 120 N m to the base speed, P / omega above it.
        let expect = if n <= 8000.0 {
            120.0
        } else {
            120.0 * 8000.0 / n
        };
        assert!(
            (torque - expect).abs() <= 1e-12 * expect,
            "{n} rpm: {torque}"
        );
        // Stage 1: 2 T / d_b1; stage 2: the stage-1 force times d_b2 / d_b3.
        let w1 = 2.0 * torque / db[0];
        let expect = [w1, w1 * db[1] / db[2]];
        let at = t.at_omega1(w).unwrap();
        let fs = at.physical.as_ref().unwrap().static_mesh_forces_n();
        for s in 0..2 {
            assert!(
                (fs[s] - expect[s]).abs() <= 1e-12 * expect[s],
                "{n} rpm stage {}: {} vs {}",
                s + 1,
                fs[s],
                expect[s]
            );
            // The dynamics carry it: the mean mesh force of the steady
            // window is the static one (to 1 %: the forces are evaluated
            // with the stiffness curve, the integrator runs its series).
            let mean = at
                .physical
                .as_ref()
                .unwrap()
                .mesh_force_n(s, p.mesh_force_mean[s]);
            assert!(
                (mean - expect[s]).abs() <= 1e-2 * expect[s],
                "{n} rpm stage {}: mean {mean} vs static {}",
                s + 1,
                expect[s]
            );
        }
    }
}

#[test]
fn each_speed_runs_as_the_constant_torque_design_of_its_torque() {
    let motor = train_from_design(&design(MOTOR)).unwrap();
    let settings = fixed(60, 20, 64);
    let y0 = [0.3, 0.2, 0.1, 0.0, 0.0, 0.0];
    for w in omegas(&motor, &[9000.0, 15500.0]) {
        let t = motor.input_torque_nm_at(w).unwrap();
        let constant = train_from_design(&edited(
            MOTOR,
            MOTOR_LOAD,
            &format!("input_torque_nm = {t:?}\n"),
        ))
        .unwrap();
        assert_eq!(motor.at_omega1(w).unwrap().params, constant.params);
        let a = simulate(&motor, w, 0.0, &settings, &y0, None).unwrap();
        let b = simulate(&constant, w, 0.0, &settings, &y0, None).unwrap();
        assert_eq!(response_bits(&a), response_bits(&b), "{t} N m");
        assert_eq!((a.input_torque_nm, b.input_torque_nm), (Some(t), None));
    }
}

#[test]
fn a_motor_curve_changes_the_sweep_above_the_base_speed_only() {
    let constant = train_from_design(&design(EV)).unwrap();
    let motor = train_from_design(&edited(EV, "input_torque_nm = 120.0\n", MOTOR_LOAD)).unwrap();
    let (a, b) = (run_up(&constant, &RPM), run_up(&motor, &RPM));
    for ((p, q), n) in a.iter().zip(&b).zip(RPM) {
        if n < 8000.0 {
            assert_eq!(bits(p), bits(q), "{n} rpm");
        } else {
            assert_ne!(p.rms, q.rms, "{n} rpm");
            assert!(q.mesh_force_mean[0] < p.mesh_force_mean[0], "{n} rpm");
        }
    }
}

#[test]
fn simulate_and_sweep_json_give_the_torque_only_with_a_curve() {
    let fixture = path("tests/fixtures/torque-curve-points.toml");
    let fixture = fixture.to_str().unwrap();
    let sim = gearopt_json(&["simulate", fixture, "--speed-rpm", "8500"]);
    // 120 N m at 6000 rpm, 80 at 11,000: 100 N m between.
    assert_eq!(sim["input_torque_nm"].as_f64(), Some(100.0));
    // 2 T / d_b1 with d_b1 = 25 x 2 mm x cos 20 deg.
    let w1 = 2.0 * 100.0 / (50e-3 * 20f64.to_radians().cos());
    let fs = sim["engineering"]["static_mesh_force_n"][0]
        .as_f64()
        .unwrap();
    assert!((fs - w1).abs() < 1e-9 * w1, "{fs} vs {w1}");
    let out = tempfile::tempdir().unwrap();
    let sw = gearopt_json(&[
        "sweep",
        fixture,
        "--speed-rpm",
        "4000:16000:6000",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    let torques: Vec<f64> = sw["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["input_torque_nm"].as_f64().unwrap())
        .collect();
    assert_eq!(torques.len(), 3);
    for (t, e) in torques.iter().zip([120.0, 88.0, 60.0]) {
        assert!((t - e).abs() < 1e-9, "{torques:?}");
    }
    let ev = path(EV);
    let plain = gearopt_json(&["simulate", ev.to_str().unwrap(), "--speed-rpm", "8500"]);
    assert!(plain.get("input_torque_nm").is_none());
}

#[test]
fn a_bad_curve_is_an_input_error_of_the_binary() {
    let fixture = path("tests/fixtures/torque-curve-points.toml");
    let out = assert_cmd::Command::cargo_bin("gearopt")
        .unwrap()
        .args(["check", fixture.to_str().unwrap(), "--quiet"])
        .args(["--set", "operating.torque_curve_nm=[[0,120],[9000,-1]]"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("operating.torque_curve_nm[1][1]") && err.contains("-1"),
        "{err}"
    );
}

// ---- The contact law's piece tables along the curve.

/// The static mesh forces (N) of input torque `t` on `train`'s stages.
fn forces(train: &GearTrain, t: f64) -> [f64; 2] {
    let sc = train.physical.as_ref().unwrap();
    let rb = sc.inputs.base_radius_m;
    [t / rb[0], t / rb[0] * rb[1] / rb[2]]
}

/// Largest error of `table`'s drive force at the static approach of the
/// static forces `w_s` (N), over every grid phase, relative to `w_s`: the
/// approach is the exact one of the law, taken from `exact_at`, a table
/// fitted at `w_s` (which keeps the exact segment of that approach, so it
/// is the smallest `u` where one of its pieces reaches `w_s`).
#[allow(clippy::needless_range_loop)]
fn static_error(train: &GearTrain, table: &PieceLaw, exact_at: &PieceLaw, w_s: [f64; 2]) -> f64 {
    let sc = train.physical.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    for s in 0..2 {
        let k_b = sc.inputs.mesh_stiffness_n_per_m[s] * sc.b_n_m;
        let w = w_s[s] / k_b; // units k_m b_n
        let (a, b) = (&table.stages[s], &exact_at.stages[s]);
        assert_eq!(a.grid, b.grid);
        for k in 0..a.grid {
            let exact = &b.drive[k * b.drive_count..(k + 1) * b.drive_count];
            let q = exact
                .iter()
                .filter(|p| p[0] > 0.0)
                .map(|p| (w - p[1]) / p[0])
                .fold(f64::INFINITY, f64::min);
            let kept = &a.drive[k * a.drive_count..(k + 1) * a.drive_count];
            let force = kept.iter().fold(0.0f64, |f, p| f.max(p[0] * q + p[1]));
            worst = worst.max((w - force).abs() / w);
        }
    }
    worst
}

#[test]
fn exact_spur_tables_serve_every_torque() {
    // The spur reducer without its synthetic TE: the contact law of
    // unmodified spur gears, at most two segments per phase.
    let d = edited(
        MOTOR,
        "static_te_um = [4.0, 4.0]           # transmission error amplitude (ground gears); overrides quality\nquality = 5                         # ISO 1328-1 grade (ground): used by the rating\n",
        "",
    );
    let t = train_from_design(&d).unwrap();
    let law = t.law.clone().expect("the contact law");
    assert!(law.stages.iter().all(|s| s.max_error == 0.0));
    let load = t.torque.as_ref().unwrap();
    assert!(!load.refits());
    // The table fitted at the lowest torque is the same table, bit for bit.
    let DesignForm::Physical(p) = &d.form else {
        panic!("physical")
    };
    let stages = physical_stages(d.teeth, p).unwrap();
    let laws = gearopt::model::build::design_laws(d.teeth, p, &stages).unwrap();
    let sc = t.physical.as_ref().unwrap();
    let low = piece_law(
        d.teeth,
        &laws,
        sc.inputs.mesh_stiffness_n_per_m,
        sc.b_n_m,
        forces(&t, 60.0),
    )
    .unwrap();
    assert_eq!(low, *law);
    // So every speed shares the design's table; only the loads change.
    let w = omegas(&t, &[15500.0])[0];
    let at = t.at_omega1(w).unwrap();
    assert!(std::sync::Arc::ptr_eq(at.law.as_ref().unwrap(), &law));
    assert!(at.params.f1 < t.params.f1);
    assert_eq!(load.cached_refits(), 0);
}

#[test]
fn inexact_tables_are_refitted_at_each_torque() {
    let d = design("tests/fixtures/torque-curve-helical.toml");
    let t = train_from_design(&d).unwrap();
    let design_law = t.law.clone().unwrap();
    let load = t.torque.as_ref().unwrap();
    assert!(
        load.refits(),
        "{:?}",
        design_law
            .stages
            .iter()
            .map(|s| s.max_error)
            .collect::<Vec<_>>()
    );
    let w = omegas(&t, &[15500.0])[0];
    let torque = t.input_torque_nm_at(w).unwrap();
    // The band's rungs were fitted with the train; this speed's among them.
    let kept = load.cached_refits();
    assert!(kept >= 1, "{kept}");
    let started = std::time::Instant::now();
    let at = t.at_omega1(w).unwrap().into_owned();
    let refit_s = started.elapsed().as_secs_f64();
    assert_eq!(load.cached_refits(), kept);
    // Again at that speed: from the cache.
    let again = t.at_omega1(w).unwrap();
    assert!(std::sync::Arc::ptr_eq(
        again.law.as_ref().unwrap(),
        at.law.as_ref().unwrap()
    ));
    assert_eq!(load.cached_refits(), kept);

    // The refitted table is the table of the constant-torque design at the
    // ladder's rung at or below the torque (same laws: the slice counts
    // fixed at the design's), bit for bit; the loads are this torque's.
    let slices = design_law.slices;
    assert_eq!(slices[0], slices[1], "one slice count for both stages");
    let td = load.design_torque_nm;
    let k = ((td / torque).ln() / REFIT_RATIO.ln() - 1e-9)
        .ceil()
        .max(0.0);
    let rung = (td / REFIT_RATIO.powf(k)).min(torque);
    assert!(
        rung <= torque && rung * REFIT_RATIO > torque,
        "{rung} {torque}"
    );
    let constant_at = |tq: f64| {
        let text = std::fs::read_to_string(path("tests/fixtures/torque-curve-helical.toml"))
            .unwrap()
            .replacen(MOTOR_LOAD, &format!("input_torque_nm = {tq:?}\n"), 1)
            .replacen("slices = \"auto\"", &format!("slices = {}", slices[0]), 1);
        train_from_design(&parse_design(&text, Path::new("c.toml")).unwrap()).unwrap()
    };
    let at_rung = constant_at(rung);
    let constant = constant_at(torque);
    assert_eq!(at.law.as_deref(), at_rung.law.as_deref());
    assert_eq!(at.params, constant.params);
    let settings = fixed(40, 10, 64);
    let a = simulate(&t, w, 0.0, &settings, &[0.0; 6], None).unwrap();
    assert_eq!(a.input_torque_nm, Some(torque));
    // A second speed whose torque falls on the same rung uses the cached table.
    let w2 = omegas(&t, &[15400.0])[0];
    let t2 = t.input_torque_nm_at(w2).unwrap();
    if t2 >= rung {
        let _ = t.at_omega1(w2).unwrap();
        assert_eq!(load.cached_refits(), kept, "torque {t2} on rung {rung}");
    }

    // Why refit: the design table's largest error, the bound of its error
    // at this torque's static approach, exceeds the tolerance there (the
    // error it actually makes at the static approach is printed); the
    // rung's table is exact at the rung's static approach, and its error at
    // this torque's is within its own largest error, a smaller fraction of
    // this larger force.
    let w_s = forces(&t, torque);
    let w_rung = forces(&t, rung);
    let reused = static_error(&t, &design_law, at.law.as_ref().unwrap(), w_s);
    let refit = static_error(
        &t,
        at.law.as_ref().unwrap(),
        at.law.as_ref().unwrap(),
        w_rung,
    );
    let sc = t.physical.as_ref().unwrap();
    let rel = |law: &PieceLaw, w: [f64; 2]| {
        (0..2)
            .map(|s| {
                law.stages[s].max_error * sc.inputs.mesh_stiffness_n_per_m[s] * sc.b_n_m / w[s]
            })
            .fold(0.0, f64::max)
    };
    let served = rel(at.law.as_ref().unwrap(), w_s);
    assert!(
        served <= rel(at.law.as_ref().unwrap(), w_rung) * (1.0 + 1e-12),
        "{served}"
    );
    let widest = design_law
        .stages
        .iter()
        .zip(at.law.as_ref().unwrap().stages.iter())
        .map(|(a, b)| (a.max_error, b.max_error))
        .collect::<Vec<_>>();
    println!(
        "helical fixture at {torque:.2} N m (design 120 N m): static-point force error of the \
         design table {:.3} %, of the refit {:.1e} %; largest table errors (design, refit, units \
         k_m b_n) {widest:?}; table taken in {refit_s:.3} s",
        100.0 * reused,
        100.0 * refit
    );
    assert!(refit < 1e-12, "{refit}");
    let bound = (0..2)
        .map(|s| {
            let sc = t.physical.as_ref().unwrap();
            design_law.stages[s].max_error * sc.inputs.mesh_stiffness_n_per_m[s] * sc.b_n_m / w_s[s]
        })
        .fold(0.0, f64::max);
    println!(
        "error bound of the design table there {:.2} %",
        100.0 * bound
    );
    assert!(
        bound > PIECE_TOL && reused <= bound * (1.0 + 1e-9),
        "{bound} {reused}"
    );
}

#[test]
fn trains_of_one_design_share_their_laws_and_the_precheck_keeps_the_choice() {
    use gearopt::model::build::design_laws;
    use gearopt::model::contact::{law_grid, shared_piece_law, stage_pieces};
    use gearopt::model::pieces::LawKind;
    let d = design("tests/fixtures/torque-curve-helical.toml");
    let (a, b) = (
        train_from_design(&d).unwrap(),
        train_from_design(&d).unwrap(),
    );
    // Built twice, fitted once: the same table.
    assert!(std::sync::Arc::ptr_eq(
        a.law.as_ref().unwrap(),
        b.law.as_ref().unwrap()
    ));
    // Two torques on one rung of the ladder, reached from two trains: one
    // refit (the rung's forces do not depend on the torque it is reached from).
    let w = omegas(&a, &[15500.0, 15400.0]);
    let (ra, rb) = (a.at_omega1(w[0]).unwrap(), b.at_omega1(w[1]).unwrap());
    let td = a.torque.as_ref().unwrap().design_torque_nm;
    let rung = |t: f64| {
        let k = ((td / t).ln() / REFIT_RATIO.ln() - 1e-9).ceil().max(0.0);
        (td / REFIT_RATIO.powf(k)).min(t)
    };
    let (ta, tb) = (
        a.input_torque_nm_at(w[0]).unwrap(),
        b.input_torque_nm_at(w[1]).unwrap(),
    );
    assert_ne!(ta, tb);
    assert!(
        rung(ta) == rung(tb) && rung(ta) < ta.min(tb),
        "{ta} and {tb} N m on one rung below both"
    );
    assert!(std::sync::Arc::ptr_eq(
        ra.law.as_ref().unwrap(),
        rb.law.as_ref().unwrap()
    ));
    // The shared law is the law `piece_law` fits, bit for bit, and its
    // kernel is the one the whole grid's 2 + 1 fit chooses (the pre-check
    // on every 64th phase only shortens the way there).
    let DesignForm::Physical(p) = &d.form else {
        panic!("physical fixture")
    };
    let stages = physical_stages(d.teeth, p).unwrap();
    let laws = design_laws(d.teeth, p, &stages).unwrap();
    let sc = a.physical.as_ref().unwrap();
    let k_m = [stages[0].curve.mean_n_per_m, stages[1].curve.mean_n_per_m];
    for t in [td, td / 2.0, td / 5.0] {
        let w_s = forces(&a, t);
        let fresh = piece_law(d.teeth, &laws, k_m, sc.b_n_m, w_s).unwrap();
        let shared = shared_piece_law(d.teeth, &laws, k_m, sc.b_n_m, w_s).unwrap();
        assert_eq!(&fresh, &*shared);
        let narrow_within = (0..2).all(|s| {
            let n = stage_pieces(
                &laws[s],
                law_grid(d.teeth, s),
                [2, 1],
                w_s[s],
                k_m[s],
                sc.b_n_m,
            )
            .unwrap();
            n.max_error * k_m[s] * sc.b_n_m <= PIECE_TOL * w_s[s].abs()
        });
        let want = if narrow_within {
            LawKind::Pieces21
        } else {
            LawKind::Pieces42
        };
        assert_eq!(fresh.kind(), want, "torque {t} N m");
    }
}

#[test]
fn a_ladder_fits_the_laws_of_one_by_one_and_the_band_finds_its_tables_fitted() {
    use gearopt::model::build::design_laws;
    use gearopt::model::contact::piece_ladder;
    let d = design("tests/fixtures/torque-curve-helical.toml");
    let DesignForm::Physical(p) = &d.form else {
        panic!("physical fixture")
    };
    let train = train_from_design(&d).unwrap();
    let stages = physical_stages(d.teeth, p).unwrap();
    let laws = design_laws(d.teeth, p, &stages).unwrap();
    let sc = train.physical.as_ref().unwrap();
    let k_m = [stages[0].curve.mean_n_per_m, stages[1].curve.mean_n_per_m];
    let td = train.torque.as_ref().unwrap().design_torque_nm;
    // Torques from 20 x the design's down to a fifth (both kernels, checked
    // below), fitted together and one by one.
    let torques = [td * 20.0, td * 4.0, td, td / 1.25, td / 2.0, td / 5.0];
    let w_s: Vec<[f64; 2]> = torques.iter().map(|&t| forces(&train, t)).collect();
    let ladder = piece_ladder(d.teeth, &laws, k_m, sc.b_n_m, &w_s).unwrap();
    let mut kinds = Vec::new();
    for (w, law) in w_s.iter().zip(&ladder) {
        let one = piece_law(d.teeth, &laws, k_m, sc.b_n_m, *w).unwrap();
        assert_eq!(&one, law, "static forces {w:?} N");
        kinds.push(law.kind());
    }
    kinds.dedup();
    assert!(kinds.len() > 1, "both kernels among the torques: {kinds:?}");
    // The train fitted its band's rungs when it was built: no speed of the
    // band refits.
    let load = train.torque.as_ref().unwrap();
    let kept = load.cached_refits();
    assert!(kept >= 2, "{kept} rungs kept");
    let rpm: Vec<f64> = (0..=70).map(|i| 2000.0 + 200.0 * i as f64).collect();
    for w in omegas(&train, &rpm) {
        train.at_omega1(w).unwrap();
    }
    assert_eq!(load.cached_refits(), kept, "a band speed refitted");
}

//! Mesh-order amplitudes of the window (issue 29, docs/model.md section
//! 23): the Fourier coefficients of the sampled signal, periodic in phi_2
//! with the gcd rule's range, refused beyond the step's Nyquist frequency.
//! The closed-form linear limit is in `tests/linear_limit.rs`, lanes
//! against the scalar path in `tests/lanes.rs`.

mod common;

use common::{fixed, max_rel, paper_train};
use gearopt::analysis::response::History;
use gearopt::analysis::simulate;
use gearopt::settings::{SimSettings, Transient};

/// `2 / n |sum_t x_t exp(-i w tau_t)|` over the rows, each term's phase
/// computed afresh: the textbook DFT of the sampled signal at angular
/// frequency `w` (its mean removed).
fn dft_amplitude(taus: &[f64], xs: &[f64], w: f64) -> f64 {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let (mut re, mut im) = (0.0, 0.0);
    for (t, x) in taus.iter().zip(xs) {
        re += (x - mean) * (w * t).cos();
        im -= (x - mean) * (w * t).sin();
    }
    2.0 / n * re.hypot(im)
}

fn with_orders(s: SimSettings, orders: u32) -> SimSettings {
    SimSettings { orders, ..s }
}

#[test]
fn order_amplitudes_are_the_dft_of_the_window_history() {
    // The paper's 40/20 and 40/24 trains near their primary resonance
    // (teeth separate: a nonlinear, harmonic-rich response) and away from
    // it; the mesh force of each stage from the window's history rows.
    for (z2, z3) in [(40, 20), (40, 24)] {
        let t = paper_train(z2, z3, 0.08);
        for (omega1, phi2) in [(0.9, 0.1), (1.5, 0.33)] {
            let s = with_orders(fixed(200, 20, 200), 4);
            let mut h = History::default();
            let r = simulate(&t, omega1, phi2, &s, &[0.0; 6], Some(&mut h)).unwrap();
            assert_eq!(r.orders.len(), 8);
            let taus: Vec<f64> = h.rows.iter().map(|r| r[0]).collect();
            let omega = [omega1, t.omega2(omega1)];
            let mut got = Vec::new();
            let mut want = Vec::new();
            for o in &r.orders {
                let s = o.stage as usize - 1;
                let forces: Vec<f64> = h.rows.iter().map(|r| r[7 + s]).collect();
                got.push(o.force);
                want.push(dft_amplitude(&taus, &forces, o.order as f64 * omega[s]));
            }
            assert!(
                max_rel(&got, &want) < 1e-9,
                "{z2}/{z3} Omega1 {omega1}: {got:?} vs {want:?}"
            );
            // Something to measure: order 1 of both stages is excited.
            assert!(got[0] > 1e-3 && got[4] > 1e-3, "{got:?}");
        }
    }
}

#[test]
fn order_amplitudes_repeat_with_the_phasing_range() {
    // 40/20: Phi_2 = 1/2, so phi_2 and phi_2 + 1/2 are the same gearbox
    // (docs/model.md section 16); 0.1 and 0.3 are not.
    // Both from rest, converged onto their orbit to 1e-11.
    let t = paper_train(40, 20, 0.08);
    let s = SimSettings {
        transient: Transient::Auto,
        transient_tol: 1e-11,
        ..with_orders(fixed(0, 20, 200), 3)
    };
    let levels = |phi2: f64| -> Vec<f64> {
        let r = simulate(&t, 0.9, phi2, &s, &[0.0; 6], None).unwrap();
        r.orders.iter().flat_map(|o| [o.dte, o.force]).collect()
    };
    let (a, b, c) = (levels(0.1), levels(0.6), levels(0.3));
    assert!(max_rel(&a, &b) < 1e-7, "{a:?} vs {b:?}");
    assert!(max_rel(&a, &c) > 1e-2, "{a:?} vs {c:?}");
}

#[test]
fn no_orders_are_measured_unless_asked_and_too_many_are_refused() {
    let t = paper_train(40, 20, 0.08);
    let r = simulate(&t, 0.9, 0.1, &fixed(50, 10, 200), &[0.0; 6], None).unwrap();
    assert!(r.orders.is_empty());
    let json = serde_json::to_string(&r).unwrap();
    assert!(!json.contains("\"orders\""), "{json}");
    // Beyond the largest order, and beyond the step's Nyquist frequency.
    for (orders, n_p, words) in [(13, 200, "0..=12"), (3, 6, "Nyquist")] {
        let e = simulate(
            &t,
            0.9,
            0.1,
            &with_orders(fixed(50, 10, n_p), orders),
            &[0.0; 6],
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("orders") && e.contains(words), "{e}");
    }
    // At the limit of the step: 200 steps per Tp resolve order 99 of stage 1
    // (stage 2 of 40/20 meshes half as often).
    let r = simulate(
        &t,
        0.9,
        0.1,
        &with_orders(fixed(50, 10, 200), 12),
        &[0.0; 6],
        None,
    )
    .unwrap();
    assert_eq!(r.orders.len(), 24);
    assert!(r.orders.iter().all(|o| o.dte.is_finite() && o.force >= 0.0));
}

fn gearopt(args: &[&str]) -> std::process::Output {
    assert_cmd::Command::cargo_bin("gearopt")
        .unwrap()
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// [`gearopt`], which must succeed.
fn ok(args: &[&str]) -> std::process::Output {
    let out = gearopt(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn simulate_reports_orders_in_um_n_and_db() {
    let out = ok(&[
        "simulate",
        "designs/e-axle.toml",
        "--speed-rpm",
        "9000",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let orders = v["orders"].as_array().unwrap();
    assert_eq!(orders.len(), 6);
    // Input orders from the teeth the output names.
    let z: Vec<f64> = v["teeth"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .collect();
    for o in orders {
        let f = |k: &str| o[k].as_f64().unwrap_or_else(|| panic!("{k} in {o}"));
        let (stage, h) = (f("stage"), f("order"));
        let input_order = if stage == 1.0 {
            h * z[0]
        } else {
            h * z[0] * z[2] / z[1]
        };
        assert!((f("input_order") - input_order).abs() < 1e-9, "{o}");
        assert!(
            (f("frequency_hz") - input_order * 9000.0 / 60.0).abs() < 1e-6,
            "{o}"
        );
        assert!(
            (f("dte_db") - 20.0 * f("dte_um").log10()).abs() < 1e-9,
            "{o}"
        );
        assert!(
            (f("force_db") - 20.0 * f("force_n").log10()).abs() < 1e-9,
            "{o}"
        );
        assert!(f("dte_um") > 0.0 && f("force_n") > 0.0, "{o}");
    }
    // um are the dimensionless amplitudes times b_n: one factor for every
    // DTE of both stages.
    let ratio =
        |o: &serde_json::Value, a: &str, b: &str| o[a].as_f64().unwrap() / o[b].as_f64().unwrap();
    let um = ratio(&orders[0], "dte_um", "dte");
    assert!(
        orders
            .iter()
            .all(|o| (ratio(o, "dte_um", "dte") / um - 1.0).abs() < 1e-12)
    );
    let out = ok(&[
        "simulate",
        "designs/e-axle.toml",
        "--speed-rpm",
        "9000",
        "--json",
        "--orders",
        "0",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v.get("orders").is_none(), "{v}");
    // Bad input: exit 2 naming the flag's field and the range.
    let out = gearopt(&["simulate", "--orders", "13"]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("orders") && e.contains("0..=12"), "{e}");
}

#[test]
fn csv_outputs_of_a_physical_design_carry_um_and_n() {
    // simulate --csv: the time history also in s, um and N.
    let out = ok(&[
        "simulate",
        "designs/e-axle.toml",
        "--speed-rpm",
        "9000",
        "--csv",
        "-",
        "--measure-periods",
        "61",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut want: Vec<&str> = gearopt::analysis::response::History::COLUMNS.to_vec();
    want.extend([
        "time_s",
        "dte1_um",
        "dte2_um",
        "mesh_force1_n",
        "mesh_force2_n",
    ]);
    assert_eq!(header, want);
    assert_eq!(&header[9..11], ["dte1", "dte2"]);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 1000);
    let col = |r: &[f64], name: &str| r[header.iter().position(|h| *h == name).unwrap()];
    let first = &rows[0];
    for r in &rows {
        // One scale per quantity: tau / w_n, b_n, k_m b_n.
        for (a, b) in [("time_s", "tau"), ("dte1_um", "dte1"), ("dte2_um", "dte2")] {
            let (k0, k) = (col(first, a) / col(first, b), col(r, a) / col(r, b));
            assert!((k / k0 - 1.0).abs() < 1e-9, "{a}/{b}");
        }
        for (a, b) in [
            ("mesh_force1_n", "mesh_force1"),
            ("mesh_force2_n", "mesh_force2"),
        ] {
            let (k0, k) = (col(first, a) / col(first, b), col(r, a) / col(r, b));
            assert!((k / k0 - 1.0).abs() < 1e-9, "{a}/{b}");
        }
    }
    // sweep.csv: the physical columns and the order levels, as many cells
    // as the header names; the dynamic factor at least about 1.
    let dir = tempfile::tempdir().unwrap();
    ok(&[
        "sweep",
        "designs/e-axle.toml",
        "--speed-rpm",
        "4000:12000:4000",
        "--quiet",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for name in [
        "dte1_rms_um",
        "dynamic_mesh_force2_rms_n",
        "dynamic_factor1",
        "stage1_order1_force_db_re_1n",
        "stage2_order3_dte_um",
    ] {
        assert!(header.contains(&name), "{name} in {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(r.len(), header.len());
        let kv: f64 = r[header.iter().position(|h| *h == "dynamic_factor1").unwrap()]
            .parse()
            .unwrap();
        assert!(kv > 0.99 && kv < 3.0, "{kv}");
    }
    assert!(dir.path().join("sweep_orders_force.svg").exists());
    assert!(dir.path().join("sweep_orders_dte.svg").exists());
}

//! Shared fixtures for the integration tests.
#![allow(dead_code)]

use gearopt::model::GearTrain;

/// The paper's dimensionless design (designs/paper-40-20.toml) with
/// intermediate teeth z2/z3.
pub fn paper_train(z2: u32, z3: u32, zeta: f64) -> GearTrain {
    GearTrain::paper(z2, z3, zeta)
}

/// Largest relative difference `|x - y| / max(|x|, |y|)` between two
/// arrays of the same length (panics with both lengths otherwise). A NaN or
/// infinite entry on either side gives infinity, so every `max_rel(..) < tol`
/// assertion fails on it; two zeros differ by 0.
pub fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(
        a.len(),
        b.len(),
        "max_rel: compared slices differ in length ({} against {})",
        a.len(),
        b.len()
    );
    let mut worst: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        if !(x.is_finite() && y.is_finite()) {
            return f64::INFINITY;
        }
        worst = worst.max((x - y).abs() / x.abs().max(y.abs()).max(1e-300));
    }
    worst
}

/// Static equilibrium `[q1, q2, q3, 0, 0, 0]` of a train with both meshes in
/// contact, constant stiffness and no transmission error.
pub fn static_state(train: &GearTrain) -> [f64; 6] {
    use nalgebra::{Matrix3, Vector3};
    let c = train.coefficients();
    let p = &train.params;
    let b2 = c.backlash[1];
    let k = Matrix3::new(
        c.k11, 0.0, -c.k13, 0.0, c.k22, -c.k23, -c.k31, -c.k32, c.k33,
    );
    let f0 = Vector3::new(p.f1 + c.k11, p.f2 + c.k22 * b2, -c.k31 - c.k32 * b2);
    let q = k.lu().solve(&f0).unwrap();
    [q[0], q[1], q[2], 0.0, 0.0, 0.0]
}

/// Settings with a fixed transient of `transient_tp`, a window of
/// `measure_tp` and `n_p` steps per mesh period `Tp`.
pub fn fixed(transient_tp: u32, measure_tp: u32, n_p: u32) -> gearopt::settings::SimSettings {
    use gearopt::settings::{SimSettings, StepsPerPeriod, Transient};
    SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(n_p),
        transient: Transient::Fixed(transient_tp),
        measure_periods: measure_tp,
        ..SimSettings::default()
    }
}

/// `gearopt ARGS --json --quiet` through the built binary, which must
/// succeed (else the test fails with its stderr): the JSON it printed.
pub fn gearopt_json(args: &[&str]) -> serde_json::Value {
    serde_json::from_slice(&gearopt_json_bytes(args, &[])).unwrap()
}

/// stdout of `gearopt ARGS --json --quiet` with the environment variables
/// `envs` set, which must succeed (else the test fails with its stderr).
/// It runs in a fresh temporary folder, where a command without `--out`
/// writes its default outputs (`gearopt-out/`), never the working tree;
/// file arguments must be absolute.
pub fn gearopt_json_bytes(args: &[&str], envs: &[(&str, &str)]) -> Vec<u8> {
    let cwd = tempfile::tempdir().unwrap();
    let out = assert_cmd::Command::cargo_bin("gearopt")
        .unwrap()
        .current_dir(cwd.path())
        .envs(envs.iter().copied())
        .args(args)
        .args(["--json", "--quiet"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// The mesh-order columns `gearopt sweep` adds to `sweep.csv` of a
/// dimensionless design with `--orders n`, each starting with a comma.
pub fn order_header(n: u32) -> String {
    let mut s = String::new();
    for stage in 1..=2 {
        for h in 1..=n {
            s += &format!(",stage{stage}_order{h}_dte_bn,stage{stage}_order{h}_force_kmbn");
        }
    }
    s
}

/// The cells of [`order_header`] of one point, each starting with a comma.
pub fn order_cells(p: &gearopt::analysis::sweep::SweepPoint, n: u32) -> String {
    let mut s = String::new();
    for stage in 1..=2u8 {
        for h in 1..=n {
            let o = p
                .orders
                .iter()
                .find(|o| o.stage == stage && o.order == h)
                .expect("every measured order");
            s += &format!(",{},{}", o.dte, o.force);
        }
    }
    s
}

//! The advisor's band objective with steady states found as periodic orbits
//! (issue 11, item 5; `gearopt::design::steady`): agreement with the
//! integration, the fallback where no stable orbit exists, the automatic
//! choice, determinism, and the measured speed-up (printed, not asserted).

use gearopt::analysis::simulate;
use gearopt::analysis::sweep::{Sweep, phasing_grid, sweep};
use gearopt::design::objective::{BandEval, BandObjective};
use gearopt::design::steady::{
    Rejection, Source, auto_uses_orbits, mean_transient_periods, sweep_orbits, try_orbit,
};
use gearopt::input::{Design, DesignOverride, SteadyState, load_design_with};
use gearopt::model::GearTrain;
use gearopt::model::build::{settings_from, train_from_design};
use std::path::Path;
use std::time::Instant;

fn design(path: &str, sets: &[&str]) -> (Design, GearTrain) {
    let sets: Vec<DesignOverride> = sets
        .iter()
        .map(|s| DesignOverride::parse(s).unwrap())
        .collect();
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    let d = load_design_with(&p, &sets).unwrap();
    let t = train_from_design(&d).unwrap();
    (d, t)
}

/// The design's objective on `n` speeds over its band.
fn objective(d: &Design, t: &GearTrain, n: usize) -> BandObjective {
    let (band, _) = gearopt::design::check::band_of(d, t).unwrap();
    BandObjective::uniform(
        band,
        n,
        d.advisor.weights,
        d.advisor.directions,
        settings_from(&d.numerics),
    )
    .unwrap()
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t0 = Instant::now();
    let v = f();
    (v, t0.elapsed().as_secs_f64())
}

/// The paper's Table 2 train with a tenth of its shaft damping: every mesh
/// stays in contact, the slowest mode decays by 1e-6 only after 340 system
/// periods on average over the band (the cap is 1500).
const LIGHT: (&str, &[&str]) = ("designs/paper-table2.toml", &["shaft.damping_ratio=0.001"]);

#[test]
fn orbit_objective_agrees_with_the_integration_on_a_lightly_damped_design() {
    let (d, t) = design(LIGHT.0, LIGHT.1);
    let base = objective(&d, &t, 9);
    let phis = phasing_grid(&t, 4);
    let y0 = d.initial_state;
    let integ = base.clone().with_steady_state(SteadyState::Integrate, &t);
    let shoot = base.clone().with_steady_state(SteadyState::Shooting, &t);
    assert_eq!(shoot.steady_state, SteadyState::Shooting);
    let (a, ti) = timed(|| integ.eval_many(&t, &phis, &y0, &|_| {}).unwrap());
    let (b, ts) = timed(|| shoot.eval_many(&t, &phis, &y0, &|_| {}).unwrap());
    let points: usize = b.iter().map(|e| e.points().count()).sum();
    let orbits: usize = b.iter().map(|e| e.count(Source::Orbit)).sum();
    let mut worst_j: f64 = 0.0;
    let mut worst_point: f64 = 0.0;
    for (ea, eb) in a.iter().zip(&b) {
        assert_eq!(ea.phi2, eb.phi2);
        assert_eq!(ea.count(Source::Integration), ea.points().count());
        let dj = (ea.value - eb.value).abs() / ea.value;
        worst_j = worst_j.max(dj);
        for (pa, pb) in ea.points().zip(eb.points()) {
            assert_eq!(pa.omega1, pb.omega1);
            assert!(pa.converged && pb.converged);
            let dv = (pa.value - pb.value).abs() / pa.value;
            worst_point = worst_point.max(dv);
            for s in 0..2 {
                let df = (pa.dynamic_factor()[s] - pb.dynamic_factor()[s]).abs();
                assert!(df < 1e-4 * pa.dynamic_factor()[s], "{pa:?}\n{pb:?}");
            }
        }
        // The objective's own tolerance is 0.5 % (objective_tol_pct); the
        // two agree to the transient's tolerance.
        assert!(
            dj < 1e-5,
            "phi2 {}: J {} vs {}",
            ea.phi2,
            ea.value,
            eb.value
        );
    }
    println!(
        "lightly damped Table 2 train, 9 speeds x 2 branches x 4 phasings: integration {ti:.3} s, \
         orbits {ts:.3} s (speed-up {:.2}); {orbits} of {points} points orbits; largest \
         difference of J {worst_j:.2e}, of a point {worst_point:.2e}",
        ti / ts
    );
    assert!(orbits * 10 >= points * 9, "{orbits} orbits of {points}");
}

#[test]
fn a_quasi_periodic_point_falls_back_to_the_integration() {
    // The spur reducer between its two Neimark-Sacker points near 8200 rpm
    // (tests/orbits.rs): the 1T orbit exists but is unstable, the response
    // is quasi-periodic.
    let (d, t) = design("designs/spur-reducer.toml", &[]);
    let w = t.physical.as_ref().unwrap().omega1_from_rpm(8200.0);
    let o = objective(&d, &t, 2);
    let s = o.settings;
    let on_torus = simulate(&t, w, 0.0, &s, &d.initial_state, None).unwrap();
    assert!(!on_torus.transient.converged);
    let y = on_torus.final_state;
    let why = try_orbit(&t, w, 0.0, &s, &y, 1).unwrap_err();
    assert!(
        matches!(why, Rejection::Unstable | Rejection::NotConverged),
        "{why:?}"
    );
    // The objective's sweep: the first point falls back to the very
    // integration (bit for bit), the next one is not even tried.
    let omegas = [w, w * 1.001];
    let (pts, src) = sweep_orbits(&t, &omegas, &[0.0], Sweep::Up, &s, &y, &|_| {}).unwrap();
    assert_eq!(src, vec![Source::Fallback, Source::Skipped]);
    let plain = sweep(&t, &omegas, &[0.0], Sweep::Up, &s, &y, &|_| {}).unwrap();
    assert_eq!(pts, plain);
}

#[test]
fn a_chaotic_objective_falls_back_point_by_point() {
    // The paper's chaos design (zeta = 0.02, e = 0.3) over a band with
    // chaotic and periodic stretches: every point is either an orbit or
    // integrated, the integrated ones exactly as the integration would from
    // the same start.
    let (d, t) = design(
        "designs/paper-40-20.toml",
        &["dimensionless.zeta=0.02", "operating.omega1=[1.3,1.9]"],
    );
    let o = objective(&d, &t, 7).with_steady_state(SteadyState::Shooting, &t);
    let e = o.eval(&t, 0.0, &d.initial_state, &|_| {}).unwrap();
    let fallback = e.count(Source::Fallback) + e.count(Source::Skipped);
    println!(
        "zeta 0.02, Omega1 1.3-1.9: {} orbits, {} fallbacks, {} skipped, {} unconverged",
        e.count(Source::Orbit),
        e.count(Source::Fallback),
        e.count(Source::Skipped),
        e.unconverged()
    );
    assert!(fallback > 0, "no fallback taken");
    assert!(e.unconverged() > 0, "no aperiodic point in the band");
    // Only integrated points can be unconverged.
    for p in e.points() {
        assert!(p.converged || p.source != Source::Orbit, "{p:?}");
    }
}

#[test]
fn orbit_objective_does_not_depend_on_the_thread_count() {
    let (d, t) = design(LIGHT.0, LIGHT.1);
    let o = objective(&d, &t, 5).with_steady_state(SteadyState::Shooting, &t);
    let phis = phasing_grid(&t, 5);
    let run = |threads: usize| -> Vec<BandEval> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| o.eval_many(&t, &phis, &d.initial_state, &|_| {}).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    // One phasing alone is the same as within the group.
    let single = o.eval(&t, phis[3], &d.initial_state, &|_| {}).unwrap();
    assert_eq!(single, one[3]);
}

#[test]
fn auto_shoots_only_for_lightly_damped_designs() {
    for (path, sets, want) in [
        ("designs/spur-reducer.toml", &[][..], false),
        ("designs/paper-table2.toml", &[], false),
        ("designs/paper-40-20.toml", &[], false),
        ("designs/paper-table3-40-20.toml", &[], false),
        (LIGHT.0, LIGHT.1, false),
        (
            "designs/paper-table2.toml",
            &[
                "shaft.damping_ratio=0.001",
                "mesh.damping_ratio=[0.03,0.03]",
            ],
            true,
        ),
        (
            "designs/spur-reducer.toml",
            &[
                "shaft.damping_ratio=0.001",
                "mesh.damping_ratio=[0.03,0.03]",
            ],
            true,
        ),
        ("designs/paper-20-20.toml", &[], true),
        // A fixed transient defines the objective by its length: no orbits.
        (
            "designs/paper-20-20.toml",
            &["numerics.transient_periods=3000"],
            false,
        ),
    ] {
        let (d, t) = design(path, sets);
        let o = objective(&d, &t, 5);
        let n = mean_transient_periods(&t, o.band(), &o.settings);
        assert_eq!(
            auto_uses_orbits(&t, o.band(), &o.settings),
            want,
            "{path} {sets:?}: {n} system periods"
        );
        let resolved = o.with_steady_state(SteadyState::Auto, &t);
        let json = serde_json::to_value(&resolved).unwrap();
        if want {
            assert_eq!(resolved.steady_state, SteadyState::Shooting);
            assert_eq!(json["steady_state"], "shooting");
        } else {
            // An objective that integrates serialises as before.
            assert_eq!(resolved.steady_state, SteadyState::Integrate);
            assert!(json.get("steady_state").is_none(), "{json}");
        }
    }
}

#[test]
fn steady_state_setting_is_checked() {
    let (d, _) = design(
        "designs/paper-40-20.toml",
        &["advisor.steady_state=\"shooting\""],
    );
    assert_eq!(d.advisor.steady_state, SteadyState::Shooting);
    let (d, _) = design("designs/paper-40-20.toml", &[]);
    assert_eq!(d.advisor.steady_state, SteadyState::Auto);
    let sets = [DesignOverride::parse("advisor.steady_state=guess").unwrap()];
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/paper-40-20.toml");
    let e = load_design_with(&p, &sets).unwrap_err().to_string();
    assert!(
        e.contains("advisor.steady_state") && e.contains("shooting"),
        "{e}"
    );
}

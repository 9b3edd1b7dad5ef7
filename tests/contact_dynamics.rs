//! The slice contact law in the dynamics (issue 26): every integrator path
//! uses the same law (lanes bit-identical to the scalar path, the orbit
//! flow's field equal to the reference path's), the spur unmodified law
//! reproduces the smooth model of the paper, and the gcd rule holds with
//! helical, modified stages.

use gearopt::analysis::lanes::{Isa, simulate_lanes};
use gearopt::analysis::response::{Reference, Windows, simulate_reference};
use gearopt::analysis::{Response, simulate};
use gearopt::input::{Design, DesignForm, load_design, parse_design};
use gearopt::model::GearTrain;
use gearopt::model::build::train_from_design;
use gearopt::model::pieces::LawKind;
use gearopt::settings::{SimSettings, StepsPerPeriod, Transient};
use std::path::Path;

fn design(rel: &str) -> Design {
    load_design(&Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

/// The spur reducer with `edit` applied to its text.
fn ev(edit: impl Fn(String) -> String) -> Design {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml"),
    )
    .unwrap();
    parse_design(&edit(text), Path::new("ev.toml")).unwrap()
}

/// The spur reducer without its synthetic transmission error and grade: the
/// contact law of unmodified spur gears.
fn ev_contact() -> Design {
    ev(|t| {
        t.lines()
            .filter(|l| !l.starts_with("static_te_um") && !l.starts_with("quality"))
            .collect::<Vec<_>>()
            .join("\n")
    })
}

fn helical() -> GearTrain {
    train_from_design(&design("tests/fixtures/helical-relief.toml")).unwrap()
}

fn fixed(transient_tp: u32, measure_tp: u32, n_p: u32) -> SimSettings {
    SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(n_p),
        transient: Transient::Fixed(transient_tp),
        measure_periods: measure_tp,
        ..SimSettings::default()
    }
}

fn bits(r: &gearopt::Result<Response>) -> String {
    match r {
        Ok(r) => {
            let b: Vec<u64> = r
                .rms
                .to_array()
                .iter()
                .chain(&r.final_state)
                .chain(&r.mesh_force_max)
                .chain(&r.mesh_force_std_dev)
                .chain(r.poincare.iter().flatten())
                .map(|v| v.to_bits())
                .collect();
            format!("{b:?}")
        }
        Err(e) => format!("error {e}"),
    }
}

#[test]
fn the_shipped_helical_fixture_runs_on_the_contact_law() {
    let t = helical();
    assert!(t.law.is_some());
    assert_ne!(t.law_kind(), LawKind::Smooth);
    let spur = train_from_design(&ev_contact()).unwrap();
    // Unmodified spur, one slice: at most two pairs per flank, exact in the
    // narrow kernel.
    assert_eq!(spur.law_kind(), LawKind::Pieces21);
    let law = spur.law.as_ref().unwrap();
    assert!(
        law.stages.iter().all(|s| s.max_error < 1e-12),
        "{:?}",
        law.stages.iter().map(|s| s.max_error).collect::<Vec<_>>()
    );
    // A design with a synthetic error keeps the smooth law.
    assert_eq!(
        train_from_design(&ev(|t| t)).unwrap().law_kind(),
        LawKind::Smooth
    );
}

/// Lanes (every width and instruction set of this CPU) give the scalar
/// path's bits on the contact law, spur and helical.
#[test]
fn lanes_equal_the_scalar_path_on_the_contact_law() {
    let s = SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(240),
        transient: Transient::Fixed(20),
        measure_periods: 6,
        ..SimSettings::default()
    };
    for train in [helical(), train_from_design(&ev_contact()).unwrap()] {
        let w = train.physical.as_ref().unwrap().omega1_from_rpm(11_000.0);
        let phis = [0.0, 0.13, 0.37, 0.5, 0.61, 0.8, 0.93];
        let y0s = vec![[1.5, 1.5, 0.5, 0.0, 0.0, 0.0]; phis.len()];
        let want: Vec<String> = phis
            .iter()
            .zip(&y0s)
            .map(|(&p, y)| bits(&simulate(&train, w, p, &s, y, None)))
            .collect();
        for isa in Isa::supported() {
            let got = simulate_lanes::<8>(&train, w, &phis, &s, &y0s, isa).unwrap();
            for (k, g) in got.iter().enumerate() {
                assert_eq!(bits(g), want[k], "{} {isa:?} lane {k}", train.name);
            }
            let got = simulate_lanes::<4>(&train, w, &phis[..3], &s, &y0s[..3], isa).unwrap();
            for (k, g) in got.iter().enumerate() {
                assert_eq!(bits(g), want[k], "{} {isa:?} 4 lanes {k}", train.name);
            }
        }
    }
}

/// The reference path (the generic RK4 through `System`, no tables) takes
/// the same pieces: the same RMS to rounding.
#[test]
fn the_reference_path_takes_the_same_law() {
    let t = helical();
    let w = t.physical.as_ref().unwrap().omega1_from_rpm(9_000.0);
    let y0 = [1.5, 1.5, 0.5, 0.0, 0.0, 0.0];
    let s = fixed(30, 10, 240);
    let fast = simulate(&t, w, 0.2, &s, &y0, None).unwrap();
    let windows = Windows {
        n_p: 240,
        transient_tp: 30,
        measure_tp: 10,
    };
    let slow = simulate_reference(&t, w, 0.2, windows, &y0, Reference::Rk4).unwrap();
    for (a, b) in fast.rms.to_array().iter().zip(&slow) {
        assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-12), "{a} vs {b}");
    }
}

/// The gcd rule with helical stages and modifications on both stages
/// (docs/model.md section 16): a run at phi2 started k Tp earlier is the
/// image of the run at phi2 + k z3 / z2, to the bit on the law's grid.
#[test]
fn the_phasing_periodicity_holds_with_the_contact_law() {
    let t = helical();
    let w = t.physical.as_ref().unwrap().omega1_from_rpm(10_000.0);
    let y0 = [1.5, 1.5, 0.5, 0.0, 0.0, 0.0];
    let base = fixed(40, 8, 240);
    let range = t.phasing().phasing_range;
    // teeth 25/40/20/32: Phi_2 = 20 / 40 = 0.5; one Tp shifts phi2 by z3 / z2.
    let (z2, z3) = (t.teeth[1] as f64, t.teeth[2] as f64);
    for phi in [0.05, 0.21] {
        let a = simulate(&t, w, phi, &base, &y0, None).unwrap();
        let shifted = ((phi + z3 / z2) % 1.0 + 1.0) % 1.0;
        let early = SimSettings {
            start_offset_tp: 1,
            ..base
        };
        let b = simulate(&t, w, phi, &early, &y0, None).unwrap();
        let c = simulate(&t, w, shifted, &base, &y0, None).unwrap();
        // The shifted start of the same phasing is the run at phi2 + z3/z2.
        assert_eq!(bits(&Ok(b)), bits(&Ok(c.clone())), "phi2 {phi}");
        // And once steady, phi2 and phi2 + Phi_2 give the same RMS.
        let long = fixed(400, 8, 240);
        let p = simulate(&t, w, phi, &long, &y0, None).unwrap();
        let q = simulate(&t, w, (phi + range) % 1.0, &long, &y0, None).unwrap();
        for (x, y) in p.rms.to_array().iter().zip(&q.rms.to_array()) {
            assert!((x - y).abs() <= 1e-6 * x.abs(), "{x} vs {y}");
        }
        let _ = a;
    }
}

/// Spur, unmodified, one slice: the contact law is `k(psi) f(u)` of the
/// potential-energy curve, exactly the smooth model's stiffness without
/// its Fourier truncation. Over the spur reducer's band the RMS of the
/// velocities agree with the smooth model (static TE 0) to within the
/// truncation's own effect: the Fourier result moves towards the contact
/// law's when its harmonics are doubled, and both agree to 0.5 %.
#[test]
fn unmodified_spur_contact_law_is_the_smooth_model_without_truncation() {
    let contact = train_from_design(&ev_contact()).unwrap();
    let smooth_design = |h: usize| {
        let mut d = ev(|t| t.replace("static_te_um = [4.0, 4.0]", "static_te_um = [0.0, 0.0]"));
        if let DesignForm::Physical(p) = &mut d.form {
            p.stiffness = gearopt::input::StiffnessSpec::PotentialEnergy {
                harmonics: gearopt::input::Harmonics::Fixed(h),
                samples: 8 * h,
            };
        }
        train_from_design(&d).unwrap()
    };
    let (s1, s2) = (smooth_design(60), smooth_design(240));
    let p = contact.physical.as_ref().unwrap();
    let s = SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(600),
        ..SimSettings::default()
    };
    let y0 = [1.5, 1.5, 0.5, 0.0, 0.0, 0.0];
    let (mut d1, mut d2) = (0.0f64, 0.0f64);
    for rpm in [3000.0, 6000.0, 9000.0, 12000.0, 15000.0] {
        let w = p.omega1_from_rpm(rpm);
        let c = simulate(&contact, w, 0.0, &s, &y0, None)
            .unwrap()
            .rms
            .to_array();
        let a = simulate(&s1, w, 0.0, &s, &y0, None).unwrap().rms.to_array();
        let b = simulate(&s2, w, 0.0, &s, &y0, None).unwrap().rms.to_array();
        for k in 3..5 {
            let (e1, e2) = ((a[k] / c[k] - 1.0).abs(), (b[k] / c[k] - 1.0).abs());
            d1 = d1.max(e1);
            d2 = d2.max(e2);
            assert!(
                e2 < 5e-3,
                "{rpm} rpm, state {k}: {} vs contact {}",
                b[k],
                c[k]
            );
        }
    }
    eprintln!(
        "largest relative RMS difference to the contact law: S = 60 {d1:.2e}, S = 240 {d2:.2e}"
    );
    assert!(
        d2 < d1,
        "doubling the harmonics did not move towards the law: {d1} -> {d2}"
    );
}

/// Slice-count convergence in the dynamics (issue 26): the automatic count
/// of the helical, relieved fixture, doubled, moves the RMS of the mesh
/// velocities and the dynamic mesh forces by less than 0.5 % across its
/// band.
#[test]
fn doubling_the_automatic_slices_leaves_the_dynamics_within_half_a_percent() {
    let d = design("tests/fixtures/helical-relief.toml");
    let t = train_from_design(&d).unwrap();
    let n = t.law.as_ref().unwrap().slices;
    let t2 = train_from_design(&gearopt::model::build::with_slices(
        &d,
        2 * n[0].max(n[1]) as u32,
    ))
    .unwrap();
    let s = SimSettings::default();
    let y0 = [1.5, 1.5, 0.5, 0.0, 0.0, 0.0];
    let p = t.physical.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    for rpm in [3000.0, 7500.0, 11000.0, 15000.0] {
        let w = p.omega1_from_rpm(rpm);
        let a = simulate(&t, w, 0.1, &s, &y0, None).unwrap();
        let b = simulate(&t2, w, 0.1, &s, &y0, None).unwrap();
        for (x, y) in [
            (a.rms.dq1, b.rms.dq1),
            (a.rms.dq2, b.rms.dq2),
            (a.mesh_force_std_dev[0], b.mesh_force_std_dev[0]),
            (a.mesh_force_std_dev[1], b.mesh_force_std_dev[1]),
        ] {
            let rel = (x / y - 1.0).abs();
            worst = worst.max(rel);
            assert!(
                rel < 5e-3,
                "{rpm} rpm: {x} with {n:?} slices vs {y} with twice as many"
            );
        }
    }
    eprintln!("slices {n:?} -> doubled: largest change {worst:.2e}");
}

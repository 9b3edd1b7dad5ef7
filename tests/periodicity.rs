//! The gcd rule as an invariant of the dynamics (docs/model.md section 8).

mod common;

use common::{max_rel, paper_train};
use gearopt::analysis::simulate;
use gearopt::phasing::PhasingRule;
use gearopt::settings::{SimSettings, Transient};

/// The k >= 1 with `-k z3 = gcd (mod z2)`: a run at phi2 started k Tp late is
/// the image of a run at phi2 + Phi_2 started at 0.
fn shift_for_one_range(z2: u32, z3: u32) -> u64 {
    let rule = PhasingRule::new(z2, z3);
    let g = (rule.phasing_range * z2 as f64).round() as u64;
    (1..=z2 as u64)
        .find(|k| (k * z3 as u64 + g).is_multiple_of(z2 as u64))
        .unwrap()
}

#[test]
fn shifted_start_is_exact_image() {
    for (z2, z3) in [(40, 20), (40, 24)] {
        let train = paper_train(z2, z3, 0.08);
        let range = train.phasing().phasing_range;
        let k = shift_for_one_range(z2, z3);
        // A short transient on purpose: the identity holds before steady state.
        let base = SimSettings {
            transient: Transient::Fixed(20),
            measure_periods: 20,
            ..Default::default()
        };
        for (omega1, phi2) in [(0.5, 0.03), (0.9, 0.11), (1.5, 0.07)] {
            let a = simulate(&train, omega1, phi2 + range, &base, &[0.0; 6], None).unwrap();
            let late = SimSettings {
                start_offset_tp: k,
                ..base
            };
            let b = simulate(&train, omega1, phi2, &late, &[0.0; 6], None).unwrap();
            let d = max_rel(&a.rms.to_array(), &b.rms.to_array());
            assert!(d < 1e-11, "{z2}/{z3} at ({omega1}, {phi2}): rel diff {d:e}");
        }
    }
}

#[test]
fn plain_periodicity_after_transient_and_half_shift_differs() {
    for (z2, z3) in [(40, 20), (40, 24)] {
        // zeta = 0.08 everywhere; Omega1 = 0.5 is a periodic, well-damped point.
        let train = paper_train(z2, z3, 0.08);
        let range = train.phasing().phasing_range;
        let s = SimSettings {
            transient: Transient::Auto,
            transient_tol: 1e-9,
            measure_periods: 40,
            ..Default::default()
        };
        let phi = 0.2 * range;
        let a = simulate(&train, 0.5, phi, &s, &[0.0; 6], None).unwrap();
        let b = simulate(&train, 0.5, phi + range, &s, &[0.0; 6], None).unwrap();
        let c = simulate(&train, 0.5, phi + 0.5 * range, &s, &[0.0; 6], None).unwrap();
        assert!(
            a.transient.converged && b.transient.converged,
            "{:?}",
            a.transient
        );
        let same = max_rel(&a.rms.to_array(), &b.rms.to_array());
        assert!(
            same < 1e-6,
            "{z2}/{z3}: one range apart differs by {same:e}"
        );
        let differ = max_rel(&a.rms.to_array(), &c.rms.to_array());
        assert!(
            differ > 1e-3,
            "{z2}/{z3}: half range apart differs only by {differ:e}"
        );
    }
}

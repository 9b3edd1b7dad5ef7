//! Property tests: the gcd periodicity for arbitrary intermediate teeth, and
//! the fourth-order convergence of RK4 in the smooth (no separation) regime.

mod common;

use common::{max_rel, paper_train, static_state};
use gearopt::analysis::simulate;
use gearopt::phasing::{PhasingRule, gcd};
use gearopt::settings::{SimSettings, StepsPerPeriod, Transient};
use gearopt::stiffness::FourierShape;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

proptest! {
    // A fixed seed keeps CI deterministic; 64 cases per property.
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: RngSeed::Fixed(0x6ea7_0b70), failure_persistence: None, ..ProptestConfig::default() })]

    /// A run at phi2 + Phi_2 is the image of a run at phi2 started k Tp late,
    /// with -k z3 = gcd(z2, z3) (mod z2), for any teeth (docs/model.md section 8).
    /// The two runs see stiffness tables that differ by rounding only; the
    /// check is on well-damped, non-chaotic points, where rounding does not
    /// grow (at chaotic points it grows with the Lyapunov exponent, over up
    /// to 2 x 59 Tp here).
    #[test]
    fn shifted_start_identity(z2 in 10u32..60, z3 in 10u32..60, phi in 0.0f64..1.0, omega1 in 0.3f64..1.2) {
        let train = paper_train(z2, z3, 0.15);
        let rule = PhasingRule::new(z2, z3);
        let g = gcd(z2 as u64, z3 as u64);
        let k = (1..=z2 as u64).find(|k| (k * z3 as u64 + g).is_multiple_of(z2 as u64)).unwrap();
        let phi2 = phi * (1.0 - rule.phasing_range);
        let base = SimSettings { transient: Transient::Fixed(4), measure_periods: 4, ..Default::default() };
        let a = simulate(&train, omega1, (phi2 + rule.phasing_range) % 1.0, &base, &[0.0; 6], None).unwrap();
        let late = SimSettings { start_offset_tp: k, ..base };
        let b = simulate(&train, omega1, phi2, &late, &[0.0; 6], None).unwrap();
        let d = max_rel(&a.rms.to_array(), &b.rms.to_array());
        prop_assert!(d < 1e-10, "{z2}/{z3} phi2 {phi2} Omega1 {omega1}: {d:e}");
    }

    /// Halving the step divides the error of the state after 20 Tp by ~16.
    #[test]
    fn rk4_is_fourth_order_when_smooth(omega1 in 0.3f64..1.6, phi2 in 0.0f64..1.0) {
        let mut train = paper_train(40, 20, 0.08);
        // A heavy load and a mild stiffness ripple keep both meshes in contact,
        // so f(q) = q - 1 is smooth (still time-varying: 7 harmonics).
        train.shapes = [
            FourierShape::rectangular(1.64, 1.05, 7).unwrap(),
            FourierShape::rectangular(1.59, 1.05, 7).unwrap(),
        ];
        train.params.f1 = 3.0;
        train.params.f2 = 3.0;
        let y0 = static_state(&train);
        let end = |n: u32| {
            let s = SimSettings {
                steps_per_period: StepsPerPeriod::Fixed(n),
                transient: Transient::Fixed(10),
                measure_periods: 10,
                ..Default::default()
            };
            let r = simulate(&train, omega1, phi2, &s, &y0, None).unwrap();
            prop_assert_eq!(r.separation_fraction, [0.0, 0.0]);
            Ok(r.final_state)
        };
        let reference = end(3200)?;
        let err = |n| -> Result<f64, TestCaseError> {
            let y = end(n)?;
            Ok(y.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max))
        };
        let (e1, e2) = (err(100)?, err(200)?);
        let order = (e1 / e2).log2();
        prop_assert!((3.6..4.4).contains(&order), "Omega1 {omega1}: observed order {order} ({e1:e}, {e2:e})");
    }
}

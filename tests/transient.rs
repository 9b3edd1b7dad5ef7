//! The automatic transient (docs/model.md sections 10 and 15) reaches steady state where
//! the paper's fixed 150 Tp does not.

mod common;

use common::{max_rel, paper_train};
use gearopt::analysis::{Period, simulate};
use gearopt::settings::{SimSettings, Transient};

#[test]
fn auto_transient_reaches_steady_state_where_150_tp_does_not() {
    let train = paper_train(40, 20, 0.08);
    for omega1 in [0.9, 1.5] {
        let run = |t| {
            let s = SimSettings {
                transient: t,
                ..Default::default()
            };
            simulate(&train, omega1, 0.1, &s, &[0.0; 6], None).unwrap()
        };
        let reference = run(Transient::Fixed(3000));
        let fixed = run(Transient::Fixed(150));
        let auto = run(Transient::Auto);
        // The lightly damped shaft mode (sigma ~ 4e-3 per unit tau) is still
        // ringing after 150 Tp: percent-level error and no period found.
        let err_fixed = max_rel(&fixed.rms.to_array(), &reference.rms.to_array());
        assert!(
            err_fixed > 5e-3,
            "Omega1 {omega1}: fixed 150 Tp already converged ({err_fixed:e})"
        );
        assert!(!fixed.transient.converged);
        assert_ne!(fixed.period, reference.period);
        // The automatic transient stops early but lands on the converged answer.
        let err_auto = max_rel(&auto.rms.to_array(), &reference.rms.to_array());
        assert!(auto.transient.converged, "{:?}", auto.transient);
        assert!(auto.transient.periods < 3000);
        assert!(err_auto < 1e-5, "Omega1 {omega1}: auto off by {err_auto:e}");
        assert_eq!(auto.period, Period::Periodic(1));
        assert_eq!(reference.period, Period::Periodic(1));
    }
}

#[test]
fn early_stop_never_moves_a_converged_answer() {
    // Tightening the tolerance must not change the answer beyond the looser one.
    let train = paper_train(40, 24, 0.08);
    for omega1 in [0.5, 1.2] {
        let run = |tol| {
            let s = SimSettings {
                transient: Transient::Auto,
                transient_tol: tol,
                ..Default::default()
            };
            simulate(&train, omega1, 0.05, &s, &[0.0; 6], None).unwrap()
        };
        let loose = run(1e-5);
        let tight = run(1e-9);
        assert!(loose.transient.converged && tight.transient.converged);
        assert!(tight.transient.periods >= loose.transient.periods);
        let d = max_rel(&loose.rms.to_array(), &tight.rms.to_array());
        assert!(d < 1e-5, "Omega1 {omega1}: {d:e}");
    }
}

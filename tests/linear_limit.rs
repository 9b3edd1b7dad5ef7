//! Linear limit (docs/model.md section 16): constant stiffness and a load large
//! enough that no tooth separates, so f(q) = q - b and the steady RMS must
//! equal the closed-form harmonic response of the linear 3-DOF system.

mod common;

use common::paper_train;
use gearopt::analysis::simulate;
use gearopt::model::Coefficients;
use gearopt::settings::{SimSettings, StepsPerPeriod, Transient};
use gearopt::stiffness::FourierShape;
use nalgebra::{Complex, Matrix3, Vector3};
use std::f64::consts::PI;

/// The static deflection `q_s` and the complex amplitudes `X_j` of `[q1, q2,
/// q3]` under the transmission error of stage `j` (frequency `omega[j]`;
/// `x(t) = Re(X_j exp(i omega_j t))` with the stage's error `e_j cos(2 pi
/// psi_j)` the phasor `e_1` or `e_2 exp(-2 pi i phi2)`).
fn harmonic_parts(
    c: &Coefficients,
    p: &gearopt::model::DimensionlessParams,
    omega: [f64; 2],
    phi2: f64,
) -> (Vector3<f64>, [Vector3<Complex<f64>>; 2]) {
    let k = Matrix3::new(
        c.k11, 0.0, -c.k13, 0.0, c.k22, -c.k23, -c.k31, -c.k32, c.k33,
    );
    let d = Matrix3::new(
        c.c11, 0.0, -c.c13, 0.0, c.c22, -c.c23, -c.c31, -c.c32, c.c33,
    );
    let b2 = c.backlash[1];
    // Static part: K q_s = [F1 + k11, F2 + k22 b2, -k31 - k32 b2].
    let f0 = Vector3::new(p.f1 + c.k11, p.f2 + c.k22 * b2, -c.k31 - c.k32 * b2);
    let qs = k.lu().solve(&f0).unwrap();
    // Harmonic parts: X_j = (K - W^2 I + i W C)^-1 E_j.
    let forcing = [
        Vector3::new(
            Complex::new(p.e1 * omega[0] * omega[0], 0.0),
            Complex::new(0.0, 0.0),
            Complex::new(0.0, 0.0),
        ),
        Vector3::new(
            Complex::new(0.0, 0.0),
            Complex::from_polar(p.e2 * omega[1] * omega[1], -2.0 * PI * phi2),
            Complex::new(0.0, 0.0),
        ),
    ];
    let x = std::array::from_fn(|j| {
        let w = omega[j];
        let dyn_m = k.map(|v| Complex::new(v, 0.0))
            - Matrix3::<f64>::identity().map(|v| Complex::new(v * w * w, 0.0))
            + d.map(|v| Complex::new(0.0, v * w));
        dyn_m.lu().solve(&forcing[j]).unwrap()
    });
    (qs, x)
}

/// Closed-form RMS of `[q1, q2, q3, q1', q2', q3']` over whole system periods.
fn closed_form(
    c: &Coefficients,
    p: &gearopt::model::DimensionlessParams,
    omega: [f64; 2],
    phi2: f64,
) -> [f64; 6] {
    let (qs, xs) = harmonic_parts(c, p, omega, phi2);
    let mut ms = [0.0; 6];
    for i in 0..3 {
        ms[i] = qs[i] * qs[i];
    }
    for (w, x) in omega.iter().zip(xs) {
        for i in 0..3 {
            ms[i] += x[i].norm_sqr() / 2.0;
            ms[i + 3] += (x[i] * w).norm_sqr() / 2.0;
        }
    }
    ms.map(f64::sqrt)
}

/// The linear train of these tests: constant stiffness, loads that keep
/// both meshes in contact, 5 % of `b_n` transmission error per stage.
fn linear_train(z2: u32, z3: u32) -> gearopt::model::GearTrain {
    let mut train = paper_train(z2, z3, 0.08);
    train.shapes = [FourierShape::constant(), FourierShape::constant()];
    train.params.f1 = 3.0;
    train.params.f2 = 3.0;
    train.params.e1 = 0.05;
    train.params.e2 = 0.05;
    train
}

#[test]
fn linear_limit_matches_closed_form() {
    for (z2, z3) in [(40, 20), (40, 24)] {
        let train = linear_train(z2, z3);
        let c = train.coefficients();
        let s = SimSettings {
            transient: Transient::Auto,
            transient_tol: 1e-10,
            measure_periods: 40,
            ..Default::default()
        };
        for (omega1, phi2) in [(0.3, 0.0), (0.8, 0.13), (1.3, 0.37)] {
            let r = simulate(&train, omega1, phi2, &s, &[0.0; 6], None).unwrap();
            assert_eq!(
                r.separation_fraction,
                [0.0, 0.0],
                "teeth separated: not the linear regime"
            );
            assert!(r.transient.converged, "{:?}", r.transient);
            let want = closed_form(&c, &train.params, [omega1, train.omega2(omega1)], phi2);
            let got = r.rms.to_array();
            for i in 0..6 {
                let rel = (got[i] - want[i]).abs() / want[i];
                assert!(
                    rel < 1e-5,
                    "{z2}/{z3} Omega1 {omega1} dof {i}: {} vs {} (rel {rel:e})",
                    got[i],
                    want[i]
                );
            }
        }
    }
}

#[test]
fn order_one_amplitudes_are_the_closed_form_harmonic_response() {
    // docs/model.md section 23: in the linear regime the mesh-order-1
    // amplitude of stage j is that of the harmonic response to stage j's own
    // error (the other stage's error excites other frequencies: Omega2 =
    // Omega1 z3 / z2 with z3 / z2 = 1/2 and 3/5 here). The kinematic DTE is
    // q_j + e_j cos(2 pi psi_j), the mesh force kap_j f(q_j) + (c_jj / k_jj)
    // q_j' with kap_j = 1.
    for (z2, z3) in [(40, 20), (40, 24)] {
        let train = linear_train(z2, z3);
        let c = train.coefficients();
        let p = &train.params;
        let s = SimSettings {
            steps_per_period: StepsPerPeriod::Fixed(800),
            transient: Transient::Auto,
            transient_tol: 1e-11,
            measure_periods: 40,
            orders: 3,
            ..Default::default()
        };
        for (omega1, phi2) in [(0.3, 0.0), (0.8, 0.13), (1.3, 0.37)] {
            let omega = [omega1, train.omega2(omega1)];
            let r = simulate(&train, omega1, phi2, &s, &[0.0; 6], None).unwrap();
            assert_eq!(r.separation_fraction, [0.0, 0.0], "not the linear regime");
            assert!(r.transient.converged, "{:?}", r.transient);
            let (_, xs) = harmonic_parts(&c, p, omega, phi2);
            let error = [
                Complex::new(p.e1, 0.0),
                Complex::from_polar(p.e2, -2.0 * PI * phi2),
            ];
            let dw = [c.c11 / c.k11, c.c22 / c.k22];
            assert_eq!(r.orders.len(), 6);
            for j in 0..2 {
                let q = xs[j][j];
                let dte = (q + error[j]).norm();
                let force = (q * Complex::new(1.0, omega[j] * dw[j])).norm();
                let got = r
                    .orders
                    .iter()
                    .find(|o| o.stage as usize == j + 1 && o.order == 1)
                    .unwrap();
                for (what, g, w) in [("dte", got.dte, dte), ("force", got.force, force)] {
                    let rel = (g - w).abs() / w;
                    assert!(
                        rel < 1e-6,
                        "{z2}/{z3} Omega1 {omega1} stage {} {what}: {g} vs {w} (rel {rel:e})",
                        j + 1
                    );
                }
            }
        }
    }
}

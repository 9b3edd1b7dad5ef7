use super::lp::*;
use super::stress::*;
use super::*;
use crate::geometry::{Gear, Mesh};
use approx::assert_relative_eq;

const TEETH: [u32; 4] = [21, 40, 20, 27];

fn stages(l: &SizingLimits) -> [Stage; 2] {
    [
        Stage::new(1, 21, 40, 100e3, l, 0.0).unwrap(),
        Stage::new(2, 20, 27, 100e3 * 40.0 / 21.0, l, 0.0).unwrap(),
    ]
}

fn sized(teeth: [u32; 4], torque: f64, l: &SizingLimits) -> ([StageSize; 2], [StageSize; 2], f64) {
    match size_train(teeth, torque, l).unwrap() {
        SizingOutcome::Sized {
            continuous,
            snapped,
            mass_kg,
        } => (continuous, snapped, mass_kg),
        other => panic!("{other:?}"),
    }
}

fn infeasible(l: &SizingLimits) -> String {
    match size_train(TEETH, 100.0, l).unwrap() {
        SizingOutcome::Infeasible { reason } => reason,
        other => panic!("{other:?}"),
    }
}

fn field(e: Error) -> String {
    match e {
        Error::Invalid { field, .. } => field,
        other => panic!("{other}"),
    }
}

/// Lightest grid point (log-spaced, `n` x `n`) meeting every limit.
fn brute_force(stage: &Stage, l: &SizingLimits, n: usize) -> f64 {
    let (m0, m1) = l.module_mm;
    let (b0, b1) = l.face_width_mm;
    let at = |lo: f64, hi: f64, i: usize| lo * (hi / lo).powf(i as f64 / (n - 1) as f64);
    let mut best = f64::INFINITY;
    for i in 0..n {
        let m = at(m0, m1, i);
        for j in 0..n {
            let size = stage.evaluate(l, m, at(b0, b1, j));
            if size.mass_kg < best && stage.violation(l, &size, 0.0).is_none() {
                best = size.mass_kg;
            }
        }
    }
    best
}

#[test]
fn hand_checked_factors_and_stresses() {
    assert_relative_eq!(elasticity_factor(206_000.0, 0.3), 189.8, epsilon = 0.05);
    assert_relative_eq!(zone_factor(20.0), 2.495, epsilon = 5e-4);
    assert_relative_eq!(contact_ratio_factor(1.0), 1.0);
    assert_relative_eq!(form_stress_factor(20.0), 4.06, epsilon = 1e-12);
    // T = 100 N m, z1 = 21, m = 2, b = 20: F_t = 2e5 / 42 = 4761.9 N,
    // sigma_F = 1.5 * 4761.9 / 40 * (3.4 + 13.2 / 21) = 719.39 MPa.
    let l = SizingLimits::default();
    let s = &stages(&l)[0];
    let [p, w] = s.bending_stress_mpa(&l, 2.0, 20.0);
    assert_relative_eq!(p, 719.39, epsilon = 0.01);
    assert_relative_eq!(w, 1.5 * 4761.905 / 40.0 * 3.73, epsilon = 0.01);
    // sigma_H = Z_E Z_H Z_eps sqrt(1.5 * 4761.9 / (42 * 20) * 61 / 40),
    // eps = 1.6413 (geometry tests) -> Z_eps = 0.88670.
    let zeps = ((4.0 - 1.6413f64) / 3.0).sqrt();
    let expected = 189.81 * 2.4946 * zeps * (1.5f64 * 4761.905 / 840.0 * 61.0 / 40.0).sqrt();
    assert_relative_eq!(
        s.contact_stress_mpa(&l, 2.0, 20.0),
        expected,
        max_relative = 2e-4
    );
    // Required m^2 b reproduces the allowable stress exactly.
    let c = s.required_m2b(&l);
    let m = 3.0;
    assert_relative_eq!(
        s.bending_stress_mpa(&l, m, c[0] / 9.0)[0],
        300.0,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        s.bending_stress_mpa(&l, m, c[1] / 9.0)[1],
        300.0,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        s.contact_stress_mpa(&l, m, c[2] / 9.0),
        1200.0,
        max_relative = 1e-12
    );
}

#[test]
fn design_reference_case_is_feasible_and_optimal() {
    let l = SizingLimits::default();
    let (continuous, snapped, mass) = sized(TEETH, 100.0, &l);
    for (stage, (c, s)) in stages(&l).iter().zip(continuous.iter().zip(&snapped)) {
        assert_eq!(stage.violation(&l, c, CONTINUOUS_TOL), None);
        assert_eq!(stage.violation(&l, s, SNAPPED_TOL), None);
        let grid = brute_force(stage, &l, 2000);
        assert!(
            c.mass_kg <= grid * (1.0 + 1e-6),
            "{} vs grid {grid}",
            c.mass_kg
        );
        assert!(
            c.mass_kg >= grid * (1.0 - 0.005),
            "{} vs grid {grid}",
            c.mass_kg
        );
        // Bending of the pinion binds: it sits at the allowable value.
        assert_relative_eq!(c.bending_stress_mpa[0], 300.0, max_relative = 1e-6);
        assert!(ISO54_MODULES_MM.contains(&s.module_mm));
        assert!(s.module_mm >= c.module_mm * (1.0 - 1e-6));
        assert!(s.mass_kg >= c.mass_kg * (1.0 - 1e-6));
        assert_relative_eq!(s.face_width_mm % FACE_WIDTH_STEP_MM, 0.0);
    }
    assert_relative_eq!(mass, snapped[0].mass_kg + snapped[1].mass_kg);
}

#[test]
fn design_stage_two_carries_the_intermediate_torque() {
    let l = SizingLimits::default();
    let (_, snapped, _) = sized(TEETH, 100.0, &l);
    let s = &snapped[1];
    let ft = 2.0 * 100e3 * 40.0 / 21.0 / (s.module_mm * 20.0);
    let sigma = 1.5 * ft / (s.face_width_mm * s.module_mm) * form_stress_factor(20.0);
    assert_relative_eq!(s.bending_stress_mpa[0], sigma, max_relative = 1e-12);
}

#[test]
fn design_other_binding_limits() {
    // Contact binds for a soft allowable; the optimum sits on it.
    let l = SizingLimits {
        allowable_contact_mpa: 700.0,
        ..SizingLimits::default()
    };
    let (c, s, _) = sized(TEETH, 100.0, &l);
    for (stage, (c, s)) in stages(&l).iter().zip(c.iter().zip(&s)) {
        assert_relative_eq!(c.contact_stress_mpa, 700.0, max_relative = 1e-6);
        assert!(c.mass_kg <= brute_force(stage, &l, 600) * (1.0 + 1e-6));
        assert_eq!(stage.violation(&l, s, SNAPPED_TOL), None);
    }
    // A per-stage centre distance cap moves the module to the cap.
    let l = SizingLimits {
        centre_distance_max_mm: Some(60.0),
        face_width_to_module: (6.0, 40.0),
        ..SizingLimits::default()
    };
    let (c, s, _) = sized(TEETH, 100.0, &l);
    for (stage, (c, s)) in stages(&l).iter().zip(c.iter().zip(&s)) {
        assert!(c.centre_distance_mm <= 60.0 * (1.0 + 1e-6));
        assert!(s.centre_distance_mm <= 60.0);
        assert!(c.mass_kg <= brute_force(stage, &l, 600) * (1.0 + 1e-6));
    }
}

#[test]
fn design_infeasible_limits_name_the_limit() {
    let l = SizingLimits {
        allowable_contact_mpa: 50.0,
        module_mm: (0.5, 2.0),
        ..SizingLimits::default()
    };
    let r = infeasible(&l);
    assert!(r.starts_with("stage 1: contact stress needs b >= "), "{r}");
    assert!(r.contains("module_mm max"), "{r}");

    let l = SizingLimits {
        centre_distance_max_mm: Some(20.0),
        ..SizingLimits::default()
    };
    let r = infeasible(&l);
    assert!(
        r.starts_with("stage 1: bending stress (pinion) needs"),
        "{r}"
    );
    assert!(r.contains("centre_distance_max_mm 20"), "{r}");

    let l = SizingLimits {
        centre_distance_max_mm: Some(10.0),
        ..SizingLimits::default()
    };
    let r = infeasible(&l);
    assert!(
        r.contains("module_mm min needs m >= 0.5 mm but centre_distance_max_mm"),
        "{r}"
    );

    // Continuous optimum fits, but no preferred module lies in [m_cont, m_max].
    let l = SizingLimits {
        module_mm: (0.5, 2.4),
        ..SizingLimits::default()
    };
    let r = infeasible(&l);
    assert!(r.starts_with("stage 1: no ISO 54 module"), "{r}");

    let l = SizingLimits {
        centre_distance_sum_max_mm: Some(100.0),
        ..SizingLimits::default()
    };
    let r = infeasible(&l);
    assert!(r.contains("centre_distance_sum_max_mm 100"), "{r}");
}

#[test]
fn design_diagnosis_agrees_with_clarabel() {
    let base = SizingLimits::default();
    for contact in [50.0, 200.0, 400.0, 800.0, 1200.0] {
        for m_max in [1.0, 2.0, 5.0, 20.0] {
            for a_max in [None, Some(40.0), Some(80.0)] {
                let l = SizingLimits {
                    allowable_contact_mpa: contact,
                    module_mm: (0.5, m_max),
                    centre_distance_max_mm: a_max,
                    ..base.clone()
                };
                for stage in stages(&l) {
                    let solved = solve_continuous(&stage, &l);
                    let diag = stage.diagnose(&l);
                    assert_eq!(solved.is_err(), diag.is_some(), "{solved:?} {diag:?}");
                    if let (Err(r), Some(d)) = (&solved, &diag) {
                        assert_eq!(r, d);
                    }
                }
            }
        }
    }
}

#[test]
fn design_bad_input_names_the_field() {
    let bad = |f: fn(&mut SizingLimits)| {
        let mut l = SizingLimits::default();
        f(&mut l);
        field(size_train(TEETH, 100.0, &l).unwrap_err())
    };
    assert_eq!(
        bad(|l| l.allowable_bending_mpa = -300.0),
        "allowable_bending_mpa"
    );
    assert_eq!(
        bad(|l| l.allowable_contact_mpa = 0.0),
        "allowable_contact_mpa"
    );
    assert_eq!(bad(|l| l.load_factor = 0.5), "load_factor");
    assert_eq!(
        bad(|l| l.face_width_to_module = (14.0, 6.0)),
        "face_width_to_module"
    );
    assert_eq!(bad(|l| l.module_mm = (5.0, 1.0)), "module_mm");
    assert_eq!(bad(|l| l.face_width_mm = (-1.0, 10.0)), "face_width_mm.0");
    assert_eq!(
        bad(|l| l.centre_distance_max_mm = Some(f64::NAN)),
        "centre_distance_max_mm"
    );
    assert_eq!(bad(|l| l.poisson = 0.5), "poisson");
    assert_eq!(bad(|l| l.pressure_angle_deg = 45.0), "pressure_angle_deg");
    let l = SizingLimits::default();
    assert!(l.check().is_ok());
    assert_eq!(
        field(size_train(TEETH, -1.0, &l).unwrap_err()),
        "input_torque_nm"
    );
    assert_eq!(
        field(size_train([21, 40, 4, 27], 100.0, &l).unwrap_err()),
        "teeth[2]"
    );
}

#[test]
fn design_preferred_modules_ascend() {
    assert_eq!(ISO54_MODULES_MM.first(), Some(&0.5));
    assert_eq!(ISO54_MODULES_MM.last(), Some(&25.0));
    assert!(ISO54_MODULES_MM.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(fmt(212.345), "212.3");
    assert_eq!(fmt(20.0), "20");
    assert_eq!(fmt(2.39312), "2.393");
}

/// The simplified stresses of the module docs written out as a rating
/// (independently of `Stage`): `K` may depend on the module.
fn simplified_rating(
    l: &SizingLimits,
    k: impl Fn(f64) -> f64,
) -> impl Fn(usize, f64, f64) -> Result<RatedStresses> {
    let ze = elasticity_factor(l.youngs_modulus_mpa, l.poisson);
    let zh = zone_factor(l.pressure_angle_deg);
    let (fb, fc) = (l.allowable_bending_mpa, l.allowable_contact_mpa);
    move |s, m, b| {
        let (zp, zw, t) = if s == 0 {
            (21.0, 40.0, 100e3)
        } else {
            (20.0, 27.0, 100e3 * 40.0 / 21.0)
        };
        let eps = Mesh::new(
            Gear::new(zp as u32, 1.0, 20.0, 0.0)?,
            Gear::new(zw as u32, 1.0, 20.0, 0.0)?,
        )?
        .contact_ratio;
        let ft = 2.0 * t / (m * zp);
        let u = zw / zp;
        let sh =
            ze * zh * contact_ratio_factor(eps) * (k(m) * ft / (m * zp * b) * (u + 1.0) / u).sqrt();
        Ok(RatedStresses {
            bending_mpa: [zp, zw].map(|z| k(m) * ft / (b * m) * form_stress_factor(z)),
            bending_permissible_mpa: [fb, fb],
            contact_mpa: [sh, sh],
            contact_permissible_mpa: [fc, fc],
        })
    }
}

fn rated(l: &SizingLimits, k: impl Fn(f64) -> f64) -> [RatedStage; 2] {
    match size_train_rated(TEETH, 100.0, l, simplified_rating(l, k)).unwrap() {
        RatedOutcome::Sized { stages, mass_kg } => {
            assert_relative_eq!(
                mass_kg,
                stages[0].snapped.mass_kg + stages[1].snapped.mass_kg
            );
            stages
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn rated_sizing_with_constant_factors_is_the_simplified_sizing() {
    // Constant factors: the first rated geometry fixes the stresses
    // exactly, so the fixed point is reached at the second rating and
    // equals the simplified sizing (module, width, stresses).
    let l = SizingLimits::default();
    let (_, snapped, _) = sized(TEETH, 100.0, &l);
    let r = rated(&l, |_| l.load_factor);
    #[allow(clippy::needless_range_loop)]
    for s in 0..2 {
        assert_eq!(r[s].snapped.module_mm, snapped[s].module_mm);
        assert_eq!(r[s].snapped.face_width_mm, snapped[s].face_width_mm);
        assert_relative_eq!(
            r[s].snapped.bending_stress_mpa[0],
            snapped[s].bending_stress_mpa[0],
            max_relative = 1e-9
        );
        assert_eq!(r[s].iterations, 2);
        assert!(r[s].stresses.pass(1e-12));
    }
}

#[test]
fn rated_sizing_settles_where_its_own_rating_passes() {
    // A load factor growing with the module (as K_v and K_Halpha do):
    // the fixed point passes with the factor of its own module, and the
    // next smaller preferred module at the largest allowed width fails.
    let l = SizingLimits::default();
    let k = |m: f64| 1.2 + 0.15 * m;
    let r = rated(&l, k);
    let rate = simplified_rating(&l, k);
    for (s, stage) in r.iter().enumerate() {
        let (m, b) = (stage.snapped.module_mm, stage.snapped.face_width_mm);
        let own = rate(s, m, b).unwrap();
        assert_eq!(own, stage.stresses);
        assert!(own.pass(1e-12), "{own:?}");
        let smaller = ISO54_MODULES_MM
            .iter()
            .rev()
            .find(|&&x| x < m)
            .copied()
            .unwrap();
        let widest = (l.face_width_to_module.1 * smaller).min(l.face_width_mm.1);
        assert!(!rate(s, smaller, widest).unwrap().pass(0.0));
    }
}

#[test]
fn rated_sizing_names_the_rated_limit_when_infeasible() {
    let l = SizingLimits {
        module_mm: (0.5, 1.0),
        ..SizingLimits::default()
    };
    match size_train_rated(TEETH, 100.0, &l, simplified_rating(&l, |_| 4.0)).unwrap() {
        RatedOutcome::Infeasible { reason } => {
            assert!(
                reason.starts_with("stage 1: bending stress sigma_F (pinion) needs"),
                "{reason}"
            );
            assert!(reason.contains("module_mm max"), "{reason}");
            assert!(reason.ends_with("(ISO 6336 rating)"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn helical_centre_distance_and_mass_are_those_of_the_built_gears() {
    // The sizing's module is the normal module: the centre distance, the
    // module that reaches a_max and the mass are those of the transverse
    // section the geometry builds (d = z m_n / cos(beta)).
    let l = SizingLimits {
        centre_distance_max_mm: Some(120.0),
        ..SizingLimits::default()
    };
    for beta in [0.0, 18.0, 30.0] {
        let stage = Stage::new(1, 21, 61, 340e3, &l, beta).unwrap();
        let (m, b) = (2.5, 30.0);
        let size = stage.evaluate(&l, m, b);
        let hand = (beta > 0.0).then_some(crate::geometry::Hand::Right);
        let gear = |z| Gear::helical(z, m, 20.0, 0.0, beta, hand).unwrap();
        let (p, w) = (gear(21), gear(61));
        let a = p.pitch_radius_mm + w.pitch_radius_mm;
        assert_relative_eq!(size.centre_distance_mm, a, max_relative = 1e-12);
        let mass = l.density_kg_m3
            * std::f64::consts::PI
            * b
            * (p.pitch_radius_mm.powi(2) + w.pitch_radius_mm.powi(2))
            * 1e-9;
        assert_relative_eq!(size.mass_kg, mass, max_relative = 1e-12);
        let m_at = stage.module_at_centre_distance(120.0);
        assert_relative_eq!(stage.centre_distance_mm(m_at), 120.0, max_relative = 1e-12);
    }
}

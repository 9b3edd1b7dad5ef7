//! Tests of the helical mounting datum. The reference is a 3-D construction
//! ([`Helicoid`]) that shares nothing with [`helical`] but the gear data:
//! each flank is the involute helicoid swept by a straight line, inclined at
//! the base helix angle `beta_b` (from `sin(beta_b) = sin(beta) cos(alpha_n)`)
//! in the plane that rolls on the base cylinder; a tooth centreline in a
//! transverse plane is found by root finding where both flanks cross a
//! circle in that plane, half way between them. The mid-face phases come
//! from the transverse 2-D construction of the parent module.
//!
//! Frame: the shaft axis is `+z`, pointing to face A, so the forward
//! direction of rotation is counter-clockwise about `+z` and the polar angle
//! of the construction is the datum's reference-sense angle.

use super::*;
use crate::geometry::Hand;
use proptest::prelude::*;

/// `+1` right hand, `-1` left: the sign this construction gives the twist
/// about `+z` (checked against ISO 21771's words in
/// `construction_hand_is_iso_21771`).
fn h(hand: Hand) -> f64 {
    match hand {
        Hand::Right => 1.0,
        Hand::Left => -1.0,
    }
}

/// One helical gear in 3-D, axis `+z`, mid-face plane `z = 0`.
struct Helicoid {
    body: Body,
    /// Base helix angle, rad, from the normal section.
    base_helix: f64,
    /// Hand sign (`+1` right).
    hand: f64,
    /// Angle of tooth 0's centreline at `z = 0` as built, rad.
    c: f64,
}

impl Helicoid {
    fn of(gear: &Gear, c: f64) -> Helicoid {
        let beta = gear.helix_angle_rad;
        Helicoid {
            body: Body::of(gear, [0.0, 0.0]),
            base_helix: (beta.sin() * gear.pressure_angle_rad.cos()).asin(),
            hand: gear.hand.map_or(0.0, h),
            c,
        }
    }

    /// Flank `s` (`+1` the counter-clockwise flank, `-1` the clockwise one)
    /// of tooth `k` at height `z`, unwound `t` from its base helix. The
    /// rolling plane tangent to the base cylinder at `psi` carries the
    /// generating line; its point at height `z` lies `r_b t` from the
    /// tangency line, and along the line `r_b t` grows by `z tan(beta_b)`:
    /// `psi = c + 2 pi k / z + s (b - t) + hand z tan(beta_b) / r_b`.
    fn flank(&self, s: f64, k: u32, t: f64, z: f64) -> [f64; 3] {
        let b = &self.body;
        let psi = self.c
            + 2.0 * PI * f64::from(k) / b.z
            + s * (b.base_half_angle - t)
            + self.hand * z * self.base_helix.tan() / b.base_radius;
        let (p, q) = (e(psi), e_perp(psi));
        [
            b.base_radius * (p[0] + s * t * q[0]),
            b.base_radius * (p[1] + s * t * q[1]),
            z,
        ]
    }

    /// Polar angle (rad) of tooth `k`'s centreline in the transverse plane
    /// `z`, taken half way between its flanks on the circle of `radius`.
    fn centreline(&self, k: u32, z: f64, radius: f64) -> f64 {
        let cross = |s: f64| {
            let t = bisect(0.0, self.body.tip_parameter(), |t| {
                let x = self.flank(s, k, t, z);
                x[0].hypot(x[1]) - radius
            })
            .expect("flank crosses the circle");
            let x = self.flank(s, k, t, z);
            x[1].atan2(x[0])
        };
        let (ccw, cw) = (cross(1.0), cross(-1.0));
        cw + 0.5 * circular_diff(ccw, cw, 2.0 * PI)
    }

    /// A radius between base and tip circles to measure on.
    fn radius(&self, f: f64) -> f64 {
        let b = &self.body;
        b.base_radius.max(1e-9) + f * (b.tip_radius - b.base_radius)
    }
}

fn gear(z: u32, m_n: f64, x: f64, beta: f64, hand: Hand) -> Gear {
    Gear::helical(z, m_n, 20.0, x, beta, Some(hand)).unwrap()
}

/// Stage 1 (gears 1-2) with gear 2 of `hand2`, stage 2 (gears 3-4) with
/// gear 3 of `hand3`; mates of opposite hands.
#[allow(clippy::too_many_arguments)]
fn train(
    z: [u32; 4],
    m_n: [f64; 2],
    beta: [f64; 2],
    hands: [Hand; 2],
    x: [f64; 4],
) -> (Mesh, Mesh) {
    let s1 = Mesh::new(
        gear(z[0], m_n[0], x[0], beta[0], hands[0].opposite()),
        gear(z[1], m_n[0], x[1], beta[0], hands[0]),
    )
    .unwrap();
    let s2 = Mesh::new(
        gear(z[2], m_n[1], x[2], beta[1], hands[1]),
        gear(z[3], m_n[1], x[3], beta[1], hands[1].opposite()),
    )
    .unwrap();
    (s1, s2)
}

fn trains() -> Vec<(Mesh, Mesh)> {
    use Hand::{Left, Right};
    vec![
        // The helical spur reducer of tests/fixtures/helical-relief.toml.
        train(
            [25, 40, 20, 32],
            [2.0, 2.0],
            [20.0, 18.0],
            [Right, Right],
            [0.0; 4],
        ),
        train(
            [21, 40, 20, 27],
            [3.0, 3.0],
            [12.0, 30.0],
            [Left, Left],
            [0.0; 4],
        ),
        train(
            [17, 40, 25, 40],
            [2.0, 2.5],
            [35.0, 8.0],
            [Right, Left],
            [0.3, -0.1, 0.5, 0.2],
        ),
        train(
            [23, 37, 19, 41],
            [2.0, 2.0],
            [15.0, 22.5],
            [Left, Right],
            [0.2, 0.1, -0.2, 0.3],
        ),
    ]
}

fn plane_sets(b: [f64; 2]) -> Vec<DatumPlanes> {
    use TransversePlane::*;
    let face = |face, face_width_mm| Face {
        face,
        face_width_mm,
    };
    vec![
        DatumPlanes::MID_FACE,
        DatumPlanes {
            gear2: face(super::Face::A, b[0]),
            gear3: face(super::Face::A, b[1]),
        },
        DatumPlanes {
            gear2: face(super::Face::B, b[0]),
            gear3: MidFace,
        },
        DatumPlanes {
            gear2: OffsetMm(3.7),
            gear3: OffsetMm(-11.25),
        },
        DatumPlanes {
            gear2: MidFace,
            gear3: face(super::Face::B, b[1]),
        },
    ]
}

fn all_cases() -> [OperatingCase; 4] {
    [
        OperatingCase::NORMAL,
        OperatingCase {
            rotation: Rotation::Forward,
            load: LoadFlank::Coast,
        },
        OperatingCase {
            rotation: Rotation::Reverse,
            load: LoadFlank::Drive,
        },
        OperatingCase {
            rotation: Rotation::Reverse,
            load: LoadFlank::Coast,
        },
    ]
}

/// The construction's hand against ISO 21771's definition: a right-hand
/// helix turns clockwise away from a viewer looking along the axis. And the
/// frame against the definition of face A: seen from face A (`+z`), the
/// forward rotation (counter-clockwise about `+z`) is counter-clockwise.
#[test]
fn construction_hand_is_iso_21771() {
    // A viewer on the -z side looking along +z, up = +y, sees right = -x.
    let seen_from_b = |p: [f64; 3]| p[1].atan2(-p[0]);
    // A viewer on the +z side looking along -z sees right = +x.
    let seen_from_a = |p: [f64; 3]| p[1].atan2(p[0]);
    for hand in [Hand::Right, Hand::Left] {
        let g = Helicoid::of(&gear(40, 2.0, 0.0, 20.0, hand), 0.3);
        let r = g.radius(0.5);
        let at = |z: f64| {
            let a = g.centreline(0, z, r);
            [r * a.cos(), r * a.sin(), z]
        };
        // Away from the B-side viewer is +z.
        let turn = circular_diff(seen_from_b(at(1.0)), seen_from_b(at(0.0)), 2.0 * PI);
        let clockwise = turn < 0.0;
        assert_eq!(clockwise, hand == Hand::Right, "{hand:?}: {turn}");
        // And for the viewer on the A side, away is -z.
        let turn = circular_diff(seen_from_a(at(-1.0)), seen_from_a(at(0.0)), 2.0 * PI);
        assert_eq!(turn < 0.0, hand == Hand::Right, "{hand:?}: {turn}");
    }
    let forward = |a: f64| [a.cos(), a.sin(), 0.0];
    assert!(
        circular_diff(
            seen_from_a(forward(0.01)),
            seen_from_a(forward(0.0)),
            2.0 * PI
        ) > 0.0
    );
}

/// The helicoid is what it claims: at a fixed tangent plane the flank points
/// lie on a straight line at `beta_b` to the axis; every transverse section
/// is the involute of the 2-D construction turned rigidly.
#[test]
fn helicoid_is_swept_by_a_straight_line_at_the_base_helix_angle() {
    for (beta, hand) in [(20.0, Hand::Right), (33.0, Hand::Left)] {
        let g = Helicoid::of(&gear(31, 2.5, 0.2, beta, hand), 0.0);
        let k = g.hand * g.base_helix.tan() / g.body.base_radius;
        for s in [1.0, -1.0] {
            // Same tangent plane psi: t must change by s k dz.
            let (t0, dz) = (0.4, 6.0);
            let a = g.flank(s, 0, t0, 0.0);
            let b = g.flank(s, 0, t0 + s * k * dz, dz);
            let c = g.flank(s, 0, t0 + 2.0 * s * k * dz, 2.0 * dz);
            let d1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let d2 = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
            for i in 0..3 {
                assert!((d1[i] - d2[i]).abs() < 1e-12, "not straight");
            }
            let lateral = d1[0].hypot(d1[1]);
            assert!((lateral.atan2(d1[2]) - g.base_helix).abs() < 1e-12);
        }
    }
}

/// The per-gear turn of the datum against the helicoid, at several radii:
/// `h 2 y tan(beta) / d`, deg.
#[test]
fn centreline_turn_matches_the_helicoid() {
    let mut worst: f64 = 0.0;
    for (s1, s2) in trains() {
        for g in [&s1.wheel, &s2.pinion, &s1.pinion, &s2.wheel] {
            let hx = Helicoid::of(g, 0.0);
            for y in [-12.5, -1.0, 0.3, 7.0, 15.0] {
                for f in [0.2, 0.5, 0.9] {
                    let r = hx.radius(f);
                    let measured =
                        circular_diff(hx.centreline(0, y, r), hx.centreline(0, 0.0, r), 2.0 * PI)
                            .to_degrees();
                    let datum = centreline_turn_deg(g, y);
                    worst = worst.max((measured - datum).abs());
                    assert!(
                        (measured - datum).abs() < 1e-9,
                        "z {} beta {} y {y}: {measured} vs {datum}",
                        g.teeth,
                        g.helix_angle_rad.to_degrees()
                    );
                }
            }
        }
    }
    eprintln!("centreline turn: worst |datum - helicoid| = {worst:e} deg");
}

#[test]
fn helical_sigma_matches_the_transverse_construction() {
    for (s1, s2) in trains() {
        for m in [&s1, &s2] {
            let drive = Construction::new(&m.pinion, &m.wheel, m.centre_distance_mm).sigmas();
            let coast = Construction::new(&m.wheel, &m.pinion, m.centre_distance_mm).sigmas();
            for (stage, load, geometric) in [
                (Stage::One, LoadFlank::Drive, drive.1),
                (Stage::Two, LoadFlank::Drive, drive.0),
                (Stage::One, LoadFlank::Coast, coast.0),
                (Stage::Two, LoadFlank::Coast, coast.1),
            ] {
                let s = stage_sigma(m, stage, load).unwrap().sigma;
                assert!(cycle_gap(s, geometric, 1.0) < 1e-9, "{s} vs {geometric}");
            }
        }
    }
}

/// The whole helical datum against the assembled 3-D shaft: put gear 2 and
/// gear 3 as helicoids so that their tooth centrelines in the chosen planes
/// are the datum's dimension apart, measure their centrelines in the
/// mid-face planes, and read `phi_2` off the mid-face phases of the two
/// stages (the transverse construction's `sigma`), as in
/// `datum_reproduces_the_phasing_of_the_assembled_shaft`.
#[test]
fn helical_datum_reproduces_the_phasing_of_the_assembled_shaft() {
    let mut worst: f64 = 0.0;
    let mut worst_angle: f64 = 0.0;
    for (s1, s2) in trains() {
        let (z2, z3) = (f64::from(s1.wheel.teeth), f64::from(s2.pinion.teeth));
        let b = [20.0, 24.0];
        for case in all_cases() {
            let (sigma_1, sigma_2) = intermediate_sigmas(&s1, &s2, case.load);
            for planes in plane_sets(b) {
                let (y2, y3) = (planes.gear2.offset_mm(), planes.gear3.offset_mm());
                for (lambda, phi2) in [(180.0, 0.0), (180.0, 0.137), (63.5, 0.71)] {
                    let d = mounting_datum_in_planes(&s1, &s2, lambda, phi2, case, 0.01, &planes)
                        .unwrap();
                    let p = d.planes.as_ref().expect("helical planes");
                    // Gear 2 as built; gear 3 turned so that its centreline
                    // in plane y3 is the dimension ahead of gear 2's in y2.
                    let g2 = Helicoid::of(&s1.wheel, 0.0);
                    let g3 = Helicoid::of(&s2.pinion, 0.0);
                    let (r2, r3) = (g2.radius(0.4), g3.radius(0.6));
                    let c3 = g2.centreline(0, y2, r2) + d.mounting_angle_deg.to_radians()
                        - g3.centreline(0, y3, r3);
                    let g3 = Helicoid::of(&s2.pinion, c3);
                    let mid2 = g2.centreline(0, 0.0, r2).to_degrees();
                    let mid3 = g3.centreline(0, 0.0, r3).to_degrees();
                    let gap = cycle_gap(mid3 - mid2, p.mid_face_angle_deg, d.period_deg);
                    worst_angle = worst_angle.max(gap);
                    assert!(
                        gap < 1e-9,
                        "mid-face {} vs {}",
                        mid3 - mid2,
                        p.mid_face_angle_deg
                    );
                    let sign = case.rotation.sign();
                    let alpha_1 = 17.0;
                    let alpha_2 = alpha_1 + sign * lambda;
                    let (beta_2, beta_3) = (sign * mid2, sign * mid3);
                    let theta_1 = alpha_1 - beta_2 + sigma_1 * 360.0 / z2;
                    let theta_2 = alpha_2 - beta_3 + sigma_2 * 360.0 / z3;
                    let got = z3 * (theta_2 - theta_1) / 360.0;
                    // As an angle of gear 3: cycles times 360 / z3 deg.
                    let gap = cycle_gap(got, phi2, d.phasing_range) * 360.0 / z3;
                    worst = worst.max(gap);
                    assert!(gap < 1e-9, "{case:?} {planes:?} {lambda} {phi2}: {got}");
                }
            }
        }
    }
    eprintln!(
        "helical assembled shaft: worst phi_2 discrepancy {worst:e} deg of gear 3, \
         mid-face angle {worst_angle:e} deg"
    );
}

/// Moving gear 2's plane by `dy` towards face A changes the dimension by
/// `-h_2 2 dy tan(beta) / d_2`, gear 3's by `+h_3 2 dy tan(beta) / d_3`
/// (deg, forward direction of rotation), for each hand and in every case.
#[test]
fn moving_a_plane_turns_the_dimension_by_the_helix_advance() {
    use TransversePlane::OffsetMm;
    for hands in [
        [Hand::Right, Hand::Right],
        [Hand::Left, Hand::Left],
        [Hand::Right, Hand::Left],
        [Hand::Left, Hand::Right],
    ] {
        let (s1, s2) = train([25, 40, 20, 32], [2.0, 2.0], [20.0, 18.0], hands, [0.0; 4]);
        let (d2, d3) = (
            2.0 * s1.wheel.pitch_radius_mm,
            2.0 * s2.pinion.pitch_radius_mm,
        );
        let adv =
            |dy: f64, beta: f64, d: f64| (2.0 * dy * beta.to_radians().tan() / d).to_degrees();
        for case in all_cases() {
            let at = |y2: f64, y3: f64| {
                let planes = DatumPlanes {
                    gear2: OffsetMm(y2),
                    gear3: OffsetMm(y3),
                };
                mounting_datum_in_planes(&s1, &s2, 180.0, 0.21, case, 0.01, &planes).unwrap()
            };
            let base = at(-2.0, 4.0);
            let p = base.period_deg;
            for dy in [0.5, -3.0, 1.75] {
                let want2 = -h(hands[0]) * adv(dy, 20.0, d2);
                let want3 = h(hands[1]) * adv(dy, 18.0, d3);
                assert!(want2.abs() < p / 2.0 && want3.abs() < p / 2.0);
                let moved2 = at(-2.0 + dy, 4.0);
                let moved3 = at(-2.0, 4.0 + dy);
                let got2 = circular_diff(moved2.mounting_angle_deg, base.mounting_angle_deg, p);
                let got3 = circular_diff(moved3.mounting_angle_deg, base.mounting_angle_deg, p);
                assert!(
                    (got2 - want2).abs() < 1e-9,
                    "{hands:?} {dy}: {got2} vs {want2}"
                );
                assert!(
                    (got3 - want3).abs() < 1e-9,
                    "{hands:?} {dy}: {got3} vs {want3}"
                );
                // The unreduced correction carries the sign without wrapping.
                let c = |d: &MountingDatum| d.planes.as_ref().unwrap().correction_deg;
                assert!((c(&moved2) - c(&base) - want2).abs() < 1e-12);
                assert!((c(&moved3) - c(&base) - want3).abs() < 1e-12);
                // The same shaft has the same phasing whatever the planes.
                let planes = DatumPlanes {
                    gear2: OffsetMm(-2.0 + dy),
                    gear3: OffsetMm(4.0),
                };
                let back = phi2_from_mounting_in_planes(
                    &s1,
                    &s2,
                    180.0,
                    moved2.mounting_angle_deg,
                    case,
                    &planes,
                )
                .unwrap();
                assert!(cycle_gap(back, 0.21, base.phasing_range) < 1e-12);
                assert!(
                    cycle_gap(
                        moved2.phi2_for_angle(moved2.mounting_angle_deg).unwrap(),
                        0.21,
                        base.phasing_range
                    ) < 1e-12
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The phasing periodicity for helical gears: the dimension repeats with
    /// `Phi_2` in `phi_2`, and on the assembled 3-D shaft every pair (tooth
    /// of gear 2, tooth of gear 3) in the chosen planes is the dimension
    /// apart modulo `360 / lcm(z2, z3)` and gives the same `phi_2`.
    #[test]
    fn helical_mounting_angle_has_the_gcd_period(
        z2 in 20u32..56,
        z3 in 17u32..40,
        beta2 in 5.0f64..40.0,
        beta3 in 5.0f64..40.0,
        right2 in any::<bool>(),
        right3 in any::<bool>(),
        y2 in -20.0f64..20.0,
        y3 in -20.0f64..20.0,
        phi2 in 0.0f64..1.0,
        lambda in -180.0f64..360.0,
    ) {
        let hand = |r: bool| if r { Hand::Right } else { Hand::Left };
        let (s1, s2) = train(
            [25, z2, z3, 50],
            [2.0, 2.0],
            [beta2, beta3],
            [hand(right2), hand(right3)],
            [0.0; 4],
        );
        prop_assume!(!s1.interference && !s2.interference);
        let planes = DatumPlanes {
            gear2: TransversePlane::OffsetMm(y2),
            gear3: TransversePlane::OffsetMm(y3),
        };
        let case = OperatingCase::NORMAL;
        let d = mounting_datum_in_planes(&s1, &s2, lambda, phi2, case, 1e-4, &planes).unwrap();
        let p = d.period_deg;
        let lcm = crate::phasing::lcm(u64::from(z2), u64::from(z3)) as f64;
        prop_assert!((p - 360.0 / lcm).abs() < 1e-12);
        for k in [1.0, 2.0, -1.0] {
            let again = mounting_datum_in_planes(
                &s1, &s2, lambda, phi2 + k * d.phasing_range, case, 1e-4, &planes,
            )
            .unwrap();
            prop_assert!(cycle_gap(again.mounting_angle_deg, d.mounting_angle_deg, p) < 1e-9);
        }
        let g2 = Helicoid::of(&s1.wheel, 0.0);
        let g3 = Helicoid::of(&s2.pinion, 0.0);
        let (r2, r3) = (g2.radius(0.5), g3.radius(0.5));
        let c3 = g2.centreline(0, y2, r2) + d.mounting_angle_deg.to_radians()
            - g3.centreline(0, y3, r3);
        let g3 = Helicoid::of(&s2.pinion, c3);
        let a2: Vec<f64> = (0..z2).map(|k| g2.centreline(k, y2, r2).to_degrees()).collect();
        let a3: Vec<f64> = (0..z3).map(|k| g3.centreline(k, y3, r3).to_degrees()).collect();
        for (i, x2) in a2.iter().enumerate() {
            for (j, x3) in a3.iter().enumerate() {
                let pair = x3 - x2;
                prop_assert!(
                    cycle_gap(pair, d.mounting_angle_deg, p) < 1e-9,
                    "teeth {} and {}: {} vs {} mod {}", i, j, pair, d.mounting_angle_deg, p
                );
                if (i + j) % 97 == 0 {
                    let phi = d.phi2_for_angle(pair).unwrap();
                    prop_assert!(cycle_gap(phi, phi2, d.phasing_range) < 1e-9);
                }
            }
        }
    }
}

/// Spur designs are unchanged: explicit planes change nothing, record
/// nothing, and the JSON has no `planes` key; `beta = 0` built through
/// `Gear::helical` is the same spur datum.
#[test]
fn spur_designs_carry_no_planes() {
    let (s1, s2) = ev();
    let planes = DatumPlanes {
        gear2: TransversePlane::Face {
            face: super::Face::A,
            face_width_mm: 20.0,
        },
        gear3: TransversePlane::OffsetMm(-7.0),
    };
    for phi2 in [0.0, 0.1, 0.37] {
        let d = mounting_datum(&s1, &s2, 180.0, phi2, OperatingCase::NORMAL, 0.05).unwrap();
        let e =
            mounting_datum_in_planes(&s1, &s2, 180.0, phi2, OperatingCase::NORMAL, 0.05, &planes)
                .unwrap();
        assert_eq!(d, e);
        assert!(d.planes.is_none());
        assert!(!d.drawing_note.contains("transverse"));
        let json = serde_json::to_value(&d).unwrap();
        assert!(json.get("planes").is_none());
        let z = train(
            [25, 40, 20, 32],
            [2.0, 2.0],
            [0.0, 0.0],
            [Hand::Right; 2],
            [0.0; 4],
        );
        let f = mounting_datum(&z.0, &z.1, 180.0, phi2, OperatingCase::NORMAL, 0.05).unwrap();
        assert_eq!(d, f);
    }
    let d = mounting_datum(&s1, &s2, 180.0, 0.0, OperatingCase::NORMAL, 0.05).unwrap();
    assert!(d.drawing_note.starts_with(
        "Tooth centreline of gear 3 at 3.952 deg from the tooth centreline of gear 2, \
         measured in the forward direction"
    ));
}

/// The drawing note names the planes; the JSON carries them; bad planes are
/// errors naming the field.
#[test]
fn helical_note_names_the_planes() {
    let (s1, s2) = trains().remove(0);
    let n = OperatingCase::NORMAL;
    let d = mounting_datum(&s1, &s2, 180.0, 0.0, n, 0.05).unwrap();
    eprintln!("{}", d.drawing_note);
    assert!(d.drawing_note.contains(
        "from the tooth centreline of gear 2, tooth centrelines taken in the mid-face transverse \
         planes of gear 2 and gear 3 (helices: gear 2 20 deg right hand, gear 3 18 deg right hand), \
         measured in the forward direction of rotation"
    ));
    assert!(!d.drawing_note.contains("face A"));
    let json = serde_json::to_value(&d).unwrap();
    assert_eq!(json["planes"]["gear2"]["plane"], "mid_face");
    assert_eq!(json["planes"]["gear3"]["hand"], "right");
    let back: MountingDatum = serde_json::from_value(json).unwrap();
    assert_eq!(back, d);
    let planes = DatumPlanes {
        gear2: TransversePlane::Face {
            face: super::Face::A,
            face_width_mm: 20.0,
        },
        gear3: TransversePlane::OffsetMm(-5.5),
    };
    let d = mounting_datum_in_planes(&s1, &s2, 180.0, 0.0, n, 0.05, &planes).unwrap();
    eprintln!("{}", d.drawing_note);
    for words in [
        "tooth centrelines taken in the transverse plane of face A of gear 2, 10 mm from its mid-face, \
         and in the transverse plane of gear 3 5.5 mm from its mid-face towards face B",
        "face A: the face from which the intermediate shaft is seen turning counter-clockwise in its \
         forward direction of rotation",
    ] {
        assert!(d.drawing_note.contains(words), "{}", d.drawing_note);
    }
    // Stage 2 spur: gear 3's plane does not matter and the note says so.
    let mixed = train(
        [25, 40, 20, 32],
        [2.0, 2.0],
        [20.0, 0.0],
        [Hand::Left; 2],
        [0.0; 4],
    );
    let d = mounting_datum_in_planes(&mixed.0, &mixed.1, 180.0, 0.0, n, 0.05, &planes).unwrap();
    assert!(d.drawing_note.contains(
        "and in any transverse plane of gear 3 (helices: gear 2 20 deg left hand, gear 3 spur"
    ));
    assert_eq!(d.planes.as_ref().unwrap().gear3.centreline_turn_deg, 0.0);
    let field = |e: Error| match e {
        Error::Invalid { field, .. } => field,
        other => panic!("{other}"),
    };
    let bad = |planes: DatumPlanes| {
        field(mounting_datum_in_planes(&s1, &s2, 180.0, 0.0, n, 0.05, &planes).unwrap_err())
    };
    assert_eq!(
        bad(DatumPlanes {
            gear2: TransversePlane::OffsetMm(f64::NAN),
            gear3: TransversePlane::MidFace,
        }),
        "planes.gear2.offset_mm"
    );
    assert_eq!(
        bad(DatumPlanes {
            gear2: TransversePlane::MidFace,
            gear3: TransversePlane::Face {
                face: super::Face::B,
                face_width_mm: 0.0
            },
        }),
        "planes.gear3.face_width_mm"
    );
}

/// The figures of docs/mounting-datum.md, "Helical gears".
#[test]
fn helical_worked_example() {
    // A 20 deg right-hand gear 2 of d = 200 mm (z = 40, m_n = 5 cos 20 deg):
    // mid-face to face A at b/2 = 15 mm.
    let m_n = 5.0 * 20f64.to_radians().cos();
    let g = gear(40, m_n, 0.0, 20.0, Hand::Right);
    assert!((2.0 * g.pitch_radius_mm - 200.0).abs() < 1e-9);
    let turn = centreline_turn_deg(&g, 15.0);
    eprintln!("d = 200, beta = 20, y = 15: {turn:.6} deg");
    assert!((turn - EX_TURN).abs() < 5e-7, "{turn}");
    // The helical spur reducer.
    let (s1, s2) = trains().remove(0);
    let n = OperatingCase::NORMAL;
    let d = mounting_datum(&s1, &s2, 180.0, 0.0, n, 0.05).unwrap();
    let faces = DatumPlanes {
        gear2: TransversePlane::Face {
            face: super::Face::A,
            face_width_mm: 20.0,
        },
        gear3: TransversePlane::Face {
            face: super::Face::A,
            face_width_mm: 24.0,
        },
    };
    let a = mounting_datum_in_planes(&s1, &s2, 180.0, 0.0, n, 0.05, &faces).unwrap();
    let pa = a.planes.as_ref().unwrap();
    eprintln!(
        "d2 {:.6} d3 {:.6} sigma1 {:.6} sigma2 {:.6} mid {:.6} | turn2 {:.6} turn3 {:.6} corr {:.6} faces A {:.6}",
        pa.gear2.reference_diameter_mm,
        pa.gear3.reference_diameter_mm,
        d.sigma_1,
        d.sigma_2,
        d.mounting_angle_deg,
        pa.gear2.centreline_turn_deg,
        pa.gear3.centreline_turn_deg,
        pa.correction_deg,
        a.mounting_angle_deg
    );
    eprintln!("{}", a.drawing_note);
    let close = |x: f64, y: f64| (x - y).abs() < 5e-6;
    assert!(close(d.sigma_1, EX_SIGMA1) && close(d.sigma_2, EX_SIGMA2));
    assert!(
        close(d.mounting_angle_deg, EX_MID),
        "{}",
        d.mounting_angle_deg
    );
    assert!(close(pa.gear2.centreline_turn_deg, EX_TURN2));
    assert!(close(pa.gear3.centreline_turn_deg, EX_TURN3));
    assert!(
        close(a.mounting_angle_deg, EX_FACES_A),
        "{}",
        a.mounting_angle_deg
    );
}

const EX_TURN: f64 = 3.128094;
const EX_SIGMA1: f64 = 0.465750;
const EX_SIGMA2: f64 = 0.971592;
const EX_MID: f64 = 4.296899;
const EX_TURN2: f64 = 4.899078;
const EX_TURN3: f64 = 10.623222;
const EX_FACES_A: f64 = 1.021043;

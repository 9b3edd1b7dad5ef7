//! Tests of the mounting datum. The reference for `sigma` is a direct
//! geometric construction ([`Construction`]) that shares nothing with
//! [`stage_sigma`] but the gear data: involute flanks built point by point
//! at their angular positions, rotated kinematically, contact found by root
//! finding.

use super::*;
use crate::geometry::Gear;

type V = [f64; 2];

fn e(a: f64) -> V {
    [a.cos(), a.sin()]
}
fn e_perp(a: f64) -> V {
    [-a.sin(), a.cos()]
}
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn norm(a: V) -> f64 {
    dot(a, a).sqrt()
}
fn polar(a: V) -> f64 {
    a[1].atan2(a[0])
}

/// Root of `f` in `[lo, hi]` by bisection to the last bit; `None` without a
/// sign change.
fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> Option<f64> {
    let (flo, fhi) = (f(lo), f(hi));
    if flo == 0.0 {
        return Some(lo);
    }
    if fhi == 0.0 {
        return Some(hi);
    }
    if (flo > 0.0) == (fhi > 0.0) {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (f(mid) > 0.0) == (flo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// `x` on the unit circle of cycles, distance to `y`.
fn cycle_gap(x: f64, y: f64, period: f64) -> f64 {
    circular_diff(x, y, period).abs()
}

/// One gear of the construction, from its rack data only: reference radius
/// `m z / 2`, base radius, tip radius `r + (1 + x) m`, and the flank's base
/// point from the reference-circle thickness `s = m (pi/2 + 2 x tan alpha)`.
/// A helical gear is its transverse section: the rack of normal module
/// `m_n` and angle `alpha_n` cut at `beta` has `m_t = m_n / cos(beta)`,
/// `tan(alpha_t) = tan(alpha_n) / cos(beta)` and the thickness
/// `s_n / cos(beta) = m_t (pi/2 + 2 x tan(alpha_n))`; addendum and shift stay
/// `(1 + x) m_n`.
struct Body {
    centre: V,
    base_radius: f64,
    tip_radius: f64,
    z: f64,
    /// Angle from the tooth centreline to the flank's start on the base circle.
    base_half_angle: f64,
}

impl Body {
    fn of(gear: &Gear, centre: V) -> Body {
        let (m, z, x) = (gear.module_mm, f64::from(gear.teeth), gear.profile_shift);
        let alpha_n = gear.pressure_angle_rad;
        let beta = gear.helix_angle_rad;
        let (m_t, alpha) = if beta == 0.0 {
            (m, alpha_n)
        } else {
            (m / beta.cos(), (alpha_n.tan() / beta.cos()).atan())
        };
        let r = m_t * z / 2.0;
        let s = m_t * (PI / 2.0 + 2.0 * x * alpha_n.tan());
        Body {
            centre,
            base_radius: r * alpha.cos(),
            tip_radius: r + (1.0 + x) * m,
            z,
            base_half_angle: s / (2.0 * r) + (alpha.tan() - alpha),
        }
    }

    /// World point of the counter-clockwise flank of the tooth whose
    /// centreline is at world angle `c`: the involute unwound by `t` rad from
    /// its base point, a string tangent to the base circle at `c + b - t`.
    fn flank(&self, c: f64, t: f64) -> V {
        let psi = c + self.base_half_angle - t;
        let (p, q) = (e(psi), e_perp(psi));
        [
            self.centre[0] + self.base_radius * (p[0] + t * q[0]),
            self.centre[1] + self.base_radius * (p[1] + t * q[1]),
        ]
    }

    fn tip_parameter(&self) -> f64 {
        ((self.tip_radius / self.base_radius).powi(2) - 1.0).sqrt()
    }
}

/// A driving gear at the origin turning counter-clockwise and a driven gear
/// at `(0, a)` turning clockwise, `theta_driven = -theta_driver z_d / z_n`.
/// The driver pushes with the counter-clockwise (leading) flank of its teeth;
/// the driven teeth are pushed on their counter-clockwise (trailing) flank.
/// At `theta = 0` tooth 0 of the driver points at the driven centre.
struct Construction {
    driver: Body,
    driven: Body,
    /// Unit normal of the line of action `n . X = r_b(driver)`: the internal
    /// common tangent of the base circles on the side the contact runs.
    normal: V,
    /// World angle of a driven tooth centreline at `theta = 0`, rad.
    offset: f64,
}

impl Construction {
    fn new(driver: &Gear, driven: &Gear, centre_distance_mm: f64) -> Construction {
        let d = Body::of(driver, [0.0, 0.0]);
        let n = Body::of(driven, [0.0, centre_distance_mm]);
        let alpha_w = ((d.base_radius + n.base_radius) / centre_distance_mm).acos();
        let mut c = Construction {
            driver: d,
            driven: n,
            normal: [alpha_w.sin(), alpha_w.cos()],
            offset: 0.0,
        };
        // Place the driven tooth so its loaded flank passes through the
        // driver's contact point at theta = 0.
        let x0 = c.driver_contact(0.0).expect("contact at theta = 0");
        let rel = sub(x0, c.driven.centre);
        let u = ((norm(rel) / c.driven.base_radius).powi(2) - 1.0).sqrt();
        let body = sub(c.driven.flank(0.0, u), c.driven.centre);
        c.offset = polar(rel) - polar(body);
        c
    }

    fn distance_to_line(&self, x: V) -> f64 {
        dot(self.normal, x) - self.driver.base_radius
    }

    /// Where the loaded flank of driver tooth 0 crosses the line of action
    /// at driver rotation `theta` (rad).
    fn driver_contact(&self, theta: f64) -> Option<V> {
        let c = PI / 2.0 + theta;
        let b = &self.driver;
        let t = bisect(0.0, b.tip_parameter(), |t| {
            self.distance_to_line(b.flank(c, t))
        })?;
        Some(b.flank(c, t))
    }

    /// World angle of driven tooth 0's centreline at driver rotation `theta`.
    fn driven_centreline(&self, theta: f64) -> f64 {
        self.offset - theta * self.driver.z / self.driven.z
    }

    /// Where the loaded flank of driven tooth 0 crosses the line of action.
    fn driven_contact(&self, theta: f64) -> Option<V> {
        let c = self.driven_centreline(theta);
        let b = &self.driven;
        // The extended involute: at the start of contact the point is the tip.
        let t = bisect(0.0, 1.05 * b.tip_parameter(), |t| {
            self.distance_to_line(b.flank(c, t))
        })?;
        Some(b.flank(c, t))
    }

    /// Driver rotation (rad) at which pair 0 enters contact: its contact
    /// point reaches the driven gear's tip circle. Also checks that the
    /// driven flank touches there.
    fn start_of_contact(&self) -> f64 {
        let reach = |theta: f64| {
            let x = self
                .driver_contact(theta)
                .expect("driver flank on the line");
            norm(sub(x, self.driven.centre)) - self.driven.tip_radius
        };
        assert!(reach(0.0) < 0.0);
        let step = 2.0 * PI / self.driver.z / 64.0;
        let mut lo = 0.0;
        while reach(lo) < 0.0 {
            lo -= step;
            assert!(lo > -4.0 * PI / self.driver.z, "no start of contact found");
        }
        let theta = bisect(lo, lo + step, reach).expect("bracketed");
        let a = self.driver_contact(theta).unwrap();
        let b = self
            .driven_contact(theta)
            .expect("driven flank on the line");
        assert!(
            norm(sub(a, b)) < 1e-9,
            "flanks apart by {}",
            norm(sub(a, b))
        );
        theta
    }

    /// `sigma` of the driver's and of the driven gear's centreline: how far
    /// (in pitches, own running sense) the nearest centreline is past the
    /// line of centres when pair 0 enters contact.
    fn sigmas(&self) -> (f64, f64) {
        let theta = self.start_of_contact();
        let driver = reduce(theta * self.driver.z / (2.0 * PI), 1.0);
        // Driven turns clockwise; its line-of-centres direction is -pi/2.
        let past = -PI / 2.0 - self.driven_centreline(theta);
        let driven = reduce(past * self.driven.z / (2.0 * PI), 1.0);
        (driver, driven)
    }
}

fn mesh(z1: u32, z2: u32, m: f64, x1: f64, x2: f64) -> Mesh {
    Mesh::new(
        Gear::new(z1, m, 20.0, x1).unwrap(),
        Gear::new(z2, m, 20.0, x2).unwrap(),
    )
    .unwrap()
}

/// Running-sense sigma of gear 2 (in stage 1) and of gear 3 (in stage 2)
/// under `load`, from the geometric construction.
fn intermediate_sigmas(s1: &Mesh, s2: &Mesh, load: LoadFlank) -> (f64, f64) {
    // (pinion, wheel) sigmas of a stage: on coast the wheel drives.
    let sigmas = |m: &Mesh| match load {
        LoadFlank::Drive => Construction::new(&m.pinion, &m.wheel, m.centre_distance_mm).sigmas(),
        LoadFlank::Coast => {
            let (wheel, pinion) =
                Construction::new(&m.wheel, &m.pinion, m.centre_distance_mm).sigmas();
            (pinion, wheel)
        }
    };
    (sigmas(s1).1, sigmas(s2).0)
}

/// Tooth counts and shifts of the comparison, including shifted pairs at
/// the standard and at non-standard centre distances.
fn test_meshes() -> Vec<Mesh> {
    [
        (17, 40, 2.0, 0.0, 0.0),
        (25, 40, 2.0, 0.0, 0.0),
        (20, 32, 2.0, 0.0, 0.0),
        (21, 40, 3.0, 0.0, 0.0),
        (17, 40, 2.0, 0.3, -0.1),
        (25, 40, 2.0, 0.5, 0.2),
        (20, 32, 2.5, 0.4, 0.4),
        (21, 40, 3.0, -0.2, 0.3),
        (20, 32, 2.0, 0.2, -0.2),
        (25, 40, 2.0, -0.3, -0.2),
    ]
    .into_iter()
    .map(|(z1, z2, m, x1, x2)| mesh(z1, z2, m, x1, x2))
    .collect()
}

fn ev() -> (Mesh, Mesh) {
    (mesh(25, 40, 2.0, 0.0, 0.0), mesh(20, 32, 2.0, 0.0, 0.0))
}

#[test]
fn sigma_matches_the_geometric_construction() {
    let mut worst: f64 = 0.0;
    for m in test_meshes() {
        assert!(!m.interference);
        // Drive: gear 1 (pinion) drives. Stage 1: the intermediate gear is the
        // driven wheel; stage 2: the intermediate gear is the driving pinion.
        let drive = Construction::new(&m.pinion, &m.wheel, m.centre_distance_mm);
        let (s_driver, s_driven) = drive.sigmas();
        // Coast: the wheel drives the pinion on the other flanks.
        let coast = Construction::new(&m.wheel, &m.pinion, m.centre_distance_mm);
        let (c_driver, c_driven) = coast.sigmas();
        let cases = [
            (Stage::One, LoadFlank::Drive, s_driven),
            (Stage::Two, LoadFlank::Drive, s_driver),
            (Stage::One, LoadFlank::Coast, c_driver),
            (Stage::Two, LoadFlank::Coast, c_driven),
        ];
        for (stage, load, geometric) in cases {
            let s = stage_sigma(&m, stage, load).unwrap();
            let gap = cycle_gap(s.sigma, geometric, 1.0);
            worst = worst.max(gap);
            assert!(
                gap < 1e-9,
                "{}/{} x = {}/{} {stage:?} {load:?}: formula {} construction {geometric}",
                m.pinion.teeth,
                m.wheel.teeth,
                m.pinion.profile_shift,
                m.wheel.profile_shift,
                s.sigma
            );
        }
    }
    eprintln!("sigma: worst |formula - construction| = {worst:e} cycles");
}

#[test]
fn sigma_parts_against_known_values() {
    for m in test_meshes() {
        let drive1 = stage_sigma(&m, Stage::One, LoadFlank::Drive).unwrap();
        let drive2 = stage_sigma(&m, Stage::Two, LoadFlank::Drive).unwrap();
        // The drive approach is the mesh's pitch-point position.
        assert!((drive1.approach_cycles - m.pitch_point_roll()).abs() < 1e-12);
        assert!((drive2.approach_cycles - m.pitch_point_roll()).abs() < 1e-12);
        assert!(!drive1.intermediate_drives && drive2.intermediate_drives);
        // Zero backlash: the two working-circle thicknesses fill the pitch.
        let sum = drive1.flank_offset_cycles + drive2.flank_offset_cycles;
        assert!((sum - 0.5).abs() < 1e-12, "{sum}");
        // Drive + coast approach = the whole path of contact.
        let coast1 = stage_sigma(&m, Stage::One, LoadFlank::Coast).unwrap();
        assert!((drive1.approach_cycles + coast1.approach_cycles - m.contact_ratio).abs() < 1e-12);
        if m.pinion.profile_shift == 0.0 && m.wheel.profile_shift == 0.0 {
            assert!((drive1.flank_offset_cycles - 0.25).abs() < 1e-12);
            assert!((drive2.flank_offset_cycles - 0.25).abs() < 1e-12);
        }
    }
}

/// The datum against the phase definitions of docs/mounting-datum.md directly: with gear 2 at
/// `beta_2 = 0` and gear 3 at the datum angle, put each stage's start of
/// contact where the construction says and read `phi_2` off the two instants,
/// `phi_2 = z3 (theta_2 - theta_1) / 360 mod Phi_2`, in the running sense.
#[test]
fn datum_reproduces_the_phasing_of_the_assembled_shaft() {
    let trains = [
        ev(),
        (mesh(21, 40, 3.0, 0.0, 0.0), mesh(20, 27, 3.0, 0.0, 0.0)),
        (mesh(17, 40, 2.0, 0.3, -0.1), mesh(25, 40, 2.0, 0.5, 0.2)),
    ];
    let cases = [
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
    ];
    let mut worst: f64 = 0.0;
    for (s1, s2) in &trains {
        let (z2, z3) = (f64::from(s1.wheel.teeth), f64::from(s2.pinion.teeth));
        for case in cases {
            let (sigma_1, sigma_2) = intermediate_sigmas(s1, s2, case.load);
            for (lambda, phi2) in [(180.0, 0.0), (180.0, 0.137), (63.5, 0.71), (0.0, 0.3)] {
                let d = mounting_datum(s1, s2, lambda, phi2, case, 0.01).unwrap();
                let sign = case.rotation.sign();
                let alpha_1 = 17.0;
                let alpha_2 = alpha_1 + sign * lambda;
                let (beta_2, beta_3) = (0.0, sign * d.mounting_angle_deg);
                let theta_1 = alpha_1 - beta_2 + sigma_1 * 360.0 / z2;
                let theta_2 = alpha_2 - beta_3 + sigma_2 * 360.0 / z3;
                let got = z3 * (theta_2 - theta_1) / 360.0;
                let gap = cycle_gap(got, phi2, d.phasing_range);
                worst = worst.max(gap);
                assert!(gap < 1e-9, "{case:?} {lambda} {phi2}: {got} vs {phi2}");
            }
        }
    }
    eprintln!("assembled shaft: worst phi_2 discrepancy = {worst:e} cycles");
}

#[test]
fn mounting_angle_is_periodic_and_moves_against_rotation() {
    let (s1, s2) = ev();
    for case in [
        OperatingCase::NORMAL,
        OperatingCase {
            rotation: Rotation::Reverse,
            load: LoadFlank::Coast,
        },
    ] {
        let at = |phi2: f64| {
            mounting_datum(&s1, &s2, 180.0, phi2, case, 0.05)
                .unwrap()
                .mounting_angle_deg
        };
        let d0 = mounting_datum(&s1, &s2, 180.0, 0.0, case, 0.05).unwrap();
        let (range, p) = (d0.phasing_range, d0.period_deg);
        assert!((range - 0.5).abs() < 1e-15 && (p - 9.0).abs() < 1e-12);
        for k in 0..20 {
            let phi2 = k as f64 * 0.0517;
            for shift in [range, 2.0 * range, 1.0, -range] {
                assert!(cycle_gap(at(phi2 + shift), at(phi2), p) < 1e-9);
            }
            // d(beta_3 - beta_2) = -(360 / z3) d(phi_2) in the running sense.
            let dphi = 0.0123;
            let want = -case.rotation.sign() * 360.0 / 20.0 * dphi;
            let got = circular_diff(at(phi2 + dphi), at(phi2), p);
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
            let a = at(phi2);
            assert!((0.0..p).contains(&a));
        }
    }
}

#[test]
fn inverse_round_trips() {
    let (s1, s2) = ev();
    for case in [
        OperatingCase::NORMAL,
        OperatingCase {
            rotation: Rotation::Reverse,
            load: LoadFlank::Drive,
        },
        OperatingCase {
            rotation: Rotation::Forward,
            load: LoadFlank::Coast,
        },
    ] {
        for (lambda, phi2) in [(180.0, 0.0), (180.0, 0.31), (-40.0, 0.49), (725.0, 0.77)] {
            let d = mounting_datum(&s1, &s2, lambda, phi2, case, 0.05).unwrap();
            let back = d.phi2_for_angle(d.mounting_angle_deg).unwrap();
            assert!(cycle_gap(back, phi2, d.phasing_range) < 1e-12);
            assert!((0.0..d.phasing_range).contains(&back));
            let free = phi2_from_mounting(&s1, &s2, lambda, d.mounting_angle_deg, case).unwrap();
            assert!((free - back).abs() < 1e-12);
            // Angle -> phi2 -> angle, for angles anywhere (not only reduced).
            for angle in [0.0, 3.3, 8.999, 191.25, -12.0] {
                let phi = d.phi2_for_angle(angle).unwrap();
                let again = mounting_datum(&s1, &s2, lambda, phi, case, 0.05).unwrap();
                assert!(cycle_gap(again.mounting_angle_deg, angle, d.period_deg) < 1e-9);
            }
        }
    }
}

#[test]
fn reversing_the_same_assembly_mirrors_the_phasing() {
    // Forward: D = L + P (O - phi); reverse, same drive flanks in the running
    // sense: -D = -L + P (O - phi'), so phi' = 2 O - phi (mod Phi_2).
    let (s1, s2) = ev();
    let rev = OperatingCase {
        rotation: Rotation::Reverse,
        load: LoadFlank::Drive,
    };
    for phi2 in [0.0, 0.1, 0.37] {
        let d = mounting_datum(&s1, &s2, 180.0, phi2, OperatingCase::NORMAL, 0.05).unwrap();
        let reversed = phi2_from_mounting(&s1, &s2, 180.0, d.mounting_angle_deg, rev).unwrap();
        let o = d.sigma_2 - 40f64.recip() * 20.0 * d.sigma_1;
        assert!(cycle_gap(reversed, 2.0 * o - phi2, d.phasing_range) < 1e-12);
    }
}

#[test]
fn rounding_to_a_spline_gives_a_reachable_phasing() {
    let (s1, s2) = ev();
    let d = mounting_datum(&s1, &s2, 180.0, 0.2, OperatingCase::NORMAL, 0.05).unwrap();
    let l = 40; // lcm(40, 20)
    for (teeth, origin) in [
        (24, 0.0),
        (23, 0.0),
        (25, 1.3),
        (7, -2.0),
        (40, 0.0),
        (37, 0.4),
    ] {
        let r = d
            .round_to(Resolution::Spline {
                teeth,
                origin_deg: origin,
            })
            .unwrap();
        let k = r.spline_position.unwrap();
        assert!(k < teeth);
        let pos = origin + f64::from(k) * 360.0 / f64::from(teeth);
        assert!(cycle_gap(r.angle_deg, pos, d.period_deg) < 1e-9);
        // The phasing returned is the one this spline position produces.
        let back = mounting_datum(&s1, &s2, 180.0, r.phi2, OperatingCase::NORMAL, 0.05).unwrap();
        assert!(cycle_gap(back.mounting_angle_deg, pos, d.period_deg) < 1e-9);
        let spacing = 360.0 / crate::phasing::lcm(u64::from(teeth), l) as f64;
        assert!((r.reachable_spacing_deg - spacing).abs() < 1e-12);
        assert!(r.error_deg.abs() <= spacing / 2.0 + 1e-9, "{r:?}");
        assert!(
            (circular_diff(r.angle_deg, d.mounting_angle_deg, d.period_deg) - r.error_deg).abs()
                < 1e-12
        );
    }
    // A spline whose positions coincide with whole teeth reaches one state only.
    let r = d
        .round_to(Resolution::Spline {
            teeth: 40,
            origin_deg: 0.0,
        })
        .unwrap();
    assert!(r.angle_deg.abs() < 1e-9 || (d.period_deg - r.angle_deg) < 1e-9);
}

#[test]
fn rounding_to_a_step() {
    let (s1, s2) = ev();
    for phi2 in [0.0, 0.013, 0.25, 0.4999] {
        let d = mounting_datum(&s1, &s2, 180.0, phi2, OperatingCase::NORMAL, 0.05).unwrap();
        for step in [0.1, 0.25, 0.7, 9.0] {
            let r = d.round_to(Resolution::StepDeg(step)).unwrap();
            let k = r.angle_deg / step;
            assert!((k - k.round()).abs() < 1e-9, "{r:?}");
            assert!(r.angle_deg < d.period_deg);
            assert!(r.error_deg.abs() <= step / 2.0 + 1e-9, "{step}: {r:?}");
            let back = d.phi2_for_angle(r.angle_deg).unwrap();
            assert!((back - r.phi2).abs() < 1e-15);
        }
    }
}

#[test]
fn change_without_layout_angle() {
    let (s1, s2) = ev();
    for rotation in [Rotation::Forward, Rotation::Reverse] {
        let case = OperatingCase {
            rotation,
            load: LoadFlank::Drive,
        };
        let zero = mounting_datum(&s1, &s2, 180.0, 0.0, case, 0.05).unwrap();
        for phi2 in [0.0, 0.07, 0.33, 0.6] {
            let c = mounting_change(40, 20, phi2, rotation).unwrap();
            assert!(!c.absolute_defined);
            assert!(c.note.contains("only the change"));
            let d = mounting_datum(&s1, &s2, 180.0, phi2, case, 0.05).unwrap();
            let diff = circular_diff(d.mounting_angle_deg, zero.mounting_angle_deg, c.period_deg);
            assert!(cycle_gap(c.change_deg, diff, c.period_deg) < 1e-9);
        }
    }
    let rule = crate::phasing::PhasingRule::new(40, 20);
    let c = mounting_change(40, 20, 0.1, Rotation::Forward).unwrap();
    assert!((c.period_deg - rule.mounting_angle_period_deg).abs() < 1e-12);
    assert!(cycle_gap(c.change_deg, -rule.mounting_angle_deg(0.1), c.period_deg) < 1e-12);
}

/// The worked example of docs/mounting-datum.md.
#[test]
fn spur_reducer_example() {
    let (s1, s2) = ev();
    let d = mounting_datum(&s1, &s2, 180.0, 0.0, OperatingCase::NORMAL, 0.05).unwrap();
    let a1 = stage_sigma(&s1, Stage::One, LoadFlank::Drive).unwrap();
    let a2 = stage_sigma(&s2, Stage::Two, LoadFlank::Drive).unwrap();
    let coast = OperatingCase {
        rotation: Rotation::Forward,
        load: LoadFlank::Coast,
    };
    let c1 = stage_sigma(&s1, Stage::One, LoadFlank::Coast).unwrap();
    let c2 = stage_sigma(&s2, Stage::Two, LoadFlank::Coast).unwrap();
    let dc = mounting_datum(&s1, &s2, 180.0, 0.0, coast, 0.05).unwrap();
    let coast_phi = phi2_from_mounting(&s1, &s2, 180.0, d.mounting_angle_deg, coast).unwrap();
    let rev = OperatingCase {
        rotation: Rotation::Reverse,
        load: LoadFlank::Drive,
    };
    let rev_phi = phi2_from_mounting(&s1, &s2, 180.0, d.mounting_angle_deg, rev).unwrap();
    let d1 = mounting_datum(&s1, &s2, 180.0, 0.1, OperatingCase::NORMAL, 0.05).unwrap();
    let r = d1
        .round_to(Resolution::Spline {
            teeth: 23,
            origin_deg: 0.0,
        })
        .unwrap();
    eprintln!(
        "rho1 {:.6} f2 {:.6} sigma1 {:.6} | rho2 {:.6} f3 {:.6} sigma2 {:.6}",
        a1.approach_cycles,
        a1.flank_offset_cycles,
        a1.sigma,
        a2.approach_cycles,
        a2.flank_offset_cycles,
        a2.sigma
    );
    eprintln!(
        "coast: rho1' {:.6} sigma1 {:.6} rho2' {:.6} sigma2 {:.6}; angle {:.6}",
        c1.approach_cycles, c1.sigma, c2.approach_cycles, c2.sigma, dc.mounting_angle_deg
    );
    eprintln!(
        "phi2=0: {:.6} deg; phi2=0.1: {:.6} deg; same shaft in coast phi2 = {:.6}, reverse {:.6}",
        d.mounting_angle_deg, d1.mounting_angle_deg, coast_phi, rev_phi
    );
    eprintln!("spline 23: {r:?}");
    eprintln!("{}", d.drawing_note);
    // Figures quoted in docs/mounting-datum.md.
    let close = |x: f64, y: f64| (x - y).abs() < 5e-6;
    assert!(close(a1.approach_cycles, EV_RHO1), "{}", a1.approach_cycles);
    assert!(close(a2.approach_cycles, EV_RHO2), "{}", a2.approach_cycles);
    assert!(close(a1.sigma, EV_SIGMA1) && close(a2.sigma, EV_SIGMA2));
    assert!(
        close(d.mounting_angle_deg, EV_ANGLE0),
        "{}",
        d.mounting_angle_deg
    );
    assert!(close(d1.mounting_angle_deg, EV_ANGLE01));
    assert!(d.drawing_note.contains("at 3.952 deg") && d.drawing_note.contains("+/- 0.050 deg"));
    assert!(d.drawing_note.contains("Lambda = 180 deg"));
}

const EV_RHO1: f64 = 0.856767;
const EV_RHO2: f64 = 0.833821;
const EV_SIGMA1: f64 = 0.393233;
const EV_SIGMA2: f64 = 0.916179;
const EV_ANGLE0: f64 = 3.952125;
const EV_ANGLE01: f64 = 2.152125;

#[test]
fn bad_input_names_the_field() {
    let field = |e: Error| match e {
        Error::Invalid { field, .. } => field,
        other => panic!("{other}"),
    };
    let (s1, s2) = ev();
    let n = OperatingCase::NORMAL;
    assert_eq!(
        field(mounting_datum(&s1, &s2, 180.0, f64::NAN, n, 0.05).unwrap_err()),
        "phi2"
    );
    assert_eq!(
        field(mounting_datum(&s1, &s2, f64::INFINITY, 0.0, n, 0.05).unwrap_err()),
        "layout_angle_deg"
    );
    assert_eq!(
        field(mounting_datum(&s1, &s2, 180.0, 0.0, n, 4.5).unwrap_err()),
        "tolerance_deg"
    );
    assert_eq!(
        field(mounting_datum(&s1, &s2, 180.0, 0.0, n, 0.0).unwrap_err()),
        "tolerance_deg"
    );
    assert_eq!(
        field(phi2_from_mounting(&s1, &s2, 180.0, f64::NAN, n).unwrap_err()),
        "mounting_angle_deg"
    );
    let bad = mesh(12, 60, 3.0, 0.0, 0.0);
    assert!(bad.interference);
    assert_eq!(
        field(mounting_datum(&bad, &s2, 180.0, 0.0, n, 0.05).unwrap_err()),
        "stage1.interference"
    );
    assert_eq!(
        field(stage_sigma(&bad, Stage::Two, LoadFlank::Drive).unwrap_err()),
        "stage2.interference"
    );
    let d = mounting_datum(&s1, &s2, 180.0, 0.0, n, 0.05).unwrap();
    assert_eq!(
        field(d.round_to(Resolution::StepDeg(0.0)).unwrap_err()),
        "resolution.step_deg"
    );
    assert_eq!(
        field(d.round_to(Resolution::StepDeg(10.0)).unwrap_err()),
        "resolution.step_deg"
    );
    assert_eq!(
        field(
            d.round_to(Resolution::Spline {
                teeth: 0,
                origin_deg: 0.0
            })
            .unwrap_err()
        ),
        "resolution.spline_teeth"
    );
    assert_eq!(
        field(
            d.round_to(Resolution::Spline {
                teeth: 12,
                origin_deg: f64::NAN
            })
            .unwrap_err()
        ),
        "resolution.origin_deg"
    );
    assert_eq!(
        field(mounting_change(0, 20, 0.0, Rotation::Forward).unwrap_err()),
        "z2"
    );
    assert_eq!(
        field(mounting_change(40, 20, f64::NAN, Rotation::Forward).unwrap_err()),
        "phi2"
    );
    assert_eq!(
        field(d.phi2_for_angle(f64::INFINITY).unwrap_err()),
        "mounting_angle_deg"
    );
}

mod helical;

//! Validation of the contact module against the potential-energy curve,
//! closed forms and ISO 6336-1 (docs/model.md sections 17-19).

use super::law::{Workspace, static_point};
use super::slices::{AUTO_STIFFNESS_TOL, AUTO_TE_ABS_TOL_UM, AUTO_TE_REL_TOL};
use super::*;
use crate::geometry::{Gear, Hand, Mesh};
use crate::stiffness::iso6336;
use crate::stiffness::potential_energy::{PeMaterial, PeStage, mesh_stiffness};
use std::time::Instant;

const STEEL: PeMaterial = PeMaterial {
    youngs_modulus_mpa: 2.06e5,
    poisson: 0.3,
};

/// Stage 1 of the spur reducer: 25/40, m 2, b 20, bores 22 / 30 mm.
fn ev_mesh(helix_deg: f64) -> Mesh {
    let hand = |h: Hand| (helix_deg > 0.0).then_some(h);
    Mesh::new(
        Gear::helical(25, 2.0, 20.0, 0.0, helix_deg, hand(Hand::Left)).unwrap(),
        Gear::helical(40, 2.0, 20.0, 0.0, helix_deg, hand(Hand::Right)).unwrap(),
    )
    .unwrap()
}

fn stage(mesh: Mesh, face_width_mm: f64, slices: SliceCount) -> ContactStage {
    ContactStage {
        mesh,
        face_width_mm,
        bore_radius_mm: [11.0, 15.0],
        material: STEEL,
        flanks: [GearFlanks::default(); 2],
        half_backlash_m: 40e-6,
        slices,
    }
}

fn law(mesh: Mesh, face_width_mm: f64, n: u32) -> ContactLaw {
    ContactLaw::new(&stage(mesh, face_width_mm, SliceCount::Fixed(n))).unwrap()
}

/// A helical (20 deg), crowned and tip-relieved stage, 48 slices: many
/// segments per phase (for the piece fits' tests).
pub(crate) fn helical_law() -> ContactLaw {
    let mut st = stage(ev_mesh(20.0), 24.0, SliceCount::Fixed(48));
    st.flanks = [GearFlanks {
        drive: FlankModification {
            crowning_um: 5.0,
            tip_relief: Some(Relief {
                amount_um: 10.0,
                start: ReliefStart::RollLengthMm(2.0),
                shape: ReliefShape::Linear,
            }),
            ..Default::default()
        },
        coast: None,
    }; 2];
    ContactLaw::new(&st).unwrap()
}

fn settings(psi_samples: usize) -> QuasiStaticSettings {
    QuasiStaticSettings { psi_samples }
}

fn linear_tip_relief(amount_um: f64, length_mm: f64) -> GearFlanks {
    GearFlanks {
        drive: FlankModification {
            tip_relief: Some(Relief {
                amount_um,
                start: ReliefStart::RollLengthMm(length_mm),
                shape: ReliefShape::Linear,
            }),
            ..Default::default()
        },
        coast: None,
    }
}

/// Face width of overlap ratio `eps_beta` at helix angle `beta_deg`, m_n 2.
fn face_for_overlap(eps_beta: f64, beta_deg: f64) -> f64 {
    eps_beta * std::f64::consts::PI * 2.0 / beta_deg.to_radians().sin()
}

/// Phases just before and after every instant a slice's pair enters or
/// leaves contact: the stiffness is smooth in between, so these samples
/// hold its extremes (to the O(1/N_s^2) smooth part).
fn event_phases(law: &ContactLaw) -> Vec<f64> {
    let n = law.n_slices();
    let eb = law.eps_beta();
    let mut ev = Vec::new();
    for j in 0..n {
        let offset = -eb * ((j as f64 + 0.5) / n as f64 - 0.5);
        for e in [-offset, law.eps_alpha() - offset] {
            let p = e.rem_euclid(1.0);
            ev.extend([p - 1e-9, p + 1e-9]);
        }
    }
    ev
}

/// `(max - min) / mean` of the closed-contact stiffness at `psi`.
fn fluctuation(law: &ContactLaw, psi: &[f64]) -> (f64, f64, f64) {
    let mut ws = Workspace::default();
    let k: Vec<f64> = psi
        .iter()
        .map(|&p| law.stiffness_n_per_m(p, &mut ws).unwrap())
        .collect();
    let lo = k.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = k.iter().copied().fold(0.0, f64::max);
    let mean = law.path().integral_per_mm() * law.stage().face_width_mm;
    ((hi - lo) / mean, lo, hi)
}

/// The stated slice discretisation error of the stiffness fluctuation of
/// an unmodified pair with integer `eps_beta`:
/// `eps_beta (k'(0) + k'(eps_alpha)) / (N_s int_0^eps k' droll)`.
fn slice_error_bound(law: &ContactLaw) -> f64 {
    let p = law.path();
    law.eps_beta() * (p.per_mm(0.0) + p.per_mm(p.eps_alpha()))
        / (law.n_slices() as f64 * p.integral_per_mm())
}

/// Loaded TE `(min, max)` (um) at the phases `psi`, exact static solves.
fn te_extremes(law: &ContactLaw, torque_nm: f64, psi: &[f64]) -> (f64, f64) {
    let w = law.static_mesh_force_n(torque_nm).unwrap();
    let mut ws = Workspace::default();
    let b = law.half_backlash_m();
    psi.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| {
            law.segments_into(p, Flank::Drive, &mut ws).unwrap();
            let te = (static_point(&ws.segments, w).1 - b) * 1e6;
            (lo.min(te), hi.max(te))
        })
}

/// Spur, unmodified, one slice: the law's stiffness at the samples of the
/// potential-energy curve is today's to 1e-12 (seen: 4.4e-16); the
/// automatic slice count is 1 there.
#[test]
fn spur_one_slice_is_the_potential_energy_curve() {
    let mesh = ev_mesh(0.0);
    let st = stage(mesh.clone(), 20.0, SliceCount::Auto { torque_nm: 120.0 });
    let l = ContactLaw::new(&st).unwrap();
    assert_eq!(l.n_slices(), 1);
    let pe = PeStage {
        mesh: &mesh,
        face_width_mm: 20.0,
        bore_radius_mm: [11.0, 15.0],
        material: STEEL,
    };
    let curve = mesh_stiffness(&pe, 720).unwrap();
    let mut ws = Workspace::default();
    let mut worst: f64 = 0.0;
    for (psi, k) in curve.psi.iter().zip(&curve.stiffness_n_per_m) {
        let mine = l.stiffness_n_per_m(*psi, &mut ws).unwrap();
        worst = worst.max((mine / k - 1.0).abs());
    }
    eprintln!("spur one slice vs potential energy: {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
    // The force at u is k(psi) (u - b): today's backlash law.
    for &u in &[30e-6, 40e-6, 55e-6, -52e-6] {
        let w = l.force_n(u, 0.3, &mut ws).unwrap();
        let k = l.stiffness_n_per_m(0.3, &mut ws).unwrap();
        let f = (u - 40e-6_f64).max(0.0) + (u + 40e-6_f64).min(0.0);
        assert!(
            (w - k * f).abs() <= 1e-12 * (k * 15e-6),
            "{u}: {w} {}",
            k * f
        );
    }
}

/// Unmodified spur: loaded TE p-p = W_s (1/k_min - 1/k_max) of the curve.
/// Seen: 1.6e-15 relative with 720 and with 360 samples (the extremes lie
/// on even samples); asserted 1 %.
#[test]
fn unmodified_spur_te_is_load_over_stiffness() {
    let mesh = ev_mesh(0.0);
    let l = law(mesh.clone(), 20.0, 1);
    let pe = PeStage {
        mesh: &mesh,
        face_width_mm: 20.0,
        bore_radius_mm: [11.0, 15.0],
        material: STEEL,
    };
    let curve = mesh_stiffness(&pe, 720).unwrap();
    let w = l.static_mesh_force_n(120.0).unwrap();
    let expected = w * (1.0 / curve.min_n_per_m - 1.0 / curve.max_n_per_m) * 1e6;
    for n in [720, 360] {
        let q = quasi_static(&l, 120.0, &settings(n)).unwrap();
        let rel = q.te_pp_um / expected - 1.0;
        eprintln!(
            "spur TE p-p {} um vs {expected} um ({n} samples): {rel:e}",
            q.te_pp_um
        );
        assert!(rel.abs() < 0.01, "{n}: {} vs {expected}", q.te_pp_um);
        // Mean TE and loaded stiffness: W / k and k.
        assert!(q.no_load_te_um.iter().all(|&t| t == 0.0));
        assert_eq!(q.face.k_h_beta, 1.0);
        for (te, k) in q.te_um.iter().zip(&q.stiffness_n_per_m) {
            assert!((te * 1e-6 * k / w - 1.0).abs() < 1e-12);
        }
    }
    // Load sharing: one pair carries everything in single contact.
    let q = quasi_static(&l, 120.0, &settings(360)).unwrap();
    let d = l.eps_alpha() - 1.0;
    for (r, s) in q.load_share.mid_face_roll.iter().zip(&q.load_share.share) {
        if *r > d + 1e-9 && *r < 1.0 - 1e-9 {
            assert!((s - 1.0).abs() < 1e-12, "{r}: {s}");
        }
        assert!((0.0..=1.0 + 1e-12).contains(s));
    }
}

/// The classical linear tip relief (single-pair deflection at the design
/// load, from the highest point of single contact) cuts the spur loaded
/// TE p-p at that load well below the unmodified one, and the Harris
/// curve's minimum lies near the design load. Seen (EV stage 1, 25/40,
/// m 2, b 20): 18.1 um from 3.91 mm below the tip, TE p-p 8.10 um -> 1.28
/// um (0.16 x) at 120 N m; Harris minimum at 130 N m of the 20-230 N m
/// map (5 N m steps). Asserted: below 0.25 x, minimum within 20 %.
#[test]
fn classical_tip_relief_on_spur() {
    let t_design = 120.0;
    let plain = law(ev_mesh(0.0), 20.0, 1);
    let c_a = classical_tip_relief_um(&plain, t_design).unwrap();
    let l_hpstc = (plain.eps_alpha() - 1.0) * plain.stage().mesh.base_pitch_mm;
    let relieved = plain
        .with_flanks([linear_tip_relief(c_a, l_hpstc); 2])
        .unwrap();
    let s = settings(720);
    let te0 = quasi_static(&plain, t_design, &s).unwrap().te_pp_um;
    let te1 = quasi_static(&relieved, t_design, &s).unwrap().te_pp_um;
    eprintln!("classical relief {c_a} um from {l_hpstc} mm: TE p-p {te0} -> {te1} um");
    assert!(te1 < 0.25 * te0, "{te1} vs {te0}");
    let torques: Vec<f64> = (4..=46).map(|k| 5.0 * k as f64).collect();
    let map = harris_map(&relieved, &torques, &s).unwrap();
    let best = map
        .iter()
        .min_by(|a, b| a.te_pp_um.total_cmp(&b.te_pp_um))
        .unwrap();
    eprintln!(
        "Harris minimum at {} N m: {} um",
        best.torque_nm, best.te_pp_um
    );
    assert!(
        (0.8 * t_design..=1.2 * t_design).contains(&best.torque_nm),
        "{best:?}"
    );
    // The Harris map is the quasi-static result torque by torque.
    let q = quasi_static(&relieved, 150.0, &s).unwrap();
    let h = map.iter().find(|p| p.torque_nm == 150.0).unwrap();
    assert_eq!(h.te_pp_um, q.te_pp_um);
    assert_eq!(h.stiffness_mean_n_per_m, q.stiffness_mean_n_per_m);
}

/// Unmodified helical gears with eps_beta = 1 and 2: the stiffness
/// fluctuation and the loaded TE p-p are slice discretisation error only:
/// `(max - min) / mean` of the stiffness below `E = eps_beta (k'(0) +
/// k'(eps)) / (N_s int_0^eps k')` and the TE p-p below `E / (1 - E)` of
/// the smallest TE, both halved (or better) by each doubling of N_s until
/// they reach the floor of the path-stiffness table's interpolation (1e-6
/// of the mean). With the slices as strips (a pair entering or leaving a
/// strip contributes the covered fraction, docs/model.md section 18) the
/// sum is continuous in psi. Seen (25/40, m_n 2, beta 20 deg, eps_beta 1):
/// 3.9e-7 at 16 slices, 6.4e-8 at 32, 2.0e-10 at 256 (point slices gave
/// 3.27e-2 at 16 and 2.04e-3 at 256); eps_beta 2: 4.0e-7 at 16 and 32.
#[test]
fn helical_integer_overlap_has_only_discretisation_error() {
    for eps_beta in [1.0, 2.0] {
        let b = face_for_overlap(eps_beta, 20.0);
        let base = law(ev_mesh(20.0), b, 16);
        assert!((base.eps_beta() - eps_beta).abs() < 1e-12);
        let mut last: Option<(f64, f64)> = None;
        for n in [16, 32, 64, 128, 256] {
            let l = base.with_slice_count(n).unwrap();
            let psi = event_phases(&l);
            let (fl, _, _) = fluctuation(&l, &psi);
            let bound = slice_error_bound(&l);
            let (lo, hi) = te_extremes(&l, 120.0, &psi);
            let te_rel = (hi - lo) / lo;
            eprintln!(
                "eps_beta {eps_beta}, N_s {n}: stiffness (max-min)/mean {fl:.3e} (bound {bound:.3e}), \
                 TE p-p {:.4} um, p-p/min {te_rel:.3e}",
                hi - lo
            );
            assert!(fl <= bound, "N_s {n}: {fl} > {bound}");
            assert!(te_rel <= bound / (1.0 - bound), "N_s {n}: {te_rel}");
            if let Some((f0, t0)) = last {
                eprintln!(
                    "  ratios to N_s / 2: stiffness {:.12}, TE p-p / min {:.12}",
                    fl / f0,
                    te_rel / t0
                );
                let floor = 1e-6;
                assert!(fl / f0 <= 0.5 + 1e-8 || fl < floor, "N_s {n}: {fl} vs {f0}");
                assert!(
                    te_rel / t0 <= 0.5 || te_rel < floor,
                    "N_s {n}: {te_rel} vs {t0}"
                );
            }
            last = Some((fl, te_rel));
        }
    }
}

/// Helical mean mesh stiffness against ISO 6336-1 method B, in the band
/// the spur potential-energy mean meets for the same gears: both in [0.5,
/// 2], the helical within 25 % of the spur ratio. Seen (25/40, m_n 2, b
/// 20, bores 22 / 30): spur PE/ISO 1.068; helical 10 deg 1.088 (1.02 x the
/// spur ratio), 20 deg 1.149 (1.08 x), 30 deg 1.245 (1.17 x).
#[test]
fn helical_mean_stiffness_against_iso() {
    let ratio = |helix: f64| {
        let mesh = ev_mesh(helix);
        let l = law(mesh.clone(), 20.0, if helix == 0.0 { 1 } else { 64 });
        let mut ws = Workspace::default();
        let n = 2000;
        let mean = (0..n)
            .map(|i| l.stiffness_n_per_m(i as f64 / n as f64, &mut ws).unwrap())
            .sum::<f64>()
            / n as f64;
        let iso = iso6336::method_b(&mesh, 20.0)
            .unwrap()
            .mesh_stiffness_n_per_m;
        (mean / iso, mean, iso)
    };
    let (spur, ks, is) = ratio(0.0);
    eprintln!("spur: PE mean {ks:.4e} N/m, ISO {is:.4e} N/m, ratio {spur:.4}");
    assert!((0.5..=2.0).contains(&spur), "{spur}");
    for helix in [10.0, 20.0, 30.0] {
        let (r, k, i) = ratio(helix);
        eprintln!(
            "helical {helix} deg: mean {k:.4e} N/m, ISO {i:.4e} N/m, ratio {r:.4} ({:.3} x spur)",
            r / spur
        );
        assert!((0.5..=2.0).contains(&r), "{helix}: {r}");
        assert!(
            (r / spur - 1.0).abs() <= 0.25,
            "{helix}: {r} vs spur {spur}"
        );
    }
}

/// Quasi-static results of a modified helical stage converge with the
/// slice count: each doubling changes TE p-p, mean TE, mean loaded
/// stiffness and K_Hbeta by less than the one before (to a small
/// allowance for the non-monotone sampling of the TE extremes), and the
/// automatic count meets its own tolerance.
#[test]
fn modified_helical_converges_with_slices() {
    let b = 24.0;
    let mesh = ev_mesh(20.0);
    let mods = GearFlanks {
        drive: FlankModification {
            tip_relief: Some(Relief {
                amount_um: 8.0,
                start: ReliefStart::RollLengthMm(1.5),
                shape: ReliefShape::Parabolic,
            }),
            crowning_um: 4.0,
            helix_slope_um: 3.0,
            ..Default::default()
        },
        coast: None,
    };
    let mut st = stage(mesh, b, SliceCount::Fixed(8));
    st.flanks = [mods; 2];
    let base = ContactLaw::new(&st).unwrap();
    let s = settings(360);
    let results: Vec<QuasiStatic> = [8, 16, 32, 64, 128, 256, 512]
        .iter()
        .map(|&n| quasi_static(&base.with_slice_count(n).unwrap(), 120.0, &s).unwrap())
        .collect();
    let key = |q: &QuasiStatic| {
        [
            q.te_pp_um,
            q.te_mean_um,
            q.stiffness_mean_n_per_m * 1e-8,
            q.face.k_h_beta,
        ]
    };
    for q in &results {
        eprintln!(
            "N_s {}: TE p-p {:.4} um, mean {:.4} um, k {:.5e} N/m, K_Hbeta {:.4}",
            q.slices, q.te_pp_um, q.te_mean_um, q.stiffness_mean_n_per_m, q.face.k_h_beta
        );
    }
    let changes: Vec<[f64; 4]> = results
        .windows(2)
        .map(|w| {
            let (a, b) = (key(&w[0]), key(&w[1]));
            std::array::from_fn(|i| (a[i] - b[i]).abs())
        })
        .collect();
    // Converging: the last doubling moves every quantity far less than the
    // first, and from 128 slices on within the tolerances of the automatic
    // rule (TE p-p 0.25 % or 0.002 um, stiffness 0.1 %) and 0.1 % for the mean
    // TE and K_Hbeta.
    let (first, last_change) = (changes[0], changes[changes.len() - 1]);
    for i in 0..4 {
        assert!(
            last_change[i] < 0.25 * first[i],
            "quantity {i}: {changes:?}"
        );
    }
    for (w, c) in results.windows(2).zip(&changes).skip(4) {
        let fine = &w[1];
        assert!(
            c[0] < (AUTO_TE_REL_TOL * fine.te_pp_um).max(AUTO_TE_ABS_TOL_UM),
            "{c:?}"
        );
        assert!(c[1] < 1e-3 * fine.te_mean_um, "{c:?}");
        assert!(
            c[2] * 1e8 < AUTO_STIFFNESS_TOL * fine.stiffness_mean_n_per_m,
            "{c:?}"
        );
        assert!(c[3] < 1e-3 * fine.face.k_h_beta, "{c:?}");
    }
    let last = &results[results.len() - 1];
    assert!(
        (last.face.k_h_beta - 1.0) > 0.05,
        "crowning loads the middle"
    );
    // The automatic count meets the stated tolerance.
    st.slices = SliceCount::Auto { torque_nm: 120.0 };
    let auto = ContactLaw::new(&st).unwrap();
    assert!(auto.slice_count_converged());
    let n = auto.n_slices();
    let a = quasi_static(&auto, 120.0, &s).unwrap();
    let d = quasi_static(&auto.with_slice_count(2 * n).unwrap(), 120.0, &s).unwrap();
    eprintln!("auto slices: {n}");
    assert!(
        (a.te_pp_um - d.te_pp_um).abs() < (AUTO_TE_REL_TOL * d.te_pp_um).max(AUTO_TE_ABS_TOL_UM)
    );
    assert!((a.stiffness_mean_n_per_m / d.stiffness_mean_n_per_m - 1.0).abs() < AUTO_STIFFNESS_TOL);
}

/// A helix slope on a spur stage that stays in contact over the whole
/// face: K_Hbeta = 1 + mean(c) (delta_mean - delta_min) b / W_s (ISO
/// 6336-1's `1 + F_beta_y c_gamma b / (2 F_m)` on N_s slices).
#[test]
fn helix_slope_face_load_factor_closed_form() {
    let n = 20;
    let mut st = stage(ev_mesh(0.0), 20.0, SliceCount::Fixed(n));
    st.flanks[0].drive.helix_slope_um = 4.0;
    let l = ContactLaw::new(&st).unwrap();
    let s = settings(360);
    let q = quasi_static(&l, 120.0, &s).unwrap();
    let w = l.static_mesh_force_n(120.0).unwrap();
    let mut ws = Workspace::default();
    let c_mean = (0..360)
        .map(|i| l.stiffness_n_per_m(i as f64 / 360.0, &mut ws).unwrap())
        .sum::<f64>()
        / 360.0;
    let spread = 4e-6 / 2.0 * (1.0 - 1.0 / n as f64);
    let expected = 1.0 + c_mean * spread / w;
    eprintln!("K_Hbeta {} vs closed form {expected}", q.face.k_h_beta);
    assert!((q.face.k_h_beta / expected - 1.0).abs() < 1e-9);
    // Still in contact at the relieved end: the closed form applies.
    assert!(q.face.mean_n_per_mm.iter().all(|&x| x > 0.0));
    // No-load TE is the smallest separation: f / (2 N_s) at the first slice.
    assert!(
        q.no_load_te_um
            .iter()
            .all(|&t| (t - 4.0 / (2.0 * n as f64)).abs() < 1e-12)
    );
}

/// Coast flank: the mirror of the drive flank with its own modifications.
#[test]
fn coast_flank_mirrors_the_drive_flank() {
    let plain = law(ev_mesh(15.0), 20.0, 32);
    let mut ws = Workspace::default();
    for &psi in &[0.0, 0.13, 0.77] {
        for &u in &[45e-6, 60e-6] {
            let d = plain.force_n(u, psi, &mut ws).unwrap();
            let c = plain.force_n(-u, psi, &mut ws).unwrap();
            assert_eq!(d, -c);
        }
        assert_eq!(plain.force_n(10e-6, psi, &mut ws).unwrap(), 0.0);
    }
    let qd = quasi_static(&plain, 100.0, &settings(180)).unwrap();
    let qc = quasi_static(&plain, -100.0, &settings(180)).unwrap();
    assert_eq!(qc.flank, Flank::Coast);
    assert_eq!(qd.te_pp_um, qc.te_pp_um);
    assert_eq!(qd.te_mean_um, -qc.te_mean_um);
    // Relief on the coast flank only changes only the coast side.
    let coast_only = GearFlanks {
        drive: FlankModification::default(),
        coast: Some(linear_tip_relief(10.0, 2.0).drive),
    };
    let l = plain.with_flanks([coast_only; 2]).unwrap();
    let qd2 = quasi_static(&l, 100.0, &settings(180)).unwrap();
    let qc2 = quasi_static(&l, -100.0, &settings(180)).unwrap();
    assert_eq!(qd2.te_um, qd.te_um);
    assert!(qc2.te_pp_um != qc.te_pp_um);
    let h = harris_map(&l, &[-100.0, 100.0], &settings(180)).unwrap();
    assert_eq!(h[0].te_pp_um, qc2.te_pp_um);
    assert_eq!(h[1].te_pp_um, qd2.te_pp_um);
}

/// Pieces: exact (the law's own segments, bit for bit) when there are at
/// most `p`; otherwise the returned error bounds the force error over `u`
/// and is attained, and the static point and loaded stiffness are exact.
#[test]
fn pieces_exact_and_bounded() {
    // Spur with tip relief: at most 2 pairs, so at most 2 segments.
    let spur = law(ev_mesh(0.0), 20.0, 1)
        .with_flanks([linear_tip_relief(12.0, 2.0); 2])
        .unwrap();
    let mut ws = Workspace::default();
    let mut out = Vec::new();
    for i in 0..200 {
        let psi = i as f64 / 200.0;
        for p in [2, 4] {
            let e = spur
                .pieces_into(psi, Flank::Drive, p, Some(4000.0), &mut ws, &mut out)
                .unwrap();
            assert_eq!(e, 0.0);
            let segs = ws.segments.clone();
            assert_eq!(out.len(), segs.len());
            for (piece, s) in out.iter().zip(&segs) {
                assert_eq!(piece.slope_n_per_m.to_bits(), s.slope.to_bits());
                assert_eq!(piece.intercept_n.to_bits(), s.intercept.to_bits());
            }
            // On and between the breakpoints the pieces are the force.
            let last = segs.last().unwrap().start;
            let mut us: Vec<f64> = segs.iter().map(|s| s.start).collect();
            us.extend([last + 5e-6, 0.5 * (segs[0].start + last), 20e-6]);
            for u in us {
                let exact = spur.flank_force_n(u, psi, Flank::Drive, &mut ws).unwrap();
                let approx = piece_force_n(&out, Flank::Drive, u);
                assert!(
                    (approx - exact).abs() <= 1e-12 * exact.abs().max(1.0),
                    "{u}: {approx} vs {exact}"
                );
            }
        }
    }
    // Helical, crowned: many segments; random phases.
    let hel = helical_law();
    let w_s = hel.static_mesh_force_n(120.0).unwrap();
    let mut rng = 0x2545_f491_4f6c_dd1d_u64;
    let mut worst_ratio: f64 = 1.0;
    for _ in 0..60 {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let psi = (rng >> 11) as f64 / (1u64 << 53) as f64;
        for (p, flank, w) in [
            (1, Flank::Drive, Some(w_s)),
            (2, Flank::Drive, Some(w_s)),
            (4, Flank::Drive, Some(w_s)),
            (4, Flank::Drive, None),
            (2, Flank::Coast, Some(-w_s)),
        ] {
            let err = hel
                .pieces_into(psi, flank, p, w, &mut ws, &mut out)
                .unwrap();
            assert!(out.len() <= p);
            let segs = ws.segments.clone();
            let (lo, hi) = (segs[0].start, segs[segs.len() - 1].start);
            let mut seen: f64 = 0.0;
            let k = 4000;
            for i in 0..=k {
                let v = lo + (hi - lo) * i as f64 / k as f64;
                let u = flank.sign() * v;
                let exact = hel.flank_force_n(u, psi, flank, &mut ws).unwrap();
                let approx = piece_force_n(&out, flank, u);
                let e = (exact - approx).abs();
                seen = seen.max(e);
                assert!(e <= err + 1e-9 * w_s, "p {p} psi {psi}: {e} > {err}");
            }
            // The dense grid comes within one grid step of the attained maximum.
            let step = segs[segs.len() - 1].slope * (hi - lo) / k as f64;
            assert!(seen + step >= err, "p {p}: seen {seen}, returned {err}");
            if err > 0.0 {
                worst_ratio = worst_ratio.min(seen / err);
            }
            if let Some(w) = w {
                // Static point and loaded stiffness exact.
                let (m, v) = static_point(&segs, w.abs());
                let u = flank.sign() * v;
                let f = piece_force_n(&out, flank, u);
                assert!((f - w).abs() <= 1e-9 * w.abs(), "{f} vs {w}");
                assert!(out.iter().any(|q| q.slope_n_per_m == segs[m].slope));
            }
            if p > 1 {
                // Full contact kept: exact beyond the last breakpoint.
                let u = flank.sign() * (hi + 3e-6);
                let exact = hel.flank_force_n(u, psi, flank, &mut ws).unwrap();
                let approx = piece_force_n(&out, flank, u);
                assert!((exact - approx).abs() <= 1e-9 * exact.abs());
            }
        }
    }
    eprintln!("pieces: dense-grid error / returned bound >= {worst_ratio:.4}");
    // Buffers are reused: a second pass over the same phases allocates nothing.
    let pass = |ws: &mut Workspace, out: &mut Vec<Piece>| {
        for i in 0..100 {
            hel.pieces_into(i as f64 / 100.0, Flank::Drive, 4, Some(w_s), ws, out)
                .unwrap();
        }
        (
            ws.contacts.capacity(),
            ws.segments.capacity(),
            ws.chosen.capacity(),
            out.capacity(),
        )
    };
    let first = pass(&mut ws, &mut out);
    assert_eq!(first, pass(&mut ws, &mut out));
}

/// The optimal linear tip relief is no worse than the classical one or none,
/// on a spur stage at the design torque and on a helical one over a torque
/// range; the search is deterministic.
#[test]
fn optimal_tip_relief_beats_classical_and_none() {
    let spur = law(ev_mesh(0.0), 20.0, 1);
    let t0 = Instant::now();
    let o = optimal_tip_relief(&spur, &[120.0], &ReliefSearch::default()).unwrap();
    eprintln!("spur optimum ({:?}): {o:?}", t0.elapsed());
    assert!(o.optimum.te_pp_um <= o.classical.te_pp_um);
    assert!(o.optimum.te_pp_um < 0.5 * o.unrelieved_te_pp_um);
    assert_eq!(o.unrelieved_te_pp_um, o.design_te_pp_um);
    let d = o.optimum.start_diameter_mm;
    let m = &spur.stage().mesh;
    assert!(d[0] < 2.0 * m.pinion.tip_radius_mm && d[1] < 2.0 * m.wheel.tip_radius_mm);
    let again = optimal_tip_relief(&spur, &[120.0], &ReliefSearch::default()).unwrap();
    assert_eq!(o, again);

    let mut st = stage(ev_mesh(20.0), 20.0, SliceCount::Auto { torque_nm: 120.0 });
    st.flanks[0].drive.crowning_um = 3.0;
    let hel = ContactLaw::new(&st).unwrap();
    let t0 = Instant::now();
    let o = optimal_tip_relief(&hel, &[60.0, 90.0, 120.0], &ReliefSearch::default()).unwrap();
    eprintln!(
        "helical optimum over 60-120 N m, {} slices ({:?}): {o:?}",
        hel.n_slices(),
        t0.elapsed()
    );
    assert!(o.optimum.te_pp_um <= o.classical.te_pp_um.min(o.unrelieved_te_pp_um));
    assert!(optimal_tip_relief(&hel, &[60.0, -60.0], &ReliefSearch::default()).is_err());
    assert!(optimal_tip_relief(&hel, &[0.0], &ReliefSearch::default()).is_err());
}

/// Bad input names the field.
#[test]
fn bad_input_names_the_field() {
    let field = |e: crate::Error| match e {
        crate::Error::Invalid { field, .. } => field,
        other => panic!("{other}"),
    };
    let mut st = stage(ev_mesh(0.0), 20.0, SliceCount::Fixed(0));
    assert_eq!(field(ContactLaw::new(&st).unwrap_err()), "slices");
    st.slices = SliceCount::Fixed(1);
    st.half_backlash_m = -1.0;
    assert_eq!(field(ContactLaw::new(&st).unwrap_err()), "half_backlash_m");
    st.half_backlash_m = 0.0;
    st.flanks[1].coast = Some(FlankModification {
        crowning_um: 900.0,
        ..Default::default()
    });
    assert_eq!(
        field(ContactLaw::new(&st).unwrap_err()),
        "wheel.coast.crowning_um"
    );
    st.flanks[1].coast = None;
    st.flanks[0].drive.tip_relief = Some(Relief {
        amount_um: 10.0,
        start: ReliefStart::DiameterMm(10.0),
        shape: ReliefShape::Linear,
    });
    assert_eq!(
        field(ContactLaw::new(&st).unwrap_err()),
        "pinion.drive.tip_relief.start.diameter_mm"
    );
    st.flanks[0].drive.tip_relief = None;
    st.face_width_mm = 0.0;
    assert_eq!(field(ContactLaw::new(&st).unwrap_err()), "face_width_mm");
    st.face_width_mm = 20.0;
    st.slices = SliceCount::Auto {
        torque_nm: f64::NAN,
    };
    st.flanks[0].drive.crowning_um = 1.0;
    assert_eq!(
        field(ContactLaw::new(&st).unwrap_err()),
        "slices.auto.torque_nm"
    );
    let l = law(ev_mesh(0.0), 20.0, 1);
    let mut ws = Workspace::default();
    assert_eq!(
        field(l.contacts(f64::NAN, Flank::Drive).unwrap_err()),
        "psi"
    );
    assert_eq!(
        field(l.force_n(f64::INFINITY, 0.0, &mut ws).unwrap_err()),
        "u_m"
    );
    assert_eq!(
        field(quasi_static(&l, f64::NAN, &settings(8)).unwrap_err()),
        "torque_nm"
    );
    assert_eq!(
        field(quasi_static(&l, 1.0, &settings(2)).unwrap_err()),
        "psi_samples"
    );
    assert_eq!(
        field(harris_map(&l, &[1.0, f64::NAN], &settings(8)).unwrap_err()),
        "torques_nm[1]"
    );
    let mut out = Vec::new();
    assert_eq!(
        field(
            l.pieces_into(0.0, Flank::Drive, 0, None, &mut ws, &mut out)
                .unwrap_err()
        ),
        "p"
    );
    assert_eq!(
        field(
            l.pieces_into(0.0, Flank::Coast, 2, Some(5.0), &mut ws, &mut out)
                .unwrap_err()
        ),
        "static_force_n"
    );
}

/// Tip relief opens the separation at each gear's own tip: the pinion's
/// at the end of the path of contact, the wheel's at its start.
#[test]
fn tip_relief_sits_on_each_gears_tip() {
    let plain = law(ev_mesh(0.0), 20.0, 1);
    let eps = plain.eps_alpha();
    let p_bt = plain.stage().mesh.base_pitch_mm;
    let relief = |amount_um| linear_tip_relief(amount_um, 2.0);
    let pinion_only = plain
        .with_flanks([relief(10.0), GearFlanks::default()])
        .unwrap();
    let wheel_only = plain
        .with_flanks([GearFlanks::default(), relief(10.0)])
        .unwrap();
    // psi just below eps - 1: pair 1 near the pinion tip, pair 0 at roll eps - 1.
    let psi = eps - 1.0 - 1e-9;
    let sep = |l: &ContactLaw, pair: i64| {
        l.contacts(psi, Flank::Drive)
            .unwrap()
            .iter()
            .find(|c| c.pair == pair)
            .map(|c| c.separation_m)
            .unwrap()
    };
    assert!((sep(&pinion_only, 1) - 10e-6).abs() < 1e-13);
    assert_eq!(sep(&wheel_only, 1), 0.0);
    // Pair 0 sits (eps - 1) p_bt from the wheel tip: inside the wheel's
    // 2 mm relief when that is longer, else clear of it.
    let d = (eps - 1.0) * p_bt;
    let expected = if d < 2.0 {
        10e-6 * (2.0 - d) / 2.0
    } else {
        0.0
    };
    assert!(
        (sep(&wheel_only, 0) - expected).abs() < 1e-12,
        "{}",
        sep(&wheel_only, 0)
    );
    assert_eq!(sep(&pinion_only, 0), 0.0);
    // At psi = 0 the entering pair is at the wheel tip.
    let c0 = wheel_only.contacts(0.0, Flank::Drive).unwrap();
    assert!((c0.iter().find(|c| c.pair == 0).unwrap().separation_m - 10e-6).abs() < 1e-13);
}

/// The Newton path of the tip relief search and the automatic slice count
/// gives the Harris map's results to rounding.
#[test]
fn newton_static_solves_match_the_sorted_segments() {
    let mut st = stage(ev_mesh(20.0), 24.0, SliceCount::Fixed(64));
    st.flanks = [linear_tip_relief(12.0, 2.5); 2];
    st.flanks[1].drive.crowning_um = 4.0;
    let l = ContactLaw::new(&st).unwrap();
    let torques = [0.0, 5.0, 40.0, 120.0, 300.0];
    let sorted = harris_map(&l, &torques, &settings(180)).unwrap();
    let newton = super::quasi_static::te_summaries(&l, Flank::Drive, &torques, 180).unwrap();
    for (a, b) in sorted.iter().zip(&newton) {
        assert!((a.te_pp_um - b.te_pp_um).abs() < 1e-9, "{a:?} {b:?}");
        assert!((a.te_mean_um - b.te_mean_um).abs() < 1e-9, "{a:?} {b:?}");
        assert!(
            (a.stiffness_mean_n_per_m / b.stiffness_mean_n_per_m - 1.0).abs() < 1e-12,
            "{a:?} {b:?}"
        );
    }
}

/// Several requests of one phase and flank, sorted once, give each what a
/// request alone gives, bit for bit; a request that is out of range, or
/// buffers of the wrong length, are refused.
#[test]
fn pieces_of_several_requests_are_those_of_each_alone() {
    let law = helical_law();
    let (mut ws, mut alone) = (Workspace::default(), Vec::new());
    let mut compared = 0;
    for k in 0..200 {
        let psi = k as f64 / 200.0;
        for (flank, sign) in [(Flank::Drive, 1.0), (Flank::Coast, -1.0)] {
            let requests = [
                (4, Some(sign * 9000.0)),
                (2, Some(sign * 1500.0)),
                (1, Some(sign * 400.0)),
                (2, None),
                (4, None),
            ];
            let mut outs = vec![Vec::new(); requests.len()];
            let mut errors = vec![f64::NAN; requests.len()];
            law.pieces_many_into(psi, flank, &requests, &mut ws, &mut outs, &mut errors)
                .unwrap();
            for (i, &(p, w)) in requests.iter().enumerate() {
                let e = law
                    .pieces_into(psi, flank, p, w, &mut ws, &mut alone)
                    .unwrap();
                assert_eq!(e.to_bits(), errors[i].to_bits(), "psi {psi} {flank:?} {i}");
                assert_eq!(alone, outs[i], "psi {psi} {flank:?} {i}");
                compared += usize::from(e > 0.0);
            }
        }
    }
    assert!(compared > 100, "inexact fits compared: {compared}");
    let mut outs = vec![Vec::new(); 2];
    let mut errors = vec![0.0; 1];
    assert!(
        law.pieces_many_into(
            0.0,
            Flank::Drive,
            &[(2, None), (4, None)],
            &mut ws,
            &mut outs,
            &mut errors
        )
        .is_err()
    );
    let mut errors = vec![0.0; 2];
    assert!(
        law.pieces_many_into(
            0.0,
            Flank::Drive,
            &[(2, None), (0, None)],
            &mut ws,
            &mut outs,
            &mut errors
        )
        .is_err()
    );
}

#[test]
fn both_flanks_at_once_are_each_flank_alone() {
    // The helical, relieved law (coast = drive: one sort for both flanks),
    // the same with the coast flank given equal to the drive flank and with
    // a coast flank of its own (a sort per flank): every phase's fits of
    // both flanks together equal each flank's alone, to the bit.
    let alike = helical_law();
    let drive = alike.stage().flanks[0].drive;
    let own = FlankModification {
        crowning_um: 9.0,
        ..drive
    };
    let given = alike
        .with_flanks(
            [GearFlanks {
                drive,
                coast: Some(drive),
            }; 2],
        )
        .unwrap();
    let differs = alike
        .with_flanks(
            [GearFlanks {
                drive,
                coast: Some(own),
            }; 2],
        )
        .unwrap();
    assert!(alike.flanks_alike() && !given.flanks_alike() && !differs.flanks_alike());
    let w = alike.static_mesh_force_n(150.0).unwrap();
    let drive_req = [(4, Some(w)), (2, Some(0.5 * w)), (1, Some(w))];
    let coast_req = [(2, None), (1, None)];
    let mut ws = Workspace::default();
    let mut coast_differs = false;
    for law in [&alike, &given, &differs] {
        for k in 0..120 {
            let psi = k as f64 / 120.0;
            let (mut d, mut c) = (vec![Vec::new(); 3], vec![Vec::new(); 2]);
            let (mut de, mut ce) = ([0.0; 3], [0.0; 2]);
            law.pieces_flanks_into(
                psi,
                FlankRequests {
                    requests: &drive_req,
                    outs: &mut d,
                    errors: &mut de,
                },
                FlankRequests {
                    requests: &coast_req,
                    outs: &mut c,
                    errors: &mut ce,
                },
                &mut ws,
            )
            .unwrap();
            let (mut d1, mut c1) = (vec![Vec::new(); 3], vec![Vec::new(); 2]);
            let (mut de1, mut ce1) = ([0.0; 3], [0.0; 2]);
            law.pieces_many_into(psi, Flank::Drive, &drive_req, &mut ws, &mut d1, &mut de1)
                .unwrap();
            law.pieces_many_into(psi, Flank::Coast, &coast_req, &mut ws, &mut c1, &mut ce1)
                .unwrap();
            assert_eq!((&d, &c), (&d1, &c1), "psi {psi}");
            assert_eq!(de.map(f64::to_bits), de1.map(f64::to_bits));
            assert_eq!(ce.map(f64::to_bits), ce1.map(f64::to_bits));
            if std::ptr::eq(law, &differs) {
                let (mut a, mut ae) = (vec![Vec::new(); 2], [0.0; 2]);
                alike
                    .pieces_many_into(psi, Flank::Coast, &coast_req, &mut ws, &mut a, &mut ae)
                    .unwrap();
                coast_differs |= a != c;
            }
        }
    }
    // The coast flank of its own was fitted from its own contacts.
    assert!(coast_differs);
}

#[test]
fn cached_waviness_gives_the_contacts_of_each_relief() {
    // A helical, crowned law with a profile waviness on both gears (as an
    // ISO 1328 grade adds): the contacts of laws that differ only in their
    // tip relief, built from the base law's cached waviness terms, are
    // those each law computes itself, to the bit; a law with another
    // waviness or slice count, or another phase count, computes afresh.
    let wavy = FlankModification {
        profile_form: Some(ProfileForm {
            amplitude_um: 2.5,
            waves: 1.0,
        }),
        ..helical_law().stage().flanks[0].drive
    };
    let base = helical_law()
        .with_flanks(
            [GearFlanks {
                drive: wavy,
                coast: None,
            }; 2],
        )
        .unwrap();
    let n = 90;
    let cache = base.form_cache(Flank::Drive, n, 64 << 20).unwrap().unwrap();
    // Beyond its memory bound there is no cache.
    assert!(base.form_cache(Flank::Drive, n, 100_000).unwrap().is_none());
    let relieved = |amount_um: f64, form: Option<ProfileForm>| {
        let drive = FlankModification {
            tip_relief: Some(Relief {
                amount_um,
                start: ReliefStart::RollLengthMm(1.5),
                shape: ReliefShape::Linear,
            }),
            profile_form: form,
            ..wavy
        };
        base.with_flanks([GearFlanks { drive, coast: None }; 2])
            .unwrap()
    };
    let other_form = Some(ProfileForm {
        amplitude_um: 1.0,
        waves: 2.0,
    });
    let laws = [
        relieved(4.0, wavy.profile_form),
        relieved(17.5, wavy.profile_form),
        relieved(8.0, other_form),
        base.with_slice_count(31).unwrap(),
    ];
    let mut got = Vec::new();
    for law in &laws {
        for i in 0..n {
            law.contacts_from(&cache, i, &mut got).unwrap();
            let want = law.contacts(i as f64 / n as f64, Flank::Drive).unwrap();
            assert_eq!(got.len(), want.len());
            for (a, b) in got.iter().zip(&want) {
                assert_eq!(
                    (
                        a.pair,
                        a.slice,
                        a.roll.to_bits(),
                        a.stiffness_n_per_m.to_bits()
                    ),
                    (
                        b.pair,
                        b.slice,
                        b.roll.to_bits(),
                        b.stiffness_n_per_m.to_bits()
                    )
                );
                assert_eq!(a.separation_m.to_bits(), b.separation_m.to_bits(), "i {i}");
            }
        }
        let torques = [40.0, 150.0];
        let with =
            super::quasi_static::te_summaries_with(law, Flank::Drive, &torques, n, Some(&cache));
        let plain = super::quasi_static::te_summaries(law, Flank::Drive, &torques, n);
        assert_eq!(with.unwrap(), plain.unwrap());
        // Another phase count: the cache is not used.
        let with =
            super::quasi_static::te_summaries_with(law, Flank::Drive, &torques, 60, Some(&cache));
        assert_eq!(
            with.unwrap(),
            super::quasi_static::te_summaries(law, Flank::Drive, &torques, 60).unwrap()
        );
    }
    // The relief changed the separations the cache was built with.
    base.contacts_from(&cache, 7, &mut got).unwrap();
    let mut relieved_contacts = Vec::new();
    laws[1]
        .contacts_from(&cache, 7, &mut relieved_contacts)
        .unwrap();
    assert!(
        got.iter()
            .zip(&relieved_contacts)
            .any(|(a, b)| a.separation_m != b.separation_m)
    );
}

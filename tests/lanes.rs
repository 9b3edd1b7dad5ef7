//! The lane integrator (issue 10): every lane result bit-identical to the
//! scalar simulation, for each lane width and each instruction set this
//! CPU has; divergence reported per lane exactly as the scalar path reports
//! it; `sweep` (and the `gearopt sweep` outputs) identical to the scalar sweep.

mod common;

use common::{fixed, paper_train};
use gearopt::analysis::lanes::{Isa, OuterJob, free_threads, group_sizes, simulate_lanes};
use gearopt::analysis::sweep::{Sweep, SweepPoint, sweep, sweep_pair, sweep_scalar};
use gearopt::analysis::{Response, simulate};
use gearopt::input::{BUILTIN_PAPER_DESIGN, parse_design};
use gearopt::model::GearTrain;
use gearopt::model::build::{settings_from, train_from_design};
use gearopt::settings::{SimSettings, Transient};
use std::path::Path;

/// Every f64 of a response as bits (Debug prints each f64 in its shortest
/// round-trip form, so equal strings mean equal values, signed zeros and
/// NaN included), plus the fields Debug might not show as bits.
fn fingerprint(r: &gearopt::Result<Response>) -> String {
    match r {
        Ok(r) => {
            let bits: Vec<u64> = r
                .rms
                .to_array()
                .iter()
                .chain(&r.final_state)
                .chain(r.poincare.iter().flatten())
                .chain(&r.mesh_force_max)
                .map(|v| v.to_bits())
                .collect();
            format!("{r:?} {bits:?}")
        }
        Err(e) => format!("error {e:?}"),
    }
}

fn scalar_all(
    train: &GearTrain,
    w: f64,
    phis: &[f64],
    s: &SimSettings,
    y0s: &[[f64; 6]],
) -> Vec<String> {
    phis.iter()
        .zip(y0s)
        .map(|(&p, y0)| fingerprint(&simulate(train, w, p, s, y0, None)))
        .collect()
}

/// Run `phis` at `w` through every supported instruction set at 4 lanes
/// (when they fit) and 8, and compare each lane with the scalar path.
fn check_lanes(train: &GearTrain, w: f64, phis: &[f64], s: &SimSettings, y0s: &[[f64; 6]]) {
    let want = scalar_all(train, w, phis, s, y0s);
    let mut isas = Isa::supported();
    isas.push(Isa::detect());
    for isa in isas {
        let mut runs = vec![(8, simulate_lanes::<8>(train, w, phis, s, y0s, isa))];
        if phis.len() <= 4 {
            runs.push((4, simulate_lanes::<4>(train, w, phis, s, y0s, isa)));
        }
        if phis.len() <= 2 {
            runs.push((2, simulate_lanes::<2>(train, w, phis, s, y0s, isa)));
        }
        for (l, got) in runs {
            let got: Vec<String> = got.unwrap().iter().map(fingerprint).collect();
            assert_eq!(got.len(), want.len());
            for (k, (g, e)) in got.iter().zip(&want).enumerate() {
                assert_eq!(
                    g, e,
                    "{} omega1 {w} phi2 {} lanes {l} {isa:?}",
                    train.name, phis[k]
                );
            }
        }
    }
}

#[test]
fn every_instruction_set_this_cpu_has_is_exercised() {
    let isas = Isa::supported();
    assert_eq!(isas[0], Isa::Baseline);
    #[cfg(target_arch = "x86_64")]
    {
        assert_eq!(isas.contains(&Isa::Avx2), is_x86_feature_detected!("avx2"));
        assert_eq!(
            isas.contains(&Isa::Avx512),
            is_x86_feature_detected!("avx512f")
        );
    }
    assert!(isas.contains(&Isa::detect()));
    // An instruction set the CPU lacks is refused, not run.
    let t = paper_train(40, 20, 0.08);
    for isa in [Isa::Avx2, Isa::Avx512] {
        if !isa.is_supported() {
            let r = simulate_lanes::<4>(&t, 0.9, &[0.1], &fixed(4, 4, 50), &[[0.0; 6]], isa);
            assert!(r.is_err(), "{isa:?}");
        }
    }
}

#[test]
fn lanes_match_the_scalar_path_bit_for_bit() {
    let t = paper_train(40, 20, 0.08);
    let s = fixed(30, 12, 200);
    // Odd counts leave lanes empty (1, 3, 5, 7 of 2, 4 or 8); speeds from
    // quasi-static through the primary resonance (tooth separation) to
    // above the second stage's mode.
    let phis: Vec<f64> = (0..8).map(|k| 0.06 * k as f64 + 0.013).collect();
    let mut separated = false;
    for (w, n) in [
        (0.3, 8),
        (0.62, 3),
        (0.75, 2),
        (0.9, 5),
        (1.0, 1),
        (1.45, 7),
        (2.1, 4),
    ] {
        let y0s = vec![[0.0; 6]; n];
        check_lanes(&t, w, &phis[..n], &s, &y0s);
        separated |= simulate(&t, w, phis[0], &s, &y0s[0], None)
            .unwrap()
            .separation_fraction[0]
            > 0.0;
    }
    assert!(
        separated,
        "no lane lost contact: the backlash branch was not exercised"
    );
}

#[test]
fn lanes_match_on_chaotic_long_period_and_offset_runs() {
    // The chaos study (zeta 0.02, e 0.3) at Omega1 = 1.8: aperiodic lanes.
    let mut chaos = paper_train(40, 20, 0.02);
    chaos.params.e1 = 0.3;
    chaos.params.e2 = 0.3;
    let phis = [0.0, 0.1, 0.2, 0.3, 0.4, 0.45];
    check_lanes(&chaos, 1.8, &phis, &fixed(60, 20, 200), &[[0.0; 6]; 6]);
    // 40/21: a system period of 40 Tp (a 16,000-row table), unequal
    // backlash, a start offset and distinct initial states per lane.
    let mut t21 = paper_train(40, 21, 0.05);
    t21.params.backlash2 = 0.6;
    let s = SimSettings {
        start_offset_tp: 3,
        ..fixed(40, 40, 100)
    };
    let y0s: Vec<[f64; 6]> = (0..5)
        .map(|k| [0.5 * k as f64, -0.2, 0.1, 0.0, 0.3 * k as f64, 0.0])
        .collect();
    check_lanes(&t21, 0.8, &[0.0, 0.004, 0.01, 0.017, 0.02], &s, &y0s);
    // Zero transient: no Poincare point to test, as in the scalar path.
    let t = paper_train(40, 20, 0.08);
    check_lanes(&t, 0.9, &[0.1, 0.2, 0.3], &fixed(0, 6, 200), &[[0.0; 6]; 3]);
}

#[test]
fn lanes_match_a_physical_design_with_force_curves() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let design = parse_design(&text, &path).unwrap();
    let train = train_from_design(&design).unwrap();
    assert!(
        train.curves.is_some(),
        "the spur reducer uses automatic harmonics"
    );
    let s = SimSettings {
        transient: Transient::Fixed(10),
        measure_periods: 6,
        ..settings_from(&design.numerics)
    };
    let range = train.phasing().phasing_range;
    let phis: Vec<f64> = (0..6).map(|k| k as f64 * range / 6.0).collect();
    check_lanes(&train, 0.7, &phis, &s, &vec![design.initial_state; 6]);
}

#[test]
fn diverging_lanes_report_the_scalar_error() {
    // Non-finite and exploding initial states next to healthy lanes.
    let t = paper_train(40, 20, 0.08);
    let y0s = [
        [0.0; 6],
        [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0; 6],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1e12],
        [0.1; 6],
    ];
    let phis = [0.1, 0.1, 0.2, 0.3, 0.4];
    check_lanes(&t, 0.9, &phis, &fixed(10, 10, 100), &y0s);
    let r: Vec<_> = phis
        .iter()
        .zip(&y0s)
        .map(|(&p, y0)| simulate(&t, 0.9, p, &fixed(10, 10, 100), y0, None))
        .collect();
    assert!(r[0].is_ok() && r[1].is_err() && r[3].is_err() && r[4].is_ok());
    // The error names the simulation's operating point (the lanes give the
    // same errors, checked above).
    let msg = r[3].as_ref().unwrap_err().to_string();
    assert!(
        msg.starts_with("integration diverged for Omega1 = 0.9, phi2 = 0.3 at tau = "),
        "{msg}"
    );

    // Negative damping: every lane grows, and the lanes cross the
    // divergence limit at different steps (checked every Tp).
    let unstable = paper_train(40, 20, -0.03);
    let y0s: Vec<[f64; 6]> = [1e-3, 1.0, 1e3, 1e6, 3e7]
        .iter()
        .map(|&a| [a, a, 0.0, 0.0, 0.0, 0.0])
        .collect();
    let phis = [0.0, 0.1, 0.2, 0.3, 0.4];
    let s = fixed(400, 10, 50);
    check_lanes(&unstable, 1.2, &phis, &s, &y0s);
    let steps: std::collections::BTreeSet<String> = scalar_all(&unstable, 1.2, &phis, &s, &y0s)
        .into_iter()
        .inspect(|f| assert!(f.starts_with("error Diverged"), "{f}"))
        .collect();
    assert!(steps.len() >= 3, "{steps:?}");
}

#[test]
fn invalid_inputs_are_per_lane_errors_like_the_scalar_path() {
    let t = paper_train(40, 20, 0.08);
    let s = fixed(10, 4, 100);
    let phis = [0.1, 1.5, f64::NAN, 0.3, -0.2];
    check_lanes(&t, 0.9, &phis, &s, &[[0.0; 6]; 5]);
    // Every lane invalid, and an invalid speed.
    check_lanes(&t, 0.9, &[2.0, -1.0], &s, &[[0.0; 6]; 2]);
    check_lanes(&t, -1.0, &[0.1, 0.2, 0.3], &s, &[[0.0; 6]; 3]);
    // Misuse of the call itself.
    let isa = Isa::detect();
    assert!(simulate_lanes::<4>(&t, 0.9, &[0.1; 5], &s, &[[0.0; 6]; 5], isa).is_err());
    assert!(simulate_lanes::<4>(&t, 0.9, &[], &s, &[], isa).is_err());
    assert!(simulate_lanes::<4>(&t, 0.9, &[0.1], &s, &[[0.0; 6]; 2], isa).is_err());
    assert!(simulate_lanes::<3>(&t, 0.9, &[0.1], &s, &[[0.0; 6]], isa).is_err());
}

fn auto(measure_tp: u32, cap_tp: u32, periodic_window: bool) -> SimSettings {
    SimSettings {
        measure_periods: measure_tp,
        transient_cap_periods: cap_tp,
        periodic_window,
        ..SimSettings::default()
    }
}

#[test]
fn automatic_transients_end_per_lane_as_in_the_scalar_path() {
    // Lanes of one group whose automatic transients end at different
    // times: near the primary resonance the phasings converge after
    // different numbers of system periods, some not at all before the cap
    // (the chaos study runs all to the cap), and with `periodic_window` the windows differ too.
    let t = paper_train(40, 20, 0.08);
    let phis: Vec<f64> = (0..8).map(|k| 0.0625 * k as f64).collect();
    let y0s: Vec<[f64; 6]> = (0..8)
        .map(|k| [0.3 * k as f64, -0.1 * k as f64, 0.0, 0.0, 0.0, 0.2])
        .collect();
    // The advisor's extrapolated transients (docs/model.md section 22)
    // jump per lane, as the scalar path does.
    let extrapolating = SimSettings {
        extrapolate_transient: true,
        ..auto(50, 600, true)
    };
    for (w, n) in [(0.7, 8), (0.95, 5), (1.45, 3)] {
        check_lanes(&t, w, &phis[..n], &auto(20, 600, false), &y0s[..n]);
        check_lanes(&t, w, &phis[..n], &auto(50, 600, true), &y0s[..n]);
        check_lanes(&t, w, &phis[..n], &extrapolating, &y0s[..n]);
    }
    let mut chaos = paper_train(40, 20, 0.02);
    chaos.params.e1 = 0.3;
    chaos.params.e2 = 0.3;
    let phis = [0.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.05];
    check_lanes(&chaos, 1.8, &phis, &auto(20, 300, true), &[[0.0; 6]; 7]);
    // The transient lengths really differ between lanes (else the test
    // shows nothing); the chaotic lanes above all run to the cap.
    let lengths: std::collections::BTreeSet<u64> = (0..8)
        .map(|k| {
            simulate(
                &t,
                0.7,
                0.0625 * k as f64,
                &auto(20, 600, false),
                &y0s[k],
                None,
            )
            .unwrap()
            .transient
            .periods
        })
        .collect();
    assert!(lengths.len() >= 3, "{lengths:?}");
    // The extrapolating lanes above did jump: shorter transients.
    let tp = |s: &SimSettings| -> u64 {
        (0..8)
            .map(|k| {
                let r = simulate(&t, 0.7, 0.0625 * k as f64, s, &y0s[k], None).unwrap();
                r.transient.periods
            })
            .sum()
    };
    let (jumped, plain) = (tp(&extrapolating), tp(&auto(50, 600, true)));
    assert!(jumped < plain, "{jumped} / {plain} Tp");
    // 40/21 (system period 40 Tp): the convergence test on one point per
    // mesh period (stride) with a periodic window.
    let t21 = paper_train(40, 21, 0.08);
    check_lanes(
        &t21,
        0.8,
        &[0.0, 0.006, 0.012, 0.018, 0.024],
        &auto(80, 400, true),
        &[[0.0; 6]; 5],
    );
    // A lane diverging in its automatic transient beside converging ones.
    let unstable = paper_train(40, 20, -0.03);
    let y0s = [[1e-3; 6], [1e6; 6], [3e7; 6]];
    check_lanes(
        &unstable,
        1.2,
        &[0.0, 0.1, 0.2],
        &auto(10, 3000, true),
        &y0s,
    );
    check_lanes(
        &t,
        0.9,
        &[0.1, 0.2],
        &auto(10, 60, false),
        &[[0.0; 6], [f64::NAN; 6]],
    );
}

#[test]
fn continuation_sweeps_in_lanes_equal_the_scalar_sweeps() {
    // The advisor's settings (automatic transient, periodic window) and
    // the default ones, through the primary resonance with its jumps, both
    // directions; 11 phasings (a group of 8 and one of 3).
    let t = paper_train(40, 20, 0.08);
    let omegas: Vec<f64> = (0..9).map(|k| 0.6 + 0.025 * k as f64).collect();
    let phis: Vec<f64> = (0..11).map(|k| 0.045 * k as f64).collect();
    for s in [
        auto(20, 600, true),
        auto(20, 600, false),
        fixed(30, 10, 200),
    ] {
        for mode in [Sweep::Both, Sweep::Up, Sweep::Down] {
            let y0 = [0.0; 6];
            let a = sweep(&t, &omegas, &phis, mode, &s, &y0, &|_| {}).unwrap();
            let b = sweep_scalar(&t, &omegas, &phis, mode, &s, &y0, &|_| {}).unwrap();
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "{mode:?} {s:?}");
            assert_eq!(sweep_json(&a), sweep_json(&b));
        }
    }
    // A phasing that diverges leaves the group; the sweep fails in both.
    let unstable = paper_train(40, 20, -0.03);
    let s = auto(10, 200, true);
    let a = sweep(
        &unstable,
        &[1.1, 1.2],
        &phis,
        Sweep::Both,
        &s,
        &[1e6; 6],
        &|_| {},
    );
    let b = sweep_scalar(
        &unstable,
        &[1.1, 1.2],
        &phis,
        Sweep::Both,
        &s,
        &[1e6; 6],
        &|_| {},
    );
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    // Every phasing diverges; the error is that of the first in output
    // order, in both paths, whatever the threads did first.
    let e = a.unwrap_err().to_string();
    assert!(
        e.starts_with("the response grows without bound for Omega1 = 1.1, phi2 = 0:"),
        "{e}"
    );
}

#[test]
fn a_coarse_and_a_fine_line_in_lanes_equal_their_own_sweeps() {
    // The sizing loop's band evaluation: one phasing on a speed grid and on
    // the grid with every interval halved, through the primary resonance,
    // walked together (shared speeds in lanes, the midpoints alone).
    let t = paper_train(40, 20, 0.08);
    let coarse: Vec<f64> = (0..6).map(|k| 0.6 + 0.04 * k as f64).collect();
    let fine: Vec<f64> = (0..11)
        .map(|k| {
            if k % 2 == 0 {
                coarse[k / 2]
            } else {
                0.5 * (coarse[k / 2] + coarse[k / 2 + 1])
            }
        })
        .collect();
    let y0 = [0.0; 6];
    for s in [auto(20, 600, true), fixed(30, 10, 200)] {
        for mode in [Sweep::Both, Sweep::Up, Sweep::Down, Sweep::Independent] {
            let one = |w: &[f64]| sweep_scalar(&t, w, &[0.3], mode, &s, &y0, &|_| {});
            let (c, f) = sweep_pair(&t, &coarse, &fine, 0.3, mode, &s, &y0, &|_| {});
            assert_eq!(format!("{c:?}"), format!("{:?}", one(&coarse)), "{mode:?}");
            assert_eq!(format!("{f:?}"), format!("{:?}", one(&fine)), "{mode:?}");
        }
    }
    // Grids that do not interleave, a single speed, and invalid values
    // give what the two sweeps give.
    let s = fixed(10, 4, 100);
    let other = [0.61, 0.7, 0.8];
    for (a, b) in [
        (&coarse[..], &other[..]),
        (&coarse[..1], &coarse[..1]),
        (&[0.6, f64::NAN][..], &[0.6, 0.7, 0.8][..]),
    ] {
        let one = |w: &[f64]| sweep_scalar(&t, w, &[0.3], Sweep::Both, &s, &y0, &|_| {});
        let (c, f) = sweep_pair(&t, a, b, 0.3, Sweep::Both, &s, &y0, &|_| {});
        assert_eq!(format!("{c:?}"), format!("{:?}", one(a)));
        assert_eq!(format!("{f:?}"), format!("{:?}", one(b)));
    }
    // One line diverges at a shared speed: it stops there with the scalar
    // error, the other runs on.
    let unstable = paper_train(40, 20, -0.03);
    let s = fixed(40, 10, 50);
    let (c, f) = sweep_pair(
        &unstable,
        &[1.1, 1.2],
        &[1.1, 1.15, 1.2],
        0.2,
        Sweep::Both,
        &s,
        &[1e6; 6],
        &|_| {},
    );
    let one = |w: &[f64]| sweep_scalar(&unstable, w, &[0.2], Sweep::Both, &s, &[1e6; 6], &|_| {});
    assert_eq!(format!("{c:?}"), format!("{:?}", one(&[1.1, 1.2])));
    assert_eq!(format!("{f:?}"), format!("{:?}", one(&[1.1, 1.15, 1.2])));
    assert!(c.is_err() && f.is_err());
}

#[test]
fn outer_jobs_share_the_threads_and_leave_results_alone() {
    let t = paper_train(40, 20, 0.08);
    let omegas = [0.7, 0.8, 0.9];
    let phis = [0.1, 0.2, 0.35];
    let s = auto(20, 600, true);
    let y0 = [0.0; 6];
    let alone = sweep(&t, &omegas, &phis, Sweep::Both, &s, &y0, &|_| {}).unwrap();
    let n = rayon::current_num_threads();
    let marks: Vec<OuterJob> = (0..2 * n).map(|_| OuterJob::start()).collect();
    // Twice as many jobs as threads in flight: one thread each.
    assert_eq!(free_threads(), 1);
    let shared = sweep(&t, &omegas, &phis, Sweep::Both, &s, &y0, &|_| {}).unwrap();
    drop(marks);
    assert_eq!(sweep_json(&alone), sweep_json(&shared));
}

#[test]
fn the_band_objective_with_its_refinement_is_the_two_evaluations() {
    use gearopt::design::objective::{BandObjective, DEFAULT_WEIGHTS};
    use gearopt::input::Directions;
    let t = paper_train(40, 20, 0.08);
    let n = rayon::current_num_threads();
    for directions in [Directions::Both, Directions::Down, Directions::Independent] {
        let o = BandObjective::uniform(
            [0.62, 0.82],
            5,
            DEFAULT_WEIGHTS,
            directions,
            auto(20, 600, true),
        )
        .unwrap();
        let y0 = [0.0; 6];
        let want = (
            o.eval(&t, 0.27, &y0, &|_| {}),
            o.refined().eval(&t, 0.27, &y0, &|_| {}),
        );
        // Alone (the two evaluations in parallel), and with the pool busy
        // with other jobs (the two lines side by side in lanes).
        let alone = o.eval_with_refined(&t, 0.27, &y0, &|_| {});
        let marks: Vec<OuterJob> = (0..2 * n).map(|_| OuterJob::start()).collect();
        let shared = o.eval_with_refined(&t, 0.27, &y0, &|_| {});
        drop(marks);
        for got in [alone, shared] {
            assert_eq!(format!("{got:?}"), format!("{want:?}"), "{directions:?}");
        }
    }
}

#[test]
fn group_sizes_cover_every_phasing() {
    for isa in Isa::supported() {
        for n in 0..40 {
            for min_groups in [1, 2, 3, 64] {
                let g = group_sizes(n, isa, min_groups);
                assert_eq!(g.iter().sum::<usize>(), n);
                assert!(g.iter().all(|&k| (1..=isa.lanes()).contains(&k)));
                // The fewest groups that fit, but at least `min_groups`.
                let fewest = n.div_ceil(isa.lanes());
                assert_eq!(g.len(), fewest.max(min_groups.min(n)));
                if g.len() == fewest {
                    // Full groups, then the remainder.
                    assert!(g.iter().rev().skip(1).all(|&k| k == isa.lanes()));
                } else {
                    // Sizes as equal as possible, larger first.
                    assert!(g.windows(2).all(|w| w[0] >= w[1] && w[0] - w[1] <= 1));
                }
            }
        }
    }
}

fn sweep_json(points: &[SweepPoint]) -> String {
    serde_json::to_string(points).unwrap()
}

#[test]
fn sweep_in_lanes_equals_the_scalar_sweep() {
    let t = paper_train(40, 20, 0.08);
    let s = fixed(20, 10, 200);
    let omegas = [0.4, 0.75, 0.95, 1.6];
    // 11 phasings: one group of 8 and one of 3 per speed.
    let phis: Vec<f64> = (0..11).map(|k| 0.045 * k as f64).collect();
    let lanes = sweep(
        &t,
        &omegas,
        &phis,
        Sweep::Independent,
        &s,
        &[0.0; 6],
        &|_| {},
    )
    .unwrap();
    let scalar = sweep_scalar(
        &t,
        &omegas,
        &phis,
        Sweep::Independent,
        &s,
        &[0.0; 6],
        &|_| {},
    )
    .unwrap();
    assert_eq!(lanes.len(), omegas.len() * phis.len());
    assert_eq!(sweep_json(&lanes), sweep_json(&scalar));
    assert_eq!(format!("{lanes:?}"), format!("{scalar:?}"));
    // A diverging sweep fails in both.
    let unstable = paper_train(40, 20, -0.03);
    let long = fixed(400, 10, 50);
    let a = sweep(
        &unstable,
        &[1.2],
        &phis,
        Sweep::Independent,
        &long,
        &[1e6; 6],
        &|_| {},
    );
    let b = sweep_scalar(
        &unstable,
        &[1.2],
        &phis,
        Sweep::Independent,
        &long,
        &[1e6; 6],
        &|_| {},
    );
    assert!(a.is_err() && b.is_err());
    // Continuation: the error is the first failing phasing's, in both
    // (the lane path stops the lines after it early).
    for mode in [Sweep::Up, Sweep::Both] {
        let a = sweep(
            &unstable,
            &[1.0, 1.2, 1.4],
            &phis,
            mode,
            &long,
            &[1e6; 6],
            &|_| {},
        );
        let b = sweep_scalar(
            &unstable,
            &[1.0, 1.2, 1.4],
            &phis,
            mode,
            &long,
            &[1e6; 6],
            &|_| {},
        );
        let run = |r: gearopt::Result<Vec<SweepPoint>>| r.map(|_| ()).unwrap_err().to_string();
        assert_eq!(run(a), run(b), "{mode:?}");
    }
}

/// The `gearopt sweep` CSV columns, written as the CLI writes them, with
/// `orders` mesh orders.
fn csv_of(points: &[SweepPoint], orders: u32) -> String {
    let mut s = format!(
        "omega1,speed_rpm,phi2,direction,rms_q1,rms_q2,rms_q3,rms_dq1,rms_dq2,rms_dq3,period,\
         separation1,separation2,backside1,backside2,transient_periods,converged{}\n",
        common::order_header(orders)
    );
    for p in points {
        let r = p.rms.to_array();
        s += &format!(
            "{},,{},independent,{},{},{},{},{},{},{},{},{},{},{},{},{}{}\n",
            p.omega1,
            p.phi2,
            r[0],
            r[1],
            r[2],
            r[3],
            r[4],
            r[5],
            p.period,
            p.separation_fraction[0],
            p.separation_fraction[1],
            p.backside_fraction[0],
            p.backside_fraction[1],
            p.transient_periods,
            p.converged,
            common::order_cells(p, orders)
        );
    }
    s
}

#[test]
fn gearopt_sweep_outputs_equal_the_scalar_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let out = assert_cmd::Command::cargo_bin("gearopt")
        .unwrap()
        .args([
            "sweep",
            "--omega1",
            "0.5:1.1:0.15",
            "--phi2",
            "0:0.45:0.05",
            "--transient-periods",
            "20",
            "--measure-periods",
            "10",
            "--json",
            "--quiet",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let design = parse_design(BUILTIN_PAPER_DESIGN, Path::new("builtin")).unwrap();
    let train = train_from_design(&design).unwrap();
    let s = SimSettings {
        transient: Transient::Fixed(20),
        measure_periods: 10,
        orders: 3,
        ..settings_from(&design.numerics)
    };
    let omegas: Vec<f64> = (0..5).map(|k| 0.5 + k as f64 * 0.15).collect();
    let phis: Vec<f64> = (0..10).map(|k| k as f64 * 0.05).collect();
    let want = sweep_scalar(
        &train,
        &omegas,
        &phis,
        Sweep::Independent,
        &s,
        &design.initial_state,
        &|_| {},
    )
    .unwrap();
    // JSON: the points as the scalar sweep serialises them, plus `speed_rpm`.
    let mut got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let points = got["points"].as_array_mut().unwrap();
    for p in points.iter_mut() {
        assert_eq!(
            p.as_object_mut().unwrap().remove("speed_rpm"),
            Some(serde_json::Value::Null)
        );
    }
    let want_json: serde_json::Value = serde_json::to_value(&want).unwrap();
    assert_eq!(
        serde_json::to_string(&got["points"]).unwrap(),
        serde_json::to_string(&want_json).unwrap()
    );
    let csv = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    assert_eq!(csv, csv_of(&want, 3));
}

#[test]
fn bifurcation_diagrams_in_lanes_equal_the_scalar_ones() {
    use gearopt::analysis::bifurcation::{
        BifurcationSettings, Param, bifurcation, bifurcation_scalar,
    };
    let mut t = paper_train(40, 20, 0.02);
    t.params.e1 = 0.3;
    t.params.e2 = 0.3;
    let s = BifurcationSettings {
        sim: auto(1, 200, false),
        points: 12,
        omega1: 1.8,
        phi2: 0.1,
        lyapunov_periods: None,
    };
    // 11 values: groups of lanes; phi2 and e share the speed and the
    // coefficients, omega1 and zeta run one value at a time.
    for (param, values) in [
        (
            Param::Phi2,
            (0..11).map(|k| 0.04 * k as f64).collect::<Vec<_>>(),
        ),
        (Param::E, (0..11).map(|k| 0.05 + 0.03 * k as f64).collect()),
        (Param::E2, (0..6).map(|k| 0.1 * k as f64).collect()),
        (Param::Omega1, vec![1.5, 1.6, 1.7]),
        (Param::Zeta, vec![0.02, 0.05]),
    ] {
        let a = bifurcation(&t, param, &values, &s, &[0.0; 6], &|_| {}).unwrap();
        let b = bifurcation_scalar(&t, param, &values, &s, &[0.0; 6], &|_| {}).unwrap();
        assert_eq!(format!("{a:?}"), format!("{b:?}"), "{param:?}");
        assert_eq!(a.len(), values.len());
    }
    // An invalid value is an error in both.
    let bad = [0.1, -0.2, 0.3];
    assert!(bifurcation(&t, Param::E, &bad, &s, &[0.0; 6], &|_| {}).is_err());
    assert!(bifurcation_scalar(&t, Param::E, &bad, &s, &[0.0; 6], &|_| {}).is_err());
}

#[test]
fn lanes_of_several_trains_must_differ_only_in_the_error_amplitudes() {
    use gearopt::analysis::lanes::simulate_group_of;
    let t = paper_train(40, 20, 0.08);
    let mut e = t.clone();
    e.params.e1 = 0.2;
    let mut z = t.clone();
    z.params.zeta = [0.05; 7];
    let s = fixed(20, 10, 200);
    let isa = Isa::detect();
    let got = simulate_group_of(
        &[&t, &e, &t],
        0.9,
        &[0.1, 0.1, 0.3],
        &s,
        &[[0.0; 6]; 3],
        isa,
    )
    .unwrap();
    for (r, tr, p) in [(&got[0], &t, 0.1), (&got[1], &e, 0.1), (&got[2], &t, 0.3)] {
        let want = simulate(tr, 0.9, p, &s, &[0.0; 6], None);
        assert_eq!(fingerprint(r), fingerprint(&want));
    }
    assert_ne!(fingerprint(&got[0]), fingerprint(&got[1]));
    let err = simulate_group_of(&[&t, &z], 0.9, &[0.1, 0.2], &s, &[[0.0; 6]; 2], isa);
    assert!(err.unwrap_err().to_string().contains("beyond e1, e2"));
    assert!(simulate_group_of(&[&t], 0.9, &[0.1, 0.2], &s, &[[0.0; 6]; 2], isa).is_err());
    assert!(simulate_group_of(&[], 0.9, &[], &s, &[], isa).is_err());
}

/// stdout of `gearopt ARGS --json --quiet` with `threads` rayon threads.
fn json_with_threads(args: &[&str], threads: &str) -> Vec<u8> {
    common::gearopt_json_bytes(args, &[("RAYON_NUM_THREADS", threads)])
}

#[test]
fn json_outputs_do_not_depend_on_the_thread_count() {
    // The lane groups follow the thread count (at least one group per
    // thread), so 1, 2 and 3 threads group the same runs differently.
    for args in [
        &[
            "sweep",
            "--omega1",
            "0.6:0.9:0.05",
            "--phi2",
            "0:0.45:0.05",
            "--direction",
            "both",
            "--transient-periods",
            "auto",
            "--measure-periods",
            "20",
        ][..],
        &[
            "sweep",
            "--omega1",
            "0.8",
            "--phi2",
            "0:0.2:0.05",
            "--transient-periods",
            "auto",
        ],
        &[
            "bifurcation",
            "--param",
            "phi2",
            "--range",
            "0:0.45:0.05",
            "--omega1",
            "1.0",
            "--points",
            "8",
        ],
        &["decline", "--omega1", "0.7:0.9:0.1", "--phi2-points", "7"],
    ] {
        let one = json_with_threads(args, "1");
        assert!(one.len() > 100, "{args:?}");
        for threads in ["2", "3"] {
            assert!(
                one == json_with_threads(args, threads),
                "{args:?} {threads} threads"
            );
        }
    }
}

#[test]
fn lanes_measure_the_mesh_orders_of_the_scalar_path() {
    // Issue 29: the window's per-row order sums, lane by lane, through
    // windows that start at different times (automatic transients, lanes
    // moving to narrower kernels with their sums), long system periods with
    // a start offset, and the contact law's piece rows.
    let with = |s: SimSettings| SimSettings { orders: 3, ..s };
    let t = paper_train(40, 20, 0.08);
    let phis: Vec<f64> = (0..8).map(|k| 0.0625 * k as f64).collect();
    let y0s: Vec<[f64; 6]> = (0..8)
        .map(|k| [0.3 * k as f64, -0.1 * k as f64, 0.0, 0.0, 0.0, 0.2])
        .collect();
    for w in [0.62, 0.9] {
        check_lanes(&t, w, &phis, &with(auto(20, 600, true)), &y0s);
        check_lanes(&t, w, &phis[..3], &with(fixed(30, 12, 200)), &y0s[..3]);
    }
    let mut t21 = paper_train(40, 21, 0.05);
    t21.params.backlash2 = 0.6;
    let s = SimSettings {
        start_offset_tp: 3,
        ..with(fixed(40, 40, 100))
    };
    check_lanes(&t21, 0.8, &[0.0, 0.004, 0.01, 0.017, 0.02], &s, &y0s[..5]);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/e-axle.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let design = parse_design(&text, &path).unwrap();
    let train = train_from_design(&design).unwrap();
    assert!(train.law.is_some(), "the e-axle runs the slice contact law");
    let s = SimSettings {
        transient: Transient::Fixed(61),
        measure_periods: 61,
        ..with(settings_from(&design.numerics))
    };
    let range = train.phasing().phasing_range;
    let phis: Vec<f64> = (0..6).map(|k| k as f64 * range / 6.0).collect();
    let r = simulate(&train, 0.5, phis[0], &s, &design.initial_state, None).unwrap();
    assert_eq!(r.orders.len(), 6);
    check_lanes(&train, 0.5, &phis, &s, &vec![design.initial_state; 6]);
}

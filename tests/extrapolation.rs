//! The advisor's extrapolated transients (docs/model.md section 22): the
//! band objective's continuation lines find the steady states of a long
//! integration (continuation lines with a fixed transient of 3000 Tp) to
//! 1e-6, on the same branches and jumping at the same speeds as the plain
//! automatic transient, in fewer mesh periods.

mod common;

use common::max_rel;
use gearopt::analysis::sweep::{Sweep, SweepPoint, sweep};
use gearopt::design::objective::BandObjective;
use gearopt::input::{Design, load_design};
use gearopt::model::GearTrain;
use gearopt::model::build::{settings_from, train_from_design};
use gearopt::settings::{SimSettings, Transient};
use std::path::Path;

fn design(path: &str) -> (Design, GearTrain) {
    let d = load_design(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
    let t = train_from_design(&d).unwrap();
    (d, t)
}

/// Both continuation lines of the objective of `path` on `n` speeds at
/// `phi2`: with the objective's settings (extrapolating), with the same
/// settings integrating the automatic transient as it comes, and with a
/// fixed transient of 3000 Tp (the reference).
type Lines = (Vec<SweepPoint>, Vec<SweepPoint>, Vec<SweepPoint>);
fn lines(path: &str, n: usize, phi2: f64) -> Lines {
    let (d, t) = design(path);
    let (band, _) = gearopt::design::check::band_of(&d, &t).unwrap();
    let o = BandObjective::uniform(
        band,
        n,
        d.advisor.weights,
        d.advisor.directions,
        settings_from(&d.numerics),
    )
    .unwrap();
    assert!(o.settings.extrapolate_transient && o.settings.periodic_window);
    let plain = SimSettings {
        extrapolate_transient: false,
        ..o.settings
    };
    let long = SimSettings {
        transient: Transient::Fixed(3000),
        ..plain
    };
    let run = |s: &SimSettings| {
        sweep(
            &t,
            &o.speeds,
            &[phi2],
            Sweep::Both,
            s,
            &d.initial_state,
            &|_| {},
        )
        .unwrap()
    };
    (run(&o.settings), run(&plain), run(&long))
}

/// Compares the lines of [`lines`] point by point: where the extrapolated
/// and the plain transient both converged, the same period label; where
/// the reference converged too, the extrapolated RMS within 1e-6 of it.
/// Returns how many points were compared with the reference.
fn compare((x, plain, long): &Lines) -> usize {
    assert!(x.len() == plain.len() && x.len() == long.len());
    let mut compared = 0;
    for ((a, b), r) in x.iter().zip(plain).zip(long) {
        assert_eq!((a.omega1, a.direction), (b.omega1, b.direction));
        if !(a.converged && b.converged) {
            continue;
        }
        assert_eq!(a.period, b.period, "Omega1 {} {:?}", a.omega1, a.direction);
        if !r.converged {
            continue;
        }
        compared += 1;
        let d = max_rel(&a.rms.to_array(), &r.rms.to_array());
        assert!(
            d < 1e-6,
            "Omega1 {} {:?}: RMS {d:e} from the reference (plain {:e})",
            a.omega1,
            a.direction,
            max_rel(&b.rms.to_array(), &r.rms.to_array())
        );
        assert_eq!(a.period, r.period, "Omega1 {} {:?}", a.omega1, a.direction);
    }
    compared
}

/// Speeds (Omega1) of each line where the RMS of q2' changes by more than
/// 20 % from the previous point: the jumps.
fn jumps(points: &[SweepPoint]) -> Vec<(String, f64)> {
    points
        .windows(2)
        .filter(|w| w[0].direction == w[1].direction)
        .filter(|w| (w[1].rms.dq2 - w[0].rms.dq2).abs() > 0.2 * w[0].rms.dq2)
        .map(|w| (format!("{:?}", w[1].direction), w[1].omega1))
        .collect()
}

#[test]
fn extrapolated_transients_land_on_the_plain_steady_states_across_the_spur_band() {
    // The spur reducer (the EV reducer of the issues) at the worst phasing
    // of its check, on its converged grid of 129 speeds: the run-up jumps
    // onto the separating branch at Omega1 = 0.3632, where an early
    // extrapolation once aimed at the orbit that had just vanished.
    let all = lines("designs/spur-reducer.toml", 129, 0.12789171993635182);
    let compared = compare(&all);
    let (x, plain, _) = &all;
    // Nearly every point converges both ways (a few quasi-periodic ones
    // run to the cap in both).
    assert!(compared >= x.len() - 30, "{compared} of {}", x.len());
    let conv = |p: &[SweepPoint]| p.iter().filter(|p| p.converged).count();
    assert!(conv(x) >= conv(plain), "{} / {}", conv(x), conv(plain));
    // The same jumps, and there are some.
    let (jx, jp) = (jumps(x), jumps(plain));
    assert_eq!(jx, jp);
    assert!(
        jp.iter()
            .any(|j| j.0 == "Up" && (j.1 - 0.3632).abs() < 1e-3),
        "{jp:?}"
    );
    // In fewer mesh periods.
    let tp = |p: &[SweepPoint]| p.iter().map(|p| p.transient_periods).sum::<u64>();
    println!(
        "spur: {compared} points against the reference; converged {} / {}; transients {} / {} Tp",
        conv(x),
        conv(plain),
        tp(x),
        tp(plain)
    );
    assert!(
        (tp(x) as f64) < 0.75 * tp(plain) as f64,
        "{} / {} Tp",
        tp(x),
        tp(plain)
    );
}

#[test]
fn extrapolated_transients_land_on_the_plain_steady_states_of_a_helical_train() {
    // The e-axle (helical, contact law, motor curve) at its as-drawn
    // phasing: a long system period (61 Tp), where the extrapolated points
    // can land within the round-off of the integration itself.
    let all = lines("designs/e-axle.toml", 33, 0.0);
    let compared = compare(&all);
    let (x, plain, _) = &all;
    let conv = |p: &[SweepPoint]| p.iter().filter(|p| p.converged).count();
    assert!(compared >= x.len() - 4, "{compared} of {}", x.len());
    assert!(conv(x) >= conv(plain), "{} / {}", conv(x), conv(plain));
    let tp = |p: &[SweepPoint]| p.iter().map(|p| p.transient_periods).sum::<u64>();
    println!(
        "e-axle: {compared} points against the reference; converged {} / {}; transients {} / {} Tp",
        conv(x),
        conv(plain),
        tp(x),
        tp(plain)
    );
    assert!(tp(x) < tp(plain), "{} / {} Tp", tp(x), tp(plain));
}

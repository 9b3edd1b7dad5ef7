//! The quasi-static side of the slice contact law (issue 26), single
//! design, on the helical, tip-relieved fixture
//! `tests/fixtures/helical-relief.toml` (automatic slices):
//!
//! * `te_20_torques`: `gearopt te`'s work without output, both stages:
//!   the laws, the Harris map of 20 torques (10 % to 200 % of the design
//!   torque), the design-torque curve, the optimal and classical tip relief
//!   (target of the issue: under a second);
//! * `train_build`: `train_from_design`, i.e. the laws plus the integrators'
//!   piece tables (stage 1 grid and the stage-2 rows), what every `check`
//!   pays once before its simulations (a cache hit after the first
//!   iteration: the laws are shared within the process);
//! * `e_axle_pieces_5_rungs` and `e_axle_doubled_pieces_5_rungs`: the piece
//!   fits behind a train of the built-in e-axle (`designs/e-axle.toml`,
//!   its automatic slices, and twice them as the advisor's resolution
//!   check builds once per full check): both stages' laws, 4 drive pieces
//!   at 5 static forces (the design torque to a quarter of it) and 2 coast
//!   pieces on 1024 phases of the mesh cycle (`pieces_flanks_into`, as the
//!   train build fits them), without the shared cache.

use criterion::{Criterion, criterion_group, criterion_main};
use gearopt::contact::{ContactLaw, FlankRequests, Piece, Workspace};
use gearopt::design::te::{TeSettings, loaded_te};
use gearopt::input::DesignForm;
use gearopt::input::load_design;
use gearopt::model::build::{design_laws, physical_stages, train_from_design, with_slices};
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/helical-relief.toml");
    let design = load_design(&fixture).unwrap();
    let mut g = c.benchmark_group("quasi_static");
    g.sample_size(10);
    g.bench_function("te_20_torques", |b| {
        b.iter(|| loaded_te(black_box(&design), &TeSettings::default()).unwrap())
    });
    g.bench_function("train_build", |b| {
        b.iter(|| train_from_design(black_box(&design)).unwrap())
    });
    let e_axle =
        load_design(&Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/e-axle.toml")).unwrap();
    let slices = train_from_design(&e_axle).unwrap().law.unwrap().slices;
    let doubled = with_slices(&e_axle, 2 * slices[0].max(slices[1]) as u32);
    for (name, d) in [
        ("e_axle_pieces_5_rungs", &e_axle),
        ("e_axle_doubled_pieces_5_rungs", &doubled),
    ] {
        let DesignForm::Physical(p) = &d.form else {
            unreachable!("the e-axle is physical")
        };
        let stages = physical_stages(d.teeth, p).unwrap();
        let laws = design_laws(d.teeth, p, &stages).unwrap();
        let torque = [
            p.torque_nm,
            p.torque_nm * d.teeth[1] as f64 / d.teeth[0] as f64,
        ];
        g.bench_function(name, |b| b.iter(|| fit_phases(black_box(&laws), torque)));
    }
    g.finish();
}

/// The fits of [`bench`]'s piece benchmarks: both stages, 1024 phases,
/// 5 rungs of 4 drive pieces and one fit of 2 coast pieces per phase; the
/// sum of the errors (N), so nothing is optimised away.
fn fit_phases(laws: &[ContactLaw; 2], pinion_torque_nm: [f64; 2]) -> f64 {
    let mut ws = Workspace::default();
    let mut outs: Vec<Vec<Piece>> = vec![Vec::new(); 5];
    let mut errors = [0.0; 5];
    let mut coast = (vec![Vec::new()], [0.0]);
    let mut total = 0.0;
    for (law, t) in laws.iter().zip(pinion_torque_nm) {
        let requests: Vec<(usize, Option<f64>)> = (0..5)
            .map(|r| {
                (
                    4,
                    Some(
                        law.static_mesh_force_n(t / (1.0 + 0.75 * r as f64 / 4.0))
                            .unwrap(),
                    ),
                )
            })
            .collect();
        for k in 0..1024 {
            let psi = k as f64 / 1024.0;
            law.pieces_flanks_into(
                psi,
                FlankRequests {
                    requests: &requests,
                    outs: &mut outs,
                    errors: &mut errors,
                },
                FlankRequests {
                    requests: &[(2, None)],
                    outs: &mut coast.0,
                    errors: &mut coast.1,
                },
                &mut ws,
            )
            .unwrap();
            total += errors.iter().sum::<f64>() + coast.1[0];
        }
    }
    total
}

criterion_group!(benches, bench);
criterion_main!(benches);

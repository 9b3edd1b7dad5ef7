//! Per-core throughput of the lane integrator (issue 10) against the scalar
//! path, single thread: the paper's 40/20 design at the fixed contract
//! (150 Tp transient + 50 Tp window at 200 steps/Tp = 40,000 RK4 steps per
//! simulation), Omega1 = 0.9, one simulation (scalar) or 4 / 8 phasings of
//! the speed in lanes, for every instruction set this CPU has.
//! ns per simulation-step = reported time / (lanes x 40,000); criterion's
//! throughput figure is simulation-steps per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gearopt::analysis::lanes::{Isa, simulate_lanes};
use gearopt::analysis::{SimSettings, StepsPerPeriod, Transient, simulate};
use gearopt::input::{BUILTIN_PAPER_DESIGN, parse_design};
use gearopt::model::build::train_from_design;
use std::hint::black_box;
use std::path::Path;

const STEPS: u64 = 40_000;

fn bench(c: &mut Criterion) {
    let design = parse_design(BUILTIN_PAPER_DESIGN, Path::new("builtin")).unwrap();
    let train = train_from_design(&design).unwrap();
    let s = SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(200),
        transient: Transient::Fixed(150),
        measure_periods: 50,
        ..Default::default()
    };
    let phis: Vec<f64> = (0..8).map(|k| 0.0625 * k as f64).collect();
    let mut g = c.benchmark_group("lanes");
    g.sample_size(10);
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("scalar", |b| {
        b.iter(|| simulate(&train, black_box(0.9), black_box(0.1), &s, &[0.0; 6], None).unwrap())
    });
    for isa in Isa::supported() {
        g.throughput(Throughput::Elements(4 * STEPS));
        g.bench_function(format!("{isa:?}/L4"), |b| {
            b.iter(|| {
                simulate_lanes::<4>(&train, black_box(0.9), &phis[..4], &s, &[[0.0; 6]; 4], isa)
                    .unwrap()
            })
        });
        g.throughput(Throughput::Elements(8 * STEPS));
        g.bench_function(format!("{isa:?}/L8"), |b| {
            b.iter(|| {
                simulate_lanes::<8>(&train, black_box(0.9), &phis, &s, &[[0.0; 6]; 8], isa).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

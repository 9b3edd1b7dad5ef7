//! Per-core throughput of the lane integrator (issue 10) against the scalar
//! path, single thread: the paper's 40/20 design at the fixed contract
//! (150 Tp transient + 50 Tp window at 200 steps/Tp = 40,000 RK4 steps per
//! simulation), Omega1 = 0.9, one simulation (scalar) or 4 / 8 phasings of
//! the speed in lanes, for every instruction set this CPU has.
//! ns per simulation-step = reported time / (lanes x 40,000); criterion's
//! throughput figure is simulation-steps per second.
//!
//! The same run also times the plain C baseline `benches/c/rk4_baseline.c`
//! (the bare scalar RK4 loop over the same table and the same fused
//! multiply-adds, built with the system C compiler at -O2 without other FP
//! contraction, `-mfma` where the CPU has FMA) and checks that its final state
//! equals the Rust scalar path's bit for bit, so both do the same work.
//! Without a C compiler (`$CC`, else `cc`) that part is skipped with a note.
//!
//! Group `window`: 4 lanes of the widest instruction set, 201 Tp as 200 Tp
//! of transient and 1 of window, then as 1 and 200: the difference is what
//! the window's observation (the moments of 10 quantities) costs a step;
//! `window-orders` adds the per-row sums of the mesh orders.
//!
//! Group `contact` (issue 26): the same contract on physical designs at
//! 9,000 rpm, the smooth law (designs/spur-reducer.toml, its synthetic
//! transmission error) against the slice contact law's piece kernels (the
//! same reducer without it: unmodified spur, 2 + 1 pieces; the helical,
//! tip-relieved fixture `tests/fixtures/helical-relief.toml`), scalar and 8
//! / 4 lanes of each vector instruction set.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gearopt::analysis::lanes::{Isa, simulate_lanes};
use gearopt::analysis::response::run_table;
use gearopt::analysis::simulate;
use gearopt::input::{BUILTIN_PAPER_DESIGN, parse_design};
use gearopt::model::GearTrain;
use gearopt::model::build::train_from_design;
use gearopt::settings::{SimSettings, StepsPerPeriod, Transient};
use std::hint::black_box;
use std::path::Path;

const STEPS: u64 = 40_000;

/// Build and run the C baseline on the table of `(0.9, 0.1)`; print its ns
/// per step and check its final state against the scalar path.
fn c_baseline(train: &GearTrain, s: &SimSettings) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
        .join("c-baseline");
    std::fs::create_dir_all(&dir).unwrap();
    let exe = dir.join("rk4_baseline");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let mut args = vec!["-O2", "-ffp-contract=off"];
    if gearopt::model::fma_in_hardware() {
        args.push("-mfma");
    }
    let built = std::process::Command::new(&cc)
        .args(&args)
        .arg("-o")
        .arg(&exe)
        .arg(root.join("benches/c/rk4_baseline.c"))
        .arg("-lm")
        .status();
    if !matches!(built, Ok(st) if st.success()) {
        eprintln!("C baseline skipped: `{cc}` could not build benches/c/rk4_baseline.c");
        return;
    }
    let (plan, table) = run_table(train, 0.9, 0.1, s).unwrap();
    let c = train.coefficients();
    let mut bytes = Vec::new();
    bytes.extend((table.len() as u64).to_le_bytes());
    bytes.extend(STEPS.to_le_bytes());
    let head = [
        plan.h,
        c.c11,
        c.k11,
        c.c13,
        c.k13,
        c.c22,
        c.k22,
        c.c23,
        c.k23,
        c.c33,
        c.k33,
        c.c31,
        c.k31,
        c.c32,
        c.k32,
        c.backlash[0],
        c.backlash[1],
    ];
    for v in head.iter().chain(&[0.0; 6]).chain(table.iter().flatten()) {
        bytes.extend(v.to_le_bytes());
    }
    let file = dir.join("table.bin");
    std::fs::write(&file, bytes).unwrap();
    let out = std::process::Command::new(&exe)
        .arg(&file)
        .arg("20")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let rust = simulate(train, 0.9, 0.1, s, &[0.0; 6], None)
        .unwrap()
        .final_state;
    let want: Vec<String> = rust
        .iter()
        .map(|v| format!("{:016x}", v.to_bits()))
        .collect();
    let got: Vec<&str> = text
        .lines()
        .find_map(|l| l.strip_prefix("final "))
        .unwrap()
        .split(' ')
        .collect();
    assert_eq!(
        got, want,
        "the C loop must compute the scalar path's states"
    );
    let ns = text
        .lines()
        .find_map(|l| l.strip_prefix("ns_per_step "))
        .unwrap();
    eprintln!(
        "lanes/c-baseline: {ns} ns per step (best of 20 runs of {STEPS} steps; final state bit-identical to the scalar path)"
    );
}

fn bench(c: &mut Criterion) {
    let design = parse_design(BUILTIN_PAPER_DESIGN, Path::new("builtin")).unwrap();
    let train = train_from_design(&design).unwrap();
    let s = SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(200),
        transient: Transient::Fixed(150),
        measure_periods: 50,
        ..Default::default()
    };
    c_baseline(&train, &s);
    let phis: Vec<f64> = (0..8).map(|k| 0.0625 * k as f64).collect();
    let mut g = c.benchmark_group("lanes");
    g.sample_size(10);
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("scalar", |b| {
        b.iter(|| simulate(&train, black_box(0.9), black_box(0.1), &s, &[0.0; 6], None).unwrap())
    });
    for isa in Isa::supported() {
        g.throughput(Throughput::Elements(2 * STEPS));
        g.bench_function(format!("{isa:?}/L2"), |b| {
            b.iter(|| {
                simulate_lanes::<2>(&train, black_box(0.9), &phis[..2], &s, &[[0.0; 6]; 2], isa)
                    .unwrap()
            })
        });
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
    // What the window's observation costs: the same 40,200 steps of 4
    // lanes as 200 Tp of transient and 1 Tp of window, and as 1 Tp of
    // transient and 200 Tp of window (widest instruction set).
    if let Some(&isa) = Isa::supported().last() {
        let phis8 = &phis;
        let phis = &phis[..4];
        let mut g = c.benchmark_group("window");
        g.sample_size(10);
        g.throughput(Throughput::Elements(4 * 201 * 200));
        // `window-orders`: the window also summing 3 mesh orders per stage
        // (docs/model.md section 23).
        for (name, t, m, orders) in [
            ("transient", 200, 1, 0),
            ("window", 1, 200, 0),
            ("window-orders", 1, 200, 3),
        ] {
            let s = SimSettings {
                transient: Transient::Fixed(t),
                measure_periods: m,
                orders,
                ..s
            };
            g.bench_function(format!("{isa:?}/L4/{name}"), |b| {
                b.iter(|| {
                    simulate_lanes::<4>(&train, black_box(0.9), phis, &s, &[[0.0; 6]; 4], isa)
                        .unwrap()
                })
            });
            if name != "transient" {
                // The 8-lane kernel (AVX-512F's own observation where the
                // CPU has it): twice the simulation-steps.
                let all = &phis8[..8];
                g.throughput(Throughput::Elements(8 * 201 * 200));
                g.bench_function(format!("{isa:?}/L8/{name}"), |b| {
                    b.iter(|| {
                        simulate_lanes::<8>(&train, black_box(0.9), all, &s, &[[0.0; 6]; 8], isa)
                            .unwrap()
                    })
                });
                g.throughput(Throughput::Elements(4 * 201 * 200));
            }
        }
        g.finish();
    }
}

/// The `contact` group (module docs).
fn bench_contact(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let load = |rel: &str, edit: &dyn Fn(String) -> String| {
        let text = std::fs::read_to_string(root.join(rel)).unwrap();
        train_from_design(&parse_design(&edit(text), Path::new(rel)).unwrap()).unwrap()
    };
    let keep = |t: String| t;
    let no_te = |t: String| {
        t.lines()
            .filter(|l| !l.starts_with("static_te_um") && !l.starts_with("quality"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let trains = [
        ("smooth", load("designs/spur-reducer.toml", &keep)),
        ("spur-pieces", load("designs/spur-reducer.toml", &no_te)),
        (
            "helical-pieces",
            load("tests/fixtures/helical-relief.toml", &keep),
        ),
    ];
    let s = SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(200),
        transient: Transient::Fixed(150),
        measure_periods: 50,
        ..Default::default()
    };
    let phis: Vec<f64> = (0..8).map(|k| 0.0625 * k as f64).collect();
    let y0 = [1.5, 1.5, 0.5, 0.0, 0.0, 0.0];
    let isas: Vec<Isa> = Isa::supported()
        .into_iter()
        .filter(|&i| i != Isa::Baseline)
        .collect();
    let mut g = c.benchmark_group("contact");
    g.sample_size(10);
    for (name, train) in &trains {
        eprintln!("contact/{name}: law {:?}", train.law_kind());
        let w = train.physical.as_ref().unwrap().omega1_from_rpm(9000.0);
        g.throughput(Throughput::Elements(STEPS));
        g.bench_function(format!("{name}/scalar"), |b| {
            b.iter(|| simulate(train, black_box(w), black_box(0.1), &s, &y0, None).unwrap())
        });
        for &isa in &isas {
            g.throughput(Throughput::Elements(4 * STEPS));
            g.bench_function(format!("{name}/{isa:?}/L4"), |b| {
                b.iter(|| {
                    simulate_lanes::<4>(train, black_box(w), &phis[..4], &s, &[y0; 4], isa).unwrap()
                })
            });
            g.throughput(Throughput::Elements(8 * STEPS));
            g.bench_function(format!("{name}/{isa:?}/L8"), |b| {
                b.iter(|| {
                    simulate_lanes::<8>(train, black_box(w), &phis, &s, &[y0; 8], isa).unwrap()
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench, bench_contact);
criterion_main!(benches);

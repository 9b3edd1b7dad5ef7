//! The advisor's band objective with its steady states integrated or found
//! as periodic orbits (issue 11, item 5; `gearopt::design::steady`): 17
//! speeds over the band, run-up and run-down, 4 phasings, single thread.
//! Cases: the paper's Table 2 train with a tenth of its shaft damping
//! (lightly damped, every point an orbit) and designs/spur-reducer.toml as
//! shipped (where `auto` keeps the integration).

use criterion::{Criterion, criterion_group, criterion_main};
use gearopt::analysis::sweep::phasing_grid;
use gearopt::design::objective::BandObjective;
use gearopt::input::SteadyState;
use gearopt::input::{DesignOverride, load_design_with};
use gearopt::model::build::{settings_from, train_from_design};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("orbit_objective");
    g.sample_size(10);
    for (name, path, sets) in [
        (
            "table2_light",
            "designs/paper-table2.toml",
            &["shaft.damping_ratio=0.001"][..],
        ),
        ("spur_reducer", "designs/spur-reducer.toml", &[][..]),
    ] {
        let sets: Vec<DesignOverride> = sets
            .iter()
            .map(|s| DesignOverride::parse(s).unwrap())
            .collect();
        let d = load_design_with(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path), &sets).unwrap();
        let t = train_from_design(&d).unwrap();
        let (band, _) = gearopt::design::check::band_of(&d, &t).unwrap();
        let base = BandObjective::uniform(
            band,
            17,
            d.advisor.weights,
            d.advisor.directions,
            settings_from(&d.numerics),
        )
        .unwrap();
        let phis = phasing_grid(&t, 4);
        for mode in [SteadyState::Integrate, SteadyState::Shooting] {
            let o = base.clone().with_steady_state(mode, &t);
            g.bench_function(format!("{name}/{}", mode.name()), |b| {
                b.iter(|| {
                    pool.install(|| o.eval_many(&t, &phis, &d.initial_state, &|_| {}).unwrap())
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

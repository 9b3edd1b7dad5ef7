//! Work estimates of a check (simulations and RK4 steps before it runs).

use super::*;
use crate::design::objective::BandObjective;
use crate::design::search::achievable_phasings;
use crate::error::Result;
use crate::input::Design;
use crate::model::GearTrain;
use crate::settings::SimSettings;

/// Speed-grid refinement levels [`work_estimate`] assumes: one refinement
/// that does not converge, then one that does (what designs/spur-reducer.toml
/// and designs/paper-table2.toml do; the paper's dimensionless designs
/// converge at the first level and need about half the simulations).
pub const ESTIMATE_LEVELS: usize = 2;

/// Objective evaluations [`work_estimate`] assumes per Brent run of the
/// phasing search (3 to 5 measured on the shipped designs).
pub const ESTIMATE_BRENT_EVALS: usize = 4;

/// Central estimate of the simulations of [`check_design`] (for progress
/// and budgets), following its steps: the phasing grid
/// ([`search_settings`]) on the starting speed grid; [`ESTIMATE_LEVELS`]
/// refinement levels (each: best and worst phasing on the grid with every
/// interval halved, and the rest of the phasing grid there when it is not
/// the last), none with a fixed `advisor.speeds`, none past
/// `advisor.max_speeds`; [`ESTIMATE_BRENT_EVALS`] evaluations per Brent run
/// (`refine` minima and the maximum); the tolerance, rounding and
/// doubled-stiffness evaluations, the two on the grid twice as dense, and
/// one per reachable spline phasing. Each evaluation is one simulation per
/// speed and sweep direction. Exact but for the Brent count when the levels
/// match; 0 when the design has no band.
///
/// With load cases: each case's check on its band and torque (the case's
/// train is estimated by the design's, whose natural frequencies it
/// shares), plus per case the combined search's Brent runs and resolution
/// checks and one evaluation per other case's optimum (docs/advice.md
/// section 1c).
pub fn work_estimate(design: &Design, train: &GearTrain, settings: &SimSettings) -> u64 {
    if design.load_cases.is_empty() {
        return case_work(design, train, settings).0;
    }
    let n = design.load_cases.len() as u64;
    design
        .load_cases
        .iter()
        .filter_map(|c| design.for_load_case(c).ok())
        .map(|d| {
            let (all, last, per_eval) = case_work(&d, train, settings);
            all.saturating_add(last)
                .saturating_add((n - 1).saturating_mul(per_eval))
        })
        .fold(0u64, u64::saturating_add)
}

/// [`work_estimate`] of one case: every simulation, those of its last
/// level's Brent runs and resolution checks, and those of one evaluation
/// on its final grid.
fn case_work(design: &Design, train: &GearTrain, settings: &SimSettings) -> (u64, u64, u64) {
    let Ok(o) = start_objective(design, train, settings) else {
        return (0, 0, 0);
    };
    let s = search_settings(design, train);
    let branches = (o.simulations() / o.speeds.len().max(1)) as u64;
    let g = s.grid_points as u64;
    let finer = |n: u64| if n >= 2 { 2 * n - 1 } else { n };
    let mut n = o.speeds.len() as u64;
    let mut evals_at = vec![(g, n)];
    if design.advisor.speeds.is_none() && n >= 2 {
        for level in 0..ESTIMATE_LEVELS {
            let f = finer(n);
            if f > design.advisor.max_speeds as u64 {
                break;
            }
            evals_at.push((2, f));
            if level + 1 < ESTIMATE_LEVELS {
                evals_at.push((g.saturating_sub(2), f));
                n = f;
            }
        }
    }
    let runs = if s.refine > 0 { s.refine as u64 + 1 } else { 0 };
    let doubled = if matches!(stiffness_of(design, train).1, "auto" | "slices") {
        2
    } else {
        0
    };
    let reachable = design.spline_positions.map_or(0, |k| {
        achievable_phasings(design.teeth[2], k, train.phasing().phasing_range).len() as u64
    });
    evals_at.push((
        runs * ESTIMATE_BRENT_EVALS as u64 + 3 + doubled + reachable,
        n,
    ));
    evals_at.push((2, finer(n)));
    let sims = |e: &[(u64, u64)]| -> u64 {
        e.iter()
            .map(|&(evals, speeds)| evals * speeds * branches)
            .sum()
    };
    (
        sims(&evals_at),
        sims(&evals_at[evals_at.len() - 2..]),
        n * branches,
    )
}

/// Estimated work of [`check_design`] before it runs: [`work_estimate`]
/// simulations at the mean planned steps of the starting objective's
/// speeds (the automatic transient's linear estimate and the window of a
/// converged periodic response; `steps_max`: every transient to its cap
/// and the full window); memory the largest excitation table on each of `threads` threads. A
/// speed the planner refuses (e.g. an automatic step count above the
/// maximum) is its error.
pub fn check_work(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
    threads: usize,
) -> Result<crate::analysis::budget::Work> {
    let (_, steps, steps_max, table) = mean_simulation(design, train, settings)?;
    let sims = work_estimate(design, train, settings);
    Ok(crate::analysis::budget::Work {
        simulations: sims,
        steps: sims.saturating_mul(steps),
        steps_max: sims.saturating_mul(steps_max),
        // The remembered evaluations ([`super::memo`]) at their bound.
        memory_bytes: table
            .saturating_mul(threads.max(1) as u64)
            .saturating_add(crate::design::memo::MEMO_MAX_BYTES),
        output_bytes: 0,
        sets: 0,
    })
}

/// The starting objective, the mean planned steps and mean most steps of
/// one simulation over its speeds, and the largest excitation table, bytes.
pub(super) fn mean_simulation(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
) -> Result<(BandObjective, u64, u64, u64)> {
    let o = start_objective(design, train, settings)?;
    let planner = crate::analysis::budget::Planner::new(train);
    let (mut steps, mut steps_max, mut table) = (0u64, 0u64, 0u64);
    for &w in &o.speeds {
        let s = planner.simulation(w, &o.settings)?;
        steps = steps.saturating_add(s.steps);
        steps_max = steps_max.saturating_add(s.steps_max);
        table = table.max(s.table_bytes);
    }
    let n = o.speeds.len().max(1) as u64;
    Ok((o, steps / n, steps_max / n, table))
}

/// Estimated work of one [`band_loads`] of `design` on the starting
/// objective's speed count (the coarse grid and the grid twice as dense,
/// every branch), as [`check_work`] estimates a check.
///
/// # Errors
/// As [`check_work`].
pub fn band_loads_work(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
) -> Result<crate::analysis::budget::Work> {
    let (o, steps, steps_max, table) = mean_simulation(design, train, settings)?;
    let n = o.speeds.len() as u64;
    let branches = (o.simulations() / o.speeds.len().max(1)) as u64;
    let finer = if n >= 2 { 2 * n - 1 } else { n };
    let sims = branches.saturating_mul(n + finer);
    Ok(crate::analysis::budget::Work {
        simulations: sims,
        steps: sims.saturating_mul(steps),
        steps_max: sims.saturating_mul(steps_max),
        memory_bytes: table.saturating_mul(2),
        output_bytes: 0,
        sets: 0,
    })
}

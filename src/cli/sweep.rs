//! `gearopt sweep` and `gearopt decline`: frequency responses, phasing maps
//! and the phasing benefit.

use super::budget::{BudgetArgs, print_dry_run, threads};
use super::common::{
    NumericsArgs, OrdersArg, SetArgs, SpeedRangeArgs, parse_range, progress_bar, speed_rpm,
};
use super::output::{num, outln, print_json, write_output_with};
use super::shard::{Outcome, ShardArgs, Study};
use super::{design_or_builtin, input_error};
use anyhow::Result;
use gearopt::analysis::sweep::{
    Decline, Direction, MapPoint, Sweep, SweepPoint, UnboundedPoint, decline, sweep_map,
};
use gearopt::model::GearTrain;
use gearopt::model::build::{settings_from, train_from_design};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Continuation direction flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DirectionArg {
    /// Ascending Omega1, carrying the state over.
    Up,
    /// Descending Omega1, carrying the state over.
    Down,
    /// Up, then down (with a phi2 range: both for every phi2, in parallel).
    Both,
}

/// Flags of `gearopt sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Design file (TOML); the built-in paper design when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    #[command(flatten)]
    load_case: super::common::LoadCaseArg,
    #[command(flatten)]
    speed: SpeedRangeArgs,
    /// Phasing: one value or `A:B:STEP` for the speed x phi2 map; default the design's `phi2`.
    #[arg(long, allow_hyphen_values = true)]
    phi2: Option<String>,
    /// Continuation: each point starts from the previous point's final state.
    /// Without it every point starts from the design's initial state.
    #[arg(long, value_enum)]
    direction: Option<DirectionArg>,
    /// Output folder for the CSV and SVG files (created if missing).
    #[arg(long, default_value = "gearopt-out/sweep")]
    out: PathBuf,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    orders: OrdersArg,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    dry_run: super::common::DryRunArg,
    #[command(flatten)]
    budget: BudgetArgs,
    #[command(flatten)]
    shard: ShardArgs,
}

/// Flags of `gearopt decline`.
#[derive(Debug, clap::Args)]
pub struct DeclineArgs {
    /// Design file (TOML); the built-in paper design when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    #[command(flatten)]
    speed: SpeedRangeArgs,
    /// Number of phi2 values evenly over [0, Phi_2).
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(2..=100_000), allow_negative_numbers = true)]
    phi2_points: u32,
    /// Output folder for the CSV and SVG files (created if missing).
    #[arg(long, default_value = "gearopt-out/decline")]
    out: PathBuf,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    budget: BudgetArgs,
    #[command(flatten)]
    shard: ShardArgs,
}

/// Approximate bytes per sweep point: the point held (the CSV, the table
/// and the JSON are streamed: only written, not held), its CSV line, its
/// table line and (with `--json`) its JSON object.
const POINT_BYTES: u64 = std::mem::size_of::<SweepPoint>() as u64;
const CSV_POINT_BYTES: u64 = 400;
/// The reference of a point in the JSON list (`--json`).
const POINT_OUT_BYTES: u64 = std::mem::size_of::<gearopt::front::SweepRow>() as u64;
const TABLE_POINT_BYTES: u64 = 140;
const JSON_POINT_BYTES: u64 = 1500;
/// One order of one stage: its JSON object, its four CSV cells.
const JSON_ORDER_BYTES: u64 = 300;
const CSV_ORDER_BYTES: u64 = 90;

/// Estimated work of `omegas` x `phis` points on `lines` branches.
fn sweep_estimate(
    train: &GearTrain,
    omegas: &[f64],
    phis: usize,
    lines: usize,
    settings: &gearopt::settings::SimSettings,
    json: bool,
) -> Result<gearopt::analysis::budget::Work> {
    // Each measured order adds an object to the JSON and four cells per
    // stage to the CSV.
    let orders = settings.orders as u64;
    let text = if json {
        JSON_POINT_BYTES + orders * 2 * JSON_ORDER_BYTES
    } else {
        TABLE_POINT_BYTES
    } + orders * 2 * CSV_ORDER_BYTES;
    Ok(gearopt::analysis::budget::sweep_work(
        train,
        omegas,
        phis,
        lines,
        settings,
        threads(),
        (
            POINT_BYTES + if json { POINT_OUT_BYTES } else { 0 },
            CSV_POINT_BYTES + text,
        ),
    )?)
}

/// Estimated RK4 steps of one simulation at each speed (the cost of a
/// work item for `--shard`).
pub(crate) fn speed_costs(
    train: &GearTrain,
    omegas: &[f64],
    settings: &gearopt::settings::SimSettings,
) -> Result<Vec<f64>> {
    let planner = gearopt::analysis::budget::Planner::new(train);
    omegas
        .iter()
        .map(|&w| Ok(planner.simulation(w, settings)?.steps as f64))
        .collect()
}

/// The item range `r` of a `phis x speeds` grid (phi2-major, `speeds` per
/// row) as rectangles `(phi2 range, speed range)` in item order: a cut
/// first row, the whole rows, a cut last row.
fn rectangles(
    r: std::ops::Range<usize>,
    speeds: usize,
) -> Vec<(std::ops::Range<usize>, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    if r.is_empty() {
        return out;
    }
    let (k0, i0) = (r.start / speeds, r.start % speeds);
    let (k1, i1) = (r.end / speeds, r.end % speeds);
    if k0 == k1 {
        out.push((k0..k0 + 1, i0..i1));
        return out;
    }
    let mut first_full = k0;
    if i0 > 0 {
        out.push((k0..k0 + 1, i0..speeds));
        first_full += 1;
    }
    if first_full < k1 {
        out.push((first_full..k1, 0..speeds));
    }
    if i1 > 0 {
        out.push((k1..k1 + 1, 0..i1));
    }
    out
}

/// Create the `--out` folder and check that it takes files, before the
/// computation: a usage error naming `--out` otherwise.
pub(crate) fn out_dir(dir: &Path) -> Result<()> {
    super::output::check_dir("--out", dir)
}

fn direction_name(d: Direction) -> &'static str {
    match d {
        Direction::Independent => "independent",
        Direction::Up => "up",
        Direction::Down => "down",
    }
}

/// `speed_rpm` for a CSV cell: empty for a dimensionless design.
fn rpm_cell(train: &GearTrain, omega1: f64) -> String {
    speed_rpm(train, omega1)
        .map(|v| v.to_string())
        .unwrap_or_default()
}

/// Run `gearopt sweep`.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    let design = a
        .load_case
        .apply_noted(design_or_builtin(a.design.as_deref(), &a.set)?, quiet)?;
    let train = train_from_design(&design)?;
    let settings = a
        .orders
        .apply(a.numerics.apply(settings_from(&design.numerics)));
    let omegas = a.speed.omegas(&train)?;
    let phis = match &a.phi2 {
        Some(t) => parse_range("phi2", t)?,
        None => vec![design.phi2],
    };
    if let Some(p) = phis.iter().find(|p| !(0.0..1.0).contains(*p)) {
        return Err(input_error(format!(
            "invalid --phi2 value {p}: expected values in [0, 1)"
        )));
    }
    let mode = match a.direction {
        None => Sweep::Independent,
        Some(DirectionArg::Up) => Sweep::Up,
        Some(DirectionArg::Down) => Sweep::Down,
        Some(DirectionArg::Both) => Sweep::Both,
    };
    let lines = if mode == Sweep::Both { 2 } else { 1 };
    // Work items: one continuation chain per phi2 (its lines must run in
    // order), or one independent point, phi2-major as the output.
    let continuation = mode != Sweep::Independent;
    let items = if continuation {
        phis.len()
    } else {
        phis.len() * omegas.len()
    };
    let costs: Vec<f64> = if !super::shard::needs_costs(&a.shard) {
        Vec::new()
    } else if continuation {
        let per_speed = speed_costs(&train, &omegas, &settings)?;
        vec![per_speed.iter().sum::<f64>() * lines as f64; phis.len()]
    } else {
        let per_speed = speed_costs(&train, &omegas, &settings)?;
        phis.iter()
            .flat_map(|_| per_speed.iter().copied())
            .collect()
    };
    let whole = sweep_estimate(&train, &omegas, phis.len(), lines, &settings, a.json.on)?;
    let (work, share) = super::shard::work_share(&a.shard, &costs, whole)?;
    if a.dry_run.on {
        return print_dry_run("sweep", &work, &a.budget, a.json.on);
    }
    a.budget.check(
        &work,
        &format!(
            "sweep of {} ({} speeds) x {} ({} phasings) x {lines} branches = {} points{share}",
            a.speed.flag_text(),
            omegas.len(),
            a.phi2
                .as_ref()
                .map_or("the design's phi2".to_string(), |t| format!("--phi2 {t}")),
            phis.len(),
            whole.simulations
        ),
        threads(),
    )?;
    out_dir(&a.out)?;
    let mine = super::shard::share(&a.shard, items, &costs)?;
    let sims_per_item = if continuation {
        (omegas.len() * lines) as u64
    } else {
        1
    };
    let pb = progress_bar(mine.len() as u64 * sims_per_item, quiet, "sweep");
    let study = Study {
        command: "sweep",
        dir: &a.out,
        items,
        costs,
        min_chunk: 8 * threads(),
        json: a.json.on,
    };
    // An item's points: one line per phasing (continuation) or one point;
    // a response that grows without bound is marked, and ends its line.
    let run_part = |r: std::ops::Range<usize>| -> Result<Vec<Vec<MapPoint>>> {
        let y0 = &design.initial_state;
        let progress = |n| pb.inc(n);
        if continuation {
            Ok(sweep_map(
                &train, &omegas, &phis[r], mode, &settings, y0, &progress,
            )?)
        } else {
            let mut out = Vec::with_capacity(r.len());
            for (pr, or) in rectangles(r, omegas.len()) {
                out.extend(sweep_map(
                    &train,
                    &omegas[or],
                    &phis[pr],
                    Sweep::Independent,
                    &settings,
                    y0,
                    &progress,
                )?);
            }
            Ok(out)
        }
    };
    let all: Vec<MapPoint> = match super::shard::run(&a.shard, study, quiet, run_part)? {
        Outcome::All(items) => items.into_iter().flatten().collect(),
        Outcome::Part => {
            pb.finish_and_clear();
            return Ok(());
        }
    };
    pb.finish_and_clear();
    let report = gearopt::SweepReport::new(&design.name, &train, all, settings.orders);
    write_output_with(
        &a.out.join("sweep.csv"),
        |w| Ok(report.write_csv(&train, w)),
    )?;
    let points: Vec<SweepPoint> = report.points.iter().map(|r| r.point.clone()).collect();
    super::plots::sweep_plots(
        &a.out,
        &design.name,
        &train,
        &omegas,
        &phis,
        &points,
        report.unbounded.len(),
    )?;
    if a.json.on {
        return print_json(&report);
    }
    let (all, unbounded) = (&report.all, &report.unbounded);
    let physical = train.physical.is_some();
    let unbounded_text = if unbounded.is_empty() {
        String::new()
    } else {
        format!(", {} of them with an unbounded response", unbounded.len())
    };
    outln!(
        "Sweep of {} ({}{unbounded_text}; files in {})",
        design.name,
        count(all.len(), "point"),
        a.out.display()
    )?;
    let rpm_head = if physical {
        format!(" {:>9}", "rpm")
    } else {
        String::new()
    };
    // The mesh-order-1 force of each stage: dB re 1 N, or units k_m b_n.
    let order_head = match (settings.orders > 0, physical) {
        (false, _) => String::new(),
        (true, true) => format!(" {:>11} {:>11}", "F1 o1 (dB)", "F2 o1 (dB)"),
        (true, false) => format!(" {:>11} {:>11}", "F1 o1", "F2 o1"),
    };
    outln!(
        "  {:>9}{rpm_head} {:>7} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>8}{order_head}",
        "Omega1",
        "phi2",
        "branch",
        "q1",
        "q2",
        "q3",
        "q1'",
        "q2'",
        "q3'",
        "period"
    )?;
    for m in all {
        let rpm = speed_rpm(&train, m.omega1())
            .map(|v| format!(" {:>9}", num(v)))
            .unwrap_or_default();
        let p = match m {
            MapPoint::Bounded(p) => p,
            MapPoint::Unbounded(u) => {
                outln!(
                    "  {:>9}{rpm} {:>7} {:>11} unbounded: left |state| < {:e} in mesh period {:.0} with {} steps per Tp, in {:.0} with {}",
                    num(u.finding.omega1),
                    num(u.finding.phi2),
                    direction_name(u.direction),
                    u.finding.limit,
                    u.finding.diverged_at_tp[0],
                    u.finding.steps_per_period[0],
                    u.finding.diverged_at_tp[1],
                    u.finding.steps_per_period[1]
                )?;
                continue;
            }
        };
        let r = p.rms.to_array().map(num);
        let order_cells = if settings.orders > 0 {
            let cell = |stage: u8| {
                p.orders
                    .iter()
                    .find(|o| o.stage == stage && o.order == 1)
                    .map_or(String::new(), |o| match o.force_db {
                        Some(db) => format!("{db:.1}"),
                        None => num(o.force),
                    })
            };
            format!(" {:>11} {:>11}", cell(1), cell(2))
        } else {
            String::new()
        };
        outln!(
            "  {:>9}{rpm} {:>7} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>8}{order_cells}",
            num(p.omega1),
            num(p.phi2),
            direction_name(p.direction),
            r[0],
            r[1],
            r[2],
            r[3],
            r[4],
            r[5],
            p.period.to_string()
        )?;
    }
    if let Some(u) = unbounded.first() {
        let ends = if continuation {
            " On a continuation line it is the line's last point: there is no state to go on from \
             (with both directions, that phasing's run-down is not run)."
        } else {
            ""
        };
        outln!(
            "  Unbounded response at {} (no steady state: white cells in the maps, period `unbounded` in \
             sweep.csv, `unbounded` in --json).{ends} First: {}",
            count(unbounded.len(), "point"),
            u.finding.evidence()
        )?;
    }
    if mode == Sweep::Both {
        print_hysteresis(&train, &phis, &points, unbounded)?;
    }
    Ok(())
}

/// `n` and `noun`, plural unless one: `1 point`, `3 points`.
fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// Relative difference (%) of two RMS values, against the larger.
fn rel_diff_pct(a: f64, b: f64) -> f64 {
    let m = a.abs().max(b.abs());
    if m > 0.0 {
        100.0 * (a - b).abs() / m
    } else {
        0.0
    }
}

/// Up against down per phi2: RMS q1' of both branches at each speed.
fn branch_pairs(points: &[SweepPoint], phi2: f64) -> Vec<(f64, f64, f64)> {
    let on = |d: Direction| {
        points
            .iter()
            .filter(move |p| p.phi2 == phi2 && p.direction == d)
    };
    on(Direction::Up)
        .filter_map(|u| {
            on(Direction::Down)
                .find(|d| d.omega1 == u.omega1)
                .map(|d| (u.omega1, u.rms.dq1, d.rms.dq1))
        })
        .collect()
}

/// Speeds where the up and down branches differ (coexisting solutions), per phi2.
fn print_hysteresis(
    train: &GearTrain,
    phis: &[f64],
    points: &[SweepPoint],
    unbounded: &[UnboundedPoint],
) -> Result<()> {
    const JUMP_PCT: f64 = 1.0;
    let speed = |w: f64| match speed_rpm(train, w) {
        Some(rpm) => format!("{} ({} rpm)", num(w), num(rpm)),
        None => num(w),
    };
    outln!(
        "  up vs down (RMS q1'), per phi2: largest difference, and the speeds where they differ by > {JUMP_PCT} %"
    )?;
    for &phi in phis {
        if let Some(u) = unbounded.iter().find(|u| u.finding.phi2 == phi) {
            outln!(
                "    phi2 = {:<8} no comparison: the run-{} is unbounded at {}",
                num(phi),
                direction_name(u.direction),
                speed(u.finding.omega1)
            )?;
            continue;
        }
        let pairs = branch_pairs(points, phi);
        let Some(&(w_max, u, d)) = pairs
            .iter()
            .max_by(|a, b| rel_diff_pct(a.1, a.2).total_cmp(&rel_diff_pct(b.1, b.2)))
        else {
            continue;
        };
        let apart: Vec<f64> = pairs
            .iter()
            .filter(|(_, u, d)| rel_diff_pct(*u, *d) > JUMP_PCT)
            .map(|p| p.0)
            .collect();
        let band = match (apart.first(), apart.last()) {
            (Some(&lo), Some(&hi)) => {
                let span = if lo == hi {
                    speed(lo)
                } else {
                    format!("{} to {}", speed(lo), speed(hi))
                };
                format!("{span} ({} of {} speeds)", apart.len(), pairs.len())
            }
            _ => "none: a single branch".into(),
        };
        outln!(
            "    phi2 = {:<8} {:>9} % at {:<24} apart: {band}",
            num(phi),
            num(rel_diff_pct(u, d)),
            speed(w_max)
        )?;
    }
    Ok(())
}

/// Write the decline CSV (one row per speed) to `w`.
fn decline_csv(
    w: &mut dyn std::io::Write,
    train: &GearTrain,
    rows: &[Decline],
) -> std::io::Result<()> {
    w.write_all(b"omega1,speed_rpm")?;
    for d in ["q1", "q2", "q3", "dq1", "dq2", "dq3"] {
        for f in [
            "max",
            "worst_phi2",
            "min",
            "best_phi2",
            "at_zero",
            "decline_pct",
            "gain_vs_zero_pct",
        ] {
            write!(w, ",{d}_{f}")?;
        }
    }
    w.write_all(b"\n")?;
    for r in rows {
        write!(w, "{},{}", r.omega1, rpm_cell(train, r.omega1))?;
        for m in [&r.q1, &r.q2, &r.q3, &r.dq1, &r.dq2, &r.dq3] {
            write!(
                w,
                ",{},{},{},{},{},{},{}",
                m.max,
                m.worst_phi2,
                m.min,
                m.best_phi2,
                m.at_zero,
                m.decline_pct,
                m.gain_vs_zero_pct
            )?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Run `gearopt decline`.
pub fn run_decline(a: DeclineArgs, quiet: bool) -> Result<()> {
    let design = design_or_builtin(a.design.as_deref(), &a.set)?;
    let train = train_from_design(&design)?;
    let settings = a.numerics.apply(settings_from(&design.numerics));
    let omegas = a.speed.omegas(&train)?;
    let n = a.phi2_points as usize;
    // Work items: the speeds (each with its whole phasing grid).
    let costs: Vec<f64> = if super::shard::needs_costs(&a.shard) {
        speed_costs(&train, &omegas, &settings)?
            .into_iter()
            .map(|c| c * n as f64)
            .collect()
    } else {
        Vec::new()
    };
    let whole = sweep_estimate(&train, &omegas, n, 1, &settings, a.json.on)?;
    let (work, share) = super::shard::work_share(&a.shard, &costs, whole)?;
    a.budget.check(
        &work,
        &format!(
            "decline over {} ({} speeds) x --phi2-points {n} = {} simulations{share}",
            a.speed.flag_text(),
            omegas.len(),
            whole.simulations
        ),
        threads(),
    )?;
    out_dir(&a.out)?;
    let mine = super::shard::share(&a.shard, omegas.len(), &costs)?;
    let pb = progress_bar((mine.len() * n) as u64, quiet, "decline");
    let study = Study {
        command: "decline",
        dir: &a.out,
        items: omegas.len(),
        costs,
        min_chunk: 2 * threads(),
        json: a.json.on,
    };
    let rows = match super::shard::run(&a.shard, study, quiet, |r| {
        Ok(decline(
            &train,
            &omegas[r],
            n,
            &settings,
            &design.initial_state,
            &|k| pb.inc(k),
        )?)
    })? {
        Outcome::All(rows) => rows,
        Outcome::Part => {
            pb.finish_and_clear();
            return Ok(());
        }
    };
    pb.finish_and_clear();
    write_output_with(&a.out.join("decline.csv"), |w| {
        Ok(decline_csv(w, &train, &rows))
    })?;
    super::plots::decline_plot(&a.out, &design.name, &train, &rows)?;
    if a.json.on {
        #[derive(Serialize)]
        struct Row<'a> {
            #[serde(flatten)]
            row: &'a Decline,
            speed_rpm: Option<f64>,
        }
        #[derive(Serialize)]
        struct Out<'a> {
            design: &'a str,
            phasing_range: f64,
            phi2_points: usize,
            points: Vec<Row<'a>>,
        }
        let out = Out {
            design: &design.name,
            phasing_range: train.phasing().phasing_range,
            phi2_points: n,
            points: rows
                .iter()
                .map(|r| Row {
                    row: r,
                    speed_rpm: speed_rpm(&train, r.omega1),
                })
                .collect(),
        };
        return print_json(&out);
    }
    outln!(
        "Phasing benefit for {} over phi2 in [0, {}) ({} values; files in {})",
        design.name,
        num(train.phasing().phasing_range),
        n,
        a.out.display()
    )?;
    let rpm_head = if train.physical.is_some() {
        format!(" {:>9}", "rpm")
    } else {
        String::new()
    };
    outln!(
        "  {:>9}{rpm_head} {:>12} {:>10} {:>10} {:>12} {:>12} {:>12}",
        "Omega1",
        "decline q1'",
        "best phi2",
        "worst phi2",
        "vs phi2=0",
        "decline q2'",
        "decline q3'"
    )?;
    for r in &rows {
        let rpm = speed_rpm(&train, r.omega1)
            .map(|v| format!(" {:>9}", num(v)))
            .unwrap_or_default();
        outln!(
            "  {:>9}{rpm} {:>11}% {:>10} {:>10} {:>11}% {:>11}% {:>11}%",
            num(r.omega1),
            num(r.dq1.decline_pct),
            num(r.dq1.best_phi2),
            num(r.dq1.worst_phi2),
            num(r.dq1.gain_vs_zero_pct),
            num(r.dq2.decline_pct),
            num(r.dq3.decline_pct)
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::rectangles;

    #[test]
    fn rectangles_cover_an_item_range_in_order() {
        for speeds in 1..6 {
            let n = 4 * speeds;
            for a in 0..=n {
                for b in a..=n {
                    let items: Vec<usize> = rectangles(a..b, speeds)
                        .into_iter()
                        .flat_map(|(pr, or)| {
                            pr.flat_map(move |k| or.clone().map(move |i| k * speeds + i))
                        })
                        .collect();
                    assert_eq!(items, (a..b).collect::<Vec<_>>(), "{a}..{b}, {speeds}");
                }
            }
        }
    }
}

//! `gearopt bifurcation`, `gearopt portrait` and `gearopt lyapunov`.

use super::budget::{BudgetArgs, print_dry_run, threads};
use super::common::{
    NumericsArgs, SetArgs, SpeedArgs, csv_flag, mid_band_omega1, parse_range, progress_bar,
    rpm_range, speed_axis_label, speed_axis_value, speed_rpm,
};
use super::output::{csv_row, num, outln, print_json, write_output_with};
use super::sweep::out_dir;
use super::{design_or_builtin, input_error};
use anyhow::Result;
use clap::ValueEnum as _;
use gearopt::analysis::bifurcation::{BifurcationPoint, BifurcationSettings, Param, bifurcation};
use gearopt::analysis::budget::{LyapunovWork, Planner, PointBytes, Work, bifurcation_work};
use gearopt::analysis::lyapunov::gear_lyapunov;
use gearopt::analysis::response::{HISTORY_COLUMNS, History, HistorySink};
use gearopt::analysis::simulate;
use gearopt::model::GearTrain;
use gearopt::model::build::{settings_from, train_from_design};
use std::path::PathBuf;

/// Parameter flag of `gearopt bifurcation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ParamArg {
    /// Stage-2 phasing.
    Phi2,
    /// Stage-1 mesh frequency Omega1 (dimensionless).
    Omega1,
    /// Input speed in rpm (physical designs), converted to Omega1.
    SpeedRpm,
    /// All damping ratios.
    Zeta,
    /// Stage-1 transmission-error amplitude.
    E1,
    /// Stage-2 transmission-error amplitude.
    E2,
    /// Both transmission-error amplitudes.
    E,
}

/// Flags of `gearopt bifurcation`.
#[derive(Debug, clap::Args)]
pub struct BifurcationArgs {
    /// Design file (TOML); the built-in paper design when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    /// The swept parameter (`speed-rpm`: the speed in input rpm; its range in rpm).
    #[arg(long, value_enum)]
    param: ParamArg,
    /// Parameter values `A:B:STEP` (rpm for `--param speed-rpm`).
    #[arg(long, allow_hyphen_values = true)]
    range: String,
    // The operating speed when the parameter is not omega1 or speed-rpm.
    #[command(flatten)]
    speed: SpeedArgs,
    /// Phasing when it is not the parameter; default the design's `phi2`.
    #[arg(long, allow_negative_numbers = true)]
    phi2: Option<f64>,
    /// Poincare points per value (one per system period).
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=100_000), allow_negative_numbers = true)]
    points: u32,
    /// Also compute the largest Lyapunov exponent per value.
    #[arg(long)]
    lyapunov: bool,
    /// Renormalisation run of the Lyapunov exponent after the transient, in Tp.
    #[arg(long, default_value_t = 1000, value_parser = tau_periods, allow_negative_numbers = true)]
    lyapunov_periods: u64,
    /// Output folder (created if missing).
    #[arg(long, default_value = "gearopt-out/bifurcation")]
    out: PathBuf,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    dry_run: super::common::DryRunArg,
    #[command(flatten)]
    budget: BudgetArgs,
    #[command(flatten)]
    shard: super::shard::ShardArgs,
}

/// Flags of `gearopt portrait`.
#[derive(Debug, clap::Args)]
pub struct PortraitArgs {
    /// Design file (TOML); the built-in paper design when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    #[command(flatten)]
    speed: SpeedArgs,
    /// Phasing phi2 in [0, 1); default the design's `phi2`.
    #[arg(long, allow_negative_numbers = true)]
    phi2: Option<f64>,
    /// Output folder (created if missing).
    #[arg(long, default_value = "gearopt-out/portrait")]
    out: PathBuf,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    dry_run: super::common::DryRunArg,
    #[command(flatten)]
    budget: BudgetArgs,
}

/// Flags of `gearopt lyapunov`.
#[derive(Debug, clap::Args)]
pub struct LyapunovArgs {
    /// Design file (TOML); the built-in paper design when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    #[command(flatten)]
    speed: SpeedArgs,
    /// Phasing phi2 in [0, 1); default the design's `phi2`.
    #[arg(long, allow_negative_numbers = true)]
    phi2: Option<f64>,
    /// Renormalisation run after the transient, in Tp (at least 1000 recommended).
    #[arg(long, default_value_t = 1000, value_parser = tau_periods, allow_negative_numbers = true)]
    periods: u64,
    /// Write the convergence history (tau, running estimate) to this CSV file
    /// (`-`: to standard output, in place of the table).
    #[arg(long)]
    csv: Option<PathBuf>,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    dry_run: super::common::DryRunArg,
    #[command(flatten)]
    budget: BudgetArgs,
}

/// A run length in Tp, an integer in [1, 10^7] (clap's u64 parser would not
/// name the range for a negative value).
fn tau_periods(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(n) if (1..=10_000_000).contains(&n) => Ok(n),
        _ => Err(format!("`{s}` is not an integer in [1, 10000000]")),
    }
}

fn param(p: ParamArg) -> Param {
    match p {
        ParamArg::Phi2 => Param::Phi2,
        ParamArg::Omega1 | ParamArg::SpeedRpm => Param::Omega1,
        ParamArg::Zeta => Param::Zeta,
        ParamArg::E1 => Param::E1,
        ParamArg::E2 => Param::E2,
        ParamArg::E => Param::E,
    }
}

/// The parameter as written on the command line (`speed-rpm`, `e1`, ...).
fn param_name(p: ParamArg) -> String {
    p.to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default()
}

/// Axis label of a bifurcation parameter, with its meaning and unit.
fn param_label(p: ParamArg, train: &GearTrain) -> String {
    match p {
        ParamArg::Omega1 | ParamArg::SpeedRpm => speed_axis_label(train).into(),
        ParamArg::Phi2 => "phi2 (stage-2 mesh phasing, cycles)".into(),
        ParamArg::Zeta => "zeta (all damping ratios)".into(),
        ParamArg::E1 => "e1 (stage-1 transmission-error amplitude, b_n)".into(),
        ParamArg::E2 => "e2 (stage-2 transmission-error amplitude, b_n)".into(),
        ParamArg::E => "e (both transmission-error amplitudes, b_n)".into(),
    }
}

/// Approximate bytes per Poincare point of a bifurcation: held (two
/// values; the CSV and JSON are streamed), its CSV row and (with `--json`)
/// its two JSON numbers.
const BIFURCATION_HELD_BYTES: u64 = 16;
const BIFURCATION_CSV_BYTES: u64 = 120;
const BIFURCATION_JSON_BYTES: u64 = 80;

/// Write the bifurcation CSV (one row per Poincare point) to `w`.
fn bifurcation_csv(
    w: &mut dyn std::io::Write,
    train: &GearTrain,
    points: &[BifurcationPoint],
) -> std::io::Result<()> {
    w.write_all(
        b"value,omega1,speed_rpm,phi2,period,k,poincare_q1,poincare_q2,lle,lle_second_half\n",
    )?;
    for p in points {
        let l = p.lle.map(|v| v.to_string()).unwrap_or_default();
        let h = p.lle_second_half.map(|v| v.to_string()).unwrap_or_default();
        let rpm = speed_rpm(train, p.omega1)
            .map(|v| v.to_string())
            .unwrap_or_default();
        for (k, (a, b)) in p.poincare_q1.iter().zip(&p.poincare_q2).enumerate() {
            writeln!(
                w,
                "{},{},{rpm},{},{},{k},{a},{b},{l},{h}",
                p.value, p.omega1, p.phi2, p.period
            )?;
        }
    }
    Ok(())
}

/// Run `gearopt bifurcation`.
pub fn run_bifurcation(a: BifurcationArgs, quiet: bool) -> Result<()> {
    let design = design_or_builtin(a.design.as_deref(), &a.set)?;
    let train = train_from_design(&design)?;
    let speed_param = matches!(a.param, ParamArg::Omega1 | ParamArg::SpeedRpm);
    if speed_param && (a.speed.omega1.is_some() || a.speed.speed_rpm.is_some()) {
        return Err(input_error(format!(
            "--param {} sweeps the speed: give its values with --range, not --omega1/--speed-rpm",
            param_name(a.param)
        )));
    }
    let values = match a.param {
        ParamArg::SpeedRpm => rpm_range(&train, &a.range)?,
        _ => parse_range("range", &a.range)?,
    };
    let omega1 = match a.speed.omega1(&train)? {
        Some(w) => w,
        // Replaced by the parameter's values.
        None if speed_param => 1.0,
        None => mid_band_omega1(&design, &train)?,
    };
    let s = BifurcationSettings {
        sim: a.numerics.apply(settings_from(&design.numerics)),
        points: a.points,
        omega1,
        phi2: a.phi2.unwrap_or(design.phi2),
        lyapunov_periods: a.lyapunov.then_some(a.lyapunov_periods),
    };
    let per_point = BIFURCATION_CSV_BYTES + if a.json.on { BIFURCATION_JSON_BYTES } else { 0 };
    // Work items: the parameter values, each costed as its own diagram.
    let costs = if !super::shard::needs_costs(&a.shard) {
        Vec::new()
    } else {
        values
            .iter()
            .map(|v| {
                let one = std::slice::from_ref(v);
                let w = bifurcation_work(
                    &train,
                    param(a.param),
                    one,
                    &s,
                    1,
                    PointBytes { held: 0, output: 0 },
                )?;
                Ok(w.steps as f64)
            })
            .collect::<Result<Vec<f64>>>()?
    };
    let whole = bifurcation_work(
        &train,
        param(a.param),
        &values,
        &s,
        threads(),
        PointBytes {
            held: BIFURCATION_HELD_BYTES,
            output: per_point,
        },
    )?;
    let (work, share) = super::shard::work_share(&a.shard, &costs, whole)?;
    if a.dry_run.on {
        return print_dry_run("bifurcation", &work, &a.budget, a.json.on);
    }
    a.budget.check(
        &work,
        &format!(
            "bifurcation over --range {} ({} values) x --points {}{}{share}",
            a.range,
            values.len(),
            a.points,
            if a.lyapunov {
                format!(" with --lyapunov --lyapunov-periods {}", a.lyapunov_periods)
            } else {
                String::new()
            }
        ),
        threads(),
    )?;
    out_dir(&a.out)?;
    let mine = super::shard::share(&a.shard, values.len(), &costs)?;
    let pb = progress_bar(mine.len() as u64, quiet, "bifurcation");
    let study = super::shard::Study {
        command: "bifurcation",
        dir: &a.out,
        items: values.len(),
        costs,
        min_chunk: 8 * threads(),
        json: a.json.on,
    };
    let outcome = super::shard::run(&a.shard, study, quiet, |r| {
        Ok(bifurcation(
            &train,
            param(a.param),
            &values[r],
            &s,
            &design.initial_state,
            &|n| pb.inc(n),
        )?)
    })?;
    pb.finish_and_clear();
    let mut points = match outcome {
        super::shard::Outcome::All(points) => points,
        super::shard::Outcome::Part => return Ok(()),
    };
    if a.param == ParamArg::SpeedRpm {
        for p in &mut points {
            p.value = speed_rpm(&train, p.omega1).unwrap_or(p.value);
        }
    }
    write_output_with(&a.out.join("bifurcation.csv"), |w| {
        Ok(bifurcation_csv(w, &train, &points))
    })?;
    let label = param_name(a.param);
    let x = |p: &BifurcationPoint| {
        if speed_param {
            speed_axis_value(&train, p.omega1)
        } else {
            p.value
        }
    };
    super::plots::bifurcation_plot(
        &a.out,
        &design.name,
        &param_label(a.param, &train),
        &x,
        &points,
    )?;
    if a.json.on {
        #[derive(serde::Serialize)]
        struct Point<'a> {
            #[serde(flatten)]
            point: &'a BifurcationPoint,
            speed_rpm: Option<f64>,
        }
        #[derive(serde::Serialize)]
        struct Out<'a> {
            design: &'a str,
            param: &'a str,
            points: Vec<Point<'a>>,
        }
        let points = points
            .iter()
            .map(|p| Point {
                point: p,
                speed_rpm: speed_rpm(&train, p.omega1),
            })
            .collect();
        return print_json(&Out {
            design: &design.name,
            param: &label,
            points,
        });
    }
    outln!(
        "Bifurcation of {} over {label} (files in {})",
        design.name,
        a.out.display()
    )?;
    outln!(
        "  {:>10} {:>12} {:>12} {:>12} {:>12}",
        label,
        "period",
        "q1 min",
        "q1 max",
        "LLE"
    )?;
    for p in &points {
        let (lo, hi) = p
            .poincare_q1
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(*v), h.max(*v))
            });
        let lle = p.lle.map(num).unwrap_or_else(|| "-".into());
        outln!(
            "  {:>10} {:>12} {:>12} {:>12} {:>12}",
            num(p.value),
            p.period.to_string(),
            num(lo),
            num(hi),
            lle
        )?;
    }
    Ok(())
}

/// Approximate bytes of one history CSV row (eleven numbers at full
/// precision).
const CSV_ROW_BYTES: u64 = 220;

/// Most orbit points drawn per phase portrait: longer windows are drawn
/// from every k-th step (the CSV keeps every step).
const PORTRAIT_PLOT_ROWS: u64 = 100_000;

/// Approximate SVG bytes per drawn orbit point.
const SVG_POINT_BYTES: u64 = 12;

/// Streams history rows to the CSV and keeps every `stride`-th row for the
/// plot; the first write error is kept.
struct PortraitRows<'a> {
    w: &'a mut dyn std::io::Write,
    err: Option<std::io::Error>,
    stride: u64,
    seen: u64,
    kept: History,
}

impl HistorySink for PortraitRows<'_> {
    fn row(&mut self, row: &[f64; HISTORY_COLUMNS]) {
        if self.err.is_none()
            && let Err(e) = csv_row(self.w, row)
        {
            self.err = Some(e);
        }
        if self.seen.is_multiple_of(self.stride) {
            self.kept.rows.push(*row);
        }
        self.seen += 1;
    }
}

/// Run `gearopt portrait`.
pub fn run_portrait(a: PortraitArgs) -> Result<()> {
    let design = design_or_builtin(a.design.as_deref(), &a.set)?;
    let train = train_from_design(&design)?;
    let settings = a.numerics.apply(settings_from(&design.numerics));
    let omega1 = a.speed.omega1_or_mid_band(&design, &train)?;
    let phi2 = a.phi2.unwrap_or(design.phi2);
    let sim = Planner::new(&train).simulation(omega1, &settings)?;
    let rows = sim.measure_tp.saturating_mul(sim.steps_per_period as u64);
    let stride = rows.div_ceil(PORTRAIT_PLOT_ROWS).max(1);
    let drawn = rows.div_ceil(stride);
    let work = Work {
        simulations: 1,
        steps: sim.steps,
        steps_max: sim.steps_max,
        // The table, and the orbit points kept for the two plots.
        memory_bytes: sim.table_bytes.saturating_add(
            drawn.saturating_mul(2 * std::mem::size_of::<[f64; HISTORY_COLUMNS]>() as u64),
        ),
        output_bytes: rows
            .saturating_mul(CSV_ROW_BYTES)
            .saturating_add(drawn.saturating_mul(2 * SVG_POINT_BYTES)),
        sets: 0,
    };
    if a.dry_run.on {
        return print_dry_run("portrait", &work, &a.budget, a.json.on);
    }
    a.budget.check(
        &work,
        &format!(
            "portrait at Omega1 = {} ({} steps/Tp, transient {} Tp, window {} Tp, {rows} CSV rows)",
            num(omega1),
            sim.steps_per_period,
            sim.transient_tp,
            sim.measure_tp
        ),
        1,
    )?;
    out_dir(&a.out)?;
    // The window's rows go to the CSV as they are computed.
    let mut result = None;
    write_output_with(&a.out.join("portrait.csv"), |w| {
        let header = format!("{}\n", History::COLUMNS.join(","));
        let err = w.write_all(header.as_bytes()).err();
        let mut sink = PortraitRows {
            w,
            err,
            stride,
            seen: 0,
            kept: History::default(),
        };
        let r = simulate(
            &train,
            omega1,
            phi2,
            &settings,
            &design.initial_state,
            Some(&mut sink),
        )?;
        result = Some((r, sink.kept));
        Ok(sink.err.map_or(Ok(()), Err))
    })?;
    let (r, hist) = result.expect("simulated");
    let rpm = speed_rpm(&train, r.omega1);
    super::plots::portrait_plot(&a.out, &design.name, &r, rpm, &hist)?;
    if a.json.on {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            design: &'a str,
            omega1: f64,
            speed_rpm: Option<f64>,
            phi2: f64,
            period: String,
            poincare: &'a [[f64; 6]],
        }
        let out = Out {
            design: &design.name,
            omega1: r.omega1,
            speed_rpm: rpm,
            phi2: r.phi2,
            period: r.period.to_string(),
            poincare: &r.poincare,
        };
        return print_json(&out);
    }
    outln!(
        "Phase portrait of {} at Omega1 = {}{}, phi2 = {}: period {} ({} Poincare points; files in {})",
        design.name,
        num(r.omega1),
        rpm_note(rpm),
        num(r.phi2),
        r.period,
        r.poincare.len(),
        a.out.display()
    )?;
    Ok(())
}

/// Approximate bytes of one row of the Lyapunov convergence CSV.
const LYAPUNOV_CSV_ROW_BYTES: u64 = 48;

/// Run `gearopt lyapunov`.
pub fn run_lyapunov(a: LyapunovArgs) -> Result<()> {
    let design = design_or_builtin(a.design.as_deref(), &a.set)?;
    let train = train_from_design(&design)?;
    let settings = a.numerics.apply(settings_from(&design.numerics));
    let omega1 = a.speed.omega1_or_mid_band(&design, &train)?;
    let phi2 = a.phi2.unwrap_or(design.phi2);
    let rpm = speed_rpm(&train, omega1);
    let csv_only = csv_flag(a.csv.as_deref(), a.json.on)?;
    let sim = Planner::new(&train).simulation(omega1, &settings)?;
    let lw = LyapunovWork::of(&train, omega1, sim.steps_per_period, a.periods)?;
    let history_bytes = lw.renormalisations.saturating_mul(16);
    let work = Work {
        simulations: 1,
        steps: sim.steps.saturating_add(lw.steps),
        steps_max: sim.steps_max.saturating_add(lw.steps),
        memory_bytes: sim
            .table_bytes
            .max(lw.table_bytes.saturating_add(history_bytes)),
        output_bytes: if a.csv.is_some() {
            lw.renormalisations.saturating_mul(LYAPUNOV_CSV_ROW_BYTES)
        } else {
            0
        },
        sets: 0,
    };
    if a.dry_run.on {
        return print_dry_run("lyapunov", &work, &a.budget, a.json.on);
    }
    a.budget.check(
        &work,
        &format!(
            "lyapunov at Omega1 = {} ({} steps/Tp, transient {} Tp, window {} Tp, then --periods {} \
             for two trajectories, {} renormalisations)",
            num(omega1),
            sim.steps_per_period,
            sim.transient_tp,
            sim.measure_tp,
            a.periods,
            lw.renormalisations
        ),
        1,
    )?;
    // The simulation fixes the step and the transient; the exponent then runs on.
    let r = simulate(&train, omega1, phi2, &settings, &design.initial_state, None)?;
    let l = gear_lyapunov(
        &train,
        omega1,
        phi2,
        r.steps_per_period,
        &r.final_state,
        0,
        a.periods,
    )?;
    if let Some(path) = &a.csv {
        write_output_with(path, |w| {
            Ok((|| {
                w.write_all(b"tau,lle\n")?;
                l.history.iter().try_for_each(|&(t, v)| csv_row(w, &[t, v]))
            })())
        })?;
    }
    if csv_only {
        return Ok(());
    }
    if a.json.on {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            design: &'a str,
            omega1: f64,
            speed_rpm: Option<f64>,
            phi2: f64,
            lle: f64,
            lle_second_half: f64,
            periods: u64,
            transient_periods: u64,
            steps_per_period: u32,
            period: String,
        }
        let out = Out {
            design: &design.name,
            omega1,
            speed_rpm: rpm,
            phi2,
            lle: l.lle,
            lle_second_half: l.lle_second_half,
            periods: a.periods,
            transient_periods: r.transient.periods,
            steps_per_period: r.steps_per_period,
            period: r.period.to_string(),
        };
        return print_json(&out);
    }
    let verdict = if l.lle > 1e-3 {
        "chaotic"
    } else if l.lle < -1e-4 {
        "periodic (stable)"
    } else {
        "marginal"
    };
    outln!(
        "Largest Lyapunov exponent of {} at Omega1 = {}{}, phi2 = {}: {} per unit tau ({verdict}); \
         second half {}; {} Tp after a {} Tp transient",
        design.name,
        num(omega1),
        rpm_note(rpm),
        num(phi2),
        num(l.lle),
        num(l.lle_second_half),
        a.periods,
        r.transient.periods
    )?;
    Ok(())
}

/// ` (N rpm input)` for a physical design, else nothing.
fn rpm_note(rpm: Option<f64>) -> String {
    rpm.map(|v| format!(" ({} rpm input)", num(v)))
        .unwrap_or_default()
}

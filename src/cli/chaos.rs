//! `gearopt bifurcation`, `gearopt portrait` and `gearopt lyapunov`.

use super::common::{
    NumericsArgs, SetArgs, SpeedArgs, csv_flag, mid_band_omega1, parse_range, progress_bar,
    rpm_range, speed_axis_label, speed_axis_value, speed_rpm,
};
use super::output::{csv, json, num, out, outln};
use super::sweep::out_dir;
use super::{design_or_builtin, input_error, write_file};
use anyhow::Result;
use clap::ValueEnum as _;
use gearopt::analysis::bifurcation::{BifurcationPoint, BifurcationSettings, Param, bifurcation};
use gearopt::analysis::lyapunov::gear_lyapunov;
use gearopt::analysis::response::History;
use gearopt::analysis::simulate;
use gearopt::model::GearTrain;
use gearopt::model::build::{settings_from, train_from_design};
use std::fmt::Write as _;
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
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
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
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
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
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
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

fn bifurcation_csv(train: &GearTrain, points: &[BifurcationPoint]) -> String {
    let mut s = String::from(
        "value,omega1,speed_rpm,phi2,period,k,poincare_q1,poincare_q2,lle,lle_second_half\n",
    );
    for p in points {
        let l = p.lle.map(|v| v.to_string()).unwrap_or_default();
        let h = p.lle_second_half.map(|v| v.to_string()).unwrap_or_default();
        let rpm = speed_rpm(train, p.omega1)
            .map(|v| v.to_string())
            .unwrap_or_default();
        for (k, (a, b)) in p.poincare_q1.iter().zip(&p.poincare_q2).enumerate() {
            let _ = writeln!(
                s,
                "{},{},{rpm},{},{},{k},{a},{b},{l},{h}",
                p.value, p.omega1, p.phi2, p.period
            );
        }
    }
    s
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
    out_dir(&a.out)?;
    let pb = progress_bar(values.len() as u64, quiet, "bifurcation");
    let mut points = bifurcation(
        &train,
        param(a.param),
        &values,
        &s,
        &design.initial_state,
        &|n| pb.inc(n),
    )?;
    pb.finish_and_clear();
    if a.param == ParamArg::SpeedRpm {
        for p in &mut points {
            p.value = speed_rpm(&train, p.omega1).unwrap_or(p.value);
        }
    }
    write_file(
        &a.out.join("bifurcation.csv"),
        &bifurcation_csv(&train, &points),
    )?;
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
    if a.json {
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
        out!(
            "{}",
            json(&Out {
                design: &design.name,
                param: &label,
                points
            })?
        )?;
        return Ok(());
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

/// Run `gearopt portrait`.
pub fn run_portrait(a: PortraitArgs) -> Result<()> {
    let design = design_or_builtin(a.design.as_deref(), &a.set)?;
    let train = train_from_design(&design)?;
    let settings = a.numerics.apply(settings_from(&design.numerics));
    let omega1 = a.speed.omega1_or_mid_band(&design, &train)?;
    let phi2 = a.phi2.unwrap_or(design.phi2);
    out_dir(&a.out)?;
    let mut hist = History::default();
    let r = simulate(
        &train,
        omega1,
        phi2,
        &settings,
        &design.initial_state,
        Some(&mut hist),
    )?;
    write_file(
        &a.out.join("portrait.csv"),
        &csv(&History::COLUMNS, hist.rows.iter().copied()),
    )?;
    let rpm = speed_rpm(&train, r.omega1);
    super::plots::portrait_plot(&a.out, &design.name, &r, rpm, &hist)?;
    if a.json {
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
        out!("{}", json(&out)?)?;
        return Ok(());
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

/// Run `gearopt lyapunov`.
pub fn run_lyapunov(a: LyapunovArgs) -> Result<()> {
    let design = design_or_builtin(a.design.as_deref(), &a.set)?;
    let train = train_from_design(&design)?;
    let settings = a.numerics.apply(settings_from(&design.numerics));
    let omega1 = a.speed.omega1_or_mid_band(&design, &train)?;
    let phi2 = a.phi2.unwrap_or(design.phi2);
    let rpm = speed_rpm(&train, omega1);
    let csv_only = csv_flag(a.csv.as_deref(), a.json)?;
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
        write_file(
            path,
            &csv(&["tau", "lle"], l.history.iter().map(|&(t, v)| [t, v])),
        )?;
    }
    if csv_only {
        return Ok(());
    }
    if a.json {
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
        out!("{}", json(&out)?)?;
        return Ok(());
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

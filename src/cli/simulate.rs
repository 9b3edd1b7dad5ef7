//! `gearopt simulate`: one operating point of a design.

use super::budget::BudgetArgs;
use super::common::{NumericsArgs, OrdersArg, SetArgs, SpeedArgs, csv_flag, speed_rpm};
use super::design_or_builtin;
use super::output::{csv_row, json, num, out, outln, write_output_with};
use anyhow::Result;
use gearopt::analysis::budget::{Planner, Work};
use gearopt::analysis::response::{HISTORY_COLUMNS, History, HistorySink};
use gearopt::analysis::{Response, simulate};
use gearopt::model::build::{settings_from, train_from_design};
use gearopt::model::physical::PhysicalScales;
use serde::Serialize;
use std::path::PathBuf;

/// Flags of `gearopt simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Design file (TOML); the built-in paper design when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    #[command(flatten)]
    load_case: super::common::LoadCaseArg,
    #[command(flatten)]
    speed: SpeedArgs,
    /// Stage-2 mesh phasing phi_2 in [0, 1) (cycles); default the design's `phi2`.
    #[arg(long, allow_negative_numbers = true)]
    phi2: Option<f64>,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    orders: OrdersArg,
    #[command(flatten)]
    json: super::common::JsonArg,
    /// Write the time history of the measurement window to this CSV file
    /// (`-`: to standard output, in place of the table).
    #[arg(long)]
    csv: Option<PathBuf>,
    #[command(flatten)]
    budget: BudgetArgs,
}

/// Approximate bytes of one history CSV row (up to sixteen numbers at full
/// precision).
const CSV_ROW_BYTES: u64 = 320;

/// Physical columns of the history CSV of a physical design, after the
/// dimensionless ones.
const PHYSICAL_COLUMNS: [&str; 5] = [
    "time_s",
    "dte1_um",
    "dte2_um",
    "mesh_force1_n",
    "mesh_force2_n",
];

/// Streams history rows as CSV lines, keeping the first write error; with
/// the scales of a physical design, each row also in s, um and N.
struct CsvRows<'a> {
    w: &'a mut dyn std::io::Write,
    err: Option<std::io::Error>,
    physical: Option<&'a PhysicalScales>,
}

impl HistorySink for CsvRows<'_> {
    fn row(&mut self, row: &[f64; HISTORY_COLUMNS]) {
        let written = match self.physical {
            None => csv_row(self.w, row),
            Some(p) => {
                let mut all = [0.0; HISTORY_COLUMNS + PHYSICAL_COLUMNS.len()];
                all[..HISTORY_COLUMNS].copy_from_slice(row);
                all[HISTORY_COLUMNS..].copy_from_slice(&[
                    row[0] / p.w_n_rad_s,
                    row[9] * p.b_n_m * 1e6,
                    row[10] * p.b_n_m * 1e6,
                    p.mesh_force_n(0, row[7]),
                    p.mesh_force_n(1, row[8]),
                ]);
                csv_row(self.w, &all)
            }
        };
        if self.err.is_none()
            && let Err(e) = written
        {
            self.err = Some(e);
        }
    }
}

/// Engineering-unit view of a response of a physical design.
#[derive(Serialize)]
struct Engineering {
    input_speed_rpm: f64,
    /// Kinematic dynamic transmission error per stage (um): RMS about its
    /// mean of the relative displacement of the pitch points along the line
    /// of action, `u_i + e_i(t)`, including the imposed static transmission
    /// error (docs/advice.md section 7).
    dte_rms_um: [f64; 2],
    /// Mesh deflection per stage (um): RMS of `u_i = b_n q_i` about its mean,
    /// what the mesh spring and the backlash see (no imposed error).
    mesh_deflection_rms_um: [f64; 2],
    /// Mean mesh deflection per stage (um), including the half backlash.
    mesh_deflection_mean_um: [f64; 2],
    /// RMS of the mesh force about its mean per stage (N).
    dynamic_mesh_force_rms_n: [f64; 2],
    /// Mean mesh force per stage (N) and the static value T1/rb1, W1 rb2/rb3.
    mean_mesh_force_n: [f64; 2],
    static_mesh_force_n: [f64; 2],
    /// Dynamic factor per stage: largest mesh force over the static one.
    dynamic_factor: [f64; 2],
}

#[derive(Serialize)]
struct Out<'a> {
    design: &'a str,
    teeth: [u32; 4],
    #[serde(flatten)]
    response: &'a Response,
    engineering: Option<Engineering>,
}

/// Run `gearopt simulate`.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    let design = a
        .load_case
        .apply_noted(design_or_builtin(a.design.as_deref(), &a.set)?, quiet)?;
    let train = train_from_design(&design)?;
    let settings = a
        .orders
        .apply(a.numerics.apply(settings_from(&design.numerics)));
    let omega1 = a.speed.omega1_or_mid_band(&design, &train)?;
    let phi2 = a.phi2.unwrap_or(design.phi2);
    let csv_only = csv_flag(a.csv.as_deref(), a.json.on)?;
    let sim = Planner::new(&train).simulation(omega1, &settings)?;
    let rows = sim.measure_tp * sim.steps_per_period as u64;
    let work = Work {
        simulations: 1,
        steps: sim.steps,
        steps_max: sim.steps_max,
        memory_bytes: sim.table_bytes,
        output_bytes: if a.csv.is_some() {
            rows.saturating_mul(CSV_ROW_BYTES)
        } else {
            0
        },
        sets: 0,
    };
    let what = format!(
        "simulate at Omega1 = {} ({} steps/Tp, transient {} Tp, window {} Tp{})",
        num(omega1),
        sim.steps_per_period,
        sim.transient_tp,
        sim.measure_tp,
        if a.csv.is_some() {
            format!(", {rows} CSV rows")
        } else {
            String::new()
        }
    );
    a.budget.check(&work, &what, 1)?;
    let run = |history: Option<&mut dyn HistorySink>| {
        simulate(
            &train,
            omega1,
            phi2,
            &settings,
            &design.initial_state,
            history,
        )
    };
    let r = match &a.csv {
        None => run(None)?,
        Some(path) => {
            // The window's rows go to the file as they are computed.
            let mut result = None;
            let physical = train.physical.as_ref();
            write_output_with(path, |w| {
                let mut header = History::COLUMNS.join(",");
                if physical.is_some() {
                    header = format!("{header},{}", PHYSICAL_COLUMNS.join(","));
                }
                let err = w.write_all(format!("{header}\n").as_bytes()).err();
                let mut sink = CsvRows { w, err, physical };
                result = Some(run(Some(&mut sink))?);
                Ok(sink.err.map_or(Ok(()), Err))
            })?;
            result.expect("simulated")
        }
    };
    if csv_only {
        return Ok(());
    }
    // The scales at this speed's torque (a torque curve's; the design's otherwise).
    let at_speed = train.at_omega1(omega1)?;
    let eng = at_speed.physical.as_ref().map(|p| {
        let fs = p.static_mesh_forces_n();
        let dyn_rms: [f64; 2] = std::array::from_fn(|s| p.mesh_force_n(s, r.mesh_force_std_dev[s]));
        Engineering {
            input_speed_rpm: speed_rpm(&train, omega1).unwrap_or_default(),
            dte_rms_um: r.dte_std_dev.map(|q| q * p.b_n_m * 1e6),
            mesh_deflection_rms_um: [r.std_dev.q1, r.std_dev.q2].map(|q| q * p.b_n_m * 1e6),
            mesh_deflection_mean_um: [r.mean.q1, r.mean.q2].map(|q| q * p.b_n_m * 1e6),
            dynamic_mesh_force_rms_n: dyn_rms,
            mean_mesh_force_n: [
                p.mesh_force_n(0, r.mesh_force_mean[0]),
                p.mesh_force_n(1, r.mesh_force_mean[1]),
            ],
            static_mesh_force_n: fs,
            dynamic_factor: [
                p.mesh_force_n(0, r.mesh_force_max[0]) / fs[0],
                p.mesh_force_n(1, r.mesh_force_max[1]) / fs[1],
            ],
        }
    });
    if a.json.on {
        out!(
            "{}",
            json(&Out {
                design: &design.name,
                teeth: design.teeth,
                response: &r,
                engineering: eng
            })?
        )?;
        return Ok(());
    }
    print_table(&design.name, &r, eng.as_ref())
}

fn print_table(name: &str, r: &Response, eng: Option<&Engineering>) -> Result<()> {
    outln!("Simulation of {name}")?;
    let speed = eng
        .map(|e| format!(" ({} rpm input)", num(e.input_speed_rpm)))
        .unwrap_or_default();
    outln!(
        "  Omega1 = {}{speed}, phi2 = {} (phasing range Phi_2 = {}; system period {} Tp)",
        num(r.omega1),
        num(r.phi2),
        num(r.phasing_range),
        r.system_period_tp
    )?;
    let t = &r.transient;
    outln!(
        "  {} steps/Tp; transient {} Tp ({}{}, residual {}); window {} Tp",
        r.steps_per_period,
        t.periods,
        t.mode,
        if t.converged {
            ", converged"
        } else {
            ", NOT converged to tolerance"
        },
        t.residual
            .map(num)
            .unwrap_or_else(|| "n/a: not contracting".into()),
        r.measure_periods
    )?;
    outln!(
        "  {:<8} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "",
        "q1",
        "q2",
        "q3",
        "q1'",
        "q2'",
        "q3'"
    )?;
    for (label, d) in [("RMS", &r.rms), ("mean", &r.mean), ("p-p", &r.peak_to_peak)] {
        let v = d.to_array().map(num);
        outln!(
            "  {label:<8} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}",
            v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            v[5]
        )?;
    }
    outln!(
        "  tooth separation: stage 1 {} %, stage 2 {} %; back-side contact: stage 1 {} %, stage 2 {} %",
        num(100.0 * r.separation_fraction[0]),
        num(100.0 * r.separation_fraction[1]),
        num(100.0 * r.backside_fraction[0]),
        num(100.0 * r.backside_fraction[1])
    )?;
    outln!(
        "  period: {} (T = system period, {} Tp)",
        r.period,
        r.system_period_tp
    )?;
    if !t.converged && t.mode == "fixed" {
        outln!(
            "  note: the transient had not died out; RMS and period may be off \
             (try --transient-periods auto)"
        )?;
    }
    if !t.converged && t.mode == "auto" {
        outln!(
            "  note: the automatic transient ended without the Poincare points converging \
             (chaotic, quasi-periodic, or still approaching an orbit at the cap)"
        )?;
    }
    if let Some(e) = eng {
        outln!(
            "  dynamic transmission error, kinematic (RMS about the mean, imposed error included): \
             stage 1 {} um, stage 2 {} um",
            num(e.dte_rms_um[0]),
            num(e.dte_rms_um[1])
        )?;
        outln!(
            "  mesh deflection (RMS about the mean): stage 1 {} um, stage 2 {} um",
            num(e.mesh_deflection_rms_um[0]),
            num(e.mesh_deflection_rms_um[1])
        )?;
        outln!(
            "  dynamic mesh force RMS: stage 1 {} N, stage 2 {} N (static {} N, {} N); dynamic factor {}, {}",
            num(e.dynamic_mesh_force_rms_n[0]),
            num(e.dynamic_mesh_force_rms_n[1]),
            num(e.static_mesh_force_n[0]),
            num(e.static_mesh_force_n[1]),
            num(e.dynamic_factor[0]),
            num(e.dynamic_factor[1])
        )?;
    }
    print_orders(&r.orders)
}

/// The mesh-order amplitudes of a response as a table (nothing when none
/// were measured).
fn print_orders(orders: &[gearopt::analysis::response::OrderAmplitude]) -> Result<()> {
    let Some(first) = orders.first() else {
        return Ok(());
    };
    if first.dte_um.is_some() {
        outln!("  mesh orders (amplitude over the window; dB re 1 um and re 1 N):")?;
        outln!(
            "  {:>5} {:>5} {:>11} {:>11} {:>11} {:>10} {:>11} {:>10}",
            "stage",
            "order",
            "input ord.",
            "f (Hz)",
            "DTE (um)",
            "DTE (dB)",
            "force (N)",
            "force (dB)"
        )?;
    } else {
        outln!("  mesh orders (amplitude over the window; DTE in b_n, force in k_m b_n):")?;
        outln!(
            "  {:>5} {:>5} {:>11} {:>11} {:>11}",
            "stage",
            "order",
            "input ord.",
            "DTE",
            "force"
        )?;
    }
    for o in orders {
        let head = format!("  {:>5} {:>5} {:>11}", o.stage, o.order, num(o.input_order));
        match (o.frequency_hz, o.dte_um, o.dte_db, o.force_n, o.force_db) {
            (Some(f), Some(um), Some(udb), Some(n), Some(ndb)) => outln!(
                "{head} {:>11} {:>11} {:>10.1} {:>11} {:>10.1}",
                num(f),
                num(um),
                udb,
                num(n),
                ndb
            )?,
            _ => outln!("{head} {:>11} {:>11}", num(o.dte), num(o.force))?,
        }
    }
    Ok(())
}

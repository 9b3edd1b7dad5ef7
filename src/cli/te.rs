//! `gearopt te`: the quasi-static transmission error of each stage of a
//! physical design (docs/model.md section 19).

use super::common::{JsonArg, SetArgs, csv_flag, parse_range};
use super::output::{csv, json, num, out, outln};
use super::{input_error, write_file};
use anyhow::Result;
use gearopt::design::te::{TeReport, TeSettings, Torques, loaded_te};
use gearopt::input::DesignForm;
use gearopt::report::plot::{Axes, Series, Style, line_plot, panels};
use std::path::PathBuf;

/// Flags of `gearopt te`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Design file (TOML, physical); the built-in e-axle (designs/e-axle.toml) when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    /// Input torques of the Harris map, N m: `A:B:STEP` or one value (each
    /// not 0; negative: the coast flank). Default 10 % to 200 % of the
    /// design torque in 20 steps.
    #[arg(
        long,
        value_name = "A:B:STEP",
        allow_hyphen_values = true,
        conflicts_with = "torque_pct"
    )]
    torque: Option<String>,
    /// The same as percentages of the design torque: `A:B:STEP` or one
    /// value.
    #[arg(long, value_name = "A:B:STEP", allow_hyphen_values = true)]
    torque_pct: Option<String>,
    /// Optimise the tip relief over the map's torques (the largest
    /// peak-to-peak) instead of at the design torque.
    #[arg(long)]
    relief_over_range: bool,
    #[command(flatten)]
    json: JsonArg,
    /// Write the loaded TE over a mesh cycle at the design torque to this
    /// CSV file (`-`: to standard output, in place of the table).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Folder for `harris.svg` (TE peak-to-peak against torque) and
    /// `te_curve.svg` (the loaded TE over a mesh cycle), created if missing.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Run `gearopt te`.
pub fn run(a: Args) -> Result<()> {
    let builtin = a.design.is_none();
    let design = super::design_or_e_axle(a.design.as_deref(), &a.set)?;
    let DesignForm::Physical(p) = &design.form else {
        return Err(input_error(format!(
            "gearopt te needs a physical design (gear geometry); {} is dimensionless",
            if builtin {
                "the built-in design"
            } else {
                "this design"
            }
        )));
    };
    let csv_only = csv_flag(a.csv.as_deref(), a.json.on)?;
    if let Some(dir) = &a.out {
        super::sweep::out_dir(dir)?;
    }
    let torques = match (&a.torque, &a.torque_pct) {
        (Some(t), _) => Torques::List(checked_torques("torque", parse_range("torque", t)?)?),
        (None, Some(t)) => Torques::List(checked_torques(
            "torque-pct",
            parse_range("torque-pct", t)?
                .into_iter()
                .map(|pct| pct / 100.0 * p.torque_nm)
                .collect(),
        )?),
        (None, None) => Torques::Design,
    };
    let report = loaded_te(
        &design,
        &TeSettings {
            torques,
            relief_over_range: a.relief_over_range,
            ..TeSettings::default()
        },
    )?;
    if let Some(path) = &a.csv {
        write_file(path, &curve_csv(&report))?;
    }
    if let Some(dir) = &a.out {
        write_file(&dir.join("harris.svg"), &harris_svg(&report)?)?;
        write_file(&dir.join("te_curve.svg"), &curve_svg(&report)?)?;
    }
    if csv_only {
        return Ok(());
    }
    if a.json.on {
        out!("{}", json(&report)?)?;
        return Ok(());
    }
    print_te(&report)
}

/// The torques of a flag, each finite and not 0 (N m).
fn checked_torques(flag: &str, t: Vec<f64>) -> Result<Vec<f64>> {
    if t.len() > MAX_TORQUES {
        return Err(input_error(format!(
            "invalid --{flag}: {} torques, expected at most {MAX_TORQUES}",
            t.len()
        )));
    }
    match t.iter().find(|v| !v.is_finite() || **v == 0.0) {
        Some(v) => Err(input_error(format!(
            "invalid --{flag} value {v}: expected torques other than 0 (negative: the coast flank)"
        ))),
        None => Ok(t),
    }
}

/// Most torques of one map (each a quasi-static solve per stage).
const MAX_TORQUES: usize = 2000;

/// The loaded TE over a mesh cycle at the design torque, CSV.
fn curve_csv(r: &TeReport) -> String {
    let mut rows = Vec::new();
    for st in &r.stages {
        let d = &st.curve;
        for (i, psi) in d.psi.iter().enumerate() {
            rows.push([
                st.stage as f64,
                *psi,
                d.te_um[i],
                d.no_load_te_um[i],
                d.stiffness_n_per_m[i],
            ]);
        }
    }
    csv(
        &[
            "stage",
            "psi",
            "loaded_te_um",
            "no_load_te_um",
            "loaded_stiffness_n_per_m",
        ],
        rows,
    )
}

/// The Harris map of both stages, SVG.
fn harris_svg(r: &TeReport) -> Result<String> {
    let series: Vec<Series> = r
        .stages
        .iter()
        .map(|st| {
            Series::new(
                format!("stage {} (pinion torque)", st.stage),
                st.points
                    .iter()
                    .map(|p| (p.torque_nm, p.te_pp_um))
                    .collect(),
                Style::Line,
            )
        })
        .collect();
    Ok(line_plot(
        &Axes::new(
            format!(
                "{}: loaded TE peak-to-peak against torque (Harris map)",
                r.design
            ),
            "pinion torque of the stage (N m)",
            "loaded static TE, peak-to-peak (um)",
        ),
        &series,
        (900, 600),
    )?)
}

/// The loaded and no-load TE over a mesh cycle at the design torque, SVG.
fn curve_svg(r: &TeReport) -> Result<String> {
    let list: Vec<(Axes, Vec<Series>)> = r
        .stages
        .iter()
        .map(|st| {
            let d = &st.curve;
            let pts = |v: &[f64]| d.psi.iter().copied().zip(v.iter().copied()).collect();
            (
                Axes::new(
                    format!(
                        "stage {}: static TE at {} N m pinion torque",
                        st.stage,
                        num(st.design_torque_nm)
                    ),
                    "mesh phase psi (cycles)",
                    "TE (um)",
                ),
                vec![
                    Series::new("loaded", pts(&d.te_um), Style::Line),
                    Series::new("no load", pts(&d.no_load_te_um), Style::Dashed),
                ],
            )
        })
        .collect();
    Ok(panels(&list, (900, 700))?)
}

/// The table of `gearopt te`.
fn print_te(r: &TeReport) -> Result<()> {
    outln!(
        "Quasi-static transmission error of {} (design torque {} N m)",
        r.design,
        num(r.design_torque_nm)
    )?;
    outln!(
        "  the dynamics run on {}",
        if r.dynamics_use_contact_law {
            "this contact law"
        } else {
            "the synthetic sinusoid of [mesh] static_te_um (this is the flanks' own TE, for comparison)"
        }
    )?;
    if let Some(g) = &r.grade_deviations {
        outln!(
            "  ISO 1328-1 grade {}: profile form f_falpha {} um and helix slope f_Hbeta {} um (gears 1-4) added to every flank at their tolerance limits",
            g.grade,
            g.profile_form_um.map(num).join(" / "),
            g.helix_slope_um.map(num).join(" / ")
        )?;
    }
    for st in &r.stages {
        outln!(
            "\nstage {}: eps_alpha {}, eps_beta {}, eps_gamma {}; {} slice{}{}",
            st.stage,
            num(st.eps_alpha),
            num(st.eps_beta),
            num(st.eps_gamma),
            st.slices,
            if st.slices == 1 { "" } else { "s" },
            if st.slices_converged {
                ""
            } else {
                " (the automatic count stopped at its bound before converging)"
            }
        )?;
        if st.helix.helix_angle_deg > 0.0 {
            outln!(
                "  helix angle {} deg, axial force {} N at the design torque",
                num(st.helix.helix_angle_deg),
                num(st.helix.axial_force_n)
            )?;
        }
        outln!(
            "  at {} N m (W_s = {} N): loaded TE peak-to-peak {} um, mean {} um; loaded stiffness mean {} N/m; K_Hbeta {} (face load)",
            num(st.design_torque_nm),
            num(st.mesh_force_n),
            num(st.te_pp_um),
            num(st.te_mean_um),
            num(st.stiffness_mean_n_per_m),
            num(st.face_load.k_h_beta)
        )?;
        let o = &st.optimal_tip_relief;
        outln!(
            "  tip relief: the design's flanks give {} um peak-to-peak; unrelieved {} um; optimal linear relief {} um from {} / {} mm (pinion / wheel start diameters) gives {} um; classical {} um from {} / {} mm gives {} um",
            num(o.design_te_pp_um),
            num(o.unrelieved_te_pp_um),
            num(o.amount_um),
            num(o.start_diameter_mm[0]),
            num(o.start_diameter_mm[1]),
            num(o.te_pp_um),
            num(o.classical.amount_um),
            num(o.classical.start_diameter_mm[0]),
            num(o.classical.start_diameter_mm[1]),
            num(o.classical.te_pp_um)
        )?;
        outln!("  Harris map (pinion torque N m: TE peak-to-peak um):")?;
        let cells: Vec<String> = st
            .points
            .iter()
            .map(|p| format!("{}: {}", num(p.torque_nm), num(p.te_pp_um)))
            .collect();
        for chunk in cells.chunks(5) {
            outln!("    {}", chunk.join("   "))?;
        }
    }
    Ok(())
}

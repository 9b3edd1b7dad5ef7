//! `gearopt stiffness`: mesh stiffness of each stage of a design.

use super::common::{SetArgs, csv_flag};
use super::output::{csv, json, num, out, outln};
use super::{design_or_builtin, write_file};
use anyhow::Result;
use std::path::PathBuf;

/// Flags of `gearopt stiffness`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Design file (TOML); the built-in paper design when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    /// Only this stage (1 or 2); both when omitted.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=2), allow_negative_numbers = true)]
    stage: Option<u8>,
    #[command(flatten)]
    json: super::common::JsonArg,
    /// Write the curve over one mesh cycle to this CSV file (`-`: to
    /// standard output, in place of the table).
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// Run `gearopt stiffness`.
pub fn run(a: Args) -> Result<()> {
    let design = gearopt::Design::from_spec(design_or_builtin(a.design.as_deref(), &a.set)?)?;
    let csv_only = csv_flag(a.csv.as_deref(), a.json.on)?;
    let mut report = design.stiffness()?;
    if let Some(k) = a.stage {
        report.stages.retain(|o| o.stage == k);
    }
    let outs = &report.stages;
    if let Some(path) = &a.csv {
        let rows = report.curve_rows();
        let header = gearopt::StiffnessReport::CURVE_COLUMNS;
        write_file(path, &csv(&header, rows).replace("NaN", ""))?;
    }
    if csv_only {
        return Ok(());
    }
    if a.json.on {
        let text = match a.stage {
            Some(_) => json(&outs[0])?,
            None => json(&report)?,
        };
        out!("{text}")?;
        return Ok(());
    }
    outln!("Mesh stiffness of {}", report.design)?;
    for o in outs {
        outln!(
            "\nstage {} ({}/{} teeth), shape {}:",
            o.stage,
            o.teeth[0],
            o.teeth[1],
            o.shape
        )?;
        match &o.helix {
            Some(h) if h.helix_angle_deg > 0.0 => {
                outln!(
                    "  helix angle beta              {} deg (base helix beta_b {} deg; transverse m_t {} mm, alpha_t {} deg)",
                    num(h.helix_angle_deg),
                    num(h.base_helix_angle_deg),
                    num(h.transverse_module_mm),
                    num(h.transverse_pressure_angle_deg)
                )?;
                outln!(
                    "  contact ratios                eps_alpha {}  eps_beta {}  eps_gamma {}",
                    num(h.eps_alpha),
                    num(h.eps_beta),
                    num(h.eps_gamma)
                )?;
                outln!(
                    "  forces at the design torque   F_t {} N, axial F_a {} N",
                    num(h.tangential_force_n),
                    num(h.axial_force_n)
                )?;
            }
            _ if o.contact_ratio.is_finite() => {
                outln!("  contact ratio                 {}", num(o.contact_ratio))?;
            }
            _ => {}
        }
        if let (Some(r), Some(iso)) = (&o.mesh_stiffness, o.iso6336_c_gamma_alpha) {
            outln!(
                "  potential energy, N/m         mean {}  min {}  max {}",
                num(r.mean),
                num(r.min),
                num(r.max)
            )?;
            outln!(
                "  single pair at pitch point    {} N/m",
                num(o.single_pair_at_pitch.unwrap_or(f64::NAN))
            )?;
            outln!(
                "  ISO 6336-1 c_gamma_alpha      {} N/(mm um) = {} N/m; PE mean / ISO = {}",
                num(o.iso6336_c_gamma_alpha_n_per_mm_um.unwrap_or(f64::NAN)),
                num(iso),
                num(r.mean / iso)
            )?;
        }
        outln!(
            "  Fourier series, S = {} (relative to the mean):",
            o.harmonics
        )?;
        for (s, (ca, cb)) in o.fourier.a.iter().zip(&o.fourier.b).enumerate() {
            outln!(
                "    s = {:>2}  a = {:>12}  b = {:>12}",
                s + 1,
                num(*ca),
                num(*cb)
            )?;
        }
        outln!(
            "  RMS error of the S-term fit   {} of the mean",
            num(o.fourier_rms_error)
        )?;
        for w in &o.warnings {
            outln!("  warning: {w}")?;
        }
    }
    Ok(())
}

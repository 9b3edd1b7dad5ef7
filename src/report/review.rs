//! Design-review reports: the Markdown a gearbox engineer reads in a review,
//! with its SVG figures. Used by `gearopt report` (one design) and, section
//! by section, by `gearopt recommend`.
//!
//! Deterministic: no timestamps; the same inputs give byte-identical files.
//! The footer names the gearopt version, the command and a SHA-256 of the
//! checked inputs.

use super::output_file::OutputFile;
use super::plot::{Axes, Series, Style, heat_map, line_plot, panels};
use crate::analysis::sweep::{Direction, Progress};
use crate::design::check::{CheckReport, check_design};
use crate::error::{Error, Result};
use crate::input::Directions;
use crate::input::{Design, DesignForm};
use crate::model::GearTrain;
use crate::model::build::physical_stages;
use crate::settings::{SimSettings, StepsPerPeriod};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;

const SIZE: (u32, u32) = (900, 520);
const STATES: [&str; 6] = ["q1", "q2", "q3", "q1'", "q2'", "q3'"];

fn f(x: f64, d: usize) -> String {
    format!("{x:.d$}")
}

/// SHA-256 (hex) of the checked design and the settings that shape the
/// result (their compact JSON), then `extra`. An error if either does not
/// serialise: hashing nothing in its place would give every such input the
/// same hash.
pub fn input_hash(design: &Design, settings: &SimSettings, extra: &str) -> Result<String> {
    let mut h = Sha256::new();
    h.update(json_for_hash("the checked design", design)?);
    h.update(json_for_hash("the simulation settings", settings)?);
    h.update(extra.as_bytes());
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// The compact JSON of `value` (`what` it is, for the error).
fn json_for_hash<T: serde::Serialize>(what: &str, value: &T) -> Result<Vec<u8>> {
    serde_json::to_vec(value).map_err(|e| Error::Io {
        action: "serialising for the input hash",
        path: what.into(),
        source: e.into(),
    })
}

/// The objective's definition in words (docs/advice.md).
pub fn objective_words(check: &CheckReport) -> String {
    let o = &check.objective.definition;
    if let Some(what) = &check.objective.describe {
        return format!(
            "J(phi_2) = the {what} ({}; levels in {}, reductions in dB), over {} speeds uniform in \
             input speed and both continuation sweeps; defined in [docs/advice.md](../docs/advice.md) \
             section 1b",
            check.objective.kind,
            check.objective.unit.as_deref().unwrap_or("-"),
            o.speeds.len()
        );
    }
    let terms: Vec<String> = STATES
        .iter()
        .zip(&o.weights)
        .filter(|(_, w)| **w > 0.0)
        .map(|(s, w)| {
            if *w == 1.0 {
                format!("RMS {s}")
            } else {
                format!("{w} RMS {s}")
            }
        })
        .collect();
    let how = match o.directions {
        Directions::Both => {
            "over the run-up and the run-down continuation sweeps (each speed starts from the previous \
             speed's final state; the run-down from the run-up's last state)"
        }
        Directions::Up => "over the run-up continuation sweep",
        Directions::Down => "over the run-down continuation sweep",
        Directions::Independent => "over runs that each start from the initial state",
    };
    if o.speeds.len() == 1 {
        return format!(
            "J(phi_2) = ({}) at the one operating speed, from the initial state; defined in \
             [docs/advice.md](../docs/advice.md)",
            terms.join(" + ")
        );
    }
    format!(
        "J(phi_2) = mean over {} speeds uniform in input speed over the band and {how} of ({}); \
         defined in [docs/advice.md](../docs/advice.md)",
        o.speeds.len(),
        terms.join(" + ")
    )
}

/// Inputs and assumptions of one design, as Markdown.
pub fn inputs_section(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
) -> Result<String> {
    let mut md = String::new();
    let [z1, z2, z3, z4] = design.teeth;
    let ratio = (z2 as f64 / z1 as f64) * (z4 as f64 / z3 as f64);
    let _ = writeln!(md, "| item | value |\n|---|---|");
    let _ = writeln!(
        md,
        "| teeth z1/z2/z3/z4 | {z1}/{z2}/{z3}/{z4} (overall ratio {}) |",
        f(ratio, 4)
    );
    let rule = train.phasing();
    let _ = writeln!(
        md,
        "| phasing range Phi_2 = gcd(z2, z3)/z2 | {} (mesh states repeat every {} deg of gear-3 mounting angle) |",
        f(rule.phasing_range, 4),
        f(rule.mounting_angle_period_deg, 3)
    );
    match &design.form {
        DesignForm::Physical(p) => {
            let st = physical_stages(design.teeth, p)?;
            let sc = train
                .physical
                .as_ref()
                .expect("physical designs have scales");
            for (s, r) in st.iter().enumerate() {
                // A helical stage: the normal module and the helix angle.
                let beta = p.gears.helix_angle_deg[s];
                let (module, helix) = if beta > 0.0 {
                    (
                        "normal module m_n, helix angle beta",
                        format!(", {} deg", f(beta, 2)),
                    )
                } else {
                    ("module", String::new())
                };
                let _ = writeln!(
                    md,
                    "| stage {}: {module}, face width, centre distance | {} mm{helix}, {} mm, {} mm |",
                    s + 1,
                    f(p.gears.module_mm[s], 3),
                    f(p.gears.face_width_mm[s], 2),
                    f(r.centre_distance_mm, 2)
                );
                let _ = writeln!(
                    md,
                    "| stage {}: contact ratio; mean mesh stiffness (potential energy / ISO 6336-1) | {}; {:.3e} / {:.3e} N/m |",
                    s + 1,
                    f(r.contact_ratio, 3),
                    r.curve.mean_n_per_m,
                    r.iso.mesh_stiffness_n_per_m
                );
            }
            let j = sc.inputs.inertia_kg_m2.map(|v| v * 1e6);
            let _ = writeln!(
                md,
                "| inertias J1..J4 | {} kg mm^2 ({}) |",
                j.iter().map(|v| f(*v, 1)).collect::<Vec<_>>().join(", "),
                if p.gears.inertia_kg_mm2.is_some() {
                    "given"
                } else {
                    "solid pitch-circle discs minus the bore"
                }
            );
            let _ = writeln!(
                md,
                "| shaft stiffness, damping ratio | {:.3e} N m/rad, {} |",
                p.shaft.torsional_stiffness_nm_per_rad, p.shaft.damping_ratio
            );
            let _ = writeln!(
                md,
                "| backlash (total), mesh damping ratio | {} / {} mm, {} / {} |",
                p.mesh.backlash_mm[0],
                p.mesh.backlash_mm[1],
                p.mesh.damping_ratio[0],
                p.mesh.damping_ratio[1],
            );
            let _ = writeln!(
                md,
                "| excitation | {} |",
                match p.mesh.static_te_um {
                    Some([a, b]) => format!(
                        "synthetic static transmission error {a} / {b} um (sinusoid at the mesh frequency, \
                         smooth stiffness; docs/model.md section 6)"
                    ),
                    None => "the slice contact law: the loaded transmission error of the flanks \
                             (docs/model.md section 18)"
                        .to_string(),
                }
            );
            let _ = writeln!(
                md,
                "| input torque; static mesh forces | {}; {} N, {} N |",
                super::torque_text(design, p.torque_nm),
                f(sc.static_mesh_forces_n()[0], 1),
                f(sc.static_mesh_forces_n()[1], 1)
            );
            let _ = writeln!(
                md,
                "| characteristic frequency w_n = sqrt(k1m/m1); length b_n | {} Hz; {} um |",
                f(sc.w_n_rad_s / (2.0 * std::f64::consts::PI), 1),
                f(sc.b_n_m * 1e6, 2)
            );
        }
        DesignForm::Dimensionless(_) => {
            let _ = writeln!(md, "| form | dimensionless groups (paper eq. 10) |");
        }
    }
    let p = &train.params;
    let _ = writeln!(
        md,
        "| dimensionless groups w11, w22, w33, w13, w23, w31, w32 | {} |",
        [p.w11, p.w22, p.w33, p.w13, p.w23, p.w31, p.w32]
            .iter()
            .map(|v| f(*v, 4))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        md,
        "| damping ratios z11, z22, z33, z13, z23, z31, z32 | {} |",
        p.zeta
            .iter()
            .map(|v| f(*v, 4))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        md,
        "| loads F1, F2; TE amplitudes e1, e2 (over b_n) | {}, {}; {}, {} |",
        f(p.f1, 4),
        f(p.f2, 4),
        f(p.e1, 4),
        f(p.e2, 4)
    );
    let _ = writeln!(
        md,
        "| stiffness shape | Fourier series, {} / {} harmonics |",
        train.shapes[0].harmonics(),
        train.shapes[1].harmonics()
    );
    let _ = writeln!(
        md,
        "| numerics | RK4, {} steps/Tp; transient {}; window {} Tp (whole system periods) |",
        match settings.steps_per_period {
            crate::settings::StepsPerPeriod::Fixed(n) => n.to_string(),
            crate::settings::StepsPerPeriod::Auto =>
                "auto (h <= T_nat_min/50, at least 200)".into(),
        },
        match settings.transient {
            crate::settings::Transient::Fixed(n) => format!("{n} Tp"),
            crate::settings::Transient::Auto => format!(
                "auto to {:.0e} (cap {} Tp)",
                settings.transient_tol, settings.transient_cap_periods
            ),
        },
        settings.measure_periods
    );
    Ok(md)
}

/// Where the band sits relative to the resonances, as Markdown: natural
/// frequencies in Hz and as input speed, and the conditions inside the band.
pub fn resonance_section(check: &CheckReport) -> String {
    let mut md = String::new();
    let band = match check.band_rpm {
        Some([lo, hi]) => format!(
            "{}-{} rpm input (Omega1 = {}-{})",
            f(lo, 0),
            f(hi, 0),
            f(check.band_omega1[0], 4),
            f(check.band_omega1[1], 4)
        ),
        None => format!(
            "Omega1 = {}-{}",
            f(check.band_omega1[0], 4),
            f(check.band_omega1[1], 4)
        ),
    };
    let _ = writeln!(md, "Operating band: {band}.\n");
    let _ = writeln!(
        md,
        "Natural frequencies of the linearised mean system (both meshes in contact, mean stiffness):\n\n\
         | mode | frequency | per unit tau | input speed of the stage-1 primary resonance |\n|---|---|---|---|"
    );
    for n in &check.natural_frequencies {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            n.mode,
            n.hz.map_or("-".into(), |v| format!("{} Hz", f(v, 0))),
            f(n.per_tau, 4),
            n.stage1_primary_rpm
                .map_or("-".into(), |v| format!("{} rpm", f(v, 0)))
        );
    }
    md.push('\n');
    let inside: Vec<_> = check.resonances.iter().filter(|c| c.in_band).collect();
    let _ = writeln!(
        md,
        "{} of the {} resonance conditions (primary, super-harmonic 1/2 and 1/3, sub-harmonic 2, of either \
         stage) fall inside the band{}\n",
        inside.len(),
        check.resonances.len(),
        if inside.is_empty() {
            ": the band sits away from every resonance, so phasing can do little."
        } else {
            ":"
        }
    );
    if !inside.is_empty() {
        let _ = writeln!(
            md,
            "| stage | condition | mode | input speed | Omega1 |\n|---|---|---|---|---|"
        );
        for c in inside {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} |",
                c.stage,
                c.kind,
                c.mode,
                c.speed_rpm
                    .map(|r| format!("{} rpm", f(r, 0)))
                    .unwrap_or_else(|| "-".into()),
                f(c.omega1, 4)
            );
        }
        md.push('\n');
    }
    md
}

/// The speed axis of a design: input rpm for physical designs, else Omega1.
fn speed_axis(train: &GearTrain) -> (&'static str, Box<dyn Fn(f64) -> f64 + '_>) {
    match &train.physical {
        Some(p) => ("input speed (rpm)", Box::new(|w| p.rpm_from_omega1(w))),
        None => ("Omega1 (stage-1 mesh frequency / w_n)", Box::new(|w| w)),
    }
}

/// Vertical dashed markers at `xs` spanning `[lo, hi]`: one series (one
/// colour, one legend entry `name`), broken between markers.
fn markers(name: &str, xs: &[f64], lo: f64, hi: f64) -> Vec<Series> {
    let mut points = Vec::with_capacity(3 * xs.len());
    for &x in xs {
        points.extend([(x, lo), (x, hi), (f64::NAN, f64::NAN)]);
    }
    if points.is_empty() {
        return Vec::new();
    }
    vec![Series::new(name, points, Style::Dashed)]
}

fn y_range(series: &[Series]) -> (f64, f64) {
    series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        })
}

/// The headline figures of a check as a Markdown table.
fn figures_table(check: &CheckReport, to_x: &dyn Fn(f64) -> f64, unit: &str) -> String {
    let mut md = String::new();
    let unc = check.uncertainty_pp;
    let _ = writeln!(md, "| figure | value |\n|---|---|");
    let _ = writeln!(
        md,
        "| reduction of the best mounting against the worst (phi_2 = {} vs {}) | **{} % +/- {} %** |",
        f(check.optimal_phi2, 4),
        f(check.worst_phi2, 4),
        f(check.reduction_vs_worst_pct, 2),
        f(unc, 2)
    );
    let _ = writeln!(
        md,
        "| reduction against the as-drawn phi_2 = 0 | {} % +/- {} % |",
        f(check.reduction_vs_zero_pct, 2),
        f(unc, 2)
    );
    let _ = writeln!(
        md,
        "| loss within the mounting tolerance +/- {} deg (+/- {} in phi_2) | {} % |",
        check.sensitivity.tolerance_deg,
        f(check.sensitivity.tolerance_phi2, 4),
        f(check.tolerance_loss_pct, 2)
    );
    let bar = check
        .spread_threshold_pct
        .max(unc)
        .max(check.tolerance_loss_pct);
    let _ = writeln!(
        md,
        "| verdict: the reduction must exceed the threshold ({} %), the uncertainty and the tolerance loss | bar {} %: phasing **{}** |",
        check.spread_threshold_pct,
        f(bar, 2),
        if check.matters {
            "matters"
        } else {
            "does not matter"
        }
    );
    let _ = writeln!(
        md,
        "| gcd rule (information) | Phi_2 = {} {} {}: the rule says phasing {}{} |",
        f(check.phasing_range, 4),
        if check.rule_matters { ">=" } else { "<" },
        check.threshold,
        if check.rule_matters {
            "matters"
        } else {
            "is negligible"
        },
        if check.rule_is_wrong {
            " (the measurement disagrees)"
        } else {
            ""
        }
    );
    let single = check.objective.speeds == 1;
    let l = &check.loads;
    let dec = if unit == "rpm" { 0 } else { 4 };
    if single {
        let _ = writeln!(
            md,
            "| dynamic factor at the optimum at {} {unit} (stage 1 / 2) | {} / {} |",
            f(l.dynamic_factor_at[0], dec),
            f(l.dynamic_factor[0], 3),
            f(l.dynamic_factor[1], 3)
        );
    } else {
        let _ = writeln!(
            md,
            "| largest spread over phi_2 at a single speed (information) | {} % |",
            f(check.spread_pct, 2)
        );
        let h = &check.hysteresis;
        let _ = writeln!(
            md,
            "| run-up against run-down at the optimum (coexisting solutions) | up to {} % at {} {unit}{} |",
            f(h.max_difference_pct, 1),
            f(h.at_speed, if unit == "rpm" { 0 } else { 4 }),
            if h.intervals.is_empty() {
                String::new()
            } else {
                format!(
                    "; the branches differ by more than 5 % in {}",
                    h.intervals
                        .iter()
                        .map(|[a, b]| format!(
                            "{}-{} {unit}",
                            f(*a, if unit == "rpm" { 0 } else { 4 }),
                            f(*b, if unit == "rpm" { 0 } else { 4 })
                        ))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        );
        let l = &check.loads;
        let _ = writeln!(
            md,
            "| largest dynamic factor over the band, both branches, at the optimum (stage 1 / 2) | {} at {} {unit} / {} at {} {unit} (a grid twice as dense moves them by {} % / {} %) |",
            f(l.dynamic_factor[0], 3),
            f(l.dynamic_factor_at[0], if unit == "rpm" { 0 } else { 4 }),
            f(l.dynamic_factor[1], 3),
            f(l.dynamic_factor_at[1], if unit == "rpm" { 0 } else { 4 }),
            f(l.dynamic_factor_grid_change_pct[0], 2),
            f(l.dynamic_factor_grid_change_pct[1], 2)
        );
    }
    let _ = writeln!(
        md,
        "| largest tooth-separation fraction of a window (stage 1 / 2) | {} % / {} % |",
        f(l.contact_loss[0] * 100.0, 2),
        f(l.contact_loss[1] * 100.0, 2)
    );
    let _ = to_x;
    md
}

/// How the objective was discretised, as Markdown.
fn convergence_section(check: &CheckReport) -> String {
    let o = &check.objective;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Speed grid: {}. {}: {} / {} {} ({}){}. Steps per mesh period: {} ({}-{} over the band). \
         Numerical uncertainty: J +/- {} %, reductions +/- {} percentage points ({}{}).{}\n",
        o.stop_reason,
        if o.stiffness_mode == "slices" {
            "Mesh force: the slice contact law"
        } else {
            "Stiffness"
        },
        o.stiffness[0],
        o.stiffness[1],
        if o.stiffness_mode == "slices" {
            "slices across the face width"
        } else {
            "Fourier harmonics"
        },
        match o.stiffness_mode.as_str() {
            "auto" =>
                "chosen from the band: every harmonic up to 8 times the highest natural frequency at the lowest speed",
            "fixed" => "as given by the design",
            "slices" =>
                "each stage's affine pieces on a grid of mesh phases, docs/model.md section 18",
            _ => "explicit coefficients",
        },
        match (o.stiffness_change_pct, o.stiffness_change_reduction_pp) {
            (Some(a), Some(b)) => format!(
                "; doubling them changes J at the optimum by {} % and the reduction by {} pp",
                f(a, 3),
                f(b, 3)
            ),
            _ => String::new(),
        },
        match o.steps_per_period {
            StepsPerPeriod::Auto => "auto".to_string(),
            StepsPerPeriod::Fixed(n) => n.to_string(),
        },
        o.steps_per_period_range[0],
        o.steps_per_period_range[1],
        f(o.uncertainty_pct, 3),
        f(o.uncertainty_reduction_pp, 3),
        if o.speeds == 1 {
            "at one speed there is no grid to refine".to_string()
        } else {
            format!(
                "at the optimum and the worst phasing, a grid twice as dense changes them by {} % / {} pp",
                f(o.grid_change_pct, 3),
                f(o.grid_change_reduction_pp, 3)
            )
        },
        match o.stiffness_change_pct {
            Some(_) if o.speeds == 1 => "; the stiffness change is all of it",
            Some(_) => ", plus the stiffness change",
            None => "",
        },
        o.unconverged_words()
            .map_or(String::new(), |w| format!(" **{w}.**"))
    );
    if let Some(c) = o.steady_states {
        let _ = writeln!(
            md,
            "Steady states: {} of the optimum's {} points were found as Floquet-stable periodic orbits \
             (Newton shooting, docs/advice.md section 1a), {} were integrated where no stable orbit \
             was accepted and {} after an aperiodic point.\n",
            c.orbits,
            c.orbits + c.fallbacks + c.skipped,
            c.fallbacks,
            c.skipped
        );
    }
    if o.levels.is_empty() {
        return md;
    }
    let _ = writeln!(
        md,
        "Refinement steps (the best and worst phasing of each grid's phasing grid, on that grid and on the grid with \
         every interval halved):\n\n\
         | speeds | finer grid | phi_2 best / worst | J best / worst | on the finer grid | reduction (%) | change of J (%) | change of the reduction (pp) |\n|---|---|---|---|---|---|---|---|"
    );
    for l in &o.levels {
        let _ = writeln!(
            md,
            "| {} | {} | {} / {} | {} / {} | {} / {} | {} | {} | {} |",
            l.speeds,
            l.finer_speeds,
            f(l.phi2[0], 4),
            f(l.phi2[1], 4),
            f(l.values[0], 5),
            f(l.values[1], 5),
            f(l.finer_values[0], 5),
            f(l.finer_values[1], 5),
            f(l.reduction_pct, 3),
            f(l.change_objective_pct, 3),
            f(l.change_reduction_pp, 3)
        );
    }
    md.push('\n');
    md
}

/// The tooth contact of a physical design at its design torque, as
/// Markdown (empty for a dimensionless design): per stage the helix angle,
/// contact ratios and axial force, the loaded static transmission error
/// of the design's flanks and what the optimal linear tip relief would give
/// (docs/model.md section 19).
pub fn tooth_contact_section(check: &CheckReport) -> String {
    let Some(t) = &check.tooth_contact else {
        return String::new();
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "{}\n\n| stage | helix angle | eps_alpha / eps_beta / eps_gamma | axial force | slices | pinion torque | loaded TE p-p (mean) | K_Hbeta | unrelieved TE p-p | optimal linear tip relief |\n|---|---|---|---|---|---|---|---|---|---|",
        if t.dynamics_use_contact_law {
            "The dynamics run on the slice contact law of these flanks (docs/model.md section 18): the \
             excitation is their loaded transmission error."
        } else {
            "The dynamics run on the synthetic transmission error of `[mesh] static_te_um`; the table is \
             the flanks' own loaded transmission error by the slice contact law, for comparison."
        }
    );
    for (k, st) in t.stages.iter().enumerate() {
        let _ = writeln!(
            md,
            "| {} | {} deg | {} / {} / {} | {} N | {} | {} N m | {} um ({} um) | {} | {} um | {} um from {} / {} mm gives {} um |",
            k + 1,
            f(st.helix_angle_deg, 2),
            f(st.eps_alpha, 3),
            f(st.eps_beta, 3),
            f(st.eps_gamma, 3),
            f(st.axial_force_n, 0),
            st.slices,
            f(st.torque_nm, 1),
            f(st.te_pp_um, 3),
            f(st.te_mean_um, 2),
            f(st.k_h_beta, 3),
            f(st.unrelieved_te_pp_um, 3),
            f(st.optimal_relief_um, 1),
            f(st.optimal_relief_start_diameter_mm[0], 2),
            f(st.optimal_relief_start_diameter_mm[1], 2),
            f(st.optimal_relief_te_pp_um, 3)
        );
    }
    let _ = writeln!(
        md,
        "\nNet axial force on the intermediate shaft (gears 2 and 3): {} N. Tip relief start diameters are of \
         pinion / wheel; the optimum minimises the loaded TE peak-to-peak at the design torque.{}",
        f(t.intermediate_shaft_thrust_n, 0),
        match &t.grade_deviations {
            Some(g) => format!(
                " The ISO 1328-1 grade {} adds its profile form deviation f_falpha ({} um, gears 1-4) as a \
                 one-wave profile waviness and its helix slope deviation f_Hbeta ({} um) as a lead deviation \
                 to every flank, at their tolerance limits.",
                g.grade,
                g.profile_form_um.map(|v| f(v, 1)).join(" / "),
                g.helix_slope_um.map(|v| f(v, 1)).join(" / ")
            ),
            None => String::new(),
        }
    );
    md
}

/// The ISO 6336 rating with the model's dynamic factor, as Markdown (empty
/// for designs without a `[rating]` section).
pub fn rating_section(check: &CheckReport) -> String {
    let Some(r) = &check.rating else {
        return String::new();
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "**Load capacity (ISO 6336-2/-3, method B) with the dynamic factor of the model**: {}.{}\n\n\
         | stage | gear | sigma_H (MPa) | sigma_HP (MPa) | S_H | sigma_F (MPa) | sigma_FP (MPa) | S_F | K_v model / ISO | contact loss | result |\n\
         |---|---|---|---|---|---|---|---|---|---|---|",
        if r.pass {
            "every gear passes its minimum safety factors"
        } else {
            "**fails**"
        },
        if r.flags.is_empty() {
            String::new()
        } else {
            format!(" Flags: {}.", r.flags.join("; "))
        }
    );
    for (s, st) in r.stages.iter().enumerate() {
        for (g, name) in ["pinion", "wheel"].iter().enumerate() {
            let _ = writeln!(
                md,
                "| {} | {} ({}) | {} | {} | {} | {} | {} | {} | {} / {} | {} % | {} |",
                s + 1,
                name,
                2 * s + g + 1,
                f(st.sigma_h_mpa[g], 0),
                f(st.sigma_hp_mpa[g], 0),
                f(st.s_h[g], 2),
                f(st.sigma_f_mpa[g], 0),
                f(st.sigma_fp_mpa[g], 0),
                f(st.s_f[g], 2),
                f(st.kv_model, 2),
                f(st.kv_iso, 2),
                f(st.contact_loss * 100.0, 2),
                if st.pass { "pass" } else { "fail" }
            );
        }
    }
    if let Some(st) = r.stages.first() {
        let a = &st.assumptions;
        let _ = writeln!(
            md,
            "\nFactors: Z_H {}, Z_E {} sqrt(MPa), Z_eps {}, Z_B / Z_D {} / {}, Y_F {} / {}, Y_S {} / {}, \
             Y_eps {} (stage 1). Choices: {} {} {} {} {} {}\n",
            f(st.z_h, 3),
            f(st.z_e, 1),
            f(st.z_eps, 3),
            f(st.z_b, 3),
            f(st.z_d, 3),
            f(st.y_f[0], 3),
            f(st.y_f[1], 3),
            f(st.y_s[0], 3),
            f(st.y_s[1], 3),
            f(st.y_eps, 3),
            a.method,
            a.dynamic_factor,
            a.face_load,
            a.transverse_load,
            a.strength_factors,
            a.bending_load_point
        );
    }
    md
}

/// The per-design section: decision, headline figures with their
/// uncertainty, the objective and its convergence, objective against phi2,
/// RMS against speed at the best, worst and as-drawn phasing (both
/// branches), engineering values, and with `with_tooth_contact` the tooth
/// contact (a recommendation's rank sections; the design review gives it a
/// section of its own). Figures are named with `prefix`. Uses the
/// evaluations of the check only: no further simulation.
pub fn candidate_section(
    design: &Design,
    train: &GearTrain,
    check: &CheckReport,
    prefix: &str,
    with_tooth_contact: bool,
) -> Result<(String, Vec<OutputFile>)> {
    let mut md = String::new();
    let mut files = Vec::new();
    let s = &check.search;
    let o = &s.optimum;
    let (x_label, to_x) = speed_axis(train);
    let unit = if train.physical.is_some() {
        "rpm"
    } else {
        "(Omega1)"
    };
    let _ = writeln!(md, "**Decision.** {}\n", check.decision);
    let _ = writeln!(md, "{}", figures_table(check, &*to_x, unit));
    let _ = writeln!(md, "{}", rating_section(check));
    if with_tooth_contact && check.tooth_contact.is_some() {
        let _ = writeln!(md, "**Tooth contact.** {}", tooth_contact_section(check));
    }
    let _ = writeln!(md, "Objective: {}.\n", objective_words(check));
    let _ = writeln!(md, "{}", convergence_section(check));
    if let Some(list) = &check.achievable {
        let _ = writeln!(
            md,
            "Positions reachable with the {} key/spline positions (best first):\n\n| phi_2 | mounting angle from phi_2 = 0 | objective | vs phi_2 = 0 |\n|---|---|---|---|",
            design.spline_positions.unwrap_or(1)
        );
        for a in list.iter().take(6) {
            let _ = writeln!(
                md,
                "| {} | {} deg | {} | {} % |",
                f(a.phi2, 4),
                f(a.mounting_angle_deg, 3),
                f(a.objective, 6),
                f(a.reduction_vs_zero_pct, 2)
            );
        }
        md.push('\n');
    }
    // Objective against phi2, with the optimum and the worst marked.
    let mean_worse = |e: &crate::design::objective::BandEval| {
        let w = e.worse();
        w.iter().sum::<f64>() / w.len() as f64
    };
    let order_j = check
        .objective
        .unit
        .as_ref()
        .map(|u| format!("J ({}, {u})", check.objective.kind));
    let mut series = vec![Series::new(
        order_j
            .clone()
            .unwrap_or_else(|| "J (mean over speeds and branches)".into()),
        s.evals.iter().map(|e| (e.phi2, e.value)).collect(),
        Style::Line,
    )];
    if order_j.is_none() {
        series.push(Series::new(
            "mean over speeds of the worse branch",
            s.evals.iter().map(|e| (e.phi2, mean_worse(e))).collect(),
            Style::Dashed,
        ));
    }
    series.extend([
        Series::new(
            format!("optimum phi_2 = {}", f(o.best_x, 4)),
            vec![(o.best_x, o.best)],
            Style::Points,
        ),
        Series::new(
            format!("worst phi_2 = {}", f(o.worst_x, 4)),
            vec![(o.worst_x, o.worst)],
            Style::Points,
        ),
    ]);
    let (lo, hi) = y_range(&series);
    series.extend(markers(
        &format!(
            "mounting tolerance +/- {} deg",
            check.sensitivity.tolerance_deg
        ),
        &[
            o.best_x - check.sensitivity.tolerance_phi2,
            o.best_x + check.sensitivity.tolerance_phi2,
        ],
        lo,
        hi,
    ));
    let name = format!("{prefix}objective_vs_phi2.svg");
    files.push(OutputFile {
        text: line_plot(
            &Axes::new(
                format!("{}: band objective against phi_2", design.name),
                "phi_2 (cycles of the stage-2 mesh)",
                order_j.as_deref().unwrap_or("J (dimensionless)"),
            ),
            &series,
            SIZE,
        )?,
        name: name.clone(),
    });
    let _ = writeln!(md, "![objective against phi2]({name})\n");
    // RMS against speed at the best, worst and as-drawn phasing.
    let picks = [
        ("best", s.best_eval()),
        ("worst", s.worst_eval()),
        ("phi_2 = 0", s.zero_eval()),
    ];
    let resonances: Vec<f64> = check
        .resonances
        .iter()
        .filter(|c| c.in_band)
        .map(|c| to_x(c.omega1))
        .collect();
    let weighted: Vec<usize> = (0..6)
        .filter(|&k| check.objective.definition.weights[k] > 0.0)
        .collect();
    let mut list = Vec::new();
    for &st in &weighted {
        let mut series = Vec::new();
        for (i, (label, e)) in picks.iter().enumerate() {
            for (dir, b) in &e.branches {
                series.push(Series::new(
                    format!(
                        "{label} (phi_2 = {}), {}",
                        f(e.phi2, 3),
                        direction_word(*dir)
                    ),
                    b.iter().map(|p| (to_x(p.omega1), p.rms[st])).collect(),
                    if i == 0 { Style::Line } else { Style::Dashed },
                ));
            }
        }
        let (lo, hi) = y_range(&series);
        series.extend(markers("resonance conditions", &resonances, lo, hi));
        list.push((
            Axes::new(
                format!(
                    "RMS {} against speed ({})",
                    STATES[st],
                    if st < 3 {
                        "units of the half backlash b_n"
                    } else {
                        "units of b_n w_n"
                    }
                ),
                x_label,
                format!("RMS {}", STATES[st]),
            ),
            series,
        ));
    }
    let n = check.objective.speeds;
    // An order objective: the chosen orders' levels against speed at the
    // best, worst and as-drawn phasing, the resonance conditions marked.
    if let (crate::design::objective::Measure::Orders(m), true) =
        (&check.objective.definition.measure, n > 1)
    {
        let physical = train.physical.is_some();
        let level = |o: &crate::analysis::response::OrderAmplitude| -> f64 {
            use crate::input::OrderQuantity;
            match (m.spec.quantity, physical) {
                (OrderQuantity::Force, true) => o.force_db.unwrap_or(f64::NAN),
                (OrderQuantity::Dte, true) => o.dte_db.unwrap_or(f64::NAN),
                (OrderQuantity::Force, false) => o.force,
                (OrderQuantity::Dte, false) => o.dte,
            }
        };
        let y_label = if physical {
            format!("{} (dB re 1 {})", m.spec.quantity.words(), m.unit(true))
        } else {
            format!("{} ({})", m.spec.quantity.words(), m.unit(false))
        };
        let mut charts = Vec::new();
        for &stage in &m.spec.stages {
            let mut series = Vec::new();
            for (i, (label, e)) in picks.iter().enumerate() {
                for (dir, b) in &e.branches {
                    for &h in &m.spec.orders {
                        series.push(Series::new(
                            format!(
                                "order {h}, {label} (phi_2 = {}), {}",
                                f(e.phi2, 3),
                                direction_word(*dir)
                            ),
                            b.iter()
                                .filter_map(|p| {
                                    let o = p
                                        .orders
                                        .iter()
                                        .find(|o| o.stage == stage && o.order == h)?;
                                    Some((to_x(p.omega1), level(o)))
                                })
                                .collect(),
                            if i == 0 { Style::Line } else { Style::Dashed },
                        ));
                    }
                }
            }
            let (lo, hi) = y_range(&series);
            series.extend(markers("resonance conditions", &resonances, lo, hi));
            charts.push((
                Axes::new(
                    format!("stage {stage} mesh orders against speed"),
                    x_label,
                    y_label.clone(),
                ),
                series,
            ));
        }
        let name = format!("{prefix}orders_vs_speed.svg");
        files.push(OutputFile {
            text: panels(&charts, (900, 350 * charts.len().max(1) as u32))?,
            name: name.clone(),
        });
        let _ = writeln!(
            md,
            "![mesh orders against speed]({name})\n\nThe levels of the objective's orders at the best \
             mounting (solid), the worst and as drawn (phi_2 = 0, dashed), run-up and run-down, with the \
             resonance conditions of the band marked.\n"
        );
    }
    // At one speed the objective against phi_2 above is the whole picture.
    if n > 1 {
        let name = format!("{prefix}rms_vs_speed.svg");
        files.push(OutputFile {
            text: panels(&list, (900, 350 * list.len().max(1) as u32))?,
            name: name.clone(),
        });
        let _ = writeln!(md, "![RMS against speed]({name})\n");
    }
    if let Some(p) = &train.physical {
        let rows: Vec<usize> = if n == 1 {
            vec![0]
        } else {
            let count = n.min(8);
            let mut r: Vec<usize> = (0..count).map(|k| k * (n - 1) / (count - 1)).collect();
            r.dedup();
            r
        };
        let at = match rows.len() {
            1 => "at the operating speed".to_string(),
            k if k == n => format!("at every speed of the grid ({k})"),
            8 => "at eight speeds of the grid".to_string(),
            k => format!("at {k} speeds of the grid"),
        };
        let branches = if check.objective.definition.directions == Directions::Both {
            "on the worse of the two branches"
        } else {
            "on its one branch"
        };
        let _ = writeln!(
            md,
            "Engineering values {at}, {branches} \
             (DTE = kinematic dynamic transmission error, the relative displacement of the pitch points along \
             the line of action including the imposed transmission error; mesh deflection = the same without it; \
             both RMS about the mean; dynamic mesh force RMS about the mean; dynamic factor = largest over \
             static mesh force):\n\n\
             | speed | mounting | DTE stage 1 / 2 (um) | mesh deflection 1 / 2 (um) | dyn. mesh force 1 / 2 (N) | dynamic factor 1 / 2 |\n|---|---|---|---|---|---|"
        );
        let um = p.b_n_m * 1e6;
        for &j in &rows {
            for (label, e) in &picks {
                let worst = |f: &dyn Fn(&crate::design::objective::BranchPoint) -> [f64; 2]| {
                    e.branches.iter().fold([0.0f64; 2], |a, (_, b)| {
                        let v = f(&b[j]);
                        [a[0].max(v[0]), a[1].max(v[1])]
                    })
                };
                let dte = worst(&|p| p.dte_std_dev);
                let defl = worst(&|p| p.deflection_std_dev);
                let force = worst(&|p| p.mesh_force_std_dev);
                let df = worst(&|p| p.dynamic_factor());
                let _ = writeln!(
                    md,
                    "| {} rpm | {label} | {} / {} | {} / {} | {} / {} | {} / {} |",
                    f(to_x(e.branches[0].1[j].omega1), 0),
                    f(dte[0] * um, 3),
                    f(dte[1] * um, 3),
                    f(defl[0] * um, 3),
                    f(defl[1] * um, 3),
                    f(p.mesh_force_n(0, force[0]), 1),
                    f(p.mesh_force_n(1, force[1]), 1),
                    f(df[0], 3),
                    f(df[1], 3)
                );
            }
        }
        md.push('\n');
    }
    Ok((md, files))
}

fn direction_word(d: Direction) -> &'static str {
    match d {
        Direction::Up => "run-up",
        Direction::Down => "run-down",
        Direction::Independent => "from rest",
    }
}

/// The review's last line: the gearopt version, the command and the input
/// hash, after a rule.
fn footer(design: &Design, settings: &SimSettings, command: &str) -> Result<String> {
    Ok(format!(
        "---\n\nGenerated by gearopt {} with `{command}`. Input hash (SHA-256 of the checked design and settings): `{}`.\n",
        env!("CARGO_PKG_VERSION"),
        input_hash(design, settings, command)?
    ))
}

/// The whole review of one design (`gearopt report`): the decision, inputs,
/// resonances, the phasing section, the speed x phasing map, and the
/// reproducibility footer.
pub fn design_review(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
    command: &str,
    stem: &str,
    progress: Progress,
) -> Result<Vec<OutputFile>> {
    Ok(design_review_with_check(design, train, settings, command, stem, progress)?.0)
}

/// [`design_review`] and the check it is built on (the report's data).
pub fn design_review_with_check(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
    command: &str,
    stem: &str,
    progress: Progress,
) -> Result<(Vec<OutputFile>, CheckReport)> {
    // The band's periodic-orbit branch (one sequential continuation) runs
    // beside the check, which leaves a core idle in its sequential phases.
    let (check, orbits) = crate::analysis::lanes::join_jobs(
        || check_design(design, train, settings, progress),
        || super::orbits::review_section(design, train, settings, stem),
    );
    let check = check?;
    let mut md = String::new();
    let _ = writeln!(md, "# Design review: {}\n", super::md_text(&design.name));
    let _ = writeln!(md, "## Decision\n\n{}\n", check.decision);
    let _ = writeln!(
        md,
        "Teeth {}/{}/{}/{}, phasing range Phi_2 = {}; band objective converged to +/- {} % ({}). The mounting \
         angle is measured as defined in [docs/mounting-datum.md](../docs/mounting-datum.md).\n",
        design.teeth[0],
        design.teeth[1],
        design.teeth[2],
        design.teeth[3],
        f(check.phasing_range, 4),
        f(check.objective.uncertainty_pct, 2),
        if check.objective.converged {
            "speed grid converged"
        } else {
            "speed grid NOT converged"
        }
    );
    if check.load_cases.len() > 1 {
        let _ = writeln!(md, "## Load cases\n\n{}", load_cases_section(&check));
    }
    let _ = writeln!(
        md,
        "## Inputs and assumptions\n\n{}",
        inputs_section(design, train, settings)?
    );
    if check.tooth_contact.is_some() {
        let _ = writeln!(md, "## Tooth contact\n\n{}", tooth_contact_section(&check));
    }
    let _ = writeln!(
        md,
        "## Operating band and resonances\n\n{}",
        resonance_section(&check)
    );
    let (jumps, orbit_fig) = orbits?;
    let _ = writeln!(md, "## Jumps and coexisting solutions\n\n{jumps}");
    let (sec, mut files) = candidate_section(design, train, &check, &format!("{stem}_"), false)?;
    files.extend(orbit_fig);
    let _ = writeln!(md, "## Phasing\n\n{sec}");
    // Speed x phasing map of the branch-averaged weighted RMS, from the
    // search's evaluations on the final grid.
    let mut evals: Vec<&crate::design::objective::BandEval> = check.search.evals.iter().collect();
    evals.dedup_by(|a, b| (a.phi2 - b.phi2).abs() <= 1e-12);
    let (x_label, to_x) = speed_axis(train);
    let xs: Vec<f64> = check
        .objective
        .definition
        .speeds
        .iter()
        .map(|w| to_x(*w))
        .collect();
    let ys: Vec<f64> = evals.iter().map(|e| e.phi2).collect();
    let z: Vec<Vec<f64>> = evals.iter().map(|e| e.mean()).collect();
    let name = format!("{stem}_map.svg");
    if xs.len() < 2 || ys.len() < 2 {
        // One operating speed (or phasing): the map is the objective against
        // phi_2 above.
        let _ = writeln!(
            md,
            "## Speed x phasing map\n\nOne operating speed: the map is the objective against phi_2 above.\n"
        );
    } else {
        files.push(OutputFile {
            text: heat_map(
                &Axes::new(
                    format!(
                        "{}: weighted RMS over speed and phi_2 (mean of the branches)",
                        design.name
                    ),
                    x_label,
                    "phi_2 (cycles of the stage-2 mesh)",
                ),
                &xs,
                &ys,
                &z,
                "weighted RMS (dimensionless)",
                SIZE,
            )?,
            name: name.clone(),
        });
        let _ = writeln!(md, "## Speed x phasing map\n\n![map]({name})\n");
    }
    md.push_str(&footer(design, settings, command)?);
    files.push(OutputFile {
        name: format!("{stem}.md"),
        text: md,
    });
    Ok((files, check))
}

/// The load cases of a check (docs/advice.md section 1c): one row per
/// case, then what the rest of the review describes.
pub fn load_cases_section(check: &CheckReport) -> String {
    let is_db = check.reduction_vs_worst_db.is_some();
    let gain = |pct: f64, db: Option<f64>, unc: f64, unc_db: Option<f64>| match (db, unc_db) {
        (Some(d), Some(u)) if is_db => format!("{} dB +/- {} dB", f(d, 2), f(u, 2)),
        _ => format!("{} % +/- {} %", f(pct, 2), f(unc, 2)),
    };
    let mut md = String::from(
        "| case | share | torque | band (rpm) | loaded flank | static mesh force F_t (N), stage 1 / 2 | own best phi_2 | own best vs own worst | phasing for this case | recommended mounting vs as drawn |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in &check.load_cases {
        let at = match c.mounting_vs_drawn_db {
            Some(d) if is_db => format!("{} dB", f(-d + 0.0, 2)),
            _ => format!("{} %", f(-c.mounting_vs_drawn_pct + 0.0, 2)),
        };
        let _ = writeln!(
            md,
            "| {} | {} % | {} | {}-{} | {} | {} / {} | {} | {} | {} | {} |",
            super::md_text(&c.name),
            f(100.0 * c.share, 0),
            c.torque,
            f(c.band_rpm[0], 0),
            f(c.band_rpm[1], 0),
            c.loaded_flank,
            f(c.static_mesh_force_n[0], 0),
            f(c.static_mesh_force_n[1], 0),
            f(c.optimal_phi2, 4),
            gain(
                c.reduction_vs_worst_pct,
                c.reduction_vs_worst_db,
                c.uncertainty_pp,
                c.uncertainty_db
            ),
            if c.matters {
                "matters"
            } else {
                "does not matter"
            },
            at
        );
    }
    let reference = check
        .load_cases
        .iter()
        .find(|c| c.reference)
        .map_or(String::new(), |c| c.name.clone());
    let _ = writeln!(
        md,
        "\nThe decision's figures are those of the combined objective J = sum of share x J of each case \
         (docs/advice.md section 1c); a negative change against as drawn is a gain for that case. The \
         phasing plot shows the combined J; the loads, the rating, the per-speed figures and the map are \
         those of the case with the largest torque ({}) at the combined optimum.\n",
        super::md_text(&reference)
    );
    md
}

/// The review of a design whose band holds an unbounded response
/// ([`crate::error::Unbounded`]): the decision, the evidence,
/// the inputs and the footer; no phasing section, since there is no
/// steady vibration to rank mountings by.
pub fn unbounded_review(
    design: &Design,
    train: &GearTrain,
    settings: &SimSettings,
    u: &crate::error::Unbounded,
    command: &str,
    stem: &str,
) -> Result<Vec<OutputFile>> {
    let mut md = String::new();
    let _ = writeln!(md, "# Design review: {}\n", super::md_text(&design.name));
    let rating = crate::design::rate::rate_design_iso_kv(design)?;
    let _ = writeln!(
        md,
        "## Decision\n\n{}{}\n",
        u.decision(),
        rating.as_ref().map_or(String::new(), |r| format!(
            " {}",
            crate::design::check::iso_rating_words(r)
        ))
    );
    let _ = writeln!(md, "## Unbounded response\n\n{}\n", u.evidence());
    let s = u.start_state;
    let _ = writeln!(
        md,
        "| item | value |\n|---|---|\n\
         | speed | {} |\n\
         | phi_2 (cycles of the stage-2 mesh) | {} |\n\
         | steps per mesh period T_p | {} / {} |\n\
         | left the bound by the end of mesh period | {} / {} |\n\
         | start state q1, q2, q3, q1', q2', q3' (dimensionless) | {} |\n",
        u.speed_text(),
        f(u.phi2, 4),
        u.steps_per_period[0],
        u.steps_per_period[1],
        f(u.diverged_at_tp[0], 0),
        f(u.diverged_at_tp[1], 0),
        s.iter()
            .map(|v| format!("{v:.6e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        md,
        "## Inputs and assumptions\n\n{}",
        inputs_section(design, train, settings)?
    );
    md.push_str(&footer(design, settings, command)?);
    Ok(vec![OutputFile {
        name: format!("{stem}.md"),
        text: md,
    }])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value whose serialisation fails.
    struct NoJson;

    impl serde::Serialize for NoJson {
        fn serialize<S: serde::Serializer>(&self, _: S) -> std::result::Result<S::Ok, S::Error> {
            Err(serde::ser::Error::custom("no JSON for this value"))
        }
    }

    /// The hash used to take an empty string for an input that did not
    /// serialise (`unwrap_or_default`): now that is an error naming it.
    #[test]
    fn an_input_that_does_not_serialise_is_an_error_not_an_empty_hash_input() {
        let e = json_for_hash("the checked design", &NoJson).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("serialising for the input hash the checked design"),
            "{msg}"
        );
        let source = std::error::Error::source(&e).map(|s| s.to_string());
        assert!(
            source
                .as_deref()
                .unwrap_or("")
                .contains("no JSON for this value"),
            "{source:?}"
        );
        assert!(!e.is_input_error());
        assert_eq!(json_for_hash("x", &[1.5, 2.0]).unwrap(), b"[1.5,2.0]");
    }

    /// The hash is SHA-256 over the compact JSON of the design, then the
    /// settings, then the extra text (the footers of the committed reports
    /// were made so), and it sees a change of any of them.
    #[test]
    fn input_hash_covers_design_settings_and_command() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let design = crate::input::load_design(&root.join("designs/paper-40-20.toml")).unwrap();
        let settings = SimSettings::default();
        let h = input_hash(&design, &settings, "gearopt report").unwrap();
        let mut want = Sha256::new();
        want.update(serde_json::to_string(&design).unwrap());
        want.update(serde_json::to_string(&settings).unwrap());
        want.update("gearopt report");
        let want: String = want.finalize().iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(h, want);
        assert_eq!(h.len(), 64);
        assert_ne!(
            h,
            input_hash(&design, &settings, "gearopt report --quiet").unwrap()
        );
        let other = SimSettings {
            measure_periods: settings.measure_periods + 1,
            ..settings
        };
        assert_ne!(h, input_hash(&design, &other, "gearopt report").unwrap());
        let mut renamed = design.clone();
        renamed.name.push('!');
        assert_ne!(
            h,
            input_hash(&renamed, &settings, "gearopt report").unwrap()
        );
    }
}

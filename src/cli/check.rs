//! `gearopt check`: does phasing matter for this design?

use super::common::{NumericsArgs, spinner};
use super::design_or_builtin;
use super::output::{errln, json, num, out, outln};
use anyhow::Result;
use gearopt::analysis::response::rk4_steps_taken;
use gearopt::design::check::CheckReport;
use gearopt::model::build::settings_from;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

/// Flags of `gearopt check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Design file (TOML); the built-in paper design when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: super::common::SetArgs,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    dry_run: super::common::DryRunArg,
    #[command(flatten)]
    budget: super::budget::BudgetArgs,
}

/// Run `gearopt check`.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    // Evaluations asked for twice in the run are integrated once.
    let _memo = gearopt::design::memo::MemoScope::start();
    let front = gearopt::Design::from_spec(design_or_builtin(a.design.as_deref(), &a.set)?)?;
    let (design, train) = (front.spec(), front.train());
    let settings = a.numerics.apply(settings_from(&design.numerics));
    let threads = super::budget::threads();
    let work = gearopt::design::check::check_work(design, train, &settings, threads)?;
    if a.dry_run.on {
        return super::budget::print_dry_run("check", &work, &a.budget, a.json.on);
    }
    a.budget
        .check(&work, &format!("check of {}", design.name), threads)?;
    let pb = spinner(quiet, "check: speed grid, phasing search, checks");
    let start = std::time::Instant::now();
    let steps0 = rk4_steps_taken();
    let sims = std::sync::Arc::new(AtomicU64::new(0));
    // The jump speeds of the periodic response over the band (as drawn)
    // run beside the check: the branch is one sequential continuation, and
    // the check leaves a core idle in its sequential phases (Brent's steps).
    // A single speed has no run-up or run-down, hence no jumps.
    let single_speed =
        gearopt::design::check::band_of(design, train).is_ok_and(|(b, _)| b[0] == b[1]);
    let (r, branch) = gearopt::analysis::lanes::join_jobs(
        || {
            let (sims, pb) = (sims.clone(), pb.clone());
            front.check(&gearopt::CheckOptions {
                settings: Some(settings),
                progress: Some(std::sync::Arc::new(move |n| {
                    sims.fetch_add(n, Ordering::Relaxed);
                    pb.inc(n)
                })),
            })
        },
        || (!single_speed).then(|| gearopt::report::orbits::band_branch(design, train, &settings)),
    );
    pb.finish_and_clear();
    let r = match r {
        Ok(r) => r,
        // A divergence that a finer step repeats is the design's finding.
        Err(e) => match gearopt::error::Unbounded::from_error(&e) {
            Some(u) => return print_unbounded(design, train, &u, a.json.on),
            None => return Err(e.into()),
        },
    };
    if !quiet {
        errln!(
            "gearopt: check of {}: {} simulations, {:.3e} RK4 steps in {:.1} s (estimated {} simulations, {:.3e} steps, at most {:.3e})",
            r.design,
            sims.load(Ordering::Relaxed),
            (rk4_steps_taken() - steps0) as f64,
            start.elapsed().as_secs_f64(),
            work.simulations,
            work.steps as f64,
            work.steps_max as f64
        );
    }
    if a.json.on {
        #[derive(serde::Serialize)]
        struct Jumps {
            /// Omega1 of the folds (jump speeds), ascending.
            folds_omega1: Vec<f64>,
            /// Input rpm of the folds (physical designs).
            folds_rpm: Option<Vec<f64>>,
            /// Omega1 intervals where two stable orbits coexist.
            coexistence_omega1: Vec<[f64; 2]>,
            /// Why the branch could not be computed, if it could not.
            error: Option<String>,
            /// Why jumps do not apply (a single-speed band), if they do not.
            not_applicable: Option<&'static str>,
            /// Omega1 from the branch's first to its last orbit: where folds
            /// were looked for (the band, unless the branch ended early).
            covered_omega1: Option<[f64; 2]>,
            /// The same in input rpm (physical designs).
            covered_rpm: Option<[f64; 2]>,
            /// Why the branch ended (`{"reason": "range"}` when it crossed
            /// the band).
            end: Option<gearopt::orbits::BranchEnd>,
        }
        #[derive(serde::Serialize)]
        struct Out<'a> {
            #[serde(flatten)]
            check: &'a gearopt::design::check::CheckReport,
            jumps: Jumps,
        }
        let jumps = match &branch {
            None => Jumps {
                folds_omega1: Vec::new(),
                folds_rpm: None,
                coexistence_omega1: Vec::new(),
                error: None,
                not_applicable: Some(SINGLE_SPEED_JUMPS),
                covered_omega1: None,
                covered_rpm: None,
                end: None,
            },
            Some(Ok(b)) => {
                let folds = gearopt::orbits::summary::fold_params(b);
                let covered =
                    b.points
                        .iter()
                        .map(|p| p.param)
                        .fold(None, |r: Option<[f64; 2]>, w| {
                            Some(r.map_or([w, w], |[lo, hi]| [lo.min(w), hi.max(w)]))
                        });
                Jumps {
                    covered_rpm: covered.and_then(|c| {
                        train
                            .physical
                            .as_ref()
                            .map(|p| c.map(|w| p.rpm_from_omega1(w)))
                    }),
                    covered_omega1: covered,
                    end: Some(b.end),
                    folds_rpm: train
                        .physical
                        .as_ref()
                        .map(|p| folds.iter().map(|w| p.rpm_from_omega1(*w)).collect()),
                    folds_omega1: folds,
                    coexistence_omega1: gearopt::orbits::summary::coexistence(b),
                    error: None,
                    not_applicable: None,
                }
            }
            Some(Err(e)) => Jumps {
                folds_omega1: Vec::new(),
                folds_rpm: None,
                coexistence_omega1: Vec::new(),
                error: Some(e.to_string()),
                not_applicable: None,
                covered_omega1: None,
                covered_rpm: None,
                end: None,
            },
        };
        out!("{}", json(&Out { check: &r, jumps })?)?;
        return Ok(());
    }
    print_check(&r)?;
    outln!(
        "  jumps (periodic orbits over the band at phi2 = {}, `gearopt orbits`):",
        num(design.phi2)
    )?;
    match &branch {
        None => outln!("    not applicable: {SINGLE_SPEED_JUMPS}")?,
        Some(Ok(b)) => {
            for line in gearopt::report::orbits::jump_sentences(b, &|w| {
                gearopt::report::orbits::speed_text(train, w)
            }) {
                outln!("    {line}")?;
            }
        }
        Some(Err(e)) => outln!("    not computed: {e}")?,
    }
    Ok(())
}

/// Why a single-speed band has no jumps.
const SINGLE_SPEED_JUMPS: &str = "the band is a single speed: no run-up or run-down, so no jump \
     between coexisting solutions";

/// The answer of a check whose band holds an unbounded response: the
/// decision and its evidence (table or `--json`: `{"design", "teeth",
/// "phasing_range", "decision", "unbounded"}`).
fn print_unbounded(
    design: &gearopt::input::Design,
    train: &gearopt::model::GearTrain,
    u: &gearopt::error::Unbounded,
    as_json: bool,
) -> Result<()> {
    let [z1, z2, z3, z4] = design.teeth;
    // The ISO rating still applies, with the ISO 6336-1 K_v: the model's is
    // undefined where the response grows without bound.
    let rating = gearopt::design::rate::rate_design_iso_kv(design)?;
    let rating_words = rating
        .as_ref()
        .map(gearopt::design::check::iso_rating_words);
    let decision = match &rating_words {
        Some(w) => format!("{} {w}", u.decision()),
        None => u.decision(),
    };
    if as_json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            design: &'a str,
            teeth: [u32; 4],
            phasing_range: f64,
            decision: String,
            unbounded: &'a gearopt::error::Unbounded,
            #[serde(skip_serializing_if = "Option::is_none")]
            rating: Option<&'a gearopt::design::rate::Rating>,
        }
        out!(
            "{}",
            json(&Out {
                design: &design.name,
                teeth: design.teeth,
                phasing_range: train.phasing().phasing_range,
                decision,
                unbounded: u,
                rating: rating.as_ref(),
            })?
        )?;
        return Ok(());
    }
    outln!(
        "Phasing check of {} (teeth {z1}/{z2}/{z3}/{z4})",
        design.name
    )?;
    outln!("  Decision: {decision}")?;
    outln!("  evidence: {}", u.evidence())?;
    if let Some(r) = &rating {
        print_rating_stages(r)?;
    }
    Ok(())
}

/// One line per rated stage (helical factors beside the stresses), then
/// the flags.
fn print_rating_stages(rt: &gearopt::design::rate::Rating) -> Result<()> {
    for (s, st) in rt.stages.iter().enumerate() {
        let kv = match st.kv_source {
            gearopt::rating::KvSource::Model => {
                format!("K_v model {} (ISO {})", f2(st.kv_model), f2(st.kv_iso))
            }
            gearopt::rating::KvSource::Iso => format!("K_v ISO {}", f2(st.kv_iso)),
        };
        let helix = if st.beta_deg > 0.0 {
            format!(
                ", beta {} deg, eps_beta {} / eps_gamma {}, Z_beta {}, Y_beta {}",
                num(st.beta_deg),
                f2(st.eps_beta),
                f2(st.eps_gamma),
                f4(st.z_beta),
                f4(st.y_beta)
            )
        } else {
            String::new()
        };
        outln!(
            "  ISO 6336 rating, stage {}: sigma_H {} / {} MPa (S_H {} / {}), sigma_F {} / {} MPa \
             (S_F {} / {}), {kv}{helix}, contact loss {} %: {}",
            s + 1,
            f0(st.sigma_h_mpa[0]),
            f0(st.sigma_h_mpa[1]),
            f2(st.s_h[0]),
            f2(st.s_h[1]),
            f0(st.sigma_f_mpa[0]),
            f0(st.sigma_f_mpa[1]),
            f2(st.s_f[0]),
            f2(st.s_f[1]),
            f2(st.contact_loss * 100.0),
            if st.pass {
                "pass".to_string()
            } else {
                format!("FAIL ({})", st.binding)
            }
        )?;
    }
    for flag in &rt.flags {
        outln!("  flagged: {flag}")?;
    }
    Ok(())
}

/// The people's view of a check: the decision first, then the figures
/// behind it.
pub fn print_check(r: &CheckReport) -> Result<()> {
    let [z1, z2, z3, z4] = r.teeth;
    let physical = r.band_rpm.is_some();
    let speed = |x: f64| {
        if physical {
            format!("{} rpm", f0(x))
        } else {
            format!("Omega1 {}", num(x))
        }
    };
    outln!("Phasing check of {} (teeth {z1}/{z2}/{z3}/{z4})", r.design)?;
    outln!("  Decision: {}", r.decision)?;
    if let (Some(what), Some(w), Some(z), Some(u)) = (
        &r.objective.describe,
        r.reduction_vs_worst_db,
        r.reduction_vs_zero_db,
        r.uncertainty_db,
    ) {
        outln!("  objective ({}): {what}", r.objective.kind)?;
        outln!(
            "  reduction against the worst mounting: {} dB +/- {} dB; against phi2 = 0 (as drawn): {} dB \
             +/- {} dB",
            f2(w),
            f2(u),
            f2(z),
            f2(u)
        )?;
    }
    outln!(
        "  reduction against the worst mounting: {} % +/- {} % (best phi2 = {}, worst phi2 = {}); \
         against phi2 = 0 (as drawn): {} % +/- {} %",
        f2(r.reduction_vs_worst_pct),
        f2(r.uncertainty_pp),
        f4(r.optimal_phi2),
        f4(r.worst_phi2),
        f2(r.reduction_vs_zero_pct),
        f2(r.uncertainty_pp)
    )?;
    outln!(
        "  mounting tolerance +/- {} deg (+/- {} in phi2): costs up to {} %; resolution {} deg",
        num(r.sensitivity.tolerance_deg),
        f4(r.sensitivity.tolerance_phi2),
        f2(r.tolerance_loss_pct),
        num(r.resolution_deg)
    )?;
    outln!(
        "  verdict: phasing {} (the reduction must exceed the {} % threshold, the uncertainty and the tolerance loss)",
        if r.matters {
            "matters"
        } else {
            "does not matter"
        },
        num(r.spread_threshold_pct)
    )?;
    if r.load_cases.len() > 1 {
        outln!(
            "  load cases ({}; the figures above are the weighted combination):",
            r.load_cases.len()
        )?;
        for c in &r.load_cases {
            let db = |x: Option<f64>| x.map_or(String::new(), |d| format!(" ({} dB)", f2(d)));
            outln!(
                "    {}: {} over {}-{} rpm, share {} %, {} flank (static mesh forces {} / {} N): own best phi2 = {}, {} % +/- {} %{} against its worst; phasing {}; at the recommended mounting {} % against as drawn{}",
                c.name,
                c.torque,
                f0(c.band_rpm[0]),
                f0(c.band_rpm[1]),
                f0(100.0 * c.share),
                c.loaded_flank,
                f0(c.static_mesh_force_n[0]),
                f0(c.static_mesh_force_n[1]),
                f4(c.optimal_phi2),
                f2(c.reduction_vs_worst_pct),
                f2(c.uncertainty_pp),
                db(c.reduction_vs_worst_db),
                if c.matters {
                    "matters"
                } else {
                    "does not matter"
                },
                f2(-c.mounting_vs_drawn_pct + 0.0),
                db(c.mounting_vs_drawn_db.map(|d| -d + 0.0)),
            )?;
        }
    }
    outln!(
        "  gcd rule: Phi_2 = gcd({z2}, {z3}) / {z2} = {} {} {}: phasing {} by the rule{}",
        num(r.phasing_range),
        if r.rule_matters { ">=" } else { "<" },
        num(r.threshold),
        if r.rule_matters {
            "matters"
        } else {
            "is negligible"
        },
        if r.rule_is_wrong {
            " (the measurement disagrees)"
        } else {
            ""
        }
    )?;
    let o = &r.objective;
    let band = match r.band_rpm {
        Some([lo, hi]) => format!(
            "{}-{} rpm (Omega1 {}-{})",
            f0(lo),
            f0(hi),
            num(r.band_omega1[0]),
            num(r.band_omega1[1])
        ),
        None => format!("Omega1 {}-{}", num(r.band_omega1[0]), num(r.band_omega1[1])),
    };
    let single = o.speeds == 1;
    let stiffness = if o.stiffness_mode == "slices" {
        format!(
            "contact law {} / {} slices, steps/Tp {}-{}",
            o.stiffness[0],
            o.stiffness[1],
            o.steps_per_period_range[0],
            o.steps_per_period_range[1]
        )
    } else {
        format!(
            "stiffness {} / {} harmonics ({}), steps/Tp {}-{}",
            o.stiffness[0],
            o.stiffness[1],
            o.stiffness_mode,
            o.steps_per_period_range[0],
            o.steps_per_period_range[1]
        )
    };
    if single {
        let at = match r.band_rpm {
            Some([rpm, _]) => format!("{} rpm (Omega1 {})", f0(rpm), num(r.band_omega1[0])),
            None => format!("Omega1 {}", num(r.band_omega1[0])),
        };
        outln!("  objective: one speed, {at}, from the design's initial state; {stiffness}")?;
    } else {
        outln!(
            "  objective: {} speeds over {band}, directions {}, {stiffness}",
            o.speeds,
            o.directions
        )?;
    }
    outln!("  convergence: {}", o.stop_reason)?;
    if o.kind == "order-peak" {
        outln!(
            "  the peak: J is the largest level over the band, so the converged grid resolves the peak \
             (on the grid twice as dense it moves by {} %, {} dB)",
            f2(o.grid_change_pct),
            f2(gearopt::design::objective::db_of_reduction(-o.grid_change_pct).abs())
        )?;
    }
    let doubled = match (o.stiffness_change_pct, o.stiffness_change_reduction_pp) {
        (Some(a), Some(b)) if o.stiffness_mode == "slices" => {
            format!("doubled slices {} % / {} pp", f2(a), f2(b))
        }
        (Some(a), Some(b)) => format!("doubled stiffness resolution {} % / {} pp", f2(a), f2(b)),
        _ => String::new(),
    };
    let parts = if single {
        doubled
    } else if doubled.is_empty() {
        format!(
            "grid {} % / {} pp",
            f2(o.grid_change_pct),
            f2(o.grid_change_reduction_pp)
        )
    } else {
        format!(
            "grid {} % / {} pp; {doubled}",
            f2(o.grid_change_pct),
            f2(o.grid_change_reduction_pp)
        )
    };
    outln!(
        "  uncertainty: J +/- {} %, reductions +/- {} pp{}",
        f2(o.uncertainty_pct),
        f2(o.uncertainty_reduction_pp),
        if parts.is_empty() {
            String::new()
        } else {
            format!(" ({parts})")
        }
    )?;
    if let Some(c) = o.steady_states {
        outln!(
            "  steady states at the optimum: {} of {} points as periodic orbits, {} integrated \
             (no stable orbit), {} integrated after an aperiodic point (docs/advice.md 1a)",
            c.orbits,
            c.orbits + c.fallbacks + c.skipped,
            c.fallbacks,
            c.skipped
        )?;
    }
    if let Some(w) = o.unconverged_words() {
        outln!("  warning: {w}")?;
    }
    if !single {
        outln!(
            "  largest spread at a single speed (information): {} %",
            f2(r.spread_pct)
        )?;
    }
    let h = &r.hysteresis;
    if !single {
        outln!(
            "  run-up vs run-down at the optimum: up to {} % at {}{}",
            f1(h.max_difference_pct),
            speed(h.at_speed),
            if h.intervals.is_empty() {
                String::new()
            } else {
                format!(
                    "; coexisting solutions (> 5 %) in {}",
                    h.intervals
                        .iter()
                        .map(|[a, b]| format!("{}-{}", speed(*a), speed(*b)))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        )?;
    }
    let l = &r.loads;
    if single {
        outln!(
            "  dynamic factor at {}: stage 1 {}, stage 2 {}; tooth separation {} % / {} % of a window",
            speed(l.dynamic_factor_at[0]),
            f2(l.dynamic_factor[0]),
            f2(l.dynamic_factor[1]),
            f2(l.contact_loss[0] * 100.0),
            f2(l.contact_loss[1] * 100.0)
        )?;
    } else {
        outln!(
            "  dynamic factor (largest over the band, both branches): stage 1 {} at {}, stage 2 {} at {} \
             (a grid twice as dense moves them by {} % / {} %); tooth separation up to {} % / {} % of a window",
            f2(l.dynamic_factor[0]),
            speed(l.dynamic_factor_at[0]),
            f2(l.dynamic_factor[1]),
            speed(l.dynamic_factor_at[1]),
            f2(l.dynamic_factor_grid_change_pct[0]),
            f2(l.dynamic_factor_grid_change_pct[1]),
            f2(l.contact_loss[0] * 100.0),
            f2(l.contact_loss[1] * 100.0)
        )?;
    }
    if let Some(t) = &r.tooth_contact {
        for (k, st) in t.stages.iter().enumerate() {
            outln!(
                "  tooth contact, stage {}: helix {} deg, eps_alpha / eps_beta / eps_gamma {} / {} / {}, axial force {} N; \
                 loaded TE {} um peak-to-peak at {} N m ({} slices; K_Hbeta {}); optimal linear tip relief {} um from {} / {} mm gives {} um",
                k + 1,
                num(st.helix_angle_deg),
                f2(st.eps_alpha),
                f2(st.eps_beta),
                f2(st.eps_gamma),
                f0(st.axial_force_n),
                f2(st.te_pp_um),
                num(st.torque_nm),
                st.slices,
                f2(st.k_h_beta),
                f1(st.optimal_relief_um),
                f1(st.optimal_relief_start_diameter_mm[0]),
                f1(st.optimal_relief_start_diameter_mm[1]),
                f2(st.optimal_relief_te_pp_um)
            )?;
        }
        outln!(
            "  excitation: {}",
            if t.dynamics_use_contact_law {
                "the slice contact law of these flanks".to_string()
            } else {
                "the synthetic [mesh] static_te_um (the tooth contact above is the flanks' own, for comparison)".to_string()
            }
        )?;
    }
    if let Some(rt) = &r.rating {
        print_rating_stages(rt)?;
    }
    if let Some(list) = &r.achievable {
        outln!("  reachable with the key/spline positions (best first):")?;
        for p in list.iter().take(5) {
            outln!(
                "    phi2 = {:<10} angle {:>9} deg  objective {:>10}  vs phi2 = 0: {} %",
                num(p.phi2),
                num(p.mounting_angle_deg),
                num(p.objective),
                num(p.reduction_vs_zero_pct)
            )?;
        }
    }
    let nat: Vec<String> = r
        .natural_frequencies
        .iter()
        .map(|n| match (n.hz, n.stage1_primary_rpm) {
            (Some(hz), Some(rpm)) => format!(
                "mode {}: {} Hz (stage-1 primary at {} rpm; {} per tau)",
                n.mode,
                f0(hz),
                f0(rpm),
                f4(n.per_tau)
            ),
            _ => format!("mode {}: {} per tau", n.mode, f4(n.per_tau)),
        })
        .collect();
    outln!("  natural frequencies: {}", nat.join("; "))?;
    let inside: Vec<String> = r
        .resonances
        .iter()
        .filter(|c| c.in_band)
        .map(|c| {
            format!(
                "stage {} {} of mode {} at {}",
                c.stage,
                c.kind,
                c.mode,
                match c.speed_rpm {
                    Some(rpm) => format!("{} rpm (Omega1 {})", f0(rpm), f4(c.omega1)),
                    None => format!("Omega1 {}", f4(c.omega1)),
                }
            )
        })
        .collect();
    if inside.is_empty() {
        outln!(
            "  resonances in the band: none (the band sits away from every resonance condition)"
        )?;
    } else {
        outln!("  resonances in the band: {}", inside.join("; "))?;
    }
    Ok(())
}

fn f0(x: f64) -> String {
    format!("{x:.0}")
}
fn f1(x: f64) -> String {
    format!("{x:.1}")
}
fn f2(x: f64) -> String {
    format!("{x:.2}")
}
fn f4(x: f64) -> String {
    format!("{x:.4}")
}

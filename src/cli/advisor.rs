//! `gearopt enumerate` and `gearopt recommend`.

use super::budget::{BudgetArgs, print_dry_run, threads};
use super::common::spinner;
use super::output::{errln, json, num, out, outln};
use super::report::{command_line, out_md, split_md};
use super::{input_error, write_file};
use anyhow::{Context, Result};
use gearopt::analysis::budget::Work;
use gearopt::design::enumerate::{
    BYTES_PER_SET, BYTES_PER_SORTED_SET, EnumerateSettings, MAX_TEETH, Rational, enumerate_sorted,
    estimate_sets,
};
use gearopt::design::recommend::{Prepared, RecommendSettings};
use gearopt::input::{BUILTIN_E_AXLE, parse_design_with};
use gearopt::report::recommendation::{ReportMeta, recommendation_report};
use std::path::{Path, PathBuf};

/// Enumeration flags shared by `enumerate` and `recommend`.
#[derive(Debug, Clone, clap::Args)]
pub struct EnumArgs {
    /// Target overall ratio I = (z2/z1)(z4/z3), a decimal (kept exact).
    #[arg(long, allow_negative_numbers = true)]
    ratio: String,
    #[command(flatten)]
    filters: EnumFilters,
}

/// Enumeration filters (every flag of [`EnumArgs`] but the ratio; `study`
/// takes them with its list of ratios).
#[derive(Debug, Clone, clap::Args)]
pub struct EnumFilters {
    /// Relative tolerance on the ratio, a decimal in [0, 1).
    #[arg(long, default_value = "0.01", allow_negative_numbers = true)]
    tolerance: String,
    /// Tooth-count bounds MIN:MAX for every gear.
    #[arg(long, default_value = "17:150", allow_hyphen_values = true)]
    teeth: String,
    /// Bounds MIN:MAX of each stage ratio.
    #[arg(long, default_value = "1:7", allow_hyphen_values = true)]
    stage_ratio: String,
    /// Accept undercut pinions as cut instead of curing them by profile shift.
    #[arg(long)]
    allow_undercut: bool,
    /// Minimum contact ratio of each stage.
    #[arg(long, default_value_t = 1.2, allow_negative_numbers = true)]
    min_contact_ratio: f64,
}

/// `MIN:MAX` of `--flag`; errors name the flag, the value and `range`.
fn pair<T: std::str::FromStr>(flag: &str, s: &str, range: &str) -> Result<(T, T)> {
    let bad = || input_error(format!("invalid --{flag} `{s}`: expected MIN:MAX, {range}"));
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    Ok((
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    ))
}

impl EnumArgs {
    /// Checked enumeration settings; errors name the flag, the value and
    /// the valid range.
    pub fn settings(&self) -> Result<EnumerateSettings> {
        self.filters.settings(&self.ratio)
    }

    /// The filters in words, for reports.
    pub fn words(&self) -> String {
        self.filters.words(&self.ratio)
    }
}

impl EnumFilters {
    /// Checked enumeration settings for target `ratio` (a decimal as
    /// typed); errors name the flag, the value and the valid range.
    pub fn settings(&self, ratio: &str) -> Result<EnumerateSettings> {
        const DIGITS: &str = "(at most 15 significant digits)";
        let decimal = |flag: &str, text: &str, range: &str| {
            Rational::parse_decimal(flag, text).map_err(|_| {
                input_error(format!(
                    "invalid --{flag} `{text}`: expected {range} {DIGITS}"
                ))
            })
        };
        let mut s = EnumerateSettings::new(decimal("ratio", ratio, "a decimal > 0 such as 2.57")?);
        s.tolerance = decimal(
            "tolerance",
            &self.tolerance,
            "a decimal in [0, 1) such as 0.01 or 1e-2",
        )?;
        s.teeth = pair(
            "teeth",
            &self.teeth,
            &format!("integers with 5 <= MIN <= MAX <= {MAX_TEETH}"),
        )?;
        s.stage_ratio = pair(
            "stage-ratio",
            &self.stage_ratio,
            "numbers with 0 < MIN <= MAX",
        )?;
        s.allow_undercut = self.allow_undercut;
        s.min_contact_ratio = self.min_contact_ratio;
        s.check().map_err(|e| {
            // The settings name their fields; say which flag held the value.
            let flag = match &e {
                gearopt::Error::Invalid { field, .. } => match field.as_str() {
                    "ratio" => Some(format!("--ratio {ratio}")),
                    "tolerance" => Some(format!("--tolerance {}", self.tolerance)),
                    "teeth" => Some(format!("--teeth {}", self.teeth)),
                    "stage_ratio" => Some(format!("--stage-ratio {}", self.stage_ratio)),
                    "min_contact_ratio" => {
                        Some(format!("--min-contact-ratio {}", self.min_contact_ratio))
                    }
                    _ => None,
                },
                _ => None,
            };
            match flag {
                Some(flag) => anyhow::Error::new(e).context(flag),
                None => e.into(),
            }
        })?;
        Ok(s)
    }

    /// The filters in words, for reports, with the target `ratio`.
    pub fn words(&self, ratio: &str) -> String {
        gearopt::front::filters_words(
            ratio,
            &self.tolerance,
            &self.teeth,
            &self.stage_ratio,
            self.allow_undercut,
            self.min_contact_ratio,
        )
    }
}

fn count(s: &str) -> Result<usize, String> {
    s.parse()
        .map_err(|_| format!("`{s}` is not an integer >= 0"))
}

/// Flags of `gearopt enumerate`.
#[derive(Debug, clap::Args)]
pub struct EnumerateArgs {
    #[command(flatten)]
    e: EnumArgs,
    /// Print at most this many sets (best ratio first); when omitted, the
    /// table shows the first 40 and `--json` all of them.
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    limit: Option<usize>,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    budget: BudgetArgs,
}

/// Approximate bytes of one set in `enumerate --json` (461 on 2.57 +/- 1 %).
const JSON_SET_BYTES: u64 = 470;

/// Estimated work of enumerating `s`: the sets, their sort keys (twice,
/// for the vector's growth) and, with `records`, every full record.
pub(crate) fn enumerate_work(s: &EnumerateSettings, records: bool) -> Result<Work> {
    let sets = estimate_sets(s)?.ceil() as u64;
    let n = u64::from(s.teeth.1 - s.teeth.0 + 1);
    let per = 2 * BYTES_PER_SORTED_SET + if records { BYTES_PER_SET } else { 0 };
    Ok(Work {
        sets,
        memory_bytes: sets.saturating_mul(per).saturating_add(n * n * 32),
        ..Work::default()
    })
}

/// The enumeration flags that set the size of the enumeration, for messages.
fn enumeration_words(e: &EnumArgs) -> String {
    e.filters.enumeration_words(&e.ratio)
}

impl EnumFilters {
    /// The flags that set the size of the enumeration of `ratio`, for messages.
    pub fn enumeration_words(&self, ratio: &str) -> String {
        format!(
            "enumeration of --ratio {ratio} --tolerance {} --teeth {} --stage-ratio {}",
            self.tolerance, self.teeth, self.stage_ratio
        )
    }
}

/// Run `gearopt enumerate`.
pub fn run_enumerate(a: EnumerateArgs) -> Result<()> {
    let settings = a.e.settings()?;
    let mut work = enumerate_work(&settings, false)?;
    let shown_est = a.limit.map_or(work.sets, |l| (l as u64).min(work.sets));
    work.output_bytes = if a.json.on {
        shown_est.saturating_mul(JSON_SET_BYTES)
    } else {
        40 * 120
    };
    a.budget.check(&work, &enumeration_words(&a.e), 1)?;
    let sets = enumerate_sorted(&settings)?;
    if a.json.on {
        // Streamed set by set, byte-identical to the pretty array.
        let n = a.limit.unwrap_or(sets.len()).min(sets.len());
        if n == 0 {
            return outln!("[]");
        }
        out!("[\n")?;
        for (k, set) in sets.iter().take(n).enumerate() {
            let text = serde_json::to_string_pretty(&set)?;
            let mut item = String::with_capacity(text.len() + text.len() / 8);
            for (i, line) in text.lines().enumerate() {
                if i > 0 {
                    item.push('\n');
                }
                item.push_str("  ");
                item.push_str(line);
            }
            out!("{item}{}", if k + 1 < n { ",\n" } else { "\n" })?;
        }
        return outln!("]");
    }
    outln!("{} tooth sets for {}", sets.len(), a.e.words())?;
    outln!(
        "  {:>14} {:>9} {:>10} {:>9} {:>8} {:>14} {:>14}",
        "teeth",
        "ratio",
        "error %",
        "Phi_2",
        "hunting",
        "contact ratio",
        "shifts"
    )?;
    let limit = a.limit.unwrap_or(40);
    for s in sets.iter().take(limit) {
        outln!(
            "  {:>14} {:>9} {:>10} {:>9} {:>8} {:>14} {:>14}",
            format!(
                "{}/{}/{}/{}",
                s.teeth[0], s.teeth[1], s.teeth[2], s.teeth[3]
            ),
            num(s.ratio),
            num(s.ratio_error * 100.0),
            num(s.phasing_range),
            format!(
                "{}/{}",
                if s.hunting[0] { "y" } else { "n" },
                if s.hunting[1] { "y" } else { "n" }
            ),
            format!("{:.3}/{:.3}", s.contact_ratio[0], s.contact_ratio[1]),
            if s.profile_shift.iter().any(|x| *x != 0.0) {
                format!("{:?}", s.profile_shift)
            } else {
                "-".into()
            }
        )?;
    }
    if sets.len() > limit {
        outln!(
            "  ... {} more (--limit N, or --json for all)",
            sets.len() - limit
        )?;
    }
    Ok(())
}

/// The base design and the analysed pool: flags shared by `recommend` and
/// `study`.
#[derive(Debug, clap::Args)]
pub struct PoolArgs {
    /// Base design (physical TOML) supplying material, torque, speed band,
    /// limits, mesh and shaft data; the built-in e-axle (designs/e-axle.toml) when omitted.
    #[arg(long)]
    pub design: Option<PathBuf>,
    /// Accept a base design with implausible values (likely unit slips),
    /// with a warning; by default the base design is refused (exit 2).
    #[arg(long)]
    pub allow_implausible: bool,
    #[command(flatten)]
    pub set: super::common::SetArgs,
    /// Candidates with a full section in the report.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100), allow_negative_numbers = true)]
    pub top: u32,
    /// Feasible sets with Phi_2 >= threshold (lightest first) analysed with
    /// the dynamic model and the phasing search.
    #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u32).range(1..=1000), allow_negative_numbers = true)]
    pub pool: u32,
    /// Phasing-free reference sets (Phi_2 < threshold, lightest first) analysed too.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=1000), allow_negative_numbers = true)]
    pub references: u32,
}

impl PoolArgs {
    /// The base design ([`load_base`]).
    pub fn base(&self) -> Result<gearopt::input::Design> {
        load_base(self.design.as_deref(), &self.set, self.allow_implausible)
    }

    /// Recommend settings for the enumeration `e`.
    pub fn settings(&self, e: EnumerateSettings) -> RecommendSettings {
        RecommendSettings {
            enumerate: e,
            pool: self.pool as usize,
            references: self.references as usize,
        }
    }

    /// Sets analysed per recommendation (first selection).
    pub fn analysed(&self) -> u64 {
        u64::from(self.pool + self.references)
    }
}

/// Flags of `gearopt recommend`.
#[derive(Debug, clap::Args)]
pub struct RecommendArgs {
    #[command(flatten)]
    e: EnumArgs,
    #[command(flatten)]
    p: PoolArgs,
    /// Markdown report to write (figures beside it).
    #[arg(long, default_value = "gearopt-out/recommendation.md")]
    out: PathBuf,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    dry_run: super::common::DryRunArg,
    #[command(flatten)]
    budget: BudgetArgs,
    #[command(flatten)]
    shard: super::shard::ShardArgs,
}

/// The base design of `recommend` and `study`: the file (with the `--set`
/// overrides) or the built-in e-axle, checked for plausibility
/// strictly unless `allow_implausible`.
pub(crate) fn load_base(
    design: Option<&Path>,
    set: &super::common::SetArgs,
    allow_implausible: bool,
) -> Result<gearopt::input::Design> {
    let base = match design {
        Some(p) => super::load_design_text_with(p, &set.set)?
            .with_context(|| format!("design file {}", p.display()))?,
        None => parse_design_with(BUILTIN_E_AXLE, Path::new("<built-in e-axle>"), &set.set)?,
    };
    super::plausible(
        &base,
        &match design {
            Some(p) => format!("base design {}", p.display()),
            None => "built-in e-axle".to_string(),
        },
        !allow_implausible,
    )?;
    Ok(base)
}

/// Run `gearopt recommend`.
pub fn run_recommend(a: RecommendArgs, quiet: bool) -> Result<()> {
    // Evaluations asked for twice in the run are integrated once.
    let _memo = gearopt::design::memo::MemoScope::start();
    // A shard writes only its part: `--out` may then name the folder.
    let sharding = a.shard.shard.is_some();
    let (dir, stem) = if sharding && a.out.extension().is_none_or(|e| e != "md") {
        (a.out.clone(), String::new())
    } else {
        split_md(&a.out)?
    };
    let base = a.p.base()?;
    let settings = a.p.settings(a.e.settings()?);
    let train = gearopt::model::build::train_from_design(&base)?;
    let sim_settings = gearopt::model::build::settings_from(&base.numerics);
    // Enumeration (every record kept), then per analysed set about one
    // check of the base design and its sizing loop.
    let analysed = a.p.analysed();
    let work =
        enumerate_work(&settings.enumerate, true)?.then(gearopt::design::recommend::analysis_work(
            &base,
            &train,
            &sim_settings,
            threads(),
            analysed,
        )?);
    if a.dry_run.on {
        return print_dry_run("recommend", &work, &a.budget, a.json.on);
    }
    a.budget.check(
        &work,
        &format!(
            "recommend: {} and --pool {} --references {} analysed sets",
            enumeration_words(&a.e),
            a.p.pool,
            a.p.references
        ),
        threads(),
    )?;
    if sharding {
        super::output::check_dir("--out", &dir)?;
    } else {
        out_md(&a.out, &dir)?;
    }
    // The simulations depend on the sizing loop and the grid refinement of
    // every set: stages and counts, not a bar with a guessed total.
    let pb = spinner(quiet, "recommend: enumerating and sizing tooth sets");
    let progress = |n| {
        if pb.position() == 0 {
            pb.set_message("recommend: analysing the lightest sets (dynamics, phasing, rating)");
        }
        pb.inc(n)
    };
    let steps0 = gearopt::analysis::response::rk4_steps_taken();
    let prepared = Prepared::new(&base, &settings)?;
    // Work items: the first selection's sets (a second selection, needed
    // only when none of them passes its rating, runs where they are joined).
    let costs = if super::shard::needs_costs(&a.shard) {
        prepared.costs()?
    } else {
        Vec::new()
    };
    let study = super::shard::Study {
        command: "recommend",
        dir: &dir,
        items: prepared.chosen_teeth().len(),
        costs,
        min_chunk: threads(),
        json: a.json.on,
    };
    let first = match super::shard::run(&a.shard, study, quiet, |r| {
        Ok(prepared.analyse(r, &progress)?)
    })? {
        super::shard::Outcome::All(first) => first,
        super::shard::Outcome::Part => {
            pb.finish_and_clear();
            return Ok(());
        }
    };
    let rec = prepared.finish(first, &progress)?;
    pb.set_message("recommend: writing the report");
    let words = a.e.words();
    let command = command_line();
    let meta = ReportMeta {
        ratio: &a.e.ratio,
        filters: &words,
        top: a.p.top as usize,
        command: &command,
        stem: &stem,
    };
    let files = recommendation_report(&base, &rec, meta, &|n| pb.inc(n))?;
    pb.finish_and_clear();
    for f in &files {
        write_file(&dir.join(&f.name), &f.text)?;
    }
    if !quiet {
        // A merge computed (almost) nothing itself: no count to set
        // against the whole run's estimate.
        let steps = if super::shard::merge_argv().is_some() {
            String::new()
        } else {
            format!(
                " ({:.3e} RK4 steps; estimated {:.3e}, at most {:.3e})",
                (gearopt::analysis::response::rk4_steps_taken() - steps0) as f64,
                work.steps as f64,
                work.steps_max as f64
            )
        };
        errln!(
            "gearopt: {} sets enumerated in {:.2} s, {} sized in {:.2} s, {} analysed in {:.1} s{steps}; wrote {}",
            rec.enumerated,
            rec.timing_s[0],
            rec.sized,
            rec.timing_s[1],
            rec.candidates.len(),
            rec.timing_s[2],
            a.out.display()
        );
    }
    if a.json.on {
        let out = gearopt::RecommendReport::new(&base.name, rec);
        out!("{}", json(&out)?)?;
        return Ok(());
    }
    outln!(
        "Recommendation for ratio {} on {} ({} sets, {} sized, {} feasible; r = phasing-free reference; report {})",
        a.e.ratio,
        base.name,
        rec.enumerated,
        rec.sized,
        rec.feasible,
        a.out.display()
    )?;
    for d in &rec.unbounded {
        outln!("  dropped after analysis: {:?}: {}", d.teeth, d.reason)?;
    }
    if rec.candidates.is_empty() && !rec.unbounded.is_empty() {
        outln!("  no tooth set with a bounded response")?;
        return Ok(());
    }
    if rec.candidates.is_empty() {
        outln!(
            "  no feasible tooth set within the limits{}",
            rec.dropped
                .first()
                .map(|d| format!("; e.g. {:?}: {}", d.teeth, d.reason))
                .unwrap_or_default()
        )?;
        return Ok(());
    }
    // Helical sets: the normal module and the helix angle of each stage.
    let helical = rec
        .candidates
        .iter()
        .any(|c| c.helix_angle_deg.iter().any(|&b| b > 0.0));
    let helix = |c: &gearopt::design::recommend::Candidate| {
        if helical {
            format!(
                " {:>9}",
                format!(
                    "{}/{}",
                    num(c.helix_angle_deg[0]),
                    num(c.helix_angle_deg[1])
                )
            )
        } else {
            String::new()
        }
    };
    outln!(
        "  {:>4} {:>14} {:>9} {:>9}{} {:>11} {:>7} {:>8} {:>10} {:>10} {:>9} {:>11} {:>8}  ISO 6336",
        "rank",
        "teeth",
        "ratio",
        if helical { "m_n mm" } else { "modules" },
        if helical {
            format!(" {:>9}", "beta deg")
        } else {
            String::new()
        },
        "widths",
        "Phi_2",
        "matters",
        "phi2*",
        "angle",
        "vs worst",
        "vib. mm/s",
        "mass kg"
    )?;
    for c in &rec.candidates {
        outln!(
            "  {:>4} {:>14} {:>9} {:>9}{} {:>11} {:>7} {:>8} {:>10} {:>10} {:>9} {:>11} {:>8}  {}",
            format!("{}{}", c.rank, if c.reference { "r" } else { "" }),
            format!(
                "{}/{}/{}/{}",
                c.teeth[0], c.teeth[1], c.teeth[2], c.teeth[3]
            ),
            num(c.ratio),
            format!("{}/{}", c.module_mm[0], c.module_mm[1]),
            helix(c),
            format!("{}/{}", num(c.face_width_mm[0]), num(c.face_width_mm[1])),
            num(c.phasing_range),
            if c.phasing_matters { "yes" } else { "no" },
            format!("{:.4}", c.optimal_phi2),
            c.mounting_angle_deg
                .map(|v| format!("{} deg", num(v)))
                .unwrap_or_else(|| "-".into()),
            format!(
                "{:.2}+/-{:.2} %",
                c.reduction_vs_worst_pct, c.uncertainty_pp
            ),
            num(c.vibration_m_s * 1e3),
            num(c.mass_kg),
            rating_words(c)
        )?;
    }
    let looped: Vec<_> = rec
        .candidates
        .iter()
        .filter_map(|c| c.sizing_loop.as_ref())
        .collect();
    if !looped.is_empty() {
        outln!(
            "  sizing loop (size with ISO K_v, run the dynamics, re-size with the model's K_v): {} of {} converged",
            looped.iter().filter(|l| l.converged).count(),
            looped.len()
        )?;
        if let Some(c) = rec.candidates.first()
            && let Some(l) = &c.sizing_loop
        {
            outln!("  rank 1: {}", l.outcome)?;
        }
    }
    Ok(())
}

/// The rating column: the verdict (pass, NOT CONVERGED, NOT RATED, FAIL)
/// with the flags, as the report's table.
pub(crate) fn rating_words(c: &gearopt::design::recommend::Candidate) -> String {
    match (c.rating_status, &c.rating) {
        (None, _) | (_, None) => "-".to_string(),
        (Some(s), Some(r)) if s.is_pass() && r.flags.is_empty() => "pass".to_string(),
        (Some(s), Some(r)) if s.is_pass() => format!("pass; {}", r.flags.join("; ")),
        (Some(s), Some(r)) if r.flags.is_empty() => s.word().to_uppercase(),
        (Some(s), Some(r)) => format!("{}: {}", s.word().to_uppercase(), r.flags.join("; ")),
    }
}

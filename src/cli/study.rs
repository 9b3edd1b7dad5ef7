//! `gearopt study`: `recommend` for every ratio of a list, and a catalogue
//! (best set, mass, vibration and phasing verdict per ratio, one figure of
//! vibration and mass against the ratio). Each ratio is one work item of
//! `--shard`; its result holds its whole recommendation report, so a merge
//! writes the same files.

use super::advisor::{EnumFilters, PoolArgs, enumerate_work, rating_words};
use super::budget::{BudgetArgs, print_dry_run, threads};
use super::common::progress_bar;
use super::output::{num, outln, print_json};
use super::report::command_line;
use super::shard::{Outcome, ShardArgs, Study};
use super::{input_error, write_file};
use anyhow::Result;
use gearopt::design::enumerate::Rational;
use gearopt::design::recommend::{Prepared, RecommendSettings, Recommendation};
use gearopt::input::Design;
use gearopt::report::plot::{Axes, Series, Style, panels};
use gearopt::report::recommendation::{ReportMeta, recommendation_report};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Stands for the study's command line in the ratios' reports until they
/// are written.
const COMMAND_TOKEN: &str = "@@gearopt-study-command-line@@";

/// Largest number of ratios of one study.
const MAX_RATIOS: usize = 10_000;

/// Flags of `gearopt study`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Target ratios: `A:B:STEP` (plain decimals, both ends included, e.g.
    /// `2.0:8.0:0.05`) or a comma list (`2.57,3.1,4`).
    #[arg(long, allow_negative_numbers = true)]
    ratios: String,
    #[command(flatten)]
    filters: EnumFilters,
    #[command(flatten)]
    p: PoolArgs,
    /// Output folder: `study.md`, `study.csv`, `study.svg`, and one folder
    /// `ratio-R/` per ratio with its recommendation report.
    #[arg(long, default_value = "gearopt-out/study")]
    out: PathBuf,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    dry_run: super::common::DryRunArg,
    #[command(flatten)]
    budget: BudgetArgs,
    #[command(flatten)]
    shard: ShardArgs,
}

/// The best set of one ratio, as the catalogue shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestSet {
    /// Teeth `[z1, z2, z3, z4]`.
    pub teeth: [u32; 4],
    /// Exact overall ratio of the set.
    pub ratio: f64,
    /// Module per stage (mm).
    pub module_mm: [f64; 2],
    /// Face width per stage (mm).
    pub face_width_mm: [f64; 2],
    /// Gear mass (kg).
    pub mass_kg: f64,
    /// Vibration at the mounting a reviewer would use (mm/s).
    pub vibration_mm_s: f64,
    /// `Phi_2 = gcd(z2, z3) / z2`.
    pub phasing_range: f64,
    /// Verdict on the converged objective: does phasing matter?
    pub phasing_matters: bool,
    /// Mounting angle of gear 3 (deg) when phasing matters.
    pub mounting_angle_deg: Option<f64>,
    /// Reduction of the optimum against the worst phasing (%).
    pub reduction_vs_worst_pct: f64,
    /// Its numerical uncertainty (pp).
    pub uncertainty_pp: f64,
    /// ISO 6336 rating with the model's dynamic factor: `Some(pass)`, or
    /// `None` without a `[rating]` section.
    pub passes: Option<bool>,
    /// The rating in words.
    pub rating: String,
    /// The decision sentence of the ratio's recommendation.
    pub decision: String,
}

/// One ratio of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RatioRow {
    /// Target ratio as listed.
    pub ratio: String,
    /// Tooth sets enumerated.
    pub enumerated: usize,
    /// Sets that passed sizing.
    pub feasible: usize,
    /// Sets analysed with the dynamics that gave a candidate.
    pub analysed: usize,
    /// Sets analysed and dropped because the model's response on their
    /// band grows without bound (the ratio report's "Dropped after
    /// analysis").
    #[serde(default)]
    pub unbounded: usize,
    /// Of those, the sets that pass their rating.
    pub passing: usize,
    /// Rank 1, if any set was feasible.
    pub best: Option<BestSet>,
    /// Folder of the ratio's report, relative to `--out`.
    pub folder: String,
    /// The report's files (name, text): written into `folder`.
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub files: Vec<(String, String)>,
}

/// The ratios of `--ratios` as decimal texts (module doc of the flag).
pub fn ratio_list(text: &str) -> Result<Vec<String>> {
    let bad = |why: &str| {
        input_error(format!(
            "invalid --ratios `{text}`: {why}; expected A:B:STEP (plain decimals, e.g. \
             2.0:8.0:0.05) or a comma list (2.57,3.1)"
        ))
    };
    let check = |t: &str| -> Result<String> {
        let t = t.trim();
        let r = Rational::parse_decimal("ratio", t)
            .map_err(|_| bad(&format!("`{t}` is not a decimal")))?;
        if r.num == 0 {
            return Err(bad("ratios must be > 0"));
        }
        Ok(t.to_string())
    };
    let list: Vec<String> = if let Some((a, rest)) = text.split_once(':') {
        let (b, step) = rest
            .split_once(':')
            .ok_or_else(|| bad("a range needs a STEP"))?;
        let parts = [a.trim(), b.trim(), step.trim()];
        let decimals = |t: &str| t.split_once('.').map_or(0, |(_, f)| f.len());
        let d = parts.iter().map(|t| decimals(t)).max().unwrap_or(0);
        if d > 9
            || parts
                .iter()
                .any(|t| !t.chars().all(|c| c.is_ascii_digit() || c == '.'))
        {
            return Err(bad("plain decimals with at most 9 decimals are expected"));
        }
        let scaled = |t: &str| -> Result<u64> {
            let (i, f) = t.split_once('.').unwrap_or((t, ""));
            let digits = format!("{i}{f:0<d$}");
            digits
                .parse::<u64>()
                .ok()
                .filter(|v| *v < 1u64 << 53)
                .ok_or_else(|| bad(&format!("`{t}` is out of range")))
        };
        let (a, b, step) = (scaled(parts[0])?, scaled(parts[1])?, scaled(parts[2])?);
        if step == 0 {
            return Err(bad("STEP must be > 0"));
        }
        if b < a {
            return Err(bad("B must be >= A"));
        }
        let n = (b - a) / step + 1;
        if n as usize > MAX_RATIOS {
            return Err(bad(&format!("{n} ratios (at most {MAX_RATIOS})")));
        }
        let unit = 10u64.pow(d as u32);
        (0..n)
            .map(|k| {
                let v = a + k * step;
                if d == 0 {
                    check(&v.to_string())
                } else {
                    check(&format!("{}.{:0d$}", v / unit, v % unit))
                }
            })
            .collect::<Result<_>>()?
    } else {
        text.split(',').map(check).collect::<Result<_>>()?
    };
    if list.is_empty() {
        return Err(bad("no ratio"));
    }
    if list.len() > MAX_RATIOS {
        return Err(bad(&format!(
            "{} ratios (at most {MAX_RATIOS})",
            list.len()
        )));
    }
    let mut seen = std::collections::HashSet::new();
    if let Some(dup) = list.iter().find(|r| !seen.insert(r.as_str())) {
        return Err(bad(&format!("ratio {dup} is listed twice")));
    }
    Ok(list)
}

/// The catalogue row of one ratio's recommendation (with its report files).
fn row(ratio: &str, rec: &Recommendation, files: Vec<(String, String)>) -> RatioRow {
    let best = rec.candidates.first().map(|c| BestSet {
        teeth: c.teeth,
        ratio: c.ratio,
        module_mm: c.module_mm,
        face_width_mm: c.face_width_mm,
        mass_kg: c.mass_kg,
        vibration_mm_s: c.vibration_m_s * 1e3,
        phasing_range: c.phasing_range,
        phasing_matters: c.phasing_matters,
        mounting_angle_deg: c.mounting_angle_deg,
        reduction_vs_worst_pct: c.reduction_vs_worst_pct,
        uncertainty_pp: c.uncertainty_pp,
        passes: c.rating.as_ref().map(|r| r.pass),
        rating: rating_words(c),
        decision: c.decision.clone(),
    });
    RatioRow {
        ratio: ratio.to_string(),
        enumerated: rec.enumerated,
        feasible: rec.feasible,
        analysed: rec.candidates.len(),
        unbounded: rec.unbounded.len(),
        passing: rec
            .candidates
            .iter()
            .filter(|c| c.rating.as_ref().is_none_or(|r| r.pass))
            .count(),
        best,
        folder: format!("ratio-{ratio}"),
        files,
    }
}

/// Run `gearopt study`.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    // Evaluations asked for twice in the run are integrated once.
    let _memo = gearopt::design::memo::MemoScope::start();
    let base = a.p.base()?;
    let ratios = ratio_list(&a.ratios)?;
    let settings: Vec<RecommendSettings> = ratios
        .iter()
        .map(|r| Ok(a.p.settings(a.filters.settings(r)?)))
        .collect::<Result<_>>()?;
    let train = gearopt::model::build::train_from_design(&base)?;
    let sim = gearopt::model::build::settings_from(&base.numerics);
    let analysed = a.p.analysed();
    let per_ratio =
        gearopt::design::recommend::analysis_work(&base, &train, &sim, threads(), analysed)?;
    let mut work = gearopt::analysis::budget::Work::default();
    for s in &settings {
        work = work.then(enumerate_work(&s.enumerate, true)?.then(per_ratio));
    }
    // Work items: the ratios. Before the sizing their sets are unknown, so
    // every ratio is costed as its analysed sets of the base design.
    let costs = vec![per_ratio.steps as f64; ratios.len()];
    let (work, share) = super::shard::work_share(&a.shard, &costs, work)?;
    if a.dry_run.on {
        return print_dry_run("study", &work, &a.budget, a.json.on);
    }
    a.budget.check(
        &work,
        &format!(
            "study of {} ratios (--ratios {}), each a recommend with --pool {} --references {}{share}",
            ratios.len(),
            a.ratios,
            a.p.pool,
            a.p.references
        ),
        threads(),
    )?;
    super::output::check_dir("--out", &a.out)?;
    let mine = super::shard::share(&a.shard, ratios.len(), &costs)?;
    let pb = progress_bar(mine.len() as u64, quiet, "study (ratios)");
    let command = command_line();
    let study = Study {
        command: "study",
        dir: &a.out,
        items: ratios.len(),
        costs,
        min_chunk: 1,
        json: a.json.on,
    };
    let outcome = super::shard::run(&a.shard, study, quiet, |r| {
        r.map(|i| {
            let ratio = &ratios[i];
            let prepared = Prepared::new(&base, &settings[i])?;
            let first = prepared.analyse(0..prepared.chosen_teeth().len(), &|_| {})?;
            let rec = prepared.finish(first, &|_| {})?;
            let words = a.filters.words(ratio);
            // The footer's command line is the study's, which a shard does
            // not know (its `--out` is the merge's): filled in when written.
            let meta = ReportMeta {
                ratio,
                filters: &words,
                top: a.p.top as usize,
                command: COMMAND_TOKEN,
                stem: "recommendation",
            };
            let files = recommendation_report(&base, &rec, meta, &|_| {})?
                .into_iter()
                .map(|f| (f.name, f.text))
                .collect();
            pb.inc(1);
            Ok(row(ratio, &rec, files))
        })
        .collect()
    })?;
    pb.finish_and_clear();
    let rows = match outcome {
        Outcome::All(rows) => rows,
        Outcome::Part => return Ok(()),
    };
    for r in &rows {
        let dir = a.out.join(&r.folder);
        super::output::check_dir("--out", &dir)?;
        for (name, text) in &r.files {
            write_file(&dir.join(name), &text.replace(COMMAND_TOKEN, &command))?;
        }
    }
    write_file(&a.out.join("study.csv"), &csv(&rows))?;
    write_file(&a.out.join("study.svg"), &figure(&base, &rows)?)?;
    write_file(
        &a.out.join("study.md"),
        &catalogue(&base, &a, &ratios, &rows, &command),
    )?;
    if a.json.on {
        #[derive(Serialize)]
        struct Out<'a> {
            base_design: &'a str,
            ratios: Vec<RatioRow>,
        }
        // The report files are on disk, not in the JSON.
        let ratios = rows
            .iter()
            .map(|r| RatioRow {
                files: Vec::new(),
                ..r.clone()
            })
            .collect();
        return print_json(&Out {
            base_design: &base.name,
            ratios,
        });
    }
    outln!(
        "Study of {} ratios on {} (catalogue {})",
        rows.len(),
        base.name,
        a.out.join("study.md").display()
    )?;
    outln!(
        "  {:>8} {:>6} {:>14} {:>9} {:>8} {:>10} {:>10}  {}",
        "ratio",
        "sets",
        "best teeth",
        "modules",
        "mass kg",
        "vib. mm/s",
        "phasing",
        "ISO 6336"
    )?;
    for r in &rows {
        match &r.best {
            Some(b) => outln!(
                "  {:>8} {:>6} {:>14} {:>9} {:>8} {:>10} {:>10}  {}",
                r.ratio,
                r.enumerated,
                teeth(b.teeth),
                format!("{}/{}", b.module_mm[0], b.module_mm[1]),
                num(b.mass_kg),
                num(b.vibration_mm_s),
                verdict_short(b),
                b.rating
            )?,
            None => outln!("  {:>8} {:>6} {}", r.ratio, r.enumerated, no_set(r))?,
        }
    }
    Ok(())
}

/// Why a ratio has no rank 1.
fn no_set(r: &RatioRow) -> String {
    if r.unbounded > 0 {
        format!(
            "no set with a bounded response ({} dropped after analysis, see its report)",
            r.unbounded
        )
    } else {
        "no feasible set".into()
    }
}

fn teeth(t: [u32; 4]) -> String {
    format!("{}/{}/{}/{}", t[0], t[1], t[2], t[3])
}

fn verdict_short(b: &BestSet) -> String {
    match (b.phasing_matters, b.mounting_angle_deg) {
        (true, Some(deg)) => format!("{} deg", num(deg)),
        (true, None) => "matters".into(),
        (false, _) => "any".into(),
    }
}

/// The catalogue as CSV, one row per ratio.
fn csv(rows: &[RatioRow]) -> String {
    let mut s = String::from(
        "ratio,enumerated,feasible,analysed,passing,z1,z2,z3,z4,exact_ratio,module1_mm,module2_mm,\
         face_width1_mm,face_width2_mm,mass_kg,vibration_mm_s,phasing_range,phasing_matters,\
         mounting_angle_deg,reduction_vs_worst_pct,uncertainty_pp,iso6336_pass,unbounded\n",
    );
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{}",
            r.ratio, r.enumerated, r.feasible, r.analysed, r.passing
        );
        match &r.best {
            Some(b) => {
                let _ = write!(
                    s,
                    ",{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    b.teeth[0],
                    b.teeth[1],
                    b.teeth[2],
                    b.teeth[3],
                    b.ratio,
                    b.module_mm[0],
                    b.module_mm[1],
                    b.face_width_mm[0],
                    b.face_width_mm[1],
                    b.mass_kg,
                    b.vibration_mm_s,
                    b.phasing_range,
                    b.phasing_matters,
                    b.mounting_angle_deg
                        .map(|v| v.to_string())
                        .unwrap_or_default(),
                    b.reduction_vs_worst_pct,
                    b.uncertainty_pp,
                    b.passes.map(|p| p.to_string()).unwrap_or_default()
                );
            }
            None => s.push_str(",,,,,,,,,,,,,,,,,"),
        }
        let _ = writeln!(s, ",{}", r.unbounded);
    }
    s
}

/// Best vibration and its mass against the ratio: two panels.
fn figure(base: &Design, rows: &[RatioRow]) -> Result<String> {
    let value = |r: &RatioRow| r.ratio.parse::<f64>().unwrap_or(f64::NAN);
    let pick = |pass: bool, f: &dyn Fn(&BestSet) -> f64| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| r.best.as_ref().map(|b| (r, b)))
            .filter(|(_, b)| b.passes.is_none_or(|p| p) == pass)
            .map(|(r, b)| (value(r), f(b)))
            .collect()
    };
    let series = |f: &dyn Fn(&BestSet) -> f64| {
        let mut v = vec![Series::new(
            "rank 1 (passes its rating)",
            pick(true, f),
            Style::Line,
        )];
        let failing = pick(false, f);
        if !failing.is_empty() {
            v.push(Series::new(
                "rank 1 (fails its rating)",
                failing,
                Style::Points,
            ));
        }
        v
    };
    let svg = panels(
        &[
            (
                Axes::new(
                    format!("{}: best tooth set per ratio", base.name),
                    "ratio I",
                    "weighted RMS mesh velocity (mm/s)",
                ),
                series(&|b| b.vibration_mm_s),
            ),
            (
                Axes::new("", "ratio I", "gear mass (kg)"),
                series(&|b| b.mass_kg),
            ),
        ],
        (900, 700),
    )?;
    Ok(svg)
}

/// The catalogue report: decision first, then the table, the figure and
/// the inputs.
fn catalogue(
    base: &Design,
    a: &Args,
    ratios: &[String],
    rows: &[RatioRow],
    command: &str,
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Ratio study: {} ratios from {} to {}\n",
        ratios.len(),
        ratios.first().map_or("", String::as_str),
        ratios.last().map_or("", String::as_str)
    );
    let passing: Vec<(&RatioRow, &BestSet)> = rows
        .iter()
        .filter_map(|r| r.best.as_ref().map(|b| (r, b)))
        .filter(|(_, b)| b.passes.is_none_or(|p| p))
        .collect();
    let quietest = passing
        .iter()
        .min_by(|x, y| x.1.vibration_mm_s.total_cmp(&y.1.vibration_mm_s));
    let lightest = passing
        .iter()
        .min_by(|x, y| x.1.mass_kg.total_cmp(&y.1.mass_kg));
    let _ = writeln!(md, "## Decision\n");
    match (quietest, lightest) {
        (Some((rq, q)), Some((rl, l))) => {
            let phasing = |b: &BestSet| match (b.phasing_matters, b.mounting_angle_deg) {
                (true, Some(deg)) => format!(
                    "phasing matters: mount gear 3 at {} deg ({:.2} +/- {:.2} % below the worst)",
                    num(deg),
                    b.reduction_vs_worst_pct,
                    b.uncertainty_pp
                ),
                (true, None) => "phasing matters".into(),
                (false, _) => "phasing does not matter: any mounting".into(),
            };
            let _ = writeln!(
                md,
                "Quietest: ratio {}, teeth {} (modules {} / {} mm, {} kg), {} mm/s; {}. \
                 Lightest: ratio {}, teeth {}, {} kg at {} mm/s. {} of {} ratios have a rank-1 \
                 set that passes its ISO 6336 rating with the model's dynamic factor.\n",
                rq.ratio,
                teeth(q.teeth),
                q.module_mm[0],
                q.module_mm[1],
                num(q.mass_kg),
                num(q.vibration_mm_s),
                phasing(q),
                rl.ratio,
                teeth(l.teeth),
                num(l.mass_kg),
                num(l.vibration_mm_s),
                passing.len(),
                rows.len()
            );
        }
        _ => {
            let _ = writeln!(
                md,
                "No ratio has a rank-1 set that passes its rating within the limits: widen the \
                 limits or the enumeration filters.\n"
            );
        }
    }
    let _ = writeln!(
        md,
        "## Catalogue\n\nRank 1 of each ratio's recommendation (its report is linked). \
         Vibration: RMS velocity at the mounting a reviewer would use.\n"
    );
    let _ = writeln!(
        md,
        "| ratio | sets | rank 1 teeth | modules (mm) | face widths (mm) | mass (kg) | weighted RMS mesh velocity (mm/s) | Phi_2 | phasing | ISO 6336 | report |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let link = format!("[{0}/recommendation.md]({0}/recommendation.md)", r.folder);
        match &r.best {
            Some(b) => {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} / {} | {} / {} | {} | {} | {} | {} | {} | {} |",
                    r.ratio,
                    r.enumerated,
                    teeth(b.teeth),
                    b.module_mm[0],
                    b.module_mm[1],
                    num(b.face_width_mm[0]),
                    num(b.face_width_mm[1]),
                    num(b.mass_kg),
                    num(b.vibration_mm_s),
                    num(b.phasing_range),
                    if b.phasing_matters {
                        format!(
                            "matters: {} ({:.2} +/- {:.2} %)",
                            b.mounting_angle_deg
                                .map(|d| format!("{} deg", num(d)))
                                .unwrap_or_else(|| "-".into()),
                            b.reduction_vs_worst_pct,
                            b.uncertainty_pp
                        )
                    } else {
                        "does not matter".into()
                    },
                    b.rating,
                    link
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | | | | | | | | {} |",
                    r.ratio,
                    r.enumerated,
                    no_set(r),
                    link
                );
            }
        }
    }
    let _ = writeln!(
        md,
        "\n![Best vibration and mass against the ratio](study.svg)\n"
    );
    let _ = writeln!(
        md,
        "## Inputs\n\n- Base design: {} (torque, speed band, material, limits and numerics as in \
         each ratio's report).\n- Enumeration per ratio: {}.\n- Analysed per ratio: the {} \
         lightest sets where the gcd rule says phasing matters and {} phasing-free references \
         (as `recommend --pool {} --references {}`).\n",
        gearopt::report::md_text(&base.name),
        a.filters.words("R"),
        a.p.pool,
        a.p.references,
        a.p.pool,
        a.p.references
    );
    let _ = writeln!(
        md,
        "---\n\nGenerated by gearopt {} with `{command}`.",
        env!("CARGO_PKG_VERSION")
    );
    md
}

#[cfg(test)]
mod tests {
    use super::{RatioRow, csv, no_set, ratio_list};

    #[test]
    fn ratio_ranges_are_exact_decimals() {
        assert_eq!(
            ratio_list("2.0:2.2:0.05").unwrap(),
            ["2.00", "2.05", "2.10", "2.15", "2.20"]
        );
        assert_eq!(ratio_list("3:5:1").unwrap(), ["3", "4", "5"]);
        assert_eq!(ratio_list("2.57, 3.1").unwrap(), ["2.57", "3.1"]);
        for bad in [
            "2:1:0.1",
            "2:3:0",
            "2:3",
            "x",
            "2.5,2.5",
            "1e1:2e1:1",
            "0:1:1",
        ] {
            assert!(ratio_list(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_ratio_whose_sets_are_all_unbounded_says_so() {
        let mut r = RatioRow {
            ratio: "2.57".into(),
            enumerated: 10,
            feasible: 3,
            analysed: 0,
            unbounded: 3,
            passing: 0,
            best: None,
            folder: "ratio-2.57".into(),
            files: Vec::new(),
        };
        assert_eq!(
            no_set(&r),
            "no set with a bounded response (3 dropped after analysis, see its report)"
        );
        let text = csv(std::slice::from_ref(&r));
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].ends_with(",iso6336_pass,unbounded"));
        assert_eq!(lines[1], "2.57,10,3,0,0,,,,,,,,,,,,,,,,,,3");
        assert_eq!(
            lines[0].split(',').count(),
            lines[1].split(',').count(),
            "{text}"
        );
        r.unbounded = 0;
        assert_eq!(no_set(&r), "no feasible set");
    }
}

//! [`recommend`]: tooth sets for a target ratio, sized, their phasing
//! searched with the dynamic model, ranked (`gearopt recommend`).

use std::path::PathBuf;

use serde::Serialize;

use super::{Design, ProgressFn};
use crate::design::enumerate::{EnumerateSettings, Rational};
use crate::design::recommend::{
    Candidate, Dropped, Prepared, RecommendSettings, Recommendation, Selection,
};
use crate::error::{Error, Result};
use crate::report::recommendation::{ReportMeta, recommendation_report};

/// What [`recommend`] runs (a request: `Default` plus struct update; the
/// defaults are `gearopt recommend`'s).
#[derive(Clone)]
pub struct RecommendSpec {
    /// Base design (physical) supplying material, torque, speed band,
    /// limits, mesh and shaft data; `None`: the built-in e-axle
    /// (designs/e-axle.toml).
    pub base: Option<Design>,
    /// Accept a base design with implausible values (likely unit slips);
    /// by default it is refused.
    pub allow_implausible: bool,
    /// Target overall ratio I = (z2/z1)(z4/z3), a decimal (kept exact),
    /// e.g. `"9.03"`.
    pub ratio: String,
    /// Relative tolerance on the ratio, a decimal in [0, 1).
    pub tolerance: String,
    /// Tooth-count bounds (min, max) for every gear.
    pub teeth: (u32, u32),
    /// Bounds (min, max) of each stage ratio.
    pub stage_ratio: (f64, f64),
    /// Accept undercut pinions as cut instead of curing them by profile
    /// shift.
    pub allow_undercut: bool,
    /// Minimum transverse contact ratio of each stage.
    pub min_contact_ratio: f64,
    /// Feasible sets with Phi_2 at or above the threshold (lightest first)
    /// analysed with the dynamic model and the phasing search.
    pub pool: usize,
    /// Phasing-free reference sets analysed too.
    pub references: usize,
    /// Candidates with a full section in the report.
    pub top: usize,
    /// Write the Markdown report (figures beside it) here; `None`: no
    /// report.
    pub out: Option<PathBuf>,
    /// The command line in the report's footer; `None`: "library call".
    pub command: Option<String>,
    /// Called as simulations finish (from worker threads).
    pub progress: Option<ProgressFn>,
}

impl Default for RecommendSpec {
    fn default() -> Self {
        RecommendSpec {
            base: None,
            allow_implausible: false,
            ratio: String::new(),
            tolerance: "0.01".into(),
            teeth: (17, 150),
            stage_ratio: (1.0, 7.0),
            allow_undercut: false,
            min_contact_ratio: 1.2,
            pool: 12,
            references: 3,
            top: 3,
            out: None,
            command: None,
            progress: None,
        }
    }
}

impl std::fmt::Debug for RecommendSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecommendSpec")
            .field("base", &self.base.as_ref().map(|d| &d.spec().name))
            .field("ratio", &self.ratio)
            .field("tolerance", &self.tolerance)
            .field("teeth", &self.teeth)
            .field("stage_ratio", &self.stage_ratio)
            .field("pool", &self.pool)
            .field("references", &self.references)
            .field("out", &self.out)
            .finish_non_exhaustive()
    }
}

/// The recommendation, as `gearopt recommend --json` prints it.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct RecommendReport {
    /// The base design's name.
    pub base_design: String,
    /// Tooth sets enumerated.
    pub enumerated: usize,
    /// Sets sized exactly.
    pub sized: usize,
    /// Sets that passed sizing.
    pub feasible: usize,
    /// Sets dropped in sizing.
    pub dropped: usize,
    /// The selections of sets analysed.
    pub selections: Vec<Selection>,
    /// Candidates in rank order.
    pub candidates: Vec<Candidate>,
    /// Analysed sets dropped for an unbounded response (`teeth`, `reason`).
    pub unbounded: Vec<Dropped>,
    /// The files written (with [`RecommendSpec::out`]), the Markdown last.
    #[serde(skip)]
    pub files: Vec<PathBuf>,
}

impl RecommendReport {
    /// The report of `rec` on the base design `base_design`.
    pub fn new(base_design: &str, rec: Recommendation) -> RecommendReport {
        RecommendReport {
            base_design: base_design.to_string(),
            enumerated: rec.enumerated,
            sized: rec.sized,
            feasible: rec.feasible,
            dropped: rec.dropped_count,
            selections: rec.selections,
            candidates: rec.candidates,
            unbounded: rec.unbounded,
            files: Vec::new(),
        }
    }
}

/// The enumeration filters in words, for reports: the target `ratio` and
/// `tolerance` as typed, `teeth` and `stage_ratio` as `MIN:MAX`.
pub fn filters_words(
    ratio: &str,
    tolerance: &str,
    teeth: &str,
    stage_ratio: &str,
    allow_undercut: bool,
    min_contact_ratio: f64,
) -> String {
    format!(
        "ratio {} +/- {} (relative), teeth {}, stage ratios {}, undercut {}, contact ratio >= {}",
        ratio,
        tolerance,
        teeth.replace(':', ".."),
        stage_ratio.replace(':', ".."),
        if allow_undercut {
            "allowed"
        } else {
            "cured by profile shift"
        },
        min_contact_ratio
    )
}

/// Recommend tooth sets and their phasing for `spec.ratio` on the base
/// design (`gearopt recommend`, docs/advice.md): enumerate, size within
/// the limits, analyse the lightest with the dynamic model, rank; with
/// `spec.out` the Markdown report too.
///
/// ```
/// let r = gearopt::recommend(&gearopt::RecommendSpec {
///     ratio: "4".into(), teeth: (18, 40), pool: 1, references: 0, ..Default::default()
/// })?;
/// assert!(r.enumerated > 0);
/// assert!(r.candidates.len() <= 1);
/// # Ok::<(), gearopt::Error>(())
/// ```
///
/// # Errors
/// Settings out of range (naming the field: `ratio`, `tolerance`, `teeth`,
/// `stage_ratio`, `min_contact_ratio`, `pool`), a dimensionless or
/// implausible base design, a report that cannot be written.
pub fn recommend(spec: &RecommendSpec) -> Result<RecommendReport> {
    let _memo = crate::design::memo::MemoScope::start();
    let base = match &spec.base {
        Some(d) => d.clone(),
        None => Design::from_builtin(crate::input::BUILTIN_E_AXLE, "<built-in e-axle>")?,
    };
    if !spec.allow_implausible && !base.warnings().is_empty() {
        let list: Vec<String> = base.warnings().iter().map(|f| f.to_string()).collect();
        return Err(Error::invalid(
            "base",
            format!("{}: {}", base.spec().name, list.join("; ")),
            "a plausible base design (fix the value or its unit, or set allow_implausible)",
        ));
    }
    let decimal = |field: &str, text: &str| {
        Rational::parse_decimal(field, text).map_err(|_| {
            Error::invalid(
                field,
                format!("`{text}`"),
                "a decimal such as 2.57 (at most 15 significant digits)",
            )
        })
    };
    let mut e = EnumerateSettings::new(decimal("ratio", &spec.ratio)?);
    e.tolerance = decimal("tolerance", &spec.tolerance)?;
    e.teeth = spec.teeth;
    e.stage_ratio = spec.stage_ratio;
    e.allow_undercut = spec.allow_undercut;
    e.min_contact_ratio = spec.min_contact_ratio;
    e.check()?;
    if spec.pool == 0 || spec.pool > 1000 {
        return Err(Error::invalid("pool", spec.pool, "1 to 1000 sets"));
    }
    if spec.references > 1000 {
        return Err(Error::invalid(
            "references",
            spec.references,
            "0 to 1000 sets",
        ));
    }
    if spec.top == 0 || spec.top > 100 {
        return Err(Error::invalid("top", spec.top, "1 to 100 candidates"));
    }
    let out = match &spec.out {
        Some(out) => Some(super::jobs::md_target(out)?),
        None => None,
    };
    let settings = RecommendSettings {
        enumerate: e,
        pool: spec.pool,
        references: spec.references,
    };
    let progress = |n: u64| {
        if let Some(p) = &spec.progress {
            p(n)
        }
    };
    let prepared = Prepared::new(base.spec(), &settings)?;
    let first = prepared.analyse(0..prepared.chosen_teeth().len(), &progress)?;
    let rec = prepared.finish(first, &progress)?;
    let mut files = Vec::new();
    if let Some((dir, stem)) = &out {
        let words = filters_words(
            &spec.ratio,
            &spec.tolerance,
            &format!("{}:{}", spec.teeth.0, spec.teeth.1),
            &format!("{}:{}", spec.stage_ratio.0, spec.stage_ratio.1),
            spec.allow_undercut,
            spec.min_contact_ratio,
        );
        let meta = ReportMeta {
            ratio: &spec.ratio,
            filters: &words,
            top: spec.top,
            command: spec.command.as_deref().unwrap_or("library call"),
            stem,
        };
        for f in recommendation_report(base.spec(), &rec, meta, &progress)? {
            let path = dir.join(&f.name);
            super::jobs::write_atomic(&path, f.text.as_bytes())?;
            files.push(path);
        }
    }
    let mut report = RecommendReport::new(&base.spec().name, rec);
    report.files = files;
    Ok(report)
}

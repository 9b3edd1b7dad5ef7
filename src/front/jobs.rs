//! The front door's other jobs: the mesh stiffness (`gearopt stiffness`),
//! the loaded transmission error (`gearopt te`) and the design review
//! (`gearopt report`).

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{Design, ProgressFn};
use crate::design::check::CheckReport;
use crate::design::te::{TeReport, TeSettings, loaded_te};
use crate::error::{Error, Result};
use crate::input::{DesignForm, StiffnessSpec};
use crate::model::build::{HelixReport, StageReport, design_laws, physical_stages};
use crate::report::output_file::OutputFile;
use crate::report::review::{design_review_with_check, unbounded_review};
use crate::settings::SimSettings;
use crate::stiffness::FourierShape;
use crate::stiffness::fourier::rectangular_samples;

/// Mean, min and max mesh stiffness, N/m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[non_exhaustive]
pub struct StiffnessRange {
    /// Mean over a mesh cycle, N/m.
    pub mean: f64,
    /// Least, N/m.
    pub min: f64,
    /// Largest, N/m.
    pub max: f64,
}

/// The mesh stiffness of one stage, as `gearopt stiffness --json` prints
/// it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct StageStiffness {
    /// Stage, 1 or 2.
    pub stage: u8,
    /// Pinion and wheel teeth.
    pub teeth: [u32; 2],
    /// Transverse contact ratio eps_alpha (NaN: not given).
    pub contact_ratio: f64,
    /// Helix angle at the reference circle, degrees (0: spur); `None` for
    /// dimensionless designs.
    pub helix_angle_deg: Option<f64>,
    /// Overlap ratio eps_beta; `None` for dimensionless designs.
    pub eps_beta: Option<f64>,
    /// Total contact ratio eps_gamma = eps_alpha + eps_beta; `None` for
    /// dimensionless designs.
    pub eps_gamma: Option<f64>,
    /// Helical geometry and forces at the design torque; `None` for
    /// dimensionless designs.
    pub helix: Option<HelixReport>,
    /// Slices across the face width of the stage's contact law (`[mesh]
    /// slices`, automatic by default); `None` for dimensionless designs.
    pub slices: Option<usize>,
    /// `potential-energy`, `rectangular` or `fourier`: the shape the
    /// integrator sees.
    pub shape: &'static str,
    /// Potential-energy curve (N/m); `None` for dimensionless designs.
    pub mesh_stiffness: Option<StiffnessRange>,
    /// Single-pair stiffness at the pitch point, N/m.
    pub single_pair_at_pitch: Option<f64>,
    /// ISO 6336-1 c_gamma_alpha times face width (N/m); `None` for
    /// dimensionless designs.
    pub iso6336_c_gamma_alpha: Option<f64>,
    /// ISO 6336-1 c_gamma_alpha, N/(mm um).
    pub iso6336_c_gamma_alpha_n_per_mm_um: Option<f64>,
    /// (PE mean - ISO) / ISO.
    pub pe_vs_iso_relative_difference: Option<f64>,
    /// Terms S of the Fourier series.
    pub harmonics: usize,
    /// The S-term series the integrator sees (relative to the mean).
    pub fourier: FourierShape,
    /// RMS of the S-term series minus the exact shape, relative to the
    /// mean.
    pub fourier_rms_error: f64,
    /// What the potential-energy method warns of.
    pub warnings: Vec<String>,
    /// The exact shape over one mesh cycle, relative to the mean (sample j
    /// at psi = j / len).
    #[serde(skip)]
    pub exact: Vec<f64>,
    /// Mean mesh stiffness, N/m (physical designs).
    #[serde(skip)]
    pub mean_n_per_m: Option<f64>,
}

/// The mesh stiffness of both stages ([`Design::stiffness`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct StiffnessReport {
    /// Design name.
    pub design: String,
    /// Stage 1 and stage 2.
    pub stages: Vec<StageStiffness>,
}

impl StiffnessReport {
    /// The columns of [`StiffnessReport::curve_rows`] (the header of
    /// `gearopt stiffness --csv`): stage, psi (mesh cycles), the exact and
    /// the Fourier shape relative to the mean, the same in N/m.
    pub const CURVE_COLUMNS: [&'static str; 6] = [
        "stage",
        "psi",
        "g_exact",
        "g_fourier",
        "k_exact_n_per_m",
        "k_fourier_n_per_m",
    ];

    /// The curve over one mesh cycle, a row per sample and stage, in the
    /// order of [`StiffnessReport::CURVE_COLUMNS`] (the CSV of `gearopt
    /// stiffness --csv`; NaN stiffness for a dimensionless design).
    pub fn curve_rows(&self) -> Vec<[f64; 6]> {
        let mut rows = Vec::new();
        for o in &self.stages {
            let m = o.mean_n_per_m.unwrap_or(f64::NAN);
            let k = o.exact.len();
            for (j, g) in o.exact.iter().enumerate() {
                let psi = j as f64 / k as f64;
                let fit = o.fourier.eval(psi);
                rows.push([o.stage as f64, psi, *g, fit, g * m, fit * m]);
            }
        }
        rows
    }
}

fn shape_name(spec: &StiffnessSpec) -> &'static str {
    match spec {
        StiffnessSpec::Rectangular { .. } => "rectangular",
        StiffnessSpec::Fourier { .. } => "fourier",
        StiffnessSpec::PotentialEnergy { .. } => "potential-energy",
    }
}

/// How a design review ends: the check (as `gearopt check --json`), or the
/// decision and the divergence when the band holds an unbounded response.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
#[non_exhaustive]
pub enum ReviewOutcome {
    /// The check of the design.
    Check {
        /// As `gearopt check --json`.
        check: Box<CheckReport>,
    },
    /// The band holds an unbounded response.
    Unbounded {
        /// The decision.
        decision: String,
        /// The divergence and its confirmation.
        unbounded: crate::error::Unbounded,
    },
}

impl ReviewOutcome {
    /// The decision the review leads with.
    pub fn decision(&self) -> &str {
        match self {
            ReviewOutcome::Check { check } => &check.decision,
            ReviewOutcome::Unbounded { decision, .. } => decision,
        }
    }
}

/// What [`Design::review`] writes (a request: `Default` plus struct
/// update).
#[derive(Clone, Default)]
pub struct ReviewSpec {
    /// File stem of the report and its figures; `""`: `review`.
    pub stem: String,
    /// The command line in the footer; `None`: "library call".
    pub command: Option<String>,
    /// Integration settings; `None`: the design's `[numerics]`.
    pub settings: Option<SimSettings>,
    /// Called as simulations finish (from worker threads).
    pub progress: Option<ProgressFn>,
}

/// A design review in memory: its files (figures, then the Markdown last)
/// and what it rests on.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Review {
    /// The figures, then the Markdown report.
    pub files: Vec<OutputFile>,
    /// The check, or the unbounded response.
    pub outcome: ReviewOutcome,
}

/// What [`Design::report`] writes: the Markdown file, its figures beside
/// it (a request: `Default` plus struct update).
#[derive(Clone, Default)]
pub struct ReportSpec {
    /// The Markdown report (a path ending in `.md`).
    pub out: PathBuf,
    /// The command line in the footer; `None`: "library call".
    pub command: Option<String>,
    /// Integration settings; `None`: the design's `[numerics]`.
    pub settings: Option<SimSettings>,
    /// Called as simulations finish (from worker threads).
    pub progress: Option<ProgressFn>,
}

/// A written review, as `gearopt report --json` prints it.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct WrittenReport {
    /// The Markdown file written.
    pub report: String,
    /// The files written into its folder (figures, then the Markdown).
    pub files: Vec<String>,
    /// The check, or the unbounded response.
    #[serde(flatten)]
    pub outcome: ReviewOutcome,
}

impl Review {
    /// What [`Design::report`] returns once the files are written as
    /// `report` (the Markdown file's path as shown).
    pub fn written(self, report: String) -> WrittenReport {
        WrittenReport {
            report,
            files: self.files.iter().map(|f| f.name.clone()).collect(),
            outcome: self.outcome,
        }
    }
}

impl Design {
    /// The mesh stiffness of both stages (`gearopt stiffness`): the
    /// potential-energy curve, ISO 6336-1 beside it, the Fourier series the
    /// integrator sees.
    ///
    /// ```
    /// let d = gearopt::Design::load("designs/spur-reducer.toml")?;
    /// let k = d.stiffness()?;
    /// let iso = k.stages[0].iso6336_c_gamma_alpha.unwrap();
    /// assert!((k.stages[0].mesh_stiffness.unwrap().mean / iso - 1.0).abs() < 0.5);
    /// assert_eq!(k.curve_rows().len(), 2 * 720);
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// A geometry the potential-energy method refuses;
    /// `shape = potential-energy` on a dimensionless design.
    pub fn stiffness(&self) -> Result<StiffnessReport> {
        let design = &self.spec;
        let (spec, stages): (&StiffnessSpec, Option<[StageReport; 2]>) = match &design.form {
            DesignForm::Dimensionless(d) => (&d.stiffness, None),
            DesignForm::Physical(p) => (&p.stiffness, Some(physical_stages(design.teeth, p)?)),
        };
        let laws = match (&design.form, &stages) {
            (DesignForm::Physical(p), Some(st)) => Some(design_laws(design.teeth, p, st)?),
            _ => None,
        };
        let n = 720;
        let mut outs = Vec::new();
        for s in 0..2 {
            let shape = self.train.shapes[s].clone();
            let st = stages.as_ref().map(|v| &v[s]);
            let (eps, exact) = match (spec, st) {
                (_, Some(r)) if !matches!(spec, StiffnessSpec::Rectangular { .. }) => {
                    let m = r.curve.mean_n_per_m;
                    (
                        r.contact_ratio,
                        r.curve.stiffness_n_per_m.iter().map(|k| k / m).collect(),
                    )
                }
                (
                    StiffnessSpec::Rectangular {
                        contact_ratio,
                        double_to_single,
                        ..
                    },
                    _,
                ) => {
                    let eps = contact_ratio
                        .map(|c| c[s])
                        .or(st.map(|r| r.contact_ratio))
                        .unwrap_or(f64::NAN);
                    (eps, rectangular_samples(eps, double_to_single[s], n)?)
                }
                (StiffnessSpec::Fourier { .. }, None) => {
                    // Explicit series: the series is the shape; no contact
                    // ratio is given.
                    let samples = (0..n).map(|j| shape.eval(j as f64 / n as f64)).collect();
                    (f64::NAN, samples)
                }
                (StiffnessSpec::PotentialEnergy { .. }, None) => {
                    return Err(Error::invalid(
                        "stiffness.shape",
                        "potential-energy",
                        "rectangular or fourier for a dimensionless design (the potential-energy \
                         method needs the physical form)",
                    ));
                }
                _ => unreachable!("physical stages exist for every non-rectangular physical shape"),
            };
            let rms_err = shape.rms_error(&exact);
            outs.push(StageStiffness {
                stage: s as u8 + 1,
                teeth: [design.teeth[2 * s], design.teeth[2 * s + 1]],
                contact_ratio: eps,
                helix_angle_deg: st.map(|r| r.helix.helix_angle_deg),
                eps_beta: st.map(|r| r.helix.eps_beta),
                eps_gamma: st.map(|r| r.helix.eps_gamma),
                helix: st.map(|r| r.helix),
                slices: laws.as_ref().map(|l| l[s].n_slices()),
                shape: shape_name(spec),
                mesh_stiffness: st.map(|r| StiffnessRange {
                    mean: r.curve.mean_n_per_m,
                    min: r.curve.min_n_per_m,
                    max: r.curve.max_n_per_m,
                }),
                single_pair_at_pitch: st.map(|r| r.curve.single_pair_at_pitch_n_per_m),
                iso6336_c_gamma_alpha: st.map(|r| r.iso.mesh_stiffness_n_per_m),
                iso6336_c_gamma_alpha_n_per_mm_um: st.map(|r| r.iso.c_gamma_alpha),
                pe_vs_iso_relative_difference: st
                    .map(|r| r.curve.mean_n_per_m / r.iso.mesh_stiffness_n_per_m - 1.0),
                harmonics: shape.harmonics(),
                fourier: shape,
                fourier_rms_error: rms_err,
                warnings: st.map(|r| r.curve.warnings.clone()).unwrap_or_default(),
                mean_n_per_m: st.map(|r| r.curve.mean_n_per_m),
                exact,
            });
        }
        Ok(StiffnessReport {
            design: design.name.clone(),
            stages: outs,
        })
    }

    /// The loaded transmission error (`gearopt te`): quasi-static TE over a
    /// mesh cycle at the design torque, the Harris map over `s.torques`,
    /// the tip relief search (docs/model.md sections 20-22).
    ///
    /// ```
    /// use gearopt::design::te::TeSettings;
    /// let d = gearopt::Design::load("designs/e-axle.toml")?;
    /// let te = d.loaded_te(&TeSettings::default())?;
    /// assert_eq!(te.stages.len(), 2);
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// A dimensionless design (no gear geometry), torques out of range.
    pub fn loaded_te(&self, s: &TeSettings) -> Result<TeReport> {
        loaded_te(&self.spec, s)
    }

    /// The design review (`gearopt report`) in memory: the phasing check,
    /// its figures and the Markdown report, or the review of an unbounded
    /// response found in the band. See [`Design::report`] to write it.
    ///
    /// ```
    /// let d = gearopt::Design::load("tests/fixtures/load-cases.toml")?;
    /// let r = d.review(&gearopt::ReviewSpec { stem: "fixture".into(), ..Default::default() })?;
    /// let md = r.files.last().unwrap();
    /// assert_eq!(md.name, "fixture.md");
    /// assert!(md.text.contains(r.outcome.decision()));
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`Design::check`], but an unbounded response, which is the
    /// review's finding.
    pub fn review(&self, spec: &ReviewSpec) -> Result<Review> {
        let _memo = crate::design::memo::MemoScope::start();
        let settings = spec.settings.unwrap_or_else(|| self.settings());
        let command = spec.command.as_deref().unwrap_or("library call");
        let stem = if spec.stem.is_empty() {
            "review"
        } else {
            &spec.stem
        };
        let progress = |n: u64| {
            if let Some(p) = &spec.progress {
                p(n)
            }
        };
        let run =
            design_review_with_check(&self.spec, &self.train, &settings, command, stem, &progress);
        match run {
            Ok((files, check)) => Ok(Review {
                files,
                outcome: ReviewOutcome::Check {
                    check: Box::new(check),
                },
            }),
            // A divergence that a finer step repeats is the design's finding.
            Err(e) => match crate::error::Unbounded::from_error(&e) {
                Some(u) => Ok(Review {
                    files: unbounded_review(&self.spec, &self.train, &settings, &u, command, stem)?,
                    outcome: ReviewOutcome::Unbounded {
                        decision: u.decision(),
                        unbounded: u,
                    },
                }),
                None => Err(e),
            },
        }
    }

    /// Write the design review ([`Design::review`]) to `spec.out` (a `.md`
    /// path; its figures beside it, in the same folder, which must exist).
    /// Every file is written atomically (a temporary file renamed), the
    /// figures first and the Markdown last.
    ///
    /// ```
    /// let dir = tempfile::tempdir().unwrap();
    /// let d = gearopt::Design::load("tests/fixtures/load-cases.toml")?;
    /// let out = dir.path().join("review.md");
    /// let r = d.report(&gearopt::ReportSpec { out: out.clone(), ..Default::default() })?;
    /// assert!(out.is_file() && r.files.len() > 1);
    /// println!("{}: {}", r.report, r.outcome.decision());
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// `out` not ending in `.md`, its folder missing, a file that cannot
    /// be written; as [`Design::review`].
    pub fn report(&self, spec: &ReportSpec) -> Result<WrittenReport> {
        let out = &spec.out;
        let (dir, stem) = md_target(out)?;
        let review = self.review(&ReviewSpec {
            stem,
            command: spec.command.clone(),
            settings: spec.settings,
            progress: spec.progress.clone(),
        })?;
        for f in &review.files {
            write_atomic(&dir.join(&f.name), f.text.as_bytes())?;
        }
        Ok(review.written(out.display().to_string()))
    }
}

/// The folder (existing) and file stem of the Markdown report `out` (a
/// path ending in `.md`).
pub(crate) fn md_target(out: &Path) -> Result<(PathBuf, String)> {
    if out.extension().and_then(|e| e.to_str()) != Some("md") {
        return Err(Error::invalid(
            "out",
            out.display(),
            "a Markdown file path ending in .md (its figures are written beside it)",
        ));
    }
    let stem = out
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("report")
        .to_string();
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(Error::invalid(
            "out",
            out.display(),
            format!("a file in an existing folder ({} is none)", dir.display()),
        ));
    }
    Ok((dir, stem))
}

/// Write `bytes` to `path` through a temporary file in its folder renamed
/// over it: a reader sees the old file or the whole new one.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |action: &'static str| {
        let path = path.to_path_buf();
        move |source| Error::Io {
            action,
            path,
            source,
        }
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(io("creating a file beside"))?;
    tmp.write_all(bytes).map_err(io("writing"))?;
    tmp.as_file().sync_all().map_err(io("writing"))?;
    // A report is read by others: the permissions of a new file, not the
    // temporary file's 0600.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(io("writing"))?;
    }
    tmp.persist(path)
        .map_err(|e| io("renaming into")(e.error))?;
    Ok(())
}

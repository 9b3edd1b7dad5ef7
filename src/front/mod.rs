//! The library's front door: a checked design together with its train,
//! and the main jobs as its methods, each returning the typed result that
//! `gearopt ... --json` prints.
//!
//! ```
//! use gearopt::{CheckOptions, Design, SimulateSpec};
//!
//! let design = Design::load("designs/spur-reducer.toml")?;
//! let lighter = design.with("operating.input_torque_nm", "60.0")?; // as --set
//! let check = lighter.check(&CheckOptions::default())?;
//! println!("{}", check.decision);
//! let point = design.simulate(&SimulateSpec { speed_rpm: Some(9000.0), ..Default::default() })?;
//! println!("RMS of q1' = {}", point.rms.to_array()[3]);
//! # assert!(point.rms.to_array()[3] > 0.0);
//! # Ok::<(), gearopt::Error>(())
//! ```
//!
//! A [`Design`] cannot be given a train that disagrees with it: the train
//! is built from the checked design when the design is made, and every
//! change ([`Design::with`], [`Design::load_case`]) makes a new design.

mod jobs;
mod recommend;
mod sweep;

pub use jobs::{
    ReportSpec, Review, ReviewOutcome, ReviewSpec, StageStiffness, StiffnessRange, StiffnessReport,
    WrittenReport,
};
pub use recommend::{RecommendReport, RecommendSpec, filters_words, recommend};
pub use sweep::{
    Column, ColumnValues, MAX_RANGE_VALUES, SweepReport, SweepRow, SweepSpec, range, speed_rpm,
};

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::analysis::Response;
use crate::design::check::CheckReport;
use crate::error::{Error, Result};
use crate::input::{DesignOverride, parse_design_with, read_design_text};
use crate::model::GearTrain;
use crate::model::build::{settings_from, train_from_design};
use crate::plausibility::{Implausible, check_plausible};
use crate::settings::SimSettings;

/// A checked design and the train built from it.
#[derive(Debug, Clone)]
pub struct Design {
    /// The checked design-file contents.
    spec: crate::input::Design,
    /// The text it was read from, its origin (for errors) and the
    /// overrides applied so far, so that [`Design::with`] re-checks the
    /// whole design.
    source: Option<Arc<(String, PathBuf)>>,
    overrides: Vec<DesignOverride>,
    /// The load case this design runs ([`Design::load_case`]), applied
    /// again after [`Design::with`] re-checks the text.
    case: Option<String>,
    /// The train of `spec`.
    train: GearTrain,
    /// Values that are valid but unlikely (unit slips), as data.
    warnings: Vec<Implausible>,
}

impl Design {
    /// The design written in `text` (TOML, the design-file format of
    /// docs/design-file.md), checked, with its train.
    ///
    /// ```
    /// let text = std::fs::read_to_string("designs/paper-40-20.toml").unwrap();
    /// let d = gearopt::Design::from_toml(&text)?;
    /// assert_eq!(d.spec().teeth[1], 40);
    /// let bad = gearopt::Design::from_toml(&text.replace("teeth = [", "teeth = [3, "));
    /// assert!(bad.unwrap_err().to_string().contains("teeth"));
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// What `gearopt check` reports for the same text: a parse error with
    /// its line, a value out of range naming its key and the valid range.
    pub fn from_toml(text: &str) -> Result<Design> {
        Design::from_source(text.to_string(), PathBuf::from("<string>"), Vec::new())
    }

    /// The design file at `path` (a relative `duty_cycle_csv` is read from
    /// its folder).
    ///
    /// ```
    /// let d = gearopt::Design::load("designs/e-axle.toml")?;
    /// assert!(d.warnings().is_empty());
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// A file that cannot be read (naming its path), and as
    /// [`Design::from_toml`].
    pub fn load(path: impl AsRef<Path>) -> Result<Design> {
        let path = path.as_ref();
        let text = read_design_text(path)?;
        Design::from_source(text, path.to_path_buf(), Vec::new())
    }

    /// The design of an already checked design-file contents `spec` (as
    /// [`crate::input::parse_design`] returns them) with its train. Such a
    /// design has no text to apply [`Design::with`] to.
    ///
    /// ```
    /// let text = std::fs::read_to_string("designs/paper-40-20.toml").unwrap();
    /// let spec = gearopt::input::parse_design(&text, "paper-40-20.toml".as_ref())?;
    /// let d = gearopt::Design::from_spec(spec)?;
    /// assert_eq!(d.spec().teeth[1], 40);
    /// assert!(d.with("phi2", "0.1").is_err());
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// A train that cannot be built from `spec` (a geometry the stiffness
    /// model refuses).
    pub fn from_spec(spec: crate::input::Design) -> Result<Design> {
        let train = train_from_design(&spec)?;
        Ok(Design {
            warnings: check_plausible(&spec),
            spec,
            source: None,
            overrides: Vec::new(),
            case: None,
            train,
        })
    }

    /// A built-in design (`text`, named `origin` in errors).
    pub(crate) fn from_builtin(text: &str, origin: &str) -> Result<Design> {
        Design::from_source(text.to_string(), PathBuf::from(origin), Vec::new())
    }

    fn from_source(
        text: String,
        origin: PathBuf,
        overrides: Vec<DesignOverride>,
    ) -> Result<Design> {
        let spec = parse_design_with(&text, &origin, &overrides)?;
        let train = train_from_design(&spec)?;
        let warnings = check_plausible(&spec);
        Ok(Design {
            spec,
            source: Some(Arc::new((text, origin))),
            overrides,
            case: None,
            train,
            warnings,
        })
    }

    /// The design with `key` (dotted, e.g. `mesh.damping_ratio`) set to
    /// `value` (a TOML value, e.g. `[0.05, 0.05]`), as `--set key=value`
    /// does: the whole design checked again and its train rebuilt (a
    /// design of one load case stays in that case).
    ///
    /// ```
    /// let d = gearopt::Design::load("designs/spur-reducer.toml")?;
    /// let e = d.with("operating.input_torque_nm", "60.0")?;
    /// assert_eq!(e.spec().load_cases.len(), 0);
    /// let bad = d.with("mesh.damping_ratio", "[-1.0, 0.05]").unwrap_err();
    /// assert!(bad.to_string().contains("mesh.damping_ratio[0]"));
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// A malformed key or value, an unknown key, a value out of range.
    pub fn with(&self, key: &str, value: &str) -> Result<Design> {
        let mut overrides = self.overrides.clone();
        overrides.push(DesignOverride::parse(&format!("{key}={value}"))?);
        let Some(source) = &self.source else {
            return Err(Error::invalid(
                "with",
                key,
                "a design made from its text (Design::from_toml or Design::load); \
                 this one was made by Design::from_spec",
            ));
        };
        let (text, origin) = &**source;
        let whole = Design::from_source(text.clone(), origin.clone(), overrides)?;
        match &self.case {
            Some(name) => whole.load_case(name),
            None => Ok(whole),
        }
    }

    /// The design as it runs in its load case `name` (`[[load_case]]`,
    /// docs/model.md section 24): that case's torque, band and flank.
    ///
    /// ```
    /// let d = gearopt::Design::load("tests/fixtures/load-cases.toml")?;
    /// let coast = d.load_case("coast")?;
    /// let at = gearopt::SimulateSpec { speed_rpm: Some(6000.0), ..Default::default() };
    /// assert!(coast.simulate(&at)?.rms.to_array()[3] > 0.0);
    /// assert!(d.load_case("regen").unwrap_err().to_string().contains("\"coast\""));
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// No case of that name (the error lists the design's cases).
    pub fn load_case(&self, name: &str) -> Result<Design> {
        let case = self.spec.load_case_named("load_case", name)?;
        let spec = self.spec.for_load_case(case)?;
        let train = train_from_design(&spec)?;
        Ok(Design {
            warnings: check_plausible(&spec),
            spec,
            source: self.source.clone(),
            overrides: self.overrides.clone(),
            case: Some(case.name.clone()),
            train,
        })
    }

    /// The checked design-file contents.
    pub fn spec(&self) -> &crate::input::Design {
        &self.spec
    }

    /// The train built from it (dimensionless groups, stiffness, contact
    /// law, physical scales).
    pub fn train(&self) -> &GearTrain {
        &self.train
    }

    /// Values that are valid but unlikely (`gearopt check` prints them as
    /// warnings).
    pub fn warnings(&self) -> &[Implausible] {
        &self.warnings
    }

    /// The design's integration settings (`[numerics]`).
    pub fn settings(&self) -> SimSettings {
        settings_from(&self.spec.numerics)
    }

    /// Does phasing matter? The check of `gearopt check` (docs/advice.md),
    /// over the design's load cases.
    ///
    /// ```
    /// let d = gearopt::Design::load("tests/fixtures/load-cases.toml")?;
    /// let r = d.check(&gearopt::CheckOptions::default())?;
    /// assert_eq!(r.load_cases.len(), 2);
    /// println!("{}", r.decision);
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// A band the solver refuses, a diverging integration (with the
    /// operating point).
    pub fn check(&self, opts: &CheckOptions) -> Result<CheckReport> {
        let _memo = crate::design::memo::MemoScope::start();
        let settings = opts.settings.unwrap_or_else(|| self.settings());
        let progress = |n: u64| {
            if let Some(p) = &opts.progress {
                p(n)
            }
        };
        crate::design::check::check_design(&self.spec, &self.train, &settings, &progress)
    }

    /// The phasing phi_2 (cycles of the stage-2 mesh, in `[0, Phi_2)`) that
    /// a mounting angle gives, the inverse of the check's `mounting`
    /// (docs/mounting-datum.md): where the check gives an absolute datum (a
    /// physical design with `layout_angle_deg` and a mounting tolerance
    /// below half the mounting period) `mounting_angle_deg` is the angle
    /// from a tooth centreline of gear 2 to one of gear 3 (mid-face planes
    /// for helical gears), else the turn of gear 3 relative to its
    /// phi_2 = 0 position, as the check's `mounting.reference` says.
    /// Use it to read the phasing of a gearbox as assembled.
    ///
    /// ```
    /// let d = gearopt::Design::load("designs/spur-reducer.toml")?;
    /// let r = d.check(&gearopt::CheckOptions::default())?;
    /// let phi2 = d.phi2_of_mounting(r.mounting.angle_deg)?;
    /// assert!((phi2 - r.mounting.phi2).abs() < 1e-9);
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// An angle that is not finite.
    pub fn phi2_of_mounting(&self, mounting_angle_deg: f64) -> Result<f64> {
        crate::design::check::mounting::phi2_of_mounting(
            &self.spec,
            &self.train,
            mounting_angle_deg,
        )
    }

    /// The estimated work of [`Design::check`] with `opts` before it runs
    /// (`gearopt check --dry-run`): simulations, RK4 steps (expected and at
    /// most), memory; [`crate::analysis::budget::Work::seconds`] turns
    /// steps into seconds on this machine's threads.
    ///
    /// ```
    /// let d = gearopt::Design::load("designs/spur-reducer.toml")?;
    /// let w = d.check_work(&gearopt::CheckOptions::default())?;
    /// assert!(w.simulations > 100 && w.steps <= w.steps_max);
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// A band or settings the solver refuses.
    pub fn check_work(&self, opts: &CheckOptions) -> Result<crate::analysis::budget::Work> {
        let settings = opts.settings.unwrap_or_else(|| self.settings());
        crate::design::check::check_work(
            &self.spec,
            &self.train,
            &settings,
            rayon::current_num_threads(),
        )
    }

    /// One operating point (`gearopt simulate`): the steady-state measures
    /// at `spec`'s speed and phasing.
    ///
    /// ```
    /// use gearopt::{Design, SimulateSpec};
    /// let d = Design::load("designs/spur-reducer.toml")?;
    /// let r = d.simulate(&SimulateSpec { speed_rpm: Some(9000.0), phi2: Some(0.25), ..Default::default() })?;
    /// assert_eq!(r.phi2, 0.25);
    /// assert_eq!(r.orders.len(), 2 * 3); // three mesh orders per stage
    /// let bad = d.simulate(&SimulateSpec { phi2: Some(1.0), ..Default::default() });
    /// assert!(bad.unwrap_err().to_string().contains("invalid phi2 = 1"));
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// A speed outside what the solver accepts, a diverging integration.
    pub fn simulate(&self, spec: &SimulateSpec) -> Result<Response> {
        let omega1 = match (spec.speed_rpm, spec.omega1) {
            (None, None) => {
                let (band, _) = crate::design::check::band_of(&self.spec, &self.train)?;
                0.5 * (band[0] + band[1])
            }
            (rpm, w) => self.omegas(
                rpm.as_ref().map(std::slice::from_ref),
                w.as_ref().map(std::slice::from_ref),
            )?[0],
        };
        let phi2 = spec.phi2.unwrap_or(self.spec.phi2);
        if !(0.0..1.0).contains(&phi2) {
            return Err(Error::invalid("phi2", phi2, "a number in [0, 1)"));
        }
        let mut settings = self.settings();
        settings.orders = spec.orders;
        crate::analysis::simulate(
            &self.train,
            omega1,
            phi2,
            &settings,
            &self.spec.initial_state,
            None,
        )
    }
}

/// A progress callback: called with the number of simulations just done.
pub type ProgressFn = Arc<dyn Fn(u64) + Send + Sync>;

/// Options of [`Design::check`] (a request: `Default` plus struct update).
#[derive(Clone, Default)]
pub struct CheckOptions {
    /// Integration settings; `None`: the design's `[numerics]`.
    pub settings: Option<SimSettings>,
    /// Called as simulations finish (from worker threads).
    pub progress: Option<ProgressFn>,
}

impl CheckOptions {
    /// The options with the progress callback `f`.
    pub fn with_progress(mut self, f: impl Fn(u64) + Send + Sync + 'static) -> Self {
        self.progress = Some(Arc::new(f));
        self
    }
}

impl std::fmt::Debug for CheckOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CheckOptions")
            .field("settings", &self.settings)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

/// What [`Design::simulate`] runs (a request: `Default` plus struct
/// update).
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateSpec {
    /// Input speed, rpm (physical designs); `None` with `omega1` `None`: the
    /// middle of the band.
    pub speed_rpm: Option<f64>,
    /// Stage-1 dimensionless mesh frequency, instead of `speed_rpm`.
    pub omega1: Option<f64>,
    /// Phasing phi_2 in [0, 1); `None`: the design's `phi2`.
    pub phi2: Option<f64>,
    /// Mesh orders measured per stage (at most 12; 0 for none).
    pub orders: u32,
}

impl Default for SimulateSpec {
    fn default() -> Self {
        SimulateSpec {
            speed_rpm: None,
            omega1: None,
            phi2: None,
            orders: 3,
        }
    }
}

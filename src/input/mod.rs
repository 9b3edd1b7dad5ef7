//! The design file format (TOML) and its validation.
//!
//! A design file is read once, here: the text is deserialized into private
//! raw structs (`#[serde(deny_unknown_fields)]`, so a misspelt key is an
//! error that names it), then checked (`check`) into the public types below, which
//! the rest of gearopt trusts without re-checking.
//!
//! A design comes in one of two forms, decided by which sections are present:
//!
//! * **dimensionless** (`[dimensionless]`): the groups of paper eq. 10 given
//!   directly, as needed to reproduce the paper's cases
//!   (see `designs/paper-40-20.toml`);
//! * **physical** (`[gears]`, `[material]`, `[mesh]`, `[shaft]`, plus
//!   `[operating] input_torque_nm` and `input_speed_rpm`): gear data mapped
//!   to the dimensionless form later (see `designs/paper-table2.toml`).
//!
//! Common to both: top-level `name`, `teeth`, optional `phi2`, and the
//! optional sections `[stiffness]` (required in dimensionless form),
//! `[numerics]`, `[operating]`, `[initial]` and `[phasing]`.
//!
//! Layout: one file per section of the design file, holding the section's
//! raw (as written) struct, its checked public type and its check, so that a
//! new key has one home: `gears.rs` (`[gears]`), `material.rs`, `mesh.rs`,
//! `shaft.rs`, `operating.rs`, `stiffness.rs`, `dimensionless.rs`,
//! `numerics.rs`, `initial.rs`, `phasing.rs`, `limits.rs`, `advisor.rs`,
//! `rating.rs`; the top level (`name`, `teeth`, `phi2`) and the assembly
//! are here; `common.rs` holds the shared validators, `overrides.rs` the
//! `--set` overrides.
//!
//! Errors: syntax errors, unknown keys, wrong types and missing keys are
//! [`Error::Parse`] (with toml's line/column where toml found them); values
//! out of range are [`Error::Invalid`] naming the dotted key
//! (`gears.module_mm[1]`), the value and the valid range.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
mod advisor;
mod common;
mod dimensionless;
pub mod duty_cycle;
mod gears;
mod initial;
mod limits;
mod load_case;
mod material;
mod mesh;
mod modifications;
mod numerics;
mod operating;
mod overrides;
mod phasing;
mod rating;
mod shaft;
mod stiffness;
pub mod template;
#[cfg(test)]
mod tests;

pub use advisor::AdvisorSpec;
pub use dimensionless::{DimensionlessSpec, Zetas};
pub use gears::GearsSpec;
pub use limits::LimitsSpec;
pub use load_case::{
    CaseTorque, LOAD_CASE_PCT_RANGE, LOAD_CASE_WEIGHT_MAX, LoadCase, MAX_LOAD_CASES,
};
pub use material::MaterialSpec;
pub use mesh::MeshSpec;
pub use modifications::modification_field;
pub use numerics::{
    DEFAULT_MEASURE_PERIODS, DEFAULT_STEPS_PER_PERIOD, DEFAULT_TRANSIENT_CAP_PERIODS,
    DEFAULT_TRANSIENT_TOL, MEASURE_PERIODS_RANGE, Numerics, STEPS_PER_PERIOD_RANGE,
    TRANSIENT_CAP_PERIODS_RANGE, TRANSIENT_PERIODS_RANGE, TRANSIENT_TOL_RANGE,
};
pub use operating::{
    InputTorque, Operating, TORQUE_CURVE_MAX_POINTS, TorqueCurve, linear_zero_outside,
};
pub use overrides::{DesignOverride, load_design_with, parse_design_with};
pub use rating::RatingSpec;
pub use shaft::ShaftSpec;
pub use stiffness::{
    DEFAULT_HARMONICS, DEFAULT_PE_SAMPLES, Harmonics, MAX_HARMONICS, MAX_PE_SAMPLES,
    MIN_PE_SAMPLES, StiffnessSpec,
};

use advisor::{RawAdvisor, check_advisor};
use common::*;
use dimensionless::{RawDimensionless, check_dimensionless};
use gears::{RawGears, check_gears};
use initial::{RawInitial, check_initial};
use limits::{RawLimits, check_limits};
use load_case::{RawLoadCase, check_load_cases};
use material::{RawMaterial, check_material};
use mesh::{RawMesh, check_mesh};
use modifications::{RawModifications, check_modifications};
use numerics::{RawNumerics, check_numerics};
use operating::{RawOperating, check_operating_dimensionless, check_operating_physical};
use phasing::{RawPhasing, check_phasing};
use rating::{RawRating, check_rating};
use shaft::{RawShaft, check_shaft};
use stiffness::{RawStiffness, check_stiffness};

/// The paper's 40/20 case in dimensionless form (`designs/paper-40-20.toml`),
/// built into the binary so it runs without any file.
pub const BUILTIN_PAPER_DESIGN: &str = include_str!("../../designs/paper-40-20.toml");

/// A two-stage spur reducer, ratio 2.56 (`designs/spur-reducer.toml`), whose
/// band reaches the mesh resonances: a test bed of the dynamic model.
pub const BUILTIN_SPUR_REDUCER: &str = include_str!("../../designs/spur-reducer.toml");

/// The built-in base design of `gearopt recommend` and `gearopt te`
/// (`designs/e-axle.toml`): two helical stages on a 340 N m / 194 kW motor
/// curve, ratio 9.02 (`gearopt init` writes it).
pub const BUILTIN_E_AXLE: &str = include_str!("../../designs/e-axle.toml");

/// Largest design file read, bytes.
pub use crate::settings::MAX_DESIGN_FILE_BYTES;

/// Valid range of the tooth numbers z1..z4.
pub const TEETH_RANGE: (u32, u32) = (5, 1000);

/// A checked design: every value is finite and in range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// Free-text name used in reports.
    pub name: String,
    /// Tooth numbers [z1, z2, z3, z4]: gear 1 (input pinion) meshes gear 2,
    /// gears 2 and 3 share the intermediate shaft, gear 3 meshes gear 4.
    /// Each in [5, 1000]. The coaxial teeth ratio is R = z2/z3.
    pub teeth: [u32; 4],
    /// Which way the design was given, with its form-specific data.
    pub form: DesignForm,
    /// Integration and measurement settings (docs/model.md section 10).
    pub numerics: Numerics,
    /// Operating band (dimensionless Omega1 or input speed in rpm).
    pub operating: Operating,
    /// Initial state [q1, q2, q3, q1', q2', q3'] in the dimensionless
    /// coordinates of paper eq. 10 (displacements in units of the half
    /// backlash b_n, velocities per unit tau). From `[initial] state`;
    /// default all zeros.
    pub initial_state: [f64; 6],
    /// Mesh phasing of stage 2, phi_2 in cycles of the stage-2 mesh (a
    /// fraction of gear 3's angular pitch), in [0, 1); phi_1 = 0 by
    /// convention (docs/model.md section 5). Top-level `phi2`, default 0.
    pub phi2: f64,
    /// Number of distinct mounting positions of gear 3 on the intermediate
    /// shaft (key or spline count), >= 1, from `[phasing] positions`;
    /// `None` if any phasing can be machined.
    pub spline_positions: Option<u32>,
    /// Layout angle Lambda of the intermediate shaft (degrees, in [-360,
    /// 360]): azimuth of the stage-2 pitch point minus that of the stage-1
    /// pitch point, seen from the shaft centre, positive in its forward
    /// direction of rotation (docs/mounting-datum.md), from `[phasing]
    /// layout_angle_deg`. With it, physical designs get the absolute
    /// mounting dimension; without it only the change from `phi2 = 0`.
    pub layout_angle_deg: Option<f64>,
    /// Sizing limits for the design advisor (`[limits]`).
    pub limits: LimitsSpec,
    /// ISO 6336 rating data (`[rating]`), physical designs; `None`: no rating.
    pub rating: Option<RatingSpec>,
    /// Phasing screen and search settings (`[advisor]`).
    pub advisor: AdvisorSpec,
    /// The operating conditions the design is judged over (`[[load_case]]`,
    /// docs/model.md section 24), physical designs; empty: the one
    /// full-load drive case ([`LoadCase::full_load`]). Omitted from JSON
    /// when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub load_cases: Vec<LoadCase>,
}

/// The two ways a design can be given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum DesignForm {
    /// Dimensionless groups of paper eq. 10 (section `[dimensionless]`).
    Dimensionless(DimensionlessSpec),
    /// Physical gear data (sections `[gears]`, `[material]`, `[mesh]`, `[shaft]`).
    Physical(PhysicalSpec),
}

/// Physical design data (docs/model.md sections 1 and 3).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhysicalSpec {
    /// Gear geometry and inertias.
    pub gears: GearsSpec,
    /// Gear material.
    pub material: MaterialSpec,
    /// Mesh backlash, damping and static transmission error.
    pub mesh: MeshSpec,
    /// Intermediate shaft.
    pub shaft: ShaftSpec,
    /// Input torque T1 on gear 1, N m, > 0: the constant torque
    /// (`[operating] input_torque_nm`, or from `input_power_kw`), or with a
    /// torque curve its largest value over the band, the design torque
    /// that sizes the gears and at which the train is built (the torque at
    /// each speed: [`Operating::torque_at_rpm`]).
    pub torque_nm: f64,
    /// Mesh stiffness source; default potential energy method, automatic
    /// harmonics, 720 samples (more when the harmonics need them).
    pub stiffness: StiffnessSpec,
    /// Flank modifications of gears 1..4 (`[modifications]`; unmodified
    /// where not given), used by the slice contact law.
    pub modifications: Box<[crate::contact::GearFlanks; 4]>,
}

/// Steps per mesh period Tp (TOML: an integer in [16, 100000] or `"auto"`)
/// and transient length (TOML `transient_periods`: an integer in
/// [0, 1_000_000] Tp or `"auto"`): the solver's own setting types.
pub use crate::settings::{StepsPerPeriod, Transient as TransientSpec};

pub use advisor::{
    Directions, ObjectiveSpec, OrderAggregate, OrderObjective, OrderQuantity, RankBy, SteadyState,
};

/// Read, parse and check a design file.
pub fn load_design(path: &Path) -> Result<Design> {
    let text = read_design_text(path)?;
    parse_design(&text, path)
}

/// The text of the design file `path`, read with a bound: a regular file
/// (through links) of at most [`MAX_DESIGN_FILE_BYTES`]; anything else
/// (a device such as `/dev/urandom`, a FIFO, a folder, a larger file) is
/// an [`Error::Io`] naming the path, found before reading.
pub fn read_design_text(path: &Path) -> Result<String> {
    use std::io::Read as _;
    let io = |source| Error::Io {
        action: "reading",
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    let limit = format!("a design file is a regular file of at most {MAX_DESIGN_FILE_BYTES} bytes");
    if !meta.is_file() {
        return Err(io(std::io::Error::other(format!(
            "not a regular file ({limit})"
        ))));
    }
    let mut text = String::new();
    let file = std::fs::File::open(path).map_err(io)?;
    // Bounded also when the size lies (procfs) or grows while read.
    file.take(MAX_DESIGN_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if meta.len() > MAX_DESIGN_FILE_BYTES || text.len() as u64 > MAX_DESIGN_FILE_BYTES {
        return Err(io(std::io::Error::other(format!(
            "{} bytes or more ({limit})",
            meta.len().max(text.len() as u64)
        ))));
    }
    Ok(text)
}

/// Parse and check design text; `origin` is only used in error messages.
pub fn parse_design(text: &str, origin: &Path) -> Result<Design> {
    let raw: RawDesign = toml::from_str(text).map_err(|e| Error::parse(origin, &e.to_string()))?;
    check(raw, origin)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDesign {
    name: String,
    teeth: Vec<i64>,
    phi2: Option<f64>,
    dimensionless: Option<RawDimensionless>,
    gears: Option<RawGears>,
    material: Option<RawMaterial>,
    mesh: Option<RawMesh>,
    shaft: Option<RawShaft>,
    stiffness: Option<RawStiffness>,
    numerics: Option<RawNumerics>,
    operating: Option<RawOperating>,
    initial: Option<RawInitial>,
    phasing: Option<RawPhasing>,
    limits: Option<RawLimits>,
    advisor: Option<RawAdvisor>,
    rating: Option<RawRating>,
    modifications: Option<RawModifications>,
    load_case: Option<Vec<RawLoadCase>>,
}

/// Convert the raw file contents into a checked [`Design`].
pub(super) fn check(raw: RawDesign, origin: &Path) -> Result<Design> {
    if raw.name.trim().is_empty() {
        return Err(Error::invalid(
            "name",
            format!("{:?}", raw.name),
            "a non-empty string",
        ));
    }
    let teeth_len = raw.teeth.len();
    let teeth_raw: [i64; 4] = raw.teeth.try_into().map_err(|t: Vec<i64>| {
        Error::invalid(
            "teeth",
            format!("{t:?}"),
            format!("an array of 4 integers [z1, z2, z3, z4] (got {teeth_len})"),
        )
    })?;
    let mut teeth = [0u32; 4];
    for (i, (z, r)) in teeth.iter_mut().zip(teeth_raw).enumerate() {
        *z = check_int(&format!("teeth[{i}]"), r, TEETH_RANGE)?;
    }

    let phi2 = match raw.phi2 {
        None => 0.0,
        Some(v) => check_interval("phi2", v, (0.0, true), (1.0, false))?,
    };
    let initial_state = check_initial(raw.initial)?;
    let (spline_positions, layout_angle_deg) = check_phasing(raw.phasing)?;

    let physical_sections: Vec<&str> = [
        ("gears", raw.gears.is_some()),
        ("material", raw.material.is_some()),
        ("mesh", raw.mesh.is_some()),
        ("shaft", raw.shaft.is_some()),
    ]
    .into_iter()
    .filter_map(|(name, present)| present.then_some(name))
    .collect();

    let modifications = raw.modifications;
    let (form, operating, physical) = match raw.dimensionless {
        Some(dim) => {
            if let Some(first) = physical_sections.first() {
                return Err(structural(
                    origin,
                    format!(
                        "both [dimensionless] and [{first}] are given: a design is either \
                         dimensionless ([dimensionless]) or physical ([gears], [material], \
                         [mesh], [shaft]), not both"
                    ),
                ));
            }
            let stiffness = check_stiffness(raw.stiffness, false, origin)?;
            check_modifications(modifications, false)?;
            let form = DesignForm::Dimensionless(check_dimensionless(dim, stiffness, origin)?);
            let operating = check_operating_dimensionless(raw.operating, origin)?;
            (form, operating, false)
        }
        None => {
            if physical_sections.is_empty() {
                return Err(structural(
                    origin,
                    "no design data: give either a [dimensionless] section or the physical \
                     sections [gears], [mesh] and [shaft] (and [material], default steel)",
                ));
            }
            let need = |name: &str| {
                structural(
                    origin,
                    format!(
                        "missing section [{name}]: a physical design needs [gears], \
                         [mesh] and [shaft], with [material] defaulting to steel (found [{}])",
                        physical_sections.join("], [")
                    ),
                )
            };
            let gears = raw.gears.ok_or_else(|| need("gears"))?;
            let mesh = raw.mesh.ok_or_else(|| need("mesh"))?;
            let shaft = raw.shaft.ok_or_else(|| need("shaft"))?;
            let material = check_material(raw.material)?;
            let gears = check_gears(gears, &teeth)?;
            let mesh = check_mesh(mesh, &teeth, &gears)?;
            let shaft = check_shaft(shaft, &material, origin)?;
            let (torque_nm, operating) = check_operating_physical(raw.operating, origin)?;
            let stiffness = check_stiffness(raw.stiffness, true, origin)?;
            let form = DesignForm::Physical(PhysicalSpec {
                gears,
                material,
                mesh,
                shaft,
                torque_nm,
                stiffness,
                modifications: Box::new(check_modifications(modifications, true)?),
            });
            (form, operating, true)
        }
    };

    let numerics = check_numerics(raw.numerics, physical)?;
    let limits = check_limits(raw.limits)?;
    let advisor = check_advisor(raw.advisor)?;
    let rating = check_rating(raw.rating, physical)?;
    let load_cases = check_load_cases(raw.load_case, operating.speed_rpm, origin)?;

    Ok(Design {
        name: raw.name,
        teeth,
        form,
        numerics,
        operating,
        initial_state,
        phi2,
        spline_positions,
        layout_angle_deg,
        limits,
        advisor,
        rating,
        load_cases,
    })
}

impl Design {
    /// The load cases the design is judged over: its `[[load_case]]`
    /// tables, or the one full-load drive case.
    pub fn cases(&self) -> Vec<LoadCase> {
        if self.load_cases.is_empty() {
            vec![LoadCase::full_load()]
        } else {
            self.load_cases.clone()
        }
    }

    /// The load case named `name` (`[[load_case]] name`).
    ///
    /// # Errors
    /// No case of that name: an [`Error::Invalid`] for `field` (the flag or
    /// argument that named it) listing the design's cases.
    pub fn load_case_named(&self, field: &str, name: &str) -> Result<&LoadCase> {
        self.load_cases
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                Error::invalid(
                    field,
                    format!("{name:?}"),
                    if self.load_cases.is_empty() {
                        "a load case of the design (it has no [[load_case]] tables)".to_string()
                    } else {
                        format!(
                            "one of the design's load cases: {}",
                            self.load_cases
                                .iter()
                                .map(|c| format!("{:?}", c.name))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    },
                )
            })
    }

    /// The design as it runs in load case `case` (docs/model.md section
    /// 24): the case's band and torque magnitudes, no load cases of its
    /// own, and for a coast case every gear's drive and coast flank
    /// modifications exchanged, so that the loaded (coast) flank is the
    /// model's drive flank: the coast flank is the mirror image of the
    /// drive flank (the same pairs at the same roll positions), and the
    /// equations of motion with every displacement, load and force negated
    /// are those of the mirrored flanks under the positive torque.
    ///
    /// # Errors
    /// A dimensionless design (its load is `f1`, `f2`), and a coast case on
    /// a design without the slice contact law (a synthetic
    /// `[mesh] static_te_um` has no coast flank of its own).
    pub fn for_load_case(&self, case: &LoadCase) -> Result<Design> {
        let mut d = self.clone();
        d.load_cases = Vec::new();
        let DesignForm::Physical(p) = &mut d.form else {
            return Err(Error::invalid(
                "load_case",
                &case.name,
                "a physical design (a dimensionless design's load is dimensionless.f1/f2)",
            ));
        };
        if *case == LoadCase::full_load() {
            return Ok(d);
        }
        if case.coast && p.mesh.static_te_um.is_some() {
            return Err(Error::invalid(
                format!("load_case {:?}", case.name),
                case.torque_words(),
                "a drive case, or a design on the slice contact law: a coast case loads the \
                 other flank, which a synthetic mesh.static_te_um does not describe",
            ));
        }
        let (torque_nm, operating) = case.operating(&self.operating);
        p.torque_nm = torque_nm;
        if case.coast {
            for g in p.modifications.iter_mut() {
                let drive = g.drive;
                g.drive = *g.coast_or_drive();
                g.coast = Some(drive);
            }
        }
        d.operating = operating;
        Ok(d)
    }
}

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
//! Errors: syntax errors, unknown keys, wrong types and missing keys are
//! [`Error::Parse`] (with toml's line/column where toml found them); values
//! out of range are [`Error::Invalid`] naming the dotted key
//! (`gears.module_mm[1]`), the value and the valid range.

use std::fmt;
use std::path::Path;

use serde::de::{self, Deserializer, SeqAccess, Unexpected, Visitor};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check_non_negative, check_positive, check_range};

/// The paper's 40/20 case in dimensionless form (`designs/paper-40-20.toml`),
/// built into the binary so it runs without any file.
pub const BUILTIN_PAPER_DESIGN: &str = include_str!("../designs/paper-40-20.toml");

/// The built-in base design of `gearopt recommend` (`designs/ev-reducer.toml`):
/// a two-stage electric-vehicle reducer whose band reaches the mesh resonances.
pub const BUILTIN_EV_REDUCER: &str = include_str!("../designs/ev-reducer.toml");

/// Number of Fourier harmonics S of the mesh stiffness (paper eq. 1) of a
/// dimensionless design that does not give one, and the smallest count the
/// automatic choice uses.
pub const DEFAULT_HARMONICS: usize = 15;
/// Largest accepted number of Fourier harmonics S (also the cap of `"auto"`).
pub const MAX_HARMONICS: usize = 512;
/// Default number of samples per mesh cycle for the potential energy method.
pub const DEFAULT_PE_SAMPLES: usize = 720;
/// Smallest accepted number of potential-energy samples per mesh cycle.
pub const MIN_PE_SAMPLES: usize = 64;
/// Largest accepted number of potential-energy samples per mesh cycle.
pub const MAX_PE_SAMPLES: usize = 1_000_000;
/// Default fixed steps per mesh period Tp for dimensionless designs (the paper's N_p).
pub const DEFAULT_STEPS_PER_PERIOD: u32 = 200;
/// Valid range of a fixed `steps_per_period`.
pub const STEPS_PER_PERIOD_RANGE: (u32, u32) = (16, 100_000);
/// Valid range of a fixed `transient_periods`, in Tp.
pub const TRANSIENT_PERIODS_RANGE: (u32, u32) = (0, 1_000_000);
/// Default measurement window, in Tp.
pub const DEFAULT_MEASURE_PERIODS: u32 = 50;
/// Valid range of `measure_periods`, in Tp.
pub const MEASURE_PERIODS_RANGE: (u32, u32) = (1, 1_000_000);
/// Default relative tolerance of the automatic transient.
pub const DEFAULT_TRANSIENT_TOL: f64 = 1e-6;
/// Valid range of `transient_tol`: below 1e-12 the Poincare points cannot
/// be told apart from rounding, so the transient could never converge and
/// every automatic transient would run to its cap.
pub const TRANSIENT_TOL_RANGE: (f64, f64) = (1e-12, 0.1);
/// Largest design file read, bytes.
pub use crate::analysis::budget::MAX_DESIGN_FILE_BYTES;
/// Default cap of the automatic transient, in Tp.
pub const DEFAULT_TRANSIENT_CAP_PERIODS: u32 = 3000;
/// Valid range of `transient_cap_periods`, in Tp.
pub const TRANSIENT_CAP_PERIODS_RANGE: (u32, u32) = (1, 10_000_000);
/// Valid range of the tooth numbers z1..z4.
pub const TEETH_RANGE: (u32, u32) = (5, 1000);

// ---------------------------------------------------------------------------
// Checked types
// ---------------------------------------------------------------------------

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
    /// Integration and measurement settings (MODEL.md section 5).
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
    /// convention (MODEL.md section 2). Top-level `phi2`, default 0.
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
}

/// Sizing limits for the design advisor (`[limits]`, all optional; `None`
/// means the advisor's default, see `design::sizing::SizingLimits`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LimitsSpec {
    /// Allowable tooth-root bending stress, MPa, > 0.
    pub allowable_bending_mpa: Option<f64>,
    /// Allowable contact (Hertz) stress, MPa, > 0.
    pub allowable_contact_mpa: Option<f64>,
    /// Load factor K (application times dynamic), >= 1.
    pub load_factor: Option<f64>,
    /// Face width over module, [lo, hi], 0 < lo <= hi.
    pub face_width_to_module: Option<[f64; 2]>,
    /// Module range, mm, [lo, hi].
    pub module_mm: Option<[f64; 2]>,
    /// Face width range, mm, [lo, hi].
    pub face_width_mm: Option<[f64; 2]>,
    /// Largest centre distance of either stage, mm, > 0.
    pub centre_distance_max_mm: Option<f64>,
}

/// Settings of the phasing screen and search (`[advisor]`). The objective
/// they define is documented in docs/advice.md.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdvisorSpec {
    /// Speeds over the operating band in the objective: `None` (`"auto"`,
    /// default) refines a uniform grid until the objective converges; an
    /// integer in [1, 2049] fixes the count (no refinement).
    pub speeds: Option<usize>,
    /// Sweep directions of the objective: `"both"` (default: run-up, then
    /// run-down from its last state), `"up"`, `"down"` or `"independent"`
    /// (every speed from the initial state).
    pub directions: Directions,
    /// Convergence tolerance of the speed-grid refinement on the objective,
    /// % (relative), in (0, 100]; default 0.5.
    pub objective_tol_pct: f64,
    /// Convergence tolerance on the reduction against the worst phasing,
    /// percentage points, in (0, 100]; default 0.5.
    pub reduction_tol_pp: f64,
    /// Largest speed count of the refinement, in [3, 2049]; default 513.
    pub max_speeds: usize,
    /// Rank hunting-tooth sets (gcd(z1, z2) = gcd(z3, z4) = 1) first among
    /// sets within `tie_tolerance_pct` of each other in vibration and mass;
    /// default true.
    pub prefer_hunting: bool,
    /// Relative tie tolerance of vibration and mass for `prefer_hunting`, %,
    /// in [0, 100]; default 1.
    pub tie_tolerance_pct: f64,
    /// Weights of the RMS of `[q1, q2, q3, q1', q2', q3']` in the objective,
    /// each >= 0, not all 0; default `[0, 0, 0, 1, 1, 0]` (both mesh velocities).
    pub weights: [f64; 6],
    /// gcd-rule threshold: phasing matters when `Phi_2 >= threshold`, in (0, 1]; default 0.05.
    pub threshold: f64,
    /// Measured spread (%) above which phasing is said to matter, in (0, 100]; default 1.
    pub spread_threshold_pct: f64,
    /// Grid points of the phasing search over one range, in [3, 1000]; default 12.
    pub grid_points: usize,
    /// Mounting tolerance of gear 3 on its shaft, degrees, in [0, 10]; default 0.5.
    pub mounting_tolerance_deg: f64,
}

impl Default for AdvisorSpec {
    fn default() -> Self {
        AdvisorSpec {
            speeds: None,
            directions: Directions::Both,
            objective_tol_pct: 0.5,
            reduction_tol_pp: 0.5,
            max_speeds: 513,
            prefer_hunting: true,
            tie_tolerance_pct: 1.0,
            weights: [0.0, 0.0, 0.0, 1.0, 1.0, 0.0],
            threshold: 0.05,
            spread_threshold_pct: 1.0,
            grid_points: 12,
            mounting_tolerance_deg: 0.5,
        }
    }
}

/// The two ways a design can be given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum DesignForm {
    /// Dimensionless groups of paper eq. 10 (section `[dimensionless]`).
    Dimensionless(DimensionlessSpec),
    /// Physical gear data (sections `[gears]`, `[material]`, `[mesh]`, `[shaft]`).
    Physical(PhysicalSpec),
}

/// Dimensionless groups of paper eq. 10 (MODEL.md section 3). Frequencies
/// are relative to w_n = sqrt(k1m/m1), lengths to the stage-1 half
/// backlash b_n.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DimensionlessSpec {
    /// w11 = sqrt(k1m/m1)/w_n (1 for a physical design), > 0.
    pub w11: f64,
    /// w22 = sqrt(k2m/m2)/w_n, > 0.
    pub w22: f64,
    /// w33 = sqrt(k3/m3)/w_n, intermediate-shaft torsion, > 0.
    pub w33: f64,
    /// w13 = sqrt(k3/m13)/w_n, coupling of q3 into the q1 equation, >= 0.
    pub w13: f64,
    /// w23 = sqrt(k3/m23)/w_n, coupling of q3 into the q2 equation, >= 0.
    pub w23: f64,
    /// w31 = sqrt(k1m/m13)/w_n, coupling of mesh 1 into the q3 equation, > 0.
    pub w31: f64,
    /// w32 = sqrt(k2m/m23)/w_n, coupling of mesh 2 into the q3 equation, > 0.
    pub w32: f64,
    /// Damping ratios zeta_ij = c/(2 m w) of the same pairs, each in [0, 10).
    pub zeta: Zetas,
    /// Dimensionless static load of stage 1, F1 = rb1 T1 / (J1 b_n w_n^2), >= 0.
    pub f1: f64,
    /// Dimensionless static load of stage 2, F2 = rb4 T2 / (J4 b_n w_n^2), >= 0.
    pub f2: f64,
    /// Static transmission error amplitude of stage 1 over b_n, >= 0.
    pub e1: f64,
    /// Static transmission error amplitude of stage 2 over b_n, >= 0.
    pub e2: f64,
    /// Stage-2 half backlash relative to stage 1's (b2/b_n), > 0; `backlash2`,
    /// default 1 (the paper uses equal backlash).
    pub backlash2: f64,
    /// Mesh stiffness shape of both stages (MODEL.md section 4); rectangular
    /// or explicit Fourier only (the potential energy method needs geometry).
    pub stiffness: StiffnessSpec,
}

/// Damping ratios of paper eq. 10, dimensionless. Given as `zeta` (sets all
/// seven) with optional per-pair overrides `zeta11` .. `zeta32`, or as all
/// seven overrides without `zeta`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Zetas {
    /// Mesh-1 damping ratio (q1 equation), in [0, 10).
    pub z11: f64,
    /// Mesh-2 damping ratio (q2 equation), in [0, 10).
    pub z22: f64,
    /// Shaft damping ratio (q3 equation), in [0, 10).
    pub z33: f64,
    /// Shaft damping as seen by q1, in [0, 10).
    pub z13: f64,
    /// Shaft damping as seen by q2, in [0, 10).
    pub z23: f64,
    /// Mesh-1 damping as seen by q3, in [0, 10).
    pub z31: f64,
    /// Mesh-2 damping as seen by q3, in [0, 10).
    pub z32: f64,
}

/// Where the relative mesh stiffness g_i(psi) (1-periodic in the mesh
/// phase psi, mean 1; k_i = k_im g_i) comes from. MODEL.md section 4.
///
/// Fourier convention (paper eq. 1), used by every variant:
/// g(psi) = 1 + sum_{s=1}^{S} [a_s cos(2 pi s psi) + b_s sin(2 pi s psi)].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum StiffnessSpec {
    /// Rectangular wave: double-pair contact on psi in [0, eps-1), single-pair
    /// on [eps-1, 1), truncated to `harmonics` Fourier terms.
    Rectangular {
        /// Contact ratio eps per stage, each in (1, 2]. Required in
        /// dimensionless form; in physical form `None` means "compute from
        /// the gear geometry".
        contact_ratio: Option<[f64; 2]>,
        /// Ratio k_double/k_single of the pair stiffness per stage, each in
        /// [1, 10]. TOML: a scalar (both stages) or `[a, b]`.
        double_to_single: [f64; 2],
        /// Number of Fourier harmonics S in [0, 512] (0 = constant
        /// stiffness), or `"auto"` (chosen from the operating band, see
        /// [`Harmonics::Auto`]). Default `"auto"` for physical designs, 15
        /// for dimensionless ones.
        harmonics: Harmonics,
    },
    /// Explicit Fourier coefficients per stage: `a[i][s-1]`, `b[i][s-1]`
    /// multiply cos/sin(2 pi s psi), s = 1..=len; `a[i]` and `b[i]` have the
    /// same length (at most 512). The resulting g stays positive (checked).
    Fourier {
        /// Cosine coefficients per stage, relative to the mean stiffness.
        a: [Vec<f64>; 2],
        /// Sine coefficients per stage, relative to the mean stiffness.
        b: [Vec<f64>; 2],
    },
    /// Potential energy method (paper eqs. 11-19) from the gear geometry,
    /// then truncated to `harmonics` Fourier terms. Physical form only.
    PotentialEnergy {
        /// Number of Fourier harmonics S in [0, 512], or `"auto"` (default).
        harmonics: Harmonics,
        /// Samples of the mesh cycle for the energy integrals, in
        /// [64, 1_000_000]. Default 720.
        samples: usize,
    },
}

/// How many Fourier harmonics S of the stiffness shape the integrator sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Harmonics {
    /// Exactly this many (0 = constant stiffness).
    Fixed(usize),
    /// Chosen from the operating band so that every harmonic `s Omega1` up to
    /// [`crate::model::build::HARMONIC_REACH`] times the largest natural
    /// frequency is kept at the lowest speed of the band:
    /// `S = ceil(reach w_max / Omega1_lo)`, at least [`DEFAULT_HARMONICS`],
    /// at most [`MAX_HARMONICS`].
    Auto,
    /// Automatic, with the count set to this value (the advisor's
    /// resolution checks double it): the series keeps this many terms and
    /// the forces still use the curve behind it. Not written in design files.
    AutoWith(usize),
}

/// Physical design data (MODEL.md sections 1 and 3).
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
    /// Input torque T1 on gear 1, N m, > 0 (`[operating] input_torque_nm`).
    pub torque_nm: f64,
    /// Mesh stiffness source; default potential energy method, automatic
    /// harmonics, 720 samples (more when the harmonics need them).
    pub stiffness: StiffnessSpec,
}

/// Gear geometry (standard full-depth involute teeth: addendum 1 m,
/// dedendum 1.25 m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GearsSpec {
    /// Module per stage [m_12, m_34], mm, > 0.
    pub module_mm: [f64; 2],
    /// Pressure angle alpha, degrees, in [10, 35].
    pub pressure_angle_deg: f64,
    /// Face width per stage [b_12, b_34], mm, > 0.
    pub face_width_mm: [f64; 2],
    /// Profile shift coefficients x1..x4 (in modules), each in [-1, 1].
    pub profile_shift: [f64; 4],
    /// Hub bore diameters of gears 1..4, mm, each > 0 and below the gear's
    /// root diameter m (z - 2.5 + 2x).
    pub bore_diameter_mm: [f64; 4],
    /// Polar mass moments of inertia J1..J4, kg mm^2, each > 0; `None` means
    /// "compute from the blank geometry and density".
    pub inertia_kg_mm2: Option<[f64; 4]>,
}

/// Gear material (isotropic, linear elastic).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaterialSpec {
    /// Young's modulus E, MPa (N/mm^2), > 0.
    pub youngs_modulus_mpa: f64,
    /// Poisson's ratio nu, in (0, 0.5).
    pub poisson: f64,
    /// Density, kg/m^3, > 0.
    pub density_kg_m3: f64,
}

/// Material strength and rating factors (`[rating]`, physical designs):
/// ISO 6336 limits and the factors the design file supplies
/// (docs/advice.md, `gearopt::rating`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RatingSpec {
    /// Contact endurance limit `sigma_Hlim` of gears 1..4, MPa, in [1, 5000]
    /// (ISO 6336-5; case-hardened steel about 1500). TOML: a number for all
    /// four or a list of four.
    pub sigma_hlim_mpa: [f64; 4],
    /// Nominal bending endurance limit `sigma_Flim` of gears 1..4, MPa, in
    /// [1, 2000] (ISO 6336-5; case-hardened steel about 430-500; the test-gear
    /// value `sigma_FE` is twice it).
    pub sigma_flim_mpa: [f64; 4],
    /// Application factor `K_A`, in [1, 10]; default 1.0 (uniform drive and load).
    pub application_factor: f64,
    /// Face load factor `K_Hbeta`, in [1, 10]; default 1.0 (crowned or
    /// load-adjusted contact pattern); `K_Fbeta` follows from it.
    pub face_load_factor: f64,
    /// Minimum safety factor for pitting `S_Hmin`, in (0, 10]; default 1.0.
    pub s_hmin: f64,
    /// Minimum safety factor for bending `S_Fmin`, in (0, 10]; default 1.4.
    pub s_fmin: f64,
    /// Surface-hardened flanks (running-in rules of `K_v`, `K_Halpha`); default true.
    pub surface_hardened: bool,
    /// A stage whose tooth-separation fraction over the band exceeds this is
    /// flagged, in [0, 1]; default 0 (any separation).
    pub contact_loss_threshold: f64,
}

/// Mesh data per stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshSpec {
    /// Total backlash 2 b_i per stage along the line of action, mm, > 0
    /// (the model's half backlash is half of this).
    pub backlash_mm: [f64; 2],
    /// Mesh damping ratio per stage, c_i / (2 sqrt(k_im m_i)), in [0, 10).
    pub damping_ratio: [f64; 2],
    /// Static transmission error amplitude per stage, um, >= 0: as given
    /// (`static_te_um`), or from the accuracy grade (`quality`, see
    /// [`crate::rating::quality::static_te_um_from_quality`]: half the sum of
    /// the pinion's and the wheel's single-pitch deviations `f_pt`).
    pub static_te_um: [f64; 2],
    /// ISO 1328-1 accuracy grade of all gears, in 0..=12 (`quality`), when given.
    pub quality: Option<u8>,
}

/// Intermediate shaft (between gears 2 and 3).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShaftSpec {
    /// Torsional stiffness k_n, N m/rad, > 0. Given directly
    /// (`torsional_stiffness_nm_per_rad`) or computed from a solid round
    /// shaft, k_n = G pi d^4 / (32 L) with G = E / (2 (1 + nu)), from
    /// `diameter_mm` and `length_mm`.
    pub torsional_stiffness_nm_per_rad: f64,
    /// Shaft damping ratio c_n / (2 sqrt(k_n J_eq)), in [0, 10).
    pub damping_ratio: f64,
}

/// Operating band. Exactly one field is `Some` for a physical design
/// (`speed_rpm`); a dimensionless design has `speed_rpm = None` and an
/// optional `omega1`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Operating {
    /// Dimensionless stage-1 mesh frequency band [lo, hi] (Omega1 = w_mesh1 /
    /// w_n), 0 < lo <= hi; `[operating] omega1`. Dimensionless form only.
    pub omega1: Option<[f64; 2]>,
    /// Input (gear 1) speed band [lo, hi], rpm, 0 < lo <= hi;
    /// `[operating] input_speed_rpm`. Physical form only (required there).
    pub speed_rpm: Option<[f64; 2]>,
}

/// Integration and measurement settings (MODEL.md section 5). Lengths are
/// in stage-1 mesh periods Tp; the solver rounds them up to whole system
/// periods T_sys = Tp z2 / gcd(z2, z3).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Numerics {
    /// Fixed RK4 steps per mesh period Tp (N_p), or automatic. Default
    /// `Fixed(200)` for dimensionless designs, `Auto` for physical ones.
    pub steps_per_period: StepsPerPeriod,
    /// Transient length, in Tp, or automatic. Default `Auto`.
    pub transient: TransientSpec,
    /// Measurement window, in Tp, in [1, 1_000_000]. Default 50.
    pub measure_periods: u32,
    /// Relative tolerance the automatic transient decays to (integrates at
    /// least ln(1/tol)/sigma), in [1e-12, 0.1]. Default 1e-6.
    pub transient_tol: f64,
    /// Upper limit of the automatic transient, in Tp, in [1, 10_000_000].
    /// Default 3000.
    pub transient_cap_periods: u32,
}

/// Steps per mesh period Tp (TOML: an integer in [16, 100000] or `"auto"`)
/// and transient length (TOML `transient_periods`: an integer in
/// [0, 1_000_000] Tp or `"auto"`): the solver's own setting types.
pub use crate::analysis::response::{StepsPerPeriod, Transient as TransientSpec};
pub use crate::design::objective::Directions;

// ---------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------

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
    let raw: RawDesign = toml::from_str(text).map_err(|e| Error::Parse {
        path: origin.to_path_buf(),
        message: e.to_string().trim_end().to_owned(),
    })?;
    check(raw, origin)
}

// ---------------------------------------------------------------------------
// Overrides (`--set TABLE.KEY=VALUE`)
// ---------------------------------------------------------------------------

/// One override of a design value, written `TABLE.KEY=VALUE` (the command
/// line's `--set`), applied to the parsed file before it is deserialized and
/// checked, so an override is validated exactly like the same edit in the file.
///
/// * The key is a dotted path of bare TOML keys (letters, digits, `_`, `-`):
///   `stiffness.harmonics`, `operating.input_speed_rpm`, or a top-level key
///   such as `name`, `teeth`, `phi2`. Tables on the path are created when
///   missing; an array is set whole (`mesh.damping_ratio=[0.05, 0.05]`).
/// * The value is a TOML value: `128`, `0.05`, `true`, `"text"`, `[3000, 9000]`,
///   `{ shape = "rectangular" }` (an inline table replaces the whole table).
///   A bare word that is not valid TOML (letters first, then letters, digits,
///   spaces and `_ - . / + :`) is taken as a string, so `advisor.directions=up`,
///   `numerics.steps_per_period=auto` and `name=EV reducer` need no quotes;
///   TOML's own words win (`true`, `false`, `inf`, `nan`).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOverride {
    arg: String,
    keys: Vec<String>,
    value: toml::Value,
}

impl DesignOverride {
    /// Parse `TABLE.KEY=VALUE`; an [`Error::Invalid`] naming `--set` and the
    /// argument when the key path is empty or malformed or the value is not
    /// a TOML value.
    pub fn parse(arg: &str) -> Result<Self> {
        let bad = |why: String| Error::invalid("--set", format!("`{arg}`"), why);
        let Some((key, value)) = arg.split_once('=') else {
            return Err(bad("TABLE.KEY=VALUE (no `=` found)".into()));
        };
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("TABLE.KEY=VALUE with a non-empty key".into()));
        }
        let keys: Vec<String> = key.split('.').map(|k| k.trim().to_owned()).collect();
        let bare = |k: &str| {
            !k.is_empty()
                && k.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        };
        if let Some(k) = keys.iter().find(|k| !bare(k)) {
            return Err(bad(format!(
                "TABLE.KEY=VALUE with keys of letters, digits, `_` and `-` joined by dots \
                 (set an array whole: key=[a, b]); `{k}` is not such a key"
            )));
        }
        let value = parse_override_value(value.trim()).map_err(|why| {
            bad(format!(
                "TABLE.KEY=VALUE with VALUE a TOML value (a number, true/false, \"text\", \
                 [a, b]) or a bare word; {why}"
            ))
        })?;
        Ok(DesignOverride {
            arg: arg.to_owned(),
            keys,
            value,
        })
    }

    /// The argument as written, `TABLE.KEY=VALUE`.
    pub fn as_str(&self) -> &str {
        &self.arg
    }

    /// The dotted key path, e.g. `stiffness.harmonics`.
    pub fn key(&self) -> String {
        self.keys.join(".")
    }

    /// Set the value in `root`, creating missing tables on the way.
    fn apply(&self, root: &mut toml::Table) -> Result<()> {
        let (last, parents) = self
            .keys
            .split_last()
            .expect("parse keeps one key at least");
        let mut table = root;
        for (depth, k) in parents.iter().enumerate() {
            let entry = table
                .entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = match entry {
                toml::Value::Table(t) => t,
                other => {
                    return Err(Error::invalid(
                        "--set",
                        format!("`{}`", self.arg),
                        format!(
                            "a key path through tables, but `{}` is a {} in the design",
                            self.keys[..=depth].join("."),
                            other.type_str()
                        ),
                    ));
                }
            };
        }
        table.insert(last.clone(), self.value.clone());
        Ok(())
    }
}

impl std::str::FromStr for DesignOverride {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        DesignOverride::parse(s)
    }
}

impl fmt::Display for DesignOverride {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.arg)
    }
}

/// A TOML value, or a bare word as a string; the reason when neither.
fn parse_override_value(text: &str) -> std::result::Result<toml::Value, String> {
    let doc = format!("v = {text}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) if t.len() == 1 => Ok(t.remove("v").expect("the one key")),
        Ok(_) => Err("found more than one value".into()),
        Err(e) => {
            let first = text.chars().next();
            let word = first.is_some_and(char::is_alphabetic)
                && text
                    .chars()
                    .all(|c| c.is_alphanumeric() || " _-./+:".contains(c));
            if word {
                return Ok(toml::Value::String(text.to_owned()));
            }
            if text.is_empty() {
                return Err("the value is empty (write \"\" for an empty string)".into());
            }
            Err(format!("`{text}`: {}", e.message()))
        }
    }
}

/// [`load_design`] with overrides applied in order (later ones win).
pub fn load_design_with(path: &Path, overrides: &[DesignOverride]) -> Result<Design> {
    let text = read_design_text(path)?;
    parse_design_with(&text, path, overrides)
}

/// [`parse_design`] with overrides applied in order (later ones win): the
/// text is parsed into a TOML table, every override sets its value, then the
/// table is deserialized and checked exactly like a file. A problem with an
/// override (unknown key, wrong type, missing keys in a table it created) is
/// an [`Error::Parse`] naming the `--set` argument; a value out of range is
/// the usual [`Error::Invalid`] naming the dotted key. Without overrides this
/// is [`parse_design`].
pub fn parse_design_with(
    text: &str,
    origin: &Path,
    overrides: &[DesignOverride],
) -> Result<Design> {
    if overrides.is_empty() {
        return parse_design(text, origin);
    }
    let parse_error = |message: String| Error::Parse {
        path: origin.to_path_buf(),
        message,
    };
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| parse_error(e.to_string().trim_end().to_owned()))?;
    for o in overrides {
        o.apply(&mut table)?;
    }
    let raw = match RawDesign::deserialize(table) {
        Ok(raw) => raw,
        Err(e) => return Err(attribute(&e, text, origin, overrides)),
    };
    check(raw, origin)
}

/// Blame a deserialization error of an overridden design on the last
/// override whose key path leads to (or through) the offending key; on the
/// file when none does.
fn attribute(
    e: &toml::de::Error,
    text: &str,
    origin: &Path,
    overrides: &[DesignOverride],
) -> Error {
    let message = e.message().trim_end();
    // Display is the message, then "in `a.b`" for the key path (private field).
    let shown = e.to_string();
    let within = shown
        .strip_prefix(message)
        .map(str::trim)
        .and_then(|r| r.strip_prefix("in `"))
        .and_then(|r| r.strip_suffix('`'))
        .unwrap_or("");
    let mut key: Vec<&str> = within.split('.').filter(|k| !k.is_empty()).collect();
    if let Some(rest) = message.strip_prefix("unknown field `")
        && let Some((field, _)) = rest.split_once('`')
    {
        key.push(field);
    }
    let related = |o: &DesignOverride| {
        let n = o.keys.len().min(key.len());
        n > 0 && o.keys[..n].iter().zip(&key[..n]).all(|(a, b)| a == b)
    };
    let place = if within.is_empty() {
        String::new()
    } else {
        format!(" (in `{within}`)")
    };
    if let Some(o) = overrides.iter().rev().find(|o| related(o)) {
        return Error::Parse {
            path: origin.to_path_buf(),
            message: format!("--set `{}`: {message}{place}", o.arg),
        };
    }
    // The file's own mistake: report it as for the file alone, with its line.
    match toml::from_str::<RawDesign>(text) {
        Err(file) => Error::Parse {
            path: origin.to_path_buf(),
            message: file.to_string().trim_end().to_owned(),
        },
        Ok(_) => Error::Parse {
            path: origin.to_path_buf(),
            message: format!("with the --set overrides: {message}{place}"),
        },
    }
}

// ---------------------------------------------------------------------------
// Raw (as written) types
// ---------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesign {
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
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDimensionless {
    w11: f64,
    w22: f64,
    w33: f64,
    w13: f64,
    w23: f64,
    w31: f64,
    w32: f64,
    zeta: Option<f64>,
    zeta11: Option<f64>,
    zeta22: Option<f64>,
    zeta33: Option<f64>,
    zeta13: Option<f64>,
    zeta23: Option<f64>,
    zeta31: Option<f64>,
    zeta32: Option<f64>,
    f1: f64,
    f2: f64,
    e1: f64,
    e2: f64,
    backlash2: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStiffness {
    shape: Option<String>,
    contact_ratio: Option<Vec<f64>>,
    double_to_single: Option<OneOrList>,
    harmonics: Option<IntOrWord>,
    samples: Option<i64>,
    a: Option<Vec<Vec<f64>>>,
    b: Option<Vec<Vec<f64>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGears {
    module_mm: Vec<f64>,
    pressure_angle_deg: f64,
    face_width_mm: Vec<f64>,
    profile_shift: Vec<f64>,
    bore_diameter_mm: Vec<f64>,
    inertia_kg_mm2: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    youngs_modulus_mpa: f64,
    poisson: f64,
    density_kg_m3: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    backlash_mm: Vec<f64>,
    damping_ratio: Vec<f64>,
    static_te_um: Option<Vec<f64>>,
    quality: Option<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRating {
    sigma_hlim_mpa: OneOrList,
    sigma_flim_mpa: OneOrList,
    application_factor: Option<f64>,
    face_load_factor: Option<f64>,
    s_hmin: Option<f64>,
    s_fmin: Option<f64>,
    surface_hardened: Option<bool>,
    contact_loss_threshold: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShaft {
    torsional_stiffness_nm_per_rad: Option<f64>,
    diameter_mm: Option<f64>,
    length_mm: Option<f64>,
    damping_ratio: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOperating {
    omega1: Option<Vec<f64>>,
    input_torque_nm: Option<f64>,
    input_speed_rpm: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNumerics {
    steps_per_period: Option<IntOrWord>,
    transient_periods: Option<IntOrWord>,
    measure_periods: Option<i64>,
    transient_tol: Option<f64>,
    transient_cap_periods: Option<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    state: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    allowable_bending_mpa: Option<f64>,
    allowable_contact_mpa: Option<f64>,
    load_factor: Option<f64>,
    face_width_to_module: Option<Vec<f64>>,
    module_mm: Option<Vec<f64>>,
    face_width_mm: Option<Vec<f64>>,
    centre_distance_max_mm: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAdvisor {
    speeds: Option<IntOrWord>,
    directions: Option<String>,
    objective_tol_pct: Option<f64>,
    reduction_tol_pp: Option<f64>,
    max_speeds: Option<i64>,
    prefer_hunting: Option<bool>,
    tie_tolerance_pct: Option<f64>,
    weights: Option<Vec<f64>>,
    threshold: Option<f64>,
    spread_threshold_pct: Option<f64>,
    grid_points: Option<i64>,
    mounting_tolerance_deg: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPhasing {
    positions: Option<i64>,
    layout_angle_deg: Option<f64>,
}

/// An integer or a word (checked later against `"auto"`, so the message can
/// name the key).
enum IntOrWord {
    Int(i64),
    Word(String),
}

impl<'de> Deserialize<'de> for IntOrWord {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = IntOrWord;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an integer or the string \"auto\"")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<IntOrWord, E> {
                Ok(IntOrWord::Int(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<IntOrWord, E> {
                i64::try_from(v)
                    .map(IntOrWord::Int)
                    .map_err(|_| E::invalid_value(Unexpected::Unsigned(v), &self))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<IntOrWord, E> {
                Ok(IntOrWord::Word(v.to_owned()))
            }
        }
        d.deserialize_any(V)
    }
}

/// A number (meaning "the same for every stage") or an array of numbers.
enum OneOrList {
    One(f64),
    List(Vec<f64>),
}

impl<'de> Deserialize<'de> for OneOrList {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OneOrList;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<OneOrList, E> {
                Ok(OneOrList::One(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<OneOrList, E> {
                Ok(OneOrList::One(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<OneOrList, E> {
                Ok(OneOrList::One(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<OneOrList, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(OneOrList::List(v))
            }
        }
        d.deserialize_any(V)
    }
}

// ---------------------------------------------------------------------------
// Checking
// ---------------------------------------------------------------------------

/// A structural problem (missing key, mixed forms, key not used with this
/// choice): reported like a parse error, against the file.
fn structural(origin: &Path, message: impl Into<String>) -> Error {
    Error::Parse {
        path: origin.to_path_buf(),
        message: message.into(),
    }
}

fn missing(origin: &Path, key: &str, why: &str) -> Error {
    structural(origin, format!("missing key `{key}` ({why})"))
}

/// `value` finite and in an interval whose ends may be open; `note` is
/// appended to the expected range.
fn check_interval(
    field: &str,
    value: f64,
    (lo, lo_closed): (f64, bool),
    (hi, hi_closed): (f64, bool),
) -> Result<f64> {
    let above = if lo_closed { value >= lo } else { value > lo };
    let below = if hi_closed { value <= hi } else { value < hi };
    if value.is_finite() && above && below {
        Ok(value)
    } else {
        let (l, r) = (
            if lo_closed { '[' } else { '(' },
            if hi_closed { ']' } else { ')' },
        );
        Err(Error::invalid(
            field,
            value,
            format!("a number in {l}{lo}, {hi}{r}"),
        ))
    }
}

/// Damping ratios: [0, 10).
fn check_damping(field: &str, value: f64) -> Result<f64> {
    check_interval(field, value, (0.0, true), (10.0, false))
}

fn check_finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(field, value, "a finite number"))
    }
}

fn check_int(field: &str, value: i64, (lo, hi): (u32, u32)) -> Result<u32> {
    if value >= i64::from(lo) && value <= i64::from(hi) {
        Ok(value as u32)
    } else {
        Err(Error::invalid(
            field,
            value,
            format!("an integer in [{lo}, {hi}]"),
        ))
    }
}

fn check_contact_ratio(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 1.0 && value <= 2.0 {
        Ok(value)
    } else if value.is_finite() && value <= 1.0 {
        Err(Error::invalid(
            field,
            value,
            "a number in (1, 2]: spur gears need a contact ratio eps >= 1 for continuous \
             tooth action, and eps = 1 leaves no double-contact zone",
        ))
    } else {
        Err(Error::invalid(
            field,
            value,
            "a number in (1, 2]: the rectangular shape has one double-contact zone per mesh \
             cycle (eps > 2 would mean triple contact)",
        ))
    }
}

fn fmt_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    format!("[{}]", items.join(", "))
}

/// Exactly `N` numbers, each passing `check` under the name `field[i]`.
fn each<const N: usize>(
    field: &str,
    v: Vec<f64>,
    check: impl Fn(&str, f64) -> Result<f64>,
) -> Result<[f64; N]> {
    let len = v.len();
    let arr: [f64; N] = v.try_into().map_err(|v: Vec<f64>| {
        Error::invalid(
            field,
            fmt_list(&v),
            format!("an array of {N} numbers (got {len})"),
        )
    })?;
    for (i, x) in arr.iter().enumerate() {
        check(&format!("{field}[{i}]"), *x)?;
    }
    Ok(arr)
}

/// A band [lo, hi] with 0 < lo <= hi.
fn check_band(field: &str, v: Vec<f64>) -> Result<[f64; 2]> {
    let band = each::<2>(field, v, check_positive)?;
    if band[0] <= band[1] {
        Ok(band)
    } else {
        Err(Error::invalid(
            field,
            fmt_list(&band),
            "a band [lo, hi] with 0 < lo <= hi",
        ))
    }
}

fn check_harmonics(v: Option<IntOrWord>, physical: bool) -> Result<Harmonics> {
    match v {
        Some(v) => Ok(
            match int_or_auto("stiffness.harmonics", v, (0, MAX_HARMONICS as u32))? {
                Some(h) => Harmonics::Fixed(h as usize),
                None => Harmonics::Auto,
            },
        ),
        None if physical => Ok(Harmonics::Auto),
        None => Ok(Harmonics::Fixed(DEFAULT_HARMONICS)),
    }
}

/// Convert the raw file contents into a checked [`Design`].
fn check(raw: RawDesign, origin: &Path) -> Result<Design> {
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
    let initial_state = match raw.initial {
        None => [0.0; 6],
        Some(init) => each::<6>("initial.state", init.state, check_finite)?,
    };
    let (spline_positions, layout_angle_deg) = match raw.phasing {
        None => (None, None),
        Some(p) => (
            p.positions
                .map(|n| check_int("phasing.positions", n, (1, 100_000)))
                .transpose()?,
            p.layout_angle_deg
                .map(|v| {
                    check_interval("phasing.layout_angle_deg", v, (-360.0, true), (360.0, true))
                })
                .transpose()?,
        ),
    };

    let physical_sections: Vec<&str> = [
        ("gears", raw.gears.is_some()),
        ("material", raw.material.is_some()),
        ("mesh", raw.mesh.is_some()),
        ("shaft", raw.shaft.is_some()),
    ]
    .into_iter()
    .filter_map(|(name, present)| present.then_some(name))
    .collect();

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
            let form = DesignForm::Dimensionless(check_dimensionless(dim, stiffness, origin)?);
            let operating = check_operating_dimensionless(raw.operating, origin)?;
            (form, operating, false)
        }
        None => {
            if physical_sections.is_empty() {
                return Err(structural(
                    origin,
                    "no design data: give either a [dimensionless] section or the physical \
                     sections [gears], [material], [mesh] and [shaft]",
                ));
            }
            let need = |name: &str| {
                structural(
                    origin,
                    format!(
                        "missing section [{name}]: a physical design needs [gears], \
                         [material], [mesh] and [shaft] (found [{}])",
                        physical_sections.join("], [")
                    ),
                )
            };
            let gears = raw.gears.ok_or_else(|| need("gears"))?;
            let material = raw.material.ok_or_else(|| need("material"))?;
            let mesh = raw.mesh.ok_or_else(|| need("mesh"))?;
            let shaft = raw.shaft.ok_or_else(|| need("shaft"))?;
            let material = check_material(material)?;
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
            });
            (form, operating, true)
        }
    };

    let numerics = check_numerics(raw.numerics, physical)?;
    let limits = check_limits(raw.limits)?;
    let advisor = check_advisor(raw.advisor)?;
    let rating = check_rating(raw.rating, physical)?;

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
    })
}

fn check_limits(raw: Option<RawLimits>) -> Result<LimitsSpec> {
    let Some(r) = raw else {
        return Ok(LimitsSpec::default());
    };
    let pos = |name: &str, v: Option<f64>| {
        v.map(|x| check_positive(&format!("limits.{name}"), x))
            .transpose()
    };
    let band = |name: &str, v: Option<Vec<f64>>| {
        v.map(|x| check_band(&format!("limits.{name}"), x))
            .transpose()
    };
    Ok(LimitsSpec {
        allowable_bending_mpa: pos("allowable_bending_mpa", r.allowable_bending_mpa)?,
        allowable_contact_mpa: pos("allowable_contact_mpa", r.allowable_contact_mpa)?,
        load_factor: r
            .load_factor
            .map(|x| check_interval("limits.load_factor", x, (1.0, true), (10.0, true)))
            .transpose()?,
        face_width_to_module: band("face_width_to_module", r.face_width_to_module)?,
        module_mm: band("module_mm", r.module_mm)?,
        face_width_mm: band("face_width_mm", r.face_width_mm)?,
        centre_distance_max_mm: pos("centre_distance_max_mm", r.centre_distance_max_mm)?,
    })
}

fn check_advisor(raw: Option<RawAdvisor>) -> Result<AdvisorSpec> {
    let d = AdvisorSpec::default();
    let Some(r) = raw else { return Ok(d) };
    let weights = match r.weights {
        None => d.weights,
        Some(w) => {
            let w = each::<6>("advisor.weights", w, check_non_negative)?;
            if w.iter().all(|x| *x == 0.0) {
                return Err(Error::invalid(
                    "advisor.weights",
                    format!("{w:?}"),
                    "at least one weight > 0",
                ));
            }
            w
        }
    };
    let pct = |field: &str, v: Option<f64>, dflt: f64| -> Result<f64> {
        v.map(|v| check_interval(field, v, (0.0, false), (100.0, true)))
            .transpose()
            .map(|v| v.unwrap_or(dflt))
    };
    let directions = match r.directions {
        None => d.directions,
        Some(w) => Directions::parse(&w).ok_or_else(|| {
            Error::invalid(
                "advisor.directions",
                format!("{w:?}"),
                "one of \"both\", \"up\", \"down\", \"independent\"",
            )
        })?,
    };
    Ok(AdvisorSpec {
        speeds: match r.speeds {
            None => d.speeds,
            Some(v) => int_or_auto("advisor.speeds", v, (1, 2049))?.map(|v| v as usize),
        },
        directions,
        objective_tol_pct: pct(
            "advisor.objective_tol_pct",
            r.objective_tol_pct,
            d.objective_tol_pct,
        )?,
        reduction_tol_pp: pct(
            "advisor.reduction_tol_pp",
            r.reduction_tol_pp,
            d.reduction_tol_pp,
        )?,
        prefer_hunting: r.prefer_hunting.unwrap_or(d.prefer_hunting),
        tie_tolerance_pct: r
            .tie_tolerance_pct
            .map(|v| check_interval("advisor.tie_tolerance_pct", v, (0.0, true), (100.0, true)))
            .transpose()?
            .unwrap_or(d.tie_tolerance_pct),
        max_speeds: r
            .max_speeds
            .map(|v| check_int("advisor.max_speeds", v, (3, 2049)))
            .transpose()?
            .map_or(d.max_speeds, |v| v as usize),
        weights,
        threshold: r
            .threshold
            .map(|v| check_interval("advisor.threshold", v, (0.0, false), (1.0, true)))
            .transpose()?
            .unwrap_or(d.threshold),
        spread_threshold_pct: r
            .spread_threshold_pct
            .map(|v| {
                check_interval(
                    "advisor.spread_threshold_pct",
                    v,
                    (0.0, false),
                    (100.0, true),
                )
            })
            .transpose()?
            .unwrap_or(d.spread_threshold_pct),
        grid_points: r
            .grid_points
            .map(|v| check_int("advisor.grid_points", v, (3, 1000)))
            .transpose()?
            .map_or(d.grid_points, |v| v as usize),
        mounting_tolerance_deg: r
            .mounting_tolerance_deg
            .map(|v| {
                check_interval(
                    "advisor.mounting_tolerance_deg",
                    v,
                    (0.0, true),
                    (10.0, true),
                )
            })
            .transpose()?
            .unwrap_or(d.mounting_tolerance_deg),
    })
}

fn check_dimensionless(
    d: RawDimensionless,
    stiffness: StiffnessSpec,
    origin: &Path,
) -> Result<DimensionlessSpec> {
    let pos = |name: &str, v: f64| check_positive(&format!("dimensionless.{name}"), v);
    let nonneg = |name: &str, v: f64| check_non_negative(&format!("dimensionless.{name}"), v);

    let zeta_all = d
        .zeta
        .map(|z| check_damping("dimensionless.zeta", z))
        .transpose()?;
    let zeta = |name: &str, v: Option<f64>| -> Result<f64> {
        match (v, zeta_all) {
            (Some(v), _) => check_damping(&format!("dimensionless.{name}"), v),
            (None, Some(all)) => Ok(all),
            (None, None) => Err(missing(
                origin,
                &format!("dimensionless.{name}"),
                "give `zeta` for every damping ratio, or all seven of zeta11, zeta22, \
                 zeta33, zeta13, zeta23, zeta31, zeta32",
            )),
        }
    };

    Ok(DimensionlessSpec {
        w11: pos("w11", d.w11)?,
        w22: pos("w22", d.w22)?,
        w33: pos("w33", d.w33)?,
        w13: nonneg("w13", d.w13)?,
        w23: nonneg("w23", d.w23)?,
        w31: pos("w31", d.w31)?,
        w32: pos("w32", d.w32)?,
        zeta: Zetas {
            z11: zeta("zeta11", d.zeta11)?,
            z22: zeta("zeta22", d.zeta22)?,
            z33: zeta("zeta33", d.zeta33)?,
            z13: zeta("zeta13", d.zeta13)?,
            z23: zeta("zeta23", d.zeta23)?,
            z31: zeta("zeta31", d.zeta31)?,
            z32: zeta("zeta32", d.zeta32)?,
        },
        f1: nonneg("f1", d.f1)?,
        f2: nonneg("f2", d.f2)?,
        e1: nonneg("e1", d.e1)?,
        e2: nonneg("e2", d.e2)?,
        backlash2: match d.backlash2 {
            None => 1.0,
            Some(v) => pos("backlash2", v)?,
        },
        stiffness,
    })
}

fn check_stiffness(
    raw: Option<RawStiffness>,
    physical: bool,
    origin: &Path,
) -> Result<StiffnessSpec> {
    let Some(s) = raw else {
        return if physical {
            Ok(StiffnessSpec::PotentialEnergy {
                harmonics: Harmonics::Auto,
                samples: DEFAULT_PE_SAMPLES,
            })
        } else {
            Err(structural(
                origin,
                "missing section [stiffness]: a dimensionless design must give \
                 stiffness.shape = \"rectangular\" or \"fourier\"",
            ))
        };
    };
    let shape = match s.shape.as_deref() {
        Some(shape) => shape,
        None if physical => "potential-energy",
        None => {
            return Err(missing(
                origin,
                "stiffness.shape",
                "required in dimensionless form: \"rectangular\" or \"fourier\"",
            ));
        }
    };
    let unused = |key: &str, present: bool| -> Result<()> {
        if present {
            Err(structural(
                origin,
                format!("key `stiffness.{key}` is not used with stiffness.shape = \"{shape}\""),
            ))
        } else {
            Ok(())
        }
    };

    match shape {
        "rectangular" => {
            unused("samples", s.samples.is_some())?;
            unused("a", s.a.is_some())?;
            unused("b", s.b.is_some())?;
            let contact_ratio = match s.contact_ratio {
                Some(v) => Some(each::<2>(
                    "stiffness.contact_ratio",
                    v,
                    check_contact_ratio,
                )?),
                None if physical => None,
                None => {
                    return Err(missing(
                        origin,
                        "stiffness.contact_ratio",
                        "required for shape = \"rectangular\" in dimensionless form; a \
                         physical design computes it from the gear geometry",
                    ));
                }
            };
            let ratio = |f: &str, v: f64| check_range(f, v, 1.0, 10.0);
            let double_to_single = match s.double_to_single {
                Some(OneOrList::One(v)) => {
                    let v = ratio("stiffness.double_to_single", v)?;
                    [v, v]
                }
                Some(OneOrList::List(v)) => each::<2>("stiffness.double_to_single", v, ratio)?,
                None => {
                    return Err(missing(
                        origin,
                        "stiffness.double_to_single",
                        "required for shape = \"rectangular\": k_double/k_single, a number \
                         or one per stage",
                    ));
                }
            };
            Ok(StiffnessSpec::Rectangular {
                contact_ratio,
                double_to_single,
                harmonics: check_harmonics(s.harmonics, physical)?,
            })
        }
        "fourier" => {
            unused("contact_ratio", s.contact_ratio.is_some())?;
            unused("double_to_single", s.double_to_single.is_some())?;
            unused("harmonics", s.harmonics.is_some())?;
            unused("samples", s.samples.is_some())?;
            let why = "required for shape = \"fourier\": one array of coefficients per stage";
            let a = s.a.ok_or_else(|| missing(origin, "stiffness.a", why))?;
            let b = s.b.ok_or_else(|| missing(origin, "stiffness.b", why))?;
            let a = check_coefficients("stiffness.a", a)?;
            let b = check_coefficients("stiffness.b", b)?;
            for stage in 0..2 {
                check_fourier_stage(stage, &a[stage], &b[stage])?;
            }
            Ok(StiffnessSpec::Fourier { a, b })
        }
        "potential-energy" => {
            if !physical {
                return Err(Error::invalid(
                    "stiffness.shape",
                    "\"potential-energy\"",
                    "\"rectangular\" or \"fourier\" in dimensionless form (the potential \
                     energy method needs the gear geometry of a physical design)",
                ));
            }
            unused("contact_ratio", s.contact_ratio.is_some())?;
            unused("double_to_single", s.double_to_single.is_some())?;
            unused("a", s.a.is_some())?;
            unused("b", s.b.is_some())?;
            let samples = match s.samples {
                None => DEFAULT_PE_SAMPLES,
                Some(n) => check_int(
                    "stiffness.samples",
                    n,
                    (MIN_PE_SAMPLES as u32, MAX_PE_SAMPLES as u32),
                )? as usize,
            };
            Ok(StiffnessSpec::PotentialEnergy {
                harmonics: check_harmonics(s.harmonics, physical)?,
                samples,
            })
        }
        other => Err(Error::invalid(
            "stiffness.shape",
            format!("{other:?}"),
            "one of \"rectangular\", \"potential-energy\" (physical form), \"fourier\"",
        )),
    }
}

/// Two stages of at most 64 finite coefficients.
fn check_coefficients(field: &str, v: Vec<Vec<f64>>) -> Result<[Vec<f64>; 2]> {
    let stages = v.len();
    let [s1, s2]: [Vec<f64>; 2] = v.try_into().map_err(|_| {
        Error::invalid(
            field,
            format!("{stages} arrays"),
            "two arrays of coefficients, [[stage 1 ...], [stage 2 ...]]",
        )
    })?;
    for (i, stage) in [&s1, &s2].into_iter().enumerate() {
        if stage.len() > MAX_HARMONICS {
            return Err(Error::invalid(
                format!("{field}[{i}]"),
                format!("{} coefficients", stage.len()),
                format!("at most {MAX_HARMONICS} coefficients"),
            ));
        }
        for (s, x) in stage.iter().enumerate() {
            check_finite(&format!("{field}[{i}][{s}]"), *x)?;
        }
    }
    Ok([s1, s2])
}

/// Same length of a and b, and g(psi) = 1 + sum(...) > 0 on a fine grid
/// (a negative mesh stiffness is not physical and would drive the model
/// unstable).
fn check_fourier_stage(stage: usize, a: &[f64], b: &[f64]) -> Result<()> {
    if a.len() != b.len() {
        return Err(Error::invalid(
            format!("stiffness.b[{stage}]"),
            format!("{} coefficients", b.len()),
            format!("as many coefficients as stiffness.a[{stage}] ({})", a.len()),
        ));
    }
    const GRID: usize = 4096;
    let (mut g_min, mut psi_min) = (f64::INFINITY, 0.0);
    for k in 0..GRID {
        let psi = k as f64 / GRID as f64;
        let g = 1.0
            + a.iter()
                .zip(b)
                .enumerate()
                .map(|(s, (a, b))| {
                    let x = std::f64::consts::TAU * (s + 1) as f64 * psi;
                    a * x.cos() + b * x.sin()
                })
                .sum::<f64>();
        if g < g_min {
            (g_min, psi_min) = (g, psi);
        }
    }
    if g_min > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            format!("stiffness.a[{stage}], stiffness.b[{stage}]"),
            format!("coefficients giving g(psi = {psi_min:.4}) = {g_min:.4}"),
            "coefficients with g(psi) = 1 + sum_s (a_s cos 2 pi s psi + b_s sin 2 pi s psi) > 0 \
             for all psi (mesh stiffness must stay positive)",
        ))
    }
}

fn check_gears(g: RawGears, teeth: &[u32; 4]) -> Result<GearsSpec> {
    let module_mm = each::<2>("gears.module_mm", g.module_mm, check_positive)?;
    let pressure_angle_deg =
        check_range("gears.pressure_angle_deg", g.pressure_angle_deg, 10.0, 35.0)?;
    let face_width_mm = each::<2>("gears.face_width_mm", g.face_width_mm, check_positive)?;
    let profile_shift = each::<4>("gears.profile_shift", g.profile_shift, |f, v| {
        check_range(f, v, -1.0, 1.0)
    })?;
    let bore_diameter_mm = each::<4>("gears.bore_diameter_mm", g.bore_diameter_mm, check_positive)?;
    for (i, &bore) in bore_diameter_mm.iter().enumerate() {
        // Standard dedendum 1.25 m: root diameter m (z - 2.5 + 2x).
        let m = module_mm[i / 2];
        let root = m * (f64::from(teeth[i]) - 2.5 + 2.0 * profile_shift[i]);
        if bore >= root {
            return Err(Error::invalid(
                format!("gears.bore_diameter_mm[{i}]"),
                bore,
                format!(
                    "a number in (0, {root}): below the root diameter of gear {} \
                     (m (z - 2.5 + 2x), mm)",
                    i + 1
                ),
            ));
        }
    }
    let inertia_kg_mm2 = g
        .inertia_kg_mm2
        .map(|v| each::<4>("gears.inertia_kg_mm2", v, check_positive))
        .transpose()?;
    Ok(GearsSpec {
        module_mm,
        pressure_angle_deg,
        face_width_mm,
        profile_shift,
        bore_diameter_mm,
        inertia_kg_mm2,
    })
}

fn check_material(m: RawMaterial) -> Result<MaterialSpec> {
    Ok(MaterialSpec {
        youngs_modulus_mpa: check_positive("material.youngs_modulus_mpa", m.youngs_modulus_mpa)?,
        poisson: check_interval("material.poisson", m.poisson, (0.0, false), (0.5, false))?,
        density_kg_m3: check_positive("material.density_kg_m3", m.density_kg_m3)?,
    })
}

fn check_mesh(m: RawMesh, teeth: &[u32; 4], gears: &GearsSpec) -> Result<MeshSpec> {
    let quality = m
        .quality
        .map(|q| check_int("mesh.quality", q, (0, 12)).map(|q| q as u8))
        .transpose()?;
    let static_te_um = match (m.static_te_um, quality) {
        (Some(v), _) => each::<2>("mesh.static_te_um", v, check_non_negative)?,
        (None, Some(q)) => {
            use crate::rating::quality::{QualityGrade, ToothSize, static_te_um_from_quality};
            let grade = QualityGrade::new(q)?;
            let size = |i: usize| {
                let m = gears.module_mm[i / 2];
                ToothSize::new(m * teeth[i] as f64, m).map_err(|e| match e {
                    Error::Invalid {
                        value, expected, ..
                    } => Error::invalid(
                        format!("mesh.quality (gear {} of d = {value} mm)", i + 1),
                        q,
                        format!("a gear size the ISO 1328-1 formulas cover: {expected}"),
                    ),
                    other => other,
                })
            };
            [
                static_te_um_from_quality(grade, &size(0)?, &size(1)?),
                static_te_um_from_quality(grade, &size(2)?, &size(3)?),
            ]
        }
        (None, None) => {
            return Err(Error::invalid(
                "mesh.static_te_um",
                "missing",
                "two amplitudes in um, or mesh.quality = an ISO 1328-1 grade in 0..=12",
            ));
        }
    };
    Ok(MeshSpec {
        backlash_mm: each::<2>("mesh.backlash_mm", m.backlash_mm, check_positive)?,
        damping_ratio: each::<2>("mesh.damping_ratio", m.damping_ratio, check_damping)?,
        static_te_um,
        quality,
    })
}

fn check_rating(raw: Option<RawRating>, physical: bool) -> Result<Option<RatingSpec>> {
    let Some(r) = raw else { return Ok(None) };
    if !physical {
        return Err(Error::invalid(
            "rating",
            "a [rating] section",
            "a physical design (the rating needs the gear geometry)",
        ));
    }
    let four = |field: &str, v: OneOrList, hi: f64| -> Result<[f64; 4]> {
        let c = |f: &str, x: f64| check_interval(f, x, (1.0, true), (hi, true));
        match v {
            OneOrList::One(x) => Ok([c(field, x)?; 4]),
            OneOrList::List(v) => each::<4>(field, v, c),
        }
    };
    let opt = |field: &str, v: Option<f64>, lo: (f64, bool), hi: (f64, bool), d: f64| {
        v.map(|x| check_interval(field, x, lo, hi))
            .transpose()
            .map(|x| x.unwrap_or(d))
    };
    Ok(Some(RatingSpec {
        sigma_hlim_mpa: four("rating.sigma_hlim_mpa", r.sigma_hlim_mpa, 5000.0)?,
        sigma_flim_mpa: four("rating.sigma_flim_mpa", r.sigma_flim_mpa, 2000.0)?,
        application_factor: opt(
            "rating.application_factor",
            r.application_factor,
            (1.0, true),
            (10.0, true),
            1.0,
        )?,
        face_load_factor: opt(
            "rating.face_load_factor",
            r.face_load_factor,
            (1.0, true),
            (10.0, true),
            1.0,
        )?,
        s_hmin: opt("rating.s_hmin", r.s_hmin, (0.0, false), (10.0, true), 1.0)?,
        s_fmin: opt("rating.s_fmin", r.s_fmin, (0.0, false), (10.0, true), 1.4)?,
        surface_hardened: r.surface_hardened.unwrap_or(true),
        contact_loss_threshold: opt(
            "rating.contact_loss_threshold",
            r.contact_loss_threshold,
            (0.0, true),
            (1.0, true),
            0.0,
        )?,
    }))
}

fn check_shaft(s: RawShaft, material: &MaterialSpec, origin: &Path) -> Result<ShaftSpec> {
    let damping_ratio = check_damping("shaft.damping_ratio", s.damping_ratio)?;
    let torsional_stiffness_nm_per_rad =
        match (s.torsional_stiffness_nm_per_rad, s.diameter_mm, s.length_mm) {
            (Some(k), None, None) => check_positive("shaft.torsional_stiffness_nm_per_rad", k)?,
            (None, Some(d), Some(l)) => {
                let d = check_positive("shaft.diameter_mm", d)?;
                let l = check_positive("shaft.length_mm", l)?;
                let g_mpa = material.youngs_modulus_mpa / (2.0 * (1.0 + material.poisson));
                // N mm/rad -> N m/rad.
                g_mpa * std::f64::consts::PI * d.powi(4) / (32.0 * l) * 1e-3
            }
            (Some(_), _, _) => {
                return Err(structural(
                    origin,
                    "shaft given two ways: give either `shaft.torsional_stiffness_nm_per_rad` or \
                 `shaft.diameter_mm` + `shaft.length_mm`, not both",
                ));
            }
            (None, Some(_), None) => {
                return Err(missing(
                    origin,
                    "shaft.length_mm",
                    "needed with shaft.diameter_mm",
                ));
            }
            (None, None, Some(_)) => {
                return Err(missing(
                    origin,
                    "shaft.diameter_mm",
                    "needed with shaft.length_mm",
                ));
            }
            (None, None, None) => {
                return Err(missing(
                    origin,
                    "shaft.torsional_stiffness_nm_per_rad",
                    "or give shaft.diameter_mm + shaft.length_mm",
                ));
            }
        };
    Ok(ShaftSpec {
        torsional_stiffness_nm_per_rad,
        damping_ratio,
    })
}

fn check_operating_dimensionless(raw: Option<RawOperating>, origin: &Path) -> Result<Operating> {
    let Some(op) = raw else {
        return Ok(Operating {
            omega1: None,
            speed_rpm: None,
        });
    };
    for (key, present) in [
        ("input_torque_nm", op.input_torque_nm.is_some()),
        ("input_speed_rpm", op.input_speed_rpm.is_some()),
    ] {
        if present {
            return Err(structural(
                origin,
                format!(
                    "key `operating.{key}` belongs to the physical form; a dimensionless \
                     design gives its load as dimensionless.f1/f2 and its band as \
                     operating.omega1"
                ),
            ));
        }
    }
    Ok(Operating {
        omega1: op
            .omega1
            .map(|v| check_band("operating.omega1", v))
            .transpose()?,
        speed_rpm: None,
    })
}

fn check_operating_physical(raw: Option<RawOperating>, origin: &Path) -> Result<(f64, Operating)> {
    let why = "required in physical form";
    let op = raw.ok_or_else(|| {
        structural(
            origin,
            "missing section [operating]: a physical design needs operating.input_torque_nm \
             and operating.input_speed_rpm",
        )
    })?;
    if op.omega1.is_some() {
        return Err(structural(
            origin,
            "key `operating.omega1` belongs to the dimensionless form; a physical design \
             gives its band as operating.input_speed_rpm",
        ));
    }
    let torque = op
        .input_torque_nm
        .ok_or_else(|| missing(origin, "operating.input_torque_nm", why))?;
    let speed = op
        .input_speed_rpm
        .ok_or_else(|| missing(origin, "operating.input_speed_rpm", why))?;
    Ok((
        check_positive("operating.input_torque_nm", torque)?,
        Operating {
            omega1: None,
            speed_rpm: Some(check_band("operating.input_speed_rpm", speed)?),
        },
    ))
}

fn int_or_auto(field: &str, v: IntOrWord, range: (u32, u32)) -> Result<Option<u32>> {
    let expected = || format!("an integer in [{}, {}] or \"auto\"", range.0, range.1);
    match v {
        IntOrWord::Word(w) if w == "auto" => Ok(None),
        IntOrWord::Word(w) => Err(Error::invalid(field, format!("{w:?}"), expected())),
        IntOrWord::Int(n) => check_int(field, n, range)
            .map(Some)
            .map_err(|_| Error::invalid(field, n, expected())),
    }
}

fn check_numerics(raw: Option<RawNumerics>, physical: bool) -> Result<Numerics> {
    let n = raw.unwrap_or(RawNumerics {
        steps_per_period: None,
        transient_periods: None,
        measure_periods: None,
        transient_tol: None,
        transient_cap_periods: None,
    });
    let steps_per_period = match n.steps_per_period {
        None if physical => StepsPerPeriod::Auto,
        None => StepsPerPeriod::Fixed(DEFAULT_STEPS_PER_PERIOD),
        Some(v) => int_or_auto("numerics.steps_per_period", v, STEPS_PER_PERIOD_RANGE)?
            .map_or(StepsPerPeriod::Auto, StepsPerPeriod::Fixed),
    };
    let transient = match n.transient_periods {
        None => TransientSpec::Auto,
        Some(v) => int_or_auto("numerics.transient_periods", v, TRANSIENT_PERIODS_RANGE)?
            .map_or(TransientSpec::Auto, TransientSpec::Fixed),
    };
    Ok(Numerics {
        steps_per_period,
        transient,
        measure_periods: match n.measure_periods {
            None => DEFAULT_MEASURE_PERIODS,
            Some(v) => check_int("numerics.measure_periods", v, MEASURE_PERIODS_RANGE)?,
        },
        transient_tol: match n.transient_tol {
            None => DEFAULT_TRANSIENT_TOL,
            Some(v)
                if v.is_finite()
                    && (TRANSIENT_TOL_RANGE.0..=TRANSIENT_TOL_RANGE.1).contains(&v) =>
            {
                v
            }
            Some(v) => {
                return Err(Error::invalid(
                    "numerics.transient_tol",
                    format!("{v:e}"),
                    "a number in [1e-12, 0.1] (below 1e-12 the transient cannot be told from rounding)",
                ));
            }
        },
        transient_cap_periods: match n.transient_cap_periods {
            None => DEFAULT_TRANSIENT_CAP_PERIODS,
            Some(v) => check_int(
                "numerics.transient_cap_periods",
                v,
                TRANSIENT_CAP_PERIODS_RANGE,
            )?,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::path::PathBuf;

    const TABLE2: &str = include_str!("../designs/paper-table2.toml");

    fn designs_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("designs")
    }

    fn parse(text: &str) -> Result<Design> {
        parse_design(text, Path::new("test.toml"))
    }

    /// The error message of a design that must fail.
    fn err(text: &str) -> String {
        match parse(text) {
            Ok(d) => panic!("expected an error, parsed {d:?}"),
            Err(e) => e.to_string(),
        }
    }

    /// Replace exactly one occurrence of `from` in `text`.
    fn edit(text: &str, from: &str, to: &str) -> String {
        assert_eq!(text.matches(from).count(), 1, "`{from}` must occur once");
        text.replacen(from, to, 1)
    }

    /// The builtin design with its `[stiffness]` section body replaced.
    fn with_stiffness(body: &str) -> String {
        let start = BUILTIN_PAPER_DESIGN.find("[stiffness]\n").unwrap();
        let end = BUILTIN_PAPER_DESIGN.find("[numerics]").unwrap();
        format!(
            "{}[stiffness]\n{body}\n{}",
            &BUILTIN_PAPER_DESIGN[..start],
            &BUILTIN_PAPER_DESIGN[end..]
        )
    }

    fn assert_contains(message: &str, parts: &[&str]) {
        for p in parts {
            assert!(message.contains(p), "`{p}` not in message: {message}");
        }
    }

    fn dimensionless(d: &Design) -> &DimensionlessSpec {
        match &d.form {
            DesignForm::Dimensionless(s) => s,
            other => panic!("expected dimensionless form, got {other:?}"),
        }
    }

    fn physical(d: &Design) -> &PhysicalSpec {
        match &d.form {
            DesignForm::Physical(s) => s,
            other => panic!("expected physical form, got {other:?}"),
        }
    }

    #[test]
    fn paper_40_20_parses() {
        let d = load_design(&designs_dir().join("paper-40-20.toml")).unwrap();
        assert_eq!(d.name, "paper, z2/z3 = 40/20");
        assert_eq!(d.teeth, [21, 40, 20, 27]);
        assert_eq!(d.phi2, 0.0);
        assert_eq!(d.initial_state, [0.0; 6]);
        assert_eq!(d.spline_positions, None);
        let s = dimensionless(&d);
        assert_eq!(
            [s.w11, s.w22, s.w33, s.w13, s.w23, s.w31, s.w32],
            [1.0, 1.5, 0.316, 0.120, 0.244, 0.414, 1.467]
        );
        let z = &s.zeta;
        for v in [z.z11, z.z22, z.z33, z.z13, z.z23, z.z31, z.z32] {
            assert_eq!(v, 0.08);
        }
        assert_eq!(
            [s.f1, s.f2, s.e1, s.e2, s.backlash2],
            [0.1, 0.1, 0.1, 0.1, 1.0]
        );
        assert_eq!(
            s.stiffness,
            StiffnessSpec::Rectangular {
                contact_ratio: Some([1.64, 1.59]),
                double_to_single: [1.7, 1.7],
                harmonics: Harmonics::Fixed(7),
            }
        );
        assert_eq!(
            d.numerics,
            Numerics {
                steps_per_period: StepsPerPeriod::Fixed(200),
                transient: TransientSpec::Auto,
                measure_periods: 50,
                transient_tol: 1e-6,
                transient_cap_periods: 3000,
            }
        );
        assert_eq!(d.operating.omega1, Some([0.2, 2.2]));
        assert_eq!(d.operating.speed_rpm, None);
    }

    #[test]
    fn builtin_design_is_the_committed_file() {
        let builtin = parse_design(BUILTIN_PAPER_DESIGN, Path::new("<builtin>")).unwrap();
        let file = load_design(&designs_dir().join("paper-40-20.toml")).unwrap();
        assert_eq!(builtin, file);
    }

    #[test]
    fn paper_table2_parses() {
        let d = load_design(&designs_dir().join("paper-table2.toml")).unwrap();
        assert_eq!(d.name, "paper Table 2");
        assert_eq!(d.teeth, [21, 40, 20, 27]);
        let p = physical(&d);
        assert_eq!(p.gears.module_mm, [3.0, 3.0]);
        assert_eq!(p.gears.pressure_angle_deg, 20.0);
        assert_eq!(p.gears.face_width_mm, [20.0, 20.0]);
        assert_eq!(p.gears.profile_shift, [0.0; 4]);
        assert_eq!(p.gears.bore_diameter_mm, [20.0, 30.0, 20.0, 25.0]);
        assert_eq!(
            p.gears.inertia_kg_mm2,
            Some([171.55, 2105.69, 255.59, 819.02])
        );
        assert_eq!(
            p.material,
            MaterialSpec {
                youngs_modulus_mpa: 2.0e5,
                poisson: 0.3,
                density_kg_m3: 7850.0
            }
        );
        assert_eq!(p.mesh.backlash_mm, [0.1, 0.1]);
        assert_eq!(p.mesh.damping_ratio, [0.08, 0.08]);
        assert_eq!(p.mesh.static_te_um, [5.0, 5.0]);
        assert_eq!(p.shaft.torsional_stiffness_nm_per_rad, 6.3e4);
        assert_eq!(p.shaft.damping_ratio, 0.02);
        assert_eq!(p.torque_nm, 100.0);
        assert_eq!(
            p.stiffness,
            StiffnessSpec::PotentialEnergy {
                harmonics: Harmonics::Auto,
                samples: 720
            }
        );
        assert_eq!(d.operating.speed_rpm, Some([1000.0, 6000.0]));
        assert_eq!(d.operating.omega1, None);
        // Physical defaults: automatic step and transient.
        assert_eq!(d.numerics.steps_per_period, StepsPerPeriod::Auto);
        assert_eq!(d.numerics.transient, TransientSpec::Auto);
        assert_eq!(d.numerics.measure_periods, 50);
    }

    #[test]
    fn integers_are_accepted_where_floats_are_expected() {
        let d = parse(&edit(BUILTIN_PAPER_DESIGN, "w11 = 1.0", "w11 = 1")).unwrap();
        assert_eq!(dimensionless(&d).w11, 1.0);
        let d = parse(&edit(
            TABLE2,
            "pressure_angle_deg = 20.0",
            "pressure_angle_deg = 20",
        ))
        .unwrap();
        assert_eq!(physical(&d).gears.pressure_angle_deg, 20.0);
    }

    #[test]
    fn optional_top_level_keys_and_sections() {
        let text = edit(
            BUILTIN_PAPER_DESIGN,
            "teeth = [21, 40, 20, 27]\n",
            "teeth = [21, 40, 20, 27]\nphi2 = 0.25\n",
        ) + "[initial]\nstate = [1, 0.5, 0, 0, 0, -0.1]\n[phasing]\npositions = 6\n";
        let d = parse(&text).unwrap();
        assert_eq!(d.phi2, 0.25);
        assert_eq!(d.initial_state, [1.0, 0.5, 0.0, 0.0, 0.0, -0.1]);
        assert_eq!(d.spline_positions, Some(6));

        let short = BUILTIN_PAPER_DESIGN.to_owned() + "[initial]\nstate = [1, 2]\n";
        assert_contains(&err(&short), &["initial.state", "6 numbers"]);
        let zero = BUILTIN_PAPER_DESIGN.to_owned() + "[phasing]\npositions = 0\n";
        assert_contains(&err(&zero), &["phasing.positions = 0"]);
    }

    #[test]
    fn zeta_overrides_and_auto_numerics() {
        let text = edit(
            BUILTIN_PAPER_DESIGN,
            "zeta = 0.08",
            "zeta = 0.08\nzeta33 = 0.01",
        );
        // The builtin already asks for an automatic transient.
        assert_eq!(text.matches("transient_periods = \"auto\"").count(), 1);
        let text = edit(
            &text,
            "steps_per_period = 200",
            "steps_per_period = \"auto\"",
        );
        let d = parse(&text).unwrap();
        let z = &dimensionless(&d).zeta;
        assert_eq!((z.z11, z.z33), (0.08, 0.01));
        assert_eq!(d.numerics.transient, TransientSpec::Auto);
        assert_eq!(d.numerics.steps_per_period, StepsPerPeriod::Auto);

        // Without `zeta`, all seven are needed.
        let text = edit(BUILTIN_PAPER_DESIGN, "zeta = 0.08", "zeta11 = 0.08");
        assert_contains(&err(&text), &["dimensionless.zeta22", "missing"]);
    }

    #[test]
    fn unknown_key_at_top_level() {
        let text = "nmae = \"x\"\n".to_owned() + BUILTIN_PAPER_DESIGN;
        assert_contains(&err(&text), &["unknown field `nmae`", "line 1"]);
    }

    #[test]
    fn unknown_key_in_a_section() {
        let text = edit(BUILTIN_PAPER_DESIGN, "harmonics = 7", "harmonic = 7");
        assert_contains(&err(&text), &["unknown field `harmonic`", "line"]);
        let text = edit(TABLE2, "poisson = 0.3", "poisson = 0.3\npoison = 0.3");
        assert_contains(&err(&text), &["unknown field `poison`"]);
    }

    #[test]
    fn teeth_below_five() {
        let text = edit(BUILTIN_PAPER_DESIGN, "[21, 40, 20, 27]", "[3, 40, 20, 27]");
        assert_contains(
            &err(&text),
            &["teeth[0] = 3: expected an integer in [5, 1000]"],
        );
        let text = edit(BUILTIN_PAPER_DESIGN, "[21, 40, 20, 27]", "[21, 40, 20]");
        assert_contains(&err(&text), &["teeth", "4 integers"]);
    }

    #[test]
    fn contact_ratio_below_one() {
        let text = edit(BUILTIN_PAPER_DESIGN, "[1.64, 1.59]", "[1.64, 0.95]");
        assert_contains(
            &err(&text),
            &[
                "stiffness.contact_ratio[1] = 0.95",
                "(1, 2]",
                "spur gears need",
                "eps >= 1",
            ],
        );
    }

    #[test]
    fn negative_damping() {
        let text = edit(BUILTIN_PAPER_DESIGN, "zeta = 0.08", "zeta = -0.08");
        assert_contains(&err(&text), &["dimensionless.zeta = -0.08", "[0, 10)"]);
        let text = edit(
            BUILTIN_PAPER_DESIGN,
            "zeta = 0.08",
            "zeta = 0.08\nzeta22 = -0.01",
        );
        assert_contains(&err(&text), &["dimensionless.zeta22 = -0.01"]);
        let text = edit(
            TABLE2,
            "damping_ratio = [0.08, 0.08]",
            "damping_ratio = [0.08, -0.08]",
        );
        assert_contains(&err(&text), &["mesh.damping_ratio[1] = -0.08"]);
        let text = edit(TABLE2, "damping_ratio = 0.02", "damping_ratio = -0.02");
        assert_contains(&err(&text), &["shaft.damping_ratio = -0.02"]);
    }

    #[test]
    fn phi2_of_one_is_rejected() {
        let text = "phi2 = 1.0\n".to_owned() + BUILTIN_PAPER_DESIGN;
        assert_contains(&err(&text), &["phi2 = 1: expected a number in [0, 1)"]);
    }

    #[test]
    fn missing_required_keys() {
        let text = edit(BUILTIN_PAPER_DESIGN, "w22 = 1.5\n", "");
        assert_contains(&err(&text), &["missing field `w22`"]);
        let text = edit(TABLE2, "input_torque_nm = 100.0\n", "");
        assert_contains(&err(&text), &["operating.input_torque_nm", "physical"]);
        let text = edit(BUILTIN_PAPER_DESIGN, "contact_ratio = [1.64, 1.59]\n", "");
        assert_contains(&err(&text), &["stiffness.contact_ratio"]);
        let text = edit(BUILTIN_PAPER_DESIGN, "shape = \"rectangular\"", "");
        assert_contains(&err(&text), &["stiffness.shape"]);
        let text = edit(TABLE2, "[shaft]", "[shaft_]");
        assert_contains(&err(&text), &["shaft_"]);
    }

    #[test]
    fn mixing_forms_names_both() {
        let start = TABLE2.find("[gears]").unwrap();
        let end = TABLE2.find("[material]").unwrap();
        let text = BUILTIN_PAPER_DESIGN.to_owned() + &TABLE2[start..end];
        assert_contains(&err(&text), &["[dimensionless]", "[gears]"]);

        let text = BUILTIN_PAPER_DESIGN.to_owned() + "input_speed_rpm = [1000.0, 2000.0]\n";
        assert_contains(&err(&text), &["operating.input_speed_rpm", "physical"]);
        let text = edit(
            TABLE2,
            "input_torque_nm = 100.0",
            "input_torque_nm = 100.0\nomega1 = [0.2, 2]",
        );
        assert_contains(&err(&text), &["operating.omega1", "dimensionless"]);
        let text = TABLE2.to_owned() + "[stiffness]\nshape = \"rectangular\"\nsamples = 100\n";
        assert_contains(&err(&text), &["stiffness.samples"]);
    }

    #[test]
    fn bad_auto_string() {
        let text = edit(
            BUILTIN_PAPER_DESIGN,
            "steps_per_period = 200",
            "steps_per_period = \"automatic\"",
        );
        assert_contains(
            &err(&text),
            &[
                "numerics.steps_per_period = \"automatic\"",
                "[16, 100000] or \"auto\"",
            ],
        );
        let text = edit(
            BUILTIN_PAPER_DESIGN,
            "transient_periods = \"auto\"",
            "transient_periods = 150.5",
        );
        assert_contains(
            &err(&text),
            &["transient_periods", "an integer or the string \"auto\""],
        );
        let text = edit(
            BUILTIN_PAPER_DESIGN,
            "steps_per_period = 200",
            "steps_per_period = 8",
        );
        assert_contains(&err(&text), &["numerics.steps_per_period = 8"]);
    }

    #[test]
    fn nan_and_infinity_are_rejected() {
        let text = edit(BUILTIN_PAPER_DESIGN, "w33 = 0.316", "w33 = nan");
        assert_contains(&err(&text), &["dimensionless.w33 = NaN"]);
        let text = edit(BUILTIN_PAPER_DESIGN, "f1 = 0.1", "f1 = inf");
        assert_contains(&err(&text), &["dimensionless.f1 = inf"]);
        let text = edit(TABLE2, "[1000.0, 6000.0]", "[1000.0, nan]");
        assert_contains(&err(&text), &["operating.input_speed_rpm[1] = NaN"]);
    }

    #[test]
    fn wrong_type() {
        let text = edit(BUILTIN_PAPER_DESIGN, "w11 = 1.0", "w11 = \"one\"");
        assert_contains(&err(&text), &["w11", "invalid type", "line"]);
        let text = edit(
            BUILTIN_PAPER_DESIGN,
            "[21, 40, 20, 27]",
            "[21, 40.0, 20, 27]",
        );
        assert_contains(&err(&text), &["teeth", "invalid type"]);
    }

    #[test]
    fn shaft_given_both_ways() {
        let text = edit(
            TABLE2,
            "damping_ratio = 0.02",
            "damping_ratio = 0.02\ndiameter_mm = 20.0\nlength_mm = 100.0",
        );
        assert_contains(
            &err(&text),
            &[
                "shaft.torsional_stiffness_nm_per_rad",
                "shaft.diameter_mm",
                "not both",
            ],
        );
    }

    #[test]
    fn shaft_stiffness_from_geometry() {
        let text = edit(
            TABLE2,
            "torsional_stiffness_nm_per_rad = 6.3e4",
            "diameter_mm = 20.0\nlength_mm = 100.0",
        );
        let d = parse(&text).unwrap();
        // G = 2e5 / 2.6 MPa, J = pi 20^4 / 32 mm^4, k = G J / L.
        let expected = 2.0e5 / 2.6 * std::f64::consts::PI * 160_000.0 / 32.0 / 100.0 / 1000.0;
        assert_relative_eq!(
            physical(&d).shaft.torsional_stiffness_nm_per_rad,
            expected,
            max_relative = 1e-12
        );
        assert_relative_eq!(expected, 12_083.05, max_relative = 1e-5);

        let text = edit(
            TABLE2,
            "torsional_stiffness_nm_per_rad = 6.3e4",
            "diameter_mm = 20.0",
        );
        assert_contains(&err(&text), &["shaft.length_mm"]);
    }

    #[test]
    fn stiffness_variants() {
        let fourier =
            "shape = \"fourier\"\na = [[0.1, 0.05], [0.2, 0.0]]\nb = [[0.0, 0.0], [0.1, 0.02]]";
        let d = parse(&with_stiffness(fourier)).unwrap();
        assert_eq!(
            dimensionless(&d).stiffness,
            StiffnessSpec::Fourier {
                a: [vec![0.1, 0.05], vec![0.2, 0.0]],
                b: [vec![0.0, 0.0], vec![0.1, 0.02]],
            }
        );
        let negative = "shape = \"fourier\"\na = [[1.5], [0.2]]\nb = [[0.0], [0.1]]";
        assert_contains(&err(&with_stiffness(negative)), &["stiffness.a[0]", "> 0"]);
        let uneven = "shape = \"fourier\"\na = [[0.1], [0.2]]\nb = [[0.0], [0.1, 0.1]]";
        assert_contains(&err(&with_stiffness(uneven)), &["stiffness.b[1]"]);

        let pe = "shape = \"potential-energy\"";
        assert_contains(&err(&with_stiffness(pe)), &["stiffness.shape", "physical"]);
        let typo = "shape = \"rectangle\"";
        assert_contains(
            &err(&with_stiffness(typo)),
            &["stiffness.shape = \"rectangle\""],
        );

        let per_stage = edit(
            BUILTIN_PAPER_DESIGN,
            "double_to_single = 1.7",
            "double_to_single = [1.7, 2]",
        );
        match dimensionless(&parse(&per_stage).unwrap()).stiffness {
            StiffnessSpec::Rectangular {
                double_to_single, ..
            } => assert_eq!(double_to_single, [1.7, 2.0]),
            ref other => panic!("{other:?}"),
        }
        let text = edit(BUILTIN_PAPER_DESIGN, "harmonics = 7", "harmonics = 513");
        assert_contains(&err(&text), &["stiffness.harmonics = 513", "[0, 512]"]);

        // Physical rectangular: contact ratio optional (from geometry).
        let text =
            TABLE2.to_owned() + "[stiffness]\nshape = \"rectangular\"\ndouble_to_single = 1.7\n";
        match physical(&parse(&text).unwrap()).stiffness {
            StiffnessSpec::Rectangular {
                contact_ratio,
                harmonics,
                ..
            } => {
                assert_eq!((contact_ratio, harmonics), (None, Harmonics::Auto));
            }
            ref other => panic!("{other:?}"),
        }
        let text = TABLE2.to_owned() + "[stiffness]\nsamples = 32\n";
        assert_contains(&err(&text), &["stiffness.samples = 32", "[64, 1000000]"]);
    }

    #[test]
    fn physical_ranges() {
        let cases = [
            (
                "module_mm = [3.0, 3.0]",
                "module_mm = [3.0, 0.0]",
                "gears.module_mm[1] = 0",
            ),
            (
                "pressure_angle_deg = 20.0",
                "pressure_angle_deg = 45.0",
                "gears.pressure_angle_deg = 45",
            ),
            (
                "profile_shift = [0.0, 0.0, 0.0, 0.0]",
                "profile_shift = [0.0, 1.5, 0.0, 0.0]",
                "gears.profile_shift[1] = 1.5",
            ),
            (
                "[20.0, 30.0, 20.0, 25.0]",
                "[20.0, 30.0, 60.0, 25.0]",
                "gears.bore_diameter_mm[2] = 60",
            ),
            (
                "poisson = 0.3",
                "poisson = 0.5",
                "material.poisson = 0.5: expected a number in (0, 0.5)",
            ),
            (
                "backlash_mm = [0.1, 0.1]",
                "backlash_mm = [0.1, -0.1]",
                "mesh.backlash_mm[1] = -0.1",
            ),
            (
                "[1000.0, 6000.0]",
                "[6000.0, 1000.0]",
                "operating.input_speed_rpm = [6000, 1000]",
            ),
            (
                "input_torque_nm = 100.0",
                "input_torque_nm = 0.0",
                "operating.input_torque_nm = 0",
            ),
        ];
        for (from, to, message) in cases {
            assert_contains(&err(&edit(TABLE2, from, to)), &[message]);
        }
    }

    #[test]
    fn missing_file_is_an_io_error() {
        let e = load_design(&designs_dir().join("no-such-design.toml")).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Io {
                    action: "reading",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.is_input_error());
    }

    fn overrides(args: &[&str]) -> Vec<DesignOverride> {
        args.iter()
            .map(|a| DesignOverride::parse(a).unwrap())
            .collect()
    }

    fn with(text: &str, args: &[&str]) -> Result<Design> {
        parse_design_with(text, Path::new("test.toml"), &overrides(args))
    }

    #[test]
    fn override_values() {
        let v = |a: &str| DesignOverride::parse(a).unwrap().value;
        assert_eq!(v("a.b=128"), toml::Value::Integer(128));
        assert_eq!(v("a.b = 0.05"), toml::Value::Float(0.05));
        assert_eq!(v("a=\"x y\""), toml::Value::String("x y".into()));
        assert_eq!(v("a=up"), toml::Value::String("up".into()));
        assert_eq!(
            v("a=EV reducer 2"),
            toml::Value::String("EV reducer 2".into())
        );
        assert_eq!(v("a=true"), toml::Value::Boolean(true));
        assert_eq!(
            v("a=[3000,9000]"),
            toml::Value::Array(vec![3000.into(), 9000.into()])
        );
        assert_eq!(DesignOverride::parse("x.y=1").unwrap().key(), "x.y");
        for bad in [
            "=1", "a", "a..b=1", "a.=1", "a[0]=1", "a=", "a=[1,", "a=1.2.3", "a=1\nb=2",
        ] {
            let e = DesignOverride::parse(bad).unwrap_err();
            assert!(matches!(e, Error::Invalid { .. }), "{bad}: {e:?}");
            assert_contains(&e.to_string(), &["--set", bad]);
        }
    }

    #[test]
    fn override_equals_editing_the_file() {
        let edited = edit(
            TABLE2,
            "damping_ratio = [0.08, 0.08]",
            "damping_ratio = [0.05, 0.05]",
        );
        let edited = edit(&edited, "[1000.0, 6000.0]", "[3000, 9000]");
        assert_eq!(
            with(
                TABLE2,
                &[
                    "mesh.damping_ratio=[0.05,0.05]",
                    "operating.input_speed_rpm=[3000,9000]"
                ]
            )
            .unwrap(),
            parse(&edited).unwrap()
        );
        let d = with(
            BUILTIN_PAPER_DESIGN,
            &["stiffness.harmonics=31", "name=x", "phi2=0.25"],
        )
        .unwrap();
        assert_eq!((d.name.as_str(), d.phi2), ("x", 0.25));
        let d = with(BUILTIN_PAPER_DESIGN, &["teeth=[25,40,20,32]"]).unwrap();
        assert_eq!(d.teeth, [25, 40, 20, 32]);
        // Later overrides win; no overrides is parse_design.
        let d = with(BUILTIN_PAPER_DESIGN, &["phi2=0.1", "phi2=0.2"]).unwrap();
        assert_eq!(d.phi2, 0.2);
        assert_eq!(with(TABLE2, &[]).unwrap(), parse(TABLE2).unwrap());
    }

    #[test]
    fn override_errors_name_the_argument() {
        let e = with(TABLE2, &["stiffness.harmonicz=3"]).unwrap_err();
        assert!(matches!(e, Error::Parse { .. }), "{e:?}");
        assert_contains(
            &e.to_string(),
            &["--set `stiffness.harmonicz=3`", "harmonicz"],
        );
        let e = with(TABLE2, &["bogus=1"]).unwrap_err();
        assert_contains(&e.to_string(), &["--set `bogus=1`", "bogus"]);
        let e = with(TABLE2, &["stiffness.samples=many"]).unwrap_err();
        assert_contains(&e.to_string(), &["--set `stiffness.samples=many`"]);
        let e = with(TABLE2, &["name.first=x"]).unwrap_err();
        assert_contains(
            &e.to_string(),
            &["--set", "name.first=x", "`name` is a string"],
        );
        // Ranges are checked like the file's, naming the key.
        let e = with(TABLE2, &["stiffness.harmonics=600"]).unwrap_err();
        assert!(matches!(e, Error::Invalid { .. }), "{e:?}");
        assert_contains(&e.to_string(), &["stiffness.harmonics", "600"]);
        // A mistake of the file is reported as without overrides, with its line.
        let bad = edit(
            TABLE2,
            "damping_ratio = [0.08, 0.08]",
            "damping_ratioo = [0.08, 0.08]",
        );
        assert_eq!(
            with(&bad, &["phi2=0.1"]).unwrap_err().to_string(),
            parse(&bad).unwrap_err().to_string()
        );
    }
}

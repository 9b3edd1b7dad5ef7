//! Commented design-file templates (`gearopt init`): every key of every
//! section with its unit, valid range and default, filled in with the
//! values of one starting design.
//!
//! The key list is checked against the parser by a test: a key the parser
//! accepts but the template does not list fails it.

use std::fmt::Write as _;

/// Which starting design a template carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TemplateKind {
    /// The built-in base design of `recommend` (`designs/e-axle.toml`): a
    /// two-stage helical e-axle on a motor curve, 340 N m to 5,449 rpm,
    /// 194 kW above, 2000-16000 rpm, ratio 9.02.
    EAxle,
    /// A two-stage spur reducer (`designs/spur-reducer.toml`), ratio 2.56,
    /// 120 N m, 2000-16000 rpm: a test bed of the dynamic model.
    SpurReducer,
    /// An industrial reducer on a four-pole motor: 22 kW at a single speed,
    /// 1480 rpm, ratio 9.3.
    Industrial,
    /// The paper's 40/20 case in dimensionless form (`designs/paper-40-20.toml`).
    Paper,
}

impl TemplateKind {
    /// Every kind, in the order `--help` lists them.
    pub const ALL: [TemplateKind; 4] = [
        TemplateKind::EAxle,
        TemplateKind::SpurReducer,
        TemplateKind::Industrial,
        TemplateKind::Paper,
    ];

    /// The name on the command line (`--kind NAME`).
    pub fn name(self) -> &'static str {
        match self {
            TemplateKind::EAxle => "e-axle",
            TemplateKind::SpurReducer => "spur-reducer",
            TemplateKind::Industrial => "industrial",
            TemplateKind::Paper => "paper",
        }
    }

    /// The kind of a command-line name, `None` for an unknown one.
    pub fn parse(name: &str) -> Option<TemplateKind> {
        TemplateKind::ALL.into_iter().find(|k| k.name() == name)
    }

    fn physical(self) -> bool {
        self != TemplateKind::Paper
    }
}

/// Which form of design a key belongs to.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Form {
    Both,
    Physical,
    Dimensionless,
}

/// One key of the design file: its section (`""` for the top level), its
/// name, the form it belongs to and its documentation (meaning, unit,
/// range, default), and an example value for the commented-out line.
struct Key {
    section: &'static str,
    key: &'static str,
    form: Form,
    doc: &'static str,
    example: &'static str,
}

const fn key(
    section: &'static str,
    key: &'static str,
    form: Form,
    doc: &'static str,
    example: &'static str,
) -> Key {
    Key {
        section,
        key,
        form,
        doc,
        example,
    }
}

use Form::{Both, Dimensionless, Physical};

/// Every key the parser accepts, in the order a template lists them.
const KEYS: &[Key] = &[
    key(
        "",
        "name",
        Both,
        "Free-text name used in reports. Required.",
        "\"my reducer\"",
    ),
    key(
        "",
        "teeth",
        Both,
        "Tooth numbers [z1, z2, z3, z4], integers in [5, 1000]: z1 (input pinion) meshes z2, \
         z2 and z3 share the intermediate shaft, z3 meshes z4. Required.",
        "[25, 40, 20, 32]",
    ),
    key(
        "",
        "phi2",
        Both,
        "Stage-2 mesh phasing phi_2, cycles of the stage-2 mesh, in [0, 1); default 0. Only \
         its value modulo Phi_2 = gcd(z2, z3)/z2 matters.",
        "0.0",
    ),
    // [dimensionless]
    key(
        "dimensionless",
        "w11",
        Dimensionless,
        "w11 = sqrt(k1m/m1)/w_n, > 0 (1 when w_n is defined by stage 1). Required.",
        "1.0",
    ),
    key(
        "dimensionless",
        "w22",
        Dimensionless,
        "w22 = sqrt(k2m/m2)/w_n, > 0. Required.",
        "1.5",
    ),
    key(
        "dimensionless",
        "w33",
        Dimensionless,
        "w33 = sqrt(k3/m3)/w_n, intermediate-shaft torsion, > 0. Required.",
        "0.316",
    ),
    key(
        "dimensionless",
        "w13",
        Dimensionless,
        "w13 = sqrt(k3/m13)/w_n, coupling of q3 into the q1 equation, >= 0. Required.",
        "0.12",
    ),
    key(
        "dimensionless",
        "w23",
        Dimensionless,
        "w23 = sqrt(k3/m23)/w_n, coupling of q3 into the q2 equation, >= 0. Required.",
        "0.244",
    ),
    key(
        "dimensionless",
        "w31",
        Dimensionless,
        "w31 = sqrt(k1m/m13)/w_n, coupling of mesh 1 into the q3 equation, > 0. Required.",
        "0.414",
    ),
    key(
        "dimensionless",
        "w32",
        Dimensionless,
        "w32 = sqrt(k2m/m23)/w_n, coupling of mesh 2 into the q3 equation, > 0. Required.",
        "1.467",
    ),
    key(
        "dimensionless",
        "zeta",
        Dimensionless,
        "Every damping ratio zeta_ij = c/(2 m w), in [0, 10); required unless all seven \
         zeta11 .. zeta32 are given.",
        "0.08",
    ),
    key(
        "dimensionless",
        "zeta11",
        Dimensionless,
        "Mesh-1 damping ratio (q1 equation), in [0, 10); default zeta.",
        "0.08",
    ),
    key(
        "dimensionless",
        "zeta22",
        Dimensionless,
        "Mesh-2 damping ratio (q2 equation), in [0, 10); default zeta.",
        "0.08",
    ),
    key(
        "dimensionless",
        "zeta33",
        Dimensionless,
        "Shaft damping ratio (q3 equation), in [0, 10); default zeta.",
        "0.08",
    ),
    key(
        "dimensionless",
        "zeta13",
        Dimensionless,
        "Shaft damping as seen by q1, in [0, 10); default zeta.",
        "0.08",
    ),
    key(
        "dimensionless",
        "zeta23",
        Dimensionless,
        "Shaft damping as seen by q2, in [0, 10); default zeta.",
        "0.08",
    ),
    key(
        "dimensionless",
        "zeta31",
        Dimensionless,
        "Mesh-1 damping as seen by q3, in [0, 10); default zeta.",
        "0.08",
    ),
    key(
        "dimensionless",
        "zeta32",
        Dimensionless,
        "Mesh-2 damping as seen by q3, in [0, 10); default zeta.",
        "0.08",
    ),
    key(
        "dimensionless",
        "f1",
        Dimensionless,
        "Static load of stage 1, F1 = rb1 T1 / (J1 b_n w_n^2), >= 0. Required.",
        "0.1",
    ),
    key(
        "dimensionless",
        "f2",
        Dimensionless,
        "Static load of stage 2, F2 = rb4 T2 / (J4 b_n w_n^2), >= 0. Required.",
        "0.1",
    ),
    key(
        "dimensionless",
        "e1",
        Dimensionless,
        "Static transmission error amplitude of stage 1 over b_n, >= 0. Required.",
        "0.1",
    ),
    key(
        "dimensionless",
        "e2",
        Dimensionless,
        "Static transmission error amplitude of stage 2 over b_n, >= 0. Required.",
        "0.1",
    ),
    key(
        "dimensionless",
        "backlash2",
        Dimensionless,
        "Stage-2 half backlash over stage 1's, b2/b_n, > 0; default 1.",
        "1.0",
    ),
    // [gears]
    key(
        "gears",
        "module_mm",
        Physical,
        "Module per stage [m_12, m_34], mm, > 0. Required.",
        "[2.0, 2.0]",
    ),
    key(
        "gears",
        "pressure_angle_deg",
        Physical,
        "Pressure angle alpha, degrees, in [10, 35]; default 20 (ISO 53 basic rack: addendum \
         1 m, dedendum 1.25 m). For a helical stage the normal pressure angle alpha_n, and \
         module_mm and profile_shift are the normal-section values, as on the drawing.",
        "20.0",
    ),
    key(
        "gears",
        "helix_angle_deg",
        Physical,
        "Helix angle at the reference circle per stage [beta_12, beta_34], degrees, in \
         [0, 45]; default [0, 0] (spur). EV reducers run about 15-30.",
        "[0.0, 0.0]",
    ),
    key(
        "gears",
        "hand",
        Physical,
        "Hand of the helix of the intermediate-shaft gears [gear 2, gear 3], \"right\" or \
         \"left\"; gears 1 and 4 take the opposite hands of their mates. Default both \
         right: the axial forces of gears 2 and 3 then oppose. Only the axial forces' \
         directions depend on it.",
        "[\"right\", \"right\"]",
    ),
    key(
        "gears",
        "face_width_mm",
        Physical,
        "Face width per stage [b_12, b_34], mm, > 0. Required.",
        "[20.0, 24.0]",
    ),
    key(
        "gears",
        "profile_shift",
        Physical,
        "Profile shift coefficients [x1, x2, x3, x4], in modules, each in [-1, 1]; default 0.",
        "[0.0, 0.0, 0.0, 0.0]",
    ),
    key(
        "gears",
        "bore_diameter_mm",
        Physical,
        "Hub bore diameters of gears 1..4, mm, each > 0 and below the root diameter \
         m (z - 2.5 + 2x). Required.",
        "[22.0, 30.0, 25.0, 32.0]",
    ),
    key(
        "gears",
        "inertia_kg_mm2",
        Physical,
        "Polar moments of inertia J1..J4, kg mm^2, each > 0; default from the blanks (solid \
         pitch-circle discs minus the bore) and the density.",
        "[171.6, 2105.7, 255.6, 819.0]",
    ),
    // [material]
    key(
        "material",
        "youngs_modulus_mpa",
        Physical,
        "Young's modulus E, MPa, > 0; default 206000 (steel).",
        "2.06e5",
    ),
    key(
        "material",
        "poisson",
        Physical,
        "Poisson's ratio nu, in (0, 0.5); default 0.3 (steel).",
        "0.3",
    ),
    key(
        "material",
        "density_kg_m3",
        Physical,
        "Density rho, kg/m^3, > 0; default 7850 (steel).",
        "7850.0",
    ),
    // [mesh]
    key(
        "mesh",
        "backlash_mm",
        Physical,
        "Total backlash per stage along the line of action, mm, > 0. Required.",
        "[0.08, 0.08]",
    ),
    key(
        "mesh",
        "damping_ratio",
        Physical,
        "Mesh damping ratio per stage, c / (2 sqrt(k_m m)), in [0, 10). Required \
         (0.03-0.1 is typical).",
        "[0.07, 0.07]",
    ),
    key(
        "mesh",
        "static_te_um",
        Physical,
        "Synthetic static transmission error amplitude per stage, um, >= 0; optional. Given, \
         the excitation is a sinusoid of this amplitude at the mesh frequency with the smooth \
         stiffness (the paper's model). Absent (default), the excitation is the slice contact \
         law of the flanks ([modifications], and quality's deviations): their loaded \
         transmission error (docs/model.md section 18).",
        "[4.0, 4.0]",
    ),
    key(
        "mesh",
        "quality",
        Physical,
        "ISO 1328-1 accuracy grade of all gears, integer in 0..=12; optional, used by the \
         rating and, without static_te_um, by the contact law: the grade's profile form \
         deviation f_falpha (as a one-wave profile waviness) and helix slope deviation \
         f_Hbeta (a lead deviation) are added to every flank at their tolerance limits.",
        "6",
    ),
    key(
        "mesh",
        "slices",
        Physical,
        "Slices across the face width of each stage's contact law: \"auto\" (default: one \
         for spur gears without lead modifications, else doubled from 8 until the loaded TE \
         peak-to-peak moves by less than 0.25 % or 0.002 um) or an integer in [1, 1024].",
        "\"auto\"",
    ),
    // [modifications]
    key(
        "modifications",
        "gear1",
        Physical,
        "Flank modifications of gear 1 (input pinion), um, by the slice contact law: drive = \
         { ... } for the loaded flank, coast = { ... } for the other (default: as drive). Each \
         may give tip_relief and root_relief = { amount_um in [0, 500] (at the tip; at the \
         start of active profile), start = { diameter_mm = d } or { roll_length_mm = l } \
         (along the line of action from the tip; from the start of active profile), shape = \
         \"linear\" or \"parabolic\" }, crowning_um (lead crowning at each face end, \
         parabolic, [0, 500]), end_relief = { amount_um, length_mm (from each face end, up \
         to b/2) }, helix_slope_um (f_Hbeta: 0 at one face end to this at the other, \
         [-500, 500]), profile_form = { amplitude_um, waves } (tooth-periodic waviness A (1 - \
         cos) over the active profile). Default: unmodified involute.",
        "{ drive = { tip_relief = { amount_um = 10.0, start = { roll_length_mm = 2.0 } } } }",
    ),
    key(
        "modifications",
        "gear2",
        Physical,
        "Flank modifications of gear 2 (stage 1 wheel), as gear1.",
        "{ drive = { tip_relief = { amount_um = 10.0, start = { roll_length_mm = 2.0 } } } }",
    ),
    key(
        "modifications",
        "gear3",
        Physical,
        "Flank modifications of gear 3 (stage 2 pinion), as gear1.",
        "{ drive = { crowning_um = 3.0 } }",
    ),
    key(
        "modifications",
        "gear4",
        Physical,
        "Flank modifications of gear 4 (output wheel), as gear1.",
        "{ drive = { crowning_um = 3.0 } }",
    ),
    // [shaft]
    key(
        "shaft",
        "torsional_stiffness_nm_per_rad",
        Physical,
        "Torsional stiffness k_n of the intermediate shaft, N m/rad, > 0; give it or \
         diameter_mm + length_mm.",
        "6.3e4",
    ),
    key(
        "shaft",
        "diameter_mm",
        Physical,
        "Diameter of a solid round shaft, mm, > 0 (k_n = G pi d^4 / (32 L)).",
        "30.0",
    ),
    key(
        "shaft",
        "length_mm",
        Physical,
        "Length between gears 2 and 3, mm, > 0 (with diameter_mm).",
        "80.0",
    ),
    key(
        "shaft",
        "damping_ratio",
        Physical,
        "Shaft damping ratio, in [0, 10). Required (0.01-0.05 is typical).",
        "0.02",
    ),
    // [operating]
    key(
        "operating",
        "omega1",
        Dimensionless,
        "Band of the stage-1 mesh frequency over w_n, Omega1 = [lo, hi] with 0 < lo <= hi, \
         or one number for a single speed; optional.",
        "[0.2, 2.2]",
    ),
    key(
        "operating",
        "input_torque_nm",
        Physical,
        "Input torque T1 on gear 1, N m, in (0, 1e9], the same at every speed. The load is \
         given one way: input_torque_nm, input_power_kw alone, torque_curve_nm, or \
         peak_torque_nm + base_speed_rpm.",
        "120.0",
    ),
    key(
        "operating",
        "input_power_kw",
        Physical,
        "Input power P, kW, in (0, 1e6]. Alone, instead of input_torque_nm: the torque is \
         T1 = P / (2 pi n_hi / 60) at the top speed n_hi, held over the band. With \
         peak_torque_nm: the constant power above the base speed, at most (default) \
         peak_torque_nm 2 pi base_speed_rpm / 60.",
        "22.0",
    ),
    key(
        "operating",
        "torque_curve_nm",
        Physical,
        "Input torque against input speed, [[rpm, N m], ...]: 2 to 1000 points, rpm >= 0 \
         strictly ascending, torque in (0, 1e9] N m, linear between points; the points must \
         cover input_speed_rpm (no extrapolation). Each speed of a sweep runs at its torque; \
         the largest over the band sizes the gears.",
        "[[0.0, 300.0], [4775.0, 300.0], [10000.0, 143.2], [16000.0, 89.5]]",
    ),
    key(
        "operating",
        "peak_torque_nm",
        Physical,
        "Electric motor curve: peak input torque, N m, in (0, 1e9], held up to \
         base_speed_rpm; above it the power input_power_kw (T = P / omega). Give it with \
         base_speed_rpm.",
        "300.0",
    ),
    key(
        "operating",
        "base_speed_rpm",
        Physical,
        "Electric motor curve: base speed, input rpm, > 0: constant torque \
         peak_torque_nm up to it, constant power above. Give it with peak_torque_nm.",
        "4775.0",
    ),
    key(
        "operating",
        "input_speed_rpm",
        Physical,
        "Input (gear 1) speed band [lo, hi], rpm, 0 < lo <= hi, or one number for a single \
         speed. Required.",
        "[2000.0, 16000.0]",
    ),
    // [stiffness]
    key(
        "stiffness",
        "shape",
        Both,
        "Mesh stiffness shape: \"potential-energy\" (default, physical form: from the tooth \
         geometry), \"rectangular\" (contact-ratio wave) or \"fourier\" (coefficients a, b); \
         required in dimensionless form (rectangular or fourier).",
        "\"potential-energy\"",
    ),
    key(
        "stiffness",
        "contact_ratio",
        Both,
        "shape = \"rectangular\": contact ratio per stage, each in (1, 2]; required in \
         dimensionless form, from the geometry in physical form.",
        "[1.64, 1.59]",
    ),
    key(
        "stiffness",
        "double_to_single",
        Both,
        "shape = \"rectangular\": k_double / k_single, in [1, 10], one number or one per \
         stage. Required with that shape.",
        "1.7",
    ),
    key(
        "stiffness",
        "harmonics",
        Both,
        "Fourier harmonics S of the stiffness, integer in [0, 512] (0 = constant) or \
         \"auto\" (from the band: every harmonic up to 8 w_max at the lowest speed); default \
         \"auto\" (physical), 15 (dimensionless). Not with shape = \"fourier\".",
        "\"auto\"",
    ),
    key(
        "stiffness",
        "samples",
        Physical,
        "shape = \"potential-energy\": samples per mesh cycle of the energy integrals, \
         integer in [64, 1000000]; default 720.",
        "720",
    ),
    key(
        "stiffness",
        "a",
        Both,
        "shape = \"fourier\": cosine coefficients per stage, [[a_1, a_2, ...], [...]], \
         relative to the mean stiffness, at most 512 per stage; g(psi) must stay > 0.",
        "[[-0.3, 0.05], [-0.3, 0.05]]",
    ),
    key(
        "stiffness",
        "b",
        Both,
        "shape = \"fourier\": sine coefficients per stage, as many as in a.",
        "[[0.1, 0.0], [0.1, 0.0]]",
    ),
    // [numerics]
    key(
        "numerics",
        "steps_per_period",
        Both,
        "RK4 steps per stage-1 mesh period Tp, integer in [16, 100000] or \"auto\"; default \
         \"auto\" (physical), 200 (dimensionless).",
        "\"auto\"",
    ),
    key(
        "numerics",
        "transient_periods",
        Both,
        "Transient discarded before measuring, in Tp, integer in [0, 1000000] (rounded up to \
         whole system periods) or \"auto\" (until the Poincare points settle); default \"auto\".",
        "\"auto\"",
    ),
    key(
        "numerics",
        "measure_periods",
        Both,
        "Measurement window, in Tp, integer in [1, 1000000]; default 50.",
        "50",
    ),
    key(
        "numerics",
        "transient_tol",
        Both,
        "Relative tolerance of the automatic transient, in [1e-12, 0.1]; default 1e-6.",
        "1e-6",
    ),
    key(
        "numerics",
        "transient_cap_periods",
        Both,
        "Longest automatic transient, in Tp, integer in [1, 10000000]; default 3000 (results \
         that reach it are reported as not converged).",
        "3000",
    ),
    // [initial]
    key(
        "initial",
        "state",
        Both,
        "Initial state [q1, q2, q3, q1', q2', q3'], dimensionless (displacements over the \
         half backlash b_n), 6 finite numbers; default all 0.",
        "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
    ),
    // [phasing]
    key(
        "phasing",
        "positions",
        Both,
        "Distinct mounting positions of gear 3 on its shaft (key or spline count), integer in \
         [1, 100000]; default: any angle can be machined.",
        "24",
    ),
    key(
        "phasing",
        "layout_angle_deg",
        Both,
        "Layout angle of the intermediate shaft, degrees, in [-360, 360]: azimuth of the \
         stage-2 pitch point minus that of stage 1, seen from the shaft centre, positive in \
         its direction of rotation (docs/mounting-datum.md); optional, gives the absolute \
         mounting angle.",
        "180.0",
    ),
    // [rating]
    key(
        "rating",
        "sigma_hlim_mpa",
        Physical,
        "Contact endurance limit sigma_Hlim of gears 1..4, MPa, in [1, 5000], one number or \
         four (ISO 6336-5; case-hardened steel about 1500). Required in [rating].",
        "1500.0",
    ),
    key(
        "rating",
        "sigma_flim_mpa",
        Physical,
        "Nominal bending endurance limit sigma_Flim of gears 1..4, MPa, in [1, 2000], one \
         number or four (case-hardened steel about 430-500). Required in [rating].",
        "430.0",
    ),
    key(
        "rating",
        "application_factor",
        Physical,
        "Application factor K_A, in [1, 10]; default 1 (uniform drive and load).",
        "1.25",
    ),
    key(
        "rating",
        "face_load_factor",
        Physical,
        "Face load factor K_Hbeta, in [1, 10]; default 1; K_Fbeta follows from it.",
        "1.1",
    ),
    key(
        "rating",
        "s_hmin",
        Physical,
        "Minimum safety factor for pitting S_Hmin, in (0, 10]; default 1.0.",
        "1.0",
    ),
    key(
        "rating",
        "s_fmin",
        Physical,
        "Minimum safety factor for bending S_Fmin, in (0, 10]; default 1.4.",
        "1.4",
    ),
    key(
        "rating",
        "surface_hardened",
        Physical,
        "Surface-hardened flanks (running-in rules of K_v, K_Halpha); default true.",
        "true",
    ),
    key(
        "rating",
        "contact_loss_threshold",
        Physical,
        "Tooth-separation fraction over the band above which a stage is flagged, in [0, 1]; \
         default 0 (any separation).",
        "0.0",
    ),
    // [limits]
    key(
        "limits",
        "allowable_bending_mpa",
        Physical,
        "Allowable root bending stress of the simplified sizing (no [rating]), MPa, > 0; \
         default 300.",
        "300.0",
    ),
    key(
        "limits",
        "allowable_contact_mpa",
        Physical,
        "Allowable contact stress of the simplified sizing, MPa, > 0; default 1200.",
        "1200.0",
    ),
    key(
        "limits",
        "load_factor",
        Physical,
        "Load factor K of the simplified sizing, in [1, 10]; default 1.5.",
        "1.5",
    ),
    key(
        "limits",
        "face_width_to_module",
        Physical,
        "Face width over module b/m, [lo, hi] with 0 < lo <= hi; default [6, 14].",
        "[6.0, 14.0]",
    ),
    key(
        "limits",
        "module_mm",
        Physical,
        "Module range, mm, [lo, hi]; default [0.5, 20].",
        "[0.5, 20.0]",
    ),
    key(
        "limits",
        "face_width_mm",
        Physical,
        "Face width range, mm, [lo, hi]; default [5, 200].",
        "[5.0, 200.0]",
    ),
    key(
        "limits",
        "centre_distance_max_mm",
        Physical,
        "Largest centre distance of either stage, mm, > 0; default none.",
        "150.0",
    ),
    key(
        "limits",
        "helix_angle_deg",
        Physical,
        "Helix angle range of recommend's sizing, degrees, [lo, hi] within [0, 45]: the helix \
         angle of each stage is chosen in it (whole degrees, eps_beta >= 1 preferred; \
         docs/sizing.md); default none (the base design's helix angles are kept).",
        "[15.0, 30.0]",
    ),
    key(
        "limits",
        "axial_force_max_n",
        Physical,
        "Largest axial force F_a = F_t tan(beta) of either stage at the design torque, N, > 0; \
         default none.",
        "8000.0",
    ),
    // [advisor]
    key(
        "advisor",
        "speeds",
        Both,
        "Speeds over the band in the objective, integer in [1, 2049] or \"auto\" (refined \
         until the objective converges); default \"auto\".",
        "\"auto\"",
    ),
    key(
        "advisor",
        "directions",
        Both,
        "Sweep directions: \"both\" (run-up then run-down), \"up\", \"down\" or \
         \"independent\"; default \"both\".",
        "\"both\"",
    ),
    key(
        "advisor",
        "objective_tol_pct",
        Both,
        "Convergence tolerance of the objective over the speed grid, %, in (0, 100]; \
         default 0.5.",
        "0.5",
    ),
    key(
        "advisor",
        "reduction_tol_pp",
        Both,
        "Convergence tolerance of the reduction against the worst phasing, percentage \
         points, in (0, 100]; default 0.5.",
        "0.5",
    ),
    key(
        "advisor",
        "max_speeds",
        Both,
        "Largest speed count of the refinement, integer in [3, 2049]; default 513.",
        "513",
    ),
    key(
        "advisor",
        "prefer_hunting",
        Both,
        "Rank hunting-tooth sets (gcd(z1, z2) = gcd(z3, z4) = 1) first among ties; default \
         true.",
        "true",
    ),
    key(
        "advisor",
        "tie_tolerance_pct",
        Both,
        "Relative tie tolerance of vibration and mass for prefer_hunting, %, in [0, 100]; \
         default 1.",
        "1.0",
    ),
    key(
        "advisor",
        "weights",
        Both,
        "Weights of the RMS of [q1, q2, q3, q1', q2', q3'] in the objective, each in [0, 1e6] \
         (only their ratios matter), not all 0; default [0, 0, 0, 1, 1, 0] (both mesh \
         velocities).",
        "[0.0, 0.0, 0.0, 1.0, 1.0, 0.0]",
    ),
    key(
        "advisor",
        "threshold",
        Both,
        "gcd rule: phasing can matter when Phi_2 >= threshold, in (0, 1]; default 0.05.",
        "0.05",
    ),
    key(
        "advisor",
        "spread_threshold_pct",
        Both,
        "Measured spread above which phasing is said to matter, %, in (0, 100]; default 1.",
        "1.0",
    ),
    key(
        "advisor",
        "grid_points",
        Both,
        "Grid points of the phasing search over one range, integer in [3, 1000]; default 12.",
        "12",
    ),
    key(
        "advisor",
        "mounting_tolerance_deg",
        Both,
        "Mounting tolerance of gear 3 on its shaft, degrees, in [0, 10]; default 0.5.",
        "0.5",
    ),
    key(
        "advisor",
        "steady_state",
        Both,
        "Steady states of the objective: \"auto\" (periodic orbits by Newton shooting where \
         that is faster than the transient, i.e. lightly damped designs), \"integrate\" or \
         \"shooting\" (the integration remains the fallback where no stable orbit exists); \
         default \"auto\".",
        "\"auto\"",
    ),
    key(
        "advisor",
        "rank_by",
        Both,
        "How recommend orders sets with the same rating verdict (passing sets first): \
         \"pareto\" (Pareto layers of vibration and mass, lightest first within a layer), \
         \"vibration\" (vibration, then mass) or \"mass\" (mass, then vibration); default \
         \"pareto\".",
        "\"pareto\"",
    ),
    key(
        "advisor",
        "objective",
        Both,
        "What the band objective measures: \"rms\" (the weighted RMS of the states, \
         advisor.weights), \"order-peak\" (the largest level of the chosen mesh orders over \
         the band, dB) or \"order-energy\" (their energy mean over the band, dB); default \
         \"rms\". The keys below apply to the order objectives only.",
        "\"rms\"",
    ),
    key(
        "advisor",
        "quantity",
        Both,
        "Order objectives: \"force\" (dynamic mesh force, N) or \"dte\" (dynamic \
         transmission error, um); default \"force\".",
        "\"force\"",
    ),
    key(
        "advisor",
        "orders",
        Both,
        "Order objectives: the mesh orders that count, each an integer in [1, 12]; default \
         [1, 2].",
        "[1, 2]",
    ),
    key(
        "advisor",
        "stages",
        Both,
        "Order objectives: the stages whose orders count, 1 and/or 2; default [1, 2].",
        "[1, 2]",
    ),
    key(
        "advisor",
        "speed_range_rpm",
        Physical,
        "Order objectives: input speeds [lo, hi] (rpm) where the noise is heard; only the \
         points in it count (the sweeps still run the whole band); default the whole band.",
        "[2000.0, 16000.0]",
    ),
    key(
        "load_case",
        "name",
        Physical,
        "The case's name in reports, unique, at most 64 characters.",
        "\"coast\"",
    ),
    key(
        "load_case",
        "torque_nm",
        Physical,
        "Input torque T1 over the case's band, N m, in [-1e9, 0) or (0, 1e9]; negative = coast \
         (regenerative braking: the other flank, with its own modifications). One of \
         torque_nm, torque_pct, torque_curve_nm.",
        "-120.0",
    ),
    key(
        "load_case",
        "torque_pct",
        Physical,
        "Input torque as a percentage of the full-load torque at each speed (the [operating] \
         torque or curve), % in [-200, 0) or (0, 200]; negative = coast.",
        "-30.0",
    ),
    key(
        "load_case",
        "torque_curve_nm",
        Physical,
        "The case's own curve: points [input rpm, N m] ascending in rpm covering the case's \
         band, 2 to 1000, every torque of one sign (negative = coast).",
        "[[2000.0, -60.0], [16000.0, -30.0]]",
    ),
    key(
        "load_case",
        "speed_range_rpm",
        Physical,
        "Input speeds [lo, hi] (rpm) the case runs at, inside operating.input_speed_rpm; \
         default the whole band.",
        "[4000.0, 16000.0]",
    ),
    key(
        "load_case",
        "speed_weights",
        Physical,
        "The case's time share over the input speed: points [rpm, weight] ascending in rpm, \
         weights >= 0, linear between the points and 0 outside them; the band objective \
         weights each speed by it. Default every speed of the case's band alike.",
        "[[2000.0, 1.0], [8000.0, 3.0], [16000.0, 0.5]]",
    ),
    key(
        "load_case",
        "duty_cycle_csv",
        Physical,
        "A CSV file (relative to this file) of samples from a drive cycle: header with \
         speed_rpm, torque_nm and optionally time_s; at most 16 MiB, 1e6 samples. The case \
         takes its time share over the speed from the samples of its flank inside its band \
         and, without a torque key, their mean torque per speed (24 bins).",
        "\"wltp-motor.csv\"",
    ),
    key(
        "load_case",
        "flank",
        Physical,
        "With duty_cycle_csv and no torque key: \"drive\" (the samples with torque_nm > 0) or \
         \"coast\" (< 0).",
        "\"drive\"",
    ),
    key(
        "load_case",
        "weight",
        Physical,
        "Share of the combined objective (operating time or concern), in (0, 1e6]; the \
         weights are divided by their sum; default 1.",
        "1.0",
    ),
];

/// The sections in the order a template writes them, with a one-line title.
const SECTIONS: &[(&str, &str)] = &[
    ("", ""),
    (
        "dimensionless",
        "Dimensionless groups of paper eq. 10 (frequencies over w_n, lengths over b_n).",
    ),
    (
        "gears",
        "Gear geometry (standard full-depth involute teeth).",
    ),
    (
        "material",
        "Gear material; the whole section defaults to steel.",
    ),
    ("mesh", "Backlash, damping and the excitation per stage."),
    (
        "modifications",
        "Tooth flank modifications per gear, um (the slice contact law, docs/model.md section 18).",
    ),
    ("shaft", "Intermediate shaft (between gears 2 and 3)."),
    ("operating", "Load and operating band."),
    ("stiffness", "Mesh stiffness shape (paper eq. 1)."),
    ("numerics", "Integration and measurement settings."),
    ("initial", "Initial state of the integration."),
    ("phasing", "Mounting of gear 3 on the intermediate shaft."),
    (
        "rating",
        "ISO 6336 rating (method B) with the model's dynamic factor; optional.",
    ),
    ("limits", "Sizing envelope of `gearopt recommend`."),
    (
        "advisor",
        "Phasing screen and search settings (docs/advice.md).",
    ),
    (
        "load_case",
        "Load cases, one table each (docs/model.md section 24); default one full-load case.",
    ),
];

/// Sections that are arrays of tables (`[[name]]`).
const ARRAY_SECTIONS: &[&str] = &["load_case"];

/// The values a kind writes, `(section, key, TOML value)`; every other key
/// is written commented out with its example.
fn values(kind: TemplateKind) -> &'static [(&'static str, &'static str, &'static str)] {
    match kind {
        TemplateKind::EAxle => &[
            (
                "",
                "name",
                "\"e-axle, 2 helical stages, 340 N m / 194 kW, 2000-16000 rpm\"",
            ),
            ("", "teeth", "[21, 61, 19, 59]"),
            ("gears", "module_mm", "[2.25, 3.5]"),
            ("gears", "pressure_angle_deg", "20.0"),
            ("gears", "helix_angle_deg", "[20.0, 18.0]"),
            ("gears", "hand", "[\"right\", \"right\"]"),
            ("gears", "face_width_mm", "[32.0, 50.0]"),
            ("gears", "profile_shift", "[0.0, 0.0, 0.25, -0.25]"),
            ("gears", "bore_diameter_mm", "[20.0, 45.0, 40.0, 140.0]"),
            ("material", "youngs_modulus_mpa", "2.06e5"),
            ("material", "poisson", "0.3"),
            ("material", "density_kg_m3", "7850.0"),
            ("mesh", "backlash_mm", "[0.06, 0.06]"),
            ("mesh", "damping_ratio", "[0.05, 0.05]"),
            ("mesh", "quality", "5"),
            ("mesh", "slices", "\"auto\""),
            (
                "modifications",
                "gear1",
                "{drive={tip_relief={amount_um=15.0,start={roll_length_mm=3.0}},crowning_um=4.0}}",
            ),
            (
                "modifications",
                "gear2",
                "{drive={tip_relief={amount_um=15.0,start={roll_length_mm=3.0}},crowning_um=4.0}}",
            ),
            (
                "modifications",
                "gear3",
                "{drive={tip_relief={amount_um=20.0,start={roll_length_mm=4.5}},crowning_um=6.0}}",
            ),
            (
                "modifications",
                "gear4",
                "{drive={tip_relief={amount_um=20.0,start={roll_length_mm=4.5}},crowning_um=6.0}}",
            ),
            ("shaft", "diameter_mm", "40.0"),
            ("shaft", "length_mm", "70.0"),
            ("shaft", "damping_ratio", "0.02"),
            ("operating", "peak_torque_nm", "340.0"),
            ("operating", "base_speed_rpm", "5449.0"),
            ("operating", "input_power_kw", "194.0"),
            ("operating", "input_speed_rpm", "[2000.0, 16000.0]"),
            ("phasing", "layout_angle_deg", "140.0"),
            ("rating", "sigma_hlim_mpa", "1500.0"),
            ("rating", "sigma_flim_mpa", "430.0"),
            ("rating", "application_factor", "1.0"),
            ("rating", "face_load_factor", "1.15"),
            ("rating", "s_hmin", "1.0"),
            ("rating", "s_fmin", "1.4"),
            ("limits", "face_width_to_module", "[8.0, 16.0]"),
            ("limits", "module_mm", "[1.5, 5.0]"),
            ("limits", "face_width_mm", "[10.0, 60.0]"),
            ("limits", "centre_distance_max_mm", "180.0"),
            ("limits", "helix_angle_deg", "[15.0, 30.0]"),
            ("limits", "axial_force_max_n", "12000.0"),
            ("advisor", "directions", "\"both\""),
            ("advisor", "speeds", "\"auto\""),
            ("advisor", "weights", "[0.0, 0.0, 0.0, 1.0, 1.0, 0.0]"),
            ("advisor", "threshold", "0.05"),
            ("advisor", "spread_threshold_pct", "1.0"),
            ("advisor", "grid_points", "12"),
            ("advisor", "mounting_tolerance_deg", "0.5"),
        ],
        TemplateKind::SpurReducer => &[
            (
                "",
                "name",
                "\"Spur reducer, 2 stages, 120 N m, 2000-16000 rpm\"",
            ),
            ("", "teeth", "[25, 40, 20, 32]"),
            ("gears", "module_mm", "[2.0, 2.0]"),
            ("gears", "pressure_angle_deg", "20.0"),
            ("gears", "face_width_mm", "[20.0, 24.0]"),
            ("gears", "profile_shift", "[0.0, 0.0, 0.0, 0.0]"),
            ("gears", "bore_diameter_mm", "[22.0, 30.0, 25.0, 32.0]"),
            ("material", "youngs_modulus_mpa", "2.06e5"),
            ("material", "poisson", "0.3"),
            ("material", "density_kg_m3", "7850.0"),
            ("mesh", "backlash_mm", "[0.08, 0.08]"),
            ("mesh", "damping_ratio", "[0.07, 0.07]"),
            ("mesh", "static_te_um", "[4.0, 4.0]"),
            ("mesh", "quality", "5"),
            ("shaft", "diameter_mm", "30.0"),
            ("shaft", "length_mm", "80.0"),
            ("shaft", "damping_ratio", "0.02"),
            ("operating", "input_torque_nm", "120.0"),
            ("operating", "input_speed_rpm", "[2000.0, 16000.0]"),
            ("phasing", "layout_angle_deg", "180.0"),
            ("rating", "sigma_hlim_mpa", "1500.0"),
            ("rating", "sigma_flim_mpa", "430.0"),
            ("rating", "application_factor", "1.25"),
            ("rating", "face_load_factor", "1.1"),
            ("rating", "s_hmin", "1.0"),
            ("rating", "s_fmin", "1.4"),
            ("limits", "allowable_bending_mpa", "450.0"),
            ("limits", "allowable_contact_mpa", "1400.0"),
            ("limits", "load_factor", "1.5"),
            ("limits", "face_width_to_module", "[8.0, 16.0]"),
            ("limits", "module_mm", "[1.0, 5.0]"),
            ("limits", "face_width_mm", "[8.0, 60.0]"),
            ("limits", "centre_distance_max_mm", "150.0"),
            ("advisor", "directions", "\"both\""),
            ("advisor", "speeds", "\"auto\""),
            ("advisor", "weights", "[0.0, 0.0, 0.0, 1.0, 1.0, 0.0]"),
            ("advisor", "threshold", "0.05"),
            ("advisor", "spread_threshold_pct", "1.0"),
            ("advisor", "grid_points", "12"),
            ("advisor", "mounting_tolerance_deg", "0.5"),
        ],
        TemplateKind::Industrial => &[
            (
                "",
                "name",
                "\"Industrial reducer, 22 kW, 1480 rpm, ratio 9.3\"",
            ),
            ("", "teeth", "[19, 60, 20, 59]"),
            ("gears", "module_mm", "[3.0, 4.5]"),
            ("gears", "face_width_mm", "[30.0, 45.0]"),
            ("gears", "bore_diameter_mm", "[30.0, 50.0, 40.0, 60.0]"),
            ("mesh", "backlash_mm", "[0.12, 0.15]"),
            ("mesh", "damping_ratio", "[0.07, 0.07]"),
            ("mesh", "quality", "6"),
            ("shaft", "diameter_mm", "45.0"),
            ("shaft", "length_mm", "120.0"),
            ("shaft", "damping_ratio", "0.02"),
            ("operating", "input_power_kw", "22.0"),
            ("operating", "input_speed_rpm", "1480.0"),
            ("phasing", "layout_angle_deg", "180.0"),
            ("rating", "sigma_hlim_mpa", "1500.0"),
            ("rating", "sigma_flim_mpa", "430.0"),
            ("rating", "application_factor", "1.25"),
            ("rating", "face_load_factor", "1.2"),
            ("limits", "module_mm", "[2.0, 8.0]"),
            ("limits", "face_width_mm", "[15.0, 100.0]"),
            ("limits", "centre_distance_max_mm", "250.0"),
        ],
        TemplateKind::Paper => &[
            ("", "name", "\"paper, z2/z3 = 40/20\""),
            ("", "teeth", "[21, 40, 20, 27]"),
            ("dimensionless", "w11", "1.0"),
            ("dimensionless", "w22", "1.5"),
            ("dimensionless", "w33", "0.316"),
            ("dimensionless", "w13", "0.120"),
            ("dimensionless", "w23", "0.244"),
            ("dimensionless", "w31", "0.414"),
            ("dimensionless", "w32", "1.467"),
            ("dimensionless", "zeta", "0.08"),
            ("dimensionless", "f1", "0.1"),
            ("dimensionless", "f2", "0.1"),
            ("dimensionless", "e1", "0.1"),
            ("dimensionless", "e2", "0.1"),
            ("stiffness", "shape", "\"rectangular\""),
            ("stiffness", "contact_ratio", "[1.64, 1.59]"),
            ("stiffness", "double_to_single", "1.7"),
            ("stiffness", "harmonics", "7"),
            ("numerics", "steps_per_period", "200"),
            ("numerics", "transient_periods", "\"auto\""),
            ("numerics", "measure_periods", "50"),
            ("operating", "omega1", "[0.2, 2.2]"),
        ],
    }
}

/// The introduction of a kind's template.
fn intro(kind: TemplateKind) -> &'static str {
    match kind {
        TemplateKind::EAxle => {
            "A single-speed e-axle of a mid-size electric car, the built-in base design of\n\
             # `gearopt recommend` (designs/e-axle.toml, where the sources of its figures are\n\
             # cited): two helical stages, ratio 61/21 x 59/19 = 9.02, ground, tip-relieved and\n\
             # crowned, on a motor curve of 340 N m up to 5,449 rpm and 194 kW above it, 2,000 to\n\
             # 16,000 rpm."
        }
        TemplateKind::SpurReducer => {
            "A two-stage spur reducer, ratio 2.56, case-hardened steel, 120 N m from 2,000 to\n\
             # 16,000 rpm: a test bed of the dynamic model (the band reaches the mesh resonances,\n\
             # so phasing can matter), not a production e-axle (see `--kind e-axle`)."
        }
        TemplateKind::Industrial => {
            "An industrial reducer on a four-pole motor: 22 kW at 1480 rpm (one speed), ratio\n\
             # 60/19 x 59/20 = 9.32, case-hardened steel, ISO 1328 grade 6. z2/z3 = 60/20 leaves\n\
             # a phasing range Phi_2 = 1/3; hunting pairs 19/60 and 20/59."
        }
        TemplateKind::Paper => {
            "The paper's 40/20 case in dimensionless form (paper eq. 10): the groups are given\n\
             # directly, as needed to reproduce its figures."
        }
    }
}

/// The commented template of `kind`: a valid design file (it parses to the
/// kind's design) that lists every key of its form with its unit, range and
/// default, the keys the kind does not set commented out.
pub fn design_template(kind: TemplateKind) -> String {
    let form_ok = |f: Form| match f {
        Both => true,
        Physical => kind.physical(),
        Dimensionless => !kind.physical(),
    };
    let vals = values(kind);
    let value_of = |section: &str, key: &str| {
        vals.iter()
            .find(|(s, k, _)| *s == section && *k == key)
            .map(|(_, _, v)| *v)
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# gearopt design file, written by `gearopt init --kind {}`.\n#\n# {}\n#\n\
         # Every key is listed with its unit, valid range and default; a commented-out\n\
         # key (`# key = ...`) takes its default (or is one way of several to give a\n\
         # value). Units: mm, um, N m, kW, rpm, MPa, kg/m^3, degrees. Check the file\n\
         # with `gearopt check FILE`; docs/model.md describes the model.",
        kind.name(),
        intro(kind)
    );
    for (section, title) in SECTIONS {
        let keys: Vec<&Key> = KEYS
            .iter()
            .filter(|k| k.section == *section && form_ok(k.form))
            .collect();
        if keys.is_empty() {
            continue;
        }
        let any_set = keys.iter().any(|k| value_of(section, k.key).is_some());
        if !section.is_empty() {
            let hash = if any_set { "" } else { "# " };
            // An array of tables is written with its double brackets.
            let header = if ARRAY_SECTIONS.contains(section) {
                format!("[[{section}]]")
            } else {
                format!("[{section}]")
            };
            let _ = writeln!(out, "\n# {title}\n{hash}{header}");
        } else {
            out.push('\n');
        }
        for k in keys {
            for line in wrap(k.doc, 76) {
                let _ = writeln!(out, "# {line}");
            }
            match value_of(section, k.key) {
                Some(v) => {
                    let _ = writeln!(out, "{} = {v}", k.key);
                }
                None => {
                    let _ = writeln!(out, "# {} = {}", k.key, k.example);
                }
            }
        }
    }
    out
}

/// `text` broken into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.len() + 1 + word.len() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Every `(section, key)` the templates document (test support: compared
/// with the keys the parser accepts).
#[cfg(test)]
pub(super) fn documented_keys() -> Vec<(&'static str, &'static str)> {
    KEYS.iter().map(|k| (k.section, k.key)).collect()
}

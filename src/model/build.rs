//! From a checked design file to a [`GearTrain`] ready to simulate.
//!
//! Physical designs: geometry per stage ([`crate::geometry::Mesh`]), the
//! mesh stiffness curve by the potential energy method (its mean is `k_im`
//! for every stiffness shape, its Fourier fit is the shape unless the design
//! asks for a rectangular wave or explicit coefficients), inertias given or
//! from the blanks, then [`super::physical::map_physical`].
//!
//! Blank inertia when not given: a solid disc of the pitch diameter with the
//! hub bore removed, `J = rho pi b (r_p^4 - r_bore^4) / 2`, with the face
//! width of the gear's stage. A first estimate: webs, hubs and shafts are
//! not modelled.

use super::physical::{PhysicalInputs, map_physical};
use super::{DimensionlessParams, GearTrain};
use crate::error::{Error, Result};
use crate::geometry::{Gear, Mesh};
use crate::input::{
    DEFAULT_HARMONICS, Design, DesignForm, DimensionlessSpec, Harmonics, MAX_HARMONICS, Numerics,
    PhysicalSpec, StiffnessSpec,
};
use crate::settings::SimSettings;
use crate::stiffness::fourier::rectangular_samples;
use crate::stiffness::potential_energy::{MeshStiffnessCurve, PeMaterial, PeStage, mesh_stiffness};
use crate::stiffness::{FourierShape, SampledShape, iso6336};
use serde::Serialize;
use std::f64::consts::PI;

/// The helical quantities of one stage (docs/model.md section 17); spur
/// stages have `helix_angle_deg = 0`, `eps_beta = 0` and no axial force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HelixReport {
    /// Helix angle at the reference circle beta, degrees.
    pub helix_angle_deg: f64,
    /// Base helix angle beta_b, degrees.
    pub base_helix_angle_deg: f64,
    /// Transverse module m_t = m_n / cos(beta), mm.
    pub transverse_module_mm: f64,
    /// Transverse pressure angle alpha_t, degrees.
    pub transverse_pressure_angle_deg: f64,
    /// Transverse contact ratio eps_alpha.
    pub eps_alpha: f64,
    /// Overlap ratio eps_beta = b sin(beta) / (pi m_n).
    pub eps_beta: f64,
    /// Total contact ratio eps_gamma = eps_alpha + eps_beta.
    pub eps_gamma: f64,
    /// Nominal tangential force at the reference circle at the design
    /// torque, F_t = 2 T_pinion / d_pinion, N.
    pub tangential_force_n: f64,
    /// Axial force at the design torque, F_a = F_t tan(beta), N (it loads
    /// the bearings; the torsional model does not move axially).
    pub axial_force_n: f64,
}

/// Net axial force on the intermediate shaft (N, >= 0) from gear 2
/// (stage 1, driven) and gear 3 (stage 2, driving): with equal hands the
/// two thrusts oppose and the net is their difference, with opposite
/// hands their sum.
pub fn intermediate_shaft_thrust_n(stages: &[StageReport; 2]) -> f64 {
    let [a, b] = [stages[0].helix.axial_force_n, stages[1].helix.axial_force_n];
    match (stages[0].mesh.wheel.hand, stages[1].mesh.pinion.hand) {
        (Some(h2), Some(h3)) if h2 != h3 => a + b,
        _ => (a - b).abs(),
    }
}

/// Geometry and stiffness of one stage of a physical design.
#[derive(Debug, Clone, Serialize)]
pub struct StageReport {
    /// Stage geometry.
    #[serde(skip)]
    pub mesh: Mesh,
    /// Transverse contact ratio eps_alpha.
    pub contact_ratio: f64,
    /// Helix angle, overlap and total contact ratios, forces.
    pub helix: HelixReport,
    /// Centre distance (mm).
    pub centre_distance_mm: f64,
    /// Potential-energy stiffness curve over one mesh cycle.
    pub curve: MeshStiffnessCurve,
    /// ISO 6336-1 method B stiffness.
    pub iso: iso6336::IsoStiffness,
}

/// Build the stages of a physical design: geometry, PE curve and ISO value.
pub fn physical_stages(teeth: [u32; 4], p: &PhysicalSpec) -> Result<[StageReport; 2]> {
    let samples = match p.stiffness {
        StiffnessSpec::PotentialEnergy { samples, .. } => samples,
        _ => crate::input::DEFAULT_PE_SAMPLES,
    };
    physical_stages_with(teeth, p, samples)
}

/// [`physical_stages`] with `samples` points per mesh cycle of the PE curve.
pub fn physical_stages_with(
    teeth: [u32; 4],
    p: &PhysicalSpec,
    samples: usize,
) -> Result<[StageReport; 2]> {
    let g = &p.gears;
    let stage = |s: usize| -> Result<StageReport> {
        let (a, b) = (2 * s, 2 * s + 1);
        let hands = g.hands();
        let gear = |i: usize| {
            Gear::helical(
                teeth[i],
                g.module_mm[s],
                g.pressure_angle_deg,
                g.profile_shift[i],
                g.helix_angle_deg[s],
                hands[i],
            )
        };
        let (pinion, wheel) = (gear(a)?, gear(b)?);
        let mesh = Mesh::new(pinion, wheel)?;
        let pe = PeStage {
            mesh: &mesh,
            face_width_mm: g.face_width_mm[s],
            bore_radius_mm: [g.bore_diameter_mm[a] / 2.0, g.bore_diameter_mm[b] / 2.0],
            material: PeMaterial {
                youngs_modulus_mpa: p.material.youngs_modulus_mpa,
                poisson: p.material.poisson,
            },
        };
        let curve = if mesh.pinion.helix_angle_rad == 0.0 {
            mesh_stiffness(&pe, samples)?
        } else {
            helical_curve(&pe, samples)?
        };
        let iso = iso6336::method_b(&mesh, g.face_width_mm[s])?;
        let z = teeth.map(f64::from);
        let torque = if s == 0 {
            p.torque_nm
        } else {
            p.torque_nm * z[1] / z[0]
        };
        let beta = mesh.pinion.helix_angle_rad;
        let f_t = 1000.0 * torque / mesh.pinion.pitch_radius_mm;
        let eps_beta = mesh.overlap_ratio(g.face_width_mm[s]);
        let helix = HelixReport {
            helix_angle_deg: g.helix_angle_deg[s],
            base_helix_angle_deg: mesh.base_helix_angle_rad().to_degrees(),
            transverse_module_mm: mesh.pinion.transverse_module_mm,
            transverse_pressure_angle_deg: mesh.pinion.transverse_pressure_angle_rad.to_degrees(),
            eps_alpha: mesh.contact_ratio,
            eps_beta,
            eps_gamma: mesh.contact_ratio + eps_beta,
            tangential_force_n: f_t,
            axial_force_n: f_t * beta.tan(),
        };
        Ok(StageReport {
            contact_ratio: mesh.contact_ratio,
            helix,
            centre_distance_mm: mesh.centre_distance_mm,
            curve,
            iso,
            mesh,
        })
    };
    Ok([stage(0)?, stage(1)?])
}

/// The contact laws of both stages of a physical design (its flanks with
/// its grade's deviations, docs/model.md section 18).
pub fn design_laws(
    teeth: [u32; 4],
    p: &PhysicalSpec,
    stages: &[StageReport; 2],
) -> Result<[crate::contact::ContactLaw; 2]> {
    use super::contact::{grade_deviations, law_flanks, stage_law};
    let dev = grade_deviations(teeth, p)?;
    let flanks = law_flanks(p, dev.as_ref());
    Ok([
        stage_law(teeth, p, &stages[0].mesh, &flanks, 0)?,
        stage_law(teeth, p, &stages[1].mesh, &flanks, 1)?,
    ])
}

/// The integrators' piece tables of a physical design's contact law, in the
/// units of its mapping `scales`, and the laws they were fitted to.
fn design_piece_law(
    design: &Design,
    p: &PhysicalSpec,
    stages: &[StageReport; 2],
    scales: &super::physical::PhysicalScales,
) -> Result<(
    std::sync::Arc<super::pieces::PieceLaw>,
    [crate::contact::ContactLaw; 2],
)> {
    let laws = design_laws(design.teeth, p, stages)?;
    let k_m = [stages[0].curve.mean_n_per_m, stages[1].curve.mean_n_per_m];
    let table = super::contact::shared_piece_law(
        design.teeth,
        &laws,
        k_m,
        scales.b_n_m,
        scales.static_mesh_forces_n(),
    )?;
    Ok((table, laws))
}

/// Slices of the unmodified helical stiffness curve of [`physical_stages`]
/// (the mean does not depend on the count; the curve's discretisation
/// error is about the spur stiffness jump over the count, docs/model.md
/// section 17).
pub const CURVE_SLICES: u32 = 64;

/// The mesh stiffness curve of a helical stage: the slice contact law's
/// sum of pair-slice stiffnesses over one mesh cycle, unmodified flanks
/// ([`CURVE_SLICES`] slices), with the potential-energy fit warnings.
fn helical_curve(pe: &PeStage, samples: usize) -> Result<MeshStiffnessCurve> {
    use crate::contact::{ContactLaw, ContactStage, SliceCount, Workspace};
    let law = ContactLaw::new(&ContactStage {
        mesh: pe.mesh.clone(),
        face_width_mm: pe.face_width_mm,
        bore_radius_mm: pe.bore_radius_mm,
        material: pe.material,
        flanks: Default::default(),
        half_backlash_m: 0.0,
        slices: SliceCount::Fixed(CURVE_SLICES),
    })?;
    let mut ws = Workspace::default();
    let stiffness = (0..samples)
        .map(|j| law.stiffness_n_per_m(j as f64 / samples as f64, &mut ws))
        .collect::<Result<Vec<f64>>>()?;
    Ok(MeshStiffnessCurve::from_samples(
        stiffness,
        law.single_pair_stiffness_n_per_m(law.pitch_point_roll()),
        pe,
    ))
}

/// How far above the largest natural frequency the automatic harmonic count
/// reaches at the lowest speed of the band: every harmonic `s Omega1_lo <=
/// HARMONIC_REACH w_max` is kept. Chosen by the resolution-doubling study in
/// BENCHMARKS.md (doubling S then changes the RMS, the dynamic mesh force
/// and the dynamic factor by less than 1 % at every speed of the shipped
/// designs' bands).
pub const HARMONIC_REACH: f64 = 8.0;

/// The harmonic count of [`Harmonics::Auto`] for a train with largest
/// natural frequency `w_max` (rad per unit tau) and lowest band speed
/// `omega1_lo`: `ceil(HARMONIC_REACH w_max / omega1_lo)` within
/// `[DEFAULT_HARMONICS, MAX_HARMONICS]`.
pub fn auto_harmonics(w_max: f64, omega1_lo: f64) -> usize {
    let s = (HARMONIC_REACH * w_max / omega1_lo).ceil();
    if s.is_finite() {
        (s as usize).clamp(DEFAULT_HARMONICS, MAX_HARMONICS)
    } else {
        MAX_HARMONICS
    }
}

/// The harmonic count a stiffness spec asks for (`None` for explicit
/// coefficients), with `Auto` resolved for the train `params` and the lowest
/// band speed `omega1_lo`.
fn resolved_harmonics(
    spec: &StiffnessSpec,
    params: &DimensionlessParams,
    omega1_lo: Option<f64>,
) -> Result<Option<usize>> {
    let h = match spec {
        StiffnessSpec::Rectangular { harmonics, .. }
        | StiffnessSpec::PotentialEnergy { harmonics, .. } => *harmonics,
        StiffnessSpec::Fourier { .. } => return Ok(None),
    };
    match (h, omega1_lo) {
        (Harmonics::Fixed(n), _) | (Harmonics::AutoWith(n), _) => Ok(Some(n)),
        (Harmonics::Auto, Some(lo)) => {
            let w_max = super::Coefficients::new(params)
                .modal()
                .max_natural_frequency;
            Ok(Some(auto_harmonics(w_max, lo)))
        }
        (Harmonics::Auto, None) => Err(Error::invalid(
            "stiffness.harmonics",
            "\"auto\"",
            "an integer in [0, 512] when the design has no operating band              ([operating] omega1 = [lo, hi])",
        )),
    }
}

/// `design` with `slices` slices across the face width of both stages'
/// contact laws (`[mesh] slices`; a dimensionless design unchanged): the
/// resolution-doubling check of the advisor for the contact law.
pub fn with_slices(design: &Design, slices: u32) -> Design {
    let mut d = design.clone();
    if let DesignForm::Physical(p) = &mut d.form {
        p.mesh.slices = Some(slices);
    }
    d
}

/// Override the harmonic count of a design's stiffness spec (the
/// resolution-doubling checks of the advisor): an automatic count becomes
/// [`Harmonics::AutoWith`] (forces still from the curve), a fixed one
/// another fixed one; explicit Fourier coefficients are left as they are.
pub fn with_harmonics(design: &Design, harmonics: usize) -> Design {
    let mut d = design.clone();
    let spec = match &mut d.form {
        DesignForm::Physical(p) => &mut p.stiffness,
        DesignForm::Dimensionless(x) => &mut x.stiffness,
    };
    match spec {
        StiffnessSpec::Rectangular { harmonics: h, .. }
        | StiffnessSpec::PotentialEnergy { harmonics: h, .. } => {
            *h = match h {
                Harmonics::Fixed(_) => Harmonics::Fixed(harmonics),
                _ => Harmonics::AutoWith(harmonics),
            }
        }
        StiffnessSpec::Fourier { .. } => {}
    }
    d
}

fn shapes_from(
    spec: &StiffnessSpec,
    stages: Option<&[StageReport; 2]>,
    harmonics: Option<usize>,
) -> Result<[FourierShape; 2]> {
    let harmonics = harmonics.unwrap_or(DEFAULT_HARMONICS);
    let shape = |s: usize| -> Result<FourierShape> {
        match spec {
            StiffnessSpec::Rectangular {
                contact_ratio,
                double_to_single,
                ..
            } => {
                let eps = match (contact_ratio, stages) {
                    (Some(c), _) => c[s],
                    (None, Some(st)) => st[s].contact_ratio,
                    (None, None) => {
                        return Err(Error::invalid(
                            "stiffness.contact_ratio",
                            "missing",
                            "a contact ratio per stage",
                        ));
                    }
                };
                FourierShape::rectangular(eps, double_to_single[s], harmonics)
            }
            StiffnessSpec::Fourier { a, b } => FourierShape::new(a[s].clone(), b[s].clone()),
            StiffnessSpec::PotentialEnergy { .. } => match stages {
                Some(st) => FourierShape::fit(&st[s].curve.stiffness_n_per_m, harmonics),
                None => Err(Error::invalid(
                    "stiffness.shape",
                    "potential-energy",
                    "rectangular or fourier in the dimensionless form",
                )),
            },
        }
    };
    Ok([shape(0)?, shape(1)?])
}

/// Samples per cycle of the exact rectangular wave kept for the forces.
const RECTANGULAR_CURVE_SAMPLES: usize = 4096;

/// The curves behind the series when the harmonics are automatic (see
/// [`GearTrain::curves`]).
fn curves_from(
    spec: &StiffnessSpec,
    stages: Option<&[StageReport; 2]>,
    contact_ratio: [Option<f64>; 2],
) -> Result<Option<[SampledShape; 2]>> {
    let curve = |s: usize| -> Result<Option<SampledShape>> {
        match spec {
            StiffnessSpec::Rectangular {
                double_to_single,
                harmonics: Harmonics::Auto | Harmonics::AutoWith(_),
                ..
            } => match contact_ratio[s] {
                Some(eps) => Ok(Some(SampledShape::new(&rectangular_samples(
                    eps,
                    double_to_single[s],
                    RECTANGULAR_CURVE_SAMPLES,
                )?)?)),
                None => Ok(None),
            },
            StiffnessSpec::PotentialEnergy {
                harmonics: Harmonics::Auto | Harmonics::AutoWith(_),
                ..
            } => match stages {
                Some(st) => Ok(Some(SampledShape::new(&st[s].curve.stiffness_n_per_m)?)),
                None => Ok(None),
            },
            _ => Ok(None),
        }
    };
    Ok(match (curve(0)?, curve(1)?) {
        (Some(a), Some(b)) => Some([a, b]),
        _ => None,
    })
}

fn dimensionless_params(d: &DimensionlessSpec) -> DimensionlessParams {
    let z = &d.zeta;
    DimensionlessParams {
        w11: d.w11,
        w22: d.w22,
        w33: d.w33,
        w13: d.w13,
        w23: d.w23,
        w31: d.w31,
        w32: d.w32,
        zeta: [z.z11, z.z22, z.z33, z.z13, z.z23, z.z31, z.z32],
        f1: d.f1,
        f2: d.f2,
        e1: d.e1,
        e2: d.e2,
        backlash2: d.backlash2,
    }
}

/// Blank inertia `rho pi b (r_p^4 - r_bore^4) / 2` (kg m^2) of gear `i`.
fn blank_inertia_kg_m2(
    teeth: u32,
    module_mm: f64,
    face_width_mm: f64,
    bore_mm: f64,
    density: f64,
) -> f64 {
    let rp = teeth as f64 * module_mm / 2.0 * 1e-3;
    let rb = bore_mm / 2.0 * 1e-3;
    density * PI * face_width_mm * 1e-3 * (rp.powi(4) - rb.powi(4)) / 2.0
}

/// Build the train of a design.
pub fn train_from_design(design: &Design) -> Result<GearTrain> {
    match &design.form {
        DesignForm::Dimensionless(d) => {
            let params = dimensionless_params(d);
            let lo = design.operating.omega1.map(|b| b[0]);
            let harmonics = resolved_harmonics(&d.stiffness, &params, lo)?;
            let eps = match &d.stiffness {
                StiffnessSpec::Rectangular {
                    contact_ratio: Some(c),
                    ..
                } => c.map(Some),
                _ => [None, None],
            };
            Ok(GearTrain {
                name: design.name.clone(),
                teeth: design.teeth,
                shapes: shapes_from(&d.stiffness, None, harmonics)?,
                curves: curves_from(&d.stiffness, None, eps)?,
                params,
                physical: None,
                law: None,
                torque: None,
            })
        }
        DesignForm::Physical(p) => {
            let mut stages = physical_stages(design.teeth, p)?;
            let g = &p.gears;
            let inertia = match g.inertia_kg_mm2 {
                Some(j) => j.map(|v| v * 1e-6),
                None => std::array::from_fn(|i| {
                    let s = i / 2;
                    blank_inertia_kg_m2(
                        design.teeth[i],
                        g.transverse_module_mm(s),
                        g.face_width_mm[s],
                        g.bore_diameter_mm[i],
                        p.material.density_kg_m3,
                    )
                }),
            };
            let rb = [
                stages[0].mesh.pinion.base_radius_mm,
                stages[0].mesh.wheel.base_radius_mm,
                stages[1].mesh.pinion.base_radius_mm,
                stages[1].mesh.wheel.base_radius_mm,
            ]
            .map(|r| r * 1e-3);
            let inputs = PhysicalInputs {
                teeth: design.teeth,
                base_radius_m: rb,
                inertia_kg_m2: inertia,
                mesh_stiffness_n_per_m: [
                    stages[0].curve.mean_n_per_m,
                    stages[1].curve.mean_n_per_m,
                ],
                mesh_damping_ratio: p.mesh.damping_ratio,
                shaft_stiffness_nm_per_rad: p.shaft.torsional_stiffness_nm_per_rad,
                shaft_damping_ratio: p.shaft.damping_ratio,
                input_torque_nm: p.torque_nm,
                static_te_m: p.mesh.static_te_um.unwrap_or([0.0; 2]).map(|v| v * 1e-6),
                half_backlash_m: p.mesh.backlash_mm.map(|v| v * 0.5e-3),
            };
            let (params, scales) =
                map_physical(inputs, [stages[0].contact_ratio, stages[1].contact_ratio])?;
            check_speed_band(design, &scales)?;
            let lo = design
                .operating
                .speed_rpm
                .map(|b| scales.omega1_from_rpm(b[0]));
            let harmonics = resolved_harmonics(&p.stiffness, &params, lo)?;
            let rect_eps = match &p.stiffness {
                StiffnessSpec::Rectangular {
                    contact_ratio: Some(c),
                    ..
                } => c.map(Some),
                _ => [Some(stages[0].contact_ratio), Some(stages[1].contact_ratio)],
            };
            // The fit needs more than 2 S samples of the curve: resample
            // (the mean, hence the mapping, moves by rounding only).
            if let (Some(h), StiffnessSpec::PotentialEnergy { samples, .. }) =
                (harmonics, &p.stiffness)
                && *samples <= 2 * h
            {
                stages = physical_stages_with(design.teeth, p, 4 * h)?;
            }
            let (law, laws) = match p.mesh.static_te_um {
                Some(_) => (None, None),
                None => {
                    let (law, laws) = design_piece_law(design, p, &stages, &scales)?;
                    (Some(law), Some(laws))
                }
            };
            let torque = design.operating.torque_curve().map(|curve| {
                let k_m = [stages[0].curve.mean_n_per_m, stages[1].curve.mean_n_per_m];
                let table = law.clone().zip(laws).map(|(l, laws)| {
                    let w_s = scales.static_mesh_forces_n();
                    (l, laws, k_m, scales.b_n_m, design.teeth, w_s)
                });
                std::sync::Arc::new(super::torque::TorqueLoad::new(
                    curve.clone(),
                    p.torque_nm,
                    table,
                ))
            });
            // The tables of the torques the band runs at, fitted together
            // (module docs of `super::torque`).
            if let Some(load) = &torque {
                let t = design.operating.torque_points_in_band();
                let lo = t.iter().map(|&(_, t)| t).fold(f64::INFINITY, f64::min);
                let hi = t.iter().map(|&(_, t)| t).fold(0.0, f64::max);
                load.prefit(lo, hi)?;
            }
            Ok(GearTrain {
                name: design.name.clone(),
                teeth: design.teeth,
                params,
                shapes: shapes_from(&p.stiffness, Some(&stages), harmonics)?,
                curves: curves_from(&p.stiffness, Some(&stages), rect_eps)?,
                physical: Some(scales),
                law,
                torque,
            })
        }
    }
}

/// The speed band of a physical design must map to Omega1 in (0, 100]
/// (the solver's range): otherwise an input error naming the band and the
/// design values behind w_n = sqrt(k1m / m1), since an extreme Omega1
/// comes from a unit slip in the geometry, material or inertias, not from
/// the speed alone.
fn check_speed_band(design: &Design, scales: &super::physical::PhysicalScales) -> Result<()> {
    use crate::settings::MAX_OMEGA1;
    let Some(band) = design.operating.speed_rpm else {
        return Ok(());
    };
    let om = band.map(|r| scales.omega1_from_rpm(r));
    if om
        .iter()
        .all(|o| o.is_finite() && *o > 0.0 && *o <= MAX_OMEGA1)
    {
        return Ok(());
    }
    let i = &scales.inputs;
    let wn_hz = scales.w_n_rad_s / std::f64::consts::TAU;
    let mesh_hz = band.map(|r| r / 60.0 * f64::from(design.teeth[0]));
    Err(Error::invalid(
        "operating.input_speed_rpm",
        format!(
            "[{}, {}] rpm (stage-1 mesh frequency {:.4e}-{:.4e} Hz, Omega1 = {:.4e}-{:.4e})",
            band[0], band[1], mesh_hz[0], mesh_hz[1], om[0], om[1]
        ),
        format!(
            "a band with Omega1 = f_mesh1 / f_n in (0, {MAX_OMEGA1}], with the characteristic \
             frequency f_n = sqrt(k1m / m1) / 2 pi = {wn_hz:.4e} Hz from the mean stage-1 mesh \
             stiffness k1m = {:.4e} N/m (gears.module_mm, gears.face_width_mm, \
             gears.bore_diameter_mm, material.youngs_modulus_mpa) and the inertias J1, J2 = \
             {:.4e}, {:.4e} kg m^2 (gears.inertia_kg_mm2, or the blanks from gears.module_mm, \
             gears.face_width_mm and material.density_kg_m3); one of them is far off: check \
             its unit",
            i.mesh_stiffness_n_per_m[0], i.inertia_kg_m2[0], i.inertia_kg_m2[1]
        ),
    ))
}

/// Solver settings from the design's `[numerics]`.
pub fn settings_from(n: &Numerics) -> SimSettings {
    SimSettings {
        steps_per_period: n.steps_per_period,
        transient: n.transient,
        measure_periods: n.measure_periods,
        transient_tol: n.transient_tol,
        transient_cap_periods: n.transient_cap_periods,
        ..SimSettings::default()
    }
}

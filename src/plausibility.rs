//! Plausibility of a checked physical design: values inside their hard
//! validity range that are still unlikely for a real gear pair, most often
//! a unit slip (metres typed as mm, GPa as MPa, um as mm, a percentage as a
//! ratio). Each finding names the design-file key, the value, the plausible
//! range and the likely slip. The CLI prints them as warnings, or refuses
//! the design with `--strict` (the default for `recommend`'s base design).
//!
//! The ranges are engineering judgement for industrial and automotive spur
//! gears in steel, cast iron, bronze or plastics (module 0.3-50 mm); they
//! are documented here and tested against the example designs, which must
//! pass without a finding.

use crate::input::{Design, DesignForm};
use crate::model::build::physical_stages;
use serde::Serialize;
use std::f64::consts::PI;

/// One implausible value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Implausible {
    /// Design-file key, e.g. `gears.face_width_mm[0]`.
    pub field: String,
    /// The value with its unit, e.g. `0.04 mm (b/m = 0.02)`.
    pub value: String,
    /// The plausible range, e.g. `b/m in [3, 30]`.
    pub plausible: String,
    /// The likely slip or consequence, in words.
    pub hint: String,
}

impl std::fmt::Display for Implausible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {} is implausible (plausible: {}): {}",
            self.field, self.value, self.plausible, self.hint
        )
    }
}

/// Plausible module, mm (fine-pitch instrument gears about 0.2, mill
/// drives about 50).
pub const MODULE_MM: (f64, f64) = (0.1, 100.0);
/// Plausible face width over module `b / m`.
pub const FACE_WIDTH_TO_MODULE: (f64, f64) = (3.0, 30.0);
/// Plausible Young's modulus, MPa (plastics about 2000-3000, steel 206 000,
/// tungsten carbide about 600 000 is not a gear material).
pub const YOUNGS_MODULUS_MPA: (f64, f64) = (1000.0, 450_000.0);
/// Plausible density, kg/m^3 (plastics about 1000-1400, steel 7850, bronze 8800).
pub const DENSITY_KG_M3: (f64, f64) = (800.0, 20_000.0);
/// Plausible total backlash per stage, in modules.
/// Below 0.001 m (2 um at module 2) every displacement of the model, scaled
/// by the half backlash, becomes enormous; zero-backlash (preloaded) gears
/// are outside the model anyway.
pub const BACKLASH_MODULES: (f64, f64) = (0.001, 0.25);
/// Plausible damping ratios (mesh and shaft).
pub const DAMPING_RATIO: (f64, f64) = (0.0, 0.3);
/// Plausible static transmission-error amplitude, um per mm of module.
pub const TE_UM_PER_MODULE: (f64, f64) = (0.0, 25.0);
/// Plausible largest pitch-line velocity of either stage, m/s.
pub const PITCH_LINE_VELOCITY_M_S: f64 = 100.0;
/// Plausible nominal line load `F_t / b`, N/mm.
pub const LINE_LOAD_N_MM: (f64, f64) = (0.1, 5000.0);
/// Plausible ratio of the potential-energy mean mesh stiffness to ISO
/// 6336-1 method B (the two agree within about 30 % for solid gears).
pub const PE_TO_ISO_STIFFNESS: (f64, f64) = (0.5, 2.0);

fn outside(v: f64, (lo, hi): (f64, f64)) -> bool {
    !(v >= lo && v <= hi)
}

/// The implausible values of `design` (empty for a dimensionless design and
/// for every example design). Errors while building the stages (which the
/// model would report anyway) give no finding.
pub fn check_plausible(design: &Design) -> Vec<Implausible> {
    let DesignForm::Physical(p) = &design.form else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut add = |field: String, value: String, plausible: String, hint: &str| {
        out.push(Implausible {
            field,
            value,
            plausible,
            hint: hint.to_string(),
        })
    };
    let g = &p.gears;
    for s in 0..2 {
        let (b, m) = (g.face_width_mm[s], g.module_mm[s]);
        if outside(m, MODULE_MM) {
            add(
                format!("gears.module_mm[{s}]"),
                format!("{m} mm"),
                format!("[{}, {}] mm", MODULE_MM.0, MODULE_MM.1),
                if m > MODULE_MM.1 {
                    "um typed as mm?"
                } else {
                    "metres typed as mm?"
                },
            );
        }
        if outside(b / m, FACE_WIDTH_TO_MODULE) {
            add(
                format!("gears.face_width_mm[{s}]"),
                format!("{b} mm (b/m = {:.3})", b / m),
                format!(
                    "b/m in [{}, {}]",
                    FACE_WIDTH_TO_MODULE.0, FACE_WIDTH_TO_MODULE.1
                ),
                if b < 1.0 {
                    "a face width in metres typed as mm?"
                } else if b / m < FACE_WIDTH_TO_MODULE.0 {
                    "a face width this narrow carries little load and bends the teeth unevenly"
                } else {
                    "a face width this wide for the module needs perfect alignment; check the units"
                },
            );
        }
        let backlash = p.mesh.backlash_mm[s];
        if outside(backlash / m, BACKLASH_MODULES) {
            add(
                format!("mesh.backlash_mm[{s}]"),
                format!("{backlash} mm ({:.3} m)", backlash / m),
                format!(
                    "[{}, {}] m = [{}, {}] mm",
                    BACKLASH_MODULES.0,
                    BACKLASH_MODULES.1,
                    BACKLASH_MODULES.0 * m,
                    BACKLASH_MODULES.1 * m
                ),
                if backlash / m > BACKLASH_MODULES.1 {
                    "a backlash in um typed as mm?"
                } else {
                    "a backlash in m typed as mm, or a preloaded (zero-backlash) mesh, which the \
                     model does not describe?"
                },
            );
        }
        let z = p.mesh.damping_ratio[s];
        if outside(z, DAMPING_RATIO) {
            add(
                format!("mesh.damping_ratio[{s}]"),
                format!("{z}"),
                format!("[{}, {}]", DAMPING_RATIO.0, DAMPING_RATIO.1),
                if z >= 1.0 {
                    "a percentage typed as a ratio? 7 % is 0.07"
                } else {
                    "mesh damping ratios of gears are 0.02-0.1"
                },
            );
        }
        let te = p.mesh.static_te_um.map_or(0.0, |v| v[s]);
        if outside(te / m, TE_UM_PER_MODULE) {
            add(
                format!("mesh.static_te_um[{s}]"),
                format!("{te} um"),
                format!("up to {} um for m = {m} mm", TE_UM_PER_MODULE.1 * m),
                "a transmission error in um for a peak-to-peak total, or in 0.1 um steps?",
            );
        }
    }
    let mat = &p.material;
    if outside(mat.youngs_modulus_mpa, YOUNGS_MODULUS_MPA) {
        add(
            "material.youngs_modulus_mpa".into(),
            format!("{} MPa", mat.youngs_modulus_mpa),
            format!("[{}, {}] MPa", YOUNGS_MODULUS_MPA.0, YOUNGS_MODULUS_MPA.1),
            if mat.youngs_modulus_mpa < YOUNGS_MODULUS_MPA.0 {
                "GPa typed as MPa? steel is 206000 MPa"
            } else {
                "Pa or kPa typed as MPa? steel is 206000 MPa"
            },
        );
    }
    if outside(mat.density_kg_m3, DENSITY_KG_M3) {
        add(
            "material.density_kg_m3".into(),
            format!("{} kg/m^3", mat.density_kg_m3),
            format!("[{}, {}] kg/m^3", DENSITY_KG_M3.0, DENSITY_KG_M3.1),
            if mat.density_kg_m3 < DENSITY_KG_M3.0 {
                "g/cm^3 or t/m^3 typed as kg/m^3? steel is 7850 kg/m^3"
            } else {
                "steel is 7850 kg/m^3"
            },
        );
    }
    if outside(p.shaft.damping_ratio, DAMPING_RATIO) {
        add(
            "shaft.damping_ratio".into(),
            format!("{}", p.shaft.damping_ratio),
            format!("[{}, {}]", DAMPING_RATIO.0, DAMPING_RATIO.1),
            "a percentage typed as a ratio? 2 % is 0.02",
        );
    }
    // Loads and speeds per stage: pinion torque and speed.
    let zf = design.teeth.map(f64::from);
    let top_rpm = design.operating.speed_rpm.map_or(0.0, |b| b[1]);
    for s in 0..2 {
        let (torque, rpm) = if s == 0 {
            (p.torque_nm, top_rpm)
        } else {
            (p.torque_nm * zf[1] / zf[0], top_rpm * zf[0] / zf[1])
        };
        let d = g.transverse_module_mm(s) * zf[2 * s];
        let line_load = 2000.0 * torque / d / g.face_width_mm[s];
        if outside(line_load, LINE_LOAD_N_MM) {
            let stage = if s == 0 { "" } else { " (stage 2)" };
            let high = line_load > LINE_LOAD_N_MM.1;
            let (field, value, slip) = match design.operating.input_power_kw {
                Some(kw) => (
                    format!("operating.input_power_kw{stage}"),
                    format!(
                        "{kw} kW, i.e. {:.2} N m at {top_rpm} rpm (line load F_t/b = \
                         {line_load:.3} N/mm in stage {})",
                        p.torque_nm,
                        s + 1
                    ),
                    if high {
                        "a power in W typed as kW, or gears far too small for it?"
                    } else {
                        "a power in MW typed as kW, or gears far too large for it?"
                    },
                ),
                None => (
                    format!("operating.input_torque_nm{stage}"),
                    format!(
                        "{} N m (line load F_t/b = {line_load:.3} N/mm in stage {})",
                        p.torque_nm,
                        s + 1
                    ),
                    if high {
                        "a torque in N mm typed as N m, or gears far too small for it?"
                    } else {
                        "a torque in kN m typed as N m, or gears far too large for it?"
                    },
                ),
            };
            add(
                field,
                value,
                format!("F_t/b in [{}, {}] N/mm", LINE_LOAD_N_MM.0, LINE_LOAD_N_MM.1),
                slip,
            );
        }
        let v = PI * d * rpm / 60_000.0;
        if v > PITCH_LINE_VELOCITY_M_S {
            add(
                "operating.input_speed_rpm".into(),
                format!(
                    "{top_rpm} rpm (pitch-line velocity {v:.1} m/s in stage {})",
                    s + 1
                ),
                format!("up to {PITCH_LINE_VELOCITY_M_S} m/s"),
                "rad/s or Hz typed as rpm? spur gears rarely run above 40 m/s",
            );
        }
    }
    // Bores: the fillet-foundation fit covers h_f = r_f / r_bore in
    // SAINSOT_H_F_RANGE; outside it the stiffness is evaluated at the end
    // of the range (a stiff hub, or a rim softer than the fit says).
    if let Ok(stages) = physical_stages(design.teeth, p) {
        use crate::stiffness::potential_energy::SAINSOT_H_F_RANGE as H_F;
        for i in 0..4 {
            let st = &stages[i / 2].mesh;
            let root = if i % 2 == 0 { &st.pinion } else { &st.wheel }.root_radius_mm;
            let h_f = root / (0.5 * g.bore_diameter_mm[i]);
            if outside(h_f, H_F) {
                add(
                    format!("gears.bore_diameter_mm[{i}]"),
                    format!(
                        "{} mm (root diameter {:.2} mm: h_f = r_f / r_bore = {h_f:.2})",
                        g.bore_diameter_mm[i],
                        2.0 * root
                    ),
                    format!(
                        "a bore with h_f in [{}, {}], the fillet-foundation fit's range (the stiffness is \
                         evaluated at its end)",
                        H_F.0, H_F.1
                    ),
                    if h_f > H_F.1 {
                        "a radius typed as a diameter, or cm as mm? a bore below r_f / 7 is a stiff hub"
                    } else {
                        "a rim thinner than the fit covers: a thin-rimmed gear is softer"
                    },
                );
            }
        }
    }
    // Stiffness: the potential-energy mean against ISO 6336-1.
    if let Ok(stages) = physical_stages(design.teeth, p) {
        for (s, st) in stages.iter().enumerate() {
            let ratio = st.curve.mean_n_per_m / st.iso.mesh_stiffness_n_per_m;
            if outside(ratio, PE_TO_ISO_STIFFNESS) {
                add(
                    format!("gears.bore_diameter_mm[{}, {}]", 2 * s, 2 * s + 1),
                    format!(
                        "[{}, {}] mm (potential-energy mesh stiffness {:.3e} N/m = {:.2} x ISO 6336-1 {:.3e} N/m)",
                        g.bore_diameter_mm[2 * s],
                        g.bore_diameter_mm[2 * s + 1],
                        st.curve.mean_n_per_m,
                        ratio,
                        st.iso.mesh_stiffness_n_per_m
                    ),
                    format!(
                        "a stiffness within [{}, {}] x ISO 6336-1",
                        PE_TO_ISO_STIFFNESS.0, PE_TO_ISO_STIFFNESS.1
                    ),
                    "the bore or rim lies outside the fillet-foundation fit; check the bore diameters",
                );
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::parse_design;
    use std::path::Path;

    fn ev(edit: impl Fn(String) -> String) -> Design {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml"),
        )
        .unwrap();
        parse_design(&edit(text), Path::new("ev.toml")).unwrap()
    }

    #[test]
    fn example_designs_are_plausible() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs");
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let d = crate::input::load_design(&path).unwrap();
            assert_eq!(check_plausible(&d), vec![], "{}", path.display());
        }
    }

    /// The unit slips of issue 9, each named by its key.
    #[test]
    fn unit_slips_are_named() {
        let cases: [(&str, &str, &str); 6] = [
            (
                "face_width_mm = [20.0, 24.0]",
                "face_width_mm = [0.04, 0.05]",
                "gears.face_width_mm[0]",
            ),
            (
                "youngs_modulus_mpa = 2.06e5",
                "youngs_modulus_mpa = 206",
                "material.youngs_modulus_mpa",
            ),
            (
                "backlash_mm = [0.08, 0.08]",
                "backlash_mm = [150, 150]",
                "mesh.backlash_mm[0]",
            ),
            (
                "density_kg_m3 = 7850.0",
                "density_kg_m3 = 7.85",
                "material.density_kg_m3",
            ),
            (
                "damping_ratio = [0.07, 0.07]",
                "damping_ratio = [7, 7]",
                "mesh.damping_ratio[0]",
            ),
            (
                "bore_diameter_mm = [22.0, 30.0, 25.0, 32.0]",
                "bore_diameter_mm = [1.0, 30.0, 25.0, 32.0]",
                "gears.bore_diameter_mm[0]",
            ),
        ];
        for (from, to, field) in cases {
            let d = ev(|t| {
                assert!(t.contains(from), "{from}");
                t.replace(from, to)
            });
            let found = check_plausible(&d);
            assert!(found.iter().any(|f| f.field == field), "{to}: {found:?}");
            let text = found.iter().find(|f| f.field == field).unwrap().to_string();
            assert!(
                text.contains("implausible") && text.contains("plausible:"),
                "{text}"
            );
        }
    }
}

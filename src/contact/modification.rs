//! Tooth flank modifications of one gear and the initial separations they
//! give (docs/model.md section 18).
//!
//! Every modification removes material from the flank, so it opens an
//! initial separation `>= 0` along the transverse line of action between
//! the flank and the unmodified involute of the mate. A profile
//! modification is a function of the position on the profile, written as
//! the roll length `xi = sqrt(r^2 - r_b^2)` (mm, transverse section): the
//! distance along the line of action from the gear's base tangency point to
//! a contact at radius `r`. Its active profile runs from the start of active
//! profile `xi_sap` (where the mate's tip circle cuts the line of action) to
//! the tip `xi_a`, the length of the path of contact `g_alpha` on both gears.
//! A lead modification is a function of the axial position `y` in
//! `[0, b]` (mm). Amounts are in um in the types and in m once checked.

use crate::error::{Error, Result, check_range};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Largest modification amount accepted, um (tip and root relief, lead
/// crowning, end relief, `|f_Hbeta|`, profile form amplitude).
pub const MAX_AMOUNT_UM: f64 = 500.0;

/// Largest number of profile form waves over the active profile.
pub const MAX_PROFILE_WAVES: f64 = 100.0;

/// How a relief grows from its start to its end (the tip for tip relief,
/// the start of active profile for root relief): with `t` in `[0, 1]` the
/// fraction of the relief's roll length, the separation is `C t` (linear) or
/// `C t^2` (parabolic, tangent to the involute at the start).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ReliefShape {
    /// Separation `C t`.
    #[default]
    Linear,
    /// Separation `C t^2`.
    Parabolic,
}

/// Where a tip or root relief starts on the gear's profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReliefStart {
    /// The diameter of the start circle, mm (transverse section). Tip
    /// relief: in `[d_sap, d_a)`; root relief: in `(d_sap, d_a]`, `d_sap`
    /// the start-of-active-profile diameter of the gear in this mesh.
    DiameterMm(f64),
    /// Roll length along the transverse line of action, mm, in
    /// `(0, g_alpha]`: from the tip for tip relief, from the start of active
    /// profile for root relief.
    RollLengthMm(f64),
}

/// A tip or root relief: a separation growing from 0 at its start to
/// `amount_um` at the tip (tip relief) or at the start of active profile
/// (root relief).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relief {
    /// Amount `C_a` (tip) or `C_f` (root) at the end of the relief, um, in
    /// `[0, 500]`.
    pub amount_um: f64,
    /// Where the relief starts.
    pub start: ReliefStart,
    /// Linear or parabolic growth.
    #[serde(default)]
    pub shape: ReliefShape,
}

/// End relief: a separation `amount_um` at each face end falling linearly
/// to 0 over `length_mm` (both ends).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndRelief {
    /// Amount at each face end, um, in `[0, 500]`.
    pub amount_um: f64,
    /// Length from each face end, mm, in `(0, b/2]`.
    pub length_mm: f64,
}

/// Tooth-periodic profile form deviation: sinusoidal waviness along the
/// active profile, separation `A (1 - cos(2 pi w s))` with `s` in `[0, 1]`
/// the fraction of the active profile's roll length from its start (so 0 at
/// the start of active profile, mean `A`, peak `2 A`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileForm {
    /// Amplitude `A`, um, in `[0, 500]`.
    pub amplitude_um: f64,
    /// Number of periods `w` between the start of active profile and the
    /// tip, in `(0, 100]`.
    pub waves: f64,
}

/// The modifications of one flank of one gear. `Default` is the unmodified
/// involute helicoid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct FlankModification {
    /// Tip relief (amount `C_a` at the tip).
    pub tip_relief: Option<Relief>,
    /// Root relief (amount at the start of active profile).
    pub root_relief: Option<Relief>,
    /// Lead crowning `C_b`, um, in `[0, 500]`: the amount at each face end,
    /// parabolic, `C_b (2 y / b - 1)^2`.
    pub crowning_um: f64,
    /// End relief at both face ends.
    pub end_relief: Option<EndRelief>,
    /// Helix slope deviation `f_Hbeta`, um, in `[-500, 500]`: a separation
    /// growing linearly from 0 at `y = 0` to `f_Hbeta` at `y = b`. The
    /// pinion's and the wheel's add; a negative sum is the same tilt the
    /// other way, `|f| (1 - y / b)` (separations are measured from the
    /// first point to touch).
    pub helix_slope_um: f64,
    /// Tooth-periodic profile form deviation.
    pub profile_form: Option<ProfileForm>,
}

/// Both flanks of one gear: the drive flank carries positive torque, the
/// coast flank negative torque.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct GearFlanks {
    /// Drive flank.
    pub drive: FlankModification,
    /// Coast flank; `None`: the same as the drive flank.
    pub coast: Option<FlankModification>,
}

impl GearFlanks {
    /// The coast flank's modifications (the drive flank's when not given).
    pub fn coast_or_drive(&self) -> &FlankModification {
        self.coast.as_ref().unwrap_or(&self.drive)
    }
}

/// The active profile of one gear in its mesh, in roll lengths (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ActiveProfile {
    /// Transverse base radius, mm.
    pub base_radius_mm: f64,
    /// Roll length of the start of active profile, mm.
    pub sap_mm: f64,
    /// Roll length of the tip, mm.
    pub tip_mm: f64,
}

impl ActiveProfile {
    /// Diameter at roll length `xi_mm`, mm.
    pub fn diameter_mm(&self, xi_mm: f64) -> f64 {
        2.0 * (self.base_radius_mm.powi(2) + xi_mm * xi_mm).sqrt()
    }

    /// Length of the active profile (`g_alpha`), mm.
    pub fn length_mm(&self) -> f64 {
        self.tip_mm - self.sap_mm
    }
}

/// A checked relief ramp: separation `amount_m * t^n`, `t` the distance
/// from `start_mm` towards the relieved end over `length_mm`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ramp {
    start_mm: f64,
    inv_length: f64,
    amount_m: f64,
    parabolic: bool,
}

impl Ramp {
    fn at(&self, distance_mm: f64) -> f64 {
        if distance_mm <= 0.0 {
            return 0.0;
        }
        let t = distance_mm * self.inv_length;
        if self.parabolic {
            self.amount_m * t * t
        } else {
            self.amount_m * t
        }
    }
}

/// The profile modifications of one flank, checked against its active
/// profile: the separation (m) at roll length `xi` (mm).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct ProfileSeparation {
    tip: Option<Ramp>,
    root: Option<Ramp>,
    /// `(amplitude m, 2 pi w / length, sap)`.
    form: Option<(f64, f64, f64)>,
}

impl ProfileSeparation {
    /// Separation at roll length `xi_mm`, m (>= 0).
    pub fn at(&self, xi_mm: f64) -> f64 {
        self.at_with_form(xi_mm, self.form_at(xi_mm))
    }

    /// The profile form waviness alone at `xi_mm`, m (0 without one): the
    /// term of [`Self::at`] that takes a cosine.
    pub fn form_at(&self, xi_mm: f64) -> f64 {
        match self.form {
            Some((a, k, sap)) => a * (1.0 - (k * (xi_mm - sap)).cos()),
            None => 0.0,
        }
    }

    /// [`Self::at`] with the waviness term given (`form_m`, the value of
    /// [`Self::form_at`] there, of this or an equal waviness): the same
    /// sum in the same order, so the same bits.
    pub fn at_with_form(&self, xi_mm: f64, form_m: f64) -> f64 {
        let mut s = 0.0;
        if let Some(r) = &self.tip {
            s += r.at(xi_mm - r.start_mm);
        }
        if let Some(r) = &self.root {
            s += r.at(r.start_mm - xi_mm);
        }
        if self.form.is_some() {
            s += form_m;
        }
        s
    }

    /// Whether `other` has the same waviness (so the same [`Self::form_at`]).
    pub fn same_form(&self, other: &ProfileSeparation) -> bool {
        let bits = |f: Option<(f64, f64, f64)>| f.map(|(a, k, s)| [a, k, s].map(f64::to_bits));
        bits(self.form) == bits(other.form)
    }
}

/// The lead modifications of one flank (crowning, end relief; the helix
/// slope is combined over the pair, [`pair_helix_slope_m`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct LeadSeparation {
    crowning_m: f64,
    /// `(amount m, length mm)`.
    end: Option<(f64, f64)>,
    face_width_mm: f64,
}

impl LeadSeparation {
    /// Separation at axial position `y_mm` in `[0, b]`, m (>= 0).
    pub fn at(&self, y_mm: f64) -> f64 {
        let b = self.face_width_mm;
        let mut s = 0.0;
        if self.crowning_m != 0.0 {
            let t = 2.0 * y_mm / b - 1.0;
            s += self.crowning_m * t * t;
        }
        if let Some((a, l)) = self.end {
            s += a * ((l - y_mm) / l).max(0.0) + a * ((y_mm - (b - l)) / l).max(0.0);
        }
        s
    }

    /// True when the flank has no crowning or end relief.
    pub fn is_none(&self) -> bool {
        self.crowning_m == 0.0 && self.end.is_none()
    }
}

/// Separation of the pair's combined helix slope `f = f_1 + f_2` (m) at
/// `y_mm`: `f y / b` for `f >= 0`, `|f| (1 - y / b)` for `f < 0`.
pub(super) fn pair_helix_slope_m(slope_m: f64, y_mm: f64, face_width_mm: f64) -> f64 {
    let t = y_mm / face_width_mm;
    if slope_m >= 0.0 {
        slope_m * t
    } else {
        -slope_m * (1.0 - t)
    }
}

/// Which end of the profile a relief belongs to.
#[derive(Clone, Copy)]
enum End {
    Tip,
    Root,
}

impl FlankModification {
    /// True when the flank has a lead modification (crowning, end relief or
    /// helix slope), which needs more than one slice even on a spur gear.
    pub fn has_lead_modification(&self) -> bool {
        self.crowning_um != 0.0 || self.end_relief.is_some() || self.helix_slope_um != 0.0
    }

    /// Checks the flank against its gear's active profile and the face
    /// width; errors name `field.key` (e.g. `pinion.drive.crowning_um`).
    pub(super) fn check(
        &self,
        field: &str,
        profile: &ActiveProfile,
        face_width_mm: f64,
    ) -> Result<(ProfileSeparation, LeadSeparation)> {
        let tip = self
            .tip_relief
            .as_ref()
            .map(|r| ramp(&format!("{field}.tip_relief"), r, profile, End::Tip))
            .transpose()?;
        let root = self
            .root_relief
            .as_ref()
            .map(|r| ramp(&format!("{field}.root_relief"), r, profile, End::Root))
            .transpose()?;
        if let (Some(t), Some(r)) = (&tip, &root)
            && r.start_mm > t.start_mm + 1e-9
        {
            return Err(Error::invalid(
                format!("{field}.root_relief.start"),
                format!("{} mm", profile.diameter_mm(r.start_mm)),
                format!(
                    "a start diameter <= the tip relief's start ({} mm): the reliefs must not overlap",
                    profile.diameter_mm(t.start_mm)
                ),
            ));
        }
        let form = match &self.profile_form {
            None => None,
            Some(f) => {
                let a = amount(
                    &format!("{field}.profile_form.amplitude_um"),
                    f.amplitude_um,
                )?;
                let w = f.waves;
                if !(w.is_finite() && w > 0.0 && w <= MAX_PROFILE_WAVES) {
                    return Err(Error::invalid(
                        format!("{field}.profile_form.waves"),
                        w,
                        format!("a number in (0, {MAX_PROFILE_WAVES}]"),
                    ));
                }
                Some((a, 2.0 * PI * w / profile.length_mm(), profile.sap_mm))
            }
        };
        let crowning_m = amount(&format!("{field}.crowning_um"), self.crowning_um)?;
        let end = match &self.end_relief {
            None => None,
            Some(e) => {
                let a = amount(&format!("{field}.end_relief.amount_um"), e.amount_um)?;
                let l = e.length_mm;
                if !(l.is_finite() && l > 0.0 && l <= face_width_mm / 2.0) {
                    return Err(Error::invalid(
                        format!("{field}.end_relief.length_mm"),
                        l,
                        format!(
                            "a length in (0, {}] mm (half the face width)",
                            face_width_mm / 2.0
                        ),
                    ));
                }
                Some((a, l))
            }
        };
        check_range(
            &format!("{field}.helix_slope_um"),
            self.helix_slope_um,
            -MAX_AMOUNT_UM,
            MAX_AMOUNT_UM,
        )?;
        Ok((
            ProfileSeparation { tip, root, form },
            LeadSeparation {
                crowning_m,
                end,
                face_width_mm,
            },
        ))
    }
}

/// An amount in `[0, 500]` um, returned in m.
fn amount(field: &str, um: f64) -> Result<f64> {
    Ok(check_range(field, um, 0.0, MAX_AMOUNT_UM)? * 1e-6)
}

fn ramp(field: &str, relief: &Relief, profile: &ActiveProfile, end: End) -> Result<Ramp> {
    let amount_m = amount(&format!("{field}.amount_um"), relief.amount_um)?;
    let g = profile.length_mm();
    let d_sap = profile.diameter_mm(profile.sap_mm);
    let d_tip = profile.diameter_mm(profile.tip_mm);
    let start_mm = match relief.start {
        ReliefStart::DiameterMm(d) => {
            let ok = d.is_finite()
                && match end {
                    End::Tip => d >= d_sap && d < d_tip,
                    End::Root => d > d_sap && d <= d_tip,
                };
            if !ok {
                let range = match end {
                    End::Tip => format!("[{d_sap}, {d_tip})"),
                    End::Root => format!("({d_sap}, {d_tip}]"),
                };
                return Err(Error::invalid(
                    format!("{field}.start.diameter_mm"),
                    d,
                    format!("a diameter in {range} mm (the gear's active profile in this mesh)"),
                ));
            }
            let xi = ((d / 2.0).powi(2) - profile.base_radius_mm.powi(2))
                .max(0.0)
                .sqrt();
            xi.clamp(profile.sap_mm, profile.tip_mm)
        }
        ReliefStart::RollLengthMm(l) => {
            if !(l.is_finite() && l > 0.0 && l <= g * (1.0 + 1e-12)) {
                return Err(Error::invalid(
                    format!("{field}.start.roll_length_mm"),
                    l,
                    format!("a length in (0, {g}] mm (the length of the active profile)"),
                ));
            }
            match end {
                End::Tip => (profile.tip_mm - l).max(profile.sap_mm),
                End::Root => (profile.sap_mm + l).min(profile.tip_mm),
            }
        }
    };
    let length = match end {
        End::Tip => profile.tip_mm - start_mm,
        End::Root => start_mm - profile.sap_mm,
    };
    Ok(Ramp {
        start_mm,
        inv_length: 1.0 / length,
        amount_m,
        parabolic: relief.shape == ReliefShape::Parabolic,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const PROFILE: ActiveProfile = ActiveProfile {
        base_radius_mm: 30.0,
        sap_mm: 5.0,
        tip_mm: 15.0,
    };

    fn field(e: Error) -> String {
        match e {
            Error::Invalid { field, .. } => field,
            other => panic!("{other}"),
        }
    }

    #[test]
    fn tip_relief_linear_and_parabolic() {
        for (shape, mid) in [(ReliefShape::Linear, 5.0), (ReliefShape::Parabolic, 2.5)] {
            let m = FlankModification {
                tip_relief: Some(Relief {
                    amount_um: 10.0,
                    start: ReliefStart::RollLengthMm(4.0),
                    shape,
                }),
                ..Default::default()
            };
            let (p, l) = m.check("pinion.drive", &PROFILE, 20.0).unwrap();
            assert!(l.is_none() && p.tip.is_some());
            assert_eq!(p.at(11.0), 0.0);
            assert_eq!(p.at(6.0), 0.0);
            assert_relative_eq!(p.at(13.0), mid * 1e-6, max_relative = 1e-12);
            assert_relative_eq!(p.at(15.0), 10e-6, max_relative = 1e-12);
        }
    }

    #[test]
    fn root_relief_from_a_diameter() {
        let d = PROFILE.diameter_mm(8.0);
        let m = FlankModification {
            root_relief: Some(Relief {
                amount_um: 6.0,
                start: ReliefStart::DiameterMm(d),
                shape: ReliefShape::Linear,
            }),
            ..Default::default()
        };
        let (p, _) = m.check("wheel.coast", &PROFILE, 20.0).unwrap();
        assert_relative_eq!(p.at(5.0), 6e-6, max_relative = 1e-9);
        assert_relative_eq!(p.at(6.5), 3e-6, max_relative = 1e-9);
        assert_eq!(p.at(9.0), 0.0);
    }

    #[test]
    fn lead_crowning_end_relief_and_helix_slope() {
        let m = FlankModification {
            crowning_um: 4.0,
            end_relief: Some(EndRelief {
                amount_um: 2.0,
                length_mm: 5.0,
            }),
            ..Default::default()
        };
        let (_, l) = m.check("pinion.drive", &PROFILE, 20.0).unwrap();
        assert_relative_eq!(l.at(10.0), 0.0);
        assert_relative_eq!(l.at(0.0), 6e-6, max_relative = 1e-12);
        assert_relative_eq!(l.at(20.0), 6e-6, max_relative = 1e-12);
        // y = 2.5: crowning 4 (0.75)^2 = 2.25, end relief 2 * 0.5 = 1.
        assert_relative_eq!(l.at(2.5), 3.25e-6, max_relative = 1e-12);
        assert_relative_eq!(pair_helix_slope_m(8e-6, 5.0, 20.0), 2e-6);
        assert_relative_eq!(pair_helix_slope_m(-8e-6, 5.0, 20.0), 6e-6);
        assert_eq!(pair_helix_slope_m(-8e-6, 20.0, 20.0), 0.0);
    }

    #[test]
    fn profile_form_is_periodic_and_non_negative() {
        let m = FlankModification {
            profile_form: Some(ProfileForm {
                amplitude_um: 1.0,
                waves: 2.0,
            }),
            ..Default::default()
        };
        let (p, _) = m.check("pinion.drive", &PROFILE, 20.0).unwrap();
        assert!(p.at(5.0).abs() < 1e-20);
        assert_relative_eq!(p.at(7.5), 2e-6, max_relative = 1e-12);
        assert!(p.at(10.0).abs() < 1e-18);
        for k in 0..=100 {
            assert!(p.at(5.0 + 0.1 * k as f64) >= 0.0);
        }
    }

    #[test]
    fn bad_values_name_the_field() {
        let relief = |amount_um, start| FlankModification {
            tip_relief: Some(Relief {
                amount_um,
                start,
                shape: ReliefShape::Linear,
            }),
            ..Default::default()
        };
        let f = |m: FlankModification| field(m.check("pinion.drive", &PROFILE, 20.0).unwrap_err());
        assert_eq!(
            f(relief(600.0, ReliefStart::RollLengthMm(2.0))),
            "pinion.drive.tip_relief.amount_um"
        );
        assert_eq!(
            f(relief(10.0, ReliefStart::RollLengthMm(10.5))),
            "pinion.drive.tip_relief.start.roll_length_mm"
        );
        assert_eq!(
            f(relief(10.0, ReliefStart::RollLengthMm(0.0))),
            "pinion.drive.tip_relief.start.roll_length_mm"
        );
        // The tip diameter itself is not a tip relief start.
        let d_tip = PROFILE.diameter_mm(15.0);
        assert_eq!(
            f(relief(10.0, ReliefStart::DiameterMm(d_tip))),
            "pinion.drive.tip_relief.start.diameter_mm"
        );
        assert_eq!(
            f(relief(10.0, ReliefStart::DiameterMm(f64::NAN))),
            "pinion.drive.tip_relief.start.diameter_mm"
        );
        let overlap = FlankModification {
            root_relief: Some(Relief {
                amount_um: 5.0,
                start: ReliefStart::RollLengthMm(8.0),
                shape: ReliefShape::Linear,
            }),
            ..relief(10.0, ReliefStart::RollLengthMm(4.0))
        };
        assert_eq!(f(overlap), "pinion.drive.root_relief.start");
        assert_eq!(
            f(FlankModification {
                crowning_um: -1.0,
                ..Default::default()
            }),
            "pinion.drive.crowning_um"
        );
        assert_eq!(
            f(FlankModification {
                helix_slope_um: 501.0,
                ..Default::default()
            }),
            "pinion.drive.helix_slope_um"
        );
        assert_eq!(
            f(FlankModification {
                end_relief: Some(EndRelief {
                    amount_um: 1.0,
                    length_mm: 11.0
                }),
                ..Default::default()
            }),
            "pinion.drive.end_relief.length_mm"
        );
        assert_eq!(
            f(FlankModification {
                profile_form: Some(ProfileForm {
                    amplitude_um: 1.0,
                    waves: 0.0
                }),
                ..Default::default()
            }),
            "pinion.drive.profile_form.waves"
        );
    }

    #[test]
    fn toml_form_and_defaults() {
        let text = r#"
            crowning_um = 5.0
            [tip_relief]
            amount_um = 12.0
            start = { roll_length_mm = 3.0 }
            shape = "parabolic"
        "#;
        let m: FlankModification = toml::from_str(text).unwrap();
        assert_eq!(m.crowning_um, 5.0);
        assert_eq!(m.tip_relief.unwrap().start, ReliefStart::RollLengthMm(3.0));
        assert_eq!(m.tip_relief.unwrap().shape, ReliefShape::Parabolic);
        assert!(toml::from_str::<FlankModification>("crowning = 1.0").is_err());
        let g = GearFlanks::default();
        assert_eq!(g.coast_or_drive(), &FlankModification::default());
    }
}

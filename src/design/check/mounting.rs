//! The mounting of a phasing, rounded to a manufacturable resolution.

use crate::error::Result;
use crate::input::Design;
use crate::model::GearTrain;
use serde::Serialize;

/// The mounting of a phasing, rounded to a manufacturable resolution.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Mounting {
    /// `absolute` (tooth centreline of gear 2 to tooth centreline of gear 3,
    /// needs `[phasing] layout_angle_deg` and a physical design) or
    /// `relative` (turn of gear 3 from its `phi2 = 0` position).
    pub reference: String,
    /// The rounded angle (degrees, forward direction of rotation, in
    /// `[0, period)`).
    pub angle_deg: f64,
    /// The phasing that angle gives (cycles).
    pub phi2: f64,
    /// Mounting-angle period `360 / lcm(z2, z3)` (degrees).
    pub period_deg: f64,
    /// The sentence for the drawing.
    pub note: String,
    /// The full datum (absolute reference only).
    pub datum: Option<crate::datum::MountingDatum>,
}

impl Mounting {
    /// Helical designs with an absolute datum: the transverse planes the
    /// tooth centrelines of [`Mounting::note`] are taken in (the mid-face
    /// planes of gear 2 and gear 3), with the words naming them
    /// ([`crate::datum::HelicalPlanes::phrase`]). `None` for spur designs and
    /// relative mountings (turning gear 3 rigidly is the same angle in every
    /// plane).
    pub fn planes(&self) -> Option<&crate::datum::HelicalPlanes> {
        self.datum.as_ref().and_then(|d| d.planes.as_ref())
    }
}

/// The mounting of `phi2` rounded to `res` degrees (or to the spline
/// positions): absolute with a layout angle on a physical design, else
/// relative to the `phi2 = 0` position. Helical designs: the absolute note
/// takes the tooth centrelines in the mid-face transverse planes of gear 2
/// and gear 3 and says so (docs/mounting-datum.md, "Helical gears").
pub(super) fn mounting_of(
    design: &Design,
    train: &GearTrain,
    phi2: f64,
    res: f64,
) -> Result<Mounting> {
    use crate::datum::{OperatingCase, Resolution, Rotation, mounting_change, mounting_datum};
    let rule = train.phasing();
    let period = rule.mounting_angle_period_deg;
    let tol = design.advisor.mounting_tolerance_deg;
    if let Some((layout, p)) = absolute_layout(design, train) {
        {
            let st = crate::model::build::physical_stages(design.teeth, p)?;
            let datum = mounting_datum(
                &st[0].mesh,
                &st[1].mesh,
                layout,
                phi2,
                OperatingCase::NORMAL,
                tol,
            )?;
            let resolution = match design.spline_positions {
                Some(n) => Resolution::Spline {
                    teeth: n,
                    origin_deg: 0.0,
                },
                None => Resolution::StepDeg(res.min(period)),
            };
            let r = datum.round_to(resolution)?;
            let rounded = mounting_datum(
                &st[0].mesh,
                &st[1].mesh,
                layout,
                r.phi2,
                OperatingCase::NORMAL,
                tol,
            )?;
            return Ok(Mounting {
                reference: "absolute".into(),
                angle_deg: r.angle_deg,
                phi2: r.phi2,
                period_deg: period,
                note: rounded.drawing_note.clone(),
                datum: Some(rounded),
            });
        }
    }
    let change = mounting_change(design.teeth[1], design.teeth[2], phi2, Rotation::Forward)?;
    let step = res.min(period);
    let mut angle = (change.change_deg / step).round() * step;
    if angle >= period - 1e-9 * period {
        angle = 0.0;
    }
    let phi = phi2_of_turn(design, train, angle);
    Ok(Mounting {
        reference: "relative".into(),
        angle_deg: angle,
        phi2: phi,
        period_deg: period,
        note: format!(
            "turn gear 3 on the intermediate shaft by {angle:.3} deg relative to gear 2 from its phi_2 = 0 \
             position, in the forward direction of rotation (mesh states repeat every {period:.3} deg; give \
             [phasing] layout_angle_deg for the absolute tooth-to-tooth dimension)"
        ),
        datum: None,
    })
}

/// The layout angle and gear data when the mounting of `design` is an
/// absolute datum (tooth centreline of gear 2 to one of gear 3): a
/// physical design with `[phasing] layout_angle_deg` and a mounting
/// tolerance in `(0, period / 2)`; `None`: the mounting is a turn of gear 3
/// relative to its `phi2 = 0` position.
fn absolute_layout<'a>(
    design: &'a Design,
    train: &GearTrain,
) -> Option<(f64, &'a crate::input::PhysicalSpec)> {
    let period = train.phasing().mounting_angle_period_deg;
    let tol = design.advisor.mounting_tolerance_deg;
    match (design.layout_angle_deg, &design.form) {
        (Some(layout), crate::input::DesignForm::Physical(p))
            if tol > 0.0 && tol < period / 2.0 =>
        {
            Some((layout, p))
        }
        _ => None,
    }
}

/// The phasing of a turn of gear 3 by `angle` deg from its `phi2 = 0`
/// position: `change = -(360 / z3) phi2 (mod period)`, so `phi2 = -(z3 /
/// 360) change`.
fn phi2_of_turn(design: &Design, train: &GearTrain, angle: f64) -> f64 {
    train
        .phasing()
        .reduce(-angle * design.teeth[2] as f64 / 360.0)
}

/// The phasing (in `[0, Phi_2)`) that the mounting angle `angle_deg` of
/// the check's [`Mounting`] gives: the inverse of its absolute datum (mid-face
/// planes for helical gears) or of its relative turn, whichever the design
/// gets.
pub fn phi2_of_mounting(design: &Design, train: &GearTrain, angle_deg: f64) -> Result<f64> {
    if !angle_deg.is_finite() {
        return Err(crate::error::Error::invalid(
            "mounting_angle_deg",
            angle_deg,
            "a finite angle in degrees",
        ));
    }
    match absolute_layout(design, train) {
        Some((layout, p)) => {
            let st = crate::model::build::physical_stages(design.teeth, p)?;
            let phi = crate::datum::phi2_from_mounting(
                &st[0].mesh,
                &st[1].mesh,
                layout,
                angle_deg,
                crate::datum::OperatingCase::NORMAL,
            )?;
            Ok(train.phasing().reduce(phi))
        }
        None => Ok(phi2_of_turn(design, train, angle_deg)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn mounting(text: &str) -> Mounting {
        let design = crate::input::parse_design(text, Path::new("test.toml")).unwrap();
        let train = crate::model::build::train_from_design(&design).unwrap();
        mounting_of(&design, &train, 0.1, 0.01).unwrap()
    }

    /// A helical design's note names the mid-face planes; the spur EV
    /// reducer's note does not change.
    #[test]
    fn helical_note_names_the_transverse_planes() {
        let helical = include_str!("../../../tests/fixtures/helical-relief.toml");
        let m = mounting(&format!("{helical}\n[phasing]\nlayout_angle_deg = 180.0\n"));
        assert_eq!(m.reference, "absolute");
        assert!(
            m.note.contains(
                "tooth centrelines taken in the mid-face transverse planes of gear 2 and gear 3 \
                 (helices: gear 2 20 deg right hand, gear 3 18 deg right hand)"
            ),
            "{}",
            m.note
        );
        assert!(m.planes().is_some());
        let spur = mounting(include_str!("../../../designs/spur-reducer.toml"));
        assert_eq!(spur.reference, "absolute");
        assert!(spur.planes().is_none());
        assert!(
            spur.note.starts_with(
                "Tooth centreline of gear 3 at 2.15 deg from the tooth centreline of gear 2, \
                 measured in the forward direction of rotation of the intermediate shaft, +/- 0.50 deg"
            ),
            "{}",
            spur.note
        );
        let json = serde_json::to_value(&spur).unwrap();
        assert!(json["datum"].get("planes").is_none());
    }

    /// The inverse gives back the rounded phasing of every kind of
    /// mounting: absolute (spur and helical, mid-face planes) and relative
    /// (no layout angle; a layout angle with a tolerance of half the period
    /// or more, where the check falls back to the relative turn).
    #[test]
    fn phi2_of_mounting_inverts_every_kind_of_mounting() {
        let spur = include_str!("../../../designs/spur-reducer.toml");
        let helical = include_str!("../../../tests/fixtures/helical-relief.toml");
        let wide = spur.replace(
            "mounting_tolerance_deg = 0.5",
            "mounting_tolerance_deg = 5.0",
        );
        let cases = [
            (spur.to_string(), "absolute"),
            (
                format!("{helical}\n[phasing]\nlayout_angle_deg = 180.0\n"),
                "absolute",
            ),
            (helical.to_string(), "relative"),
            (wide, "relative"),
        ];
        for (text, reference) in cases {
            let design = crate::input::parse_design(&text, Path::new("test.toml")).unwrap();
            let train = crate::model::build::train_from_design(&design).unwrap();
            for phi in [0.0, 0.1, 0.37] {
                let phi = train.phasing().reduce(phi);
                let m = mounting_of(&design, &train, phi, 0.01).unwrap();
                assert_eq!(m.reference, reference, "{}", design.name);
                let back = phi2_of_mounting(&design, &train, m.angle_deg).unwrap();
                let period = train.phasing().phasing_range;
                let d = (back - m.phi2).abs();
                assert!(
                    d.min(period - d) < 1e-9,
                    "{}: {back} vs {}",
                    design.name,
                    m.phi2
                );
            }
        }
        let design = crate::input::parse_design(spur, Path::new("test.toml")).unwrap();
        let train = crate::model::build::train_from_design(&design).unwrap();
        assert!(phi2_of_mounting(&design, &train, f64::NAN).is_err());
    }
}

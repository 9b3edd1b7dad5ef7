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
    if let (Some(layout), crate::input::DesignForm::Physical(p)) =
        (design.layout_angle_deg, &design.form)
        && tol > 0.0
        && tol < period / 2.0
    {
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
    // change = -(360 / z3) phi2 (mod period)  =>  phi2 = -(z3 / 360) change.
    let phi = rule.reduce(-angle * design.teeth[2] as f64 / 360.0);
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
}

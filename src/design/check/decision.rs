//! The decision sentence that weighs the gain against its uncertainty and
//! the mounting tolerance.

use super::*;

/// What the decision sentence is made of.
pub(super) struct DecisionInputs {
    /// An order objective in words (`None` for the RMS objective): its
    /// reductions are stated in dB first.
    pub(super) order: Option<String>,
    pub(super) matters: bool,
    pub(super) rule_matters: bool,
    pub(super) reduction: f64,
    pub(super) uncertainty_pp: f64,
    pub(super) tolerance_loss_pct: f64,
    pub(super) spread_threshold_pct: f64,
    pub(super) mounting: Mounting,
    pub(super) resolution_deg: f64,
    pub(super) tolerance_deg: f64,
    pub(super) mounting_reduction: f64,
    pub(super) converged: bool,
}

/// Digits that show a value at `resolution`.
pub(super) fn decimals(resolution: f64) -> usize {
    if resolution >= 1.0 {
        0
    } else {
        (-resolution.log10()).ceil().clamp(1.0, 4.0) as usize
    }
}

pub(super) fn decision_text(d: &DecisionInputs) -> String {
    let caveat = if d.converged {
        ""
    } else {
        " The speed grid did not meet its convergence tolerance; treat the figures as estimates."
    };
    if d.matters {
        let p = decimals(d.resolution_deg);
        let m = &d.mounting;
        let what = match m.reference.as_str() {
            "absolute" => format!(
                "Mount gear 3 with a tooth centreline at {:.p$} deg +/- {} deg from a tooth centreline of gear 2, \
                 measured in the forward direction of rotation of the intermediate shaft{} (layout angle {} deg, \
                 gear 1 driving; docs/mounting-datum.md; equivalent every {:.3} deg)",
                m.angle_deg,
                d.tolerance_deg,
                m.planes()
                    .map_or(String::new(), |p| format!(", {}", p.phrase)),
                m.datum.as_ref().map_or(0.0, |x| x.layout_angle_deg),
                m.period_deg
            ),
            _ => format!(
                "Mount gear 3 turned {:.p$} deg +/- {} deg from its phi_2 = 0 position, in the forward direction \
                 of rotation (docs/mounting-datum.md; equivalent every {:.3} deg)",
                m.angle_deg, d.tolerance_deg, m.period_deg
            ),
        };
        if let Some(order) = &d.order {
            return format!(
                "{what}: {order}: {:.2} dB +/- {:.2} dB below the worst mounting ({:.1} % +/- {:.1} % of the \
                 level); the tolerance costs at most {:.2} dB.{caveat}",
                db_of_reduction(d.mounting_reduction),
                db_uncertainty(d.mounting_reduction, d.uncertainty_pp),
                d.mounting_reduction,
                d.uncertainty_pp,
                db_of_reduction(d.tolerance_loss_pct)
            );
        }
        format!(
            "{what}: {:.1} % +/- {:.1} % less vibration over the band than the worst mounting; the tolerance \
             costs at most {:.1} %.{caveat}",
            d.mounting_reduction, d.uncertainty_pp, d.tolerance_loss_pct
        )
    } else if let Some(order) = &d.order {
        let gain = format!(
            "{:.2} dB ({:.2} % of the level)",
            db_of_reduction(d.reduction),
            d.reduction
        );
        let why = if d.reduction <= d.spread_threshold_pct {
            format!(
                "{order}: the best mounting gains only {gain} over the worst (threshold {} %)",
                d.spread_threshold_pct
            )
        } else if d.reduction <= d.uncertainty_pp {
            format!(
                "{order}: the best mounting's gain of {gain} is within the numerical uncertainty of \
                 +/- {:.2} dB",
                db_uncertainty(d.reduction, d.uncertainty_pp)
            )
        } else {
            format!(
                "{order}: the best mounting's gain of {gain} is less than the {:.2} dB the mounting \
                 tolerance can cost",
                db_of_reduction(d.tolerance_loss_pct)
            )
        };
        format!(
            "Phasing does not matter for this set: any mounting will do ({why}{}).{caveat}",
            if d.rule_matters {
                ", although the gcd rule alone would call it worth optimising"
            } else {
                ""
            }
        )
    } else {
        let why = if d.reduction <= d.spread_threshold_pct {
            format!(
                "the best mounting gains only {:.2} % over the worst (threshold {} %)",
                d.reduction, d.spread_threshold_pct
            )
        } else if d.reduction <= d.uncertainty_pp {
            format!(
                "the best mounting's gain of {:.2} % is within the numerical uncertainty of +/- {:.2} %",
                d.reduction, d.uncertainty_pp
            )
        } else {
            format!(
                "the best mounting's gain of {:.2} % is less than the {:.2} % the mounting tolerance can cost",
                d.reduction, d.tolerance_loss_pct
            )
        };
        format!(
            "Phasing does not matter for this set: any mounting will do ({why}{}).{caveat}",
            if d.rule_matters {
                ", although the gcd rule alone would call it worth optimising"
            } else {
                ""
            }
        )
    }
}

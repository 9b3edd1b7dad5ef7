//! The `[phasing]` section: mounting positions and the layout angle of the intermediate shaft.

use serde::Deserialize;

use super::common::*;
use crate::error::Result;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPhasing {
    pub(super) positions: Option<i64>,
    pub(super) layout_angle_deg: Option<f64>,
}

/// The checked `[phasing]` section: (spline positions, layout angle in
/// degrees); both `None` when the section is absent.
pub(super) fn check_phasing(raw: Option<RawPhasing>) -> Result<(Option<u32>, Option<f64>)> {
    let Some(p) = raw else {
        return Ok((None, None));
    };
    Ok((
        p.positions
            .map(|n| check_int("phasing.positions", n, (1, 100_000)))
            .transpose()?,
        p.layout_angle_deg
            .map(|v| check_interval("phasing.layout_angle_deg", v, (-360.0, true), (360.0, true)))
            .transpose()?,
    ))
}

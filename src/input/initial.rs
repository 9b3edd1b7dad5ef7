//! The `[initial]` section: the initial state of the integration.

use serde::Deserialize;

use super::common::*;
use crate::error::Result;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawInitial {
    pub(super) state: Vec<f64>,
}

/// The checked initial state `[q1, q2, q3, q1', q2', q3']`; all zeros when
/// the section is absent.
pub(super) fn check_initial(raw: Option<RawInitial>) -> Result<[f64; 6]> {
    match raw {
        None => Ok([0.0; 6]),
        Some(init) => each::<6>("initial.state", init.state, check_finite),
    }
}

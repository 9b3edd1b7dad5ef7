//! The `[rating]` section: ISO 6336 strength limits and rating factors.

use serde::{Deserialize, Serialize};

use super::common::*;
use crate::error::{Error, Result};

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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRating {
    pub(super) sigma_hlim_mpa: OneOrList,
    pub(super) sigma_flim_mpa: OneOrList,
    pub(super) application_factor: Option<f64>,
    pub(super) face_load_factor: Option<f64>,
    pub(super) s_hmin: Option<f64>,
    pub(super) s_fmin: Option<f64>,
    pub(super) surface_hardened: Option<bool>,
    pub(super) contact_loss_threshold: Option<f64>,
}

pub(super) fn check_rating(raw: Option<RawRating>, physical: bool) -> Result<Option<RatingSpec>> {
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

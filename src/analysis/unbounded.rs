//! An unbounded response as a finding: a divergence seen again with half
//! the step from the same start state is the model's response, not the
//! integrator's.
//!
//! The train's forces are piecewise linear (backlash) with a time-varying
//! mesh stiffness, so at large amplitude it behaves like the linear
//! parametrically excited system, whose response grows without bound
//! where that system is unstable (a parametric resonance): no steady state
//! exists there to measure, and no phasing can be advised from it.

use super::response::{Plan, SimSettings, StepsPerPeriod, simulate};
use crate::error::{Error, Result};
use crate::model::GearTrain;
use serde::Serialize;

/// A divergence confirmed with half the step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unbounded {
    /// Dimensionless stage-1 mesh frequency `Omega1` of the simulation.
    pub omega1: f64,
    /// Input speed (rpm), physical designs.
    pub input_rpm: Option<f64>,
    /// Stage-2 phasing (cycles).
    pub phi2: f64,
    /// Steps per mesh period `Tp` of the run and of the confirmation.
    pub steps_per_period: [u32; 2],
    /// Dimensionless time from the simulation's start at which the state
    /// left the bound, in the run and in the confirmation.
    pub diverged_at_tau: [f64; 2],
    /// The same in mesh periods `Tp`.
    pub diverged_at_tp: [f64; 2],
    /// The bound on every state variable (dimensionless).
    pub limit: f64,
    /// The state the simulation started from, `[q1, q2, q3, q1', q2', q3']`
    /// (dimensionless): the state the sweep reached at the speed before.
    pub start_state: [f64; 6],
}

/// When `e` is a divergence that names its simulation ([`Error::at_point`]),
/// run that simulation again on `train` with `settings` at half the step
/// from the same start state: `Ok(Some(..))` when it diverges too (the
/// model's response is unbounded there), `Ok(None)` when it does not or
/// when `e` is another error (then `e` stands as a failure of the run).
pub fn confirm(train: &GearTrain, settings: &SimSettings, e: &Error) -> Result<Option<Unbounded>> {
    let Error::Diverged {
        tau,
        limit,
        at: Some(origin),
        ..
    } = e
    else {
        return Ok(None);
    };
    let n_p = Plan::new(train, origin.omega1, settings)?.n_p;
    let finer = SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(2 * n_p),
        ..*settings
    };
    let tau_finer = match simulate(train, origin.omega1, origin.phi2, &finer, &origin.y0, None) {
        Err(Error::Diverged { tau, .. }) => tau,
        Err(other) => return Err(other),
        Ok(_) => return Ok(None),
    };
    let period = std::f64::consts::TAU / origin.omega1;
    Ok(Some(Unbounded {
        omega1: origin.omega1,
        input_rpm: train
            .physical
            .as_ref()
            .map(|p| p.rpm_from_omega1(origin.omega1)),
        phi2: origin.phi2,
        steps_per_period: [n_p, 2 * n_p],
        diverged_at_tau: [*tau, tau_finer],
        diverged_at_tp: [tau / period, tau_finer / period],
        limit: *limit,
        start_state: origin.y0,
    }))
}

impl Unbounded {
    /// The speed in the engineer's unit: input rpm with `Omega1` beside
    /// it (physical designs), else `Omega1`.
    pub fn speed_text(&self) -> String {
        match self.input_rpm {
            Some(rpm) => format!("{rpm:.0} rpm (Omega1 = {:.5})", self.omega1),
            None => format!("Omega1 = {:.5}", self.omega1),
        }
    }

    /// The decision a reviewer acts on.
    pub fn decision(&self) -> String {
        format!(
            "No phasing advice: the model's response grows without bound at {} and phi2 = {}, so the band \
             has no steady vibration to compare mountings by. Add damping, lower the transmission-error \
             amplitudes or the load, or move the operating band off this speed, then check again.",
            self.speed_text(),
            phi_text(self.phi2)
        )
    }

    /// What was run and seen: the divergence with both steps.
    pub fn evidence(&self) -> String {
        format!(
            "The simulation at {} and phi2 = {} left the bound |state| < {:e} by the end of mesh period \
             {:.0} (tau = {:.3}; the bound is checked once per mesh period T_p) with {} steps per T_p, and by \
             the end of period {:.0} (tau = {:.3}) when run again from the same start state with {}. A finer step does not remove it, so it is the model's response, not \
             the integrator's: once the teeth are in contact the mesh force grows in proportion to the \
             deflection, so the backlash does not limit the amplitude, and at this speed the damping \
             does not either.",
            self.speed_text(),
            phi_text(self.phi2),
            self.limit,
            self.diverged_at_tp[0],
            self.diverged_at_tau[0],
            self.steps_per_period[0],
            self.diverged_at_tp[1],
            self.diverged_at_tau[1],
            self.steps_per_period[1]
        )
    }
}

/// A phasing to 4 decimals, trailing zeros dropped.
fn phi_text(phi2: f64) -> String {
    let t = format!("{phi2:.4}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

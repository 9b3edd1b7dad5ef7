//! The step plan of a run: steps per mesh period, system period, step size.

use crate::error::{Error, Result};
use crate::model::GearTrain;
use crate::settings::{MAX_OMEGA1, SimSettings, StepsPerPeriod};
use std::f64::consts::PI;

/// Resolved step and window sizes of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Steps per `Tp`.
    pub n_p: u32,
    /// `Tp` per system period.
    pub sys_tp: u32,
    /// Step size in tau.
    pub h: f64,
    /// Slowest decay rate of the linearised mean system (per unit tau).
    pub sigma: f64,
}

impl Plan {
    /// Resolve the step for `omega1`. The automatic rule never exceeds
    /// [`crate::settings::MAX_STEPS_PER_PERIOD`]: a design whose physics needs
    /// more is an input error naming the speed and the inputs behind it.
    pub fn new(train: &GearTrain, omega1: f64, settings: &SimSettings) -> Result<Plan> {
        Self::with_modal(train, &train.coefficients().modal(), omega1, settings)
    }

    /// [`Plan::new`] with the train's modal facts already computed.
    pub fn with_modal(
        train: &GearTrain,
        modal: &crate::model::Modal,
        omega1: f64,
        settings: &SimSettings,
    ) -> Result<Plan> {
        if !(omega1.is_finite() && omega1 > 0.0 && omega1 <= MAX_OMEGA1) {
            return Err(Error::invalid("omega1", omega1, "a number in (0, 100]"));
        }
        let n_p = match settings.steps_per_period {
            StepsPerPeriod::Fixed(n) => n,
            StepsPerPeriod::Auto => {
                let need = (50.0 * modal.max_natural_frequency / omega1).ceil();
                if !need.is_finite() || need > crate::settings::MAX_STEPS_PER_PERIOD as f64 {
                    return Err(crate::analysis::budget::auto_steps_error(
                        train,
                        omega1,
                        modal.max_natural_frequency,
                        need,
                    ));
                }
                (need as u32).max(200)
            }
        };
        if n_p < 4 {
            return Err(Error::invalid("steps_per_period", n_p, "an integer >= 4"));
        }
        super::check_orders(train, n_p, settings)?;
        let sys_tp = train.phasing().system_period_mesh_cycles;
        Ok(Plan {
            n_p,
            sys_tp,
            h: 2.0 * PI / (omega1 * n_p as f64),
            sigma: modal.slowest_decay_rate,
        })
    }

    /// Round `tp` mesh periods up to whole system periods.
    pub fn whole_systems(&self, tp: u64) -> u64 {
        tp.div_ceil(self.sys_tp as u64) * self.sys_tp as u64
    }
}

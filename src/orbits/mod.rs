//! Periodic orbits computed directly (issue 11): Newton shooting on the RK4
//! map with the monodromy matrix from the variational equations
//! ([`shooting`], [`flow`]), Floquet stability ([`floquet`]),
//! pseudo-arclength continuation in a parameter with fold, period-doubling
//! and Neimark-Sacker points located ([`continuation`]), and the gear train
//! as a family in `Omega1` ([`gear`]).
//!
//! The orbit is the orbit of the same discrete map that
//! [`crate::analysis::simulate`] iterates (same table, step and state
//! arithmetic), so at a stable orbit its RMS is the RMS a converged
//! simulation measures over whole orbits. The method, the handling of
//! contact changes inside a step and the accuracy are written down in
//! docs/orbits.md.

pub mod continuation;
pub mod floquet;
pub mod flow;
pub mod gear;
pub mod shooting;
pub mod summary;

pub use continuation::{
    Branch, BranchEnd, BranchPoint, ContinuationSettings, SpecialPoint, continue_branch,
    switch_at_period_doubling,
};
pub use floquet::{Crossing, is_stable, multipliers};
pub use flow::{Family, Flow, Mat, Stats};
pub use gear::{GearFamily, GearFlow};
pub use shooting::{Method, Orbit, ShootingSettings, shoot};

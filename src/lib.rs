#![warn(missing_docs)]
//! gearopt: tooth numbers and mesh phasing of two-stage spur and helical
//! reducers, judged by a nonlinear torsional model.
//!
//! The front door is [`Design`]: load a design file, run the main jobs as
//! its methods, get the typed results `gearopt ... --json` prints.
//!
//! ```
//! use gearopt::{CheckOptions, Design};
//!
//! // A shipped design: the two-stage spur reducer of designs/spur-reducer.toml.
//! let design = Design::load("designs/spur-reducer.toml")?;
//! let check = design.check(&CheckOptions::default())?;
//! println!("{}", check.decision);
//! println!("best phi_2 = {:.3}, {:.1} % below the worst", check.optimal_phi2,
//!     check.reduction_vs_worst_pct);
//! assert_eq!(check.load_cases.len(), 1);
//! # Ok::<(), gearopt::Error>(())
//! ```
//!
//! Data flows one way: design file ([`input`]) -> checked parameters ->
//! model ([`model`], with [`geometry`] and [`stiffness`] for physical
//! designs) -> solver ([`solve`]) -> analysis ([`analysis`]). The physics
//! is written down in docs/model.md; the source paper is Li et al. on mesh phasing and
//! coaxial teeth ratio in two-stage gear systems.

pub mod analysis;
pub mod contact;
pub mod datum;
pub mod design;
pub mod error;
pub mod front;
pub mod geometry;
pub mod input;
pub mod model;
pub mod orbits;
pub(crate) mod par;
pub mod phasing;
pub mod plausibility;
pub mod rating;
pub mod report;
pub mod settings;
pub mod shard;
pub mod solve;
pub mod stiffness;

pub use error::{Error, Result};
pub use front::{
    CheckOptions, Design, ProgressFn, RecommendReport, RecommendSpec, ReportSpec, Review,
    ReviewOutcome, ReviewSpec, SimulateSpec, StiffnessReport, SweepReport, SweepSpec,
    WrittenReport, range, recommend,
};

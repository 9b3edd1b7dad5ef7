//! Quasi-static tooth contact of one stage: helical slices, flank
//! modifications and the slice contact law (docs/model.md sections 17-19).
//!
//! A stage ([`ContactStage`]: mesh, face width, material, bores,
//! [`GearFlanks`] of pinion and wheel, half backlash, [`SliceCount`]) gives
//! a [`ContactLaw`]: at mesh phase `psi` every tooth pair and slice in
//! contact has a stiffness and an initial separation, and the mesh force is
//! `W(u, psi) = sum k max(u - b - delta, 0)` on the drive flank, mirrored on
//! the coast flank. From it: the quasi-static transmission error, loaded
//! stiffness, load sharing and face load distribution ([`quasi_static()`]),
//! the Harris map ([`harris_map`]), the optimal linear tip relief
//! ([`optimal_tip_relief`]) and a few affine pieces per phase for the
//! integrators' tables ([`ContactLaw::pieces_into`]).
//!
//! Left out (docs/model.md section 19): shaft bending, bearing and housing
//! compliance, misalignment beyond the helix slope deviation `f_Hbeta`, and
//! any coupling between slices along the face.
//!
//! Units: mm and um in the inputs as their names say; the law works in m,
//! N and N/m.

pub mod law;
pub mod modification;
pub mod path;
pub mod pieces;
pub mod quasi_static;
pub mod relief;
pub mod slices;

pub use law::{Contact, ContactLaw, ContactStage, Flank, Workspace};
pub use modification::{
    EndRelief, FlankModification, GearFlanks, ProfileForm, Relief, ReliefShape, ReliefStart,
};
pub use path::PathStiffness;
pub use pieces::{FlankRequests, Piece, piece_force_n};
pub use quasi_static::{
    FaceLoad, HarrisPoint, LoadShare, QuasiStatic, QuasiStaticSettings, harris_map, quasi_static,
};
pub use relief::{
    ReliefSearch, TipRelief, TipReliefOptimum, classical_tip_relief_um, optimal_tip_relief,
};
pub use slices::SliceCount;

#[cfg(test)]
mod tests;

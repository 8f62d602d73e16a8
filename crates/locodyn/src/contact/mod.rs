//! Wheel-rail contact: Hertz normal contact, Kalker's creep coefficients, Polach's creep force
//! with falling friction, and empirical adhesion limits.

pub mod hertz;
pub mod kalker;
pub mod laws;
pub mod polach;

pub use hertz::{ContactGeometry, HertzContact, Material, Patch};
pub use kalker::KalkerCoefficients;
pub use laws::AdhesionLaw;
pub use polach::{PatchStiffness, Polach, PolachParameters};

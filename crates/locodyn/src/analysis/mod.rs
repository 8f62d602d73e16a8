//! Analyses on top of the models: static traction curves and hauling capacity.

pub mod checks;
pub mod compare;
pub mod curve;
pub mod metrics;
pub mod modes;
pub mod spectrum;

pub use curve::{drives_left_out, traction_curve, CurveSpec, LoadCase, TractionCurve};

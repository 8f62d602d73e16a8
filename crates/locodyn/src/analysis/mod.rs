//! Analyses on top of the models: static traction curves and hauling capacity.

pub mod checks;
pub mod compare;
pub mod curve;
pub mod metrics;
pub mod modes;
pub mod spectrum;

pub use curve::{traction_curve, CurveSpec, LoadCase, TractionCurve};

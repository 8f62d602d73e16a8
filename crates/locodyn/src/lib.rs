//! locodyn: simulation of locomotive traction performance.
//!
//! The library holds the physics and the simulation kernel; it knows nothing of files or
//! terminals. A scenario is parsed once ([`scenario::load`]) into plain typed structures in SI
//! units; [`sim::run()`] assembles the models into one ODE system and integrates it;
//! [`summary::summary`] collects the figures a run reports (summary.json).

pub mod analysis;
pub mod codegen;
pub mod contact;
pub mod coupler;
pub mod curving;
pub mod interp;
pub mod irregularity;
pub mod mechanics;
pub mod motor;
pub mod real;
pub mod resistance;
pub mod rng;
pub mod scenario;
pub mod sim;
pub mod summary;
pub mod text;
pub mod track;
pub mod train;
pub mod units;
pub mod vertical;

/// The embedded default scenario of `locodyn run`.
pub const DEFAULT_SCENARIO: &str = include_str!("../../../scenarios/default.toml");

/// The version of this build.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

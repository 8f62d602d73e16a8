//! Code generated for the right-hand side: the models, written once generic over [`Real`],
//! are traced into a tape of elementary operations ([`trace`]) that is compiled to machine code.
//!
//! [`Real`]: crate::real::Real

pub mod compile;
pub mod trace;

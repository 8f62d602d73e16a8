//! Code generated for the right-hand side: the models, written once generic over [`Real`],
//! are traced into a tape of elementary operations ([`trace`]) that Cranelift compiles to
//! machine code ([`compile`]). [`CompiledRhs`] does this for a [`System`].
//!
//! [`Real`]: crate::real::Real

pub mod compile;
pub mod trace;

use crate::sim::system::{Inputs, System};
use compile::{CompileError, Compiled};
use trace::{TraceError, Traced};

/// Why a right-hand side could not be compiled.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CodegenError {
    #[error(transparent)]
    Trace(#[from] TraceError),
    #[error(transparent)]
    Compile(#[from] CompileError),
}

/// The right-hand side of a [`System`] as machine code, for the branches taken at the point
/// it was traced at. Its parameters are time, the throttle limit, the held load and the
/// motors' torque commands ([`CompiledRhs::parameters`]).
#[derive(Debug)]
pub struct CompiledRhs {
    code: Compiled,
    parameters: usize,
}

impl CompiledRhs {
    /// Traces and compiles `system`'s right-hand side at (t, y) with `inputs`.
    pub fn new(
        system: &System,
        t: f64,
        y: &[f64],
        inputs: &Inputs,
    ) -> Result<CompiledRhs, CodegenError> {
        let mut p = vec![0.0; 3 + inputs.motor_torque_nm.len()];
        CompiledRhs::parameters(t, inputs, &mut p);
        let n = y.len();
        let tape = trace::trace(y, &p, n, |x, p, dy| {
            let traced = Inputs {
                throttle_limit: p[1],
                load_force_n: p[2],
                motor_torque_nm: p[3..].to_vec(),
            };
            system.rhs_with_inputs::<Traced, Traced>(p[0], x, &traced, dy);
        })?;
        Ok(CompiledRhs {
            code: compile::compile(&tape)?,
            parameters: p.len(),
        })
    }

    /// The number of parameters.
    pub fn parameter_count(&self) -> usize {
        self.parameters
    }

    /// Writes the parameters of time t and `inputs` into `out`: t, the throttle limit, the
    /// held load, the motors' torque commands.
    pub fn parameters(t: f64, inputs: &Inputs, out: &mut [f64]) {
        out[0] = t;
        out[1] = inputs.throttle_limit;
        out[2] = inputs.load_force_n;
        out[3..].copy_from_slice(&inputs.motor_torque_nm);
    }

    /// dy = f(t, y) with the parameters `parameters`; false when a guard fails (dy is then
    /// not the right-hand side: evaluate the general one).
    #[inline]
    pub fn eval(&self, y: &[f64], parameters: &[f64], dy: &mut [f64]) -> bool {
        self.code.eval(y, parameters, dy)
    }
}

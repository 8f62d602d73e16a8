//! Code generated for the right-hand side: the models, written once generic over [`Real`],
//! are traced into a tape of elementary operations ([`trace`]) that Cranelift compiles to
//! machine code ([`compile`]). [`CompiledRhs`] does this for a [`System`]'s right-hand side,
//! [`CompiledSignals`] for its recorded signals with the derivative they are taken from.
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

/// After this many evaluations whose guards failed, a run keeps to the general right-hand
/// side and signals: it has left the branches traced for good (a gradient, a curve, a wheel
/// lifting), and trying the compiled code first would cost it both.
pub const GUARD_FAILURES: u32 = 16;

/// The parameters of a compiled function at time t with `inputs`: t, the throttle limit, the
/// held load, the motors' torque commands ([`parameter_count`] of them).
#[inline]
pub fn parameters(t: f64, inputs: &Inputs, out: &mut [f64]) {
    out[0] = t;
    out[1] = inputs.throttle_limit;
    out[2] = inputs.load_force_n;
    out[3..].copy_from_slice(&inputs.motor_torque_nm);
}

/// The number of parameters of a compiled function with `inputs`.
pub fn parameter_count(inputs: &Inputs) -> usize {
    3 + inputs.motor_torque_nm.len()
}

/// Traces `f` (time, states, inputs, first and second outputs) at (t, y) with `inputs` and
/// compiles it.
fn traced(
    t: f64,
    y: &[f64],
    inputs: &Inputs,
    outputs: [usize; 2],
    f: impl FnOnce(Traced, &[Traced], &Inputs<Traced>, &mut [Traced], &mut [Traced]),
) -> Result<Compiled, CodegenError> {
    let mut p = vec![0.0; parameter_count(inputs)];
    parameters(t, inputs, &mut p);
    let tape = trace::trace(y, &p, outputs, |x, p, first, second| {
        let traced = Inputs {
            throttle_limit: p[1],
            load_force_n: p[2],
            motor_torque_nm: p[3..].to_vec(),
        };
        f(p[0], x, &traced, first, second);
    })?;
    Ok(compile::compile(&tape)?)
}

/// Compiled code in a run: with the buffer of its parameters, and the count of its
/// evaluations whose guards failed, after [`GUARD_FAILURES`] of which it is not tried again.
#[derive(Debug)]
pub struct InRun<C> {
    code: C,
    parameters: Vec<f64>,
    failures: u32,
}

impl<C> InRun<C> {
    /// `code` for a run with inputs shaped as `inputs`.
    pub fn new(code: C, inputs: &Inputs) -> InRun<C> {
        InRun {
            code,
            parameters: vec![0.0; parameter_count(inputs)],
            failures: 0,
        }
    }

    /// `eval(code, parameters)` at time t with `inputs`, unless the code has been given up;
    /// false when it was not tried or its guards failed (evaluate the general code then).
    #[inline]
    pub fn eval(&mut self, t: f64, inputs: &Inputs, eval: impl FnOnce(&C, &[f64]) -> bool) -> bool {
        if self.failures >= GUARD_FAILURES {
            return false;
        }
        parameters(t, inputs, &mut self.parameters);
        let held = eval(&self.code, &self.parameters);
        self.failures += u32::from(!held);
        held
    }
}

/// The right-hand side of a [`System`] as machine code, for the branches taken at the point
/// it was traced at.
#[derive(Debug)]
pub struct CompiledRhs {
    code: Compiled,
}

impl CompiledRhs {
    /// Traces and compiles `system`'s right-hand side at (t, y) with `inputs`.
    pub fn new(
        system: &System,
        t: f64,
        y: &[f64],
        inputs: &Inputs,
    ) -> Result<CompiledRhs, CodegenError> {
        let code = traced(t, y, inputs, [y.len(), 0], |t, x, inputs, dy, _| {
            system.rhs_with_inputs::<Traced, Traced>(t, x, inputs, dy);
        })?;
        Ok(CompiledRhs { code })
    }

    /// dy = f(t, y) with the [`parameters`] of t and the inputs; false when a guard fails
    /// (dy is then not the right-hand side: evaluate the general one).
    #[inline]
    pub fn eval(&self, y: &[f64], parameters: &[f64], dy: &mut [f64]) -> bool {
        self.code.eval(y, parameters, dy, &mut [])
    }
}

/// The recorded signals of a [`System`] ([`System::signals`]) with the derivative they are
/// taken from, as machine code.
#[derive(Debug)]
pub struct CompiledSignals {
    code: Compiled,
}

impl CompiledSignals {
    /// Traces and compiles `system`'s signals at (t, y) with `inputs`.
    pub fn new(
        system: &System,
        t: f64,
        y: &[f64],
        inputs: &Inputs,
    ) -> Result<CompiledSignals, CodegenError> {
        let mut probe = system.probe::<Traced>();
        let outputs = [y.len(), system.signal_count()];
        let code = traced(t, y, inputs, outputs, |t, x, inputs, dy, out| {
            system.signals_with(t, x, inputs, out, dy, &mut probe);
        })?;
        Ok(CompiledSignals { code })
    }

    /// The signals into `out` and the derivative into `dy` at y with the [`parameters`] of t
    /// and the inputs; false when a guard fails (use [`System::signals`] then).
    #[inline]
    pub fn eval(&self, y: &[f64], parameters: &[f64], dy: &mut [f64], out: &mut [f64]) -> bool {
        self.code.eval(y, parameters, dy, out)
    }
}

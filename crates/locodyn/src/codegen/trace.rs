//! Tracing a function written generic over [`Real`] into a tape of elementary operations.
//!
//! [`Traced`] carries beside its value the node of the tape that computes it (or none, for a
//! constant): every operation on it computes its value in f64, exactly as the f64 evaluation
//! does, and appends its operation to the tape of the thread. Operations on constants alone are
//! folded into constants. Branches are taken on the values, as in the f64 evaluation; the
//! comparisons of [`Real`] (`is_gt` and its kin) record what they answered as a guard, so the
//! compiled tape can tell when a point would have taken another branch. A value read out as a
//! plain f64 ([`Real::re`]) is a leak: what the code then does with it the tape cannot see, so a
//! trace with a leak of a non-constant value is refused ([`TraceError::Leak`]).

use std::cell::RefCell;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};
use std::panic::Location;

use crate::real::{Cmp, Real};

/// An operand of an operation: a node of the tape or a constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    Node(u32),
    Const(f64),
}

/// The elementary functions of one argument that the tape knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    Sqrt,
    Exp,
    Ln,
    Atan,
    Tanh,
    Abs,
    Sin,
    Cos,
}

impl Func {
    /// The function in f64, as [`Real`] for f64 computes it.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sqrt => x.sqrt(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Atan => x.atan(),
            Func::Tanh => x.tanh(),
            Func::Abs => x.abs(),
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
        }
    }
}

/// One operation of the tape; node k is the result of operation k.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op {
    /// Input k of the traced function.
    Input(u32),
    Add(Operand, Operand),
    Sub(Operand, Operand),
    Mul(Operand, Operand),
    Div(Operand, Operand),
    Neg(Operand),
    Unary(Func, Operand),
    Powi(Operand, i32),
    /// `then` if `a cmp b` holds, else `otherwise` (a branch-free choice, as for the larger of
    /// two values).
    Select {
        cmp: Cmp,
        a: Operand,
        b: Operand,
        then: Operand,
        otherwise: Operand,
    },
}

/// What a branch answered while tracing: the compiled tape is valid at a point only where
/// `a cmp b` answers `holds` again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guard {
    pub cmp: Cmp,
    pub a: Operand,
    pub b: Operand,
    pub holds: bool,
}

/// A traced function: its operations, the guards of its branches and its outputs. Its inputs
/// are two lists (the states and the parameters of a right-hand side); input k < `states` is
/// state k, input `states` + j parameter j. Its outputs are two lists too (a derivative and
/// the signals taken with it): the first `first_outputs` and the rest.
#[derive(Clone, Debug, PartialEq)]
pub struct Tape {
    pub states: usize,
    pub parameters: usize,
    pub first_outputs: usize,
    pub ops: Vec<Op>,
    pub guards: Vec<Guard>,
    pub outputs: Vec<Operand>,
}

/// Why a function could not be traced.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TraceError {
    /// A value that depends on the inputs was read out as a plain f64 (at the place in the
    /// source given), so the tape cannot see what follows from it.
    #[error("a traced value is read out as f64 at {0}")]
    Leak(String),
}

#[derive(Default)]
struct Recording {
    ops: Vec<Op>,
    guards: Vec<Guard>,
    /// Where values that depend on the inputs were read out, each place once.
    leaks: Vec<&'static Location<'static>>,
}

thread_local! {
    /// The tape being recorded on this thread ([`trace`] sets it up and takes it).
    static RECORDING: RefCell<Option<Recording>> = const { RefCell::new(None) };
}

fn record<T>(f: impl FnOnce(&mut Recording) -> T) -> T {
    RECORDING.with(|r| {
        f(r.borrow_mut()
            .as_mut()
            .expect("a traced value is used outside trace()"))
    })
}

/// Traces `f` at the point (`states`, `parameters`): `f` gets them as traced values and
/// writes two lists of `outputs[0]` and `outputs[1]` traced values.
pub fn trace(
    states: &[f64],
    parameters: &[f64],
    outputs: [usize; 2],
    f: impl FnOnce(&[Traced], &[Traced], &mut [Traced], &mut [Traced]),
) -> Result<Tape, TraceError> {
    let previous = RECORDING.with(|r| r.borrow_mut().replace(Recording::default()));
    assert!(previous.is_none(), "trace() is not reentrant");
    // Takes the recording down however `f` ends, so that a panic in it (caught by a caller)
    // leaves none behind for the next trace on this thread.
    struct Ending;
    impl Drop for Ending {
        fn drop(&mut self) {
            RECORDING.with(|r| r.borrow_mut().take());
        }
    }
    let ending = Ending;
    let xs: Vec<Traced> = states
        .iter()
        .chain(parameters)
        .enumerate()
        .map(|(k, &value)| Traced::push(value, Op::Input(k as u32)))
        .collect();
    let mut ys = vec![Traced::from(0.0); outputs[0] + outputs[1]];
    let (x, p) = xs.split_at(states.len());
    let (first, second) = ys.split_at_mut(outputs[0]);
    f(x, p, first, second);
    let recording = RECORDING
        .with(|r| r.borrow_mut().take())
        .expect("recording in place");
    drop(ending);
    if !recording.leaks.is_empty() {
        let places: Vec<String> = recording.leaks.iter().map(|l| l.to_string()).collect();
        return Err(TraceError::Leak(places.join(", ")));
    }
    Ok(Tape {
        states: states.len(),
        parameters: parameters.len(),
        first_outputs: outputs[0],
        ops: recording.ops,
        guards: recording.guards,
        outputs: ys.iter().map(|y| y.operand()).collect(),
    })
}

/// A value that records the operations that compute it (see the module's documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Traced {
    value: f64,
    node: Option<u32>,
}

impl Traced {
    fn push(value: f64, op: Op) -> Traced {
        let node = record(|r| {
            r.ops.push(op);
            (r.ops.len() - 1) as u32
        });
        Traced {
            value,
            node: Some(node),
        }
    }

    /// The value at the point traced.
    pub fn value(self) -> f64 {
        self.value
    }

    fn operand(self) -> Operand {
        match self.node {
            Some(k) => Operand::Node(k),
            None => Operand::Const(self.value),
        }
    }

    fn binary(self, other: Traced, value: f64, op: fn(Operand, Operand) -> Op) -> Traced {
        if self.node.is_none() && other.node.is_none() {
            Traced::from(value)
        } else {
            Traced::push(value, op(self.operand(), other.operand()))
        }
    }

    fn unary(self, func: Func) -> Traced {
        let value = func.apply(self.value);
        match self.node {
            None => Traced::from(value),
            Some(_) => Traced::push(value, Op::Unary(func, self.operand())),
        }
    }

    fn guard(self, cmp: Cmp, other: Traced) -> bool {
        let holds = cmp.holds(self.value, other.value);
        if self.node.is_some() || other.node.is_some() {
            let (a, b) = (self.operand(), other.operand());
            record(|r| r.guards.push(Guard { cmp, a, b, holds }));
        }
        holds
    }

    fn choose(cmp: Cmp, a: Traced, b: Traced, then: Traced, otherwise: Traced) -> Traced {
        let chosen = if cmp.holds(a.value, b.value) {
            then
        } else {
            otherwise
        };
        if a.node.is_none() && b.node.is_none() {
            return chosen;
        }
        Traced::push(
            chosen.value,
            Op::Select {
                cmp,
                a: a.operand(),
                b: b.operand(),
                then: then.operand(),
                otherwise: otherwise.operand(),
            },
        )
    }
}

impl From<f64> for Traced {
    fn from(value: f64) -> Traced {
        Traced { value, node: None }
    }
}

macro_rules! traced_binary {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, $op:ident, $sym:tt) => {
        impl $trait for Traced {
            type Output = Traced;
            fn $method(self, other: Traced) -> Traced {
                self.binary(other, self.value $sym other.value, Op::$op)
            }
        }
        impl $trait<f64> for Traced {
            type Output = Traced;
            fn $method(self, other: f64) -> Traced {
                self.$method(Traced::from(other))
            }
        }
        impl $assign for Traced {
            fn $assign_method(&mut self, other: Traced) {
                *self = self.$method(other);
            }
        }
    };
}

traced_binary!(Add, add, AddAssign, add_assign, Add, +);
traced_binary!(Sub, sub, SubAssign, sub_assign, Sub, -);

impl Mul for Traced {
    type Output = Traced;
    fn mul(self, other: Traced) -> Traced {
        self.binary(other, self.value * other.value, Op::Mul)
    }
}

impl Mul<f64> for Traced {
    type Output = Traced;
    fn mul(self, other: f64) -> Traced {
        self * Traced::from(other)
    }
}

impl Div for Traced {
    type Output = Traced;
    fn div(self, other: Traced) -> Traced {
        self.binary(other, self.value / other.value, Op::Div)
    }
}

impl Div<f64> for Traced {
    type Output = Traced;
    fn div(self, other: f64) -> Traced {
        self / Traced::from(other)
    }
}

impl Neg for Traced {
    type Output = Traced;
    fn neg(self) -> Traced {
        match self.node {
            None => Traced::from(-self.value),
            Some(_) => Traced::push(-self.value, Op::Neg(self.operand())),
        }
    }
}

impl Real for Traced {
    /// The value; reading out a value that depends on the inputs makes the trace a leak.
    #[track_caller]
    fn re(self) -> f64 {
        if self.node.is_some() {
            let at = Location::caller();
            record(|r| {
                if !r.leaks.contains(&at) {
                    r.leaks.push(at);
                }
            });
        }
        self.value
    }
    fn sqrt(self) -> Self {
        self.unary(Func::Sqrt)
    }
    fn exp(self) -> Self {
        self.unary(Func::Exp)
    }
    fn ln(self) -> Self {
        self.unary(Func::Ln)
    }
    fn atan(self) -> Self {
        self.unary(Func::Atan)
    }
    fn tanh(self) -> Self {
        self.unary(Func::Tanh)
    }
    /// As f64 computes it: 1 / (1 + e^(-x)).
    fn logistic(self) -> Self {
        Traced::from(1.0) / ((-self).exp() + 1.0)
    }
    fn abs(self) -> Self {
        self.unary(Func::Abs)
    }
    fn sin(self) -> Self {
        self.unary(Func::Sin)
    }
    fn cos(self) -> Self {
        self.unary(Func::Cos)
    }
    fn powi(self, n: i32) -> Self {
        let value = self.value.powi(n);
        match self.node {
            None => Traced::from(value),
            Some(_) => Traced::push(value, Op::Powi(self.operand(), n)),
        }
    }
    fn compare(self, cmp: Cmp, other: Self) -> bool {
        Traced::guard(self, cmp, other)
    }
    fn select(cmp: Cmp, a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        Traced::choose(cmp, a, b, then, otherwise)
    }
    fn select_with(
        cmp: Cmp,
        a: Self,
        b: Self,
        then: impl FnOnce() -> Self,
        otherwise: impl FnOnce() -> Self,
    ) -> Self {
        Traced::choose(cmp, a, b, then(), otherwise())
    }
}

//! The system's equations as diffsol sees them, with the Jacobian's pattern given instead of
//! found by diffsol's own probe. That probe evaluates the Jacobian-vector product once for
//! every column, with all the columns' vectors held at once: n² numbers twice over (0.58 GB for
//! the 6001 states of a locomotive with 999 wagons) and n evaluations (2.2 s there). The pattern
//! by dependency tracing ([`crate::sim::dependencies`]) is the same, entry for entry, on every
//! shipped scenario (`tests/sparsity.rs`), and costs one evaluation a probe state.
//!
//! The right-hand side and its Jacobian-vector product are the closures the loop builds; the
//! start and the stop conditions are diffsol's own closure operators. There are no parameters.

use diffsol::jacobian::JacobianColoring;
use diffsol::matrix::sparsity::MatrixSparsity;
use diffsol::op::closure_no_jac::ClosureNoJac;
use diffsol::{
    ConstantClosure, Matrix, NonLinearOp, NonLinearOpJacobian, OdeEquations, OdeEquationsRef, Op,
    ParameterisedOp, UnitCallable, Vector,
};

/// The ODE y' = f(t, y), y(0) = y0, with stop conditions g(t, y) and a Jacobian pattern.
pub(super) struct Equations<M, F, G, I, R>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
    I: Fn(&[f64], f64, &mut [f64]),
    R: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    rhs: F,
    jvp: G,
    n: usize,
    /// The pattern and its colouring, for a sparse matrix type; a dense one takes the n
    /// columns one product each, as diffsol does without a pattern.
    sparsity: Option<M::Sparsity>,
    coloring: Option<JacobianColoring<M>>,
    init: ConstantClosure<M, I>,
    root: ClosureNoJac<M, R>,
    /// The parameters: none.
    p: M::V,
    ctx: M::C,
}

impl<M, F, G, I, R> Equations<M, F, G, I, R>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
    I: Fn(&[f64], f64, &mut [f64]),
    R: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    /// `rhs(y, t, dy)`, `jvp(y, t, v, jv)`, `init(p, t, y)` and `root(y, p, t, g)` with `roots`
    /// conditions, for `n` states whose Jacobian has the `entries` (row, column).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        rhs: F,
        jvp: G,
        init: I,
        root: R,
        roots: usize,
        n: usize,
        entries: &[(usize, usize)],
    ) -> Result<Self, String> {
        let ctx = M::C::default();
        let (sparsity, coloring) = if M::is_sparse() {
            let sparsity = M::Sparsity::try_from_indices(n, n, entries.to_vec())
                .map_err(|e| format!("the Jacobian's pattern: {e}"))?;
            let coloring = JacobianColoring::new(&sparsity, entries, ctx.clone());
            (Some(sparsity), Some(coloring))
        } else {
            (None, None)
        };
        Ok(Equations {
            rhs,
            jvp,
            n,
            sparsity,
            coloring,
            init: ConstantClosure::new(init, n, 0, ctx.clone()),
            root: ClosureNoJac::new(root, n, roots, 0, ctx.clone()),
            p: M::V::zeros(0, ctx.clone()),
            ctx,
        })
    }
}

impl<M, F, G, I, R> Op for Equations<M, F, G, I, R>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
    I: Fn(&[f64], f64, &mut [f64]),
    R: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    type T = M::T;
    type V = M::V;
    type M = M;
    type C = M::C;
    fn nstates(&self) -> usize {
        self.n
    }
    fn nout(&self) -> usize {
        self.n
    }
    fn nparams(&self) -> usize {
        0
    }
    fn context(&self) -> &M::C {
        &self.ctx
    }
}

/// The right-hand side: diffsol takes the equations themselves as its operator.
impl<M, F, G, I, R> NonLinearOp for Equations<M, F, G, I, R>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
    I: Fn(&[f64], f64, &mut [f64]),
    R: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    fn call_inplace(&self, x: &M::V, t: f64, y: &mut M::V) {
        y.for_each_batch_host([x], |y, [x], _| (self.rhs)(x, t, y));
    }
}

impl<M, F, G, I, R> NonLinearOpJacobian for Equations<M, F, G, I, R>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
    I: Fn(&[f64], f64, &mut [f64]),
    R: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    fn jac_mul_inplace(&self, x: &M::V, t: f64, v: &M::V, y: &mut M::V) {
        y.for_each_batch_host([x, v], |y, [x, v], _| (self.jvp)(x, t, v, y));
    }

    fn jacobian_inplace(&self, x: &M::V, t: f64, y: &mut M) {
        match &self.coloring {
            Some(coloring) => coloring.jacobian_inplace(self, x, t, y),
            None => self._default_jacobian_inplace(x, t, y),
        }
    }

    fn jacobian_sparsity(&self) -> Option<M::Sparsity> {
        self.sparsity.clone()
    }
}

impl<'a, M, F, G, I, R> OdeEquationsRef<'a> for Equations<M, F, G, I, R>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
    I: Fn(&[f64], f64, &mut [f64]),
    R: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    type Rhs = &'a Self;
    type Mass = ParameterisedOp<'a, UnitCallable<M>>;
    type Init = ParameterisedOp<'a, ConstantClosure<M, I>>;
    type Root = ParameterisedOp<'a, ClosureNoJac<M, R>>;
    type Out = ParameterisedOp<'a, UnitCallable<M>>;
    type Reset = ParameterisedOp<'a, UnitCallable<M>>;
}

impl<M, F, G, I, R> OdeEquations for Equations<M, F, G, I, R>
where
    M: Matrix<T = f64>,
    F: Fn(&[f64], f64, &mut [f64]),
    G: Fn(&[f64], f64, &[f64], &mut [f64]),
    I: Fn(&[f64], f64, &mut [f64]),
    R: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    fn rhs(&self) -> &Self {
        self
    }

    fn mass(&self) -> Option<ParameterisedOp<'_, UnitCallable<M>>> {
        None
    }

    fn root(&self) -> Option<ParameterisedOp<'_, ClosureNoJac<M, R>>> {
        Some(ParameterisedOp::new(&self.root, &self.p))
    }

    fn init(&self) -> ParameterisedOp<'_, ConstantClosure<M, I>> {
        ParameterisedOp::new(&self.init, &self.p)
    }

    /// There are no parameters to set.
    fn set_params(&mut self, _p: &M::V) {}

    /// There are no parameters to get.
    fn get_params(&self, _p: &mut M::V) {}
}

//! The linear solver of the adaptive methods for the sparse systems (more than 80 states):
//! locodyn's [`SparseLu`] (fill-reducing order and symbolic work once, pivots on the diagonal,
//! docs/kernel.md), with faer's partial-pivoting sparse LU for a factorisation in which a
//! diagonal pivot is too small.
//!
//! diffsol factorises its iteration matrix (I − c J for BDF and the ESDIRK methods) at most
//! steps of a run whose controllers sample at 1 kHz, since every sample is a restart. faer's
//! sparse LU repeats its pivoting and permutations at each factorisation: on the seed-002 start
//! (227 states, `scenarios/wu_starting.toml`) it took two thirds of the run's time, about
//! 105 µs a factorisation (`perf record`, 2026-12-18).

use diffsol::{FaerContext, FaerSparseLU, FaerSparseMat, FaerVec, LaError, Matrix, Vector};
use diffsol_la::{LinearOp, LinearSolver, MatrixCommon};

use crate::sim::sparse::{Pattern, SparseLu};

/// [`SparseLu`] for diffsol, with faer's sparse LU where a diagonal pivot fails.
#[derive(Default)]
pub(super) struct DiagonalPivotLu {
    factors: Option<Factors>,
    fallback: FaerSparseLU<f64>,
    /// Whether the last factorisation is the fallback's.
    fell_back: bool,
}

struct Factors {
    /// diffsol's matrix, which its linear operator fills.
    matrix: FaerSparseMat<f64>,
    lu: SparseLu,
    /// For each stored value of `matrix`, in its storage order (column by column, the order of
    /// `triplet_iter` and of faer's values), its place in the pattern's row-major values.
    place: Vec<usize>,
    values: Vec<f64>,
}

impl LinearSolver<FaerSparseMat<f64>> for DiagonalPivotLu {
    fn set_sparsity<
        C: LinearOp<T = f64, V = FaerVec<f64>, M = FaerSparseMat<f64>, C = FaerContext>,
    >(
        &mut self,
        op: &C,
    ) {
        let (n, m) = (op.nrows(), op.ncols());
        assert_eq!(n, m, "an iteration matrix is square");
        let matrix = FaerSparseMat::new_from_sparsity(n, m, op.sparsity(), *op.context());
        let entries: Vec<(usize, usize)> = matrix.triplet_iter().0.collect();
        let pattern = Pattern::new(n, entries.iter().copied());
        let place = entries
            .iter()
            .map(|&(i, j)| {
                pattern
                    .position(i, j)
                    .expect("every entry is in the pattern")
            })
            .collect();
        self.factors = Some(Factors {
            matrix,
            lu: SparseLu::new(&pattern),
            place,
            values: vec![0.0; pattern.nnz()],
        });
        self.fallback.set_sparsity(op);
        self.fell_back = false;
    }

    fn set_linearisation<
        C: LinearOp<T = f64, V = FaerVec<f64>, M = FaerSparseMat<f64>, C = FaerContext>,
    >(
        &mut self,
        op: &C,
    ) {
        let f = self
            .factors
            .as_mut()
            .expect("diffsol sets the sparsity before the first linearisation");
        op.matrix_inplace(&mut f.matrix);
        // The pattern holds the whole diagonal, which the matrix may not store. The stored
        // values in storage order (one batch), without the copies `triplet_iter` makes.
        f.values.fill(0.0);
        for (&p, &v) in f.place.iter().zip(f.matrix.inner()[0].val()) {
            f.values[p] = v;
        }
        self.fell_back = f.lu.factor(&f.values).is_err();
        if self.fell_back {
            self.fallback.set_linearisation(op);
        }
    }

    fn solve_in_place(&self, x: &mut FaerVec<f64>) -> Result<(), LaError> {
        if self.fell_back {
            return self.fallback.solve_in_place(x);
        }
        let Some(f) = &self.factors else {
            return Err(LaError::Other(
                "the linear solver has no factorisation".to_string(),
            ));
        };
        x.for_each_batch_host([], |b, [], _| f.lu.solve(b));
        Ok(())
    }

    /// Transposed solves serve adjoint sensitivities, which locodyn does not compute.
    fn solve_transpose_in_place(&self, _x: &mut FaerVec<f64>) -> Result<(), LaError> {
        Err(LaError::Other(
            "locodyn's sparse LU does not solve transposed systems (adjoint sensitivities)"
                .to_string(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use diffsol::matrix::sparsity::MatrixSparsityRef;
    use diffsol_la::MatrixCommon;

    /// A fixed sparse matrix as a linear operator.
    struct Fixed(FaerSparseMat<f64>);

    impl LinearOp for Fixed {
        type T = f64;
        type V = FaerVec<f64>;
        type M = FaerSparseMat<f64>;
        type C = FaerContext;
        fn nrows(&self) -> usize {
            self.0.nrows()
        }
        fn ncols(&self) -> usize {
            self.0.ncols()
        }
        fn context(&self) -> &FaerContext {
            self.0.context()
        }
        fn matrix_inplace(&self, y: &mut FaerSparseMat<f64>) {
            y.copy_from(&self.0);
        }
        fn sparsity(&self) -> Option<<FaerSparseMat<f64> as Matrix>::Sparsity> {
            self.0
                .sparsity()
                .map(|s| <_ as MatrixSparsityRef<FaerSparseMat<f64>>>::to_owned(&s))
        }
    }

    fn matrix(n: usize, triplets: &[(usize, usize, f64)]) -> Fixed {
        let indices = triplets.iter().map(|&(i, j, _)| (i, j)).collect();
        let values = triplets.iter().map(|&(_, _, v)| v).collect();
        Fixed(
            FaerSparseMat::try_from_triplets(n, n, indices, values, FaerContext::default())
                .unwrap(),
        )
    }

    /// x of A x = b by `solver`, factorised for `a`.
    fn solve(solver: &mut impl LinearSolver<FaerSparseMat<f64>>, a: &Fixed, b: &[f64]) -> Vec<f64> {
        solver.set_linearisation(a);
        let mut x = FaerVec::from_vec(b.to_vec(), FaerContext::default());
        solver.solve_in_place(&mut x).unwrap();
        x.clone_as_vec()
    }

    fn worst_residual(t: &[(usize, usize, f64)], x: &[f64], b: &[f64]) -> f64 {
        let mut r = b.to_vec();
        for &(i, j, v) in t {
            r[i] -= v * x[j];
        }
        r.iter().fold(0.0f64, |m, r| m.max(r.abs()))
    }

    /// A chain with a cross coupling and a last row over every state (the shape of a train
    /// with a drive and a ledger quadrature): faer's solution to rounding, by the diagonal
    /// pivots.
    #[test]
    fn solves_as_faer_does() {
        let n = 40;
        let mut t = Vec::new();
        for i in 0..n - 1 {
            t.push((i, i, 1.0 + 0.1 * i as f64));
            if i + 1 < n - 1 {
                t.push((i, i + 1, -0.4));
                t.push((i + 1, i, 0.3 + 0.01 * i as f64));
            }
            t.push((n - 1, i, 0.5));
        }
        t.push((n - 1, n - 1, 1.0));
        t.push((3, 17, 0.2));
        t.push((17, 3, -0.25));
        let a = matrix(n, &t);
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut ours = DiagonalPivotLu::default();
        ours.set_sparsity(&a);
        let x = solve(&mut ours, &a, &b);
        assert!(!ours.fell_back);
        let mut faer = FaerSparseLU::<f64>::default();
        faer.set_sparsity(&a);
        let y = solve(&mut faer, &a, &b);
        for (p, q) in x.iter().zip(&y) {
            assert!((p - q).abs() <= 1e-14 * q.abs().max(1.0), "{p} against {q}");
        }
        assert!(worst_residual(&t, &x, &b) < 1e-14);
    }

    /// A zero on the diagonal (a row pair that only partial pivoting can take) falls back to
    /// faer's LU and is solved; the next factorisation of a regular matrix of the same pattern
    /// takes the diagonal pivots again.
    #[test]
    fn a_zero_diagonal_pivot_falls_back_to_partial_pivoting() {
        let singular_diagonal = [
            (0, 0, 2.0),
            (1, 1, 0.0),
            (1, 2, 3.0),
            (2, 1, 4.0),
            (2, 2, 0.0),
            (0, 2, 1.0),
        ];
        let a = matrix(3, &singular_diagonal);
        let b = [1.0, -2.0, 0.5];
        let mut ours = DiagonalPivotLu::default();
        ours.set_sparsity(&a);
        let x = solve(&mut ours, &a, &b);
        assert!(ours.fell_back);
        assert!(worst_residual(&singular_diagonal, &x, &b) < 1e-15, "{x:?}");
        let regular: Vec<_> = singular_diagonal
            .iter()
            .map(|&(i, j, v)| (i, j, if i == j { 5.0 } else { v }))
            .collect();
        let a = matrix(3, &regular);
        let x = solve(&mut ours, &a, &b);
        assert!(!ours.fell_back);
        assert!(worst_residual(&regular, &x, &b) < 1e-15, "{x:?}");
    }
}

//! Sparse linear algebra of the linearly implicit fixed-step method: the Jacobian's pattern,
//! its column colouring (one dual-number right-hand side per colour gives all the columns of
//! that colour) and an LU factorisation with a fixed pattern and pivot order.
//!
//! The iteration matrix I − γ h J of a drive network and a train is a block-arrow matrix (each
//! drive's block coupled to its vehicle's speed) with a banded chain (the wagons' speeds and
//! coupler strokes); it is refactored every few milliseconds of simulated time with the same
//! pattern. A general sparse LU (partial pivoting, symbolic work, permutations at each solve)
//! costs microseconds per solve for ~100 unknowns; here the ordering (minimum degree on the
//! symmetric pattern) and the fill are computed once, and a factorisation or a solve touches
//! only the factor's nonzeros. Pivots are taken on the diagonal in that order: I − γ h J of
//! the mechanics is far from singular for the steps the method is used with (the identity
//! dominates the damping and contact rows; the twist rows' coupling to the speeds adds
//! (γ h)² k / I > 0 to the speeds' pivots). A pivot that is nevertheless too small is reported,
//! never divided by.

/// The pattern of a square sparse matrix, row by row (compressed sparse rows, columns sorted).
#[derive(Clone, Debug, PartialEq)]
pub struct Pattern {
    n: usize,
    row_start: Vec<usize>,
    cols: Vec<usize>,
}

impl Pattern {
    /// The pattern with the entries (row, col) of `entries` (duplicates allowed) and the
    /// whole diagonal.
    pub fn new(n: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> Pattern {
        let mut rows: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
        for (i, j) in entries {
            assert!(i < n && j < n, "entry ({i}, {j}) outside {n} x {n}");
            rows[i].push(j);
        }
        let mut row_start = Vec::with_capacity(n + 1);
        let mut cols = Vec::new();
        row_start.push(0);
        for mut r in rows {
            r.sort_unstable();
            r.dedup();
            cols.extend(r);
            row_start.push(cols.len());
        }
        Pattern { n, row_start, cols }
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The number of entries.
    pub fn nnz(&self) -> usize {
        self.cols.len()
    }

    /// The columns of row i.
    pub fn row(&self, i: usize) -> &[usize] {
        &self.cols[self.row_start[i]..self.row_start[i + 1]]
    }

    /// The position of entry (i, j) in the row-major value array, if it is in the pattern.
    pub fn position(&self, i: usize, j: usize) -> Option<usize> {
        let r = self.row(i);
        r.binary_search(&j).ok().map(|k| self.row_start[i] + k)
    }

    /// The position of the diagonal entry of every row.
    pub fn diagonal_positions(&self) -> Vec<usize> {
        (0..self.n)
            .map(|i| self.position(i, i).expect("the pattern holds the diagonal"))
            .collect()
    }

    /// A colouring of the columns such that no two columns of one colour share a row: the
    /// colour of every column and the number of colours (greedy, columns with the most entries
    /// first).
    pub fn colour_columns(&self) -> (Vec<usize>, usize) {
        let (colour, count) = self.colour_entries(&vec![true; self.nnz()]);
        (
            colour
                .into_iter()
                .map(|c| c.expect("all coloured"))
                .collect(),
            count,
        )
    }

    /// A colouring of the columns for the entries with `selected[p]` (p a position of the
    /// row-major values): two columns share a colour unless a row holds a selected entry of
    /// both. A column without a selected entry gets none. With all entries selected it is the
    /// colouring of [`Pattern::colour_columns`]; with the entries that vary only, the other
    /// entries of a row are known, and a colour's sum over a row less them is its entry.
    pub fn colour_entries(&self, selected: &[bool]) -> (Vec<Option<usize>>, usize) {
        assert_eq!(selected.len(), self.nnz(), "a flag per entry");
        let n = self.n;
        // The selected entries by column (rows) and by row (columns).
        let mut col_rows: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut row_cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for i in 0..n {
            for (k, &j) in self.row(i).iter().enumerate() {
                if selected[self.row_start[i] + k] {
                    col_rows[j].push(i);
                    row_cols[i].push(j);
                }
            }
        }
        let mut order: Vec<usize> = (0..n).filter(|&j| !col_rows[j].is_empty()).collect();
        order.sort_by_key(|&j| std::cmp::Reverse(col_rows[j].len()));
        const NONE: usize = usize::MAX;
        let mut colour = vec![NONE; n];
        // forbidden[c] == j: colour c is taken by a column sharing a row with column j.
        let mut forbidden: Vec<usize> = Vec::new();
        let mut count = 0;
        for &j in &order {
            for &i in &col_rows[j] {
                for &k in &row_cols[i] {
                    if colour[k] != NONE {
                        forbidden[colour[k]] = j;
                    }
                }
            }
            let c = (0..count).find(|&c| forbidden[c] != j).unwrap_or_else(|| {
                forbidden.push(NONE);
                count += 1;
                count - 1
            });
            colour[j] = c;
        }
        let colour = colour
            .into_iter()
            .map(|c| (c != NONE).then_some(c))
            .collect();
        (colour, count)
    }
}

/// A pivot too small to divide by at a factorisation.
#[derive(Clone, Debug, PartialEq)]
pub struct SingularPivot {
    /// The row (in the matrix's own numbering).
    pub row: usize,
    pub pivot: f64,
}

/// The LU factorisation of matrices with one fixed pattern: ordering and fill computed once,
/// then any number of numeric factorisations and solves that allocate nothing.
#[derive(Clone, Debug)]
pub struct SparseLu {
    n: usize,
    /// perm[k]: the matrix row and column eliminated k-th.
    perm: Vec<usize>,
    /// The factor, rows in elimination order, columns in elimination numbering and sorted:
    /// the entries left of the diagonal are L's (unit diagonal not stored), the diagonal and
    /// right of it U's.
    row_start: Vec<usize>,
    cols: Vec<usize>,
    diag: Vec<usize>,
    values: Vec<f64>,
    /// Where every entry of the matrix's pattern lands in `values`.
    scatter: Vec<usize>,
    /// 1 / U's diagonal.
    inverse_pivot: Vec<f64>,
    /// The numeric factorisation as flat lists, found once from the pattern: the L entries of
    /// every row in increasing column (each row's end in `row_eliminations_end`), and for each
    /// the entries of U's row it takes off. No work vector is scattered and gathered per row.
    eliminations: Vec<Elimination>,
    row_eliminations_end: Vec<usize>,
    fills: Vec<Fill>,
    /// For every update of `upper`, the elimination index of its row (whose pivot divides it).
    upper_pivot: Vec<usize>,
    /// The solve as flat lists of updates b[i] −= v b[j] in the matrix's own numbering: L's
    /// entries by column, then (after b /= U's diagonal) those of U with its rows divided by
    /// their pivots, by column from the last. One loop each, without a branch per row: the
    /// rows of a drive network are short and of every length.
    lower: Updates,
    upper: Updates,
}

/// An entry of L in the numeric factorisation: l = a_kj / u_jj at position `p` of `values`,
/// j the column (elimination numbering), its fills up to `fills_end`.
#[derive(Clone, Copy, Debug)]
struct Elimination {
    p: u32,
    j: u32,
    fills_end: u32,
}

/// values[target] −= l values[source]: an entry u_jc of U's row j taken off row k's entry at c.
#[derive(Clone, Copy, Debug)]
struct Fill {
    target: u32,
    source: u32,
}

/// One update of the solve, b[i] −= v b[j]: 16 bytes, read in one stream.
#[derive(Clone, Copy, Debug)]
struct Update {
    i: u32,
    j: u32,
    v: f64,
}

/// A list of updates with the positions in the factor their values come from.
#[derive(Clone, Debug)]
struct Updates {
    ops: Vec<Update>,
    position: Vec<usize>,
}

impl Updates {
    /// From (row, column, position) in the matrix's numbering, in the order of the solve.
    fn new(list: Vec<(usize, usize, usize)>) -> Updates {
        let index = |k: usize| u32::try_from(k).expect("fewer than 2^32 states");
        Updates {
            ops: list
                .iter()
                .map(|&(i, j, _)| Update {
                    i: index(i),
                    j: index(j),
                    v: 0.0,
                })
                .collect(),
            position: list.iter().map(|&(_, _, p)| p).collect(),
        }
    }
}

impl SparseLu {
    /// The symbolic factorisation of matrices with pattern `a`.
    pub fn new(a: &Pattern) -> SparseLu {
        let n = a.len();
        let perm = minimum_degree(a);
        let mut inv = vec![0; n];
        for (k, &p) in perm.iter().enumerate() {
            inv[p] = k;
        }
        // Symbolic elimination, row by row in elimination order: row k's pattern is A's row
        // plus, for every L entry j < k (in increasing order), U's row j right of its diagonal.
        let mut row_start = vec![0];
        let mut cols: Vec<usize> = Vec::new();
        let mut diag = Vec::with_capacity(n);
        let mut mark = vec![usize::MAX; n];
        let mut row: Vec<usize> = Vec::new();
        for (k, &pk) in perm.iter().enumerate() {
            row.clear();
            for &j in a.row(pk) {
                let jj = inv[j];
                mark[jj] = k;
                row.push(jj);
            }
            // Walk L's columns in increasing order while fill is added.
            let mut j = 0;
            while j < k {
                if mark[j] == k {
                    let (s, e) = (diag[j] + 1, row_start[j + 1]);
                    for &c in &cols[s..e] {
                        if mark[c] != k {
                            mark[c] = k;
                            row.push(c);
                        }
                    }
                }
                j += 1;
            }
            row.sort_unstable();
            let d = row
                .binary_search(&k)
                .expect("the diagonal is in the pattern");
            diag.push(cols.len() + d);
            cols.extend_from_slice(&row);
            row_start.push(cols.len());
        }
        let mut scatter = Vec::with_capacity(a.nnz());
        for i in 0..n {
            let k = inv[i];
            let r = &cols[row_start[k]..row_start[k + 1]];
            for &j in a.row(i) {
                let p = r
                    .binary_search(&inv[j])
                    .expect("A's entries are in the factor");
                scatter.push(row_start[k] + p);
            }
        }
        let nnz = cols.len();
        // (row, column, position) in elimination numbering, then ordered for the solve.
        let mut lower = Vec::new();
        let mut upper = Vec::new();
        for k in 0..n {
            for (p, &c) in cols
                .iter()
                .enumerate()
                .take(row_start[k + 1])
                .skip(row_start[k])
            {
                if c < k {
                    lower.push((k, c, p));
                } else if c > k {
                    upper.push((k, c, p));
                }
            }
        }
        lower.sort_by_key(|&(k, c, _)| (c, k));
        upper.sort_by_key(|&(k, c, _)| (std::cmp::Reverse(c), k));
        let to_matrix = |ops: Vec<(usize, usize, usize)>| -> Vec<(usize, usize, usize)> {
            ops.into_iter()
                .map(|(k, c, p)| (perm[k], perm[c], p))
                .collect()
        };
        let upper_pivot = upper.iter().map(|&(k, _, _)| k).collect();
        let (lower, upper) = (
            Updates::new(to_matrix(lower)),
            Updates::new(to_matrix(upper)),
        );
        // The numeric elimination of row k: for each L entry (k, j) in increasing j, the
        // entries (j, c) of U's row j right of its diagonal update the entry (k, c), which is in
        // row k's pattern (the fill is).
        let index = |k: usize| u32::try_from(k).expect("fewer than 2^32 entries");
        let (mut eliminations, mut fills) = (Vec::new(), Vec::new());
        let mut row_eliminations_end = Vec::with_capacity(n);
        for k in 0..n {
            let (s, e) = (row_start[k], row_start[k + 1]);
            for p in s..diag[k] {
                let j = cols[p];
                for q in diag[j] + 1..row_start[j + 1] {
                    let c = cols[q];
                    let at = cols[s..e]
                        .binary_search(&c)
                        .expect("the fill is in the factor's pattern");
                    fills.push(Fill {
                        target: index(s + at),
                        source: index(q),
                    });
                }
                eliminations.push(Elimination {
                    p: index(p),
                    j: index(j),
                    fills_end: index(fills.len()),
                });
            }
            row_eliminations_end.push(eliminations.len());
        }
        SparseLu {
            n,
            row_start,
            cols,
            diag,
            values: vec![0.0; nnz],
            scatter,
            inverse_pivot: vec![0.0; n],
            eliminations,
            row_eliminations_end,
            fills,
            upper_pivot,
            lower,
            upper,
            perm,
        }
    }

    /// The number of nonzeros of L + U.
    pub fn factor_nnz(&self) -> usize {
        self.cols.len()
    }

    /// Factorises the matrix with values `a` (in the pattern's row-major order). A pivot
    /// smaller than 1e-12 of its row's largest entry is an error, and the factor is unusable.
    pub fn factor(&mut self, a: &[f64]) -> Result<(), SingularPivot> {
        assert_eq!(a.len(), self.scatter.len(), "values of the pattern");
        self.values.fill(0.0);
        for (&p, &v) in self.scatter.iter().zip(a) {
            self.values[p] = v;
        }
        let (mut e0, mut f0) = (0, 0);
        for k in 0..self.n {
            let (s, e) = (self.row_start[k], self.row_start[k + 1]);
            let scale = self.values[s..e].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let e1 = self.row_eliminations_end[k];
            for el in &self.eliminations[e0..e1] {
                let l = self.values[el.p as usize] * self.inverse_pivot[el.j as usize];
                self.values[el.p as usize] = l;
                let f1 = el.fills_end as usize;
                for f in &self.fills[f0..f1] {
                    self.values[f.target as usize] -= l * self.values[f.source as usize];
                }
                f0 = f1;
            }
            e0 = e1;
            let pivot = self.values[self.diag[k]];
            // Also a NaN pivot: no comparison with it holds.
            if pivot.abs().partial_cmp(&(1e-12 * scale)) != Some(std::cmp::Ordering::Greater) {
                return Err(SingularPivot {
                    row: self.perm[k],
                    pivot,
                });
            }
            self.inverse_pivot[k] = 1.0 / pivot;
        }
        for (op, &p) in self.lower.ops.iter_mut().zip(&self.lower.position) {
            op.v = self.values[p];
        }
        // U's rows divided by their pivots.
        let upper = self.upper.ops.iter_mut().zip(&self.upper.position);
        for ((op, &p), &k) in upper.zip(&self.upper_pivot) {
            op.v = self.values[p] * self.inverse_pivot[k];
        }
        Ok(())
    }

    /// Solves A x = b in place (b in the matrix's own numbering) with the last factorisation.
    pub fn solve(&self, b: &mut [f64]) {
        for op in &self.lower.ops {
            b[op.i as usize] -= op.v * b[op.j as usize];
        }
        for (k, &i) in self.perm.iter().enumerate() {
            b[i] *= self.inverse_pivot[k];
        }
        for op in &self.upper.ops {
            b[op.i as usize] -= op.v * b[op.j as usize];
        }
    }
}

/// A minimum-degree elimination order of the symmetric pattern A + Aᵀ (ties to the lowest
/// index): the order in which eliminating creates the least fill, greedily.
fn minimum_degree(a: &Pattern) -> Vec<usize> {
    let n = a.len();
    let mut adj: Vec<Vec<bool>> = vec![vec![false; n]; n];
    let edges = (0..n).flat_map(|i| a.row(i).iter().map(move |&j| (i, j)));
    for (i, j) in edges.filter(|(i, j)| i != j) {
        adj[i][j] = true;
        adj[j][i] = true;
    }
    let mut degree: Vec<usize> = adj
        .iter()
        .map(|r| r.iter().filter(|&&b| b).count())
        .collect();
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut nbrs = Vec::new();
    for _ in 0..n {
        let v = (0..n)
            .filter(|&i| !done[i])
            .min_by_key(|&i| (degree[i], i))
            .expect("a node is left");
        done[v] = true;
        order.push(v);
        nbrs.clear();
        nbrs.extend((0..n).filter(|&i| !done[i] && adj[v][i]));
        for &i in &nbrs {
            adj[i][v] = false;
            for &j in &nbrs {
                if i != j && !adj[i][j] {
                    adj[i][j] = true;
                }
            }
            degree[i] = adj[i].iter().zip(&done).filter(|(&b, &d)| b && !d).count();
        }
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// The pattern of a dense matrix's nonzero entries and their values in the pattern's order.
    fn pattern_of(m: &DMatrix<f64>) -> (Pattern, Vec<f64>) {
        let n = m.nrows();
        let entries: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .filter(|&(i, j)| m[(i, j)] != 0.0)
            .collect();
        let p = Pattern::new(n, entries);
        let values: Vec<f64> = (0..n)
            .flat_map(|i| p.row(i).iter().map(move |&j| (i, j)).collect::<Vec<_>>())
            .map(|(i, j)| m[(i, j)])
            .collect();
        (p, values)
    }

    /// A block-arrow matrix with a banded tail, as the iteration matrix of drives on a train:
    /// blocks of `b` states each coupled to state 0, then a chain.
    fn arrow(blocks: usize, b: usize, chain: usize) -> (Pattern, Vec<f64>, DMatrix<f64>) {
        let n = 1 + blocks * b + chain;
        let mut m = DMatrix::zeros(n, n);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for k in 0..blocks {
            let s = 1 + k * b;
            for i in s..s + b {
                for j in s..s + b {
                    m[(i, j)] = rnd();
                }
                m[(i, 0)] = rnd();
                m[(0, i)] = rnd();
            }
        }
        let c0 = 1 + blocks * b;
        for i in c0..n {
            m[(i, i - 1)] = rnd();
            m[(i - 1, i)] = rnd();
        }
        for i in 0..n {
            m[(i, i)] = 4.0 + 2.0 * b as f64 + rnd();
        }
        m[(0, 0)] += 2.0 * blocks as f64;
        let (p, values) = pattern_of(&m);
        (p, values, m)
    }

    #[test]
    fn the_factorisation_solves_as_a_dense_lu_does() {
        for (blocks, b, chain) in [(1, 1, 0), (4, 5, 0), (6, 6, 30), (0, 1, 50)] {
            let (p, values, m) = arrow(blocks, b, chain);
            let mut lu = SparseLu::new(&p);
            lu.factor(&values).expect("regular");
            let n = p.len();
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
            let mut x = rhs.clone();
            lu.solve(&mut x);
            let dense = m
                .clone()
                .lu()
                .solve(&DVector::from_vec(rhs.clone()))
                .unwrap();
            for i in 0..n {
                assert!((x[i] - dense[i]).abs() < 1e-12 * dense.amax(), "{i}");
            }
            // A refactorisation with other values uses the same pattern.
            let scaled: Vec<f64> = values.iter().map(|v| 2.0 * v).collect();
            lu.factor(&scaled).expect("regular");
            let mut x2 = rhs.clone();
            lu.solve(&mut x2);
            for i in 0..n {
                assert!((x2[i] - 0.5 * dense[i]).abs() < 1e-12 * dense.amax());
            }
        }
    }

    #[test]
    fn a_factorisation_with_fill_solves_as_a_dense_lu_does() {
        // A ring: eliminating any of its nodes joins its two neighbours, so the factor has
        // entries the matrix has not, which the eliminations must update.
        let n = 12;
        let mut m = DMatrix::zeros(n, n);
        for i in 0..n {
            let next = (i + 1) % n;
            m[(i, next)] = 0.3 + 0.05 * i as f64;
            m[(next, i)] = -0.7 + 0.02 * i as f64;
            m[(i, i)] = 3.0 + (i as f64 * 0.9).sin();
        }
        let (p, values) = pattern_of(&m);
        let mut lu = SparseLu::new(&p);
        assert!(lu.factor_nnz() > p.nnz(), "the ring fills in");
        lu.factor(&values).expect("regular");
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.4).cos()).collect();
        let mut x = rhs.clone();
        lu.solve(&mut x);
        let dense = m.lu().solve(&DVector::from_vec(rhs)).unwrap();
        for i in 0..n {
            assert!((x[i] - dense[i]).abs() < 1e-12 * dense.amax(), "{i}");
        }
    }

    #[test]
    fn minimum_degree_keeps_an_arrow_free_of_fill() {
        // Eliminating the hub first would fill the whole matrix; the order leaves it last.
        let (p, _, _) = arrow(6, 6, 30);
        let lu = SparseLu::new(&p);
        assert_eq!(lu.factor_nnz(), p.nnz());
    }

    #[test]
    fn a_zero_pivot_is_reported_not_divided_by() {
        let p = Pattern::new(2, [(0, 1), (1, 0)]);
        let mut lu = SparseLu::new(&p);
        // [[0, 1], [1, 0]] needs a row exchange, which a fixed pivot order does not make.
        let err = lu.factor(&[0.0, 1.0, 1.0, 0.0]).unwrap_err();
        assert_eq!(err.pivot, 0.0);
    }

    #[test]
    fn columns_of_one_colour_share_no_row() {
        let (p, _, _) = arrow(6, 6, 30);
        let (colour, count) = p.colour_columns();
        for i in 0..p.len() {
            let cs: Vec<usize> = p.row(i).iter().map(|&j| colour[j]).collect();
            let mut sorted = cs.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(
                sorted.len(),
                cs.len(),
                "row {i} has two columns of one colour"
            );
        }
        // A row's columns all differ in colour, so the hub's row (1 + 36 entries) sets the
        // least count; the chain's columns reuse the blocks' colours.
        let widest = (0..p.len()).map(|i| p.row(i).len()).max().unwrap();
        assert_eq!(widest, 37);
        assert!((widest..p.len() - 20).contains(&count), "{count} colours");
        // A tridiagonal matrix takes three.
        let (chain, _, _) = arrow(0, 1, 50);
        assert_eq!(chain.colour_columns().1, 3);
    }
}

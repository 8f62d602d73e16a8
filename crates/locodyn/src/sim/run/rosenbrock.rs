//! The fixed-step linearly implicit driver (`solver.method = "ros2"`): the two-stage Rosenbrock-W
//! method ROS2 of Verwer, Spee, Blom and Hundsdorfer (SIAM J. Sci. Comput. 20, 1999), with
//! γ = 1 + 1/√2:
//!
//! ```text
//! (I − γ h W) k1 = f(t_n, y_n)
//! (I − γ h W) k2 = f(t_n + h, y_n + h k1) − 2 k1
//! y_{n+1} = y_n + h (3/2 k1 + 1/2 k2)
//! ```
//!
//! It is second order for any matrix W and L-stable for W = ∂f/∂y, so W can be a Jacobian kept
//! over several steps (`solver.jacobian_interval`, renewed at every breakpoint of the line or
//! the schedule), the quadratures of the ledger need no rows in it (W's rows for them are
//! zero: they are integrated by the method's explicit part, k = f − 2 k1 on their rows), and the
//! time dependence of f needs no column. A stale W keeps the method stable while it is within
//! a factor of about four of the Jacobian on the stiff modes (|R(z, w)| < 1 for w/z in
//! [0.25, 4] and z → −∞; docs/kernel.md).
//!
//! The Jacobian over the dynamic states is evaluated exactly by forward-mode duals, one
//! direction per colour of its columns and four directions a right-hand side
//! ([`crate::real::DualDirections`]); its pattern is the union over the system's probe states,
//! found once. Each step costs two right-hand sides and two sparse triangular solves; a new
//! Jacobian one dual right-hand side per four colours and a factorisation.

use std::cell::Cell;

use super::fixed::Stepper;
use super::{Loop, Setup};
use crate::real::{DualDirections, Real, DIRECTIONS};
use crate::sim::dependencies::jacobian_entries;
use crate::sim::sparse::{Pattern, SparseLu};

/// Every how many renewals the whole Jacobian is evaluated and its constant entries checked
/// (every 100 ms at the default interval of 10 ms): a sixth more dual right-hand sides on the
/// seed-002 start.
const CHECK_EVERY: u64 = 10;

/// The Jacobian of the dynamic states: its pattern, colourings and values.
///
/// Most of a drive network is linear (inertias, springs, dampers, gears): their entries are the
/// same at every state. Only the entries that differ between the probe states (the contacts'
/// slopes, the couplers', the resistances') are evaluated again at a renewal, with a colouring
/// of their own: two columns may share a colour where a row holds a constant entry of one of
/// them, whose known value is taken off the colour's sum. On the seed-002 start that is 5
/// colours against 16 for the whole Jacobian.
struct ColouredJacobian {
    pattern: Pattern,
    /// The columns of every colour, for the whole Jacobian.
    colours: Vec<Vec<usize>>,
    /// The renewal: the colours of the varying entries.
    renewal: Vec<RenewalColour>,
    /// Which entries vary (by position in `values`).
    varies: Vec<bool>,
    /// The values before the last whole evaluation, for its check.
    previous: Vec<f64>,
    /// For every column, its rows with the position of the entry in `values`.
    columns: Vec<Vec<(usize, usize)>>,
    values: Vec<f64>,
}

/// One colour of the renewal: its columns, seeded together, and the varying entries it yields
/// as (row, position in `values`, the sum of the constant entries of its other columns there).
struct RenewalColour {
    columns: Vec<usize>,
    entries: Vec<(usize, usize, f64)>,
}

impl RenewalColour {
    fn columns(&self) -> &[usize] {
        &self.columns
    }
}

/// Whether two values of a Jacobian entry differ by more than rounding.
fn differs(a: f64, b: f64) -> bool {
    (a - b).abs() > 1e-12 * a.abs().max(b.abs())
}

/// The dual state at y, without a direction.
fn seed<D: Real>(yd: &mut [D], y: &[f64]) {
    for (d, &v) in yd.iter_mut().zip(y) {
        *d = D::from(v);
    }
}

/// Evaluates f at (t, y) along the columns of every colour of `colours`, [`DIRECTIONS`]
/// colours a dual right-hand side, colour b of a batch along direction b; `take(colour, dd, b)`
/// then reads them (direction b of dd is the sum of the colour's columns of the Jacobian).
#[allow(clippy::too_many_arguments)]
fn along_colours<C>(
    lp: &Loop,
    t: f64,
    y: &[f64],
    colours: &[C],
    columns: impl Fn(&C) -> &[usize],
    yd: &mut [DualDirections],
    dd: &mut [DualDirections],
    mut take: impl FnMut(&C, &[DualDirections], usize),
) {
    let inputs = lp.inputs.borrow();
    seed(yd, y);
    for batch in colours.chunks(DIRECTIONS) {
        for (b, colour) in batch.iter().enumerate() {
            for &j in columns(colour) {
                yd[j] = DualDirections::from(y[j]).derivative(b);
            }
        }
        lp.system.rhs(t, yd, &inputs, dd);
        for (b, colour) in batch.iter().enumerate() {
            for &j in columns(colour) {
                yd[j] = DualDirections::from(y[j]);
            }
            take(colour, dd, b);
        }
    }
}

/// Direction b of a multi-direction dual (zero where it has none).
fn direction(d: &DualDirections, b: usize) -> f64 {
    d.eps.0.as_ref().map_or(0.0, |v| v[b])
}

/// The columns of every colour of a colouring.
fn groups(colour: &[Option<usize>], count: usize) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); count];
    for (j, c) in colour.iter().enumerate() {
        if let Some(c) = c {
            out[*c].push(j);
        }
    }
    out
}

impl ColouredJacobian {
    /// The pattern of ∂f/∂y over the states 0..m (the dynamic states) at the probe states, by
    /// dependency tracing ([`jacobian_entries`]). An entry varies if it differs between the
    /// probe states by more than rounding.
    fn new(
        lp: &Loop,
        probes: &[Vec<f64>],
        m: usize,
        yd: &mut [DualDirections],
        dd: &mut [DualDirections],
    ) -> Self {
        let entries = jacobian_entries(lp.system, 0.0, &lp.inputs.borrow(), probes, m, m);
        let pattern = Pattern::new(m, entries);
        let (colour, count) = pattern.colour_columns();
        let colour: Vec<Option<usize>> = colour.into_iter().map(Some).collect();
        let mut columns = vec![Vec::new(); m];
        for i in 0..m {
            for &j in pattern.row(i) {
                columns[j].push((i, pattern.position(i, j).expect("in the pattern")));
            }
        }
        let nnz = pattern.nnz();
        let mut jac = ColouredJacobian {
            values: vec![0.0; nnz],
            pattern,
            colours: groups(&colour, count),
            renewal: Vec::new(),
            varies: Vec::new(),
            previous: vec![0.0; nnz],
            columns,
        };
        let mut first: Option<Vec<f64>> = None;
        let mut varies = vec![false; jac.values.len()];
        for p in probes {
            jac.evaluate(lp, 0.0, p, yd, dd);
            match &first {
                None => first = Some(jac.values.clone()),
                Some(f) => {
                    for ((v, &a), &b) in varies.iter_mut().zip(f).zip(&jac.values) {
                        *v |= differs(a, b);
                    }
                }
            }
        }
        jac.varies = varies;
        jac.plan_renewal();
        jac
    }

    /// The renewal's colouring of the entries marked varying.
    fn plan_renewal(&mut self) {
        let (colour, count) = self.pattern.colour_entries(&self.varies);
        self.renewal.clear();
        for cols in groups(&colour, count) {
            let mut targets = Vec::new();
            for &j in &cols {
                for &(i, p) in &self.columns[j] {
                    if self.varies[p] {
                        // The other columns of the colour have constant entries in row i.
                        let known: f64 = self
                            .pattern
                            .row(i)
                            .iter()
                            .filter(|&&k| k != j && colour[k] == colour[j])
                            .map(|&k| self.values[self.pattern.position(i, k).expect("in row")])
                            .sum();
                        targets.push((i, p, known));
                    }
                }
            }
            self.renewal.push(RenewalColour {
                columns: cols,
                entries: targets,
            });
        }
    }

    /// Evaluates the whole Jacobian at (t, y), as a check of the entries taken for constant:
    /// one that has changed (it depends on an input or a regime the probe states did not
    /// reach, such as a motor's command) is marked varying from now on and the renewal
    /// planned again. Returns the number of Jacobian-vector products (colours).
    fn evaluate_and_check(
        &mut self,
        lp: &Loop,
        t: f64,
        y: &[f64],
        yd: &mut [DualDirections],
        dd: &mut [DualDirections],
    ) -> u64 {
        self.previous.copy_from_slice(&self.values);
        let evaluations = self.evaluate(lp, t, y, yd, dd);
        let mut changed = false;
        for ((v, &a), &b) in self.varies.iter_mut().zip(&self.previous).zip(&self.values) {
            if !*v && differs(a, b) {
                *v = true;
                changed = true;
            }
        }
        if changed {
            self.plan_renewal();
        }
        evaluations
    }

    /// Evaluates the whole Jacobian at (t, y), [`DIRECTIONS`] colours a dual right-hand side;
    /// returns the number of Jacobian-vector products (colours).
    fn evaluate(
        &mut self,
        lp: &Loop,
        t: f64,
        y: &[f64],
        yd: &mut [DualDirections],
        dd: &mut [DualDirections],
    ) -> u64 {
        let (columns, values) = (&self.columns, &mut self.values);
        along_colours(
            lp,
            t,
            y,
            &self.colours,
            Vec::as_slice,
            yd,
            dd,
            |cols, dd, b| {
                for &j in cols {
                    for &(i, p) in &columns[j] {
                        values[p] = direction(&dd[i], b);
                    }
                }
            },
        );
        self.colours.len() as u64
    }

    /// Evaluates the varying entries at (t, y), [`DIRECTIONS`] colours a dual right-hand side;
    /// returns the number of Jacobian-vector products (colours).
    fn renew(
        &mut self,
        lp: &Loop,
        t: f64,
        y: &[f64],
        yd: &mut [DualDirections],
        dd: &mut [DualDirections],
    ) -> u64 {
        let values = &mut self.values;
        along_colours(
            lp,
            t,
            y,
            &self.renewal,
            RenewalColour::columns,
            yd,
            dd,
            |colour, dd, b| {
                for &(i, p, known) in &colour.entries {
                    values[p] = direction(&dd[i], b) - known;
                }
            },
        );
        self.renewal.len() as u64
    }
}

/// The ROS2 stepper with its Jacobian, factorisation and stage buffers.
pub(super) struct Ros2<'a> {
    /// The dynamic states 0..m take part in W; the ledger's quadratures from m on do not.
    m: usize,
    jacobian: ColouredJacobian,
    diagonal: Vec<usize>,
    /// I − γ h W in the pattern's order.
    matrix: Vec<f64>,
    lu: SparseLu,
    /// The step of the last factorisation (NaN before the first).
    h_factored: f64,
    /// When the Jacobian is renewed next.
    next_jacobian_s: f64,
    interval_s: f64,
    factorisations: usize,
    /// γ of the method (scenario::SolverMethod::rosenbrock_gamma).
    gamma: f64,
    /// Jacobian evaluations so far.
    renewals: u64,
    dual_evaluations: &'a Cell<u64>,
    yd: Vec<DualDirections>,
    dd: Vec<DualDirections>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    stage: Vec<f64>,
}

impl<'a> Ros2<'a> {
    /// The stepper with γ of the method (scenario::SolverMethod::rosenbrock_gamma).
    pub(super) fn new(lp: &Loop, setup: &Setup<'a>, gamma: f64) -> Ros2<'a> {
        let n = lp.system.len();
        let m = lp.system.first_ledger_state();
        let mut yd = vec![DualDirections::from(0.0); n];
        let mut dd = vec![DualDirections::from(0.0); n];
        let probes = lp.system.sparsity_probe_states(setup.y0);
        let jacobian = ColouredJacobian::new(lp, &probes, m, &mut yd, &mut dd);
        setup
            .jvp_count
            .set(setup.jvp_count.get() + (jacobian.colours.len() * probes.len()) as u64);
        let lu = SparseLu::new(&jacobian.pattern);
        Ros2 {
            m,
            diagonal: jacobian.pattern.diagonal_positions(),
            matrix: vec![0.0; jacobian.pattern.nnz()],
            jacobian,
            lu,
            h_factored: f64::NAN,
            next_jacobian_s: f64::NEG_INFINITY,
            interval_s: setup.sc.solver.jacobian_interval_s,
            factorisations: 0,
            gamma,
            renewals: 0,
            dual_evaluations: setup.jvp_count,
            yd,
            dd,
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            stage: vec![0.0; n],
        }
    }

    /// A new Jacobian at (t, y) if it is due, and a factorisation of I − γ h W if W or the
    /// step changed (a W-method tolerates the step of the last factorisation within 20 %).
    fn prepare(&mut self, lp: &Loop, t: f64, h: f64, y: &[f64]) -> Result<(), String> {
        let renew = t >= self.next_jacobian_s;
        if renew {
            // The first evaluation takes every column, the renewals the varying ones, and
            // every CHECK_EVERY-th renewal all of them again with a check of the constant ones.
            let first = self.h_factored.is_nan();
            self.renewals += 1;
            let evaluations = if first {
                self.jacobian.evaluate(lp, t, y, &mut self.yd, &mut self.dd)
            } else if self.renewals.is_multiple_of(CHECK_EVERY) {
                self.jacobian
                    .evaluate_and_check(lp, t, y, &mut self.yd, &mut self.dd)
            } else {
                self.jacobian.renew(lp, t, y, &mut self.yd, &mut self.dd)
            };
            self.dual_evaluations
                .set(self.dual_evaluations.get() + evaluations);
            self.next_jacobian_s = t + self.interval_s;
        }
        // Before the first factorisation h_factored is NaN and the ratio is no number.
        let step_changed =
            (h / self.h_factored - 1.0).abs().partial_cmp(&0.2) != Some(std::cmp::Ordering::Less);
        if renew || step_changed {
            let gh = self.gamma * h;
            for (a, &j) in self.matrix.iter_mut().zip(&self.jacobian.values) {
                *a = -gh * j;
            }
            for &p in &self.diagonal {
                self.matrix[p] += 1.0;
            }
            self.lu.factor(&self.matrix).map_err(|e| {
                format!(
                    "the iteration matrix I - gamma h J of ros2 is singular at the state {} (pivot {:e}); a smaller solver.step may do",
                    lp.system.state_names()[e.row],
                    e.pivot
                )
            })?;
            self.h_factored = h;
            self.factorisations += 1;
        }
        Ok(())
    }
}

impl Stepper for Ros2<'_> {
    fn step(
        &mut self,
        lp: &Loop,
        t0: f64,
        t1: f64,
        y: &[f64],
        f0: &[f64],
        y1: &mut [f64],
    ) -> Result<(), String> {
        let h = t1 - t0;
        self.prepare(lp, t0, h, y)?;
        let m = self.m;
        self.k1.copy_from_slice(f0);
        self.lu.solve(&mut self.k1[..m]);
        super::fixed::axpy(&mut self.stage, y, h, &self.k1);
        lp.eval(t1, &self.stage, &mut self.k2);
        for (k2, &k1) in self.k2.iter_mut().zip(&self.k1) {
            *k2 -= 2.0 * k1;
        }
        self.lu.solve(&mut self.k2[..m]);
        let stages = self.k1.iter().zip(&self.k2);
        for ((out, &y0), (&k1, &k2)) in y1.iter_mut().zip(y).zip(stages) {
            *out = y0 + h * (1.5 * k1 + 0.5 * k2);
        }
        Ok(())
    }

    fn discontinuity(&mut self) {
        self.next_jacobian_s = f64::NEG_INFINITY;
    }

    fn factorisations(&self) -> usize {
        self.factorisations
    }
}

#[cfg(test)]
mod tests {
    use std::cell::{Cell, RefCell};

    use super::*;
    use crate::sim::system::System;

    /// The coloured Jacobian, evaluated a column group at a time, equals the dense Jacobian of
    /// the modal analysis (one dual right-hand side per column) on the default mechatronic
    /// start (four drives on a Bo-Bo, 20 wagons on draft gears), at a state away from the
    /// initial one.
    #[test]
    fn the_coloured_jacobian_is_the_dense_one() {
        let sc = crate::scenario::load("default", crate::DEFAULT_SCENARIO, vec![])
            .expect("the default scenario")
            .0;
        let system = System::new(&sc);
        let inputs = RefCell::new(system.default_inputs());
        let (rhs_count, jvp_count) = (Cell::new(0), Cell::new(0));
        let lp = Loop {
            system: &system,
            stop_time: 1.0,
            time_bps: &[],
            inputs: &inputs,
            rhs_count: &rhs_count,
            compiled: None,
            compiled_count: &Cell::new(0),
        };
        let y0 = system.initial_state(0.0, 2.0);
        let setup = Setup {
            sc: &sc,
            y0: &y0,
            x_start: 0.0,
            atol: Vec::new(),
            jvp_count: &jvp_count,
        };
        let gamma = crate::scenario::SolverMethod::Ros2.rosenbrock_gamma();
        let mut ros2 = Ros2::new(&lp, &setup, gamma.expect("a Rosenbrock method"));
        let m = ros2.m;
        let j = &ros2.jacobian;
        assert!(j.colours.len() < m / 2, "{} colours", j.colours.len());
        assert!(
            j.renewal.len() < j.colours.len(),
            "{} of {}",
            j.renewal.len(),
            j.colours.len()
        );
        // Another state: the nodes and wheelsets off their rolling speeds, springs wound up.
        let y: Vec<f64> = y0
            .iter()
            .zip(system.nominal())
            .enumerate()
            .map(|(i, (v, n))| v + 0.1 * n * ((i as f64) * 1.3).sin())
            .collect();
        // The constant entries from the initial state, the varying ones renewed at y.
        ros2.jacobian
            .evaluate(&lp, 0.0, &y0, &mut ros2.yd, &mut ros2.dd);
        ros2.jacobian
            .renew(&lp, 0.0, &y, &mut ros2.yd, &mut ros2.dd);
        let all: Vec<usize> = (0..m).collect();
        let dense = crate::analysis::modes::jacobian(&system, &y, &inputs.borrow(), &all);
        let p = &ros2.jacobian.pattern;
        for i in 0..m {
            for j in 0..m {
                let coloured = p.position(i, j).map_or(0.0, |k| ros2.jacobian.values[k]);
                let scale = dense.row(i).amax().max(1e-300);
                assert!(
                    (coloured - dense[(i, j)]).abs() <= 1e-12 * scale,
                    "({}, {}): {coloured} against {}",
                    system.state_names()[i],
                    system.state_names()[j],
                    dense[(i, j)]
                );
            }
        }
    }
}

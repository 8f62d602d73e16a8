//! Steady-state initialisation: a Newton solve that makes every state derivative zero except
//! the position's (and the ledger quadratures', which only integrate).
//!
//! The unknowns are the free states (those no boundary condition fixes: the traction lags now,
//! twists and wheel speeds once drives exist) and one more: with a speed controller, the
//! throttle that holds the initial speed (the controller is trimmed to it); without one, the
//! balancing speed for the driver's throttle at t = 0; with drives and no speed controller,
//! nothing more (speed and motor torques are given, SD1's steady start). The residuals are the
//! derivatives of the free states and the acceleration, solved by damped Gauss-Newton: dense
//! steps (SVD) up to 200 unknowns, sparse ones (the traced pattern, coloured differences,
//! iterated Tikhonov on the normal equations) above. A train on draft gears starts the steps
//! with its couplers at the strokes that carry what their vehicles need
//! ([`System::balanced_strokes`]) and, for the balancing speed, at the speed where the train's
//! mean acceleration so found vanishes.

use super::dependencies::jacobian_entries;
use super::sparse::{Pattern, SparseLu};
use super::system::{Inputs, System, V};

/// What the steady-state solve found.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyState {
    /// The state at t = 0.
    pub state: Vec<f64>,
    /// The throttle limit to trim the speed controllers to, when the throttle was solved for.
    pub throttle_limit: Option<f64>,
    pub iterations: usize,
    /// Largest scaled residual at the solution.
    pub residual: f64,
}

/// Which extra unknown closes the system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SteadyUnknown {
    /// Solve for the throttle limit at the given speed.
    Throttle,
    /// Solve for the speed at the given throttle.
    Speed,
    /// Keep the speed and the inputs: solve only for the free states (a drive at a given
    /// speed and motor torque). The acceleration stays a residual, so the problem is solved
    /// in the least-squares sense and must close for the state to be steady.
    Nothing,
}

/// Solves for a steady state near `y0`.
pub fn solve(system: &System, y0: &[f64], unknown: SteadyUnknown) -> Result<SteadyState, String> {
    solve_with(system, y0, unknown, SPARSE_ABOVE)
}

/// [`solve`] with sparse steps above `sparse_above` unknowns.
fn solve_with(
    system: &System,
    y0: &[f64],
    unknown: SteadyUnknown,
    sparse_above: usize,
) -> Result<SteadyState, String> {
    let free = system.free_states();
    let extra = usize::from(unknown != SteadyUnknown::Nothing);
    let n = free.len() + extra;
    let m = free.len() + 1;
    let nominal = system.nominal();
    // The start: for the balancing speed every vehicle at the guessed speed.
    let mut start = y0.to_vec();
    if unknown == SteadyUnknown::Speed {
        for i in 0..system.train().vehicles.len() {
            start[system.vehicle_speed_index(i)] = y0[V].max(1.0);
        }
    }
    let mut z: Vec<f64> = free.iter().map(|&i| start[i]).collect();
    match unknown {
        SteadyUnknown::Throttle => z.push(0.5),
        SteadyUnknown::Speed => z.push(start[V]),
        SteadyUnknown::Nothing => {}
    }
    let pattern = || {
        let rows: Vec<usize> = free.iter().copied().chain([V]).collect();
        let (columns, dense) = match unknown {
            SteadyUnknown::Speed => (rows.clone(), 0),
            SteadyUnknown::Throttle => (free.clone(), 1),
            SteadyUnknown::Nothing => (free.clone(), 0),
        };
        SparseSteps::new(system, y0, &system.default_inputs(), &rows, &columns, dense)
    };
    // The state of unknowns z, into y, and the inputs they hold.
    let place = |z: &[f64], y: &mut [f64]| {
        for (k, &i) in free.iter().enumerate() {
            y[i] = z[k];
        }
        match unknown {
            SteadyUnknown::Throttle => Inputs {
                throttle_limit: z[n - 1],
                ..system.default_inputs()
            },
            SteadyUnknown::Speed => {
                y[V] = z[n - 1];
                system.default_inputs()
            }
            SteadyUnknown::Nothing => system.default_inputs(),
        }
    };
    let mut y = y0.to_vec();
    let mut dy = vec![0.0; system.len()];
    let mut residual = |z: &[f64], r: &mut [f64]| {
        let inputs = place(z, &mut y);
        system.rhs(0.0, &y, &inputs, &mut dy);
        for (k, &i) in free.iter().enumerate() {
            r[k] = dy[i] / nominal[i];
        }
        r[m - 1] = dy[V];
    };
    // A train on draft gears starts from its couplers' forces: the traction lags at their
    // commands and the couplers at the strokes that carry what their vehicles need
    // (System::balanced_strokes), for the balancing speed at the speed where the train's mean
    // acceleration so found vanishes (a bracket from the guess, then bisection). Inside its
    // slack a draft gear's force does not depend on its stroke, so from a bunched train no
    // Gauss-Newton step would take a gear out to the force the vehicles behind it need.
    if system.has_couplers() {
        let mut balanced = y0.to_vec();
        let mut at = |z: &mut [f64]| {
            let inputs = place(z, &mut balanced);
            let a = system.balanced_strokes(0.0, &mut balanced, &inputs)?;
            for (k, &i) in free.iter().enumerate() {
                z[k] = balanced[i];
            }
            Some(a)
        };
        if unknown == SteadyUnknown::Speed {
            // The unknowns that are the vehicles' speeds behind the first.
            let speeds: Vec<usize> = (1..system.train().vehicles.len())
                .filter_map(|i| {
                    let state = system.vehicle_speed_index(i);
                    free.iter().position(|&f| f == state)
                })
                .collect();
            let mut accel = |v: f64, z: &mut Vec<f64>| {
                z[n - 1] = v;
                for &k in &speeds {
                    z[k] = v;
                }
                at(z)
            };
            let accel_at = |v| accel(v, &mut z.clone()).unwrap_or(f64::NAN);
            if let Some(v) = balancing_speed(z[n - 1], accel_at) {
                accel(v, &mut z);
            }
        } else {
            at(&mut z);
        }
    }
    match steady_steps(&mut z, m, &mut residual, pattern, sparse_above)? {
        Ok((iterations, norm)) => finish(system, y0, &free, &z, unknown, iterations, norm),
        Err(norm) => Err(format!(
            "the steady-state solve did not converge (largest residual {norm:.3e}); {}",
            match unknown {
                SteadyUnknown::Throttle => "the traction cannot hold the initial speed",
                SteadyUnknown::Speed => "there is no balancing speed for the driver's throttle",
                SteadyUnknown::Nothing =>
                    "the drives' torques do not balance the resistance at the initial speed",
            }
        )),
    }
}

/// The speed near `guess` [m/s] where `accel(v)` changes sign from positive to negative (a
/// balancing speed): the guess scaled by 1.25 until the sign changes (at most 40 times, so
/// from 1 m/s to 7500 m/s or 0.13 mm/s), then 60 bisections; None without a change of sign
/// or where `accel` is no number.
fn balancing_speed(guess: f64, mut accel: impl FnMut(f64) -> f64) -> Option<f64> {
    let a0 = accel(guess);
    let up = a0 > 0.0;
    let (mut lo, mut hi) = (guess, guess);
    let mut found = false;
    for _ in 0..40 {
        let v = if up { hi * 1.25 } else { lo / 1.25 };
        let a = accel(v);
        if !a.is_finite() {
            return None;
        }
        if up {
            (lo, hi) = (hi, v);
        } else {
            (lo, hi) = (v, lo);
        }
        if (a > 0.0) != up || a == 0.0 {
            found = true;
            break;
        }
    }
    if !found || !a0.is_finite() {
        return None;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if accel(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Above this many unknowns the Gauss-Newton steps take the sparse Jacobian ([`SparseSteps`]);
/// at or below it the dense one, whose SVD also takes a rank-deficient Jacobian's
/// minimum-norm step. Drive networks and trains of up to 99 wagons stay dense
/// (heavy_haul_100's 100 wagons, started steadily, are 202 unknowns).
const SPARSE_ABOVE: usize = 200;

/// The most unknowns the dense Gauss-Newton steps take, where the sparse ones fail: a
/// locomotive without drives and 999 wagons (2000 unknowns). Each iteration takes 2 n
/// residuals (central differences) and an SVD of n³ work: heavy_haul_100 started steadily at
/// 20 km/h with dense steps took about 3 s with 400 wagons (802 unknowns), 11 s with 600
/// (1202) and 41-48 s with 999 (2000); with nalgebra's SVD, before faer's, 8 s, 63 s and more
/// than 10 min (2026-12-18).
const MAX_DENSE_UNKNOWNS: usize = 2000;

/// Gauss-Newton from z on the m residuals: with sparse steps above `sparse_above` unknowns
/// (the pattern made only then), and where those cannot be taken (the pattern or a step
/// fails), with dense steps from the same start if there are at most [`MAX_DENSE_UNKNOWNS`].
/// Sparse steps that ran out of iterations are not repeated dense: up to rounding they are
/// the same steps. The inner error is the largest residual; the outer one says why no steps
/// could be taken at all.
fn steady_steps(
    z: &mut Vec<f64>,
    m: usize,
    residual: &mut dyn FnMut(&[f64], &mut [f64]),
    pattern: impl FnOnce() -> Result<SparseSteps, String>,
    sparse_above: usize,
) -> Result<Result<(usize, f64), f64>, String> {
    let n = z.len();
    let dense = |z: &mut Vec<f64>, residual: &mut dyn FnMut(&[f64], &mut [f64])| {
        Ok(gauss_newton(z, m, residual, None).map_err(|e| e.norm))
    };
    if n <= sparse_above {
        return dense(z, residual);
    }
    let too_many = |why: &str| {
        format!(
            "{why}, and the {n} unknowns are more than the {MAX_DENSE_UNKNOWNS} the dense \
             steps take in reasonable time (their work grows with the cube of the unknowns): \
             start this train from given states (`solver.initialisation = \"given\"`)"
        )
    };
    let start = z.clone();
    let sparse = match pattern() {
        Ok(mut p) => gauss_newton(z, m, residual, Some(&mut p)),
        Err(e) if n > MAX_DENSE_UNKNOWNS => return Err(too_many(&e)),
        Err(_) => Err(NotConverged {
            norm: f64::INFINITY,
            no_step: true,
        }),
    };
    match sparse {
        Ok(done) => Ok(Ok(done)),
        Err(e) if e.no_step && n <= MAX_DENSE_UNKNOWNS => {
            *z = start;
            dense(z, residual)
        }
        Err(e) if e.no_step => Err(too_many(&format!(
            "the steady-state solve's sparse steps failed (largest residual {:.3e})",
            e.norm
        ))),
        Err(e) => Ok(Err(e.norm)),
    }
}

/// Damped Gauss-Newton on the m residuals of z (least-squares steps, central differences; dense
/// with an SVD, or sparse with the columns' pattern): the iterations and the largest residual
/// when it closes below 1e-9, else that residual.
fn gauss_newton(
    z: &mut Vec<f64>,
    m: usize,
    residual: &mut dyn FnMut(&[f64], &mut [f64]),
    mut sparse: Option<&mut SparseSteps>,
) -> Result<(usize, f64), NotConverged> {
    let n = z.len();
    let mut r = vec![0.0; m];
    let mut jac = if sparse.is_some() {
        Vec::new()
    } else {
        vec![0.0; m * n]
    };
    let mut rp = vec![0.0; m];
    let mut rm = vec![0.0; m];
    let max_norm = |r: &[f64]| r.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for iteration in 0..60 {
        residual(z, &mut r);
        let norm = max_norm(&r);
        if norm < 1e-12 {
            return Ok((iteration, norm));
        }
        let step = match sparse.as_deref_mut() {
            Some(p) => p.step(z, &r, residual, &mut rp, &mut rm),
            None => {
                for j in 0..n {
                    let h = difference_step(z[j]);
                    let mut zp = z.clone();
                    zp[j] += h;
                    residual(&zp, &mut rp);
                    zp[j] -= 2.0 * h;
                    residual(&zp, &mut rm);
                    for i in 0..m {
                        jac[i * n + j] = (rp[i] - rm[i]) / (2.0 * h);
                    }
                }
                solve_dense(&jac, &r, m, n)
            }
        };
        let Some(step) = step else {
            return Err(NotConverged {
                norm,
                no_step: true,
            });
        };
        // Damped Newton: halve the step until the residual decreases.
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = z.iter().zip(&step).map(|(a, s)| a - lambda * s).collect();
            residual(&trial, &mut rp);
            if max_norm(&rp) < norm || lambda < 1e-6 {
                *z = trial;
                break;
            }
            lambda *= 0.5;
        }
    }
    residual(z, &mut r);
    let norm = max_norm(&r);
    if norm < 1e-9 {
        Ok((60, norm))
    } else {
        Err(NotConverged {
            norm,
            no_step: false,
        })
    }
}

/// Why Gauss-Newton stopped short of a solution.
struct NotConverged {
    /// The largest scaled residual where it stopped.
    norm: f64,
    /// Whether a step could not be taken (a Jacobian the steps cannot solve), not the
    /// iterations running out.
    no_step: bool,
}

/// The central-difference step for an unknown of value z.
fn difference_step(z: f64) -> f64 {
    1e-6 * z.abs().max(1e-3)
}

/// The steady-state Jacobian's pattern for sparse Gauss-Newton steps: the rows each column
/// (unknown) reaches, the columns coloured so that no two of a colour share a row, and the
/// factorisation of the normal equations. One pair of residuals a colour gives all its
/// columns' differences: a train's chain needs a handful (5 for heavy_haul_100 with 400
/// wagons), where the dense steps take two residuals an unknown and an SVD of n³ work.
///
/// The pattern is the traced dependencies ([`jacobian_entries`]) of the residual rows' states
/// on the column states at the system's sparsity probes; a column that is not a state (the
/// throttle) is taken as dense.
struct SparseSteps {
    /// The rows of each column, sorted.
    rows: Vec<Vec<usize>>,
    /// The columns of each colour.
    colours: Vec<Vec<usize>>,
    /// The columns of each row, sorted.
    columns: Vec<Vec<usize>>,
    /// For each row, the positions in `normal` of the products of its columns' entries, pair
    /// by pair (a-major over `columns[row]`).
    products: Vec<Vec<usize>>,
    /// The positions of the normal matrix's diagonal.
    diagonal: Vec<usize>,
    /// The number of entries of the normal matrix's pattern.
    normal_entries: usize,
    normal: SparseLu,
}

/// λ² of the sparse steps' Tikhonov term, on columns of unit norm: every pivot of JᵀJ + λ² I
/// then stays above 1e-10 of its row (SparseLu refuses below 1e-12).
const LAMBDA_SQR: f64 = 1e-10;

/// The passes of iterated Tikhonov a sparse step takes.
const TIKHONOV_PASSES: usize = 4;

/// The most entries the normal matrix JᵀJ of the sparse steps may have per unknown (a
/// residual that depends on many unknowns, such as a held target, fills it densely).
const MAX_NORMAL_ENTRIES_PER_UNKNOWN: usize = 64;

impl SparseSteps {
    /// Residual rows: the derivatives of the states `row_states`; columns (unknowns): the
    /// states `column_states`, then `dense_columns` more.
    fn new(
        system: &System,
        y0: &[f64],
        inputs: &Inputs,
        row_states: &[usize],
        column_states: &[usize],
        dense_columns: usize,
    ) -> Result<SparseSteps, String> {
        let states = system.len();
        let probes = system.sparsity_probe_states(y0);
        let entries = jacobian_entries(system, 0.0, inputs, &probes, states, states);
        let mut row_of = vec![None; states];
        for (k, &i) in row_states.iter().enumerate() {
            row_of[i] = Some(k);
        }
        let mut column_of = vec![None; states];
        for (k, &j) in column_states.iter().enumerate() {
            column_of[j] = Some(k);
        }
        let m = row_states.len();
        let n = column_states.len() + dense_columns;
        let mut rows = vec![Vec::new(); n];
        for &(i, j) in &entries {
            if let (Some(r), Some(c)) = (row_of[i], column_of[j]) {
                rows[c].push(r);
            }
        }
        for (c, column) in rows.iter_mut().enumerate() {
            if c >= column_states.len() {
                column.extend(0..m);
            }
            column.sort_unstable();
            column.dedup();
        }
        if rows.iter().any(|r| r.is_empty()) {
            return Err("an unknown of the steady-state solve reaches no residual".into());
        }
        let mut columns = vec![Vec::new(); m];
        for (c, column) in rows.iter().enumerate() {
            for &r in column {
                columns[r].push(c);
            }
        }
        let pairs: usize = columns.iter().map(|c| c.len() * c.len()).sum();
        if pairs > MAX_NORMAL_ENTRIES_PER_UNKNOWN * n {
            return Err(format!(
                "the steady-state Jacobian's normal matrix would have {pairs} entries for {n} \
                 unknowns"
            ));
        }
        let normal_pattern = Pattern::new(
            n,
            columns
                .iter()
                .flat_map(|c| c.iter().flat_map(|&a| c.iter().map(move |&b| (a, b)))),
        );
        let products = columns
            .iter()
            .map(|c| {
                c.iter()
                    .flat_map(|&a| c.iter().map(move |&b| (a, b)))
                    .map(|(a, b)| normal_pattern.position(a, b).expect("in the pattern"))
                    .collect()
            })
            .collect();
        let diagonal = normal_pattern.diagonal_positions();
        // The colouring of the square pattern of J (m ≥ n; its diagonal, which Pattern adds,
        // only constrains the colours further), for the unknowns' columns.
        let square = Pattern::new(
            m,
            rows.iter()
                .enumerate()
                .flat_map(|(c, column)| column.iter().map(move |&r| (r, c))),
        );
        let (colour_of, count) = square.colour_columns();
        let mut colours = vec![Vec::new(); count];
        for (c, &k) in colour_of.iter().enumerate().take(n) {
            colours[k].push(c);
        }
        colours.retain(|colour| !colour.is_empty());
        Ok(SparseSteps {
            rows,
            colours,
            columns,
            products,
            diagonal,
            normal_entries: normal_pattern.nnz(),
            normal: SparseLu::new(&normal_pattern),
        })
    }

    /// The Gauss-Newton step at z (residuals r there): the Jacobian J by central differences a
    /// colour at a time, its columns scaled to unit norm, then the least-squares step by
    /// iterated Tikhonov on the normal equations (JᵀJ + λ² I) s = Jᵀ r, factorised once
    /// ([`SparseLu`]: minimum-degree order, diagonal pivots, which a symmetric positive
    /// definite matrix allows). λ takes the place of the dense SVD's cutoff: a direction the
    /// residuals do not determine (a coupler's stroke inside its slack) takes no step. None
    /// where J is not finite, the factorisation fails or the step is not finite.
    fn step(
        &mut self,
        z: &[f64],
        r: &[f64],
        residual: &mut dyn FnMut(&[f64], &mut [f64]),
        rp: &mut [f64],
        rm: &mut [f64],
    ) -> Option<Vec<f64>> {
        let n = z.len();
        let mut jac: Vec<Vec<f64>> = self.columns.iter().map(|c| vec![0.0; c.len()]).collect();
        let mut zp = z.to_vec();
        for colour in &self.colours {
            for &c in colour {
                zp[c] = z[c] + difference_step(z[c]);
            }
            residual(&zp, rp);
            for &c in colour {
                zp[c] = z[c] - difference_step(z[c]);
            }
            residual(&zp, rm);
            for &c in colour {
                zp[c] = z[c];
                let h = difference_step(z[c]);
                for &i in &self.rows[c] {
                    let k = self.columns[i].binary_search(&c).expect("in the row");
                    jac[i][k] = (rp[i] - rm[i]) / (2.0 * h);
                }
            }
        }
        // Columns scaled to unit norm (D), so that λ is relative to every column alike.
        let mut scale = vec![0.0f64; n];
        for (cols, values) in self.columns.iter().zip(&jac) {
            for (&a, &v) in cols.iter().zip(values) {
                scale[a] += v * v;
            }
        }
        if !scale.iter().all(|d| d.is_finite()) {
            return None;
        }
        // A column of zeros (a stroke inside its coupler's slack) keeps scale 1 and, with only
        // λ² on its diagonal, a step of zero.
        for d in &mut scale {
            *d = if *d > 0.0 { 1.0 / d.sqrt() } else { 1.0 };
        }
        let mut normal = vec![0.0; self.normal_entries];
        for (i, (cols, values)) in self.columns.iter().zip(&jac).enumerate() {
            let mut product = self.products[i].iter();
            for (&a, &va) in cols.iter().zip(values) {
                for (&b, &vb) in cols.iter().zip(values) {
                    let p = *product.next().expect("a product a pair");
                    normal[p] += va * scale[a] * vb * scale[b];
                }
            }
        }
        for &d in &self.diagonal {
            normal[d] += LAMBDA_SQR;
        }
        self.normal.factor(&normal).ok()?;
        // Iterated Tikhonov: each pass solves for what the last left of the least-squares
        // residual, so a direction the residuals determine (singular value s ≫ λ) is taken
        // whole after a few passes (the share left is (λ²/(s² + λ²)) to their number), while
        // one they do not (s = 0) takes nothing.
        let mut step = vec![0.0; n];
        let mut left = r.to_vec();
        for _ in 0..TIKHONOV_PASSES {
            let mut gradient = vec![0.0; n];
            for (i, (cols, values)) in self.columns.iter().zip(&jac).enumerate() {
                for (&a, &v) in cols.iter().zip(values) {
                    gradient[a] += v * scale[a] * left[i];
                }
            }
            self.normal.solve(&mut gradient);
            for (s, (g, d)) in step.iter_mut().zip(gradient.iter().zip(&scale)) {
                *s += g * d;
            }
            for (i, (cols, values)) in self.columns.iter().zip(&jac).enumerate() {
                left[i] = r[i]
                    - cols
                        .iter()
                        .zip(values)
                        .map(|(&a, &v)| v * step[a])
                        .sum::<f64>();
            }
        }
        step.iter().all(|x| x.is_finite()).then_some(step)
    }
}

fn finish(
    system: &System,
    y0: &[f64],
    free: &[usize],
    z: &[f64],
    unknown: SteadyUnknown,
    iterations: usize,
    residual: f64,
) -> Result<SteadyState, String> {
    let mut state = y0.to_vec();
    for (k, &i) in free.iter().enumerate() {
        state[i] = z[k];
    }
    let last = z.last().copied().unwrap_or(0.0);
    let throttle_limit = match unknown {
        SteadyUnknown::Nothing => None,
        SteadyUnknown::Throttle => {
            if !(0.0..=1.0).contains(&last) {
                return Err(format!(
                    "holding the initial speed needs a throttle of {last:.4}, outside 0..1: the {}",
                    if last > 1.0 {
                        "traction is too weak for the resistance"
                    } else {
                        "train would need braking"
                    }
                ));
            }
            if system.throttle(0.0, &system.default_inputs()) < last {
                return Err(format!(
                    "holding the initial speed needs a throttle of {last:.4}, more than the driver's throttle at t = 0"
                ));
            }
            Some(last)
        }
        SteadyUnknown::Speed => {
            // Below 2 v_0 the resistances are regularised (tanh(v/v_0) < 0.97): a balance
            // there is the model's crawl, not a steady motion.
            let crawl = 2.0 * system.train().standstill_speed_mps;
            if last <= crawl {
                return Err(format!(
                    "the balancing speed for the driver's throttle is {last:.3e} m/s, not above twice the standstill regularisation's speed v_0 = {} m/s: the traction does not overcome the resistance at standstill, and the train cannot move steadily",
                    crate::text::number(system.train().standstill_speed_mps)
                ));
            }
            state[V] = last;
            None
        }
    };
    Ok(SteadyState {
        state,
        throttle_limit,
        iterations,
        residual,
    })
}

/// Solves J x = r (J m × n, row-major, m ≥ n) in the least-squares sense by faer's thin SVD,
/// singular values below 1e-12 of the largest taken as zero (the minimum-norm step of a
/// rank-deficient J); None if J is not finite or the SVD fails.
///
/// nalgebra's SVD, used before, took 8 s for the 802 unknowns of 400 wagons (bidiagonalisation
/// and implicit-shift QR, unblocked); it also needed an iteration bound, or a Jacobian with
/// entries near 1e300 (a gear ratio of 1e-300) never returned. faer's returns there
/// (`tests/hostile_runs.rs`).
fn solve_dense(jac: &[f64], r: &[f64], m: usize, n: usize) -> Option<Vec<f64>> {
    if !jac.iter().chain(r).all(|x| x.is_finite()) {
        return None;
    }
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::svd::{self, ComputeSvdVectors};
    let a = faer::Mat::<f64>::from_fn(m, n, |i, j| jac[i * n + j]);
    let (mut u, mut v) = (faer::Mat::<f64>::zeros(m, n), faer::Mat::<f64>::zeros(n, n));
    let mut singular = faer::diag::Diag::<f64>::zeros(n);
    // One thread: faer's default parallelism would spin threads against a sweep's runs.
    let par = faer::Par::Seq;
    let params = faer::Spec::default();
    let mut buffer = MemBuffer::new(svd::svd_scratch::<f64>(
        m,
        n,
        ComputeSvdVectors::Thin,
        ComputeSvdVectors::Thin,
        par,
        params,
    ));
    svd::svd(
        a.as_ref(),
        singular.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        par,
        MemStack::new(&mut buffer),
        params,
    )
    .ok()?;
    let s = singular.column_vector();
    let smax = s.iter().copied().fold(0.0, f64::max);
    if !(smax.is_finite() && smax > 0.0) {
        return None;
    }
    let mut x = vec![0.0; n];
    for k in 0..s.nrows() {
        if s[k] <= smax * 1e-12 {
            continue;
        }
        let coefficient = (0..m).map(|i| u[(i, k)] * r[i]).sum::<f64>() / s[k];
        for (j, xj) in x.iter_mut().enumerate() {
            *xj += coefficient * v[(j, k)];
        }
    }
    x.iter().all(|x| x.is_finite()).then_some(x)
}

/// An operating point held by an external load (as on a roller rig) for the modal analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HeldTarget {
    /// The sum of the wheels' creep forces \[N\].
    Traction(f64),
    /// The wheels' mean slip velocity [m/s].
    Slip(f64),
    /// The traction that would accelerate the whole train at this rate [m/s²]: its mass with
    /// the vehicles' rotating masses times the rate, plus its resistance, curve resistance and
    /// grade force at the speed (seed 001's modes against the operating acceleration).
    Acceleration(f64),
}

/// The steady state at the given speed (already in `y0`) where the wheels deliver a chosen
/// traction or run at a chosen mean slip: the motor commands are scaled by one factor and an
/// external load force on the lead vehicle ([`Inputs::load_force_n`]) holds the speed.
/// Unknowns: the free states, the torque scale and the load; residuals: the free states'
/// derivatives, the acceleration and the target.
pub fn solve_held(
    system: &System,
    y0: &[f64],
    target: HeldTarget,
) -> Result<(SteadyState, Inputs), String> {
    let free = system.free_states();
    let base = system.default_inputs();
    if base.motor_torque_nm.iter().all(|t| *t == 0.0) {
        return Err("an operating point at a chosen traction or slip scales the motors' torque commands, and every command is zero (a motor under V/f control takes none)".into());
    }
    // The target as asked, for the message; an acceleration is held as the traction it needs.
    let asked = target;
    let target = match target {
        HeldTarget::Acceleration(a) => {
            let f = system.forces(0.0, y0, &base);
            HeldTarget::Traction(
                system.train().effective_mass_kg * a
                    + f.resistance
                    + f.curve_resistance
                    + f.gravity,
            )
        }
        t => t,
    };
    let nominal = system.nominal();
    let n = free.len() + 2;
    // Dense steps only: the target row depends on every wheel, which would fill JᵀJ.
    if n > MAX_DENSE_UNKNOWNS {
        return Err(format!(
            "an operating point of {n} unknowns is more than the {MAX_DENSE_UNKNOWNS} its \
             dense least-squares steps take in reasonable time"
        ));
    }
    let mut z: Vec<f64> = free.iter().map(|&i| y0[i]).collect();
    z.push(1.0);
    z.push(0.0);
    let mut y = y0.to_vec();
    let mut dy = vec![0.0; system.len()];
    let inputs_at = |z: &[f64]| Inputs {
        motor_torque_nm: base.motor_torque_nm.iter().map(|t| t * z[n - 2]).collect(),
        load_force_n: z[n - 1],
        ..base.clone()
    };
    let force_scale = system.train().effective_mass_kg;
    let mut residual = |z: &[f64], r: &mut [f64]| {
        for (k, &i) in free.iter().enumerate() {
            y[i] = z[k];
        }
        let inputs = inputs_at(z);
        system.rhs(0.0, &y, &inputs, &mut dy);
        for (k, &i) in free.iter().enumerate() {
            r[k] = dy[i] / nominal[i];
        }
        r[n - 2] = dy[V];
        let (force, slip) = system.wheel_totals(0.0, &y);
        r[n - 1] = match target {
            HeldTarget::Slip(w) => (slip - w) / w.abs().max(0.01),
            HeldTarget::Traction(f) | HeldTarget::Acceleration(f) => (force - f) / force_scale,
        };
    };
    match gauss_newton(&mut z, n, &mut residual, None).map_err(|e| e.norm) {
        Ok((iterations, norm)) => {
            let mut state = y0.to_vec();
            for (k, &i) in free.iter().enumerate() {
                state[i] = z[k];
            }
            Ok((
                SteadyState {
                    state,
                    throttle_limit: None,
                    iterations,
                    residual: norm,
                },
                inputs_at(&z),
            ))
        }
        Err(norm) => Err(format!(
            "no steady state at the chosen {} (largest residual {norm:.3e}): {}",
            match (asked, target) {
                (HeldTarget::Acceleration(_), HeldTarget::Traction(f)) =>
                    format!("acceleration, a traction of {:.1} kN", f / 1e3),
                (HeldTarget::Slip(_), _) => "slip".to_string(),
                _ => "traction".to_string(),
            },
            "it may lie beyond the adhesion limit, or the motors cannot give the torque"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heavy_haul(set: &[&str]) -> (System, Vec<f64>) {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/heavy_haul_100.toml"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let o = set
            .iter()
            .map(|s| crate::scenario::Override::parse(s).unwrap())
            .collect();
        let sc = crate::scenario::load(path, &text, o).unwrap().0;
        let system = System::new(&sc);
        let y0 = system.initial_state(sc.train.initial_position_m, sc.train.initial_speed_mps);
        (system, y0)
    }

    /// The bracket and bisection of the balancing speed, on a(v) = 30 − v from above and below
    /// the root and on an acceleration that never changes sign.
    #[test]
    fn the_balancing_speed_is_bracketed_and_bisected() {
        for guess in [1.0, 29.0, 31.0, 1000.0] {
            let v = balancing_speed(guess, |v| 30.0 - v).expect("a root");
            assert!((v - 30.0).abs() < 1e-9, "{guess}: {v}");
        }
        assert_eq!(balancing_speed(1.0, |v| -1.0 - v), None);
        assert_eq!(balancing_speed(1.0, |_| f64::NAN), None);
    }

    /// The sparse steps find the dense ones' steady state: 150 wagons rolling down 6 permille
    /// at their balancing speed (302 unknowns), and a train of 20 at full throttle, at the
    /// locomotive's speed limit. Both are steady states to the solve's tolerance with the same
    /// speeds; a stroke inside its coupler's slack is not determined, and the two steps may
    /// leave it at different places. SD1's drive takes the same states either way. At zero
    /// throttle the 20 wagons balance inside the resistances' standstill regularisation, which
    /// the start refuses.
    #[test]
    fn sparse_steps_find_the_dense_steps_steady_state() {
        let downhill = [
            "train.consist=[\"loco\", \"150 * wagon\"]",
            "train.initial_speed=\"60 km/h\"",
            "track.gradients=[{ from = \"-10 km\", value = \"-6 permille\" }]",
        ];
        let short = [
            "train.consist=[\"loco\", \"20 * wagon\"]",
            "train.initial_speed=\"20 km/h\"",
            "driver.throttle=[{ at = \"0 s\", value = 1.0 }]",
        ];
        for set in [&downhill[..], &short[..]] {
            let (system, y0) = heavy_haul(set);
            let dense = solve_with(&system, &y0, SteadyUnknown::Speed, usize::MAX).unwrap();
            let sparse = solve_with(&system, &y0, SteadyUnknown::Speed, 0).unwrap();
            assert!(sparse.residual < 1e-9, "{}", sparse.residual);
            let speeds = (0..system.train().vehicles.len()).map(|k| system.vehicle_speed_index(k));
            for i in speeds {
                let d = (sparse.state[i] - dense.state[i]).abs();
                assert!(
                    d < 1e-9 * dense.state[V].abs().max(1e-3),
                    "{}: {} against {}",
                    system.state_names()[i],
                    sparse.state[i],
                    dense.state[i]
                );
            }
        }
        // A drive at a given speed and torque (SD1): the least-squares case, one residual more
        // than unknowns, whose every state is determined.
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../benchmarks/sd1_open.toml"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let sc = crate::scenario::load(path, &text, Vec::new()).unwrap().0;
        let system = System::new(&sc);
        let y0 = system.initial_state(0.0, sc.train.initial_speed_mps);
        let dense = solve_with(&system, &y0, SteadyUnknown::Nothing, usize::MAX).unwrap();
        let sparse = solve_with(&system, &y0, SteadyUnknown::Nothing, 0).unwrap();
        for i in system.free_states() {
            let d = (sparse.state[i] - dense.state[i]).abs() / system.nominal()[i];
            assert!(d < 1e-9, "{}: {d}", system.state_names()[i]);
        }
        let (system, y0) = heavy_haul(&short[..2]);
        let e = solve(&system, &y0, SteadyUnknown::Speed).expect_err("a crawl");
        assert!(
            e.contains("does not overcome the resistance at standstill"),
            "{e}"
        );
        let (system, y0) = heavy_haul(&downhill);
        let st = solve(&system, &y0, SteadyUnknown::Speed).unwrap();
        assert!(
            (3.6 * st.state[V] - 182.0).abs() < 1.0,
            "{}",
            3.6 * st.state[V]
        );
    }
}

//! Steady-state initialisation: a Newton solve that makes every state derivative zero except
//! the position's (and the ledger quadratures', which only integrate).
//!
//! The unknowns are the free states (those no boundary condition fixes: the traction lags now,
//! twists and wheel speeds once drives exist) and one more: with a speed controller, the
//! throttle that holds the initial speed (the controller is trimmed to it); without one, the
//! balancing speed for the driver's throttle at t = 0; with drives and no speed controller,
//! nothing more (speed and motor torques are given, SD1's steady start). The residuals are the
//! derivatives of the free states and the acceleration, solved by damped Gauss-Newton (SVD).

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
    let free = system.free_states();
    let extra = usize::from(unknown != SteadyUnknown::Nothing);
    let n = free.len() + extra;
    let m = free.len() + 1;
    let nominal = system.nominal();
    let mut z: Vec<f64> = free.iter().map(|&i| y0[i]).collect();
    match unknown {
        SteadyUnknown::Throttle => z.push(0.5),
        SteadyUnknown::Speed => z.push(y0[V].max(1.0)),
        SteadyUnknown::Nothing => {}
    }
    within_dense_limit(n)?;
    let mut y = y0.to_vec();
    let mut dy = vec![0.0; system.len()];
    let mut residual = |z: &[f64], r: &mut [f64]| {
        for (k, &i) in free.iter().enumerate() {
            y[i] = z[k];
        }
        let inputs = match unknown {
            SteadyUnknown::Throttle => Inputs {
                throttle_limit: z[n - 1],
                ..system.default_inputs()
            },
            SteadyUnknown::Speed => {
                y[V] = z[n - 1];
                system.default_inputs()
            }
            SteadyUnknown::Nothing => system.default_inputs(),
        };
        system.rhs(0.0, &y, &inputs, &mut dy);
        for (k, &i) in free.iter().enumerate() {
            r[k] = dy[i] / nominal[i];
        }
        r[m - 1] = dy[V];
    };
    match gauss_newton(&mut z, m, &mut residual) {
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

/// The most unknowns the dense Gauss-Newton solve takes: a locomotive without drives and 999
/// wagons (2000 unknowns). Each iteration takes 2 n residuals (central differences) and an
/// SVD of n³ work: heavy_haul_100 started steadily at 20 km/h took 3.2 s with 400 wagons (802
/// unknowns), 11 s with 600 (1202) and 48 s with 999 (2000); with nalgebra's SVD, before
/// faer's, 8 s, 63 s and more than 10 min (2026-12-18).
const MAX_DENSE_UNKNOWNS: usize = 2000;

/// An error for a solve too large for the dense steps, with what to do instead.
fn within_dense_limit(n: usize) -> Result<(), String> {
    if n <= MAX_DENSE_UNKNOWNS {
        return Ok(());
    }
    Err(format!(
        "the steady-state solve has {n} unknowns, more than the {MAX_DENSE_UNKNOWNS} its dense \
         least-squares steps take in reasonable time (their work grows with the cube of the \
         unknowns); start this train from given states (`solver.initialisation = \"given\"`)"
    ))
}

/// Damped Gauss-Newton on the m residuals of z (SVD least-squares steps, central differences):
/// the iterations and the largest residual when it closes below 1e-9, else that residual.
fn gauss_newton(
    z: &mut Vec<f64>,
    m: usize,
    residual: &mut dyn FnMut(&[f64], &mut [f64]),
) -> Result<(usize, f64), f64> {
    let n = z.len();
    let mut r = vec![0.0; m];
    let mut jac = vec![0.0; m * n];
    let mut rp = vec![0.0; m];
    let mut rm = vec![0.0; m];
    let max_norm = |r: &[f64]| r.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for iteration in 0..60 {
        residual(z, &mut r);
        let norm = max_norm(&r);
        if norm < 1e-12 {
            return Ok((iteration, norm));
        }
        for j in 0..n {
            let h = 1e-6 * z[j].abs().max(1e-3);
            let mut zp = z.clone();
            zp[j] += h;
            residual(&zp, &mut rp);
            zp[j] -= 2.0 * h;
            residual(&zp, &mut rm);
            for i in 0..m {
                jac[i * n + j] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let Some(step) = solve_dense(&jac, &r, m, n) else {
            return Err(norm);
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
        Err(norm)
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
            if last <= 0.0 {
                return Err(format!(
                    "the balancing speed for the driver's throttle is {last:.4} m/s: the train cannot move steadily"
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
    /// The sum of the wheels' creep forces [N].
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
    within_dense_limit(n)?;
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
    match gauss_newton(&mut z, n, &mut residual) {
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
            match target {
                HeldTarget::Slip(_) => "slip",
                _ => "traction",
            },
            "it may lie beyond the adhesion limit, or the motors cannot give the torque"
        )),
    }
}

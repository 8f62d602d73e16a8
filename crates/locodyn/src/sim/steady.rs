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
    let mut r = vec![0.0; m];
    let mut jac = vec![0.0; m * n];
    let mut rp = vec![0.0; m];
    let mut rm = vec![0.0; m];
    for iteration in 0..60 {
        residual(&z, &mut r);
        let norm = r.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        if norm < 1e-12 {
            return finish(system, y0, &free, &z, unknown, iteration, norm);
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
        let step = solve_dense(&jac, &r, m, n).ok_or_else(|| {
            "the steady-state Jacobian is singular: the acceleration does not depend on the unknown".to_string()
        })?;
        // Damped Newton: halve the step until the residual decreases.
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = z.iter().zip(&step).map(|(a, s)| a - lambda * s).collect();
            residual(&trial, &mut rp);
            let trial_norm = rp.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            if trial_norm < norm || lambda < 1e-6 {
                z = trial;
                break;
            }
            lambda *= 0.5;
        }
    }
    residual(&z, &mut r);
    let norm = r.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    if norm < 1e-9 {
        return finish(system, y0, &free, &z, unknown, 60, norm);
    }
    Err(format!(
        "the steady-state solve did not converge (largest residual {norm:.3e}); {}",
        match unknown {
            SteadyUnknown::Throttle => "the traction cannot hold the initial speed",
            SteadyUnknown::Speed => "there is no balancing speed for the driver's throttle",
            SteadyUnknown::Nothing =>
                "the drives' torques do not balance the resistance at the initial speed",
        }
    ))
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

/// Solves J x = r (J m × n, row-major, m ≥ n) in the least-squares sense by nalgebra's SVD.
fn solve_dense(jac: &[f64], r: &[f64], m: usize, n: usize) -> Option<Vec<f64>> {
    let a = nalgebra::DMatrix::from_row_slice(m, n, jac);
    let b = nalgebra::DVector::from_column_slice(r);
    let svd = a.svd(true, true);
    let smax = svd.singular_values.max();
    if smax.is_nan() || smax <= 0.0 {
        return None;
    }
    svd.solve(&b, smax * 1e-12)
        .ok()
        .map(|x| x.iter().copied().collect())
}

//! Modal analysis: the eigenvalues of the system linearised about an operating point.
//!
//! The Jacobian is exact: one dual-number evaluation of the right-hand side per state (the
//! same model the integrator runs, contact slope dF/dw included, so a falling adhesion curve
//! shows up as negative damping). The position x and the energy-ledger quadratures are left out
//! (they do not feed back). Eigenvalues and eigenvectors from one real Schur decomposition
//! (faer), the eigenvectors to name the dominant states.
//!
//! For an eigenvalue λ: damped frequency |Im λ|/2π, undamped frequency |λ|/2π, damping ratio
//! −Re λ/|λ|. Oscillatory modes (Im λ > 0, one of each pair) are sorted by frequency; real modes
//! are listed apart; modes with |λ| below 1e-9 of the largest are neutral or rigid-body modes
//! and are left out.

use nalgebra::{Complex, DMatrix};
use num_dual::Dual64;

use crate::sim::system::{Inputs, System, X};

/// An oscillatory mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    pub frequency_hz: f64,
    pub undamped_frequency_hz: f64,
    pub damping_ratio: f64,
    /// The states with the largest shares of the mode's kinetic and elastic energy.
    pub dominant: Vec<String>,
}

/// A real (overdamped) mode.
#[derive(Clone, Debug, PartialEq)]
pub struct RealMode {
    pub eigenvalue: f64,
    pub dominant: Vec<String>,
}

/// All modes at one operating point.
#[derive(Clone, Debug, PartialEq)]
pub struct Modes {
    pub modes: Vec<Mode>,
    pub real_modes: Vec<RealMode>,
}

/// The Jacobian ∂f/∂y over the dynamic states `keep` at state y (t = 0, inputs frozen).
pub fn jacobian(system: &System, y: &[f64], inputs: &Inputs, keep: &[usize]) -> DMatrix<f64> {
    let n = system.len();
    let m = keep.len();
    let mut jac = DMatrix::zeros(m, m);
    let mut yd: Vec<Dual64> = y.iter().map(|&v| Dual64::from(v)).collect();
    let mut dd = vec![Dual64::from(0.0); n];
    for (col, &j) in keep.iter().enumerate() {
        yd[j].eps = 1.0;
        system.rhs(0.0, &yd, inputs, &mut dd);
        yd[j].eps = 0.0;
        for (row, &i) in keep.iter().enumerate() {
            jac[(row, col)] = dd[i].eps;
        }
    }
    jac
}

/// The states that take part in the dynamics: all but x and the ledger quadratures.
pub fn dynamic_states(system: &System) -> Vec<usize> {
    let ledger = system.first_ledger_state();
    (0..ledger).filter(|&i| i != X).collect()
}

/// The states holding at least 30 % of the largest share of the mode's energy, largest first
/// (energy ½ w |v_i|² with w = J for a node speed, k for a twist, M_e for the train speed).
///
/// `v` holds the eigenvector's real part in its first column and, for a complex eigenvalue,
/// its imaginary part in the second (faer's layout of a conjugate pair).
fn dominant(system: &System, keep: &[usize], v: faer::MatRef<'_, f64>) -> Vec<String> {
    let mags: Vec<f64> = keep
        .iter()
        .enumerate()
        .map(|(r, &i)| {
            let norm_sqr: f64 = (0..v.ncols()).map(|c| v[(r, c)].powi(2)).sum();
            0.5 * system.energy_weight(i) * norm_sqr
        })
        .collect();
    let max = mags.iter().copied().fold(0.0, f64::max);
    let mut idx: Vec<usize> = (0..keep.len()).filter(|&r| mags[r] >= 0.3 * max).collect();
    idx.sort_by(|&a, &b| mags[b].total_cmp(&mags[a]));
    idx.iter()
        .map(|&r| system.state_names()[keep[r]].clone())
        .collect()
}

/// How many of a mode's dominant states a message names: a train's collective modes hold
/// shares of every vehicle's speed.
const LISTED_STATES: usize = 6;

/// The dominant states for a message: the first six (`LISTED_STATES`, largest shares first), then
/// how many more there are.
pub fn listed(states: &[String]) -> String {
    let shown = states[..states.len().min(LISTED_STATES)].join(", ");
    match states.len().saturating_sub(LISTED_STATES) {
        0 => shown,
        more => format!("{shown} and {more} more"),
    }
}

/// The eigenvalues of a real square matrix and their right eigenvectors, by faer's Francis
/// double-shift QR (Hessenberg reduction, then the unblocked real Schur iteration with its
/// iteration limit) and back substitution in the Schur form (O(n³) in all); None where it does
/// not converge. Column j of the vectors belongs to eigenvalue j where that is real; for a
/// conjugate pair at j and j + 1 (imaginary part positive at j) columns j and j + 1 hold the
/// real and imaginary parts of the eigenvector of eigenvalue j.
///
/// Not nalgebra's Schur iteration: it has no iteration limit and did not end on the EU11 with a
/// soft vertical track model. Not faer's default either: above 75 states it takes the blocked
/// multishift QR, whose aggressive early deflation (faer 0.24.4) sorts its window again and
/// again when a swap of two 2 × 2 blocks fails, and never ends; seed 002's start with the wagon
/// mass 333.30003 t (its six identical drives give pairs of nearly equal eigenvalues) hung the
/// run's summary there.
fn decompose(a: &DMatrix<f64>) -> Option<(Vec<Complex<f64>>, faer::Mat<f64>)> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
    let n = a.nrows();
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let mut params: EvdParams = faer::auto!(f64);
    params.schur.blocking_threshold = usize::MAX;
    let params = faer::Spec::new(params);
    let mut re = faer::diag::Diag::<f64>::zeros(n);
    let mut im = faer::diag::Diag::<f64>::zeros(n);
    let mut right = faer::Mat::<f64>::zeros(n, n);
    let mut buffer = MemBuffer::new(evd::evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        faer::Par::Seq,
        params,
    ));
    evd::evd_real(
        m.as_ref(),
        re.as_mut(),
        im.as_mut(),
        None,
        Some(right.as_mut()),
        faer::Par::Seq,
        MemStack::new(&mut buffer),
        params,
    )
    .ok()?;
    let values = re
        .column_vector()
        .iter()
        .zip(im.column_vector().iter())
        .map(|(&r, &i)| Complex::new(r, i))
        .collect();
    Some((values, right))
}

/// The modes of the system linearised at state y with the given (frozen) inputs.
pub fn modes(system: &System, y: &[f64], inputs: &Inputs) -> Modes {
    let keep = dynamic_states(system);
    let a = jacobian(system, y, inputs, &keep);
    let (eig, vectors) = decompose(&a).unwrap_or_else(|| (Vec::new(), faer::Mat::zeros(0, 0)));
    let largest = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let mut modes = Vec::new();
    let mut real_modes = Vec::new();
    for (j, l) in eig.iter().enumerate() {
        let mag = l.norm();
        let near_real = l.im.abs() <= 1e-9 * mag;
        // One of each oscillatory pair (a nearly real pair counts as two real modes).
        if mag <= 1e-9 * largest || (l.im < 0.0 && !near_real) {
            continue;
        }
        // faer stores a pair at j, j + 1, the one with Im > 0 first; the other's eigenvector
        // is the conjugate, of the same magnitudes.
        let (first, columns) = match j.checked_sub(1) {
            Some(before) if l.im < 0.0 => (before, 2),
            _ if l.im > 0.0 => (j, 2),
            _ => (j, 1),
        };
        let dom = dominant(system, &keep, vectors.subcols(first, columns));
        if near_real {
            real_modes.push(RealMode {
                eigenvalue: l.re,
                dominant: dom,
            });
        } else if l.im > 0.0 {
            modes.push(Mode {
                frequency_hz: l.im / (2.0 * std::f64::consts::PI),
                undamped_frequency_hz: mag / (2.0 * std::f64::consts::PI),
                damping_ratio: -l.re / mag,
                dominant: dom,
            });
        }
    }
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    real_modes.sort_by(|a, b| b.eigenvalue.total_cmp(&a.eigenvalue));
    Modes { modes, real_modes }
}

/// The modes at the scenario's initial steady state, controllers off (commands frozen at
/// their initial values, the rail condition of t = 0).
pub fn at_initial_steady_state(
    sc: &crate::scenario::Scenario,
) -> Result<(System, Vec<f64>, Modes), String> {
    at_operating_point(sc, None)
}

/// The modes at the scenario's initial speed with the wheels at a chosen traction or mean slip
/// (the motor commands scaled, the speed held by an external load,
/// [`crate::sim::steady::solve_held`]), or, without a target, at its initial steady state.
pub fn at_operating_point(
    sc: &crate::scenario::Scenario,
    target: Option<crate::sim::steady::HeldTarget>,
) -> Result<(System, Vec<f64>, Modes), String> {
    use crate::sim::steady::{self, SteadyUnknown};
    let system = System::new(sc);
    let y0 = system.initial_state(sc.train.initial_position_m, sc.train.initial_speed_mps);
    let (state, inputs) = match target {
        Some(t) => {
            let (st, inputs) =
                steady::solve_held(&system, &y0, t).map_err(|e| format!("operating point: {e}"))?;
            (st.state, inputs)
        }
        None => {
            let unknown = if system.networks().is_empty() {
                SteadyUnknown::Speed
            } else {
                SteadyUnknown::Nothing
            };
            let st = steady::solve(&system, &y0, unknown)
                .map_err(|e| format!("operating point: {e}"))?;
            (st.state, system.default_inputs())
        }
    };
    let m = modes(&system, &state, &inputs);
    Ok((system, state, m))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every eigenvector of the decomposition solves A v = λ v: a non-normal matrix with real
    /// and complex eigenvalues (an upper Hessenberg band with couplings both ways).
    #[test]
    fn the_eigenvectors_solve_the_eigenproblem() {
        let n = 120;
        let a = DMatrix::<f64>::from_fn(n, n, |i, j| {
            let (x, y) = (i as f64, j as f64);
            match j as i64 - i as i64 {
                -1 => 1.0 + 0.1 * x,
                0 => -1.0 - 0.05 * x,
                1 => -40.0 * (0.3 * x).sin(),
                2 => 0.7 * (y * 0.11).cos(),
                _ => 0.0,
            }
        });
        let (values, vectors) = decompose(&a).expect("converges");
        let complex = values.iter().filter(|l| l.im != 0.0).count();
        assert!(
            complex >= 20 && complex < n,
            "{complex} complex eigenvalues"
        );
        let norm_a = a.norm();
        let mut j = 0;
        while j < n {
            let l = values[j];
            let columns = if l.im == 0.0 { 1 } else { 2 };
            let v: Vec<Complex<f64>> = (0..n)
                .map(|r| {
                    let im = if columns == 2 {
                        vectors[(r, j + 1)]
                    } else {
                        0.0
                    };
                    Complex::new(vectors[(r, j)], im)
                })
                .collect();
            let norm_v = v.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
            let residual = (0..n)
                .map(|r| {
                    let av: Complex<f64> = (0..n).map(|c| v[c] * a[(r, c)]).sum();
                    (av - l * v[r]).norm_sqr()
                })
                .sum::<f64>()
                .sqrt();
            assert!(residual <= 1e-10 * norm_a * norm_v, "λ = {l}: {residual}");
            j += columns;
        }
    }

    #[test]
    fn a_long_list_of_states_is_cut_with_its_count() {
        let states: Vec<String> = (1..=9).map(|k| format!("vehicle{k}_speed_mps")).collect();
        assert_eq!(
            listed(&states[..2]),
            "vehicle1_speed_mps, vehicle2_speed_mps"
        );
        assert_eq!(listed(&states[..6]).matches(", ").count(), 5);
        assert_eq!(
            listed(&states),
            "vehicle1_speed_mps, vehicle2_speed_mps, vehicle3_speed_mps, vehicle4_speed_mps, \
             vehicle5_speed_mps, vehicle6_speed_mps and 3 more"
        );
        assert_eq!(listed(&[]), "");
    }

    /// 45 identical damped oscillators, λ = −a ± i w, weakly coupled in a chain (90 states,
    /// above the 75 where faer's default takes the blocked QR): the coupling ε splits the
    /// repeated pairs by at most 2ε, so every eigenvalue lies within 2ε of −a ± i w; their
    /// sum is the trace.
    #[test]
    fn repeated_pairs_are_found() {
        let (blocks, a_re, w, eps) = (45, 2.0, 100.0, 1e-3);
        let n = 2 * blocks;
        let mut m = DMatrix::<f64>::zeros(n, n);
        for b in 0..blocks {
            let i = 2 * b;
            m[(i, i)] = -a_re;
            m[(i + 1, i + 1)] = -a_re;
            m[(i, i + 1)] = w;
            m[(i + 1, i)] = -w;
            if b + 1 < blocks {
                m[(i, i + 2)] = eps;
                m[(i + 2, i)] = eps;
            }
        }
        let (eig, _) = decompose(&m).expect("converges");
        assert_eq!(eig.len(), n);
        for l in &eig {
            let d = (l.re + a_re).hypot(l.im.abs() - w);
            assert!(d <= 2.0 * eps + 1e-9, "{l}");
        }
        let trace: f64 = eig.iter().map(|l| l.re).sum();
        assert!((trace + a_re * n as f64).abs() < 1e-9, "{trace}");
    }
}

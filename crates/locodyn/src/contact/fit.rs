//! Fitting Polach's parameters (μ0, A, B, k_A, k_S) to measured adhesion-creep points by
//! Levenberg-Marquardt (the MINPACK algorithm of the `levenberg-marquardt` crate).
//!
//! Bounds are kept by the transform p = lo + (hi − lo)(1 + sin z)/2, so the optimiser works
//! unconstrained in z. Standard errors come from the covariance s² (JᵀJ)⁻¹ of the parameters at
//! the solution, J the Jacobian of the residuals in p (central differences) and
//! s² = SSR/(m − 5) the residual variance.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};

use super::polach::{PatchStiffness, Polach, PolachParameters};

/// One measured point: creep, speed, wheel load and the measured F/Q.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitPoint {
    pub creep: f64,
    pub speed_mps: f64,
    pub wheel_load_n: f64,
    pub force_over_load: f64,
}

/// Lower and upper bounds of (μ0, A, B [s/m], k_A, k_S).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub lower: [f64; 5],
    pub upper: [f64; 5],
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            lower: [0.02, 0.01, 0.0, 0.01, 0.001],
            upper: [1.0, 1.0, 10.0, 1.0, 1.0],
        }
    }
}

/// The result of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult {
    pub params: PolachParameters,
    /// Standard errors of (μ0, A, B, k_A, k_S); NaN where the data do not determine a parameter.
    pub std_errors: [f64; 5],
    /// Root-mean-square residual of F/Q.
    pub rms: f64,
    pub evaluations: usize,
    pub converged: bool,
    /// The termination reason, as the optimiser reports it.
    pub termination: String,
}

/// Why a fit cannot be done.
#[derive(Clone, Debug, PartialEq)]
pub enum FitError {
    TooFewPoints(usize),
    /// A point with a non-positive speed or wheel load, or non-finite values (its index).
    BadPoint(usize),
    /// The initial guess lies outside the bounds (parameter name).
    InitialOutsideBounds(&'static str),
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FitError::TooFewPoints(n) => write!(
                f,
                "{n} points cannot determine five parameters; give at least 6"
            ),
            FitError::BadPoint(i) => write!(
                f,
                "point {i}: speed and wheel load must be positive and every value finite"
            ),
            FitError::InitialOutsideBounds(p) => {
                write!(f, "the initial value of {p} lies outside its bounds")
            }
        }
    }
}

pub const PARAMETER_NAMES: [&str; 5] = ["mu0", "a_ratio", "b_spm", "k_a", "k_s"];

fn to_array(p: &PolachParameters) -> [f64; 5] {
    [p.mu0, p.a_ratio, p.b_spm, p.k_a, p.k_s]
}

fn from_array(p: [f64; 5]) -> PolachParameters {
    PolachParameters {
        mu0: p[0],
        a_ratio: p[1],
        b_spm: p[2],
        k_a: p[3],
        k_s: p[4],
    }
}

struct Problem<'a> {
    points: &'a [FitPoint],
    patch: PatchStiffness,
    bounds: Bounds,
    z: DVector<f64>,
}

impl Problem<'_> {
    fn p_of(&self, z: &DVector<f64>) -> [f64; 5] {
        let mut p = [0.0; 5];
        for i in 0..5 {
            let (lo, hi) = (self.bounds.lower[i], self.bounds.upper[i]);
            p[i] = lo + (hi - lo) * 0.5 * (1.0 + z[i].sin());
        }
        p
    }

    fn residuals_at(&self, p: [f64; 5]) -> DVector<f64> {
        let model = Polach {
            params: from_array(p),
            patch: self.patch,
            regularisation_speed_mps: 1e-6,
        };
        DVector::from_iterator(
            self.points.len(),
            self.points.iter().map(|pt| {
                let w = pt.creep * pt.speed_mps;
                model.longitudinal(pt.wheel_load_n, w, pt.speed_mps, 1.0) / pt.wheel_load_n
                    - pt.force_over_load
            }),
        )
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, z: &DVector<f64>) {
        self.z.copy_from(z);
    }

    fn params(&self) -> DVector<f64> {
        self.z.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        Some(self.residuals_at(self.p_of(&self.z)))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let m = self.points.len();
        let mut j = DMatrix::zeros(m, 5);
        for k in 0..5 {
            let h = 1e-7;
            let mut zp = self.z.clone();
            zp[k] += h;
            let rp = self.residuals_at(self.p_of(&zp));
            zp[k] -= 2.0 * h;
            let rm = self.residuals_at(self.p_of(&zp));
            j.set_column(k, &((rp - rm) / (2.0 * h)));
        }
        Some(j)
    }
}

/// Fits Polach's parameters to the points. The optimiser starts from `initial`, from Polach's
/// dry and wet sets and from a mid-range guess, and the best of the four fits wins: the sine
/// transform makes a bound a stationary point, so a single start can end stuck on one.
pub fn fit_polach(
    points: &[FitPoint],
    patch: PatchStiffness,
    initial: PolachParameters,
    bounds: Bounds,
) -> Result<FitResult, FitError> {
    if points.len() < 6 {
        return Err(FitError::TooFewPoints(points.len()));
    }
    for (i, p) in points.iter().enumerate() {
        let finite = p.creep.is_finite() && p.force_over_load.is_finite();
        if !(finite && p.speed_mps > 0.0 && p.wheel_load_n > 0.0) {
            return Err(FitError::BadPoint(i));
        }
    }
    let p0 = to_array(&initial);
    for i in 0..5 {
        let (lo, hi) = (bounds.lower[i], bounds.upper[i]);
        if !(lo..=hi).contains(&p0[i]) || hi <= lo {
            return Err(FitError::InitialOutsideBounds(PARAMETER_NAMES[i]));
        }
    }
    let mid = PolachParameters {
        mu0: 0.35,
        a_ratio: 0.4,
        b_spm: 0.5,
        k_a: 0.5,
        k_s: 0.2,
    };
    let mut best: Option<(f64, Problem, levenberg_marquardt::MinimizationReport<f64>)> = None;
    for start in [initial, PolachParameters::DRY, PolachParameters::WET, mid] {
        let ps = to_array(&start);
        let mut z0 = DVector::zeros(5);
        for i in 0..5 {
            let (lo, hi) = (bounds.lower[i], bounds.upper[i]);
            // Starts outside the user's bounds are clamped just inside them.
            let x = (2.0 * (ps[i] - lo) / (hi - lo) - 1.0).clamp(-0.999, 0.999);
            z0[i] = x.asin();
        }
        let problem = Problem {
            points,
            patch,
            bounds,
            z: z0,
        };
        let (problem, report) = LevenbergMarquardt::new()
            .with_patience(400)
            .minimize(problem);
        let ssr = problem
            .residuals_at(problem.p_of(&problem.z))
            .norm_squared();
        if best.as_ref().is_none_or(|(b, _, _)| ssr < *b) {
            best = Some((ssr, problem, report));
        }
    }
    let (_, problem, report) = best.expect("four starts");
    let p = problem.p_of(&problem.z);
    let r = problem.residuals_at(p);
    let m = points.len();
    let ssr = r.norm_squared();
    // Covariance in p-space.
    let mut jp = DMatrix::zeros(m, 5);
    for k in 0..5 {
        let h = 1e-6 * p[k].abs().max(1e-3);
        let (mut a, mut b) = (p, p);
        a[k] += h;
        b[k] -= h;
        jp.set_column(
            k,
            &((problem.residuals_at(a) - problem.residuals_at(b)) / (2.0 * h)),
        );
    }
    let s2 = ssr / (m as f64 - 5.0).max(1.0);
    let std_errors = match (jp.transpose() * &jp).try_inverse() {
        Some(cov) => {
            let mut e = [0.0; 5];
            for (k, ek) in e.iter_mut().enumerate() {
                let v = cov[(k, k)] * s2;
                *ek = if v >= 0.0 { v.sqrt() } else { f64::NAN };
            }
            e
        }
        None => [f64::NAN; 5],
    };
    Ok(FitResult {
        params: from_array(p),
        std_errors,
        rms: (ssr / m as f64).sqrt(),
        evaluations: report.number_of_evaluations,
        converged: report.termination.was_successful(),
        termination: format!("{:?}", report.termination),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic normal generator (xorshift64* and Box-Muller).
    struct Noise(u64);
    impl Noise {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn normal(&mut self) -> f64 {
            let (u1, u2) = (self.uniform().max(1e-300), self.uniform());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        }
    }

    fn patch() -> PatchStiffness {
        PatchStiffness {
            a_m: 6.304e-3,
            b_m: 12.61e-3,
            shear_modulus_pa: 82e9,
            c11: 3.7335,
            c22: 3.0256,
            c23: 0.9435,
        }
    }

    fn synthetic(truth: PolachParameters, sigma: f64, seed: u64) -> Vec<FitPoint> {
        let model = Polach {
            params: truth,
            patch: patch(),
            regularisation_speed_mps: 1e-6,
        };
        let mut noise = Noise(seed);
        let mut pts = Vec::new();
        for v in [5.0, 15.0, 30.0] {
            for i in 0..30 {
                let s = 1e-3 * 10f64.powf(i as f64 * 2.5 / 29.0);
                let q = 100e3;
                let f = model.longitudinal(q, s * v, v, 1.0) / q;
                pts.push(FitPoint {
                    creep: s,
                    speed_mps: v,
                    wheel_load_n: q,
                    force_over_load: f + sigma * noise.normal(),
                });
            }
        }
        pts
    }

    const TRUTH: PolachParameters = PolachParameters {
        mu0: 0.42,
        a_ratio: 0.35,
        b_spm: 0.45,
        k_a: 0.6,
        k_s: 0.25,
    };

    #[test]
    fn recovers_known_parameters_from_noisy_curves() {
        for seed in [7, 11, 23, 99] {
            recovers_with_seed(seed);
        }
    }

    fn recovers_with_seed(seed: u64) {
        let pts = synthetic(TRUTH, 0.003, seed);
        let r = fit_polach(&pts, patch(), PolachParameters::DRY, Bounds::default()).unwrap();
        assert!(r.converged, "{}", r.termination);
        let got = to_array(&r.params);
        let want = to_array(&TRUTH);
        for k in 0..5 {
            let err = (got[k] - want[k]).abs();
            assert!(
                err < 4.0 * r.std_errors[k] + 1e-9,
                "seed {seed} {}: {} vs {} (se {})",
                PARAMETER_NAMES[k],
                got[k],
                want[k],
                r.std_errors[k]
            );
            assert!(
                err < 0.15 * want[k],
                "{}: {} vs {}",
                PARAMETER_NAMES[k],
                got[k],
                want[k]
            );
        }
        assert!((r.rms - 0.003).abs() < 0.001, "rms {}", r.rms);
    }

    #[test]
    fn exact_data_give_the_exact_parameters() {
        let pts = synthetic(TRUTH, 0.0, 1);
        let r = fit_polach(&pts, patch(), PolachParameters::WET, Bounds::default()).unwrap();
        let got = to_array(&r.params);
        for (g, w) in got.iter().zip(to_array(&TRUTH)) {
            assert!((g - w).abs() < 1e-5 * w.max(1e-3), "{g} vs {w}");
        }
        assert!(r.rms < 1e-9);
    }

    #[test]
    fn bad_input_is_rejected() {
        let pts = synthetic(TRUTH, 0.0, 1);
        assert_eq!(
            fit_polach(&pts[..4], patch(), TRUTH, Bounds::default()),
            Err(FitError::TooFewPoints(4))
        );
        let mut bad = pts.clone();
        bad[3].speed_mps = 0.0;
        assert_eq!(
            fit_polach(&bad, patch(), TRUTH, Bounds::default()),
            Err(FitError::BadPoint(3))
        );
        let mut b = Bounds::default();
        b.upper[0] = 0.3;
        assert_eq!(
            fit_polach(&pts, patch(), TRUTH, b),
            Err(FitError::InitialOutsideBounds("mu0"))
        );
    }
}

//! Tabulated friction-slip curves μ(Δv), the contact law of seed 000: T = μ(Δv) N, eq. (1),
//! with μ a function of the relative (slip) velocity Δv between wheel and rail.
//!
//! The table is interpolated by a monotone piecewise-cubic Hermite interpolant
//! ([`MonotoneCubic`], Fritsch-Carlson), so the curve is C¹ (the implicit solvers see a continuous slope) and keeps
//! the shape of the data (no overshoot at the peak, the falling branch stays falling). The curve
//! is odd in Δv, zero at Δv = 0 and constant beyond the last point.
//!
//! Seed 000 calibrates the curve to measurements in two ways (its section 5.1), both kept here:
//! a scale factor k = (T_i/N_i)/μ(Δv_i) from one measured point, and a stretch of the argument,
//! μ_mod(Δv) = k μ(c Δv) (c = 1.2 and 2 for its wheelsets 1 and 2).

use crate::interp::MonotoneCubic;
use crate::real::{Cmp, Real};

/// A friction-slip curve from points (Δv [m/s] ≥ 0, μ), interpolated monotonically.
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionCurve {
    table: MonotoneCubic,
    /// Scale factor on μ.
    pub scale: f64,
    /// Stretch of the argument: μ is read at stretch × Δv.
    pub stretch: f64,
}

/// Why a table is not a friction curve.
#[derive(Clone, Debug, PartialEq)]
pub enum CurveError {
    TooFewPoints,
    /// Δv must increase strictly (index of the offending point).
    NotIncreasing(usize),
    StartNotAtZero,
    NegativeFriction(usize),
}

impl std::fmt::Display for CurveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CurveError::TooFewPoints => write!(f, "a friction curve needs at least three points"),
            CurveError::NotIncreasing(i) => write!(f, "point {i}: slip velocities must increase"),
            CurveError::StartNotAtZero => write!(f, "the first point must be (0 m/s, 0)"),
            CurveError::NegativeFriction(i) => {
                write!(f, "point {i}: friction must not be negative")
            }
        }
    }
}

impl FrictionCurve {
    pub fn new(points: &[(f64, f64)]) -> Result<FrictionCurve, CurveError> {
        if points.len() < 3 {
            return Err(CurveError::TooFewPoints);
        }
        if points[0] != (0.0, 0.0) {
            return Err(CurveError::StartNotAtZero);
        }
        if let Some(i) = points.iter().position(|p| p.1 < 0.0) {
            return Err(CurveError::NegativeFriction(i));
        }
        let table = MonotoneCubic::new(points).map_err(CurveError::NotIncreasing)?;
        Ok(FrictionCurve {
            table,
            scale: 1.0,
            stretch: 1.0,
        })
    }

    /// The table as given.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.table.points()
    }

    /// μ_mod(Δv) = scale · μ(stretch · |Δv|), signed with Δv.
    #[inline]
    pub fn mu<S: Real>(&self, slip_velocity: S) -> S {
        let m = self.table.eval(slip_velocity.abs() * self.stretch) * self.scale;
        S::select(Cmp::Lt, slip_velocity, S::zero(), -m, m)
    }

    /// The scale factor that makes the curve pass through a measured point: tractive force T
    /// at wheel load N and slip velocity Δv, k = (T/N)/μ(stretch Δv) (seed 000, section 5.1).
    pub fn calibration_factor(
        &self,
        slip_velocity_mps: f64,
        force_n: f64,
        wheel_load_n: f64,
    ) -> f64 {
        (force_n / wheel_load_n) / self.table.eval(slip_velocity_mps.abs() * self.stretch)
    }

    /// The largest μ of the (scaled) curve and the slip velocity where it occurs.
    pub fn peak(&self) -> (f64, f64) {
        let (dv, m) = self
            .table
            .points()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("at least three points");
        (dv / self.stretch, m * self.scale)
    }

    /// Default dry-rail curve (assumed; see docs/models/contact.md, "Seed 000's curves").
    pub fn seed000_dry() -> FrictionCurve {
        FrictionCurve::new(&SEED000_DRY).expect("valid table")
    }

    /// Default wet-rail curve (assumed; see docs/models/contact.md).
    pub fn seed000_wet() -> FrictionCurve {
        FrictionCurve::new(&SEED000_WET).expect("valid table")
    }
}

/// Dry rail: the points that seed 000's Table 1-2 factors imply when its μ row is read as the
/// measured T/N (0.218 at 0.01 m/s, 0.221 at 0.028 m/s, 0.417 at 0.22 m/s as the mean of the two
/// inconsistent columns), 0.33 at 0.1 m/s between them, the peak placed at 0.3 m/s (assumed),
/// and beyond it Polach's dry falling friction (A = 0.4, B = 0.6 s/m) scaled to the peak.
pub const SEED000_DRY: [(f64, f64); 10] = [
    (0.0, 0.0),
    (0.01, 0.218),
    (0.028, 0.221),
    (0.1, 0.33),
    (0.22, 0.417),
    (0.3, 0.425),
    (1.0, 0.344),
    (2.0, 0.274),
    (5.0, 0.203),
    (10.0, 0.189),
];

/// Wet rail: the dry curve's shape with Polach's wet/dry ratio of μ0 (0.30/0.55) and its wet
/// decay (B = 0.2 s/m) on the falling branch.
pub const SEED000_WET: [(f64, f64); 9] = [
    (0.0, 0.0),
    (0.01, 0.119),
    (0.028, 0.121),
    (0.1, 0.180),
    (0.22, 0.227),
    (0.3, 0.232),
    (1.0, 0.214),
    (2.0, 0.193),
    (10.0, 0.116),
];

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use num_dual::Dual64;

    #[test]
    fn passes_through_its_points_and_is_odd() {
        let c = FrictionCurve::seed000_dry();
        for (dv, mu) in SEED000_DRY {
            assert_relative_eq!(c.mu(dv), mu, epsilon = 1e-14);
            assert_relative_eq!(c.mu(-dv), -mu, epsilon = 1e-14);
        }
        assert_eq!(c.mu(20.0), 0.189);
    }

    #[test]
    fn monotone_between_points_and_c1() {
        let c = FrictionCurve::seed000_dry();
        // No overshoot: between two points the curve stays within their values.
        let pts: Vec<_> = c.points().collect();
        for w in pts.windows(2) {
            let (lo, hi) = (w[0].1.min(w[1].1), w[0].1.max(w[1].1));
            for k in 1..50 {
                let x = w[0].0 + (w[1].0 - w[0].0) * k as f64 / 50.0;
                let m = c.mu(x);
                assert!(m >= lo - 1e-12 && m <= hi + 1e-12, "{x}: {m}");
            }
        }
        // The dual-number slope is continuous across a knot.
        let left = c.mu(Dual64::new(0.22 - 1e-9, 1.0)).eps;
        let right = c.mu(Dual64::new(0.22 + 1e-9, 1.0)).eps;
        assert_relative_eq!(left, right, max_relative = 1e-5);
    }

    #[test]
    fn calibration_reproduces_the_measured_point() {
        let mut c = FrictionCurve::seed000_dry();
        c.stretch = 1.2;
        // Seed 000, Table 1, axle 1: 80 kN at 207.3 kN and 0.01 m/s.
        c.scale = c.calibration_factor(0.01, 80e3, 207.3e3);
        assert_relative_eq!(c.mu(0.01) * 207.3e3, 80e3, max_relative = 1e-12);
        let (dv_peak, _) = c.peak();
        assert_relative_eq!(dv_peak, 0.3 / 1.2, max_relative = 1e-12);
    }

    #[test]
    fn bad_tables_are_rejected() {
        assert_eq!(
            FrictionCurve::new(&[(0.0, 0.0), (0.1, 0.3)]),
            Err(CurveError::TooFewPoints)
        );
        assert_eq!(
            FrictionCurve::new(&[(0.0, 0.0), (0.2, 0.3), (0.1, 0.2)]),
            Err(CurveError::NotIncreasing(2))
        );
        assert_eq!(
            FrictionCurve::new(&[(0.01, 0.1), (0.2, 0.3), (0.3, 0.2)]),
            Err(CurveError::StartNotAtZero)
        );
    }
}

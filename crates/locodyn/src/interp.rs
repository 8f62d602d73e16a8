//! Monotone piecewise-cubic Hermite interpolation (Fritsch-Carlson): C¹, and without overshoot,
//! so a table's peaks and monotone stretches keep their shape. Generic over [`Real`] so that
//! the dual-number Jacobians see the interpolant's slope.

use crate::real::Real;

/// y(x) through the points, constant beyond both ends.
#[derive(Clone, Debug, PartialEq)]
pub struct MonotoneCubic {
    x: Vec<f64>,
    y: Vec<f64>,
    slope: Vec<f64>,
}

impl MonotoneCubic {
    /// Needs at least two points with strictly increasing x; returns the index of the first
    /// point that breaks the order otherwise.
    pub fn new(points: &[(f64, f64)]) -> Result<MonotoneCubic, usize> {
        if points.len() < 2 {
            return Err(points.len());
        }
        for (i, w) in points.windows(2).enumerate() {
            if w[1].0 <= w[0].0 || w[1].0.is_nan() || !w[1].1.is_finite() {
                return Err(i + 1);
            }
        }
        let x: Vec<f64> = points.iter().map(|p| p.0).collect();
        let y: Vec<f64> = points.iter().map(|p| p.1).collect();
        let n = x.len();
        let secant: Vec<f64> = (0..n - 1)
            .map(|i| (y[i + 1] - y[i]) / (x[i + 1] - x[i]))
            .collect();
        let mut slope = vec![0.0; n];
        slope[0] = secant[0];
        // Flat at the last point: the function continues constant beyond the table.
        slope[n - 1] = 0.0;
        for i in 1..n - 1 {
            let (a, b) = (secant[i - 1], secant[i]);
            slope[i] = if a * b <= 0.0 {
                0.0
            } else {
                let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
                let (w1, w2) = (2.0 * h1 + h0, h1 + 2.0 * h0);
                (w1 + w2) / (w1 / a + w2 / b)
            };
        }
        Ok(MonotoneCubic { x, y, slope })
    }

    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.x.iter().copied().zip(self.y.iter().copied())
    }

    /// y at x (constant outside the table).
    #[inline]
    pub fn eval<S: Real>(&self, x: S) -> S {
        let xr = x.re();
        let n = self.x.len();
        if xr <= self.x[0] {
            return S::from(self.y[0]);
        }
        if xr >= self.x[n - 1] {
            return S::from(self.y[n - 1]);
        }
        let i = self.x.partition_point(|&d| d <= xr) - 1;
        let h = self.x[i + 1] - self.x[i];
        let t = (x - self.x[i]) / h;
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = t3 * 2.0 - t2 * 3.0 + 1.0;
        let h10 = t3 - t2 * 2.0 + t;
        let h01 = t3 * -2.0 + t2 * 3.0;
        let h11 = t3 - t2;
        h00 * self.y[i]
            + h10 * (h * self.slope[i])
            + h01 * self.y[i + 1]
            + h11 * (h * self.slope[i + 1])
    }
}

/// Piecewise-linear interpolation through (x_i, y_i) sorted by x, held constant beyond the
/// ends; `points` must not be empty.
pub fn linear(points: &[(f64, f64)], x: f64) -> f64 {
    let n = points.partition_point(|p| p.0 <= x);
    if n == 0 {
        return points[0].1;
    }
    if n == points.len() {
        return points[n - 1].1;
    }
    let ((x0, y0), (x1, y1)) = (points[n - 1], points[n]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

#[cfg(test)]
mod linear_tests {
    #[test]
    fn linear_interpolates_and_holds_the_ends() {
        let p = [(0.0, 10.0), (2.0, 20.0), (4.0, 0.0)];
        assert_eq!(super::linear(&p, -1.0), 10.0);
        assert_eq!(super::linear(&p, 1.0), 15.0);
        assert_eq!(super::linear(&p, 3.0), 10.0);
        assert_eq!(super::linear(&p, 9.0), 0.0);
    }
}

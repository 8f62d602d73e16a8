//! Hertz normal contact of wheel and rail: semi-axes and peak pressure.
//!
//! Relative curvatures (convex positive), no yaw, rail straight in the rolling direction:
//! A = 1/(2 R_w1) in the rolling direction, B = (1/R_w2 + 1/R_r2)/2 laterally, with R_w1 the
//! wheel rolling radius, R_w2 the wheel's transverse profile radius (infinite for a conical
//! tread) and R_r2 the rail head radius. With g = n/m ≤ 1 and e² = 1 − g² the ratio of the
//! larger to the smaller curvature is
//!
//! ```text
//! r = (E(e)/g² − K(e)) / (K(e) − E(e)),    m = (2 E(e)/(π g²))^(1/3),   n = m g
//! c = [3 N (1 − ν²) / (2 E (A + B))]^(1/3),   semi-axes m c (along the smaller curvature), n c
//! p0 = 3 N / (2 π a b)
//! ```
//!
//! (classical Hertz/Timoshenko form; reference §3.1), K and E the complete elliptic integrals of
//! the first and second kind with modulus e, computed by the arithmetic-geometric mean, and g
//! found by bisection. The semi-axes scale with N^(1/3) for a fixed geometry, so
//! [`HertzContact`] solves the geometry once and gives the patch for any wheel load cheaply.

use std::f64::consts::PI;

/// Complete elliptic integrals K(k) and E(k) of modulus k (0 ≤ k < 1), by the AGM.
pub fn elliptic_ke(k: f64) -> (f64, f64) {
    let mut a = 1.0;
    let mut b = (1.0 - k * k).sqrt();
    let mut c = k;
    let mut sum = 0.5 * c * c;
    let mut pow = 0.5;
    for _ in 0..40 {
        if c.abs() < 1e-16 {
            break;
        }
        let an = 0.5 * (a + b);
        let bn = (a * b).sqrt();
        c = 0.5 * (a - b);
        a = an;
        b = bn;
        pow *= 2.0;
        sum += pow * c * c;
    }
    let kk = PI / (2.0 * a);
    (kk, kk * (1.0 - sum))
}

/// The Hertz coefficients m ≥ n for a curvature ratio r = max(A,B)/min(A,B) ≥ 1.
pub fn hertz_coefficients(ratio: f64) -> (f64, f64) {
    assert!(ratio >= 1.0, "curvature ratio below one");
    if ratio - 1.0 < 1e-12 {
        return (1.0, 1.0);
    }
    let ratio_of = |g: f64| {
        let e = (1.0 - g * g).sqrt();
        let (k, ee) = elliptic_ke(e);
        (ee / (g * g) - k) / (k - ee)
    };
    // The ratio falls monotonically from infinity at g -> 0 to 1 at g -> 1: bisect in ln g.
    let (mut lo, mut hi) = ((1e-8f64).ln(), (1.0 - 1e-12f64).ln());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ratio_of(mid.exp()) > ratio {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    let g = (0.5 * (lo + hi)).exp();
    let e = (1.0 - g * g).sqrt();
    let (_, ee) = elliptic_ke(e);
    let m = (2.0 * ee / (PI * g * g)).cbrt();
    (m, m * g)
}

/// Elastic material of wheel and rail (both the same).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub youngs_modulus_pa: f64,
    pub poisson: f64,
}

impl Material {
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson))
    }
}

/// Wheel and rail radii at the contact point \[m\]; `f64::INFINITY` for a straight profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGeometry {
    pub wheel_rolling_radius_m: f64,
    pub wheel_transverse_radius_m: f64,
    pub rail_head_radius_m: f64,
}

impl ContactGeometry {
    /// The relative curvatures (A in the rolling direction, B lateral) [1/m].
    pub fn curvatures(&self) -> (f64, f64) {
        (
            0.5 / self.wheel_rolling_radius_m,
            0.5 * (1.0 / self.wheel_transverse_radius_m + 1.0 / self.rail_head_radius_m),
        )
    }
}

/// The contact patch at one wheel load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Patch {
    /// Semi-axis in the rolling direction \[m\].
    pub a_m: f64,
    /// Lateral semi-axis \[m\].
    pub b_m: f64,
    /// Peak pressure \[Pa\].
    pub peak_pressure_pa: f64,
}

/// Hertz contact of a fixed geometry and material, for any wheel load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzContact {
    /// a and b per N^(1/3) [m/N^(1/3)].
    a_per_cbrt_n: f64,
    b_per_cbrt_n: f64,
    /// The Hertz angle θ with cos θ = |B − A|/(A + B) \[rad\].
    pub theta_rad: f64,
    pub m: f64,
    pub n: f64,
}

/// Why a geometry has no Hertz contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HertzError {
    /// A curvature is not positive: the surfaces do not touch in a point.
    NotConvex { a_per_m: f64, b_per_m: f64 },
}

impl std::fmt::Display for HertzError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HertzError::NotConvex { a_per_m, b_per_m } => write!(
                f,
                "relative curvatures A = {a_per_m} 1/m, B = {b_per_m} 1/m must both be positive for Hertz contact"
            ),
        }
    }
}

impl HertzContact {
    /// From the relative curvatures A (rolling direction) and B (lateral) [1/m].
    pub fn from_curvatures(a: f64, b: f64, material: Material) -> Result<Self, HertzError> {
        if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite()) {
            return Err(HertzError::NotConvex {
                a_per_m: a,
                b_per_m: b,
            });
        }
        let ratio = a.max(b) / a.min(b);
        let (m, n) = hertz_coefficients(ratio);
        let nu = material.poisson;
        let c = (3.0 * (1.0 - nu * nu) / (2.0 * material.youngs_modulus_pa * (a + b))).cbrt();
        // The m-axis lies along the direction of the smaller curvature.
        let (ax, bx) = if a >= b {
            (n * c, m * c)
        } else {
            (m * c, n * c)
        };
        Ok(HertzContact {
            a_per_cbrt_n: ax,
            b_per_cbrt_n: bx,
            theta_rad: ((b - a).abs() / (a + b)).acos(),
            m,
            n,
        })
    }

    pub fn new(geometry: ContactGeometry, material: Material) -> Result<Self, HertzError> {
        let (a, b) = geometry.curvatures();
        Self::from_curvatures(a, b, material)
    }

    /// The patch at wheel load N \[N\] (N ≤ 0: no contact, zero patch).
    #[inline]
    pub fn patch(&self, wheel_load_n: f64) -> Patch {
        if wheel_load_n <= 0.0 {
            return Patch {
                a_m: 0.0,
                b_m: 0.0,
                peak_pressure_pa: 0.0,
            };
        }
        let s = wheel_load_n.cbrt();
        let (a, b) = (self.a_per_cbrt_n * s, self.b_per_cbrt_n * s);
        Patch {
            a_m: a,
            b_m: b,
            peak_pressure_pa: 3.0 * wheel_load_n / (2.0 * PI * a * b),
        }
    }

    /// a/b of the patch (independent of the load).
    pub fn aspect_ratio(&self) -> f64 {
        self.a_per_cbrt_n / self.b_per_cbrt_n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn elliptic_integrals_known_values() {
        let (k, e) = elliptic_ke(0.0);
        assert_relative_eq!(k, PI / 2.0, max_relative = 1e-15);
        assert_relative_eq!(e, PI / 2.0, max_relative = 1e-15);
        // k = sin 45°: K = 1.854074677301372, E = 1.350643881047675 (Abramowitz & Stegun 17.3).
        let (k, e) = elliptic_ke(std::f64::consts::FRAC_1_SQRT_2);
        assert_relative_eq!(k, 1.854_074_677_301_372, max_relative = 1e-14);
        assert_relative_eq!(e, 1.350_643_881_047_675, max_relative = 1e-14);
    }

    /// Reference §3.1 table of m, n against θ.
    #[test]
    fn hertz_coefficients_match_the_classical_table() {
        for (theta_deg, m, n) in [
            (5.0, 11.238, 0.2381),
            (10.0, 6.6115, 0.3110),
            (30.0, 2.7306, 0.4931),
            (45.0, 1.9265, 0.6038),
            (60.0, 1.4858, 0.7171),
            (75.0, 1.2020, 0.8448),
            (90.0, 1.0000, 1.0000),
        ] {
            let c = f64::to_radians(theta_deg).cos();
            let ratio = (1.0 + c) / (1.0 - c);
            let (mm, nn) = hertz_coefficients(ratio);
            // The table prints four decimals (three for m = 11.238): half a unit of the last.
            assert!((mm - m).abs() <= 5.1e-4, "θ = {theta_deg}: m = {mm} vs {m}");
            assert!((nn - n).abs() <= 5.1e-5, "θ = {theta_deg}: n = {nn} vs {n}");
        }
    }

    /// CONTACT's tractcurv case (Eurosprinter): N = 106.7 kN, A = 0.8 /m, B = 0.2814 /m,
    /// G = 82 GPa, ν = 0.28: a = 6.304 mm, b = 12.61 mm, p_max = 640.7 MPa (641.0 from the
    /// closed form), θ = 61.34°, n/m = 0.5.
    #[test]
    fn eurosprinter_case_of_contact() {
        let g = 82e9;
        let nu = 0.28;
        let mat = Material {
            youngs_modulus_pa: 2.0 * g * (1.0 + nu),
            poisson: nu,
        };
        let h = HertzContact::from_curvatures(0.8, 0.2814, mat).unwrap();
        let p = h.patch(106.7e3);
        assert_relative_eq!(p.a_m, 6.304e-3, max_relative = 2e-4);
        assert_relative_eq!(p.b_m, 12.61e-3, max_relative = 2e-4);
        assert_relative_eq!(p.peak_pressure_pa, 641.0e6, max_relative = 1e-3);
        assert_relative_eq!(h.theta_rad.to_degrees(), 61.34, max_relative = 1e-3);
        assert_relative_eq!(h.n / h.m, 0.5, max_relative = 1e-3);
    }

    /// Reference §3.2: E = 210 GPa, ν = 0.3, R_w1 = 0.46 m, conical tread, R_r2 = 0.30 m.
    #[test]
    fn typical_wheel_rail_values() {
        let mat = Material {
            youngs_modulus_pa: 210e9,
            poisson: 0.3,
        };
        let h = HertzContact::new(
            ContactGeometry {
                wheel_rolling_radius_m: 0.46,
                wheel_transverse_radius_m: f64::INFINITY,
                rail_head_radius_m: 0.30,
            },
            mat,
        )
        .unwrap();
        assert_relative_eq!(h.theta_rad.to_degrees(), 77.85, max_relative = 1e-3);
        for (n, a, b, p0) in [
            (50e3, 5.684, 4.276, 982.0),
            (100e3, 7.162, 5.387, 1238.0),
            (162.5e3, 8.420, 6.334, 1455.0),
        ] {
            let p = h.patch(n);
            assert_relative_eq!(p.a_m * 1e3, a, max_relative = 1e-3);
            assert_relative_eq!(p.b_m * 1e3, b, max_relative = 1e-3);
            assert_relative_eq!(p.peak_pressure_pa / 1e6, p0, max_relative = 1e-3);
        }
    }

    #[test]
    fn concave_geometry_is_an_error() {
        let mat = Material {
            youngs_modulus_pa: 210e9,
            poisson: 0.3,
        };
        assert!(HertzContact::from_curvatures(0.8, -0.1, mat).is_err());
    }
}

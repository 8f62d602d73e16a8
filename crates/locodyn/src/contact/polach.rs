//! Polach's creep-force model with falling friction (Polach 2005, Wear 258, 992-1000).
//!
//! ```text
//! μ(w) = μ0 [(1 − A) exp(−B |w|) + A]                     friction at slip velocity w [m/s]
//! ε    = G π a b c11 |s| / (4 Q μ)                       gradient of tangential stress
//! F    = (2 Q μ / π) [k_A ε/(1 + (k_A ε)²) + atan(k_S ε)] creep force, sign of s
//! ```
//!
//! with Q the wheel load, a, b the semi-axes (a in the rolling direction), G the shear modulus,
//! c11 Kalker's coefficient and s = w/v the creep (reference §1.1-1.3). Lateral creep uses the
//! effective coefficient c_jj = sqrt((c11 s_x/s)² + (c22 s_y/s)²) and the resultant is split as
//! F_x = F s_x/s_C, F_y = F s_y/s_C; spin adds Polach's lateral term F_yS (§1.1).
//!
//! Standstill: the creep s = w/v is singular at v = 0. The reference speed
//! v_ref = |v| for |v| ≥ v_r and v_r/2 + v²/(2 v_r) below (C¹, exact above v_r) keeps s = w/v_ref
//! bounded, so the force is bounded and continuous through v = 0 and a locomotive can start.

use std::ops::Mul;

use crate::real::{Cmp, Real};

/// The five parameters of Polach's 2005 model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolachParameters {
    /// Maximum friction coefficient μ0.
    pub mu0: f64,
    /// A = μ∞/μ0, the share of friction left at infinite slip velocity.
    pub a_ratio: f64,
    /// B, the decay of friction with slip velocity [s/m].
    pub b_spm: f64,
    /// k_A, reduction of the initial slope (area of adhesion), k_S ≤ k_A ≤ 1.
    pub k_a: f64,
    /// k_S, reduction in the area of slip.
    pub k_s: f64,
}

impl PolachParameters {
    /// Polach's recommended set for dry rail (reference §1.3; Open Rails' μ0 lines give it).
    pub const DRY: PolachParameters = PolachParameters {
        mu0: 0.55,
        a_ratio: 0.40,
        b_spm: 0.60,
        k_a: 1.00,
        k_s: 0.40,
    };
    /// Polach's recommended set for wet rail (reference §1.3).
    pub const WET: PolachParameters = PolachParameters {
        mu0: 0.30,
        a_ratio: 0.40,
        b_spm: 0.20,
        k_a: 0.30,
        k_s: 0.10,
    };

    /// μ(w) = μ0 [(1 − A) e^(−B|w|) + A].
    #[inline]
    pub fn friction<S: Real>(&self, slip_speed: S) -> S {
        ((slip_speed.abs() * -self.b_spm).exp() * (1.0 - self.a_ratio) + self.a_ratio) * self.mu0
    }
}

/// What the creep force needs of the contact patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchStiffness {
    pub a_m: f64,
    pub b_m: f64,
    pub shear_modulus_pa: f64,
    pub c11: f64,
    pub c22: f64,
    pub c23: f64,
}

impl PatchStiffness {
    /// Kalker's linear longitudinal slope G a b c11 [N per unit creep].
    pub fn linear_slope_n(&self) -> f64 {
        self.shear_modulus_pa * self.a_m * self.b_m * self.c11
    }
}

/// Polach's model for one wheel: parameters, patch and standstill regularisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polach {
    pub params: PolachParameters,
    pub patch: PatchStiffness,
    /// v_r of the reference speed [m/s].
    pub regularisation_speed_mps: f64,
}

/// The regularised reference speed of the creep [m/s]: |v| above v_r, a parabola below.
#[inline]
pub fn reference_speed<S: Real>(speed: S, v_r: f64) -> S {
    let v = speed.abs();
    // Lazy, so that f64 takes the parabola's division only below v_r.
    S::select_with(
        Cmp::Ge,
        v,
        S::from(v_r),
        || v,
        || v * v / (2.0 * v_r) + 0.5 * v_r,
    )
}

/// The argument of the maximum of a unimodal f on [lo, hi] by golden-section search, to 1e-12.
pub(crate) fn golden_max(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let r = 0.5 * (5.0f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        if f1 < f2 {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + r * (hi - lo);
            f2 = f(x2);
        } else {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - r * (hi - lo);
            f1 = f(x1);
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The normalised Polach force F/(Q μ) for ε ≥ 0.
#[inline]
fn shape<S: Real>(eps: S, k_a: f64, k_s: f64) -> S {
    let ka = eps * k_a;
    (ka / (ka * ka + 1.0) + (eps * k_s).atan()) * (2.0 / std::f64::consts::PI)
}

impl Polach {
    /// Longitudinal creep force \[N\] at wheel load Q \[N\], slip velocity w = ω r − v [m/s] and
    /// speed v [m/s]; `mu_scale` multiplies μ0 (rail condition). Positive with w.
    #[inline]
    pub fn longitudinal<S: Real + Mul<M, Output = S>, M: Copy>(
        &self,
        wheel_load_n: S,
        slip_velocity: S,
        speed: S,
        mu_scale: M,
    ) -> S {
        if wheel_load_n.is_le(S::zero()) {
            return S::zero();
        }
        let v_ref = reference_speed(speed, self.regularisation_speed_mps);
        let mu = self.params.friction(slip_velocity) * mu_scale;
        let p = &self.patch;
        // ε with the creep |w|/v_ref in it: one division.
        let eps = slip_velocity.abs()
            * (p.shear_modulus_pa * std::f64::consts::PI * p.a_m * p.b_m * p.c11 / 4.0)
            / (v_ref * wheel_load_n * mu);
        let f = shape(eps, self.params.k_a, self.params.k_s) * wheel_load_n * mu;
        S::select(Cmp::Lt, slip_velocity, S::zero(), -f, f)
    }

    /// The creep forces in rolling direction and laterally \[N\] with a lateral slip velocity w_y
    /// beside the longitudinal w_x (no spin): creeps s = w/v_ref, the combined creep s_c = |s| with
    /// c_jj = sqrt((c11 s_x/s_c)² + (c22 s_y/s_c)²) in ε, μ at the resultant slip velocity
    /// |w| = sqrt(w_x² + w_y²) (seed 000 eq. 5), and the resultant split as F s_x/s_c
    /// and F s_y/s_c (reference §1.1-1.2, [`Polach::combined`] without spin). Exactly
    /// ([`Polach::longitudinal`], 0) at w_y = 0.
    #[inline]
    pub fn rolling_direction<S: Real + Mul<M, Output = S>, M: Copy>(
        &self,
        wheel_load_n: S,
        slip_x: S,
        slip_y: S,
        speed: S,
        mu_scale: M,
    ) -> (S, S) {
        if slip_y.is_eq(S::zero()) {
            return (
                self.longitudinal(wheel_load_n, slip_x, speed, mu_scale),
                S::zero(),
            );
        }
        if wheel_load_n.is_le(S::zero()) {
            return (S::zero(), S::zero());
        }
        let v_ref = reference_speed(speed, self.regularisation_speed_mps);
        let w = (slip_x * slip_x + slip_y * slip_y).sqrt();
        let mu = self.params.friction(w) * mu_scale;
        let p = &self.patch;
        let (cos_x, cos_y) = (slip_x / w, slip_y / w);
        let cjj = ((cos_x * p.c11).powi(2) + (cos_y * p.c22).powi(2)).sqrt();
        let eps = w * cjj * (p.shear_modulus_pa * std::f64::consts::PI * p.a_m * p.b_m / 4.0)
            / (v_ref * wheel_load_n * mu);
        let f = shape(eps, self.params.k_a, self.params.k_s) * wheel_load_n * mu;
        (f * cos_x, f * cos_y)
    }

    /// Longitudinal and lateral creep forces \[N\] for creeps s_x, s_y, spin ψ [1/m] and the
    /// absolute slip velocity w [m/s] at which μ is taken (reference §1.1, §1.2).
    pub fn combined(
        &self,
        wheel_load_n: f64,
        sx: f64,
        sy: f64,
        spin: f64,
        slip_speed: f64,
        mu_scale: f64,
    ) -> (f64, f64) {
        let q = wheel_load_n;
        if q <= 0.0 {
            return (0.0, 0.0);
        }
        let p = &self.patch;
        let mu = self.params.friction(slip_speed) * mu_scale;
        let syc = if (sy + spin * p.a_m).abs() > sy.abs() {
            sy + spin * p.a_m
        } else {
            sy
        };
        let sc = (sx * sx + syc * syc).sqrt();
        let s = (sx * sx + sy * sy).sqrt();
        if sc == 0.0 {
            return (0.0, 0.0);
        }
        let cjj = if s > 0.0 {
            ((p.c11 * sx / s).powi(2) + (p.c22 * sy / s).powi(2)).sqrt()
        } else {
            p.c22
        };
        let eps =
            0.25 * p.shear_modulus_pa * std::f64::consts::PI * p.a_m * p.b_m * cjj * sc / (q * mu);
        let f = shape(eps, self.params.k_a, self.params.k_s) * q * mu;
        let fx = f * sx / sc;
        let mut fy = f * sy / sc;
        if spin != 0.0 {
            let ks = 1.0 + 6.3 * (1.0 - (-p.a_m / p.b_m).exp());
            let eps_m =
                8.0 / 3.0 * p.shear_modulus_pa * p.b_m * (p.a_m * p.b_m).sqrt() * p.c23 * syc.abs()
                    / (ks * q * mu);
            let delta = (eps_m * eps_m - 1.0) / (eps_m * eps_m + 1.0);
            let km = eps_m.abs() * (delta.powi(3) / 3.0 - delta * delta / 2.0 + 1.0 / 6.0)
                - (1.0 - delta * delta).powi(3).sqrt() / 3.0;
            fy += -9.0 / 16.0 * p.a_m * q * mu * ks * km * spin / sc;
        }
        (fx, fy)
    }

    /// The creep at the maximum of F(s) at speed v, and F_max/Q, by golden-section search in
    /// ln s over [1e-6, 1] (the maximum of Polach's curve is single and flat).
    pub fn peak(&self, wheel_load_n: f64, speed_mps: f64) -> (f64, f64) {
        let f = |ln_s: f64| {
            let s = ln_s.exp();
            self.longitudinal(wheel_load_n, s * speed_mps, speed_mps, 1.0) / wheel_load_n
        };
        let x = golden_max(f, (1e-6f64).ln(), 0.0);
        (x.exp(), f(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The Eurosprinter contact of CONTACT's tractcurv example (reference §1.4-1.5).
    fn eurosprinter(params: PolachParameters) -> Polach {
        Polach {
            params,
            patch: PatchStiffness {
                a_m: 6.304e-3,
                b_m: 12.61e-3,
                shear_modulus_pa: 82e9,
                c11: 3.7335,
                c22: 3.0256,
                c23: 0.9435,
            },
            regularisation_speed_mps: 0.1,
        }
    }

    const Q: f64 = 106.7e3;

    #[test]
    fn linear_slope_and_constant_friction_table() {
        let p = eurosprinter(PolachParameters {
            mu0: 0.33,
            a_ratio: 1.0,
            b_spm: 0.0,
            k_a: 1.0,
            k_s: 1.0,
        });
        assert_relative_eq!(p.patch.linear_slope_n(), 24.34e6, max_relative = 1e-3);
        let v = 10.0;
        for (s, want) in [
            (1e-5, 0.00691),
            (4e-4, 0.2681),
            (8e-4, 0.4934),
            (1.2e-3, 0.6587),
            (1.6e-3, 0.7705),
            (2.0e-3, 0.8434),
            (2.4e-3, 0.8907),
            (3.2e-3, 0.9427),
            (4.0e-3, 0.9671),
        ] {
            let f = p.longitudinal(Q, s * v, v, 1.0) / (0.33 * Q);
            assert!(
                (f - want).abs() < 6e-5 + 1e-3 * want,
                "s = {s}: {f} vs {want}"
            );
        }
    }

    /// Reference §1.5, dry and wet sets at 36 and 100 km/h, f = Fx/Q.
    #[test]
    fn dry_and_wet_sets_reproduce_the_reference_table() {
        let creeps = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2];
        type Case = (f64, PolachParameters, [f64; 8], (f64, f64));
        let cases: [Case; 4] = [
            (
                36.0,
                PolachParameters::DRY,
                [
                    0.1484, 0.2487, 0.3535, 0.4074, 0.4463, 0.4416, 0.3925, 0.3167,
                ],
                (0.4530, 0.02980),
            ),
            (
                36.0,
                PolachParameters::WET,
                [
                    0.0445, 0.0833, 0.1498, 0.1824, 0.2124, 0.2465, 0.2506, 0.2338,
                ],
                (0.2516, 0.08075),
            ),
            (
                100.0,
                PolachParameters::DRY,
                [
                    0.1483, 0.2474, 0.3453, 0.3881, 0.4033, 0.3494, 0.2781, 0.2303,
                ],
                (0.4040, 0.01783),
            ),
            (
                100.0,
                PolachParameters::WET,
                [
                    0.0445, 0.0832, 0.1489, 0.1794, 0.2058, 0.2263, 0.2115, 0.1755,
                ],
                (0.2263, 0.04894),
            ),
        ];
        for (kmh, params, table, (fmax, smax)) in cases {
            let p = eurosprinter(params);
            let v = kmh / 3.6;
            for (s, want) in creeps.iter().zip(table) {
                let f = p.longitudinal(Q, s * v, v, 1.0) / Q;
                assert!(
                    (f - want).abs() < 1.5e-4,
                    "{kmh} km/h s = {s}: {f} vs {want}"
                );
            }
            let (s_peak, f_peak) = p.peak(Q, v);
            assert!((f_peak - fmax).abs() < 1e-4, "{kmh}: {f_peak} vs {fmax}");
            assert!((s_peak - smax).abs() < 1e-4, "{kmh}: {s_peak} vs {smax}");
        }
    }

    #[test]
    fn force_is_odd_bounded_and_continuous_through_standstill() {
        let p = eurosprinter(PolachParameters::DRY);
        for w in [-1.0, -0.01, 0.0, 0.01, 1.0] {
            for v in [-0.2, -0.05, 0.0, 0.05, 0.2] {
                let f = p.longitudinal(Q, w, v, 1.0);
                assert!(f.is_finite() && f.abs() <= 0.55 * Q * 1.001);
                assert_relative_eq!(p.longitudinal(Q, -w, v, 1.0), -f, epsilon = 1e-9);
            }
        }
        // Continuous in v across the regularisation speed and at v = 0.
        let w = 0.005;
        let below = p.longitudinal(Q, w, 0.1 - 1e-9, 1.0);
        let above = p.longitudinal(Q, w, 0.1 + 1e-9, 1.0);
        assert_relative_eq!(below, above, max_relative = 1e-6);
        assert!(p.longitudinal(Q, w, 0.0, 1.0) > 0.0);
    }

    /// Small pure spin: Polach's spin term tends to Kalker's linear G c³ C23 ψ, c = sqrt(ab)
    /// (K_M → −(2/3)|ε_M| for small ε_M, reference §1.1 and §2.1).
    #[test]
    fn small_spin_tends_to_kalkers_linear_theory() {
        let p = eurosprinter(PolachParameters::DRY);
        let psi = 1e-5;
        let (fx, fy) = p.combined(Q, 0.0, 0.0, psi, 1e-6, 1.0);
        let c3 = (p.patch.a_m * p.patch.b_m).powf(1.5);
        let linear = p.patch.shear_modulus_pa * c3 * p.patch.c23 * psi;
        assert_eq!(fx, 0.0);
        assert_relative_eq!(fy, linear, max_relative = 1e-3);
        // Without spin the spin term vanishes and the lateral force is odd in the creep.
        let (_, a) = p.combined(Q, 0.0, 2e-4, 0.0, 0.01, 1.0);
        let (_, b) = p.combined(Q, 0.0, -2e-4, 0.0, 0.01, 1.0);
        assert_relative_eq!(a, -b, max_relative = 1e-12);
    }

    #[test]
    fn combined_reduces_to_longitudinal_without_lateral_creep() {
        let p = eurosprinter(PolachParameters::DRY);
        let v = 20.0;
        let s = 0.004;
        let (fx, fy) = p.combined(Q, s, 0.0, 0.0, s * v, 1.0);
        assert_relative_eq!(fx, p.longitudinal(Q, s * v, v, 1.0), max_relative = 1e-12);
        assert_eq!(fy, 0.0);
        // Pure lateral creep uses c22.
        let (fx, fy) = p.combined(Q, 0.0, 1e-5, 0.0, 1e-5 * v, 1.0);
        assert_eq!(fx, 0.0);
        let slope = p.patch.shear_modulus_pa * p.patch.a_m * p.patch.b_m * p.patch.c22;
        // Small creep: F -> G a b c22 s (k_A + k_S)/2, the reduced Kalker slope.
        assert_relative_eq!(fy, slope * 1e-5 * (1.0 + 0.4) / 2.0, max_relative = 1e-3);
    }

    /// Seed 000 eq. 6 with Polach's law: w_y = 0 gives `longitudinal` exactly; with w_y the
    /// forces equal `combined` without spin at the same creeps and resultant slip velocity.
    #[test]
    fn rolling_direction_reduces_and_agrees_with_combined() {
        let p = Polach {
            params: PolachParameters::DRY,
            patch: PatchStiffness {
                a_m: 6e-3,
                b_m: 6e-3,
                shear_modulus_pa: 8e10,
                c11: 4.12,
                c22: 3.67,
                c23: 1.47,
            },
            regularisation_speed_mps: 0.5,
        };
        let (q, v) = (100e3, 10.0);
        for wx in [-0.3, -0.01, 0.0, 0.02, 0.5] {
            let (fx, fy) = p.rolling_direction(q, wx, 0.0, v, 0.8);
            assert_eq!(fx, p.longitudinal(q, wx, v, 0.8));
            assert_eq!(fy, 0.0);
            let wy = 0.05;
            let (fx, fy) = p.rolling_direction(q, wx, wy, v, 0.8);
            let w: f64 = (wx * wx + wy * wy).sqrt();
            let (cx, cy) = p.combined(q, wx / v, wy / v, 0.0, w, 0.8);
            assert_relative_eq!(fx, cx, max_relative = 1e-12, epsilon = 1e-9);
            assert_relative_eq!(fy, cy, max_relative = 1e-12);
            // The resultant is limited by μ(|w|) Q and the rolling-direction part by less.
            assert!(fx.abs() <= p.longitudinal(q, w, v, 0.8) + 1e-9);
        }
    }
}

//! The vertical wheel-track model for the dynamic wheel load (seed 001, Table 3), and the
//! track's vertical irregularity under each wheel.
//!
//! Per wheel, three masses in deviations from the static equilibrium (upwards positive): the
//! share m_s of bogie and car body the wheel carries, on the primary suspension (k_p, c_p) over
//! the wheel's unsprung mass m_w, and the rail's effective mass m_r on its support (k_r, c_r);
//! between wheel and rail the linearised Hertz contact (k_H, c_H) over the rail-top
//! irregularity η(x). The sprung share lets the vehicle follow long waves, as it does (a frame
//! fixed in space would load the primary spring with k_p η at wavelengths of tens of metres):
//!
//! ```text
//! δ = u_r + η − u_w,   ΔN = max(k_H δ + c_H δ̇, −N_0)        (the contact lifts off at N = 0)
//! P = k_p (u_w − u_s) + c_p (u̇_w − u̇_s)
//! m_s ü_s = P,   m_w ü_w = ΔN − P,   m_r ü_r = −ΔN − k_r u_r − c_r u̇_r
//! N = N_0 + ΔN,   η̇ = η'(x) v
//! ```
//!
//! Gravity and the static preloads cancel in deviation coordinates. Energy: the masses and the
//! two suspensions store ½ m u̇² + ½ k u² (the primary over its deflection u_w − u_s); the profile does the work ∫ ΔN η̇ dt; the contact
//! element takes up ∫ ΔN δ̇ dt (its elastic energy and its damping, as a coupler does) and the
//! suspensions dissipate c u̇².

use crate::real::{max, Real};

/// Parameters of the vertical model of one wheel.
#[derive(Clone, Debug, PartialEq)]
pub struct VerticalTrack {
    /// The share of bogie and car body on the wheel's primary suspension.
    pub sprung_mass_kg: f64,
    pub unsprung_mass_kg: f64,
    pub primary_stiffness_npm: f64,
    pub primary_damping_nspm: f64,
    pub rail_mass_kg: f64,
    pub rail_stiffness_npm: f64,
    pub rail_damping_nspm: f64,
    pub contact_stiffness_npm: f64,
    pub contact_damping_nspm: f64,
}

/// The vertical model's outputs at one instant.
#[derive(Clone, Copy, Debug)]
pub struct VerticalOutput<S> {
    /// ΔN, the dynamic part of the wheel load \[N\].
    pub dynamic_load_n: S,
    /// ΔN η̇ \[W\].
    pub track_input_w: S,
    /// ΔN δ̇ + c_p (u̇_w − u̇_s)² + c_r u̇_r² \[W\].
    pub absorbed_w: S,
}

impl VerticalTrack {
    pub const STATES: [&'static str; 6] = [
        "wheel_lift_m",
        "wheel_lift_rate_mps",
        "rail_lift_m",
        "rail_lift_rate_mps",
        "sprung_lift_m",
        "sprung_lift_rate_mps",
    ];

    /// ΔN and δ̇ at states x = (u_w, u̇_w, u_r, u̇_r, u_s, u̇_s) with profile η and rate η̇.
    #[inline]
    pub fn dynamic_load<S: Real>(&self, x: &[S], eta: S, eta_rate: S, static_load_n: S) -> (S, S) {
        let delta = x[2] + eta - x[0];
        let delta_rate = x[3] + eta_rate - x[1];
        let dn = delta * self.contact_stiffness_npm + delta_rate * self.contact_damping_nspm;
        (max(dn, -static_load_n), delta_rate)
    }

    /// The derivatives of x and the powers.
    #[inline]
    pub fn rhs<S: Real>(
        &self,
        x: &[S],
        eta: S,
        eta_rate: S,
        static_load_n: S,
        dx: &mut [S],
    ) -> VerticalOutput<S> {
        let (dn, delta_rate) = self.dynamic_load(x, eta, eta_rate, static_load_n);
        let primary_rate = x[1] - x[5];
        let primary =
            (x[0] - x[4]) * self.primary_stiffness_npm + primary_rate * self.primary_damping_nspm;
        dx[0] = x[1];
        dx[1] = (dn - primary) / self.unsprung_mass_kg;
        dx[2] = x[3];
        dx[3] = (-dn - x[2] * self.rail_stiffness_npm - x[3] * self.rail_damping_nspm)
            / self.rail_mass_kg;
        dx[4] = x[5];
        dx[5] = primary / self.sprung_mass_kg;
        VerticalOutput {
            dynamic_load_n: dn,
            track_input_w: dn * eta_rate,
            absorbed_w: dn * delta_rate
                + primary_rate * primary_rate * self.primary_damping_nspm
                + x[3] * x[3] * self.rail_damping_nspm,
        }
    }

    /// Energy stored in the masses and the two suspensions \[J\].
    pub fn stored_energy(&self, x: &[f64]) -> f64 {
        0.5 * (self.unsprung_mass_kg * x[1] * x[1]
            + self.primary_stiffness_npm * (x[0] - x[4]).powi(2)
            + self.rail_mass_kg * x[3] * x[3]
            + self.rail_stiffness_npm * x[2] * x[2]
            + self.sprung_mass_kg * x[5] * x[5])
    }
}

/// Which rail a wheel runs on, for the irregularity under it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RailSide {
    Left,
    Right,
    /// The mean vertical profile of both rails.
    Centre,
}

impl RailSide {
    /// Whether a wheel on this side runs on the outer rail of a curve of signed curvature κ
    /// (positive to the right: the left rail is outer); None for a centre wheel, which stands
    /// for both, or on straight track.
    #[inline]
    pub fn outer(self, curvature: f64) -> Option<bool> {
        if curvature == 0.0 {
            return None;
        }
        match self {
            RailSide::Left => Some(curvature > 0.0),
            RailSide::Right => Some(curvature < 0.0),
            RailSide::Centre => None,
        }
    }
}

/// The vertical irregularity of both rails along the line, sampled at a fixed spacing from
/// `start_m`: left rail η_v + η_c/2, right rail η_v − η_c/2 (vertical profile η_v, cross level
/// η_c); zero outside the record. Interpolated by cubic Hermite segments with central-difference
/// slopes (Catmull-Rom), so η' is continuous and η̇ = η'(x) v has no steps.
#[derive(Clone, Debug, PartialEq)]
pub struct RailProfile {
    pub start_m: f64,
    pub spacing_m: f64,
    pub vertical_m: Vec<f64>,
    pub cross_level_m: Vec<f64>,
}

impl RailProfile {
    fn sample(&self, i: usize, side: RailSide) -> f64 {
        let (v, c) = (self.vertical_m[i], self.cross_level_m[i]);
        match side {
            RailSide::Left => v + 0.5 * c,
            RailSide::Right => v - 0.5 * c,
            RailSide::Centre => v,
        }
    }

    fn slope(&self, i: usize, side: RailSide) -> f64 {
        let n = self.vertical_m.len();
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        (self.sample(b, side) - self.sample(a, side)) / ((b - a) as f64 * self.spacing_m)
    }

    /// η and dη/dx at x.
    #[inline]
    pub fn eval<S: Real>(&self, x: S, side: RailSide) -> (S, S) {
        let n = self.vertical_m.len();
        let u = (x.re() - self.start_m) / self.spacing_m;
        if n < 2 || u < 0.0 || u >= (n - 1) as f64 {
            return (S::zero(), S::zero());
        }
        let i = u as usize;
        let h = self.spacing_m;
        let t = (x - (self.start_m + i as f64 * h)) / h;
        let (y0, y1) = (self.sample(i, side), self.sample(i + 1, side));
        let (m0, m1) = (self.slope(i, side) * h, self.slope(i + 1, side) * h);
        let t2 = t * t;
        let t3 = t2 * t;
        let value = (t3 * 2.0 - t2 * 3.0 + 1.0) * y0
            + (t3 - t2 * 2.0 + t) * m0
            + (t3 * -2.0 + t2 * 3.0) * y1
            + (t3 - t2) * m1;
        let d = ((t2 * 6.0 - t * 6.0) * y0
            + (t2 * 3.0 - t * 4.0 + 1.0) * m0
            + (t2 * -6.0 + t * 6.0) * y1
            + (t2 * 3.0 - t * 2.0) * m1)
            / h;
        (value, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table3() -> VerticalTrack {
        VerticalTrack {
            sprung_mass_kg: 8000.0,
            unsprung_mass_kg: 975.0,
            primary_stiffness_npm: 1.88e6,
            primary_damping_nspm: 30e3,
            rail_mass_kg: 60.0 * 0.6,
            rail_stiffness_npm: 5e7,
            rail_damping_nspm: 0.2e6,
            contact_stiffness_npm: 1e9,
            contact_damping_nspm: 1e4,
        }
    }

    #[test]
    fn profile_interpolates_samples_and_its_slope_is_the_derivative() {
        let p = RailProfile {
            start_m: 10.0,
            spacing_m: 0.25,
            vertical_m: (0..40).map(|i| (i as f64 * 0.3).sin() * 1e-3).collect(),
            cross_level_m: (0..40).map(|i| (i as f64 * 0.2).cos() * 1e-3).collect(),
        };
        let (v, _) = p.eval(10.0 + 5.0 * 0.25, RailSide::Left);
        assert!((v - p.sample(5, RailSide::Left)).abs() < 1e-15);
        for &x in &[11.13, 12.6, 14.01] {
            let h = 1e-6;
            let fd =
                (p.eval(x + h, RailSide::Right).0 - p.eval(x - h, RailSide::Right).0) / (2.0 * h);
            let (_, d) = p.eval(x, RailSide::Right);
            assert!((fd - d).abs() < 1e-6 * d.abs().max(1e-4), "{fd} vs {d}");
        }
        assert_eq!(p.eval(9.0, RailSide::Centre), (0.0, 0.0));
    }

    /// At rest on a constant rail-top offset η the sprung share has risen with the wheel, the
    /// primary spring carries nothing more and the contact nothing more: ΔN = 0 with u_w = u_s = η,
    /// u_r = 0.
    #[test]
    fn a_constant_offset_lifts_the_vehicle_without_load() {
        let m = table3();
        let eta = 1e-3;
        let x = [eta, 0.0, 0.0, 0.0, eta, 0.0];
        let mut dx = [0.0; 6];
        let out = m.rhs(&x, eta, 0.0, 1e5, &mut dx);
        assert_eq!(out.dynamic_load_n, 0.0);
        assert!(dx.iter().all(|d| d.abs() < 1e-12), "{dx:?}");
    }

    #[test]
    fn the_contact_lifts_off_at_zero_load() {
        let m = table3();
        let (dn, _) = m.dynamic_load(&[0.01, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0, 0.0, 1e5);
        assert_eq!(dn, -1e5);
    }
}

//! A torque-source motor: the torque follows the command through a first-order lag and a rate
//! limit, inside the traction envelope, with an efficiency so that the ledger sees the
//! electrical input.
//!
//! ```text
//! T_lim(ω) = T_max                      |ω| ≤ ω_b = P_max/T_max     (constant torque)
//!          = P_max/|ω|                  ω_b < |ω| ≤ ω_c             (constant power)
//!          = P_max ω_c/ω²               ω_c < |ω| ≤ ω_max           (high-speed limit)
//!          = 0                          |ω| > ω_max
//! dT/dt = clamp((clamp(T_cmd, −T_lim, T_lim) − T)/τ, −Ṫ_max, Ṫ_max)
//! P_el = T ω/η (motoring),  T ω η (braking);  loss = P_el − T ω ≥ 0
//! ```

use crate::real::{max, min, Real};

/// The torque-speed envelope of a traction motor at its shaft.
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueEnvelope {
    pub max_torque_nm: f64,
    /// Infinite: no constant-power region.
    pub max_power_w: f64,
    /// Start of the 1/ω² region; infinite: none.
    pub critical_speed_radps: f64,
    /// Above it the motor gives no torque; infinite: no limit.
    pub max_speed_radps: f64,
}

impl TorqueEnvelope {
    /// The largest torque magnitude at shaft speed ω [N m].
    #[inline]
    pub fn limit<S: Real>(&self, omega: S) -> S {
        let w = omega.abs();
        if w.re() > self.max_speed_radps {
            return S::zero();
        }
        let mut t = S::from(self.max_torque_nm);
        if self.max_power_w.is_finite() && w.re() * self.max_torque_nm > self.max_power_w {
            t = S::from(self.max_power_w) / w;
        }
        if w.re() > self.critical_speed_radps {
            t = min(
                t,
                S::from(self.max_power_w * self.critical_speed_radps) / (w * w),
            );
        }
        t
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct TorqueSource {
    pub response_time_s: f64,
    /// Infinite: no rate limit.
    pub rate_limit_nmps: f64,
    pub envelope: TorqueEnvelope,
    /// Motor and converter efficiency, (0, 1].
    pub efficiency: f64,
}

impl TorqueSource {
    /// dT/dt at torque state T, shaft speed ω and command.
    #[inline]
    pub fn torque_rate<S: Real>(&self, torque: S, omega: S, command_nm: S) -> S {
        let limit = self.envelope.limit(omega);
        let target = max(min(command_nm, limit), -limit);
        let rate = (target - torque) / self.response_time_s;
        if self.rate_limit_nmps.is_finite() {
            max(
                min(rate, S::from(self.rate_limit_nmps)),
                S::from(-self.rate_limit_nmps),
            )
        } else {
            rate
        }
    }

    /// Electrical input power for mechanical power T ω \[W\].
    #[inline]
    pub fn electrical_power<S: Real>(&self, mechanical_w: S) -> S {
        if mechanical_w.re() >= 0.0 {
            mechanical_w / self.efficiency
        } else {
            mechanical_w * self.efficiency
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn envelope() -> TorqueEnvelope {
        TorqueEnvelope {
            max_torque_nm: 6000.0,
            max_power_w: 1.2e6,
            critical_speed_radps: 400.0,
            max_speed_radps: 600.0,
        }
    }

    #[test]
    fn envelope_has_its_three_regions_and_is_continuous() {
        let e = envelope();
        assert_eq!(e.limit(100.0), 6000.0);
        assert_eq!(e.limit(-150.0), 6000.0);
        assert!((e.limit(300.0) - 4000.0).abs() < 1e-9);
        assert!((e.limit(500.0) - 1.2e6 * 400.0 / 250000.0).abs() < 1e-9);
        assert_eq!(e.limit(601.0), 0.0);
        for &w in &[200.0, 400.0] {
            let (a, b) = (e.limit(w - 1e-9), e.limit(w + 1e-9));
            assert!((a - b).abs() < 1e-4, "kink at {w}: {a} vs {b}");
        }
    }

    #[test]
    fn lag_and_rate_limit() {
        let m = TorqueSource {
            response_time_s: 0.05,
            rate_limit_nmps: 20000.0,
            envelope: envelope(),
            efficiency: 0.9,
        };
        // Small error: first-order lag; large error: the rate limit; the command is cut to
        // the envelope first.
        assert!((m.torque_rate(1000.0, 100.0, 1500.0) - 10000.0).abs() < 1e-9);
        assert_eq!(m.torque_rate(0.0, 100.0, 5000.0), 20000.0);
        assert_eq!(m.torque_rate(4000.0, 300.0, 9000.0), 0.0);
        assert_eq!(m.torque_rate(0.0, 100.0, -9000.0), -20000.0);
        assert!((m.electrical_power(9000.0) - 10000.0).abs() < 1e-9);
        assert!((m.electrical_power(-10000.0) + 9000.0).abs() < 1e-9);
    }
}

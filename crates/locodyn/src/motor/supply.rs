//! The DC links the inverters draw from.
//!
//! * [`Supply::Dc`]: a stiff DC link at the catenary voltage (3 kV for the EU11, seed 001).
//! * [`Supply::Ac`]: an AC line (15 kV 16.7 Hz, seed 000) through the main transformer and a
//!   four-quadrant converter (4QC) at unity power factor to a DC-link capacitor, as an average
//!   model (the 2f power pulsation of single-phase supply is averaged out):
//!
//! ```text
//! P_line = ½ Û₂ Î₂            (secondary voltage and current amplitudes, in phase)
//! P_T    = ½ R_T Î₂²          (transformer winding loss, referred to the secondary)
//! P_dc   = η (P_line − P_T)   motoring, (P_line − P_T)/η braking
//! C U_dc dU_dc/dt = P_dc − P_load
//! i_dc* = P_load/U_dc + C (2ζω_b e + ω_b² ∫e),   e = U_dc* − U_dc,  ζ = 1/√2
//! Î₂* = 2 U_dc i_dc*/(η Û₂), |Î₂*| ≤ Î₂,max,   dÎ₂/dt = (Î₂* − Î₂)/τ
//! ```
//! With the feed-forward of the load the voltage error obeys ë + 2ζω_b ė + ω_b² e = 0 while the
//! current is inside its limit and the current loop is fast against ω_b.

use crate::real::{max, min, Real};

#[derive(Clone, Debug, PartialEq)]
pub struct AcSupply {
    /// Line voltage, RMS \[V\] (15 kV).
    pub line_voltage_v: f64,
    pub line_frequency_hz: f64,
    /// Transformer secondary voltage, RMS \[V\], at the 4QC.
    pub secondary_voltage_v: f64,
    /// Winding resistance referred to the secondary \[Ω\].
    pub winding_resistance_ohm: f64,
    pub converter_efficiency: f64,
    pub capacitance_f: f64,
    pub dc_voltage_v: f64,
    pub voltage_bandwidth_hz: f64,
    /// Secondary current limit, RMS \[A\].
    pub max_current_a: f64,
    pub current_time_constant_s: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Supply {
    Dc { voltage_v: f64 },
    Ac(AcSupply),
}

/// Powers of a supply at one instant \[W\].
#[derive(Clone, Copy, Debug)]
pub struct SupplyPowers<S> {
    /// Drawn from the line or catenary.
    pub line_w: S,
    /// Lost in transformer and converter.
    pub loss_w: S,
}

impl Supply {
    pub fn state_names(&self) -> &'static [&'static str] {
        match self {
            Supply::Dc { .. } => &[],
            Supply::Ac(_) => &["dc_voltage_v", "voltage_integral_vs", "secondary_current_a"],
        }
    }

    pub fn state_count(&self) -> usize {
        self.state_names().len()
    }

    pub fn nominal(&self, k: usize) -> f64 {
        match self {
            Supply::Dc { voltage_v } => *voltage_v,
            Supply::Ac(a) => [a.dc_voltage_v, 1e-2 * a.dc_voltage_v, a.max_current_a][k],
        }
    }

    /// The DC-link voltage at the states x.
    #[inline]
    pub fn dc_voltage<S: Real>(&self, x: &[S]) -> S {
        match self {
            Supply::Dc { voltage_v } => S::from(*voltage_v),
            Supply::Ac(_) => x[0],
        }
    }

    /// The state derivatives for the inverters' load `load_w`, and the powers.
    #[inline]
    pub fn evaluate<S: Real>(&self, x: &[S], load_w: S, dx: &mut [S]) -> SupplyPowers<S> {
        match self {
            Supply::Dc { .. } => SupplyPowers {
                line_w: load_w,
                loss_w: S::zero(),
            },
            Supply::Ac(a) => {
                let (u_dc, integral, i2) = (x[0], x[1], x[2]);
                let u2 = a.secondary_voltage_v * std::f64::consts::SQRT_2;
                let i2_max = a.max_current_a * std::f64::consts::SQRT_2;
                let wb = 2.0 * std::f64::consts::PI * a.voltage_bandwidth_hz;
                let e = S::from(a.dc_voltage_v) - u_dc;
                let i_dc = load_w / u_dc
                    + (e * (std::f64::consts::SQRT_2 * wb) + integral * (wb * wb))
                        * a.capacitance_f;
                let i2_ref = max(
                    min(
                        u_dc * i_dc * (2.0 / (a.converter_efficiency * u2)),
                        S::from(i2_max),
                    ),
                    S::from(-i2_max),
                );
                let line = i2 * (0.5 * u2);
                let winding = i2 * i2 * (0.5 * a.winding_resistance_ohm);
                let ac = line - winding;
                let p_dc = if ac.re() >= 0.0 {
                    ac * a.converter_efficiency
                } else {
                    ac / a.converter_efficiency
                };
                dx[0] = (p_dc - load_w) / (u_dc * a.capacitance_f);
                dx[1] = e;
                dx[2] = (i2_ref - i2) / a.current_time_constant_s;
                SupplyPowers {
                    line_w: line,
                    loss_w: line - p_dc,
                }
            }
        }
    }

    /// Energy stored in the DC link \[J\].
    pub fn stored_energy(&self, x: &[f64]) -> f64 {
        match self {
            Supply::Dc { .. } => 0.0,
            Supply::Ac(a) => 0.5 * a.capacitance_f * x[0] * x[0],
        }
    }

    /// The starting state: DC link at its reference, no current.
    pub fn initial_state(&self, x: &mut [f64]) {
        if let Supply::Ac(a) = self {
            x[0] = a.dc_voltage_v;
            x[1] = 0.0;
            x[2] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ac() -> Supply {
        Supply::Ac(AcSupply {
            line_voltage_v: 15e3,
            line_frequency_hz: 50.0 / 3.0,
            secondary_voltage_v: 1500.0,
            winding_resistance_ohm: 0.05,
            converter_efficiency: 0.98,
            capacitance_f: 0.02,
            dc_voltage_v: 2800.0,
            voltage_bandwidth_hz: 10.0,
            max_current_a: 3000.0,
            current_time_constant_s: 2e-3,
        })
    }

    /// A load step: the DC link recovers its reference, the steady line current carries the load
    /// and its losses, and the ledger of the supply closes (line = losses + load + ΔE_C).
    #[test]
    fn ac_supply_holds_the_dc_link_through_a_load_step() {
        let s = ac();
        let mut x = [0.0; 3];
        s.initial_state(&mut x);
        let load = 2.0e6;
        let h = 1e-5;
        let (mut e_line, mut e_loss, mut e_load) = (0.0, 0.0, 0.0);
        let e0 = s.stored_energy(&x);
        let mut u_min = f64::INFINITY;
        for _ in 0..(1.0 / h) as usize {
            // Midpoint (RK2) steps; energies by the same rule.
            let mut k1 = [0.0; 3];
            s.evaluate(&x, load, &mut k1);
            let xm: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
            let mut k2 = [0.0; 3];
            let p2 = s.evaluate(&xm, load, &mut k2);
            for i in 0..3 {
                x[i] += h * k2[i];
            }
            e_line += h * p2.line_w;
            e_loss += h * p2.loss_w;
            e_load += h * load;
            u_min = u_min.min(x[0]);
        }
        assert!((x[0] - 2800.0).abs() < 0.5, "U_dc = {}", x[0]);
        assert!(u_min > 2500.0, "dip to {u_min}");
        let balance = e_line - e_loss - e_load - (s.stored_energy(&x) - e0);
        assert!(balance.abs() < 1e-4 * e_line, "{balance} of {e_line}");
        let mut dx = [0.0; 3];
        let p = s.evaluate(&x, load, &mut dx);
        assert!((p.line_w - p.loss_w - load).abs() < 1e-3 * load);
    }
}

//! The induction (asynchronous) machine of seed 001 in space-vector form.
//!
//! Amplitude-invariant space vectors (a vector's length is the phase peak value) in a frame
//! rotating at ω_k; fluxes are the states (seed 001: "relationships between armature and rotor
//! magnetic fluxes, rotor speed and supply voltage"), linear magnetics, no iron losses:
//!
//! ```text
//! dΨs/dt = u_s − R_s i_s − j ω_k Ψs
//! dΨr/dt =     − R_r i_r − j (ω_k − p ω_m) Ψr
//! i_s = (L_r Ψs − L_m Ψr)/D,   i_r = (L_s Ψr − L_m Ψs)/D,   D = L_s L_r − L_m²
//! M_e = 3 p L_m / (2 D) · (Ψsβ Ψrα − Ψsα Ψrβ)                      (seed 001, eq. 1)
//! P_in = 3/2 Re(u_s i_s*),  P_cu = 3/2 (R_s |i_s|² + R_r |i_r|²),
//! W_mag = 3/4 Re(Ψs i_s* + Ψr i_r*),  P_in = P_cu + dW_mag/dt + M_e ω_m
//! ```
//!
//! The mechanical side (seed 001, eq. 2, J_e dω_m/dt = M_e − M_m) is the drive network's rotor
//! node. With ω_k = 2π f the stator frequency (the frame of a V/f supply) every state is constant
//! in steady state, so the solver steps over the supply's cycles instead of resolving them.

use crate::real::Real;

/// Parameters of the machine, per phase, in the T equivalent circuit's terms.
#[derive(Clone, Debug, PartialEq)]
pub struct InductionMachine {
    pub pole_pairs: f64,
    pub stator_inductance_h: f64,
    pub rotor_inductance_h: f64,
    pub magnetising_inductance_h: f64,
    pub stator_resistance_ohm: f64,
    pub rotor_resistance_ohm: f64,
}

/// A space vector (α, β) or (d, q).
pub type Vector<S> = [S; 2];

impl InductionMachine {
    /// D = L_s L_r − L_m².
    pub fn determinant(&self) -> f64 {
        self.stator_inductance_h * self.rotor_inductance_h - self.magnetising_inductance_h.powi(2)
    }

    /// The leakage factor σ = 1 − L_m²/(L_s L_r).
    pub fn leakage_factor(&self) -> f64 {
        self.determinant() / (self.stator_inductance_h * self.rotor_inductance_h)
    }

    /// The rotor time constant L_r/R_r \[s\].
    pub fn rotor_time_constant_s(&self) -> f64 {
        self.rotor_inductance_h / self.rotor_resistance_ohm
    }

    /// Stator and rotor currents from the fluxes \[A\].
    #[inline]
    pub fn currents<S: Real>(&self, psi_s: Vector<S>, psi_r: Vector<S>) -> (Vector<S>, Vector<S>) {
        let d = self.determinant();
        let (ls, lr, lm) = (
            self.stator_inductance_h,
            self.rotor_inductance_h,
            self.magnetising_inductance_h,
        );
        (
            [
                (psi_s[0] * lr - psi_r[0] * lm) / d,
                (psi_s[1] * lr - psi_r[1] * lm) / d,
            ],
            [
                (psi_r[0] * ls - psi_s[0] * lm) / d,
                (psi_r[1] * ls - psi_s[1] * lm) / d,
            ],
        )
    }

    /// Electromagnetic torque M_e = 3/2 p (Ψsα i_sβ − Ψsβ i_sα) [N m], equal to seed-001 eq. (1).
    #[inline]
    pub fn torque<S: Real>(&self, psi_s: Vector<S>, i_s: Vector<S>) -> S {
        (psi_s[0] * i_s[1] - psi_s[1] * i_s[0]) * (1.5 * self.pole_pairs)
    }

    /// The flux derivatives in a frame rotating at ω_k with the stator voltage u_s and the
    /// rotor's electrical speed p ω_m.
    #[inline]
    pub fn flux_derivatives<S: Real>(
        &self,
        psi_s: Vector<S>,
        psi_r: Vector<S>,
        u_s: Vector<S>,
        frame_speed: S,
        rotor_electrical_speed: S,
    ) -> (Vector<S>, Vector<S>) {
        let (i_s, i_r) = self.currents(psi_s, psi_r);
        let slip_speed = frame_speed - rotor_electrical_speed;
        let (rs, rr) = (self.stator_resistance_ohm, self.rotor_resistance_ohm);
        (
            [
                u_s[0] - i_s[0] * rs + frame_speed * psi_s[1],
                u_s[1] - i_s[1] * rs - frame_speed * psi_s[0],
            ],
            [
                -(i_r[0] * rr) + slip_speed * psi_r[1],
                -(i_r[1] * rr) - slip_speed * psi_r[0],
            ],
        )
    }

    /// Copper losses 3/2 (R_s |i_s|² + R_r |i_r|²) \[W\].
    #[inline]
    pub fn copper_loss<S: Real>(&self, i_s: Vector<S>, i_r: Vector<S>) -> S {
        ((i_s[0] * i_s[0] + i_s[1] * i_s[1]) * self.stator_resistance_ohm
            + (i_r[0] * i_r[0] + i_r[1] * i_r[1]) * self.rotor_resistance_ohm)
            * 1.5
    }

    /// Magnetic energy 3/4 (Ψs·i_s + Ψr·i_r) \[J\].
    pub fn magnetic_energy(&self, psi_s: Vector<f64>, psi_r: Vector<f64>) -> f64 {
        let (i_s, i_r) = self.currents(psi_s, psi_r);
        0.75 * (psi_s[0] * i_s[0] + psi_s[1] * i_s[1] + psi_r[0] * i_r[0] + psi_r[1] * i_r[1])
    }

    /// Steady-state torque from the T equivalent circuit [N m], an independent computation for
    /// tests and for the breakdown torque: stator branch R_s + jωL_σs (L_σs = L_s − L_m), main
    /// branch jωL_m, rotor branch R_r/s + jωL_σr (L_σr = L_r − L_m), supplied with the phase peak
    /// voltage `u_peak_v` at `frequency_hz`; M = 3/2 p |I_r|² R_r/(s ω).
    pub fn equivalent_circuit_torque(&self, u_peak_v: f64, frequency_hz: f64, omega_m: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * frequency_hz;
        let slip = (w - self.pole_pairs * omega_m) / w;
        if slip == 0.0 {
            return 0.0;
        }
        let c = |re: f64, im: f64| (re, im);
        let add = |a: (f64, f64), b: (f64, f64)| (a.0 + b.0, a.1 + b.1);
        let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let div = |a: (f64, f64), b: (f64, f64)| {
            let m = b.0 * b.0 + b.1 * b.1;
            ((a.0 * b.0 + a.1 * b.1) / m, (a.1 * b.0 - a.0 * b.1) / m)
        };
        let lm = self.magnetising_inductance_h;
        let zs = c(
            self.stator_resistance_ohm,
            w * (self.stator_inductance_h - lm),
        );
        let zm = c(0.0, w * lm);
        let zr = c(
            self.rotor_resistance_ohm / slip,
            w * (self.rotor_inductance_h - lm),
        );
        let zp = div(mul(zm, zr), add(zm, zr));
        let i_s = div(c(u_peak_v, 0.0), add(zs, zp));
        let i_r = div(mul(i_s, zm), add(zm, zr));
        let ir2 = i_r.0 * i_r.0 + i_r.1 * i_r.1;
        1.5 * self.pole_pairs * ir2 * self.rotor_resistance_ohm / (slip * w)
    }

    /// The largest motoring torque of the equivalent circuit at a supply (breakdown torque) and
    /// the rotor speed where it occurs, by golden-section search over the slip (0, 1].
    pub fn breakdown_torque(&self, u_peak_v: f64, frequency_hz: f64) -> (f64, f64) {
        let w = 2.0 * std::f64::consts::PI * frequency_hz;
        let speed = |s: f64| (1.0 - s) * w / self.pole_pairs;
        let torque = |s: f64| self.equivalent_circuit_torque(u_peak_v, frequency_hz, speed(s));
        let s = crate::contact::polach::golden_max(torque, 1e-7, 1.0);
        (torque(s), speed(s))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Seed-001 Table 2 with L_m read as 3/2 of the printed value (docs/validation.md).
    pub(crate) fn eu11() -> InductionMachine {
        InductionMachine {
            pole_pairs: 3.0,
            stator_inductance_h: 0.00471605,
            rotor_inductance_h: 0.00479105,
            magnetising_inductance_h: 1.5 * 0.0031007,
            stator_resistance_ohm: 0.03876,
            rotor_resistance_ohm: 0.02133,
        }
    }

    /// Integrates the flux equations at a fixed rotor speed with RK4 until steady.
    fn settle(m: &InductionMachine, u: f64, f: f64, omega_m: f64) -> ([f64; 2], [f64; 2]) {
        let w = 2.0 * std::f64::consts::PI * f;
        let (mut ps, mut pr) = ([0.0; 2], [0.0; 2]);
        // 10 s: thirty times the slowest electrical time constant (R_s R_r/(R_s L_r + R_r L_s)
        // = 2.9 1/s at locked rotor).
        let h = 5e-5;
        let d = |ps: [f64; 2], pr: [f64; 2]| {
            m.flux_derivatives(ps, pr, [u, 0.0], w, m.pole_pairs * omega_m)
        };
        let ax = |a: [f64; 2], b: [f64; 2], k: f64| [a[0] + k * b[0], a[1] + k * b[1]];
        for _ in 0..(10.0 / h) as usize {
            let (k1s, k1r) = d(ps, pr);
            let (k2s, k2r) = d(ax(ps, k1s, h / 2.0), ax(pr, k1r, h / 2.0));
            let (k3s, k3r) = d(ax(ps, k2s, h / 2.0), ax(pr, k2r, h / 2.0));
            let (k4s, k4r) = d(ax(ps, k3s, h), ax(pr, k3r, h));
            for i in 0..2 {
                ps[i] += h / 6.0 * (k1s[i] + 2.0 * k2s[i] + 2.0 * k3s[i] + k4s[i]);
                pr[i] += h / 6.0 * (k1r[i] + 2.0 * k2r[i] + 2.0 * k3r[i] + k4r[i]);
            }
        }
        (ps, pr)
    }

    #[test]
    fn dynamic_model_settles_on_the_equivalent_circuit_torque() {
        let m = eu11();
        // 50 Hz, 2449 V phase peak (3000 V line RMS), motoring, generating and locked rotor.
        for &(f, omega_m) in &[(50.0, 103.0), (50.0, 104.0), (50.0, 106.0), (50.0, 0.0)] {
            let (ps, pr) = settle(&m, 2449.0, f, omega_m);
            let (i_s, _) = m.currents(ps, pr);
            let t_dyn = m.torque(ps, i_s);
            let t_ec = m.equivalent_circuit_torque(2449.0, f, omega_m);
            assert!(
                (t_dyn - t_ec).abs() < 1e-6 * t_ec.abs().max(1.0),
                "{f} Hz, {omega_m} rad/s: {t_dyn} vs {t_ec}"
            );
        }
    }

    #[test]
    fn torque_formula_is_seed_001_eq_1() {
        let m = eu11();
        let (ps, pr) = ([1.3, -0.4], [1.1, -0.7]);
        let (i_s, _) = m.currents(ps, pr);
        let eq1 = 3.0 * m.pole_pairs * m.magnetising_inductance_h / (2.0 * m.determinant())
            * (ps[1] * pr[0] - ps[0] * pr[1]);
        assert!((m.torque(ps, i_s) - eq1).abs() < 1e-9 * eq1.abs());
    }

    #[test]
    fn power_balance_is_an_identity_of_the_equations() {
        // P_in = P_cu + dW/dt + M ω_m at an arbitrary state, with dW/dt by finite difference
        // along the flux derivatives (independent of the closed-form argument in the module
        // doc).
        let m = eu11();
        let (ps, pr, u, wk, om) = ([1.9, 0.3], [1.7, -0.2], [800.0, -150.0], 320.0, 101.0);
        let (dps, dpr) = m.flux_derivatives(ps, pr, u, wk, m.pole_pairs * om);
        let (i_s, i_r) = m.currents(ps, pr);
        let p_in = 1.5 * (u[0] * i_s[0] + u[1] * i_s[1]);
        let h = 1e-7;
        let step = |k: f64| {
            m.magnetic_energy(
                [ps[0] + k * dps[0], ps[1] + k * dps[1]],
                [pr[0] + k * dpr[0], pr[1] + k * dpr[1]],
            )
        };
        let dw = (step(h) - step(-h)) / (2.0 * h);
        let rest = m.copper_loss(i_s, i_r) + dw + m.torque(ps, i_s) * om;
        assert!((p_in - rest).abs() < 1e-6 * p_in.abs(), "{p_in} vs {rest}");
    }

    #[test]
    fn breakdown_torque_of_the_rs_free_circuit_has_its_closed_form() {
        // With R_s = 0: M_k = 3/2 p Ψs² (1 − σ)/(2 σ L_s), Ψs = U/ω.
        let mut m = eu11();
        m.stator_resistance_ohm = 0.0;
        let (u, f) = (1732.0, 200.0);
        let psi = u / (2.0 * std::f64::consts::PI * f);
        let s = m.leakage_factor();
        let closed = 1.5 * m.pole_pairs * psi * psi * (1.0 - s) / (2.0 * s * m.stator_inductance_h);
        let (t, _) = m.breakdown_torque(u, f);
        assert!((t - closed).abs() < 1e-6 * closed, "{t} vs {closed}");
    }
}

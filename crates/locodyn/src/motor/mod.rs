//! Traction motors and their supply: any drive's motor node can carry any of them.
//!
//! * [`MotorModel::Ideal`]: the torque is the command (the SD1 benchmark's motor).
//! * [`MotorModel::TorqueSource`]: lag, rate limit, torque-speed envelope and efficiency.
//! * [`MotorModel::Induction`]: the dynamic induction machine of seed 001 fed by an
//!   average-value inverter from a DC link, under open-loop V/f control (seed 001 Table 4) or
//!   indirect rotor-flux-oriented control with current limit and field weakening, which takes
//!   its torque command from the scenario or a wheel-slip controller.
//!
//! A motor reports its shaft torque, the power it draws from its DC link and its losses (motor,
//! converter), so the energy ledger closes through the electrical side. The supplies (a stiff DC
//! link, or a 15 kV 16.7 Hz AC line with transformer, four-quadrant converter and DC-link
//! capacitor) are in [`supply`].

pub mod induction;
pub mod supply;
pub mod torque_source;

use std::f64::consts::{PI, SQRT_2};

use crate::real::{max, min, Real};
pub use induction::InductionMachine;
pub use torque_source::{TorqueEnvelope, TorqueSource};

/// The inverter's largest fundamental phase peak voltage as a fraction of the DC-link voltage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Modulation {
    /// Sinusoidal PWM in its linear range: Û = U_dc/2.
    Sine,
    /// Space-vector PWM (or sine with third harmonic): Û = U_dc/√3.
    SpaceVector,
    /// Square-wave (six-step) operation: Û = 2 U_dc/π.
    SixStep,
}

impl Modulation {
    pub fn factor(self) -> f64 {
        match self {
            Modulation::Sine => 0.5,
            Modulation::SpaceVector => 1.0 / 3f64.sqrt(),
            Modulation::SixStep => 2.0 / PI,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Modulation::Sine => "sine",
            Modulation::SpaceVector => "space_vector",
            Modulation::SixStep => "six_step",
        }
    }
}

/// An average-value voltage-source inverter.
#[derive(Clone, Debug, PartialEq)]
pub struct Inverter {
    pub modulation: Modulation,
    /// Efficiency of the conversion DC → AC (and AC → DC when braking), (0, 1].
    pub efficiency: f64,
}

impl Inverter {
    /// DC-link power for AC power p_ac [W].
    #[inline]
    fn dc_power<S: Real>(&self, p_ac: S) -> S {
        if p_ac.re() >= 0.0 {
            p_ac / self.efficiency
        } else {
            p_ac * self.efficiency
        }
    }
}

/// Open-loop V/f control of seed 001: the stator frequency and voltage rise linearly from zero
/// to their final values in their rise times (Table 4: f, U, t_f, t_U). While both rise,
/// U/f is constant (constant flux: constant torque); after t_U the voltage stays and the
/// frequency goes on rising (field weakening: constant power).
#[derive(Clone, Debug, PartialEq)]
pub struct VoltsPerHertz {
    pub frequency_hz: f64,
    /// Final fundamental phase peak voltage \[V\] (the scenario converts line/phase, RMS/peak).
    pub voltage_v: f64,
    pub frequency_rise_s: f64,
    pub voltage_rise_s: f64,
}

impl VoltsPerHertz {
    pub fn frequency(&self, t: f64) -> f64 {
        self.frequency_hz * ramp(t, self.frequency_rise_s)
    }
    pub fn voltage(&self, t: f64) -> f64 {
        self.voltage_v * ramp(t, self.voltage_rise_s)
    }
}

fn ramp(t: f64, rise_s: f64) -> f64 {
    if rise_s <= 0.0 {
        1.0
    } else {
        (t / rise_s).clamp(0.0, 1.0)
    }
}

/// Indirect rotor-flux-oriented control with ideal decoupling, a first-order current loop,
/// current limit, power limit and field weakening under the inverter's voltage limit.
///
/// References at electrical speed ω = p ω_m, flux-like voltage limit Λ = k Û_max/|ω|:
/// ```text
/// i_d,fw² = (Λ² − σ²L_s²I²)/(L_s²(1 − σ²))       current circle ∩ voltage ellipse
/// i_d = min(Ψr,rated/L_m, i_d,fw)  (or Λ/(√2 L_s) beyond it: maximum torque per volt)
/// i_q,max = min(√(I² − i_d²), √(Λ² − L_s² i_d²)/(σ L_s))
/// T_max = 3/2 p L_m²/L_r i_d i_q,max,  also ≤ P_max/|ω_m|
/// i_q* = T*/(3/2 p L_m/L_r Ψr),  ω_slip* = R_r L_m i_q*/(L_r Ψr)   (Ψr of the current model)
/// ```
/// Rs is neglected in the limits (not in the machine); k = `voltage_margin` keeps room for the
/// current loop.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldOriented {
    pub rated_rotor_flux_wb: f64,
    /// Stator current limit, phase peak \[A\].
    pub max_current_a: f64,
    /// Infinite: none.
    pub max_power_w: f64,
    pub current_time_constant_s: f64,
    pub voltage_margin: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub enum InductionControl {
    VoltsPerHertz(VoltsPerHertz),
    FieldOriented(FieldOriented),
}

#[derive(Clone, Debug, PartialEq)]
pub struct InductionDrive {
    pub machine: InductionMachine,
    pub control: InductionControl,
    pub inverter: Inverter,
}

#[derive(Clone, Debug, PartialEq)]
pub enum MotorModel {
    Ideal,
    TorqueSource(TorqueSource),
    Induction(InductionDrive),
}

/// A motor's outputs at one instant.
#[derive(Clone, Copy, Debug)]
pub struct MotorOutput<S> {
    /// Shaft torque [N m].
    pub torque_nm: S,
    /// Power drawn from the DC link (or the motor's own source) \[W\].
    pub input_w: S,
    /// Losses in the machine \[W\].
    pub motor_loss_w: S,
    /// Losses in the inverter \[W\].
    pub converter_loss_w: S,
    /// Stator current, phase RMS \[A\] (0 without an electrical model).
    pub stator_current_a: f64,
    /// Stator frequency \[Hz\] (0 without an electrical model).
    pub stator_frequency_hz: f64,
    /// Stator voltage, phase RMS \[V\] (0 without an electrical model).
    pub stator_voltage_v: f64,
}

impl MotorModel {
    /// Names of the motor's states (suffixes after the motor's name).
    pub fn state_names(&self) -> &'static [&'static str] {
        match self {
            MotorModel::Ideal => &[],
            MotorModel::TorqueSource(_) => &["torque_nm"],
            MotorModel::Induction(d) => match d.control {
                InductionControl::VoltsPerHertz(_) => &[
                    "stator_flux_d_wb",
                    "stator_flux_q_wb",
                    "rotor_flux_d_wb",
                    "rotor_flux_q_wb",
                ],
                InductionControl::FieldOriented(_) => &[
                    "stator_current_d_a",
                    "stator_current_q_a",
                    "rotor_flux_d_wb",
                    "rotor_flux_q_wb",
                ],
            },
        }
    }

    pub fn state_count(&self) -> usize {
        self.state_names().len()
    }

    /// Typical magnitudes of the states, for the absolute tolerances.
    pub fn nominal(&self, k: usize) -> f64 {
        match self {
            MotorModel::Ideal => 1.0,
            MotorModel::TorqueSource(t) => t.envelope.max_torque_nm,
            MotorModel::Induction(d) => match &d.control {
                InductionControl::FieldOriented(f) if k < 2 => f.max_current_a,
                _ => 1.0,
            },
        }
    }

    /// Times where the motor's inputs have a kink.
    pub fn time_breakpoints(&self) -> Vec<f64> {
        match self {
            MotorModel::Induction(InductionDrive {
                control: InductionControl::VoltsPerHertz(v),
                ..
            }) => vec![v.frequency_rise_s, v.voltage_rise_s],
            _ => Vec::new(),
        }
    }

    /// The motor's outputs and state derivatives `dx` at time t, shaft speed ω_m, torque
    /// command and DC-link voltage. Allocates nothing.
    #[inline]
    pub fn evaluate<S: Real>(
        &self,
        t: S,
        x: &[S],
        omega_m: S,
        command_nm: S,
        dc_voltage_v: S,
        dx: &mut [S],
    ) -> MotorOutput<S> {
        match self {
            MotorModel::Ideal => {
                let torque = command_nm;
                MotorOutput {
                    torque_nm: torque,
                    input_w: torque * omega_m,
                    motor_loss_w: S::zero(),
                    converter_loss_w: S::zero(),
                    stator_current_a: 0.0,
                    stator_frequency_hz: 0.0,
                    stator_voltage_v: 0.0,
                }
            }
            MotorModel::TorqueSource(m) => {
                let torque = x[0];
                dx[0] = m.torque_rate(torque, omega_m, command_nm);
                let mech = torque * omega_m;
                let input = m.electrical_power(mech);
                MotorOutput {
                    torque_nm: torque,
                    input_w: input,
                    motor_loss_w: input - mech,
                    converter_loss_w: S::zero(),
                    stator_current_a: 0.0,
                    stator_frequency_hz: 0.0,
                    stator_voltage_v: 0.0,
                }
            }
            MotorModel::Induction(d) => match &d.control {
                InductionControl::VoltsPerHertz(vf) => {
                    let m = &d.machine;
                    let u_max = dc_voltage_v * d.inverter.modulation.factor();
                    let u = min(S::from(vf.voltage(t.re())), u_max);
                    let w = 2.0 * PI * vf.frequency(t.re());
                    let psi_s = [x[0], x[1]];
                    let psi_r = [x[2], x[3]];
                    let (ds, dr) = m.flux_derivatives(
                        psi_s,
                        psi_r,
                        [u, S::zero()],
                        S::from(w),
                        omega_m * m.pole_pairs,
                    );
                    dx[..2].copy_from_slice(&ds);
                    dx[2..4].copy_from_slice(&dr);
                    let (i_s, i_r) = m.currents(psi_s, psi_r);
                    let p_ac = u * i_s[0] * 1.5;
                    let p_dc = d.inverter.dc_power(p_ac);
                    MotorOutput {
                        torque_nm: m.torque(psi_s, i_s),
                        input_w: p_dc,
                        motor_loss_w: m.copper_loss(i_s, i_r),
                        converter_loss_w: p_dc - p_ac,
                        stator_current_a: norm(i_s) / SQRT_2,
                        stator_frequency_hz: w / (2.0 * PI),
                        stator_voltage_v: u.re() / SQRT_2,
                    }
                }
                InductionControl::FieldOriented(fo) => {
                    field_oriented(d, fo, x, omega_m, command_nm.re(), dc_voltage_v, dx)
                }
            },
        }
    }

    /// Magnetic energy stored in the machine \[J\].
    pub fn stored_energy(&self, x: &[f64]) -> f64 {
        match self {
            MotorModel::Induction(d) => {
                let m = &d.machine;
                match d.control {
                    InductionControl::VoltsPerHertz(_) => {
                        m.magnetic_energy([x[0], x[1]], [x[2], x[3]])
                    }
                    InductionControl::FieldOriented(_) => {
                        let (psi_s, i_r) = foc_fluxes(m, [x[0], x[1]], [x[2], x[3]]);
                        0.75 * (psi_s[0] * x[0] + psi_s[1] * x[1] + x[2] * i_r[0] + x[3] * i_r[1])
                    }
                }
            }
            _ => 0.0,
        }
    }

    /// A starting state at shaft speed ω_m: the torque source at its command, the field-oriented
    /// machine premagnetised to its flux reference with no torque, the V/f machine unexcited.
    pub fn initial_state(&self, omega_m: f64, command_nm: f64, dc_voltage_v: f64, x: &mut [f64]) {
        match self {
            MotorModel::Ideal => {}
            MotorModel::TorqueSource(m) => {
                let l = m.envelope.limit(omega_m);
                x[0] = command_nm.clamp(-l, l);
            }
            MotorModel::Induction(d) => {
                x[..4].fill(0.0);
                if let InductionControl::FieldOriented(fo) = &d.control {
                    let r = foc_references(d, fo, omega_m, 0.0, dc_voltage_v, 0.0);
                    x[0] = r.id;
                    x[2] = d.machine.magnetising_inductance_h * r.id;
                }
            }
        }
    }
}

#[inline]
fn norm<S: Real>(v: [S; 2]) -> f64 {
    (v[0].re() * v[0].re() + v[1].re() * v[1].re()).sqrt()
}

/// Stator flux and rotor current of the field-oriented states (i_s, Ψr):
/// Ψs = σ L_s i_s + L_m/L_r Ψr, i_r = (Ψr − L_m i_s)/L_r.
#[inline]
fn foc_fluxes<S: Real>(m: &InductionMachine, i_s: [S; 2], psi_r: [S; 2]) -> ([S; 2], [S; 2]) {
    let (ls, lr, lm) = (
        m.stator_inductance_h,
        m.rotor_inductance_h,
        m.magnetising_inductance_h,
    );
    let sls = m.leakage_factor() * ls;
    (
        [
            i_s[0] * sls + psi_r[0] * (lm / lr),
            i_s[1] * sls + psi_r[1] * (lm / lr),
        ],
        [(psi_r[0] - i_s[0] * lm) / lr, (psi_r[1] - i_s[1] * lm) / lr],
    )
}

/// Current references and slip frequency of the field-oriented control.
struct FocReferences<S> {
    id: S,
    iq: S,
    slip_speed: S,
}

#[inline]
fn sqrt_pos<S: Real>(x: S) -> S {
    if x.re() > 0.0 {
        x.sqrt()
    } else {
        S::zero()
    }
}

#[inline]
fn foc_references<S: Real>(
    d: &InductionDrive,
    fo: &FieldOriented,
    omega_m: S,
    command_nm: f64,
    dc_voltage_v: S,
    rotor_flux_wb: S,
) -> FocReferences<S> {
    let m = &d.machine;
    let (ls, lr, lm, p) = (
        m.stator_inductance_h,
        m.rotor_inductance_h,
        m.magnetising_inductance_h,
        m.pole_pairs,
    );
    let sigma = m.leakage_factor();
    let i_max = fo.max_current_a;
    // Flux-like voltage limit Λ = k Û/|ω|, with |ω| kept off zero at standstill.
    let w_el = max((omega_m * p).abs(), S::from(1.0));
    let lambda = dc_voltage_v * (fo.voltage_margin * d.inverter.modulation.factor()) / w_el;
    let id_rated = fo.rated_rotor_flux_wb / lm;
    let id_fw2 = (lambda * lambda - sigma * sigma * ls * ls * i_max * i_max)
        / (ls * ls * (1.0 - sigma * sigma));
    let id_mtpv = lambda / (SQRT_2 * ls);
    let id_weak = if id_fw2.re() > id_mtpv.re() * id_mtpv.re() {
        id_fw2.sqrt()
    } else {
        id_mtpv
    };
    let id = min(S::from(id_rated), id_weak);
    let iq_current = sqrt_pos(S::from(i_max * i_max) - id * id);
    let iq_voltage = sqrt_pos(lambda * lambda - id * id * (ls * ls)) / (sigma * ls);
    let kt = 1.5 * p * lm * lm / lr;
    let mut t_max = id * min(iq_current, iq_voltage) * kt;
    if fo.max_power_w.is_finite() {
        t_max = min(
            t_max,
            S::from(fo.max_power_w) / max(omega_m.abs(), S::from(1e-3)),
        );
    }
    let t_ref = max(min(S::from(command_nm), t_max), -t_max);
    // The torque current and the slip frequency use the rotor flux of the controller's current
    // model, which with exact parameters is the machine's (kept off zero before it is built).
    let flux = max(rotor_flux_wb, S::from(0.05 * fo.rated_rotor_flux_wb));
    let iq = t_ref / (flux * (kt / lm));
    FocReferences {
        id,
        iq,
        slip_speed: iq * (m.rotor_resistance_ohm * lm / lr) / flux,
    }
}

/// The field-oriented drive: states (i_sd, i_sq, Ψrd, Ψrq) in the controller's frame, which
/// turns at p ω_m + ω_slip*; di/dt = (i* − i)/τ_i, rotor flux by the machine's rotor equation,
/// the stator voltage the current loop needs from u_s = R_s i_s + dΨs/dt + j ω_k Ψs.
#[inline]
fn field_oriented<S: Real>(
    d: &InductionDrive,
    fo: &FieldOriented,
    x: &[S],
    omega_m: S,
    command_nm: f64,
    dc_voltage_v: S,
    dx: &mut [S],
) -> MotorOutput<S> {
    let m = &d.machine;
    let r = foc_references(d, fo, omega_m, command_nm, dc_voltage_v, x[2]);
    let i_s = [x[0], x[1]];
    let psi_r = [x[2], x[3]];
    let frame = omega_m * m.pole_pairs + r.slip_speed;
    let tau = fo.current_time_constant_s;
    let di = [(r.id - i_s[0]) / tau, (r.iq - i_s[1]) / tau];
    let (psi_s, i_r) = foc_fluxes(m, i_s, psi_r);
    let rr = m.rotor_resistance_ohm;
    let dpsi_r = [
        -(i_r[0] * rr) + r.slip_speed * psi_r[1],
        -(i_r[1] * rr) - r.slip_speed * psi_r[0],
    ];
    let sls = m.leakage_factor() * m.stator_inductance_h;
    let k = m.magnetising_inductance_h / m.rotor_inductance_h;
    let rs = m.stator_resistance_ohm;
    let u = [
        i_s[0] * rs + di[0] * sls + dpsi_r[0] * k - frame * psi_s[1],
        i_s[1] * rs + di[1] * sls + dpsi_r[1] * k + frame * psi_s[0],
    ];
    dx[..2].copy_from_slice(&di);
    dx[2..4].copy_from_slice(&dpsi_r);
    let p_ac = (u[0] * i_s[0] + u[1] * i_s[1]) * 1.5;
    let p_dc = d.inverter.dc_power(p_ac);
    MotorOutput {
        torque_nm: (psi_r[0] * i_s[1] - psi_r[1] * i_s[0]) * (1.5 * m.pole_pairs * k),
        input_w: p_dc,
        motor_loss_w: m.copper_loss(i_s, i_r),
        converter_loss_w: p_dc - p_ac,
        stator_current_a: norm(i_s) / SQRT_2,
        stator_frequency_hz: frame.re() / (2.0 * PI),
        stator_voltage_v: norm(u) / SQRT_2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn foc_drive() -> (InductionDrive, FieldOriented) {
        let fo = FieldOriented {
            rated_rotor_flux_wb: 3.0,
            max_current_a: 1500.0,
            max_power_w: 1.2e6,
            current_time_constant_s: 2e-3,
            voltage_margin: 0.95,
        };
        (
            InductionDrive {
                machine: super::induction::tests::eu11(),
                control: InductionControl::FieldOriented(fo.clone()),
                inverter: Inverter {
                    modulation: Modulation::SpaceVector,
                    efficiency: 0.98,
                },
            },
            fo,
        )
    }

    /// In steady state (currents at their references, flux at L_m i_d on the d axis) the
    /// field-oriented drive gives the commanded torque, the voltage stays within the inverter's
    /// limit, and the machine's rotor equation is at rest (the slip frequency is right).
    #[test]
    fn field_oriented_steady_state_delivers_the_command_within_the_limits() {
        let (d, fo) = foc_drive();
        let model = MotorModel::Induction(d.clone());
        let u_dc = 3000.0;
        for &(omega_m, command) in &[(50.0, 2000.0), (300.0, 2000.0), (600.0, 4000.0)] {
            let flux = foc_references(&d, &fo, omega_m, command, u_dc, 0.0).id
                * d.machine.magnetising_inductance_h;
            let r = foc_references(&d, &fo, omega_m, command, u_dc, flux);
            let x = [r.id, r.iq, flux, 0.0];
            let mut dx = [0.0; 4];
            let out = model.evaluate(0.0, &x, omega_m, command, u_dc, &mut dx);
            assert!(dx.iter().all(|v| v.abs() < 1e-6), "{dx:?}");
            let expect = command.min(fo.max_power_w / omega_m);
            // Below the power limit the command is met; at 600 rad/s the voltage limit cuts.
            assert!(out.torque_nm <= expect + 1e-6);
            if omega_m < 400.0 {
                assert!((out.torque_nm - expect).abs() < 1e-6, "{}", out.torque_nm);
            }
            let u_peak = out.stator_voltage_v * SQRT_2;
            assert!(
                u_peak <= u_dc / 3f64.sqrt() * 1.0 + 1e-6,
                "{u_peak} V at {omega_m}"
            );
            assert!(out.stator_current_a * SQRT_2 <= fo.max_current_a + 1e-6);
        }
    }

    #[test]
    fn field_oriented_power_balance_closes() {
        let (d, _) = foc_drive();
        let model = MotorModel::Induction(d);
        let (x, om) = ([400.0, 900.0, 2.5, 0.2], 220.0);
        let mut dx = [0.0; 4];
        let out = model.evaluate(0.0, &x, om, 3000.0, 3000.0, &mut dx);
        let h = 1e-7;
        let e = |k: f64| {
            let y: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + k * b).collect();
            model.stored_energy(&y)
        };
        let dw = (e(h) - e(-h)) / (2.0 * h);
        let p_ac = out.input_w - out.converter_loss_w;
        let rest = out.motor_loss_w + dw + out.torque_nm * om;
        assert!((p_ac - rest).abs() < 1e-6 * p_ac.abs(), "{p_ac} vs {rest}");
    }

    #[test]
    fn volts_per_hertz_ramps() {
        let v = VoltsPerHertz {
            frequency_hz: 200.0,
            voltage_v: 2449.0,
            frequency_rise_s: 100.0,
            voltage_rise_s: 25.0,
        };
        assert_eq!(v.frequency(50.0), 100.0);
        assert_eq!(v.frequency(150.0), 200.0);
        assert!((v.voltage(12.5) - 1224.5).abs() < 1e-9);
        // U/f constant while both rise.
        assert!(
            (v.voltage(10.0) / v.frequency(10.0) - v.voltage(20.0) / v.frequency(20.0)).abs()
                < 1e-12
        );
    }
}

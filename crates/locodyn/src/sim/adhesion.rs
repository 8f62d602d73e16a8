//! Adhesion controllers that run a drive near the peak of the adhesion curve by controlling its
//! slip velocity: seed 000's slope-seeking controller (a sinusoidal test torque, the demodulated
//! speed response giving the gradient of the curve, a slip-velocity reference moved until the
//! gradient is the desired one) and a maximum-adhesion tracker (an adhesion-force observer with
//! perturb-and-observe extremum seeking on the slip-velocity reference). Both end in the same
//! PI slip-velocity controller whose torque never exceeds the demand; formulas in
//! docs/models/control.md.

use super::controller::{change_state, ControllerState, SensorSpec, Sensors, Transition};

/// What both controllers know of the drive they command.
#[derive(Clone, Debug, PartialEq)]
pub struct AdhesionPlant {
    /// Global index of the motor.
    pub motor: usize,
    /// State index of the measured node's speed and its radius (the wheel's).
    pub speed_state: usize,
    pub radius_m: f64,
    /// State index of the ground speed.
    pub ground_state: usize,
    /// Speed ratio motor/node s: the motor's torque acts on the node as s T.
    pub speed_ratio: f64,
    /// The drive's inertia reflected to the node, Σ J_j (ω_j/ω_node)² [kg m²].
    pub inertia_kgm2: f64,
    /// The static load of the drive's wheels \[N\].
    pub wheel_load_n: f64,
}

/// How the slip-velocity reference is found.
#[derive(Clone, Debug, PartialEq)]
pub enum Seeker {
    /// Seed 000: test torque ΔT sin(2π f t), demodulation with time constant τ_d, desired
    /// gradient k_ref = dμ/dv_s [s/m], reference slew `rate` [m/s²].
    Slope {
        test_amplitude_nm: f64,
        test_frequency_hz: f64,
        demodulation_time_s: f64,
        desired_gradient_spm: f64,
        rate_mps2: f64,
    },
    /// Perturb and observe: every `period` compare the mean observed adhesion force over its
    /// second half (after the last step's transient) with the previous period's; step the
    /// reference by `step` in the same direction if it rose, in the other if not. Observer
    /// low-pass time constant `observer_time`.
    Peak {
        observer_time_s: f64,
        period_samples: u64,
        step_mps: f64,
    },
}

/// Parameters of an adhesion controller.
#[derive(Clone, Debug, PartialEq)]
pub struct AdhesionControllerSpec {
    pub name: String,
    pub sample_period_s: f64,
    pub plant: AdhesionPlant,
    pub seeker: Seeker,
    /// Torque demand [N m] (the VCU's when `follows_demand`).
    pub demand_nm: f64,
    pub follows_demand: bool,
    /// The slip-velocity reference's range and start [m/s].
    pub min_slip_mps: f64,
    pub max_slip_mps: f64,
    pub initial_slip_mps: f64,
    /// PI gains of the slip-velocity controller [N m s/m, N m/m].
    pub gain_p: f64,
    pub gain_i: f64,
    pub sensor: SensorSpec,
}

/// States of an adhesion controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdhesionState {
    /// The reference rises: the gradient is above its desired value (slope) or the force
    /// rose with the last step up (peak).
    Rising,
    /// The reference falls.
    Falling,
    /// The torque is at the demand: the wheels need less slip than the reference, which is
    /// held.
    Limited,
}

impl AdhesionState {
    pub const NAMES: [&'static str; 3] = ["RISING", "FALLING", "LIMITED"];

    pub fn code(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self.code()]
    }
}

impl ControllerState for AdhesionState {
    fn state_name(self) -> &'static str {
        self.name()
    }
}

/// A slope-seeking or maximum-adhesion controller at run time.
#[derive(Clone, Debug)]
pub struct AdhesionController {
    pub spec: AdhesionControllerSpec,
    state: AdhesionState,
    torque_nm: f64,
    /// The PI part of the torque, before the test signal.
    command_nm: f64,
    integral: f64,
    reference_mps: f64,
    sensors: Sensors,
    last_omega: Option<f64>,
    /// Slope: low-passed speed (for the high pass), demodulated I and Q, the gradient estimate.
    mean_omega: f64,
    in_phase: f64,
    quadrature: f64,
    gradient_spm: f64,
    /// Peak: observed force, its sum over the period, the last period's mean, the direction.
    force_n: f64,
    force_sum: f64,
    samples: u64,
    last_mean: Option<f64>,
    direction: f64,
}

impl AdhesionController {
    pub fn new(spec: AdhesionControllerSpec) -> Self {
        AdhesionController {
            sensors: Sensors::new(spec.sensor),
            state: AdhesionState::Limited,
            torque_nm: spec.demand_nm,
            command_nm: spec.demand_nm,
            integral: if spec.gain_i > 0.0 {
                spec.demand_nm / spec.gain_i
            } else {
                0.0
            },
            reference_mps: spec.initial_slip_mps,
            last_omega: None,
            mean_omega: 0.0,
            in_phase: 0.0,
            quadrature: 0.0,
            gradient_spm: 0.0,
            force_n: 0.0,
            force_sum: 0.0,
            samples: 0,
            last_mean: None,
            direction: 1.0,
            spec,
        }
    }

    pub fn torque_nm(&self) -> f64 {
        self.torque_nm
    }

    pub fn state(&self) -> AdhesionState {
        self.state
    }

    pub fn slip_reference_mps(&self) -> f64 {
        self.reference_mps
    }

    /// The estimated gradient dμ/dv_s [s/m] (slope; 0 before the estimate settles and for the
    /// tracker).
    pub fn gradient_spm(&self) -> f64 {
        self.gradient_spm
    }

    /// The observed adhesion force \[N\] (peak) or 0.
    pub fn adhesion_force_n(&self) -> f64 {
        self.force_n
    }

    pub fn set_demand(&mut self, demand_nm: f64) {
        self.spec.demand_nm = demand_nm;
    }

    fn go(&mut self, to: AdhesionState, t: f64, log: &mut Vec<Transition>) {
        change_state(&mut self.state, to, t, &self.spec.name, log);
    }

    /// One sample at t with the state y.
    pub fn sample(&mut self, t: f64, y: &[f64], log: &mut Vec<Transition>) {
        let sp = &self.spec;
        let p = &sp.plant;
        let ts = sp.sample_period_s;
        let u = self.sensors.wheel(y[p.speed_state], p.radius_m);
        let v = self.sensors.ground(y[p.ground_state]);
        let omega = u / p.radius_m;
        let previous = self.last_omega.unwrap_or(omega);
        self.last_omega = Some(omega);
        let slip = u - v;
        let limited = self.command_nm >= sp.demand_nm;
        let mut rising = self.state == AdhesionState::Rising;
        match sp.seeker {
            Seeker::Slope {
                test_amplitude_nm,
                test_frequency_hz,
                demodulation_time_s,
                desired_gradient_spm,
                rate_mps2,
            } => {
                // High pass by a running mean of the speed, then demodulation at f_p:
                // I = LPF(Δω sin), Q = LPF(Δω cos); H = 2(I + jQ)/(s ΔT). The slip controller
                // closes the loop around the test signal, so 1/H = c + s r K_p + j(ω J −
                // s r K_i/ω): the curve's damping is c = Re(1/H) − s r K_p, c = r² dF/dv_s.
                let a = ts / (demodulation_time_s + ts);
                if self.samples == 0 {
                    self.mean_omega = omega;
                }
                self.mean_omega += a * (omega - self.mean_omega);
                let d = omega - self.mean_omega;
                let phase = 2.0 * std::f64::consts::PI * test_frequency_hz * t;
                self.in_phase += a * (d * phase.sin() - self.in_phase);
                self.quadrature += a * (d * phase.cos() - self.quadrature);
                let m2 = self.in_phase.powi(2) + self.quadrature.powi(2);
                // Wait one demodulation time before trusting the estimate.
                let settled = self.samples as f64 * ts > 3.0 * demodulation_time_s;
                if m2 > 0.0 && settled {
                    let c = p.speed_ratio * test_amplitude_nm * self.in_phase / (2.0 * m2)
                        - p.speed_ratio * p.radius_m * sp.gain_p;
                    self.gradient_spm = c / (p.radius_m * p.radius_m * p.wheel_load_n);
                    let e = ((self.gradient_spm - desired_gradient_spm)
                        / desired_gradient_spm.abs().max(1e-12))
                    .clamp(-1.0, 1.0);
                    if !(limited && e > 0.0) {
                        self.reference_mps += ts * rate_mps2 * e;
                        rising = e > 0.0;
                    }
                }
            }
            Seeker::Peak {
                observer_time_s,
                period_samples,
                step_mps,
            } => {
                // F̂ r = s T − J ω̇ (the held command of the last sample), low-passed.
                let raw = (p.speed_ratio * self.torque_nm
                    - p.inertia_kgm2 * (omega - previous) / ts)
                    / p.radius_m;
                if self.samples == 0 {
                    self.force_n = raw;
                }
                self.force_n += ts / (observer_time_s + ts) * (raw - self.force_n);
                // The mean over the second half of the period, after the step's transient.
                let phase = self.samples % period_samples;
                if 2 * phase >= period_samples {
                    self.force_sum += self.force_n;
                }
                if phase + 1 == period_samples {
                    let mean = self.force_sum / (period_samples - period_samples / 2) as f64;
                    self.force_sum = 0.0;
                    if limited {
                        // The demand, not the adhesion, limits: hold, and climb after.
                        self.direction = 1.0;
                    } else {
                        if let Some(last) = self.last_mean {
                            if mean <= last {
                                self.direction = -self.direction;
                            }
                        }
                        self.reference_mps += self.direction * step_mps;
                    }
                    self.last_mean = Some(mean);
                    rising = self.direction > 0.0;
                }
            }
        }
        self.samples += 1;
        self.reference_mps = self.reference_mps.clamp(sp.min_slip_mps, sp.max_slip_mps);
        // PI slip-velocity control, torque in 0..T_dem, conditional integration.
        let e = self.reference_mps - slip;
        let trial = sp.gain_p * e + sp.gain_i * (self.integral + ts * e);
        if (0.0..=sp.demand_nm).contains(&trial)
            || (trial > sp.demand_nm && e < 0.0)
            || (trial < 0.0 && e > 0.0)
        {
            self.integral += ts * e;
        }
        self.command_nm = (sp.gain_p * e + sp.gain_i * self.integral).clamp(0.0, sp.demand_nm);
        self.torque_nm = self.command_nm;
        if let Seeker::Slope {
            test_amplitude_nm,
            test_frequency_hz,
            ..
        } = sp.seeker
        {
            self.torque_nm +=
                test_amplitude_nm * (2.0 * std::f64::consts::PI * test_frequency_hz * t).sin();
        }
        let to = if self.command_nm >= sp.demand_nm {
            AdhesionState::Limited
        } else if rising {
            AdhesionState::Rising
        } else {
            AdhesionState::Falling
        };
        self.go(to, t, log);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rigid wheelset on an adhesion curve F(w) = F_max sin(2 atan(w/w_0)) (peak at w_0),
    /// J ω̇ = s T − r F, stepped at the controller's samples with 10 sub-steps.
    struct Plant {
        omega: f64,
        v: f64,
    }
    const R: f64 = 0.5;
    const J: f64 = 200.0;
    const Q: f64 = 100e3;
    const W0: f64 = 0.8;

    fn adhesion(w: f64) -> f64 {
        0.3 * Q * (2.0 * (w / W0).atan()).sin()
    }

    impl Plant {
        fn step(&mut self, torque: f64, ts: f64) {
            for _ in 0..10 {
                let w = self.omega * R - self.v;
                self.omega += ts / 10.0 * (torque - R * adhesion(w)) / J;
            }
        }
        fn y(&self) -> [f64; 2] {
            [self.omega, self.v]
        }
    }

    fn spec(seeker: Seeker) -> AdhesionControllerSpec {
        AdhesionControllerSpec {
            name: "adh".into(),
            sample_period_s: 1e-3,
            plant: AdhesionPlant {
                motor: 0,
                speed_state: 0,
                radius_m: R,
                ground_state: 1,
                speed_ratio: 1.0,
                inertia_kgm2: J,
                wheel_load_n: Q,
            },
            seeker,
            demand_nm: 0.5 * Q * R,
            follows_demand: false,
            min_slip_mps: 0.05,
            max_slip_mps: 3.0,
            initial_slip_mps: 0.2,
            gain_p: 2e4,
            gain_i: 2e5,
            sensor: SensorSpec::IDEAL,
        }
    }

    fn run(c: &mut AdhesionController, seconds: f64) -> (Plant, Vec<Transition>) {
        let mut p = Plant {
            omega: 10.0 / R,
            v: 10.0,
        };
        let mut log = Vec::new();
        let n = (seconds / 1e-3) as usize;
        for k in 0..n {
            c.sample(k as f64 * 1e-3, &p.y(), &mut log);
            p.step(c.torque_nm(), 1e-3);
        }
        (p, log)
    }

    /// With a demand above the adhesion peak, the tracker settles its slip reference near the
    /// peak w_0 = 0.8 m/s and delivers near the peak force; the observer reads the force.
    #[test]
    fn the_tracker_finds_the_peak_of_the_curve() {
        let mut c = AdhesionController::new(spec(Seeker::Peak {
            observer_time_s: 0.01,
            period_samples: 50,
            step_mps: 0.02,
        }));
        let (p, log) = run(&mut c, 20.0);
        let w = p.omega * R - p.v;
        assert!(
            (c.slip_reference_mps() - W0).abs() < 0.1,
            "{}",
            c.slip_reference_mps()
        );
        assert!((w - W0).abs() < 0.15, "{w}");
        assert!(adhesion(w) > 0.98 * 0.3 * Q);
        assert!((c.adhesion_force_n() - adhesion(w)).abs() < 0.02 * adhesion(w));
        assert!(log.iter().any(|t| t.to == "FALLING"));
    }

    /// The slope seeker holds the gradient at its desired value: for F = F_max sin(2 atan(w/w0))
    /// the gradient is 2 F_max cos(2 atan(w/w0))/(w0 (1 + (w/w0)²)); at k_ref = 0.05 s/m the
    /// slip is where that equals k_ref Q.
    #[test]
    fn the_slope_seeker_settles_at_the_desired_gradient() {
        let k_ref = 0.05;
        let mut c = AdhesionController::new(spec(Seeker::Slope {
            test_amplitude_nm: 300.0,
            test_frequency_hz: 10.0,
            demodulation_time_s: 0.2,
            desired_gradient_spm: k_ref,
            rate_mps2: 0.2,
        }));
        let (mut p, mut log) = run(&mut c, 25.0);
        // The estimate over the last 5 s, averaged (it ripples with the test signal).
        let mut sum = 0.0;
        for k in 0..5000 {
            c.sample(25.0 + k as f64 * 1e-3, &p.y(), &mut log);
            p.step(c.torque_nm(), 1e-3);
            sum += c.gradient_spm();
        }
        let mean_gradient = sum / 5000.0;
        let w = p.omega * R - p.v;
        let slope = |w: f64| {
            let x = w / W0;
            2.0 * 0.3 * Q * (2.0 * x.atan()).cos() / (W0 * (1.0 + x * x)) / Q
        };
        // Bisection for the slip of the desired gradient on the rising side.
        let (mut a, mut b) = (0.0, W0);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if slope(m) > k_ref {
                a = m
            } else {
                b = m
            }
        }
        assert!((w - a).abs() < 0.05, "slip {w} against {a}");
        assert!((mean_gradient / k_ref - 1.0).abs() < 0.2, "{mean_gradient}");
    }

    /// Below the adhesion limit both hold the torque at the demand (LIMITED).
    #[test]
    fn a_low_demand_is_delivered() {
        let mut s = spec(Seeker::Peak {
            observer_time_s: 0.01,
            period_samples: 50,
            step_mps: 0.02,
        });
        s.demand_nm = 0.1 * Q * R;
        let mut c = AdhesionController::new(s);
        let (p, _) = run(&mut c, 5.0);
        assert_eq!(c.state(), AdhesionState::Limited);
        assert!((adhesion(p.omega * R - p.v) - 0.1 * Q).abs() < 0.01 * Q);
    }
}

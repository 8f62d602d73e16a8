//! Discrete controllers: plain Rust state machines called at their sample instants between
//! integration segments; their outputs are held (zero-order hold) until the next sample.

use crate::scenario::SpeedControllerSpec;

/// A state change of a controller, as summary.json reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    pub time_s: f64,
    pub controller: String,
    pub from: &'static str,
    pub to: &'static str,
}

/// What a controller sees at a sample instant.
#[derive(Clone, Copy, Debug)]
pub struct Measurements {
    pub speed_mps: f64,
}

/// States of the speed controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedState {
    /// The throttle limit lies strictly between 0 and 1.
    Regulating,
    /// Full throttle: the train cannot reach the target speed yet.
    Full,
    /// Zero throttle: the train is above its target (it coasts; braking is not modelled).
    Idle,
}

impl SpeedState {
    pub const NAMES: [&'static str; 3] = ["REGULATING", "FULL", "IDLE"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self.code()]
    }

    pub fn code(self) -> usize {
        match self {
            SpeedState::Regulating => 0,
            SpeedState::Full => 1,
            SpeedState::Idle => 2,
        }
    }

    fn of(u: f64) -> SpeedState {
        if u >= 1.0 {
            SpeedState::Full
        } else if u <= 0.0 {
            SpeedState::Idle
        } else {
            SpeedState::Regulating
        }
    }
}

/// Sampled PI speed controller with conditional-integration anti-windup:
/// e_k = v_target − v_k, I_k = I_(k−1) + T_s e_k (frozen while the output is saturated and the
/// error drives it further), u_k = clamp(K_p e_k + K_i I_k, 0, 1).
#[derive(Clone, Debug)]
pub struct SpeedController {
    pub spec: SpeedControllerSpec,
    integral: f64,
    output: f64,
    state: SpeedState,
}

impl SpeedController {
    pub fn new(spec: SpeedControllerSpec) -> Self {
        SpeedController {
            spec,
            integral: 0.0,
            output: 0.0,
            state: SpeedState::Idle,
        }
    }

    pub fn output(&self) -> f64 {
        self.output
    }

    pub fn state(&self) -> SpeedState {
        self.state
    }

    /// Sets the integrator so that the controller holds `throttle` at speed `speed_mps` (for a
    /// steady start), without a transition record.
    pub fn trim(&mut self, speed_mps: f64, throttle: f64) {
        let e = self.spec.target_speed_mps - speed_mps;
        self.integral = if self.spec.gain_i_pm > 0.0 {
            (throttle - self.spec.gain_p_spm * e) / self.spec.gain_i_pm
        } else {
            0.0
        };
        self.output = throttle.clamp(0.0, 1.0);
        self.state = SpeedState::of(self.output);
    }

    /// One sample; returns a transition if the state changed.
    pub fn sample(&mut self, time_s: f64, m: Measurements) -> Option<Transition> {
        let e = self.spec.target_speed_mps - m.speed_mps;
        let candidate = self.integral + self.spec.sample_period_s * e;
        let u_try = self.spec.gain_p_spm * e + self.spec.gain_i_pm * candidate;
        let winding_up = (u_try > 1.0 && e > 0.0) || (u_try < 0.0 && e < 0.0);
        if !winding_up {
            self.integral = candidate;
        }
        let u = (self.spec.gain_p_spm * e + self.spec.gain_i_pm * self.integral).clamp(0.0, 1.0);
        self.output = u;
        let new = SpeedState::of(u);
        let old = self.state;
        self.state = new;
        (new != old).then(|| Transition {
            time_s,
            controller: self.spec.name.clone(),
            from: old.name(),
            to: new.name(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> SpeedControllerSpec {
        SpeedControllerSpec {
            name: "cruise".into(),
            sample_period_s: 0.1,
            target_speed_mps: 20.0,
            gain_p_spm: 0.5,
            gain_i_pm: 0.1,
        }
    }

    #[test]
    fn scripted_inputs_walk_through_the_states() {
        let mut c = SpeedController::new(spec());
        // Far below target: full throttle, integrator frozen.
        let tr = c.sample(0.0, Measurements { speed_mps: 0.0 }).unwrap();
        assert_eq!((tr.from, tr.to), ("IDLE", "FULL"));
        assert_eq!(c.output(), 1.0);
        for k in 1..100 {
            assert!(c
                .sample(k as f64 * 0.1, Measurements { speed_mps: 5.0 })
                .is_none());
        }
        assert_eq!(c.integral, 0.0, "anti-windup keeps the integrator at zero");
        // Near the target: regulating, output = Kp e + Ki I.
        let tr = c.sample(10.0, Measurements { speed_mps: 19.0 }).unwrap();
        assert_eq!(tr.to, "REGULATING");
        assert!((c.output() - (0.5 * 1.0 + 0.1 * 0.1)).abs() < 1e-12);
        // Well above the target: idle.
        let tr = c.sample(10.1, Measurements { speed_mps: 25.0 }).unwrap();
        assert_eq!((tr.from, tr.to), ("REGULATING", "IDLE"));
        assert_eq!(c.output(), 0.0);
    }

    #[test]
    fn trim_holds_the_given_throttle() {
        let mut c = SpeedController::new(spec());
        c.trim(20.0, 0.37);
        c.sample(0.0, Measurements { speed_mps: 20.0 });
        assert!((c.output() - 0.37).abs() < 1e-12);
    }
}

/// States of the combined-correction wheel-slip controller (seed 002; SD1 benchmark).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlipState {
    Normal,
    Reduce,
    Hold,
    Recover1,
    Recover2,
    Recover3,
}

impl SlipState {
    pub const NAMES: [&'static str; 6] = [
        "NORMAL", "REDUCE", "HOLD", "RECOVER1", "RECOVER2", "RECOVER3",
    ];

    pub fn code(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self.code()]
    }
}

/// What the slip controller measures at a sample.
#[derive(Clone, Copy, Debug)]
pub struct SlipMeasurement {
    /// Circumferential speed u_k = ω r of the measured node [m/s].
    pub circumferential_speed_mps: f64,
    /// Reference speed v_ref,k [m/s].
    pub reference_speed_mps: f64,
}

/// The combined-correction wheel-slip controller exactly as ../shared/benchmarks/single-drive.md
/// specifies it:
///
/// - slip velocity v_s = u − v_ref; acceleration estimate a_k = a_(k−1) + T_s/(τ_f + T_s)
///   ((u_k − u_(k−1))/T_s − a_(k−1)), a_0 = 0, u_(−1) = u_0;
/// - detection when a_k > a_t or v_s,k > v_st;
/// - NORMAL: T = T_dem; on detection T_ref = T_(k−1), REDUCE, and the reduction applies at once;
/// - REDUCE: T = max(0, T − r_d T_s) while detected; the first sample without detection → HOLD
///   (n = 1); HOLD: n counts samples without detection, at n = N_hold → RECOVER1 (rise from the
///   next sample); RECOVER1/2/3: T = min(target, T + r T_s) to 0.80, 0.95 and 1.00 T_ref with
///   r1, r2, r3; a stage whose target is reached moves on from the next sample, a stage whose
///   target is at or below T is skipped at once; reaching T_ref ends the episode: NORMAL;
/// - a detection in HOLD or RECOVERi goes back to REDUCE (T_ref kept, the reduction applies at
///   that sample). Every transition is recorded with the time of its sample.
#[derive(Clone, Debug)]
pub struct SlipController {
    pub spec: SlipControllerSpec,
    state: SlipState,
    torque_nm: f64,
    reference_torque_nm: f64,
    acceleration: f64,
    last_speed: Option<f64>,
    hold_count: u64,
}

/// Parameters of the combined-correction controller (defaults: seed-002 Table 1, SD1).
#[derive(Clone, Debug, PartialEq)]
pub struct SlipControllerSpec {
    pub name: String,
    pub sample_period_s: f64,
    /// Global index of the motor it commands.
    pub motor: usize,
    /// State index of the speed it measures, and the radius that turns it into u = ω r.
    pub speed_state: usize,
    /// State index of the ground speed of the vehicle that carries the drive.
    pub ground_state: usize,
    pub radius_m: f64,
    /// Reference speed: the ground speed (SD1) or the smallest circumferential wheel speed
    /// (seed 002): state indices and radii of the wheels.
    pub reference_wheels: Vec<(usize, f64)>,
    pub demand_nm: f64,
    pub acceleration_threshold_mps2: f64,
    pub slip_threshold_mps: f64,
    pub filter_time_s: f64,
    pub reduction_rate_nmps: f64,
    pub hold_samples: u64,
    pub recovery_rates_nmps: [f64; 3],
}

impl SlipController {
    pub fn new(spec: SlipControllerSpec) -> Self {
        SlipController {
            torque_nm: spec.demand_nm,
            reference_torque_nm: spec.demand_nm,
            spec,
            state: SlipState::Normal,
            acceleration: 0.0,
            last_speed: None,
            hold_count: 0,
        }
    }

    pub fn torque_nm(&self) -> f64 {
        self.torque_nm
    }

    pub fn state(&self) -> SlipState {
        self.state
    }

    fn go(&mut self, to: SlipState, time_s: f64, log: &mut Vec<Transition>) {
        if to != self.state {
            log.push(Transition {
                time_s,
                controller: self.spec.name.clone(),
                from: self.state.name(),
                to: to.name(),
            });
            self.state = to;
        }
    }

    fn target(&self, stage: SlipState) -> f64 {
        let f = match stage {
            SlipState::Recover1 => 0.80,
            SlipState::Recover2 => 0.95,
            _ => 1.0,
        };
        f * self.reference_torque_nm
    }

    /// Enters a recovery stage at time t, skipping every stage whose target is already reached.
    fn enter_recovery(&mut self, stage: SlipState, t: f64, log: &mut Vec<Transition>) {
        let mut s = stage;
        loop {
            self.go(s, t, log);
            if self.torque_nm < self.target(s) {
                return;
            }
            s = match s {
                SlipState::Recover1 => SlipState::Recover2,
                SlipState::Recover2 => SlipState::Recover3,
                _ => {
                    self.go(SlipState::Normal, t, log);
                    self.torque_nm = self.spec.demand_nm;
                    return;
                }
            };
        }
    }

    /// One sample at t_k: measure, filter, detect, update the state machine, output.
    pub fn sample(&mut self, t: f64, m: SlipMeasurement, log: &mut Vec<Transition>) {
        let ts = self.spec.sample_period_s;
        let u = m.circumferential_speed_mps;
        let previous = self.last_speed.unwrap_or(u);
        self.acceleration +=
            ts / (self.spec.filter_time_s + ts) * ((u - previous) / ts - self.acceleration);
        self.last_speed = Some(u);
        let slip = u - m.reference_speed_mps;
        let detected = self.acceleration > self.spec.acceleration_threshold_mps2
            || slip > self.spec.slip_threshold_mps;
        let reduce =
            |c: &mut Self| c.torque_nm = (c.torque_nm - c.spec.reduction_rate_nmps * ts).max(0.0);
        match self.state {
            SlipState::Normal => {
                if detected {
                    self.reference_torque_nm = self.torque_nm;
                    self.go(SlipState::Reduce, t, log);
                    reduce(self);
                } else {
                    self.torque_nm = self.spec.demand_nm;
                }
            }
            SlipState::Reduce => {
                if detected {
                    reduce(self);
                } else {
                    self.go(SlipState::Hold, t, log);
                    self.hold_count = 1;
                    if self.hold_count >= self.spec.hold_samples {
                        self.enter_recovery(SlipState::Recover1, t, log);
                    }
                }
            }
            SlipState::Hold => {
                if detected {
                    self.go(SlipState::Reduce, t, log);
                    reduce(self);
                } else {
                    self.hold_count += 1;
                    if self.hold_count >= self.spec.hold_samples {
                        self.enter_recovery(SlipState::Recover1, t, log);
                    }
                }
            }
            stage @ (SlipState::Recover1 | SlipState::Recover2 | SlipState::Recover3) => {
                if detected {
                    self.go(SlipState::Reduce, t, log);
                    reduce(self);
                } else {
                    let k = stage.code() - SlipState::Recover1.code();
                    let target = self.target(stage);
                    self.torque_nm =
                        (self.torque_nm + self.spec.recovery_rates_nmps[k] * ts).min(target);
                    if self.torque_nm >= target {
                        match stage {
                            SlipState::Recover1 => self.enter_recovery(SlipState::Recover2, t, log),
                            SlipState::Recover2 => self.enter_recovery(SlipState::Recover3, t, log),
                            _ => {
                                self.go(SlipState::Normal, t, log);
                                self.torque_nm = self.spec.demand_nm;
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod slip_tests {
    use super::*;

    fn spec() -> SlipControllerSpec {
        SlipControllerSpec {
            name: "wsc".into(),
            sample_period_s: 1e-3,
            motor: 0,
            speed_state: 0,
            ground_state: 1,
            radius_m: 0.625,
            reference_wheels: Vec::new(),
            demand_nm: 8000.0,
            acceleration_threshold_mps2: 0.5,
            slip_threshold_mps: 1.0,
            filter_time_s: 0.01,
            reduction_rate_nmps: 10_000.0,
            hold_samples: 100,
            recovery_rates_nmps: [3000.0, 1500.0, 600.0],
        }
    }

    fn m(u: f64, v: f64) -> SlipMeasurement {
        SlipMeasurement {
            circumferential_speed_mps: u,
            reference_speed_mps: v,
        }
    }

    /// A scripted slip: detection by slip velocity for 300 samples, then none. The torque
    /// falls by r_d T_s per sample, holds 100 samples, recovers in three ramps, and the
    /// transitions come in the order of the specification.
    #[test]
    fn scripted_episode_follows_the_specification() {
        let mut c = SlipController::new(spec());
        let mut log = Vec::new();
        let mut t = 0.0;
        let mut k = 0u64;
        let mut step = |c: &mut SlipController, slip: f64, log: &mut Vec<Transition>| {
            t = k as f64 * 1e-3;
            c.sample(t, m(20.0 + slip, 20.0), log);
            k += 1;
        };
        step(&mut c, 0.0, &mut log);
        assert_eq!(c.state(), SlipState::Normal);
        for _ in 0..300 {
            step(&mut c, 1.5, &mut log);
        }
        assert_eq!(c.state(), SlipState::Reduce);
        // 300 samples of r_d T_s = 10 N m: 5000 N m, below 80 % of T_ref = 8000 N m.
        assert!((c.torque_nm() - (8000.0 - 300.0 * 10.0)).abs() < 1e-9);
        // The slip is gone, but the filtered acceleration of the step back keeps... none:
        // the step from 21.5 to 20 is a deceleration, so no detection.
        step(&mut c, 0.0, &mut log);
        assert_eq!(c.state(), SlipState::Hold);
        let held = c.torque_nm();
        for _ in 0..98 {
            step(&mut c, 0.0, &mut log);
        }
        assert_eq!(c.state(), SlipState::Hold);
        assert_eq!(c.torque_nm(), held);
        step(&mut c, 0.0, &mut log);
        assert_eq!(
            c.state(),
            SlipState::Recover1,
            "n reaches 100 at the 100th sample without detection"
        );
        assert_eq!(c.torque_nm(), held, "the rise starts at the next sample");
        step(&mut c, 0.0, &mut log);
        assert!((c.torque_nm() - (held + 3.0)).abs() < 1e-9);
        for _ in 0..10_000 {
            step(&mut c, 0.0, &mut log);
            if c.state() == SlipState::Normal {
                break;
            }
        }
        assert_eq!(c.state(), SlipState::Normal);
        assert_eq!(c.torque_nm(), 8000.0);
        let names: Vec<_> = log.iter().map(|t| (t.from, t.to)).collect();
        assert_eq!(
            names,
            [
                ("NORMAL", "REDUCE"),
                ("REDUCE", "HOLD"),
                ("HOLD", "RECOVER1"),
                ("RECOVER1", "RECOVER2"),
                ("RECOVER2", "RECOVER3"),
                ("RECOVER3", "NORMAL"),
            ]
        );
    }

    /// A stage whose target is at or below the torque is skipped at once, and recorded.
    #[test]
    fn reached_stages_are_skipped_and_recorded() {
        let mut s = spec();
        s.hold_samples = 1;
        s.reduction_rate_nmps = 100_000.0; // 100 N m per sample
        let mut c = SlipController::new(s);
        let mut log = Vec::new();
        c.sample(0.0, m(20.0, 20.0), &mut log);
        c.sample(0.001, m(21.5, 20.0), &mut log); // detection: 7900 N m, T_ref = 8000
        c.sample(0.002, m(20.0, 20.0), &mut log); // HOLD with n = 1 = N_hold → RECOVER1 ...
                                                  // 7900 ≥ 0.95 · 8000 = 7600: RECOVER1 and RECOVER2 are skipped at once.
        assert_eq!(c.state(), SlipState::Recover3);
        let at_002: Vec<_> = log
            .iter()
            .filter(|t| t.time_s == 0.002)
            .map(|t| t.to)
            .collect();
        assert_eq!(at_002, ["HOLD", "RECOVER1", "RECOVER2", "RECOVER3"]);
    }

    /// The acceleration estimate is the specified first-order filter of the speed differences.
    #[test]
    fn acceleration_filter_and_detection_threshold() {
        let mut c = SlipController::new(spec());
        let mut log = Vec::new();
        // u rises by 1 mm/s per 1 ms sample: 1 m/s², filtered with τ_f = 10 ms.
        let mut a = 0.0;
        for k in 0..40 {
            c.sample(k as f64 * 1e-3, m(20.0 + 1e-3 * k as f64, 20.0), &mut log);
            if k > 0 {
                a += 1e-3 / (0.01 + 1e-3) * (1.0 - a);
            }
            assert!((c.acceleration - a).abs() < 1e-9);
        }
        // a crosses 0.5 m/s² after ln(2)/ln(11/10) ≈ 7.3 samples: the 8th rise detects.
        assert_eq!(log[0].to, "REDUCE");
        assert!((log[0].time_s - 0.008).abs() < 1e-12, "{}", log[0].time_s);
    }
}

//! Discrete controllers: plain Rust state machines called at their sample instants between
//! integration segments; their outputs are held (zero-order hold) until the next sample.

use crate::rng::SplitMix64;
use crate::scenario::{Schedule, SpeedControllerSpec};

/// A state change of a controller, as summary.json reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    pub time_s: f64,
    pub controller: String,
    pub from: &'static str,
    pub to: &'static str,
}

/// A state of a controller, by the name its transitions are logged with.
pub trait ControllerState: Copy + PartialEq {
    fn state_name(self) -> &'static str;
}

/// Moves `state` to `to` at `time_s`, logging the change of controller `controller` if there
/// is one.
pub fn change_state<S: ControllerState>(
    state: &mut S,
    to: S,
    time_s: f64,
    controller: &str,
    log: &mut Vec<Transition>,
) {
    if to != *state {
        log.push(Transition {
            time_s,
            controller: controller.to_string(),
            from: state.state_name(),
            to: to.state_name(),
        });
        *state = to;
    }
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
    sensors: Sensors,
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
    /// Whether the demand follows a vehicle control unit (else `demand_nm` stays).
    pub follows_demand: bool,
    pub sensor: SensorSpec,
}

/// What a drive control unit's speed sensors make of the true speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorSpec {
    /// Resolution of a wheel's angular speed [rad/s]: a pulse count over one sample,
    /// 2π/(pulses per revolution × T_s); 0 for none.
    pub resolution_radps: f64,
    /// Standard deviation of white Gaussian noise on a circumferential speed [m/s].
    pub noise_mps: f64,
    /// Standard deviation of the noise on the ground speed (radar) [m/s].
    pub ground_noise_mps: f64,
    pub seed: u64,
}

impl SensorSpec {
    /// Exact measurement.
    pub const IDEAL: SensorSpec = SensorSpec {
        resolution_radps: 0.0,
        noise_mps: 0.0,
        ground_noise_mps: 0.0,
        seed: 0,
    };
}

/// The speed sensors of one controller: quantisation and noise, deterministic for the seed.
#[derive(Clone, Debug)]
pub struct Sensors {
    spec: SensorSpec,
    rng: SplitMix64,
}

impl Sensors {
    pub fn new(spec: SensorSpec) -> Sensors {
        Sensors {
            rng: SplitMix64(spec.seed),
            spec,
        }
    }

    /// The measured circumferential speed of a wheel turning at ω with radius r [m/s]:
    /// r·q·round(ω/q) + σ n, q the resolution, n standard normal.
    pub fn wheel(&mut self, omega_radps: f64, radius_m: f64) -> f64 {
        let q = self.spec.resolution_radps;
        let w = if q > 0.0 {
            (omega_radps / q).round() * q
        } else {
            omega_radps
        };
        let mut u = w * radius_m;
        if self.spec.noise_mps > 0.0 {
            u += self.spec.noise_mps * self.rng.next_normal();
        }
        u
    }

    /// The measured ground speed [m/s].
    pub fn ground(&mut self, speed_mps: f64) -> f64 {
        if self.spec.ground_noise_mps > 0.0 {
            speed_mps + self.spec.ground_noise_mps * self.rng.next_normal()
        } else {
            speed_mps
        }
    }
}

impl SlipController {
    pub fn new(spec: SlipControllerSpec) -> Self {
        SlipController {
            sensors: Sensors::new(spec.sensor),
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

    /// What the controller's sensors give at state y: the measured node's circumferential
    /// speed, and the ground speed or the smallest measured wheel speed as the reference.
    pub fn measure(&mut self, y: &[f64]) -> SlipMeasurement {
        let sp = &self.spec;
        let reference = if sp.reference_wheels.is_empty() {
            self.sensors.ground(y[sp.ground_state])
        } else {
            let mut m = f64::INFINITY;
            for &(i, r) in &sp.reference_wheels {
                m = m.min(self.sensors.wheel(y[i], r));
            }
            m
        };
        SlipMeasurement {
            circumferential_speed_mps: self.sensors.wheel(y[sp.speed_state], sp.radius_m),
            reference_speed_mps: reference,
        }
    }

    /// A new torque demand from the vehicle control unit, for the samples from now on.
    pub fn set_demand(&mut self, demand_nm: f64) {
        self.spec.demand_nm = demand_nm;
    }

    pub fn state(&self) -> SlipState {
        self.state
    }

    fn go(&mut self, to: SlipState, time_s: f64, log: &mut Vec<Transition>) {
        change_state(&mut self.state, to, time_s, &self.spec.name, log);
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

/// States of the vehicle control unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VehicleState {
    /// No tractive-force demand.
    Idle,
    /// The demand goes to the drives as asked.
    Traction,
    /// A slip-velocity limit holds back at least one axle.
    Limiting,
}

impl VehicleState {
    pub const NAMES: [&'static str; 3] = ["IDLE", "TRACTION", "LIMITING"];

    pub fn code(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self.code()]
    }
}

impl ControllerState for VehicleState {
    fn state_name(self) -> &'static str {
        self.name()
    }
}

impl ControllerState for SlipState {
    fn state_name(self) -> &'static str {
        self.name()
    }
}

/// One axle (drive control unit) of a vehicle control unit.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleAxle {
    /// Global index of the motor it commands.
    pub motor: usize,
    /// Tractive force per motor torque in the steady drive, s/r [1/m] (s the speed ratio of
    /// motor to wheel, r the wheel radius).
    pub force_per_torque_pm: f64,
    /// Its share of the demand (normalised over the unit's axles).
    pub share: f64,
    /// State index of the measured wheel speed, its radius, and the ground speed's state.
    pub speed_state: usize,
    pub radius_m: f64,
    pub ground_state: usize,
    /// The slip-velocity limit below the limiting speed [m/s], if any.
    pub slip_limit_mps: Option<f64>,
}

/// Parameters of a vehicle control unit.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleControlSpec {
    pub name: String,
    pub sample_period_s: f64,
    /// The driver's tractive-force demand over time \[N\]: notches as steps, ramps as slopes.
    pub force: Schedule,
    /// The tractive-effort cap over speed, (speed m/s, force N), linear between points.
    pub max_force: Vec<(f64, f64)>,
    /// The cap over the front's position on the line, (position m, force N), linear between
    /// points (a section to run through at reduced traction).
    pub position_force: Vec<(f64, f64)>,
    /// Target speed and taper width [m/s]: the demand falls linearly to zero over the taper
    /// below the target.
    pub target: Option<(f64, f64)>,
    pub axles: Vec<VehicleAxle>,
    /// Below this ground speed the slip limits act [m/s].
    pub limit_below_mps: f64,
    /// PI gains of the slip limiter: torque reduction per slip excess [N m s/m] and per
    /// integrated excess [N m/m].
    pub gain_p: f64,
    pub gain_i: f64,
    pub sensor: SensorSpec,
}

/// The vehicle control unit (seed 000's VCU and DCUs): the driver's tractive-force demand,
/// capped over speed and tapered to a target speed, split over the axles by their shares and
/// turned into motor torques T = F_k/(s/r); below `limit_below` each axle's slip velocity is
/// held to its limit by a PI reduction of its torque, R = clamp(K_p e + K_i ∫e, 0, T) with
/// e = v_s − v_lim and ∫e kept non-negative (seed 000: below 6 km/h, 1.08 km/h on the first
/// and 0.72 km/h on the second wheelset).
#[derive(Clone, Debug)]
pub struct VehicleControl {
    pub spec: VehicleControlSpec,
    state: VehicleState,
    force_n: f64,
    integral: Vec<f64>,
    torques_nm: Vec<f64>,
    sensors: Sensors,
}

impl VehicleControl {
    pub fn new(spec: VehicleControlSpec) -> Self {
        let n = spec.axles.len();
        VehicleControl {
            sensors: Sensors::new(spec.sensor),
            spec,
            state: VehicleState::Idle,
            force_n: 0.0,
            integral: vec![0.0; n],
            torques_nm: vec![0.0; n],
        }
    }

    pub fn state(&self) -> VehicleState {
        self.state
    }

    /// The tractive-force demand after the speed cap and the target taper \[N\].
    pub fn force_n(&self) -> f64 {
        self.force_n
    }

    /// The torque command of each axle's motor [N m].
    pub fn torques_nm(&self) -> &[f64] {
        &self.torques_nm
    }

    /// One sample at t with the state y.
    pub fn sample(&mut self, t: f64, y: &[f64], log: &mut Vec<Transition>) {
        let sp = &self.spec;
        let ts = sp.sample_period_s;
        let v = self.sensors.ground(y[super::system::V]);
        let mut f = sp.force.value(t);
        if !sp.max_force.is_empty() {
            f = f.min(crate::interp::linear(&sp.max_force, v.abs()));
        }
        if !sp.position_force.is_empty() {
            f = f.min(crate::interp::linear(
                &sp.position_force,
                y[super::system::X],
            ));
        }
        if let Some((target, taper)) = sp.target {
            f *= ((target - v) / taper).clamp(0.0, 1.0);
        }
        self.force_n = f;
        let total_share: f64 = sp.axles.iter().map(|a| a.share).sum();
        let mut limiting = false;
        for (k, a) in sp.axles.iter().enumerate() {
            let demand = f * a.share / total_share / a.force_per_torque_pm;
            let mut torque = demand;
            match a.slip_limit_mps {
                Some(limit) if v < sp.limit_below_mps => {
                    let u = self.sensors.wheel(y[a.speed_state], a.radius_m);
                    let e = u - self.sensors.ground(y[a.ground_state]) - limit;
                    self.integral[k] = (self.integral[k] + ts * e).max(0.0);
                    let r = (sp.gain_p * e + sp.gain_i * self.integral[k]).clamp(0.0, demand);
                    torque -= r;
                    limiting |= r > 0.0;
                }
                _ => self.integral[k] = 0.0,
            }
            self.torques_nm[k] = torque;
        }
        let to = if f <= 0.0 {
            VehicleState::Idle
        } else if limiting {
            VehicleState::Limiting
        } else {
            VehicleState::Traction
        };
        change_state(&mut self.state, to, t, &self.spec.name, log);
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
            follows_demand: false,
            sensor: SensorSpec::IDEAL,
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

#[cfg(test)]
mod vehicle_tests {
    use super::*;

    /// Two axles of force_per_torque 5 1/m; state y = [x, v, ω1, ω2] with r = 0.5 m.
    fn unit(limit: Option<f64>) -> VehicleControl {
        let axle = |k: usize, share: f64| VehicleAxle {
            motor: k,
            force_per_torque_pm: 5.0,
            share,
            speed_state: 2 + k,
            radius_m: 0.5,
            ground_state: 1,
            slip_limit_mps: limit,
        };
        VehicleControl::new(VehicleControlSpec {
            name: "vcu".into(),
            sample_period_s: 0.01,
            force: Schedule {
                points: vec![(0.0, 0.0), (1.0, 0.0), (1.0, 100e3)],
            },
            max_force: vec![(0.0, 80e3), (10.0, 80e3), (20.0, 40e3)],
            position_force: vec![(100.0, 1e9), (110.0, 10e3)],
            target: Some((30.0, 2.0)),
            axles: vec![axle(0, 1.0), axle(1, 3.0)],
            limit_below_mps: 6.0 / 3.6,
            gain_p: 1e4,
            gain_i: 1e5,
            sensor: SensorSpec::IDEAL,
        })
    }

    #[test]
    fn demand_is_capped_tapered_and_split() {
        let mut c = unit(None);
        let mut log = Vec::new();
        c.sample(0.5, &[0.0, 5.0, 10.0, 10.0], &mut log);
        assert_eq!(
            (c.state(), c.torques_nm()),
            (VehicleState::Idle, &[0.0, 0.0][..])
        );
        // The notch at 1 s: 100 kN capped to 80 kN at 5 m/s, split 1:3, T = F/5.
        c.sample(1.0, &[0.0, 5.0, 10.0, 10.0], &mut log);
        assert_eq!(c.state(), VehicleState::Traction);
        assert_eq!(c.torques_nm(), &[4000.0, 12000.0]);
        // At 15 m/s the cap is 60 kN; at 29 m/s the taper leaves half of the 40 kN cap.
        c.sample(1.01, &[0.0, 15.0, 30.0, 30.0], &mut log);
        assert!((c.force_n() - 60e3).abs() < 1e-9);
        c.sample(1.02, &[0.0, 29.0, 58.0, 58.0], &mut log);
        assert!((c.force_n() - 20e3).abs() < 1e-9);
        // Past 110 m on the line the position cap holds it to 10 kN.
        c.sample(1.03, &[120.0, 5.0, 10.0, 10.0], &mut log);
        assert!((c.force_n() - 10e3).abs() < 1e-9);
        assert_eq!(
            log.iter().map(|t| (t.from, t.to)).collect::<Vec<_>>(),
            [("IDLE", "TRACTION")]
        );
    }

    #[test]
    fn the_slip_limit_reduces_the_torque_below_its_speed_only() {
        let mut c = unit(Some(0.3));
        let mut log = Vec::new();
        // v = 1 m/s < 6 km/h; axle 1 slips 0.5 m/s (excess 0.2), axle 2 0.1 m/s.
        let y = [0.0, 1.0, 3.0, 2.2];
        c.sample(1.0, &y, &mut log);
        let e: f64 = 0.2;
        let first = 1e4 * e + 1e5 * 0.01 * e;
        assert!(
            (c.torques_nm()[0] - (4000.0 - first)).abs() < 1e-9,
            "{:?}",
            c.torques_nm()
        );
        assert_eq!(c.torques_nm()[1], 12000.0);
        assert_eq!(c.state(), VehicleState::Limiting);
        // The integral grows while the excess lasts; the reduction never exceeds the demand.
        for k in 1..500 {
            c.sample(1.0 + 0.01 * k as f64, &y, &mut log);
        }
        assert_eq!(c.torques_nm()[0], 0.0);
        // Above 6 km/h the limit is off and the integral is cleared.
        c.sample(6.0, &[0.0, 2.0, 5.0, 4.0], &mut log);
        assert_eq!(c.torques_nm(), &[4000.0, 12000.0]);
        assert_eq!(c.state(), VehicleState::Traction);
    }

    /// A pulse-count sensor rounds ω to its resolution; noise has the given deviation and is
    /// the same for the same seed.
    #[test]
    fn sensors_quantise_and_add_seeded_noise() {
        let mut s = Sensors::new(SensorSpec {
            resolution_radps: 0.25,
            ..SensorSpec::IDEAL
        });
        assert_eq!(s.wheel(10.1, 0.5), 5.0);
        assert_eq!(s.wheel(10.2, 0.5), 5.125);
        let spec = SensorSpec {
            noise_mps: 0.02,
            seed: 7,
            ..SensorSpec::IDEAL
        };
        let (mut a, mut b) = (Sensors::new(spec), Sensors::new(spec));
        let xs: Vec<f64> = (0..20000).map(|_| a.wheel(10.0, 0.5) - 5.0).collect();
        assert_eq!(
            xs[..10],
            (0..10)
                .map(|_| b.wheel(10.0, 0.5) - 5.0)
                .collect::<Vec<_>>()[..]
        );
        let sd = (xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64).sqrt();
        assert!((sd / 0.02 - 1.0).abs() < 0.03, "{sd}");
    }
}

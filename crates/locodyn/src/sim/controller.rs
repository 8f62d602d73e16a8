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

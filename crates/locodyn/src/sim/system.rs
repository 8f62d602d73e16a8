//! The assembled ODE system: components own slices of one flat state vector.
//!
//! Layout: the train's position x and speed v; one tractive-force state per traction unit with a
//! response lag; then the energy-ledger quadratures (work of traction, dissipation of running and
//! curve resistance, work of gravity), integrated by the same solver as the dynamics so that the
//! ledger closes to the integration tolerance.

use crate::real::Real;
use crate::scenario::{Scenario, Schedule};
use crate::track::CurveResistance;
use crate::train::{PointMassTrain, TrainForces};

/// Index of the front position x [m].
pub const X: usize = 0;
/// Index of the speed v [m/s].
pub const V: usize = 1;

/// Energy-ledger quadratures, in order after the dynamic states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LedgerTerm {
    /// ∫ F_T v dt: work of the tractive force.
    TractionWork,
    /// ∫ F_R v dt: dissipation of running and starting resistance.
    ResistanceDissipation,
    /// ∫ F_C v dt: dissipation of curve resistance.
    CurveDissipation,
    /// −∫ F_G v dt: work of gravity.
    GravityWork,
}

impl LedgerTerm {
    pub const ALL: [LedgerTerm; 4] = [
        LedgerTerm::TractionWork,
        LedgerTerm::ResistanceDissipation,
        LedgerTerm::CurveDissipation,
        LedgerTerm::GravityWork,
    ];
    pub fn key(self) -> &'static str {
        match self {
            LedgerTerm::TractionWork => "traction_work_j",
            LedgerTerm::ResistanceDissipation => "resistance_dissipation_j",
            LedgerTerm::CurveDissipation => "curve_resistance_dissipation_j",
            LedgerTerm::GravityWork => "gravity_work_j",
        }
    }
}

/// Held inputs from the discrete controllers (zero-order hold between samples).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    /// Upper limit of the throttle set by the controllers (1 without a controller).
    pub throttle_limit: f64,
}

impl Default for Inputs {
    fn default() -> Self {
        Inputs {
            throttle_limit: 1.0,
        }
    }
}

#[derive(Clone, Debug)]
struct TractionSlot {
    vehicle: usize,
    /// State index of the lagged force, if the unit has a response time.
    state: Option<usize>,
}

/// The continuous-time system of a scenario.
#[derive(Clone, Debug)]
pub struct System {
    pub train: PointMassTrain,
    traction: Vec<TractionSlot>,
    throttle: Schedule,
    ledger_start: usize,
    n: usize,
    state_names: Vec<String>,
    nominal: Vec<f64>,
}

/// Names of the signals every run records, in column order (controllers add theirs).
pub const BASE_SIGNALS: [&str; 11] = [
    "t_s",
    "x_m",
    "v_mps",
    "a_mps2",
    "gradient_permille",
    "curvature_1pm",
    "tractive_force_total_n",
    "resistance_force_n",
    "curve_resistance_force_n",
    "gravity_force_n",
    "throttle",
];

impl System {
    pub fn new(sc: &Scenario) -> System {
        let t = &sc.train;
        let curve = CurveResistance::new(&sc.track, t.curve_resistance);
        let train = PointMassTrain::new(
            t.vehicles.clone(),
            sc.constants.g,
            sc.track.clone(),
            curve,
            t.standstill_speed_mps,
            sc.rail.clone(),
        );
        let mut state_names = vec!["x_m".to_string(), "v_mps".to_string()];
        let mut nominal = vec![1.0, 1.0];
        let mut traction = Vec::new();
        for (i, tc) in train.traction_units() {
            let state = (tc.response_time_s > 0.0).then(|| {
                state_names.push(format!("traction{}_force_n", traction.len() + 1));
                nominal.push(tc.max_force_n);
                state_names.len() - 1
            });
            traction.push(TractionSlot { vehicle: i, state });
        }
        let ledger_start = state_names.len();
        let energy_scale = 0.5 * train.effective_mass_kg * 10.0f64.powi(2);
        for term in LedgerTerm::ALL {
            state_names.push(term.key().to_string());
            nominal.push(energy_scale);
        }
        System {
            n: state_names.len(),
            train,
            traction,
            throttle: sc.driver.throttle.clone(),
            ledger_start,
            state_names,
            nominal,
        }
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Names of the states, for messages about numerical trouble.
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// A magnitude per state: absolute tolerance = atol × nominal.
    pub fn nominal(&self) -> &[f64] {
        &self.nominal
    }

    pub fn ledger_index(&self, term: LedgerTerm) -> usize {
        self.ledger_start + term as usize
    }

    /// Indices of the states a steady-state solve may change: the traction lags.
    pub fn free_states(&self) -> Vec<usize> {
        self.traction.iter().filter_map(|s| s.state).collect()
    }

    /// Times where the right-hand side has a kink or a step in time.
    pub fn time_breakpoints(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.throttle.breakpoints().collect();
        if self.has_adhesion_limits() {
            v.extend(self.train.rail.time_breakpoints());
        }
        v
    }

    fn has_adhesion_limits(&self) -> bool {
        self.traction.iter().any(|s| {
            self.train.vehicles[s.vehicle]
                .traction
                .as_ref()
                .is_some_and(|t| t.adhesion.is_some())
        })
    }

    /// The names of the signals, in column order (controllers add theirs).
    pub fn signal_names(&self) -> Vec<String> {
        let mut v: Vec<String> = BASE_SIGNALS.iter().map(|s| s.to_string()).collect();
        if self.has_adhesion_limits() {
            v.push("adhesion_limit_n".into());
        }
        v
    }

    /// The number of signals [`System::signals`] writes.
    pub fn signal_count(&self) -> usize {
        BASE_SIGNALS.len() + usize::from(self.has_adhesion_limits())
    }

    /// Total adhesion limit [N] of the units that have one.
    fn adhesion_limit_total(&self, t: f64, y: &[f64]) -> f64 {
        self.traction
            .iter()
            .filter_map(|s| self.train.adhesion_limit(s.vehicle, t, y[X], y[V]))
            .sum()
    }

    /// Throttle command at t: the driver's schedule, capped by the controllers.
    #[inline]
    pub fn throttle(&self, t: f64, inputs: &Inputs) -> f64 {
        self.throttle
            .value(t)
            .min(inputs.throttle_limit)
            .clamp(0.0, 1.0)
    }

    /// Total tractive force; writes the lag states' derivatives when `dy` is given.
    #[inline]
    fn traction<S: Real>(&self, t: f64, y: &[S], u: f64, mut dy: Option<&mut [S]>) -> S {
        let v = y[V];
        let mut total = S::zero();
        for slot in &self.traction {
            let tc = self.train.vehicles[slot.vehicle]
                .traction
                .as_ref()
                .expect("slot of a traction unit");
            let mut available = tc.available(v);
            if let Some(limit) = self.train.adhesion_limit(slot.vehicle, t, y[X].re(), v) {
                available = crate::real::min(available, limit);
            }
            let command = available * u;
            match slot.state {
                Some(i) => {
                    if let Some(dy) = dy.as_deref_mut() {
                        dy[i] = (command - y[i]) / tc.response_time_s;
                    }
                    total += y[i];
                }
                None => total += command,
            }
        }
        total
    }

    /// The forces at state y.
    #[inline]
    pub fn forces<S: Real>(&self, t: f64, y: &[S], inputs: &Inputs) -> TrainForces<S> {
        let u = self.throttle(t, inputs);
        let f = self.traction(t, y, u, None);
        self.train.forces(y[X], y[V], f)
    }

    /// dy/dt = f(t, y) with the held inputs. Allocates nothing.
    #[inline]
    pub fn rhs<S: Real>(&self, t: f64, y: &[S], inputs: &Inputs, dy: &mut [S]) {
        let u = self.throttle(t, inputs);
        let f_t = self.traction(t, y, u, Some(dy));
        let v = y[V];
        let forces = self.train.forces(y[X], v, f_t);
        dy[X] = v;
        dy[V] = forces.net() / self.train.effective_mass_kg;
        let l = self.ledger_start;
        dy[l] = forces.traction * v;
        dy[l + 1] = forces.resistance * v;
        dy[l + 2] = forces.curve_resistance * v;
        dy[l + 3] = -(forces.gravity * v);
    }

    /// Writes the signals of [`System::signal_names`] at (t, y) into `out`.
    pub fn signals(&self, t: f64, y: &[f64], inputs: &Inputs, out: &mut [f64]) {
        let forces = self.forces(t, y, inputs);
        let x = y[X];
        out[0] = t;
        out[1] = x;
        out[2] = y[V];
        out[3] = forces.net() / self.train.effective_mass_kg;
        out[4] = 1000.0 * self.train.track.gradient(x);
        out[5] = self.train.track.curvature(x);
        out[6] = forces.traction;
        out[7] = forces.resistance;
        out[8] = forces.curve_resistance;
        out[9] = forces.gravity;
        out[10] = self.throttle(t, inputs);
        if self.has_adhesion_limits() {
            out[11] = self.adhesion_limit_total(t, y);
        }
    }
}

//! The simulation loop: diffsol integrates the assembled system between breakpoints; the
//! discrete controllers run at their sample instants with zero-order hold; the recorder samples
//! the solver's dense output on a fixed grid into preallocated column buffers.
//!
//! Breakpoints are integration stops: every controller sample instant and every kink or step of
//! the driver's schedule. At each stop the controllers update their held outputs and the solver
//! restarts from the current state with a fresh derivative (one-step methods restart cheaply;
//! BDF falls back to order one, see docs/kernel.md). Stop conditions on distance and speed are
//! roots of diffsol's event function, located to solver precision.

mod equations;
mod fixed;
mod linear;
mod rosenbrock;

use std::cell::{Cell, RefCell};
use std::ops::ControlFlow;
use std::time::Instant;

use diffsol::{
    FaerSparseMat, NalgebraLU, NalgebraMat, OdeBuilder, OdeEquations, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};
use num_dual::Dual64;

use self::equations::Equations;
use self::linear::DiagonalPivotLu;
use super::adhesion::{AdhesionController, AdhesionControllerSpec, AdhesionPlant, AdhesionState};
use super::controller::{
    Measurements, SlipController, SlipControllerSpec, SpeedController, Transition, VehicleAxle,
    VehicleControl, VehicleControlSpec, VehicleState,
};
use super::dependencies::jacobian_entries;
use super::ledger::EnergyLedger;
use super::steady::{self, SteadyUnknown};
use super::system::{Inputs, SignalBuffers, System, V, X};
use crate::codegen::{CompiledRhs, CompiledSignals, InRun};
use crate::scenario::{
    ControllerSpec, Initialisation, Located, Scenario, SlipReference, SolverMethod,
};

/// Why a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum StopReason {
    Time,
    Distance,
    Speed,
    /// Numerical trouble; everything recorded up to it is kept.
    Failure(Failure),
    /// The caller asked the run to stop (its `progress` returned `Break`); everything recorded
    /// up to it is kept.
    Interrupted,
}

impl StopReason {
    pub fn name(&self) -> &'static str {
        match self {
            StopReason::Time => "time",
            StopReason::Distance => "distance",
            StopReason::Speed => "speed",
            StopReason::Failure(_) => "failure",
            StopReason::Interrupted => "interrupted",
        }
    }
}

/// What went wrong, when, and in which state.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    pub time_s: f64,
    pub state: Option<String>,
    pub message: String,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "at t = {:.6} s: {}", self.time_s, self.message)?;
        if let Some(s) = &self.state {
            write!(f, " (state `{s}`)")?;
        }
        Ok(())
    }
}

/// The recorded time series, column by column in one buffer: column i holds its samples at
/// `values[i * room..i * room + len]`, with room for `room` samples a column. A sample is
/// stored with one write per column, without a capacity check per column; a full buffer is
/// laid out again with twice the room.
#[derive(Clone, Debug, Default)]
pub struct TimeSeries {
    pub names: Vec<String>,
    values: Vec<f64>,
    room: usize,
    len: usize,
}

impl TimeSeries {
    /// An empty series of the named columns, with room for `capacity` samples before it grows.
    pub fn new(names: Vec<String>, capacity: usize) -> TimeSeries {
        let room = capacity.max(1);
        TimeSeries {
            // Zeroed pages come from the system untouched, as with a reserved capacity.
            values: vec![0.0; names.len() * room],
            names,
            room,
            len: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The samples of column `i` (in the order of `names`).
    pub fn column_at(&self, i: usize) -> &[f64] {
        &self.values[i * self.room..i * self.room + self.len]
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.column_at(i))
    }

    /// Appends one sample: column i takes `row[i]`.
    fn push(&mut self, row: impl Iterator<Item = f64>) {
        if self.len == self.room {
            self.grow();
        }
        let len = self.len;
        for (column, value) in self.values.chunks_exact_mut(self.room).zip(row) {
            column[len] = value;
        }
        self.len += 1;
    }

    /// Twice the room, each column's samples copied to its new place.
    fn grow(&mut self) {
        let room = 2 * self.room.max(1);
        let mut values = vec![0.0; self.names.len() * room];
        for i in 0..self.names.len() {
            values[i * room..i * room + self.len].copy_from_slice(self.column_at(i));
        }
        self.values = values;
        self.room = room;
    }
}

/// Counters of the numerical work.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SolverStats {
    pub steps: usize,
    pub rejected_steps: usize,
    pub rhs_evaluations: u64,
    /// Of the right-hand side evaluations, those done by the compiled code (`codegen`).
    pub compiled_evaluations: u64,
    pub jacobian_vector_products: u64,
    pub linear_solver_setups: usize,
    pub restarts: usize,
}

/// Everything a run produces.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub stop: StopReason,
    pub final_time_s: f64,
    pub initial_state: Vec<f64>,
    pub final_state: Vec<f64>,
    pub state_names: Vec<String>,
    pub series: TimeSeries,
    pub transitions: Vec<Transition>,
    pub ledger: EnergyLedger,
    pub stats: SolverStats,
    /// Wall time of the simulation loop only (solver, models, controllers, recording).
    pub wall_time_s: f64,
    /// Wall time of tracing and compiling the right-hand side before the loop (0 without).
    pub codegen_time_s: f64,
    /// Controllers and the names of their state codes, as recorded in `<name>_state`.
    pub controller_states: Vec<(String, Vec<&'static str>)>,
}

/// A scenario that cannot be started.
#[derive(Clone, Debug, PartialEq)]
pub struct SetupError(pub String);

impl std::fmt::Display for SetupError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SetupError {}

/// The discrete controllers of a run.
struct Controllers {
    speed: Vec<SpeedController>,
    vehicle: Vec<VehicleControl>,
    slip: Vec<SlipController>,
    adhesion: Vec<AdhesionController>,
    /// Next sample index of each controller: speed controllers, vehicle control units, slip
    /// controllers, adhesion controllers.
    next: Vec<u64>,
    /// Their sample periods [s], in the same order (gathered once: the fixed-step loops ask
    /// for the next sample instant at every step).
    periods_s: Vec<f64>,
    /// The inputs without controllers (the motors' scenario torques).
    base: Inputs,
    /// The torque demand of every motor: the scenario's, or a vehicle control unit's; a slip
    /// controller on the motor modulates it.
    demand: Vec<f64>,
}

impl Controllers {
    fn new(specs: &[ControllerSpec], system: &System) -> Result<Controllers, SetupError> {
        let mut speed = Vec::new();
        let mut vehicle = Vec::new();
        let mut slip = Vec::new();
        let mut adhesion = Vec::new();
        let base = system.default_inputs();
        for s in specs {
            match s {
                ControllerSpec::Adhesion(d) => {
                    let missing =
                        |what: &str| SetupError(format!("controller `{}`: no {what}", d.name));
                    let motor = system
                        .motor_index(&d.motor)
                        .ok_or_else(|| missing("motor"))?;
                    let speed_ratio = system.speed_ratio(motor, &d.speed_node).ok_or_else(|| {
                        SetupError(format!(
                            "controller `{}`: node `{}` is not joined to motor `{}` by the springs of its drive",
                            d.name, d.speed_node, d.motor
                        ))
                    })?;
                    let (inertia_kgm2, wheel_load_n) = system
                        .reflected_inertia_and_load(&d.speed_node)
                        .ok_or_else(|| missing("node"))?;
                    adhesion.push(AdhesionController::new(AdhesionControllerSpec {
                        name: d.name.clone(),
                        sample_period_s: d.sample_period_s,
                        plant: AdhesionPlant {
                            motor,
                            speed_state: system
                                .node_speed_index(&d.speed_node)
                                .ok_or_else(|| missing("node"))?,
                            radius_m: d.radius_m,
                            ground_state: system
                                .ground_speed_index(&d.speed_node)
                                .ok_or_else(|| missing("node"))?,
                            speed_ratio,
                            inertia_kgm2,
                            wheel_load_n,
                        },
                        seeker: d.seeker.clone(),
                        demand_nm: d.demand_nm.unwrap_or(base.motor_torque_nm[motor]),
                        follows_demand: false,
                        min_slip_mps: d.min_slip_mps,
                        max_slip_mps: d.max_slip_mps,
                        initial_slip_mps: d.initial_slip_mps,
                        gain_p: d.gain_p,
                        gain_i: d.gain_i,
                        sensor: d.sensor,
                    }));
                }
                ControllerSpec::Speed(s) => speed.push(SpeedController::new(s.clone())),
                ControllerSpec::Vehicle(d) => {
                    let mut axles = Vec::new();
                    for a in &d.axles {
                        let missing =
                            |what: &str| SetupError(format!("controller `{}`: no {what}", d.name));
                        let motor = system
                            .motor_index(&a.motor)
                            .ok_or_else(|| missing("motor"))?;
                        let ratio = system.speed_ratio(motor, &a.node).ok_or_else(|| {
                            SetupError(format!(
                                "controller `{}`: node `{}` is not joined to motor `{}` by the springs of its drive",
                                d.name, a.node, a.motor
                            ))
                        })?;
                        axles.push(VehicleAxle {
                            motor,
                            force_per_torque_pm: ratio / a.radius_m,
                            share: a.share,
                            speed_state: system
                                .node_speed_index(&a.node)
                                .ok_or_else(|| missing("node"))?,
                            radius_m: a.radius_m,
                            ground_state: system
                                .ground_speed_index(&a.node)
                                .ok_or_else(|| missing("node"))?,
                            slip_limit_mps: a.slip_limit_mps,
                        });
                    }
                    vehicle.push(VehicleControl::new(VehicleControlSpec {
                        name: d.name.clone(),
                        sample_period_s: d.sample_period_s,
                        force: d.force.clone(),
                        max_force: d.max_force.clone(),
                        position_force: d.position_force.clone(),
                        target: d.target,
                        axles,
                        limit_below_mps: d.limit_below_mps,
                        gain_p: d.gain_p,
                        gain_i: d.gain_i,
                        sensor: d.sensor,
                    }));
                }
                ControllerSpec::Slip(d) => {
                    let missing =
                        |what: &str| SetupError(format!("controller `{}`: no {what}", d.name));
                    let motor = system
                        .motor_index(&d.motor)
                        .ok_or_else(|| missing("motor"))?;
                    let speed_state = system
                        .node_speed_index(&d.speed_node)
                        .ok_or_else(|| missing("node"))?;
                    let reference_wheels = match &d.reference {
                        SlipReference::Ground => Vec::new(),
                        SlipReference::MinWheel(names) => names
                            .iter()
                            .map(|w| system.wheel_speed(w).ok_or_else(|| missing("wheel")))
                            .collect::<Result<_, _>>()?,
                    };
                    let ground_state = system
                        .ground_speed_index(&d.speed_node)
                        .ok_or_else(|| missing("node"))?;
                    slip.push(SlipController::new(SlipControllerSpec {
                        name: d.name.clone(),
                        sample_period_s: d.sample_period_s,
                        motor,
                        speed_state,
                        ground_state,
                        radius_m: d.radius_m,
                        reference_wheels,
                        demand_nm: d.demand_nm.unwrap_or(base.motor_torque_nm[motor]),
                        acceleration_threshold_mps2: d.acceleration_threshold_mps2,
                        slip_threshold_mps: d.slip_threshold_mps,
                        filter_time_s: d.filter_time_s,
                        reduction_rate_nmps: d.reduction_rate_nmps,
                        hold_samples: (d.hold_time_s / d.sample_period_s).round() as u64,
                        recovery_rates_nmps: d.recovery_rates_nmps,
                        follows_demand: false,
                        sensor: d.sensor,
                    }));
                }
            }
        }
        // A slip controller without a demand of its own follows the unit commanding its motor.
        for (c, s) in slip.iter_mut().zip(specs.iter().filter_map(|s| match s {
            ControllerSpec::Slip(d) => Some(d),
            _ => None,
        })) {
            let commanded = vehicle
                .iter()
                .any(|v| v.spec.axles.iter().any(|a| a.motor == c.spec.motor));
            if commanded && s.demand_nm.is_none() {
                c.spec.follows_demand = true;
            }
        }
        for (c, s) in adhesion
            .iter_mut()
            .zip(specs.iter().filter_map(|s| match s {
                ControllerSpec::Adhesion(d) => Some(d),
                _ => None,
            }))
        {
            let commanded = vehicle
                .iter()
                .any(|v| v.spec.axles.iter().any(|a| a.motor == c.spec.plant.motor));
            if commanded && s.demand_nm.is_none() {
                c.spec.follows_demand = true;
            }
        }
        for c in &slip {
            traction_values(&c.spec.name, "a demand", [c.spec.demand_nm])?;
        }
        for c in &adhesion {
            traction_values(&c.spec.name, "a demand", [c.spec.demand_nm])?;
        }
        for c in &vehicle {
            let sp = &c.spec;
            traction_values(&sp.name, "a force", sp.force.points.iter().map(|p| p.1))?;
            traction_values(&sp.name, "a force limit", sp.max_force.iter().map(|p| p.1))?;
            traction_values(
                &sp.name,
                "a force limit",
                sp.position_force.iter().map(|p| p.1),
            )?;
        }
        let mut driven = vec![false; base.motor_torque_nm.len()];
        for m in slip
            .iter()
            .map(|c| c.spec.motor)
            .chain(adhesion.iter().map(|c| c.spec.plant.motor))
        {
            if std::mem::replace(&mut driven[m], true) {
                return Err(SetupError(
                    "two wheel-slip or adhesion controllers command the same motor".into(),
                ));
            }
        }
        let mut seen = vec![false; base.motor_torque_nm.len()];
        for v in &vehicle {
            for a in &v.spec.axles {
                if std::mem::replace(&mut seen[a.motor], true) {
                    return Err(SetupError(format!(
                        "controller `{}`: a motor is commanded by two axles or two vehicle control units",
                        v.spec.name
                    )));
                }
            }
        }
        let periods_s = speed
            .iter()
            .map(|c| c.spec.sample_period_s)
            .chain(vehicle.iter().map(|c| c.spec.sample_period_s))
            .chain(slip.iter().map(|c| c.spec.sample_period_s))
            .chain(adhesion.iter().map(|c| c.spec.sample_period_s))
            .collect::<Vec<f64>>();
        Ok(Controllers {
            next: vec![0; periods_s.len()],
            periods_s,
            demand: base.motor_torque_nm.clone(),
            speed,
            vehicle,
            slip,
            adhesion,
            base,
        })
    }

    fn next_sample_time(&self) -> f64 {
        self.periods_s
            .iter()
            .zip(&self.next)
            .map(|(p, &k)| k as f64 * p)
            .fold(f64::INFINITY, f64::min)
    }

    /// Runs every controller whose sample instant is `t`; returns whether any ran.
    fn sample_due(&mut self, t: f64, y: &[f64], log: &mut Vec<Transition>) -> bool {
        let mut any = false;
        let due = |k: u64, p: f64| {
            let tk = k as f64 * p;
            ((tk - t).abs() <= 1e-9 * t.abs().max(1.0)).then_some(tk)
        };
        let ns = self.speed.len();
        let nv = self.vehicle.len();
        for (c, k) in self.speed.iter_mut().zip(self.next.iter_mut()) {
            if let Some(tk) = due(*k, c.spec.sample_period_s) {
                if let Some(tr) = c.sample(tk, Measurements { speed_mps: y[V] }) {
                    log.push(tr);
                }
                *k += 1;
                any = true;
            }
        }
        for (c, k) in self.vehicle.iter_mut().zip(self.next[ns..].iter_mut()) {
            if let Some(tk) = due(*k, c.spec.sample_period_s) {
                c.sample(tk, y, log);
                for (a, &t) in c.spec.axles.iter().zip(c.torques_nm()) {
                    self.demand[a.motor] = t;
                }
                *k += 1;
                any = true;
            }
        }
        for (c, k) in self.slip.iter_mut().zip(self.next[ns + nv..].iter_mut()) {
            if let Some(tk) = due(*k, c.spec.sample_period_s) {
                if c.spec.follows_demand {
                    c.set_demand(self.demand[c.spec.motor]);
                }
                let m = c.measure(y);
                c.sample(tk, m, log);
                *k += 1;
                any = true;
            }
        }
        let na = ns + nv + self.slip.len();
        for (c, k) in self.adhesion.iter_mut().zip(self.next[na..].iter_mut()) {
            if let Some(tk) = due(*k, c.spec.sample_period_s) {
                if c.spec.follows_demand {
                    c.set_demand(self.demand[c.spec.plant.motor]);
                }
                c.sample(tk, y, log);
                *k += 1;
                any = true;
            }
        }
        any
    }

    fn inputs(&self) -> Inputs {
        let mut inputs = self.base.clone();
        self.update_inputs(&mut inputs);
        inputs
    }

    /// Writes the controllers' held outputs into `inputs` (no allocation).
    fn update_inputs(&self, inputs: &mut Inputs) {
        inputs.throttle_limit = self.speed.iter().map(|c| c.output()).fold(1.0, f64::min);
        inputs.motor_torque_nm.copy_from_slice(&self.demand);
        for c in &self.slip {
            inputs.motor_torque_nm[c.spec.motor] = c.torque_nm();
        }
        for c in &self.adhesion {
            inputs.motor_torque_nm[c.spec.plant.motor] = c.torque_nm();
        }
    }

    fn signal_names(&self) -> Vec<String> {
        let speed = self.speed.iter().flat_map(|c| {
            [
                format!("{}_throttle_limit", c.spec.name),
                format!("{}_state", c.spec.name),
            ]
        });
        let vehicle = self.vehicle.iter().flat_map(|c| {
            [
                format!("{}_force_demand_n", c.spec.name),
                format!("{}_state", c.spec.name),
            ]
            .into_iter()
            .chain((1..=c.spec.axles.len()).map(|k| format!("{}_axle{k}_torque_nm", c.spec.name)))
        });
        let slip = self.slip.iter().flat_map(|c| {
            [
                format!("{}_torque_command_nm", c.spec.name),
                format!("{}_state", c.spec.name),
            ]
        });
        let adhesion = self.adhesion.iter().flat_map(|c| {
            [
                format!("{}_torque_command_nm", c.spec.name),
                format!("{}_state", c.spec.name),
                format!("{}_slip_reference_mps", c.spec.name),
                format!("{}_gradient_spm", c.spec.name),
                format!("{}_adhesion_force_n", c.spec.name),
            ]
        });
        speed.chain(vehicle).chain(slip).chain(adhesion).collect()
    }

    fn signals(&self, out: &mut [f64]) {
        for (i, c) in self.speed.iter().enumerate() {
            out[2 * i] = c.output();
            out[2 * i + 1] = c.state().code() as f64;
        }
        let mut o = 2 * self.speed.len();
        for c in &self.vehicle {
            out[o] = c.force_n();
            out[o + 1] = c.state().code() as f64;
            out[o + 2..o + 2 + c.spec.axles.len()].copy_from_slice(c.torques_nm());
            o += 2 + c.spec.axles.len();
        }
        for (i, c) in self.slip.iter().enumerate() {
            out[o + 2 * i] = c.torque_nm();
            out[o + 2 * i + 1] = c.state().code() as f64;
        }
        let o = o + 2 * self.slip.len();
        for (i, c) in self.adhesion.iter().enumerate() {
            let s = &mut out[o + 5 * i..o + 5 * i + 5];
            s[0] = c.torque_nm();
            s[1] = c.state().code() as f64;
            s[2] = c.slip_reference_mps();
            s[3] = c.gradient_spm();
            s[4] = c.adhesion_force_n();
        }
    }

    fn state_names(&self) -> Vec<(String, Vec<&'static str>)> {
        self.speed
            .iter()
            .map(|c| {
                (
                    c.spec.name.clone(),
                    super::controller::SpeedState::NAMES.to_vec(),
                )
            })
            .chain(
                self.vehicle
                    .iter()
                    .map(|c| (c.spec.name.clone(), VehicleState::NAMES.to_vec())),
            )
            .chain(self.slip.iter().map(|c| {
                (
                    c.spec.name.clone(),
                    super::controller::SlipState::NAMES.to_vec(),
                )
            }))
            .chain(
                self.adhesion
                    .iter()
                    .map(|c| (c.spec.name.clone(), AdhesionState::NAMES.to_vec())),
            )
            .collect()
    }
}

/// Column selection of the recorder.
struct Recorder {
    selected: Vec<usize>,
    /// Whether `selected` is every signal in order (no `output.signals`): then the columns
    /// take the scratch row as it is, without an index per column.
    every_signal: bool,
    series: TimeSeries,
    scratch: Vec<f64>,
    /// The signals' derivative evaluation and wheel contacts.
    buffers: SignalBuffers,
    /// The signals compiled (`codegen`).
    compiled: Option<InRun<CompiledSignals>>,
    interval: f64,
    next_index: u64,
}

/// The columns a run records: every signal, or `t_s` and those of `output.signals` (by index
/// into `all_names`); an unknown name is an error with the nearest known one.
fn select_signals(
    all_names: &[String],
    wanted: Option<&[Located<String>]>,
) -> Result<Vec<usize>, SetupError> {
    let Some(list) = wanted else {
        return Ok((0..all_names.len()).collect());
    };
    let mut idx = vec![0]; // t_s always first
    for located in list {
        let w = &located.value;
        match all_names.iter().position(|n| n == w) {
            Some(0) => {}
            Some(i) => idx.push(i),
            None => {
                let help = crate::text::nearest(w, all_names.iter().map(|s| s.as_str()), 3)
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                return Err(SetupError(format!(
                    "{}: output.signals: unknown signal `{w}`{help}; available: {}",
                    located.origin,
                    all_names.join(", ")
                )));
            }
        }
    }
    Ok(idx)
}

impl Recorder {
    fn new(
        all_names: &[String],
        selected: Vec<usize>,
        interval: f64,
        capacity: usize,
        buffers: SignalBuffers,
        compiled: Option<InRun<CompiledSignals>>,
    ) -> Recorder {
        let names = selected.iter().map(|&i| all_names[i].clone()).collect();
        let every_signal =
            selected.len() == all_names.len() && selected.iter().enumerate().all(|(k, &i)| k == i);
        Recorder {
            every_signal,
            scratch: vec![0.0; all_names.len()],
            buffers,
            compiled,
            selected,
            series: TimeSeries::new(names, capacity),
            interval,
            next_index: 0,
        }
    }

    fn next_time(&self) -> f64 {
        self.next_index as f64 * self.interval
    }

    /// Records the signals at (t, y) with the controllers' held inputs (the loop's: the
    /// drivers update them after every sample) and returns the derivative f(t, y) they were
    /// taken from.
    fn push(
        &mut self,
        system: &System,
        controllers: &Controllers,
        inputs: &Inputs,
        t: f64,
        y: &[f64],
    ) -> &[f64] {
        let nb = system.signal_count();
        // The compiled signals where their guards hold (the same values to the bit), else
        // the general ones, which then write every value again.
        let (derivative, out) = (&mut self.buffers.derivative, &mut self.scratch[..nb]);
        let compiled = self
            .compiled
            .as_mut()
            .is_some_and(|c| c.eval(t, inputs, |code, p| code.eval(y, p, derivative, out)));
        if !compiled {
            system.signals(t, y, inputs, &mut self.scratch[..nb], &mut self.buffers);
        }
        controllers.signals(&mut self.scratch[nb..]);
        let scratch = &self.scratch;
        if self.every_signal {
            self.series.push(scratch.iter().copied());
        } else {
            self.series.push(self.selected.iter().map(|&i| scratch[i]));
        }
        &self.buffers.derivative
    }

    fn last_time(&self) -> Option<f64> {
        self.series.column_at(0).last().copied()
    }
}

/// What a run sets up before its clock starts: the system, its controllers and the initial
/// state (the steady start's, where the scenario asks for one), and which signals it records.
struct Prepared {
    system: System,
    controllers: Controllers,
    y0: Vec<f64>,
    names: Vec<String>,
    selected: Vec<usize>,
}

fn prepare(sc: &Scenario) -> Result<Prepared, SetupError> {
    let system = System::new(sc);
    let mut controllers = Controllers::new(&sc.controllers, &system)?;

    // Initial state.
    let mut y0 = system.initial_state(sc.train.initial_position_m, sc.train.initial_speed_mps);
    if sc.solver.initialisation == Initialisation::Steady {
        let unknown = if !controllers.speed.is_empty() {
            SteadyUnknown::Throttle
        } else if system.networks().is_empty() {
            SteadyUnknown::Speed
        } else {
            SteadyUnknown::Nothing
        };
        let st = steady::solve(&system, &y0, unknown)
            .map_err(|e| SetupError(format!("steady-state initialisation: {e}")))?;
        y0 = st.state;
        if let Some(u) = st.throttle_limit {
            for c in &mut controllers.speed {
                c.trim(y0[V], u);
            }
        }
    }
    let mut names = system.signal_names();
    names.extend(controllers.signal_names());
    let selected = select_signals(&names, sc.output.signals.as_deref())?;
    Ok(Prepared {
        system,
        controllers,
        y0,
        names,
        selected,
    })
}

/// Checks that a scenario can run, without running it: everything a run sets up before its
/// first step (the controllers' set-up, the steady start where the scenario asks for one, the
/// names of the recorded signals), with the run's errors.
pub fn check(sc: &Scenario) -> Result<(), SetupError> {
    prepare(sc).map(|_| ())
}

/// The caller's `progress`, called at most every 100 ms of wall time (the drivers ask it
/// between steps; a run of SD1 takes ten thousand).
struct Progress<'a> {
    call: &'a mut dyn FnMut(f64) -> ControlFlow<()>,
    last: Instant,
}

impl<'a> Progress<'a> {
    fn new(call: &'a mut dyn FnMut(f64) -> ControlFlow<()>) -> Self {
        Progress {
            call,
            last: Instant::now(),
        }
    }

    /// Reports the simulated time `t` if 100 ms have passed since the last report; true if
    /// the caller then asks the run to stop.
    fn asks_to_stop(&mut self, t: f64) -> bool {
        if self.last.elapsed().as_millis() <= 100 {
            return false;
        }
        self.last = Instant::now();
        (self.call)(t).is_break()
    }
}

/// Runs a scenario. `progress` is called now and then with the simulated time.
pub fn run(sc: &Scenario, progress: &mut dyn FnMut(f64)) -> Result<RunResult, SetupError> {
    run_interruptible(sc, &mut |t| {
        progress(t);
        ControlFlow::Continue(())
    })
}

/// Runs a scenario that the caller may stop: `progress` is called about every 100 ms of wall
/// time with the simulated time, and a `Break` from it ends the run there with
/// [`StopReason::Interrupted`] and everything recorded so far (the final state recorded as in
/// any other stop).
pub fn run_interruptible(
    sc: &Scenario,
    progress: &mut dyn FnMut(f64) -> ControlFlow<()>,
) -> Result<RunResult, SetupError> {
    let Prepared {
        system,
        mut controllers,
        y0,
        names,
        selected,
    } = prepare(sc)?;
    let n = system.len();
    let x_start = y0[X];
    // The fixed-step methods' right-hand side and signals compiled, where the models can be
    // traced; before the clock, as the system's assembly is.
    let codegen_clock = Instant::now();
    let held = controllers.inputs();
    let (compiled, compiled_signals) = if sc.solver.compiled && sc.solver.method.is_fixed_step() {
        (
            CompiledRhs::new(&system, 0.0, &y0, &held).ok(),
            CompiledSignals::new(&system, 0.0, &y0, &held).ok(),
        )
    } else {
        (None, None)
    };
    let codegen_time_s = codegen_clock.elapsed().as_secs_f64();
    let compiled = compiled.map(|c| RefCell::new(InRun::new(c, &held)));
    let compiled_count = Cell::new(0u64);
    let capacity = ((sc.stop.time_s / sc.output.interval_s) as usize + 2).min(1 << 24);
    let mut recorder = Recorder::new(
        &names,
        selected,
        sc.output.interval_s,
        capacity,
        system.signal_buffers(),
        compiled_signals.map(|c| InRun::new(c, &held)),
    );

    let clock = Instant::now();
    let mut transitions = Vec::new();
    controllers.sample_due(0.0, &y0, &mut transitions);

    let inputs = RefCell::new(controllers.inputs());
    let rhs_count = Cell::new(0u64);
    let jvp_count = Cell::new(0u64);
    let atol: Vec<f64> = system
        .nominal()
        .iter()
        .map(|s| s * sc.solver.atol)
        .collect();

    let time_bps: Vec<f64> = {
        let mut v: Vec<f64> = system
            .time_breakpoints()
            .into_iter()
            .filter(|&t| t > 0.0 && t < sc.stop.time_s)
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let ctx = Loop {
        system: &system,
        stop_time: sc.stop.time_s,
        time_bps: &time_bps,
        inputs: &inputs,
        rhs_count: &rhs_count,
        compiled: compiled.as_ref(),
        compiled_count: &compiled_count,
    };
    let mut book = Book {
        controllers: &mut controllers,
        recorder: &mut recorder,
        transitions: &mut transitions,
    };
    let setup = Setup {
        sc,
        y0: &y0,
        x_start,
        atol,
        jvp_count: &jvp_count,
    };
    // Dense LU up to a few dozen states (drives, a locomotive); sparse LU for long trains,
    // whose Jacobian is a chain with a few dense columns.
    let outcome = if n > SPARSE_FROM_STATES {
        integrate::<FaerSparseMat<f64>, DiagonalPivotLu>(&setup, &ctx, &mut book, progress)?
    } else {
        integrate::<NalgebraMat<f64>, NalgebraLU<f64>>(&setup, &ctx, &mut book, progress)?
    };
    let wall_time_s = clock.elapsed().as_secs_f64();

    let ledger = EnergyLedger::new(&system, &y0, &outcome.final_state);
    let mut stats = outcome.stats;
    stats.rhs_evaluations = rhs_count.get();
    stats.compiled_evaluations = compiled_count.get();
    stats.jacobian_vector_products = jvp_count.get();
    Ok(RunResult {
        stop: outcome.stop,
        final_time_s: outcome.final_time,
        initial_state: y0,
        final_state: outcome.final_state,
        state_names: system.state_names().to_vec(),
        series: recorder.series,
        transitions,
        ledger,
        stats,
        wall_time_s,
        codegen_time_s,
        controller_states: controllers.state_names(),
    })
}

/// Systems with more states than this use the sparse linear solver.
const SPARSE_FROM_STATES: usize = 80;

/// What the integration needs besides the loop: the scenario, the initial state, the tolerances.
struct Setup<'a> {
    sc: &'a Scenario,
    y0: &'a [f64],
    x_start: f64,
    atol: Vec<f64>,
    jvp_count: &'a Cell<u64>,
}

/// The methods diffsol integrates, with error control.
enum Adaptive {
    Bdf,
    TrBdf2,
    Esdirk34,
    Tsit45,
}

/// Builds the ODE problem with matrix type `Mat` and linear solver `Lin` and runs the loop.
///
/// The Jacobian-vector product is exact (forward-mode duals). The Jacobian's pattern is the
/// union of the dependencies over the system's probe states ([`System::sparsity_probe_states`],
/// [`jacobian_entries`]), since a pattern at one point can miss entries that a branch of the
/// model (a coupler in its slack, a limit not yet reached) shows only elsewhere.
fn integrate<Mat, Lin>(
    setup: &Setup,
    ctx: &Loop,
    book: &mut Book,
    progress: &mut dyn FnMut(f64) -> ControlFlow<()>,
) -> Result<Outcome, SetupError>
where
    Mat: diffsol::Matrix<T = f64> + diffsol::DefaultSolver,
    Lin: diffsol::LinearSolver<Mat>,
    Mat::V: diffsol::DefaultDenseMatrix,
    for<'b> &'b Mat::V: diffsol::VectorRef<Mat::V>,
    for<'b> &'b Mat: std::ops::Mul<diffsol::Scale<f64>, Output = Mat>,
{
    let sc = setup.sc;
    // Fixed steps: no diffsol problem to build.
    let adaptive = match sc.solver.method {
        SolverMethod::Rk4 => {
            let mut rk4 = fixed::Rk4::new(ctx.system.len());
            return Ok(ctx.drive_fixed(setup, book, progress, &mut rk4));
        }
        m @ (SolverMethod::Ros2 | SolverMethod::Ros2LowDamping) => {
            let gamma = m.rosenbrock_gamma().expect("both are Rosenbrock methods");
            let mut ros2 = rosenbrock::Ros2::new(ctx, setup, gamma);
            return Ok(ctx.drive_fixed(setup, book, progress, &mut ros2));
        }
        SolverMethod::Bdf => Adaptive::Bdf,
        SolverMethod::TrBdf2 => Adaptive::TrBdf2,
        SolverMethod::Esdirk34 => Adaptive::Esdirk34,
        SolverMethod::Tsit45 => Adaptive::Tsit45,
    };
    let sys = ctx.system;
    let n = sys.len();
    let inputs = ctx.inputs;
    let rhs_count = ctx.rhs_count;
    let jvp_count = setup.jvp_count;
    let dual_y = RefCell::new(vec![Dual64::from(0.0); n]);
    let dual_dy = RefCell::new(vec![Dual64::from(0.0); n]);
    let probes = sys.sparsity_probe_states(setup.y0);
    let entries = jacobian_entries(sys, 0.0, &inputs.borrow(), &probes, n, n);
    let stop_distance = sc.stop.distance_m;
    let stop_speed = sc.stop.speed_mps;
    let v0 = setup.y0[V];
    let x_start = setup.x_start;
    let y_init = setup.y0.to_vec();
    let equations = Equations::<Mat, _, _, _, _>::new(
        |y: &[f64], t: f64, dy: &mut [f64]| {
            rhs_count.set(rhs_count.get() + 1);
            sys.rhs(t, y, &inputs.borrow(), dy);
        },
        |y: &[f64], t: f64, v: &[f64], jv: &mut [f64]| {
            jvp_count.set(jvp_count.get() + 1);
            let mut yd = dual_y.borrow_mut();
            let mut dyd = dual_dy.borrow_mut();
            for ((d, &a), &b) in yd.iter_mut().zip(y).zip(v) {
                *d = Dual64::new(a, b);
            }
            sys.rhs(t, &yd, &inputs.borrow(), &mut dyd);
            for (o, d) in jv.iter_mut().zip(dyd.iter()) {
                *o = d.eps;
            }
        },
        move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y_init),
        move |y: &[f64], _p: &[f64], _t: f64, g: &mut [f64]| {
            g[0] = stop_distance.map_or(1.0, |d| d - (y[X] - x_start));
            g[1] = stop_speed.map_or(1.0, |s| {
                // Orientation so that the start lies on the positive side.
                if v0 <= s {
                    s - y[V]
                } else {
                    y[V] - s
                }
            });
        },
        2,
        n,
        &entries,
    )
    .map_err(|e| SetupError(format!("cannot build the ODE problem: {e}")))?;
    let mut problem = OdeBuilder::<Mat>::new()
        .t0(0.0)
        .h0(sc.solver.initial_step_s)
        .rtol(sc.solver.rtol)
        .atol(setup.atol.clone())
        .build_from_eqn(equations)
        .map_err(|e| SetupError(format!("cannot build the ODE problem: {e}")))?;
    problem.ode_options.max_number_timesteps = sc.solver.max_steps;
    problem.ode_options.max_error_test_failures = 60;
    let r = match adaptive {
        Adaptive::Bdf => problem
            .bdf::<Lin>()
            .map(|mut s| ctx.drive(&mut s, book, progress)),
        Adaptive::TrBdf2 => problem
            .tr_bdf2::<Lin>()
            .map(|mut s| ctx.drive(&mut s, book, progress)),
        Adaptive::Esdirk34 => problem
            .esdirk34::<Lin>()
            .map(|mut s| ctx.drive(&mut s, book, progress)),
        Adaptive::Tsit45 => problem
            .tsit45()
            .map(|mut s| ctx.drive(&mut s, book, progress)),
    };
    r.map_err(|e| SetupError(format!("cannot start the solver: {e}")))
}

/// The traction controllers clamp their commands to [0, demand]: a demand, force or force limit
/// they act on must be a number ≥ 0 (the scenario reader says so at the value's place; this
/// holds a scenario built in code to the same).
fn traction_values(
    name: &str,
    what: &str,
    values: impl IntoIterator<Item = f64>,
) -> Result<(), SetupError> {
    match values.into_iter().find(|v| !(v.is_finite() && *v >= 0.0)) {
        Some(v) => Err(SetupError(format!(
            "controller `{name}`: {what} of {v}; a wheel-slip, adhesion or vehicle controller works in traction only (≥ 0)"
        ))),
        None => Ok(()),
    }
}

/// Copies lane 0 of a solver vector into `out`, through `scratch` (a vector of the same kind).
fn read_state<V: Vector<T = f64>>(v: &V, scratch: &mut V, out: &mut [f64]) {
    scratch.for_each_batch_host([v], |_, [x], lane| {
        if lane == 0 {
            out.copy_from_slice(x);
        }
    });
}

/// Writes `src` into every lane of a solver vector.
fn write_state<V: Vector<T = f64>>(v: &mut V, src: &[f64]) {
    v.for_each_batch_host([], |x, [], _| x.copy_from_slice(src));
}

struct Outcome {
    stop: StopReason,
    final_time: f64,
    final_state: Vec<f64>,
    stats: SolverStats,
}

/// The mutable bookkeeping of the loop: controllers, recorder and transition log.
struct Book<'a> {
    controllers: &'a mut Controllers,
    recorder: &'a mut Recorder,
    transitions: &'a mut Vec<Transition>,
}

struct Loop<'a> {
    system: &'a System,
    stop_time: f64,
    time_bps: &'a [f64],
    inputs: &'a RefCell<Inputs>,
    rhs_count: &'a Cell<u64>,
    /// The compiled right-hand side of the fixed-step methods, and the count of the
    /// evaluations it did.
    compiled: Option<&'a RefCell<InRun<CompiledRhs>>>,
    compiled_count: &'a Cell<u64>,
}

impl Loop<'_> {
    /// Records a sample at (t, y) with the loop's held inputs; returns the derivative it took.
    fn record<'r>(
        &self,
        rec: &'r mut Recorder,
        controllers: &Controllers,
        t: f64,
        y: &[f64],
    ) -> &'r [f64] {
        rec.push(self.system, controllers, &self.inputs.borrow(), t, y)
    }

    fn drive<'p, Eqn, S>(
        &self,
        solver: &mut S,
        book: &mut Book,
        progress: &mut dyn FnMut(f64) -> ControlFlow<()>,
    ) -> Outcome
    where
        Eqn: OdeEquations<T = f64> + 'p,
        S: OdeSolverMethod<'p, Eqn>,
    {
        let (controllers, rec, log) = (
            &mut *book.controllers,
            &mut *book.recorder,
            &mut *book.transitions,
        );
        let n = self.system.len();
        let ctx = solver.state().y.context().clone();
        let mut buf = Eqn::V::zeros(n, ctx);
        let (mut y_buf, mut dy_buf) = (vec![0.0; n], vec![0.0; n]);
        let mut t = 0.0;
        let mut bp_index = 0;
        let mut restarts = 0;
        let tol = |t: f64| 1e-9 * t.abs().max(1.0);
        let mut progress = Progress::new(progress);

        // The sample at t = 0, after the controllers' first update.
        read_state(solver.state().y, &mut buf, &mut y_buf);
        self.record(rec, controllers, 0.0, &y_buf);
        rec.next_index = 1;

        let stop = 'outer: loop {
            while bp_index < self.time_bps.len() && self.time_bps[bp_index] <= t + tol(t) {
                bp_index += 1;
            }
            let next_bp = self
                .time_bps
                .get(bp_index)
                .copied()
                .unwrap_or(f64::INFINITY);
            let t_next = next_bp
                .min(controllers.next_sample_time())
                .min(self.stop_time);
            if t_next > t + tol(t) {
                if let Err(e) = solver.set_stop_time(t_next) {
                    break 'outer StopReason::Failure(Failure {
                        time_s: t,
                        state: None,
                        message: format!("solver refused the stop time {t_next}: {e}"),
                    });
                }
                loop {
                    match solver.step() {
                        Ok(OdeSolverStopReason::InternalTimestep) => {
                            let tc = solver.state().t;
                            read_state(solver.state().y, &mut buf, &mut y_buf);
                            if let Some(f) = self.check_finite(&y_buf, tc) {
                                break 'outer StopReason::Failure(f);
                            }
                            self.record_until(solver, rec, controllers, &mut buf, &mut y_buf, tc);
                            if progress.asks_to_stop(tc) {
                                break 'outer StopReason::Interrupted;
                            }
                        }
                        Ok(OdeSolverStopReason::TstopReached) => {
                            let tc = solver.state().t;
                            read_state(solver.state().y, &mut buf, &mut y_buf);
                            if let Some(f) = self.check_finite(&y_buf, tc) {
                                break 'outer StopReason::Failure(f);
                            }
                            self.record_until(
                                solver,
                                rec,
                                controllers,
                                &mut buf,
                                &mut y_buf,
                                tc - tol(tc),
                            );
                            break;
                        }
                        Ok(OdeSolverStopReason::RootFound(tr, idx)) => {
                            if let Err(e) = solver.state_mut_back(tr) {
                                break 'outer StopReason::Failure(Failure {
                                    time_s: tr,
                                    state: None,
                                    message: format!("cannot return to the event time: {e}"),
                                });
                            }
                            self.record_until(solver, rec, controllers, &mut buf, &mut y_buf, tr);
                            t = tr;
                            break 'outer if idx == 0 {
                                StopReason::Distance
                            } else {
                                StopReason::Speed
                            };
                        }
                        Err(e) => {
                            let tc = solver.state().t;
                            read_state(solver.state().y, &mut buf, &mut y_buf);
                            break 'outer StopReason::Failure(Failure {
                                time_s: tc,
                                state: self.fastest_state(tc, &y_buf),
                                message: format!("integration failed: {e}"),
                            });
                        }
                    }
                }
            }
            t = t_next;
            // Also at the segments' ends: under a fast controller most segments end in a step
            // that reaches the stop time, which is not an internal step. The clock is read
            // every 64 segments only.
            if restarts % 64 == 0 && progress.asks_to_stop(t) {
                break StopReason::Interrupted;
            }
            if t >= self.stop_time - tol(self.stop_time) {
                break StopReason::Time;
            }
            // Events at t: controller samples (zero-order hold), then a restart of the solver.
            // The buffers are reused: a 1 kHz controller restarts ten thousand times in 10 s.
            read_state(solver.state().y, &mut buf, &mut y_buf);
            controllers.sample_due(t, &y_buf, log);
            controllers.update_inputs(&mut self.inputs.borrow_mut());
            {
                let st = solver.state_mut();
                self.system
                    .rhs(t, &y_buf, &self.inputs.borrow(), &mut dy_buf);
                self.rhs_count.set(self.rhs_count.get() + 1);
                write_state(st.dy, &dy_buf);
            }
            restarts += 1;
            if (rec.next_time() - t).abs() <= tol(t) {
                self.record(rec, controllers, t, &y_buf);
                rec.next_index += 1;
            }
        };

        let final_time = solver.state().t.min(if matches!(stop, StopReason::Time) {
            self.stop_time
        } else {
            f64::INFINITY
        });
        let final_time = if matches!(stop, StopReason::Distance | StopReason::Speed) {
            t
        } else {
            final_time
        };
        read_state(solver.state().y, &mut buf, &mut y_buf);
        let final_state = y_buf.clone();
        // The final instant, if it is not on the output grid.
        if rec
            .last_time()
            .is_none_or(|lt| lt < final_time - tol(final_time))
            && final_state.iter().all(|v| v.is_finite())
        {
            self.record(rec, controllers, final_time, &final_state);
        }
        let st = solver.get_statistics();
        Outcome {
            stop,
            final_time,
            final_state,
            stats: SolverStats {
                steps: st.number_of_steps,
                rejected_steps: st.number_of_error_test_failures,
                rhs_evaluations: 0,
                compiled_evaluations: 0,
                jacobian_vector_products: 0,
                linear_solver_setups: st.number_of_linear_solver_setups,
                restarts,
            },
        }
    }

    /// Records the grid points up to `t_limit` from the solver's dense output.
    fn record_until<'p, Eqn, S>(
        &self,
        solver: &S,
        rec: &mut Recorder,
        controllers: &Controllers,
        buf: &mut Eqn::V,
        host: &mut [f64],
        t_limit: f64,
    ) where
        Eqn: OdeEquations<T = f64> + 'p,
        S: OdeSolverMethod<'p, Eqn>,
    {
        while rec.next_time() <= t_limit {
            let tr = rec.next_time();
            if solver.interpolate_inplace(tr, buf).is_err() {
                // Before the current step (only after a restart): nothing to interpolate.
                rec.next_index += 1;
                continue;
            }
            buf.for_each_batch_host([], |x, [], lane| {
                if lane == 0 {
                    host.copy_from_slice(x);
                }
            });
            self.record(rec, controllers, tr, host);
            rec.next_index += 1;
        }
    }

    fn check_finite(&self, y: &[f64], t: f64) -> Option<Failure> {
        // A NaN or an infinity makes the sum no finite number (an overflow of the sum alone
        // finds no state below): one vectorised pass at every step instead of a branch a state.
        if y.iter().sum::<f64>().is_finite() {
            return None;
        }
        y.iter().position(|v| !v.is_finite()).map(|i| Failure {
            time_s: t,
            state: Some(self.system.state_names()[i].clone()),
            message: "a state became NaN or infinite".into(),
        })
    }

    /// The state changing fastest relative to its magnitude, to name in a failure.
    fn fastest_state(&self, t: f64, y: &[f64]) -> Option<String> {
        let mut dy = vec![0.0; y.len()];
        self.system.rhs(t, y, &self.inputs.borrow(), &mut dy);
        let nominal = self.system.nominal();
        dy.iter()
            .zip(nominal)
            .enumerate()
            .max_by(|a, b| (a.1 .0.abs() / a.1 .1).total_cmp(&(b.1 .0.abs() / b.1 .1)))
            .map(|(i, _)| self.system.state_names()[i].clone())
    }
}

#[cfg(test)]
mod tests {
    use super::TimeSeries;

    #[test]
    fn a_series_keeps_its_columns_apart_when_it_grows_past_its_room() {
        let names = ["t_s", "a", "b"].map(String::from).to_vec();
        let mut series = TimeSeries::new(names, 2);
        for k in 0..7 {
            let k = k as f64;
            series.push([k, 10.0 * k, -k].into_iter());
        }
        assert_eq!(series.len(), 7);
        assert_eq!(
            series.column("t_s").unwrap(),
            [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        );
        assert_eq!(
            series.column_at(1),
            [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
        );
        assert_eq!(series.column("b").unwrap()[6], -6.0);
        assert!(series.column("c").is_none());
        assert!(TimeSeries::default().column("t_s").is_none());
    }
}

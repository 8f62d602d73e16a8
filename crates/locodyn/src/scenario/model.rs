//! The validated scenario: plain typed structures in SI units. Models read these, never text.

use super::source::Origin;
use crate::track::{CurveResistanceLaw, Track};
use crate::train::Vehicle;

/// A value with the place it came from, for errors found after lowering.
#[derive(Clone, Debug, PartialEq)]
pub struct Located<T> {
    pub value: T,
    pub origin: Origin,
}

/// Physical constants; every one is a scenario value with a documented default.
#[derive(Clone, Debug, PartialEq)]
pub struct Constants {
    /// Gravitational acceleration [m/s²]; default 9.81 (use 9.80665 to compare with Wende and
    /// TrainRuns.jl).
    pub g: f64,
}

impl Default for Constants {
    fn default() -> Self {
        Constants { g: 9.81 }
    }
}

/// The train: its vehicles front first and where and how fast it starts.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainSpec {
    pub vehicles: Vec<Vehicle>,
    /// Position of the train's front on the line at t = 0 \[m\].
    pub initial_position_m: f64,
    pub initial_speed_mps: f64,
    pub curve_resistance: CurveResistanceLaw,
    /// Speed scale of the standstill regularisation of resistances [m/s].
    pub standstill_speed_mps: f64,
    /// Coupler j joins vehicles j and j + 1; empty: a rigid train.
    pub couplers: Vec<crate::coupler::Coupler>,
    /// Initial stroke of each coupler as a multiple of its slack: −1 bunched, 0, +1 stretched.
    pub initial_slack: f64,
}

/// A piecewise-linear function of time, constant before the first and after the last point.
/// Two points at the same time make a step.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// (time \[s\], value), sorted by time.
    pub points: Vec<(f64, f64)>,
}

impl Schedule {
    pub fn constant(value: f64) -> Schedule {
        Schedule {
            points: vec![(0.0, value)],
        }
    }

    /// The value at t; at a step, the value after it.
    #[inline]
    pub fn value<S: crate::real::Real>(&self, t: S) -> S {
        // The comparisons of Real: a traced evaluation keeps them as guards.
        let n = self.points.partition_point(|p| t.is_ge(S::from(p.0)));
        if n == 0 {
            return S::from(self.points[0].1);
        }
        if n >= self.points.len() {
            return S::from(self.points[n - 1].1);
        }
        let (t0, v0) = self.points[n - 1];
        let (t1, v1) = self.points[n];
        // v0 + (v1 − v0)(t − t0)/(t1 − t0), in the order of operations of f64.
        (t - t0) * (v1 - v0) / (t1 - t0) + v0
    }

    /// The times where the schedule has a kink or a step.
    pub fn breakpoints(&self) -> impl Iterator<Item = f64> + '_ {
        self.points.iter().map(|p| p.0)
    }
}

/// The driver's command.
#[derive(Clone, Debug, PartialEq)]
pub struct Driver {
    /// Throttle (share of the available tractive effort, 0..1) over time.
    pub throttle: Schedule,
}

/// A sampled speed controller (cruise control): a PI law on the speed error gives a throttle
/// limit in [0, 1] that the driver's throttle cannot exceed.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedControllerSpec {
    pub name: String,
    pub sample_period_s: f64,
    pub target_speed_mps: f64,
    /// Throttle per speed error [s/m].
    pub gain_p_spm: f64,
    /// Throttle per integrated speed error [1/m].
    pub gain_i_pm: f64,
}

/// The reference speed of a wheel-slip controller.
#[derive(Clone, Debug, PartialEq)]
pub enum SlipReference {
    /// The vehicle's ground speed (a radar or a trailing axle; SD1).
    Ground,
    /// The smallest circumferential speed of the named wheels (seed 002).
    MinWheel(Vec<String>),
}

/// A combined-correction wheel-slip controller, by the names of what it measures and drives.
#[derive(Clone, Debug, PartialEq)]
pub struct SlipControllerDef {
    pub name: String,
    pub sample_period_s: f64,
    pub motor: String,
    pub speed_node: String,
    pub radius_m: f64,
    pub reference: SlipReference,
    /// Torque demand [N m]; `None`: the motor's torque.
    pub demand_nm: Option<f64>,
    pub acceleration_threshold_mps2: f64,
    pub slip_threshold_mps: f64,
    pub filter_time_s: f64,
    pub reduction_rate_nmps: f64,
    pub hold_time_s: f64,
    pub recovery_rates_nmps: [f64; 3],
    pub sensor: crate::sim::controller::SensorSpec,
}

/// An axle of a vehicle control unit, by the names of its motor and wheel node.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleAxleDef {
    pub motor: String,
    pub node: String,
    pub radius_m: f64,
    pub share: f64,
    pub slip_limit_mps: Option<f64>,
}

/// A vehicle control unit ([`crate::sim::controller::VehicleControl`]) by names.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleControlDef {
    pub name: String,
    pub sample_period_s: f64,
    pub force: Schedule,
    pub max_force: Vec<(f64, f64)>,
    pub position_force: Vec<(f64, f64)>,
    pub target: Option<(f64, f64)>,
    pub axles: Vec<VehicleAxleDef>,
    pub limit_below_mps: f64,
    pub gain_p: f64,
    pub gain_i: f64,
    pub sensor: crate::sim::controller::SensorSpec,
}

/// A slope-seeking or maximum-adhesion controller ([`crate::sim::adhesion`]) by names.
#[derive(Clone, Debug, PartialEq)]
pub struct AdhesionControlDef {
    pub name: String,
    pub sample_period_s: f64,
    pub motor: String,
    pub speed_node: String,
    pub radius_m: f64,
    /// Torque demand [N m]; `None`: the motor's torque, or its vehicle control unit's.
    pub demand_nm: Option<f64>,
    pub seeker: crate::sim::adhesion::Seeker,
    pub min_slip_mps: f64,
    pub max_slip_mps: f64,
    pub initial_slip_mps: f64,
    pub gain_p: f64,
    pub gain_i: f64,
    pub sensor: crate::sim::controller::SensorSpec,
}

/// A discrete controller of the scenario.
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerSpec {
    Speed(SpeedControllerSpec),
    Slip(SlipControllerDef),
    Vehicle(VehicleControlDef),
    Adhesion(AdhesionControlDef),
}

impl ControllerSpec {
    pub fn name(&self) -> &str {
        match self {
            ControllerSpec::Speed(s) => &s.name,
            ControllerSpec::Slip(s) => &s.name,
            ControllerSpec::Vehicle(s) => &s.name,
            ControllerSpec::Adhesion(s) => &s.name,
        }
    }

    /// The controller's sample period \[s\].
    pub fn sample_period_s(&self) -> f64 {
        match self {
            ControllerSpec::Speed(s) => s.sample_period_s,
            ControllerSpec::Slip(s) => s.sample_period_s,
            ControllerSpec::Vehicle(s) => s.sample_period_s,
            ControllerSpec::Adhesion(s) => s.sample_period_s,
        }
    }
}

/// The integration method (all from diffsol).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverMethod {
    /// Variable-order BDF (orders 1-5), stiff.
    Bdf,
    /// TR-BDF2, a second-order L-stable ESDIRK, stiff; the default (docs/kernel.md).
    TrBdf2,
    /// ESDIRK3(4), a third-order L-stable ESDIRK, stiff.
    Esdirk34,
    /// Tsitouras 5(4), explicit, for non-stiff cases.
    Tsit45,
    /// The classic fourth-order Runge-Kutta method with fixed steps aligned to the controller
    /// samples, without error control: for a case whose fastest mode lies in its stability
    /// region at that step (|λ h| < 2.78), checked against an adaptive method (docs/kernel.md).
    Rk4,
    /// The second-order L-stable Rosenbrock-W method ROS2 with fixed steps aligned to the
    /// controller samples, a Jacobian kept for `jacobian_interval_s`, without error control:
    /// for stiff cases sampled at a fixed rate (docs/kernel.md).
    Ros2,
    /// ROS2 with the other L-stable γ = 1 − 1/√2: the smaller error constant and far less
    /// damping of the modes the step resolves (0.010 against 0.46 added to a 291 Hz mode at
    /// 1 ms), but internal stages that overshoot a stiff component's equilibrium 2.4 times;
    /// for drives with resolved high modes, not for low-speed contacts (docs/kernel.md).
    Ros2LowDamping,
}

impl SolverMethod {
    pub const NAMES: [&'static str; 7] = [
        "tr_bdf2",
        "esdirk34",
        "bdf",
        "tsit45",
        "rk4",
        "ros2",
        "ros2_low_damping",
    ];

    pub fn name(self) -> &'static str {
        match self {
            SolverMethod::Bdf => "bdf",
            SolverMethod::TrBdf2 => "tr_bdf2",
            SolverMethod::Esdirk34 => "esdirk34",
            SolverMethod::Tsit45 => "tsit45",
            SolverMethod::Rk4 => "rk4",
            SolverMethod::Ros2 => "ros2",
            SolverMethod::Ros2LowDamping => "ros2_low_damping",
        }
    }

    pub fn from_name(name: &str) -> Option<SolverMethod> {
        match name {
            "bdf" => Some(SolverMethod::Bdf),
            "tr_bdf2" => Some(SolverMethod::TrBdf2),
            "esdirk34" => Some(SolverMethod::Esdirk34),
            "tsit45" => Some(SolverMethod::Tsit45),
            "rk4" => Some(SolverMethod::Rk4),
            "ros2" => Some(SolverMethod::Ros2),
            "ros2_low_damping" => Some(SolverMethod::Ros2LowDamping),
            _ => None,
        }
    }

    /// Whether the method takes fixed steps (rk4 and the Rosenbrock methods).
    pub fn is_fixed_step(self) -> bool {
        self == SolverMethod::Rk4 || self.rosenbrock_gamma().is_some()
    }

    /// γ of the Rosenbrock-W methods, one of the two roots of γ² − 2γ + ½ = 0 that make the
    /// two-stage method of order 2 L-stable (Verwer et al. 1999, who chose 1 + 1/√2 for
    /// positive stages); None for the others.
    pub fn rosenbrock_gamma(self) -> Option<f64> {
        match self {
            SolverMethod::Ros2 => Some(1.0 + std::f64::consts::FRAC_1_SQRT_2),
            SolverMethod::Ros2LowDamping => Some(1.0 - std::f64::consts::FRAC_1_SQRT_2),
            _ => None,
        }
    }
}

/// How the state at t = 0 is found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initialisation {
    /// The state the scenario gives.
    Given,
    /// A steady state: every state derivative but the position's is zero (see `sim::steady`).
    Steady,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SolverSettings {
    pub method: SolverMethod,
    pub rtol: f64,
    /// Absolute tolerance as a fraction of each state's nominal magnitude.
    pub atol: f64,
    pub initial_step_s: f64,
    /// The largest step of the fixed-step methods \[s\].
    pub fixed_step_s: f64,
    /// How long the fixed-step Rosenbrock method keeps a Jacobian \[s\].
    pub jacobian_interval_s: f64,
    /// Whether the fixed-step methods use the compiled right-hand side (`codegen`) where the
    /// models can be traced.
    pub compiled: bool,
    pub max_steps: usize,
    pub initialisation: Initialisation,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            method: SolverMethod::TrBdf2,
            rtol: 1e-6,
            atol: 1e-8,
            initial_step_s: 1e-4,
            fixed_step_s: 1e-3,
            jacobian_interval_s: 1e-2,
            compiled: true,
            max_steps: 10_000_000,
            initialisation: Initialisation::Given,
        }
    }
}

/// When the run ends: the first condition reached.
#[derive(Clone, Debug, PartialEq)]
pub struct StopConditions {
    pub time_s: f64,
    /// Distance travelled from the start \[m\].
    pub distance_m: Option<f64>,
    /// Speed reached, from either side [m/s].
    pub speed_mps: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct OutputSettings {
    pub interval_s: f64,
    /// The signals to record; `None` records every signal.
    pub signals: Option<Vec<Located<String>>>,
    /// The speeds whose time and distance to reach summary.json reports [m/s].
    pub speeds_mps: Vec<f64>,
    /// An axle slipping faster than this is in a stick-slip episode [m/s].
    pub slip_episode_threshold_mps: f64,
}

/// The thresholds of the design checks (docs/analysis.md, "Design checks").
#[derive(Clone, Debug, PartialEq)]
pub struct ChecksSettings {
    /// A controller harmonic this close to a drive mode, relatively, is a bad matching.
    pub matching_tolerance: f64,
    /// The corrugation wavelengths \[m\] (seed 001: 25-80 mm).
    pub corrugation_band_m: (f64, f64),
    /// The Hertz peak pressure limit \[Pa\], if the user sets one.
    pub max_contact_pressure_pa: Option<f64>,
    /// The largest coupling unbalance as a share of the static wheel load (seed 001: 0.005).
    pub max_unbalance: f64,
}

impl Default for ChecksSettings {
    fn default() -> Self {
        ChecksSettings {
            matching_tolerance: 0.1,
            corrugation_band_m: (0.025, 0.080),
            max_contact_pressure_pa: None,
            max_unbalance: 0.005,
        }
    }
}

/// A drive network as the scenario describes it.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveSpec {
    pub name: String,
    /// The consist position (from 0) of the vehicle carrying the drive.
    pub vehicle: usize,
    pub nodes: Vec<crate::mechanics::Node>,
    pub springs: Vec<crate::mechanics::Spring>,
    pub masses: Vec<crate::mechanics::Mass>,
    pub links: Vec<crate::mechanics::Link>,
    /// Each mass's bogie (the mass it stands under), for the load transfer.
    pub bogies: Vec<Option<usize>>,
    pub wheels: Vec<crate::mechanics::Wheel>,
    pub motors: Vec<crate::mechanics::Motor>,
    pub vertical: Option<crate::vertical::VerticalTrack>,
    /// The load transfer of the wheels, if the vehicle gives its heights.
    pub transfer: Option<crate::mechanics::LoadTransfer>,
    /// The drive's own contact law, in place of the scenario's.
    pub contact: Option<crate::contact::ContactLaw>,
}

/// A named supply.
#[derive(Clone, Debug, PartialEq)]
pub struct SupplySpec {
    pub name: String,
    pub supply: crate::motor::supply::Supply,
}

/// A complete, validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub constants: Constants,
    pub train: TrainSpec,
    pub track: Track,
    pub rail: crate::contact::RailCondition,
    /// The curving effects on the wheels' contacts, if the scenario has a `[curving]` section.
    pub curving: Option<crate::curving::Curving>,
    /// The wheel-rail contact law, if the scenario gives one.
    pub contact: Option<crate::contact::ContactLaw>,
    /// What `locodyn curve` computes.
    pub curve: crate::analysis::CurveSpec,
    /// Drive networks (their state offsets are set when the system is assembled).
    pub drives: Vec<DriveSpec>,
    /// The supplies the motors' inverters draw from.
    pub supplies: Vec<SupplySpec>,
    pub driver: Driver,
    pub controllers: Vec<ControllerSpec>,
    pub solver: SolverSettings,
    pub stop: StopConditions,
    pub output: OutputSettings,
    pub checks: ChecksSettings,
}

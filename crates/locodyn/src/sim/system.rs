//! The assembled ODE system: components own slices of one flat state vector.
//!
//! Layout: the train's position x and speed v; one tractive-force state per traction unit with a
//! response lag; then the energy-ledger quadratures (work of traction, dissipation of running and
//! curve resistance, work of gravity), integrated by the same solver as the dynamics so that the
//! ledger closes to the integration tolerance.

use crate::coupler::Coupler;
use crate::mechanics::{
    DcLink, LoadTransfer, Network, NetworkProbe, PlacedMotor, WheelContact, WheelSite,
};
use crate::motor::supply::Supply;
use crate::motor::MotorOutput;
use crate::real::{Cmp, Real};
use crate::scenario::{Scenario, Schedule};
use crate::track::CurveResistance;
use crate::train::{PointMassTrain, TrainForces};

/// Index of the front position x \[m\].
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
    /// ∫ T ω dt: work of the drives' motors.
    MotorWork,
    /// ∫ c θ̇² dt: dissipation of the drives' dampers.
    DamperDissipation,
    /// ∫ F (ω r − v) dt: dissipation in the wheel-rail contacts.
    ContactDissipation,
    /// ∫ P dt drawn from the line, catenary or DC links (for an ideal motor: its work).
    ElectricalInput,
    /// ∫ P_loss dt in the motors (copper losses, torque-source efficiency).
    MotorLoss,
    /// ∫ P_loss dt in inverters, four-quadrant converters and transformers.
    ConverterLoss,
    /// ∫ F ẋ dt into the couplers (their elastic energy and their draft gears' hysteresis).
    CouplerWork,
    /// ∫ ΔN η̇ dt: work of the track irregularity on the vertical wheel-track models.
    TrackInputWork,
    /// ∫ (ΔN δ̇ + c u̇²) dt: taken up by their contacts, dissipated by their suspensions.
    VerticalAbsorbed,
    /// ∫ Σ F (v_rail − v_axle) dt: work of the creep forces on the wheelsets' yaw in curves,
    /// taken up by the lateral guidance ([`crate::curving`]).
    CurvingYawWork,
}

/// Which groups of ledger terms a system has ([`LedgerGroups::holds`]).
#[derive(Clone, Copy, Debug)]
struct LedgerGroups {
    /// A rigid train: resistance, curve and gravity terms (a chain keeps them per vehicle).
    rigid: bool,
    /// Drives: motor work, damper and contact dissipation.
    drives: bool,
    /// Motors with losses or DC links: electrical input, motor and converter losses.
    electrical: bool,
    /// Vertical wheel-track models: track input and the absorbed work.
    vertical: bool,
    /// Curving with wheel speed differences: the creep forces' work on the yaw.
    curving_yaw: bool,
}

impl LedgerGroups {
    /// Whether the system has a state for `term`.
    fn holds(&self, term: LedgerTerm) -> bool {
        match term {
            LedgerTerm::TractionWork => true,
            LedgerTerm::ResistanceDissipation
            | LedgerTerm::CurveDissipation
            | LedgerTerm::GravityWork => self.rigid,
            LedgerTerm::MotorWork
            | LedgerTerm::DamperDissipation
            | LedgerTerm::ContactDissipation => self.drives,
            LedgerTerm::ElectricalInput | LedgerTerm::MotorLoss | LedgerTerm::ConverterLoss => {
                self.electrical
            }
            LedgerTerm::CouplerWork => false,
            LedgerTerm::TrackInputWork | LedgerTerm::VerticalAbsorbed => self.vertical,
            LedgerTerm::CurvingYawWork => self.curving_yaw,
        }
    }
}

impl LedgerTerm {
    pub const ALL: [LedgerTerm; 14] = [
        LedgerTerm::TractionWork,
        LedgerTerm::ResistanceDissipation,
        LedgerTerm::CurveDissipation,
        LedgerTerm::GravityWork,
        LedgerTerm::MotorWork,
        LedgerTerm::DamperDissipation,
        LedgerTerm::ContactDissipation,
        LedgerTerm::ElectricalInput,
        LedgerTerm::MotorLoss,
        LedgerTerm::ConverterLoss,
        LedgerTerm::CouplerWork,
        LedgerTerm::TrackInputWork,
        LedgerTerm::VerticalAbsorbed,
        LedgerTerm::CurvingYawWork,
    ];
    pub fn key(self) -> &'static str {
        match self {
            LedgerTerm::TractionWork => "traction_work_j",
            LedgerTerm::ResistanceDissipation => "resistance_dissipation_j",
            LedgerTerm::CurveDissipation => "curve_resistance_dissipation_j",
            LedgerTerm::GravityWork => "gravity_work_j",
            LedgerTerm::MotorWork => "motor_work_j",
            LedgerTerm::DamperDissipation => "damper_dissipation_j",
            LedgerTerm::ContactDissipation => "contact_dissipation_j",
            LedgerTerm::ElectricalInput => "electrical_input_j",
            LedgerTerm::MotorLoss => "motor_loss_j",
            LedgerTerm::ConverterLoss => "converter_loss_j",
            LedgerTerm::CouplerWork => "coupler_work_j",
            LedgerTerm::TrackInputWork => "track_input_work_j",
            LedgerTerm::VerticalAbsorbed => "vertical_absorbed_j",
            LedgerTerm::CurvingYawWork => "curving_yaw_work_j",
        }
    }
}

/// What [`System::signals`] works in (from [`System::signal_buffers`]).
pub struct SignalBuffers {
    /// The derivative f(t, y) at the recorded point: the first stage of a step from there.
    pub derivative: Vec<f64>,
    probe: Probe<f64>,
}

/// What one right-hand side evaluation computes on its way that the signals show, so that
/// they need not compute it again: each wheel's contact, spring's torque and motor's outputs
/// (the drives' in order) and the train's forces but the wheels'.
pub(crate) struct Probe<S> {
    contacts: Vec<WheelContact<S>>,
    spring_torques_nm: Vec<S>,
    motors: Vec<MotorOutput<S>>,
    /// The traction of the traction units, the resistance, curve resistance and gravity,
    /// summed over the vehicles.
    forces: TrainForces<S>,
}

/// Held inputs from the discrete controllers (zero-order hold between samples), as values
/// (`T = f64`) or as the inputs of a traced right-hand side (`codegen`).
#[derive(Clone, Debug, PartialEq)]
pub struct Inputs<T = f64> {
    /// Upper limit of the throttle set by the controllers (1 without a controller).
    pub throttle_limit: T,
    /// Torque command of every drive motor, in the order of the drives and their motors [N m].
    pub motor_torque_nm: Vec<T>,
    /// An external force on the lead vehicle \[N\], forward positive: zero in a run; the load
    /// that holds a drive at an operating point it could not keep by itself (the modal
    /// analysis at a chosen traction or slip, as on a roller rig). Its work counts as traction
    /// work in the ledger.
    pub load_force_n: T,
}

#[derive(Clone, Debug)]
struct TractionSlot {
    vehicle: usize,
    /// State index of the lagged force, if the unit has a response time.
    state: Option<usize>,
}

/// A supply placed in the system: its states start at `state0`.
#[derive(Clone, Debug)]
pub struct PlacedSupply {
    pub name: String,
    pub supply: Supply,
    pub state0: usize,
}

/// A train of coupled vehicles, one longitudinal DOF each: vehicle i > 0 has its speed at
/// `speed0 + i − 1` (vehicle 0's is [`V`]), coupler j between vehicles j and j + 1 its stroke at
/// `stroke0 + j`; vehicle i + 1's front is L_i + x_j behind vehicle i's.
///
/// The ledger's resistance, curve, gravity and coupler terms are integrated per vehicle and
/// per coupler (from `ledger0`: three per vehicle, then one per coupler) and summed when the
/// ledger is read: one quadrature over all vehicles would make a Jacobian row that couples every
/// vehicle's speed, and the sparse Jacobian would need one colour per vehicle.
#[derive(Clone, Debug)]
pub struct Chain {
    pub couplers: Vec<Coupler>,
    pub speed0: usize,
    pub stroke0: usize,
    pub ledger0: usize,
}

/// The continuous-time system of a scenario. Its parts are read through accessors and never
/// changed after [`System::new`]: what it derives from them there (the state layout, the
/// ledger's groups, whether the rail condition is uniform, the signal columns) stays true.
#[derive(Clone, Debug)]
pub struct System {
    train: PointMassTrain,
    /// The drive networks, their states after the traction lags.
    networks: Vec<Network>,
    /// The DC links, their states after the networks'.
    supplies: Vec<PlacedSupply>,
    /// The coupled vehicles, if the train has couplers (otherwise it is one rigid mass).
    chain: Option<Chain>,
    /// Initial coupler strokes as a multiple of their slack.
    initial_slack: f64,
    traction: Vec<TractionSlot>,
    throttle: Schedule,
    ledger_start: usize,
    /// The groups of ledger terms the system has, whose states follow each other from
    /// `ledger_start` in the order of [`LedgerTerm::ALL`]; a term that cannot be non-zero (no
    /// drives, no electrical models, kept per vehicle by a chain) has none, so it costs the
    /// implicit solver nothing.
    ledger_groups: LedgerGroups,
    /// Whether the rail condition is the same for every contact ([`RailCondition::is_uniform`]),
    /// taken from `train.rail` at construction (which nothing changes afterwards): asking it
    /// at every right-hand side cost SD1's loop 86 instructions a step.
    uniform_rail: bool,
    /// Whether any motor draws electrical power with losses (else its input is its work).
    electrical: bool,
    /// The inertia of each vehicle's speed state [kg]: its mass and rotating mass less the
    /// drives' translational masses, which move on their own states.
    vehicle_inertia_kg: Vec<f64>,
    /// 1 / vehicle_inertia_kg: the right-hand side multiplies (a division per vehicle was a
    /// tenth of a long train's right-hand side).
    inverse_vehicle_inertia: Vec<f64>,
    /// The inertia of a rigid train's speed state [kg].
    rigid_inertia_kg: f64,
    /// Its reciprocal, which the right-hand side multiplies with.
    inverse_rigid_inertia: f64,
    /// Each axle's drive and wheels, for the axle signals.
    axles: Vec<(usize, Vec<usize>)>,
    /// The curving effects on the wheels, if the scenario has them.
    curving: Option<crate::curving::Curving>,
    /// (vehicle, state) of each wheeled vehicle's lagged traction force at the wheels, which
    /// the curving tables are read at (only when a table depends on the force): a short list,
    /// so the right-hand side does not walk every wagon of a long train for it.
    curving_force: Vec<(usize, usize)>,
    /// The first signal column of the curving block ([`System::curving_signal_names`]).
    curving_column0: usize,
    /// Per wheeled vehicle: its index and the columns of its lagged traction force and its
    /// lateral creep power, where it has them.
    curving_columns: Vec<(usize, Option<usize>, Option<usize>)>,
    /// The number of signal columns ([`System::signal_names`]).
    signal_count: usize,
    g: f64,
    /// The signal column of each wheel's force (its slip next, its load after that when the
    /// drive's loads vary), per drive.
    wheel_columns: Vec<Vec<usize>>,
    n: usize,
    state_names: Vec<String>,
    nominal: Vec<f64>,
    /// The ledger's energy scale [J]: the train's kinetic energy at 10 m/s, the nominal size of
    /// every ledger quadrature of the whole train.
    energy_scale_j: f64,
}

/// The signals of every axle, as `axle{i}_<name>`: the sum of its wheels' creep forces, their
/// mean slip velocity, the sum of their loads, the creep (slip velocity over the creep's
/// reference speed) and the adhesion coefficient (force over load).
pub const AXLE_SIGNALS: [&str; 5] = [
    "tractive_force_n",
    "slip_velocity_mps",
    "wheel_load_n",
    "creep",
    "adhesion_coefficient",
];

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
        let chain = (!t.couplers.is_empty()).then(|| {
            let speed0 = state_names.len();
            for i in 2..=train.vehicles.len() {
                state_names.push(format!("vehicle{i}_speed_mps"));
                nominal.push(1.0);
            }
            let stroke0 = state_names.len();
            for j in 1..train.vehicles.len() {
                state_names.push(format!("coupler{j}_stroke_m"));
                nominal.push(1e-2);
            }
            Chain {
                couplers: t.couplers.clone(),
                speed0,
                stroke0,
                ledger0: 0,
            }
        });
        let mut chain = chain;
        let mut traction = Vec::new();
        for (i, tc) in train.traction_units() {
            let state = (tc.response_time_s > 0.0).then(|| {
                state_names.push(format!("traction{}_force_n", traction.len() + 1));
                nominal.push(tc.max_force_n);
                state_names.len() - 1
            });
            traction.push(TractionSlot { vehicle: i, state });
        }
        let mut curving_force: Vec<(usize, usize)> = Vec::new();
        if sc
            .curving
            .as_ref()
            .is_some_and(|c| c.needs_traction_force())
        {
            for d in &sc.drives {
                if !d.wheels.is_empty() && curving_force.iter().all(|e| e.0 != d.vehicle) {
                    state_names.push(format!("vehicle{}_curving_traction_force_n", d.vehicle + 1));
                    nominal.push(1e5);
                    curving_force.push((d.vehicle, state_names.len() - 1));
                }
            }
        }
        let network_states: usize = sc
            .drives
            .iter()
            .map(|d| {
                d.nodes.len()
                    + d.springs.len()
                    + d.masses.len()
                    + d.links.len()
                    + d.motors
                        .iter()
                        .map(|m| m.model.state_count())
                        .sum::<usize>()
                    + if d.vertical.is_some() {
                        crate::vertical::VerticalTrack::STATES.len() * d.wheels.len()
                    } else {
                        0
                    }
            })
            .sum();
        let mut supplies = Vec::new();
        let mut next = state_names.len() + network_states;
        for sp in &sc.supplies {
            supplies.push(PlacedSupply {
                name: sp.name.clone(),
                supply: sp.supply.clone(),
                state0: next,
            });
            next += sp.supply.state_count();
        }
        let mut networks = Vec::new();
        let mut motor0 = 0;
        for d in &sc.drives {
            let omega0 = state_names.len();
            for n in &d.nodes {
                state_names.push(format!("{}_omega_radps", n.name));
                nominal.push(10.0);
            }
            let theta0 = state_names.len();
            for sp in &d.springs {
                state_names.push(format!("{}_twist_rad", sp.name));
                nominal.push(1e-3);
            }
            let mass0 = state_names.len();
            for m in &d.masses {
                state_names.push(format!("{}_speed_mps", m.name));
                nominal.push(1.0);
            }
            for k in &d.links {
                state_names.push(format!("{}_deflection_m", k.name));
                nominal.push(1e-4);
            }
            let mut motors = Vec::new();
            for m in &d.motors {
                let state0 = state_names.len();
                for (k, q) in m.model.state_names().iter().enumerate() {
                    state_names.push(format!("{}_{q}", m.name));
                    nominal.push(m.model.nominal(k));
                }
                let link = match m.supply.map(|i| &supplies[i]) {
                    None => DcLink::None,
                    Some(PlacedSupply {
                        supply: Supply::Dc { voltage_v },
                        ..
                    }) => DcLink::Fixed {
                        voltage_v: *voltage_v,
                    },
                    Some(p) => DcLink::State { index: p.state0 },
                };
                motors.push(PlacedMotor {
                    motor: m.clone(),
                    state0,
                    link,
                });
            }
            let vertical0 = state_names.len();
            if d.vertical.is_some() {
                for w in &d.wheels {
                    for (q, nom) in crate::vertical::VerticalTrack::STATES
                        .iter()
                        .zip([1e-4, 1e-2, 1e-4, 1e-2, 1e-4, 1e-2])
                    {
                        state_names.push(format!("{}_{q}", w.name));
                        nominal.push(nom);
                    }
                }
            }
            networks.push(Network {
                inverse_inertia: d.nodes.iter().map(|n| 1.0 / n.inertia_kgm2).collect(),
                inverse_mass: d.masses.iter().map(|m| 1.0 / m.mass_kg).collect(),
                inverse_ratio: d.springs.iter().map(|s| 1.0 / s.ratio).collect(),
                vertical: d.vertical.clone(),
                vertical0,
                nodes: d.nodes.clone(),
                springs: d.springs.clone(),
                masses: d.masses.clone(),
                links: d.links.clone(),
                transfer: d.transfer.clone(),
                mass0,
                wheels: d.wheels.clone(),
                motors,
                contact: d.contact.clone().or_else(|| sc.contact.clone()),
                vehicle: d.vehicle,
                omega0,
                theta0,
                motor0,
            });
            motor0 += d.motors.len();
        }
        for sp in &supplies {
            for (k, q) in sp.supply.state_names().iter().enumerate() {
                state_names.push(format!("{}_{q}", sp.name));
                nominal.push(sp.supply.nominal(k));
            }
        }
        let ledger_start = state_names.len();
        let energy_scale = 0.5 * train.effective_mass_kg * 10.0f64.powi(2);
        let has_drives = !networks.is_empty();
        let electrical = !supplies.is_empty()
            || networks.iter().any(|n: &Network| {
                n.motors
                    .iter()
                    .any(|m| !matches!(m.motor.model, crate::motor::MotorModel::Ideal))
            });
        let vertical = networks.iter().any(|n| n.vertical.is_some());
        let uniform_rail = train.rail.is_uniform();
        let ledger_groups = LedgerGroups {
            rigid: chain.is_none(),
            drives: has_drives,
            electrical,
            vertical,
            curving_yaw: has_drives
                && sc
                    .curving
                    .as_ref()
                    .is_some_and(|c| c.wheel_speed_difference),
        };
        for term in LedgerTerm::ALL {
            if ledger_groups.holds(term) {
                state_names.push(term.key().to_string());
                nominal.push(energy_scale);
            }
        }
        if let Some(c) = &mut chain {
            c.ledger0 = state_names.len();
            let nv = train.vehicles.len();
            let share = energy_scale / nv as f64;
            for i in 1..=nv {
                for q in [
                    "resistance_dissipation_j",
                    "curve_resistance_dissipation_j",
                    "gravity_work_j",
                ] {
                    state_names.push(format!("vehicle{i}_{q}"));
                    nominal.push(share);
                }
            }
            for j in 1..nv {
                state_names.push(format!("coupler{j}_work_j"));
                nominal.push(share);
            }
        }
        let mut vehicle_inertia_kg: Vec<f64> = train
            .vehicles
            .iter()
            .map(|v| v.mass_kg + v.rotating_mass_kg)
            .collect();
        for net in &networks {
            vehicle_inertia_kg[net.vehicle] -= net.moved_mass_kg();
        }
        let rigid_inertia_kg =
            train.effective_mass_kg - networks.iter().map(|n| n.moved_mass_kg()).sum::<f64>();
        let mut system = System {
            wheel_columns: Vec::new(),
            n: state_names.len(),
            axles: Self::axle_groups(&networks),
            curving: sc.curving.clone(),
            curving_force,
            curving_column0: 0,
            curving_columns: Vec::new(),
            signal_count: 0,
            g: sc.constants.g,
            inverse_vehicle_inertia: vehicle_inertia_kg.iter().map(|m| 1.0 / m).collect(),
            vehicle_inertia_kg,
            rigid_inertia_kg,
            inverse_rigid_inertia: 1.0 / rigid_inertia_kg,
            train,
            networks,
            supplies,
            chain,
            initial_slack: t.initial_slack,
            traction,
            throttle: sc.driver.throttle.clone(),
            ledger_start,
            ledger_groups,
            uniform_rail,
            electrical,
            state_names,
            nominal,
            energy_scale_j: energy_scale,
        };
        let names = system.signal_names();
        system.signal_count = names.len();
        system.curving_column0 = names.len() - system.curving_signal_names().len();
        if let Some(c) = &system.curving {
            let wheels: usize = system.networks.iter().map(|n| n.wheels.len()).sum();
            let mut col = system.curving_column0 + wheels;
            let lateral = c.misalignment.is_some();
            for i in system.wheeled_vehicles() {
                let force = system.curving_force_state(i).map(|_| {
                    col += 1;
                    col - 1
                });
                let power = lateral.then(|| {
                    col += 1;
                    col - 1
                });
                system.curving_columns.push((i, force, power));
            }
        }
        system.wheel_columns = system
            .networks
            .iter()
            .map(|net| {
                net.wheels
                    .iter()
                    .map(|w| {
                        let name = format!("{}_force_n", w.name);
                        names
                            .iter()
                            .position(|n| *n == name)
                            .expect("every wheel has a force column")
                    })
                    .collect()
            })
            .collect();
        system
    }

    pub fn len(&self) -> usize {
        self.n
    }

    /// The train: its vehicles, track, resistance and rail condition.
    pub fn train(&self) -> &PointMassTrain {
        &self.train
    }

    /// The drive networks, in the order of their states.
    pub fn networks(&self) -> &[Network] {
        &self.networks
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Names of the states, for messages about numerical trouble.
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// The inputs without controllers: full throttle limit, the motors' scenario torques.
    pub fn default_inputs(&self) -> Inputs {
        Inputs {
            throttle_limit: 1.0,
            motor_torque_nm: self
                .networks
                .iter()
                .flat_map(|n| n.motors.iter().map(|m| m.motor.torque_nm))
                .collect(),
            load_force_n: 0.0,
        }
    }

    /// The sum of the wheels' creep forces \[N\] and their mean slip velocity [m/s] at (t, y);
    /// (0, 0) without wheels.
    pub fn wheel_totals(&self, t: f64, y: &[f64]) -> (f64, f64) {
        let (mut force, mut slip, mut count) = (0.0, 0.0, 0usize);
        for net in &self.networks {
            let v = y[self.vehicle_speed_index(net.vehicle)];
            let site = self.site(t, self.vehicle_front(y, net.vehicle), net.vehicle, y);
            let moment = self.body_moment(net, y);
            for k in 0..net.wheels.len() {
                let c = net.wheel_force(k, y, v, site, moment);
                force += c.force;
                slip += c.slip;
                count += 1;
            }
        }
        (force, if count > 0 { slip / count as f64 } else { 0.0 })
    }

    /// The global index of each drive motor by name.
    pub fn motor_index(&self, name: &str) -> Option<usize> {
        self.networks
            .iter()
            .flat_map(|n| n.motors.iter())
            .position(|m| m.motor.name == name)
    }

    /// The node speed's state index and the radius of a wheel, by the wheel's name.
    pub fn wheel_speed(&self, name: &str) -> Option<(usize, f64)> {
        self.networks.iter().find_map(|n| {
            n.wheels
                .iter()
                .find(|w| w.name == name)
                .map(|w| (n.omega0 + w.node, w.radius_m))
        })
    }

    /// The speed of every node of `net` relative to node `from` in the steady drive (twists
    /// constant: ω_to = ω_from/n along every spring); None for nodes not joined to it.
    fn relative_speeds(net: &Network, from: usize) -> Vec<Option<f64>> {
        let mut speed = vec![None; net.nodes.len()];
        speed[from] = Some(1.0);
        let mut changed = true;
        while changed {
            changed = false;
            for s in &net.springs {
                match (speed[s.from], speed[s.to]) {
                    (Some(a), None) => speed[s.to] = Some(a / s.ratio),
                    (None, Some(b)) => speed[s.from] = Some(b * s.ratio),
                    _ => continue,
                }
                changed = true;
            }
        }
        speed
    }

    /// The speed ratio ω_motor/ω_node of motor `motor` (global index) to node `node` of its
    /// drive in the steady drive, or None if the node is not in the motor's drive or not
    /// joined to it by springs.
    pub fn speed_ratio(&self, motor: usize, node: &str) -> Option<f64> {
        let net = self
            .networks
            .iter()
            .find(|n| (n.motor0..n.motor0 + n.motors.len()).contains(&motor))?;
        let m = &net.motors[motor - net.motor0].motor;
        let target = net.nodes.iter().position(|n| n.name == node)?;
        Self::relative_speeds(net, m.node)[target].map(|w| m.ratio / w)
    }

    /// The inertia of node `node`'s drive reflected to it, Σ J_j (ω_j/ω_node)² over the nodes
    /// joined to it [kg m²], and the static load of the drive's wheels \[N\].
    pub fn reflected_inertia_and_load(&self, node: &str) -> Option<(f64, f64)> {
        let net = self
            .networks
            .iter()
            .find(|n| n.nodes.iter().any(|x| x.name == node))?;
        let k = net.nodes.iter().position(|x| x.name == node)?;
        let inertia = Self::relative_speeds(net, k)
            .iter()
            .zip(&net.nodes)
            .filter_map(|(w, n)| w.map(|w| n.inertia_kgm2 * w * w))
            .sum();
        Some((inertia, net.wheels.iter().map(|w| w.load_n).sum()))
    }

    /// The state index of the speed of the vehicle carrying the drive with node `name`.
    pub fn ground_speed_index(&self, name: &str) -> Option<usize> {
        self.networks
            .iter()
            .find(|n| n.nodes.iter().any(|node| node.name == name))
            .map(|n| self.vehicle_speed_index(n.vehicle))
    }

    /// The state index of a drive node's speed by name.
    pub fn node_speed_index(&self, name: &str) -> Option<usize> {
        self.networks.iter().find_map(|n| {
            n.nodes
                .iter()
                .position(|node| node.name == name)
                .map(|k| n.omega0 + k)
        })
    }

    /// The weight w of state i in the energy ½ w y_i²: J of a node speed, k of a twist, the
    /// effective mass of the train's speed; 1/nominal² for any other state.
    pub fn energy_weight(&self, i: usize) -> f64 {
        if i == V {
            return match &self.chain {
                None => self.rigid_inertia_kg,
                Some(_) => self.vehicle_inertia_kg[0],
            };
        }
        if let Some(c) = &self.chain {
            let nv = self.train.vehicles.len();
            if (c.speed0..c.speed0 + nv - 1).contains(&i) {
                return self.vehicle_inertia_kg[i - c.speed0 + 1];
            }
        }
        for net in &self.networks {
            if (net.omega0..net.omega0 + net.nodes.len()).contains(&i) {
                return net.nodes[i - net.omega0].inertia_kgm2;
            }
            if (net.theta0..net.theta0 + net.springs.len()).contains(&i) {
                return net.springs[i - net.theta0].stiffness_nmprad;
            }
            if (net.mass0..net.mass0 + net.masses.len()).contains(&i) {
                return net.masses[i - net.mass0].mass_kg;
            }
            let link0 = net.link0();
            if (link0..link0 + net.links.len()).contains(&i) {
                return net.links[i - link0].stiffness_npm;
            }
        }
        1.0 / self.nominal[i].powi(2)
    }

    /// A magnitude per state: absolute tolerance = atol × nominal.
    pub fn nominal(&self) -> &[f64] {
        &self.nominal
    }

    /// The ledger's energy scale \[J\]: the train's kinetic energy at 10 m/s. The solver holds the
    /// ledger's quadratures to an absolute tolerance of atol times it.
    pub fn energy_scale_j(&self) -> f64 {
        self.energy_scale_j
    }

    /// The first ledger state: every state from it on is a quadrature of the ledger.
    pub fn first_ledger_state(&self) -> usize {
        self.ledger_start
    }

    /// The state of a ledger term, if the system has it.
    pub fn ledger_index(&self, term: LedgerTerm) -> Option<usize> {
        let groups = &self.ledger_groups;
        let before = LedgerTerm::ALL.iter().take_while(|&&t| t != term);
        groups
            .holds(term)
            .then(|| self.ledger_start + before.filter(|&&t| groups.holds(t)).count())
    }

    /// Whether a motor has an electrical model or a supply (otherwise the electrical input is
    /// the motors' work).
    pub fn has_electrical_models(&self) -> bool {
        self.electrical
    }

    /// The value of a ledger quadrature at state y, with a chain's per-vehicle and per-coupler
    /// parts summed.
    pub fn ledger_value(&self, term: LedgerTerm, y: &[f64]) -> f64 {
        let mut v = self.ledger_index(term).map_or(0.0, |i| y[i]);
        if let Some(c) = &self.chain {
            let nv = self.train.vehicles.len();
            let k = match term {
                LedgerTerm::ResistanceDissipation => Some(0),
                LedgerTerm::CurveDissipation => Some(1),
                LedgerTerm::GravityWork => Some(2),
                _ => None,
            };
            if let Some(k) = k {
                v += (0..nv).map(|i| y[c.ledger0 + 3 * i + k]).sum::<f64>();
            }
            if term == LedgerTerm::CouplerWork {
                v += (0..nv - 1).map(|j| y[c.ledger0 + 3 * nv + j]).sum::<f64>();
            }
        }
        v
    }

    /// Indices of the states a steady-state solve may change: the traction lags, the drives'
    /// speeds, twists and motor states, and the supplies' states.
    pub fn free_states(&self) -> Vec<usize> {
        let mut v: Vec<usize> = self.traction.iter().filter_map(|s| s.state).collect();
        v.extend(self.curving_force.iter().map(|e| e.1));
        if let Some(c) = &self.chain {
            let nv = self.train.vehicles.len();
            v.extend(c.speed0..c.speed0 + nv - 1);
            v.extend(c.stroke0..c.stroke0 + nv - 1);
        }
        for net in &self.networks {
            v.extend(net.omega0..net.omega0 + net.state_count());
        }
        for sp in &self.supplies {
            v.extend(sp.state0..sp.state0 + sp.supply.state_count());
        }
        v
    }

    /// States at which to probe the Jacobian's sparsity, so that the pattern holds wherever the
    /// run goes: y itself and y moved by several multiples of each state's nominal size, both
    /// ways (couplers in their slack, their gear and locked, speeds both ways, limits on
    /// both sides).
    pub fn sparsity_probe_states(&self, y: &[f64]) -> Vec<Vec<f64>> {
        let mut probes = vec![y.to_vec()];
        for k in [0.37, 3.1, -3.1, 23.0, -23.0] {
            probes.push(
                y.iter()
                    .zip(&self.nominal)
                    .map(|(a, n)| a + k * n)
                    .collect(),
            );
        }
        probes
    }

    /// The DC-link voltage a motor sees at state y.
    fn link_voltage(link: DcLink, y: &[f64]) -> f64 {
        match link {
            DcLink::None => 0.0,
            DcLink::Fixed { voltage_v } => voltage_v,
            DcLink::State { index } => y[index],
        }
    }

    /// The initial state for a given front position and speed: drive nodes at the rolling
    /// speed of their drive's first wheel (times their speed ratio to it), springs relaxed,
    /// traction lags at zero.
    pub fn initial_state(&self, x_m: f64, v_mps: f64) -> Vec<f64> {
        let mut y = vec![0.0; self.n];
        y[X] = x_m;
        y[V] = v_mps;
        if let Some(c) = &self.chain {
            for i in 1..self.train.vehicles.len() {
                y[c.speed0 + i - 1] = v_mps;
            }
            for (j, k) in c.couplers.iter().enumerate() {
                y[c.stroke0 + j] = self.initial_slack * k.slack_m;
            }
        }
        for sp in &self.supplies {
            let n = sp.supply.state_count();
            sp.supply.initial_state(&mut y[sp.state0..sp.state0 + n]);
        }
        for net in &self.networks {
            if let Some(w) = net.wheels.first() {
                // Every node at its steady speed relative to the wheel (through the springs'
                // ratios: a rotor behind a gear mesh turns ratio times faster); a node not
                // joined to the wheel at the wheel's speed.
                let rel = Self::relative_speeds(net, w.node);
                for (k, r) in rel.iter().enumerate() {
                    y[net.omega0 + k] = v_mps / w.radius_m * r.unwrap_or(1.0);
                }
            }
            y[net.mass0..net.mass0 + net.masses.len()].fill(v_mps);
            for pm in &net.motors {
                let m = &pm.motor;
                let omega_m = y[net.omega0 + m.node] * m.ratio;
                let u_dc = Self::link_voltage(pm.link, &y);
                let n = m.model.state_count();
                m.model
                    .initial_state(omega_m, m.torque_nm, u_dc, &mut y[pm.state0..pm.state0 + n]);
            }
        }
        y
    }

    /// Times where the right-hand side has a kink or a step in time.
    pub fn time_breakpoints(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.throttle.breakpoints().collect();
        for net in &self.networks {
            for pm in &net.motors {
                v.extend(pm.motor.model.time_breakpoints());
            }
        }
        if self.has_adhesion_limits() || self.networks.iter().any(|n| !n.wheels.is_empty()) {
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
        let mut motor = 0;
        for net in &self.networks {
            v.extend(net.nodes.iter().map(|n| format!("{}_omega_radps", n.name)));
            v.extend(net.springs.iter().map(|s| format!("{}_torque_nm", s.name)));
            v.extend(net.masses.iter().map(|m| format!("{}_speed_mps", m.name)));
            v.extend(net.links.iter().map(|l| format!("{}_force_n", l.name)));
            for w in &net.wheels {
                v.push(format!("{}_force_n", w.name));
                v.push(format!("{}_slip_velocity_mps", w.name));
                if Self::loads_vary(net) {
                    v.push(format!("{}_load_n", w.name));
                }
            }
            for pm in &net.motors {
                motor += 1;
                let k = format!("motor{motor}");
                v.push(format!("{k}_torque_nm"));
                v.push(format!("{}_torque_nm", pm.motor.name));
                v.push(format!("{k}_speed_radps"));
                v.push(format!("{k}_torque_command_nm"));
                v.push(format!("{k}_input_power_w"));
                if Self::is_electrical(pm) {
                    v.push(format!("{k}_stator_current_a"));
                    v.push(format!("{k}_stator_frequency_hz"));
                    v.push(format!("{k}_stator_voltage_v"));
                }
            }
        }
        for sp in &self.supplies {
            v.push(format!("{}_dc_voltage_v", sp.name));
            v.push(format!("{}_power_w", sp.name));
        }
        for i in 1..=self.axles.len() {
            for q in AXLE_SIGNALS {
                v.push(format!("axle{i}_{q}"));
            }
        }
        if let Some(c) = &self.chain {
            for i in 2..=self.train.vehicles.len() {
                v.push(format!("vehicle{i}_speed_mps"));
            }
            for j in 1..=c.couplers.len() {
                v.push(format!("coupler{j}_force_n"));
                v.push(format!("coupler{j}_stroke_m"));
            }
        }
        v.extend(self.curving_signal_names());
        v
    }

    /// The state of vehicle `vehicle`'s lagged traction force for the curving tables, if any.
    #[inline]
    fn curving_force_state(&self, vehicle: usize) -> Option<usize> {
        self.curving_force
            .iter()
            .find(|e| e.0 == vehicle)
            .map(|e| e.1)
    }

    /// The vehicles whose drives have wheels, in consist order.
    fn wheeled_vehicles(&self) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .networks
            .iter()
            .filter(|n| !n.wheels.is_empty())
            .map(|n| n.vehicle)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The curving signals, last in the column order: every wheel's rolling radius, each
    /// wheeled vehicle's lagged traction force (where the tables need it) and the power of its
    /// lateral creep forces (with lateral creep).
    fn curving_signal_names(&self) -> Vec<String> {
        let Some(c) = &self.curving else {
            return Vec::new();
        };
        let mut v: Vec<String> = self
            .networks
            .iter()
            .flat_map(|n| {
                n.wheels
                    .iter()
                    .map(|w| format!("{}_rolling_radius_m", w.name))
            })
            .collect();
        for i in self.wheeled_vehicles() {
            if self.curving_force_state(i).is_some() {
                v.push(format!("vehicle{}_curving_traction_force_n", i + 1));
            }
            if c.misalignment.is_some() {
                v.push(format!("vehicle{}_lateral_creep_power_w", i + 1));
            }
        }
        v
    }

    /// Whether a drive's wheel loads change (a vertical model, load transfer, an unbalance):
    /// then each wheel's load is recorded.
    fn loads_vary(net: &Network) -> bool {
        net.vertical.is_some()
            || net.transfer.is_some()
            || net.wheels.iter().any(|w| w.unbalance != 0.0)
    }

    /// Motors with an electrical model report stator current, frequency and voltage.
    fn is_electrical(pm: &PlacedMotor) -> bool {
        matches!(pm.motor.model, crate::motor::MotorModel::Induction(_))
    }

    /// Each axle's drive (index) and wheels, in the order of the `axle<k>_` signals.
    pub fn axles(&self) -> &[(usize, Vec<usize>)] {
        &self.axles
    }

    /// The axles (wheelsets) of the drives, numbered from 1 in the drives' order
    /// ([`crate::mechanics::axle_groups`]).
    fn axle_groups(networks: &[Network]) -> Vec<(usize, Vec<usize>)> {
        networks
            .iter()
            .enumerate()
            .flat_map(|(n, net)| {
                crate::mechanics::axle_groups(&net.wheels, net.masses.len())
                    .into_iter()
                    .map(move |g| (n, g))
            })
            .collect()
    }

    /// The number of signals [`System::signals`] writes.
    pub fn signal_count(&self) -> usize {
        self.signal_count
    }

    /// Where the wheels of vehicle `vehicle` run at time t with the train's front at x, at
    /// state y (the vehicle's lagged traction force for the curving tables, as a value).
    #[inline]
    fn site<S: Real + From<T>, T: Real>(
        &self,
        t: T,
        front_m: S,
        vehicle: usize,
        y: &[S],
    ) -> WheelSite<'_, S> {
        WheelSite {
            t: S::from(t),
            front_m,
            rail: &self.train.rail,
            track: &self.train.track,
            curving: self.curving.as_ref(),
            traction_force_n: self.curving_force_state(vehicle).map_or(0.0, |i| y[i].re()),
            g: self.g,
            uniform_rail_factor: self
                .uniform_rail
                .then(|| S::from(self.train.rail.time_factor(t))),
        }
    }

    /// The state index of vehicle i's speed ([`V`] for every vehicle of a rigid train).
    #[inline]
    pub fn vehicle_speed_index(&self, i: usize) -> usize {
        match &self.chain {
            Some(c) if i > 0 => c.speed0 + i - 1,
            _ => V,
        }
    }

    /// The front position of vehicle i: x − offset_i, less the strokes of the couplers ahead.
    ///
    /// The strokes enter as values only: the few millimetres they move a vehicle along the line
    /// change its gradient and curvature negligibly, and carrying them into the Jacobian would
    /// couple every vehicle to every coupler ahead of it and fill the chain's sparse pattern.
    /// The ledger stays exact: the potential energy uses the same positions.
    #[inline]
    pub fn vehicle_front<S: Real>(&self, y: &[S], i: usize) -> S {
        let mut front = y[X] - self.train.offsets_m[i];
        if let Some(c) = &self.chain {
            for j in 0..i {
                front = front - y[c.stroke0 + j].re();
            }
        }
        front
    }

    /// Total adhesion limit [N] of the units that have one.
    fn adhesion_limit_total<S: Real>(&self, t: f64, y: &[S]) -> S {
        self.traction
            .iter()
            .filter_map(|s| {
                let front = self.vehicle_front(y, s.vehicle).re();
                let x = front + self.train.offsets_m[s.vehicle];
                let v = y[self.vehicle_speed_index(s.vehicle)];
                self.train.adhesion_limit(s.vehicle, t, x, v)
            })
            // From −0 as f64's sum.
            .fold(S::from(-0.0), |sum, limit| sum + limit)
    }

    /// Throttle command at t: the driver's schedule, capped by the controllers.
    #[inline]
    pub fn throttle(&self, t: f64, inputs: &Inputs) -> f64 {
        self.throttle_at(t, inputs.throttle_limit)
    }

    /// [`System::throttle`] with the throttle limit `limit`: the schedule's value, no more
    /// than the limit, within [0, 1] (as f64's `min` and `clamp` for values that are not NaN).
    fn throttle_at<S: Real>(&self, t: S, limit: S) -> S {
        let u = self.throttle.value(t);
        let u = S::select(Cmp::Lt, limit, u, limit, u);
        let zero = S::zero();
        let one = S::from(1.0);
        S::select(Cmp::Lt, u, zero, zero, S::select(Cmp::Gt, u, one, one, u))
    }

    /// The force of traction unit `slot` at throttle u; writes its lag's derivative when `dy`
    /// is given.
    #[inline]
    fn unit_force<S: Real>(
        &self,
        slot: &TractionSlot,
        t: f64,
        y: &[S],
        u: f64,
        dy: Option<&mut [S]>,
    ) -> S {
        let tc = self.train.vehicles[slot.vehicle]
            .traction
            .as_ref()
            .expect("slot of a traction unit");
        let v = y[self.vehicle_speed_index(slot.vehicle)];
        let x = self.vehicle_front(y, slot.vehicle).re() + self.train.offsets_m[slot.vehicle];
        let mut available = tc.available(v);
        if let Some(limit) = self.train.adhesion_limit(slot.vehicle, t, x, v) {
            available = crate::real::min(available, limit);
        }
        let command = available * u;
        match slot.state {
            Some(i) => {
                if let Some(dy) = dy {
                    dy[i] = (command - y[i]) / tc.response_time_s;
                }
                y[i]
            }
            None => command,
        }
    }

    /// The totals over the train at state y: tractive force of units and wheels, resistance,
    /// curve resistance, gravity.
    pub fn forces(&self, t: f64, y: &[f64], inputs: &Inputs) -> TrainForces<f64> {
        let mut total = self.forces_but_wheels(t, y, inputs);
        total.traction += self.wheel_totals(t, y).0;
        total
    }

    /// [`System::forces`] with the traction of the traction units only.
    fn forces_but_wheels(&self, t: f64, y: &[f64], inputs: &Inputs) -> TrainForces<f64> {
        let u = self.throttle(t, inputs);
        let mut total = TrainForces {
            traction: 0.0,
            resistance: 0.0,
            curve_resistance: 0.0,
            gravity: 0.0,
        };
        for slot in &self.traction {
            total.traction += self.unit_force(slot, t, y, u, None);
        }
        for i in 0..self.train.vehicles.len() {
            let f = self.train.vehicle_forces(
                i,
                self.vehicle_front(y, i),
                y[self.vehicle_speed_index(i)],
            );
            total.resistance += f.resistance;
            total.curve_resistance += f.curve_resistance;
            total.gravity += f.gravity;
        }
        total
    }

    /// The pitch moment on the body of the vehicle carrying `net` about its centre of gravity
    /// [N m], from the links of all drives on it and its couplers ([`crate::mechanics::LoadTransfer`]);
    /// zero without load transfer. The check is inlined into the right-hand side, the sum
    /// (which the compiler does not inline) only called for a drive with load transfer.
    #[inline]
    pub fn body_moment<S: Real>(&self, net: &Network, y: &[S]) -> S {
        match &net.transfer {
            Some(tr) => self.transferred_moment(net, tr, y),
            None => S::zero(),
        }
    }

    /// [`System::body_moment`] of a drive with load transfer `tr`.
    fn transferred_moment<S: Real>(&self, net: &Network, tr: &LoadTransfer, y: &[S]) -> S {
        let i = net.vehicle;
        let v = y[self.vehicle_speed_index(i)];
        let mut m = S::zero();
        for other in self.networks.iter().filter(|n| n.vehicle == i) {
            m += other.body_moment(y, v);
        }
        if let Some(c) = &self.chain {
            let arm = tr.coupler_height_m - tr.cg_height_m;
            if i > 0 {
                m += self.coupler_force(c, i - 1, y).0 * arm;
            }
            if i + 1 < self.train.vehicles.len() {
                m -= self.coupler_force(c, i, y).0 * arm;
            }
        }
        m
    }

    /// The force of coupler j \[N\] (draft positive) and its stroke rate [m/s].
    #[inline]
    pub fn coupler_force<S: Real>(&self, chain: &Chain, j: usize, y: &[S]) -> (S, S) {
        let rate = y[self.vehicle_speed_index(j)] - y[self.vehicle_speed_index(j + 1)];
        (chain.couplers[j].force(y[chain.stroke0 + j], rate), rate)
    }

    /// Puts every traction unit's lag at its command and every coupler of a chain, at rest, at
    /// the stroke that gives each vehicle the train's mean acceleration at state y. With e_i the
    /// force on vehicle i but its couplers' (traction, resistance, gravity: the right-hand side
    /// at y less the couplers' forces there), M_i its inertia and a = Σ e_i / Σ M_i, coupler i
    /// (behind vehicle i) carries F_i = F_{i−1} + e_i − M_i a ([`Coupler::stroke_at`]). A
    /// steady start's Gauss-Newton begins there: inside the slack a draft gear's force does not
    /// depend on its stroke, so from a bunched or stretched train no step can take a gear out
    /// of its slack to the force its vehicles need. A stroke already carrying its force (within
    /// 1e-9 of the largest) is kept, and so are the others where no stroke carries it. Returns
    /// a [m/s²]; None, and y as it was, for a train without couplers.
    pub fn balanced_strokes(&self, t: f64, y: &mut [f64], inputs: &Inputs) -> Option<f64> {
        let c = self.chain.as_ref()?;
        let nv = self.train.vehicles.len();
        let mut dy = vec![0.0; y.len()];
        // The traction units' lags at their commands first: the force the train needs is the
        // force they will give, not the one they start from.
        self.rhs(t, y, inputs, &mut dy);
        for slot in &self.traction {
            if let (Some(i), Some(tc)) = (slot.state, &self.train.vehicles[slot.vehicle].traction) {
                y[i] += dy[i] * tc.response_time_s;
            }
        }
        self.rhs(t, y, inputs, &mut dy);
        let forces: Vec<f64> = (0..nv - 1).map(|j| self.coupler_force(c, j, y).0).collect();
        let external: Vec<f64> = (0..nv)
            .map(|i| {
                let ahead = if i > 0 { forces[i - 1] } else { 0.0 };
                let behind = forces.get(i).copied().unwrap_or(0.0);
                dy[self.vehicle_speed_index(i)] / self.inverse_vehicle_inertia[i] - ahead + behind
            })
            .collect();
        let inertia: f64 = self.inverse_vehicle_inertia.iter().map(|r| 1.0 / r).sum();
        let a = external.iter().sum::<f64>() / inertia;
        let wanted: Vec<f64> = external[..nv - 1]
            .iter()
            .zip(&self.inverse_vehicle_inertia)
            .scan(0.0, |carried, (e, r)| {
                *carried += e - a / r;
                Some(*carried)
            })
            .collect();
        let scale = wanted.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        for (j, (&f, &now)) in wanted.iter().zip(&forces).enumerate() {
            if (f - now).abs() <= 1e-9 * scale {
                continue;
            }
            if let Some(x) = c.couplers[j].stroke_at(f) {
                y[c.stroke0 + j] = x;
            }
        }
        Some(a)
    }

    /// Whether the train is a chain of vehicles on couplers.
    pub fn has_couplers(&self) -> bool {
        self.chain.is_some()
    }

    /// dy/dt = f(t, y) with the held inputs. Allocates nothing: the speed derivatives gather
    /// each vehicle's forces before they are divided by its mass.
    #[inline]
    pub fn rhs<S: Real>(&self, t: f64, y: &[S], inputs: &Inputs, dy: &mut [S]) {
        self.rhs_and_probe(t, y, inputs, dy, None);
    }

    /// [`System::rhs`] with time and the inputs in a scalar of their own: the traced
    /// right-hand side (`codegen`) takes them as inputs of its tape.
    pub fn rhs_with_inputs<S: Real + From<T>, T: Real>(
        &self,
        t: T,
        y: &[S],
        inputs: &Inputs<T>,
        dy: &mut [S],
    ) {
        self.rhs_and_probe(t, y, inputs, dy, None);
    }

    /// [`System::rhs`], with `probe` also what the signals take from the evaluation.
    #[inline]
    fn rhs_and_probe<S: Real + From<T>, T: Real>(
        &self,
        t: T,
        y: &[S],
        inputs: &Inputs<T>,
        dy: &mut [S],
        mut probe: Option<&mut Probe<S>>,
    ) {
        let zero = S::zero();
        let nv = self.train.vehicles.len();
        // The lead vehicle's force accumulator starts with the held load (zero in a run).
        let load_force = S::from(inputs.load_force_n);
        dy[V] = load_force;
        if let Some(c) = &self.chain {
            dy[c.speed0..c.speed0 + nv - 1].fill(zero);
        }
        // The derivative slot of a dynamic DC link's voltage gathers its inverters' load.
        for sp in &self.supplies {
            if sp.supply.state_count() > 0 {
                dy[sp.state0] = zero;
            }
        }
        for &(_, i) in &self.curving_force {
            dy[i] = zero;
        }
        let mut unit_work = y[V] * load_force;
        let mut unit_traction = zero;
        // The throttle and the traction units take time and the throttle limit as values.
        let u = if self.traction.is_empty() {
            0.0
        } else {
            self.throttle_at(S::from(t), S::from(inputs.throttle_limit))
                .re()
        };
        for slot in &self.traction {
            let f = self.unit_force(slot, t.re(), y, u, Some(dy));
            let iv = self.vehicle_speed_index(slot.vehicle);
            dy[iv] += f;
            unit_work += f * y[iv];
            unit_traction += f;
        }
        let (mut motor, mut damping, mut contact) = (zero, zero, zero);
        let (mut input, mut motor_loss, mut converter_loss) = (zero, zero, zero);
        let (mut track_input, mut vertical, mut yaw) = (zero, zero, zero);
        let (mut wheel0, mut spring0) = (0, 0);
        for net in &self.networks {
            let iv = self.vehicle_speed_index(net.vehicle);
            let site = self.site(t, self.vehicle_front(y, net.vehicle), net.vehicle, y);
            let moment = self.body_moment(net, y);
            let (nw, ns, nm) = (net.wheels.len(), net.springs.len(), net.motors.len());
            let seen = probe.as_deref_mut().map(|pr| NetworkProbe {
                contacts: &mut pr.contacts[wheel0..wheel0 + nw],
                spring_torques_nm: &mut pr.spring_torques_nm[spring0..spring0 + ns],
                motors: &mut pr.motors[net.motor0..net.motor0 + nm],
            });
            wheel0 += nw;
            spring0 += ns;
            let p = net.rhs(y, y[iv], site, moment, &inputs.motor_torque_nm, dy, seen);
            dy[iv] += p.traction_force;
            motor += p.motor;
            damping += p.damping;
            contact += p.contact;
            input += p.input;
            motor_loss += p.motor_loss;
            converter_loss += p.converter_loss;
            track_input += p.track_input;
            vertical += p.vertical_absorbed;
            yaw += p.curving_yaw;
            if let Some(i) = self.curving_force_state(net.vehicle) {
                dy[i] += p.wheel_force;
            }
        }
        if let Some(c) = &self.curving {
            for &(_, i) in &self.curving_force {
                dy[i] = (dy[i] - y[i]) / c.traction_force_lag_s;
            }
        }
        for sp in &self.supplies {
            let n = sp.supply.state_count();
            if n > 0 {
                let load = dy[sp.state0];
                let r = sp.supply.evaluate(
                    &y[sp.state0..sp.state0 + n],
                    load,
                    &mut dy[sp.state0..sp.state0 + n],
                );
                input += r.line_w;
                converter_loss += r.loss_w;
            }
        }
        if let Some(c) = &self.chain {
            for j in 0..nv - 1 {
                let (f, rate) = self.coupler_force(c, j, y);
                dy[c.stroke0 + j] = rate;
                dy[self.vehicle_speed_index(j)] -= f;
                dy[self.vehicle_speed_index(j + 1)] += f;
                dy[c.ledger0 + 3 * nv + j] = f * rate;
            }
        }
        let (mut resistance, mut curve, mut gravity) = (zero, zero, zero);
        match &self.chain {
            None => {
                let f = self.train.forces(y[X], y[V], unit_traction);
                dy[V] = (dy[V] - f.resistance - f.curve_resistance - f.gravity)
                    * self.inverse_rigid_inertia;
                if let Some(pr) = probe.as_deref_mut() {
                    pr.forces = f;
                }
                resistance = f.resistance * y[V];
                curve = f.curve_resistance * y[V];
                gravity = f.gravity * y[V];
            }
            Some(c) => {
                let mut front = y[X];
                let mut total = TrainForces {
                    traction: unit_traction,
                    resistance: zero,
                    curve_resistance: zero,
                    gravity: zero,
                };
                for i in 0..nv {
                    let iv = self.vehicle_speed_index(i);
                    let v = y[iv];
                    let f = self.train.vehicle_forces(i, front, v);
                    total.resistance += f.resistance;
                    total.curve_resistance += f.curve_resistance;
                    total.gravity += f.gravity;
                    let veh = &self.train.vehicles[i];
                    dy[iv] = (dy[iv] - f.resistance - f.curve_resistance - f.gravity)
                        * self.inverse_vehicle_inertia[i];
                    dy[c.ledger0 + 3 * i] = f.resistance * v;
                    dy[c.ledger0 + 3 * i + 1] = f.curve_resistance * v;
                    dy[c.ledger0 + 3 * i + 2] = -(f.gravity * v);
                    if i + 1 < nv {
                        // Strokes as values, as in vehicle_front.
                        front = front - (veh.length_m + y[c.stroke0 + i].re());
                    }
                }
                if let Some(pr) = probe {
                    pr.forces = total;
                }
            }
        }
        dy[X] = y[V];
        // The wheels' work on the train is internal to the ledger: motor work minus the
        // drives' dissipation reaches the train through them. A chain keeps its resistance,
        // curve, gravity and coupler terms per vehicle and coupler (above).
        // The ledger's terms, group by group in the order of LedgerTerm::ALL (no coupler term
        // here: a chain keeps its own above).
        let groups = &self.ledger_groups;
        let mut at = self.ledger_start;
        let mut put = |terms: &[S]| {
            dy[at..at + terms.len()].copy_from_slice(terms);
            at += terms.len();
        };
        put(&[unit_work]);
        if groups.rigid {
            put(&[resistance, curve, -gravity]);
        }
        if groups.drives {
            put(&[motor, damping, contact]);
        }
        if groups.electrical {
            put(&[input, motor_loss, converter_loss]);
        }
        if groups.vertical {
            put(&[track_input, vertical]);
        }
        if groups.curving_yaw {
            put(&[yaw]);
        }
    }

    /// Kinetic energy of the vehicles' bodies with their rotating masses \[J\] (the drives'
    /// nodes and masses count in their networks' energies).
    pub fn kinetic_energy(&self, y: &[f64]) -> f64 {
        match &self.chain {
            None => 0.5 * self.rigid_inertia_kg * y[V] * y[V],
            Some(_) => self
                .vehicle_inertia_kg
                .iter()
                .enumerate()
                .map(|(i, m)| 0.5 * m * y[self.vehicle_speed_index(i)].powi(2))
                .sum(),
        }
    }

    /// Potential energy of the vehicles \[J\].
    pub fn potential_energy(&self, y: &[f64]) -> f64 {
        (0..self.train.vehicles.len())
            .map(|i| {
                self.train
                    .vehicle_potential_energy(i, self.vehicle_front(y, i))
            })
            .sum()
    }

    /// Magnetic energy of the motors and energy of the DC links at state y \[J\].
    pub fn electrical_energy(&self, y: &[f64]) -> f64 {
        let motors: f64 = self.networks.iter().map(|n| n.magnetic_energy(y)).sum();
        let links: f64 = self
            .supplies
            .iter()
            .map(|sp| {
                let n = sp.supply.state_count();
                sp.supply.stored_energy(&y[sp.state0..sp.state0 + n])
            })
            .sum();
        motors + links
    }

    /// The buffers [`System::signals`] works in.
    pub fn signal_buffers(&self) -> SignalBuffers {
        SignalBuffers {
            derivative: vec![0.0; self.len()],
            probe: self.probe(),
        }
    }

    /// The buffers of what one evaluation shows the signals, in the scalar S.
    pub(crate) fn probe<S: Real>(&self) -> Probe<S> {
        let zero = S::zero();
        let none = WheelContact {
            force: zero,
            slip: zero,
            rolling_radius_m: 0.0,
            yaw_speed: zero,
            lateral_force: zero,
            lateral_slip: zero,
            load_n: zero,
        };
        let idle = MotorOutput {
            torque_nm: zero,
            input_w: zero,
            motor_loss_w: zero,
            converter_loss_w: zero,
            stator_current_a: 0.0,
            stator_frequency_hz: 0.0,
            stator_voltage_v: 0.0,
        };
        let count = |f: fn(&Network) -> usize| self.networks.iter().map(f).sum();
        Probe {
            contacts: vec![none; count(|n| n.wheels.len())],
            spring_torques_nm: vec![zero; count(|n| n.springs.len())],
            motors: vec![idle; count(|n| n.motors.len())],
            forces: TrainForces {
                traction: zero,
                resistance: zero,
                curve_resistance: zero,
                gravity: zero,
            },
        }
    }

    /// Writes the signals of [`System::signal_names`] at (t, y) into `out`, and the derivative
    /// f(t, y) they are taken from into `buffers.derivative` (the wheels' forces and the lead
    /// vehicle's acceleration are those of one right-hand side evaluation).
    pub fn signals(
        &self,
        t: f64,
        y: &[f64],
        inputs: &Inputs,
        out: &mut [f64],
        buffers: &mut SignalBuffers,
    ) {
        self.signals_with(
            t,
            y,
            inputs,
            out,
            &mut buffers.derivative,
            &mut buffers.probe,
        );
    }

    /// [`System::signals`] with time and the inputs in a scalar of their own (as
    /// [`System::rhs_with_inputs`]), the derivative into `derivative`, in the buffers `probe`.
    pub(crate) fn signals_with<S: Real + From<T>, T: Real>(
        &self,
        t: T,
        y: &[S],
        inputs: &Inputs<T>,
        out: &mut [S],
        derivative: &mut [S],
        probe: &mut Probe<S>,
    ) {
        self.rhs_and_probe(t, y, inputs, derivative, Some(probe));
        let probe = &*probe;
        // Each wheel's force goes into its own column; the totals and the axle signals are
        // read from there.
        let mut forces = probe.forces;
        let x = y[X];
        out[0] = S::from(t);
        out[1] = x;
        out[2] = y[V];
        out[4] = S::from(1000.0 * self.train.track.gradient(x));
        out[5] = self.train.track.curvature(x);
        out[7] = forces.resistance;
        out[8] = forces.curve_resistance;
        out[9] = forces.gravity;
        out[10] = self.throttle_at(S::from(t), S::from(inputs.throttle_limit));
        let mut k = BASE_SIGNALS.len();
        if self.has_adhesion_limits() {
            out[k] = self.adhesion_limit_total(t.re(), y);
            k += 1;
        }
        // The wheels' count over the drives (for the curving block); the vehicles' lateral
        // creep power is summed in its columns.
        let (mut wheel, mut spring) = (0, 0);
        for &(_, _, power) in &self.curving_columns {
            if let Some(col) = power {
                out[col] = S::zero();
            }
        }
        for net in &self.networks {
            for i in 0..net.nodes.len() {
                out[k] = y[net.omega0 + i];
                k += 1;
            }
            for _ in 0..net.springs.len() {
                out[k] = probe.spring_torques_nm[spring];
                spring += 1;
                k += 1;
            }
            for i in 0..net.masses.len() {
                out[k] = y[net.mass0 + i];
                k += 1;
            }
            let v = y[self.vehicle_speed_index(net.vehicle)];
            for i in 0..net.links.len() {
                out[k] = net.link_force(i, y, v).0;
                k += 1;
            }
            let loads_vary = Self::loads_vary(net);
            for _ in 0..net.wheels.len() {
                let c = probe.contacts[wheel];
                out[k] = c.force;
                out[k + 1] = c.slip;
                k += 2;
                if self.curving.is_some() {
                    out[self.curving_column0 + wheel] = S::from(c.rolling_radius_m);
                    if let Some(&(_, _, Some(col))) =
                        self.curving_columns.iter().find(|e| e.0 == net.vehicle)
                    {
                        out[col] += c.lateral_force * c.lateral_slip;
                    }
                }
                wheel += 1;
                if loads_vary {
                    out[k] = c.load_n;
                    k += 1;
                }
            }
            for (j, pm) in net.motors.iter().enumerate() {
                let o = probe.motors[net.motor0 + j];
                out[k] = o.torque_nm;
                out[k + 1] = o.torque_nm;
                out[k + 2] = y[net.omega0 + pm.motor.node] * pm.motor.ratio;
                out[k + 3] = S::from(inputs.motor_torque_nm[net.motor0 + j]);
                out[k + 4] = o.input_w;
                k += 5;
                if Self::is_electrical(pm) {
                    out[k] = S::from(o.stator_current_a);
                    out[k + 1] = S::from(o.stator_frequency_hz);
                    out[k + 2] = S::from(o.stator_voltage_v);
                    k += 3;
                }
            }
        }
        for (n, net) in self.networks.iter().enumerate() {
            for w in 0..net.wheels.len() {
                forces.traction += out[self.wheel_columns[n][w]];
            }
        }
        out[6] = forces.traction;
        // The lead vehicle's acceleration (of the whole train when it is rigid).
        out[3] = derivative[V];
        for (i, sp) in self.supplies.iter().enumerate() {
            let n = sp.supply.state_count();
            let x = &y[sp.state0..sp.state0 + n];
            out[k] = sp.supply.dc_voltage(x);
            // The load of the link: the inputs of its motors.
            let mut load = S::zero();
            for net in &self.networks {
                for (j, pm) in net.motors.iter().enumerate() {
                    if pm.motor.supply == Some(i) {
                        load += probe.motors[net.motor0 + j].input_w;
                    }
                }
            }
            let mut dx = [S::zero(); 3];
            out[k + 1] = sp.supply.evaluate(x, load, &mut dx[..n]).line_w;
            k += 2;
        }
        for (n, group) in &self.axles {
            let net = &self.networks[*n];
            let (mut f, mut slip, mut load) = (S::zero(), S::zero(), S::zero());
            let varies = Self::loads_vary(net);
            for &i in group {
                let c = self.wheel_columns[*n][i];
                f += out[c];
                slip += out[c + 1];
                load += if varies {
                    out[c + 2]
                } else {
                    S::from(net.wheels[i].load_n)
                };
            }
            let v = y[self.vehicle_speed_index(net.vehicle)];
            slip = slip / group.len() as f64;
            let v = net.axle_speed(group[0], y, v);
            let v_ref = match &net.contact {
                Some(crate::contact::ContactLaw::Polach { model, .. }) => {
                    crate::contact::polach::reference_speed(v, model.regularisation_speed_mps)
                }
                _ => v.abs(),
            };
            out[k] = f;
            out[k + 1] = slip;
            out[k + 2] = load;
            out[k + 3] = slip / v_ref;
            out[k + 4] = f / load;
            k += AXLE_SIGNALS.len();
        }
        if let Some(c) = &self.chain {
            for i in 1..self.train.vehicles.len() {
                out[k] = y[self.vehicle_speed_index(i)];
                k += 1;
            }
            for j in 0..c.couplers.len() {
                out[k] = self.coupler_force(c, j, y).0;
                out[k + 1] = y[c.stroke0 + j];
                k += 2;
            }
        }
        for &(i, force, _) in &self.curving_columns {
            if let (Some(col), Some(s)) = (force, self.curving_force_state(i)) {
                out[col] = y[s];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each ledger term's state, found from the groups, carries the term's name, and the terms
    /// held follow each other from the first ledger state: for the default start (a chain with
    /// drives and V/f motors) and for SD1 (a rigid train with one drive).
    #[test]
    fn a_ledger_index_names_its_term() {
        let sd1 = include_str!("../../../../benchmarks/sd1.toml");
        for (name, text) in [("default", crate::DEFAULT_SCENARIO), ("sd1", sd1)] {
            let sc = crate::scenario::load(name, text, vec![])
                .expect("a scenario")
                .0;
            let system = System::new(&sc);
            let held: Vec<usize> = LedgerTerm::ALL
                .into_iter()
                .filter_map(|term| {
                    let i = system.ledger_index(term)?;
                    assert_eq!(system.state_names()[i], term.key(), "{name}");
                    Some(i)
                })
                .collect();
            let first = system.first_ledger_state();
            assert_eq!(
                held,
                (first..first + held.len()).collect::<Vec<_>>(),
                "{name}"
            );
            assert!(held.len() >= 4, "{name}: {held:?}");
        }
    }
}

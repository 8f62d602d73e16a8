//! One-dimensional mechanical networks of drive trains, in the manner of Modelica's
//! Mechanics.Rotational: rotational inertias as nodes; spring-dampers (with an optional ratio,
//! for an elastic gear mesh) between two nodes; wheels, which link a node's rotation to the
//! train's translation through the wheel-rail contact; motors, which apply a torque to a node.
//! The user draws any topology; nothing is hard-wired.
//!
//! States: the angular speed ω of every node, the twist θ of every spring (twist coordinates
//! keep the elastic states small and accurate, design notes) and the states of the motors'
//! models ([`crate::motor`]). With
//! θ̇ = ω_a/n − ω_b for a spring of ratio n from node a to node b:
//!
//! ```text
//! M_s   = k θ + c θ̇                       spring torque (on b, and −M_s/n on a)
//! F_w   = F_contact(Q, ω r − v, v)         wheel: creep force on the train, −r F_w on its node
//! J dω/dt = Σ torques on the node,  dθ/dt = ω_a/n − ω_b
//! ```
//!
//! Energy: ½ J ω² per node, ½ k θ² per spring; dissipation c θ̇² per spring and F_w (ω r − v)
//! per wheel; motor work T ω, drawn from the motor's electrical input less its losses.

use crate::contact::{AxleRole, ContactLaw, RailCondition};
use crate::motor::{MotorModel, MotorOutput};
use crate::vertical::{RailSide, VerticalTrack};

/// States of a wheel's vertical model.
const VERTICAL: usize = VerticalTrack::STATES.len();
use crate::real::Real;
use crate::track::Track;

/// A rotational inertia.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub name: String,
    pub inertia_kgm2: f64,
}

/// A spring-damper between two nodes: twist θ = φ_from/ratio − φ_to.
#[derive(Clone, Debug, PartialEq)]
pub struct Spring {
    pub name: String,
    pub from: usize,
    pub to: usize,
    /// The stiffness of the linear law, or of the backlash law in contact; for a curve its
    /// slope at zero twist (for the modal energy weights).
    pub stiffness_nmprad: f64,
    pub damping_nmsprad: f64,
    /// Speed ratio from → to (a gear mesh); 1 for a coupling or a shaft.
    pub ratio: f64,
    pub law: SpringLaw,
}

/// The elastic torque of a spring against its twist.
#[derive(Clone, Debug, PartialEq)]
pub enum SpringLaw {
    /// T = k θ.
    Linear,
    /// A gear mesh with total clearance b: T = k (θ ∓ b/2) beyond ±b/2, nothing (not even
    /// damping) inside the gap.
    Backlash { clearance_rad: f64 },
    /// A piecewise-linear curve through (θ_i, T_i), rising, through the origin, continued with
    /// its end slopes.
    Curve { points: Vec<(f64, f64)> },
}

impl Spring {
    /// Elastic torque and whether the damper acts (the backlash gap carries nothing).
    #[inline]
    pub fn elastic_torque<S: Real>(&self, twist: S) -> (S, bool) {
        match &self.law {
            SpringLaw::Linear => (twist * self.stiffness_nmprad, true),
            SpringLaw::Backlash { clearance_rad } => {
                let half = 0.5 * clearance_rad;
                if twist.re() > half {
                    ((twist - half) * self.stiffness_nmprad, true)
                } else if twist.re() < -half {
                    ((twist + half) * self.stiffness_nmprad, true)
                } else {
                    (S::zero(), false)
                }
            }
            SpringLaw::Curve { points } => {
                let xr = twist.re();
                let k = points
                    .windows(2)
                    .position(|w| xr <= w[1].0)
                    .unwrap_or(points.len() - 2);
                let ((x0, t0), (x1, t1)) = (points[k], points[k + 1]);
                ((twist - x0) * ((t1 - t0) / (x1 - x0)) + t0, true)
            }
        }
    }

    /// Elastic energy ∫₀^θ T dθ' [J].
    pub fn elastic_energy(&self, twist: f64) -> f64 {
        match &self.law {
            SpringLaw::Linear => 0.5 * self.stiffness_nmprad * twist * twist,
            SpringLaw::Backlash { clearance_rad } => {
                let d = (twist.abs() - 0.5 * clearance_rad).max(0.0);
                0.5 * self.stiffness_nmprad * d * d
            }
            SpringLaw::Curve { .. } => {
                // Exact for a piecewise-linear torque: the trapezoids between the breakpoints
                // passed on the way from 0 to θ.
                let (a, b) = if twist >= 0.0 {
                    (0.0, twist)
                } else {
                    (twist, 0.0)
                };
                let mut cuts = vec![a];
                if let SpringLaw::Curve { points } = &self.law {
                    cuts.extend(points.iter().map(|p| p.0).filter(|&x| x > a && x < b));
                }
                cuts.push(b);
                let area: f64 = cuts
                    .windows(2)
                    .map(|w| {
                        0.5 * (w[1] - w[0])
                            * (self.elastic_torque(w[0]).0 + self.elastic_torque(w[1]).0)
                    })
                    .sum();
                if twist >= 0.0 {
                    area
                } else {
                    -area
                }
            }
        }
    }
}

/// A wheel on the rail: its node's rotation drives the train through the contact.
#[derive(Clone, Debug, PartialEq)]
pub struct Wheel {
    pub name: String,
    pub node: usize,
    pub radius_m: f64,
    pub load_n: f64,
    /// Distance behind the train's front [m], for the rail condition under it.
    pub offset_m: f64,
    /// The first axle of the train (rail condition: leading axle).
    pub leading: bool,
    /// The rail it runs on, for the irregularity under it.
    pub side: RailSide,
}

/// A motor: torque on a node through a ratio (T_node = ratio × T_motor, ω_motor = ratio ×
/// ω_node), with its model (ideal, torque source, induction machine) and its supply.
#[derive(Clone, Debug, PartialEq)]
pub struct Motor {
    pub name: String,
    pub node: usize,
    pub ratio: f64,
    /// Torque demand at the motor shaft [N m]; a wheel-slip controller modulates it.
    pub torque_nm: f64,
    pub model: MotorModel,
    /// Index of the supply in the scenario's supplies, if the motor draws from one.
    pub supply: Option<usize>,
}

/// Where a motor's DC-link voltage comes from, resolved when the system is assembled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DcLink {
    /// No supply (ideal and torque-source motors): the motor is its own source.
    None,
    /// A stiff DC link.
    Fixed { voltage_v: f64 },
    /// A DC link with dynamics: its voltage is state `index`, whose derivative slot gathers the
    /// load until the supply is evaluated.
    State { index: usize },
}

/// The most states a motor model has.
pub const MAX_MOTOR_STATES: usize = 4;

/// A motor placed in the system: its states start at `state0`.
#[derive(Clone, Debug)]
pub struct PlacedMotor {
    pub motor: Motor,
    pub state0: usize,
    pub link: DcLink,
}

/// A drive network with its state offsets in the system's state vector.
#[derive(Clone, Debug)]
pub struct Network {
    pub nodes: Vec<Node>,
    pub springs: Vec<Spring>,
    pub wheels: Vec<Wheel>,
    pub motors: Vec<PlacedMotor>,
    /// The contact law of the wheels (the scenario requires one when there are wheels).
    pub contact: Option<ContactLaw>,
    /// The vehicle (consist position from 0) that carries the drive; its wheels' offsets are
    /// measured from that vehicle's front.
    pub vehicle: usize,
    /// The vertical wheel-track model of the wheels, if the dynamic wheel load is wanted.
    pub vertical: Option<VerticalTrack>,
    /// Index of the first vertical state; wheel k's are at vertical0 + 6k.
    pub vertical0: usize,
    /// Index of the first node speed; node k is at omega0 + k.
    pub omega0: usize,
    /// Index of the first twist; spring k is at theta0 + k.
    pub theta0: usize,
    /// Global index of this network's first motor in the inputs' torque commands.
    pub motor0: usize,
}

/// Where and when the wheels run: time, the train's front position, the rail condition and
/// the line.
#[derive(Clone, Copy)]
pub struct WheelSite<'a> {
    pub t: f64,
    pub x_m: f64,
    pub rail: &'a RailCondition,
    pub track: &'a Track,
}

/// Powers of a network at one instant, for the energy ledger [W].
#[derive(Clone, Copy, Debug)]
pub struct NetworkPowers<S> {
    pub traction_force: S,
    /// Mechanical power of the motors T ω.
    pub motor: S,
    /// Electrical input of the motors without a dynamic DC link (those with one add theirs to
    /// the link's load slot).
    pub input: S,
    pub motor_loss: S,
    pub converter_loss: S,
    pub damping: S,
    pub contact: S,
    /// Work of the track irregularity on the vertical model.
    pub track_input: S,
    /// Taken up by the vertical model's contacts and dissipated by its suspensions.
    pub vertical_absorbed: S,
}

impl Network {
    /// Nodes, springs, motor states and vertical states.
    pub fn state_count(&self) -> usize {
        self.nodes.len()
            + self.springs.len()
            + self
                .motors
                .iter()
                .map(|m| m.motor.model.state_count())
                .sum::<usize>()
            + self.vertical_state_count()
    }

    pub fn vertical_state_count(&self) -> usize {
        if self.vertical.is_some() {
            VERTICAL * self.wheels.len()
        } else {
            0
        }
    }

    /// The rail-top irregularity under wheel k and its rate at train speed v.
    #[inline]
    fn profile_under<S: Real>(&self, k: usize, v: S, site: WheelSite) -> (S, S) {
        match &site.track.profile {
            Some(p) => {
                let w = &self.wheels[k];
                let (eta, slope) = p.eval(S::from(site.x_m - w.offset_m), w.side);
                (eta, slope * v)
            }
            None => (S::zero(), S::zero()),
        }
    }

    /// The wheel load of wheel k [N]: static, plus the vertical model's dynamic part.
    #[inline]
    pub fn wheel_load<S: Real>(&self, k: usize, y: &[S], v: S, site: WheelSite) -> S {
        let w = &self.wheels[k];
        match &self.vertical {
            Some(vt) => {
                let (eta, rate) = self.profile_under(k, v, site);
                let x = &y[self.vertical0 + VERTICAL * k..self.vertical0 + VERTICAL * (k + 1)];
                vt.dynamic_load(x, eta, rate, w.load_n).0 + w.load_n
            }
            None => S::from(w.load_n),
        }
    }

    /// The outputs of motor j at state y, the derivatives of its own states written to `dx`
    /// (of the motor's state count).
    #[inline]
    pub fn motor_output<S: Real>(
        &self,
        j: usize,
        t: f64,
        y: &[S],
        motor_torques_nm: &[f64],
        dx: &mut [S],
    ) -> MotorOutput<S> {
        let pm = &self.motors[j];
        let m = &pm.motor;
        let omega_m = y[self.omega0 + m.node] * m.ratio;
        let n = m.model.state_count();
        let u_dc = match pm.link {
            DcLink::None => S::zero(),
            DcLink::Fixed { voltage_v } => S::from(voltage_v),
            DcLink::State { index } => y[index],
        };
        m.model.evaluate(
            t,
            &y[pm.state0..pm.state0 + n],
            omega_m,
            motor_torques_nm[self.motor0 + j],
            u_dc,
            dx,
        )
    }

    /// The outputs of motor j at state y, for the recorded signals.
    pub fn motor_signals(&self, j: usize, t: f64, y: &[f64], torques: &[f64]) -> MotorOutput<f64> {
        let mut dx = [0.0; MAX_MOTOR_STATES];
        let n = self.motors[j].motor.model.state_count();
        self.motor_output(j, t, y, torques, &mut dx[..n])
    }

    /// Spring torque [N m], twist rate [rad/s] and damper dissipation [W] at state y.
    #[inline]
    pub fn spring_torque<S: Real>(&self, k: usize, y: &[S]) -> (S, S, S) {
        let s = &self.springs[k];
        let rate = y[self.omega0 + s.from] / s.ratio - y[self.omega0 + s.to];
        let (elastic, damped) = s.elastic_torque(y[self.theta0 + k]);
        let damping = if damped {
            rate * s.damping_nmsprad
        } else {
            S::zero()
        };
        (elastic + damping, rate, damping * rate)
    }

    /// Creep force of wheel k [N] and its slip velocity [m/s].
    #[inline]
    pub fn wheel_force<S: Real>(&self, k: usize, y: &[S], v: S, site: WheelSite) -> (S, S) {
        self.creep_force(k, y, v, site, self.wheel_load(k, y, v, site))
    }

    /// Creep force of wheel k [N] and its slip velocity [m/s] at the given wheel load.
    #[inline]
    fn creep_force<S: Real>(&self, k: usize, y: &[S], v: S, site: WheelSite, load_n: S) -> (S, S) {
        let w = &self.wheels[k];
        let slip = y[self.omega0 + w.node] * w.radius_m - v;
        let xw = site.x_m - w.offset_m;
        let role = if w.leading {
            AxleRole::Leading
        } else {
            AxleRole::Trailing
        };
        let factor = site.rail.factor(site.t, xw, role, site.track.curvature(xw));
        let force = match &self.contact {
            Some(c) => c.longitudinal(load_n, slip, v, factor),
            None => S::zero(),
        };
        (force, slip)
    }

    /// Writes the network's derivatives into dy and returns the force on the train and the
    /// powers. Allocates nothing: the node accumulators are the node slots of dy.
    #[inline]
    pub fn rhs<S: Real>(
        &self,
        y: &[S],
        v: S,
        site: WheelSite,
        motor_torques_nm: &[f64],
        dy: &mut [S],
    ) -> NetworkPowers<S> {
        let t = site.t;
        let n = self.nodes.len();
        for d in &mut dy[self.omega0..self.omega0 + n] {
            *d = S::zero();
        }
        let mut p = NetworkPowers {
            traction_force: S::zero(),
            motor: S::zero(),
            input: S::zero(),
            motor_loss: S::zero(),
            converter_loss: S::zero(),
            damping: S::zero(),
            contact: S::zero(),
            track_input: S::zero(),
            vertical_absorbed: S::zero(),
        };
        for (k, s) in self.springs.iter().enumerate() {
            let (torque, rate, dissipation) = self.spring_torque(k, y);
            dy[self.theta0 + k] = rate;
            dy[self.omega0 + s.from] -= torque / s.ratio;
            dy[self.omega0 + s.to] += torque;
            p.damping += dissipation;
        }
        for (k, w) in self.wheels.iter().enumerate() {
            // The vertical model, where there is one, gives the wheel load of the contact.
            let load = match &self.vertical {
                Some(vt) => {
                    let (eta, rate) = self.profile_under(k, v, site);
                    let i = self.vertical0 + VERTICAL * k;
                    let out = vt.rhs(
                        &y[i..i + VERTICAL],
                        eta,
                        rate,
                        w.load_n,
                        &mut dy[i..i + VERTICAL],
                    );
                    p.track_input += out.track_input_w;
                    p.vertical_absorbed += out.absorbed_w;
                    out.dynamic_load_n + w.load_n
                }
                None => S::from(w.load_n),
            };
            let (f, slip) = self.creep_force(k, y, v, site, load);
            dy[self.omega0 + w.node] -= f * w.radius_m;
            p.traction_force += f;
            p.contact += f * slip;
        }
        for (j, pm) in self.motors.iter().enumerate() {
            let n = pm.motor.model.state_count();
            let dx = &mut dy[pm.state0..pm.state0 + n];
            let out = self.motor_output(j, t, y, motor_torques_nm, dx);
            let node = self.omega0 + pm.motor.node;
            let torque = out.torque_nm * pm.motor.ratio;
            dy[node] += torque;
            p.motor += y[node] * torque;
            match pm.link {
                DcLink::State { index } => dy[index] += out.input_w,
                _ => p.input += out.input_w,
            }
            p.motor_loss += out.motor_loss_w;
            p.converter_loss += out.converter_loss_w;
        }
        for (k, node) in self.nodes.iter().enumerate() {
            dy[self.omega0 + k] = dy[self.omega0 + k] / node.inertia_kgm2;
        }
        p
    }

    /// Magnetic energy of the motors [J].
    pub fn magnetic_energy(&self, y: &[f64]) -> f64 {
        self.motors
            .iter()
            .map(|pm| {
                let n = pm.motor.model.state_count();
                pm.motor.model.stored_energy(&y[pm.state0..pm.state0 + n])
            })
            .sum()
    }

    /// Kinetic energy of the nodes and elastic energy of the springs [J].
    pub fn energies(&self, y: &[f64]) -> (f64, f64) {
        let kin = self
            .nodes
            .iter()
            .enumerate()
            .map(|(k, n)| 0.5 * n.inertia_kgm2 * y[self.omega0 + k].powi(2))
            .sum();
        let ela: f64 = self
            .springs
            .iter()
            .enumerate()
            .map(|(k, s)| s.elastic_energy(y[self.theta0 + k]))
            .sum();
        let vert: f64 = match &self.vertical {
            Some(vt) => (0..self.wheels.len())
                .map(|k| {
                    vt.stored_energy(
                        &y[self.vertical0 + VERTICAL * k..self.vertical0 + VERTICAL * (k + 1)],
                    )
                })
                .sum(),
            None => 0.0,
        };
        (kin, ela + vert)
    }
}

//! One-dimensional mechanical networks of drive trains, in the manner of Modelica's
//! Mechanics.Rotational and Translational: rotational inertias as nodes; spring-dampers (with
//! an optional ratio, for an elastic gear mesh) between two nodes; translational masses
//! (wheelsets, bogie frames) with longitudinal links (primary suspension K_px, traction rods)
//! between them and the vehicle's body; wheels, which link a node's rotation to a wheelset's
//! (or the body's) translation through the wheel-rail contact; motors, which apply a torque to
//! a node. The user draws any topology; nothing is hard-wired.
//!
//! States: the angular speed ω of every node, the twist θ of every spring (twist coordinates
//! keep the elastic states small and accurate, design notes), the speed of every mass, the
//! deflection δ of every link, and the states of the motors' models ([`crate::motor`]). With
//! θ̇ = ω_a/n − ω_b for a spring of ratio n from node a to node b, δ̇ = v_a − v_b for a link:
//!
//! ```text
//! M_s   = k θ + c θ̇                       spring torque (on b, and −M_s/n on a)
//! F_l   = k δ + c δ̇                       link force (on b, and −F_l on a)
//! F_w   = F_contact(Q, ω r − v_w, v_w)     wheel: creep force on its wheelset (speed v_w),
//!                                          −r F_w on its node
//! J dω/dt = Σ torques,  m dv/dt = Σ forces,  dθ/dt = ω_a/n − ω_b,  dδ/dt = v_a − v_b
//! ```
//!
//! Energy: ½ J ω² per node, ½ m v² per mass, ½ k θ² per spring and ½ k δ² per link;
//! dissipation c θ̇² per spring, c δ̇² per link and F_w (ω r − v_w) per wheel; motor work T ω,
//! drawn from the motor's electrical input less its losses.

use crate::contact::{ContactLaw, ContactPlace, RailCondition};
use crate::curving::{Curving, WheelCurving};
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

    /// Elastic energy ∫₀^θ T dθ' \[J\].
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

/// A translational mass of the drive's vehicle moving along the track: a wheelset on its
/// primary longitudinal suspension, a bogie frame on its traction rod, a drive unit. Its
/// mass is part of the vehicle's mass (the vehicle body carries the rest).
#[derive(Clone, Debug, PartialEq)]
pub struct Mass {
    pub name: String,
    pub mass_kg: f64,
}

/// One end of a translational link: a mass of the drive, or the body of its vehicle (the
/// vehicle's own speed state, which also carries its couplers, resistance and gravity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum End {
    Mass(usize),
    Body,
}

/// A longitudinal spring-damper between two ends, e.g. the primary longitudinal stiffness K_px
/// between a wheelset and its bogie, a traction rod between a bogie and the body. State: the
/// deflection δ = x_from − x_to from the static position; F = k δ + c (v_from − v_to), −F on
/// `from`, +F on `to`. The force acts at `height_m` above the rail, for the load transfer.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    pub name: String,
    pub from: End,
    pub to: End,
    pub stiffness_npm: f64,
    pub damping_nspm: f64,
    pub height_m: f64,
}

/// The quasi-static load transfer of a drive's wheels from the longitudinal forces acting above
/// the rail, as coefficients of a wheel load change per moment (built from the vehicle's
/// geometry when the scenario is lowered, docs/models/mechanics.md).
///
/// The vehicle body rests on its supports s (bogies, or wheelsets without a bogie) at
/// longitudinal positions x_s; a pitch moment M (forward forces above the reference raise the
/// front) changes their loads by ΔN_s = M (x_s − x̄) / Σ (x_s − x̄)² (equal support
/// stiffnesses), with the body's inertia taken from its own force balance:
/// M_body = Σ F_j (h_j − h_cg) over the links to the body and the couplers. A bogie carries
/// its share of the body's change equally on its wheelsets plus its own moment
/// M_b = Σ F_on_b h_l over its links to the body (the wheelset creep forces at the rail, the
/// inertia of bogie and wheelsets neglected). A wheelset's change is shared by its wheels.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadTransfer {
    /// Height of the body's centre of gravity above the rail \[m\].
    pub cg_height_m: f64,
    /// Height of the vehicle's couplers above the rail \[m\].
    pub coupler_height_m: f64,
    /// ΔN of each wheel per N m of body moment [1/m].
    pub body_per_moment: Vec<f64>,
    /// The links between a mass and the body with their body moment per N of link force,
    /// ±(h_l − h_cg) \[m\] (the sign of the force on the body).
    pub body_links: Vec<(usize, f64)>,
    /// Per wheel, the links between its bogie and the body with its ΔN per N of link force,
    /// ∓h_l (x_ws − x̄_b)/Σ(x − x̄_b)²/n_wheels (the sign of the force on the bogie) \[1\].
    pub bogie_links: Vec<Vec<(usize, f64)>>,
}

impl LoadTransfer {
    /// The links of `links` between a mass and the body, with their moment arm about the
    /// centre of gravity `cg_height_m`, signed by the force on the body.
    pub fn body_links(links: &[Link], cg_height_m: f64) -> Vec<(usize, f64)> {
        links
            .iter()
            .enumerate()
            .filter_map(|(k, l)| {
                let sign = match (l.from, l.to) {
                    (_, End::Body) => 1.0,
                    (End::Body, _) => -1.0,
                    _ => return None,
                };
                Some((k, sign * (l.height_m - cg_height_m)))
            })
            .collect()
    }

    /// The links of `links` between mass `bogie` and the body, each with its ΔN per N of
    /// force for a wheel of ΔN `per_moment` per N m of the bogie's moment.
    pub fn bogie_links(links: &[Link], bogie: usize, per_moment: f64) -> Vec<(usize, f64)> {
        links
            .iter()
            .enumerate()
            .filter_map(|(k, l)| {
                let sign = match (l.from, l.to) {
                    (End::Mass(m), End::Body) if m == bogie => -1.0,
                    (End::Body, End::Mass(m)) if m == bogie => 1.0,
                    _ => return None,
                };
                Some((k, sign * l.height_m * per_moment))
            })
            .collect()
    }
}

/// A wheel on the rail: its node's rotation drives the train through the contact.
#[derive(Clone, Debug, PartialEq)]
pub struct Wheel {
    pub name: String,
    pub node: usize,
    pub radius_m: f64,
    pub load_n: f64,
    /// Distance behind the train's front \[m\], for the rail condition under it.
    pub offset_m: f64,
    /// The first axle of the train (rail condition: leading axle).
    pub leading: bool,
    /// The rail it runs on, for the irregularity under it.
    pub side: RailSide,
    /// The wheelset mass the wheel belongs to; without one, the wheel runs at the speed of
    /// its vehicle's body and its force acts on it.
    pub mass: Option<usize>,
    /// The amplitude of the drive coupling's unbalanced force as a share of the static load
    /// (seed-001 eq. 3, |F_R| ≤ 0.005 Q_s), 0 without.
    pub unbalance: f64,
    /// The wheel's axle, numbered from 0 over all drives ([`axle_groups`]).
    pub axle: usize,
}

/// The axles (wheelsets) of a drive's wheels: each wheelset mass with wheels is one, in the
/// mass order, and the wheels on the body make one more (a drive without masses has one
/// axle). Axles are numbered over the drives in their order, from 1 in signals and tables.
pub fn axle_groups(wheels: &[Wheel], masses: usize) -> Vec<Vec<usize>> {
    let on = |m: Option<usize>| -> Vec<usize> {
        (0..wheels.len()).filter(|&k| wheels[k].mass == m).collect()
    };
    (0..masses)
        .map(|m| on(Some(m)))
        .chain(std::iter::once(on(None)))
        .filter(|g| !g.is_empty())
        .collect()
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
    /// 1 / the nodes' inertias, 1 / the masses and 1 / the springs' ratios: the right-hand side
    /// multiplies.
    pub inverse_inertia: Vec<f64>,
    pub inverse_mass: Vec<f64>,
    pub inverse_ratio: Vec<f64>,
    pub springs: Vec<Spring>,
    pub masses: Vec<Mass>,
    pub links: Vec<Link>,
    pub wheels: Vec<Wheel>,
    pub motors: Vec<PlacedMotor>,
    pub transfer: Option<LoadTransfer>,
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
    /// Index of the first mass speed (mass k at mass0 + k); the link deflections follow.
    pub mass0: usize,
    /// Global index of this network's first motor in the inputs' torque commands.
    pub motor0: usize,
}

/// Where and when the wheels run: time, the train's front position, the rail condition, the
/// line, and the curving effects with the (lagged) traction force of the vehicle they read
/// their tables at.
#[derive(Clone, Copy)]
pub struct WheelSite<'a, S> {
    /// The time \[s\], in the scalar of the evaluation (a constant but for a traced one).
    pub t: S,
    /// The train's front position \[m\], read as a value by the lookups along the line
    /// ([`WheelSite::x_m`]).
    pub front_m: S,
    pub rail: &'a RailCondition,
    pub track: &'a Track,
    pub curving: Option<&'a Curving>,
    pub traction_force_n: f64,
    pub g: f64,
    /// The rail condition's factor when it is the same for every contact
    /// ([`RailCondition::is_uniform`]), taken once for all wheels.
    pub uniform_rail_factor: Option<S>,
}

impl<S: Real> WheelSite<'_, S> {
    /// The front position as a value, for the lookups along the line (a traced evaluation
    /// sees this as a leak: it cannot follow the value into the tables).
    #[inline]
    #[track_caller]
    pub fn x_m(&self) -> f64 {
        self.front_m.re()
    }
}

/// A wheel's contact at one instant.
#[derive(Clone, Copy, Debug)]
pub struct WheelContact<S> {
    /// Creep force in rolling direction on the wheel's axle \[N\], forward positive.
    pub force: S,
    /// Longitudinal slip velocity Ω R − v_rail [m/s].
    pub slip: S,
    /// The torque arm on the wheel's node, its rolling radius R_wh + ΔR_wh \[m\].
    pub rolling_radius_m: f64,
    /// v_rail − v_axle [m/s]: the speed at which the force works on the wheelset's yaw.
    pub yaw_speed: S,
    /// The lateral creep force \[N\], with the lateral slip velocity Δv_y.
    pub lateral_force: S,
    /// The lateral slip velocity Δv_y = Δφ_z v [m/s] (seed 000 eq. 7).
    pub lateral_slip: S,
    /// The wheel load the force was taken at \[N\].
    pub load_n: S,
}

/// What [`Network::rhs`] computes on its way that the recorded signals show: each wheel's
/// contact, each spring's torque and each motor's outputs, in the network's order.
pub struct NetworkProbe<'a, S> {
    pub contacts: &'a mut [WheelContact<S>],
    pub spring_torques_nm: &'a mut [S],
    pub motors: &'a mut [MotorOutput<S>],
}

/// Powers of a network at one instant, for the energy ledger \[W\].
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
    /// The wheels' creep forces, summed (the vehicle's traction at its wheels from this drive).
    pub wheel_force: S,
    /// Σ F (v_rail − v_axle): the work rate of the creep forces on the wheelsets' yaw in a
    /// curve ([`crate::curving`]).
    pub curving_yaw: S,
}

impl Network {
    /// Nodes, springs, masses, links, motor states and vertical states.
    pub fn state_count(&self) -> usize {
        self.nodes.len()
            + self.springs.len()
            + self.masses.len()
            + self.links.len()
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
    fn profile_under<S: Real>(&self, k: usize, v: S, site: WheelSite<S>) -> (S, S) {
        match &site.track.profile {
            Some(p) => {
                let w = &self.wheels[k];
                let (eta, slope) = p.eval(S::from(site.x_m() - w.offset_m), w.side);
                (eta, slope * v)
            }
            None => (S::zero(), S::zero()),
        }
    }

    /// Index of the first link deflection; link k is at link0() + k.
    #[inline]
    pub fn link0(&self) -> usize {
        self.mass0 + self.masses.len()
    }

    /// The speed of a link's end [m/s]: a mass's, or the body's `v`.
    #[inline]
    fn end_speed<S: Real>(&self, end: End, y: &[S], v: S) -> S {
        match end {
            End::Mass(m) => y[self.mass0 + m],
            End::Body => v,
        }
    }

    /// Force of link k \[N\] (on `to`; its negative on `from`), its deflection rate [m/s] and
    /// damper dissipation \[W\], with the body at speed v.
    #[inline]
    pub fn link_force<S: Real>(&self, k: usize, y: &[S], v: S) -> (S, S, S) {
        let l = &self.links[k];
        let rate = self.end_speed(l.from, y, v) - self.end_speed(l.to, y, v);
        let damping = rate * l.damping_nspm;
        (
            y[self.link0() + k] * l.stiffness_npm + damping,
            rate,
            damping * rate,
        )
    }

    /// The pitch moment this drive's links put on its vehicle's body about the body's centre
    /// of gravity, Σ F_on_body (h − h_cg) [N m]; zero without load transfer.
    #[inline]
    pub fn body_moment<S: Real>(&self, y: &[S], v: S) -> S {
        let mut m = S::zero();
        if let Some(tr) = &self.transfer {
            for &(k, arm) in &tr.body_links {
                m += self.link_force(k, y, v).0 * arm;
            }
        }
        m
    }

    /// The load transfer ΔN of wheel k [N] at body moment `body_moment` [N m]
    /// ([`LoadTransfer`]).
    #[inline]
    fn transferred_load<S: Real>(&self, k: usize, y: &[S], v: S, body_moment: S) -> S {
        let Some(tr) = &self.transfer else {
            return S::zero();
        };
        let mut dn = body_moment * tr.body_per_moment[k];
        for &(j, per_force) in &tr.bogie_links[k] {
            dn += self.link_force(j, y, v).0 * per_force;
        }
        dn
    }

    /// The static load of wheel k with the unbalanced force of its drive's coupling [N]:
    /// Q_s (1 + u sin φ), φ = (x − offset)/r the wheel's angle of rolling (seed 001: the
    /// unbalance turns with the hollow shaft, which turns with the wheelset; the slip, a few per
    /// cent at most, is left out of the angle, so the frequency is v/(2π r)).
    #[inline]
    fn static_load<S: Real>(&self, k: usize, site: WheelSite<S>) -> f64 {
        let w = &self.wheels[k];
        if w.unbalance == 0.0 {
            return w.load_n;
        }
        w.load_n * (1.0 + w.unbalance * ((site.x_m() - w.offset_m) / w.radius_m).sin())
    }

    /// The speed over ground of wheel k's axle [m/s]: its wheelset mass's, or the body's v.
    #[inline]
    pub fn axle_speed<S: Real>(&self, k: usize, y: &[S], v: S) -> S {
        match self.wheels[k].mass {
            Some(m) => y[self.mass0 + m],
            None => v,
        }
    }

    /// The wheel load of wheel k \[N\]: static, plus the load transfer at body moment
    /// `body_moment` [N m], plus the vertical model's dynamic part.
    #[inline]
    pub fn wheel_load<S: Real>(
        &self,
        k: usize,
        y: &[S],
        v: S,
        site: WheelSite<S>,
        body_moment: S,
    ) -> S {
        let quasi_static = self.transferred_load(k, y, v, body_moment) + self.static_load(k, site);
        match &self.vertical {
            Some(vt) => {
                let (eta, rate) = self.profile_under(k, v, site);
                let x = &y[self.vertical0 + VERTICAL * k..self.vertical0 + VERTICAL * (k + 1)];
                vt.dynamic_load(x, eta, rate, quasi_static).0 + quasi_static
            }
            None => quasi_static,
        }
    }

    /// The outputs of motor j at state y, the derivatives of its own states written to `dx`
    /// (of the motor's state count).
    #[inline]
    pub fn motor_output<S: Real + From<T>, T: Copy>(
        &self,
        j: usize,
        t: S,
        y: &[S],
        motor_torques_nm: &[T],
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
            S::from(motor_torques_nm[self.motor0 + j]),
            u_dc,
            dx,
        )
    }

    /// Spring torque [N m], twist rate [rad/s] and damper dissipation \[W\] at state y.
    #[inline]
    pub fn spring_torque<S: Real>(&self, k: usize, y: &[S]) -> (S, S, S) {
        let s = &self.springs[k];
        let rate = y[self.omega0 + s.from] * self.inverse_ratio[k] - y[self.omega0 + s.to];
        let (elastic, damped) = s.elastic_torque(y[self.theta0 + k]);
        let damping = if damped {
            rate * s.damping_nmsprad
        } else {
            S::zero()
        };
        (elastic + damping, rate, damping * rate)
    }

    /// Creep force of wheel k \[N\] and its slip velocity [m/s], the body at speed v and under
    /// moment `body_moment`.
    #[inline]
    pub fn wheel_force<S: Real>(
        &self,
        k: usize,
        y: &[S],
        v: S,
        site: WheelSite<S>,
        body_moment: S,
    ) -> WheelContact<S> {
        self.creep_force(k, y, v, site, self.wheel_load(k, y, v, site, body_moment))
    }

    /// Where wheel k's contact is for the rail condition at a point of curvature κ.
    #[inline]
    fn contact_place(&self, k: usize, rail: &RailCondition, curvature: f64) -> ContactPlace {
        let w = &self.wheels[k];
        ContactPlace {
            axle: w.axle,
            role: rail.role(w.leading, w.axle),
            outer: w.side.outer(curvature),
        }
    }

    /// The factor of the rail condition on wheel k's friction with the train's front at x.
    pub fn friction_factor(
        &self,
        k: usize,
        t: f64,
        x_m: f64,
        rail: &RailCondition,
        track: &Track,
    ) -> f64 {
        let xw = x_m - self.wheels[k].offset_m;
        let kappa = track.curvature(xw);
        rail.factor(t, xw, self.contact_place(k, rail, kappa), kappa)
    }

    /// Creep force of wheel k, its slip velocity, rolling radius and yaw speed at the given
    /// wheel load; in a curve with the curving effects of [`crate::curving`].
    #[inline]
    fn creep_force<S: Real>(
        &self,
        k: usize,
        y: &[S],
        v: S,
        site: WheelSite<S>,
        load_n: S,
    ) -> WheelContact<S> {
        let w = &self.wheels[k];
        let axle = self.axle_speed(k, y, v);
        // Without curving effects and with a uniform rail condition nothing depends on where
        // the wheel is.
        let (factor, c) = match (site.curving, site.uniform_rail_factor) {
            (None, Some(factor)) => (factor, WheelCurving::NONE),
            _ => {
                let xw = site.x_m() - w.offset_m;
                let curve = site.track.curve_site(xw);
                let place = self.contact_place(k, site.rail, curve.curvature);
                let factor = S::from(site.rail.factor(site.t.re(), xw, place, curve.curvature));
                let c = match site.curving {
                    Some(cv) => cv.wheel(
                        w.axle,
                        place.outer,
                        curve,
                        axle.re(),
                        site.traction_force_n,
                        site.g,
                    ),
                    None => WheelCurving::NONE,
                };
                (factor, c)
            }
        };
        let rolling_radius_m = w.radius_m + c.radius_change_m;
        let rail_speed = axle * c.rail_speed_ratio;
        let slip = y[self.omega0 + w.node] * rolling_radius_m - rail_speed;
        let lateral_slip = axle * c.misalignment_rad;
        let (force, lateral_force) = match &self.contact {
            Some(law) => law.rolling_direction(load_n, slip, lateral_slip, axle, factor),
            None => (S::zero(), S::zero()),
        };
        WheelContact {
            force,
            slip,
            rolling_radius_m,
            yaw_speed: rail_speed - axle,
            lateral_force,
            lateral_slip,
            load_n,
        }
    }

    /// Writes the network's derivatives into dy and returns the force on the vehicle's body
    /// (moving at v, under pitch moment `body_moment`) and the powers; with `probe` also each
    /// wheel's contact, spring's torque and motor's outputs, for the recorded signals.
    /// Allocates nothing: the node and mass accumulators are their slots of dy.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn rhs<S: Real + From<T>, T: Copy>(
        &self,
        y: &[S],
        v: S,
        site: WheelSite<S>,
        body_moment: S,
        motor_torques_nm: &[T],
        dy: &mut [S],
        mut probe: Option<NetworkProbe<'_, S>>,
    ) -> NetworkPowers<S> {
        let t = site.t;
        let n = self.nodes.len();
        for d in &mut dy[self.omega0..self.omega0 + n] {
            *d = S::zero();
        }
        for d in &mut dy[self.mass0..self.mass0 + self.masses.len()] {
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
            wheel_force: S::zero(),
            curving_yaw: S::zero(),
        };
        for (k, s) in self.springs.iter().enumerate() {
            let (torque, rate, dissipation) = self.spring_torque(k, y);
            if let Some(pr) = probe.as_mut() {
                pr.spring_torques_nm[k] = torque;
            }
            dy[self.theta0 + k] = rate;
            dy[self.omega0 + s.from] -= torque * self.inverse_ratio[k];
            dy[self.omega0 + s.to] += torque;
            p.damping += dissipation;
        }
        let link0 = self.link0();
        for (k, l) in self.links.iter().enumerate() {
            let (force, rate, dissipation) = self.link_force(k, y, v);
            dy[link0 + k] = rate;
            match l.from {
                End::Mass(m) => dy[self.mass0 + m] -= force,
                End::Body => p.traction_force -= force,
            }
            match l.to {
                End::Mass(m) => dy[self.mass0 + m] += force,
                End::Body => p.traction_force += force,
            }
            p.damping += dissipation;
        }
        for (k, w) in self.wheels.iter().enumerate() {
            let quasi_static =
                self.transferred_load(k, y, v, body_moment) + self.static_load(k, site);
            // The vertical model, where there is one, gives the wheel load of the contact.
            let load = match &self.vertical {
                Some(vt) => {
                    let (eta, rate) = self.profile_under(k, v, site);
                    let i = self.vertical0 + VERTICAL * k;
                    let out = vt.rhs(
                        &y[i..i + VERTICAL],
                        eta,
                        rate,
                        quasi_static,
                        &mut dy[i..i + VERTICAL],
                    );
                    p.track_input += out.track_input_w;
                    p.vertical_absorbed += out.absorbed_w;
                    out.dynamic_load_n + quasi_static
                }
                None => quasi_static,
            };
            let c = self.creep_force(k, y, v, site, load);
            let f = c.force;
            dy[self.omega0 + w.node] -= f * c.rolling_radius_m;
            match w.mass {
                Some(m) => dy[self.mass0 + m] += f,
                None => p.traction_force += f,
            }
            p.contact += f * c.slip;
            p.wheel_force += f;
            p.curving_yaw += f * c.yaw_speed;
            if let Some(pr) = probe.as_mut() {
                pr.contacts[k] = c;
            }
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
            if let Some(pr) = probe.as_mut() {
                pr.motors[j] = out;
            }
        }
        let (n, m) = (self.nodes.len(), self.masses.len());
        for (d, &r) in dy[self.omega0..self.omega0 + n]
            .iter_mut()
            .zip(&self.inverse_inertia)
        {
            *d = *d * r;
        }
        for (d, &r) in dy[self.mass0..self.mass0 + m]
            .iter_mut()
            .zip(&self.inverse_mass)
        {
            *d = *d * r;
        }
        p
    }

    /// The total of the drive's translational masses \[kg\], carried apart from its vehicle's
    /// body.
    pub fn moved_mass_kg(&self) -> f64 {
        self.masses.iter().map(|m| m.mass_kg).sum()
    }

    /// Magnetic energy of the motors \[J\].
    pub fn magnetic_energy(&self, y: &[f64]) -> f64 {
        self.motors
            .iter()
            .map(|pm| {
                let n = pm.motor.model.state_count();
                pm.motor.model.stored_energy(&y[pm.state0..pm.state0 + n])
            })
            .sum()
    }

    /// Kinetic energy of the nodes and masses, elastic energy of the springs, links and
    /// vertical models \[J\].
    pub fn energies(&self, y: &[f64]) -> (f64, f64) {
        let kin = self
            .nodes
            .iter()
            .enumerate()
            .map(|(k, n)| 0.5 * n.inertia_kgm2 * y[self.omega0 + k].powi(2))
            .sum::<f64>()
            + self
                .masses
                .iter()
                .enumerate()
                .map(|(k, m)| 0.5 * m.mass_kg * y[self.mass0 + k].powi(2))
                .sum::<f64>();
        let link0 = self.link0();
        let ela: f64 = self
            .springs
            .iter()
            .enumerate()
            .map(|(k, s)| s.elastic_energy(y[self.theta0 + k]))
            .sum::<f64>()
            + self
                .links
                .iter()
                .enumerate()
                .map(|(k, l)| 0.5 * l.stiffness_npm * y[link0 + k].powi(2))
                .sum::<f64>();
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

//! The point-mass train (Lomonossoff's equation of motion):
//!
//! ```text
//! M_e dv/dt = F_T − Σ_i [ m_i g (H(x_f,i) − H(x_r,i))/l_i + σ(v) (R_i(|v|) + R_s,i(|v|) + m_i g w̄_c,i) ]
//! dx/dt     = v
//! ```
//!
//! M_e = Σ (m_i + m_rot,i) is the effective (inertial) mass with the rotating masses, F_T the
//! tractive force at the wheel rims, H the track elevation (so the gravity term is the exact mean
//! of m g sin α over each vehicle's length), R_i the running resistance, R_s,i the starting
//! resistance and w̄_c,i the mean specific curve resistance over vehicle i. The vehicles are rigid
//! in the train: vehicle i's front is at x − offset_i, x being the front of the train.
//!
//! σ(v) = tanh(v/v_0) turns the resistance magnitudes into a force against the motion that is
//! continuous through standstill: with v_0 of a centimetre per second, a train held by less than
//! its breakaway resistance creeps at v = v_0 atanh(F/R), a few mm/s, instead of the set-valued
//! static friction, and the right-hand side stays Lipschitz for the implicit solvers.

use crate::contact::{AdhesionLaw, ContactPlace, PeakTable, RailCondition};
use crate::real::{min, Real};
use crate::resistance::{Resistance, StartingResistance};
use crate::track::{CurveResistance, Track};

/// Tractive-effort envelope of a traction unit at the wheel rims.
///
/// F_max(v) = min(F_start, P/|v|), reduced linearly to zero over the last
/// [`TractionCharacteristic::SPEED_LIMIT_BAND_MPS`] below the maximum speed. The command (throttle
/// u in [0, 1]) scales it; with a response time τ > 0 the force follows u F_max(v) through a
/// first-order lag, dF/dt = (u F_max(v) − F)/τ.
#[derive(Clone, Debug, PartialEq)]
pub struct TractionCharacteristic {
    pub max_force_n: f64,
    /// Power at the wheel rims; infinite for a pure force limit.
    pub power_w: f64,
    pub max_speed_mps: f64,
    pub response_time_s: f64,
    /// The adhesion limit of the driven axles, if the unit has one.
    pub adhesion: Option<AdhesionLimit>,
}

/// Where the adhesion coefficient μ(V) of a limit comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum AdhesionSource {
    /// An empirical law μ(V).
    Empirical(AdhesionLaw),
    /// The peak of the scenario's contact law at each speed, tabulated at set-up.
    ContactPeak(PeakTable),
}

impl AdhesionSource {
    #[inline]
    pub fn mu<S: Real>(&self, speed_mps: S) -> S {
        match self {
            AdhesionSource::Empirical(l) => l.mu(speed_mps),
            AdhesionSource::ContactPeak(t) => t.mu(speed_mps),
        }
    }
}

/// Adhesion limit of a traction unit's driven axles (an ideal slip control: the force never
/// exceeds what the rail gives):
///
/// F_adh = Σ_j μ(v) f_rail(t, x_j, role_j, κ(x_j)) m_adh g / n,
///
/// over the n driven axles at x_j, equally spaced over the vehicle's length, with μ(v) an
/// empirical law, f_rail the rail-condition factor and m_adh the mass on the driven axles
/// (k_m m in seed 003).
#[derive(Clone, Debug, PartialEq)]
pub struct AdhesionLimit {
    pub law: AdhesionSource,
    pub adhesive_mass_kg: f64,
    pub axles: usize,
}

impl TractionCharacteristic {
    /// Width of the band below the maximum speed over which the force falls to zero [m/s].
    pub const SPEED_LIMIT_BAND_MPS: f64 = 0.5;

    /// Available tractive force \[N\] at speed v [m/s].
    #[inline]
    pub fn available<S: Real>(&self, v: S) -> S {
        let speed = v.abs();
        let mut f = S::from(self.max_force_n);
        if self.power_w.is_finite() && speed.re() * self.max_force_n > self.power_w {
            f = min(f, S::from(self.power_w) / speed);
        }
        let band = Self::SPEED_LIMIT_BAND_MPS;
        let start = self.max_speed_mps - band;
        if speed.re() >= self.max_speed_mps {
            S::zero()
        } else if speed.re() > start {
            f * (-(speed - start) / band + 1.0)
        } else {
            f
        }
    }
}

/// One vehicle of the train as the dynamics see it, all in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    /// The vehicle type's name in the scenario.
    pub kind: String,
    pub mass_kg: f64,
    /// Equivalent mass of the rotating parts (wheelsets, drives) \[kg\].
    pub rotating_mass_kg: f64,
    pub length_m: f64,
    pub resistance: Resistance,
    pub starting_resistance: Option<StartingResistance>,
    pub traction: Option<TractionCharacteristic>,
    /// Heights for the load transfer of its drives' wheels, if wanted.
    pub heights: Option<BodyHeights>,
}

/// Heights above the rail of a vehicle's body centre of gravity and of its couplers \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyHeights {
    pub cg_m: f64,
    pub couplers_m: f64,
}

/// The forces on the train at one instant, for the right-hand side and the recorder.
#[derive(Clone, Copy, Debug)]
pub struct TrainForces<S> {
    /// Tractive force at the wheel rims \[N\].
    pub traction: S,
    /// Running and starting resistance against the motion \[N\] (signed with the motion).
    pub resistance: S,
    /// Curve resistance against the motion \[N\].
    pub curve_resistance: S,
    /// Gravity component along the track \[N\], positive when it pulls backwards (uphill).
    pub gravity: S,
}

impl<S: Real> TrainForces<S> {
    /// The net force accelerating the train \[N\].
    #[inline]
    pub fn net(&self) -> S {
        self.traction - self.resistance - self.curve_resistance - self.gravity
    }
}

/// The point-mass train on its line.
#[derive(Clone, Debug)]
pub struct PointMassTrain {
    pub vehicles: Vec<Vehicle>,
    /// Distance of each vehicle's front behind the train's front \[m\].
    pub offsets_m: Vec<f64>,
    pub total_mass_kg: f64,
    pub effective_mass_kg: f64,
    pub length_m: f64,
    pub g: f64,
    pub track: Track,
    pub curve_resistance: CurveResistance,
    /// Speed scale v_0 of the standstill regularisation σ(v) = tanh(v/v_0) [m/s].
    pub standstill_speed_mps: f64,
    pub rail: RailCondition,
    /// The number (0-based) of each vehicle's first adhesion-limited axle, counted over the
    /// traction units front to back, for the rail condition's per-axle effects.
    first_axle: Vec<usize>,
}

impl PointMassTrain {
    pub fn new(
        vehicles: Vec<Vehicle>,
        g: f64,
        track: Track,
        curve_resistance: CurveResistance,
        standstill_speed_mps: f64,
        rail: RailCondition,
    ) -> PointMassTrain {
        let mut offsets_m = Vec::with_capacity(vehicles.len());
        let mut first_axle = Vec::with_capacity(vehicles.len());
        let (mut off, mut axles) = (0.0, 0);
        for v in &vehicles {
            offsets_m.push(off);
            off += v.length_m;
            first_axle.push(axles);
            axles += v
                .traction
                .as_ref()
                .and_then(|t| t.adhesion.as_ref())
                .map_or(0, |a| a.axles);
        }
        PointMassTrain {
            first_axle,
            total_mass_kg: vehicles.iter().map(|v| v.mass_kg).sum(),
            effective_mass_kg: vehicles
                .iter()
                .map(|v| v.mass_kg + v.rotating_mass_kg)
                .sum(),
            length_m: off,
            offsets_m,
            vehicles,
            g,
            track,
            curve_resistance,
            standstill_speed_mps,
            rail,
        }
    }

    /// The adhesion limit \[N\] of vehicle `i`'s traction at time t, front position x and speed v.
    #[inline]
    pub fn adhesion_limit<S: Real>(&self, i: usize, t: f64, x: f64, v: S) -> Option<S> {
        let veh = &self.vehicles[i];
        let adh = veh.traction.as_ref()?.adhesion.as_ref()?;
        let front = x - self.offsets_m[i];
        let per_axle = adh.adhesive_mass_kg * self.g / adh.axles as f64;
        let mut factors = 0.0;
        for j in 0..adh.axles {
            let xa = front - veh.length_m * (j as f64 + 0.5) / adh.axles as f64;
            let axle = self.first_axle[i] + j;
            let place = ContactPlace {
                axle,
                role: self.rail.role(i == 0 && j == 0, axle),
                outer: None,
            };
            factors += self.rail.factor(t, xa, place, self.track.curvature(xa));
        }
        Some(adh.law.mu(v) * (per_axle * factors))
    }

    /// Indices of the vehicles with traction, front first.
    pub fn traction_units(&self) -> impl Iterator<Item = (usize, &TractionCharacteristic)> {
        self.vehicles
            .iter()
            .enumerate()
            .filter_map(|(i, v)| v.traction.as_ref().map(|t| (i, t)))
    }

    /// The resistance, curve resistance and gravity of vehicle i with its front at `front` and
    /// speed v (traction zero).
    #[inline]
    pub fn vehicle_forces<S: Real>(&self, i: usize, front: S, v: S) -> TrainForces<S> {
        let (r, c, g) = self.vehicle_terms(i, front, v.abs());
        let sigma = (v / self.standstill_speed_mps).tanh();
        TrainForces {
            traction: S::zero(),
            resistance: r * sigma,
            curve_resistance: sigma * c,
            gravity: g,
        }
    }

    /// Vehicle i's resistance magnitude at |v|, its curve resistance magnitude and its gravity
    /// force, before the direction factor σ(v).
    #[inline]
    fn vehicle_terms<S: Real>(&self, i: usize, front: S, speed: S) -> (S, f64, S) {
        let g = self.g;
        let veh = &self.vehicles[i];
        // A level line and no curve resistance skip the elevation and curve lookups.
        let gravity = if self.track.is_level() {
            S::zero()
        } else {
            let rear = front - veh.length_m;
            (self.track.elevation(front) - self.track.elevation(rear))
                * (veh.mass_kg * g / veh.length_m)
        };
        let mut r = veh.resistance.force(speed, g);
        if let Some(s) = &veh.starting_resistance {
            r += s.force(speed, veh.mass_kg, g);
        }
        // The curve resistance depends on x only through the curvature, whose derivative along
        // the track is not carried into the Jacobian (it is tiny against the others).
        let curve = if self.curve_resistance.is_zero() {
            0.0
        } else {
            self.curve_resistance.mean(front.re(), veh.length_m) * veh.mass_kg * g
        };
        (r, curve, gravity)
    }

    /// The forces on the rigid train at front position x and speed v, with the given total
    /// tractive force.
    #[inline]
    pub fn forces<S: Real>(&self, x: S, v: S, traction: S) -> TrainForces<S> {
        let speed = v.abs();
        let (mut resistance, mut curve, mut gravity) = (S::zero(), 0.0, S::zero());
        for (i, off) in self.offsets_m.iter().enumerate() {
            let (r, c, g) = self.vehicle_terms(i, x - *off, speed);
            resistance += r;
            curve += c;
            gravity += g;
        }
        let sigma = (v / self.standstill_speed_mps).tanh();
        TrainForces {
            traction,
            resistance: resistance * sigma,
            curve_resistance: sigma * curve,
            gravity,
        }
    }

    /// Potential energy m g × mean elevation, summed over the vehicles of the rigid train \[J\].
    pub fn potential_energy(&self, x: f64) -> f64 {
        (0..self.vehicles.len())
            .map(|i| self.vehicle_potential_energy(i, x - self.offsets_m[i]))
            .sum()
    }

    /// Potential energy of vehicle i with its front at `front` \[J\].
    pub fn vehicle_potential_energy(&self, i: usize, front: f64) -> f64 {
        let veh = &self.vehicles[i];
        veh.mass_kg * self.g * self.track.mean_elevation(front, veh.length_m)
    }

    /// Kinetic energy including the rotating masses \[J\].
    pub fn kinetic_energy(&self, v: f64) -> f64 {
        0.5 * self.effective_mass_kg * v * v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traction_envelope() {
        let t = TractionCharacteristic {
            max_force_n: 300e3,
            power_w: 3e6,
            max_speed_mps: 30.0,
            response_time_s: 0.0,
            adhesion: None,
        };
        assert_eq!(t.available(0.0), 300e3);
        assert_eq!(t.available(5.0), 300e3);
        assert!((t.available(20.0) - 150e3).abs() < 1e-9);
        assert!((t.available(-20.0) - 150e3).abs() < 1e-9);
        assert!((t.available(29.75) - 0.5 * 3e6 / 29.75).abs() < 1e-6);
        assert_eq!(t.available(31.0), 0.0);
    }
}

//! Static traction calculation: tractive-effort curves and hauling capacity (seed 003).
//!
//! Built on the same vehicle and train description as the dynamic simulation, so the two
//! cannot disagree: the traction units' envelopes (`TractionCharacteristic::available`), their
//! adhesion limits (`PointMassTrain::adhesion_limit`, at t = 0 and the train's initial position)
//! and the vehicles' resistance laws.
//!
//! ```text
//! TE(V)   = Σ_units min(F_max, P/V, F_adh(V))          tractive effort at the rims
//! R(V)    = Σ_vehicles [R_i(V) + R_s,i(V)] + M g (sin α + w_c(R))   resistance of a load case
//! L(V)    = R(V) + M_e a_req                             load curve (seed 003 Figs. 10-11)
//! a(V)    = (TE(V) − R(V)) / M_e                         acceleration reserve
//! t(V*)   = ∫_0^V* M_e dv/(TE − R),  x(V*) = ∫_0^V* M_e v dv/(TE − R)
//! m_max   = (TE(0) − R_loco(0) − m_loco g sin α − M_e,loco a_req) / (g (sin α + w_t(0) + w_c) + γ_t a_req)
//! ```
//!
//! The transition speed solves Σ P/V = Σ F_adh(V) by bisection to machine precision, the
//! balancing speed TE(V) = R(V) likewise after a scan on the speed grid.

use crate::scenario::Scenario;
use crate::sim::System;
use crate::track::CurveResistanceLaw;
use crate::train::Vehicle;

/// A trailing load to haul: its vehicles (type and count; a count may be fractional, when a
/// trailing mass is given in tonnes of one wagon type) and the line it stands on.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadCase {
    pub name: String,
    pub trailing: Vec<(Vehicle, f64)>,
    /// Rise over run.
    pub gradient: f64,
    /// Curve radius (infinite on straight track).
    pub radius_m: f64,
    /// Acceleration required at the first movement [m/s²].
    pub starting_acceleration_mps2: f64,
    /// Rotating-mass factor γ of the trailing load; `None` takes each vehicle's own.
    pub rotating_mass_factor: Option<f64>,
}

impl LoadCase {
    pub fn trailing_mass_kg(&self) -> f64 {
        self.trailing.iter().map(|(v, n)| v.mass_kg * n).sum()
    }

    fn trailing_effective_mass_kg(&self) -> f64 {
        match self.rotating_mass_factor {
            Some(gamma) => gamma * self.trailing_mass_kg(),
            None => self
                .trailing
                .iter()
                .map(|(v, n)| (v.mass_kg + v.rotating_mass_kg) * n)
                .sum(),
        }
    }

    /// Resistance of the trailing vehicles at speed v [N].
    fn resistance(&self, v: f64, g: f64) -> f64 {
        self.trailing
            .iter()
            .map(|(veh, n)| vehicle_resistance(veh, v, g) * n)
            .sum()
    }

    /// Specific resistance at standstill of the trailing load (per weight).
    fn specific_at_standstill(&self, g: f64) -> f64 {
        self.resistance(0.0, g) / (self.trailing_mass_kg() * g)
    }

    fn gamma(&self) -> f64 {
        self.trailing_effective_mass_kg() / self.trailing_mass_kg()
    }
}

/// What `locodyn curve` computes: the speed grid and the load cases.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveSpec {
    pub max_speed_mps: f64,
    pub step_mps: f64,
    pub load_cases: Vec<LoadCase>,
    /// Speed for the time and distance to reach it.
    pub target_speed_mps: Option<f64>,
}

/// One speed of the curve.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvePoint {
    pub speed_mps: f64,
    pub tractive_effort_n: f64,
    /// Σ F_adh; infinite when a unit has no adhesion limit.
    pub adhesion_limit_n: f64,
    /// Σ P/V; infinite at V = 0 or without a power limit.
    pub power_limit_n: f64,
    /// −Σ m_unit g μ(V) of the units with an adhesion law (all axles braked).
    pub braking_limit_n: f64,
    /// Resistance R(V) of each load case.
    pub resistance_n: Vec<f64>,
    /// Load curve R(V) + M_e a_req of each load case.
    pub load_n: Vec<f64>,
    /// Acceleration reserve (TE − R)/M_e of each load case [m/s²].
    pub acceleration_reserve_mps2: Vec<f64>,
}

/// The figures of one load case.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadCaseResult {
    pub name: String,
    pub balancing_speed_mps: Option<f64>,
    pub starting_acceleration_mps2: f64,
    /// The largest trailing mass of this load's vehicle types that starts with the required
    /// acceleration; `None` for a case without trailing vehicles.
    pub max_trailing_mass_kg: Option<f64>,
    pub time_to_speed_s: Option<f64>,
    pub distance_to_speed_m: Option<f64>,
}

/// The whole calculation.
#[derive(Clone, Debug, PartialEq)]
pub struct TractionCurve {
    pub points: Vec<CurvePoint>,
    pub starting_tractive_effort_n: f64,
    pub transition_speed_mps: Option<f64>,
    pub load_cases: Vec<LoadCaseResult>,
}

struct Units<'a> {
    system: &'a System,
    /// Vehicle indices of the traction units.
    units: Vec<usize>,
    g: f64,
    x0: f64,
}

impl Units<'_> {
    fn vehicle(&self, i: usize) -> &Vehicle {
        &self.system.train().vehicles[i]
    }

    fn adhesion(&self, i: usize, v: f64) -> f64 {
        self.system
            .train()
            .adhesion_limit(i, 0.0, self.x0, v)
            .unwrap_or(f64::INFINITY)
    }

    fn tractive_effort(&self, v: f64) -> f64 {
        self.units
            .iter()
            .map(|&i| {
                let tc = self.vehicle(i).traction.as_ref().expect("traction unit");
                tc.available(v).min(self.adhesion(i, v))
            })
            .sum()
    }

    fn power_limit(&self, v: f64) -> f64 {
        self.units
            .iter()
            .map(|&i| {
                self.vehicle(i)
                    .traction
                    .as_ref()
                    .expect("traction unit")
                    .power_w
                    / v
            })
            .sum()
    }

    fn adhesion_limit(&self, v: f64) -> f64 {
        self.units.iter().map(|&i| self.adhesion(i, v)).sum()
    }

    fn braking_limit(&self, v: f64) -> f64 {
        -self
            .units
            .iter()
            .filter_map(|&i| {
                let veh = self.vehicle(i);
                let adh = veh.traction.as_ref()?.adhesion.as_ref()?;
                Some(veh.mass_kg * self.g * adh.law.mu(v))
            })
            .sum::<f64>()
    }

    /// Running plus starting resistance of the traction units [N].
    fn own_resistance(&self, v: f64) -> f64 {
        self.units
            .iter()
            .map(|&i| vehicle_resistance(self.vehicle(i), v, self.g))
            .sum()
    }

    fn mass(&self) -> (f64, f64) {
        self.units.iter().fold((0.0, 0.0), |(m, me), &i| {
            let veh = self.vehicle(i);
            (m + veh.mass_kg, me + veh.mass_kg + veh.rotating_mass_kg)
        })
    }
}

fn vehicle_resistance(veh: &Vehicle, v: f64, g: f64) -> f64 {
    let mut r = veh.resistance.force(v, g);
    if let Some(s) = &veh.starting_resistance {
        r += s.force(v, veh.mass_kg, g);
    }
    r
}

/// Sine of the inclination and the specific curve resistance of a load case.
fn line_terms(case: &LoadCase, law: CurveResistanceLaw) -> (f64, f64) {
    let sin = case.gradient / (1.0 + case.gradient * case.gradient).sqrt();
    let wc = if case.radius_m.is_finite() {
        law.specific(1.0 / case.radius_m)
    } else {
        0.0
    };
    (sin, wc)
}

/// Bisection for a sign change of f on [a, b] (f(a), f(b) of opposite sign).
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa0 = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (f(m) > 0.0) == (fa0 > 0.0) {
            a = m;
        } else {
            b = m;
        }
        if b - a <= 1e-13 * b.abs().max(1e-9) {
            break;
        }
    }
    0.5 * (a + b)
}

/// The names of the scenario's drive networks, which the static curve leaves out, joined by
/// commas; None without any.
pub fn drives_left_out(sc: &Scenario) -> Option<String> {
    (!sc.drives.is_empty()).then(|| {
        sc.drives
            .iter()
            .map(|d| d.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    })
}

/// Computes the traction curve of a scenario's traction units; an error for a train without
/// one, whose curve would be zero at every speed (drive networks, `[drives]`, are not part of
/// the static curve: their tractive effort comes from a run).
pub fn traction_curve(sc: &Scenario, spec: &CurveSpec) -> Result<TractionCurve, String> {
    if !sc.train.vehicles.iter().any(|v| v.traction.is_some()) {
        let drives = drives_left_out(sc).map_or(String::new(), |names| {
            format!("; its drive networks ({names}) are not part of the static curve: their tractive effort comes from `locodyn run`")
        });
        return Err(format!(
            "the train of `{}` has no traction unit (a vehicle with `traction = {{ max_force, power, ... }}`), so its tractive-effort curve is zero{drives}",
            sc.name
        ));
    }
    let system = System::new(sc);
    let units = Units {
        units: system.train().traction_units().map(|(i, _)| i).collect(),
        system: &system,
        g: sc.constants.g,
        x0: sc.train.initial_position_m,
    };
    let g = units.g;
    let law = sc.train.curve_resistance;
    let (m_loco, me_loco) = units.mass();
    let n = (spec.max_speed_mps / spec.step_mps).round() as usize;
    let speeds: Vec<f64> = (0..=n).map(|k| k as f64 * spec.step_mps).collect();

    let resistance = |case: &LoadCase, v: f64| {
        let (sin, wc) = line_terms(case, law);
        let m = m_loco + case.trailing_mass_kg();
        units.own_resistance(v) + case.resistance(v, g) + m * g * (sin + wc)
    };
    let effective_mass = |case: &LoadCase| me_loco + case.trailing_effective_mass_kg();

    let points: Vec<CurvePoint> = speeds
        .iter()
        .map(|&v| CurvePoint {
            speed_mps: v,
            tractive_effort_n: units.tractive_effort(v),
            adhesion_limit_n: units.adhesion_limit(v),
            power_limit_n: units.power_limit(v),
            braking_limit_n: units.braking_limit(v),
            resistance_n: spec.load_cases.iter().map(|c| resistance(c, v)).collect(),
            load_n: spec
                .load_cases
                .iter()
                .map(|c| resistance(c, v) + effective_mass(c) * c.starting_acceleration_mps2)
                .collect(),
            acceleration_reserve_mps2: spec
                .load_cases
                .iter()
                .map(|c| (units.tractive_effort(v) - resistance(c, v)) / effective_mass(c))
                .collect(),
        })
        .collect();

    // Transition speed: Σ P/V = Σ F_adh(V).
    let transition_speed_mps = {
        let f = |v: f64| units.power_limit(v) - units.adhesion_limit(v);
        let lo = 1e-6;
        let hi = spec.max_speed_mps.max(1.0);
        if f(lo).is_finite() && f(hi).is_finite() && f(lo) > 0.0 && f(hi) < 0.0 {
            Some(bisect(f, lo, hi))
        } else {
            None
        }
    };

    let load_cases = spec
        .load_cases
        .iter()
        .map(|case| {
            let excess = |v: f64| units.tractive_effort(v) - resistance(case, v);
            let balancing = speeds
                .windows(2)
                .find(|w| excess(w[0]) > 0.0 && excess(w[1]) <= 0.0)
                .map(|w| bisect(excess, w[0], w[1]));
            let me = effective_mass(case);
            let (sin, wc) = line_terms(case, law);
            let a = case.starting_acceleration_mps2;
            let max_trailing = (case.trailing_mass_kg() > 0.0).then(|| {
                let w_t0 = case.specific_at_standstill(g);
                (units.tractive_effort(0.0)
                    - units.own_resistance(0.0)
                    - m_loco * g * (sin + wc)
                    - me_loco * a)
                    / (g * (sin + wc + w_t0) + case.gamma() * a)
            });
            let (time, distance) = match spec.target_speed_mps {
                Some(vt) if (0..=4000).all(|k| excess(vt * k as f64 / 4000.0) > 0.0) => {
                    // Simpson's rule on 4000 panels of dt/dv and dx/dv.
                    let n = 4000;
                    let h = vt / n as f64;
                    let (mut t, mut x) = (0.0, 0.0);
                    for k in 0..=n {
                        let v = k as f64 * h;
                        let w = if k == 0 || k == n {
                            1.0
                        } else if k % 2 == 1 {
                            4.0
                        } else {
                            2.0
                        };
                        let dtdv = me / excess(v);
                        t += w * dtdv;
                        x += w * dtdv * v;
                    }
                    (Some(t * h / 3.0), Some(x * h / 3.0))
                }
                _ => (None, None),
            };
            LoadCaseResult {
                name: case.name.clone(),
                balancing_speed_mps: balancing,
                starting_acceleration_mps2: excess(0.0) / me,
                max_trailing_mass_kg: max_trailing,
                time_to_speed_s: time,
                distance_to_speed_m: distance,
            }
        })
        .collect();

    Ok(TractionCurve {
        starting_tractive_effort_n: units.tractive_effort(0.0),
        transition_speed_mps,
        points,
        load_cases,
    })
}

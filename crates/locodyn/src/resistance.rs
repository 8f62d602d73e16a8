//! Running resistance of rail vehicles, as a force \[N\] at speed v [m/s].
//!
//! Every law gives the magnitude R(|v|) ≥ 0 for the speed's magnitude; the train model applies it
//! against the motion with a standstill regularisation (see `train`). Sources are in
//! ../shared/reference/formulas.md §5 and docs/models/train.md.

use crate::real::{max, Real};

/// Wende's reference speed v00 = 100 km/h [m/s] (Wende 2003, pp. 151-153; TrainRuns.jl).
pub const WENDE_REFERENCE_SPEED_MPS: f64 = 100.0 / 3.6;

/// A running-resistance law.
#[derive(Clone, Debug, PartialEq)]
pub enum Resistance {
    /// No running resistance.
    None,
    /// Davis in SI: R = A + B v + C v² (A \[N\], B [N s/m], C [N s²/m²]).
    Davis {
        a_n: f64,
        b_nspm: f64,
        c_ns2pm2: f64,
    },
    /// Strahl (freight wagons, Wende): R = m g [f0 + f2 ((v + Δv)/v00)²], with f0, f2 as ratios
    /// (‰/1000). TrainRuns.jl uses Δv = 0 for freight wagons; Δv is the head-wind allowance.
    Strahl {
        mass_kg: f64,
        f0: f64,
        f2: f64,
        dv_mps: f64,
    },
    /// Sauthoff (passenger coaches, Wende): R = m g [f0 + f1 v/v00 + f2 ((v + Δv)/v00)²].
    Sauthoff {
        mass_kg: f64,
        f0: f64,
        f1: f64,
        f2: f64,
        dv_mps: f64,
    },
    /// Traction unit (Wende): R = m_td g f_td0 + m_tc g f_tc0 + (m_td + m_tc) g f2 ((v + Δv)/v00)²,
    /// m_td the mass on driving axles, m_tc the mass on carrying axles.
    TractionUnit {
        driving_mass_kg: f64,
        carrying_mass_kg: f64,
        f_driving0: f64,
        f_carrying0: f64,
        f2: f64,
        dv_mps: f64,
    },
    /// Specific resistance in N/kN with V in km/h, as Chinese TB/T 1407 writes it:
    /// w0 = a + b V + c V² [N/kN], R = w0/1000 · m g.
    SpecificKmh {
        mass_kg: f64,
        a: f64,
        b: f64,
        c: f64,
    },
}

impl Resistance {
    /// Resistance magnitude \[N\] at speed magnitude `speed` [m/s] ≥ 0 and gravity g [m/s²].
    #[inline]
    pub fn force<S: Real>(&self, speed: S, g: f64) -> S {
        let v00 = WENDE_REFERENCE_SPEED_MPS;
        match *self {
            Resistance::None => S::zero(),
            Resistance::Davis {
                a_n,
                b_nspm,
                c_ns2pm2,
            } => speed * speed * c_ns2pm2 + speed * b_nspm + a_n,
            Resistance::Strahl {
                mass_kg,
                f0,
                f2,
                dv_mps,
            } => {
                let r = (speed + dv_mps) / v00;
                (r * r * f2 + f0) * (mass_kg * g)
            }
            Resistance::Sauthoff {
                mass_kg,
                f0,
                f1,
                f2,
                dv_mps,
            } => {
                let r = (speed + dv_mps) / v00;
                (r * r * f2 + speed * (f1 / v00) + f0) * (mass_kg * g)
            }
            Resistance::TractionUnit {
                driving_mass_kg,
                carrying_mass_kg,
                f_driving0,
                f_carrying0,
                f2,
                dv_mps,
            } => {
                let r = (speed + dv_mps) / v00;
                r * r * ((driving_mass_kg + carrying_mass_kg) * g * f2)
                    + (driving_mass_kg * g * f_driving0 + carrying_mass_kg * g * f_carrying0)
            }
            Resistance::SpecificKmh { mass_kg, a, b, c } => {
                let kmh = speed * 3.6;
                (kmh * kmh * c + kmh * b + a) * (mass_kg * g / 1000.0)
            }
        }
    }
}

/// Starting (breakaway) resistance: a specific resistance w_s (ratio) at standstill that fades
/// linearly to zero at `fade_speed_mps`: R_s = w_s m g max(0, 1 − |v|/v_fade).
/// TB/T 1407 values: 5 N/kN for locomotives, 3.5 N/kN for roller-bearing wagons.
#[derive(Clone, Debug, PartialEq)]
pub struct StartingResistance {
    pub specific: f64,
    pub fade_speed_mps: f64,
}

impl StartingResistance {
    #[inline]
    pub fn force<S: Real>(&self, speed: S, mass_kg: f64, g: f64) -> S {
        let share = max(S::zero(), -(speed / self.fade_speed_mps) + 1.0);
        share * (self.specific * mass_kg * g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const G_TRAINRUNS: f64 = 9.80665;

    /// TrainRuns.jl docstring: freightWagonsResistance(15 m/s) = 20900.73 N for
    /// 10 × Facs 124 (25 t + 59 t), f_Rw0 = 1.4 ‰, f_Rw2 = 3.9 ‰.
    #[test]
    fn strahl_matches_trainruns() {
        let r = Resistance::Strahl {
            mass_kg: 840_000.0,
            f0: 1.4e-3,
            f2: 3.9e-3,
            dv_mps: 0.0,
        };
        assert_relative_eq!(r.force(15.0, G_TRAINRUNS), 20900.73, epsilon = 0.005);
    }

    /// TrainRuns.jl docstring: tractionUnitResistance(15 m/s) = 5461.13 N for the DB V90
    /// (80 t on driving axles, f_Rtd0 = 2.2 ‰, f_Rt2 = 10 ‰, Δv = 15 km/h).
    #[test]
    fn traction_unit_matches_trainruns() {
        let r = Resistance::TractionUnit {
            driving_mass_kg: 80_000.0,
            carrying_mass_kg: 0.0,
            f_driving0: 2.2e-3,
            f_carrying0: 0.0,
            f2: 10e-3,
            dv_mps: 15.0 / 3.6,
        };
        assert_relative_eq!(r.force(15.0, G_TRAINRUNS), 5461.13, epsilon = 0.005);
    }

    /// TrainRuns.jl docstring: passengerWagonsResistance(15 m/s) = 14461.27 N for the IC2
    /// consist of 358 t, f_Rw0 = 2.0, f_Rw1 = 0.715, f_Rw2 = 3.64 ‰, Δv = 15 km/h.
    #[test]
    fn sauthoff_matches_trainruns() {
        let r = Resistance::Sauthoff {
            mass_kg: 358_000.0,
            f0: 2.0e-3,
            f1: 0.715e-3,
            f2: 3.64e-3,
            dv_mps: 15.0 / 3.6,
        };
        assert_relative_eq!(r.force(15.0, G_TRAINRUNS), 14461.27, epsilon = 0.005);
    }

    /// TB/T 1407 loaded roller-bearing wagon: 0.92 + 0.0048 V + 0.000125 V² N/kN, 2.104 N/kN
    /// at 80 km/h (reference §5.4).
    #[test]
    fn specific_kmh_matches_tbt_value() {
        let m = 100_000.0;
        let r = Resistance::SpecificKmh {
            mass_kg: m,
            a: 0.92,
            b: 0.0048,
            c: 0.000125,
        };
        assert_relative_eq!(
            r.force(80.0 / 3.6, 9.81),
            2.104e-3 * m * 9.81,
            max_relative = 1e-12
        );
    }

    #[test]
    fn starting_resistance_fades_out() {
        let s = StartingResistance {
            specific: 5e-3,
            fade_speed_mps: 2.0,
        };
        assert_relative_eq!(s.force(0.0, 1e5, 10.0), 5000.0);
        assert_relative_eq!(s.force(1.0, 1e5, 10.0), 2500.0);
        assert_eq!(s.force(3.0, 1e5, 10.0), 0.0);
    }
}

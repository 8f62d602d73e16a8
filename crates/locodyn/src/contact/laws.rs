//! Empirical adhesion limits μ(V): the friction coefficient a locomotive can use at speed V,
//! as traction calculations take it (V in km/h in every formula, as published).
//!
//! | law | μ(V) | source |
//! |---|---|---|
//! | Curtius-Kniffler | 0.161 + 7.5/(V + 44) | Open Rails Axle.cs; seed 003 eq. (2) |
//! | Kother | 0.116 + 9/(V + 42) | Open Rails manual (form); coefficients unverified |
//! | SNCF/Nouvion | μ0 (8 + 0.1 V)/(8 + 0.2 V) | reference §4, unverified |
//! | hyperbolic | μ0/(1 + k V) | seed 003 eq. (8) as read (its print is garbled) |
//! | TB/T 1407, SS electric | 0.24 + 12/(100 + 8 V) | reference §4, unverified |
//! | TB/T 1407, DF4 diesel | 0.248 + 5.9/(75 + 20 V) | reference §4, unverified |
//! | general | W (A/(B + V) + C) | Open Rails' general form (W a weather factor) |

use crate::real::Real;

/// A speed-dependent adhesion limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AdhesionLaw {
    CurtiusKniffler,
    Kother,
    Nouvion {
        mu0: f64,
    },
    Hyperbolic {
        mu0: f64,
        k_per_kmh: f64,
    },
    TbtSs,
    TbtDf4,
    /// μ = W (A/(B + V) + C), V in km/h.
    General {
        a: f64,
        b_kmh: f64,
        c: f64,
        w: f64,
    },
}

impl AdhesionLaw {
    /// The adhesion coefficient at speed v [m/s] (magnitude).
    #[inline]
    pub fn mu<S: Real>(&self, speed_mps: S) -> S {
        let v = speed_mps.abs() * 3.6;
        let one = S::from(1.0);
        match *self {
            AdhesionLaw::CurtiusKniffler => one * 7.5 / (v + 44.0) + 0.161,
            AdhesionLaw::Kother => one * 9.0 / (v + 42.0) + 0.116,
            AdhesionLaw::Nouvion { mu0 } => (v * 0.1 + 8.0) / (v * 0.2 + 8.0) * mu0,
            AdhesionLaw::Hyperbolic { mu0, k_per_kmh } => one * mu0 / (v * k_per_kmh + 1.0),
            AdhesionLaw::TbtSs => one * 12.0 / (v * 8.0 + 100.0) + 0.24,
            AdhesionLaw::TbtDf4 => one * 5.9 / (v * 20.0 + 75.0) + 0.248,
            AdhesionLaw::General { a, b_kmh, c, w } => (one * a / (v + b_kmh) + c) * w,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference §4 (direct evaluation) at V = 0, 10, 20, 40, 60, 80, 100, 120, 160, 200 km/h.
    #[test]
    fn curtius_kniffler_and_kother_values() {
        let speeds = [
            0.0, 10.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 160.0, 200.0,
        ];
        let ck = [
            0.3315, 0.2999, 0.2782, 0.2503, 0.2331, 0.2215, 0.2131, 0.2067, 0.1978, 0.1917,
        ];
        let ko = [
            0.3303, 0.2891, 0.2612, 0.2258, 0.2042, 0.1898, 0.1794, 0.1716, 0.1606, 0.1532,
        ];
        for ((v, c), k) in speeds.iter().zip(ck).zip(ko) {
            assert!((AdhesionLaw::CurtiusKniffler.mu(v / 3.6_f64) - c).abs() < 5e-5);
            assert!((AdhesionLaw::Kother.mu(v / 3.6_f64) - k).abs() < 5e-5);
        }
    }

    #[test]
    fn general_form_contains_the_named_laws() {
        let ck = AdhesionLaw::General {
            a: 7.5,
            b_kmh: 44.0,
            c: 0.161,
            w: 1.0,
        };
        let ss = AdhesionLaw::General {
            a: 1.5,
            b_kmh: 12.5,
            c: 0.24,
            w: 1.0,
        };
        for v in [0.0f64, 5.0, 30.0, 80.0] {
            assert!((ck.mu(v) - AdhesionLaw::CurtiusKniffler.mu(v)).abs() < 1e-15);
            assert!((ss.mu(v) - AdhesionLaw::TbtSs.mu(v)).abs() < 1e-15);
        }
        // Nouvion with μ0 = 0.33 lies within 1 % of Curtius-Kniffler at 100-200 km/h
        // (the plausibility check of the reference).
        for v in [100.0, 150.0, 200.0] {
            let n = AdhesionLaw::Nouvion { mu0: 0.33 }.mu(v / 3.6_f64);
            let c = AdhesionLaw::CurtiusKniffler.mu(v / 3.6_f64);
            assert!((n / c - 1.0).abs() < 0.012, "{v}: {n} vs {c}");
        }
    }
}

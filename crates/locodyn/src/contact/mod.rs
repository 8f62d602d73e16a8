//! Wheel-rail contact: Hertz normal contact, Kalker's creep coefficients, Polach's creep force
//! with falling friction, and empirical adhesion limits.

pub mod curve;
pub mod fit;
pub mod hertz;
pub mod kalker;
pub mod laws;
pub mod polach;
pub mod rail;

pub use curve::FrictionCurve;
pub use hertz::{ContactGeometry, HertzContact, Material, Patch};
pub use kalker::KalkerCoefficients;
pub use laws::AdhesionLaw;
pub use polach::{PatchStiffness, Polach, PolachParameters};
pub use rail::{AxleRole, ContactPlace, RailCondition};

/// One evaluated point of an adhesion-creep curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    pub speed_mps: f64,
    pub creep: f64,
    pub slip_velocity_mps: f64,
    pub force_n: f64,
    /// The friction coefficient of the law at this slip velocity.
    pub mu: f64,
    pub force_over_load: f64,
}

/// A contact law's curve at the given speeds and creeps (or slip velocities): every
/// combination.
pub fn curve_points(
    law: &ContactLaw,
    wheel_load_n: f64,
    speeds_mps: &[f64],
    creeps: &[f64],
    slip_velocities_mps: &[f64],
) -> Vec<CurvePoint> {
    let mut out = Vec::new();
    for &v in speeds_mps {
        let v_ref = match law {
            ContactLaw::Polach { model, .. } => {
                polach::reference_speed(v, model.regularisation_speed_mps)
            }
            ContactLaw::Curve(_) => v.abs(),
        };
        let pairs = creeps
            .iter()
            .map(|&s| (s, s * v_ref))
            .chain(slip_velocities_mps.iter().map(|&w| (w / v_ref, w)));
        for (s, w) in pairs {
            let f = law.longitudinal(wheel_load_n, w, v, 1.0);
            out.push(CurvePoint {
                speed_mps: v,
                creep: s,
                slip_velocity_mps: w,
                force_n: f,
                mu: law.friction(w),
                force_over_load: f / wheel_load_n,
            });
        }
    }
    out
}

/// Applies `f` to Polach's law with its patch at wheel load Q: with a Hertz geometry the
/// semi-axes follow the load, a, b ∝ (Q/Q_ref)^(1/3); otherwise the law as it is (not copied).
#[inline]
fn at_load<R, S: crate::real::Real>(
    model: &Polach,
    hertz: bool,
    reference_load_n: f64,
    wheel_load_n: S,
    f: impl FnOnce(&Polach) -> R,
) -> R {
    // The semi-axes take the load as a value (the trace of a right-hand side sees this as a
    // leak, and only with the Hertz geometry).
    if hertz && wheel_load_n.re() > 0.0 {
        let r = (wheel_load_n.re() / reference_load_n).cbrt();
        let mut m = *model;
        m.patch.a_m *= r;
        m.patch.b_m *= r;
        f(&m)
    } else {
        f(model)
    }
}

/// The wheel-rail contact law of a scenario's wheels.
#[derive(Clone, Debug, PartialEq)]
pub enum ContactLaw {
    /// Polach's creep force. With a Hertz geometry the semi-axes follow the wheel load,
    /// a, b ∝ Q^(1/3); otherwise they stay those given at the reference load.
    Polach {
        model: Polach,
        hertz: Option<HertzContact>,
        reference_load_n: f64,
    },
    /// Seed 000's T = μ(Δv) N with a tabulated curve.
    Curve(FrictionCurve),
}

impl ContactLaw {
    /// Longitudinal creep force \[N\] at wheel load Q, slip velocity w and speed v, the friction
    /// scaled by `mu_scale` (the rail condition): [`ContactLaw::rolling_direction`] without
    /// lateral slip.
    #[inline]
    pub fn longitudinal<S: crate::real::Real + std::ops::Mul<M, Output = S>, M: Copy>(
        &self,
        wheel_load_n: S,
        slip_velocity: S,
        speed: S,
        mu_scale: M,
    ) -> S {
        self.rolling_direction(wheel_load_n, slip_velocity, S::zero(), speed, mu_scale)
            .0
    }

    /// The creep forces in rolling direction and laterally \[N\] with a lateral slip velocity w_y
    /// beside w_x (seed 000 eqs. 5-6): for a curve T = μ(|w|) N w_x/|w| (eq. 6 with
    /// cos(arctan(w_y/w_x)) written as w_x/|w|, so that the sign of w_x survives) and
    /// μ(|w|) N w_y/|w|, for Polach [`Polach::rolling_direction`]. At w_y = 0 exactly
    /// (μ(w_x) N, 0) (eq. 1) and Polach's longitudinal force.
    #[inline]
    pub fn rolling_direction<S: crate::real::Real + std::ops::Mul<M, Output = S>, M: Copy>(
        &self,
        wheel_load_n: S,
        slip_x: S,
        slip_y: S,
        speed: S,
        mu_scale: M,
    ) -> (S, S) {
        match self {
            ContactLaw::Polach {
                model,
                hertz,
                reference_load_n,
            } => at_load(
                model,
                hertz.is_some(),
                *reference_load_n,
                wheel_load_n,
                |m| m.rolling_direction(wheel_load_n, slip_x, slip_y, speed, mu_scale),
            ),
            ContactLaw::Curve(c) if slip_y.is_eq(S::zero()) => {
                (c.mu(slip_x) * mu_scale * wheel_load_n, S::zero())
            }
            ContactLaw::Curve(c) => {
                let w = (slip_x * slip_x + slip_y * slip_y).sqrt();
                let f = c.mu(w) * mu_scale * wheel_load_n;
                (f * (slip_x / w), f * (slip_y / w))
            }
        }
    }

    /// The friction coefficient of the law at slip velocity w: Polach's μ(w), or the curve.
    pub fn friction(&self, slip_velocity: f64) -> f64 {
        match self {
            ContactLaw::Polach { model, .. } => model.params.friction(slip_velocity),
            ContactLaw::Curve(c) => c.mu(slip_velocity),
        }
    }

    /// The Hertz peak pressure p0 = 3Q/(2π a b) at wheel load Q \[Pa\]: with the Hertz
    /// geometry its patch at Q, else the law's fixed semi-axes; None for a tabulated curve.
    pub fn peak_pressure_pa(&self, wheel_load_n: f64) -> Option<f64> {
        match self {
            ContactLaw::Polach { hertz: Some(h), .. } => {
                Some(h.patch(wheel_load_n).peak_pressure_pa)
            }
            ContactLaw::Polach { model, .. } => Some(
                3.0 * wheel_load_n
                    / (2.0 * std::f64::consts::PI * model.patch.a_m * model.patch.b_m),
            ),
            ContactLaw::Curve(_) => None,
        }
    }

    /// The largest F/Q the law gives at speed v and wheel load Q (for an adhesion limit).
    pub fn peak_force_over_load(&self, wheel_load_n: f64, speed_mps: f64) -> f64 {
        match self {
            ContactLaw::Polach { .. } => {
                let v = speed_mps.abs().max(0.5);
                // The maximum over ln(creep), through the load scaling of the patch.
                let f = |ln_s: f64| {
                    self.longitudinal(wheel_load_n, ln_s.exp() * v, v, 1.0) / wheel_load_n
                };
                f(polach::golden_max(f, (1e-6f64).ln(), 0.0))
            }
            ContactLaw::Curve(c) => c.peak().1,
        }
    }
}

/// μ_max(V): the peak of a contact law tabulated over speed, for the adhesion limit of a
/// traction unit (`law = "polach_peak"`); below 0.5 m/s the value at 0.5 m/s.
#[derive(Clone, Debug, PartialEq)]
pub struct PeakTable {
    table: crate::interp::MonotoneCubic,
}

impl PeakTable {
    /// Tabulates the peak every 0.5 m/s from 0.5 m/s to `max_speed_mps`.
    pub fn new(law: &ContactLaw, wheel_load_n: f64, max_speed_mps: f64) -> PeakTable {
        let n = ((max_speed_mps.max(1.0) / 0.5).ceil() as usize).clamp(2, 2000);
        let pts: Vec<(f64, f64)> = (1..=n)
            .map(|i| {
                let v = 0.5 * i as f64;
                (v, law.peak_force_over_load(wheel_load_n, v))
            })
            .collect();
        PeakTable {
            table: crate::interp::MonotoneCubic::new(&pts).expect("increasing speeds"),
        }
    }

    #[inline]
    pub fn mu<S: crate::real::Real>(&self, speed_mps: S) -> S {
        self.table.eval(speed_mps.abs())
    }
}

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
pub use rail::{AxleRole, RailCondition};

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

/// Polach's curve at the given speeds and creeps (or slip velocities): every combination.
pub fn polach_curve(
    model: &Polach,
    wheel_load_n: f64,
    speeds_mps: &[f64],
    creeps: &[f64],
    slip_velocities_mps: &[f64],
) -> Vec<CurvePoint> {
    let mut out = Vec::new();
    for &v in speeds_mps {
        let v_ref = polach::reference_speed(v, model.regularisation_speed_mps);
        let pairs = creeps
            .iter()
            .map(|&s| (s, s * v_ref))
            .chain(slip_velocities_mps.iter().map(|&w| (w / v_ref, w)));
        for (s, w) in pairs {
            let f = model.longitudinal(wheel_load_n, w, v, 1.0);
            out.push(CurvePoint {
                speed_mps: v,
                creep: s,
                slip_velocity_mps: w,
                force_n: f,
                mu: model.params.friction(w),
                force_over_load: f / wheel_load_n,
            });
        }
    }
    out
}

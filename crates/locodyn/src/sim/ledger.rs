//! The energy ledger of a run.
//!
//! Balance: ΔE_kin + ΔE_pot + ΔE_rot + ΔE_elastic + ΔE_electric = W_traction + E_electrical
//! − D_resistance − D_curve − D_dampers − D_contact − D_motors − D_converters, where E_electrical
//! is the energy drawn from lines, catenaries and DC links (an ideal motor's work counts as its
//! input) and ΔE_electric the change of the motors' magnetic and the DC links' capacitor
//! energy. W_couplers, the energy the couplers take up (their elastic energy and the draft gears'
//! hysteresis), is a sink like the dissipations; so is what the vertical wheel-track models'
//! contacts and suspensions take up, while the track irregularity's work on them is a source;
//! so is the work of the creep forces on the wheelsets' yaw in curves (W_yaw, taken up by the
//! lateral guidance, [`crate::curving`]).
//! Their masses' and suspensions' energy counts with the drives' elastic energy. The electrical side closes on its own too: E_electrical = W_motor + D_motors +
//! D_converters + ΔE_electric. The work and dissipation
//! terms are quadratures integrated with the dynamics and the energies are evaluated from the
//! initial and final states (E_pot from the track's elevation, not from the integrated gravity
//! work, so the balance checks the integration). The integrated gravity work is reported too; it
//! must equal −ΔE_pot.

use super::system::{LedgerTerm, System};

/// Work, dissipation and energy changes of a run \[J\].
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyLedger {
    pub traction_work_j: f64,
    pub resistance_dissipation_j: f64,
    pub curve_resistance_dissipation_j: f64,
    pub gravity_work_j: f64,
    pub kinetic_energy_change_j: f64,
    pub potential_energy_change_j: f64,
    pub motor_work_j: f64,
    pub damper_dissipation_j: f64,
    pub contact_dissipation_j: f64,
    /// Change of the drives' rotational kinetic energy.
    pub rotational_energy_change_j: f64,
    /// Change of the drives' elastic energy.
    pub elastic_energy_change_j: f64,
    pub electrical_input_j: f64,
    pub motor_loss_j: f64,
    pub converter_loss_j: f64,
    /// Change of the motors' magnetic energy and the DC links' energy.
    pub electrical_energy_change_j: f64,
    /// E_electrical − W_motor − D_motors − D_converters − ΔE_electric.
    pub electrical_residual_j: f64,
    /// Energy taken up by the couplers (elastic and hysteresis) \[J\].
    pub coupler_work_j: f64,
    /// Work of the track irregularity on the vertical wheel-track models \[J\].
    pub track_input_work_j: f64,
    /// Taken up by their contacts and dissipated by their suspensions \[J\].
    pub vertical_absorbed_j: f64,
    /// Work of the creep forces on the wheelsets' yaw in curves \[J\].
    pub curving_yaw_work_j: f64,
    /// ΔE_kin + ΔE_pot − W_traction + D_resistance + D_curve.
    pub residual_j: f64,
    /// |residual| divided by the largest term of the balance.
    pub balance_rel_error: f64,
    /// The energy scale of the ledger's quadratures \[J\] ([`System::energy_scale_j`]): their
    /// absolute tolerance is the solver's atol times it.
    pub energy_scale_j: f64,
    /// W_gravity + ΔE_pot: the integrated gravity work against the potential energy.
    pub gravity_consistency_j: f64,
}

impl EnergyLedger {
    pub fn new(system: &System, y0: &[f64], y1: &[f64]) -> EnergyLedger {
        let q = |term: LedgerTerm| system.ledger_value(term, y1) - system.ledger_value(term, y0);
        let dkin = system.kinetic_energy(y1) - system.kinetic_energy(y0);
        let dpot = system.potential_energy(y1) - system.potential_energy(y0);
        let w_t = q(LedgerTerm::TractionWork);
        let d_r = q(LedgerTerm::ResistanceDissipation);
        let d_c = q(LedgerTerm::CurveDissipation);
        let w_g = q(LedgerTerm::GravityWork);
        let w_m = q(LedgerTerm::MotorWork);
        let d_d = q(LedgerTerm::DamperDissipation);
        let d_k = q(LedgerTerm::ContactDissipation);
        let (mut drot, mut dela) = (0.0, 0.0);
        for net in system.networks() {
            let (k1, e1) = net.energies(y1);
            let (k0, e0) = net.energies(y0);
            drot += k1 - k0;
            dela += e1 - e0;
        }
        let e_in = if system.has_electrical_models() {
            q(LedgerTerm::ElectricalInput)
        } else {
            w_m
        };
        let d_m = q(LedgerTerm::MotorLoss);
        let d_v = q(LedgerTerm::ConverterLoss);
        let w_c = q(LedgerTerm::CouplerWork);
        let w_track = q(LedgerTerm::TrackInputWork);
        let d_vert = q(LedgerTerm::VerticalAbsorbed);
        let w_yaw = q(LedgerTerm::CurvingYawWork);
        let delec = system.electrical_energy(y1) - system.electrical_energy(y0);
        let residual = dkin + dpot + drot + dela + delec - w_t - e_in
            + d_r
            + d_c
            + d_d
            + d_k
            + d_m
            + d_v
            + w_c
            - w_track
            + d_vert
            + w_yaw;
        let largest = [
            dkin, dpot, drot, dela, delec, w_t, e_in, w_m, d_r, d_c, d_d, d_k, d_m, d_v, w_c,
            w_track, d_vert, w_yaw,
        ]
        .iter()
        .fold(0.0f64, |a, b| a.max(b.abs()));
        EnergyLedger {
            traction_work_j: w_t,
            resistance_dissipation_j: d_r,
            curve_resistance_dissipation_j: d_c,
            gravity_work_j: w_g,
            kinetic_energy_change_j: dkin,
            potential_energy_change_j: dpot,
            motor_work_j: w_m,
            damper_dissipation_j: d_d,
            contact_dissipation_j: d_k,
            rotational_energy_change_j: drot,
            elastic_energy_change_j: dela,
            electrical_input_j: e_in,
            motor_loss_j: d_m,
            converter_loss_j: d_v,
            electrical_energy_change_j: delec,
            electrical_residual_j: e_in - w_m - d_m - d_v - delec,
            coupler_work_j: w_c,
            track_input_work_j: w_track,
            vertical_absorbed_j: d_vert,
            curving_yaw_work_j: w_yaw,
            residual_j: residual,
            balance_rel_error: if largest > 0.0 {
                residual.abs() / largest
            } else {
                0.0
            },
            gravity_consistency_j: w_g + dpot,
            energy_scale_j: system.energy_scale_j(),
        }
    }
}

//! The figures a run reports, as the JSON object written to summary.json.

use serde_json::{json, Value};

use crate::scenario::Scenario;
use crate::sim::system::{V, X};
use crate::sim::{RunResult, StopReason};

/// Builds summary.json for a run of a scenario.
pub fn summary(sc: &Scenario, r: &RunResult) -> Value {
    let l = &r.ledger;
    let distance = r.final_state[X] - r.initial_state[X];
    let real_time_factor = if r.wall_time_s > 0.0 {
        r.final_time_s / r.wall_time_s
    } else {
        f64::INFINITY
    };
    let failure = match &r.stop {
        StopReason::Failure(f) => json!({
            "time_s": f.time_s,
            "state": f.state,
            "message": f.message,
        }),
        _ => Value::Null,
    };
    let max_speed = r
        .series
        .column("v_mps")
        .map(|c| c.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let couplers = coupler_extremes(r);
    let m = crate::analysis::metrics::metrics(sc, r);
    let checks = crate::analysis::checks::design_checks(sc, r, &m);
    let mut v = json!({
        "locodyn_version": crate::VERSION,
        "couplers": couplers,
        "scenario": sc.name,
        "stop_reason": r.stop.name(),
        "failure": failure,
        "final_time_s": r.final_time_s,
        "final_speed_mps": r.final_state[V],
        "final_position_m": r.final_state[X],
        "distance_m": distance,
        "max_speed_mps": max_speed,
        "energy_balance_rel_error": l.balance_rel_error,
        "energy_ledger": {
            "traction_work_j": l.traction_work_j,
            "resistance_dissipation_j": l.resistance_dissipation_j,
            "curve_resistance_dissipation_j": l.curve_resistance_dissipation_j,
            "gravity_work_j": l.gravity_work_j,
            "kinetic_energy_change_j": l.kinetic_energy_change_j,
            "potential_energy_change_j": l.potential_energy_change_j,
            "motor_work_j": l.motor_work_j,
            "damper_dissipation_j": l.damper_dissipation_j,
            "contact_dissipation_j": l.contact_dissipation_j,
            "rotational_energy_change_j": l.rotational_energy_change_j,
            "elastic_energy_change_j": l.elastic_energy_change_j,
            "electrical_input_j": l.electrical_input_j,
            "motor_loss_j": l.motor_loss_j,
            "converter_loss_j": l.converter_loss_j,
            "electrical_energy_change_j": l.electrical_energy_change_j,
            "electrical_residual_j": l.electrical_residual_j,
            "coupler_work_j": l.coupler_work_j,
            "track_input_work_j": l.track_input_work_j,
            "vertical_absorbed_j": l.vertical_absorbed_j,
            "curving_yaw_work_j": l.curving_yaw_work_j,
            "residual_j": l.residual_j,
            "gravity_work_plus_potential_change_j": l.gravity_consistency_j,
            "energy_scale_j": l.energy_scale_j,
        },
        "steps": r.stats.steps,
        "rejected_steps": r.stats.rejected_steps,
        "rhs_evaluations": r.stats.rhs_evaluations,
        "compiled_rhs_evaluations": r.stats.compiled_evaluations,
        "jacobian_vector_products": r.stats.jacobian_vector_products,
        "linear_solver_setups": r.stats.linear_solver_setups,
        "solver_restarts": r.stats.restarts,
        "wall_time_s": r.wall_time_s,
        "codegen_time_s": r.codegen_time_s,
        "real_time_factor": real_time_factor,
        "solver": {
            "method": sc.solver.method.name(),
            "compiled": sc.solver.compiled,
            "rtol": sc.solver.rtol,
            "atol": sc.solver.atol,
            "initial_step_s": sc.solver.initial_step_s,
            "max_steps": sc.solver.max_steps,
            "initialisation": format!("{:?}", sc.solver.initialisation).to_lowercase(),
        },
        "output_interval_s": sc.output.interval_s,
        "samples": r.series.len(),
        "train": {
            "vehicles": sc.train.vehicles.len(),
            "mass_kg": sc.train.vehicles.iter().map(|v| v.mass_kg).sum::<f64>(),
            "length_m": sc.train.vehicles.iter().map(|v| v.length_m).sum::<f64>(),
        },
        "controller_transitions": r.transitions.iter()
            .map(|t| json!([t.time_s, t.controller, t.from, t.to]))
            .collect::<Vec<_>>(),
        "controller_states": r.controller_states.iter()
            .map(|(n, s)| (n.clone(), json!(s)))
            .collect::<serde_json::Map<String, Value>>(),
    });
    // The metrics and checks (docs/analysis.md), in a second object for the macro's depth.
    let extra = json!({
        "design_checks": checks.iter().map(|c| json!({
            "check": c.name,
            "status": c.status.name(),
            "messages": c.messages,
        })).collect::<Vec<_>>(),
        "average_starting_acceleration_mps2": m.average_starting_acceleration_mps2,
        "mean_acceleration_mps2": m.mean_acceleration_mps2,
        "adhesion_utilisation": {
            "mean": m.adhesion_utilisation_mean,
            "per_axle": m.adhesion_utilisation_per_axle,
        },
        "max_slip_velocity_mps": m.max_slip_velocity_mps,
        "time_to_speed_s": m.speeds.iter().map(|s| json!({"speed_mps": s.speed_mps, "time_s": s.time_s})).collect::<Vec<_>>(),
        "distance_to_speed_m": m.speeds.iter().map(|s| json!({"speed_mps": s.speed_mps, "distance_m": s.distance_m})).collect::<Vec<_>>(),
        "tractive_force_rms_n": m.tractive_force_rms_n,
        "stick_slip_episodes": {
            "total": m.stick_slip_episodes,
            "per_axle": m.stick_slip_episodes_per_axle,
            "threshold_mps": sc.output.slip_episode_threshold_mps,
        },
        "controller_cycle_frequency_hz": m.controller_cycle_frequency_hz.iter().map(|(name, f)| (name.clone(), json!(f))).collect::<serde_json::Map<_, _>>(),
    });
    if let (Some(o), Value::Object(e)) = (v.as_object_mut(), extra) {
        o.extend(e);
    }
    v
}

/// The largest draft and buff forces over the recorded couplers: value, time, which coupler
/// and where the train's front was. Null for a rigid train.
fn coupler_extremes(r: &RunResult) -> Value {
    let (Some(t), Some(x)) = (r.series.column("t_s"), r.series.column("x_m")) else {
        return Value::Null;
    };
    if r.series.column("coupler1_force_n").is_none() {
        return Value::Null;
    }
    let mut draft: Option<(f64, usize, usize)> = None;
    let mut buff: Option<(f64, usize, usize)> = None;
    for j in 1.. {
        let Some(f) = r.series.column(&format!("coupler{j}_force_n")) else {
            break;
        };
        for (k, &v) in f.iter().enumerate() {
            if v > 0.0 && draft.is_none_or(|d| v > d.0) {
                draft = Some((v, j, k));
            }
            if v < 0.0 && buff.is_none_or(|b| v < b.0) {
                buff = Some((v, j, k));
            }
        }
    }
    let entry = |e: Option<(f64, usize, usize)>| {
        e.map(|(v, j, k)| {
            json!({ "force_n": v, "coupler": j, "time_s": t[k], "front_position_m": x[k] })
        })
    };
    json!({ "max_draft": entry(draft), "max_buff": entry(buff) })
}

//! Lowering of the vehicle control unit (`type = "vehicle"`) and of the controllers' speed
//! sensors.

use super::Lower;
use crate::scenario::model::{
    AdhesionControlDef, DriveSpec, Schedule, VehicleAxleDef, VehicleControlDef,
};
use crate::scenario::raw::{RawController, RawSchedulePoint, RawSensor, Sp};
use crate::sim::controller::SensorSpec;
use crate::text::nearest;
use crate::units::{Dim, Expect};

const GAIN_P: Expect = Expect {
    dim: Dim::new(1, 1, -1, 0, 0),
    si_unit: "N*m*s/m",
    what: "torque per slip velocity",
};

const GAIN_I: Expect = Expect {
    dim: Dim::new(1, 1, -2, 0, 0),
    si_unit: "N*m/m",
    what: "torque per integrated slip velocity",
};

/// The motor and node names of the drives.
pub(super) fn drive_names(drives: &[DriveSpec]) -> (Vec<&str>, Vec<&str>) {
    (
        drives
            .iter()
            .flat_map(|d| d.motors.iter().map(|m| m.name.as_str()))
            .collect(),
        drives
            .iter()
            .flat_map(|d| d.nodes.iter().map(|n| n.name.as_str()))
            .collect(),
    )
}

/// Whether a wheel-slip or adhesion controller without a `demand` of its own may take its
/// motor's torque as the demand: these controllers work in traction, so that torque must not be
/// negative (a negative one is an error at the controller's `motor`).
pub(super) fn inherited_demand_is_traction(
    l: &mut Lower,
    name: &str,
    c: &RawController,
    motor: &str,
    drives: &[DriveSpec],
) -> bool {
    let torque_nm = drives
        .iter()
        .flat_map(|d| &d.motors)
        .find(|m| m.name == motor)
        .map_or(0.0, |m| m.torque_nm);
    if c.demand.is_some() || torque_nm >= 0.0 {
        return true;
    }
    let at = c.motor.as_ref().map_or(c.kind.span(), |s| s.span());
    l.err(
        at,
        format!(
            "`controllers.{name}.motor`: motor `{motor}` has a torque of {torque_nm} N*m, which a \
             controller without `demand` takes as its demand; it works in traction only (≥ 0 N*m)"
        ),
        Some("give the controller a `demand`, or the motor a torque ≥ 0".to_string()),
    );
    false
}

/// `s` if it is one of `list` (a drive's motors or nodes), else an error at it naming `field`
/// with the nearest name as help.
pub(super) fn known_name(
    l: &mut Lower,
    s: &crate::scenario::raw::SStr,
    list: &[&str],
    field: &str,
    what: &str,
) -> Option<String> {
    let n = s.get().trim();
    if list.contains(&n) {
        return Some(n.to_string());
    }
    let help = nearest(n, list.iter().copied(), 2).map(|x| format!("did you mean `{x}`?"));
    l.err(
        s.span(),
        format!("`{field}`: no {what} `{n}` in the drives"),
        help,
    );
    None
}

/// The sensors of controller `f("sensor")` sampled every `period` s; ideal without a table.
pub(super) fn lower_sensor(
    l: &mut Lower,
    raw: &Option<RawSensor>,
    period: Option<f64>,
    field: &dyn Fn(&str) -> String,
) -> Option<SensorSpec> {
    let Some(s) = raw else {
        return Some(SensorSpec::IDEAL);
    };
    let ppr = match &s.pulses_per_revolution {
        None => Some(None),
        Some(q) => l
            .positive(
                q,
                Expect::RATIO,
                &field("sensor.pulses_per_revolution"),
                false,
            )
            .map(Some),
    };
    let noise = l.opt_positive(&s.noise, Expect::SPEED, &field("sensor.noise"), 0.0, true);
    let ground = l.opt_positive(
        &s.ground_noise,
        Expect::SPEED,
        &field("sensor.ground_noise"),
        0.0,
        true,
    );
    let (ppr, noise, ground, period) = (ppr?, noise?, ground?, period?);
    Some(SensorSpec {
        resolution_radps: ppr.map_or(0.0, |n| 2.0 * std::f64::consts::PI / (n * period)),
        noise_mps: noise,
        ground_noise_mps: ground,
        seed: s.seed.unwrap_or(1),
    })
}

/// A schedule of (time, value) points in `expect` units, values ≥ 0: times not going back, at
/// most two points at one time (a step).
pub(super) fn lower_schedule(
    l: &mut Lower,
    points: &Sp<Vec<RawSchedulePoint>>,
    field: &str,
    expect: Expect,
) -> Option<Schedule> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut ok = true;
    for (i, p) in points.get().iter().enumerate() {
        let t = l.q(&p.at, Expect::TIME, &format!("{field}[{i}].at"));
        let v = l.positive(&p.value, expect, &format!("{field}[{i}].value"), true);
        let (Some(t), Some(v)) = (t, v) else {
            ok = false;
            continue;
        };
        let n = out.len();
        if n > 0 && t < out[n - 1].0 {
            l.err(
                p.at.0.span(),
                format!("{field}[{i}].at goes back in time"),
                None,
            );
            ok = false;
        } else if n > 1 && out[n - 2].0 == t && out[n - 1].0 == t {
            l.err(
                p.at.0.span(),
                format!("{field}[{i}].at: a third point at one time; a step takes two"),
                None,
            );
            ok = false;
        }
        out.push((t, v));
    }
    if out.is_empty() {
        l.err(points.span(), format!("{field} has no points"), None);
        return None;
    }
    ok.then_some(Schedule { points: out })
}

/// A cap table [[x, force], ...] with rising x in `x_unit`.
fn table(
    l: &mut Lower,
    raw: &Option<Sp<Vec<[crate::scenario::raw::Q; 2]>>>,
    field: &str,
    x_unit: Expect,
    ok: &mut bool,
) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let Some(points) = raw else {
        return out;
    };
    for (i, [x, q]) in points.get().iter().enumerate() {
        let x = l.q(x, x_unit, &format!("{field}[{i}][0]"));
        let q = l.positive(q, Expect::FORCE, &format!("{field}[{i}][1]"), true);
        match (x, q) {
            (Some(x), Some(q)) => {
                if out.last().is_some_and(|p| p.0 >= x) {
                    l.err(
                        points.span(),
                        format!("`{field}`: the first column must rise"),
                        None,
                    );
                    *ok = false;
                }
                out.push((x, q));
            }
            _ => *ok = false,
        }
    }
    out
}

/// `type = "vehicle"`.
pub(super) fn lower_vehicle_control(
    l: &mut Lower,
    name: &str,
    c: &RawController,
    period: Option<f64>,
    drives: &[DriveSpec],
) -> Option<VehicleControlDef> {
    let f = |k: &str| format!("controllers.{name}.{k}");
    let at = c.kind.span();
    let force = match &c.force {
        Some(p) => lower_schedule(l, p, &f("force"), Expect::FORCE),
        None => {
            l.err(
                at.clone(),
                format!(
                    "missing `{}` (the driver's tractive-force demand, [{{ at, value }}, ...] in N)",
                    f("force")
                ),
                None,
            );
            None
        }
    };
    let mut ok = true;
    let max_force = table(l, &c.max_force, &f("max_force"), Expect::SPEED, &mut ok);
    let position_force = table(
        l,
        &c.position_force,
        &f("position_force"),
        Expect::LENGTH,
        &mut ok,
    );
    let target = match &c.target_speed {
        None => Some(None),
        Some(q) => {
            let v = l.positive(q, Expect::SPEED, &f("target_speed"), false);
            let taper = l.opt_positive(&c.taper, Expect::SPEED, &f("taper"), 2.0 / 3.6, false);
            match (v, taper) {
                (Some(v), Some(w)) => Some(Some((v, w))),
                _ => None,
            }
        }
    };
    let (motors, nodes) = drive_names(drives);
    let mut axles = Vec::new();
    match &c.axles {
        Some(list) if !list.is_empty() => {
            for (i, a) in list.iter().enumerate() {
                let g = |k: &str| f(&format!("axles[{i}].{k}"));
                let motor = known_name(l, &a.motor, &motors, &g("motor"), "motor");
                let node = known_name(l, &a.node, &nodes, &g("node"), "node");
                let radius = l.positive(&a.radius, Expect::LENGTH, &g("radius"), false);
                let share = l.opt_positive(&a.share, Expect::RATIO, &g("share"), 1.0, false);
                let limit = match &a.slip_limit {
                    None => Some(None),
                    Some(q) => l
                        .positive(q, Expect::SPEED, &g("slip_limit"), true)
                        .map(Some),
                };
                match (motor, node, radius, share, limit) {
                    (Some(motor), Some(node), Some(radius_m), Some(share), Some(limit)) => axles
                        .push(VehicleAxleDef {
                            motor,
                            node,
                            radius_m,
                            share,
                            slip_limit_mps: limit,
                        }),
                    _ => ok = false,
                }
            }
        }
        _ => {
            l.err(
                at.clone(),
                format!(
                    "missing `{}` (the axles it commands: [{{ motor, node, radius, share, slip_limit }}, ...])",
                    f("axles")
                ),
                None,
            );
            ok = false;
        }
    }
    let limits = axles.iter().any(|a| a.slip_limit_mps.is_some());
    let below = l.opt_positive(
        &c.limit_below,
        Expect::SPEED,
        &f("limit_below"),
        6.0 / 3.6,
        true,
    );
    let gains = match (&c.slip_gain_p, &c.slip_gain_i, limits) {
        (p, i, true) if p.is_some() || i.is_some() => {
            let kp = l.opt_positive(p, GAIN_P, &f("slip_gain_p"), 0.0, true);
            let ki = l.opt_positive(i, GAIN_I, &f("slip_gain_i"), 0.0, true);
            kp.zip(ki)
        }
        (_, _, true) => {
            l.err(
                at.clone(),
                format!(
                    "axles with a `slip_limit` need the limiter's gains `{}` and `{}`",
                    f("slip_gain_p"),
                    f("slip_gain_i")
                ),
                Some("e.g. slip_gain_p = \"20000 N*m*s/m\", slip_gain_i = \"200000 N*m/m\"".into()),
            );
            None
        }
        _ => Some((0.0, 0.0)),
    };
    let sensor = lower_sensor(l, &c.sensor, period, &f);
    let (force, target, below, (gain_p, gain_i), sensor, sample_period_s) =
        (force?, target?, below?, gains?, sensor?, period?);
    ok.then(|| VehicleControlDef {
        name: name.to_string(),
        sample_period_s,
        force,
        max_force,
        position_force,
        target,
        axles,
        limit_below_mps: below,
        gain_p,
        gain_i,
        sensor,
    })
}

/// A gradient dμ/dv_s [s/m].
const GRADIENT: Expect = Expect {
    dim: Dim::new(-1, 0, 1, 0, 0),
    si_unit: "s/m",
    what: "adhesion gradient dmu/dv",
};

/// `type = "slope_seeking"` (`peak` false) or `"max_adhesion"` (`peak` true).
pub(super) fn lower_adhesion_control(
    l: &mut Lower,
    name: &str,
    c: &RawController,
    period: Option<f64>,
    peak: bool,
    drives: &[DriveSpec],
) -> Option<AdhesionControlDef> {
    use crate::sim::adhesion::Seeker;
    let f = |k: &str| format!("controllers.{name}.{k}");
    let at = c.kind.span();
    let (motors, nodes) = drive_names(drives);
    let named = |l: &mut Lower,
                 s: &Option<crate::scenario::raw::SStr>,
                 key: &str,
                 list: &[&str]|
     -> Option<String> {
        match s {
            Some(s) => known_name(l, s, list, &f(key), key),
            None => {
                l.err(at.clone(), format!("missing `{}`", f(key)), None);
                None
            }
        }
    };
    let motor = named(l, &c.motor, "motor", &motors);
    let node = named(l, &c.speed_node, "speed_node", &nodes);
    let radius = l.required_positive(&c.radius, Expect::LENGTH, &f("radius"), at.clone(), false);
    let demand = match &c.demand {
        Some(q) => l.positive(q, Expect::TORQUE, &f("demand"), true).map(Some),
        None => Some(None),
    };
    let min = l.opt_positive(&c.min_slip, Expect::SPEED, &f("min_slip"), 0.05, true);
    let max = l.opt_positive(&c.max_slip, Expect::SPEED, &f("max_slip"), 3.0, false);
    let start = l.opt_positive(
        &c.initial_slip,
        Expect::SPEED,
        &f("initial_slip"),
        0.2,
        true,
    );
    let kp = l.opt_positive(&c.slip_gain_p, GAIN_P, &f("slip_gain_p"), 2000.0, true);
    let ki = l.opt_positive(&c.slip_gain_i, GAIN_I, &f("slip_gain_i"), 20_000.0, true);
    let seeker = if peak {
        let tau = l.opt_positive(
            &c.observer_time,
            Expect::TIME,
            &f("observer_time"),
            0.01,
            true,
        );
        let step = l.opt_positive(&c.seek_step, Expect::SPEED, &f("seek_step"), 0.05, false);
        let every = l.opt_positive(&c.seek_period, Expect::TIME, &f("seek_period"), 0.1, false);
        match (tau, step, every, period) {
            (Some(tau), Some(step), Some(every), Some(p)) => {
                let n = (every / p).round();
                if n < 1.0 || (every / p - n).abs() > 1e-6 * n {
                    l.err(
                        c.seek_period.as_ref().map_or(at.clone(), |q| q.0.span()),
                        format!(
                            "`{}` must be a whole number of sample periods",
                            f("seek_period")
                        ),
                        None,
                    );
                    None
                } else {
                    Some(Seeker::Peak {
                        observer_time_s: tau,
                        period_samples: n as u64,
                        step_mps: step,
                    })
                }
            }
            _ => None,
        }
    } else {
        let amp = l.required_positive(
            &c.test_amplitude,
            Expect::TORQUE,
            &f("test_amplitude"),
            at.clone(),
            false,
        );
        let freq = l.opt_positive(
            &c.test_frequency,
            Expect::FREQUENCY,
            &f("test_frequency"),
            10.0,
            false,
        );
        let tau = l.opt_positive(
            &c.demodulation_time,
            Expect::TIME,
            &f("demodulation_time"),
            0.2,
            false,
        );
        let k = l.required_positive(
            &c.desired_gradient,
            GRADIENT,
            &f("desired_gradient"),
            at.clone(),
            false,
        );
        let rate = l.opt_positive(
            &c.reference_rate,
            Expect::ACCELERATION,
            &f("reference_rate"),
            0.2,
            false,
        );
        match (amp, freq, tau, k, rate) {
            (Some(a), Some(fr), Some(tau), Some(k), Some(rate)) => Some(Seeker::Slope {
                test_amplitude_nm: a,
                test_frequency_hz: fr,
                demodulation_time_s: tau,
                desired_gradient_spm: k,
                rate_mps2: rate,
            }),
            _ => None,
        }
    };
    let sensor = lower_sensor(l, &c.sensor, period, &f);
    let (motor, speed_node, radius_m, demand_nm, seeker, sensor, sample_period_s) =
        (motor?, node?, radius?, demand?, seeker?, sensor?, period?);
    let (min_slip_mps, max_slip_mps, initial_slip_mps) = (min?, max?, start?);
    if !inherited_demand_is_traction(l, name, c, &motor, drives) {
        return None;
    }
    if !(min_slip_mps < max_slip_mps && (min_slip_mps..=max_slip_mps).contains(&initial_slip_mps)) {
        l.err(
            at,
            format!(
                "`{}` must be below `{}`, with `{}` between them",
                f("min_slip"),
                f("max_slip"),
                f("initial_slip")
            ),
            None,
        );
        return None;
    }
    Some(AdhesionControlDef {
        name: name.to_string(),
        sample_period_s,
        motor,
        speed_node,
        radius_m,
        demand_nm,
        seeker,
        min_slip_mps,
        max_slip_mps,
        initial_slip_mps,
        gain_p: kp?,
        gain_i: ki?,
        sensor,
    })
}

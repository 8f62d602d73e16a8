//! Lowering of [motor_types] and [supplies].

use std::collections::BTreeMap;
use std::ops::Range;

use super::Lower;
use crate::motor::supply::{AcSupply, Supply};
use crate::motor::{
    FieldOriented, InductionControl, InductionDrive, InductionMachine, Inverter, Modulation,
    MotorModel, TorqueEnvelope, TorqueSource, VoltsPerHertz,
};
use crate::scenario::model::SupplySpec;
use crate::scenario::raw::{RawMotorType, RawSupply, SStr, Q};
use crate::text::nearest;
use crate::units::Expect;

/// A motor type: its model and the index of its supply.
#[derive(Clone, Debug)]
pub(in crate::scenario) struct MotorType {
    pub model: MotorModel,
    pub supply: Option<usize>,
}

/// Reports the keys given that a model does not take.
fn reject(l: &mut Lower, given: &[(&str, Option<Range<usize>>)], allowed: &[&str], what: &str) {
    for (key, span) in given {
        if let Some(span) = span {
            if !allowed.contains(key) {
                l.err(
                    span.clone(),
                    format!("`{key}` is not used by {what}"),
                    Some(format!("{what} takes: {}", allowed.join(", "))),
                );
            }
        }
    }
}

fn span_q(q: &Option<Q>) -> Option<Range<usize>> {
    q.as_ref().map(|q| q.0.span())
}

fn span_s(s: &Option<SStr>) -> Option<Range<usize>> {
    s.as_ref().map(|s| s.span())
}

/// A dimensionless value in (0, 1].
fn fraction(l: &mut Lower, q: &Option<Q>, field: &str, default: f64) -> Option<f64> {
    let v = l.opt_positive(q, Expect::RATIO, field, default, false)?;
    if v > 1.0 {
        l.err(
            q.as_ref().map_or(0..0, |q| q.0.span()),
            format!("`{field}` must be at most 1, found {v}"),
            None,
        );
        return None;
    }
    Some(v)
}

pub(in crate::scenario) fn lower_supplies(
    l: &mut Lower,
    raw: &BTreeMap<String, RawSupply>,
) -> Option<Vec<SupplySpec>> {
    let mut out = Vec::new();
    let mut ok = true;
    for (name, s) in raw {
        let f = |k: &str| format!("supplies.{name}.{k}");
        let at = s.kind.span();
        let Some(kind) = l.choice(&s.kind, &f("type"), &[("dc", 0), ("ac", 1)]) else {
            ok = false;
            continue;
        };
        let given = [
            ("voltage", span_q(&s.voltage)),
            ("frequency", span_q(&s.frequency)),
            ("secondary_voltage", span_q(&s.secondary_voltage)),
            ("winding_resistance", span_q(&s.winding_resistance)),
            ("converter_efficiency", span_q(&s.converter_efficiency)),
            ("max_current", span_q(&s.max_current)),
            ("current_time_constant", span_q(&s.current_time_constant)),
            ("dc_voltage", span_q(&s.dc_voltage)),
            ("capacitance", span_q(&s.capacitance)),
            ("voltage_bandwidth", span_q(&s.voltage_bandwidth)),
        ];
        let before = l.errors.len();
        let supply = if kind == 0 {
            reject(l, &given, &["voltage"], "a DC supply");
            l.required_positive(
                &s.voltage,
                Expect::VOLTAGE,
                &f("voltage"),
                at.clone(),
                false,
            )
            .map(|voltage_v| Supply::Dc { voltage_v })
        } else {
            reject(
                l,
                &given,
                &[
                    "voltage",
                    "frequency",
                    "secondary_voltage",
                    "winding_resistance",
                    "converter_efficiency",
                    "max_current",
                    "current_time_constant",
                    "dc_voltage",
                    "capacitance",
                    "voltage_bandwidth",
                ],
                "an AC supply",
            );
            let need = |l: &mut Lower, q: &Option<Q>, e: Expect, k: &str| {
                l.required_positive(q, e, &f(k), at.clone(), false)
            };
            let line = l.opt_positive(&s.voltage, Expect::VOLTAGE, &f("voltage"), 15e3, false);
            let freq = l.opt_positive(
                &s.frequency,
                Expect::FREQUENCY,
                &f("frequency"),
                50.0 / 3.0,
                false,
            );
            let sec = need(
                l,
                &s.secondary_voltage,
                Expect::VOLTAGE,
                "secondary_voltage",
            );
            let res = l.opt_positive(
                &s.winding_resistance,
                Expect::RESISTANCE,
                &f("winding_resistance"),
                0.0,
                true,
            );
            let eta = fraction(l, &s.converter_efficiency, &f("converter_efficiency"), 1.0);
            let imax = need(l, &s.max_current, Expect::CURRENT, "max_current");
            let tau = l.opt_positive(
                &s.current_time_constant,
                Expect::TIME,
                &f("current_time_constant"),
                2e-3,
                false,
            );
            let udc = need(l, &s.dc_voltage, Expect::VOLTAGE, "dc_voltage");
            let cap = need(l, &s.capacitance, Expect::CAPACITANCE, "capacitance");
            let bw = l.opt_positive(
                &s.voltage_bandwidth,
                Expect::FREQUENCY,
                &f("voltage_bandwidth"),
                10.0,
                false,
            );
            match (line, freq, sec, res, eta, imax, tau, udc, cap, bw) {
                (
                    Some(line_voltage_v),
                    Some(line_frequency_hz),
                    Some(secondary_voltage_v),
                    Some(winding_resistance_ohm),
                    Some(converter_efficiency),
                    Some(max_current_a),
                    Some(current_time_constant_s),
                    Some(dc_voltage_v),
                    Some(capacitance_f),
                    Some(voltage_bandwidth_hz),
                ) => {
                    // A 4QC boosts: its DC voltage must exceed the secondary's peak.
                    if dc_voltage_v <= secondary_voltage_v * std::f64::consts::SQRT_2 {
                        l.err(
                            s.dc_voltage.as_ref().map_or(at.clone(), |q| q.0.span()),
                            format!(
                                "`{}` = {dc_voltage_v} V is not above the secondary voltage's peak {:.0} V; a four-quadrant converter cannot reach it",
                                f("dc_voltage"),
                                secondary_voltage_v * std::f64::consts::SQRT_2
                            ),
                            None,
                        );
                        None
                    } else {
                        Some(Supply::Ac(AcSupply {
                            line_voltage_v,
                            line_frequency_hz,
                            secondary_voltage_v,
                            winding_resistance_ohm,
                            converter_efficiency,
                            capacitance_f,
                            dc_voltage_v,
                            voltage_bandwidth_hz,
                            max_current_a,
                            current_time_constant_s,
                        }))
                    }
                }
                _ => None,
            }
        };
        match supply {
            Some(supply) if l.errors.len() == before => out.push(SupplySpec {
                name: name.clone(),
                supply,
            }),
            _ => ok = false,
        }
    }
    ok.then_some(out)
}

pub(in crate::scenario) fn lower_motor_types(
    l: &mut Lower,
    raw: &BTreeMap<String, RawMotorType>,
    supplies: &[SupplySpec],
) -> Option<BTreeMap<String, MotorType>> {
    let mut out = BTreeMap::new();
    let mut ok = true;
    for (name, m) in raw {
        let before = l.errors.len();
        match lower_motor_type(l, name, m, supplies) {
            Some(t) if l.errors.len() == before => {
                out.insert(name.clone(), t);
            }
            _ => ok = false,
        }
    }
    ok.then_some(out)
}

fn lower_motor_type(
    l: &mut Lower,
    name: &str,
    m: &RawMotorType,
    supplies: &[SupplySpec],
) -> Option<MotorType> {
    let f = |k: &str| format!("motor_types.{name}.{k}");
    let at = m.model.span();
    let kind = l.choice(
        &m.model,
        &f("model"),
        &[("torque_source", 0), ("induction", 1)],
    )?;
    let given = [
        ("response_time", span_q(&m.response_time)),
        ("rate_limit", span_q(&m.rate_limit)),
        ("max_torque", span_q(&m.max_torque)),
        ("max_power", span_q(&m.max_power)),
        ("critical_speed", span_q(&m.critical_speed)),
        ("max_speed", span_q(&m.max_speed)),
        ("efficiency", span_q(&m.efficiency)),
        ("pole_pairs", span_q(&m.pole_pairs)),
        ("stator_inductance", span_q(&m.stator_inductance)),
        ("rotor_inductance", span_q(&m.rotor_inductance)),
        ("magnetising_inductance", span_q(&m.magnetising_inductance)),
        ("stator_resistance", span_q(&m.stator_resistance)),
        ("rotor_resistance", span_q(&m.rotor_resistance)),
        ("supply", span_s(&m.supply)),
        ("modulation", span_s(&m.modulation)),
        ("inverter_efficiency", span_q(&m.inverter_efficiency)),
        ("control", span_s(&m.control)),
        ("frequency", span_q(&m.frequency)),
        ("voltage", span_q(&m.voltage)),
        ("voltage_measure", span_s(&m.voltage_measure)),
        ("frequency_rise", span_q(&m.frequency_rise)),
        ("voltage_rise", span_q(&m.voltage_rise)),
        ("rated_flux", span_q(&m.rated_flux)),
        ("max_current", span_q(&m.max_current)),
        ("current_time_constant", span_q(&m.current_time_constant)),
        ("voltage_margin", span_q(&m.voltage_margin)),
    ];
    let supply = match &m.supply {
        None => None,
        Some(s) => {
            let n = s.get().trim();
            match supplies.iter().position(|p| p.name == n) {
                Some(i) => Some(i),
                None => {
                    let help = nearest(n, supplies.iter().map(|p| p.name.as_str()), 2)
                        .map(|s| format!("did you mean `{s}`?"))
                        .or_else(|| Some("define it as [supplies.<name>]".into()));
                    l.err(
                        s.span(),
                        format!("`{}`: no supply `{n}`", f("supply")),
                        help,
                    );
                    return None;
                }
            }
        }
    };
    let need = |l: &mut Lower, q: &Option<Q>, e: Expect, k: &str| {
        l.required_positive(q, e, &f(k), at.clone(), false)
    };
    if kind == 0 {
        reject(
            l,
            &given,
            &[
                "response_time",
                "rate_limit",
                "max_torque",
                "max_power",
                "critical_speed",
                "max_speed",
                "efficiency",
                "supply",
            ],
            "the torque_source model",
        );
        let tau = need(l, &m.response_time, Expect::TIME, "response_time");
        let rate = l.opt_positive(
            &m.rate_limit,
            Expect::TORQUE_RATE,
            &f("rate_limit"),
            f64::INFINITY,
            false,
        );
        let tmax = need(l, &m.max_torque, Expect::TORQUE, "max_torque");
        let pmax = l.opt_positive(
            &m.max_power,
            Expect::POWER,
            &f("max_power"),
            f64::INFINITY,
            false,
        );
        let wc = l.opt_positive(
            &m.critical_speed,
            Expect::ANGULAR_SPEED,
            &f("critical_speed"),
            f64::INFINITY,
            false,
        );
        let wmax = l.opt_positive(
            &m.max_speed,
            Expect::ANGULAR_SPEED,
            &f("max_speed"),
            f64::INFINITY,
            false,
        );
        let eta = fraction(l, &m.efficiency, &f("efficiency"), 1.0);
        let (tau, rate, tmax, pmax, wc, wmax, eta) = (tau?, rate?, tmax?, pmax?, wc?, wmax?, eta?);
        if wc.is_finite() && (!pmax.is_finite() || wc < pmax / tmax) {
            l.err(
                span_q(&m.critical_speed).unwrap_or(at),
                format!(
                    "`{}` must lie above the base speed max_power/max_torque{}",
                    f("critical_speed"),
                    if pmax.is_finite() {
                        format!(" = {:.2} rad/s", pmax / tmax)
                    } else {
                        " (give max_power)".into()
                    }
                ),
                None,
            );
            return None;
        }
        return Some(MotorType {
            model: MotorModel::TorqueSource(TorqueSource {
                response_time_s: tau,
                rate_limit_nmps: rate,
                envelope: TorqueEnvelope {
                    max_torque_nm: tmax,
                    max_power_w: pmax,
                    critical_speed_radps: wc,
                    max_speed_radps: wmax,
                },
                efficiency: eta,
            }),
            supply,
        });
    }
    // Induction machine.
    let machine_keys = [
        "pole_pairs",
        "stator_inductance",
        "rotor_inductance",
        "magnetising_inductance",
        "stator_resistance",
        "rotor_resistance",
        "supply",
        "modulation",
        "inverter_efficiency",
        "control",
    ];
    let p = need(l, &m.pole_pairs, Expect::RATIO, "pole_pairs");
    let ls = need(
        l,
        &m.stator_inductance,
        Expect::INDUCTANCE,
        "stator_inductance",
    );
    let lr = need(
        l,
        &m.rotor_inductance,
        Expect::INDUCTANCE,
        "rotor_inductance",
    );
    let lm = need(
        l,
        &m.magnetising_inductance,
        Expect::INDUCTANCE,
        "magnetising_inductance",
    );
    let rs = need(
        l,
        &m.stator_resistance,
        Expect::RESISTANCE,
        "stator_resistance",
    );
    let rr = need(
        l,
        &m.rotor_resistance,
        Expect::RESISTANCE,
        "rotor_resistance",
    );
    let modulation = match &m.modulation {
        Some(s) => l.choice(
            s,
            &f("modulation"),
            &[
                ("sine", Modulation::Sine),
                ("space_vector", Modulation::SpaceVector),
                ("six_step", Modulation::SixStep),
            ],
        ),
        None => Some(Modulation::SpaceVector),
    };
    let eta = fraction(l, &m.inverter_efficiency, &f("inverter_efficiency"), 1.0);
    if supply.is_none() {
        l.err(
            at.clone(),
            format!(
                "missing `{}`: an induction motor's inverter needs a DC link",
                f("supply")
            ),
            Some("name one of [supplies]".into()),
        );
    }
    let control = match &m.control {
        Some(s) => l.choice(s, &f("control"), &[("v_f", 0), ("field_oriented", 1)]),
        None => {
            l.err(
                at.clone(),
                format!("missing `{}` (\"v_f\" or \"field_oriented\")", f("control")),
                None,
            );
            None
        }
    };
    let (p, ls, lr, lm, rs, rr, modulation, eta, control) =
        (p?, ls?, lr?, lm?, rs?, rr?, modulation?, eta?, control?);
    if p.fract() != 0.0 {
        l.err(
            span_q(&m.pole_pairs).unwrap_or(at.clone()),
            format!("`{}` must be a whole number, found {p}", f("pole_pairs")),
            None,
        );
        return None;
    }
    if lm >= ls || lm >= lr {
        l.err(
            span_q(&m.magnetising_inductance).unwrap_or(at.clone()),
            format!(
                "`{}` = {lm} H must be below the stator ({ls} H) and rotor ({lr} H) inductances (their leakage would be negative)",
                f("magnetising_inductance")
            ),
            None,
        );
        return None;
    }
    let machine = InductionMachine {
        pole_pairs: p,
        stator_inductance_h: ls,
        rotor_inductance_h: lr,
        magnetising_inductance_h: lm,
        stator_resistance_ohm: rs,
        rotor_resistance_ohm: rr,
    };
    let inverter = Inverter {
        modulation,
        efficiency: eta,
    };
    let control = if control == 0 {
        let mut keys = machine_keys.to_vec();
        keys.extend([
            "frequency",
            "voltage",
            "voltage_measure",
            "frequency_rise",
            "voltage_rise",
        ]);
        reject(l, &given, &keys, "the induction model under v_f control");
        let freq = need(l, &m.frequency, Expect::FREQUENCY, "frequency");
        let volt = need(l, &m.voltage, Expect::VOLTAGE, "voltage");
        let measure = match &m.voltage_measure {
            Some(s) => l.choice(
                s,
                &f("voltage_measure"),
                &[
                    ("phase_peak", 1.0),
                    ("phase_rms", std::f64::consts::SQRT_2),
                    ("line_peak", 1.0 / 3f64.sqrt()),
                    ("line_rms", (2.0f64 / 3.0).sqrt()),
                    ("dc_link", modulation.factor()),
                ],
            ),
            None => {
                l.err(
                    at.clone(),
                    format!(
                        "missing `{}`: say what `voltage` is (\"phase_peak\", \"phase_rms\", \"line_peak\", \"line_rms\" or \"dc_link\")",
                        f("voltage_measure")
                    ),
                    None,
                );
                None
            }
        };
        let tf = l.opt_positive(
            &m.frequency_rise,
            Expect::TIME,
            &f("frequency_rise"),
            0.0,
            true,
        );
        let tu = l.opt_positive(&m.voltage_rise, Expect::TIME, &f("voltage_rise"), 0.0, true);
        InductionControl::VoltsPerHertz(VoltsPerHertz {
            frequency_hz: freq?,
            voltage_v: volt? * measure?,
            frequency_rise_s: tf?,
            voltage_rise_s: tu?,
        })
    } else {
        let mut keys = machine_keys.to_vec();
        keys.extend([
            "rated_flux",
            "max_current",
            "max_power",
            "current_time_constant",
            "voltage_margin",
        ]);
        reject(
            l,
            &given,
            &keys,
            "the induction model under field_oriented control",
        );
        let flux = need(l, &m.rated_flux, Expect::MAGNETIC_FLUX, "rated_flux");
        let imax = need(l, &m.max_current, Expect::CURRENT, "max_current");
        let pmax = l.opt_positive(
            &m.max_power,
            Expect::POWER,
            &f("max_power"),
            f64::INFINITY,
            false,
        );
        let tau = l.opt_positive(
            &m.current_time_constant,
            Expect::TIME,
            &f("current_time_constant"),
            2e-3,
            false,
        );
        let margin = fraction(l, &m.voltage_margin, &f("voltage_margin"), 0.95);
        let (flux, imax) = (flux?, imax?);
        let id = flux / lm;
        let i_peak = imax * std::f64::consts::SQRT_2;
        if id >= i_peak {
            l.err(
                span_q(&m.rated_flux).unwrap_or(at.clone()),
                format!(
                    "`{}` = {flux} Wb needs a magnetising current of {:.0} A peak, above the current limit {i_peak:.0} A peak (max_current {imax} A RMS): no current is left for torque",
                    f("rated_flux"),
                    id
                ),
                None,
            );
            return None;
        }
        InductionControl::FieldOriented(FieldOriented {
            rated_rotor_flux_wb: flux,
            max_current_a: i_peak,
            max_power_w: pmax?,
            current_time_constant_s: tau?,
            voltage_margin: margin?,
        })
    };
    Some(MotorType {
        model: MotorModel::Induction(InductionDrive {
            machine,
            control,
            inverter,
        }),
        supply,
    })
}

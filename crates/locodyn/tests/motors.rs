//! Motors in whole runs: the EU11 under V/f follows its frequency ramp at the closed-form
//! acceleration, pulls out where the equivalent circuit's breakdown torque says, the torque
//! source keeps to its envelope and efficiency, the field-oriented drive delivers its command from
//! an AC supply, and every ledger closes.

mod common;

use locodyn::motor::{InductionControl, MotorModel};
use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim::{self, RunResult};

fn load(text: &str, set: &[&str]) -> Scenario {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    match scenario::load("m.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

fn eu11_text() -> String {
    common::shipped("scenarios/eu11_straight.toml")
}

fn run(sc: &Scenario) -> RunResult {
    let r = sim::run(sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time, "{:?}", r.stop);
    r
}

fn column<'a>(r: &'a RunResult, name: &str) -> &'a [f64] {
    r.series.column(name).unwrap_or_else(|| panic!("no {name}"))
}

fn at(r: &RunResult, name: &str, t: f64) -> f64 {
    let ts = column(r, "t_s");
    let i = ts
        .iter()
        .position(|&x| x >= t - 1e-9)
        .unwrap_or(ts.len() - 1);
    column(r, name)[i]
}

fn ledger_closes(r: &RunResult, tol: f64) {
    let l = &r.ledger;
    assert!(
        l.balance_rel_error < tol,
        "balance {:e}",
        l.balance_rel_error
    );
    assert!(
        l.electrical_residual_j.abs() < tol * l.electrical_input_j.abs().max(1.0),
        "electrical residual {} of {}",
        l.electrical_residual_j,
        l.electrical_input_j
    );
}

/// Under V/f the rotor follows the synchronous speed at its slip: the acceleration is the ramp's
/// (2π f_max/t_f)/p · r/i = 0.6312 m/s², less the slow growth of the slip speed.
#[test]
fn eu11_follows_the_frequency_ramp_to_its_synchronous_speed() {
    let sc = load(&eu11_text(), &[]);
    let r = run(&sc);
    let ramp = 2.0 * std::f64::consts::PI * 200.0 / 100.0 / 3.0 * 0.55 / 3.65;
    assert!((ramp - 0.63119).abs() < 1e-4);
    let a = (at(&r, "v_mps", 90.0) - at(&r, "v_mps", 10.0)) / 80.0;
    // Slip growth over 10-90 s: the wheel speed lags the synchronous speed by a few m/s at
    // most; 1 % of the ramp.
    assert!((a - ramp).abs() < 0.01 * ramp, "a = {a}, ramp {ramp}");
    let v_sync = 2.0 * std::f64::consts::PI * 200.0 / 3.0 * 0.55 / 3.65;
    let v_end = *column(&r, "v_mps").last().unwrap();
    assert!(
        v_end < v_sync && v_end > 0.99 * v_sync,
        "{v_end} vs {v_sync}"
    );
    // The inverter's limit: phase peak 3000/√3 V, recorded as phase RMS.
    let u = at(&r, "motor1_stator_voltage_v", 60.0);
    assert!((u - 3000.0 / 3f64.sqrt() / 2f64.sqrt()).abs() < 1e-6, "{u}");
    assert!((at(&r, "motor1_stator_frequency_hz", 50.0) - 100.0).abs() < 1e-9);
    ledger_closes(&r, 1e-5);
}

/// With the inductances as printed (σ = 0.57) and the 3 kV inverter's voltage the motor pulls
/// out in field weakening: before it does, its torque climbs to the breakdown torque of the
/// equivalent circuit at the instant's frequency and voltage, never above it by more than the
/// dynamics allow.
#[test]
fn eu11_with_printed_inductances_pulls_out_at_the_breakdown_torque() {
    let sc = load(
        &eu11_text(),
        &["motor_types.eu11_asm.magnetising_inductance=3.1007 mH"],
    );
    let MotorModel::Induction(drive) = &sc.drives[0].motors[0].model else {
        panic!("induction motor expected");
    };
    let InductionControl::VoltsPerHertz(_) = drive.control else {
        panic!("v_f expected");
    };
    let r = run(&sc);
    let v_max = column(&r, "v_mps").iter().copied().fold(0.0, f64::max);
    assert!(v_max < 40.0, "no pull-out: {v_max} m/s");
    let u_peak = 3000.0 / 3f64.sqrt();
    let (t, f, torque) = (
        column(&r, "t_s"),
        column(&r, "motor1_stator_frequency_hz"),
        column(&r, "motor1_torque_nm"),
    );
    let mut ratio_max = 0.0f64;
    for i in 0..t.len() {
        if t[i] > 26.0 && f[i] > 0.0 {
            let (tk, _) = drive.machine.breakdown_torque(u_peak, f[i]);
            ratio_max = ratio_max.max(torque[i] / tk);
        }
    }
    assert!(
        (0.97..1.03).contains(&ratio_max),
        "largest torque / breakdown torque = {ratio_max}"
    );
    ledger_closes(&r, 1e-5);
}

const TORQUE_SOURCE: &str = r#"[motor_types.eu11_asm]
model = "torque_source"
response_time = "50 ms"
rate_limit = "20000 N*m/s"
max_torque = "2600 N*m"
max_power = "0.6 MW"
efficiency = 0.9
"#;

/// The same locomotive with torque-source motors: constant torque to the base speed, then
/// constant power, and the ledger sees the electrical input P/η.
fn torque_source_eu11() -> Scenario {
    let text = eu11_text();
    let a = text.find("[motor_types.eu11_asm]").unwrap();
    let b = text.find("[vehicles.eu11]").unwrap();
    let text = format!("{}{}\n{}", &text[..a], TORQUE_SOURCE, &text[b..]).replace(
        "type = \"eu11_asm\" }",
        "type = \"eu11_asm\", torque = \"3000 N*m\" }",
    );
    load(&text, &["stop.time=80 s"])
}

#[test]
fn torque_source_keeps_to_its_envelope() {
    let sc = torque_source_eu11();
    let r = run(&sc);
    // Rate limit: 2600 N m reached after 0.13 s; at 1 s the torque is at its limit.
    assert!((at(&r, "motor1_torque_nm", 1.0) - 2600.0).abs() < 1.0);
    let w_base = 0.6e6 / 2600.0;
    let (t, w, torque) = (
        column(&r, "t_s"),
        column(&r, "motor1_speed_radps"),
        column(&r, "motor1_torque_nm"),
    );
    let mut power_region = 0;
    for i in 0..t.len() {
        if w[i] > 1.05 * w_base {
            power_region += 1;
            // The lag follows the falling limit within τ dT/dt ≈ 0.05 s × P/ω² dω/dt.
            assert!(
                (torque[i] * w[i] - 0.6e6).abs() < 2e3,
                "P = {} at {} rad/s",
                torque[i] * w[i],
                w[i]
            );
        }
    }
    assert!(power_region > 50, "the run never reached constant power");
    let l = &r.ledger;
    assert!(
        (l.motor_loss_j - l.motor_work_j * (1.0 / 0.9 - 1.0)).abs() < 1e-6 * l.motor_work_j,
        "{} vs {}",
        l.motor_loss_j,
        l.motor_work_j
    );
    ledger_closes(&r, 1e-5);
}

const FOC_AC: &str = r#"[supplies.line]
type = "ac"
voltage = "15 kV"
frequency = "16.7 Hz"
secondary_voltage = "1500 V"
winding_resistance = "0.05 Ohm"
converter_efficiency = 0.98
max_current = "4000 A"
dc_voltage = "3000 V"
capacitance = "20 mF"

[motor_types.eu11_asm]
model = "induction"
pole_pairs = 3
stator_inductance = "4.71605 mH"
rotor_inductance = "4.79105 mH"
magnetising_inductance = "4.65105 mH"
stator_resistance = "0.03876 Ohm"
rotor_resistance = "0.02133 Ohm"
supply = "line"
inverter_efficiency = 0.98
control = "field_oriented"
rated_flux = "4.0 Wb"
max_current = "1000 A"
max_power = "0.4 MW"
"#;

/// Field-oriented motors fed from a 15 kV 16.7 Hz line: each delivers its torque command (below
/// its limits), the DC link holds its reference, the ledger closes through transformer,
/// converter, inverter and machine.
#[test]
fn field_oriented_drive_from_an_ac_line_delivers_its_command() {
    let text = eu11_text();
    let a = text.find("[supplies.catenary]").unwrap();
    let b = text.find("[vehicles.eu11]").unwrap();
    let text = format!("{}{}\n{}", &text[..a], FOC_AC, &text[b..]).replace(
        "type = \"eu11_asm\" }",
        "type = \"eu11_asm\", torque = \"2500 N*m\" }",
    );
    let sc = load(&text, &["stop.time=40 s"]);
    let r = run(&sc);
    for t in [5.0, 20.0] {
        let torque = at(&r, "motor1_torque_nm", t);
        assert!((torque - 2500.0).abs() < 1.0, "{torque} N m at {t} s");
    }
    // Later the 0.4 MW power limit rules.
    let w = at(&r, "motor1_speed_radps", 40.0);
    let torque = at(&r, "motor1_torque_nm", 40.0);
    assert!(
        w * 2500.0 > 0.4e6 && (torque * w - 0.4e6).abs() < 2e3,
        "{torque} at {w}"
    );
    let u = column(&r, "line_dc_voltage_v");
    let dev = u.iter().map(|u| (u - 3000.0).abs()).fold(0.0, f64::max);
    assert!(dev < 30.0, "DC link deviates {dev} V");
    let l = &r.ledger;
    assert!(l.converter_loss_j > 0.0 && l.motor_loss_j > 0.0);
    ledger_closes(&r, 1e-5);
}

fn error_of(text: &str) -> String {
    match scenario::load("m.toml", text, vec![]) {
        Ok(_) => panic!("accepted"),
        Err(e) => format!("{e:?}"),
    }
}

#[test]
fn motor_input_errors_say_what_and_where() {
    let text = eu11_text();
    let e = error_of(&text.replacen(
        "type = \"eu11_asm\" }",
        "type = \"eu11_asm\", torque = \"100 N*m\" }",
        1,
    ));
    assert!(e.contains("takes no torque command"), "{e}");
    let e = error_of(&text.replace("voltage_measure = \"dc_link\"\n", ""));
    assert!(e.contains("voltage_measure"), "{e}");
    let e = error_of(&text.replacen("type = \"eu11_asm\" }", "type = \"eu11_am\" }", 1));
    assert!(e.contains("did you mean `eu11_asm`"), "{e}");
    let e = error_of(&text.replace("\"4.65105 mH\"", "\"4.8 mH\""));
    assert!(e.contains("leakage would be negative"), "{e}");
    let e = error_of(&text.replace(
        "stator_resistance = \"0.03876 Ohm\"",
        "stator_resistance = \"0.03876 H\"",
    ));
    assert!(e.contains("Ohm"), "{e}");
    let e = error_of(&format!(
        "{text}\n[controllers.wsc]\ntype = \"combined_correction\"\nsample_period = \"1 ms\"\nmotor = \"motor1\"\nspeed_node = \"wheel1a\"\nradius = \"0.55 m\"\n"
    ));
    assert!(
        e.contains("open-loop V/f control and takes no torque command"),
        "{e}"
    );
}

/// SD1 with its ideal motor replaced by a field-oriented induction motor on a 3 kV link: the
/// combined-correction controller's torque command reaches the wheels through the machine (the
/// shaft torque follows the command within the current loop's lag), the controller still sees
/// and corrects the slip of the adhesion drop, and the ledger closes.
#[test]
fn slip_controller_commands_a_field_oriented_motor() {
    let text = common::shipped("benchmarks/sd1.toml");
    let machine = FOC_AC
        .split("[motor_types.eu11_asm]")
        .nth(1)
        .unwrap()
        .replace("supply = \"line\"", "supply = \"link\"")
        .replace("max_power = \"0.4 MW\"\n", "");
    let text = text.replace(
        "motors = [{ name = \"motor\", node = \"rotor\", ratio = 3.65, torque = \"8904.1096 N*m\" }]",
        "motors = [{ name = \"motor\", node = \"rotor\", ratio = 3.65, torque = \"8904.1096 N*m\", type = \"asm\" }]",
    ) + &format!(
        "\n[supplies.link]\ntype = \"dc\"\nvoltage = \"3000 V\"\n\n[motor_types.asm]{machine}"
    );
    let sc = load(&text, &["solver.rtol=1e-6", "solver.atol=1e-8"]);
    let r = run(&sc);
    let (command, torque) = (
        column(&r, "motor1_torque_command_nm"),
        column(&r, "motor1_torque_nm"),
    );
    // The command moves at most 10 000 N m/s; a 2 ms current loop lags it by at most 20 N m,
    // plus the 1 ms hold of the controller's samples.
    let worst = command
        .iter()
        .zip(torque)
        .map(|(c, t)| (c - t).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 40.0,
        "shaft torque departs {worst} N m from the command"
    );
    assert!(
        r.transitions.iter().any(|t| t.to == "REDUCE"),
        "the controller never reduced the torque"
    );
    let v_end = *column(&r, "v_mps").last().unwrap();
    assert!((v_end - 16.4).abs() < 0.3, "{v_end}");
    ledger_closes(&r, 1e-5);
}

//! The point-mass train against closed forms and published values.

use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim::{self, RunResult, StopReason};

/// The point-mass start that was the default scenario before the drives existed.
const FREIGHT_START: &str = include_str!("../../../scenarios/freight_start.toml");

fn scenario(text: &str, overrides: &[&str]) -> Scenario {
    let o = overrides
        .iter()
        .map(|s| Override::parse(s).expect("override"))
        .collect();
    match scenario::load("test.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

fn run(sc: &Scenario) -> RunResult {
    sim::run(sc, &mut |_| {}).expect("run starts")
}

/// One vehicle, level straight line, no resistance, pure force limit.
const CONSTANT_FORCE: &str = r#"
[vehicles.block]
mass = "500 t"
length = "20 m"
rotating_mass_factor = 1.1
traction = { max_force = "200 kN" }
[train]
consist = ["block"]
curve_resistance = "none"
[solver]
rtol = 1e-9
atol = 1e-12
[stop]
time = "60 s"
[output]
interval = "1 s"
"#;

#[test]
fn constant_force_follows_the_closed_form() {
    for method in ["esdirk34", "tr_bdf2", "bdf", "tsit45"] {
        let sc = scenario(CONSTANT_FORCE, &[&format!("solver.method={method}")]);
        let r = run(&sc);
        assert_eq!(r.stop, StopReason::Time, "{method}");
        let me = 1.1 * 500e3;
        let a = 200e3 / me;
        let t = r.series.column("t_s").unwrap();
        let v = r.series.column("v_mps").unwrap();
        let x = r.series.column("x_m").unwrap();
        assert_eq!(t.len(), 61);
        for i in 0..t.len() {
            let (ve, xe) = (a * t[i], 0.5 * a * t[i] * t[i]);
            assert!(
                (v[i] - ve).abs() <= 1e-7 * ve.max(1.0),
                "{method} v at {}",
                t[i]
            );
            assert!(
                (x[i] - xe).abs() <= 1e-7 * xe.max(1.0),
                "{method} x at {}",
                t[i]
            );
        }
        assert!(
            r.ledger.balance_rel_error < 1e-8,
            "{method}: {:?}",
            r.ledger
        );
    }
}

/// Coasting under Davis resistance, M dv/dt = −(A + B v + C v²), from v0 to v1. With
/// D = 4AC − B² > 0 the time is t = 2M/√D [atan((2Cv0 + B)/√D) − atan((2Cv1 + B)/√D)].
#[test]
fn coasting_under_davis_resistance_matches_the_closed_form() {
    let text = r#"
[vehicles.coach]
mass = "400 t"
length = "200 m"
resistance = { model = "davis", a = "4 kN", b = "60 N*s/m", c = "8 N*s^2/m^2" }
[train]
consist = ["coach"]
initial_speed = "120 km/h"
curve_resistance = "none"
[driver]
throttle = [{ at = "0 s", value = 0 }]
[solver]
rtol = 1e-10
atol = 1e-12
[stop]
time = "2000 s"
speed = "40 km/h"
"#;
    let sc = scenario(text, &[]);
    let r = run(&sc);
    assert_eq!(r.stop, StopReason::Speed);
    let (m, a, b, c) = (400e3, 4e3, 60.0, 8.0);
    let (v0, v1) = (120.0 / 3.6, 40.0 / 3.6);
    let d: f64 = 4.0 * a * c - b * b;
    let sd = d.sqrt();
    let t = 2.0 * m / sd * (((2.0 * c * v0 + b) / sd).atan() - ((2.0 * c * v1 + b) / sd).atan());
    assert!(
        (r.final_time_s - t).abs() < 1e-6 * t,
        "{} vs {t}",
        r.final_time_s
    );
    assert!((r.final_state[1] - v1).abs() < 1e-9);
    // Distance: x = ∫ v dt = (M/(2C)) ln(R(v0)/R(v1)) − (B/(2C)) t for R = A + Bv + Cv².
    let rr = |v: f64| a + b * v + c * v * v;
    let x = m / (2.0 * c) * (rr(v0) / rr(v1)).ln() - b / (2.0 * c) * t;
    let dist = r.final_state[0] - r.initial_state[0];
    assert!((dist - x).abs() < 1e-6 * x, "{dist} vs {x}");
    // The run ends on a speed event; the state there comes from the dense output, whose
    // interpolation error (not the step error) sets the closure here.
    assert!(r.ledger.balance_rel_error < 1e-7, "{:?}", r.ledger);
}

/// A long uniform train meeting a grade: while its front climbs from the foot of the grade
/// to a train length beyond, the gravity force grows linearly with the length on the grade,
/// F_G = M g sin α · min(1, max(0, (x − x_g)/L)).
#[test]
fn a_long_train_feels_a_grade_step_gradually() {
    let text = r#"
[vehicles.wagon]
mass = "80 t"
length = "15 m"
[train]
consist = ["40 * wagon"]
initial_position = "0 m"
initial_speed = "20 m/s"
curve_resistance = "none"
[track]
gradients = [{ from = "-2 km", value = "0 permille" }, { from = "100 m", value = "10 permille" }]
[solver]
rtol = 1e-10
atol = 1e-12
[stop]
time = "60 s"
[output]
interval = "0.5 s"
"#;
    let sc = scenario(text, &[]);
    let r = run(&sc);
    let x = r.series.column("x_m").unwrap();
    let fg = r.series.column("gravity_force_n").unwrap();
    let (m, l, g) = (40.0 * 80e3, 600.0, 9.81);
    let sin = 0.01 / (1.0f64 + 1e-4).sqrt();
    let mut crossing = 0;
    for (xi, fi) in x.iter().zip(fg) {
        let share = ((xi - 100.0) / l).clamp(0.0, 1.0);
        let expect = m * g * sin * share;
        assert!(
            (fi - expect).abs() < 1e-6 * m * g * sin,
            "x = {xi}: {fi} vs {expect}"
        );
        if share > 0.0 && share < 1.0 {
            crossing += 1;
        }
    }
    assert!(crossing > 10, "the run must sample the transition");
    // No traction, no resistance: kinetic plus potential energy is conserved.
    let l_ = &r.ledger;
    assert!(l_.potential_energy_change_j > 0.0);
    assert!(l_.balance_rel_error < 1e-8, "{l_:?}");
    assert!(l_.gravity_consistency_j.abs() < 1e-6 * l_.potential_energy_change_j);
}

/// The TrainRuns.jl docstring values (reference §5.2), through the scenario parser, with
/// g = 9.80665 m/s² as TrainRuns.jl uses: tractionUnitResistance(15 m/s) = 5461.13 N for the
/// V90 and freightWagonsResistance(15 m/s) = 20900.73 N for 10 Facs 124.
#[test]
fn wende_formulas_reproduce_the_trainruns_docstrings() {
    let text = r#"
[constants]
g = "9.80665 m/s^2"
[vehicles.v90]
mass = "80 t"
length = "14 m"
resistance = { model = "traction_unit", f_driving0 = "2.2 permille", f2 = "10 permille" }
[vehicles.facs124]
mass = "84 t"
length = "12 m"
resistance = { model = "strahl", f0 = "1.4 permille", f2 = "3.9 permille" }
[train]
consist = ["v90"]
initial_speed = "15 m/s"
curve_resistance = "none"
[driver]
throttle = [{ at = "0 s", value = 0 }]
[stop]
time = "0.1 s"
[output]
interval = "0.1 s"
"#;
    let loco = run(&scenario(text, &[]));
    let f = loco.series.column("resistance_force_n").unwrap()[0];
    assert!((f - 5461.13).abs() < 0.005, "{f}");
    let wagons = run(&scenario(text, &["train.consist=[\"10 * facs124\"]"]));
    let f = wagons.series.column("resistance_force_n").unwrap()[0];
    assert!((f - 20900.73).abs() < 0.005, "{f}");
}

#[test]
fn the_freight_start_closes_its_energy_ledger() {
    let (sc, _) = scenario::load("freight_start", FREIGHT_START, vec![]).unwrap();
    let r = run(&sc);
    assert_eq!(r.stop, StopReason::Distance);
    let l = &r.ledger;
    assert!(l.balance_rel_error < 1e-6, "{l:?}");
    assert!(l.curve_resistance_dissipation_j > 0.0 && l.potential_energy_change_j > 0.0);
    assert!((r.final_state[0] - r.initial_state[0] - 5000.0).abs() < 1e-6);
    // The cruise controller takes over near 50 km/h.
    assert!(r
        .transitions
        .iter()
        .any(|t| t.controller == "cruise" && t.to == "REGULATING"));
    let vmax = r
        .series
        .column("v_mps")
        .unwrap()
        .iter()
        .fold(0.0f64, |a, &b| a.max(b));
    // At the grade change from 6 to 2 permille at 3 km the PI controller overshoots by 4 %.
    assert!(vmax < 50.0 / 3.6 * 1.06, "overshoot {vmax}");
}

/// Balancing speed for a constant force F under Davis: A + B v + C v² = F.
#[test]
fn steady_initialisation_finds_the_balancing_speed() {
    let text = r#"
[vehicles.loco]
mass = "100 t"
length = "20 m"
resistance = { model = "davis", a = "3 kN", b = "40 N*s/m", c = "6 N*s^2/m^2" }
traction = { max_force = "20 kN", response_time = "1 s" }
[train]
consist = ["loco"]
initial_speed = "10 m/s"
[solver]
initialisation = "steady"
[stop]
time = "30 s"
"#;
    let r = run(&scenario(text, &[]));
    let (a, b, c, f): (f64, f64, f64, f64) = (3e3, 40.0, 6.0, 20e3);
    let v = (-b + (b * b - 4.0 * c * (a - f)).sqrt()) / (2.0 * c);
    assert!(
        (r.initial_state[1] - v).abs() < 1e-9,
        "{}",
        r.initial_state[1]
    );
    assert!(
        (r.final_state[1] - v).abs() < 1e-6,
        "stays steady: {}",
        r.final_state[1]
    );
    assert!(
        (r.initial_state[2] - f).abs() < 1e-6,
        "the traction lag starts settled"
    );
}

/// With a speed controller, the steady start solves for the throttle that holds the speed on
/// a grade, and the controller holds it.
#[test]
fn steady_initialisation_trims_the_speed_controller() {
    let text = r#"
[vehicles.loco]
mass = "100 t"
length = "20 m"
resistance = { model = "davis", a = "3 kN", b = "40 N*s/m", c = "6 N*s^2/m^2" }
traction = { max_force = "100 kN", power = "1 MW" }
[train]
consist = ["loco"]
initial_speed = "20 m/s"
[track]
gradients = [{ from = "-1 km", value = "5 permille" }]
[controllers.cruise]
type = "speed"
sample_period = "0.5 s"
target_speed = "20 m/s"
[solver]
initialisation = "steady"
[stop]
time = "60 s"
"#;
    let r = run(&scenario(text, &[]));
    let needed = 3e3 + 40.0 * 20.0 + 6.0 * 400.0 + 100e3 * 9.81 * 0.005 / (1.0f64 + 25e-6).sqrt();
    let available = 1e6 / 20.0;
    let u = r.series.column("cruise_throttle_limit").unwrap();
    assert!(
        (u[0] - needed / available).abs() < 1e-8,
        "{} vs {}",
        u[0],
        needed / available
    );
    assert!((r.final_state[1] - 20.0).abs() < 1e-6);
    assert!(r.transitions.is_empty(), "{:?}", r.transitions);
}

#[test]
fn a_failing_run_keeps_what_it_recorded() {
    let (sc, _) = scenario::load(
        "freight_start",
        FREIGHT_START,
        vec![Override::parse("solver.max_steps=300").unwrap()],
    )
    .unwrap();
    let r = run(&sc);
    match &r.stop {
        StopReason::Failure(f) => {
            assert!(f.time_s > 0.0);
            assert!(f.message.contains("integration failed"), "{}", f.message);
            assert!(f.state.is_some());
        }
        other => panic!("expected a failure, got {other:?}"),
    }
    let t = r.series.column("t_s").unwrap();
    assert!(t.len() > 10);
    assert!(*t.last().unwrap() <= r.final_time_s + 1e-9);
}

/// Controller outputs are held between samples (zero-order hold), change only at the sample
/// instants, and the sample at t_k already carries the update of t_k.
#[test]
fn controller_outputs_are_held_between_samples() {
    let (sc, _) = scenario::load(
        "freight_start",
        FREIGHT_START,
        vec![
            Override::parse("output.interval=0.05 s").unwrap(),
            Override::parse("controllers.cruise.sample_period=0.5 s").unwrap(),
            Override::parse("stop.time=400 s").unwrap(),
        ],
    )
    .unwrap();
    let r = run(&sc);
    let t = r.series.column("t_s").unwrap();
    let u = r.series.column("cruise_throttle_limit").unwrap();
    let mut changes = 0;
    for i in 1..t.len() {
        if u[i] != u[i - 1] {
            changes += 1;
            let k = (t[i] / 0.5).round();
            assert!(
                (t[i] - 0.5 * k).abs() < 1e-9,
                "change at t = {} off the sample grid",
                t[i]
            );
        }
    }
    assert!(changes > 20, "the controller regulates: {changes} changes");
}

#[test]
fn signals_can_be_selected_and_unknown_ones_are_located_errors() {
    let (sc, _) = scenario::load(
        "freight_start",
        FREIGHT_START,
        vec![Override::parse("output.signals=[\"v_mps\", \"cruise_state\"]").unwrap()],
    )
    .unwrap();
    let r = run(&sc);
    assert_eq!(r.series.names, ["t_s", "v_mps", "cruise_state"]);
    let (sc, _) = scenario::load(
        "freight_start",
        FREIGHT_START,
        vec![Override::parse("output.signals=[\"v_kmh\"]").unwrap()],
    )
    .unwrap();
    let e = sim::run(&sc, &mut |_| {}).unwrap_err();
    assert!(e.0.contains("command line"), "{e}");
    assert!(e.0.contains("did you mean `v_mps`"), "{e}");
}

/// Seed 003's DE10000K: TE(V) = min(m g (0.161 + 7.5/(V + 44)), P/v) with m = 70 t,
/// P = 430 kW, g = 9.81: 227.61 kN at standstill, 154.80 kN at 10 km/h (reference §10.1).
#[test]
fn adhesion_limited_traction_follows_the_seed003_envelope() {
    let text = r#"
[vehicles.de10000k]
mass = "70 t"
length = "14 m"
traction = { max_force = "300 kN", power = "430 kW", adhesion = { law = "curtius_kniffler", axles = 6 } }
[train]
consist = ["de10000k"]
curve_resistance = "none"
[solver]
rtol = 1e-9
[stop]
time = "40 s"
[output]
interval = "0.2 s"
"#;
    let r = run(&scenario(text, &[]));
    let v = r.series.column("v_mps").unwrap();
    let f = r.series.column("tractive_force_total_n").unwrap();
    let adh = r.series.column("adhesion_limit_n").unwrap();
    let mg = 70e3 * 9.81;
    assert!((f[0] - 227.61e3).abs() < 0.01e3, "{}", f[0]);
    let mut power_limited = 0;
    for i in 0..v.len() {
        let kmh = v[i] * 3.6;
        let f_adh = mg * (0.161 + 7.5 / (kmh + 44.0));
        let expect = f_adh.min(430e3 / v[i].max(1e-9));
        assert!(
            (f[i] - expect).abs() < 1e-6 * expect,
            "v = {kmh} km/h: {} vs {expect}",
            f[i]
        );
        assert!((adh[i] - f_adh).abs() < 1e-6 * f_adh);
        if kmh > 7.341 {
            power_limited += 1;
        }
    }
    assert!(power_limited > 10 && v.last().unwrap() * 3.6 > 20.0);
    // The transition speed where P/v meets the adhesion limit: 7.341 km/h.
    let i = (1..v.len())
        .find(|&i| 430e3 / v[i] < mg * (0.161 + 7.5 / (v[i] * 3.6 + 44.0)))
        .unwrap();
    assert!(v[i - 1] * 3.6 <= 7.341 && v[i] * 3.6 >= 7.341);
}

/// A wet window in time and a wet zone on the line scale the adhesion-limited force; the
/// cleaning effect lifts the trailing axles.
#[test]
fn rail_condition_scales_the_adhesion_limit() {
    let text = r#"
[vehicles.loco]
mass = "80 t"
length = "16 m"
traction = { max_force = "500 kN", adhesion = { law = "general", a = 0, b = "1 km/h", c = 0.3, axles = 4 } }
[train]
consist = ["loco"]
curve_resistance = "none"
[rail]
mu0 = 0.3
windows = [{ from = "5 s", to = "8 s", ramp = "0.5 s", mu0 = 0.15 }]
zones = [{ from = "-1 km", to = "-0.5 km", condition = "wet" }]
cleaning_ratio = 1.2
[solver]
rtol = 1e-9
[stop]
time = "10 s"
[output]
interval = "0.5 s"
"#;
    let r = run(&scenario(text, &[]));
    let t = r.series.column("t_s").unwrap();
    let f = r.series.column("adhesion_limit_n").unwrap();
    let q = 80e3 * 9.81 / 4.0;
    // Leading axle at 0.3, three trailing at 0.3 × 1.2; halved inside the window.
    let full = 0.3 * q * (1.0 + 3.0 * 1.2);
    for (ti, fi) in t.iter().zip(f) {
        let w = if *ti < 5.0 || *ti >= 8.5 {
            1.0
        } else if *ti < 5.5 {
            1.0 - 0.5 * (ti - 5.0) / 0.5
        } else if *ti <= 8.0 {
            0.5
        } else {
            0.5 + 0.5 * (ti - 8.0) / 0.5
        };
        assert!(
            (fi - full * w).abs() < 1e-6 * full,
            "t = {ti}: {fi} vs {}",
            full * w
        );
    }
    // The same train standing in the wet zone: the leading axle's factor includes 0.30/0.55.
    let r = run(&scenario(
        text,
        &["train.initial_position=-600 m", "stop.time=1 s"],
    ));
    let f0 = r.series.column("adhesion_limit_n").unwrap()[0];
    assert!((f0 - full * 0.30 / 0.55).abs() < 1e-6 * full, "{f0}");
}

/// `polach_peak`: the adhesion limit is the peak of the scenario's Polach law at each speed.
#[test]
fn polach_peak_adhesion_limit_uses_the_contact_section() {
    let text = r#"
[contact]
model = "polach"
mu0 = 0.4
a_ratio = 0.4
b = "0.6 s/m"
k_a = 1.0
k_s = 0.4
semi_axes = { a = "6 mm", b = "6 mm" }
shear_modulus = "80 GPa"
c11 = 4.12
[vehicles.loco]
mass = "84 t"
length = "17 m"
traction = { max_force = "600 kN", adhesion = { law = "polach_peak", axles = 4 } }
[train]
consist = ["loco"]
initial_speed = "60 km/h"
curve_resistance = "none"
[stop]
time = "2 s"
[output]
interval = "1 s"
"#;
    let sc = scenario(text, &[]);
    let r = run(&sc);
    let v = r.series.column("v_mps").unwrap();
    let f = r.series.column("adhesion_limit_n").unwrap();
    let law = sc.contact.as_ref().unwrap();
    let q = 84e3 * 9.81 / 8.0;
    for (vi, fi) in v.iter().zip(f) {
        let peak = law.peak_force_over_load(q, *vi);
        assert!(
            (fi - peak * 84e3 * 9.81).abs() < 1e-4 * fi,
            "{vi}: {fi} vs {}",
            peak * 84e3 * 9.81
        );
        // Falling friction: the peak lies below mu0 = 0.4.
        assert!(peak > 0.25 && peak < 0.4, "{peak}");
    }
}

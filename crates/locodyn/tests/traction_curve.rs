//! `analysis::curve` against hand calculations (seed 003's DE10000K, reference §10.1) and
//! closed forms.

mod common;

use locodyn::analysis::traction_curve;
use locodyn::scenario::{self, Override, Scenario};

fn load(text: &str, set: &[&str]) -> Scenario {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    match scenario::load("t.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

fn de10000k() -> Scenario {
    let text = common::shipped("scenarios/de10000k.toml");
    load(&text, &[])
}

#[test]
fn de10000k_starting_effort_transition_speed_and_power_limited_points() {
    let sc = de10000k();
    let c = traction_curve(&sc, &sc.curve).expect("a train with traction units");
    let (m, g, p) = (70e3, 9.81, 430e3);
    // F_adh(0) = m g (0.161 + 7.5/44) = 227.61 kN.
    let f0 = m * g * (0.161 + 7.5 / 44.0);
    assert!(
        (c.starting_tractive_effort_n - f0).abs() < 1e-6,
        "{}",
        c.starting_tractive_effort_n
    );
    assert!((f0 - 227.61e3).abs() < 5.0);
    // 0.161 mg V² + (0.161·44 mg + 7.5 mg − 3.6 P) V − 3.6 P·44 = 0 (V in km/h).
    let (qa, qb, qc) = (
        0.161 * m * g,
        0.161 * 44.0 * m * g + 7.5 * m * g - 3.6 * p,
        -3.6 * p * 44.0,
    );
    let v_star = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    let got = c.transition_speed_mps.unwrap() * 3.6;
    assert!((got - v_star).abs() < 1e-9, "{got} vs {v_star}");
    assert!((got - 7.341).abs() < 5e-4);
    for (kmh, kn) in [(10.0, 154.80), (20.0, 77.40), (40.0, 38.70), (60.0, 25.80)] {
        let pt = c
            .points
            .iter()
            .find(|p| (p.speed_mps * 3.6 - kmh).abs() < 1e-9)
            .unwrap();
        assert!((pt.tractive_effort_n - 3.6 * p / kmh).abs() < 1e-6);
        assert!(
            (pt.tractive_effort_n / 1e3 - kn).abs() < 0.005,
            "{kmh}: {}",
            pt.tractive_effort_n
        );
    }
}

const POWER_LOCO: &str = r#"
[vehicles.loco]
mass = "100 t"
length = "20 m"
rotating_mass_factor = 1.1
resistance = { model = "davis", a = "2 kN", b = "40 N*s/m", c = "5 N*s^2/m^2" }
traction = { max_force = "250 kN", power = "2 MW" }
[vehicles.wagon]
mass = "80 t"
length = "15 m"
resistance = { model = "davis", a = "1 kN", b = "20 N*s/m", c = "1 N*s^2/m^2" }
starting_resistance = { specific = "4 permille", fade_speed = "5 km/h" }
[train]
consist = ["loco"]
[stop]
time = "1 s"
[curve]
max_speed = "200 km/h"
step = "1 km/h"
load_cases = [{ name = "10 wagons on 5 permille", consist = ["10 * wagon"], gradient = "5 permille", starting_acceleration = "0.1 m/s^2", rotating_mass_factor = 1.05 }]
"#;

/// Balancing speed on a grade: P/v = A + B v + C v² + M g sin α, solved here by Newton.
#[test]
fn balancing_speed_on_a_grade_matches_the_closed_form() {
    let sc = load(POWER_LOCO, &[]);
    let c = traction_curve(&sc, &sc.curve).expect("a train with traction units");
    let (a, b, cc) = (2e3 + 10.0 * 1e3, 40.0 + 10.0 * 20.0, 5.0 + 10.0 * 1.0);
    let m = 100e3 + 800e3;
    let sin = 0.005 / (1.0f64 + 0.005 * 0.005).sqrt();
    let f = |v: f64| 2e6 / v - (a + b * v + cc * v * v + m * 9.81 * sin);
    let df = |v: f64| -2e6 / (v * v) - (b + 2.0 * cc * v);
    let mut v = 30.0;
    for _ in 0..50 {
        v -= f(v) / df(v);
    }
    let got = c.load_cases[0].balancing_speed_mps.unwrap();
    assert!((got - v).abs() < 1e-9, "{got} vs {v}");
}

/// The largest trailing load that starts with the required acceleration, closed form.
#[test]
fn max_trailing_load_matches_the_closed_form() {
    let sc = load(POWER_LOCO, &[]);
    let c = traction_curve(&sc, &sc.curve).expect("a train with traction units");
    let g = 9.81;
    let sin = 0.005 / (1.0f64 + 0.005 * 0.005).sqrt();
    let a_req = 0.1;
    // At standstill: loco resistance A = 2 kN; wagons (1 kN + 4 permille of their weight) per 80 t.
    let w_t = (1e3 + 0.004 * 80e3 * g) / (80e3 * g);
    let m_max = (250e3 - 2e3 - 100e3 * g * sin - 110e3 * a_req) / (g * (sin + w_t) + 1.05 * a_req);
    let got = c.load_cases[0].max_trailing_mass_kg.unwrap();
    assert!((got - m_max).abs() < 1e-6 * m_max, "{got} vs {m_max}");
    // The acceleration at the first movement with the case's 800 t.
    let me = 110e3 + 1.05 * 800e3;
    let a0 = (250e3 - 2e3 - 10.0 * (1e3 + 0.004 * 80e3 * g) - 900e3 * g * sin) / me;
    assert!((c.load_cases[0].starting_acceleration_mps2 - a0).abs() < 1e-12);
}

/// Time and distance to a speed under a constant excess force: t = M_e v/F, x = M_e v²/(2F).
#[test]
fn time_and_distance_to_speed_under_constant_force() {
    let text = r#"
[vehicles.loco]
mass = "100 t"
length = "20 m"
traction = { max_force = "200 kN" }
[vehicles.car]
mass = "50 t"
length = "20 m"
[train]
consist = ["loco"]
[stop]
time = "1 s"
[curve]
max_speed = "100 km/h"
target_speed = "72 km/h"
load_cases = [{ consist = ["4 * car"] }]
"#;
    let sc = load(text, &[]);
    let c = traction_curve(&sc, &sc.curve).expect("a train with traction units");
    let (me, f, v) = (300e3, 200e3, 20.0);
    let lc = &c.load_cases[0];
    assert!((lc.time_to_speed_s.unwrap() - me * v / f).abs() < 1e-9);
    assert!((lc.distance_to_speed_m.unwrap() - me * v * v / (2.0 * f)).abs() < 1e-9);
    assert_eq!(lc.balancing_speed_mps, None);
    assert_eq!(
        c.transition_speed_mps, None,
        "no power and no adhesion limit"
    );
}

/// The static curve and the dynamic run agree: the HST's run settles at the curve's
/// balancing speed.
#[test]
fn the_dynamic_run_settles_at_the_static_balancing_speed() {
    let text = common::shipped("scenarios/hst_8000kw.toml");
    let sc = load(&text, &["stop.time=3000 s", "stop.speed=400 km/h"]);
    let c = traction_curve(&sc, &sc.curve).expect("a train with traction units");
    let vb = c.load_cases[0].balancing_speed_mps.unwrap();
    let r = locodyn::sim::run(&sc, &mut |_| {}).unwrap();
    assert!(
        (r.final_state[1] - vb).abs() < 1e-3 * vb,
        "{} vs {vb}",
        r.final_state[1]
    );
}

/// A train without a traction unit has no static curve: the reader's scenarios whose
/// locomotive is modelled by drive networks (the default start, SD1) once gave a curve of zero
/// at every speed and a hauling capacity of 0 t, without a word; now an error names the drives.
#[test]
fn a_train_without_traction_units_has_no_curve_and_says_why() {
    let sd1 = common::shipped("benchmarks/sd1.toml");
    let sc = load(&sd1, &[]);
    let e = traction_curve(&sc, &sc.curve).expect_err("no traction unit");
    assert!(e.contains("the train of `sd1` has no traction unit"), "{e}");
    assert!(
        e.contains("its drive networks (axle1) are not part of the static curve"),
        "{e}"
    );
    // Without drives either, only the first half.
    let sc = load(&sd1, &["drives={}", "controllers={}"]);
    let e = traction_curve(&sc, &sc.curve).expect_err("no traction unit");
    assert!(!e.contains("drive networks"), "{e}");
}

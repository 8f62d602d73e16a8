//! The metrics of summary.json against independent computations: a constant-force start (a_v,
//! time and distance to a speed, no force fluctuation), SD1 (slip episodes, maximum slip and
//! the slip controller's cycle frequency counted from its transitions) and the seed-002 drive
//! at steady traction (utilisation against the contact law's peak computed here).

use locodyn::analysis::metrics::metrics;
use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim;

fn load(text: &str, set: &[&str]) -> Scenario {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    match scenario::load("m.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

fn file(path: &str) -> String {
    std::fs::read_to_string(format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// 100 kN on 500 t without resistance: a = 0.2 m/s², 10 m/s at 50 s after 250 m.
#[test]
fn a_constant_force_start_has_its_closed_form_metrics() {
    let text = r#"
[vehicles.v]
mass = "500 t"
length = "20 m"
resistance = { model = "none" }
traction = { max_force = "100 kN" }
[train]
consist = ["v"]
curve_resistance = "none"
[stop]
time = "60 s"
[output]
interval = "0.5 s"
speeds = ["10 m/s", "20 m/s"]
"#;
    let sc = load(text, &[]);
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let m = metrics(&sc, &r);
    assert!((m.average_starting_acceleration_mps2 - 0.2).abs() < 1e-9);
    // From rest the run's mean acceleration is a_v; from 5 m/s with the same force it is a_v
    // less 5 m/s over the time, which a_v is not.
    assert!((m.mean_acceleration_mps2 - 0.2).abs() < 1e-9);
    let moving = load(text, &["train.initial_speed=\"5 m/s\""]);
    let mm = metrics(&moving, &sim::run(&moving, &mut |_| {}).unwrap());
    assert!((mm.mean_acceleration_mps2 - 0.2).abs() < 1e-9, "{mm:?}");
    assert!((mm.average_starting_acceleration_mps2 - (0.2 + 5.0 / 60.0)).abs() < 1e-9);
    let s = &m.speeds[0];
    assert!((s.time_s.unwrap() - 50.0).abs() < 1e-6, "{s:?}");
    // Linear interpolation of x between samples 0.5 s apart: error at most a h²/8 = 6 mm.
    assert!((s.distance_m.unwrap() - 250.0).abs() < 7e-3, "{s:?}");
    assert_eq!((m.speeds[1].time_s, m.speeds[1].distance_m), (None, None));
    assert!(m.tractive_force_rms_n.unwrap() < 1e-6);
    assert_eq!(m.stick_slip_episodes, 0);
}

#[test]
fn sd1_slip_episodes_and_cycle_frequency_are_those_of_its_record() {
    let sc = load(&file("benchmarks/sd1.toml"), &[]);
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let m = metrics(&sc, &r);
    let slip = r.series.column("axle1_slip_velocity_mps").unwrap();
    let episodes = slip
        .windows(2)
        .filter(|w| w[0] <= 0.5 && w[1] > 0.5)
        .count()
        + usize::from(slip[0] > 0.5);
    assert_eq!(m.stick_slip_episodes, episodes);
    assert!(episodes > 0);
    assert_eq!(
        m.max_slip_velocity_mps[0],
        slip.iter().copied().fold(f64::MIN, f64::max)
    );
    let reduce: Vec<f64> = r
        .transitions
        .iter()
        .filter(|t| t.to == "REDUCE")
        .map(|t| t.time_s)
        .collect();
    let f = (reduce.len() - 1) as f64 / (reduce[reduce.len() - 1] - reduce[0]);
    assert_eq!(
        m.controller_cycle_frequency_hz,
        vec![("wsc".to_string(), Some(f))]
    );
}

/// The seed-002 drive at its steady 73.58 kN: utilisation = F / (2 Q (F/Q)_peak) with the peak
/// found here by scanning the contact law.
#[test]
fn steady_utilisation_is_the_force_over_the_peak() {
    let sc = load(&file("scenarios/wu_drive.toml"), &["stop.time=0.2 s"]);
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let m = metrics(&sc, &r);
    let law = sc.contact.as_ref().unwrap();
    let q = 147.15e3;
    let v = 60.0 / 3.6;
    let peak = (1..20000)
        .map(|k| law.longitudinal(q, k as f64 * 1e-4, v, 1.0))
        .fold(0.0, f64::max);
    let expected = 73583.808 / (2.0 * peak);
    let got = m.adhesion_utilisation_mean.unwrap();
    assert!((got / expected - 1.0).abs() < 1e-3, "{got} {expected}");
    assert!((m.adhesion_utilisation_per_axle[0] / expected - 1.0).abs() < 1e-3);
}

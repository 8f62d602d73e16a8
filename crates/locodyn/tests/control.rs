//! The vehicle control unit in a run: a seed-000-like start of two seed-000 drives with a
//! 440 t trailing load on a wet rail, the demand above the adhesion, the slip velocity held at
//! the seed-000 limits (1.08 km/h on the first, 0.72 km/h on the second wheelset below 6 km/h);
//! without the limits the wheelsets spin up. Noisy sensors: a run is the same for the same seed.

use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim::{self, RunResult};

const START: &str = include_str!("data/vcu_start.toml");

fn load(text: &str, set: &[&str]) -> Scenario {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    match scenario::load("vcu.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

fn run(sc: &Scenario) -> RunResult {
    let r = sim::run(sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time, "{:?}", r.stop);
    r
}

/// Mean, min and max of a signal from t0 on.
fn after(r: &RunResult, name: &str, t0: f64) -> (f64, f64, f64) {
    let t = r.series.column("t_s").unwrap();
    let x = r.series.column(name).unwrap();
    let v: Vec<f64> = t
        .iter()
        .zip(x)
        .filter(|(t, _)| **t >= t0)
        .map(|(_, x)| *x)
        .collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (
        mean,
        v.iter().copied().fold(f64::INFINITY, f64::min),
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
}

#[test]
fn the_slip_limits_hold_the_wheelsets_at_their_slip_velocity() {
    let r = run(&load(START, &[]));
    for (axle, limit) in [(1, 1.08 / 3.6), (2, 0.72 / 3.6)] {
        let (mean, lo, hi) = after(&r, &format!("axle{axle}_slip_velocity_mps"), 1.5);
        assert!(
            (mean / limit - 1.0).abs() < 0.03,
            "axle {axle}: {mean} against {limit}"
        );
        assert!(hi - lo < 0.02, "axle {axle}: {lo}..{hi}");
    }
    // The demand of 150 kN is beyond the wet rail's adhesion: the force stays near its limit.
    let (force, _, _) = after(&r, "tractive_force_total_n", 1.5);
    assert!(force > 90e3 && force < 110e3, "{force}");
    let states: Vec<(&str, &str)> = r
        .transitions
        .iter()
        .filter(|t| t.controller == "vcu")
        .map(|t| (t.from, t.to))
        .collect();
    assert_eq!(
        states[..2],
        [("IDLE", "TRACTION"), ("TRACTION", "LIMITING")]
    );
    assert!(
        r.ledger.balance_rel_error < 1e-5,
        "{}",
        r.ledger.balance_rel_error
    );

    let free = START
        .replace(", slip_limit = \"1.08 km/h\"", "")
        .replace(", slip_limit = \"0.72 km/h\"", "")
        .replace("slip_gain_p = \"2000 N*m*s/m\"\n", "")
        .replace("slip_gain_i = \"20000 N*m/m\"\n", "");
    let r = run(&load(&free, &[]));
    let (spin, _, _) = after(&r, "axle1_slip_velocity_mps", 2.5);
    assert!(spin > 1.0, "{spin}");
}

#[test]
fn noisy_sensors_give_the_same_run_for_the_same_seed() {
    let noisy = START.replace(
        "[stop]",
        "sensor = { pulses_per_revolution = 4096, noise = \"0.01 m/s\", seed = 3 }\n\n[stop]",
    );
    let a = run(&load(&noisy, &[]));
    let b = run(&load(&noisy, &[]));
    assert_eq!(a.final_state, b.final_state);
    let c = run(&load(&noisy, &["controllers.vcu.sensor.seed=4"]));
    assert_ne!(a.final_state, c.final_state);
    // The limiter still holds the first wheelset near its limit on what it measures.
    let (mean, _, _) = after(&a, "axle1_slip_velocity_mps", 1.5);
    assert!((mean / 0.3 - 1.0).abs() < 0.05, "{mean}");
}

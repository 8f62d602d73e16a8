//! The vehicle control unit in a run: a seed-000-like start of two seed-000 drives with a
//! 440 t trailing load on a wet rail, the demand above the adhesion, the slip velocity held at
//! the seed-000 limits (1.08 km/h on the first, 0.72 km/h on the second wheelset below 6 km/h);
//! without the limits the wheelsets spin up. Noisy sensors: a run is the same for the same seed.

mod common;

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

/// The one error of `text` with the overrides `set`.
fn single_error(text: &str, set: &[&str]) -> scenario::ScenarioError {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    let mut e = scenario::load("c.toml", text, o).expect_err("must fail");
    assert_eq!(e.len(), 1, "{e:?}");
    e.remove(0)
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

/// SD1 (`text`) with a slope-seeking controller in place of its wheel-slip controller `wsc`.
fn with_slope_seeker(text: &str) -> String {
    text.replace(
        &text[text.find("[controllers.wsc]").unwrap()..text.find("[solver]").unwrap()],
        "[controllers.ss]\ntype = \"slope_seeking\"\nsample_period = \"1 ms\"\nmotor = \"motor\"\n\
         speed_node = \"wheel1\"\nradius = \"0.625 m\"\ntest_amplitude = \"200 N*m\"\n\
         desired_gradient = \"0.02 s/m\"\n\n",
    )
}

/// The traction controllers never get a negative demand: a negative value in the driver's
/// force schedule, and a negative motor torque that a wheel-slip or adhesion controller without
/// a `demand` of its own would take as its demand, are errors at their place in the file
/// (such a torque once reached the slope seeker's clamp to [0, demand] and panicked).
#[test]
fn a_negative_traction_demand_is_a_located_error() {
    let e = single_error(START, &["controllers.vcu.force[1].value=\"-150 kN\""]);
    assert!(
        e.message
            .contains("controllers.vcu.force[1].value` must be ≥ 0"),
        "{}",
        e.message
    );

    let sd1 = common::shipped("benchmarks/sd1.toml");
    let braking = sd1.replace("torque = \"8904.1096 N*m\"", "torque = \"-8904.1096 N*m\"");
    assert_ne!(braking, sd1);
    let slope_seeker = with_slope_seeker(&braking);
    for (text, name) in [(&braking, "wsc"), (&slope_seeker, "ss")] {
        let e = single_error(text, &[]);
        let msg = &e.message;
        assert!(
            msg.starts_with(&format!(
                "`controllers.{name}.motor`: motor `motor` has a torque of -8904.1096 N*m"
            )),
            "{msg}"
        );
        let line = match &e.origin {
            scenario::Origin::File { line, .. } => *line,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            text.lines().nth(line - 1).unwrap().trim(),
            "motor = \"motor\"",
            "{name}"
        );
        // With a demand of its own the controller does not take the motor's torque.
        let own = format!("controllers.{name}.demand=\"8000 N*m\"");
        let o = vec![Override::parse(&own).unwrap()];
        assert!(scenario::load("c.toml", text, o).is_ok(), "{name}");
    }
}

/// A controller's quantities that only make sense above zero are located errors, not runs of a
/// wrong case: a wheel-slip or adhesion controller's wheel radius of 0 m ran SD1 with the
/// circumferential speed taken as zero, and a speed controller's negative target held the
/// train at rest without a word.
#[test]
fn a_controller_quantity_out_of_its_range_is_a_located_error() {
    let sd1 = common::shipped("benchmarks/sd1.toml");
    let slope_seeker = with_slope_seeker(&sd1);
    let freight = common::shipped("scenarios/freight_start.toml");
    let cases: [(&str, &str, &str); 6] = [
        (
            &sd1,
            "controllers.wsc.radius=\"0 m\"",
            "`controllers.wsc.radius` must be > 0, found 0 m",
        ),
        (
            &slope_seeker,
            "controllers.ss.radius=\"-0.625 m\"",
            "`controllers.ss.radius` must be > 0, found -0.625 m",
        ),
        (
            &slope_seeker,
            "controllers.ss.test_amplitude=\"0 N*m\"",
            "`controllers.ss.test_amplitude` must be > 0, found 0 N*m",
        ),
        (
            &slope_seeker,
            "controllers.ss.desired_gradient=\"-0.02 s/m\"",
            "`controllers.ss.desired_gradient` must be > 0",
        ),
        (
            &freight,
            "controllers.cruise.target_speed=\"-50 km/h\"",
            "`controllers.cruise.target_speed` must be ≥ 0, found -13.88",
        ),
        (
            START,
            "controllers.vcu.axles[0].radius=\"0 m\"",
            "must be > 0, found 0 m",
        ),
    ];
    for (text, set, expected) in cases {
        let e = single_error(text, &[set]);
        assert!(e.message.contains(expected), "{set}: {}", e.message);
        assert!(
            matches!(&e.origin, scenario::Origin::CommandLine { arg } if arg == set),
            "{set}: {:?}",
            e.origin
        );
    }
    // A speed controller may hold the train at rest.
    let o = vec![Override::parse("controllers.cruise.target_speed=\"0 km/h\"").unwrap()];
    assert!(scenario::load("f.toml", &freight, o).is_ok());
}

/// A scenario built in code is held to the same: a negative demand, VCU force or force limit is
/// an error of the run's set-up, not a panic in a controller's clamp (the slope seeker's) or a
/// command silently clamped (the VCU's).
#[test]
fn a_negative_traction_demand_built_in_code_is_a_setup_error() {
    let sd1 = common::shipped("benchmarks/sd1.toml");
    let slope_seeker = with_slope_seeker(&sd1);
    for (text, name) in [(&sd1, "wsc"), (&slope_seeker, "ss")] {
        let mut sc = load(text, &["stop.time=\"0.1 s\""]);
        sc.drives[0].motors[0].torque_nm = -8904.1096;
        let e = sim::run(&sc, &mut |_| {}).expect_err("a braking demand");
        assert_eq!(
            e.0,
            format!("controller `{name}`: a demand of -8904.1096; a wheel-slip, adhesion or vehicle controller works in traction only (≥ 0)")
        );
    }
    let mut sc = load(START, &["stop.time=\"1 s\""]);
    let mut vcu = |f: &dyn Fn(&mut scenario::VehicleControlDef)| {
        for c in &mut sc.controllers {
            if let scenario::ControllerSpec::Vehicle(d) = c {
                f(d);
            }
        }
        sim::run(&sc, &mut |_| {}).expect_err("a negative force").0
    };
    let e = vcu(&|d| d.force.points[0].1 = -1.0);
    assert!(e.contains("a force of -1;"), "{e}");
    let e = vcu(&|d| {
        d.force.points[0].1 = 1.0;
        d.max_force = vec![(0.0, f64::NAN)];
    });
    assert!(e.contains("a force limit of NaN;"), "{e}");
}

/// A controller sampled so fast that its samples (each ends an integration segment) could not
/// be run is an error at its sample period, like an output grid of too many samples.
#[test]
fn a_sample_period_too_short_for_the_run_is_a_located_error() {
    let e = single_error(START, &["controllers.vcu.sample_period=\"1e-9 ms\""]);
    let expected = "controllers.vcu.sample_period = 1.000e-12 s gives more than 5e7 samples";
    assert!(e.message.starts_with(expected), "{}", e.message);
    assert!(matches!(e.origin, scenario::Origin::CommandLine { .. }));
}

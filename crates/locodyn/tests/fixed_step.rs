//! The fixed-step RK4 driver: SD1 at one step per controller sample agrees with the adaptive
//! TR-BDF2 run; a two-mass oscillation keeps fourth-order accuracy; a distance stop is located
//! on the step's interpolant; a step outside the stability region stops with the state named
//! and the record kept. The fixed-step Rosenbrock methods ros2 and ros2_low_damping: second
//! order, L-stable where RK4 chatters, and a Jacobian whose varying entries are found in the run.

mod common;

use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim::{self, RunResult, StopReason};

fn load(text: &str, set: &[&str]) -> Scenario {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    match scenario::load("f.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

fn sd1() -> String {
    common::shipped("benchmarks/sd1.toml")
}

fn mean(r: &RunResult, name: &str, from: f64, to: f64) -> f64 {
    let t = r.series.column("t_s").unwrap();
    let x = r.series.column(name).unwrap();
    let v: Vec<f64> = t
        .iter()
        .zip(x)
        .filter(|(t, _)| (from..=to).contains(*t))
        .map(|(_, x)| *x)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn sd1_at_one_step_per_sample_agrees_with_the_adaptive_run() {
    let a = sim::run(&load(&sd1(), &[]), &mut |_| {}).unwrap();
    let b = sim::run(&load(&sd1(), &["solver.method=\"rk4\""]), &mut |_| {}).unwrap();
    assert_eq!(b.stop, StopReason::Time);
    assert_eq!(b.stats.steps, 10_000);
    let v = |r: &RunResult| *r.series.column("v_mps").unwrap().last().unwrap();
    assert!((v(&b) / v(&a) - 1.0).abs() < 5e-4, "{} {}", v(&b), v(&a));
    let (fa, fb) = (
        mean(&a, "tractive_force_total_n", 4.5, 10.0),
        mean(&b, "tractive_force_total_n", 4.5, 10.0),
    );
    assert!((fb / fa - 1.0).abs() < 1e-3, "{fb} {fa}");
    let reduce = |r: &RunResult| r.transitions.iter().filter(|t| t.to == "REDUCE").count();
    assert!(
        reduce(&a).abs_diff(reduce(&b)) <= 3,
        "{} {}",
        reduce(&a),
        reduce(&b)
    );
    assert!(
        b.ledger.balance_rel_error < 1e-8,
        "{}",
        b.ledger.balance_rel_error
    );
    assert_eq!(a.series.len(), b.series.len());
}

const TWO_MASSES: &str = r#"
[vehicles.a]
mass = "80 t"
length = "20 m"
resistance = { model = "none" }
traction = { max_force = "100 kN" }
[vehicles.b]
mass = "50 t"
length = "15 m"
resistance = { model = "none" }
[couplers.spring]
stiffness = "2 MN/m"
[train]
consist = ["a", "b"]
coupler = "spring"
[solver]
method = "rk4"
[stop]
time = "10 s"
[output]
interval = "3 ms"
"#;

/// s(t) = s_eq (1 − cos ω t) (ω = 6.5 rad/s): the global error of RK4 falls 16-fold when the
/// step is halved; the record between step ends comes from the cubic interpolant.
#[test]
fn two_masses_keep_fourth_order_accuracy() {
    let (e1, d1) = two_mass_errors(TWO_MASSES, "20 ms");
    let (e2, _) = two_mass_errors(TWO_MASSES, "10 ms");
    assert!(e1 / e2 > 12.0 && e1 / e2 < 20.0, "{e1} {e2}");
    assert!(d1 < 1e-3 * two_mass_stroke().0, "{d1}");
}

/// The static stroke s_eq and the angular frequency ω of the two masses.
fn two_mass_stroke() -> (f64, f64) {
    let (m1, m2, k, f): (f64, f64, f64, f64) = (80e3, 50e3, 2e6, 100e3);
    (f * m2 / (k * (m1 + m2)), (k * (m1 + m2) / (m1 * m2)).sqrt())
}

/// The two masses at step h: the error against s(t) = s_eq (1 − cos ω t) at the end and the
/// largest over the record; the ledger closed.
fn two_mass_errors(text: &str, h: &str) -> (f64, f64) {
    let (s_eq, w) = two_mass_stroke();
    let r = sim::run(&load(text, &[&format!("solver.step={h}")]), &mut |_| {}).unwrap();
    assert!(
        r.ledger.balance_rel_error < 1e-4,
        "{}",
        r.ledger.balance_rel_error
    );
    let (t, s) = (
        r.series.column("t_s").unwrap(),
        r.series.column("coupler1_stroke_m").unwrap(),
    );
    let end = (s.last().unwrap() - s_eq * (1.0 - (w * t.last().unwrap()).cos())).abs();
    let dense = t
        .iter()
        .zip(s)
        .map(|(t, s)| (s - s_eq * (1.0 - (w * t).cos())).abs())
        .fold(0.0, f64::max);
    (end, dense)
}

#[test]
fn a_distance_stop_is_located_on_the_interpolant() {
    let text = TWO_MASSES.replace("time = \"10 s\"", "time = \"60 s\"\ndistance = \"20 m\"");
    let r = sim::run(&load(&text, &["solver.step=50 ms"]), &mut |_| {}).unwrap();
    assert_eq!(r.stop, StopReason::Distance);
    let x = r.final_state[0];
    assert!((x - 20.0).abs() < 1e-9, "{x}");
}

/// SD1 at a 20 ms step: the 169 Hz mode is far outside RK4's region; the run stops with the
/// state named and the samples before it kept.
#[test]
fn a_step_outside_the_stability_region_stops_and_keeps_the_record() {
    let sc = load(
        &sd1(),
        &[
            "solver.method=\"rk4\"",
            "solver.step=20 ms",
            "controllers.wsc.sample_period=20 ms",
            "controllers.wsc.hold_time=100 ms",
        ],
    );
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    match &r.stop {
        StopReason::Failure(f) => assert!(f.state.is_some(), "{f}"),
        other => panic!("{other:?}"),
    }
    assert!(r.series.len() > 1);
}

/// ROS2 (`solver.method = "ros2"`) on the two masses: the global error falls fourfold when the
/// step is halved (second order), and the record between step ends, from the interpolant,
/// stays within the step's error.
#[test]
fn two_masses_keep_second_order_accuracy_with_ros2() {
    for method in ["ros2", "ros2_low_damping"] {
        let text = TWO_MASSES.replace("method = \"rk4\"", &format!("method = \"{method}\""));
        let (e1, d1) = two_mass_errors(&text, "4 ms");
        let (e2, _) = two_mass_errors(&text, "2 ms");
        assert!(e1 / e2 > 3.6 && e1 / e2 < 4.4, "{method}: {e1} {e2}");
        assert!(
            d1 < 2.0 * e1.max(1e-3 * two_mass_stroke().0),
            "{method}: {d1} {e1}"
        );
    }
}

/// The default mechatronic start at 1 ms, where RK4 chatters (|λ h| = 155 at walking pace):
/// both ROS2 variants are L-stable there, keep the ledger and follow the adaptive TR-BDF2 run.
#[test]
fn ros2_is_stable_where_rk4_is_not() {
    let set = ["stop.time=5 s", "output.interval=10 ms"];
    let a = sim::run(&load(locodyn::DEFAULT_SCENARIO, &set), &mut |_| {}).unwrap();
    for method in [
        "solver.method=\"ros2\"",
        "solver.method=\"ros2_low_damping\"",
    ] {
        let mut with = set.to_vec();
        with.push(method);
        ros2_follows(&a, &load(locodyn::DEFAULT_SCENARIO, &with));
    }
}

/// A ROS2 run of `sc` against the adaptive run `a`: 5000 steps, the ledger closed, the final
/// speed within 0.1 % and the mean tractive force over 1-5 s within 0.2 %.
fn ros2_follows(a: &RunResult, sc: &Scenario) {
    let b = sim::run(sc, &mut |_| {}).unwrap();
    let method = sc.solver.method.name();
    assert_eq!(b.stop, StopReason::Time);
    assert_eq!(b.stats.steps, 5000);
    assert!(
        b.ledger.balance_rel_error < 1e-4,
        "{method}: {}",
        b.ledger.balance_rel_error
    );
    let v = |r: &RunResult| *r.series.column("v_mps").unwrap().last().unwrap();
    assert!(
        (v(&b) / v(a) - 1.0).abs() < 1e-3,
        "{method}: {} {}",
        v(&b),
        v(a)
    );
    let (fa, fb) = (
        mean(a, "tractive_force_total_n", 1.0, 5.0),
        mean(&b, "tractive_force_total_n", 1.0, 5.0),
    );
    assert!((fb / fa - 1.0).abs() < 2e-3, "{method}: {fb} {fa}");
}

/// The EU11's V/f-controlled motors: Jacobian entries constant at the probe states (at zero
/// torque command) vary once the drive pulls, and the periodic whole evaluation marks them
/// varying. With them renewed only at the probes' constants the run blew up at 85 s.
#[test]
fn ros2_renews_the_entries_that_only_the_run_makes_vary() {
    let text = common::shipped("scenarios/eu11_straight.toml");
    let r = sim::run(
        &load(&text, &["solver.method=\"ros2_low_damping\""]),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(r.stop, StopReason::Time);
    assert!(
        r.ledger.balance_rel_error < 1e-4,
        "{}",
        r.ledger.balance_rel_error
    );
}

#[test]
fn the_jacobian_interval_belongs_to_ros2() {
    let o = vec![
        Override::parse("solver.method=\"rk4\"").unwrap(),
        Override::parse("solver.jacobian_interval=5 ms").unwrap(),
    ];
    let e = scenario::load("f.toml", TWO_MASSES, o).unwrap_err();
    assert!(
        format!("{e:?}").contains("belongs to method = \\\"ros2\\\""),
        "{e:?}"
    );
    let o = vec![
        Override::parse("solver.method=\"ros2\"").unwrap(),
        Override::parse("solver.jacobian_interval=5 kg").unwrap(),
    ];
    assert!(scenario::load("f.toml", TWO_MASSES, o).is_err());
}

/// A caller's `Break` from `progress` (Ctrl-C in the CLI) stops the run where it is, with
/// every driver: the stop reason says so, the final state is the last row recorded and the
/// ledger closes over the part that ran. `progress` is called after 100 ms of wall time, so
/// the run is made long enough (1000 s of SD1) never to end before that.
#[test]
fn a_break_from_progress_stops_the_run_and_keeps_what_it_computed() {
    use std::ops::ControlFlow;
    for method in ["tr_bdf2", "rk4", "ros2_low_damping"] {
        let sc = load(
            &sd1(),
            &[
                &format!("solver.method=\"{method}\""),
                "stop.time=\"1000 s\"",
                "output.interval=\"10 ms\"",
            ],
        );
        let mut calls = 0;
        let r = sim::run_interruptible(&sc, &mut |_| {
            calls += 1;
            ControlFlow::Break(())
        })
        .unwrap();
        assert_eq!(calls, 1, "{method}");
        assert_eq!(r.stop, StopReason::Interrupted, "{method}");
        assert!(
            r.final_time_s > 0.0 && r.final_time_s < 1000.0,
            "{method}: {}",
            r.final_time_s
        );
        let t = r.series.column("t_s").unwrap();
        let v = r.series.column("v_mps").unwrap();
        assert_eq!(*t.last().unwrap(), r.final_time_s, "{method}");
        assert_eq!(
            *v.last().unwrap(),
            r.final_state[sim::system::V],
            "{method}"
        );
        assert!(
            r.ledger.balance_rel_error.abs() < 1e-6,
            "{method}: {}",
            r.ledger.balance_rel_error
        );
    }
}

//! The design checks on runs: the Hertz pressure against a limit (p0 = 3Q/(2π a b) with the
//! fixed 6 mm semi-axes of the seed-002 drive at 147.15 kN: 1951 MPa), the coupling unbalance of
//! seed-001 eq. 3, and summary.json carrying every check.

mod common;

use locodyn::analysis::checks::{design_checks, Check, Status};
use locodyn::analysis::metrics::metrics;
use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim;

fn load(text: &str, set: &[&str]) -> Scenario {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    match scenario::load("c.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

/// The design check `name` after running `sc`.
fn run_check(sc: &Scenario, name: &str) -> Check {
    let r = sim::run(sc, &mut |_| {}).unwrap();
    design_checks(sc, &r, &metrics(sc, &r))
        .into_iter()
        .find(|c| c.name == name)
        .unwrap()
}

fn sd1() -> String {
    common::shipped("benchmarks/sd1.toml")
}

fn wu_drive() -> String {
    common::shipped("scenarios/wu_drive.toml").replace(
        "[solver]",
        "[checks]\nmax_contact_pressure = \"1.5 GPa\"\n\n[solver]",
    )
}

#[test]
fn the_hertz_pressure_is_checked_against_its_limit() {
    let p0 = 3.0 * 147.15e3 / (2.0 * std::f64::consts::PI * 6e-3 * 6e-3);
    for (limit, status) in [("1.5 GPa", Status::Warning), ("2.5 GPa", Status::Passed)] {
        let sc = load(
            &wu_drive(),
            &[
                "stop.time=0.1 s",
                &format!("checks.max_contact_pressure={limit}"),
            ],
        );
        let c = run_check(&sc, "contact_pressure");
        assert_eq!(c.status, status, "{:?}", c.messages);
        assert!(
            c.messages[0].contains(&format!("{:.0} MPa", p0 / 1e6)),
            "{:?} {p0}",
            c.messages
        );
    }
}

#[test]
fn an_unbalance_above_half_a_percent_warns() {
    let text = r#"
[contact]
model = "polach"
preset = "dry"
mu0 = 0.36
semi_axes = { a = "6.0 mm", b = "6.0 mm" }
[vehicles.share]
mass = "20.5 t"
length = "4 m"
resistance = { model = "davis", a = "12000 N" }
[train]
consist = ["share"]
initial_speed = "20 m/s"
curve_resistance = "none"
[drives.axle]
presets = [{ type = "eu11", name = "e", torque = "1808.219178 N*m", leading = true }]
[solver]
initialisation = "steady"
[stop]
time = "0.1 s"
"#;
    for (u, status) in [("0.5 %", Status::Passed), ("1 %", Status::Warning)] {
        let sc = load(
            text,
            &[&format!("drives.axle.presets[0].parameters.unbalance={u}")],
        );
        let c = run_check(&sc, "coupling_unbalance");
        assert_eq!(c.status, status, "{:?}", c.messages);
    }
}

#[test]
fn summary_json_carries_every_check_and_metric() {
    let sc = load(&wu_drive(), &["stop.time=0.1 s"]);
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let s = locodyn::summary::summary(&sc, &r);
    let names: Vec<&str> = s["design_checks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["check"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "controller_drive_matching",
            "rail_corrugation_risk",
            "contact_pressure",
            "coupling_unbalance",
            "fixed_step_stability",
            "fixed_step_damping",
            "energy_balance"
        ]
    );
    for key in [
        "average_starting_acceleration_mps2",
        "mean_acceleration_mps2",
        "adhesion_utilisation",
        "max_slip_velocity_mps",
        "time_to_speed_s",
        "distance_to_speed_m",
        "tractive_force_rms_n",
        "stick_slip_episodes",
        "controller_cycle_frequency_hz",
        "energy_ledger",
    ] {
        assert!(s.get(key).is_some(), "{key}");
    }
}

/// RK4 at 1 ms on SD1 (60 km/h) is inside its stability region; the default start (0.2 m/s,
/// Polach's slope ∝ 1/v) is far outside it, and the check says which step would do.
#[test]
fn the_fixed_step_check_knows_where_rk4_is_stable() {
    let check = |sc: &Scenario| run_check(sc, "fixed_step_stability");
    let sd1 = sd1();
    let c = check(&load(&sd1, &["solver.method=\"rk4\"", "stop.time=0.05 s"]));
    assert_eq!(c.status, Status::Passed, "{:?}", c.messages);
    let c = check(&load(
        locodyn::DEFAULT_SCENARIO,
        &[
            "solver.method=\"rk4\"",
            "solver.step=\"1 ms\"",
            "stop.time=0.05 s",
        ],
    ));
    assert_eq!(c.status, Status::Warning, "{:?}", c.messages);
    assert!(
        c.messages[0].contains("outside RK4's stability"),
        "{:?}",
        c.messages
    );
    let c = check(&load(locodyn::DEFAULT_SCENARIO, &["stop.time=0.05 s"]));
    assert_eq!(c.status, Status::Skipped);
}

/// ROS2 at 1 ms on SD1 damps its 54 Hz drive mode (added damping ratio 0.1, docs/kernel.md):
/// the check names it with the step that would keep it below 0.01; at 0.1 ms it passes.
#[test]
fn the_damping_check_knows_what_ros2_damps() {
    let check = |sc: &Scenario| run_check(sc, "fixed_step_damping");
    let sd1 = sd1();
    let c = check(&load(&sd1, &["solver.method=\"ros2\"", "stop.time=0.05 s"]));
    assert_eq!(c.status, Status::Warning, "{:?}", c.messages);
    assert!(
        c.messages
            .iter()
            .any(|m| m.contains("54.") && m.contains("use solver.step ≤")),
        "{:?}",
        c.messages
    );
    let c = check(&load(
        &sd1,
        &[
            "solver.method=\"ros2\"",
            "solver.step=0.1 ms",
            "stop.time=0.05 s",
        ],
    ));
    assert_eq!(c.status, Status::Passed, "{:?}", c.messages);
    let c = check(&load(&sd1, &["stop.time=0.05 s"]));
    assert_eq!(c.status, Status::Skipped);
    // The low-damping γ adds almost nothing to the 54 Hz mode at 1 ms (−1e-4).
    let c = check(&load(
        &sd1,
        &["solver.method=\"ros2_low_damping\"", "stop.time=0.05 s"],
    ));
    assert_eq!(c.status, Status::Passed, "{:?}", c.messages);
}

/// The energy ledger after the run: seed 000's start with ros2_low_damping at 1 ms loses 1.7 %
/// of the energy (its stages overshoot the stiff low-speed contacts, docs/kernel.md) and the
/// check says so with what to try; the adaptive run closes within 1e-4 and passes.
#[test]
fn the_energy_balance_check_flags_a_ledger_that_does_not_close() {
    let text = common::shipped("scenarios/mueller_straight.toml");
    let check = |sc: &Scenario| run_check(sc, "energy_balance");
    let c = check(&load(&text, &["solver.method=\"ros2_low_damping\""]));
    assert_eq!(c.status, Status::Warning, "{:?}", c.messages);
    assert!(c.messages[0].contains("try ros2,"), "{:?}", c.messages);
    let c = check(&load(&text, &[]));
    assert_eq!(c.status, Status::Passed, "{:?}", c.messages);
}

/// A run of 10 ms from standstill moves picojoules: heavy_haul_100's ledger closes there with
/// a relative error of 0.2 on a residual of 8e-12 J, far inside the solver's absolute tolerance
/// on energy (atol 1e-8 times the train's kinetic energy at 10 m/s), and the check passes and
/// says why. The same residual against a tolerance a million million times tighter warns.
#[test]
fn the_energy_balance_check_passes_a_residual_within_the_solvers_tolerance() {
    let text = common::shipped("scenarios/heavy_haul_100.toml");
    let sc = load(&text, &["stop.time=\"10 ms\""]);
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    assert!(r.ledger.balance_rel_error > 1e-4, "{:?}", r.ledger);
    let resolution = sc.solver.atol * r.ledger.energy_scale_j;
    assert!(
        r.ledger.residual_j.abs() < 1e-6 * resolution,
        "{:?}",
        r.ledger
    );
    let check = |sc: &Scenario| {
        design_checks(sc, &r, &metrics(sc, &r))
            .into_iter()
            .find(|c| c.name == "energy_balance")
            .unwrap()
    };
    let c = check(&sc);
    assert_eq!(c.status, Status::Passed, "{:?}", c.messages);
    assert!(
        c.messages[0].contains("within the solver's absolute tolerance on energy"),
        "{:?}",
        c.messages
    );
    let mut strict = sc.clone();
    strict.solver.atol = 1e-20;
    let c = check(&strict);
    assert_eq!(c.status, Status::Warning, "{:?}", c.messages);
}

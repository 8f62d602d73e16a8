//! Traction in curves (seed 000 §4.1): straight track gives exactly the result without the
//! curving effects, mirrored curves give mirrored wheel forces, eqs. 2 and 4 hold between the
//! two wheels of a wheelset, the ledger closes with its yaw term, bad input is located, and
//! the shipped seed-000 run shows the paper's drops and recovery.

use locodyn::scenario::{self, Override, Scenario, ScenarioError};
use locodyn::sim::{self, RunResult};

fn load(text: &str, set: &[&str]) -> Result<Scenario, Vec<ScenarioError>> {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    scenario::load("c.toml", text, o).map(|(s, _)| s)
}

fn run(sc: &Scenario) -> RunResult {
    let r = sim::run(sc, &mut |_| {}).unwrap();
    assert!(
        matches!(r.stop, sim::StopReason::Time | sim::StopReason::Distance),
        "{:?}",
        r.stop
    );
    r
}

fn col<'a>(r: &'a RunResult, name: &str) -> &'a [f64] {
    r.series
        .column(name)
        .unwrap_or_else(|| panic!("no signal {name}"))
}

/// One wheelset: both wheels on one node (a rigid axle), a motor torque, 100 t on a right (or
/// left) curve of 300 m after 20 m of straight track, the seed-000 curve law; the curving
/// effects follow in `extra`.
fn wheelset(direction: &str, extra: &str) -> String {
    format!(
        r#"
[contact]
model = "curve"
curve = "seed000_dry"

[vehicles.v]
mass = "100 t"
length = "10 m"
resistance = {{ model = "davis", a = "5 kN" }}

[train]
consist = ["v"]
initial_speed = "5 m/s"
curve_resistance = "roeckl"

[track]
curves = [{{ from = "20 m", transition_in = "20 m", length = "500 m", radius = "300 m", direction = "{direction}" }}]

[drives.d]
nodes = [{{ name = "ws", inertia = "1500 kg*m^2" }}]
wheels = [
  {{ name = "left", node = "ws", radius = "0.625 m", load = "100 kN", side = "left", leading = true, offset = "2 m" }},
  {{ name = "right", node = "ws", radius = "0.625 m", load = "100 kN", side = "right", leading = true, offset = "2 m" }},
]
motors = [{{ name = "m", node = "ws", torque = "20 kN*m" }}]

[solver]
rtol = 1e-9
atol = 1e-11

[stop]
time = "20 s"

[output]
interval = "0.1 s"
{extra}
"#
    )
}

const ALL_EFFECTS: &str = r#"
[rail]
cleaning_ratio = 1.22
flange_lubrication = { below_radius = "3000 m", ratio = 0.7 }

[curving]
wheel_speed_difference = true
[curving.rolling_radii]
lateral_displacement = { preset = "seed000_fig6" }
conicity = 0.2
[curving.lateral_creep]
misalignment = { radii = ["300 m"], traction_forces = ["0 kN", "100 kN"], unit = "mrad", axles = { "1" = [5.0, 8.0] } }
"#;

const RAIL_ONLY: &str = r#"
[rail]
cleaning_ratio = 1.22
flange_lubrication = { below_radius = "3000 m", ratio = 0.7 }
"#;

/// Issue point 8: zero curvature gives exactly the straight-track result.
#[test]
fn straight_track_is_unchanged_by_the_curving_effects() {
    let straight = |extra: &str| {
        wheelset("right", extra).replace(
            "curves = [{ from = \"20 m\", transition_in = \"20 m\", length = \"500 m\", radius = \"300 m\", direction = \"right\" }]",
            "curves = []",
        )
    };
    // Fixed steps: the extra states (the force lag, the yaw quadrature) leave the other
    // states' arithmetic alone, where an adaptive method's error norm would see them.
    let fixed = [
        "solver.method=\"rk4\"",
        "solver.step=\"2 ms\"",
        "stop.time=\"5 s\"",
    ];
    let with = run(&load(&straight(ALL_EFFECTS), &fixed).unwrap());
    let without = run(&load(&straight(RAIL_ONLY), &fixed).unwrap());
    for name in [
        "v_mps",
        "x_m",
        "left_force_n",
        "right_slip_velocity_mps",
        "ws_omega_radps",
    ] {
        assert_eq!(col(&with, name), col(&without, name), "{name}");
    }
    assert!(col(&with, "left_rolling_radius_m")
        .iter()
        .all(|&r| r == 0.625));
    assert!(col(&with, "vehicle1_lateral_creep_power_w")
        .iter()
        .all(|&p| p == 0.0));
    assert_eq!(with.ledger.curving_yaw_work_j, 0.0);
}

/// Issue point 8: a symmetric case gives equal inner and outer forces, and a curve to the
/// left mirrors one to the right.
#[test]
fn symmetric_cases_give_symmetric_forces() {
    // Only effects that treat both wheels alike (lateral creep, the rail condition): equal.
    let alike = r#"
[curving]
wheel_speed_difference = false
[curving.lateral_creep]
misalignment = { radii = ["300 m"], unit = "mrad", axles = { "1" = [5.0] } }
"#;
    let r = run(&load(&wheelset("right", alike), &[]).unwrap());
    assert_eq!(col(&r, "left_force_n"), col(&r, "right_force_n"));
    assert!(col(&r, "vehicle1_lateral_creep_power_w").last().unwrap() > &0.0);
    // Every effect: the left wheel in a right curve is the right wheel in a left curve.
    let right = run(&load(&wheelset("right", ALL_EFFECTS), &[]).unwrap());
    let left = run(&load(&wheelset("left", ALL_EFFECTS), &[]).unwrap());
    let (a, b) = (col(&right, "left_force_n"), col(&left, "right_force_n"));
    let (c, d) = (col(&right, "right_force_n"), col(&left, "left_force_n"));
    for i in 0..a.len() {
        assert!(
            (a[i] - b[i]).abs() <= 1e-6 * a[i].abs().max(1.0),
            "{i}: {} {}",
            a[i],
            b[i]
        );
        assert!(
            (c[i] - d[i]).abs() <= 1e-6 * c[i].abs().max(1.0),
            "{i}: {} {}",
            c[i],
            d[i]
        );
    }
    // In the curve the outer (left) wheel slips less than the inner one, so their forces differ.
    let n = a.len() - 1;
    assert!((a[n] - c[n]).abs() > 100.0, "{} {}", a[n], c[n]);
}

/// Eq. 2 between the two wheels of one rigid wheelset: s_out − s_in = −2 v e0/R, whatever
/// the forces; eq. 4 with the rolling radii: + Ω (ΔR_out − ΔR_in), ΔR = ±λ u_y (Fig. 6).
#[test]
fn eqs_2_and_4_hold_between_the_wheels() {
    let speeds = r#"
[curving]
contact_half_distance = "0.75 m"
"#;
    let r = run(&load(&wheelset("right", speeds), &[]).unwrap());
    let n = col(&r, "t_s").len() - 1;
    let v = col(&r, "v_mps")[n];
    // Left is outer in a right curve; the train's front and the wheelset are deep in the curve.
    let ds = col(&r, "left_slip_velocity_mps")[n] - col(&r, "right_slip_velocity_mps")[n];
    approx::assert_relative_eq!(ds, -2.0 * v * 0.75 / 300.0, max_relative = 1e-9);
    assert!(r.ledger.curving_yaw_work_j.abs() > 0.0);
    assert!(
        r.ledger.balance_rel_error < 1e-7,
        "{}",
        r.ledger.balance_rel_error
    );

    let radii = r#"
[curving]
wheel_speed_difference = false
[curving.rolling_radii]
lateral_displacement = { preset = "seed000_fig6" }
conicity = 0.2
"#;
    let r = run(&load(&wheelset("right", radii), &[]).unwrap());
    let n = col(&r, "t_s").len() - 1;
    let (v, fz) = (
        col(&r, "v_mps")[n],
        col(&r, "vehicle1_curving_traction_force_n")[n],
    );
    let table = locodyn::curving::AxleTable::seed000_fig6();
    let uy = table.value(0, 1.0 / 300.0, 1.0, v, fz);
    let omega = col(&r, "ws_omega_radps")[n];
    let ds = col(&r, "left_slip_velocity_mps")[n] - col(&r, "right_slip_velocity_mps")[n];
    approx::assert_relative_eq!(ds, omega * 2.0 * 0.2 * uy, max_relative = 1e-9);
    approx::assert_relative_eq!(col(&r, "left_rolling_radius_m")[n], 0.625 + 0.2 * uy);
    // The lag has settled on the wheels' traction.
    let f = col(&r, "tractive_force_total_n")[n];
    assert!((fz - f).abs() < 0.01 * f, "{fz} {f}");
    assert!(
        r.ledger.balance_rel_error < 1e-7,
        "{}",
        r.ledger.balance_rel_error
    );
}

/// The ledger closes with every effect and the controllers of the shipped run acting.
#[test]
fn the_ledger_closes_with_every_effect() {
    let r = run(&load(&wheelset("right", ALL_EFFECTS), &[]).unwrap());
    assert!(
        r.ledger.balance_rel_error < 1e-7,
        "{}",
        r.ledger.balance_rel_error
    );
}

#[test]
fn bad_curving_input_is_located() {
    // A wheel standing for both rails cannot have inner and outer speeds (the error points at
    // the wheel, line 22 of the text).
    let text = wheelset("right", "[curving]\n").replace(", side = \"left\"", "");
    let e = load(&text, &[]).unwrap_err();
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(
        e[0].message.contains("stands for both rails"),
        "{}",
        e[0].message
    );
    assert!(
        matches!(
            e[0].origin,
            locodyn::scenario::Origin::File { line: 22, .. }
        ),
        "{:?}",
        e[0].origin
    );
    // A table with the wrong number of values names the axle and the count.
    let bad = r#"
[curving]
wheel_speed_difference = false
[curving.lateral_creep]
misalignment = { radii = ["300 m", "600 m"], unit = "mrad", axles = { "1" = [5.0] } }
"#;
    let e = load(&wheelset("right", bad), &[]).unwrap_err();
    assert!(
        e[0].message
            .contains("axle 1 has 1 values; the axes make 2"),
        "{}",
        e[0].message
    );
    // A unit of the wrong kind.
    let bad = bad
        .replace("\"mrad\"", "\"mm\"")
        .replace("[5.0]", "[5.0, 6.0]");
    let e = load(&wheelset("right", &bad), &[]).unwrap_err();
    assert!(
        e[0].message.contains("is not a unit of angle"),
        "{}",
        e[0].message
    );
    // An axle the scenario does not have.
    let bad = bad.replace("\"mm\"", "\"mrad\"").replace("\"1\"", "\"2\"");
    let e = load(&wheelset("right", &bad), &[]).unwrap_err();
    assert!(
        e.iter().any(|e| e.message.contains("numbered 1 to 1")),
        "{e:?}"
    );
}

/// The shipped run (to 380 m: the straight, the 300 m curve and the straight after it): the
/// traction force drops in the curve, axle 2 by the running lines, axle 1 by the flange
/// lubrication, and recovers after it; with both rail effects off the drop is gone.
#[test]
fn the_shipped_curve_run_drops_and_recovers() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/mueller_curve.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let at = |set: &[&str]| {
        let mut s = vec!["stop.distance=\"380 m\""];
        s.extend_from_slice(set);
        let o = s.iter().map(|s| Override::parse(s).unwrap()).collect();
        let sc = scenario::load(path, &text, o).unwrap().0;
        run(&sc)
    };
    let mean = |r: &RunResult, name: &str, a: f64, b: f64| {
        let (x, y) = (col(r, "x_m"), col(r, name));
        let v: Vec<f64> = (0..x.len())
            .filter(|&i| x[i] >= a && x[i] <= b)
            .map(|i| y[i])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let r = at(&[]);
    assert!(
        r.ledger.balance_rel_error < 1e-4,
        "{}",
        r.ledger.balance_rel_error
    );
    let before = mean(&r, "tractive_force_total_n", 15.0, 45.0);
    let curve = mean(&r, "tractive_force_total_n", 140.0, 290.0);
    let after = mean(&r, "tractive_force_total_n", 345.0, 380.0);
    // Docs (validation.md): 219.8 kN before, 195.1 kN in the curve, 220 kN after.
    assert!(curve < 0.93 * before, "{before} {curve}");
    assert!(after > 0.97 * before, "{before} {after}");
    let a1 = mean(&r, "axle1_tractive_force_n", 140.0, 290.0)
        / mean(&r, "axle1_tractive_force_n", 15.0, 45.0);
    let a2 = mean(&r, "axle2_tractive_force_n", 140.0, 290.0)
        / mean(&r, "axle2_tractive_force_n", 15.0, 45.0);
    // Axle 1 near the flange ratio 0.7, axle 2 near the running-line ratio 1/1.22.
    assert!((a1 - 0.7).abs() < 0.05, "{a1}");
    assert!((a2 - 1.0 / 1.22).abs() < 0.05, "{a2}");
    let off = at(&[
        "rail.cleaning_ratio_in_curves=1.22",
        "rail.flange_lubrication.enabled=false",
    ]);
    let curve_off = mean(&off, "tractive_force_total_n", 140.0, 290.0);
    assert!(curve_off > 0.97 * before, "{before} {curve_off}");
}

/// Eq. 6 with seed 000's curve: T = μ(|Δv|) N Δv_x/|Δv|, the sign of Δv_x kept, and eq. 1,
/// T = μ(Δv) N, without lateral creep.
#[test]
fn eq_6_reduces_to_eq_1() {
    use locodyn::contact::{ContactLaw, FrictionCurve};
    let c = FrictionCurve::seed000_dry();
    let law = ContactLaw::Curve(c.clone());
    let n = 100e3;
    for wx in [-0.5, -0.02, 0.0, 0.01, 0.3, 2.0] {
        let (fx, fy) = law.rolling_direction(n, wx, 0.0, 5.0, 0.9);
        assert_eq!(fx, c.mu(wx) * 0.9 * n);
        assert_eq!(fy, 0.0);
        let wy = 0.04;
        let w = (wx * wx + wy * wy).sqrt();
        let (fx, fy) = law.rolling_direction(n, wx, wy, 5.0, 0.9);
        approx::assert_relative_eq!(fx, c.mu(w) * 0.9 * n * wx / w, max_relative = 1e-14);
        approx::assert_relative_eq!(fy, c.mu(w) * 0.9 * n * wy / w, max_relative = 1e-14);
    }
}

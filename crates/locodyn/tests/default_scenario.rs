//! The embedded default scenario, the mechatronic start: it runs to its 1.5 km, closes its
//! ledger, loses traction on the wet stretch and in the curve and regains it after both.

use locodyn::scenario;
use locodyn::sim::{self, RunResult, StopReason};

fn mean_over_x(r: &RunResult, name: &str, a: f64, b: f64) -> f64 {
    let x = r.series.column("x_m").unwrap();
    let y = r.series.column(name).unwrap();
    let v: Vec<f64> = (0..x.len())
        .filter(|&i| x[i] >= a && x[i] <= b)
        .map(|i| y[i])
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn the_mechatronic_default_start_runs_and_closes_its_ledger() {
    let (sc, _) = scenario::load("default", locodyn::DEFAULT_SCENARIO, vec![]).unwrap();
    assert_eq!(sc.drives.len(), 4);
    assert_eq!(sc.train.vehicles.len(), 21);
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, StopReason::Distance);
    assert!(
        r.ledger.balance_rel_error < 1e-6,
        "{}",
        r.ledger.balance_rel_error
    );
    assert!((r.final_state[0] - r.initial_state[0] - 1500.0).abs() < 1e-6);
    // Every controller acted.
    for name in ["vcu", "wsc1", "wsc2", "wsc3", "wsc4"] {
        assert!(r.transitions.iter().any(|t| t.controller == name), "{name}");
    }
    // The locomotive's front meets the wet stretch at 300-500 m (its axles 3-16 m behind) and the
    // curve at 700-1120 m: the force drops in both and comes back between and after them
    // (docs: 288 kN, 172 kN on the wet rail, 258 kN in the curve).
    let dry = mean_over_x(&r, "tractive_force_total_n", 150.0, 290.0);
    let wet = mean_over_x(&r, "tractive_force_total_n", 330.0, 480.0);
    let between = mean_over_x(&r, "tractive_force_total_n", 540.0, 690.0);
    let curve = mean_over_x(&r, "tractive_force_total_n", 800.0, 1050.0);
    let after = mean_over_x(&r, "tractive_force_total_n", 1200.0, 1450.0);
    assert!(wet < 0.7 * dry, "{dry} {wet}");
    assert!(between > 0.95 * dry, "{dry} {between}");
    assert!(curve < 0.95 * between && curve > wet, "{between} {curve}");
    assert!(after > 0.95 * dry, "{dry} {after}");
}

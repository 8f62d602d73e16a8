//! Seed 002's starting study (`scenarios/wu_starting.toml`): the torque ramp runs into the
//! adhesion limit and the combined-correction controllers take over; on the FRA class 5 track a
//! stiff hollow-shaft coupling starts the train faster than a soft one, the paper's conclusion
//! from its Table 2; the ledger closes in both.

use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim::{self, RunResult};

const PATH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/wu_starting.toml"
);

fn load(smooth: bool, set: &[&str]) -> Scenario {
    let mut text = std::fs::read_to_string(PATH).unwrap();
    if smooth {
        // The same start on a smooth track: no irregularity, no vertical models.
        let mut doc: toml::Table = text.parse().unwrap();
        if let Some(toml::Value::Table(t)) = doc.get_mut("track") {
            t.remove("irregularity");
        }
        if let Some(toml::Value::Table(d)) = doc.get_mut("drives") {
            for (_, drive) in d.iter_mut() {
                if let toml::Value::Table(t) = drive {
                    t.remove("vertical");
                }
            }
        }
        text = toml::to_string(&doc).unwrap();
    }
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    scenario::load(PATH, &text, o).unwrap().0
}

fn run(sc: &Scenario) -> RunResult {
    let r = sim::run(sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time);
    assert!(
        r.ledger.balance_rel_error < 1e-4,
        "{}",
        r.ledger.balance_rel_error
    );
    r
}

/// The mean total tractive force after the ramp has met the adhesion limit (t > 14 s).
fn late_mean_force(r: &RunResult) -> f64 {
    let t = r.series.column("t_s").unwrap();
    let f = r.series.column("tractive_force_total_n").unwrap();
    let late: Vec<f64> = (0..t.len())
        .filter(|&i| t[i] > 14.0)
        .map(|i| f[i])
        .collect();
    late.iter().sum::<f64>() / late.len() as f64
}

#[test]
fn on_a_smooth_track_the_controllers_hold_the_adhesion_limit() {
    let sc = load(true, &[]);
    let r = run(&sc);
    // No controller acts before the ramp meets the adhesion limit (after 11 s).
    let first = r
        .transitions
        .iter()
        .filter(|t| t.controller.starts_with("wsc"))
        .map(|t| t.time_s);
    let first = first.fold(f64::INFINITY, f64::min);
    assert!(first > 11.0 && first < 13.0, "{first}");
    let m = locodyn::analysis::metrics::metrics(&sc, &r);
    // docs/validation.md: a_v = 6.91e-2 m/s² for every Table 2 condition on a smooth track.
    assert!(
        (m.average_starting_acceleration_mps2 - 0.0691).abs() < 0.002,
        "{}",
        m.average_starting_acceleration_mps2
    );
    let mean = late_mean_force(&r);
    assert!(mean > 600e3 && mean < 660e3, "{mean}");
}

#[test]
fn on_the_class_5_track_a_stiff_coupling_starts_faster() {
    let a_v = |k_beta: &str| {
        let sc = load(false, &[&format!("parameters.k_beta={k_beta}")]);
        let r = run(&sc);
        assert!(r.ledger.track_input_work_j != 0.0);
        locodyn::analysis::metrics::metrics(&sc, &r).average_starting_acceleration_mps2
    };
    let (soft, stiff) = (a_v("5 MN*m/rad"), a_v("30 MN*m/rad"));
    // docs/validation.md: 2.99e-2 and 6.34e-2 m/s² (seed 1).
    assert!(stiff > soft + 0.01, "{soft} {stiff}");
}

/// The benchmark's method (`benches/starting.rs`): ROS2 with the low-damping γ at one step
/// per controller sample on the smooth track follows the adaptive TR-BDF2 run of the same
/// start, with the soft and the stiff hollow-shaft coupling: a_v within 0.3 %, the mean
/// tractive force after the ramp within 0.5 %, the controllers' cycle frequency within 10 %
/// (a count of slip episodes; over 60 s docs/kernel.md: 2.43 Hz against 2.41 Hz converged),
/// the ledger closed. ROS2 with its usual γ = 1 + 1/√2 damps the stiff drive's modes so much
/// that it loses more than 2 % of the force at K_beta = 30 MN m/rad (docs/kernel.md).
#[test]
fn ros2_low_damping_at_one_step_per_sample_follows_the_adaptive_start() {
    let cycles = |m: &locodyn::analysis::metrics::Metrics| {
        m.controller_cycle_frequency_hz
            .iter()
            .find(|(n, _)| n == "wsc1")
            .and_then(|(_, f)| *f)
            .expect("wsc1 cycles")
    };
    for k_beta in ["5 MN*m/rad", "30 MN*m/rad"] {
        let k = format!("parameters.k_beta={k_beta}");
        let sc_a = load(true, &[&k]);
        let sc_b = load(true, &[&k, "solver.method=\"ros2_low_damping\""]);
        let (a, b) = (run(&sc_a), run(&sc_b));
        let (ma, mb) = (
            locodyn::analysis::metrics::metrics(&sc_a, &a),
            locodyn::analysis::metrics::metrics(&sc_b, &b),
        );
        let (aa, ab) = (
            ma.average_starting_acceleration_mps2,
            mb.average_starting_acceleration_mps2,
        );
        assert!((ab / aa - 1.0).abs() < 3e-3, "{k_beta}: {ab} {aa}");
        let (fa, fb) = (late_mean_force(&a), late_mean_force(&b));
        assert!((fb / fa - 1.0).abs() < 5e-3, "{k_beta}: {fb} {fa}");
        let (ca, cb) = (cycles(&ma), cycles(&mb));
        assert!((cb / ca - 1.0).abs() < 0.1, "{k_beta}: {cb} {ca}");
        if k_beta.starts_with("30") {
            let sc_c = load(true, &[&k, "solver.method=\"ros2\""]);
            let fc = late_mean_force(&run(&sc_c));
            assert!(fc / fa - 1.0 < -0.02, "ros2: {fc} {fa}");
        }
    }
}

/// The modal analysis of the design checks ends on a start whose six identical drives give
/// pairs of nearly equal eigenvalues: with the wagon mass 333.30003 t faer's default blocked
/// QR (above 75 states) never left its aggressive early deflation, and the run's summary hung
/// after the run (analysis::modes takes the unblocked iteration).
#[test]
fn the_design_checks_end_where_the_blocked_qr_did_not() {
    let sc = load(
        true,
        &["vehicles.wagon.mass=\"333.30003 t\"", "stop.time=0.01 s"],
    );
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let s = locodyn::summary::summary(&sc, &r);
    let corrugation = s["design_checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["check"] == "rail_corrugation_risk")
        .unwrap();
    // The drives' 15.6 Hz mode is found (a check without modes would be skipped).
    assert_eq!(corrugation["status"], "warning", "{corrugation}");
}

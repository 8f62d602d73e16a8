//! The adhesion controllers against the combined-correction controller: on SD1 (the adhesion
//! falls from 0.40 to 0.25 between 2 and 4 s) the maximum-adhesion tracker holds the drive at
//! the peak of the low curve, where the combined correction cycles below it; on a wet start
//! at walking pace, where the combined correction's slip threshold is as large as the speed,
//! the tracker delivers far more. The slope seeker reaches the demand once the rail recovers.

mod common;

use locodyn::contact::ContactLaw;
use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim::{self, RunResult};

fn load(text: &str) -> Scenario {
    match scenario::load("a.toml", text, Vec::<Override>::new()) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

fn run(sc: &Scenario) -> RunResult {
    let r = sim::run(sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time, "{:?}", r.stop);
    assert!(
        r.ledger.balance_rel_error < 1e-5,
        "{}",
        r.ledger.balance_rel_error
    );
    r
}

fn mean(r: &RunResult, name: &str, from: f64, to: f64) -> f64 {
    let t = r.series.column("t_s").unwrap();
    let x = r.series.column(name).unwrap();
    let v: Vec<f64> = t
        .iter()
        .zip(x)
        .filter(|(t, _)| (from..to).contains(*t))
        .map(|(_, x)| *x)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// SD1 with its controller section replaced by `controller`.
fn sd1(controller: &str) -> String {
    let text = common::shipped("benchmarks/sd1.toml");
    let (i, j) = (
        text.find("[controllers.wsc]").unwrap(),
        text.find("[solver]").unwrap(),
    );
    format!("{}{controller}\n{}", &text[..i], &text[j..])
}

const TRACKER: &str = r#"[controllers.mat]
type = "max_adhesion"
sample_period = "1 ms"
motor = "motor"
speed_node = "wheel1"
radius = "0.625 m"
initial_slip = "0.1 m/s"
"#;

#[test]
fn on_sd1_the_tracker_holds_the_peak_of_the_low_adhesion() {
    // The shipped SD1 with its combined-correction controller.
    let cc = run(&load(&common::shipped("benchmarks/sd1.toml")));
    let sc = load(&sd1(TRACKER));
    let mat = run(&sc);
    // The peak of the low curve (μ0 = 0.25 of 0.40) at 60 km/h, both wheels, by scanning it.
    let law: &ContactLaw = sc.contact.as_ref().unwrap();
    let peak = (1..400)
        .map(|k| 2.0 * law.longitudinal(105e3, k as f64 * 0.005, 16.6667, 0.25 / 0.40))
        .fold(0.0, f64::max);
    let (f_cc, f_mat) = (
        mean(&cc, "tractive_force_total_n", 2.5, 4.0),
        mean(&mat, "tractive_force_total_n", 2.5, 4.0),
    );
    assert!(f_mat > f_cc, "{f_mat} {f_cc}");
    assert!(f_mat > 0.98 * peak, "{f_mat} against the peak {peak}");
    let v = |r: &RunResult| *r.series.column("v_mps").unwrap().last().unwrap();
    assert!(v(&mat) > v(&cc), "{} {}", v(&mat), v(&cc));
    // After the rail recovers the demand (52 kN) is delivered again.
    assert!((mean(&mat, "tractive_force_total_n", 6.0, 10.0) - 52e3).abs() < 100.0);
}

#[test]
fn on_a_wet_start_the_tracker_delivers_more_than_the_combined_correction() {
    let base = include_str!("data/vcu_start.toml")
        .replace(", slip_limit = \"1.08 km/h\"", "")
        .replace(", slip_limit = \"0.72 km/h\"", "")
        .replace("slip_gain_p = \"2000 N*m*s/m\"\n", "")
        .replace("slip_gain_i = \"20000 N*m/m\"\n", "")
        .replace("time = \"3 s\"", "time = \"6 s\"");
    let per_axle = |kind: &str| {
        let mut s = String::new();
        for k in 1..=2 {
            s += &format!(
                "[controllers.c{k}]\ntype = \"{kind}\"\nsample_period = \"1 ms\"\nmotor = \"ws{k}_motor\"\nspeed_node = \"ws{k}_wheel1\"\nradius = \"0.625 m\"\n\n"
            );
        }
        base.replace("[stop]", &format!("{s}[stop]"))
    };
    let cc = run(&load(&per_axle("combined_correction")));
    let mat = run(&load(&per_axle("max_adhesion")));
    let (f_cc, f_mat) = (
        mean(&cc, "tractive_force_total_n", 1.0, 6.0),
        mean(&mat, "tractive_force_total_n", 1.0, 6.0),
    );
    assert!(f_mat > 1.4 * f_cc, "{f_mat} {f_cc}");
    // The demand follows the vehicle control unit: the tractive force stays below 150 kN.
    assert!(f_mat < 150e3);
}

#[test]
fn the_slope_seeker_runs_sd1_and_reports_its_gradient() {
    let r = run(&load(&sd1(r#"[controllers.ssc]
type = "slope_seeking"
sample_period = "1 ms"
motor = "motor"
speed_node = "wheel1"
radius = "0.625 m"
initial_slip = "0.1 m/s"
test_amplitude = "200 N*m"
test_frequency = "8 Hz"
desired_gradient = "0.02 s/m"
"#)));
    // Through the low-adhesion window it keeps most of the available force; after it, the
    // demand with the test torque's ripple.
    assert!(mean(&r, "tractive_force_total_n", 2.5, 4.0) > 37e3);
    assert!((mean(&r, "tractive_force_total_n", 6.0, 10.0) - 52e3).abs() < 500.0);
    let g = mean(&r, "ssc_gradient_spm", 3.0, 4.0);
    assert!(g.is_finite() && g != 0.0, "{g}");
    let states: Vec<&str> = r.transitions.iter().map(|t| t.to).collect();
    assert!(
        states.contains(&"RISING") || states.contains(&"FALLING"),
        "{states:?}"
    );
}

//! Seed 002's re-adhesion study on scenarios/wu_readhesion.toml: a larger torque reduction
//! slope gives a smaller slip and a better re-adhesion (its Fig. 10a-b); the wheelset's angular
//! and longitudinal accelerations during the low adhesion ring at the drive's rotational and
//! longitudinal natural frequencies, 17 and 24 Hz in the paper (Figs. 10c-d); the ledger closes
//! in every run.

mod common;

use locodyn::analysis::spectrum::{amplitude_spectrum, derivative};
use locodyn::scenario::{self, Override};
use locodyn::sim::{self, RunResult};

fn run(reduction_rate: f64) -> RunResult {
    let text = common::shipped("scenarios/wu_readhesion.toml");
    let o = vec![Override::parse(&format!(
        "controllers.wsc.reduction_rate={reduction_rate} N*m/s"
    ))
    .unwrap()];
    let (sc, _) = scenario::load("wu.toml", &text, o).unwrap();
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time);
    assert!(
        r.ledger.balance_rel_error < 1e-4,
        "{}",
        r.ledger.balance_rel_error
    );
    r
}

fn column<'a>(r: &'a RunResult, name: &str) -> &'a [f64] {
    r.series.column(name).unwrap()
}

fn mean(r: &RunResult, name: &str, from: f64, to: f64) -> f64 {
    let (t, x) = (column(r, "t_s"), column(r, name));
    let v: Vec<f64> = t
        .iter()
        .zip(x)
        .filter(|(t, _)| (from..to).contains(*t))
        .map(|(_, x)| *x)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// The frequency of the strongest spectral line above 8 Hz of the derivative of `signal`
/// over the low-adhesion window.
fn ringing(r: &RunResult, signal: &str) -> f64 {
    let t = column(r, "t_s");
    let d = derivative(t, column(r, signal));
    let s = amplitude_spectrum(t, &d, 1.0, 3.0, 8).unwrap();
    s.peaks(20, 0.001)
        .into_iter()
        .filter(|p| p.frequency_hz > 8.0)
        .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
        .unwrap()
        .frequency_hz
}

#[test]
fn a_steeper_reduction_slips_less_and_readheres() {
    let rates = [2000.0, 5000.0, 10_000.0, 40_000.0];
    let runs: Vec<RunResult> = rates.iter().map(|&r| run(r)).collect();
    let max_slip: Vec<f64> = runs
        .iter()
        .map(|r| {
            column(r, "axle1_slip_velocity_mps")
                .iter()
                .copied()
                .fold(0.0, f64::max)
        })
        .collect();
    for k in 1..rates.len() {
        assert!(max_slip[k] < max_slip[k - 1], "{max_slip:?}");
    }
    // The steep slopes re-adhere after the rail recovers: the demand (73.6 kN) is back.
    for r in &runs[2..] {
        assert!(mean(r, "tractive_force_total_n", 4.5, 6.0) > 0.97 * 73.58e3);
        assert!(mean(r, "axle1_slip_velocity_mps", 4.5, 6.0) < 0.3);
    }
    // The slowest slope loses the wheelset into a long slide (the paper's stick-slip case).
    assert!(max_slip[0] > 5.0, "{}", max_slip[0]);
    assert!(
        mean(&runs[0], "tractive_force_total_n", 1.0, 3.0)
            < mean(&runs[3], "tractive_force_total_n", 1.0, 3.0)
    );
    // Figs. 10c-d: the angular acceleration rings at the rotational frequency (paper 17 Hz),
    // the longitudinal one at the longitudinal frequency (paper 24 Hz), in every run.
    for r in &runs {
        let rot = ringing(r, "wheel1_omega_radps");
        assert!((rot / 17.0 - 1.0).abs() < 0.1, "rotational {rot}");
        let long = ringing(r, "wheelset_speed_mps");
        assert!((long / 24.0 - 1.0).abs() < 0.1, "longitudinal {long}");
    }
}

//! The vertical wheel-track model: its natural frequencies against the closed form of the
//! two-mass system, and a run over an FRA class-5 track whose dynamic wheel load averages to the
//! static one, with the ledger closing through the track's work.

mod common;

use locodyn::analysis::modes::at_initial_steady_state;
use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim;

fn load(text: &str, set: &[&str]) -> Scenario {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    match scenario::load("v.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

/// SD1's open drive with a vertical model on its wheels (seed-001 Table 3 track) and a class-5
/// irregularity over the first 2 km.
fn text() -> String {
    let base = common::shipped("benchmarks/sd1_open.toml");
    base.replace(
        "{ name = \"contact1\", node = \"wheel1\", radius = \"0.625 m\", load = \"105000 N\", leading = true }",
        "{ name = \"contact1\", node = \"wheel1\", radius = \"0.625 m\", load = \"105000 N\", leading = true, side = \"left\" }",
    )
    .replace(
        "{ name = \"contact2\", node = \"wheel2\", radius = \"0.625 m\", load = \"105000 N\", leading = true }",
        "{ name = \"contact2\", node = \"wheel2\", radius = \"0.625 m\", load = \"105000 N\", leading = true, side = \"right\" }",
    )
    .replace(
        "[drives.axle1]",
        "[track]\nirregularity = { class = 5, seed = 7, start = \"-10 m\", length = \"2 km\" }\n\n[drives.axle1]\nvertical = { sprung_mass = \"9000 kg\", unsprung_mass = \"1000 kg\", primary_stiffness = \"1.88 MN/m\", primary_damping = \"30 kN*s/m\", rail_mass = \"150 kg\" }",
    )
}

/// Undamped, the sprung share, wheel and rail masses on k_p, k_H, k_r have the frequencies of
/// K − ω² M with K = [[k_p, −k_p, 0], [−k_p, k_p + k_H, −k_H], [0, −k_H, k_H + k_r]] and
/// M = diag(m_s, m_w, m_r), here from nalgebra's symmetric eigensolver on M^(−1/2) K M^(−1/2).
#[test]
fn vertical_frequencies_are_the_three_mass_closed_form() {
    let sc = load(
        &text(),
        &[
            "drives.axle1.vertical.primary_damping=0",
            "drives.axle1.vertical.rail_damping=0",
            "drives.axle1.vertical.contact_damping=0",
        ],
    );
    let (_system, _y, m) = at_initial_steady_state(&sc).expect("steady");
    let (ms, mw, mr, kp, kh, kr): (f64, f64, f64, f64, f64, f64) =
        (9000.0, 1000.0, 150.0, 1.88e6, 1e9, 5e7);
    let k = nalgebra::Matrix3::new(kp, -kp, 0.0, -kp, kp + kh, -kh, 0.0, -kh, kh + kr);
    let s = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
        1.0 / ms.sqrt(),
        1.0 / mw.sqrt(),
        1.0 / mr.sqrt(),
    ));
    let eig = (s * k * s).symmetric_eigen();
    for w2 in eig.eigenvalues.iter() {
        let e = w2.sqrt() / (2.0 * std::f64::consts::PI);
        let found = m
            .modes
            .iter()
            .filter(|md| md.dominant.iter().any(|d| d.contains("lift")))
            .map(|md| md.undamped_frequency_hz)
            .fold(f64::INFINITY, |best, x| {
                if (x - e).abs() < (best - e).abs() {
                    x
                } else {
                    best
                }
            });
        assert!((found - e).abs() < 1e-6 * e, "{found} Hz vs {e} Hz");
    }
}

#[test]
fn dynamic_load_over_an_irregular_track_closes_the_ledger() {
    let sc = load(&text(), &["stop.time=2 s", "rail.windows=[]"]);
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time);
    let q = r.series.column("contact1_load_n").unwrap();
    let mean = q.iter().sum::<f64>() / q.len() as f64;
    let rms = (q.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / q.len() as f64).sqrt();
    assert!((mean - 105e3).abs() < 0.01 * 105e3, "mean load {mean}");
    assert!(rms > 100.0, "no dynamic load: rms {rms}");
    let l = &r.ledger;
    assert!(l.track_input_work_j.abs() > 0.0 && l.vertical_absorbed_j > 0.0);
    assert!(l.balance_rel_error < 1e-6, "{}", l.balance_rel_error);
}

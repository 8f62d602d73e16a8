//! Seed 000's straight-track start (`scenarios/mueller_straight.toml`): before the watering the
//! two wheelsets follow the demand (75 kN each at 4 s), after it they carry what the paper's
//! Table 2 measured (39 and 40 kN), the run reaches 50 m, and the ledger closes.

use locodyn::scenario::{self, Override};
use locodyn::sim;

#[test]
fn the_straight_track_start_follows_the_paper_s_tables() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/mueller_straight.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let sc = scenario::load(path, &text, Vec::<Override>::new())
        .unwrap()
        .0;
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Distance);
    assert!(
        r.ledger.balance_rel_error < 1e-4,
        "{}",
        r.ledger.balance_rel_error
    );
    let t = r.series.column("t_s").unwrap();
    let mean = |name: &str, a: f64, b: f64| {
        let y = r.series.column(name).unwrap();
        let v: Vec<f64> = (0..t.len())
            .filter(|&i| t[i] >= a && t[i] <= b)
            .map(|i| y[i])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    // Before the watering: the demand's ramp, 2 x 75 kN at 4 s, carried by the dry rail
    // (Table 1: 80 kN per wheelset at small slip).
    let before = mean("tractive_force_total_n", 3.9, 4.15);
    assert!(
        (before - 150e3 * 4.025 / 4.0).abs() < 0.03 * 150e3,
        "{before}"
    );
    assert!(mean("axle1_slip_velocity_mps", 3.9, 4.15) < 0.03);
    // After it: Table 2's 39 and 40 kN within 10 % (docs/validation.md: 37.8 and 42.0 kN).
    let (f1, f2) = (
        mean("axle1_tractive_force_n", 8.0, 18.0),
        mean("axle2_tractive_force_n", 8.0, 18.0),
    );
    assert!((f1 - 39e3).abs() < 0.1 * 39e3, "{f1}");
    assert!((f2 - 40e3).abs() < 0.1 * 40e3, "{f2}");
    // The force drops sharply at the watering.
    let dip = (0..t.len())
        .filter(|&i| t[i] > 4.17 && t[i] < 6.0)
        .map(|i| r.series.column("tractive_force_total_n").unwrap()[i])
        .fold(f64::INFINITY, f64::min);
    assert!(dip < 0.5 * 80e3, "{dip}");
    // 50 m in 18.65 s (documented), within 3 %.
    let ts = *t.last().unwrap();
    assert!((ts - 18.65).abs() < 0.03 * 18.65, "{ts}");
}

/// A drive's own contact law is checked like the scenario's, its errors named by their place.
#[test]
fn a_drive_s_contact_law_is_checked_where_it_stands() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/mueller_straight.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let o = vec![Override::parse("drives.a2.contact.stretch=-2").unwrap()];
    let e = scenario::load(path, &text, o).unwrap_err();
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(
        e[0].message
            .contains("`drives.a2.contact.stretch` must be > 0"),
        "{}",
        e[0].message
    );
    // The drives' laws are theirs: the first wheelset's curve is stretched by 1.2, the second's by 2.
    let sc = scenario::load(path, &text, vec![]).unwrap().0;
    let stretch = |k: usize| match &sc.drives[k].contact {
        Some(locodyn::contact::ContactLaw::Curve(c)) => c.stretch,
        other => panic!("{other:?}"),
    };
    assert_eq!((stretch(0), stretch(1)), (1.2, 2.0));
}

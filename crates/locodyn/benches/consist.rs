//! How a train's cost grows with its length: scenarios/heavy_haul_100.toml (a locomotive
//! starting a bunched train with AAR standard draft gears, 300 s) with 25, 50, 100 and 200
//! wagons, and the same with linear couplers, whose dynamics do not change with the length (the
//! draft gears' slack and gear take-up are events the solver steps through, one per coupler). Each vehicle adds a speed, a stroke and four ledger quadratures; the Jacobian is a
//! chain, solved by sparse LU.
//!
//! Run: `cargo bench -p locodyn --bench consist`. The growth from one length to the next is the
//! result (time per run, and per solver step from the runs' statistics); absolute times depend on
//! the machine.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use locodyn::scenario::{self, Scenario};

const PATH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/heavy_haul_100.toml"
);

/// The scenario with `wagons` wagons; `linear`: linear spring-damper couplers instead of the
/// draft gears (no slack, no gear to take up: the same dynamics whatever the length).
fn train(wagons: usize, linear: bool) -> Scenario {
    let text = std::fs::read_to_string(PATH).expect("scenarios/heavy_haul_100.toml");
    let mut text = text.replace("\"100 * wagon\"", &format!("\"{wagons} * wagon\""));
    if linear {
        text = text.replace(
            "preset = \"aar_standard\"",
            "stiffness = \"80 MN/m\"\ndamping = \"200 kN*s/m\"",
        );
    }
    scenario::load(PATH, &text, vec![]).expect("valid").0
}

fn consist(c: &mut Criterion) {
    for (name, linear) in [("heavy_haul_300s", false), ("linear_couplers_300s", true)] {
        let mut group = c.benchmark_group(name);
        group.sample_size(10);
        for wagons in [25, 50, 100, 200] {
            let sc = train(wagons, linear);
            let steps = locodyn::sim::run(&sc, &mut |_| {})
                .expect("runs")
                .stats
                .steps;
            eprintln!("{name}, {wagons} wagons: {steps} solver steps");
            group.bench_with_input(BenchmarkId::from_parameter(wagons), &sc, |b, sc| {
                b.iter(|| {
                    let r = locodyn::sim::run(sc, &mut |_| {}).expect("runs");
                    assert_eq!(r.stop, locodyn::sim::StopReason::Time);
                    r.stats.steps
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, consist);
criterion_main!(benches);

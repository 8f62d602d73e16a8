//! Which diffsol method fits locodyn's problems: each method on a non-stiff case (the point-mass
//! freight start, throttle and cruise control at 5 Hz, so a restart every 0.2 s), on a stiff one (a
//! traction force lag of 0.1 ms, an eigenvalue of −10⁴ 1/s against train dynamics of minutes,
//! without the controller's restarts), and on SD1 (elastic drive, Polach contact, the
//! combined-correction slip controller at 1 kHz, 10 s; the control issue's speed benchmark).
//!
//! Run: `cargo bench -p locodyn --bench solvers`. The ratios between methods are the result;
//! absolute times depend on the machine.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use locodyn::scenario::{self, Override, Scenario};

fn case(extra: &[&str]) -> Scenario {
    let o = extra.iter().map(|s| Override::parse(s).unwrap()).collect();
    scenario::load(
        "freight_start",
        include_str!("../../../scenarios/freight_start.toml"),
        o,
    )
    .expect("valid")
    .0
}

fn sd1(method: &str) -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../benchmarks/sd1.toml");
    let text = std::fs::read_to_string(path).expect("benchmarks/sd1.toml");
    let o = vec![
        Override::parse(&format!("solver.method={method}")).unwrap(),
        Override::parse("solver.rtol=1e-6").unwrap(),
    ];
    scenario::load(path, &text, o).expect("valid").0
}

fn solvers(c: &mut Criterion) {
    let cases: [(&str, Vec<&str>); 2] = [
        ("freight_start", vec![]),
        (
            "stiff_traction_lag",
            vec![
                "vehicles.loco.traction.response_time=0.1 ms",
                "controllers={}",
                "stop.time=300 s",
            ],
        ),
    ];
    let mut group = c.benchmark_group("solvers");
    group.sample_size(10);
    for (name, extra) in &cases {
        for method in ["esdirk34", "tr_bdf2", "bdf", "tsit45"] {
            let mut set = extra.clone();
            let m = format!("solver.method={method}");
            set.push(&m);
            let sc = case(&set);
            group.bench_with_input(BenchmarkId::new(*name, method), &sc, |b, sc| {
                b.iter(|| {
                    let r = locodyn::sim::run(sc, &mut |_| {}).expect("runs");
                    assert!(!matches!(r.stop, locodyn::sim::StopReason::Failure(_)));
                    r.stats.steps
                })
            });
        }
    }
    for method in ["esdirk34", "tr_bdf2", "bdf", "tsit45"] {
        let sc = sd1(method);
        group.bench_with_input(BenchmarkId::new("sd1_10s_1khz", method), &sc, |b, sc| {
            b.iter(|| {
                let r = locodyn::sim::run(sc, &mut |_| {}).expect("runs");
                assert!(!matches!(r.stop, locodyn::sim::StopReason::Failure(_)));
                r.stats.steps
            })
        });
    }
    group.finish();
}

/// SD1 with fixed steps aligned to its 1 kHz controller (RK4, four right-hand sides a step, and
/// ros2_low_damping, two and two triangular solves), timed as the control issue asks: the
/// simulation loop only (`wall_time_s` of the run: no parsing, no steady-state solve). What the
/// recording costs: ros2_low_damping again with only `v_mps` recorded (the other 34 columns'
/// storage) and with all signals every 10 ms (their evaluation as well). The time of a batch is
/// that of its fastest run: the loop's own cost, without the neighbours' share of the machine.
fn sd1_loop(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../benchmarks/sd1.toml");
    let text = std::fs::read_to_string(path).expect("benchmarks/sd1.toml");
    let mut group = c.benchmark_group("sd1_loop");
    group.sample_size(20);
    let cases = [
        ("rk4_1ms", "rk4", None),
        ("ros2_low_damping_1ms", "ros2_low_damping", None),
        (
            "ros2_low_damping_1ms_recording_v_only",
            "ros2_low_damping",
            Some("output.signals=[\"v_mps\"]"),
        ),
        (
            "ros2_low_damping_1ms_recording_every_10ms",
            "ros2_low_damping",
            Some("output.interval=10 ms"),
        ),
    ];
    for (name, method, extra) in cases {
        let mut o = vec![Override::parse(&format!("solver.method=\"{method}\"")).unwrap()];
        o.extend(extra.map(|e| Override::parse(e).unwrap()));
        let sc = scenario::load(path, &text, o).expect("valid").0;
        group.bench_function(name, |b| {
            // Each batch counts as its fastest run times its size: on the shared machines a
            // neighbour's load moves the mean of a batch by up to 40 %, its minimum by a few.
            b.iter_custom(|iters| {
                let mut fastest = f64::INFINITY;
                for _ in 0..iters {
                    let r = locodyn::sim::run(&sc, &mut |_| {}).expect("runs");
                    assert_eq!(r.stop, locodyn::sim::StopReason::Time);
                    fastest = fastest.min(r.wall_time_s);
                }
                std::time::Duration::from_secs_f64(fastest * iters as f64)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, solvers, sd1_loop);
criterion_main!(benches);

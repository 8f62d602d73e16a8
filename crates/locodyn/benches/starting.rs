//! Seed 002's starting case (`scenarios/wu_starting.toml`: a Co-Co with six elastic drives, 15
//! wagons on draft gears, a combined-correction controller per axle and the vehicle control unit
//! at 1 kHz), timed as the mechatronic-runs issue asks: the simulation loop (`wall_time_s`), and
//! how its cost grows with the wagons and the drives. The FRA class 5 irregularity with its
//! vertical wheel-track models is timed on its own: its 330 Hz contact mode sets the step.
//!
//! The 60 s case runs with the adaptive TR-BDF2 of the shipped scenario (rtol 1e-6) and with
//! the fixed-step Rosenbrock methods at one step per controller sample (1 ms): `ros2` and
//! `ros2_low_damping` (docs/kernel.md gives their accuracy against a converged run: the latter
//! is as accurate as TR-BDF2 at 1e-6, the former damps the drives). The growth with wagons and
//! drives is timed with ros2_low_damping at 1 ms.
//!
//! Run: `cargo bench -p locodyn --bench starting`. Report real-time factors (simulated over
//! wall time), not absolute times: the machines are shared.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use locodyn::scenario::{self, Override, Scenario};

const PATH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/wu_starting.toml"
);

/// The scenario with `drives` of its six axles, `wagons` wagons, with or without the vertical
/// models and the irregularity, run for `seconds`.
fn variant(
    drives: usize,
    wagons: usize,
    vertical: bool,
    seconds: f64,
    solver: &[&str],
) -> Scenario {
    let text = std::fs::read_to_string(PATH).expect("scenarios/wu_starting.toml");
    let mut doc: toml::Table = text.parse().expect("valid TOML");
    let keep = |name: &str, prefix: &str| {
        name.strip_prefix(prefix)
            .and_then(|k| k.parse::<usize>().ok())
            .is_none_or(|k| k <= drives)
    };
    if let Some(toml::Value::Table(d)) = doc.get_mut("drives") {
        d.retain(|name, _| keep(name, "a"));
        if !vertical {
            for (_, drive) in d.iter_mut() {
                if let toml::Value::Table(t) = drive {
                    t.remove("vertical");
                }
            }
        }
    }
    if !vertical {
        if let Some(toml::Value::Table(t)) = doc.get_mut("track") {
            t.remove("irregularity");
        }
    }
    let wheels: Vec<toml::Value> = (1..=drives)
        .map(|k| toml::Value::String(format!("ws{k}_wheel_left")))
        .collect();
    if let Some(toml::Value::Table(c)) = doc.get_mut("controllers") {
        c.retain(|name, _| keep(name, "wsc"));
        for (_, ctl) in c.iter_mut() {
            if let toml::Value::Table(t) = ctl {
                if t.contains_key("reference") {
                    t.insert("reference".into(), toml::Value::Array(wheels.clone()));
                }
                if let Some(toml::Value::Array(axles)) = t.get_mut("axles") {
                    axles.truncate(drives);
                }
            }
        }
    }
    if wagons == 0 {
        if let Some(toml::Value::Table(t)) = doc.get_mut("train") {
            t.remove("coupler");
        }
    }
    let text = toml::to_string(&doc).expect("serialisable");
    let consist = if wagons > 0 {
        format!("train.consist=[\"loco\", \"{wagons} * wagon\"]")
    } else {
        "train.consist=[\"loco\"]".to_string()
    };
    let mut o = vec![
        Override::parse(&consist).unwrap(),
        Override::parse(&format!("stop.time={seconds} s")).unwrap(),
        Override::parse("output.interval=10 ms").unwrap(),
    ];
    o.extend(solver.iter().map(|s| Override::parse(s).unwrap()));
    scenario::load("wu_starting", &text, o).expect("valid").0
}

fn time_loop(c: &mut Criterion, group: &str, cases: Vec<(String, Scenario)>) {
    let mut g = c.benchmark_group(group);
    g.sample_size(10);
    for (name, sc) in &cases {
        g.bench_with_input(BenchmarkId::from_parameter(name), sc, |b, sc| {
            b.iter_custom(|iters| {
                let mut total = std::time::Duration::ZERO;
                for _ in 0..iters {
                    let r = locodyn::sim::run(sc, &mut |_| {}).expect("runs");
                    assert_eq!(r.stop, locodyn::sim::StopReason::Time);
                    total += std::time::Duration::from_secs_f64(r.wall_time_s);
                }
                total
            })
        });
    }
    g.finish();
}

fn starting(c: &mut Criterion) {
    // The case of the issue: all six drives, 15 wagons, 60 s.
    let ros2 = ["solver.method=\"ros2\""];
    let low_damping = ["solver.method=\"ros2_low_damping\""];
    time_loop(
        c,
        "starting_60s",
        vec![
            ("tr_bdf2".into(), variant(6, 15, false, 60.0, &[])),
            ("ros2_1ms".into(), variant(6, 15, false, 60.0, &ros2)),
            (
                "ros2_low_damping_1ms".into(),
                variant(6, 15, false, 60.0, &low_damping),
            ),
        ],
    );
    // Growth with the wagons (six drives) and with the drives (15 wagons), 20 s each.
    let mut cases = Vec::new();
    for w in [0, 5, 15, 30] {
        cases.push((
            format!("6_drives_{w}_wagons"),
            variant(6, w, false, 20.0, &low_damping),
        ));
    }
    for d in [1, 2, 4] {
        cases.push((
            format!("{d}_drives_15_wagons"),
            variant(d, 15, false, 20.0, &low_damping),
        ));
    }
    time_loop(c, "starting_20s_ros2_low_damping_1ms", cases);
    // With the irregularity and the vertical models, 2 s, adaptive (their 330 Hz contact
    // mode would be damped by ROS2 at these steps: the design check fixed_step_damping).
    time_loop(
        c,
        "starting_vertical_2s",
        vec![("6_drives_15_wagons".into(), variant(6, 15, true, 2.0, &[]))],
    );
}

criterion_group!(benches, starting);
criterion_main!(benches);

//! One evaluation of the assembled right-hand side, in f64 (the integrators' stages) and with
//! the dual number of the Jacobians, on SD1 (one drive of five inertias, two Polach contacts)
//! and on seed 002's start on the smooth track (six drives, twelve contacts, 16 vehicles on
//! 15 draft gears): what a step of the fixed-step methods is made of; and compiled
//! (`codegen`) where the models can be traced.
//!
//! Run: `cargo bench -p locodyn --bench rhs`.

use criterion::{criterion_group, criterion_main, Criterion};
use locodyn::codegen::{self, CompiledRhs};
use locodyn::scenario::{self, Scenario};
use locodyn::sim::System;
use num_dual::Dual64;

fn scenario(path: &str, smooth: bool) -> Scenario {
    let text = std::fs::read_to_string(path).expect("the scenario");
    let text = if smooth {
        let mut doc: toml::Table = text.parse().expect("valid TOML");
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
        toml::to_string(&doc).expect("serialisable")
    } else {
        text
    };
    scenario::load(path, &text, Vec::new()).expect("valid").0
}

fn rhs(c: &mut Criterion) {
    let cases = [
        (
            "sd1",
            scenario(
                concat!(env!("CARGO_MANIFEST_DIR"), "/../../benchmarks/sd1.toml"),
                false,
            ),
        ),
        (
            "wu_starting_smooth",
            scenario(
                concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/../../scenarios/wu_starting.toml"
                ),
                true,
            ),
        ),
    ];
    let mut g = c.benchmark_group("rhs");
    for (name, sc) in &cases {
        let system = System::new(sc);
        let inputs = system.default_inputs();
        // A state off the initial one: every node and wheelset slipping a little.
        let y: Vec<f64> = system
            .initial_state(0.0, sc.train.initial_speed_mps.max(1.0))
            .iter()
            .zip(system.nominal())
            .enumerate()
            .map(|(i, (v, n))| v + 0.01 * n * (i as f64).sin())
            .collect();
        let mut dy = vec![0.0; y.len()];
        g.bench_function(format!("{name}_f64"), |b| {
            b.iter(|| {
                system.rhs(0.5, std::hint::black_box(&y), &inputs, &mut dy);
                dy[1]
            })
        });
        let yd: Vec<Dual64> = y
            .iter()
            .enumerate()
            .map(|(i, &v)| Dual64::new(v, if i % 7 == 1 { 1.0 } else { 0.0 }))
            .collect();
        let mut dd = vec![Dual64::from(0.0); y.len()];
        g.bench_function(format!("{name}_dual"), |b| {
            b.iter(|| {
                system.rhs(0.5, std::hint::black_box(&yd), &inputs, &mut dd);
                dd[1]
            })
        });
        // The right-hand side compiled (codegen), where the models let it be traced.
        if let Ok(compiled) = CompiledRhs::new(&system, 0.5, &y, &inputs) {
            let mut p = vec![0.0; codegen::parameter_count(&inputs)];
            codegen::parameters(0.5, &inputs, &mut p);
            g.bench_function(format!("{name}_compiled"), |b| {
                b.iter(|| {
                    assert!(compiled.eval(std::hint::black_box(&y), &p, &mut dy));
                    dy[1]
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, rhs);
criterion_main!(benches);

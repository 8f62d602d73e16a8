//! Creep-force evaluations per second: the hottest path of every drive simulation.
//!
//! Run: `cargo bench -p locodyn --bench contact`. Criterion reports the throughput in
//! elements (evaluations) per second; the target of the contact issue is 20 million Polach
//! evaluations per second on one core, without allocation.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use locodyn::contact::{PatchStiffness, Polach, PolachParameters};
use num_dual::Dual64;
use std::hint::black_box;

fn polach(c: &mut Criterion) {
    let p = Polach {
        params: PolachParameters::DRY,
        patch: PatchStiffness {
            a_m: 6.0e-3,
            b_m: 6.0e-3,
            shear_modulus_pa: 8.0e10,
            c11: 4.12,
            c22: 3.67,
            c23: 1.47,
        },
        regularisation_speed_mps: 0.1,
    };
    const N: usize = 4096;
    // Slip velocities from -2 to 2 m/s and speeds from 0 to 60 m/s, to exercise every branch.
    let inputs: Vec<(f64, f64)> = (0..N)
        .map(|i| {
            let x = i as f64 / N as f64;
            (4.0 * x - 2.0, 60.0 * ((7.0 * x) % 1.0))
        })
        .collect();
    let mut g = c.benchmark_group("polach_longitudinal");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("f64", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for &(w, v) in &inputs {
                sum += p.longitudinal(black_box(105e3), w, v, 1.0);
            }
            sum
        })
    });
    g.bench_function("dual", |b| {
        b.iter(|| {
            let mut sum = Dual64::from(0.0);
            for &(w, v) in &inputs {
                sum += p.longitudinal(
                    Dual64::from(black_box(105e3)),
                    Dual64::new(w, 1.0),
                    Dual64::from(v),
                    1.0,
                );
            }
            sum
        })
    });
    g.finish();
}

criterion_group!(benches, polach);
criterion_main!(benches);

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

#[path = "../tests/sd1_reference/mod.rs"]
mod sd1_reference;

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
/// The stages' right-hand sides are compiled (`solver.compiled`, the default); the
/// `_general_rhs` cases evaluate the general one instead. The same loop written out by hand for SD1 alone ([`by_hand`]) bounds what code generated for
/// the step could give.
fn sd1_loop(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../benchmarks/sd1.toml");
    let text = std::fs::read_to_string(path).expect("benchmarks/sd1.toml");
    let mut group = c.benchmark_group("sd1_loop");
    group.sample_size(20);
    let cases = [
        ("rk4_1ms", "rk4", None),
        ("rk4_1ms_general_rhs", "rk4", Some("solver.compiled=false")),
        ("ros2_low_damping_1ms", "ros2_low_damping", None),
        (
            "ros2_low_damping_1ms_general_rhs",
            "ros2_low_damping",
            Some("solver.compiled=false"),
        ),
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
        if extra.is_none() {
            // The hand-written loop is the same computation: the same final speed.
            let general = locodyn::sim::run(&sc, &mut |_| {})
                .expect("runs")
                .final_state[1];
            let mut row = Vec::new();
            let hand = by_hand::run(method, &mut row).0;
            assert!(
                (hand - general).abs() < 1e-9 * general,
                "{method}: by hand {hand} m/s, locodyn {general} m/s"
            );
            group.bench_function(format!("by_hand_{name}"), |b| {
                b.iter_custom(|iters| {
                    let mut fastest = f64::INFINITY;
                    for _ in 0..iters {
                        let started = std::time::Instant::now();
                        let mut recorded = Vec::new();
                        std::hint::black_box(by_hand::run(method, &mut recorded));
                        fastest = fastest.min(started.elapsed().as_secs_f64());
                    }
                    std::time::Duration::from_secs_f64(fastest * iters as f64)
                })
            });
        }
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

/// SD1's loop written out by hand over the reference equations (tests/sd1_reference): the
/// controller sampled every 1 ms, one rk4 or ros2_low_damping step a sample with the held
/// torque, the ledger's four powers integrated beside the states, and 36 values a sample
/// recorded as locodyn records its 36 columns (one buffer allocated for the run). ros2 takes a
/// dense LU of I − γ h J, J renewed every 10 ms and at the rail's breakpoints like locodyn's. It
/// is no model of locodyn's (one drive's shape, fixed sizes): it is the bound of what generated
/// code could give, measured beside the general loop (docs/performance.md).
mod by_hand {
    use super::sd1_reference::{self as sd1, jacobian, rhs, Controller, Outputs, N};

    const COLUMNS: usize = 36;

    /// The ledger's powers at a stage: motor, couplings' damping, contact, resistance [W].
    fn powers(y: &[f64; N], tm: f64, out: &Outputs) -> [f64; 4] {
        let mut damping = 0.0;
        for k in 0..4 {
            damping += sd1::C[k] * (y[5 + k] - y[6 + k]).powi(2);
        }
        let slips = out.slips_mps;
        [
            y[5] * sd1::I_GEAR * tm,
            damping,
            out.forces_n[0] * slips[0] + out.forces_n[1] * slips[1],
            sd1::F_RES * y[11],
        ]
    }

    /// One sample's row, the columns of locodyn's recording of benchmarks/sd1.toml in its order.
    fn record(
        to: &mut Vec<f64>,
        t: f64,
        y: &[f64; N],
        dy: &[f64; N],
        out: &Outputs,
        tm: f64,
        state: sd1::State,
    ) {
        let (v, slips) = (y[11], out.slips_mps);
        let total = out.forces_n[0] + out.forces_n[1];
        let state = match state {
            sd1::State::Normal => 0.0,
            sd1::State::Reduce => 1.0,
            sd1::State::Hold => 2.0,
            sd1::State::Recover(i) => 3.0 + i as f64,
        };
        let row: [f64; COLUMNS] = [
            t,
            y[10],
            v,
            dy[11],
            0.0,
            0.0,
            total,
            sd1::F_RES,
            0.0,
            0.0,
            1.0,
            y[5],
            y[6],
            y[7],
            y[8],
            y[9],
            out.torques_nm[0],
            out.torques_nm[1],
            out.torques_nm[2],
            out.torques_nm[3],
            out.forces_n[0],
            slips[0],
            out.forces_n[1],
            slips[1],
            tm,
            tm,
            y[5] * sd1::I_GEAR,
            tm,
            y[5] * sd1::I_GEAR * tm,
            total,
            0.5 * (slips[0] + slips[1]),
            2.0 * sd1::Q,
            0.5 * (slips[0] + slips[1]) / v,
            total / (2.0 * sd1::Q),
            tm,
            state,
        ];
        to.extend_from_slice(&row);
    }

    /// The dense LU of a in place (no pivoting: I − γ h J is dominated by its diagonal here).
    fn factor(a: &mut [[f64; N]; N]) {
        for k in 0..N {
            let (upper, lower) = a.split_at_mut(k + 1);
            let pivot_row = &upper[k];
            for row in lower.iter_mut().filter(|row| row[k] != 0.0) {
                let l = row[k] / pivot_row[k];
                row[k] = l;
                for (e, u) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                    *e -= l * u;
                }
            }
        }
    }

    fn solve(lu: &[[f64; N]; N], b: &mut [f64; N]) {
        for i in 0..N {
            for j in 0..i {
                b[i] -= lu[i][j] * b[j];
            }
        }
        for i in (0..N).rev() {
            for j in i + 1..N {
                b[i] -= lu[i][j] * b[j];
            }
            b[i] /= lu[i][i];
        }
    }

    /// 10 s of SD1 (r_d = 10 000 N m/s) with `method`, recorded into `recorded`: the final
    /// speed [m/s] and the ledger's motor work, damping, contact and resistance energies [J].
    pub fn run(method: &str, recorded: &mut Vec<f64>) -> (f64, [f64; 4]) {
        let h = sd1::TS;
        let steps = 10_000;
        let rosenbrock = method == "ros2_low_damping";
        let gamma = 1.0 - std::f64::consts::FRAC_1_SQRT_2;
        recorded.reserve((steps + 1) * COLUMNS);
        let mut y = sd1::initial_state();
        let mut ledger = [0.0; 4];
        let mut controller = Controller::new(10_000.0);
        let mut lu = [[0.0; N]; N];
        let mut renew_at = 0;
        for n in 0..steps {
            let t = n as f64 * h;
            let tm = controller.sample(t, y[5] * sd1::R, y[11]);
            let mut k1 = [0.0; N];
            let out = rhs(t, &y, tm, &mut k1);
            record(recorded, t, &y, &k1, &out, tm, controller.state);
            let p1 = powers(&y, tm, &out);
            if rosenbrock {
                if n >= renew_at || [2000, 2050, 4000, 4050].contains(&n) {
                    let j = jacobian(t, &y, 1e-7);
                    for (i, row) in lu.iter_mut().enumerate() {
                        for (c, e) in row.iter_mut().enumerate() {
                            *e = f64::from(u8::from(i == c)) - gamma * h * j[i][c];
                        }
                    }
                    factor(&mut lu);
                    renew_at = n + 10;
                }
                solve(&lu, &mut k1);
                let mut stage = y;
                for i in 0..N {
                    stage[i] += h * k1[i];
                }
                let mut k2 = [0.0; N];
                let out2 = rhs(t + h, &stage, tm, &mut k2);
                let p2 = powers(&stage, tm, &out2);
                for i in 0..N {
                    k2[i] -= 2.0 * k1[i];
                }
                solve(&lu, &mut k2);
                for i in 0..N {
                    y[i] += h * (1.5 * k1[i] + 0.5 * k2[i]);
                }
                for i in 0..4 {
                    ledger[i] += h * (1.5 * p1[i] + 0.5 * (p2[i] - 2.0 * p1[i]));
                }
            } else {
                let (mut k2, mut k3, mut k4) = ([0.0; N], [0.0; N], [0.0; N]);
                let mut stage = y;
                for i in 0..N {
                    stage[i] = y[i] + 0.5 * h * k1[i];
                }
                let p2 = powers(&stage, tm, &rhs(t + 0.5 * h, &stage, tm, &mut k2));
                for i in 0..N {
                    stage[i] = y[i] + 0.5 * h * k2[i];
                }
                let p3 = powers(&stage, tm, &rhs(t + 0.5 * h, &stage, tm, &mut k3));
                for i in 0..N {
                    stage[i] = y[i] + h * k3[i];
                }
                let p4 = powers(&stage, tm, &rhs(t + h, &stage, tm, &mut k4));
                for i in 0..N {
                    y[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
                }
                for i in 0..4 {
                    ledger[i] += h / 6.0 * (p1[i] + 2.0 * (p2[i] + p3[i]) + p4[i]);
                }
            }
        }
        (y[11], ledger)
    }
}

criterion_group!(benches, solvers, sd1_loop);
criterion_main!(benches);

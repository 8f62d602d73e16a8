//! The compiled right-hand side against the general one: bit for bit where its guards hold.

use locodyn::codegen::compile::compile;
use locodyn::codegen::trace::{trace, TraceError};
use locodyn::codegen::{self, CodegenError, CompiledRhs, CompiledSignals};
use locodyn::real::Real;
use locodyn::sim::system::System;

fn system(file: &str) -> System {
    let path = format!("{}/../../{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let (sc, _) = locodyn::scenario::load(file, &text, Vec::new()).unwrap();
    System::new(&sc)
}

/// SD1's right-hand side traced once at t = 0.5 s, evaluated at 400 points: times across the
/// adhesion drop and its ramps (2.0-2.05 s, 4.0-4.05 s), states perturbed by up to 0.6 % and
/// torque commands from zero to twice the scenario's. Every derivative must be the general
/// right-hand side's to the bit: the tape does the same operations in the same order.
#[test]
fn sd1_compiled_right_hand_side_is_the_general_one_to_the_bit() {
    for file in ["benchmarks/sd1.toml", "benchmarks/sd1_open.toml"] {
        let sys = system(file);
        let y0 = sys.initial_state(0.0, 16.0);
        let mut inputs = sys.default_inputs();
        let rhs = CompiledRhs::new(&sys, 0.5, &y0, &inputs).unwrap();
        let torque0 = inputs.motor_torque_nm[0];
        let n = y0.len();
        let (mut general, mut compiled) = (vec![0.0; n], vec![0.0; n]);
        let mut p = vec![0.0; codegen::parameter_count(&inputs)];
        for k in 0..400 {
            let t = [
                0.0, 1.99, 2.0, 2.01, 2.03, 2.05, 3.0, 4.0, 4.02, 4.05, 4.06, 9.9,
            ][k % 12]
                + 1e-4 * (k / 12) as f64;
            let y: Vec<f64> = y0
                .iter()
                .enumerate()
                .map(|(i, v)| v * (1.0 + 1e-3 * (((k * 31 + i * 7) % 13) as f64 - 6.0)))
                .collect();
            inputs.motor_torque_nm[0] = torque0 * (k % 21) as f64 / 10.0;
            sys.rhs(t, &y, &inputs, &mut general);
            codegen::parameters(t, &inputs, &mut p);
            assert!(
                rhs.eval(&y, &p, &mut compiled),
                "{file}: a guard failed at t = {t}"
            );
            for i in 0..n {
                assert_eq!(
                    general[i].to_bits(),
                    compiled[i].to_bits(),
                    "{file}: derivative {} ({}) at t = {t}: {} against {}",
                    i,
                    sys.state_names()[i],
                    general[i],
                    compiled[i]
                );
            }
        }
    }
}

/// SD1's recorded signals with their derivative, traced once, against the general ones at
/// the same 400 points: every value to the bit.
#[test]
fn sd1_compiled_signals_are_the_general_ones_to_the_bit() {
    let sys = system("benchmarks/sd1.toml");
    let y0 = sys.initial_state(0.0, 16.0);
    let mut inputs = sys.default_inputs();
    let code = CompiledSignals::new(&sys, 0.5, &y0, &inputs).unwrap();
    let torque0 = inputs.motor_torque_nm[0];
    let (n, nb) = (y0.len(), sys.signal_count());
    let mut buffers = sys.signal_buffers();
    let (mut general, mut compiled) = (vec![0.0; nb], vec![0.0; nb]);
    let mut dy = vec![0.0; n];
    let mut p = vec![0.0; codegen::parameter_count(&inputs)];
    let names = sys.signal_names();
    for k in 0..400 {
        let t = [0.0, 2.0, 2.02, 3.0, 4.03, 7.5][k % 6] + 1e-4 * (k / 6) as f64;
        let y: Vec<f64> = y0
            .iter()
            .enumerate()
            .map(|(i, v)| v * (1.0 + 1e-3 * (((k * 17 + i * 5) % 11) as f64 - 5.0)))
            .collect();
        inputs.motor_torque_nm[0] = torque0 * (k % 13) as f64 / 6.0;
        sys.signals(t, &y, &inputs, &mut general, &mut buffers);
        codegen::parameters(t, &inputs, &mut p);
        assert!(
            code.eval(&y, &p, &mut dy, &mut compiled),
            "a guard failed at t = {t}"
        );
        for i in 0..nb {
            assert_eq!(
                general[i].to_bits(),
                compiled[i].to_bits(),
                "{} at t = {t}: {} against {}",
                names[i],
                general[i],
                compiled[i]
            );
        }
        for (i, (a, b)) in buffers.derivative.iter().zip(&dy).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "f[{i}]");
        }
    }
}

/// A function that reads a traced value out as f64 cannot be traced: the error names the
/// place.
#[test]
fn a_value_read_out_as_f64_refuses_the_trace() {
    let r = trace(&[2.0], &[], [1, 0], |x, _, y, _| {
        y[0] = x[0] * x[0].re();
    });
    match r {
        Err(TraceError::Leak(at)) => assert!(at.contains("tests/codegen.rs"), "{at}"),
        other => panic!("a leak must refuse the trace: {other:?}"),
    }
}

/// A branch becomes a guard: the code is valid where the branch is taken as traced and says
/// so; a choice by `select` holds on both sides.
#[test]
fn branches_are_guards_and_selects_hold_on_both_sides() {
    let tape = trace(&[1.5], &[0.25], [2, 0], |x, p, y, _| {
        y[0] = if x[0].is_gt(p[0]) { x[0] - p[0] } else { p[0] };
        y[1] = locodyn::real::max(x[0] * 2.0, p[0]).atan() + (x[0] * 3.0).powi(3);
    })
    .unwrap();
    assert_eq!(tape.guards.len(), 1);
    let code = compile(&tape).unwrap();
    let mut out = [0.0; 2];
    for x in [1.5, 0.3, 7.0, 0.26] {
        assert!(code.eval(&[x], &[0.25], &mut out, &mut []));
        assert_eq!(out[0].to_bits(), (x - 0.25).to_bits());
        let second = (x * 2.0f64).max(0.25).atan() + (x * 3.0).powi(3);
        assert_eq!(out[1].to_bits(), second.to_bits());
    }
    for x in [0.25, 0.1, -3.0, f64::NAN] {
        assert!(!code.eval(&[x], &[0.25], &mut out, &mut []), "x = {x}");
    }
    assert!(code.eval(&[0.01], &[-1.0], &mut out, &mut []));
    assert_eq!(
        out[1].to_bits(),
        (0.02f64.atan() + 0.03f64.powi(3)).to_bits()
    );
}

/// Every elementary operation rounds as f64 does.
#[test]
fn the_elementary_operations_round_as_f64() {
    fn f<S: Real>(x: S, p: S) -> [S; 8] {
        [
            (x * x).tanh() + x.exp() * 2.0 - (x + 1.0).ln(),
            x.atan() / x.sqrt() + (x * 3.0).logistic(),
            (x - p).abs() * x.sin() - x.cos() / p,
            -(x / (p + 0.5)) + x.powi(2) - x.powi(-3) + x.powi(5),
            S::select(locodyn::real::Cmp::Lt, x, p, x * 2.0, p * 3.0),
            locodyn::real::min(x, p) - locodyn::real::max(x * p, p),
            S::from(4.0) / x,
            x,
        ]
    }
    let tape = trace(&[0.7], &[1.3], [8, 0], |x, p, y, _| {
        y.copy_from_slice(&f(x[0], p[0]))
    })
    .unwrap();
    let code = compile(&tape).unwrap();
    let mut out = [0.0; 8];
    for x in [0.7, 0.01, 1.3, 2.9, 1e-5, 33.0] {
        for p in [1.3, 0.2, 40.0] {
            assert!(code.eval(&[x], &[p], &mut out, &mut []));
            let expected = f(x, p);
            for (k, (a, b)) in out.iter().zip(expected).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "output {k} at x = {x}, p = {p}");
            }
        }
    }
}

/// A scenario whose models read values out (the V/f-controlled induction motor takes the
/// time as a value for its voltage and frequency) is refused, not compiled wrong.
#[test]
fn a_model_that_leaks_is_refused() {
    let sys = system("scenarios/eu11_straight.toml");
    let y = sys.initial_state(0.0, 10.0);
    let err = CompiledRhs::new(&sys, 0.0, &y, &sys.default_inputs()).unwrap_err();
    assert!(
        matches!(err, CodegenError::Trace(TraceError::Leak(_))),
        "{err}"
    );
}

fn run(file: &str, set: &[&str]) -> locodyn::sim::RunResult {
    let path = format!("{}/../../{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let o = set
        .iter()
        .map(|s| locodyn::scenario::Override::parse(s).unwrap())
        .collect();
    let (sc, _) = locodyn::scenario::load(&path, &text, o).unwrap();
    locodyn::sim::run(&sc, &mut |_| {}).unwrap()
}

/// SD1 with its controller, by both fixed-step methods: the run with the compiled
/// right-hand side is the run without it, every recorded value to the bit, the same
/// controller transitions, and the compiled code did every evaluation of the steps' stages.
#[test]
fn sd1_runs_the_same_to_the_bit_with_the_compiled_right_hand_side() {
    for method in ["rk4", "ros2_low_damping"] {
        let m = format!("solver.method = \"{method}\"");
        let compiled = run("benchmarks/sd1.toml", &[&m]);
        let general = run("benchmarks/sd1.toml", &[&m, "solver.compiled = false"]);
        assert_eq!(general.stats.compiled_evaluations, 0);
        // rk4: three stages a step by the compiled code, the first from the recording's
        // evaluation; ros2: one.
        let stages = if method == "rk4" { 3 } else { 1 };
        assert!(
            compiled.stats.compiled_evaluations >= stages * compiled.stats.steps as u64,
            "{method}: {} compiled evaluations in {} steps",
            compiled.stats.compiled_evaluations,
            compiled.stats.steps
        );
        assert_eq!(compiled.transitions, general.transitions, "{method}");
        assert!(
            compiled.transitions.len() > 10,
            "{method}: the controller acts"
        );
        assert_eq!(compiled.series.len(), general.series.len());
        for i in 0..compiled.series.names.len() {
            let (a, b) = (compiled.series.column_at(i), general.series.column_at(i));
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "{method}: {} at sample {k}: {x} against {y}",
                    compiled.series.names[i]
                );
            }
        }
        for (x, y) in compiled.final_state.iter().zip(&general.final_state) {
            assert_eq!(x.to_bits(), y.to_bits(), "{method}: final state");
        }
    }
}

/// A run that leaves the traced branches: SD1 with a throttle schedule that steps at 3 s,
/// whose recorded throttle the signals' trace (taken at t = 0) guards on t < 3 s. After the
/// step the compiled signals fail their guards and the recorder goes on with the general
/// ones; the run is the same to the bit as without compiled code.
#[test]
fn a_run_that_leaves_the_traced_branches_is_the_same_to_the_bit() {
    let throttle = "driver.throttle = [{ at = \"0 s\", value = 1.0 }, { at = \"3 s\", value = 1.0 }, { at = \"3 s\", value = 0.5 }]";
    let m = "solver.method = \"rk4\"";
    let compiled = run("benchmarks/sd1.toml", &[m, throttle]);
    let general = run(
        "benchmarks/sd1.toml",
        &[m, throttle, "solver.compiled = false"],
    );
    let u = compiled.series.column("throttle").unwrap();
    assert_eq!((u[0], u[u.len() - 1]), (1.0, 0.5));
    assert_eq!(compiled.transitions, general.transitions);
    for i in 0..compiled.series.names.len() {
        let (a, b) = (compiled.series.column_at(i), general.series.column_at(i));
        assert!(
            a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
            "{}",
            compiled.series.names[i]
        );
    }
}

/// A panic inside a traced function leaves no recording behind: the next trace on the same
/// thread works.
#[test]
fn a_panic_while_tracing_leaves_the_next_trace_working() {
    let caught = std::panic::catch_unwind(|| {
        let _ = trace(&[1.0], &[], [1, 0], |_, _, _, _| panic!("a model fails"));
    });
    assert!(caught.is_err());
    let tape = trace(&[1.0], &[], [1, 0], |x, _, y, _| y[0] = x[0] * 2.0).unwrap();
    assert_eq!(tape.ops.len(), 2);
}

//! SD1 cross-check: an independent implementation of ../shared/benchmarks/single-drive.md,
//! written from the specification alone (absolute angles, the printed contact formula, fixed-
//! step RK4 at 10 µs inside each 1 ms controller sample, its own controller), against locodyn's
//! scenario files benchmarks/sd1*.toml run by the library. The benchmark's tolerances: final
//! speed within 0.2 %, mean tractive force over 4.5-10 s within 1 %, the same slip episodes, and
//! for r_d = 2000, 5000, 40 000 the same REDUCE entries to within one.

use locodyn::scenario;
use locodyn::sim;

mod sd1_reference;
use sd1_reference::{force, jacobian, rhs, steady_slip, Controller, N, R, TS};

struct Metrics {
    final_speed: f64,
    mean_force: f64,
    episodes: Vec<f64>,
    reduce_entries: usize,
}

fn reference(rd: f64, controlled: bool, t_end: f64) -> Metrics {
    let mut y = sd1_reference::initial_state();
    let dt: f64 = 1e-5;
    let sub = (TS / dt).round() as usize;
    let mut controller = Controller::new(rd);
    let mut tcmd = controller.torque_command_nm;
    let (mut sum_f, mut count_f) = (0.0, 0usize);
    let steps = (t_end / TS).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * TS;
        let mu = sd1_reference::mu0(t);
        let f_now = force(y[8] * R - y[11], y[11], mu) + force(y[9] * R - y[11], y[11], mu);
        if (4.5 - 1e-9..=10.0 + 1e-9).contains(&t) {
            sum_f += f_now;
            count_f += 1;
        }
        if controlled {
            tcmd = controller.sample(t, y[5] * R, y[11]);
        }
        if k == steps {
            break;
        }
        // RK4 over the sample with the held torque.
        for j in 0..sub {
            let tt = t + j as f64 * dt;
            let (mut k1, mut k2, mut k3, mut k4) = ([0.0; N], [0.0; N], [0.0; N], [0.0; N]);
            rhs(tt, &y, tcmd, &mut k1);
            let mut tmp = y;
            for i in 0..N {
                tmp[i] = y[i] + 0.5 * dt * k1[i];
            }
            rhs(tt + 0.5 * dt, &tmp, tcmd, &mut k2);
            for i in 0..N {
                tmp[i] = y[i] + 0.5 * dt * k2[i];
            }
            rhs(tt + 0.5 * dt, &tmp, tcmd, &mut k3);
            for i in 0..N {
                tmp[i] = y[i] + dt * k3[i];
            }
            rhs(tt + dt, &tmp, tcmd, &mut k4);
            for i in 0..N {
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    Metrics {
        final_speed: y[11],
        mean_force: sum_f / count_f.max(1) as f64,
        episodes: controller.episodes,
        reduce_entries: controller.reduce_entries,
    }
}

/// The benchmark file run by locodyn, with the overrides `set` (a solver method).
fn locodyn_run(file: &str, set: &[&str]) -> (sim::RunResult, Metrics) {
    let path = format!(
        "{}/../../benchmarks/{file}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let o = set
        .iter()
        .map(|s| scenario::Override::parse(s).unwrap())
        .collect();
    let (sc, _) = scenario::load(&path, &text, o).unwrap();
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let t = r.series.column("t_s").unwrap();
    let f1 = r.series.column("contact1_force_n").unwrap();
    let f2 = r.series.column("contact2_force_n").unwrap();
    let (mut s, mut n) = (0.0, 0usize);
    for i in 0..t.len() {
        if (4.5 - 1e-9..=10.0 + 1e-9).contains(&t[i]) {
            s += f1[i] + f2[i];
            n += 1;
        }
    }
    let episodes = r
        .transitions
        .iter()
        .filter(|x| x.from == "NORMAL" && x.to == "REDUCE")
        .map(|x| x.time_s)
        .collect();
    let reduce_entries = r.transitions.iter().filter(|x| x.to == "REDUCE").count();
    let m = Metrics {
        final_speed: r.final_state[1],
        mean_force: s / n.max(1) as f64,
        episodes,
        reduce_entries,
    };
    (r, m)
}

fn compare(file: &str, rd: f64, reduce_tolerance: Option<usize>, set: &[&str]) {
    let want = reference(rd, true, 10.0);
    let (_, got) = locodyn_run(file, set);
    // Printed for docs/validation.md: `cargo test --test sd1_crosscheck -- --nocapture`.
    eprintln!(
        "{file} {set:?}: final speed {:.6} / {:.6} m/s, mean force {:.1} / {:.1} N, episodes {:?} / {:?}, REDUCE entries {} / {} (locodyn / reference)",
        got.final_speed, want.final_speed, got.mean_force, want.mean_force, got.episodes, want.episodes, got.reduce_entries, want.reduce_entries
    );
    let dv = (got.final_speed - want.final_speed).abs() / want.final_speed;
    assert!(
        dv < 2e-3,
        "{file}: final speed {} vs {}",
        got.final_speed,
        want.final_speed
    );
    let df = (got.mean_force - want.mean_force).abs() / want.mean_force;
    assert!(
        df < 1e-2,
        "{file}: mean force {} vs {}",
        got.mean_force,
        want.mean_force
    );
    assert_eq!(
        got.episodes.len(),
        want.episodes.len(),
        "{file}: episodes {:?} vs {:?}",
        got.episodes,
        want.episodes
    );
    for (a, b) in got.episodes.iter().zip(&want.episodes) {
        assert!((a - b).abs() < 1.5e-3, "{file}: episode at {a} vs {b}");
    }
    if let Some(tol) = reduce_tolerance {
        let d = got.reduce_entries.abs_diff(want.reduce_entries);
        assert!(
            d <= tol,
            "{file}: REDUCE entries {} vs {}",
            got.reduce_entries,
            want.reduce_entries
        );
    }
}

#[test]
fn sd1_open_agrees_with_the_independent_implementation() {
    let want = reference(0.0, false, 3.0);
    let (_, got) = locodyn_run("sd1_open", &[]);
    assert!(
        (got.final_speed - want.final_speed).abs() < 1e-5 * want.final_speed,
        "{} vs {}",
        got.final_speed,
        want.final_speed
    );
}

#[test]
fn sd1_rd2000_agrees() {
    compare("sd1_rd2000", 2000.0, Some(1), &[]);
}

#[test]
fn sd1_rd5000_agrees() {
    compare("sd1_rd5000", 5000.0, Some(1), &[]);
}

#[test]
fn sd1_agrees() {
    // r_d = 10 000: the acceleration estimate grazes a_t, REDUCE entries may differ by a few.
    compare("sd1", 10_000.0, None, &[]);
}

#[test]
fn sd1_rd40000_agrees() {
    compare("sd1_rd40000", 40_000.0, Some(1), &[]);
}

/// The fixed-step methods of the speed benchmark (`sd1_loop`: one step per controller sample)
/// meet the same criteria as the adaptive runs on every controlled SD1 file.
#[test]
fn sd1_with_fixed_steps_agrees() {
    for method in [
        "solver.method=\"rk4\"",
        "solver.method=\"ros2_low_damping\"",
    ] {
        compare("sd1_rd2000", 2000.0, Some(1), &[method]);
        compare("sd1_rd5000", 5000.0, Some(1), &[method]);
        compare("sd1", 10_000.0, None, &[method]);
        compare("sd1_rd40000", 40_000.0, Some(1), &[method]);
    }
}

/// The modal answer of SD1 from a Jacobian assembled by hand from the benchmark's equations
/// (absolute angles; dF/dw and dF/dv of the printed contact formula by central differences),
/// against `locodyn modes` on benchmarks/sd1_open.toml.
#[test]
fn sd1_modes_agree_with_a_hand_assembled_linearisation() {
    let v0 = 50.0 / 3.0;
    let mut y = [0.0; N];
    y[5..10].fill((v0 + steady_slip(v0)) / R);
    y[11] = v0;
    let full = jacobian(0.0, &y, 1e-7);
    // Without x (state 10), on which nothing depends: φ1..φ5, ω1..ω5, v.
    let keep = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 11];
    let a = nalgebra::DMatrix::<f64>::from_fn(11, 11, |i, j| full[keep[i]][keep[j]]);
    let mut want: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 1e-6)
        .map(|l| (l.im / (2.0 * std::f64::consts::PI), -l.re / l.norm()))
        .collect();
    want.sort_by(|x, y| x.0.total_cmp(&y.0));
    let path = format!(
        "{}/../../benchmarks/sd1_open.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let (sc, _) = scenario::load(&path, &std::fs::read_to_string(&path).unwrap(), vec![]).unwrap();
    let (_, _, got) = locodyn::analysis::modes::at_initial_steady_state(&sc).unwrap();
    assert_eq!(got.modes.len(), want.len());
    for (g, (f, z)) in got.modes.iter().zip(&want) {
        assert!(
            (g.frequency_hz - f).abs() < 1e-6 * f,
            "{} vs {f}",
            g.frequency_hz
        );
        assert!(
            (g.damping_ratio - z).abs() < 1e-6,
            "{} vs {z}",
            g.damping_ratio
        );
    }
}

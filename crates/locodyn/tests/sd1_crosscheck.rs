//! SD1 cross-check: an independent implementation of ../shared/benchmarks/single-drive.md,
//! written from the specification alone (absolute angles, the printed contact formula, fixed-
//! step RK4 at 10 µs inside each 1 ms controller sample, its own controller), against locodyn's
//! scenario files benchmarks/sd1*.toml run by the library. The benchmark's tolerances: final
//! speed within 0.2 %, mean tractive force over 4.5-10 s within 1 %, the same slip episodes, and
//! for r_d = 2000, 5000, 40 000 the same REDUCE entries to within one.

use locodyn::scenario;
use locodyn::sim;

const J: [f64; 5] = [240.0, 40.0, 40.0, 110.0, 110.0];
const K: [f64; 4] = [5.0e6, 2.0e7, 5.0e6, 8.0e6];
const C: [f64; 4] = [2.0e3, 5.0e2, 2.0e3, 2.0e2];
const I_GEAR: f64 = 3.65;
const M: f64 = 150_000.0;
const F_RES: f64 = 52_000.0;
const R: f64 = 0.625;
const Q: f64 = 105_000.0;
const A_SEMI: f64 = 6.0e-3;
const G: f64 = 8.0e10;
const C11: f64 = 4.12;

fn mu0(t: f64) -> f64 {
    if t < 2.0 {
        0.40
    } else if t < 2.05 {
        0.40 - 0.15 * (t - 2.0) / 0.05
    } else if t < 4.0 {
        0.25
    } else if t < 4.05 {
        0.25 + 0.15 * (t - 4.0) / 0.05
    } else {
        0.40
    }
}

/// The SD1 contact force of one wheel, as printed in the benchmark.
fn force(w: f64, v: f64, mu_0: f64) -> f64 {
    let s = w / v;
    let mu = mu_0 * (0.6 * (-0.6 * w.abs()).exp() + 0.4);
    let eps = G * std::f64::consts::PI * A_SEMI * A_SEMI * C11 * s.abs() / (4.0 * Q * mu);
    s.signum()
        * (2.0 * Q * mu / std::f64::consts::PI)
        * (eps / (1.0 + eps * eps) + (0.4 * eps).atan())
}

/// The steady slip velocity at v0: the smaller root of 2 F = F_res, by bisection on the rising
/// branch.
fn steady_slip(v0: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 0.01f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if 2.0 * force(mid * v0, v0, 0.4) < F_RES {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi) * v0
}

/// State: φ1..φ5, ω1..ω5, x, v.
fn rhs(t: f64, y: &[f64; 12], tm: f64, dy: &mut [f64; 12]) {
    let (phi, om) = (&y[0..5], &y[5..10]);
    let v = y[11];
    let mm: Vec<f64> = (0..4)
        .map(|k| K[k] * (phi[k] - phi[k + 1]) + C[k] * (om[k] - om[k + 1]))
        .collect();
    let f4 = force(om[3] * R - v, v, mu0(t));
    let f5 = force(om[4] * R - v, v, mu0(t));
    dy[..5].copy_from_slice(om);
    dy[5] = (I_GEAR * tm - mm[0]) / J[0];
    dy[6] = (mm[0] - mm[1]) / J[1];
    dy[7] = (mm[1] - mm[2]) / J[2];
    dy[8] = (mm[2] - mm[3] - R * f4) / J[3];
    dy[9] = (mm[3] - R * f5) / J[4];
    dy[10] = v;
    dy[11] = (f4 + f5 - F_RES) / M;
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum St {
    Normal,
    Reduce,
    Hold,
    Rec(usize),
}

struct Metrics {
    final_speed: f64,
    mean_force: f64,
    episodes: Vec<f64>,
    reduce_entries: usize,
}

fn reference(rd: f64, controlled: bool, t_end: f64) -> Metrics {
    let t_dem = R * F_RES / I_GEAR;
    let v0 = 50.0 / 3.0;
    let om0 = (v0 + steady_slip(v0)) / R;
    let mut y = [0.0; 12];
    let twists = [
        R * F_RES / K[0],
        R * F_RES / K[1],
        R * F_RES / K[2],
        R * F_RES / 2.0 / K[3],
    ];
    y[4] = 0.0;
    y[3] = twists[3];
    y[2] = y[3] + twists[2];
    y[1] = y[2] + twists[1];
    y[0] = y[1] + twists[0];
    for k in 0..5 {
        y[5 + k] = om0;
    }
    y[11] = v0;
    let (ts, dt): (f64, f64) = (1e-3, 1e-5);
    let sub = (ts / dt).round() as usize;
    let (mut st, mut tcmd, mut tref, mut a, mut u_prev, mut n) =
        (St::Normal, t_dem, t_dem, 0.0, None, 0u64);
    let targets = [0.80, 0.95, 1.0];
    let rates = [3000.0, 1500.0, 600.0];
    let mut episodes = Vec::new();
    let mut reduce_entries = 0;
    let (mut sum_f, mut count_f) = (0.0, 0usize);
    let steps = (t_end / ts).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * ts;
        let f_now = force(y[8] * R - y[11], y[11], mu0(t)) + force(y[9] * R - y[11], y[11], mu0(t));
        if (4.5 - 1e-9..=10.0 + 1e-9).contains(&t) {
            sum_f += f_now;
            count_f += 1;
        }
        if controlled {
            let u = y[5] * R;
            let up = u_prev.unwrap_or(u);
            a += ts / (0.01 + ts) * ((u - up) / ts - a);
            u_prev = Some(u);
            let det = a > 0.5 || u - y[11] > 1.0;
            let enter = |s: &mut St, to: St, tcmd: f64, tref: f64| {
                // Enter a recovery stage, skipping the reached ones.
                let mut to = to;
                loop {
                    match to {
                        St::Rec(i) if tcmd >= targets[i] * tref => {
                            to = if i < 2 { St::Rec(i + 1) } else { St::Normal };
                        }
                        _ => break,
                    }
                }
                *s = to;
            };
            match st {
                St::Normal => {
                    if det {
                        tref = tcmd;
                        st = St::Reduce;
                        episodes.push(t);
                        reduce_entries += 1;
                        tcmd = (tcmd - rd * ts).max(0.0);
                    } else {
                        tcmd = t_dem;
                    }
                }
                St::Reduce => {
                    if det {
                        tcmd = (tcmd - rd * ts).max(0.0);
                    } else {
                        st = St::Hold;
                        n = 1;
                    }
                }
                St::Hold => {
                    if det {
                        st = St::Reduce;
                        reduce_entries += 1;
                        tcmd = (tcmd - rd * ts).max(0.0);
                    } else {
                        n += 1;
                        if n >= 100 {
                            enter(&mut st, St::Rec(0), tcmd, tref);
                        }
                    }
                }
                St::Rec(i) => {
                    if det {
                        st = St::Reduce;
                        reduce_entries += 1;
                        tcmd = (tcmd - rd * ts).max(0.0);
                    } else {
                        tcmd = (tcmd + rates[i] * ts).min(targets[i] * tref);
                        if tcmd >= targets[i] * tref {
                            let next = if i < 2 { St::Rec(i + 1) } else { St::Normal };
                            enter(&mut st, next, tcmd, tref);
                        }
                    }
                }
            }
            if st == St::Normal {
                tcmd = t_dem;
            }
        }
        if k == steps {
            break;
        }
        // RK4 over the sample with the held torque.
        for j in 0..sub {
            let tt = t + j as f64 * dt;
            let (mut k1, mut k2, mut k3, mut k4) = ([0.0; 12], [0.0; 12], [0.0; 12], [0.0; 12]);
            rhs(tt, &y, tcmd, &mut k1);
            let mut tmp = y;
            for i in 0..12 {
                tmp[i] = y[i] + 0.5 * dt * k1[i];
            }
            rhs(tt + 0.5 * dt, &tmp, tcmd, &mut k2);
            for i in 0..12 {
                tmp[i] = y[i] + 0.5 * dt * k2[i];
            }
            rhs(tt + 0.5 * dt, &tmp, tcmd, &mut k3);
            for i in 0..12 {
                tmp[i] = y[i] + dt * k3[i];
            }
            rhs(tt + dt, &tmp, tcmd, &mut k4);
            for i in 0..12 {
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    Metrics {
        final_speed: y[11],
        mean_force: sum_f / count_f.max(1) as f64,
        episodes,
        reduce_entries,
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
    let w0 = steady_slip(v0);
    let h = 1e-7;
    let dfdw = (force(w0 + h, v0, 0.4) - force(w0 - h, v0, 0.4)) / (2.0 * h);
    let dfdv_at_w = (force(w0, v0 + h, 0.4) - force(w0, v0 - h, 0.4)) / (2.0 * h);
    // F(w(ω, v), v) with w = ω r − v: ∂F/∂ω = r dF/dw, ∂F/∂v = −dF/dw + ∂F/∂v|_w.
    let (fo, fv) = (R * dfdw, -dfdw + dfdv_at_w);
    // States: φ1..φ5 (0..5), ω1..ω5 (5..10), v (10).
    let mut a = nalgebra::DMatrix::<f64>::zeros(11, 11);
    for k in 0..5 {
        a[(k, 5 + k)] = 1.0;
    }
    for k in 0..4 {
        // M_k = K (φk − φk+1) + C (ωk − ωk+1) acts −M_k on node k and +M_k on node k+1.
        for (node, sign) in [(k, -1.0), (k + 1, 1.0)] {
            a[(5 + node, k)] += sign * K[k] / J[node];
            a[(5 + node, k + 1)] -= sign * K[k] / J[node];
            a[(5 + node, 5 + k)] += sign * C[k] / J[node];
            a[(5 + node, 5 + k + 1)] -= sign * C[k] / J[node];
        }
    }
    for wheel in [3, 4] {
        a[(5 + wheel, 5 + wheel)] -= R * fo / J[wheel];
        a[(5 + wheel, 10)] -= R * fv / J[wheel];
        a[(10, 5 + wheel)] += fo / M;
        a[(10, 10)] += fv / M;
    }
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

//! Trains of coupled vehicles: the closed-form oscillation of two masses on a linear coupler,
//! slack run-in, the hysteresis loop of a draft gear, distributed power, per-position changes,
//! and the ledger of a 100-wagon train.

mod common;

use locodyn::coupler::Coupler;
use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim::{self, RunResult};

fn load(text: &str, set: &[&str]) -> Scenario {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    match scenario::load("c.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

fn run(sc: &Scenario) -> RunResult {
    let r = sim::run(sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time, "{:?}", r.stop);
    r
}

/// The text of the shipped scenario `scenarios/<name>.toml`.
fn shipped(name: &str) -> String {
    common::shipped(&format!("scenarios/{name}.toml"))
}

fn column<'a>(r: &'a RunResult, name: &str) -> &'a [f64] {
    r.series.column(name).unwrap_or_else(|| panic!("no {name}"))
}

/// A constant force F on the first of two masses joined by a spring k, from rest:
/// s(t) = s_eq (1 − cos ω t), s_eq = F m₂/(k (m₁ + m₂)), ω² = k (m₁ + m₂)/(m₁ m₂); the coupler
/// takes up ½ k s² of the work.
#[test]
fn two_masses_on_a_linear_coupler_oscillate_in_closed_form() {
    let text = r#"
[vehicles.a]
mass = "80 t"
length = "20 m"
resistance = { model = "none" }
traction = { max_force = "100 kN" }
[vehicles.b]
mass = "50 t"
length = "15 m"
resistance = { model = "none" }
[couplers.spring]
stiffness = "2 MN/m"
[train]
consist = ["a", "b"]
coupler = "spring"
[solver]
method = "esdirk34"
rtol = 1e-10
atol = 1e-12
[stop]
time = "10 s"
[output]
interval = "10 ms"
"#;
    let r = run(&load(text, &[]));
    let (m1, m2, k, f): (f64, f64, f64, f64) = (80e3, 50e3, 2e6, 100e3);
    let s_eq = f * m2 / (k * (m1 + m2));
    let w = (k * (m1 + m2) / (m1 * m2)).sqrt();
    let (t, s, force) = (
        column(&r, "t_s"),
        column(&r, "coupler1_stroke_m"),
        column(&r, "coupler1_force_n"),
    );
    let mut worst = 0.0f64;
    for i in 0..t.len() {
        let exact = s_eq * (1.0 - (w * t[i]).cos());
        worst = worst.max((s[i] - exact).abs());
        assert!((force[i] - k * s[i]).abs() < 1e-6 * f);
    }
    // The recorded samples come from the solver's dense output, whose interpolation error
    // (third order between steps) dominates the integration error at rtol 1e-10.
    assert!(worst < 1e-5 * s_eq, "stroke error {worst} of {s_eq}");
    let s_end = *s.last().unwrap();
    let l = &r.ledger;
    assert!((l.coupler_work_j - 0.5 * k * s_end * s_end).abs() < 1e-6 * l.traction_work_j);
    assert!(l.balance_rel_error < 1e-8, "{}", l.balance_rel_error);
}

const LONG: &str = r#"
[vehicles.loco]
mass = "120 t"
length = "20 m"
resistance = { model = "none" }
traction = { max_force = "300 kN", power = "5 MW", response_time = "2 s" }
[vehicles.wagon]
mass = "80 t"
length = "15 m"
resistance = { model = "strahl", f0 = "1.4 permille", f2 = "3.9 permille" }
[couplers.std]
preset = "aar_standard"
[train]
consist = ["loco", "20 * wagon"]
coupler = "std"
[stop]
time = "40 s"
[output]
interval = "10 ms"
"#;

/// A train bunched up at rest (every coupler at the buff end of its slack) starts: the slack
/// runs out from the front, so each coupler takes up load later than the one ahead of it.
#[test]
fn slack_runs_in_from_the_front() {
    let r = run(&load(LONG, &["train.initial_slack=bunched"]));
    let t = column(&r, "t_s");
    let mut first = Vec::new();
    for j in 1..=20 {
        let f = column(&r, &format!("coupler{j}_force_n"));
        let k = f
            .iter()
            .position(|&v| v > 20e3)
            .expect("coupler never loaded");
        first.push(t[k]);
    }
    for w in first.windows(2) {
        assert!(w[1] > w[0], "take-up times not rising: {first:?}");
    }
    assert!(
        r.ledger.balance_rel_error < 1e-5,
        "{}",
        r.ledger.balance_rel_error
    );
}

/// The loop of a draft gear: over a cycle of stroke 0 → A → 0 at rates far above the switch
/// speed, the work into the MT-2-like gear is the area between its loading and unloading
/// curves, ½ (f_l(A') − f_u(A')) A' for its linear envelopes (A' = A − slack).
#[test]
fn hysteresis_loop_area_is_the_dissipated_energy() {
    let c = Coupler::preset("mt2").unwrap();
    let amplitude = 0.07;
    let period = 1.0;
    let n = 200_000;
    let dt = period / n as f64;
    let mut work = 0.0;
    for i in 0..n {
        let t = (i as f64 + 0.5) * dt;
        let phase = std::f64::consts::PI * t / period;
        let x = amplitude * phase.sin().powi(2);
        let rate = amplitude * std::f64::consts::PI / period * (2.0 * phase).sin();
        work += c.force(x, rate) * rate * dt;
    }
    let a = amplitude - c.slack_m;
    let area = 0.5 * (c.loading.force(a) - c.unloading.force(a)) * a;
    // The blend takes the loop's corners over |ẋ| < a few e_v: 0.5 % of the area.
    assert!((work - area).abs() < 5e-3 * area, "{work} vs {area}");
}

/// LONG on linear couplers (50 MN/m, 5 MN s/m), with a constant 150 kN a locomotive and 1 kN of
/// resistance a wagon: the forces of a steady acceleration in closed form.
fn linear_train() -> String {
    LONG.replace(
        "preset = \"aar_standard\"",
        "stiffness = \"50 MN/m\"\ndamping = \"5 MN*s/m\"",
    )
    .replace(
        "max_force = \"300 kN\", power = \"5 MW\", response_time = \"2 s\"",
        "max_force = \"150 kN\"",
    )
    .replace(
        "resistance = { model = \"strahl\", f0 = \"1.4 permille\", f2 = \"3.9 permille\" }",
        "resistance = { model = \"davis\", a = \"1 kN\" }",
    )
}

/// Distributed power: in steady acceleration the coupler forces follow from each vehicle's
/// share, F_j = Σ_{i ≤ j} (F_T,i − m_i a − R_i). With half the power at the rear the force in
/// the middle of the train falls to about zero and the front coupler carries half.
#[test]
fn distributed_power_splits_the_in_train_forces() {
    let base = linear_train();
    // 60 s: the slowest mode of the chain (about 1.8 rad/s, damping ratio 0.09) has died away.
    let front = run(&load(
        &base.replace(
            "[\"loco\", \"20 * wagon\"]",
            "[\"2 * loco\", \"20 * wagon\"]",
        ),
        &["stop.time=60 s"],
    ));
    let dp = run(&load(
        &base.replace(
            "[\"loco\", \"20 * wagon\"]",
            "[\"loco\", \"20 * wagon\", \"loco\"]",
        ),
        &["stop.time=60 s"],
    ));
    let (m_loco, m_wagon, f_t, r_wagon) = (120e3, 80e3, 150e3, 1e3);
    let at_end = |r: &RunResult, name: &str| *column(r, name).last().unwrap();
    // Front power: couplers 1 (loco-loco) .. 21; DP: couplers 1 .. 21 with a loco at each end.
    let a_front = at_end(&front, "a_mps2");
    let a_dp = at_end(&dp, "a_mps2");
    let total_mass = 2.0 * m_loco + 20.0 * m_wagon;
    let a_exact = (2.0 * f_t - 20.0 * r_wagon) / total_mass;
    assert!(
        (a_front - a_exact).abs() < 1e-3 * a_exact,
        "{a_front} vs {a_exact}"
    );
    assert!(
        (a_dp - a_exact).abs() < 1e-3 * a_exact,
        "{a_dp} vs {a_exact}"
    );
    for j in 1..=21usize {
        // Vehicles ahead of coupler j and their share.
        let ahead_front = |j: usize| -> f64 {
            (1..=j)
                .map(|i| {
                    if i <= 2 {
                        f_t - m_loco * a_exact
                    } else {
                        -m_wagon * a_exact - r_wagon
                    }
                })
                .sum()
        };
        let ahead_dp = |j: usize| -> f64 {
            (1..=j)
                .map(|i| {
                    if i == 1 {
                        f_t - m_loco * a_exact
                    } else {
                        -m_wagon * a_exact - r_wagon
                    }
                })
                .sum()
        };
        let f1 = at_end(&front, &format!("coupler{j}_force_n"));
        let f2 = at_end(&dp, &format!("coupler{j}_force_n"));
        assert!(
            (f1 - ahead_front(j)).abs() < 5e-3 * f_t,
            "front power, coupler {j}: {f1} vs {}",
            ahead_front(j)
        );
        assert!(
            (f2 - ahead_dp(j)).abs() < 5e-3 * f_t,
            "distributed, coupler {j}: {f2} vs {}",
            ahead_dp(j)
        );
    }
    let max_front = (1..=21)
        .map(|j| at_end(&front, &format!("coupler{j}_force_n")))
        .fold(0.0, f64::max);
    let max_dp = (1..=21)
        .map(|j| at_end(&dp, &format!("coupler{j}_force_n")).abs())
        .fold(0.0, f64::max);
    assert!(max_dp < 0.55 * max_front, "{max_dp} vs {max_front}");
}

/// The couplers of a steady start (`System::balanced_strokes`) carry the forces of a steady
/// acceleration, F_j = Σ_{i ≤ j} (F_T,i − m_i a − R_i) with a = (Σ F_T − Σ R)/Σ m, with the
/// power at the front and distributed, on linear couplers (stroke F/k at rest) that start
/// with forces of their own, in draft and in buff.
#[test]
fn balanced_strokes_carry_the_forces_of_a_steady_acceleration() {
    let base = linear_train();
    let (m_loco, m_wagon, f_t, r_wagon, k) = (120e3, 80e3, 150e3, 1e3, 50e6);
    let a_exact = (2.0 * f_t - 20.0 * r_wagon) / (2.0 * m_loco + 20.0 * m_wagon);
    for (consist, locos) in [
        ("[\"2 * loco\", \"20 * wagon\"]", [1, 2]),
        ("[\"loco\", \"20 * wagon\", \"loco\"]", [1, 22]),
    ] {
        let sc = load(
            &base.replace("[\"loco\", \"20 * wagon\"]", consist),
            &["train.initial_speed=10 m/s"],
        );
        let system = sim::System::new(&sc);
        let mut y = system.initial_state(0.0, 10.0);
        let stroke = |j: usize| {
            let name = format!("coupler{j}_stroke_m");
            system
                .state_names()
                .iter()
                .position(|n| *n == name)
                .unwrap()
        };
        // Couplers that carry forces of their own to begin with, draft and buff in turn.
        for j in 1..=21usize {
            y[stroke(j)] = if j % 2 == 0 { 2e-3 } else { -1e-3 };
        }
        let a = system
            .balanced_strokes(0.0, &mut y, &system.default_inputs())
            .expect("a train on couplers");
        assert!((a / a_exact - 1.0).abs() < 1e-12, "{a} against {a_exact}");
        let mut carried = 0.0;
        for j in 1..=21usize {
            carried += if locos.contains(&j) {
                f_t - m_loco * a_exact
            } else {
                -m_wagon * a_exact - r_wagon
            };
            let x = y[stroke(j)];
            assert!(
                (k * x - carried).abs() < 1e-6 * f_t,
                "{consist}, coupler {j}: {} against {carried} N",
                k * x
            );
        }
    }
}

/// Per-position changes: a type and a coupler swapped in at given positions.
#[test]
fn positions_change_vehicles_and_couplers() {
    let text = LONG.replace(
        "coupler = \"std\"",
        "coupler = \"std\"\npositions = [{ at = \"3-5\", vehicle = \"empty\" }, { at = 7, coupler = \"soft\" }]",
    ) + "\n[vehicles.empty]\nmass = \"22 t\"\nlength = \"15 m\"\nresistance = { model = \"none\" }\n[couplers.soft]\nstiffness = \"5 MN/m\"\n";
    let sc = load(&text, &[]);
    let masses: Vec<f64> = sc.train.vehicles.iter().map(|v| v.mass_kg).collect();
    assert_eq!(&masses[..6], &[120e3, 80e3, 22e3, 22e3, 22e3, 80e3]);
    assert_eq!(sc.train.couplers[6], Coupler::linear(5e6, 0.0));
    assert_eq!(
        sc.train.couplers[5],
        Coupler::preset("aar_standard").unwrap()
    );
    let e = match scenario::load("c.toml", &text.replace("at = 7", "at = 40"), vec![]) {
        Ok(_) => panic!("accepted"),
        Err(e) => format!("{e:?}"),
    };
    assert!(e.contains("coupler position from 1 to 20"), "{e}");
}

/// 1 + 100: the ledger closes below 1e-4 with hysteresis in every coupler.
#[test]
fn hundred_wagon_ledger_closes() {
    let text = LONG
        .replace("20 * wagon", "100 * wagon")
        .replace("max_force = \"300 kN\"", "max_force = \"450 kN\"");
    let r = run(&load(&text, &["stop.time=120 s", "output.interval=0.5 s"]));
    let l = &r.ledger;
    assert!(l.balance_rel_error < 1e-4, "{}", l.balance_rel_error);
    assert!(l.coupler_work_j > 0.0);
    assert!(l.gravity_consistency_j.abs() < 1e-6 * l.traction_work_j);
}

/// A steady start of the longest train (a locomotive and 999 wagons, 2000 unknowns) takes
/// sparse steps: rolling down 6 permille it finds its balancing speed (with dense steps the
/// solve took 48 s). Seed 002's start with 999 wagons (2124 unknowns, past the dense steps'
/// limit) is not steady, and says so at once.
/// `text` (heavy_haul_100) with a locomotive and `wagons` wagons, started steadily and recorded
/// every 0.5 s, with the overrides `set` besides.
fn steady_start(text: &str, wagons: usize, set: &[&str]) -> RunResult {
    let consist = format!("train.consist=[\"loco\", \"{wagons} * wagon\"]");
    let mut all = vec![
        consist.as_str(),
        "solver.initialisation=\"steady\"",
        "output.interval=\"0.5 s\"",
    ];
    all.extend_from_slice(set);
    run(&load(text, &all))
}

/// heavy_haul_100 at full throttle from a bunched train: the draft gears start in their slack,
/// where no Gauss-Newton step can take them out, and before the couplers were placed at the
/// strokes their vehicles need the solve failed from any speed. The balancing speed against an
/// independent computation, the rigid train's 7.2 MW / v = Σ R(v) with the TB/T 1407
/// resistances of the scenario's header by bisection: 99.09 km/h with 99 wagons (200
/// unknowns, dense steps), 98.63 km/h with 100 (202, sparse) and 46.47 km/h with 400 (802,
/// sparse). The first coupler then
/// carries the wagons' resistance, and the train holds its speed. A train across a change of
/// gradient, which found no steady state either (99 wagons dense, 100 sparse), finds one.
#[test]
fn a_steady_start_at_full_throttle_pulls_through_the_draft_gears() {
    let heavy_haul = shipped("heavy_haul_100");
    let g = 9.81;
    // R [N] of the TB/T 1407 law w0 = a + b V + c V² [N/kN], V in km/h.
    let specific = |m_kg: f64, (a, b, c): (f64, f64, f64), v: f64| {
        let kmh = 3.6 * v;
        (a + b * kmh + c * kmh * kmh) / 1000.0 * m_kg * g
    };
    let wagons_resistance =
        |wagons: f64, v: f64| specific(wagons * 100e3, (0.92, 0.0048, 0.000125), v);
    for (wagons, sparse) in [(99, false), (100, true), (400, true)] {
        let (mut lo, mut hi) = (1.0, 33.0);
        for _ in 0..100 {
            let v = 0.5 * (lo + hi);
            let resistance =
                specific(150e3, (1.48, 0.0018, 0.000304), v) + wagons_resistance(wagons as f64, v);
            if (570e3f64).min(7.2e6 / v) > resistance {
                lo = v;
            } else {
                hi = v;
            }
        }
        let want = 0.5 * (lo + hi);
        let r = steady_start(
            &heavy_haul,
            wagons,
            &[
                "driver.throttle=[{ at = \"0 s\", value = 1.0 }]",
                "train.initial_speed=\"20 km/h\"",
                "stop.time=\"1 s\"",
            ],
        );
        let v = column(&r, "v_mps");
        assert!(
            (v[0] / want - 1.0).abs() < 1e-6,
            "{wagons} wagons ({}): {} against {want} m/s",
            if sparse { "sparse" } else { "dense" },
            v[0]
        );
        assert!((v.last().unwrap() / v[0] - 1.0).abs() < 1e-7, "{v:?}");
        let first = column(&r, "coupler1_force_n")[0];
        let behind = wagons_resistance(wagons as f64, want);
        assert!(
            (first / behind - 1.0).abs() < 1e-6,
            "{first} against {behind} N"
        );
    }
    // A train across a change of gradient, coasting: the front 0.5 km of its 1.2 km on −6 ‰
    // pulls the rest, through couplers that carry different forces along it. Its state at
    // t = 0 is steady (it then gathers speed as more of it runs downhill, about 1e-3 m/s³).
    for wagons in [99, 100] {
        let r = steady_start(
            &heavy_haul,
            wagons,
            &[
                "track.gradients=[{ from = \"-0.5 km\", value = \"-6 permille\" }]",
                "train.initial_speed=\"60 km/h\"",
                "stop.time=\"0.5 s\"",
            ],
        );
        let v = column(&r, "v_mps");
        assert!(
            v[0] > 20.0 && (v[1] - v[0]).abs() < 1e-3,
            "{wagons} wagons: {v:?}"
        );
    }
}

#[test]
fn a_steady_start_of_999_wagons_takes_sparse_steps() {
    let heavy_haul = shipped("heavy_haul_100");
    let sc = load(
        &heavy_haul,
        &[
            "train.consist=[\"loco\", \"999 * wagon\"]",
            "solver.initialisation=\"steady\"",
            "train.initial_speed=\"60 km/h\"",
            "track.gradients=[{ from = \"-30 km\", value = \"-6 permille\" }]",
            "stop.time=\"0.1 s\"",
        ],
    );
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let v_kmh = 3.6 * r.final_state[1];
    assert!((v_kmh - 183.1).abs() < 0.1, "{v_kmh} km/h");
    assert!(
        r.ledger.balance_rel_error < 1e-9,
        "{}",
        r.ledger.balance_rel_error
    );

    let start = shipped("wu_starting");
    let sc = load(
        &start,
        &[
            "train.consist=[\"loco\", \"999 * wagon\"]",
            "solver.initialisation=\"steady\"",
            "stop.time=\"0.1 s\"",
        ],
    );
    let e = sim::run(&sc, &mut |_| {}).expect_err("not steady");
    assert!(
        e.0.starts_with("steady-state initialisation: the steady-state solve did not converge"),
        "{}",
        e.0
    );
}

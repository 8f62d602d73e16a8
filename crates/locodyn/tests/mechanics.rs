//! Drive networks: closed-form frequencies, energy conservation, the exact Jacobian against
//! finite differences, and SD1's steady state and modal structure.

mod common;

use locodyn::analysis::modes::{self, at_initial_steady_state};
use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim::{self, System};

fn load(text: &str, set: &[&str]) -> Scenario {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    match scenario::load("m.toml", text, o) {
        Ok((s, _)) => s,
        Err(e) => panic!("{e:?}"),
    }
}

fn sd1_open() -> Scenario {
    let text = common::shipped("benchmarks/sd1_open.toml");
    load(&text, &[])
}

const CHAIN: &str = r#"
[vehicles.v]
mass = "10 t"
length = "10 m"
[train]
consist = ["v"]
initial_speed = "10 m/s"
[drives.d]
nodes = [
  { name = "a", inertia = "10 kg*m^2" },
  { name = "b", inertia = "30 kg*m^2" },
  { name = "c", inertia = "20 kg*m^2" },
]
springs = [
  { name = "ab", from = "a", to = "b", stiffness = "1e5 N*m/rad" },
  { name = "bc", from = "b", to = "c", stiffness = "3e5 N*m/rad" },
]
motors = [{ name = "m", node = "a", torque = "200 N*m" }]
[solver]
rtol = 1e-11
atol = 1e-13
[stop]
time = "20 s"
"#;

fn free_chain_modes(text: &str) -> modes::Modes {
    let sc = load(text, &[]);
    let system = System::new(&sc);
    let y = system.initial_state(0.0, 10.0);
    modes::modes(&system, &y, &system.default_inputs())
}

#[test]
fn two_inertia_chain_frequency_is_the_closed_form() {
    let text = CHAIN
        .replace("  { name = \"c\", inertia = \"20 kg*m^2\" },\n", "")
        .replace(
            "  { name = \"bc\", from = \"b\", to = \"c\", stiffness = \"3e5 N*m/rad\" },\n",
            "",
        );
    let m = free_chain_modes(&text);
    assert_eq!(m.modes.len(), 1, "{m:?}");
    let w = (1e5f64 * (1.0 / 10.0 + 1.0 / 30.0)).sqrt();
    assert!((m.modes[0].frequency_hz - w / (2.0 * std::f64::consts::PI)).abs() < 1e-9 * w);
    assert!(m.modes[0].damping_ratio.abs() < 1e-12);
    assert!(
        m.real_modes.is_empty(),
        "the rigid rotation is neutral: {:?}",
        m.real_modes
    );
}

#[test]
fn three_inertia_chain_frequencies_are_the_roots_of_the_characteristic_polynomial() {
    let m = free_chain_modes(CHAIN);
    assert_eq!(m.modes.len(), 2);
    let (j1, j2, j3, k1, k2): (f64, f64, f64, f64, f64) = (10.0, 30.0, 20.0, 1e5, 3e5);
    // ω⁴ − ω² (k1/J1 + k1/J2 + k2/J2 + k2/J3) + k1 k2 (J1 + J2 + J3)/(J1 J2 J3) = 0
    let b = k1 / j1 + k1 / j2 + k2 / j2 + k2 / j3;
    let c = k1 * k2 * (j1 + j2 + j3) / (j1 * j2 * j3);
    let d = (b * b - 4.0 * c).sqrt();
    let w = [((b - d) / 2.0).sqrt(), ((b + d) / 2.0).sqrt()];
    for (mode, w) in m.modes.iter().zip(w) {
        let f = w / (2.0 * std::f64::consts::PI);
        assert!(
            (mode.frequency_hz - f).abs() < 1e-9 * f,
            "{} vs {f}",
            mode.frequency_hz
        );
    }
}

/// No damping, no contact: the motor's work goes into kinetic and elastic energy, to the
/// integration tolerance, over about 150 periods of the faster mode (29 Hz).
#[test]
fn an_undamped_network_conserves_energy() {
    let sc = load(
        CHAIN,
        &["stop.time=5 s", "solver.rtol=1e-10", "solver.atol=1e-12"],
    );
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let l = &r.ledger;
    assert!(l.motor_work_j > 0.0 && l.elastic_energy_change_j.abs() > 0.0);
    assert_eq!(l.damper_dissipation_j, 0.0);
    assert!(l.balance_rel_error < 1e-8, "{l:?}");
}

/// A backlash and a piecewise-linear spring in the same chain: the energy balance still closes
/// (their elastic energy is the integral of their characteristic), and in the backlash gap the
/// spring carries no torque.
#[test]
fn backlash_and_curve_springs_conserve_energy() {
    let text = CHAIN
        .replace(
            "{ name = \"ab\", from = \"a\", to = \"b\", stiffness = \"1e5 N*m/rad\" }",
            "{ name = \"ab\", from = \"a\", to = \"b\", stiffness = \"1e5 N*m/rad\", backlash = \"2 mrad\" }",
        )
        .replace(
            "{ name = \"bc\", from = \"b\", to = \"c\", stiffness = \"3e5 N*m/rad\" }",
            "{ name = \"bc\", from = \"b\", to = \"c\", curve = [[\"-10 mrad\", \"-6000 N*m\"], [\"0 rad\", \"0 N*m\"], [\"1 mrad\", \"300 N*m\"], [\"10 mrad\", \"6000 N*m\"]] }",
        );
    assert!(text.contains("backlash") && text.contains("curve"));
    let sc = load(
        &text,
        &["stop.time=5 s", "solver.rtol=1e-10", "solver.atol=1e-12"],
    );
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let l = &r.ledger;
    assert!(l.balance_rel_error < 1e-7, "{l:?}");
    let twist = r
        .final_state
        .iter()
        .zip(&r.state_names)
        .find(|(_, n)| n.as_str() == "ab_twist_rad")
        .map(|(v, _)| *v)
        .unwrap();
    let torque = *r.series.column("ab_torque_nm").unwrap().last().unwrap();
    if twist.abs() < 1e-3 {
        assert_eq!(torque, 0.0);
    } else {
        assert!((torque - 1e5 * (twist - 1e-3 * twist.signum())).abs() < 1e-6 * torque.abs());
    }
    // The backlash opens and closes during the run: some samples in the gap, some out.
    let t_ab = r.series.column("ab_torque_nm").unwrap();
    assert!(t_ab.contains(&0.0) && t_ab.iter().any(|&t| t != 0.0));
}

/// The dual-number Jacobian against central differences of the full SD1 model.
#[test]
fn linearisation_matches_finite_differences() {
    let sc = sd1_open();
    let (system, y, _) = at_initial_steady_state(&sc).unwrap();
    let keep = modes::dynamic_states(&system);
    let jac = modes::jacobian(&system, &y, &system.default_inputs(), &keep);
    let n = system.len();
    let mut fp = vec![0.0; n];
    let mut fm = vec![0.0; n];
    for (col, &j) in keep.iter().enumerate() {
        let h = 1e-6 * y[j].abs().max(1e-4);
        let (mut yp, mut ym) = (y.clone(), y.clone());
        yp[j] += h;
        ym[j] -= h;
        system.rhs(0.0, &yp, &system.default_inputs(), &mut fp);
        system.rhs(0.0, &ym, &system.default_inputs(), &mut fm);
        for (row, &i) in keep.iter().enumerate() {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let ex = jac[(row, col)];
            assert!(
                (fd - ex).abs() <= 1e-5 * ex.abs().max(1.0),
                "J[{i}][{j}]: {ex} vs {fd}"
            );
        }
    }
}

/// SD1: the steady start is a fixed point (the twists carry r F_res and r F_res/2) and the
/// linearised drive has four oscillatory modes and one real creep mode.
#[test]
fn sd1_steady_state_and_modal_structure() {
    let sc = sd1_open();
    let (system, y, m) = at_initial_steady_state(&sc).unwrap();
    let mut dy = vec![0.0; system.len()];
    system.rhs(0.0, &y, &system.default_inputs(), &mut dy);
    for &i in &modes::dynamic_states(&system) {
        assert!(
            dy[i].abs() < 1e-7 * system.nominal()[i].max(1.0),
            "{}: {}",
            system.state_names()[i],
            dy[i]
        );
    }
    let net = &system.networks()[0];
    let r_fres = 0.625 * 52000.0;
    for (k, want) in [(0, r_fres), (1, r_fres), (2, r_fres), (3, r_fres / 2.0)] {
        let (torque, _, _) = net.spring_torque(k, &y);
        assert!(
            (torque - want).abs() < 1e-4 * want,
            "spring {k}: {torque} vs {want}"
        );
    }
    assert_eq!(m.modes.len(), 4, "{m:?}");
    assert_eq!(m.real_modes.len(), 1, "{m:?}");
    assert!(m.real_modes[0].eigenvalue < 0.0);
    assert!(m.modes.iter().all(|x| x.damping_ratio > 0.0));
    // The run stays steady before the adhesion drop.
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let v = r.series.column("v_mps").unwrap();
    let t = r.series.column("t_s").unwrap();
    for (ti, vi) in t.iter().zip(v) {
        if *ti < 2.0 {
            assert!((vi - 50.0 / 3.0).abs() < 1e-7, "t = {ti}: {vi}");
        }
    }
    // The axle signals: the wheelset carries F_res at the adhesion coefficient F_res/(2Q).
    let f = r.series.column("axle1_tractive_force_n").unwrap();
    let mu = r.series.column("axle1_adhesion_coefficient").unwrap();
    let creep = r.series.column("axle1_creep").unwrap();
    assert!((f[0] - 52_000.0).abs() < 1e-3);
    assert!((mu[0] - 52_000.0 / 210_000.0).abs() < 1e-8);
    let slip = r.series.column("axle1_slip_velocity_mps").unwrap();
    assert!((creep[0] - slip[0] / v[0]).abs() < 1e-12);
    // ... and runs away after it: the open variant of SD1.
    let w2 = r.series.column("wheel2_omega_radps").unwrap();
    assert!(w2.last().unwrap() * 0.625 - v.last().unwrap() > 10.0);
    assert!(r.ledger.balance_rel_error < 1e-6, "{:?}", r.ledger);
}

fn sd1_variant(name: &str) -> Scenario {
    let path = format!(
        "{}/../../benchmarks/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    load(&std::fs::read_to_string(path).unwrap(), &[])
}

fn max_slip(r: &sim::RunResult) -> f64 {
    let v = r.series.column("v_mps").unwrap();
    let w = r.series.column("wheel2_omega_radps").unwrap();
    v.iter()
        .zip(w)
        .map(|(v, w)| w * 0.625 - v)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Closed-loop SD1: one slip episode starting at the adhesion drop, re-adhesion after the
/// adhesion returns at 4 s (slip back below 0.1 m/s, the force back near F_res), a larger r_d
/// gives a lower maximum slip (seed 002), and the energy ledger closes with the controller
/// acting.
#[test]
fn closed_loop_sd1_readheres_and_larger_reduction_slopes_slip_less() {
    let r10 = sim::run(&sd1_variant("sd1"), &mut |_| {}).unwrap();
    let r40 = sim::run(&sd1_variant("sd1_rd40000"), &mut |_| {}).unwrap();
    let r2 = sim::run(&sd1_variant("sd1_rd2000"), &mut |_| {}).unwrap();
    for r in [&r10, &r40, &r2] {
        assert!(r.ledger.balance_rel_error < 1e-6, "{:?}", r.ledger);
        let episodes: Vec<f64> = r
            .transitions
            .iter()
            .filter(|t| t.from == "NORMAL" && t.to == "REDUCE")
            .map(|t| t.time_s)
            .collect();
        assert!(
            !episodes.is_empty() && episodes[0] > 2.0 && episodes[0] < 2.1,
            "{episodes:?}"
        );
    }
    // Re-adhesion at r_d = 10 000: back at the steady creep of t = 0 and at F_res.
    let t = r10.series.column("t_s").unwrap();
    let v = r10.series.column("v_mps").unwrap();
    let w = r10.series.column("wheel2_omega_radps").unwrap();
    let f1 = r10.series.column("contact1_force_n").unwrap();
    let f2 = r10.series.column("contact2_force_n").unwrap();
    let last = t.len() - 1;
    let steady_slip = w[0] * 0.625 - v[0];
    assert!(((w[last] * 0.625 - v[last]) - steady_slip).abs() < 0.02 * steady_slip);
    assert!(
        ((f1[last] + f2[last]) - 52_000.0).abs() < 2_000.0,
        "{}",
        f1[last] + f2[last]
    );
    assert_eq!(r10.transitions.last().unwrap().to, "NORMAL");
    let (s2, s10, s40) = (max_slip(&r2), max_slip(&r10), max_slip(&r40));
    assert!(s2 > s10 && s10 > s40, "{s2} {s10} {s40}");
}

/// The frequency of the first mode whose most energetic state is `state`, at `set`.
fn wu_frequency(set: &[&str], state: &str) -> f64 {
    let text = common::shipped("scenarios/wu_drive.toml");
    let (_, _, m) = at_initial_steady_state(&load(&text, set)).expect("steady");
    m.modes
        .iter()
        .find(|x| x.dominant[0] == state)
        .unwrap_or_else(|| panic!("no mode led by {state}: {:?}", m.modes))
        .frequency_hz
}

/// Seed 002's wheelset frequencies: at K_beta = 5 MN m/rad (where the shipped drive's unknown
/// inertias are calibrated) 17 Hz rotational and 24 Hz longitudinal to 2 %; the predictions
/// for the stiffer couplings within the spread of frequencies read off the paper's spectra
/// (23 Hz at 8 MN m/rad to 10 %, 40 Hz at 30 MN m/rad to 15 %); the longitudinal mode moves
/// with K_px and hardly with K_beta.
#[test]
fn seed002_wheelset_frequencies_against_the_coupling_stiffness() {
    let k_beta = |v: &str| format!("drives.axle.springs[1].stiffness={v} MN*m/rad");
    let rot5 = wu_frequency(&[], "k_beta_twist_rad");
    let long5 = wu_frequency(&[], "k_px_deflection_m");
    assert!((rot5 / 17.0 - 1.0).abs() < 0.02, "{rot5}");
    assert!((long5 / 24.0 - 1.0).abs() < 0.02, "{long5}");
    let rot8 = wu_frequency(&[&k_beta("8")], "k_beta_twist_rad");
    assert!((rot8 / 23.0 - 1.0).abs() < 0.10, "{rot8}");
    let rot30 = wu_frequency(&[&k_beta("30")], "k_beta_twist_rad");
    assert!((rot30 / 40.0 - 1.0).abs() < 0.15, "{rot30}");
    let long30 = wu_frequency(&[&k_beta("30")], "k_px_deflection_m");
    assert!((long30 / long5 - 1.0).abs() < 0.03, "{long30} {long5}");
    let soft = wu_frequency(
        &["drives.axle.links[0].stiffness=20 MN/m"],
        "k_px_deflection_m",
    );
    assert!(soft < 0.6 * long5, "{soft}");
}

/// The operating point held at a chosen traction delivers it, and at a chosen slip runs at it;
/// beyond the adhesion peak (seed 002's stick-slip) the drive's rotational mode loses its
/// damping, before the peak it keeps it.
#[test]
fn held_operating_points_deliver_their_target_and_the_falling_branch_undamps_the_drive() {
    use locodyn::sim::steady::HeldTarget;
    let text = common::shipped("scenarios/wu_drive.toml");
    let sc = load(&text, &[]);
    let (system, y, _) =
        modes::at_operating_point(&sc, Some(HeldTarget::Traction(80e3))).expect("held");
    let (force, _) = system.wheel_totals(0.0, &y);
    assert!((force - 80e3).abs() < 1e-3, "{force}");
    let rotational = |w: f64| {
        let (system, y, m) =
            modes::at_operating_point(&sc, Some(HeldTarget::Slip(w))).expect("held");
        assert!((system.wheel_totals(0.0, &y).1 - w).abs() < 1e-9);
        m.modes
            .into_iter()
            .find(|x| x.dominant[0] == "k_beta_twist_rad")
            .expect("rotational mode")
            .damping_ratio
    };
    assert!(rotational(0.3) > 0.05);
    assert!(rotational(1.0) < 0.0);
    // The acceleration target is the traction for the whole train's mass at that rate plus
    // its resistance (73.58 kN here).
    let (system, y, _) =
        modes::at_operating_point(&sc, Some(HeldTarget::Acceleration(0.1))).expect("held");
    let (force, _) = system.wheel_totals(0.0, &y);
    assert!((force - (30e3 * 0.1 + 73583.808)).abs() < 1e-3, "{force}");
}

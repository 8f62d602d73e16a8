//! Translational masses and links of a drive (wheelsets on K_px, bogies on traction rods) and
//! the load transfer of the wheels: steady loads against the hand formulas of the quasi-static
//! pitch balance, a two-mass frequency against its closed form, the ledger of a start, and the
//! errors of cases the model cannot carry.

use locodyn::analysis::modes::at_initial_steady_state;
use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim::{self, RunResult};

fn load(text: &str, set: &[&str]) -> Result<Scenario, String> {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    scenario::load("b.toml", text, o)
        .map(|(s, _)| s)
        .map_err(|e| format!("{e:?}"))
}

fn column<'a>(r: &'a RunResult, name: &str) -> &'a [f64] {
    r.series.column(name).unwrap_or_else(|| panic!("no {name}"))
}

/// One bogie of a Bo-Bo: a frame on a traction rod to the body (at 0.5 m), two rigid
/// wheelsets on K_px (per wheelset, at axle height), each with its two wheels and an ideal
/// motor on the wheelset; bogie centre `centre` m behind the front, axles ±1.3 m about it.
fn bogie(n: usize, centre: f64) -> String {
    let (a, b) = (2 * n - 1, 2 * n);
    let (xa, xb) = (centre - 1.3, centre + 1.3);
    format!(
        r#"
[drives.bogie{n}]
nodes = [{{ name = "ws{a}", inertia = "300 kg*m^2" }}, {{ name = "ws{b}", inertia = "300 kg*m^2" }}]
masses = [
  {{ name = "frame{n}", mass = "12 t" }},
  {{ name = "axle{a}", mass = "2.5 t", bogie = "frame{n}" }},
  {{ name = "axle{b}", mass = "2.5 t", bogie = "frame{n}" }},
]
links = [
  {{ name = "px{a}", from = "axle{a}", to = "frame{n}", stiffness = "20 MN/m", damping = "40 kN*s/m", height = "0.625 m" }},
  {{ name = "px{b}", from = "axle{b}", to = "frame{n}", stiffness = "20 MN/m", damping = "40 kN*s/m", height = "0.625 m" }},
  {{ name = "rod{n}", from = "frame{n}", to = "body", stiffness = "10 MN/m", damping = "25 kN*s/m", height = "0.5 m" }},
]
wheels = [
  {{ name = "w{a}l", node = "ws{a}", mass = "axle{a}", radius = "0.625 m", load = "105 kN", offset = "{xa} m", leading = {lead} }},
  {{ name = "w{a}r", node = "ws{a}", mass = "axle{a}", radius = "0.625 m", load = "105 kN", offset = "{xa} m", leading = {lead} }},
  {{ name = "w{b}l", node = "ws{b}", mass = "axle{b}", radius = "0.625 m", load = "105 kN", offset = "{xb} m" }},
  {{ name = "w{b}r", node = "ws{b}", mass = "axle{b}", radius = "0.625 m", load = "105 kN", offset = "{xb} m" }},
]
motors = [
  {{ name = "m{a}", node = "ws{a}", torque = "7812.5 N*m" }},
  {{ name = "m{b}", node = "ws{b}", torque = "7812.5 N*m" }},
]
"#,
        lead = n == 1
    )
}

/// A Bo-Bo of 84 t (bogie centres 5 m and 15 m behind its front) pulling a 400 t vehicle
/// through a linear coupler, at 20 m/s on the level: motors for 50 kN in all against 10 kN of
/// its own and 40 kN of the trailing vehicle's resistance.
fn bobo() -> String {
    format!(
        r#"
[contact]
model = "polach"
mu0 = 0.35
a_ratio = 0.4
b = "0.6 s/m"
k_a = 1.0
k_s = 0.4
semi_axes = {{ a = "6.0 mm", b = "6.0 mm" }}
shear_modulus = "80 GPa"
c11 = 4.12

[vehicles.loco]
mass = "84 t"
length = "20 m"
resistance = {{ model = "davis", a = "10 kN" }}
load_transfer = {{ centre_of_gravity = "1.8 m", couplers = "1.0 m" }}

[vehicles.load]
mass = "400 t"
length = "20 m"
resistance = {{ model = "davis", a = "40 kN" }}

[couplers.bar]
stiffness = "50 MN/m"
damping = "100 kN*s/m"

[train]
consist = ["loco", "load"]
coupler = "bar"
initial_speed = "20 m/s"
curve_resistance = "none"
{}{}
[solver]
initialisation = "steady"
rtol = 1e-8
atol = 1e-10

[stop]
time = "1 s"

[output]
interval = "10 ms"
"#,
        bogie(1, 5.0),
        bogie(2, 15.0)
    )
}

/// At steady state each bogie's rod carries its 25 kN, the coupler the trailing 40 kN. The
/// body's moment about its centre of gravity is M = 2·25 kN·(0.5 − 1.8) m − 40 kN·(1.0 − 1.8) m
/// = −33 kN m; on bogies ±5 m about the middle that is ∓3.3 kN per bogie, ∓825 N per wheel.
/// A bogie's moment from its rod, −25 kN·0.5 m, on wheelsets ±1.3 m about its centre is
/// ∓4807.7 N per wheelset, ∓2403.8 N per wheel. The loads sum to the static ones.
#[test]
fn steady_wheel_loads_follow_the_pitch_balance() {
    let sc = load(&bobo(), &[]).unwrap();
    let (system, y, _) = at_initial_steady_state(&sc).expect("steady");
    let names = system.signal_names();
    let mut out = vec![0.0; system.signal_count()];
    let mut buffers = system.signal_buffers();
    system.signals(0.0, &y, &system.default_inputs(), &mut out, &mut buffers);
    // The derivative the signals leave is the right-hand side's, to the bit.
    let mut dy = vec![0.0; system.len()];
    system.rhs(0.0, &y, &system.default_inputs(), &mut dy);
    assert_eq!(buffers.derivative, dy);
    let get = |n: &str| out[names.iter().position(|s| s == n).unwrap()];
    let body = 33e3 * 5.0 / 50.0 / 4.0;
    let bogie = 12.5e3 * 1.3 / (2.0 * 1.3 * 1.3) / 2.0;
    let expected = [
        ("w1l_load_n", 105e3 - body - bogie),
        ("w2r_load_n", 105e3 - body + bogie),
        ("w3l_load_n", 105e3 + body - bogie),
        ("w4r_load_n", 105e3 + body + bogie),
    ];
    for (name, n) in expected {
        let got = get(name);
        assert!((got - n).abs() < 1e-6 * n, "{name}: {got} against {n}");
    }
    assert!((get("rod1_force_n") - 25e3).abs() < 1e-3);
    assert!((get("coupler1_force_n") - 40e3).abs() < 1e-3);
    let total: f64 = names
        .iter()
        .zip(&out)
        .filter(|(n, _)| n.ends_with("_load_n") && n.starts_with('w'))
        .map(|(_, v)| v)
        .sum();
    assert!((total - 8.0 * 105e3).abs() < 1e-6, "{total}");
    // The axle signals follow the wheelset masses: four axles, each its two wheels.
    assert!((get("axle1_wheel_load_n") - 2.0 * (105e3 - body - bogie)).abs() < 1e-3);
    assert!((get("axle4_tractive_force_n") - 12.5e3).abs() < 1e-3);
}

/// Without load transfer the loads are the static ones.
#[test]
fn without_heights_the_loads_are_static() {
    let text = bobo().replace(
        "load_transfer = { centre_of_gravity = \"1.8 m\", couplers = \"1.0 m\" }\n",
        "",
    );
    let sc = load(&text, &[]).unwrap();
    let (system, y, _) = at_initial_steady_state(&sc).expect("steady");
    let names = system.signal_names();
    assert!(!names.iter().any(|n| n == "w1l_load_n"));
    let mut out = vec![0.0; system.signal_count()];
    let mut buffers = system.signal_buffers();
    system.signals(0.0, &y, &system.default_inputs(), &mut out, &mut buffers);
    let i = names
        .iter()
        .position(|s| s == "axle1_wheel_load_n")
        .unwrap();
    assert_eq!(out[i], 2.0 * 105e3);
}

/// A mass m on a link k to a body of M − m (the vehicle's mass less its drive's masses), with
/// nothing else: ω² = k (1/m + 1/(M − m)).
#[test]
fn a_mass_on_a_link_to_the_body_has_the_two_mass_frequency() {
    let text = r#"
[vehicles.v]
mass = "10 t"
length = "10 m"
resistance = { model = "none" }

[train]
consist = ["v"]
initial_speed = "10 m/s"
curve_resistance = "none"

[drives.d]
nodes = [{ name = "spin", inertia = "1 kg*m^2" }]
masses = [{ name = "m", mass = "1 t" }]
links = [{ name = "k", from = "m", to = "body", stiffness = "1 MN/m" }]

[stop]
time = "1 s"
"#;
    let sc = load(text, &[]).unwrap();
    let (_, _, m) = at_initial_steady_state(&sc).expect("steady");
    let f = (1e6f64 * (1.0 / 1e3 + 1.0 / 9e3)).sqrt() / (2.0 * std::f64::consts::PI);
    assert_eq!(m.modes.len(), 1, "{:?}", m.modes);
    assert!((m.modes[0].undamped_frequency_hz - f).abs() < 1e-9 * f);
    assert!(m.modes[0].damping_ratio.abs() < 1e-12);
    // Half the energy in the link, most of the other half in the lighter mass.
    assert_eq!(m.modes[0].dominant, ["k_deflection_m", "m_speed_mps"]);
}

/// A start from 1 m/s with every element acting: the front axle of each bogie carries less
/// than its rear one while the train accelerates, and the ledger closes.
#[test]
fn a_start_with_load_transfer_keeps_the_ledger() {
    let sc = load(
        &bobo(),
        &[
            "train.initial_speed=1 m/s",
            "solver.initialisation=\"given\"",
            "stop.time=3 s",
            "drives.bogie1.motors[0].torque=20000 N*m",
            "drives.bogie1.motors[1].torque=20000 N*m",
            "drives.bogie2.motors[0].torque=20000 N*m",
            "drives.bogie2.motors[1].torque=20000 N*m",
        ],
    )
    .unwrap();
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time, "{:?}", r.stop);
    let n = column(&r, "t_s").len();
    let (front, rear) = (
        column(&r, "axle1_wheel_load_n"),
        column(&r, "axle2_wheel_load_n"),
    );
    assert!(
        front[n - 1] < rear[n - 1] - 5e3,
        "{} {}",
        front[n - 1],
        rear[n - 1]
    );
    assert!(column(&r, "v_mps")[n - 1] > 1.3);
    assert!(
        r.ledger.balance_rel_error < 1e-6,
        "{}",
        r.ledger.balance_rel_error
    );
}

#[test]
fn load_transfer_needs_couplers_wheelset_masses_and_two_supports() {
    let rigid = bobo().replace("coupler = \"bar\"\n", "");
    let e = load(&rigid, &[]).unwrap_err();
    assert!(e.contains("one rigid mass"), "{e}");
    let loose = bobo().replace(
        "{ name = \"w1l\", node = \"ws1\", mass = \"axle1\",",
        "{ name = \"w1l\", node = \"ws1\",",
    );
    let e = load(&loose, &[]).unwrap_err();
    assert!(e.contains("needs the wheelset mass"), "{e}");
    let heavy = bobo().replace("mass = \"12 t\"", "mass = \"80 t\"");
    let e = load(&heavy, &[]).unwrap_err();
    assert!(e.contains("must be less than its mass"), "{e}");
    let typo = bobo().replace("to = \"frame1\", stiffness", "to = \"frme1\", stiffness");
    let e = load(&typo, &[]).unwrap_err();
    assert!(e.contains("no mass `frme1`") && e.contains("frame1"), "{e}");
}

//! Drive presets: each expands into the network its paper describes, so a preset and the same
//! drive written out element by element give the same model; the EU11 coupling's unbalance
//! modulates the wheel load by its share at the wheel's rotation; a bogie of presets joins
//! the axles; the errors name what is wrong.

use locodyn::analysis::modes::at_initial_steady_state;
use locodyn::scenario::{self, Override, Scenario};
use locodyn::sim;

fn load(text: &str, set: &[&str]) -> Result<Scenario, String> {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    scenario::load("p.toml", text, o)
        .map(|(s, _)| s)
        .map_err(|e| format!("{e:?}"))
}

fn file(path: &str) -> String {
    std::fs::read_to_string(format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The text of `path` with its `[drives.axle…]` section replaced by `drive`.
fn with_drive(path: &str, section: &str, drive: &str) -> String {
    let text = file(path);
    let start = text.find(section).unwrap();
    let end = text[start..].find("\n[solver]").unwrap() + start;
    format!("{}{drive}\n{}", &text[..start], &text[end..])
}

fn frequencies(sc: &Scenario) -> Vec<(f64, f64)> {
    let (_, _, m) = at_initial_steady_state(sc).expect("steady");
    m.modes
        .iter()
        .map(|x| (x.frequency_hz, x.damping_ratio))
        .collect()
}

fn same(a: &[(f64, f64)], b: &[(f64, f64)]) {
    assert_eq!(a.len(), b.len(), "{a:?} {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!((x.0 - y.0).abs() < 1e-9 * x.0, "{a:?} {b:?}");
        assert!((x.1 - y.1).abs() < 1e-9, "{a:?} {b:?}");
    }
}

#[test]
fn the_seed000_preset_is_the_sd1_drive() {
    let preset = with_drive(
        "benchmarks/sd1_open.toml",
        "[drives.axle1]",
        r#"[drives.axle1]
presets = [{ type = "seed000", name = "a1", torque = "8904.1096 N*m", leading = true }]
"#,
    );
    same(
        &frequencies(&load(&preset, &[]).unwrap()),
        &frequencies(&load(&file("benchmarks/sd1_open.toml"), &[]).unwrap()),
    );
}

#[test]
fn the_seed002_preset_is_the_wu_drive_and_its_parameters_replace_the_defaults() {
    let drive = r#"[drives.axle]
masses = [{ name = "bogie", mass = "8 t" }]
links = [{ name = "traction_rod", from = "bogie", to = "body", stiffness = "5 MN/m", damping = "25 kN*s/m", height = "0.5 m" }]
presets = [{ type = "seed002", name = "w", bogie = "bogie", torque = "8068.4 N*m", leading = true }]
"#;
    let preset = with_drive("scenarios/wu_drive.toml", "[drives.axle]", drive);
    same(
        &frequencies(&load(&preset, &[]).unwrap()),
        &frequencies(&load(&file("scenarios/wu_drive.toml"), &[]).unwrap()),
    );
    let stiff = preset.replace(
        "bogie = \"bogie\",",
        "bogie = \"bogie\", parameters = { k_beta = \"30 MN*m/rad\" },",
    );
    same(
        &frequencies(&load(&stiff, &[]).unwrap()),
        &frequencies(
            &load(
                &file("scenarios/wu_drive.toml"),
                &["drives.axle.springs[1].stiffness=30 MN*m/rad"],
            )
            .unwrap(),
        ),
    );
}

/// The EU11 preset's unbalance: Q_s (1 ± 0.005) at the wheel's rotation frequency v/(2π r).
#[test]
fn the_eu11_coupling_unbalance_modulates_the_wheel_load() {
    let text = r#"
[contact]
model = "polach"
preset = "dry"
mu0 = 0.36
semi_axes = { a = "6.0 mm", b = "6.0 mm" }

[vehicles.share]
mass = "20.5 t"
length = "4 m"
resistance = { model = "davis", a = "12000 N" }

[train]
consist = ["share"]
initial_speed = "20 m/s"
curve_resistance = "none"

[drives.axle]
presets = [{ type = "eu11", name = "e", torque = "1808.219178 N*m", leading = true }]

[solver]
initialisation = "steady"

[stop]
time = "1 s"

[output]
interval = "1 ms"
"#;
    let sc = load(text, &[]).unwrap();
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    let q = r.series.column("e_wheel_left_load_n").unwrap();
    let (lo, hi) = q
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    assert!((hi / 100552.0 - 1.005).abs() < 1e-6, "{hi}");
    assert!((lo / 100552.0 - 0.995).abs() < 1e-6, "{lo}");
    // Zero crossings upwards: one per revolution of a 0.55 m wheel at 20 m/s.
    let t = r.series.column("t_s").unwrap();
    let ups: Vec<f64> = (1..q.len())
        .filter(|&i| q[i - 1] < 100552.0 && q[i] >= 100552.0)
        .map(|i| t[i])
        .collect();
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let expected = 2.0 * std::f64::consts::PI * 0.55 / 20.0;
    assert!(
        (period / expected - 1.0).abs() < 0.01,
        "{period} {expected}"
    );
    assert!(
        r.ledger.balance_rel_error < 1e-8,
        "{}",
        r.ledger.balance_rel_error
    );
}

/// A Co-Co bogie of three seed-002 axles on one frame, and a nose-suspended axle: they build,
/// start and keep the ledger.
#[test]
fn a_bogie_of_presets_and_a_nose_suspended_axle_run() {
    let text = r#"
[contact]
model = "polach"
preset = "dry"
mu0 = 0.35
semi_axes = { a = "6.0 mm", b = "6.0 mm" }

[vehicles.loco]
mass = "150 t"
length = "20 m"
resistance = { model = "davis", a = "5 kN" }
load_transfer = { centre_of_gravity = "1.9 m" }

[train]
consist = ["loco"]
initial_speed = "2 m/s"
curve_resistance = "none"

[drives.bogie1]
masses = [{ name = "frame1", mass = "20 t" }]
links = [{ name = "rod1", from = "frame1", to = "body", stiffness = "15 MN/m", damping = "25 kN*s/m", height = "0.5 m" }]
presets = [
  { type = "seed002", name = "a1", bogie = "frame1", offset = "3 m", torque = "5000 N*m", leading = true },
  { type = "seed002", name = "a2", bogie = "frame1", offset = "5 m", torque = "5000 N*m" },
  { type = "seed002", name = "a3", bogie = "frame1", offset = "7 m", torque = "5000 N*m" },
]

[drives.bogie2]
masses = [{ name = "frame2", mass = "20 t" }]
links = [{ name = "rod2", from = "frame2", to = "body", stiffness = "15 MN/m", damping = "25 kN*s/m", height = "0.5 m" }]
presets = [
  { type = "seed002", name = "a4", bogie = "frame2", offset = "13 m", torque = "5000 N*m" },
  { type = "seed002", name = "a5", bogie = "frame2", offset = "15 m", torque = "5000 N*m" },
  { type = "seed002", name = "a6", bogie = "frame2", offset = "17 m", torque = "5000 N*m" },
]

[stop]
time = "2 s"
"#;
    let sc = load(text, &[]).unwrap();
    let r = sim::run(&sc, &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time);
    let n = r.series.column("t_s").unwrap().len();
    let axle = |a: usize| r.series.column(&format!("axle{a}_wheel_load_n")).unwrap()[n - 1];
    // Accelerating: the front axle of each bogie lighter than its rear one.
    assert!(
        axle(1) < axle(3) && axle(4) < axle(6),
        "{} {} {} {}",
        axle(1),
        axle(3),
        axle(4),
        axle(6)
    );
    assert!(
        r.ledger.balance_rel_error < 1e-6,
        "{}",
        r.ledger.balance_rel_error
    );

    let nose = text
        .replace("load_transfer = { centre_of_gravity = \"1.9 m\" }\n", "")
        .split("[drives.bogie1]")
        .next()
        .unwrap()
        .to_string()
        + r#"
[drives.axle]
presets = [{ type = "nose_suspended", name = "n", torque = "3000 N*m", leading = true }]

[stop]
time = "2 s"
"#;
    let r = sim::run(&load(&nose, &[]).unwrap(), &mut |_| {}).unwrap();
    assert_eq!(r.stop, sim::StopReason::Time);
    assert!(
        r.ledger.balance_rel_error < 1e-6,
        "{}",
        r.ledger.balance_rel_error
    );
}

#[test]
fn preset_errors_name_the_type_and_the_parameter() {
    let base = file("scenarios/wu_drive.toml");
    let start = base.find("[drives.axle]").unwrap();
    let end = base[start..].find("\n[solver]").unwrap() + start;
    let with = |p: &str| {
        format!(
            "{}[drives.axle]\npresets = [{p}]\n{}",
            &base[..start],
            &base[end..]
        )
    };
    let e = load(
        &with(r#"{ type = "seed003", name = "x", torque = "1 N*m" }"#),
        &[],
    )
    .unwrap_err();
    assert!(
        e.contains("no drive preset `seed003`") && e.contains("seed002"),
        "{e}"
    );
    let e = load(
        &with(r#"{ type = "seed002", name = "x", torque = "1 N*m", parameters = { k_betta = "5 MN*m/rad" } }"#),
        &[],
    )
    .unwrap_err();
    assert!(
        e.contains("no parameter `k_betta`") && e.contains("k_beta"),
        "{e}"
    );
    let e = load(
        &with(r#"{ type = "seed002", name = "x", torque = "1 N*m", parameters = { k_beta = "5 MN/m" } }"#),
        &[],
    )
    .unwrap_err();
    assert!(e.contains("N*m/rad"), "{e}");
}

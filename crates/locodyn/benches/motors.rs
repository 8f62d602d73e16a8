//! What the motors' electrical states cost: the EU11 straight run of seed 001 (110 s, four
//! drives, Polach contact) with its induction motors under V/f (four flux states each), under
//! field-oriented control (two currents and two fluxes each), and with torque-source motors
//! (one lagged torque each) of a similar envelope.
//!
//! Run: `cargo bench -p locodyn --bench motors`. The ratios between the three and the real-time
//! factor (110 s over the time per run) are the result; absolute times depend on the machine.

use criterion::{criterion_group, criterion_main, Criterion};
use locodyn::scenario::{self, Scenario};

const PATH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/eu11_straight.toml"
);

/// The EU11 scenario with its motor type replaced by `motor_type` and a torque command.
fn variant(motor_type: &str, torque: &str) -> Scenario {
    let text = std::fs::read_to_string(PATH).expect("scenarios/eu11_straight.toml");
    let text = if motor_type.is_empty() {
        text
    } else {
        let a = text.find("[motor_types.eu11_asm]").expect("motor type");
        let b = text.find("[vehicles.eu11]").expect("vehicle");
        format!("{}{motor_type}\n{}", &text[..a], &text[b..]).replace(
            "type = \"eu11_asm\" }",
            &format!("type = \"eu11_asm\", torque = \"{torque}\" }}"),
        )
    };
    scenario::load(PATH, &text, vec![]).expect("valid").0
}

const TORQUE_SOURCE: &str = r#"[motor_types.eu11_asm]
model = "torque_source"
response_time = "20 ms"
max_torque = "2400 N*m"
max_power = "1.4 MW"
efficiency = 0.92
"#;

const FIELD_ORIENTED: &str = r#"[motor_types.eu11_asm]
model = "induction"
pole_pairs = 3
stator_inductance = "4.71605 mH"
rotor_inductance = "4.79105 mH"
magnetising_inductance = "4.65105 mH"
stator_resistance = "0.03876 Ohm"
rotor_resistance = "0.02133 Ohm"
supply = "catenary"
inverter_efficiency = 0.98
control = "field_oriented"
rated_flux = "4.0 Wb"
max_current = "1000 A"
max_power = "1.4 MW"
"#;

fn motors(c: &mut Criterion) {
    let mut group = c.benchmark_group("eu11_straight_110s");
    group.sample_size(10);
    for (name, sc) in [
        ("induction_v_f", variant("", "")),
        (
            "induction_field_oriented",
            variant(FIELD_ORIENTED, "2400 N*m"),
        ),
        ("torque_source", variant(TORQUE_SOURCE, "2400 N*m")),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let r = locodyn::sim::run(&sc, &mut |_| {}).expect("runs");
                assert_eq!(r.stop, locodyn::sim::StopReason::Time);
                r.stats.steps
            })
        });
    }
    group.finish();
}

criterion_group!(benches, motors);
criterion_main!(benches);

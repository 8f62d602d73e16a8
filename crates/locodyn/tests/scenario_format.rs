//! The scenario format: errors with locations, overrides, parameters, and hostile input.

mod common;

use common::{assert_located, shipped_scenarios};
use locodyn::scenario::{self, Origin, Override, ScenarioError};
use proptest::prelude::*;

const BASE: &str = r#"
[parameters]
wagon_mass = "84 t"

[vehicles.loco]
mass = "120 t"
length = "20 m"
traction = { max_force = "300 kN", power = "2.2 MW" }

[vehicles.wagon]
mass = "$wagon_mass"
length = "12 m"
resistance = { model = "strahl", f0 = "1.4 permille", f2 = "3.9 permille" }

[train]
consist = ["loco", "10 * wagon"]

[track]
gradients = [
  { from = "0 m", value = "0 permille" },
  { from = "1 km", value = "6 permille" },
]

[stop]
time = "100 s"
"#;

fn load(text: &str, set: &[&str]) -> Result<locodyn::scenario::Scenario, Vec<ScenarioError>> {
    let o = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    scenario::load("base.toml", text, o).map(|(s, _)| s)
}

fn single_error(text: &str, set: &[&str]) -> ScenarioError {
    let mut e = load(text, set).expect_err("must fail");
    assert_eq!(e.len(), 1, "{e:?}");
    e.remove(0)
}

fn line_col(e: &ScenarioError) -> (usize, usize) {
    match &e.origin {
        Origin::File { line, column, .. } => (*line, *column),
        other => panic!("expected a file location, got {other:?}"),
    }
}

#[test]
fn the_base_scenario_is_valid() {
    let sc = load(BASE, &[]).unwrap();
    assert_eq!(sc.train.vehicles.len(), 11);
    assert_eq!(sc.train.vehicles[1].mass_kg, 84e3);
    assert!((sc.track.gradient(1500.0) - 0.006).abs() < 1e-15);
    assert_eq!(sc.constants.g, 9.81);
}

#[test]
fn unknown_keys_name_the_nearest_valid_key() {
    let text = BASE.replace("length = \"20 m\"", "lenght = \"20 m\"");
    let e = single_error(&text, &[]);
    assert_eq!(e.message, "unknown key `lenght`");
    assert!(e.help.as_deref().unwrap().contains("did you mean `length`"));
    assert_eq!(line_col(&e), (7, 1));
}

#[test]
fn wrong_dimensions_name_the_expected_unit_and_place() {
    let text = BASE.replace("mass = \"120 t\"", "mass = \"120 kN\"");
    let e = single_error(&text, &[]);
    assert!(e.message.contains("vehicles.loco.mass"), "{}", e.message);
    assert!(e.message.contains("kg"), "{}", e.message);
    assert_eq!(line_col(&e), (6, 8));
}

#[test]
fn several_errors_are_all_reported() {
    let text = BASE
        .replace("mass = \"120 t\"", "mass = \"120 kN\"")
        .replace("time = \"100 s\"", "time = \"100 m\"")
        .replace("10 * wagon", "10 * wagn");
    let e = load(&text, &[]).unwrap_err();
    assert_eq!(e.len(), 3, "{e:?}");
    assert!(e
        .iter()
        .any(|e| e.help.as_deref() == Some("did you mean `wagon`?")));
}

#[test]
fn overrides_change_values_with_units_and_spaces() {
    let sc = load(
        BASE,
        &["vehicles.loco.mass=90 t", "parameters.wagon_mass=60t"],
    )
    .unwrap();
    assert_eq!(sc.train.vehicles[0].mass_kg, 90e3);
    assert!(sc.train.vehicles[1..].iter().all(|v| v.mass_kg == 60e3));
    // Array elements by index, into inline tables.
    let sc = load(BASE, &["track.gradients[1].value=2.7 %"]).unwrap();
    assert!((sc.track.gradient(2000.0) - 0.027).abs() < 1e-15);
    // New keys and tables can be created.
    let sc = load(BASE, &["constants.g=9.80665", "stop.distance=3 km"]).unwrap();
    assert_eq!(sc.constants.g, 9.80665);
    assert_eq!(sc.stop.distance_m, Some(3000.0));
}

#[test]
fn errors_in_overridden_values_point_at_the_command_line() {
    let e = single_error(BASE, &["vehicles.loco.mass=5 MN m/rad"]);
    assert_eq!(
        e.origin,
        Origin::CommandLine {
            arg: "vehicles.loco.mass=5 MN m/rad".into()
        }
    );
    // Other errors still point into the file, at the right line, after an override.
    let text = BASE.replace("time = \"100 s\"", "time = \"100 m\"");
    let e = single_error(&text, &["vehicles.loco.mass=90t"]);
    assert_eq!(line_col(&e).0, 25);
    // Unknown keys on the command line are caught there, with a suggestion.
    let e = single_error(BASE, &["vehicles.loco.lenght=20m"]);
    assert!(matches!(e.origin, Origin::CommandLine { .. }));
    assert!(e.help.unwrap().starts_with("did you mean `length`?"));
    // Out-of-range indices are errors, not silent appends.
    let e = single_error(BASE, &["track.gradients[5].value=1 permille"]);
    assert!(e.message.contains("out of range"), "{}", e.message);
}

#[test]
fn parameters_are_checked_where_they_are_used() {
    let text = BASE.replace("wagon_mass = \"84 t\"", "wagon_mass = \"84 m\"");
    let e = single_error(&text, &[]);
    assert!(e.message.contains("vehicles.wagon.mass"), "{}", e.message);
    assert_eq!(line_col(&e).0, 3, "points at the parameter's definition");
    let text = BASE.replace("\"$wagon_mass\"", "\"$wagon_mas\"");
    let e = single_error(&text, &[]);
    assert_eq!(e.help.as_deref(), Some("did you mean `$wagon_mass`?"));
}

/// A consist beyond the largest train is an error at its entry, found before the vehicles are
/// built (a count of 10^11 once tried to allocate them all).
#[test]
fn a_train_of_more_than_a_thousand_vehicles_is_rejected() {
    let text = BASE.replace("\"10 * wagon\"", "\"100000000000 * wagon\"");
    let e = single_error(&text, &[]);
    assert!(
        e.message
            .contains("this entry makes 100000000001 vehicles, more than the 1000"),
        "{}",
        e.message
    );
    assert_eq!(line_col(&e), (16, 20), "points at the entry");
    let sc = load(&BASE.replace("\"10 * wagon\"", "\"999 * wagon\""), &[]).unwrap();
    assert_eq!(sc.train.vehicles.len(), 1000);
}

#[test]
fn keys_of_another_resistance_model_are_rejected() {
    let text = BASE.replace(
        "f2 = \"3.9 permille\"",
        "f2 = \"3.9 permille\", a = \"1 kN\"",
    );
    let e = single_error(&text, &[]);
    assert!(
        e.message.contains("`a` is not used by the strahl"),
        "{}",
        e.message
    );
}

#[test]
fn syntax_errors_have_a_location() {
    let e = single_error("[vehicles.loco\nmass = 1", &[]);
    assert!(e.message.contains("TOML syntax error"), "{}", e.message);
    assert_eq!(line_col(&e).0, 1);
}

#[test]
fn the_schema_lists_the_top_level_sections() {
    let s = scenario::json_schema();
    let props = s["properties"].as_object().unwrap();
    for key in [
        "vehicles",
        "train",
        "track",
        "driver",
        "controllers",
        "solver",
        "stop",
        "output",
    ] {
        assert!(props.contains_key(key), "{key}");
    }
    assert_eq!(
        s["required"],
        serde_json::json!(["vehicles", "train", "stop"])
    );
}

#[test]
fn every_shipped_scenario_is_valid() {
    let shipped = shipped_scenarios();
    for (path, text) in &shipped {
        assert!(text.starts_with('#'), "{path} needs a comment header");
        if let Err(e) = scenario::load(path, text, vec![]) {
            panic!("{path}: {e:?}");
        }
    }
    assert!(shipped.len() >= 10);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Arbitrary text never panics the loader and every error has a location.
    #[test]
    fn arbitrary_text_gives_located_errors(text in "\\PC{0,300}") {
        if let Err(errors) = scenario::load("fuzz.toml", &text, vec![]) {
            prop_assert!(!errors.is_empty());
            for e in &errors { assert_located(e, &text); }
        }
    }

    /// The base scenario with one span of bytes replaced by hostile fragments.
    #[test]
    fn mutated_scenarios_give_located_errors(
        start in 0usize..BASE.len(),
        len in 0usize..40,
        fragment in prop::sample::select(vec![
            "", "\"", "[", "]]", "= =", "\"1e999 m\"", "\"-5 t\"", "nan", "inf", "\"$\"", "\"$x\"",
            "{ model = \"davis\" }", "\"5 MN*m/rad\"", "[[vehicles]]", "\u{0}", "é", "\"\\u0000\"",
            "-9223372036854775808", "1e308", "[train]\nconsist = []", "\"0 * loco\"",
        ]),
    ) {
        let mut s = BASE.to_string();
        let mut a = start.min(s.len());
        while !s.is_char_boundary(a) { a -= 1; }
        let mut b = (a + len).min(s.len());
        while !s.is_char_boundary(b) { b -= 1; }
        s.replace_range(a..b, fragment);
        if let Err(errors) = scenario::load("fuzz.toml", &s, vec![]) {
            prop_assert!(!errors.is_empty());
            for e in &errors { assert_located(e, &s); }
        }
    }

    /// Arbitrary override arguments are either rejected with a message or applied.
    #[test]
    fn arbitrary_overrides_never_panic(path in "[a-z_.\\[\\]0-9]{0,30}", value in "\\PC{0,20}") {
        let arg = format!("{path}={value}");
        if let Ok(o) = Override::parse(&arg) {
            if let Err(errors) = scenario::load("base.toml", BASE, vec![o]) {
                for e in &errors { assert_located(e, BASE); }
            }
        }
    }

    /// Random unit strings never panic the unit parser.
    #[test]
    fn unit_parser_never_panics(text in "[0-9 .eE+\\-]{0,6}[a-zA-Z%‰°/*^() 0-9\\-]{0,16}") {
        let _ = locodyn::units::parse_quantity(&text);
    }
}

#[test]
fn rail_condition_blocks_are_validated() {
    // The seed-002 drop is one short block.
    let ok = format!(
        "{BASE}\n[rail]\nmu0 = 0.4\nwindows = [{{ from = \"2 s\", to = \"4 s\", ramp = \"50 ms\", mu0 = 0.25 }}]\n"
    );
    let sc = load(&ok, &[]).unwrap();
    assert_eq!(sc.rail.windows.len(), 1);
    assert!((sc.rail.windows[0].factor - 0.625).abs() < 1e-15);
    // An absolute level without the nominal one would silently be a scale: an error.
    let bad =
        format!("{BASE}\n[rail]\nwindows = [{{ from = \"2 s\", to = \"4 s\", mu0 = 0.25 }}]\n");
    let e = single_error(&bad, &[]);
    assert!(e.message.contains("rail.mu0"), "{}", e.message);
    // Two levels at once, overlapping windows, a misspelt condition.
    let bad = format!(
        "{BASE}\n[rail]\nwindows = [{{ from = \"2 s\", to = \"4 s\", scale = 0.5, condition = \"wet\" }}]\n"
    );
    assert!(single_error(&bad, &[]).message.contains("exactly one"));
    let bad = format!(
        "{BASE}\n[rail]\nwindows = [{{ from = \"2 s\", to = \"4 s\", scale = 0.5 }}, {{ from = \"3 s\", to = \"5 s\", scale = 0.5 }}]\n"
    );
    assert!(single_error(&bad, &[]).message.contains("overlaps"));
    let bad = format!(
        "{BASE}\n[rail]\nzones = [{{ from = \"2 m\", to = \"40 m\", condition = \"wett\" }}]\n"
    );
    assert_eq!(
        single_error(&bad, &[]).help.as_deref(),
        Some("did you mean \"wet\"?")
    );
}

#[test]
fn contact_sections_are_validated() {
    let curve =
        "[contact]\nmodel = \"curve\"\ncurve = \"seed000_dry\"\nstretch = 1.2\nscale = 1.77\n";
    match scenario::load_contact("c.toml", curve).unwrap() {
        locodyn::contact::ContactLaw::Curve(c) => assert_eq!((c.scale, c.stretch), (1.77, 1.2)),
        other => panic!("{other:?}"),
    }
    // A Polach key on a curve model is an error, as is a patch given twice.
    let e = scenario::load_contact("c.toml", &format!("{curve}mu0 = 0.3\n")).unwrap_err();
    assert!(
        e[0].message
            .contains("`contact.mu0` is not used by the curve"),
        "{e:?}"
    );
    let both = "[contact]\nmodel = \"polach\"\nsemi_axes = { a = \"6 mm\", b = \"6 mm\" }\nhertz = { rolling_radius = \"0.625 m\", rail_radius = \"0.3 m\" }\n";
    let e = scenario::load_contact("c.toml", both).unwrap_err();
    assert!(
        e[0].message
            .contains("exactly one of `semi_axes` or `hertz`"),
        "{e:?}"
    );
    // The Hertz geometry needs the load it refers to.
    let hz = "[contact]\nmodel = \"polach\"\nhertz = { rolling_radius = \"0.625 m\", rail_radius = \"0.3 m\" }\n";
    let e = scenario::load_contact("c.toml", hz).unwrap_err();
    assert!(e[0].message.contains("reference_load"), "{e:?}");
    let ok = format!("{hz}reference_load = \"100 kN\"\n");
    assert!(scenario::load_contact("c.toml", &ok).is_ok());
}

/// Resistance coefficients and adhesion laws hold to their ranges at the value's place: a
/// negative `mu0` of Nouvion's law once drove a high-speed train backwards at 22 km/h, and a
/// negative resistance pushed the train, both without a word.
#[test]
fn resistance_and_adhesion_values_out_of_their_range_are_errors() {
    let cases = [
        ("vehicles.wagon.resistance.f0=\"-1.4 permille\"", "`vehicles.wagon.resistance.f0` must be ≥ 0"),
        ("vehicles.loco.resistance={ model = \"davis\", a = \"1 kN\", c = \"-6 N*s^2/m^2\" }", "`vehicles.loco.resistance.c` must be ≥ 0"),
        ("vehicles.loco.traction.adhesion={ law = \"nouvion\", mu0 = -0.33, axles = 4 }", "`vehicles.loco.traction.adhesion.mu0` must be > 0, found -0.33"),
        ("vehicles.loco.traction.adhesion={ law = \"hyperbolic\", mu0 = 0.3, k = \"-0.01 h/km\", axles = 4 }", "`vehicles.loco.traction.adhesion.k` must be ≥ 0"),
        ("vehicles.loco.traction.adhesion={ law = \"general\", a = 7.5, b = \"0 km/h\", axles = 4 }", "`vehicles.loco.traction.adhesion.b` must be > 0"),
    ];
    for (set, expected) in cases {
        let e = single_error(BASE, &[set]);
        assert!(e.message.contains(expected), "{set}: {}", e.message);
        assert_eq!(e.origin, Origin::CommandLine { arg: set.into() }, "{set}");
    }
    // Zero is a resistance coefficient's lower end, and the laws' defaults stay valid.
    assert!(load(BASE, &["vehicles.wagon.resistance.f0=\"0 permille\""]).is_ok());
    let general = "vehicles.loco.traction.adhesion={ law = \"general\", a = 7.5, b = \"44 km/h\", c = 0.161, axles = 4 }";
    assert!(load(BASE, &[general]).is_ok());
}

#[test]
fn a_curve_needs_at_least_two_speed_steps() {
    let e = single_error(BASE, &["curve.max_speed=0.1 km/h"]);
    assert!(e.message.contains("at least two steps"), "{}", e.message);
}

/// An irregularity record mistyped a few orders of magnitude too long is an error at its
/// length, before anything is generated ("2 km" as "100000 km" asked for 13 GB).
#[test]
fn an_irregularity_record_of_too_many_samples_is_a_located_error() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/wu_starting.toml"
    );
    let shipped = std::fs::read_to_string(path).unwrap();
    let text = shipped.replace("length = \"2 km\" }", "length = \"100000 km\" }");
    assert_ne!(text, shipped);
    let mut e = scenario::load(path, &text, vec![]).expect_err("must fail");
    assert_eq!(e.len(), 1, "{e:?}");
    let e = e.remove(0);
    assert!(
        e.message.starts_with("track.irregularity: "),
        "{}",
        e.message
    );
    assert!(e.message.contains("4.000e8 samples"), "{}", e.message);
    let (row, line) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.starts_with("irregularity = "))
        .unwrap();
    let column = line.find("\"100000 km\"").unwrap() + 1;
    assert_eq!(line_col(&e), (row + 1, column));
}

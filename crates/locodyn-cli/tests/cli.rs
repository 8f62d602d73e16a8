//! The `locodyn` binary end to end: outputs, exit codes and messages.

use std::path::PathBuf;
use std::process::Command;

fn locodyn() -> Command {
    Command::new(env!("CARGO_BIN_EXE_locodyn"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("locodyn-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn run_writes_summary_timeseries_and_resolved_scenario() {
    let out = temp_dir("default");
    let o = locodyn()
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("stopped by distance"), "{stdout}");

    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "final_time_s",
        "final_speed_mps",
        "distance_m",
        "energy_balance_rel_error",
        "steps",
        "rhs_evaluations",
        "wall_time_s",
        "real_time_factor",
        "locodyn_version",
        "solver",
        "controller_transitions",
        "energy_ledger",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    assert!((s["distance_m"].as_f64().unwrap() - 1500.0).abs() < 1e-6);
    assert!(s["energy_balance_rel_error"].as_f64().unwrap() < 1e-6);
    assert_eq!(s["solver"]["method"], "tr_bdf2");
    let tr = s["controller_transitions"].as_array().unwrap();
    assert!(!tr.is_empty());
    assert_eq!(tr[0][1], "vcu");

    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "t_s",
        "x_m",
        "v_mps",
        "a_mps2",
        "gradient_permille",
        "curvature_1pm",
        "tractive_force_total_n",
        "vcu_state",
        "axle4_slip_velocity_mps",
        "coupler20_force_n",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "{col} missing in {header}"
        );
    }
    let rows = csv.lines().count() - 1;
    assert_eq!(rows, s["samples"].as_u64().unwrap() as usize);
    let resolved = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert_eq!(resolved, locodyn::DEFAULT_SCENARIO);
}

#[test]
fn overrides_reach_the_run_and_the_resolved_scenario() {
    let out = temp_dir("override");
    let o = locodyn()
        .args(["run", "--quiet"])
        .arg(scenario("heavy_haul_start.toml"))
        .args([
            "--set",
            "vehicles.wagon.mass=80 t",
            "--set",
            "stop.speed=20 km/h",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resolved = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(resolved.contains("mass = \"80 t\""), "{resolved}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["stop_reason"], "speed");
    assert!((s["final_speed_mps"].as_f64().unwrap() - 20.0 / 3.6).abs() < 1e-9);
    assert!((s["train"]["mass_kg"].as_f64().unwrap() - (150e3 + 50.0 * 80e3)).abs() < 1e-6);
}

#[test]
fn check_reports_file_line_column_and_suggestion() {
    let dir = temp_dir("check");
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        "[vehicles.loco]\nmass = \"120 t\"\nlenght = \"20 m\"\n[train]\nconsist = [\"loco\"]\n[stop]\ntime = 1\n",
    )
    .unwrap();
    let o = locodyn().arg("check").arg(&file).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.toml:3:1"), "{err}");
    assert!(err.contains("did you mean `length`"), "{err}");

    let o = locodyn()
        .arg("check")
        .arg(scenario("default.toml"))
        .output()
        .unwrap();
    assert!(o.status.success());
}

/// `check` refuses what a run would refuse before its first step, not only what the file
/// reader does: an unknown recorded signal passed `check` and failed `run`, and so did a steady
/// start that has no solution.
#[test]
fn check_refuses_what_the_run_would_refuse_before_its_first_step() {
    let check = |file: String, set: &str| {
        let o = locodyn()
            .args(["check", &file, "--set", set])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{set}");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = check(
        scenario("freight_start.toml"),
        "output.signals=[\"v_mps\", \"v_kmh\"]",
    );
    assert!(
        err.contains("output.signals: unknown signal `v_kmh` (did you mean `v_mps`?)"),
        "{err}"
    );
    let err = check(benchmark("sd1.toml"), "train.initial_speed=\"0 km/h\"");
    assert!(err.contains("steady-state initialisation"), "{err}");
}

#[test]
fn a_failed_run_exits_nonzero_and_keeps_its_outputs() {
    let out = temp_dir("failure");
    let o = locodyn()
        .args(["run", "--quiet", "--set", "solver.max_steps=3000", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("the run failed at t ="), "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["stop_reason"], "failure");
    assert!(s["failure"]["time_s"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.lines().count() > 10);
}

#[test]
fn schema_is_json_with_the_sections() {
    let o = locodyn().arg("schema").output().unwrap();
    assert!(o.status.success());
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(s["properties"]["vehicles"].is_object());
    assert!(s["$defs"]["Quantity"].is_object());
}

#[test]
fn adhesion_json_reproduces_the_polach_reference_table() {
    let o = locodyn()
        .args([
            "adhesion",
            "--json",
            "--a",
            "6.304 mm",
            "--b",
            "12.61 mm",
            "--shear-modulus",
            "82 GPa",
            "--poisson",
            "0.28",
            "--wheel-load",
            "106.7 kN",
            "--speed",
            "100 km/h",
            "--preset",
            "wet",
            "--creep",
            "0.001,0.05",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let pts = j.as_array().unwrap();
    assert_eq!(pts.len(), 2);
    for key in [
        "creep",
        "slip_velocity_mps",
        "force_n",
        "mu",
        "force_over_load",
    ] {
        assert!(pts[0].get(key).is_some(), "{key}");
    }
    // Reference §1.5, wet set at 100 km/h: 0.0445 at s = 0.001, 0.2263 at s = 0.05.
    assert!((pts[0]["force_over_load"].as_f64().unwrap() - 0.0445).abs() < 1.5e-4);
    assert!((pts[1]["force_over_load"].as_f64().unwrap() - 0.2263).abs() < 1.5e-4);
    // The patch from the Hertz geometry instead (Eurosprinter: 625 mm wheel, B = 0.2814 /m).
    let o = locodyn()
        .args([
            "adhesion",
            "--json",
            "--rolling-radius",
            "625 mm",
            "--rail-radius",
            "1.7768 m",
            "--shear-modulus",
            "82 GPa",
            "--poisson",
            "0.28",
            "--wheel-load",
            "106.7 kN",
            "--slip-velocity",
            "0.1 m/s",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Bad units are errors with the flag named.
    let o = locodyn()
        .args(["adhesion", "--wheel-load", "105 km"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--wheel-load"));
}

#[test]
fn fit_adhesion_recovers_a_curve_and_locates_bad_cells() {
    let dir = temp_dir("fit");
    // Polach's wet set at 36 km/h on the Eurosprinter contact, written by `adhesion --json`.
    let o = locodyn()
        .args([
            "adhesion",
            "--json",
            "--a",
            "6.304 mm",
            "--b",
            "12.61 mm",
            "--shear-modulus",
            "82 GPa",
            "--wheel-load",
            "106.7 kN",
            "--speed",
            "36 km/h",
            "--preset",
            "wet",
        ])
        .output()
        .unwrap();
    let pts: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut csv = String::from("slip_velocity_mps,force_over_load\n");
    for p in pts.as_array().unwrap() {
        csv += &format!("{},{}\n", p["slip_velocity_mps"], p["force_over_load"]);
    }
    let file = dir.join("wet.csv");
    std::fs::write(&file, &csv).unwrap();
    let patch = [
        "--a",
        "6.304 mm",
        "--b",
        "12.61 mm",
        "--shear-modulus",
        "82 GPa",
        "--wheel-load",
        "106.7 kN",
    ];
    let o = locodyn()
        .arg("fit-adhesion")
        .arg(&file)
        .args(patch)
        .args(["--speed", "10 m/s", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (k, v) in [
        ("mu0", 0.30),
        ("a_ratio", 0.40),
        ("b_spm", 0.20),
        ("k_a", 0.30),
        ("k_s", 0.10),
    ] {
        let got = r[k]["value"].as_f64().unwrap();
        assert!((got - v).abs() < 1e-4, "{k}: {got}");
    }
    std::fs::write(&file, csv.replacen("\n0", "\nabc", 1)).unwrap();
    let o = locodyn()
        .arg("fit-adhesion")
        .arg(&file)
        .args(patch)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("wet.csv:2:1"), "{err}");
}

#[test]
fn adhesion_plots_png_and_svg_and_rejects_other_extensions() {
    let dir = temp_dir("plot");
    let base = [
        "adhesion",
        "--a",
        "6 mm",
        "--b",
        "6 mm",
        "--speed",
        "36 km/h, 100 km/h",
        "--plot",
    ];
    let png = dir.join("curve.png");
    let o = locodyn().args(base).arg(&png).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        bytes.len() > 20_000,
        "a blank PNG would compress to a few kB: {}",
        bytes.len()
    );
    let svg = dir.join("curve.svg");
    assert!(locodyn()
        .args(base)
        .arg(&svg)
        .output()
        .unwrap()
        .status
        .success());
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg") && text.contains("36 km/h") && text.contains("polyline"));
    let o = locodyn()
        .args(base)
        .arg(dir.join("curve.jpg"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn a_fitted_snippet_feeds_adhesion_and_the_curve_model_runs() {
    let dir = temp_dir("snippet");
    let mut csv = String::from("creep,force_over_load\n");
    // Reference §1.5, dry set at 36 km/h on the Eurosprinter contact.
    for (s, f) in [
        (0.001, 0.1484),
        (0.002, 0.2487),
        (0.005, 0.3535),
        (0.01, 0.4074),
        (0.02, 0.4463),
        (0.05, 0.4416),
        (0.1, 0.3925),
        (0.2, 0.3167),
    ] {
        csv += &format!("{s},{f}\n");
    }
    let data = dir.join("dry.csv");
    std::fs::write(&data, csv).unwrap();
    let snippet = dir.join("contact.toml");
    let o = locodyn()
        .arg("fit-adhesion")
        .arg(&data)
        .args([
            "--a",
            "6.304 mm",
            "--b",
            "12.61 mm",
            "--shear-modulus",
            "82 GPa",
            "--wheel-load",
            "106.7 kN",
        ])
        .args(["--speed", "36 km/h", "--snippet"])
        .arg(&snippet)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = locodyn()
        .args([
            "adhesion",
            "--json",
            "--wheel-load",
            "106.7 kN",
            "--speed",
            "36 km/h",
            "--creep",
            "0.01,0.1",
            "--contact",
        ])
        .arg(&snippet)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pts: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The four-digit table is fitted to its rounding.
    assert!((pts[0]["force_over_load"].as_f64().unwrap() - 0.4074).abs() < 5e-4);
    assert!((pts[1]["force_over_load"].as_f64().unwrap() - 0.3925).abs() < 5e-4);
    // The seed-000 dry curve through its calibration points, bare numbers in SI.
    let o = locodyn()
        .args([
            "adhesion",
            "--json",
            "--model",
            "curve",
            "--slip-velocity",
            "0.01,0.22",
            "--speed",
            "3 m/s",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pts: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((pts[0]["mu"].as_f64().unwrap() - 0.218).abs() < 1e-12);
    assert!((pts[1]["mu"].as_f64().unwrap() - 0.417).abs() < 1e-12);
}

#[test]
fn curve_writes_csv_png_svg_and_prints_json() {
    let out = temp_dir("curve");
    let o = locodyn()
        .arg("curve")
        .arg(scenario("de10000k.toml"))
        .args(["--json", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "starting_tractive_effort_n",
        "transition_speed_mps",
        "balancing_speed_mps",
        "points",
    ] {
        assert!(j.get(key).is_some(), "{key}");
    }
    let p = &j["points"][0];
    for key in [
        "speed_mps",
        "tractive_effort_n",
        "adhesion_limit_n",
        "power_limit_n",
        "resistance_n",
    ] {
        assert!(p.get(key).is_some(), "{key}");
    }
    assert!(p["power_limit_n"].is_null(), "P/0 is not a number");
    assert!((j["starting_tractive_effort_n"].as_f64().unwrap() - 227.61e3).abs() < 10.0);
    for f in ["curve.csv", "curve.png", "curve.svg", "curve.json"] {
        assert!(out.join(f).metadata().unwrap().len() > 1000, "{f}");
    }
    let csv = std::fs::read_to_string(out.join("curve.csv")).unwrap();
    assert!(csv.starts_with("speed_mps,speed_kmh,tractive_effort_n,adhesion_limit_n,power_limit_n"));
}

fn benchmark(name: &str) -> String {
    format!("{}/../../benchmarks/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn modes_json_and_vary() {
    let o = locodyn()
        .args(["modes", "--json"])
        .arg(benchmark("sd1_open.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let modes = j["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 4);
    for key in [
        "frequency_hz",
        "undamped_frequency_hz",
        "damping_ratio",
        "dominant",
    ] {
        assert!(modes[0].get(key).is_some(), "{key}");
    }
    assert!(j["real_modes"][0]["eigenvalue"].as_f64().unwrap() < 0.0);
    let dir = temp_dir("vary");
    let o = locodyn()
        .args([
            "modes",
            "--json",
            "--vary",
            "drives.axle1.springs[0].stiffness=5 MN m/rad,30 MN m/rad",
            "--plot",
        ])
        .arg(dir.join("f.svg"))
        .arg(benchmark("sd1_open.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = j.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let f = |r: &serde_json::Value| r["modes"][0]["frequency_hz"].as_f64().unwrap();
    assert!(
        f(&rows[1]) > f(&rows[0]),
        "a stiffer coupling raises the first mode"
    );
    assert!(dir.join("f.svg").exists());
}

/// `--vary slip=...` over the operating point: past the adhesion peak the seed-002 drive's
/// rotational mode has negative damping; a bad unit is an error naming the option.
#[test]
fn modes_at_chosen_slip_and_speed() {
    let scenario = format!(
        "{}/../../scenarios/wu_drive.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let o = locodyn()
        .args([
            "modes",
            "--json",
            "--speed",
            "40 km/h",
            "--vary",
            "slip=0.3 m/s,1 m/s",
        ])
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let zeta = |r: &serde_json::Value| {
        r["modes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["dominant"][0] == "k_beta_twist_rad")
            .unwrap()["damping_ratio"]
            .as_f64()
            .unwrap()
    };
    let rows = j.as_array().unwrap();
    assert!(zeta(&rows[0]) > 0.0 && zeta(&rows[1]) < 0.0);
    let o = locodyn()
        .args(["modes", "--traction", "80 m/s"])
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--traction") && e.contains("N"), "{e}");
    // A braking operating point, its value after a space: clap once took "-30 kN" for a flag.
    let o = locodyn()
        .args(["modes", "--json", "--traction", "-30 kN"])
        .arg(benchmark("sd1.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn spectrum_of_a_known_tone() {
    let dir = temp_dir("spectrum");
    let mut csv = String::from("t_s,x\n");
    for k in 0..4000 {
        let t = k as f64 * 5e-4;
        csv += &format!(
            "{t},{}\n",
            2.5 * (2.0 * std::f64::consts::PI * 24.0 * t).sin() + 1.0
        );
    }
    std::fs::write(dir.join("timeseries.csv"), csv).unwrap();
    let o = locodyn()
        .arg("spectrum")
        .arg(&dir)
        .args([
            "--signal", "x", "--from", "0.5 s", "--to", "1.5 s", "--json", "--plot",
        ])
        .arg(dir.join("s.png"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let p = &j["peaks"][0];
    assert!(
        (p["frequency_hz"].as_f64().unwrap() - 24.0).abs() < 0.02,
        "{p}"
    );
    assert!(
        (p["amplitude"].as_f64().unwrap() - 2.5).abs() < 0.025,
        "{p}"
    );
    assert!((j["frequency_resolution_hz"].as_f64().unwrap() - 1.0 / (2001.0 * 5e-4)).abs() < 1e-9);
    let o = locodyn()
        .arg("spectrum")
        .arg(&dir)
        .args(["--signal", "y"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn irregularity_writes_the_columns_with_the_class_variance() {
    let dir = temp_dir("irregularity");
    let file = dir.join("irr.csv");
    let o = locodyn()
        .args([
            "irregularity",
            "--class",
            "5",
            "--length",
            "5km",
            "--seed",
            "1",
            "--out",
        ])
        .arg(&file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&file).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x_m,vertical_m,alignment_m,cross_level_m"
    );
    let v: Vec<f64> = lines
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(v.len(), 20000);
    let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    assert!((rms * 1e3 - 15.63).abs() < 0.03 * 15.63, "{rms}");
    let o = locodyn()
        .args(["irregularity", "--class", "7", "--length", "1 km", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
}

/// The flags of the evaluation commands: a value out of its range is an error naming the
/// flag, the bound and the value in SI units; a negative value reaches our checks (clap would
/// take "-3 mm" for a flag); a wrong argument exits with 1 (invalid input), not clap's 2, which
/// is a numerically failed run's.
#[test]
fn command_flags_out_of_range_are_errors_with_the_bound() {
    let run = |args: &[&str]| {
        let o = locodyn().args(args).output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let dir = temp_dir("flags");
    std::fs::write(dir.join("timeseries.csv"), "t_s,x_m,x\n0,0,1\n1,1,2\n").unwrap();
    let file = |name: &str, text: &str| {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        f.to_str().unwrap().to_string()
    };
    let (zero, gap, design) = (
        file("zero.csv", "creep,force_over_load,speed_mps\n0.01,0.3,0\n"),
        file("gap.csv", "t_s,v\n0,1\n1,nan\n"),
        file("design.csv", "train.initial_speed\n10 m/s\n-5 kg\n"),
    );
    let run_dir = dir.to_str().unwrap();
    let sd1 = benchmark("sd1.toml");
    let patch = ["--a", "6 mm", "--b", "6 mm"];
    let adhesion = |extra: &[&'static str]| [&["adhesion"][..], &patch, extra].concat();
    let refused: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["adhesion", "--a", "0 mm", "--b", "6 mm"],
            "--a \"0 mm\" must be > 0, found 0 m",
        ),
        (
            vec!["adhesion", "--a", "-3 mm", "--b", "6 mm"],
            "--a \"-3 mm\" must be > 0, found -0.003 m",
        ),
        (adhesion(&["--mu0", "-0.3"]), "--mu0 \"-0.3\" must be > 0"),
        (
            adhesion(&["--wheel-load", "0 kN"]),
            "must be > 0, found 0 N",
        ),
        (adhesion(&["--poisson", "0.5"]), "must be below 0.5"),
        (
            vec!["adhesion", "--model", "curve", "--scale", "0"],
            "--scale \"0\" must be > 0",
        ),
        (
            vec!["adhesion", "--model", "hyperbolic", "--k-per-kmh", "-1"],
            "--k-per-kmh must be ≥ 0",
        ),
        (
            vec![
                "irregularity",
                "--class",
                "5",
                "--length",
                "-100 m",
                "--out",
                "x.csv",
            ],
            "--length \"-100 m\" must be > 0",
        ),
        (
            vec![
                "spectrum", run_dir, "--signal", "x", "--from", "10 s", "--to", "5 s",
            ],
            "--to (5 s) must be after --from (10 s)",
        ),
        (
            [&["fit-adhesion", zero.as_str()][..], &patch].concat(),
            "zero.csv:2:3: speed_mps must be > 0, found 0 m/s",
        ),
        // A gap in measured data written as NaN is located, not carried into the deviations.
        (
            vec!["compare", run_dir, gap.as_str(), "--map", "x=v"],
            "gap.csv:3:2: `nan` is not a finite number (v)",
        ),
        (vec!["schema", "--bogus"], "unexpected argument"),
        // A design's bad value names the file's line.
        (
            vec!["sweep", &sd1, "--design", design.as_str()],
            "design.csv:3: run 2 (train.initial_speed=-5 kg) is not a valid scenario",
        ),
        (
            vec!["sweep", &sd1, "--vary", "parameters.x=1", "--jobs", "0"],
            "--jobs 0: give at least 1 parallel run",
        ),
        // A plot that cannot be written fails before the analyses, not after them.
        (
            vec![
                "modes",
                &sd1,
                "--vary",
                "parameters.x=1,2",
                "--plot",
                "modes.gif",
            ],
            "modes.gif: the plot file must end in .png or .svg",
        ),
        (
            vec!["modes", &sd1, "--acceleration", "100 m/s^2"],
            "no steady state at the chosen acceleration, a traction of",
        ),
    ];
    for (args, message) in &refused {
        let (code, out, err) = run(args);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(err.contains(message), "{args:?}: {err}");
        assert_eq!(out, "", "{args:?}: nothing is printed before the error");
    }
    // Braking creep and a train running backwards are values, not flags: F is odd in the creep.
    let (code, out, err) = run(&adhesion(&[
        "--creep",
        "-0.01,0.01",
        "--speed",
        "-10 km/h",
        "--json",
    ]));
    assert_eq!(code, Some(0), "{err}");
    let pts: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f: Vec<f64> = pts
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["force_n"].as_f64().unwrap())
        .collect();
    assert!(f[0] < 0.0 && (f[0] + f[1]).abs() < 1e-9 * f[1], "{f:?}");
    // Six copies of one point determine none of the five parameters.
    let same = file(
        "same.csv",
        &format!("creep,force_over_load\n{}", "0.01,0.3\n".repeat(6)),
    );
    let (code, out, err) = run(&[&["fit-adhesion", same.as_str()][..], &patch].concat());
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        out.matches("(not determined by the data)").count(),
        5,
        "{out}"
    );
    assert_eq!(run(&["--version"]).0, Some(0));
}

/// The shipped ensemble of seed 002's Table 2 is the table's ten conditions, each over the
/// track seeds 1-8 in that order, and its columns are keys the scenario has (`check` with the
/// overrides of its last row, as the sweep would run it).
#[test]
fn the_table2_ensemble_is_the_table_over_eight_track_seeds() {
    let read = |name: &str| std::fs::read_to_string(scenario(name)).unwrap();
    let (table, ensemble) = (
        read("wu_starting_table2.csv"),
        read("wu_starting_table2_ensemble.csv"),
    );
    let mut rows = ensemble.lines();
    let header = rows.next().unwrap();
    assert_eq!(
        header,
        format!("{},track.irregularity.seed", table.lines().next().unwrap())
    );
    let expected: Vec<String> = table
        .lines()
        .skip(1)
        .flat_map(|c| (1..=8).map(move |seed| format!("{c},{seed}")))
        .collect();
    let got: Vec<&str> = rows.collect();
    assert_eq!(got, expected);
    let mut check = locodyn();
    check.arg("check").arg(scenario("wu_starting.toml"));
    for (key, value) in header.split(',').zip(got.last().unwrap().split(',')) {
        check.args(["--set", &format!("{key}={value}")]);
    }
    let o = check.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Runs `locodyn ARGS --out OUT`, sends it Ctrl-C (SIGINT) once OUT/`ready` exists, which the
/// command writes after it has taken over the signal, and waits for it.
#[cfg(unix)]
fn interrupted(args: &[&str], out: &std::path::Path, ready: &str) -> std::process::Output {
    let child = locodyn()
        .args(args)
        .args(["--quiet", "--out"])
        .arg(out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let ready = out.join(ready);
    let start = std::time::Instant::now();
    while !ready.exists() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(ready.exists(), "{} never appeared", ready.display());
    std::thread::sleep(std::time::Duration::from_millis(300));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    child.wait_with_output().unwrap()
}

/// Ctrl-C stops a run where it is and keeps what it computed: the outputs up to then, the
/// summary's stop reason `interrupted`, a ledger that closes, exit code 130; a sweep writes
/// the rows of its runs, the unfinished ones marked, and starts no more.
#[cfg(unix)]
#[test]
fn ctrl_c_stops_a_run_and_a_sweep_and_keeps_what_they_computed() {
    let out = temp_dir("interrupt");
    let start = scenario("wu_starting.toml");
    let o = interrupted(&["run", &start, "--no-report"], &out, "scenario.toml");
    assert_eq!(o.status.code(), Some(130));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("interrupted (Ctrl-C)"), "{stdout}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["stop_reason"], "interrupted");
    let t_end = s["final_time_s"].as_f64().unwrap();
    assert!(t_end > 0.0 && t_end < 20.0, "{t_end}");
    assert!(s["energy_balance_rel_error"].as_f64().unwrap() < 1e-5);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let last_t: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((last_t - t_end).abs() < 1e-9, "{last_t} against {t_end}");

    let table = scenario("wu_starting_table2.csv");
    let sweep = ["sweep", &start, "--design", &table, "--jobs", "1"];
    let o = interrupted(&sweep, &out, "sweep.csv");
    assert_eq!(o.status.code(), Some(130));
    let sweep = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = sweep.lines().skip(1).collect();
    assert_eq!(rows.len(), 10, "{sweep}");
    assert!(rows[0].contains(",interrupted,"), "{}", rows[0]);
    for r in &rows[1..] {
        assert!(r.ends_with("not run: the sweep was interrupted"), "{r}");
    }
}

/// The terminal shows the first three messages of a design check and says how many more
/// summary.json holds: the seed-002 start's six drive modes in the corrugation band.
#[test]
fn the_terminal_shows_a_few_warnings_of_a_check_and_points_to_the_rest() {
    let out = temp_dir("warnings");
    let o = locodyn()
        .args([
            "run",
            &scenario("wu_starting.toml"),
            "--set",
            "stop.time=\"1 s\"",
        ])
        .args(["--quiet", "--no-report", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    let shown = err
        .lines()
        .filter(|l| l.starts_with("warning: rail_corrugation_risk: at the running speed"))
        .count();
    assert_eq!(shown, 3, "{err}");
    assert!(
        err.contains("warning: rail_corrugation_risk: 3 more like these in"),
        "{err}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let check = s["design_checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["check"] == "rail_corrugation_risk")
        .unwrap();
    assert_eq!(check["messages"].as_array().unwrap().len(), 6);
}

/// Every shipped scenario and benchmark file passes `locodyn check`.
#[test]
fn every_shipped_scenario_checks() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut n = 0;
    for dir in ["scenarios", "benchmarks"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let o = locodyn().arg("check").arg(&path).output().unwrap();
                assert!(
                    o.status.success(),
                    "{}: {}",
                    path.display(),
                    String::from_utf8_lossy(&o.stderr)
                );
                n += 1;
            }
        }
    }
    assert!(n >= 12, "only {n} scenario files found");
}

#[test]
fn presets_are_listed_with_their_defaults() {
    let o = locodyn().args(["presets"]).output().unwrap();
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    for p in ["seed000", "seed002", "eu11", "nose_suspended"] {
        assert!(out.contains(p), "{out}");
    }
    let o = locodyn().args(["presets", "seed002"]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("k_beta                       5 MN*m/rad"));
    let o = locodyn().args(["presets", "seed004"]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("seed002"));
}

/// A 2 × 2 sweep: four rows in run order, the same file with one thread or two, the plot of a
/// metric; a design table runs its rows; a bad value stops before any run, naming it.
#[test]
fn sweeps_are_deterministic_and_complete() {
    let scenario = benchmark("sd1_open.toml");
    let sweep = |jobs: &str, dir: &std::path::Path| {
        let o = locodyn()
            .args([
                "sweep",
                "--quiet",
                "--set",
                "stop.time=0.3 s",
                "--vary",
                "drives.axle1.springs[0].stiffness=5 MN*m/rad,8 MN*m/rad",
                "--vary",
                "rail.mu0=0.3,0.4",
                "--metric",
                "final_speed_mps",
                "--jobs",
                jobs,
                "--out",
            ])
            .arg(dir)
            .arg(&scenario)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(dir.join("sweep.csv")).unwrap()
    };
    let (d1, d2) = (temp_dir("sweep1"), temp_dir("sweep2"));
    let a = sweep("1", &d1);
    assert_eq!(a, sweep("2", &d2));
    let lines: Vec<&str> = a.lines().collect();
    assert_eq!(lines.len(), 5);
    assert!(lines[0].starts_with("run,drives.axle1.springs[0].stiffness,rail.mu0,stop_reason"));
    assert!(lines[1].starts_with("1,5 MN*m/rad,0.3,time,"));
    assert!(lines[4].starts_with("4,8 MN*m/rad,0.4,time,"));
    assert!(d1.join("final_speed_mps.svg").exists());

    let design = temp_dir("design").join("design.csv");
    std::fs::write(&design, "rail.mu0,stop.time\n0.35,0.2 s\n0.25,0.3 s\n").unwrap();
    let d3 = temp_dir("sweep3");
    let o = locodyn()
        .args(["sweep", "--quiet", "--design"])
        .arg(&design)
        .arg("--out")
        .arg(&d3)
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(d3.join("sweep.csv")).unwrap();
    assert!(
        csv.lines()
            .nth(2)
            .unwrap()
            .starts_with("2,0.25,0.3 s,time,0.3,"),
        "{csv}"
    );

    let o = locodyn()
        .args(["sweep", "--quiet", "--vary", "rail.mu0=0.3,fast"])
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("run 2"));

    // A metric to draw that sweep.csv lacks fails before any run (it used to after all).
    let out = temp_dir("no_metric");
    let o = locodyn()
        .args([
            "sweep",
            "--quiet",
            "--vary",
            "rail.mu0=0.3,0.25",
            "--metric",
            "speed",
        ])
        .arg("--out")
        .arg(&out)
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--metric `speed`: not a sweep.csv metric"),
        "{err}"
    );
    assert!(!out.join("sweep.csv").exists());
}

/// A "measurement" made from a run itself, every 5th sample with 1 kN added to the force:
/// compared by time and by distance the force differs by 1 kN RMS, the speed by nothing; the
/// time at a distance is the run's; a missing column is an error naming it.
#[test]
fn compare_reports_the_deviation_of_a_shifted_measurement() {
    let dir = temp_dir("compare");
    let o = locodyn()
        .args(["run", "--quiet", "--set", "stop.time=1 s", "--out"])
        .arg(&dir)
        .arg(benchmark("sd1_open.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut rdr = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (it, ix, iv, ff) = (
        col("t_s"),
        col("x_m"),
        col("v_mps"),
        col("tractive_force_total_n"),
    );
    let mut meas = String::from("time,dist,speed,force\n");
    let mut x0 = None;
    for (k, rec) in rdr.records().enumerate() {
        let rec = rec.unwrap();
        let g = |i: usize| rec[i].parse::<f64>().unwrap();
        let x0 = *x0.get_or_insert(g(ix));
        if k % 5 == 0 {
            meas += &format!("{},{},{},{}\n", g(it), g(ix) - x0, g(iv), g(ff) + 1000.0);
        }
    }
    let file = dir.join("measured.csv");
    std::fs::write(&file, meas).unwrap();
    for by in ["time", "distance"] {
        let o = locodyn()
            .arg("compare")
            .arg(&dir)
            .arg(&file)
            .args([
                "--map",
                "tractive_force_total_n=force",
                "--map",
                "v_mps=speed",
                "--by",
                by,
                "--time-column",
                "time",
                "--distance-column",
                "dist",
                "--distance",
                "10 m",
                "--json",
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let rms = |k: usize| j["signals"][k]["rms_difference"].as_f64().unwrap();
        assert!((rms(0) - 1000.0).abs() < 1e-3, "{by}: {}", rms(0));
        assert!(rms(1) < 1e-6, "{by}: {}", rms(1));
        let t = &j["time_at_distance"];
        assert!(
            (t["simulated_s"].as_f64().unwrap() - t["measured_s"].as_f64().unwrap()).abs() < 0.01
        );
        assert!(dir.join("compare_v_mps.svg").exists());
    }
    let o = locodyn()
        .arg("compare")
        .arg(&dir)
        .arg(&file)
        .args(["--map", "v_mps=sped", "--time-column", "time"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no column `sped` (did you mean `speed`?)"));
}

/// `locodyn run` writes a self-contained report (no scripts, no external resources) that
/// headless Chromium renders into a page with content: the screenshot has text and plot lines
/// in many colours, not a blank or an error page. Chromium is Debian's, installed by .ci/run.
#[test]
fn the_report_renders_in_headless_chromium() {
    let dir = temp_dir("report");
    let o = locodyn()
        .args(["run", "--quiet", "--set", "stop.time=1 s", "--out"])
        .arg(&dir)
        .arg(benchmark("sd1.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for section in ["Design checks", "Metrics", "Energy ledger", "Plots", "<svg"] {
        assert!(html.contains(section), "{section}");
    }
    assert!(!html.contains("<script") && !html.contains(" src=") && !html.contains(" href="));
    let png = dir.join("report.png");
    let status = std::process::Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=1100,2400",
        ])
        .arg(format!(
            "--user-data-dir={}",
            dir.join("chromium").display()
        ))
        .arg(format!("--screenshot={}", png.display()))
        .arg(format!("file://{}", dir.join("report.html").display()))
        .output()
        .expect("chromium (Debian's package; .ci/run installs it)");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let decoder = png::Decoder::new(std::fs::File::open(&png).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (1100, 2400));
    let channels = info.color_type.samples();
    let px: Vec<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    let ink = px
        .iter()
        .filter(|p| p[..3].iter().any(|&c| c < 200))
        .count();
    let blue = px.iter().filter(|p| p[2] > 150 && p[0] < 90).count();
    // Text and rules on a white page: a few per cent of dark pixels; the plots' blue lines.
    assert!(ink > px.len() / 100, "ink {ink} of {}", px.len());
    assert!(blue > 1000, "blue {blue}");
}

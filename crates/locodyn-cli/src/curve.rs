//! `locodyn curve SCENARIO`: tractive-effort curve, resistance and load curves, hauling capacity.

use std::io::Write;
use std::path::{Path, PathBuf};

use locodyn::analysis::{drives_left_out, traction_curve, TractionCurve};
use locodyn::scenario::Scenario;
use serde_json::{json, Value};

fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// The JSON object of `--json`.
pub fn to_json(sc: &Scenario, c: &TractionCurve) -> Value {
    let first = |v: &Vec<f64>| v.first().copied().map_or(Value::Null, finite);
    json!({
        "scenario": sc.name,
        "starting_tractive_effort_n": c.starting_tractive_effort_n,
        "transition_speed_mps": c.transition_speed_mps,
        "balancing_speed_mps": c.load_cases.first().and_then(|l| l.balancing_speed_mps),
        "load_cases": c.load_cases.iter().map(|l| json!({
            "name": l.name,
            "balancing_speed_mps": l.balancing_speed_mps,
            "starting_acceleration_mps2": l.starting_acceleration_mps2,
            "max_trailing_mass_kg": l.max_trailing_mass_kg,
            "time_to_speed_s": l.time_to_speed_s,
            "distance_to_speed_m": l.distance_to_speed_m,
        })).collect::<Vec<_>>(),
        "points": c.points.iter().map(|p| json!({
            "speed_mps": p.speed_mps,
            "tractive_effort_n": p.tractive_effort_n,
            "adhesion_limit_n": finite(p.adhesion_limit_n),
            "power_limit_n": finite(p.power_limit_n),
            "braking_limit_n": p.braking_limit_n,
            "resistance_n": first(&p.resistance_n),
            "resistance_per_case_n": p.resistance_n,
            "load_per_case_n": p.load_n,
            "acceleration_reserve_per_case_mps2": p.acceleration_reserve_mps2,
        })).collect::<Vec<_>>(),
    })
}

fn write_csv(path: &Path, sc: &Scenario, c: &TractionCurve) -> std::io::Result<()> {
    let mut w = csv::Writer::from_path(path)?;
    let mut header = vec![
        "speed_mps".to_string(),
        "speed_kmh".into(),
        "tractive_effort_n".into(),
        "adhesion_limit_n".into(),
        "power_limit_n".into(),
        "braking_limit_n".into(),
    ];
    for (k, _) in sc.curve.load_cases.iter().enumerate() {
        header.push(format!("resistance_case{}_n", k + 1));
        header.push(format!("load_case{}_n", k + 1));
        header.push(format!("acceleration_reserve_case{}_mps2", k + 1));
    }
    w.write_record(&header)?;
    for p in &c.points {
        let mut row = vec![
            p.speed_mps.to_string(),
            (p.speed_mps * 3.6).to_string(),
            p.tractive_effort_n.to_string(),
            p.adhesion_limit_n.to_string(),
            p.power_limit_n.to_string(),
            p.braking_limit_n.to_string(),
        ];
        for ((r, l), a) in p
            .resistance_n
            .iter()
            .zip(&p.load_n)
            .zip(&p.acceleration_reserve_mps2)
        {
            row.push(r.to_string());
            row.push(l.to_string());
            row.push(a.to_string());
        }
        w.write_record(&row)?;
    }
    w.flush()
}

/// A series with its points owned: name, points, markers.
type Owned = (String, Vec<(f64, f64)>, bool);

fn plot(path: &Path, sc: &Scenario, c: &TractionCurve) -> Result<(), String> {
    let kn = |f: f64| f / 1e3;
    let line = |get: &dyn Fn(&locodyn::analysis::curve::CurvePoint) -> f64| -> Vec<(f64, f64)> {
        c.points
            .iter()
            .map(|p| (p.speed_mps * 3.6, kn(get(p))))
            .filter(|(_, y)| y.is_finite())
            .collect()
    };
    let te = line(&|p| p.tractive_effort_n);
    let ymax = te.iter().map(|p| p.1).fold(0.0, f64::max) * 1.3;
    let clip =
        |v: Vec<(f64, f64)>| -> Vec<(f64, f64)> { v.into_iter().filter(|p| p.1 <= ymax).collect() };
    let adh = clip(line(&|p| p.adhesion_limit_n));
    let pow = clip(line(&|p| p.power_limit_n));
    let mut owned: Vec<Owned> = vec![
        ("adhesion limit".into(), adh, false),
        ("power limit".into(), pow, false),
    ];
    for (k, case) in sc.curve.load_cases.iter().enumerate() {
        owned.push((
            format!("resistance: {}", case.name),
            line(&|p| p.resistance_n[k]),
            false,
        ));
        if case.starting_acceleration_mps2 > 0.0 {
            owned.push((
                format!(
                    "load ({} m/s^2): {}",
                    case.starting_acceleration_mps2, case.name
                ),
                line(&|p| p.load_n[k]),
                false,
            ));
        }
    }
    // The tractive effort last: on top of the limits it follows.
    owned.push(("tractive effort".into(), te.clone(), false));
    let mut marks = Vec::new();
    if let Some(v) = c.transition_speed_mps {
        let f = te_at(c, v);
        marks.push((
            format!("transition {:.2} km/h", v * 3.6),
            vec![(v * 3.6, kn(f))],
        ));
    }
    for l in &c.load_cases {
        if let Some(v) = l.balancing_speed_mps {
            marks.push((
                format!("balancing {:.1} km/h: {}", v * 3.6, l.name),
                vec![(v * 3.6, kn(te_at(c, v)))],
            ));
        }
    }
    owned.retain(|(_, p, _)| !p.is_empty());
    let mut series: Vec<crate::plot::Series> = owned
        .iter()
        .map(|(n, p, m)| crate::plot::Series {
            name: n.clone(),
            points: p,
            markers: *m,
        })
        .collect();
    for (n, p) in &marks {
        series.push(crate::plot::Series {
            name: n.clone(),
            points: p,
            markers: true,
        });
    }
    crate::plot::chart(
        path,
        &format!("Traction curve: {}", sc.name),
        "speed [km/h]",
        "force [kN]",
        &series,
        crate::plot::Scale::Linear,
        crate::plot::LegendPosition::UpperRight,
    )
}

fn te_at(c: &TractionCurve, v: f64) -> f64 {
    // Linear interpolation on the grid (the marks only need the plot's accuracy).
    let pts = &c.points;
    let i = pts
        .partition_point(|p| p.speed_mps <= v)
        .clamp(1, pts.len() - 1);
    let (a, b) = (&pts[i - 1], &pts[i]);
    let t = (v - a.speed_mps) / (b.speed_mps - a.speed_mps);
    a.tractive_effort_n + t * (b.tractive_effort_n - a.tractive_effort_n)
}

pub fn run(sc: &Scenario, out: Option<PathBuf>, json_out: bool) -> Result<(), String> {
    let c = traction_curve(sc, &sc.curve)?;
    if let Some(names) = drives_left_out(sc) {
        eprintln!(
            "warning: the drive networks ({names}) are not part of the static curve, which counts the traction units only"
        );
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}_curve", sc.name)));
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    write_csv(&out.join("curve.csv"), sc, &c).map_err(|e| format!("curve.csv: {e}"))?;
    plot(&out.join("curve.png"), sc, &c)?;
    plot(&out.join("curve.svg"), sc, &c)?;
    let j = to_json(sc, &c);
    let mut f = std::fs::File::create(out.join("curve.json")).map_err(|e| e.to_string())?;
    f.write_all(serde_json::to_string_pretty(&j).expect("json").as_bytes())
        .map_err(|e| e.to_string())?;
    if json_out {
        println!("{}", serde_json::to_string_pretty(&j).expect("json"));
        return Ok(());
    }
    println!(
        "locodyn {} — traction curve of `{}`",
        locodyn::VERSION,
        sc.name
    );
    println!(
        "  starting tractive effort {:.2} kN",
        c.starting_tractive_effort_n / 1e3
    );
    match c.transition_speed_mps {
        Some(v) => println!("  transition speed (power = adhesion) {:.3} km/h", v * 3.6),
        None => println!("  no transition speed (no power or no adhesion limit in range)"),
    }
    for l in &c.load_cases {
        println!("  load case `{}`:", l.name);
        match l.balancing_speed_mps {
            Some(v) => println!("    balancing speed {:.2} km/h", v * 3.6),
            None => println!("    no balancing speed below the curve's maximum speed"),
        }
        println!(
            "    starting acceleration {:.4} m/s^2",
            l.starting_acceleration_mps2
        );
        if let Some(m) = l.max_trailing_mass_kg {
            println!("    max trailing mass that starts {:.1} t", m / 1e3);
        }
        if let (Some(t), Some(x)) = (l.time_to_speed_s, l.distance_to_speed_m) {
            println!("    to the target speed: {t:.1} s, {x:.1} m");
        }
    }
    println!(
        "{:>10} {:>12} {:>12} {:>12} {:>14}",
        "speed_km/h", "TE_kN", "adhesion_kN", "power_kN", "resistance_kN"
    );
    let every = (c.points.len() / 20).max(1);
    for p in c.points.iter().step_by(every) {
        println!(
            "{:>10.1} {:>12.2} {:>12.2} {:>12.2} {:>14}",
            p.speed_mps * 3.6,
            p.tractive_effort_n / 1e3,
            p.adhesion_limit_n / 1e3,
            p.power_limit_n / 1e3,
            p.resistance_n
                .first()
                .map_or("-".to_string(), |r| format!("{:.2}", r / 1e3))
        );
    }
    println!("  results in {}", out.display());
    Ok(())
}

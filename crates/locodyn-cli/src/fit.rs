//! `locodyn fit-adhesion DATA.csv`: Polach parameters from measured adhesion-creep points.

use std::path::PathBuf;

use clap::Args;
use locodyn::contact::fit::{fit_polach, Bounds, FitPoint, PARAMETER_NAMES};
use locodyn::contact::PolachParameters;
use locodyn::units::Expect;
use serde_json::json;

use crate::adhesion::{positive, PatchArgs};

#[derive(Args)]
pub struct FitArgs {
    /// CSV with a header: `creep` or `slip_velocity_mps`, `force_over_load`, and optionally
    /// `speed_mps` and `wheel_load_n` where they vary from point to point.
    data: PathBuf,
    #[command(flatten)]
    patch: PatchArgs,
    /// Speed of every point without a `speed_mps` column.
    #[arg(long, default_value = "36 km/h", allow_hyphen_values = true)]
    speed: String,
    /// Start from Polach's dry or wet set (other starts are tried too).
    #[arg(long, default_value = "dry")]
    preset: String,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Draw the data and the fitted curves into FILE.png or FILE.svg.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the fitted law as a scenario [contact] section to FILE.toml.
    #[arg(long)]
    snippet: Option<PathBuf>,
}

/// Reads the points; errors name the file, line and column.
fn read_points(
    a: &FitArgs,
    default_speed: f64,
    default_load: f64,
) -> Result<Vec<FitPoint>, String> {
    let name = a.data.display().to_string();
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(&a.data)
        .map_err(|e| format!("{name}: {e}"))?;
    let header = rdr.headers().map_err(|e| format!("{name}: {e}"))?.clone();
    let col = |n: &str| header.iter().position(|h| h == n);
    let (creep, slip) = (col("creep"), col("slip_velocity_mps"));
    let force = col("force_over_load").ok_or_else(|| {
        format!(
            "{name}:1: no column `force_over_load` (columns: {})",
            header.iter().collect::<Vec<_>>().join(", ")
        )
    })?;
    if creep.is_none() && slip.is_none() {
        return Err(format!(
            "{name}:1: give a column `creep` or `slip_velocity_mps`"
        ));
    }
    let (speed, load) = (col("speed_mps"), col("wheel_load_n"));
    let mut out = Vec::new();
    for (row, rec) in rdr.records().enumerate() {
        let line = row + 2;
        let rec = rec.map_err(|e| format!("{name}:{line}: {e}"))?;
        let num = |i: usize| -> Result<f64, String> {
            let cell = rec.get(i).unwrap_or("");
            cell.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "{name}:{line}:{}: `{cell}` is not a number ({} in SI)",
                        i + 1,
                        header.get(i).unwrap_or("?")
                    )
                })
        };
        // Speeds and loads of the rows must be positive: a creep divides by the one and F/Q
        // by the other.
        let positive = |i: usize, e: Expect| -> Result<f64, String> {
            let v = num(i)?;
            match e.sign_violation(v, false) {
                None => Ok(v),
                Some(why) => Err(format!(
                    "{name}:{line}:{}: {} {why}",
                    i + 1,
                    header.get(i).unwrap_or("?")
                )),
            }
        };
        let v = match speed {
            Some(i) => positive(i, Expect::SPEED)?,
            None => default_speed,
        };
        let s = match (creep, slip) {
            (Some(i), _) => num(i)?,
            (None, Some(i)) => num(i)? / v,
            _ => unreachable!("checked above"),
        };
        out.push(FitPoint {
            creep: s,
            speed_mps: v,
            wheel_load_n: match load {
                Some(i) => positive(i, Expect::FORCE)?,
                None => default_load,
            },
            force_over_load: num(force)?,
        });
    }
    Ok(out)
}

pub fn run(a: &FitArgs) -> Result<(), String> {
    let (q, patch) = a.patch.resolve()?;
    let v = positive("speed", &a.speed, Expect::SPEED, false)?;
    let initial = match a.preset.as_str() {
        "dry" => PolachParameters::DRY,
        "wet" => PolachParameters::WET,
        other => return Err(format!("--preset {other}: unknown; dry or wet")),
    };
    let points = read_points(a, v, q)?;
    let r = fit_polach(&points, patch, initial, Bounds::default()).map_err(|e| e.to_string())?;
    let values = [
        r.params.mu0,
        r.params.a_ratio,
        r.params.b_spm,
        r.params.k_a,
        r.params.k_s,
    ];
    if a.json {
        let mut obj = serde_json::Map::new();
        for (k, name) in PARAMETER_NAMES.iter().enumerate() {
            obj.insert(
                name.to_string(),
                json!({"value": values[k], "std_error": r.std_errors[k]}),
            );
        }
        obj.insert("rms".into(), json!(r.rms));
        obj.insert("points".into(), json!(points.len()));
        obj.insert("converged".into(), json!(r.converged));
        obj.insert("termination".into(), json!(r.termination));
        println!("{}", serde_json::to_string_pretty(&obj).expect("json"));
    } else {
        println!(
            "Polach fit to {} points of {} (rms of F/Q {:.5}, {}):",
            points.len(),
            a.data.display(),
            r.rms,
            if r.converged {
                "converged"
            } else {
                "NOT converged"
            }
        );
        for (k, name) in PARAMETER_NAMES.iter().enumerate() {
            let e = r.std_errors[k];
            if e.is_finite() {
                println!("  {name:<8} = {:>10.5} ± {e:.5}", values[k]);
            } else {
                println!(
                    "  {name:<8} = {:>10.5} (not determined by the data)",
                    values[k]
                );
            }
        }
    }
    if let Some(file) = &a.plot {
        plot_fit(file, &points, &r.params, patch)?;
    }
    if let Some(file) = &a.snippet {
        let p = &r.params;
        let text = format!(
            "# Polach parameters fitted by `locodyn fit-adhesion` to {} ({} points, rms of F/Q {:.5}).\n\
             # Standard errors: mu0 {:.2e}, a_ratio {:.2e}, b {:.2e} s/m, k_a {:.2e}, k_s {:.2e}.\n\
             [contact]\nmodel = \"polach\"\nmu0 = {}\na_ratio = {}\nb = \"{} s/m\"\nk_a = {}\nk_s = {}\n\
             semi_axes = {{ a = \"{} m\", b = \"{} m\" }}\nreference_load = \"{} N\"\n\
             shear_modulus = \"{} Pa\"\nc11 = {}\n",
            a.data.display(),
            points.len(),
            r.rms,
            r.std_errors[0],
            r.std_errors[1],
            r.std_errors[2],
            r.std_errors[3],
            r.std_errors[4],
            p.mu0,
            p.a_ratio,
            p.b_spm,
            p.k_a,
            p.k_s,
            patch.a_m,
            patch.b_m,
            q,
            patch.shear_modulus_pa,
            patch.c11
        );
        std::fs::write(file, text).map_err(|e| format!("{}: {e}", file.display()))?;
    }
    if !r.converged {
        return Err(format!("the fit did not converge: {}", r.termination));
    }
    Ok(())
}

/// Data as markers and the fitted curve as a line, for each speed in the data.
fn plot_fit(
    file: &std::path::Path,
    points: &[FitPoint],
    params: &PolachParameters,
    patch: locodyn::contact::PatchStiffness,
) -> Result<(), String> {
    let mut speeds: Vec<f64> = points.iter().map(|p| p.speed_mps).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let model = locodyn::contact::Polach {
        params: *params,
        patch,
        regularisation_speed_mps: 1e-6,
    };
    let (s_min, s_max) = points.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (lo.min(p.creep.max(1e-7)), hi.max(p.creep))
    });
    let mut data = Vec::new();
    let mut fitted = Vec::new();
    for &v in &speeds {
        let here: Vec<&FitPoint> = points.iter().filter(|p| p.speed_mps == v).collect();
        let q = here[0].wheel_load_n;
        data.push(
            here.iter()
                .map(|p| (p.creep, p.force_over_load))
                .collect::<Vec<_>>(),
        );
        fitted.push(
            (0..=200)
                .map(|i| {
                    let s = s_min * (s_max / s_min).powf(i as f64 / 200.0);
                    (s, model.longitudinal(q, s * v, v, 1.0) / q)
                })
                .collect::<Vec<_>>(),
        );
    }
    let mut series = Vec::new();
    for (k, &v) in speeds.iter().enumerate() {
        series.push(crate::plot::Series {
            name: format!("measured, {:.0} km/h", v * 3.6),
            points: &data[k],
            markers: true,
        });
        series.push(crate::plot::Series {
            name: format!("fit, {:.0} km/h", v * 3.6),
            points: &fitted[k],
            markers: false,
        });
    }
    let title = format!(
        "Polach fit: mu0 = {:.3}, A = {:.3}, B = {:.3} s/m, kA = {:.3}, kS = {:.3}",
        params.mu0, params.a_ratio, params.b_spm, params.k_a, params.k_s
    );
    crate::plot::line_chart(
        file,
        &title,
        "creep s [-]",
        "F/Q [-]",
        &series,
        crate::plot::Scale::LogX,
    )
}

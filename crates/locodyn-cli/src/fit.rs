//! `locodyn fit-adhesion DATA.csv`: Polach parameters from measured adhesion-creep points.

use std::path::PathBuf;

use clap::Args;
use locodyn::contact::fit::{fit_polach, Bounds, FitPoint, PARAMETER_NAMES};
use locodyn::contact::PolachParameters;
use locodyn::units::Expect;
use serde_json::json;

use crate::adhesion::{quantity, PatchArgs};

#[derive(Args)]
pub struct FitArgs {
    /// CSV with a header: `creep` or `slip_velocity_mps`, `force_over_load`, and optionally
    /// `speed_mps` and `wheel_load_n` where they vary from point to point.
    data: PathBuf,
    #[command(flatten)]
    patch: PatchArgs,
    /// Speed of every point without a `speed_mps` column.
    #[arg(long, default_value = "36 km/h")]
    speed: String,
    /// Start from Polach's dry or wet set (other starts are tried too).
    #[arg(long, default_value = "dry")]
    preset: String,
    /// Print JSON.
    #[arg(long)]
    json: bool,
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
        let v = match speed {
            Some(i) => num(i)?,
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
                Some(i) => num(i)?,
                None => default_load,
            },
            force_over_load: num(force)?,
        });
    }
    Ok(out)
}

pub fn run(a: &FitArgs) -> Result<(), String> {
    let (q, patch) = a.patch.resolve()?;
    let v = quantity("speed", &a.speed, Expect::SPEED)?;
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
            println!("  {name:<8} = {:>10.5} ± {:.5}", values[k], r.std_errors[k]);
        }
    }
    if !r.converged {
        return Err(format!("the fit did not converge: {}", r.termination));
    }
    Ok(())
}

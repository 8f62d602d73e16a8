//! `locodyn compare RUN_DIR MEASURED.csv --map sim_signal=measured_column ...`: a run against
//! field data, aligned by time or by distance, with seed 000's deviations and a plot per pair.

use std::path::PathBuf;

use clap::Args;
use locodyn::analysis::compare::{deviation, time_at_distance};
use serde_json::json;

#[derive(Args)]
pub struct CompareArgs {
    /// A run's output directory (with timeseries.csv).
    run_dir: PathBuf,
    /// The measurement: a CSV file with a header.
    measured: PathBuf,
    /// A simulated signal and the measured column it is compared with (repeatable).
    #[arg(long, value_name = "SIM=MEASURED", required = true)]
    map: Vec<String>,
    /// Align by "time" (default) or "distance".
    #[arg(long, default_value = "time")]
    by: String,
    /// The measured time column [s] (default t_s).
    #[arg(long, default_value = "t_s")]
    time_column: String,
    /// The measured distance column [m] (default x_m): distance from the start.
    #[arg(long, default_value = "x_m")]
    distance_column: String,
    /// Report the time at which the run and the measurement reach this distance, e.g. "50 m".
    #[arg(long, allow_hyphen_values = true)]
    distance: Option<String>,
    /// Write a plot per pair here (default: RUN_DIR).
    #[arg(long)]
    out: Option<PathBuf>,
    #[arg(long)]
    json: bool,
}

pub fn run(a: &CompareArgs) -> Result<(), String> {
    let by_distance = match a.by.as_str() {
        "time" => false,
        "distance" => true,
        other => return Err(format!("--by `{other}`: write time or distance")),
    };
    let pairs: Vec<(String, String)> = a
        .map
        .iter()
        .map(|m| {
            m.split_once('=')
                .map(|(s, c)| (s.trim().to_string(), c.trim().to_string()))
                .ok_or_else(|| format!("--map `{m}`: expected sim_signal=measured_column"))
        })
        .collect::<Result<_, _>>()?;
    let run_file = a.run_dir.join("timeseries.csv");
    let axis_meas = if by_distance {
        &a.distance_column
    } else {
        &a.time_column
    };
    let mut sim_names = vec!["t_s", "x_m"];
    sim_names.extend(pairs.iter().map(|p| p.0.as_str()));
    let sim = crate::table::read_columns(&run_file, &sim_names)?;
    let mut meas_names = vec![axis_meas.as_str()];
    meas_names.extend(pairs.iter().map(|p| p.1.as_str()));
    let meas = crate::table::read_columns(&a.measured, &meas_names)?;
    let x0 = sim[1].first().copied().unwrap_or(0.0);
    let sim_distance: Vec<f64> = sim[1].iter().map(|x| x - x0).collect();
    let sim_axis = if by_distance { &sim_distance } else { &sim[0] };
    let out = a.out.clone().unwrap_or_else(|| a.run_dir.clone());
    let mut rows = Vec::new();
    for (k, (s, m)) in pairs.iter().enumerate() {
        let d = deviation(sim_axis, &sim[k + 2], &meas[0], &meas[k + 1]).ok_or_else(|| {
            format!(
                "`{s}` and `{m}` do not overlap on the {} axis{}",
                a.by,
                if by_distance {
                    " (or the run's distance is not rising: it rolled back)"
                } else {
                    ""
                }
            )
        })?;
        let sim_pts: Vec<(f64, f64)> = sim_axis
            .iter()
            .copied()
            .zip(sim[k + 2].iter().copied())
            .collect();
        let meas_pts: Vec<(f64, f64)> = meas[0]
            .iter()
            .copied()
            .zip(meas[k + 1].iter().copied())
            .collect();
        let file = out.join(format!("compare_{s}.svg"));
        crate::plot::chart(
            &file,
            &format!("{s} against {m}: RMS difference {:.4e}", d.rms_difference),
            if by_distance {
                "distance [m]"
            } else {
                "time [s]"
            },
            s,
            &[
                crate::plot::Series {
                    name: format!("simulated {s}"),
                    points: &sim_pts,
                    markers: false,
                },
                crate::plot::Series {
                    name: format!("measured {m}"),
                    points: &meas_pts,
                    markers: true,
                },
            ],
            crate::plot::Scale::Linear,
            crate::plot::LegendPosition::UpperRight,
        )?;
        rows.push((s.clone(), m.clone(), d, file));
    }
    let at_distance = match &a.distance {
        None => None,
        Some(text) => {
            let dist =
                crate::adhesion::positive("distance", text, locodyn::units::Expect::LENGTH, false)?;
            let meas_tx = crate::table::read_columns(
                &a.measured,
                &[a.time_column.as_str(), a.distance_column.as_str()],
            )?;
            Some((
                dist,
                time_at_distance(&sim[0], &sim_distance, dist),
                time_at_distance(&meas_tx[0], &meas_tx[1], dist),
            ))
        }
    };
    if a.json {
        let j = json!({
            "by": a.by,
            "signals": rows.iter().map(|(s, m, d, file)| json!({
                "simulated": s,
                "measured": m,
                "samples": d.samples,
                "rms_difference": d.rms_difference,
                "mean_difference": d.mean_difference,
                "max_abs_difference": d.max_abs_difference,
                "simulated_mean": d.simulated_mean,
                "measured_mean": d.measured_mean,
                "plot": file.display().to_string(),
            })).collect::<Vec<_>>(),
            "time_at_distance": at_distance.map(|(d, ts, tm)| json!({
                "distance_m": d, "simulated_s": ts, "measured_s": tm,
            })),
        });
        println!("{}", serde_json::to_string_pretty(&j).expect("json"));
    } else {
        println!(
            "{:>28} {:>28} {:>8} {:>14} {:>14} {:>14} {:>14}",
            "simulated", "measured", "samples", "rms_diff", "mean_diff", "sim_mean", "meas_mean"
        );
        for (s, m, d, _) in &rows {
            println!(
                "{s:>28} {m:>28} {:>8} {:>14.6e} {:>14.6e} {:>14.6e} {:>14.6e}",
                d.samples, d.rms_difference, d.mean_difference, d.simulated_mean, d.measured_mean
            );
        }
        if let Some((d, ts, tm)) = at_distance {
            let show =
                |t: Option<f64>| t.map_or("not reached".to_string(), |t| format!("{t:.3} s"));
            println!(
                "time at {d} m: simulated {}, measured {}",
                show(ts),
                show(tm)
            );
        }
    }
    Ok(())
}

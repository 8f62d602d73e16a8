//! `locodyn sweep SCENARIO --vary path=v1,v2,... [--vary ...] | --design FILE.csv`: runs the
//! cartesian product of the varied values (or the design's rows) in parallel and writes one row
//! of metrics per run to DIR/sweep.csv as the runs finish, in run order, without keeping any
//! run's time series; `--metric NAME` also draws that metric against the first varied value.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::mpsc;

use clap::Args;
use locodyn::sim;

#[derive(Args)]
pub struct SweepArgs {
    scenario: PathBuf,
    /// A scenario value and its values, `path=v1,v2,...` (units as with --set); repeat for a
    /// cartesian product.
    #[arg(long, value_name = "PATH=V1,V2,...")]
    vary: Vec<String>,
    /// Runs listed in a CSV file: one column per path (the header), one row per run.
    #[arg(long, conflicts_with = "vary")]
    design: Option<PathBuf>,
    /// Parallel runs (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Output directory (default: out/<scenario name>_sweep).
    #[arg(long)]
    out: Option<PathBuf>,
    /// A sweep.csv column to draw against the first varied value into DIR/<metric>.svg.
    #[arg(long)]
    metric: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    overrides: crate::Overrides,
}

/// The error column of a run that Ctrl-C kept from starting.
const NOT_RUN: &str = "not run: the sweep was interrupted";

/// The metrics of sweep.csv, after the varied values: deterministic figures of summary.json
/// (its timing is left out, so the same input gives the same file whatever --jobs is).
const METRICS: [&str; 13] = [
    "stop_reason",
    "final_time_s",
    "final_speed_mps",
    "distance_m",
    "max_speed_mps",
    "average_starting_acceleration_mps2",
    "mean_acceleration_mps2",
    "adhesion_utilisation_mean",
    "max_slip_velocity_mps",
    "tractive_force_rms_n",
    "stick_slip_episodes",
    "design_warnings",
    "energy_balance_rel_error",
];

/// The varied paths and, per run, their values.
fn plan(a: &SweepArgs) -> Result<(Vec<String>, Vec<Vec<String>>), String> {
    if let Some(file) = &a.design {
        let name = file.display().to_string();
        let mut rdr = csv::Reader::from_path(file).map_err(|e| format!("{name}: {e}"))?;
        let paths: Vec<String> = rdr
            .headers()
            .map_err(|e| format!("{name}: {e}"))?
            .iter()
            .map(|h| h.trim().to_string())
            .collect();
        let mut runs = Vec::new();
        for (row, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| format!("{name}:{}: {e}", row + 2))?;
            runs.push(rec.iter().map(|c| c.trim().to_string()).collect());
        }
        if runs.is_empty() {
            return Err(format!("{name}: no runs (rows) below the header"));
        }
        return Ok((paths, runs));
    }
    if a.vary.is_empty() {
        return Err("give --vary path=v1,v2,... (repeatable) or --design FILE.csv".into());
    }
    let mut paths = Vec::new();
    let mut lists: Vec<Vec<String>> = Vec::new();
    for v in &a.vary {
        let Some((p, vals)) = v.split_once('=') else {
            return Err(format!("--vary `{v}`: expected path=v1,v2,..."));
        };
        let vals: Vec<String> = vals
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect();
        if vals.is_empty() {
            return Err(format!("--vary `{v}`: no values"));
        }
        paths.push(p.trim().to_string());
        lists.push(vals);
    }
    // The cartesian product, the last path varying fastest.
    let mut runs: Vec<Vec<String>> = vec![Vec::new()];
    for list in &lists {
        runs = runs
            .into_iter()
            .flat_map(|r| {
                list.iter().map(move |v| {
                    let mut r = r.clone();
                    r.push(v.clone());
                    r
                })
            })
            .collect();
    }
    Ok((paths, runs))
}

/// A number as the shortest text that reads back to it, in exponent form when very small or
/// large.
fn number(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// One run's row: the metric values as text, or the reason it could not run.
fn run_one(name: &str, text: &str, set: &[String]) -> Result<Vec<String>, String> {
    let (sc, _) =
        crate::load_text(name, text, set).map_err(|_| "the scenario has errors".to_string())?;
    let r = sim::run_interruptible(&sc, &mut |_| crate::interrupt::flow())
        .map_err(|e| e.to_string())?;
    let s = locodyn::summary::summary(&sc, &r);
    let num = |v: &serde_json::Value| v.as_f64().map_or(String::new(), number);
    let max_slip = s["max_slip_velocity_mps"]
        .as_array()
        .and_then(|a| a.iter().filter_map(|x| x.as_f64()).reduce(f64::max))
        .map_or(String::new(), number);
    let warnings = s["design_checks"]
        .as_array()
        .map_or(0, |a| a.iter().filter(|c| c["status"] == "warning").count());
    Ok(vec![
        s["stop_reason"].as_str().unwrap_or("").to_string(),
        num(&s["final_time_s"]),
        num(&s["final_speed_mps"]),
        num(&s["distance_m"]),
        num(&s["max_speed_mps"]),
        num(&s["average_starting_acceleration_mps2"]),
        num(&s["mean_acceleration_mps2"]),
        num(&s["adhesion_utilisation"]["mean"]),
        max_slip,
        num(&s["tractive_force_rms_n"]),
        num(&s["stick_slip_episodes"]["total"]),
        warnings.to_string(),
        num(&s["energy_balance_rel_error"]),
    ])
}

pub fn run(a: &SweepArgs) -> ExitCode {
    let fail = |e: String| {
        eprintln!("error: {e}");
        ExitCode::from(1)
    };
    let (paths, runs) = match plan(a) {
        Ok(x) => x,
        Err(e) => return fail(e),
    };
    // A metric to draw that sweep.csv does not have fails before any run.
    if let Some(Err(e)) = a.metric.as_deref().map(metric_column) {
        return fail(e);
    }
    if a.jobs == Some(0) {
        return fail("--jobs 0: give at least 1 parallel run (without --jobs, all cores)".into());
    }
    if let Some((i, r)) = runs
        .iter()
        .enumerate()
        .find(|(_, r)| r.len() != paths.len())
    {
        return fail(format!(
            "run {}: {} values for {} paths",
            i + 1,
            r.len(),
            paths.len()
        ));
    }
    let text = match fs::read_to_string(&a.scenario) {
        Ok(t) => t,
        Err(e) => return fail(format!("cannot read {}: {e}", a.scenario.display())),
    };
    let name = a.scenario.display().to_string();
    // Every combination is checked before any runs, so a bad value fails at once.
    let sets: Vec<Vec<String>> = runs
        .iter()
        .map(|vals| {
            let mut s = a.overrides.set.clone();
            s.extend(paths.iter().zip(vals).map(|(p, v)| format!("{p}={v}")));
            s
        })
        .collect();
    let mut scenario_name = String::new();
    for (i, set) in sets.iter().enumerate() {
        match crate::load_text(&name, &text, set) {
            Ok((sc, _)) => scenario_name = sc.name.clone(),
            Err(code) => {
                // A design's run is its row: the line of the file it came from.
                let line = a
                    .design
                    .as_ref()
                    .map_or(String::new(), |d| format!("{}:{}: ", d.display(), i + 2));
                eprintln!(
                    "error: {line}run {} ({}) is not a valid scenario",
                    i + 1,
                    set.join(" ")
                );
                return code;
            }
        }
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/{scenario_name}_sweep")));
    if let Err(e) = fs::create_dir_all(&out) {
        return fail(format!("cannot create {}: {e}", out.display()));
    }
    let file = out.join("sweep.csv");
    let mut w = match fs::File::create(&file) {
        Ok(f) => csv::Writer::from_writer(f),
        Err(e) => return fail(format!("cannot write {}: {e}", file.display())),
    };
    let mut header = vec!["run".to_string()];
    header.extend(paths.iter().cloned());
    header.extend(METRICS.iter().map(|m| m.to_string()));
    header.push("error".into());
    if let Err(e) = w.write_record(&header) {
        return fail(format!("{}: {e}", file.display()));
    }
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
        Ok(p) => p,
        Err(e) => return fail(format!("cannot start {jobs} threads: {e}")),
    };
    let bar = (!a.quiet).then(|| {
        let b = indicatif::ProgressBar::new(runs.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed} {msg}")
                .expect("template"),
        );
        b
    });
    crate::interrupt::install();
    let (tx, rx) = mpsc::channel::<(usize, Result<Vec<String>, String>)>();
    let mut rows_for_plot: Vec<(usize, Vec<String>)> = Vec::new();
    let (mut failed, mut stopped, mut not_run) = (0usize, 0usize, 0usize);
    std::thread::scope(|scope| {
        let (sets, text, name) = (&sets, &text, &name);
        scope.spawn(move || {
            pool.install(|| {
                use rayon::prelude::*;
                (0..sets.len()).into_par_iter().for_each_with(tx, |tx, i| {
                    // After Ctrl-C the runs still to come are not started.
                    let r = if crate::interrupt::requested() {
                        Err(NOT_RUN.to_string())
                    } else {
                        run_one(name, text, &sets[i])
                    };
                    let _ = tx.send((i, r));
                });
            });
        });
        // Rows are written in run order as soon as every earlier run is in.
        let mut pending: BTreeMap<usize, Result<Vec<String>, String>> = BTreeMap::new();
        let mut next = 0usize;
        for (i, r) in rx {
            pending.insert(i, r);
            while let Some(r) = pending.remove(&next) {
                let mut row = vec![(next + 1).to_string()];
                row.extend(runs[next].iter().cloned());
                match r {
                    Ok(m) => {
                        stopped += usize::from(m[0] == "interrupted");
                        row.extend(m.iter().cloned());
                        row.push(String::new());
                        if a.metric.is_some() {
                            rows_for_plot.push((next, m));
                        }
                    }
                    Err(e) => {
                        if e == NOT_RUN {
                            not_run += 1;
                        } else {
                            failed += 1;
                        }
                        row.extend(std::iter::repeat_n(String::new(), METRICS.len()));
                        row.push(e);
                    }
                }
                if let Err(e) = w
                    .write_record(&row)
                    .and_then(|_| w.flush().map_err(Into::into))
                {
                    eprintln!("error: {}: {e}", file.display());
                }
                next += 1;
                if let Some(b) = &bar {
                    b.inc(1);
                }
            }
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if crate::interrupt::requested() {
        eprintln!(
            "interrupted (Ctrl-C): of {} runs {} finished ({failed} failed), {stopped} stopped early (stop_reason `interrupted`), {not_run} not run; the rows are in {}",
            runs.len(),
            runs.len() - stopped - not_run,
            file.display()
        );
        return ExitCode::from(crate::interrupt::EXIT_CODE);
    }
    println!(
        "{} runs ({} failed) on {jobs} threads: {}",
        runs.len(),
        failed,
        file.display()
    );
    if let Some(metric) = &a.metric {
        if let Err(e) = plot(&out, metric, &paths, &runs, &rows_for_plot) {
            return fail(e);
        }
    }
    if failed > 0 {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    }
}

/// The index of `metric` among the sweep.csv metrics.
fn metric_column(metric: &str) -> Result<usize, String> {
    METRICS.iter().position(|m| *m == metric).ok_or_else(|| {
        format!(
            "--metric `{metric}`: not a sweep.csv metric; choose one of {}",
            METRICS.join(", ")
        )
    })
}

/// Draws `metric` against the first varied value, one line per combination of the others.
fn plot(
    out: &Path,
    metric: &str,
    paths: &[String],
    runs: &[Vec<String>],
    rows: &[(usize, Vec<String>)],
) -> Result<(), String> {
    let k = metric_column(metric)?;
    let x_of = |v: &str| locodyn::units::parse_quantity(v).map(|q| q.value).ok();
    let mut lines: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for (i, m) in rows {
        let (Some(x), Ok(y)) = (x_of(&runs[*i][0]), m[k].parse::<f64>()) else {
            continue;
        };
        let label = paths[1..]
            .iter()
            .zip(&runs[*i][1..])
            .map(|(p, v)| format!("{p} = {v}"))
            .collect::<Vec<_>>()
            .join(", ");
        lines.entry(label).or_default().push((x, y));
    }
    let series: Vec<crate::plot::Series> = lines
        .iter()
        .map(|(name, pts)| crate::plot::Series {
            name: if name.is_empty() {
                metric.to_string()
            } else {
                name.clone()
            },
            points: pts,
            markers: true,
        })
        .collect();
    let file = out.join(format!("{metric}.svg"));
    crate::plot::chart(
        &file,
        &format!("{metric} against {}", paths[0]),
        &format!("{} [SI]", paths[0]),
        metric,
        &series,
        crate::plot::Scale::Linear,
        crate::plot::LegendPosition::UpperRight,
    )?;
    println!("plot: {}", file.display());
    Ok(())
}

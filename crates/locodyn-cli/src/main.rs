//! `locodyn`: the command-line front end. A thin layer over the library: it reads files,
//! renders diagnostics, shows progress and writes the outputs.

use std::fs;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

mod adhesion;
mod compare;
mod curve;
mod fit;
mod interrupt;
mod irregularity;
mod plot;
mod report;
mod spectrum;
mod sweep;
mod table;

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use locodyn::scenario::{self, Origin, Override, Scenario, ScenarioError, ScenarioSource};
use locodyn::sim::{self, RunResult, StopReason};
use miette::{LabeledSpan, MietteDiagnostic, NamedSource, Report};

#[derive(Parser)]
#[command(
    name = "locodyn",
    version,
    about = "Simulation of locomotive traction performance"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Clone)]
struct Overrides {
    /// Override a scenario value: `path.to.key=value`, e.g. `vehicles.loco.mass=90t`,
    /// `track.gradients[1].value=6permille`, `parameters.k_beta=5 MN m/rad` (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (the embedded default scenario without SCENARIO).
    ///
    /// Ctrl-C stops the run where it is and writes what it has computed (stop_reason
    /// `interrupted`, exit code 130); a second Ctrl-C quits at once.
    Run {
        scenario: Option<PathBuf>,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        overrides: Overrides,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Do not write DIR/report.html.
        #[arg(long)]
        no_report: bool,
    },
    /// Validate a scenario without running it: the file, and what a run sets up before its
    /// first step (controllers, the steady start, the recorded signals).
    Check {
        scenario: PathBuf,
        #[command(flatten)]
        overrides: Overrides,
    },
    /// Print the JSON Schema of the scenario format.
    Schema,
    /// List the drive presets, or one preset's parameters with their defaults.
    Presets { name: Option<String> },
    /// Modal analysis about the scenario's initial steady state (controllers off).
    Modes {
        scenario: PathBuf,
        /// Print the result as JSON.
        #[arg(long)]
        json: bool,
        /// Repeat over the values of one scenario value: `path=v1,v2,...` (units as with --set),
        /// e.g. `--vary "drives.axle1.springs[0].stiffness=5 MN m/rad,8 MN m/rad"`.
        #[arg(long, value_name = "PATH=V1,V2,...")]
        vary: Option<String>,
        /// With --vary: draw the frequencies against the varied value into FILE.png or .svg.
        #[arg(long)]
        plot: Option<PathBuf>,
        #[command(flatten)]
        point: OperatingPoint,
        #[command(flatten)]
        overrides: Overrides,
    },
    /// Tractive-effort curve, resistance and load curves and hauling capacity of a scenario.
    Curve {
        scenario: PathBuf,
        /// Output directory (default: out/<scenario name>_curve).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the result as JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        overrides: Overrides,
    },
    /// Evaluate a wheel-rail adhesion law: Polach's creep-force curve or an empirical mu(V).
    Adhesion(Box<adhesion::AdhesionArgs>),
    /// Fit Polach's parameters (mu0, A, B, k_A, k_S) to measured adhesion-creep points.
    FitAdhesion(Box<fit::FitArgs>),
    /// Amplitude spectrum of a recorded signal (Hann window, detrended, zero-padded).
    Spectrum(Box<spectrum::SpectrumArgs>),
    /// Track irregularity (vertical profile, alignment, cross-level) from the FRA class PSDs.
    Irregularity(Box<irregularity::IrregularityArgs>),
    /// Runs a scenario over varied values (cartesian product or a design table) in parallel
    /// and writes one row of metrics per run to DIR/sweep.csv.
    ///
    /// Ctrl-C stops the runs under way (their rows say `interrupted`) and starts no more (their
    /// rows say `not run`); exit code 130.
    Sweep(Box<sweep::SweepArgs>),
    /// Compares a run with measured data (by time or distance): deviations and plots.
    Compare(Box<compare::CompareArgs>),
}

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`locodyn ... | head`), as Unix tools do, instead of
    // panicking in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // clap ends a usage error with exit code 2, which is ours for a run that failed
    // numerically: a wrong argument is invalid input (1), help and version succeed (0).
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match cli.command {
        Command::Run {
            scenario,
            out,
            overrides,
            quiet,
            no_report,
        } => cmd_run(scenario.as_deref(), out, &overrides.set, quiet, !no_report),
        Command::Check {
            scenario,
            overrides,
        } => cmd_check(&scenario, &overrides.set),
        Command::Adhesion(args) => match adhesion::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
        Command::Irregularity(args) => match irregularity::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
        Command::Spectrum(args) => match spectrum::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
        Command::FitAdhesion(args) => match fit::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
        Command::Curve {
            scenario,
            out,
            json,
            overrides,
        } => match load(Some(&scenario), &overrides.set) {
            Ok((sc, _)) => match curve::run(&sc, out, json) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(1)
                }
            },
            Err(code) => code,
        },
        Command::Modes {
            scenario,
            json,
            vary: Some(vary),
            plot,
            point,
            overrides,
        } => cmd_modes_vary(
            &scenario,
            &overrides.set,
            &point,
            &vary,
            json,
            plot.as_deref(),
        ),
        Command::Modes {
            scenario,
            json,
            vary: None,
            point,
            overrides,
            ..
        } => {
            let (set, target) = match point.resolve(&overrides.set) {
                Ok(x) => x,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(1);
                }
            };
            match load(Some(&scenario), &set) {
                Ok((sc, _)) => match locodyn::analysis::modes::at_operating_point(&sc, target) {
                    Ok((_, _, m)) => {
                        print_modes(&m, json);
                        ExitCode::SUCCESS
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        ExitCode::from(1)
                    }
                },
                Err(code) => code,
            }
        }
        Command::Presets { name } => {
            use locodyn::scenario::presets::PRESETS;
            match name {
                None => {
                    for p in &PRESETS {
                        println!("{:16} {}", p.name, p.what);
                    }
                    ExitCode::SUCCESS
                }
                Some(n) => match PRESETS.iter().find(|p| p.name == n) {
                    Some(p) => {
                        println!("{}: {}", p.name, p.what);
                        for (k, v) in p.parameters {
                            println!("  {k:28} {v}");
                        }
                        ExitCode::SUCCESS
                    }
                    None => {
                        eprintln!(
                            "error: no drive preset `{n}`; the presets are {}",
                            PRESETS.map(|p| p.name).join(", ")
                        );
                        ExitCode::from(1)
                    }
                },
            }
        }
        Command::Sweep(a) => sweep::run(&a),
        Command::Compare(a) => match compare::run(&a) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
        Command::Schema => {
            println!(
                "{}",
                serde_json::to_string_pretty(&scenario::json_schema()).expect("schema is JSON")
            );
            ExitCode::SUCCESS
        }
    }
}

/// Reads, overrides and validates a scenario, printing every error.
fn load(path: Option<&Path>, set: &[String]) -> Result<(Scenario, ScenarioSource), ExitCode> {
    let (name, text) = match path {
        Some(p) => match fs::read_to_string(p) {
            Ok(t) => (p.display().to_string(), t),
            Err(e) => {
                eprintln!("error: cannot read {}: {e}", p.display());
                return Err(ExitCode::from(1));
            }
        },
        None => (
            "<default scenario>".to_string(),
            locodyn::DEFAULT_SCENARIO.to_string(),
        ),
    };
    load_text(&name, &text, set)
}

/// Loads a scenario's text with overrides, reporting its errors with their source lines.
fn load_text(
    name: &str,
    text: &str,
    set: &[String],
) -> Result<(Scenario, ScenarioSource), ExitCode> {
    let name = name.to_string();
    let mut overrides = Vec::new();
    for s in set {
        match Override::parse(s) {
            Ok(o) => overrides.push(o),
            Err(e) => {
                eprintln!("error: --set {e}");
                return Err(ExitCode::from(1));
            }
        }
    }
    scenario::load(&name, text, overrides).map_err(|errors| {
        for e in &errors {
            report(e, &name, text);
        }
        eprintln!(
            "{} error{} in {name}",
            errors.len(),
            if errors.len() == 1 { "" } else { "s" }
        );
        ExitCode::from(1)
    })
}

/// Prints one scenario error with the offending source line.
fn report(e: &ScenarioError, name: &str, text: &str) {
    let mut d = MietteDiagnostic::new(format!("{}: {}", e.origin, e.message));
    if let Some(h) = &e.help {
        d = d.with_help(h.clone());
    }
    match &e.origin {
        Origin::File { span, .. } => {
            let span = if span.is_empty() && !text.is_empty() {
                span.start.min(text.len() - 1)..span.start.min(text.len() - 1) + 1
            } else {
                span.clone()
            };
            d = d.with_label(LabeledSpan::at(span, "here"));
            let report = Report::new(d).with_source_code(NamedSource::new(name, text.to_string()));
            eprintln!("{report:?}");
        }
        Origin::CommandLine { .. } => eprintln!("{:?}", Report::new(d)),
    }
}

fn modes_json(m: &locodyn::analysis::modes::Modes) -> serde_json::Value {
    serde_json::json!({
        "modes": m.modes.iter().map(|x| serde_json::json!({
            "frequency_hz": x.frequency_hz,
            "undamped_frequency_hz": x.undamped_frequency_hz,
            "damping_ratio": x.damping_ratio,
            "dominant": x.dominant,
        })).collect::<Vec<_>>(),
        "real_modes": m.real_modes.iter().map(|x| serde_json::json!({
            "eigenvalue": x.eigenvalue,
            "dominant": x.dominant,
        })).collect::<Vec<_>>(),
    })
}

/// The operating point of `modes`: without options the scenario's initial steady state.
#[derive(clap::Args, Clone, Debug, Default)]
struct OperatingPoint {
    /// Speed of the operating point (sets train.initial_speed), e.g. "60 km/h".
    #[arg(long, allow_hyphen_values = true)]
    speed: Option<String>,
    /// Sum of the wheels' creep forces, e.g. "300 kN": the motor commands are scaled to give
    /// it and an external load holds the speed (as on a roller rig); negative in braking.
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["slip", "acceleration"])]
    traction: Option<String>,
    /// Mean slip velocity of the wheels, e.g. "0.5 m/s" (beyond the adhesion peak the creep
    /// slope, and the damping it gives, is negative); negative in braking.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "acceleration")]
    slip: Option<String>,
    /// The traction that accelerates the whole train at this rate, e.g. "0.8 m/s^2";
    /// negative for a deceleration.
    #[arg(long, allow_hyphen_values = true)]
    acceleration: Option<String>,
}

impl OperatingPoint {
    /// The overrides with the speed, and the held target.
    fn resolve(
        &self,
        set: &[String],
    ) -> Result<(Vec<String>, Option<locodyn::sim::steady::HeldTarget>), String> {
        use locodyn::sim::steady::HeldTarget;
        use locodyn::units::Expect;
        let mut s = set.to_vec();
        if let Some(v) = &self.speed {
            adhesion::quantity("speed", v, Expect::SPEED)?;
            s.push(format!("train.initial_speed={v}"));
        }
        let accel = Expect {
            dim: locodyn::units::Dim::new(1, 0, -2, 0, 0),
            si_unit: "m/s^2",
            what: "acceleration",
        };
        let target = match (&self.traction, &self.slip, &self.acceleration) {
            (Some(f), _, _) => Some(HeldTarget::Traction(adhesion::quantity(
                "traction",
                f,
                Expect::FORCE,
            )?)),
            (_, Some(w), _) => Some(HeldTarget::Slip(adhesion::quantity(
                "slip",
                w,
                Expect::SPEED,
            )?)),
            (_, _, Some(a)) => Some(HeldTarget::Acceleration(adhesion::quantity(
                "acceleration",
                a,
                accel,
            )?)),
            _ => None,
        };
        Ok((s, target))
    }

    /// With one of its own options set to `value` (for `--vary speed=...` and the like).
    fn with(&self, name: &str, value: &str) -> Option<OperatingPoint> {
        let mut p = self.clone();
        let v = Some(value.to_string());
        match name {
            "speed" => p.speed = v,
            "traction" => (p.traction, p.slip, p.acceleration) = (v, None, None),
            "slip" => (p.traction, p.slip, p.acceleration) = (None, v, None),
            "acceleration" => (p.traction, p.slip, p.acceleration) = (None, None, v),
            _ => return None,
        }
        Some(p)
    }
}

/// `modes --vary path=v1,v2,...`: the modes at each value; the path is a scenario value or one
/// of the operating point's `speed`, `traction`, `slip`, `acceleration`.
fn cmd_modes_vary(
    scenario: &Path,
    set: &[String],
    point: &OperatingPoint,
    vary: &str,
    json: bool,
    plot: Option<&Path>,
) -> ExitCode {
    let Some((path, values)) = vary.split_once('=') else {
        eprintln!("error: --vary `{vary}`: expected path=v1,v2,...");
        return ExitCode::from(1);
    };
    let values: Vec<&str> = values
        .split(',')
        .map(str::trim)
        .filter(|v| !v.is_empty())
        .collect();
    if values.is_empty() {
        eprintln!("error: --vary `{vary}`: no values");
        return ExitCode::from(1);
    }
    // A plot that cannot be written fails before the analyses, not after them.
    if let Some(Err(e)) = plot.map(plot::check_target) {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let mut rows = Vec::new();
    for v in &values {
        let (mut s, p) = match point.with(path.trim(), v) {
            Some(p) => (set.to_vec(), p),
            None => (set.to_vec(), point.clone()),
        };
        if point.with(path.trim(), v).is_none() {
            s.push(format!("{path}={v}"));
        }
        let (s, target) = match p.resolve(&s) {
            Ok(x) => x,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        };
        let (sc, _) = match load(Some(scenario), &s) {
            Ok(x) => x,
            Err(code) => return code,
        };
        match locodyn::analysis::modes::at_operating_point(&sc, target) {
            Ok((_, _, m)) => rows.push((v.to_string(), m)),
            Err(e) => {
                eprintln!("error: {path} = {v}: {e}");
                return ExitCode::from(1);
            }
        }
    }
    if json {
        let j: Vec<_> = rows
            .iter()
            .map(|(v, m)| {
                let mut o = modes_json(m);
                o["value"] = serde_json::json!(v);
                o
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&j).expect("json"));
    } else {
        for (v, m) in &rows {
            let f: Vec<String> = m
                .modes
                .iter()
                .map(|x| format!("{:.3}", x.frequency_hz))
                .collect();
            println!("{path} = {v}: f_d [Hz] = {}", f.join(", "));
        }
    }
    if let Some(file) = plot {
        // x: the varied value in SI where it parses as a quantity, else its index.
        let xs: Vec<f64> = values
            .iter()
            .enumerate()
            .map(|(i, v)| locodyn::units::parse_quantity(v).map_or(i as f64, |q| q.value))
            .collect();
        let n = rows.iter().map(|(_, m)| m.modes.len()).max().unwrap_or(0);
        let lines: Vec<Vec<(f64, f64)>> = (0..n)
            .map(|k| {
                rows.iter()
                    .zip(&xs)
                    .filter_map(|((_, m), x)| m.modes.get(k).map(|md| (*x, md.frequency_hz)))
                    .collect()
            })
            .collect();
        let series: Vec<plot::Series> = lines
            .iter()
            .enumerate()
            .map(|(k, p)| plot::Series {
                name: format!("mode {}", k + 1),
                points: p,
                markers: false,
            })
            .collect();
        if let Err(e) = plot::line_chart(
            file,
            "Natural frequencies",
            &format!("{path} [SI]"),
            "damped frequency [Hz]",
            &series,
            plot::Scale::Linear,
        ) {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    }
    ExitCode::SUCCESS
}

fn print_modes(m: &locodyn::analysis::modes::Modes, json: bool) {
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&modes_json(m)).expect("json")
        );
        return;
    }
    println!(
        "{:>12} {:>14} {:>10}  dominant",
        "f_d [Hz]", "f_0 [Hz]", "zeta"
    );
    for x in &m.modes {
        println!(
            "{:>12.3} {:>14.3} {:>10.4}  {}",
            x.frequency_hz,
            x.undamped_frequency_hz,
            x.damping_ratio,
            locodyn::analysis::modes::listed(&x.dominant)
        );
    }
    for x in &m.real_modes {
        println!(
            "real mode lambda = {:.4} 1/s  {}",
            x.eigenvalue,
            locodyn::analysis::modes::listed(&x.dominant)
        );
    }
}

fn cmd_check(path: &Path, set: &[String]) -> ExitCode {
    match load(Some(path), set) {
        Ok((sc, _)) => {
            // What a run would refuse before its first step: the controllers' set-up, the
            // steady start, the recorded signals' names.
            if let Err(e) = sim::check(&sc) {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
            let mass: f64 = sc.train.vehicles.iter().map(|v| v.mass_kg).sum();
            println!(
                "{}: ok ({} vehicles, {:.1} t, stop at {} s)",
                path.display(),
                sc.train.vehicles.len(),
                mass / 1000.0,
                sc.stop.time_s
            );
            ExitCode::SUCCESS
        }
        Err(code) => code,
    }
}

fn cmd_run(
    path: Option<&Path>,
    out: Option<PathBuf>,
    set: &[String],
    quiet: bool,
    report: bool,
) -> ExitCode {
    let (sc, source) = match load(path, set) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    if let Err(e) = fs::create_dir_all(&out) {
        eprintln!("error: cannot create {}: {e}", out.display());
        return ExitCode::from(1);
    }
    // From here on Ctrl-C stops the run and keeps what it has computed.
    interrupt::install();
    // The resolved scenario goes next to the results before the run, so that it is there even
    // if the run fails.
    if let Err(e) = fs::write(out.join("scenario.toml"), &source.resolved) {
        eprintln!(
            "error: cannot write {}: {e}",
            out.join("scenario.toml").display()
        );
        return ExitCode::from(1);
    }

    let started = Instant::now();
    let mut bar: Option<ProgressBar> = None;
    let t_end = sc.stop.time_s;
    let mut progress = |t: f64| {
        if interrupt::requested() {
            return ControlFlow::Break(());
        }
        if quiet || started.elapsed() < Duration::from_secs(1) {
            return ControlFlow::Continue(());
        }
        let b = bar.get_or_insert_with(|| {
            let b = ProgressBar::new(1000);
            b.set_style(
                ProgressStyle::with_template("{spinner} [{bar:40}] {msg} ({elapsed}, eta {eta})")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            b
        });
        b.set_position((t / t_end * 1000.0) as u64);
        b.set_message(format!("t = {t:.1} s of {t_end} s"));
        ControlFlow::Continue(())
    };
    let result = sim::run_interruptible(&sc, &mut progress);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let summary = locodyn::summary::summary(&sc, &result);
    let written = write_outputs(&out, &summary, &result).and_then(|()| {
        if report {
            fs::write(
                out.join("report.html"),
                report::html(&sc, &result, &summary),
            )
        } else {
            Ok(())
        }
    });
    print_summary(&sc, &result, &out);
    // The design checks' warnings, with their numbers; all of them are in summary.json, the
    // terminal shows the first few of each check (six slip controllers near the same modes
    // gave 23 lines of one check on the seed-002 start).
    const SHOWN: usize = 3;
    for c in summary["design_checks"].as_array().into_iter().flatten() {
        if c["status"] == "warning" {
            let check = c["check"].as_str().unwrap_or("");
            let messages = c["messages"].as_array().map_or(&[][..], Vec::as_slice);
            for m in messages.iter().take(SHOWN) {
                eprintln!("warning: {check}: {}", m.as_str().unwrap_or(""));
            }
            if messages.len() > SHOWN {
                eprintln!(
                    "warning: {check}: {} more like these in {}",
                    messages.len() - SHOWN,
                    out.join("summary.json").display()
                );
            }
        }
    }
    if let Err(e) = written {
        eprintln!("error: cannot write the results: {e}");
        return ExitCode::from(1);
    }
    match &result.stop {
        StopReason::Failure(f) => {
            eprintln!(
                "error: the run failed {f}; the {} samples recorded up to then are in {}",
                result.series.len(),
                out.display()
            );
            ExitCode::from(2)
        }
        StopReason::Interrupted => {
            eprintln!(
                "interrupted at t = {:.3} s: the {} samples recorded up to then are in {}",
                result.final_time_s,
                result.series.len(),
                out.display()
            );
            ExitCode::from(interrupt::EXIT_CODE)
        }
        _ => ExitCode::SUCCESS,
    }
}

fn write_outputs(out: &Path, summary: &serde_json::Value, r: &RunResult) -> std::io::Result<()> {
    let mut f = fs::File::create(out.join("summary.json"))?;
    f.write_all(serde_json::to_string_pretty(summary)?.as_bytes())?;
    f.write_all(b"\n")?;
    let mut w = csv::Writer::from_path(out.join("timeseries.csv"))?;
    w.write_record(&r.series.names)?;
    let mut row: Vec<String> = vec![String::new(); r.series.names.len()];
    for i in 0..r.series.len() {
        for (k, cell) in row.iter_mut().enumerate() {
            *cell = format!("{}", r.series.column_at(k)[i]);
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

fn print_summary(sc: &Scenario, r: &RunResult, out: &Path) {
    let distance = r.final_state[sim::system::X] - r.initial_state[sim::system::X];
    println!("locodyn {} — scenario `{}`", locodyn::VERSION, sc.name);
    let how = match r.stop {
        StopReason::Interrupted => "interrupted (Ctrl-C)".to_string(),
        _ => format!("stopped by {:<8}", r.stop.name()),
    };
    println!(
        "  {how} t = {:.2} s, v = {:.2} km/h, distance = {:.1} m",
        r.final_time_s,
        r.final_state[sim::system::V] * 3.6,
        distance
    );
    println!(
        "  energy: traction {:.3} MJ, resistance {:.3} MJ, curves {:.3} MJ, gravity {:.3} MJ; balance error {:.2e} ({:.1e} J)",
        r.ledger.traction_work_j / 1e6,
        r.ledger.resistance_dissipation_j / 1e6,
        r.ledger.curve_resistance_dissipation_j / 1e6,
        r.ledger.gravity_work_j / 1e6,
        r.ledger.balance_rel_error,
        r.ledger.residual_j
    );
    if !sc.drives.is_empty() {
        let l = &r.ledger;
        println!(
            "  drives: electrical input {:.3} MJ, motor work {:.3} MJ, motor losses {:.3} MJ, converter losses {:.3} MJ, contact {:.3} MJ, dampers {:.3} MJ",
            l.electrical_input_j / 1e6,
            l.motor_work_j / 1e6,
            l.motor_loss_j / 1e6,
            l.converter_loss_j / 1e6,
            l.contact_dissipation_j / 1e6,
            l.damper_dissipation_j / 1e6
        );
    }
    println!(
        "  solver {}: {} steps, {} rhs evaluations, {:.3} s wall, {}x real time",
        sc.solver.method.name(),
        r.stats.steps,
        r.stats.rhs_evaluations,
        r.wall_time_s,
        real_time_factor(r.final_time_s / r.wall_time_s.max(1e-12))
    );
    println!("  results in {}", out.display());
}

/// A real-time factor in whole numbers from 10 on and in two significant digits below, so that
/// a run slower than real time does not read "0x".
fn real_time_factor(f: f64) -> String {
    let decimals = |x: f64| (1.0 - x.log10().floor()).max(0.0) as i32;
    if !(f > 0.0 && f < 10.0) {
        return format!("{f:.0}");
    }
    let scale = 10f64.powi(decimals(f));
    let rounded = (f * scale).round() / scale;
    if rounded >= 10.0 {
        return format!("{rounded:.0}");
    }
    format!("{rounded:.*}", decimals(rounded) as usize)
}

#[cfg(test)]
mod tests {
    use super::real_time_factor;

    #[test]
    fn real_time_factors_keep_two_significant_digits_below_ten() {
        let shown: Vec<String> = [1062.4, 48.0, 9.96, 4.2, 1.0, 0.0995, 0.0044, 0.25, 0.0]
            .into_iter()
            .map(real_time_factor)
            .collect();
        assert_eq!(
            shown,
            ["1062", "48", "10", "4.2", "1.0", "0.10", "0.0044", "0.25", "0"]
        );
    }
}

//! `locodyn spectrum RUN_DIR --signal NAME`: amplitude spectrum of a recorded signal.

use std::path::PathBuf;

use clap::Args;
use locodyn::analysis::spectrum::amplitude_spectrum;
use serde_json::json;

#[derive(Args)]
pub struct SpectrumArgs {
    /// A run's output directory (with timeseries.csv).
    run_dir: PathBuf,
    /// The signal (column of timeseries.csv).
    #[arg(long)]
    signal: String,
    /// Start of the window (default: the first sample), e.g. "4.5 s".
    #[arg(long, allow_hyphen_values = true)]
    from: Option<String>,
    /// End of the window (default: the last sample).
    #[arg(long, allow_hyphen_values = true)]
    to: Option<String>,
    /// Zero padding: the FFT length is at least this many times the window (default 8).
    #[arg(long, default_value_t = 8)]
    padding: usize,
    /// Number of peaks to list.
    #[arg(long, default_value_t = 10)]
    peaks: usize,
    #[arg(long)]
    json: bool,
    /// Draw the spectrum into FILE.png or FILE.svg.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// The spectrum of the signal's time derivative (central differences): an acceleration's
    /// from a recorded speed.
    #[arg(long)]
    derivative: bool,
}

pub fn run(a: &SpectrumArgs) -> Result<(), String> {
    let mut cols =
        crate::table::read_columns(&a.run_dir.join("timeseries.csv"), &["t_s", &a.signal])?;
    let (mut x, t) = (
        cols.pop().expect("two columns"),
        cols.pop().expect("two columns"),
    );
    let name = if a.derivative {
        x = locodyn::analysis::spectrum::derivative(&t, &x);
        format!("d/dt {}", a.signal)
    } else {
        a.signal.clone()
    };
    let time = |s: &Option<String>, default: f64, flag: &str| -> Result<f64, String> {
        match s {
            Some(text) => crate::adhesion::quantity(flag, text, locodyn::units::Expect::TIME),
            None => Ok(default),
        }
    };
    let t0 = time(&a.from, t.first().copied().unwrap_or(0.0), "from")?;
    let t1 = time(&a.to, t.last().copied().unwrap_or(0.0), "to")?;
    if t1 <= t0 {
        return Err(format!(
            "the window is empty: --to ({t1} s) must be after --from ({t0} s)"
        ));
    }
    let s = amplitude_spectrum(&t, &x, t0, t1, a.padding).map_err(|e| e.to_string())?;
    let peaks = s.peaks(a.peaks, 0.01);
    if let Some(file) = &a.plot {
        let pts: Vec<(f64, f64)> = s
            .frequencies_hz
            .iter()
            .copied()
            .zip(s.amplitudes.iter().copied())
            .collect();
        let series = [crate::plot::Series {
            name: name.clone(),
            points: &pts,
            markers: false,
        }];
        crate::plot::chart(
            file,
            &format!("Amplitude spectrum, {:.3}-{:.3} s", t0, t1),
            "frequency [Hz]",
            &format!("amplitude of {name}"),
            &series,
            crate::plot::Scale::LogY,
            crate::plot::LegendPosition::UpperRight,
        )?;
    }
    if a.json {
        let j = json!({
            "signal": a.signal,
            "derivative": a.derivative,
            "from_s": t0,
            "to_s": t1,
            "frequency_resolution_hz": s.resolution_hz,
            "peaks": peaks.iter().map(|p| json!({"frequency_hz": p.frequency_hz, "amplitude": p.amplitude})).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&j).expect("json"));
    } else {
        println!(
            "spectrum of {name} over {:.4}-{:.4} s (resolution {:.4} Hz)",
            t0, t1, s.resolution_hz
        );
        println!("{:>14} {:>16}", "frequency_Hz", "amplitude");
        for p in peaks {
            println!("{:>14.4} {:>16.6e}", p.frequency_hz, p.amplitude);
        }
    }
    Ok(())
}

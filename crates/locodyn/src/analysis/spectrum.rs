//! Amplitude spectra of recorded signals.
//!
//! The window [t0, t1] of a uniformly sampled signal is detrended (least-squares line removed),
//! multiplied by a Hann window, zero-padded to a power of two at least `padding` times its length,
//! and transformed by a real FFT (realfft). The single-sided amplitude is corrected for the
//! window's coherent gain, A_k = 2 |X_k| / Σ w_n, so a sine of amplitude A shows a peak of A. The
//! frequency resolution is 1/T of the window before padding; padding only interpolates the
//! spectrum between those lines. Peaks are the local maxima, largest first, refined by a
//! parabola through the three highest samples.

use realfft::RealFftPlanner;

/// An amplitude spectrum.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    pub frequencies_hz: Vec<f64>,
    pub amplitudes: Vec<f64>,
    /// 1/T of the window before padding.
    pub resolution_hz: f64,
}

/// A peak of a spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    pub frequency_hz: f64,
    pub amplitude: f64,
}

/// Why a spectrum cannot be computed.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumError {
    TooFewSamples(usize),
    /// The samples are not equally spaced (index of the first irregular one).
    NotUniform(usize),
}

impl std::fmt::Display for SpectrumError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SpectrumError::TooFewSamples(n) => write!(f, "{n} samples in the window; a spectrum needs at least 8"),
            SpectrumError::NotUniform(i) => write!(f, "the samples are not equally spaced (sample {i}); record on a fixed output interval"),
        }
    }
}

/// The spectrum of the samples (t, x) with t in [t0, t1].
pub fn amplitude_spectrum(
    t: &[f64],
    x: &[f64],
    t0: f64,
    t1: f64,
    padding: usize,
) -> Result<Spectrum, SpectrumError> {
    let mut idx: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= t0 - 1e-12 && t[i] <= t1 + 1e-12)
        .collect();
    // A run that ends off the output grid records its final instant too: leave it out.
    if idx.len() >= 3 {
        let k = idx.len();
        let (a, b) = (t[idx[k - 2]] - t[idx[k - 3]], t[idx[k - 1]] - t[idx[k - 2]]);
        if (a - b).abs() > 1e-6 * a {
            idx.pop();
        }
    }
    let n = idx.len();
    if n < 8 {
        return Err(SpectrumError::TooFewSamples(n));
    }
    let dt = t[idx[1]] - t[idx[0]];
    for k in 2..n {
        let d = t[idx[k]] - t[idx[k - 1]];
        if (d - dt).abs() > 1e-6 * dt {
            return Err(SpectrumError::NotUniform(idx[k]));
        }
    }
    // Detrend: remove the least-squares line.
    let tm = idx.iter().map(|&i| t[i]).sum::<f64>() / n as f64;
    let xm = idx.iter().map(|&i| x[i]).sum::<f64>() / n as f64;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for &i in &idx {
        sxy += (t[i] - tm) * (x[i] - xm);
        sxx += (t[i] - tm) * (t[i] - tm);
    }
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let len = (n * padding.max(1)).next_power_of_two();
    let mut buf = vec![0.0; len];
    let mut wsum = 0.0;
    for (k, &i) in idx.iter().enumerate() {
        let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64).cos();
        wsum += w;
        buf[k] = w * (x[i] - xm - slope * (t[i] - tm));
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(len);
    let mut out = fft.make_output_vec();
    fft.process(&mut buf, &mut out)
        .expect("buffer lengths from the plan");
    let df = 1.0 / (len as f64 * dt);
    let amplitudes: Vec<f64> = out
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let single = if k == 0 || (len.is_multiple_of(2) && k == len / 2) {
                1.0
            } else {
                2.0
            };
            single * c.norm() / wsum
        })
        .collect();
    Ok(Spectrum {
        frequencies_hz: (0..amplitudes.len()).map(|k| k as f64 * df).collect(),
        amplitudes,
        resolution_hz: 1.0 / (n as f64 * dt),
    })
}

impl Spectrum {
    /// The `count` largest local maxima above `floor` × the largest amplitude.
    pub fn peaks(&self, count: usize, floor: f64) -> Vec<Peak> {
        let a = &self.amplitudes;
        let max = a.iter().copied().fold(0.0, f64::max);
        let mut peaks: Vec<Peak> = (1..a.len().saturating_sub(1))
            .filter(|&k| a[k] > a[k - 1] && a[k] >= a[k + 1] && a[k] >= floor * max)
            .map(|k| {
                // Parabola through the three samples around the maximum.
                let (y0, y1, y2) = (a[k - 1], a[k], a[k + 1]);
                let den = y0 - 2.0 * y1 + y2;
                let d = if den.abs() > 0.0 {
                    0.5 * (y0 - y2) / den
                } else {
                    0.0
                };
                let df = self.frequencies_hz[1] - self.frequencies_hz[0];
                Peak {
                    frequency_hz: self.frequencies_hz[k] + d * df,
                    amplitude: y1 - 0.25 * (y0 - y2) * d,
                }
            })
            .collect();
        peaks.sort_by(|p, q| q.amplitude.total_cmp(&p.amplitude));
        peaks.truncate(count);
        peaks
    }
}

/// The time derivative of a sampled signal by central differences (one-sided at the ends):
/// for a tone of frequency f on a grid of step h the amplitude is scaled by sin(2π f h)/(2π f h)
/// (0.9995 at 24 Hz and h = 1 ms), so an acceleration's spectrum can be taken from a recorded
/// speed.
pub fn derivative(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len().min(x.len());
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            if b == a {
                0.0
            } else {
                (x[b] - x[a]) / (t[b] - t[a])
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signal(
        f: &[(f64, f64)],
        offset: f64,
        trend: f64,
        dt: f64,
        n: usize,
    ) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let x = t
            .iter()
            .map(|&ti| {
                offset
                    + trend * ti
                    + f.iter()
                        .map(|(fr, a)| a * (2.0 * std::f64::consts::PI * fr * ti).sin())
                        .sum::<f64>()
            })
            .collect();
        (t, x)
    }

    #[test]
    fn tones_of_known_amplitude_on_and_off_bin() {
        // 2 s at 1 kHz: resolution 0.5 Hz; 24.0 Hz on a line, 17.3 Hz between lines.
        let (t, x) = signal(&[(24.0, 3.0), (17.3, 1.5)], 10.0, 2.0, 1e-3, 2000);
        let s = amplitude_spectrum(&t, &x, 0.0, 2.0, 8).unwrap();
        assert!((s.resolution_hz - 0.5).abs() < 1e-12);
        let p = s.peaks(2, 0.05);
        assert!((p[0].frequency_hz - 24.0).abs() < 0.01, "{p:?}");
        assert!((p[0].amplitude - 3.0).abs() < 0.01 * 3.0, "{p:?}");
        assert!((p[1].frequency_hz - 17.3).abs() < 0.02, "{p:?}");
        assert!((p[1].amplitude - 1.5).abs() < 0.01 * 1.5, "{p:?}");
    }

    #[test]
    fn the_offset_and_trend_are_removed_and_windows_are_checked() {
        let (t, x) = signal(&[(40.0, 1.0)], 100.0, 50.0, 1e-3, 1000);
        let s = amplitude_spectrum(&t, &x, 0.0, 1.0, 4).unwrap();
        assert!(s.amplitudes[0] < 1e-3, "{}", s.amplitudes[0]);
        assert!((s.peaks(1, 0.1)[0].frequency_hz - 40.0).abs() < 0.02);
        assert_eq!(
            amplitude_spectrum(&t, &x, 0.0, 0.003, 4),
            Err(SpectrumError::TooFewSamples(4))
        );
        let mut t2 = t.clone();
        t2[500] += 1e-4;
        // An irregular last sample (a run's final instant off the grid) is left out.
        let mut t3 = t.clone();
        t3[999] -= 3e-4;
        assert!(amplitude_spectrum(&t3, &x, 0.0, 1.0, 4).is_ok());
        assert_eq!(
            amplitude_spectrum(&t2, &x, 0.0, 1.0, 4),
            Err(SpectrumError::NotUniform(500))
        );
    }

    /// d/dt of A sin(2π f t) has the amplitude 2π f A: the spectrum of the derivative shows it
    /// to the central difference's factor sin(2π f h)/(2π f h).
    #[test]
    fn the_derivative_of_a_tone_has_its_amplitude_times_omega() {
        let h = 1e-3;
        let t: Vec<f64> = (0..4000).map(|k| k as f64 * h).collect();
        let w = 2.0 * std::f64::consts::PI * 24.0;
        let x: Vec<f64> = t.iter().map(|t| 0.3 * (w * t).sin()).collect();
        let d = derivative(&t, &x);
        let s = amplitude_spectrum(&t, &d, 0.0, 3.999, 8).unwrap();
        let p = s.peaks(1, 0.01)[0];
        let expected = 0.3 * w * (w * h).sin() / (w * h);
        assert!((p.frequency_hz - 24.0).abs() < 0.05, "{}", p.frequency_hz);
        assert!(
            (p.amplitude / expected - 1.0).abs() < 1e-3,
            "{} {expected}",
            p.amplitude
        );
    }
}

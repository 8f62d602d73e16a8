//! Comparison of a simulated signal with a measured one (docs/analysis.md, "Measurements"):
//! the simulation is interpolated linearly onto the measured axis (time or distance) where the
//! two overlap, and the deviations seed 000 reports are computed: RMS and mean difference, the
//! largest difference, the means of both, and the time at which each reaches a distance.

/// The deviations of one simulated signal from its measured counterpart.
#[derive(Clone, Debug, PartialEq)]
pub struct Deviation {
    /// Measured samples inside the simulated range.
    pub samples: usize,
    pub rms_difference: f64,
    /// Mean of simulated − measured.
    pub mean_difference: f64,
    pub max_abs_difference: f64,
    pub simulated_mean: f64,
    pub measured_mean: f64,
}

/// The value of (x_i, y_i) at x by linear interpolation, with x rising; None outside the range.
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> Option<f64> {
    let n = x.len().min(y.len());
    if n == 0 || at < x[0] || at > x[n - 1] {
        return None;
    }
    let k = x[..n].partition_point(|&v| v <= at);
    if k == 0 {
        return Some(y[0]);
    }
    if k >= n {
        return Some(y[n - 1]);
    }
    let (x0, x1) = (x[k - 1], x[k]);
    if x1 == x0 {
        return Some(y[k]);
    }
    Some(y[k - 1] + (y[k] - y[k - 1]) * (at - x0) / (x1 - x0))
}

/// The deviation of the simulated (axis, value) from the measured (axis, value); None if they
/// do not overlap or the simulated axis is not rising (a distance axis of a train that rolled
/// back).
pub fn deviation(
    sim_axis: &[f64],
    sim: &[f64],
    meas_axis: &[f64],
    meas: &[f64],
) -> Option<Deviation> {
    if sim_axis.windows(2).any(|w| w[1] < w[0]) {
        return None;
    }
    let pairs: Vec<(f64, f64)> = meas_axis
        .iter()
        .zip(meas)
        .filter_map(|(&a, &m)| interpolate(sim_axis, sim, a).map(|s| (s, m)))
        .collect();
    if pairs.is_empty() {
        return None;
    }
    let n = pairs.len() as f64;
    let d: Vec<f64> = pairs.iter().map(|(s, m)| s - m).collect();
    Some(Deviation {
        samples: pairs.len(),
        rms_difference: (d.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
        mean_difference: d.iter().sum::<f64>() / n,
        max_abs_difference: d.iter().fold(0.0, |a, x| a.max(x.abs())),
        simulated_mean: pairs.iter().map(|p| p.0).sum::<f64>() / n,
        measured_mean: pairs.iter().map(|p| p.1).sum::<f64>() / n,
    })
}

/// The time at which a distance is first reached, from (time, distance) samples.
pub fn time_at_distance(t: &[f64], x: &[f64], distance: f64) -> Option<f64> {
    let k = (1..x.len().min(t.len())).find(|&i| x[i] >= distance && x[i - 1] < distance)?;
    let s = (distance - x[k - 1]) / (x[k] - x[k - 1]);
    Some(t[k - 1] + s * (t[k] - t[k - 1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A simulated ramp against a measurement offset by 0.5 on a coarser, shorter grid: RMS and
    /// mean 0.5, the means differ by it; points outside the simulated range are left out.
    #[test]
    fn an_offset_measurement_has_its_offset_as_deviation() {
        let ts: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
        let sim: Vec<f64> = ts.iter().map(|t| 2.0 * t).collect();
        let tm: Vec<f64> = (0..=12).map(|k| k as f64 * 0.9).collect();
        let meas: Vec<f64> = tm.iter().map(|t| 2.0 * t - 0.5).collect();
        let d = deviation(&ts, &sim, &tm, &meas).unwrap();
        assert_eq!(d.samples, 12);
        assert!((d.rms_difference - 0.5).abs() < 1e-12);
        assert!((d.mean_difference - 0.5).abs() < 1e-12);
        assert!((d.simulated_mean - d.measured_mean - 0.5).abs() < 1e-12);
        assert!(deviation(&[0.0, 2.0, 1.0], &[0.0; 3], &tm, &meas).is_none());
    }

    #[test]
    fn the_time_at_a_distance_is_interpolated() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let x = [0.0, 1.0, 4.0, 9.0];
        assert_eq!(time_at_distance(&t, &x, 2.5), Some(1.5));
        assert_eq!(time_at_distance(&t, &x, 10.0), None);
    }
}

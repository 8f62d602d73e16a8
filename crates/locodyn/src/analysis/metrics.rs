//! The figures of merit of a run that summary.json reports (docs/analysis.md, "Metrics"):
//! average starting acceleration (seed 002's a_v), adhesion utilisation, maximum slip per
//! axle, time and distance to the scenario's speeds, the tractive force's fluctuation,
//! stick-slip episodes and slip-controller cycle frequencies. Each is computed from the recorded
//! time series; one whose signals were not recorded is `None`.

use crate::scenario::Scenario;
use crate::sim::system::V;
use crate::sim::{RunResult, System};

/// The time and distance from the start at which the lead vehicle first reached a speed.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedReached {
    pub speed_mps: f64,
    pub time_s: Option<f64>,
    pub distance_m: Option<f64>,
}

/// The metrics of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// v_end/t_end [m/s²]: seed 002's a_v, "the ratio of the final operating speed of the
    /// locomotive to the simulation time" (its runs start at a low speed, which counts in).
    pub average_starting_acceleration_mps2: f64,
    /// (v_end − v_start)/t_end [m/s²]: the run's mean acceleration, which a_v is only for a
    /// start from rest (SD1, starting at 60 km/h and slowing, has an a_v of 1.64 m/s²).
    pub mean_acceleration_mps2: f64,
    /// Mean over the samples with traction of Σ F / Σ F_available; per axle Σ F_k / Σ F_avail,k
    /// over its samples with traction.
    pub adhesion_utilisation_mean: Option<f64>,
    pub adhesion_utilisation_per_axle: Vec<f64>,
    pub max_slip_velocity_mps: Vec<f64>,
    pub speeds: Vec<SpeedReached>,
    /// RMS of the total tractive force about its mean \[N\].
    pub tractive_force_rms_n: Option<f64>,
    /// Intervals with an axle's slip velocity above the threshold, per axle and in all.
    pub stick_slip_episodes: usize,
    pub stick_slip_episodes_per_axle: Vec<usize>,
    /// Per slip controller: REDUCE entries less one over the time from the first to the last
    /// \[Hz\]; `None` with fewer than two.
    pub controller_cycle_frequency_hz: Vec<(String, Option<f64>)>,
}

/// At most this many samples are used for the available adhesion (a peak search each).
const ADHESION_SAMPLES: usize = 2000;

/// The metrics of run `r` of scenario `sc`.
pub fn metrics(sc: &Scenario, r: &RunResult) -> Metrics {
    let system = System::new(sc);
    let col = |name: &str| r.series.column(name);
    let t = col("t_s").unwrap_or(&[]);
    let v = col("v_mps");
    let axles = system.axles();
    // Per axle: force, slip, load columns.
    let per_axle = |q: &str| -> Vec<Option<&[f64]>> {
        (1..=axles.len())
            .map(|k| col(&format!("axle{k}_{q}")))
            .collect()
    };
    let (forces, slips) = (per_axle("tractive_force_n"), per_axle("slip_velocity_mps"));
    let max_slip_velocity_mps = slips
        .iter()
        .map(|s| {
            s.map_or(f64::NAN, |s| {
                s.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            })
        })
        .collect();
    let threshold = sc.output.slip_episode_threshold_mps;
    let stick_slip_episodes_per_axle: Vec<usize> = slips
        .iter()
        .map(|s| {
            s.map_or(0, |s| {
                (0..s.len())
                    .filter(|&i| s[i] > threshold && (i == 0 || s[i - 1] <= threshold))
                    .count()
            })
        })
        .collect();
    let tractive_force_rms_n = col("tractive_force_total_n")
        .filter(|f| !f.is_empty())
        .map(|f| {
            let mean = f.iter().sum::<f64>() / f.len() as f64;
            (f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f.len() as f64).sqrt()
        });
    let speeds = sc
        .output
        .speeds_mps
        .iter()
        .map(|&target| {
            let reached = v.and_then(|v| {
                let x = col("x_m")?;
                let x0 = *x.first()?;
                (1..v.len())
                    .find(|&i| v[i] >= target && v[i - 1] < target)
                    .map(|i| {
                        let s = (target - v[i - 1]) / (v[i] - v[i - 1]);
                        (
                            t[i - 1] + s * (t[i] - t[i - 1]),
                            x[i - 1] + s * (x[i] - x[i - 1]) - x0,
                        )
                    })
            });
            SpeedReached {
                speed_mps: target,
                time_s: reached.map(|r| r.0),
                distance_m: reached.map(|r| r.1),
            }
        })
        .collect();
    let (util_mean, util_axles) = utilisation(&system, r, &forces);
    let mut cycles = Vec::new();
    for (name, states) in &r.controller_states {
        if !states.contains(&"REDUCE") {
            continue;
        }
        let entries: Vec<f64> = r
            .transitions
            .iter()
            .filter(|tr| &tr.controller == name && tr.to == "REDUCE")
            .map(|tr| tr.time_s)
            .collect();
        let f = (entries.len() >= 2)
            .then(|| (entries.len() - 1) as f64 / (entries[entries.len() - 1] - entries[0]));
        cycles.push((name.clone(), f));
    }
    let t_end = r.final_time_s;
    Metrics {
        average_starting_acceleration_mps2: if t_end > 0.0 {
            r.final_state[V] / t_end
        } else {
            0.0
        },
        mean_acceleration_mps2: if t_end > 0.0 {
            (r.final_state[V] - r.initial_state[V]) / t_end
        } else {
            0.0
        },
        adhesion_utilisation_mean: util_mean,
        adhesion_utilisation_per_axle: util_axles,
        max_slip_velocity_mps,
        speeds,
        tractive_force_rms_n,
        stick_slip_episodes: stick_slip_episodes_per_axle.iter().sum(),
        stick_slip_episodes_per_axle,
        controller_cycle_frequency_hz: cycles,
    }
}

/// The available adhesion of axle `k` at sample i: Σ_w Q_w × (F/Q)_peak(Q_w, v) × rail factor
/// at the wheel (the Polach peak F/Q scales with the friction coefficient).
fn utilisation(
    system: &System,
    r: &RunResult,
    forces: &[Option<&[f64]>],
) -> (Option<f64>, Vec<f64>) {
    let axles = system.axles();
    let col = |name: &str| r.series.column(name);
    let (Some(t), Some(x)) = (col("t_s"), col("x_m")) else {
        return (None, Vec::new());
    };
    let n = t.len();
    if n == 0 || axles.is_empty() || forces.iter().any(|f| f.is_none()) {
        return (None, Vec::new());
    }
    let stride = n.div_ceil(ADHESION_SAMPLES).max(1);
    let mut sum_f = vec![0.0; axles.len()];
    let mut sum_avail = vec![0.0; axles.len()];
    let (mut ratio_sum, mut count) = (0.0, 0usize);
    let train = system.train();
    for i in (0..n).step_by(stride) {
        let (mut f_all, mut a_all) = (0.0, 0.0);
        for (k, (net_index, wheels)) in axles.iter().enumerate() {
            let net = &system.networks()[*net_index];
            let Some(contact) = &net.contact else {
                continue;
            };
            let speed = if net.vehicle == 0 {
                col("v_mps")
            } else {
                col(&format!("vehicle{}_speed_mps", net.vehicle + 1))
            };
            let Some(speed) = speed else { continue };
            let v = speed[i];
            let front = x[i] - train.offsets_m[net.vehicle];
            let mut avail = 0.0;
            for &w in wheels {
                let wheel = &net.wheels[w];
                let load = col(&format!("{}_load_n", wheel.name)).map_or(wheel.load_n, |q| q[i]);
                let factor = net.friction_factor(w, t[i], front, &train.rail, &train.track);
                if load > 0.0 {
                    avail += load * contact.peak_force_over_load(load, v) * factor;
                }
            }
            let f = forces[k].expect("checked")[i];
            if f > 0.0 && avail > 0.0 {
                sum_f[k] += f;
                sum_avail[k] += avail;
            }
            f_all += f;
            a_all += avail;
        }
        if f_all > 0.0 && a_all > 0.0 {
            ratio_sum += f_all / a_all;
            count += 1;
        }
    }
    let per_axle = sum_f
        .iter()
        .zip(&sum_avail)
        .map(|(f, a)| if *a > 0.0 { f / a } else { 0.0 })
        .collect();
    ((count > 0).then(|| ratio_sum / count as f64), per_axle)
}

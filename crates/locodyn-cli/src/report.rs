//! DIR/report.html: one self-contained page (inline CSS and SVG, no scripts, no network) with a
//! run's summary, metrics, energy ledger, design checks and plots.

use std::fmt::Write as _;

use locodyn::analysis::spectrum::amplitude_spectrum;
use locodyn::scenario::Scenario;
use locodyn::sim::RunResult;
use serde_json::Value;

use crate::plot::{svg_string, Scale, Series};

/// At most this many points per plotted line (every k-th sample).
const PLOT_POINTS: usize = 2500;
/// At most this many lines per chart (axles, motors, couplers).
const LINES: usize = 8;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn number(v: &Value) -> String {
    match v {
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if x == x.trunc() && x.abs() < 1e9 {
                format!("{x}")
            } else if x.abs() >= 1e-3 && x.abs() < 1e6 {
                format!("{x:.4}")
            } else {
                format!("{x:.4e}")
            }
        }
        Value::Null => "—".into(),
        Value::String(s) => esc(s),
        Value::Array(a) => a.iter().map(number).collect::<Vec<_>>().join(", "),
        Value::Object(o) => o
            .iter()
            .map(|(k, v)| format!("{}: {}", esc(k), number(v)))
            .collect::<Vec<_>>()
            .join("; "),
        Value::Bool(b) => b.to_string(),
    }
}

/// (t, y) of a recorded column, thinned to the plotting budget.
fn points(r: &RunResult, x: &str, y: &str) -> Option<Vec<(f64, f64)>> {
    let (xs, ys) = (r.series.column(x)?, r.series.column(y)?);
    let stride = xs.len().div_ceil(PLOT_POINTS).max(1);
    Some(
        xs.iter()
            .zip(ys)
            .step_by(stride)
            .map(|(a, b)| (*a, *b))
            .collect(),
    )
}

/// A chart of the named columns against time, if any of them was recorded.
fn chart(
    r: &RunResult,
    title: &str,
    y_label: &str,
    columns: &[(String, String)],
) -> Option<String> {
    let data: Vec<(String, Vec<(f64, f64)>)> = columns
        .iter()
        .filter_map(|(col, label)| points(r, "t_s", col).map(|p| (label.clone(), p)))
        .take(LINES)
        .collect();
    if data.is_empty() {
        return None;
    }
    let series: Vec<Series> = data
        .iter()
        .map(|(name, pts)| Series {
            name: name.clone(),
            points: pts,
            markers: false,
        })
        .collect();
    svg_string(
        title,
        "time [s]",
        y_label,
        &series,
        (900, 420),
        Scale::Linear,
    )
    .ok()
}

/// The columns whose names match `axle{k}_{suffix}` etc. in order, with short labels.
fn numbered(r: &RunResult, prefix: &str, suffix: &str) -> Vec<(String, String)> {
    (1..)
        .map(|k| (format!("{prefix}{k}_{suffix}"), format!("{prefix} {k}")))
        .take_while(|(c, _)| r.series.column(c).is_some())
        .collect()
}

/// Writes the report of run `r` of `sc` with its summary.
pub fn html(sc: &Scenario, r: &RunResult, summary: &Value) -> String {
    let mut h = String::new();
    let s = summary;
    let _ = write!(
        h,
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>locodyn: {name}</title>
<style>
body {{ font-family: "DejaVu Sans", "Helvetica Neue", Arial, sans-serif; margin: 2em auto; max-width: 1000px; color: #1d2733; background: #fff; }}
h1 {{ font-size: 1.6em; margin-bottom: 0.2em; }} h2 {{ font-size: 1.2em; border-bottom: 2px solid #1f77b4; padding-bottom: 0.2em; margin-top: 1.6em; }}
.sub {{ color: #51606f; margin-top: 0; }}
table {{ border-collapse: collapse; width: 100%; margin: 0.5em 0; font-size: 0.92em; }}
td, th {{ border-bottom: 1px solid #d8dee4; padding: 0.3em 0.6em; text-align: left; vertical-align: top; }}
td.n {{ text-align: right; font-variant-numeric: tabular-nums; }}
.passed {{ color: #2c7a2c; font-weight: bold; }} .warning {{ color: #b8510d; font-weight: bold; }} .skipped {{ color: #7a8591; }}
.cards {{ display: flex; flex-wrap: wrap; gap: 0.8em; }}
.card {{ border: 1px solid #d8dee4; border-radius: 6px; padding: 0.6em 1em; min-width: 9em; }}
.card b {{ display: block; font-size: 1.35em; }} .card span {{ color: #51606f; font-size: 0.85em; }}
figure {{ margin: 1em 0; }} svg {{ max-width: 100%; height: auto; }}
</style></head><body>
<h1>{name}</h1><p class="sub">{desc}</p>
"#,
        name = esc(&sc.name),
        desc = esc(&sc.description)
    );
    // Key figures.
    let card = |v: &Value, label: &str, scale: f64, unit: &str| {
        let x = v
            .as_f64()
            .map_or("—".into(), |x| format!("{:.2} {unit}", x * scale));
        format!("<div class=\"card\"><b>{x}</b><span>{label}</span></div>")
    };
    let balance = s["energy_balance_rel_error"]
        .as_f64()
        .map_or("—".into(), |x| format!("{x:.1e}"));
    let _ = writeln!(
        h,
        "<div class=\"cards\">{}{}{}<div class=\"card\"><b>{balance}</b><span>energy balance error</span></div>{}<div class=\"card\"><b>{}</b><span>stop reason</span></div></div>",
        card(&s["final_time_s"], "simulated time", 1.0, "s"),
        card(&s["final_speed_mps"], "final speed", 3.6, "km/h"),
        card(&s["distance_m"], "distance", 1.0, "m"),
        card(&s["real_time_factor"], "× real time", 1.0, ""),
        esc(s["stop_reason"].as_str().unwrap_or("")),
    );
    if let Some(f) = s.get("failure").filter(|f| !f.is_null()) {
        let _ = writeln!(h, "<p class=\"warning\">The run failed: {}</p>", number(f));
    }
    // Design checks.
    h += "<h2>Design checks</h2><table><tr><th>check</th><th>status</th><th>findings</th></tr>\n";
    for c in s["design_checks"].as_array().into_iter().flatten() {
        let status = c["status"].as_str().unwrap_or("");
        let msgs: Vec<String> = c["messages"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|m| esc(m.as_str().unwrap_or("")))
            .collect();
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td class=\"{status}\">{status}</td><td>{}</td></tr>",
            esc(c["check"].as_str().unwrap_or("")),
            msgs.join("<br>")
        );
    }
    h += "</table>\n";
    // Metrics.
    h += "<h2>Metrics</h2><table>\n";
    for key in [
        "average_starting_acceleration_mps2",
        "mean_acceleration_mps2",
        "adhesion_utilisation",
        "max_slip_velocity_mps",
        "time_to_speed_s",
        "distance_to_speed_m",
        "tractive_force_rms_n",
        "stick_slip_episodes",
        "controller_cycle_frequency_hz",
        "max_speed_mps",
        "couplers",
    ] {
        if let Some(v) = s.get(key) {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td class=\"n\">{}</td></tr>",
                esc(key),
                number(v)
            );
        }
    }
    h += "</table>\n";
    // Energy ledger.
    h += "<h2>Energy ledger</h2><table>\n";
    for (k, v) in s["energy_ledger"].as_object().into_iter().flatten() {
        let mj = v
            .as_f64()
            .map_or("—".into(), |x| format!("{:.6} MJ", x / 1e6));
        let _ = writeln!(h, "<tr><td>{}</td><td class=\"n\">{mj}</td></tr>", esc(k));
    }
    h += "</table>\n";
    // Plots.
    h += "<h2>Plots</h2>\n";
    let one = |c: &str, l: &str| vec![(c.to_string(), l.to_string())];
    let mut figures: Vec<Option<String>> = vec![
        chart(r, "Speed", "speed [m/s]", &one("v_mps", "speed")),
        chart(r, "Distance", "position [m]", &one("x_m", "front position")),
        chart(
            r,
            // The limit is a signal only where the traction units have adhesion laws.
            if r.series.column("adhesion_limit_n").is_some() {
                "Tractive force and adhesion limit"
            } else {
                "Tractive force"
            },
            "force [N]",
            &[
                ("tractive_force_total_n".into(), "tractive force".into()),
                ("adhesion_limit_n".into(), "adhesion limit".into()),
            ],
        ),
        chart(
            r,
            "Slip velocity per axle",
            "slip velocity [m/s]",
            &numbered(r, "axle", "slip_velocity_mps"),
        ),
        chart(
            r,
            "Motor torque",
            "torque [N m]",
            &numbered(r, "motor", "torque_nm"),
        ),
        chart(
            r,
            "Coupler forces",
            "force [N] (draft positive)",
            &numbered(r, "coupler", "force_n"),
        ),
    ];
    // The spectrum of the tractive force (the drive's and controllers' frequencies).
    if let (Some(t), Some(f)) = (
        r.series.column("t_s"),
        r.series.column("tractive_force_total_n"),
    ) {
        if t.len() >= 256 {
            if let Ok(sp) = amplitude_spectrum(t, f, t[0], t[t.len() - 1], 4) {
                let pts: Vec<(f64, f64)> = sp
                    .frequencies_hz
                    .iter()
                    .copied()
                    .zip(sp.amplitudes.iter().copied())
                    .filter(|(f, _)| *f <= 200.0)
                    .collect();
                let series = [Series {
                    name: "tractive force".into(),
                    points: &pts,
                    markers: false,
                }];
                figures.push(
                    svg_string(
                        "Amplitude spectrum of the tractive force",
                        "frequency [Hz]",
                        "amplitude [N]",
                        &series,
                        (900, 420),
                        Scale::LogY,
                    )
                    .ok(),
                );
            }
        }
    }
    for f in figures.into_iter().flatten() {
        let _ = writeln!(h, "<figure>{f}</figure>");
    }
    let _ = writeln!(
        h,
        "<p class=\"sub\">locodyn {}, solver {} ({} steps), {} samples.</p>\n</body></html>",
        esc(s["locodyn_version"].as_str().unwrap_or("")),
        esc(s["solver"]["method"].as_str().unwrap_or("")),
        number(&s["steps"]),
        number(&s["samples"])
    );
    h
}

//! Design checks of a run (docs/analysis.md, "Design checks"): controller-drive matching (seed
//! 002: a slip controller cycling at a drive's natural frequency, or at a third or half of it),
//! rail corrugation risk (seed 001: a drive's torsional or vertical mode whose wavelength v/f
//! at the speeds of the run falls in the corrugation band), the Hertz peak pressure against a
//! limit, and the coupling unbalance of seed-001 eq. 3. Each check passes, warns with its numbers
//! or is skipped with the reason.

use super::metrics::Metrics;
use super::modes;
use crate::scenario::{ChecksSettings, Scenario};
use crate::sim::{RunResult, System};

/// The outcome of one check.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    Passed,
    Warning,
    Skipped,
}

impl Status {
    pub fn name(&self) -> &'static str {
        match self {
            Status::Passed => "passed",
            Status::Warning => "warning",
            Status::Skipped => "skipped",
        }
    }
}

/// One check with what it found.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    pub name: &'static str,
    pub status: Status,
    /// One line per finding (warnings), or why it passed or was skipped.
    pub messages: Vec<String>,
}

/// Linearising a system larger than this for its modes is left out of the checks.
const MAX_MODAL_STATES: usize = 400;

/// All modes at the run's initial state, for systems small enough to linearise.
fn initial_modes(system: &System, r: &RunResult) -> Result<modes::Modes, String> {
    if system.len() > MAX_MODAL_STATES {
        return Err(format!(
            "{} states: the modal analysis of the checks stops at {MAX_MODAL_STATES}",
            system.len()
        ));
    }
    Ok(modes::modes(
        system,
        &r.initial_state,
        &system.default_inputs(),
    ))
}

/// The drive's oscillatory modes at the run's initial state (frequency, dominant states).
fn drive_modes(
    system: &System,
    all: &Result<modes::Modes, String>,
) -> Result<Vec<(f64, Vec<String>)>, String> {
    if system.networks().is_empty() {
        return Err("no drives".into());
    }
    let m = all.clone()?;
    let drive_state = |name: &str| {
        system.networks().iter().any(|n| {
            n.nodes
                .iter()
                .any(|x| name == format!("{}_omega_radps", x.name))
                || n.springs
                    .iter()
                    .any(|x| name == format!("{}_twist_rad", x.name))
                || n.masses
                    .iter()
                    .any(|x| name == format!("{}_speed_mps", x.name))
                || n.links
                    .iter()
                    .any(|x| name == format!("{}_deflection_m", x.name))
                || n.wheels
                    .iter()
                    .any(|x| name.starts_with(&format!("{}_", x.name)))
        })
    };
    let mut out: Vec<(f64, Vec<String>)> = m
        .modes
        .into_iter()
        .filter(|x| x.dominant.first().is_some_and(|d| drive_state(d)))
        .map(|x| (x.frequency_hz, x.dominant))
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Identical drives share their modes (one frequency, once per drive): one entry each, with
    // the states of all of them, so that a check warns once.
    let mut merged: Vec<(f64, Vec<String>)> = Vec::with_capacity(out.len());
    for (f, states) in out {
        match merged.last_mut() {
            Some((g, s)) if (f - *g).abs() <= 1e-3 * g.abs() => {
                for st in states {
                    if !s.contains(&st) {
                        s.push(st);
                    }
                }
            }
            _ => merged.push((f, states)),
        }
    }
    Ok(merged)
}

/// Runs every check on run `r` of `sc` with its metrics.
pub fn design_checks(sc: &Scenario, r: &RunResult, metrics: &Metrics) -> Vec<Check> {
    let system = System::new(sc);
    let c = &sc.checks;
    let all = initial_modes(&system, r);
    let modes = drive_modes(&system, &all);
    vec![
        matching(c, &modes, metrics),
        match r.series.column("v_mps") {
            Some(v) => corrugation(c, &modes, v.iter().fold(0.0f64, |a, &x| a.max(x.abs()))),
            None => skipped("rail_corrugation_risk", "v_mps was not recorded".into()),
        },
        pressure(sc, &system, r),
        unbalance(c, &system),
        fixed_step_stability(sc, &all),
        fixed_step_damping(sc, &all),
        energy_balance(sc, r),
    ]
}

/// The largest relative error of the energy ledger a run may close with before the check
/// warns (the mechatronic runs' criterion).
const ENERGY_BALANCE: f64 = 1e-4;

/// The run's energy ledger: its relative error against [`ENERGY_BALANCE`]. A fixed-step
/// method that damps a mode numerically, or whose steps overshoot a stiff component, loses
/// energy the models do not: the ledger is where that shows.
///
/// A residual within the solver's absolute tolerance on energy (`solver.atol` times the
/// ledger's energy scale, the train's kinetic energy at 10 m/s) passes whatever its relative
/// size: a run of a few milliseconds from standstill moves picojoules, and a residual of a
/// fraction of them is rounding, not a ledger that does not close.
fn energy_balance(sc: &Scenario, r: &RunResult) -> Check {
    const NAME: &str = "energy_balance";
    let e = r.ledger.balance_rel_error;
    let residual = r.ledger.residual_j.abs();
    let resolution = sc.solver.atol * r.ledger.energy_scale_j;
    let advice = match sc.solver.method {
        crate::scenario::SolverMethod::Ros2 => {
            "; ros2 damps the modes fixed_step_damping names: try ros2_low_damping, a smaller solver.step or an adaptive method"
        }
        crate::scenario::SolverMethod::Ros2LowDamping => {
            "; ros2_low_damping's stages overshoot stiff low-speed contacts: try ros2, a smaller solver.step or an adaptive method"
        }
        crate::scenario::SolverMethod::Rk4 => {
            "; see fixed_step_stability, a smaller solver.step or an adaptive method"
        }
        _ => "; a tighter solver.rtol shows whether the integration is the cause",
    };
    // Also a NaN error (a failed run) warns: no comparison with it holds.
    if e <= ENERGY_BALANCE {
        return verdict(
            NAME,
            Vec::new(),
            format!(
                "the energy ledger closes with a relative error of {e:.1e}, within {ENERGY_BALANCE:e}"
            ),
        );
    }
    if residual <= resolution {
        return verdict(
            NAME,
            Vec::new(),
            format!(
                "the energy ledger's residual of {residual:.1e} J (a relative error of {e:.1e}) is within the solver's absolute tolerance on energy, {resolution:.1e} J"
            ),
        );
    }
    Check {
        name: NAME,
        status: Status::Warning,
        messages: vec![format!(
            "the energy ledger closes with a relative error of {e:.1e}, above {ENERGY_BALANCE:e} (a residual of {residual:.1e} J){advice}"
        )],
    }
}

/// The largest damping ratio the fixed-step Rosenbrock method may add to a mode before the
/// check warns: of the order of a drive's own damping.
const ROS2_ADDED_DAMPING: f64 = 0.01;

/// The damping ratio that ROS2 (W = J) adds, at step h, to a mode of undamped angular
/// frequency ω and damping ratio ζ: the log decrement per step of the exact solution,
/// Re(λ) h, less that of the method, ln |R(λ h)|, over ω h. R(z) = 1 + 3/2 k1 + 1/2 k2 with
/// k1 = z / (1 − γ z), k2 = (z (1 + k1) − 2 k1) / (1 − γ z), γ of the method
/// ([`crate::scenario::SolverMethod::rosenbrock_gamma`]).
pub fn ros2_added_damping(omega: f64, zeta: f64, h: f64, gamma: f64) -> f64 {
    use nalgebra::Complex;
    let z = Complex::new(-zeta * omega, omega * (1.0 - zeta * zeta).max(0.0).sqrt()) * h;
    let one = Complex::new(1.0, 0.0);
    let k1 = z / (one - z * gamma);
    let k2 = (z * (one + k1) - k1 * 2.0) / (one - z * gamma);
    let r = one + k1 * 1.5 + k2 * 0.5;
    (z.re - r.norm().ln()) / (omega * h)
}

/// With fixed ROS2 steps: L-stable, so no mode blows up, but the oscillatory modes that the
/// step resolves poorly are damped by the method. The check names every mode at the initial
/// state to which ROS2 adds a damping ratio above 0.01, and the step that would keep it below.
fn fixed_step_damping(sc: &Scenario, all: &Result<modes::Modes, String>) -> Check {
    const NAME: &str = "fixed_step_damping";
    let Some(gamma) = sc.solver.method.rosenbrock_gamma() else {
        return skipped(
            NAME,
            "only the fixed-step Rosenbrock methods (ros2, ros2_low_damping) damp modes".into(),
        );
    };
    let method = sc.solver.method.name();
    let m = match all {
        Ok(m) => m,
        Err(e) => return skipped(NAME, e.clone()),
    };
    let h = sc.solver.fixed_step_s;
    let tau = 2.0 * std::f64::consts::PI;
    // Identical drives share their modes: one finding each, with the states of all of them.
    let mut modes: Vec<&modes::Mode> = m.modes.iter().collect();
    modes.sort_by(|a, b| a.undamped_frequency_hz.total_cmp(&b.undamped_frequency_hz));
    let mut merged: Vec<(f64, f64, Vec<String>)> = Vec::new();
    for x in modes {
        match merged.last_mut() {
            Some((f, _, states)) if (x.undamped_frequency_hz - *f).abs() <= 1e-3 * *f => {
                for st in &x.dominant {
                    if !states.contains(st) {
                        states.push(st.clone());
                    }
                }
            }
            _ => merged.push((x.undamped_frequency_hz, x.damping_ratio, x.dominant.clone())),
        }
    }
    let mut findings = Vec::new();
    for (frequency_hz, zeta, dominant) in merged {
        let omega = tau * frequency_hz;
        let added = ros2_added_damping(omega, zeta, h, gamma);
        if added > ROS2_ADDED_DAMPING {
            // The added damping grows with the step: bisection for the step at the limit.
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..50 {
                let mid = 0.5 * (lo + hi);
                if ros2_added_damping(omega, zeta, mid, gamma) > ROS2_ADDED_DAMPING {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            findings.push(format!(
                "{method} with solver.step = {} ms adds a damping ratio of {added:.3} to the mode at {:.2} Hz (its own {:.3}; {}): use solver.step ≤ {:.3} ms to keep it below {ROS2_ADDED_DAMPING}, or an adaptive method, where that mode matters",
                h * 1e3,
                frequency_hz,
                zeta,
                modes::listed(&dominant),
                lo * 1e3
            ));
        }
    }
    verdict(
        NAME,
        findings,
        format!(
            "{method} with solver.step = {} ms adds a damping ratio below {ROS2_ADDED_DAMPING} to every mode at the initial state",
            h * 1e3
        ),
    )
}

/// RK4's stability bound on the real axis, |λ h| < 2.785 (on the imaginary axis 2.83).
const RK4_BOUND: f64 = 2.78;

/// With fixed RK4 steps: the eigenvalues of the linearised system at the run's initial state
/// against RK4's stability region, |λ h| < 2.78. A mode outside it does not always blow up (a
/// saturating creep force chatters instead, docs/kernel.md), so the run may look sane while its
/// ledger shows the chatter; the check says which mode and what step would do.
fn fixed_step_stability(sc: &Scenario, all: &Result<modes::Modes, String>) -> Check {
    const NAME: &str = "fixed_step_stability";
    match sc.solver.method {
        crate::scenario::SolverMethod::Rk4 => {}
        crate::scenario::SolverMethod::Ros2 | crate::scenario::SolverMethod::Ros2LowDamping => {
            return skipped(
                NAME,
                "the Rosenbrock methods are L-stable at any step (fixed_step_damping says what they damp)".into(),
            )
        }
        _ => return skipped(NAME, "an adaptive method controls its own steps".into()),
    }
    let m = match all {
        Ok(m) => m,
        Err(e) => return skipped(NAME, e.clone()),
    };
    let h = sc.solver.fixed_step_s;
    let tau = 2.0 * std::f64::consts::PI;
    let worst = m
        .real_modes
        .iter()
        .map(|x| (x.eigenvalue.abs(), &x.dominant))
        .chain(
            m.modes
                .iter()
                .map(|x| (tau * x.undamped_frequency_hz, &x.dominant)),
        )
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match worst {
        None => skipped(NAME, "no modes".into()),
        Some((lam, dominant)) if lam * h > RK4_BOUND => Check {
            name: NAME,
            status: Status::Warning,
            messages: vec![format!(
                "at the initial state the mode with |λ| = {lam:.0} 1/s ({}) gives |λ h| = {:.1} with solver.step = {} ms, outside RK4's stability (2.78): use solver.step ≤ {:.3} ms or an implicit method (tr_bdf2)",
                modes::listed(dominant),
                lam * h,
                h * 1e3,
                RK4_BOUND / lam * 1e3
            )],
        },
        Some((lam, _)) => Check {
            name: NAME,
            status: Status::Passed,
            messages: vec![format!(
                "the fastest mode at the initial state, |λ| = {lam:.0} 1/s, gives |λ h| = {:.2} < 2.78",
                lam * h
            )],
        },
    }
}

fn skipped(name: &'static str, why: String) -> Check {
    Check {
        name,
        status: Status::Skipped,
        messages: vec![why],
    }
}

fn verdict(name: &'static str, findings: Vec<String>, passed: String) -> Check {
    if findings.is_empty() {
        Check {
            name,
            status: Status::Passed,
            messages: vec![passed],
        }
    } else {
        Check {
            name,
            status: Status::Warning,
            messages: findings,
        }
    }
}

/// A slip controller's cycle frequency f_c, 2 f_c or 3 f_c within the tolerance of a drive mode.
fn matching(
    c: &ChecksSettings,
    modes: &Result<Vec<(f64, Vec<String>)>, String>,
    m: &Metrics,
) -> Check {
    const NAME: &str = "controller_drive_matching";
    let modes = match modes {
        Ok(x) => x,
        Err(e) => return skipped(NAME, e.clone()),
    };
    let cycling: Vec<(&String, f64)> = m
        .controller_cycle_frequency_hz
        .iter()
        .filter_map(|(n, f)| f.map(|f| (n, f)))
        .collect();
    if cycling.is_empty() {
        return skipped(NAME, "no slip controller cycled".into());
    }
    let mut findings = Vec::new();
    for (name, fc) in &cycling {
        for h in 1..=3 {
            let f = h as f64 * fc;
            for (fm, dominant) in modes {
                if ((f - fm) / fm).abs() <= c.matching_tolerance {
                    findings.push(format!(
                        "controller `{name}` cycles at {fc:.2} Hz; {} {f:.2} Hz lies within {:.0} % of the drive mode at {fm:.2} Hz ({})",
                        ["its cycle", "its 2nd harmonic", "its 3rd harmonic"][h - 1],
                        100.0 * c.matching_tolerance,
                        modes::listed(dominant)
                    ));
                }
            }
        }
    }
    verdict(
        NAME,
        findings,
        format!(
            "{} cycling controller(s), no harmonic up to the 3rd within {:.0} % of {} drive mode(s)",
            cycling.len(),
            100.0 * c.matching_tolerance,
            modes.len()
        ),
    )
}

/// A drive mode f whose wavelength v/f at the running speed v (the run's highest) lies in the
/// band. (The speeds of a start sweep every band at walking pace; corrugation grows where trains
/// pass at their running speed, seed 001.)
fn corrugation(
    c: &ChecksSettings,
    modes: &Result<Vec<(f64, Vec<String>)>, String>,
    v: f64,
) -> Check {
    const NAME: &str = "rail_corrugation_risk";
    let modes = match modes {
        Ok(x) => x,
        Err(e) => return skipped(NAME, e.clone()),
    };
    let (w_lo, w_hi) = c.corrugation_band_m;
    let findings = modes
        .iter()
        .filter(|(f, _)| (w_lo..=w_hi).contains(&(v / f)))
        .map(|(f, dominant)| {
            format!(
                "at the running speed {:.1} km/h the drive mode at {f:.2} Hz ({}) has a wavelength of {:.1} mm, inside the corrugation band {:.0}-{:.0} mm",
                3.6 * v,
                modes::listed(dominant),
                1e3 * v / f,
                1e3 * w_lo,
                1e3 * w_hi
            )
        })
        .collect();
    verdict(
        NAME,
        findings,
        format!(
            "no drive mode's wavelength in {:.0}-{:.0} mm at the running speed {:.1} km/h",
            1e3 * w_lo,
            1e3 * w_hi,
            3.6 * v
        ),
    )
}

/// The largest Hertz peak pressure over the wheels, at their largest recorded load.
fn pressure(sc: &Scenario, system: &System, r: &RunResult) -> Check {
    const NAME: &str = "contact_pressure";
    let Some(limit) = sc.checks.max_contact_pressure_pa else {
        return skipped(NAME, "no [checks] max_contact_pressure".into());
    };
    if system.networks().iter().all(|n| n.contact.is_none()) {
        return skipped(NAME, "no [contact]".into());
    }
    let mut worst: Option<(f64, String)> = None;
    for net in system.networks() {
        let Some(law) = &net.contact else { continue };
        for w in &net.wheels {
            let q = r
                .series
                .column(&format!("{}_load_n", w.name))
                .map_or(w.load_n, |c| c.iter().copied().fold(w.load_n, f64::max));
            if let Some(p) = law.peak_pressure_pa(q) {
                if worst.as_ref().is_none_or(|(x, _)| p > *x) {
                    worst = Some((p, w.name.clone()));
                }
            }
        }
    }
    match worst {
        None => skipped(NAME, "the contact law has no contact patch".into()),
        Some((p, wheel)) if p > limit => Check {
            name: NAME,
            status: Status::Warning,
            messages: vec![format!(
                "wheel `{wheel}` reaches a Hertz peak pressure of {:.0} MPa, above the limit of {:.0} MPa",
                p / 1e6,
                limit / 1e6
            )],
        },
        Some((p, wheel)) => Check {
            name: NAME,
            status: Status::Passed,
            messages: vec![format!(
                "largest Hertz peak pressure {:.0} MPa (wheel `{wheel}`), limit {:.0} MPa",
                p / 1e6,
                limit / 1e6
            )],
        },
    }
}

/// A wheel whose coupling unbalance exceeds the share of seed-001 eq. 3.
fn unbalance(c: &ChecksSettings, system: &System) -> Check {
    const NAME: &str = "coupling_unbalance";
    let wheels: Vec<_> = system
        .networks()
        .iter()
        .flat_map(|n| n.wheels.iter())
        .filter(|w| w.unbalance > 0.0)
        .collect();
    if wheels.is_empty() {
        return skipped(NAME, "no wheel with an unbalance".into());
    }
    let findings = wheels
        .iter()
        .filter(|w| w.unbalance > c.max_unbalance)
        .map(|w| {
            format!(
                "wheel `{}`: unbalanced force {:.2} % of the static wheel load ({:.0} N), above {:.2} % (seed 001, eq. 3)",
                w.name,
                100.0 * w.unbalance,
                w.unbalance * w.load_n,
                100.0 * c.max_unbalance
            )
        })
        .collect();
    verdict(
        NAME,
        findings,
        format!(
            "{} wheel(s) with unbalance, none above {:.2} % of the static load",
            wheels.len(),
            100.0 * c.max_unbalance
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::SolverMethod;

    fn metrics_with(cycle_hz: f64) -> Metrics {
        Metrics {
            average_starting_acceleration_mps2: 0.0,
            mean_acceleration_mps2: 0.0,
            adhesion_utilisation_mean: None,
            adhesion_utilisation_per_axle: Vec::new(),
            max_slip_velocity_mps: Vec::new(),
            speeds: Vec::new(),
            tractive_force_rms_n: None,
            stick_slip_episodes: 0,
            stick_slip_episodes_per_axle: Vec::new(),
            controller_cycle_frequency_hz: vec![("wsc".into(), Some(cycle_hz))],
        }
    }

    /// Seed 002's bad matching: a 5.6 Hz cycle whose 3rd harmonic (16.8 Hz) lies within 10 % of
    /// a 17 Hz drive mode; a 30 Hz mode is clear of 5.6, 11.2 and 16.8 Hz.
    #[test]
    fn a_controller_harmonic_near_a_drive_mode_warns() {
        let c = ChecksSettings::default();
        let near = Ok(vec![(17.0, vec!["k_beta_twist_rad".to_string()])]);
        let check = matching(&c, &near, &metrics_with(5.6));
        assert_eq!(check.status, Status::Warning);
        assert!(
            check.messages[0].contains("3rd harmonic 16.80 Hz"),
            "{:?}",
            check.messages
        );
        let far = Ok(vec![(30.0, vec!["k_beta_twist_rad".to_string()])]);
        assert_eq!(
            matching(&c, &far, &metrics_with(5.6)).status,
            Status::Passed
        );
    }

    /// λ = v/f: at 20 m/s a 300 Hz mode has 66.7 mm, inside 25-80 mm; a 30 Hz mode 667 mm.
    #[test]
    fn a_mode_with_a_corrugation_wavelength_at_the_running_speed_warns() {
        let c = ChecksSettings::default();
        let m = Ok(vec![(300.0, vec!["gear_mesh_twist_rad".to_string()])]);
        let check = corrugation(&c, &m, 20.0);
        assert_eq!(check.status, Status::Warning);
        assert!(
            check.messages[0].contains("wavelength of 66.7 mm"),
            "{:?}",
            check.messages
        );
        let low = Ok(vec![(30.0, vec!["axle_twist_rad".to_string()])]);
        assert_eq!(corrugation(&c, &low, 20.0).status, Status::Passed);
    }

    /// ROS2 steps on the oscillator x'' + 2 ζ ω x' + ω² x = 0 in real arithmetic (2 × 2 solves
    /// with W = J), its amplitude after N steps against exp(−(ζ + ζ_added) ω N h).
    #[test]
    fn the_added_damping_is_what_ros2_steps_do_to_an_oscillator() {
        let cases = [(66.0, 0.02, 1e-3), (291.0, 0.013, 1e-3), (24.0, 0.05, 1e-3)];
        for method in [SolverMethod::Ros2, SolverMethod::Ros2LowDamping] {
            let gamma = method.rosenbrock_gamma().expect("Rosenbrock");
            for (f_hz, zeta, h) in cases {
                oscillator_damping(gamma, f_hz, zeta, h);
            }
        }
        // What the two do to seed 002's 291 Hz gear mesh at 1 ms (docs/kernel.md).
        let omega = 2.0 * std::f64::consts::PI * 291.0;
        let gamma = |m: SolverMethod| m.rosenbrock_gamma().expect("Rosenbrock");
        let heavy = ros2_added_damping(omega, 0.013, 1e-3, gamma(SolverMethod::Ros2));
        let light = ros2_added_damping(omega, 0.013, 1e-3, gamma(SolverMethod::Ros2LowDamping));
        assert!(
            (0.4..0.5).contains(&heavy) && (0.01..0.02).contains(&light),
            "{heavy} {light}"
        );
    }

    /// One oscillator stepped by ROS2 with γ against its exact solution.
    fn oscillator_damping(gamma: f64, f_hz: f64, zeta: f64, h: f64) {
        let omega = 2.0 * std::f64::consts::PI * f_hz;
        let j = [[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]];
        // M = I − γ h J and its inverse.
        let m = [
            [1.0 - gamma * h * j[0][0], -gamma * h * j[0][1]],
            [-gamma * h * j[1][0], 1.0 - gamma * h * j[1][1]],
        ];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let solve = |b: [f64; 2]| {
            [
                (m[1][1] * b[0] - m[0][1] * b[1]) / det,
                (m[0][0] * b[1] - m[1][0] * b[0]) / det,
            ]
        };
        let f = |y: [f64; 2]| {
            [
                j[0][0] * y[0] + j[0][1] * y[1],
                j[1][0] * y[0] + j[1][1] * y[1],
            ]
        };
        // The mode's energy norm, ω² x² + v², decays as exp(−2 (ζ + ζ_added) ω t).
        let energy = |y: [f64; 2]| omega * omega * y[0] * y[0] + y[1] * y[1];
        let predicted = ros2_added_damping(omega, zeta, h, gamma);
        // About five decay times.
        let steps = (5.0 / ((zeta + predicted) * omega * h)) as usize;
        let mut y = [1.0, 0.0];
        for _ in 0..steps {
            let k1 = solve(f(y));
            let fy = f([y[0] + h * k1[0], y[1] + h * k1[1]]);
            let k2 = solve([fy[0] - 2.0 * k1[0], fy[1] - 2.0 * k1[1]]);
            y = [
                y[0] + h * (1.5 * k1[0] + 0.5 * k2[0]),
                y[1] + h * (1.5 * k1[1] + 0.5 * k2[1]),
            ];
        }
        let t = steps as f64 * h;
        // Against the exact solution at t, whose energy norm ripples with the phase as the
        // method's does: x = e^(−ζωt) (cos ω_d t + ζω/ω_d sin ω_d t), v = −ω²/ω_d e^(−ζωt) sin ω_d t.
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let decay = (-zeta * omega * t).exp();
        let exact = [
            decay * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin()),
            -omega * omega / wd * decay * (wd * t).sin(),
        ];
        let measured = -(energy(y) / energy(exact)).ln() / (2.0 * omega * t);
        assert!(
            (measured - predicted).abs() < 0.02 * predicted.abs() + 1e-4,
            "γ {gamma}, {f_hz} Hz: measured {measured}, predicted {predicted}"
        );
    }
}

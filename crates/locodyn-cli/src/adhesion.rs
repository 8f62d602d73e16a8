//! `locodyn adhesion`: evaluate a contact law for a user, as a table or JSON.

use clap::Args;
use locodyn::contact::{
    self, AdhesionLaw, ContactGeometry, ContactLaw, FrictionCurve, HertzContact,
    KalkerCoefficients, Material, PatchStiffness, Polach, PolachParameters,
};
use locodyn::units::Expect;
use serde_json::json;

#[derive(Args)]
pub struct AdhesionArgs {
    /// polach, curve (seed-000 tabulated), curtius-kniffler, kother, nouvion, hyperbolic,
    /// tbt-ss, tbt-df4
    #[arg(long, default_value = "polach")]
    model: String,
    /// Polach parameter set: dry or wet (single parameters below override it).
    #[arg(long, default_value = "dry")]
    preset: String,
    #[arg(long, allow_hyphen_values = true)]
    mu0: Option<String>,
    /// Polach's A = mu_inf/mu0.
    #[arg(long, allow_hyphen_values = true)]
    a_ratio: Option<String>,
    /// Polach's B, e.g. "0.6 s/m".
    #[arg(long = "b-decay", allow_hyphen_values = true)]
    b_decay: Option<String>,
    #[arg(long, allow_hyphen_values = true)]
    k_a: Option<String>,
    #[arg(long, allow_hyphen_values = true)]
    k_s: Option<String>,
    #[command(flatten)]
    patch: PatchArgs,
    /// Speeds, comma-separated, e.g. "36 km/h, 100 km/h".
    #[arg(long, allow_hyphen_values = true, default_value = "60 km/h")]
    speed: String,
    /// Creeps, comma-separated (default: a logarithmic sweep 1e-4 ... 0.3).
    #[arg(long, allow_hyphen_values = true)]
    creep: Option<String>,
    /// Slip velocities, comma-separated, e.g. "0.1 m/s, 1 m/s".
    #[arg(long, allow_hyphen_values = true)]
    slip_velocity: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Read the contact law from the [contact] section of a TOML file (a snippet or a whole
    /// scenario) instead of the flags.
    #[arg(long)]
    contact: Option<std::path::PathBuf>,
    /// With --model curve: the seed-000 curve, dry or wet.
    #[arg(long, default_value = "dry")]
    curve: String,
    /// With --model curve: scale factor on mu.
    #[arg(long, allow_hyphen_values = true, default_value = "1")]
    scale: String,
    /// With --model curve: stretch of the slip-velocity argument.
    #[arg(long, allow_hyphen_values = true, default_value = "1")]
    stretch: String,
    /// Draw the curve(s) into FILE.png or FILE.svg.
    #[arg(long)]
    plot: Option<std::path::PathBuf>,
    /// Polach's coefficient of a hyperbolic law mu0/(1 + k V), per km/h.
    #[arg(long, allow_hyphen_values = true, default_value = "0.0")]
    k_per_kmh: f64,
}

/// The contact patch: semi-axes, or the Hertz geometry; the material.
#[derive(Args)]
pub struct PatchArgs {
    /// Wheel load, e.g. "105 kN".
    #[arg(long, allow_hyphen_values = true, default_value = "105 kN")]
    pub wheel_load: String,
    /// Semi-axis in the rolling direction, e.g. "6 mm" (or give the Hertz geometry).
    #[arg(long, allow_hyphen_values = true)]
    a: Option<String>,
    /// Lateral semi-axis.
    #[arg(long, allow_hyphen_values = true)]
    b: Option<String>,
    /// Hertz geometry: wheel rolling radius.
    #[arg(long, allow_hyphen_values = true)]
    rolling_radius: Option<String>,
    /// Hertz geometry: wheel transverse profile radius (omit for a conical tread).
    #[arg(long, allow_hyphen_values = true)]
    transverse_radius: Option<String>,
    /// Hertz geometry: rail head radius.
    #[arg(long, allow_hyphen_values = true)]
    rail_radius: Option<String>,
    #[arg(long, allow_hyphen_values = true, default_value = "80 GPa")]
    shear_modulus: String,
    #[arg(long, allow_hyphen_values = true, default_value = "0.28")]
    poisson: String,
}

impl PatchArgs {
    /// The wheel load [N] and the patch stiffness at it (c11 from a/b and ν).
    pub fn resolve(&self) -> Result<(f64, PatchStiffness), String> {
        let q = positive("wheel-load", &self.wheel_load, Expect::FORCE, false)?;
        let g = positive("shear-modulus", &self.shear_modulus, PRESSURE, false)?;
        let nu = positive("poisson", &self.poisson, Expect::RATIO, true)?;
        if nu >= 0.5 {
            return Err(format!("--poisson {:?} must be below 0.5", self.poisson));
        }
        let (semi_a, semi_b) = match (&self.a, &self.b, &self.rolling_radius, &self.rail_radius) {
            (Some(sa), Some(sb), None, None) => (
                positive("a", sa, Expect::LENGTH, false)?,
                positive("b", sb, Expect::LENGTH, false)?,
            ),
            (None, None, Some(rw), Some(rr)) => {
                let geometry = ContactGeometry {
                    wheel_rolling_radius_m: positive("rolling-radius", rw, Expect::LENGTH, false)?,
                    wheel_transverse_radius_m: match &self.transverse_radius {
                        Some(t) => positive("transverse-radius", t, Expect::LENGTH, false)?,
                        None => f64::INFINITY,
                    },
                    rail_head_radius_m: positive("rail-radius", rr, Expect::LENGTH, false)?,
                };
                let mat = Material {
                    youngs_modulus_pa: 2.0 * g * (1.0 + nu),
                    poisson: nu,
                };
                let p = HertzContact::new(geometry, mat)
                    .map_err(|e| e.to_string())?
                    .patch(q);
                (p.a_m, p.b_m)
            }
            _ => {
                return Err("give the patch as --a and --b, or the Hertz geometry as --rolling-radius and --rail-radius (and --transverse-radius)".into())
            }
        };
        let k = KalkerCoefficients::new(semi_a / semi_b, nu);
        Ok((
            q,
            PatchStiffness {
                a_m: semi_a,
                b_m: semi_b,
                shear_modulus_pa: g,
                c11: k.c11,
                c22: k.c22,
                c23: k.c23,
            },
        ))
    }
}

/// Polach's B [s/m].
pub const DECAY: Expect = Expect {
    dim: locodyn::units::Dim::new(-1, 0, 1, 0, 0),
    si_unit: "s/m",
    what: "decay of friction with slip velocity",
};

const PRESSURE: Expect = Expect {
    dim: locodyn::units::Dim::new(-1, 1, -2, 0, 0),
    si_unit: "Pa",
    what: "modulus",
};

/// One line naming the law and its parameters.
fn describe(law: &ContactLaw) -> String {
    match law {
        ContactLaw::Polach { model, .. } => {
            let (p, pa) = (model.params, model.patch);
            format!(
                "Polach: mu0 = {}, A = {}, B = {} s/m, kA = {}, kS = {}, a = {:.3} mm, b = {:.3} mm, c11 = {:.4}",
                p.mu0, p.a_ratio, p.b_spm, p.k_a, p.k_s, pa.a_m * 1e3, pa.b_m * 1e3, pa.c11
            )
        }
        ContactLaw::Curve(c) => format!(
            "Tabulated curve: scale = {}, stretch = {}",
            c.scale, c.stretch
        ),
    }
}

pub fn quantity(name: &str, text: &str, e: Expect) -> Result<f64, String> {
    e.parse(text)
        .map_err(|err| format!("--{name} {text:?}: {err}"))
}

/// A flag's quantity that must be positive (with `allow_zero`, not negative), as the same
/// value in a scenario must be.
pub fn positive(name: &str, text: &str, e: Expect, allow_zero: bool) -> Result<f64, String> {
    let v = quantity(name, text, e)?;
    match e.sign_violation(v, allow_zero) {
        None => Ok(v),
        Some(why) => Err(format!("--{name} {text:?} {why}")),
    }
}

pub fn list(name: &str, text: &str, e: Expect) -> Result<Vec<f64>, String> {
    text.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| quantity(name, s.trim(), e))
        .collect()
}

pub fn run(a: &AdhesionArgs) -> Result<(), String> {
    let speeds = list("speed", &a.speed, Expect::SPEED)?;
    let empirical = match a.model.as_str() {
        "polach" | "curve" => None,
        "curtius-kniffler" => Some(AdhesionLaw::CurtiusKniffler),
        "kother" => Some(AdhesionLaw::Kother),
        "nouvion" => Some(AdhesionLaw::Nouvion {
            mu0: a.mu0.as_deref().map_or(Ok(0.33), |t| positive("mu0", t, Expect::RATIO, false))?,
        }),
        "hyperbolic" => Some(AdhesionLaw::Hyperbolic {
            mu0: a.mu0.as_deref().map_or(Ok(0.33), |t| positive("mu0", t, Expect::RATIO, false))?,
            k_per_kmh: match Expect::RATIO.sign_violation(a.k_per_kmh, true) {
                None => a.k_per_kmh,
                Some(why) => return Err(format!("--k-per-kmh {why}")),
            },
        }),
        "tbt-ss" => Some(AdhesionLaw::TbtSs),
        "tbt-df4" => Some(AdhesionLaw::TbtDf4),
        other => {
            return Err(format!(
                "--model {other}: unknown; one of polach, curve, curtius-kniffler, kother, nouvion, hyperbolic, tbt-ss, tbt-df4"
            ))
        }
    };
    if let Some(law) = empirical {
        let q = positive("wheel-load", &a.patch.wheel_load, Expect::FORCE, false)?;
        let rows: Vec<_> = speeds
            .iter()
            .map(|&v| (v, law.mu(v), law.mu(v) * q))
            .collect();
        if let Some(file) = &a.plot {
            let pts: Vec<(f64, f64)> = (0..=100)
                .map(|i| {
                    let v = speeds.iter().copied().fold(0.0, f64::max).max(1.0) * i as f64 / 100.0;
                    (v * 3.6, law.mu(v))
                })
                .collect();
            let s = [crate::plot::Series {
                name: a.model.clone(),
                points: &pts,
                markers: false,
            }];
            crate::plot::line_chart(
                file,
                "Adhesion limit",
                "speed [km/h]",
                "mu [-]",
                &s,
                crate::plot::Scale::Linear,
            )?;
        }
        if a.json {
            let j: Vec<_> = rows
                .iter()
                .map(|(v, mu, f)| json!({"speed_mps": v, "mu": mu, "force_n": f, "force_over_load": mu}))
                .collect();
            println!("{}", serde_json::to_string_pretty(&j).expect("json"));
        } else {
            println!("{:>12} {:>10} {:>14}", "speed_km/h", "mu", "force_kN");
            for (v, mu, f) in rows {
                println!("{:>12.2} {:>10.5} {:>14.3}", v * 3.6, mu, f / 1e3);
            }
        }
        return Ok(());
    }
    let (q, law) = if let Some(file) = &a.contact {
        let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
        let law = locodyn::scenario::load_contact(&file.display().to_string(), &text).map_err(
            |errs| {
                errs.iter()
                    .map(|e| e.to_string())
                    .collect::<Vec<_>>()
                    .join("\n")
            },
        )?;
        (
            positive("wheel-load", &a.patch.wheel_load, Expect::FORCE, false)?,
            law,
        )
    } else if a.model == "curve" {
        let mut c = match a.curve.as_str() {
            "dry" => FrictionCurve::seed000_dry(),
            "wet" => FrictionCurve::seed000_wet(),
            other => return Err(format!("--curve {other}: unknown; dry or wet")),
        };
        c.scale = positive("scale", &a.scale, Expect::RATIO, false)?;
        c.stretch = positive("stretch", &a.stretch, Expect::RATIO, false)?;
        (
            positive("wheel-load", &a.patch.wheel_load, Expect::FORCE, false)?,
            ContactLaw::Curve(c),
        )
    } else {
        let mut params = match a.preset.as_str() {
            "dry" => PolachParameters::DRY,
            "wet" => PolachParameters::WET,
            other => return Err(format!("--preset {other}: unknown; dry or wet")),
        };
        if let Some(t) = &a.mu0 {
            params.mu0 = positive("mu0", t, Expect::RATIO, false)?;
        }
        if let Some(t) = &a.a_ratio {
            params.a_ratio = positive("a-ratio", t, Expect::RATIO, false)?;
        }
        if let Some(t) = &a.b_decay {
            params.b_spm = positive("b-decay", t, DECAY, true)?;
        }
        if let Some(t) = &a.k_a {
            params.k_a = positive("k-a", t, Expect::RATIO, false)?;
        }
        if let Some(t) = &a.k_s {
            params.k_s = positive("k-s", t, Expect::RATIO, false)?;
        }
        let (q, patch) = a.patch.resolve()?;
        let model = Polach {
            params,
            patch,
            regularisation_speed_mps: 0.1,
        };
        (
            q,
            ContactLaw::Polach {
                model,
                hertz: None,
                reference_load_n: q,
            },
        )
    };
    let creeps = match (&a.creep, &a.slip_velocity) {
        (Some(c), _) => list("creep", c, Expect::RATIO)?,
        (None, Some(_)) => Vec::new(),
        (None, None) => (0..=28)
            .map(|i| 1e-4 * 10f64.powf(i as f64 / 8.0))
            .collect(),
    };
    let slips = match &a.slip_velocity {
        Some(w) => list("slip-velocity", w, Expect::SPEED)?,
        None => Vec::new(),
    };
    let points = contact::curve_points(&law, q, &speeds, &creeps, &slips);
    if let Some(file) = &a.plot {
        let per_speed: Vec<(f64, Vec<(f64, f64)>)> = speeds
            .iter()
            .map(|&v| {
                let pts = points
                    .iter()
                    .filter(|p| p.speed_mps == v)
                    .map(|p| (p.creep, p.force_over_load))
                    .collect();
                (v, pts)
            })
            .collect();
        let series: Vec<crate::plot::Series> = per_speed
            .iter()
            .map(|(v, pts)| crate::plot::Series {
                name: format!("{:.0} km/h", v * 3.6),
                points: pts,
                markers: false,
            })
            .collect();
        crate::plot::line_chart(
            file,
            &describe(&law),
            "creep s [-]",
            "F/Q [-]",
            &series,
            crate::plot::Scale::LogX,
        )?;
    }
    if a.json {
        let j: Vec<_> = points
            .iter()
            .map(|p| {
                json!({"speed_mps": p.speed_mps, "creep": p.creep, "slip_velocity_mps": p.slip_velocity_mps,
                       "force_n": p.force_n, "mu": p.mu, "force_over_load": p.force_over_load})
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&j).expect("json"));
    } else {
        println!("{}; Q = {:.1} kN", describe(&law), q / 1e3);
        println!(
            "{:>10} {:>12} {:>14} {:>12} {:>8} {:>8}",
            "speed_km/h", "creep", "slip_m/s", "force_kN", "F/Q", "mu"
        );
        for p in points {
            println!(
                "{:>10.2} {:>12.6} {:>14.6} {:>12.3} {:>8.4} {:>8.4}",
                p.speed_mps * 3.6,
                p.creep,
                p.slip_velocity_mps,
                p.force_n / 1e3,
                p.force_over_load,
                p.mu
            );
        }
    }
    Ok(())
}

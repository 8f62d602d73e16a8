//! From the file's serde types to the validated SI scenario, collecting every error with its
//! location, expected unit and, where it helps, a suggestion.

mod control;
mod couplers;
mod curving;
mod frames;
mod motors;

use std::collections::BTreeMap;
use std::ops::Range;

use super::model::*;
use super::raw::*;
use super::source::{Origin, ScenarioSource};
use super::ScenarioError;
use crate::analysis::{CurveSpec, LoadCase};
use crate::contact::rail::{FlangeLubrication, Stretch};
use crate::contact::{
    AdhesionLaw, ContactGeometry, ContactLaw, FrictionCurve, HertzContact, KalkerCoefficients,
    Material, PatchStiffness, PeakTable, Polach, PolachParameters, RailCondition,
};
use crate::resistance::{Resistance, StartingResistance};
use crate::text::nearest;
use crate::track::{Curve, CurveDirection, CurveResistanceLaw, GradientSection, Track};
use crate::train::{AdhesionLimit, AdhesionSource, TractionCharacteristic, Vehicle};
use crate::units::{Dim, Expect};

/// Throttle per speed error [s/m].
const GAIN_P: Expect = Expect {
    dim: Dim::new(-1, 0, 1, 0, 0),
    si_unit: "s/m (throttle per m/s of speed error)",
    what: "proportional gain",
};
/// Throttle per integrated speed error [1/m].
const GAIN_I: Expect = Expect {
    dim: Dim::new(-1, 0, 0, 0, 0),
    si_unit: "1/m (throttle per m of integrated speed error)",
    what: "integral gain",
};

pub(super) struct Lower<'a> {
    src: &'a ScenarioSource,
    params: &'a BTreeMap<String, Q>,
    pub errors: Vec<ScenarioError>,
}

impl<'a> Lower<'a> {
    pub fn new(src: &'a ScenarioSource, params: &'a BTreeMap<String, Q>) -> Self {
        Lower {
            src,
            params,
            errors: Vec::new(),
        }
    }

    pub fn origin(&self, span: Range<usize>) -> Origin {
        self.src.locate(span)
    }

    fn err(&mut self, span: Range<usize>, message: impl Into<String>, help: Option<String>) {
        let origin = self.origin(span);
        self.errors.push(ScenarioError {
            origin,
            message: message.into(),
            help,
        });
    }

    /// The SI value of a quantity, checked against what the field expects.
    fn q(&mut self, q: &Q, expect: Expect, field: &str) -> Option<f64> {
        let span = q.0.span();
        match q.0.get() {
            RawNumber::Number(x) => {
                if x.is_finite() {
                    Some(*x)
                } else {
                    self.err(span, format!("`{field}` is not a finite number"), None);
                    None
                }
            }
            RawNumber::Text(text) => {
                let t = text.trim();
                if let Some(name) = t.strip_prefix('$') {
                    return self.parameter(name, span, expect, field);
                }
                match expect.parse(t) {
                    Ok(v) => Some(v),
                    Err(e) => {
                        self.err(
                            span,
                            format!("`{field}`: {e}"),
                            Some(format!(
                                "write a {} in {}, e.g. \"{}\", or a bare number in SI",
                                expect.what,
                                expect.si_unit,
                                example(expect)
                            )),
                        );
                        None
                    }
                }
            }
        }
    }

    fn parameter(
        &mut self,
        name: &str,
        use_span: Range<usize>,
        expect: Expect,
        field: &str,
    ) -> Option<f64> {
        let Some(def) = self.params.get(name) else {
            let help = nearest(name, self.params.keys().map(|k| k.as_str()), 2)
                .map(|s| format!("did you mean `${s}`?"))
                .or_else(|| Some("define it under [parameters]".into()));
            self.err(
                use_span,
                format!("`{field}`: unknown parameter `${name}`"),
                help,
            );
            return None;
        };
        if let RawNumber::Text(t) = def.0.get() {
            if t.trim().starts_with('$') {
                self.err(
                    def.0.span(),
                    format!("parameter `{name}` refers to another parameter; give it a value"),
                    None,
                );
                return None;
            }
        }
        let used_at = self.origin(use_span);
        let before = self.errors.len();
        let v = self.q(def, expect, &format!("parameters.{name}"));
        if self.errors.len() > before {
            if let Some(e) = self.errors.last_mut() {
                e.message = format!("{} (parameter used as `{field}` at {used_at})", e.message);
            }
        }
        v
    }

    fn opt(&mut self, q: &Option<Q>, expect: Expect, field: &str, default: f64) -> Option<f64> {
        match q {
            Some(q) => self.q(q, expect, field),
            None => Some(default),
        }
    }

    /// Every quantity of a list, each checked by `each` under its field name `field[i]`; all
    /// bad entries are reported, not just the first.
    fn each_of(
        &mut self,
        list: &[Q],
        field: &str,
        mut each: impl FnMut(&mut Self, &Q, &str) -> Option<f64>,
    ) -> Option<Vec<f64>> {
        let mut out = Vec::with_capacity(list.len());
        let mut ok = true;
        for (i, q) in list.iter().enumerate() {
            match each(self, q, &format!("{field}[{i}]")) {
                Some(v) => out.push(v),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// A quantity that must be > 0 (or ≥ 0 with `allow_zero`).
    fn positive(&mut self, q: &Q, expect: Expect, field: &str, allow_zero: bool) -> Option<f64> {
        let v = self.q(q, expect, field)?;
        match expect.sign_violation(v, allow_zero) {
            None => Some(v),
            Some(why) => {
                self.err(q.0.span(), format!("`{field}` {why}"), None);
                None
            }
        }
    }

    fn opt_positive(
        &mut self,
        q: &Option<Q>,
        expect: Expect,
        field: &str,
        default: f64,
        allow_zero: bool,
    ) -> Option<f64> {
        match q {
            Some(q) => self.positive(q, expect, field, allow_zero),
            None => Some(default),
        }
    }

    fn choice<T: Copy>(
        &mut self,
        s: &SStr,
        field: &str,
        options: &[(&'static str, T)],
    ) -> Option<T> {
        let text = s.get().trim();
        if let Some((_, v)) = options.iter().find(|(n, _)| *n == text) {
            return Some(*v);
        }
        let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
        let help = nearest(text, names.iter().copied(), 2)
            .map(|n| format!("did you mean \"{n}\"?"))
            .unwrap_or_else(|| format!("one of: {}", names.join(", ")));
        self.err(
            s.span(),
            format!("`{field}`: unknown value \"{text}\""),
            Some(help),
        );
        None
    }

    /// Reports keys given that the chosen model does not use.
    fn unused(
        &mut self,
        given: &[(&str, &Option<Q>)],
        allowed: &[&str],
        model: &str,
        at: Range<usize>,
    ) {
        for (key, q) in given {
            if let Some(q) = q {
                if !allowed.contains(key) {
                    self.err(
                        q.0.span(),
                        format!("`{key}` is not used by the {model} resistance model"),
                        Some(format!("the {model} model takes: {}", allowed.join(", "))),
                    );
                }
            }
        }
        let _ = at;
    }

    fn required(
        &mut self,
        q: &Option<Q>,
        expect: Expect,
        field: &str,
        at: Range<usize>,
    ) -> Option<f64> {
        match q {
            Some(q) => self.q(q, expect, field),
            None => {
                self.err(
                    at,
                    format!("missing `{field}` ({} in {})", expect.what, expect.si_unit),
                    None,
                );
                None
            }
        }
    }

    /// A required quantity that must be > 0 (or ≥ 0 with `allow_zero`).
    fn required_positive(
        &mut self,
        q: &Option<Q>,
        expect: Expect,
        field: &str,
        at: Range<usize>,
        allow_zero: bool,
    ) -> Option<f64> {
        match q {
            Some(q) => self.positive(q, expect, field, allow_zero),
            None => self.required(q, expect, field, at),
        }
    }
}

fn example(e: Expect) -> &'static str {
    match e.dim {
        d if d == Dim::FORCE => "300 kN",
        d if d == Dim::MASS => "84 t",
        d if d == Dim::LENGTH => "15 m",
        d if d == Dim::SPEED => "60 km/h",
        d if d == Dim::TIME => "10 s",
        d if d == Dim::POWER => "4 MW",
        d if d == Dim::ACCELERATION => "9.81 m/s^2",
        d if d == Dim::FORCE_PER_SPEED => "30 N*s/m",
        d if d == Dim::FORCE_PER_SPEED2 => "6 N*s^2/m^2",
        d if d == Dim::TORSIONAL_STIFFNESS => "5 MN*m/rad",
        d if d == Dim::NONE => "6 permille",
        _ => "1",
    }
}

fn lower_resistance(
    l: &mut Lower,
    r: &RawResistance,
    mass: f64,
    field: &str,
) -> Option<Resistance> {
    let models = [
        ("davis", 0),
        ("strahl", 1),
        ("sauthoff", 2),
        ("traction_unit", 3),
        ("specific_kmh", 4),
        ("none", 5),
    ];
    let model = l.choice(&r.model, &format!("{field}.model"), &models)?;
    let at = r.model.span();
    let given: [(&str, &Option<Q>); 10] = [
        ("a", &r.a),
        ("b", &r.b),
        ("c", &r.c),
        ("f0", &r.f0),
        ("f1", &r.f1),
        ("f2", &r.f2),
        ("f_driving0", &r.f_driving0),
        ("f_carrying0", &r.f_carrying0),
        ("driving_mass", &r.driving_mass),
        ("dv", &r.dv),
    ];
    let name = r.model.get().trim().to_string();
    let f = |k: &str| format!("{field}.{k}");
    let ratio = Expect::GRADIENT;
    let dv_default = 15.0 / 3.6;
    Some(match model {
        0 => {
            l.unused(&given, &["a", "b", "c"], &name, at.clone());
            Resistance::Davis {
                a_n: l.required_positive(&r.a, Expect::FORCE, &f("a"), at.clone(), true)?,
                b_nspm: l.opt_positive(&r.b, Expect::FORCE_PER_SPEED, &f("b"), 0.0, true)?,
                c_ns2pm2: l.opt_positive(&r.c, Expect::FORCE_PER_SPEED2, &f("c"), 0.0, true)?,
            }
        }
        1 => {
            l.unused(&given, &["f0", "f2", "dv"], &name, at.clone());
            Resistance::Strahl {
                mass_kg: mass,
                f0: l.required_positive(&r.f0, ratio, &f("f0"), at.clone(), true)?,
                f2: l.required_positive(&r.f2, ratio, &f("f2"), at.clone(), true)?,
                dv_mps: l.opt(&r.dv, Expect::SPEED, &f("dv"), 0.0)?,
            }
        }
        2 => {
            l.unused(&given, &["f0", "f1", "f2", "dv"], &name, at.clone());
            Resistance::Sauthoff {
                mass_kg: mass,
                f0: l.required_positive(&r.f0, ratio, &f("f0"), at.clone(), true)?,
                f1: l.opt_positive(&r.f1, ratio, &f("f1"), 0.0, true)?,
                f2: l.required_positive(&r.f2, ratio, &f("f2"), at.clone(), true)?,
                dv_mps: l.opt(&r.dv, Expect::SPEED, &f("dv"), dv_default)?,
            }
        }
        3 => {
            l.unused(
                &given,
                &["f_driving0", "f_carrying0", "f2", "driving_mass", "dv"],
                &name,
                at.clone(),
            );
            let driving = l.opt(&r.driving_mass, Expect::MASS, &f("driving_mass"), mass)?;
            if driving > mass || driving < 0.0 {
                l.err(
                    r.driving_mass.as_ref().map_or(at.clone(), |q| q.0.span()),
                    format!(
                        "`{}` must lie between 0 and the vehicle mass ({mass} kg)",
                        f("driving_mass")
                    ),
                    None,
                );
                return None;
            }
            Resistance::TractionUnit {
                driving_mass_kg: driving,
                carrying_mass_kg: mass - driving,
                f_driving0: l.required_positive(
                    &r.f_driving0,
                    ratio,
                    &f("f_driving0"),
                    at.clone(),
                    true,
                )?,
                f_carrying0: l.opt_positive(&r.f_carrying0, ratio, &f("f_carrying0"), 0.0, true)?,
                f2: l.required_positive(&r.f2, ratio, &f("f2"), at.clone(), true)?,
                dv_mps: l.opt(&r.dv, Expect::SPEED, &f("dv"), dv_default)?,
            }
        }
        4 => {
            l.unused(&given, &["a", "b", "c"], &name, at.clone());
            Resistance::SpecificKmh {
                mass_kg: mass,
                a: l.required_positive(&r.a, Expect::RATIO, &f("a"), at.clone(), true)?,
                b: l.opt_positive(&r.b, Expect::RATIO, &f("b"), 0.0, true)?,
                c: l.opt_positive(&r.c, Expect::RATIO, &f("c"), 0.0, true)?,
            }
        }
        _ => {
            l.unused(&given, &[], &name, at);
            Resistance::None
        }
    })
}

fn lower_vehicle(
    l: &mut Lower,
    name: &str,
    v: &RawVehicle,
    contact: Option<&ContactLaw>,
) -> Option<Vehicle> {
    let f = |k: &str| format!("vehicles.{name}.{k}");
    let mass = l.positive(&v.mass, Expect::MASS, &f("mass"), false);
    let length = l.positive(&v.length, Expect::LENGTH, &f("length"), false);
    let rotating = match (&v.rotating_mass_factor, &v.rotating_mass) {
        (Some(_), Some(q)) => {
            l.err(
                q.0.span(),
                format!(
                    "give either `{}` or `{}`, not both",
                    f("rotating_mass_factor"),
                    f("rotating_mass")
                ),
                None,
            );
            None
        }
        (Some(q), None) => {
            let gamma = l.q(q, Expect::RATIO, &f("rotating_mass_factor"));
            match (gamma, mass) {
                (Some(g), Some(m)) if g >= 1.0 => Some((g - 1.0) * m),
                (Some(g), _) if g < 1.0 => {
                    l.err(
                        q.0.span(),
                        format!(
                            "`{}` is (m + m_rot)/m and must be ≥ 1, found {g}",
                            f("rotating_mass_factor")
                        ),
                        Some("a rotating-mass share of 6 % is written 1.06".into()),
                    );
                    None
                }
                _ => None,
            }
        }
        (None, Some(q)) => l.positive(q, Expect::MASS, &f("rotating_mass"), true),
        (None, None) => Some(0.0),
    };
    let resistance = match (&v.resistance, mass) {
        (Some(r), Some(m)) => lower_resistance(l, r, m, &f("resistance")),
        (None, _) => Some(Resistance::None),
        _ => None,
    };
    let starting = match &v.starting_resistance {
        Some(s) => {
            let w = l.positive(
                &s.specific,
                Expect::GRADIENT,
                &f("starting_resistance.specific"),
                true,
            );
            let fade = l.opt_positive(
                &s.fade_speed,
                Expect::SPEED,
                &f("starting_resistance.fade_speed"),
                5.0 / 3.6,
                false,
            );
            Some(Some(StartingResistance {
                specific: w?,
                fade_speed_mps: fade?,
            }))
        }
        None => Some(None),
    };
    let traction = match &v.traction {
        Some(t) => {
            let fmax = l.positive(&t.max_force, Expect::FORCE, &f("traction.max_force"), false);
            let power = match (&t.power, &t.power_chain) {
                (Some(_), Some(pc)) => {
                    l.err(
                        pc.engine.0.span(),
                        format!(
                            "give either `{}` or `{}`, not both",
                            f("traction.power"),
                            f("traction.power_chain")
                        ),
                        None,
                    );
                    None
                }
                (Some(q), None) => l.positive(q, Expect::POWER, &f("traction.power"), false),
                (None, Some(pc)) => {
                    let engine = l.positive(
                        &pc.engine,
                        Expect::POWER,
                        &f("traction.power_chain.engine"),
                        false,
                    );
                    let aux: Option<Vec<f64>> = pc
                        .auxiliaries
                        .iter()
                        .enumerate()
                        .map(|(k, q)| {
                            l.positive(
                                q,
                                Expect::POWER,
                                &f(&format!("traction.power_chain.auxiliaries[{k}]")),
                                true,
                            )
                        })
                        .collect();
                    let eta = l.positive(
                        &pc.efficiency,
                        Expect::RATIO,
                        &f("traction.power_chain.efficiency"),
                        false,
                    );
                    match (engine, aux, eta) {
                        (Some(e), Some(aux), Some(eta))
                            if eta <= 1.0 && aux.iter().sum::<f64>() < e =>
                        {
                            Some((e - aux.iter().sum::<f64>()) * eta)
                        }
                        (Some(_), Some(_), Some(_)) => {
                            l.err(
                                pc.engine.0.span(),
                                format!("{}: the auxiliaries must leave power and the efficiency must be at most 1", f("traction.power_chain")),
                                None,
                            );
                            None
                        }
                        _ => None,
                    }
                }
                (None, None) => Some(f64::INFINITY),
            };
            let vmax = l.opt_positive(
                &t.max_speed,
                Expect::SPEED,
                &f("traction.max_speed"),
                f64::INFINITY,
                false,
            );
            let tau = l.opt_positive(
                &t.response_time,
                Expect::TIME,
                &f("traction.response_time"),
                0.0,
                true,
            );
            if let (Some(vm), Some(q)) = (vmax, &t.max_speed) {
                if vm <= TractionCharacteristic::SPEED_LIMIT_BAND_MPS {
                    l.err(
                        q.0.span(),
                        format!("`{}` must exceed 0.5 m/s", f("traction.max_speed")),
                        None,
                    );
                }
            }
            let adhesion = match (&t.adhesion, mass, vmax) {
                (Some(a), Some(m), Some(vm)) => {
                    lower_adhesion(l, a, m, vm, contact, &f("traction.adhesion")).map(Some)
                }
                (Some(_), _, _) => None,
                (None, _, _) => Some(None),
            };
            Some(Some(TractionCharacteristic {
                max_force_n: fmax?,
                power_w: power?,
                max_speed_mps: vmax?,
                response_time_s: tau?,
                adhesion: adhesion?,
            }))
        }
        None => Some(None),
    };
    let heights = match &v.load_transfer {
        None => Some(None),
        Some(h) => {
            let cg = l.positive(
                &h.centre_of_gravity,
                Expect::LENGTH,
                &f("load_transfer.centre_of_gravity"),
                true,
            );
            let couplers = match (&h.couplers, cg) {
                (Some(q), _) => l.positive(q, Expect::LENGTH, &f("load_transfer.couplers"), true),
                (None, cg) => cg,
            };
            match (cg, couplers) {
                (Some(cg_m), Some(couplers_m)) => {
                    Some(Some(crate::train::BodyHeights { cg_m, couplers_m }))
                }
                _ => None,
            }
        }
    };
    Some(Vehicle {
        kind: name.to_string(),
        mass_kg: mass?,
        rotating_mass_kg: rotating?,
        length_m: length?,
        resistance: resistance?,
        starting_resistance: starting?,
        traction: traction?,
        heights: heights?,
    })
}

/// Per-speed decay of the hyperbolic adhesion law [s/m].
const PER_SPEED: Expect = Expect {
    dim: Dim::new(-1, 0, 1, 0, 0),
    si_unit: "s/m (e.g. \"0.004 1/(km/h)\")",
    what: "decay per speed",
};

fn lower_adhesion(
    l: &mut Lower,
    a: &RawAdhesion,
    mass: f64,
    max_speed_mps: f64,
    contact: Option<&ContactLaw>,
    field: &str,
) -> Option<AdhesionLimit> {
    let f = |k: &str| format!("{field}.{k}");
    let at = a.law.as_ref().map_or(a.axles.span(), |s| s.span());
    let laws = [
        ("curtius_kniffler", 0),
        ("kother", 1),
        ("nouvion", 2),
        ("hyperbolic", 3),
        ("tbt_ss", 4),
        ("tbt_df4", 5),
        ("general", 6),
        ("polach_peak", 7),
    ];
    let which = match &a.law {
        Some(law) => l.choice(law, &f("law"), &laws)?,
        None => 0,
    };
    let law_name = a
        .law
        .as_ref()
        .map_or("curtius_kniffler".to_string(), |s| s.get().clone());
    let given: [(&str, &Option<Q>); 6] = [
        ("mu0", &a.mu0),
        ("k", &a.k),
        ("a", &a.a),
        ("b", &a.b),
        ("c", &a.c),
        ("w", &a.w),
    ];
    let allowed: &[&str] = match which {
        2 => &["mu0"],
        3 => &["mu0", "k"],
        6 => &["a", "b", "c", "w"],
        _ => &[],
    };
    for (key, q) in given {
        if let Some(q) = q {
            if !allowed.contains(&key) {
                l.err(
                    q.0.span(),
                    format!("`{}` is not used by the {} adhesion law", f(key), law_name),
                    Some(if allowed.is_empty() {
                        "this law has no coefficients".to_string()
                    } else {
                        format!("it takes: {}", allowed.join(", "))
                    }),
                );
            }
        }
    }
    let axles = *a.axles.get();
    if !(1..=64).contains(&axles) {
        l.err(
            a.axles.span(),
            format!("`{}` must be between 1 and 64, found {axles}", f("axles")),
            None,
        );
        return None;
    }
    let adhesive = l.opt_positive(
        &a.adhesive_mass,
        Expect::MASS,
        &f("adhesive_mass"),
        mass,
        false,
    )?;
    if adhesive > mass * (1.0 + 1e-12) {
        l.err(
            a.adhesive_mass.as_ref().map_or(at, |q| q.0.span()),
            format!(
                "`{}` = {adhesive} kg exceeds the vehicle mass {mass} kg",
                f("adhesive_mass")
            ),
            None,
        );
        return None;
    }
    let law = match which {
        0 => AdhesionSource::Empirical(AdhesionLaw::CurtiusKniffler),
        1 => AdhesionSource::Empirical(AdhesionLaw::Kother),
        2 => AdhesionSource::Empirical(AdhesionLaw::Nouvion {
            mu0: l.required_positive(&a.mu0, Expect::RATIO, &f("mu0"), at.clone(), false)?,
        }),
        3 => AdhesionSource::Empirical(AdhesionLaw::Hyperbolic {
            mu0: l.required_positive(&a.mu0, Expect::RATIO, &f("mu0"), at.clone(), false)?,
            k_per_kmh: l.required_positive(&a.k, PER_SPEED, &f("k"), at.clone(), true)? / 3.6,
        }),
        4 => AdhesionSource::Empirical(AdhesionLaw::TbtSs),
        5 => AdhesionSource::Empirical(AdhesionLaw::TbtDf4),
        6 => AdhesionSource::Empirical(AdhesionLaw::General {
            a: l.required_positive(&a.a, Expect::RATIO, &f("a"), at.clone(), true)?,
            b_kmh: l.required_positive(&a.b, Expect::SPEED, &f("b"), at.clone(), false)? * 3.6,
            c: l.opt_positive(&a.c, Expect::RATIO, &f("c"), 0.0, true)?,
            w: l.opt_positive(&a.w, Expect::RATIO, &f("w"), 1.0, false)?,
        }),
        _ => {
            let Some(law) = contact else {
                l.err(
                    at,
                    format!(
                        "`{}` = \"polach_peak\" needs a [contact] section with the contact law",
                        f("law")
                    ),
                    None,
                );
                return None;
            };
            // The peak at the static load of one driven axle's wheel.
            let wheel_load = 0.5 * adhesive * 9.81 / axles as f64;
            AdhesionSource::ContactPeak(PeakTable::new(
                law,
                wheel_load,
                max_speed_mps.min(100.0) + 5.0,
            ))
        }
    };
    Some(AdhesionLimit {
        law,
        adhesive_mass_kg: adhesive,
        axles: axles as usize,
    })
}

/// Polach's B [s/m].
pub const DECAY: Expect = Expect {
    dim: Dim::new(-1, 0, 1, 0, 0),
    si_unit: "s/m",
    what: "decay of friction with slip velocity",
};
const PRESSURE: Expect = Expect {
    dim: Dim::new(-1, 1, -2, 0, 0),
    si_unit: "Pa",
    what: "modulus",
};

fn report_unused(l: &mut Lower, keys: &[(&str, &Option<Q>)], model: &str) {
    for (k, q) in keys {
        if let Some(q) = q {
            l.err(
                q.0.span(),
                format!("`contact.{k}` is not used by the {model} contact model"),
                None,
            );
        }
    }
}

/// A contact law; `section` is where it stands (`contact`, or `drives.<name>.contact`) for messages.
pub(super) fn lower_contact(l: &mut Lower, c: &RawContact, section: &str) -> Option<ContactLaw> {
    let at = c.model.span();
    let model = l.choice(
        &c.model,
        &format!("{section}.model"),
        &[("polach", 0), ("curve", 1)],
    )?;
    let polach_keys: [(&str, &Option<Q>); 10] = [
        ("mu0", &c.mu0),
        ("a_ratio", &c.a_ratio),
        ("b", &c.b),
        ("k_a", &c.k_a),
        ("k_s", &c.k_s),
        ("reference_load", &c.reference_load),
        ("shear_modulus", &c.shear_modulus),
        ("poisson", &c.poisson),
        ("c11", &c.c11),
        ("regularisation_speed", &c.regularisation_speed),
    ];
    let curve_keys: [(&str, &Option<Q>); 2] = [("scale", &c.scale), ("stretch", &c.stretch)];
    if model == 1 {
        report_unused(l, &polach_keys, "curve");
        if let Some(p) = &c.preset {
            l.err(
                p.span(),
                format!("`{section}.preset` is not used by the curve contact model"),
                None,
            );
        }
        if c.semi_axes.is_some() || c.hertz.is_some() {
            l.err(
                at.clone(),
                format!("`{section}.semi_axes` and `{section}.hertz` are not used by the curve contact model"),
                None,
            );
        }
        let mut curve = match (&c.curve, &c.points) {
            (Some(name), None) => {
                match l.choice(
                    name,
                    &format!("{section}.curve"),
                    &[("seed000_dry", 0), ("seed000_wet", 1)],
                )? {
                    0 => FrictionCurve::seed000_dry(),
                    _ => FrictionCurve::seed000_wet(),
                }
            }
            (None, Some(pts)) => {
                let p: Vec<(f64, f64)> = pts.get().iter().map(|p| (p[0], p[1])).collect();
                match FrictionCurve::new(&p) {
                    Ok(c) => c,
                    Err(e) => {
                        l.err(pts.span(), format!("{section}.points: {e}"), None);
                        return None;
                    }
                }
            }
            _ => {
                l.err(
                    at,
                    "the curve contact model needs exactly one of `curve` or `points`",
                    None,
                );
                return None;
            }
        };
        curve.scale = l.opt_positive(
            &c.scale,
            Expect::RATIO,
            &format!("{section}.scale"),
            1.0,
            false,
        )?;
        curve.stretch = l.opt_positive(
            &c.stretch,
            Expect::RATIO,
            &format!("{section}.stretch"),
            1.0,
            false,
        )?;
        return Some(ContactLaw::Curve(curve));
    }
    report_unused(l, &curve_keys, "polach");
    if let Some(s) = &c.curve {
        l.err(
            s.span(),
            format!("`{section}.curve` is not used by the polach contact model"),
            None,
        );
    }
    if let Some(p) = &c.points {
        l.err(
            p.span(),
            format!("`{section}.points` is not used by the polach contact model"),
            None,
        );
    }
    let mut params = match &c.preset {
        Some(p) => l.choice(
            p,
            &format!("{section}.preset"),
            &[
                ("dry", PolachParameters::DRY),
                ("wet", PolachParameters::WET),
            ],
        )?,
        None => PolachParameters::DRY,
    };
    params.mu0 = l.opt_positive(
        &c.mu0,
        Expect::RATIO,
        &format!("{section}.mu0"),
        params.mu0,
        false,
    )?;
    params.a_ratio = l.opt_positive(
        &c.a_ratio,
        Expect::RATIO,
        &format!("{section}.a_ratio"),
        params.a_ratio,
        false,
    )?;
    params.b_spm = l.opt_positive(&c.b, DECAY, &format!("{section}.b"), params.b_spm, true)?;
    params.k_a = l.opt_positive(
        &c.k_a,
        Expect::RATIO,
        &format!("{section}.k_a"),
        params.k_a,
        false,
    )?;
    params.k_s = l.opt_positive(
        &c.k_s,
        Expect::RATIO,
        &format!("{section}.k_s"),
        params.k_s,
        false,
    )?;
    let g = l.opt_positive(
        &c.shear_modulus,
        PRESSURE,
        &format!("{section}.shear_modulus"),
        8.0e10,
        false,
    )?;
    let nu = l.opt_positive(
        &c.poisson,
        Expect::RATIO,
        &format!("{section}.poisson"),
        0.28,
        true,
    )?;
    if nu >= 0.5 {
        l.err(
            c.poisson.as_ref().map_or(at.clone(), |q| q.0.span()),
            "contact.poisson must be below 0.5",
            None,
        );
        return None;
    }
    let v_r = l.opt_positive(
        &c.regularisation_speed,
        Expect::SPEED,
        &format!("{section}.regularisation_speed"),
        0.1,
        false,
    )?;
    let (semi_a, semi_b, hertz, q_ref) = match (&c.semi_axes, &c.hertz) {
        (Some(sa), None) => {
            let a = l.positive(
                &sa.a,
                Expect::LENGTH,
                &format!("{section}.semi_axes.a"),
                false,
            )?;
            let b = l.positive(
                &sa.b,
                Expect::LENGTH,
                &format!("{section}.semi_axes.b"),
                false,
            )?;
            let q = l.opt_positive(
                &c.reference_load,
                Expect::FORCE,
                &format!("{section}.reference_load"),
                0.0,
                true,
            )?;
            (a, b, None, q)
        }
        (None, Some(h)) => {
            let rw = l.positive(
                &h.rolling_radius,
                Expect::LENGTH,
                &format!("{section}.hertz.rolling_radius"),
                false,
            )?;
            let rt = match &h.transverse_radius {
                Some(q) => l.positive(
                    q,
                    Expect::LENGTH,
                    &format!("{section}.hertz.transverse_radius"),
                    false,
                )?,
                None => f64::INFINITY,
            };
            let rr = l.positive(
                &h.rail_radius,
                Expect::LENGTH,
                &format!("{section}.hertz.rail_radius"),
                false,
            )?;
            let q = l.required_positive(
                &c.reference_load,
                Expect::FORCE,
                &format!("{section}.reference_load"),
                at.clone(),
                false,
            )?;
            let mat = Material {
                youngs_modulus_pa: 2.0 * g * (1.0 + nu),
                poisson: nu,
            };
            let geometry = ContactGeometry {
                wheel_rolling_radius_m: rw,
                wheel_transverse_radius_m: rt,
                rail_head_radius_m: rr,
            };
            match HertzContact::new(geometry, mat) {
                Ok(hz) => {
                    let p = hz.patch(q);
                    (p.a_m, p.b_m, Some(hz), q)
                }
                Err(e) => {
                    l.err(
                        h.rolling_radius.0.span(),
                        format!("{section}.hertz: {e}"),
                        None,
                    );
                    return None;
                }
            }
        }
        _ => {
            l.err(
                at,
                "the polach contact model needs the patch: exactly one of `semi_axes` or `hertz`",
                None,
            );
            return None;
        }
    };
    let k = KalkerCoefficients::new(semi_a / semi_b, nu);
    let c11 = l.opt_positive(
        &c.c11,
        Expect::RATIO,
        &format!("{section}.c11"),
        k.c11,
        false,
    )?;
    Some(ContactLaw::Polach {
        model: Polach {
            params,
            patch: PatchStiffness {
                a_m: semi_a,
                b_m: semi_b,
                shear_modulus_pa: g,
                c11,
                c22: k.c22,
                c23: k.c23,
            },
            regularisation_speed_mps: v_r,
        },
        hertz,
        reference_load_n: q_ref,
    })
}

fn lower_stretches(
    l: &mut Lower,
    raw: &[RawStretch],
    field: &str,
    unit: Expect,
    default_ramp: f64,
    nominal: Option<f64>,
) -> Option<Vec<Stretch>> {
    let mut out: Vec<Stretch> = Vec::new();
    let mut ok = true;
    for (i, s) in raw.iter().enumerate() {
        let f = |k: &str| format!("{field}[{i}].{k}");
        let from = l.q(&s.from, unit, &f("from"));
        let to = l.q(&s.to, unit, &f("to"));
        let ramp = l.opt_positive(&s.ramp, unit, &f("ramp"), default_ramp, true);
        let factor = match (&s.mu0, &s.scale, &s.condition) {
            (Some(q), None, None) => match nominal {
                Some(n) => l.positive(q, Expect::RATIO, &f("mu0"), true).map(|m| m / n),
                None => {
                    l.err(
                        q.0.span(),
                        format!("`{}` is an absolute friction level, but `rail.mu0` (the nominal level) is not given", f("mu0")),
                        Some("give rail.mu0, or write `scale` instead".into()),
                    );
                    None
                }
            },
            (None, Some(q), None) => l.positive(q, Expect::RATIO, &f("scale"), true),
            (None, None, Some(c)) => {
                let opts: Vec<(&'static str, f64)> = crate::contact::rail::CONDITIONS
                    .iter()
                    .map(|c| (c.name, c.factor))
                    .collect();
                l.choice(c, &f("condition"), &opts)
            }
            _ => {
                l.err(
                    s.from.0.span(),
                    format!("{field}[{i}]: give exactly one of `mu0`, `scale` or `condition`"),
                    None,
                );
                None
            }
        };
        let axles = match &s.axles {
            None => Some(Stretch::ALL_AXLES),
            Some(list) => {
                let mut mask = 0u64;
                let mut good = !list.get().is_empty();
                for &a in list.get() {
                    if (1..=64).contains(&a) {
                        mask |= 1 << (a - 1);
                    } else {
                        good = false;
                    }
                }
                if !good {
                    l.err(
                        list.span(),
                        format!(
                            "`{}`: axle numbers from 1 to 64, as in the signals (axle1_...)",
                            f("axles")
                        ),
                        None,
                    );
                }
                good.then_some(mask)
            }
        };
        match (from, to, ramp, factor, axles) {
            (Some(from), Some(to), Some(ramp), Some(factor), Some(axles)) => {
                if from + ramp > to {
                    l.err(
                        s.to.0.span(),
                        format!("{field}[{i}]: `to` must lie at least one ramp after `from`"),
                        None,
                    );
                    ok = false;
                } else if let Some(prev) = out.iter().rev().find(|p| p.axles & axles != 0) {
                    if from < prev.to + prev.ramp {
                        l.err(s.from.0.span(), format!("{field}[{i}] overlaps the previous one (they must be sorted and apart)"), None);
                        ok = false;
                    }
                }
                out.push(Stretch {
                    from,
                    to,
                    ramp,
                    factor,
                    axles,
                });
            }
            _ => ok = false,
        }
    }
    ok.then_some(out)
}

fn lower_rail(l: &mut Lower, raw: &RawRail) -> Option<RailCondition> {
    let nominal = match &raw.mu0 {
        Some(q) => Some(l.positive(q, Expect::RATIO, "rail.mu0", false)?),
        None => None,
    };
    let windows = lower_stretches(l, &raw.windows, "rail.windows", Expect::TIME, 0.0, nominal);
    let zones = lower_stretches(l, &raw.zones, "rail.zones", Expect::LENGTH, 1.0, nominal);
    let cleaning = l.opt_positive(
        &raw.cleaning_ratio,
        Expect::RATIO,
        "rail.cleaning_ratio",
        1.0,
        false,
    );
    let cleaning_c = l.opt_positive(
        &raw.cleaning_ratio_in_curves,
        Expect::RATIO,
        "rail.cleaning_ratio_in_curves",
        1.0,
        false,
    );
    let flange = match &raw.flange_lubrication {
        Some(fl) => {
            let r = l.positive(
                &fl.below_radius,
                Expect::LENGTH,
                "rail.flange_lubrication.below_radius",
                false,
            );
            let k = l.positive(
                &fl.ratio,
                Expect::RATIO,
                "rail.flange_lubrication.ratio",
                false,
            );
            let outer = match &fl.wheels {
                None => Some(false),
                Some(w) => l.choice(
                    w,
                    "rail.flange_lubrication.wheels",
                    &[("both", false), ("outer", true)],
                ),
            };
            match fl.enabled {
                Some(false) => Some(None),
                _ => Some(Some(FlangeLubrication {
                    below_radius_m: r?,
                    ratio: k?,
                    outer_wheel_only: outer?,
                })),
            }
        }
        None => Some(None),
    };
    let first_bogie = match &raw.first_bogie_axles {
        None => Some(2),
        Some(n) if *n.get() >= 1 && *n.get() <= 1000 => Some(*n.get() as usize),
        Some(n) => {
            l.err(
                n.span(),
                "`rail.first_bogie_axles` must be a number of axles ≥ 1",
                None,
            );
            None
        }
    };
    Some(RailCondition {
        nominal_mu0: nominal.unwrap_or(1.0),
        windows: windows?,
        zones: zones?,
        cleaning_ratio: cleaning?,
        cleaning_ratio_in_curves: cleaning_c?,
        flange_lubrication: flange?,
        first_bogie_axles: first_bogie?,
    })
}

/// The most vehicles a train may have: more than the longest trains run (about 700 wagons),
/// and a bound on what a mistyped count can ask for. The set-up and the steps grow linearly
/// with the states: heavy_haul_100 with 999 wagons (6001 states) runs 5 s in 0.37 s and 17 MB.
const MAX_VEHICLES: usize = 1000;

/// Parses "N * type", "N x type" or "type".
fn consist_entry(text: &str) -> Result<(usize, &str), String> {
    let t = text.trim();
    for sep in ['*', 'x', '×'] {
        if let Some((n, name)) = t.split_once(sep) {
            let n = n.trim();
            if !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()) {
                let count: usize = n.parse().map_err(|_| format!("`{n}` is not a count"))?;
                if count == 0 {
                    return Err("a count must be at least 1".into());
                }
                return Ok((count, name.trim()));
            }
        }
    }
    if t.is_empty() {
        return Err("empty consist entry".into());
    }
    Ok((1, t))
}

fn lower_train(
    l: &mut Lower,
    raw: &RawScenario,
    vehicles: &BTreeMap<String, Vehicle>,
    coupler_types: Option<&BTreeMap<String, crate::coupler::Coupler>>,
) -> Option<TrainSpec> {
    let t = &raw.train;
    let mut list = Vec::new();
    let mut ok = true;
    for entry in &t.consist {
        let entry_total =
            consist_entry(entry.get()).map(|(n, name)| (n, name, list.len().saturating_add(n)));
        match entry_total {
            Ok((_, _, total)) if total > MAX_VEHICLES => {
                l.err(
                    entry.span(),
                    format!(
                        "train.consist: this entry makes {total} vehicles, more than the \
                         {MAX_VEHICLES} a train may have"
                    ),
                    Some("the longest trains run have about 700 wagons".into()),
                );
                return None;
            }
            Ok((n, name, _)) => match vehicles.get(name) {
                Some(v) => list.extend(std::iter::repeat_n(v.clone(), n)),
                None => {
                    ok = false;
                    if raw.vehicles.contains_key(name) {
                        continue; // the type itself had errors, already reported
                    }
                    let help = nearest(name, raw.vehicles.keys().map(|k| k.as_str()), 2)
                        .map(|s| format!("did you mean `{s}`?"))
                        .or_else(|| {
                            Some(format!(
                                "defined vehicle types: {}",
                                raw.vehicles.keys().cloned().collect::<Vec<_>>().join(", ")
                            ))
                        });
                    l.err(
                        entry.span(),
                        format!("unknown vehicle type `{name}` in train.consist"),
                        help,
                    );
                }
            },
            Err(e) => {
                ok = false;
                l.err(
                    entry.span(),
                    format!("train.consist: {e}"),
                    Some("write \"loco\" or \"40 * wagon\"".into()),
                );
            }
        }
    }
    if ok && list.is_empty() {
        l.err(
            0..0,
            "train.consist is empty: the train needs at least one vehicle",
            None,
        );
        ok = false;
    }
    // Couplers: one type for all, then the per-position changes.
    let coupler_named = |l: &mut Lower, s: &SStr| -> Option<crate::coupler::Coupler> {
        let types = coupler_types?;
        let n = s.get().trim();
        let found = types.get(n).cloned();
        if found.is_none() {
            let help = nearest(n, types.keys().map(|k| k.as_str()), 2)
                .map(|s| format!("did you mean `{s}`?"))
                .or_else(|| Some("define it as [couplers.<name>]".into()));
            l.err(s.span(), format!("no coupler type `{n}`"), help);
        }
        found
    };
    let mut couplers = Vec::new();
    if let Some(c) = &t.coupler {
        match coupler_named(l, c) {
            Some(k) if list.len() >= 2 => couplers = vec![k; list.len() - 1],
            Some(_) => {
                l.err(
                    c.span(),
                    "train.coupler: a train of one vehicle has no couplers",
                    None,
                );
                ok = false;
            }
            None => ok = false,
        }
    }
    for p in &t.positions {
        if let Some(name) = &p.vehicle {
            let Some(r) = couplers::positions(l, &p.at, list.len(), "vehicle") else {
                ok = false;
                continue;
            };
            match vehicles.get(name.get().trim()) {
                Some(v) => {
                    for i in r {
                        list[i] = v.clone();
                    }
                }
                None => {
                    ok = false;
                    if !raw.vehicles.contains_key(name.get().trim()) {
                        let help = nearest(
                            name.get().trim(),
                            raw.vehicles.keys().map(|k| k.as_str()),
                            2,
                        )
                        .map(|s| format!("did you mean `{s}`?"));
                        l.err(
                            name.span(),
                            format!(
                                "unknown vehicle type `{}` in train.positions",
                                name.get().trim()
                            ),
                            help,
                        );
                    }
                }
            }
        }
        if let Some(name) = &p.coupler {
            if couplers.is_empty() {
                l.err(
                    name.span(),
                    "train.positions: a coupler change needs `train.coupler` (the train is rigid without it)",
                    None,
                );
                ok = false;
                continue;
            }
            let Some(r) = couplers::positions(l, &p.at, couplers.len(), "coupler") else {
                ok = false;
                continue;
            };
            match coupler_named(l, name) {
                Some(k) => {
                    for j in r {
                        couplers[j] = k.clone();
                    }
                }
                None => ok = false,
            }
        }
        if p.vehicle.is_none() && p.coupler.is_none() {
            l.err(
                p.at.span(),
                "train.positions: say what changes there, `vehicle` or `coupler`",
                None,
            );
            ok = false;
        }
    }
    let x0 = l.opt(
        &t.initial_position,
        Expect::LENGTH,
        "train.initial_position",
        0.0,
    );
    let v0 = l.opt(&t.initial_speed, Expect::SPEED, "train.initial_speed", 0.0);
    let law = match &t.curve_resistance {
        Some(s) => l.choice(
            s,
            "train.curve_resistance",
            &[
                ("roeckl", CurveResistanceLaw::Roeckl),
                ("tbt600", CurveResistanceLaw::Tbt600),
                ("area", CurveResistanceLaw::Area),
                ("none", CurveResistanceLaw::None),
            ],
        ),
        None => Some(CurveResistanceLaw::Roeckl),
    };
    let v_std = l.opt_positive(
        &t.standstill_speed,
        Expect::SPEED,
        "train.standstill_speed",
        0.01,
        false,
    );
    let initial_slack = match &t.initial_slack {
        Some(s) => l.choice(
            s,
            "train.initial_slack",
            &[("centred", 0.0), ("bunched", -1.0), ("stretched", 1.0)],
        ),
        None => Some(0.0),
    };
    if !ok {
        return None;
    }
    Some(TrainSpec {
        initial_slack: initial_slack?,
        vehicles: list,
        initial_position_m: x0?,
        initial_speed_mps: v0?,
        curve_resistance: law?,
        standstill_speed_mps: v_std?,
        couplers,
    })
}

/// A spring's stiffness and law: `stiffness` (linear, or with `backlash`) or a `curve`.
fn lower_spring_law(
    l: &mut Lower,
    s: &RawSpring,
    g: &dyn Fn(&str) -> String,
) -> Option<(f64, crate::mechanics::SpringLaw)> {
    use crate::mechanics::SpringLaw;
    const ANGLE: Expect = Expect {
        dim: Dim::ANGLE,
        si_unit: "rad",
        what: "angle",
    };
    match (&s.stiffness, &s.curve) {
        (Some(k), None) => {
            let k = l.positive(k, Expect::TORSIONAL_STIFFNESS, &g("stiffness"), false)?;
            match &s.backlash {
                None => Some((k, SpringLaw::Linear)),
                Some(b) => {
                    let b = l.positive(b, ANGLE, &g("backlash"), false)?;
                    Some((k, SpringLaw::Backlash { clearance_rad: b }))
                }
            }
        }
        (None, Some(c)) => {
            if let Some(b) = &s.backlash {
                l.err(
                    b.0.span(),
                    format!(
                        "`{}`: give the clearance in the curve itself (a flat piece)",
                        g("backlash")
                    ),
                    None,
                );
                return None;
            }
            let mut points = Vec::new();
            for (i, [x, t]) in c.get().iter().enumerate() {
                let x = l.q(x, ANGLE, &format!("{}[{i}][0]", g("curve")));
                let t = l.q(t, Expect::TORQUE, &format!("{}[{i}][1]", g("curve")));
                points.push((x?, t?));
            }
            let rising = points
                .windows(2)
                .all(|w| w[1].0 > w[0].0 && w[1].1 >= w[0].1);
            let through_origin = points.iter().any(|p| p.0 == 0.0 && p.1 == 0.0);
            if points.len() < 2 || !rising || !through_origin {
                l.err(
                    c.span(),
                    format!(
                        "`{}` needs at least two [twist, torque] points, twist rising, torque not falling, one of them [0, 0]",
                        g("curve")
                    ),
                    None,
                );
                return None;
            }
            let zero = points.iter().position(|p| p.0 == 0.0).expect("checked");
            let slope = |a: (f64, f64), b: (f64, f64)| (b.1 - a.1) / (b.0 - a.0);
            let k0 = if zero + 1 < points.len() {
                slope(points[zero], points[zero + 1])
            } else {
                slope(points[zero - 1], points[zero])
            };
            Some((k0, SpringLaw::Curve { points }))
        }
        (Some(k), Some(_)) => {
            l.err(
                k.0.span(),
                format!(
                    "`{}` and `{}` exclude each other",
                    g("stiffness"),
                    g("curve")
                ),
                None,
            );
            None
        }
        (None, None) => {
            l.err(
                s.name.span(),
                format!(
                    "missing `{}` (in N*m/rad) or `{}`",
                    g("stiffness"),
                    g("curve")
                ),
                None,
            );
            None
        }
    }
}

/// Rotational damping [N m s/rad].
const ROTATIONAL_DAMPING: Expect = Expect {
    dim: Dim::new(2, 1, -1, 0, -1),
    si_unit: "N*m*s/rad",
    what: "rotational damping",
};

fn lower_drives(
    l: &mut Lower,
    raw: &BTreeMap<String, RawDrive>,
    has_contact: bool,
    types: Option<&BTreeMap<String, motors::MotorType>>,
    vehicle_count: usize,
) -> Option<Vec<DriveSpec>> {
    use crate::mechanics::{Motor, Node, Spring, Wheel};
    let mut out = Vec::new();
    let mut ok = true;
    let mut names: BTreeMap<String, ()> = BTreeMap::new();
    for (dname, d) in raw {
        let f = |k: &str| format!("drives.{dname}.{k}");
        let mut unique = |l: &mut Lower, s: &SStr| {
            let n = s.get().trim().to_string();
            if names.insert(n.clone(), ()).is_some() {
                l.err(s.span(), format!("the name `{n}` is used twice; node, spring, wheel and motor names are unique in a scenario"), None);
                false
            } else {
                true
            }
        };
        let mut nodes = Vec::new();
        for (i, n) in d.nodes.iter().enumerate() {
            ok &= unique(l, &n.name);
            match l.positive(
                &n.inertia,
                Expect::INERTIA,
                &f(&format!("nodes[{i}].inertia")),
                false,
            ) {
                Some(j) => nodes.push(Node {
                    name: n.name.get().trim().to_string(),
                    inertia_kgm2: j,
                }),
                None => ok = false,
            }
        }
        let node_index = |l: &mut Lower, s: &SStr, field: &str| -> Option<usize> {
            let name = s.get().trim();
            let found = d.nodes.iter().position(|n| n.name.get().trim() == name);
            if found.is_none() {
                let help = nearest(name, d.nodes.iter().map(|n| n.name.get().as_str()), 2)
                    .map(|s| format!("did you mean `{s}`?"));
                l.err(
                    s.span(),
                    format!("`{field}`: no node `{name}` in drive `{dname}`"),
                    help,
                );
            }
            found
        };
        let mut springs = Vec::new();
        for (i, s) in d.springs.iter().enumerate() {
            let g = |k: &str| f(&format!("springs[{i}].{k}"));
            ok &= unique(l, &s.name);
            let from = node_index(l, &s.from, &g("from"));
            let to = node_index(l, &s.to, &g("to"));
            let law = lower_spring_law(l, s, &g);
            let c = l.opt_positive(&s.damping, ROTATIONAL_DAMPING, &g("damping"), 0.0, true);
            let r = l.opt_positive(&s.ratio, Expect::RATIO, &g("ratio"), 1.0, false);
            match (from, to, law, c, r) {
                (Some(from), Some(to), Some((k, law)), Some(c), Some(ratio)) if from != to => {
                    springs.push(Spring {
                        name: s.name.get().trim().to_string(),
                        from,
                        to,
                        stiffness_nmprad: k,
                        damping_nmsprad: c,
                        ratio,
                        law,
                    })
                }
                (Some(_), Some(_), Some(_), Some(_), Some(_)) => {
                    l.err(
                        s.to.span(),
                        format!("`{}`: a spring joins two different nodes", g("to")),
                        None,
                    );
                    ok = false;
                }
                _ => ok = false,
            }
        }
        let frames = frames::lower_frames(l, dname, d, &mut unique);
        let mut wheels = Vec::new();
        for (i, w) in d.wheels.iter().enumerate() {
            let g = |k: &str| f(&format!("wheels[{i}].{k}"));
            ok &= unique(l, &w.name);
            let node = node_index(l, &w.node, &g("node"));
            let mass = match &w.mass {
                None => Some(None),
                Some(s) => frames::mass_index(l, dname, d, s, &g("mass")).map(Some),
            };
            let unbalance = l.opt_positive(&w.unbalance, Expect::RATIO, &g("unbalance"), 0.0, true);
            let r = l.positive(&w.radius, Expect::LENGTH, &g("radius"), false);
            let q = l.positive(&w.load, Expect::FORCE, &g("load"), false);
            let off = l.opt_positive(&w.offset, Expect::LENGTH, &g("offset"), 0.0, true);
            let side = match &w.side {
                Some(s) => l.choice(
                    s,
                    &g("side"),
                    &[
                        ("left", crate::vertical::RailSide::Left),
                        ("right", crate::vertical::RailSide::Right),
                        ("centre", crate::vertical::RailSide::Centre),
                    ],
                ),
                None => Some(crate::vertical::RailSide::Centre),
            };
            match (node, r, q, off, side, mass, unbalance) {
                (
                    Some(node),
                    Some(radius_m),
                    Some(load_n),
                    Some(offset_m),
                    Some(side),
                    Some(mass),
                    Some(unbalance),
                ) => wheels.push(Wheel {
                    unbalance,
                    mass,
                    side,
                    name: w.name.get().trim().to_string(),
                    node,
                    radius_m,
                    load_n,
                    offset_m,
                    leading: w.leading.unwrap_or(false),
                    // Numbered over all drives once they are lowered.
                    axle: 0,
                }),
                _ => ok = false,
            }
        }
        let contact = match &d.contact {
            Some(c) => match lower_contact(l, c, &f("contact")) {
                Some(law) => Some(law),
                None => {
                    ok = false;
                    None
                }
            },
            None => None,
        };
        if !wheels.is_empty() && !has_contact && d.contact.is_none() {
            l.err(
                d.wheels[0].name.span(),
                format!("drive `{dname}` has wheels but the scenario has no [contact] section"),
                Some("add [contact] with model = \"polach\" or \"curve\", or the drive's own `contact = { ... }`".into()),
            );
            ok = false;
        }
        let mut motors = Vec::new();
        for (i, m) in d.motors.iter().enumerate() {
            let g = |k: &str| f(&format!("motors[{i}].{k}"));
            ok &= unique(l, &m.name);
            let node = node_index(l, &m.node, &g("node"));
            let r = l.opt_positive(&m.ratio, Expect::RATIO, &g("ratio"), 1.0, false);
            let kind = match &m.kind {
                None => Some(motors::MotorType {
                    model: crate::motor::MotorModel::Ideal,
                    supply: None,
                }),
                Some(s) => {
                    let n = s.get().trim();
                    // Without the types (they had errors) the lookup says nothing more.
                    let Some(types) = types else {
                        ok = false;
                        continue;
                    };
                    let found = types.get(n).cloned();
                    if found.is_none() {
                        let help = nearest(n, types.keys().map(|k| k.as_str()), 2)
                            .map(|s| format!("did you mean `{s}`?"))
                            .or_else(|| Some("define it as [motor_types.<name>]".into()));
                        l.err(
                            s.span(),
                            format!("`{}`: no motor type `{n}`", g("type")),
                            help,
                        );
                    }
                    found
                }
            };
            let open_loop = matches!(
                kind.as_ref().map(|k| &k.model),
                Some(crate::motor::MotorModel::Induction(
                    crate::motor::InductionDrive {
                        control: crate::motor::InductionControl::VoltsPerHertz(_),
                        ..
                    }
                ))
            );
            let t = match (&m.torque, open_loop) {
                (Some(q), false) => l.q(q, Expect::TORQUE, &g("torque")),
                (None, true) => Some(0.0),
                (Some(q), true) => {
                    l.err(
                        q.0.span(),
                        format!("`{}`: a motor under open-loop V/f control takes no torque command; its torque follows from the supply's frequency and voltage", g("torque")),
                        None,
                    );
                    None
                }
                (None, false) => {
                    l.err(
                        m.name.span(),
                        format!("missing `{}` (the torque command, in N*m)", g("torque")),
                        None,
                    );
                    None
                }
            };
            match (node, r, t, kind) {
                (Some(node), Some(ratio), Some(torque_nm), Some(kind)) => motors.push(Motor {
                    name: m.name.get().trim().to_string(),
                    node,
                    ratio,
                    torque_nm,
                    model: kind.model,
                    supply: kind.supply,
                }),
                _ => ok = false,
            }
        }
        let vehicle = match &d.vehicle {
            None => Some(0),
            Some(v) => {
                let n = *v.get();
                if n >= 1 && (n as usize) <= vehicle_count {
                    Some(n as usize - 1)
                } else {
                    l.err(
                        v.span(),
                        format!(
                            "`{}`: the train has {vehicle_count} vehicles; give a position from 1",
                            f("vehicle")
                        ),
                        None,
                    );
                    None
                }
            }
        };
        let Some(vehicle) = vehicle else {
            ok = false;
            continue;
        };
        let vertical = match &d.vertical {
            None => Some(None),
            Some(v) => {
                let g = |k: &str| f(&format!("vertical.{k}"));
                let ms = l.positive(&v.sprung_mass, Expect::MASS, &g("sprung_mass"), false);
                let mw = l.positive(&v.unsprung_mass, Expect::MASS, &g("unsprung_mass"), false);
                let kp = l.positive(
                    &v.primary_stiffness,
                    Expect::STIFFNESS,
                    &g("primary_stiffness"),
                    false,
                );
                let cp = l.opt_positive(
                    &v.primary_damping,
                    Expect::FORCE_PER_SPEED,
                    &g("primary_damping"),
                    0.0,
                    true,
                );
                let mr = l.positive(&v.rail_mass, Expect::MASS, &g("rail_mass"), false);
                let kr = l.opt_positive(
                    &v.rail_stiffness,
                    Expect::STIFFNESS,
                    &g("rail_stiffness"),
                    5e7,
                    false,
                );
                let cr = l.opt_positive(
                    &v.rail_damping,
                    Expect::FORCE_PER_SPEED,
                    &g("rail_damping"),
                    0.2e6,
                    true,
                );
                let kh = l.opt_positive(
                    &v.contact_stiffness,
                    Expect::STIFFNESS,
                    &g("contact_stiffness"),
                    1e9,
                    false,
                );
                let ch = l.opt_positive(
                    &v.contact_damping,
                    Expect::FORCE_PER_SPEED,
                    &g("contact_damping"),
                    1e4,
                    true,
                );
                match (ms, mw, kp, cp, mr, kr, cr, kh, ch) {
                    (
                        Some(ms),
                        Some(mw),
                        Some(kp),
                        Some(cp),
                        Some(mr),
                        Some(kr),
                        Some(cr),
                        Some(kh),
                        Some(ch),
                    ) => Some(Some(crate::vertical::VerticalTrack {
                        sprung_mass_kg: ms,
                        unsprung_mass_kg: mw,
                        primary_stiffness_npm: kp,
                        primary_damping_nspm: cp,
                        rail_mass_kg: mr,
                        rail_stiffness_npm: kr,
                        rail_damping_nspm: cr,
                        contact_stiffness_npm: kh,
                        contact_damping_nspm: ch,
                    })),
                    _ => None,
                }
            }
        };
        let (Some(vertical), Some(frames)) = (vertical, frames) else {
            ok = false;
            continue;
        };
        out.push(DriveSpec {
            vertical,
            vehicle,
            name: dname.clone(),
            nodes,
            springs,
            masses: frames.masses,
            links: frames.links,
            bogies: frames.bogies,
            wheels,
            motors,
            transfer: None,
            contact,
        });
    }
    ok.then_some(out)
}

fn lower_curve_section(
    l: &mut Lower,
    raw: &RawCurveSection,
    vehicles: &BTreeMap<String, Vehicle>,
    train: &TrainSpec,
    track: &Track,
) -> Option<CurveSpec> {
    let unit_vmax = train
        .vehicles
        .iter()
        .filter_map(|v| v.traction.as_ref().map(|t| t.max_speed_mps))
        .fold(f64::INFINITY, f64::min);
    let default_vmax = unit_vmax.min(200.0 / 3.6);
    let max_speed = l.opt_positive(
        &raw.max_speed,
        Expect::SPEED,
        "curve.max_speed",
        default_vmax,
        false,
    )?;
    let step = l.opt_positive(&raw.step, Expect::SPEED, "curve.step", 0.5 / 3.6, false)?;
    if max_speed < 2.0 * step {
        l.err(
            raw.max_speed.as_ref().map_or(0..0, |q| q.0.span()),
            format!("curve.max_speed = {max_speed} m/s must be at least two steps of {step} m/s"),
            None,
        );
        return None;
    }
    if max_speed / step > 1e5 {
        l.err(
            raw.step.as_ref().map_or(0..0, |q| q.0.span()),
            "curve.step gives more than 100 000 speeds",
            None,
        );
        return None;
    }
    let target = match &raw.target_speed {
        Some(q) => Some(l.positive(q, Expect::SPEED, "curve.target_speed", false)?),
        None => None,
    };
    let mut cases = Vec::new();
    let mut ok = true;
    if raw.load_cases.is_empty() {
        let trailing: Vec<(Vehicle, f64)> = train
            .vehicles
            .iter()
            .filter(|v| v.traction.is_none())
            .map(|v| (v.clone(), 1.0))
            .collect();
        if !trailing.is_empty() {
            cases.push(LoadCase {
                name: "scenario train".into(),
                trailing,
                gradient: track.gradient(train.initial_position_m),
                radius_m: f64::INFINITY,
                starting_acceleration_mps2: 0.0,
                rotating_mass_factor: None,
            });
        }
    }
    for (i, c) in raw.load_cases.iter().enumerate() {
        let f = |k: &str| format!("curve.load_cases[{i}].{k}");
        let trailing: Option<Vec<(Vehicle, f64)>> = match (&c.trailing, &c.vehicle, &c.consist) {
            (Some(m), Some(v), None) => {
                let mass = l.positive(m, Expect::MASS, &f("trailing"), false);
                let veh = match vehicles.get(v.get().trim()) {
                    Some(veh) => Some(veh.clone()),
                    None => {
                        let help = nearest(v.get(), vehicles.keys().map(|k| k.as_str()), 2)
                            .map(|s| format!("did you mean `{s}`?"));
                        l.err(
                            v.span(),
                            format!("{}: unknown vehicle type `{}`", f("vehicle"), v.get()),
                            help,
                        );
                        None
                    }
                };
                match (mass, veh) {
                    (Some(m), Some(veh)) => {
                        let n = m / veh.mass_kg;
                        Some(vec![(veh, n)])
                    }
                    _ => None,
                }
            }
            (None, None, Some(list)) => {
                let mut out = Vec::new();
                let mut good = true;
                for entry in list {
                    match consist_entry(entry.get()) {
                        Ok((n, name)) => match vehicles.get(name) {
                            Some(v) => out.push((v.clone(), n as f64)),
                            None => {
                                good = false;
                                l.err(
                                    entry.span(),
                                    format!("{}: unknown vehicle type `{name}`", f("consist")),
                                    None,
                                );
                            }
                        },
                        Err(e) => {
                            good = false;
                            l.err(entry.span(), format!("{}: {e}", f("consist")), None);
                        }
                    }
                }
                good.then_some(out)
            }
            _ => {
                l.err(
                    c.gradient.as_ref().map_or(0..0, |q| q.0.span()),
                    format!("curve.load_cases[{i}]: give `trailing` with `vehicle`, or `consist`"),
                    None,
                );
                None
            }
        };
        let gradient = l.opt(&c.gradient, Expect::GRADIENT, &f("gradient"), 0.0);
        let radius = l.opt_positive(
            &c.radius,
            Expect::LENGTH,
            &f("radius"),
            f64::INFINITY,
            false,
        );
        let a = l.opt_positive(
            &c.starting_acceleration,
            Expect::ACCELERATION,
            &f("starting_acceleration"),
            0.0,
            true,
        );
        let gamma = match &c.rotating_mass_factor {
            Some(q) => l
                .positive(q, Expect::RATIO, &f("rotating_mass_factor"), false)
                .map(Some),
            None => Some(None),
        };
        match (trailing, gradient, radius, a, gamma) {
            (Some(trailing), Some(gradient), Some(radius_m), Some(a), Some(gamma)) => {
                cases.push(LoadCase {
                    name: c
                        .name
                        .clone()
                        .unwrap_or_else(|| format!("load case {}", i + 1)),
                    trailing,
                    gradient,
                    radius_m,
                    starting_acceleration_mps2: a,
                    rotating_mass_factor: gamma,
                })
            }
            _ => ok = false,
        }
    }
    ok.then_some(CurveSpec {
        max_speed_mps: max_speed,
        step_mps: step,
        load_cases: cases,
        target_speed_mps: target,
    })
}

fn lower_track(l: &mut Lower, raw: &RawTrack, law: Option<CurveResistanceLaw>) -> Option<Track> {
    let mut gradients = Vec::new();
    let mut ok = true;
    for (i, g) in raw.gradients.iter().enumerate() {
        let from = l.q(
            &g.from,
            Expect::LENGTH,
            &format!("track.gradients[{i}].from"),
        );
        let value = l.q(
            &g.value,
            Expect::GRADIENT,
            &format!("track.gradients[{i}].value"),
        );
        match (from, value) {
            (Some(from_m), Some(gradient)) => {
                if gradient.abs() > 0.2 {
                    l.err(
                        g.value.0.span(),
                        format!("track.gradients[{i}].value = {gradient} is steeper than 200 permille; a gradient is rise over run"),
                        Some("write \"6 permille\" or \"0.6 %\"".into()),
                    );
                    ok = false;
                }
                gradients.push(GradientSection { from_m, gradient })
            }
            _ => ok = false,
        }
    }
    let mut curves = Vec::new();
    for (i, c) in raw.curves.iter().enumerate() {
        let f = |k: &str| format!("track.curves[{i}].{k}");
        let from = l.q(&c.from, Expect::LENGTH, &f("from"));
        let radius = l.positive(&c.radius, Expect::LENGTH, &f("radius"), false);
        let length = l.positive(&c.length, Expect::LENGTH, &f("length"), true);
        let tin = l.opt_positive(
            &c.transition_in,
            Expect::LENGTH,
            &f("transition_in"),
            0.0,
            true,
        );
        let tout = l.opt_positive(
            &c.transition_out,
            Expect::LENGTH,
            &f("transition_out"),
            0.0,
            true,
        );
        let cant = l.opt_positive(&c.cant, Expect::LENGTH, &f("cant"), 0.0, true);
        let dir = match &c.direction {
            Some(s) => l.choice(
                s,
                &f("direction"),
                &[
                    ("right", CurveDirection::Right),
                    ("left", CurveDirection::Left),
                ],
            ),
            None => Some(CurveDirection::Right),
        };
        if let (Some(r), Some(law)) = (radius, law) {
            if r <= law.minimum_radius_m() {
                l.err(
                    c.radius.0.span(),
                    format!(
                        "{} = {r} m is below the {:?} curve-resistance law's range (> {} m)",
                        f("radius"),
                        law,
                        law.minimum_radius_m()
                    ),
                    None,
                );
                ok = false;
            }
        }
        match (from, radius, length, tin, tout, cant, dir) {
            (
                Some(from_m),
                Some(radius_m),
                Some(arc_length_m),
                Some(ti),
                Some(to),
                Some(cant_m),
                Some(direction),
            ) => curves.push((
                c.from.0.span(),
                Curve {
                    from_m,
                    transition_in_m: ti,
                    arc_length_m,
                    transition_out_m: to,
                    radius_m,
                    cant_m,
                    direction,
                },
            )),
            _ => ok = false,
        }
    }
    if !ok {
        return None;
    }
    let curve_list: Vec<Curve> = curves.iter().map(|(_, c)| c.clone()).collect();
    let profile = match &raw.irregularity {
        None => None,
        Some(ir) => Some(lower_irregularity(l, ir)?),
    };
    match Track::new(&gradients, &curve_list) {
        Ok(mut t) => {
            t.profile = profile;
            Some(t)
        }
        Err(e) => {
            let span = match &e {
                crate::track::TrackError::GradientOrder(i) => raw.gradients[*i].from.0.span(),
                crate::track::TrackError::CurveOverlap(i)
                | crate::track::TrackError::CurveGeometry(i, _) => curves[*i].0.clone(),
            };
            l.err(span, format!("track: {e}"), None);
            None
        }
    }
}

/// Generates the rails' vertical irregularity of [track.irregularity].
fn lower_irregularity(l: &mut Lower, ir: &RawIrregularity) -> Option<crate::vertical::RailProfile> {
    let f = |k: &str| format!("track.irregularity.{k}");
    let class = *ir.class.get();
    if !(1..=6).contains(&class) {
        l.err(
            ir.class.span(),
            format!("`{}` must be an FRA class from 1 to 6", f("class")),
            None,
        );
        return None;
    }
    let seed = ir.seed.as_ref().map_or(1, |s| *s.get());
    let start = l.opt(&ir.start, Expect::LENGTH, &f("start"), 0.0)?;
    let length = l.positive(&ir.length, Expect::LENGTH, &f("length"), false)?;
    let spacing = l.opt_positive(&ir.spacing, Expect::LENGTH, &f("spacing"), 0.25, false)?;
    let lo = l.opt_positive(
        &ir.min_wavelength,
        Expect::LENGTH,
        &f("min_wavelength"),
        1.524,
        false,
    )?;
    let hi = l.opt_positive(
        &ir.max_wavelength,
        Expect::LENGTH,
        &f("max_wavelength"),
        304.8,
        false,
    )?;
    match crate::irregularity::generate(
        crate::irregularity::FRA_CLASSES[class as usize - 1],
        length,
        spacing,
        lo,
        hi,
        seed as u64,
    ) {
        Ok(rec) => Some(crate::vertical::RailProfile {
            start_m: start,
            spacing_m: spacing,
            vertical_m: rec.vertical_m,
            cross_level_m: rec.cross_level_m,
        }),
        Err(e) => {
            l.err(ir.length.0.span(), format!("track.irregularity: {e}"), None);
            None
        }
    }
}

fn lower_driver(l: &mut Lower, raw: &RawDriver) -> Option<Driver> {
    let Some(points) = &raw.throttle else {
        return Some(Driver {
            throttle: Schedule::constant(1.0),
        });
    };
    let mut out = Vec::new();
    let mut ok = true;
    for (i, p) in points.get().iter().enumerate() {
        let t = l.q(&p.at, Expect::TIME, &format!("driver.throttle[{i}].at"));
        let v = l.q(
            &p.value,
            Expect::RATIO,
            &format!("driver.throttle[{i}].value"),
        );
        match (t, v) {
            (Some(t), Some(v)) => {
                if !(0.0..=1.0).contains(&v) {
                    l.err(
                        p.value.0.span(),
                        format!("driver.throttle[{i}].value = {v}: the throttle lies in 0..1"),
                        None,
                    );
                    ok = false;
                }
                if let Some(&(tp, _)) = out.last() {
                    if t < tp {
                        l.err(
                            p.at.0.span(),
                            format!("driver.throttle[{i}].at goes back in time ({t} s < {tp} s)"),
                            None,
                        );
                        ok = false;
                    }
                }
                if out.len() >= 2 {
                    let (ta, _) = out[out.len() - 2];
                    let (tb, _) = out[out.len() - 1];
                    if ta == tb && tb == t {
                        l.err(
                            p.at.0.span(),
                            format!("driver.throttle[{i}]: three points at {t} s"),
                            None,
                        );
                        ok = false;
                    }
                }
                out.push((t, v));
            }
            _ => ok = false,
        }
    }
    if out.is_empty() {
        l.err(points.span(), "driver.throttle has no points", None);
        return None;
    }
    ok.then_some(Driver {
        throttle: Schedule { points: out },
    })
}

fn lower_controllers(
    l: &mut Lower,
    raw: &BTreeMap<String, RawController>,
    drives: &[DriveSpec],
) -> Option<Vec<ControllerSpec>> {
    let mut out = Vec::new();
    let mut ok = true;
    for (name, c) in raw {
        let f = |k: &str| format!("controllers.{name}.{k}");
        let Some(kind) = l.choice(
            &c.kind,
            &f("type"),
            &[
                ("speed", 0),
                ("combined_correction", 1),
                ("vehicle", 2),
                ("slope_seeking", 3),
                ("max_adhesion", 4),
            ],
        ) else {
            ok = false;
            continue;
        };
        let period = l.positive(&c.sample_period, Expect::TIME, &f("sample_period"), false);
        let at = c.kind.span();
        let speed_keys: [(&str, bool); 3] = [
            ("target_speed", c.target_speed.is_some()),
            ("gain_p", c.gain_p.is_some()),
            ("gain_i", c.gain_i.is_some()),
        ];
        let slip_keys: [(&str, bool); 11] = [
            ("motor", c.motor.is_some()),
            ("speed_node", c.speed_node.is_some()),
            ("radius", c.radius.is_some()),
            ("reference", c.reference.is_some()),
            ("demand", c.demand.is_some()),
            ("acceleration_threshold", c.acceleration_threshold.is_some()),
            ("slip_threshold", c.slip_threshold.is_some()),
            ("filter_time", c.filter_time.is_some()),
            ("reduction_rate", c.reduction_rate.is_some()),
            ("hold_time", c.hold_time.is_some()),
            ("recovery_rates", c.recovery_rates.is_some()),
        ];
        let vehicle_keys: [(&str, bool); 8] = [
            ("force", c.force.is_some()),
            ("max_force", c.max_force.is_some()),
            ("position_force", c.position_force.is_some()),
            ("taper", c.taper.is_some()),
            ("axles", c.axles.is_some()),
            ("limit_below", c.limit_below.is_some()),
            ("slip_gain_p", c.slip_gain_p.is_some()),
            ("slip_gain_i", c.slip_gain_i.is_some()),
        ];
        let sensor_key = [("sensor", c.sensor.is_some())];
        let slope_keys: [(&str, bool); 5] = [
            ("test_amplitude", c.test_amplitude.is_some()),
            ("test_frequency", c.test_frequency.is_some()),
            ("demodulation_time", c.demodulation_time.is_some()),
            ("desired_gradient", c.desired_gradient.is_some()),
            ("reference_rate", c.reference_rate.is_some()),
        ];
        let peak_keys: [(&str, bool); 3] = [
            ("observer_time", c.observer_time.is_some()),
            ("seek_step", c.seek_step.is_some()),
            ("seek_period", c.seek_period.is_some()),
        ];
        let reference_keys: [(&str, bool); 3] = [
            ("min_slip", c.min_slip.is_some()),
            ("max_slip", c.max_slip.is_some()),
            ("initial_slip", c.initial_slip.is_some()),
        ];
        let adhesion = [&slope_keys[..], &peak_keys, &reference_keys].concat();
        // The keys a type does not use: everything but its own.
        let foreign: Vec<(&str, bool)> = match kind {
            0 => [&slip_keys[..], &vehicle_keys, &sensor_key, &adhesion].concat(),
            1 => [&speed_keys[..], &vehicle_keys, &adhesion].concat(),
            2 => [&slip_keys[..], &speed_keys[1..], &adhesion].concat(),
            3 => [
                &slip_keys[3..4],
                &slip_keys[5..],
                &speed_keys,
                &vehicle_keys[..6],
                &peak_keys,
            ]
            .concat(),
            _ => [
                &slip_keys[3..4],
                &slip_keys[5..],
                &speed_keys,
                &vehicle_keys[..6],
                &slope_keys,
            ]
            .concat(),
        };
        let kind_name = [
            "speed",
            "combined_correction",
            "vehicle",
            "slope_seeking",
            "max_adhesion",
        ][kind];
        for (k, present) in &foreign {
            if *present {
                l.err(
                    at.clone(),
                    format!("`{}` is not used by a {kind_name} controller", f(k)),
                    None,
                );
                ok = false;
            }
        }
        if kind >= 3 {
            match control::lower_adhesion_control(l, name, c, period, kind == 4, drives) {
                Some(v) => out.push(ControllerSpec::Adhesion(v)),
                None => ok = false,
            }
            continue;
        }
        if kind == 2 {
            match control::lower_vehicle_control(l, name, c, period, drives) {
                Some(v) => out.push(ControllerSpec::Vehicle(v)),
                None => ok = false,
            }
            continue;
        }
        if kind == 0 {
            let target = l.required_positive(
                &c.target_speed,
                Expect::SPEED,
                &f("target_speed"),
                at.clone(),
                true,
            );
            let kp = l.opt_positive(&c.gain_p, GAIN_P, &f("gain_p"), 0.5, true);
            let ki = l.opt_positive(&c.gain_i, GAIN_I, &f("gain_i"), 0.02, true);
            match (period, target, kp, ki) {
                (Some(p), Some(t), Some(kp), Some(ki)) => {
                    out.push(ControllerSpec::Speed(SpeedControllerSpec {
                        name: name.clone(),
                        sample_period_s: p,
                        target_speed_mps: t,
                        gain_p_spm: kp,
                        gain_i_pm: ki,
                    }))
                }
                _ => ok = false,
            }
            continue;
        }
        // combined_correction: names must exist in the drives.
        let (motors, nodes) = control::drive_names(drives);
        let wheels: Vec<&str> = drives
            .iter()
            .flat_map(|d| d.wheels.iter().map(|w| w.name.as_str()))
            .collect();
        let name_of = |l: &mut Lower,
                       s: &Option<SStr>,
                       key: &str,
                       list: &[&str],
                       what: &str|
         -> Option<String> {
            match s {
                Some(s) => control::known_name(l, s, list, &f(key), what),
                None => {
                    l.err(
                        at.clone(),
                        format!("missing `{}` (the {what} it works on)", f(key)),
                        None,
                    );
                    None
                }
            }
        };
        let mut motor = name_of(l, &c.motor, "motor", &motors, "motor");
        if let (Some(name), Some(s)) = (&motor, &c.motor) {
            let open_loop = drives.iter().flat_map(|d| d.motors.iter()).any(|m| {
                &m.name == name
                    && matches!(
                        m.model,
                        crate::motor::MotorModel::Induction(crate::motor::InductionDrive {
                            control: crate::motor::InductionControl::VoltsPerHertz(_),
                            ..
                        })
                    )
            });
            if open_loop {
                l.err(
                    s.span(),
                    format!("`{}`: motor `{name}` is under open-loop V/f control and takes no torque command", f("motor")),
                    Some("give its motor type `control = \"field_oriented\"`, or use a torque-source or ideal motor".into()),
                );
                motor = None;
            }
        }
        let node = name_of(l, &c.speed_node, "speed_node", &nodes, "node");
        let radius =
            l.required_positive(&c.radius, Expect::LENGTH, &f("radius"), at.clone(), false);
        let reference = match &c.reference {
            None => Some(SlipReference::Ground),
            Some(r) => match r.get() {
                RawReference::Ground(g) if g.trim() == "ground" => Some(SlipReference::Ground),
                RawReference::Ground(g) => {
                    l.err(
                        r.span(),
                        format!(
                            "`{}` = \"{g}\": write \"ground\" or a list of wheel names",
                            f("reference")
                        ),
                        None,
                    );
                    None
                }
                RawReference::Wheels(list) => {
                    let missing: Vec<&String> = list
                        .iter()
                        .filter(|w| !wheels.contains(&w.trim()))
                        .collect();
                    if list.is_empty() || !missing.is_empty() {
                        l.err(
                            r.span(),
                            format!(
                                "`{}`: unknown wheels {missing:?}; wheels: {}",
                                f("reference"),
                                wheels.join(", ")
                            ),
                            None,
                        );
                        None
                    } else {
                        Some(SlipReference::MinWheel(
                            list.iter().map(|w| w.trim().to_string()).collect(),
                        ))
                    }
                }
            },
        };
        let demand = match &c.demand {
            Some(q) => l.positive(q, Expect::TORQUE, &f("demand"), true).map(Some),
            None => Some(None),
        };
        let a_t = l.opt_positive(
            &c.acceleration_threshold,
            Expect::ACCELERATION,
            &f("acceleration_threshold"),
            0.5,
            false,
        );
        let v_st = l.opt_positive(
            &c.slip_threshold,
            Expect::SPEED,
            &f("slip_threshold"),
            1.0,
            false,
        );
        let tau = l.opt_positive(&c.filter_time, Expect::TIME, &f("filter_time"), 0.01, true);
        let r_d = l.opt_positive(
            &c.reduction_rate,
            Expect::TORQUE_RATE,
            &f("reduction_rate"),
            10_000.0,
            false,
        );
        let hold = l.opt_positive(&c.hold_time, Expect::TIME, &f("hold_time"), 0.1, false);
        let rates = match &c.recovery_rates {
            None => Some([3000.0, 1500.0, 600.0]),
            Some(list) => {
                let v = l.each_of(list.get(), &f("recovery_rates"), |l, q, k| {
                    l.positive(q, Expect::TORQUE_RATE, k, false)
                });
                match v {
                    Some(v) if v.len() == 3 => Some([v[0], v[1], v[2]]),
                    Some(_) => {
                        l.err(
                            list.span(),
                            format!(
                                "`{}` takes three rates (to 80, 95 and 100 %)",
                                f("recovery_rates")
                            ),
                            None,
                        );
                        None
                    }
                    None => None,
                }
            }
        };
        if let (Some(p), Some(h)) = (period, hold) {
            let n = h / p;
            if (n - n.round()).abs() > 1e-6 * n.max(1.0) {
                l.err(
                    c.hold_time.as_ref().map_or(at.clone(), |q| q.0.span()),
                    format!(
                        "`{}` must be a whole number of sample periods",
                        f("hold_time")
                    ),
                    None,
                );
                ok = false;
            }
        }
        let sensor = control::lower_sensor(l, &c.sensor, period, &f);
        match (
            period, motor, node, radius, reference, demand, a_t, v_st, tau, r_d, hold, rates,
            sensor,
        ) {
            (
                Some(p),
                Some(motor),
                Some(speed_node),
                Some(radius_m),
                Some(reference),
                Some(demand_nm),
                Some(a_t),
                Some(v_st),
                Some(tau),
                Some(r_d),
                Some(hold),
                Some(rates),
                Some(sensor),
            ) if control::inherited_demand_is_traction(l, name, c, &motor, drives) => {
                out.push(ControllerSpec::Slip(SlipControllerDef {
                    sensor,
                    name: name.clone(),
                    sample_period_s: p,
                    motor,
                    speed_node,
                    radius_m,
                    reference,
                    demand_nm,
                    acceleration_threshold_mps2: a_t,
                    slip_threshold_mps: v_st,
                    filter_time_s: tau,
                    reduction_rate_nmps: r_d,
                    hold_time_s: hold,
                    recovery_rates_nmps: rates,
                }))
            }
            _ => ok = false,
        }
    }
    ok.then_some(out)
}

/// The most samples a sample period may give over the run (an output grid, a controller's).
const MAX_SAMPLES: f64 = 5e7;

/// An error at `at` (the scenario's start without it) if the period `dt` of `field` gives more
/// than [`MAX_SAMPLES`] samples over the stop time `t`.
fn sample_count(l: &mut Lower, field: &str, dt: f64, t: f64, at: Option<Range<usize>>) {
    if t / dt > MAX_SAMPLES {
        l.err(
            at.unwrap_or(0..0),
            format!(
                "{field} = {dt:.3e} s gives more than {MAX_SAMPLES:e} samples over stop.time = {} s",
                crate::text::number(t)
            ),
            None,
        );
    }
}

fn lower_solver(l: &mut Lower, raw: &RawSolver) -> Option<SolverSettings> {
    let d = SolverSettings::default();
    let method = match &raw.method {
        Some(s) => {
            let opts: Vec<(&'static str, SolverMethod)> = SolverMethod::NAMES
                .iter()
                .map(|n| (*n, SolverMethod::from_name(n).expect("listed")))
                .collect();
            l.choice(s, "solver.method", &opts)
        }
        None => Some(d.method),
    };
    let rtol = l.opt_positive(&raw.rtol, Expect::RATIO, "solver.rtol", d.rtol, false);
    let atol = l.opt_positive(&raw.atol, Expect::RATIO, "solver.atol", d.atol, false);
    let h0 = l.opt_positive(
        &raw.initial_step,
        Expect::TIME,
        "solver.initial_step",
        d.initial_step_s,
        false,
    );
    let step = l.opt_positive(
        &raw.step,
        Expect::TIME,
        "solver.step",
        d.fixed_step_s,
        false,
    );
    let jacobian_interval = l.opt_positive(
        &raw.jacobian_interval,
        Expect::TIME,
        "solver.jacobian_interval",
        d.jacobian_interval_s,
        false,
    );
    if let (Some(q), Some(m)) = (&raw.step, method) {
        if !m.is_fixed_step() {
            l.err(
                q.0.span(),
                "solver.step is the fixed step of method = \"rk4\", \"ros2\" or \"ros2_low_damping\"; the adaptive methods choose their own",
                None,
            );
        }
    }
    if let (Some(c), Some(m)) = (&raw.compiled, method) {
        if !m.is_fixed_step() {
            l.err(
                c.span(),
                "solver.compiled belongs to the fixed-step methods \"rk4\", \"ros2\" and \"ros2_low_damping\"",
                None,
            );
        }
    }
    if let (Some(q), Some(m)) = (&raw.jacobian_interval, method) {
        if m.rosenbrock_gamma().is_none() {
            l.err(
                q.0.span(),
                "solver.jacobian_interval belongs to method = \"ros2\" or \"ros2_low_damping\"",
                None,
            );
        }
    }
    let max_steps = match &raw.max_steps {
        Some(n) if *n.get() > 0 => Some(*n.get() as usize),
        Some(n) => {
            l.err(
                n.span(),
                "solver.max_steps must be a positive integer",
                None,
            );
            None
        }
        None => Some(d.max_steps),
    };
    let init = match &raw.initialisation {
        Some(s) => l.choice(
            s,
            "solver.initialisation",
            &[
                ("given", Initialisation::Given),
                ("steady", Initialisation::Steady),
            ],
        ),
        None => Some(Initialisation::Given),
    };
    if let (Some(r), Some(q)) = (rtol, &raw.rtol) {
        if r >= 0.1 {
            l.err(
                q.0.span(),
                format!("solver.rtol = {r} is too loose to be a tolerance"),
                None,
            );
            return None;
        }
    }
    Some(SolverSettings {
        method: method?,
        rtol: rtol?,
        atol: atol?,
        initial_step_s: h0?,
        fixed_step_s: step?,
        jacobian_interval_s: jacobian_interval?,
        compiled: raw.compiled.as_ref().map_or(d.compiled, |c| *c.get()),
        max_steps: max_steps?,
        initialisation: init?,
    })
}

fn lower_checks(l: &mut Lower, raw: &RawChecks) -> Option<ChecksSettings> {
    let d = ChecksSettings::default();
    let tol = l.opt_positive(
        &raw.matching_tolerance,
        Expect::RATIO,
        "checks.matching_tolerance",
        d.matching_tolerance,
        false,
    );
    let band = match &raw.corrugation_band {
        None => Some(d.corrugation_band_m),
        Some(list) => {
            let v = l.each_of(list.get(), "checks.corrugation_band", |l, q, k| {
                l.positive(q, Expect::LENGTH, k, false)
            });
            match v.as_deref() {
                Some([a, b]) if a < b => Some((*a, *b)),
                Some(_) => {
                    l.err(
                        list.span(),
                        "checks.corrugation_band takes two rising wavelengths, e.g. [\"25 mm\", \"80 mm\"]",
                        None,
                    );
                    None
                }
                None => None,
            }
        }
    };
    let pressure = match &raw.max_contact_pressure {
        None => Some(None),
        Some(q) => l
            .positive(q, Expect::PRESSURE, "checks.max_contact_pressure", false)
            .map(Some),
    };
    let unbalance = l.opt_positive(
        &raw.max_unbalance,
        Expect::RATIO,
        "checks.max_unbalance",
        d.max_unbalance,
        true,
    );
    Some(ChecksSettings {
        matching_tolerance: tol?,
        corrugation_band_m: band?,
        max_contact_pressure_pa: pressure?,
        max_unbalance: unbalance?,
    })
}

/// Lowers a deserialised scenario.
pub(super) fn lower(l: &mut Lower, raw: &RawScenario) -> Option<Scenario> {
    let g = match &raw.constants.g {
        Some(q) => l.positive(q, Expect::ACCELERATION, "constants.g", false),
        None => Some(Constants::default().g),
    };
    let contact = raw.contact.as_ref().map(|c| lower_contact(l, c, "contact"));
    let contact_law = contact.as_ref().and_then(|c| c.as_ref());
    let mut vehicles = BTreeMap::new();
    for (name, v) in &raw.vehicles {
        if let Some(veh) = lower_vehicle(l, name, v, contact_law) {
            vehicles.insert(name.clone(), veh);
        }
    }
    let coupler_types = couplers::lower_couplers(l, &raw.couplers);
    let train = lower_train(l, raw, &vehicles, coupler_types.as_ref());
    let track = lower_track(l, &raw.track, train.as_ref().map(|t| t.curve_resistance));
    let rail = lower_rail(l, &raw.rail);
    let supplies = motors::lower_supplies(l, &raw.supplies);
    let motor_types =
        motors::lower_motor_types(l, &raw.motor_types, supplies.as_deref().unwrap_or(&[]));
    let mut expanded = BTreeMap::new();
    for (name, d) in &raw.drives {
        match crate::scenario::presets::expand(d) {
            Ok(e) => {
                expanded.insert(name.clone(), e);
            }
            Err(errors) => {
                for e in errors {
                    l.err(
                        e.span,
                        format!("drives.{name}.presets: {}", e.message),
                        e.help,
                    );
                }
            }
        }
    }
    let mut drives = lower_drives(
        l,
        &expanded,
        raw.contact.is_some(),
        motor_types.as_ref(),
        train.as_ref().map_or(usize::MAX, |t| t.vehicles.len()),
    );
    if let (Some(d), Some(t)) = (&mut drives, &train) {
        if !frames::build_load_transfer(l, &expanded, d, &t.vehicles, !t.couplers.is_empty()) {
            drives = None;
        }
    }
    if let Some(d) = &mut drives {
        let mut next = 0;
        for drive in d.iter_mut() {
            for group in crate::mechanics::axle_groups(&drive.wheels, drive.masses.len()) {
                for k in group {
                    drive.wheels[k].axle = next;
                }
                next += 1;
            }
        }
    }
    let curving = match &raw.curving {
        None => Some(None),
        Some(c) => curving::lower_curving(l, c, drives.as_deref(), &expanded).map(Some),
    };
    let curve = match (&train, &track) {
        (Some(t), Some(tr)) => lower_curve_section(l, &raw.curve, &vehicles, t, tr),
        _ => None,
    };
    let driver = lower_driver(l, &raw.driver);
    // Without the drives (they had errors) the controllers' names cannot be checked; saying
    // that every motor they name is missing would bury the drives' own errors.
    let controllers = drives
        .as_deref()
        .and_then(|d| lower_controllers(l, &raw.controllers, d));
    let solver = lower_solver(l, &raw.solver);
    let stop_time = l.positive(&raw.stop.time, Expect::TIME, "stop.time", false);
    let stop_distance = match &raw.stop.distance {
        Some(q) => l
            .positive(q, Expect::LENGTH, "stop.distance", false)
            .map(Some),
        None => Some(None),
    };
    let stop_speed = match &raw.stop.speed {
        Some(q) => l.positive(q, Expect::SPEED, "stop.speed", true).map(Some),
        None => Some(None),
    };
    let interval = l.opt_positive(
        &raw.output.interval,
        Expect::TIME,
        "output.interval",
        0.1,
        false,
    );
    let signals = raw.output.signals.as_ref().map(|list| {
        list.iter()
            .map(|s| Located {
                value: s.get().trim().to_string(),
                origin: l.origin(s.span()),
            })
            .collect()
    });
    let speeds: Option<Vec<f64>> = match &raw.output.speeds {
        None => Some(Vec::new()),
        Some(list) => l.each_of(list, "output.speeds", |l, q, k| {
            l.positive(q, Expect::SPEED, k, false)
        }),
    };
    let episode = l.opt_positive(
        &raw.output.slip_episode_threshold,
        Expect::SPEED,
        "output.slip_episode_threshold",
        0.5,
        false,
    );
    if let Some(t) = stop_time {
        // Every sample of a controller ends an integration segment.
        for c in controllers.iter().flatten() {
            let period = raw
                .controllers
                .get(c.name())
                .map(|r| r.sample_period.0.span());
            let field = format!("controllers.{}.sample_period", c.name());
            sample_count(l, &field, c.sample_period_s(), t, period);
        }
        if let Some(dt) = interval {
            let at = raw.output.interval.as_ref().map(|q| q.0.span());
            sample_count(l, "output.interval", dt, t, at);
        }
    }
    let checks = lower_checks(l, &raw.checks);
    Some(Scenario {
        checks: checks?,
        name: raw
            .scenario
            .name
            .clone()
            .unwrap_or_else(|| "unnamed".into()),
        description: raw.scenario.description.clone().unwrap_or_default(),
        constants: Constants { g: g? },
        train: train?,
        track: track?,
        rail: rail?,
        curving: curving?,
        contact: match contact {
            Some(c) => Some(c?),
            None => None,
        },
        curve: curve?,
        drives: drives?,
        supplies: supplies?,
        driver: driver?,
        controllers: controllers?,
        solver: solver?,
        stop: StopConditions {
            time_s: stop_time?,
            distance_m: stop_distance?,
            speed_mps: stop_speed?,
        },
        output: OutputSettings {
            interval_s: interval?,
            signals,
            speeds_mps: speeds?,
            slip_episode_threshold_mps: episode?,
        },
    })
}

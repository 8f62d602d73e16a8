//! Ready-made drive topologies, expanded into the ordinary network elements of a drive before
//! it is lowered (docs/models/mechanics.md, "Drive presets"). A preset is one axle: its nodes,
//! springs, wheels and motor, and, where it has a wheelset mass, that mass on K_px to a bogie
//! mass of the drive or to the body. Every element is named `<preset name>_<element>`, so a
//! drive can hold several axles and the user can add elements that join them (a bogie frame and
//! its traction rod); every parameter has a default from the paper it comes from, and a given
//! parameter replaces it.

use std::collections::BTreeMap;
use std::ops::Range;

use super::raw::{
    RawDrive, RawLink, RawMass, RawMotor, RawNode, RawNumber, RawPreset, RawSpring, RawWheel, SStr,
    Sp, Q,
};

/// A preset: its type name, what it is, and its parameters with their defaults.
pub struct PresetKind {
    pub name: &'static str,
    pub what: &'static str,
    pub parameters: &'static [(&'static str, &'static str)],
    build: fn(&mut Builder),
}

/// Seed 000's drive (Müller): rotor with the gear wheel, gear coupling, hollow shaft in two
/// parts, wheel coupling, wheel 1, axle, wheel 2; the values of the SD1 benchmark, whose
/// inertias are reflected to the wheel's speed (the motor acts through the gear ratio).
const SEED000: &[(&str, &str)] = &[
    ("rotor_inertia", "240 kg*m^2"),
    ("hollow_shaft_part_inertia", "40 kg*m^2"),
    ("wheel_inertia", "110 kg*m^2"),
    ("gear_ratio", "3.65"),
    ("gear_coupling_stiffness", "5.0e6 N*m/rad"),
    ("gear_coupling_damping", "2.0e3 N*m*s/rad"),
    ("hollow_shaft_stiffness", "2.0e7 N*m/rad"),
    ("hollow_shaft_damping", "5.0e2 N*m*s/rad"),
    ("wheel_coupling_stiffness", "5.0e6 N*m/rad"),
    ("wheel_coupling_damping", "2.0e3 N*m*s/rad"),
    ("axle_stiffness", "8.0e6 N*m/rad"),
    ("axle_damping", "2.0e2 N*m*s/rad"),
    ("wheel_radius", "0.625 m"),
    ("wheel_load", "105 kN"),
];

/// Seed 002's frame-suspended drive with the six-bar double hollow-shaft coupling K_beta and
/// the wheelset on K_px (scenarios/wu_drive.toml, whose header says which values are assumed
/// and which calibrated).
const SEED002: &[(&str, &str)] = &[
    ("rotor_inertia", "27 kg*m^2"),
    ("gear_ratio", "5.7"),
    ("mesh_stiffness", "1.6e8 N*m/rad"),
    ("mesh_damping", "500 N*m*s/rad"),
    ("gearwheel_inertia", "52 kg*m^2"),
    ("k_beta", "5 MN*m/rad"),
    ("k_beta_damping", "2 kN*m*s/rad"),
    ("wheel1_inertia", "312 kg*m^2"),
    ("wheel2_inertia", "300 kg*m^2"),
    ("axle_stiffness", "25 MN*m/rad"),
    ("axle_damping", "300 N*m*s/rad"),
    ("wheelset_mass", "5.2 t"),
    ("k_px", "74.8 MN/m"),
    ("k_px_damping", "30 kN*s/m"),
    ("wheel_radius", "0.625 m"),
    ("wheel_load", "147.15 kN"),
];

/// Seed 001's EU11 drive: rotor, gear mesh (Table 1 ratio), gear wheel with the hollow shaft,
/// the six-link swing-out coupling K_yS (Table 2), wheel 1, axle, wheel 2; with the coupling's
/// unbalanced force F_R (seed-001 eq. 3, a share of the static wheel load, 0 to switch it off).
/// The inertias and the mesh and axle stiffness are assumed (scenarios/eu11_straight.toml).
const EU11: &[(&str, &str)] = &[
    ("rotor_inertia", "25 kg*m^2"),
    ("gear_ratio", "3.65"),
    ("mesh_stiffness", "5e7 N*m/rad"),
    ("mesh_damping", "5e3 N*m*s/rad"),
    ("gear_inertia", "100 kg*m^2"),
    ("coupling_stiffness", "28932 kN*m/rad"),
    ("coupling_damping", "3e3 N*m*s/rad"),
    ("wheel_inertia", "90 kg*m^2"),
    ("axle_stiffness", "8.4e6 N*m/rad"),
    ("axle_damping", "3e2 N*m*s/rad"),
    ("unbalance", "0.5 %"),
    ("wheel_radius", "0.55 m"),
    ("wheel_load", "100552 N"),
];

/// A nose-suspended (axle-hung) drive: the motor rests on the axle, its pinion meshes with the
/// gear wheel on the axle (no elastic coupling); typical freight values, all assumed.
const NOSE: &[(&str, &str)] = &[
    ("rotor_inertia", "15 kg*m^2"),
    ("gear_ratio", "4.4"),
    ("mesh_stiffness", "2e8 N*m/rad"),
    ("mesh_damping", "1e3 N*m*s/rad"),
    ("wheel_inertia", "160 kg*m^2"),
    ("axle_stiffness", "10 MN*m/rad"),
    ("axle_damping", "300 N*m*s/rad"),
    ("wheel_radius", "0.625 m"),
    ("wheel_load", "115 kN"),
];

pub const PRESETS: [PresetKind; 4] = [
    PresetKind {
        name: "seed000",
        what: "seed 000 hollow-shaft drive (SD1 values)",
        parameters: SEED000,
        build: build_seed000,
    },
    PresetKind {
        name: "seed002",
        what: "seed 002 frame-suspended drive with K_beta and the wheelset on K_px",
        parameters: SEED002,
        build: build_seed002,
    },
    PresetKind {
        name: "eu11",
        what: "seed 001 EU11 hollow shaft with swing-out coupling and unbalance F_R",
        parameters: EU11,
        build: build_eu11,
    },
    PresetKind {
        name: "nose_suspended",
        what: "axle-hung motor on the wheelset",
        parameters: NOSE,
        build: build_nose,
    },
];

/// An error of a preset: where, what, and a help.
pub struct PresetError {
    pub span: Range<usize>,
    pub message: String,
    pub help: Option<String>,
}

/// Builds a preset's elements into a drive.
struct Builder<'a> {
    prefix: String,
    span: Range<usize>,
    values: BTreeMap<&'static str, Q>,
    preset: &'a RawPreset,
    out: &'a mut RawDrive,
}

impl Builder<'_> {
    fn text(&self, s: &str) -> SStr {
        Sp(toml::Spanned::new(self.span.clone(), s.to_string()))
    }
    fn name(&self, s: &str) -> SStr {
        self.text(&format!("{}_{s}", self.prefix))
    }
    fn q(&self, p: &str) -> Q {
        self.values
            .get(p)
            .cloned()
            .unwrap_or_else(|| panic!("preset parameter `{p}` in its table"))
    }
    fn node(&mut self, name: &str, inertia: Q) {
        let n = RawNode {
            name: self.name(name),
            inertia,
        };
        self.out.nodes.push(n);
    }
    fn spring(&mut self, name: &str, from: &str, to: &str, k: &str, c: &str, ratio: Option<Q>) {
        let s = RawSpring {
            name: self.name(name),
            from: self.name(from),
            to: self.name(to),
            stiffness: Some(self.q(k)),
            damping: Some(self.q(c)),
            ratio,
            backlash: None,
            curve: None,
        };
        self.out.springs.push(s);
    }
    /// The two wheels on nodes `a` and `b`, on the wheelset mass if there is one.
    fn wheels(&mut self, a: &str, b: &str, mass: bool) {
        for (k, node, side) in [("wheel_left", a, "left"), ("wheel_right", b, "right")] {
            let w = RawWheel {
                name: self.name(k),
                node: self.name(node),
                radius: self.q("wheel_radius"),
                load: self.q("wheel_load"),
                offset: self.preset.offset.clone(),
                leading: self.preset.leading,
                side: Some(self.text(side)),
                mass: mass.then(|| self.name("wheelset")),
                unbalance: self.values.get("unbalance").cloned(),
            };
            self.out.wheels.push(w);
        }
    }
    fn motor(&mut self, node: &str, ratio: Option<Q>) {
        let m = RawMotor {
            name: self.name("motor"),
            node: self.name(node),
            ratio,
            torque: self.preset.torque.clone(),
            kind: self.preset.motor_type.clone(),
        };
        self.out.motors.push(m);
    }
    /// The wheelset mass on K_px to the preset's `bogie` (a mass of the drive) or the body.
    fn wheelset(&mut self) {
        let m = RawMass {
            name: self.name("wheelset"),
            mass: self.q("wheelset_mass"),
            bogie: self.preset.bogie.clone(),
        };
        self.out.masses.push(m);
        let l = RawLink {
            name: self.name("k_px"),
            from: self.name("wheelset"),
            to: self
                .preset
                .bogie
                .clone()
                .unwrap_or_else(|| self.text("body")),
            stiffness: self.q("k_px"),
            damping: Some(self.q("k_px_damping")),
            height: Some(self.q("wheel_radius")),
        };
        self.out.links.push(l);
    }
}

impl Builder<'_> {
    /// The pinion on the rotor meshing with `to` through the gear ratio (mesh stiffness and
    /// damping at the driven side).
    fn gear_mesh(&mut self, name: &str, to: &str) {
        let ratio = Some(self.q("gear_ratio"));
        self.spring(name, "rotor", to, "mesh_stiffness", "mesh_damping", ratio);
    }

    /// What every preset ends with: the axle between its two wheels, the wheelset mass where it
    /// has one, the wheels, and the motor on the rotor.
    fn axle_and_motor(&mut self, wheelset: bool, motor_ratio: Option<Q>) {
        self.spring(
            "axle",
            "wheel1",
            "wheel2",
            "axle_stiffness",
            "axle_damping",
            None,
        );
        if wheelset {
            self.wheelset();
        }
        self.wheels("wheel1", "wheel2", wheelset);
        self.motor("rotor", motor_ratio);
    }
}

fn build_seed000(b: &mut Builder) {
    b.node("rotor", b.q("rotor_inertia"));
    b.node("shaft1", b.q("hollow_shaft_part_inertia"));
    b.node("shaft2", b.q("hollow_shaft_part_inertia"));
    b.node("wheel1", b.q("wheel_inertia"));
    b.node("wheel2", b.q("wheel_inertia"));
    b.spring(
        "gear_coupling",
        "rotor",
        "shaft1",
        "gear_coupling_stiffness",
        "gear_coupling_damping",
        None,
    );
    b.spring(
        "hollow_shaft",
        "shaft1",
        "shaft2",
        "hollow_shaft_stiffness",
        "hollow_shaft_damping",
        None,
    );
    b.spring(
        "wheel_coupling",
        "shaft2",
        "wheel1",
        "wheel_coupling_stiffness",
        "wheel_coupling_damping",
        None,
    );
    b.axle_and_motor(false, Some(b.q("gear_ratio")));
}

fn build_seed002(b: &mut Builder) {
    b.node("rotor", b.q("rotor_inertia"));
    b.node("gearwheel", b.q("gearwheel_inertia"));
    // Wheel 1 carries the inner hollow shaft's other half.
    b.node("wheel1", b.q("wheel1_inertia"));
    b.node("wheel2", b.q("wheel2_inertia"));
    b.gear_mesh("gear_mesh", "gearwheel");
    b.spring(
        "k_beta",
        "gearwheel",
        "wheel1",
        "k_beta",
        "k_beta_damping",
        None,
    );
    b.axle_and_motor(true, None);
}

fn build_eu11(b: &mut Builder) {
    b.node("rotor", b.q("rotor_inertia"));
    b.node("gear", b.q("gear_inertia"));
    b.node("wheel1", b.q("wheel_inertia"));
    b.node("wheel2", b.q("wheel_inertia"));
    b.gear_mesh("mesh", "gear");
    b.spring(
        "coupling",
        "gear",
        "wheel1",
        "coupling_stiffness",
        "coupling_damping",
        None,
    );
    b.axle_and_motor(false, None);
}

fn build_nose(b: &mut Builder) {
    b.node("rotor", b.q("rotor_inertia"));
    b.node("wheel1", b.q("wheel_inertia"));
    b.node("wheel2", b.q("wheel_inertia"));
    b.gear_mesh("gear_mesh", "wheel1");
    b.axle_and_motor(false, None);
}

/// Expands the drive's presets into its element lists (the presets' elements first, then the
/// drive's own).
pub fn expand(d: &RawDrive) -> Result<RawDrive, Vec<PresetError>> {
    if d.presets.is_empty() {
        return Ok(d.clone());
    }
    let mut out = RawDrive {
        nodes: Vec::new(),
        springs: Vec::new(),
        masses: Vec::new(),
        links: Vec::new(),
        wheels: Vec::new(),
        motors: Vec::new(),
        presets: Vec::new(),
        ..d.clone()
    };
    let mut errors = Vec::new();
    for p in &d.presets {
        let kind = p.kind.get().trim();
        let Some(k) = PRESETS.iter().find(|k| k.name == kind) else {
            errors.push(PresetError {
                span: p.kind.span(),
                message: format!("no drive preset `{kind}`"),
                help: Some(format!(
                    "the presets are {}",
                    PRESETS
                        .iter()
                        .map(|k| format!("`{}` ({})", k.name, k.what))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            });
            continue;
        };
        let span = p.name.span();
        let mut values: BTreeMap<&'static str, Q> = BTreeMap::new();
        for (name, default) in k.parameters {
            values.insert(
                name,
                Q(Sp(toml::Spanned::new(
                    span.clone(),
                    RawNumber::Text(default.to_string()),
                ))),
            );
        }
        for (key, q) in &p.parameters {
            match k.parameters.iter().find(|(n, _)| *n == key.as_str()) {
                Some((n, _)) => {
                    values.insert(n, q.clone());
                }
                None => {
                    let names = k.parameters.iter().map(|(n, _)| *n);
                    errors.push(PresetError {
                        span: q.0.span(),
                        message: format!("preset `{kind}` has no parameter `{key}`"),
                        help: Some(
                            crate::text::nearest(key, names.clone(), 3)
                                .map(|s| format!("did you mean `{s}`?"))
                                .unwrap_or_else(|| {
                                    format!(
                                        "its parameters are {}",
                                        names.collect::<Vec<_>>().join(", ")
                                    )
                                }),
                        ),
                    });
                }
            }
        }
        if p.bogie.is_some() && !k.parameters.iter().any(|(n, _)| *n == "k_px") {
            errors.push(PresetError {
                span: p.bogie.as_ref().map_or(span.clone(), |b| b.span()),
                message: format!("preset `{kind}` has no wheelset mass to stand under a bogie"),
                help: None,
            });
        }
        let mut b = Builder {
            prefix: p.name.get().trim().to_string(),
            span,
            values,
            preset: p,
            out: &mut out,
        };
        (k.build)(&mut b);
    }
    out.nodes.extend(d.nodes.iter().cloned());
    out.springs.extend(d.springs.iter().cloned());
    out.masses.extend(d.masses.iter().cloned());
    out.links.extend(d.links.iter().cloned());
    out.wheels.extend(d.wheels.iter().cloned());
    out.motors.extend(d.motors.iter().cloned());
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(errors)
    }
}

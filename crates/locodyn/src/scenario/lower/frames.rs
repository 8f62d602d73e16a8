//! Lowering of a drive's translational masses and links, and the geometry of the load
//! transfer of a vehicle's wheels (docs/models/mechanics.md, "Masses, links and load transfer").

use std::collections::BTreeMap;

use super::Lower;
use crate::mechanics::{End, Link, LoadTransfer, Mass};
use crate::scenario::model::DriveSpec;
use crate::scenario::raw::{RawDrive, SStr};
use crate::text::nearest;
use crate::train::Vehicle;
use crate::units::{Dim, Expect};

const DAMPING: Expect = Expect {
    dim: Dim::FORCE_PER_SPEED,
    si_unit: "N*s/m",
    what: "damping",
};

/// A drive's masses, links and each mass's bogie.
pub(super) struct Frames {
    pub masses: Vec<Mass>,
    pub links: Vec<Link>,
    pub bogies: Vec<Option<usize>>,
}

/// The index of the mass `s` names in drive `dname`, with an error where there is none.
pub(super) fn mass_index(
    l: &mut Lower,
    dname: &str,
    d: &RawDrive,
    s: &SStr,
    field: &str,
) -> Option<usize> {
    let name = s.get().trim();
    let found = d.masses.iter().position(|m| m.name.get().trim() == name);
    if found.is_none() {
        let help = nearest(name, d.masses.iter().map(|m| m.name.get().as_str()), 2)
            .map(|s| format!("did you mean `{s}`?"))
            .or_else(|| Some("masses are declared as `masses = [{ name, mass }]`".into()));
        l.err(
            s.span(),
            format!("`{field}`: no mass `{name}` in drive `{dname}`"),
            help,
        );
    }
    found
}

/// Lowers `masses` and `links` of drive `dname`; `unique` checks a name against every other
/// name of the scenario's drives.
pub(super) fn lower_frames(
    l: &mut Lower,
    dname: &str,
    d: &RawDrive,
    unique: &mut dyn FnMut(&mut Lower, &SStr) -> bool,
) -> Option<Frames> {
    let f = |k: &str| format!("drives.{dname}.{k}");
    let mut ok = true;
    let mut masses = Vec::new();
    for (i, m) in d.masses.iter().enumerate() {
        ok &= unique(l, &m.name);
        match l.positive(
            &m.mass,
            Expect::MASS,
            &f(&format!("masses[{i}].mass")),
            false,
        ) {
            Some(mass_kg) => masses.push(Mass {
                name: m.name.get().trim().to_string(),
                mass_kg,
            }),
            None => ok = false,
        }
    }
    let mut bogies = Vec::new();
    for (i, m) in d.masses.iter().enumerate() {
        let b = match &m.bogie {
            None => Some(None),
            Some(s) => match mass_index(l, dname, d, s, &f(&format!("masses[{i}].bogie"))) {
                Some(b) if b == i => {
                    l.err(
                        s.span(),
                        format!(
                            "`{}`: a mass cannot stand under itself",
                            f(&format!("masses[{i}].bogie"))
                        ),
                        None,
                    );
                    None
                }
                Some(b) if d.masses[b].bogie.is_some() => {
                    l.err(
                        s.span(),
                        format!(
                            "`{}`: `{}` stands under a bogie itself; a bogie rests on the body",
                            f(&format!("masses[{i}].bogie")),
                            d.masses[b].name.get().trim()
                        ),
                        None,
                    );
                    None
                }
                Some(b) => Some(Some(b)),
                None => None,
            },
        };
        match b {
            Some(b) => bogies.push(b),
            None => ok = false,
        }
    }
    let end = |l: &mut Lower, s: &SStr, field: &str| -> Option<End> {
        if s.get().trim() == "body" {
            Some(End::Body)
        } else {
            mass_index(l, dname, d, s, field).map(End::Mass)
        }
    };
    let mut links = Vec::new();
    for (i, k) in d.links.iter().enumerate() {
        let g = |q: &str| f(&format!("links[{i}].{q}"));
        ok &= unique(l, &k.name);
        let from = end(l, &k.from, &g("from"));
        let to = end(l, &k.to, &g("to"));
        let stiffness = l.positive(&k.stiffness, Expect::STIFFNESS, &g("stiffness"), false);
        let damping = l.opt_positive(&k.damping, DAMPING, &g("damping"), 0.0, true);
        let height = l.opt_positive(&k.height, Expect::LENGTH, &g("height"), 0.0, true);
        match (from, to, stiffness, damping, height) {
            (Some(a), Some(b), Some(_), Some(_), Some(_)) if a == b => {
                l.err(
                    k.to.span(),
                    format!("`{}`: a link joins two different ends", g("to")),
                    None,
                );
                ok = false;
            }
            (Some(from), Some(to), Some(stiffness_npm), Some(damping_nspm), Some(height_m)) => {
                links.push(Link {
                    name: k.name.get().trim().to_string(),
                    from,
                    to,
                    stiffness_npm,
                    damping_nspm,
                    height_m,
                })
            }
            _ => ok = false,
        }
    }
    ok.then_some(Frames {
        masses,
        links,
        bogies,
    })
}

/// A support of a vehicle body: a bogie, or a wheelset without one, at its mean position.
struct Support {
    drive: usize,
    /// The bogie mass, or the wheelset mass of a support without bogie.
    mass: usize,
    x_m: f64,
}

/// Mean position x (forward positive, from the vehicle's front) of each wheelset mass of a
/// drive, and its wheel count.
fn wheelsets(d: &DriveSpec) -> BTreeMap<usize, (f64, usize)> {
    let mut ws: BTreeMap<usize, (f64, usize)> = BTreeMap::new();
    for w in &d.wheels {
        if let Some(m) = w.mass {
            let e = ws.entry(m).or_insert((0.0, 0));
            e.0 -= w.offset_m;
            e.1 += 1;
        }
    }
    for e in ws.values_mut() {
        e.0 /= e.1 as f64;
    }
    ws
}

/// Σ (x − x̄)² and x̄ of positions.
fn spread(xs: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = xs.clone().count() as f64;
    let mean = xs.clone().sum::<f64>() / n;
    (xs.map(|x| (x - mean).powi(2)).sum(), mean)
}

/// Builds the load transfer of every drive on a vehicle that gives its heights. A vehicle with
/// load transfer needs every wheel of its drives on a wheelset mass, at least two supports
/// (bogies, or wheelsets without one) at different positions and two wheelsets per bogie;
/// and, in a train of several vehicles, couplers (a rigid train has no coupler forces).
pub(super) fn build_load_transfer(
    l: &mut Lower,
    raw: &BTreeMap<String, RawDrive>,
    drives: &mut [DriveSpec],
    vehicles: &[Vehicle],
    coupled: bool,
) -> bool {
    let mut ok = true;
    for (i, veh) in vehicles.iter().enumerate() {
        let on: Vec<usize> = (0..drives.len())
            .filter(|&k| drives[k].vehicle == i)
            .collect();
        let moved: f64 = on
            .iter()
            .flat_map(|&k| drives[k].masses.iter().map(|m| m.mass_kg))
            .sum();
        if let Some(k) = on
            .iter()
            .copied()
            .find(|&k| !drives[k].masses.is_empty())
            .filter(|_| moved >= veh.mass_kg)
        {
            l.err(
                raw[&drives[k].name].masses[0].name.span(),
                format!(
                    "the drives' masses on vehicle {} ({moved:.0} kg) must be less than its mass ({:.0} kg): they are part of it",
                    i + 1,
                    veh.mass_kg
                ),
                None,
            );
            ok = false;
        }
        let Some(h) = veh.heights else { continue };
        if on.is_empty() {
            continue;
        }
        let here = |k: usize| raw[&drives[k].name].wheels.first().map(|w| w.name.span());
        let Some(span) = on.iter().find_map(|&k| here(k)) else {
            continue;
        };
        let fail = |l: &mut Lower, span, msg: String| {
            l.err(span, msg, None);
            false
        };
        if vehicles.len() > 1 && !coupled {
            ok = fail(l, span, format!("vehicle {} has `load_transfer` but the train is one rigid mass, whose couplers carry no force; give [train] a `coupler`", i + 1));
            continue;
        }
        if veh.traction.is_some() {
            ok = fail(l, span, format!("vehicle {} has `load_transfer` and a `traction` characteristic; its load transfer needs all its tractive force through its drives' wheels", i + 1));
            continue;
        }
        let mut supports = Vec::new();
        let mut good = true;
        for &k in &on {
            let d = &drives[k];
            for (j, w) in d.wheels.iter().enumerate() {
                if w.mass.is_none() {
                    good = fail(l, raw[&d.name].wheels[j].name.span(), format!("vehicle {} has `load_transfer`: wheel `{}` needs the wheelset mass it belongs to (`mass = ...`)", i + 1, w.name));
                }
            }
            let ws = wheelsets(d);
            for m in ws.keys() {
                if let Some(b) = d.bogies[*m].filter(|b| ws.contains_key(b)) {
                    good = fail(l, raw[&d.name].masses[b].name.span(), format!("mass `{}` has wheels and wheelsets under it; a bogie has none of its own", d.masses[b].name));
                }
            }
            for (b, _) in d.masses.iter().enumerate() {
                let under: Vec<f64> = ws
                    .iter()
                    .filter(|(m, _)| d.bogies[**m] == Some(b))
                    .map(|(_, e)| e.0)
                    .collect();
                if under.is_empty() {
                    if ws.contains_key(&b) && d.bogies[b].is_none() {
                        supports.push(Support {
                            drive: k,
                            mass: b,
                            x_m: ws[&b].0,
                        });
                    }
                    continue;
                }
                let (s2, mean) = spread(under.iter().copied());
                if s2 <= 0.0 {
                    good = fail(l, raw[&d.name].masses[b].name.span(), format!("bogie `{}` needs two wheelsets at different positions (their wheels' `offset`) to carry its pitch moment", d.masses[b].name));
                }
                supports.push(Support {
                    drive: k,
                    mass: b,
                    x_m: mean,
                });
            }
        }
        let (s2, mean) = spread(supports.iter().map(|s| s.x_m));
        if good && (supports.len() < 2 || s2 <= 0.0) {
            good = fail(l, span, format!("vehicle {} has `load_transfer` but its body rests on fewer than two supports (bogies, or wheelsets without one) at different positions", i + 1));
        }
        if !good {
            ok = false;
            continue;
        }
        for &k in &on {
            let ws = wheelsets(&drives[k]);
            let d = &drives[k];
            let mut body = Vec::new();
            let mut bogie = Vec::new();
            for w in &d.wheels {
                let m = w.mass.expect("checked above");
                let (x_ws, wheels) = ws[&m];
                let share = 1.0 / wheels as f64;
                match d.bogies[m] {
                    Some(b) => {
                        let under: Vec<f64> = ws
                            .iter()
                            .filter(|(q, _)| d.bogies[**q] == Some(b))
                            .map(|(_, e)| e.0)
                            .collect();
                        let (sb, xb) = spread(under.iter().copied());
                        let s = supports
                            .iter()
                            .find(|s| s.drive == k && s.mass == b)
                            .expect("every bogie is a support");
                        body.push((s.x_m - mean) / s2 * share / under.len() as f64);
                        bogie.push(LoadTransfer::bogie_links(
                            &d.links,
                            b,
                            (x_ws - xb) / sb * share,
                        ));
                    }
                    None => {
                        body.push((x_ws - mean) / s2 * share);
                        bogie.push(Vec::new());
                    }
                }
            }
            drives[k].transfer = Some(LoadTransfer {
                cg_height_m: h.cg_m,
                coupler_height_m: h.couplers_m,
                body_per_moment: body,
                body_links: LoadTransfer::body_links(&d.links, h.cg_m),
                bogie_links: bogie,
            });
        }
    }
    ok
}

//! Lowering of `[curving]`: the effects of seed 000 §4.1 with their tables, checked against the
//! drives' axles and wheels (docs/models/curving.md).

use std::collections::BTreeMap;
use std::ops::Range;

use super::Lower;
use crate::curving::{AxleTable, Curving, RadiusDifference, RollingRadii, SecondAxis};
use crate::scenario::model::DriveSpec;
use crate::scenario::raw::{RawAxleTable, RawCurving, RawDrive, Sp};
use crate::units::{parse_unit, Expect};
use crate::vertical::RailSide;

/// The SI values of a list of quantities (of either sign), not empty.
fn list(
    l: &mut Lower,
    raw: &Sp<Vec<crate::scenario::raw::Q>>,
    expect: Expect,
    field: &str,
) -> Option<Vec<f64>> {
    let out = l.each_of(raw.get(), field, |l, q, k| l.q(q, expect, k))?;
    if out.is_empty() {
        l.err(raw.span(), format!("`{field}` is empty"), None);
        return None;
    }
    Some(out)
}

/// A per-axle table; `expect` is the dimension of its values.
fn table(
    l: &mut Lower,
    raw: &RawAxleTable,
    field: &str,
    expect: Expect,
    axles: usize,
    at: Range<usize>,
) -> Option<AxleTable> {
    if let Some(p) = &raw.preset {
        let others = raw.radii.is_some()
            || raw.traction_forces.is_some()
            || raw.speeds.is_some()
            || raw.lateral_accelerations.is_some()
            || raw.unit.is_some()
            || !raw.axles.is_empty();
        if others {
            l.err(
                p.span(),
                format!("`{field}`: a `preset` stands alone; give either it or the table"),
                None,
            );
            return None;
        }
        if expect != Expect::LENGTH {
            l.err(p.span(), format!("`{field}` has no presets"), None);
            return None;
        }
        let t = l.choice(p, &format!("{field}.preset"), &[("seed000_fig6", ())]);
        return t.map(|()| AxleTable::seed000_fig6());
    }
    let opt =
        |l: &mut Lower, v: &Option<Sp<Vec<crate::scenario::raw::Q>>>, e: Expect, k: &str| match v {
            None => Some(None),
            Some(v) => list(l, v, e, &format!("{field}.{k}")).map(Some),
        };
    let radii = opt(l, &raw.radii, Expect::LENGTH, "radii");
    let forces = opt(l, &raw.traction_forces, Expect::FORCE, "traction_forces");
    let speeds = opt(l, &raw.speeds, Expect::SPEED, "speeds");
    let accels = opt(
        l,
        &raw.lateral_accelerations,
        Expect::ACCELERATION,
        "lateral_accelerations",
    );
    let (second_axis, seconds) = match (speeds?, accels?) {
        (Some(_), Some(_)) => {
            l.err(
                at.clone(),
                format!("`{field}`: give `speeds` or `lateral_accelerations`, not both"),
                None,
            );
            return None;
        }
        (Some(v), None) => (SecondAxis::Speed, v),
        (None, Some(a)) => (SecondAxis::LateralAcceleration, a),
        (None, None) => (SecondAxis::Speed, vec![0.0]),
    };
    let scale = match &raw.unit {
        None => {
            l.err(
                at.clone(),
                format!(
                    "`{field}` needs the `unit` of its values, e.g. unit = \"{}\"",
                    if expect == Expect::LENGTH {
                        "mm"
                    } else {
                        "mrad"
                    }
                ),
                None,
            );
            return None;
        }
        Some(u) => match parse_unit(u.get().trim()) {
            Ok((scale, dim)) if dim == expect.dim => scale,
            Ok(_) | Err(_) => {
                l.err(
                    u.span(),
                    format!(
                        "`{field}.unit`: \"{}\" is not a unit of {} ({})",
                        u.get().trim(),
                        expect.what,
                        expect.si_unit
                    ),
                    None,
                );
                return None;
            }
        },
    };
    let mut values: Vec<Option<Vec<f64>>> = vec![None; axles];
    let mut ok = true;
    for (key, v) in &raw.axles {
        match key.trim().parse::<usize>() {
            Ok(a) if a >= 1 && a <= axles => {
                values[a - 1] = Some(v.get().iter().map(|x| x * scale).collect());
            }
            _ => {
                l.err(
                    v.span(),
                    format!("`{field}.axles.{key}`: axles are numbered 1 to {axles} in this scenario (as in the signals axle1_...)"),
                    None,
                );
                ok = false;
            }
        }
    }
    if let Some(missing) = values.iter().position(|v| v.is_none()) {
        l.err(
            at.clone(),
            format!(
                "`{field}` has no values for axle {} (the scenario has {axles} axles)",
                missing + 1
            ),
            Some("give every axle a row; zeros for a wheelset that runs centred".into()),
        );
        ok = false;
    }
    if !ok {
        return None;
    }
    match AxleTable::new(
        &radii?.unwrap_or_default(),
        forces?.unwrap_or_else(|| vec![0.0]),
        second_axis,
        seconds,
        values,
    ) {
        Ok(t) => Some(t),
        Err(e) => {
            l.err(at, format!("`{field}`: {e}"), None);
            None
        }
    }
}

pub(super) fn lower_curving(
    l: &mut Lower,
    raw: &RawCurving,
    drives: Option<&[DriveSpec]>,
    expanded: &BTreeMap<String, RawDrive>,
) -> Option<Curving> {
    let drives = drives?;
    let axles = drives
        .iter()
        .flat_map(|d| d.wheels.iter().map(|w| w.axle + 1))
        .max()
        .unwrap_or(0);
    let e0 = l.opt_positive(
        &raw.contact_half_distance,
        Expect::LENGTH,
        "curving.contact_half_distance",
        0.75,
        false,
    );
    let lag = l.opt_positive(
        &raw.traction_force_lag,
        Expect::TIME,
        "curving.traction_force_lag",
        0.5,
        false,
    );
    let rolling_radii = match &raw.rolling_radii {
        Some(r) if r.enabled != Some(false) => {
            let f = "curving.rolling_radii";
            let at = r
                .lateral_displacement
                .preset
                .as_ref()
                .map(|p| p.span())
                .or_else(|| r.lateral_displacement.unit.as_ref().map(|u| u.span()))
                .unwrap_or(0..0);
            let t = table(
                l,
                &r.lateral_displacement,
                &format!("{f}.lateral_displacement"),
                Expect::LENGTH,
                axles,
                at.clone(),
            );
            let difference = match (&r.conicity, &r.radius_difference) {
                (Some(q), None) => l
                    .positive(q, Expect::RATIO, &format!("{f}.conicity"), true)
                    .map(RadiusDifference::Conicity),
                (None, Some(d)) => {
                    let u = list(
                        l,
                        &d.displacements,
                        Expect::LENGTH,
                        &format!("{f}.radius_difference.displacements"),
                    );
                    let dr = list(
                        l,
                        &d.differences,
                        Expect::LENGTH,
                        &format!("{f}.radius_difference.differences"),
                    );
                    match (u, dr) {
                        (Some(u), Some(dr))
                            if u.len() == dr.len() && u.windows(2).all(|w| w[1] > w[0]) =>
                        {
                            Some(RadiusDifference::Table(u.into_iter().zip(dr).collect()))
                        }
                        (Some(_), Some(_)) => {
                            l.err(d.displacements.span(), format!("`{f}.radius_difference`: as many differences as displacements, the displacements increasing"), None);
                            None
                        }
                        _ => None,
                    }
                }
                _ => {
                    l.err(
                        at,
                        format!("`{f}`: give `conicity` or `radius_difference = {{ displacements, differences }}` (exactly one)"),
                        None,
                    );
                    None
                }
            };
            Some(Some(RollingRadii {
                displacement: t?,
                difference: difference?,
            }))
        }
        _ => Some(None),
    };
    let misalignment = match &raw.lateral_creep {
        Some(c) if c.enabled != Some(false) => {
            let at = c
                .misalignment
                .unit
                .as_ref()
                .map(|u| u.span())
                .unwrap_or(0..0);
            table(
                l,
                &c.misalignment,
                "curving.lateral_creep.misalignment",
                Expect::ANGLE,
                axles,
                at,
            )
            .map(Some)
        }
        _ => Some(None),
    };
    let curving = Curving {
        contact_half_distance_m: e0?,
        wheel_speed_difference: raw.wheel_speed_difference != Some(false),
        rolling_radii: rolling_radii?,
        misalignment: misalignment?,
        traction_force_lag_s: lag?,
    };
    if curving.needs_sides() {
        let mut ok = true;
        for d in drives {
            for (k, w) in d.wheels.iter().enumerate() {
                if w.side == RailSide::Centre {
                    let span = expanded
                        .get(&d.name)
                        .and_then(|r| r.wheels.get(k))
                        .map_or(0..0, |rw| {
                            rw.side.as_ref().map_or(rw.name.span(), |s| s.span())
                        });
                    l.err(
                        span,
                        format!("wheel `{}` of drive `{}` stands for both rails (side = \"centre\"), but the wheel speed difference and the rolling radii of [curving] tell inner and outer wheel apart", w.name, d.name),
                        Some("give each wheel side = \"left\" or \"right\" (one contact per rail), or switch the effects off: wheel_speed_difference = false, rolling_radii.enabled = false".into()),
                    );
                    ok = false;
                }
            }
        }
        if !ok {
            return None;
        }
    }
    Some(curving)
}

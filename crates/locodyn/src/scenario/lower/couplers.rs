//! Lowering of [couplers] and of the per-position changes of [train].

use std::collections::BTreeMap;

use super::Lower;
use crate::coupler::{Coupler, GearCurve};
use crate::scenario::raw::{RawAt, RawCoupler, Sp, Q};
use crate::units::{Dim, Expect};

const DAMPING: Expect = Expect {
    dim: Dim::FORCE_PER_SPEED,
    si_unit: "N*s/m",
    what: "damping",
};

pub(in crate::scenario) fn lower_couplers(
    l: &mut Lower,
    raw: &BTreeMap<String, RawCoupler>,
) -> Option<BTreeMap<String, Coupler>> {
    let mut out = BTreeMap::new();
    let mut ok = true;
    for (name, c) in raw {
        let before = l.errors.len();
        match lower_coupler(l, name, c) {
            Some(k) if l.errors.len() == before => {
                out.insert(name.clone(), k);
            }
            _ => ok = false,
        }
    }
    ok.then_some(out)
}

fn curve(l: &mut Lower, pts: &Sp<Vec<[Q; 2]>>, field: &str) -> Option<GearCurve> {
    let mut points = Vec::new();
    for (i, [x, f]) in pts.get().iter().enumerate() {
        let x = l.q(x, Expect::LENGTH, &format!("{field}[{i}][0]"));
        let f = l.q(f, Expect::FORCE, &format!("{field}[{i}][1]"));
        points.push((x?, f?));
    }
    let rising = points.windows(2).all(|w| w[1].0 > w[0].0);
    if points.len() < 2 || !rising || points[0].0 != 0.0 {
        l.err(
            pts.span(),
            format!("`{field}` needs at least two points [stroke, force] with strokes rising from 0"),
            Some("the strokes are counted from the end of the slack, e.g. [[\"0 mm\", \"0 kN\"], [\"80 mm\", \"2 MN\"]]".into()),
        );
        return None;
    }
    Some(GearCurve { points })
}

fn lower_coupler(l: &mut Lower, name: &str, c: &RawCoupler) -> Option<Coupler> {
    let f = |k: &str| format!("couplers.{name}.{k}");
    let mut k = match (&c.preset, &c.stiffness) {
        (Some(p), None) => {
            let options: Vec<(&'static str, usize)> = Coupler::PRESETS
                .iter()
                .enumerate()
                .map(|(i, n)| (*n, i))
                .collect();
            let i = l.choice(p, &f("preset"), &options)?;
            Coupler::preset(Coupler::PRESETS[i]).expect("listed preset")
        }
        (None, Some(s)) => Coupler::linear(
            l.positive(s, Expect::STIFFNESS, &f("stiffness"), false)?,
            0.0,
        ),
        (Some(p), Some(_)) => {
            l.err(
                p.span(),
                format!(
                    "`{}` and `{}` exclude each other",
                    f("preset"),
                    f("stiffness")
                ),
                None,
            );
            return None;
        }
        (None, None) => match (&c.loading, &c.unloading) {
            (Some(a), Some(b)) => {
                let loading = curve(l, a, &f("loading"))?;
                let unloading = curve(l, b, &f("unloading"))?;
                let travel = loading.points.last().expect("two points").0;
                Coupler {
                    slack_m: 0.0,
                    travel_m: travel,
                    locked_stiffness_npm: {
                        let p = &loading.points;
                        let (a, b) = (p[p.len() - 2], p[p.len() - 1]);
                        (b.1 - a.1) / (b.0 - a.0)
                    },
                    loading,
                    unloading,
                    damping_nspm: 0.0,
                    switch_speed_mps: 0.01,
                }
            }
            _ => {
                l.err(
                    0..0,
                    format!(
                        "coupler `{name}`: give a `preset`, a linear `stiffness`, or both `loading` and `unloading` curves"
                    ),
                    Some(format!("presets: {}", Coupler::PRESETS.join(", "))),
                );
                return None;
            }
        },
    };
    if c.preset.is_some() || c.stiffness.is_some() {
        if let Some(a) = &c.loading {
            k.loading = curve(l, a, &f("loading"))?;
        }
        if let Some(b) = &c.unloading {
            k.unloading = curve(l, b, &f("unloading"))?;
        }
    }
    k.slack_m = l.opt_positive(&c.slack, Expect::LENGTH, &f("slack"), k.slack_m, true)?;
    k.travel_m = l.opt_positive(&c.travel, Expect::LENGTH, &f("travel"), k.travel_m, false)?;
    k.locked_stiffness_npm = l.opt_positive(
        &c.locked_stiffness,
        Expect::STIFFNESS,
        &f("locked_stiffness"),
        k.locked_stiffness_npm,
        true,
    )?;
    k.damping_nspm = l.opt_positive(&c.damping, DAMPING, &f("damping"), k.damping_nspm, true)?;
    k.switch_speed_mps = l.opt_positive(
        &c.switch_speed,
        Expect::SPEED,
        &f("switch_speed"),
        k.switch_speed_mps,
        false,
    )?;
    Some(k)
}

/// The 0-based positions of `at` ("17", 17 or "3-5", counted from 1), checked against `count`.
pub(in crate::scenario) fn positions(
    l: &mut Lower,
    at: &Sp<RawAt>,
    count: usize,
    what: &str,
) -> Option<std::ops::RangeInclusive<usize>> {
    let parse = |s: &str| s.trim().parse::<usize>().ok();
    let range = match at.get() {
        RawAt::Number(n) => usize::try_from(*n).ok().map(|n| n..=n),
        RawAt::Text(t) => match t.split_once('-') {
            Some((a, b)) => parse(a).zip(parse(b)).map(|(a, b)| a..=b),
            None => parse(t).map(|n| n..=n),
        },
    };
    match range {
        Some(r) if *r.start() >= 1 && r.start() <= r.end() && *r.end() <= count => {
            Some(r.start() - 1..=r.end() - 1)
        }
        _ => {
            l.err(
                at.span(),
                format!("train.positions: `at` must be a {what} position from 1 to {count}, or a range like \"3-5\""),
                None,
            );
            None
        }
    }
}

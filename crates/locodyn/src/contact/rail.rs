//! The rail condition in space and time: a factor on the nominal friction of every contact law.
//!
//! A scenario gives the nominal friction level μ0 of the line and then time windows and zones
//! along the line that set another level (an absolute μ0, a scale, or a named condition), each
//! with ramps and, optionally, for some axles only (seed 000 waters its first axle); per-axle
//! effects follow seed 000 §4: the cleaning effect of the axles ahead, which gives the trailing
//! axles better adhesion than the first (ratio 1.22 on straight track); in curves the running
//! lines of a bogie's wheelsets differ, so the first bogie's trailing axles lose it (ratio 1.0)
//! while the axles behind the first bogie still run on cleaned rail; and flange lubrication of
//! the leading axle when the radius falls below a threshold (ratio 0.7 below 3000 m), on the
//! whole wheelset as in seed 000's run or on its outer wheel only.
//!
//! factor(t, x, axle) = w(t) · z(x) · c(axle, κ) · l(axle, κ), where w and z are 1 outside the
//! windows and zones (and for the axles they leave out) and ramp linearly to and from their
//! level; the contact laws multiply their μ0 (Polach, tabulated curves) or μ(V) (empirical
//! laws) by it.

use crate::real::{Cmp, Real};

/// A named rail condition and its friction relative to dry rail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NamedCondition {
    pub name: &'static str,
    pub factor: f64,
    pub source: &'static str,
}

/// The named conditions (the factor multiplies the nominal μ0, taken as dry rail).
pub const CONDITIONS: [NamedCondition; 5] = [
    NamedCondition {
        name: "dry",
        factor: 1.0,
        source: "reference",
    },
    NamedCondition {
        name: "wet",
        factor: 0.30 / 0.55,
        source: "Polach 2005 wet/dry mu0 (reference §1.3)",
    },
    NamedCondition {
        name: "watered",
        factor: 0.30 / 0.55,
        source: "as wet (seed 000 waters the rail)",
    },
    NamedCondition {
        name: "leaves",
        factor: 0.10 / 0.55,
        source: "typical mu = 0.1 on leaf layers, assumed",
    },
    NamedCondition {
        name: "lubricated",
        factor: 0.10 / 0.55,
        source: "typical mu = 0.1 with lubricant on the head, assumed",
    },
];

/// A stretch of time or track with another friction level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stretch {
    pub from: f64,
    pub to: f64,
    /// Length of the linear ramps at both ends (after `from` and after `to`).
    pub ramp: f64,
    /// Friction level inside, relative to the nominal μ0.
    pub factor: f64,
    /// The axles it acts on, bit i for axle i + 1 ([`Stretch::ALL_AXLES`] for every axle).
    pub axles: u64,
}

impl Stretch {
    /// The mask of a stretch that acts on every axle.
    pub const ALL_AXLES: u64 = u64::MAX;

    /// Whether it acts on axle `axle` (0-based; axles beyond 64 only under a stretch for all).
    #[inline]
    pub fn acts_on(&self, axle: usize) -> bool {
        self.axles == Self::ALL_AXLES || (axle < 64 && self.axles & (1 << axle) != 0)
    }

    /// 1 outside, `factor` inside, linear over [from, from + ramp] and [to, to + ramp].
    #[inline]
    pub fn level<S: Real>(&self, s: S) -> S {
        let f = self.factor;
        let one = || S::from(1.0);
        // Each piece is the f64 expression (f − 1)(s − from)/ramp + 1 and so on, in the same
        // order of operations, so that a traced evaluation rounds as the f64 one does.
        S::select_with(Cmp::Le, s, S::from(self.from), one, || {
            S::select_with(Cmp::Ge, s, S::from(self.to + self.ramp), one, || {
                S::select_with(
                    Cmp::Lt,
                    s,
                    S::from(self.from + self.ramp),
                    || (s - self.from) * (f - 1.0) / self.ramp + 1.0,
                    || {
                        S::select_with(
                            Cmp::Le,
                            s,
                            S::from(self.to),
                            || S::from(f),
                            || (s - self.to) * (1.0 - f) / self.ramp + f,
                        )
                    },
                )
            })
        })
    }

    fn kinks(&self) -> [f64; 4] {
        [
            self.from,
            self.from + self.ramp,
            self.to,
            self.to + self.ramp,
        ]
    }
}

/// Flange lubrication of the leading axle in tight curves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlangeLubrication {
    pub below_radius_m: f64,
    pub ratio: f64,
    /// Only the outer wheel's contact (the wheel that runs in the flange), else both wheels
    /// (seed 000 applies its ratio to the whole first wheelset).
    pub outer_wheel_only: bool,
}

/// Where an axle is in the train, for the per-axle effects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxleRole {
    /// The first axle of the train: it meets the rail as it is.
    Leading,
    /// A trailing axle of the first bogie: on straight track it runs on the line the leading
    /// axle cleaned, in curves on a line of its own.
    FirstBogie,
    /// An axle behind the first bogie: on rail cleaned by the axles ahead, also in curves.
    Behind,
}

/// Where a contact is for the rail condition: its axle (0-based, the axle numbering of the
/// signals), the axle's role, and on a curve whether it runs on the outer rail (None for a
/// contact that stands for both wheels of its axle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPlace {
    pub axle: usize,
    pub role: AxleRole,
    pub outer: Option<bool>,
}

/// The rail condition of a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct RailCondition {
    /// The nominal friction level μ0 the factors refer to.
    pub nominal_mu0: f64,
    pub windows: Vec<Stretch>,
    pub zones: Vec<Stretch>,
    /// μ(trailing)/μ(leading) on straight track.
    pub cleaning_ratio: f64,
    /// μ(trailing)/μ(leading) in curves.
    pub cleaning_ratio_in_curves: f64,
    pub flange_lubrication: Option<FlangeLubrication>,
    /// The number of axles of the first bogie (axles 1 to n, the leading one among them).
    pub first_bogie_axles: usize,
}

impl Default for RailCondition {
    fn default() -> Self {
        RailCondition {
            nominal_mu0: 1.0,
            windows: Vec::new(),
            zones: Vec::new(),
            cleaning_ratio: 1.0,
            cleaning_ratio_in_curves: 1.0,
            flange_lubrication: None,
            first_bogie_axles: 2,
        }
    }
}

impl RailCondition {
    /// The role of axle `axle` (0-based): the train's leading axle, a trailing axle of the
    /// first bogie, or one behind it.
    pub fn role(&self, leading: bool, axle: usize) -> AxleRole {
        if leading {
            AxleRole::Leading
        } else if axle < self.first_bogie_axles {
            AxleRole::FirstBogie
        } else {
            AxleRole::Behind
        }
    }

    /// Whether the condition is the same for every contact at any place: its windows act on
    /// every axle, and there are no zones, no cleaning effect and no flange lubrication. Its
    /// factor is then [`RailCondition::time_factor`].
    pub fn is_uniform(&self) -> bool {
        self.zones.is_empty()
            && self.windows.iter().all(|w| w.axles == Stretch::ALL_AXLES)
            && self.cleaning_ratio == 1.0
            && self.cleaning_ratio_in_curves == 1.0
            && self.flange_lubrication.is_none()
    }

    /// The factor at time t of a uniform condition ([`RailCondition::is_uniform`]): the
    /// product of its windows' levels.
    #[inline]
    pub fn time_factor<S: Real>(&self, t: S) -> S {
        self.window_levels(t, |_| true)
    }

    /// The product of the levels at time t of the windows that `acts` selects.
    #[inline]
    fn window_levels<S: Real>(&self, t: S, acts: impl Fn(&Stretch) -> bool) -> S {
        self.windows
            .iter()
            .filter(|w| acts(w))
            .fold(S::from(1.0), |product, w| product * w.level(t))
    }

    /// The factor on the nominal friction at time t for a contact at position x on track of
    /// curvature κ.
    #[inline]
    pub fn factor(&self, t: f64, x: f64, place: ContactPlace, curvature: f64) -> f64 {
        let mut f = self.window_levels(t, |w| w.acts_on(place.axle));
        for z in &self.zones {
            if z.acts_on(place.axle) {
                f *= z.level(x);
            }
        }
        let in_curve = curvature != 0.0;
        match place.role {
            AxleRole::FirstBogie if in_curve => f *= self.cleaning_ratio_in_curves,
            AxleRole::FirstBogie | AxleRole::Behind => f *= self.cleaning_ratio,
            AxleRole::Leading => {
                if let Some(fl) = self.flange_lubrication {
                    let in_flange = in_curve && 1.0 / curvature.abs() < fl.below_radius_m;
                    if in_flange && (!fl.outer_wheel_only || place.outer == Some(true)) {
                        f *= fl.ratio;
                    }
                }
            }
        }
        f
    }

    /// The times where the condition has a kink or a step.
    pub fn time_breakpoints(&self) -> Vec<f64> {
        self.windows.iter().flat_map(|w| w.kinks()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The seed-002 / SD1 adhesion drop: 0.40 -> 0.25 over 2.00-2.05 s, back over 4.00-4.05 s.
    #[test]
    fn seed002_drop_as_one_window() {
        let r = RailCondition {
            nominal_mu0: 0.40,
            windows: vec![Stretch {
                from: 2.0,
                to: 4.0,
                ramp: 0.05,
                factor: 0.25 / 0.40,
                axles: Stretch::ALL_AXLES,
            }],
            ..RailCondition::default()
        };
        let mu = |t: f64| r.nominal_mu0 * r.factor(t, 0.0, LEAD, 0.0);
        assert_relative_eq!(mu(1.99), 0.40);
        assert_relative_eq!(mu(2.025), 0.325, max_relative = 1e-12);
        assert_relative_eq!(mu(2.05), 0.25, max_relative = 1e-12);
        assert_relative_eq!(mu(3.5), 0.25, max_relative = 1e-12);
        assert_relative_eq!(mu(4.025), 0.325, max_relative = 1e-12);
        assert_relative_eq!(mu(4.06), 0.40);
        assert_eq!(r.time_breakpoints(), vec![2.0, 2.05, 4.0, 4.05]);
    }

    /// A uniform condition's time factor is its factor at every place, to the bit; a
    /// per-axle window, a zone, cleaning or flange lubrication make it not uniform.
    #[test]
    fn a_uniform_condition_is_its_time_factor_everywhere() {
        let drop = Stretch {
            from: 2.0,
            to: 4.0,
            ramp: 0.05,
            factor: 0.6,
            axles: Stretch::ALL_AXLES,
        };
        let r = RailCondition {
            windows: vec![
                drop,
                Stretch {
                    factor: 0.9,
                    ..drop
                },
            ],
            ..RailCondition::default()
        };
        assert!(r.is_uniform());
        for t in [0.0, 2.01, 2.05, 3.0, 4.02, 5.0] {
            for (axle, role, outer, kappa) in [
                (0, AxleRole::Leading, None, 0.0),
                (1, AxleRole::FirstBogie, Some(true), 1.0 / 300.0),
                (5, AxleRole::Behind, Some(false), -1.0 / 150.0),
            ] {
                let f = r.factor(t, 10.0 * t, place(axle, role, outer), kappa);
                assert_eq!(r.time_factor(t).to_bits(), f.to_bits(), "t = {t}");
            }
        }
        let not_uniform = [
            RailCondition {
                windows: vec![Stretch { axles: 1, ..drop }],
                ..RailCondition::default()
            },
            RailCondition {
                zones: vec![drop],
                ..RailCondition::default()
            },
            RailCondition {
                cleaning_ratio: 1.2,
                ..RailCondition::default()
            },
            RailCondition {
                cleaning_ratio_in_curves: 1.1,
                ..RailCondition::default()
            },
            RailCondition {
                flange_lubrication: Some(FlangeLubrication {
                    below_radius_m: 500.0,
                    ratio: 0.5,
                    outer_wheel_only: true,
                }),
                ..RailCondition::default()
            },
        ];
        for r in not_uniform {
            assert!(!r.is_uniform(), "{r:?}");
        }
    }

    const LEAD: ContactPlace = ContactPlace {
        axle: 0,
        role: AxleRole::Leading,
        outer: None,
    };

    fn place(axle: usize, role: AxleRole, outer: Option<bool>) -> ContactPlace {
        ContactPlace { axle, role, outer }
    }

    /// Seed 000: trailing axles 1.22 better on straight track; in curves the first bogie's
    /// second axle loses it, the axles behind keep it; the leading axle in the flange
    /// (lubricated) below 3000 m: 0.7, on both wheels or on the outer one only.
    #[test]
    fn per_axle_effects_of_seed000() {
        let mut r = RailCondition {
            cleaning_ratio: 1.22,
            cleaning_ratio_in_curves: 1.0,
            flange_lubrication: Some(FlangeLubrication {
                below_radius_m: 3000.0,
                ratio: 0.7,
                outer_wheel_only: false,
            }),
            ..RailCondition::default()
        };
        let second = place(1, r.role(false, 1), None);
        let third = place(2, r.role(false, 2), None);
        assert_eq!(second.role, AxleRole::FirstBogie);
        assert_eq!(third.role, AxleRole::Behind);
        assert_eq!(r.factor(0.0, 0.0, second, 0.0), 1.22);
        assert_eq!(r.factor(0.0, 0.0, second, 1.0 / 300.0), 1.0);
        assert_eq!(r.factor(0.0, 0.0, third, 0.0), 1.22);
        assert_eq!(r.factor(0.0, 0.0, third, 1.0 / 300.0), 1.22);
        assert_eq!(r.factor(0.0, 0.0, LEAD, 1.0 / 300.0), 0.7);
        assert_eq!(r.factor(0.0, 0.0, LEAD, -1.0 / 4000.0), 1.0);
        assert_eq!(r.factor(0.0, 0.0, LEAD, 0.0), 1.0);
        r.flange_lubrication.as_mut().unwrap().outer_wheel_only = true;
        let outer = place(0, AxleRole::Leading, Some(true));
        let inner = place(0, AxleRole::Leading, Some(false));
        assert_eq!(r.factor(0.0, 0.0, outer, 1.0 / 300.0), 0.7);
        assert_eq!(r.factor(0.0, 0.0, inner, 1.0 / 300.0), 1.0);
    }

    /// A window for axle 1 only (seed 000 waters its first axle) leaves axle 2 dry.
    #[test]
    fn stretches_for_some_axles_only() {
        let r = RailCondition {
            windows: vec![Stretch {
                from: 1.0,
                to: 5.0,
                ramp: 0.0,
                factor: 0.5,
                axles: 1,
            }],
            ..RailCondition::default()
        };
        assert_eq!(r.factor(2.0, 0.0, LEAD, 0.0), 0.5);
        assert_eq!(
            r.factor(2.0, 0.0, place(1, AxleRole::Behind, None), 0.0),
            1.0
        );
        assert_eq!(
            r.factor(2.0, 0.0, place(70, AxleRole::Behind, None), 0.0),
            1.0
        );
    }

    #[test]
    fn zones_ramp_in_position_and_combine_with_windows() {
        let r = RailCondition {
            windows: vec![Stretch {
                from: 10.0,
                to: 20.0,
                ramp: 0.0,
                factor: 0.5,
                axles: Stretch::ALL_AXLES,
            }],
            zones: vec![Stretch {
                from: 100.0,
                to: 200.0,
                ramp: 10.0,
                factor: CONDITIONS[1].factor,
                axles: Stretch::ALL_AXLES,
            }],
            ..RailCondition::default()
        };
        assert_relative_eq!(
            r.factor(0.0, 105.0, LEAD, 0.0),
            1.0 + (0.30 / 0.55 - 1.0) * 0.5
        );
        assert_relative_eq!(r.factor(15.0, 150.0, LEAD, 0.0), 0.5 * 0.30 / 0.55);
        assert_eq!(r.factor(15.0, 250.0, LEAD, 0.0), 0.5);
        assert_eq!(r.factor(20.0 + 1e-9, 250.0, LEAD, 0.0), 1.0);
    }
}

//! The rail condition in space and time: a factor on the nominal friction of every contact law.
//!
//! A scenario gives the nominal friction level μ0 of the line and then time windows and zones
//! along the line that set another level (an absolute μ0, a scale, or a named condition), each
//! with ramps; per-axle effects follow seed 000 §4: the cleaning effect of the axles ahead, which
//! gives the trailing axles better adhesion than the first (ratio 1.22 on straight track, 1.0 in
//! curves where the running lines differ), and flange lubrication of the leading axle when the
//! radius falls below a threshold (ratio 0.7 below 3000 m).
//!
//! factor(t, x, axle) = w(t) · z(x) · c(axle, κ) · l(axle, κ), where w and z are 1 outside the
//! windows and zones and ramp linearly to and from their level; the contact laws multiply their
//! μ0 (Polach, tabulated curves) or μ(V) (empirical laws) by it.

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
}

impl Stretch {
    /// 1 outside, `factor` inside, linear over [from, from + ramp] and [to, to + ramp].
    #[inline]
    pub fn level(&self, s: f64) -> f64 {
        let f = self.factor;
        if s <= self.from || s >= self.to + self.ramp {
            1.0
        } else if s < self.from + self.ramp {
            1.0 + (f - 1.0) * (s - self.from) / self.ramp
        } else if s <= self.to {
            f
        } else {
            f + (1.0 - f) * (s - self.to) / self.ramp
        }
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
}

/// Where an axle is in the train, for the per-axle effects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxleRole {
    /// The first axle of the train: it meets the rail as it is.
    Leading,
    /// Any axle behind it: the rail is cleaned by the axles ahead.
    Trailing,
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
        }
    }
}

impl RailCondition {
    /// The factor on the nominal friction at time t for an axle at position x on track of
    /// curvature κ [1/m].
    #[inline]
    pub fn factor(&self, t: f64, x: f64, role: AxleRole, curvature: f64) -> f64 {
        let mut f = 1.0;
        for w in &self.windows {
            f *= w.level(t);
        }
        for z in &self.zones {
            f *= z.level(x);
        }
        let in_curve = curvature != 0.0;
        match role {
            AxleRole::Trailing => {
                f *= if in_curve {
                    self.cleaning_ratio_in_curves
                } else {
                    self.cleaning_ratio
                }
            }
            AxleRole::Leading => {
                if let Some(fl) = self.flange_lubrication {
                    if in_curve && 1.0 / curvature.abs() < fl.below_radius_m {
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
            }],
            ..RailCondition::default()
        };
        let mu = |t: f64| r.nominal_mu0 * r.factor(t, 0.0, AxleRole::Leading, 0.0);
        assert_relative_eq!(mu(1.99), 0.40);
        assert_relative_eq!(mu(2.025), 0.325, max_relative = 1e-12);
        assert_relative_eq!(mu(2.05), 0.25, max_relative = 1e-12);
        assert_relative_eq!(mu(3.5), 0.25, max_relative = 1e-12);
        assert_relative_eq!(mu(4.025), 0.325, max_relative = 1e-12);
        assert_relative_eq!(mu(4.06), 0.40);
        assert_eq!(r.time_breakpoints(), vec![2.0, 2.05, 4.0, 4.05]);
    }

    /// Seed 000: trailing axles 1.22 better on straight track, equal in curves; the leading
    /// axle in the flange (lubricated) below 3000 m: 0.7.
    #[test]
    fn per_axle_effects_of_seed000() {
        let r = RailCondition {
            cleaning_ratio: 1.22,
            cleaning_ratio_in_curves: 1.0,
            flange_lubrication: Some(FlangeLubrication {
                below_radius_m: 3000.0,
                ratio: 0.7,
            }),
            ..RailCondition::default()
        };
        assert_eq!(r.factor(0.0, 0.0, AxleRole::Trailing, 0.0), 1.22);
        assert_eq!(r.factor(0.0, 0.0, AxleRole::Trailing, 1.0 / 300.0), 1.0);
        assert_eq!(r.factor(0.0, 0.0, AxleRole::Leading, 1.0 / 300.0), 0.7);
        assert_eq!(r.factor(0.0, 0.0, AxleRole::Leading, -1.0 / 4000.0), 1.0);
        assert_eq!(r.factor(0.0, 0.0, AxleRole::Leading, 0.0), 1.0);
    }

    #[test]
    fn zones_ramp_in_position_and_combine_with_windows() {
        let r = RailCondition {
            windows: vec![Stretch {
                from: 10.0,
                to: 20.0,
                ramp: 0.0,
                factor: 0.5,
            }],
            zones: vec![Stretch {
                from: 100.0,
                to: 200.0,
                ramp: 10.0,
                factor: CONDITIONS[1].factor,
            }],
            ..RailCondition::default()
        };
        assert_relative_eq!(
            r.factor(0.0, 105.0, AxleRole::Leading, 0.0),
            1.0 + (0.30 / 0.55 - 1.0) * 0.5
        );
        assert_relative_eq!(
            r.factor(15.0, 150.0, AxleRole::Leading, 0.0),
            0.5 * 0.30 / 0.55
        );
        assert_eq!(r.factor(15.0, 250.0, AxleRole::Leading, 0.0), 0.5);
        assert_eq!(r.factor(20.0 + 1e-9, 250.0, AxleRole::Leading, 0.0), 1.0);
    }
}

//! Couplers with draft gears: free slack, loading and unloading curves with hysteresis, the
//! locked (solid) gear beyond its travel, linear damping.
//!
//! Stroke x is the change of the distance between two coupled vehicles (positive apart, draft),
//! ẋ = v_front − v_rear; the force is positive in draft. After the slack x_s, with x' = |x| − x_s:
//!
//! ```text
//! |x| ≤ x_s:          F = c ẋ
//! x' ≤ x_t:           F = sign(x) [f_u(x') + λ (f_l(x') − f_u(x'))] + c ẋ
//! x' > x_t:           F = sign(x) [f_u(x_t) + λ (f_l(x_t) − f_u(x_t)) + k_lock (x' − x_t)] + c ẋ
//! λ = ½ (1 + tanh(sign(x) ẋ / v_e))
//! ```
//!
//! λ is the loading share: 1 while the gear is compressed further (x ẋ > 0), 0 while it
//! unloads. Seed 002's eq. (2) switches between the curves on sign(ẋ x) beyond the switch speed
//! e_v and, below it, blends them with |ẋ|/e_v, which jumps when ẋ changes sign inside the band
//! (from the mean curve to the unloading curve and back). The tanh blend of the reference
//! (section 7.1) is continuous and smooth, so the implicit solvers can differentiate it; it equals
//! the curve of the motion's direction to within 2 % once |ẋ| > 2.3 e_v.

use crate::real::Real;

/// A piecewise-linear curve F(x') from (x', F) points with x' rising; beyond the last point it
/// continues the last segment.
#[derive(Clone, Debug, PartialEq)]
pub struct GearCurve {
    pub points: Vec<(f64, f64)>,
}

impl GearCurve {
    #[inline]
    pub fn force<S: Real>(&self, x: S) -> S {
        let p = &self.points;
        let xr = x.re();
        let k = p
            .windows(2)
            .position(|w| xr <= w[1].0)
            .unwrap_or(p.len() - 2);
        let ((x0, f0), (x1, f1)) = (p[k], p[k + 1]);
        (x - x0) * ((f1 - f0) / (x1 - x0)) + f0
    }

    /// ∫₀^x F dx' \[J\], for the tests of dissipated energy.
    pub fn integral(&self, x: f64) -> f64 {
        let n = 400;
        let h = x / n as f64;
        (0..n)
            .map(|i| {
                let (a, b) = (i as f64 * h, (i + 1) as f64 * h);
                0.5 * h * (self.force(a) + self.force(b))
            })
            .sum()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Coupler {
    /// Free slack x_s \[m\], each way.
    pub slack_m: f64,
    /// Travel of the draft gear x_t beyond the slack \[m\].
    pub travel_m: f64,
    pub loading: GearCurve,
    pub unloading: GearCurve,
    /// Stiffness of the locked (solid) gear beyond its travel [N/m].
    pub locked_stiffness_npm: f64,
    pub damping_nspm: f64,
    /// Switch speed e_v of the loading/unloading blend [m/s].
    pub switch_speed_mps: f64,
}

impl Coupler {
    /// Coupler force \[N\], positive in draft, at stroke x \[m\] and stroke rate ẋ [m/s].
    #[inline]
    pub fn force<S: Real>(&self, stroke: S, rate: S) -> S {
        let damping = rate * self.damping_nspm;
        let a = stroke.abs() - self.slack_m;
        if a.re() <= 0.0 {
            return damping;
        }
        let sign = if stroke.re() >= 0.0 { 1.0 } else { -1.0 };
        // ½ (1 + tanh z) = 1 / (1 + e^(-2z)), the cheaper form.
        let lambda = (rate * (2.0 * sign / self.switch_speed_mps)).logistic();
        let (gear, locked) = if a.re() <= self.travel_m {
            (a, S::zero())
        } else {
            (
                S::from(self.travel_m),
                (a - self.travel_m) * self.locked_stiffness_npm,
            )
        };
        let fu = self.unloading.force(gear);
        let fl = self.loading.force(gear);
        (fu + lambda * (fl - fu) + locked) * sign + damping
    }

    /// The stroke \[m\] at which the coupler at rest (ẋ = 0, the mean of the loading and
    /// unloading curves) carries `force_n` (draft positive): the end of the slack on the force's
    /// side for a force of zero. The force at rest rises with |x| beyond the slack (the curves
    /// rise, the locked gear is stiffer still), so 60 bisections on [x_s, x_s + x_t + |F|/k_lock]
    /// find it to below a nanometre; None where no stroke carries the force (a locked gear
    /// without stiffness, or a force that is no number).
    pub fn stroke_at(&self, force_n: f64) -> Option<f64> {
        if !force_n.is_finite() {
            return None;
        }
        let sign = if force_n >= 0.0 { 1.0 } else { -1.0 };
        let target = force_n.abs();
        let at = |x: f64| self.force(sign * x, 0.0) * sign;
        let lo = self.slack_m;
        let reach = self.slack_m + self.travel_m.min(1e3);
        let hi = if at(reach) >= target {
            reach
        } else if self.locked_stiffness_npm > 0.0 {
            reach + (target - at(reach)) / self.locked_stiffness_npm
        } else {
            return None;
        };
        let (mut a, mut b) = (lo, hi);
        for _ in 0..60 {
            let mid = 0.5 * (a + b);
            if at(mid) < target {
                a = mid;
            } else {
                b = mid;
            }
        }
        Some(sign * b)
    }

    /// A linear spring-damper without slack or hysteresis (for tests and simple trains).
    pub fn linear(stiffness_npm: f64, damping_nspm: f64) -> Coupler {
        let curve = GearCurve {
            points: vec![(0.0, 0.0), (1.0, stiffness_npm)],
        };
        Coupler {
            slack_m: 0.0,
            travel_m: f64::INFINITY,
            loading: curve.clone(),
            unloading: curve,
            locked_stiffness_npm: stiffness_npm,
            damping_nspm,
            switch_speed_mps: 0.01,
        }
    }

    /// The published draft gears of ../shared/reference/formulas.md, section 7.2.
    pub fn preset(name: &str) -> Option<Coupler> {
        const IN: f64 = 0.0254;
        const KIP: f64 = 4_448.221_615_260_5;
        let curve = |pts: &[(f64, f64)], xs: f64, fs: f64| GearCurve {
            points: pts.iter().map(|&(x, f)| (x * xs, f * fs)).collect(),
        };
        match name {
            // North-American standard draft gear (FastSim, defineCouplers.py): 0.47 in slack
            // (the tables' flat start), envelopes to 4.94 in, locked 1133 kips/in, damping
            // 3 kips/(in/s).
            "aar_standard" => Some(Coupler {
                slack_m: 0.47 * IN,
                travel_m: (4.94 - 0.47) * IN,
                loading: curve(
                    &[(0.0, 0.0), (0.27, 27.0), (1.48, 153.0), (4.47, 304.0)],
                    IN,
                    KIP,
                ),
                unloading: curve(&[(0.0, 0.0), (0.27, 27.0), (4.23, 63.8)], IN, KIP),
                locked_stiffness_npm: 1133.0 * KIP / IN,
                damping_nspm: 3.0 * KIP / IN,
                switch_speed_mps: 0.01,
            }),
            // Russian elastic-friction gear Sh-1-TM (maisvendoo/train, EFCoupling.d): loading
            // T0 + c1 x with T0 = 240 kN, c1 = 2.57e7 N/m; unloading t0 + c2 x with t0 = 50 kN,
            // c2 = 2.85e6 N/m; the preload is reached over the first millimetre. Assumed: 70 mm
            // travel, no slack, the transition stiffness c_k = 2.5e8 N/m as the locked gear.
            "russian_sh1" => Some(Coupler {
                slack_m: 0.0,
                travel_m: 0.070,
                loading: GearCurve {
                    points: vec![
                        (0.0, 0.0),
                        (0.001, 240e3 + 2.57e7 * 0.001),
                        (0.070, 240e3 + 2.57e7 * 0.070),
                    ],
                },
                unloading: GearCurve {
                    points: vec![
                        (0.0, 0.0),
                        (0.001, 50e3 + 2.85e6 * 0.001),
                        (0.070, 50e3 + 2.85e6 * 0.070),
                    ],
                },
                locked_stiffness_npm: 2.5e8,
                damping_nspm: 0.0,
                switch_speed_mps: 0.01,
            }),
            // MT-2-like friction gear (TB/T 2915 figures): 2.27 MN at its 83 mm travel, 80 %
            // absorption (unloading at 20 % of loading). Assumed: linear envelopes, 10 mm slack,
            // locked stiffness 2e8 N/m.
            "mt2" => Some(Coupler {
                slack_m: 0.010,
                travel_m: 0.083,
                loading: GearCurve {
                    points: vec![(0.0, 0.0), (0.083, 2.27e6)],
                },
                unloading: GearCurve {
                    points: vec![(0.0, 0.0), (0.083, 0.2 * 2.27e6)],
                },
                locked_stiffness_npm: 2e8,
                damping_nspm: 0.0,
                switch_speed_mps: 0.01,
            }),
            _ => None,
        }
    }

    pub const PRESETS: [&'static str; 3] = ["aar_standard", "russian_sh1", "mt2"];
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stroke at rest of a force gives that force back, in draft and buff, on the gear's
    /// curves and on its locked stiffness beyond the travel; no force is the end of the slack.
    #[test]
    fn the_stroke_at_rest_carries_its_force() {
        for name in Coupler::PRESETS {
            let c = Coupler::preset(name).expect("a preset");
            let reach = c.force(c.slack_m + c.travel_m, 0.0);
            for f in [1e3, 0.3 * reach, reach, 2.0 * reach] {
                for sign in [1.0, -1.0] {
                    let x = c.stroke_at(sign * f).expect("a stroke");
                    let back = c.force(x, 0.0);
                    assert!(
                        (back - sign * f).abs() < 1e-6 * f,
                        "{name}: {back} for {}",
                        sign * f
                    );
                    assert!(x * sign > c.slack_m, "{name}: {x}");
                }
            }
            let rest = c.stroke_at(0.0).expect("a stroke");
            assert!((rest - c.slack_m).abs() < 1e-12, "{name}: {rest}");
            assert_eq!(c.stroke_at(f64::NAN), None);
        }
        let linear = Coupler::linear(2e6, 0.0);
        let x = linear.stroke_at(1e5).expect("a stroke");
        assert!((x - 0.05).abs() < 1e-12, "{x}");
    }

    #[test]
    fn slack_gear_and_lock() {
        let c = Coupler::preset("aar_standard").unwrap();
        assert_eq!(c.force(0.005, 0.0), 0.0);
        assert_eq!(c.force(-0.011, 0.0), 0.0);
        // Loading at 0.74 in: 27 kips whichever side; loading and unloading agree there.
        let x = 0.74 * 0.0254;
        let f27 = 27.0 * 4_448.221_615_260_5;
        assert!((c.force(x, 0.0) - f27).abs() < 1e-6);
        assert!((c.force(-x, 0.0) + f27).abs() < 1e-6);
        // At 1.95 in, fast loading gives the loading curve, fast unloading the unloading one.
        let x = 1.95 * 0.0254;
        let damp = c.damping_nspm;
        let fl = c.force(x, 0.2) - 0.2 * damp;
        let fu = c.force(x, -0.2) + 0.2 * damp;
        assert!((fl - 153.0 * 4_448.221_615_260_5).abs() < 1e-3 * fl, "{fl}");
        let fu_table = c.unloading.force(x - c.slack_m);
        assert!((fu - fu_table).abs() < 1e-3 * fu, "{fu} vs {fu_table}");
        // Beyond the travel: the locked stiffness adds on.
        let end = c.slack_m + c.travel_m;
        let f1 = c.force(end + 0.001, 1.0) - damp;
        let f0 = c.force(end, 1.0) - damp;
        assert!(((f1 - f0) / 0.001 - c.locked_stiffness_npm).abs() < 1e-6 * c.locked_stiffness_npm);
    }

    #[test]
    fn blend_is_continuous_through_zero_rate() {
        let c = Coupler::preset("mt2").unwrap();
        let x = 0.05;
        let mid = 0.5 * (c.loading.force(x - 0.01) + c.unloading.force(x - 0.01));
        assert!((c.force(x, 0.0) - mid).abs() < 1e-6);
        let (a, b) = (c.force(x, -1e-9), c.force(x, 1e-9));
        assert!((a - b).abs() < 1.0);
    }
}

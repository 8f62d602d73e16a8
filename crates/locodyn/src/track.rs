//! The line: gradient profile and horizontal curves over the along-track position x \[m\].
//!
//! Conventions (docs/conventions.md): x grows in the direction of travel; a gradient is rise over
//! run (tan of the inclination) and positive uphill in the direction of growing x; curvature is
//! 1/R, positive in a right-hand curve.
//!
//! The gradient is piecewise constant, so the elevation H(x) = ∫ sin α dx is piecewise linear and
//! its integral E(x) = ∫ H dx piecewise quadratic. A vehicle of length l whose front is at x_f
//! then has the mean elevation (E(x_f) − E(x_f − l))/l and feels the mean gravity force
//! m g (H(x_f) − H(x_f − l))/l: the vehicle is not a point on a grade change, and the potential
//! energy is exactly the integral of the gravity force (the energy ledger closes exactly).
//!
//! Curvature is piecewise linear in x (linear in the transitions, constant in the arcs). The
//! cumulative integral of a specific curve resistance w(|κ|) is kept in closed form per piece
//! (`CurveResistance`), so the mean curve resistance over a vehicle is also a difference of two
//! look-ups. Look-ups are binary searches over the breakpoints: no allocation, O(log n).

/// One section of constant gradient, from `from_m` to the next section's start.
#[derive(Clone, Debug, PartialEq)]
pub struct GradientSection {
    pub from_m: f64,
    /// Rise over run (0.006 for 6 permille), positive uphill.
    pub gradient: f64,
}

/// Direction of a horizontal curve, seen in the direction of travel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveDirection {
    Left,
    Right,
}

/// A horizontal curve with clothoid (linear-curvature) transitions.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Start of the entry transition.
    pub from_m: f64,
    pub transition_in_m: f64,
    /// Length of the arc of full radius.
    pub arc_length_m: f64,
    pub transition_out_m: f64,
    pub radius_m: f64,
    /// Cant (superelevation) in the arc, reached linearly along the transitions.
    pub cant_m: f64,
    pub direction: CurveDirection,
}

impl Curve {
    pub fn end_m(&self) -> f64 {
        self.from_m + self.transition_in_m + self.arc_length_m + self.transition_out_m
    }
}

/// The line as the models see it.
#[derive(Clone, Debug)]
pub struct Track {
    grad_from: Vec<f64>,
    grad_sin: Vec<f64>,
    grad_value: Vec<f64>,
    /// H at each section start.
    elev_at: Vec<f64>,
    /// E at each section start.
    elev_int_at: Vec<f64>,
    /// Curvature breakpoints: x, signed curvature and cant, linear in between, 0 outside.
    curv_x: Vec<f64>,
    curv_k: Vec<f64>,
    cant: Vec<f64>,
    /// The rails' vertical irregularity, if the scenario generates one.
    pub profile: Option<crate::vertical::RailProfile>,
    /// Whether every gradient is zero, fixed where the line is built (its sections cannot
    /// change afterwards).
    level: bool,
}

impl Default for Track {
    /// A level, straight line.
    fn default() -> Self {
        Track {
            grad_from: Vec::new(),
            grad_sin: Vec::new(),
            grad_value: Vec::new(),
            elev_at: Vec::new(),
            elev_int_at: Vec::new(),
            curv_x: Vec::new(),
            curv_k: Vec::new(),
            cant: Vec::new(),
            profile: None,
            level: true,
        }
    }
}

/// Why a track description cannot be used.
#[derive(Clone, Debug, PartialEq)]
pub enum TrackError {
    /// Gradient sections must start at increasing positions (index of the offending section).
    GradientOrder(usize),
    /// Curves must not overlap (index of the later curve).
    CurveOverlap(usize),
    /// A curve's radius, lengths or cant are not physical (index, reason).
    CurveGeometry(usize, &'static str),
}

impl std::fmt::Display for TrackError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TrackError::GradientOrder(i) => write!(
                f,
                "gradient section {i} starts before the previous one ends: sections must be sorted by `from`"
            ),
            TrackError::CurveOverlap(i) => write!(
                f,
                "curve {i} starts before the previous curve (with its transitions) ends"
            ),
            TrackError::CurveGeometry(i, why) => write!(f, "curve {i}: {why}"),
        }
    }
}

impl Track {
    /// A level, straight line.
    pub fn level() -> Track {
        Track::default()
    }

    /// Builds the line; outside the listed sections it is level, outside the curves straight.
    pub fn new(gradients: &[GradientSection], curves: &[Curve]) -> Result<Track, TrackError> {
        let mut t = Track::default();
        let (mut h, mut e) = (0.0, 0.0);
        for (i, s) in gradients.iter().enumerate() {
            if let Some(&prev) = t.grad_from.last() {
                if s.from_m <= prev {
                    return Err(TrackError::GradientOrder(i));
                }
                let len = s.from_m - prev;
                let sin_prev = *t.grad_sin.last().expect("same length");
                e += h * len + 0.5 * sin_prev * len * len;
                h += sin_prev * len;
            }
            t.grad_from.push(s.from_m);
            t.grad_sin
                .push(s.gradient / (1.0 + s.gradient * s.gradient).sqrt());
            t.grad_value.push(s.gradient);
            t.elev_at.push(h);
            t.elev_int_at.push(e);
        }
        let mut last_end = f64::NEG_INFINITY;
        for (i, c) in curves.iter().enumerate() {
            if !(c.radius_m.is_finite() && c.radius_m > 0.0) {
                return Err(TrackError::CurveGeometry(i, "radius must be positive"));
            }
            if c.transition_in_m < 0.0 || c.transition_out_m < 0.0 || c.arc_length_m < 0.0 {
                return Err(TrackError::CurveGeometry(i, "lengths must not be negative"));
            }
            if c.transition_in_m + c.arc_length_m + c.transition_out_m <= 0.0 {
                return Err(TrackError::CurveGeometry(i, "the curve has no length"));
            }
            if c.from_m < last_end {
                return Err(TrackError::CurveOverlap(i));
            }
            last_end = c.end_m();
            let k = match c.direction {
                CurveDirection::Right => 1.0 / c.radius_m,
                CurveDirection::Left => -1.0 / c.radius_m,
            };
            let x1 = c.from_m + c.transition_in_m;
            let x2 = x1 + c.arc_length_m;
            for (x, kk, cant) in [
                (c.from_m, 0.0, 0.0),
                (x1, k, c.cant_m),
                (x2, k, c.cant_m),
                (last_end, 0.0, 0.0),
            ] {
                // Coincident points (no transition) keep both values: a step in curvature.
                t.curv_x.push(x);
                t.curv_k.push(kk);
                t.cant.push(cant);
            }
        }
        t.level = t.grad_sin.iter().all(|&s| s == 0.0);
        Ok(t)
    }

    /// Index of the gradient section containing x, if x is past the first start.
    #[inline]
    fn grad_index(&self, x: f64) -> Option<usize> {
        let n = self.grad_from.partition_point(|&s| s <= x);
        n.checked_sub(1)
    }

    /// Whether the line is level everywhere (its elevation is zero at every x).
    #[inline]
    pub fn is_level(&self) -> bool {
        self.level
    }

    /// Gradient (rise over run) at x.
    #[inline]
    pub fn gradient<S: crate::real::Real>(&self, x: S) -> f64 {
        partition_at(&self.grad_from, x)
            .checked_sub(1)
            .map_or(0.0, |i| self.grad_value[i])
    }

    /// Elevation H(x) = ∫ sin α dx relative to the first section start \[m\].
    #[inline]
    pub fn elevation<S: crate::real::Real>(&self, x: S) -> S {
        match self.grad_index(x.re()) {
            None => S::zero(),
            Some(i) => (x - self.grad_from[i]) * self.grad_sin[i] + self.elev_at[i],
        }
    }

    /// E(x) = ∫ H dx [m^2], the integral of the elevation.
    #[inline]
    pub fn elevation_integral<S: crate::real::Real>(&self, x: S) -> S {
        match self.grad_index(x.re()) {
            None => S::zero(),
            Some(i) => {
                let d = x - self.grad_from[i];
                d * d * (0.5 * self.grad_sin[i]) + d * self.elev_at[i] + self.elev_int_at[i]
            }
        }
    }

    /// Mean elevation over [x_rear, x_front] \[m\].
    #[inline]
    pub fn mean_elevation(&self, x_front: f64, length: f64) -> f64 {
        (self.elevation_integral(x_front) - self.elevation_integral(x_front - length)) / length
    }

    /// The piece of the curvature polyline containing x: (x_a, x_b, k_a, k_b, cant_a, cant_b).
    #[inline]
    fn curve_piece<S: crate::real::Real>(&self, x: S) -> Option<(f64, f64, f64, f64, f64, f64)> {
        let n = partition_at(&self.curv_x, x);
        if n == 0 || n >= self.curv_x.len() {
            return None;
        }
        let (a, b) = (n - 1, n);
        Some((
            self.curv_x[a],
            self.curv_x[b],
            self.curv_k[a],
            self.curv_k[b],
            self.cant[a],
            self.cant[b],
        ))
    }

    /// Signed curvature 1/R at x [1/m], positive in a right-hand curve.
    #[inline]
    pub fn curvature<S: crate::real::Real>(&self, x: S) -> S {
        match self.curve_piece(x) {
            None => S::zero(),
            // ka + (kb − ka)(x − xa)/(xb − xa), in the order of operations of f64.
            Some((xa, xb, ka, kb, _, _)) if xb > xa => (x - xa) * (kb - ka) / (xb - xa) + ka,
            Some((_, _, _, kb, _, _)) => S::from(kb),
        }
    }

    /// Curvature, fraction of the curve's full curvature (1 in the full curve, growing through
    /// its transitions) and cant at x, for the curving effects.
    #[inline]
    pub fn curve_site(&self, x: f64) -> crate::curving::CurveSite {
        match self.curve_piece(x) {
            None => crate::curving::CurveSite {
                curvature: 0.0,
                fraction: 0.0,
                cant_m: 0.0,
            },
            Some((xa, xb, ka, kb, ca, cb)) => {
                let w = if xb > xa { (x - xa) / (xb - xa) } else { 1.0 };
                let k = ka + (kb - ka) * w;
                let full = ka.abs().max(kb.abs());
                crate::curving::CurveSite {
                    curvature: k,
                    fraction: if full > 0.0 { k.abs() / full } else { 0.0 },
                    cant_m: ca + (cb - ca) * w,
                }
            }
        }
    }

    /// Cant at x \[m\].
    #[inline]
    pub fn cant(&self, x: f64) -> f64 {
        match self.curve_piece(x) {
            None => 0.0,
            Some((xa, xb, _, _, ca, cb)) if xb > xa => ca + (cb - ca) * (x - xa) / (xb - xa),
            Some((_, _, _, _, _, cb)) => cb,
        }
    }

    /// Positions where the gradient or the curvature has a kink or a step.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.grad_from.iter().chain(&self.curv_x).copied().collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }
}

/// A law of specific curve resistance w(1/R) (curve resistance force over weight).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveResistanceLaw {
    /// No curve resistance.
    None,
    /// Röckl (standard gauge): 650/(R − 55) ‰ for R ≥ 300 m, 500/(R − 30) ‰ below.
    /// Source: reference §5.6, after Wende (2003); constants unverified in the primary source.
    Roeckl,
    /// 600/R ‰ (Chinese TB/T 1407 practice; reference §5.4).
    Tbt600,
    /// AREA: 0.8 lb/short ton per degree of curvature = 0.4 ‰ per degree, with the degree of a
    /// 100-ft chord D = 2 asin(15.24 m / R) (reference §5.6).
    Area,
}

impl CurveResistanceLaw {
    /// Specific resistance w (ratio) at |curvature| k [1/m].
    pub fn specific(self, k: f64) -> f64 {
        let k = k.abs();
        match self {
            CurveResistanceLaw::None => 0.0,
            CurveResistanceLaw::Roeckl => {
                if k <= 1.0 / 300.0 {
                    0.650 * k / (1.0 - 55.0 * k)
                } else {
                    0.500 * k / (1.0 - 30.0 * k)
                }
            }
            CurveResistanceLaw::Tbt600 => 0.600 * k,
            CurveResistanceLaw::Area => {
                let c = 15.24 * k;
                0.4e-3 * (2.0 * c.min(1.0).asin()).to_degrees()
            }
        }
    }

    /// Antiderivative G(k) = ∫_0^k w(k') dk' for k ≥ 0.
    fn antiderivative(self, k: f64) -> f64 {
        // ∫ a k/(1 − b k) dk = a (−k/b − ln(1 − b k)/b²)
        fn rational(a: f64, b: f64, k: f64) -> f64 {
            a * (-k / b - (1.0 - b * k).ln() / (b * b))
        }
        match self {
            CurveResistanceLaw::None => 0.0,
            CurveResistanceLaw::Roeckl => {
                let ks = 1.0 / 300.0;
                if k <= ks {
                    rational(0.650, 55.0, k)
                } else {
                    rational(0.650, 55.0, ks) + rational(0.500, 30.0, k) - rational(0.500, 30.0, ks)
                }
            }
            CurveResistanceLaw::Tbt600 => 0.300 * k * k,
            CurveResistanceLaw::Area => {
                // ∫ asin(c k) dk = k asin(c k) + sqrt(1 − c²k²)/c
                let c = 15.24;
                let ck = (c * k).min(1.0);
                let deg = 2.0_f64.to_degrees();
                0.4e-3 * deg * (k * ck.asin() + (1.0 - ck * ck).sqrt() / c - 1.0 / c)
            }
        }
    }

    /// The smallest radius the law is defined for.
    pub fn minimum_radius_m(self) -> f64 {
        match self {
            CurveResistanceLaw::Roeckl => 30.0,
            CurveResistanceLaw::Area => 15.24,
            _ => 0.0,
        }
    }
}

/// The cumulative curve resistance W(x) = ∫ w(|κ(ξ)|) dξ of one law along a track.
#[derive(Clone, Debug)]
pub struct CurveResistance {
    law: CurveResistanceLaw,
    x: Vec<f64>,
    k: Vec<f64>,
    /// W at each breakpoint.
    w_at: Vec<f64>,
    /// Whether w is zero everywhere, fixed at construction.
    zero: bool,
}

impl CurveResistance {
    pub fn new(track: &Track, law: CurveResistanceLaw) -> CurveResistance {
        let x = track.curv_x.clone();
        let k: Vec<f64> = track.curv_k.iter().map(|k| k.abs()).collect();
        let mut w_at = Vec::with_capacity(x.len());
        let mut w = 0.0;
        for i in 0..x.len() {
            if i > 0 {
                w += Self::piece_integral(law, x[i - 1], x[i], k[i - 1], k[i], x[i]);
            }
            w_at.push(w);
        }
        let zero = law == CurveResistanceLaw::None || k.iter().all(|&k| k == 0.0);
        CurveResistance {
            law,
            x,
            k,
            w_at,
            zero,
        }
    }

    pub fn law(&self) -> CurveResistanceLaw {
        self.law
    }

    /// ∫ w over [xa, x] for curvature linear from ka at xa to kb at xb.
    fn piece_integral(law: CurveResistanceLaw, xa: f64, xb: f64, ka: f64, kb: f64, x: f64) -> f64 {
        if xb <= xa {
            return 0.0;
        }
        let kx = ka + (kb - ka) * (x - xa) / (xb - xa);
        if (kb - ka).abs() < 1e-15 {
            law.specific(ka) * (x - xa)
        } else {
            (xb - xa) / (kb - ka) * (law.antiderivative(kx) - law.antiderivative(ka))
        }
    }

    /// W(x) \[m\].
    #[inline]
    pub fn cumulative(&self, x: f64) -> f64 {
        let n = self.x.partition_point(|&s| s <= x);
        if n == 0 {
            return 0.0;
        }
        let a = n - 1;
        if n >= self.x.len() {
            return self.w_at[a];
        }
        self.w_at[a] + Self::piece_integral(self.law, self.x[a], self.x[n], self.k[a], self.k[n], x)
    }

    /// Whether the resistance is zero everywhere: no law, or no curve on the line.
    #[inline]
    pub fn is_zero(&self) -> bool {
        self.zero
    }

    /// Mean specific curve resistance over [x_front − length, x_front].
    #[inline]
    pub fn mean(&self, x_front: f64, length: f64) -> f64 {
        (self.cumulative(x_front) - self.cumulative(x_front - length)) / length
    }
}

/// The number of `starts` at or before x (`partition_point` of `s <= x`), by the comparisons
/// of [`Real`](crate::real::Real): a traced evaluation keeps them as guards, which together
/// hold x within the piece found.
#[inline]
pub fn partition_at<S: crate::real::Real>(starts: &[f64], x: S) -> usize {
    starts.partition_point(|&s| x.is_ge(S::from(s)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn grade_step() -> Track {
        Track::new(
            &[
                GradientSection {
                    from_m: 0.0,
                    gradient: 0.0,
                },
                GradientSection {
                    from_m: 1000.0,
                    gradient: 0.006,
                },
            ],
            &[],
        )
        .unwrap()
    }

    #[test]
    fn elevation_and_mean_gravity_over_a_grade_step() {
        let t = grade_step();
        let s = 0.006 / (1.0f64 + 0.006 * 0.006).sqrt();
        assert_eq!(t.elevation(500.0), 0.0);
        assert_relative_eq!(t.elevation(1500.0), 500.0 * s, max_relative = 1e-14);
        // A 200 m vehicle straddling the step by 50 m: mean slope is a quarter of the grade.
        let mean_sin = (t.elevation(1050.0) - t.elevation(850.0)) / 200.0;
        assert_relative_eq!(mean_sin, 0.25 * s, max_relative = 1e-12);
        // E is the integral of H: compare with the trapezoidal rule on a fine grid.
        let n = 20000;
        let (a, b) = (900.0, 1300.0);
        let h = (b - a) / n as f64;
        let mut trap = 0.0;
        for i in 0..=n {
            let w = if i == 0 || i == n { 0.5 } else { 1.0 };
            trap += w * t.elevation(a + i as f64 * h) * h;
        }
        let e = t.elevation_integral(b) - t.elevation_integral(a);
        assert_relative_eq!(e, trap, max_relative = 1e-8);
    }

    #[test]
    fn unsorted_gradients_are_rejected() {
        let r = Track::new(
            &[
                GradientSection {
                    from_m: 10.0,
                    gradient: 0.0,
                },
                GradientSection {
                    from_m: 5.0,
                    gradient: 0.0,
                },
            ],
            &[],
        );
        assert_eq!(r.unwrap_err(), TrackError::GradientOrder(1));
    }

    fn one_curve(law: CurveResistanceLaw) -> (Track, CurveResistance) {
        let t = Track::new(
            &[],
            &[Curve {
                from_m: 100.0,
                transition_in_m: 50.0,
                arc_length_m: 200.0,
                transition_out_m: 60.0,
                radius_m: 400.0,
                cant_m: 0.1,
                direction: CurveDirection::Right,
            }],
        )
        .unwrap();
        let c = CurveResistance::new(&t, law);
        (t, c)
    }

    /// The flags the train's right-hand side skips its lookups by, fixed where track and law
    /// are built: a line is level when every section's gradient is zero (however many there
    /// are), and a curve resistance zero without a law or without a curve.
    #[test]
    fn level_and_zero_are_known_from_construction() {
        assert!(Track::level().is_level());
        assert!(Track::default().is_level());
        assert!(!grade_step().is_level());
        let flat = [0.0, 500.0].map(|from_m| GradientSection {
            from_m,
            gradient: 0.0,
        });
        assert!(Track::new(&flat, &[]).unwrap().is_level());
        let (curved, roeckl) = one_curve(CurveResistanceLaw::Roeckl);
        assert!(curved.is_level());
        assert!(!roeckl.is_zero());
        assert!(one_curve(CurveResistanceLaw::None).1.is_zero());
        assert!(CurveResistance::new(&grade_step(), CurveResistanceLaw::Roeckl).is_zero());
    }

    #[test]
    fn curvature_and_cant_profile() {
        let (t, _) = one_curve(CurveResistanceLaw::Tbt600);
        assert_eq!(t.curvature(50.0), 0.0);
        assert_relative_eq!(t.curvature(125.0), 0.5 / 400.0);
        assert_relative_eq!(t.curvature(200.0), 1.0 / 400.0);
        assert_relative_eq!(t.cant(380.0), 0.05);
        assert_eq!(t.curvature(500.0), 0.0);
    }

    #[test]
    fn cumulative_curve_resistance_matches_quadrature() {
        for law in [
            CurveResistanceLaw::Roeckl,
            CurveResistanceLaw::Tbt600,
            CurveResistanceLaw::Area,
        ] {
            let (t, c) = one_curve(law);
            let n = 200_000;
            let (a, b) = (80.0, 420.0);
            let h = (b - a) / n as f64;
            let mut simpson = 0.0;
            for i in 0..=n {
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                simpson += w * law.specific(t.curvature(a + i as f64 * h));
            }
            simpson *= h / 3.0;
            assert_relative_eq!(
                c.cumulative(b) - c.cumulative(a),
                simpson,
                max_relative = 1e-7
            );
        }
    }

    #[test]
    fn curve_resistance_laws_at_known_radii() {
        // Röckl 650/(R − 55) ‰ at R = 600 m; 500/(R − 30) ‰ at 200 m.
        assert_relative_eq!(
            CurveResistanceLaw::Roeckl.specific(1.0 / 600.0),
            0.650 / 545.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            CurveResistanceLaw::Roeckl.specific(1.0 / 200.0),
            0.500 / 170.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(CurveResistanceLaw::Tbt600.specific(1.0 / 300.0), 0.002);
        // AREA: about 0.4 ‰ per degree, D ≈ 1746.4/R for large R.
        assert_relative_eq!(
            CurveResistanceLaw::Area.specific(1.0 / 1746.4),
            0.4e-3,
            max_relative = 1e-3
        );
    }
}

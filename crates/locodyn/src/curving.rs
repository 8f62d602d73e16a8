//! Traction in curves (seed 000 §4.1): the kinematic and contact effects that change the
//! creep force of a wheel when its wheelset runs through a curve, each switchable so that a
//! user can see which one matters.
//!
//! - Wheel speed difference (eq. 2): a rigid wheelset yaws with the train, ω_trans = v_T/R, so
//!   the rail under its outer wheel passes at v_T (1 + e0/R) and under the inner one at
//!   v_T (1 − e0/R); the slip velocities are Ω R_wh − v_T (1 ± e0/R).
//! - Effective lateral acceleration (eq. 3): a_q = v_T²/R − g e_track/(2 e0), the axis of a
//!   displacement table that is given over a_q instead of speed.
//! - Rolling radii (eq. 4): the wheelset's lateral displacement u_y (towards the outer rail)
//!   from a table over traction force and speed (seed 000 Fig. 6, MEDYNA), turned into the
//!   wheels' rolling radii by an equivalent conicity, R = R_wh ± λ u_y, or by a table of the
//!   rolling-radius difference Δr(u_y) = r_outer − r_inner (as RSGEO gives it), R = R_wh ± Δr/2;
//!   the slip is Ω (R_wh + ΔR_wh) − v_T (eq. 4) and the wheel's torque arm R_wh + ΔR_wh.
//! - Lateral creep (eqs. 5-7): Δv_y = Δφ_z v_T from the wheelset's misalignment angle, a table
//!   over curve radius, speed and traction force given by the user (seed 000 leaves it out of
//!   its run); the contact law is evaluated at the resultant slip velocity and its force in
//!   rolling direction is returned ([`crate::contact::ContactLaw::rolling_direction`]).
//! - Running lines and flange lubrication belong to the rail condition
//!   ([`crate::contact::rail`]).
//!
//! The displacement and the misalignment are quasi-static: they follow the vehicle's traction
//! force at the wheels through a first-order lag (the time a wheelset needs to settle to its
//! curving position), which also keeps the table lookup out of an algebraic loop with the creep
//! forces it changes.
//!
//! Energy: with different rail speeds under a wheelset's two wheels, the creep forces do the
//! work F (v_rail − v_T) on the wheelset's yaw with the train, (F_out − F_in) e0 v_T/R per
//! wheelset; the lateral guidance takes it up. The ledger books it as `curving_yaw_work_j`, so
//! that it closes. The lateral creep force does no work on the model's longitudinal degrees of
//! freedom; its dissipation, the locomotive's own curve resistance, is reported as the signal
//! `<vehicle>_lateral_creep_power_w` beside the empirical curve resistance the train carries.

/// The independent variable of a table's second axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SecondAxis {
    /// The axle's speed v [m/s] (seed 000 Fig. 6).
    Speed,
    /// The effective lateral acceleration a_q = v²/R − g e/(2 e0) [m/s²] (seed 000 eq. 3).
    LateralAcceleration,
}

/// A quantity per axle tabulated over curvature, speed (or lateral acceleration) and traction
/// force, interpolated linearly in each and held beyond the ends.
///
/// With a radius axis the table is read at the track's curvature 1/R, with the value 0 on
/// straight track (the wheelset runs centred and aligned) and linear in curvature up to the
/// table's first radius; without one the table's value holds in the full curve and grows with
/// the curvature through the transitions (the fraction of the curve's full curvature).
#[derive(Clone, Debug, PartialEq)]
pub struct AxleTable {
    /// Curvatures [1/m], ascending, starting with 0; empty without a radius axis.
    curvatures: Vec<f64>,
    pub second_axis: SecondAxis,
    seconds: Vec<f64>,
    forces: Vec<f64>,
    /// Per axle (index 0 = axle 1): the values in the order curvature (from 0), force, second;
    /// None for an axle the table leaves out (it stays centred).
    values: Vec<Option<Vec<f64>>>,
}

/// Why a table cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum TableError {
    /// An axis must increase strictly (axis name).
    NotIncreasing(&'static str),
    /// Axle (1-based) has `found` values where the axes make `expected`.
    WrongLength {
        axle: usize,
        expected: usize,
        found: usize,
    },
    /// A radius must be positive.
    NonPositiveRadius,
}

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TableError::NotIncreasing(axis) => write!(f, "`{axis}` must increase strictly"),
            TableError::WrongLength {
                axle,
                expected,
                found,
            } => write!(
                f,
                "axle {axle} has {found} values; the axes make {expected} (radii × traction forces × speeds)"
            ),
            TableError::NonPositiveRadius => write!(f, "radii must be > 0"),
        }
    }
}

fn increasing(v: &[f64], axis: &'static str) -> Result<(), TableError> {
    if v.is_empty() || v.windows(2).any(|w| w[1] <= w[0]) {
        Err(TableError::NotIncreasing(axis))
    } else {
        Ok(())
    }
}

/// The bracketing index and weight of x on an ascending axis, held beyond the ends.
#[inline]
fn bracket(axis: &[f64], x: f64) -> (usize, f64) {
    let n = axis.len();
    if n == 1 || x <= axis[0] {
        return (0, 0.0);
    }
    if x >= axis[n - 1] {
        return (n - 2, 1.0);
    }
    let i = axis.partition_point(|&a| a <= x) - 1;
    (i, (x - axis[i]) / (axis[i + 1] - axis[i]))
}

impl AxleTable {
    /// A table from radii (any order; empty for none), traction forces and second-axis values
    /// (both ascending) and per-axle values in the order radius (as given), force, second.
    pub fn new(
        radii_m: &[f64],
        forces_n: Vec<f64>,
        second_axis: SecondAxis,
        seconds: Vec<f64>,
        values: Vec<Option<Vec<f64>>>,
    ) -> Result<AxleTable, TableError> {
        increasing(&forces_n, "traction_forces")?;
        increasing(&seconds, "speeds or lateral_accelerations")?;
        if radii_m.iter().any(|&r| r <= 0.0) {
            return Err(TableError::NonPositiveRadius);
        }
        let block = forces_n.len() * seconds.len();
        let nr = radii_m.len().max(1);
        // Radii as curvatures ascending, with the straight-track zero in front.
        let mut order: Vec<usize> = (0..radii_m.len()).collect();
        order.sort_by(|&a, &b| radii_m[b].total_cmp(&radii_m[a]));
        let mut curvatures = Vec::new();
        if !radii_m.is_empty() {
            curvatures.push(0.0);
            curvatures.extend(order.iter().map(|&i| 1.0 / radii_m[i]));
            increasing(&curvatures, "radii")?;
        }
        let mut out = Vec::with_capacity(values.len());
        for (k, v) in values.into_iter().enumerate() {
            let Some(v) = v else {
                out.push(None);
                continue;
            };
            if v.len() != nr * block {
                return Err(TableError::WrongLength {
                    axle: k + 1,
                    expected: nr * block,
                    found: v.len(),
                });
            }
            if radii_m.is_empty() {
                out.push(Some(v));
            } else {
                let mut sorted = vec![0.0; block];
                for &i in &order {
                    sorted.extend_from_slice(&v[i * block..(i + 1) * block]);
                }
                out.push(Some(sorted));
            }
        }
        Ok(AxleTable {
            curvatures,
            second_axis,
            seconds,
            forces: forces_n,
            values: out,
        })
    }

    /// Whether the value changes with the traction force.
    pub fn depends_on_force(&self) -> bool {
        self.forces.len() > 1
    }

    /// The value for axle `axle` (0-based) at |curvature| [1/m] (`fraction` of its curve's
    /// full curvature, for a table without radii), second-axis value and traction force \[N\];
    /// 0 for an axle the table leaves out and on straight track.
    #[inline]
    pub fn value(
        &self,
        axle: usize,
        curvature_abs: f64,
        fraction: f64,
        second: f64,
        force_n: f64,
    ) -> f64 {
        let Some(Some(v)) = self.values.get(axle) else {
            return 0.0;
        };
        if curvature_abs == 0.0 {
            return 0.0;
        }
        let (nf, ns) = (self.forces.len(), self.seconds.len());
        let (i_f, w_f) = bracket(&self.forces, force_n);
        let (i_s, w_s) = bracket(&self.seconds, second);
        let plane = |c: usize| {
            let at = |f: usize, s: usize| v[(c * nf + f) * ns + s];
            let (f1, s1) = ((i_f + 1).min(nf - 1), (i_s + 1).min(ns - 1));
            let lo = at(i_f, i_s) + (at(i_f, s1) - at(i_f, i_s)) * w_s;
            let hi = at(f1, i_s) + (at(f1, s1) - at(f1, i_s)) * w_s;
            lo + (hi - lo) * w_f
        };
        if self.curvatures.is_empty() {
            return plane(0) * fraction;
        }
        let (i_c, w_c) = bracket(&self.curvatures, curvature_abs);
        let c1 = (i_c + 1).min(self.curvatures.len() - 1);
        plane(i_c) + (plane(c1) - plane(i_c)) * w_c
    }

    /// Seed 000 Fig. 6: the lateral displacements \[m\] of the four wheelsets of its locomotive
    /// (MEDYNA) over traction force 100-175 kN and speed 10-90 km/h, towards the outer rail
    /// positive, in the curve the paper does not name (no radius axis). The paper has no point
    /// at 175 kN and 50 km/h; the table fills it by linear interpolation between 40 and
    /// 60 km/h at 175 kN.
    pub fn seed000_fig6() -> AxleTable {
        let speeds: Vec<f64> = (1..=9).map(|i| i as f64 * 10.0 / 3.6).collect();
        let forces = vec![100e3, 125e3, 150e3, 175e3];
        let mut values: Vec<Vec<f64>> = (0..4).map(|_| Vec::with_capacity(36)).collect();
        for row in SEED000_FIG6_MM.iter() {
            for (k, col) in values.iter_mut().enumerate() {
                col.push(row[k] * 1e-3);
            }
        }
        AxleTable::new(
            &[],
            forces,
            SecondAxis::Speed,
            speeds,
            values.into_iter().map(Some).collect(),
        )
        .expect("the table of the paper is complete")
    }
}

/// Seed 000 Fig. 6, u_y [mm] of wheelsets 1-4, rows 100, 125, 150, 175 kN × 10..90 km/h; the
/// row 175 kN / 50 km/h is interpolated (see [`AxleTable::seed000_fig6`]).
const SEED000_FIG6_MM: [[f64; 4]; 36] = [
    [5.4, -4.2, 6.0, -2.1],
    [5.5, -3.8, 6.0, -1.9],
    [5.6, -2.9, 6.0, -1.1],
    [5.8, -1.4, 6.0, 0.0],
    [5.9, -0.5, 6.0, 0.5],
    [6.0, -0.1, 6.0, 0.6],
    [6.0, -0.3, 6.0, 0.9],
    [6.0, -0.5, 6.0, -0.1],
    [6.0, -0.3, 6.0, 0.0],
    [5.1, -4.6, 6.0, -2.5],
    [5.1, -4.5, 6.0, -2.3],
    [5.2, -4.1, 6.0, -1.7],
    [5.2, -2.9, 6.0, -0.5],
    [5.5, -1.7, 6.0, 0.2],
    [5.7, -1.0, 6.0, 0.3],
    [5.9, -1.3, 6.0, 0.3],
    [6.0, -1.0, 6.0, -0.5],
    [6.0, -0.3, 6.0, -0.3],
    [4.8, -4.8, 5.8, -3.2],
    [4.8, -4.7, 5.9, -2.9],
    [4.9, -4.6, 5.9, -2.5],
    [5.0, -4.3, 6.0, -1.4],
    [5.0, -3.0, 6.0, -0.5],
    [5.1, -2.2, 6.0, -0.2],
    [5.2, -2.7, 6.0, -0.3],
    [5.6, -1.4, 6.0, -1.0],
    [5.8, 0.0, 6.0, -0.6],
    [-0.5, -5.3, 5.2, -4.2],
    [-0.3, -5.2, 5.3, -3.9],
    [0.1, -5.2, 5.4, -3.5],
    [0.5, -5.1, 5.6, -2.6],
    [2.55, -4.1, 5.75, -1.75],
    [4.6, -3.1, 5.9, -0.9],
    [4.8, -2.4, 6.0, -0.9],
    [5.0, 0.4, 6.0, -1.5],
    [5.1, 3.8, 6.0, -0.8],
];

/// How a lateral displacement becomes rolling radii.
#[derive(Clone, Debug, PartialEq)]
pub enum RadiusDifference {
    /// Equivalent conicity λ: each wheel's radius changes by ±λ u_y.
    Conicity(f64),
    /// Δr(u_y) = r_outer − r_inner \[m\] over u_y \[m\], linear between the points, held beyond;
    /// each wheel's radius changes by ±Δr/2.
    Table(Vec<(f64, f64)>),
}

impl RadiusDifference {
    /// The change of the outer wheel's rolling radius at lateral displacement u_y \[m\] (the
    /// inner wheel's is its negative).
    #[inline]
    pub fn outer_change_m(&self, uy_m: f64) -> f64 {
        match self {
            RadiusDifference::Conicity(l) => l * uy_m,
            RadiusDifference::Table(p) => 0.5 * crate::interp::linear(p, uy_m),
        }
    }
}

/// The rolling-radius effect: displacement table and its conversion.
#[derive(Clone, Debug, PartialEq)]
pub struct RollingRadii {
    /// u_y \[m\] per axle, towards the outer rail positive.
    pub displacement: AxleTable,
    pub difference: RadiusDifference,
}

/// The curving effects of a scenario (`[curving]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Curving {
    /// e0, half the distance between the contact points of a wheelset \[m\].
    pub contact_half_distance_m: f64,
    /// Eq. 2: the rail speeds under inner and outer wheel.
    pub wheel_speed_difference: bool,
    pub rolling_radii: Option<RollingRadii>,
    /// Δφ_z \[rad\] per axle (eq. 7).
    pub misalignment: Option<AxleTable>,
    /// The lag of the traction force the tables are read at \[s\].
    pub traction_force_lag_s: f64,
}

/// The curving state of one wheel's contact at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelCurving {
    /// v_rail/v_T under the wheel: 1 ± e0/R with the wheel speed difference, else 1.
    pub rail_speed_ratio: f64,
    /// ΔR_wh \[m\].
    pub radius_change_m: f64,
    /// Δφ_z \[rad\].
    pub misalignment_rad: f64,
}

impl WheelCurving {
    /// Straight track, or every effect off.
    pub const NONE: WheelCurving = WheelCurving {
        rail_speed_ratio: 1.0,
        radius_change_m: 0.0,
        misalignment_rad: 0.0,
    };
}

/// Where a wheel runs, as the curving effects need it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveSite {
    /// Signed curvature [1/m], positive in a right-hand curve.
    pub curvature: f64,
    /// The fraction of the curve's full curvature (1 in the full curve, growing through the
    /// transitions).
    pub fraction: f64,
    /// Cant \[m\].
    pub cant_m: f64,
}

impl Curving {
    /// Whether any effect depends on the vehicle's traction force (and so needs its lag).
    pub fn needs_traction_force(&self) -> bool {
        self.rolling_radii
            .as_ref()
            .is_some_and(|r| r.displacement.depends_on_force())
            || self
                .misalignment
                .as_ref()
                .is_some_and(|m| m.depends_on_force())
    }

    /// Whether any effect tells the two wheels of a wheelset apart (the wheels must then have
    /// a side).
    pub fn needs_sides(&self) -> bool {
        self.wheel_speed_difference || self.rolling_radii.is_some()
    }

    /// The effective lateral acceleration a_q = v² |κ| − g e/(2 e0) [m/s²] (seed 000 eq. 3).
    #[inline]
    pub fn lateral_acceleration(&self, speed_mps: f64, site: CurveSite, g: f64) -> f64 {
        speed_mps * speed_mps * site.curvature.abs()
            - g * site.cant_m / (2.0 * self.contact_half_distance_m)
    }

    /// The curving state of a wheel of axle `axle` (0-based) on the outer rail (`Some(true)`),
    /// the inner (`Some(false)`) or standing for both wheels (`None`), at axle speed v [m/s]
    /// and traction force F \[N\] of its vehicle.
    #[inline]
    pub fn wheel(
        &self,
        axle: usize,
        outer: Option<bool>,
        site: CurveSite,
        speed_mps: f64,
        force_n: f64,
        g: f64,
    ) -> WheelCurving {
        if site.curvature == 0.0 {
            return WheelCurving::NONE;
        }
        let kappa = site.curvature.abs();
        let sign = match outer {
            Some(true) => 1.0,
            Some(false) => -1.0,
            None => 0.0,
        };
        let second = |t: &AxleTable| match t.second_axis {
            SecondAxis::Speed => speed_mps.abs(),
            SecondAxis::LateralAcceleration => self.lateral_acceleration(speed_mps, site, g),
        };
        let rail_speed_ratio = if self.wheel_speed_difference {
            1.0 + sign * self.contact_half_distance_m * kappa
        } else {
            1.0
        };
        let radius_change_m = match &self.rolling_radii {
            Some(r) if sign != 0.0 => {
                let t = &r.displacement;
                let uy = t.value(axle, kappa, site.fraction, second(t), force_n);
                sign * r.difference.outer_change_m(uy)
            }
            _ => 0.0,
        };
        let misalignment_rad = match &self.misalignment {
            Some(t) => t.value(axle, kappa, site.fraction, second(t), force_n),
            None => 0.0,
        };
        WheelCurving {
            rail_speed_ratio,
            radius_change_m,
            misalignment_rad,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const FULL: CurveSite = CurveSite {
        curvature: 1.0 / 300.0,
        fraction: 1.0,
        cant_m: 0.0,
    };

    #[test]
    fn fig6_table_reads_the_paper_at_its_points_and_between() {
        let t = AxleTable::seed000_fig6();
        let v = |kmh: f64| kmh / 3.6;
        // 125 kN, 30 km/h: 5.2, -4.1, 6.0, -1.7 mm.
        for (k, mm) in [5.2, -4.1, 6.0, -1.7].into_iter().enumerate() {
            assert_relative_eq!(t.value(k, 1.0 / 300.0, 1.0, v(30.0), 125e3), mm * 1e-3);
        }
        // Midway between 100 and 125 kN at 10 km/h, axle 2: (-4.2 - 4.6)/2.
        assert_relative_eq!(
            t.value(1, 1.0 / 300.0, 1.0, v(10.0), 112.5e3),
            -4.4e-3,
            max_relative = 1e-12
        );
        // Held beyond the ends, zero on straight track, scaled in a transition.
        assert_relative_eq!(t.value(0, 1.0 / 300.0, 1.0, 0.0, 50e3), 5.4e-3);
        assert_eq!(t.value(0, 0.0, 0.0, v(30.0), 125e3), 0.0);
        assert_relative_eq!(t.value(0, 1.0 / 600.0, 0.5, v(10.0), 100e3), 2.7e-3);
        // An axle the table does not give stays centred.
        assert_eq!(t.value(4, 1.0 / 300.0, 1.0, v(30.0), 125e3), 0.0);
    }

    #[test]
    fn a_radius_axis_interpolates_in_curvature_from_zero() {
        // Two radii given in decreasing curvature order; one force, one speed.
        let t = AxleTable::new(
            &[600.0, 300.0],
            vec![0.0],
            SecondAxis::Speed,
            vec![0.0],
            vec![Some(vec![2.0, 4.0])],
        )
        .unwrap();
        assert_relative_eq!(t.value(0, 1.0 / 300.0, 1.0, 5.0, 0.0), 4.0);
        assert_relative_eq!(t.value(0, 1.0 / 600.0, 1.0, 5.0, 0.0), 2.0);
        assert_relative_eq!(t.value(0, 1.0 / 1200.0, 1.0, 5.0, 0.0), 1.0);
        assert_relative_eq!(t.value(0, 1.0 / 100.0, 1.0, 5.0, 0.0), 4.0);
        assert!(matches!(
            AxleTable::new(
                &[300.0],
                vec![0.0],
                SecondAxis::Speed,
                vec![0.0],
                vec![Some(vec![])]
            ),
            Err(TableError::WrongLength {
                axle: 1,
                expected: 1,
                found: 0
            })
        ));
    }

    /// Eq. 2: v_outer/v_T = 1 + e0/R, v_inner/v_T = 1 − e0/R; eq. 3 with cant.
    #[test]
    fn wheel_speeds_and_lateral_acceleration() {
        let c = Curving {
            contact_half_distance_m: 0.75,
            wheel_speed_difference: true,
            rolling_radii: Some(RollingRadii {
                displacement: AxleTable::seed000_fig6(),
                difference: RadiusDifference::Conicity(0.2),
            }),
            misalignment: None,
            traction_force_lag_s: 0.5,
        };
        let out = c.wheel(0, Some(true), FULL, 30.0 / 3.6, 125e3, 9.81);
        let inn = c.wheel(0, Some(false), FULL, 30.0 / 3.6, 125e3, 9.81);
        assert_relative_eq!(out.rail_speed_ratio, 1.0 + 0.75 / 300.0);
        assert_relative_eq!(inn.rail_speed_ratio, 1.0 - 0.75 / 300.0);
        assert_relative_eq!(out.radius_change_m, 0.2 * 5.2e-3);
        assert_relative_eq!(inn.radius_change_m, -0.2 * 5.2e-3);
        let canted = CurveSite {
            cant_m: 0.1,
            ..FULL
        };
        assert_relative_eq!(
            c.lateral_acceleration(20.0, canted, 9.81),
            400.0 / 300.0 - 9.81 * 0.1 / 1.5
        );
        let straight = CurveSite {
            curvature: 0.0,
            fraction: 0.0,
            cant_m: 0.0,
        };
        assert_eq!(
            c.wheel(0, Some(true), straight, 10.0, 1e5, 9.81),
            WheelCurving::NONE
        );
        let table = RadiusDifference::Table(vec![(-0.01, -0.004), (0.01, 0.004)]);
        assert_relative_eq!(table.outer_change_m(0.005), 0.001);
    }
}

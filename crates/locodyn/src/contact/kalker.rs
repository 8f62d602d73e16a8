//! Kalker's linear-theory creep coefficients C11, C22, C23 (Kalker 1990, Table E.3), with the
//! interpolation that CONTACT uses (subroutine `linrol` of `src/m_hertz.f90`, reference §2.2):
//! linear in g = min(a/b, b/a) between the rows g = 0.1 … 1.0, then quadratic Lagrange
//! interpolation of 1/C through ν = 0, 0.25, 0.5; below g = 0.101 the asymptotes of the same
//! routine. The C23 entry at a/b = 0.8, ν = 0.25 is 1.25 (the monotone value of m_hertz.f90,
//! not the 1.15 of `usetab_table.f90`).

use std::f64::consts::PI;

/// C11, C22, C23 at ν = 0, 0.25, 0.5 for g = 0.1, …, 1.0, case a ≤ b (g = a/b).
#[allow(clippy::approx_constant)] // 3.14 is a table value, not π
const A_LE_B: [[[f64; 3]; 3]; 10] = [
    [
        [2.51, 3.31, 4.85],
        [2.51, 2.52, 2.53],
        [0.334, 0.473, 0.731],
    ],
    [
        [2.59, 3.37, 4.81],
        [2.59, 2.63, 2.66],
        [0.483, 0.603, 0.809],
    ],
    [
        [2.68, 3.44, 4.80],
        [2.68, 2.75, 2.81],
        [0.607, 0.715, 0.889],
    ],
    [
        [2.78, 3.53, 4.82],
        [2.78, 2.88, 2.98],
        [0.720, 0.823, 0.977],
    ],
    [[2.88, 3.62, 4.83], [2.88, 3.01, 3.14], [0.827, 0.929, 1.07]],
    [[2.98, 3.72, 4.91], [2.98, 3.14, 3.31], [0.930, 1.03, 1.18]],
    [[3.09, 3.81, 4.97], [3.09, 3.28, 3.48], [1.03, 1.14, 1.29]],
    [[3.19, 3.91, 5.05], [3.19, 3.41, 3.65], [1.13, 1.25, 1.40]],
    [[3.29, 4.01, 5.12], [3.29, 3.54, 3.82], [1.23, 1.36, 1.51]],
    [[3.40, 4.12, 5.20], [3.40, 3.67, 3.98], [1.33, 1.47, 1.63]],
];

/// The same for a > b (g = b/a), rows g = 0.1, …, 0.9; the row g = 1 is the circle above.
const A_GT_B: [[[f64; 3]; 3]; 9] = [
    [[10.7, 11.7, 12.9], [10.7, 12.8, 16.0], [12.2, 14.6, 18.0]],
    [[6.96, 7.78, 8.82], [6.96, 8.14, 9.79], [5.72, 6.63, 7.89]],
    [[5.57, 6.34, 7.34], [5.57, 6.40, 7.51], [3.79, 4.32, 5.01]],
    [[4.84, 5.57, 6.57], [4.84, 5.48, 6.31], [2.88, 3.24, 3.70]],
    [[4.37, 5.10, 6.11], [4.37, 4.90, 5.56], [2.35, 2.62, 2.96]],
    [[4.06, 4.78, 5.80], [4.06, 4.50, 5.04], [2.01, 2.23, 2.50]],
    [[3.82, 4.54, 5.58], [3.82, 4.21, 4.67], [1.76, 1.95, 2.18]],
    [[3.65, 4.36, 5.42], [3.65, 3.99, 4.39], [1.58, 1.75, 1.94]],
    [[3.51, 4.22, 5.30], [3.51, 3.81, 4.16], [1.44, 1.59, 1.77]],
];

/// Kalker's creep coefficients of a contact patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalkerCoefficients {
    pub c11: f64,
    pub c22: f64,
    pub c23: f64,
}

/// Quadratic Lagrange interpolation of 1/C through ν = 0, 0.25, 0.5.
fn in_nu(c: [f64; 3], nu: f64) -> f64 {
    let inv = 8.0 * (nu - 0.25) * (nu - 0.5) / c[0] - 16.0 * (nu - 0.5) * nu / c[1]
        + 8.0 * nu * (nu - 0.25) / c[2];
    1.0 / inv
}

fn row(a_le_b: bool, i: usize) -> &'static [[f64; 3]; 3] {
    // Row index i = 1..=10 stands for g = i/10.
    if a_le_b || i == 10 {
        &A_LE_B[i - 1]
    } else {
        &A_GT_B[i - 1]
    }
}

impl KalkerCoefficients {
    /// The coefficients for the semi-axes ratio a/b (a in the rolling direction) and
    /// Poisson's ratio ν (0 ≤ ν ≤ 0.5).
    pub fn new(a_over_b: f64, nu: f64) -> KalkerCoefficients {
        let a_le_b = a_over_b <= 1.0;
        let g = if a_le_b { a_over_b } else { 1.0 / a_over_b };
        if g < 0.101 {
            return Self::asymptotic(a_le_b, g, nu);
        }
        let i = ((10.0 * g - 0.005) as usize).clamp(1, 9);
        let f = 10.0 * g - i as f64;
        let (r0, r1) = (row(a_le_b, i), row(a_le_b, i + 1));
        let c = |k: usize| {
            let mut v = [0.0; 3];
            for (j, vj) in v.iter_mut().enumerate() {
                *vj = (1.0 - f) * r0[k][j] + f * r1[k][j];
            }
            in_nu(v, nu)
        };
        KalkerCoefficients {
            c11: c(0),
            c22: c(1),
            c23: c(2),
        }
    }

    /// Asymptotes for g < 0.101 (CONTACT m_hertz.f90).
    fn asymptotic(a_le_b: bool, g: f64, nu: f64) -> KalkerCoefficients {
        if a_le_b {
            KalkerCoefficients {
                c11: PI * PI / (4.0 * (1.0 - nu)),
                c22: PI * PI / 4.0,
                c23: PI * g.sqrt() / (3.0 * (1.0 - nu)) * (1.0 + nu * ((16.0 / g).ln() - 5.0)),
            }
        } else {
            let lam = (16.0 / (g * g)).ln();
            let l4 = 3.0 - 4.0f64.ln();
            let d = (1.0 - nu) * lam + 2.0 * nu;
            KalkerCoefficients {
                c11: 2.0 * PI / ((lam - 2.0 * nu) * g) * (1.0 + l4 / (lam - 2.0 * nu)),
                c22: 2.0 * PI / g * (1.0 + (1.0 - nu) * l4 / d) / d,
                c23: 2.0 * PI / (3.0 * g.powf(1.5) * ((1.0 - nu) * lam - 2.0 + 4.0 * nu)),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Interpolated values of reference §2.2 (CONTACT scheme applied to the table).
    #[test]
    fn interpolated_reference_values() {
        for (ab, nu, c11, c22, c23) in [
            (0.5, 0.28, 3.7335, 3.0256, 0.9435),
            (0.5, 0.25, 3.6200, 3.0100, 0.9290),
            (1.0, 0.25, 4.1200, 3.6700, 1.4700),
            (1.0, 0.30, 4.3000, 3.7285, 1.5003),
            (0.7, 0.30, 3.9964, 3.3192, 1.1662),
            (1.5, 0.30, 4.7960, 4.3969, 2.0881),
            (2.0, 0.28, 5.2037, 4.9715, 2.6566),
            (0.5, 0.30, 3.8130, 3.0361, 0.9535),
            (2.0, 0.30, 5.2751, 5.0202, 2.6816),
        ] {
            let k = KalkerCoefficients::new(ab, nu);
            assert_relative_eq!(k.c11, c11, max_relative = 2e-4);
            assert_relative_eq!(k.c22, c22, max_relative = 2e-4);
            assert_relative_eq!(k.c23, c23, max_relative = 2e-4);
        }
    }

    #[test]
    fn table_rows_are_reproduced_at_nu_quarter() {
        let k = KalkerCoefficients::new(0.8, 0.25);
        assert_relative_eq!(k.c23, 1.25, max_relative = 1e-12);
        let k = KalkerCoefficients::new(1.0 / 0.3, 0.25);
        assert_relative_eq!(k.c11, 6.34, max_relative = 1e-12);
    }

    #[test]
    fn asymptotes_join_the_first_rows() {
        // At g = 0.1 the asymptotes and the rows g = 0.1 of the table agree within 6 %.
        for a_le_b in [true, false] {
            let s = KalkerCoefficients::asymptotic(a_le_b, 0.1, 0.25);
            let r = row(a_le_b, 1);
            for (got, want) in [(s.c11, r[0][1]), (s.c22, r[1][1]), (s.c23, r[2][1])] {
                assert_relative_eq!(got, want, max_relative = 0.06);
            }
        }
    }
}

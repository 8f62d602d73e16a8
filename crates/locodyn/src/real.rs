//! The scalar type of the right-hand side.
//!
//! Every model writes its equations once, generic over [`Real`], and is evaluated either with
//! `f64` (integration) or with the forward-mode dual number [`num_dual::Dual64`] (exact
//! Jacobian-vector products for the implicit solvers and the steady-state Newton solve), so no
//! Jacobian is written by hand and none can disagree with the model.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

use num_dual::{Dual64, DualNum, DualSVec64};

/// A real number, or a real number carrying a directional derivative.
pub trait Real:
    Copy
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + From<f64>
    + 'static
{
    /// The value without its derivative part; use it for branching only.
    fn re(self) -> f64;
    fn sqrt(self) -> Self;
    fn exp(self) -> Self;
    fn ln(self) -> Self;
    fn atan(self) -> Self;
    fn tanh(self) -> Self;
    /// The logistic function 1 / (1 + e^(-x)) = (1 + tanh(x/2)) / 2, with one exponential
    /// where tanh takes an expm1 and more.
    fn logistic(self) -> Self;
    fn abs(self) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn powi(self, n: i32) -> Self;
    fn zero() -> Self {
        Self::from(0.0)
    }
    /// Whether `self cmp other` holds, for a branch: the models branch on values through
    /// this (or [`Real::is_gt`] and its kin), so that a traced evaluation (`codegen`) records
    /// the answer as a guard.
    fn compare(self, cmp: Cmp, other: Self) -> bool {
        cmp.holds(self.re(), other.re())
    }
    /// Whether self > other, for a branch (see [`Real::compare`]).
    fn is_gt(self, other: Self) -> bool {
        self.compare(Cmp::Gt, other)
    }
    /// Whether self ≥ other, for a branch (see [`Real::compare`]).
    fn is_ge(self, other: Self) -> bool {
        self.compare(Cmp::Ge, other)
    }
    /// Whether self < other, for a branch (see [`Real::compare`]).
    fn is_lt(self, other: Self) -> bool {
        self.compare(Cmp::Lt, other)
    }
    /// Whether self ≤ other, for a branch (see [`Real::compare`]).
    fn is_le(self, other: Self) -> bool {
        self.compare(Cmp::Le, other)
    }
    /// Whether self = other, for a branch (see [`Real::compare`]).
    fn is_eq(self, other: Self) -> bool {
        self.compare(Cmp::Eq, other)
    }
    /// `then` where `a cmp b` holds, else `otherwise` (with its derivative): a choice that a
    /// traced evaluation keeps without a branch, for values that may fall either way from one
    /// evaluation to the next.
    fn select(cmp: Cmp, a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        if cmp.holds(a.re(), b.re()) {
            then
        } else {
            otherwise
        }
    }
    /// [`Real::select`] of values computed only when chosen: a branch for f64 and the duals,
    /// both computed and chosen between for a traced evaluation.
    fn select_with(
        cmp: Cmp,
        a: Self,
        b: Self,
        then: impl FnOnce() -> Self,
        otherwise: impl FnOnce() -> Self,
    ) -> Self {
        if cmp.holds(a.re(), b.re()) {
            then()
        } else {
            otherwise()
        }
    }
}

impl Real for f64 {
    #[inline]
    fn re(self) -> f64 {
        self
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn atan(self) -> Self {
        f64::atan(self)
    }
    #[inline]
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    #[inline]
    fn logistic(self) -> Self {
        // e^(-x) overflows to +inf for x < -709, giving 0 as it should.
        1.0 / (1.0 + (-self).exp())
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
}

/// [`Real`] for num-dual's forward-mode duals (one direction, [`Dual64`], or several,
/// [`DualDirections`]): the elementary functions are num-dual's, tanh and the logistic are
/// formed from the real part's value (num-dual forms tanh from exponentials, which overflow to
/// NaN for |x| > 354), abs takes the sign of the real part.
macro_rules! real_for_dual {
    ($([$($generics:tt)*] $dual:ty),* $(,)?) => {$(
        impl<$($generics)*> Real for $dual {
            #[inline]
            fn re(self) -> f64 {
                self.re
            }
            #[inline]
            fn sqrt(self) -> Self {
                DualNum::sqrt(&self)
            }
            #[inline]
            fn exp(self) -> Self {
                DualNum::exp(&self)
            }
            #[inline]
            fn ln(self) -> Self {
                DualNum::ln(&self)
            }
            #[inline]
            fn atan(self) -> Self {
                DualNum::atan(&self)
            }
            #[inline]
            fn tanh(self) -> Self {
                let t = self.re.tanh();
                Self::new(t, self.eps * (1.0 - t * t))
            }
            #[inline]
            fn logistic(self) -> Self {
                let l = Real::logistic(self.re);
                Self::new(l, self.eps * (l * (1.0 - l)))
            }
            #[inline]
            fn abs(self) -> Self {
                if self.re < 0.0 {
                    -self
                } else {
                    self
                }
            }
            #[inline]
            fn sin(self) -> Self {
                DualNum::sin(&self)
            }
            #[inline]
            fn cos(self) -> Self {
                DualNum::cos(&self)
            }
            #[inline]
            fn powi(self, n: i32) -> Self {
                DualNum::powi(&self, n)
            }
        }
    )*};
}

real_for_dual!([] Dual64, [const N: usize] DualSVec64<N>);

/// Directions of [`DualDirections`]: the Jacobian-vector products one right-hand side gives.
pub const DIRECTIONS: usize = 4;

/// A dual number with [`DIRECTIONS`] directions at once (num-dual's `DualSVec64`): one
/// right-hand side gives as many Jacobian-vector products, so the linearly implicit driver
/// renews a Jacobian of c colours in ⌈c / 4⌉ evaluations instead of c. The models' per-call
/// work (their dispatch, loops and bookkeeping) is then shared by the directions. A direction
/// left at none (num-dual's `Derivative` of `None`) costs no arithmetic, as for a constant.
pub type DualDirections = DualSVec64<DIRECTIONS>;

/// The larger of two values (the derivative of the one chosen).
#[inline]
pub fn max<S: Real>(a: S, b: S) -> S {
    S::select(Cmp::Ge, a, b, a, b)
}

/// The smaller of two values (the derivative of the one chosen).
#[inline]
pub fn min<S: Real>(a: S, b: S) -> S {
    S::select(Cmp::Le, a, b, a, b)
}

/// A comparison of two values, as a branch asks it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    Gt,
    Ge,
    Lt,
    Le,
    Eq,
}

impl Cmp {
    /// The comparison in f64 (false whenever an operand is NaN).
    #[inline]
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Eq => a == b,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<S: Real>(x: S) -> S {
        (x * x).tanh() + x.exp() * 2.0 - (x + 1.0).ln() + x.atan() / x.sqrt() + (x * 3.0).logistic()
    }

    #[test]
    fn logistic_is_the_shifted_tanh_and_finite_far_out() {
        for x in [-30.0, -2.5, -0.1, 0.0, 1e-9, 0.7, 4.0, 30.0] {
            let tanh_form = 0.5 * (1.0 + (0.5 * x).tanh());
            assert!((Real::logistic(x) - tanh_form).abs() < 2e-16, "{x}");
        }
        let l = Real::logistic(Dual64::new(-1e6, 1.0));
        assert_eq!((l.re, l.eps), (0.0, 0.0));
        let l = Real::logistic(Dual64::new(1e6, 1.0));
        assert_eq!((l.re, l.eps), (1.0, 0.0));
    }

    #[test]
    fn dual_tanh_is_finite_for_large_arguments() {
        let t = Real::tanh(Dual64::new(800.0, 1.0));
        assert_eq!(t.re, 1.0);
        assert_eq!(t.eps, 0.0);
        let t = Real::tanh(Dual64::new(-1e6, 1.0));
        assert_eq!((t.re, t.eps), (-1.0, 0.0));
    }

    /// Each direction of the multi-direction dual is the Dual64 derivative along it, to the
    /// bit, through every function of the trait (and a direction left at none is zero).
    #[test]
    fn each_direction_is_the_single_dual_one() {
        let g = |x: DualDirections, y: DualDirections| {
            f(x) * y + (x * y).sin().abs() - y.cos().powi(3) + (x - y * 2.0).tanh()
        };
        let (x0, y0) = (0.7, -0.3);
        let seeded = |re: f64, i: usize| DualDirections::from(re).derivative(i);
        let both = g(seeded(x0, 0), seeded(y0, 1));
        let gx = |x: Dual64, y: Dual64| {
            f(x) * y + (x * y).sin().abs() - y.cos().powi(3) + (x - y * 2.0).tanh()
        };
        let along_x = gx(Dual64::new(x0, 1.0), Dual64::from(y0));
        let along_y = gx(Dual64::from(x0), Dual64::new(y0, 1.0));
        let eps = both.eps.0.expect("a derivative");
        assert_eq!(both.re, along_x.re);
        assert_eq!(eps[0], along_x.eps);
        assert_eq!(eps[1], along_y.eps);
        assert_eq!((eps[2], eps[3]), (0.0, 0.0));
        assert!(g(DualDirections::from(x0), DualDirections::from(y0))
            .eps
            .0
            .is_none());
    }

    #[test]
    fn dual_derivative_matches_central_difference() {
        let x0 = 0.7;
        let d = f(Dual64::new(x0, 1.0));
        let h = 1e-6;
        let fd = (f(x0 + h) - f(x0 - h)) / (2.0 * h);
        assert!((d.re - f(x0)).abs() < 1e-15);
        assert!((d.eps - fd).abs() < 1e-8, "{} vs {}", d.eps, fd);
    }
}

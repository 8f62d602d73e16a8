//! The Jacobian's sparsity pattern by dependency tracing: the right-hand side, written once
//! generic over its scalar ([`Real`]), is evaluated in a scalar that carries beside its value
//! the set of states it depends on. Entry (i, j) is in the pattern when state j is in the set
//! of f_i. One evaluation a probe state finds the whole pattern, in a time that grows with the
//! number of entries; probing with a NaN direction per column (what diffsol does, and what
//! `tests/sparsity.rs` does as the independent check) takes one evaluation a state and column,
//! n² work: 2.2 s for the 6001 states of a locomotive with 999 wagons.
//!
//! The pattern is structural: an operation's result depends on all its operands, whatever their
//! values (a product with a zero factor included), so it holds the NaN probe's pattern at the
//! same state. Branches are taken on the values, as in the f64 and dual evaluations, so a
//! dependence that only another branch shows is found by evaluating at several probe states
//! ([`System::sparsity_probe_states`]) and taking the union.

use std::cell::RefCell;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

use crate::real::Real;
use crate::sim::system::{Inputs, System};

/// The dependency sets of one trace, stored end to end; set 0 is the empty set and set k + 1
/// the state k alone, so that a state's value needs no set of its own.
struct Sets {
    /// Set s is `items[start[s]..start[s + 1]]`, sorted.
    start: Vec<usize>,
    items: Vec<u32>,
}

impl Sets {
    fn reset(&mut self, states: usize) {
        self.start.clear();
        self.items.clear();
        self.start.push(0);
        self.start.push(0);
        for k in 0..states {
            self.items.push(k as u32);
            self.start.push(self.items.len());
        }
    }

    fn get(&self, s: u32) -> &[u32] {
        &self.items[self.start[s as usize]..self.start[s as usize + 1]]
    }

    /// The union of sets a and b, without a new set when one holds the other.
    fn union(&mut self, a: u32, b: u32) -> u32 {
        if a == b || b == 0 {
            return a;
        }
        if a == 0 {
            return b;
        }
        let (ra, rb) = (self.start[a as usize], self.start[b as usize]);
        let (ea, eb) = (self.start[a as usize + 1], self.start[b as usize + 1]);
        let begin = self.items.len();
        let (mut i, mut j) = (ra, rb);
        while i < ea && j < eb {
            let (x, y) = (self.items[i], self.items[j]);
            self.items.push(x.min(y));
            i += usize::from(x <= y);
            j += usize::from(y <= x);
        }
        self.items.extend_from_within(i..ea);
        self.items.extend_from_within(j..eb);
        let merged = self.items.len() - begin;
        if merged == ea - ra {
            self.items.truncate(begin);
            return a;
        }
        if merged == eb - rb {
            self.items.truncate(begin);
            return b;
        }
        self.start.push(self.items.len());
        (self.start.len() - 2) as u32
    }
}

thread_local! {
    /// The sets of the trace running on this thread ([`jacobian_entries`] resets them).
    static SETS: RefCell<Sets> = const {
        RefCell::new(Sets {
            start: Vec::new(),
            items: Vec::new(),
        })
    };
}

/// A value with the set of states it depends on (an index into this thread's [`Sets`]).
#[derive(Clone, Copy, Debug)]
struct Traced {
    re: f64,
    set: u32,
}

fn union(a: u32, b: u32) -> u32 {
    SETS.with_borrow_mut(|s| s.union(a, b))
}

impl From<f64> for Traced {
    fn from(re: f64) -> Self {
        Traced { re, set: 0 }
    }
}

/// An operation on two values depends on what either depends on; with a number, on what the
/// value depends on.
macro_rules! traced_binary {
    ($($op:ident $f:ident),*) => {$(
        impl $op for Traced {
            type Output = Traced;
            fn $f(self, b: Traced) -> Traced {
                Traced { re: self.re.$f(b.re), set: union(self.set, b.set) }
            }
        }
        impl $op<f64> for Traced {
            type Output = Traced;
            fn $f(self, b: f64) -> Traced {
                Traced { re: self.re.$f(b), set: self.set }
            }
        }
    )*};
}

traced_binary!(Add add, Sub sub, Mul mul, Div div);

impl AddAssign for Traced {
    fn add_assign(&mut self, b: Traced) {
        *self = *self + b;
    }
}

impl SubAssign for Traced {
    fn sub_assign(&mut self, b: Traced) {
        *self = *self - b;
    }
}

impl Neg for Traced {
    type Output = Traced;
    fn neg(self) -> Traced {
        Traced {
            re: -self.re,
            set: self.set,
        }
    }
}

/// A function of one value depends on what the value depends on.
macro_rules! traced_unary {
    ($($f:ident),*) => {$(
        fn $f(self) -> Self {
            Traced { re: Real::$f(self.re), set: self.set }
        }
    )*};
}

impl Real for Traced {
    fn re(self) -> f64 {
        self.re
    }
    traced_unary!(sqrt, exp, ln, atan, tanh, logistic, abs, sin, cos);
    fn powi(self, n: i32) -> Self {
        Traced {
            re: self.re.powi(n),
            set: self.set,
        }
    }
}

/// The entries (i, j) of ∂f/∂y with i in `rows` and j in `columns`, sorted by row and column:
/// the union over the `probes` of the dependencies of f_i(t, y) on y_j, with the system's
/// inputs held at `inputs`.
pub fn jacobian_entries(
    system: &System,
    t: f64,
    inputs: &Inputs,
    probes: &[Vec<f64>],
    rows: usize,
    columns: usize,
) -> Vec<(usize, usize)> {
    let n = system.len();
    let mut entries = Vec::new();
    let mut dy = vec![Traced::from(0.0); n];
    for p in probes {
        SETS.with_borrow_mut(|s| s.reset(n));
        let y: Vec<Traced> = p
            .iter()
            .enumerate()
            .map(|(k, &re)| Traced {
                re,
                set: k as u32 + 1,
            })
            .collect();
        system.rhs(t, &y, inputs, &mut dy);
        SETS.with_borrow(|s| {
            for (i, d) in dy.iter().enumerate().take(rows) {
                entries.extend(
                    s.get(d.set)
                        .iter()
                        .map(|&j| j as usize)
                        .filter(|&j| j < columns)
                        .map(|j| (i, j)),
                );
            }
        });
    }
    // Free the trace's sets: a long train's can take megabytes.
    SETS.with_borrow_mut(|s| {
        s.start = Vec::new();
        s.items = Vec::new();
    });
    entries.sort_unstable();
    entries.dedup();
    entries
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traced(re: f64, k: u32) -> Traced {
        Traced { re, set: k + 1 }
    }

    fn deps(x: Traced) -> Vec<u32> {
        SETS.with_borrow(|s| s.get(x.set).to_vec())
    }

    #[test]
    fn sets_are_unions_of_the_operands_and_reused_when_one_holds_the_other() {
        SETS.with_borrow_mut(|s| s.reset(4));
        let (a, b, c) = (traced(1.0, 0), traced(2.0, 2), traced(3.0, 3));
        let ab = a * b;
        assert_eq!(deps(ab), vec![0, 2]);
        assert_eq!(ab.re, 2.0);
        let abc = (ab + c.exp()) / 2.0 - a;
        assert_eq!(deps(abc), vec![0, 2, 3]);
        let before = SETS.with_borrow(|s| s.start.len());
        // ab and a are inside abc: no new set.
        let again = abc * ab - a.sin();
        assert_eq!(again.set, abc.set);
        assert_eq!(SETS.with_borrow(|s| s.start.len()), before);
        // A constant depends on nothing, and a product with zero still on its factor.
        assert!(deps(Traced::from(5.0)).is_empty());
        assert_eq!(deps(b * 0.0), vec![2]);
        assert_eq!(deps((c - c).abs().powi(2)), vec![3]);
        let mut acc = Traced::from(0.0);
        acc += c;
        acc -= a;
        assert_eq!(deps(acc), vec![0, 3]);
        assert_eq!(
            deps(-acc.sqrt().ln().atan().tanh().logistic().cos()),
            vec![0, 3]
        );
    }
}

//! SD1 written from ../shared/benchmarks/single-drive.md alone, independent of locodyn: the
//! equations, the steady start and the combined-correction controller. The cross-check
//! (tests/sd1_crosscheck.rs) integrates them at 10 µs as its reference; the `sd1_loop` bench
//! (benches/solvers.rs) runs them with one step per sample as the bound of hand-written code.
//! Each of the two uses a part of this module.
#![allow(dead_code)]

pub const J: [f64; 5] = [240.0, 40.0, 40.0, 110.0, 110.0];
pub const K: [f64; 4] = [5.0e6, 2.0e7, 5.0e6, 8.0e6];
pub const C: [f64; 4] = [2.0e3, 5.0e2, 2.0e3, 2.0e2];
pub const I_GEAR: f64 = 3.65;
pub const M: f64 = 150_000.0;
pub const F_RES: f64 = 52_000.0;
pub const R: f64 = 0.625;
pub const Q: f64 = 105_000.0;
const A_SEMI: f64 = 6.0e-3;
const G: f64 = 8.0e10;
const C11: f64 = 4.12;
/// The sample period of the controller [s].
pub const TS: f64 = 1e-3;
/// The torque demand r F_res / i [N m], steady at t = 0.
pub const T_DEM: f64 = R * F_RES / I_GEAR;
/// The states: φ1..φ5, ω1..ω5, x, v.
pub const N: usize = 12;

pub fn mu0(t: f64) -> f64 {
    if t < 2.0 {
        0.40
    } else if t < 2.05 {
        0.40 - 0.15 * (t - 2.0) / 0.05
    } else if t < 4.0 {
        0.25
    } else if t < 4.05 {
        0.25 + 0.15 * (t - 4.0) / 0.05
    } else {
        0.40
    }
}

/// The SD1 contact force of one wheel, as printed in the benchmark.
pub fn force(w: f64, v: f64, mu_0: f64) -> f64 {
    let s = w / v;
    let mu = mu_0 * (0.6 * (-0.6 * w.abs()).exp() + 0.4);
    let eps = G * std::f64::consts::PI * A_SEMI * A_SEMI * C11 * s.abs() / (4.0 * Q * mu);
    s.signum()
        * (2.0 * Q * mu / std::f64::consts::PI)
        * (eps / (1.0 + eps * eps) + (0.4 * eps).atan())
}

/// The steady slip velocity at v0: the smaller root of 2 F = F_res, by bisection on the rising
/// branch.
pub fn steady_slip(v0: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 0.01f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if 2.0 * force(mid * v0, v0, 0.4) < F_RES {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi) * v0
}

/// What one evaluation of [`rhs`] gives beside the derivative: the wheels' slip velocities and
/// forces and the couplings' torques, for the recording.
pub struct Outputs {
    pub slips_mps: [f64; 2],
    pub forces_n: [f64; 2],
    pub torques_nm: [f64; 4],
}

/// The derivative at state y with the held motor torque tm.
pub fn rhs(t: f64, y: &[f64; N], tm: f64, dy: &mut [f64; N]) -> Outputs {
    let (phi, om) = (&y[0..5], &y[5..10]);
    let v = y[11];
    let mut mm = [0.0; 4];
    for k in 0..4 {
        mm[k] = K[k] * (phi[k] - phi[k + 1]) + C[k] * (om[k] - om[k + 1]);
    }
    let slips = [om[3] * R - v, om[4] * R - v];
    let f4 = force(slips[0], v, mu0(t));
    let f5 = force(slips[1], v, mu0(t));
    dy[..5].copy_from_slice(om);
    dy[5] = (I_GEAR * tm - mm[0]) / J[0];
    dy[6] = (mm[0] - mm[1]) / J[1];
    dy[7] = (mm[1] - mm[2]) / J[2];
    dy[8] = (mm[2] - mm[3] - R * f4) / J[3];
    dy[9] = (mm[3] - R * f5) / J[4];
    dy[10] = v;
    dy[11] = (f4 + f5 - F_RES) / M;
    Outputs {
        slips_mps: slips,
        forces_n: [f4, f5],
        torques_nm: mm,
    }
}

/// The steady start: v = 60 km/h, every ω at the steady slip, the twists carrying the torques.
pub fn initial_state() -> [f64; N] {
    let v0 = 50.0 / 3.0;
    let om0 = (v0 + steady_slip(v0)) / R;
    let mut y = [0.0; N];
    let twists = [
        R * F_RES / K[0],
        R * F_RES / K[1],
        R * F_RES / K[2],
        R * F_RES / 2.0 / K[3],
    ];
    y[4] = 0.0;
    y[3] = twists[3];
    y[2] = y[3] + twists[2];
    y[1] = y[2] + twists[1];
    y[0] = y[1] + twists[0];
    for k in 0..5 {
        y[5 + k] = om0;
    }
    y[11] = v0;
    y
}

/// The Jacobian ∂f/∂y at (t, y): the couplings exactly, the contact's dF/dw and dF/dv by central
/// differences of step h.
pub fn jacobian(t: f64, y: &[f64; N], h: f64) -> [[f64; N]; N] {
    let mut a = [[0.0; N]; N];
    for k in 0..5 {
        a[k][5 + k] = 1.0;
    }
    a[10][11] = 1.0;
    for k in 0..4 {
        // M_k = K (φk − φk+1) + C (ωk − ωk+1) acts −M_k on node k and +M_k on node k+1.
        for (node, sign) in [(k, -1.0), (k + 1, 1.0)] {
            a[5 + node][k] += sign * K[k] / J[node];
            a[5 + node][k + 1] -= sign * K[k] / J[node];
            a[5 + node][5 + k] += sign * C[k] / J[node];
            a[5 + node][5 + k + 1] -= sign * C[k] / J[node];
        }
    }
    let (v, mu) = (y[11], mu0(t));
    for wheel in [3, 4] {
        let w = y[5 + wheel] * R - v;
        let dfdw = (force(w + h, v, mu) - force(w - h, v, mu)) / (2.0 * h);
        let dfdv_at_w = (force(w, v + h, mu) - force(w, v - h, mu)) / (2.0 * h);
        // F(w(ω, v), v) with w = ω r − v: ∂F/∂ω = r dF/dw, ∂F/∂v = −dF/dw + ∂F/∂v|_w.
        let (fo, fv) = (R * dfdw, -dfdw + dfdv_at_w);
        a[5 + wheel][5 + wheel] -= R * fo / J[wheel];
        a[5 + wheel][11] -= R * fv / J[wheel];
        a[11][5 + wheel] += fo / M;
        a[11][11] += fv / M;
    }
    a
}

#[derive(Clone, Copy, PartialEq, Debug)]
pub enum State {
    Normal,
    Reduce,
    Hold,
    Recover(usize),
}

/// The combined-correction controller of the benchmark, sampled every [`TS`].
pub struct Controller {
    pub state: State,
    pub torque_command_nm: f64,
    reduction_rate: f64,
    torque_ref: f64,
    acceleration: f64,
    last_speed: Option<f64>,
    hold_count: u64,
    /// The samples at which an episode began (NORMAL → REDUCE) [s].
    pub episodes: Vec<f64>,
    pub reduce_entries: usize,
}

impl Controller {
    pub fn new(reduction_rate: f64) -> Controller {
        Controller {
            state: State::Normal,
            torque_command_nm: T_DEM,
            reduction_rate,
            torque_ref: T_DEM,
            acceleration: 0.0,
            last_speed: None,
            hold_count: 0,
            episodes: Vec::new(),
            reduce_entries: 0,
        }
    }

    /// One sample at t: the circumferential speed u = ω1 r against the ground speed v; the
    /// torque command held until the next sample.
    pub fn sample(&mut self, t: f64, u: f64, v: f64) -> f64 {
        const TARGETS: [f64; 3] = [0.80, 0.95, 1.0];
        const RATES: [f64; 3] = [3000.0, 1500.0, 600.0];
        let up = self.last_speed.unwrap_or(u);
        self.acceleration += TS / (0.01 + TS) * ((u - up) / TS - self.acceleration);
        self.last_speed = Some(u);
        let det = self.acceleration > 0.5 || u - v > 1.0;
        let (tref, rd) = (self.torque_ref, self.reduction_rate);
        // Enter a recovery stage, skipping the reached ones.
        let enter = |to: State, tcmd: f64| {
            let mut to = to;
            while let State::Recover(i) = to {
                if tcmd < TARGETS[i] * tref {
                    break;
                }
                to = if i < 2 {
                    State::Recover(i + 1)
                } else {
                    State::Normal
                };
            }
            to
        };
        let tcmd = &mut self.torque_command_nm;
        match self.state {
            State::Normal => {
                if det {
                    self.torque_ref = *tcmd;
                    self.state = State::Reduce;
                    self.episodes.push(t);
                    self.reduce_entries += 1;
                    *tcmd = (*tcmd - rd * TS).max(0.0);
                } else {
                    *tcmd = T_DEM;
                }
            }
            State::Reduce => {
                if det {
                    *tcmd = (*tcmd - rd * TS).max(0.0);
                } else {
                    self.state = State::Hold;
                    self.hold_count = 1;
                }
            }
            State::Hold => {
                if det {
                    self.state = State::Reduce;
                    self.reduce_entries += 1;
                    *tcmd = (*tcmd - rd * TS).max(0.0);
                } else {
                    self.hold_count += 1;
                    if self.hold_count >= 100 {
                        self.state = enter(State::Recover(0), *tcmd);
                    }
                }
            }
            State::Recover(i) => {
                if det {
                    self.state = State::Reduce;
                    self.reduce_entries += 1;
                    *tcmd = (*tcmd - rd * TS).max(0.0);
                } else {
                    *tcmd = (*tcmd + RATES[i] * TS).min(TARGETS[i] * tref);
                    if *tcmd >= TARGETS[i] * tref {
                        let next = if i < 2 {
                            State::Recover(i + 1)
                        } else {
                            State::Normal
                        };
                        self.state = enter(next, *tcmd);
                    }
                }
            }
        }
        if self.state == State::Normal {
            *tcmd = T_DEM;
        }
        *tcmd
    }
}

//! The fixed-step driver (`solver.method = "rk4"`): the classic fourth-order Runge-Kutta
//! method, every segment between controller samples and breakpoints cut into equal steps no
//! longer than `solver.step`, so a 1 kHz controller at a 1 ms step costs one step per sample
//! and nothing to restart. Output between step ends and the stop events come from the cubic
//! Hermite interpolant of the step (third order, as a dense output). No error control: the
//! method is for cases whose fastest mode lies in its stability region at that step (docs/kernel.md
//! says how to check it); a state that leaves it grows without bound and the run stops with the
//! state named, keeping what it recorded.

use std::ops::ControlFlow;

use super::{Book, Failure, Loop, Outcome, Progress, Setup, SolverStats, StopReason};
use crate::sim::system::{V, X};

/// A one-step method with fixed steps, driven by [`Loop::drive_fixed`].
pub(super) trait Stepper {
    /// One step from (t0, y), where the derivative is f0 = f(t0, y), to t1: the state at t1
    /// into `y1`. An error stops the run with its message.
    fn step(
        &mut self,
        lp: &Loop,
        t0: f64,
        t1: f64,
        y: &[f64],
        f0: &[f64],
        y1: &mut [f64],
    ) -> Result<(), String>;

    /// A discontinuity of the right-hand side (a breakpoint of the line or the schedule) at
    /// the start of the next step.
    fn discontinuity(&mut self) {}

    /// The linear-solver setups so far (for the statistics).
    fn factorisations(&self) -> usize {
        0
    }
}

/// The classic fourth-order Runge-Kutta method.
pub(super) struct Rk4 {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    pub(super) fn new(n: usize) -> Rk4 {
        Rk4 {
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
        }
    }
}

impl Stepper for Rk4 {
    fn step(
        &mut self,
        lp: &Loop,
        t0: f64,
        t1: f64,
        y: &[f64],
        k1: &[f64],
        y1: &mut [f64],
    ) -> Result<(), String> {
        let h = t1 - t0;
        axpy(&mut self.tmp, y, 0.5 * h, k1);
        lp.eval(t0 + 0.5 * h, &self.tmp, &mut self.k2);
        axpy(&mut self.tmp, y, 0.5 * h, &self.k2);
        lp.eval(t0 + 0.5 * h, &self.tmp, &mut self.k3);
        axpy(&mut self.tmp, y, h, &self.k3);
        lp.eval(t1, &self.tmp, &mut self.k4);
        for (i, out) in y1.iter_mut().enumerate() {
            *out = y[i] + h / 6.0 * (k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        Ok(())
    }
}

/// The buffers of the driver (allocated once).
struct Stages {
    /// f at the step's start and end, for the interpolant (f1 when it is needed).
    f0: Vec<f64>,
    f1: Vec<f64>,
    y1: Vec<f64>,
    dense: Vec<f64>,
}

/// out = y + a k.
pub(super) fn axpy(out: &mut [f64], y: &[f64], a: f64, k: &[f64]) {
    for ((o, y), k) in out.iter_mut().zip(y).zip(k) {
        *o = y + a * k;
    }
}

/// The cubic Hermite interpolant at fraction s of a step of length h from (y0, f0) to (y1, f1).
fn hermite(y0: &[f64], f0: &[f64], y1: &[f64], f1: &[f64], h: f64, s: f64, out: &mut [f64]) {
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    for (i, o) in out.iter_mut().enumerate() {
        *o = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
    }
}

impl Loop<'_> {
    /// dy = f(t, y) with the held inputs: by the compiled right-hand side where there is
    /// one and its guards hold (the same derivative to the bit), else by the general one
    /// ([`crate::codegen::InRun`] gives it up after repeated guard failures).
    pub(super) fn eval(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.rhs_count.set(self.rhs_count.get() + 1);
        let inputs = self.inputs.borrow();
        if let Some(compiled) = self.compiled {
            if compiled
                .borrow_mut()
                .eval(t, &inputs, |code, p| code.eval(y, p, dy))
            {
                self.compiled_count.set(self.compiled_count.get() + 1);
                return;
            }
        }
        self.system.rhs(t, y, &inputs, dy);
    }

    /// The stop-event functions (distance, speed) at y, positive before the event.
    fn events(&self, setup: &Setup, y: &[f64]) -> [f64; 2] {
        let sc = setup.sc;
        let v0 = setup.y0[V];
        [
            sc.stop
                .distance_m
                .map_or(1.0, |d| d - (y[X] - setup.x_start)),
            sc.stop
                .speed_mps
                .map_or(1.0, |s| if v0 <= s { s - y[V] } else { y[V] - s }),
        ]
    }

    pub(super) fn drive_fixed<S: Stepper>(
        &self,
        setup: &Setup,
        book: &mut Book,
        progress: &mut dyn FnMut(f64) -> ControlFlow<()>,
        stepper: &mut S,
    ) -> Outcome {
        let (controllers, rec, log) = (
            &mut *book.controllers,
            &mut *book.recorder,
            &mut *book.transitions,
        );
        let n = self.system.len();
        let h_max = setup.sc.solver.fixed_step_s;
        let mut y = setup.y0.to_vec();
        let mut st = Stages {
            f0: vec![0.0; n],
            f1: vec![0.0; n],
            y1: vec![0.0; n],
            dense: vec![0.0; n],
        };
        let tol = |t: f64| 1e-9 * t.abs().max(1.0);
        // Without a stop on distance or speed the event functions are constants: not asked.
        let stop_events = setup.sc.stop.distance_m.is_some() || setup.sc.stop.speed_mps.is_some();
        let (mut t, mut bp_index, mut steps, mut restarts) = (0.0, 0, 0usize, 0usize);
        let mut progress = Progress::new(progress);
        let stop = 'outer: loop {
            while bp_index < self.time_bps.len() && self.time_bps[bp_index] <= t + tol(t) {
                bp_index += 1;
                stepper.discontinuity();
            }
            let t_next = self
                .time_bps
                .get(bp_index)
                .copied()
                .unwrap_or(f64::INFINITY)
                .min(controllers.next_sample_time())
                .min(self.stop_time);
            let span = t_next - t;
            let m = ((span / h_max) - 1e-9).ceil().max(1.0) as usize;
            let h = span / m as f64;
            let t_seg = t;
            for j in 0..m {
                if steps >= setup.sc.solver.max_steps {
                    break 'outer StopReason::Failure(Failure {
                        time_s: t,
                        state: None,
                        message: format!(
                            "more than solver.max_steps = {} steps",
                            setup.sc.solver.max_steps
                        ),
                    });
                }
                let t0 = t_seg + j as f64 * h;
                let t1 = if j + 1 == m { t_next } else { t0 + h };
                // A grid point at the step's start (after the controllers' update at a
                // sample) is recorded with the derivative the step begins with.
                if (rec.next_time() - t0).abs() <= tol(t0) {
                    st.f0.copy_from_slice(self.record(rec, controllers, t0, &y));
                    rec.next_index += 1;
                    self.rhs_count.set(self.rhs_count.get() + 1);
                } else {
                    self.eval(t0, &y, &mut st.f0);
                }
                if let Err(message) = stepper.step(self, t0, t1, &y, &st.f0, &mut st.y1) {
                    break 'outer StopReason::Failure(Failure {
                        time_s: t0,
                        state: None,
                        message,
                    });
                }
                steps += 1;
                if let Some(f) = self.check_finite(&st.y1, t1) {
                    break 'outer StopReason::Failure(f);
                }
                // A stop event inside the step: bisection on the interpolant.
                let crossed = if stop_events {
                    let (g0, g1) = (self.events(setup, &y), self.events(setup, &st.y1));
                    (0..2).find(|&k| g0[k] > 0.0 && g1[k] <= 0.0)
                } else {
                    None
                };
                if let Some(k) = crossed {
                    self.eval(t1, &st.y1, &mut st.f1);
                    let (mut a, mut b) = (0.0, 1.0);
                    for _ in 0..60 {
                        let s = 0.5 * (a + b);
                        hermite(&y, &st.f0, &st.y1, &st.f1, h, s, &mut st.dense);
                        if self.events(setup, &st.dense)[k] > 0.0 {
                            a = s;
                        } else {
                            b = s;
                        }
                    }
                    let te = t0 + b * h;
                    self.record_fixed(rec, controllers, &y, &mut st, h, t0, te);
                    hermite(&y, &st.f0, &st.y1, &st.f1, h, b, &mut st.dense);
                    y.copy_from_slice(&st.dense);
                    t = te;
                    break 'outer if k == 0 {
                        StopReason::Distance
                    } else {
                        StopReason::Speed
                    };
                }
                // The grid points inside the step, from its interpolant (one at its end is the
                // next step's start).
                let limit = t1 - tol(t1);
                if rec.next_time() <= limit {
                    self.eval(t1, &st.y1, &mut st.f1);
                    while rec.next_time() <= limit {
                        let tr = rec.next_time();
                        hermite(&y, &st.f0, &st.y1, &st.f1, h, (tr - t0) / h, &mut st.dense);
                        self.record(rec, controllers, tr, &st.dense);
                        rec.next_index += 1;
                    }
                }
                y.copy_from_slice(&st.y1);
                // The clock is read every 256 steps only: at a 1 kHz controller reading it at
                // every sample cost 2 % of the loop. Inside the segment, so that a run whose
                // segments are long (no controller) reports and can be stopped too.
                if steps % 256 == 0 && progress.asks_to_stop(t1) {
                    t = t1;
                    break 'outer StopReason::Interrupted;
                }
            }
            t = t_next;
            if t >= self.stop_time - tol(self.stop_time) {
                break StopReason::Time;
            }
            controllers.sample_due(t, &y, log);
            controllers.update_inputs(&mut self.inputs.borrow_mut());
            restarts += 1;
        };
        let final_time = match stop {
            StopReason::Time => self.stop_time,
            _ => t,
        };
        if rec
            .last_time()
            .is_none_or(|lt| lt < final_time - tol(final_time))
            && y.iter().all(|v| v.is_finite())
        {
            self.record(rec, controllers, final_time, &y);
        }
        Outcome {
            stop,
            final_time,
            final_state: y,
            stats: SolverStats {
                steps,
                rejected_steps: 0,
                rhs_evaluations: 0,
                compiled_evaluations: 0,
                jacobian_vector_products: 0,
                linear_solver_setups: stepper.factorisations(),
                restarts,
            },
        }
    }

    /// Records the grid points of a step up to t_end from its interpolant (f1 already in
    /// `st.f1`).
    #[allow(clippy::too_many_arguments)]
    fn record_fixed(
        &self,
        rec: &mut super::Recorder,
        controllers: &super::Controllers,
        y0: &[f64],
        st: &mut Stages,
        h: f64,
        t0: f64,
        t_end: f64,
    ) {
        while rec.next_time() <= t_end {
            let tr = rec.next_time();
            hermite(y0, &st.f0, &st.y1, &st.f1, h, (tr - t0) / h, &mut st.dense);
            self.record(rec, controllers, tr, &st.dense);
            rec.next_index += 1;
        }
    }
}

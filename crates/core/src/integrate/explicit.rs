//! `dopri5` from `ode_solvers` as a [`Stepper`]: Dormand-Prince 5(4) with its own
//! 4th-order dense output and its stiffness detection (Hairer's test on the last two
//! stages). In a run the right-hand side is Eq. (C.1) of one phase.
//!
//! `ode_solvers` owns its loop and integrates whole intervals, so the stepper runs it in
//! chunks of at most [`CHUNK`] steps (and no more than the step budget left), stopping it
//! through `solout`, buffers the chunk's accepted steps and hands them out one at a time,
//! interpolating on the chunk's dense output. The next chunk restarts from the last state
//! and step size; memory stays flat however long the run.
//!
//! The state is a stack vector (`SVector<f64, N>`, one instantiation per state count of
//! [`Layout`](crate::problem::Layout)): with a heap `DVector` every stage, every step's
//! dense-output coefficients and every interpolated sample allocated, which cost more
//! than the right-hand side itself.
//!
//! The last step of a chunk carries the chunk's verdict: [`Verdict::Stiff`] when the
//! stiffness test fired, [`Verdict::Stalled`] when a full chunk advanced less than
//! [`STALL_SHARE`] of the span. The stepper itself carries on explicitly when stepped
//! again; the `auto` wrapper switches instead.
//!
//! Only `Dopri5` is offered from this crate: its `Dop853` uses a wrong node for
//! time-dependent right-hand sides (upstream issue, fix unmerged), and every kinematic
//! phase here depends on `t`.

use super::stepper::{Counts, Rhs, Span, Step, StepError, Stepper, Verdict};
use crate::problem::MAX_STATES;
use crate::scenario::Method;
use ode_solvers::continuous_output_model::ContinuousOutputModel;
use ode_solvers::dop_shared::{IntegrationError, OutputType};
use ode_solvers::{Dopri5, SVector, System};
use std::cell::Cell;

/// Steps per chunk handed to `ode_solvers`.
pub const CHUNK: usize = 512;

/// A full chunk that advances less than this share of its span counts as a stall (steps
/// per unit time exploding).
pub const STALL_SHARE: f64 = 0.01;

/// Stiffness test interval (`ode_solvers` default 1000): tested early so `auto` switches
/// after a few hundred steps rather than a few thousand.
const N_STIFF: u32 = 100;

/// Runs `f` with a dopri5 stepper for `span`.
pub fn with_stepper<R>(span: &Span<'_>, f: impl FnOnce(&mut dyn Stepper) -> R) -> Result<R, StepError> {
    Ok(f(&mut *boxed(span)?))
}

/// A dopri5 stepper for `span`, sized for its state count.
pub fn boxed<'a>(span: &Span<'a>) -> Result<Box<dyn Stepper + 'a>, StepError> {
    // One instantiation per state count a layout can have: 1 mechanical state and the
    // 4 quadratures that every phase has, up to MAX_STATES.
    const _: () = assert!(MAX_STATES == 10);
    Ok(match span.y0.len() {
        5 => Box::new(Dopri5Stepper::<5>::new(span)),
        6 => Box::new(Dopri5Stepper::<6>::new(span)),
        7 => Box::new(Dopri5Stepper::<7>::new(span)),
        8 => Box::new(Dopri5Stepper::<8>::new(span)),
        9 => Box::new(Dopri5Stepper::<9>::new(span)),
        10 => Box::new(Dopri5Stepper::<10>::new(span)),
        n => {
            let message = format!("built for 5 to {MAX_STATES} states, not {n}");
            return Err(StepError::Failed { method: Method::Dopri5, t: span.t0, message });
        }
    })
}

/// The right-hand side as `ode_solvers` sees it, with the chunk's accepted steps.
struct Chunk<'r, 'a, const N: usize> {
    rhs: Rhs<'a>,
    evals: &'r Cell<u64>,
    steps: &'r mut Vec<(f64, SVector<f64, N>)>,
    stop_after: usize,
}

impl<const N: usize> System<f64, SVector<f64, N>> for Chunk<'_, '_, N> {
    fn system(&self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.evals.set(self.evals.get() + 1);
        (self.rhs)(t, y.as_slice(), dy.as_mut_slice());
    }

    fn solout(&mut self, t: f64, y: &SVector<f64, N>, _dy: &SVector<f64, N>) -> bool {
        self.steps.push((t, *y));
        self.steps.len() >= self.stop_after
    }
}

struct Dopri5Stepper<'a, const N: usize> {
    rhs: Rhs<'a>,
    t1: f64,
    span: f64,
    rtol: f64,
    atol: f64,
    /// End of the last step handed out, and the state there.
    t: f64,
    y: SVector<f64, N>,
    /// Step size to start the next chunk with (0: `ode_solvers` chooses).
    h: f64,
    /// The current chunk: start, accepted steps, dense output, the next step to hand out.
    chunk_start: f64,
    steps: Vec<(f64, SVector<f64, N>)>,
    dense: ContinuousOutputModel<f64, SVector<f64, N>>,
    next: usize,
    /// What the chunk's end says: its verdict, or the failure to report after its steps.
    chunk_end: Result<Verdict, StepError>,
    counts: Counts,
}

impl<'a, const N: usize> Dopri5Stepper<'a, N> {
    fn new(span: &Span<'a>) -> Self {
        Dopri5Stepper {
            rhs: span.rhs,
            t1: span.t1,
            span: span.t1 - span.t0,
            rtol: span.rtol,
            atol: span.atol,
            t: span.t0,
            y: SVector::<f64, N>::from_column_slice(&span.y0),
            h: 0.0,
            chunk_start: span.t0,
            steps: Vec::new(),
            dense: ContinuousOutputModel::new(),
            next: 0,
            chunk_end: Ok(Verdict::Continue),
            counts: Counts::default(),
        }
    }

    /// Integrates the next chunk from the current state.
    fn run_chunk(&mut self, budget: u64) {
        let limit = CHUNK.min(budget.max(1) as usize);
        let evals = Cell::new(0);
        self.steps.clear();
        self.next = 0;
        self.chunk_start = self.t;
        let sys = Chunk { rhs: self.rhs, evals: &evals, steps: &mut self.steps, stop_after: limit };
        let mut solver = Dopri5::from_param(
            sys,
            self.t,
            self.t1,
            0.0,
            self.y,
            self.rtol,
            self.atol,
            0.9,
            0.04,
            0.2,
            10.0,
            self.span,
            self.h,
            u32::MAX,
            N_STIFF,
            OutputType::Continuous,
        );
        self.dense = ContinuousOutputModel::new();
        let result = solver.integrate_with_continuous_output_model(&mut self.dense);
        drop(solver);
        // Rejected steps are known from a chunk that ended normally only.
        if let Ok(stats) = &result {
            self.counts.rejected += stats.rejected_steps as u64;
        }
        self.counts.rhs_evals += evals.get();
        self.chunk_end = match result {
            Ok(_) => Ok(Verdict::Continue),
            Err(IntegrationError::StiffnessDetected { .. }) => Ok(Verdict::Stiff),
            Err(IntegrationError::StepSizeUnderflow { x }) => {
                Err(StepError::StepSizeTooSmall { method: Method::Dopri5, t: x })
            }
            // ode_solvers' own cap (u32::MAX attempts) cannot bind before `solout` stops a
            // chunk; the driver checks the run's budgets after every step.
            Err(IntegrationError::MaxNumStepReached { .. }) => Ok(Verdict::Continue),
        };
    }
}

impl<const N: usize> Stepper for Dopri5Stepper<'_, N> {
    fn step(&mut self, budget: u64) -> Result<Step, StepError> {
        if self.next == self.steps.len() {
            // The failure that ended the last chunk comes after its steps were booked.
            if let Err(e) = &self.chunk_end {
                return Err(e.clone());
            }
            if self.t >= self.t1 {
                let message = "stepped again after reaching the stop time".to_string();
                return Err(StepError::Failed { method: Method::Dopri5, t: self.t, message });
            }
            self.run_chunk(budget);
            if self.steps.is_empty() {
                // A failure of the chunk itself, else no progress at all. (The stiffness
                // test needs N_STIFF accepted steps of the chunk, so it never fires here.)
                return Err(match &self.chunk_end {
                    Err(e) => e.clone(),
                    Ok(_) => StepError::StepSizeTooSmall { method: Method::Dopri5, t: self.chunk_start },
                });
            }
        }
        let (t, y) = self.steps[self.next];
        let t_prev = self.t;
        self.next += 1;
        self.t = t;
        self.y = y;
        let mut verdict = Verdict::Continue;
        if self.next == self.steps.len() {
            self.h = t - t_prev;
            verdict = match self.chunk_end {
                // The failure comes with the next call.
                Err(_) => Verdict::Continue,
                Ok(_) if t >= self.t1 => Verdict::Reached,
                Ok(Verdict::Stiff) => Verdict::Stiff,
                Ok(_) if self.steps.len() >= CHUNK && (t - self.chunk_start) < STALL_SHARE * self.span => {
                    Verdict::Stalled
                }
                Ok(v) => v,
            };
        }
        Ok(Step { t_prev, t, method: Method::Dopri5, switched: false, verdict })
    }

    fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        if let Some(v) = self.dense.evaluate(t) {
            out.copy_from_slice(v.as_slice());
        }
    }

    fn state(&self) -> &[f64] {
        self.y.as_slice()
    }

    fn stats(&self) -> Counts {
        self.counts
    }
}

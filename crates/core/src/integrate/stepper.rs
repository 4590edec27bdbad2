//! The interface between the driver and an integration backend: a [`Stepper`] takes one
//! accepted step at a time of `dy/dt = f(t, y)` between two stop times (for a run, `f` is
//! the right-hand side of Eq. (C.1) of one phase), interpolates inside the step it took,
//! and counts its work.
//!
//! The driver owns the loop: it asks for a step, checks the state, books the budget,
//! samples the grid on [`Stepper::interpolate`] and records the step, then asks again
//! until a step reports [`Verdict::Reached`]. A backend knows nothing of phases, grids,
//! budgets or sinks; everything it needs is in a [`Span`].

use crate::scenario::Method;

/// The right-hand side `f(t, y, dy)`: writes `dy/dt` at `(t, y)` into `dy`.
pub type Rhs<'a> = &'a dyn Fn(f64, &[f64], &mut [f64]);

/// What a stepper integrates: `dy/dt = rhs(t, y)` from `(t0, y0)` to the stop time `t1`.
#[derive(Clone)]
pub struct Span<'a> {
    /// The right-hand side.
    pub rhs: Rhs<'a>,
    /// Start time in s.
    pub t0: f64,
    /// Stop time in s (integrated exactly up to, never past).
    pub t1: f64,
    /// State at `t0`.
    pub y0: Vec<f64>,
    /// Relative tolerance, every component.
    pub rtol: f64,
    /// Absolute tolerance, every component (state units).
    pub atol: f64,
    /// Accepted plus rejected steps the run may still take when the stepper is built
    /// (a backend with its own step cap sets it to this).
    pub budget: u64,
}

/// What the method says after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Nothing to report; there is more to integrate.
    Continue,
    /// The method's stiffness test fired: an implicit method would do better from here.
    Stiff,
    /// The steps stopped making progress (steps per unit time exploding).
    Stalled,
    /// The step ended at the stop time: the span is done.
    Reached,
}

/// One accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Start of the step in s.
    pub t_prev: f64,
    /// End of the step in s; [`Stepper::state`] is the state there.
    pub t: f64,
    /// The method that took it.
    pub method: Method,
    /// True on the first step after a wrapper switched methods.
    pub switched: bool,
    /// What the method says after it.
    pub verdict: Verdict,
}

/// A stepper's counts so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counts {
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations (finite-difference Jacobian evaluations included).
    pub rhs_evals: u64,
    /// Method switches (wrappers only).
    pub switches: u64,
}

impl std::ops::Add for Counts {
    type Output = Counts;
    fn add(self, o: Counts) -> Counts {
        Counts {
            rejected: self.rejected + o.rejected,
            rhs_evals: self.rhs_evals + o.rhs_evals,
            switches: self.switches + o.switches,
        }
    }
}

/// Why a stepper could not take its next step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StepError {
    /// The step size fell below what the method (or double precision) resolves.
    #[error("{method}: step size too small at t = {t} s")]
    StepSizeTooSmall {
        /// The method.
        method: Method,
        /// Time in s.
        t: f64,
    },
    /// Any other failure of the method (Newton iterations, error-test failures, setup).
    #[error("{method} failed at t = {t} s: {message}")]
    Failed {
        /// The method.
        method: Method,
        /// Time in s.
        t: f64,
        /// The backend's own message.
        message: String,
    },
}

/// One integration backend, seen one accepted step at a time.
pub trait Stepper {
    /// Takes the next accepted step. `budget` is the number of accepted plus rejected steps
    /// the run may still take; a backend that computes steps in batches sizes them by it.
    /// Not to be called again after a step reported [`Verdict::Reached`].
    fn step(&mut self, budget: u64) -> Result<Step, StepError>;

    /// Writes the state at `t`, which lies inside the last step (ends included), into
    /// `out`. Where the backend has no interpolant at `t`, `out` is left as it is.
    fn interpolate(&mut self, t: f64, out: &mut [f64]);

    /// The state at the end of the last step (at `t0` before the first).
    fn state(&self) -> &[f64];

    /// The counts as the step records show them: a backend may book some of its work
    /// late (see [`Stepper::settle`]).
    fn stats(&self) -> Counts;

    /// Books whatever the backend counts late and returns the final counts; called once,
    /// when the driver is done with the stepper (after the last step or a failure).
    fn settle(&mut self) -> Counts {
        self.stats()
    }
}

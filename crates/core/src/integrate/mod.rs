//! The driver: integrates a [`Problem`](crate::problem::Problem) phase by phase, between
//! stop times, with the chosen method, and streams samples, accepted steps and events to
//! a [`Sink`].
//!
//! * Samples lie on the uniform grid `t_k = k / rate`, `k = 0..=floor(duration · rate)`,
//!   each computed from the solver's own dense output; a grid point that falls on an event
//!   gets the state after the jump.
//! * Every accepted step is reported separately ([`StepRecord`]).
//! * `auto` starts each phase with `dopri5` and switches to `bdf` from the current state
//!   when `dopri5` reports stiffness or its steps stop making progress.
//! * A run never hangs and never loses what it produced: step and wall-clock budgets, a
//!   cancel flag, and checks of every accepted state end it with a [`RunError`] naming the
//!   time and the state, after every sample up to that point has been written.
//!
//! The driver (`driver.rs`) owns the loop for every method; the backends (`explicit.rs`,
//! `implicit.rs`, and `auto.rs` around the two) are steppers behind the trait in
//! `stepper.rs` and import nothing from the driver (`docs/architecture-integrators.md`).

mod auto;
mod driver;
mod explicit;
mod implicit;
mod sink;
mod stepper;
#[cfg(test)]
mod stepper_tests;

pub use driver::run;
pub use sink::{Flow, NullSink, Sink, Tee, VecSink};

use crate::problem::{Sample, Snapshot};
use crate::scenario::Method;
use std::fmt;
use std::io;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// One accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord {
    /// Time at the end of the step in s.
    pub t: f64,
    /// Step size in s.
    pub h: f64,
    /// Method that took it.
    pub method: Method,
    /// Right-hand-side evaluations so far (Jacobian evaluations included).
    pub rhs_evals: u64,
    /// Rejected steps so far.
    pub rejected: u64,
    /// True on the first step after `auto` switched methods.
    pub switched: bool,
}

/// Integrator statistics of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations (Jacobian evaluations by finite differences included).
    pub rhs_evals: u64,
    /// Times `auto` switched from the explicit to the stiff method.
    pub switches: u64,
    /// Phases integrated.
    pub phases: u64,
}

/// Run controls that are not part of the scenario.
#[derive(Debug, Clone, Default)]
pub struct Control {
    /// Set from outside (e.g. on SIGINT) to stop the run after the current step.
    pub cancel: Option<Arc<AtomicBool>>,
}

/// The state at a failure, for messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateReport {
    /// `l_M` in m.
    pub l_m: f64,
    /// `l_SE` in m.
    pub l_se: f64,
    /// `l_AE` in m.
    pub l_ae: f64,
    /// `dl_M/dt` in m/s.
    pub v_m: f64,
    /// `F_M` in N.
    pub f_m: f64,
    /// `q`.
    pub q: f64,
}

impl From<&Snapshot> for StateReport {
    fn from(s: &Snapshot) -> Self {
        StateReport { l_m: s.l_m, l_se: s.l_se, l_ae: s.l_ae, v_m: s.v_m, f_m: s.f_m, q: s.q }
    }
}

impl fmt::Display for StateReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "l_M = {:.6e} m, l_SE = {:.6e} m, l_AE = {:.6e} m, dl_M/dt = {:.6e} m/s, F_M = {:.6e} N, q = {:.4}",
            self.l_m, self.l_se, self.l_ae, self.v_m, self.f_m, self.q
        )
    }
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The step size fell below what double precision resolves.
    #[error("step size underflow at t = {t:.9} s ({method}); state: {state}")]
    StepSizeUnderflow {
        /// Time in s.
        t: f64,
        /// Method.
        method: Method,
        /// State.
        state: StateReport,
    },
    /// A state the model cannot represent (`docs/model.md`, "Impossible states"):
    /// `l_SE < 0`, `l_AE <= 0`, `l_M <= 0`, or a pushing muscle `F_M < 0`.
    #[error("{symbol} = {value:.6e} {unit} at t = {t:.9} s: {cause}; state: {state}")]
    ImpossibleState {
        /// `l_SE`, `l_AE`, `l_M` or `F_M`.
        symbol: &'static str,
        /// Time in s (the first time it happened, to the bisection's resolution).
        t: f64,
        /// The offending value (m or N).
        value: f64,
        /// Unit of `value`.
        unit: &'static str,
        /// The likely cause and a remedy.
        cause: String,
        /// State.
        state: StateReport,
    },
    /// The state stopped being finite.
    #[error("non-finite state at t = {t:.9} s; state: {state}")]
    NonFinite {
        /// Time in s.
        t: f64,
        /// State.
        state: StateReport,
    },
    /// Hatze's activation model left its range.
    #[error("activation_dynamics (hatze): l_AE / l_opt reached k = {k} at t = {t:.9} s; state: {state}")]
    HatzeRange {
        /// `k`.
        k: f64,
        /// Time in s.
        t: f64,
        /// State.
        state: StateReport,
    },
    /// `solver.max_steps` was used up.
    #[error("step budget solver.max_steps = {max_steps} used up at t = {t:.9} s; state: {state} (raise solver.max_steps or loosen solver.rtol)")]
    StepBudget {
        /// The budget.
        max_steps: u64,
        /// Time in s.
        t: f64,
        /// State.
        state: StateReport,
    },
    /// `solver.max_wall_time` was used up.
    #[error("wall-clock budget solver.max_wall_time = {limit} s used up at t = {t:.9} s; state: {state}")]
    WallBudget {
        /// The budget in s.
        limit: f64,
        /// Time in s.
        t: f64,
        /// State.
        state: StateReport,
    },
    /// The implicit solver failed (Newton iterations, too many error-test failures).
    #[error("{method} failed at t = {t:.9} s: {message}; state: {state}")]
    Solver {
        /// Method.
        method: Method,
        /// Time in s.
        t: f64,
        /// The solver's message.
        message: String,
        /// State.
        state: StateReport,
    },
    /// The cancel flag was set.
    #[error("interrupted at t = {t:.9} s")]
    Interrupted {
        /// Time in s.
        t: f64,
    },
    /// A sink's verdict ended the run (e.g. a steady state was reached; see [`Flow`]).
    #[error("stopped by an observer at t = {t:.9} s")]
    Stopped {
        /// Time in s.
        t: f64,
    },
    /// A sink failed to write.
    #[error("writing output: {0}")]
    Output(#[from] io::Error),
}

impl RunError {
    /// Simulation time at which the run stopped, where known.
    pub fn time(&self) -> Option<f64> {
        match self {
            RunError::StepSizeUnderflow { t, .. }
            | RunError::ImpossibleState { t, .. }
            | RunError::NonFinite { t, .. }
            | RunError::HatzeRange { t, .. }
            | RunError::StepBudget { t, .. }
            | RunError::WallBudget { t, .. }
            | RunError::Solver { t, .. }
            | RunError::Interrupted { t }
            | RunError::Stopped { t } => Some(*t),
            RunError::Output(_) => None,
        }
    }

    /// A short machine-readable kind.
    pub fn kind(&self) -> &'static str {
        match self {
            RunError::StepSizeUnderflow { .. } => "step_size_underflow",
            RunError::ImpossibleState { symbol: "l_AE" | "l_M", .. } => "length_collapse",
            RunError::ImpossibleState { symbol: "l_SE", .. } => "negative_se_length",
            RunError::ImpossibleState { .. } => "pushing_force",
            RunError::NonFinite { .. } => "non_finite_state",
            RunError::HatzeRange { .. } => "hatze_range",
            RunError::StepBudget { .. } => "step_budget",
            RunError::WallBudget { .. } => "wall_time_budget",
            RunError::Solver { .. } => "solver_failure",
            RunError::Interrupted { .. } => "interrupted",
            RunError::Stopped { .. } => "stopped",
            RunError::Output(_) => "output_error",
        }
    }
}

/// What a run produced besides its samples.
#[derive(Debug)]
pub struct Report {
    /// `Ok` when the run reached `duration`.
    pub outcome: Result<(), RunError>,
    /// Method requested.
    pub method: Method,
    /// Integrator statistics.
    pub stats: Stats,
    /// Samples written.
    pub samples: u64,
    /// Events handled.
    pub events: u64,
    /// The state where the run ended (at `duration`, or the last accepted state).
    pub last: Option<Sample>,
    /// Largest `|residual|` of the energy balance over the samples, in J.
    pub max_residual: f64,
    /// Largest magnitude among the balance terms over the samples, in J.
    pub max_energy_term: f64,
    /// Wall-clock time of the run in s (from the sink's `begin` to the end of the last
    /// step, `finish` excluded).
    pub wall_time_s: f64,
}

impl Report {
    /// Whether file outputs should appear: the run produced samples, and no output
    /// failed (a failed write leaves no file behind; a solver failure or an interrupt
    /// keeps every sample written before it).
    pub fn worth_keeping(&self) -> bool {
        self.samples > 0 && !matches!(self.outcome, Err(RunError::Output(_)))
    }

    /// This report with its outcome replaced by an output failure.
    pub fn failed_with(&self, e: io::Error) -> Report {
        Report { outcome: Err(RunError::Output(e)), ..*self }
    }

    /// Energy-balance residual relative to the largest balance term (0 when all are 0).
    pub fn relative_residual(&self) -> f64 {
        if self.max_energy_term > 0.0 {
            self.max_residual / self.max_energy_term
        } else {
            0.0
        }
    }
}

//! Why a run stopped early, with the state where it happened.

use crate::problem::Snapshot;
use crate::scenario::Method;
use std::fmt;
use std::io;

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

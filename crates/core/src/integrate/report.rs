//! What a run hands back: the accepted-step records, the integrator statistics and the
//! report of the whole run.

use super::error::RunError;
use crate::problem::Sample;
use crate::scenario::Method;
use std::io;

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

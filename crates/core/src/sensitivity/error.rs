//! Why a run with sensitivities cannot be made.

use crate::problem::SetupError;

/// Why a run with sensitivities cannot be made, or stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SensitivityError {
    /// The derivative with respect to this path cannot be computed exactly.
    #[error("sensitivity with respect to {path}: {reason}")]
    Unsupported {
        /// The scenario path asked for.
        path: String,
        /// Why not, and what is supported instead.
        reason: String,
    },
    /// A column asked for is not one of `COLUMNS`.
    #[error("column {name:?}: not a column of a run with sensitivities ({known})")]
    Column {
        /// The name asked for.
        name: String,
        /// The columns there are.
        known: String,
    },
    /// The problem cannot be set up (e.g. no initial equilibrium).
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The integration failed or was stopped.
    #[error("run with sensitivities stopped at t = {t} s: {message}")]
    Failed {
        /// Time in s.
        t: f64,
        /// What happened.
        message: String,
    },
}

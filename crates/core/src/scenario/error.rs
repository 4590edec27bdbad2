//! Why a scenario could not be loaded or edited.

use super::read::Issue;
use super::set::SetError;

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// Not JSON.
    #[error("not valid JSON at line {line}, column {column}: {message}")]
    Syntax {
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// Parser message.
        message: String,
    },
    /// JSON, but fields break the rules.
    #[error("{} problem(s) in the scenario:\n{}", .0.len(), .0.iter().map(|i| format!("  {i}")).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Issue>),
    /// A programmatic edit could not be applied to the JSON (see [`super::set`]).
    #[error(transparent)]
    Set(#[from] SetError),
}

//! The checked [`Scenario`]: the only way to get one is through the checker.
//!
//! Its fields are private. It is made by [`Scenario::from_json`] or
//! [`Scenario::from_value`], and changed only by edits that return a new scenario after
//! the whole checker has run again on the edited JSON ([`Scenario::edited`],
//! [`Scenario::with_sets`], [`Scenario::with`]), so a program that edits a scenario gets
//! the same errors, naming path, value and rule, as a user who wrote the file. What JSON
//! cannot say (a force or SE law written in Rust, the `Custom` variants of the law enums)
//! goes in through [`Scenario::with_muscle`]: the edit is kept with the scenario,
//! applied again after every later JSON edit, and followed by the checks between the
//! typed muscle and the protocol.

use super::check::{self, Checked};
use super::error::ScenarioError;
use super::options::{grid_count, Initial, OutputOptions, SolverOptions};
use super::protocol::Protocol;
use super::read;
use super::set;
use crate::model::activation::Drive;
use crate::model::Muscle;
use serde_json::Value;
use std::fmt;
use std::sync::Arc;

/// An edit of the typed muscle made in code (see [`Scenario::with_muscle`]).
#[derive(Clone)]
struct MuscleEdit(Arc<dyn Fn(&mut Muscle) + Send + Sync>);

impl fmt::Debug for MuscleEdit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("MuscleEdit(..)")
    }
}

/// A checked scenario: everything the run needs, every value in range.
#[derive(Debug, Clone)]
pub struct Scenario {
    name: String,
    description: Option<String>,
    duration: f64,
    muscle: Muscle,
    drive: Drive,
    protocol: Protocol,
    initial: Initial,
    solver: SolverOptions,
    output: OutputOptions,
    warnings: Vec<String>,
    resolved: Value,
    muscle_edits: Vec<MuscleEdit>,
}

impl Scenario {
    /// Checks a parsed scenario; all problems at once.
    pub fn from_value(v: &Value) -> Result<Self, ScenarioError> {
        Self::checked(v.clone(), Vec::new())
    }

    /// Parses and checks JSON text.
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        let v: Value = read::parse_json(text).map_err(|e| ScenarioError::Syntax {
            line: e.line,
            column: e.column,
            message: format!("{} = {}: {}", e.path, e.token.as_deref().unwrap_or("?"), e.rule),
        })?;
        Self::from_value(&v)
    }

    /// The one constructor: the checker on `resolved`, then the code edits of the muscle
    /// and the checks they need.
    fn checked(resolved: Value, muscle_edits: Vec<MuscleEdit>) -> Result<Self, ScenarioError> {
        let Checked { name, description, duration, mut muscle, drive, protocol, initial, solver, output, mut warnings } =
            check::scenario(&resolved).map_err(ScenarioError::Invalid)?;
        if !muscle_edits.is_empty() {
            for edit in &muscle_edits {
                (edit.0)(&mut muscle);
            }
            warnings = check::typed_cross_checks(&muscle, &protocol).map_err(ScenarioError::Invalid)?;
        }
        Ok(Scenario {
            name,
            description,
            duration,
            muscle,
            drive,
            protocol,
            initial,
            solver,
            output,
            warnings,
            resolved,
            muscle_edits,
        })
    }

    /// A new scenario: `edit` changes a copy of the resolved JSON, then the whole checker
    /// runs again (and any code edits of the muscle are applied again).
    pub fn edited(&self, edit: impl FnOnce(&mut Value)) -> Result<Self, ScenarioError> {
        let mut v = self.resolved.clone();
        edit(&mut v);
        Self::checked(v, self.muscle_edits.clone())
    }

    /// A new scenario with `PATH=VALUE` overrides applied in order, exactly as
    /// `sedof run --set` applies them (see [`set::apply`]), then checked again.
    pub fn with_sets<S: AsRef<str>>(&self, sets: &[S]) -> Result<Self, ScenarioError> {
        let mut v = self.resolved.clone();
        for s in sets {
            set::apply(&mut v, s.as_ref())?;
        }
        Self::checked(v, self.muscle_edits.clone())
    }

    /// A new scenario with the field at the dotted `path` set to `value` (no text round
    /// trip: a number arrives bit for bit), then checked again.
    pub fn with(&self, path: &str, value: impl Into<Value>) -> Result<Self, ScenarioError> {
        let mut v = self.resolved.clone();
        set::put(&mut v, path, value.into())?;
        Self::checked(v, self.muscle_edits.clone())
    }

    /// A new scenario whose typed muscle is changed by `edit` after the JSON checks: for
    /// what JSON cannot describe (laws written in Rust). The edit stays with the scenario
    /// and is applied again after every later JSON edit; the checks between the muscle and
    /// the protocol run again on the edited muscle. [`Scenario::resolved`] still shows the
    /// JSON muscle; [`Scenario::has_code_edits`] tells such scenarios apart.
    pub fn with_muscle(&self, edit: impl Fn(&mut Muscle) + Send + Sync + 'static) -> Result<Self, ScenarioError> {
        let mut edits = self.muscle_edits.clone();
        edits.push(MuscleEdit(Arc::new(edit)));
        Self::checked(self.resolved.clone(), edits)
    }

    /// Short name (used for default output names).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Free text.
    pub fn description(&self) -> Option<&str> {
        self.description.as_deref()
    }

    /// Run length in s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The muscle.
    pub fn muscle(&self) -> &Muscle {
        &self.muscle
    }

    /// Activation source.
    pub fn drive(&self) -> &Drive {
        &self.drive
    }

    /// Outer-end protocol.
    pub fn protocol(&self) -> &Protocol {
        &self.protocol
    }

    /// Initial state.
    pub fn initial(&self) -> Initial {
        self.initial
    }

    /// Integrator settings.
    pub fn solver(&self) -> SolverOptions {
        self.solver
    }

    /// Output settings.
    pub fn output(&self) -> OutputOptions {
        self.output
    }

    /// Warnings found while checking (e.g. lengthening beyond `B`).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The scenario as JSON after overrides and edits (what was run, code edits of the
    /// muscle aside).
    pub fn resolved(&self) -> &Value {
        &self.resolved
    }

    /// True when the muscle was changed in code ([`Scenario::with_muscle`]), so that
    /// [`Scenario::resolved`] does not describe it fully.
    pub fn has_code_edits(&self) -> bool {
        !self.muscle_edits.is_empty()
    }

    /// Number of samples on the output grid, `floor(duration · rate) + 1`.
    pub fn sample_count(&self) -> u64 {
        grid_count(self.duration, self.output.rate)
    }
}

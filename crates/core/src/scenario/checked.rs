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
use super::read::{self, Issue};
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
        let v: Value = read::parse_json(text).map_err(|e| {
            if e.duplicate_key {
                let value = format!("<line {}, column {}>", e.line, e.column);
                return ScenarioError::Invalid(vec![Issue { path: e.path, value, rule: e.rule }]);
            }
            ScenarioError::Syntax {
                line: e.line,
                column: e.column,
                message: format!("{} = {}: {}", e.path, e.token.as_deref().unwrap_or("?"), e.rule),
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{self, Control, VecSink};
    use crate::model::Closure;
    use crate::problem::Problem;
    use serde_json::json;

    fn base() -> Scenario {
        Scenario::from_value(&json!({
            "name": "edit", "duration": 0.1, "output": {"rate": 1000},
            "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
            "activation": 1.0,
            "protocol": {"type": "length_steps", "length": 0.06, "steps": [[0.05, -0.0005]]}
        }))
        .unwrap()
    }

    fn issues(e: ScenarioError) -> Vec<String> {
        match e {
            ScenarioError::Invalid(is) => is.iter().map(|i| i.to_string()).collect(),
            other => panic!("expected checker issues, got {other}"),
        }
    }

    #[test]
    fn a_refused_edit_names_field_value_and_rule() {
        let s = base();
        assert_eq!(issues(s.with("duration", -1.0).unwrap_err()), ["duration = -1.0: must be > 0"]);
        // The step at 0.05 s now lies after the end: the checker sees the whole scenario.
        let e = issues(s.with_sets(&["duration=0.02"]).unwrap_err());
        assert_eq!(e.len(), 1, "{e:?}");
        assert!(e[0].starts_with("protocol.steps.0.0 = 0.05: must be <= duration (0.02 s)"), "{e:?}");
        let e = issues(s.edited(|v| v["muscle"]["serial"]["stiffness"] = json!(-3.0)).unwrap_err());
        assert_eq!(e, ["muscle.serial.stiffness = -3.0: must be > 0"]);
        // A path the JSON cannot take is refused as `--set` refuses it.
        let e = s.with_sets(&["duration.x=1"]).unwrap_err();
        assert!(matches!(e, ScenarioError::Set(_)), "{e:?}");
        assert!(e.to_string().contains("duration is a number"), "{e}");
        // The original is untouched.
        assert_eq!(s.duration(), 0.1);
    }

    #[test]
    fn an_accepted_edit_changes_the_run() {
        let s = base();
        let longer = s.with_sets(&["duration=0.2", "name=longer"]).unwrap();
        assert_eq!((longer.name(), longer.duration()), ("longer", 0.2));
        assert_eq!(longer.resolved()["duration"], json!(0.2));
        let run = |s: &Scenario| {
            let mut sink = VecSink::default();
            let report = integrate::run(&Problem::new(s).unwrap(), &mut sink, &Control::default());
            assert!(report.outcome.is_ok());
            sink.samples
        };
        let (a, b) = (run(&s), run(&longer));
        assert_eq!((a.len(), b.len()), (101, 201));
        // The same run up to 0.1 s (to the tolerance: the steps aim at another end), then more.
        assert!((a[100].state.f_m - b[100].state.f_m).abs() < 1e-6 * a[100].state.f_m);
        assert_eq!(b[200].state.t, 0.2);
        // A number set through `with` arrives bit for bit.
        let x: f64 = 0.1 + 0.2;
        assert_eq!(s.with("duration", x).unwrap().duration().to_bits(), x.to_bits());
    }

    #[test]
    fn a_code_edit_of_the_muscle_is_checked_and_survives_json_edits() {
        let s = base();
        let stiff = s.with_muscle(|m| m.f_ae_max = 20.0).unwrap();
        assert!(stiff.has_code_edits() && !s.has_code_edits());
        assert_eq!(stiff.muscle().f_ae_max, 20.0);
        // The resolved JSON still shows the file's muscle; a later JSON edit keeps the code edit.
        assert_eq!(stiff.resolved()["muscle"]["f_ae_max"], json!(30.0));
        let later = stiff.with("duration", 0.3).unwrap();
        assert_eq!((later.muscle().f_ae_max, later.duration()), (20.0, 0.3));
        // Length steps are not allowed under gearing: the typed cross checks run again.
        let e = issues(s.with_muscle(|m| m.closure = Closure::Gearing { kappa: 0.2 }).unwrap_err());
        assert!(
            e.iter().any(|i| i.starts_with("protocol.type = \"length_steps\": is not allowed with the gearing")),
            "{e:?}"
        );
    }
}

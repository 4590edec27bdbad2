//! The package's exceptions and how the core's typed errors become them.
//!
//! * `ScenarioError(ValueError)`: the scenario could not be read, checked, edited or set
//!   up. `.problems` is the list of `(path, value, rule)` tuples the checker found, in the
//!   order `sedof run` lists them (empty when the error is not about one field: a JSON
//!   syntax error, no isometric equilibrium).
//! * `SolverError(RuntimeError)`: the run stopped early. `.kind` is the core's name of
//!   the typed run error (`RunError::kind`: `step_size_underflow`, `step_budget`,
//!   `wall_time_budget`, `length_collapse`, ...), `.time` the simulation time in s,
//!   `.partial` the `Run` up to the failure.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use sedof_core::problem::SetupError;
use sedof_core::scenario::read::JsonError;
use sedof_core::scenario::{Issue, ScenarioError};

create_exception!(sedof, ScenarioErrorPy, PyValueError, "The scenario could not be read, checked or set up.");
create_exception!(sedof, SolverErrorPy, PyRuntimeError, "A run stopped before its duration.");

/// A `ScenarioError` with its message and problems.
fn scenario_error(py: Python<'_>, message: String, problems: &[Issue]) -> PyErr {
    let err = ScenarioErrorPy::new_err(message);
    let list = PyList::empty(py);
    let filled = problems
        .iter()
        .try_for_each(|i| list.append((i.path.as_str(), i.value.as_str(), i.rule.as_str())))
        .and_then(|()| err.value(py).setattr("problems", list));
    match filled {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// A scenario error of the core, prefixed with where the scenario came from.
pub fn from_scenario(py: Python<'_>, origin: &str, e: &ScenarioError) -> PyErr {
    let problems: Vec<Issue> = match e {
        ScenarioError::Invalid(issues) => issues.clone(),
        ScenarioError::Set(s) => {
            let (path, value) = s.assignment.split_once('=').unwrap_or((s.assignment.as_str(), ""));
            vec![Issue { path: path.to_string(), value: value.to_string(), rule: s.reason.clone() }]
        }
        _ => Vec::new(),
    };
    scenario_error(py, format!("{origin}: {e}"), &problems)
}

/// A scenario text that is not JSON: one problem at the field the error sits in.
pub fn from_json(py: Python<'_>, origin: &str, e: &JsonError) -> PyErr {
    let issue = Issue { path: e.path.clone(), value: e.token.clone().unwrap_or_default(), rule: e.rule.clone() };
    scenario_error(py, format!("{origin}: {e}"), &[issue])
}

/// A scenario error that is only a message (no field at fault).
pub fn from_message(py: Python<'_>, origin: &str, message: &str) -> PyErr {
    scenario_error(py, format!("{origin}: {message}"), &[])
}

/// A problem that cannot be set up from a checked scenario.
pub fn from_setup(py: Python<'_>, origin: &str, e: &SetupError) -> PyErr {
    scenario_error(py, format!("{origin}: {e}"), &[])
}

/// A `SolverError` with its kind, time and partial run.
pub fn solver_error(py: Python<'_>, message: String, kind: &str, time: Option<f64>, partial: Py<PyAny>) -> PyErr {
    let err = SolverErrorPy::new_err(message);
    let v = err.value(py);
    let filled =
        v.setattr("kind", kind).and_then(|()| v.setattr("time", time)).and_then(|()| v.setattr("partial", partial));
    match filled {
        Ok(()) => err,
        Err(e) => e,
    }
}

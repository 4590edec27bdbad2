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
//!
//! Both are named as they are reached (`sedof.ScenarioError`), so they pickle: an
//! exception's attributes live in its `__dict__`, which `BaseException.__reduce__`
//! carries, and the class is found again by its module and name.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use sedof_core::problem::SetupError;
use sedof_core::scenario::read::JsonError;
use sedof_core::scenario::{Issue, ScenarioError as CoreScenarioError};

create_exception!(
    sedof,
    ScenarioError,
    PyValueError,
    "The scenario could not be read, checked, edited or set up.

A ``ValueError``. Raised by ``Scenario(...)``, ``Scenario.load``, ``Scenario.set`` and
every function that takes a scenario, before any run starts.

Attributes
----------
problems : list of (str, str, str)
    ``(path, value, rule)`` of every problem, in the order ``sedof run`` lists them
    (``('muscle.r_pde', '-3.0', 'must be in (0, 1)')``); empty when no one field is at
    fault (a JSON syntax error, no isometric equilibrium).
index : int or None
    In ``run_many`` and ``sedof.dask.map_runs``: the position of the scenario in the
    input.

Examples
--------
>>> try:
...     sedof.Scenario.load(\"quick-release\").set(\"muscle.r_pde\", -3.0)
... except sedof.ScenarioError as e:
...     print(e.problems[0][0])
muscle.r_pde"
);
create_exception!(
    sedof,
    SolverError,
    PyRuntimeError,
    "A run stopped before its duration.

A ``RuntimeError``. The samples up to the failure are kept in ``partial``.

Attributes
----------
kind : str
    The core's name of the run error: ``step_size_underflow``, ``length_collapse``,
    ``negative_se_length``, ``pushing_force``, ``non_finite_state``, ``hatze_range``,
    ``step_budget``, ``wall_time_budget``, ``solver_failure`` (``sensitivity_run`` for a
    run with sensitivities).
time : float or None
    Simulation time in s at which the run stopped.
partial : Run or None
    The run up to the failure: every sample before it and the summary (``None`` for a
    run with sensitivities).
index : int or None
    In ``run_many`` and ``sedof.dask.map_runs``: the position of the scenario in the
    input.

Examples
--------
>>> try:
...     sedof.run(sedof.Scenario.load(\"isometric-tetanus\").set(\"solver.max_steps\", 40))
... except sedof.SolverError as e:
...     print(e.kind, len(e.partial) > 0)
step_budget True"
);

/// Class-level defaults, so that an instance made from Python (`ScenarioError("...")`)
/// has every documented attribute too.
pub fn add_defaults(py: Python<'_>) -> PyResult<()> {
    let s = py.get_type::<ScenarioError>();
    s.setattr("problems", pyo3::types::PyTuple::empty(py))?;
    s.setattr("index", py.None())?;
    let e = py.get_type::<SolverError>();
    for name in ["kind", "time", "partial", "index"] {
        e.setattr(name, py.None())?;
    }
    Ok(())
}

/// A `ScenarioError` with its message and problems.
fn scenario_error(py: Python<'_>, message: String, problems: &[Issue]) -> PyErr {
    let err = ScenarioError::new_err(message);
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
pub fn from_scenario(py: Python<'_>, origin: &str, e: &CoreScenarioError) -> PyErr {
    let problems: Vec<Issue> = match e {
        CoreScenarioError::Invalid(issues) => issues.clone(),
        CoreScenarioError::Set(s) => {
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

/// One field at fault: `origin: path = value: rule`, with that one problem.
pub fn field(py: Python<'_>, origin: &str, path: &str, value: &str, rule: &str) -> PyErr {
    let issue = Issue { path: path.to_string(), value: value.to_string(), rule: rule.to_string() };
    scenario_error(py, format!("{origin}: {path} = {value}: {rule}"), &[issue])
}

/// A scenario error that is only a message (no field at fault).
pub fn from_message(py: Python<'_>, origin: &str, message: &str) -> PyErr {
    scenario_error(py, format!("{origin}: {message}"), &[])
}

/// A scenario error with its own list of problems (each `(path, value, rule)`).
pub fn with_problems(py: Python<'_>, message: String, problems: &[Issue]) -> PyErr {
    scenario_error(py, message, problems)
}

/// A problem that cannot be set up from a checked scenario.
pub fn from_setup(py: Python<'_>, origin: &str, e: &SetupError) -> PyErr {
    scenario_error(py, format!("{origin}: {e}"), &[])
}

/// A `SolverError` with its kind, time and partial run.
pub fn solver_error(py: Python<'_>, message: String, kind: &str, time: Option<f64>, partial: Py<PyAny>) -> PyErr {
    let err = SolverError::new_err(message);
    let v = err.value(py);
    let filled =
        v.setattr("kind", kind).and_then(|()| v.setattr("time", time)).and_then(|()| v.setattr("partial", partial));
    match filled {
        Ok(()) => err,
        Err(e) => e,
    }
}

//! `sedof.run` and `sedof.run_many`: a checked scenario becomes a problem, the problem
//! runs on Rust threads (`execute.rs`), and each result becomes a `Run` or, when the run
//! stopped early, a `SolverError` carrying the `Run` up to the failure. With
//! `sensitivities=[paths]`, `sedof.run` returns the run with forward sensitivities
//! instead (`sensitivities.rs`).

use crate::errors;
use crate::execute::{execute, Done, Outcome};
use crate::run::{PyRun, Recorded};
use crate::scenario::PyScenario;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyString;
use sedof_core::integrate::RunError;

/// `outputs=`: whether samples are kept.
fn keeps_samples(outputs: &str) -> PyResult<bool> {
    match outputs {
        "samples" => Ok(true),
        "summary" => Ok(false),
        other => Err(PyValueError::new_err(format!("outputs = {other:?}: must be \"samples\" or \"summary\""))),
    }
}

/// A `Scenario`, or a path or shipped name to load one from.
pub fn scenario_of(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.get().clone());
    }
    if obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")? {
        let path: std::path::PathBuf = obj.extract()?;
        let loaded = py.import("sedof")?.getattr("Scenario")?.call_method1("load", (path,))?;
        return Ok(loaded.cast::<PyScenario>()?.get().clone());
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "expected a sedof.Scenario, a path or a shipped scenario's name, not {}",
        obj.get_type().name()?
    )))
}

/// The scenario with `rate` and `method` applied (`--rate`, `--set solver.method=`).
fn with_options(
    py: Python<'_>,
    s: PyScenario,
    rate: Option<&Bound<'_, PyAny>>,
    method: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyScenario> {
    let s = match rate {
        Some(r) => s.edited(py, "output.rate", r)?,
        None => s,
    };
    match method {
        Some(m) => s.edited(py, "solver.method", m),
        None => Ok(s),
    }
}

/// The `Run`, or the `ScenarioError` / `SolverError` (which carries the `Run`).
fn finish(py: Python<'_>, scenario: PyScenario, outcome: Outcome) -> PyResult<Py<PyRun>> {
    let Done { recorder, report, summary } = outcome.map_err(|e| errors::from_setup(py, &scenario.origin, &e))?;
    let failure = match &report.outcome {
        Ok(()) => None,
        Err(e) => Some((
            format!("{}: {e}; the {} samples before it are in .partial", scenario.origin, report.samples),
            e.kind(),
            e.time(),
            matches!(e, RunError::Output(_)),
        )),
    };
    let run = Py::new(py, PyRun::from_run(py, Recorded { recorder, report, scenario }, summary))?;
    match failure {
        None => Ok(run),
        Some((message, _, _, true)) => Err(PyOSError::new_err(message)),
        Some((message, kind, time, false)) => Err(errors::solver_error(py, message, kind, time, run.into_any())),
    }
}

/// Runs a scenario (a `Scenario`, a path or a shipped name) and returns its `Run`; with
/// `sensitivities` (scenario paths), a `Sensitivities` instead (`sensitivities.rs`).
#[pyfunction]
#[pyo3(signature = (scenario, *, outputs = "samples", rate = None, method = None, sensitivities = None))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    outputs: &str,
    rate: Option<&Bound<'_, PyAny>>,
    method: Option<&Bound<'_, PyAny>>,
    sensitivities: Option<Vec<String>>,
) -> PyResult<Py<PyAny>> {
    let keep = keeps_samples(outputs)?;
    let s = with_options(py, scenario_of(py, scenario)?, rate, method)?;
    if let Some(paths) = sensitivities {
        if !keep {
            return Err(PyValueError::new_err(
                "outputs = \"summary\" with sensitivities: a run with sensitivities returns its samples",
            ));
        }
        return Ok(Py::new(py, crate::sensitivities::run(py, &s, paths)?)?.into_any());
    }
    let mut done = execute(py, vec![s.checked.clone()], keep, 1)?;
    let done =
        done.pop().ok_or_else(|| pyo3::exceptions::PyRuntimeError::new_err("sedof.run: the run did not finish"))?;
    Ok(finish(py, s, done)?.into_any())
}

/// Runs many scenarios on Rust threads (default: one per core); the runs come back in
/// input order, each as `run` gives it. A run that stopped early, or a scenario without
/// an initial state, raises its `SolverError` or `ScenarioError` (the first in input
/// order; `.index` says which; a `SolverError`'s `.partial` holds the run).
#[pyfunction]
#[pyo3(signature = (scenarios, *, threads = None, outputs = "samples"))]
pub fn run_many(
    py: Python<'_>,
    scenarios: &Bound<'_, PyAny>,
    threads: Option<usize>,
    outputs: &str,
) -> PyResult<Vec<Py<PyRun>>> {
    let keep = keeps_samples(outputs)?;
    let threads = match threads {
        Some(0) => return Err(PyValueError::new_err("threads = 0: must be at least 1 (or None: one per core)")),
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let mut list = Vec::new();
    for item in scenarios.try_iter()? {
        list.push(scenario_of(py, &item?)?);
    }
    let done = execute(py, list.iter().map(|s| s.checked.clone()).collect(), keep, threads)?;
    let mut runs = Vec::with_capacity(done.len());
    for (i, (s, d)) in list.into_iter().zip(done).enumerate() {
        match finish(py, s, d) {
            Ok(r) => runs.push(r),
            Err(e) => {
                e.value(py).setattr("index", i)?;
                return Err(e);
            }
        }
    }
    Ok(runs)
}

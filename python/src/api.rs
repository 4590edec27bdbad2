//! `sedof.run` and `sedof.run_many`: a checked scenario becomes a problem, the problem
//! runs on Rust threads (`execute.rs`), and each result becomes a `Run` or, when the run
//! stopped early, a `SolverError` carrying the `Run` up to the failure. With
//! `sensitivities=[paths]`, `sedof.run` returns the run with forward sensitivities
//! instead (`sensitivities.rs`).
//!
//! Both take the same kinds of scenario (`scenario_of`: a `Scenario`, a dict in the
//! scenario format, a path or a shipped name), and both refuse a run whose columns would
//! not fit in memory before it starts (`memory.rs`).

use crate::args;
use crate::arrays::ensure_numpy;
use crate::errors;
use crate::execute::{execute, Done, Outcome};
use crate::memory;
use crate::recorder;
use crate::run::{PyRun, Recorded};
use crate::scenario::PyScenario;
use pyo3::exceptions::{PyMemoryError, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use sedof_core::integrate::RunError;

/// `outputs=`: whether samples are kept.
fn keeps_samples(outputs: &str) -> PyResult<bool> {
    match outputs {
        "samples" => Ok(true),
        "summary" => Ok(false),
        other => Err(PyValueError::new_err(format!("outputs = {other:?}: must be \"samples\" or \"summary\""))),
    }
}

/// `errors=`: whether a failed run is returned in place (or raised).
fn returns_errors(errors: &str) -> PyResult<bool> {
    match errors {
        "raise" => Ok(false),
        "return" => Ok(true),
        other => Err(PyValueError::new_err(format!("errors = {other:?}: must be \"raise\" or \"return\""))),
    }
}

/// A `Scenario`, a dict in the scenario format, or a path or shipped name to load one
/// from.
pub fn scenario_of(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.get().clone());
    }
    if obj.is_instance_of::<PyDict>() {
        return PyScenario::from_dict(py, obj);
    }
    if obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")? {
        let path: std::path::PathBuf = obj.extract()?;
        let loaded = py.import("sedof")?.getattr("Scenario")?.call_method1("load", (path,))?;
        return Ok(loaded.cast::<PyScenario>()?.get().clone());
    }
    Err(PyTypeError::new_err(format!(
        "expected a sedof.Scenario, a dict in the scenario format, a path or a shipped scenario's name, not {}",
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
    let s = match rate.filter(|r| !r.is_none()) {
        Some(r) => s.edited(py, "output.rate", r)?,
        None => s,
    };
    match method.filter(|m| !m.is_none()) {
        Some(m) => s.edited(py, "solver.method", m),
        None => Ok(s),
    }
}

/// The `Run`, or the `ScenarioError` / `SolverError` (which carries the `Run`) /
/// `MemoryError` / `OSError`, its message starting with `label`.
fn finish(py: Python<'_>, label: &str, scenario: PyScenario, outcome: Outcome) -> PyResult<Py<PyRun>> {
    let Done { recorder, report, summary } = outcome.map_err(|e| errors::from_setup(py, label, &e))?;
    let failure = match &report.outcome {
        Ok(()) => None,
        Err(RunError::Output(e)) if e.kind() == std::io::ErrorKind::OutOfMemory => {
            return Err(PyMemoryError::new_err(format!("{label}: {e}")));
        }
        Err(e) => Some((
            format!("{label}: {e}; the {} samples before it are in .partial", report.samples),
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

/// Float64 values per sample a run keeps (its columns).
fn run_columns() -> usize {
    recorder::columns().count()
}

/// Runs one scenario and returns what it produced.
///
/// Parameters
/// ----------
/// scenario : Scenario, dict, str or os.PathLike
///     A ``Scenario``, a dict in the scenario format, a scenario file, or a shipped
///     scenario's name (``"quick-release"``).
/// outputs : {"samples", "summary"}
///     ``"samples"`` keeps every column of every output sample; ``"summary"`` keeps the
///     summary and events only (as ``sedof run --no-output``).
/// rate : float, optional
///     Output rate in samples per s (``--rate``, the field ``output.rate``).
/// method : str, optional
///     Integrator (``--set solver.method=``): ``"dopri5"``, ``"bdf"``, ...
/// sensitivities : list of str, optional
///     Scenario paths (``"muscle.f_ae_max"``): return the run with forward sensitivities
///     with respect to them, a ``Sensitivities``, instead.
///
/// Returns
/// -------
/// Run or Sensitivities
///
/// Raises
/// ------
/// ScenarioError
///     The scenario breaks a rule, has no initial state, or its columns would not fit
///     in memory (naming ``duration`` and ``output.rate`` and the bytes).
/// SolverError
///     The run stopped early; ``.partial`` holds it up to the failure.
/// MemoryError
///     The columns could not be allocated after all.
/// KeyboardInterrupt
///     Ctrl-C (the run stops within one step).
/// ValueError, TypeError
///     An argument of the wrong kind or value, named in the message.
///
/// Examples
/// --------
/// >>> run = sedof.run("quick-release")
/// >>> run.summary["status"]
/// 'completed'
/// >>> sedof.run("isovelocity-ramp", rate=1000, outputs="summary").summary["final"]["f_m"] > 0
/// True
#[pyfunction]
#[pyo3(signature = (scenario, *, outputs = "samples", rate = None, method = None, sensitivities = None))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    outputs: &str,
    rate: Option<&Bound<'_, PyAny>>,
    method: Option<&Bound<'_, PyAny>>,
    sensitivities: Option<&Bound<'_, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let keep = keeps_samples(outputs)?;
    let paths = args::opt_strings("sensitivities", sensitivities)?;
    let s = with_options(py, scenario_of(py, scenario)?, rate, method)?;
    ensure_numpy(py)?;
    if let Some(paths) = paths {
        if !keep {
            return Err(PyValueError::new_err(
                "outputs = \"summary\" with sensitivities: a run with sensitivities returns its samples",
            ));
        }
        return Ok(Py::new(py, crate::sensitivities::run(py, &s, paths)?)?.into_any());
    }
    if keep {
        memory::check(py, &s.origin, &s.checked, run_columns())?;
    }
    let mut done = execute(py, vec![s.checked.clone()], keep, 1, None)?;
    let done =
        done.pop().ok_or_else(|| pyo3::exceptions::PyRuntimeError::new_err("sedof.run: the run did not finish"))?;
    let label = s.origin.to_string();
    Ok(finish(py, &label, s, done)?.into_any())
}

/// Runs many scenarios in parallel on Rust threads; the results come back in input order.
///
/// Parameters
/// ----------
/// scenarios : iterable of Scenario, dict, str or os.PathLike
///     Each as ``run`` takes it. Every one is checked before any run starts.
/// threads : int, optional
///     Run threads, 1 to 1024 (default: one per core). The GIL is released while the
///     runs go on.
/// outputs : {"samples", "summary"}
///     As in ``run``.
/// errors : {"raise", "return"}
///     ``"raise"`` (default): the first failed run in input order raises its
///     ``SolverError`` (or ``ScenarioError``, ``MemoryError``), with ``.index``.
///     ``"return"``: a failed run's place in the list holds that exception instead
///     (with ``.index`` and, for a ``SolverError``, ``.partial``); every good run is
///     returned.
/// progress : bool or callable, optional
///     ``True``: a progress bar (tqdm where installed, else a line on stderr); a
///     function ``f(done, total)``: called as runs finish (on the calling thread, at
///     most every 20 ms). An exception it raises stops the batch.
///
/// Returns
/// -------
/// list of Run
///     In input order, each exactly the run ``run`` gives for that scenario (only the
///     summary's ``wall_time_s`` differs); with ``errors="return"``, exceptions in
///     place of the failed runs.
///
/// Raises
/// ------
/// ScenarioError
///     A scenario breaks a rule (before any run), or has no initial state.
/// SolverError
///     With ``errors="raise"``: the first run in input order that stopped early.
/// KeyboardInterrupt
///     Ctrl-C (every run stops within one step).
///
/// Examples
/// --------
/// >>> base = sedof.Scenario.load("isovelocity-ramp")
/// >>> runs = sedof.run_many([base.set("protocol.velocity", v) for v in (-0.01, -0.02)],
/// ...                       outputs="summary")
/// >>> [r.summary["status"] for r in runs]
/// ['completed', 'completed']
#[pyfunction]
#[pyo3(signature = (scenarios, *, threads = None, outputs = "samples", errors = "raise", progress = None))]
pub fn run_many(
    py: Python<'_>,
    scenarios: &Bound<'_, PyAny>,
    threads: Option<&Bound<'_, PyAny>>,
    outputs: &str,
    errors: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<Py<PyAny>>> {
    let keep = keeps_samples(outputs)?;
    let in_place = returns_errors(errors)?;
    let threads = args::threads(threads)?.unwrap_or_else(args::default_threads);
    if scenarios.is_instance_of::<PyString>() || scenarios.is_instance_of::<PyDict>() {
        return Err(PyTypeError::new_err(format!(
            "scenarios: must be a list of scenarios, not one {} (sedof.run runs one; or write [scenario])",
            scenarios.get_type().name()?
        )));
    }
    let iter = scenarios.try_iter().map_err(|_| {
        PyTypeError::new_err(format!("scenarios: must be a list of scenarios, not {}", args::type_name(scenarios)))
    })?;
    let mut list = Vec::new();
    for (i, item) in iter.enumerate() {
        let s = scenario_of(py, &item?).map_err(|e| indexed(py, e, i))?;
        if keep {
            memory::check(py, &s.origin, &s.checked, run_columns()).map_err(|e| indexed(py, e, i))?;
        }
        list.push(s);
    }
    ensure_numpy(py)?;
    let reporter = match progress {
        Some(p) => {
            let r = py.import("sedof._progress")?.call_method1("reporter", (p, list.len(), "run_many"))?;
            Some(r).filter(|r| !r.is_none())
        }
        None => None,
    };
    let done = execute(py, list.iter().map(|s| s.checked.clone()).collect(), keep, threads, reporter.as_ref());
    if let Some(r) = &reporter {
        r.call_method0("close")?;
    }
    let done = done?;
    let mut runs = Vec::with_capacity(done.len());
    for (i, (s, d)) in list.into_iter().zip(done).enumerate() {
        let label = format!("scenarios[{i}] ({})", s.origin);
        match finish(py, &label, s, d) {
            Ok(r) => runs.push(r.into_any()),
            Err(e) => {
                e.value(py).setattr("index", i)?;
                if !in_place {
                    return Err(e);
                }
                runs.push(e.into_value(py).into_any());
            }
        }
    }
    Ok(runs)
}

/// The error with its message prefixed by `scenarios[i]: ` and `.index` set (checking,
/// before any run).
fn indexed(py: Python<'_>, e: PyErr, i: usize) -> PyErr {
    let v = e.value(py);
    let message = format!("scenarios[{i}]: {v}");
    let again = if e.is_instance_of::<errors::ScenarioError>(py) {
        let n = errors::ScenarioError::new_err(message);
        let problems = v.getattr("problems").ok();
        if let Some(p) = problems {
            let _ = n.value(py).setattr("problems", p);
        }
        n
    } else if e.is_instance_of::<pyo3::exceptions::PyFileNotFoundError>(py) {
        pyo3::exceptions::PyFileNotFoundError::new_err(message)
    } else if e.is_instance_of::<PyOSError>(py) {
        PyOSError::new_err(message)
    } else if e.is_instance_of::<PyTypeError>(py) {
        PyTypeError::new_err(message)
    } else {
        return e;
    };
    let _ = again.value(py).setattr("index", i);
    again.set_cause(py, Some(e));
    again
}

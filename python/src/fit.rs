//! `sedof.fit(...)`: the document `sedof fit --json` prints, built by the same library
//! functions (`sedof_experiments::fit_input` checks the request, `fit::fit` fits,
//! `fit_report::to_json` builds the document), as Python objects. The fit runs off the
//! interpreter (GIL released) and stops on Ctrl-C.

use crate::errors;
use crate::json;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use sedof_core::scenario::shipped;
use sedof_experiments::bootstrap::{Uncertainty, MIN_REPLICATES};
use sedof_experiments::fit::{fit as fit_records, FitError, FitOptions};
use sedof_experiments::fit_input::{InputError, Request};
use sedof_experiments::noise::Weights;
use sedof_experiments::{fit_report, profile, profile_report};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// A scenario file's text, else the shipped scenario the path names (as the CLI reads it).
fn read_scenario(path: &Path) -> Result<String, String> {
    match std::fs::read_to_string(path) {
        Ok(text) => Ok(text),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => path
            .to_str()
            .and_then(shipped::find)
            .map(|s| s.text.to_string())
            .ok_or_else(|| format!("cannot read scenario {}: {e} (nor is it a shipped scenario)", path.display())),
        Err(e) => Err(format!("cannot read scenario {}: {e}", path.display())),
    }
}

/// A refused input as `ScenarioError` (with the field, value and rule as its problem).
fn input_error(py: Python<'_>, e: &InputError) -> PyErr {
    match e.problem() {
        Some((field, value, rule)) => {
            let err = errors::from_message(py, "fit", &format!("{field} = {value}: {rule}"));
            match err.value(py).setattr("problems", vec![(field, value, rule)]) {
                Ok(()) => err,
                Err(e) => e,
            }
        }
        None => errors::from_message(py, "fit", &e.to_string()),
    }
}

/// Fits scenario parameters to measured records, as `sedof fit ... --json` does, and
/// returns its document (with `profiles` when `profile` is true).
#[pyfunction]
#[pyo3(signature = (scenario, data, params, *, bounds = None, sets = None, lift_off = false, max_iterations = 30, threads = None, weights = "noise", profile = false, profile_points = 9, uncertainty = "wald", replicates = 200, seed = 1))]
#[allow(clippy::too_many_arguments)]
pub fn fit<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    data: Vec<PathBuf>,
    params: Vec<String>,
    bounds: Option<std::collections::BTreeMap<String, (f64, f64)>>,
    sets: Option<Vec<String>>,
    lift_off: bool,
    max_iterations: usize,
    threads: Option<usize>,
    weights: &str,
    profile: bool,
    profile_points: usize,
    uncertainty: &str,
    replicates: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    // The same method and checks as `sedof fit --uncertainty --replicates --seed`.
    let uncertainty = match uncertainty {
        "wald" => Uncertainty::Wald,
        "block-bootstrap" if replicates >= MIN_REPLICATES => Uncertainty::BlockBootstrap { replicates, seed },
        "block-bootstrap" => {
            return Err(PyValueError::new_err(format!("replicates = {replicates}: must be >= {MIN_REPLICATES}")))
        }
        other => {
            return Err(PyValueError::new_err(format!(
                "uncertainty = {other:?}: must be \"wald\" or \"block-bootstrap\""
            )))
        }
    };
    let weights = Weights::from_name(weights)
        .ok_or_else(|| PyValueError::new_err(format!("weights = {weights:?}: must be \"noise\" or \"equal\"")))?;
    if profile && profile_points < 3 {
        return Err(PyValueError::new_err(format!("profile_points = {profile_points}: must be >= 3")));
    }
    let request = Request {
        scenario,
        data,
        params,
        bounds: bounds.unwrap_or_default().into_iter().map(|(p, (lo, hi))| format!("{p}={lo}:{hi}")).collect(),
        sets: sets.unwrap_or_default(),
        lift_off,
        max_iterations,
        threads,
    };
    let prepared = request.prepare(&read_scenario).map_err(|e| input_error(py, &e))?;
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    let outcome = crate::execute::offload(py, cancel, move || {
        let mut opts = FitOptions { max_iterations, cancel: Some(flag), weights, uncertainty, ..FitOptions::default() };
        if let Some(t) = threads {
            opts.threads = t;
        }
        let r = fit_records(&prepared.cases, &prepared.params, &opts)?;
        let mut doc = fit_report::to_json(&r);
        if profile {
            let p = profile::profiles(&prepared.cases, &r, &opts, profile_points)?;
            doc["profiles"] = profile_report::to_json(&p);
        }
        Ok::<_, FitError>(doc)
    })?;
    match outcome {
        Ok(doc) => json::to_py(py, &doc),
        Err(FitError::Interrupted) => Err(PyKeyboardInterrupt::new_err("fit interrupted")),
        Err(FitError::Invalid(m)) => Err(errors::from_message(py, "fit", &m)),
        Err(e) => Err(PyRuntimeError::new_err(format!("fit: {e}"))),
    }
}

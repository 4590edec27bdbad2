//! `sedof.fit(...)`: the document `sedof fit --json` prints, built by the same library
//! functions (`sedof_experiments::fit_input` checks the request, `fit::fit` fits,
//! `fit_report::to_json` builds the document), as Python objects. The fit runs off the
//! interpreter (GIL released) and stops on Ctrl-C.

use crate::args;
use crate::errors;
use crate::json;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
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

/// `bounds=`: a dict `{path: (lo, hi)}` as the `--bounds PATH=LO:HI` strings.
fn bounds_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(Vec::new()) };
    let dict = obj.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "bounds = {}: must be a dict {{path: (lo, hi)}}, not {}",
            args::shown(obj),
            args::type_name(obj)
        ))
    })?;
    let mut out = Vec::new();
    for (k, v) in dict.iter() {
        let path = args::string("bounds key", &k, "a scenario path")?;
        let pair: (Bound<'_, PyAny>, Bound<'_, PyAny>) = v.extract().map_err(|_| {
            PyTypeError::new_err(format!("bounds[{path:?}] = {}: must be a pair (lo, hi) of numbers", args::shown(&v)))
        })?;
        let lo = args::number(&format!("bounds[{path:?}][0]"), &pair.0)?;
        let hi = args::number(&format!("bounds[{path:?}][1]"), &pair.1)?;
        out.push(format!("{path}={lo}:{hi}"));
    }
    Ok(out)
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

/// Fits scenario parameters to measured records, as ``sedof fit ... --json`` does.
///
/// Parameters
/// ----------
/// scenario : str or os.PathLike
///     A scenario file for every record, or a folder of ``<kind>-<label>.json`` (a
///     shipped folder such as ``"scenarios/guenther2007"`` works from anywhere).
/// data : list of str or os.PathLike
///     The record files (``.dat`` of the piglet data set).
/// params : list of str
///     The fitted parameters' scenario paths (``--param``).
/// bounds : dict of str to (float, float), optional
///     ``{path: (lo, hi)}`` (``--bounds PATH=LO:HI``).
/// sets : list of str, optional
///     ``"PATH=VALUE"`` overrides applied before fitting (``--set``).
/// lift_off : bool
///     Release at lift-off, recomputed for every parameter set (``--lift-off``).
/// max_iterations : int
///     Levenberg-Marquardt iterations, at least 1.
/// threads : int, optional
///     Run threads, 1 to 1024 (default: one per core).
/// weights : {"noise", "equal"}
///     Each record weighted by its estimated noise, or every residual in its unit.
/// profile : bool
///     Also compute profile likelihoods (``--profile``).
/// profile_points : int
///     Points per profile, at least 3.
///
/// Returns
/// -------
/// dict
///     The document (``params``, ``correlation``, ``before``/``after`` per record,
///     ``profiles`` with ``profile=True``); ``.to_pandas()`` gives the parameters, and
///     ``.to_pandas("records")`` the records with their residuals' units.
///
/// Raises
/// ------
/// ScenarioError
///     Bad input, before any simulation; ``.problems`` names the field where one is at
///     fault.
/// TypeError
///     An argument of the wrong kind (``data="x.dat"``: a list is expected).
/// RuntimeError
///     The solver fails at the start values.
/// KeyboardInterrupt
///     Ctrl-C.
///
/// Examples
/// --------
/// >>> import glob, os
/// >>> doc = sedof.fit("scenarios/guenther2007",
/// ...                 sorted(glob.glob(os.environ["D"] + "/quickrelease/*.dat")),
/// ...                 ["muscle.f_ae_max"])
/// >>> doc["converged"]
/// True
#[pyfunction]
#[pyo3(signature = (scenario, data, params, *, bounds = None, sets = None, lift_off = false, max_iterations = 30, threads = None, weights = "noise", profile = false, profile_points = 9, uncertainty = "wald", replicates = 200, seed = 1))]
#[allow(clippy::too_many_arguments)]
pub fn fit<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    data: &Bound<'py, PyAny>,
    params: &Bound<'py, PyAny>,
    bounds: Option<&Bound<'py, PyAny>>,
    sets: Option<&Bound<'py, PyAny>>,
    lift_off: bool,
    max_iterations: i64,
    threads: Option<&Bound<'py, PyAny>>,
    weights: &str,
    profile: bool,
    profile_points: i64,
    uncertainty: &str,
    replicates: i64,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    let data = args::paths("data", data)?;
    let params = args::strings("params", params)?;
    let sets = args::opt_strings("sets", sets)?;
    let bounds = bounds_arg(bounds)?;
    // 0 is the core's to refuse (a ScenarioError naming max_iterations, as the CLI's).
    let max_iterations = args::at_least("max_iterations", max_iterations, 0)?;
    let threads = args::threads(threads)?;
    let profile_points = args::at_least("profile_points", profile_points, 0)?;
    let replicates = args::at_least("replicates", replicates, 0)?;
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
    let request =
        Request { scenario, data, params, bounds, sets: sets.unwrap_or_default(), lift_off, max_iterations, threads };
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

//! `sedof.analytic()` and `sedof.validate()`: the documents `sedof analytic --json` and
//! `sedof validate --json` print, built by the same library functions
//! (`sedof_hill::closed_forms`, `sedof_validate::report`), as Python objects.

use crate::errors;
use crate::json;
use crate::scenario::PyScenario;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use sedof_hill::closed_forms::{ClosedForms, BOTH_ZERO};
use sedof_hill::sweep::{self, HillError, Selection, Settle};
use sedof_hill::{Analysis, Options};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The paper's closed forms (Eqs. 13-15, 22-25) of a scenario's muscle at its operating
/// point, or of a geared muscle given by its parameters (defaults: the median piglet
/// muscle, kappa 0.2, 30 N, 1000 N·s/m, R_PDE 0).
#[pyfunction]
#[pyo3(signature = (scenario = None, *, kappa = None, f_ae_max = None, d_pde_max = None, r_pde = None, f_m0 = None, c_h0 = None))]
#[allow(clippy::too_many_arguments)]
pub fn analytic<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    kappa: Option<f64>,
    f_ae_max: Option<f64>,
    d_pde_max: Option<f64>,
    r_pde: Option<f64>,
    f_m0: Option<f64>,
    c_h0: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let forms = match scenario {
        Some(obj) => {
            if kappa.or(f_ae_max).or(d_pde_max).or(r_pde).or(f_m0).is_some() {
                return Err(PyValueError::new_err(
                    "analytic: give a scenario or muscle parameters (kappa, f_ae_max, d_pde_max, r_pde, f_m0), not both",
                ));
            }
            let s: PyScenario = crate::api::scenario_of(py, obj)?;
            ClosedForms::of_scenario(&s.checked).map_err(|e| errors::from_message(py, &s.origin, &e))?
        }
        None => ClosedForms::of_params(
            kappa.unwrap_or(0.2),
            f_ae_max.unwrap_or(30.0),
            d_pde_max.unwrap_or(1000.0),
            r_pde.unwrap_or(0.0),
            f_m0,
        )
        .map_err(|bad| {
            if bad.is_empty() {
                return PyValueError::new_err(format!(
                    "kappa = 0 with r_pde = 0: {BOTH_ZERO}; give kappa > 0 or r_pde > 0"
                ));
            }
            let lines: Vec<String> = bad.iter().map(|b| format!("{} = {}: {}", b.name, b.value, b.rule)).collect();
            PyValueError::new_err(lines.join("\n"))
        })?,
    };
    let forms = match c_h0 {
        Some(c) => forms.with_c_h0(c).map_err(|rule| PyValueError::new_err(format!("c_h0 = {c}: {rule}")))?,
        None => forms,
    };
    json::to_py(py, &forms.to_json())
}

/// Steady-state sweeps of a scenario's muscle and the fit of Hill's Eq. (10), as
/// `sedof hill --json` prints them (the same flags as keywords; Ctrl-C interrupts).
/// A sweep whose fit failed is returned with `fit` None and `fit_error` set.
#[pyfunction]
#[pyo3(signature = (scenario, *, mode = "both", points = 12, paper_kappa = None, settle_window = None, settle_rtol = None, max_duration = None, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn hill<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    mode: &str,
    points: usize,
    paper_kappa: Option<f64>,
    settle_window: Option<f64>,
    settle_rtol: Option<f64>,
    max_duration: Option<f64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let selection = Selection::from_name(mode)
        .ok_or_else(|| PyValueError::new_err(format!("mode = {mode:?}: must be isotonic, isovelocity or both")))?;
    if points < 4 {
        return Err(PyValueError::new_err(format!("points = {points}: must be >= 4 (three parameters are fitted)")));
    }
    if let Some(k) = paper_kappa.filter(|k| !(0.0..1.0).contains(k)) {
        return Err(PyValueError::new_err(format!("paper_kappa = {k}: must be in [0, 1)")));
    }
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads = 0: must be >= 1"));
    }
    let d = Settle::default();
    let settle = Settle {
        window: settle_window.unwrap_or(d.window),
        rtol: settle_rtol.unwrap_or(d.rtol),
        max_duration: max_duration.unwrap_or(d.max_duration),
    };
    settle.check().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let s: PyScenario = crate::api::scenario_of(py, scenario)?;
    let opts = Options {
        selection,
        points,
        settle,
        paper_kappa,
        threads: threads.unwrap_or_else(sweep::default_threads),
        record: false,
    };
    let cancel = Arc::new(AtomicBool::new(false));
    let (checked, flag) = (s.checked.clone(), cancel.clone());
    let outcome = crate::execute::offload(py, cancel, move || {
        Analysis::run(&checked, &opts, Some(flag), &|| {}).map(|a| sedof_hill::report::to_json(&a, checked.name()))
    })?;
    match outcome {
        Ok(doc) => json::to_py(py, &doc),
        Err(HillError::Interrupted) => Err(pyo3::exceptions::PyKeyboardInterrupt::new_err("hill sweep interrupted")),
        Err(e) => Err(errors::from_message(py, &s.origin, &e.to_string())),
    }
}

/// Runs the validation suite on the shipped scenarios (as `sedof validate`; the GIL is
/// released while it runs) and returns its table as `sedof validate --json` prints it.
#[pyfunction]
pub fn validate(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    let doc = py
        .detach(|| {
            let scenarios = sedof_core::scenario::shipped::in_folder("")
                .map(|s| {
                    (s.name().to_string(), sedof_core::scenario::Scenario::from_json(s.text).map_err(|e| e.to_string()))
                })
                .collect();
            let input = sedof_validate::Input { scenarios, fault: None, threads: sedof_hill::sweep::default_threads() };
            sedof_validate::run(&input).map(|o| sedof_validate::report::to_json(&o.checks, None))
        })
        .map_err(PyRuntimeError::new_err)?;
    json::to_py(py, &doc)
}

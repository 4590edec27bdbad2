//! `sedof.analytic()` and `sedof.validate()`: the documents `sedof analytic --json` and
//! `sedof validate --json` print, built by the same library functions
//! (`sedof_hill::closed_forms`, `sedof_validate::report`), as Python objects.

use crate::args;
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

/// The paper's closed forms, as ``sedof analytic --json`` prints them.
///
/// Of a scenario's muscle at its operating point, or of a geared muscle given by its
/// parameters (defaults: the median piglet muscle of the seed paper, Section 3.1).
///
/// Parameters
/// ----------
/// scenario : Scenario, dict, str or os.PathLike, optional
///     A scenario whose muscle to use (not together with the muscle parameters).
/// kappa : float, optional
///     Gearing ratio (default 0.2).
/// f_ae_max : float, optional
///     Maximum isometric force of the active element in N (default 30).
/// d_pde_max : float, optional
///     Maximum damping of the parallel damper in N·s/m (default 1000).
/// r_pde : float, optional
///     Damping ratio R_PDE, Eq. 4 (default 0).
/// f_m0 : float, optional
///     Isometric force in N (default: f_ae_max).
/// c_h0 : float, optional
///     Maintenance heat coefficient, Eq. 22 (default: Eq. 23).
///
/// Returns
/// -------
/// dict
///     The document (A, B, A_rel, l_M,max, c_h0 and the rest of Eqs. 13-15 and
///     22-25); ``.to_pandas()`` gives its numbers as a DataFrame with units.
///
/// Raises
/// ------
/// ValueError
///     A parameter out of range (named with its value and rule), or a scenario and
///     parameters together.
/// TypeError
///     A parameter that is not a number.
///
/// Examples
/// --------
/// >>> sedof.analytic()["a_rel"]
/// 0.25
#[pyfunction]
#[pyo3(signature = (scenario = None, *, kappa = None, f_ae_max = None, d_pde_max = None, r_pde = None, f_m0 = None, c_h0 = None))]
#[allow(clippy::too_many_arguments)]
pub fn analytic<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    kappa: Option<&Bound<'py, PyAny>>,
    f_ae_max: Option<&Bound<'py, PyAny>>,
    d_pde_max: Option<&Bound<'py, PyAny>>,
    r_pde: Option<&Bound<'py, PyAny>>,
    f_m0: Option<&Bound<'py, PyAny>>,
    c_h0: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let kappa = args::opt_number("kappa", kappa)?;
    let f_ae_max = args::opt_number("f_ae_max", f_ae_max)?;
    let d_pde_max = args::opt_number("d_pde_max", d_pde_max)?;
    let r_pde = args::opt_number("r_pde", r_pde)?;
    let f_m0 = args::opt_number("f_m0", f_m0)?;
    let c_h0 = args::opt_number("c_h0", c_h0)?;
    let scenario = scenario.filter(|s| !s.is_none());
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

/// Steady-state sweeps of a scenario's muscle and the fit of Hill's Eq. 10, as
/// ``sedof hill --json`` prints them.
///
/// Parameters
/// ----------
/// scenario : Scenario, dict, str or os.PathLike
///     The scenario whose muscle is swept.
/// mode : {"both", "isotonic", "isovelocity"}
///     Force clamps, isovelocity ramps, or both (``--mode``).
/// points : int
///     Steady states per sweep, at least 4 (``--points``).
/// paper_kappa : float, optional
///     Also compare with the seed paper's Eqs. 13-14 at this kappa, in [0, 1).
/// settle_window, settle_rtol, max_duration : float, optional
///     When a run counts as settled (``--settle-window``, ``--settle-rtol``,
///     ``--max-duration``).
/// threads : int, optional
///     Run threads, 1 to 1024 (default: one per core).
///
/// Returns
/// -------
/// dict
///     The document: each sweep's steady states and fit (``fit`` None and
///     ``fit_error`` set where the fit failed); ``.to_pandas()`` gives the steady
///     states as a DataFrame with units.
///
/// Raises
/// ------
/// ValueError, TypeError
///     An argument of the wrong value or kind, named in the message.
/// ScenarioError
///     The scenario cannot be swept.
/// KeyboardInterrupt
///     Ctrl-C.
///
/// Examples
/// --------
/// >>> doc = sedof.hill("isotonic-clamp", points=6, mode="isotonic")
/// >>> len(doc["points"])
/// 6
#[pyfunction]
#[pyo3(signature = (scenario, *, mode = "both", points = 12, paper_kappa = None, settle_window = None, settle_rtol = None, max_duration = None, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn hill<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    mode: &str,
    points: i64,
    paper_kappa: Option<&Bound<'py, PyAny>>,
    settle_window: Option<&Bound<'py, PyAny>>,
    settle_rtol: Option<&Bound<'py, PyAny>>,
    max_duration: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let points = args::at_least("points", points, 0)?;
    let paper_kappa = args::opt_number("paper_kappa", paper_kappa)?;
    let settle_window = args::opt_number("settle_window", settle_window)?;
    let settle_rtol = args::opt_number("settle_rtol", settle_rtol)?;
    let max_duration = args::opt_number("max_duration", max_duration)?;
    let threads = args::threads(threads)?;
    let selection = Selection::from_name(mode)
        .ok_or_else(|| PyValueError::new_err(format!("mode = {mode:?}: must be isotonic, isovelocity or both")))?;
    if points < 4 {
        return Err(PyValueError::new_err(format!("points = {points}: must be >= 4 (three parameters are fitted)")));
    }
    if let Some(k) = paper_kappa.filter(|k| !(0.0..1.0).contains(k)) {
        return Err(PyValueError::new_err(format!("paper_kappa = {k}: must be in [0, 1)")));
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
        threads: threads.unwrap_or_else(|| sweep::default_threads().min(args::MAX_THREADS)),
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

/// Runs the validation suite on the shipped scenarios, as ``sedof validate --json``.
///
/// Returns
/// -------
/// dict
///     The table: ``passed`` (bool) and one row per check with its measured and
///     expected values; ``.to_pandas()`` gives the rows as a DataFrame.
///
/// Raises
/// ------
/// RuntimeError
///     The suite could not run.
///
/// Examples
/// --------
/// >>> sedof.validate()["passed"]
/// True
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

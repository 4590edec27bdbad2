//! `sedof.Sensitivities`: what `sedof.run(..., sensitivities=[...])` returns, the core's
//! run with forward sensitivities (`sedof_core::sensitivity::run`, full error control) as
//! numpy arrays with named axes: `values[sample, column]` and
//! `derivatives[direction, sample, column]`, the columns those of
//! `sedof_core::sensitivity::COLUMNS`, the directions the scenario paths asked for.
//! The arrays are read-only; a `Sensitivities` pickles as its arrays and names.

use crate::arrays::make_readonly;
use crate::errors;
use crate::execute::offload;
use crate::scenario::PyScenario;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyImportError, PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{IntoPyDict, PyDict, PySlice};
use sedof_core::integrate::Control;
use sedof_core::sensitivity::{self, SensitivityError, COLUMNS};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// A run's samples and their derivatives with respect to scenario paths.
///
/// What ``sedof.run(scenario, sensitivities=[paths])`` returns: the core's run with
/// forward sensitivities (error control over state and sensitivities together). Not
/// constructed directly; pickles and copies.
///
/// Attributes
/// ----------
/// t : numpy.ndarray
///     Sample times in s, shape ``(samples,)``.
/// columns : list of str
///     The column names, the last axis of ``values`` and ``derivatives``.
/// directions : list of str
///     The scenario paths, the first axis of ``derivatives``, in the order asked.
/// values : numpy.ndarray
///     The samples, shape ``(samples, columns)``.
/// derivatives : numpy.ndarray
///     ``derivatives[k, i, c]`` = d column ``c`` at sample ``i`` / d ``directions[k]``,
///     in the column's unit per the path's unit; shape ``(directions, samples, columns)``.
/// steps : int
///     Accepted steps of the integration of state and sensitivities.
///
/// Examples
/// --------
/// >>> s = sedof.run("quick-release", sensitivities=["muscle.f_ae_max"])
/// >>> s.derivatives.shape[0], s.derivative("muscle.f_ae_max", "f_m").shape == s.t.shape
/// (1, True)
#[pyclass(name = "Sensitivities", module = "sedof", frozen)]
pub struct PySensitivities {
    directions: Vec<String>,
    t: Py<PyArray1<f64>>,
    values: Py<PyArray2<f64>>,
    derivatives: Py<PyArray3<f64>>,
    steps: u64,
    samples: usize,
    /// The CSV header cells of `sedof run --sensitivity` for these directions.
    headers: Vec<String>,
}

/// The index of a column, or a `KeyError` naming the columns there are.
fn column_index(name: &str) -> PyResult<usize> {
    COLUMNS.iter().position(|c| *c == name).ok_or_else(|| {
        PyKeyError::new_err(format!(
            "column {name:?}: not a column of a run with sensitivities ({})",
            COLUMNS.join(", ")
        ))
    })
}

impl PySensitivities {
    fn direction_index(&self, path: &str) -> PyResult<usize> {
        self.directions.iter().position(|d| d == path).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "{path:?}: not a direction of this run (it has {})",
                self.directions.join(", ")
            ))
        })
    }
}

#[pymethods]
impl PySensitivities {
    /// Sample times in s, shape `(samples,)`.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.t.bind(py).clone()
    }

    /// The column names, the last axis of `values` and `derivatives`.
    #[getter]
    fn columns(&self) -> Vec<&'static str> {
        COLUMNS.to_vec()
    }

    /// The scenario paths, the first axis of `derivatives`, in the order asked.
    #[getter]
    fn directions(&self) -> Vec<String> {
        self.directions.clone()
    }

    /// The samples, shape `(samples, columns)`.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.values.bind(py).clone()
    }

    /// `derivatives[k, i, c]` = d column `c` at sample `i` / d `directions[k]`, in the
    /// column's unit per the path's unit; shape `(directions, samples, columns)`.
    #[getter]
    fn derivatives<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        self.derivatives.bind(py).clone()
    }

    /// Accepted steps of the integration of state and sensitivities.
    #[getter]
    fn steps(&self) -> u64 {
        self.steps
    }

    /// The column names `sedof run --sensitivity` writes for these derivatives,
    /// `d(column)/d(path) [unit]`, path by path, then column by column: the order of
    /// `derivatives.transpose(1, 0, 2).reshape(samples, -1)`.
    #[getter]
    fn headers(&self) -> Vec<String> {
        self.headers.clone()
    }

    /// The column ``name`` over the samples (a read-only view of ``values``).
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let c = column_index(name)?;
        self.values.bind(py).as_any().get_item((PySlice::full(py), c))
    }

    fn __contains__(&self, name: &str) -> bool {
        COLUMNS.contains(&name)
    }

    /// Number of samples.
    fn __len__(&self) -> usize {
        self.samples
    }

    /// One derivative over the samples.
    ///
    /// Parameters
    /// ----------
    /// path : str
    ///     One of ``directions``.
    /// column : str
    ///     One of ``columns``.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray
    ///     d ``column`` / d ``path`` at every sample (a read-only view of
    ///     ``derivatives``).
    ///
    /// Raises
    /// ------
    /// KeyError
    ///     ``path`` or ``column`` is not one of this run's.
    ///
    /// Examples
    /// --------
    /// >>> s = sedof.run("quick-release", sensitivities=["muscle.f_ae_max"])
    /// >>> s.derivative("muscle.f_ae_max", "f_m")[-1] > 0
    /// True
    fn derivative<'py>(&self, py: Python<'py>, path: &str, column: &str) -> PyResult<Bound<'py, PyAny>> {
        let (k, c) = (self.direction_index(path)?, column_index(column)?);
        self.derivatives.bind(py).as_any().get_item((k, PySlice::full(py), c))
    }

    /// The values and derivatives as pandas DataFrames indexed by time.
    ///
    /// Returns
    /// -------
    /// dict of str to pandas.DataFrame
    ///     ``"value"``: the samples; each path: its derivatives. Every frame has one
    ///     column per name of ``columns`` and the index ``t`` (s), as ``Run.to_pandas``.
    ///
    /// Raises
    /// ------
    /// ImportError
    ///     pandas is not installed.
    ///
    /// Examples
    /// --------
    /// >>> frames = sedof.run("quick-release", sensitivities=["muscle.f_ae_max"]).to_pandas()
    /// >>> sorted(frames)
    /// ['muscle.f_ae_max', 'value']
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let pandas = py.import("pandas").map_err(|e| {
            PyImportError::new_err(format!("Sensitivities.to_pandas needs pandas (pip install pandas): {e}"))
        })?;
        let index = pandas.getattr("Index")?.call((self.t.bind(py),), Some(&[("name", "t")].into_py_dict(py)?))?;
        let frame = |table: Bound<'py, PyAny>| -> PyResult<Bound<'py, PyAny>> {
            let d = PyDict::new(py);
            for (c, name) in COLUMNS.iter().enumerate() {
                d.set_item(name, table.get_item((PySlice::full(py), c))?)?;
            }
            let kwargs = PyDict::new(py);
            kwargs.set_item("index", &index)?;
            pandas.getattr("DataFrame")?.call((d,), Some(&kwargs))
        };
        let out = PyDict::new(py);
        out.set_item("value", frame(self.values.bind(py).clone().into_any())?)?;
        for (k, path) in self.directions.iter().enumerate() {
            out.set_item(path, frame(self.derivatives.bind(py).as_any().get_item(k)?)?)?;
        }
        Ok(out)
    }

    fn __copy__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __deepcopy__<'py>(slf: PyRef<'py, Self>, _memo: &Bound<'py, PyAny>) -> PyRef<'py, Self> {
        slf
    }

    /// Pickled as its arrays, directions and step count.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let state = PyDict::new(py);
        state.set_item("directions", self.directions.clone())?;
        state.set_item("t", self.t.bind(py))?;
        state.set_item("values", self.values.bind(py))?;
        state.set_item("derivatives", self.derivatives.bind(py))?;
        state.set_item("steps", self.steps)?;
        state.set_item("headers", self.headers.clone())?;
        let rebuild = py.import("sedof._sedof")?.getattr("_sensitivities_from_state")?;
        Ok((rebuild, (state,)))
    }

    fn __repr__(&self) -> String {
        format!(
            "<sedof.Sensitivities: {} samples, {} columns, d/d {}>",
            self.samples,
            COLUMNS.len(),
            self.directions.join(", ")
        )
    }
}

/// Runs `scenario` with sensitivities along `paths` off the interpreter (Ctrl-C stops it).
pub fn run(py: Python<'_>, scenario: &PyScenario, paths: Vec<String>) -> PyResult<PySensitivities> {
    if paths.is_empty() {
        return Err(PyValueError::new_err("sensitivities = []: name at least one scenario path"));
    }
    // t, the values and one block of derivatives per path.
    let per_sample = 1 + COLUMNS.len() * (1 + paths.len());
    crate::memory::check(py, &scenario.origin, &scenario.checked, per_sample)?;
    let cancel = Arc::new(AtomicBool::new(false));
    let control = Control { cancel: Some(cancel.clone()) };
    let checked = scenario.checked.clone();
    let outcome = offload(py, cancel, move || {
        let refs: Vec<&str> = paths.iter().map(String::as_str).collect();
        sensitivity::run(&checked, &refs, &control)
    })?;
    let origin = &scenario.origin;
    let resolved = scenario.checked.resolved();
    let s = outcome.map_err(|e| match &e {
        SensitivityError::Unsupported { path, .. } => match missing_field(resolved, path) {
            Some(why) => PyValueError::new_err(format!("sensitivity with respect to {path}: {why}")),
            None => PyValueError::new_err(e.to_string()),
        },
        SensitivityError::Setup(s) => errors::from_setup(py, origin, s),
        SensitivityError::Failed { t, .. } => {
            errors::solver_error(py, format!("{origin}: {e}"), "sensitivity_run", Some(*t), py.None())
        }
        // What the differentiated model does not cover (the error is non-exhaustive).
        _ => errors::from_message(py, origin, &e.to_string()),
    })?;
    let headers = sedof_output::sensitivity::headers(&s.directions, &scenario.checked)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let (n, c, k) = (s.len(), COLUMNS.len(), s.directions.len());
    let values = PyArray1::from_vec(py, s.values);
    let derivatives = PyArray1::from_vec(py, s.derivatives);
    make_readonly(&values);
    make_readonly(&derivatives);
    let values = values.reshape([n, c])?;
    let derivatives = derivatives.reshape([k, n, c])?;
    make_readonly(&values);
    make_readonly(&derivatives);
    Ok(PySensitivities {
        headers,
        directions: s.directions,
        t: crate::arrays::readonly(py, s.t),
        values: values.unbind(),
        derivatives: derivatives.unbind(),
        steps: s.steps,
        samples: n,
    })
}

/// Why a dotted path names no field of this scenario (resolved, defaults filled in),
/// or None when it does: a differentiable parameter the scenario lacks
/// (`muscle.closure.kappa` under the equilibrium closure) is told apart from a path
/// that is no parameter at all.
fn missing_field(resolved: &serde_json::Value, path: &str) -> Option<String> {
    let mut at = resolved;
    let mut walked: Vec<&str> = Vec::new();
    for part in path.split('.') {
        match at.get(part) {
            Some(next) => {
                walked.push(part);
                at = next;
            }
            None if walked.is_empty() => return None,
            None => {
                let parent = walked.join(".");
                let mut shown = at.to_string();
                if shown.len() > 120 {
                    shown = format!("{}...", &shown[..shown.char_indices().nth(117).map_or(shown.len(), |(i, _)| i)]);
                }
                let hint = if path.starts_with("muscle.closure.") {
                    " (kappa is a field of the gearing closure: set muscle.closure = {\"type\": \"gearing\", \"kappa\": 0.2} first)"
                } else {
                    ""
                };
                return Some(format!(
                    "this scenario has no field {path}: {parent} = {shown} has no {part:?}; \
                     a path can be differentiated only where the scenario has its field{hint}"
                ));
            }
        }
    }
    None
}

/// A Sensitivities from the state its `__reduce__` gave.
#[pyfunction]
pub fn _sensitivities_from_state(py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<PySensitivities> {
    crate::arrays::ensure_numpy(py)?;
    let item = |k: &str| {
        state.get_item(k)?.ok_or_else(|| {
            PyValueError::new_err(format!("Sensitivities state: no {k:?} (not a pickled sedof.Sensitivities)"))
        })
    };
    let directions: Vec<String> = item("directions")?.extract()?;
    let t: Bound<'_, PyArray1<f64>> = item("t")?.extract()?;
    let values: Bound<'_, PyArray2<f64>> = item("values")?.extract()?;
    let derivatives: Bound<'_, PyArray3<f64>> = item("derivatives")?.extract()?;
    let steps: u64 = item("steps")?.extract()?;
    let headers: Vec<String> = item("headers")?.extract()?;
    let n = t.len();
    if values.shape() != [n, COLUMNS.len()] || derivatives.shape() != [directions.len(), n, COLUMNS.len()] {
        return Err(PyValueError::new_err("Sensitivities state: the arrays' shapes do not fit together"));
    }
    make_readonly(&t);
    make_readonly(&values);
    make_readonly(&derivatives);
    Ok(PySensitivities {
        directions,
        t: t.unbind(),
        values: values.unbind(),
        derivatives: derivatives.unbind(),
        steps,
        samples: n,
        headers,
    })
}

//! `sedof.Sensitivities`: what `sedof.run(..., sensitivities=[...])` returns, the core's
//! run with forward sensitivities (`sedof_core::sensitivity::run`, full error control) as
//! numpy arrays with named axes: `values[sample, column]` and
//! `derivatives[direction, sample, column]`, the columns those of
//! `sedof_core::sensitivity::COLUMNS`, the directions the scenario paths asked for.

use crate::errors;
use crate::execute::offload;
use crate::scenario::PyScenario;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::{PyImportError, PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PySlice};
use sedof_core::integrate::Control;
use sedof_core::sensitivity::{self, SensitivityError, COLUMNS};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// A run's samples and their derivatives with respect to scenario paths.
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

    /// The column `name` over the samples (a view of `values`).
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

    /// d `column` / d `path` over the samples (a view of `derivatives`).
    fn derivative<'py>(&self, py: Python<'py>, path: &str, column: &str) -> PyResult<Bound<'py, PyAny>> {
        let (k, c) = (self.direction_index(path)?, column_index(column)?);
        self.derivatives.bind(py).as_any().get_item((k, PySlice::full(py), c))
    }

    /// A dict of pandas DataFrames: `"value"` holds the samples, each path its
    /// derivatives; each frame has the column `t` first, then the columns.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let pandas = py.import("pandas").map_err(|e| {
            PyImportError::new_err(format!("Sensitivities.to_pandas needs pandas (pip install pandas): {e}"))
        })?;
        let frame = |table: Bound<'py, PyAny>| -> PyResult<Bound<'py, PyAny>> {
            let d = PyDict::new(py);
            d.set_item("t", self.t.bind(py))?;
            for (c, name) in COLUMNS.iter().enumerate() {
                d.set_item(name, table.get_item((PySlice::full(py), c))?)?;
            }
            pandas.getattr("DataFrame")?.call1((d,))
        };
        let out = PyDict::new(py);
        out.set_item("value", frame(self.values.bind(py).clone().into_any())?)?;
        for (k, path) in self.directions.iter().enumerate() {
            out.set_item(path, frame(self.derivatives.bind(py).as_any().get_item(k)?)?)?;
        }
        Ok(out)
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
    let cancel = Arc::new(AtomicBool::new(false));
    let control = Control { cancel: Some(cancel.clone()) };
    let checked = scenario.checked.clone();
    let outcome = offload(py, cancel, move || {
        let refs: Vec<&str> = paths.iter().map(String::as_str).collect();
        sensitivity::run(&checked, &refs, &control)
    })?;
    let origin = &scenario.origin;
    let s = outcome.map_err(|e| match &e {
        SensitivityError::Unsupported { .. } => PyValueError::new_err(e.to_string()),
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
    Ok(PySensitivities {
        headers,
        directions: s.directions,
        t: PyArray1::from_vec(py, s.t).unbind(),
        values: PyArray1::from_vec(py, s.values).reshape([n, c])?.unbind(),
        derivatives: PyArray1::from_vec(py, s.derivatives).reshape([k, n, c])?.unbind(),
        steps: s.steps,
        samples: n,
    })
}

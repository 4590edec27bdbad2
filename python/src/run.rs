//! `sedof.Run`: what one run produced. Columns are float64 numpy arrays that own the
//! Rust buffers the run filled (no copy, no per-element Python object), named as the
//! CSV's columns (then `a_m`, `f_m0` and `load_velocity`, which only the MCAP channels
//! carry); the summary is the dict `sedof run --json` prints; the events are the MCAP
//! `/events` rows. `write_mcap` and `write_csv` run the scenario again into the
//! same sinks `sedof run` uses (a run is deterministic), so the files are the CLI's byte
//! for byte while a Run keeps nothing but its columns.

use crate::json;
use crate::recorder::{self, Recorder};
use crate::scenario::PyScenario;
use numpy::{PyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::{PyImportError, PyKeyError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sedof_core::integrate::{self, Control, Report, RunError, Sink};
use sedof_core::problem::Event;
use sedof_core::problem::Problem;
use sedof_output::csv::CsvSink;
use sedof_output::mcap::{Compression, Encoding, McapOptions, McapSink, ScenarioFile};
use serde_json::Value;
use std::borrow::Cow;
use std::path::PathBuf;
use std::sync::OnceLock;

/// What a `Run` made by `sedof.run` knows of its run (absent for one read from a file).
pub struct Recorded {
    /// The columns and events.
    pub recorder: Recorder,
    /// The run's report.
    pub report: Report,
    /// The scenario it ran (its text is the MCAP attachment).
    pub scenario: PyScenario,
}

impl Recorded {
    /// Runs the scenario again into `sink` (the run is deterministic: the same samples,
    /// steps and events reach the sink as reached the recorder), and checks that it ended
    /// as this run did.
    fn rerun_into(&self, sink: &mut dyn Sink) -> Result<(), String> {
        let problem = Problem::new(&self.scenario.checked).map_err(|e| e.to_string())?;
        let again = integrate::run(&problem, sink, &Control::default());
        if let Err(RunError::Output(e)) = &again.outcome {
            return Err(e.to_string());
        }
        let same_end = again.samples == self.report.samples
            && again.last.map(|l| l.state.t.to_bits()) == self.report.last.map(|l| l.state.t.to_bits());
        if !same_end {
            return Err(format!(
                "the scenario ran to {} samples this time, not {} (a run cut by solver.max_wall_time is not repeatable); the file holds the new run",
                again.samples, self.report.samples
            ));
        }
        Ok(())
    }
}

/// One event as a row (the `/events` channel's fields).
#[derive(Debug, Clone)]
pub struct EventRow {
    /// Its kind (`length_step`, `release`, ...).
    pub kind: Cow<'static, str>,
    /// Time in s.
    pub t: f64,
    /// The jump (unit by kind).
    pub jump: f64,
    /// Work done at the event in J.
    pub work: f64,
    /// Energy lost at the event in J.
    pub loss: f64,
}

impl From<&Event> for EventRow {
    fn from(e: &Event) -> Self {
        EventRow { kind: Cow::Borrowed(e.kind.as_str()), t: e.t, jump: e.jump, work: e.work, loss: e.loss }
    }
}

/// A run's columns, summary and events.
#[pyclass(name = "Run", module = "sedof", frozen)]
pub struct PyRun {
    names: Vec<Cow<'static, str>>,
    units: Vec<Cow<'static, str>>,
    arrays: Vec<Py<PyArray1<f64>>>,
    summary: Value,
    summary_py: OnceLock<Py<PyAny>>,
    events: Vec<EventRow>,
    kept_samples: bool,
    len: usize,
    recorded: Option<Recorded>,
}

impl PyRun {
    /// The run `sedof.run` made: its columns go to numpy without a copy.
    pub fn from_run(py: Python<'_>, mut recorded: Recorded, summary: Value) -> PyRun {
        let kept = recorded.recorder.keeps_samples();
        let columns = std::mem::take(&mut recorded.recorder.columns);
        let len = columns.first().map_or(0, Vec::len);
        let arrays = columns.into_iter().map(|c| PyArray1::from_vec(py, c).unbind()).collect();
        PyRun {
            names: recorder::columns().map(|q| Cow::Borrowed(q.name)).collect(),
            units: recorder::columns().map(|q| Cow::Borrowed(q.unit)).collect(),
            arrays,
            summary,
            summary_py: OnceLock::new(),
            events: recorded.recorder.events.iter().map(EventRow::from).collect(),
            kept_samples: kept,
            len,
            recorded: Some(recorded),
        }
    }

    /// A run read back from a file: its columns, summary and events.
    pub fn from_columns(
        py: Python<'_>,
        columns: Vec<(String, String, Vec<f64>)>,
        summary: Value,
        events: Vec<EventRow>,
    ) -> PyRun {
        let mut names = Vec::new();
        let mut units = Vec::new();
        let mut arrays = Vec::new();
        let len = columns.first().map_or(0, |c| c.2.len());
        for (n, u, v) in columns {
            names.push(Cow::Owned(n));
            units.push(Cow::Owned(u));
            arrays.push(PyArray1::from_vec(py, v).unbind());
        }
        PyRun {
            names,
            units,
            arrays,
            summary,
            summary_py: OnceLock::new(),
            events,
            kept_samples: true,
            len,
            recorded: None,
        }
    }

    fn recorded(&self, what: &str) -> PyResult<&Recorded> {
        match &self.recorded {
            Some(r) if r.recorder.keeps_samples() => Ok(r),
            Some(_) => Err(PyValueError::new_err(format!(
                "{what}: this run kept no samples (outputs=\"summary\"); run it with outputs=\"samples\""
            ))),
            None => Err(PyValueError::new_err(format!(
                "{what}: this run was read from a file or unpickled and holds its columns, not the run; run the scenario to write files"
            ))),
        }
    }
}

#[pymethods]
impl PyRun {
    /// The column `name` (`"t"`, `"f_m"`, ...) as a float64 array (NaN where the CSV cell
    /// is empty).
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if !self.kept_samples {
            return Err(PyKeyError::new_err(format!(
                "{name}: this run kept no samples (outputs=\"summary\"); run it with outputs=\"samples\""
            )));
        }
        match self.names.iter().position(|n| n == name) {
            Some(i) => Ok(self.arrays[i].bind(py).clone()),
            None => Err(PyKeyError::new_err(format!("{name}: no such column; columns: {}", self.columns().join(", ")))),
        }
    }

    fn __contains__(&self, name: &str) -> bool {
        self.kept_samples && self.names.iter().any(|n| n == name)
    }

    fn __len__(&self) -> usize {
        if self.kept_samples {
            self.len
        } else {
            0
        }
    }

    /// Time in s (the column `"t"`).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.__getitem__(py, "t")
    }

    /// The column names, in the CSV's order (empty for `outputs="summary"`).
    #[getter]
    fn columns(&self) -> Vec<String> {
        if self.kept_samples {
            self.names.iter().map(|n| n.to_string()).collect()
        } else {
            Vec::new()
        }
    }

    /// Each column's SI unit (`"1"` for dimensionless).
    #[getter]
    fn units(&self) -> Vec<(String, String)> {
        if self.kept_samples {
            self.names.iter().zip(&self.units).map(|(n, u)| (n.to_string(), u.to_string())).collect()
        } else {
            Vec::new()
        }
    }

    /// The summary `sedof run --json` prints, as a dict.
    #[getter]
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        if let Some(s) = self.summary_py.get() {
            return Ok(s.clone_ref(py));
        }
        let s = json::to_py(py, &self.summary)?.unbind();
        Ok(self.summary_py.get_or_init(|| s).clone_ref(py))
    }

    /// The events: dicts with `kind`, `t`, `jump`, `work`, `loss`.
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for e in &self.events {
            let d = PyDict::new(py);
            d.set_item("kind", e.kind.as_ref())?;
            d.set_item("t", e.t)?;
            d.set_item("jump", e.jump)?;
            d.set_item("work", e.work)?;
            d.set_item("loss", e.loss)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The columns as a pandas DataFrame (pandas is imported here, and only here).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py
            .import("pandas")
            .map_err(|e| PyImportError::new_err(format!("Run.to_pandas needs pandas (pip install pandas): {e}")))?;
        let d = PyDict::new(py);
        if self.kept_samples {
            for (n, a) in self.names.iter().zip(&self.arrays) {
                d.set_item(n, a.bind(py))?;
            }
        }
        pandas.getattr("DataFrame")?.call1((d,))
    }

    /// Writes the run as `sedof run -o PATH` does (same bytes for the same scenario and
    /// options). `encoding`: `"protobuf"` (default) or `"json"`; `compression`: `"zstd"`
    /// (default), `"lz4"` or `"none"`.
    #[pyo3(signature = (path, *, encoding = "protobuf", compression = "zstd", record_timing = false))]
    fn write_mcap(
        &self,
        py: Python<'_>,
        path: PathBuf,
        encoding: &str,
        compression: &str,
        record_timing: bool,
    ) -> PyResult<()> {
        let r = self.recorded("write_mcap")?;
        let encoding = Encoding::ALL.into_iter().find(|e| e.name() == encoding).ok_or_else(|| {
            PyValueError::new_err(format!("encoding = {encoding:?}: must be \"protobuf\" or \"json\""))
        })?;
        let compression = Compression::ALL.into_iter().find(|c| c.name() == compression).ok_or_else(|| {
            PyValueError::new_err(format!("compression = {compression:?}: must be \"zstd\", \"lz4\" or \"none\""))
        })?;
        let opts = McapOptions { compression, encoding, record_timing, ..McapOptions::default() };
        let shown = path.display().to_string();
        py.detach(|| {
            let file = ScenarioFile { name: &r.scenario.file_name, bytes: r.scenario.text.as_bytes() };
            let mut sink = McapSink::create(&path, Some(file), &opts).map_err(|e| e.to_string())?;
            r.rerun_into(&mut sink)
        })
        .map_err(|e| PyOSError::new_err(format!("write_mcap {shown}: {e}")))
    }

    /// Writes the samples as `sedof run --csv PATH` does (same bytes).
    fn write_csv(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let r = self.recorded("write_csv")?;
        let shown = path.display().to_string();
        py.detach(|| {
            let mut sink = CsvSink::create(&path).map_err(|e| e.to_string())?;
            r.rerun_into(&mut sink)
        })
        .map_err(|e| PyOSError::new_err(format!("write_csv {shown}: {e}")))
    }

    /// Pickling (a Run crosses processes, as in `sedof.dask.map_runs`) as plain data:
    /// columns, units, summary (its JSON text) and events. The Run unpickled holds
    /// those, not the run: like one read from a file, it writes no files.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let state = PyDict::new(py);
        state.set_item("names", self.names.iter().map(|n| n.as_ref()).collect::<Vec<_>>())?;
        state.set_item("units", self.units.iter().map(|u| u.as_ref()).collect::<Vec<_>>())?;
        state.set_item("arrays", self.arrays.iter().map(|a| a.bind(py)).collect::<Vec<_>>())?;
        state.set_item("summary", self.summary.to_string())?;
        let events: Vec<_> = self.events.iter().map(|e| (e.kind.as_ref(), e.t, e.jump, e.work, e.loss)).collect();
        state.set_item("events", events)?;
        state.set_item("kept_samples", self.kept_samples)?;
        let rebuild = py.import("sedof._sedof")?.getattr("_run_from_state")?;
        Ok((rebuild, (state,)))
    }

    fn __repr__(&self) -> String {
        let status = self.summary.get("status").and_then(Value::as_str).unwrap_or("read");
        let name = self.summary.get("scenario").and_then(Value::as_str).unwrap_or("?");
        format!("Run({name:?}, status={status}, samples={}, columns={})", self.__len__(), self.columns().len())
    }
}

/// A Run from the state its `__reduce__` gave (columns, units, summary text, events).
#[pyfunction]
pub fn _run_from_state(py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<Py<PyRun>> {
    let item = |k: &str| {
        state
            .get_item(k)?
            .ok_or_else(|| PyValueError::new_err(format!("Run state: no {k:?} (not a pickled sedof.Run)")))
    };
    let names: Vec<String> = item("names")?.extract()?;
    let units: Vec<String> = item("units")?.extract()?;
    let arrays: Vec<Py<PyArray1<f64>>> = item("arrays")?.extract()?;
    let text: String = item("summary")?.extract()?;
    let summary = sedof_core::scenario::read::parse_json(&text)
        .map_err(|e| PyValueError::new_err(format!("Run state: summary: {e}")))?;
    let events: Vec<(String, f64, f64, f64, f64)> = item("events")?.extract()?;
    let kept_samples: bool = item("kept_samples")?.extract()?;
    // A run that kept no samples has its column names but no arrays.
    if names.len() != units.len() || (kept_samples && names.len() != arrays.len()) {
        return Err(PyValueError::new_err("Run state: names, units and arrays differ in length"));
    }
    let len = arrays.first().map_or(0, |a| a.bind(py).len());
    let run = PyRun {
        names: names.into_iter().map(Cow::Owned).collect(),
        units: units.into_iter().map(Cow::Owned).collect(),
        arrays,
        summary,
        summary_py: OnceLock::new(),
        events: events
            .into_iter()
            .map(|(kind, t, jump, work, loss)| EventRow { kind: Cow::Owned(kind), t, jump, work, loss })
            .collect(),
        kept_samples,
        len,
        recorded: None,
    };
    Py::new(py, run)
}

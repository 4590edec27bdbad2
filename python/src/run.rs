//! `sedof.Run`: what one run produced. Columns are float64 numpy arrays that own the
//! Rust buffers the run filled (no copy, no per-element Python object), named as the
//! CSV's columns (then `a_m`, `f_m0` and `load_velocity`, which only the MCAP channels
//! carry); the summary is the dict `sedof run --json` prints; the events are the MCAP
//! `/events` rows. `write_mcap` and `write_csv` run the scenario again into the
//! same sinks `sedof run` uses (a run is deterministic), so the files are the CLI's byte
//! for byte while a Run keeps nothing but its columns. The arrays are read-only
//! (`arrays.rs`): one buffer serves every access.

use crate::arrays;
use crate::json;
use crate::recorder::{self, Recorder};
use crate::scenario::PyScenario;
use numpy::{PyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::{PyImportError, PyKeyError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{IntoPyDict, PyDict, PyList};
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

/// What one run produced: its columns as float64 numpy arrays, its summary, its events.
///
/// Made by ``sedof.run``, ``sedof.run_many`` and ``sedof.read_mcap``; not constructed
/// directly. A Run pickles (as its columns, units, summary and events).
///
/// Attributes
/// ----------
/// t : numpy.ndarray
///     Time in s, one value per output sample (the column ``"t"``).
/// columns : list of str
///     The column names, as the CSV of ``sedof run --csv`` names them, then ``a_m``,
///     ``f_m0`` and ``load_velocity`` (empty for ``outputs="summary"``).
/// units : list of (str, str)
///     ``(column, SI unit)`` pairs (``"1"`` for dimensionless).
/// summary : dict
///     What ``sedof run --json`` prints: final state, solver statistics, energy
///     balance, status, warnings, ``wall_time_s``.
/// events : list of dict
///     The handled events: ``kind``, ``t`` (s), ``jump``, ``work`` and ``loss`` (J).
///
/// Examples
/// --------
/// >>> run = sedof.run("quick-release")
/// >>> run["f_m"].max() > 20
/// True
/// >>> len(run) == len(run.t)
/// True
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
        let arrays = columns.into_iter().map(|c| arrays::readonly(py, c)).collect();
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
            arrays.push(arrays::readonly(py, v));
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
    /// The column ``name`` (``"t"``, ``"f_m"``, ...) as a read-only float64 array (NaN
    /// where the CSV cell is empty).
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

    /// Time in s (the column ``"t"``), a read-only float64 array.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.__getitem__(py, "t")
    }

    /// The column names, in the CSV's order (empty for ``outputs="summary"``).
    #[getter]
    fn columns(&self) -> Vec<String> {
        if self.kept_samples {
            self.names.iter().map(|n| n.to_string()).collect()
        } else {
            Vec::new()
        }
    }

    /// ``(column, SI unit)`` pairs in column order (``"1"`` for dimensionless).
    #[getter]
    fn units(&self) -> Vec<(String, String)> {
        if self.kept_samples {
            self.names.iter().zip(&self.units).map(|(n, u)| (n.to_string(), u.to_string())).collect()
        } else {
            Vec::new()
        }
    }

    /// The summary ``sedof run --json`` prints, as a dict (for a file read back: its
    /// source, encoding and metadata).
    #[getter]
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        if let Some(s) = self.summary_py.get() {
            return Ok(s.clone_ref(py));
        }
        let s = json::to_py(py, &self.summary)?.unbind();
        Ok(self.summary_py.get_or_init(|| s).clone_ref(py))
    }

    /// The events: dicts with ``kind``, ``t`` (s), ``jump``, ``work`` and ``loss`` (J).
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

    /// The columns as a pandas DataFrame indexed by time.
    ///
    /// Returns
    /// -------
    /// pandas.DataFrame
    ///     One column per quantity but ``t``, which is the index (named ``"t"``, in
    ///     s); ``df.attrs["units"]`` maps every column and ``"t"`` to its SI unit. Empty
    ///     for a run that kept no samples. pandas is imported here, and only here.
    ///
    /// Raises
    /// ------
    /// ImportError
    ///     pandas is not installed.
    ///
    /// Examples
    /// --------
    /// >>> df = sedof.run("quick-release").to_pandas()
    /// >>> df.attrs["units"]["f_m"], df.index.name
    /// ('N', 't')
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py
            .import("pandas")
            .map_err(|e| PyImportError::new_err(format!("Run.to_pandas needs pandas (pip install pandas): {e}")))?;
        let d = PyDict::new(py);
        let units = PyDict::new(py);
        let mut index = None;
        if self.kept_samples {
            for ((n, u), a) in self.names.iter().zip(&self.units).zip(&self.arrays) {
                units.set_item(n.as_ref(), u.as_ref())?;
                if n == "t" {
                    index = Some(a.bind(py));
                } else {
                    d.set_item(n.as_ref(), a.bind(py))?;
                }
            }
        }
        let kwargs = PyDict::new(py);
        if let Some(t) = index {
            let idx = pandas.getattr("Index")?.call((t,), Some(&[("name", "t")].into_py_dict(py)?))?;
            kwargs.set_item("index", idx)?;
        }
        let df = pandas.getattr("DataFrame")?.call((d,), Some(&kwargs))?;
        df.getattr("attrs")?.set_item("units", units)?;
        Ok(df)
    }

    /// Writes the run as ``sedof run -o PATH`` does: the same bytes for the same
    /// scenario and options.
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     The MCAP file to write (it appears complete or not at all).
    /// encoding : {"protobuf", "json"}
    ///     Message encoding (``--encoding``).
    /// compression : {"zstd", "lz4", "none"}
    ///     Chunk compression (``--compression``).
    /// record_timing : bool
    ///     Also record the solver's step timing (``--record-timing``).
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     The run kept no samples, or was read from a file or unpickled.
    /// OSError
    ///     The file cannot be written.
    ///
    /// Examples
    /// --------
    /// >>> sedof.run("quick-release").write_mcap("quick-release.mcap")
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

    /// Writes the samples as ``sedof run --csv PATH`` does (the same bytes).
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     The CSV file to write.
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     The run kept no samples, or was read from a file or unpickled.
    /// OSError
    ///     The file cannot be written.
    ///
    /// Examples
    /// --------
    /// >>> sedof.run("quick-release").write_csv("quick-release.csv")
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
    crate::arrays::ensure_numpy(py)?;
    let arrays: Vec<Py<PyArray1<f64>>> = item("arrays")?.extract()?;
    arrays.iter().for_each(|a| crate::arrays::make_readonly(a.bind(py)));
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

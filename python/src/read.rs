//! `sedof.read_mcap(path) -> Run`: a file `sedof run` wrote (MCAP in either encoding, or
//! its CSV) read back through the shared reader `sedof_output::read::read_run`, so every
//! number is the one written, bit for bit. The Run holds the file's columns, its events
//! (from `/events`) and, as its summary, what the file says about the run: the source and
//! encoding, and the MCAP metadata records (`scenario`, `model`, `run`).

use crate::run::{EventRow, PyRun};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use sedof_output::read::{read_run, ReadError, Source};
use serde_json::{json, Value};
use std::borrow::Cow;
use std::path::PathBuf;

/// Reads a file ``sedof run`` wrote back into a ``Run``, every value as written.
///
/// Parameters
/// ----------
/// path : str or os.PathLike
///     An MCAP file (protobuf or JSON encoding) or the CSV of ``sedof run --csv``.
///
/// Returns
/// -------
/// Run
///     The file's columns and events; its ``summary`` holds ``source``, ``encoding``,
///     ``samples`` and the MCAP metadata records. It holds columns, not the run: its
///     ``write_mcap`` and ``write_csv`` raise ``ValueError``.
///
/// Raises
/// ------
/// FileNotFoundError
///     No such file.
/// ValueError
///     The file is not one ``sedof run`` wrote, or is damaged.
///
/// Examples
/// --------
/// >>> sedof.run("quick-release").write_mcap("qr.mcap")
/// >>> sedof.read_mcap("qr.mcap").summary["source"]
/// 'mcap'
#[pyfunction]
pub fn read_mcap(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyRun>> {
    crate::arrays::ensure_numpy(py)?;
    let table = py.detach(|| read_run(&path)).map_err(|e| match &e {
        ReadError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(e.to_string())
        }
        ReadError::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    })?;
    let (source, encoding) = match &table.source {
        Source::Csv => ("csv", Value::Null),
        Source::Mcap { encoding } => ("mcap", Value::String(encoding.clone())),
    };
    let metadata: serde_json::Map<String, Value> = table
        .metadata
        .iter()
        .map(|(name, rec)| {
            (name.clone(), Value::Object(rec.iter().map(|(k, v)| (k.clone(), Value::String(v.clone()))).collect()))
        })
        .collect();
    let scenario_name =
        table.metadata.get("scenario").and_then(|m| m.get("name")).map_or(Value::Null, |n| Value::String(n.clone()));
    let summary = json!({
        "scenario": scenario_name,
        "source": source,
        "encoding": encoding,
        "samples": table.len(),
        "metadata": metadata,
    });
    let number = |r: &sedof_output::read::Record, k: &str| r.fields.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
    let events = table
        .events()
        .iter()
        .map(|r| EventRow {
            kind: Cow::Owned(r.fields.get("kind").and_then(Value::as_str).unwrap_or("").to_string()),
            t: number(r, "t"),
            jump: number(r, "jump"),
            work: number(r, "work"),
            loss: number(r, "loss"),
        })
        .collect();
    let columns = table.columns.into_iter().map(|c| (c.name, c.unit, c.values)).collect();
    Py::new(py, PyRun::from_columns(py, columns, summary, events))
}

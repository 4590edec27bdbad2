//! Arguments of the wrong kind, refused with a message that names the argument, its
//! value and the rule (`threads = -1: must be at least 1`), instead of pyo3's generic
//! conversion errors (`can't convert negative int to unsigned`, `Can't extract 'str' to
//! 'Vec'`), which name neither.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};
use std::path::PathBuf;

/// The most threads one call may ask for. A run thread costs its stack (2 MiB reserved)
/// and little else, but thousands of them only add switching: no machine sedof runs on
/// has that many cores, and a typo (`threads=10**6`) would otherwise start a million.
pub const MAX_THREADS: usize = 1024;

/// `repr()` of a value, for messages (its type's name when even that fails).
pub fn shown(obj: &Bound<'_, PyAny>) -> String {
    obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| type_name(obj))
}

/// The name of a value's type.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// A whole number of at least `min` (and at most `max`), named `name` in messages.
pub fn count(name: &str, obj: &Bound<'_, PyAny>, min: usize, max: Option<usize>) -> PyResult<usize> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!("{name} = {}: must be a whole number, not a bool", shown(obj))));
    }
    let n: i128 = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!("{name} = {}: must be a whole number, not {}", shown(obj), type_name(obj)))
    })?;
    if n < min as i128 {
        return Err(PyValueError::new_err(format!("{name} = {n}: must be at least {min}")));
    }
    if let Some(max) = max.filter(|m| n > *m as i128) {
        return Err(PyValueError::new_err(format!("{name} = {n}: must be at most {max}")));
    }
    Ok(n as usize)
}

/// A whole number already extracted as i64 (so that -1 reaches this check instead of an
/// `OverflowError`), at least `min`.
pub fn at_least(name: &str, n: i64, min: usize) -> PyResult<usize> {
    usize::try_from(n)
        .ok()
        .filter(|v| *v >= min)
        .ok_or_else(|| PyValueError::new_err(format!("{name} = {n}: must be at least {min}")))
}

/// `threads=`: None (one per core) or a whole number in 1..=MAX_THREADS.
pub fn threads(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => {
            count("threads", o, 1, Some(MAX_THREADS)).map(Some).map_err(|e| note(o.py(), e, " (or None: one per core)"))
        }
    }
}

/// The error with `extra` added to its message (same type).
fn note(py: Python<'_>, e: PyErr, extra: &str) -> PyErr {
    let message = format!("{}{extra}", e.value(py));
    if e.is_instance_of::<PyTypeError>(py) {
        PyTypeError::new_err(message)
    } else {
        PyValueError::new_err(message)
    }
}

/// The cores of this machine (1 when unknown), at most MAX_THREADS.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()).min(MAX_THREADS)
}

/// A number (int, float or numpy scalar), named `name` in messages.
pub fn number(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!("{name} = {}: must be a number, not {}", shown(obj), type_name(obj))));
    }
    obj.extract::<f64>()
        .map_err(|_| PyTypeError::new_err(format!("{name} = {}: must be a number, not {}", shown(obj), type_name(obj))))
}

/// An optional number.
pub fn opt_number(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    match obj {
        Some(o) if !o.is_none() => number(name, o).map(Some),
        _ => Ok(None),
    }
}

/// Whether `obj` is one path-like value (a str or an `os.PathLike`).
fn is_one_path(obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    Ok(obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")?)
}

/// A list of items where one str would be iterated character by character: refused.
fn items<'py>(name: &str, obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Vec<Bound<'py, PyAny>>> {
    if is_one_path(obj)? {
        return Err(PyTypeError::new_err(format!(
            "{name} = {}: must be a list of {what}, not one {} (write [{}] for one)",
            shown(obj),
            type_name(obj),
            shown(obj)
        )));
    }
    if obj.is_instance_of::<PyDict>() {
        return Err(PyTypeError::new_err(format!("{name}: must be a list of {what}, not a dict")));
    }
    let iter = obj.try_iter().map_err(|_| {
        PyTypeError::new_err(format!("{name} = {}: must be a list of {what}, not {}", shown(obj), type_name(obj)))
    })?;
    iter.collect()
}

/// A list of paths (str or os.PathLike), named `name` in messages.
pub fn paths(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<PathBuf>> {
    items(name, obj, "paths")?
        .iter()
        .enumerate()
        .map(|(i, item)| {
            if !is_one_path(item)? {
                return Err(PyTypeError::new_err(format!(
                    "{name}[{i}] = {}: must be a path (str or os.PathLike), not {}",
                    shown(item),
                    type_name(item)
                )));
            }
            item.extract::<PathBuf>()
        })
        .collect()
}

/// A list of strings, named `name` in messages.
pub fn strings(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    items(name, obj, "str")?
        .iter()
        .enumerate()
        .map(|(i, item)| {
            item.cast::<PyString>().map(|s| s.to_string()).map_err(|_| {
                PyTypeError::new_err(format!("{name}[{i}] = {}: must be a str, not {}", shown(item), type_name(item)))
            })
        })
        .collect()
}

/// An optional list of strings.
pub fn opt_strings(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<String>>> {
    match obj {
        Some(o) if !o.is_none() => strings(name, o).map(Some),
        _ => Ok(None),
    }
}

/// A str, named `name` in messages.
pub fn string(name: &str, obj: &Bound<'_, PyAny>, example: &str) -> PyResult<String> {
    obj.cast::<PyString>().map(|s| s.to_string()).map_err(|_| {
        PyTypeError::new_err(format!("{name} = {}: must be a str ({example}), not {}", shown(obj), type_name(obj)))
    })
}

//! JSON values between Rust and Python: `serde_json::Value` to plain Python objects
//! (dict, list, float, int, str, bool, None), and Python objects to JSON through the
//! standard library's `json` module (so a Python float arrives bit for bit: `json.dumps`
//! writes the shortest text that reads back to the same double).

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyList, PyString};
use serde_json::Value;

/// A JSON value as a plain Python object.
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for x in items {
                list.append(to_py(py, x)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, x) in map {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// numpy scalars and arrays as plain Python values for `json.dumps` (`.item()`,
/// `.tolist()`); anything else is refused with the type's name.
#[pyfunction]
fn plain(obj: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
    for m in ["tolist", "item"] {
        if obj.hasattr(m)? {
            return Ok(obj.call_method0(m)?.unbind());
        }
    }
    Err(PyTypeError::new_err(format!(
        "a scenario value of type {} is not JSON (use numbers, strings, booleans, lists and dicts)",
        obj.get_type().name()?
    )))
}

/// The JSON text of a Python object. NaN and infinities are written as Python's `json`
/// writes them (`NaN`, `Infinity`), which is not JSON: the scenario reader then refuses
/// them with the field's path and its rule, as it does in a file.
pub fn dumps(obj: &Bound<'_, PyAny>, indent: Option<usize>) -> PyResult<String> {
    let py = obj.py();
    let kwargs = PyDict::new(py);
    kwargs.set_item("allow_nan", true)?;
    kwargs.set_item("default", wrap_pyfunction!(plain, py)?)?;
    if let Some(i) = indent {
        kwargs.set_item("indent", i)?;
    }
    py.import("json")?.call_method("dumps", (obj,), Some(&kwargs))?.extract()
}

//! numpy arrays handed out: imported fallibly, and read-only.
//!
//! * The `numpy` crate imports numpy the first time an array is made and panics if that
//!   import fails, so a Ctrl-C during the first numpy import (a second or so on a cold
//!   disk) became `PanicException: Failed to access NumPy array API capsule`.
//!   [`ensure_numpy`] imports it first through the crate's fallible function, so the
//!   import's own exception (`KeyboardInterrupt`, `ImportError`) is what the caller sees,
//!   and the crate's later access finds the module loaded.
//! * Every array a `Run` or `Sensitivities` hands out is one buffer shared by every
//!   access (`r["f_m"]` twice is the same array), so a write through one would change
//!   what every later access sees: they are read-only (`r["f_m"].copy()` is writeable).

use numpy::{PyArray, PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

static NUMPY_READY: AtomicBool = AtomicBool::new(false);

/// Imports numpy's multiarray module unless done already; its error (`KeyboardInterrupt`
/// during the import, `ImportError`) is raised as it is.
pub fn ensure_numpy(py: Python<'_>) -> PyResult<()> {
    if !NUMPY_READY.load(Ordering::Acquire) {
        numpy::get_array_module(py)?;
        NUMPY_READY.store(true, Ordering::Release);
    }
    Ok(())
}

/// Clears the array's WRITEABLE flag.
pub fn make_readonly<D: numpy::ndarray::Dimension>(a: &Bound<'_, PyArray<f64, D>>) {
    // A new array is borrowed by no one; should it be (an unpickled array shared with
    // another object), it stays as it is rather than failing the call.
    if let Ok(rw) = a.try_readwrite() {
        drop(rw.make_nonwriteable());
    }
}

/// A read-only float64 array that owns `values` (no copy). Call [`ensure_numpy`] first.
pub fn readonly(py: Python<'_>, values: Vec<f64>) -> Py<PyArray1<f64>> {
    let a = PyArray1::from_vec(py, values);
    make_readonly(&a);
    a.unbind()
}

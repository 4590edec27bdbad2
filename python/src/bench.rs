//! A benchmark hook (`sedof._sedof._core_seconds`): the time the Rust side alone takes for
//! what `sedof.run(scenario, outputs=...)` does (set up the problem, run it into the same
//! recorder, build the summary), so that `bench/python_overhead.py` can subtract it from
//! the time of the Python call and report the binding's own overhead.

use crate::recorder::Recorder;
use crate::scenario::PyScenario;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use sedof_core::integrate::{self, Control};
use sedof_core::problem::Problem;
use std::time::Instant;

/// Seconds per run of the Rust side alone, the mean over `n` runs (GIL released).
#[pyfunction]
#[pyo3(signature = (scenario, n, *, outputs = "summary"))]
pub fn _core_seconds(py: Python<'_>, scenario: &PyScenario, n: usize, outputs: &str) -> PyResult<f64> {
    let keep = outputs == "samples";
    if n == 0 {
        return Err(PyValueError::new_err("n = 0: must be at least 1"));
    }
    let checked = scenario.checked.clone();
    py.detach(move || {
        let started = Instant::now();
        for _ in 0..n {
            let problem = Problem::new(&checked).map_err(|e| e.to_string())?;
            let mut recorder = Recorder::new(keep);
            let report = integrate::run(&problem, &mut recorder, &Control::default());
            std::hint::black_box(sedof_core::summary::summary(&checked, &problem, &report, report.wall_time_s));
            std::hint::black_box(recorder);
        }
        Ok::<f64, String>(started.elapsed().as_secs_f64() / n as f64)
    })
    .map_err(PyValueError::new_err)
}

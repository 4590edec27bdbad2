//! The native module `sedof._sedof` of the Python package (`python/sedof`): the same
//! Rust functions the command line calls, with numpy arrays and Python exceptions
//! (`docs/python.md`). Nothing here simulates or formats on its own: scenarios are
//! checked by `sedof_core::scenario`, runs made by `sedof_core::integrate::run`, files
//! written by `sedof_output`'s sinks, summaries built by `sedof_core::summary`.

mod api;
mod args;
mod arrays;
mod bench;
mod cli;
mod errors;
mod execute;
mod fit;
mod json;
mod memory;
mod pool;
mod read;
mod recorder;
mod run;
mod scenario;
mod sensitivities;
mod tools;

use pyo3::prelude::*;

#[pymodule]
fn _sedof(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<run::PyRun>()?;
    m.add_class::<sensitivities::PySensitivities>()?;
    errors::add_defaults(py)?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("SolverError", py.get_type::<errors::SolverError>())?;
    m.add_function(wrap_pyfunction!(api::run, m)?)?;
    m.add_function(wrap_pyfunction!(api::run_many, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(read::read_mcap, m)?)?;
    m.add_function(wrap_pyfunction!(tools::analytic, m)?)?;
    m.add_function(wrap_pyfunction!(tools::hill, m)?)?;
    m.add_function(wrap_pyfunction!(tools::validate, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add_function(wrap_pyfunction!(bench::_core_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(run::_run_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::_scenario_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivities::_sensitivities_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(cli::_main, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

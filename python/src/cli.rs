//! The `sedof` console command of the Python package (`[project.scripts]` in
//! `pyproject.toml`, `sedof/__main__.py`): the command line's own main
//! (`sedof_cli::main_with_args`, the function `target/release/sedof` runs), so the
//! installed command has every subcommand, flag, message and exit code of the binary.

use pyo3::prelude::*;
use std::ffi::OsString;
use std::process::ExitCode;

/// Runs the ``sedof`` command line on ``argv`` and returns its exit code.
///
/// Not API: the ``sedof`` console command (``python -m sedof``) calls it once per
/// process, with ``sys.argv``. It installs the command line's own signal handling
/// (SIGPIPE to its default, its Ctrl-C handler) in this process, as the binary does.
///
/// Parameters
/// ----------
/// argv : list of str
///     The arguments, the program's name first.
///
/// Returns
/// -------
/// int
///     The exit code (0 done, 1 runtime error, 2 invalid input, 3 solver failure, 130
///     interrupted).
#[pyfunction]
pub fn _main(py: Python<'_>, argv: Vec<OsString>) -> u8 {
    let code = py.detach(|| {
        let code = sedof_cli::main_with_args(argv);
        // A library has no Rust `main` to flush standard output at the end: do it here.
        let _ = std::io::Write::flush(&mut std::io::stdout());
        code
    });
    // `ExitCode` does not give its number back; it compares, so find the one it is.
    (0..=u8::MAX).find(|c| ExitCode::from(*c) == code).unwrap_or(1)
}

//! Reading a scenario file, applying `--set` overrides and checking it: the two-stage
//! load every subcommand shares. Every failure here is invalid input (exit 2).
//!
//! A scenario argument that is no file here but names a shipped scenario
//! (`quick-release`, `scenarios/quick-release.json`) loads the copy compiled into the
//! program, with a one-line note on stderr (silenced by `-q`).

use crate::error::{CliError, CliResult};
use anyhow::anyhow;
use sedof_core::problem::Problem;
use sedof_core::scenario::{set, shipped, Scenario};
use serde_json::Value;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set by `-q`: notes (and warnings) are not printed.
static QUIET: AtomicBool = AtomicBool::new(false);

/// Silences [`note`] for the rest of the process (`-q`).
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether `-q` was given.
pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// Prints a line on stderr unless `-q` was given (notes and warnings; never errors).
pub fn note(line: &str) {
    if !quiet() {
        eprintln!("{line}");
    }
}

/// The scenario text: the file, else the shipped scenario the argument names.
pub fn read_text(path: &Path) -> CliResult<String> {
    if path.is_dir() {
        return Err(CliError::invalid(anyhow!("{}: is a directory, not a scenario file", path.display())));
    }
    match sedof_core::scenario::read::read_file(path) {
        Ok(text) => Ok(text),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => match path.to_str().and_then(shipped::find) {
            Some(s) => {
                note(&format!(
                    "note: {} is not a file here; using the shipped scenario {} compiled into sedof",
                    path.display(),
                    s.name()
                ));
                Ok(s.text.to_string())
            }
            None => Err(CliError::invalid(anyhow!(
                "cannot read scenario {}: {e} (nor is it a shipped scenario: `sedof scenarios` lists them)",
                path.display()
            ))),
        },
        Err(e) => Err(CliError::invalid(anyhow!("cannot read scenario {}: {e}", path.display()))),
    }
}

/// The scenario file as JSON, with overrides applied.
pub fn read_value(path: &Path, sets: &[String]) -> CliResult<(Value, String)> {
    let text = read_text(path)?;
    // `parse_json` names the field a syntax error sits in (and the rule for 1e999 / NaN).
    let mut value: Value = sedof_core::scenario::read::parse_json(&text)
        .map_err(|e| CliError::invalid(anyhow!("{}: {e}", path.display())))?;
    for s in sets {
        set::apply(&mut value, s).map_err(CliError::invalid)?;
    }
    Ok((value, text))
}

/// Loads, overrides and checks a scenario, then sets up the problem; returns both (the
/// scenario for names and metadata, the problem for the run) and the file's text.
pub fn problem(path: &Path, sets: &[String]) -> CliResult<(Scenario, Problem, String)> {
    let (value, text) = read_value(path, sets)?;
    let scenario = Scenario::from_value(&value).map_err(|e| CliError::invalid(anyhow!("{}: {e}", path.display())))?;
    let problem = Problem::new(&scenario).map_err(|e| CliError::invalid(anyhow!("{}: {e}", path.display())))?;
    Ok((scenario, problem, text))
}

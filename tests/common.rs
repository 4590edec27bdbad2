//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A shipped scenario by file name.
pub fn scenario(name: &str) -> PathBuf {
    root().join("scenarios").join(name)
}

/// Every shipped scenario file.
pub fn all_scenarios() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

/// The name of a CSV header cell `name [unit]` (the header row of every CSV sedof writes).
pub fn bare(cell: &str) -> &str {
    cell.split_once(" [").map_or(cell, |(n, _)| n)
}

/// Runs the `sedof` binary with `args` in `dir`.
pub fn sedof(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sedof")).current_dir(dir).args(args).output().expect("sedof runs")
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Parses stdout as JSON.
pub fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}\nstderr: {}", stdout(o), stderr(o)))
}

/// Runs a scenario given as JSON through the library and returns its samples; the run
/// must complete and close its energy balance to 1e-6 of its largest term.
pub fn run_samples(v: &serde_json::Value) -> Vec<sedof_core::problem::Sample> {
    use sedof_core::integrate::{self, Control, VecSink};
    let scenario = sedof_core::scenario::Scenario::from_value(v).unwrap_or_else(|e| panic!("{e}\n{v:#}"));
    let problem = sedof_core::problem::Problem::new(&scenario).unwrap();
    let mut sink = VecSink::default();
    let report = integrate::run(&problem, &mut sink, &Control::default());
    if let Err(e) = &report.outcome {
        panic!("run failed: {e}");
    }
    assert!(report.relative_residual() < 1e-6, "energy residual {:e}", report.relative_residual());
    sink.samples
}

/// Sizes of the files process `pid` holds open in `dir`: outputs being written, which on
/// Linux are unnamed (`O_TMPFILE`, shown as `DIR/#INODE (deleted)`) and so cannot be
/// seen in the folder. Empty once the process is gone.
pub fn open_outputs(pid: u32, dir: &Path) -> Vec<u64> {
    let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    let Ok(fds) = std::fs::read_dir(format!("/proc/{pid}/fd")) else { return Vec::new() };
    fds.flatten()
        .filter(|e| std::fs::read_link(e.path()).is_ok_and(|to| to.starts_with(&dir)))
        .filter_map(|e| std::fs::metadata(e.path()).ok().filter(|m| m.is_file()).map(|m| m.len()))
        .collect()
}

/// Hidden temporary files (`.sedof-PID-N.NAME`) in `dir`.
pub fn named_temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".sedof-"))
        .collect()
}

/// Runs a shell command line in `dir` with a terminal as its stdin/stdout/stderr
/// (util-linux `script`); what the terminal showed is the returned stdout. `None` where
/// `script` is missing (callers skip their terminal check then).
pub fn on_terminal(dir: &Path, cmd: &str) -> Option<Output> {
    Command::new("script").args(["-qec", cmd, "/dev/null"]).current_dir(dir).output().ok()
}

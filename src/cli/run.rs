//! `sedof run`: replay a scenario, write its outputs, print a summary.
//!
//! Everything is checked before any file is created: the scenario, every `--set`, and the
//! output paths. Outputs are written under temporary names and appear under their own
//! names only when the run ends with samples (completed, solver failure or interrupt);
//! after a failure they hold every sample produced before it.

use super::{load, summary};
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::{Args, ValueEnum};
use sedof_core::integrate::{self, Control, RunError};
use sedof_output::csv::CsvSink;
use sedof_output::mcap::{self, McapOptions, McapSink, RunInfo, ScenarioFile};
use sedof_output::Tee;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// MCAP chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CompressionArg {
    /// No compression (largest files).
    None,
    /// LZ4: fast to read, files about 1.6 times the size of zstd's; not faster to write here.
    Lz4,
    /// Zstandard level 1: the smallest files, about a fifth of uncompressed (default).
    Zstd,
}

impl From<CompressionArg> for mcap::Compression {
    fn from(c: CompressionArg) -> Self {
        match c {
            CompressionArg::None => mcap::Compression::None,
            CompressionArg::Lz4 => mcap::Compression::Lz4,
            CompressionArg::Zstd => mcap::Compression::Zstd,
        }
    }
}

/// Arguments of `sedof run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario file (JSON; `sedof schema` prints its format).
    pub scenario: PathBuf,
    /// MCAP output file (open it in Foxglove; see docs/foxglove.md). Without -o and
    /// without --no-output, the run writes `<scenario name>.mcap` in the current folder.
    #[arg(short = 'o', long = "output", value_name = "OUT.mcap")]
    pub output: Option<PathBuf>,
    /// Compression of the MCAP chunks.
    #[arg(long, value_enum, default_value_t = CompressionArg::Zstd, value_name = "KIND")]
    pub compression: CompressionArg,
    /// Record the wall-clock time of the run in the MCAP `run` metadata (the file then
    /// differs from run to run; without it, one scenario always gives the same bytes).
    #[arg(long)]
    pub record_timing: bool,
    /// Also write every sample as CSV (header row, SI units).
    #[arg(long, value_name = "OUT.csv")]
    pub csv: Option<PathBuf>,
    /// Print a JSON summary (final state, solver statistics, energy balance) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Override a scenario field by its dotted path; VALUE is parsed as JSON
    /// (e.g. --set muscle.r_pde=0.2 --set solver.method=bdf). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Write no output file (simulation and summary only).
    #[arg(long, conflicts_with_all = ["output", "csv"])]
    pub no_output: bool,
}

/// The MCAP path: `-o`, else `<scenario name>.mcap` here, else none (`--no-output`).
fn mcap_path(args: &RunArgs, name: &str) -> Option<PathBuf> {
    if args.no_output {
        None
    } else {
        Some(args.output.clone().unwrap_or_else(|| PathBuf::from(format!("{name}.mcap"))))
    }
}

/// Rejects two outputs aimed at one file (the second rename would replace the first).
fn check_distinct(mcap: Option<&Path>, csv: Option<&Path>) -> CliResult<()> {
    if let (Some(m), Some(c)) = (mcap, csv) {
        let same = m == c || matches!((std::path::absolute(m), std::path::absolute(c)), (Ok(a), Ok(b)) if a == b);
        if same {
            return Err(CliError::invalid(anyhow!(
                "--csv {} is also the MCAP output: give the two outputs different paths",
                c.display()
            )));
        }
    }
    Ok(())
}

/// Runs a scenario.
pub fn run(args: &RunArgs, cancel: Arc<AtomicBool>) -> CliResult {
    let (problem, text) = load::problem(&args.scenario, &args.sets)?;
    let mcap_target = mcap_path(args, &problem.scenario.name);
    check_distinct(mcap_target.as_deref(), args.csv.as_deref())?;
    for w in &problem.scenario.warnings {
        eprintln!("warning: {w}");
    }
    let attachment_name =
        args.scenario.file_name().map_or_else(|| "scenario.json".to_string(), |n| n.to_string_lossy().into_owned());
    let options = McapOptions { compression: args.compression.into(), ..McapOptions::default() };
    let mut mcap = match &mcap_target {
        Some(p) => Some(
            McapSink::create(
                p,
                &problem,
                Some(ScenarioFile { name: &attachment_name, bytes: text.as_bytes() }),
                &options,
            )
            .map_err(|e| CliError::runtime(anyhow!("-o {}: {e}", p.display())))?,
        ),
        None => None,
    };
    let mut csv = match &args.csv {
        Some(p) => Some(CsvSink::create(p).map_err(|e| CliError::runtime(anyhow!("--csv {}: {e}", p.display())))?),
        None => None,
    };
    let started = Instant::now();
    let report = {
        let mut tee = Tee::new();
        if let Some(m) = mcap.as_mut() {
            tee.push(m);
        }
        if let Some(c) = csv.as_mut() {
            tee.push(c);
        }
        integrate::run(&problem, &mut tee, &Control { cancel: Some(cancel) })
    };
    let wall = started.elapsed().as_secs_f64();
    // A sink that failed to write (full disk, lost folder) leaves no file behind: its
    // temporary file is removed when the sink is dropped.
    let keep = !matches!(report.outcome, Err(RunError::Output(_))) && report.samples > 0;
    if let (Some(m), Some(p)) = (mcap, &mcap_target) {
        if keep {
            let info = RunInfo {
                report: &report,
                expected_samples: problem.scenario.sample_count(),
                version: env!("CARGO_PKG_VERSION"),
                wall_time_s: args.record_timing.then_some(wall),
            };
            m.commit(&info).map_err(|e| CliError::runtime(anyhow!("-o {}: {e}", p.display())))?;
        }
    }
    if let Some(c) = csv {
        if keep {
            c.commit().map_err(|e| CliError::runtime(anyhow!("--csv: {e}")))?;
        }
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary::summary(&problem, &report, wall)).expect("summary is JSON")
        );
    }
    match report.outcome {
        Ok(()) => Ok(code::OK),
        Err(RunError::Interrupted { t }) => {
            eprintln!("sedof: interrupted at t = {t} s; outputs hold the {} samples so far", report.samples);
            Ok(code::INTERRUPTED)
        }
        Err(RunError::Output(e)) => {
            let targets: Vec<String> = mcap_target
                .iter()
                .map(|p| format!("-o {}", p.display()))
                .chain(args.csv.iter().map(|p| format!("--csv {}", p.display())))
                .collect();
            Err(CliError::runtime(anyhow!(
                "writing output ({}): {e}; no output file was left behind",
                targets.join(", ")
            )))
        }
        Err(e) => Err(CliError {
            code: code::SOLVER,
            error: anyhow!(
                "{}: {e}; the {} samples before it are kept in the outputs",
                args.scenario.display(),
                report.samples
            ),
        }),
    }
}

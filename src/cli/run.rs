//! `sedof run`: replay a scenario, write its outputs, print a summary.
//!
//! Everything is checked before any file is created: the scenario, every `--set`, and the
//! output paths. Outputs are written to temporary files and appear under their own
//! names only when the run ends with samples (completed, solver failure or interrupt);
//! after a failure they hold every sample produced before it. `-` is standard output;
//! devices and pipes are written straight through (see `sedof_output::atomic`). A
//! successful run says what it wrote in one line on stderr (nothing with `-q`).

use super::load;
use super::progress::Progress;
use crate::cli::stdout::{self as cli_stdout, say};
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::{Args, ValueEnum};
use sedof_core::integrate::{self, Control, RunError, Tee};
use sedof_output::atomic::AtomicFile;
use sedof_output::csv::CsvSink;
use sedof_output::mcap::{self, McapOptions, McapSink, ScenarioFile};
use sedof_output::sensitivity::SensitivityColumns;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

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

/// Message encoding of the MCAP channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EncodingArg {
    /// Protobuf messages, schemas as descriptor sets (default: smaller, faster to write).
    Protobuf,
    /// JSON messages with JSON Schemas (the files of earlier versions, byte for byte).
    Json,
}

impl From<EncodingArg> for mcap::Encoding {
    fn from(e: EncodingArg) -> Self {
        match e {
            EncodingArg::Protobuf => mcap::Encoding::Protobuf,
            EncodingArg::Json => mcap::Encoding::Json,
        }
    }
}

/// Arguments of `sedof run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario file (JSON; `sedof schema` prints its format), or the name of a shipped
    /// scenario (`sedof scenarios` lists them).
    pub scenario: PathBuf,
    /// MCAP output file (open it in Foxglove; see docs/foxglove.md); `-` for standard
    /// output when it is not a terminal. Without -o and without --no-output, the run
    /// writes `<scenario name>.mcap` in the current folder. Missing folders are created.
    #[arg(short = 'o', long = "output", value_name = "OUT.mcap")]
    pub output: Option<PathBuf>,
    /// Compression of the MCAP chunks.
    #[arg(long, value_enum, default_value_t = CompressionArg::Zstd, value_name = "KIND")]
    pub compression: CompressionArg,
    /// Message encoding of the MCAP channels (same topics, field names and values in
    /// both; see docs/foxglove.md).
    #[arg(long, value_enum, default_value_t = EncodingArg::Protobuf, value_name = "KIND")]
    pub encoding: EncodingArg,
    /// Record the wall-clock time of the run in the MCAP `run` metadata (the file then
    /// differs from run to run; without it, one scenario always gives the same bytes).
    #[arg(long)]
    pub record_timing: bool,
    /// Also write every sample as CSV (one header row `t [s],q [1],...`, SI units); `-`
    /// for standard output.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: Option<PathBuf>,
    /// Print a JSON summary (final state, solver statistics, energy balance) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Override a scenario field by its dotted path; VALUE is parsed as JSON
    /// (e.g. --set muscle.r_pde=0.2 --set solver.method=bdf). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Output rate in samples per second: short for --set output.rate=HZ (applied after
    /// every --set).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<String>,
    /// Write no MCAP file (with --csv, only the CSV; else the simulation and summary only).
    #[arg(long, conflicts_with = "output")]
    pub no_output: bool,
    /// Print nothing on stderr when the run succeeds (no closing line, no warnings, no
    /// progress bar); errors are still printed.
    #[arg(short, long)]
    pub quiet: bool,
    /// Derivatives with respect to scenario paths (as `sedof fit --param` takes them):
    /// the CSV gains a column `d(QUANTITY)/d(PATH) [UNIT]` per path and quantity, after the
    /// plain columns (docs/experiments.md, "Sensitivities from the command line").
    /// Repeatable; needs --csv.
    #[arg(long = "sensitivity", value_name = "PATH[,PATH...]", value_delimiter = ',', requires = "csv")]
    pub sensitivity: Vec<String>,
}

/// The sensitivity columns of `--sensitivity`: a run with forward sensitivities before
/// the plain run (an unsupported path is refused with the reason, exit 2).
fn sensitivity_columns(
    args: &RunArgs,
    scenario: &sedof_core::scenario::Scenario,
    cancel: &Arc<AtomicBool>,
) -> CliResult<Option<SensitivityColumns>> {
    if args.sensitivity.is_empty() {
        return Ok(None);
    }
    use sedof_core::sensitivity::{self, SensitivityError};
    let paths: Vec<&str> = args.sensitivity.iter().map(String::as_str).collect();
    let refused = |e: SensitivityError| CliError::invalid(anyhow!("--sensitivity: {e}"));
    let dirs = sensitivity::directions(&paths, scenario).map_err(refused)?;
    sensitivity::check(scenario, &dirs).map_err(refused)?;
    let s = sensitivity::run_directions(scenario, &dirs, &Control { cancel: Some(cancel.clone()) }).map_err(
        |e| match e {
            SensitivityError::Unsupported { .. } | SensitivityError::Column { .. } | SensitivityError::Setup(_) => {
                refused(e)
            }
            e => CliError { code: code::SOLVER, error: anyhow!("--sensitivity: {e}") },
        },
    )?;
    SensitivityColumns::new(s, scenario).map(Some).map_err(refused)
}

/// Where one output goes.
#[derive(Debug, Clone, PartialEq)]
enum Target {
    /// Standard output (`-`).
    Stdout,
    /// A path, as given.
    File(PathBuf),
}

impl Target {
    fn from(p: &Path) -> Self {
        if p.as_os_str() == "-" {
            Target::Stdout
        } else {
            Target::File(p.to_path_buf())
        }
    }

    /// As the user gave it.
    fn arg(&self) -> String {
        match self {
            Target::Stdout => "-".into(),
            Target::File(p) => p.display().to_string(),
        }
    }

    /// For the closing line.
    fn shown(&self) -> String {
        match self {
            Target::Stdout => "standard output".into(),
            Target::File(p) => p.display().to_string(),
        }
    }

    /// Whether this is standard output: `-`, or a path leading to descriptor 1
    /// (`/dev/stdout`, `/proc/self/fd/1`).
    fn is_stdout(&self) -> bool {
        match self {
            Target::Stdout => true,
            Target::File(p) => sedof_output::atomic::descriptor_of_path(p) == Some(1),
        }
    }

    fn open(&self) -> std::io::Result<AtomicFile> {
        match self {
            Target::Stdout => AtomicFile::stdout(),
            Target::File(p) => AtomicFile::create(p),
        }
    }
}

/// The MCAP target: `-o`, else `<scenario name>.mcap` here, else none (`--no-output`).
fn mcap_target(args: &RunArgs, name: &str) -> Option<Target> {
    if args.no_output {
        None
    } else {
        Some(args.output.as_deref().map_or_else(|| Target::File(PathBuf::from(format!("{name}.mcap"))), Target::from))
    }
}

/// Rejects two outputs aimed at one file (the second rename would replace the first)
/// and two outputs on standard output at once.
fn check_targets(mcap: Option<&Target>, csv: Option<&Target>, json: bool) -> CliResult<()> {
    let mut on_stdout = Vec::new();
    if let Some(m) = mcap.filter(|t| t.is_stdout()) {
        if std::io::stdout().is_terminal() {
            return Err(CliError::invalid(anyhow!(
                "-o {}: standard output is a terminal, and MCAP is binary: redirect it (`-o - > run.mcap`, `-o - | ...`) or give a file name",
                m.arg()
            )));
        }
        on_stdout.push(format!("-o {}", m.arg()));
    }
    if let Some(c) = csv.filter(|t| t.is_stdout()) {
        on_stdout.push(format!("--csv {}", c.arg()));
    }
    if json {
        on_stdout.push("--json".to_string());
    }
    if on_stdout.len() > 1 {
        return Err(CliError::invalid(anyhow!(
            "{}: both write to standard output; send one of them to a file",
            on_stdout.join(" and ")
        )));
    }
    if let (Some(Target::File(m)), Some(Target::File(c))) = (mcap, csv) {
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

/// The overrides, with `--rate` last.
fn overrides(args: &RunArgs) -> CliResult<Vec<String>> {
    let mut sets = args.sets.clone();
    if let Some(r) = &args.rate {
        match r.trim().parse::<f64>() {
            Ok(hz) if hz.is_finite() && hz > 0.0 => sets.push(format!("output.rate={hz}")),
            _ => {
                return Err(CliError::invalid(anyhow!("--rate = {r}: must be a positive number of samples per second")))
            }
        }
    }
    Ok(sets)
}

/// Runs a scenario.
pub fn run(args: &RunArgs, cancel: Arc<AtomicBool>) -> CliResult {
    load::set_quiet(args.quiet);
    let sets = overrides(args)?;
    let (scenario, problem, text) = load::problem(&args.scenario, &sets)?;
    let mcap_target = mcap_target(args, scenario.name());
    let csv_target = args.csv.as_deref().map(Target::from);
    check_targets(mcap_target.as_ref(), csv_target.as_ref(), args.json)?;
    for w in scenario.warnings() {
        load::note(&format!("warning: {w}"));
    }
    let attachment_name =
        args.scenario.file_name().map_or_else(|| "scenario.json".to_string(), |n| n.to_string_lossy().into_owned());
    let attachment_name =
        if attachment_name.ends_with(".json") { attachment_name } else { format!("{attachment_name}.json") };
    let options = McapOptions {
        compression: args.compression.into(),
        encoding: args.encoding.into(),
        record_timing: args.record_timing,
        ..McapOptions::default()
    };
    // Before any output file is opened: a refused path leaves nothing behind.
    let sensitivity = sensitivity_columns(args, &scenario, &cancel)?;
    // Targets that exist now stay as they are unless the run completes (atomic files).
    let existed: Vec<bool> =
        mcap_target.iter().chain(csv_target.iter()).map(|t| matches!(t, Target::File(p) if p.exists())).collect();
    let mut mcap = match &mcap_target {
        Some(t) => {
            let at = |e: std::io::Error| CliError::runtime(anyhow!("-o {}: {e}", t.arg()));
            let file = t.open().map_err(at)?;
            let scenario_file = ScenarioFile { name: &attachment_name, bytes: text.as_bytes() };
            Some(McapSink::new(file, Some(scenario_file), &options).map_err(at)?)
        }
        None => None,
    };
    let mut csv = match &csv_target {
        Some(t) => Some(
            CsvSink::with_sensitivity(
                t.open().map_err(|e| CliError::runtime(anyhow!("--csv {}: {e}", t.arg())))?,
                sensitivity,
            )
            .map_err(|e| CliError::runtime(anyhow!("--csv {}: {e}", t.arg())))?,
        ),
        None => None,
    };
    let mut progress = Progress::new(problem.duration(), args.quiet);
    // The sinks observe the run from its header to its report: each output appears
    // under its name in its own `finish` when the run is worth keeping (samples, and no
    // failed write), or leaves nothing behind.
    let mut tee = Tee::new();
    if let Some(m) = mcap.as_mut() {
        tee.push(m);
    }
    if let Some(c) = csv.as_mut() {
        tee.push(c);
    }
    tee.push(&mut progress);
    let report = integrate::run(&problem, &mut tee, &Control { cancel: Some(cancel) });
    let wall = report.wall_time_s;
    if args.json {
        let files: Vec<&Target> = mcap_target.iter().chain(csv_target.iter()).collect();
        if !matches!(report.outcome, Err(RunError::Output(_))) {
            cli_stdout::files_complete(files.iter().filter(|t| !t.is_stdout()).map(|t| t.shown()).collect());
        }
        say!(
            "{}",
            serde_json::to_string_pretty(&sedof_core::summary::summary(&scenario, &problem, &report, wall))
                .expect("summary is JSON")
        );
    }
    match report.outcome {
        Ok(()) => {
            load::note(&closing_line(mcap_target.as_ref(), csv_target.as_ref(), scenario.name(), report.samples, wall));
            Ok(code::OK)
        }
        Err(RunError::Interrupted { t }) => {
            eprintln!("sedof: interrupted at t = {t} s; outputs hold the {} samples so far", report.samples);
            Ok(code::INTERRUPTED)
        }
        Err(RunError::Output(e)) => {
            let targets: Vec<String> = mcap_target
                .iter()
                .map(|t| format!("-o {}", t.arg()))
                .chain(csv_target.iter().map(|t| format!("--csv {}", t.arg())))
                .collect();
            // The outputs are atomic: a file that was there before is left as it was.
            let kept: Vec<String> = mcap_target
                .iter()
                .chain(csv_target.iter())
                .zip(&existed)
                .filter(|(_, &e)| e)
                .map(|(t, _)| t.shown())
                .collect();
            let left = match kept.as_slice() {
                [] => "no output file was left behind".to_string(),
                [one] => format!("no output was written; the existing {one} is unchanged"),
                many => format!("no output was written; the existing {} are unchanged", many.join(" and ")),
            };
            Err(CliError::runtime(anyhow!("writing output ({}): {e}; {left}", targets.join(", "))))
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

/// The line a successful run prints on stderr:
/// `wrote quick-release.mcap (3501 samples, completed, 0.03 s)`.
fn closing_line(mcap: Option<&Target>, csv: Option<&Target>, name: &str, samples: u64, wall: f64) -> String {
    let what = |t: &Target, kind: &str| match t {
        Target::Stdout => format!("{kind} to standard output"),
        t => t.shown(),
    };
    let files: Vec<String> = mcap.map(|t| what(t, "MCAP")).into_iter().chain(csv.map(|t| what(t, "CSV"))).collect();
    let stats = format!("({samples} samples, completed, {wall:.2} s)");
    if files.is_empty() {
        format!("ran {name} {stats}; no output file (--no-output)")
    } else {
        format!("wrote {} {stats}", files.join(" and "))
    }
}

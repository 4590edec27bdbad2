//! `sedof compare`: run a scenario, align it with a measured record (Günther, Schmitt &
//! Wank 2007 piglet data), report RMS and maximum error, write an SVG overlay and a CSV.

use super::load;
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;

use crate::cli::stdout::say;
use clap::Args;
use sedof_core::integrate::{Control, RunError};
use sedof_experiments::align::{self, Comparison};
use sedof_experiments::data::Dataset;
use sedof_experiments::report;
use sedof_experiments::sim::{self, SimError};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Arguments of `sedof compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario file reproducing the experiment (see scenarios/guenther2007/).
    pub scenario: PathBuf,
    /// Measured record: two tab-separated columns with a header (`time force`,
    /// `time vel` or `vel force`), SI units.
    pub data: PathBuf,
    /// Folder for compare.svg and compare.csv (created if missing).
    #[arg(short = 'o', long = "output", value_name = "DIR", default_value = ".")]
    pub output: PathBuf,
    /// Print the result as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Afterloaded release: move protocol.release to the lift-off time, when the isometric
    /// force first reaches the load's weight (inertial protocols; recomputed for every
    /// parameter set during a fit).
    #[arg(long)]
    pub lift_off: bool,
    /// Override a scenario field by its dotted path (as in `sedof run`). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
}

/// Loads a record; a bad file is invalid input.
pub fn load_data(path: &Path) -> CliResult<Dataset> {
    Dataset::load(path).map_err(CliError::invalid)
}

/// Maps a simulation failure to its exit code.
pub fn sim_error(scenario: &Path, e: SimError) -> CliError {
    let code = match &e {
        SimError::Run(RunError::Interrupted { .. }) => code::INTERRUPTED,
        e if e.is_invalid_input() => code::INVALID,
        _ => code::SOLVER,
    };
    CliError { code, error: anyhow!("{}: {e}", scenario.display()) }
}

/// The JSON summary of a comparison.
pub fn comparison_json(data: &Dataset, c: &Comparison) -> Value {
    json!({
        "file": data.file_name(),
        "kind": data.kind.name(),
        "label": data.label,
        "points": c.points.len(),
        "unit": data.kind.error_unit(),
        "rms": c.rms,
        "max_abs": c.max_abs,
        "baseline_removed_N": c.baseline,
        "model_baseline_removed_N": c.model_baseline,
        "release_s": c.alignment.release,
        "onset_s": c.alignment.onset,
    })
}

/// Runs `sedof compare`.
pub fn run(args: &CompareArgs, cancel: Arc<AtomicBool>) -> CliResult {
    let (value, _) = load::read_value(&args.scenario, &args.sets)?;
    let data = load_data(&args.data)?;
    let control = Control { cancel: Some(cancel.clone()) };
    let value = if args.lift_off {
        sim::with_lift_off(&value, &control).map_err(|e| sim_error(&args.scenario, e))?
    } else {
        value
    };
    let trace = sim::simulate(&value, &Control { cancel: Some(cancel) }).map_err(|e| sim_error(&args.scenario, e))?;
    for w in trace.scenario.warnings() {
        eprintln!("warning: {w}");
    }
    let c = align::compare(&trace, &data)
        .map_err(|e| CliError::invalid(anyhow!("{} with {}: {e}", args.scenario.display(), data.file_name())))?;
    // Missing folders are created by the writes; an error names the file as -o gave it.
    let svg = args.output.join("compare.svg");
    let csv = args.output.join("compare.csv");
    let named =
        |p: &Path, e: std::io::Error| CliError::runtime(anyhow!("-o {}: {}: {e}", args.output.display(), p.display()));
    report::write_svg(&svg, &data, &[(trace.scenario.name(), &c)]).map_err(|e| named(&svg, e))?;
    report::write_csv(&csv, &data, &c).map_err(|e| named(&csv, e))?;
    if args.json {
        let mut v = comparison_json(&data, &c);
        v["scenario"] = json!(trace.scenario.name());
        v["svg"] = json!(svg.display().to_string());
        v["csv"] = json!(csv.display().to_string());
        say!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
    } else {
        let u = data.kind.error_unit();
        say!(
            "{} vs {} ({} record, {} points): RMS {:.4} {u}, max {:.4} {u}",
            trace.scenario.name(),
            data.file_name(),
            data.kind,
            c.points.len(),
            c.rms,
            c.max_abs
        );
        if c.baseline != 0.0 {
            say!(
                "baseline removed before the stimulus: {:.3} N from the measured force, {:.3} N from the simulated",
                c.baseline,
                c.model_baseline
            );
        }
        say!("wrote {} and {}", svg.display(), csv.display());
    }
    Ok(code::OK)
}

//! `sedof fit`: estimate scenario parameters from measured records by bounded nonlinear
//! least squares over full simulations (Levenberg-Marquardt, finite-difference Jacobian).

use super::compare::load_data;
use super::load;
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;

/// `println!` that ignores a closed stdout (`| head`) instead of panicking.
macro_rules! say {
    ($($a:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($a)*);
    }};
}
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sedof_core::problem::Problem;
use sedof_core::scenario::Scenario;
use sedof_experiments::fit::{self, Case, FitError, FitOptions, FitResult, Param, Progress};
use sedof_experiments::{align, report, sim};
use sedof_output::atomic::AtomicFile;
use serde_json::Value;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Arguments of `sedof fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// Scenario file used for every record, or a folder holding `<kind>-<label>.json`
    /// for each record (e.g. scenarios/guenther2007/ with quickrelease-200.json for
    /// 34_quickrelease_piglet_guenther200.dat).
    pub scenario: PathBuf,
    /// Measured records (all of one kind: isometric, concentric or quick release).
    #[arg(required = true)]
    pub data: Vec<PathBuf>,
    /// A parameter to fit, by its dotted scenario path (muscle.f_ae_max, muscle.d_pde_max,
    /// muscle.r_pde, muscle.serial.stiffness, muscle.closure.kappa, ...). Its start value is
    /// the scenario's. Repeatable.
    #[arg(long = "param", value_name = "PATH", required = true)]
    pub params: Vec<String>,
    /// Bounds of a parameter as PATH=LO:HI (default [start/10, 10·start], ratios < 0.99).
    /// Repeatable.
    #[arg(long = "bounds", value_name = "PATH=LO:HI")]
    pub bounds: Vec<String>,
    /// Folder for fit.json, the fitted scenarios and one before/after SVG per record.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Print the result as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// No progress bar, no notes.
    #[arg(short = 'q', long)]
    pub quiet: bool,
    /// Most Levenberg-Marquardt iterations.
    #[arg(long, value_name = "N", default_value_t = 30)]
    pub max_iterations: usize,
    /// Worker threads for the simulations (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Afterloaded release: move protocol.release to the lift-off time, when the isometric
    /// force first reaches the load's weight (inertial protocols; recomputed for every
    /// parameter set during a fit).
    #[arg(long)]
    pub lift_off: bool,
    /// Override a scenario field before fitting (as in `sedof run`). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
}

/// The scenario file for a record: the file itself, or `<dir>/<kind>-<label>.json`.
fn scenario_for(arg: &Path, data: &sedof_experiments::data::Dataset) -> CliResult<PathBuf> {
    // A shipped folder (`scenarios/guenther2007` from outside the repository): the
    // scenario path is looked up among the compiled-in copies by `load`.
    let shipped = (!arg.exists()).then(|| arg.to_str().and_then(sedof_core::scenario::shipped::folder)).flatten();
    if !arg.is_dir() && shipped.is_none() {
        return Ok(arg.to_path_buf());
    }
    let label = data.label_text().ok_or_else(|| {
        CliError::invalid(anyhow!(
            "{}: the file name ends in no number, so no <kind>-<label>.json can be looked up in {}; give a scenario file instead",
            data.file_name(),
            arg.display()
        ))
    })?;
    let p = arg.join(format!("{}-{label}.json", data.kind.name()));
    if let Some(dir) = shipped {
        let name = format!("{dir}/{}-{label}", data.kind.name());
        if sedof_core::scenario::shipped::find(name.trim_start_matches('/')).is_some() {
            return Ok(p);
        }
    }
    if !p.is_file() {
        return Err(CliError::invalid(anyhow!("{}: no scenario {} for this record", data.file_name(), p.display())));
    }
    Ok(p)
}

fn parse_bounds(s: &str) -> CliResult<(String, f64, f64)> {
    let bad = |why: &str| {
        CliError::invalid(anyhow!("--bounds {s}: {why} (expected PATH=LO:HI, e.g. muscle.r_pde=0.001:0.5)"))
    };
    let (path, range) = s.split_once('=').ok_or_else(|| bad("no '='"))?;
    let (lo, hi) = range.split_once(':').ok_or_else(|| bad("no ':' between LO and HI"))?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad("LO is not a number"))?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad("HI is not a number"))?;
    if !lo.is_finite() || !hi.is_finite() || lo >= hi {
        return Err(bad("need finite LO < HI"));
    }
    Ok((path.trim().to_string(), lo, hi))
}

/// The path nearest to a misspelt `--param` path: the first part missing from its
/// object is replaced by the nearest key there (as the scenario checker suggests), the
/// rest is kept.
fn param_hint(scenario: &Value, path: &str) -> Option<String> {
    let parts: Vec<&str> = path.split('.').collect();
    let mut node = scenario;
    for (i, part) in parts.iter().enumerate() {
        let next = match node {
            Value::Object(m) => m.get(*part),
            Value::Array(a) => part.parse::<usize>().ok().and_then(|k| a.get(k)),
            _ => return None,
        };
        match (next, node) {
            (Some(n), _) => node = n,
            (None, Value::Object(m)) => {
                let keys: Vec<&str> = m.keys().map(String::as_str).collect();
                let near = sedof_core::scenario::read::closest(part, &keys)?;
                let mut fixed: Vec<&str> = parts.clone();
                fixed[i] = near;
                let fixed = fixed.join(".");
                return fit::value_at(scenario, &fixed).is_some().then_some(fixed);
            }
            _ => return None,
        }
    }
    None
}

/// Checks every input (records, scenarios, parameters, bounds) before any fitting.
fn prepare(args: &FitArgs) -> CliResult<(Vec<Case>, Vec<Param>, Vec<PathBuf>)> {
    if args.max_iterations == 0 {
        return Err(CliError::invalid(anyhow!("--max-iterations 0: must be >= 1")));
    }
    if args.threads == Some(0) {
        return Err(CliError::invalid(anyhow!("--threads 0: must be >= 1")));
    }
    let mut cases = Vec::new();
    let mut paths = Vec::new();
    for d in &args.data {
        let data = load_data(d)?;
        let sp = scenario_for(&args.scenario, &data)?;
        let (value, _) = load::read_value(&sp, &args.sets)?;
        paths.push(sp);
        cases.push(Case { scenario: value, data, lift_off: args.lift_off });
    }
    let bounds: Vec<(String, f64, f64)> = args.bounds.iter().map(|b| parse_bounds(b)).collect::<CliResult<_>>()?;
    if let Some((p, ..)) = bounds.iter().find(|(p, ..)| !args.params.contains(p)) {
        return Err(CliError::invalid(anyhow!("--bounds {p}=...: {p} is not among the --param paths")));
    }
    let mut params = Vec::new();
    for path in &args.params {
        let start = fit::value_at(&cases[0].scenario, path).ok_or_else(|| {
            CliError::invalid(anyhow!(
                "--param {path}: {} has no number at this path{}; the path must name a numeric field present in the scenario (e.g. muscle.d_pde_max)",
                paths[0].display(),
                param_hint(&cases[0].scenario, path).map(|p| format!(" (did you mean {p:?}?)")).unwrap_or_default()
            ))
        })?;
        let (lower, upper) = bounds
            .iter()
            .find(|(p, ..)| p == path)
            .map(|(_, l, h)| (*l, *h))
            .unwrap_or_else(|| Param::default_bounds(path, start));
        if !(lower..=upper).contains(&start) {
            return Err(CliError::invalid(anyhow!(
                "--param {path}: start value {start} lies outside its bounds [{lower}, {upper}]"
            )));
        }
        params.push(Param { path: path.clone(), start, lower, upper });
    }
    // Every scenario must be valid at the start values and fit its record: bad input is
    // reported now, with exit code 2, not as a failed fit later.
    let x0: Vec<f64> = params.iter().map(|p| p.start).collect();
    for (c, sp) in cases.iter().zip(&paths) {
        let v = fit::with_params(&c.scenario, &params, &x0)
            .map_err(|e| CliError::invalid(anyhow!("{}: {e}", sp.display())))?;
        let s = Scenario::from_value(&v).map_err(|e| CliError::invalid(anyhow!("{}: {e}", sp.display())))?;
        align::Alignment::new(&s, c.data.kind)
            .map_err(|e| CliError::invalid(anyhow!("{} with {}: {e}", sp.display(), c.data.file_name())))?;
        Problem::new(&s).map_err(|e| CliError::invalid(anyhow!("{}: {e}", sp.display())))?;
        if c.lift_off {
            sim::with_lift_off(&v, &Default::default())
                .map_err(|e| CliError::invalid(anyhow!("{}: --lift-off: {e}", sp.display())))?;
        }
    }
    Ok((cases, params, paths))
}

/// Writes the fitted scenarios, the overlays and fit.json into `dir` (missing folders
/// are created); an error names the file as `-o` gave its folder.
fn write_outputs(dir: &Path, cases: &[Case], r: &FitResult, summary: &Value) -> anyhow::Result<()> {
    let named = |p: &Path, e: std::io::Error| anyhow!("-o {}: {}: {e}", dir.display(), p.display());
    let params: Vec<Param> = r.params.iter().map(|p| p.param.clone()).collect();
    let x0: Vec<f64> = params.iter().map(|p| p.start).collect();
    let x1: Vec<f64> = r.params.iter().map(|p| p.value).collect();
    for c in cases {
        let stem = c.data.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let mut runs = Vec::new();
        for x in [&x0, &x1] {
            let v = fit::with_params(&c.scenario, &params, x).map_err(|e| anyhow!(e))?;
            let v = if c.lift_off { sim::with_lift_off(&v, &Default::default())? } else { v };
            let t = sim::simulate(&v, &Default::default())?;
            runs.push((align::compare(&t, &c.data)?, v));
        }
        let fitted = &runs[1].1;
        let json = dir.join(format!("{stem}.fitted.json"));
        put(&json, (serde_json::to_string_pretty(fitted)? + "\n").as_bytes()).map_err(|e| named(&json, e))?;
        let svg = dir.join(format!("{stem}.svg"));
        report::write_svg(&svg, &c.data, &[("start", &runs[0].0), ("fitted", &runs[1].0)])
            .map_err(|e| named(&svg, e))?;
    }
    let json = dir.join("fit.json");
    put(&json, (serde_json::to_string_pretty(summary)? + "\n").as_bytes()).map_err(|e| named(&json, e))
}

/// Writes one file atomically (missing folders are created).
fn put(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.writer().write_all(bytes)?;
    f.commit()
}

/// Runs `sedof fit`.
pub fn run(args: &FitArgs, cancel: Arc<AtomicBool>) -> CliResult {
    load::set_quiet(args.quiet);
    let (cases, params, _paths) = prepare(args)?;
    let bar = ProgressBar::new_spinner();
    if args.quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(ProgressStyle::with_template("{spinner} fitting: {pos} simulations, {elapsed}").expect("template"));
    let tick = |p: Progress| match p {
        Progress::Simulation => bar.inc(1),
    };
    let mut opts = FitOptions {
        max_iterations: args.max_iterations,
        progress: Some(&tick),
        cancel: Some(cancel),
        ..FitOptions::default()
    };
    if let Some(t) = args.threads {
        opts.threads = t;
    }
    let result = fit::fit(&cases, &params, &opts);
    bar.finish_and_clear();
    let r = match result {
        Ok(r) => r,
        Err(FitError::Invalid(m)) => return Err(CliError::invalid(anyhow!(m))),
        Err(FitError::Interrupted) => {
            eprintln!("sedof: fit interrupted; no result");
            return Ok(code::INTERRUPTED);
        }
        Err(e) => return Err(CliError { code: code::SOLVER, error: anyhow!(e) }),
    };
    let summary = sedof_experiments::fit_report::to_json(&r);
    if let Some(dir) = &args.output {
        write_outputs(dir, &cases, &r, &summary).map_err(CliError::runtime)?;
    }
    if args.json {
        say!("{}", serde_json::to_string_pretty(&summary).expect("JSON"));
    } else {
        let u = r.kind.error_unit();
        say!(
            "fit of {} {} record(s), gradients by finite differences: {} after {} iteration(s)",
            cases.len(),
            r.kind,
            r.stop,
            r.iterations
        );
        for p in &r.params {
            let se = p.std_error.map_or_else(|| "n/a".to_string(), |s| format!("{s:.4e}"));
            let bound = if p.at_bound { " (at a bound)" } else { "" };
            say!(
                "  {} = {:.6e} ± {se}{bound}   (start {:.6e}, bounds [{:.4e}, {:.4e}])",
                p.param.path,
                p.value,
                p.param.start,
                p.param.lower,
                p.param.upper
            );
        }
        say!("  RMS over all points: {:.4} {u} before, {:.4} {u} after", r.rms_before, r.rms_after);
        for (b, a) in r.before.iter().zip(&r.after) {
            say!("  {}: RMS {:.4} -> {:.4} {u}, max {:.4} -> {:.4} {u}", b.file, b.rms, a.rms, b.max_abs, a.max_abs);
        }
    }
    Ok(code::OK)
}

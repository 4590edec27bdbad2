//! `sedof fit`: estimate scenario parameters from measured records by bounded nonlinear
//! least squares over full simulations (Levenberg-Marquardt; Jacobian by forward sensitivities or finite differences).

use super::load;
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;

use crate::cli::stdout::say;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sedof_experiments::bootstrap::Uncertainty;
use sedof_experiments::fit::{self, Case, FitError, FitOptions, FitResult, Param, Progress};
use sedof_experiments::fit_input::{Prepared, Request};
use sedof_experiments::gradient::Gradient;
use sedof_experiments::noise::Weights;
use sedof_experiments::{align, profile, profile_report, report, sim};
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
    /// Measured records (isometric, concentric or quick release; records of mixed kinds
    /// are fitted jointly, each weighted by its noise level).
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
    /// Stop when an accepted step lowers the weighted sum of squares by less than this
    /// share of it (finite, >= 0). Smaller values polish fits in flat valleys.
    #[arg(long, value_name = "X", default_value_t = 1e-6)]
    pub ftol: f64,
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
    /// How the records' residuals are weighted: `noise` divides each record's by its noise
    /// level estimated from the data (needed to mix kinds), `equal` leaves them in their
    /// units (N, m/s).
    #[arg(long, value_name = "noise|equal", default_value = "noise", value_parser = parse_weights)]
    pub weights: Weights,
    /// Profile likelihood of each fitted parameter (the others refitted on a grid of
    /// values): 95 % interval and flat-profile flag in the output, and with -o
    /// profile-<path>.csv and profile-<path>.svg.
    #[arg(long)]
    pub profile: bool,
    /// Grid values per profile (value ± 4 standard errors, within the bounds).
    #[arg(long, value_name = "N", default_value_t = 9, requires = "profile")]
    pub profile_points: usize,
    /// How the Jacobian is computed: `sensitivity` (forward sensitivities, exact to the
    /// solver tolerance; an error where a record does not support them) or `fd` (central
    /// finite differences). Default: sensitivities where every record supports them,
    /// else finite differences (fit.json's `gradient` says which and why).
    #[arg(long, value_name = "sensitivity|fd", value_parser = parse_gradient)]
    pub gradient: Option<Gradient>,
    /// How the parameters' uncertainty is stated: `wald` (the covariance s²(JᵀJ)⁻¹, which
    /// assumes independent residuals) or `block-bootstrap` (also refits of resampled
    /// residual blocks, which keep their autocorrelation: a `bootstrap` section in the
    /// JSON beside the Wald errors).
    #[arg(long, value_name = "wald|block-bootstrap", default_value = "wald", value_parser = ["wald", "block-bootstrap"])]
    pub uncertainty: String,
    /// Bootstrap refits (at least 20).
    #[arg(long, value_name = "N", default_value_t = sedof_experiments::bootstrap::DEFAULT_REPLICATES)]
    pub replicates: usize,
    /// Seed of the bootstrap's resampling (the same seed gives the same result).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
}

/// The uncertainty method the flags ask for.
fn uncertainty(args: &FitArgs) -> CliResult<Uncertainty> {
    if args.uncertainty == "wald" {
        return Ok(Uncertainty::Wald);
    }
    if args.replicates < sedof_experiments::bootstrap::MIN_REPLICATES {
        return Err(CliError::invalid(anyhow!(
            "--replicates {}: must be >= {}",
            args.replicates,
            sedof_experiments::bootstrap::MIN_REPLICATES
        )));
    }
    Ok(Uncertainty::BlockBootstrap { replicates: args.replicates, seed: args.seed })
}

fn parse_gradient(s: &str) -> Result<Gradient, String> {
    match Gradient::from_name(s) {
        Some(g @ (Gradient::Sensitivity | Gradient::FiniteDifferences)) => Ok(g),
        _ => Err(format!("{s:?}: must be sensitivity or fd")),
    }
}

/// Checks every input (records, scenarios, parameters, bounds) before any fitting
/// (`sedof_experiments::fit_input`); every refusal exits 2.
fn prepare(args: &FitArgs) -> CliResult<Prepared> {
    if !(args.ftol.is_finite() && args.ftol >= 0.0) {
        return Err(CliError::invalid(anyhow!("--ftol {}: must be finite and >= 0", args.ftol)));
    }
    if args.profile && args.profile_points < 3 {
        return Err(CliError::invalid(anyhow!("--profile-points {}: must be >= 3", args.profile_points)));
    }
    let request = Request {
        scenario: args.scenario.clone(),
        data: args.data.clone(),
        params: args.params.clone(),
        bounds: args.bounds.clone(),
        sets: args.sets.clone(),
        lift_off: args.lift_off,
        max_iterations: args.max_iterations,
        threads: args.threads,
    };
    let read = |p: &Path| load::read_text(p).map_err(|e| e.error.to_string());
    request.prepare(&read).map_err(CliError::invalid)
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

fn parse_weights(s: &str) -> Result<Weights, String> {
    Weights::from_name(s).ok_or_else(|| format!("{s:?}: must be noise or equal"))
}

/// Runs `sedof fit`.
pub fn run(args: &FitArgs, cancel: Arc<AtomicBool>) -> CliResult {
    load::set_quiet(args.quiet);
    let uncertainty = uncertainty(args)?;
    let Prepared { cases, params, .. } = prepare(args)?;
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
        ftol: args.ftol,
        progress: Some(&tick),
        cancel: Some(cancel),
        weights: args.weights,
        gradient: args.gradient.unwrap_or_default(),
        uncertainty,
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
    for w in &r.warnings {
        load::note(&format!("warning: {w}"));
    }
    let mut summary = sedof_experiments::fit_report::to_json(&r);
    let profiles = if args.profile {
        let bar = ProgressBar::new_spinner();
        if args.quiet || !std::io::stderr().is_terminal() {
            bar.set_draw_target(ProgressDrawTarget::hidden());
        }
        bar.set_style(
            ProgressStyle::with_template("{spinner} profiles: {pos} simulations, {elapsed}").expect("template"),
        );
        let tick = |_: Progress| bar.inc(1);
        let opts = FitOptions { progress: Some(&tick), ..opts };
        let p = profile::profiles(&cases, &r, &opts, args.profile_points);
        bar.finish_and_clear();
        match p {
            Ok(p) => p,
            Err(FitError::Interrupted) => {
                eprintln!("sedof: profile interrupted; no result");
                return Ok(code::INTERRUPTED);
            }
            Err(FitError::Invalid(m)) => return Err(CliError::invalid(anyhow!(m))),
            Err(e) => return Err(CliError { code: code::SOLVER, error: anyhow!(e) }),
        }
    } else {
        Vec::new()
    };
    if args.profile {
        summary["profiles"] = profile_report::to_json(&profiles);
    }
    if let Some(dir) = &args.output {
        write_outputs(dir, &cases, &r, &summary).map_err(CliError::runtime)?;
        for p in &profiles {
            profile_report::write(dir, p).map_err(|e| {
                CliError::runtime(anyhow!("-o {}: {}.csv/.svg: {e}", dir.display(), profile_report::stem(p)))
            })?;
        }
    }
    if args.json {
        say!("{}", serde_json::to_string_pretty(&summary).expect("JSON"));
    } else {
        print_text(&r, cases.len());
        for p in &profiles {
            let end = |e: Option<f64>| e.map_or_else(|| "open".to_string(), |v| format!("{v:.6e}"));
            let flat = if p.flat { "  FLAT: not identifiable within the scanned range" } else { "" };
            say!("  profile {}: 95 % interval [{}, {}]{flat}", p.path, end(p.lower), end(p.upper));
        }
    }
    Ok(code::OK)
}

/// The text table of a fit: parameters, correlations, RMS per record and joint.
fn print_text(r: &FitResult, records: usize) {
    let what = r.kind.map_or_else(|| "mixed-kind".to_string(), |k| k.to_string());
    say!(
        "fit of {records} {what} record(s), {} weights, gradients by {}: {} after {} iteration(s)",
        r.weights.name(),
        if r.gradient.contains("sensitivity") { "forward sensitivities" } else { "finite differences" },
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
    if let Some(b) = &r.bootstrap {
        say!(
            "  block bootstrap ({} replicates, seed {}, {} failed): standard error and 95 % percentile interval",
            b.replicates,
            b.seed,
            b.failed
        );
        for (p, e) in r.params.iter().zip(&b.params) {
            let ratio = p
                .std_error
                .filter(|s| *s > 0.0)
                .map_or_else(String::new, |s| format!(", {:.2}x Wald", e.std_error / s));
            say!("    {} ± {:.4e} [{:.6e}, {:.6e}]{ratio}", p.param.path, e.std_error, e.lower, e.upper);
        }
        for k in &b.blocks {
            say!(
                "    {}: lag-1 autocorrelation {:.3}, blocks of {} of {} points",
                k.file,
                k.lag1_autocorrelation,
                k.block_length,
                k.points
            );
        }
    }
    print_correlations(r);
    let step = r.newton_step.map_or_else(|| "n/a".to_string(), |s| format!("{s:.3e}"));
    say!(
        "  end: gradient_norm {:.3e}, remaining Gauss-Newton step {step} standard errors ({})",
        r.gradient_norm,
        if r.stationary { "stationary" } else { "NOT stationary" }
    );
    say!(
        "  n_points {}, n_params {}, rss {:.6e}, aic {:.4}, bic {:.4}{}",
        r.n_points,
        r.n_params,
        r.rss,
        r.aic,
        r.bic,
        if r.on_bound { " (a parameter is on a bound: aic/bic do not hold)" } else { "" }
    );
    if let (Some(b), Some(a), Some(k)) = (r.rms_before, r.rms_after, r.kind) {
        let u = k.error_unit();
        say!("  RMS over all points: {b:.4} {u} before, {a:.4} {u} after");
    }
    say!("  weighted RMS over all points: {:.4} before, {:.4} after", r.weighted_rms_before, r.weighted_rms_after);
    for (b, a) in r.before.iter().zip(&r.after) {
        let u = a.kind.error_unit();
        say!(
            "  {}: RMS {:.4} -> {:.4} {u}, max {:.4} -> {:.4} {u} (noise {:.3e} {u})",
            b.file,
            b.rms,
            a.rms,
            b.max_abs,
            a.max_abs,
            a.noise
        );
    }
}

/// The correlation table, `!` beside each entry with |r| > 0.95, and the flagged pairs.
fn print_correlations(r: &FitResult) {
    use sedof_experiments::correlation::{correlation, strong_pairs, STRONG};
    let Some(cov) = &r.covariance else {
        say!("  correlation: n/a (JᵀJ is singular)");
        return;
    };
    let corr = correlation(cov);
    say!("  correlation:");
    for (i, row) in corr.iter().enumerate() {
        let cells: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(j, c)| match c {
                Some(c) if c.abs() > STRONG && i != j => format!("{c:>7.3}!"),
                Some(c) => format!("{c:>7.3} "),
                None => format!("{:>7} ", "n/a"),
            })
            .collect();
        say!("    [{}] {}  {}", i + 1, cells.join(""), r.params[i].param.path);
    }
    for (i, j, c) in strong_pairs(&corr) {
        say!(
            "  strongly correlated (|r| > {STRONG}): {} and {} (r = {c:.3}): the records pin down a combination, not each",
            r.params[i].param.path,
            r.params[j].param.path
        );
    }
}

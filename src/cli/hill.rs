//! `sedof hill`: steady-state sweeps of a scenario's muscle, the fit of Hill's hyperbola
//! (Eq. 10) and its comparison with the closed forms (Eqs. 13-14). The science lives in
//! `sedof-hill`; this module parses flags, shows progress and writes the outputs.

use super::load;
use super::run::EncodingArg;
use crate::cli::stdout::{say, say_raw};
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::Args;
use sedof_hill::fit::rel_diff;
use sedof_hill::sweep::{self, HillError, Selection, Settle};
use sedof_hill::{Analysis, Options};
use sedof_output::atomic::AtomicFile;
use sedof_output::shortest;
use sedof_plot::{Chart, Series, Style};
use serde_json::Value;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Arguments of `sedof hill`.
#[derive(Debug, Args)]
pub struct HillArgs {
    /// Scenario file whose muscle is swept (its protocol only sets the operating length).
    pub scenario: PathBuf,
    /// Which sweeps: force-clamp releases, isovelocity ramps, or both.
    #[arg(long, default_value = "both", value_name = "isotonic|isovelocity|both")]
    pub mode: String,
    /// Runs per sweep (loads spread over (0, F_M,0)); at least 4.
    #[arg(long, default_value_t = 12, value_name = "N")]
    pub points: usize,
    /// Write hill.json, hill.csv, hill.svg and hill.mcap (every run, steady points on
    /// /hill/points) into DIR (created if missing).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Message encoding of hill.mcap, as for `sedof run` (same topics, field names and
    /// values in both; see docs/foxglove.md).
    #[arg(long, value_enum, default_value_t = EncodingArg::Protobuf, value_name = "KIND")]
    pub encoding: EncodingArg,
    /// Print one JSON object (points, fit, predicted, paper) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// No progress bar, no notes.
    #[arg(short, long)]
    pub quiet: bool,
    /// Compare with the paper's Eqs. 13-14 at this kappa (default: the closure's kappa
    /// under gearing, no comparison under the equilibrium closure).
    #[arg(long, value_name = "K")]
    pub paper_kappa: Option<f64>,
    /// Steady-state window in s (>= 1e-6): the watched quantity must stay within rtol over it, read at 10 samples per window; `solver.method = auto` runs as bdf in sweeps.
    #[arg(long, default_value_t = Settle::default().window, value_name = "S")]
    pub settle_window: f64,
    /// Steady-state relative tolerance.
    #[arg(long, default_value_t = Settle::default().rtol, value_name = "RTOL")]
    pub settle_rtol: f64,
    /// Longest run after the release or ramp start, in s.
    #[arg(long, default_value_t = Settle::default().max_duration, value_name = "S")]
    pub max_duration: f64,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Override a scenario field by its dotted path (as in `sedof run`). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Sweep steady isovelocity lengthening ramps instead (issue 22): the eccentric
    /// force-velocity curve beside its closed form, its plateau and the slope ratio at
    /// v = 0 (`--points` ramps; table or `--json`; `-o` and `--mode` do not apply).
    #[arg(long)]
    pub lengthening: bool,
}

/// Runs `sedof hill`.
pub fn run(args: &HillArgs, cancel: Arc<AtomicBool>) -> CliResult {
    super::load::set_quiet(args.quiet);
    let selection = Selection::from_name(&args.mode)
        .ok_or_else(|| CliError::invalid(anyhow!("--mode = {}: must be isotonic, isovelocity or both", args.mode)))?;
    if args.points < 4 {
        return Err(CliError::invalid(anyhow!(
            "--points = {}: must be >= 4 (three parameters are fitted)",
            args.points
        )));
    }
    if let Some(k) = args.paper_kappa {
        if !(0.0..1.0).contains(&k) {
            return Err(CliError::invalid(anyhow!("--paper-kappa = {k}: must be in [0, 1)")));
        }
    }
    if args.threads == Some(0) {
        return Err(CliError::invalid(anyhow!("--threads = 0: must be >= 1")));
    }
    let settle = Settle { window: args.settle_window, rtol: args.settle_rtol, max_duration: args.max_duration };
    settle.check().map_err(|e| {
        CliError::invalid(anyhow!(
            "{}",
            e.to_string().replace("settle.", "--settle-").replace("--settle-max_duration", "--max-duration")
        ))
    })?;
    let (scenario, _, _) = load::problem(&args.scenario, &args.sets)?;
    let n_runs = if args.lengthening {
        args.points + 2
    } else if selection == Selection::Both {
        2 * args.points
    } else {
        args.points
    };
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(n_runs as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} runs, {elapsed}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b.set_message("hill sweep");
        b
    });
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let threads = args.threads.unwrap_or_else(sweep::default_threads);
    if args.lengthening {
        let plan = super::hill_lengthening::Plan { points: args.points, threads, json: args.json };
        let done = super::hill_lengthening::run(&args.scenario, &scenario, plan, &settle, cancel, &tick);
        if let Some(b) = &bar {
            b.finish_and_clear();
        }
        return done;
    }
    let opts = Options {
        selection,
        points: args.points,
        settle,
        paper_kappa: args.paper_kappa,
        threads,
        record: args.output.is_some(),
    };
    let analysis = Analysis::run(&scenario, &opts, Some(cancel), &tick);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let analysis = match analysis {
        Ok(a) => a,
        Err(HillError::Interrupted) => {
            eprintln!("sedof: hill sweep interrupted; nothing written");
            return Ok(code::INTERRUPTED);
        }
        Err(e) => return Err(CliError::invalid(anyhow!("{}: {e}", args.scenario.display()))),
    };
    for note in &analysis.setup.notes {
        eprintln!("note: {note}");
    }
    for p in analysis.unsettled() {
        eprintln!(
            "warning: {} run at {} {} did not settle and is not used: {}",
            p.job.mode.name(),
            p.job.target,
            unit_of(p.job.mode),
            p.note.as_deref().unwrap_or("")
        );
    }
    let doc = sedof_hill::report::to_json(&analysis, scenario.name());
    if let Some(dir) = &args.output {
        write_outputs(dir, &analysis, &doc, args.encoding).map_err(CliError::runtime)?;
    }
    if args.json {
        say!("{}", serde_json::to_string_pretty(&doc).expect("JSON"));
    } else {
        say_raw!("{}", table(&analysis));
    }
    match &analysis.fit {
        Ok(_) => Ok(code::OK),
        Err(e) => Err(CliError { code: code::SOLVER, error: anyhow!("{}: {e}", args.scenario.display()) }),
    }
}

fn unit_of(mode: sweep::Mode) -> &'static str {
    match mode {
        sweep::Mode::Isotonic | sweep::Mode::Inertial => "N",
        sweep::Mode::Isovelocity => "m/s",
    }
}

/// The human-readable table.
pub fn table(a: &Analysis) -> String {
    let mut o = String::new();
    let s = &a.setup;
    let settled = a.points.iter().filter(|p| p.settled).count();
    o.push_str(&format!(
        "Hill sweep: {} runs, {settled} settled (window {} s, rtol {:.0e}); F_M,0 = {:.6} N at l_AE = {:.6} m\n",
        a.points.len(),
        a.settle.window,
        a.settle.rtol,
        s.f_m0,
        s.l_ae0
    ));
    match &a.fit {
        Err(e) => o.push_str(&format!("no fit: {e}\n")),
        Ok(f) => {
            let paper_k = a.paper_kappa.map_or("-".to_string(), |k| format!("kappa={k}"));
            o.push_str(&format!(
                "{:<9} {:>14} {:>11} {:>14} {:>10} {:>14} {:>10}\n",
                "param",
                "fitted",
                "± sigma",
                format!("model(k={})", s.predicted.kappa),
                "rel.diff",
                format!("paper({paper_k})"),
                "rel.diff"
            ));
            for r in a.rows() {
                let sig = r.sigma.map_or("-".into(), |x| format!("{x:.2e}"));
                let (pv, pd) = match r.paper {
                    Some(p) => (format!("{p:.6}"), format!("{:+.3e}", rel_diff(r.fitted, p))),
                    None => ("-".into(), "-".into()),
                };
                o.push_str(&format!(
                    "{:<9} {:>14.6} {:>11} {:>14.6} {:>+10.3e} {:>14} {:>10}  {}\n",
                    r.name,
                    r.fitted,
                    sig,
                    r.predicted,
                    rel_diff(r.fitted, r.predicted),
                    pv,
                    pd,
                    r.unit
                ));
            }
            o.push_str(&format!("residual RMS {:.3e} (dimensionless: velocity / l_M,max, force / F_M,0)\n", f.rms));
        }
    }
    if let Some((Ok(i), Ok(v))) = &a.by_mode {
        o.push_str(&format!(
            "bidirectionality: isotonic vs isovelocity fit: A {:+.3e}, B {:+.3e}, F_M,0 {:+.3e} (relative)\n",
            rel_diff(v.a, i.a),
            rel_diff(v.b, i.b),
            rel_diff(v.f_m0, i.f_m0)
        ));
    }
    if let Some(k) = &a.kappa {
        o.push_str(&format!(
            "kappa_eff during a ramp at {:.4e} m/s on the sloped law (Eq. A.2 beside it):\n",
            k.velocity
        ));
        for i in &k.instants {
            o.push_str(&format!(
                "  t = {:.4} s  l_AE = {:.6} m  kappa_eff = {:.5}  Eq. A.2: {:.5}\n",
                i.t, i.l_ae, i.kappa_eff, i.kappa_a2
            ));
        }
    }
    o
}

/// The SVG plot: force on x, shortening velocity `-dl_M/dt` on y.
pub fn chart(a: &Analysis, title: &str) -> Chart {
    let s = &a.setup;
    let f0 = s.f_m0;
    let mut c = Chart::new(title, "muscle force F_M (N)", "shortening velocity -dl_M/dt (m/s)");
    let curve = |aa: f64, bb: f64, ff0: f64| -> Vec<(f64, f64)> {
        (0..=200).map(|i| ff0 * i as f64 / 200.0).map(|f| (f, bb * (ff0 - f) / (f + aa))).collect()
    };
    // The curve near F = 0 can run far above the measured points; show them, not it.
    let v_top = a.points.iter().filter(|p| p.settled).map(|p| -p.v_m).fold(0.0, f64::max);
    c.y_range = Some((0.0, 1.1 * v_top.max(1e-9)));
    c.x_range = Some((0.0, 1.05 * f0));
    for (mode, color) in
        [(sweep::Mode::Isotonic, "#1f77b4"), (sweep::Mode::Isovelocity, "#d62728"), (sweep::Mode::Inertial, "#9467bd")]
    {
        let pts: Vec<(f64, f64)> =
            a.points.iter().filter(|p| p.settled && p.job.mode == mode).map(|p| (p.f_m, -p.v_m)).collect();
        if !pts.is_empty() {
            c.push(Series::new(format!("{} steady states", mode.name()), pts, Style::Markers).color(color));
        }
    }
    if let Ok(f) = &a.fit {
        c.push(Series::new("fit of Eq. 10", curve(f.a, f.b, f.f_m0), Style::Line).color("#2ca02c"));
    }
    let p = s.predicted;
    c.push(
        Series::new(format!("model closed form (kappa = {})", p.kappa), curve(p.a(f0), p.b(), f0), Style::Dashed)
            .color("#333333"),
    );
    if let Some(q) = a.paper() {
        if q.kappa != p.kappa {
            c.push(
                Series::new(
                    format!("paper Eqs. 13-14 (kappa = {})", q.kappa),
                    curve(q.a(f0), q.b(), f0),
                    Style::Dotted,
                )
                .color("#9467bd"),
            );
        }
    }
    c
}

/// hill.csv: one row per run, one header row with `name [unit]` columns (`[-]` marks
/// text), numbers in their shortest round-trip form. The target is in `target_force`
/// (force clamps) or `target_velocity` (ramps), the other cell empty.
fn hill_csv(a: &Analysis) -> String {
    let mut csv = String::from(
        "mode [-],target_force [N],target_velocity [m/s],f_m [N],v_m [m/s],shortening_velocity [m/s],settled [-],t [s],spread [1],kappa_eff [1],fitted_v_m [m/s],predicted_v_m [m/s]\n",
    );
    let s = &a.setup;
    let cell = |x: Option<f64>| x.map_or(String::new(), shortest);
    for p in &a.points {
        let fitted = a.fit.as_ref().ok().map(|f| -f.b * (f.f_m0 - p.f_m) / (p.f_m + f.a));
        let predicted = s.predicted.velocity(p.f_m, s.f_m0);
        let isotonic = p.job.mode == sweep::Mode::Isotonic;
        let cells = [
            p.job.mode.name().to_string(),
            cell(isotonic.then_some(p.job.target)),
            cell((!isotonic).then_some(p.job.target)),
            cell(Some(p.f_m)),
            cell(Some(p.v_m)),
            cell(Some(-p.v_m)),
            p.settled.to_string(),
            cell(Some(p.t)),
            cell(Some(p.spread)),
            cell(p.kappa_eff),
            cell(fitted),
            cell(Some(predicted)),
        ];
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    csv
}

/// Writes the four files into `dir` (missing folders are created); an error names the
/// file as `-o` gave its folder.
fn write_outputs(dir: &Path, a: &Analysis, doc: &Value, encoding: EncodingArg) -> anyhow::Result<()> {
    let named = |name: &str, e: std::io::Error| anyhow!("-o {}: {}: {e}", dir.display(), dir.join(name).display());
    let put = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
        let write = || -> std::io::Result<()> {
            let mut f = AtomicFile::create(&dir.join(name))?;
            f.writer().write_all(bytes)?;
            f.commit()
        };
        write().map_err(|e| named(name, e))
    };
    put("hill.json", (serde_json::to_string_pretty(doc).expect("JSON") + "\n").as_bytes())?;
    put("hill.csv", hill_csv(a).as_bytes())?;
    let title = format!("Steady states of {} on Hill's hyperbola", doc["scenario"].as_str().unwrap_or("scenario"));
    put("hill.svg", chart(a, &title).to_svg().as_bytes())?;
    let mcap = || -> std::io::Result<()> {
        let file = AtomicFile::create(&dir.join("hill.mcap"))?;
        sedof_hill::record::write_mcap(file, a, encoding.into())?.commit()
    };
    mcap().map_err(|e| named("hill.mcap", e))
}

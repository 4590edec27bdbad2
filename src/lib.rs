//! The `sedof` command line as a library: the binary (`src/main.rs`) and the Python
//! package's `sedof` console command (python/) both call [`main_with_args`].
//!
//! `sedof`: a three-element muscle simulator (Günther & Schmitt's macroscopic ansatz).
//!
//! Parsing happens in two stages, as in ripgrep: clap reads the raw flags, each
//! subcommand then checks its inputs completely before any work starts. Only `main`
//! turns an error into an exit code and prints its cause chain.

mod cli;
mod error;

use clap::{Parser, Subcommand};
use error::code;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

const EXIT_CODES: &str = "\
Exit codes:
  0    done
  1    runtime error (I/O, unwritable output, full disk)
  2    invalid input (scenario, --set, flags): every problem is listed with its path, value and rule
  3    solver failure (step size underflow, budget, l_AE <= 0): samples so far are kept
  130  interrupted (SIGINT): outputs hold every sample so far";

#[derive(Debug, Parser)]
#[command(
    name = "sedof",
    version,
    about = "Simulate the three-element muscle model of Günther & Schmitt and check it against Hill's hyperbola",
    after_help = format!("Example:\n  sedof run scenarios/isometric-tetanus.json --csv tetanus.csv --json\n\n{EXIT_CODES}")
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario and write its outputs.
    #[command(after_help = format!(
        "Examples:\n  sedof run scenarios/quick-release.json --csv qr.csv\n  sedof run quick-release --no-output --csv - --rate 1000 | head\n  sedof run scenarios/isovelocity-ramp.json --set protocol.velocity=-0.05 --json --no-output\n\n{EXIT_CODES}"
    ))]
    Run(cli::run::RunArgs),
    /// Show what an MCAP file holds: channels, message counts, time range, metadata, attachments.
    #[command(
        after_help = "Examples:\n  sedof inspect quick-release.mcap\n  sedof inspect quick-release.mcap --json\n\nExit codes:\n  0    done\n  2    the file is missing, not an MCAP file, or damaged"
    )]
    Inspect(cli::inspect::InspectArgs),
    /// Draw quantities of a run file (MCAP or CSV) into one SVG: a quick look without Foxglove.
    #[command(
        after_help = "Examples:\n  sedof plot qr.mcap --y f_m,f_se\n  sedof plot qr.csv --y l_se --x t -o l_se.svg\n  sedof plot qr.mcap --y f_m --x v_m -o - > fv.svg\n\nWithout -o the SVG goes beside FILE with the extension .svg (qr.mcap gives qr.svg).\n\nExit codes:\n  0    done\n  1    the SVG could not be written\n  2    the file is missing or not a sedof run file, or a name is not one of its quantities"
    )]
    Plot(cli::plot::PlotArgs),
    /// Recompute the seed paper's Figs. 2-5 (CSV + SVG) and print its numbers beside the tool's.
    #[command(
        after_help = "Examples:\n  sedof paper fig5 -o figures\n  sedof paper all -o docs/paper\n\nExit codes:\n  0    done\n  1    a file could not be written\n  2    invalid figure name or -o is not a folder\n  3    a time-domain run of fig2 failed"
    )]
    Paper(cli::paper::PaperArgs),
    /// Compare a run with a measured record (piglet data): RMS and max error, SVG overlay, CSV.
    #[command(after_help = format!(
        "Example:\n  sedof compare scenarios/guenther2007/quickrelease-200.json ../shared/data/guenther2007/quickrelease/34_quickrelease_piglet_guenther200.dat -o qr200\n\n{EXIT_CODES}"
    ))]
    Compare(cli::compare::CompareArgs),
    /// Fit scenario parameters to measured records (bounded Levenberg-Marquardt over full simulations; gradients by forward sensitivities or finite differences).
    #[command(after_help = format!(
        "Gradients are forward sensitivities (exact to the solver tolerance, integrated with each run; through the release and the lift-off time too) where every record supports them, else central finite differences; --gradient sensitivity|fd chooses. The simulations run in parallel.\n\nEvery fit reports the parameters' covariance and correlation (pairs with |r| > 0.95 flagged).\n\nExamples:\n  sedof fit scenarios/guenther2007 ../shared/data/guenther2007/concentric/*.dat --param muscle.d_pde_max --param muscle.r_pde -o fit-concentric\n  # joint fit of mixed kinds, each record weighted by its estimated noise (the default):\n  sedof fit scenarios/guenther2007 ../shared/data/guenther2007/*/*.dat --param muscle.f_ae_max --weights noise\n  # every residual in its unit (one kind only):\n  sedof fit scenarios/guenther2007 ../shared/data/guenther2007/quickrelease/*.dat --param muscle.f_ae_max --weights equal\n  # kappa under the gearing closure:\n  sedof fit scenarios/guenther2007 ../shared/data/guenther2007/concentric/*.dat --set 'muscle.closure={{\"type\":\"gearing\",\"kappa\":0.2}}' --param muscle.closure.kappa --param muscle.f_ae_max\n  # the same fit with finite-difference gradients (the default is forward sensitivities):\n  sedof fit scenarios/guenther2007 ../shared/data/guenther2007/concentric/*.dat --param muscle.d_pde_max --param muscle.r_pde --gradient fd\n  # profile likelihoods (profile-<path>.csv/.svg into -o):\n  sedof fit scenarios/guenther2007 ../shared/data/guenther2007/quickrelease/*.dat --param muscle.f_ae_max --param muscle.r_pde --profile --profile-points 9 -o fit-qr\n\n{EXIT_CODES}"
    ))]
    Fit(cli::fit::FitArgs),
    /// Sweep a scenario's muscle to steady states (force clamps, isovelocity ramps), fit Hill's Eq. 10 and compare with Eqs. 13-14.
    #[command(
        after_help = "Examples:\n  sedof hill scenarios/isotonic-clamp.json\n  sedof hill scenarios/gearing-median-piglet.json --points 16 -o hill-gearing --json\n  sedof hill scenarios/isotonic-clamp.json --paper-kappa 0.2 --mode isovelocity\n\nExit codes:\n  0    done (runs that did not settle are listed on stderr and left out of the fit)\n  1    an output file could not be written\n  2    invalid input (scenario, flags)\n  3    too few settled runs for a fit\n  130  interrupted"
    )]
    Hill(cli::hill::HillArgs),
    /// Print the paper's closed forms (Eqs. 9-25) for a scenario's muscle or the flags': A, B, A_rel, l_M,max, c_h0, and steady curves as CSV.
    #[command(
        after_help = "Examples:\n  sedof analytic\n  sedof analytic scenarios/isotonic-clamp.json --json\n  sedof analytic --kappa 0.09 --d-pde-max 2200 --json\n  sedof analytic --r-pde 0.01 --csv curves.csv\n\nExit codes:\n  0    done\n  1    the CSV could not be written\n  2    invalid parameter or scenario"
    )]
    Analytic(cli::analytic::AnalyticArgs),
    /// Run the validation suite: paper numbers, steady states of both closures, bidirectionality, energy balance, integrator agreement.
    #[command(
        after_help = "Examples:\n  sedof validate\n  sedof validate --json\n  sedof validate --plots docs/validation\n\nExit codes:\n  0    every check passed\n  1    a check failed (the failing rows are listed on stderr) or a plot could not be written\n  2    the --scenarios folder is missing or empty (without it, the compiled-in scenarios are used)"
    )]
    Validate(cli::validate::ValidateArgs),
    /// List the scenarios compiled into sedof (usable by name anywhere a scenario file is expected).
    #[command(
        after_help = "Examples:\n  sedof scenarios\n  sedof run quick-release --csv qr.csv\n\nA scenario argument that is no file here but names a shipped scenario (quick-release,\nscenarios/quick-release.json, guenther2007/quickrelease-200) loads the compiled-in copy."
    )]
    Scenarios(cli::scenarios::ScenariosArgs),
    /// Serve a scenario live to Foxglove over WebSocket: stream its run, take its numeric fields as parameters, play/pause/seek.
    #[command(
        after_help = "Connect in Foxglove (or Lichtblick): Open connection -> Foxglove WebSocket -> ws://127.0.0.1:8765,\nthen open the Parameters panel to change a scenario field (e.g. muscle.f_ae_max); see docs/foxglove.md.\n\nExamples:\n  sedof serve scenarios/quick-release.json\n  sedof serve quick-release --speed 0.1 --encoding json\n  sedof serve scenarios/isometric-tetanus.json --port 0\n\nExit codes:\n  1    the server could not start (port in use, address not available)\n  2    invalid input (scenario, --set, flags), or a run longer than 1000000 samples\n  130  ended by Ctrl-C (the normal way to stop it)"
    )]
    Serve(cli::serve::ServeArgs),
    /// Print the JSON Schema of scenario files.
    #[command(after_help = "Example:\n  sedof schema > scenario.schema.json")]
    Schema,
}

/// Runs the command line on `args` (the first is the program name, as in
/// `std::env::args_os()`) and returns the process's exit code.
///
/// Installs the process-wide signal handling (SIGPIPE to its default, a Ctrl-C handler):
/// call it once, as a process's main function.
pub fn main_with_args<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    // Like other Unix filters, end quietly when the reader of stdout goes away
    // (`sedof inspect x.mcap | head`) instead of panicking on the write.
    // SAFETY: called before any thread is started; resets one signal to its default.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        // Help and version go to stdout, usage errors to stderr (exit 2); a failed write of
        // either ends like any other failed write.
        Err(e) => {
            let c = if e.use_stderr() { code::INVALID } else { code::OK };
            let printed = e.print();
            return match (printed, cli::stdout::finish()) {
                (Err(w), _) if w.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::from(EXIT_PIPE),
                (Err(w), _) => failed_stdout(&format!("cannot write to standard output: {}", cli::stdout::plain(&w))),
                (Ok(()), cli::stdout::Outcome::Closed) => ExitCode::from(EXIT_PIPE),
                (Ok(()), cli::stdout::Outcome::Failed(msg)) => failed_stdout(&msg),
                (Ok(()), cli::stdout::Outcome::Written) => ExitCode::from(c as u8),
            };
        }
    };
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let flag = cancel.clone();
        // The first Ctrl-C asks the run to stop and finish its files; a second one ends
        // the process at once, removing the temporary files it leaves unfinished (the
        // targets are never touched: they appear only when complete).
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                sedof_output::atomic::remove_unfinished();
                std::process::exit(code::INTERRUPTED);
            }
        });
    }
    let result = match &cli.command {
        Command::Run(args) => cli::run::run(args, cancel),
        Command::Hill(args) => cli::hill::run(args, cancel.clone()),
        Command::Analytic(args) => cli::analytic::run(args),
        Command::Validate(args) => cli::validate::run(args),
        Command::Compare(args) => cli::compare::run(args, cancel),
        Command::Fit(args) => cli::fit::run(args, cancel),
        Command::Paper(args) => cli::paper::run(args),
        Command::Inspect(args) => cli::inspect::run(args),
        Command::Plot(args) => cli::plot::run(args),
        Command::Scenarios(args) => cli::scenarios::run(args),
        Command::Serve(args) => cli::serve::run(args, cancel),
        Command::Schema => {
            cli::stdout::say!(
                "{}",
                serde_json::to_string_pretty(&sedof_core::scenario::schema::schema()).expect("schema is JSON")
            );
            Ok(code::OK)
        }
    };
    let code = match &result {
        Ok(c) => *c,
        Err(e) => {
            eprintln!("sedof: {e}");
            e.code
        }
    };
    // A failed write to stdout is an error of its own (exit 1 unless the subcommand already
    // failed with its code); a closed pipe ends quietly, as SIGPIPE would.
    match cli::stdout::finish() {
        cli::stdout::Outcome::Written => ExitCode::from(code as u8),
        cli::stdout::Outcome::Closed => ExitCode::from(if code == code::OK { EXIT_PIPE } else { code as u8 }),
        cli::stdout::Outcome::Failed(msg) => {
            eprintln!("sedof: {msg}");
            ExitCode::from(if code == code::OK { code::RUNTIME as u8 } else { code as u8 })
        }
    }
}

/// Exit code after the reader of stdout went away (128 + SIGPIPE, what a shell reports
/// for a process that SIGPIPE ended).
const EXIT_PIPE: u8 = 141;

fn failed_stdout(msg: &str) -> ExitCode {
    eprintln!("sedof: {msg}");
    ExitCode::from(code::RUNTIME as u8)
}

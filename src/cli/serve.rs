//! `sedof serve`: a live Foxglove WebSocket server of a scenario (see `sedof_serve` and
//! docs/foxglove.md, "Live connection"). The scenario, every `--set` and every limit are
//! checked before the server starts; the closing status is 130 after Ctrl-C or SIGTERM.

use super::load;
use super::run::EncodingArg;
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::Args;
use sedof_core::scenario::Scenario;
use sedof_serve::{Attachment, Options, ServeError};
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Arguments of `sedof serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Scenario file (JSON), or the name of a shipped scenario (`sedof scenarios`).
    pub scenario: PathBuf,
    /// TCP port (0: any free port; the bound address is printed on stderr).
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// Address to listen on. The default serves this machine only; 0.0.0.0 exposes the
    /// server to the network, where anyone can change parameters (a warning is printed).
    #[arg(long, default_value = "127.0.0.1", value_name = "ADDR")]
    pub host: String,
    /// Simulation seconds streamed per wall-clock second (0: as fast as --live-rate
    /// allows). The app's speed control replaces it once the user picks a speed there.
    #[arg(long, default_value = "1.0", value_name = "X", allow_negative_numbers = true)]
    pub speed: String,
    /// Messages per second a stream sends at most (0: no limit); the stream slows below
    /// --speed where the run has more. The default is a rate Lichtblick takes in full.
    #[arg(long, default_value = "8000", value_name = "N", allow_negative_numbers = true)]
    pub live_rate: String,
    /// Samples per simulated second of the sampled channels (/muscle/state, /muscle/forces,
    /// /muscle/energy, /protocol) at most: every n-th output sample is streamed (0: all).
    /// 50 keeps them under the app's 60 Hz "High frequency topics" alert.
    #[arg(long, default_value = "0", value_name = "HZ", allow_negative_numbers = true)]
    pub display_rate: String,
    /// Wall-clock seconds one run may take to simulate; a run that takes longer stops
    /// there and streams what it has, with a status naming the limit.
    #[arg(long, default_value = "10", value_name = "S", allow_negative_numbers = true)]
    pub max_run_seconds: String,
    /// Megabytes (10^6 bytes) one run may record, every channel counted; refused up front
    /// when its samples alone would pass it, stopped there otherwise.
    #[arg(long, default_value = "256", value_name = "MB", allow_negative_numbers = true)]
    pub max_run_mb: String,
    /// Clients that get data at once; more connections get an error status and no data.
    #[arg(long, default_value = "16", value_name = "N", allow_negative_numbers = true)]
    pub max_clients: String,
    /// Megabytes the send queues of all clients may hold together (sets each client's
    /// queue length from the first run's mean message size).
    #[arg(long, default_value = "256", value_name = "MB", allow_negative_numbers = true)]
    pub max_queue_mb: String,
    /// The most solver.max_steps a client may set through the Parameters panel.
    #[arg(long, default_value = "2000000", value_name = "N", allow_negative_numbers = true)]
    pub max_steps: String,
    /// Message encoding of the channels (the same as `sedof run --encoding`).
    #[arg(long, value_enum, default_value_t = EncodingArg::Protobuf, value_name = "KIND")]
    pub encoding: EncodingArg,
    /// Override a scenario field before the first run, as in `sedof run --set`. Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Print nothing on stderr but errors (no address line, no line per run).
    #[arg(short, long)]
    pub quiet: bool,
}

/// The lines on stderr: the address once, then one per run.
struct Lines {
    quiet: bool,
}

impl sedof_serve::Report for Lines {
    fn listening(&mut self, addr: SocketAddr) {
        if !self.quiet {
            eprintln!(
                "sedof serve: listening on ws://{addr} (Foxglove: Open connection, Foxglove WebSocket); Ctrl-C ends"
            );
        }
    }
    fn line(&mut self, line: &str) {
        if !self.quiet {
            eprintln!("{line}");
        }
    }
}

/// A number flag: finite and in `range`, or an error naming the flag, the value and the rule.
fn number(flag: &str, s: &str, min: f64, rule: &str) -> CliResult<f64> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= min => Ok(x),
        _ => Err(CliError::invalid(anyhow!("--{flag} = {s}: {rule}"))),
    }
}

/// A whole-number flag of at least `min`.
fn whole(flag: &str, s: &str, min: u64) -> CliResult<u64> {
    match s.trim().parse::<u64>() {
        Ok(x) if x >= min => Ok(x),
        _ => Err(CliError::invalid(anyhow!("--{flag} = {s}: must be a whole number >= {min}"))),
    }
}

/// SIGTERM (a service manager's stop, `kill`) ends the server as Ctrl-C does.
static TERMINATED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_sigterm(_: libc::c_int) {
    TERMINATED.store(true, Ordering::SeqCst);
}

/// Copies a SIGTERM into `cancel` (a signal handler may only touch a static).
fn watch_sigterm(cancel: &Arc<AtomicBool>) {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGTERM, on_sigterm as *const () as libc::sighandler_t);
    }
    let cancel = cancel.clone();
    std::thread::spawn(move || loop {
        if TERMINATED.load(Ordering::SeqCst) {
            cancel.store(true, Ordering::SeqCst);
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    });
}

/// Serves a scenario until Ctrl-C.
pub fn run(args: &ServeArgs, cancel: Arc<AtomicBool>) -> CliResult {
    load::set_quiet(args.quiet);
    let speed = number(
        "speed",
        &args.speed,
        0.0,
        "must be a number >= 0 (simulation seconds per second; 0 = as fast as --live-rate allows)",
    )?;
    let live_rate =
        number("live-rate", &args.live_rate, 0.0, "must be a number >= 0 (messages per second; 0 = no limit)")?;
    let display_rate = number(
        "display-rate",
        &args.display_rate,
        0.0,
        "must be a number >= 0 (samples per second; 0 = every sample)",
    )?;
    let max_run_seconds =
        number("max-run-seconds", &args.max_run_seconds, f64::MIN_POSITIVE, "must be a number > 0 (seconds)")?;
    let max_run_mb = whole("max-run-mb", &args.max_run_mb, 1)?;
    let max_clients = whole("max-clients", &args.max_clients, 1)?;
    let max_queue_mb = whole("max-queue-mb", &args.max_queue_mb, 1)?;
    let max_steps = whole("max-steps", &args.max_steps, 1)?;
    let host: IpAddr = args.host.trim().parse().map_err(|_| {
        CliError::invalid(anyhow!("--host = {}: must be an IP address (127.0.0.1, 0.0.0.0, ::1)", args.host))
    })?;
    let (value, text) = load::read_value(&args.scenario, &args.sets)?;
    let scenario =
        Scenario::from_value(&value).map_err(|e| CliError::invalid(anyhow!("{}: {e}", args.scenario.display())))?;
    for w in scenario.warnings() {
        load::note(&format!("warning: {w}"));
    }
    if !host.is_loopback() {
        eprintln!(
            "warning: --host {host} exposes the server beyond this machine: anyone who can reach port {} can see the runs and change parameters",
            args.port
        );
    }
    let name = args.scenario.file_name().map_or_else(|| "scenario.json".into(), |n| n.to_string_lossy().into_owned());
    let name = if name.ends_with(".json") { name } else { format!("{name}.json") };
    let attachment = Attachment { name, bytes: text.into_bytes() };
    let opts = Options {
        host: host.to_string(),
        port: args.port,
        speed,
        encoding: args.encoding.into(),
        live_rate,
        display_rate,
        max_run_seconds,
        max_run_bytes: max_run_mb.saturating_mul(1_000_000),
        max_clients: usize::try_from(max_clients).unwrap_or(usize::MAX),
        max_queue_bytes: max_queue_mb.saturating_mul(1_000_000),
        max_steps,
        ..Options::default()
    };
    watch_sigterm(&cancel);
    let mut lines = Lines { quiet: args.quiet };
    match sedof_serve::serve(scenario, Some(&attachment), &opts, cancel.clone(), &mut lines) {
        Ok(()) if cancel.load(Ordering::SeqCst) => Ok(code::INTERRUPTED),
        Ok(()) => Ok(code::OK),
        Err(e @ (ServeError::TooLong { .. } | ServeError::TooBig { .. } | ServeError::Problem(_))) => {
            Err(CliError::invalid(anyhow!("{}: {e}", args.scenario.display())))
        }
        Err(e) => Err(CliError::runtime(anyhow!("{}: {e}", args.scenario.display()))),
    }
}

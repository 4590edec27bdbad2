//! `sedof serve`: a live Foxglove WebSocket server of a scenario (see `sedof_serve` and
//! docs/foxglove.md, "Live connection"). The scenario and every `--set` are checked
//! before the server starts; the closing status is 130 after Ctrl-C.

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
    /// Simulation seconds streamed per wall-clock second (0: as fast as possible). The
    /// app's speed control replaces it once the user picks a speed there.
    #[arg(long, default_value = "1.0", value_name = "X", allow_negative_numbers = true)]
    pub speed: String,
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

fn speed(s: &str) -> CliResult<f64> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(CliError::invalid(anyhow!(
            "--speed = {s}: must be a number >= 0 (simulation seconds per second; 0 = as fast as possible)"
        ))),
    }
}

/// Serves a scenario until Ctrl-C.
pub fn run(args: &ServeArgs, cancel: Arc<AtomicBool>) -> CliResult {
    load::set_quiet(args.quiet);
    let speed = speed(&args.speed)?;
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
        settle: Duration::from_millis(200),
    };
    let mut lines = Lines { quiet: args.quiet };
    match sedof_serve::serve(scenario, Some(&attachment), &opts, cancel.clone(), &mut lines) {
        Ok(()) if cancel.load(Ordering::SeqCst) => Ok(code::INTERRUPTED),
        Ok(()) => Ok(code::OK),
        Err(e @ (ServeError::TooLong { .. } | ServeError::Problem(_))) => {
            Err(CliError::invalid(anyhow!("{}: {e}", args.scenario.display())))
        }
        Err(e) => Err(CliError::runtime(anyhow!("{}: {e}", args.scenario.display()))),
    }
}

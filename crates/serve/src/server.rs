//! The server: starts the SDK's WebSocket server on a recorded run and streams it.
//!
//! One plain thread (the caller's) is the engine: it records runs, answers parameter
//! changes and streams messages paced by the [`Clock`]; the SDK runs its sockets on its
//! own tokio runtime and hands the engine commands ([`crate::handlers`]).
//!
//! * A subscription starts a countdown of [`Options::settle`] (0.2 s, so that every panel
//!   of a layout has subscribed); a later one starts it again; then the current run is
//!   streamed from its start to every subscriber.
//! * A valid parameter change records the new run (the old one is dropped: one run in
//!   memory), publishes the new values, and streams the run the same way, with the next
//!   run counter in its `/serve/run` message. An invalid one is answered with the
//!   checker's message as an error status and changes nothing.
//! * A disconnecting client is the SDK's business: the engine keeps logging, and
//!   messages nobody subscribes to are dropped. Each client's queue holds at most
//!   [`BACKLOG`] messages (older ones are dropped for a client that cannot keep up), so
//!   memory stays bounded however long the server runs.

use crate::channels::Channels;
use crate::error::ServeError;
use crate::handlers::{Command, Listener, Params, Shared};
use crate::params;
use crate::recording::Recording;
use crate::stream::Clock;
use foxglove::websocket::{Capability, Parameter, PlaybackState};
use foxglove::{Context, WebSocketServerHandle};
use sedof_core::integrate::Control;
use sedof_core::scenario::Scenario;
use sedof_output::mcap::{Encoding, ScenarioFile};
use serde_json::{json, Map, Value};
use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// Messages a client's queue holds before the oldest are dropped.
pub const BACKLOG: usize = 1 << 17;

/// Messages logged between two looks at the mailbox (at `--speed 0`).
const BURST: usize = 4096;

/// How often the engine looks at the cancel flag.
const TICK: Duration = Duration::from_millis(50);

/// How often clients are told the simulation time while playing. Apps without playback
/// control (Lichtblick) stamp each message with the last time heard, so this is their
/// time resolution; the time goes on the SDK's control queue, so not once per message.
const TIME_TICK: Duration = Duration::from_millis(10);

/// How the server runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// Address to bind (`127.0.0.1`: this machine only).
    pub host: String,
    /// Port (0: any free port; the bound one is handed to `on_listen`).
    pub port: u16,
    /// Simulation seconds per wall second (0: as fast as possible).
    pub speed: f64,
    /// Message encoding of the run's channels.
    pub encoding: Encoding,
    /// Wait after a subscription (or a parameter change) before streaming.
    pub settle: Duration,
}

/// The scenario file attached to each recorded run, as `sedof run` attaches it.
#[derive(Debug, Clone)]
pub struct Attachment {
    /// File name.
    pub name: String,
    /// Bytes.
    pub bytes: Vec<u8>,
}

/// What the engine tells its caller, one line each.
pub trait Report {
    /// The server listens at `addr`.
    fn listening(&mut self, addr: SocketAddr);
    /// A line about a run (one per recorded run, one per refused change).
    fn line(&mut self, line: &str);
}

struct Engine<'a> {
    scenario: Scenario,
    rec: Recording,
    run: u64,
    streams: u64,
    changed: Map<String, Value>,
    cursor: usize,
    restart_at: Option<Instant>,
    ended_told: bool,
    last_time: Instant,
    channels: Channels,
    handle: WebSocketServerHandle,
    shared: Shared,
    opts: &'a Options,
    attachment: Option<&'a Attachment>,
    control: Control,
}

/// Serves `scenario` until `cancel` is set.
pub fn serve(
    scenario: Scenario,
    attachment: Option<&Attachment>,
    opts: &Options,
    cancel: Arc<AtomicBool>,
    report: &mut dyn Report,
) -> Result<(), ServeError> {
    let control = Control { cancel: Some(cancel.clone()) };
    let rec = record(&scenario, attachment, opts.encoding, &control)?;
    report.line(&run_line(1, &scenario, &rec, &Map::new()));
    let now = Instant::now();
    let (tx, rx) = mpsc::channel();
    let shared = Shared {
        tx,
        clock: Arc::new(Mutex::new(Clock::new(opts.speed, now))),
        scenario: Arc::new(Mutex::new(scenario.clone())),
    };
    shared.clock.lock().unwrap_or_else(PoisonError::into_inner).set_end(rec.end_ns);
    let ctx = Context::new();
    let channels = Channels::new(&ctx, &rec)?;
    let info = HashMap::from([
        ("sedof".to_string(), env!("CARGO_PKG_VERSION").to_string()),
        ("scenario".to_string(), scenario.name().to_string()),
    ]);
    let handle = ctx
        .websocket_server()
        .name(format!("sedof {}", scenario.name()))
        .bind(&opts.host, opts.port)
        .capabilities([Capability::Parameters, Capability::Time])
        .playback_time_range(0, rec.end_ns)
        .server_info(info)
        .message_backlog_size(BACKLOG)
        .listener(Arc::new(Listener(shared.clone())))
        .parameter_handler(Arc::new(Params(shared.clone())))
        .start_blocking()?;
    let host: std::net::IpAddr = opts.host.parse().unwrap_or(std::net::IpAddr::from([127, 0, 0, 1]));
    report.listening(SocketAddr::new(host, handle.port()));
    let len = rec.len();
    let mut e = Engine {
        scenario,
        rec,
        run: 1,
        streams: 0,
        changed: Map::new(),
        cursor: len,
        restart_at: None,
        ended_told: true,
        last_time: now,
        channels,
        handle,
        shared,
        opts,
        attachment,
        control,
    };
    e.run_loop(&rx, &cancel, report);
    e.handle.stop().wait_blocking();
    Ok(())
}

fn record(
    scenario: &Scenario,
    attachment: Option<&Attachment>,
    encoding: Encoding,
    control: &Control,
) -> Result<Recording, ServeError> {
    let file = attachment.map(|a| ScenarioFile { name: &a.name, bytes: &a.bytes });
    Recording::record(scenario, file, encoding, control)
}

/// `run 2: muscle.f_ae_max=40 (351 samples, completed, 0.02 s)`.
fn run_line(run: u64, scenario: &Scenario, rec: &Recording, changed: &Map<String, Value>) -> String {
    let what = if changed.is_empty() {
        scenario.name().to_string()
    } else {
        changed.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ")
    };
    let status = rec.failure.as_deref().unwrap_or("completed");
    format!("run {run}: {what} ({} samples, {status}, {:.2} s)", rec.samples, rec.wall_s)
}

impl Engine<'_> {
    fn clock(&self) -> std::sync::MutexGuard<'_, Clock> {
        self.shared.clock.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn run_loop(&mut self, rx: &Receiver<Command>, cancel: &AtomicBool, report: &mut dyn Report) {
        while !cancel.load(Ordering::SeqCst) {
            let now = Instant::now();
            if self.restart_at.is_some_and(|at| now >= at) {
                self.restart_at = None;
                self.start_stream(now);
            }
            let burst_full = self.emit(now);
            let mut wait = if burst_full { Duration::ZERO } else { TICK };
            if let Some(at) = self.restart_at {
                wait = wait.min(at.saturating_duration_since(now));
            }
            if self.cursor < self.rec.len() {
                let next = self.rec.message(self.cursor).log_time;
                if let Some(d) = self.clock().until(next, now) {
                    wait = wait.min(d);
                }
            }
            match rx.recv_timeout(wait) {
                Ok(cmd) => self.handle_command(cmd, report),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }
    }

    /// Streams the current run from its start.
    fn start_stream(&mut self, now: Instant) {
        self.streams += 1;
        self.cursor = 0;
        self.ended_told = false;
        self.clock().restart(self.rec.end_ns, now);
        // Tell clients the stream starts again: apps with playback control get a seek, and
        // the time goes back to 0 (Lichtblick's player counts that as a seek).
        self.handle.broadcast_time(0);
        self.last_time = now;
        let mut state = self.clock().state(now);
        state.did_seek = true;
        self.handle.broadcast_playback_state(state);
        let status = self.rec.failure.clone().unwrap_or_else(|| "completed".into());
        self.channels.log_run(&json!({
            "run": self.run,
            "stream": self.streams,
            "scenario": self.scenario.name(),
            "samples": self.rec.samples,
            "changed": self.changed,
            "status": status,
        }));
    }

    /// Logs every message the clock has reached (at most [`BURST`]); returns whether it
    /// stopped at the burst limit.
    fn emit(&mut self, now: Instant) -> bool {
        let (reached, seek) = {
            let mut c = self.clock();
            (c.now_ns(now), c.take_seek())
        };
        if let Some(t) = seek {
            self.cursor = self.rec.first_at(t);
            self.ended_told = false;
        }
        let mut n = 0;
        while self.cursor < self.rec.len() && n < BURST {
            let m = self.rec.message(self.cursor);
            if m.log_time > reached {
                break;
            }
            self.channels.log(m.channel, m.data, m.log_time);
            self.cursor += 1;
            n += 1;
        }
        let playing = self.clock().playing();
        if playing && now.duration_since(self.last_time) >= TIME_TICK {
            self.handle.broadcast_time(reached.min(self.rec.end_ns));
            self.last_time = now;
        }
        if self.cursor >= self.rec.len() && !self.ended_told {
            self.ended_told = true;
            let state: PlaybackState = {
                let mut c = self.clock();
                c.ended(now);
                c.state(now)
            };
            self.handle.broadcast_time(self.rec.end_ns);
            self.handle.broadcast_playback_state(state);
        }
        n == BURST
    }

    fn handle_command(&mut self, cmd: Command, report: &mut dyn Report) {
        match cmd {
            Command::Subscribed => self.restart_at = Some(Instant::now() + self.opts.settle),
            Command::Playback => {}
            Command::Set { client, params, responder } => {
                let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
                match self.rerun(&params) {
                    Ok(()) => {
                        let values = params::parameters(&self.scenario, &names);
                        self.handle.publish_parameter_values(values.clone());
                        responder.respond(values);
                        report.line(&run_line(self.run, &self.scenario, &self.rec, &self.changed));
                        self.restart_at = Some(Instant::now() + self.opts.settle);
                    }
                    Err(msg) => {
                        client.send_error(msg.clone());
                        // The values stay as they were: tell the client so.
                        responder.respond(params::parameters(&self.scenario, &names));
                        report.line(&format!("refused: {}", msg.lines().map(str::trim).collect::<Vec<_>>().join(" ")));
                    }
                }
            }
        }
    }

    /// Checks the change, records the new run and makes it current.
    fn rerun(&mut self, params: &[Parameter]) -> Result<(), String> {
        let scenario = params::apply(&self.scenario, params)?;
        let rec = record(&scenario, self.attachment, self.opts.encoding, &self.control).map_err(|e| e.to_string())?;
        self.channels.select(&rec).map_err(|e| e.to_string())?;
        self.changed = params::leaves(scenario.resolved())
            .into_iter()
            .filter(|l| params.iter().any(|p| p.name == l.path))
            .map(|l| (l.path, Value::Number(l.value)))
            .collect();
        *self.shared.scenario.lock().unwrap_or_else(PoisonError::into_inner) = scenario.clone();
        self.scenario = scenario;
        self.run += 1;
        self.streams = 0;
        self.cursor = rec.len();
        self.clock().set_end(rec.end_ns);
        self.rec = rec;
        Ok(())
    }
}

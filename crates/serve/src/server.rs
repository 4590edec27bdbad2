//! The server: starts the SDK's WebSocket server on a recorded run and streams it.
//!
//! One plain thread (the caller's) is the engine: it answers parameter changes, starts
//! and stops the threads that simulate runs, and streams messages paced by the
//! [`Clock`]; the SDK runs its sockets on its own tokio runtime and hands the engine
//! commands ([`crate::handlers`]).
//!
//! * **Each run once per client.** A client's subscriptions start a countdown of
//!   [`Options::settle`] (a later one of the same client starts it again, so that every
//!   panel of a layout has subscribed); then the current run streams from its start to
//!   that client, and to every other client waiting then, on its own sink: clients that
//!   already have the run get nothing again. One stream runs at a time (the protocol's
//!   time message is one for all clients); clients that subscribe while it runs wait for
//!   its end and then get the whole run.
//! * **Time.** Before a stream the time goes back to 0 (the apps count that as a seek and
//!   drop what they show), and every message is preceded by the time of its sample, so an
//!   app that stamps messages with the server's time (Lichtblick) stamps each with its
//!   simulation time. The stream is paced at `--speed` and at most
//!   [`Options::live_rate`] messages a second, a rate the app keeps up with.
//! * **Latest change wins.** A valid parameter change is answered at once with the
//!   values now in force, drops the run held (one run in memory), cancels a run still
//!   being simulated (announced on `/serve/run`), and simulates the new one on a thread
//!   of its own, so the engine keeps answering. A run stops at the wall limit
//!   ([`Options::max_run_seconds`]) or the byte limit ([`Options::max_run_bytes`]) with a
//!   status naming it. An invalid change is answered with the values in force and the
//!   checker's problem as an error status.
//! * **Clients.** At most [`Options::max_clients`] get data; each client's queue holds
//!   at most a backlog of messages chosen so that full queues of all of them take about
//!   [`Options::max_queue_bytes`]; a client whose control queue overflows (it reads
//!   nothing) is disconnected by the SDK with a status.

use crate::channels::Channels;
use crate::error::ServeError;
use crate::handlers::{Command, Listener, Params, Shared};
use crate::params::{self, Caps};
use crate::recording::{Budget, Recording};
use crate::stream::Clock;
use foxglove::websocket::{Capability, Client, ClientId, PlaybackState, Status};
use foxglove::{Context, FoxgloveError, SinkId, WebSocketServerHandle};
use sedof_core::integrate::Control;
use sedof_core::scenario::Scenario;
use sedof_output::mcap::{Encoding, ScenarioFile};
use serde_json::{json, Map, Value};
use std::collections::{BTreeSet, HashMap};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// How often the engine looks at the cancel flag and the limits.
const TICK: Duration = Duration::from_millis(20);

/// Between the time reset that opens a stream and its first message: the reset goes on
/// the SDK's control queue, the messages on its data queue, and an app that got a
/// message of the new run before the reset would drop it with the old run.
const GAP: Duration = Duration::from_millis(150);

/// The most messages one look at the clock logs (at `--speed 0` and no rate limit).
const BURST: usize = 4096;

/// Fewest and most messages of a client's queue.
const BACKLOG_RANGE: (usize, usize) = (1024, 1 << 17);

/// How the server runs. [`Options::default`] has the documented defaults of `sedof serve`.
#[derive(Debug, Clone)]
pub struct Options {
    /// Address to bind (`127.0.0.1`: this machine only).
    pub host: String,
    /// Port (0: any free port; the bound one is handed to `on_listen`).
    pub port: u16,
    /// Simulation seconds per wall second (0: as fast as the live rate allows).
    pub speed: f64,
    /// Message encoding of the run's channels.
    pub encoding: Encoding,
    /// Wait after a client's last subscription before streaming to it.
    pub settle: Duration,
    /// Messages a second a stream sends at most (0: no limit).
    pub live_rate: f64,
    /// Samples a simulated second the sampled channels carry at most (0: every sample).
    pub display_rate: f64,
    /// Wall-clock seconds one run may take to simulate.
    pub max_run_seconds: f64,
    /// Bytes one recorded run may take, every channel counted.
    pub max_run_bytes: u64,
    /// Clients that get data at once.
    pub max_clients: usize,
    /// Bytes the send queues of all clients may hold together (sets each queue's length).
    pub max_queue_bytes: u64,
    /// The most `solver.max_steps` a client may set.
    pub max_steps: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            host: "127.0.0.1".into(),
            port: 8765,
            speed: 1.0,
            encoding: Encoding::Protobuf,
            settle: Duration::from_millis(300),
            live_rate: 8000.0,
            display_rate: 0.0,
            max_run_seconds: 10.0,
            max_run_bytes: 256_000_000,
            max_clients: 16,
            max_queue_bytes: 256_000_000,
            max_steps: 2_000_000,
        }
    }
}

impl Options {
    fn caps(&self) -> Caps {
        Caps { max_steps: self.max_steps, max_wall_s: self.max_run_seconds }
    }

    fn budget(&self, scenario: &Scenario) -> Budget {
        let rate = scenario.output().rate;
        let display_stride = if self.display_rate > 0.0 && rate > self.display_rate {
            (rate / self.display_rate).ceil() as u64
        } else {
            1
        };
        Budget { max_bytes: self.max_run_bytes, display_stride }
    }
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

/// A run being simulated on its own thread.
struct Job {
    run: u64,
    cancel: Arc<AtomicBool>,
    started: Instant,
    /// Why the engine stopped it (a limit), when it did.
    stopped: Option<String>,
}

/// A client, as far as the engine knows it.
struct Peer {
    client: Client,
    subs: BTreeSet<String>,
    last_sub: Instant,
    /// Waits for the current run from its start.
    pending: bool,
    /// Over `--max-clients`: gets no data.
    refused: bool,
}

/// The one stream in progress.
struct Stream {
    /// Who gets it: the client's sink and, by channel index, whether it subscribed.
    members: Vec<(ClientId, SinkId, Vec<bool>)>,
    cursor: usize,
    /// When its first message may go (after the time reset).
    begin: Instant,
    started: bool,
    /// The last time told to clients.
    last_time: Option<u64>,
    /// Messages it may still send now (token bucket of the live rate).
    tokens: f64,
    last_fill: Instant,
}

struct Engine<'a> {
    /// The scenario in force (of the run held or being simulated).
    scenario: Scenario,
    rec: Option<Recording>,
    run: u64,
    /// Streams of the current run so far.
    streams: u64,
    /// Whether any stream was started (the first needs no new session).
    any_stream: bool,
    changed: Map<String, Value>,
    job: Option<Job>,
    peers: HashMap<ClientId, Peer>,
    stream: Option<Stream>,
    channels: Channels,
    handle: WebSocketServerHandle,
    shared: Shared,
    opts: &'a Options,
    attachment: Option<Arc<Attachment>>,
}

/// Starts simulating `scenario` on a thread of its own; the result comes as
/// [`Command::Recorded`].
fn spawn_job(
    run: u64,
    scenario: Scenario,
    attachment: Option<Arc<Attachment>>,
    opts: &Options,
    tx: Sender<Command>,
) -> Job {
    let cancel = Arc::new(AtomicBool::new(false));
    let control = Control { cancel: Some(cancel.clone()) };
    let (encoding, budget) = (opts.encoding, opts.budget(&scenario));
    std::thread::spawn(move || {
        let file = attachment.as_deref().map(|a| ScenarioFile { name: &a.name, bytes: &a.bytes });
        let result = Recording::record(&scenario, file, encoding, &control, budget);
        let _ = tx.send(Command::Recorded { run, result });
    });
    Job { run, cancel, started: Instant::now(), stopped: None }
}

/// The wall limit as the status says it.
fn wall_limit(opts: &Options) -> String {
    format!("stopped at the --max-run-seconds limit of {} s", sedof_output::shortest(opts.max_run_seconds))
}

/// Serves `scenario` until `cancel` is set.
pub fn serve(
    scenario: Scenario,
    attachment: Option<&Attachment>,
    opts: &Options,
    cancel: Arc<AtomicBool>,
    report: &mut dyn Report,
) -> Result<(), ServeError> {
    let attachment = attachment.map(|a| Arc::new(a.clone()));
    let (tx, rx) = mpsc::channel();
    // The first run, bounded like every other: its channels are the server's.
    let mut job = spawn_job(1, scenario.clone(), attachment.clone(), opts, tx.clone());
    let rec = loop {
        if cancel.load(Ordering::SeqCst) {
            // Ctrl-C: end now; the run's thread stops at its next step, and what it
            // recorded (its file may still be finishing) is of no use any more.
            job.cancel.store(true, Ordering::SeqCst);
            return Ok(());
        }
        if job.stopped.is_none() && job.started.elapsed().as_secs_f64() > opts.max_run_seconds {
            job.stopped = Some(wall_limit(opts));
            job.cancel.store(true, Ordering::SeqCst);
        }
        match rx.recv_timeout(TICK) {
            Ok(Command::Recorded { result, .. }) => {
                let mut rec = result?;
                if job.stopped.is_some() {
                    rec.failure = job.stopped.take();
                }
                break rec;
            }
            Ok(_) | Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => unreachable!("the engine holds a sender"),
        }
    };
    report.line(&run_line(1, &scenario, &rec, &Map::new()));
    if cancel.load(Ordering::SeqCst) {
        return Ok(());
    }
    let now = Instant::now();
    let shared = Shared {
        tx,
        clock: Arc::new(Mutex::new(Clock::new(opts.speed, now))),
        scenario: Arc::new(Mutex::new(scenario.clone())),
        playback_seen: Arc::new(AtomicBool::new(false)),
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
        .message_backlog_size(backlog(opts, &rec))
        .listener(Arc::new(Listener(shared.clone())))
        .parameter_handler(Arc::new(Params(shared.clone())))
        .start_blocking()
        .map_err(|e| match e {
            FoxgloveError::Bind(io) if io.kind() == std::io::ErrorKind::AddrInUse => {
                ServeError::InUse { addr: SocketAddr::new(host_ip(&opts.host), opts.port).to_string() }
            }
            other => ServeError::Foxglove(other),
        })?;
    report.listening(SocketAddr::new(host_ip(&opts.host), handle.port()));
    let mut e = Engine {
        scenario,
        rec: Some(rec),
        run: 1,
        streams: 0,
        any_stream: false,
        changed: Map::new(),
        job: None,
        peers: HashMap::new(),
        stream: None,
        channels,
        handle,
        shared,
        opts,
        attachment,
    };
    e.run_loop(&rx, &cancel, report);
    if let Some(j) = &e.job {
        j.cancel.store(true, Ordering::SeqCst);
    }
    // Closes every connection; a client that reads nothing cannot hold the end up.
    drop(e.handle.stop());
    Ok(())
}

fn host_ip(host: &str) -> std::net::IpAddr {
    host.parse().unwrap_or(std::net::IpAddr::from([127, 0, 0, 1]))
}

/// Messages a client's queue holds: full queues of `max_clients` clients, at the first
/// run's mean message size, take about `max_queue_bytes`.
fn backlog(opts: &Options, rec: &Recording) -> usize {
    let mean = (rec.bytes() / rec.len().max(1)).max(64) as u64;
    let n = opts.max_queue_bytes / opts.max_clients.max(1) as u64 / mean;
    (n as usize).clamp(BACKLOG_RANGE.0, BACKLOG_RANGE.1)
}

/// `run 2: muscle.f_ae_max=40 (351 samples, completed, 0.02 s)`.
fn run_line(run: u64, scenario: &Scenario, rec: &Recording, changed: &Map<String, Value>) -> String {
    let status = rec.failure.as_deref().unwrap_or("completed");
    format!("run {run}: {} ({} samples, {status}, {:.2} s)", what(scenario, changed), rec.samples, rec.wall_s)
}

fn what(scenario: &Scenario, changed: &Map<String, Value>) -> String {
    if changed.is_empty() {
        scenario.name().to_string()
    } else {
        changed.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ")
    }
}

impl Engine<'_> {
    fn clock(&self) -> std::sync::MutexGuard<'_, Clock> {
        self.shared.clock.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn run_loop(&mut self, rx: &Receiver<Command>, cancel: &AtomicBool, report: &mut dyn Report) {
        while !cancel.load(Ordering::SeqCst) {
            let now = Instant::now();
            self.watch_job(now);
            if self.stream.is_none() {
                self.start_stream(now);
            }
            let busy = self.emit(now);
            let mut wait = if busy { Duration::ZERO } else { TICK };
            if let Some(s) = &self.stream {
                if !s.started {
                    wait = wait.min(s.begin.saturating_duration_since(now));
                } else if let Some(rec) = &self.rec {
                    if s.cursor < rec.len() {
                        let next = rec.message(s.cursor).log_time;
                        if let Some(d) = self.clock().until(next, now) {
                            wait = wait.min(d);
                        }
                        if self.opts.live_rate > 0.0 && s.tokens < 1.0 {
                            wait = wait.max(Duration::from_secs_f64((1.0 - s.tokens) / self.opts.live_rate));
                        }
                    }
                }
            }
            match rx.recv_timeout(wait.min(TICK)) {
                Ok(cmd) => self.handle_command(cmd, report),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }
    }

    /// Stops a run in progress at the wall limit.
    fn watch_job(&mut self, now: Instant) {
        let limit = self.opts.max_run_seconds;
        if let Some(j) = &mut self.job {
            if j.stopped.is_none() && now.duration_since(j.started).as_secs_f64() > limit {
                j.stopped = Some(wall_limit(self.opts));
                j.cancel.store(true, Ordering::SeqCst);
            }
        }
    }

    /// Starts a stream of the current run to the clients waiting for it whose
    /// subscriptions have settled.
    fn start_stream(&mut self, now: Instant) {
        let Some(rec) = &self.rec else { return };
        let settle = self.opts.settle;
        let mut members = Vec::new();
        for (id, p) in &mut self.peers {
            if p.pending && !p.refused && !p.subs.is_empty() && now >= p.last_sub + settle {
                p.pending = false;
                let mask = rec.channels().iter().map(|c| p.subs.contains(&c.topic)).collect();
                let Some(sink) = p.client.sink_id() else { continue };
                members.push((*id, sink, mask));
            }
        }
        if members.is_empty() {
            return;
        }
        self.streams += 1;
        // A new session (a server info with a new session id) makes the apps drop what
        // they show of an earlier stream: Lichtblick 1.28 keeps its live plots across a
        // time that goes back, but starts afresh on a new session. Then the time starts
        // at 0.
        if self.any_stream {
            self.handle.clear_session(None);
        }
        self.any_stream = true;
        self.handle.broadcast_time(0);
        self.stream = Some(Stream {
            members,
            cursor: 0,
            begin: now + GAP,
            started: false,
            last_time: Some(0),
            tokens: 0.0,
            last_fill: now + GAP,
        });
    }

    /// The `/serve/run` message of the current run.
    fn run_message(&self) -> Value {
        let (samples, status) = match &self.rec {
            Some(r) => (r.samples, r.failure.clone().unwrap_or_else(|| "completed".into())),
            None => (0, "recording".into()),
        };
        json!({
            "run": self.run,
            "stream": self.streams,
            "scenario": self.scenario.name(),
            "samples": samples,
            "changed": self.changed,
            "status": status,
        })
    }

    /// Logs what the stream may send now; returns whether it has more to send at once.
    fn emit(&mut self, now: Instant) -> bool {
        let head = match &self.stream {
            Some(s) if !s.started && now >= s.begin => Some(self.run_message()),
            _ => None,
        };
        let (Some(rec), Some(s)) = (&self.rec, &mut self.stream) else { return false };
        if !s.started {
            let Some(head) = head else { return false };
            s.started = true;
            s.last_fill = now;
            self.shared.clock.lock().unwrap_or_else(PoisonError::into_inner).restart(rec.end_ns, now);
            for (_, sink, _) in &s.members {
                self.channels.log_run(&head, 0, Some(*sink));
            }
        }
        let rate = self.opts.live_rate;
        if rate > 0.0 {
            // At most 5 ms of messages at once: small bursts keep each time message next to
            // its messages on the way out (the SDK sends its two queues in no fixed order).
            s.tokens = (s.tokens + now.duration_since(s.last_fill).as_secs_f64() * rate).min(rate * 0.005 + 1.0);
            s.last_fill = now;
        }
        let (reached, seek) = {
            let mut c = self.shared.clock.lock().unwrap_or_else(PoisonError::into_inner);
            (c.now_ns(now), c.take_seek())
        };
        if let Some(t) = seek {
            s.cursor = rec.first_at(t);
            s.last_time = None;
        }
        let mut n = 0;
        while s.cursor < rec.len() && n < BURST && (rate <= 0.0 || s.tokens >= 1.0) {
            let m = rec.message(s.cursor);
            if m.log_time > reached {
                break;
            }
            if s.last_time != Some(m.log_time) {
                // Apps that stamp messages with the server's time stamp this one right.
                self.handle.broadcast_time(m.log_time);
                s.last_time = Some(m.log_time);
            }
            for (_, sink, mask) in &s.members {
                if mask[m.channel] {
                    self.channels.log(m.channel, m.data, m.log_time, Some(*sink));
                }
            }
            s.cursor += 1;
            s.tokens -= 1.0;
            n += 1;
        }
        if s.cursor >= rec.len() {
            if self.shared.playback_seen.load(Ordering::SeqCst) {
                let state: PlaybackState = {
                    let mut c = self.shared.clock.lock().unwrap_or_else(PoisonError::into_inner);
                    c.ended(now);
                    c.state(now)
                };
                self.handle.broadcast_playback_state(state);
            } else {
                self.shared.clock.lock().unwrap_or_else(PoisonError::into_inner).ended(now);
            }
            self.stream = None;
            return false;
        }
        n == BURST
    }

    fn handle_command(&mut self, cmd: Command, report: &mut dyn Report) {
        let now = Instant::now();
        match cmd {
            Command::Subscribed { client, topic } => self.subscribed(client, topic, now),
            Command::Unsubscribed { client, topic } => {
                let id = client.id();
                if let Some(p) = self.peers.get_mut(&id) {
                    p.subs.remove(&topic);
                    if p.subs.is_empty() {
                        self.peers.remove(&id);
                    }
                }
                if let (Some(s), Some(k)) = (&mut self.stream, self.channels.index(&topic)) {
                    for (m, _, mask) in &mut s.members {
                        if *m == id && k < mask.len() {
                            mask[k] = false;
                        }
                    }
                    // Nobody left to stream to: the next stream need not wait for this one.
                    if s.members.iter().all(|(_, _, mask)| !mask.contains(&true)) {
                        self.stream = None;
                    }
                }
            }
            Command::Playback => {
                // Play after the end, or a seek after it: the run again, to every client.
                let playing = self.clock().playing();
                if self.stream.is_none() && playing && self.rec.is_some() {
                    for p in self.peers.values_mut() {
                        p.pending = !p.refused;
                        p.last_sub = now - self.opts.settle;
                    }
                    self.start_stream(now);
                }
            }
            Command::Set { client, params, responder } => {
                let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
                let checked = params::apply(&self.scenario, &params, self.opts.caps()).and_then(|sc| {
                    Recording::check(&sc, self.opts.encoding, self.opts.budget(&sc)).map_err(|e| e.to_string())?;
                    Ok(sc)
                });
                match checked {
                    Ok(scenario) => {
                        self.accept(scenario, &params, report);
                        let values = params::parameters(&self.scenario, &names);
                        self.handle.publish_parameter_values(values.clone());
                        responder.respond(values);
                    }
                    Err(msg) => {
                        client.send_error(msg.clone());
                        // The values stay as they were: tell the client so.
                        responder.respond(params::parameters(&self.scenario, &names));
                        report.line(&format!("refused: {msg}"));
                    }
                }
            }
            Command::Recorded { run, result } => self.recorded(run, result, report),
        }
    }

    fn subscribed(&mut self, client: Client, topic: String, now: Instant) {
        let id = client.id();
        let active = self.peers.values().filter(|p| !p.refused).count();
        let max = self.opts.max_clients;
        let p = self.peers.entry(id).or_insert_with(|| {
            let refused = active >= max;
            if refused {
                client.send_status(Status::error(format!(
                    "sedof serve sends data to at most {max} clients at once (--max-clients): this connection gets none; close another one and reconnect"
                )));
            }
            Peer { client: client.clone(), subs: BTreeSet::new(), last_sub: now, pending: false, refused }
        });
        if p.refused {
            return;
        }
        p.subs.insert(topic);
        p.last_sub = now;
        p.pending = true;
        // A member of the stream in progress that adds a channel gets the whole run
        // again after it (the time reset then clears what it shows).
    }

    /// Makes `scenario` the one in force: the run held is dropped, a run in progress
    /// cancelled, and the new one simulated.
    fn accept(&mut self, scenario: Scenario, params: &[foxglove::websocket::Parameter], report: &mut dyn Report) {
        if let Some(j) = self.job.take() {
            j.cancel.store(true, Ordering::SeqCst);
            let msg = json!({
                "run": j.run,
                "stream": 0,
                "scenario": self.scenario.name(),
                "samples": 0,
                "changed": self.changed,
                "status": format!("cancelled: replaced by run {} before it was streamed", j.run + 1),
            });
            self.channels.log_run(&msg, 0, None);
            report.line(&format!(
                "run {}: {} (cancelled, replaced by run {})",
                j.run,
                what(&self.scenario, &self.changed),
                j.run + 1
            ));
        }
        // One run in memory: the previous one goes before the next is recorded.
        self.stream = None;
        self.rec = None;
        self.changed = params::leaves(scenario.resolved())
            .into_iter()
            .filter(|l| params.iter().any(|p| p.name == l.path))
            .map(|l| (l.path, Value::Number(l.value)))
            .collect();
        *self.shared.scenario.lock().unwrap_or_else(PoisonError::into_inner) = scenario.clone();
        self.scenario = scenario;
        self.run += 1;
        self.streams = 0;
        for p in self.peers.values_mut() {
            p.pending = !p.refused && !p.subs.is_empty();
        }
        self.job = Some(spawn_job(
            self.run,
            self.scenario.clone(),
            self.attachment.clone(),
            self.opts,
            self.shared.tx.clone(),
        ));
    }

    fn recorded(&mut self, run: u64, result: Result<Recording, ServeError>, report: &mut dyn Report) {
        if run != self.run {
            // A cancelled run: its thread ended; what it recorded goes.
            return;
        }
        let stopped = self.job.take().and_then(|j| j.stopped);
        match result {
            Ok(mut rec) => {
                if stopped.is_some() {
                    rec.failure = stopped;
                }
                if let Err(e) = self.channels.select(&rec) {
                    report.line(&format!("run {run}: {e}"));
                    return;
                }
                self.clock().set_end(rec.end_ns);
                report.line(&run_line(run, &self.scenario, &rec, &self.changed));
                if let Some(f) = &rec.failure {
                    self.handle.publish_status(Status::warning(format!("run {run} stopped early: {f}")));
                }
                self.rec = Some(rec);
            }
            Err(e) => {
                let msg = format!("run {run} has no samples: {e}");
                self.handle.publish_status(Status::error(msg.clone()));
                report.line(&msg);
            }
        }
    }
}

//! A server on an ephemeral port in a thread of the test, and a WebSocket client that
//! speaks `foxglove.sdk.v1` to it.

#![allow(dead_code)]

use futures_util::{SinkExt, StreamExt};
use sedof_core::scenario::Scenario;
use sedof_output::mcap::Encoding;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

/// The quick-release scenario, shortened.
pub fn scenario(duration: f64) -> Scenario {
    Scenario::from_json(include_str!("../../../../scenarios/quick-release.json"))
        .unwrap()
        .with("duration", duration)
        .unwrap()
}

/// The quick-release scenario cut to 0.05 s (501 samples), released at 0.02 s.
pub fn short() -> Scenario {
    Scenario::from_json(include_str!("../../../../scenarios/quick-release.json"))
        .unwrap()
        .with_sets(&["protocol.release=0.02", "duration=0.05"])
        .unwrap()
}

/// A server running in a thread; dropped: stopped.
pub struct Server {
    pub addr: SocketAddr,
    cancel: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<(), sedof_serve::ServeError>>>,
    pub lines: Arc<Mutex<Vec<String>>>,
}

struct Collect(mpsc::Sender<SocketAddr>, Arc<Mutex<Vec<String>>>);

impl sedof_serve::Report for Collect {
    fn listening(&mut self, addr: SocketAddr) {
        self.0.send(addr).unwrap();
    }
    fn line(&mut self, line: &str) {
        self.1.lock().unwrap().push(line.to_string());
    }
}

impl Server {
    /// A server at `speed` without a rate limit (`--live-rate 0`), other options at their defaults.
    pub fn start(sc: Scenario, speed: f64, encoding: Encoding) -> Self {
        Self::with(
            sc,
            sedof_serve::Options { port: 0, speed, encoding, live_rate: 0.0, ..sedof_serve::Options::default() },
        )
    }

    /// A server with `opts`.
    pub fn with(sc: Scenario, opts: sedof_serve::Options) -> Self {
        let cancel = Arc::new(AtomicBool::new(false));
        let lines = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = mpsc::channel();
        let (c, l) = (cancel.clone(), lines.clone());
        let thread = std::thread::spawn(move || sedof_serve::serve(sc, None, &opts, c, &mut Collect(tx, l)));
        let addr = rx.recv_timeout(Duration::from_secs(60)).expect("the server reports its address");
        Server { addr, cancel, thread: Some(thread), lines }
    }

    /// Whether the engine thread still runs.
    pub fn alive(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Stops the server; its result.
    pub fn stop(mut self) -> Result<(), sedof_serve::ServeError> {
        self.cancel.store(true, Ordering::SeqCst);
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// What the server sent.
#[derive(Debug, Clone)]
pub enum Got {
    Json(Value),
    /// Message data: subscription id, log time, payload.
    Data(u32, u64, Vec<u8>),
    Time(u64),
    /// Playback state: status, current time, did_seek, request id.
    Playback(u8, u64, bool, String),
    Other(Vec<u8>),
}

pub struct Client {
    ws: WebSocketStream<MaybeTlsStream<TcpStream>>,
    /// Channel id by topic, and the advertisement of each.
    pub channels: BTreeMap<String, Value>,
    pub server_info: Value,
    next_sub: u32,
    /// Topic by subscription id.
    pub subs: BTreeMap<u32, String>,
}

impl Client {
    pub async fn connect(addr: SocketAddr) -> Client {
        let mut req = format!("ws://{addr}").into_client_request().unwrap();
        req.headers_mut().insert("sec-websocket-protocol", "foxglove.sdk.v1".parse().unwrap());
        let (ws, resp) = tokio_tungstenite::connect_async(req).await.unwrap();
        assert_eq!(resp.headers()["sec-websocket-protocol"], "foxglove.sdk.v1");
        let mut c =
            Client { ws, channels: BTreeMap::new(), server_info: Value::Null, next_sub: 1, subs: BTreeMap::new() };
        // serverInfo first, then the advertisements.
        loop {
            match c.recv().await {
                Got::Json(v) if v["op"] == "serverInfo" => c.server_info = v,
                Got::Json(v) if v["op"] == "advertise" => {
                    for ch in v["channels"].as_array().unwrap() {
                        c.channels.insert(ch["topic"].as_str().unwrap().to_string(), ch.clone());
                    }
                    // Every channel of a run file, and the server's `/serve/run`.
                    if c.channels.len() > sedof_output::mcap::TOPICS.len() {
                        break;
                    }
                }
                _ => {}
            }
        }
        c
    }

    /// The next message (panics after 30 s of silence).
    pub async fn recv(&mut self) -> Got {
        loop {
            let m = tokio::time::timeout(Duration::from_secs(30), self.ws.next())
                .await
                .expect("the server went silent")
                .expect("the connection ended")
                .unwrap();
            match m {
                Message::Text(t) => return Got::Json(serde_json::from_str(&t).unwrap()),
                Message::Binary(b) => return decode_binary(&b),
                _ => {}
            }
        }
    }

    /// The next message, or `None` after `quiet` of silence.
    pub async fn recv_within(&mut self, quiet: Duration) -> Option<Got> {
        loop {
            let m = match tokio::time::timeout(quiet, self.ws.next()).await {
                Err(_) => return None,
                Ok(m) => m.expect("the connection ended").unwrap(),
            };
            match m {
                Message::Text(t) => return Some(Got::Json(serde_json::from_str(&t).unwrap())),
                Message::Binary(b) => return Some(decode_binary(&b)),
                _ => {}
            }
        }
    }

    /// Every message until `quiet` of silence.
    pub async fn drain(&mut self, quiet: Duration) -> Vec<Got> {
        let mut out = Vec::new();
        while let Some(g) = self.recv_within(quiet).await {
            out.push(g);
        }
        out
    }

    /// Data messages of `got` by topic, with log times.
    pub fn by_topic(&self, got: &[Got]) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
        let mut out: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
        for g in got {
            if let Got::Data(sub, t, d) = g {
                out.entry(self.subs[sub].clone()).or_default().push((*t, d.clone()));
            }
        }
        out
    }

    pub async fn send(&mut self, v: Value) {
        self.ws.send(Message::Text(v.to_string().into())).await.unwrap();
    }

    /// Subscribes to `topics`.
    pub async fn subscribe(&mut self, topics: &[&str]) {
        let mut subs = Vec::new();
        for t in topics {
            let id = self.next_sub;
            self.next_sub += 1;
            self.subs.insert(id, t.to_string());
            subs.push(json!({"id": id, "channelId": self.channels[*t]["id"]}));
        }
        self.send(json!({"op": "subscribe", "subscriptions": subs})).await;
    }

    /// Sends a playback control request.
    pub async fn playback(&mut self, play: bool, speed: f32, seek: Option<u64>, id: &str) {
        let mut b = vec![3u8, if play { 0 } else { 1 }];
        b.extend_from_slice(&speed.to_le_bytes());
        b.push(u8::from(seek.is_some()));
        b.extend_from_slice(&seek.unwrap_or(0).to_le_bytes());
        b.extend_from_slice(&(id.len() as u32).to_le_bytes());
        b.extend_from_slice(id.as_bytes());
        self.ws.send(Message::Binary(b.into())).await.unwrap();
    }

    /// Messages of one streamed run: from its `/serve/run` message until every topic in
    /// `topics` has `counts` messages; by topic, with log times.
    pub async fn one_run(
        &mut self,
        counts: &BTreeMap<String, usize>,
    ) -> (Value, BTreeMap<String, Vec<(u64, Vec<u8>)>>) {
        let mut head = Value::Null;
        let mut got: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
        loop {
            if let Got::Data(sub, t, data) = self.recv().await {
                let topic = self.subs[&sub].clone();
                if topic == "/serve/run" {
                    head = serde_json::from_slice(&data).unwrap();
                    got.clear();
                    continue;
                }
                if head.is_null() {
                    continue;
                }
                got.entry(topic).or_default().push((t, data));
                if counts.iter().all(|(k, n)| got.get(k).map_or(0, Vec::len) >= *n) {
                    return (head, got);
                }
            }
        }
    }

    pub async fn close(mut self) {
        let _ = self.ws.close(None).await;
    }
}

fn decode_binary(b: &[u8]) -> Got {
    let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
    let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap());
    match b[0] {
        1 => Got::Data(u32_at(1), u64_at(5), b[13..].to_vec()),
        2 => Got::Time(u64_at(1)),
        5 => {
            let n = u32_at(15) as usize;
            Got::Playback(b[1], u64_at(2), b[14] != 0, String::from_utf8(b[19..19 + n].to_vec()).unwrap())
        }
        _ => Got::Other(b.to_vec()),
    }
}

/// The messages of an MCAP file by topic, with log times (in file order).
pub fn file_messages(buf: &[u8]) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let mut out: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(buf).unwrap() {
        let m = m.unwrap();
        out.entry(m.channel.topic.clone()).or_default().push((m.log_time, m.data.to_vec()));
    }
    out
}

/// The MCAP file `sedof run` writes for `sc` (same sink, same default options).
pub fn run_file(sc: &Scenario, encoding: Encoding) -> Vec<u8> {
    let p = sedof_core::problem::Problem::new(sc).unwrap();
    let opts = sedof_output::mcap::McapOptions { encoding, ..Default::default() };
    let mut sink = sedof_output::mcap::McapSink::new(Vec::new(), None, &opts).unwrap();
    let r = sedof_core::integrate::run(&p, &mut sink, &Default::default());
    assert!(r.outcome.is_ok());
    sink.into_kept().unwrap()
}

/// The CSV of `sedof run --csv` for `sc`: header names and rows of numbers.
pub fn run_csv(sc: &Scenario) -> (Vec<String>, Vec<Vec<f64>>) {
    let p = sedof_core::problem::Problem::new(sc).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.csv");
    let mut sink = sedof_output::csv::CsvSink::create(&path).unwrap();
    let r = sedof_core::integrate::run(&p, &mut sink, &Default::default());
    assert!(r.outcome.is_ok());
    drop(sink);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let names = lines.next().unwrap().split(',').map(|h| h.split(' ').next().unwrap().to_string()).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect()).collect();
    (names, rows)
}

/// The number `name` of each message of `topic`, decoded through the advertised
/// channel (schema and encoding as the client got them) with the file reader's decoder.
pub fn column_of(c: &Client, got: &BTreeMap<String, Vec<(u64, Vec<u8>)>>, topic: &str, name: &str) -> Vec<f64> {
    use base64::Engine as _;
    let adv = &c.channels[topic];
    let encoding = adv["encoding"].as_str().unwrap();
    let text = adv["schema"].as_str().unwrap();
    // Protobuf schemas come base64-encoded, JSON Schemas as text.
    let schema = if encoding == "protobuf" {
        base64::engine::general_purpose::STANDARD.decode(text).unwrap()
    } else {
        text.as_bytes().to_vec()
    };
    let schema_name = adv["schemaName"].as_str().unwrap();
    got[topic]
        .iter()
        .map(|(_, d)| {
            let m = sedof_output::read::decode_message(encoding, schema_name, &schema, d).unwrap();
            m[name].as_f64().unwrap()
        })
        .collect()
}

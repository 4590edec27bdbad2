//! Each run once per client, answers an app can show, and runs bounded in time (issue 36):
//! protocol-level tests with a WebSocket client against a server on an ephemeral port.

mod common;

use common::{file_messages, run_file, short, Client, Got, Server};
use sedof_output::mcap::Encoding;
use serde_json::{json, Value};
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

fn all() -> Vec<&'static str> {
    sedof_output::mcap::TOPICS.iter().copied().chain(["/serve/run"]).collect()
}

/// Quiet this long: the stream is over.
const QUIET: Duration = Duration::from_millis(1200);

/// `got` holds one run, every message of the file exactly once and in order, one
/// `/serve/run` of run `run`, and a time message for every sample time, from 0 on.
fn exactly_once(c: &Client, got: &[Got], file: &BTreeMap<String, Vec<(u64, Vec<u8>)>>, run: u64) {
    let by_topic = c.by_topic(got);
    for (topic, msgs) in file {
        let have = by_topic.get(topic).map_or(0, Vec::len);
        assert_eq!(have, msgs.len(), "{topic}: {have} messages of {}", msgs.len());
        assert_eq!(&by_topic[topic], msgs, "{topic}: the file's bytes and log times");
    }
    let heads = &by_topic["/serve/run"];
    assert_eq!(heads.len(), 1, "one /serve/run per run");
    let head: Value = serde_json::from_slice(&heads[0].1).unwrap();
    assert_eq!(head["run"], run);
    let times: Vec<u64> = got.iter().filter_map(|g| if let Got::Time(t) = g { Some(*t) } else { None }).collect();
    assert_eq!(times.first(), Some(&0), "the stream opens with the time at 0");
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "time only moves forward within a stream");
    let told: BTreeSet<u64> = times.iter().copied().collect();
    let sample_times: BTreeSet<u64> = file.values().flatten().map(|m| m.0).collect();
    assert!(sample_times.is_subset(&told), "every sample time is told before its messages");
}

fn data_count(got: &[Got]) -> usize {
    got.iter().filter(|g| matches!(g, Got::Data(..))).count()
}

#[tokio::test(flavor = "current_thread")]
async fn two_clients_subscribing_at_different_times_each_receive_every_run_exactly_once() {
    let sc = short();
    let file = file_messages(&run_file(&sc, Encoding::Protobuf));
    let server = Server::start(sc.clone(), 0.0, Encoding::Protobuf);
    let mut a = Client::connect(server.addr).await;
    a.subscribe(&all()).await;
    let got = a.drain(QUIET).await;
    exactly_once(&a, &got, &file, 1);
    assert!(!got.iter().any(|g| matches!(g, Got::Playback(..))), "no playback state to a client that never asked");
    // A second client, subscribing in two batches as an app's panels do.
    let mut b = Client::connect(server.addr).await;
    let topics = all();
    b.subscribe(&topics[..3]).await;
    tokio::time::sleep(Duration::from_millis(100)).await;
    b.subscribe(&topics[3..]).await;
    let got = b.drain(QUIET).await;
    exactly_once(&b, &got, &file, 1);
    let again = a.drain(Duration::from_millis(300)).await;
    assert_eq!(data_count(&again), 0, "the first client gets nothing again");
    // A parameter change: the new run, once to each.
    a.send(json!({"op": "setParameters", "parameters": [{"name": "muscle.f_ae_max", "value": 40.0}], "id": "x"})).await;
    let file2 = file_messages(&run_file(&sc.with("muscle.f_ae_max", 40.0).unwrap(), Encoding::Protobuf));
    let got_a = a.drain(QUIET).await;
    let got_b = b.drain(QUIET).await;
    exactly_once(&a, &got_a, &file2, 2);
    exactly_once(&b, &got_b, &file2, 2);
    let reply = got_a.iter().find_map(|g| match g {
        Got::Json(v) if v["op"] == "parameterValues" && v["id"] == "x" => Some(v.clone()),
        _ => None,
    });
    assert_eq!(reply.unwrap()["parameters"], json!([{"name": "muscle.f_ae_max", "type": "float64", "value": 40.0}]));
}

#[tokio::test(flavor = "current_thread")]
async fn the_playback_state_goes_out_only_once_a_client_uses_playback_control() {
    let sc = short();
    let server = Server::start(sc, 0.0, Encoding::Protobuf);
    let mut c = Client::connect(server.addr).await;
    c.subscribe(&["/muscle/forces", "/serve/run"]).await;
    let got = c.drain(QUIET).await;
    assert_eq!(c.by_topic(&got)["/muscle/forces"].len(), 501);
    assert!(!got.iter().any(|g| matches!(g, Got::Playback(..))), "no opcode 5 to an app that does not know it");
    // A client with playback controls asks: it is answered, and from then on the server
    // tells the end of each stream too.
    c.playback(true, 1.0, Some(0), "replay").await;
    let got = c.drain(QUIET).await;
    assert!(got.iter().any(|g| matches!(g, Got::Playback(_, _, _, id) if id == "replay")), "the answer");
    assert!(got.iter().any(|g| matches!(g, Got::Playback(3, 50_000_000, _, _))), "ended at 0.05 s");
    assert_eq!(c.by_topic(&got)["/muscle/forces"].len(), 501, "play after the end streams the run again");
}

#[tokio::test(flavor = "current_thread")]
async fn a_refused_change_is_answered_with_the_values_in_force_and_budgets_are_capped() {
    let sc = short();
    let opts = sedof_serve::Options { port: 0, speed: 0.0, live_rate: 0.0, max_steps: 100_000, ..Default::default() };
    let server = Server::with(sc, opts);
    let mut c = Client::connect(server.addr).await;
    c.send(json!({"op": "setParameters", "id": "a", "parameters": [
        {"name": "solver.max_steps", "value": 9_000_000_000_000_000_000_u64},
        {"name": "duration", "value": 2000.0}]}))
        .await;
    let got = c.drain(Duration::from_millis(500)).await;
    let status = got.iter().find_map(|g| match g {
        Got::Json(v) if v["op"] == "status" => Some(v["message"].as_str().unwrap().to_string()),
        _ => None,
    });
    let status = status.expect("an error status");
    assert!(status.contains("solver.max_steps") && status.contains("--max-steps"), "{status}");
    let values = got.iter().find_map(|g| match g {
        Got::Json(v) if v["op"] == "parameterValues" && v["id"] == "a" => Some(v["parameters"].clone()),
        _ => None,
    });
    // Only `duration` is a field of the scenario as given (max_steps is at its default):
    // it comes back at its value in force.
    assert_eq!(values.unwrap(), json!([{"name": "duration", "type": "float64", "value": 0.05}]));
    assert!(server.lines.lock().unwrap().iter().any(|l| l.starts_with("refused: solver.max_steps")));
}

/// A run that keeps the solver busy: long, fine output, tight tolerances.
fn hostile() -> Value {
    json!([
        {"name": "duration", "value": 99.0},
        {"name": "output.rate", "value": 10000.0},
        {"name": "solver.rtol", "value": 1e-13},
        {"name": "protocol.release", "value": 98.0},
    ])
}

/// The `/serve/run` messages in `got`.
fn heads(c: &Client, got: &[Got]) -> Vec<Value> {
    c.by_topic(got)
        .get("/serve/run")
        .map_or(Vec::new(), |v| v.iter().map(|(_, d)| serde_json::from_slice(d).unwrap()).collect())
}

#[tokio::test(flavor = "current_thread")]
async fn a_newer_change_cancels_a_hostile_run_in_progress() {
    let sc = short();
    let opts = sedof_serve::Options {
        port: 0,
        speed: 0.0,
        live_rate: 0.0,
        max_run_seconds: 60.0,
        max_run_bytes: 4_000_000_000,
        ..Default::default()
    };
    let server = Server::with(sc, opts);
    let mut c = Client::connect(server.addr).await;
    c.subscribe(&["/muscle/forces", "/serve/run"]).await;
    let _ = c.drain(QUIET).await;
    let t0 = Instant::now();
    c.send(json!({"op": "setParameters", "id": "hostile", "parameters": hostile()})).await;
    tokio::time::sleep(Duration::from_millis(200)).await;
    c.send(json!({"op": "setParameters", "id": "back", "parameters": [
        {"name": "duration", "value": 0.05}, {"name": "output.rate", "value": 10000.0},
        {"name": "solver.rtol", "value": 1e-8}, {"name": "protocol.release", "value": 0.02}]}))
        .await;
    let got = c.drain(QUIET).await;
    let took = t0.elapsed().as_secs_f64() - QUIET.as_secs_f64();
    let heads = heads(&c, &got);
    assert_eq!(heads.len(), 2, "{heads:?}");
    assert_eq!(heads[0]["run"], 2);
    assert!(heads[0]["status"].as_str().unwrap().starts_with("cancelled: replaced by run 3"), "{heads:?}");
    assert_eq!((heads[1]["run"].clone(), heads[1]["status"].clone()), (json!(3), json!("completed")));
    assert_eq!(c.by_topic(&got)["/muscle/forces"].len(), 501, "run 3 in full");
    assert!(took < 10.0, "run 3 came {took} s after the hostile change");
    let lines = server.lines.lock().unwrap().clone();
    assert!(lines.iter().any(|l| l.starts_with("run 2: ") && l.contains("cancelled")), "{lines:?}");
}

#[tokio::test(flavor = "current_thread")]
async fn a_run_stops_at_the_wall_limit_with_a_status_naming_it() {
    let sc = short();
    let opts = sedof_serve::Options {
        port: 0,
        speed: 0.0,
        live_rate: 0.0,
        max_run_seconds: 0.5,
        max_run_bytes: 4_000_000_000,
        ..Default::default()
    };
    let server = Server::with(sc, opts);
    let mut c = Client::connect(server.addr).await;
    c.subscribe(&["/serve/run"]).await;
    let _ = c.drain(QUIET).await;
    let t0 = Instant::now();
    c.send(json!({"op": "setParameters", "id": "hostile", "parameters": hostile()})).await;
    let mut warning = None;
    let mut head = None;
    while warning.is_none() || head.is_none() {
        match c.recv().await {
            Got::Json(v) if v["op"] == "status" => warning = Some(v["message"].as_str().unwrap().to_string()),
            Got::Data(sub, _, d) if c.subs[&sub] == "/serve/run" => {
                head = Some(serde_json::from_slice::<Value>(&d).unwrap())
            }
            _ => {}
        }
    }
    let took = t0.elapsed().as_secs_f64();
    let warning = warning.unwrap();
    assert!(warning.starts_with("run 2 stopped early: stopped at the --max-run-seconds limit of 0.5 s"), "{warning}");
    let head = head.unwrap();
    assert_eq!(head["run"], 2);
    assert!(head["status"].as_str().unwrap().contains("--max-run-seconds"), "{head}");
    assert!(head["samples"].as_u64().unwrap() < 990_001, "the run was cut: {head}");
    assert!(took < 5.0, "{took} s");
}

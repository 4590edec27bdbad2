//! `sedof serve` over the wire: a WebSocket client speaking `foxglove.sdk.v1` against a
//! server on an ephemeral port (issue 18, every "Tests:" item).

mod common;

use base64::Engine as _;
use common::{column_of, file_messages, run_csv, run_file, scenario, Client, Got, Server};
use sedof_output::mcap::{Encoding, TOPICS};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// Every channel of a run file and the server's own `/serve/run`.
fn all() -> Vec<&'static str> {
    sedof_output::mcap::TOPICS.iter().copied().chain(["/serve/run"]).collect()
}

fn counts(file: &BTreeMap<String, Vec<(u64, Vec<u8>)>>) -> BTreeMap<String, usize> {
    file.iter().map(|(k, v)| (k.clone(), v.len())).collect()
}

/// The column `name` of the CSV.
fn column(csv: &(Vec<String>, Vec<Vec<f64>>), name: &str) -> Vec<f64> {
    let k = csv.0.iter().position(|n| n == name).unwrap();
    csv.1.iter().map(|r| r[k]).collect()
}

#[tokio::test(flavor = "current_thread")]
async fn server_info_capabilities_and_the_files_channels_are_advertised() {
    let sc = scenario(0.25);
    let file = run_file(&sc, Encoding::Protobuf);
    let server = Server::start(sc, 0.0, Encoding::Protobuf);
    let c = Client::connect(server.addr).await;
    let info = &c.server_info;
    let caps: Vec<&str> = info["capabilities"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    for cap in ["parameters", "parametersSubscribe", "time", "playbackControl"] {
        assert!(caps.contains(&cap), "{cap} missing from {caps:?}");
    }
    assert_eq!(info["metadata"]["scenario"], "quick-release");
    assert_eq!(info["metadata"]["sedof"], env!("CARGO_PKG_VERSION"));
    assert_eq!(info["dataStartTime"], json!({"sec": 0, "nsec": 0}));
    assert_eq!(info["dataEndTime"], json!({"sec": 0, "nsec": 250_000_000}));
    // Every channel of the file, as the file has it, and the server's own /serve/run.
    let summary = mcap::Summary::read(&file).unwrap().unwrap();
    assert_eq!(c.channels.len(), TOPICS.len() + 1);
    for ch in summary.channels.values() {
        let adv = &c.channels[&ch.topic];
        let schema = ch.schema.as_ref().unwrap();
        assert_eq!(adv["encoding"], ch.message_encoding.as_str(), "{}", ch.topic);
        assert_eq!(adv["schemaName"], schema.name.as_str());
        assert_eq!(adv["schemaEncoding"], schema.encoding.as_str());
        let bytes = base64::engine::general_purpose::STANDARD.decode(adv["schema"].as_str().unwrap()).unwrap();
        assert_eq!(bytes, schema.data.as_ref(), "{}", ch.topic);
        let meta: BTreeMap<String, String> = serde_json::from_value(adv["metadata"].clone()).unwrap_or_default();
        assert_eq!(meta, ch.metadata, "{}", ch.topic);
    }
    assert_eq!(c.channels["/serve/run"]["encoding"], "json");
    // JSON with --encoding json, schemas as text.
    drop(c);
    server.stop().unwrap();
    let sc = scenario(0.25);
    let server = Server::start(sc, 0.0, Encoding::Json);
    let c = Client::connect(server.addr).await;
    assert!(TOPICS
        .iter()
        .all(|t| c.channels[*t]["encoding"] == "json" && c.channels[*t]["schemaEncoding"] == "jsonschema"));
    let s: Value = serde_json::from_str(c.channels["/muscle/forces"]["schema"].as_str().unwrap()).unwrap();
    assert_eq!(s["title"], "sedof.MuscleForces");
}

#[tokio::test(flavor = "current_thread")]
async fn a_subscription_receives_the_run_bit_for_bit() {
    for encoding in Encoding::ALL {
        let sc = scenario(0.25);
        let file = file_messages(&run_file(&sc, encoding));
        let csv = run_csv(&sc);
        let server = Server::start(sc, 0.0, encoding);
        let mut c = Client::connect(server.addr).await;
        c.subscribe(&all()).await;
        let (head, got) = c.one_run(&counts(&file)).await;
        assert_eq!(head["run"], 1);
        assert_eq!(head["stream"], 1);
        assert_eq!(head["status"], "completed");
        assert_eq!(head["samples"], 2501);
        // Message bytes and log times exactly those of the MCAP file of `sedof run`.
        for (topic, msgs) in &file {
            assert_eq!(&got[topic], msgs, "{encoding} {topic}");
        }
        // And the values, decoded through the advertised channels, are the CSV's to the last bit.
        for (topic, name) in
            [("/muscle/forces", "f_m"), ("/muscle/state", "l_ae"), ("/muscle/energy", "w_m"), ("/protocol", "q")]
        {
            let ws = column_of(&c, &got, topic, name);
            let want = column(&csv, name);
            assert_eq!(ws.len(), want.len());
            assert!(ws.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()), "{encoding} {topic} {name}");
        }
        let t: Vec<u64> = got["/muscle/forces"].iter().map(|m| m.0).collect();
        assert_eq!(t[1], 100_000, "log time is simulation time in ns");
    }
}

#[tokio::test(flavor = "current_thread")]
async fn a_parameter_change_yields_a_new_run_that_reflects_it() {
    let sc = scenario(0.25);
    let file = file_messages(&run_file(&sc, Encoding::Protobuf));
    let server = Server::start(sc.clone(), 0.0, Encoding::Protobuf);
    let mut c = Client::connect(server.addr).await;
    c.send(json!({"op": "getParameters", "parameterNames": [], "id": "all"})).await;
    let params = loop {
        if let Got::Json(v) = c.recv().await {
            if v["op"] == "parameterValues" {
                break v;
            }
        }
    };
    assert_eq!(params["id"], "all");
    let list = params["parameters"].as_array().unwrap();
    let by_name: BTreeMap<&str, &Value> = list.iter().map(|p| (p["name"].as_str().unwrap(), &p["value"])).collect();
    assert_eq!(by_name["muscle.f_ae_max"], &json!(30.0));
    assert_eq!(by_name["duration"], &json!(0.25));
    assert!(by_name.contains_key("protocol.mass") && by_name.contains_key("activation"));
    assert_eq!(list.len(), 10);

    c.subscribe(&all()).await;
    let (head, _) = c.one_run(&counts(&file)).await;
    assert_eq!(head["run"], 1);
    c.send(json!({"op": "setParameters", "parameters": [{"name": "muscle.f_ae_max", "value": 40.0, "type": "float64"}], "id": "set"})).await;
    let changed = sc.with("muscle.f_ae_max", 40.0).unwrap();
    let want = run_csv(&changed);
    let mut answered = false;
    let mut seen_run2 = None;
    while seen_run2.is_none() || !answered {
        match c.recv().await {
            Got::Json(v) if v["op"] == "parameterValues" => {
                assert_eq!(v["parameters"], json!([{"name": "muscle.f_ae_max", "type": "float64", "value": 40.0}]));
                answered = true;
            }
            Got::Data(sub, _, data) if c.subs[&sub] == "/serve/run" => {
                let h: Value = serde_json::from_slice(&data).unwrap();
                if h["run"] == 2 {
                    seen_run2 = Some(h);
                }
            }
            _ => {}
        }
    }
    let h = seen_run2.unwrap();
    assert_eq!(h["changed"], json!({"muscle.f_ae_max": 40.0}));
    let mut need = counts(&file);
    need.remove("/serve/run");
    need.remove("/solver/step");
    need.remove("/events");
    // The run after the /serve/run message just seen.
    let mut got: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    while need.iter().any(|(k, n)| got.get(k).map_or(0, Vec::len) < *n) {
        if let Got::Data(sub, t, data) = c.recv().await {
            got.entry(c.subs[&sub].clone()).or_default().push((t, data));
        }
    }
    let f_m = column_of(&c, &got, "/muscle/forces", "f_m");
    assert!(f_m.iter().zip(column(&want, "f_m")).all(|(a, b)| a.to_bits() == b.to_bits()));
    let f_ae = column_of(&c, &got, "/muscle/forces", "f_ae");
    assert!((f_ae[0] - 40.0).abs() < 1e-9, "isometric start at full activation: F_AE = F_AE,max = 40, got {}", f_ae[0]);
    // The new value is what getParameters says now.
    c.send(json!({"op": "getParameters", "parameterNames": ["muscle.f_ae_max"], "id": "one"})).await;
    loop {
        if let Got::Json(v) = c.recv().await {
            if v["op"] == "parameterValues" && v["id"] == "one" {
                assert_eq!(v["parameters"][0]["value"], json!(40.0));
                break;
            }
        }
    }
    let lines = server.lines.lock().unwrap().clone();
    assert_eq!(lines.len(), 2, "one line per run: {lines:?}");
    assert!(lines[1].starts_with("run 2: muscle.f_ae_max=40.0 (2501 samples, completed"), "{lines:?}");
}

#[tokio::test(flavor = "current_thread")]
async fn an_invalid_parameter_is_answered_with_the_checkers_message_and_changes_nothing() {
    let sc = scenario(0.25);
    let server = Server::start(sc, 0.0, Encoding::Protobuf);
    let mut c = Client::connect(server.addr).await;
    c.subscribe(&["/serve/run"]).await;
    c.send(json!({"op": "setParameters", "parameters": [{"name": "muscle.f_ae_max", "value": -3.0}], "id": "bad"}))
        .await;
    let mut status = None;
    let mut values = None;
    while status.is_none() || values.is_none() {
        match c.recv().await {
            Got::Json(v) if v["op"] == "status" => status = Some(v),
            Got::Json(v) if v["op"] == "parameterValues" => values = Some(v),
            Got::Data(sub, _, data) if c.subs[&sub] == "/serve/run" => {
                let h: Value = serde_json::from_slice(&data).unwrap();
                assert_eq!(h["run"], 1, "no new run");
            }
            _ => {}
        }
    }
    let status = status.unwrap();
    assert_eq!(status["level"], 2, "error level");
    let msg = status["message"].as_str().unwrap();
    assert!(msg.contains("muscle.f_ae_max") && msg.contains("-3"), "{msg}");
    // The checker's own words, its one problem without the heading, short enough for an
    // alert's title.
    let checker = scenario(0.25).with("muscle.f_ae_max", -3.0).unwrap_err();
    let sedof_core::scenario::ScenarioError::Invalid(issues) = &checker else { panic!("{checker}") };
    assert_eq!(msg, issues[0].to_string());
    assert!(msg.starts_with("muscle.f_ae_max = -3") && msg.len() < 60, "{msg}");
    assert_eq!(values.unwrap()["parameters"], json!([{"name": "muscle.f_ae_max", "type": "float64", "value": 30.0}]));
    // A run longer than the cap is refused the same way, naming the cap.
    c.send(json!({"op": "setParameters", "parameters": [{"name": "output.rate", "value": 1e8}], "id": "long"})).await;
    loop {
        if let Got::Json(v) = c.recv().await {
            if v["op"] == "status" {
                assert!(v["message"].as_str().unwrap().contains("at most 1000000"), "{v}");
                break;
            }
        }
    }
    c.send(json!({"op": "getParameters", "parameterNames": [], "id": "after"})).await;
    loop {
        if let Got::Json(v) = c.recv().await {
            if v["op"] == "parameterValues" && v["id"] == "after" {
                let names: Vec<&str> =
                    v["parameters"].as_array().unwrap().iter().map(|p| p["name"].as_str().unwrap()).collect();
                assert!(!names.contains(&"output.rate"), "the refused field was not added");
                break;
            }
        }
    }
    assert!(server.alive());
}

#[tokio::test(flavor = "current_thread")]
async fn a_client_that_disconnects_mid_run_neither_stops_nor_crashes_the_server() {
    let sc = scenario(0.35);
    let file = file_messages(&run_file(&sc, Encoding::Protobuf));
    // 0.35 s of simulation in 7 s.
    let server = Server::start(sc, 0.05, Encoding::Protobuf);
    let mut a = Client::connect(server.addr).await;
    a.subscribe(&all()).await;
    let mut n = 0;
    while n < 50 {
        if let Got::Data(..) = a.recv().await {
            n += 1;
        }
    }
    drop(a);
    std::thread::sleep(Duration::from_millis(300));
    assert!(server.alive());
    // A new client gets the whole run, paced: it takes about duration / speed.
    let mut b = Client::connect(server.addr).await;
    b.subscribe(&all()).await;
    let t0 = Instant::now();
    let (head, got) = b.one_run(&counts(&file)).await;
    let took = t0.elapsed().as_secs_f64();
    assert!(took > 0.35 / 0.05 * 0.8, "paced at --speed 0.05: {took} s");
    assert_eq!(head["run"], 1);
    assert!(head["stream"].as_u64().unwrap() >= 2, "the run was streamed again from its start");
    assert_eq!(got["/muscle/state"], file["/muscle/state"]);
    b.close().await;
    server.stop().unwrap();
}

#[tokio::test(flavor = "current_thread")]
async fn pause_seek_and_play_move_through_simulated_time() {
    let sc = scenario(0.35);
    let server = Server::start(sc, 0.1, Encoding::Protobuf);
    let mut c = Client::connect(server.addr).await;
    c.subscribe(&["/muscle/forces", "/serve/run"]).await;
    // Wait for the stream to start, then pause.
    loop {
        if let Got::Data(sub, _, _) = c.recv().await {
            if c.subs[&sub] == "/muscle/forces" {
                break;
            }
        }
    }
    c.playback(false, 1.0, None, "p").await;
    let paused_at = loop {
        if let Got::Playback(status, t, _, id) = c.recv().await {
            if id == "p" {
                assert_eq!(status, 1, "paused");
                break t;
            }
        }
    };
    // Seek to 0.3 s while playing: messages resume there. (Data and control messages
    // travel in separate queues: messages sent before the pause may still arrive, and
    // the seek's first message may come before its answer.)
    c.playback(true, 1.0, Some(300_000_000), "s").await;
    let mut after_seek = Vec::new();
    let mut acked = false;
    while after_seek.len() < 20 || !acked {
        match c.recv().await {
            Got::Playback(status, t, did_seek, id) if id == "s" => {
                assert_eq!((status, t, did_seek), (0, 300_000_000, true));
                acked = true;
            }
            Got::Data(sub, t, _) if c.subs[&sub] == "/muscle/forces" && t > paused_at => after_seek.push(t),
            _ => {}
        }
    }
    assert!(paused_at < 300_000_000);
    assert_eq!(after_seek[0], 300_000_000);
    assert!(after_seek.windows(2).all(|w| w[1] == w[0] + 100_000));
    // The end of the run is announced.
    loop {
        if let Got::Playback(status, t, _, _) = c.recv().await {
            if status == 3 {
                assert_eq!(t, 350_000_000);
                break;
            }
        }
    }
}

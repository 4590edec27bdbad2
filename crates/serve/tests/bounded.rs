//! Memory under hostile and stalled clients (issue 36): the server runs in a child
//! process under an address-space limit, 30 clients subscribe to everything and then read
//! nothing, another sets a run that records as much as the server lets it; the child must
//! stay alive, keep serving a newcomer, and keep its peak resident memory under 800 MB.
//! Loopback only; the child ends itself after at most 40 s.

mod common;

use common::{Client, Got};
use serde_json::json;
use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The child's address-space limit.
const ADDRESS_SPACE: u64 = 3 << 30;

/// The server of the child process (run by the test below, not on its own).
#[test]
#[ignore = "the child process of server_memory_stays_bounded_under_stalled_clients_and_a_hostile_run"]
fn child_server() {
    let limit = libc::rlimit { rlim_cur: ADDRESS_SPACE, rlim_max: ADDRESS_SPACE };
    // SAFETY: setrlimit with a valid pointer to a plain struct.
    assert_eq!(unsafe { libc::setrlimit(libc::RLIMIT_AS, &limit) }, 0);
    let sc = common::short().with("duration", 0.35).unwrap();
    let opts = sedof_serve::Options {
        port: 0,
        encoding: sedof_output::mcap::Encoding::Json,
        speed: 0.0,
        ..sedof_serve::Options::default()
    };
    let cancel = Arc::new(AtomicBool::new(false));
    let c = cancel.clone();
    std::thread::spawn(move || {
        std::thread::sleep(Duration::from_secs(40));
        c.store(true, Ordering::SeqCst);
    });
    struct Print;
    impl sedof_serve::Report for Print {
        fn listening(&mut self, addr: SocketAddr) {
            println!("LISTENING {addr}");
        }
        fn line(&mut self, line: &str) {
            eprintln!("{line}");
        }
    }
    sedof_serve::serve(sc, None, &opts, cancel, &mut Print).unwrap();
}

/// Peak resident memory of process `pid`, in bytes.
fn peak_rss(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse::<u64>().unwrap() * 1024
}

#[tokio::test(flavor = "current_thread")]
async fn server_memory_stays_bounded_under_stalled_clients_and_a_hostile_run() {
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "child_server", "--nocapture", "--test-threads", "1"])
        .env("MALLOC_ARENA_MAX", "2")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let pid = child.id();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let addr: SocketAddr = loop {
        let mut line = String::new();
        assert!(out.read_line(&mut line).unwrap() > 0, "the child ended before listening");
        // (libtest may have written "test child_server ... " before it on the line.)
        if let Some(a) = line.trim().split("LISTENING ").nth(1) {
            break a.parse().unwrap();
        }
    };
    let topics: Vec<&str> = sedof_output::mcap::TOPICS.iter().copied().chain(["/serve/run"]).collect();
    // The client that sets a hostile run, first (so it is among the --max-clients 16).
    let mut h = Client::connect(addr).await;
    h.subscribe(&["/serve/run"]).await;
    // 30 clients that subscribe to everything and never read again.
    let mut stalled = Vec::new();
    for _ in 0..30 {
        let mut c = Client::connect(addr).await;
        c.subscribe(&topics).await;
        stalled.push(c);
    }
    // A run that records as much as the server lets it: 247 501 JSON samples (at least
    // 198 MB, under the 256 MB limit up front) and tight tolerances.
    h.send(json!({"op": "setParameters", "id": "h", "parameters": [
        {"name": "duration", "value": 99.0}, {"name": "output.rate", "value": 2500.0},
        {"name": "solver.rtol", "value": 1e-12}, {"name": "protocol.release", "value": 98.5}]}))
        .await;
    let t0 = Instant::now();
    let mut head = None;
    while head.is_none() && t0.elapsed() < Duration::from_secs(30) {
        if let Some(Got::Data(sub, _, d)) = h.recv_within(Duration::from_secs(30)).await {
            if h.subs[&sub] == "/serve/run" {
                let v: serde_json::Value = serde_json::from_slice(&d).unwrap();
                if v["run"] == 2 && v["stream"] != 0 {
                    head = Some(v);
                }
            }
        }
    }
    let head = head.expect("run 2 reached the client that asked for it");
    eprintln!("run 2: {head}");
    // A newcomer is answered: served, or told that the server is full.
    let mut n = Client::connect(addr).await;
    n.subscribe(&["/serve/run", "/muscle/forces"]).await;
    // (Time messages go to every client while a stream runs: read for 3 s, not until quiet.)
    let mut got = Vec::new();
    let until = Instant::now() + Duration::from_secs(3);
    while let Some(left) = until.checked_duration_since(Instant::now()) {
        match n.recv_within(left).await {
            Some(g) => got.push(g),
            None => break,
        }
    }
    let full = got.iter().any(|g| {
        matches!(g, Got::Json(v) if v["op"] == "status"
        && v["message"].as_str().unwrap_or("").contains("--max-clients"))
    });
    assert!(full || !n.by_topic(&got).is_empty(), "the newcomer got data or the --max-clients status");
    let peak = peak_rss(pid);
    eprintln!("peak resident memory of the server: {} MB", peak / 1_000_000);
    assert!(child.try_wait().unwrap().is_none(), "the server is alive");
    drop(stalled);
    // SAFETY: SIGTERM to our own child.
    unsafe {
        libc::kill(pid as libc::pid_t, libc::SIGTERM);
    }
    let _ = child.wait();
    assert!(peak < 800_000_000, "peak {} MB", peak / 1_000_000);
}

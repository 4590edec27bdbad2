//! `sedof serve` as a command (issue 18): the address line, one line per run, the
//! warning for a public address, Ctrl-C ending it with 130, and its input checks. The
//! protocol itself is tested with a WebSocket client in `crates/serve/tests/live.rs`.

use crate::common::{scenario, sedof, stderr};
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// Starts `sedof serve` with `args`; returns the child and its stderr lines as they come.
fn serve(args: &[&str]) -> (Child, mpsc::Receiver<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sedof"))
        .arg("serve")
        .args(args)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let err = child.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    (child, rx)
}

fn next_line(rx: &mpsc::Receiver<String>) -> String {
    rx.recv_timeout(Duration::from_secs(60)).expect("a line on stderr within 60 s")
}

/// Sends SIGINT (the shell's own `kill`); the exit code.
fn interrupt(mut child: Child) -> Option<i32> {
    let kill = Command::new("sh").args(["-c", &format!("kill -INT {}", child.id())]).status().unwrap();
    assert!(kill.success());
    child.wait().unwrap().code()
}

/// The lines still to come, until stderr closes.
fn rest(rx: &mpsc::Receiver<String>) -> Vec<String> {
    let mut out = Vec::new();
    while let Ok(l) = rx.recv_timeout(Duration::from_secs(10)) {
        out.push(l);
    }
    out
}

#[test]
fn serve_prints_its_address_and_one_line_per_run_and_ctrl_c_ends_it_with_130() {
    let scen = scenario("quick-release.json");
    let (child, rx) = serve(&[scen.to_str().unwrap(), "--port", "0"]);
    let run = next_line(&rx);
    assert!(run.starts_with("run 1: quick-release (3501 samples, completed, "), "{run}");
    let listen = next_line(&rx);
    let addr = listen
        .strip_prefix("sedof serve: listening on ws://")
        .and_then(|r| r.split(' ').next())
        .unwrap_or_else(|| panic!("{listen}"));
    assert!(addr.starts_with("127.0.0.1:"), "binds to this machine only by default: {listen}");
    // It listens there.
    TcpStream::connect(addr).unwrap();
    assert_eq!(interrupt(child), Some(130));
    let rest = rest(&rx);
    assert!(rest.is_empty(), "no more lines: {rest:?}");
}

#[test]
fn a_public_address_gets_a_warning() {
    let (child, rx) = serve(&["quick-release", "--host", "0.0.0.0", "--port", "0", "-q"]);
    let warning = next_line(&rx);
    assert!(warning.contains("--host 0.0.0.0") && warning.contains("change parameters"), "{warning}");
    assert_eq!(interrupt(child), Some(130));
    assert!(rest(&rx).is_empty(), "-q: the warning only");
}

#[test]
fn bad_flags_and_a_run_beyond_the_cap_are_refused_before_serving() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("quick-release.json");
    let s = scen.to_str().unwrap();
    for (args, want) in [
        (vec!["serve", s, "--speed", "-1"], "--speed = -1"),
        (vec!["serve", s, "--speed", "fast"], "--speed = fast"),
        (vec!["serve", s, "--host", "localhost:1"], "--host = localhost:1"),
        (vec!["serve", s, "--set", "muscle.f_ae_max=-1"], "muscle.f_ae_max"),
        (vec!["serve", s, "--set", "output.rate=1e8"], "at most 1000000"),
        // Every limit is checked before serving (issue 36), and a first run that alone
        // passes the byte limit is refused naming it.
        (vec!["serve", s, "--max-run-seconds", "0"], "--max-run-seconds = 0: must be a number > 0"),
        (vec!["serve", s, "--max-clients", "0"], "--max-clients = 0: must be a whole number >= 1"),
        (vec!["serve", s, "--max-run-mb", "1"], "--max-run-mb"),
        (vec!["serve", s, "--live-rate", "-3"], "--live-rate = -3"),
    ] {
        let o = sedof(dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn serve_help_shows_the_connection_steps_and_every_flag() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(dir.path(), &["serve", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    for want in [
        "--port",
        "8765",
        "--host",
        "127.0.0.1",
        "--speed",
        "--encoding",
        "--set",
        "ws://127.0.0.1:8765",
        "Parameters panel",
        "130",
        "--live-rate",
        "--display-rate",
        "--max-run-seconds",
        "--max-run-mb",
        "--max-clients",
        "--max-queue-mb",
        "--max-steps",
    ] {
        assert!(help.contains(want), "{want} missing from:\n{help}");
    }
}

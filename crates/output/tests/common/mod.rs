//! Helpers shared by the output crate's integration tests: a short run that covers
//! every protocol quantity, and its samples written as CSV.

use sedof_core::integrate::{self, Control, Sink, VecSink};
use sedof_core::problem::{Problem, Sample};
use sedof_core::scenario::Scenario;
use sedof_output::csv::CsvSink;
use sedof_output::mcap::{McapOptions, McapSink};
use std::io::Cursor;

/// Protocols whose runs together show every quantity defined and undefined: a release
/// against a mass, a force clamp, and a stretching ramp (where the efficiencies are
/// undefined).
pub const PROTOCOLS: [&str; 3] = [
    r#"{"type": "inertial", "length": 0.06, "release": 0.1, "mass": 0.5}"#,
    r#"{"type": "isotonic", "length": 0.06, "release": 0.1, "force": 10.0}"#,
    r#"{"type": "isovelocity", "length": 0.06, "start": 0.1, "velocity": 0.05}"#,
];

/// A short run whose samples cover every protocol quantity being defined and undefined.
pub fn run(protocol: &str) -> (Problem, VecSink, integrate::Report) {
    let text = format!(
        r#"{{"name": "q", "duration": 0.3, "output": {{"rate": 500}},
        "muscle": {{"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01,
                   "serial": {{"law": "linear", "slack_length": 0.01, "stiffness": 30000}}}},
        "activation": 1.0, "protocol": {protocol}}}"#
    );
    let p = Problem::new(&Scenario::from_json(&text).unwrap()).unwrap();
    let mut sink = VecSink::default();
    let report = integrate::run(&p, &mut sink, &Control::default());
    assert!(report.outcome.is_ok());
    (p, sink, report)
}

/// The samples written as CSV: header cells and rows.
#[allow(dead_code)] // not every test file that shares this module uses it
pub fn csv(samples: &[Sample], report: &integrate::Report) -> (Vec<String>, Vec<Vec<String>>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.csv");
    let mut sink = CsvSink::create(&path).unwrap();
    for s in samples {
        let _ = sink.sample(s).unwrap();
    }
    sink.finish(report).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines().map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
    let header = lines.next().unwrap();
    (header, lines.collect())
}

/// The recorded run written as an MCAP file in memory with `opts`.
#[allow(dead_code)] // not every test file that shares this module uses it
pub fn write_mcap(p: &Problem, recorded: &VecSink, report: &integrate::Report, opts: &McapOptions) -> Vec<u8> {
    let mut sink = McapSink::new(Cursor::new(Vec::new()), None, opts).unwrap();
    sink.begin(p.header()).unwrap();
    for s in &recorded.samples {
        let _ = sink.sample(s).unwrap();
    }
    for s in &recorded.steps {
        let _ = sink.step(s).unwrap();
    }
    for e in &recorded.events {
        let _ = sink.event(e).unwrap();
    }
    sink.finish(report).unwrap();
    sink.into_kept().expect("the run is kept")
}

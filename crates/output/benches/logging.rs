//! Logging throughput of the MCAP sink per compression, beside the same run with no
//! output (and with CSV), so that the cost of logging is visible.
//!
//! Run (the numbers in docs/benchmarks.md, "MCAP logging"):
//!
//! ```text
//! cargo bench -p sedof-output --bench logging -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! Each iteration runs the shipped `quick-release` scenario (0.35 s at 10 kHz: 3501 grid
//! samples, i.e. 4 messages each, plus one per accepted step and event) into a file in a
//! temporary folder. Throughput is reported per message; the uncompressed payload and
//! the file size of each variant are printed once, for MB/s.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sedof_core::integrate::{self, Control, NullSink, Sink, VecSink};
use sedof_core::problem::Problem;
use sedof_core::scenario::Scenario;
use sedof_output::csv::CsvSink;
use sedof_output::mcap::{Compression, McapOptions, McapSink, ScenarioFile};
use std::fs::File;
use std::hint::black_box;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

mod common;

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/quick-release.json")
}

/// One run into an MCAP file: (messages, payload bytes, file bytes).
fn mcap_run(problem: &Problem, text: &str, path: &Path, compression: Compression) -> (u64, u64, u64) {
    let file = BufWriter::with_capacity(1 << 16, File::create(path).unwrap());
    let sf = ScenarioFile { name: "quick-release.json", bytes: text.as_bytes() };
    let mut sink = McapSink::new(file, Some(sf), &McapOptions { compression, ..McapOptions::default() }).unwrap();
    let report = integrate::run(problem, &mut sink, &Control::default());
    assert!(report.outcome.is_ok());
    let (messages, payload) = (sink.messages(), sink.payload_bytes());
    drop(sink.into_kept().expect("the run is kept"));
    (messages, payload, std::fs::metadata(path).unwrap().len())
}

/// The same messages written without simulating: samples, steps and events collected
/// once, then replayed into the sink. This is what serialising and compressing alone
/// cost (the denominator of the "output is the limit" ratio).
fn mcap_replay(problem: &Problem, recorded: &VecSink, text: &str, path: &Path, compression: Compression) -> u64 {
    let file = BufWriter::with_capacity(1 << 16, File::create(path).unwrap());
    let sf = ScenarioFile { name: "quick-release.json", bytes: text.as_bytes() };
    let mut sink = McapSink::new(file, Some(sf), &McapOptions { compression, ..McapOptions::default() }).unwrap();
    common::feed(&mut sink, problem, recorded);
    let report = integrate::run(problem, &mut NullSink, &Control::default());
    let messages = sink.messages();
    sink.finish(&report).unwrap();
    drop(sink.into_kept().expect("the run is kept"));
    messages
}

fn logging(c: &mut Criterion) {
    let text = std::fs::read_to_string(scenario_path()).unwrap();
    let problem = Problem::new(&Scenario::from_json(&text).unwrap()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.mcap");

    let (messages, payload, _) = mcap_run(&problem, &text, &path, Compression::None);
    let mut group = c.benchmark_group("logging");
    group.throughput(Throughput::Elements(messages));
    group.bench_function("no_output", |b| {
        b.iter(|| black_box(integrate::run(&problem, &mut NullSink, &Control::default()).samples))
    });
    let csv_path = dir.path().join("bench.csv");
    group.bench_function("csv", |b| {
        b.iter(|| {
            let mut sink = CsvSink::create(&csv_path).unwrap();
            let r = integrate::run(&problem, &mut sink, &Control::default());
            black_box(r.samples)
        })
    });
    for comp in Compression::ALL {
        let (_, _, size) = mcap_run(&problem, &text, &path, comp);
        println!("mcap/{comp}: {messages} messages, {payload} bytes of JSON payload, file {size} bytes");
        group.bench_function(format!("mcap/{comp}"), |b| b.iter(|| black_box(mcap_run(&problem, &text, &path, comp))));
    }
    let mut recorded = VecSink::default();
    assert!(integrate::run(&problem, &mut recorded, &Control::default()).outcome.is_ok());
    for comp in Compression::ALL {
        group.bench_function(format!("replay_without_simulation/{comp}"), |b| {
            b.iter(|| black_box(mcap_replay(&problem, &recorded, &text, &path, comp)))
        });
    }
    group.finish();
}

criterion_group!(benches, logging);
criterion_main!(benches);

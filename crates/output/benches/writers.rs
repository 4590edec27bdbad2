//! Which code frames the MCAP files: sedof's own writer (`mcap/file.rs`, whole chunks
//! compressed in one call) against the official `foxglove` crate's MCAP writer (the `mcap`
//! crate's writer underneath), on the same 40 218 messages of the 1 s quick release at
//! 10 kHz (`bench/scenarios/quick-release-1s.json`), protobuf, zstd.
//!
//! Run (the numbers in docs/benchmarks.md, "Who writes the file"):
//!
//! ```text
//! cargo bench -p sedof-output --bench writers -- --warm-up-time 1 --measurement-time 5
//! ```
//!
//! * `sedof`: the recorded samples, steps and events replayed into `McapSink`, which
//!   encodes every message and writes the file (no simulation).
//! * `foxglove`: the messages of that file, already encoded, logged through the foxglove
//!   crate's raw channels into its MCAP writer; it only frames, indexes and compresses.
//!
//! The second does strictly less work than the first (no encoding), so it is the fair
//! bound for what the crate's writer would cost a run.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sedof_core::integrate::{self, Control, NullSink, Sink, VecSink};
use sedof_core::problem::Problem;
use sedof_core::scenario::Scenario;
use sedof_output::mcap::{McapOptions, McapSink};
use std::collections::BTreeMap;
use std::fs::File;
use std::hint::black_box;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

mod common;

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/scenarios/quick-release-1s.json")
}

/// The recorded run replayed into a `McapSink` writing `path`; returns the messages.
fn sedof_replay(problem: &Problem, recorded: &VecSink, path: &Path) -> u64 {
    let file = BufWriter::with_capacity(1 << 16, File::create(path).unwrap());
    let mut sink = McapSink::new(file, None, &McapOptions::default()).unwrap();
    common::feed(&mut sink, problem, recorded);
    let report = integrate::run(problem, &mut NullSink, &Control::default());
    let messages = sink.messages();
    sink.finish(&report).unwrap();
    drop(sink.into_kept().expect("the run is kept"));
    messages
}

/// One channel of the file: topic, message encoding, schema name, encoding and bytes.
type ChannelInfo = (String, String, String, String, Vec<u8>);

/// One message: channel id, log time, bytes.
type Message = (u16, u64, Vec<u8>);

/// Every message of an MCAP file, and its channels.
fn messages_of(path: &Path) -> (BTreeMap<u16, ChannelInfo>, Vec<Message>) {
    let bytes = std::fs::read(path).unwrap();
    let mut channels = BTreeMap::new();
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let s = m.channel.schema.as_ref().unwrap();
        channels.entry(m.channel.id).or_insert_with(|| {
            let c = &m.channel;
            (c.topic.clone(), c.message_encoding.clone(), s.name.clone(), s.encoding.clone(), s.data.to_vec())
        });
        out.push((m.channel.id, m.log_time, m.data.to_vec()));
    }
    (channels, out)
}

/// The encoded messages logged through the foxglove crate's MCAP writer into `path`.
fn foxglove_write(channels: &BTreeMap<u16, ChannelInfo>, msgs: &[Message], path: &Path) -> u64 {
    let _ = std::fs::remove_file(path);
    let ctx = foxglove::Context::new();
    let writer = ctx.mcap_writer().create_new_buffered_file(path).unwrap();
    let raw: BTreeMap<u16, _> = channels
        .iter()
        .map(|(id, (topic, enc, name, schema_enc, data))| {
            let ch = ctx
                .channel_builder(topic.as_str())
                .message_encoding(enc.as_str())
                .schema(foxglove::Schema::new(name.as_str(), schema_enc.as_str(), data.clone()))
                .build_raw()
                .unwrap();
            (*id, ch)
        })
        .collect();
    for (id, t, data) in msgs {
        raw[id].log_with_meta(data, foxglove::PartialMetadata::with_log_time(*t));
    }
    writer.close().unwrap();
    msgs.len() as u64
}

fn writers(c: &mut Criterion) {
    let text = std::fs::read_to_string(scenario_path()).unwrap();
    let problem = Problem::new(&Scenario::from_json(&text).unwrap()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (ours, theirs) = (dir.path().join("sedof.mcap"), dir.path().join("foxglove.mcap"));
    let mut recorded = VecSink::default();
    assert!(integrate::run(&problem, &mut recorded, &Control::default()).outcome.is_ok());
    let n = sedof_replay(&problem, &recorded, &ours);
    let (channels, msgs) = messages_of(&ours);
    assert_eq!(msgs.len() as u64, n);
    foxglove_write(&channels, &msgs, &theirs);
    let size = |p: &Path| std::fs::metadata(p).unwrap().len();
    println!("{n} messages; sedof file {} bytes, foxglove file {} bytes", size(&ours), size(&theirs));
    let mut group = c.benchmark_group("writers");
    group.throughput(Throughput::Elements(n));
    group.bench_function("sedof", |b| b.iter(|| black_box(sedof_replay(&problem, &recorded, &ours))));
    group.bench_function("foxglove", |b| b.iter(|| black_box(foxglove_write(&channels, &msgs, &theirs))));
    group.finish();
}

criterion_group!(benches, writers);
criterion_main!(benches);

//! MCAP output (issue 3): files written by `sedof run` read back with the `mcap` crate.
//! Channels, schemas (every message validated), counts on the output grid, log times,
//! metadata, the scenario attachment, agreement with the CSV, failure and interrupt
//! handling, byte-for-byte reproducibility, and `sedof inspect`. These check the JSON
//! files (`--encoding json`); the protobuf files, the default, are decoded field by
//! field against the CSV in `crates/output/tests/protobuf.rs`, and the default and its
//! `sedof inspect` listing are checked at the end here.

use crate::common::*;
use sedof_core::scenario::Scenario;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

const TOPICS: [&str; 8] = [
    "/muscle/state",
    "/muscle/forces",
    "/muscle/energy",
    "/protocol",
    "/solver/step",
    "/events",
    "/run/info",
    "/muscle/scene",
];
const SAMPLED: [&str; 4] = ["/muscle/state", "/muscle/forces", "/muscle/energy", "/protocol"];

/// Everything in a file, read with the `mcap` crate.
struct Read {
    buf: Vec<u8>,
    summary: mcap::Summary,
    /// Per topic: (log_time, publish_time, sequence, message).
    messages: BTreeMap<String, Vec<(u64, u64, u32, Value)>>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    attachments: Vec<(String, String, Vec<u8>)>,
}

fn read(path: &Path) -> Read {
    let buf = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let summary = mcap::Summary::read(&buf).expect("summary parses").expect("file has a summary section");
    let mut messages: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&buf).expect("message stream") {
        let m = m.expect("message and chunk CRCs check out");
        let v: Value = serde_json::from_slice(&m.data).expect("message is JSON");
        messages.entry(m.channel.topic.clone()).or_default().push((m.log_time, m.publish_time, m.sequence, v));
    }
    let metadata = summary
        .metadata_indexes
        .iter()
        .map(|i| {
            let m = mcap::read::metadata(&buf, i).expect("metadata record");
            (m.name, m.metadata)
        })
        .collect();
    let attachments = summary
        .attachment_indexes
        .iter()
        .map(|i| {
            let a = mcap::read::attachment(&buf, i).expect("attachment record");
            (a.name, a.media_type, a.data.into_owned())
        })
        .collect();
    Read { buf, summary, messages, metadata, attachments }
}

fn f64_of(m: &BTreeMap<String, String>, k: &str) -> f64 {
    m.get(k).unwrap_or_else(|| panic!("metadata key {k} missing: {m:?}")).parse().unwrap()
}

fn run_ok(dir: &Path, args: &[&str]) {
    let o = sedof(dir, args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
}

#[test]
fn round_trip_channels_schemas_counts_times_metadata_and_attachment() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("quick-release.json");
    let text = std::fs::read(&scen).unwrap();
    let out = dir.path().join("qr.mcap");
    let o = sedof(
        dir.path(),
        &["run", "--encoding", "json", scen.to_str().unwrap(), "-o", out.to_str().unwrap(), "--json"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let summary = json(&o);
    let r = read(&out);

    // Channel set, encodings, schemas.
    let mut topics: Vec<&str> = r.summary.channels.values().map(|c| c.topic.as_str()).collect();
    topics.sort();
    let mut want = TOPICS.to_vec();
    want.sort();
    assert_eq!(topics, want);
    let mut validators = BTreeMap::new();
    for c in r.summary.channels.values() {
        assert_eq!(c.message_encoding, "json", "{}", c.topic);
        let s = c.schema.as_ref().expect("every channel has a schema");
        assert_eq!(s.encoding, "jsonschema");
        let schema: Value = serde_json::from_slice(&s.data).expect("schema is JSON");
        if c.topic == "/muscle/scene" {
            // Foxglove's published schema (nested objects and lists), not one of sedof's.
            assert_eq!(
                (s.name.as_str(), schema["title"].as_str()),
                ("foxglove.SceneUpdate", Some("foxglove.SceneUpdate"))
            );
            validators.insert(c.topic.clone(), jsonschema::validator_for(&schema).expect("schema compiles"));
            continue;
        }
        let props = schema["properties"].as_object().unwrap();
        assert!(!props.is_empty());
        for (k, p) in props {
            // One plain type per property: Foxglove's schema reader rejects type lists.
            let ty =
                p["type"].as_str().unwrap_or_else(|| panic!("{}.{k}: type {} is not one string", c.topic, p["type"]));
            assert!(["number", "integer", "string", "boolean"].contains(&ty), "{}.{k}: {ty}", c.topic);
            let d = p["description"].as_str().unwrap_or_else(|| panic!("{}.{k} has no description", c.topic));
            let unit = d.rsplit_once(" [").map(|x| x.1).unwrap_or_else(|| panic!("{}.{k}: no unit in {d:?}", c.topic));
            assert!(unit.ends_with(']') && unit.len() > 1, "{}.{k}: {d:?}", c.topic);
        }
        validators.insert(c.topic.clone(), jsonschema::validator_for(&schema).expect("schema compiles"));
    }
    // The shipped Foxglove layout plots only fields that exist.
    let layout: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("docs/foxglove/sedof-layout.json")).unwrap())
            .unwrap();
    let mut plotted = 0;
    for (id, panel) in layout["configById"].as_object().unwrap() {
        // (The 3D panel names its topics in its own settings; tests/layouts.rs checks all.)
        let paths: Vec<&str> = match (panel["paths"].as_array(), panel["topicPath"].as_str()) {
            (Some(ps), _) => ps.iter().map(|p| p["value"].as_str().unwrap()).collect(),
            (None, Some(t)) => vec![t],
            (None, None) => continue,
        };
        for p in paths {
            let (topic, field) = p.split_once('.').unwrap_or((p, ""));
            let c = r
                .summary
                .channels
                .values()
                .find(|c| c.topic == topic)
                .unwrap_or_else(|| panic!("{id}: no channel {topic}"));
            if !field.is_empty() {
                let schema: Value = serde_json::from_slice(&c.schema.as_ref().unwrap().data).unwrap();
                assert!(schema["properties"].get(field).is_some(), "{id}: {topic} has no field {field}");
                plotted += 1;
            }
        }
    }
    assert!(plotted >= 20, "{plotted} plotted paths");

    // Every message validates; no NaN can hide in JSON (it would not parse), and
    // undefined values are left out rather than written as null.
    for (topic, msgs) in &r.messages {
        let v = &validators[topic];
        for (_, _, _, m) in msgs {
            if let Err(e) = v.validate(m) {
                panic!("{topic}: {m} does not match its schema: {e}");
            }
        }
    }

    // Counts: floor(duration * rate) + 1 on every sampled channel.
    let sc = Scenario::from_json(std::str::from_utf8(&text).unwrap()).unwrap();
    let n = sc.sample_count();
    assert_eq!(n, 3501);
    for t in SAMPLED {
        assert_eq!(r.messages[t].len() as u64, n, "{t}");
        let counted = r.summary.stats.as_ref().unwrap().channel_message_counts
            [&r.summary.channels.values().find(|c| c.topic == t).unwrap().id];
        assert_eq!(counted, n, "{t} in the statistics");
    }
    // Log times: simulation time in ns, publish = log, increasing on the grid,
    // non-decreasing on the steps, sequence numbers 0, 1, 2, ...
    for (topic, msgs) in &r.messages {
        for (k, (log, publish, seq, m)) in msgs.iter().enumerate() {
            assert_eq!(log, publish, "{topic}");
            assert_eq!(*seq as usize, k, "{topic}");
            // The scene's time is its entity's time stamp, `{sec, nsec}` from 0.
            let t = match m["t"].as_f64() {
                Some(t) => t,
                None => {
                    let ts = &m["entities"][0]["timestamp"];
                    ts["sec"].as_f64().unwrap() + ts["nsec"].as_f64().unwrap() * 1e-9
                }
            };
            assert_eq!(*log, (t * 1e9).round() as u64, "{topic} at {t}");
            if SAMPLED.contains(&topic.as_str()) {
                let grid = k as f64 / sc.output().rate;
                assert!((t - grid).abs() <= 1e-12, "{topic}: sample {k} at t = {t}, grid {grid}");
            }
        }
        let strict = SAMPLED.contains(&topic.as_str());
        for w in msgs.windows(2) {
            assert!(
                if strict { w[1].0 > w[0].0 } else { w[1].0 >= w[0].0 },
                "{topic}: log times {} then {}",
                w[0].0,
                w[1].0
            );
        }
    }
    // The quick release: one release event at 0.2 s; the inertial phase has a load
    // velocity, the held phase a commanded length and kappa_eff undefined at rest.
    let events = &r.messages["/events"];
    let release: Vec<_> = events.iter().filter(|e| e.3["kind"] == "release").collect();
    assert_eq!(release.len(), 1);
    assert_eq!(release[0].3["t"].as_f64().unwrap(), 0.2);
    assert_eq!(events.len() as u64, summary["events"].as_u64().unwrap());
    let proto = &r.messages["/protocol"];
    assert_eq!(proto[0].3["mode"], "kinematic");
    assert_eq!(proto[0].3["cmd_length"].as_f64().unwrap(), 0.06);
    assert!(proto[0].3.get("load_velocity").is_none());
    let last = &proto.last().unwrap().3;
    assert_eq!(last["mode"], "inertial");
    assert!(last.get("cmd_length").is_none() && last["load_velocity"].as_f64().unwrap().is_finite());
    assert!(r.messages["/muscle/state"][0].3["kappa_eff"].is_null(), "kappa_eff is null while the muscle is held");
    let steps = &r.messages["/solver/step"];
    assert_eq!(steps.len() as u64, summary["solver"]["steps"].as_u64().unwrap());
    assert_eq!(steps.last().unwrap().3["rhs_evals"], summary["solver"]["rhs_evals"]);

    // Metadata.
    let s = &r.metadata["scenario"];
    assert_eq!(s["name"], "quick-release");
    let resolved: Value = serde_json::from_str(&s["resolved"]).unwrap();
    assert_eq!(resolved, serde_json::from_slice::<Value>(&text).unwrap());
    let m = &r.metadata["model"];
    // Eqs. 13-15 at kappa = 0 (equilibrium closure), F_M,0 = F_AE,max = 30 N,
    // D_PDE,max = 1000 N s/m, R_PDE = 0.2, written out independently of the core.
    let (f, d, rr) = (30.0, 1000.0, 0.2);
    let a = rr / (1.0 - rr) * f;
    let b = f / (d * (1.0 - rr));
    assert_eq!(m["closure"], "equilibrium");
    assert_eq!(f64_of(m, "kappa"), 0.0);
    assert!((f64_of(m, "hill_a") - a).abs() <= 1e-12 * a);
    assert!((f64_of(m, "hill_b") - b).abs() <= 1e-12 * b);
    assert!((f64_of(m, "v_max") - b / a * f).abs() <= 1e-12 * 0.15);
    assert!((f64_of(m, "v_max") - 0.15).abs() < 1e-12, "l_M,max = B/A F_M,0 = 0.15 m/s for these parameters");
    let run = &r.metadata["run"];
    assert_eq!(run["status"], "completed");
    assert_eq!(run["sedof_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(run["samples"].parse::<u64>().unwrap(), n);
    assert_eq!(run["steps"], summary["solver"]["steps"].to_string());
    assert!(!run.contains_key("error_kind") && !run.contains_key("wall_time_s"));

    // The scenario file as given, byte for byte.
    assert_eq!(r.attachments.len(), 1);
    assert_eq!(r.attachments[0].0, "quick-release.json");
    assert_eq!(r.attachments[0].1, "application/json");
    assert_eq!(r.attachments[0].2, text);

    // Chunked, compressed (zstd by default), indexed.
    assert!(!r.summary.chunk_indexes.is_empty());
    let mut indexed = 0;
    for c in &r.summary.chunk_indexes {
        assert_eq!(c.compression, "zstd");
        assert!(!c.message_index_offsets.is_empty(), "message indexes after each chunk");
        indexed += r.summary.read_message_indexes(&r.buf, c).unwrap().values().map(|v| v.len()).sum::<usize>();
    }
    assert_eq!(indexed, r.messages.values().map(|v| v.len()).sum::<usize>(), "every message is indexed");
}

#[test]
fn csv_and_mcap_carry_the_same_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("quick-release.json");
    let (out, csv) = (dir.path().join("r.mcap"), dir.path().join("r.csv"));
    run_ok(
        dir.path(),
        &[
            "run",
            "--encoding",
            "json",
            scen.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ],
    );
    let r = read(&out);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').map(bare).collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), r.messages["/muscle/state"].len());
    let mut compared = 0;
    for topic in SAMPLED {
        let chan = r.summary.channels.values().find(|c| c.topic == topic).unwrap();
        let schema: Value = serde_json::from_slice(&chan.schema.as_ref().unwrap().data).unwrap();
        for (k, (_, _, _, m)) in r.messages[topic].iter().enumerate() {
            // Every property of the schema, present or left out, against its CSV cell.
            for name in schema["properties"].as_object().unwrap().keys() {
                let v = m.get(name);
                // The load moves with the outer end: its velocity is the v_m column.
                let column = match (name.as_str(), v) {
                    ("load_velocity", Some(_)) => "v_m",
                    ("load_velocity", None) => continue,
                    (n, _) => n,
                };
                let Some(col) = header.iter().position(|h| *h == column) else {
                    // Derived or extra fields that the CSV table does not carry.
                    assert!(["mode", "a_m", "f_m0"].contains(&column), "{topic}.{name} has no CSV column");
                    continue;
                };
                let cell = rows[k][col];
                match v {
                    None => assert_eq!(cell, "", "{topic}.{name} row {k}"),
                    // Both outputs use the shortest round-trip decimal: the same f64.
                    Some(v) => assert_eq!(cell.parse::<f64>().unwrap(), v.as_f64().unwrap(), "{topic}.{name} row {k}"),
                }
                compared += 1;
            }
        }
    }
    assert!(compared > 30 * rows.len(), "{compared} values compared");
}

#[test]
fn a_failing_run_keeps_its_partial_data_and_says_what_failed() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("isometric-tetanus.json");
    let out = dir.path().join("f.mcap");
    let o = sedof(
        dir.path(),
        &[
            "run",
            "--encoding",
            "json",
            scen.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--set",
            "solver.max_steps=50",
        ],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("solver.max_steps"), "{}", stderr(&o));
    let r = read(&out);
    let run = &r.metadata["run"];
    assert_eq!(run["status"], "failed");
    assert_eq!(run["error_kind"], "step_budget");
    assert!(run["error_message"].contains("max_steps = 50"), "{}", run["error_message"]);
    let samples: u64 = run["samples"].parse().unwrap();
    let expected: u64 = run["expected_samples"].parse().unwrap();
    assert!(samples > 0 && samples < expected, "{samples} of {expected}");
    for t in SAMPLED {
        assert_eq!(r.messages[t].len() as u64, samples, "{t}");
    }
    // The last sample lies before the failure time.
    let t_fail = f64_of(run, "error_time");
    let t_last = r.messages["/muscle/state"].last().unwrap().3["t"].as_f64().unwrap();
    assert!(t_last <= t_fail, "last sample {t_last} after the failure at {t_fail}");
    // The budget counts accepted and rejected steps; every accepted one was logged.
    let steps: u64 = run["steps"].parse().unwrap();
    let rejected: u64 = run["rejected"].parse().unwrap();
    assert_eq!(steps + rejected, 50);
    assert_eq!(r.messages["/solver/step"].len() as u64, steps);
    // The resolved scenario records the override.
    let resolved: Value = serde_json::from_str(&r.metadata["scenario"]["resolved"]).unwrap();
    assert_eq!(resolved["solver"]["max_steps"], 50);
}

#[test]
fn the_same_scenario_gives_the_same_bytes_and_timing_only_on_request() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("length-steps.json");
    let s = scen.to_str().unwrap();
    let (a, b, c) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"), dir.path().join("c.mcap"));
    run_ok(dir.path(), &["run", "--encoding", "json", s, "-o", a.to_str().unwrap()]);
    run_ok(dir.path(), &["run", "--encoding", "json", s, "-o", b.to_str().unwrap()]);
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(), "two runs differ");
    run_ok(dir.path(), &["run", "--encoding", "json", s, "-o", c.to_str().unwrap(), "--record-timing"]);
    let w = f64_of(&read(&c).metadata["run"], "wall_time_s");
    assert!(w > 0.0 && w < 60.0, "wall time {w}");
}

#[test]
fn every_compression_reads_back_the_same_messages() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("length-steps.json");
    let mut all = Vec::new();
    for kind in ["none", "lz4", "zstd"] {
        let out = dir.path().join(format!("{kind}.mcap"));
        run_ok(
            dir.path(),
            &["run", "--encoding", "json", scen.to_str().unwrap(), "-o", out.to_str().unwrap(), "--compression", kind],
        );
        let r = read(&out);
        let want = if kind == "none" { "" } else { kind };
        assert!(r.summary.chunk_indexes.iter().all(|c| c.compression == want), "{kind}");
        all.push((kind, std::fs::metadata(&out).unwrap().len(), r.messages));
    }
    assert!(all[0].2 == all[1].2 && all[1].2 == all[2].2, "compressions change the messages");
    assert!(
        all[2].1 < all[1].1 && all[1].1 < all[0].1,
        "sizes none > lz4 > zstd: {:?}",
        all.iter().map(|x| x.1).collect::<Vec<_>>()
    );
    let o = sedof(dir.path(), &["run", "--encoding", "json", scen.to_str().unwrap(), "--compression", "brotli"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("brotli"), "{}", stderr(&o));
}

/// Reads the whole file with the `mcap` crate's strictest linear reader (chunk, data
/// section and summary CRCs validated, nothing after the end magic); returns how many
/// records of each opcode it saw (the records inside chunks, not the chunks).
fn strict_record_counts(buf: &[u8]) -> Result<BTreeMap<u8, usize>, mcap::McapError> {
    use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let opts = LinearReaderOptions::default()
        .with_validate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true)
        .with_check_finishes_after_end_magic(true)
        .with_record_length_limit(buf.len());
    let mut reader = LinearReader::new_with_options(opts);
    let mut rest = buf;
    let mut counts = BTreeMap::new();
    while let Some(event) = reader.next_event() {
        match event? {
            LinearReadEvent::ReadRequest(n) => {
                let n = n.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { opcode, .. } => *counts.entry(opcode).or_insert(0) += 1,
        }
    }
    Ok(counts)
}

#[test]
fn every_crc_index_offset_and_statistic_checks_out() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("quick-release.json");
    for kind in ["none", "lz4", "zstd"] {
        let out = dir.path().join(format!("{kind}.mcap"));
        run_ok(
            dir.path(),
            &["run", "--encoding", "json", scen.to_str().unwrap(), "-o", out.to_str().unwrap(), "--compression", kind],
        );
        let r = read(&out);
        let counts = strict_record_counts(&r.buf).expect("every record, CRC and length checks out");
        // The check can fail: one flipped byte in the first chunk's data, or in the footer's
        // summary CRC (the last 4 bytes before the closing magic).
        let first = &r.summary.chunk_indexes[0];
        for at in [first.chunk_start_offset + first.chunk_length / 2, r.buf.len() as u64 - 10] {
            let mut bad = r.buf.clone();
            bad[at as usize] ^= 0x10;
            assert!(strict_record_counts(&bad).is_err(), "{kind}: a flipped byte at {at} went unnoticed");
        }
        let total: usize = r.messages.values().map(Vec::len).sum();
        assert_eq!(counts.get(&0x05), Some(&total), "{kind}: message records");
        let chunks = r.summary.chunk_indexes.len();
        assert!(chunks >= 3, "{kind}: {chunks} chunks");
        // (The reader unpacks chunks rather than reporting them; each has its indexes.)
        let index_records: usize = r.summary.chunk_indexes.iter().map(|c| c.message_index_offsets.len()).sum();
        assert_eq!(counts.get(&0x07), Some(&index_records), "{kind}: message index records");
        assert_eq!(counts.get(&0x0C), Some(&3), "{kind}: metadata records");
        assert_eq!(counts.get(&0x09), Some(&1), "{kind}: attachment records");
        assert_eq!(counts.get(&0x0F), Some(&1), "{kind}: data end");

        let st = r.summary.stats.as_ref().expect("statistics record");
        assert_eq!(st.message_count as usize, total, "{kind}");
        assert_eq!((st.schema_count, st.channel_count), (8, 8), "{kind}");
        assert_eq!((st.metadata_count, st.attachment_count, st.chunk_count as usize), (3, 1, chunks), "{kind}");
        let times = r.messages.values().flatten().map(|m| m.0);
        let (lo, hi) = times.fold((u64::MAX, 0), |(lo, hi), t| (lo.min(t), hi.max(t)));
        assert_eq!((st.message_start_time, st.message_end_time), (lo, hi), "{kind}");
        for (id, ch) in &r.summary.channels {
            let n = r.messages.get(&ch.topic).map_or(0, Vec::len) as u64;
            assert_eq!(st.channel_message_counts.get(id).copied().unwrap_or(0), n, "{kind}: {}", ch.topic);
        }

        // Every message index entry leads to a message of its channel at its time.
        let mut indexed = 0;
        for ci in &r.summary.chunk_indexes {
            assert!(ci.message_start_time <= ci.message_end_time);
            for (ch, entries) in r.summary.read_message_indexes(&r.buf, ci).expect("message indexes") {
                assert!(entries.windows(2).all(|w| w[0].log_time <= w[1].log_time), "{kind}: index order");
                // Seeking unpacks the whole chunk each time: check a spread of entries.
                let last = entries.len() - 1;
                for e in entries.iter().enumerate().filter(|(i, _)| i % 97 == 0 || *i == last).map(|(_, e)| e) {
                    let m = r.summary.seek_message(&r.buf, ci, e).expect("indexed message");
                    assert_eq!((m.channel.id, m.log_time), (ch.id, e.log_time), "{kind}");
                    assert!((ci.message_start_time..=ci.message_end_time).contains(&m.log_time));
                }
                indexed += entries.len();
            }
        }
        assert_eq!(indexed, total, "{kind}: every message is indexed once");
    }
}

#[test]
fn without_o_the_file_is_named_after_the_scenario_and_bad_input_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("isotonic-clamp.json");
    run_ok(dir.path(), &["run", "--encoding", "json", scen.to_str().unwrap()]);
    let name = Scenario::from_json(&std::fs::read_to_string(&scen).unwrap()).unwrap().name().to_string();
    let files: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert_eq!(files, vec![format!("{name}.mcap")]);
    assert_eq!(read(&dir.path().join(format!("{name}.mcap"))).metadata["run"]["status"], "completed");

    let empty = tempfile::tempdir().unwrap();
    run_ok(empty.path(), &["run", "--encoding", "json", scen.to_str().unwrap(), "--no-output"]);
    let out = empty.path().join("x.mcap");
    let o = sedof(
        empty.path(),
        &["run", "--encoding", "json", scen.to_str().unwrap(), "-o", out.to_str().unwrap(), "--set", "muscle.r_pde=2"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("r_pde"), "{}", stderr(&o));
    let csv = empty.path().join("x.csv");
    let o = sedof(
        empty.path(),
        &[
            "run",
            "--encoding",
            "json",
            scen.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--csv",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let _ = csv;
    assert_eq!(std::fs::read_dir(empty.path()).unwrap().count(), 0, "invalid input left a file");
}

#[test]
fn sigint_finishes_the_file_with_every_sample_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("isometric-tetanus.json");
    let out = dir.path().join("long.mcap");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sedof"))
        .current_dir(dir.path())
        .args([
            "run",
            "--encoding",
            "json",
            scen.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--set",
            "duration=1000",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the first chunk reached the (unnamed) temporary file: the run is under
    // way and its Ctrl-C handler installed.
    let started = std::time::Instant::now();
    loop {
        let grown = open_outputs(child.id(), dir.path()).iter().any(|&len| len > 0)
            || named_temporaries(dir.path()).iter().any(|n| n.ends_with("long.mcap"));
        if grown {
            break;
        }
        assert!(started.elapsed().as_secs() < 60, "the run wrote nothing in 60 s");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it was interrupted");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // The shell's own `kill` (POSIX sh always has it), so no procps binary is needed.
    let kill = std::process::Command::new("sh").args(["-c", &format!("kill -INT {}", child.id())]).status().unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let r = read(&out);
    let run = &r.metadata["run"];
    assert_eq!(run["status"], "interrupted");
    assert_eq!(run["error_kind"], "interrupted");
    let samples: u64 = run["samples"].parse().unwrap();
    assert!(samples > 0 && samples < 10_000_001, "{samples}");
    for t in SAMPLED {
        assert_eq!(r.messages[t].len() as u64, samples, "{t}");
    }
    let last = r.messages["/muscle/state"].last().unwrap().3["t"].as_f64().unwrap();
    assert!((last - (samples - 1) as f64 / 10_000.0).abs() < 1e-9, "samples are the contiguous grid up to {last}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left");
}

#[test]
fn inspect_reports_channels_counts_times_metadata_and_attachments() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("quick-release.json");
    let out = dir.path().join("qr.mcap");
    run_ok(dir.path(), &["run", "--encoding", "json", scen.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let o = sedof(dir.path(), &["inspect", out.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j = json(&o);
    let r = read(&out);
    let chans = j["channels"].as_array().unwrap();
    assert_eq!(chans.len(), 8);
    for c in chans {
        let topic = c["topic"].as_str().unwrap();
        assert_eq!(c["messages"].as_u64().unwrap(), r.messages[topic].len() as u64, "{topic}");
        assert_eq!(c["schema_encoding"], "jsonschema");
    }
    assert_eq!(j["time_range"]["start_ns"], 0);
    assert_eq!(j["time_range"]["end_ns"], 350_000_000u64);
    assert_eq!(j["compressions"], serde_json::json!(["zstd"]));
    let names: Vec<&str> = j["metadata"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["scenario", "model", "run"]);
    assert_eq!(j["metadata"][2]["values"]["status"], "completed");
    assert_eq!(j["attachments"][0]["name"], "quick-release.json");
    assert_eq!(j["attachments"][0]["size"].as_u64().unwrap(), std::fs::metadata(&scen).unwrap().len());

    let o = sedof(dir.path(), &["inspect", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let text = stdout(&o);
    for t in TOPICS {
        assert!(text.contains(t), "{t} missing from\n{text}");
    }
    assert!(text.contains("3501 messages") && text.contains("status = completed"), "{text}");

    // Missing, not MCAP, a directory, cut short: exit 2 with the reason.
    let cut = dir.path().join("cut.mcap");
    let bytes = std::fs::read(&out).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    for (file, says) in [
        (dir.path().join("missing.mcap"), "cannot open"),
        (scen.clone(), "not an MCAP file"),
        (dir.path().to_path_buf(), "directory"),
        (cut, "mcap recover"),
    ] {
        let o = sedof(dir.path(), &["inspect", file.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}: {}", file.display(), stderr(&o));
        assert!(stderr(&o).contains(says), "{}: {}", file.display(), stderr(&o));
    }
}

#[test]
fn a_second_ctrl_c_ends_at_once_and_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("isometric-tetanus.json");
    let out = dir.path().join("long.mcap");
    let csv = dir.path().join("long.csv");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sedof"))
        .current_dir(dir.path())
        .args([
            "run",
            "--encoding",
            "json",
            scen.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ])
        .args(["--set", "duration=1000"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    let pid = child.id();
    let temps = || named_temporaries(dir.path()).len();
    while open_outputs(pid, dir.path()).len() + temps() < 2 {
        assert!(started.elapsed().as_secs() < 60, "the run created no files in 60 s");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it was interrupted");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(100));
    // The second interrupt must reach the process while the first is still finishing the
    // files (two at once would merge into one): stop the process right after the first,
    // send the second while it is stopped, then let it go on.
    let script = format!("kill -INT {pid}; kill -STOP {pid}; sleep 0.1; kill -INT {pid}; sleep 0.1; kill -CONT {pid}");
    let kill = std::process::Command::new("sh").args(["-c", &script]).status();
    assert!(kill.unwrap().success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert_eq!(temps(), 0, "no temporary file left behind");
    // Whatever is at the targets is complete: the first interrupt may have finished it.
    if out.exists() {
        assert_eq!(read(&out).metadata["run"]["status"], "interrupted");
    }
}

#[test]
fn protobuf_is_the_default_with_the_same_channels_and_counts_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("quick-release.json");
    let (pb, js) = (dir.path().join("pb.mcap"), dir.path().join("js.mcap"));
    run_ok(dir.path(), &["run", scen.to_str().unwrap(), "-o", pb.to_str().unwrap()]);
    run_ok(dir.path(), &["run", "--encoding", "json", scen.to_str().unwrap(), "-o", js.to_str().unwrap()]);
    let summary = |p: &Path| mcap::Summary::read(&std::fs::read(p).unwrap()).unwrap().unwrap();
    let (a, b) = (summary(&pb), summary(&js));
    let listing = |s: &mcap::Summary| {
        s.channels
            .values()
            .map(|c| {
                (
                    c.topic.clone(),
                    c.schema.as_ref().unwrap().name.clone(),
                    s.stats.as_ref().unwrap().channel_message_counts[&c.id],
                )
            })
            .collect::<std::collections::BTreeSet<_>>()
    };
    assert_eq!(listing(&a).len(), 8);
    assert_eq!(listing(&a), listing(&b));
    for c in a.channels.values() {
        assert_eq!(
            (c.message_encoding.as_str(), c.schema.as_ref().unwrap().encoding.as_str()),
            ("protobuf", "protobuf")
        );
        if c.topic != "/muscle/scene" {
            assert!(c.metadata["units"].starts_with("{\"t\":\"s\""), "{}", c.topic);
        }
    }
    assert!(std::fs::metadata(&pb).unwrap().len() < std::fs::metadata(&js).unwrap().len());
    let o = sedof(dir.path(), &["inspect", pb.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(text.contains("messages  protobuf / sedof.MuscleState (protobuf)"), "{text}");
    let o = sedof(dir.path(), &["inspect", js.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(text.contains("messages  json / sedof.MuscleState (jsonschema)"), "{text}");
}

//! Protobuf files read back without any protobuf library: the schema of each channel is
//! decoded as a `FileDescriptorSet` by the small wire reader below, every message is
//! decoded with it, and every number is compared with the CSV of the same run bit for
//! bit (an empty CSV cell is an absent optional field). Every compression is read by the
//! `mcap` crate's strict reader.

use sedof_core::problem::quantity::{Channel, QUANTITIES};
use sedof_output::mcap::{Compression, Encoding, McapOptions, SAMPLED_TOPICS};
use std::collections::BTreeMap;

mod common;
use common::{csv, run, write_mcap as write, PROTOCOLS};

/// One decoded protobuf field value.
#[derive(Debug, Clone)]
enum Wire {
    Varint(u64),
    Fixed64(u64),
    Bytes(Vec<u8>),
}

fn varint(b: &[u8], at: &mut usize) -> u64 {
    let mut v = 0u64;
    let mut shift = 0;
    loop {
        let x = b[*at];
        *at += 1;
        v |= u64::from(x & 0x7f) << shift;
        if x < 0x80 {
            return v;
        }
        shift += 7;
    }
}

/// The fields of a message, in wire order.
fn parse(b: &[u8]) -> Vec<(u64, Wire)> {
    let mut out = Vec::new();
    let mut at = 0;
    while at < b.len() {
        let key = varint(b, &mut at);
        let v = match key & 7 {
            0 => Wire::Varint(varint(b, &mut at)),
            1 => {
                let v = u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
                at += 8;
                Wire::Fixed64(v)
            }
            2 => {
                let n = varint(b, &mut at) as usize;
                at += n;
                Wire::Bytes(b[at - n..at].to_vec())
            }
            w => panic!("unexpected wire type {w}"),
        };
        out.push((key >> 3, v));
    }
    out
}

fn bytes(v: &Wire) -> &[u8] {
    match v {
        Wire::Bytes(b) => b,
        other => panic!("not bytes: {other:?}"),
    }
}

fn text(v: &Wire) -> String {
    String::from_utf8(bytes(v).to_vec()).unwrap()
}

fn get(fields: &[(u64, Wire)], n: u64) -> Vec<&Wire> {
    fields.iter().filter(|f| f.0 == n).map(|f| &f.1).collect()
}

/// A field of a message descriptor: name, type, proto3 optional, leading comment.
#[derive(Debug, Clone)]
struct FieldInfo {
    name: String,
    ty: u64,
    optional: bool,
    comment: String,
}

/// The one message of a channel's descriptor set: its full name and fields by number.
fn descriptor(set: &[u8]) -> (String, BTreeMap<u64, FieldInfo>) {
    let files = parse(set);
    assert_eq!(files.len(), 1, "one file per set");
    let file = parse(bytes(&files[0].1));
    assert_eq!(text(get(&file, 12)[0]), "proto3");
    let package = text(get(&file, 2)[0]);
    let messages = get(&file, 4);
    assert_eq!(messages.len(), 1);
    let msg = parse(bytes(messages[0]));
    let name = format!("{package}.{}", text(get(&msg, 1)[0]));
    let mut comments = BTreeMap::new();
    for loc in get(&parse(bytes(get(&file, 9)[0])), 1) {
        let loc = parse(bytes(loc));
        let path: Vec<u64> = {
            let b = bytes(get(&loc, 1)[0]);
            let mut at = 0;
            std::iter::from_fn(|| (at < b.len()).then(|| varint(b, &mut at))).collect()
        };
        comments.insert(path, text(get(&loc, 3)[0]));
    }
    let mut fields = BTreeMap::new();
    for (i, fd) in get(&msg, 2).into_iter().enumerate() {
        let fd = parse(bytes(fd));
        let num = |n| match get(&fd, n).first() {
            Some(Wire::Varint(v)) => Some(*v),
            _ => None,
        };
        let info = FieldInfo {
            name: text(get(&fd, 1)[0]),
            ty: num(5).unwrap(),
            optional: num(17) == Some(1),
            comment: comments[&vec![4, 0, 2, i as u64]].clone(),
        };
        assert_eq!(text(get(&fd, 10)[0]), info.name, "json_name is the field name");
        fields.insert(num(3).unwrap(), info);
    }
    (name, fields)
}

#[test]
fn every_protobuf_number_equals_the_csv_bit_for_bit() {
    let (mut compared, mut absent) = (0usize, 0usize);
    for protocol in PROTOCOLS {
        let (p, vs, report) = run(protocol);
        let (header, rows) = csv(&vs.samples, &report);
        let bytes = write(&p, &vs, &report, &McapOptions::default());
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let mut schemas = BTreeMap::new();
        for c in summary.channels.values() {
            assert_eq!(c.message_encoding, "protobuf");
            let s = c.schema.as_ref().unwrap();
            assert_eq!(s.encoding, "protobuf");
            if c.topic == "/muscle/scene" {
                // Foxglove's own schema (the foxglove crate's descriptor; tested there).
                assert_eq!(s.name, "foxglove.SceneUpdate");
                continue;
            }
            let (name, fields) = descriptor(&s.data);
            assert_eq!(name, s.name);
            // Units: one per field in the metadata, and in every field's comment.
            let units: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&c.metadata["units"]).unwrap();
            assert_eq!(units.len(), fields.len(), "{}", c.topic);
            for f in fields.values() {
                let unit = units[&f.name].as_str().unwrap();
                assert!(f.comment.trim_end().ends_with(&format!(" [{unit}]")), "{}: {}", f.name, f.comment);
            }
            schemas.insert(c.topic.clone(), fields);
        }
        let mut decoded: BTreeMap<String, Vec<BTreeMap<String, Wire>>> = BTreeMap::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let Some(fields) = schemas.get(&m.channel.topic) else { continue };
            let msg = parse(&m.data).into_iter().map(|(n, v)| (fields[&n].name.clone(), v)).collect();
            decoded.entry(m.channel.topic.clone()).or_default().push(msg);
        }
        assert_eq!(decoded["/solver/step"].len(), vs.steps.len());
        assert_eq!(decoded.get("/events").map_or(0, Vec::len), vs.events.len());
        for (ci, c) in Channel::ALL.iter().enumerate() {
            let topic = SAMPLED_TOPICS[ci];
            let msgs = &decoded[topic];
            assert_eq!(msgs.len(), rows.len(), "{topic}");
            for q in QUANTITIES.iter().filter(|q| q.in_channel(*c)) {
                let info = schemas[topic].values().find(|f| f.name == q.name).unwrap();
                assert_eq!(info.ty, 1, "{}: double", q.name);
                assert_eq!(info.optional, matches!(q.read, sedof_core::problem::quantity::Read::Opt(_)));
                let col = header.iter().position(|h| *h == q.header());
                for (k, msg) in msgs.iter().enumerate() {
                    let got = msg.get(q.name).map(|w| match w {
                        Wire::Fixed64(b) => *b,
                        other => panic!("{}: {other:?}", q.name),
                    });
                    let want = match col {
                        Some(i) => (!rows[k][i].is_empty()).then(|| rows[k][i].parse::<f64>().unwrap().to_bits()),
                        None => q.read.value(&vs.samples[k]).map(f64::to_bits),
                    };
                    assert_eq!(got, want, "{topic} {} sample {k}", q.name);
                    compared += usize::from(got.is_some());
                    absent += usize::from(got.is_none());
                }
            }
            if *c == Channel::Protocol {
                let modes: Vec<String> = msgs.iter().map(|m| text(&m["mode"])).collect();
                assert!(modes.iter().all(|m| ["kinematic", "force_clamp", "inertial"].contains(&m.as_str())));
            }
        }
        for (e, msg) in vs.events.iter().zip(&decoded["/events"]) {
            assert_eq!(text(&msg["kind"]), e.kind.as_str());
            assert!(matches!(msg["jump"], Wire::Fixed64(b) if b == e.jump.to_bits()));
        }
        for (s, msg) in vs.steps.iter().zip(&decoded["/solver/step"]) {
            assert!(matches!(msg["h"], Wire::Fixed64(b) if b == s.h.to_bits()));
            assert!(matches!(msg["rhs_evals"], Wire::Varint(n) if n == s.rhs_evals));
            assert_eq!(text(&msg["method"]), s.method.name());
        }
    }
    assert!(compared > 10_000 && absent > 100, "{compared} values compared, {absent} absent");
}

#[test]
fn every_compression_reads_back_and_protobuf_is_smaller_than_json() {
    let (p, vs, report) = run(r#"{"type": "inertial", "length": 0.06, "release": 0.1, "mass": 0.5}"#);
    for compression in Compression::ALL {
        let mut sizes = Vec::new();
        let mut counts = Vec::new();
        for encoding in Encoding::ALL {
            let bytes = write(&p, &vs, &report, &McapOptions { compression, encoding, ..Default::default() });
            let mut per_topic: BTreeMap<String, usize> = BTreeMap::new();
            for m in mcap::MessageStream::new(&bytes).unwrap() {
                let m = m.unwrap();
                assert_eq!(m.channel.message_encoding, encoding.name());
                *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
            }
            sizes.push(bytes.len());
            counts.push(per_topic);
        }
        assert_eq!(counts[0], counts[1], "{compression}: same topics and counts");
        assert!(sizes[0] < sizes[1], "{compression}: protobuf {} vs json {}", sizes[0], sizes[1]);
    }
}

//! The one table of sample quantities drives every output: each entry of
//! `QUANTITIES` is a CSV column (unless it is MCAP-only), a property of the schema of
//! exactly the channels it names (its home, every channel for the time stamp, plus a
//! repeat), and in every CSV row and MCAP message carries the value its reader gives.
//! A quantity added to the table is checked here without touching this file.

use sedof_core::integrate::{self, Sink};
use sedof_core::problem::quantity::{Channel, Home, Read, QUANTITIES};
use sedof_core::problem::{Problem, Sample};
use sedof_output::mcap::{Encoding, McapOptions, McapSink, SAMPLED_TOPICS};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::Cursor;

mod common;
use common::{csv, run, PROTOCOLS};

/// The number written for `key` in the JSON object `msg`, parsed from its text (exactly,
/// as the CSV cells are; `None` if the key is absent).
fn number(msg: &[u8], key: &str) -> Option<f64> {
    let text = std::str::from_utf8(msg).unwrap();
    let at = text.find(&format!("\"{key}\":"))? + key.len() + 3;
    let end = text[at..].find([',', '}']).unwrap() + at;
    Some(text[at..end].parse().unwrap_or_else(|_| panic!("{key} = {}", &text[at..end])))
}

/// The samples written as JSON MCAP (`tests/protobuf.rs` checks the protobuf files): per sampled topic, its schema and its messages.
fn mcap(p: &Problem, samples: &[Sample], report: &integrate::Report) -> BTreeMap<String, (Value, Vec<Vec<u8>>)> {
    let mut sink =
        McapSink::new(Cursor::new(Vec::new()), None, &McapOptions { encoding: Encoding::Json, ..Default::default() })
            .unwrap();
    sink.begin(p.header()).unwrap();
    for s in samples {
        let _ = sink.sample(s).unwrap();
    }
    sink.finish(report).unwrap();
    let bytes = sink.into_kept().expect("the run is kept");
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut out = BTreeMap::new();
    for c in summary.channels.values() {
        let schema = serde_json::from_slice(&c.schema.as_ref().unwrap().data).unwrap();
        out.insert(c.topic.clone(), (schema, Vec::new()));
    }
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        out.get_mut(&m.channel.topic).unwrap().1.push(m.data.to_vec());
    }
    out
}

fn topic(c: Channel) -> &'static str {
    SAMPLED_TOPICS[Channel::ALL.iter().position(|&x| x == c).unwrap()]
}

#[test]
fn every_table_entry_is_in_the_csv_and_its_channels_with_the_same_value() {
    let mut seen_defined = vec![false; QUANTITIES.len()];
    let mut seen_undefined = vec![false; QUANTITIES.len()];
    for protocol in PROTOCOLS {
        let (p, sink, report) = run(protocol);
        let samples = &sink.samples;
        let (header, rows) = csv(samples, &report);
        let files = mcap(&p, samples, &report);
        assert_eq!(rows.len(), samples.len());
        for (qi, q) in QUANTITIES.iter().enumerate() {
            // CSV: a column `name [unit]` exactly when the table says so.
            let col = header.iter().position(|h| *h == q.header());
            assert_eq!(col.is_some(), q.csv, "{}: CSV column", q.name);
            assert!(header.iter().filter(|h| h.starts_with(&format!("{} [", q.name))).count() <= 1);
            // MCAP: a property of exactly the channels it names, typed and described.
            let mut channels = 0;
            for c in Channel::ALL {
                let schema = &files[topic(c)].0;
                let prop = &schema["properties"][q.name];
                assert_eq!(!prop.is_null(), q.in_channel(c), "{} in {}", q.name, topic(c));
                if prop.is_null() {
                    continue;
                }
                channels += 1;
                assert_eq!(prop["type"], "number", "{}", q.name);
                assert_eq!(prop["description"], format!("{} [{}]", q.doc, q.unit), "{}", q.name);
                let required = schema["required"].as_array().unwrap().iter().any(|r| r == q.name);
                assert_eq!(required, matches!(q.read, Read::Num(_)), "{}: required", q.name);
            }
            let want = match (q.home, q.also) {
                (Home::Time, _) => 4,
                (Home::CsvOnly, _) => 0,
                (Home::Mcap(_), None) => 1,
                (Home::Mcap(_), Some(_)) => 2,
            };
            assert_eq!(channels, want, "{}: channels", q.name);
            // Values: the reader's value in every row and every message of its channels.
            for (k, s) in samples.iter().enumerate() {
                let v = q.read.value(s);
                seen_defined[qi] |= v.is_some();
                seen_undefined[qi] |= v.is_none();
                if let Some(i) = col {
                    let cell = &rows[k][i];
                    assert_eq!(cell.parse::<f64>().ok(), v, "{} row {k}: {cell:?}", q.name);
                }
                for c in Channel::ALL.into_iter().filter(|&c| q.in_channel(c)) {
                    let msg = &files[topic(c)].1[k];
                    assert!(serde_json::from_slice::<Value>(msg).is_ok(), "message {k} is JSON");
                    let got = number(msg, q.name);
                    assert_eq!(got, v, "{} in {} message {k}", q.name, topic(c));
                }
            }
        }
    }
    for (qi, q) in QUANTITIES.iter().enumerate() {
        assert!(seen_defined[qi], "{} never defined in these runs", q.name);
        if matches!(q.read, Read::Opt(_)) {
            assert!(seen_undefined[qi], "{} never undefined in these runs", q.name);
        }
    }
}

//! One message of a sedof channel decoded on its own, from the channel's message
//! encoding, schema name and schema bytes: for readers that get a channel's description
//! and its messages apart from any file, such as the clients of `sedof serve` (and its
//! tests). Decoding is the file reader's: protobuf through the schema's descriptor, JSON
//! with exact number parsing, so every number reads back bit for bit.

use super::descriptor::find_message;
use super::mcap_file::json_value;
use serde_json::value::RawValue;
use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// The fields of one message by name, as JSON values (a protobuf message in the schema's
/// field order; a JSON message in its keys' order). `message_encoding` is `protobuf`
/// (`schema` a serialized `FileDescriptorSet` holding `schema_name`) or `json` (the schema
/// is not needed).
pub fn decode_message(
    message_encoding: &str,
    schema_name: &str,
    schema: &[u8],
    data: &[u8],
) -> Result<Map<String, Value>, String> {
    match message_encoding {
        "protobuf" => {
            let desc = find_message(schema, schema_name)?;
            Ok(desc.decode(data)?.into_iter().map(|(n, v)| (n.to_string(), v.to_json())).collect())
        }
        "json" => {
            let map: BTreeMap<String, &RawValue> = serde_json::from_slice(data).map_err(|e| e.to_string())?;
            map.into_iter().map(|(n, raw)| Ok((n, json_value(raw)?.to_json()))).collect()
        }
        other => Err(format!("message encoding `{other}` is not one sedof writes")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcap::{Encoding, McapOptions, McapSink};
    use sedof_core::integrate::{self, Control};
    use sedof_core::problem::Problem;

    /// Every message decoded alone equals the file reader's record of it, in both encodings.
    #[test]
    fn a_message_decoded_alone_is_the_file_readers_record() {
        let text = include_str!("../../../../bench/scenarios/quick-release-1s.json");
        let sc = sedof_core::scenario::Scenario::from_json(text).unwrap().with("duration", 0.25).unwrap();
        let p = Problem::new(&sc).unwrap();
        for encoding in Encoding::ALL {
            let opts = McapOptions { encoding, ..McapOptions::default() };
            let mut sink = McapSink::new(Vec::new(), None, &opts).unwrap();
            integrate::run(&p, &mut sink, &Control::default());
            let buf = sink.into_kept().unwrap();
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("run.mcap");
            std::fs::write(&path, &buf).unwrap();
            let records = super::super::read_messages(&path).unwrap();
            let mut seen: BTreeMap<String, usize> = BTreeMap::new();
            for m in mcap::MessageStream::new(&buf).unwrap() {
                let m = m.unwrap();
                let s = m.channel.schema.as_ref().unwrap();
                if !s.name.starts_with("sedof.") {
                    continue; // the 3D scene is Foxglove's schema, not sedof's flat messages
                }
                let got = decode_message(&m.channel.message_encoding, &s.name, &s.data, &m.data).unwrap();
                let k = seen.entry(m.channel.topic.clone()).or_default();
                let want = &records[&m.channel.topic][*k];
                *k += 1;
                assert_eq!(want.log_time, m.log_time);
                let mut a: Vec<_> = got.into_iter().collect();
                let mut b: Vec<_> = want.fields.clone().into_iter().collect();
                a.sort_by(|x, y| x.0.cmp(&y.0));
                b.sort_by(|x, y| x.0.cmp(&y.0));
                assert_eq!(a, b, "{encoding} {}", m.channel.topic);
            }
            assert!(seen.values().sum::<usize>() > 1000);
        }
        assert!(decode_message("cbor", "x", &[], &[]).unwrap_err().contains("cbor"));
    }
}

//! An MCAP file of `sedof run`, read back. Channels whose schema is sedof's own
//! (`sedof.*`) are decoded: protobuf with the file's descriptors ([`super::descriptor`]),
//! JSON with exact number parsing; other channels (a 3D scene, say) are skipped. The
//! sampled channels are joined sample by sample into columns; units come from the
//! channel's `units` metadata (protobuf) or the `[unit]` at the end of each property's
//! description in the JSON Schema.

use super::descriptor::{find_message, Decoded, MessageDesc};
use super::error::ReadError;
use super::scan::{scan, ChannelRec, ScanError, Scanned};
use super::table::{Column, Record, RunTable, Source};
use crate::mcap::inspect::from_scan;
use crate::mcap::SAMPLED_TOPICS;
use sedof_core::problem::quantity::QUANTITIES;
use serde_json::value::RawValue;
use serde_json::{Map, Value};
use std::collections::{BTreeMap, HashMap};
use std::io::Read;
use std::path::Path;

/// How one channel's messages are decoded: its message type (protobuf) or none (JSON),
/// its fields by name with whether each is text, and its units by field name.
struct Decoder {
    proto: Option<MessageDesc>,
    fields: Vec<(String, bool)>,
    units: BTreeMap<String, String>,
}

/// A channel's decoder, or `None` for a channel that is not sedof's own.
fn decoder(ch: &ChannelRec) -> Result<Option<Decoder>, String> {
    let Some(schema) = ch.schema.as_deref().filter(|s| s.name.starts_with("sedof.")) else {
        return Ok(None);
    };
    match ch.message_encoding.as_str() {
        "protobuf" => {
            let proto = find_message(&schema.data, &schema.name)?;
            let fields = proto.fields.iter().map(|f| (f.name.clone(), f.is_text())).collect();
            let units = match ch.metadata.get("units") {
                Some(u) => serde_json::from_str(u).map_err(|e| format!("its `units` metadata: {e}"))?,
                None => BTreeMap::new(),
            };
            Ok(Some(Decoder { proto: Some(proto), fields, units }))
        }
        "json" => {
            let schema: Value = serde_json::from_slice(&schema.data).map_err(|e| format!("its JSON Schema: {e}"))?;
            let mut units = BTreeMap::new();
            let mut fields = Vec::new();
            if let Some(props) = schema.get("properties").and_then(Value::as_object) {
                for (name, p) in props {
                    fields.push((name.clone(), p.get("type").and_then(Value::as_str) == Some("string")));
                    let d = p.get("description").and_then(Value::as_str).unwrap_or("");
                    if let Some(u) = d.strip_suffix(']').and_then(|d| d.rsplit_once('[')) {
                        units.insert(name.clone(), u.1.to_string());
                    }
                }
            }
            Ok(Some(Decoder { proto: None, fields, units }))
        }
        other => Err(format!("message encoding `{other}` is not one sedof writes")),
    }
}

/// One JSON value as written by sedof: numbers parsed from their text (exact, and `-0`
/// keeps its sign), strings, flags.
pub(super) fn json_value(raw: &RawValue) -> Result<Decoded, String> {
    let text = raw.get();
    Ok(match text {
        "true" => Decoded::Bool(true),
        "false" => Decoded::Bool(false),
        t if t.starts_with('[') => {
            let items: Vec<&RawValue> = serde_json::from_str(t).map_err(|e| e.to_string())?;
            let xs = items
                .iter()
                .map(|r| r.get().parse::<f64>().map_err(|_| format!("`{}` in a list is not a number", r.get())))
                .collect::<Result<_, _>>()?;
            Decoded::Nums(xs)
        }
        t if t.starts_with('"') => Decoded::Str(serde_json::from_str(t).map_err(|e| e.to_string())?),
        t => match t.parse::<u64>() {
            Ok(n) => Decoded::Int(n),
            Err(_) => Decoded::Num(t.parse::<f64>().map_err(|_| format!("`{t}` is not a number"))?),
        },
    })
}

impl Decoder {
    fn decode(&self, data: &[u8]) -> Result<Vec<(String, Decoded)>, String> {
        match &self.proto {
            Some(desc) => Ok(desc.decode(data)?.into_iter().map(|(n, v)| (n.to_string(), v)).collect()),
            None => {
                let map: BTreeMap<String, &RawValue> = serde_json::from_slice(data).map_err(|e| e.to_string())?;
                map.into_iter().map(|(n, raw)| Ok((n, json_value(raw)?))).collect()
            }
        }
    }
}

/// One decoded message.
struct Msg {
    log_time: u64,
    fields: Vec<(String, Decoded)>,
}

/// Position of a column in the CSV's order (quantities it lacks go last, in file order).
fn rank(name: &str) -> usize {
    QUANTITIES.iter().position(|q| q.name == name).unwrap_or(usize::MAX)
}

/// Every sedof message of a file, decoded, by topic and in log-time order, with what the
/// sampled channels say about themselves.
struct Contents {
    by_topic: BTreeMap<String, Vec<Msg>>,
    /// Fields (name, text?) of each sampled channel.
    schemas: BTreeMap<String, Vec<(String, bool)>>,
    /// Units by field name, from the sampled channels.
    units: BTreeMap<String, String>,
    /// Message encoding of the sampled channels, if the file has any.
    encoding: Option<String>,
}

fn contents(path: &Path, input: impl Read, size: Option<u64>) -> Result<(Contents, Scanned), ReadError> {
    let bad = |reason: String| ReadError::invalid(path, reason);
    let mut decoders: HashMap<u16, Option<Decoder>> = HashMap::new();
    let mut by_topic: BTreeMap<String, Vec<Msg>> = BTreeMap::new();
    let mut units: BTreeMap<String, String> = BTreeMap::new();
    let mut schemas: BTreeMap<String, Vec<(String, bool)>> = BTreeMap::new();
    let mut encoding = None;
    let scanned = scan(input, size, |ch, log_time, data| {
        if let std::collections::hash_map::Entry::Vacant(slot) = decoders.entry(ch.id) {
            let d = decoder(ch).map_err(|e| format!("channel {}: {e}", ch.topic))?;
            if let Some(d) = &d {
                if SAMPLED_TOPICS.contains(&ch.topic.as_str()) {
                    for (k, v) in &d.units {
                        units.entry(k.clone()).or_insert_with(|| v.clone());
                    }
                    encoding.get_or_insert_with(|| ch.message_encoding.clone());
                    schemas.insert(ch.topic.clone(), d.fields.clone());
                }
            }
            slot.insert(d);
        }
        let Some(Some(d)) = decoders.get(&ch.id) else { return Ok(()) };
        let n = by_topic.get(&ch.topic).map_or(0, Vec::len);
        let fields = d.decode(data).map_err(|e| format!("message {n} of {}: {e}", ch.topic))?;
        by_topic.entry(ch.topic.clone()).or_default().push(Msg { log_time, fields });
        Ok(())
    })
    .map_err(|e| match e {
        ScanError::Io(source) => ReadError::Io { path: path.to_path_buf(), source },
        e => bad(e.to_string()),
    })?;
    for msgs in by_topic.values_mut() {
        msgs.sort_by_key(|m| m.log_time);
    }
    Ok((Contents { by_topic, schemas, units, encoding }, scanned))
}

fn records(msgs: &[Msg]) -> Vec<Record> {
    msgs.iter()
        .map(|m| Record {
            log_time: m.log_time,
            fields: m.fields.iter().map(|(n, v)| (n.clone(), v.to_json())).collect::<Map<_, _>>(),
        })
        .collect()
}

/// Every message of every sedof channel (`sedof.*` schemas) of any MCAP file sedof wrote
/// (a run, or the sweep of `sedof hill`), by topic, in log-time order.
pub(crate) fn messages(
    path: &Path,
    input: impl Read,
    size: Option<u64>,
) -> Result<BTreeMap<String, Vec<Record>>, ReadError> {
    let (c, _) = contents(path, input, size)?;
    Ok(c.by_topic.iter().map(|(t, msgs)| (t.clone(), records(msgs))).collect())
}

pub(crate) fn read(path: &Path, input: impl Read, size: Option<u64>) -> Result<RunTable, ReadError> {
    let bad = |reason: String| ReadError::invalid(path, reason);
    let (Contents { by_topic, schemas, units, encoding }, scanned) = contents(path, input, size)?;

    let Some(encoding) = encoding else {
        return Err(bad(format!("no sampled sedof channel ({}) in the file", SAMPLED_TOPICS.join(", "))));
    };

    let (columns, texts) = join_sampled(&by_topic, &schemas, &units).map_err(bad)?;
    let channels = by_topic
        .iter()
        .filter(|(t, _)| !SAMPLED_TOPICS.contains(&t.as_str()))
        .map(|(t, msgs)| (t.clone(), records(msgs)))
        .collect();
    let metadata = from_scan(scanned).map_err(bad)?.metadata.into_iter().collect();
    Ok(RunTable { source: Source::Mcap { encoding }, columns, texts, channels, metadata })
}

/// The sampled channels joined into columns (numbers) and text columns: message `k` of
/// every sampled channel is sample `k`; a field repeated on a second channel is taken
/// once, from the first. Every field of the schemas gets its column, even one that no
/// message holds (a quantity undefined for the whole run reads as NaN throughout).
#[allow(clippy::type_complexity)]
fn join_sampled(
    by_topic: &BTreeMap<String, Vec<Msg>>,
    schemas: &BTreeMap<String, Vec<(String, bool)>>,
    units: &BTreeMap<String, String>,
) -> Result<(Vec<Column>, Vec<(String, Vec<String>)>), String> {
    let sampled: Vec<(&str, &Vec<Msg>)> =
        SAMPLED_TOPICS.iter().filter_map(|t| by_topic.get(*t).map(|m| (*t, m))).collect();
    let (first, reference) = sampled[0];
    let n = reference.len();
    for (topic, msgs) in &sampled {
        if msgs.len() != n {
            return Err(format!("{topic} has {} messages but {first} has {n}", msgs.len()));
        }
        if let Some(k) = (0..n).find(|&k| msgs[k].log_time != reference[k].log_time) {
            return Err(format!("message {k} of {topic} is not at the time of message {k} of {first}"));
        }
    }
    let mut columns: Vec<Column> = Vec::new();
    let mut texts: Vec<(String, Vec<String>)> = Vec::new();
    // Where each field goes: (topic that owns it, text?, index in columns or texts).
    let mut slot: HashMap<&str, (&str, bool, usize)> = HashMap::new();
    for (topic, _) in &sampled {
        for (name, is_text) in schemas.get(*topic).map_or(&[][..], Vec::as_slice) {
            if slot.contains_key(name.as_str()) {
                continue;
            }
            let i = if *is_text {
                texts.push((name.clone(), vec![String::new(); n]));
                texts.len() - 1
            } else {
                let unit = units.get(name).cloned().unwrap_or_default();
                columns.push(Column { name: name.clone(), unit, values: vec![f64::NAN; n] });
                columns.len() - 1
            };
            slot.insert(name, (topic, *is_text, i));
        }
    }
    for (topic, msgs) in &sampled {
        for (k, m) in msgs.iter().enumerate() {
            for (name, v) in &m.fields {
                let Some(&(owner, is_text, i)) = slot.get(name.as_str()) else {
                    return Err(format!("message {k} of {topic} has field {name}, which its schema lacks"));
                };
                if owner != *topic {
                    continue;
                }
                match (v, is_text) {
                    (Decoded::Str(s), true) => texts[i].1[k] = s.clone(),
                    (Decoded::Num(x), false) => columns[i].values[k] = *x,
                    (Decoded::Int(x), false) => columns[i].values[k] = *x as f64,
                    (Decoded::Bool(b), false) => columns[i].values[k] = f64::from(u8::from(*b)),
                    (v, _) => return Err(format!("message {k} of {topic}: field {name} has the wrong type ({v:?})")),
                }
            }
        }
    }
    columns.sort_by_key(|c| rank(&c.name));
    Ok((columns, texts))
}

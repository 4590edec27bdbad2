//! One run held in memory for streaming and seeking: the channels and messages of the
//! MCAP file `sedof run` writes for the same scenario and encoding.
//!
//! The run goes through the MCAP sink itself ([`McapSink`] on an in-memory buffer), and
//! the file is read back into channels and messages. So the server advertises exactly
//! the file's channel list (topics, schema names, schemas, encodings, channel metadata)
//! and streams exactly its message bytes: there is one channel list and one encoder
//! path, and a channel added to the file (say `/run/info`) appears in the server with
//! nothing to change here. The message bytes are those of Eqs. 1-8 and 26-30 of the
//! paper as the sink encodes them (see `sedof_output::mcap`).
//!
//! Memory: the messages of one run, at most [`SAMPLE_CAP`] samples (about 430 bytes a
//! sample in protobuf, 1.1 KiB in JSON, plus 24 bytes of index per message), and, while
//! it is recorded, the zstd-compressed file.

use crate::error::ServeError;
use sedof_core::integrate::{self, Control};
use sedof_core::problem::Problem;
use sedof_core::scenario::Scenario;
use sedof_output::mcap::{Encoding, McapOptions, McapSink, ScenarioFile};
use std::collections::BTreeMap;
use std::ops::Range;

/// The most output samples one run may have: a longer run is refused (with a status
/// message naming this number) rather than cut.
pub const SAMPLE_CAP: u64 = 1_000_000;

/// A channel of the recorded file, as the MCAP file describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// Topic (`/muscle/state`, ...).
    pub topic: String,
    /// Schema name (`sedof.MuscleState`).
    pub schema_name: String,
    /// Schema encoding (`protobuf` or `jsonschema`).
    pub schema_encoding: String,
    /// Schema bytes (a `FileDescriptorSet` or a JSON Schema).
    pub schema: Vec<u8>,
    /// Message encoding (`protobuf` or `json`).
    pub message_encoding: String,
    /// Channel metadata (the `units` map of protobuf channels).
    pub metadata: BTreeMap<String, String>,
}

/// One message: which channel, its log time and where its bytes are.
#[derive(Debug, Clone, Copy)]
struct Entry {
    channel: u32,
    log_time: u64,
    start: usize,
    len: usize,
}

/// A recorded run: channels in file order, messages sorted by log time (stable, so
/// every channel keeps its own order).
#[derive(Debug)]
pub struct Recording {
    channels: Vec<ChannelInfo>,
    entries: Vec<Entry>,
    bytes: Vec<u8>,
    /// Output samples of the run.
    pub samples: u64,
    /// `Some(message)` when the run stopped early (solver failure, interrupt): the
    /// samples before it are kept, as in the file.
    pub failure: Option<String>,
    /// Simulation time of the last message, in ns.
    pub end_ns: u64,
    /// Wall-clock seconds the simulation took.
    pub wall_s: f64,
}

/// A message as streamed: channel index (into [`Recording::channels`]), log time in ns
/// and bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Message<'a> {
    /// Index of the channel in [`Recording::channels`].
    pub channel: usize,
    /// Simulation time in ns.
    pub log_time: u64,
    /// The encoded message.
    pub data: &'a [u8],
}

impl Recording {
    /// Simulates `scenario` into memory, through the MCAP sink with `encoding`;
    /// `file` is the scenario file attached to the MCAP file, as `sedof run` attaches it.
    /// A run longer than [`SAMPLE_CAP`] samples is refused before it starts.
    pub fn record(
        scenario: &Scenario,
        file: Option<ScenarioFile<'_>>,
        encoding: Encoding,
        control: &Control,
    ) -> Result<Self, ServeError> {
        let samples = scenario.sample_count();
        if samples > SAMPLE_CAP {
            return Err(ServeError::TooLong { samples, cap: SAMPLE_CAP });
        }
        let problem = Problem::new(scenario).map_err(|e| ServeError::Problem(e.to_string()))?;
        let opts = McapOptions { encoding, ..McapOptions::default() };
        let mut sink = McapSink::new(Vec::new(), file, &opts)?;
        let report = integrate::run(&problem, &mut sink, control);
        let failure = report.outcome.as_ref().err().map(ToString::to_string);
        let Some(buf) = sink.into_kept() else {
            return Err(ServeError::Empty(failure.unwrap_or_default()));
        };
        let mut rec = Self::read(&buf)?;
        rec.samples = report.samples;
        rec.failure = failure;
        rec.wall_s = report.wall_time_s;
        Ok(rec)
    }

    /// The channels and messages of an MCAP file.
    fn read(buf: &[u8]) -> Result<Self, ServeError> {
        let mut channels = Vec::new();
        let mut index: BTreeMap<u16, u32> = BTreeMap::new();
        // The channels in id order (the order the sink added them), messages or not.
        if let Some(summary) = mcap::Summary::read(buf)? {
            let mut ids: Vec<&u16> = summary.channels.keys().collect();
            ids.sort();
            for id in ids {
                index.insert(*id, channels.len() as u32);
                channels.push(info(&summary.channels[id]));
            }
        }
        let mut entries = Vec::new();
        let mut bytes = Vec::new();
        for m in mcap::MessageStream::new(buf)? {
            let m = m?;
            let channel = match index.get(&m.channel.id) {
                Some(&k) => k,
                None => {
                    index.insert(m.channel.id, channels.len() as u32);
                    channels.push(info(&m.channel));
                    channels.len() as u32 - 1
                }
            };
            entries.push(Entry { channel, log_time: m.log_time, start: bytes.len(), len: m.data.len() });
            bytes.extend_from_slice(&m.data);
        }
        entries.sort_by_key(|e| e.log_time);
        let end_ns = entries.last().map_or(0, |e| e.log_time);
        Ok(Recording { channels, entries, bytes, samples: 0, failure: None, end_ns, wall_s: 0.0 })
    }

    /// The channels, in the file's order.
    pub fn channels(&self) -> &[ChannelInfo] {
        &self.channels
    }

    /// Number of messages.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when the run has no message.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The `k`-th message in log-time order.
    pub fn message(&self, k: usize) -> Message<'_> {
        let e = self.entries[k];
        Message { channel: e.channel as usize, log_time: e.log_time, data: &self.bytes[e.start..e.start + e.len] }
    }

    /// Index of the first message at or after `t_ns` (the length when there is none).
    pub fn first_at(&self, t_ns: u64) -> usize {
        self.entries.partition_point(|e| e.log_time < t_ns)
    }

    /// The messages with indexes in `r`.
    pub fn messages(&self, r: Range<usize>) -> impl Iterator<Item = Message<'_>> {
        r.map(|k| self.message(k))
    }
}

fn info(ch: &mcap::Channel<'_>) -> ChannelInfo {
    let (schema_name, schema_encoding, schema) = match &ch.schema {
        Some(s) => (s.name.clone(), s.encoding.clone(), s.data.to_vec()),
        None => (String::new(), String::new(), Vec::new()),
    };
    ChannelInfo {
        topic: ch.topic.clone(),
        schema_name,
        schema_encoding,
        schema,
        message_encoding: ch.message_encoding.clone(),
        metadata: ch.metadata.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(duration: f64) -> Scenario {
        let text = include_str!("../../../scenarios/quick-release.json");
        Scenario::from_json(text).unwrap().with("duration", duration).unwrap()
    }

    #[test]
    fn a_recording_holds_the_files_channels_and_sorted_messages() {
        for encoding in Encoding::ALL {
            let rec = Recording::record(&scenario(0.25), None, encoding, &Control::default()).unwrap();
            let topics: Vec<&str> = rec.channels().iter().map(|c| c.topic.as_str()).collect();
            assert_eq!(topics, sedof_output::mcap::TOPICS, "{encoding}");
            assert!(rec.channels().iter().all(|c| c.message_encoding == encoding.name()));
            assert_eq!(rec.samples, scenario(0.25).sample_count());
            assert!(rec.len() as u64 > 4 * rec.samples);
            let times: Vec<u64> = rec.messages(0..rec.len()).map(|m| m.log_time).collect();
            assert!(times.windows(2).all(|w| w[0] <= w[1]));
            assert_eq!(rec.first_at(0), 0);
            assert_eq!(rec.first_at(rec.end_ns + 1), rec.len());
            let k = rec.first_at(rec.end_ns / 2);
            assert!(rec.message(k).log_time >= rec.end_ns / 2 && rec.message(k - 1).log_time < rec.end_ns / 2);
        }
    }

    #[test]
    fn a_run_beyond_the_cap_is_refused_before_it_starts() {
        let sc = scenario(0.35).with("output.rate", 1e7).unwrap();
        let err = Recording::record(&sc, None, Encoding::Protobuf, &Control::default()).unwrap_err();
        assert!(matches!(err, ServeError::TooLong { cap: SAMPLE_CAP, .. }), "{err}");
        assert!(err.to_string().contains("1000000"), "{err}");
    }
}

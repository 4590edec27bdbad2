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
//! Memory: the file is written without compression into a buffer that counts its bytes
//! against [`Budget::max_bytes`] (every channel counts, `/solver/step` included); the
//! run is stopped when it reaches the limit, and refused before it starts when its
//! samples alone would pass it. The messages are then indexed in place (24 bytes per
//! message), not copied, so one run takes its file's size plus the index.

use crate::error::ServeError;
use sedof_core::integrate::{self, Control};
use sedof_core::problem::Problem;
use sedof_core::scenario::Scenario;
use sedof_output::mcap::{Compression, Encoding, McapOptions, McapSink, ScenarioFile};
use sedof_output::Destination;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{self, Write};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The most output samples one run may have: a longer run is refused (with a status
/// message naming this number) rather than cut.
pub const SAMPLE_CAP: u64 = 1_000_000;

/// The fewest bytes one output sample takes in the file, by encoding: the four sampled
/// channels (`/muscle/state`, `/muscle/forces`, `/muscle/energy`, `/protocol`) with their
/// record headers; measured on `quick-release`, 536 bytes a sample in protobuf and 1015 in
/// JSON (`/solver/step` and the scene not counted), taken lower for fields a run leaves
/// out. A run whose samples alone pass the byte limit is refused before it starts.
const MIN_SAMPLE_BYTES: [(Encoding, u64); 2] = [(Encoding::Protobuf, 400), (Encoding::Json, 800)];

/// Topics with one message per output sample: the ones `display_stride` thins.
use sedof_output::mcap::SAMPLED_TOPICS as SAMPLED;

/// What one recording may take.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Bytes of the recorded file, every channel counted (`--max-run-mb`).
    pub max_bytes: u64,
    /// Keep every `display_stride`-th sample of the sampled channels (1: all).
    pub display_stride: u64,
}

impl Budget {
    /// No byte limit beyond the sample cap, every sample kept.
    pub const UNLIMITED: Budget = Budget { max_bytes: u64::MAX, display_stride: 1 };
}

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
    /// The uncompressed MCAP file (message bytes are read in place) and the bytes of
    /// messages that were not (none for an uncompressed file).
    file: Vec<u8>,
    extra: Vec<u8>,
    /// Output samples of the run.
    pub samples: u64,
    /// `Some(message)` when the run stopped early (solver failure, interrupt, a limit):
    /// the samples before it are kept, as in the file.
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

/// The in-memory file: counts its bytes and raises `over` (and the run's cancel flag)
/// once past the limit. Writes never fail, so the sink keeps what was recorded.
struct Counted {
    buf: Vec<u8>,
    limit: u64,
    over: Arc<AtomicBool>,
    cancel: Option<Arc<AtomicBool>>,
}

impl Write for Counted {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        // Grow by at most 64 MiB at a time: doubling would reserve up to twice the limit.
        if self.buf.len() + b.len() > self.buf.capacity() {
            let step = self.buf.capacity().clamp(1 << 20, 64 << 20);
            self.buf.reserve_exact(step.max(b.len()));
        }
        self.buf.extend_from_slice(b);
        if self.buf.len() as u64 > self.limit && !self.over.swap(true, Ordering::SeqCst) {
            if let Some(c) = &self.cancel {
                c.store(true, Ordering::SeqCst);
            }
        }
        Ok(b.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Destination for Counted {
    type Kept = Vec<u8>;
    fn keep(self) -> io::Result<Vec<u8>> {
        Ok(self.buf)
    }
}

fn mb(bytes: u64) -> String {
    format!("{} MB", bytes / 1_000_000)
}

impl Recording {
    /// Simulates `scenario` into memory, through the MCAP sink with `encoding`;
    /// `file` is the scenario file attached to the MCAP file, as `sedof run` attaches it.
    /// A run longer than [`SAMPLE_CAP`] samples, or whose samples alone would pass
    /// `budget.max_bytes`, is refused before it starts; one that passes the byte limit
    /// while it runs stops there (its samples so far are kept, `failure` says why).
    /// `control.cancel` is raised when the byte limit is reached.
    pub fn record(
        scenario: &Scenario,
        file: Option<ScenarioFile<'_>>,
        encoding: Encoding,
        control: &Control,
        budget: Budget,
    ) -> Result<Self, ServeError> {
        let problem = Self::check(scenario, encoding, budget)?;
        let opts = McapOptions { encoding, compression: Compression::None, ..McapOptions::default() };
        let over = Arc::new(AtomicBool::new(false));
        let out =
            Counted { buf: Vec::new(), limit: budget.max_bytes, over: over.clone(), cancel: control.cancel.clone() };
        let mut sink = McapSink::new(out, file, &opts)?;
        let report = integrate::run(&problem, &mut sink, control);
        let mut failure = report.outcome.as_ref().err().map(ToString::to_string);
        // The sink's writer thread may still be writing when the run returns: look at the
        // limit once the file is complete.
        let kept = sink.into_kept();
        if over.load(Ordering::SeqCst) {
            failure = Some(format!(
                "stopped at the --max-run-mb limit of {} after {} samples (every channel counted)",
                mb(budget.max_bytes),
                report.samples
            ));
        }
        let Some(buf) = kept else {
            return Err(ServeError::Empty(failure.unwrap_or_default()));
        };
        let rate = scenario.output().rate;
        let mut rec = Self::read(buf, |topic, t| {
            budget.display_stride <= 1
                || !SAMPLED.contains(&topic)
                || (((t as f64) * 1e-9 * rate).round() as u64).is_multiple_of(budget.display_stride)
        })?;
        rec.samples = report.samples;
        rec.failure = failure;
        rec.wall_s = report.wall_time_s;
        Ok(rec)
    }

    /// What [`Recording::record`] refuses before it starts: more than [`SAMPLE_CAP`]
    /// samples, samples that alone pass `budget.max_bytes`, a problem that cannot be set
    /// up. The problem, when there is none.
    pub fn check(scenario: &Scenario, encoding: Encoding, budget: Budget) -> Result<Problem, ServeError> {
        let samples = scenario.sample_count();
        if samples > SAMPLE_CAP {
            return Err(ServeError::TooLong { samples, cap: SAMPLE_CAP });
        }
        let per_sample = MIN_SAMPLE_BYTES.iter().find(|(e, _)| *e == encoding).map_or(0, |(_, b)| *b);
        if samples.saturating_mul(per_sample) > budget.max_bytes {
            return Err(ServeError::TooBig {
                samples,
                at_least: samples.saturating_mul(per_sample),
                limit: budget.max_bytes,
            });
        }
        Problem::new(scenario).map_err(|e| ServeError::Problem(e.to_string()))
    }

    /// The channels and messages of an MCAP file; messages for which `keep(topic,
    /// log_time)` is false are left out.
    fn read(file: Vec<u8>, keep: impl Fn(&str, u64) -> bool) -> Result<Self, ServeError> {
        let mut channels = Vec::new();
        let mut index: BTreeMap<u16, u32> = BTreeMap::new();
        // The sink always writes a summary with the chunk indexes: the chunks are read
        // through them (in place, where uncompressed), channels in id order (the order the
        // sink added them), messages or not.
        let summary = mcap::Summary::read(&file)?.ok_or(mcap::McapError::BadIndex)?;
        let mut ids: Vec<&u16> = summary.channels.keys().collect();
        ids.sort();
        for id in ids {
            index.insert(*id, channels.len() as u32);
            channels.push(info(&summary.channels[id]));
        }
        let mut entries = Vec::new();
        let mut extra: Vec<u8> = Vec::new();
        let base = file.as_ptr() as usize;
        let mut push = |channel_id: u16, log_time: u64, data: Cow<'_, [u8]>| -> Result<(), ServeError> {
            let Some(&channel) = index.get(&channel_id) else { return Err(mcap::McapError::BadIndex.into()) };
            if !keep(&channels[channel as usize].topic, log_time) {
                return Ok(());
            }
            // A message of an uncompressed chunk is a slice of the file, found by its
            // offset; anything else is copied (an offset past the file's end).
            let (start, len) = match data {
                Cow::Borrowed(d) => (d.as_ptr() as usize - base, d.len()),
                Cow::Owned(d) => {
                    extra.extend_from_slice(&d);
                    (file.len() + extra.len() - d.len(), d.len())
                }
            };
            entries.push(Entry { channel, log_time, start, len });
            Ok(())
        };
        for chunk in &summary.chunk_indexes {
            if chunk.compression.is_empty() {
                for (channel_id, log_time, data) in raw_messages(&file, chunk).ok_or(mcap::McapError::BadIndex)? {
                    push(channel_id, log_time, Cow::Borrowed(data))?;
                }
            } else {
                for m in summary.stream_chunk(&file, chunk)? {
                    let m = m?;
                    push(m.channel.id, m.log_time, m.data)?;
                }
            }
        }
        entries.sort_by_key(|e| e.log_time);
        let end_ns = entries.last().map_or(0, |e| e.log_time);
        Ok(Recording { channels, entries, file, extra, samples: 0, failure: None, end_ns, wall_s: 0.0 })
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

    /// Bytes this recording holds (file, copied messages and index).
    pub fn bytes(&self) -> usize {
        self.file.len() + self.extra.len() + self.entries.len() * std::mem::size_of::<Entry>()
    }

    /// The `k`-th message in log-time order.
    pub fn message(&self, k: usize) -> Message<'_> {
        let e = self.entries[k];
        let data = if e.start < self.file.len() {
            &self.file[e.start..e.start + e.len]
        } else {
            let s = e.start - self.file.len();
            &self.extra[s..s + e.len]
        };
        Message { channel: e.channel as usize, log_time: e.log_time, data }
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

/// The messages of an uncompressed chunk, read in place: `(channel id, log time, data)`.
/// Layout (MCAP spec): the chunk record is opcode, length, then start and end time,
/// uncompressed size, CRC, compression (a string), the records' length and the records;
/// a message record (opcode 0x05) is channel id (u16), sequence (u32), log and publish
/// time (u64) and its data. `None` when the bytes do not have that layout.
fn raw_messages<'a>(file: &'a [u8], chunk: &mcap::records::ChunkIndex) -> Option<Vec<(u16, u64, &'a [u8])>> {
    let start = usize::try_from(chunk.chunk_start_offset).ok()?;
    let len = usize::try_from(chunk.chunk_length).ok()?;
    let rec = file.get(start..start.checked_add(len)?)?;
    let u32_at = |b: &[u8], i: usize| Some(u32::from_le_bytes(b.get(i..i + 4)?.try_into().ok()?));
    let u64_at = |b: &[u8], i: usize| Some(u64::from_le_bytes(b.get(i..i + 8)?.try_into().ok()?));
    // opcode (1) + length (8) + start, end, size (24) + crc (4), then the compression string.
    let name_len = u32_at(rec, 37)? as usize;
    let at = 41 + name_len;
    let records_len = usize::try_from(u64_at(rec, at)?).ok()?;
    let mut records = rec.get(at + 8..at + 8 + records_len)?;
    let mut out = Vec::new();
    while !records.is_empty() {
        let op = *records.first()?;
        let body_len = usize::try_from(u64_at(records, 1)?).ok()?;
        let body = records.get(9..9 + body_len)?;
        if op == 0x05 {
            let channel = u16::from_le_bytes(body.get(0..2)?.try_into().ok()?);
            out.push((channel, u64_at(body, 6)?, body.get(22..)?));
        }
        records = &records[9 + body_len..];
    }
    Some(out)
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
            let rec =
                Recording::record(&scenario(0.25), None, encoding, &Control::default(), Budget::UNLIMITED).unwrap();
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
        let err = Recording::record(&sc, None, Encoding::Protobuf, &Control::default(), Budget::UNLIMITED).unwrap_err();
        assert!(matches!(err, ServeError::TooLong { cap: SAMPLE_CAP, .. }), "{err}");
        assert!(err.to_string().contains("1000000"), "{err}");
    }
    /// Bytes of the sampled channels' messages, with their 31-byte message record headers
    /// (opcode, length, channel, sequence, two times), per sample.
    fn sampled_bytes_per_sample(rec: &Recording) -> f64 {
        let sampled: Vec<bool> = rec.channels().iter().map(|c| SAMPLED.contains(&c.topic.as_str())).collect();
        let bytes: usize = rec.messages(0..rec.len()).filter(|m| sampled[m.channel]).map(|m| m.data.len() + 31).sum();
        bytes as f64 / rec.samples as f64
    }

    #[test]
    fn the_up_front_byte_estimate_is_a_lower_bound_and_a_run_stops_at_the_byte_limit() {
        for (encoding, min) in MIN_SAMPLE_BYTES {
            let sc = scenario(0.35);
            let full = Recording::record(&sc, None, encoding, &Control::default(), Budget::UNLIMITED).unwrap();
            let per_sample = sampled_bytes_per_sample(&full);
            assert!(full.extra.is_empty(), "uncompressed chunks are read in place");
            assert!(per_sample >= min as f64, "{encoding}: {per_sample} < {min}");
            assert!(full.failure.is_none());
            // Refused up front: the samples alone pass the limit.
            let tight = Budget { max_bytes: full.samples * min - 1, display_stride: 1 };
            let e = Recording::record(&sc, None, encoding, &Control::default(), tight).unwrap_err();
            assert!(matches!(e, ServeError::TooBig { .. }) && e.to_string().contains("--max-run-mb"), "{e}");
            // Not predictable: stopped on the way, the samples so far kept.
            let limit = (full.samples * min + full.bytes() as u64) / 2;
            let cancel = Arc::new(AtomicBool::new(false));
            let control = Control { cancel: Some(cancel.clone()) };
            let part = Recording::record(&sc, None, encoding, &control, Budget { max_bytes: limit, display_stride: 1 })
                .unwrap();
            let why = part.failure.as_deref().unwrap();
            assert!(why.starts_with("stopped at the --max-run-mb limit"), "{why}");
            // (This run is faster than its writer thread, so it may get to its end before
            // the limit is seen; a long run stops within a batch of the limit.)
            assert!(part.samples > 0 && part.samples <= full.samples, "{} of {}", part.samples, full.samples);
            assert!(cancel.load(Ordering::SeqCst), "the run was told to stop");
            assert!(part.bytes() <= full.bytes());
        }
    }

    #[test]
    fn the_display_stride_thins_the_sampled_channels_only() {
        let sc = scenario(0.35);
        let all = Recording::record(&sc, None, Encoding::Protobuf, &Control::default(), Budget::UNLIMITED).unwrap();
        let thin = Recording::record(
            &sc,
            None,
            Encoding::Protobuf,
            &Control::default(),
            Budget { max_bytes: u64::MAX, display_stride: 200 },
        )
        .unwrap();
        let count = |rec: &Recording, topic: &str| {
            let k = rec.channels().iter().position(|c| c.topic == topic).unwrap();
            rec.messages(0..rec.len()).filter(|m| m.channel == k).count()
        };
        // 3501 samples at 10 kHz; every 200th: t = 0, 0.02, ..., 0.34 s.
        assert_eq!(count(&all, "/muscle/forces"), 3501);
        assert_eq!(count(&thin, "/muscle/forces"), 18);
        for topic in ["/solver/step", "/events", "/run/info", "/muscle/scene"] {
            assert_eq!(count(&thin, topic), count(&all, topic), "{topic}");
        }
    }
}

//! A small MCAP file of JSON channels written from one thread, for records that are not
//! a single run (the sweep file of `sedof hill`): channels with JSON-Schema schemas,
//! messages handed over as JSON bytes, metadata; chunked and compressed like the run
//! files, through the same [`RecordWriter`].
//!
//! Messages go into one chunk at a time; a chunk is sealed (CRC, one-shot compression)
//! and written once its records reach the chunk size, and the last one at
//! [`JsonMcap::finish`]. Nothing depends on timing, so the same messages always give
//! the same bytes.

use super::chosen::Writer;
use super::chunk::{ChunkBuf, Packer, SLOTS};
use super::writer::{ChannelDef, RecordWriter};
use super::McapOptions;
use std::collections::BTreeMap;
use std::io::{self, Write};

/// A channel of a [`JsonMcap`] file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JsonChannel {
    slot: usize,
    id: u16,
}

/// An MCAP file of JSON messages being written.
pub struct JsonMcap<W: Write> {
    file: Writer<W>,
    opts: McapOptions,
    chunk: ChunkBuf,
    packer: Packer,
    /// Next sequence number per channel slot.
    seq: [u32; SLOTS],
    channels: usize,
}

impl<W: Write> std::fmt::Debug for JsonMcap<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JsonMcap").field("channels", &self.channels).finish_non_exhaustive()
    }
}

impl<W: Write> JsonMcap<W> {
    /// Starts the file; `library` is the header's writer name.
    pub fn new(out: W, library: &str, opts: &McapOptions) -> io::Result<Self> {
        let chunk_size = opts.chunk_size.clamp(1 << 10, 1 << 26) as usize;
        Ok(JsonMcap {
            file: Writer::start(out, library)?,
            opts: McapOptions { chunk_size: chunk_size as u64, ..*opts },
            chunk: ChunkBuf::with_capacity(chunk_size + (64 << 10)),
            packer: Packer::default(),
            seq: [0; SLOTS],
            channels: 0,
        })
    }

    /// Adds a channel `topic` whose messages are JSON objects following the JSON Schema
    /// `schema` (named `schema_name`). At most six channels.
    pub fn channel(&mut self, topic: &str, schema_name: &str, schema: &serde_json::Value) -> io::Result<JsonChannel> {
        let data = serde_json::to_vec(schema).map_err(io::Error::other)?;
        let none = BTreeMap::new();
        let id = self.file.channel(&ChannelDef {
            topic,
            schema_name,
            schema_encoding: "jsonschema",
            schema: &data,
            message_encoding: "json",
            metadata: &none,
        })?;
        let slot = self.channels;
        self.channels += 1;
        Ok(JsonChannel { slot, id })
    }

    /// Writes a metadata record.
    pub fn metadata(&mut self, name: &str, m: &BTreeMap<String, String>) -> io::Result<()> {
        self.file.metadata(name, m)
    }

    /// Adds one message (the JSON bytes `data`) on `ch` at log time = publish time
    /// `time_ns`.
    pub fn message(&mut self, ch: JsonChannel, time_ns: u64, data: &[u8]) -> io::Result<()> {
        let seq = &mut self.seq[ch.slot];
        self.chunk.message(ch.slot, ch.id, *seq, time_ns, |out| out.extend_from_slice(data));
        *seq = seq.wrapping_add(1);
        if self.chunk.records.len() as u64 >= self.opts.chunk_size {
            self.write_chunk()?;
        }
        Ok(())
    }

    fn write_chunk(&mut self) -> io::Result<()> {
        self.chunk.seal(self.opts.compression, &mut self.packer)?;
        self.file.chunk(&self.chunk)?;
        self.chunk.clear();
        Ok(())
    }

    /// Writes the last chunk, the summary and the footer; hands the output back.
    pub fn finish(mut self) -> io::Result<W> {
        self.write_chunk()?;
        self.file.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcap::Compression;
    use serde_json::json;

    #[test]
    fn messages_metadata_and_chunks_read_back_with_the_strict_reader() {
        for compression in Compression::ALL {
            let opts = McapOptions {
                compression,
                chunk_size: 4 << 10,
                record_timing: false,
                encoding: crate::mcap::Encoding::Json,
            };
            let mut f = JsonMcap::new(std::io::Cursor::new(Vec::new()), "test", &opts).unwrap();
            let schema = json!({"type": "object", "properties": {"k": {"type": "integer"}}});
            let a = f.channel("/a", "A", &schema).unwrap();
            let b = f.channel("/b", "B", &schema).unwrap();
            f.metadata("m", &BTreeMap::from([("x".to_string(), "1".to_string())])).unwrap();
            for k in 0..1000u64 {
                let ch = if k % 4 == 0 { b } else { a };
                f.message(ch, 1000 * k, format!("{{\"k\":{k}}}").as_bytes()).unwrap();
            }
            let bytes = f.finish().unwrap().into_inner();
            let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
            assert!(summary.chunk_indexes.len() > 3, "{compression}: {} chunks", summary.chunk_indexes.len());
            let stats = summary.stats.unwrap();
            assert_eq!(stats.message_count, 1000);
            assert_eq!(stats.channel_message_counts.values().copied().collect::<Vec<_>>(), [750, 250]);
            let mut n = 0u64;
            let (mut seq_a, mut seq_b) = (0, 0);
            for m in mcap::MessageStream::new(&bytes).unwrap() {
                let m = m.unwrap();
                assert_eq!(m.log_time, 1000 * n, "{compression}");
                assert_eq!(m.data.as_ref(), format!("{{\"k\":{n}}}").as_bytes());
                let seq = if m.channel.topic == "/b" { &mut seq_b } else { &mut seq_a };
                assert_eq!(m.sequence, *seq);
                *seq += 1;
                n += 1;
            }
            assert_eq!(n, 1000);
            let meta = mcap::read::LinearReader::new(&bytes).unwrap().filter_map(|r| match r.unwrap() {
                mcap::records::Record::Metadata(m) => Some(m),
                _ => None,
            });
            assert_eq!(meta.map(|m| m.metadata["x"].clone()).collect::<Vec<_>>(), ["1"]);
        }
    }

    #[test]
    fn a_seventh_channel_is_refused_by_name() {
        let mut f = JsonMcap::new(Vec::new(), "test", &McapOptions::default()).unwrap();
        let schema = json!({"type": "object"});
        for k in 0..SLOTS {
            f.channel(&format!("/c{k}"), "C", &schema).unwrap();
        }
        let err = f.channel("/seventh", "C", &schema).unwrap_err().to_string();
        assert!(err.contains("/seventh") && err.contains(&format!("at most {SLOTS}")), "{err}");
    }
}

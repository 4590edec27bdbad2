//! The file around the chunks: header, schemas and channels, metadata and attachment
//! records, chunks with their message indexes, and at the end the summary section
//! (schemas, channels, statistics, chunk, attachment and metadata indexes), the summary
//! offsets and the footer. Writes go straight through (no seeking): a chunk is written
//! only once it is sealed, so every length is known.
//!
//! CRCs: the data section's (every byte from the leading magic to the last record before
//! Data End), each chunk's (of its uncompressed records), the attachment's, and the
//! summary's (from the summary start through the footer's `summary_offset_start`).

use super::chunk::{ChunkBuf, SLOTS};
use super::record::{self, ChunkHead, ChunkIndex, Placed, Statistics};
use super::writer::{ChannelDef, RecordWriter};
use std::collections::BTreeMap;
use std::io::{self, Write};

/// A channel as the summary repeats it: id, schema id, topic, message encoding, metadata.
type ChannelRow = (u16, u16, String, String, BTreeMap<String, String>);

/// An MCAP file being written.
pub(crate) struct FileWriter<W: Write> {
    out: W,
    /// Bytes written so far.
    pos: u64,
    /// CRC of the data section so far.
    crc: crc32fast::Hasher,
    /// Scratch buffer for records.
    buf: Vec<u8>,
    schemas: Vec<(u16, String, String, Vec<u8>)>,
    channels: Vec<ChannelRow>,
    /// Channel id of each slot.
    slot_ids: [u16; SLOTS],
    chunk_indexes: Vec<ChunkIndex>,
    attachments: Vec<Placed>,
    metadata: Vec<Placed>,
    stats: Statistics,
}

impl<W: Write> FileWriter<W> {
    /// Writes `self.buf` to the data section.
    fn flush_buf(&mut self) -> io::Result<()> {
        self.crc.update(&self.buf);
        self.out.write_all(&self.buf)?;
        self.pos += self.buf.len() as u64;
        self.buf.clear();
        Ok(())
    }

    /// Writes bytes of the data section.
    fn data(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.crc.update(bytes);
        self.out.write_all(bytes)?;
        self.pos += bytes.len() as u64;
        Ok(())
    }
}

impl<W: Write> RecordWriter for FileWriter<W> {
    type Out = W;

    /// Writes the magic and the header record.
    fn start(out: W, library: &str) -> io::Result<Self> {
        let mut f = FileWriter {
            out,
            pos: 0,
            crc: crc32fast::Hasher::new(),
            buf: Vec::with_capacity(4096),
            schemas: Vec::new(),
            channels: Vec::new(),
            slot_ids: [0; SLOTS],
            chunk_indexes: Vec::new(),
            attachments: Vec::new(),
            metadata: Vec::new(),
            stats: Statistics::default(),
        };
        f.buf.extend_from_slice(record::MAGIC);
        record::header(&mut f.buf, "", library);
        f.flush_buf()?;
        Ok(f)
    }

    /// Adds a schema and a channel using it; the `k`-th channel is chunk slot `k`, id `k + 1`.
    fn channel(&mut self, c: &ChannelDef<'_>) -> io::Result<u16> {
        let slot = self.channels.len();
        if slot == SLOTS {
            return Err(io::Error::other(format!("{}: at most {SLOTS} channels per file", c.topic)));
        }
        let id = (slot + 1) as u16;
        record::schema(&mut self.buf, id, c.schema_name, c.schema_encoding, c.schema);
        record::channel(&mut self.buf, id, id, c.topic, c.message_encoding, c.metadata);
        self.flush_buf()?;
        self.schemas.push((id, c.schema_name.to_string(), c.schema_encoding.to_string(), c.schema.to_vec()));
        self.channels.push((id, id, c.topic.to_string(), c.message_encoding.to_string(), c.metadata.clone()));
        self.slot_ids[slot] = id;
        self.stats.schema_count += 1;
        self.stats.channel_count += 1;
        Ok(id)
    }

    /// Writes a metadata record.
    fn metadata(&mut self, name: &str, m: &BTreeMap<String, String>) -> io::Result<()> {
        let offset = self.pos;
        record::metadata(&mut self.buf, name, m);
        let length = self.buf.len() as u64;
        self.flush_buf()?;
        self.metadata.push(Placed { offset, length, name: name.to_string(), media_type: String::new(), data_size: 0 });
        self.stats.metadata_count += 1;
        Ok(())
    }

    /// Writes an attachment record.
    fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) -> io::Result<()> {
        let offset = self.pos;
        record::attachment(&mut self.buf, name, media_type, data);
        let length = self.buf.len() as u64;
        self.flush_buf()?;
        self.attachments.push(Placed {
            offset,
            length,
            name: name.to_string(),
            media_type: media_type.to_string(),
            data_size: data.len() as u64,
        });
        self.stats.attachment_count += 1;
        Ok(())
    }

    /// Writes a sealed chunk and its message indexes.
    fn chunk(&mut self, c: &ChunkBuf) -> io::Result<()> {
        let Some(sealed) = c.sealed else { return Err(io::Error::other("chunk written before it was sealed")) };
        if c.messages == 0 {
            return Ok(());
        }
        let data = c.data();
        let head = ChunkHead {
            start: c.start,
            end: c.end,
            uncompressed_size: c.records.len() as u64,
            uncompressed_crc: sealed.uncompressed_crc,
            compression: sealed.compression.mcap_name(),
            compressed_size: data.len() as u64,
        };
        let chunk_start = self.pos;
        record::chunk_head(&mut self.buf, &head);
        self.flush_buf()?;
        self.data(data)?;
        let chunk_length = self.pos - chunk_start;
        let index_start = self.pos;
        let mut offsets = BTreeMap::new();
        for (slot, entries) in c.index.iter().enumerate() {
            if entries.is_empty() {
                continue;
            }
            let id = self.slot_ids[slot];
            offsets.insert(id, self.pos + self.buf.len() as u64);
            record::message_index(&mut self.buf, id, entries);
            *self.stats.channel_message_counts.entry(id).or_insert(0) += entries.len() as u64;
        }
        self.flush_buf()?;
        self.chunk_indexes.push(ChunkIndex {
            start: c.start,
            end: c.end,
            chunk_start_offset: chunk_start,
            chunk_length,
            message_index_offsets: offsets,
            message_index_length: self.pos - index_start,
            compression: head.compression,
            compressed_size: head.compressed_size,
            uncompressed_size: head.uncompressed_size,
        });
        let s = &mut self.stats;
        if s.message_count == 0 {
            (s.message_start_time, s.message_end_time) = (c.start, c.end);
        } else {
            s.message_start_time = s.message_start_time.min(c.start);
            s.message_end_time = s.message_end_time.max(c.end);
        }
        s.message_count += c.messages;
        s.chunk_count += 1;
        Ok(())
    }

    /// Writes Data End, the summary section, the footer and the closing magic; returns
    /// the output.
    fn finish(mut self) -> io::Result<W> {
        record::data_end(&mut self.buf, self.crc.clone().finalize());
        self.flush_buf()?;
        let summary_start = self.pos;
        let mut s = Vec::with_capacity(4096 + 128 * self.chunk_indexes.len());
        let mut groups = Vec::new();
        let mut group = |s: &mut Vec<u8>, op: u8, start: usize| {
            if s.len() > start {
                groups.push((op, summary_start + start as u64, (s.len() - start) as u64));
            }
        };
        let at = s.len();
        for (id, name, encoding, data) in &self.schemas {
            record::schema(&mut s, *id, name, encoding, data);
        }
        group(&mut s, record::SCHEMA, at);
        let at = s.len();
        for (id, schema_id, topic, encoding, meta) in &self.channels {
            record::channel(&mut s, *id, *schema_id, topic, encoding, meta);
        }
        group(&mut s, record::CHANNEL, at);
        let at = s.len();
        record::statistics(&mut s, &self.stats);
        group(&mut s, record::STATISTICS, at);
        let at = s.len();
        for c in &self.chunk_indexes {
            record::chunk_index(&mut s, c);
        }
        group(&mut s, record::CHUNK_INDEX, at);
        let at = s.len();
        for a in &self.attachments {
            record::attachment_index(&mut s, a);
        }
        group(&mut s, record::ATTACHMENT_INDEX, at);
        let at = s.len();
        for m in &self.metadata {
            record::metadata_index(&mut s, m);
        }
        group(&mut s, record::METADATA_INDEX, at);
        let summary_offset_start = summary_start + s.len() as u64;
        for (op, start, len) in groups {
            record::summary_offset(&mut s, op, start, len);
        }
        // Footer: its CRC covers the summary and the footer up to the CRC itself.
        record::u8_(&mut s, record::FOOTER);
        record::u64_(&mut s, 8 + 8 + 4);
        record::u64_(&mut s, summary_start);
        record::u64_(&mut s, summary_offset_start);
        let crc = crc32fast::hash(&s);
        record::u32_(&mut s, crc);
        s.extend_from_slice(record::MAGIC);
        self.out.write_all(&s)?;
        self.out.flush()?;
        Ok(self.out)
    }
}

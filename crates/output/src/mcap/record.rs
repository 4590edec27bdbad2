//! MCAP record encoding (format version 0, <https://mcap.dev/spec>): opcodes and the
//! little-endian layout of every record this crate writes, appended to a byte buffer.
//!
//! A record is `opcode: u8`, `length: u64` of its content, then the content. Strings are
//! a `u32` byte length and UTF-8 bytes; maps and arrays are a `u32` byte length and their
//! entries; the data of chunks and attachments is prefixed by a `u64` length.
//!
//! The files are read back with the `mcap` crate's own reader in the tests (every CRC,
//! index and statistic checked), so a layout mistake here fails there.

use std::collections::BTreeMap;

/// File magic, at the start and at the end.
pub(crate) const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

pub(crate) const HEADER: u8 = 0x01;
pub(crate) const FOOTER: u8 = 0x02;
pub(crate) const SCHEMA: u8 = 0x03;
pub(crate) const CHANNEL: u8 = 0x04;
pub(crate) const MESSAGE: u8 = 0x05;
pub(crate) const CHUNK: u8 = 0x06;
pub(crate) const MESSAGE_INDEX: u8 = 0x07;
pub(crate) const CHUNK_INDEX: u8 = 0x08;
pub(crate) const ATTACHMENT: u8 = 0x09;
pub(crate) const ATTACHMENT_INDEX: u8 = 0x0A;
pub(crate) const STATISTICS: u8 = 0x0B;
pub(crate) const METADATA: u8 = 0x0C;
pub(crate) const METADATA_INDEX: u8 = 0x0D;
pub(crate) const SUMMARY_OFFSET: u8 = 0x0E;
pub(crate) const DATA_END: u8 = 0x0F;

/// Bytes of a record's opcode and length prefix.
pub(crate) const PREFIX: usize = 9;

/// Bytes of a message record before its payload (prefix, channel, sequence, log and
/// publish time).
pub(crate) const MESSAGE_HEAD: usize = PREFIX + 2 + 4 + 8 + 8;

/// Appends an opcode and a placeholder length; returns where the record starts, for
/// [`end`].
pub(crate) fn begin(out: &mut Vec<u8>, op: u8) -> usize {
    let at = out.len();
    out.push(op);
    out.extend_from_slice(&[0; 8]);
    at
}

/// Writes the content length of the record started at `at`.
pub(crate) fn end(out: &mut [u8], at: usize) {
    let len = (out.len() - at - PREFIX) as u64;
    out[at + 1..at + PREFIX].copy_from_slice(&len.to_le_bytes());
}

pub(crate) fn u8_(out: &mut Vec<u8>, v: u8) {
    out.push(v);
}
pub(crate) fn u16_(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(&v.to_le_bytes());
}
pub(crate) fn u32_(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}
pub(crate) fn u64_(out: &mut Vec<u8>, v: u64) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// A `u32`-prefixed string.
pub(crate) fn string(out: &mut Vec<u8>, s: &str) {
    u32_(out, s.len() as u32);
    out.extend_from_slice(s.as_bytes());
}

/// Starts a `u32`-length-prefixed map or array; [`close_len32`] fills the length in.
fn open_len32(out: &mut Vec<u8>) -> usize {
    let at = out.len();
    out.extend_from_slice(&[0; 4]);
    at
}

fn close_len32(out: &mut [u8], at: usize) {
    let len = (out.len() - at - 4) as u32;
    out[at..at + 4].copy_from_slice(&len.to_le_bytes());
}

/// A `Map<string, string>`, in key order.
pub(crate) fn string_map(out: &mut Vec<u8>, m: &BTreeMap<String, String>) {
    let at = open_len32(out);
    for (k, v) in m {
        string(out, k);
        string(out, v);
    }
    close_len32(out, at);
}

/// A `Map<uint16, uint64>` (channel id to offset or count), in key order.
fn id_map(out: &mut Vec<u8>, m: &BTreeMap<u16, u64>) {
    u32_(out, (m.len() * 10) as u32);
    for (&id, &v) in m {
        u16_(out, id);
        u64_(out, v);
    }
}

/// Header record.
pub(crate) fn header(out: &mut Vec<u8>, profile: &str, library: &str) {
    let at = begin(out, HEADER);
    string(out, profile);
    string(out, library);
    end(out, at);
}

/// Schema record.
pub(crate) fn schema(out: &mut Vec<u8>, id: u16, name: &str, encoding: &str, data: &[u8]) {
    let at = begin(out, SCHEMA);
    u16_(out, id);
    string(out, name);
    string(out, encoding);
    u32_(out, data.len() as u32);
    out.extend_from_slice(data);
    end(out, at);
}

/// Channel record.
pub(crate) fn channel(
    out: &mut Vec<u8>,
    id: u16,
    schema_id: u16,
    topic: &str,
    encoding: &str,
    meta: &BTreeMap<String, String>,
) {
    let at = begin(out, CHANNEL);
    u16_(out, id);
    u16_(out, schema_id);
    string(out, topic);
    string(out, encoding);
    string_map(out, meta);
    end(out, at);
}

/// Metadata record.
pub(crate) fn metadata(out: &mut Vec<u8>, name: &str, m: &BTreeMap<String, String>) {
    let at = begin(out, METADATA);
    string(out, name);
    string_map(out, m);
    end(out, at);
}

/// Attachment record; its CRC covers every field before it.
pub(crate) fn attachment(out: &mut Vec<u8>, name: &str, media_type: &str, data: &[u8]) {
    let at = begin(out, ATTACHMENT);
    u64_(out, 0); // log_time
    u64_(out, 0); // create_time
    string(out, name);
    string(out, media_type);
    u64_(out, data.len() as u64);
    out.extend_from_slice(data);
    let crc = crc32fast::hash(&out[at + PREFIX..]);
    u32_(out, crc);
    end(out, at);
}

/// The head of a message record whose data the caller appends; returns the record start
/// for [`end`].
pub(crate) fn message_head(out: &mut Vec<u8>, channel_id: u16, sequence: u32, time: u64) -> usize {
    let at = begin(out, MESSAGE);
    u16_(out, channel_id);
    u32_(out, sequence);
    u64_(out, time); // log_time
    u64_(out, time); // publish_time
    at
}

/// Everything of a chunk record before its compressed data.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ChunkHead<'a> {
    pub start: u64,
    pub end: u64,
    pub uncompressed_size: u64,
    pub uncompressed_crc: u32,
    pub compression: &'a str,
    pub compressed_size: u64,
}

/// The opcode, length and fields of a chunk record up to and including the length of its
/// data, which follows.
pub(crate) fn chunk_head(out: &mut Vec<u8>, h: &ChunkHead<'_>) {
    let content = 8 + 8 + 8 + 4 + 4 + h.compression.len() as u64 + 8 + h.compressed_size;
    u8_(out, CHUNK);
    u64_(out, content);
    u64_(out, h.start);
    u64_(out, h.end);
    u64_(out, h.uncompressed_size);
    u32_(out, h.uncompressed_crc);
    string(out, h.compression);
    u64_(out, h.compressed_size);
}

/// Message index record of one channel: `(log_time, offset in the chunk's records)`.
pub(crate) fn message_index(out: &mut Vec<u8>, channel_id: u16, entries: &[(u64, u64)]) {
    let at = begin(out, MESSAGE_INDEX);
    u16_(out, channel_id);
    u32_(out, (entries.len() * 16) as u32);
    for &(t, off) in entries {
        u64_(out, t);
        u64_(out, off);
    }
    end(out, at);
}

/// What the summary keeps of each chunk.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ChunkIndex {
    pub start: u64,
    pub end: u64,
    pub chunk_start_offset: u64,
    pub chunk_length: u64,
    pub message_index_offsets: BTreeMap<u16, u64>,
    pub message_index_length: u64,
    pub compression: &'static str,
    pub compressed_size: u64,
    pub uncompressed_size: u64,
}

pub(crate) fn chunk_index(out: &mut Vec<u8>, c: &ChunkIndex) {
    let at = begin(out, CHUNK_INDEX);
    u64_(out, c.start);
    u64_(out, c.end);
    u64_(out, c.chunk_start_offset);
    u64_(out, c.chunk_length);
    id_map(out, &c.message_index_offsets);
    u64_(out, c.message_index_length);
    string(out, c.compression);
    u64_(out, c.compressed_size);
    u64_(out, c.uncompressed_size);
    end(out, at);
}

/// Where a record outside chunks sits, for the attachment and metadata indexes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Placed {
    pub offset: u64,
    pub length: u64,
    pub name: String,
    /// Attachments only: media type and data size.
    pub media_type: String,
    pub data_size: u64,
}

pub(crate) fn attachment_index(out: &mut Vec<u8>, a: &Placed) {
    let at = begin(out, ATTACHMENT_INDEX);
    u64_(out, a.offset);
    u64_(out, a.length);
    u64_(out, 0); // log_time
    u64_(out, 0); // create_time
    u64_(out, a.data_size);
    string(out, &a.name);
    string(out, &a.media_type);
    end(out, at);
}

pub(crate) fn metadata_index(out: &mut Vec<u8>, m: &Placed) {
    let at = begin(out, METADATA_INDEX);
    u64_(out, m.offset);
    u64_(out, m.length);
    string(out, &m.name);
    end(out, at);
}

/// Statistics record.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Statistics {
    pub message_count: u64,
    pub schema_count: u16,
    pub channel_count: u32,
    pub attachment_count: u32,
    pub metadata_count: u32,
    pub chunk_count: u32,
    pub message_start_time: u64,
    pub message_end_time: u64,
    pub channel_message_counts: BTreeMap<u16, u64>,
}

pub(crate) fn statistics(out: &mut Vec<u8>, s: &Statistics) {
    let at = begin(out, STATISTICS);
    u64_(out, s.message_count);
    u16_(out, s.schema_count);
    u32_(out, s.channel_count);
    u32_(out, s.attachment_count);
    u32_(out, s.metadata_count);
    u32_(out, s.chunk_count);
    u64_(out, s.message_start_time);
    u64_(out, s.message_end_time);
    id_map(out, &s.channel_message_counts);
    end(out, at);
}

pub(crate) fn summary_offset(out: &mut Vec<u8>, group_opcode: u8, group_start: u64, group_length: u64) {
    let at = begin(out, SUMMARY_OFFSET);
    u8_(out, group_opcode);
    u64_(out, group_start);
    u64_(out, group_length);
    end(out, at);
}

pub(crate) fn data_end(out: &mut Vec<u8>, data_section_crc: u32) {
    let at = begin(out, DATA_END);
    u32_(out, data_section_crc);
    end(out, at);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_carries_its_content_length() {
        let mut out = vec![0xAA];
        header(&mut out, "", "lib");
        // opcode, u64 length 4 + 0 + 4 + 3, then the two strings.
        assert_eq!(out[1], HEADER);
        assert_eq!(u64::from_le_bytes(out[2..10].try_into().unwrap()), 11);
        assert_eq!(&out[10..], &[0, 0, 0, 0, 3, 0, 0, 0, b'l', b'i', b'b']);
    }

    #[test]
    fn maps_are_prefixed_by_their_byte_length() {
        let mut out = Vec::new();
        let m = BTreeMap::from([("b".to_string(), "2".to_string()), ("a".to_string(), "1".to_string())]);
        string_map(&mut out, &m);
        assert_eq!(u32::from_le_bytes(out[0..4].try_into().unwrap()), 20);
        // Key order, whatever the insertion order.
        assert_eq!(&out[4..9], &[1, 0, 0, 0, b'a']);
    }

    #[test]
    fn chunk_head_length_counts_the_data_that_follows() {
        let mut out = Vec::new();
        let h = ChunkHead {
            start: 1,
            end: 2,
            uncompressed_size: 100,
            uncompressed_crc: 7,
            compression: "zstd",
            compressed_size: 40,
        };
        chunk_head(&mut out, &h);
        let len = u64::from_le_bytes(out[1..9].try_into().unwrap());
        assert_eq!(len as usize, out.len() - PREFIX + 40);
    }
}

//! The interface between the MCAP sinks and the code that frames a file: a writer of
//! MCAP records. The run sink ([`super::McapSink`], through its pipeline) and the small
//! files of [`super::MessageFile`] (the sweep of `sedof hill`) see the file only through
//! [`RecordWriter`], so another implementation (say, one on the `foxglove` crate's
//! writer) can replace the hand-framed [`super::file::FileWriter`] by changing the one
//! alias in [`super::chosen`], without the sinks knowing.
//!
//! What the sinks hand over is already encoded: schemas as bytes, messages as the
//! records of a chunk ([`ChunkBuf`]: message records, their per-channel index of
//! `(log_time, offset)` and, once sealed, the compressed bytes). A writer that frames
//! chunks itself writes the sealed bytes as they are; one that does its own chunking
//! reads the messages back out of `records` at the offsets of the index.

use super::chunk::ChunkBuf;
use std::collections::BTreeMap;
use std::io;

/// A channel to add, with its schema.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ChannelDef<'a> {
    pub topic: &'a str,
    pub schema_name: &'a str,
    /// `jsonschema` or `protobuf`.
    pub schema_encoding: &'a str,
    /// The schema's bytes (a JSON Schema, or a serialized `FileDescriptorSet`).
    pub schema: &'a [u8],
    /// `json` or `protobuf`.
    pub message_encoding: &'a str,
    /// The channel's metadata map (empty for JSON channels).
    pub metadata: &'a BTreeMap<String, String>,
}

/// A writer of MCAP records.
pub(crate) trait RecordWriter: Sized {
    /// What the file is written into (handed back by [`RecordWriter::finish`]).
    type Out;

    /// Starts a file: the magic and the header record, `library` naming the writer.
    fn start(out: Self::Out, library: &str) -> io::Result<Self>;

    /// Adds a schema and a channel using it; returns the channel id. Ids count from 1 in
    /// the order channels are added, and the `k`-th channel (from 0) is slot `k` of every
    /// chunk's index.
    fn channel(&mut self, c: &ChannelDef<'_>) -> io::Result<u16>;

    /// Writes a metadata record.
    fn metadata(&mut self, name: &str, m: &BTreeMap<String, String>) -> io::Result<()>;

    /// Writes an attachment record.
    fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) -> io::Result<()>;

    /// Writes a sealed chunk of messages and its message indexes.
    fn chunk(&mut self, c: &ChunkBuf) -> io::Result<()>;

    /// Writes the summary and the footer; hands the output back.
    fn finish(self) -> io::Result<Self::Out>;
}

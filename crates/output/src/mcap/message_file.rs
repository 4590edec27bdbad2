//! A small MCAP file written from one thread, for records that are not a single run (the
//! sweep file of `sedof hill`): channels described by field lists ([`Field`]) as the run
//! files' channels are, in either encoding ([`Encoding`]: the JSON Schema or the protobuf
//! descriptor, and the messages, all generated from the one field list), metadata;
//! chunked and compressed like the run files, through the same [`RecordWriter`].
//!
//! Messages go into one chunk at a time; a chunk is sealed (CRC, one-shot compression)
//! and written once its records reach the chunk size, and the last one at
//! [`MessageFile::finish`]. Nothing depends on timing, so the same messages always give
//! the same bytes.

use super::channels::schema;
use super::chosen::Writer;
use super::chunk::{ChunkBuf, Packer, SLOTS};
use super::encode::{Encoder, Numbers};
use super::field::Field;
use super::options::Encoding;
use super::proto_encode::ProtoEncoder;
use super::proto_schema;
use super::writer::{ChannelDef, RecordWriter};
use super::McapOptions;
use std::collections::BTreeMap;
use std::io::{self, Write};

/// How a channel's messages are encoded.
enum Encode<T: 'static> {
    Json(Encoder<T>),
    Proto(ProtoEncoder<T>),
}

/// A channel of a [`MessageFile`] whose messages are `T`s.
pub struct MessageChannel<T: 'static> {
    slot: usize,
    id: u16,
    encode: Encode<T>,
}

impl<T> std::fmt::Debug for MessageChannel<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MessageChannel").field("slot", &self.slot).field("id", &self.id).finish_non_exhaustive()
    }
}

/// An MCAP file of field-described messages being written.
pub struct MessageFile<W: Write> {
    file: Writer<W>,
    opts: McapOptions,
    chunk: ChunkBuf,
    packer: Packer,
    /// Number text cache of the JSON encoders (saves work only).
    numbers: Numbers,
    /// Next sequence number per channel slot.
    seq: [u32; SLOTS],
    channels: usize,
}

impl<W: Write> std::fmt::Debug for MessageFile<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MessageFile").field("channels", &self.channels).finish_non_exhaustive()
    }
}

impl<W: Write> MessageFile<W> {
    /// Starts the file; `library` is the header's writer name; `opts.encoding` is the
    /// encoding of every channel.
    pub fn new(out: W, library: &str, opts: &McapOptions) -> io::Result<Self> {
        let chunk_size = opts.chunk_size.clamp(1 << 10, 1 << 26) as usize;
        Ok(MessageFile {
            file: Writer::start(out, library)?,
            opts: McapOptions { chunk_size: chunk_size as u64, ..*opts },
            chunk: ChunkBuf::with_capacity(chunk_size + (64 << 10)),
            packer: Packer::default(),
            numbers: Numbers::new(),
            seq: [0; SLOTS],
            channels: 0,
        })
    }

    /// Adds a channel `topic` whose messages are `T`s with `fields`, under the schema name
    /// `schema_name` (`package.Message`) described by `description`. At most six channels;
    /// field names must be plain identifiers (letters, digits, `_`).
    pub fn channel<T: 'static>(
        &mut self,
        topic: &str,
        schema_name: &str,
        description: &str,
        fields: Vec<Field<T>>,
    ) -> io::Result<MessageChannel<T>> {
        if let Some(f) = fields.iter().find(|f| !super::json::plain_key(f.name)) {
            return Err(io::Error::other(format!("{topic}: field name {:?} is not a plain identifier", f.name)));
        }
        let (data, metadata, encode) = match self.opts.encoding {
            Encoding::Json => {
                let data = serde_json::to_vec(&schema(schema_name, description, &fields)).map_err(io::Error::other)?;
                (data, BTreeMap::new(), Encode::Json(Encoder::new(fields, &mut self.numbers)))
            }
            Encoding::Protobuf => {
                let data = proto_schema::descriptor_set(schema_name, description, &fields);
                (data, proto_schema::units(&fields), Encode::Proto(ProtoEncoder::new(fields)))
            }
        };
        let id = self.file.channel(&ChannelDef {
            topic,
            schema_name,
            schema_encoding: self.opts.encoding.schema_encoding(),
            schema: &data,
            message_encoding: self.opts.encoding.name(),
            metadata: &metadata,
        })?;
        let slot = self.channels;
        self.channels += 1;
        Ok(MessageChannel { slot, id, encode })
    }

    /// Writes a metadata record.
    pub fn metadata(&mut self, name: &str, m: &BTreeMap<String, String>) -> io::Result<()> {
        self.file.metadata(name, m)
    }

    /// Adds the message of `v` on `ch` at log time = publish time `time_ns`.
    pub fn message<T>(&mut self, ch: &MessageChannel<T>, time_ns: u64, v: &T) -> io::Result<()> {
        let seq = &mut self.seq[ch.slot];
        let numbers = &mut self.numbers;
        self.chunk.message(ch.slot, ch.id, *seq, time_ns, |out| match &ch.encode {
            Encode::Json(e) => e.encode(numbers, out, v),
            Encode::Proto(e) => e.encode(out, v),
        });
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
    use crate::mcap::{Compression, Get};
    use crate::read::read_messages;

    struct Item {
        k: u64,
        x: f64,
        odd: bool,
        label: &'static str,
    }

    fn fields() -> Vec<Field<Item>> {
        vec![
            Field::new("k", "1", "index", Get::Int(|i: &Item| i.k)),
            Field::new("x", "m", "a length", Get::Num(|i: &Item| i.x)),
            Field::new(
                "half",
                "m",
                "half the length, every other item",
                Get::Opt(|i: &Item| i.odd.then_some(i.x / 2.0)),
            ),
            Field::new("odd", "1", "whether k is odd", Get::Bool(|i: &Item| i.odd)),
            Field::new("label", "1", "a word", Get::Str(|i: &Item| i.label, &["a", "b"])),
        ]
    }

    fn write(encoding: Encoding, compression: Compression) -> Vec<u8> {
        let opts = McapOptions { compression, chunk_size: 4 << 10, record_timing: false, encoding };
        let mut f = MessageFile::new(std::io::Cursor::new(Vec::new()), "test", &opts).unwrap();
        let a = f.channel("/a", "sedof.TestA", "items", fields()).unwrap();
        let b = f.channel("/b", "sedof.TestB", "more items", fields()).unwrap();
        f.metadata("m", &BTreeMap::from([("x".to_string(), "1".to_string())])).unwrap();
        for k in 0..1000u64 {
            let ch = if k % 4 == 0 { &b } else { &a };
            let item = Item { k, x: k as f64 * 0.1, odd: k % 2 == 1, label: if k % 3 == 0 { "a" } else { "b" } };
            f.message(ch, 1000 * k, &item).unwrap();
        }
        f.finish().unwrap().into_inner()
    }

    #[test]
    fn messages_metadata_and_chunks_read_back_in_both_encodings() {
        for encoding in [Encoding::Json, Encoding::Protobuf] {
            for compression in Compression::ALL {
                let bytes = write(encoding, compression);
                let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
                assert!(summary.chunk_indexes.len() > 3, "{compression}: {} chunks", summary.chunk_indexes.len());
                let stats = summary.stats.unwrap();
                assert_eq!(stats.message_count, 1000);
                assert_eq!(stats.channel_message_counts.values().copied().collect::<Vec<_>>(), [750, 250]);
                for c in summary.channels.values() {
                    assert_eq!(c.message_encoding, encoding.name());
                    assert_eq!(c.schema.as_ref().unwrap().encoding, encoding.schema_encoding());
                }
                let (mut seq_a, mut seq_b, mut n) = (0, 0, 0u64);
                for m in mcap::MessageStream::new(&bytes).unwrap() {
                    let m = m.unwrap();
                    assert_eq!(m.log_time, 1000 * n, "{compression}");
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
    }

    #[test]
    fn both_encodings_decode_to_the_same_values() {
        let dir = tempfile_dir();
        let mut decoded = Vec::new();
        for encoding in [Encoding::Json, Encoding::Protobuf] {
            let path = dir.join(format!("{}.mcap", encoding.name()));
            std::fs::write(&path, write(encoding, Compression::Zstd)).unwrap();
            decoded.push(read_messages(&path).unwrap());
        }
        assert_eq!(decoded[0], decoded[1]);
        let b = &decoded[1]["/b"];
        assert_eq!(b.len(), 250);
        // Item 4: k = 4, x = 0.4, even (no `half`), label b.
        let f = &b[1].fields;
        assert_eq!(f["k"], 4);
        assert_eq!(f["x"].as_f64(), Some(4.0 * 0.1));
        assert!(!f.contains_key("half"));
        assert_eq!(f["odd"], false);
        assert_eq!(f["label"], "b");
        assert_eq!(decoded[1]["/a"][0].fields["half"].as_f64(), Some(0.1 / 2.0));
        std::fs::remove_dir_all(dir).unwrap();
    }

    fn tempfile_dir() -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("sedof-message-file-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_seventh_channel_and_a_bad_field_name_are_refused_by_name() {
        let mut f = MessageFile::new(Vec::new(), "test", &McapOptions::default()).unwrap();
        for k in 0..SLOTS {
            f.channel(&format!("/c{k}"), "sedof.TestC", "c", fields()).unwrap();
        }
        let err = f.channel("/seventh", "sedof.TestC", "c", fields()).unwrap_err().to_string();
        assert!(err.contains("/seventh") && err.contains("at most 6"), "{err}");
        let mut f = MessageFile::new(Vec::new(), "test", &McapOptions::default()).unwrap();
        let bad = vec![Field::new("a b", "1", "x", Get::Num(|i: &Item| i.x))];
        let err = f.channel("/bad", "sedof.TestC", "c", bad).unwrap_err().to_string();
        assert!(err.contains("/bad") && err.contains("\"a b\""), "{err}");
    }
}

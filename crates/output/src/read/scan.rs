//! One linear, checking pass over an MCAP file: every record from the magic to the end
//! magic, every chunk decompressed (never past its declared size: a zstd bomb stops
//! there), its CRC, its inner records and its message indexes checked, and the summary
//! section compared with what the data section held. Memory is one record (one chunk,
//! compressed and decompressed) at a time, each under [`limits::RECORD_BYTES`]; the input
//! is read once, front to back, so a FIFO or `<(cat x.mcap)` reads like a file.
//!
//! `sedof inspect` prints what the pass found; the readers of [`super::read_run`] take the
//! messages through its callback. Damage is reported with the record (or chunk) and its
//! byte offset.

use mcap::records::{ChunkIndex, Record, Statistics};
use sedof_core::limits;
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::io::{self, Read};
use std::sync::Arc;

/// A schema of the file.
#[derive(Debug, Clone, PartialEq)]
pub struct SchemaRec {
    /// Schema name (`sedof.Sample`).
    pub name: String,
    /// Schema encoding (`protobuf`, `jsonschema`).
    pub encoding: String,
    /// Schema data.
    pub data: Vec<u8>,
}

/// A channel of the file.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelRec {
    /// Channel id.
    pub id: u16,
    /// Topic.
    pub topic: String,
    /// Message encoding.
    pub message_encoding: String,
    /// Channel metadata (sedof's `units`).
    pub metadata: BTreeMap<String, String>,
    /// Its schema, if it has one.
    pub schema: Option<Arc<SchemaRec>>,
}

/// One attachment: its header (the data are checked by their CRC, not kept).
#[derive(Debug, Clone, PartialEq)]
pub struct AttachmentRec {
    /// Name.
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Size of the data in bytes.
    pub size: u64,
    /// Log time in ns.
    pub log_time: u64,
}

/// What the pass found.
#[derive(Debug, Clone, Default)]
pub struct Scanned {
    /// Bytes read (the file's size).
    pub size: u64,
    /// Header profile.
    pub profile: String,
    /// Header library (the writer).
    pub library: String,
    /// Channels by id.
    pub channels: BTreeMap<u16, Arc<ChannelRec>>,
    /// Messages by channel id.
    pub counts: BTreeMap<u16, u64>,
    /// Earliest and latest message log time.
    pub time_range: Option<(u64, u64)>,
    /// Compression of each chunk, in file order (`""` = none).
    pub chunks: Vec<String>,
    /// Metadata records in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Attachments in file order.
    pub attachments: Vec<AttachmentRec>,
    /// Whether the file has a summary section (its statistics and indexes were checked
    /// against the data section).
    pub has_summary: bool,
}

/// Why the pass stopped.
#[derive(Debug)]
pub enum ScanError {
    /// Reading failed.
    Io(io::Error),
    /// The file is not an MCAP file (no magic).
    NotMcap,
    /// The file ends before its footer and end magic (an unfinished or truncated file).
    Truncated(String),
    /// A record, chunk or index is damaged: what and where.
    Damaged(String),
    /// A record is over a limit of the readers (the message names it).
    Limit(String),
    /// The message callback refused a message.
    Message(String),
}

impl fmt::Display for ScanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScanError::Io(e) => write!(f, "{e}"),
            ScanError::NotMcap => f.write_str("not an MCAP file (it does not start with the MCAP magic bytes)"),
            ScanError::Truncated(m) => write!(f, "{m}; recover what it holds with `mcap recover`"),
            ScanError::Damaged(m) => write!(f, "damaged MCAP file: {m}"),
            ScanError::Limit(m) | ScanError::Message(m) => f.write_str(m),
        }
    }
}

/// Reads with a running CRC of the data section (everything before the DataEnd record).
struct Counting<R> {
    inner: R,
    offset: u64,
    crc: crc32fast::Hasher,
}

impl<R: Read> Counting<R> {
    /// Exactly `buf.len()` bytes; `Ok(false)` at a clean end of input before the first byte.
    fn fill(&mut self, buf: &mut [u8]) -> io::Result<bool> {
        let mut got = 0;
        while got < buf.len() {
            match self.inner.read(&mut buf[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
        self.crc.update(&buf[..got]);
        self.offset += got as u64;
        match got {
            0 => Ok(false),
            n if n == buf.len() => Ok(true),
            _ => Err(io::ErrorKind::UnexpectedEof.into()),
        }
    }

    /// `len` bytes into a buffer that grows as they arrive (a declared length is never
    /// allocated up front).
    fn body(&mut self, len: u64) -> io::Result<Vec<u8>> {
        let mut buf = Vec::new();
        (&mut self.inner).take(len).read_to_end(&mut buf)?;
        self.crc.update(&buf);
        self.offset += buf.len() as u64;
        if (buf.len() as u64) < len {
            return Err(io::ErrorKind::UnexpectedEof.into());
        }
        Ok(buf)
    }
}

/// What a chunk held, kept until its message indexes (which follow it) are checked.
struct ChunkSeen {
    offset: u64,
    length: u64,
    number: usize,
    start: u64,
    end: u64,
    compression: String,
    compressed: u64,
    uncompressed: u64,
    /// Offset of each message record inside the records: (channel, log time).
    messages: HashMap<u64, (u16, u64)>,
}

/// Scans `input` (an MCAP file read front to back; `known_size` when the length is known,
/// for earlier and clearer errors), calling `on_message(channel, log_time, data)` for every
/// message in file order.
///
/// # Errors
/// See [`ScanError`]: the first problem found, with where it is.
pub fn scan<R: Read>(
    input: R,
    known_size: Option<u64>,
    mut on_message: impl FnMut(&ChannelRec, u64, &[u8]) -> Result<(), String>,
) -> Result<Scanned, ScanError> {
    let max = limits::RECORD_BYTES.get().map_err(ScanError::Io)?;
    let mut r = Counting { inner: input, offset: 0, crc: crc32fast::Hasher::new() };
    let mut magic = [0u8; 8];
    match r.fill(&mut magic) {
        Ok(true) if magic == *mcap::MAGIC => {}
        Ok(_) => return Err(ScanError::NotMcap),
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Err(ScanError::NotMcap),
        Err(e) => return Err(ScanError::Io(e)),
    }
    let mut st = State { out: Scanned::default(), schemas: HashMap::new(), ..State::default() };
    let mut in_summary = false;
    loop {
        let at = r.offset;
        let crc_before = r.crc.clone().finalize();
        let mut head = [0u8; 9];
        match r.fill(&mut head) {
            Ok(true) => {}
            Ok(false) => return Err(ScanError::Truncated(format!("the file ends at byte {at} without its footer"))),
            Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
                return Err(ScanError::Truncated(format!("the file ends inside the record header at byte {at}")))
            }
            Err(e) => return Err(ScanError::Io(e)),
        }
        let op = head[0];
        let len = u64::from_le_bytes(head[1..].try_into().expect("8 bytes"));
        if let Some(size) = known_size {
            let left = size.saturating_sub(at + 9);
            if len > left {
                return Err(ScanError::Truncated(format!(
                    "the record at byte {at} (opcode {op:#04x}) declares {len} bytes, but only {left} follow it: \
                     the file is cut short or damaged there"
                )));
            }
        }
        if len > max {
            return Err(ScanError::Limit(
                limits::RECORD_BYTES
                    .message(max, format_args!("the record at byte {at} (opcode {op:#04x}) of {len} bytes")),
            ));
        }
        let body = r.body(len).map_err(|e| match e.kind() {
            io::ErrorKind::UnexpectedEof => {
                ScanError::Truncated(format!("the file ends inside the record at byte {at} (opcode {op:#04x})"))
            }
            _ => ScanError::Io(e),
        })?;
        let record = mcap::parse_record(op, &body).map_err(|e| {
            ScanError::Damaged(format!("the record at byte {at} (opcode {op:#04x}) does not parse: {e}"))
        })?;
        match record {
            Record::Header(h) if at == 8 => {
                st.out.profile = h.profile;
                st.out.library = h.library;
                st.seen_header = true;
                continue;
            }
            _ if !st.seen_header => {
                return Err(ScanError::Damaged("the header record is missing after the magic".to_string()))
            }
            Record::DataEnd(d) => {
                if d.data_section_crc != 0 && d.data_section_crc != crc_before {
                    return Err(ScanError::Damaged(format!(
                        "the data section's CRC ({:#010x}, in the record at byte {at}) does not match its bytes ({crc_before:#010x})",
                        d.data_section_crc
                    )));
                }
                st.finish_chunk()?;
                in_summary = true;
                continue;
            }
            Record::Footer(_) => {
                st.finish_chunk()?;
                let mut end = [0u8; 8];
                if !matches!(r.fill(&mut end), Ok(true)) || end != *mcap::MAGIC {
                    return Err(ScanError::Truncated(format!(
                        "the footer at byte {at} is not followed by the closing magic bytes"
                    )));
                }
                st.out.size = r.offset;
                st.check_summary()?;
                return Ok(st.out);
            }
            record if in_summary => st.summary(record, at)?,
            record => st.data(record, at, 9 + len, max, &mut on_message)?,
        }
    }
}

#[derive(Default)]
struct State {
    out: Scanned,
    seen_header: bool,
    schemas: HashMap<u16, Arc<SchemaRec>>,
    /// The chunk just read, until the next record that is not its message index.
    chunk: Option<ChunkSeen>,
    /// Every chunk read so far (their message maps dropped).
    chunk_list: Vec<ChunkSeen>,
    /// Byte offsets of the metadata and attachment records.
    metadata_at: Vec<u64>,
    attachment_at: Vec<u64>,
    stats: Option<Statistics>,
    chunk_indexes: Vec<ChunkIndex>,
    metadata_indexes: Vec<(u64, String)>,
    attachment_indexes: Vec<(u64, String)>,
}

impl State {
    fn finish_chunk(&mut self) -> Result<(), ScanError> {
        if let Some(mut c) = self.chunk.take() {
            c.messages = HashMap::new();
            self.chunk_list.push(c);
        }
        Ok(())
    }

    fn count(&mut self, channel: u16, log_time: u64) {
        *self.out.counts.entry(channel).or_default() += 1;
        self.out.time_range = Some(match self.out.time_range {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
    }

    /// Takes a schema or channel record (data section or chunk); gives any other back.
    fn definition<'a>(&mut self, record: Record<'a>, at: &dyn Fn() -> String) -> Result<Option<Record<'a>>, ScanError> {
        match record {
            Record::Schema { header, data } => {
                let s = SchemaRec { name: header.name, encoding: header.encoding, data: data.into_owned() };
                self.schemas.insert(header.id, Arc::new(s));
                Ok(None)
            }
            Record::Channel(c) => {
                let schema = match c.schema_id {
                    0 => None,
                    id => Some(self.schemas.get(&id).cloned().ok_or_else(|| {
                        ScanError::Damaged(format!(
                            "{}: channel {} names schema {id}, which no record defines",
                            at(),
                            c.id
                        ))
                    })?),
                };
                let rec = ChannelRec {
                    id: c.id,
                    topic: c.topic,
                    message_encoding: c.message_encoding,
                    metadata: c.metadata,
                    schema,
                };
                self.out.channels.insert(c.id, Arc::new(rec));
                Ok(None)
            }
            other => Ok(Some(other)),
        }
    }

    fn data(
        &mut self,
        record: Record<'_>,
        at: u64,
        length: u64,
        max: u64,
        on_message: &mut impl FnMut(&ChannelRec, u64, &[u8]) -> Result<(), String>,
    ) -> Result<(), ScanError> {
        if let Record::MessageIndex(idx) = &record {
            let Some(c) = &self.chunk else {
                return Err(ScanError::Damaged(format!("the message index at byte {at} follows no chunk")));
            };
            for e in &idx.records {
                if c.messages.get(&e.offset) != Some(&(idx.channel_id, e.log_time)) {
                    return Err(ScanError::Damaged(format!(
                        "the message index at byte {at} (channel {}) points to offset {} of chunk {} (byte {}), where no message of that channel at t = {} ns starts",
                        idx.channel_id, e.offset, c.number, c.offset, e.log_time
                    )));
                }
            }
            return Ok(());
        }
        self.finish_chunk()?;
        let here = || format!("the record at byte {at}");
        let Some(record) = self.definition(record, &here)? else {
            return Ok(());
        };
        match record {
            Record::Message { header, data } => {
                let ch = self.channel(header.channel_id, &here)?;
                self.count(header.channel_id, header.log_time);
                on_message(&ch, header.log_time, &data).map_err(ScanError::Message)
            }
            Record::Chunk { header, data } => {
                let number = self.chunk_list.len();
                let this = format!("chunk {number} (byte {at})");
                if header.uncompressed_size > max {
                    return Err(ScanError::Limit(
                        limits::RECORD_BYTES.message(
                            max,
                            format_args!("{this} declares {} bytes of records", header.uncompressed_size),
                        ),
                    ));
                }
                let records = decompress(&header.compression, &data, header.uncompressed_size, &this)?;
                if header.uncompressed_crc != 0 {
                    let crc = crc32fast::hash(&records);
                    if crc != header.uncompressed_crc {
                        return Err(ScanError::Damaged(format!(
                            "{this}: the CRC of its records is {crc:#010x}, the chunk says {:#010x}",
                            header.uncompressed_crc
                        )));
                    }
                }
                let mut seen = ChunkSeen {
                    offset: at,
                    length,
                    number,
                    start: header.message_start_time,
                    end: header.message_end_time,
                    compression: header.compression.clone(),
                    compressed: data.len() as u64,
                    uncompressed: header.uncompressed_size,
                    messages: HashMap::new(),
                };
                self.inner_records(&records, &mut seen, &this, on_message)?;
                self.out.chunks.push(header.compression);
                self.chunk = Some(seen);
                Ok(())
            }
            Record::Metadata(m) => {
                self.metadata_at.push(at);
                self.out.metadata.push((m.name, m.metadata));
                Ok(())
            }
            Record::Attachment { header, data, crc } => {
                if crc != 0 {
                    let mut h = crc32fast::Hasher::new();
                    // The attachment CRC covers every field before it, as written.
                    h.update(&header.log_time.to_le_bytes());
                    h.update(&header.create_time.to_le_bytes());
                    h.update(&(header.name.len() as u32).to_le_bytes());
                    h.update(header.name.as_bytes());
                    h.update(&(header.media_type.len() as u32).to_le_bytes());
                    h.update(header.media_type.as_bytes());
                    h.update(&(data.len() as u64).to_le_bytes());
                    h.update(&data);
                    if h.finalize() != crc {
                        return Err(ScanError::Damaged(format!(
                            "the attachment {:?} at byte {at}: its CRC does not match",
                            header.name
                        )));
                    }
                }
                self.attachment_at.push(at);
                self.out.attachments.push(AttachmentRec {
                    name: header.name,
                    media_type: header.media_type,
                    size: data.len() as u64,
                    log_time: header.log_time,
                });
                Ok(())
            }
            Record::Header(_) => Err(ScanError::Damaged(format!("a second header record at byte {at}"))),
            _ => Ok(()),
        }
    }

    fn channel(&self, id: u16, at: &dyn Fn() -> String) -> Result<Arc<ChannelRec>, ScanError> {
        self.out
            .channels
            .get(&id)
            .cloned()
            .ok_or_else(|| ScanError::Damaged(format!("{}: a message on channel {id}, which no record defines", at())))
    }

    /// The records inside a decompressed chunk.
    fn inner_records(
        &mut self,
        records: &[u8],
        seen: &mut ChunkSeen,
        this: &str,
        on_message: &mut impl FnMut(&ChannelRec, u64, &[u8]) -> Result<(), String>,
    ) -> Result<(), ScanError> {
        let mut pos = 0usize;
        while pos < records.len() {
            let bad = |what: String| ScanError::Damaged(format!("{this}: {what}"));
            if records.len() - pos < 9 {
                return Err(bad(format!("a record header at offset {pos} of its records is cut short")));
            }
            let op = records[pos];
            let len = u64::from_le_bytes(records[pos + 1..pos + 9].try_into().expect("8 bytes"));
            let left = (records.len() - pos - 9) as u64;
            if len > left {
                return Err(bad(format!(
                    "the record at offset {pos} of its records declares {len} bytes, but only {left} follow it"
                )));
            }
            let body = &records[pos + 9..pos + 9 + len as usize];
            let record = mcap::parse_record(op, body)
                .map_err(|e| bad(format!("the record at offset {pos} of its records does not parse: {e}")))?;
            let here = || format!("{this}, offset {pos}");
            if let Some(record) = self.definition(record, &here)? {
                match record {
                    Record::Message { header, data } => {
                        let t = header.log_time;
                        if t < seen.start || t > seen.end {
                            return Err(bad(format!(
                                "the message at offset {pos} has t = {t} ns, outside the chunk's range {}..{} ns",
                                seen.start, seen.end
                            )));
                        }
                        let ch = self.channel(header.channel_id, &here)?;
                        seen.messages.insert(pos as u64, (header.channel_id, t));
                        self.count(header.channel_id, t);
                        on_message(&ch, t, &data).map_err(ScanError::Message)?;
                    }
                    other => {
                        return Err(bad(format!(
                            "the record at offset {pos} of its records (opcode {:#04x}) does not belong in a chunk",
                            other.opcode()
                        )))
                    }
                }
            }
            pos += 9 + len as usize;
        }
        Ok(())
    }

    /// A record of the summary section.
    fn summary(&mut self, record: Record<'_>, at: u64) -> Result<(), ScanError> {
        self.out.has_summary = true;
        let here = || format!("the summary record at byte {at}");
        match record {
            Record::Schema { header, data } => {
                if let Some(s) = self.schemas.get(&header.id) {
                    if s.name != header.name || s.data != *data {
                        return Err(ScanError::Damaged(format!(
                            "{}: schema {} differs from the data section's",
                            here(),
                            header.id
                        )));
                    }
                }
            }
            Record::Channel(c) => {
                if let Some(d) = self.out.channels.get(&c.id) {
                    if d.topic != c.topic || d.message_encoding != c.message_encoding {
                        return Err(ScanError::Damaged(format!(
                            "{}: channel {} differs from the data section's",
                            here(),
                            c.id
                        )));
                    }
                } else {
                    self.definition(Record::Channel(c), &here)?;
                }
            }
            Record::Statistics(s) => self.stats = Some(s),
            Record::ChunkIndex(c) => self.chunk_indexes.push(c),
            Record::MetadataIndex(m) => self.metadata_indexes.push((m.offset, m.name)),
            Record::AttachmentIndex(a) => self.attachment_indexes.push((a.offset, a.name)),
            _ => {}
        }
        Ok(())
    }

    /// The summary's statistics and indexes against what the data section held.
    fn check_summary(&mut self) -> Result<(), ScanError> {
        let bad = |m: String| Err(ScanError::Damaged(format!("the summary section: {m}")));
        if let Some(s) = &self.stats {
            let total: u64 = self.out.counts.values().sum();
            if s.message_count != total {
                return bad(format!("its statistics count {} messages; the chunks hold {total}", s.message_count));
            }
            for (id, n) in &s.channel_message_counts {
                let got = self.out.counts.get(id).copied().unwrap_or(0);
                if *n != got {
                    return bad(format!("its statistics count {n} messages on channel {id}; the chunks hold {got}"));
                }
            }
            if s.chunk_count as usize != self.chunk_list.len() {
                return bad(format!(
                    "its statistics count {} chunks; the file has {}",
                    s.chunk_count,
                    self.chunk_list.len()
                ));
            }
            if let Some((a, b)) = self.out.time_range {
                if (s.message_start_time, s.message_end_time) != (a, b) {
                    return bad(format!(
                        "its statistics say messages from {} to {} ns; the chunks hold {a} to {b} ns",
                        s.message_start_time, s.message_end_time
                    ));
                }
            }
        }
        if self.out.has_summary && (!self.chunk_indexes.is_empty() || !self.chunk_list.is_empty()) {
            if self.chunk_indexes.len() != self.chunk_list.len() {
                return bad(format!(
                    "it indexes {} chunks; the file has {}",
                    self.chunk_indexes.len(),
                    self.chunk_list.len()
                ));
            }
            for (i, c) in self.chunk_indexes.iter().zip(&self.chunk_list) {
                let same = i.chunk_start_offset == c.offset
                    && i.chunk_length == c.length
                    && (i.message_start_time, i.message_end_time) == (c.start, c.end)
                    && i.compression == c.compression
                    && i.compressed_size == c.compressed
                    && i.uncompressed_size == c.uncompressed;
                if !same {
                    return bad(format!(
                        "its index of chunk {} (byte {}) does not match the chunk at byte {}",
                        c.number, i.chunk_start_offset, c.offset
                    ));
                }
            }
        }
        for (list, at, what) in [
            (&self.metadata_indexes, &self.metadata_at, "metadata"),
            (&self.attachment_indexes, &self.attachment_at, "attachment"),
        ] {
            for (offset, name) in list {
                if !at.contains(offset) {
                    return bad(format!(
                        "its {what} index {name:?} points to byte {offset}, where no {what} record starts"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// A chunk's records: decompressed to exactly `size` bytes, never more.
fn decompress(compression: &str, data: &[u8], size: u64, this: &str) -> Result<Vec<u8>, ScanError> {
    let mut out = Vec::new();
    let read = |out: &mut Vec<u8>, r: &mut dyn Read| r.take(size.saturating_add(1)).read_to_end(out).map(|_| ());
    let result = match compression {
        "" => {
            out.extend_from_slice(data);
            Ok(())
        }
        "zstd" => zstd::stream::read::Decoder::new(data).and_then(|mut d| read(&mut out, &mut d)),
        "lz4" => lz4::Decoder::new(data).and_then(|mut d| read(&mut out, &mut d)),
        other => {
            return Err(ScanError::Damaged(format!("{this}: compression {other:?} is not one sedof reads (zstd, lz4)")))
        }
    };
    let name = if compression.is_empty() { "none" } else { compression };
    result.map_err(|e| ScanError::Damaged(format!("{this}: its records do not decompress ({name}): {e}")))?;
    match (out.len() as u64).cmp(&size) {
        std::cmp::Ordering::Equal => Ok(out),
        std::cmp::Ordering::Greater => {
            Err(ScanError::Damaged(format!("{this}: its records decompress to more than the {size} bytes it declares")))
        }
        std::cmp::Ordering::Less => Err(ScanError::Damaged(format!(
            "{this}: its records decompress to {} bytes, but it declares {size}",
            out.len()
        ))),
    }
}

/// The size of `path` when it is a regular file (a FIFO, a device or `<(...)` has none).
pub fn regular_size(file: &std::fs::File) -> Option<u64> {
    file.metadata().ok().filter(|m| m.is_file()).map(|m| m.len())
}

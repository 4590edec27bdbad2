//! What an MCAP file holds: channels, message counts, time range, chunks, metadata and
//! attachments, from one checking pass over the whole file ([`crate::read::scan`]): every
//! chunk is decompressed and checked, and the summary section must agree with the chunks.
//! `sedof inspect` prints this.

use crate::read::scan::{self, ScanError, Scanned};
use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{self, BufReader};
use std::path::Path;

/// Why a file could not be inspected.
#[derive(Debug)]
pub enum InspectError {
    /// The file could not be opened or read.
    Io(io::Error),
    /// The file is not an MCAP file, or it is damaged.
    Invalid(String),
}

impl fmt::Display for InspectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InspectError::Io(e) => write!(f, "{e}"),
            InspectError::Invalid(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for InspectError {}

/// One channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// Channel id.
    pub id: u16,
    /// Topic.
    pub topic: String,
    /// Message encoding (`json` for sedof files).
    pub message_encoding: String,
    /// Schema name, if the channel has a schema.
    pub schema_name: Option<String>,
    /// Schema encoding (`jsonschema` for sedof files).
    pub schema_encoding: Option<String>,
    /// Messages on the channel.
    pub messages: u64,
}

/// One attachment (its index entry; the data are not read).
#[derive(Debug, Clone, PartialEq)]
pub struct AttachmentInfo {
    /// Name.
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Size of the data in bytes.
    pub size: u64,
    /// Log time in ns.
    pub log_time: u64,
}

/// What an MCAP file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Inspection {
    /// File size in bytes.
    pub file_size: u64,
    /// Header profile.
    pub profile: String,
    /// Header library (the writer).
    pub library: String,
    /// Channels by id.
    pub channels: Vec<ChannelInfo>,
    /// Messages in all channels.
    pub messages: u64,
    /// Earliest and latest message log time in ns (`None` without messages).
    pub time_range: Option<(u64, u64)>,
    /// Chunks.
    pub chunks: u64,
    /// Chunk compressions in use (`""` = none), sorted.
    pub compressions: Vec<String>,
    /// Metadata records in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Attachments in file order.
    pub attachments: Vec<AttachmentInfo>,
}

fn invalid(path: &Path, what: impl fmt::Display) -> InspectError {
    InspectError::Invalid(format!("{}: {what}", path.display()))
}

/// Inspects the MCAP file at `path`: one pass over every record (every chunk
/// decompressed and checked, the summary compared with the chunks; [`scan`]), so a damaged
/// file is reported with what is wrong and where instead of a healthy-looking summary.
/// The file is opened once and read front to back: a FIFO works.
pub fn inspect(path: &Path) -> Result<Inspection, InspectError> {
    if path.is_dir() {
        return Err(invalid(path, "is a directory, not an MCAP file"));
    }
    let f = File::open(path)
        .map_err(|e| InspectError::Io(io::Error::new(e.kind(), format!("cannot open {}: {e}", path.display()))))?;
    let size = scan::regular_size(&f);
    let scanned = scan::scan(BufReader::with_capacity(1 << 16, f), size, |_, _, _| Ok(())).map_err(|e| match e {
        ScanError::Io(e) => InspectError::Io(io::Error::new(e.kind(), format!("cannot read {}: {e}", path.display()))),
        e => invalid(path, e),
    })?;
    from_scan(scanned).map_err(|m| invalid(path, m))
}

/// The inspection of a file whose pass succeeded.
pub(crate) fn from_scan(s: Scanned) -> Result<Inspection, String> {
    if !s.has_summary {
        return Err("has no summary section (the writer did not finish it); recover it with `mcap recover`".into());
    }
    let channels: Vec<ChannelInfo> = s
        .channels
        .values()
        .map(|c| ChannelInfo {
            id: c.id,
            topic: c.topic.clone(),
            message_encoding: c.message_encoding.clone(),
            schema_name: c.schema.as_ref().map(|s| s.name.clone()),
            schema_encoding: c.schema.as_ref().map(|s| s.encoding.clone()),
            messages: s.counts.get(&c.id).copied().unwrap_or(0),
        })
        .collect();
    let mut compressions = s.chunks.clone();
    compressions.sort();
    compressions.dedup();
    Ok(Inspection {
        file_size: s.size,
        profile: s.profile,
        library: s.library,
        messages: s.counts.values().sum(),
        channels,
        time_range: s.time_range,
        chunks: s.chunks.len() as u64,
        compressions,
        metadata: s.metadata,
        attachments: s
            .attachments
            .into_iter()
            .map(|a| AttachmentInfo { name: a.name, media_type: a.media_type, size: a.size, log_time: a.log_time })
            .collect(),
    })
}

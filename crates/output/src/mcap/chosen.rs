//! Which [`RecordWriter`](super::writer::RecordWriter) the MCAP files are written with:
//! the one place to change to swap the file framing.

use super::file::FileWriter;

/// The record writer of every MCAP file this crate writes, on output `W`.
pub(crate) type Writer<W> = FileWriter<W>;

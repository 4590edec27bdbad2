//! The settings of an MCAP file: chunk compression and size, and the scenario file
//! stored as an attachment.

use std::fmt;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Uncompressed chunks.
    None,
    /// LZ4 frames: fast to read; on these messages no faster to write than zstd level 1,
    /// and larger (see `docs/benchmarks.md`).
    Lz4,
    /// Zstandard at level 1: the default. Measured on JSON muscle samples it writes
    /// smaller files than zstd's own default level 3, and faster; see
    /// `docs/benchmarks.md` ("MCAP logging").
    #[default]
    Zstd,
}

impl Compression {
    /// Every choice, in the order `--help` lists them.
    pub const ALL: [Compression; 3] = [Compression::None, Compression::Lz4, Compression::Zstd];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Compression::None => "none",
            Compression::Lz4 => "lz4",
            Compression::Zstd => "zstd",
        }
    }

    /// The compressor's level (zstd 1; LZ4 and none ignore it).
    pub(crate) fn level(self) -> u32 {
        match self {
            Compression::Zstd => 1,
            Compression::Lz4 | Compression::None => 0,
        }
    }

    /// The chunk record's `compression` string.
    pub(crate) fn mcap_name(self) -> &'static str {
        match self {
            Compression::None => "",
            Compression::Lz4 => "lz4",
            Compression::Zstd => "zstd",
        }
    }
}

impl fmt::Display for Compression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How the messages of a file are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Protobuf messages (schema: a serialized `FileDescriptorSet`, one per channel,
    /// generated from the channel's fields): the default, smaller and faster to write.
    #[default]
    Protobuf,
    /// JSON messages with JSON Schemas: the files written before protobuf existed, byte
    /// for byte.
    Json,
}

impl Encoding {
    /// Every choice, in the order `--help` lists them.
    pub const ALL: [Encoding; 2] = [Encoding::Protobuf, Encoding::Json];

    /// The name used on the command line, and the channels' message encoding.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Protobuf => "protobuf",
            Encoding::Json => "json",
        }
    }

    /// The schema records' encoding.
    pub(crate) fn schema_encoding(self) -> &'static str {
        match self {
            Encoding::Protobuf => "protobuf",
            Encoding::Json => "jsonschema",
        }
    }
}

impl fmt::Display for Encoding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The scenario file as given, stored as an attachment.
#[derive(Debug, Clone, Copy)]
pub struct ScenarioFile<'a> {
    /// Attachment name (the file name, without folders, so that the bytes do not depend
    /// on where the run was started).
    pub name: &'a str,
    /// The file's bytes.
    pub bytes: &'a [u8],
}

/// Writer settings.
#[derive(Debug, Clone, Copy)]
pub struct McapOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Target uncompressed chunk size in bytes.
    pub chunk_size: u64,
    /// Record the run's wall-clock time in the `run` metadata (two runs of one scenario
    /// then give different bytes).
    pub record_timing: bool,
    /// Message encoding of every channel.
    pub encoding: Encoding,
}

impl Default for McapOptions {
    fn default() -> Self {
        Self {
            compression: Compression::default(),
            chunk_size: 1 << 20,
            record_timing: false,
            encoding: Encoding::default(),
        }
    }
}

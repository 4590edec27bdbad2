//! Why a file could not be read back.

use std::fmt;
use std::io;
use std::path::PathBuf;

/// Why [`super::read_run`] failed. The message names the file and what is wrong with it.
#[derive(Debug)]
pub enum ReadError {
    /// The file could not be opened or read.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: io::Error,
    },
    /// The file is neither an MCAP file nor a sedof CSV.
    Unknown {
        /// The file.
        path: PathBuf,
    },
    /// The file is over a limit of the readers (the message names the file, where, the
    /// limit and how to raise it).
    Limit {
        /// The whole message.
        message: String,
    },
    /// The file is damaged or not written by sedof.
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong, where.
        reason: String,
    },
}

impl ReadError {
    pub(crate) fn invalid(path: &std::path::Path, reason: impl Into<String>) -> Self {
        ReadError::Invalid { path: path.to_path_buf(), reason: reason.into() }
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io { path, source } => write!(f, "cannot read {}: {source}", path.display()),
            ReadError::Unknown { path } => write!(
                f,
                "{}: not a sedof output file (an MCAP file starts with the bytes \\x89MCAP0; \
                 a sedof CSV with the header cell `t [s]`)",
                path.display()
            ),
            ReadError::Invalid { path, reason } => write!(f, "{}: {reason}", path.display()),
            ReadError::Limit { message } => f.write_str(message),
        }
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReadError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

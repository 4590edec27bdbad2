//! Why a run could not be recorded or the server could not start.

use std::io;

/// What went wrong while serving.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The run would produce more samples than the server keeps for playback.
    #[error("the run has {samples} samples; the server keeps at most {cap} (lower output.rate or duration)")]
    TooLong {
        /// `floor(duration · rate) + 1`.
        samples: u64,
        /// [`crate::SAMPLE_CAP`].
        cap: u64,
    },
    /// The run's samples alone would pass the byte limit of one run (`--max-run-mb`).
    #[error("the run has {samples} samples, at least {:.1} MB recorded; the server keeps at most {:.1} MB a run (--max-run-mb; lower output.rate or duration)", *.at_least as f64 / 1e6, *.limit as f64 / 1e6)]
    TooBig {
        /// `floor(duration · rate) + 1`.
        samples: u64,
        /// The fewest bytes these samples take.
        at_least: u64,
        /// The limit in bytes.
        limit: u64,
    },
    /// The address is taken by another program (another `sedof serve`, say).
    #[error("{addr} is in use (another server runs there: stop it, or pick another --port, 0 for any free one)")]
    InUse {
        /// `host:port`.
        addr: String,
    },
    /// The scenario was checked but the problem could not be set up (the checker's message).
    #[error("{0}")]
    Problem(String),
    /// The run produced no sample (it failed at its start).
    #[error("the run produced no sample: {0}")]
    Empty(String),
    /// Writing or reading the in-memory MCAP file failed.
    #[error("recording the run: {0}")]
    Record(#[from] io::Error),
    /// The in-memory MCAP file could not be read back.
    #[error("reading the recorded run back: {0}")]
    Read(#[from] mcap::McapError),
    /// The Foxglove SDK refused a channel or could not start the server.
    #[error("Foxglove server: {0}")]
    Foxglove(#[from] foxglove::FoxgloveError),
}

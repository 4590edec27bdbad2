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

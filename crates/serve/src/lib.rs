//! # sedof-serve
//!
//! `sedof serve`: a live Foxglove WebSocket server of sedof runs, on Foxglove's own SDK
//! (the `foxglove` crate, feature `websocket`). It advertises the channels of the MCAP
//! file `sedof run` writes (same topics, schemas and encodings: the run goes through
//! the same sink, into memory), streams each run once to each client, paced at a chosen
//! speed of simulation time and a message rate the app keeps up with, takes the
//! scenario's numeric fields as parameters (re-checked by the scenario checker, then
//! re-run on a thread of its own, the latest change winning) and follows the app's play,
//! pause and seek controls. Every resource has a limit of its own with an option:
//! wall time and bytes per run, clients, queued bytes, solver budgets a client may set.
//!
//! * [`recording`]: one run in memory, read back from its MCAP file.
//! * [`params`]: the scenario's numeric leaves as parameters, and back.
//! * [`stream`]: the clock that paces the stream (speed, play, pause, seek).
//! * [`channels`]: the advertised channels and `/serve/run`.
//! * [`server`]: the engine that ties them to the SDK's server.

#![warn(missing_docs)]

pub mod channels;
mod error;
mod handlers;
pub mod params;
pub mod recording;
pub mod server;
pub mod stream;

pub use error::ServeError;
pub use recording::{Recording, SAMPLE_CAP};
pub use server::{serve, Attachment, Options, Report};

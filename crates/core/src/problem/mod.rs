//! A checked problem: the muscle, its drive, the protocol compiled once into a schedule
//! of phases between stop times, and the initial state.
//!
//! This file only declares and re-exports. `setup.rs` holds [`Problem`] (set-up,
//! initial state, transitions), `schedule.rs` the compiled protocol, `phase.rs`,
//! `event.rs` and `error.rs` the types they hand out, `eval.rs` the right-hand side,
//! `sample.rs` the output samples, `limits.rs` the diagnosis of impossible states.

#[cfg(test)]
mod eccentric_tests;
mod error;
mod eval;
mod event;
mod event_kind;
mod header;
mod layout;
mod limits;
#[cfg(test)]
mod parallel_tests;
mod phase;
pub mod quantity;
mod sample;
mod schedule;
mod setup;

pub use error::SetupError;
pub use eval::Snapshot;
pub use event::Event;
pub use event_kind::EventKind;
pub use header::{ClosedForms, RunHeader};
pub use layout::{Layout, MechKind, StateFeatures, MAX_STATES};
pub use limits::Impossible;
pub use phase::{Mechanics, Phase};
pub use sample::{EventTotals, Sample};
pub use setup::Problem;

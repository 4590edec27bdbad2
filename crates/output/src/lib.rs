//! # sedof-output
//!
//! Where runs go: MCAP files for Foxglove ([`mcap`]), CSV tables ([`csv`]) and output
//! files that appear complete or not at all ([`atomic`]); the sensitivity columns of
//! `sedof run --sensitivity` ([`sensitivity`]).

#![warn(missing_docs)]

pub mod atomic;
pub mod csv;
mod destination;
pub mod mcap;
mod number;
pub mod read;
pub mod sensitivity;

pub use destination::Destination;
pub use number::{shortest, write_f64, write_shortest};

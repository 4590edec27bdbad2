//! # sedof-output
//!
//! Where runs go: MCAP files for Foxglove ([`mcap`]), CSV tables ([`csv`]) and output
//! files that appear complete or not at all ([`atomic`]).

#![warn(missing_docs)]

pub mod atomic;
pub mod csv;
pub mod mcap;
mod number;

pub use number::{shortest, write_f64, write_shortest};

use sedof_core::integrate::{Sink, StepRecord};
use sedof_core::problem::{Event, Sample};

/// Forwards everything to several sinks in turn.
#[derive(Default)]
pub struct Tee<'a> {
    sinks: Vec<&'a mut dyn Sink>,
}

impl<'a> Tee<'a> {
    /// An empty tee.
    pub fn new() -> Self {
        Self { sinks: Vec::new() }
    }
    /// Adds a sink.
    pub fn push(&mut self, sink: &'a mut dyn Sink) {
        self.sinks.push(sink);
    }
}

impl Sink for Tee<'_> {
    fn sample(&mut self, s: &Sample) -> std::io::Result<()> {
        self.sinks.iter_mut().try_for_each(|k| k.sample(s))
    }
    fn step(&mut self, s: &StepRecord) -> std::io::Result<()> {
        self.sinks.iter_mut().try_for_each(|k| k.step(s))
    }
    fn event(&mut self, e: &Event) -> std::io::Result<()> {
        self.sinks.iter_mut().try_for_each(|k| k.event(e))
    }
}

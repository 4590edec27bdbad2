//! The sink behind `sedof.run`: every quantity of the table as one column of `f64` (the
//! CSV's columns in their order, then the MCAP-only ones; NaN where a CSV cell is empty), handed to numpy without a copy, and, for `Run.write_mcap` and
//! `Run.write_csv`, the run's items in the order the sinks saw them, so that replaying
//! them into the file sinks writes what `sedof run` writes.

use sedof_core::integrate::{Flow, Report, Sink, StepRecord};
use sedof_core::problem::quantity::{Quantity, Read, QUANTITIES};
use sedof_core::problem::{Event, RunHeader, Sample};
use std::io;

/// The quantities a `Run` holds, in its column order: the CSV's, then the ones only the
/// MCAP channels carry (`a_m`, `f_m0`, `load_velocity`).
pub fn columns() -> impl Iterator<Item = &'static Quantity> {
    QUANTITIES.iter().filter(|q| q.csv).chain(QUANTITIES.iter().filter(|q| !q.csv))
}

/// One item of a run, in order (samples and events by their index in the recorder).
#[derive(Debug, Clone, Copy)]
pub enum Item {
    /// A grid sample.
    Sample(usize),
    /// An accepted step.
    Step(StepRecord),
    /// An event.
    Event(usize),
}

/// What a run keeps.
#[derive(Debug)]
pub struct Recorder {
    /// Whether samples are kept (`outputs="samples"`) or only the report
    /// (`outputs="summary"`).
    keep: bool,
    reads: Vec<Read>,
    /// One column per quantity, in the order of [`columns`].
    pub columns: Vec<Vec<f64>>,
    /// Every item in order (only when samples are kept).
    pub items: Vec<Item>,
    /// The samples (only when samples are kept).
    samples: Vec<Sample>,
    /// The events (always kept: a run has few).
    pub events: Vec<Event>,
    /// The header the run began with.
    pub header: Option<RunHeader>,
}

impl Recorder {
    /// A recorder that keeps samples when `keep`.
    pub fn new(keep: bool) -> Self {
        let reads: Vec<Read> = columns().map(|q| q.read).collect();
        let columns = if keep { vec![Vec::new(); reads.len()] } else { Vec::new() };
        Self { keep, reads, columns, items: Vec::new(), samples: Vec::new(), events: Vec::new(), header: None }
    }

    /// Whether samples were kept.
    pub fn keeps_samples(&self) -> bool {
        self.keep
    }

    /// Feeds the recorded run to `sink` as the run fed it: header, items, report.
    pub fn replay(&self, sink: &mut dyn Sink, report: &Report) -> io::Result<()> {
        if let Some(h) = &self.header {
            sink.begin(h)?;
        }
        for item in &self.items {
            let _ = match item {
                Item::Sample(i) => sink.sample(&self.samples[*i])?,
                Item::Step(s) => sink.step(s)?,
                Item::Event(i) => sink.event(&self.events[*i])?,
            };
        }
        sink.finish(report)
    }
}

impl Sink for Recorder {
    fn begin(&mut self, run: &RunHeader) -> io::Result<()> {
        if self.keep {
            let n = run.expected_samples as usize;
            self.columns.iter_mut().for_each(|c| c.reserve_exact(n));
            self.samples.reserve_exact(n);
        }
        self.header = Some(run.clone());
        Ok(())
    }

    fn sample(&mut self, s: &Sample) -> io::Result<Flow> {
        if self.keep {
            for (col, read) in self.columns.iter_mut().zip(&self.reads) {
                col.push(read.value(s).unwrap_or(f64::NAN));
            }
            self.items.push(Item::Sample(self.samples.len()));
            self.samples.push(*s);
        }
        Ok(Flow::Continue)
    }

    fn step(&mut self, s: &StepRecord) -> io::Result<Flow> {
        if self.keep {
            self.items.push(Item::Step(*s));
        }
        Ok(Flow::Continue)
    }

    fn event(&mut self, e: &Event) -> io::Result<Flow> {
        if self.keep {
            self.items.push(Item::Event(self.events.len()));
        }
        self.events.push(e.clone());
        Ok(Flow::Continue)
    }
}

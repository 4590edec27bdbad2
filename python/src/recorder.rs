//! The sink behind `sedof.run`: every quantity of the table as one column of `f64` (the
//! CSV's columns in their order, then the MCAP-only ones `a_m`, `f_m0`, `load_velocity`;
//! NaN where a CSV cell is empty), handed to numpy without a copy, and the events.
//! Nothing else is kept: `Run.write_mcap` and `Run.write_csv` run the scenario again into
//! the CLI's file sinks (a run is deterministic), so a long run costs its columns only.
//!
//! The columns are allocated fallibly (`try_reserve`): a run whose columns do not fit in
//! memory ends with an `io::ErrorKind::OutOfMemory` output error (`MemoryError` in
//! Python) instead of aborting the interpreter.

use sedof_core::integrate::{Flow, Sink};
use sedof_core::problem::quantity::{Quantity, Read, QUANTITIES};
use sedof_core::problem::{Event, RunHeader, Sample};
use std::io;

/// The quantities a `Run` holds, in its column order: the CSV's, then the ones only the
/// MCAP channels carry (`a_m`, `f_m0`, `load_velocity`).
pub fn columns() -> impl Iterator<Item = &'static Quantity> {
    QUANTITIES.iter().filter(|q| q.csv).chain(QUANTITIES.iter().filter(|q| !q.csv))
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
    /// The events (always kept: a run has few).
    pub events: Vec<Event>,
}

impl Recorder {
    /// A recorder that keeps samples when `keep`.
    pub fn new(keep: bool) -> Self {
        let reads: Vec<Read> = columns().map(|q| q.read).collect();
        let columns = if keep { vec![Vec::new(); reads.len()] } else { Vec::new() };
        Self { keep, reads, columns, events: Vec::new() }
    }

    /// Whether samples were kept.
    pub fn keeps_samples(&self) -> bool {
        self.keep
    }
}

impl Sink for Recorder {
    fn begin(&mut self, run: &RunHeader) -> io::Result<()> {
        if self.keep {
            let n = usize::try_from(run.expected_samples).unwrap_or(usize::MAX);
            let columns = self.columns.len();
            for c in &mut self.columns {
                c.try_reserve_exact(n).map_err(|_| out_of_memory(n, columns))?;
            }
        }
        Ok(())
    }

    fn sample(&mut self, s: &Sample) -> io::Result<Flow> {
        if self.keep {
            let columns = self.columns.len();
            for (col, read) in self.columns.iter_mut().zip(&self.reads) {
                // More samples than the header announced (it never happens with the
                // core's grid, but a push must not abort either).
                if col.len() == col.capacity() {
                    let more = col.len().max(1);
                    col.try_reserve(more).map_err(|_| out_of_memory(col.len() + more, columns))?;
                }
                col.push(read.value(s).unwrap_or(f64::NAN));
            }
        }
        Ok(Flow::Continue)
    }

    fn event(&mut self, e: &Event) -> io::Result<Flow> {
        self.events.push(e.clone());
        Ok(Flow::Continue)
    }
}

/// The error of a column allocation that failed.
fn out_of_memory(samples: usize, columns: usize) -> io::Error {
    let bytes = (samples as u64).saturating_mul(columns as u64).saturating_mul(8);
    io::Error::new(
        io::ErrorKind::OutOfMemory,
        format!(
            "cannot allocate the run's columns ({samples} samples of {columns} float64 columns, {}): out of memory",
            crate::memory::human(bytes)
        ),
    )
}

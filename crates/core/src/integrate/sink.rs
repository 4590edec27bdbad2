//! Sinks: the observers of a run.
//!
//! A run calls its sink in a fixed order: [`Sink::begin`] once with the
//! [`RunHeader`], then [`Sink::sample`], [`Sink::step`] and [`Sink::event`] as the run
//! produces them, and [`Sink::finish`] once with the [`Report`], whatever the outcome.
//! A sink only reads; it influences the run in one way, by its verdict: every per-item
//! call returns [`Flow`], and a [`Flow::Stop`] ends the run after the accepted step in
//! progress (its remaining samples and its step record are still delivered) with
//! [`RunError::Stopped`](super::RunError::Stopped). That is how a steady-state detector
//! ends a run; a user's Ctrl-C is the run control's ([`Control::cancel`](super::Control)),
//! not a sink's.
//!
//! A file sink decides in `finish` what to keep ([`Report::worth_keeping`]): the file
//! appears under its name there, or not at all.

use super::{Report, StepRecord};
use crate::problem::{Event, RunHeader, Sample};
use std::io;

/// A sink's verdict after each item.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[must_use]
pub enum Flow {
    /// Carry on.
    #[default]
    Continue,
    /// End the run after the current step.
    Stop,
}

impl Flow {
    /// `Stop` when either is.
    pub fn and(self, other: Flow) -> Flow {
        if self == Flow::Stop || other == Flow::Stop {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

/// An observer of a run (see the module docs for the order of calls).
pub trait Sink {
    /// Once, before anything else.
    fn begin(&mut self, _run: &RunHeader) -> io::Result<()> {
        Ok(())
    }
    /// One grid sample.
    fn sample(&mut self, sample: &Sample) -> io::Result<Flow>;
    /// One accepted integrator step.
    fn step(&mut self, _step: &StepRecord) -> io::Result<Flow> {
        Ok(Flow::Continue)
    }
    /// One handled discontinuity.
    fn event(&mut self, _event: &Event) -> io::Result<Flow> {
        Ok(Flow::Continue)
    }
    /// Once, at the end, with what the run produced. An error here becomes the run's
    /// outcome ([`RunError::Output`](super::RunError::Output)).
    fn finish(&mut self, _report: &Report) -> io::Result<()> {
        Ok(())
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn begin(&mut self, run: &RunHeader) -> io::Result<()> {
        (**self).begin(run)
    }
    fn sample(&mut self, sample: &Sample) -> io::Result<Flow> {
        (**self).sample(sample)
    }
    fn step(&mut self, step: &StepRecord) -> io::Result<Flow> {
        (**self).step(step)
    }
    fn event(&mut self, event: &Event) -> io::Result<Flow> {
        (**self).event(event)
    }
    fn finish(&mut self, report: &Report) -> io::Result<()> {
        (**self).finish(report)
    }
}

/// Forwards everything to several sinks in turn. A verdict to stop from any of them
/// stops the run. `finish` reaches every sink even when one fails; once one has failed,
/// the sinks after it see a report whose outcome is that failure, so they drop their
/// outputs rather than keep them beside a broken one. The first error is returned.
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
    /// Adds a sink (builder style).
    pub fn with(mut self, sink: &'a mut dyn Sink) -> Self {
        self.sinks.push(sink);
        self
    }
}

impl Sink for Tee<'_> {
    fn begin(&mut self, run: &RunHeader) -> io::Result<()> {
        self.sinks.iter_mut().try_for_each(|k| k.begin(run))
    }
    fn sample(&mut self, s: &Sample) -> io::Result<Flow> {
        self.sinks.iter_mut().try_fold(Flow::Continue, |f, k| Ok(f.and(k.sample(s)?)))
    }
    fn step(&mut self, s: &StepRecord) -> io::Result<Flow> {
        self.sinks.iter_mut().try_fold(Flow::Continue, |f, k| Ok(f.and(k.step(s)?)))
    }
    fn event(&mut self, e: &Event) -> io::Result<Flow> {
        self.sinks.iter_mut().try_fold(Flow::Continue, |f, k| Ok(f.and(k.event(e)?)))
    }
    fn finish(&mut self, report: &Report) -> io::Result<()> {
        let mut failed: Option<(io::Error, Report)> = None;
        for k in &mut self.sinks {
            let r = match &failed {
                Some((_, after)) => k.finish(after),
                None => k.finish(report),
            };
            if let (Err(e), None) = (r, &failed) {
                let after = report.failed_with(io::Error::new(e.kind(), e.to_string()));
                failed = Some((e, after));
            }
        }
        failed.map_or(Ok(()), |(e, _)| Err(e))
    }
}

/// A sink that keeps nothing (for `--no-output` runs and benchmarks).
#[derive(Debug, Default)]
pub struct NullSink;

impl Sink for NullSink {
    fn sample(&mut self, _: &Sample) -> io::Result<Flow> {
        Ok(Flow::Continue)
    }
}

/// Keeps every sample in memory (tests and small sweeps).
#[derive(Debug, Default)]
pub struct VecSink {
    /// The header the run began with.
    pub header: Option<RunHeader>,
    /// Samples in order.
    pub samples: Vec<Sample>,
    /// Accepted steps in order.
    pub steps: Vec<StepRecord>,
    /// Events in order.
    pub events: Vec<Event>,
    /// Whether `finish` was called.
    pub finished: bool,
}

impl Sink for VecSink {
    fn begin(&mut self, run: &RunHeader) -> io::Result<()> {
        self.header = Some(run.clone());
        Ok(())
    }
    fn sample(&mut self, s: &Sample) -> io::Result<Flow> {
        self.samples.push(*s);
        Ok(Flow::Continue)
    }
    fn step(&mut self, s: &StepRecord) -> io::Result<Flow> {
        self.steps.push(*s);
        Ok(Flow::Continue)
    }
    fn event(&mut self, e: &Event) -> io::Result<Flow> {
        self.events.push(e.clone());
        Ok(Flow::Continue)
    }
    fn finish(&mut self, _: &Report) -> io::Result<()> {
        self.finished = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{run, Control, RunError};
    use crate::problem::Problem;
    use crate::scenario::Scenario;

    fn problem() -> Problem {
        let sc = Scenario::from_json(include_str!("../../../../scenarios/quick-release.json")).unwrap();
        Problem::new(&sc).unwrap()
    }

    /// Records the order of calls and stops after `stop_at` samples.
    #[derive(Default)]
    struct Log {
        calls: Vec<&'static str>,
        samples: u64,
        stop_at: Option<u64>,
        finished_with: Option<(u64, bool)>,
        fail_finish: bool,
    }

    impl Sink for Log {
        fn begin(&mut self, run: &RunHeader) -> io::Result<()> {
            assert_eq!(run.name, "quick-release");
            self.calls.push("begin");
            Ok(())
        }
        fn sample(&mut self, _: &Sample) -> io::Result<Flow> {
            self.samples += 1;
            if self.calls.last() != Some(&"sample") {
                self.calls.push("sample");
            }
            Ok(if self.stop_at.is_some_and(|k| self.samples >= k) { Flow::Stop } else { Flow::Continue })
        }
        fn finish(&mut self, report: &Report) -> io::Result<()> {
            self.calls.push("finish");
            self.finished_with = Some((report.samples, report.worth_keeping()));
            if self.fail_finish {
                return Err(io::Error::other("finish failed (test)"));
            }
            Ok(())
        }
    }

    #[test]
    fn a_run_calls_begin_once_then_the_items_then_finish_once_with_the_report() {
        let p = problem();
        let mut log = Log::default();
        let r = run(&p, &mut log, &Control::default());
        assert!(r.outcome.is_ok(), "{:?}", r.outcome);
        assert_eq!(log.calls.first(), Some(&"begin"));
        assert_eq!(log.calls.last(), Some(&"finish"));
        assert_eq!(log.calls.iter().filter(|c| **c == "begin" || **c == "finish").count(), 2);
        assert_eq!(log.finished_with, Some((p.header().expected_samples, true)));
        assert_eq!(r.samples, p.header().expected_samples);
    }

    #[test]
    fn a_stop_verdict_ends_the_run_after_the_step_in_progress() {
        let p = problem();
        let mut all = VecSink::default();
        let full = run(&p, &mut all, &Control::default());
        let mut log = Log { stop_at: Some(100), ..Log::default() };
        let mut rec = VecSink::default();
        let r = {
            let mut tee = Tee::new().with(&mut log).with(&mut rec);
            run(&p, &mut tee, &Control::default())
        };
        let t = match r.outcome {
            Err(RunError::Stopped { t }) => t,
            other => panic!("expected a stop, got {other:?}"),
        };
        assert_eq!(r.stats.steps as usize, rec.steps.len());
        // The step that delivered sample 100 is the last one taken, and it was finished:
        // every grid sample it covers was delivered, none after it.
        let last_step = rec.steps.last().unwrap();
        assert_eq!(last_step.t, t);
        let covered = all.samples.iter().filter(|s| s.state.t < t - 1e-9).count();
        assert!(rec.samples.len() >= 100 && rec.samples.len() <= covered + 1, "{} of {covered}", rec.samples.len());
        assert_eq!(&all.samples[..rec.samples.len()], &rec.samples[..], "the samples before the stop are the run's");
        assert!(rec.samples.len() < full.samples as usize);
        assert!(log.finished_with.is_some() && rec.finished);
    }

    #[test]
    fn a_failing_finish_is_the_outcome_and_the_sinks_after_it_drop_their_output() {
        let p = problem();
        let mut bad = Log { fail_finish: true, ..Log::default() };
        let mut after = Log::default();
        let r = {
            let mut tee = Tee::new().with(&mut bad).with(&mut after);
            run(&p, &mut tee, &Control::default())
        };
        match &r.outcome {
            Err(RunError::Output(e)) => assert!(e.to_string().contains("finish failed"), "{e}"),
            other => panic!("the failure was lost: {other:?}"),
        }
        assert_eq!(bad.finished_with.map(|f| f.1), Some(true));
        assert_eq!(after.finished_with.map(|f| f.1), Some(false), "the sink after a failed one kept its output");
    }
}

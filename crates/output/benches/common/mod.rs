//! What the benches share: a recorded run handed to a sink as a run hands it over.

use sedof_core::integrate::{Sink, VecSink};
use sedof_core::problem::Problem;

/// Hands `recorded` to `sink` as a run does (`begin`, the events, then each step after
/// the samples it covers), without integrating anything; `finish` is the caller's.
pub fn feed<S: Sink>(sink: &mut S, problem: &Problem, recorded: &VecSink) {
    sink.begin(problem.header()).unwrap();
    let mut samples = recorded.samples.iter().peekable();
    for e in &recorded.events {
        let _ = sink.event(e).unwrap();
    }
    for st in &recorded.steps {
        while let Some(s) = samples.next_if(|s| s.state.t <= st.t) {
            let _ = sink.sample(s).unwrap();
        }
        let _ = sink.step(st).unwrap();
    }
    for s in samples {
        let _ = sink.sample(s).unwrap();
    }
}

//! The progress bar of `sedof run`: a sink beside the outputs that watches the sample
//! times. The bar appears only on a terminal (stderr), only without `-q`, and only once
//! the run has taken [`DELAY`] of wall time, so short runs print nothing but their
//! closing line.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sedof_core::integrate::{Flow, Report, Sink};
use sedof_core::problem::Sample;
use std::io::{self, IsTerminal};
use std::time::{Duration, Instant};

/// Wall time after which a bar is shown.
pub const DELAY: Duration = Duration::from_secs(1);

/// Watches samples and draws the bar once the run is slow enough to want one.
pub struct Progress {
    enabled: bool,
    started: Instant,
    duration: f64,
    bar: Option<ProgressBar>,
    seen: u64,
}

impl Progress {
    /// A watcher for a run of `duration` simulated seconds; `quiet` (or a stderr that is
    /// not a terminal) turns it off.
    pub fn new(duration: f64, quiet: bool) -> Self {
        Self { enabled: !quiet && io::stderr().is_terminal(), started: Instant::now(), duration, bar: None, seen: 0 }
    }

    fn update(&mut self, t: f64) {
        let pos = ((t / self.duration).clamp(0.0, 1.0) * 1000.0) as u64;
        if let Some(b) = &self.bar {
            b.set_position(pos);
            return;
        }
        if self.started.elapsed() >= DELAY {
            let b = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template(
                    "run [{bar:30}] {percent:>3}% of the simulated time, {elapsed} (eta {eta})",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b.set_position(pos);
            self.bar = Some(b);
        }
    }
}

impl Sink for Progress {
    fn sample(&mut self, s: &Sample) -> io::Result<Flow> {
        self.seen += 1;
        // The clock is read every 64 samples: cheap next to writing them.
        if self.enabled && self.seen % 64 == 1 {
            self.update(s.state.t);
        }
        Ok(Flow::Continue)
    }
    /// Removes the bar (before the closing line is printed).
    fn finish(&mut self, _: &Report) -> io::Result<()> {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        Ok(())
    }
}

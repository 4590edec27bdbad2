//! The run loop: phase by phase, and within a phase step by step, for every method. The
//! backends are [`Stepper`]s over the phase's right-hand side (Eq. (C.1)); the driver asks
//! one for each accepted step, checks the state, keeps the budgets, emits the grid samples
//! the step covers (on the stepper's interpolant) and the step record, and books the
//! stepper's counts into the run's statistics.

use super::stepper::{Counts, Span, Step, StepError, Stepper, Verdict};
use super::{auto, explicit, implicit, Control, Flow, Report, RunError, Sink, StateReport, Stats, StepRecord};
use crate::model::activation::{ActivationDynamics, Drive};
use crate::problem::{EventTotals, Impossible, Phase, Problem, Sample, Snapshot};
use crate::scenario::{grid_count, Method};
use std::sync::atomic::Ordering;
use std::time::Instant;

/// Runs `problem` to its duration (or to the first failure or stop verdict), streaming
/// into `sink`: `begin` with the problem's header, the samples, steps and events, then
/// `finish` with the report, which is returned.
pub fn run(problem: &Problem, sink: &mut dyn Sink, control: &Control) -> Report {
    let method = problem.solver().method;
    let mut d = Driver::new(problem, sink, control);
    let outcome = d.sink.begin(problem.header()).map_err(RunError::from).and_then(|()| d.run_all());
    if let Err(e) = &outcome {
        if d.last.is_none() || !matches!(e, RunError::Output(_)) {
            d.last = Some(d.last_state_sample());
        }
    }
    let mut report = Report {
        outcome,
        method,
        stats: d.stats,
        samples: d.k,
        events: d.events,
        last: d.last,
        max_residual: d.max_residual,
        max_energy_term: d.max_term,
        wall_time_s: d.started.elapsed().as_secs_f64(),
    };
    if let Err(e) = d.sink.finish(&report) {
        report.outcome = Err(RunError::Output(e));
    }
    report
}

/// The run's state between steps: grid, budgets, checks, sinks.
struct Driver<'a> {
    p: &'a Problem,
    sink: &'a mut dyn Sink,
    control: &'a Control,
    stats: Stats,
    /// Next grid index.
    k: u64,
    n_grid: u64,
    rate: f64,
    /// Grid points within this of an event time count as on it.
    grid_tol: f64,
    ev: EventTotals,
    events: u64,
    started: Instant,
    last: Option<Sample>,
    max_residual: f64,
    max_term: f64,
    /// The latest accepted state, for failure reports.
    last_t: f64,
    last_y: Vec<f64>,
    last_phase: Option<Phase>,
    /// A sink asked to stop: the run ends at the next budget check (after this step).
    stop_asked: bool,
    /// Scratch buffer for interpolated states.
    scratch: Vec<f64>,
}

impl<'a> Driver<'a> {
    fn new(p: &'a Problem, sink: &'a mut dyn Sink, control: &'a Control) -> Self {
        let rate = p.output_rate();
        Driver {
            p,
            sink,
            control,
            stats: Stats::default(),
            k: 0,
            n_grid: grid_count(p.duration(), rate),
            rate,
            grid_tol: 1e-6 / rate,
            ev: EventTotals::default(),
            events: 0,
            started: Instant::now(),
            last: None,
            max_residual: 0.0,
            max_term: 0.0,
            last_t: 0.0,
            last_y: Vec::new(),
            last_phase: None,
            stop_asked: false,
            scratch: Vec::new(),
        }
    }

    fn grid_time(&self, k: u64) -> f64 {
        k as f64 / self.rate
    }

    fn run_all(&mut self) -> Result<(), RunError> {
        let p = self.p;
        let (ph0, y0) = p.initial();
        let mut y = y0.to_vec();
        let mut next = Vec::with_capacity(y.len());
        let mut events = Vec::new();
        // Events at t = 0 (a release or a step at the very start) apply before anything.
        let mut ph = p.transition(&ph0, 0.0, &y, &mut next, &mut events);
        std::mem::swap(&mut y, &mut next);
        self.book_events(&mut events)?;
        let mut t = 0.0;
        let stops = p.stops().to_vec();
        for (i, &stop) in stops.iter().enumerate() {
            let final_phase = i + 1 == stops.len();
            // `accept_state` records the phase together with its state: setting the phase
            // first left a new phase beside the old phase's state when the state after a
            // jump was refused (found by tests/fuzz.rs: an index panic in the report).
            self.accept_state(&ph, t, &y)?;
            self.emit_grid_at_start(&ph, t, &y)?;
            // Events exactly at the duration: integrate up to it like any stop, apply
            // the jump, and give the last grid point the state after it.
            let end_events = final_phase && p.has_event_at(stop);
            self.integrate_phase(&ph, t, stop, &mut y, final_phase && !end_events)?;
            self.stats.phases += 1;
            if final_phase {
                if end_events {
                    ph = p.transition(&ph, stop, &y, &mut next, &mut events);
                    std::mem::swap(&mut y, &mut next);
                    self.book_events(&mut events)?;
                    self.accept_state(&ph, stop, &y)?;
                    self.emit_grid_at_start(&ph, stop, &y)?;
                }
                self.emit_remaining(&ph, stop, &y)?;
                self.last = Some(self.p.sample(&ph, stop, &y, &self.ev));
                break;
            }
            ph = p.transition(&ph, stop, &y, &mut next, &mut events);
            std::mem::swap(&mut y, &mut next);
            self.book_events(&mut events)?;
            t = stop;
        }
        Ok(())
    }

    fn book_events(&mut self, events: &mut Vec<crate::problem::Event>) -> Result<(), RunError> {
        for e in events.drain(..) {
            self.ev.add(&e);
            self.events += 1;
            let flow = self.sink.event(&e)?;
            self.heed(flow);
        }
        Ok(())
    }

    /// Integrates `ph` from `t0` to `t1` with the scenario's method; `y` ends as the state
    /// at `t1`. One match arm per backend.
    fn integrate_phase(&mut self, ph: &Phase, t0: f64, t1: f64, y: &mut [f64], fin: bool) -> Result<(), RunError> {
        let p = self.p;
        let opts = p.solver();
        let rhs = |t: f64, x: &[f64], dy: &mut [f64]| p.rhs(ph, t, x, dy);
        let span =
            Span { rhs: &rhs, t0, t1, y0: y.to_vec(), rtol: opts.rtol, atol: opts.atol, budget: self.steps_left() };
        let run = |s: &mut dyn Stepper| self.drive(s, ph, t0, t1, y, fin);
        let built = match opts.method {
            Method::Dopri5 => explicit::with_stepper(&span, run),
            Method::Auto => auto::with_stepper(&span, run),
            m @ (Method::Bdf | Method::Esdirk34 | Method::TrBdf2 | Method::Tsit45) => {
                implicit::with_stepper(&span, m, run)
            }
        };
        built.unwrap_or_else(|e| Err(self.step_error(e)))
    }

    /// Steps `s` from `t0` to `t1`, each accepted step through [`Driver::accepted`], then
    /// books its final counts (after a failure too).
    fn drive(
        &mut self,
        s: &mut dyn Stepper,
        ph: &Phase,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        fin: bool,
    ) -> Result<(), RunError> {
        let base = self.stats;
        let mut result = Ok(());
        if t0 < t1 {
            result = loop {
                let next = s.step(self.steps_left());
                self.book(base, s.stats());
                let step = match next {
                    Ok(step) => step,
                    Err(e) => break Err(self.step_error(e)),
                };
                y.copy_from_slice(s.state());
                if let Err(e) = self.accepted(ph, &step, y, fin, s) {
                    break Err(e);
                }
                if step.verdict == Verdict::Reached {
                    break Ok(());
                }
            };
        }
        let counts = s.settle();
        self.book(base, counts);
        result
    }

    /// The run's counts: those before the current stepper plus its own.
    fn book(&mut self, base: Stats, c: Counts) {
        self.stats.rejected = base.rejected + c.rejected;
        self.stats.rhs_evals = base.rhs_evals + c.rhs_evals;
        self.stats.switches = base.switches + c.switches;
    }

    /// A stepper's failure, with the last accepted state.
    fn step_error(&self, e: StepError) -> RunError {
        let state = self.last_state();
        match e {
            StepError::StepSizeTooSmall { method, t } => RunError::StepSizeUnderflow { t, method, state },
            StepError::Failed { method, t, message } => RunError::Solver { method, t, message, state },
        }
    }

    /// Grid points at the phase start (on an event: after the jump).
    fn emit_grid_at_start(&mut self, ph: &Phase, t: f64, y: &[f64]) -> Result<(), RunError> {
        while self.k < self.n_grid && self.grid_time(self.k) <= t + self.grid_tol {
            let tk = self.grid_time(self.k);
            let s = self.p.sample(ph, tk.max(ph.t0), y, &self.ev);
            self.emit(s, tk)?;
        }
        Ok(())
    }

    /// Whatever grid points remain at the very end (rounding of `duration · rate`).
    fn emit_remaining(&mut self, ph: &Phase, t_end: f64, y: &[f64]) -> Result<(), RunError> {
        while self.k < self.n_grid {
            let tk = self.grid_time(self.k);
            let s = self.p.sample(ph, t_end, y, &self.ev);
            self.emit(s, tk)?;
        }
        Ok(())
    }

    /// Remembers a sink's verdict to stop.
    fn heed(&mut self, flow: Flow) {
        self.stop_asked |= flow == Flow::Stop;
    }

    fn emit(&mut self, mut s: Sample, tk: f64) -> Result<(), RunError> {
        s.state.t = tk;
        let term = [s.w_m, s.w_ae, s.q_pde, s.q_sde, s.e_se - self.p.e_se0(), s.q_events, s.e_pee - self.p.e_pee0()]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        self.max_term = self.max_term.max(term);
        self.max_residual = self.max_residual.max(s.residual.abs());
        let flow = self.sink.sample(&s)?;
        self.heed(flow);
        self.k += 1;
        Ok(())
    }

    /// After each accepted step of `s` from `t_prev` to `t`, with the new state `y`:
    /// checks the state and the budgets, emits the grid points the step covers (on the
    /// stepper's interpolant) and the step record.
    fn accepted(&mut self, ph: &Phase, step: &Step, y: &[f64], fin: bool, s: &mut dyn Stepper) -> Result<(), RunError> {
        let (t_prev, t) = (step.t_prev, step.t);
        self.stats.steps += 1;
        if let Err(e) = self.accept_state(ph, t, y) {
            // A step can overshoot far past l_AE = 0 or l_M = 0 (a force clamp moves the
            // AE at constant speed, so the explicit method takes long steps): locate the
            // crossing on the step's interpolant, keep the samples before it, and report
            // the time and state where the quantity actually left its range.
            return match e {
                e @ RunError::ImpossibleState { .. } => Err(self.impossible_in_step(ph, t_prev, t, y.len(), s, e)),
                e => Err(e),
            };
        }
        let end = if fin { t + self.grid_tol } else { t - self.grid_tol };
        let mut buf = std::mem::take(&mut self.scratch);
        buf.resize(y.len(), 0.0);
        while self.k < self.n_grid && self.grid_time(self.k) <= end {
            let tk = self.grid_time(self.k);
            let ti = tk.clamp(t_prev, t);
            s.interpolate(ti, &mut buf);
            let sample = self.p.sample(ph, ti, &buf, &self.ev);
            if let Err(e) = self.emit(sample, tk) {
                self.scratch = buf;
                return Err(e);
            }
        }
        self.scratch = buf;
        let rec = StepRecord {
            t,
            h: t - t_prev,
            method: step.method,
            rhs_evals: self.stats.rhs_evals,
            rejected: self.stats.rejected,
            switched: step.switched,
        };
        let flow = self.sink.step(&rec)?;
        self.heed(flow);
        self.check_budgets(ph, t, y)
    }

    /// Bisects the interpolant of a step from `t_prev` (a possible state) to `t` (an
    /// impossible one, see [`Problem::impossible`]) for the first impossible time, emits
    /// the grid points before it and returns the failure at that time.
    fn impossible_in_step(
        &mut self,
        ph: &Phase,
        t_prev: f64,
        t: f64,
        n: usize,
        stepper: &mut dyn Stepper,
        at_step_end: RunError,
    ) -> RunError {
        let mut buf = vec![0.0; n];
        let mut possible = |tau: f64, buf: &mut Vec<f64>, p: &Problem| {
            stepper.interpolate(tau, buf);
            p.impossible(&p.snapshot(ph, tau, buf)).is_none()
        };
        let (mut lo, mut hi) = (t_prev, t);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if possible(mid, &mut buf, self.p) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        while self.k < self.n_grid && self.grid_time(self.k) <= lo {
            let tk = self.grid_time(self.k);
            stepper.interpolate(tk.max(t_prev), &mut buf);
            let s = self.p.sample(ph, tk.max(t_prev), &buf, &self.ev);
            if let Err(e) = self.emit(s, tk) {
                return e;
            }
        }
        stepper.interpolate(lo, &mut buf);
        self.last_t = lo;
        self.last_y.clone_from(&buf);
        stepper.interpolate(hi, &mut buf);
        let s = self.p.snapshot(ph, hi, &buf);
        // The interpolant at the step end is the accepted state, impossible by
        // construction; should it disagree, the step end's own failure is reported.
        match self.p.impossible(&s) {
            Some(i) => impossible_error(i, &s, hi),
            None => at_step_end,
        }
    }

    /// Checks an accepted state and remembers it.
    fn accept_state(&mut self, ph: &Phase, t: f64, y: &[f64]) -> Result<(), RunError> {
        let s = self.p.snapshot(ph, t, y);
        let state = StateReport::from(&s);
        if !y.iter().all(|v| v.is_finite()) || !s.f_m.is_finite() || !s.v_m.is_finite() {
            return Err(RunError::NonFinite { t, state });
        }
        if let Some(i) = self.p.impossible(&s) {
            return Err(impossible_error(i, &s, t));
        }
        if let Drive::Excited { dynamics: ActivationDynamics::Hatze(h), .. } = &self.p.drive {
            if h.rho(s.l_ae).is_none() {
                return Err(RunError::HatzeRange { k: h.k, t, state });
            }
        }
        self.last_t = t;
        self.last_y.clear();
        self.last_y.extend_from_slice(y);
        self.last_phase = Some(*ph);
        Ok(())
    }

    /// Step, wall-clock, cancel and stop-verdict checks.
    fn check_budgets(&mut self, ph: &Phase, t: f64, y: &[f64]) -> Result<(), RunError> {
        let opts = &self.p.solver();
        if self.stats.steps + self.stats.rejected >= opts.max_steps {
            let state = StateReport::from(&self.p.snapshot(ph, t, y));
            return Err(RunError::StepBudget { max_steps: opts.max_steps, t, state });
        }
        if let Some(limit) = opts.max_wall_time {
            if self.started.elapsed().as_secs_f64() > limit {
                let state = StateReport::from(&self.p.snapshot(ph, t, y));
                return Err(RunError::WallBudget { limit, t, state });
            }
        }
        if let Some(flag) = &self.control.cancel {
            if flag.load(Ordering::Relaxed) {
                return Err(RunError::Interrupted { t });
            }
        }
        if self.stop_asked {
            return Err(RunError::Stopped { t });
        }
        Ok(())
    }

    /// Steps left in the budget.
    fn steps_left(&self) -> u64 {
        self.p.solver().max_steps.saturating_sub(self.stats.steps + self.stats.rejected)
    }

    /// The state report of the last accepted state.
    fn last_state(&self) -> StateReport {
        match &self.last_phase {
            Some(ph) if !self.last_y.is_empty() => StateReport::from(&self.p.snapshot(ph, self.last_t, &self.last_y)),
            _ => {
                let (ph, y) = self.p.initial();
                StateReport::from(&self.p.snapshot(&ph, 0.0, y))
            }
        }
    }

    fn last_state_sample(&self) -> Sample {
        match &self.last_phase {
            Some(ph) if !self.last_y.is_empty() => self.p.sample(ph, self.last_t, &self.last_y, &self.ev),
            _ => {
                let (ph, y) = self.p.initial();
                self.p.sample(&ph, 0.0, y, &self.ev)
            }
        }
    }
}

/// The failure for the impossible quantity `i` of snapshot `s` at `t`.
fn impossible_error(i: Impossible, s: &Snapshot, t: f64) -> RunError {
    let state = StateReport::from(s);
    RunError::ImpossibleState { symbol: i.symbol, t, value: i.value, unit: i.unit, cause: i.cause, state }
}

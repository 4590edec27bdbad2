//! `auto`: a [`Stepper`] wrapped around two: `dopri5` first, and `bdf` from the current
//! state once `dopri5` flags stiffness ([`Verdict::Stiff`]) or a stall
//! ([`Verdict::Stalled`]). The switch happens when the driver asks for the step after
//! the flagged one, so the flagged step is booked and sampled on `dopri5`'s interpolant
//! first; a span switches at most once, and the first `bdf` step says so
//! ([`Step::switched`]). In a run the span is one phase of Eq. (C.1).

use super::explicit;
use super::implicit::Slot;
use super::stepper::{Counts, Span, Step, StepError, Stepper, Verdict};
use crate::scenario::Method;

/// Runs `f` with an `auto` stepper for `span`.
pub fn with_stepper<R>(span: &Span<'_>, f: impl FnOnce(&mut dyn Stepper) -> R) -> Result<R, StepError> {
    let mut slot = Slot::default();
    let mut auto = Auto::new(span, &mut slot)?;
    Ok(f(&mut auto))
}

/// The wrapper: the explicit stepper, and the stiff one once switched.
pub struct Auto<'s, 'a> {
    span: Span<'a>,
    first: Box<dyn Stepper + 'a>,
    second: Option<Box<dyn Stepper + 's>>,
    /// Where the stiff stepper's problem will live (taken at the switch).
    slot: Option<&'s mut Slot<'a>>,
    /// End of a flagged explicit step: switch there before the next step.
    pending: Option<f64>,
    switches: u64,
}

impl<'s, 'a: 's> Auto<'s, 'a> {
    /// Starts `span` on `dopri5`; `slot` will hold the `bdf` problem after a switch.
    pub fn new(span: &Span<'a>, slot: &'s mut Slot<'a>) -> Result<Self, StepError> {
        let first = explicit::boxed(span)?;
        Ok(Auto { span: span.clone(), first, second: None, slot: Some(slot), pending: None, switches: 0 })
    }

    fn active(&mut self) -> &mut (dyn Stepper + 's) {
        match &mut self.second {
            Some(s) => &mut **s,
            None => &mut *self.first,
        }
    }

    /// Builds `bdf` from the explicit stepper's current time and state.
    fn switch(&mut self, budget: u64, t: f64) -> Result<(), StepError> {
        self.switches += 1;
        let span = Span { t0: t, y0: self.first.state().to_vec(), budget, ..self.span };
        let Some(slot) = self.slot.take() else {
            let message = "auto switches once per span".to_string();
            return Err(StepError::Failed { method: Method::Bdf, t, message });
        };
        self.second = Some(slot.stepper(&span, Method::Bdf)?);
        Ok(())
    }
}

impl<'s, 'a: 's> Stepper for Auto<'s, 'a> {
    fn step(&mut self, budget: u64) -> Result<Step, StepError> {
        if let Some(t) = self.pending.take() {
            self.switch(budget, t)?;
            let mut step = self.active().step(budget)?;
            step.switched = true;
            return Ok(step);
        }
        let step = self.active().step(budget)?;
        if self.second.is_none() && matches!(step.verdict, Verdict::Stiff | Verdict::Stalled) {
            self.pending = Some(step.t);
        }
        Ok(step)
    }

    fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        self.active().interpolate(t, out);
    }

    fn state(&self) -> &[f64] {
        match &self.second {
            Some(s) => s.state(),
            None => self.first.state(),
        }
    }

    fn stats(&self) -> Counts {
        let second = self.second.as_ref().map_or(Counts::default(), |s| s.stats());
        self.first.stats() + second + Counts { switches: self.switches, ..Counts::default() }
    }

    fn settle(&mut self) -> Counts {
        let second = self.second.as_mut().map_or(Counts::default(), |s| s.settle());
        self.first.settle() + second + Counts { switches: self.switches, ..Counts::default() }
    }
}

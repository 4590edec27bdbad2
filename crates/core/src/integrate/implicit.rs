//! Stiff methods (and `tsit45`) from `diffsol` as [`Stepper`]s: BDF (variable order, NDF),
//! ESDIRK34 and TR-BDF2, all with their own Hermite dense output and exact stop times.
//!
//! Each span builds a fresh `diffsol` problem whose right-hand side is the span's (in a
//! run, Eq. (C.1) of one phase) on slices; the Jacobian-vector product is a forward
//! difference of the same right-hand side (the state has at most ten entries, so this
//! costs a handful of evaluations per Jacobian). The stepper drives `diffsol` through
//! `OdeSolverMethod::step`, `set_stop_time` and `interpolate_inplace`.
//!
//! A `diffsol` solver borrows its problem, so the problem lives in a [`Slot`] owned by the
//! caller's scope ([`with_stepper`] keeps one on its own stack; the `auto` wrapper keeps
//! one for the switch); no stepper refers to itself.
//!
//! Counts: rejected steps are `diffsol`'s error-test failures, booked step by step; the
//! right-hand-side evaluations are booked when the stepper is settled, so the step
//! records of a `diffsol` span show the evaluations up to its start (as before the
//! stepper interface, which kept the output files byte for byte).

use super::stepper::{Counts, Rhs, Span, Step, StepError, Stepper, Verdict};
use crate::problem::MAX_STATES;
use crate::scenario::Method;
use diffsol::error::OdeSolverError;
use diffsol::{
    Closure, ConstantClosure, DiffsolError, NalgebraLU, NalgebraMat, NalgebraVec, OdeBuilder, OdeSolverEquations,
    OdeSolverMethod, OdeSolverProblem, OdeSolverStopReason, UnitCallable,
};
use std::cell::Cell;
use std::rc::Rc;

type M = NalgebraMat<f64>;
type RhsFn<'a> = Box<dyn Fn(&[f64], &[f64], f64, &mut [f64]) + 'a>;
type JacFn<'a> = Box<dyn Fn(&[f64], &[f64], f64, &[f64], &mut [f64]) + 'a>;
type InitFn = Box<dyn Fn(&[f64], f64, &mut [f64])>;
type Eqn<'a> = OdeSolverEquations<
    M,
    Closure<M, RhsFn<'a>, JacFn<'a>>,
    ConstantClosure<M, InitFn>,
    UnitCallable<M>,
    UnitCallable<M>,
    UnitCallable<M>,
    UnitCallable<M>,
>;

/// Where a `diffsol` problem lives while a stepper borrows it.
#[derive(Default)]
pub struct Slot<'a> {
    problem: Option<OdeSolverProblem<Eqn<'a>>>,
}

/// Runs `f` with a stepper of `method` (a `diffsol` method) for `span`.
pub fn with_stepper<R>(span: &Span<'_>, method: Method, f: impl FnOnce(&mut dyn Stepper) -> R) -> Result<R, StepError> {
    let mut slot = Slot::default();
    let mut stepper = slot.stepper(span, method)?;
    Ok(f(&mut *stepper))
}

impl<'a> Slot<'a> {
    /// Builds the problem of `span` into the slot and a stepper of `method` over it.
    pub fn stepper<'s>(&'s mut self, span: &Span<'a>, method: Method) -> Result<Box<dyn Stepper + 's>, StepError> {
        let evals = Rc::new(Cell::new(0u64));
        let t0 = span.t0;
        let fail = |e: DiffsolError| diffsol_error(method, t0, t0, e);
        let problem = self.problem.insert(build(span, &evals).map_err(fail)?);
        match method {
            Method::Bdf => wrap(problem.bdf::<NalgebraLU<f64>>().map_err(fail)?, method, span, evals),
            Method::Esdirk34 => wrap(problem.esdirk34::<NalgebraLU<f64>>().map_err(fail)?, method, span, evals),
            Method::TrBdf2 => wrap(problem.tr_bdf2::<NalgebraLU<f64>>().map_err(fail)?, method, span, evals),
            Method::Tsit45 => wrap(problem.tsit45().map_err(fail)?, method, span, evals),
            Method::Auto | Method::Dopri5 => {
                let message = "not a diffsol method".to_string();
                Err(StepError::Failed { method, t: t0, message })
            }
        }
    }
}

/// The `diffsol` problem of `span`, counting right-hand-side evaluations into `evals`.
fn build<'a>(span: &Span<'a>, evals: &Rc<Cell<u64>>) -> Result<OdeSolverProblem<Eqn<'a>>, DiffsolError> {
    let n = span.y0.len();
    let f: Rhs<'a> = span.rhs;
    let count = Rc::clone(evals);
    let rhs: RhsFn<'a> = Box::new(move |x: &[f64], _p: &[f64], t: f64, dy: &mut [f64]| {
        count.set(count.get() + 1);
        f(t, x, dy);
    });
    let count = Rc::clone(evals);
    let jac: JacFn<'a> = Box::new(move |x: &[f64], _p: &[f64], t: f64, v: &[f64], jv: &mut [f64]| {
        let n = x.len();
        let mut f0 = [0.0; MAX_STATES];
        let mut xp = [0.0; MAX_STATES];
        count.set(count.get() + 2);
        f(t, x, &mut f0[..n]);
        let xn = x.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let vn = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        if vn == 0.0 {
            jv.iter_mut().for_each(|e| *e = 0.0);
            return;
        }
        let eps = 1.49e-8 * xn.max(1e-3) / vn;
        for i in 0..n {
            xp[i] = x[i] + eps * v[i];
        }
        f(t, &xp[..n], jv);
        for i in 0..n {
            jv[i] = (jv[i] - f0[i]) / eps;
        }
    });
    let y0 = span.y0.to_vec();
    let init: InitFn = Box::new(move |_p: &[f64], _t: f64, out: &mut [f64]| out.copy_from_slice(&y0));
    let mut problem = OdeBuilder::<M>::new()
        .t0(span.t0)
        .h0(((span.t1 - span.t0) * 1e-3).max(1e-12))
        .rtol(span.rtol)
        .atol(vec![span.atol; n])
        .rhs_implicit(rhs, jac)
        .init(init, n)
        .build()?;
    problem.ode_options.max_number_timesteps = span.budget.min(usize::MAX as u64) as usize;
    problem.ode_options.max_error_test_failures = 60;
    Ok(problem)
}

fn wrap<'s, 'a: 's, S>(
    mut solver: S,
    method: Method,
    span: &Span<'a>,
    evals: Rc<Cell<u64>>,
) -> Result<Box<dyn Stepper + 's>, StepError>
where
    S: OdeSolverMethod<'s, Eqn<'a>> + 's,
{
    let t0 = solver.state().t;
    if span.t1 > t0 {
        solver.set_stop_time(span.t1).map_err(|e| diffsol_error(method, t0, t0, e))?;
    }
    let rejected0 = solver.get_statistics().number_of_error_test_failures;
    let dense = solver.state().y.clone();
    let y = span.y0.to_vec();
    Ok(Box::new(DiffsolStepper { solver, method, t1: span.t1, t: t0, y, dense, evals, rejected0, settled: false }))
}

/// The time at which diffsol gave up because the step size fell below its minimum, or
/// `None` for every other diffsol error (matched on diffsol's typed error, not its text).
fn step_size_too_small_at(e: &DiffsolError) -> Option<f64> {
    match e {
        DiffsolError::OdeSolverError(OdeSolverError::StepSizeTooSmall { time }) => Some(*time),
        _ => None,
    }
}

/// `e` as a step error of `method`, no earlier than `last_t` (the last accepted time);
/// `t` is the time to report for failures that carry none.
fn diffsol_error(method: Method, last_t: f64, t: f64, e: DiffsolError) -> StepError {
    if let Some(time) = step_size_too_small_at(&e) {
        return StepError::StepSizeTooSmall { method, t: last_t.max(time) };
    }
    StepError::Failed { method, t: last_t.max(t), message: e.to_string() }
}

struct DiffsolStepper<S> {
    solver: S,
    method: Method,
    t1: f64,
    /// End of the last accepted step, and the state there.
    t: f64,
    y: Vec<f64>,
    /// Interpolation buffer.
    dense: NalgebraVec<f64>,
    evals: Rc<Cell<u64>>,
    /// Error-test failures when the stepper was built.
    rejected0: usize,
    settled: bool,
}

impl<'s, 'a: 's, S> Stepper for DiffsolStepper<S>
where
    S: OdeSolverMethod<'s, Eqn<'a>>,
{
    fn step(&mut self, _budget: u64) -> Result<Step, StepError> {
        if self.t >= self.t1 {
            let message = "stepped again after reaching the stop time".to_string();
            return Err(StepError::Failed { method: self.method, t: self.t, message });
        }
        let t_prev = self.t;
        let reason = self.solver.step().map_err(|e| diffsol_error(self.method, t_prev, t_prev, e))?;
        let state = self.solver.state();
        self.t = state.t;
        for (i, yi) in self.y.iter_mut().enumerate() {
            *yi = state.y[i];
        }
        let reached = matches!(reason, OdeSolverStopReason::TstopReached) || self.t >= self.t1;
        let verdict = if reached { Verdict::Reached } else { Verdict::Continue };
        Ok(Step { t_prev, t: self.t, method: self.method, switched: false, verdict })
    }

    fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        if self.solver.interpolate_inplace(t, &mut self.dense).is_ok() {
            for (i, o) in out.iter_mut().enumerate() {
                *o = self.dense[i];
            }
        }
    }

    fn state(&self) -> &[f64] {
        &self.y
    }

    fn stats(&self) -> Counts {
        let rejected = (self.solver.get_statistics().number_of_error_test_failures - self.rejected0) as u64;
        let rhs_evals = if self.settled { self.evals.get() } else { 0 };
        Counts { rejected, rhs_evals, switches: 0 }
    }

    fn settle(&mut self) -> Counts {
        self.settled = true;
        self.stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use diffsol::NalgebraLU;

    /// `y' = y^2`, `y(0) = 1` blows up at `t = 1`; BDF asked to go to `t = 2` must shrink
    /// its step below the minimum just before `t = 1` and report it as a typed error.
    #[test]
    fn bdf_blow_up_is_a_typed_step_size_failure_with_its_time() {
        let mut problem = OdeBuilder::<NalgebraMat<f64>>::new()
            .t0(0.0)
            .h0(1e-3)
            .rtol(1e-8)
            .atol(vec![1e-10])
            .rhs_implicit(
                |x: &[f64], _p: &[f64], _t: f64, dy: &mut [f64]| dy[0] = x[0] * x[0],
                |x: &[f64], _p: &[f64], _t: f64, v: &[f64], jv: &mut [f64]| jv[0] = 2.0 * x[0] * v[0],
            )
            .init(|_p, _t, out: &mut [f64]| out[0] = 1.0, 1)
            .build()
            .expect("problem builds");
        problem.ode_options.min_timestep = 1e-9;
        problem.ode_options.max_error_test_failures = 60;
        let mut solver = problem.bdf::<NalgebraLU<f64>>().expect("solver builds");
        solver.set_stop_time(2.0).expect("stop time is ahead");
        let err = loop {
            match solver.step() {
                Ok(OdeSolverStopReason::TstopReached) => panic!("a blow-up cannot reach t = 2"),
                Ok(_) => continue,
                Err(e) => break e,
            }
        };
        let time = step_size_too_small_at(&err).unwrap_or_else(|| panic!("not a step-size failure: {err}"));
        assert!(time > 0.99 && time < 1.0, "blow-up time {time} should sit just before t = 1");
        // Today's message text is kept (it reaches users through RunError::Solver otherwise).
        assert!(err.to_string().contains("Step size is too small"), "{err}");
    }

    #[test]
    fn other_diffsol_errors_are_not_step_size_failures() {
        let e = DiffsolError::from(OdeSolverError::TooManyErrorTestFailures { time: 0.5, num_failures: 60 });
        assert_eq!(step_size_too_small_at(&e), None);
        let e = DiffsolError::Other("step size too small".into());
        assert_eq!(step_size_too_small_at(&e), None, "text alone must not decide");
    }
}

//! `dopri5` from `ode_solvers`: Dormand-Prince 5(4) with its own 4th-order dense output
//! and its stiffness detection (Hairer's test on the last two stages).
//!
//! `ode_solvers` integrates whole intervals and keeps every step in memory, so the driver
//! hands it chunks of at most [`CHUNK`] steps (stopping it through `solout`) and restarts
//! from the last state and step size; memory stays flat however long the run.
//!
//! The state is a stack vector (`SVector<f64, N>`, one instantiation per state count of
//! [`Layout`](crate::problem::Layout)): with a heap `DVector` every stage, every step's
//! dense-output coefficients and every interpolated sample allocated, which cost more
//! than the right-hand side itself.
//!
//! Only `Dopri5` is offered from this crate: its `Dop853` uses a wrong node for
//! time-dependent right-hand sides (upstream issue, fix unmerged), and every kinematic
//! phase here depends on `t`.

use super::driver::Driver;
use super::RunError;
use crate::problem::MAX_STATES;
use crate::problem::{Phase, Problem};
use crate::scenario::Method;
use ode_solvers::continuous_output_model::ContinuousOutputModel;
use ode_solvers::dop_shared::{IntegrationError, OutputType};
use ode_solvers::{Dopri5, SVector, System};
use std::cell::Cell;

/// Steps per chunk handed to `ode_solvers`.
pub const CHUNK: usize = 512;

/// In `auto` mode, a chunk that advances less than this share of its phase counts as a
/// stall (steps per unit time exploding) and triggers the switch.
const STALL_SHARE: f64 = 0.01;

/// Stiffness test interval (`ode_solvers` default 1000): tested early so `auto` switches
/// after a few hundred steps rather than a few thousand.
const N_STIFF: u32 = 100;

struct Rhs<'a, const N: usize> {
    p: &'a Problem,
    ph: Phase,
    evals: Cell<u64>,
    /// Times and states of the accepted steps of the current chunk.
    steps: Vec<(f64, SVector<f64, N>)>,
    stop_after: usize,
}

/// `ode_solvers` owns its system; lending it a reference lets the driver read the steps
/// back after the chunk.
struct Lend<'r, 'a, const N: usize>(&'r mut Rhs<'a, N>);

impl<const N: usize> System<f64, SVector<f64, N>> for Lend<'_, '_, N> {
    fn system(&self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        let r = &*self.0;
        r.evals.set(r.evals.get() + 1);
        r.p.rhs(&r.ph, t, y.as_slice(), dy.as_mut_slice());
    }

    fn solout(&mut self, t: f64, y: &SVector<f64, N>, _dy: &SVector<f64, N>) -> bool {
        self.0.steps.push((t, *y));
        self.0.steps.len() >= self.0.stop_after
    }
}

/// Integrates `ph` from `t0` to `t1`. Returns `Some(t)` when `switch_on_stiffness` is set
/// and the method gave up at `t` (the state `y` is then the one at `t`).
pub(super) fn dopri5(
    d: &mut Driver,
    ph: &Phase,
    t0: f64,
    t1: f64,
    y: &mut [f64],
    fin: bool,
    switch_on_stiffness: bool,
) -> Result<Option<f64>, RunError> {
    // One instantiation per state count a layout can have: 1 mechanical state and the
    // 4 quadratures that every phase has, up to MAX_STATES.
    const _: () = assert!(MAX_STATES == 10);
    match y.len() {
        5 => sized::<5>(d, ph, t0, t1, y, fin, switch_on_stiffness),
        6 => sized::<6>(d, ph, t0, t1, y, fin, switch_on_stiffness),
        7 => sized::<7>(d, ph, t0, t1, y, fin, switch_on_stiffness),
        8 => sized::<8>(d, ph, t0, t1, y, fin, switch_on_stiffness),
        9 => sized::<9>(d, ph, t0, t1, y, fin, switch_on_stiffness),
        10 => sized::<10>(d, ph, t0, t1, y, fin, switch_on_stiffness),
        n => unreachable!("a layout has 5 to {MAX_STATES} states, not {n}"),
    }
}

fn sized<const N: usize>(
    d: &mut Driver,
    ph: &Phase,
    t0: f64,
    t1: f64,
    y: &mut [f64],
    fin: bool,
    switch_on_stiffness: bool,
) -> Result<Option<f64>, RunError> {
    let opts = d.p.solver();
    let mut t = t0;
    let mut h = 0.0;
    let span = t1 - t0;
    while t < t1 {
        let limit = CHUNK.min(d.steps_left().max(1) as usize);
        let mut sys =
            Rhs::<N> { p: d.p, ph: *ph, evals: Cell::new(0), steps: Vec::with_capacity(limit), stop_after: limit };
        let mut solver = Dopri5::from_param(
            Lend(&mut sys),
            t,
            t1,
            0.0,
            SVector::<f64, N>::from_column_slice(y),
            opts.rtol,
            opts.atol,
            0.9,
            0.04,
            0.2,
            10.0,
            span,
            h,
            u32::MAX,
            N_STIFF,
            OutputType::Continuous,
        );
        let mut dense = ContinuousOutputModel::new();
        let result = solver.integrate_with_continuous_output_model(&mut dense);
        drop(solver);
        let chunk_start = t;
        if let Ok(stats) = &result {
            d.stats.rejected += stats.rejected_steps as u64;
        }
        d.stats.rhs_evals += sys.evals.get();
        // Report the accepted steps of the chunk.
        let mut t_prev = t;
        let mut interp = |ti: f64, out: &mut [f64]| {
            if let Some(v) = dense.evaluate(ti) {
                out.copy_from_slice(v.as_slice());
            }
        };
        for (i, (ts, ys)) in sys.steps.iter().enumerate() {
            if i + 1 == sys.steps.len() {
                h = ts - t_prev;
            }
            d.accepted(ph, Method::Dopri5, t_prev, *ts, ys.as_slice(), fin, &mut interp)?;
            t_prev = *ts;
            y.copy_from_slice(ys.as_slice());
        }
        t = t_prev;
        match result {
            Ok(_) => {}
            Err(IntegrationError::StiffnessDetected { .. }) if switch_on_stiffness => return Ok(Some(t)),
            Err(IntegrationError::StiffnessDetected { .. }) => {
                // Plain dopri5 was asked for: carry on explicitly (the test fires again
                // later if it stays stiff), as the user chose.
            }
            Err(IntegrationError::StepSizeUnderflow { x }) => {
                return Err(RunError::StepSizeUnderflow { t: x, method: Method::Dopri5, state: d.last_state() })
            }
            Err(IntegrationError::MaxNumStepReached { .. }) => {
                d.check_budgets(ph, t, y)?;
            }
        }
        if sys.steps.is_empty() && t < t1 {
            return Err(RunError::StepSizeUnderflow { t, method: Method::Dopri5, state: d.last_state() });
        }
        if switch_on_stiffness && t < t1 && sys.steps.len() >= CHUNK && (t - chunk_start) < STALL_SHARE * span {
            return Ok(Some(t));
        }
    }
    Ok(None)
}

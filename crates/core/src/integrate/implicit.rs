//! Stiff methods (and `tsit45`) from `diffsol`: BDF (variable order, NDF), ESDIRK34 and
//! TR-BDF2, all with their own Hermite dense output and exact stop times.
//!
//! Each phase builds a fresh `diffsol` problem whose right-hand side calls the core RHS on
//! slices; the Jacobian-vector product is a forward difference of the same RHS (the
//! state has at most nine entries, so this costs a handful of evaluations per Jacobian).

use super::driver::Driver;
use super::RunError;
use crate::problem::{Phase, MAX_STATES};
use crate::scenario::Method;
use diffsol::error::OdeSolverError;
use diffsol::{
    DiffsolError, NalgebraLU, NalgebraMat, NalgebraVec, OdeBuilder, OdeEquations, OdeSolverMethod, OdeSolverStopReason,
    Vector,
};
use std::cell::Cell;

pub(super) fn integrate(
    d: &mut Driver,
    method: Method,
    ph: &Phase,
    t0: f64,
    t1: f64,
    y: &mut [f64],
    fin: bool,
) -> Result<(), RunError> {
    let p = d.p;
    let opts = p.solver();
    let n = ph.layout.n;
    let evals = Cell::new(0u64);
    let ph_c = *ph;
    let y0: Vec<f64> = y.to_vec();
    let rhs = |x: &[f64], _p: &[f64], t: f64, dy: &mut [f64]| {
        evals.set(evals.get() + 1);
        p.rhs(&ph_c, t, x, dy);
    };
    let jac = |x: &[f64], _p: &[f64], t: f64, v: &[f64], jv: &mut [f64]| {
        let n = x.len();
        let mut f0 = [0.0; MAX_STATES];
        let mut xp = [0.0; MAX_STATES];
        evals.set(evals.get() + 2);
        p.rhs(&ph_c, t, x, &mut f0[..n]);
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
        p.rhs(&ph_c, t, &xp[..n], jv);
        for i in 0..n {
            jv[i] = (jv[i] - f0[i]) / eps;
        }
    };
    let built = OdeBuilder::<NalgebraMat<f64>>::new()
        .t0(t0)
        .h0(((t1 - t0) * 1e-3).max(1e-12))
        .rtol(opts.rtol)
        .atol(vec![opts.atol; n])
        .rhs_implicit(rhs, jac)
        .init(move |_p, _t, out: &mut [f64]| out.copy_from_slice(&y0), n)
        .build();
    let mut problem = match built {
        Ok(pr) => pr,
        Err(e) => return Err(solver_error(d, method, t0, e)),
    };
    problem.ode_options.max_number_timesteps = d.steps_left().min(usize::MAX as u64) as usize;
    problem.ode_options.max_error_test_failures = 60;
    let result = match method {
        Method::Bdf => problem
            .bdf::<NalgebraLU<f64>>()
            .map_err(|e| solver_error(d, method, t0, e))
            .and_then(|s| drive(d, s, method, ph, t1, y, fin)),
        Method::Esdirk34 => problem
            .esdirk34::<NalgebraLU<f64>>()
            .map_err(|e| solver_error(d, method, t0, e))
            .and_then(|s| drive(d, s, method, ph, t1, y, fin)),
        Method::TrBdf2 => problem
            .tr_bdf2::<NalgebraLU<f64>>()
            .map_err(|e| solver_error(d, method, t0, e))
            .and_then(|s| drive(d, s, method, ph, t1, y, fin)),
        Method::Tsit45 => problem
            .tsit45()
            .map_err(|e| solver_error(d, method, t0, e))
            .and_then(|s| drive(d, s, method, ph, t1, y, fin)),
        Method::Auto | Method::Dopri5 => unreachable!("explicit methods are driven elsewhere"),
    };
    d.stats.rhs_evals += evals.get();
    result
}

/// The time at which diffsol gave up because the step size fell below its minimum, or
/// `None` for every other diffsol error (matched on diffsol's typed error, not its text).
fn step_size_too_small_at(e: &DiffsolError) -> Option<f64> {
    match e {
        DiffsolError::OdeSolverError(OdeSolverError::StepSizeTooSmall { time }) => Some(*time),
        _ => None,
    }
}

fn solver_error(d: &Driver, method: Method, t: f64, e: DiffsolError) -> RunError {
    if let Some(time) = step_size_too_small_at(&e) {
        return RunError::StepSizeUnderflow { t: d.last_t.max(time), method, state: d.last_state() };
    }
    RunError::Solver { method, t: d.last_t.max(t), message: e.to_string(), state: d.last_state() }
}

fn drive<'a, Eqn, S>(
    d: &mut Driver,
    mut solver: S,
    method: Method,
    ph: &Phase,
    t1: f64,
    y: &mut [f64],
    fin: bool,
) -> Result<(), RunError>
where
    Eqn: OdeEquations<T = f64, V = NalgebraVec<f64>> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    let t0 = solver.state().t;
    if t1 > t0 {
        solver.set_stop_time(t1).map_err(|e| solver_error(d, method, t0, e))?;
    }
    let mut rejected_before = solver.get_statistics().number_of_error_test_failures;
    let mut dense = solver.state().y.clone();
    let mut t_prev = t0;
    loop {
        if t_prev >= t1 {
            break;
        }
        let reason = solver.step();
        let stats = solver.get_statistics();
        let rejected = stats.number_of_error_test_failures;
        d.stats.rejected += (rejected - rejected_before) as u64;
        rejected_before = rejected;
        let reason = reason.map_err(|e| solver_error(d, method, t_prev, e))?;
        let state = solver.state();
        let t = state.t;
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = state.y[i];
        }
        let mut interp = |ti: f64, out: &mut [f64]| {
            if solver.interpolate_inplace(ti, &mut dense).is_ok() {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = dense[i];
                }
            }
        };
        d.accepted(ph, method, t_prev, t, y, fin, &mut interp)?;
        t_prev = t;
        if matches!(reason, OdeSolverStopReason::TstopReached) {
            break;
        }
    }
    let _ = Vector::len(&dense);
    Ok(())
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

//! The steppers on closed-form problems, driven through the [`Stepper`] trait alone.

use super::stepper::{Span, Step, StepError, Stepper, Verdict};
use super::{auto, explicit, implicit};
use crate::scenario::Method;

/// `y_i' = -y_i`, `y_i(0) = i + 1`: five decoupled decays (five states, the smallest
/// layout `dopri5` is built for).
fn decay(t: f64, y: &[f64], dy: &mut [f64]) {
    let _ = t;
    for (d, v) in dy.iter_mut().zip(y) {
        *d = -v;
    }
}

fn decay_exact(t: f64, i: usize) -> f64 {
    (i + 1) as f64 * (-t).exp()
}

/// `y_0' = -lambda (y_0 - 1)`, `y_0(0) = 0`: a fast relaxation (stiff for large
/// `lambda`, closed form `1 - exp(-lambda t)`) beside four slow decays `y_i' = -y_i`,
/// `y_i(0) = 1`.
const LAMBDA: f64 = 1e5;

fn relaxation(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = -LAMBDA * (y[0] - 1.0);
    for (d, v) in dy[1..].iter_mut().zip(&y[1..]) {
        *d = -v;
    }
}

/// The largest error of `y` against the closed form at `t`.
fn relaxation_error(t: f64, y: &[f64]) -> f64 {
    let fast = (y[0] - (1.0 - (-LAMBDA * t).exp())).abs();
    y[1..].iter().fold(fast, |m, v| m.max((v - (-t).exp()).abs()))
}

fn relaxation_y0() -> Vec<f64> {
    vec![0.0, 1.0, 1.0, 1.0, 1.0]
}

fn span<'a>(rhs: super::stepper::Rhs<'a>, t1: f64, y0: Vec<f64>) -> Span<'a> {
    Span { rhs, t0: 0.0, t1, y0, rtol: 1e-8, atol: 1e-12, budget: 1_000_000 }
}

/// Steps `s` to the stop time, calling `each` after every step; returns the steps.
fn run_out(s: &mut dyn Stepper, mut each: impl FnMut(&mut dyn Stepper, &Step)) -> Result<Vec<Step>, StepError> {
    let mut steps = Vec::new();
    loop {
        let step = s.step(1_000_000)?;
        each(s, &step);
        steps.push(step);
        if step.verdict == Verdict::Reached {
            return Ok(steps);
        }
        assert!(steps.len() < 100_000, "no end in sight at t = {}", step.t);
    }
}

/// Checks a stepper on the decays: states at the step ends and the interpolant at a
/// quarter and three quarters of every step against `exp(-t)`.
fn check_decay(method: Method, s: &mut dyn Stepper, t1: f64) {
    let mut worst_end = 0.0f64;
    let mut worst_mid = 0.0f64;
    let mut out = [0.0; 5];
    let steps = run_out(s, |s, step| {
        for (i, v) in s.state().iter().enumerate() {
            worst_end = worst_end.max((v - decay_exact(step.t, i)).abs() / (i + 1) as f64);
        }
        for frac in [0.25, 0.75] {
            let ti = step.t_prev + frac * (step.t - step.t_prev);
            out.fill(f64::NAN);
            s.interpolate(ti, &mut out);
            for (i, v) in out.iter().enumerate() {
                // A NaN (the interpolant left `out` alone) fails this comparison.
                let err = (v - decay_exact(ti, i)).abs() / (i + 1) as f64;
                assert!(err.is_finite(), "{method}: no interpolant at t = {ti}");
                worst_mid = worst_mid.max(err);
            }
        }
    })
    .unwrap_or_else(|e| panic!("{method}: {e}"));
    assert!(steps.len() >= 5, "{method}: {} steps cannot resolve exp(-t) to 1e-8", steps.len());
    assert!(steps.iter().all(|s| s.method == method && !s.switched), "{method}");
    for w in steps.windows(2) {
        assert_eq!(w[1].t_prev, w[0].t, "{method}: steps must join");
        assert!(w[1].t > w[1].t_prev, "{method}: steps must advance");
        assert_ne!(w[0].verdict, Verdict::Reached, "{method}: only the last step reaches the stop");
    }
    assert_eq!(steps[0].t_prev, 0.0);
    let last = steps.last().unwrap().t;
    assert!((last - t1).abs() <= 1e-12 * t1, "{method}: ended at {last}, not {t1}");
    assert!(worst_end < 1e-6, "{method}: error {worst_end:e} at the step ends");
    assert!(worst_mid < 1e-5, "{method}: error {worst_mid:e} on the interpolant");
    let counts = s.settle();
    assert!(counts.rhs_evals >= steps.len() as u64, "{method}: {counts:?} for {} steps", steps.len());
    assert_eq!(counts.switches, 0);
}

#[test]
fn every_backend_follows_exp_minus_t_at_step_ends_and_between() {
    let t1 = 3.0;
    let y0: Vec<f64> = (1..=5).map(f64::from).collect();
    let sp = span(&decay, t1, y0);
    explicit::with_stepper(&sp, |s| check_decay(Method::Dopri5, s, t1)).unwrap();
    for m in [Method::Bdf, Method::Esdirk34, Method::TrBdf2, Method::Tsit45] {
        implicit::with_stepper(&sp, m, |s| check_decay(m, s, t1)).unwrap();
    }
}

#[test]
fn auto_stays_on_dopri5_where_nothing_is_stiff() {
    let y0: Vec<f64> = (1..=5).map(f64::from).collect();
    let sp = span(&decay, 3.0, y0);
    auto::with_stepper(&sp, |s| check_decay(Method::Dopri5, s, 3.0)).unwrap();
}

#[test]
fn dopri5_flags_stiffness_and_carries_on_when_stepped_again() {
    // Thousands of steps at dopri5's stability limit h = 3.3 / lambda.
    let t1 = 0.1;
    let sp = span(&relaxation, t1, relaxation_y0());
    explicit::with_stepper(&sp, |s| {
        let steps = run_out(s, |_, _| {}).unwrap();
        let flagged = steps.iter().filter(|s| s.verdict == Verdict::Stiff).count();
        assert!(flagged >= 1, "{} steps, none flagged stiff", steps.len());
        assert!(steps.len() > 1_000, "{} steps: dopri5 cannot be this fast on it", steps.len());
        assert!(steps.iter().all(|s| s.method == Method::Dopri5 && !s.switched));
        let err = relaxation_error(t1, s.state());
        assert!(err < 1e-7, "error {err:e} at {t1}");
    })
    .unwrap();
}

#[test]
fn auto_switches_to_bdf_once_on_a_stiff_problem_and_reports_it() {
    let t1 = 1.0;
    let sp = span(&relaxation, t1, relaxation_y0());
    auto::with_stepper(&sp, |s| {
        let mut worst = 0.0f64;
        let steps = run_out(s, |s, step| {
            worst = worst.max(relaxation_error(step.t, s.state()));
            if step.switched {
                // The stats show the switch from the first bdf step on.
                assert_eq!(s.stats().switches, 1);
            }
        })
        .unwrap();
        let first_bdf = steps.iter().position(|s| s.method == Method::Bdf).expect("auto never switched");
        assert!(first_bdf >= 100, "dopri5's stiffness test needs 100 steps, switched after {first_bdf}");
        assert!(steps[..first_bdf].iter().all(|s| s.method == Method::Dopri5 && !s.switched));
        let flagged = steps[first_bdf - 1].verdict;
        assert!(matches!(flagged, Verdict::Stiff | Verdict::Stalled), "{flagged:?} before the switch");
        assert!(steps[first_bdf].switched && steps[first_bdf].t_prev == steps[first_bdf - 1].t);
        assert!(steps[first_bdf + 1..].iter().all(|s| s.method == Method::Bdf && !s.switched));
        // Explicitly this would take about 1 s / (3.3 / lambda) = 30 000 steps.
        assert!(steps.len() < 3_000, "{} steps: the switch did not pay", steps.len());
        assert!(worst < 1e-6, "error {worst:e} against the closed form");
        let counts = s.settle();
        assert_eq!(counts.switches, 1);
        assert!(counts.rhs_evals > steps.len() as u64);
    })
    .unwrap();
}

#[test]
fn a_blow_up_is_a_typed_step_size_failure_through_the_trait() {
    let blow_up = |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = y[0] * y[0];
    let sp = span(&blow_up, 2.0, vec![1.0]);
    let err = implicit::with_stepper(&sp, Method::Bdf, |s| run_out(s, |_, _| {}).map(|_| ())).unwrap().unwrap_err();
    match err {
        StepError::StepSizeTooSmall { method: Method::Bdf, t } => assert!(t > 0.99 && t < 1.0, "t = {t}"),
        e => panic!("not a step-size failure: {e}"),
    }
}

#[test]
fn dopri5_refuses_a_state_size_it_is_not_built_for() {
    let sp = span(&decay, 1.0, vec![1.0; 3]);
    match explicit::with_stepper(&sp, |_| ()) {
        Err(StepError::Failed { method: Method::Dopri5, message, .. }) => {
            assert!(message.contains("not 3"), "{message}")
        }
        r => panic!("expected a failure, got {:?}", r.map(|_| "a stepper")),
    }
}

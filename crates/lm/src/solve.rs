//! The iteration of [`minimize`]: numerical or analytic Jacobian, normal equations,
//! projected active set, damping schedule and stopping tests, then the covariance at the
//! optimum. The linear algebra is in `linalg` (nalgebra's Cholesky).

use std::fmt;

use crate::linalg::{damped_step, invert_spd};
use crate::{LmError, Options};

/// A least-squares problem: `m` residuals of `n` parameters.
pub trait Residuals {
    /// Number of residuals `m`.
    fn len(&self) -> usize;
    /// Writes the residuals at `p` into `r` (length [`Residuals::len`]).
    fn residuals(&self, p: &[f64], r: &mut [f64]);
    /// Writes the Jacobian `∂r_i/∂p_j` row-major (`m × n`) into `j` and returns `true`,
    /// or returns `false` (the default) to let the solver use central differences.
    fn jacobian(&self, _p: &[f64], _j: &mut [f64]) -> bool {
        false
    }
    /// True when there are no residuals.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The relative cost reduction fell below `ftol`.
    Cost,
    /// The step fell below `xtol`.
    Step,
    /// The projected gradient fell below `gtol` (includes an exact zero cost).
    Gradient,
    /// `max_iterations` was reached.
    Iterations,
    /// No damping made the cost fall any further (numerical floor).
    Stalled,
}

impl Termination {
    /// True for the criteria that indicate a (local) minimum.
    pub fn converged(self) -> bool {
        !matches!(self, Termination::Iterations)
    }
}

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Termination::Cost => "cost reduction below ftol",
            Termination::Step => "step below xtol",
            Termination::Gradient => "gradient below gtol",
            Termination::Iterations => "iteration limit reached",
            Termination::Stalled => "no further decrease possible",
        })
    }
}

/// The result of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// Parameters at the optimum.
    pub params: Vec<f64>,
    /// Residuals at the optimum.
    pub residuals: Vec<f64>,
    /// `½ Σ r²`.
    pub cost: f64,
    /// Root mean square of the residuals, `sqrt(Σ r² / m)`.
    pub rms: f64,
    /// Covariance estimate `s² (JᵀJ)⁻¹` (row-major `n × n`); rows and columns of
    /// parameters on an active bound are zero. `None` when `m <= n_free` or `JᵀJ` is
    /// singular.
    pub covariance: Option<Vec<f64>>,
    /// Standard errors `sqrt(cov_ii)`; `None` for parameters on an active bound or when
    /// there is no covariance.
    pub std_errors: Vec<Option<f64>>,
    /// Which parameters ended on an active bound.
    pub at_bound: Vec<bool>,
    /// Iterations used.
    pub iterations: usize,
    /// Why it stopped.
    pub termination: Termination,
    /// The projected gradient at the end, scaled as the stop test scales it: the largest
    /// `|g_i| · (|p_i| + 1)` over the parameters not held on a bound, divided by the cost
    /// (`g = Jᵀr`; 0 at an exact zero cost). The [`Termination::Gradient`] test stops when
    /// it falls below `gtol`.
    pub gradient_norm: f64,
    /// The length of the Gauss-Newton step that remains at the end, in standard errors:
    /// `sqrt(gᵀ (JᵀJ)⁻¹ g / s²)` over the free parameters (`δ = -(JᵀJ)⁻¹ g`, measured with
    /// the covariance's metric `δᵀ cov⁻¹ δ`). `None` without a covariance.
    pub newton_step: Option<f64>,
}

/// A stop counts as stationary when the remaining Gauss-Newton step is at most this
/// many standard errors long: moving there would change no estimate by more than a
/// tenth of its uncertainty.
pub const STATIONARY_STEP: f64 = 0.1;

/// Without a covariance (a singular `JᵀJ`), a stop counts as stationary when
/// [`Fit::gradient_norm`] is at most this.
pub const STATIONARY_GRADIENT: f64 = 1e-3;

impl Fit {
    /// Whether the fit ended at a stationary point: the gradient test stopped it, or the
    /// step that remains is negligible against the standard errors ([`STATIONARY_STEP`];
    /// without a covariance, the gradient is small: [`STATIONARY_GRADIENT`]). A stop for a
    /// small step or a small gain can happen away from the optimum (a noisy Jacobian, a
    /// narrow valley); this says whether it did.
    pub fn stationary(&self) -> bool {
        self.termination == Termination::Gradient
            || match self.newton_step {
                Some(s) => s <= STATIONARY_STEP,
                None => self.gradient_norm <= STATIONARY_GRADIENT,
            }
    }
}

/// Minimises `½ Σ r(p)²` from `p0` within the bounds of `opts`.
pub fn minimize(problem: &dyn Residuals, p0: &[f64], opts: &Options) -> Result<Fit, LmError> {
    let n = p0.len();
    let m = problem.len();
    if n == 0 {
        return Err(LmError::EmptyStart);
    }
    if m == 0 {
        return Err(LmError::NoResiduals);
    }
    let lower = opts.lower().map(<[f64]>::to_vec).unwrap_or_else(|| vec![f64::NEG_INFINITY; n]);
    let upper = opts.upper().map(<[f64]>::to_vec).unwrap_or_else(|| vec![f64::INFINITY; n]);
    if lower.len() != n || upper.len() != n {
        return Err(LmError::StartLength { bounds: lower.len(), params: n });
    }
    for i in 0..n {
        if !p0[i].is_finite() || p0[i] < lower[i] || p0[i] > upper[i] {
            return Err(LmError::StartOutside { index: i, value: p0[i], lower: lower[i], upper: upper[i] });
        }
    }
    let mut p = p0.to_vec();
    let mut r = vec![0.0; m];
    problem.residuals(&p, &mut r);
    if r.iter().any(|x| !x.is_finite()) {
        return Err(LmError::NonFiniteStart(p));
    }
    let mut cost = half_sum_sq(&r);
    let mut jac = vec![0.0; m * n];
    let mut trial = vec![0.0; n];
    let mut r_trial = vec![0.0; m];
    let mut lambda = opts.lambda0();
    let mut termination = Termination::Iterations;
    let mut iterations = 0;
    let mut free = vec![true; n];
    while iterations < opts.max_iterations() {
        iterations += 1;
        jacobian(problem, &p, &r, &lower, &upper, &mut jac);
        let (jtj, g) = normal_equations(&jac, &r, m, n);
        // Active set: on a bound with the descent direction (-g) pointing outwards.
        for i in 0..n {
            free[i] = !((p[i] <= lower[i] && g[i] > 0.0) || (p[i] >= upper[i] && g[i] < 0.0));
        }
        let gmax = (0..n).filter(|&i| free[i]).map(|i| (g[i] * (p[i].abs() + 1.0)).abs()).fold(0.0, f64::max);
        if cost == 0.0 || gmax <= opts.gtol() * cost {
            termination = Termination::Gradient;
            break;
        }
        let mut accepted = false;
        let mut stop = None;
        for _ in 0..60 {
            let Some(delta) = damped_step(&jtj, &g, &free, lambda) else {
                lambda *= 4.0;
                continue;
            };
            for i in 0..n {
                trial[i] = (p[i] + delta[i]).clamp(lower[i], upper[i]);
            }
            problem.residuals(&trial, &mut r_trial);
            let c = half_sum_sq(&r_trial);
            if c.is_finite() && c < cost {
                let small_step = (0..n).all(|i| (trial[i] - p[i]).abs() <= opts.xtol() * (p[i].abs() + opts.xtol()));
                let small_gain = (cost - c) <= opts.ftol() * cost;
                p.copy_from_slice(&trial);
                r.copy_from_slice(&r_trial);
                cost = c;
                lambda = (lambda / 3.0).max(1e-15);
                accepted = true;
                if small_step {
                    stop = Some(Termination::Step);
                } else if small_gain {
                    stop = Some(Termination::Cost);
                }
                break;
            }
            lambda *= 4.0;
            if lambda > 1e16 {
                break;
            }
        }
        if let Some(t) = stop {
            termination = t;
            break;
        }
        if !accepted {
            termination = Termination::Stalled;
            break;
        }
    }
    // Covariance at the optimum over the free parameters.
    jacobian(problem, &p, &r, &lower, &upper, &mut jac);
    let (jtj, g) = normal_equations(&jac, &r, m, n);
    let at_bound: Vec<bool> =
        (0..n).map(|i| (p[i] <= lower[i] && g[i] >= 0.0) || (p[i] >= upper[i] && g[i] <= 0.0)).collect();
    let idx: Vec<usize> = (0..n).filter(|&i| !at_bound[i]).collect();
    let k = idx.len();
    let ssr = 2.0 * cost;
    let inverse = if m > k && k > 0 { invert_spd(&jtj, n, &idx) } else { None };
    let s2 = ssr / (m.saturating_sub(k)).max(1) as f64;
    let covariance = inverse.as_ref().map(|inv| {
        let mut cov = vec![0.0; n * n];
        for (a, &i) in idx.iter().enumerate() {
            for (b, &j) in idx.iter().enumerate() {
                cov[i * n + j] = s2 * inv[a * k + b];
            }
        }
        cov
    });
    let gmax = idx.iter().map(|&i| (g[i] * (p[i].abs() + 1.0)).abs()).fold(0.0, f64::max);
    let gradient_norm = if cost > 0.0 { gmax / cost } else { 0.0 };
    let newton_step = inverse.as_ref().map(|inv| {
        let mut q = 0.0;
        for (a, &i) in idx.iter().enumerate() {
            for (b, &j) in idx.iter().enumerate() {
                q += g[i] * inv[a * k + b] * g[j];
            }
        }
        if s2 > 0.0 {
            (q.max(0.0) / s2).sqrt()
        } else {
            0.0
        }
    });
    let std_errors = (0..n)
        .map(|i| match &covariance {
            Some(c) if !at_bound[i] => Some(c[i * n + i].max(0.0).sqrt()),
            _ => None,
        })
        .collect();
    Ok(Fit {
        rms: (ssr / m as f64).sqrt(),
        params: p,
        residuals: r,
        cost,
        covariance,
        std_errors,
        at_bound,
        iterations,
        termination,
        gradient_norm,
        newton_step,
    })
}

fn half_sum_sq(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|x| x * x).sum::<f64>()
}

/// The analytic Jacobian if the problem has one, else central differences (one-sided
/// where a bound is in the way).
fn jacobian(problem: &dyn Residuals, p: &[f64], r: &[f64], lower: &[f64], upper: &[f64], jac: &mut [f64]) {
    if problem.jacobian(p, jac) {
        return;
    }
    let (m, n) = (r.len(), p.len());
    let mut q = p.to_vec();
    let mut rp = vec![0.0; m];
    let mut rm = vec![0.0; m];
    for j in 0..n {
        // Step ~ cbrt(eps) · |p| balances truncation and rounding for central differences.
        let h = 6e-6 * p[j].abs().max(1e-8);
        let hi = (p[j] + h).min(upper[j]);
        let lo = (p[j] - h).max(lower[j]);
        q[j] = hi;
        problem.residuals(&q, &mut rp);
        if lo < p[j] {
            q[j] = lo;
            problem.residuals(&q, &mut rm);
        } else {
            rm.copy_from_slice(r);
        }
        q[j] = p[j];
        let span = hi - lo;
        for i in 0..m {
            jac[i * n + j] = if span > 0.0 { (rp[i] - rm[i]) / span } else { 0.0 };
        }
    }
}

/// `JᵀJ` (row-major `n × n`) and the gradient `g = Jᵀr`.
fn normal_equations(jac: &[f64], r: &[f64], m: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut jtj = vec![0.0; n * n];
    let mut g = vec![0.0; n];
    for i in 0..m {
        let row = &jac[i * n..(i + 1) * n];
        for a in 0..n {
            g[a] += row[a] * r[i];
            for b in 0..n {
                jtj[a * n + b] += row[a] * row[b];
            }
        }
    }
    (jtj, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = (10 (y - x²), 1 - x), optimum (1, 1), cost 0.
    struct Rosenbrock;
    impl Residuals for Rosenbrock {
        fn len(&self) -> usize {
            2
        }
        fn residuals(&self, p: &[f64], r: &mut [f64]) {
            r[0] = 10.0 * (p[1] - p[0] * p[0]);
            r[1] = 1.0 - p[0];
        }
    }

    #[test]
    fn rosenbrock_from_the_classic_start() {
        let fit = minimize(&Rosenbrock, &[-1.2, 1.0], &Options::default()).unwrap();
        assert!((fit.params[0] - 1.0).abs() < 1e-10 && (fit.params[1] - 1.0).abs() < 1e-10, "{:?}", fit);
        assert!(fit.cost < 1e-20 && fit.termination.converged());
    }

    /// Straight line through fixed "noisy" data: the optimum and covariance have closed
    /// forms (ordinary least squares).
    struct Line(Vec<(f64, f64)>);
    impl Residuals for Line {
        fn len(&self) -> usize {
            self.0.len()
        }
        fn residuals(&self, p: &[f64], r: &mut [f64]) {
            for (ri, (x, y)) in r.iter_mut().zip(&self.0) {
                *ri = p[0] + p[1] * x - y;
            }
        }
    }

    fn line_data() -> Vec<(f64, f64)> {
        // A deterministic scatter around y = 1 + 2x.
        let e = [0.03, -0.05, 0.01, 0.04, -0.02, -0.03, 0.05, -0.01, 0.02, -0.04];
        (0..10).map(|i| (i as f64, 1.0 + 2.0 * i as f64 + e[i])).collect()
    }

    #[test]
    fn line_matches_ordinary_least_squares_and_its_covariance() {
        let data = line_data();
        let fit = minimize(&Line(data.clone()), &[0.0, 0.0], &Options::default()).unwrap();
        let n = data.len() as f64;
        let sx: f64 = data.iter().map(|d| d.0).sum();
        let sy: f64 = data.iter().map(|d| d.1).sum();
        let sxx: f64 = data.iter().map(|d| d.0 * d.0).sum();
        let sxy: f64 = data.iter().map(|d| d.0 * d.1).sum();
        let det = n * sxx - sx * sx;
        let b = (n * sxy - sx * sy) / det;
        let a = (sy - b * sx) / n;
        assert!((fit.params[0] - a).abs() < 1e-10 && (fit.params[1] - b).abs() < 1e-10);
        let ssr: f64 = data.iter().map(|(x, y)| (a + b * x - y).powi(2)).sum();
        let s2 = ssr / (n - 2.0);
        let var_a = s2 * sxx / det;
        let var_b = s2 * n / det;
        let se = &fit.std_errors;
        assert!((se[0].unwrap() / var_a.sqrt() - 1.0).abs() < 1e-6, "{se:?} vs {}", var_a.sqrt());
        assert!((se[1].unwrap() / var_b.sqrt() - 1.0).abs() < 1e-6);
        let cov = fit.covariance.unwrap();
        assert!((cov[1] / (-s2 * sx / det) - 1.0).abs() < 1e-6);
        assert!((fit.rms - (ssr / n).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn an_active_bound_holds_the_parameter_and_drops_its_error() {
        let data = line_data();
        let opts = Options::default().with_bounds(vec![-10.0, -10.0], vec![10.0, 1.5]).unwrap();
        let fit = minimize(&Line(data.clone()), &[0.0, 0.0], &opts).unwrap();
        assert_eq!(fit.params[1], 1.5);
        assert_eq!(fit.at_bound, vec![false, true]);
        assert!(fit.std_errors[1].is_none() && fit.std_errors[0].is_some());
        // With b fixed at 1.5 the best intercept is mean(y - 1.5 x).
        let a = data.iter().map(|(x, y)| y - 1.5 * x).sum::<f64>() / data.len() as f64;
        assert!((fit.params[0] - a).abs() < 1e-9, "{} vs {a}", fit.params[0]);
    }

    #[test]
    fn bad_arguments_are_named() {
        let e = minimize(&Rosenbrock, &[], &Options::default()).unwrap_err();
        assert!(e.to_string().contains("p0 is empty"));
        let opts = Options::default().with_bounds(vec![0.0, 0.0], vec![1.0, 1.0]).unwrap();
        let e = minimize(&Rosenbrock, &[2.0, 0.5], &opts).unwrap_err();
        assert!(e.to_string().contains("p0[0] = 2"), "{e}");
        let e = Options::default().with_bounds(vec![1.0], vec![0.0]).unwrap_err();
        assert!(e.to_string().contains("bounds[0] = [1, 0]"), "{e}");
        assert!(Options::default().with_max_iterations(0).is_err());
    }

    #[test]
    fn an_analytic_jacobian_gives_the_same_optimum() {
        struct RosenJ;
        impl Residuals for RosenJ {
            fn len(&self) -> usize {
                2
            }
            fn residuals(&self, p: &[f64], r: &mut [f64]) {
                Rosenbrock.residuals(p, r)
            }
            fn jacobian(&self, p: &[f64], j: &mut [f64]) -> bool {
                j.copy_from_slice(&[-20.0 * p[0], 10.0, -1.0, 0.0]);
                true
            }
        }
        let fit = minimize(&RosenJ, &[-1.2, 1.0], &Options::default()).unwrap();
        assert!((fit.params[0] - 1.0).abs() < 1e-10 && (fit.params[1] - 1.0).abs() < 1e-10);
    }

    /// `r_i = a + b - y_i`: the two columns of the Jacobian are equal, so only `a + b`
    /// is determined (rank 1 of 2).
    struct SumOnly(Vec<f64>);
    impl Residuals for SumOnly {
        fn len(&self) -> usize {
            self.0.len()
        }
        fn residuals(&self, p: &[f64], r: &mut [f64]) {
            for (ri, y) in r.iter_mut().zip(&self.0) {
                *ri = p[0] + p[1] - y;
            }
        }
    }

    #[test]
    fn a_rank_deficient_jacobian_reaches_the_minimum_without_a_covariance() {
        let y = vec![2.9, 3.1, 3.05, 2.95];
        let fit = minimize(&SumOnly(y.clone()), &[0.0, 0.0], &Options::default()).unwrap();
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        assert!((fit.params[0] + fit.params[1] - mean).abs() < 1e-10, "{:?}", fit.params);
        // The damped steps are symmetric in a and b: the split stays even.
        assert!((fit.params[0] - fit.params[1]).abs() < 1e-10, "{:?}", fit.params);
        let ssr: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
        assert!((2.0 * fit.cost - ssr).abs() < 1e-12);
        assert!(fit.termination.converged(), "{}", fit.termination);
        // JᵀJ is singular: no covariance, no standard errors, no panic.
        assert_eq!(fit.covariance, None);
        assert_eq!(fit.std_errors, vec![None, None]);
    }

    #[test]
    fn both_bounds_active_pin_the_parameters_to_the_corner() {
        // The unconstrained optimum (≈ 1, 2) lies outside the box [0, 0.5] × [0, 1.2].
        let opts = Options::default().with_bounds(vec![0.0, 0.0], vec![0.5, 1.2]).unwrap();
        let fit = minimize(&Line(line_data()), &[0.25, 0.6], &opts).unwrap();
        assert_eq!(fit.params, vec![0.5, 1.2]);
        assert_eq!(fit.at_bound, vec![true, true]);
        assert_eq!(fit.std_errors, vec![None, None]);
    }

    #[test]
    fn start_errors_carry_their_values() {
        assert_eq!(minimize(&Rosenbrock, &[], &Options::default()).unwrap_err(), LmError::EmptyStart);
        assert_eq!(minimize(&SumOnly(vec![]), &[1.0, 1.0], &Options::default()).unwrap_err(), LmError::NoResiduals);
        let opts = Options::default().with_bounds(vec![0.0], vec![1.0]).unwrap();
        let e = minimize(&Rosenbrock, &[0.5, 0.5], &opts).unwrap_err();
        assert_eq!(e, LmError::StartLength { bounds: 1, params: 2 });
        assert_eq!(e.to_string(), "bounds have 1 entries but p0 has 2: must match");
        let e = minimize(&Rosenbrock, &[f64::NAN, 0.5], &Options::default()).unwrap_err();
        assert!(matches!(e, LmError::StartOutside { index: 0, value, .. } if value.is_nan()), "{e:?}");
        struct Bad;
        impl Residuals for Bad {
            fn len(&self) -> usize {
                1
            }
            fn residuals(&self, _p: &[f64], r: &mut [f64]) {
                r[0] = f64::INFINITY;
            }
        }
        assert_eq!(minimize(&Bad, &[3.0], &Options::default()).unwrap_err(), LmError::NonFiniteStart(vec![3.0]));
    }

    /// Issue 34: the report says whether the end is stationary. Stopped after two
    /// iterations, Rosenbrock is far from its minimum: the remaining step is long and the
    /// gradient large; the converged fit's are at round-off, and a line fitted to noisy
    /// data ends with a remaining step far below a standard error.
    #[test]
    fn the_end_gradient_and_the_remaining_step_tell_a_stationary_stop() {
        let opts = Options::default().with_max_iterations(2).unwrap();
        let early = minimize(&Rosenbrock, &[-1.2, 1.0], &opts).unwrap();
        assert!(early.gradient_norm > 1.0, "{}", early.gradient_norm);
        assert!(!early.stationary());
        let line = minimize(&Line(line_data()), &[0.0, 0.0], &Options::default()).unwrap();
        let step = line.newton_step.expect("a covariance");
        assert!(step < 1e-6, "{step}");
        assert!(line.gradient_norm < 1e-8 && line.stationary(), "{}", line.gradient_norm);
        // The same line stopped by a loose step tolerance after one iteration from far away.
        let loose = Options::default().with_max_iterations(1).unwrap();
        let far = minimize(&Line(line_data()), &[50.0, -20.0], &loose).unwrap();
        assert!(far.newton_step.unwrap() > STATIONARY_STEP, "{:?}", far.newton_step);
        assert!(!far.stationary());
    }

    #[test]
    fn the_iteration_limit_is_reported() {
        let opts = Options::default().with_max_iterations(2).unwrap();
        let fit = minimize(&Rosenbrock, &[-1.2, 1.0], &opts).unwrap();
        assert_eq!((fit.iterations, fit.termination), (2, Termination::Iterations));
        assert!(!fit.termination.converged());
    }
}

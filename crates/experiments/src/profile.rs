//! Profile likelihoods of fitted parameters: how the best attainable misfit rises as one
//! parameter is held away from its optimum while the others are refitted.
//!
//! For Gaussian residuals with a common scale, `−2 log L` is `Σ r² / s²` up to a
//! constant, with `r` the weighted residuals of the fit and `s² = Σ r̂² / (m − p)` their
//! variance at the optimum. The profile of parameter `k` at value `x` is
//! `Δ(x) = (S(x) − Ŝ) / s²`, where `S(x)` is the smallest weighted `Σ r²` with `k` fixed at
//! `x` (a fit of the other parameters from their optimum) and `Ŝ` the optimum's. The
//! profile-likelihood 95 % interval is where `Δ ≤ 3.84` (χ² with one degree of freedom).
//! Each end is bracketed by the grid (the last point below the threshold and the first at
//! or above it, walking out from the optimum) and then found by a root search on the
//! profile itself: the Illinois variant of regula falsi on `Δ(x) − 3.84`, each step a
//! refit, until the bracket is narrower than 1e-3 of the interval's width (estimated by
//! linear interpolation on the grid; for a one-sided interval, twice the distance from
//! the optimum), at most [`MAX_ROOT_STEPS`] refits per end. The refits join the profile's
//! points. Where the profile does not
//! reach 3.84 within the scanned range on a side, that end is open and the profile is
//! flagged **flat**: the records do not pin the parameter down on that side.
//!
//! The scanned range is `value ± 4 standard errors`, clipped to the bounds (Wald's
//! interval would end at ±1.96, so an identifiable, near-quadratic profile crosses the
//! threshold inside it); without a standard error, the whole bounds.

use crate::fit::{case_residuals, fit, with_params, Case, FitError, FitOptions, FitResult, Param};
use crate::noise::noise_level;
use sedof_core::integrate::Control;

/// `χ²₁` at 95 %: the rise of `Δ` that bounds the interval.
pub const THRESHOLD: f64 = 3.841_458_820_694_124;

/// The root search stops when its bracket is narrower than this share of the interval.
pub const ROOT_TOLERANCE: f64 = 1e-3;

/// Most refits of the root search per interval end.
pub const MAX_ROOT_STEPS: usize = 25;

/// One point of a profile.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfilePoint {
    /// The parameter's value.
    pub value: f64,
    /// Smallest weighted `Σ r²` with the parameter held at `value` (`None`: it failed).
    pub weighted_sse: Option<f64>,
    /// `Δ = (S − Ŝ) / s²` (`None`: it failed).
    pub delta: Option<f64>,
}

/// The profile of one parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// The parameter's path.
    pub path: String,
    /// Its fitted value.
    pub optimum: f64,
    /// The grid, in increasing value (the optimum included, `Δ = 0`).
    pub points: Vec<ProfilePoint>,
    /// Lower end of the 95 % interval (`None`: open within the scanned range).
    pub lower: Option<f64>,
    /// Upper end (`None`: open).
    pub upper: Option<f64>,
    /// True when either end is open: the parameter is not identifiable on that side.
    pub flat: bool,
}

/// The weighted `Σ r²` of a result (`weighted RMS² · points`).
fn weighted_sse(r: &FitResult) -> f64 {
    let m: usize = r.after.iter().map(|c| c.points).sum();
    r.weighted_rms_after * r.weighted_rms_after * m as f64
}

/// Profiles every fitted parameter of `result` on `points` grid values each.
pub fn profiles(
    cases: &[Case],
    result: &FitResult,
    opts: &FitOptions,
    points: usize,
) -> Result<Vec<Profile>, FitError> {
    if points < 3 {
        return Err(FitError::Invalid(format!("profile points = {points}: must be >= 3")));
    }
    let params: Vec<Param> = result.params.iter().map(|p| p.param.clone()).collect();
    let best: Vec<f64> = result.params.iter().map(|p| p.value).collect();
    let m: usize = result.after.iter().map(|c| c.points).sum();
    let dof = m.saturating_sub(params.len()).max(1);
    let s_hat = weighted_sse(result);
    let s2 = s_hat / dof as f64;
    let mut out = Vec::new();
    for (k, p) in result.params.iter().enumerate() {
        let (lo, hi) = match p.std_error.filter(|_| !p.at_bound) {
            Some(se) => ((p.value - 4.0 * se).max(p.param.lower), (p.value + 4.0 * se).min(p.param.upper)),
            None => (p.param.lower, p.param.upper),
        };
        let mut grid: Vec<f64> = (0..points).map(|i| lo + (hi - lo) * i as f64 / (points - 1) as f64).collect();
        grid.push(p.value);
        grid.sort_by(f64::total_cmp);
        grid.dedup();
        let mut prof = Vec::new();
        let at = |x: f64| -> Result<ProfilePoint, FitError> {
            let sse = if x == p.value { Some(s_hat) } else { held_fit(cases, &params, &best, k, x, opts, result)? };
            Ok(ProfilePoint { value: x, weighted_sse: sse, delta: sse.map(|s| (s - s_hat) / s2) })
        };
        for x in grid {
            prof.push(at(x)?);
        }
        let (lin_lower, lin_upper) = interval(&prof, p.value);
        let width = match (lin_lower, lin_upper) {
            (Some(a), Some(b)) => b - a,
            (Some(a), None) => 2.0 * (p.value - a),
            (None, Some(b)) => 2.0 * (b - p.value),
            (None, None) => 0.0,
        };
        let tol = ROOT_TOLERANCE * width;
        let mut extra = Vec::new();
        let mut ends = [None, None];
        for (side, end) in ends.iter_mut().enumerate() {
            let Some((inside, outside)) = bracket(&prof, p.value, side == 1) else { continue };
            let mut eval = |x: f64| -> Result<Option<f64>, FitError> {
                let q = at(x)?;
                let d = q.delta;
                extra.push(q);
                Ok(d)
            };
            *end = Some(root(&mut eval, inside, outside, tol)?);
        }
        prof.extend(extra);
        prof.sort_by(|a, b| a.value.total_cmp(&b.value));
        let [lower, upper] = ends;
        out.push(Profile {
            path: p.param.path.clone(),
            optimum: p.value,
            points: prof,
            lower,
            upper,
            flat: lower.is_none() || upper.is_none(),
        });
    }
    Ok(out)
}

/// The smallest weighted `Σ r²` with parameter `k` held at `x`: the others refitted from
/// their optimum, or, with one parameter, the residuals at `x`.
fn held_fit(
    cases: &[Case],
    params: &[Param],
    best: &[f64],
    k: usize,
    x: f64,
    opts: &FitOptions,
    result: &FitResult,
) -> Result<Option<f64>, FitError> {
    let held = [params[k].clone()];
    let mut fixed = Vec::with_capacity(cases.len());
    for c in cases {
        let Ok(scenario) = with_params(&c.scenario, &held, &[x]) else { return Ok(None) };
        fixed.push(Case { scenario, ..c.clone() });
    }
    let rest: Vec<Param> = params
        .iter()
        .zip(best)
        .enumerate()
        .filter(|(j, _)| *j != k)
        .map(|(_, (p, v))| Param { start: v.clamp(p.lower, p.upper), ..p.clone() })
        .collect();
    if rest.is_empty() {
        let control = Control { cancel: opts.cancel.clone() };
        let mut sse = 0.0;
        for c in &fixed {
            let Ok(r) = case_residuals(c, &[], &[], &control) else { return Ok(None) };
            let scale = result.weights.scale(noise_level(&c.data));
            sse += r.iter().map(|e| (e / scale).powi(2)).sum::<f64>();
        }
        if let Some(p) = opts.progress {
            p(crate::fit::Progress::Simulation);
        }
        return Ok(Some(sse));
    }
    let sub = FitOptions {
        max_iterations: opts.max_iterations,
        ftol: opts.ftol,
        xtol: opts.xtol,
        threads: opts.threads,
        progress: opts.progress,
        cancel: opts.cancel.clone(),
        weights: result.weights,
        gradient: opts.gradient,
        uncertainty: crate::bootstrap::Uncertainty::Wald,
    };
    match fit(&fixed, &rest, &sub) {
        Ok(r) => Ok(Some(weighted_sse(&r))),
        Err(FitError::Interrupted) => Err(FitError::Interrupted),
        Err(_) => Ok(None),
    }
}

/// The grid points that bracket an end: `((x, Δ) last below the threshold, (x, Δ) first
/// at or above it)` walking out from the optimum (upwards when `up`); `None` when the
/// profile stays below it (an open end) or fails first.
fn bracket(points: &[ProfilePoint], optimum: f64, up: bool) -> Option<((f64, f64), (f64, f64))> {
    let at = points.iter().position(|p| p.value == optimum).unwrap_or(0);
    let walk: Box<dyn Iterator<Item = &ProfilePoint>> =
        if up { Box::new(points[at + 1..].iter()) } else { Box::new(points[..at].iter().rev()) };
    let mut inside = (optimum, 0.0);
    for p in walk {
        let d = p.delta?;
        if d >= THRESHOLD {
            return Some((inside, (p.value, d)));
        }
        inside = (p.value, d.max(0.0));
    }
    None
}

/// Where `Δ(x) = THRESHOLD` between `inside` (below it) and `outside` (at or above), by
/// the Illinois variant of regula falsi (Dowell & Jarratt 1971): a false-position step,
/// and the retained end's excess halved whenever the same end is kept twice, which keeps
/// the convergence superlinear. Stops when the bracket is narrower than `tol`, after
/// [`MAX_ROOT_STEPS`] evaluations, or where a refit fails (the last estimate is returned).
fn root(
    delta: &mut dyn FnMut(f64) -> Result<Option<f64>, FitError>,
    inside: (f64, f64),
    outside: (f64, f64),
    tol: f64,
) -> Result<f64, FitError> {
    let (mut a, mut fa) = (inside.0, inside.1 - THRESHOLD);
    let (mut b, mut fb) = (outside.0, outside.1 - THRESHOLD);
    let mut kept = 0i8;
    for _ in 0..MAX_ROOT_STEPS {
        let x = b - fb * (b - a) / (fb - fa);
        if (b - a).abs() <= tol || !x.is_finite() {
            return Ok(x);
        }
        let Some(d) = delta(x)? else { return Ok(x) };
        let fx = d - THRESHOLD;
        if fx == 0.0 {
            return Ok(x);
        }
        if fx < 0.0 {
            (a, fa) = (x, fx);
            if kept == 1 {
                fb *= 0.5;
            }
            kept = 1;
        } else {
            (b, fb) = (x, fx);
            if kept == -1 {
                fa *= 0.5;
            }
            kept = -1;
        }
        if (b - a).abs() <= tol {
            return Ok(b - fb * (b - a) / (fb - fa));
        }
    }
    Ok(b - fb * (b - a) / (fb - fa))
}

/// The ends where `Δ` first reaches the threshold walking out from the optimum, by linear
/// interpolation on the grid (the width estimate that sets the root search's tolerance).
fn interval(points: &[ProfilePoint], optimum: f64) -> (Option<f64>, Option<f64>) {
    let at = points.iter().position(|p| p.value == optimum).unwrap_or(0);
    let cross = |seq: &mut dyn Iterator<Item = &ProfilePoint>| {
        let (mut x0, mut d0) = (optimum, 0.0);
        for p in seq {
            let d = p.delta?;
            if d >= THRESHOLD {
                return Some(x0 + (THRESHOLD - d0) / (d - d0) * (p.value - x0));
            }
            (x0, d0) = (p.value, d.max(0.0));
        }
        None
    };
    let lower = cross(&mut points[..at].iter().rev());
    let upper = cross(&mut points[at + 1..].iter());
    (lower, upper)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(value: f64, delta: f64) -> ProfilePoint {
        ProfilePoint { value, weighted_sse: Some(delta), delta: Some(delta) }
    }

    /// Issue 34: the ends are found to 1e-3 of the width, not read off the grid. On the
    /// 9-point grid of ±4 standard errors, linear interpolation of `Δ = x²` is 0.7 % off
    /// the true 1.96; the root search is within the tolerance, in few evaluations.
    #[test]
    fn the_root_search_finds_the_ends_to_the_tolerance() {
        let truth = THRESHOLD.sqrt();
        let grid: Vec<ProfilePoint> = (-4..=4).map(|i| pt(i as f64, (i * i) as f64)).collect();
        let (lo, hi) = interval(&grid, 0.0);
        let width = hi.unwrap() - lo.unwrap();
        assert!((hi.unwrap() - truth).abs() > 0.005 * truth, "the linear estimate {hi:?} is coarse");
        for up in [false, true] {
            let (inside, outside) = bracket(&grid, 0.0, up).unwrap();
            let mut calls = 0;
            let mut f = |x: f64| -> Result<Option<f64>, FitError> {
                calls += 1;
                Ok(Some(x * x))
            };
            let x = root(&mut f, inside, outside, ROOT_TOLERANCE * width).unwrap();
            let want = if up { truth } else { -truth };
            assert!((x - want).abs() < ROOT_TOLERANCE * width, "{x} vs {want}");
            assert!(calls <= 8, "{calls} evaluations");
        }
        // An end the grid does not close is open: no bracket.
        let flat: Vec<ProfilePoint> = [-3.0, 0.0, 1.0, 2.0].iter().map(|&x| pt(x, 0.1 * x * x)).collect();
        assert!(bracket(&flat, 0.0, true).is_none() && bracket(&flat, 0.0, false).is_none());
    }

    #[test]
    fn interval_ends_are_interpolated_and_open_ends_are_none() {
        // Δ = x² on a grid: the ends are near ±1.96 (linear interpolation between 1.5 and 2.5).
        let pts: Vec<ProfilePoint> = [-2.5, -1.5, -0.5, 0.0, 0.5, 1.5, 2.5].iter().map(|&x| pt(x, x * x)).collect();
        let (lo, hi) = interval(&pts, 0.0);
        let expect = 1.5 + (THRESHOLD - 2.25) / (6.25 - 2.25);
        assert!((lo.unwrap() + expect).abs() < 1e-12 && (hi.unwrap() - expect).abs() < 1e-12, "{lo:?} {hi:?}");
        // A profile that stays low on the right is open there.
        let flat: Vec<ProfilePoint> =
            [-3.0, 0.0, 1.0, 2.0].iter().map(|&x| pt(x, if x < 0.0 { 9.0 } else { 0.1 * x })).collect();
        let (lo, hi) = interval(&flat, 0.0);
        assert!(lo.is_some() && hi.is_none());
    }
}

//! Fitting scenario parameters to records by bounded nonlinear least squares over full
//! simulations, with the workspace's Levenberg-Marquardt solver ([`sedof_lm`]).
//!
//! A parameter is a dotted scenario path (`muscle.f_ae_max`, `muscle.serial.stiffness`,
//! `muscle.closure.kappa`, …) set with [`sedof_core::scenario::set::apply`] before the
//! scenario is checked, so every rule of the scenario format still applies. The residuals
//! are the signed errors of [`crate::align::compare`] of every record, concatenated, each
//! record's divided by its scale ([`crate::noise::Weights`]): its noise level estimated
//! from the record ([`crate::noise::noise_level`], the default), or 1 (`equal`: each
//! measured point weighs alike in its unit). With noise weights, records of different
//! kinds (N and m/s) can be fitted jointly.
//!
//! The Jacobian comes from forward sensitivities where every record supports them
//! ([`crate::gradient`]: one augmented run per record, exact to the solver tolerance),
//! else from central finite differences over full simulations (`2p` runs per record,
//! relative step [`crate::gradient::FD_STEP`]);
//! [`FitOptions::gradient`] chooses. The simulations of one batch run on a pool of
//! threads; each result lands in its own slot, so the outcome does not depend on the
//! thread count.
//!
//! The covariance is `s² (JᵀJ)⁻¹` with `s² = Σr² / (m - p)` (weighted residuals) at the
//! optimum, the standard errors the square roots of its diagonal, and the correlation
//! `cov_ij / sqrt(cov_ii cov_jj)`: they assume independent residuals, which digitised,
//! densely sampled curves are not, so read the standard errors as lower bounds.

use crate::align::{compare, rms_max};
use crate::bootstrap::{self, BlockPlan, Bootstrap, SplitMix64, Uncertainty};
use crate::data::{Dataset, Kind};
use crate::gradient::{
    case_jacobian, case_residuals_and_jacobian, fd_points, sensitivity_support, Gradient, FD_TEXT, SENSITIVITY_TEXT,
};
use crate::noise::{noise_level, Weights};
use crate::sim::{simulate, with_lift_off};
use sedof_core::integrate::Control;
use sedof_core::scenario::set;
use sedof_lm as lm;
use serde_json::Value;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Dotted scenario path.
    pub path: String,
    /// Start value (SI units of the field).
    pub start: f64,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

impl Param {
    /// Default bounds around a start value: `[start / 10, 10 · start]`, with ratios
    /// (`r_pde`, `r_se`, `kappa`) kept below 0.99 (their rules require < 1).
    pub fn default_bounds(path: &str, start: f64) -> (f64, f64) {
        let last = path.rsplit('.').next().unwrap_or(path);
        let (lo, hi) = if start > 0.0 { (start / 10.0, start * 10.0) } else { (start * 10.0, start / 10.0) };
        if matches!(last, "r_pde" | "r_se" | "kappa") {
            (lo.max(1e-6), hi.min(0.99))
        } else {
            (lo, hi)
        }
    }
}

/// A record with the scenario that reproduces it.
#[derive(Debug, Clone)]
pub struct Case {
    /// The scenario as JSON (parameters are applied to a copy).
    pub scenario: Value,
    /// The record.
    pub data: Dataset,
    /// Release at lift-off, recomputed for every parameter set ([`crate::sim::with_lift_off`]).
    pub lift_off: bool,
}

/// Errors of one record at one parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseError {
    /// Record file name.
    pub file: String,
    /// What the record measures (its error unit is `kind.error_unit()`).
    pub kind: Kind,
    /// The record's noise level estimated from its data ([`noise_level`]), in its unit.
    pub noise: f64,
    /// Points compared.
    pub points: usize,
    /// RMS error.
    pub rms: f64,
    /// Largest error magnitude.
    pub max_abs: f64,
}

/// A fitted parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    /// The parameter as given.
    pub param: Param,
    /// Value at the optimum.
    pub value: f64,
    /// Standard error from the Jacobian at the optimum (`None` if `JᵀJ` is singular).
    pub std_error: Option<f64>,
    /// True when the optimum lies on a bound (the standard error is then not meaningful).
    pub at_bound: bool,
}

/// The result of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResult {
    /// Kind of the records (`None` when they are of mixed kinds).
    pub kind: Option<Kind>,
    /// How the records were weighted.
    pub weights: Weights,
    /// Fitted parameters in the order given.
    pub params: Vec<Fitted>,
    /// Per-record errors with the start values.
    pub before: Vec<CaseError>,
    /// Per-record errors with the fitted values.
    pub after: Vec<CaseError>,
    /// RMS over all points with the start values (`None` for mixed kinds: no common unit).
    pub rms_before: Option<f64>,
    /// RMS over all points with the fitted values (`None` for mixed kinds).
    pub rms_after: Option<f64>,
    /// RMS of the weighted residuals (what the fit minimises) with the start values.
    pub weighted_rms_before: f64,
    /// RMS of the weighted residuals with the fitted values.
    pub weighted_rms_after: f64,
    /// Covariance of the parameters (rows and columns in the order of `params`; zero for
    /// a parameter on a bound); `None` when `JᵀJ` is singular.
    pub covariance: Option<Vec<Vec<f64>>>,
    /// Outer iterations.
    pub iterations: usize,
    /// Why the solver stopped.
    pub stop: String,
    /// True when the stop criterion indicates a (local) minimum.
    pub converged: bool,
    /// How the Jacobian was computed (contains `sensitivity` or `finite differences`).
    pub gradient: String,
    /// The projected gradient at the end, scaled as the solver's stop test
    /// ([`sedof_lm::Fit::gradient_norm`]).
    pub gradient_norm: f64,
    /// The Gauss-Newton step that remains at the end, in standard errors
    /// ([`sedof_lm::Fit::newton_step`]; `None` without a covariance).
    pub newton_step: Option<f64>,
    /// Whether the end is a stationary point ([`sedof_lm::Fit::stationary`]).
    pub stationary: bool,
    /// Points over all records (`m`).
    pub n_points: usize,
    /// Fitted parameters (`k`).
    pub n_params: usize,
    /// Weighted residual sum of squares at the optimum, `Σ (r/σ)²` (what the fit minimises).
    pub rss: f64,
    /// Akaike's criterion for least squares, `m ln(rss/m) + 2k`.
    pub aic: f64,
    /// Schwarz's Bayesian criterion, `m ln(rss/m) + k ln m`.
    pub bic: f64,
    /// True when a parameter ended on a bound: the standard errors, `aic` and `bic`
    /// assume an interior optimum and do not hold then.
    pub on_bound: bool,
    /// What a reader should know before using the result (a stop that is not stationary,
    /// a parameter on a bound), each saying what to try.
    pub warnings: Vec<String>,
    /// How the uncertainty was stated.
    pub uncertainty: Uncertainty,
    /// The moving-block bootstrap, when asked for.
    pub bootstrap: Option<Bootstrap>,
}

/// Why a fit could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// Bad request (parameters, bounds, records).
    #[error("{0}")]
    Invalid(String),
    /// The start point cannot be simulated or compared.
    #[error("at the start values: {0}")]
    Start(String),
    /// The cancel flag was set.
    #[error("interrupted")]
    Interrupted,
}

/// Progress of a fit, for bars and logs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Progress {
    /// One simulation finished.
    Simulation,
}

/// Fit settings.
pub struct FitOptions<'a> {
    /// Most Levenberg-Marquardt iterations.
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction.
    pub ftol: f64,
    /// Stop when every parameter moves by less than `xtol · (|p| + xtol)`.
    pub xtol: f64,
    /// Worker threads (at least 1).
    pub threads: usize,
    /// Called on progress (from worker threads too).
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
    /// Set from outside (e.g. on SIGINT) to stop: running simulations stop after their
    /// current step and the fit returns [`FitError::Interrupted`].
    pub cancel: Option<Arc<AtomicBool>>,
    /// How the records' residuals are weighted.
    pub weights: Weights,
    /// How the Jacobian is computed.
    pub gradient: Gradient,
    /// How the uncertainty is stated (the Wald covariance always; the block bootstrap too
    /// when asked).
    pub uncertainty: Uncertainty,
}

impl Default for FitOptions<'_> {
    fn default() -> Self {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self {
            max_iterations: 30,
            ftol: 1e-6,
            xtol: 1e-6,
            threads,
            progress: None,
            cancel: None,
            weights: Weights::Noise,
            gradient: Gradient::Auto,
            uncertainty: Uncertainty::Wald,
        }
    }
}

/// The start value of `path` in a scenario, if it is a number there.
pub fn value_at(scenario: &Value, path: &str) -> Option<f64> {
    let mut node = scenario;
    for part in path.split('.') {
        node = match node {
            Value::Object(m) => m.get(part)?,
            Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    node.as_f64()
}

/// The scenario of `case` with parameters `x` applied.
pub fn with_params(scenario: &Value, params: &[Param], x: &[f64]) -> Result<Value, String> {
    let mut v = scenario.clone();
    for (p, xi) in params.iter().zip(x) {
        let num = serde_json::Number::from_f64(*xi).ok_or_else(|| format!("{} = {xi}: not finite", p.path))?;
        set::apply(&mut v, &format!("{}={num}", p.path)).map_err(|e| e.to_string())?;
    }
    Ok(v)
}

/// Residuals of one record at `x`.
pub fn case_residuals(case: &Case, params: &[Param], x: &[f64], control: &Control) -> Result<Vec<f64>, String> {
    let v = with_params(&case.scenario, params, x)?;
    let name = case.data.file_name();
    let v = if case.lift_off { with_lift_off(&v, control).map_err(|e| format!("{name}: {e}"))? } else { v };
    let trace = simulate(&v, control).map_err(|e| format!("{name}: {e}"))?;
    let c = compare(&trace, &case.data).map_err(|e| format!("{}: {e}", case.data.file_name()))?;
    Ok(c.residuals())
}

/// Residuals of one record, or why they could not be computed.
type CaseResiduals = Result<Vec<f64>, String>;

/// Residual derivatives of one record (rows of residuals), or why not.
type CaseJacobian = Result<Vec<Vec<f64>>, String>;

struct Model<'a> {
    cases: &'a [Case],
    /// What each case's residuals are divided by.
    scales: Vec<f64>,
    params: &'a [Param],
    threads: usize,
    points: usize,
    progress: Option<&'a (dyn Fn(Progress) + Sync)>,
    control: Control,
    /// Jacobian by forward sensitivities (else by finite differences).
    sensitivity: bool,
    /// With sensitivities: the Jacobian computed together with the last residuals, and
    /// where (the solver asks for it at the point it just accepted).
    cached: Mutex<Option<(Vec<f64>, Vec<f64>)>>,
    /// Added to the weighted residuals (a bootstrap replicate's `r* − r̂`).
    offset: Option<Vec<f64>>,
}

impl Model<'_> {
    fn cancelled(&self) -> bool {
        self.control.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// Runs `job(k)` for `k` in `0..jobs` on the pool (each worker takes the next index),
    /// in index order; a job started after a cancel request gives "interrupted" instead.
    fn on_pool<T: Send>(&self, jobs: usize, job: impl Fn(usize) -> Result<T, String> + Sync) -> Vec<Result<T, String>> {
        let slots: Vec<Mutex<Option<Result<T, String>>>> = (0..jobs).map(|_| Mutex::new(None)).collect();
        let next = AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..self.threads.clamp(1, jobs.max(1)) {
                s.spawn(|| loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= jobs {
                        break;
                    }
                    let r = if self.cancelled() { Err("interrupted".to_string()) } else { job(k) };
                    *slots[k].lock().expect("no panics while holding") = Some(r);
                    if let Some(p) = self.progress {
                        p(Progress::Simulation);
                    }
                });
            }
        });
        slots.into_iter().map(|m| m.into_inner().expect("not poisoned").expect("filled")).collect()
    }

    /// Residuals per parameter set per case, simulated on the pool.
    fn per_case(&self, xs: &[Vec<f64>]) -> Vec<Vec<Result<Vec<f64>, String>>> {
        let n = self.cases.len();
        let flat: Vec<CaseResiduals> =
            self.on_pool(xs.len() * n, |k| case_residuals(&self.cases[k % n], self.params, &xs[k / n], &self.control));
        let mut flat = flat.into_iter();
        (0..xs.len()).map(|_| (0..n).map(|_| flat.next().expect("jobs")).collect()).collect()
    }

    /// All residuals at each parameter set; `None` where a simulation failed or a record
    /// produced a different number of points.
    fn batch(&self, xs: &[Vec<f64>]) -> Vec<Option<Vec<f64>>> {
        self.per_case(xs)
            .into_iter()
            .map(|cases| {
                let mut all = Vec::with_capacity(self.points);
                for (r, s) in cases.into_iter().zip(&self.scales) {
                    all.extend(r.ok()?.into_iter().map(|e| e / s));
                }
                (all.len() == self.points).then_some(all)
            })
            .collect()
    }

    /// The Jacobian by forward sensitivities: one augmented run per record, on the pool.
    fn sensitivity_jacobian(&self, p: &[f64], j: &mut [f64]) -> bool {
        let paths: Vec<&str> = self.params.iter().map(|q| q.path.as_str()).collect();
        let results: Vec<CaseJacobian> = self.on_pool(self.cases.len(), |k| {
            let c = &self.cases[k];
            with_params(&c.scenario, self.params, p)
                .and_then(|v| case_jacobian(&v, c.lift_off, &c.data, &paths, &self.control))
        });
        let Ok(rows) = results.into_iter().collect::<Result<Vec<_>, String>>() else {
            return false;
        };
        self.assemble(&rows, p.len(), j)
    }

    /// Writes the scaled rows of every record into `j`; false if a row is missing or not
    /// finite.
    fn assemble(&self, rows: &[Vec<Vec<f64>>], np: usize, j: &mut [f64]) -> bool {
        let mut row = 0;
        for (case, scale) in rows.iter().zip(&self.scales) {
            for r in case {
                if row >= self.points || r.iter().any(|x| !x.is_finite()) {
                    return false;
                }
                for (k, v) in r.iter().enumerate() {
                    j[row * np + k] = v / scale;
                }
                row += 1;
            }
        }
        row == self.points
    }

    /// Residuals and Jacobian from one run with sensitivities per record (a record whose
    /// run with sensitivities fails gets a plain run: residuals, no Jacobian). `None`
    /// where a record cannot be run at all.
    fn residuals_with_jacobian(&self, p: &[f64]) -> Option<(Vec<f64>, Option<Vec<f64>>)> {
        let paths: Vec<&str> = self.params.iter().map(|q| q.path.as_str()).collect();
        let results = self.on_pool(self.cases.len(), |k| {
            let c = &self.cases[k];
            let v = with_params(&c.scenario, self.params, p)?;
            match case_residuals_and_jacobian(&v, c.lift_off, &c.data, &paths, &self.control) {
                Ok((r, rows)) => Ok((r, Some(rows))),
                Err(_) => case_residuals(c, self.params, p, &self.control).map(|r| (r, None)),
            }
        });
        let mut all = Vec::with_capacity(self.points);
        let mut rows = Vec::with_capacity(self.cases.len());
        for (result, s) in results.into_iter().zip(&self.scales) {
            let (r, case_rows) = result.ok()?;
            all.extend(r.into_iter().map(|e| e / s));
            rows.push(case_rows);
        }
        if all.len() != self.points {
            return None;
        }
        let rows: Option<Vec<_>> = rows.into_iter().collect();
        let jac = rows.and_then(|rows| {
            let mut j = vec![0.0; self.points * p.len()];
            self.assemble(&rows, p.len(), &mut j).then_some(j)
        });
        Some((all, jac))
    }
}

impl lm::Residuals for Model<'_> {
    fn len(&self) -> usize {
        self.points
    }

    /// With sensitivities, each evaluation brings its Jacobian along: at an accepted trial
    /// point, which is where the solver asks for the next Jacobian, it costs no further run.
    /// A bootstrap replicate's offset is added to them.
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        self.plain_residuals(p, r);
        if let Some(o) = &self.offset {
            for (ri, oi) in r.iter_mut().zip(o) {
                *ri += oi;
            }
        }
    }

    fn jacobian(&self, p: &[f64], j: &mut [f64]) -> bool {
        self.plain_jacobian(p, j)
    }
}

impl Model<'_> {
    /// The weighted residuals at `p` (infinite where a record cannot be run).
    fn plain_residuals(&self, p: &[f64], r: &mut [f64]) {
        if self.sensitivity {
            let got = self.residuals_with_jacobian(p);
            let mut cached = self.cached.lock().expect("no panics while holding");
            *cached = None;
            match got {
                Some((v, jac)) => {
                    r.copy_from_slice(&v);
                    *cached = jac.map(|j| (p.to_vec(), j));
                }
                None => r.fill(f64::INFINITY),
            }
            return;
        }
        match self.batch(&[p.to_vec()]).pop().flatten() {
            Some(v) => r.copy_from_slice(&v),
            // A parameter set the model cannot run is infinitely bad: the solver rejects it.
            None => r.fill(f64::INFINITY),
        }
    }

    /// Central differences ([`fd_points`]: relative step [`crate::gradient::FD_STEP`],
    /// one-sided at a bound), all `2p` simulations (times the records) in one parallel
    /// batch, at the scenarios' own tolerances. The step is small enough that a quick release's
    /// nearest-point distance rarely changes its nearest segment inside a difference, and
    /// large enough that the integrators' tolerance-level noise, divided by the step,
    /// leaves every documented fit within 1e-3 of its sensitivity fit (docs/experiments.md,
    /// "Fits with both gradients", has the measurements behind the choice).
    fn plain_jacobian(&self, p: &[f64], j: &mut [f64]) -> bool {
        if self.sensitivity {
            if let Some((at, jac)) = self.cached.lock().expect("no panics while holding").as_ref() {
                if at.as_slice() == p {
                    j.copy_from_slice(jac);
                    return true;
                }
            }
            return self.sensitivity_jacobian(p, j);
        }
        let n = p.len();
        let mut xs = Vec::with_capacity(2 * n);
        let mut steps = Vec::with_capacity(n);
        for (k, par) in self.params.iter().enumerate() {
            let (hi, lo) = fd_points(p[k], par.lower, par.upper);
            let (mut a, mut b) = (p.to_vec(), p.to_vec());
            a[k] = hi;
            b[k] = lo;
            xs.push(a);
            xs.push(b);
            steps.push(hi - lo);
        }
        let rs = self.batch(&xs);
        for k in 0..n {
            let (Some(a), Some(b)) = (&rs[2 * k], &rs[2 * k + 1]) else {
                return false;
            };
            for i in 0..self.points {
                j[i * n + k] = (a[i] - b[i]) / steps[k];
            }
        }
        true
    }
}

/// Per-record errors, the RMS over all points in their unit, and the weighted RMS.
struct Errors {
    cases: Vec<CaseError>,
    rms: f64,
    weighted_rms: f64,
}

fn errors_of(
    cases: &[Case],
    noise: &[f64],
    scales: &[f64],
    per_case: &[Result<Vec<f64>, String>],
) -> Result<Errors, String> {
    let mut out = Vec::new();
    let (mut all, mut weighted) = (Vec::new(), Vec::new());
    for (k, (c, r)) in cases.iter().zip(per_case).enumerate() {
        let r = r.as_ref().map_err(Clone::clone)?;
        let (rms, max_abs) = rms_max(r);
        out.push(CaseError {
            file: c.data.file_name(),
            kind: c.data.kind,
            noise: noise[k],
            points: r.len(),
            rms,
            max_abs,
        });
        all.extend_from_slice(r);
        weighted.extend(r.iter().map(|e| e / scales[k]));
    }
    Ok(Errors { cases: out, rms: rms_max(&all).0, weighted_rms: rms_max(&weighted).0 })
}

/// Fits `params` to the records of `cases`.
pub fn fit(cases: &[Case], params: &[Param], opts: &FitOptions) -> Result<FitResult, FitError> {
    if cases.is_empty() {
        return Err(FitError::Invalid("no records given: at least one data file is needed".into()));
    }
    if params.is_empty() {
        return Err(FitError::Invalid("no parameters given: name at least one with --param PATH".into()));
    }
    let first = cases[0].data.kind;
    let mixed = cases.iter().find(|c| c.data.kind != first);
    if let (Some(c), Weights::Equal) = (mixed, opts.weights) {
        return Err(FitError::Invalid(format!(
            "{} is a {} record but {} is a {first} record: records of different kinds have different error units; fit them jointly with --weights noise, or separately",
            c.data.file_name(),
            c.data.kind,
            cases[0].data.file_name()
        )));
    }
    let kind = mixed.is_none().then_some(first);
    for (i, p) in params.iter().enumerate() {
        if !p.lower.is_finite() || !p.upper.is_finite() || p.lower >= p.upper {
            return Err(FitError::Invalid(format!(
                "bounds of {} = [{}, {}]: need finite lower < upper",
                p.path, p.lower, p.upper
            )));
        }
        if !(p.lower..=p.upper).contains(&p.start) {
            return Err(FitError::Invalid(format!(
                "{} = {}: start value outside its bounds [{}, {}]",
                p.path, p.start, p.lower, p.upper
            )));
        }
        if params[..i].iter().any(|q| q.path == p.path) {
            return Err(FitError::Invalid(format!("--param {}: given twice", p.path)));
        }
    }
    let lower: Vec<f64> = params.iter().map(|p| p.lower).collect();
    let upper: Vec<f64> = params.iter().map(|p| p.upper).collect();
    // Checked before any simulation runs. Simulations carry tolerance-level noise: stop
    // well above round-off.
    let lm_opts = lm::Options::default()
        .with_bounds(lower, upper)
        .and_then(|o| o.with_max_iterations(opts.max_iterations))
        .and_then(|o| o.with_ftol(opts.ftol))
        .and_then(|o| o.with_xtol(opts.xtol))
        .and_then(|o| o.with_gtol(1e-10))
        .map_err(|e| FitError::Invalid(e.to_string()))?;
    let x0: Vec<f64> = params.iter().map(|p| p.start).collect();
    let paths: Vec<&str> = params.iter().map(|p| p.path.as_str()).collect();
    let support = cases
        .iter()
        .try_for_each(|c| sensitivity_support(&c.scenario, &paths).map_err(|e| format!("{}: {e}", c.data.file_name())));
    let (sensitivity, gradient) = match (opts.gradient, support) {
        (Gradient::FiniteDifferences, _) => (false, FD_TEXT.to_string()),
        (Gradient::Auto | Gradient::Sensitivity, Ok(())) => (true, SENSITIVITY_TEXT.to_string()),
        (Gradient::Sensitivity, Err(e)) => {
            return Err(FitError::Invalid(format!("--gradient sensitivity: {e} (use --gradient fd)")))
        }
        (Gradient::Auto, Err(e)) => (false, format!("{FD_TEXT}; sensitivities unavailable: {e}")),
    };
    let control = Control { cancel: opts.cancel.clone() };
    let noise: Vec<f64> = cases.iter().map(|c| noise_level(&c.data)).collect();
    let scales: Vec<f64> = noise.iter().map(|&n| opts.weights.scale(n)).collect();
    let probe = Model {
        cases,
        scales: scales.clone(),
        params,
        threads: opts.threads,
        points: 0,
        progress: opts.progress,
        control,
        sensitivity,
        cached: Mutex::new(None),
        offset: None,
    };
    let start = probe.per_case(std::slice::from_ref(&x0)).pop().expect("one");
    if probe.cancelled() {
        return Err(FitError::Interrupted);
    }
    let before = errors_of(cases, &noise, &scales, &start).map_err(FitError::Start)?;
    let points = before.cases.iter().map(|c| c.points).sum();
    let model = Model { points, ..probe };
    let res = lm::minimize(&model, &x0, &lm_opts);
    // Cancelled evaluations look like failed points to the solver, which then stalls (or
    // refuses the start) at once; report the interruption instead.
    if model.cancelled() {
        return Err(FitError::Interrupted);
    }
    let res = res.map_err(|e| FitError::Start(e.to_string()))?;
    let end = model.per_case(std::slice::from_ref(&res.params)).pop().expect("one");
    let after = errors_of(cases, &noise, &scales, &end).map_err(FitError::Start)?;
    let n = params.len();
    let bootstrap = match opts.uncertainty {
        Uncertainty::Wald => None,
        Uncertainty::BlockBootstrap { replicates, seed } => {
            let sizes: Vec<usize> = after.cases.iter().map(|c| c.points).collect();
            let b = block_bootstrap(&model, &lm_opts, &res, &sizes, replicates, seed, opts.threads);
            if model.cancelled() {
                return Err(FitError::Interrupted);
            }
            Some(b?)
        }
    };
    let covariance = res.covariance.as_ref().map(|c| c.chunks(n).map(<[f64]>::to_vec).collect());
    let fitted = params
        .iter()
        .enumerate()
        .map(|(j, par)| Fitted {
            param: par.clone(),
            value: res.params[j],
            std_error: res.std_errors[j],
            at_bound: res.at_bound[j],
        })
        .collect();
    let rss = 2.0 * res.cost;
    let m = points as f64;
    let k = n as f64;
    let log_fit = m * (rss / m).max(f64::MIN_POSITIVE).ln();
    let stationary = res.stationary();
    let warnings = warnings(&res, params, sensitivity, stationary);
    Ok(FitResult {
        gradient_norm: res.gradient_norm,
        newton_step: res.newton_step,
        stationary,
        n_points: points,
        n_params: n,
        rss,
        aic: log_fit + 2.0 * k,
        bic: log_fit + k * m.ln(),
        on_bound: res.at_bound.iter().any(|&b| b),
        warnings,
        uncertainty: opts.uncertainty,
        bootstrap,
        kind,
        weights: opts.weights,
        params: fitted,
        rms_before: kind.map(|_| before.rms),
        rms_after: kind.map(|_| after.rms),
        weighted_rms_before: before.weighted_rms,
        weighted_rms_after: after.weighted_rms,
        before: before.cases,
        after: after.cases,
        covariance,
        iterations: res.iterations,
        stop: res.termination.to_string(),
        converged: res.termination.converged(),
        gradient,
    })
}

/// The warnings of a finished fit: a stop that is not stationary, parameters on a bound.
fn warnings(res: &lm::Fit, params: &[Param], sensitivity: bool, stationary: bool) -> Vec<String> {
    let mut out = Vec::new();
    if !stationary {
        let step = res.newton_step.map_or_else(
            || "no covariance".to_string(),
            |s| format!("a Gauss-Newton step of {s:.3} standard errors remains"),
        );
        let try_this = if sensitivity {
            "try a smaller --ftol, more --max-iterations or other start values"
        } else {
            "try --gradient sensitivity (exact Jacobians), a smaller --ftol or other start values"
        };
        out.push(format!(
            "the fit stopped ({}) at a point that is not stationary (gradient_norm {:.3e}, {step}): the values and their standard errors are not those of an optimum; {try_this}",
            res.termination, res.gradient_norm
        ));
    }
    for (p, (&on, &x)) in params.iter().zip(res.at_bound.iter().zip(&res.params)) {
        if on {
            out.push(format!(
                "{} ended on its bound {x}: its standard error is not given and aic/bic do not hold; widen --bounds {}=LO:HI if the bound is not physical",
                p.path, p.path
            ));
        }
    }
    out
}

/// The moving-block bootstrap of a finished fit ([`crate::bootstrap`]): `replicates`
/// refits from the optimum with resampled residual blocks, on `threads` workers (each
/// refit runs its simulations on one thread, so results do not depend on the count).
fn block_bootstrap(
    model: &Model,
    lm_opts: &lm::Options,
    res: &lm::Fit,
    sizes: &[usize],
    replicates: usize,
    seed: u64,
    threads: usize,
) -> Result<Bootstrap, FitError> {
    if replicates < bootstrap::MIN_REPLICATES {
        return Err(FitError::Invalid(format!(
            "bootstrap replicates = {replicates}: must be >= {}",
            bootstrap::MIN_REPLICATES
        )));
    }
    let mut plans = Vec::with_capacity(sizes.len());
    let mut at = 0;
    for (case, &size) in model.cases.iter().zip(sizes) {
        let r = &res.residuals[at..at + size];
        let rho = bootstrap::lag1_autocorrelation(r);
        plans.push(BlockPlan {
            file: case.data.file_name(),
            points: size,
            lag1_autocorrelation: rho,
            block_length: bootstrap::block_length(size, rho),
        });
        at += size;
    }
    // An isometric record's baseline is the mean of its pre-stimulus points: a resampled
    // record has its own, which shifts all its residuals by minus the mean of the
    // resampled pre-stimulus residuals (the fitted ones average zero there).
    let baselines: Vec<Option<Vec<usize>>> = model
        .cases
        .iter()
        .map(|c| {
            let v = with_params(&c.scenario, model.params, &res.params).ok()?;
            let sc = sedof_core::scenario::Scenario::from_value(&v).ok()?;
            crate::align::baseline_indices(&sc, &c.data)
        })
        .collect();
    let replicate = |b: usize| -> Option<lm::Fit> {
        let mut rng = SplitMix64::new(seed, b as u64);
        let mut offset = Vec::with_capacity(model.points);
        let mut at = 0;
        for (plan, base) in plans.iter().zip(&baselines) {
            let r = &res.residuals[at..at + plan.points];
            let star = bootstrap::resample(r, plan.block_length, &mut rng);
            let shift = base.as_ref().map_or(0.0, |idx| idx.iter().map(|&i| star[i]).sum::<f64>() / idx.len() as f64);
            offset.extend(star.iter().zip(r).map(|(s, r)| s - shift - r));
            at += plan.points;
        }
        let refit = Model {
            cases: model.cases,
            scales: model.scales.clone(),
            params: model.params,
            threads: 1,
            points: model.points,
            progress: model.progress,
            control: model.control.clone(),
            sensitivity: model.sensitivity,
            cached: Mutex::new(None),
            offset: Some(offset),
        };
        lm::minimize(&refit, &res.params, lm_opts).ok()
    };
    let slots: Vec<Mutex<Option<Option<lm::Fit>>>> = (0..replicates).map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, replicates) {
            s.spawn(|| loop {
                let b = next.fetch_add(1, Ordering::Relaxed);
                if b >= replicates || model.cancelled() {
                    break;
                }
                let r = replicate(b);
                *slots[b].lock().expect("no panics while holding") = Some(r);
            });
        }
    });
    let fits: Vec<Option<lm::Fit>> =
        slots.into_iter().map(|m| m.into_inner().expect("not poisoned").flatten()).collect();
    let failed = fits.iter().filter(|f| f.is_none()).count();
    let ok: Vec<&lm::Fit> = fits.iter().flatten().collect();
    if ok.len() < 2 {
        return Err(FitError::Start(format!(
            "block bootstrap: {failed} of {replicates} refits failed; no estimate of the spread"
        )));
    }
    let values: Vec<Vec<f64>> = ok.iter().map(|f| f.params.clone()).collect();
    Ok(Bootstrap {
        replicates,
        seed,
        failed,
        not_converged: ok.iter().filter(|f| !f.termination.converged()).count(),
        blocks: plans,
        params: bootstrap::summarise(&values, res.params.len()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn reads_and_sets_dotted_paths() {
        let v = json!({"muscle": {"f_ae_max": 30.0, "serial": {"stiffness": 3e4}}, "a": [[0, 1.5]]});
        assert_eq!(value_at(&v, "muscle.serial.stiffness"), Some(3e4));
        assert_eq!(value_at(&v, "a.0.1"), Some(1.5));
        assert_eq!(value_at(&v, "muscle.nope"), None);
        let p = Param { path: "muscle.f_ae_max".into(), start: 30.0, lower: 1.0, upper: 100.0 };
        let w = with_params(&v, &[p], &[31.5]).unwrap();
        assert_eq!(value_at(&w, "muscle.f_ae_max"), Some(31.5));
    }

    #[test]
    fn solver_settings_are_refused_before_any_simulation() {
        // The scenario is empty: reaching a simulation would fail differently.
        let data = crate::data::Dataset::parse("i100.dat".as_ref(), "time\tforce\n0\t1\n0.1\t2\n").unwrap();
        let cases = [Case { scenario: json!({}), data, lift_off: false }];
        let params = [Param { path: "muscle.f_ae_max".into(), start: 30.0, lower: 1.0, upper: 100.0 }];
        let opts = FitOptions { ftol: -1.0, ..FitOptions::default() };
        match fit(&cases, &params, &opts) {
            Err(FitError::Invalid(m)) => assert_eq!(m, "ftol = -1: must be finite and >= 0"),
            other => panic!("expected an invalid ftol, got {other:?}"),
        }
        let opts = FitOptions { max_iterations: 0, ..FitOptions::default() };
        match fit(&cases, &params, &opts) {
            Err(FitError::Invalid(m)) => assert_eq!(m, "max_iterations = 0: must be >= 1"),
            other => panic!("expected an invalid max_iterations, got {other:?}"),
        }
    }

    #[test]
    fn default_bounds_keep_ratios_below_one() {
        assert_eq!(Param::default_bounds("muscle.d_pde_max", 1000.0), (100.0, 10000.0));
        let (lo, hi) = Param::default_bounds("muscle.r_pde", 0.2);
        assert!((lo - 0.02).abs() < 1e-15 && hi == 0.99, "({lo}, {hi})");
    }
}

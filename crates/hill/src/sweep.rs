//! Steady-state sweeps: force-clamp releases and isovelocity ramps of a scenario's
//! muscle, each run until it has settled.
//!
//! # How the sweep muscle is built from a scenario
//! Hill's hyperbola (Eq. 10) is a relation at one muscle length and full activation, so
//! the sweep keeps everything of the scenario's muscle (F_AE,max, the PDE of Eq. 4, the
//! SE law, the closure, serial damping, solver settings) and changes only:
//!
//! * **activation**: `q = 1` throughout (a prescribed activation or an excitation with
//!   activation dynamics is replaced; the isometric equilibrium at `t = 0` is then the
//!   fully active one).
//! * **force-length law**: frozen at its value at the operating point. The operating
//!   point is the isometric equilibrium at the scenario's initial muscle length with
//!   `q = 1`; its AE length is `l_AE,0` and the sweep uses the plateau
//!   `f_L = f_L(l_AE,0)` everywhere, so `F_M,0 = F_AE,max · f_L(l_AE,0)`. On a sloped law
//!   no isotonic or isovelocity run has a steady state (the force keeps drifting with
//!   `l_AE`), and Hill measured his curve over small excursions around one length; the
//!   slope's effect on the internal gearing is measured separately by
//!   [`kappa_probe`](crate::kappa::kappa_probe) on the unmodified law.
//! * **length**: because the plateau makes the force independent of `l_AE`, each run
//!   starts with enough AE length to shorten for the whole time cap at the expected
//!   speed (`l_AE = l_AE,0 + 1.2 · |v| · t_cap`). This is a numerical device that keeps
//!   `l_AE > 0`; it does not change any force.
//!
//! Every one of these changes is an edit of the checked scenario that runs the checker
//! again ([`Scenario::edited`]); the frozen law, which JSON cannot describe, is a code
//! edit of the muscle ([`Scenario::with_muscle`]). The operating point is the initial
//! state of the fully active isometric scenario with the user's own duration (the
//! initial state does not depend on it), so no scenario outside the rules (a zero
//! duration) is ever made.
//!
//! Each run starts in the isometric equilibrium and at once (see [`HOLD`]) either clamps
//! the force (`isotonic` protocol, load `F`) or starts a ramp (`isovelocity`,
//! `dl_M/dt = v`).
//!
//! * **method**: `auto` runs as `bdf`. A run that settles ends in the stiff regime by
//!   construction (what is left is the fast SE-damper mode, time constant
//!   `d_PDE / k_SE`), where `dopri5` keeps its steps at the stability limit and its force
//!   jitters by a few `1e-7` of itself (the tolerance acts on `l_SE`, whose distance from
//!   the slack length is much shorter than `l_SE`); `auto` would switch in every run
//!   anyway, and BDF converges onto the steady state. A method named in the scenario is
//!   kept.
//!
//! # Steady-state criterion
//! The watched quantity is `dl_M/dt` in force-clamp runs and `F_M` in ramps. A run counts
//! as settled at the first output sample `t` (at least one window after the release or
//! ramp start) where, over the samples in `[t - window, t]`,
//! `max(x) - min(x) <= rtol · max(|x(t)|, floor)`, with `floor = 10⁻³ · l_M,max` for
//! velocities and `10⁻³ · F_M,0` for forces (both of the closed-form prediction; the
//! floor keeps a near-zero velocity at loads close to `F_M,0` from demanding
//! unresolvable relative precision). For an exponential approach with time constant τ
//! the remaining distance to the steady value is at most `1 / (1 - exp(-window / τ))`
//! times the change over the window.
//!
//! The criterion reads the run on its own grid of [`SAMPLES_PER_WINDOW`] samples per
//! window (500 Hz for the default 20 ms), not at the scenario's output rate: a 10 kHz grid
//! made building samples the largest cost of a sweep, and for the monotone approach of a
//! settling run the spread over a window is set by its two ends. A recorded sweep
//! (`sedof hill -o`) samples at a whole multiple of that rate, at least the scenario's
//! output rate, and the criterion reads every `m`-th sample, so the same samples decide
//! whether or not the sweep is recorded. A run that reaches `max_duration` without meeting
//! the criterion, or fails, is kept and reported as not settled, and never enters a fit.

use sedof_core::analytic::HillParams;
use sedof_core::integrate::{self, Control, Flow, RunError, Sink, Tee};
use sedof_core::laws::{ForceLength, ForceLengthLaw, SerialElastic};
use sedof_core::model::activation::{Drive, Signal};
use sedof_core::problem::{Problem, Sample, SetupError};
use sedof_core::scenario::{Method, Scenario, ScenarioError};
use serde_json::json;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// Isometric hold before the release or ramp start, in s: none. Each run starts in the
/// isometric equilibrium, which is steady, so a hold would change nothing but cost an
/// integration phase; the release or ramp start is an event at `t = 0`.
pub const HOLD: f64 = 0.0;

/// Samples per settle window that the steady-state criterion reads.
pub const SAMPLES_PER_WINDOW: f64 = 10.0;

/// Shortest settle window in s (its sample grid would otherwise exceed 10 MHz).
pub const MIN_WINDOW: f64 = 1e-6;

/// How a steady point was produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Force clamp: the load is imposed, the velocity is measured.
    Isotonic,
    /// Isovelocity ramp: the velocity is imposed, the force is measured.
    Isovelocity,
    /// Quick release against a hanging mass `m` under gravity `g` with `m · g` the load:
    /// the steady velocity is reached dynamically (the mass, the SE and the PDE ring
    /// down), where a force clamp makes it algebraic under Eq. (C.1). Not part of
    /// [`Setup::jobs`]; see [`Setup::inertial_jobs`] and [`Setup::load_mass`].
    Inertial,
}

impl Mode {
    /// The name used in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Isotonic => "isotonic",
            Mode::Isovelocity => "isovelocity",
            Mode::Inertial => "inertial",
        }
    }

    /// Whether the load is imposed and the velocity measured (clamp or mass).
    pub fn measures_velocity(self) -> bool {
        matches!(self, Mode::Isotonic | Mode::Inertial)
    }
}

/// Which sweeps to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// Force clamps only.
    Isotonic,
    /// Ramps only.
    Isovelocity,
    /// Both, isotonic first.
    Both,
}

impl Selection {
    /// Parses `isotonic`, `isovelocity` or `both`.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "isotonic" => Some(Self::Isotonic),
            "isovelocity" => Some(Self::Isovelocity),
            "both" => Some(Self::Both),
            _ => None,
        }
    }
}

/// The steady-state criterion (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settle {
    /// Window length in s.
    pub window: f64,
    /// Relative tolerance on the spread of the watched quantity over the window.
    pub rtol: f64,
    /// Time cap after the release or ramp start, in s.
    pub max_duration: f64,
}

impl Default for Settle {
    fn default() -> Self {
        Self { window: 0.02, rtol: 1e-7, max_duration: 2.0 }
    }
}

impl Settle {
    /// Rate of the samples the criterion reads, in Hz: [`SAMPLES_PER_WINDOW`] per window,
    /// rounded up to a whole number so that a recording grid at `m` times this rate has
    /// these sample times among its own, bit for bit (`k·m / (m·r)` and `k / r` are the same
    /// correctly rounded quotient).
    pub fn rate(&self) -> f64 {
        (SAMPLES_PER_WINDOW / self.window).ceil()
    }

    /// Checks the values: each names the field and its rule.
    pub fn check(&self) -> Result<(), HillError> {
        let mut bad = Vec::new();
        if !(self.window >= MIN_WINDOW && self.window.is_finite()) {
            bad.push(BadSetting::new(
                "settle.window",
                self.window,
                format!("must be a finite number >= {MIN_WINDOW} s"),
            ));
        }
        if !(self.rtol > 0.0 && self.rtol < 1.0) {
            bad.push(BadSetting::new("settle.rtol", self.rtol, "must be in (0, 1)"));
        }
        if !(self.max_duration > self.window && self.max_duration.is_finite()) {
            bad.push(BadSetting::new(
                "settle.max_duration",
                self.max_duration,
                format!("must be finite and > settle.window ({})", self.window),
            ));
        }
        if bad.is_empty() {
            Ok(())
        } else {
            Err(HillError::Settings(bad))
        }
    }
}

/// Why a sweep could not be set up or run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HillError {
    /// Settings that break their rules, all at once (shown joined by `; `).
    #[error("{}", .0.iter().map(|b| b.to_string()).collect::<Vec<_>>().join("; "))]
    Settings(Vec<BadSetting>),
    /// The force-length law gives no force at the operating point, so there is no Hill curve.
    #[error("muscle.force_length: f_L = {f_l} at the operating point l_AE = {l_ae:.6} m (initial length {length} m, q = 1): must be > 0 for a Hill curve; choose a protocol length on the force-length curve")]
    NoHillCurve {
        /// `f_L(l_AE,0)`, dimensionless.
        f_l: f64,
        /// `l_AE` at the operating point in m.
        l_ae: f64,
        /// The protocol's initial length in m.
        length: f64,
    },
    /// The sweep's scenario edits were refused by the checker.
    #[error("sweep scenario: {0}")]
    Scenario(ScenarioError),
    /// The isometric operating point could not be set up.
    #[error("operating point: {0}")]
    OperatingPoint(SetupError),
    /// The `kappa_eff` probe could not be set up.
    #[error("kappa_eff probe: {0}")]
    KappaProbeSetup(SetupError),
    /// The `kappa_eff` probe's ramp failed.
    #[error("kappa_eff probe: the ramp at {velocity} m/s failed: {source}")]
    KappaProbeRun {
        /// Ramp velocity in m/s.
        velocity: f64,
        /// Why the run stopped.
        source: Box<RunError>,
    },
    /// The user interrupted the sweep.
    #[error("sweep interrupted")]
    Interrupted,
}

/// One setting that breaks its rule: `field = value: rule`.
#[derive(Debug, Clone, PartialEq)]
pub struct BadSetting {
    /// The setting's name (`settle.window`, `points`, ...).
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// The rule it breaks.
    pub rule: String,
}

impl BadSetting {
    /// A setting `field = value` that breaks `rule`.
    pub fn new(field: &'static str, value: impl Into<f64>, rule: impl Into<String>) -> Self {
        Self { field, value: value.into(), rule: rule.into() }
    }
}

impl std::fmt::Display for BadSetting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} = {}: {}", self.field, self.value, self.rule)
    }
}

/// A force-length law frozen at one value (the operating point of the sweep).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrozenForceLength {
    /// `f_L`, dimensionless.
    pub value: f64,
}

impl ForceLength for FrozenForceLength {
    fn value(&self, _l: f64) -> f64 {
        self.value
    }
    fn slope(&self, _l: f64) -> f64 {
        0.0
    }
}

/// The sweep muscle derived from a scenario (see the module docs).
#[derive(Debug, Clone)]
pub struct Setup {
    /// The scenario with full activation and the frozen force-length law (a code edit of
    /// the muscle); protocol, duration and length are set per run by checked edits.
    pub base: Scenario,
    /// The scenario as given (for the `kappa_eff` probe on the unmodified law).
    pub original: Scenario,
    /// AE length at the operating point in m.
    pub l_ae0: f64,
    /// SE length at the operating point in m.
    pub l_se0: f64,
    /// `f_L(l_AE,0)` of the scenario's law.
    pub f_l: f64,
    /// `d f_L / d l_AE` at `l_AE,0` in 1/m.
    pub f_l_slope: f64,
    /// Isometric force `F_M,0 = F_AE,max · f_L(l_AE,0)` in N.
    pub f_m0: f64,
    /// The closed form the time-domain model implies (Eqs. 13-14 at the closure's kappa).
    pub predicted: HillParams,
    /// What was changed relative to the scenario, in words.
    pub notes: Vec<String>,
}

impl Setup {
    /// Derives the sweep muscle from a checked scenario. Every change goes through the
    /// scenario checker ([`Scenario::edited`], [`Scenario::with_muscle`]).
    pub fn new(user: &Scenario) -> Result<Self, HillError> {
        let mut notes = Vec::new();
        if *user.drive() != Drive::Prescribed(Signal::Constant(1.0)) {
            notes.push("activation replaced by q = 1 (Hill's curve is a tetanic relation)".to_string());
        }
        let length = user.protocol().initial_length();
        // The operating point is the initial state of a fully active isometric scenario;
        // it does not depend on the duration, so the user's (checked) one is kept.
        let mut base = user
            .edited(|v| {
                if let Some(top) = v.as_object_mut() {
                    for key in ["excitation", "activation_dynamics", "initial", "description"] {
                        top.remove(key);
                    }
                }
                v["activation"] = json!(1.0);
                v["protocol"] = json!({"type": "isometric", "length": length});
            })
            .map_err(HillError::Scenario)?;
        let problem = Problem::new(&base).map_err(HillError::OperatingPoint)?;
        let (ph, y) = problem.initial();
        let s = problem.snapshot(&ph, 0.0, y);
        let law = &user.muscle().force_length;
        let f_l = law.value(s.l_ae);
        let f_l_slope = law.slope(s.l_ae);
        if f_l.is_nan() || f_l <= 0.0 {
            return Err(HillError::NoHillCurve { f_l, l_ae: s.l_ae, length });
        }
        // Frozen unless the law is the plateau itself: a law that happens to be flat at
        // 1 at the operating point (a bell at its optimum) still changes along the run.
        if !matches!(law, ForceLengthLaw::Plateau) {
            notes.push(format!(
                "force-length law frozen at f_L(l_AE,0 = {:.6} m) = {f_l:.6} (slope {f_l_slope:.6} 1/m)",
                s.l_ae
            ));
            let frozen = ForceLengthLaw::Custom(Arc::new(FrozenForceLength { value: f_l }));
            base = base.with_muscle(move |m| m.force_length = frozen.clone()).map_err(HillError::Scenario)?;
        }
        let f_m0 = user.muscle().f_ae_max * f_l;
        Ok(Setup {
            predicted: user.muscle().hill(),
            original: user.clone(),
            l_ae0: s.l_ae,
            l_se0: s.l_se,
            f_l,
            f_l_slope,
            f_m0,
            base,
            notes,
        })
    }

    /// Maximum shortening speed of the prediction, `l_M,max` (Eq. 15) in m/s.
    pub fn v_max(&self) -> f64 {
        self.predicted.v_max(self.f_m0)
    }

    /// The runs of a sweep with `n` points per mode: loads `F_i = F_M,0 · (i + ½) / n`,
    /// and ramp velocities at the predicted `dl_M/dt(F_i)` (Eq. 11), so that both sweeps
    /// cover (0, F_M,0) evenly and (0, l_M,max) in velocity. Uniform spacing in velocity
    /// would put almost every ramp at a low force when `A_rel` is small (0.0101 for the
    /// equilibrium closure at `R_PDE = 0.01`).
    pub fn jobs(&self, selection: Selection, n: usize) -> Vec<Job> {
        let forces: Vec<f64> = (0..n).map(|i| self.f_m0 * (i as f64 + 0.5) / n as f64).collect();
        let mut jobs = Vec::new();
        if selection != Selection::Isovelocity {
            jobs.extend(forces.iter().map(|&f| Job { mode: Mode::Isotonic, target: f }));
        }
        if selection != Selection::Isotonic {
            jobs.extend(
                forces.iter().map(|&f| Job { mode: Mode::Isovelocity, target: self.predicted.velocity(f, self.f_m0) }),
            );
        }
        jobs
    }

    /// Mass releases at the loads of [`Setup::jobs`], `F_i = F_M,0 · (i + ½) / n`.
    pub fn inertial_jobs(&self, n: usize) -> Vec<Job> {
        (0..n).map(|i| Job { mode: Mode::Inertial, target: self.f_m0 * (i as f64 + 0.5) / n as f64 }).collect()
    }

    /// The mass in kg of an inertial run with load `f` in N: `m = d_PDE(F)² / k_SE(F)`.
    /// Under Eq. (C.1) the load's deviation `s = F_SE - m·g` obeys
    /// `s'' + (k_SE / d_PDE) s' + (k_SE / m) s = 0`, which this mass damps with ratio 1/2
    /// (decay rate `k_SE / (2 d_PDE)`, the fastest any mass reaches); under gearing the
    /// velocity relaxes at about `d_PDE / m = k_SE / d_PDE`.
    pub fn load_mass(&self, f: f64) -> f64 {
        let se = &self.base.muscle().serial;
        let k = se.stiffness(se.length_at(f)).max(1e-9);
        let d = self.base.muscle().pde.coefficient(f);
        d * d / k
    }

    /// How many output samples a run takes per sample the criterion reads: 1, or when
    /// recording the smallest whole multiple of [`Settle::rate`] that reaches the
    /// scenario's output rate.
    pub fn samples_per_settle_sample(&self, settle: &Settle, record: bool) -> u64 {
        if record {
            (self.base.output().rate / settle.rate()).ceil().max(1.0) as u64
        } else {
            1
        }
    }

    /// The scenario of one run, with the settle cap as duration and the output grid of
    /// [`Setup::samples_per_settle_sample`]; checked like any other.
    pub fn scenario(&self, job: &Job, settle: &Settle, record: bool) -> Result<Scenario, ScenarioError> {
        let expected_speed = match job.mode {
            Mode::Isotonic | Mode::Inertial => self.predicted.velocity(job.target, self.f_m0).abs(),
            Mode::Isovelocity => job.target.abs(),
        };
        let length = self.l_se0 + self.l_ae0 + 1.2 * expected_speed * settle.max_duration;
        let protocol = match job.mode {
            Mode::Isotonic => json!({"type": "isotonic", "length": length, "release": HOLD, "force": job.target}),
            Mode::Isovelocity => {
                json!({"type": "isovelocity", "length": length, "start": HOLD, "velocity": job.target})
            }
            Mode::Inertial => {
                let mass = self.load_mass(job.target);
                json!({"type": "inertial", "length": length, "release": HOLD, "mass": mass, "gravity": job.target / mass})
            }
        };
        let name = format!("{}-{}-{}", self.original.name(), job.mode.name(), job.target);
        let rate = settle.rate() * self.samples_per_settle_sample(settle, record) as f64;
        let auto = self.base.solver().method == Method::Auto;
        self.base.edited(|v| {
            v["protocol"] = protocol;
            // The equilibrium SE length does not depend on the AE length on the frozen law:
            // start from the operating point's instead of solving for it again in every run.
            v["initial"] = json!({"l_se": self.l_se0});
            v["name"] = json!(name);
            v["duration"] = json!(HOLD + settle.max_duration);
            v["output"] = json!({"rate": rate});
            if auto {
                v["solver"]["method"] = json!(Method::Bdf.name());
            }
        })
    }
}

/// One run of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Job {
    /// Mode.
    pub mode: Mode,
    /// Clamp force in N (isotonic) or ramp velocity `dl_M/dt` in m/s (isovelocity).
    pub target: f64,
}

/// The outcome of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyPoint {
    /// The run.
    pub job: Job,
    /// Muscle force in N at the end of the run.
    pub f_m: f64,
    /// `dl_M/dt` in m/s at the end of the run (negative when shortening).
    pub v_m: f64,
    /// `kappa_eff = (dl_SE/dt) / (dl_M/dt)` at the end, where defined.
    pub kappa_eff: Option<f64>,
    /// Whether the criterion was met; only settled points enter fits.
    pub settled: bool,
    /// Time after the release or ramp start at which the run ended, in s.
    pub t: f64,
    /// Spread of the watched quantity over the last window relative to its scale.
    pub spread: f64,
    /// Why the run ended without settling (cap reached or the solver's error).
    pub note: Option<String>,
}

/// A sink that watches the run and, once it has settled, stops it (its verdict).
struct SettleSink {
    start: f64,
    settle: Settle,
    mode: Mode,
    floor: f64,
    /// Samples of the window whose value no later sample undercuts (front: the minimum).
    lows: VecDeque<(f64, f64)>,
    /// Samples of the window no later sample exceeds (front: the maximum).
    highs: VecDeque<(f64, f64)>,
    /// The criterion reads sample 0, `every`, `2·every`, ...
    every: u64,
    /// Index of the next sample.
    k: u64,
    settled: bool,
    last: Option<Sample>,
    spread: f64,
}

impl Sink for SettleSink {
    fn sample(&mut self, s: &Sample) -> std::io::Result<Flow> {
        if self.settled {
            return Ok(Flow::Stop);
        }
        let k = self.k;
        self.k += 1;
        if !k.is_multiple_of(self.every) {
            return Ok(Flow::Continue);
        }
        self.last = Some(*s);
        let t = s.state.t;
        if t < self.start {
            return Ok(Flow::Continue);
        }
        let x = if self.mode.measures_velocity() { s.state.v_m } else { s.state.f_m };
        // Sliding-window minimum and maximum over [t - window, t] (a sliver of slack for
        // rounding of the grid) with monotone queues: O(1) per sample on average, where a
        // scan of the window would cost its length per sample.
        while self.lows.back().is_some_and(|p| p.1 >= x) {
            self.lows.pop_back();
        }
        self.lows.push_back((t, x));
        while self.highs.back().is_some_and(|p| p.1 <= x) {
            self.highs.pop_back();
        }
        self.highs.push_back((t, x));
        let tol = 1e-9 * self.settle.window;
        let oldest = t - self.settle.window - tol;
        while self.lows.front().is_some_and(|p| p.0 < oldest) {
            self.lows.pop_front();
        }
        while self.highs.front().is_some_and(|p| p.0 < oldest) {
            self.highs.pop_front();
        }
        if t - self.start + tol < self.settle.window {
            return Ok(Flow::Continue);
        }
        let (lo, hi) = (self.lows.front().map_or(x, |p| p.1), self.highs.front().map_or(x, |p| p.1));
        let scale = x.abs().max(self.floor);
        self.spread = (hi - lo) / scale;
        if hi - lo <= self.settle.rtol * scale {
            self.settled = true;
            return Ok(Flow::Stop);
        }
        Ok(Flow::Continue)
    }
}

/// Runs one job of a sweep to its steady state (or its cap).
pub fn run_job(
    setup: &Setup,
    job: &Job,
    settle: &Settle,
    user_cancel: Option<Arc<AtomicBool>>,
) -> Result<SteadyPoint, HillError> {
    run_job_with(setup, job, settle, user_cancel, &mut integrate::NullSink, false)
}

/// As [`run_job`], also streaming every sample to `extra` (e.g. a recorder); with
/// `record`, at the scenario's output rate (see [`Setup::samples_per_settle_sample`]).
pub fn run_job_with(
    setup: &Setup,
    job: &Job,
    settle: &Settle,
    user_cancel: Option<Arc<AtomicBool>>,
    extra: &mut dyn Sink,
    record: bool,
) -> Result<SteadyPoint, HillError> {
    let problem = match setup.scenario(job, settle, record).map_err(|e| e.to_string()).and_then(|s| {
        // Both kinds of refusal end the same way: a point that records why.
        Problem::new(&s).map_err(|e| e.to_string())
    }) {
        Ok(p) => p,
        Err(e) => {
            return Ok(SteadyPoint {
                job: *job,
                f_m: f64::NAN,
                v_m: f64::NAN,
                kappa_eff: None,
                settled: false,
                t: 0.0,
                spread: f64::NAN,
                note: Some(format!("setup failed: {e}")),
            })
        }
    };
    let floor = if job.mode.measures_velocity() { 1e-3 * setup.v_max() } else { 1e-3 * setup.f_m0 };
    let mut sink = SettleSink {
        start: HOLD,
        settle: *settle,
        mode: job.mode,
        floor,
        lows: VecDeque::new(),
        highs: VecDeque::new(),
        every: setup.samples_per_settle_sample(settle, record),
        k: 0,
        settled: false,
        last: None,
        spread: f64::NAN,
    };
    // Settling is the settle sink's verdict (RunError::Stopped); Ctrl-C is the run
    // control's (RunError::Interrupted).
    let report = {
        let mut tee = Tee::new().with(&mut sink).with(extra);
        integrate::run(&problem, &mut tee, &Control { cancel: user_cancel })
    };
    if !sink.settled && matches!(report.outcome, Err(RunError::Interrupted { .. })) {
        return Err(HillError::Interrupted);
    }
    let last = sink.last.or(report.last);
    let (f_m, v_m, kappa_eff, t) = match last {
        Some(l) => (l.state.f_m, l.state.v_m, l.kappa_eff, l.state.t - HOLD),
        None => (f64::NAN, f64::NAN, None, 0.0),
    };
    let note = match (&report.outcome, sink.settled) {
        (_, true) => None,
        (Ok(()), false) => Some(format!(
            "not settled within settle.max_duration = {} s (spread {:.3e} > rtol {:.1e})",
            settle.max_duration, sink.spread, settle.rtol
        )),
        (Err(RunError::Interrupted { .. } | RunError::Stopped { .. }), false) => Some("interrupted".into()),
        (Err(e), false) => Some(format!("run failed: {e}")),
    };
    Ok(SteadyPoint { job: *job, f_m, v_m, kappa_eff, settled: sink.settled, t, spread: sink.spread, note })
}

/// One recorded output sample of a sweep run (what the sweep MCAP stores).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trace {
    /// Time in s (from the run's start).
    pub t: f64,
    /// Muscle length in m.
    pub l_m: f64,
    /// SE length in m.
    pub l_se: f64,
    /// AE length in m.
    pub l_ae: f64,
    /// `dl_M/dt` in m/s.
    pub v_m: f64,
    /// `dl_SE/dt` in m/s.
    pub v_se: f64,
    /// Muscle force in N.
    pub f_m: f64,
    /// AE force in N.
    pub f_ae: f64,
    /// `kappa_eff` where defined.
    pub kappa_eff: Option<f64>,
}

/// Keeps a compact copy of every sample.
#[derive(Debug, Default)]
struct TraceSink(Vec<Trace>);

impl Sink for TraceSink {
    fn sample(&mut self, s: &Sample) -> std::io::Result<Flow> {
        let m = &s.state;
        self.0.push(Trace {
            t: m.t,
            l_m: m.l_m,
            l_se: m.l_se,
            l_ae: m.l_ae,
            v_m: m.v_m,
            v_se: m.v_se,
            f_m: m.f_m,
            f_ae: m.f_ae,
            kappa_eff: s.kappa_eff,
        });
        Ok(Flow::Continue)
    }
}

/// Runs every job on `threads` worker threads. Results come back in job order, and each
/// run is independent of the others, so the numbers do not depend on the thread count.
/// `progress` is called once per finished run (from the worker threads). With `record`,
/// every run's samples are kept too (in job order; empty vectors otherwise).
pub fn run_all(
    setup: &Setup,
    jobs: &[Job],
    settle: &Settle,
    threads: usize,
    cancel: Option<Arc<AtomicBool>>,
    progress: &(dyn Fn() + Sync),
    record: bool,
) -> Result<(Vec<SteadyPoint>, Vec<Vec<Trace>>), HillError> {
    settle.check()?;
    let next = AtomicUsize::new(0);
    type Slot = Option<(Result<SteadyPoint, HillError>, Vec<Trace>)>;
    let results: Mutex<Vec<Slot>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    let threads = threads.clamp(1, jobs.len().max(1));
    let work = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        if i >= jobs.len() {
            break;
        }
        let mut traces = TraceSink::default();
        let r = if record {
            run_job_with(setup, &jobs[i], settle, cancel.clone(), &mut traces, true)
        } else {
            run_job(setup, &jobs[i], settle, cancel.clone())
        };
        results.lock().expect("no worker panics while holding the lock")[i] = Some((r, traces.0));
        progress();
    };
    // The calling thread is one of the workers (a sweep of 20 runs takes about 2 ms of
    // CPU, so a thread start of about 30 µs is worth saving).
    std::thread::scope(|scope| {
        for _ in 1..threads {
            scope.spawn(work);
        }
        work();
    });
    let mut points = Vec::with_capacity(jobs.len());
    let mut traces = Vec::with_capacity(jobs.len());
    for slot in results.into_inner().expect("workers joined") {
        let (r, t) = slot.expect("every job ran");
        points.push(r?);
        traces.push(t);
    }
    Ok((points, traces))
}

/// The number of worker threads to use by default: the machine's parallelism.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_settle_values_come_back_as_values_with_todays_message() {
        let s = Settle { window: 0.0, rtol: 2.0, max_duration: f64::INFINITY };
        let Err(HillError::Settings(bad)) = s.check() else { panic!("three bad settings must be refused") };
        let fields: Vec<(&str, f64)> = bad.iter().map(|b| (b.field, b.value)).collect();
        assert_eq!(fields, [("settle.window", 0.0), ("settle.rtol", 2.0), ("settle.max_duration", f64::INFINITY)]);
        assert_eq!(bad[1].rule, "must be in (0, 1)");
        assert_eq!(
            HillError::Settings(bad).to_string(),
            format!(
                "settle.window = 0: must be a finite number >= {MIN_WINDOW} s; settle.rtol = 2: must be in (0, 1); settle.max_duration = inf: must be finite and > settle.window (0)"
            )
        );
        assert!(Settle::default().check().is_ok());
    }

    #[test]
    fn no_hill_curve_carries_its_values() {
        let e = HillError::NoHillCurve { f_l: 0.0, l_ae: 0.0123456789, length: 0.02 };
        assert_eq!(
            e.to_string(),
            "muscle.force_length: f_L = 0 at the operating point l_AE = 0.012346 m (initial length 0.02 m, q = 1): must be > 0 for a Hill curve; choose a protocol length on the force-length curve"
        );
    }
}

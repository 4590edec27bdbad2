//! # sedof-hill
//!
//! Do the time-domain model's steady states lie on Hill's hyperbola
//! `(F_M + A) · dl_M/dt = -B · (F_M,0 - F_M)` (Eq. 10), and where do they differ from the
//! paper's ansatz? This crate answers it for a scenario's muscle:
//!
//! * [`sweep`]: force-clamp releases and isovelocity ramps, each run until a stated
//!   steady-state criterion holds, in parallel and deterministically;
//! * [`fit`]: `(A, B, F_M,0)` of Eq. (10) fitted to the settled points with the bounded
//!   Levenberg-Marquardt solver of `sedof-lm`, with residual RMS and standard errors;
//! * [`Analysis`]: the fit beside (1) the closed form the model implies — Eqs. (13)-(14)
//!   at `kappa = 0` for the equilibrium closure (Eq. C.1; its steady states have
//!   `dl_SE/dt = 0`) and at the configured `kappa` for the gearing closure — and (2) the
//!   paper's Eqs. (13)-(14) at a chosen kappa, with relative differences;
//! * [`kappa`]: `kappa_eff` during a ramp on a sloped force-length law beside Eq. (A.2).
//!
//! ```no_run
//! use sedof_core::scenario::Scenario;
//! use sedof_hill::{Analysis, Options};
//! let text = std::fs::read_to_string("scenarios/isotonic-clamp.json").unwrap();
//! let scenario = Scenario::from_json(&text).unwrap();
//! let a = Analysis::run(&scenario, &Options::default(), None, &|| {}).unwrap();
//! println!("A = {} N (predicted {} N)", a.fit.as_ref().unwrap().a, a.predicted_a());
//! ```

#![warn(missing_docs)]

pub mod closed_forms;
pub mod fit;
pub mod kappa;
pub mod lengthening;
pub mod record;
pub mod report;
pub mod sweep;

use fit::{FitError, HillFit};
use kappa::KappaProbe;
use sedof_core::analytic::HillParams;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use sweep::{BadSetting, HillError, Mode, Selection, Settle, Setup, SteadyPoint, Trace};

/// What to sweep and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Which sweeps.
    pub selection: Selection,
    /// Runs per sweep (>= 4).
    pub points: usize,
    /// Steady-state criterion.
    pub settle: Settle,
    /// Paper comparison kappa (`None`: the default, see [`Analysis::run`]).
    pub paper_kappa: Option<f64>,
    /// Worker threads (results do not depend on it).
    pub threads: usize,
    /// Keep every run's samples (for the sweep MCAP).
    pub record: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            selection: Selection::Both,
            points: 12,
            settle: Settle::default(),
            paper_kappa: None,
            threads: sweep::default_threads(),
            record: false,
        }
    }
}

/// A full analysis of one scenario's muscle.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The sweep muscle.
    pub setup: Setup,
    /// Settle criterion used.
    pub settle: Settle,
    /// Every run's outcome, in job order (isotonic first, loads increasing).
    pub points: Vec<SteadyPoint>,
    /// Fit to all settled points.
    pub fit: Result<HillFit, FitError>,
    /// Fits to each mode alone (for the bidirectionality check), where both were run.
    pub by_mode: Option<(Result<HillFit, FitError>, Result<HillFit, FitError>)>,
    /// Paper Eqs. (13)-(14) at this kappa (`None`: not compared).
    pub paper_kappa: Option<f64>,
    /// `kappa_eff` on the unmodified sloped law, when it has a slope.
    pub kappa: Option<KappaProbe>,
    /// Every run's samples, in job order (empty unless [`Options::record`]).
    pub traces: Vec<Vec<Trace>>,
}

impl Analysis {
    /// Sweeps, fits and compares. `opts.paper_kappa = None` picks the default: the
    /// closure's kappa under gearing, no paper comparison under the equilibrium closure.
    pub fn run(
        scenario: &sedof_core::scenario::Scenario,
        opts: &Options,
        cancel: Option<Arc<AtomicBool>>,
        progress: &(dyn Fn() + Sync),
    ) -> Result<Self, HillError> {
        let n = opts.points;
        if n < 4 {
            return Err(HillError::Settings(vec![BadSetting::new(
                "points",
                n as f64,
                "must be >= 4 (three parameters are fitted)",
            )]));
        }
        if let Some(k) = opts.paper_kappa {
            if !(0.0..1.0).contains(&k) {
                return Err(HillError::Settings(vec![BadSetting::new("paper kappa", k, "must be in [0, 1)")]));
            }
        }
        let settle = &opts.settle;
        settle.check()?;
        let setup = Setup::new(scenario)?;
        let jobs = setup.jobs(opts.selection, n);
        let (points, traces) = sweep::run_all(&setup, &jobs, settle, opts.threads, cancel, progress, opts.record)?;
        let scale = (&setup.predicted, setup.f_m0);
        let fit = fit::fit(&points, scale);
        let by_mode = (opts.selection == Selection::Both).then(|| {
            let of = |m: Mode| points.iter().filter(|p| p.job.mode == m).cloned().collect::<Vec<_>>();
            (fit::fit(&of(Mode::Isotonic), scale), fit::fit(&of(Mode::Isovelocity), scale))
        });
        let paper_kappa = opts.paper_kappa.or(match scenario.muscle().closure {
            sedof_core::model::Closure::Gearing { kappa } => Some(kappa),
            sedof_core::model::Closure::Equilibrium => None,
        });
        let kappa = kappa::kappa_probe(&setup)?;
        Ok(Analysis { setup, settle: *settle, points, fit, by_mode, paper_kappa, kappa, traces })
    }

    /// Predicted `A` in N (closed form of the model).
    pub fn predicted_a(&self) -> f64 {
        self.setup.predicted.a(self.setup.f_m0)
    }

    /// Predicted `B` in m/s.
    pub fn predicted_b(&self) -> f64 {
        self.setup.predicted.b()
    }

    /// The paper's closed form at the paper kappa.
    pub fn paper(&self) -> Option<HillParams> {
        self.paper_kappa.map(|kappa| HillParams { kappa, ..self.setup.predicted })
    }

    /// Rows of the comparison table: name, unit, fitted, its standard error, predicted,
    /// paper value.
    pub fn rows(&self) -> Vec<Row> {
        let Ok(fit) = &self.fit else {
            return Vec::new();
        };
        let f0 = self.setup.f_m0;
        let pred = self.setup.predicted;
        let paper = self.paper();
        let mut rows = vec![
            Row {
                name: "A",
                unit: "N",
                fitted: fit.a,
                sigma: fit.sigma[0],
                predicted: pred.a(f0),
                paper: paper.map(|p| p.a(f0)),
            },
            Row {
                name: "B",
                unit: "m/s",
                fitted: fit.b,
                sigma: fit.sigma[1],
                predicted: pred.b(),
                paper: paper.map(|p| p.b()),
            },
            Row {
                name: "F_M,0",
                unit: "N",
                fitted: fit.f_m0,
                sigma: fit.sigma[2],
                predicted: f0,
                paper: paper.map(|_| f0),
            },
        ];
        rows.push(Row {
            name: "A_rel",
            unit: "1",
            fitted: fit.a_rel(),
            sigma: None,
            predicted: pred.a_rel(f0),
            paper: paper.map(|p| p.a_rel(f0)),
        });
        rows.push(Row {
            name: "l_M,max",
            unit: "m/s",
            fitted: fit.v_max(),
            sigma: None,
            predicted: pred.v_max(f0),
            paper: paper.map(|p| p.v_max(f0)),
        });
        rows
    }

    /// Points that did not settle.
    pub fn unsettled(&self) -> impl Iterator<Item = &SteadyPoint> {
        self.points.iter().filter(|p| !p.settled)
    }
}

/// One row of the comparison table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Parameter.
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Fitted value.
    pub fitted: f64,
    /// Standard error of the fitted value.
    pub sigma: Option<f64>,
    /// The model's closed form.
    pub predicted: f64,
    /// The paper's Eqs. (13)-(14) at the paper kappa.
    pub paper: Option<f64>,
}

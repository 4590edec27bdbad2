//! Groups `energy` and `integrators`, over the shipped scenarios.
//!
//! * `energy`: `W_M = W_AE + Q_PDE + Q_SDE + ΔE_SE + Q_events` (Section 3.2) at every
//!   sample; the largest residual relative to the largest balance term must stay below
//!   `10 · rtol` of the scenario's solver (the terms are quadrature states integrated at
//!   that tolerance; the factor covers their accumulation over a run: the shipped
//!   scenarios reach 3e-8 at rtol 1e-8). Given Eq. (C.1) the
//!   balance is an identity of the model, so this checks only the quadrature of
//!   `F_SE · dl_SE/dt` against the SE's energy function (and event bookkeeping); under
//!   gearing (`W_SE` is a quadrature) and under a force clamp (no SE motion) it is zero by
//!   construction.
//! * `integrators`: every method runs the scenario at its tolerances; on the common output
//!   grid the largest difference over all samples of `l_M`, `l_SE` from the scenario's own
//!   method, in units of `rtol · max|l| + atol`, must stay below [`GLOBAL_MARGIN`]: local
//!   error control bounds each step, and the global error of a stable, contracting problem
//!   stays within a modest multiple of it (the shipped scenarios reach 7).

use crate::{Check, Fault, Tolerance};
use sedof_core::integrate::{self, Control, Report, Sink};
use sedof_core::problem::{Problem, Sample};
use sedof_core::scenario::{Method, Scenario};

/// Energy residual tolerance in units of the solver's rtol.
pub const ENERGY_MARGIN: f64 = 10.0;
/// Largest admitted trajectory difference in units of `rtol · |l| + atol`.
pub const GLOBAL_MARGIN: f64 = 100.0;

const ENERGY_TESTS: &str =
    "quadrature of F_SE dl_SE against the SE energy law and event bookkeeping; blind to C.1 and Eq. 4 (an identity of the model), zero by construction under gearing and clamps";
const INTEGRATOR_TESTS: &str =
    "every method follows the same trajectory on the output grid (transients included), within the tolerance-scaled global error";

/// Keeps `(l_M, l_SE)` of every sample.
#[derive(Default)]
struct Trajectory(Vec<[f64; 2]>);

impl Sink for Trajectory {
    fn sample(&mut self, s: &Sample) -> std::io::Result<sedof_core::integrate::Flow> {
        self.0.push([s.state.l_m, s.state.l_se]);
        Ok(sedof_core::integrate::Flow::Continue)
    }
}

fn run(s: &Scenario) -> Result<(Report, Trajectory), String> {
    let p = Problem::new(s).map_err(|e| e.to_string())?;
    let mut t = Trajectory::default();
    let r = integrate::run(&p, &mut t, &Control::default());
    match &r.outcome {
        Ok(()) => Ok((r, t)),
        Err(e) => Err(e.to_string()),
    }
}

/// Appends the rows for every shipped scenario.
pub fn checks(out: &mut Vec<Check>, scenarios: &[(String, Result<Scenario, String>)], fault: Option<Fault>) {
    for (name, loaded) in scenarios {
        // A fault is a code edit of the muscle, checked like any other edit.
        let faulty = loaded.clone().and_then(|s| match fault {
            Some(f) => s.with_muscle(move |m| f.apply(m)).map_err(|e| e.to_string()),
            None => Ok(s),
        });
        let scenario = match faulty {
            Ok(s) => s,
            Err(_) => {
                out.push(Check {
                    group: "energy",
                    name: format!("{name}: loads"),
                    tests: "the shipped file is a valid scenario",
                    expected: 1.0,
                    obtained: 0.0,
                    tolerance: Tolerance::Absolute(0.0),
                });
                continue;
            }
        };
        let rtol = scenario.solver().rtol;
        let base = run(&scenario);
        out.push(Check {
            group: "energy",
            name: format!("{name}: relative energy-balance residual (rtol {rtol:e})"),
            tests: ENERGY_TESTS,
            expected: 0.0,
            obtained: base.as_ref().map_or(f64::NAN, |(r, _)| r.relative_residual()),
            tolerance: Tolerance::AtMost(ENERGY_MARGIN * rtol),
        });
        let Ok((_, reference)) = base else { continue };
        let atol = scenario.solver().atol;
        let scale = reference.0.iter().flat_map(|x| x.iter()).fold(0.0, |a: f64, b| a.max(b.abs()));
        let unit = rtol * scale + atol;
        let mut worst: f64 = 0.0;
        let mut failed = Vec::new();
        for method in Method::ALL {
            if method == scenario.solver().method {
                continue;
            }
            let edited = scenario.with("solver.method", method.name()).map_err(|e| e.to_string());
            match edited.and_then(|s| run(&s)) {
                Ok((_, t)) if t.0.len() == reference.0.len() => {
                    for (a, b) in t.0.iter().zip(&reference.0) {
                        worst = worst.max((a[0] - b[0]).abs()).max((a[1] - b[1]).abs());
                    }
                }
                _ => failed.push(method.name()),
            }
        }
        let label = if failed.is_empty() { String::new() } else { format!(" (failed: {})", failed.join(", ")) };
        out.push(Check {
            group: "integrators",
            name: format!(
                "{name}: largest Δl_M, Δl_SE over all {} samples vs {}, in units of rtol·max l + atol = {unit:.1e} m{label}",
                reference.0.len(),
                scenario.solver().method
            ),
            tests: INTEGRATOR_TESTS,
            expected: 0.0,
            obtained: if failed.is_empty() { worst / unit } else { f64::NAN },
            tolerance: Tolerance::AtMost(GLOBAL_MARGIN),
        });
    }
}

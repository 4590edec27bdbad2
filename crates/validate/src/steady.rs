//! Groups `steady`, `bidirectional` and `eq11`: steady states of muscles built in code,
//! reached dynamically, against the paper's relations written out in [`crate::paper_eqs`].
//!
//! Muscles: the median piglet muscle (`F_AE,max = 30 N`, linear SE 30 kN/m) under the
//! equilibrium closure (Eq. C.1) at `R_PDE = 0.01` and `0.2`, and under the gearing
//! closure at `kappa = 0.2` (`D_PDE,max = 1000 N·s/m`), `0.09` and `0.29`
//! (`D_PDE,max = 198 / kappa`, Fig. 3), all gearing muscles at `R_PDE = 0.01`. They do not
//! depend on the shipped scenario files.
//!
//! Runs, per muscle (`sedof_hill::sweep`):
//! * 8 quick releases against a hanging mass with `m g = F_i`, `F_i = F_M,0 (i + ½) / 8`
//!   (mode `inertial`): the velocity is measured after the mass, the SE and the PDE have
//!   rung down. A force clamp is not used: under Eq. (C.1) its steady state is algebraic
//!   (`l_SE` fixed by the clamp force) and is reached in the first step.
//! * 8 isovelocity ramps at the Eq. (11) velocities of the same loads (the force is
//!   measured after the SE has loaded or unloaded through the PDE).
//!
//! Tolerances come from the settle criterion: a point that settled with spread
//! `rtol_settle` over a window `W` is within `rtol_settle / (1 - exp(-W / tau))` of its
//! steady value for an exponential approach with time constant `tau`; the slowest mode is
//! the mass release's, `tau = 2 D_PDE,max / k_SE`. The solver's own rtol (1e-8) is far
//! below that. Velocities compared point by point (`eq11`) get 10 times that bound; fitted
//! `A`, `B`, `F_M,0` 25 times (the fit spreads point errors into the parameters; `A` is
//! small at `A_rel = 0.01`).

use crate::paper_eqs::PaperMuscle;
use crate::{Check, Fault, Tolerance};
use sedof_core::scenario::Scenario;
use sedof_hill::fit::{self, HillFit};
use sedof_hill::sweep::{self, Mode, Selection, Settle};
use sedof_hill::Analysis;

/// Points per mode.
pub const POINTS: usize = 8;
/// `k_SE` of the linear SE of the validation muscles in N/m.
const K_SE: f64 = 30000.0;
/// Margin on the settle bound for point-by-point velocities.
pub const POINT_MARGIN: f64 = 10.0;
/// Margin on the settle bound for fitted parameters.
pub const FIT_MARGIN: f64 = 25.0;

/// One validation muscle.
struct Case {
    label: String,
    paper: PaperMuscle,
    gearing: bool,
}

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    for r in [0.01, 0.2] {
        v.push(Case {
            label: format!("equilibrium R_PDE {r}"),
            paper: PaperMuscle { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: r, kappa: 0.0 },
            gearing: false,
        });
    }
    for (kappa, d) in [(0.2, 1000.0), (0.09, 198.0 / 0.09), (0.29, 198.0 / 0.29)] {
        v.push(Case {
            label: format!("gearing kappa {kappa}"),
            paper: PaperMuscle { f_ae_max: 30.0, d_pde_max: d, r_pde: 0.01, kappa },
            gearing: true,
        });
    }
    v
}

fn scenario(c: &Case) -> Scenario {
    let p = &c.paper;
    let closure =
        if c.gearing { format!(r#", "closure": {{"type": "gearing", "kappa": {}}}"#, p.kappa) } else { String::new() };
    let text = format!(
        r#"{{"name": "validation", "duration": 0.1,
        "muscle": {{"f_ae_max": {}, "d_pde_max": {}, "r_pde": {},
                   "serial": {{"law": "linear", "slack_length": 0.01, "stiffness": {K_SE}}}{closure}}},
        "activation": 1.0, "protocol": {{"type": "isometric", "length": 0.06}}}}"#,
        p.f_ae_max, p.d_pde_max, p.r_pde
    );
    Scenario::from_json(&text).expect("the built-in validation muscle is valid")
}

/// The settle bound `rtol / (1 - exp(-W / tau))` for the slowest mode of a muscle.
pub fn settle_bound(settle: &Settle, d_pde_max: f64) -> f64 {
    let tau = 2.0 * d_pde_max / K_SE;
    settle.rtol / (1.0 - (-settle.window / tau).exp())
}

fn params(f: &Result<HillFit, fit::FitError>) -> [f64; 3] {
    f.as_ref().map_or([f64::NAN; 3], |f| [f.a, f.b, f.f_m0])
}

/// Runs the sweeps and appends the rows; returns the analyses for plots.
pub fn checks(out: &mut Vec<Check>, fault: Option<Fault>, threads: usize) -> Result<Vec<(String, Analysis)>, String> {
    let settle = Settle::default();
    let mut analyses = Vec::new();
    for case in cases() {
        let label = &case.label;
        let mut s = scenario(&case);
        if let Some(f) = fault {
            s = s.with_muscle(move |m| f.apply(m)).map_err(|e| format!("steady-state sweep {label}: {e}"))?;
        }
        let setup = sweep::Setup::new(&s).map_err(|e| format!("steady-state sweep {label}: {e}"))?;
        let mut jobs = setup.inertial_jobs(POINTS);
        jobs.extend(setup.jobs(Selection::Isovelocity, POINTS));
        if case.gearing {
            jobs.extend(setup.jobs(Selection::Isotonic, POINTS));
        }
        let (points, _) = sweep::run_all(&setup, &jobs, &settle, threads, None, &|| {}, false)
            .map_err(|e| format!("steady-state sweep {label}: {e}"))?;
        let scale = (&setup.predicted, setup.f_m0);
        let of = |m: Mode| points.iter().filter(|p| p.job.mode == m).cloned().collect::<Vec<_>>();
        let all = fit::fit(&points, scale);
        // Force-driven side: the mass releases under C.1; under gearing the force clamps,
        // the only runs in which the model evaluates Eq. (11) itself (ramps and masses go
        // through Eq. 9 solved for the force).
        let force_driven = if case.gearing { Mode::Isotonic } else { Mode::Inertial };
        let releases = fit::fit(&of(force_driven), scale);
        let ramps = fit::fit(&of(Mode::Isovelocity), scale);

        let p = &case.paper;
        let f_m0 = p.f_ae_max; // plateau law, q = 1
        let bound = settle_bound(&settle, p.d_pde_max);
        let fit_tol = FIT_MARGIN * bound;
        let settled = points.iter().filter(|p| p.settled).count();
        out.push(Check {
            group: "steady",
            name: format!(
                "{label}: runs settled ({POINTS} mass releases, {POINTS} ramps{})",
                if case.gearing { format!(", {POINTS} clamps") } else { String::new() }
            ),
            tests: "every run reaches the settle criterion within its cap (unsettled runs are left out of fits)",
            expected: points.len() as f64,
            obtained: settled as f64,
            tolerance: Tolerance::Absolute(0.0),
        });
        let closure_text = if case.gearing {
            "the gearing closure's force law (Eqs. 6-9, Eq. 4) as the model runs it, plus the fitter, against Eqs. 13-14 written out; F_M is algebraic in dl_M/dt at every instant, so not settling"
        } else {
            "C.1 dynamics and Eq. 4 in the time domain (steady states reached dynamically), plus the fitter, against Eqs. 13-14 (kappa 0) written out"
        };
        let (bidir_name, bidir_text) = if case.gearing {
            (
                "force clamps (Eq. 11 in the model) vs the ramps (Eq. 9)",
                "the model's Eq. 11 (clamps) and Eq. 9 (ramps, masses) are one relation",
            )
        } else {
            (
                "mass releases vs the ramps",
                "force-driven and velocity-driven steady states lie on one hyperbola (both reached dynamically)",
            )
        };
        let expected = [p.hill_a(f_m0), p.hill_b(), f_m0];
        let names = ["A (N) vs Eq. 13", "B (m/s) vs Eq. 14", "F_M,0 (N) vs F_AE,max f_L"];
        for (k, name) in names.iter().enumerate() {
            out.push(Check {
                group: "steady",
                name: format!("{label}: fitted {name}"),
                tests: closure_text,
                expected: expected[k],
                obtained: params(&all)[k],
                tolerance: Tolerance::Relative(fit_tol),
            });
        }
        for (k, name) in ["A", "B", "F_M,0"].iter().enumerate() {
            out.push(Check {
                group: "bidirectional",
                name: format!("{label}: {name} of the {bidir_name}"),
                tests: bidir_text,
                expected: params(&ramps)[k],
                obtained: params(&releases)[k],
                tolerance: Tolerance::Relative(fit_tol),
            });
        }
        let v_floor = 1e-3 * p.hill_b() / p.hill_a(f_m0) * f_m0;
        let worst = points
            .iter()
            .filter(|q| q.job.mode == Mode::Inertial)
            .map(|q| {
                let v = p.steady_velocity(q.job.target, f_m0);
                if q.settled {
                    (q.v_m - v).abs() / v.abs().max(v_floor)
                } else {
                    f64::NAN
                }
            })
            .fold(0.0, |a: f64, b| if b.is_nan() || a.is_nan() { f64::NAN } else { a.max(b) });
        out.push(Check {
            group: "eq11",
            name: format!("{label}: steady dl_M/dt of {POINTS} mass releases (F = 1.875 .. 28.125 N) vs Eq. 11, largest rel. deviation"),
            tests: "a sign or factor slip in C.1 / Eq. 6-9 or Eq. 4 (velocities point by point, no fit)",
            expected: 0.0,
            obtained: worst,
            tolerance: Tolerance::AtMost(POINT_MARGIN * bound),
        });
        let analysis = Analysis {
            settle,
            fit: all,
            by_mode: Some((releases, ramps)),
            paper_kappa: Some(p.kappa),
            kappa: None,
            traces: Vec::new(),
            points,
            setup,
        };
        analyses.push((label.clone(), analysis));
    }
    Ok(analyses)
}

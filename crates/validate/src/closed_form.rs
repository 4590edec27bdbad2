//! Groups `pee` and `eccentric` (issue 35): the parallel elastic element and the bounded
//! eccentric branch against their closed forms, computed from the *nominal* laws. The
//! energy balance and the integrator agreement cannot see a law that is consistently
//! wrong (force, stiffness and energy off together); these rows can.
//!
//! * `pee`: for each PEE law (linear, power in its own constants and in Haeufle et
//!   al.'s 2014 parameters, Thelen's exponential, a cubic table) a passive (`q = 0`)
//!   median piglet muscle is stretched from 60 mm to [`PEE_LENGTHS`] and held there
//!   until the PDE has relaxed (`0.25 s`, about 40 time constants `d_PDE(0) / (k_SE + k_PEE)`,
//!   6.7 ms at most). The final `F_M` must equal the passive equilibrium
//!   `F_PEE(l_M - l_SE) = F_SE(l_SE)`, solved by bisection from the laws themselves. The
//!   runs use rtol 1e-10 (`PEE_SOLVER`); the tolerance [`PEE_TOL`] is far above that
//!   solver's error and far below a 1 % change of either law.
//! * `eccentric`: the median piglet muscle with the branch at van Soest & Bobbert's
//!   values (`F_e = 1.5`, `S_e = 2`) and at Katz's (`1.8`, `6`): steady isovelocity
//!   lengthening ramps (`sedof_hill::sweep`, as `sedof hill --lengthening`) at
//!   [`ECC_POINTS`] speeds from 0.02 to 4 `l_M,max`, against `G(v)` of
//!   `EccentricDamping::steady_force`; tolerance: the settle bound of [`crate::steady`]
//!   times its point margin.

use crate::steady::{settle_bound, POINT_MARGIN};
use crate::{Check, Fault, Tolerance};
use sedof_core::integrate::{self, Control, Flow, Sink};
use sedof_core::laws::{EccentricDamping, ParallelElastic, SerialElastic};
use sedof_core::problem::{Problem, Sample};
use sedof_core::scenario::Scenario;
use sedof_hill::lengthening;
use sedof_hill::sweep::{self, Job, Mode, Settle};

/// Muscle lengths in m at which each PEE law's passive equilibrium is checked.
pub const PEE_LENGTHS: [f64; 3] = [0.062, 0.064, 0.066];
/// Relative tolerance of a passive equilibrium force.
pub const PEE_TOL: f64 = 1e-6;
/// Solver tolerances of the `pee` runs: the final `l_SE` is accurate to about
/// `rtol · l_SE`, so `F_M` to `rtol · k_SE · l_SE / F_M` (3e-7 at the default rtol 1e-8
/// and a 10 N equilibrium, too close to [`PEE_TOL`]; 3e-9 at 1e-10).
const PEE_SOLVER: &str = r#"{"rtol": 1e-10, "atol": 1e-14}"#;
/// Lengthening speeds per eccentric muscle.
pub const ECC_POINTS: usize = 4;

const PEE_TESTS: &str = "the PEE law and C.1 with a PEE in the time domain (F_SE = F_AE + F_PDE + F_PEE at rest), against the equilibrium of the nominal laws; a PEE force off by 1 % fails";
const ECC_TESTS: &str = "the eccentric damping law in the time domain (steady lengthening ramps reached dynamically), against the closed-form curve G(v) of the nominal branch; a plateau off by 1 % fails";

/// The PEE laws of the `pee` group, as scenario JSON.
fn pee_laws() -> [(&'static str, &'static str); 5] {
    [
        ("linear", r#"{"law": "linear", "slack_length": 0.05, "stiffness": 2000}"#),
        (
            "power (passive-stretch-pee)",
            r#"{"law": "power", "slack_length": 0.05, "stiffness": 1.5e7, "exponent": 2.5}"#,
        ),
        (
            "power (Haeufle et al. 2014)",
            r#"{"law": "power", "rest_length_rel": 0.9, "exponent": 2.5, "force_rel": 2.0, "stretch_rel": 1.35, "l_opt": 0.05}"#,
        ),
        (
            "exponential (Thelen 2003)",
            r#"{"law": "exponential", "slack_length": 0.04, "force_at_strain": 30, "strain": 0.6, "shape": 5}"#,
        ),
        (
            "table (cubic)",
            r#"{"law": "table", "interpolation": "cubic", "points": [[0.05, 0], [0.052, 1], [0.055, 5], [0.06, 20]]}"#,
        ),
    ]
}

fn muscle_scenario(extra: &str, activation: &str, protocol: &str, duration: f64, solver: &str) -> Scenario {
    let text = format!(
        r#"{{"name": "validation", "duration": {duration}, "output": {{"rate": 100}}, "solver": {solver},
        "muscle": {{"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.2,
                   "serial": {{"law": "linear", "slack_length": 0.01, "stiffness": 30000}}{extra}}},
        "activation": {activation}, "protocol": {protocol}}}"#
    );
    Scenario::from_json(&text).expect("the built-in validation muscle is valid")
}

/// The last sample's `F_M`.
#[derive(Default)]
struct Last(f64);

impl Sink for Last {
    fn sample(&mut self, s: &Sample) -> std::io::Result<Flow> {
        self.0 = s.state.f_m;
        Ok(Flow::Continue)
    }
}

/// `F` at the passive equilibrium `F_PEE(l_m - l_se) = F_SE(l_se)` of the nominal laws,
/// by bisection on `l_se` (the difference grows with `l_se`).
fn passive_equilibrium(pee: &dyn ParallelElastic, se: &dyn SerialElastic, l_m: f64) -> f64 {
    let gap = |l_se: f64| se.force(l_se) - pee.force(l_m - l_se);
    let (mut lo, mut hi) = (se.slack_length(), l_m - pee.slack_length());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if gap(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    se.force(0.5 * (lo + hi))
}

/// Appends the `pee` and `eccentric` rows.
pub fn checks(out: &mut Vec<Check>, fault: Option<Fault>, threads: usize) -> Result<(), String> {
    for (label, law) in pee_laws() {
        let mut worst: f64 = 0.0;
        for l_m in PEE_LENGTHS {
            let protocol = format!(r#"{{"type": "length_table", "points": [[0, 0.06], [0.05, {l_m}], [0.3, {l_m}]]}}"#);
            let nominal = muscle_scenario(&format!(r#", "parallel": {law}"#), "0", &protocol, 0.3, PEE_SOLVER);
            let m = nominal.muscle();
            let expected = passive_equilibrium(m.parallel.as_ref().expect("a PEE"), &m.serial, l_m);
            let s = match fault {
                Some(f) => nominal.with_muscle(move |m| f.apply(m)).map_err(|e| format!("pee {label}: {e}"))?,
                None => nominal,
            };
            let p = Problem::new(&s).map_err(|e| format!("pee {label}: {e}"))?;
            let mut last = Last::default();
            let r = integrate::run(&p, &mut last, &Control::default());
            let dev = match r.outcome {
                Ok(()) => (last.0 - expected).abs() / expected,
                Err(_) => f64::NAN,
            };
            worst = if dev.is_nan() || worst.is_nan() { f64::NAN } else { worst.max(dev) };
        }
        out.push(Check {
            group: "pee",
            name: format!(
                "{label}: passive F_M after stretches to l_M = 62, 64, 66 mm vs the equilibrium F_PEE(l_AE) = F_SE(l_SE), largest rel. deviation"
            ),
            tests: PEE_TESTS,
            expected: 0.0,
            obtained: worst,
            tolerance: Tolerance::AtMost(PEE_TOL),
        });
    }
    let settle = Settle::default();
    for (label, force_ratio, slope_ratio) in
        [("van Soest & Bobbert (F_e 1.5, S_e 2)", 1.5, 2.0), ("Katz (F_e 1.8, S_e 6)", 1.8, 6.0)]
    {
        let extra = format!(r#", "eccentric": {{"force_ratio": {force_ratio}, "slope_ratio": {slope_ratio}}}"#);
        let nominal = muscle_scenario(&extra, "1", r#"{"type": "isometric", "length": 0.06}"#, 0.1, "{}");
        let e: EccentricDamping = nominal.muscle().eccentric.expect("the branch");
        let pde = nominal.muscle().pde;
        let s = match fault {
            Some(f) => nominal.with_muscle(move |m| f.apply(m)).map_err(|e| format!("eccentric {label}: {e}"))?,
            None => nominal,
        };
        let setup = sweep::Setup::new(&s).map_err(|e| format!("eccentric {label}: {e}"))?;
        let jobs: Vec<Job> = lengthening::velocities(&setup, true, ECC_POINTS)
            .into_iter()
            .map(|v| Job { mode: Mode::Isovelocity, target: v })
            .collect();
        let (points, _) = sweep::run_all(&setup, &jobs, &settle, threads, None, &|| {}, false)
            .map_err(|e| format!("eccentric {label}: {e}"))?;
        let f0 = pde.f_max; // plateau law, q = 1
        let worst = points
            .iter()
            .map(|p| {
                let g = e.steady_force(&pde, p.job.target, f0);
                if p.settled {
                    (p.f_m - g).abs() / g
                } else {
                    f64::NAN
                }
            })
            .fold(0.0, |a: f64, b| if b.is_nan() || a.is_nan() { f64::NAN } else { a.max(b) });
        let (lo, hi) = (jobs[0].target, jobs[ECC_POINTS - 1].target);
        out.push(Check {
            group: "eccentric",
            name: format!(
                "{label}: steady F_M of {ECC_POINTS} lengthening ramps ({lo:.3} .. {hi:.3} m/s) vs the closed-form G(v), largest rel. deviation"
            ),
            tests: ECC_TESTS,
            expected: 0.0,
            obtained: worst,
            tolerance: Tolerance::AtMost(POINT_MARGIN * settle_bound(&settle, pde.d_max)),
        });
    }
    Ok(())
}

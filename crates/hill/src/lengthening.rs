//! Steady isovelocity lengthening ramps (issue 22): the eccentric side of the
//! force-velocity curve, measured the way [`crate::sweep`] measures the concentric side
//! (same sweep muscle, same steady-state criterion), beside its closed form.
//!
//! * With `muscle.eccentric` the ramps span `0.02 … 4 · l_M,max` (geometric); the closed
//!   form is the eccentric hyperbola of `laws/eccentric.rs`. The plateau is the range of
//!   `F_M / F_M,0` over the settled ramps at or above `l_M,max / 2`.
//! * Without it the model is the paper's: the steady force `(F_M,0 + v D R) / (1 - v / B)`
//!   (Eq. 10 at `kappa = 0`, solved for `F_M`) grows without bound as `dl_M/dt -> B`
//!   (Eq. 14), so lengthening at or beyond `B` is not reachable. The ramps then span
//!   `(0, B)` only, and the report says so.
//!
//! The slope ratio at `v = 0` is measured from two more ramps at `±10⁻⁴ · l_M,max`:
//! `(F(+h) - F_M,0) / (F_M,0 - F(-h))`, beside its closed form (`S_e` with the branch,
//! 1 without).

use crate::sweep::{self, HillError, Job, Mode, Settle, Setup, SteadyPoint};
use sedof_core::laws::{EccentricDamping, ParallelDamper};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Relative speed `h / l_M,max` of the two ramps that measure the slope ratio at `v = 0`.
pub const SLOPE_PROBE: f64 = 1e-4;

/// A lengthening sweep and what it shows.
#[derive(Debug, Clone)]
pub struct Lengthening {
    /// The eccentric branch of the muscle (`None`: the paper's model).
    pub eccentric: Option<EccentricDamping>,
    /// `F_M,0` of the sweep muscle in N.
    pub f_m0: f64,
    /// `l_M,max` (Eq. 15) in m/s.
    pub v_max: f64,
    /// `B` (Eq. 14 at `kappa = 0`) in m/s.
    pub b: f64,
    /// The parallel damper of Eq. (4).
    pub pde: ParallelDamper,
    /// The lengthening ramps, velocities increasing, with their closed-form force.
    pub points: Vec<(SteadyPoint, f64)>,
    /// Range of `F_M / F_M,0` over the settled ramps at or above `l_M,max / 2`.
    pub plateau: Option<(f64, f64)>,
    /// Measured slope ratio at `v = 0` (`None` when a probe ramp did not settle).
    pub slope_ratio: Option<f64>,
    /// Its closed form: `S_e`, or 1 without the branch.
    pub slope_ratio_predicted: f64,
}

impl Lengthening {
    /// The sentence `sedof hill --lengthening` prints about reachability.
    pub fn reach(&self) -> String {
        match self.eccentric {
            Some(e) => format!(
                "muscle.eccentric: force ratio {}, slope ratio {} ({}); the force stays below {} F_M,0 at every speed until the damping floor ({} N*s/m) takes over at {:.4} m/s",
                e.force_ratio,
                e.slope_ratio,
                e.source(),
                e.force_ratio,
                e.floor,
                self.floor_speed().unwrap_or(0.0)
            ),
            None => format!(
                "lengthening beyond B = {:.6} m/s is not reachable: without muscle.eccentric the damper of Eq. (4) gives the steady force (F_M,0 + v D R) / (1 - v / B), which grows without bound as dl_M/dt -> B (Eq. 14); the ramps below stay under B",
                self.b
            ),
        }
    }

    fn floor_speed(&self) -> Option<f64> {
        Some(self.eccentric?.floor_speed(&self.pde, self.f_m0))
    }
}

/// The lengthening ramp velocities for `n` runs.
pub fn velocities(setup: &Setup, eccentric: bool, n: usize) -> Vec<f64> {
    let n = n.max(2);
    if eccentric {
        let (lo, hi) = (0.02 * setup.v_max(), 4.0 * setup.v_max());
        (0..n).map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64)).collect()
    } else {
        let b = setup.predicted.b();
        (0..n).map(|i| b * (i as f64 + 0.5) / n as f64).collect()
    }
}

/// Runs the lengthening sweep of `setup` (`n` ramps plus the two slope probes).
pub fn run(
    setup: &Setup,
    n: usize,
    settle: &Settle,
    threads: usize,
    cancel: Option<Arc<AtomicBool>>,
    progress: &(dyn Fn() + Sync),
) -> Result<Lengthening, HillError> {
    let muscle = setup.base.muscle();
    if muscle.parallel.is_some() {
        return Err(HillError::Settings(vec![sweep::BadSetting::new(
            "muscle.parallel",
            f64::NAN,
            "a lengthening sweep needs a muscle without a parallel elastic element (its force grows with l_AE, so no ramp has a steady state)",
        )]));
    }
    let eccentric = muscle.eccentric;
    let pde = muscle.pde;
    let f0 = setup.f_m0;
    let h = SLOPE_PROBE * setup.v_max();
    let vs = velocities(setup, eccentric.is_some(), n);
    let mut jobs: Vec<Job> = vs.iter().map(|&v| Job { mode: Mode::Isovelocity, target: v }).collect();
    jobs.push(Job { mode: Mode::Isovelocity, target: h });
    jobs.push(Job { mode: Mode::Isovelocity, target: -h });
    let (mut points, _) = sweep::run_all(setup, &jobs, settle, threads, cancel, progress, false)?;
    let down = points.pop().expect("probe");
    let up = points.pop().expect("probe");
    let closed = |v: f64| match eccentric {
        Some(e) => e.steady_force(&pde, v, f0),
        None => setup.predicted.force(v, f0).unwrap_or(f64::INFINITY),
    };
    let slope_ratio = (up.settled && down.settled).then(|| (up.f_m - f0) / (f0 - down.f_m));
    let high: Vec<f64> =
        points.iter().filter(|p| p.settled && p.job.target >= 0.5 * setup.v_max()).map(|p| p.f_m / f0).collect();
    let plateau = (!high.is_empty()).then(|| {
        (high.iter().copied().fold(f64::INFINITY, f64::min), high.iter().copied().fold(f64::NEG_INFINITY, f64::max))
    });
    let points = points
        .into_iter()
        .map(|p| {
            let c = closed(p.job.target);
            (p, c)
        })
        .collect();
    Ok(Lengthening {
        eccentric,
        f_m0: f0,
        v_max: setup.v_max(),
        b: setup.predicted.b(),
        pde,
        points,
        plateau,
        slope_ratio,
        slope_ratio_predicted: eccentric.map_or(1.0, |e| e.slope_ratio),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sedof_core::scenario::Scenario;
    use serde_json::json;

    fn setup(eccentric: bool) -> Setup {
        let mut v = json!({
            "name": "ecc", "duration": 0.1,
            "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
            "activation": 1.0, "protocol": {"type": "isometric", "length": 0.06}
        });
        if eccentric {
            v["muscle"]["eccentric"] = json!({});
        }
        Setup::new(&Scenario::from_value(&v).unwrap()).unwrap()
    }

    /// Haeufle et al. (2014)'s branch: the ramps settle on the closed form, the plateau
    /// lies in 1.4-1.9 F_M,0 above l_M,max / 2 and the slope ratio at v = 0 is S_e = 2.
    #[test]
    fn the_eccentric_sweep_lands_on_its_closed_form() {
        let s = setup(true);
        let l = run(&s, 5, &Settle::default(), 2, None, &|| {}).unwrap();
        assert_eq!(l.points.len(), 5);
        for (p, closed) in &l.points {
            assert!(p.settled, "{p:?}");
            assert!((p.f_m - closed).abs() < 1e-5 * closed, "v = {}: {} vs {closed}", p.job.target, p.f_m);
        }
        let (lo, hi) = l.plateau.unwrap();
        assert!(lo >= 1.4 && hi <= 1.9, "{lo} {hi}");
        let r = l.slope_ratio.unwrap();
        assert!((r - 2.0).abs() < 0.02, "{r}");
        assert!(
            l.reach().contains("force ratio 1.5, slope ratio 2 (van Soest & Bobbert 1993, as in Haeufle"),
            "{}",
            l.reach()
        );
    }

    /// Issue 35: the shipped Katz scenario (force ratio 1.8, slope ratio 6) holds a plateau
    /// near 1.8 F_M,0 and no ramp of the sweep lies above it; the label names Katz.
    #[test]
    fn the_katz_scenario_plateaus_near_one_point_eight() {
        let text = sedof_core::scenario::shipped::find("eccentric-katz").unwrap().text;
        let s = Setup::new(&Scenario::from_json(text).unwrap()).unwrap();
        let l = run(&s, 5, &Settle::default(), 2, None, &|| {}).unwrap();
        for (p, closed) in &l.points {
            assert!(p.settled, "{p:?}");
            assert!((p.f_m - closed).abs() < 1e-5 * closed, "v = {}: {} vs {closed}", p.job.target, p.f_m);
            assert!(p.f_m / l.f_m0 < 1.8, "v = {}: {}", p.job.target, p.f_m / l.f_m0);
        }
        let (lo, hi) = l.plateau.unwrap();
        assert!(lo > 1.75 && hi < 1.8, "{lo} {hi}");
        let r = l.slope_ratio.unwrap();
        assert!((r - 6.0).abs() < 0.06, "{r}");
        assert!(l.reach().contains("force ratio 1.8, slope ratio 6 (Katz 1939)"), "{}", l.reach());
    }

    #[test]
    fn without_the_branch_lengthening_stays_below_b() {
        let s = setup(false);
        let b = s.predicted.b();
        let v = velocities(&s, false, 4);
        assert!(v.iter().all(|&x| x > 0.0 && x < b), "{v:?} vs {b}");
        let l = run(&s, 4, &Settle::default(), 2, None, &|| {}).unwrap();
        assert!(l.reach().starts_with("lengthening beyond B = 0.037500 m/s is not reachable"), "{}", l.reach());
        assert!(l.plateau.is_none());
        let r = l.slope_ratio.unwrap();
        assert!((r - 1.0).abs() < 0.02, "{r}");
        for (p, closed) in &l.points {
            assert!(!p.settled || (p.f_m - closed).abs() < 1e-5 * closed, "{p:?} vs {closed}");
        }
    }
}

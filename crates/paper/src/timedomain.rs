//! The time-domain check of Fig. 2: isovelocity sweeps run through the simulator.
//!
//! Each point is one scenario (built as JSON and checked like any user file): the fully
//! active muscle (`q = 1`, plateau force-length law, so `F_M,0 = F_AE,max`) starts in its
//! isometric equilibrium, is held for 10 ms, then shortens at a constant
//! `dl_M/dt = v` until the run ends. The steady state is read at the end of the ramp from
//! the run's last sample: force, enthalpy rate minus maintenance heat rate (Eq. 20),
//! efficiency (Eq. 21), emergent gearing ratio and SE share of net power.
//!
//! The velocities are chosen from target forces on the closure's own closed-form
//! hyperbola (`kappa` under the gearing closure, `kappa = 0` under the equilibrium
//! closure, whose steady states have `dl_SE/dt = 0`), so the points spread evenly in
//! force whatever the curvature.
//!
//! Under the gearing closure the force is algebraic (Eq. 9) and the sample must equal the
//! closed form to rounding. Under the equilibrium closure (Eq. C.1) the run has to settle:
//! the ramp lasts `min(0.3 s, 40 mm / |v|)`, and `settle` reports the relative change of
//! the force over the last tenth of the ramp, so a reader can see how steady the point is.

use crate::PaperError;
use sedof_core::analytic::SteadyPoint;
use sedof_core::integrate::{self, Control, VecSink};
use sedof_core::problem::Problem;
use sedof_core::scenario::Scenario;
use serde_json::{json, Value};

/// Muscle length at the start of every sweep run in m (long enough that 40 mm of
/// shortening leaves `l_AE > 0` with the median SE).
pub const SWEEP_LENGTH: f64 = 0.1;
/// Isometric hold before the ramp in s.
pub const SWEEP_HOLD: f64 = 0.01;
/// Longest ramp in s.
pub const SWEEP_MAX_RAMP: f64 = 0.3;
/// Most shortening of one ramp in m.
pub const SWEEP_MAX_TRAVEL: f64 = 0.04;

/// One steady point of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// Commanded `dl_M/dt` in m/s.
    pub v_cmd: f64,
    /// Ramp duration in s.
    pub ramp: f64,
    /// Force at the end of the ramp in N.
    pub f_m: f64,
    /// `H - h_0 = -F_M · dl_M/dt + h` at the end of the ramp in W.
    pub enthalpy_excess: f64,
    /// Maintenance heat rate `h_0` in W.
    pub h0: f64,
    /// Efficiency (Eq. 21) at the end of the ramp.
    pub efficiency: Option<f64>,
    /// Emergent gearing ratio at the end of the ramp.
    pub kappa_eff: Option<f64>,
    /// `P_SE / P_M` at the end of the ramp.
    pub se_share: Option<f64>,
    /// `|F(end) - F(end - ramp/10)| / F(end)`: how steady the point is.
    pub settle: f64,
    /// The closure's closed form at `v_cmd` (Eqs. 9, 20-22).
    pub closed: SteadyPoint,
}

/// The scenario of one sweep point as JSON.
pub fn sweep_scenario(muscle: &Value, v: f64) -> (Value, f64) {
    let ramp = SWEEP_MAX_RAMP.min(SWEEP_MAX_TRAVEL / v.abs());
    let duration = SWEEP_HOLD + ramp;
    let scenario = json!({
        "name": "paper-isovelocity-sweep",
        "description": "One point of the Fig. 2 time-domain check (sedof paper fig2).",
        "duration": duration,
        "muscle": muscle,
        "activation": 1.0,
        "protocol": {"type": "isovelocity", "length": SWEEP_LENGTH, "start": SWEEP_HOLD, "velocity": v},
        // About 100 samples: enough to measure `settle`, cheap to keep.
        "output": {"rate": 100.0 / duration},
    });
    (scenario, ramp)
}

/// Runs one isovelocity sweep: for each target force in `forces` (N) the velocity comes
/// from the closure's closed-form hyperbola, then the scenario runs and its last sample
/// is read.
pub fn sweep(muscle: &Value, forces: &[f64]) -> Result<Vec<SweepPoint>, PaperError> {
    // The closed form needs only the muscle: check it once at a harmless velocity; every
    // point is an edit of that scenario, checked again.
    let (value, _) = sweep_scenario(muscle, -1e-3);
    let base =
        Scenario::from_value(&value).map_err(|e| PaperError(format!("sweep scenario at v = -0.001 m/s: {e}")))?;
    let probe = |v: f64| -> Result<Problem, PaperError> {
        let (value, _) = sweep_scenario(muscle, v);
        let sc = base
            .edited(|s| {
                for key in ["duration", "protocol", "output"] {
                    s[key] = value[key].clone();
                }
            })
            .map_err(|e| PaperError(format!("sweep scenario at v = {v} m/s: {e}")))?;
        Problem::new(&sc).map_err(|e| PaperError(format!("sweep scenario at v = {v} m/s: {e}")))
    };
    let reference = Problem::new(&base).map_err(|e| PaperError(format!("sweep scenario at v = -0.001 m/s: {e}")))?;
    let hill = reference.hill();
    let f0 = reference.muscle().f_ae_max;
    let c_h0 = reference.muscle().c_h0();
    let mut out = Vec::with_capacity(forces.len());
    for &f_target in forces {
        let v = hill.velocity(f_target, f0);
        let (_, ramp) = sweep_scenario(muscle, v);
        let problem = probe(v)?;
        let mut sink = VecSink::default();
        let report = integrate::run(&problem, &mut sink, &Control::default());
        report.outcome.map_err(|e| PaperError(format!("sweep run at v = {v} m/s: {e}")))?;
        let last = report.last.ok_or_else(|| PaperError(format!("sweep run at v = {v} m/s produced no state")))?;
        let t_probe = problem.duration() - 0.1 * ramp;
        let earlier = sink
            .samples
            .iter()
            .min_by(|a, b| (a.state.t - t_probe).abs().total_cmp(&(b.state.t - t_probe).abs()))
            .map_or(last.state.f_m, |s| s.state.f_m);
        let closed = hill
            .steady_at_velocity(v, f0, c_h0)
            .ok_or_else(|| PaperError(format!("no closed-form force at v = {v} m/s")))?;
        out.push(SweepPoint {
            v_cmd: v,
            ramp,
            f_m: last.state.f_m,
            enthalpy_excess: last.enthalpy_rate - last.h0,
            h0: last.h0,
            efficiency: last.efficiency,
            kappa_eff: last.kappa_eff,
            se_share: last.se_share,
            settle: ((last.state.f_m - earlier) / last.state.f_m).abs(),
            closed,
        });
    }
    Ok(out)
}

/// Largest relative deviation of the swept force, excess enthalpy and efficiency from
/// the closed form.
pub fn max_deviation(points: &[SweepPoint]) -> f64 {
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    points
        .iter()
        .map(|p| {
            let excess = p.closed.enthalpy_rate - p.closed.maintenance_heat;
            let eff = match (p.efficiency, p.closed.efficiency) {
                (Some(a), Some(b)) => rel(a, b),
                (None, None) => 0.0,
                _ => f64::INFINITY,
            };
            rel(p.f_m, p.closed.f_m).max(rel(p.enthalpy_excess, excess)).max(eff)
        })
        .fold(0.0, f64::max)
}

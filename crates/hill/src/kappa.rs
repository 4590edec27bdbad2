//! The emergent gearing ratio during an isovelocity ramp on a sloped force-length law,
//! beside the Appendix A prediction `kappa = k_AE / (k_AE + k_SE)` (Eq. A.2).
//!
//! Under the equilibrium closure (Eq. C.1) the SE length is free, and on a sloped
//! force-length law it keeps changing during a constant-velocity shortening:
//! `kappa_eff = (dl_SE/dt) / (dl_M/dt)` starts high (the SE unloads as soon as the ramp
//! starts) and then drifts towards the quasi-static share of the two stiffnesses,
//! `k_AE = q · F_AE,max · f_L'(l_AE)` and `k_SE = dF_SE/dl_SE`. Eq. (A.2) neglects the
//! damper, so the two are reported side by side and never forced to agree.
//!
//! The probe: the scenario's muscle unchanged (its own force-length law), `q = 1`,
//! isometric equilibrium at the scenario's initial length, then a slow ramp at
//! `dl_M/dt = -B / 10` (Eq. 14 at the closure's kappa: slow enough that the damper
//! carries little force) lasting until the AE has shortened by about 10 % of its initial
//! length (at most 2 s). Five instants at 10, 30, 50, 70 and 90 % of the ramp are
//! reported. Under the gearing closure `kappa_eff` is the configured kappa by
//! construction, so the probe is only run for the equilibrium closure.

use crate::sweep::{HillError, Setup, HOLD};
use sedof_core::integrate::{self, Control, VecSink};
use sedof_core::laws::{ForceLength, SerialElastic};
use sedof_core::model::Closure;
use sedof_core::problem::Problem;
use serde_json::json;

/// One instant of the probe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KappaInstant {
    /// Time after the ramp start in s.
    pub t: f64,
    /// AE length in m.
    pub l_ae: f64,
    /// Measured `kappa_eff`.
    pub kappa_eff: f64,
    /// Eq. (A.2) from the stiffnesses at this instant.
    pub kappa_a2: f64,
}

/// The probe's result.
#[derive(Debug, Clone, PartialEq)]
pub struct KappaProbe {
    /// Ramp velocity `dl_M/dt` in m/s.
    pub velocity: f64,
    /// Ramp duration in s.
    pub duration: f64,
    /// The reported instants.
    pub instants: Vec<KappaInstant>,
}

/// Runs the probe when the law has a slope at the operating point and the closure is
/// the equilibrium one; `Ok(None)` otherwise.
pub fn kappa_probe(setup: &Setup) -> Result<Option<KappaProbe>, HillError> {
    let user = &setup.original;
    if setup.f_l_slope == 0.0 || !matches!(user.muscle().closure, Closure::Equilibrium) {
        return Ok(None);
    }
    let velocity = -setup.predicted.b() / 10.0;
    let duration = (0.1 * setup.l_ae0 / velocity.abs()).min(2.0);
    let length = user.protocol().initial_length();
    let s = user
        .edited(|v| {
            if let Some(top) = v.as_object_mut() {
                for key in ["excitation", "activation_dynamics", "initial"] {
                    top.remove(key);
                }
            }
            v["activation"] = json!(1.0);
            v["protocol"] = json!({"type": "isovelocity", "length": length, "start": HOLD, "velocity": velocity});
            v["duration"] = json!(HOLD + duration);
        })
        .map_err(HillError::Scenario)?;
    let problem = Problem::new(&s).map_err(HillError::KappaProbeSetup)?;
    let mut sink = VecSink::default();
    let report = integrate::run(&problem, &mut sink, &Control::default());
    if let Err(source) = report.outcome {
        return Err(HillError::KappaProbeRun { velocity, source: Box::new(source) });
    }
    let m = user.muscle();
    let instants = [0.1, 0.3, 0.5, 0.7, 0.9]
        .iter()
        .filter_map(|frac| {
            let t = HOLD + frac * duration;
            let k = sink.samples.partition_point(|x| x.state.t < t);
            let x = sink.samples.get(k)?;
            let k_ae = x.state.q * m.f_ae_max * m.force_length.slope(x.state.l_ae);
            let k_se = m.serial.stiffness(x.state.l_se);
            Some(KappaInstant {
                t: x.state.t - HOLD,
                l_ae: x.state.l_ae,
                kappa_eff: x.kappa_eff?,
                kappa_a2: k_ae / (k_ae + k_se),
            })
        })
        .collect();
    Ok(Some(KappaProbe { velocity, duration, instants }))
}

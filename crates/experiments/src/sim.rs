//! Running a scenario for a comparison: only the signals the records measure are kept
//! (`t`, `F_M`, `dl_M/dt`), so many runs can be held at once during a fit. Afterloaded
//! releases get their release time from the muscle itself ([`with_lift_off`]).

use sedof_core::integrate::{self, Control, RunError, Sink};
use sedof_core::problem::{Problem, Sample, SetupError};
use sedof_core::scenario::{Protocol, Scenario, ScenarioError};
use serde_json::Value;

/// One output sample reduced to what the experiments measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracePoint {
    /// Time in s.
    pub t: f64,
    /// Muscle force `F_M` in N.
    pub f_m: f64,
    /// `dl_M/dt` in m/s (shortening negative).
    pub v_m: f64,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Trace {
    /// The checked scenario that was run.
    pub scenario: Scenario,
    /// Samples on the scenario's output grid.
    pub points: Vec<TracePoint>,
}

/// Why a simulation for a comparison failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The scenario (after parameter overrides) breaks a rule.
    #[error(transparent)]
    Invalid(#[from] ScenarioError),
    /// The problem cannot be set up (e.g. no initial equilibrium).
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The integrator stopped early.
    #[error(transparent)]
    Run(#[from] RunError),
    /// No lift-off time exists for an afterloaded release (see [`with_lift_off`]).
    #[error("{0}")]
    LiftOff(String),
}

impl SimError {
    /// True when the input is at fault (as opposed to the solver).
    pub fn is_invalid_input(&self) -> bool {
        matches!(self, SimError::Invalid(_) | SimError::Setup(_) | SimError::LiftOff(_))
    }
}

#[derive(Default)]
struct TraceSink(Vec<TracePoint>);

impl Sink for TraceSink {
    fn sample(&mut self, s: &Sample) -> std::io::Result<sedof_core::integrate::Flow> {
        self.0.push(TracePoint { t: s.state.t, f_m: s.state.f_m, v_m: s.state.v_m });
        Ok(sedof_core::integrate::Flow::Continue)
    }
}

/// Checks and runs a scenario given as JSON.
pub fn simulate(value: &Value, control: &Control) -> Result<Trace, SimError> {
    run(Scenario::from_value(value)?, control)
}

/// Runs a checked scenario.
pub fn run(scenario: Scenario, control: &Control) -> Result<Trace, SimError> {
    let problem = Problem::new(&scenario)?;
    let mut sink = TraceSink::default();
    let report = integrate::run(&problem, &mut sink, control);
    report.outcome?;
    Ok(Trace { scenario, points: sink.0 })
}

/// An afterloaded release: the scenario (an `inertial` protocol) with `protocol.release`
/// moved to the lift-off time, the first time the muscle, held isometric at
/// `protocol.length`, pulls the load's weight `m · g`. The time is interpolated linearly
/// between output samples, so it varies smoothly with the muscle's parameters (the fit
/// differentiates through it). `duration` moves with it, keeping the time after release.
pub fn with_lift_off(value: &Value, control: &Control) -> Result<Value, SimError> {
    let scenario = Scenario::from_value(value)?;
    let Protocol::Inertial { length, release, mass, gravity } = *scenario.protocol() else {
        return Err(SimError::LiftOff(format!(
            "protocol.type = {:?}: a lift-off release needs protocol.type = \"inertial\"",
            scenario.protocol().kind()
        )));
    };
    let weight = mass * gravity;
    let iso = scenario.edited(|v| v["protocol"] = serde_json::json!({"type": "isometric", "length": length}))?;
    let trace = run(iso, control)?;
    let k = trace.points.iter().position(|p| p.f_m >= weight).ok_or_else(|| {
        SimError::LiftOff(format!(
            "the isometric force at protocol.length = {length} m never reaches the weight m·g = {weight:.4} N within duration = {} s (largest {:.4} N), so the load is never lifted",
            scenario.duration(),
            trace.points.iter().fold(0.0_f64, |m, p| m.max(p.f_m))
        ))
    })?;
    let t = if k == 0 {
        trace.points[0].t
    } else {
        let (a, b) = (trace.points[k - 1], trace.points[k]);
        a.t + (weight - a.f_m) / (b.f_m - a.f_m) * (b.t - a.t)
    };
    if t <= 0.0 {
        return Err(SimError::LiftOff(format!(
            "the muscle already pulls the weight m·g = {weight:.4} N at t = 0: there is no afterloaded phase (raise protocol.mass or start the excitation later)"
        )));
    }
    let mut out = value.clone();
    out["protocol"]["release"] = serde_json::json!(t);
    out["duration"] = serde_json::json!(t + (scenario.duration() - release));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lift_off_is_where_the_isometric_force_reaches_the_weight() {
        let v = serde_json::json!({
            "name": "c", "duration": 0.3, "output": {"rate": 2000},
            "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
            "excitation": {"type": "steps", "points": [[0, 0], [0.05, 1]]},
            "activation_dynamics": {"type": "first_order", "tau_act": 0.03, "tau_deact": 0.04},
            "protocol": {"type": "inertial", "length": 0.06, "release": 0.1, "mass": 1.0}
        });
        let out = with_lift_off(&v, &Control::default()).unwrap();
        let t = out["protocol"]["release"].as_f64().unwrap();
        assert!((out["duration"].as_f64().unwrap() - (t + 0.2)).abs() < 1e-12);
        // Independent check on a finer grid: the isometric force crosses m·g at t.
        let mut iso = v.clone();
        iso["protocol"] = serde_json::json!({"type": "isometric", "length": 0.06});
        iso["output"]["rate"] = serde_json::json!(100000);
        let tr = simulate(&iso, &Control::default()).unwrap();
        let fine = tr.points.iter().find(|p| p.f_m >= 9.81).unwrap().t;
        assert!((t - fine).abs() < 2e-5, "lift-off {t} vs fine grid {fine}");
        // Too heavy to lift: a clear error naming the weight.
        let mut heavy = v.clone();
        heavy["protocol"]["mass"] = serde_json::json!(5.0);
        let e = with_lift_off(&heavy, &Control::default()).unwrap_err().to_string();
        assert!(e.contains("49.05") && e.contains("never lifted"), "{e}");
    }
}

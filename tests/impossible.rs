//! Impossible states (issue 14): `l_SE < 0`, `l_AE <= 0`, `l_M <= 0` and a pushing `F_M`
//! never end a run as completed (`docs/model.md`, "Impossible states").

use crate::common::*;
use sedof_core::integrate::{self, Control, RunError, VecSink};
use sedof_core::problem::Problem;
use sedof_core::scenario::Scenario;
use serde_json::{json, Value};

/// The second reproduction: a 20 mm release step on a 60 mm muscle whose SE
/// (toe-linear, slack 10 mm) is stretched far less than that.
fn step_past_slack() -> Value {
    json!({
        "name": "step-past-slack",
        "duration": 0.5,
        "muscle": {
            "f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
            "force_length": {"law": "bell", "l_opt": 0.05,
                "ascending": {"width": 0.35, "exponent": 3.0}, "descending": {"width": 0.35, "exponent": 1.5}},
            "serial": {"law": "toe_linear", "slack_length": 0.01, "du_nll": 0.0425, "du_l": 0.017, "df0": 10.0}
        },
        "activation": {"type": "ramps", "points": [[0.0, 0.0], [0.1, 1.0]]},
        "protocol": {"type": "length_steps", "length": 0.06, "steps": [[0.3, -0.02]]},
        "output": {"rate": 1000}
    })
}

fn run(v: &Value) -> (integrate::Report, VecSink) {
    let p = Problem::new(&Scenario::from_value(v).unwrap()).unwrap();
    let mut sink = VecSink::default();
    let r = integrate::run(&p, &mut sink, &Control::default());
    (r, sink)
}

#[test]
fn a_step_longer_than_the_se_stops_naming_l_se() {
    let v = step_past_slack();
    let (r, sink) = run(&v);
    let Err(RunError::ImpossibleState { symbol, t, value, ref cause, state, .. }) = r.outcome else {
        panic!("expected l_SE to stop the run, got {:?}", r.outcome)
    };
    assert_eq!(symbol, "l_SE");
    assert_eq!(t, 0.3, "at the step");
    assert!(value < -0.009 && value > -0.0095, "l_SE = {value}");
    assert_eq!(state.l_se, value);
    assert!(cause.contains("length step of -0.02 m"), "{cause}");
    // Every sample before the step is kept, and each of them is possible.
    let last = sink.samples.last().unwrap().state;
    assert!((last.t - 0.299).abs() < 1e-9, "last sample at {}", last.t);
    assert!(sink.samples.iter().all(|s| s.state.l_se > 0.0 && s.state.f_m >= 0.0));
    // Just before the step the SE is about 10.8 mm long: shorter than the 20 mm step.
    assert!((last.l_se - (value + 0.02)).abs() < 1e-6, "l_SE before the step {}", last.l_se);
}

/// The same on the real binary: exit 3, message with symbol, time, value and cause, and
/// the CSV keeps the samples before the step.
#[test]
fn a_step_longer_than_the_se_exits_3_with_the_samples_kept() {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join("step.json");
    std::fs::write(&scen, step_past_slack().to_string()).unwrap();
    let csv = dir.path().join("out.csv");
    let o = sedof(dir.path(), &["run", scen.to_str().unwrap(), "--csv", csv.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("l_SE = -9.") && err.contains("t = 0.300000000 s"), "{err}");
    assert!(err.contains("the SE can go slack"), "{err}");
    let rows = std::fs::read_to_string(&csv).unwrap().lines().filter(|l| !l.starts_with('#')).count();
    assert_eq!(rows, 1 + 300, "header and the samples 0 ... 0.299 s");
}

/// A smaller step, within the SE's stretch and slack, is physical: the SE goes slack
/// (force 0) and the AE takes the slack up; the run completes.
#[test]
fn a_step_into_the_slack_completes_with_zero_force() {
    let mut v = step_past_slack();
    v["protocol"]["steps"] = json!([[0.3, -0.005]]);
    let samples = run_samples(&v);
    let slack: Vec<_> = samples.iter().filter(|s| s.state.t > 0.3 && s.state.l_se < 0.01).collect();
    assert!(!slack.is_empty(), "the SE is slack after the step");
    assert!(slack.iter().all(|s| s.state.f_m == 0.0 && s.state.v_ae < 0.0), "slack SE: no force, AE shortening");
    let end = samples.last().unwrap().state;
    assert!(end.l_se > 0.01 && end.f_m > 20.0, "taut again at the end: {end:?}");
}

/// The first reproduction: gearing beyond l_M,max is refused up front (exit 2)
/// with the limit in the message.
#[test]
fn gearing_beyond_v_max_is_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("gearing-median-piglet.json");
    let o = sedof(dir.path(), &["run", scen.to_str().unwrap(), "--set", "protocol.velocity=-0.2", "--no-output"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("protocol.velocity") && err.contains("l_M,max = 0.144231 m/s"), "{err}");
    // Just below the limit it runs, and the force stays non-negative.
    let o = sedof(dir.path(), &["run", scen.to_str().unwrap(), "--set", "protocol.velocity=-0.144", "--no-output"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// Under gearing a ramp that is possible at full activation pushes once the activation
/// falls (l_M,max shrinks with F_M,0): the run stops naming F_M.
#[test]
fn gearing_pushing_after_deactivation_stops_naming_f_m() {
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(scenario("gearing-median-piglet.json")).unwrap()).unwrap();
    // At -0.12 m/s Eq. (9) pushes once F_M,0 < 5.77 N (q < 0.19), reached at 0.225 s.
    v["activation"] = json!({"type": "ramps", "points": [[0.0, 1.0], [0.12, 1.0], [0.25, 0.0]]});
    v["protocol"]["velocity"] = json!(-0.12);
    let (r, sink) = run(&v);
    let Err(RunError::ImpossibleState { symbol: "F_M", t, value, ref cause, .. }) = r.outcome else {
        panic!("expected F_M to stop the run, got {:?}", r.outcome)
    };
    assert!(value < 0.0 && value > -1e-6, "F_M = {value}: located at the crossing");
    assert!((t - 0.225).abs() < 2e-3, "t = {t}");
    assert!(cause.contains("faster than l_M,max"), "{cause}");
    assert!(sink.samples.iter().all(|s| s.state.f_m >= 0.0));
    assert!(sink.samples.last().unwrap().state.t <= t);
}

/// The plateau law has no end stop: the first natural tweak of the shipped quick
/// release, a longer run, ends at l_AE = 0 with a message that says so.
#[test]
fn plateau_collapse_names_the_missing_end_stop() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario("quick-release.json");
    let o = sedof(dir.path(), &["run", scen.to_str().unwrap(), "--set", "duration=1", "--no-output"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("l_AE = ") && err.contains("plateau force-length law has no end stop"), "{err}");
    assert!(err.contains("`bell`"), "{err}");
}

/// A slack SE is physical (force 0), but a serial damper parallel to it would push: the
/// shipped 500 g quick release with a small serial damper stops naming F_M, while the
/// undamped run goes slack for 11 ms and completes.
#[test]
fn a_pushing_serial_damper_stops_naming_f_m() {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(scenario("quick-release.json")).unwrap()).unwrap();
    let undamped = run_samples(&v);
    let slack = undamped.iter().filter(|s| s.state.t > 0.2 && s.state.f_m == 0.0).count();
    assert!(slack > 50, "the SE is slack after the release ({slack} samples at F_M = 0)");
    v["muscle"]["serial_damping"] = json!({"d_se_max": 0.1, "r_se": 0.01});
    let (r, sink) = run(&v);
    let Err(RunError::ImpossibleState { symbol: "F_M", t, value, ref cause, .. }) = r.outcome else {
        panic!("expected F_M to stop the run, got {:?}", r.outcome)
    };
    assert!(value < 0.0 && t > 0.2 && t < 0.21, "F_M = {value} at {t}");
    assert!(cause.contains("serial damper"), "{cause}");
    assert!(sink.samples.iter().all(|s| s.state.f_m >= 0.0));
}

/// Under gearing l_SE follows kappa · dl_M/dt (Eq. 8): a long slow shortening takes it
/// below zero before l_AE, and the run stops naming l_SE and the closure.
#[test]
fn gearing_se_length_below_zero_stops_naming_l_se() {
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(scenario("gearing-median-piglet.json")).unwrap()).unwrap();
    // l_SE = 11 mm at 30 N; at -0.01 m/s it loses 2 mm/s and reaches zero after 5.5 s.
    v["duration"] = json!(6.0);
    v["protocol"] = json!({"type": "isovelocity", "length": 0.06, "start": 0.1, "velocity": -0.0095});
    let (r, _) = run(&v);
    let Err(RunError::ImpossibleState { symbol: "l_SE", t, ref cause, .. }) = r.outcome else {
        panic!("expected l_SE to stop the run, got {:?}", r.outcome)
    };
    let expected = 0.1 + 0.011 / (0.2 * 0.0095);
    assert!((t - expected).abs() < 1e-6, "t = {t}, expected {expected}");
    assert!(cause.contains("under gearing"), "{cause}");
}

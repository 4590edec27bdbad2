//! Issue 22: the parallel elastic element in the time-domain model (equilibrium and
//! gearing closures), its energy term and its scenario fields.

use crate::analytic::HillParams;
use crate::integrate::{self, Control, Report, VecSink};
use crate::problem::{Problem, Sample};
use crate::scenario::{Scenario, ScenarioError};
use serde_json::{json, Value};

fn scenario(parallel: Value, activation: Value, protocol: Value, duration: f64) -> Value {
    json!({
        "name": "pee", "duration": duration, "output": {"rate": 1000},
        "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0},
                   "parallel": parallel},
        "activation": activation,
        "protocol": protocol,
    })
}

fn run(v: &Value) -> (Problem, Vec<Sample>, Report) {
    let p = Problem::new(&Scenario::from_value(v).unwrap()).unwrap();
    let mut sink = VecSink::default();
    let r = integrate::run(&p, &mut sink, &Control::default());
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    (p, sink.samples, r)
}

const LINEAR: (f64, f64) = (0.05, 2000.0);

/// Static equilibrium of a passive muscle with linear SE (slack 10 mm, 30 kN/m) and linear
/// PEE: `k_SE (l_SE - s_SE) = k_PEE (l_AE - s_PEE)`, `l_AE + l_SE = l_M`.
fn closed_form_l_ae(l_m: f64) -> f64 {
    let (s_p, k_p) = LINEAR;
    (30000.0 * (l_m - 0.01) + k_p * s_p) / (30000.0 + k_p)
}

#[test]
fn passive_stretch_reaches_the_closed_form_equilibrium() {
    let pee = json!({"law": "linear", "slack_length": LINEAR.0, "stiffness": LINEAR.1});
    let stretch = json!({"type": "length_table", "points": [[0.0, 0.061], [0.1, 0.061], [0.2, 0.066], [0.6, 0.066]]});
    let (_, samples, report) = run(&scenario(pee, json!(0.0), stretch, 0.6));
    // Already stretched at t = 0: the initial state is the passive equilibrium.
    let first = &samples[0];
    assert!((first.state.l_ae - closed_form_l_ae(0.061)).abs() < 1e-12, "{}", first.state.l_ae);
    assert!(first.state.f_pee > 1.0, "{}", first.state.f_pee);
    let last = samples.last().unwrap();
    let l_ae = closed_form_l_ae(0.066);
    assert!((last.state.l_ae - l_ae).abs() < 1e-9, "{} vs {l_ae}", last.state.l_ae);
    assert!((last.state.l_ae + last.state.l_se - 0.066).abs() < 1e-15);
    let f = LINEAR.1 * (l_ae - LINEAR.0);
    assert!((last.state.f_pee - f).abs() < 1e-5 * f && (last.state.f_se - f).abs() < 1e-5 * f);
    assert!(last.state.f_ae == 0.0 && last.state.f_pde.abs() < 1e-5 * f);
    // The PEE's energy is in the balance: it closes, and E_PEE grew by ∫ P_PEE dt.
    assert!(report.relative_residual() < 1e-6, "{}", report.relative_residual());
    let expected = 0.5 * LINEAR.1 * (l_ae - LINEAR.0).powi(2);
    assert!((last.e_pee - expected).abs() < 1e-6 * expected, "{} vs {expected}", last.e_pee);
}

#[test]
fn every_sample_splits_the_se_force_into_ae_pde_and_pee() {
    let pee = json!({"law": "power", "slack_length": 0.05, "stiffness": 1.5e7, "exponent": 2.5});
    let protocols = [
        json!({"type": "length_steps", "length": 0.064, "steps": [[0.1, 0.0005], [0.2, -0.001]]}),
        json!({"type": "isotonic", "length": 0.064, "release": 0.1, "force": 20.0}),
        json!({"type": "inertial", "length": 0.064, "release": 0.1, "mass": 1.0}),
    ];
    for protocol in protocols {
        let (p, samples, report) = run(&scenario(pee.clone(), json!(1.0), protocol.clone(), 0.25));
        // Active isometric start: F_SE = F_AE + F_PEE.
        let s0 = samples[0].state;
        assert!((s0.f_se - s0.f_ae - s0.f_pee).abs() < 1e-9 * s0.f_se && s0.f_pee > 1.0, "{protocol}: {s0:?}");
        for s in &samples {
            let st = s.state;
            let scale = st.f_se.abs().max(1.0);
            assert!((st.f_se - (st.f_ae + st.f_pde + st.f_pee)).abs() < 1e-9 * scale, "{protocol} t = {}", st.t);
            assert_eq!(st.f_pee, p.muscle().f_pee(st.l_ae));
            assert!((s.p_pee - st.f_pee * st.v_ae).abs() <= 1e-12 * s.p_pee.abs().max(1e-9));
        }
        assert!(report.relative_residual() < 1e-6, "{protocol}: {}", report.relative_residual());
    }
}

/// Under gearing, Eq. (9) holds for the AE-PDE force: `F_M = F_PEE(l_AE) + F_Eq.9(v)`.
#[test]
fn under_gearing_the_pee_adds_to_the_bidirectional_hyperbola() {
    let pee =
        json!({"law": "exponential", "slack_length": 0.048, "force_at_strain": 30.0, "strain": 0.2, "shape": 4.0});
    let mut v = scenario(
        pee,
        json!(1.0),
        json!({"type": "isovelocity", "length": 0.062, "start": 0.0, "velocity": -0.02}),
        0.1,
    );
    v["muscle"]["closure"] = json!({"type": "gearing", "kappa": 0.2});
    let (p, samples, report) = run(&v);
    let hill = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.2, kappa: 0.2 };
    for s in &samples[1..] {
        let st = s.state;
        let g = hill.force(st.v_m, st.f_m0).unwrap();
        assert!((st.f_m - (st.f_pee + g)).abs() < 1e-12 * st.f_m, "t = {}", st.t);
        assert_eq!(st.f_pee, p.muscle().f_pee(st.l_ae));
    }
    assert!(samples.last().unwrap().state.f_pee > 0.1);
    assert!(report.relative_residual() < 1e-6, "{}", report.relative_residual());
}

#[test]
fn without_a_pee_its_outputs_are_zero() {
    let mut v = scenario(
        json!(null),
        json!(1.0),
        json!({"type": "inertial", "length": 0.06, "release": 0.05, "mass": 0.5}),
        0.1,
    );
    v["muscle"].as_object_mut().unwrap().remove("parallel");
    let (p, samples, _) = run(&v);
    assert!(p.muscle().parallel.is_none());
    assert!(samples.iter().all(|s| s.state.f_pee == 0.0 && s.p_pee == 0.0 && s.e_pee == 0.0));
}

fn issues(v: &Value) -> Vec<String> {
    match Scenario::from_value(v).unwrap_err() {
        ScenarioError::Invalid(is) => is.iter().map(|i| i.to_string()).collect(),
        other => panic!("expected checker issues, got {other}"),
    }
}

#[test]
fn bad_pee_fields_name_field_value_and_rule() {
    let with = |pee: Value| issues(&scenario(pee, json!(1.0), json!({"type": "isometric", "length": 0.06}), 0.1));
    assert_eq!(
        with(json!({"law": "linear", "slack_length": 0.05, "stiffness": -1.0})),
        ["muscle.parallel.stiffness = -1.0: must be > 0"]
    );
    let e = with(json!({"law": "power", "slack_length": 0.05, "stiffness": 1e7, "exponent": 0.5}));
    assert_eq!(e.len(), 1);
    assert!(e[0].starts_with("muscle.parallel.exponent = 0.5: must be >= 1"), "{e:?}");
    let e = with(json!({"law": "spring", "slack_length": 0.05}));
    assert!(e[0].starts_with("muscle.parallel.law = \"spring\""), "{e:?}");
    let e = with(json!({"law": "table", "points": [[0.05, 1.0], [0.06, 5.0]]}));
    assert_eq!(e, ["muscle.parallel.points.0.1 = 1: must be 0 (the first point is the slack length)"]);
    let e = with(json!({"law": "table", "points": [[0.05, 0.0], [0.06, 5.0], [0.07, 4.0]]}));
    assert!(e[0].starts_with("muscle.parallel.points.2.1 = 4: forces must increase strictly"), "{e:?}");
    let e = with(json!({"law": "exponential", "slack_length": 0.05, "force_at_strain": 30.0, "strain": 0.6}));
    assert!(e[0].contains("muscle.parallel.shape"), "{e:?}");
    let e = with(json!({"law": "linear", "slack_length": 0.05, "stiffness": 1.0, "stifness": 2.0}));
    assert!(e[0].contains("muscle.parallel.stifness"), "{e:?}");
    let mut v = scenario(
        json!({"law": "linear", "slack_length": 0.05, "stiffness": 1.0}),
        json!(1.0),
        json!({"type": "isometric", "length": 0.06}),
        0.1,
    );
    v["muscle"]["serial_damping"] = json!({"d_se_max": 50.0, "r_se": 0.2});
    let e = issues(&v);
    assert_eq!(e.len(), 1);
    assert!(e[0].starts_with("muscle.parallel = {...}: is not available together with muscle.serial_damping"), "{e:?}");
}

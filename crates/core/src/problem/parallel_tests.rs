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

/// Haeufle et al.'s (2014) PEE parameters (issue 35): `L_PEE,0 = 0.9 l_opt`,
/// `nu_PEE = 2.5`, `F_PEE = 2 F_max` at `(1 + ΔW_limb,des) l_opt = 1.35 l_opt`.
const HAEUFLE: &str = r#"{"law": "power", "rest_length_rel": 0.9, "exponent": 2.5, "force_rel": 2.0, "stretch_rel": 1.35, "l_opt": 0.05}"#;

/// By hand from their formula, `K_PEE = F_PEE F_max / (l_opt (1 + ΔW_des - L_PEE,0))^nu`
/// with `F_max = 30 N`, `l_opt = 50 mm`: `(0.05 · 0.45)^2.5 = 0.0225² · 0.15 = 7.59375e-5`,
/// `K = 60 / 7.59375e-5 = 790123.4568 N/m^2.5`; at `l_AE = 1.1 l_opt = 55 mm`,
/// `F = K · 0.01^2.5 = 7.9012346 N` (passive-stretch-pee's own constants give 26.5 N there).
#[test]
fn haeufles_own_pee_parameters_give_the_hand_computed_force() {
    use crate::laws::{ParallelElastic, ParallelLaw};
    let pee: Value = serde_json::from_str(HAEUFLE).unwrap();
    let s =
        Scenario::from_value(&scenario(pee, json!(0.0), json!({"type": "isometric", "length": 0.06}), 0.1)).unwrap();
    let Some(ParallelLaw::Power(law)) = &s.muscle().parallel else { panic!("{:?}", s.muscle().parallel) };
    assert!((law.slack_length - 0.045).abs() < 1e-15, "{}", law.slack_length);
    assert!((law.stiffness - 790_123.456_790_123).abs() < 1e-6, "{}", law.stiffness);
    assert!((law.force(0.055) - 7.901_234_567_901_23).abs() < 1e-12, "{}", law.force(0.055));
    // The stated point: F_PEE F_max = 60 N at 1.35 l_opt.
    assert!((law.force(1.35 * 0.05) - 60.0).abs() < 1e-10, "{}", law.force(0.0675));
    assert_eq!(law.force(0.045), 0.0);
    // The same law in its own constants runs bit for bit the same.
    let own = json!({"law": "power", "slack_length": law.slack_length, "stiffness": law.stiffness, "exponent": 2.5});
    let stretch = json!({"type": "length_table", "points": [[0.0, 0.06], [0.05, 0.066], [0.1, 0.066]]});
    let pee: Value = serde_json::from_str(HAEUFLE).unwrap();
    let (_, a, _) = run(&scenario(pee, json!(0.0), stretch.clone(), 0.1));
    let (_, b, _) = run(&scenario(own, json!(0.0), stretch, 0.1));
    assert_eq!(a.last().unwrap().state.f_m.to_bits(), b.last().unwrap().state.f_m.to_bits());
    // Without its own l_opt the bell curve's is taken.
    let mut v = scenario(
        json!({"law": "power", "rest_length_rel": 0.9, "exponent": 2.5, "force_rel": 2.0, "stretch_rel": 1.35}),
        json!(0.0),
        json!({"type": "isometric", "length": 0.06}),
        0.1,
    );
    v["muscle"]["force_length"] = json!({"law": "bell", "l_opt": 0.05,
        "ascending": {"width": 0.35, "exponent": 3.0}, "descending": {"width": 0.35, "exponent": 1.5}});
    let s = Scenario::from_value(&v).unwrap();
    let Some(ParallelLaw::Power(bell)) = &s.muscle().parallel else { panic!() };
    assert_eq!((bell.slack_length, bell.stiffness), (law.slack_length, law.stiffness));
}

#[test]
fn bad_haeufle_pee_fields_name_field_value_and_rule() {
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut pee: Value = serde_json::from_str(HAEUFLE).unwrap();
        edit(&mut pee);
        issues(&scenario(pee, json!(0.0), json!({"type": "isometric", "length": 0.06}), 0.1))
    };
    let e = with(&|p| p["stretch_rel"] = json!(0.8));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].starts_with("muscle.parallel.stretch_rel = 0.8: must be > rest_length_rel = 0.9"), "{e:?}");
    let e = with(&|p| p["force_rel"] = json!(-2));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].starts_with("muscle.parallel.force_rel = -2") && e[0].ends_with("must be > 0"), "{e:?}");
    let e = with(&|p| p["exponent"] = json!(0.5));
    assert!(e.len() == 1 && e[0].starts_with("muscle.parallel.exponent = 0.5: must be >= 1"), "{e:?}");
    // Both forms at once: each of the law's own fields is named.
    let e = with(&|p| p["stiffness"] = json!(1.5e7));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].starts_with("muscle.parallel.stiffness = ") && e[0].contains("not both"), "{e:?}");
    // No l_opt and no bell curve to take it from.
    let e = with(&|p| {
        p.as_object_mut().unwrap().remove("l_opt");
    });
    assert_eq!(e, ["muscle.parallel.l_opt = <missing>: is required with rest_length_rel unless muscle.force_length is a bell curve (whose l_opt is then used)"]);
    // Missing fields are all reported.
    let e = with(&|p| {
        let m = p.as_object_mut().unwrap();
        m.remove("force_rel");
        m.remove("stretch_rel");
    });
    assert_eq!(e.len(), 2, "{e:?}");
    assert!(e.iter().all(|i| i.ends_with("is required")), "{e:?}");
}

/// In Haeufle's form `K` follows from the exponent, so derivatives of the PEE's
/// parameters are refused with the reason; the law's own constants keep theirs.
#[test]
fn haeufles_form_refuses_pee_derivatives_with_the_reason() {
    use crate::sensitivity::field_of;
    let pee: Value = serde_json::from_str(HAEUFLE).unwrap();
    let s =
        Scenario::from_value(&scenario(pee, json!(0.0), json!({"type": "isometric", "length": 0.06}), 0.1)).unwrap();
    for path in ["muscle.parallel.exponent", "muscle.parallel.stiffness", "muscle.parallel.rest_length_rel"] {
        let e = field_of(path, &s).unwrap_err().to_string();
        assert!(e.contains(path) && e.contains("Haeufle et al.'s form"), "{e}");
    }
    let own = json!({"law": "power", "slack_length": 0.045, "stiffness": 790123.0, "exponent": 2.5});
    let s =
        Scenario::from_value(&scenario(own, json!(0.0), json!({"type": "isometric", "length": 0.06}), 0.1)).unwrap();
    assert!(field_of("muscle.parallel.exponent", &s).is_ok());
}

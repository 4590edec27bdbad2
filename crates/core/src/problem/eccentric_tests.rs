//! Issue 22: the bounded eccentric branch in the time-domain model.

use crate::integrate::{self, Control, VecSink};
use crate::problem::Problem;
use crate::scenario::{Scenario, ScenarioError};
use serde_json::{json, Value};

const SHIPPED: &str = include_str!("../../../../scenarios/eccentric-stretch.json");

/// The shipped scenario reaches the plateau of its closed form and `F_M <= 2 F_AE,max`
/// at every sample, the transient after the ramp start included.
#[test]
fn a_fast_stretch_holds_the_eccentric_plateau() {
    let scenario = Scenario::from_json(SHIPPED).unwrap();
    assert!(scenario.warnings().is_empty(), "{:?}", scenario.warnings());
    let p = Problem::new(&scenario).unwrap();
    let mut sink = VecSink::default();
    let r = integrate::run(&p, &mut sink, &Control::default());
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let m = p.muscle();
    let e = m.eccentric.unwrap();
    let peak = sink.samples.iter().map(|s| s.state.f_m).fold(0.0, f64::max);
    assert!(peak <= 2.0 * m.f_ae_max, "peak {peak}");
    let last = sink.samples.last().unwrap().state;
    let plateau = e.steady_force(&m.pde, 0.3, 30.0);
    assert!((plateau / 30.0 - 1.4878).abs() < 1e-4, "{plateau}");
    assert!((last.f_m - plateau).abs() < 1e-6 * plateau, "{} vs {plateau}", last.f_m);
    assert!(last.f_m / 30.0 > 1.4 && last.f_m / 30.0 < 1.9);
    assert!(r.relative_residual() < 1e-6, "{}", r.relative_residual());
    // Continuous force: no sample jumps by more than the SE can stretch in one sample.
    for w in sink.samples.windows(2) {
        let dt = w[1].state.t - w[0].state.t;
        assert!((w[1].state.f_m - w[0].state.f_m).abs() <= 30000.0 * 0.3 * dt * 1.01, "t = {}", w[1].state.t);
    }
}

/// Without the option the same ramp is the paper's model: the force passes 2 F_AE,max.
#[test]
fn without_the_branch_the_same_stretch_is_unbounded() {
    let mut v: Value = serde_json::from_str(SHIPPED).unwrap();
    v["muscle"].as_object_mut().unwrap().remove("eccentric");
    v["duration"] = json!(0.15);
    let scenario = Scenario::from_value(&v).unwrap();
    assert!(scenario.warnings().iter().any(|w| w.contains("beyond B")), "{:?}", scenario.warnings());
    let p = Problem::new(&scenario).unwrap();
    let mut sink = VecSink::default();
    let _ = integrate::run(&p, &mut sink, &Control::default());
    let peak = sink.samples.iter().map(|s| s.state.f_m).fold(0.0, f64::max);
    assert!(peak > 2.0 * 30.0, "{peak}");
}

fn issues(v: &Value) -> Vec<String> {
    match Scenario::from_value(v).unwrap_err() {
        ScenarioError::Invalid(is) => is.iter().map(|i| i.to_string()).collect(),
        other => panic!("expected checker issues, got {other}"),
    }
}

#[test]
fn bad_eccentric_fields_name_field_value_and_rule() {
    let base: Value = serde_json::from_str(SHIPPED).unwrap();
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut v = base.clone();
        edit(&mut v);
        issues(&v)
    };
    assert_eq!(
        with(&|v| v["muscle"]["eccentric"]["force_ratio"] = json!(0.9)),
        ["muscle.eccentric.force_ratio = 0.9: must be > 1"]
    );
    assert_eq!(
        with(&|v| v["muscle"]["eccentric"]["damping_floor"] = json!(2)),
        ["muscle.eccentric.damping_floor = 2: must be in (0, 1)"]
    );
    let e = with(&|v| v["muscle"]["closure"] = json!({"type": "gearing", "kappa": 0.2}));
    assert!(e.iter().any(|i| i.starts_with("muscle.eccentric = {...}: is for the equilibrium closure")), "{e:?}");
    // `{}` is Haeufle's branch.
    let mut v = base.clone();
    v["muscle"]["eccentric"] = json!({});
    let s = Scenario::from_value(&v).unwrap();
    let e = s.muscle().eccentric.unwrap();
    assert_eq!((e.force_ratio, e.slope_ratio, e.floor), (1.5, 2.0, 1.0));
}

/// Issue 35: a passive stretch lengthens the AE against the damper of the model without
/// the branch (the floor is `d_PDE(G)` at `q = 0`), so `passive-stretch-pee` with
/// `muscle.eccentric` follows the run without it. Before, the floor was `1e-3 D_PDE,max`
/// at every activation: `F_M(0.2 s)` fell from 21.43 to 6.21 N and the steps rose from
/// 211 to 2785.
#[test]
fn a_passive_stretch_keeps_its_damping_with_the_branch() {
    const PEE: &str = include_str!("../../../../scenarios/passive-stretch-pee.json");
    let run = |eccentric: bool| {
        let mut v: Value = serde_json::from_str(PEE).unwrap();
        if eccentric {
            v["muscle"]["eccentric"] = json!({});
        }
        let p = Problem::new(&Scenario::from_value(&v).unwrap()).unwrap();
        let mut sink = VecSink::default();
        let r = integrate::run(&p, &mut sink, &Control::default());
        assert!(r.outcome.is_ok(), "{:?}", r.outcome);
        (sink.samples, r)
    };
    let (plain, r_plain) = run(false);
    let (branch, r_branch) = run(true);
    let at = |s: &[crate::problem::Sample], t: f64| {
        s.iter().min_by(|a, b| (a.state.t - t).abs().total_cmp(&(b.state.t - t).abs())).unwrap().state
    };
    // During the passive stretch (0.1-0.3 s) and after the tetanus (from 1.0 s): within
    // 1 % (in fact to the solver's tolerance: the two right-hand sides differ in the last
    // bits only while q = 0).
    for t in [0.15, 0.2, 0.3, 0.5] {
        let (a, b) = (at(&plain, t).f_m, at(&branch, t).f_m);
        assert!((a - b).abs() < 1e-6 * a, "t = {t}: {a} vs {b}");
    }
    assert!((at(&plain, 0.2).f_m - 21.43).abs() < 0.01, "{}", at(&plain, 0.2).f_m);
    let (a, b) = (at(&plain, 1.3).f_m, at(&branch, 1.3).f_m);
    assert!((a - b).abs() < 0.01 * a, "end: {a} vs {b}");
    // No stiffening from a vanishing floor: about as many steps.
    let (n_plain, n_branch) = (r_plain.stats.steps, r_branch.stats.steps);
    assert!(n_branch as f64 <= 1.5 * n_plain as f64, "{n_branch} steps vs {n_plain}");
}

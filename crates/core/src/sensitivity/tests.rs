//! The differentiated model against the integrated one: the `f64` instantiation gives the
//! same bits as `Problem::rhs`, and the derivatives agree with central differences of
//! whole runs, through the release.

use super::lifted::Lifted;
use super::rhs::{derivative, snapshot};
use super::*;
use crate::integrate::{self, Control, VecSink};
use crate::problem::Problem;
use crate::scenario::{shipped, Scenario};

fn shipped(name: &str) -> Scenario {
    Scenario::from_json(shipped::find(name).unwrap_or_else(|| panic!("{name}")).text).unwrap()
}

/// Every phase of the run, at states around the initial one.
#[test]
fn f64_instantiation_reproduces_the_integrated_rhs_bit_for_bit() {
    let names = [
        "quick-release",
        "isotonic-clamp",
        "isovelocity-ramp",
        "length-steps",
        "isometric-tetanus-first-order",
        "isometric-tetanus-hatze",
        "passive-stretch-pee",
        "scenarios/guenther2007/concentric-400.json",
        "scenarios/guenther2007/isometric-091.json",
    ];
    for name in names {
        let sc = shipped(name);
        let p = Problem::new(&sc).unwrap();
        let zero = |_: Field| Vec::new();
        let lp = Lifted::<f64>::new(&p, sc.protocol(), sc.initial().l_se, &zero);
        let (ph0, y0) = p.initial();
        let mut phases = vec![(ph0, y0.to_vec())];
        let mut out = Vec::new();
        for &t in p.stops() {
            let (old, y) = phases.last().unwrap().clone();
            let new = p.transition(&old, t, &y, &mut out, &mut Vec::new());
            phases.push((new, out.clone()));
        }
        let mut checked = 0;
        for (ph, y) in &phases {
            for (i, scale) in [(0, 1.0), (0, 1.0003), (0, 0.9991), (1, 0.7), (2, 1.2)] {
                let mut y = y.clone();
                if i < y.len() {
                    y[i] *= scale;
                }
                if p.impossible(&p.snapshot(ph, ph.t0 + 1e-3, &y)).is_some() {
                    continue;
                }
                let t = ph.t0 + 1e-3;
                let mut dy = vec![0.0; y.len()];
                p.rhs(ph, t, &y, &mut dy);
                let s = snapshot(&lp, ph, &lp.mechanics(ph), t, &y);
                let mut dg = vec![0.0; y.len()];
                derivative(&lp, &ph.layout, &s, &mut dg);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&dy), bits(&dg), "{name} at t = {t}: {dy:?} vs {dg:?}");
                let f = p.snapshot(ph, t, &y);
                assert_eq!(
                    [f.f_m, f.v_m, f.l_ae, f.f_pde, f.d_pde, f.q].map(f64::to_bits),
                    [s.f_m, s.v_m, s.l_ae, s.f_pde, s.d_pde, s.q].map(f64::to_bits),
                    "{name}"
                );
                checked += 1;
            }
        }
        assert!(checked >= 5, "{name}: {checked} states");
    }
}

/// Tight tolerances, so that both the sensitivities and the differences are accurate.
fn tight(sc: &Scenario) -> Scenario {
    sc.with_sets(&["solver.rtol=1e-11", "solver.atol=1e-14"]).unwrap()
}

fn column_of_run(sc: &Scenario, col: &str) -> Vec<f64> {
    let p = Problem::new(sc).unwrap();
    let mut sink = VecSink::default();
    integrate::run(&p, &mut sink, &Control::default()).outcome.unwrap();
    sink.samples
        .iter()
        .map(|s| match col {
            "f_m" => s.state.f_m,
            "v_m" => s.state.v_m,
            "l_se" => s.state.l_se,
            "q_pde" => s.q_pde,
            other => panic!("{other}"),
        })
        .collect()
}

/// Max-norm error of the sensitivity against central differences, relative to the
/// largest entry of the difference.
fn check_against_differences(sc: &Scenario, paths: &[&str], cols: &[&str], h_rel: f64, tol: f64) {
    let sens = run(sc, paths, &Control::default()).unwrap();
    for (k, path) in paths.iter().enumerate() {
        let v0 = sc.resolved().pointer(&format!("/{}", path.replace('.', "/"))).unwrap().as_f64().unwrap();
        let h = h_rel * v0.abs();
        let up = sc.with(path, v0 + h).unwrap();
        let down = sc.with(path, v0 - h).unwrap();
        for col in cols {
            let c = Sensitivities::column(col).unwrap();
            let (a, b) = (column_of_run(&up, col), column_of_run(&down, col));
            let fd: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (x - y) / (2.0 * h)).collect();
            let mut s = sens.derivative_series(k, c);
            assert_eq!(fd.len(), s.len(), "{path}");
            let mut fd = fd;
            if *path == "protocol.release" {
                // A grid point within h of the release sees the jump itself in the
                // differences (a Dirac in the derivative): leave those out.
                for (i, t) in sens.t.iter().enumerate() {
                    if (t - v0).abs() <= 3.0 * h {
                        (fd[i], s[i]) = (0.0, 0.0);
                    }
                }
            }
            let big = fd.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let err = fd.iter().zip(&s).fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(big > 0.0, "d {col} / d {path} vanishes");
            assert!(err <= tol * big, "d {col} / d {path}: error {err:e} vs largest {big:e}");
        }
    }
}

/// An afterloaded concentric contraction: excitation, first-order activation, the bell
/// force-length law, the release against a mass (whose time is a parameter too).
#[test]
fn derivatives_through_a_release_match_central_differences() {
    let sc = tight(&shipped("scenarios/guenther2007/concentric-400.json"));
    let paths = [
        "muscle.f_ae_max",
        "muscle.d_pde_max",
        "muscle.r_pde",
        "muscle.serial.stiffness",
        "activation_dynamics.tau_act",
        "protocol.mass",
        "protocol.release",
    ];
    check_against_differences(&sc, &paths, &["f_m", "v_m"], 1e-5, 1e-5);
    // The descending limb's |x|^1.4 has no second derivative at l_opt: the differences
    // converge only linearly there (error 3e-3 at h = 1e-5 · l_opt, 1e-4 at 1e-6).
    check_against_differences(&sc, &["muscle.force_length.l_opt"], &["f_m"], 1e-6, 1e-5);
}

/// Quick release against a mass at full activation, and an isotonic clamp (the SE length
/// jumps to F_SE^-1(F_clamp)).
#[test]
fn derivatives_of_releases_and_clamps_match_central_differences() {
    let sc = tight(&shipped("scenarios/guenther2007/quickrelease-400.json"));
    check_against_differences(
        &sc,
        &["muscle.f_ae_max", "muscle.serial.slack_length", "protocol.length"],
        &["f_m", "v_m"],
        1e-5,
        1e-5,
    );
    let sc = tight(&shipped("isotonic-clamp"));
    check_against_differences(&sc, &["protocol.force", "muscle.r_pde"], &["v_m", "q_pde"], 1e-5, 1e-5);
    // The clamp's velocity is constant: a later release only shifts the dissipated heat.
    check_against_differences(&sc, &["protocol.release"], &["q_pde"], 1e-5, 1e-5);
}

#[test]
fn unsupported_paths_and_methods_are_named() {
    let sc = shipped("quick-release");
    let e = run(&sc, &["muscle.closure.kappa"], &Control::default()).unwrap_err().to_string();
    assert!(e.contains("muscle.closure.kappa"), "{e}");
    let e = run(&sc, &["output.rate"], &Control::default()).unwrap_err().to_string();
    assert!(e.starts_with("sensitivity with respect to output.rate: not a differentiable parameter"), "{e}");
    let bdf = sc.with("solver.method", "bdf").unwrap();
    let e = run(&bdf, &["muscle.f_ae_max"], &Control::default()).unwrap_err().to_string();
    assert!(e.starts_with("solver.method = \"bdf\": runs with sensitivities integrate"), "{e}");
    let gear = shipped("gearing-median-piglet");
    let e = run(&gear, &["muscle.f_ae_max"], &Control::default()).unwrap_err().to_string();
    assert!(e.contains("muscle.closure.kappa = ") && e.contains("gearing closure"), "{e}");
}

/// The state-only error test takes fewer steps and still gives the derivatives to the
/// tolerance (at rtol 1e-11).
#[test]
fn state_only_error_control_takes_fewer_steps_for_the_same_derivatives() {
    let sc = tight(&shipped("scenarios/guenther2007/concentric-400.json"));
    let dirs = directions(&["muscle.f_ae_max", "muscle.serial.stiffness", "protocol.mass"], &sc).unwrap();
    let full = run_with(&sc, &dirs, &Control::default(), ErrorControl::Full).unwrap();
    let state = run_with(&sc, &dirs, &Control::default(), ErrorControl::State).unwrap();
    assert!(state.steps < full.steps, "{} vs {} steps", state.steps, full.steps);
    let v = Sensitivities::column("v_m").unwrap();
    for (k, d) in dirs.iter().enumerate() {
        let (a, b) = (full.derivative_series(k, v), state.derivative_series(k, v));
        let big = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let err = a.iter().zip(&b).fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(err < 1e-6 * big, "{}: {err:e} vs {big:e}", d.name);
    }
}

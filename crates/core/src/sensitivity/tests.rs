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
        "gearing-median-piglet",
        "quick-release-serial-damping",
        "eccentric-stretch",
        "quick-release-ringing",
        "se-loading-unloading",
    ];
    let extra = [
        // The gearing closure through a release and a clamp, with a PEE; the serial
        // damper in a force clamp; the eccentric branch with a PEE.
        ("quick-release", GEARING),
        ("isotonic-clamp", GEARING),
        ("passive-stretch-pee", GEARING),
        ("isotonic-clamp", r#"muscle.serial_damping={"d_se_max":800,"r_se":0.1}"#),
        ("passive-stretch-pee", r#"muscle.eccentric={"force_ratio":1.6}"#),
        ("isometric-tetanus", r#"activation={"type":"ramps","points":[[0.01,0],[0.05,1],[0.2,0.5]]}"#),
    ];
    let scenarios = names
        .iter()
        .map(|n| (n.to_string(), shipped(n)))
        .chain(extra.iter().map(|(n, set)| (format!("{n} with {set}"), shipped(n).with_sets(&[set]).unwrap())));
    for (name, sc) in scenarios {
        let p = Problem::new(&sc).unwrap();
        let zero = |_: Field| Vec::new();
        let lp = Lifted::<f64>::new(&p, &sc, &zero);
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
                let s = snapshot(&lp, ph, &lp.phase(ph), t, &y);
                let mut dg = vec![0.0; y.len()];
                derivative(&lp, &ph.layout, &s, &mut dg);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&dy), bits(&dg), "{name} at t = {t}: {dy:?} vs {dg:?}");
                let f = p.snapshot(ph, t, &y);
                assert_eq!(
                    [f.f_m, f.v_m, f.l_ae, f.f_pde, f.d_pde, f.q, f.f_ae, f.f_se, f.v_se, f.d_se, f.f_pee]
                        .map(f64::to_bits),
                    [s.f_m, s.v_m, s.l_ae, s.f_pde, s.d_pde, s.q, s.f_ae, s.f_se, s.v_se, s.d_se, s.f_pee]
                        .map(f64::to_bits),
                    "{name}"
                );
                checked += 1;
            }
        }
        assert!(checked >= 5, "{name}: {checked} states");
    }
}

const GEARING: &str = r#"muscle.closure={"type":"gearing","kappa":0.2}"#;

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
            "f_sde" => s.state.f_sde,
            "q_pde" => s.q_pde,
            "p_se" => s.p_se,
            "p_sde" => s.p_sde,
            "p_pee" => s.p_pee,
            "e_se" => s.e_se,
            "e_pee" => s.e_pee,
            "w_m" => s.w_m,
            "q_sde" => s.q_sde,
            "q_events" => s.q_events,
            "residual" => s.residual,
            "enthalpy_rate" => s.enthalpy_rate,
            "ae_rate" => s.ae_rate,
            other => panic!("{other}"),
        })
        .collect()
}

/// Max-norm error of the sensitivity against central differences, relative to the
/// largest entry of the difference.
fn check_against_differences(sc: &Scenario, paths: &[&str], cols: &[&str], h_rel: f64, tol: f64) {
    check_with_defaults(sc, paths, &[], cols, h_rel, tol);
}

/// [`check_against_differences`] where some paths are absent from the scenario (their
/// checked value is a default, given in `defaults`).
fn check_with_defaults(sc: &Scenario, paths: &[&str], defaults: &[(&str, f64)], cols: &[&str], h_rel: f64, tol: f64) {
    let sens = run(sc, paths, &Control::default()).unwrap();
    for (k, path) in paths.iter().enumerate() {
        let given = sc.resolved().pointer(&format!("/{}", path.replace('.', "/"))).and_then(|v| v.as_f64());
        let v0 = given.or_else(|| defaults.iter().find(|(p, _)| p == path).map(|(_, v)| *v)).unwrap();
        let h = h_rel * v0.abs();
        let up = sc.with(path, v0 + h).unwrap();
        let down = sc.with(path, v0 - h).unwrap();
        for col in cols {
            let c = sens.column(col).unwrap();
            let (a, b) = (column_of_run(&up, col), column_of_run(&down, col));
            let fd: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (x - y) / (2.0 * h)).collect();
            let mut s = sens.derivative_series(k, c);
            assert_eq!(fd.len(), s.len(), "{path}");
            let mut fd = fd;
            let time = ["protocol.release", "protocol.start", "protocol.stop"].contains(path)
                || (path.ends_with(".0") && (path.contains(".steps.") || path.contains(".points.")));
            if time {
                // A grid point within h of a moving stop time sees the jump itself in the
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
            let worst = fd
                .iter()
                .zip(&s)
                .enumerate()
                .max_by(|a, b| (a.1 .0 - a.1 .1).abs().total_cmp(&(b.1 .0 - b.1 .1).abs()))
                .map(|(i, (x, y))| (sens.t[i], *x, *y));
            assert!(
                err <= tol * big,
                "d {col} / d {path}: error {err:e} vs largest {big:e} (worst at t, fd, sens: {worst:?})"
            );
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
fn unsupported_paths_are_named() {
    let sc = shipped("quick-release");
    let e = run(&sc, &["muscle.closure.kappa"], &Control::default()).unwrap_err().to_string();
    assert!(e.starts_with("sensitivity with respect to muscle.closure.kappa: not a differentiable parameter"), "{e}");
    let e = run(&sc, &["output.rate"], &Control::default()).unwrap_err().to_string();
    assert!(e.starts_with("sensitivity with respect to output.rate: not a differentiable parameter"), "{e}");
    let e = run(&sc, &["muscle.serial_damping.d_se_max"], &Control::default()).unwrap_err().to_string();
    assert!(e.contains("muscle.serial_damping.d_se_max: not a differentiable parameter"), "{e}");
    let hatze = shipped("isometric-tetanus-hatze");
    let e = run(&hatze, &["activation_dynamics.tau_act"], &Control::default()).unwrap_err().to_string();
    assert!(e.contains("parameters of hatze dynamics: m, c, eta, k, q0, nu, l_opt"), "{e}");
}

/// The sensitivity run integrates with its own dopri5 whatever `solver.method` says: the
/// same derivatives under `bdf` as under `auto`.
#[test]
fn solver_method_does_not_change_the_derivatives() {
    let sc = shipped("quick-release");
    let bdf = sc.with("solver.method", "bdf").unwrap();
    let (a, b) = (
        run(&sc, &["muscle.f_ae_max"], &Control::default()).unwrap(),
        run(&bdf, &["muscle.f_ae_max"], &Control::default()).unwrap(),
    );
    assert_eq!(a.derivatives, b.derivatives);
    assert!(a.derivatives.iter().any(|d| *d != 0.0));
}

/// The gearing closure (Eqs. 6-11): an isovelocity ramp, a quick release against a mass
/// and an isotonic clamp (where `dl_M/dt` comes from Eq. 11 and the SE keeps its length
/// through the clamp).
#[test]
fn gearing_derivatives_match_central_differences() {
    let sc = tight(&shipped("gearing-median-piglet"));
    let paths = ["muscle.closure.kappa", "muscle.f_ae_max", "muscle.d_pde_max", "muscle.r_pde"];
    check_against_differences(&sc, &paths, &["f_m", "q_pde"], 1e-5, 1e-5);
    // Under kinematic gearing `dl_SE/dt = kappa · dl_M/dt` involves no Hill parameter.
    check_against_differences(&sc, &["muscle.closure.kappa", "protocol.velocity"], &["l_se"], 1e-5, 1e-5);
    let sc = tight(&shipped("quick-release").with_sets(&[GEARING]).unwrap());
    check_against_differences(&sc, &["muscle.closure.kappa", "protocol.mass"], &["f_m", "v_m"], 1e-5, 1e-5);
    // The force falls with a time constant of about m / D_PDE = 0.5 ms after the release:
    // the differences need a finer step there (at 1e-5 · t_R their error is 1.2e-5).
    check_against_differences(&sc, &["protocol.release"], &["f_m", "v_m"], 1e-6, 1e-5);
    let sc = tight(&shipped("isotonic-clamp").with_sets(&[GEARING]).unwrap());
    check_against_differences(&sc, &["muscle.closure.kappa", "protocol.force"], &["v_m", "l_se"], 1e-5, 1e-5);
}

/// The serial damper's quadratic (against a mass, and in a clamp) and the eccentric
/// branch (a stretch of the active muscle, whose floor is relative to `D_PDE,max`).
#[test]
fn serial_damping_and_eccentric_derivatives_match_central_differences() {
    // At full activation on the plateau `d_SE(F_AE) = d_SE,max` whatever `R_SE`: half activation.
    let sc = tight(&shipped("quick-release-serial-damping").with_sets(&["activation=0.5"]).unwrap());
    let paths = ["muscle.serial_damping.d_se_max", "muscle.serial_damping.r_se", "muscle.f_ae_max", "muscle.r_pde"];
    check_against_differences(&sc, &paths, &["f_m", "v_m"], 1e-5, 1e-5);
    let sc =
        tight(&shipped("isotonic-clamp").with_sets(&[r#"muscle.serial_damping={"d_se_max":800,"r_se":0.1}"#]).unwrap());
    check_against_differences(&sc, &["muscle.serial_damping.d_se_max", "protocol.force"], &["v_m", "l_se"], 1e-5, 1e-5);
    // A floor of 100 N·s/m, which the stretch at 0.3 m/s reaches (the default 1 N·s/m
    // acts only far faster).
    // The floor's kink (Eq. of `EccentricDamping::coefficient`) leaves the plain runs an
    // error of about 1e-9 N at rtol 1e-11: the differences need rtol 1e-13.
    let sc = shipped("eccentric-stretch")
        .with_sets(&["muscle.eccentric.damping_floor=0.1", "solver.rtol=1e-13", "solver.atol=1e-16"])
        .unwrap();
    let paths = [
        "muscle.eccentric.force_ratio",
        "muscle.eccentric.slope_ratio",
        "muscle.eccentric.damping_floor",
        "muscle.d_pde_max",
    ];
    check_against_differences(&sc, &paths, &["f_m"], 1e-5, 1e-5);
    // The heat integrates the kink: its differences carry the plain runs' noise (1e-5 of
    // the derivative at a step of 1e-5) and need a coarser step; the sensitivities agree
    // with themselves at rtol 1e-11 and 1e-13 to 3e-9.
    check_against_differences(&sc, &paths, &["q_pde"], 1e-4, 1e-5);
}

/// Hatze's calcium model, whose `l_opt` is the bell curve's unless given: the derivative
/// with respect to `muscle.force_length.l_opt` moves both.
#[test]
fn hatze_derivatives_match_central_differences() {
    let sc = tight(&shipped("isometric-tetanus-hatze"));
    let paths = [
        "activation_dynamics.m",
        "activation_dynamics.nu",
        "activation_dynamics.k",
        "activation_dynamics.l_opt",
        "activation_dynamics.q0",
    ];
    let defaults = [
        ("activation_dynamics.m", 11.3),
        ("activation_dynamics.nu", 3.0),
        ("activation_dynamics.k", 2.9),
        ("activation_dynamics.l_opt", 0.05),
        ("activation_dynamics.q0", 0.005),
    ];
    check_with_defaults(&sc, &paths, &defaults, &["f_m", "l_se"], 1e-5, 1e-5);
    check_against_differences(&sc, &["muscle.force_length.l_opt"], &["f_m"], 1e-6, 1e-5);
}

/// Protocol times and sizes: the ramp's start and stop, a length step's time and size
/// (the SE takes the step whole, and a later step moves the jump).
#[test]
fn protocol_time_derivatives_match_central_differences() {
    let sc = tight(&shipped("isovelocity-ramp"));
    let mut paths = vec!["protocol.start", "protocol.velocity"];
    if sc.resolved().pointer("/protocol/stop").is_some() {
        paths.push("protocol.stop");
    }
    check_against_differences(&sc, &paths, &["f_m", "l_se", "q_pde"], 1e-5, 1e-5);
    let sc = tight(&shipped("length-steps"));
    check_against_differences(
        &sc,
        &["protocol.steps.0.0", "protocol.steps.0.1", "protocol.steps.1.0"],
        &["f_m", "l_se"],
        1e-5,
        1e-5,
    );
}

/// The input signal: the onset and offset times and the level of an excitation step
/// (first-order dynamics), the kinks of a prescribed ramp, a constant activation.
#[test]
fn input_signal_derivatives_match_central_differences() {
    // A level of 0.8, so that it can move both ways inside [0, 1].
    let sc =
        tight(&shipped("scenarios/guenther2007/isometric-091.json").with_sets(&["excitation.points.1.1=0.8"]).unwrap());
    check_against_differences(
        &sc,
        &["excitation.points.1.0", "excitation.points.1.1", "excitation.points.2.0"],
        &["f_m"],
        1e-5,
        1e-5,
    );
    let ramps = r#"activation={"type":"ramps","points":[[0.01,0],[0.05,0.9],[0.2,0.5]]}"#;
    let sc = tight(&shipped("isometric-tetanus").with_sets(&[ramps]).unwrap());
    check_against_differences(
        &sc,
        &["activation.points.1.0", "activation.points.1.1", "activation.points.2.0"],
        &["f_m", "q_pde"],
        1e-5,
        1e-5,
    );
    let sc = tight(&shipped("quick-release").with_sets(&["activation=0.8"]).unwrap());
    check_against_differences(&sc, &["activation"], &["f_m", "v_m"], 1e-5, 1e-5);
}

/// A time that moves a stop coinciding with another, or at t = 0, is refused.
#[test]
fn moving_a_shared_or_initial_stop_time_is_refused() {
    let sc =
        shipped("isometric-tetanus").with_sets(&[r#"activation={"type":"steps","points":[[0,0],[0.1,1]]}"#]).unwrap();
    let e = run(&sc, &["activation.points.0.0"], &Control::default()).unwrap_err().to_string();
    assert!(e.contains("activation.points.0.0: 0 s: a stop time at or before t = 0"), "{e}");
    let sc = shipped("quick-release").with_sets(&[r#"activation={"type":"steps","points":[[0,0],[0.2,1]]}"#]).unwrap();
    let e = run(&sc, &["protocol.release"], &Control::default()).unwrap_err().to_string();
    assert!(e.contains("protocol.release: 0.2 s coincides with activation.points.1.0"), "{e}");
}

/// The energy columns: the recoil's work and loss at an isotonic release and the length
/// steps' work (events), the SE energy and power (a state under gearing), the serial
/// damper's force and heat, the PEE's energy and power, the enthalpy rates; the energy
/// balance's residual stays zero to the tolerance, and so does its derivative.
#[test]
fn energy_columns_match_central_differences() {
    let sc = tight(&shipped("isotonic-clamp"));
    check_against_differences(
        &sc,
        &["protocol.force", "muscle.serial.stiffness"],
        &["w_m", "q_events", "e_se"],
        1e-5,
        1e-5,
    );
    // A later release of the steady muscle only shifts the clamp's work (the recoil's
    // loss and the rates stay); the rates do not depend on the SE under the clamp.
    check_against_differences(&sc, &["protocol.release"], &["w_m"], 1e-5, 1e-5);
    check_against_differences(&sc, &["protocol.force"], &["enthalpy_rate", "ae_rate"], 1e-5, 1e-5);
    let sc = tight(&shipped("length-steps"));
    check_against_differences(
        &sc,
        &["protocol.steps.0.1", "protocol.steps.1.0", "muscle.serial.stiffness"],
        &["w_m", "e_se"],
        1e-5,
        1e-5,
    );
    let sc = tight(&shipped("quick-release").with_sets(&[GEARING]).unwrap());
    check_against_differences(&sc, &["muscle.closure.kappa", "protocol.mass"], &["e_se", "p_se", "w_m"], 1e-5, 1e-5);
    let sc = tight(&shipped("quick-release-serial-damping").with_sets(&["activation=0.5"]).unwrap());
    check_against_differences(&sc, &["muscle.serial_damping.d_se_max"], &["f_sde", "p_sde", "q_sde"], 1e-5, 1e-5);
    let sc = tight(&shipped("passive-stretch-pee"));
    let pee: Vec<String> = ["stiffness", "slack_length"].iter().map(|k| format!("muscle.parallel.{k}")).collect();
    let pee: Vec<&str> = pee.iter().map(String::as_str).collect();
    check_against_differences(&sc, &pee, &["e_pee", "p_pee"], 1e-5, 1e-5);
    // The residual: zero to the tolerance, its derivatives too (relative to W_M's).
    for name in ["isotonic-clamp", "length-steps", "passive-stretch-pee"] {
        let sc = tight(&shipped(name));
        let path = if name == "passive-stretch-pee" { "muscle.parallel.stiffness" } else { "muscle.serial.stiffness" };
        let s = run(&sc, &[path], &Control::default()).unwrap();
        let (w, r) = (s.column("w_m").unwrap(), s.column("residual").unwrap());
        let big = s.derivative_series(0, w).iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let worst = s.derivative_series(0, r).iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        assert!(big > 0.0 && worst <= 1e-6 * big, "{name}: d residual {worst:e} vs d W_M {big:e}");
    }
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
    let v = full.column("v_m").unwrap();
    for (k, d) in dirs.iter().enumerate() {
        let (a, b) = (full.derivative_series(k, v), state.derivative_series(k, v));
        let big = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let err = a.iter().zip(&b).fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(err < 1e-6 * big, "{}: {err:e} vs {big:e}", d.name);
    }
}

/// A run for some columns gives exactly those columns of the full run; an unknown column
/// is refused by name.
#[test]
fn a_run_for_some_columns_gives_the_full_runs_numbers() {
    let sc = shipped("quick-release");
    let dirs = directions(&["muscle.f_ae_max", "protocol.mass"], &sc).unwrap();
    let full = run_with(&sc, &dirs, &Control::default(), ErrorControl::State).unwrap();
    let some = run_columns(&sc, &dirs, &Control::default(), ErrorControl::State, &["v_m", "w_m"]).unwrap();
    assert_eq!(some.columns, ["v_m", "w_m"]);
    assert_eq!(full.columns.len(), COLUMNS.len());
    for name in ["v_m", "w_m"] {
        let (a, b) = (full.column(name).unwrap(), some.column(name).unwrap());
        assert_eq!(full.series(a), some.series(b), "{name}");
        for k in 0..2 {
            assert_eq!(full.derivative_series(k, a), some.derivative_series(k, b), "{name}");
        }
    }
    assert_eq!(some.column("f_m"), None);
    let e = run_columns(&sc, &dirs, &Control::default(), ErrorControl::State, &["F_M"]).unwrap_err().to_string();
    assert!(e.starts_with("column \"F_M\": not a column of a run with sensitivities (q, u,"), "{e}");
}

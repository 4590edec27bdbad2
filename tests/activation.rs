//! Activation dynamics (issue 9): excitation `u(t)` drives activation `q` through
//!
//! * first order, `dq/dt = (max(u, q_min) - q) · (u/tau_act + (1 - u)/tau_deact)`:
//!   for a constant `u` a linear ODE, so each excitation step starts an exponential towards
//!   `max(u, q_min)` with rate `u/tau_act + (1 - u)/tau_deact` (`1/tau_act` at u = 1,
//!   `1/tau_deact` at u = 0);
//! * Hatze's calcium model as used by Haeufle et al. (2014): `dgamma/dt = m · (u - gamma)`
//!   and `q = (q0 + (rho·gamma)^nu) / (1 + (rho·gamma)^nu)`,
//!   `rho = c·eta · (k - 1)/(k - l_AE/l_opt) · l_AE/l_opt`, whose steady state at constant
//!   `u` is `gamma = u`, so `q = q(u, l_AE)` in closed form.
//!
//! Expected values are these closed forms, evaluated independently of the simulator.

use crate::common::*;

use serde_json::{json, Value};

/// Piecewise closed form of first-order activation for piecewise-constant excitation
/// `steps` (`[t, u]`, the first at t = 0), starting from `q_start` (default: the steady
/// state at `u(0)`).
fn first_order_exact(
    steps: &[(f64, f64)],
    tau_act: f64,
    tau_deact: f64,
    q_min: f64,
    q_start: Option<f64>,
    t: f64,
) -> f64 {
    let mut q = q_start.unwrap_or(steps[0].1.max(q_min));
    for (i, &(t0, u)) in steps.iter().enumerate() {
        if t < t0 {
            break;
        }
        let t1 = steps.get(i + 1).map_or(f64::INFINITY, |s| s.0).min(t);
        let target = u.max(q_min);
        let rate = u / tau_act + (1.0 - u) / tau_deact;
        q = target + (q - target) * (-(t1 - t0) * rate).exp();
    }
    q
}

/// Guards the rise and fall time constants: the shipped first-order tetanus, run by the
/// CLI, must follow `q = 1 - (1 - q_min)·e^(-(t - 0.05)/tau_act)` after the excitation step
/// at 50 ms and `q = q_min + (q(0.35) - q_min)·e^(-(t - 0.35)/tau_deact)` after the
/// excitation stops at 350 ms, sample by sample; the time constants measured from the
/// output (log-slope of the distance to the target) must be tau_act and tau_deact.
#[test]
fn first_order_activation_rises_and_falls_with_its_two_time_constants() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let path = scenario("isometric-tetanus-first-order.json");
    let o = sedof(dir.path(), &["run", path.to_str().unwrap(), "--csv", csv.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let d = &v["activation_dynamics"];
    let (tau_act, tau_deact, q_min) =
        (d["tau_act"].as_f64().unwrap(), d["tau_deact"].as_f64().unwrap(), d["q_min"].as_f64().unwrap());
    let steps: Vec<(f64, f64)> = v["excitation"]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect();
    assert_eq!(steps, [(0.0, 0.0), (0.05, 1.0), (0.35, 0.0)]);

    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').map(bare).collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (it, iq, iu, ifae) = (col("t"), col("q"), col("u"), col("f_ae"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect()).collect();
    let mut worst: f64 = 0.0;
    for r in &rows {
        let q = first_order_exact(&steps, tau_act, tau_deact, q_min, None, r[it]);
        worst = worst.max((r[iq] - q).abs());
        // Plateau force-length: F_AE = q · F_AE,max.
        assert!((r[ifae] - 30.0 * r[iq]).abs() < 1e-9, "t = {}", r[it]);
        let u = steps.iter().rev().find(|s| s.0 <= r[it]).unwrap().1;
        assert_eq!(r[iu], u, "t = {}", r[it]);
    }
    eprintln!("first order: max |q - closed form| = {worst:e}");
    assert!(worst < 1e-7, "max |q - closed form| = {worst:e}");

    // Time constants from the output: tau = (t2 - t1) / ln(d(t1) / d(t2)), d = |target - q|.
    let at = |t: f64| rows.iter().find(|r| (r[it] - t).abs() < 1e-9).unwrap()[iq];
    let tau_rise = (0.08 - 0.06) / ((1.0 - at(0.06)) / (1.0 - at(0.08))).ln();
    let tau_fall = (0.45 - 0.37) / ((at(0.37) - q_min) / (at(0.45) - q_min)).ln();
    eprintln!("measured tau_act = {tau_rise} s, tau_deact = {tau_fall} s");
    assert!((tau_rise / tau_act - 1.0).abs() < 1e-4, "rise time constant {tau_rise}");
    assert!((tau_fall / tau_deact - 1.0).abs() < 1e-4, "fall time constant {tau_fall}");
}

/// Intermediate excitation mixes the two rates (`u/tau_act + (1 - u)/tau_deact`), and a
/// falling excitation below `q_min` stops at `q_min`. An explicit `initial` activation is
/// honoured.
#[test]
fn first_order_activation_at_intermediate_excitation_and_minimum() {
    let steps = [(0.0, 0.2), (0.02, 0.5), (0.1, 0.0), (0.2, 0.8)];
    let (tau_act, tau_deact, q_min) = (0.015, 0.05, 0.05);
    let v = json!({
        "name": "first-order-mixed", "duration": 0.3,
        "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.01,
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
        "excitation": {"type": "steps", "points": steps.iter().map(|s| [s.0, s.1]).collect::<Vec<_>>()},
        "activation_dynamics": {"type": "first_order", "tau_act": tau_act, "tau_deact": tau_deact,
                                "q_min": q_min, "initial": 0.6},
        "protocol": {"type": "isometric", "length": 0.06},
        "output": {"rate": 2000}
    });
    let samples = run_samples(&v);
    // From q(0) = 0.6 instead of the steady state at u(0) = 0.2.
    let exact = |t: f64| first_order_exact(&steps, tau_act, tau_deact, q_min, Some(0.6), t);
    let worst = samples.iter().map(|s| (s.state.q - exact(s.state.t)).abs()).fold(0.0, f64::max);
    eprintln!("first order (mixed rates, q_min, initial): max |q - closed form| = {worst:e}");
    assert!(worst < 1e-7, "{worst:e}");
    // During u = 0 the activation approaches q_min = 0.05, not 0.
    let q_end_of_rest = samples.iter().find(|s| (s.state.t - 0.2).abs() < 1e-9).unwrap().state.act_state;
    assert!(q_end_of_rest > q_min && q_end_of_rest < q_min + 0.1);
    assert!((samples[0].state.q - 0.6).abs() < 1e-15);
}

const L_OPT: f64 = 0.05;

/// The asymmetric bell of Haeufle et al. (2014), written out here independently.
fn bell(l: f64) -> f64 {
    let (w, e) = if l < L_OPT { (0.35, 3.0) } else { (0.35, 1.5) };
    (-(((l / L_OPT - 1.0) / w).abs()).powf(e)).exp()
}

/// Hatze's steady activation `q(u, l_AE)` with the Haeufle et al. (2014) parameters.
fn hatze_q(u: f64, l_ae: f64) -> f64 {
    let (c, eta, k, q0, nu) = (1.37e-4, 5.27e4, 2.9, 0.005, 3.0);
    let x = l_ae / L_OPT;
    let rho = c * eta * (k - 1.0) / (k - x) * x;
    let p = (rho * u).powf(nu);
    (q0 + p) / (1.0 + p)
}

/// Guards the Hatze model's length dependence and its calcium dynamics. Isometric runs
/// at four muscle lengths (AE from about 0.7 to 1.3 optimal lengths), excitation stepped
/// from 0 to 0.15 (submaximal, where the length dependence is strong) at 10 ms:
///
/// * `gamma(t) = u · (1 - e^(-m (t - 0.01)))` at every sample (a linear ODE);
/// * after 1.6 s (`e^(-m t)` ~ 1e-8) the run sits at the isometric equilibrium
///   `k_SE (l_SE - slack) = q(u, l_AE) · F_AE,max · f_L(l_AE)` with q from the closed form,
///   solved here by bisection.
#[test]
fn hatze_steady_state_equals_its_closed_form_at_several_lengths() {
    let (u, m, f_max, k_se, slack) = (0.15, 11.3, 30.0, 30000.0, 0.01);
    let mut finals = Vec::new();
    for l_m in [0.045, 0.055, 0.065, 0.075] {
        let v = json!({
            "name": "hatze-steady", "duration": 1.6,
            "muscle": {"f_ae_max": f_max, "d_pde_max": 1000.0, "r_pde": 0.01,
                       "force_length": {"law": "bell", "l_opt": L_OPT,
                                        "ascending": {"width": 0.35, "exponent": 3.0},
                                        "descending": {"width": 0.35, "exponent": 1.5}},
                       "serial": {"law": "linear", "slack_length": slack, "stiffness": k_se}},
            "excitation": {"type": "steps", "points": [[0.0, 0.0], [0.01, u]]},
            "activation_dynamics": {"type": "hatze"},
            "protocol": {"type": "isometric", "length": l_m},
            "output": {"rate": 200}
        });
        let samples = run_samples(&v);
        let worst_gamma = samples
            .iter()
            .map(|s| {
                let g = if s.state.t < 0.01 { 0.0 } else { u * (1.0 - (-m * (s.state.t - 0.01)).exp()) };
                (s.state.act_state - g).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst_gamma < 1e-8, "l_M = {l_m}: gamma deviates by {worst_gamma:e}");
        // Independent equilibrium.
        let g = |l_se: f64| k_se * (l_se - slack) - hatze_q(u, l_m - l_se) * f_max * bell(l_m - l_se);
        let (mut lo, mut hi) = (slack, slack + f_max / k_se);
        assert!(g(lo) < 0.0 && g(hi) > 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) < 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let l_se = 0.5 * (lo + hi);
        let q = hatze_q(u, l_m - l_se);
        let f = k_se * (l_se - slack);
        let last = samples.last().unwrap().state;
        eprintln!(
            "l_M = {l_m}: l_AE/l_opt = {:.4}, q = {:.8} (closed form {q:.8}), F_M = {:.6} N (closed form {f:.6} N)",
            last.l_ae / L_OPT,
            last.q,
            last.f_m
        );
        assert!((last.q - q).abs() < 1e-6, "l_M = {l_m}: q = {} vs {q}", last.q);
        assert!((last.l_se - l_se).abs() < 1e-9, "l_M = {l_m}: l_SE = {} vs {l_se}", last.l_se);
        assert!((last.f_m - f).abs() < 3e-5, "l_M = {l_m}: F_M = {} vs {f}", last.f_m);
        finals.push(q);
    }
    // The length dependence is real here (longer AE, more activation at the same u), so a
    // length-blind q could not pass the checks above.
    assert!(finals.windows(2).all(|w| w[1] > w[0]), "{finals:?}");
    assert!(finals[3] - finals[0] > 0.3, "{finals:?}");
}

/// Hatze's rho has a pole at `l_AE / l_opt = k`: a start beyond it is invalid input (exit
/// 2) with a message that names the rule.
#[test]
fn hatze_outside_its_length_range_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(scenario("isometric-tetanus-hatze.json")).unwrap()).unwrap();
    v["protocol"]["length"] = json!(0.16); // l_AE ≈ 0.15 m = 3 l_opt > k · l_opt
    let path = dir.path().join("far.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let o = sedof(dir.path(), &["run", path.to_str().unwrap(), "--csv", "out.csv"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("l_AE / l_opt") && err.contains("k = 2.9"), "{err}");
    assert!(!dir.path().join("out.csv").exists());
}

/// The shipped Hatze tetanus: at rest q = q0, at the end of the excitation plateau the
/// closed-form steady state `q(1, l_AE)`, and after the excitation stops the calcium level
/// decays as `e^(-m t)`.
#[test]
fn shipped_hatze_tetanus_reaches_and_leaves_its_plateau() {
    let (f_max, k_se, slack, m) = (30.0, 30000.0, 0.01, 11.3);
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(scenario("isometric-tetanus-hatze.json")).unwrap()).unwrap();
    v["output"] = json!({"rate": 1000});
    let samples = run_samples(&v);
    let at = |t: f64| samples.iter().find(|s| (s.state.t - t).abs() < 1e-9).unwrap().state;
    let rest = at(0.0);
    assert!((rest.q - 0.005).abs() < 1e-12, "resting activation {}", rest.q);
    // 550 ms of excitation: gamma = 1 - e^(-m · 0.55) = 1 - 2e-3, not yet steady; compare
    // with the closed form at that gamma.
    let s = at(0.6);
    let gamma = 1.0 - (-m * 0.55f64).exp();
    assert!((s.act_state - gamma).abs() < 1e-8);
    let x = s.l_ae / L_OPT;
    let rho = 1.37e-4 * 5.27e4 * 1.9 / (2.9 - x) * x;
    let p = (rho * gamma).powi(3);
    assert!((s.q - (0.005 + p) / (1.0 + p)).abs() < 1e-9);
    assert!(s.q > 0.99 && (s.f_m - k_se * (s.l_se - slack)).abs() < 1e-9);
    assert!(s.f_m > 0.95 * f_max * bell(s.l_ae) * hatze_q(1.0, s.l_ae));
    let end = at(1.0);
    assert!((end.act_state - gamma * (-m * 0.4f64).exp()).abs() < 1e-8);
    assert!(end.f_m < 0.2 * s.f_m);
}

//! Issue 34, item 1: isometric fits of a model that rests above zero force are unbiased.
//!
//! First-order activation holds `q_min · F_AE,max` before the stimulus, Hatze's calcium
//! model `q0 · F_AE,max · f_L`; the record, like a measured one, carries a passive offset
//! before the stimulus, which the comparison removes as the record's baseline. Before the
//! fix only the record's baseline was removed, so the model's resting force stayed in the
//! residuals and the fit bent `f_ae_max` and the time constants to absorb it (29.72 ±
//! 0.007 N for a truth of 30 with `q_min = 0.01`, 41 standard errors off). The records
//! here are made by the simulator itself plus seeded Gaussian noise: every parameter must
//! come back within three of its standard errors.

use sedof_experiments::data::{Dataset, Kind};
use sedof_experiments::fit::{fit, value_at, with_params, Case, FitOptions, Param};
use sedof_experiments::sim::simulate;
use serde_json::{json, Value};

/// Noise of the synthetic force records in N (the audit used 0.05 N).
const NOISE: f64 = 0.05;
/// A passive force in the record before (and after) the stimulus, in N.
const PASSIVE: f64 = 0.8;

/// Standard normal deviates from a seeded xorshift generator (Box-Muller).
struct Gauss(u64);

impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// A record made from `truth` (the scenario with the true values): the force every 2 ms
/// from 0 to the end, plus the passive offset and the noise.
fn record(truth: &Value, seed: u64) -> Dataset {
    let trace = simulate(truth, &Default::default()).unwrap();
    let mut g = Gauss(seed);
    let points = trace
        .points
        .iter()
        .filter(|p| ((p.t / 0.002).round() * 0.002 - p.t).abs() < 1e-9)
        .map(|p| (p.t, p.f_m + PASSIVE + NOISE * g.next()))
        .collect();
    Dataset { path: "33_isometric_piglet_guenther100.dat".into(), kind: Kind::Isometric, label: None, points }
}

/// Fits `paths` from `start` (the true values are `truth`'s) and checks each estimate.
fn recovers(base: &Value, paths: &[&str], truth: &[f64], start: &[f64], seed: u64) {
    let params: Vec<Param> = paths
        .iter()
        .zip(start)
        .map(|(p, &s)| {
            let (lower, upper) = Param::default_bounds(p, value_at(base, p).unwrap());
            Param { path: p.to_string(), start: s, lower, upper }
        })
        .collect();
    let truth_scenario = with_params(base, &params, truth).unwrap();
    let data = record(&truth_scenario, seed);
    let cases = [Case { scenario: base.clone(), data, lift_off: false }];
    let r = fit(&cases, &params, &FitOptions { threads: 2, ..FitOptions::default() }).unwrap();
    assert!(r.converged, "{}", r.stop);
    for (p, t) in r.params.iter().zip(truth) {
        let se = p.std_error.expect("a standard error");
        println!("{}: {:.6e} ± {se:.3e} (truth {t})", p.param.path, p.value);
        assert!((p.value - t).abs() < 3.0 * se, "{}: {} ± {se} vs the true {t}", p.param.path, p.value);
    }
    // The residuals are the noise alone: the passive offset and the resting force are gone.
    let rms = r.after[0].rms;
    assert!((rms / NOISE - 1.0).abs() < 0.2, "residual RMS {rms} vs the noise {NOISE}");
}

#[test]
fn first_order_activation_with_q_min_is_fitted_without_bias() {
    let base = json!({
        "name": "rest-first-order", "duration": 0.4, "output": {"rate": 1000},
        "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
        "excitation": {"type": "steps", "points": [[0.0, 0.0], [0.05, 1.0], [0.25, 0.0]]},
        "activation_dynamics": {"type": "first_order", "tau_act": 0.01, "tau_deact": 0.04, "q_min": 0.05},
        "protocol": {"type": "isometric", "length": 0.06}
    });
    let paths = ["activation_dynamics.tau_act", "activation_dynamics.tau_deact", "muscle.f_ae_max"];
    recovers(&base, &paths, &[0.01, 0.04, 30.0], &[0.015, 0.03, 26.0], 0x2545_f491_4f6c_dd1d);
}

#[test]
fn hatze_activation_with_q0_is_fitted_without_bias() {
    let base = json!({
        "name": "rest-hatze", "duration": 0.5, "output": {"rate": 1000},
        "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                   "force_length": {"law": "bell", "l_opt": 0.05,
                                    "ascending": {"width": 0.35, "exponent": 3.0},
                                    "descending": {"width": 0.35, "exponent": 1.5}},
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
        "excitation": {"type": "steps", "points": [[0.0, 0.0], [0.05, 1.0], [0.3, 0.0]]},
        "activation_dynamics": {"type": "hatze", "m": 11.3, "q0": 0.05},
        "protocol": {"type": "isometric", "length": 0.06}
    });
    let paths = ["activation_dynamics.m", "muscle.f_ae_max"];
    recovers(&base, &paths, &[11.3, 30.0], &[9.0, 26.0], 0x9e37_79b9_7f4a_7c15);
}

//! Synthetic recovery under the gearing closure (Eqs. 6-15): records made by the simulator
//! itself, plus seeded Gaussian noise, are fitted with `muscle.f_ae_max`,
//! `muscle.d_pde_max`, `muscle.closure.kappa` and `activation_dynamics.tau_act` free and
//! `muscle.r_pde` fixed. Every repeat must recover the true values within three of its
//! standard errors, and the standard errors must lie within a factor of two of the spread
//! of the estimates over the repeats (so they are neither optimistic nor pessimistic when
//! the residuals really are independent).

use sedof_experiments::data::{Dataset, Kind};
use sedof_experiments::fit::{fit, with_params, Case, FitOptions, Param};
use sedof_experiments::sim::simulate;
use serde_json::{json, Value};

const TRUE: [f64; 4] = [27.0, 1300.0, 0.25, 0.03];
const PATHS: [&str; 4] = ["muscle.f_ae_max", "muscle.d_pde_max", "muscle.closure.kappa", "activation_dynamics.tau_act"];
/// Noise of the synthetic velocity records in m/s.
const NOISE: f64 = 0.001;
const REPEATS: usize = 8;

/// Excitation on at 2 ms and a release at 20 ms, while the activation still rises,
/// against `mass` kg.
fn scenario(mass: f64) -> Value {
    json!({
        "name": "gearing-recovery", "duration": 0.06, "output": {"rate": 2000},
        "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.05,
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0},
                   "closure": {"type": "gearing", "kappa": 0.2}},
        "excitation": {"type": "steps", "points": [[0.0, 0.0], [0.002, 1.0]]},
        "activation_dynamics": {"type": "first_order", "tau_act": 0.04, "tau_deact": 0.04},
        "protocol": {"type": "inertial", "length": 0.06, "release": 0.02, "mass": mass}
    })
}

fn params() -> Vec<Param> {
    PATHS
        .iter()
        .map(|p| {
            let start = sedof_experiments::fit::value_at(&scenario(0.2), p).unwrap();
            let (lower, upper) = Param::default_bounds(p, start);
            Param { path: p.to_string(), start, lower, upper }
        })
        .collect()
}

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

/// The noise-free shortening velocity after release, every 0.5 ms for 40 ms.
fn clean(mass: f64) -> Vec<(f64, f64)> {
    let truth = with_params(&scenario(mass), &params(), &TRUE).unwrap();
    let trace = simulate(&truth, &Default::default()).unwrap();
    (1..=80)
        .map(|i| {
            let t = 0.0005 * i as f64;
            let p =
                trace.points.iter().min_by(|a, b| (a.t - 0.02 - t).abs().total_cmp(&(b.t - 0.02 - t).abs())).unwrap();
            assert!((p.t - 0.02 - t).abs() < 1e-9, "the output grid holds t = {t} after the release");
            (t, -p.v_m)
        })
        .collect()
}

#[test]
fn gearing_parameters_are_recovered_with_honest_standard_errors() {
    let masses = [0.2, 0.8];
    let curves: Vec<Vec<(f64, f64)>> = masses.iter().map(|&m| clean(m)).collect();
    let params = params();
    let mut gauss = Gauss(0x9e37_79b9_7f4a_7c15);
    let mut estimates = Vec::new();
    let mut errors = Vec::new();
    for _ in 0..REPEATS {
        let cases: Vec<Case> = masses
            .iter()
            .zip(&curves)
            .map(|(&m, c)| {
                let points = c.iter().map(|&(t, v)| (t, v + NOISE * gauss.next())).collect();
                let data = Dataset {
                    path: format!("c{}.dat", (m * 1000.0) as u32).into(),
                    kind: Kind::Concentric,
                    label: None,
                    points,
                };
                Case { scenario: scenario(m), data, lift_off: false }
            })
            .collect();
        let r = fit(&cases, &params, &FitOptions::default()).unwrap();
        assert!(r.converged, "{}", r.stop);
        let x: Vec<f64> = r.params.iter().map(|p| p.value).collect();
        let se: Vec<f64> = r.params.iter().map(|p| p.std_error.expect("a standard error")).collect();
        for (((path, x), se), truth) in PATHS.iter().zip(&x).zip(&se).zip(TRUE) {
            assert!((x - truth).abs() < 3.0 * se, "{path}: {x} ± {se} vs the true {truth}");
        }
        let rms = r.after.iter().map(|c| c.rms).sum::<f64>() / 2.0;
        assert!((rms / NOISE - 1.0).abs() < 0.3, "residual RMS {rms} vs the noise {NOISE}");
        estimates.push(x);
        errors.push(se);
    }
    for (k, path) in PATHS.iter().enumerate() {
        let mean = estimates.iter().map(|x| x[k]).sum::<f64>() / REPEATS as f64;
        let spread = (estimates.iter().map(|x| (x[k] - mean).powi(2)).sum::<f64>() / (REPEATS - 1) as f64).sqrt();
        let se = errors.iter().map(|e| e[k]).sum::<f64>() / REPEATS as f64;
        let ratio = se / spread;
        println!("{path}: mean {mean:.6e}, spread {spread:.3e}, mean standard error {se:.3e}, ratio {ratio:.2}");
        assert!((0.5..=2.0).contains(&ratio), "{path}: standard error {se} vs spread {spread}");
    }
}

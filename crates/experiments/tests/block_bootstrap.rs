//! Issue 34, item 4: the moving-block bootstrap of a fit's residuals.
//!
//! The records are made by the simulator itself plus seeded AR(1) noise (lag-1
//! correlation 0.7, as neighbouring points of a digitised curve are), so the Wald
//! standard errors, which assume independent residuals, are too small by about
//! `sqrt((1 + ρ)/(1 − ρ)) = 2.4`. Over repeated records, the bootstrap's standard errors
//! must match the real spread of the estimates and its 95 % intervals must cover the
//! truth about as often as they claim, where the Wald intervals do not. Kept cheap for CI:
//! two parameters of a 0.3 s isometric run, 16 records, 40 replicates each.

use sedof_experiments::bootstrap::Uncertainty;
use sedof_experiments::data::{Dataset, Kind};
use sedof_experiments::fit::{fit, value_at, with_params, Case, FitOptions, FitResult, Param};
use sedof_experiments::fit_report::to_json;
use sedof_experiments::sim::simulate;
use serde_json::{json, Value};

const PATHS: [&str; 2] = ["muscle.f_ae_max", "activation_dynamics.tau_act"];
const TRUE: [f64; 2] = [30.0, 0.02];
/// Marginal standard deviation of the noise in N, and its lag-1 correlation.
const NOISE: f64 = 0.05;
const RHO: f64 = 0.7;

fn scenario() -> Value {
    json!({
        "name": "bootstrap", "duration": 0.3, "output": {"rate": 1000},
        "muscle": {"f_ae_max": 28.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
        "excitation": {"type": "steps", "points": [[0.0, 0.0], [0.02, 1.0], [0.2, 0.0]]},
        "activation_dynamics": {"type": "first_order", "tau_act": 0.025, "tau_deact": 0.04},
        "protocol": {"type": "isometric", "length": 0.06}
    })
}

fn params() -> Vec<Param> {
    PATHS
        .iter()
        .map(|p| {
            let start = value_at(&scenario(), p).unwrap();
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

/// The noise-free force every 2 ms.
fn clean() -> Vec<(f64, f64)> {
    let truth = with_params(&scenario(), &params(), &TRUE).unwrap();
    let trace = simulate(&truth, &Default::default()).unwrap();
    trace.points.iter().filter(|p| ((p.t / 0.002).round() * 0.002 - p.t).abs() < 1e-9).map(|p| (p.t, p.f_m)).collect()
}

/// A record: the clean curve plus stationary AR(1) noise.
fn record(clean: &[(f64, f64)], g: &mut Gauss) -> Case {
    let innovation = NOISE * (1.0 - RHO * RHO).sqrt();
    let mut e = NOISE * g.next();
    let points = clean
        .iter()
        .map(|&(t, f)| {
            let y = (t, f + e);
            e = RHO * e + innovation * g.next();
            y
        })
        .collect();
    let data =
        Dataset { path: "33_isometric_piglet_guenther100.dat".into(), kind: Kind::Isometric, label: None, points };
    Case { scenario: scenario(), data, lift_off: false }
}

fn bootstrap_fit(case: &Case, seed: u64, threads: usize) -> FitResult {
    let opts = FitOptions {
        threads,
        uncertainty: Uncertainty::BlockBootstrap { replicates: 40, seed },
        ..FitOptions::default()
    };
    fit(std::slice::from_ref(case), &params(), &opts).unwrap()
}

#[test]
fn the_bootstrap_is_seeded_and_reproducible_for_any_thread_count() {
    let case = record(&clean(), &mut Gauss(0x1234_5678_9abc_def1));
    let a = to_json(&bootstrap_fit(&case, 11, 2));
    let b = to_json(&bootstrap_fit(&case, 11, 1));
    assert_eq!(a["bootstrap"], b["bootstrap"], "same seed, other thread count");
    assert_eq!(a["bootstrap"]["seed"], 11);
    assert_eq!(a["uncertainty"], "block-bootstrap");
    let c = to_json(&bootstrap_fit(&case, 12, 2));
    assert_ne!(a["bootstrap"]["params"], c["bootstrap"]["params"], "another seed, other draws");
    // The block length comes from the residuals' autocorrelation: AR(1) with 0.7 gives a
    // lag-1 estimate near it and blocks of 2 (1 + ρ)/(1 − ρ) ≈ 11 points.
    let blocks = &a["bootstrap"]["blocks"][0];
    let rho = blocks["lag1_autocorrelation"].as_f64().unwrap();
    assert!((0.5..0.85).contains(&rho), "{rho}");
    let l = blocks["block_length"].as_u64().unwrap();
    assert!((7..=25).contains(&l), "{l}");
    // Both standard errors are reported; the Wald one is the fit's own.
    assert_eq!(a["bootstrap"]["params"][0]["wald_std_error"], a["params"][0]["std_error"]);
}

#[test]
fn bootstrap_intervals_cover_the_truth_on_autocorrelated_records() {
    const REPEATS: usize = 16;
    let clean = clean();
    let mut g = Gauss(0x9e37_79b9_7f4a_7c15);
    let (mut estimates, mut wald, mut boot) = (Vec::new(), Vec::new(), Vec::new());
    let (mut covered_boot, mut covered_wald) = ([0usize; 2], [0usize; 2]);
    for rep in 0..REPEATS {
        let case = record(&clean, &mut g);
        let r = bootstrap_fit(&case, rep as u64, 2);
        assert!(r.converged && r.stationary, "{} {:?}", r.stop, r.warnings);
        let b = r.bootstrap.as_ref().unwrap();
        assert_eq!(b.failed, 0);
        for (k, truth) in TRUE.iter().enumerate() {
            let x = r.params[k].value;
            let se = r.params[k].std_error.unwrap();
            covered_wald[k] += usize::from((x - truth).abs() <= 1.96 * se);
            covered_boot[k] += usize::from(b.params[k].lower <= *truth && *truth <= b.params[k].upper);
        }
        estimates.push([r.params[0].value, r.params[1].value]);
        wald.push([r.params[0].std_error.unwrap(), r.params[1].std_error.unwrap()]);
        boot.push([b.params[0].std_error, b.params[1].std_error]);
    }
    for (k, path) in PATHS.iter().enumerate() {
        let mean = estimates.iter().map(|x| x[k]).sum::<f64>() / REPEATS as f64;
        let spread = (estimates.iter().map(|x| (x[k] - mean).powi(2)).sum::<f64>() / (REPEATS - 1) as f64).sqrt();
        let w = wald.iter().map(|e| e[k]).sum::<f64>() / REPEATS as f64;
        let bs = boot.iter().map(|e| e[k]).sum::<f64>() / REPEATS as f64;
        println!(
            "{path}: spread {spread:.3e}, Wald {w:.3e} ({:.2}), bootstrap {bs:.3e} ({:.2}); coverage Wald {}/{REPEATS}, bootstrap {}/{REPEATS}",
            w / spread,
            bs / spread,
            covered_wald[k],
            covered_boot[k]
        );
        assert!(w / spread < 0.7, "{path}: the Wald error {w} should understate the spread {spread}");
        assert!((0.6..=1.6).contains(&(bs / spread)), "{path}: bootstrap error {bs} vs spread {spread}");
        assert!(covered_boot[k] >= 12, "{path}: bootstrap intervals cover {}/{REPEATS}", covered_boot[k]);
        assert!(covered_boot[k] > covered_wald[k], "{path}: bootstrap {} vs Wald {}", covered_boot[k], covered_wald[k]);
    }
}

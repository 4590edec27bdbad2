//! Issue 23's check: with `solver.rtol = 1e-11` and `solver.atol = 1e-14`, the residual
//! Jacobians from forward sensitivities agree with central differences to 1e-5 (max-norm,
//! relative to the largest entry) for the parameter sets of the fit commands in
//! `docs/experiments.md`, at their start values; the fit's own finite differences (at
//! the default tolerances) match the sensitivities on the quick releases; and every
//! documented fit but the gearing ones gives the same values with both gradients to 1e-3
//! relative.
//!
//! The records are read from `../shared/data/guenther2007` (or `SEDOF_GUENTHER2007_DIR`);
//! without them the tests print a note and pass.

use sedof_core::integrate::Control;
use sedof_experiments::fit::{self, case_residuals, with_params, FitOptions};
use sedof_experiments::fit_input::{Prepared, Request};
use sedof_experiments::gradient::{case_jacobian, fd_points, lift_off_time_derivative, Gradient};
use sedof_experiments::noise::Weights;
use sedof_experiments::sim::with_lift_off;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn data_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("SEDOF_GUENTHER2007_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("..").join("shared").join("data").join("guenther2007"));
    if dir.join("isometric").is_dir() {
        Some(dir)
    } else {
        eprintln!("note: {} not found (set SEDOF_GUENTHER2007_DIR); skipping", dir.display());
        None
    }
}

fn records(dir: &Path, kind: &str, suffixes: &[&str]) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join(kind))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "dat"))
        .filter(|p| suffixes.is_empty() || suffixes.iter().any(|s| p.to_str().unwrap().ends_with(s)))
        .collect();
    v.sort();
    v
}

fn prepare(scenario: &str, data: Vec<PathBuf>, params: &[&str], bounds: &[&str], tight: bool) -> Prepared {
    prepare_with(scenario, data, params, bounds, tight, false, &[])
}

fn prepare_with(
    scenario: &str,
    data: Vec<PathBuf>,
    params: &[&str],
    bounds: &[&str],
    tight: bool,
    lift_off: bool,
    extra: &[&str],
) -> Prepared {
    let mut sets: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    if tight {
        sets.extend(["solver.rtol=1e-11".to_string(), "solver.atol=1e-14".to_string()]);
    }
    let req = Request {
        scenario: root().join(scenario),
        data,
        params: params.iter().map(|s| s.to_string()).collect(),
        bounds: bounds.iter().map(|s| s.to_string()).collect(),
        sets,
        lift_off,
        max_iterations: 30,
        threads: Some(1),
    };
    req.prepare(&|p: &Path| std::fs::read_to_string(p).map_err(|e| e.to_string())).unwrap()
}

/// Per parameter (Jacobian column, over all records), the largest difference between the
/// sensitivity Jacobian and central differences (relative step `step`), relative to the
/// column's largest entry; the worst column's.
fn jacobian_mismatch(p: &Prepared, step: f64) -> f64 {
    let sym = |x: f64, _: f64, _: f64| (x + step * x.abs(), x - step * x.abs());
    column_mismatch(p, &sym, false).into_iter().fold(0.0, f64::max)
}

/// Per Jacobian column, the largest difference between the sensitivity Jacobian and the
/// differences between the residuals at `points(x, lower, upper) = (hi, lo)`, relative
/// to the column's largest entry (of the sensitivities with `of_sensitivities`, else of
/// the differences), over all records at the start values.
fn column_mismatch(p: &Prepared, points: &dyn Fn(f64, f64, f64) -> (f64, f64), of_sensitivities: bool) -> Vec<f64> {
    let control = Control::default();
    let x: Vec<f64> = p.params.iter().map(|q| q.start).collect();
    let paths: Vec<&str> = p.params.iter().map(|q| q.path.as_str()).collect();
    let (mut worst, mut big) = (vec![0.0_f64; x.len()], vec![0.0_f64; x.len()]);
    for c in &p.cases {
        let v = with_params(&c.scenario, &p.params, &x).unwrap();
        let js = case_jacobian(&v, c.lift_off, &c.data, &paths, &control).unwrap();
        for (k, q) in p.params.iter().enumerate() {
            let (hi, lo) = points(x[k], q.lower, q.upper);
            assert!(hi > x[k] && lo < x[k], "{}: the start is inside its bounds", q.path);
            let (mut a, mut b) = (x.clone(), x.clone());
            a[k] = hi;
            b[k] = lo;
            let ra = case_residuals(c, &p.params, &a, &control).unwrap();
            let rb = case_residuals(c, &p.params, &b, &control).unwrap();
            assert_eq!(ra.len(), js.len());
            for i in 0..js.len() {
                let fd = (ra[i] - rb[i]) / (hi - lo);
                big[k] = big[k].max(if of_sensitivities { js[i][k] } else { fd }.abs());
                worst[k] = worst[k].max((js[i][k] - fd).abs());
            }
        }
    }
    worst.iter().zip(&big).map(|(w, b)| w / b).collect()
}

/// The parameters of the concentric fit in docs/experiments.md.
const CONCENTRIC: [&str; 5] =
    ["muscle.f_ae_max", "muscle.d_pde_max", "muscle.r_pde", "activation_dynamics.tau_act", "muscle.serial.stiffness"];

/// The parameters of the isometric fit in docs/experiments.md.
const ISOMETRIC: [&str; 8] = [
    "muscle.f_ae_max",
    "activation_dynamics.tau_act",
    "activation_dynamics.tau_deact",
    "muscle.force_length.l_opt",
    "muscle.force_length.ascending.width",
    "muscle.force_length.ascending.exponent",
    "muscle.force_length.descending.width",
    "muscle.force_length.descending.exponent",
];

/// The parameters of the PEE fit in docs/experiments.md.
const PEE: [&str; 3] = ["muscle.parallel.slack_length", "muscle.parallel.stiffness", "muscle.f_ae_max"];

/// Every fit command of docs/experiments.md (records, parameters, bounds, weights), with
/// the tight tolerances of the Jacobian check or the scenarios' own.
fn documented_fits(d: &Path, tight: bool) -> Vec<(&'static str, Prepared, Weights)> {
    let concentric = || records(d, "concentric", &[]);
    let isometric = || records(d, "isometric", &[]);
    let quick = || records(d, "quickrelease", &[]);
    let guenther = "scenarios/guenther2007";
    vec![
        (
            "concentric",
            prepare(guenther, concentric(), &CONCENTRIC, &["muscle.r_pde=0.001:0.5"], tight),
            Weights::Equal,
        ),
        (
            "isometric",
            prepare(guenther, isometric(), &ISOMETRIC, &["muscle.force_length.l_opt=0.04:0.06"], tight),
            Weights::Equal,
        ),
        ("quick release", quick_release(d, tight), Weights::Equal),
        (
            "pee",
            prepare(
                "docs/experiments/pee",
                records(d, "isometric", &["108.dat", "110.dat"]),
                &PEE,
                &["muscle.parallel.slack_length=0.045:0.056"],
                tight,
            ),
            Weights::Equal,
        ),
        (
            "joint",
            prepare(
                guenther,
                [concentric(), isometric(), quick()].concat(),
                &["muscle.f_ae_max", "muscle.d_pde_max", "muscle.r_pde", "muscle.serial.stiffness"],
                &["muscle.r_pde=0.001:0.5"],
                tight,
            ),
            Weights::Noise,
        ),
        ("gearing, 5 parameters", gearing(d, 5, tight), Weights::Equal),
        ("gearing, 4 parameters", gearing(d, 4, tight), Weights::Equal),
    ]
}

#[test]
fn sensitivity_jacobians_agree_with_central_differences_for_the_documented_fits() {
    let Some(d) = data_dir() else { return };
    let mut fits = documented_fits(&d, true);
    let mut take = |name: &str| fits.remove(fits.iter().position(|f| f.0 == name).expect("a documented fit")).1;
    // The differences need their own step: large enough for the tolerance-level noise,
    // small enough for the kinks (the bell law's |x|^1.4 at l_opt, a change of the
    // nearest segment of a quick-release trajectory), where they converge only linearly.
    // Measured worst columns at steps 1e-3 / 1e-4 / 1e-5 / 1e-6: isometric 7.6e-4 /
    // 3.3e-5 / 1.3e-6 / 6.6e-6, concentric 2.6e-6 / 1.2e-7 / 1.2e-7 / 2.7e-7, quick
    // release 9.8e-3 / 4.4e-3 / 5.0e-5 / 2.1e-6, PEE 1.5e-7 / 9.5e-7 / 1.1e-5 / 9.0e-5.
    for (name, step) in [
        ("isometric", 1e-5),
        ("concentric", 1e-4),
        ("quick release", 1e-6),
        ("pee", 1e-3),
        ("gearing, 5 parameters", 1e-4),
        ("gearing, 4 parameters", 1e-4),
    ] {
        let p = take(name);
        let e = jacobian_mismatch(&p, step);
        eprintln!("{name}: relative mismatch {e:.2e} (step {step:e})");
        assert!(e < 1e-5, "{name}: sensitivity vs central differences {e:e}");
    }
}

/// The quick-release fit of docs/experiments.md: its records and parameters.
fn quick_release(d: &Path, tight: bool) -> Prepared {
    prepare(
        "scenarios/guenther2007",
        records(d, "quickrelease", &[]),
        &["muscle.f_ae_max", "muscle.d_pde_max", "muscle.r_pde", "muscle.serial.stiffness"],
        &["muscle.r_pde=0.001:0.5"],
        tight,
    )
}

/// The two gearing fits of docs/experiments.md ("kappa from data"), with `R_PDE` free
/// (`free = 5` parameters) or at the paper's 0.01 (4), from kappa = 0.2.
fn gearing(d: &Path, free: usize, tight: bool) -> Prepared {
    let gear = [r#"muscle.closure={"type":"gearing","kappa":0.2}"#];
    let (params, bounds): (&[&str], &[&str]) = if free == 5 {
        (
            &[
                "muscle.f_ae_max",
                "muscle.d_pde_max",
                "muscle.r_pde",
                "activation_dynamics.tau_act",
                "muscle.closure.kappa",
            ],
            &["muscle.r_pde=0.001:0.5", "muscle.closure.kappa=0:0.9"],
        )
    } else {
        (
            &["muscle.f_ae_max", "muscle.d_pde_max", "activation_dynamics.tau_act", "muscle.closure.kappa"],
            &["muscle.closure.kappa=0:0.9", "muscle.d_pde_max=100:1000000", "muscle.f_ae_max=3:300"],
        )
    };
    prepare_with("scenarios/guenther2007", records(d, "concentric", &[]), params, bounds, tight, false, &gear)
}

/// The fit's finite-difference rule (`fd_points`) at the default tolerances, against the
/// sensitivities, on the quick releases at their start values. With the former relative
/// step of 1e-3 the nearest-point distance changes its nearest segment inside the
/// differences and the worst column is off by 9.8e-3 (every column by more than 3.6e-3);
/// with 1e-5, by 4.9e-5.
#[test]
fn the_fits_finite_differences_match_the_sensitivities_on_the_quick_releases() {
    let Some(d) = data_dir() else { return };
    let p = quick_release(&d, false);
    let errors = column_mismatch(&p, &fd_points, true);
    for (q, e) in p.params.iter().zip(errors) {
        eprintln!("{}: finite differences vs sensitivities {e:.2e}", q.path);
        assert!(e < 5e-4, "{}: the fit's finite differences are off by {e:e} of the column", q.path);
    }
}

/// Every fit command of docs/experiments.md with both gradients: the fitted values agree
/// to 1e-3 relative (the quick-release fit's `r_pde` missed it by 5.4e-3 with the former
/// step of 1e-3).
#[test]
fn the_documented_fits_give_the_same_values_with_both_gradients() {
    let Some(d) = data_dir() else { return };
    for (name, p, weights) in documented_fits(&d, false) {
        let run = |gradient| {
            let opts = FitOptions { threads: 2, weights, gradient, ..FitOptions::default() };
            fit::fit(&p.cases, &p.params, &opts).unwrap()
        };
        let (s, f) = (run(Gradient::Sensitivity), run(Gradient::FiniteDifferences));
        assert!(
            s.gradient.contains("sensitivity") && f.gradient.contains("finite differences"),
            "{name}: {} / {}",
            s.gradient,
            f.gradient
        );
        for (a, b) in s.params.iter().zip(&f.params) {
            // Both gearing fits put kappa on its bound, 0, with both gradients.
            let rel =
                if a.value == b.value { 0.0 } else { (a.value - b.value).abs() / a.value.abs().max(b.value.abs()) };
            eprintln!("{name}: {} {} vs {} ({rel:.1e})", a.param.path, a.value, b.value);
            assert!(rel < 1e-3, "{name}: {}: {} vs {} ({rel:e})", a.param.path, a.value, b.value);
        }
    }
}

/// `--lift-off`: the release moves with the muscle and the load. The lift-off time's
/// derivative against central differences of `with_lift_off`, and the residual Jacobian
/// of afterloaded concentric records (aligned at the release) against central
/// differences of whole fits' residuals.
#[test]
fn lift_off_release_time_and_residuals_agree_with_central_differences() {
    let Some(d) = data_dir() else { return };
    let params = ["muscle.f_ae_max", "protocol.mass", "activation_dynamics.tau_act", "muscle.serial.stiffness"];
    let p = prepare_with(
        "scenarios/guenther2007",
        records(&d, "concentric", &["100.dat", "800.dat"]),
        &params,
        &[],
        true,
        true,
        &[],
    );
    let control = Control::default();
    for c in &p.cases {
        let dt = lift_off_time_derivative(&c.scenario, &params, &control).unwrap();
        for (k, path) in params.iter().enumerate() {
            let v0 = fit::value_at(&c.scenario, path).unwrap();
            let h = 1e-4 * v0;
            let at = |x: f64| {
                let v = with_params(&c.scenario, &p.params[k..=k], &[x]).unwrap();
                with_lift_off(&v, &control).unwrap()["protocol"]["release"].as_f64().unwrap()
            };
            let fd = (at(v0 + h) - at(v0 - h)) / (2.0 * h);
            assert!((dt[k] - fd).abs() <= 1e-5 * fd.abs(), "{}: dt_L/d{path} = {} vs {fd}", c.data.file_name(), dt[k]);
        }
    }
    let e = jacobian_mismatch(&p, 1e-4);
    eprintln!("lift-off concentric: relative mismatch {e:.2e}");
    assert!(e < 1e-5, "lift-off: sensitivity vs central differences {e:e}");
}

//! A fit's result as JSON: what `sedof fit --json` prints and writes as `fit.json` (one
//! builder, shared with any other front end): the parameters with their start values,
//! bounds, fitted values and standard errors, the RMS errors before and after (per record
//! and over all points), and why the Levenberg-Marquardt iteration stopped.
//!
//! Beside each parameter's `std_error`: `covariance` and `correlation`, nested lists in
//! the order of `params` (`null` when `JᵀJ` is singular; a correlation entry is `null`
//! for a parameter on a bound), and `strong_correlations`, the pairs with
//! `|correlation| > 0.95`. Each record carries its kind, unit and estimated noise level;
//! `weights` says how the records were weighted, `weighted_rms_*` is the RMS of the
//! weighted residuals (dimensionless with noise weights). For records of mixed kinds
//! `kind` is `"mixed"` and `unit`, `rms_before` and `rms_after` are `null`.
//!
//! Whether the end is an optimum (issue 34): `gradient_norm` (the projected gradient,
//! scaled as the stop test), `newton_step` (the Gauss-Newton step that remains, in
//! standard errors), `stationary`, and `warnings` (a non-stationary stop, a parameter on
//! a bound, each with what to try). For comparing models: `n_points`, `n_params`, `rss`
//! (the weighted `Σ r²`), `aic = m ln(rss/m) + 2k`, `bic = m ln(rss/m) + k ln m`, and
//! `on_bound` (true when a parameter ended on a bound, where the criteria do not hold).
//! `uncertainty` names the method; with `block-bootstrap`, a `bootstrap` section holds
//! the replicates, seed, failures, each record's lag-1 autocorrelation and block length,
//! and per parameter the bootstrap standard error, 95 % percentile interval and mean
//! beside the Wald standard error.

use crate::bootstrap::Bootstrap;
use crate::correlation::{correlation, strong_pairs};
use crate::fit::{CaseError, FitResult};
use serde_json::{json, Value};

/// The `--json` document of a fit.
pub fn to_json(r: &FitResult) -> Value {
    let errs = |v: &[CaseError]| -> Value {
        v.iter()
            .map(|c| {
                json!({"file": c.file, "kind": c.kind.name(), "unit": c.kind.error_unit(), "noise": c.noise,
                       "points": c.points, "rms": c.rms, "max_abs": c.max_abs})
            })
            .collect()
    };
    let corr = r.covariance.as_deref().map(correlation);
    let strong: Vec<Value> = corr
        .as_deref()
        .map(strong_pairs)
        .unwrap_or_default()
        .into_iter()
        .map(|(i, j, c)| json!({"a": r.params[i].param.path, "b": r.params[j].param.path, "correlation": c}))
        .collect();
    json!({
        "kind": r.kind.map_or("mixed", |k| k.name()),
        "unit": r.kind.map(|k| k.error_unit()),
        "weights": r.weights.name(),
        "gradient": r.gradient,
        "params": r.params.iter().map(|p| json!({
            "path": p.param.path, "start": p.param.start, "lower": p.param.lower, "upper": p.param.upper,
            "value": p.value, "std_error": p.std_error, "at_bound": p.at_bound,
        })).collect::<Vec<_>>(),
        "covariance": r.covariance,
        "correlation": corr,
        "strong_correlations": strong,
        "rms_before": r.rms_before,
        "rms_after": r.rms_after,
        "weighted_rms_before": r.weighted_rms_before,
        "weighted_rms_after": r.weighted_rms_after,
        "before": errs(&r.before),
        "after": errs(&r.after),
        "iterations": r.iterations,
        "stop": r.stop,
        "converged": r.converged,
        "gradient_norm": r.gradient_norm,
        "newton_step": r.newton_step,
        "stationary": r.stationary,
        "warnings": r.warnings,
        "n_points": r.n_points,
        "n_params": r.n_params,
        "rss": r.rss,
        "aic": r.aic,
        "bic": r.bic,
        "on_bound": r.on_bound,
        "uncertainty": r.uncertainty.name(),
        "bootstrap": r.bootstrap.as_ref().map(|b| bootstrap_json(r, b)),
    })
}

/// The `bootstrap` section: the resampling and, per parameter, the bootstrap estimates
/// beside the Wald standard error.
fn bootstrap_json(r: &FitResult, b: &Bootstrap) -> Value {
    json!({
        "method": "moving-block bootstrap of the weighted residuals",
        "replicates": b.replicates,
        "seed": b.seed,
        "failed": b.failed,
        "not_converged": b.not_converged,
        "blocks": b.blocks.iter().map(|p| json!({
            "file": p.file, "points": p.points,
            "lag1_autocorrelation": p.lag1_autocorrelation, "block_length": p.block_length,
        })).collect::<Vec<_>>(),
        "params": r.params.iter().zip(&b.params).map(|(p, e)| json!({
            "path": p.param.path, "std_error": e.std_error, "lower_95": e.lower, "upper_95": e.upper,
            "mean": e.mean, "wald_std_error": p.std_error,
            "ratio_to_wald": p.std_error.filter(|s| *s > 0.0).map(|s| e.std_error / s),
        })).collect::<Vec<_>>(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bootstrap::{BlockPlan, BootstrapParam, Uncertainty};
    use crate::data::Kind;
    use crate::fit::{Fitted, Param};

    #[test]
    fn the_document_holds_every_parameter_and_error() {
        let e = |rms| CaseError {
            file: "a.dat".into(),
            kind: Kind::Concentric,
            noise: 0.01,
            points: 10,
            rms,
            max_abs: 2.0 * rms,
        };
        let fitted = |path: &str, value| Fitted {
            param: Param { path: path.into(), start: 0.2, lower: 0.02, upper: 0.99 },
            value,
            std_error: Some(0.1),
            at_bound: false,
        };
        let r = FitResult {
            kind: Some(Kind::Concentric),
            weights: crate::noise::Weights::Noise,
            params: vec![fitted("muscle.r_pde", 0.15), fitted("muscle.closure.kappa", 0.3)],
            before: vec![e(0.5)],
            after: vec![e(0.1)],
            rms_before: Some(0.5),
            rms_after: Some(0.1),
            weighted_rms_before: 50.0,
            weighted_rms_after: 10.0,
            covariance: Some(vec![vec![0.01, -0.0098], vec![-0.0098, 0.01]]),
            iterations: 4,
            stop: "small step".into(),
            converged: true,
            gradient: crate::gradient::SENSITIVITY_TEXT.into(),
            gradient_norm: 2e-9,
            newton_step: Some(1e-4),
            stationary: true,
            n_points: 10,
            n_params: 2,
            rss: 8.0,
            aic: 10.0 * 0.8f64.ln() + 4.0,
            bic: 10.0 * 0.8f64.ln() + 2.0 * 10f64.ln(),
            on_bound: false,
            warnings: vec![],
            uncertainty: Uncertainty::BlockBootstrap { replicates: 50, seed: 3 },
            bootstrap: Some(Bootstrap {
                replicates: 50,
                seed: 3,
                failed: 1,
                not_converged: 0,
                blocks: vec![BlockPlan {
                    file: "a.dat".into(),
                    points: 10,
                    lag1_autocorrelation: 0.5,
                    block_length: 2,
                }],
                params: vec![
                    BootstrapParam { std_error: 0.3, lower: 0.1, upper: 0.9, mean: 0.16 },
                    BootstrapParam { std_error: 0.2, lower: 0.2, upper: 0.4, mean: 0.3 },
                ],
            }),
        };
        let j = to_json(&r);
        assert_eq!((j["n_points"].as_u64(), j["n_params"].as_u64(), j["rss"].as_f64()), (Some(10), Some(2), Some(8.0)));
        assert_eq!(j["stationary"], true);
        assert_eq!(j["uncertainty"], "block-bootstrap");
        assert_eq!(j["bootstrap"]["blocks"][0]["block_length"], 2);
        assert_eq!(j["bootstrap"]["params"][0]["wald_std_error"], 0.1);
        assert!((j["bootstrap"]["params"][0]["ratio_to_wald"].as_f64().unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(j["bootstrap"]["failed"], 1);
        assert_eq!(j["kind"], "concentric");
        assert!(j["gradient"].as_str().unwrap().contains("sensitivity"));
        assert_eq!(j["unit"], "m/s");
        assert_eq!(j["params"][0]["path"], "muscle.r_pde");
        assert_eq!(j["params"][0]["value"], 0.15);
        assert_eq!(j["params"][0]["std_error"], 0.1);
        assert_eq!(j["weights"], "noise");
        assert_eq!(j["after"][0]["noise"], 0.01);
        assert_eq!(j["covariance"][0][1], -0.0098);
        assert!((j["correlation"][1][0].as_f64().unwrap() + 0.98).abs() < 1e-12);
        assert_eq!(j["strong_correlations"][0]["a"], "muscle.r_pde");
        assert_eq!(j["strong_correlations"][0]["b"], "muscle.closure.kappa");
        let mixed = to_json(&FitResult { kind: None, rms_after: None, covariance: None, ..r.clone() });
        assert_eq!((mixed["kind"].as_str(), mixed["unit"].is_null()), (Some("mixed"), true));
        assert!(mixed["rms_after"].is_null() && mixed["correlation"].is_null());
        assert_eq!(j["before"][0]["max_abs"], 1.0);
        assert_eq!(j["after"][0]["rms"], 0.1);
        assert_eq!(j["iterations"], 4);
        assert_eq!(j["converged"], true);
    }
}

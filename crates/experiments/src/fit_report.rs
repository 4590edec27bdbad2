//! A fit's result as JSON: what `sedof fit --json` prints and writes as `fit.json` (one
//! builder, shared with any other front end): the parameters with their start values,
//! bounds, fitted values and standard errors, the RMS errors before and after (per record
//! and over all points), and why the Levenberg-Marquardt iteration stopped.

use crate::fit::{CaseError, FitResult};
use serde_json::{json, Value};

/// The `--json` document of a fit.
pub fn to_json(r: &FitResult) -> Value {
    let errs = |v: &[CaseError]| -> Value {
        v.iter().map(|c| json!({"file": c.file, "points": c.points, "rms": c.rms, "max_abs": c.max_abs})).collect()
    };
    json!({
        "kind": r.kind.name(),
        "unit": r.kind.error_unit(),
        "gradient": "finite differences (central, relative step 1e-3)",
        "params": r.params.iter().map(|p| json!({
            "path": p.param.path, "start": p.param.start, "lower": p.param.lower, "upper": p.param.upper,
            "value": p.value, "std_error": p.std_error, "at_bound": p.at_bound,
        })).collect::<Vec<_>>(),
        "rms_before": r.rms_before,
        "rms_after": r.rms_after,
        "before": errs(&r.before),
        "after": errs(&r.after),
        "iterations": r.iterations,
        "stop": r.stop,
        "converged": r.converged,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::Kind;
    use crate::fit::{Fitted, Param};

    #[test]
    fn the_document_holds_every_parameter_and_error() {
        let e = |rms| CaseError { file: "a.dat".into(), points: 10, rms, max_abs: 2.0 * rms };
        let r = FitResult {
            kind: Kind::Concentric,
            params: vec![Fitted {
                param: Param { path: "muscle.r_pde".into(), start: 0.2, lower: 0.02, upper: 0.99 },
                value: 0.15,
                std_error: None,
                at_bound: false,
            }],
            before: vec![e(0.5)],
            after: vec![e(0.1)],
            rms_before: 0.5,
            rms_after: 0.1,
            iterations: 4,
            stop: "small step".into(),
            converged: true,
        };
        let j = to_json(&r);
        assert_eq!(j["kind"], "concentric");
        assert_eq!(j["unit"], "m/s");
        assert_eq!(j["params"][0]["path"], "muscle.r_pde");
        assert_eq!(j["params"][0]["value"], 0.15);
        assert!(j["params"][0]["std_error"].is_null());
        assert_eq!(j["before"][0]["max_abs"], 1.0);
        assert_eq!(j["after"][0]["rms"], 0.1);
        assert_eq!(j["iterations"], 4);
        assert_eq!(j["converged"], true);
    }
}

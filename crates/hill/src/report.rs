//! A sweep's analysis as JSON: what `sedof hill --json` prints (and writes as
//! `hill.json`) and what the Python package's `sedof.hill()` returns (one builder for
//! both): the steady points, the fit of Hill's Eq. (10) with its uncertainties, the
//! closed forms of Eqs. (13-14) it is compared with, and the kappa probe.

use crate::fit::{rel_diff, FitError, HillFit};
use crate::Analysis;
use sedof_core::model::Closure;
use sedof_core::summary::finite_or_null;
use serde_json::{json, Value};

fn fit_json(f: &Result<HillFit, FitError>) -> Value {
    match f {
        Ok(f) => json!({
            "a": f.a, "b": f.b, "f_m0": f.f_m0, "rms": f.rms,
            "sigma_a": f.sigma[0], "sigma_b": f.sigma[1], "sigma_f_m0": f.sigma[2],
            "a_rel": f.a_rel(), "v_max": f.v_max(),
            "rms_velocity": f.rms_velocity, "rms_force": f.rms_force,
            "n_points": f.n_points, "iterations": f.iterations, "termination": f.termination,
        }),
        Err(_) => Value::Null,
    }
}

/// The `--json` object and `hill.json`.
pub fn to_json(a: &Analysis, name: &str) -> Value {
    let s = &a.setup;
    let f0 = s.f_m0;
    let pred = s.predicted;
    let points: Vec<Value> = a
        .points
        .iter()
        .map(|p| {
            json!({
                "f_m": finite_or_null(p.f_m), "v_m": finite_or_null(p.v_m), "mode": p.job.mode.name(), "settled": p.settled,
                "target": p.job.target, "t": p.t, "spread": finite_or_null(p.spread), "kappa_eff": p.kappa_eff, "note": p.note,
            })
        })
        .collect();
    let paper = a
        .paper()
        .map(|p| json!({"kappa": p.kappa, "a": p.a(f0), "b": p.b(), "a_rel": p.a_rel(f0), "v_max": p.v_max(f0)}));
    let rel = a.fit.as_ref().ok().map(|f| {
        json!({
            "predicted": {"a": rel_diff(f.a, pred.a(f0)), "b": rel_diff(f.b, pred.b()), "f_m0": rel_diff(f.f_m0, f0)},
            "paper": a.paper().map(|p| json!({"a": rel_diff(f.a, p.a(f0)), "b": rel_diff(f.b, p.b())})),
        })
    });
    let by_mode = a.by_mode.as_ref().map(|(i, v)| json!({"isotonic": fit_json(i), "isovelocity": fit_json(v)}));
    let kappa = a.kappa.as_ref().map(|k| {
        json!({
            "velocity": k.velocity, "duration": k.duration,
            "instants": k.instants.iter().map(|i| json!({"t": i.t, "l_ae": i.l_ae, "kappa_eff": i.kappa_eff, "kappa_a2": i.kappa_a2})).collect::<Vec<_>>(),
        })
    });
    json!({
        "scenario": name,
        "closure": match s.original.muscle().closure { Closure::Equilibrium => "equilibrium", _ => "gearing" },
        "settle": {"window": a.settle.window, "rtol": a.settle.rtol, "max_duration": a.settle.max_duration},
        "operating_point": {"l_ae": s.l_ae0, "l_se": s.l_se0, "f_l": s.f_l, "f_l_slope": s.f_l_slope, "f_m0": f0},
        "notes": s.notes,
        "points": points,
        "fit": fit_json(&a.fit),
        "fit_error": a.fit.as_ref().err().map(|e| e.to_string()),
        "fit_by_mode": by_mode,
        "predicted": {"kappa": pred.kappa, "a": pred.a(f0), "b": pred.b(), "f_m0": f0, "a_rel": pred.a_rel(f0), "v_max": pred.v_max(f0)},
        "paper": paper,
        "rel_diff": rel,
        "kappa_eff": kappa,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Selection;
    use crate::Options;
    use sedof_core::scenario::Scenario;

    #[test]
    fn the_document_holds_points_fit_and_predictions() {
        let sc = Scenario::from_json(include_str!("../../../scenarios/isotonic-clamp.json")).unwrap();
        let opts = Options { selection: Selection::Isotonic, points: 5, threads: 2, ..Options::default() };
        let a = Analysis::run(&sc, &opts, None, &|| {}).unwrap();
        let doc = to_json(&a, "isotonic-clamp");
        assert_eq!(doc["scenario"], "isotonic-clamp");
        assert_eq!(doc["points"].as_array().unwrap().len(), a.points.len());
        assert_eq!(doc["points"][0]["mode"], "isotonic");
        let fit = a.fit.as_ref().unwrap();
        assert_eq!(doc["fit"]["a"].as_f64(), Some(fit.a));
        assert_eq!(doc["fit"]["n_points"].as_u64(), Some(fit.n_points as u64));
        assert_eq!(doc["predicted"]["f_m0"].as_f64(), Some(a.setup.f_m0));
        assert!(doc["fit_error"].is_null());
    }
}

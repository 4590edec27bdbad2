//! The JSON summary of a run: what `sedof run --json` prints and what the Python
//! package's `Run.summary` holds (one builder for both, so they cannot drift apart).
//! Final state and energy terms follow the energy balance of the seed paper's
//! Section 3.2; `wall_time_s` is the only field that differs between two runs of one
//! scenario.

use crate::integrate::Report;
use crate::problem::Problem;
use crate::scenario::Scenario;
use serde_json::{json, Value};

/// The summary object: final state, solver statistics, energy balance, status.
pub fn summary(scenario: &Scenario, problem: &Problem, report: &Report, wall_time_s: f64) -> Value {
    let fin = report.last.map(|l| {
        let m = l.state;
        let mut fin = json!({
            "t": m.t, "q": m.q, "l_m": m.l_m, "l_se": m.l_se, "l_ae": m.l_ae,
            "v_m": m.v_m, "v_se": m.v_se, "v_ae": m.v_ae,
            "f_m": m.f_m, "f_se": m.f_se, "f_ae": m.f_ae, "f_pde": m.f_pde, "f_sde": m.f_sde,
            "kappa_eff": l.kappa_eff,
            "w_m": l.w_m, "w_ae": l.w_ae, "q_pde": l.q_pde, "q_sde": l.q_sde,
            "e_se": l.e_se, "q_events": l.q_events,
        });
        // Issue 22: the PEE's force and energy only where there is one, so that the
        // summary of every other run keeps its shape.
        if problem.muscle().parallel.is_some() {
            fin["f_pee"] = json!(m.f_pee);
            fin["e_pee"] = json!(l.e_pee);
        }
        fin
    });
    let (status, error) = match &report.outcome {
        Ok(()) => ("completed", Value::Null),
        Err(e) => (
            if e.kind() == "interrupted" { "interrupted" } else { "failed" },
            json!({"kind": e.kind(), "t": e.time(), "message": format!("{e}")}),
        ),
    };
    // `error` and `final` are Values already: put them in by assignment, since `json!`
    // would copy each through the serializer (about a third of the summary's cost).
    let mut doc = json!({
        "scenario": scenario.name(),
        "status": status,
        "error": null,
        "final": null,
        "samples": report.samples,
        "expected_samples": problem.sample_count(),
        "events": report.events,
        "solver": {
            "method": report.method.name(),
            "steps": report.stats.steps,
            "rejected": report.stats.rejected,
            "rhs_evals": report.stats.rhs_evals,
            "switches": report.stats.switches,
            "phases": report.stats.phases,
            "rtol": problem.solver().rtol,
            "atol": problem.solver().atol,
        },
        "energy": {
            "max_abs_residual": report.max_residual,
            "max_term": report.max_energy_term,
            "relative_residual": report.relative_residual(),
        },
        "warnings": scenario.warnings(),
        "wall_time_s": wall_time_s,
    });
    doc["error"] = error;
    doc["final"] = fin.unwrap_or(Value::Null);
    doc
}

/// A number for a JSON document: the value if finite, `null` otherwise (JSON has no
/// NaN or infinity). The `--json` documents of every command use it.
pub fn finite_or_null(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{run, Control, NullSink};

    #[test]
    fn the_summary_of_a_completed_run_holds_its_final_state_counts_and_solver() {
        let sc = Scenario::from_json(include_str!("../../../scenarios/quick-release.json")).unwrap();
        let p = Problem::new(&sc).unwrap();
        let r = run(&p, &mut NullSink, &Control::default());
        let s = summary(&sc, &p, &r, 0.25);
        assert_eq!(s["scenario"], "quick-release");
        assert_eq!(s["status"], "completed");
        assert!(s["error"].is_null());
        assert_eq!(s["samples"].as_u64(), Some(p.sample_count()));
        assert_eq!(s["expected_samples"].as_u64(), Some(p.sample_count()));
        let last = r.last.unwrap();
        assert_eq!(s["final"]["t"].as_f64(), Some(last.state.t));
        assert_eq!(s["final"]["f_m"].as_f64(), Some(last.state.f_m));
        assert_eq!(s["solver"]["steps"].as_u64(), Some(r.stats.steps));
        assert_eq!(s["solver"]["method"], r.method.name());
        assert_eq!(s["wall_time_s"].as_f64(), Some(0.25));
        let keys: Vec<&str> = s.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(keys.len(), 11, "{keys:?}");
    }

    #[test]
    fn an_interrupted_run_is_summarised_with_its_error_kind_and_time() {
        let sc = Scenario::from_json(include_str!("../../../scenarios/quick-release.json")).unwrap();
        let p = Problem::new(&sc).unwrap();
        let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
        let r = run(&p, &mut NullSink, &Control { cancel: Some(flag) });
        let s = summary(&sc, &p, &r, 0.0);
        assert_eq!(s["status"], "interrupted");
        assert_eq!(s["error"]["kind"], "interrupted");
        assert!(s["error"]["t"].as_f64().is_some());
    }
}

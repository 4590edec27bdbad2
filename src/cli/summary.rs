//! The JSON summary of a run (`sedof run --json`).

use sedof_core::integrate::Report;
use sedof_core::problem::Problem;
use sedof_core::scenario::Scenario;
use serde_json::{json, Value};

/// The summary object: final state, solver statistics, energy balance, status.
pub fn summary(scenario: &Scenario, problem: &Problem, report: &Report, wall_time_s: f64) -> Value {
    let fin = report.last.map(|l| {
        let m = l.state;
        json!({
            "t": m.t, "q": m.q, "l_m": m.l_m, "l_se": m.l_se, "l_ae": m.l_ae,
            "v_m": m.v_m, "v_se": m.v_se, "v_ae": m.v_ae,
            "f_m": m.f_m, "f_se": m.f_se, "f_ae": m.f_ae, "f_pde": m.f_pde, "f_sde": m.f_sde,
            "kappa_eff": l.kappa_eff,
            "w_m": l.w_m, "w_ae": l.w_ae, "q_pde": l.q_pde, "q_sde": l.q_sde,
            "e_se": l.e_se, "q_events": l.q_events,
        })
    });
    let (status, error) = match &report.outcome {
        Ok(()) => ("completed", Value::Null),
        Err(e) => (
            if e.kind() == "interrupted" { "interrupted" } else { "failed" },
            json!({"kind": e.kind(), "t": e.time(), "message": format!("{e}")}),
        ),
    };
    json!({
        "scenario": scenario.name(),
        "status": status,
        "error": error,
        "final": fin,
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
    })
}

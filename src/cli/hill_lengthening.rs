//! `sedof hill --lengthening`: steady isovelocity lengthening ramps (issue 22), the
//! eccentric side of the force-velocity curve beside its closed form, the plateau and
//! the slope ratio at `v = 0` (`sedof_hill::lengthening`).

use crate::cli::stdout::{say, say_raw};
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use sedof_core::scenario::Scenario;
use sedof_hill::lengthening::{self, Lengthening};
use sedof_hill::sweep::{HillError, Settle, Setup};
use serde_json::json;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// How many ramps, on how many threads, printed how.
#[derive(Debug, Clone, Copy)]
pub struct Plan {
    /// Lengthening ramps (the two slope probes come on top).
    pub points: usize,
    /// Worker threads.
    pub threads: usize,
    /// One JSON object instead of the table.
    pub json: bool,
}

/// Runs the lengthening sweep and prints it (a table, or one JSON object).
pub fn run(
    path: &Path,
    scenario: &Scenario,
    plan: Plan,
    settle: &Settle,
    cancel: Arc<AtomicBool>,
    tick: &(dyn Fn() + Sync),
) -> CliResult {
    let result =
        Setup::new(scenario).and_then(|s| lengthening::run(&s, plan.points, settle, plan.threads, Some(cancel), tick));
    let l = match result {
        Ok(l) => l,
        Err(HillError::Interrupted) => {
            eprintln!("sedof: hill sweep interrupted; nothing written");
            return Ok(code::INTERRUPTED);
        }
        Err(e) => return Err(CliError::invalid(anyhow!("{}: {e}", path.display()))),
    };
    if plan.json {
        say!("{}", serde_json::to_string_pretty(&to_json(&l, scenario.name())).expect("JSON"));
    } else {
        say_raw!("{}", table(&l));
    }
    Ok(code::OK)
}

fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// The `--json` object.
pub fn to_json(l: &Lengthening, name: &str) -> serde_json::Value {
    let points: Vec<_> = l
        .points
        .iter()
        .map(|(p, closed)| {
            json!({"velocity": p.job.target, "f_m": finite(p.f_m), "f_rel": finite(p.f_m / l.f_m0),
                   "predicted_f_m": finite(*closed), "settled": p.settled, "t": p.t})
        })
        .collect();
    json!({
        "scenario": name,
        "eccentric": l.eccentric.map(|e| json!({"force_ratio": e.force_ratio, "slope_ratio": e.slope_ratio, "damping_floor_Nspm": e.floor})),
        "f_m0": l.f_m0,
        "l_m_max": l.v_max,
        "b": l.b,
        "reachable_beyond_b": l.eccentric.is_some(),
        "points": points,
        "plateau_rel": l.plateau.map(|(lo, hi)| json!([lo, hi])),
        "slope_ratio": l.slope_ratio.map(finite),
        "slope_ratio_predicted": l.slope_ratio_predicted,
        "note": l.reach(),
    })
}

/// The human-readable table.
pub fn table(l: &Lengthening) -> String {
    let mut o = format!(
        "Lengthening sweep: F_M,0 = {:.6} N, l_M,max = {:.6} m/s, B = {:.6} m/s\n{}\n",
        l.f_m0,
        l.v_max,
        l.b,
        l.reach()
    );
    o.push_str(&format!(
        "{:>14} {:>12} {:>10} {:>14} {:>8}\n",
        "dl_M/dt (m/s)", "F_M (N)", "F_M/F_M,0", "closed form", "settled"
    ));
    for (p, closed) in &l.points {
        o.push_str(&format!(
            "{:>14.6} {:>12.6} {:>10.4} {:>14.6} {:>8}\n",
            p.job.target,
            p.f_m,
            p.f_m / l.f_m0,
            closed,
            p.settled
        ));
    }
    match l.plateau {
        Some((lo, hi)) => {
            o.push_str(&format!("plateau (ramps at or above l_M,max / 2): F_M / F_M,0 from {lo:.4} to {hi:.4}\n"))
        }
        None => o.push_str("plateau: no settled ramp at or above l_M,max / 2\n"),
    }
    match l.slope_ratio {
        Some(r) => o.push_str(&format!(
            "slope ratio at v = 0 (lengthening / shortening): {r:.4} (closed form {})\n",
            l.slope_ratio_predicted
        )),
        None => o.push_str("slope ratio at v = 0: a probe ramp did not settle\n"),
    }
    o
}

//! How a fit gets its Jacobian: exact forward sensitivities of the runs
//! ([`sedof_core::sensitivity`], one augmented run per record and iteration) or central
//! finite differences over full simulations (two runs per parameter and record).
//!
//! With sensitivities, a record's residual derivatives are the chain rule through the
//! comparison ([`crate::align_tangent`]). An afterloaded release (`--lift-off`) moves
//! with the parameters: the lift-off time `t_L` is where the interpolated isometric force
//! reaches the weight `m · g`, so its derivative follows from the isometric run's
//! sensitivities at the bracketing samples `a`, `b`:
//! `dt_L = (t_b - t_a) · [(dW - dF_a)(F_b - F_a) - (W - F_a)(dF_b - dF_a)] / (F_b - F_a)²`,
//! and the main run carries each parameter's direction together with `dt_L` on
//! `protocol.release` (the jump condition at the release does the rest).

use crate::align::compare;
use crate::align_tangent::{compare_tangent, TraceTangent};
use crate::data::Dataset;
use crate::sim::{with_lift_off, Trace, TracePoint};
use sedof_core::integrate::Control;
use sedof_core::scenario::{Protocol, Scenario};
use sedof_core::sensitivity::{self, Direction, ErrorControl, Field, Sensitivities};
use serde_json::Value;

/// How the Jacobian is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Gradient {
    /// Forward sensitivities where every record supports them, else finite differences.
    #[default]
    Auto,
    /// Forward sensitivities (an error where a record does not support them).
    Sensitivity,
    /// Central finite differences over full simulations.
    FiniteDifferences,
}

impl Gradient {
    /// From the command-line name.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "auto" => Some(Gradient::Auto),
            "sensitivity" => Some(Gradient::Sensitivity),
            "fd" => Some(Gradient::FiniteDifferences),
            _ => None,
        }
    }
}

/// The text of the fit's `gradient` entry.
pub const SENSITIVITY_TEXT: &str = "forward sensitivity equations (exact to the solver tolerance)";
/// The text of the fit's `gradient` entry for finite differences.
pub const FD_TEXT: &str = "finite differences (central, relative step 1e-5)";

/// Relative step of the finite-difference Jacobian. Measured on the fits of
/// `docs/experiments.md` at the scenarios' default tolerances (rtol 1e-8): 1e-3 was too
/// coarse for the nearest-point comparison of a quick release, whose distance changes
/// its nearest segment inside the difference (Jacobian columns off by up to 1e-2); 1e-5
/// keeps every fit within 2.2e-5 of the sensitivity fit; below it the solver's noise
/// (about rtol / step) takes over.
pub const FD_STEP: f64 = 1e-5;

/// The two points `(x + h, x - h)` of a central difference of a parameter at `x` with
/// bounds `[lower, upper]`, each clipped to its bound (one-sided at a bound), with
/// `h = FD_STEP · max(|x|, FD_STEP · (upper - lower))` (the second term for `x` near 0).
/// The derivative is the difference of the residuals over the difference of the points.
pub fn fd_points(x: f64, lower: f64, upper: f64) -> (f64, f64) {
    let h = FD_STEP * x.abs().max(FD_STEP * (upper - lower));
    ((x + h).min(upper), (x - h).max(lower))
}

/// Whether a record's scenario (given as JSON) can be differentiated by sensitivities
/// with respect to `paths`; the reason why not otherwise.
pub fn sensitivity_support(scenario: &Value, paths: &[&str]) -> Result<(), String> {
    let sc = Scenario::from_value(scenario).map_err(|e| e.to_string())?;
    let dirs = sensitivity::directions(paths, &sc).map_err(|e| e.to_string())?;
    sensitivity::check(&sc, &dirs).map_err(|e| e.to_string())
}

/// The columns a record's comparison reads.
const TRACE: [&str; 2] = ["f_m", "v_m"];

fn trace_of(s: &Sensitivities) -> (Vec<TracePoint>, usize, usize) {
    let f = s.column("f_m").expect("column");
    let v = s.column("v_m").expect("column");
    let pts = (0..s.len()).map(|i| TracePoint { t: s.t[i], f_m: s.value(i, f), v_m: s.value(i, v) }).collect();
    (pts, f, v)
}

/// Residual derivatives of one record: `rows[i][k]` = d residual `i` / d `paths[k]`, for
/// the record's scenario `v` (the parameters applied; before the lift-off release is set
/// when `lift_off`).
pub fn case_jacobian(
    v: &Value,
    lift_off: bool,
    data: &Dataset,
    paths: &[&str],
    control: &Control,
) -> Result<Vec<Vec<f64>>, String> {
    case_residuals_and_jacobian(v, lift_off, data, paths, control).map(|(_, rows)| rows)
}

/// A record's residuals and their derivatives ([`case_jacobian`]'s rows) from one run
/// with sensitivities: the residuals compare the run's own samples, which agree with a
/// plain run's to the solver tolerance.
pub fn case_residuals_and_jacobian(
    v: &Value,
    lift_off: bool,
    data: &Dataset,
    paths: &[&str],
    control: &Control,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), String> {
    let name = data.file_name();
    let sc = Scenario::from_value(v).map_err(|e| format!("{name}: {e}"))?;
    let mut dirs = sensitivity::directions(paths, &sc).map_err(|e| format!("{name}: {e}"))?;
    let (run_sc, d_release) = if lift_off {
        let lifted: Value = with_lift_off(v, control).map_err(|e| format!("{name}: {e}"))?;
        let d_lift = lift_off_derivative(&sc, &dirs, control).map_err(|e| format!("{name}: {e}"))?;
        for (d, dt) in dirs.iter_mut().zip(&d_lift) {
            // The release is recomputed from the muscle: a given protocol.release is overwritten.
            d.weights.retain(|(f, _)| *f != Field::Release);
            d.weights.push((Field::Release, *dt));
        }
        (Scenario::from_value(&lifted).map_err(|e| format!("{name}: {e}"))?, d_lift)
    } else {
        let d: Vec<f64> =
            dirs.iter().map(|d| d.weights.iter().filter(|(f, _)| *f == Field::Release).map(|(_, w)| w).sum()).collect();
        (sc, d)
    };
    let s = sensitivity::run_columns(&run_sc, &dirs, control, ErrorControl::State, &TRACE)
        .map_err(|e| format!("{name}: {e}"))?;
    let (trace, fc, vc) = trace_of(&s);
    let mut cols = Vec::with_capacity(paths.len());
    for (k, dt) in d_release.iter().enumerate() {
        let dtrace: Vec<TraceTangent> =
            (0..s.len()).map(|i| TraceTangent { f_m: s.derivative(k, i, fc), v_m: s.derivative(k, i, vc) }).collect();
        let col = compare_tangent(&run_sc, &trace, &dtrace, *dt, data).map_err(|e| format!("{name}: {e}"))?;
        cols.push(col);
    }
    let m = cols.first().map_or(0, Vec::len);
    let rows = (0..m).map(|i| cols.iter().map(|c| c[i]).collect()).collect();
    let residuals = compare(&Trace { scenario: run_sc, points: trace }, data).map_err(|e| format!("{name}: {e}"))?;
    Ok((residuals.residuals(), rows))
}

/// `dt_L / d path` of the lift-off time of [`crate::sim::with_lift_off`] for a scenario
/// given as JSON, one entry per path.
pub fn lift_off_time_derivative(v: &Value, paths: &[&str], control: &Control) -> Result<Vec<f64>, String> {
    let sc = Scenario::from_value(v).map_err(|e| e.to_string())?;
    let dirs = sensitivity::directions(paths, &sc).map_err(|e| e.to_string())?;
    lift_off_derivative(&sc, &dirs, control)
}

/// `dt_L / d direction` of the lift-off time ([`crate::sim::with_lift_off`]).
fn lift_off_derivative(sc: &Scenario, dirs: &[Direction], control: &Control) -> Result<Vec<f64>, String> {
    let Protocol::Inertial { length, mass, gravity, .. } = *sc.protocol() else {
        return Err(format!(
            "protocol.type = {:?}: a lift-off release needs protocol.type = \"inertial\"",
            sc.protocol().kind()
        ));
    };
    let iso = sc
        .edited(|v| v["protocol"] = serde_json::json!({"type": "isometric", "length": length}))
        .map_err(|e| e.to_string())?;
    // The isometric variant has no mass or release: those directions keep their other fields.
    let iso_dirs: Vec<Direction> = dirs
        .iter()
        .map(|d| Direction {
            weights: d
                .weights
                .iter()
                .filter(|(f, _)| !matches!(f, Field::Mass | Field::Gravity | Field::Release))
                .copied()
                .collect(),
            ..d.clone()
        })
        .collect();
    let s =
        sensitivity::run_columns(&iso, &iso_dirs, control, ErrorControl::State, &TRACE).map_err(|e| e.to_string())?;
    let (trace, fc, _) = trace_of(&s);
    let weight = mass * gravity;
    let k = trace.iter().position(|p| p.f_m >= weight).ok_or("the isometric force never reaches the weight")?;
    Ok(dirs
        .iter()
        .enumerate()
        .map(|(j, d)| {
            if k == 0 {
                return 0.0;
            }
            let w_of = |f: Field| d.weights.iter().filter(|(g, _)| *g == f).map(|(_, w)| w).sum::<f64>();
            let dw = w_of(Field::Mass) * gravity + mass * w_of(Field::Gravity);
            let (a, b) = (trace[k - 1], trace[k]);
            let (da, db) = (s.derivative(j, k - 1, fc), s.derivative(j, k, fc));
            let span = b.f_m - a.f_m;
            (b.t - a.t) * ((dw - da) * span - (weight - a.f_m) * (db - da)) / (span * span)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fd_text_names_the_step_and_the_points_stay_in_the_bounds() {
        assert!(FD_TEXT.contains(&format!("relative step {FD_STEP:e}")), "{FD_TEXT}");
        let (hi, lo) = fd_points(2.0, 0.0, 10.0);
        assert_eq!((hi, lo), (2.0 + 2e-5, 2.0 - 2e-5));
        // At a bound the difference is one-sided.
        let (hi, lo) = fd_points(10.0, 0.0, 10.0);
        assert!(hi == 10.0 && (10.0 - lo - 1e-4).abs() < 1e-15, "({hi}, {lo})");
        // At 0 the step comes from the width of the bounds.
        let (hi, lo) = fd_points(0.0, -1.0, 1.0);
        assert!(hi == 2.0 * FD_STEP * FD_STEP && lo == -hi, "({hi}, {lo})");
    }
}

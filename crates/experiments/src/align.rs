//! Aligning a simulated run with a measured record, and the errors between them.
//!
//! * **Isometric** records are compared as `F_M(t)` on the record's own time axis (the
//!   scenario's `t = 0` is the record's `t = 0`). The three-element model has no parallel
//!   elastic element, so the passive force a long muscle carries before stimulation cannot
//!   be produced; it is removed from the measured force as a constant baseline: the mean
//!   of the measured samples before the stimulus onset (the first rise of the scenario's
//!   activation or excitation), or 0 when the record starts after the onset. The model
//!   is treated alike (issue 34): a run that rests above zero force before the stimulus
//!   (first-order activation's `q_min · F_AE,max · f_L`, Hatze's `q0`) has its own mean
//!   over the same pre-stimulus record times removed, so only the stimulated rise is
//!   compared on both sides; without that, a fit shifts `f_ae_max` and the time
//!   constants to absorb the model's resting force. A scenario with a parallel elastic
//!   element (`muscle.parallel`, issue 22) produces the passive force itself: record and
//!   run are compared as they are, without a baseline on either side.
//! * **Concentric** records are `v(t)` with `t = 0` at the release; the simulated
//!   shortening velocity `-dl_M/dt` is read at `t_release + t`.
//! * **Quick-release** records are phase-plane curves `F_M(v)` without a time axis. Each
//!   measured point is compared with the nearest point of the simulated trajectory after
//!   the release (until the load stops rising), in the plane scaled by the record's largest velocity `v_s` and force
//!   `F_s` (so both axes weigh alike); the error is that distance times `F_s`, in newtons,
//!   signed by whether the simulated force at the nearest point lies above (+) or below.
//!
//! Errors are `simulated - measured`; the summary is their RMS and largest magnitude.

use crate::data::{Dataset, Kind};
use crate::sim::{Trace, TracePoint};
use sedof_core::model::activation::Drive;
use sedof_core::scenario::{Protocol, Scenario};

/// How the run's time axis and signals map onto the record's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// What is compared.
    pub kind: Kind,
    /// Release time of an inertial protocol in s (concentric and quick release).
    pub release: Option<f64>,
    /// Stimulus onset in s (isometric): the first time the input signal rises.
    pub onset: Option<f64>,
}

/// Why a scenario cannot be compared with a record.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AlignError {
    /// The scenario's protocol does not produce the record's signal.
    #[error("protocol.type = {found:?}: a {kind} record needs protocol.type = {needs:?}")]
    Protocol {
        /// Record kind.
        kind: Kind,
        /// The scenario's protocol.
        found: &'static str,
        /// The protocol it needs.
        needs: &'static str,
    },
    /// The run ends before the record does.
    #[error("duration = {duration}: the {kind} record runs to {needed} s of simulated time; raise duration to at least {needed}")]
    TooShort {
        /// Record kind.
        kind: Kind,
        /// The scenario's duration in s.
        duration: f64,
        /// Simulated time the record needs in s.
        needed: f64,
    },
    /// Too few simulated samples after the release to draw a trajectory.
    #[error("only {count} simulated sample(s) after the release at {release} s: raise duration or output.rate")]
    NoTrajectory {
        /// Samples after the release.
        count: usize,
        /// Release time in s.
        release: f64,
    },
}

impl Alignment {
    /// The alignment a record of `kind` needs with this scenario.
    pub fn new(scenario: &Scenario, kind: Kind) -> Result<Self, AlignError> {
        let found = scenario.protocol().kind();
        match (kind, scenario.protocol()) {
            (Kind::Isometric, Protocol::Isometric { .. }) => {
                Ok(Alignment { kind, release: None, onset: onset(scenario.drive()) })
            }
            (Kind::Concentric | Kind::QuickRelease, Protocol::Inertial { release, .. }) => {
                Ok(Alignment { kind, release: Some(*release), onset: None })
            }
            (Kind::Isometric, _) => Err(AlignError::Protocol { kind, found, needs: "isometric" }),
            _ => Err(AlignError::Protocol { kind, found, needs: "inertial" }),
        }
    }
}

/// First time the input signal rises above its initial value.
fn onset(drive: &Drive) -> Option<f64> {
    let s = drive.signal();
    let v0 = s.value(0.0);
    s.breakpoints().into_iter().find(|&t| s.value(t) > v0 + 1e-12 || s.jump_at(t) > 0.0)
}

/// One compared point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// The record's x (time in s, or velocity in m/s for a quick release).
    pub x: f64,
    /// The record's y as measured.
    pub measured_raw: f64,
    /// The record's y after removing the baseline (what is compared).
    pub measured: f64,
    /// The simulated point's x (equals `x` except in the phase plane).
    pub sim_x: f64,
    /// The simulated y.
    pub simulated: f64,
    /// Signed error (see the module docs), in [`Kind::error_unit`].
    pub error: f64,
}

/// A record compared with a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// What was compared.
    pub alignment: Alignment,
    /// Baseline removed from the measured y (isometric passive force), in N.
    pub baseline: f64,
    /// Baseline removed from the simulated y (the run's own mean force at the record's
    /// pre-stimulus times; isometric records with a `baseline` only), in N.
    pub model_baseline: f64,
    /// One entry per measured point.
    pub points: Vec<Point>,
    /// The simulated signal in the record's coordinates (for plots).
    pub curve: Vec<(f64, f64)>,
    /// RMS of the errors.
    pub rms: f64,
    /// Largest error magnitude.
    pub max_abs: f64,
}

impl Comparison {
    /// The signed errors, one per measured point (the fit's residuals).
    pub fn residuals(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.error).collect()
    }
}

/// `(rms, max |e|)` of errors.
pub fn rms_max(errors: &[f64]) -> (f64, f64) {
    if errors.is_empty() {
        return (0.0, 0.0);
    }
    let ss: f64 = errors.iter().map(|e| e * e).sum();
    ((ss / errors.len() as f64).sqrt(), errors.iter().fold(0.0_f64, |m, e| m.max(e.abs())))
}

/// Compares a finished run with a record.
pub fn compare(trace: &Trace, data: &Dataset) -> Result<Comparison, AlignError> {
    let al = Alignment::new(&trace.scenario, data.kind)?;
    let duration = trace.scenario.duration();
    let (baseline, model_baseline, points, curve) = match data.kind {
        Kind::Isometric => {
            let needed = data.points.iter().fold(0.0_f64, |m, p| m.max(p.0));
            check_duration(data.kind, duration, needed)?;
            let (baseline, model_baseline) = match baseline_points(&trace.scenario, data) {
                Some(before) => {
                    let n = before.len() as f64;
                    let rec = before.iter().map(|p| p.1).sum::<f64>() / n;
                    let sim = before.iter().map(|p| interpolate(&trace.points, p.0, |q| q.f_m)).sum::<f64>() / n;
                    (rec, sim)
                }
                None => (0.0, 0.0),
            };
            let pts: Vec<Point> = data
                .points
                .iter()
                .map(|&(t, f)| {
                    let sim = interpolate(&trace.points, t, |p| p.f_m) - model_baseline;
                    Point {
                        x: t,
                        measured_raw: f,
                        measured: f - baseline,
                        sim_x: t,
                        simulated: sim,
                        error: sim - (f - baseline),
                    }
                })
                .collect();
            let curve = trace.points.iter().map(|p| (p.t, p.f_m - model_baseline)).collect();
            (baseline, model_baseline, pts, curve)
        }
        Kind::Concentric => {
            let t_r = al.release.expect("inertial");
            let needed = t_r + data.points.iter().fold(0.0_f64, |m, p| m.max(p.0));
            check_duration(data.kind, duration, needed)?;
            let pts: Vec<Point> = data
                .points
                .iter()
                .map(|&(t, v)| {
                    let sim = -interpolate(&trace.points, t_r + t, |p| p.v_m);
                    Point { x: t, measured_raw: v, measured: v, sim_x: t, simulated: sim, error: sim - v }
                })
                .collect();
            let curve = trace.points.iter().filter(|p| p.t >= t_r).map(|p| (p.t - t_r, -p.v_m)).collect();
            (0.0, 0.0, pts, curve)
        }
        Kind::QuickRelease => {
            let t_r = al.release.expect("inertial");
            let curve = lift_trajectory(&trace.points, t_r);
            if curve.len() < 2 {
                return Err(AlignError::NoTrajectory { count: curve.len(), release: t_r });
            }
            let v_s = data.points.iter().fold(0.0_f64, |m, p| m.max(p.0.abs())).max(1e-9);
            let f_s = data.points.iter().fold(0.0_f64, |m, p| m.max(p.1.abs())).max(1e-9);
            let pts: Vec<Point> = data
                .points
                .iter()
                .map(|&(v, f)| {
                    let (sv, sf, d) = nearest(&curve, (v, f), v_s, f_s);
                    let sign = if sf >= f { 1.0 } else { -1.0 };
                    Point { x: v, measured_raw: f, measured: f, sim_x: sv, simulated: sf, error: sign * d * f_s }
                })
                .collect();
            (0.0, 0.0, pts, curve)
        }
    };
    let errors: Vec<f64> = points.iter().map(|p: &Point| p.error).collect();
    let (rms, max_abs) = rms_max(&errors);
    Ok(Comparison { alignment: al, baseline, model_baseline, points, curve, rms, max_abs })
}

/// The record's points before the stimulus onset, over whose times an isometric
/// record's and its run's baselines are averaged, or `None` when no baseline is removed
/// (the record starts after the onset, or the model has a parallel elastic element and
/// makes the passive force itself). Shared with the tangent of the comparison
/// (`align_tangent.rs`).
pub(crate) fn baseline_points(scenario: &Scenario, data: &Dataset) -> Option<Vec<(f64, f64)>> {
    baseline_indices(scenario, data).map(|idx| idx.into_iter().map(|i| data.points[i]).collect())
}

/// The indices of [`baseline_points`] in the record (shared with the bootstrap, which
/// recomputes the baseline of each resampled record).
pub(crate) fn baseline_indices(scenario: &Scenario, data: &Dataset) -> Option<Vec<usize>> {
    if data.kind != Kind::Isometric || scenario.muscle().parallel.is_some() {
        return None;
    }
    let onset = onset(scenario.drive()).unwrap_or(f64::INFINITY);
    let before: Vec<usize> = (0..data.points.len()).filter(|&i| data.points[i].0 < onset).collect();
    (!before.is_empty()).then_some(before)
}

/// The phase-plane trajectory `(-dl_M/dt, F_M)` of the lift: from the release until the
/// load stops rising (shortening velocity back to zero after it became positive). What
/// follows (the load falling back, bouncing on the muscle) is not part of the records.
fn lift_trajectory(trace: &[TracePoint], t_r: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut rising = false;
    for p in trace.iter().filter(|p| p.t >= t_r) {
        let v = -p.v_m;
        if rising && v <= 0.0 {
            out.push((v, p.f_m));
            break;
        }
        rising |= v > 0.0;
        out.push((v, p.f_m));
    }
    out
}

fn check_duration(kind: Kind, duration: f64, needed: f64) -> Result<(), AlignError> {
    // The output grid may stop a rounding error short of `duration`.
    if needed > duration * (1.0 + 1e-9) {
        return Err(AlignError::TooShort { kind, duration, needed });
    }
    Ok(())
}

/// Linear interpolation of `f` over the trace at `t` (clamped to its ends).
fn interpolate(trace: &[TracePoint], t: f64, f: impl Fn(&TracePoint) -> f64) -> f64 {
    let i = trace.partition_point(|p| p.t < t);
    if i == 0 {
        return f(&trace[0]);
    }
    if i >= trace.len() {
        return f(&trace[trace.len() - 1]);
    }
    let (a, b) = (&trace[i - 1], &trace[i]);
    let h = b.t - a.t;
    if h <= 0.0 {
        return f(b);
    }
    let w = (t - a.t) / h;
    f(a) + w * (f(b) - f(a))
}

/// Nearest point of the polyline `curve` to `p` in the plane scaled by `(sx, sy)`:
/// `(x, y, distance in scaled units)`.
fn nearest(curve: &[(f64, f64)], p: (f64, f64), sx: f64, sy: f64) -> (f64, f64, f64) {
    let mut best = (curve[0].0, curve[0].1, f64::INFINITY);
    for w in curve.windows(2) {
        let (_, (qx, qy), d) = project_on_segment(w[0], w[1], p, sx, sy);
        if d < best.2 {
            best = (qx * sx, qy * sy, d);
        }
    }
    best
}

/// The point of segment `a`-`b` nearest to `p` in the plane scaled by `(sx, sy)`:
/// `(its position s in [0, 1] along the segment, the point in scaled units, the scaled
/// distance)`. Shared with the tangent of the comparison (`align_tangent.rs`).
pub(crate) fn project_on_segment(
    a: (f64, f64),
    b: (f64, f64),
    p: (f64, f64),
    sx: f64,
    sy: f64,
) -> (f64, (f64, f64), f64) {
    let (px, py) = (p.0 / sx, p.1 / sy);
    let (ax, ay) = (a.0 / sx, a.1 / sy);
    let (dx, dy) = (b.0 / sx - ax, b.1 / sy - ay);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 { (((px - ax) * dx + (py - ay) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (qx, qy) = (ax + s * dx, ay + s * dy);
    let d = ((px - qx).powi(2) + (py - qy).powi(2)).sqrt();
    (s, (qx, qy), d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_linear_and_clamped() {
        let tr: Vec<TracePoint> = (0..5).map(|i| TracePoint { t: i as f64 * 0.1, f_m: i as f64, v_m: 0.0 }).collect();
        assert!((interpolate(&tr, 0.25, |p| p.f_m) - 2.5).abs() < 1e-12);
        assert_eq!(interpolate(&tr, -1.0, |p| p.f_m), 0.0);
        assert_eq!(interpolate(&tr, 9.0, |p| p.f_m), 4.0);
    }

    #[test]
    fn nearest_point_on_a_scaled_polyline() {
        // A horizontal segment F = 10 N from v = 0 to 0.2 m/s; scales 0.2 m/s and 20 N.
        let curve = [(0.0, 10.0), (0.2, 10.0)];
        let (x, y, d) = nearest(&curve, (0.1, 12.0), 0.2, 20.0);
        assert!((x - 0.1).abs() < 1e-12 && (y - 10.0).abs() < 1e-12);
        assert!((d - 0.1).abs() < 1e-12, "2 N over a 20 N scale is 0.1, got {d}");
        // Beyond the end the nearest point is the end point: distance sqrt(0.5² + 0.1²).
        let (_, _, d) = nearest(&curve, (0.3, 12.0), 0.2, 20.0);
        assert!((d - (0.25f64 + 0.01).sqrt()).abs() < 1e-12);
    }

    /// A record made from the run itself compares with zero error, for every kind: the
    /// time axes, the sign of the velocity and the phase-plane pairing line up.
    #[test]
    fn a_record_taken_from_the_run_has_zero_error() {
        use crate::data::Dataset;
        use sedof_core::integrate::Control;
        let base = serde_json::json!({
            "name": "t", "duration": 0.05, "output": {"rate": 2000},
            "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
            "activation": 1.0,
            "protocol": {"type": "inertial", "length": 0.06, "release": 0.01, "mass": 0.8}
        });
        let tr = crate::sim::simulate(&base, &Control::default()).unwrap();
        let after: Vec<&TracePoint> = tr.points.iter().filter(|p| p.t >= 0.01 && p.t <= 0.03).collect();
        let text = |h: &str, f: &dyn Fn(&TracePoint) -> (f64, f64)| {
            let mut s = format!("{h}\n");
            for p in &after {
                let (x, y) = f(p);
                s.push_str(&format!("{x}\t{y}\n"));
            }
            s
        };
        let conc = Dataset::parse("c800.dat".as_ref(), &text("time\tvel", &|p| (p.t - 0.01, -p.v_m))).unwrap();
        let c = compare(&tr, &conc).unwrap();
        assert!(c.max_abs < 1e-9, "concentric: {}", c.max_abs);
        let qr = Dataset::parse("q800.dat".as_ref(), &text("vel\tforce", &|p| (-p.v_m, p.f_m))).unwrap();
        let c = compare(&tr, &qr).unwrap();
        assert!(c.max_abs < 1e-9, "quick release: {}", c.max_abs);
        // The run is not isometric, so an isometric record is refused with the rule.
        let iso = Dataset::parse("i100.dat".as_ref(), "time\tforce\n0\t1\n0.1\t2\n").unwrap();
        let e = compare(&tr, &iso).unwrap_err().to_string();
        assert!(e.contains("needs protocol.type = \"isometric\""), "{e}");
    }

    /// Issue 22: the passive baseline is removed only when the model has no PEE to make it.
    #[test]
    fn a_muscle_with_a_pee_is_compared_without_the_baseline() {
        use crate::data::Dataset;
        use sedof_core::integrate::Control;
        let mut v = serde_json::json!({
            "name": "t", "duration": 0.2, "output": {"rate": 1000},
            "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.2,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
            "activation": {"type": "steps", "points": [[0.0, 0.0], [0.1, 1.0]]},
            "protocol": {"type": "isometric", "length": 0.066}
        });
        // A record with 20 N passive force before the onset at 0.1 s.
        let rec = Dataset::parse("i110.dat".as_ref(), "time\tforce\n0.01\t20\n0.05\t20\n0.15\t50\n").unwrap();
        let without = compare(&crate::sim::simulate(&v, &Control::default()).unwrap(), &rec).unwrap();
        assert_eq!(without.baseline, 20.0);
        assert_eq!(without.points[0].measured, 0.0);
        v["muscle"]["parallel"] = serde_json::json!({"law": "linear", "slack_length": 0.05, "stiffness": 8000});
        let trace = crate::sim::simulate(&v, &Control::default()).unwrap();
        let with = compare(&trace, &rec).unwrap();
        assert_eq!(with.baseline, 0.0);
        assert_eq!(with.points[0].measured, 20.0);
        // The model's passive force (0 before the onset without a PEE) is compared as is.
        assert!(with.points[0].simulated > 10.0, "{}", with.points[0].simulated);
    }

    #[test]
    fn rms_and_max() {
        let (r, m) = rms_max(&[3.0, -4.0]);
        assert!((r - 12.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(m, 4.0);
    }
}

//! The derivative of [`crate::align::compare`]'s errors along one direction, given the
//! derivative of the simulated trace (`dF_M`, `d dl_M/dt` at every sample, from a run with
//! sensitivities) and of the release time. The segment, the interpolation weights and the
//! nearest point are those `compare` chooses; only their smooth dependence is
//! differentiated (a change of segment is a kink of the residual, as for any gradient).
//!
//! * Isometric: `r = F(t) - F_base - F_meas`, `dr = dF(t) - dF_base` interpolated alike
//!   (`F_base` the run's mean at the record's pre-stimulus times, when a baseline is
//!   removed).
//! * Concentric: `r = -v(t_r + t) - v_meas`, `dr = -(dv(t_r + t) + v'(t_r + t) · dt_r)`
//!   with `v'` the slope of the interpolated segment.
//! * Quick release: `r = ± F_s · |P - Q|` in the scaled plane, `Q` the nearest point of
//!   the trajectory; since `Q` minimises the distance, `d|P - Q| = -(P - Q)·dQ / |P - Q|`
//!   with `dQ` interpolated on `Q`'s segment.

use crate::align::{baseline_points, project_on_segment, AlignError, Alignment};
use crate::data::{Dataset, Kind};
use crate::sim::TracePoint;
use sedof_core::scenario::Scenario;

/// The derivative of one trace sample along a direction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TraceTangent {
    /// `dF_M` in N per unit of the direction.
    pub f_m: f64,
    /// `d(dl_M/dt)` in m/s per unit of the direction.
    pub v_m: f64,
}

/// The derivatives of the errors of `compare(trace, data)` along one direction: `dtrace`
/// per sample, `d_release` the release time's derivative (0 when it does not move).
pub fn compare_tangent(
    scenario: &Scenario,
    trace: &[TracePoint],
    dtrace: &[TraceTangent],
    d_release: f64,
    data: &Dataset,
) -> Result<Vec<f64>, AlignError> {
    let al = Alignment::new(scenario, data.kind)?;
    Ok(match data.kind {
        Kind::Isometric => {
            // The run's own pre-stimulus mean is removed (`align::baseline_points`): so is
            // its derivative.
            let d_base = baseline_points(scenario, data).map_or(0.0, |before| {
                before.iter().map(|p| interpolate(trace, dtrace, p.0, Signal::Force).0).sum::<f64>()
                    / before.len() as f64
            });
            data.points.iter().map(|&(t, _)| interpolate(trace, dtrace, t, Signal::Force).0 - d_base).collect()
        }
        Kind::Concentric => {
            let t_r = al.release.expect("inertial");
            data.points
                .iter()
                .map(|&(t, _)| {
                    let (dv, slope) = interpolate(trace, dtrace, t_r + t, Signal::Velocity);
                    -(dv + slope * d_release)
                })
                .collect()
        }
        Kind::QuickRelease => {
            let t_r = al.release.expect("inertial");
            let (curve, dcurve) = lift_trajectory(trace, dtrace, t_r);
            if curve.len() < 2 {
                return Err(AlignError::NoTrajectory { count: curve.len(), release: t_r });
            }
            let v_s = data.points.iter().fold(0.0_f64, |m, p| m.max(p.0.abs())).max(1e-9);
            let f_s = data.points.iter().fold(0.0_f64, |m, p| m.max(p.1.abs())).max(1e-9);
            data.points
                .iter()
                .map(|&(v, f)| {
                    let (sf, _, dd) = nearest(&curve, &dcurve, (v, f), v_s, f_s);
                    let sign = if sf >= f { 1.0 } else { -1.0 };
                    sign * dd * f_s
                })
                .collect()
        }
    })
}

/// Which signal of the trace a record compares.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Signal {
    Force,
    Velocity,
}

/// `(d value, slope of the value)` of `align`'s linear interpolation at `t` (same
/// segment, same clamping to the ends).
fn interpolate(trace: &[TracePoint], d: &[TraceTangent], t: f64, s: Signal) -> (f64, f64) {
    let val = |p: &TracePoint| if s == Signal::Force { p.f_m } else { p.v_m };
    let dval = |p: &TraceTangent| if s == Signal::Force { p.f_m } else { p.v_m };
    let i = trace.partition_point(|p| p.t < t);
    if i == 0 {
        return (dval(&d[0]), 0.0);
    }
    if i >= trace.len() {
        return (dval(&d[trace.len() - 1]), 0.0);
    }
    let (a, b) = (&trace[i - 1], &trace[i]);
    let h = b.t - a.t;
    if h <= 0.0 {
        return (dval(&d[i]), 0.0);
    }
    let w = (t - a.t) / h;
    (dval(&d[i - 1]) + w * (dval(&d[i]) - dval(&d[i - 1])), (val(b) - val(a)) / h)
}

/// `align`'s lift trajectory `(-dl_M/dt, F_M)` with its derivative.
#[allow(clippy::type_complexity)]
fn lift_trajectory(trace: &[TracePoint], d: &[TraceTangent], t_r: f64) -> (Vec<(f64, f64)>, Vec<(f64, f64)>) {
    let (mut out, mut dout) = (Vec::new(), Vec::new());
    let mut rising = false;
    for (p, dp) in trace.iter().zip(d).filter(|(p, _)| p.t >= t_r) {
        let v = -p.v_m;
        out.push((v, p.f_m));
        dout.push((-dp.v_m, dp.f_m));
        if rising && v <= 0.0 {
            break;
        }
        rising |= v > 0.0;
    }
    (out, dout)
}

/// `align`'s nearest point of the polyline to `p` in the scaled plane: `(its force,
/// distance, d distance)`.
fn nearest(curve: &[(f64, f64)], dcurve: &[(f64, f64)], p: (f64, f64), sx: f64, sy: f64) -> (f64, f64, f64) {
    let (px, py) = (p.0 / sx, p.1 / sy);
    let mut best = (curve[0].1, f64::INFINITY, 0.0);
    for (w, dw) in curve.windows(2).zip(dcurve.windows(2)) {
        let (s, (qx, qy), d) = project_on_segment(w[0], w[1], p, sx, sy);
        if d < best.1 {
            // dQ on the segment at the same s (the envelope theorem covers the interior
            // optimum; at an end the end point moves).
            let dqx = (dw[0].0 + s * (dw[1].0 - dw[0].0)) / sx;
            let dqy = (dw[0].1 + s * (dw[1].1 - dw[0].1)) / sy;
            let dd = if d > 0.0 { -((px - qx) * dqx + (py - qy) * dqy) / d } else { 0.0 };
            best = (qy * sy, d, dd);
        }
    }
    best
}

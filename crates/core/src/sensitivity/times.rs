//! The protocol's times and the input signal over a [`Real`]: which scenario field sets
//! each stop time, and the input signal's points lifted so that a phase's input piece
//! (its value at the phase start and its slope, as `Signal::piece_at` gives them) carries
//! derivatives with respect to the points' times and values.
//!
//! A stop time `τ(p)` that moves with a parameter gets the jump condition of `run.rs`;
//! its lanes are [`stop_time`]'s. Inside a phase, quantities that are linear in time
//! from the phase start (`l_M = l_0 + v · (t - t_0)`, the input `u_0 + u' · (t - t_0)`)
//! take the start `t_0` over `R` too.

use super::params::Field;
use super::real::Real;
use crate::model::activation::Signal;
use crate::scenario::Protocol;

/// The input signal (activation or excitation) over `R`.
#[derive(Debug, Clone)]
pub(crate) enum SignalR<R> {
    Constant(R),
    Steps(Vec<(R, R)>),
    Ramps(Vec<(R, R)>),
}

impl<R: Real> SignalR<R> {
    /// `s` with the lanes `lift(x, field)` on its points' times and values.
    pub fn new(s: &Signal, lift: &dyn Fn(f64, Field) -> R) -> Self {
        let points = |p: &[(f64, f64)]| -> Vec<(R, R)> {
            p.iter()
                .enumerate()
                .map(|(k, (t, x))| (lift(*t, Field::SignalTime(k as u16)), lift(*x, Field::SignalValue(k as u16))))
                .collect()
        };
        match s {
            Signal::Constant(x) => SignalR::Constant(lift(*x, Field::SignalValue(0))),
            Signal::Steps(p) => SignalR::Steps(points(p)),
            Signal::Ramps(p) => SignalR::Ramps(points(p)),
        }
    }

    /// `(value at t, slope)` of the piece in force from `t` on, `t_r` being `t` over `R`
    /// (`Signal::piece_at`, the same operations).
    pub fn piece_at(&self, t: f64, t_r: R) -> (R, R) {
        let z = R::cst(0.0);
        match self {
            SignalR::Constant(v) => (*v, z),
            SignalR::Steps(points) => {
                let k = points.partition_point(|p| p.0.re() <= t);
                (points[k.saturating_sub(1)].1, z)
            }
            SignalR::Ramps(points) => {
                let k = points.partition_point(|p| p.0.re() <= t);
                if k == 0 {
                    (points[0].1, z)
                } else if k == points.len() {
                    (points[k - 1].1, z)
                } else {
                    let (t0, v0) = points[k - 1];
                    let (t1, v1) = points[k];
                    let slope = (v1 - v0) / (t1 - t0);
                    (v0 + slope * (t_r - t0), slope)
                }
            }
        }
    }
}

/// Every time the protocol and the input signal name, with the field that sets it (none
/// for the points of a length table, which are not differentiated).
pub(crate) fn time_fields(protocol: &Protocol, signal: &Signal) -> Vec<(f64, Option<Field>)> {
    let mut out: Vec<(f64, Option<Field>)> = match protocol {
        Protocol::Isometric { .. } => Vec::new(),
        Protocol::Isovelocity { start, stop, .. } => {
            std::iter::once((*start, Some(Field::RampStart))).chain(stop.map(|s| (s, Some(Field::RampStop)))).collect()
        }
        Protocol::LengthSteps { steps, .. } => {
            steps.iter().enumerate().map(|(k, s)| (s.0, Some(Field::StepTime(k as u16)))).collect()
        }
        Protocol::LengthTable { points } => points.iter().map(|p| (p.0, None)).collect(),
        Protocol::Isotonic { release, .. } | Protocol::Inertial { release, .. } => {
            vec![(*release, Some(Field::Release))]
        }
    };
    out.extend(signal.breakpoints().into_iter().enumerate().map(|(k, t)| (t, Some(Field::SignalTime(k as u16)))));
    out
}

/// A stop time `t` over `R`: its value, with the lanes of every field that sets it.
pub(crate) fn stop_time<R: Real>(times: &[(f64, Option<Field>)], t: f64, lift: &dyn Fn(f64, Field) -> R) -> R {
    times.iter().filter(|(x, f)| *x == t && f.is_some()).fold(R::cst(t), |acc, (x, f)| {
        let f = f.expect("filtered");
        acc + (lift(*x, f) - *x)
    })
}

//! The sweep as one MCAP file (for Foxglove): every run's samples and the steady points.
//!
//! `sedof-output`'s MCAP sink holds one run per file, so a sweep gets its own small
//! layout, written through the output crate's [`MessageFile`] in either encoding of the
//! run files (protobuf by default, JSON on request; schemas and messages generated from
//! the field lists below, as for the run files):
//!
//! * `/hill/samples`: one message per output sample of every run, with the run index,
//!   its mode and target, the run's own time `t` and the mechanics (lengths, velocities,
//!   forces, `kappa_eff`). Names, units and descriptions of these quantities are the
//!   ones of the run files (the quantity table,
//!   [`sedof_core::problem::quantity::QUANTITIES`]; Fig. 1 and Eq. 8 of the paper).
//! * `/hill/points`: one message per run, at the run's end: the steady point
//!   (`f_m`, `v_m`, shortening velocity `-dl_M/dt`, `settled`, settle time, spread).
//! * `/hill/curve`: one message at log time 0 with the settled points as lists in order
//!   of force (`shortening_velocity`, `f_m`) and the closed-form force at each velocity
//!   (`predicted_f_m`, Eq. 9 = Eq. 10 with Eqs. 13-14), and beside them the closed form
//!   densely (`curve_shortening_velocity`, `curve_f_m`: [`CURVE_POINTS`] points from 0
//!   to `l_M,max`, Eq. 15): Foxglove's x-y plot pairs the elements of arrays of one
//!   message against one x list, not fields of successive messages.
//! * Metadata `hill`: scenario name, closure, the fitted and predicted `A`, `B`, `F_M,0`
//!   (Eqs. 10, 13-14).
//!
//! Runs are laid end to end on the log-time axis (run `k` starts where run `k - 1`
//! ended, in job order), so a plot over log time shows the sweep as one record and no two
//! runs overlap. Log time = publish time, in ns. The bytes depend only on the analysis
//! (zstd level 1 on whole chunks, no wall-clock time).

use crate::sweep::{SteadyPoint, Trace};
use crate::Analysis;
use sedof_output::mcap::{Encoding, Field, Get, McapOptions, MessageFile};
use std::collections::BTreeMap;
use std::io::{self, Write};

/// One message of `/hill/samples`: a recorded output sample of run `run`.
struct SweepSample {
    run: u64,
    mode: &'static str,
    target: f64,
    trace: Trace,
}

/// One message of `/hill/points`: the steady point of run `run`.
struct SweepPoint {
    run: u64,
    point: SteadyPoint,
}

/// Points of the dense closed form on `/hill/curve`.
pub const CURVE_POINTS: usize = 101;

/// The one message of `/hill/curve`: the settled points as lists, in order of force, and
/// the closed form densely from 0 to `l_M,max`.
struct SweepCurve {
    shortening_velocity: Vec<f64>,
    f_m: Vec<f64>,
    predicted_f_m: Vec<f64>,
    curve_shortening_velocity: Vec<f64>,
    curve_f_m: Vec<f64>,
}

impl SweepCurve {
    /// The settled points with finite force and velocity, sorted by force, and the
    /// closure's closed-form force at each velocity (Eq. 9, the hyperbola of Eq. 10 with
    /// `A`, `B` of Eqs. 13-14).
    fn of(a: &Analysis) -> Self {
        let s = &a.setup;
        let mut pts: Vec<(f64, f64, f64)> = a
            .points
            .iter()
            .filter(|p| p.settled && p.f_m.is_finite() && p.v_m.is_finite())
            .filter_map(|p| {
                let predicted = s.predicted.force(p.v_m, s.f_m0).filter(|f| f.is_finite())?;
                Some((p.f_m, -p.v_m, predicted))
            })
            .collect();
        pts.sort_by(|x, y| x.0.total_cmp(&y.0));
        // The hyperbola itself, evenly in shortening velocity from 0 (F_M,0) to l_M,max
        // (F_M = 0, Eq. 15): an x-y plot draws it as a smooth line (through the settled
        // velocities alone its last segment was a straight chord to the axis).
        let v_max = s.v_max();
        let curve_v: Vec<f64> = (0..CURVE_POINTS).map(|i| v_max * i as f64 / (CURVE_POINTS - 1) as f64).collect();
        let curve_f: Vec<f64> = curve_v
            .iter()
            .map(|&v| s.predicted.force(-v, s.f_m0).filter(|f| f.is_finite()).map_or(0.0, |f| f.max(0.0)))
            .collect();
        SweepCurve {
            shortening_velocity: pts.iter().map(|p| p.1).collect(),
            f_m: pts.iter().map(|p| p.0).collect(),
            predicted_f_m: pts.iter().map(|p| p.2).collect(),
            curve_shortening_velocity: curve_v,
            curve_f_m: curve_f,
        }
    }
}

fn curve_fields() -> Vec<Field<SweepCurve>> {
    vec![
        Field::new(
            "shortening_velocity",
            "m/s",
            "Steady shortening velocity -dl_M/dt of each settled run, in order of force",
            Get::Nums(|c| &c.shortening_velocity),
        ),
        Field::new("f_m", "N", "Steady muscle force of each settled run, in order of force", Get::Nums(|c| &c.f_m)),
        Field::new(
            "predicted_f_m",
            "N",
            "Closed-form force at that velocity (Eq. 9; Hill's hyperbola, Eq. 10, with A and B of Eqs. 13-14)",
            Get::Nums(|c| &c.predicted_f_m),
        ),
        Field::new(
            "curve_shortening_velocity",
            "m/s",
            "Shortening velocity -dl_M/dt of the closed form: 101 points evenly from 0 to l_M,max (Eq. 15)",
            Get::Nums(|c| &c.curve_shortening_velocity),
        ),
        Field::new(
            "curve_f_m",
            "N",
            "Closed-form force at each of curve_shortening_velocity (Eq. 9 = Eq. 10 with A and B of Eqs. 13-14)",
            Get::Nums(|c| &c.curve_f_m),
        ),
    ]
}

/// The names of the sweep modes (kept in step with [`Mode::name`] by a test).
const MODES: [&str; 3] = ["isotonic", "isovelocity", "inertial"];

/// The sample quantities a sweep sample carries, read from its [`Trace`]; unit and
/// description come from the quantity table.
const TRACED: [(&str, Get<SweepSample>); 9] = [
    ("t", Get::Num(|s| s.trace.t)),
    ("l_m", Get::Num(|s| s.trace.l_m)),
    ("l_se", Get::Num(|s| s.trace.l_se)),
    ("l_ae", Get::Num(|s| s.trace.l_ae)),
    ("v_m", Get::Num(|s| s.trace.v_m)),
    ("v_se", Get::Num(|s| s.trace.v_se)),
    ("f_m", Get::Num(|s| s.trace.f_m)),
    ("f_ae", Get::Num(|s| s.trace.f_ae)),
    ("kappa_eff", Get::Opt(|s| s.trace.kappa_eff)),
];

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn sample_fields() -> io::Result<Vec<Field<SweepSample>>> {
    let mut fields = vec![
        Field::new("run", "1", "Run index in job order", Get::Int(|s: &SweepSample| s.run)),
        Field::new(
            "mode",
            "1",
            "Force clamp, isovelocity ramp or mass release",
            Get::Str(|s: &SweepSample| s.mode, &MODES),
        ),
        Field::new(
            "target",
            "N or m/s",
            "Clamp force (isotonic) or ramp velocity dl_M/dt (isovelocity)",
            Get::Num(|s: &SweepSample| s.target),
        ),
    ];
    for (name, get) in TRACED {
        let f =
            Field::quantity(name, get).ok_or_else(|| io::Error::other(format!("{name} is not a sample quantity")))?;
        fields.push(f);
    }
    Ok(fields)
}

fn point_fields() -> Vec<Field<SweepPoint>> {
    vec![
        Field::new("run", "1", "Run index in job order", Get::Int(|p: &SweepPoint| p.run)),
        Field::new(
            "mode",
            "1",
            "Force clamp, isovelocity ramp or mass release",
            Get::Str(|p: &SweepPoint| p.point.job.mode.name(), &MODES),
        ),
        Field::new(
            "target",
            "N or m/s",
            "Clamp force (isotonic) or ramp velocity dl_M/dt (isovelocity)",
            Get::Num(|p: &SweepPoint| p.point.job.target),
        ),
        Field::new("f_m", "N", "Muscle force at the end of the run", Get::Opt(|p: &SweepPoint| finite(p.point.f_m))),
        Field::new("v_m", "m/s", "dl_M/dt at the end of the run", Get::Opt(|p: &SweepPoint| finite(p.point.v_m))),
        Field::new(
            "shortening_velocity",
            "m/s",
            "-dl_M/dt at the end of the run, Hill's v",
            Get::Opt(|p: &SweepPoint| finite(-p.point.v_m)),
        ),
        Field::new(
            "settled",
            "1",
            "Whether the steady-state criterion was met",
            Get::Bool(|p: &SweepPoint| p.point.settled),
        ),
        Field::new(
            "t_settle",
            "s",
            "Time after the release or ramp start at which the run ended",
            Get::Num(|p: &SweepPoint| p.point.t),
        ),
        Field::new(
            "spread",
            "1",
            "Relative spread of the watched quantity over the last window",
            Get::Opt(|p: &SweepPoint| finite(p.point.spread)),
        ),
    ]
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// Writes the analysis' recorded runs (see [`crate::Options::record`]) and points as MCAP
/// in `encoding`.
pub fn write_mcap<W: Write>(out: W, a: &Analysis, encoding: Encoding) -> io::Result<W> {
    let library = format!("sedof-hill {}", env!("CARGO_PKG_VERSION"));
    let mut w = MessageFile::new(out, &library, &McapOptions { encoding, ..McapOptions::default() })?;
    let s = &a.setup;
    let mut meta = BTreeMap::new();
    meta.insert("scenario".to_string(), s.original.name().to_string());
    meta.insert("closure_kappa".to_string(), s.predicted.kappa.to_string());
    meta.insert("predicted_a".to_string(), s.predicted.a(s.f_m0).to_string());
    meta.insert("predicted_b".to_string(), s.predicted.b().to_string());
    meta.insert("predicted_f_m0".to_string(), s.f_m0.to_string());
    if let Ok(f) = &a.fit {
        meta.insert("fit_a".to_string(), f.a.to_string());
        meta.insert("fit_b".to_string(), f.b.to_string());
        meta.insert("fit_f_m0".to_string(), f.f_m0.to_string());
        meta.insert("fit_rms".to_string(), f.rms.to_string());
    }
    w.metadata("hill", &meta)?;
    let samples_ch =
        w.channel("/hill/samples", "sedof.HillSample", "One output sample of one sweep run", sample_fields()?)?;
    let points_ch =
        w.channel("/hill/points", "sedof.HillPoint", "The steady point of one sweep run", point_fields())?;
    let curve_ch = w.channel(
        "/hill/curve",
        "sedof.HillCurve",
        "The settled points as lists at log time 0, for an x-y plot of the hyperbola",
        curve_fields(),
    )?;
    w.message(&curve_ch, 0, &SweepCurve::of(a))?;
    let mut offset = 0.0;
    for (k, p) in a.points.iter().enumerate() {
        let traces = a.traces.get(k).map_or(&[][..], |v| &v[..]);
        let (run, mode, target) = (k as u64, p.job.mode.name(), p.job.target);
        for tr in traces {
            w.message(&samples_ch, ns(offset + tr.t), &SweepSample { run, mode, target, trace: *tr })?;
        }
        let end = traces.last().map_or(p.t + crate::sweep::HOLD, |t| t.t);
        w.message(&points_ch, ns(offset + end), &SweepPoint { run, point: p.clone() })?;
        // Next run starts one output interval after this one ended.
        offset += end + 1.0 / a.setup.base.output().rate.max(1.0);
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Mode;
    use sedof_core::problem::quantity::{self, Read};

    /// Every traced quantity is in the table, optional exactly where the table's is.
    #[test]
    fn the_sweep_samples_take_their_quantities_from_the_table() {
        for (name, get) in TRACED {
            let q = quantity::find(name).unwrap();
            assert_eq!(matches!(get, Get::Opt(_)), matches!(q.read, Read::Opt(_)), "{name}");
        }
        let fields = sample_fields().unwrap();
        assert_eq!(fields.len(), 3 + TRACED.len());
        let tr =
            Trace { t: 1.0, l_m: 2.0, l_se: 3.0, l_ae: 4.0, v_m: 5.0, v_se: 6.0, f_m: 7.0, f_ae: 8.0, kappa_eff: None };
        let s = SweepSample { run: 0, mode: "isotonic", target: 0.0, trace: tr };
        let got: Vec<Option<f64>> = TRACED
            .iter()
            .map(|(_, g)| match g {
                Get::Num(g) => Some(g(&s)),
                Get::Opt(g) => g(&s),
                _ => unreachable!(),
            })
            .collect();
        let want: Vec<Option<f64>> = (1..=8).map(|k| Some(f64::from(k))).chain([None]).collect();
        assert_eq!(got, want);
    }

    #[test]
    fn mode_names_match_the_sweep() {
        assert_eq!([Mode::Isotonic, Mode::Isovelocity, Mode::Inertial].map(Mode::name), MODES);
    }
}

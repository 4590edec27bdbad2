//! The sweep as one MCAP file (for Foxglove): every run's samples and the steady points.
//!
//! `sedof-output`'s MCAP sink holds one run per file, so a sweep gets its own small
//! layout, with JSON messages and JSON-Schema schemas like the run files, written through
//! the output crate's own file writer ([`JsonMcap`]):
//!
//! * `/hill/samples`: one message per output sample of every run, with the run index,
//!   its mode and target, the run's own time `t` and the mechanics (lengths, velocities,
//!   forces, `kappa_eff`). Names, units and descriptions of these quantities are the
//!   ones of the run files (the quantity table,
//!   [`sedof_core::problem::quantity::QUANTITIES`]; Fig. 1 and Eq. 8 of the paper).
//! * `/hill/points`: one message per run, at the run's end: the steady point
//!   (`f_m`, `v_m`, shortening velocity `-dl_M/dt`, `settled`, settle time, spread).
//! * Metadata `hill`: scenario name, closure, the fitted and predicted `A`, `B`, `F_M,0`
//!   (Eqs. 10, 13-14).
//!
//! Runs are laid end to end on the log-time axis (run `k` starts where run `k - 1`
//! ended, in job order), so a plot over log time shows the sweep as one record and no two
//! runs overlap. Log time = publish time, in ns. The bytes depend only on the analysis
//! (zstd level 1 on whole chunks, no wall-clock time).

use crate::sweep::Trace;
use crate::Analysis;
use sedof_core::problem::quantity::{self, Read};
use sedof_output::mcap::{JsonMcap, McapOptions};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::io::{self, Write};

/// How a sweep sample's quantity is read from its [`Trace`].
type FromTrace = fn(&Trace) -> Option<f64>;

/// The sample quantities a sweep sample carries, read from its [`Trace`]; name, unit and
/// description come from the quantity table.
const TRACED: [(&str, FromTrace); 9] = [
    ("t", |r| Some(r.t)),
    ("l_m", |r| Some(r.l_m)),
    ("l_se", |r| Some(r.l_se)),
    ("l_ae", |r| Some(r.l_ae)),
    ("v_m", |r| Some(r.v_m)),
    ("v_se", |r| Some(r.v_se)),
    ("f_m", |r| Some(r.f_m)),
    ("f_ae", |r| Some(r.f_ae)),
    ("kappa_eff", |r| r.kappa_eff),
];

/// A property's schema and whether every message has it.
type Prop = (Value, bool);

fn prop(kind: &str, unit: &str, doc: &str) -> Prop {
    (json!({"type": kind, "description": format!("{doc} [{unit}]")}), true)
}

/// A number that may be undefined: left out of the message then. Foxglove rejects a
/// whole channel whose schema has a type list such as `["number", "null"]`, so optional
/// numbers are plain numbers that are not required (as in the run files).
fn opt(unit: &str, doc: &str) -> Prop {
    (json!({"type": "number", "description": format!("{doc}; absent where undefined [{unit}]")}), false)
}

/// The property of a sample quantity, as the run files describe it.
fn quantity_prop(name: &str) -> io::Result<Prop> {
    let q = quantity::find(name).ok_or_else(|| io::Error::other(format!("{name} is not a sample quantity")))?;
    let p = json!({"type": "number", "description": format!("{} [{}]", q.doc, q.unit)});
    Ok((p, matches!(q.read, Read::Num(_))))
}

fn schema(title: &str, description: &str, props: &[(&str, Prop)]) -> Value {
    let mut map = Map::new();
    for (k, (v, _)) in props {
        map.insert((*k).to_string(), v.clone());
    }
    let required: Vec<&str> = props.iter().filter(|p| p.1 .1).map(|p| p.0).collect();
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title, "description": description, "type": "object",
        "properties": map, "required": required, "additionalProperties": false,
    })
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// The message bytes of `v` with undefined (null) fields left out.
fn message(mut v: Value) -> Vec<u8> {
    if let Value::Object(m) = &mut v {
        m.retain(|_, x| !x.is_null());
    }
    serde_json::to_vec(&v).expect("JSON")
}

/// Writes the analysis' recorded runs (see [`crate::Options::record`]) and points as MCAP.
pub fn write_mcap<W: Write>(out: W, a: &Analysis) -> io::Result<W> {
    let library = format!("sedof-hill {}", env!("CARGO_PKG_VERSION"));
    let mut w = JsonMcap::new(out, &library, &McapOptions::default())?;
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
    let mode = (
        json!({"type": "string", "enum": ["isotonic", "isovelocity"], "description": "force clamp or isovelocity ramp [-]"}),
        true,
    );
    let run = (json!({"type": "integer", "minimum": 0, "description": "run index in job order [-]"}), true);
    let target = prop("number", "N or m/s", "clamp force (isotonic) or ramp velocity dl_M/dt (isovelocity)");
    let mut sample_props = vec![("run", run.clone()), ("mode", mode.clone()), ("target", target.clone())];
    for (name, _) in TRACED {
        sample_props.push((name, quantity_prop(name)?));
    }
    let sample_schema = schema("sedof.HillSample", "One output sample of one sweep run", &sample_props);
    let point_schema = schema(
        "sedof.HillPoint",
        "The steady point of one sweep run",
        &[
            ("run", run),
            ("mode", mode),
            ("target", target),
            ("f_m", opt("N", "muscle force at the end of the run")),
            ("v_m", opt("m/s", "dl_M/dt at the end of the run")),
            ("shortening_velocity", opt("m/s", "-dl_M/dt, Hill's v")),
            ("settled", prop("boolean", "-", "whether the steady-state criterion was met")),
            ("t_settle", prop("number", "s", "time after the release or ramp start at which the run ended")),
            ("spread", opt("-", "spread of the watched quantity over the last window, relative")),
        ],
    );
    let samples_ch = w.channel("/hill/samples", "sedof.HillSample", &sample_schema)?;
    let points_ch = w.channel("/hill/points", "sedof.HillPoint", &point_schema)?;
    let mut offset = 0.0;
    for (k, p) in a.points.iter().enumerate() {
        let traces = a.traces.get(k).map_or(&[][..], |v| &v[..]);
        for tr in traces {
            let mut msg = Map::new();
            msg.insert("run".into(), json!(k));
            msg.insert("mode".into(), json!(p.job.mode.name()));
            msg.insert("target".into(), json!(p.job.target));
            for (name, read) in TRACED {
                msg.insert(name.into(), read(tr).map_or(Value::Null, num));
            }
            w.message(samples_ch, ns(offset + tr.t), &message(Value::Object(msg)))?;
        }
        let end = traces.last().map_or(p.t + crate::sweep::HOLD, |t| t.t);
        let msg = json!({
            "run": k, "mode": p.job.mode.name(), "target": p.job.target, "f_m": num(p.f_m), "v_m": num(p.v_m),
            "shortening_velocity": num(-p.v_m), "settled": p.settled, "t_settle": p.t, "spread": num(p.spread),
        });
        w.message(points_ch, ns(offset + end), &message(msg))?;
        // Next run starts one output interval after this one ended.
        offset += end + 1.0 / a.setup.base.output().rate.max(1.0);
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every traced quantity is in the table, with the table's unit in its description.
    #[test]
    fn the_sweep_samples_describe_their_quantities_from_the_table() {
        for (name, _) in TRACED {
            let (p, required) = quantity_prop(name).unwrap();
            let q = quantity::find(name).unwrap();
            assert_eq!(p["description"], format!("{} [{}]", q.doc, q.unit));
            assert_eq!(required, name != "kappa_eff", "{name}");
        }
        let tr =
            Trace { t: 1.0, l_m: 2.0, l_se: 3.0, l_ae: 4.0, v_m: 5.0, v_se: 6.0, f_m: 7.0, f_ae: 8.0, kappa_eff: None };
        let got: Vec<Option<f64>> = TRACED.iter().map(|(_, r)| r(&tr)).collect();
        let want: Vec<Option<f64>> = (1..=8).map(|k| Some(f64::from(k))).chain([None]).collect();
        assert_eq!(got, want);
    }
}

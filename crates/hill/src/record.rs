//! The sweep as one MCAP file (for Foxglove): every run's samples and the steady points.
//!
//! `sedof-output`'s MCAP sink holds one run per file, so a sweep gets its own small
//! layout, with JSON messages and JSON-Schema schemas like the run files:
//!
//! * `/hill/samples`: one message per output sample of every run, with the run index,
//!   its mode and target, the run's own time `t` and the mechanics (lengths, velocities,
//!   forces, `kappa_eff`).
//! * `/hill/points`: one message per run, at the run's end: the steady point
//!   (`f_m`, `v_m`, shortening velocity `-dl_M/dt`, `settled`, settle time, spread).
//! * Metadata `hill`: scenario name, closure, the fitted and predicted `A`, `B`, `F_M,0`.
//!
//! Runs are laid end to end on the log-time axis (run `k` starts where run `k - 1`
//! ended, in job order), so a plot over log time shows the sweep as one record and no two
//! runs overlap. Log time = publish time, in ns. The bytes depend only on the analysis
//! (single-threaded zstd, no wall-clock time).

use crate::Analysis;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::io::{self, Seek, Write};

fn mcap_err(e: mcap::McapError) -> io::Error {
    match e {
        mcap::McapError::Io(e) => e,
        e => io::Error::other(e),
    }
}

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

fn schema(title: &str, description: &str, props: &[(&str, Prop)]) -> Vec<u8> {
    let mut map = serde_json::Map::new();
    for (k, (v, _)) in props {
        map.insert((*k).to_string(), v.clone());
    }
    let required: Vec<&str> = props.iter().filter(|p| p.1 .1).map(|p| p.0).collect();
    serde_json::to_vec(&json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title, "description": description, "type": "object",
        "properties": map, "required": required, "additionalProperties": false,
    }))
    .expect("schema is JSON")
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
pub fn write_mcap<W: Write + Seek>(out: W, a: &Analysis) -> io::Result<W> {
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .profile("")
        .library(format!("sedof-hill {}; {}", env!("CARGO_PKG_VERSION"), mcap::LIBRARY_IDENTIFIER))
        .create(out)
        .map_err(mcap_err)?;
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
    w.write_metadata(&mcap::records::Metadata { name: "hill".into(), metadata: meta }).map_err(mcap_err)?;
    let mode = (
        json!({"type": "string", "enum": ["isotonic", "isovelocity"], "description": "force clamp or isovelocity ramp [-]"}),
        true,
    );
    let run = (json!({"type": "integer", "minimum": 0, "description": "run index in job order [-]"}), true);
    let target = prop("number", "N or m/s", "clamp force (isotonic) or ramp velocity dl_M/dt (isovelocity)");
    let sample_schema = schema(
        "sedof.HillSample",
        "One output sample of one sweep run",
        &[
            ("run", run.clone()),
            ("mode", mode.clone()),
            ("target", target.clone()),
            ("t", prop("number", "s", "time from the run's start")),
            ("l_m", prop("number", "m", "muscle length")),
            ("l_se", prop("number", "m", "serial element length")),
            ("l_ae", prop("number", "m", "active element length")),
            ("v_m", prop("number", "m/s", "dl_M/dt (shortening negative)")),
            ("v_se", prop("number", "m/s", "dl_SE/dt")),
            ("f_m", prop("number", "N", "muscle force")),
            ("f_ae", prop("number", "N", "active element force")),
            ("kappa_eff", opt("-", "(dl_SE/dt)/(dl_M/dt), while the muscle moves")),
        ],
    );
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
    let empty = BTreeMap::new();
    let sid = w.add_schema("sedof.HillSample", "jsonschema", &sample_schema).map_err(mcap_err)?;
    let samples_ch = w.add_channel(sid, "/hill/samples", "json", &empty).map_err(mcap_err)?;
    let pid = w.add_schema("sedof.HillPoint", "jsonschema", &point_schema).map_err(mcap_err)?;
    let points_ch = w.add_channel(pid, "/hill/points", "json", &empty).map_err(mcap_err)?;
    let (mut seq_s, mut seq_p) = (0u32, 0u32);
    let mut offset = 0.0;
    for (k, p) in a.points.iter().enumerate() {
        let traces = a.traces.get(k).map_or(&[][..], |v| &v[..]);
        for tr in traces {
            let msg = json!({
                "run": k, "mode": p.job.mode.name(), "target": p.job.target, "t": tr.t,
                "l_m": tr.l_m, "l_se": tr.l_se, "l_ae": tr.l_ae, "v_m": tr.v_m, "v_se": tr.v_se,
                "f_m": tr.f_m, "f_ae": tr.f_ae, "kappa_eff": tr.kappa_eff,
            });
            let time = ns(offset + tr.t);
            let header = mcap::records::MessageHeader {
                channel_id: samples_ch,
                sequence: seq_s,
                log_time: time,
                publish_time: time,
            };
            seq_s = seq_s.wrapping_add(1);
            w.write_to_known_channel(&header, &message(msg)).map_err(mcap_err)?;
        }
        let end = traces.last().map_or(p.t + crate::sweep::HOLD, |t| t.t);
        let msg = json!({
            "run": k, "mode": p.job.mode.name(), "target": p.job.target, "f_m": num(p.f_m), "v_m": num(p.v_m),
            "shortening_velocity": num(-p.v_m), "settled": p.settled, "t_settle": p.t, "spread": num(p.spread),
        });
        let time = ns(offset + end);
        let header =
            mcap::records::MessageHeader { channel_id: points_ch, sequence: seq_p, log_time: time, publish_time: time };
        seq_p = seq_p.wrapping_add(1);
        w.write_to_known_channel(&header, &message(msg)).map_err(mcap_err)?;
        // Next run starts one output interval after this one ended.
        offset += end + 1.0 / a.setup.base.output().rate.max(1.0);
    }
    w.finish().map_err(mcap_err)?;
    Ok(w.into_inner())
}

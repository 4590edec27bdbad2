//! The shipped Foxglove layouts (`docs/foxglove/*-layout.json`, issue 19) against the files
//! they are for: valid JSON; every panel titled under both keys the apps read
//! (`foxglovePanelTitle`, `lichtblickPanelTitle`); every plot with axis labels that carry
//! the units of what it draws, a legend outside the plot area; every message path naming
//! a channel and a field that `sedof run` (protobuf and JSON) or `sedof hill` really write.

use crate::common::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// Per topic: schema name and each field's unit (empty where the file gives none).
type Channels = BTreeMap<String, (String, BTreeMap<String, String>)>;

/// Reads a varint at `*at`.
fn varint(b: &[u8], at: &mut usize) -> u64 {
    let (mut v, mut shift) = (0u64, 0);
    loop {
        let byte = b[*at];
        *at += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte < 0x80 {
            return v;
        }
        shift += 7;
    }
}

/// The length-delimited fields of a protobuf message, as `(number, bytes)`.
fn fields(b: &[u8]) -> Vec<(u64, &[u8])> {
    let (mut out, mut at) = (Vec::new(), 0);
    while at < b.len() {
        let key = varint(b, &mut at);
        match key & 7 {
            0 => {
                varint(b, &mut at);
            }
            1 => at += 8,
            5 => at += 4,
            2 => {
                let n = varint(b, &mut at) as usize;
                out.push((key >> 3, &b[at..at + n]));
                at += n;
            }
            w => panic!("wire type {w} in a descriptor"),
        }
    }
    out
}

fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).unwrap()
}

/// Field names of message `full` in a serialized `FileDescriptorSet`.
fn proto_fields(set: &[u8], full: &str) -> Vec<String> {
    for (_, file) in fields(set).into_iter().filter(|f| f.0 == 1) {
        let parts = fields(file);
        let package = parts.iter().find(|f| f.0 == 2).map_or(String::new(), |f| text(f.1));
        for (_, msg) in parts.iter().filter(|f| f.0 == 4) {
            let m = fields(msg);
            let name = m.iter().find(|f| f.0 == 1).map(|f| text(f.1)).unwrap();
            if format!("{package}.{name}") == full || name == full {
                return m
                    .iter()
                    .filter(|f| f.0 == 2)
                    .map(|f| text(fields(f.1).iter().find(|g| g.0 == 1).unwrap().1))
                    .collect();
            }
        }
    }
    panic!("{full} is not in its descriptor set")
}

/// The channels of an MCAP file with their fields and units.
fn channels(path: &Path) -> Channels {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut out = Channels::new();
    for c in summary.channels.values() {
        let schema = c.schema.as_ref().unwrap();
        let mut units = BTreeMap::new();
        if schema.encoding == "protobuf" {
            let given: BTreeMap<String, String> =
                c.metadata.get("units").map(|u| serde_json::from_str(u).unwrap()).unwrap_or_default();
            for f in proto_fields(&schema.data, &schema.name) {
                let u = given.get(&f).cloned().unwrap_or_default();
                units.insert(f, u);
            }
        } else {
            let s: Value = serde_json::from_slice(&schema.data).unwrap();
            for (k, p) in s["properties"].as_object().unwrap() {
                let d = p["description"].as_str().unwrap_or("");
                let u = d.strip_suffix(']').and_then(|d| d.rsplit_once(" [")).map_or("", |x| x.1);
                units.insert(k.clone(), u.to_string());
            }
        }
        out.insert(c.topic.clone(), (schema.name.clone(), units));
    }
    out
}

/// `/topic.field` or `/topic.field[:]` into topic and field.
fn split_path(p: &str) -> (&str, &str) {
    let (topic, field) = p.split_once('.').unwrap_or_else(|| panic!("{p}: no field"));
    (topic, field.strip_suffix("[:]").unwrap_or(field))
}

/// Checks one layout against the channels of `files` (each the channels of one file the
/// layout is for); returns the message paths it draws.
fn check_layout(name: &str, files: &[Channels]) -> Vec<String> {
    let text = std::fs::read_to_string(root().join("docs/foxglove").join(name)).unwrap();
    let layout: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
    let panels = layout["configById"].as_object().unwrap();
    // The tiling names exactly the configured panels.
    fn leaves(v: &Value, out: &mut Vec<String>) {
        match v {
            Value::String(s) => out.push(s.clone()),
            Value::Object(m) => {
                leaves(&m["first"], out);
                leaves(&m["second"], out);
            }
            other => panic!("layout node {other}"),
        }
    }
    let mut tiled = Vec::new();
    leaves(&layout["layout"], &mut tiled);
    tiled.sort();
    assert_eq!(tiled, panels.keys().cloned().collect::<Vec<_>>(), "{name}: tiling vs panels");

    let mut drawn = Vec::new();
    for (id, cfg) in panels {
        let title = cfg["foxglovePanelTitle"].as_str().unwrap_or_else(|| panic!("{name} {id}: no foxglovePanelTitle"));
        assert!(!title.is_empty(), "{name} {id}");
        assert_eq!(cfg["lichtblickPanelTitle"].as_str(), Some(title), "{name} {id}: both title keys");
        assert!(cfg.get("title").is_none(), "{name} {id}: the old key `title`");
        let kind = id.split_once('!').unwrap().0;
        // Where a path's channel and field are checked, with the unit the axis must show.
        let check_path = |value: &str, label: &str, what: &str| {
            let (topic, field) = split_path(value);
            for chans in files {
                let unit = match chans.get(topic) {
                    Some((_, fields)) => {
                        fields.get(field).unwrap_or_else(|| panic!("{name} {id}: {value}: no field {field}")).clone()
                    }
                    None => panic!("{name} {id}: {value}: no channel {topic} in the file"),
                };
                assert!(!unit.is_empty(), "{name} {id}: {value} has no unit in the file");
                assert!(
                    label.contains(&format!("[{unit}]")),
                    "{name} {id}: {what} {label:?} lacks [{unit}] of {value}"
                );
            }
            value.to_string()
        };
        match kind {
            "Plot" => {
                let y = cfg["yAxisLabel"].as_str().unwrap_or_else(|| panic!("{name} {id}: no yAxisLabel"));
                let x = cfg["xAxisLabel"].as_str().unwrap_or_else(|| panic!("{name} {id}: no xAxisLabel"));
                assert!(x.ends_with(']') && y.ends_with(']'), "{name} {id}: {x:?} {y:?}");
                assert!(
                    matches!(cfg["legendDisplay"].as_str(), Some("top" | "left")),
                    "{name} {id}: legend inside the plot"
                );
                let paths = cfg["paths"].as_array().unwrap();
                assert!(!paths.is_empty(), "{name} {id}");
                for p in paths {
                    let label = p["label"].as_str().unwrap_or("");
                    assert!(!label.is_empty(), "{name} {id}: an unlabelled series");
                    drawn.push(check_path(p["value"].as_str().unwrap(), y, "y axis"));
                }
                match cfg["xAxisVal"].as_str().unwrap() {
                    "timestamp" => assert!(x.contains("[s]"), "{name} {id}: time axis {x:?}"),
                    "currentCustom" | "custom" => {
                        drawn.push(check_path(cfg["xAxisPath"]["value"].as_str().unwrap(), x, "x axis"))
                    }
                    other => panic!("{name} {id}: x axis {other}"),
                }
            }
            "RawMessages" => {
                let topic = cfg["topicPath"].as_str().unwrap();
                for chans in files {
                    assert!(chans.contains_key(topic), "{name} {id}: no channel {topic}");
                }
                drawn.push(topic.to_string());
            }
            "3D" => {
                assert!(title.contains("[m]"), "{name} {id}: the scene's unit");
                assert!(
                    cfg["cameraState"]["near"].as_f64().unwrap() < 0.01,
                    "{name} {id}: a cm-sized scene is not clipped"
                );
                for topic in cfg["topics"].as_object().unwrap().keys() {
                    for chans in files {
                        assert_eq!(chans[topic].0, "foxglove.SceneUpdate", "{name} {id}: {topic}");
                    }
                    drawn.push(topic.clone());
                }
            }
            other => panic!("{name} {id}: panel kind {other}"),
        }
    }
    drawn
}

#[test]
fn the_run_layout_names_real_fields_with_their_units_in_both_encodings() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for enc in ["protobuf", "json"] {
        let out = dir.path().join(format!("qr-{enc}.mcap"));
        let o = sedof(dir.path(), &["run", "quick-release", "-o", out.to_str().unwrap(), "--encoding", enc]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        files.push(channels(&out));
    }
    let drawn = check_layout("sedof-layout.json", &files);
    // What the issue asks to be there: l_SE and the residual on their own, the solver's
    // steps as points, the scene and the run info.
    let text = std::fs::read_to_string(root().join("docs/foxglove/sedof-layout.json")).unwrap();
    let layout: Value = serde_json::from_str(&text).unwrap();
    let cfg = &layout["configById"];
    let plots_of = |value: &str| {
        cfg.as_object()
            .unwrap()
            .values()
            .filter(|c| c["paths"].as_array().is_some_and(|ps| ps.iter().any(|p| p["value"] == value)))
            .count()
    };
    for alone in ["/muscle/state.l_se", "/muscle/energy.residual"] {
        let c = cfg
            .as_object()
            .unwrap()
            .values()
            .find(|c| c["paths"].as_array().is_some_and(|ps| ps.iter().any(|p| p["value"] == alone)));
        assert_eq!(c.unwrap()["paths"].as_array().unwrap().len(), 1, "{alone} has a plot of its own");
        assert_eq!(plots_of(alone), 1);
    }
    let solver = cfg["Plot!solver"]["paths"].as_array().unwrap();
    assert!(solver.iter().all(|p| p["showLine"] == false), "solver steps are points");
    for topic in ["/run/info", "/muscle/scene", "/events"] {
        assert!(drawn.iter().any(|d| d == topic), "{topic} has a panel");
    }
}

#[test]
fn the_hill_layout_names_real_fields_of_the_sweep_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("h");
    let scenario = scenario("isotonic-clamp.json");
    let o =
        sedof(dir.path(), &["hill", scenario.to_str().unwrap(), "--points", "4", "-q", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let file = channels(&out.join("hill.mcap"));
    let drawn = check_layout("hill-layout.json", std::slice::from_ref(&file));
    assert!(
        drawn.iter().any(|d| d.starts_with("/hill/points")) && drawn.iter().any(|d| d.starts_with("/hill/samples"))
    );
    // The sweep's l_M is a device of the sweep (see docs/foxglove.md), not drawn.
    assert!(!drawn.iter().any(|d| d == "/hill/samples.l_m"));
    // The closed form is drawn from its dense lists (a smooth line from 0 to l_M,max),
    // the settled runs from theirs.
    assert!(drawn.iter().any(|d| d == "/hill/curve.curve_f_m[:]"), "{drawn:?}");
    assert!(drawn.iter().any(|d| d == "/hill/curve.f_m[:]"), "{drawn:?}");
    let messages = sedof_output::read::read_messages(&out.join("hill.mcap")).unwrap();
    let curve = &messages["/hill/curve"][0].fields;
    let list = |k: &str| -> Vec<f64> { curve[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    let (v, f) = (list("curve_shortening_velocity"), list("curve_f_m"));
    assert!(v.len() >= 100 && v.len() == f.len(), "{} points", v.len());
    assert_eq!(v[0], 0.0);
    assert!(v.windows(2).all(|w| w[1] > w[0]) && f.windows(2).all(|w| w[1] < w[0]), "{v:?} {f:?}");
    // isotonic-clamp: F_M,0 = 30 N at v = 0 and F_M = 0 at l_M,max = B / A · F_M,0 (Eq. 15).
    assert!((f[0] - 30.0).abs() < 1e-9, "F(0) = {}", f[0]);
    assert!(f[f.len() - 1].abs() < 1e-9, "F(l_M,max) = {}", f[f.len() - 1]);
    // The settled runs lie on it: linear interpolation of the dense curve at each
    // settled velocity is within 0.5 % of the closed form there.
    let (sv, pf) = (list("shortening_velocity"), list("predicted_f_m"));
    assert!(!sv.is_empty());
    for (x, p) in sv.iter().zip(&pf) {
        let k = v.partition_point(|u| u < x).clamp(1, v.len() - 1);
        let y = f[k - 1] + (f[k] - f[k - 1]) * (x - v[k - 1]) / (v[k] - v[k - 1]);
        assert!((y - p).abs() <= 5e-3 * p.abs().max(1.0), "at {x} m/s: {y} vs {p}");
    }
    // Every shipped layout's file name ends in -layout.json.
    for e in std::fs::read_dir(root().join("docs/foxglove")).unwrap() {
        let n = e.unwrap().file_name().into_string().unwrap();
        if n.ends_with(".json") {
            assert!(n.ends_with("-layout.json"), "{n}");
        }
    }
}

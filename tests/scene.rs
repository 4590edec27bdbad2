//! `/muscle/scene` and `/run/info` in the files of `sedof run` (issue 19): the scene at
//! most 200 Hz on output sample times, its elements as long as the state says, the mass
//! only for an inertial protocol; one `/run/info` message at t = 0 with the `model`
//! metadata's values; the file's first message at 0.

use crate::common::*;
use serde_json::Value;
use std::collections::BTreeMap;

/// Messages by topic: `(log_time, JSON)`, of a JSON-encoded file.
fn messages(path: &std::path::Path) -> BTreeMap<String, Vec<(u64, Value)>> {
    let bytes = std::fs::read(path).unwrap();
    let mut out: BTreeMap<String, Vec<(u64, Value)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        out.entry(m.channel.topic.clone()).or_default().push((m.log_time, serde_json::from_slice(&m.data).unwrap()));
    }
    out
}

/// `(top, bottom)` z of a cylinder or cube.
fn span(p: &Value) -> (f64, f64) {
    let (z, h) = (p["pose"]["position"]["z"].as_f64().unwrap(), p["size"]["z"].as_f64().unwrap());
    (z + 0.5 * h, z - 0.5 * h)
}

#[test]
fn the_scene_draws_the_state_at_most_200_times_a_second_and_run_info_comes_first() {
    let dir = tempfile::tempdir().unwrap();
    for (scenario, inertial) in [("quick-release", true), ("isometric-tetanus", false)] {
        let js = dir.path().join(format!("{scenario}.mcap"));
        let pb = dir.path().join(format!("{scenario}-pb.mcap"));
        for (file, enc) in [(&js, "json"), (&pb, "protobuf")] {
            let o = sedof(dir.path(), &["run", scenario, "-o", file.to_str().unwrap(), "--encoding", enc]);
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        }
        let m = messages(&js);
        let state: BTreeMap<u64, &Value> = m["/muscle/state"].iter().map(|(t, v)| (*t, v)).collect();
        let info = &m["/run/info"];
        let rate = info[0].1["rate"].as_f64().unwrap();
        let stride = (rate / 200.0).ceil() as usize;
        let scene = &m["/muscle/scene"];
        assert_eq!(scene.len(), (state.len() - 1) / stride + 1, "{scenario}: every {stride}-th sample");
        for (k, (t, u)) in scene.iter().enumerate() {
            let s = state.get(t).unwrap_or_else(|| panic!("{scenario}: scene at {t} ns is not a sample time"));
            assert_eq!(*t, m["/muscle/state"][k * stride].0);
            let e = &u["entities"][0];
            assert_eq!(e["frame_id"], "muscle");
            let (l_ae, l_se) = (s["l_ae"].as_f64().unwrap(), s["l_se"].as_f64().unwrap());
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12;
            let (ae, se) = (span(&e["cylinders"][0]), span(&e["cylinders"][2]));
            assert!(close(ae.0, 0.0) && close(ae.1, -l_ae), "{scenario} at {t}: AE {ae:?}, l_AE {l_ae}");
            assert!(close(se.0, -l_ae) && close(se.1, -l_ae - l_se), "{scenario} at {t}: SE {se:?}");
            let cubes = e["cubes"].as_array().unwrap();
            assert_eq!(cubes.len(), 1 + usize::from(inertial), "{scenario}: the mass only when inertial");
            if inertial {
                assert!(close(span(&cubes[1]).0, -l_ae - l_se), "{scenario}: the mass hangs at l_M");
            }
        }
        // One /run/info message at 0 with the model metadata's numbers.
        assert_eq!(info.len(), 1);
        assert_eq!(info[0].0, 0);
        assert_eq!(info[0].1["scenario"], scenario);
        let bytes = std::fs::read(&js).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let st = summary.stats.unwrap();
        assert_eq!(st.message_start_time, 0, "the file starts at 0");
        let meta = mcap::read::LinearReader::new(&bytes)
            .unwrap()
            .find_map(|r| match r.unwrap() {
                mcap::records::Record::Metadata(m) if m.name == "model" => Some(m.metadata),
                _ => None,
            })
            .unwrap();
        for k in ["hill_a", "hill_b", "v_max", "c_h0", "kappa", "f_ae_max"] {
            assert_eq!(info[0].1[k].as_f64(), meta[k].parse::<f64>().ok(), "{scenario}: {k}");
        }
        assert_eq!(info[0].1["closure"].as_str(), Some(meta["closure"].as_str()));
        let resolved: Value = serde_json::from_str(info[0].1["resolved"].as_str().unwrap()).unwrap();
        assert_eq!(resolved["name"], scenario);
        // The protobuf file has the same scene messages at the same times.
        let pbytes = std::fs::read(&pb).unwrap();
        let times = |b: &[u8]| -> Vec<u64> {
            mcap::MessageStream::new(b)
                .unwrap()
                .map(|m| m.unwrap())
                .filter(|m| m.channel.topic == "/muscle/scene")
                .map(|m| m.log_time)
                .collect()
        };
        assert_eq!(times(&pbytes), times(&bytes), "{scenario}: both encodings");
    }
}

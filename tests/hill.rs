//! `sedof hill`, `sedof analytic` and `sedof validate` on the real binary (issue 4).

use crate::common::*;

/// Eq. (13)-(14) at kappa = 0 for the shipped clamp muscle (30 N, 1000 N·s/m, R 0.2).
const A_KAPPA0: f64 = 0.2 / 0.8 * 30.0;
const B_KAPPA0: f64 = 30.0 / (1000.0 * 0.8);

#[test]
fn hill_json_and_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("h");
    let scenario = scenario("isotonic-clamp.json");
    let o = sedof(
        dir.path(),
        &["hill", scenario.to_str().unwrap(), "--points", "6", "--json", "-q", "-o", out.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j = json(&o);
    let points = j["points"].as_array().unwrap();
    assert_eq!(points.len(), 12);
    assert!(points.iter().all(|p| p["settled"] == true && p["f_m"].is_f64() && p["v_m"].as_f64().unwrap() < 0.0));
    assert_eq!(points[0]["mode"], "isotonic");
    assert_eq!(points[11]["mode"], "isovelocity");
    let fit = &j["fit"];
    assert!((fit["a"].as_f64().unwrap() / A_KAPPA0 - 1.0).abs() < 5e-3, "{fit}");
    assert!((fit["b"].as_f64().unwrap() / B_KAPPA0 - 1.0).abs() < 5e-3);
    assert!((fit["f_m0"].as_f64().unwrap() / 30.0 - 1.0).abs() < 1e-3);
    assert!(fit["rms"].as_f64().unwrap() < 1e-6 && fit["sigma_a"].is_f64());
    assert!((j["predicted"]["a"].as_f64().unwrap() - A_KAPPA0).abs() < 1e-12);
    assert!(j["paper"].is_null(), "no paper comparison by default under the equilibrium closure");
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("hill.json")).unwrap()).unwrap();
    assert_eq!(file, j);
    let csv = std::fs::read_to_string(out.join("hill.csv")).unwrap();
    assert_eq!(csv.lines().count(), 13);
    assert!(csv.starts_with("mode [-],target_force [N],target_velocity [m/s],f_m [N],v_m [m/s],"), "{csv}");
    // Force clamps carry their target force, not a velocity; no exponent spelt `e0`.
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[0], "isotonic");
    assert!(row[1].parse::<f64>().is_ok() && row[2].is_empty(), "{row:?}");
    assert!(!csv.contains("e0,") && !csv.contains(".0,"), "shortest round-trip numbers:\n{csv}");
    let svg = std::fs::read_to_string(out.join("hill.svg")).unwrap();
    assert!(svg.contains("muscle force F_M (N)") && svg.contains("shortening velocity -dl_M/dt (m/s)"));
    // Data markers are clipped to the plot area; the legend's sample marks are not.
    assert_eq!(
        svg.lines().filter(|l| l.starts_with("<circle") && l.contains("clip-path")).count(),
        12,
        "one marker per settled point"
    );
    // The sweep MCAP is protobuf by default and JSON with --encoding json; both decode to
    // the same messages, value for value.
    let out_json = dir.path().join("h-json");
    let o = sedof(
        dir.path(),
        &[
            "hill",
            scenario.to_str().unwrap(),
            "--points",
            "6",
            "-q",
            "--encoding",
            "json",
            "-o",
            out_json.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let proto_file = out.join("hill.mcap");
    let summary = mcap::Summary::read(&std::fs::read(&proto_file).unwrap()).unwrap().unwrap();
    for c in summary.channels.values() {
        assert_eq!(
            (c.message_encoding.as_str(), c.schema.as_ref().unwrap().encoding.as_str()),
            ("protobuf", "protobuf")
        );
        assert!(c.metadata["units"].contains("\"f_m\":\"N\""), "{}: {:?}", c.topic, c.metadata);
    }
    let proto = sedof_output::read::read_messages(&proto_file).unwrap();
    let from_json = sedof_output::read::read_messages(&out_json.join("hill.mcap")).unwrap();
    assert_eq!(proto.keys().collect::<Vec<_>>(), ["/hill/curve", "/hill/points", "/hill/samples"]);
    // The hyperbola for the x-y plot: one message at 0, the settled points by force, and
    // the closed form at each velocity close to the simulated force.
    let curve = &proto["/hill/curve"];
    assert_eq!((curve.len(), curve[0].log_time), (1, 0));
    let list =
        |k: &str| -> Vec<f64> { curve[0].fields[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    let (v, f, pred) = (list("shortening_velocity"), list("f_m"), list("predicted_f_m"));
    assert_eq!((v.len(), f.len(), pred.len()), (12, 12, 12));
    assert!(f.windows(2).all(|w| w[0] <= w[1]) && v.windows(2).all(|w| w[0] >= w[1]), "{f:?} {v:?}");
    for (fm, p) in f.iter().zip(&pred) {
        assert!((fm / p - 1.0).abs() < 5e-3, "{fm} vs {p}");
    }
    assert_eq!(proto, from_json);
    assert_eq!(proto["/hill/points"].len(), 12);
    // The JSON sweep file: every run's samples, one steady point per run on /hill/points,
    // runs end to end on the log-time axis.
    let bytes = std::fs::read(out_json.join("hill.mcap")).unwrap();
    let (mut n_samples, mut last_time) = (0, 0);
    let mut hill_points = Vec::new();
    // Schemas Foxglove can read (one plain type per property), and every message valid
    // (so no null: undefined values are left out).
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut validators = std::collections::BTreeMap::new();
    for c in summary.channels.values() {
        let schema: serde_json::Value = serde_json::from_slice(&c.schema.as_ref().unwrap().data).unwrap();
        for (k, p) in schema["properties"].as_object().unwrap() {
            assert!(p["type"].is_string(), "{}.{k}: type {}", c.topic, p["type"]);
        }
        validators.insert(c.topic.clone(), jsonschema::validator_for(&schema).unwrap());
    }
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let errors: Vec<String> = validators[&m.channel.topic].iter_errors(&v).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{}: {errors:?} in {v}", m.channel.topic);
        match m.channel.topic.as_str() {
            "/hill/samples" => {
                assert!(m.log_time >= last_time, "log time increases across runs");
                last_time = m.log_time;
                n_samples += 1;
            }
            "/hill/points" => hill_points.push(v),
            "/hill/curve" => assert!(v["f_m"].is_array(), "{v}"),
            t => panic!("unexpected topic {t}"),
        }
    }
    assert!(n_samples > 12 * 100, "{n_samples} samples");
    assert_eq!(hill_points.len(), 12);
    for (k, (p, q)) in hill_points.iter().zip(points).enumerate() {
        assert_eq!(p["run"], k);
        assert_eq!(p["f_m"], q["f_m"]);
        assert_eq!(p["v_m"], q["v_m"]);
        assert_eq!(p["settled"], true);
    }
}

#[test]
fn hill_paper_kappa_and_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario("gearing-median-piglet.json");
    let s = s.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["hill", s, "--points", "5", "--json", "-q", "--mode", "isovelocity"];
        args.extend_from_slice(extra);
        let o = sedof(dir.path(), &args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        json(&o)
    };
    let one = run(&["--threads", "1"]);
    let two = run(&["--threads", "2"]);
    assert_eq!(one["points"], two["points"]);
    assert_eq!(one["fit"], two["fit"]);
    // Gearing: the paper comparison defaults to the closure's kappa and agrees with the fit.
    assert_eq!(one["paper"]["kappa"], 0.2);
    assert!(one["rel_diff"]["paper"]["a"].as_f64().unwrap().abs() < 1e-3);
    let other = run(&["--paper-kappa", "0.09"]);
    let a09 = 0.01 / (0.99 * 0.91) * 30.0 + 0.09 / 0.91 * 30.0;
    assert!((other["paper"]["a"].as_f64().unwrap() - a09).abs() < 1e-12);
}

#[test]
fn hill_bad_flags_exit_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario("isotonic-clamp.json");
    for (flag, value, needle) in [
        ("--mode", "sideways", "--mode = sideways: must be isotonic, isovelocity or both"),
        ("--points", "3", "--points = 3: must be >= 4"),
        ("--paper-kappa", "1.5", "--paper-kappa = 1.5: must be in [0, 1)"),
        ("--settle-rtol", "2", "--settle-rtol = 2: must be in (0, 1)"),
        ("--threads", "0", "--threads = 0: must be >= 1"),
    ] {
        let o = sedof(dir.path(), &["hill", s.to_str().unwrap(), flag, value, "-q"]);
        assert_eq!(o.status.code(), Some(2), "{flag}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{flag}: {}", stderr(&o));
    }
}

#[test]
fn analytic_median_piglet_and_curves() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(dir.path(), &["analytic", "--json", "--csv", "c.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j = json(&o);
    // Section 3.1: A = F/4, B = F/(D (1 - kappa)), l_M,max = 0.15 m/s, c_h0 = 1/16.
    for (key, want) in [("a", 7.5), ("b", 0.0375), ("a_rel", 0.25), ("v_max", 0.15), ("c_h0", 0.0625)] {
        assert!((j[key].as_f64().unwrap() - want).abs() < 1e-12, "{key}: {}", j[key]);
    }
    let csv = std::fs::read_to_string(dir.path().join("c.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 102);
    assert!(rows[0].starts_with("f_m [N],v_m [m/s],") && rows[0].ends_with("enthalpy_rate [W],efficiency [1]"));
    // At F = 0 the muscle shortens at l_M,max and does no work: efficiency 0.
    let first: Vec<f64> = rows[1].split(',').map(|x| x.parse().unwrap()).collect();
    assert!((first[1] + 0.15).abs() < 1e-12 && first[9] == 0.0);
    // Appendix B (Fig. 5): l_M,max = 0.152 m/s to the paper's 3 digits.
    let o = sedof(dir.path(), &["analytic", "--kappa", "0.09", "--d-pde-max", "2200", "--json"]);
    assert!((json(&o)["v_max"].as_f64().unwrap() - 0.152).abs() < 1e-3);
    let o = sedof(dir.path(), &["analytic", "--r-pde", "1.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--r-pde = 1.5: must be in [0, 1)"), "{}", stderr(&o));
}

#[test]
fn validate_passes_every_check() {
    let o = sedof(&root(), &["validate", "--json"]);
    let j = json(&o);
    let failing: Vec<_> = j["checks"].as_array().unwrap().iter().filter(|c| c["pass"] != true).collect();
    assert!(failing.is_empty(), "failing rows: {failing:#?}");
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(j["passed"], true);
    let groups: std::collections::BTreeSet<_> =
        j["checks"].as_array().unwrap().iter().map(|c| c["group"].as_str().unwrap().to_string()).collect();
    for g in ["paper", "steady", "bidirectional", "eq11", "pee", "eccentric", "energy", "integrators"] {
        assert!(groups.contains(g), "group {g} missing");
    }
    // Issue 15: no A, B or F_M,0 row of `steady` or `bidirectional` is looser than rel 2e-5,
    // every tolerance is text such as `rel 2e-5`, and every row says what it tests.
    for c in j["checks"].as_array().unwrap() {
        let tol = c["tolerance"].as_str().unwrap();
        let (kind, value) = tol.split_once(' ').unwrap();
        assert!(["rel", "abs", "<="].contains(&kind), "{tol}");
        let value: f64 = value.parse().unwrap();
        assert!(!c["tests"].as_str().unwrap().is_empty(), "{c}");
        let name = c["check"].as_str().unwrap();
        let group = c["group"].as_str().unwrap();
        if (group == "steady" || group == "bidirectional") && !name.contains("settled") {
            assert_eq!(kind, "rel", "{name}");
            assert!(value <= 2e-5, "{name}: {tol}");
        }
    }
    assert_eq!(j["total"].as_u64().unwrap() as usize, j["checks"].as_array().unwrap().len());
    assert_eq!(j["failed"], 0);
}

/// The negative control (issue 15): with any model term perturbed by 1 % in the simulated
/// muscles the suite fails with exit 1. Guards against checks that cannot fail.
#[test]
fn validate_fails_with_every_injected_fault() {
    let o = sedof(&root(), &["validate", "--inject-fault=list"]);
    assert_eq!(o.status.code(), Some(0));
    let terms: Vec<String> =
        stdout(&o).lines().filter_map(|l| l.split_whitespace().next()).map(str::to_string).collect();
    assert!(terms.len() >= 5 && terms.contains(&"pde-slope".to_string()), "{terms:?}");
    for t in &terms {
        let o = sedof(&root(), &["validate", "--json", &format!("--inject-fault={t}")]);
        assert_eq!(o.status.code(), Some(1), "--inject-fault={t} must fail the suite");
        let j = json(&o);
        assert_eq!(j["fault"], t.as_str());
        assert!(j["failed"].as_u64().unwrap() > 0 && j["passed"] == false, "{t}");
        // Issue 35: the PEE and eccentric faults are seen by their closed-form rows (the
        // energy balance and the integrators cannot see a consistently wrong law).
        let failed_groups: std::collections::BTreeSet<&str> = j["checks"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["pass"] != true)
            .map(|c| c["group"].as_str().unwrap())
            .collect();
        match t.as_str() {
            "pee-force" => assert!(failed_groups.contains("pee"), "{t}: {failed_groups:?}"),
            "eccentric-plateau" => assert!(failed_groups.contains("eccentric"), "{t}: {failed_groups:?}"),
            _ => {}
        }
    }
    assert!(terms.contains(&"pee-force".to_string()) && terms.contains(&"eccentric-plateau".to_string()), "{terms:?}");
    // No value: the damping slope of Eq. 4.
    let o = sedof(&root(), &["validate", "--json", "--inject-fault"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(json(&o)["fault"], "pde-slope");
    let o = sedof(&root(), &["validate", "--inject-fault=nonsense"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--inject-fault = nonsense: unknown term"), "{}", stderr(&o));
}

#[test]
fn validate_without_scenarios_is_invalid_input() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(dir.path(), &["validate", "--scenarios", "nowhere"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--scenarios = nowhere"), "{}", stderr(&o));
}

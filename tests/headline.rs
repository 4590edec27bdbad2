//! The headline scenarios describe a physiological muscle (issue 14): as `sedof hill`
//! measures it, `A_rel` in [0.15, 0.4] and `l_M,max` in [0.1, 0.3] m/s; `sedof analytic`
//! on the same file agrees with the fit; each stays valid up to the duration its
//! description states.

use crate::common::*;
use serde_json::Value;

/// The time-domain scenarios at the top of `scenarios/` (plus the gearing one).
const HEADLINE: [&str; 9] = [
    "quick-release.json",
    "isometric-tetanus.json",
    "isovelocity-ramp.json",
    "isotonic-clamp.json",
    "length-steps.json",
    "se-loading-unloading.json",
    "isometric-tetanus-first-order.json",
    "isometric-tetanus-hatze.json",
    "gearing-median-piglet.json",
];

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} missing in {v}"))
}

#[test]
fn headline_scenarios_are_physiological_and_analytic_agrees_with_hill() {
    let dir = tempfile::tempdir().unwrap();
    for name in HEADLINE {
        let path = scenario(name);
        let path = path.to_str().unwrap();
        let o = sedof(dir.path(), &["hill", path, "--points", "6", "--json", "-q"]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let fit = json(&o)["fit"].clone();
        let (a_rel, v_max) = (f(&fit, "a_rel"), f(&fit, "v_max"));
        eprintln!("{name}: hill fit A_rel = {a_rel:.6}, l_M,max = {v_max:.6} m/s");
        assert!((0.15..=0.4).contains(&a_rel), "{name}: A_rel = {a_rel}");
        assert!((0.1..=0.3).contains(&v_max), "{name}: l_M,max = {v_max} m/s");
        let o = sedof(dir.path(), &["analytic", path, "--json"]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let an = json(&o);
        let closure = if name.starts_with("gearing") { "gearing" } else { "equilibrium" };
        assert_eq!(an["closure"], closure, "{name}");
        for (key, fitted) in [("a_rel", a_rel), ("v_max", v_max)] {
            let closed = f(&an, key);
            assert!((closed / fitted - 1.0).abs() < 1e-3, "{name}: analytic {key} = {closed}, hill fit {fitted}");
        }
    }
}

/// `sedof analytic SCEN` keeps the flag mode's keys and reports the muscle's own
/// maintenance heat: one muscle, one h_0 in `run`, `analytic` and `paper`.
#[test]
fn analytic_reads_a_scenario_and_its_maintenance_heat() {
    let dir = tempfile::tempdir().unwrap();
    let gearing = scenario("gearing-median-piglet.json");
    let o = sedof(dir.path(), &["analytic", gearing.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j = json(&o);
    for key in ["a", "b", "a_rel", "v_max", "c_h0", "maintenance_heat", "kappa_d_pde_max", "inputs", "closure"] {
        assert!(!j[key].is_null(), "key {key} missing: {j}");
    }
    assert!((f(&j, "c_h0") - 0.0625).abs() < 1e-15, "(kappa/(1-kappa))² = 1/16");
    assert!((f(&j, "maintenance_heat") - 0.2704).abs() < 5e-5, "{j}");
    // The paper's Fig. 2 uses the same h_0 for this muscle.
    let fig = sedof_paper::fig2::figure().unwrap();
    assert!((fig.check("fig2.h0_r001").unwrap().tool - f(&j, "maintenance_heat")).abs() < 1e-12);
    // And so does a run of it (h0 column at full activation).
    let csv = dir.path().join("g.csv");
    let o = sedof(dir.path(), &["run", gearing.to_str().unwrap(), "--csv", csv.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header.iter().position(|c| *c == "h0" || c.starts_with("h0 ") || c.starts_with("h0[")).unwrap();
    let h0: f64 = lines.next_back().unwrap().split(',').nth(i).unwrap().parse().unwrap();
    assert!((h0 - f(&j, "maintenance_heat")).abs() < 1e-12, "run h0 = {h0}");
    // Under C.1 with R_PDE = 0.2: c_h0 = (R/(1-R))² = 1/16, h_0 = A · B = 0.28125 W.
    let o = sedof(dir.path(), &["analytic", scenario("isotonic-clamp.json").to_str().unwrap(), "--json"]);
    let j = json(&o);
    assert_eq!(j["closure"], "equilibrium");
    assert!((f(&j, "c_h0") - 0.0625).abs() < 1e-15);
    assert!((f(&j, "maintenance_heat") - 0.28125).abs() < 1e-12);
    // A scenario with muscle flags is ambiguous: refused.
    let o = sedof(dir.path(), &["analytic", gearing.to_str().unwrap(), "--kappa", "0.3"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// Each shipped scenario's description states up to what duration it stays valid; runs
/// to that duration complete, and the ones that name a collapse time fail just after it.
#[test]
fn shipped_descriptions_state_their_valid_duration_and_it_holds() {
    let dir = tempfile::tempdir().unwrap();
    let records = std::fs::read_dir(root().join("scenarios/guenther2007")).unwrap().map(|e| e.unwrap().path());
    let records: Vec<_> = records.filter(|p| p.extension().is_some_and(|e| e == "json")).collect();
    assert_eq!(records.len(), 21);
    for path in all_scenarios().into_iter().chain(records) {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        let desc = v["description"].as_str().unwrap_or_default();
        let Some(valid) = valid_until(desc) else { panic!("{name}: description states no valid duration: {desc}") };
        let p = path.to_str().unwrap();
        match valid {
            Valid::Any => {
                let o = sedof(dir.path(), &["run", p, "--set", "duration=10", "--no-output"]);
                assert_eq!(o.status.code(), Some(0), "{name}: 10 s: {}", stderr(&o));
            }
            Valid::Until(t) => {
                let set = format!("duration={t}");
                let o = sedof(dir.path(), &["run", p, "--set", &set, "--no-output"]);
                assert_eq!(o.status.code(), Some(0), "{name}: {t} s: {}", stderr(&o));
                let set = format!("duration={}", t + 0.05);
                let o = sedof(dir.path(), &["run", p, "--set", &set, "--no-output"]);
                assert_eq!(o.status.code(), Some(3), "{name}: {} s should collapse: {}", t + 0.05, stderr(&o));
            }
        }
    }
}

enum Valid {
    Any,
    Until(f64),
}

/// "Valid for any duration." or "Valid up to a duration of X s (...)".
fn valid_until(desc: &str) -> Option<Valid> {
    if desc.contains("Valid for any duration") {
        return Some(Valid::Any);
    }
    let rest = desc.split("Valid up to a duration of ").nth(1)?;
    rest.split(' ').next()?.parse().ok().map(Valid::Until)
}

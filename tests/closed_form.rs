//! The shipped scenarios, run through the real `sedof run`, against closed forms: the
//! CSV must follow the exact solutions of `sedof_core::test_models` (derived there from
//! Eq. C.1 with Eq. 4 on a force-length plateau with a linear SE, and from Eqs. 6-11 for
//! the gearing closure), within a small multiple of the scenario's tolerances.
//!
//! The muscle parameters are read from the scenario files, so a retuned scenario is
//! still checked against the right closed form; the test fails if a scenario leaves the
//! setting the closed form covers (plateau, linear SE).

use crate::common::*;
use sedof_core::test_models::{gearing_force, gearing_velocity, PlateauLinear, PlateauRun, Segment, NORM_BOUND};
use serde_json::Value;
use std::path::Path;

/// A run's CSV as named columns of numbers (empty cells as NaN).
struct Columns {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Columns {
    fn read(path: &Path) -> Columns {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(|h| crate::common::bare(h).to_string()).collect();
        let rows = lines.map(|l| l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect()).collect();
        Columns { header, rows }
    }

    fn get(&self, row: &[f64], name: &str) -> f64 {
        row[self.header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))]
    }
}

/// Runs a shipped scenario; returns its JSON, the CSV and the solver tolerances.
fn run(name: &str) -> (Value, Columns, (f64, f64)) {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario(name);
    let csv = dir.path().join("out.csv");
    let o = sedof(dir.path(), &["run", path.to_str().unwrap(), "--csv", csv.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
    let summary = json(&o);
    let rtol = summary["solver"]["rtol"].as_f64().unwrap();
    let atol = summary["solver"]["atol"].as_f64().unwrap();
    let spec: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    (spec, Columns::read(&csv), (rtol, atol))
}

/// The plateau/linear-SE parameters of a scenario's muscle.
fn muscle(spec: &Value) -> PlateauLinear {
    let m = &spec["muscle"];
    let fl = m.get("force_length").map_or("plateau", |f| f["law"].as_str().unwrap());
    assert_eq!(fl, "plateau", "the closed form needs a force-length plateau");
    assert_eq!(m["serial"]["law"], "linear", "the closed form needs a linear SE");
    let n = |v: &Value| v.as_f64().unwrap();
    PlateauLinear {
        f_ae_max: n(&m["f_ae_max"]),
        d_pde_max: n(&m["d_pde_max"]),
        r_pde: n(&m["r_pde"]),
        stiffness: n(&m["serial"]["stiffness"]),
        slack: n(&m["serial"]["slack_length"]),
    }
}

/// Constant activation, or the `[t, q]` points of a step signal starting at 0.
fn activation_steps(spec: &Value) -> Vec<(f64, f64)> {
    match &spec["activation"] {
        Value::Number(q) => vec![(0.0, q.as_f64().unwrap())],
        a => {
            assert_eq!(a["type"], "steps");
            let pts: Vec<(f64, f64)> = a["points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
                .collect();
            assert_eq!(pts[0].0, 0.0);
            pts
        }
    }
}

/// Scaled error of `l_SE` against the exact run, and the largest force error in N.
fn check_l_se(name: &str, cols: &Columns, exact: &PlateauRun, (rtol, atol): (f64, f64)) {
    let (mut norm, mut f_err) = (0.0f64, 0.0f64);
    for row in &cols.rows {
        let e = exact.at(cols.get(row, "t"));
        let l_se = cols.get(row, "l_se");
        norm = norm.max((l_se - e.l_se).abs() / (atol + rtol * e.l_se.abs()));
        f_err = f_err.max((cols.get(row, "f_m") - e.f_m).abs());
        assert!((cols.get(row, "l_m") - e.l_m).abs() <= 1e-15, "{name}: l_M follows the protocol");
    }
    eprintln!("{name}: scaled l_SE error {norm:.3}, force error {f_err:.2e} N");
    assert!(norm < NORM_BOUND, "{name}: scaled l_SE error {norm} (force error {f_err:e} N)");
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

/// Appendix C loading (and unloading) by activation steps: `t(F)` of Eq. (C.1).
#[test]
fn isometric_activation_steps_follow_the_closed_form() {
    for name in ["isometric-tetanus.json", "se-loading-unloading.json"] {
        let (spec, cols, tol) = run(name);
        let m = muscle(&spec);
        assert_eq!(spec["protocol"]["type"], "isometric");
        let steps = activation_steps(&spec);
        let segments = steps.iter().map(|&(t0, q)| Segment { t0, q, v: 0.0, step: 0.0 }).collect();
        let f0 = steps[0].1 * m.f_ae_max;
        check_l_se(name, &cols, &PlateauRun::new(m, num(&spec["protocol"]["length"]), f0, segments), tol);
    }
}

/// The ramp's force approaches `v = (F - F_AE) / d_PDE(F)` along the closed form.
#[test]
fn isovelocity_ramp_follows_the_closed_form() {
    let name = "isovelocity-ramp.json";
    let (spec, cols, tol) = run(name);
    let m = muscle(&spec);
    let p = &spec["protocol"];
    let q = num(&spec["activation"]);
    let (start, v, stop) = (num(&p["start"]), num(&p["velocity"]), num(&p["stop"]));
    let segments = vec![
        Segment { t0: 0.0, q, v: 0.0, step: 0.0 },
        Segment { t0: start, q, v, step: 0.0 },
        Segment { t0: stop, q, v: 0.0, step: 0.0 },
    ];
    let exact = PlateauRun::new(m, num(&p["length"]), q * m.f_ae_max, segments);
    check_l_se(name, &cols, &exact, tol);
    // Before the ramp stops the force is within 1e-6 N of the hyperbola: by the closed
    // form the ramp is long enough to shrink the distance to it 1e9-fold.
    let settle = m.settling_time(q * m.f_ae_max, q * m.f_ae_max, v, 1e-9);
    assert!(stop - start > settle, "ramp of {} s, settling time {settle} s", stop - start);
    let f_star = m.steady_force(q * m.f_ae_max, v).unwrap();
    let row = cols.rows.iter().rev().find(|r| cols.get(r, "t") < stop).unwrap();
    assert!((cols.get(row, "f_m") - f_star).abs() < 1e-6, "F = {} vs F* = {f_star}", cols.get(row, "f_m"));
    assert!((m.steady_velocity(f_star, q * m.f_ae_max) - v).abs() < 1e-15);
}

/// Length steps: the SE takes each step whole, then relaxes along the closed form.
#[test]
fn length_steps_follow_the_closed_form() {
    let name = "length-steps.json";
    let (spec, cols, tol) = run(name);
    let m = muscle(&spec);
    let p = &spec["protocol"];
    let q = num(&spec["activation"]);
    let mut segments = vec![Segment { t0: 0.0, q, v: 0.0, step: 0.0 }];
    for s in p["steps"].as_array().unwrap() {
        segments.push(Segment { t0: num(&s[0]), q, v: 0.0, step: num(&s[1]) });
    }
    check_l_se(name, &cols, &PlateauRun::new(m, num(&p["length"]), q * m.f_ae_max, segments), tol);
}

/// Force clamp: after the release `l_SE = F_SE^-1(F)` and the AE shortens at the
/// constant `(F - F_AE) / d_PDE(F)`.
#[test]
fn isotonic_clamp_shortens_at_the_hyperbola_velocity() {
    let name = "isotonic-clamp.json";
    let (spec, cols, (rtol, atol)) = run(name);
    let m = muscle(&spec);
    let p = &spec["protocol"];
    let (length, release, force) = (num(&p["length"]), num(&p["release"]), num(&p["force"]));
    let g = num(&spec["activation"]) * m.f_ae_max;
    let v = m.steady_velocity(force, g);
    let l_se_clamp = m.slack + force / m.stiffness;
    let l_ae0 = length - (m.slack + g / m.stiffness);
    let mut norm = 0.0f64;
    for row in &cols.rows {
        let t = cols.get(row, "t");
        let l_m = if t < release { length } else { l_se_clamp + l_ae0 + v * (t - release) };
        norm = norm.max((cols.get(row, "l_m") - l_m).abs() / (atol + rtol * l_m));
        if t >= release {
            assert_eq!(cols.get(row, "f_m"), force);
            assert!((cols.get(row, "v_m") - v).abs() < 1e-12, "v_M = {} vs {v}", cols.get(row, "v_m"));
            assert!((cols.get(row, "l_se") - l_se_clamp).abs() < 1e-15);
        }
    }
    assert!(norm < NORM_BOUND, "{name}: scaled l_M error {norm}");
}

/// Gearing closure with the median piglet muscle (Section 3.1): during the ramp the force
/// is Eq. (9), the SE follows `kappa · dl_M/dt`, and the point lies on Hill's Eq. (10)
/// with A, B of Eqs. (13-14); `l_M,max` is the paper's 0.144 m/s.
#[test]
fn gearing_ramp_is_on_the_bidirectional_hyperbola() {
    let name = "gearing-median-piglet.json";
    let (spec, cols, _) = run(name);
    let m = muscle(&spec);
    let kappa = num(&spec["muscle"]["closure"]["kappa"]);
    let p = &spec["protocol"];
    let (start, v, stop) = (num(&p["start"]), num(&p["velocity"]), num(&p["stop"]));
    let f0 = num(&spec["activation"]) * m.f_ae_max;
    let f_ramp = gearing_force(&m, kappa, f0, v);
    assert!((gearing_velocity(&m, kappa, f0, f_ramp) - v).abs() < 1e-15, "Eqs. 9 and 11 are inverse");
    // Eqs. (13-15) written out.
    let (r, fm) = (m.r_pde, m.f_ae_max);
    let a = r / ((1.0 - r) * (1.0 - kappa)) * fm + kappa / (1.0 - kappa) * f0;
    let b = fm / (m.d_pde_max * (1.0 - r) * (1.0 - kappa));
    let v_max = b / a * f0;
    assert!((v_max - 0.144).abs() < 0.0005, "Section 3.1: l_M,max = 0.144 m/s at R_PDE = 0.01, got {v_max}");
    assert!(((f_ramp + a) * v + b * (f0 - f_ramp)).abs() < 1e-12, "Eq. 10");
    let l_se0 = cols.get(&cols.rows[0], "l_se");
    let mut in_ramp = 0;
    for row in &cols.rows {
        let t = cols.get(row, "t");
        if t > start && t < stop {
            in_ramp += 1;
            assert!(
                (cols.get(row, "f_m") - f_ramp).abs() < 1e-12,
                "t = {t}: F = {}, Eq. 9 gives {f_ramp}",
                cols.get(row, "f_m")
            );
            let l_se = l_se0 + kappa * v * (t - start);
            assert!((cols.get(row, "l_se") - l_se).abs() < 1e-12, "t = {t}: l_SE follows kappa · dl_M/dt");
            assert!((cols.get(row, "kappa_eff") - kappa).abs() < 1e-12);
        } else if t < start || t > stop {
            assert!((cols.get(row, "f_m") - f0).abs() < 1e-12, "t = {t}: isometric force");
        }
    }
    assert!(in_ramp > 100);
}

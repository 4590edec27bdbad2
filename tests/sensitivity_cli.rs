//! `sedof run --sensitivity PATH` (issue 34, item 2): the CSV's `d(q)/d(path) [unit]`
//! columns against central differences of plain runs (`--set PATH=x±h`), for a length
//! step, a release and an activation step, each with a parameter whose stop time moves
//! (the jump conditions) and one that does not. Short runs at 1 kHz.

use crate::common::sedof;
use std::path::Path;

/// A CSV as its header and rows.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines.map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap_or(f64::NAN)).collect()).collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h.split(" [").next() == Some(name)).unwrap_or_else(|| panic!("no column {name}"))
}

/// Runs `scenario` with `--sensitivity path` and twice plain with `path` at `x ± h`, and
/// checks `quantities`' derivative columns against the central difference at every row:
/// within `1e-3` of the column's largest difference quotient (plus a floor for columns
/// that stay near zero).
fn check(dir: &Path, name: &str, scenario: &serde_json::Value, path: &str, x: f64, h: f64, quantities: &[&str]) {
    let file = dir.join(format!("{name}.json"));
    std::fs::write(&file, scenario.to_string()).unwrap();
    let f = file.to_str().unwrap();
    let out = sedof(dir, &["run", f, "--no-output", "-q", "--csv", "s.csv", "--sensitivity", path]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (header, rows) = read_csv(&dir.join("s.csv"));
    let mut runs = Vec::new();
    for (csv, v) in [("p.csv", x + h), ("m.csv", x - h)] {
        let set = format!("{path}={v}");
        let out = sedof(dir, &["run", f, "--no-output", "-q", "--csv", csv, "--set", &set]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        runs.push(read_csv(&dir.join(csv)));
    }
    let (plain_header, plus) = &runs[0];
    let minus = &runs[1].1;
    // The plain columns come first, unchanged.
    assert_eq!(&header[..plain_header.len()], &plain_header[..], "{name}: plain columns first");
    assert_eq!(rows.len(), plus.len());
    for q in quantities {
        let c = column(plain_header, q);
        let d = column(&header, &format!("d({q})/d({path})"));
        let fd: Vec<f64> = plus.iter().zip(minus).map(|(p, m)| (p[c] - m[c]) / (2.0 * h)).collect();
        let scale = fd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0_f64;
        for (row, want) in rows.iter().zip(&fd) {
            worst = worst.max((row[d] - want).abs());
        }
        println!("{name}: d({q})/d({path}): largest {scale:.4e}, worst deviation {worst:.3e}");
        assert!(scale > 0.0, "{name}: d({q})/d({path}) is zero everywhere: the check would be empty");
        assert!(worst <= 1e-3 * scale + 1e-9, "{name}: d({q})/d({path}) off by {worst} (largest {scale})");
    }
}

fn muscle() -> serde_json::Value {
    serde_json::json!({"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}})
}

#[test]
fn length_step_columns_match_central_differences() {
    let dir = tempfile::tempdir().unwrap();
    // The step at 50.5 ms lies between output samples, so moving it by h crosses none.
    let sc = serde_json::json!({
        "name": "step", "duration": 0.12, "output": {"rate": 1000}, "muscle": muscle(), "activation": 1.0,
        "protocol": {"type": "length_steps", "length": 0.06, "steps": [[0.0505, -0.0005]]}
    });
    check(dir.path(), "step", &sc, "protocol.steps.0.1", -0.0005, 1e-7, &["f_m", "l_se", "e_se"]);
    check(dir.path(), "step", &sc, "protocol.steps.0.0", 0.0505, 1e-6, &["f_m", "l_se"]);
    check(dir.path(), "step", &sc, "muscle.serial.stiffness", 30000.0, 3.0, &["f_m", "l_se", "q_pde"]);
}

#[test]
fn release_columns_match_central_differences() {
    let dir = tempfile::tempdir().unwrap();
    // The load rings on the SE after the release: at the default tolerances (rtol 1e-8)
    // the difference quotient of the mass carries the solver's noise over h (3e-3 of
    // d(f_m)/d(mass)), so both runs are made at tight tolerances here.
    let sc = serde_json::json!({
        "name": "release", "duration": 0.08, "output": {"rate": 1000}, "muscle": muscle(), "activation": 1.0,
        "solver": {"rtol": 1e-11, "atol": 1e-14},
        "protocol": {"type": "inertial", "length": 0.06, "release": 0.0205, "mass": 0.5}
    });
    check(dir.path(), "release", &sc, "protocol.release", 0.0205, 1e-6, &["f_m", "v_m", "l_m"]);
    check(dir.path(), "release", &sc, "protocol.mass", 0.5, 1e-5, &["f_m", "v_m", "l_m", "w_m"]);
}

#[test]
fn activation_step_columns_match_central_differences() {
    let dir = tempfile::tempdir().unwrap();
    let sc = serde_json::json!({
        "name": "activation", "duration": 0.1, "output": {"rate": 1000}, "muscle": muscle(),
        "activation": {"type": "steps", "points": [[0.0, 0.1], [0.0305, 1.0]]},
        "protocol": {"type": "isometric", "length": 0.06}
    });
    check(dir.path(), "activation", &sc, "activation.points.1.0", 0.0305, 1e-6, &["f_m", "l_se"]);
    check(dir.path(), "activation", &sc, "muscle.f_ae_max", 30.0, 1e-3, &["f_m", "f_ae", "l_se"]);
}

#[test]
fn unsupported_paths_are_refused_with_the_reason_and_columns_are_fixed() {
    let dir = tempfile::tempdir().unwrap();
    let sc = serde_json::json!({
        "name": "iso", "duration": 0.01, "output": {"rate": 1000}, "muscle": muscle(), "activation": 1.0,
        "protocol": {"type": "isometric", "length": 0.06}
    });
    let file = dir.path().join("iso.json");
    std::fs::write(&file, sc.to_string()).unwrap();
    let f = file.to_str().unwrap();
    // A path that is no parameter of this scenario: exit 2, the reason, no CSV.
    let out =
        sedof(dir.path(), &["run", f, "--no-output", "--csv", "x.csv", "--sensitivity", "muscle.parallel.stiffness"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--sensitivity") && err.contains("muscle.parallel.stiffness"), "{err}");
    assert!(!dir.path().join("x.csv").exists());
    // Two paths in one flag and one repeated: 2 × 36 columns; a PEE column without a PEE is zero.
    let out = sedof(
        dir.path(),
        &["run", f, "--no-output", "-q", "--csv", "s.csv", "--sensitivity", "muscle.f_ae_max,muscle.r_pde"],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (header, rows) = read_csv(&dir.path().join("s.csv"));
    let first = header.iter().position(|h| h.starts_with("d(")).unwrap();
    assert_eq!(header.len() - first, 2 * 36);
    assert!(header.contains(&"d(f_m)/d(muscle.f_ae_max) [1]".to_string()), "{header:?}");
    let pee = column(&header, "d(f_pee)/d(muscle.r_pde)");
    assert!(rows.iter().all(|r| r[pee] == 0.0));
    // At isometric equilibrium under full activation, F_M = F_AE,max: d(f_m)/d(f_ae_max) = 1.
    let d = column(&header, "d(f_m)/d(muscle.f_ae_max)");
    assert!(rows.iter().all(|r| (r[d] - 1.0).abs() < 1e-6), "{:?}", rows[0][d]);
    // --sensitivity needs a CSV to write into.
    let out = sedof(dir.path(), &["run", f, "--no-output", "--sensitivity", "muscle.f_ae_max"]);
    assert_eq!(out.status.code(), Some(2));
}

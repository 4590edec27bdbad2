//! `sedof compare` and `sedof fit` against the piglet records of Günther, Schmitt & Wank
//! (2007) and against synthetic records made by the simulator itself (issue 6).
//!
//! The real records are read from `../shared/data/guenther2007` (or the folder in
//! `SEDOF_GUENTHER2007_DIR`); tests that need them print a note and pass when the folder
//! is absent, so a fresh clone's suite still passes.

use crate::common::*;
use std::path::{Path, PathBuf};

/// The data folder, if present.
fn data_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("SEDOF_GUENTHER2007_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("..").join("shared").join("data").join("guenther2007"));
    if dir.join("isometric").is_dir() {
        Some(dir)
    } else {
        eprintln!("note: {} not found (set SEDOF_GUENTHER2007_DIR); skipping the real-data test", dir.display());
        None
    }
}

/// Every record with the shipped scenario that reproduces it.
fn records(dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let mut out = Vec::new();
    for kind in ["isometric", "concentric", "quickrelease"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join(kind))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "dat"))
            .collect();
        files.sort();
        for f in files {
            let stem = f.file_stem().unwrap().to_str().unwrap().to_string();
            let label: String =
                stem.chars().rev().take_while(char::is_ascii_digit).collect::<Vec<_>>().into_iter().rev().collect();
            out.push((root().join("scenarios/guenther2007").join(format!("{kind}-{label}.json")), f));
        }
    }
    out
}

#[test]
fn compare_runs_for_every_record_and_writes_svg_and_csv() {
    let Some(dir) = data_dir() else { return };
    let recs = records(&dir);
    assert_eq!(recs.len(), 21, "8 isometric, 7 concentric and 6 quick-release records");
    let tmp = tempfile::tempdir().unwrap();
    for (scenario, data) in recs {
        let out = tmp.path().join(scenario.file_stem().unwrap());
        let o = sedof(
            tmp.path(),
            &["compare", scenario.to_str().unwrap(), data.to_str().unwrap(), "-o", out.to_str().unwrap(), "--json"],
        );
        assert_eq!(o.status.code(), Some(0), "{}: {}", scenario.display(), stderr(&o));
        let s = json(&o);
        let lines =
            std::fs::read_to_string(&data).unwrap().lines().skip(1).filter(|l| !l.trim().is_empty()).count() as u64;
        assert_eq!(s["points"].as_u64(), Some(lines), "{}", data.display());
        let rms = s["rms"].as_f64().unwrap();
        let max = s["max_abs"].as_f64().unwrap();
        // The committed scenarios are a starting point, not a fit: guard against a
        // regression that makes them useless (bounds are ~2x the documented errors).
        let ceiling = if s["unit"] == "N" { 8.0 } else { 0.1 };
        assert!(rms > 0.0 && rms <= max && rms < ceiling, "{}: RMS {rms}, max {max}", data.display());
        let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
        assert_eq!(csv.lines().count() as u64, lines + 1, "{}", data.display());
        let svg = std::fs::read_to_string(out.join("compare.svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("measured"), "{}", data.display());
    }
}

#[test]
fn lift_off_release_matches_the_shipped_concentric_scenarios() {
    // The shipped concentric scenarios store the lift-off time generate.py computed on the
    // 2 kHz grid; `--lift-off` recomputes it (interpolated) from the same muscle.
    let Some(dir) = data_dir() else { return };
    let tmp = tempfile::tempdir().unwrap();
    for grams in [100, 800, 1800] {
        let scenario = root().join(format!("scenarios/guenther2007/concentric-{grams}.json"));
        let stored: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&scenario).unwrap()).unwrap();
        let stored = stored["protocol"]["release"].as_f64().unwrap();
        let data = dir.join(format!("concentric/31_concentric_piglet_guenther{grams}.dat"));
        let o = sedof(
            tmp.path(),
            &["compare", scenario.to_str().unwrap(), data.to_str().unwrap(), "--lift-off", "--json", "-o", "out"],
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let t = json(&o)["release_s"].as_f64().unwrap();
        assert!(t <= stored + 1e-9 && t > stored - 5e-4, "{grams} g: lift-off {t} s, stored {stored} s");
    }
}

#[test]
fn fit_lowers_the_error_on_a_real_isometric_record() {
    let Some(dir) = data_dir() else { return };
    let data = dir.join("isometric/33_isometric_piglet_guenther100.dat");
    let tmp = tempfile::tempdir().unwrap();
    let folder = root().join("scenarios/guenther2007");
    let o = sedof(
        tmp.path(),
        &[
            "fit",
            folder.to_str().unwrap(),
            data.to_str().unwrap(),
            "--param",
            "muscle.f_ae_max",
            "--param",
            "activation_dynamics.tau_act",
            "--param",
            "activation_dynamics.tau_deact",
            "--json",
            "-q",
            "-o",
            "out",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = json(&o);
    let (before, after) = (r["rms_before"].as_f64().unwrap(), r["rms_after"].as_f64().unwrap());
    // Measured when written: 2.42 N with the median piglet muscle, 0.59 N fitted.
    assert!(after < 0.5 * before, "fit did not halve the RMS error: {before} -> {after}");
    assert!(tmp.path().join("out/fit.json").is_file());
    assert!(tmp.path().join("out/33_isometric_piglet_guenther100.svg").is_file());
    assert!(tmp.path().join("out/33_isometric_piglet_guenther100.fitted.json").is_file());
}

/// Standard normal deviates from a seeded xorshift generator (Box-Muller), so the noise
/// and hence the test are the same on every run and platform.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

const SYNTHETIC: &str = r#"{
  "name": "synthetic-concentric",
  "duration": 0.09,
  "muscle": {"f_ae_max": F_AE_MAX, "d_pde_max": D_PDE_MAX, "r_pde": 0.05,
             "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
  "activation": 1.0,
  "protocol": {"type": "inertial", "length": 0.06, "release": 0.01, "mass": 1.0},
  "output": {"rate": 2000}
}"#;

#[test]
fn fit_recovers_known_parameters_from_noisy_synthetic_data() {
    // Truth: F_AE,max = 27 N, D_PDE,max = 1400 N·s/m. The record is the simulated
    // shortening velocity after release against 1 kg, every 1 ms for 80 ms, with seeded
    // Gaussian noise of 0.5 mm/s (about 1 % of the plateau velocity).
    let tmp = tempfile::tempdir().unwrap();
    let truth = SYNTHETIC.replace("F_AE_MAX", "27.0").replace("D_PDE_MAX", "1400.0");
    std::fs::write(tmp.path().join("truth.json"), &truth).unwrap();
    let o = sedof(tmp.path(), &["run", "truth.json", "--csv", "truth.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = std::fs::read_to_string(tmp.path().join("truth.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').map(bare).collect();
    let (it, iv) = (head.iter().position(|h| *h == "t").unwrap(), head.iter().position(|h| *h == "v_m").unwrap());
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[it].parse().unwrap(), c[iv].parse().unwrap())
        })
        .collect();
    let mut noise = Noise(0x5EED_2007);
    let sigma = 5e-4;
    let mut data = String::from("time\tvel\n");
    for &(t, v_m) in rows.iter().filter(|r| r.0 >= 0.011 - 1e-12) {
        if ((t - 0.01) * 2000.0).round() as i64 % 2 == 0 {
            data.push_str(&format!("{}\t{}\n", t - 0.01, -v_m + sigma * noise.normal()));
        }
    }
    std::fs::write(tmp.path().join("31_concentric_synthetic1000.dat"), data).unwrap();
    // Start from the median piglet muscle (30 N, 1000 N·s/m).
    let start = SYNTHETIC.replace("F_AE_MAX", "30.0").replace("D_PDE_MAX", "1000.0");
    std::fs::write(tmp.path().join("start.json"), &start).unwrap();
    let fit = [
        "fit",
        "start.json",
        "31_concentric_synthetic1000.dat",
        "--param",
        "muscle.f_ae_max",
        "--param",
        "muscle.d_pde_max",
        "--json",
        "-q",
    ];
    let o = sedof(tmp.path(), &fit);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = json(&o);
    eprintln!("synthetic fit: {}", serde_json::to_string(&r["params"]).unwrap());
    for (i, truth) in [(0, 27.0), (1, 1400.0)] {
        let p = &r["params"][i];
        let (value, se) = (p["value"].as_f64().unwrap(), p["std_error"].as_f64().unwrap());
        // Tolerances: within 1 % of the truth, and within 4 standard errors of it (the
        // noise is the only error source, so the Jacobian's uncertainty must cover it).
        assert!((value - truth).abs() < 0.01 * truth, "{}: {value} vs {truth}", p["path"]);
        assert!((value - truth).abs() < 4.0 * se, "{}: {value} vs {truth}, std error {se}", p["path"]);
        assert!(se > 0.0 && se < 0.01 * truth, "{}: std error {se}", p["path"]);
    }
    // Deterministic: one worker thread gives the very same result as the default pool
    // (every simulation lands in its own slot, whatever the scheduling).
    let one = sedof(tmp.path(), &[&fit[..], &["--threads", "1"]].concat());
    assert_eq!(json(&one), r, "the fit depends on the thread count");
    // The residual RMS ends at the noise level.
    let after = r["rms_after"].as_f64().unwrap();
    assert!(after > 0.7 * sigma && after < 1.3 * sigma, "RMS after fit {after} vs noise {sigma}");
}

#[test]
fn joint_fit_of_mixed_kinds_weighs_by_noise_and_writes_profiles() {
    // One synthetic muscle (27 N, 1400 N·s/m) seen by two kinds of record: the velocity
    // after release (noise 0.5 mm/s) and the phase plane F_M(v) (noise 0.05 N on F).
    let tmp = tempfile::tempdir().unwrap();
    let truth = SYNTHETIC.replace("F_AE_MAX", "27.0").replace("D_PDE_MAX", "1400.0");
    std::fs::write(tmp.path().join("truth.json"), &truth).unwrap();
    let o = sedof(tmp.path(), &["run", "truth.json", "--csv", "truth.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = std::fs::read_to_string(tmp.path().join("truth.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').map(bare).collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (it, iv, i_f) = (col("t"), col("v_m"), col("f_m"));
    let rows: Vec<[f64; 3]> = lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            [c[it].parse().unwrap(), c[iv].parse().unwrap(), c[i_f].parse().unwrap()]
        })
        .collect();
    let mut noise = Noise(0x0001_0024);
    let (mut vel, mut plane) = (String::from("time\tvel\n"), String::from("vel\tforce\n"));
    for (k, r) in rows.iter().filter(|r| r[0] >= 0.011 - 1e-12).enumerate() {
        if k % 2 == 0 {
            vel.push_str(&format!("{}\t{}\n", r[0] - 0.01, -r[1] + 5e-4 * noise.normal()));
        }
        // The phase plane up to the velocity peak (the part the records hold).
        if k % 4 == 0 && r[0] < 0.04 {
            plane.push_str(&format!("{}\t{}\n", -r[1], r[2] + 0.05 * noise.normal()));
        }
    }
    std::fs::write(tmp.path().join("31_concentric_synthetic1000.dat"), vel).unwrap();
    std::fs::write(tmp.path().join("34_quickrelease_synthetic1000.dat"), plane).unwrap();
    let start = SYNTHETIC.replace("F_AE_MAX", "30.0").replace("D_PDE_MAX", "1000.0");
    std::fs::write(tmp.path().join("start.json"), &start).unwrap();
    let args = [
        "fit",
        "start.json",
        "31_concentric_synthetic1000.dat",
        "34_quickrelease_synthetic1000.dat",
        "--param",
        "muscle.f_ae_max",
        "--param",
        "muscle.d_pde_max",
        "--profile",
        "--profile-points",
        "5",
        "-o",
        "out",
        "-q",
    ];
    let o = sedof(tmp.path(), &[&args[..], &["--json"]].concat());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = json(&o);
    assert_eq!((r["kind"].as_str(), r["weights"].as_str()), (Some("mixed"), Some("noise")));
    assert!(r["unit"].is_null() && r["rms_after"].is_null(), "mixed kinds have no common unit");
    // Each record's noise is estimated from the record alone: near what was added on the
    // densely sampled velocity record; on the coarse, strongly curved phase plane the
    // curvature adds to it (documented), so only a lower limit holds there.
    for (i, (kind, sigma, most)) in [("concentric", 5e-4, 1.6), ("quickrelease", 0.05, 20.0)].into_iter().enumerate() {
        let rec = &r["after"][i];
        assert_eq!(rec["kind"], kind);
        let n = rec["noise"].as_f64().unwrap();
        assert!(n > 0.6 * sigma && n < most * sigma, "{kind}: noise {n} vs {sigma}");
        assert!(rec["rms"].as_f64().unwrap() < 2.5 * sigma, "{kind}: the joint fit leaves only the noise");
    }
    let f = &r["params"][0];
    assert!((f["value"].as_f64().unwrap() - 27.0).abs() < 0.27, "{f}");
    // Covariance and correlation in the order of params.
    let (cov, corr) = (&r["covariance"], &r["correlation"]);
    let (c01, c10) = (cov[0][1].as_f64().unwrap(), cov[1][0].as_f64().unwrap());
    assert!((c01 - c10).abs() <= 1e-12 * c01.abs(), "a symmetric covariance: {c01} vs {c10}");
    assert_eq!((corr[0][0].as_f64(), corr[1][1].as_f64()), (Some(1.0), Some(1.0)));
    let r01 = corr[0][1].as_f64().unwrap();
    let expect = c01 / (cov[0][0].as_f64().unwrap() * cov[1][1].as_f64().unwrap()).sqrt();
    assert!((r01 - expect).abs() < 1e-12 && r01.abs() < 1.0);
    // Profiles: an interval around each value, and both files per parameter.
    for (i, p) in r["profiles"].as_array().unwrap().iter().enumerate() {
        let value = r["params"][i]["value"].as_f64().unwrap();
        assert_eq!(p["flat"], false, "{p}");
        assert!(p["lower"].as_f64().unwrap() < value && value < p["upper"].as_f64().unwrap(), "{p}");
        let path = p["path"].as_str().unwrap();
        let csv = std::fs::read_to_string(tmp.path().join(format!("out/profile-{path}.csv"))).unwrap();
        assert_eq!(csv.lines().count(), 1 + p["points"].as_array().unwrap().len());
        assert!(tmp.path().join(format!("out/profile-{path}.svg")).is_file());
    }
    // The text output shows the correlation table and the per-record noise.
    let o = sedof(tmp.path(), &args);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("correlation:") && text.contains("(noise ") && text.contains("95 % interval"), "{text}");
}

#[test]
fn mismatched_or_broken_inputs_are_invalid_input() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("bad.dat"), "time\tforce\n0.0\t1.0\n0.1\toops\n").unwrap();
    std::fs::write(tmp.path().join("qr.dat"), "vel\tforce\n0.0\t27\n0.1\t10\n").unwrap();
    let iso = root().join("scenarios/guenther2007/isometric-100.json");
    let iso = iso.to_str().unwrap();
    let o = sedof(tmp.path(), &["compare", iso, "bad.dat"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bad.dat: line 3") && stderr(&o).contains("not a number"), "{}", stderr(&o));
    let o = sedof(tmp.path(), &["compare", iso, "qr.dat"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("protocol.type = \"isometric\"") && stderr(&o).contains("inertial"), "{}", stderr(&o));
    let o = sedof(tmp.path(), &["fit", iso, "qr.dat", "--param", "muscle.nope"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--param muscle.nope"), "{}", stderr(&o));
    std::fs::write(tmp.path().join("iso100.dat"), "time\tforce\n0.0\t0.0\n1.0\t20\n").unwrap();
    let o =
        sedof(tmp.path(), &["fit", iso, "iso100.dat", "--param", "muscle.f_ae_max", "--bounds", "muscle.f_ae_max=5:1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("need finite LO < HI"), "{}", stderr(&o));
    // Records of different kinds (N and m/s) are not mixed in one fit with equal weights.
    std::fs::write(tmp.path().join("x_isometric_100.dat"), "time\tforce\n0.0\t0.0\n1.0\t20\n").unwrap();
    std::fs::write(tmp.path().join("x_quickrelease_200.dat"), "vel\tforce\n0.0\t27\n0.1\t10\n").unwrap();
    let folder = root().join("scenarios/guenther2007");
    let o = sedof(
        tmp.path(),
        &[
            "fit",
            folder.to_str().unwrap(),
            "x_isometric_100.dat",
            "x_quickrelease_200.dat",
            "--param",
            "muscle.f_ae_max",
            "--weights",
            "equal",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("records of different kinds"), "{}", stderr(&o));
    // A folder without the record's scenario names the file it looked for.
    std::fs::write(tmp.path().join("x_concentric_123.dat"), "time\tvel\n0.0\t0.0\n0.1\t0.01\n").unwrap();
    let o = sedof(tmp.path(), &["fit", folder.to_str().unwrap(), "x_concentric_123.dat", "--param", "muscle.f_ae_max"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("concentric-123.json"), "{}", stderr(&o));
}

/// `sedof fit scenarios/guenther2007 DATA PARAMS -q EXTRA` run in `dir`.
fn fit_one(dir: &Path, data: &Path, params: &[&str], extra: &[&str]) -> std::process::Output {
    let folder = root().join("scenarios/guenther2007");
    let mut args = vec!["fit", folder.to_str().unwrap(), data.to_str().unwrap()];
    args.extend_from_slice(params);
    args.push("-q");
    args.extend_from_slice(extra);
    sedof(dir, &args)
}

/// Issue 23: `--gradient sensitivity|fd`, sensitivities by default; the JSON's `gradient`
/// entry and the text output name the method; a parameter without sensitivities (a table
/// point) falls back to finite differences by default and is refused with `--gradient
/// sensitivity`.
#[test]
fn fit_gradient_is_chosen_named_and_refused_where_unavailable() {
    let Some(dir) = data_dir() else { return };
    let data = dir.join("isometric/33_isometric_piglet_guenther100.dat");
    let tmp = tempfile::tempdir().unwrap();
    let fit = |extra: &[&str]| fit_one(tmp.path(), &data, &["--param", "muscle.f_ae_max"], extra);
    let o = fit(&["--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let sens = json(&o);
    assert!(sens["gradient"].as_str().unwrap().contains("sensitivity"), "{}", sens["gradient"]);
    let o = fit(&["--json", "--gradient", "fd"]);
    let fd = json(&o);
    assert!(fd["gradient"].as_str().unwrap().contains("finite differences"), "{}", fd["gradient"]);
    let (a, b) = (sens["params"][0]["value"].as_f64().unwrap(), fd["params"][0]["value"].as_f64().unwrap());
    assert!((a - b).abs() < 1e-3 * b, "{a} vs {b}");
    let o = fit(&[]);
    assert!(stdout(&o).lines().next().unwrap().contains("gradients by forward sensitivities"), "{}", stdout(&o));
    let o = fit(&["--gradient", "fd"]);
    assert!(stdout(&o).lines().next().unwrap().contains("gradients by finite differences"), "{}", stdout(&o));
    // A table's points are not differentiated: finite differences, and the reason.
    let table = r#"muscle.serial={"law":"table","interpolation":"linear","points":[[0.01,0],[0.0105,12],[0.012,60]]}"#;
    let point = ["--param", "muscle.f_ae_max", "--param", "muscle.serial.points.2.1"];
    let fit_table = |extra: &[&str]| fit_one(tmp.path(), &data, &point, &[&["--set", table], extra].concat());
    let o = fit_table(&["--json", "--max-iterations", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let g = json(&o)["gradient"].as_str().unwrap().to_string();
    assert!(g.starts_with("finite differences") && g.contains("table points are not differentiable"), "{g}");
    let o = fit_table(&["--gradient", "sensitivity"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--gradient sensitivity:") && stderr(&o).contains("muscle.serial.points.2.1"),
        "{}",
        stderr(&o)
    );
    // The gearing closure has sensitivities (issue 23's second round).
    let gear = r#"muscle.closure={"type":"gearing","kappa":0.2}"#;
    let o = fit(&["--set", gear, "--json", "--max-iterations", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(json(&o)["gradient"].as_str().unwrap().contains("sensitivit"), "{}", json(&o)["gradient"]);
    let o = fit(&["--gradient", "adjoint"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("must be sensitivity or fd"), "{}", stderr(&o));
}

#[test]
fn fit_ftol_polishes_and_bad_values_are_refused() {
    let Some(dir) = data_dir() else { return };
    let data = dir.join("quickrelease/34_quickrelease_piglet_guenther400.dat");
    let tmp = tempfile::tempdir().unwrap();
    let params = ["--param", "muscle.f_ae_max", "--param", "muscle.r_pde", "--bounds", "muscle.r_pde=0.001:0.5"];
    let fit = |extra: &[&str]| fit_one(tmp.path(), &data, &params, &[&["--weights", "equal"], extra].concat());
    let loose = json(&fit(&["--json"]));
    let tight = json(&fit(&["--json", "--ftol", "1e-10"]));
    let (a, b) = (loose["rms_after"].as_f64().unwrap(), tight["rms_after"].as_f64().unwrap());
    assert!(b <= a, "a tighter ftol ended at a higher RMS: {b} > {a}");
    assert!(tight["iterations"].as_u64().unwrap() >= loose["iterations"].as_u64().unwrap());
    for (bad, shown) in [("--ftol=-1", "-1"), ("--ftol=nan", "NaN"), ("--ftol=inf", "inf")] {
        let o = fit(&[bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(stderr(&o).contains(&format!("--ftol {shown}: must be finite and >= 0")), "{bad}: {}", stderr(&o));
    }
}

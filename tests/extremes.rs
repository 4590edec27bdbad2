//! Numerical extremes, budgets, output faults and reproducibility (issue 8).
//!
//! Each extreme either completes with its energy balance closed, or stops with a
//! [`RunError`] that names the time and the state; none may hang (every run here carries
//! a step and a wall-clock budget) or panic.
//!
//! Energy tolerance: the balance `W_M = W_AE + Q_PDE + ΔE_SE (+ event losses)` is checked
//! on quadratures that the integrator carries as extra states under the same `rtol`, so
//! its residual is a sum of local errors of a few terms: a relative residual (of the
//! largest term) of `1e3 · rtol` leaves a wide margin over what these runs measure
//! (see `docs/reliability.md`) while still catching a missing or double-counted term,
//! which is of order 1.

use crate::common::*;
use sedof_core::integrate::{self, Control, NullSink, Report, RunError, VecSink};
use sedof_core::problem::{EventKind, Problem};
use sedof_core::scenario::Scenario;
use serde_json::{json, Value};
use std::time::Instant;

/// A small isometric tetanus of the median piglet muscle, with budgets so nothing hangs.
fn tetanus() -> Value {
    json!({
        "name": "extreme", "duration": 0.05,
        "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01,
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
        "activation": {"type": "steps", "points": [[0, 0], [0.005, 1]]},
        "protocol": {"type": "isometric", "length": 0.06},
        "solver": {"max_steps": 200000, "max_wall_time": 20},
        "output": {"rate": 2000}
    })
}

fn run(v: &Value) -> (Report, f64) {
    let p = Problem::new(&Scenario::from_value(v).unwrap_or_else(|e| panic!("{e}"))).unwrap_or_else(|e| panic!("{e}"));
    let started = Instant::now();
    let r = integrate::run(&p, &mut NullSink, &Control::default());
    (r, started.elapsed().as_secs_f64())
}

const ENERGY_TOL_PER_RTOL: f64 = 1e3;

/// A completed run closes its energy balance; a failed one names a time inside the run
/// and a finite state.
fn judge(label: &str, v: &Value, r: &Report) -> String {
    let rtol = v["solver"]["rtol"].as_f64().unwrap_or(1e-8);
    match &r.outcome {
        Ok(()) => {
            let rel = r.relative_residual();
            assert!(
                rel <= ENERGY_TOL_PER_RTOL * rtol,
                "{label}: relative energy residual {rel:e} > {:e}",
                ENERGY_TOL_PER_RTOL * rtol
            );
            format!(
                "{label}: completed, {} steps, {} switches, relative residual {rel:.1e}",
                r.stats.steps, r.stats.switches
            )
        }
        Err(e) => {
            let t = e.time().unwrap_or_else(|| panic!("{label}: error without a time: {e}"));
            let d = v["duration"].as_f64().unwrap();
            assert!((0.0..=d).contains(&t), "{label}: error time {t} outside the run");
            let msg = e.to_string();
            assert!(
                msg.contains("t = ") && msg.contains("l_AE = ") && msg.contains("F_M = "),
                "{label}: message lacks time or state: {msg}"
            );
            format!("{label}: stopped: {msg}")
        }
    }
}

#[test]
fn se_stiffness_from_1e2_to_1e9() {
    for (k, expect_ok) in [(1e2, false), (1e3, true), (3e4, true), (1e6, true), (1e9, true)] {
        let mut v = tetanus();
        v["muscle"]["serial"]["stiffness"] = json!(k);
        v["duration"] = json!(0.5);
        v["output"]["rate"] = json!(200);
        // 30 N stretches a 1e2 N/m SE by 0.3 m, far beyond the 0.05 m the muscle has beside
        // slack: the AE must shorten to zero length, which ends the run as the core issue
        // demands. With 1e3 N/m the stretch is 0.03 m and l_AE stays 0.02 m.
        let (r, wall) = run(&v);
        let line = judge(&format!("k_SE = {k:e} N/m"), &v, &r);
        eprintln!("{line} ({wall:.2} s)");
        assert_eq!(r.outcome.is_ok(), expect_ok, "{line}");
        if !expect_ok {
            // l_AE = 0 when the SE spans the whole muscle, F = k · (0.06 - 0.01) = 5 N,
            // reached at t(5 N) of the closed form below.
            let Err(RunError::ImpossibleState { symbol: "l_AE", t, .. }) = r.outcome else { panic!("{line}") };
            let t_expected = 0.005 + 1000.0 / k * ((30.0f64 / 25.0).ln() - 0.99 * 5.0 / 30.0);
            assert!((t - t_expected).abs() < 1e-6, "{line}: collapse at {t} s, closed form {t_expected} s");
        }
        if k >= 1e6 {
            // Isometric eigenvalue -k_SE / d_PDE <= -1e3 /s at 1000 N·s/m, and -1e5 /s at the
            // 10 N·s/m of the unloaded damper: `auto` must hand over to the stiff solver.
            assert!(r.stats.switches >= 1, "{line}: auto did not switch");
        }
        if expect_ok {
            // Closed form of isometric loading with a linear SE on the plateau (C.1 is
            // separable): t(F) = D / k · (ln(F_AE / (F_AE - F)) - (1 - R) · F / F_AE) from
            // the activation step, here 0.495 s before the end.
            let t_of = |f: f64| 1000.0 / k * ((30.0 / (30.0 - f)).ln() - 0.99 * f / 30.0);
            let (mut lo, mut hi) = (0.0, 30.0);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if t_of(mid) < 0.495 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let f = r.last.unwrap().state.f_m;
            assert!((f - lo).abs() < 1e-5 * 30.0, "{line}: F_M = {f} N, closed form {lo} N");
        }
    }
}

#[test]
fn r_pde_down_to_1e_6() {
    for r_pde in [1e-2, 1e-4, 1e-6] {
        // Isometric loading from slack: the damper starts at D · R_PDE, so dl_SE/dt starts
        // at F_AE / (D · R_PDE) and the eigenvalue at -k_SE / (D · R_PDE).
        let mut v = tetanus();
        v["muscle"]["r_pde"] = json!(r_pde);
        let (r, wall) = run(&v);
        let line = judge(&format!("isometric, r_pde = {r_pde:e}"), &v, &r);
        eprintln!("{line} ({wall:.2} s)");
        assert!(r.outcome.is_ok(), "{line}");
        // Quick release to a low clamp force: shortening at low force is up to 1/R_PDE²
        // stiffer than the isometric state; at small R_PDE the AE shortens at
        // ~F_AE / (D · R_PDE) and may reach zero length within the run.
        let mut v = tetanus();
        v["muscle"]["r_pde"] = json!(r_pde);
        v["activation"] = json!(1);
        v["protocol"] = json!({"type": "isotonic", "length": 0.06, "release": 0.01, "force": 0.3});
        let (r, wall) = run(&v);
        let line = judge(&format!("force clamp 0.3 N, r_pde = {r_pde:e}"), &v, &r);
        eprintln!("{line} ({wall:.2} s)");
        match &r.outcome {
            Ok(()) => {}
            Err(RunError::ImpossibleState { symbol: "l_AE", t, state, .. }) => {
                // Under a force clamp on the plateau the AE moves at the constant speed
                // v = (F - F_AE) / d_PDE(F) (C.1 with l_SE fixed by the clamp), from the
                // isometric l_AE = l_M - (slack + F_AE / k_SE): the collapse time is exact.
                let d = 1000.0 * ((1.0 - r_pde) * 0.3 / 30.0 + r_pde);
                let l_ae0 = 0.06 - (0.01 + 30.0 / 30000.0);
                let t_expected = 0.01 + l_ae0 / ((30.0 - 0.3) / d);
                assert!((t - t_expected).abs() < 1e-6 * t_expected, "{line}: collapse at {t}, expected {t_expected}");
                assert!(state.l_ae.abs() < 1e-9, "{line}: the reported state is not at l_AE = 0");
            }
            Err(e) => panic!("{line}: unexpected {e}"),
        }
    }
}

#[test]
fn masses_from_1_mg_to_100_kg() {
    for mass in [1e-6, 1e-3, 0.5, 10.0, 100.0] {
        let mut v = tetanus();
        v["activation"] = json!(1);
        v["duration"] = json!(0.03);
        v["protocol"] = json!({"type": "inertial", "length": 0.06, "release": 0.01, "mass": mass});
        let (r, wall) = run(&v);
        let line = judge(&format!("inertial, m = {mass:e} kg"), &v, &r);
        eprintln!("{line} ({wall:.2} s)");
        assert!(wall < 15.0, "{line}: {wall} s");
        if let Ok(()) = r.outcome {
            let s = r.last.unwrap().state;
            // 100 kg weighs 981 N against 30 N of active force: the muscle must lengthen.
            if mass >= 10.0 {
                assert!(s.v_m > 0.0 && s.l_m > 0.06, "{line}: {s:?}");
            }
            // 1 mg weighs 1e-5 N: the muscle shortens against almost nothing.
            if mass <= 1e-3 {
                assert!(s.l_m < 0.06, "{line}: {s:?}");
            }
        }
    }
}

#[test]
fn activation_steps_one_nanosecond_apart() {
    let mut v = tetanus();
    let t0 = 0.01;
    let mut pts = vec![json!([0, 0])];
    for i in 0..20 {
        pts.push(json!([t0 + i as f64 * 1e-9, if i % 2 == 0 { 1.0 } else { 0.2 }]));
    }
    v["activation"] = json!({"type": "steps", "points": pts});
    let p = Problem::new(&Scenario::from_value(&v).unwrap()).unwrap();
    assert_eq!(p.stops().len(), 21, "each step is its own stop time");
    let mut sink = VecSink::default();
    let r = integrate::run(&p, &mut sink, &Control::default());
    let line = judge("20 activation steps 1 ns apart", &v, &r);
    eprintln!("{line}");
    assert!(r.outcome.is_ok(), "{line}");
    assert_eq!(sink.events.iter().filter(|e| e.kind == EventKind::ActivationStep).count(), 20);
    // The last step leaves q = 0.2 (19 is odd): the force settles at 0.2 · 30 N = 6 N.
    let f = r.last.unwrap().state.f_m;
    assert!((f - 6.0).abs() < 0.05, "{line}: F_M = {f}");
    assert_eq!(sink.samples.len() as u64, p.sample_count());
}

#[test]
fn step_budget_ends_the_run_with_its_name_and_keeps_the_samples() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(
        dir.path(),
        &[
            "run",
            scenario("isometric-tetanus.json").to_str().unwrap(),
            "--set",
            "solver.max_steps=40",
            "--csv",
            "out.csv",
            "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("solver.max_steps = 40") && err.contains("t = ") && err.contains("l_SE = "), "{err}");
    let s = json(&o);
    assert_eq!(s["error"]["kind"], "step_budget");
    let t = s["error"]["t"].as_f64().unwrap();
    assert!(t > 0.0 && t < 0.5, "{t}");
    let rows = std::fs::read_to_string(dir.path().join("out.csv")).unwrap().lines().count() as u64 - 1;
    assert_eq!(rows, s["samples"].as_u64().unwrap(), "every sample before the failure is kept");
    assert!(rows > 0 && rows < s["expected_samples"].as_u64().unwrap());
}

#[test]
fn wall_clock_budget_ends_the_run_with_its_name() {
    // 1e-7 s is spent before the first step ends, on any machine.
    let mut v = tetanus();
    v["solver"]["max_wall_time"] = json!(1e-7);
    let (r, _) = run(&v);
    match &r.outcome {
        Err(e @ RunError::WallBudget { .. }) => {
            let m = e.to_string();
            assert!(m.contains("solver.max_wall_time = 0.0000001 s") && m.contains("l_AE = "), "{m}");
        }
        other => panic!("expected the wall-clock budget, got {other:?}"),
    }
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(
        dir.path(),
        &["run", scenario("quick-release.json").to_str().unwrap(), "--set", "solver.max_wall_time=1e-7", "--no-output"],
    );
    assert_eq!(o.status.code(), Some(3));
    assert!(stderr(&o).contains("wall-clock budget"), "{}", stderr(&o));
}

/// Output faults: the run reports an I/O error (exit 1) and no file appears at the target.
mod faults {
    use super::*;
    use std::path::Path;
    use std::process::Command;

    /// Exit 1, the path as given named in full (`--csv PATH`), no temporary file named,
    /// nothing at the target.
    fn assert_runtime_error(o: &std::process::Output, target: &Path) {
        assert_eq!(o.status.code(), Some(1), "{}", stderr(o));
        let err = stderr(o);
        assert!(err.starts_with("sedof: ") && !err.contains("panicked"), "{err}");
        assert!(err.contains(&format!("--csv {}", target.display())), "names the path as given: {err}");
        assert!(!err.contains(".sedof-") && !err.contains(".tmp-"), "names no temporary file: {err}");
        assert!(!target.exists(), "{} exists after a failed write", target.display());
    }

    #[test]
    fn a_file_where_a_folder_should_be() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("plain-file"), "x").unwrap();
        for target in ["plain-file/out.csv", "plain-file/deeper/out.csv"] {
            let o = sedof(dir.path(), &["run", scenario("isometric-tetanus.json").to_str().unwrap(), "--csv", target]);
            assert_runtime_error(&o, Path::new(target));
            assert!(stderr(&o).contains("plain-file"), "{}", stderr(&o));
        }
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, vec!["plain-file"]);
    }

    /// A tmpfs mounted here (root in a container allows it); `None` where mounting fails.
    struct Tmpfs(std::path::PathBuf);
    impl Tmpfs {
        fn mount(at: &Path, opts: &str) -> Option<Self> {
            std::fs::create_dir_all(at).ok()?;
            let ok = Command::new("mount")
                .args(["-t", "tmpfs", "-o", opts, "tmpfs"])
                .arg(at)
                .output()
                .ok()?
                .status
                .success();
            ok.then(|| Tmpfs(at.to_path_buf()))
        }
    }
    impl Drop for Tmpfs {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(&self.0).status();
        }
    }

    #[test]
    fn read_only_output_folder() {
        let dir = tempfile::tempdir().unwrap();
        let mnt = dir.path().join("ro");
        let target = mnt.join("out.csv");
        if let Some(_m) = Tmpfs::mount(&mnt, "ro,size=64k") {
            let o = sedof(
                dir.path(),
                &["run", scenario("isometric-tetanus.json").to_str().unwrap(), "--csv", target.to_str().unwrap()],
            );
            assert_runtime_error(&o, &target);
            assert!(stderr(&o).contains("Read-only file system"), "{}", stderr(&o));
        } else {
            // Not root or no mount here: permission bits stop non-root users the same way.
            eprintln!("read_only_output_folder: cannot mount a tmpfs here; using a mode-0555 folder");
            std::fs::create_dir_all(&mnt).unwrap();
            let mut perm = std::fs::metadata(&mnt).unwrap().permissions();
            std::os::unix::fs::PermissionsExt::set_mode(&mut perm, 0o555);
            std::fs::set_permissions(&mnt, perm).unwrap();
            let o = sedof(
                dir.path(),
                &["run", scenario("isometric-tetanus.json").to_str().unwrap(), "--csv", target.to_str().unwrap()],
            );
            if o.status.code() != Some(0) {
                assert_runtime_error(&o, &target);
            }
        }
    }

    /// A full disk: a 64 KiB tmpfs where mounting works, else a 64 KiB file-size limit
    /// (`ulimit -f`, with SIGXFSZ ignored so the write fails with EFBIG instead of killing
    /// the process). The CSV of the tetanus is ~3 MB, far beyond either.
    #[test]
    fn full_disk() {
        let dir = tempfile::tempdir().unwrap();
        let mnt = dir.path().join("full");
        let target = mnt.join("out.csv");
        let scen = scenario("isometric-tetanus.json");
        if let Some(_m) = Tmpfs::mount(&mnt, "size=64k") {
            let o = sedof(dir.path(), &["run", scen.to_str().unwrap(), "--csv", target.to_str().unwrap()]);
            assert_runtime_error(&o, &target);
            assert!(stderr(&o).contains("No space left on device"), "{}", stderr(&o));
            let left: Vec<_> = std::fs::read_dir(&mnt).unwrap().collect();
            assert!(left.is_empty(), "temporary files left on the full disk: {left:?}");
        } else {
            eprintln!("full_disk: cannot mount a tmpfs here; using ulimit -f");
        }
        std::fs::create_dir_all(&mnt).unwrap();
        let script = format!(
            "trap '' XFSZ; ulimit -f 128; exec '{}' run '{}' --csv '{}'",
            env!("CARGO_BIN_EXE_sedof"),
            scen.display(),
            target.display()
        );
        let o = Command::new("sh").arg("-c").arg(script).current_dir(dir.path()).output().unwrap();
        assert_runtime_error(&o, &target);
        assert!(stderr(&o).contains("File too large"), "{}", stderr(&o));
        let left: Vec<_> = std::fs::read_dir(&mnt).unwrap().collect();
        assert!(left.is_empty(), "temporary files left after EFBIG: {left:?}");
    }
}

#[test]
fn the_same_scenario_twice_gives_byte_identical_csv() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["quick-release.json", "length-steps.json"] {
        let mut files = Vec::new();
        for i in 0..2 {
            let out = format!("run{i}.csv");
            let o = sedof(dir.path(), &["run", scenario(name).to_str().unwrap(), "--csv", &out]);
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
            files.push(std::fs::read(dir.path().join(out)).unwrap());
        }
        assert!(files[0].len() > 1000);
        assert!(files[0] == files[1], "{name}: two runs differ");
    }
}

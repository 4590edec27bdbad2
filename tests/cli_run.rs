//! The command-line contract of `sedof run`, `sedof schema` and the help texts (core
//! issue, "Scenario files and the CLI contract"): summary keys, CSV columns and row
//! count, event samples, overrides, exit codes, and that failures keep or withhold
//! output as documented.

use crate::common::*;
use serde_json::Value;
use std::path::Path;

/// The CSV as a header and rows of cells (empty cells stay empty strings).
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let header = lines.next().expect("a header row").split(',').map(|h| bare(h).to_string()).collect();
        let rows = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
        Csv { header, rows }
    }

    fn col(&self, name: &str) -> usize {
        self.header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    /// Column `name` of row `i` as a number.
    fn num(&self, i: usize, name: &str) -> f64 {
        let c = self.col(name);
        self.rows[i][c].parse().unwrap_or_else(|e| panic!("row {i} column {name} = {:?}: {e}", self.rows[i][c]))
    }
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs a shipped scenario with extra arguments in a fresh temp dir.
fn run_shipped(dir: &Path, name: &str, extra: &[&str]) -> std::process::Output {
    let scen = scenario(name);
    let mut args = vec!["run", path_str(&scen)];
    args.extend_from_slice(extra);
    sedof(dir, &args)
}

#[test]
fn json_summary_has_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_shipped(dir.path(), "isometric-tetanus.json", &["--json", "--no-output"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = json(&o);
    for key in ["t", "q", "l_m", "l_se", "l_ae", "v_m", "f_m", "f_ae"] {
        assert!(s["final"][key].is_number(), "final.{key} missing or not a number: {}", s["final"]);
    }
    for key in ["steps", "rejected", "rhs_evals", "switches"] {
        assert!(s["solver"][key].is_u64(), "solver.{key} missing or not a count: {}", s["solver"]);
    }
    assert_eq!(s["solver"]["method"], "auto", "the default method");
    assert!(s["wall_time_s"].as_f64().is_some_and(|w| w >= 0.0 && w.is_finite()));
    // The final state is at the duration, and consistent: l_M = l_SE + l_AE (Eq. 1) and
    // the fully active isometric tetanus has loaded the SE towards F_AE = 30 N.
    let f = &s["final"];
    assert_eq!(f["t"].as_f64(), Some(0.5));
    let (l_m, l_se, l_ae) = (f["l_m"].as_f64().unwrap(), f["l_se"].as_f64().unwrap(), f["l_ae"].as_f64().unwrap());
    assert!((l_m - 0.06).abs() < 1e-15 && (l_se + l_ae - l_m).abs() < 1e-15);
    assert_eq!(f["q"].as_f64(), Some(1.0));
    assert!((f["f_m"].as_f64().unwrap() - 30.0).abs() < 1e-3);
    assert!(s["solver"]["steps"].as_u64().unwrap() > 0);
}

#[test]
fn csv_has_the_documented_columns_and_one_row_per_grid_point() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    // 0.5 s at 333 samples/s: floor(166.5) + 1 = 167 rows, the last at 166/333 s < 0.5 s;
    // 0.5 s at 1000 samples/s: 501 rows, the last exactly at the duration.
    for (rate, rows) in [("333", 167usize), ("1000", 501)] {
        let set = format!("output.rate={rate}");
        let o = run_shipped(dir.path(), "isometric-tetanus.json", &["--csv", path_str(&csv), "--set", &set]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(o.stdout.is_empty(), "without --json nothing goes to stdout");
        let t = Csv::read(&csv);
        let wanted = "t,q,l_m,l_se,l_ae,v_m,v_se,v_ae,f_m,f_ae,f_pde,d_pde,kappa_eff";
        let mut last = 0;
        for name in wanted.split(',') {
            let c = t.col(name);
            assert!(name == "t" || c > last, "{name} out of the documented order in {:?}", t.header);
            last = c;
        }
        assert_eq!(t.rows.len(), rows, "rate {rate}");
        let r: f64 = rate.parse().unwrap();
        for (i, row) in t.rows.iter().enumerate() {
            assert_eq!(row.len(), t.header.len(), "row {i} has every column");
            assert_eq!(t.num(i, "t"), i as f64 / r, "row {i} lies on the grid k / rate");
        }
        // kappa_eff is undefined (empty) while the muscle length does not move.
        assert!(t.rows.iter().all(|row| row[t.col("kappa_eff")].is_empty()));
    }
}

#[test]
fn a_grid_point_on_an_event_takes_the_value_after_the_jump() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("steps.csv");
    // length-steps.json: a -0.5 mm step at 0.2 s; at 1000 samples/s row 200 is t = 0.2.
    let o = run_shipped(dir.path(), "length-steps.json", &["--csv", path_str(&csv), "--set", "output.rate=1000"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let t = Csv::read(&csv);
    assert_eq!(t.num(200, "t"), 0.2);
    assert_eq!(t.num(199, "l_m"), 0.06);
    assert!((t.num(200, "l_m") - 0.0595).abs() < 1e-15, "l_M after the step at the step time");
    // The PDE cannot move in zero time: the SE takes the whole step, so F drops by
    // k_SE · 0.5 mm = 15 N at once.
    let before = t.num(199, "l_se");
    let jump = t.num(200, "l_se") - before;
    assert!((jump + 0.0005).abs() < 1e-9, "l_SE jumps by the step: {jump}");
    assert!((t.num(199, "f_m") - t.num(200, "f_m") - 15.0).abs() < 1e-4);

    // se-loading-unloading.json: q steps 0 -> 1 at 0.05 s and 1 -> 0.3 at 0.3 s.
    let csv = dir.path().join("q.csv");
    let o =
        run_shipped(dir.path(), "se-loading-unloading.json", &["--csv", path_str(&csv), "--set", "output.rate=1000"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let t = Csv::read(&csv);
    assert_eq!((t.num(49, "q"), t.num(50, "q"), t.num(299, "q"), t.num(300, "q")), (0.0, 1.0, 1.0, 0.3));
    assert_eq!(t.num(50, "f_ae"), 30.0, "F_AE after the activation step");

    // isotonic-clamp.json: released to a 10 N clamp at 0.2 s; the row at 0.2 s is clamped.
    let csv = dir.path().join("clamp.csv");
    let o = run_shipped(dir.path(), "isotonic-clamp.json", &["--csv", path_str(&csv), "--set", "output.rate=1000"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let t = Csv::read(&csv);
    assert!((t.num(199, "f_m") - 30.0).abs() < 1e-6, "isometric before the release");
    assert_eq!(t.num(200, "f_m"), 10.0, "the clamp force at the release time");
    assert!(t.num(200, "v_m") < 0.0, "shortening from the release time on");

    // Regression: events exactly at the duration (validation allows them) were never
    // applied, so the last row showed the state before the jump.
    let scen = dir.path().join("end.json");
    let text = r#"{
      "name": "end", "duration": 0.1,
      "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01,
                 "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
      "activation": {"type": "steps", "points": [[0.0, 1.0], [0.1, 0.5]]},
      "protocol": {"type": "length_steps", "length": 0.06, "steps": [[0.05, 0.001], [0.1, -0.001]]},
      "output": {"rate": 1000}
    }"#;
    std::fs::write(&scen, text).unwrap();
    let csv = dir.path().join("end.csv");
    let o = sedof(dir.path(), &["run", path_str(&scen), "--csv", path_str(&csv), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let t = Csv::read(&csv);
    assert_eq!(t.rows.len(), 101);
    assert_eq!((t.num(99, "q"), t.num(100, "q")), (1.0, 0.5));
    assert!((t.num(99, "l_m") - 0.061).abs() < 1e-15 && (t.num(100, "l_m") - 0.06).abs() < 1e-15);
    let s = json(&o);
    assert_eq!((s["final"]["q"].as_f64(), s["final"]["l_m"].as_f64()), (Some(0.5), Some(0.06)), "the summary agrees");
}

#[test]
fn set_overrides_a_field_by_its_dotted_path() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_shipped(
        dir.path(),
        "isometric-tetanus.json",
        &[
            "--json",
            "--no-output",
            "--set",
            "protocol.length=0.07",
            "--set",
            "solver.method=\"bdf\"",
            "--set",
            "duration=0.2",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = json(&o);
    assert_eq!(s["final"]["l_m"].as_f64(), Some(0.07));
    assert_eq!(s["final"]["t"].as_f64(), Some(0.2));
    assert_eq!(s["solver"]["method"], "bdf");
    assert_eq!(s["samples"].as_u64(), Some(2001));
}

#[test]
fn bad_overrides_are_invalid_input() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    for (set, needle) in [
        ("muscle.no_such_field=1", "muscle.no_such_field"),
        ("muscle.r_pde.deeper=1", "muscle.r_pde"),
        ("muscle.r_pde=1.5", "muscle.r_pde = 1.5"),
        ("no-equals-sign", "PATH=VALUE"),
        ("solver.method=\"rk4\"", "solver.method"),
    ] {
        let o = run_shipped(dir.path(), "isometric-tetanus.json", &["--csv", path_str(&csv), "--set", set]);
        assert_eq!(o.status.code(), Some(2), "--set {set}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "--set {set}: stderr names {needle:?}: {}", stderr(&o));
        assert!(!csv.exists(), "--set {set}: nothing written");
    }
}

#[test]
fn invalid_scenarios_list_every_problem_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    let text = r#"{
      "name": "bad", "duration": 0.5, "colour": "red",
      "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 1.5,
                 "serial": {"law": "linear", "slack_length": 0.01, "stiffness": -3}},
      "activation": {"type": "steps", "points": [[0.0, 0.0], [0.1, 1.2]]},
      "protocol": {"type": "isometric", "length": 0.06}
    }"#;
    std::fs::write(&bad, text).unwrap();
    let csv = dir.path().join("out.csv");
    let o = sedof(dir.path(), &["run", path_str(&bad), "--csv", path_str(&csv), "--json"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    for needle in
        ["colour", "muscle.r_pde = 1.5", "muscle.serial.stiffness = -3: must be > 0", "activation.points.1.1 = 1.2"]
    {
        assert!(err.contains(needle), "stderr names {needle:?}:\n{err}");
    }
    assert!(o.stdout.is_empty(), "no summary for invalid input");
    assert!(!csv.exists(), "nothing written");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "not even a temporary file is left");

    // Not JSON, and a missing file: invalid input too, with the place named.
    std::fs::write(&bad, "{ \"name\": ").unwrap();
    let o = sedof(dir.path(), &["run", path_str(&bad), "--csv", path_str(&csv)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("line"), "{}", stderr(&o));
    let o = sedof(dir.path(), &["run", "no-such-file.json", "--csv", path_str(&csv)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no-such-file.json"), "{}", stderr(&o));
    assert!(!csv.exists());
}

#[test]
fn a_solver_failure_exits_3_and_keeps_the_samples_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let o = run_shipped(
        dir.path(),
        "isometric-tetanus.json",
        &["--csv", path_str(&csv), "--json", "--set", "solver.max_steps=30", "--set", "output.rate=1000"],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("solver.max_steps = 30") && err.contains("t = ") && err.contains("l_SE = "),
        "names the budget, the time and the state:\n{err}"
    );
    let s = json(&o);
    assert_eq!(s["status"], "failed");
    assert_eq!(s["error"]["kind"], "step_budget");
    let t_fail = s["error"]["t"].as_f64().unwrap();
    assert!(t_fail > 0.0 && t_fail < 0.5);

    // Every sample up to the failure is in the CSV, on the grid, and none after it.
    let t = Csv::read(&csv);
    let n = t.rows.len();
    assert!(n > 1 && n < 501, "{n} rows of 501");
    assert_eq!(s["samples"].as_u64(), Some(n as u64));
    for i in 0..n {
        assert_eq!(t.num(i, "t"), i as f64 / 1000.0);
    }
    assert!(t.num(n - 1, "t") <= t_fail + 1e-12);
    assert!(t_fail - t.num(n - 1, "t") < 1e-3 + 1e-12, "no grid point before the failure is missing");
}

#[test]
fn schema_prints_the_scenario_json_schema() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(dir.path(), &["schema"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s: Value = json(&o);
    let props = &s["properties"];
    for key in ["name", "duration", "muscle", "activation", "protocol", "solver", "output"] {
        assert!(props.get(key).is_some(), "schema documents {key}");
    }
    // Units are documented: the duration is in seconds.
    assert!(props["duration"].to_string().contains('s'), "{}", props["duration"]);
}

#[test]
fn help_shows_an_example_and_the_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    for args in [&["--help"][..], &["run", "--help"], &["help", "run"]] {
        let o = sedof(dir.path(), args);
        assert_eq!(o.status.code(), Some(0), "{args:?}");
        let h = stdout(&o);
        assert!(h.contains("Example") && h.contains("sedof run scenarios/"), "{args:?} shows an example:\n{h}");
        assert!(h.contains("Exit codes"), "{args:?} documents the exit codes:\n{h}");
        for code in ["0 ", "1 ", "2 ", "3 "] {
            assert!(h.lines().any(|l| l.trim_start().starts_with(code)), "{args:?}: exit code {code} listed");
        }
    }
    let o = sedof(dir.path(), &["schema", "--help"]);
    assert!(stdout(&o).contains("Example"));
}

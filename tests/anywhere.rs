//! Commands that work from anywhere, and a run that talks (issue "Safe at the edges",
//! parts 2 and 3): the shipped scenarios are compiled in, the README tour runs from a
//! folder outside the repository, `sedof run` says what it wrote (nothing with `-q`),
//! and `fit --param` suggests the path meant.

use crate::common::*;
use std::path::Path;
use std::process::Command;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The measured records, where they are (the data are never part of the program).
fn data_dir() -> Option<std::path::PathBuf> {
    let dir = std::env::var_os("SEDOF_GUENTHER2007_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root().join("..").join("shared").join("data").join("guenther2007"));
    dir.join("isometric").is_dir().then_some(dir)
}

/// The commands of the README's "A short tour" block, continuation lines joined.
fn readme_tour() -> Vec<String> {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let (_, rest) = readme.split_once("## A short tour").expect("a tour section");
    let (_, rest) = rest.split_once("```sh\n").expect("a sh block");
    let (block, _) = rest.split_once("```").unwrap();
    let mut out = Vec::new();
    let mut line = String::new();
    for l in block.lines() {
        match l.strip_suffix('\\') {
            Some(head) => line.push_str(head),
            None => {
                line.push_str(l);
                if !line.trim().is_empty() {
                    out.push(std::mem::take(&mut line));
                }
                line.clear();
            }
        }
    }
    out
}

#[test]
fn every_readme_tour_command_works_from_a_folder_outside_the_repository() {
    let tour = readme_tour();
    assert!(tour.len() >= 10, "{tour:#?}");
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert!(readme.contains("cargo install --locked --path ."), "the install line");
    let data = data_dir();
    let dir = tempfile::tempdir().unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_sedof")).parent().unwrap().to_path_buf();
    let mut ran = 0;
    for cmd in &tour {
        let c = cmd.trim_start();
        if c.starts_with("D=") || c.starts_with("export D=") {
            continue; // set below, to where the records are here (exported for Python too)
        }
        assert!(c.starts_with("sedof "), "a tour line runs sedof: {c}");
        if c.contains("$D") && data.is_none() {
            eprintln!("skipping (no measured data here): {c}");
            continue;
        }
        let mut sh = Command::new("sh");
        sh.args(["-c", c]).current_dir(dir.path());
        sh.env("PATH", format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default()));
        if let Some(d) = &data {
            sh.env("D", d);
        }
        let o = sh.output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{c}\n{}", stderr(&o));
        assert!(!stderr(&o).contains("cannot read"), "{c}\n{}", stderr(&o));
        ran += 1;
    }
    assert!(ran >= 9, "{ran} commands ran");
    // What the tour writes lands in the folder it runs in.
    for f in ["tetanus.csv", "quick-release.mcap", "hill/hill.csv", "paper/fig5-hyperbola.csv"] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    assert!(!dir.path().join("scenarios").exists());
}

#[test]
fn validate_runs_outside_the_repository_on_the_compiled_in_scenarios() {
    // `--scenarios DIR` overrides: an empty folder is invalid input (exit 2).
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("empty")).unwrap();
    let o = sedof(dir.path(), &["validate", "--scenarios", "empty"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--scenarios = empty: no *.json"), "{}", stderr(&o));
    // (The full suite from a folder outside the repository runs in the README tour.)
}

#[test]
fn shipped_scenarios_load_by_name_with_a_note_and_are_listed() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(dir.path(), &["scenarios"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let list = stdout(&o);
    let n = sedof_core::scenario::shipped::ALL.len();
    assert_eq!(list.lines().count(), n, "{list}");
    assert!(list.lines().any(|l| l.starts_with("quick-release ") && l.contains("Quick release against a 500 g mass")));
    assert!(list.contains("guenther2007/quickrelease-200 "));
    let o = sedof(dir.path(), &["scenarios", "--json"]);
    let j = json(&o);
    assert_eq!(j.as_array().unwrap().len(), n);
    assert_eq!(j[0]["file"].as_str().unwrap(), format!("scenarios/{}.json", j[0]["name"].as_str().unwrap()));

    for arg in ["quick-release", "scenarios/quick-release.json"] {
        let o = sedof(dir.path(), &["run", arg, "--no-output", "--json"]);
        assert_eq!(o.status.code(), Some(0), "{arg}: {}", stderr(&o));
        let err = stderr(&o);
        let notes: Vec<&str> = err.lines().filter(|l| l.starts_with("note:")).collect();
        assert_eq!(notes.len(), 1, "{arg}: one note: {err}");
        assert!(notes[0].contains(arg) && notes[0].contains("shipped scenario quick-release"), "{err}");
        assert_eq!(json(&o)["samples"], 3501);
    }
    // A file of that name here wins over the compiled-in copy.
    let own = std::fs::read_to_string(scenario("quick-release.json"))
        .unwrap()
        .replace("\"duration\": 0.35", "\"duration\": 0.3");
    std::fs::write(dir.path().join("quick-release"), own).unwrap();
    let o = sedof(dir.path(), &["run", "quick-release", "--no-output", "--json"]);
    assert_eq!(json(&o)["samples"], 3001);
    assert!(!stderr(&o).contains("note:"), "{}", stderr(&o));
    // Neither a file nor a shipped name: exit 2, pointing at the list.
    let o = sedof(dir.path(), &["run", "quick-releas", "--no-output"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("quick-releas") && stderr(&o).contains("sedof scenarios"), "{}", stderr(&o));
}

#[test]
fn a_successful_run_says_what_it_wrote_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let qr = scenario("quick-release.json");
    let o = sedof(dir.path(), &["run", s(&qr)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("wrote quick-release.mcap (3501 samples, completed, ") && err.ends_with(" s)\n"), "{err}");
    assert!(dir.path().join("quick-release.mcap").is_file());

    let o = sedof(dir.path(), &["run", s(&qr), "-o", "x.mcap", "--csv", "x.csv"]);
    assert!(stderr(&o).starts_with("wrote x.mcap and x.csv (3501 samples, completed, "), "{}", stderr(&o));
    let o = sedof(dir.path(), &["run", s(&qr), "--no-output"]);
    assert!(stderr(&o).starts_with("ran quick-release (3501 samples, completed, "), "{}", stderr(&o));

    // -q: nothing at all on stderr, notes and warnings included; errors still print.
    // (isovelocity-ramp lengthening beyond B warns; by name it also gets the note.)
    let warns = ["run", "isovelocity-ramp", "-o", "q.mcap", "--set", "protocol.velocity=0.5"];
    let o = sedof(dir.path(), &warns);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("note: ") && stderr(&o).contains("warning: "), "{}", stderr(&o));
    let o = sedof(dir.path(), &[&warns[..], &["-q"]].concat());
    assert_eq!(o.status.code(), Some(0));
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
    assert!(dir.path().join("q.mcap").is_file());
    let o = sedof(dir.path(), &["run", "quick-release", "-q", "--set", "muscle.r_pde=1.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("muscle.r_pde = 1.5"), "{}", stderr(&o));
}

#[test]
fn no_progress_bar_off_a_terminal_and_one_on_it() {
    // About 2 s of wall time: 100 s of tetanus at 10 kHz as CSV into /dev/null (a
    // device: written straight through).
    let dir = tempfile::tempdir().unwrap();
    let args = ["run", "isometric-tetanus", "--no-output", "--csv", "/dev/null", "--set", "duration=100"];
    let started = std::time::Instant::now();
    let o = sedof(dir.path(), &args);
    let wall = started.elapsed().as_secs_f64();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(!err.contains('[') && !err.contains('\r') && !err.contains('\u{1b}'), "no bar drawn: {err:?}");
    assert_eq!(err.lines().filter(|l| l.starts_with("wrote")).count(), 1, "{err}");
    if wall < 1.5 {
        eprintln!("no_progress_bar_off_a_terminal_and_one_on_it: the run took {wall:.2} s; bar check skipped");
        return;
    }
    // On a terminal (`script` provides one), the bar is drawn, then cleared before the line.
    let cmd = format!("'{}' {}", env!("CARGO_BIN_EXE_sedof"), args.join(" "));
    let started = std::time::Instant::now();
    let Some(o) = on_terminal(dir.path(), &cmd) else {
        eprintln!("no `script` here: terminal check skipped");
        return;
    };
    let wall = started.elapsed().as_secs_f64();
    let screen = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{screen}");
    assert!(screen.contains("wrote /dev/null (1000001 samples, completed, "), "{screen:?}");
    // With -q, nothing on the terminal either.
    let o = on_terminal(dir.path(), &format!("{cmd} -q")).unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).trim().is_empty(), "{:?}", String::from_utf8_lossy(&o.stdout));
    // The bar appears after 1 s of wall time; the terminal run is timed on its own, since
    // the machine's load can differ between the two runs.
    if wall < 1.5 {
        eprintln!("no_progress_bar_off_a_terminal_and_one_on_it: the terminal run took {wall:.2} s; bar check skipped");
        return;
    }
    assert!(screen.contains("% of the simulated time"), "a bar on the terminal: {screen:?}");
}

#[test]
fn csv_with_no_output_and_rate_as_a_short_form() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(dir.path(), &["run", s(&scenario("quick-release.json")), "--no-output", "--csv", "qr.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, ["qr.csv"], "only the CSV");
    // --rate HZ = --set output.rate=HZ, applied after every --set.
    let o = sedof(
        dir.path(),
        &[
            "run",
            s(&scenario("quick-release.json")),
            "--no-output",
            "--json",
            "--set",
            "output.rate=50",
            "--rate",
            "1000",
        ],
    );
    assert_eq!(json(&o)["samples"], 351, "0.35 s at 1 kHz");
    let o = sedof(dir.path(), &["run", s(&scenario("quick-release.json")), "--no-output", "--rate", "fast"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--rate = fast: must be a positive number"), "{}", stderr(&o));
    // -o and --no-output still conflict (exit 2 from the flag parser).
    let o = sedof(dir.path(), &["run", s(&scenario("quick-release.json")), "--no-output", "-o", "x.mcap"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn csv_headers_carry_units_and_numbers_are_shortest() {
    let dir = tempfile::tempdir().unwrap();
    let o =
        sedof(dir.path(), &["run", s(&scenario("length-steps.json")), "--no-output", "--csv", "-", "--rate", "100"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t [s],q [1],u [1],l_m [m],"), "{header}");
    for cell in header.split(',') {
        let (name, unit) = cell.split_once(" [").unwrap_or_else(|| panic!("{cell} has no unit"));
        assert!(!name.is_empty() && unit.ends_with(']'), "{cell}");
        assert_eq!(sedof_core::problem::quantity::unit(name), Some(unit.trim_end_matches(']')), "{cell}");
    }
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(first[0], "0", "t = 0 is written 0");
    for l in text.lines().skip(1) {
        for c in l.split(',').filter(|c| !c.is_empty()) {
            let x: f64 = c.parse().unwrap_or_else(|_| panic!("{c} is a number"));
            assert!(!c.ends_with(".0") && !c.contains("e0") && !c.contains('+'), "{c} is not the shortest text");
            assert_eq!(sedof_output::shortest(x), c, "{c}");
        }
    }
}

#[test]
fn fit_param_suggests_the_path_meant() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("33_isometric_synthetic100.dat");
    std::fs::write(&data, "time\tforce\n0\t0\n0.1\t10\n0.2\t20\n").unwrap();
    let scen = scenario("guenther2007/isometric-100.json");
    for (param, meant) in [("muscle.d_pde_mx", "muscle.d_pde_max"), ("musle.f_ae_max", "muscle.f_ae_max")] {
        let o = sedof(dir.path(), &["fit", s(&scen), s(&data), "--param", param]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains(&format!("--param {param}")) && err.contains(&format!("did you mean {meant:?}?")),
            "{err}"
        );
    }
    let o = sedof(dir.path(), &["fit", s(&scen), s(&data), "--param", "nothing.like.it"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!stderr(&o).contains("did you mean"), "{}", stderr(&o));
}

//! Output targets (issue "Safe at the edges", part 1): FIFOs, devices and `/dev/stdout`
//! style links are written straight through and never replaced; `-` is standard
//! output; missing folders are created in every subcommand; errors name the path as
//! given; a run killed with SIGKILL leaves nothing behind that lives on.

use crate::common::*;
use std::ffi::CString;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::{Command, Stdio};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn cpath(p: &Path) -> CString {
    CString::new(p.as_os_str().as_bytes()).unwrap()
}

/// The CSV rows of quick-release at its 10 kHz rate: 0.35 s gives 3501 samples.
const QR_ROWS: usize = 3501;

#[test]
fn a_fifo_is_written_through_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.csv");
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(cpath(&fifo).as_ptr(), 0o600) }, 0, "mkfifo");
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let o = sedof(dir.path(), &["run", s(&scenario("quick-release.json")), "--no-output", "--csv", s(&fifo)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = reader.join().unwrap();
    assert!(text.starts_with("t [s],q [1],"), "{}", &text[..80.min(text.len())]);
    assert_eq!(text.lines().count(), QR_ROWS + 1);
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "still a FIFO");
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, ["pipe.csv"], "no temporary file and no MCAP (--no-output)");
}

#[test]
fn a_character_device_is_written_through_not_replaced() {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("a_character_device_is_written_through_not_replaced: not root, skipped");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let null = dir.path().join("null");
    // The device numbers of /dev/null (1, 3): writes are discarded.
    // SAFETY: a valid NUL-terminated path.
    let made = unsafe { libc::mknod(cpath(&null).as_ptr(), libc::S_IFCHR | 0o666, libc::makedev(1, 3)) };
    if made != 0 {
        eprintln!("a_character_device_is_written_through_not_replaced: mknod refused here, skipped");
        return;
    }
    // A link like /dev/stdout (-> /proc/self/fd/1), made here so that a regression
    // could only damage this folder.
    let out = dir.path().join("stdout");
    std::os::unix::fs::symlink("/proc/self/fd/1", &out).unwrap();
    let o = sedof(dir.path(), &["run", s(&scenario("quick-release.json")), "-o", s(&null), "--csv", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::metadata(&null).unwrap().file_type().is_char_device(), "the device is still a device");
    assert!(std::fs::symlink_metadata(&out).unwrap().file_type().is_symlink(), "the link is still a link");
    let text = stdout(&o);
    assert!(text.starts_with("t [s],") && text.lines().count() == QR_ROWS + 1, "the CSV went to stdout");
    let mut names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    names.sort();
    assert_eq!(names, ["null", "stdout"]);
}

#[test]
fn dash_is_standard_output_and_two_outputs_there_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let qr = scenario("quick-release.json");
    let o = sedof(dir.path(), &["run", s(&qr), "--no-output", "--csv", "-"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.starts_with("t [s],q [1],"));
    assert_eq!(text.lines().count(), QR_ROWS + 1);
    assert!(stderr(&o).contains("wrote CSV to standard output (3501 samples, completed,"), "{}", stderr(&o));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no file named -");

    // -o - on a pipe: the MCAP bytes on stdout.
    let o = sedof(dir.path(), &["run", s(&qr), "-o", "-"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stdout.starts_with(b"\x89MCAP0\r\n") && o.stdout.ends_with(b"\x89MCAP0\r\n"), "an MCAP file");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);

    for (args, names) in [
        (&["--csv", "-", "-o", "-"][..], ["-o -", "--csv -"]),
        (&["--csv", "-", "--json"][..], ["--csv -", "--json"]),
        (&["-o", "-", "--json"][..], ["-o -", "--json"]),
        (&["--csv", "/dev/stdout", "--json"][..], ["--csv /dev/stdout", "--json"]),
    ] {
        let o = sedof(dir.path(), &[&["run", s(&qr)][..], args].concat());
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = stderr(&o);
        assert!(names.iter().all(|n| err.contains(n)) && err.contains("standard output"), "{args:?}: {err}");
        assert!(o.stdout.is_empty());
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn mcap_on_a_terminal_is_refused() {
    // `script` gives the command a terminal as stdout; skipped where it is missing.
    let dir = tempfile::tempdir().unwrap();
    let cmd = format!("'{}' run '{}' -o -", env!("CARGO_BIN_EXE_sedof"), s(&scenario("quick-release.json")));
    let Some(o) = on_terminal(dir.path(), &cmd) else {
        eprintln!("mcap_on_a_terminal_is_refused: no `script` here, skipped");
        return;
    };
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(2), "{text}");
    assert!(text.contains("-o -: standard output is a terminal"), "{text}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn missing_folders_are_created_by_every_subcommand_that_writes() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(
        dir.path(),
        &["run", s(&scenario("quick-release.json")), "-o", "a/b/c/qr.mcap", "--csv", "d/e/qr.csv", "-q"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path().join("a/b/c/qr.mcap").is_file() && dir.path().join("d/e/qr.csv").is_file());
    let o = sedof(dir.path(), &["analytic", "--csv", "f/g/curves.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path().join("f/g/curves.csv").is_file());
    let o = sedof(dir.path(), &["paper", "fig4", "-o", "h/i"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path().join("h/i/fig4.csv").is_file());
    let o = sedof(dir.path(), &["hill", s(&scenario("isotonic-clamp.json")), "--points", "4", "-o", "j/k", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path().join("j/k/hill.csv").is_file());
    // compare and fit need a record: a synthetic isometric one is enough here.
    let data = dir.path().join("33_isometric_synthetic100.dat");
    let mut rec = String::from("time\tforce\n");
    for i in 0..50 {
        rec.push_str(&format!("{}\t{}\n", i as f64 * 0.01, 30.0 * (1.0 - (-(i as f64) * 0.1).exp())));
    }
    std::fs::write(&data, rec).unwrap();
    let scen = scenario("guenther2007/isometric-100.json");
    let o = sedof(dir.path(), &["compare", s(&scen), s(&data), "-o", "l/m"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path().join("l/m/compare.csv").is_file());
    let o = sedof(
        dir.path(),
        &["fit", s(&scen), s(&data), "--param", "muscle.f_ae_max", "--max-iterations", "2", "-o", "n/o", "-q"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path().join("n/o/fit.json").is_file());
}

#[test]
fn an_unwritable_folder_is_named_as_the_user_gave_it() {
    let dir = tempfile::tempdir().unwrap();
    let qr = scenario("quick-release.json");
    // A file in the way of the folder: refused for root too.
    std::fs::write(dir.path().join("plain"), "x").unwrap();
    let o = sedof(dir.path(), &["run", s(&qr), "-o", "plain/sub/run.mcap"]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("-o plain/sub/run.mcap: cannot create the folder plain/sub"), "{err}");
    assert!(!err.contains(".sedof-"), "{err}");
    // Permission bits (they do not stop root, whose run then succeeds).
    let ro = dir.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::os::unix::fs::PermissionsExt::from_mode(0o555)).unwrap();
    let o = sedof(dir.path(), &["run", s(&qr), "--no-output", "--csv", "ro/deep/er/out.csv"]);
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        assert_eq!(o.status.code(), Some(1));
        let err = stderr(&o);
        assert!(err.contains("--csv ro/deep/er/out.csv: ") && err.contains("Permission denied"), "{err}");
    } else {
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    // The same for a folder output of another subcommand.
    let o = sedof(dir.path(), &["paper", "fig4", "-o", "plain/figs"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("plain/figs"), "{}", stderr(&o));
}

#[test]
fn sigkill_leaves_nothing_and_the_next_run_removes_stale_temporaries() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_sedof"))
        .current_dir(dir.path())
        .args(["run", s(&scenario("isometric-tetanus.json")), "-o", "long.mcap", "--csv", "long.csv"])
        .args(["--set", "duration=1000"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id();
    let started = std::time::Instant::now();
    while !open_outputs(pid, dir.path()).iter().any(|&len| len > 100_000) {
        assert!(started.elapsed().as_secs() < 60, "the run wrote nothing in 60 s");
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "an unnamed temporary vanishes with its process");

    // Where O_TMPFILE is not offered, the fallback's named temporary of a dead process
    // (this one's PID is free now) is removed by the next write into the folder; one of
    // a live process (ours) is kept.
    let stale = dir.path().join(format!(".sedof-{pid}-0.long.mcap"));
    std::fs::write(&stale, vec![0u8; 4096]).unwrap();
    let live = dir.path().join(format!(".sedof-{}-0.other.csv", std::process::id()));
    std::fs::write(&live, b"").unwrap();
    let o = sedof(dir.path(), &["run", s(&scenario("quick-release.json")), "-o", "next.mcap", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stale.exists(), "the stale temporary was removed");
    assert!(live.exists(), "a live process's temporary is kept");
}

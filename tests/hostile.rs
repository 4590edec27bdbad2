//! Hostile inputs at every door of the command line (issue 32; docs/reliability.md):
//! standard output that fails or closes, damaged MCAP files, FIFOs, endless and huge
//! inputs under an address-space limit (so an unbounded reader fails the test instead of
//! the machine), strict scenario files, and messages that stay short.

use crate::common::{root, sedof, stderr};
use std::fs::{self, File};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sedof"))
}

/// Runs sedof with its address space limited to `mb` MiB (a reader that grows without
/// bound gets an allocation failure, which the test sees as a crash).
fn limited(dir: &Path, mb: u64, args: &[&str]) -> Output {
    let mut c = bin();
    c.current_dir(dir).args(args);
    // SAFETY: setrlimit is async-signal-safe; called in the child between fork and exec.
    unsafe {
        c.pre_exec(move || {
            let lim = libc::rlimit { rlim_cur: mb << 20, rlim_max: mb << 20 };
            if libc::setrlimit(libc::RLIMIT_AS, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    c.output().expect("sedof runs")
}

/// A failure that is not a crash: exit `code`, a one-line-per-problem message, no panic.
fn refused(o: &Output, code: i32) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(code), "status {:?}; stderr: {e}", o.status);
    assert!(!e.contains("panicked") && !e.contains("memory allocation"), "{e}");
    e
}

fn quick_release_mcap(dir: &Path, extra: &[&str]) -> PathBuf {
    let p = dir.join("qr.mcap");
    let mut args = vec!["run", "quick-release", "-q", "-o", p.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = sedof(dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    p
}

#[test]
fn a_full_stdout_is_one_line_and_exit_1_for_every_subcommand() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = quick_release_mcap(dir.path(), &[]);
    let m = mcap.to_str().unwrap();
    let cases: &[&[&str]] = &[
        &["schema"],
        &["scenarios"],
        &["scenarios", "--json"],
        &["run", "quick-release", "-q", "--no-output", "--json"],
        &["inspect", m],
        &["inspect", m, "--json"],
        &["plot", m, "--y", "f_m", "-o", "-"],
        &["analytic", "--json"],
        &["analytic"],
        &["--help"],
        &["run", "--help"],
    ];
    for args in cases {
        let full = File::options().write(true).open("/dev/full").unwrap();
        let o = bin().current_dir(dir.path()).args(*args).stdout(Stdio::from(full)).output().unwrap();
        let e = refused(&o, 1);
        assert!(
            e.lines().any(|l| l == "sedof: cannot write to standard output: No space left on device"),
            "{args:?}: {e}"
        );
    }
}

#[test]
fn run_json_on_a_full_stdout_says_which_files_are_complete() {
    let dir = tempfile::tempdir().unwrap();
    let full = File::options().write(true).open("/dev/full").unwrap();
    let o = bin()
        .current_dir(dir.path())
        .args(["run", "quick-release", "-q", "-o", "qr.mcap", "--json"])
        .stdout(Stdio::from(full))
        .output()
        .unwrap();
    let e = refused(&o, 1);
    assert!(e.contains("cannot write to standard output: No space left on device (qr.mcap is complete)"), "{e}");
    let check = sedof(dir.path(), &["inspect", "qr.mcap"]);
    assert!(check.status.success(), "{}", stderr(&check));
}

#[test]
fn a_reader_that_closes_the_pipe_ends_sedof_quietly() {
    for args in [&["schema"][..], &["scenarios"], &["analytic", "--json"]] {
        let mut child = bin().args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("sedof starts");
        drop(child.stdout.take()); // the reader goes away before sedof writes
        let o = child.wait_with_output().unwrap();
        let e = stderr(&o);
        assert!(e.is_empty(), "{args:?}: {e}");
        // Ended by SIGPIPE as filters are, or exit 141 where SIGPIPE is ignored.
        assert!(o.status.signal() == Some(libc::SIGPIPE) || o.status.code() == Some(141), "{:?}", o.status);
    }
}

/// Offsets of the top-level records of an MCAP file: (opcode, offset, body length).
fn records(bytes: &[u8]) -> Vec<(u8, usize, usize)> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let op = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        out.push((op, at, len));
        if op == 0x02 {
            break;
        }
        at += 9 + len;
    }
    out
}

/// The first chunk record: (offset of the record, offset of its compressed records).
fn first_chunk(bytes: &[u8]) -> (usize, usize) {
    let (_, at, _) = *records(bytes).iter().find(|r| r.0 == 0x06).expect("a chunk");
    let body = at + 9;
    let comp_len = u32::from_le_bytes(bytes[body + 28..body + 32].try_into().unwrap()) as usize;
    (at, body + 32 + comp_len + 8)
}

fn inspect_damaged(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    fs::write(&p, bytes).unwrap();
    let o = limited(dir, 2048, &["inspect", p.to_str().unwrap()]);
    let e = refused(&o, 2);
    assert!(o.stdout.is_empty(), "no summary is printed for a damaged file");
    e
}

#[test]
fn inspect_exits_2_for_damaged_chunks_and_says_which_chunk_at_which_byte() {
    let dir = tempfile::tempdir().unwrap();
    let good = fs::read(quick_release_mcap(dir.path(), &[])).unwrap();
    let (chunk, data) = first_chunk(&good);

    let mut flipped = good.clone();
    flipped[data + 200] ^= 0x40;
    let e = inspect_damaged(dir.path(), "flipped.mcap", &flipped);
    assert!(e.contains(&format!("chunk 0 (byte {chunk})")), "{e}");

    let mut long = good.clone();
    long[chunk + 1..chunk + 9].copy_from_slice(&(1u64 << 63).to_le_bytes());
    let e = inspect_damaged(dir.path(), "long.mcap", &long);
    assert!(e.contains(&format!("the record at byte {chunk} (opcode 0x06) declares 9223372036854775808 bytes")), "{e}");

    let mut huge = good.clone();
    huge[chunk + 9 + 16..chunk + 9 + 24].copy_from_slice(&(1u64 << 62).to_le_bytes());
    let e = inspect_damaged(dir.path(), "huge.mcap", &huge);
    assert!(e.contains("chunk 0") && e.contains("4611686018427387904"), "{e}");
}

#[test]
fn inspect_checks_inner_record_lengths_of_an_uncompressed_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let good = fs::read(quick_release_mcap(dir.path(), &["--compression", "none"])).unwrap();
    let (chunk, data) = first_chunk(&good);
    // The first inner record's length, made longer than the chunk.
    let mut bad = good.clone();
    bad[data + 1..data + 9].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let e = inspect_damaged(dir.path(), "inner.mcap", &bad);
    assert!(e.contains(&format!("chunk 0 (byte {chunk})")), "{e}");
}

#[test]
fn a_zstd_bomb_stops_at_the_declared_size() {
    // A chunk whose 64 MiB of zeros compress to a few KiB but that declares 100 bytes.
    let dir = tempfile::tempdir().unwrap();
    let good = fs::read(quick_release_mcap(dir.path(), &[])).unwrap();
    let (chunk, _) = first_chunk(&good);
    let bomb = zstd::bulk::compress(&vec![0u8; 64 << 20], 19).unwrap();
    let mut body = Vec::new();
    body.extend_from_slice(&0u64.to_le_bytes());
    body.extend_from_slice(&0u64.to_le_bytes());
    body.extend_from_slice(&100u64.to_le_bytes());
    body.extend_from_slice(&0u32.to_le_bytes());
    body.extend_from_slice(&4u32.to_le_bytes());
    body.extend_from_slice(b"zstd");
    body.extend_from_slice(&(bomb.len() as u64).to_le_bytes());
    body.extend_from_slice(&bomb);
    let mut file = good[..chunk].to_vec();
    file.push(0x06);
    file.extend_from_slice(&(body.len() as u64).to_le_bytes());
    file.extend_from_slice(&body);
    file.extend_from_slice(&good[chunk..]);
    let e = inspect_damaged(dir.path(), "bomb.mcap", &file);
    assert!(e.contains("decompress to more than the 100 bytes it declares"), "{e}");
}

#[test]
fn fifos_and_process_substitutions_are_read_once() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = quick_release_mcap(dir.path(), &[]);
    let fifo = dir.path().join("run.fifo");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a plain mkfifo on a path we own.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    for args in
        [vec!["plot", fifo.to_str().unwrap(), "--y", "f_m", "-o", "fifo.svg"], vec!["inspect", fifo.to_str().unwrap()]]
    {
        let writer = {
            let (m, f) = (mcap.clone(), fifo.clone());
            std::thread::spawn(move || {
                let _ = fs::write(&f, fs::read(m).unwrap());
            })
        };
        let o = bin().current_dir(dir.path()).args(&args).output().unwrap();
        writer.join().unwrap();
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
    assert!(fs::read_to_string(dir.path().join("fifo.svg")).unwrap().contains("<svg"));
}

#[test]
fn endless_inputs_end_in_an_error_naming_the_limit_within_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = root().join("scenarios/guenther2007/quickrelease-200.json");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["plot", "/dev/zero", "--y", "f_m"], "not a sedof output file"),
        (vec!["run", "/dev/zero"], "over the scenario file size limit of 16777216 bytes (set SEDOF_MAX_SCENARIO_BYTES"),
        (vec!["compare", "quick-release", "/dev/zero", "-o", "cmp"], "over the line length limit of 1048576 bytes"),
        (
            vec!["fit", data.to_str().unwrap(), "/dev/zero", "--param", "muscle.f_ae_max"],
            "over the line length limit of 1048576 bytes",
        ),
    ];
    for (args, want) in cases {
        let o = limited(d, 512, &args);
        let e = refused(&o, 2);
        assert!(e.contains(want), "{args:?}: {e}");
        assert!(e.len() < 1000, "{args:?}: a short message, got {} bytes", e.len());
    }
}

#[test]
fn a_csv_over_the_line_or_column_limit_is_refused_and_unknown_columns_stay_short() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let wide = |n: usize| {
        let mut s = String::from("t [s]");
        for i in 0..n {
            s.push_str(&format!(",c{i} [1]"));
        }
        s.push('\n');
        s
    };
    fs::write(d.join("long.csv"), wide(200_000)).unwrap();
    let e = refused(&limited(d, 512, &["plot", "long.csv", "--y", "c1"]), 2);
    assert!(e.contains("long.csv: line 1: over the line length limit of 1048576 bytes"), "{e}");

    fs::write(d.join("many.csv"), wide(70_000)).unwrap();
    let e = refused(&limited(d, 512, &["plot", "many.csv", "--y", "c1"]), 2);
    assert!(e.contains("line 1 has 70001 columns: over the column count limit of 65536 columns"), "{e}");

    fs::write(d.join("wide.csv"), format!("{}\n0{}\n", wide(60_000).trim_end(), ",1".repeat(60_000))).unwrap();
    let e = refused(&limited(d, 512, &["plot", "wide.csv", "--y", "nope"]), 2);
    assert!(e.contains("(and 59989 more)"), "{e}");
    assert!(e.len() < 1000, "{} bytes", e.len());
}

fn scenario_with(edit: impl Fn(&str) -> String) -> String {
    edit(&fs::read_to_string(root().join("scenarios/quick-release.json")).unwrap())
}

#[test]
fn duplicate_keys_are_refused_with_the_path_and_both_positions() {
    let dir = tempfile::tempdir().unwrap();
    let text = scenario_with(|s| s.replacen("{", "{\n  \"duration\": 0.2,", 1));
    fs::write(dir.path().join("dup.json"), &text).unwrap();
    let e = refused(&sedof(dir.path(), &["run", "dup.json", "--no-output"]), 2);
    let first_line = text.lines().position(|l| l.contains("\"duration\": 0.2")).unwrap() + 1;
    let second = text.lines().skip(first_line).position(|l| l.contains("\"duration\"")).unwrap() + first_line + 1;
    assert!(
        e.contains(&format!(
            "duplicate key at line {second}, column 3: duration: is given twice, first at line {first_line}, column 3"
        )),
        "{e}"
    );
}

#[test]
fn scenario_names_are_checked_for_length_and_said_to_be_ascii() {
    let dir = tempfile::tempdir().unwrap();
    let long = "n".repeat(300);
    let o = sedof(dir.path(), &["run", "quick-release", "--set", &format!("name=\"{long}\"")]);
    let e = refused(&o, 2);
    assert!(e.contains("is 300 characters long; at most 128 are allowed"), "{e}");
    assert!(!dir.path().join(format!("{long}.mcap")).exists());
    let e = refused(&sedof(dir.path(), &["run", "quick-release", "--set", "name=\"müskel\""]), 2);
    assert!(e.contains("of ASCII letters and digits, '-', '_' or '.'"), "{e}");
}

#[test]
fn big_numbers_in_messages_are_written_shortest() {
    let dir = tempfile::tempdir().unwrap();
    for (set, want) in
        [("muscle.f_ae_max=1e308", "the AE pulls 1e308 N"), ("output.rate=1e300", "output.rate = 1e300:")]
    {
        let e = refused(&sedof(dir.path(), &["run", "quick-release", "--no-output", "--set", set]), 2);
        assert!(e.contains(want), "{set}: {e}");
        assert!(!e.contains("0000000000000000000000"), "{set}: a number written out in full: {e}");
    }
}

#[test]
fn a_failed_write_keeps_an_existing_target_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("qr.mcap");
    fs::write(&target, b"the earlier file").unwrap();
    let mut c = bin();
    c.current_dir(dir.path()).args(["run", "quick-release", "-q", "-o", "qr.mcap"]);
    // A file-size limit of 64 KiB stands in for a full disk (SIGXFSZ ignored: the write fails).
    // SAFETY: setrlimit and signal are async-signal-safe; in the child before exec.
    unsafe {
        c.pre_exec(|| {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let lim = libc::rlimit { rlim_cur: 64 << 10, rlim_max: 64 << 10 };
            libc::setrlimit(libc::RLIMIT_FSIZE, &lim);
            Ok(())
        });
    }
    let o = c.output().unwrap();
    let e = refused(&o, 1);
    assert!(e.contains("no output was written; the existing qr.mcap is unchanged"), "{e}");
    assert_eq!(fs::read(&target).unwrap(), b"the earlier file");
}

//! Standard output for every subcommand. Writes go through [`write_args`] (the `say!` and
//! `say_raw!` macros); the first failed write is kept and later writes are skipped, and
//! [`finish`] (called by `main` after the subcommand) flushes and turns that failure into
//! the process's outcome: a one-line error and exit 1 (`sedof: cannot write to standard
//! output: No space left on device`), or a quiet end when the reader closed the pipe
//! (`sedof schema | head -1`). So no subcommand panics on a failed write or exits 0
//! after losing its output.

use std::fmt;
use std::io::{self, Write};
use std::sync::Mutex;

/// The first failed write to standard output, if any.
static FAILED: Mutex<Option<io::Error>> = Mutex::new(None);
/// Output files that were complete when standard output failed (named in the message).
static COMPLETE: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Writes to standard output, unless an earlier write failed (then nothing is written).
pub fn write_args(args: fmt::Arguments<'_>) {
    let mut failed = FAILED.lock().unwrap_or_else(|p| p.into_inner());
    if failed.is_some() {
        return;
    }
    if let Err(e) = io::stdout().lock().write_fmt(args) {
        *failed = Some(e);
    }
}

/// Notes output files that are complete before the subcommand prints to standard output
/// (`run --json` after its MCAP): a failed print then says they are safe.
pub fn files_complete(files: Vec<String>) {
    *COMPLETE.lock().unwrap_or_else(|p| p.into_inner()) = files;
}

/// `println!` through [`write_args`].
macro_rules! say {
    ($($a:tt)*) => {
        $crate::cli::stdout::write_args(format_args!("{}\n", format_args!($($a)*)))
    };
}
/// `print!` through [`write_args`].
macro_rules! say_raw {
    ($($a:tt)*) => {
        $crate::cli::stdout::write_args(format_args!($($a)*))
    };
}
pub(crate) use {say, say_raw};

/// How standard output ended.
#[derive(Debug)]
pub enum Outcome {
    /// Every write and the final flush succeeded.
    Written,
    /// The reader closed the pipe: end quietly.
    Closed,
    /// A write failed: this message (one line) and exit 1.
    Failed(String),
}

/// An operating-system error without its `(os error N)` suffix.
pub(crate) fn plain(e: &io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

/// Flushes standard output and says how it ended.
pub fn finish() -> Outcome {
    let mut failed = FAILED.lock().unwrap_or_else(|p| p.into_inner());
    if failed.is_none() {
        if let Err(e) = io::stdout().lock().flush() {
            *failed = Some(e);
        }
    }
    match failed.take() {
        None => Outcome::Written,
        Some(e) if e.kind() == io::ErrorKind::BrokenPipe => Outcome::Closed,
        Some(e) => {
            let complete = COMPLETE.lock().unwrap_or_else(|p| p.into_inner());
            let mut msg = format!("cannot write to standard output: {}", plain(&e));
            match complete.as_slice() {
                [] => {}
                [one] => msg.push_str(&format!(" ({one} is complete)")),
                many => msg.push_str(&format!(" ({} are complete)", many.join(" and "))),
            }
            Outcome::Failed(msg)
        }
    }
}

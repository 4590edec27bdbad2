//! The readers' own limits: how large a file, a line, a record or a header may be before a
//! reader refuses it with an error that names the limit, instead of growing until the
//! address space runs out (docs/reliability.md, "Limits of the readers").
//!
//! Each limit has a default and an environment variable that raises (or lowers) it for
//! one process, e.g. `SEDOF_MAX_LINE_BYTES=4194304 sedof plot wide.csv`.
//!
//! [`read_bounded`] reads a whole file (a scenario) up to a limit, opening it once, so a
//! FIFO or `<(...)` works and `/dev/zero` ends in an error; [`LineReader`] reads lines of
//! at most [`LINE_BYTES`] with a buffer that never grows past it.

use std::fmt;
use std::fs::File;
use std::io::{self, BufRead, BufReader, Read};
use std::path::Path;

/// One limit of the readers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limit {
    /// What is limited, for messages ("scenario file size").
    pub what: &'static str,
    /// Unit of the limit ("bytes", "columns").
    pub unit: &'static str,
    /// Environment variable that sets it.
    pub env: &'static str,
    /// Value without the variable.
    pub default: u64,
}

/// A scenario file: at most 16 MiB (the shipped ones are below 4 KiB).
pub const SCENARIO_BYTES: Limit =
    Limit { what: "scenario file size", unit: "bytes", env: "SEDOF_MAX_SCENARIO_BYTES", default: 16 << 20 };
/// One line of a CSV file or a measured record: at most 1 MiB.
pub const LINE_BYTES: Limit =
    Limit { what: "line length", unit: "bytes", env: "SEDOF_MAX_LINE_BYTES", default: 1 << 20 };
/// Columns of a CSV file: at most 65 536 (a run with sensitivities for 100 paths has about 3 700).
pub const COLUMNS: Limit = Limit { what: "column count", unit: "columns", env: "SEDOF_MAX_COLUMNS", default: 1 << 16 };
/// One MCAP record, and a chunk's decompressed records: at most 1 GiB (sedof writes
/// chunks of a few MiB).
pub const RECORD_BYTES: Limit =
    Limit { what: "MCAP record size", unit: "bytes", env: "SEDOF_MAX_RECORD_BYTES", default: 1 << 30 };

impl Limit {
    /// The limit in force: the environment variable's value if it is set, else the default.
    ///
    /// # Errors
    /// The variable is set but is not a whole number > 0.
    pub fn get(&self) -> io::Result<u64> {
        match std::env::var(self.env) {
            Err(_) => Ok(self.default),
            Ok(text) => match text.trim().parse::<u64>() {
                Ok(n) if n > 0 => Ok(n),
                _ => Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!("{} = {text:?}: must be a whole number > 0 ({} in {})", self.env, self.what, self.unit),
                )),
            },
        }
    }

    /// The error of an input over the limit: names the limit, its value and how to raise it.
    pub fn exceeded(&self, limit: u64, context: impl fmt::Display) -> io::Error {
        io::Error::new(io::ErrorKind::InvalidData, self.message(limit, context))
    }

    /// The text of [`Limit::exceeded`].
    pub fn message(&self, limit: u64, context: impl fmt::Display) -> String {
        format!("{context}: over the {} limit of {limit} {} (set {} to raise it)", self.what, self.unit, self.env)
    }
}

/// Reads a whole file of at most `limit`'s bytes, opening it once (FIFOs and process
/// substitutions work; `/dev/zero` ends in an error after `limit` bytes).
///
/// # Errors
/// The file cannot be opened or read, or it holds more than the limit (an
/// [`io::ErrorKind::InvalidData`] error naming the limit).
pub fn read_bounded(path: &Path, limit: &Limit) -> io::Result<Vec<u8>> {
    let max = limit.get()?;
    let file = File::open(path)?;
    let mut buf = Vec::new();
    file.take(max.saturating_add(1)).read_to_end(&mut buf)?;
    if buf.len() as u64 > max {
        return Err(limit.exceeded(max, path.display()));
    }
    Ok(buf)
}

/// Lines of a text file, each at most [`LINE_BYTES`] long (without its line ending), read
/// through one buffer that never grows past that limit.
pub struct LineReader<R> {
    inner: R,
    buf: Vec<u8>,
    max: u64,
    line: usize,
    name: String,
}

impl LineReader<BufReader<File>> {
    /// Opens `path` for reading by lines.
    ///
    /// # Errors
    /// The file cannot be opened, or [`LINE_BYTES`]'s variable is malformed.
    pub fn open(path: &Path) -> io::Result<Self> {
        Self::new(BufReader::new(File::open(path)?), path.display().to_string())
    }
}

impl<R: BufRead> LineReader<R> {
    /// Lines of `inner`; `name` (the file) goes into messages.
    ///
    /// # Errors
    /// [`LINE_BYTES`]'s variable is malformed.
    pub fn new(inner: R, name: String) -> io::Result<Self> {
        Ok(Self { inner, buf: Vec::new(), max: LINE_BYTES.get()?, line: 0, name })
    }

    /// The number of the line last returned (1 for the first).
    pub fn line_number(&self) -> usize {
        self.line
    }

    /// The next line without its `\n` (and `\r`), or `None` at the end.
    ///
    /// # Errors
    /// Reading fails, the line is longer than the limit (the message names the file, the
    /// line and the limit), or it is not UTF-8.
    pub fn next_line(&mut self) -> io::Result<Option<&str>> {
        self.buf.clear();
        let got = (&mut self.inner).take(self.max + 1).read_until(b'\n', &mut self.buf)?;
        if got == 0 {
            return Ok(None);
        }
        self.line += 1;
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
        } else if self.buf.len() as u64 > self.max {
            return Err(LINE_BYTES.exceeded(self.max, format_args!("{}: line {}", self.name, self.line)));
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        std::str::from_utf8(&self.buf).map(Some).map_err(|e| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}: line {}: not UTF-8 text (byte {})", self.name, self.line, e.valid_up_to() + 1),
            )
        })
    }
}

/// At most `shown` of `names`, then how many more: `a, b, c (and 9997 more)`. Keeps
/// messages short whatever a file holds.
pub fn list_some<S: AsRef<str>>(names: &[S], shown: usize) -> String {
    let mut s = names.iter().take(shown).map(AsRef::as_ref).collect::<Vec<_>>().join(", ");
    if names.len() > shown {
        s.push_str(&format!(" (and {} more)", names.len() - shown));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_longer_than_the_limit_are_refused_with_file_line_and_limit() {
        let text = format!("short\r\n{}\nlast", "x".repeat(50));
        let mut r = LineReader { inner: text.as_bytes(), buf: Vec::new(), max: 10, line: 0, name: "f.csv".into() };
        assert_eq!(r.next_line().unwrap(), Some("short"));
        let e = r.next_line().unwrap_err().to_string();
        assert_eq!(e, "f.csv: line 2: over the line length limit of 10 bytes (set SEDOF_MAX_LINE_BYTES to raise it)");
    }

    #[test]
    fn a_line_of_exactly_the_limit_and_a_last_line_without_newline_pass() {
        let text = "0123456789\nlast";
        let mut r = LineReader { inner: text.as_bytes(), buf: Vec::new(), max: 10, line: 0, name: "f".into() };
        assert_eq!(r.next_line().unwrap(), Some("0123456789"));
        assert_eq!(r.next_line().unwrap(), Some("last"));
        assert_eq!(r.next_line().unwrap(), None);
        assert_eq!(r.line_number(), 2);
    }

    #[test]
    fn read_bounded_refuses_more_than_the_limit() {
        let dir = std::env::temp_dir().join(format!("sedof-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("big.json");
        std::fs::write(&p, vec![b' '; 100]).unwrap();
        let small = Limit { default: 99, env: "SEDOF_TEST_UNSET_LIMIT", ..SCENARIO_BYTES };
        let e = read_bounded(&p, &small).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("over the scenario file size limit of 99 bytes"), "{e}");
        let exact = Limit { default: 100, ..small };
        assert_eq!(read_bounded(&p, &exact).unwrap().len(), 100);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn list_some_says_how_many_more() {
        let names: Vec<String> = (0..10).map(|i| format!("c{i}")).collect();
        assert_eq!(list_some(&names, 3), "c0, c1, c2 (and 7 more)");
        assert_eq!(list_some(&names[..2], 3), "c0, c1");
    }
}

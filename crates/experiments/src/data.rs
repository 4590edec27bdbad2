//! Reading the digitised piglet-muscle records (Günther, Schmitt & Wank 2007).
//!
//! Each file is plain text: one header line naming two tab-separated columns, then one
//! `x<TAB>y` pair per line, SI units. The header decides what the record is:
//!
//! | header       | [`Kind`]                  | x                         | y          |
//! |--------------|---------------------------|---------------------------|------------|
//! | `time force` | [`Kind::Isometric`]       | t in s                    | F_M in N   |
//! | `time vel`   | [`Kind::Concentric`]      | t in s after release      | v in m/s   |
//! | `vel force`  | [`Kind::QuickRelease`]    | v in m/s                  | F_M in N   |
//!
//! Velocities in these files are *shortening* velocities (positive when the muscle gets
//! shorter), i.e. `v = -dl_M/dt` in the simulator's convention. The number at the end of
//! the file name is the record's label: a length in per cent of a reference length for
//! isometric records, the load mass in grams otherwise.

use sedof_core::limits::LineReader;
use std::fmt;
use std::path::{Path, PathBuf};

/// What a record measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Isometric force rise and plateau: `F_M(t)`.
    Isometric,
    /// Shortening velocity after the release against a load: `v(t)`.
    Concentric,
    /// Phase-plane trajectory after a quick release against a mass: `F_M(v)`.
    QuickRelease,
}

impl Kind {
    /// Short name, as used in scenario file names (`quickrelease-200.json`).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Isometric => "isometric",
            Kind::Concentric => "concentric",
            Kind::QuickRelease => "quickrelease",
        }
    }

    /// The two column names of the header.
    pub fn columns(self) -> (&'static str, &'static str) {
        match self {
            Kind::Isometric => ("time", "force"),
            Kind::Concentric => ("time", "vel"),
            Kind::QuickRelease => ("vel", "force"),
        }
    }

    /// Axis labels `(x, y)` with units.
    pub fn axis_labels(self) -> (&'static str, &'static str) {
        match self {
            Kind::Isometric => ("t (s)", "F_M (N)"),
            Kind::Concentric => ("t after release (s)", "shortening velocity -dl_M/dt (m/s)"),
            Kind::QuickRelease => ("shortening velocity -dl_M/dt (m/s)", "F_M (N)"),
        }
    }

    /// Unit of the compared quantity (the error unit).
    pub fn error_unit(self) -> &'static str {
        match self {
            Kind::Concentric => "m/s",
            Kind::Isometric | Kind::QuickRelease => "N",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One measured record.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Where it was read from.
    pub path: PathBuf,
    /// What it measures.
    pub kind: Kind,
    /// The number at the end of the file stem (`…guenther200.dat` → 200), if any.
    pub label: Option<u32>,
    /// `(x, y)` in file order, SI units (see the module table).
    pub points: Vec<(f64, f64)>,
}

/// Why a record could not be read. Every variant names the file; line numbers are 1-based.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// The file is over a limit of the readers, or not text (the message names the file,
    /// the line and the limit).
    #[error("{0}")]
    Limit(String),
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The header is not one of the known column pairs.
    #[error("{}: line 1: header {header:?} must be two tab-separated column names, one of \"time force\" (isometric), \"time vel\" (concentric) or \"vel force\" (quick release)", path.display())]
    Header {
        /// File.
        path: PathBuf,
        /// The header line as found.
        header: String,
    },
    /// A data line is malformed.
    #[error("{}: line {line}: {found:?}: {rule}", path.display())]
    Line {
        /// File.
        path: PathBuf,
        /// Line number.
        line: usize,
        /// The line as found.
        found: String,
        /// The rule it breaks.
        rule: String,
    },
    /// Fewer than two data lines.
    #[error("{}: {count} data line(s): a record needs at least 2", path.display())]
    TooShort {
        /// File.
        path: PathBuf,
        /// Data lines found.
        count: usize,
    },
}

impl Dataset {
    /// Reads a record from a file.
    pub fn load(path: &Path) -> Result<Self, DataError> {
        // Read by lines of at most `limits::LINE_BYTES`, so an endless or binary input
        // (`/dev/zero`) ends in an error naming the limit instead of filling the memory.
        let io = |source: std::io::Error| match source.kind() {
            std::io::ErrorKind::InvalidData => DataError::Limit(source.to_string()),
            _ => DataError::Io { path: path.to_path_buf(), source },
        };
        let mut lines = LineReader::open(path).map_err(io)?;
        let mut text = String::new();
        while let Some(line) = lines.next_line().map_err(io)? {
            text.push_str(line);
            text.push('\n');
        }
        Self::parse(path, &text)
    }

    /// Parses a record; `path` is used for the label and in messages.
    ///
    /// ```
    /// use sedof_experiments::data::{Dataset, Kind};
    /// let d = Dataset::parse("x/34_quickrelease_piglet_guenther200.dat".as_ref(), "vel\tforce\n0\t27\n0.1\t20\n").unwrap();
    /// assert_eq!((d.kind, d.label, d.points.len()), (Kind::QuickRelease, Some(200), 2));
    /// ```
    pub fn parse(path: &Path, text: &str) -> Result<Self, DataError> {
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("");
        let names: Vec<&str> = header.split_whitespace().collect();
        let kind = [Kind::Isometric, Kind::Concentric, Kind::QuickRelease]
            .into_iter()
            .find(|k| {
                let (a, b) = k.columns();
                names.len() == 2 && names[0].eq_ignore_ascii_case(a) && names[1].eq_ignore_ascii_case(b)
            })
            .ok_or_else(|| DataError::Header { path: path.to_path_buf(), header: cut(header) })?;
        let mut points = Vec::new();
        for (i, line) in lines.enumerate() {
            let n = i + 2;
            if line.trim().is_empty() {
                continue;
            }
            let bad = |rule: String| DataError::Line { path: path.to_path_buf(), line: n, found: cut(line), rule };
            let cols: Vec<&str> = line.split_whitespace().collect();
            if cols.len() != 2 {
                return Err(bad(format!("must hold 2 numbers separated by a tab, found {} field(s)", cols.len())));
            }
            let mut xy = [0.0; 2];
            for (slot, c) in xy.iter_mut().zip(&cols) {
                *slot = c.parse::<f64>().map_err(|_| bad(format!("{c:?} is not a number")))?;
                if !slot.is_finite() {
                    return Err(bad(format!("{c:?} must be finite")));
                }
            }
            if kind != Kind::QuickRelease && xy[0] < 0.0 {
                return Err(bad(format!("time {} must be >= 0", xy[0])));
            }
            points.push((xy[0], xy[1]));
        }
        if points.len() < 2 {
            return Err(DataError::TooShort { path: path.to_path_buf(), count: points.len() });
        }
        Ok(Dataset { path: path.to_path_buf(), kind, label: label_of(path), points })
    }

    /// The label as written at the end of the file stem (`"085"`), if any.
    pub fn label_text(&self) -> Option<String> {
        let stem = self.path.file_stem()?.to_str()?;
        let digits: String = stem.chars().rev().take_while(char::is_ascii_digit).collect();
        (!digits.is_empty()).then(|| digits.chars().rev().collect())
    }

    /// The file name, for tables and titles.
    pub fn file_name(&self) -> String {
        self.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
    }
}

/// A line for a message: at most 60 characters.
fn cut(line: &str) -> String {
    if line.chars().count() > 60 {
        format!("{}...", line.chars().take(57).collect::<String>())
    } else {
        line.to_string()
    }
}

/// The trailing digits of the file stem.
fn label_of(path: &Path) -> Option<u32> {
    let stem = path.file_stem()?.to_str()?;
    let digits: String = stem.chars().rev().take_while(char::is_ascii_digit).collect();
    digits.chars().rev().collect::<String>().parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("d/33_isometric_piglet_guenther085.dat")
    }

    #[test]
    fn reads_kind_label_and_points() {
        let d = Dataset::parse(p(), "time\tforce\n0.1\t1.5\n0.2\t2.5\n\n").unwrap();
        assert_eq!(d.kind, Kind::Isometric);
        assert_eq!(d.label, Some(85));
        assert_eq!(d.label_text().as_deref(), Some("085"));
        assert_eq!(d.points, vec![(0.1, 1.5), (0.2, 2.5)]);
    }

    #[test]
    fn errors_name_file_line_and_rule() {
        let e = Dataset::parse(p(), "time\tforce\n0.1\t1.5\n0.2\tx\n").unwrap_err().to_string();
        assert!(e.contains("guenther085.dat: line 3") && e.contains("\"x\" is not a number"), "{e}");
        let e = Dataset::parse(p(), "time\tforce\n0.1\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("found 1 field"), "{e}");
        let e = Dataset::parse(p(), "t\tF\n0.1\t1\n").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("\"t\\tF\""), "{e}");
        let e = Dataset::parse(p(), "time\tforce\n-0.1\t1\n0\t1\n").unwrap_err().to_string();
        assert!(e.contains("must be >= 0"), "{e}");
        let e = Dataset::parse(p(), "time\tforce\n0.1\t1\n").unwrap_err().to_string();
        assert!(e.contains("1 data line(s)"), "{e}");
        let e = Dataset::parse(p(), "vel\tforce\n0.1\tinf\n0.2\t1\n").unwrap_err().to_string();
        assert!(e.contains("must be finite"), "{e}");
    }
}

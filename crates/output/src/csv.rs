//! CSV export: one header row `t [s],q [1],...` (each column `name [unit]`, SI units),
//! then one row per output sample; nothing else (no comment or units rows). The columns
//! are the CSV quantities of the one table, in its order
//! ([`sedof_core::problem::quantity::csv_columns`]). Numbers are the shortest text that
//! parses back to the same `f64`; a cell is empty where a value is undefined, such as
//! `kappa_eff` while the muscle does not move.

use crate::atomic::AtomicFile;
use crate::number::write_shortest;
use sedof_core::integrate::Sink;
use sedof_core::problem::quantity::{csv_columns, Read};
use sedof_core::problem::Sample;
use std::io::{self, Write};
use std::path::Path;

/// The header row (without its line end): `t [s],q [1],...`.
pub fn header() -> String {
    csv_columns().map(|q| q.header()).collect::<Vec<_>>().join(",")
}

/// The numbers of one row, in column order (`None` = empty cell).
pub fn row(s: &Sample) -> Vec<Option<f64>> {
    csv_columns().map(|q| q.read.value(s)).collect()
}

/// Writes samples as CSV into an [`AtomicFile`].
#[derive(Debug)]
pub struct CsvSink {
    file: AtomicFile,
    /// How each column is read, in order (looked up once).
    columns: Vec<Read>,
    line: Vec<u8>,
    rows: u64,
}

impl CsvSink {
    /// Creates the (temporary) file and writes the header.
    pub fn create(path: &Path) -> io::Result<Self> {
        Self::from_file(AtomicFile::create(path)?)
    }

    /// Writes into `file` (a path, standard output, a device) and writes the header.
    pub fn from_file(mut file: AtomicFile) -> io::Result<Self> {
        writeln!(file, "{}", header())?;
        Ok(Self { file, columns: csv_columns().map(|q| q.read).collect(), line: Vec::with_capacity(512), rows: 0 })
    }

    /// Rows written.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Finishes the file under its final name.
    pub fn commit(self) -> io::Result<()> {
        self.file.commit()
    }
}

impl Sink for CsvSink {
    fn sample(&mut self, s: &Sample) -> io::Result<()> {
        self.line.clear();
        for (i, read) in self.columns.iter().enumerate() {
            if i > 0 {
                self.line.push(b',');
            }
            if let Some(x) = read.value(s) {
                write_shortest(&mut self.line, x);
            }
        }
        self.line.push(b'\n');
        self.rows += 1;
        self.file.write_all(&self.line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_names_every_column_with_its_unit() {
        let h = header();
        assert!(h.starts_with("t [s],q [1],u [1],l_m [m],"), "{h}");
        assert!(
            h.contains(",f_m [N],")
                && h.contains(",d_pde [N*s/m],")
                && h.ends_with(",se_share [1],ae_rate [W],ae_efficiency [1]"),
            "{h}"
        );
        assert_eq!(h.split(',').count(), 38);
        assert_eq!(row(&Sample::default()).len(), 38);
    }
}

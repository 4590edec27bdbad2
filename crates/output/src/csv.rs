//! CSV export: one header row `t [s],q [1],...` (each column `name [unit]`, SI units),
//! then one row per output sample; nothing else (no comment or units rows). The columns
//! are the CSV quantities of the one table, in its order
//! ([`sedof_core::problem::quantity::csv_columns`]). Numbers are the shortest text that
//! parses back to the same `f64`; a cell is empty where a value is undefined, such as
//! `kappa_eff` while the muscle does not move.

use crate::atomic::AtomicFile;
use crate::number::write_shortest;
use crate::sensitivity::SensitivityColumns;
use sedof_core::integrate::{Flow, Report, Sink};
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

/// The last value written in a column and its text: a value equal to the previous one
/// (bit for bit; many columns stay constant for long stretches) is copied, not formatted
/// again. It only saves work; the text is the same.
#[derive(Debug, Clone, Copy)]
struct Cell {
    bits: u64,
    len: u8,
    text: [u8; 32],
}

impl Cell {
    /// Matches no finite value (a NaN pattern, whose cell is empty either way).
    const EMPTY: Cell = Cell { bits: f64::NAN.to_bits(), len: 0, text: [0; 32] };

    #[inline]
    fn write(&mut self, line: &mut Vec<u8>, x: f64) {
        if self.bits == x.to_bits() {
            line.extend_from_slice(&self.text[..self.len as usize]);
            return;
        }
        let start = line.len();
        write_shortest(line, x);
        let text = &line[start..];
        if text.len() <= self.text.len() {
            self.text[..text.len()].copy_from_slice(text);
            self.len = text.len() as u8;
            self.bits = x.to_bits();
        }
    }
}

/// Writes samples as CSV into an [`AtomicFile`]; the file appears under its name when the
/// run finishes worth keeping ([`Report::worth_keeping`]), else it is dropped.
#[derive(Debug)]
pub struct CsvSink {
    file: Option<AtomicFile>,
    /// How each column is read, in order (looked up once), and its last cell.
    columns: Vec<(Read, Cell)>,
    line: Vec<u8>,
    rows: u64,
    /// The `--sensitivity` columns after the plain ones ([`crate::sensitivity`]).
    sensitivity: Option<SensitivityColumns>,
}

impl CsvSink {
    /// Creates the (temporary) file and writes the header.
    pub fn create(path: &Path) -> io::Result<Self> {
        Self::from_file(AtomicFile::create(path)?)
    }

    /// Writes into `file` (a path, standard output, a device) and writes the header.
    pub fn from_file(file: AtomicFile) -> io::Result<Self> {
        Self::with_sensitivity(file, None)
    }

    /// [`CsvSink::from_file`] with the sensitivity columns of `sedof run --sensitivity`
    /// after the plain ones (header cells `d(q)/d(path) [unit]`).
    pub fn with_sensitivity(mut file: AtomicFile, sensitivity: Option<SensitivityColumns>) -> io::Result<Self> {
        match &sensitivity {
            Some(sc) => writeln!(file, "{},{}", header(), sc.headers().join(","))?,
            None => writeln!(file, "{}", header())?,
        }
        Ok(Self {
            file: Some(file),
            columns: csv_columns().map(|q| (q.read, Cell::EMPTY)).collect(),
            line: Vec::with_capacity(512),
            rows: 0,
            sensitivity,
        })
    }

    /// Rows written.
    pub fn rows(&self) -> u64 {
        self.rows
    }
}

impl Sink for CsvSink {
    fn sample(&mut self, s: &Sample) -> io::Result<Flow> {
        self.line.clear();
        for (i, (read, cell)) in self.columns.iter_mut().enumerate() {
            if i > 0 {
                self.line.push(b',');
            }
            if let Some(x) = read.value(s) {
                cell.write(&mut self.line, x);
            }
        }
        if let Some(sc) = &self.sensitivity {
            sc.write_row(self.rows as usize, s.state.t, &mut self.line)?;
        }
        self.line.push(b'\n');
        self.rows += 1;
        let file = self.file.as_mut().ok_or_else(|| io::Error::other("CSV output already finished"))?;
        file.write_all(&self.line)?;
        Ok(Flow::Continue)
    }
    fn finish(&mut self, report: &Report) -> io::Result<()> {
        match self.file.take() {
            Some(f) if report.worth_keeping() => f.commit(),
            _ => Ok(()),
        }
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
                && h.ends_with(",se_share [1],ae_rate [W],ae_efficiency [1],f_pee [N],p_pee [W],e_pee [J]"),
            "{h}"
        );
        // 38 before issue 22, whose three PEE columns come last.
        assert_eq!(h.split(',').count(), 41);
        assert_eq!(row(&Sample::default()).len(), 41);
    }

    #[test]
    fn cached_cells_give_the_text_of_the_plain_formatter() {
        let values = [0.0, 0.0, -0.0, 1.25, 1.25, f64::NAN, f64::NAN, 1e-7, -2.2250738585072014e-308, 1e21, 1e21, 0.0];
        let mut cell = Cell::EMPTY;
        let (mut cached, mut plain) = (Vec::new(), Vec::new());
        for x in values {
            cell.write(&mut cached, x);
            write_shortest(&mut plain, x);
            cached.push(b',');
            plain.push(b',');
        }
        assert_eq!(String::from_utf8(cached).unwrap(), String::from_utf8(plain).unwrap());
        assert_eq!(cell.bits, 0f64.to_bits(), "the last value is cached");
    }
}

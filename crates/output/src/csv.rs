//! CSV export: one header row `t [s],q [1],...` (each column `name [unit]`, SI units),
//! then one row per output sample, every column of [`COLUMNS`]; nothing else (no
//! comment or units rows). Numbers are the shortest text that parses back to the same
//! `f64`; a cell is empty where a value is undefined, such as `kappa_eff` while the
//! muscle does not move.

use crate::atomic::AtomicFile;
use crate::number::write_shortest;
use sedof_core::integrate::{Flow, Report, Sink};
use sedof_core::problem::{column_header, Sample};
use std::io::{self, Write};
use std::path::Path;

/// Column names, in order; each header cell is `name [unit]` with the unit from
/// [`sedof_core::problem::QUANTITIES`].
pub const COLUMNS: [&str; 38] = [
    "t",
    "q",
    "u",
    "l_m",
    "l_se",
    "l_ae",
    "v_m",
    "v_se",
    "v_ae",
    "f_m",
    "f_se",
    "f_ae",
    "f_pde",
    "d_pde",
    "f_sde",
    "d_se",
    "kappa_eff",
    "cmd_length",
    "cmd_force",
    "p_m",
    "p_ae",
    "p_pde",
    "p_se",
    "p_sde",
    "e_se",
    "w_m",
    "w_ae",
    "q_pde",
    "q_sde",
    "q_events",
    "residual",
    "h0",
    "q_h0",
    "enthalpy_rate",
    "efficiency",
    "se_share",
    "ae_rate",
    "ae_efficiency",
];

/// The header row (without its line end): `t [s],q [1],...`.
pub fn header() -> String {
    COLUMNS.map(column_header).join(",")
}

/// The numbers of one row, in [`COLUMNS`] order (`None` = empty cell).
pub fn row(s: &Sample) -> [Option<f64>; 38] {
    let m = &s.s;
    [
        Some(m.t),
        Some(m.q),
        Some(m.u),
        Some(m.l_m),
        Some(m.l_se),
        Some(m.l_ae),
        Some(m.v_m),
        Some(m.v_se),
        Some(m.v_ae),
        Some(m.f_m),
        Some(m.f_se),
        Some(m.f_ae),
        Some(m.f_pde),
        Some(m.d_pde),
        Some(m.f_sde),
        Some(m.d_se),
        s.kappa_eff,
        s.cmd_length,
        s.cmd_force,
        Some(s.p_m),
        Some(s.p_ae),
        Some(s.p_pde),
        Some(s.p_se),
        Some(s.p_sde),
        Some(s.e_se),
        Some(s.w_m),
        Some(s.w_ae),
        Some(s.q_pde),
        Some(s.q_sde),
        Some(s.q_events),
        Some(s.residual),
        Some(s.h0),
        Some(s.q_h0),
        Some(s.enthalpy_rate),
        s.efficiency,
        s.se_share,
        Some(s.ae_rate),
        s.ae_efficiency,
    ]
}

/// Writes samples as CSV into an [`AtomicFile`]; the file appears under its name when the
/// run finishes worth keeping ([`Report::worth_keeping`]), else it is dropped.
#[derive(Debug)]
pub struct CsvSink {
    file: Option<AtomicFile>,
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
        Ok(Self { file: Some(file), line: Vec::with_capacity(512), rows: 0 })
    }

    /// Rows written.
    pub fn rows(&self) -> u64 {
        self.rows
    }
}

impl Sink for CsvSink {
    fn sample(&mut self, s: &Sample) -> io::Result<Flow> {
        self.line.clear();
        for (i, v) in row(s).iter().enumerate() {
            if i > 0 {
                self.line.push(b',');
            }
            if let Some(x) = v {
                write_shortest(&mut self.line, *x);
            }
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
                && h.ends_with(",se_share [1],ae_rate [W],ae_efficiency [1]"),
            "{h}"
        );
        assert_eq!(h.split(',').count(), COLUMNS.len());
        assert_eq!(row(&Sample::default()).len(), COLUMNS.len());
    }
}

//! CSV export: one header row, one row per output sample, every column of
//! [`COLUMNS`] (SI units, empty cells where a value is undefined, such as `kappa_eff`
//! while the muscle does not move).

use crate::atomic::AtomicFile;
use crate::number::write_f64;
use sedof_core::integrate::Sink;
use sedof_core::problem::Sample;
use std::io::{self, Write};
use std::path::Path;

/// Column names, in order, with their units.
pub const COLUMNS: [(&str, &str); 38] = [
    ("t", "s"),
    ("q", "1"),
    ("u", "1"),
    ("l_m", "m"),
    ("l_se", "m"),
    ("l_ae", "m"),
    ("v_m", "m/s"),
    ("v_se", "m/s"),
    ("v_ae", "m/s"),
    ("f_m", "N"),
    ("f_se", "N"),
    ("f_ae", "N"),
    ("f_pde", "N"),
    ("d_pde", "N*s/m"),
    ("f_sde", "N"),
    ("d_se", "N*s/m"),
    ("kappa_eff", "1"),
    ("cmd_length", "m"),
    ("cmd_force", "N"),
    ("p_m", "W"),
    ("p_ae", "W"),
    ("p_pde", "W"),
    ("p_se", "W"),
    ("p_sde", "W"),
    ("e_se", "J"),
    ("w_m", "J"),
    ("w_ae", "J"),
    ("q_pde", "J"),
    ("q_sde", "J"),
    ("q_events", "J"),
    ("residual", "J"),
    ("h0", "W"),
    ("q_h0", "J"),
    ("enthalpy_rate", "W"),
    ("efficiency", "1"),
    ("se_share", "1"),
    ("ae_rate", "W"),
    ("ae_efficiency", "1"),
];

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

/// Writes samples as CSV into an [`AtomicFile`].
#[derive(Debug)]
pub struct CsvSink {
    file: AtomicFile,
    line: Vec<u8>,
    rows: u64,
}

impl CsvSink {
    /// Creates the (temporary) file and writes the header.
    pub fn create(path: &Path) -> io::Result<Self> {
        let mut file = AtomicFile::create(path)?;
        let header: Vec<&str> = COLUMNS.iter().map(|c| c.0).collect();
        writeln!(file, "{}", header.join(","))?;
        Ok(Self { file, line: Vec::with_capacity(512), rows: 0 })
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
        for (i, v) in row(s).iter().enumerate() {
            if i > 0 {
                self.line.push(b',');
            }
            if let Some(x) = v {
                write_f64(&mut self.line, *x);
            }
        }
        self.line.push(b'\n');
        self.rows += 1;
        self.file.write_all(&self.line)
    }
}

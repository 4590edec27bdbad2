//! # sedof-paper
//!
//! The results of Section 3 of Günther & Schmitt ("A macroscopic ansatz to deduce the
//! Hill relation") recomputed by sedof: the data of Figs. 2-5 as tables (CSV) and charts
//! (SVG), and the numbers the text states, each beside what the tool computes.
//!
//! * [`fig2`]: enthalpy rate in excess of maintenance heat and efficiency against force
//!   and velocity for four heat models ([`models`]), the median piglet muscle of
//!   Section 3.1; plus the time-domain check: isovelocity sweeps run through
//!   [`sedof_core::integrate::run`] ([`timedomain`]).
//! * [`fig3`]: enthalpy rate and efficiency at three curvatures with
//!   `kappa · D_PDE,max = 198 N·s/m` and `c_h0 = 0.03`, `0.3` (Eqs. 15, 20-22).
//! * [`fig4`]: the model curves of Fig. 4, enthalpy rate normalised to the maintenance
//!   heat rate and efficiency against relative shortening speed.
//! * [`fig5`]: the hyperbola (Eq. 11), the `F_AE` line (Eq. 6) and the worked example
//!   of Appendix B, with the power split of Section 3.3 ([`section33`]).
//!
//! Units are SI throughout; velocities are time derivatives of lengths, so shortening
//! is negative (the paper's convention).
//!
//! ```
//! let fig = sedof_paper::fig5::figure();
//! let ex = fig.check("fig5.v_m_at_6N").unwrap();
//! assert!((ex.tool - (-0.040)).abs() < 0.0005);
//! assert!(fig.artifacts().iter().any(|(name, _)| name == "fig5.svg"));
//! ```

#![warn(missing_docs)]

pub mod fig2;
pub mod fig3;
pub mod fig4;
pub mod fig5;
pub mod models;
pub mod reasons;
pub mod section33;
pub mod timedomain;

use sedof_plot::Chart;
use std::fmt;

/// A numeric table: named columns, rows of optional values (`None` = empty cell).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Column names (units are documented per figure in `docs/paper.md`).
    pub columns: Vec<String>,
    /// Rows, each as long as `columns`.
    pub rows: Vec<Vec<Option<f64>>>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        Self { columns, rows: Vec::new() }
    }

    /// Appends a row; non-finite values become empty cells.
    ///
    /// # Panics
    /// If the row length differs from the column count (a programming error).
    pub fn push(&mut self, row: Vec<Option<f64>>) {
        assert_eq!(row.len(), self.columns.len(), "row length must match the columns");
        self.rows.push(row.into_iter().map(|v| v.filter(|x| x.is_finite())).collect());
    }

    /// The values of one column, `None` if there is no such column.
    pub fn column(&self, name: &str) -> Option<Vec<Option<f64>>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// `(x, y)` pairs of two columns where both are present.
    pub fn xy(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        let (Some(xs), Some(ys)) = (self.column(x), self.column(y)) else {
            return Vec::new();
        };
        xs.into_iter().zip(ys).filter_map(|(a, b)| Some((a?, b?))).collect()
    }

    /// The table as CSV: one header row of `name [unit]` cells (units from
    /// [`column_unit`]), then one row per line; numbers in their shortest round-trip form
    /// (the same text as the run CSVs of `sedof run`).
    pub fn to_csv(&self) -> String {
        let header: Vec<String> = self
            .columns
            .iter()
            .map(|c| format!("{c} [{}]", column_unit(c).unwrap_or_else(|| panic!("column {c} has no unit"))))
            .collect();
        let mut out = header.join(",");
        out.push('\n');
        for r in &self.rows {
            let cells: Vec<String> = r.iter().map(|v| v.map(sedof_output::shortest).unwrap_or_default()).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }
}

/// The SI unit of a figure-table column, read from its name: the quantity it starts with
/// (`f_m_gs_r001` is a force, `efficiency_k009_c003` a ratio); `1` for dimensionless.
/// `None` for a name no rule covers (a test keeps every shipped column covered).
pub fn column_unit(name: &str) -> Option<&'static str> {
    const RULES: [(&str, &str); 14] = [
        ("v_rel", "1"),
        ("f_rel", "1"),
        ("enthalpy_rel", "1"),
        ("efficiency", "1"),
        ("kappa_eff", "1"),
        ("se_share", "1"),
        ("settle", "1"),
        ("ramp", "s"),
        ("v_", "m/s"),
        ("f_", "N"),
        ("p_", "W"),
        ("h0", "W"),
        ("h_", "W"),
        ("enthalpy", "W"),
    ];
    RULES.iter().find(|(prefix, _)| name.starts_with(prefix)).map(|(_, unit)| *unit)
}

/// One number the paper states (or one the tool derives for it), beside the tool's.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Stable key, e.g. `fig5.v_m_at_6N`.
    pub key: &'static str,
    /// What it is.
    pub what: String,
    /// Unit (`1` for dimensionless).
    pub unit: &'static str,
    /// The paper's (rounded) value, if it states one.
    pub paper: Option<f64>,
    /// The tool's value.
    pub tool: f64,
}

impl Check {
    fn new(key: &'static str, what: impl Into<String>, unit: &'static str, paper: Option<f64>, tool: f64) -> Self {
        Self { key, what: what.into(), unit, paper, tool }
    }

    /// Relative deviation of the tool from the paper, `None` if the paper states nothing.
    pub fn deviation(&self) -> Option<f64> {
        self.paper.map(|p| (self.tool - p) / p)
    }

    /// Why the tool differs from the paper, when it differs by more than
    /// [`reasons::NOTE_ABOVE`] and a reason is on record.
    pub fn reason(&self) -> Option<&'static str> {
        self.deviation().filter(|d| d.abs() > reasons::NOTE_ABOVE).and_then(|_| reasons::reason(self.key))
    }
}

impl fmt::Display for Check {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unit = if self.unit == "1" { String::new() } else { format!(" {}", self.unit) };
        match (self.paper, self.deviation()) {
            (Some(p), Some(d)) => {
                write!(
                    f,
                    "{:<28} tool {:>12}{unit}   paper {:>8}{unit}   ({:+.1} %)   {}",
                    self.key,
                    shown(self.tool),
                    format!("{p}"),
                    100.0 * d,
                    self.what
                )?;
                match self.reason() {
                    Some(r) => write!(f, "; why: {r}"),
                    None => Ok(()),
                }
            }
            _ => write!(f, "{:<28} tool {:>12}{unit}   {}", self.key, shown(self.tool), self.what),
        }
    }
}

/// Six decimals, or three significant digits in scientific notation for small values.
fn shown(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-3 {
        format!("{x:.3e}")
    } else {
        format!("{x:.6}")
    }
}

/// A reproduced figure: its tables, charts and checked numbers.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Short name (`fig2` ... `fig5`).
    pub id: &'static str,
    /// Tables by file name (`fig2-force.csv`).
    pub tables: Vec<(String, Table)>,
    /// Charts by file name (`fig2a.svg`).
    pub charts: Vec<(String, Chart)>,
    /// Numbers beside the paper's.
    pub checks: Vec<Check>,
}

impl Figure {
    fn new(id: &'static str) -> Self {
        Self { id, tables: Vec::new(), charts: Vec::new(), checks: Vec::new() }
    }

    /// A table by file name.
    pub fn table(&self, name: &str) -> Option<&Table> {
        self.tables.iter().find(|t| t.0 == name).map(|t| &t.1)
    }

    /// A check by key.
    pub fn check(&self, key: &str) -> Option<&Check> {
        self.checks.iter().find(|c| c.key == key)
    }

    /// Every output file as `(file name, contents)`: the CSV tables, then the SVG charts.
    pub fn artifacts(&self) -> Vec<(String, String)> {
        let tables = self.tables.iter().map(|(n, t)| (n.clone(), t.to_csv()));
        let charts = self.charts.iter().map(|(n, c)| (n.clone(), c.to_svg()));
        tables.chain(charts).collect()
    }
}

/// A time-domain run behind a figure failed (set-up or solver).
#[derive(Debug, Clone, PartialEq)]
pub struct PaperError(pub String);

impl fmt::Display for PaperError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PaperError {}

/// Fixes the y range of `c` to `[min(0, lowest), 1.45 · highest]`, so the legend (drawn
/// in the top right corner) stays clear of curves that peak on the right.
pub(crate) fn headroom(c: &mut Chart) {
    let ys = c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)).filter(|y| y.is_finite());
    let (lo, hi) = ys.fold((0.0_f64, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
    if hi.is_finite() && hi > 0.0 {
        c.y_range = Some((lo, 1.45 * hi));
    }
}

/// `n + 1` evenly spaced values from `a` to `b`.
pub(crate) fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect()
}

#[cfg(test)]
mod csv_tests {
    use super::*;

    #[test]
    fn every_figure_column_has_a_unit_and_numbers_are_shortest() {
        let figures = [fig2::figure().unwrap(), fig3::figure(), fig4::figure(), fig5::figure()];
        for fig in &figures {
            for (name, table) in &fig.tables {
                for c in &table.columns {
                    assert!(column_unit(c).is_some(), "{name}: column {c} has no unit");
                }
                let csv = table.to_csv();
                let header = csv.lines().next().unwrap();
                assert!(header.split(',').all(|h| h.ends_with(']') && h.contains(" [")), "{name}: {header}");
            }
        }
        assert_eq!(column_unit("f_m_gs_r001"), Some("N"));
        assert_eq!(column_unit("v_m"), Some("m/s"));
        assert_eq!(column_unit("h0_k009_c003"), Some("W"));
        assert_eq!(column_unit("enthalpy_excess_closed"), Some("W"));
        assert_eq!(column_unit("enthalpy_rel"), Some("1"));
        assert_eq!(column_unit("efficiency_hill1938"), Some("1"));
        assert_eq!(column_unit("ramp"), Some("s"));
        let mut t = Table::new(vec!["v_m".into(), "f_m".into()]);
        t.push(vec![Some(1.25), Some(-0.0)]);
        t.push(vec![Some(1e-7), None]);
        assert_eq!(t.to_csv(), "v_m [m/s],f_m [N]\n1.25,-0\n1e-7,\n");
    }
}

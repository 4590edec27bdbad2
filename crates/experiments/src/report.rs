//! Outputs of a comparison: an SVG overlay of record and run, and a CSV of both.

use crate::align::Comparison;
use crate::data::{Dataset, Kind};
use sedof_output::atomic::AtomicFile;
use sedof_output::write_shortest;
use sedof_plot::{Chart, Series, Style};
use std::io::{self, Write};
use std::path::Path;

/// The overlay chart: the simulated signal as a line, the measured points as markers
/// (baseline removed, see [`crate::align`]), and more runs (e.g. fitted) as dashed lines.
pub fn chart(data: &Dataset, runs: &[(&str, &Comparison)]) -> Chart {
    let (xl, yl) = data.kind.axis_labels();
    let mut title = format!("{} vs sedof", data.file_name());
    if let Some((_, c)) = runs.first() {
        if c.baseline != 0.0 {
            title.push_str(&format!(" (passive baseline {:.2} N removed)", c.baseline));
        }
    }
    let mut chart = Chart::new(&title, xl, yl);
    let measured =
        runs.first().map_or_else(|| data.points.clone(), |(_, c)| c.points.iter().map(|p| (p.x, p.measured)).collect());
    let styles = [Style::Line, Style::Dashed, Style::Dotted];
    for (i, (name, c)) in runs.iter().enumerate() {
        let name = format!("{name}: RMS {:.3} {u}, max {:.3} {u}", c.rms, c.max_abs, u = data.kind.error_unit());
        chart.push(Series::new(name, trim(&c.curve, data), styles[i % styles.len()]));
    }
    chart.push(Series::new("measured (Guenther et al. 2007)", measured, Style::Markers).color("#000000"));
    chart
}

/// For the phase plane, only the simulated part up to the record's extent is drawn, so
/// a long run after the release does not squeeze the record into a corner.
fn trim(curve: &[(f64, f64)], data: &Dataset) -> Vec<(f64, f64)> {
    if data.kind != Kind::QuickRelease {
        return curve.to_vec();
    }
    let vmax = data.points.iter().fold(0.0_f64, |m, p| m.max(p.0));
    curve.iter().copied().filter(|p| p.0 <= 1.5 * vmax && p.0 >= -0.5 * vmax).collect()
}

/// Writes the overlay SVG (atomically).
pub fn write_svg(path: &Path, data: &Dataset, runs: &[(&str, &Comparison)]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.writer().write_all(chart(data, runs).to_svg().as_bytes())?;
    f.commit()
}

/// Writes one row per measured point: the record's x and y (raw and compared), the
/// simulated point and the error. One header row, each column `name [unit]` (as the
/// run CSV), numbers in their shortest round-trip form.
pub fn write_csv(path: &Path, data: &Dataset, c: &Comparison) -> io::Result<()> {
    let (x, xu, y, yu) = match data.kind {
        Kind::Isometric => ("t", "s", "force", "N"),
        Kind::Concentric => ("t_after_release", "s", "shortening_velocity", "m/s"),
        Kind::QuickRelease => ("shortening_velocity", "m/s", "force", "N"),
    };
    let mut f = AtomicFile::create(path)?;
    let mut out = Vec::new();
    writeln!(
        out,
        "{x} [{xu}],measured_{y}_raw [{yu}],measured_{y} [{yu}],sim_{x} [{xu}],sim_{y} [{yu}],error [{}]",
        data.kind.error_unit()
    )?;
    for p in &c.points {
        for (i, v) in [p.x, p.measured_raw, p.measured, p.sim_x, p.simulated, p.error].into_iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            write_shortest(&mut out, v);
        }
        out.push(b'\n');
    }
    f.writer().write_all(&out)?;
    f.commit()
}

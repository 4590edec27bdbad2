//! `sedof plot`: a quick look at a run without Foxglove. Reads an MCAP file of `sedof run`
//! (either encoding) or a CSV of `--csv` with the shared reader
//! ([`sedof_output::read::read_run`]) and draws the chosen quantities against one of
//! them (the time `t` by default) into one SVG with `sedof-plot`: one line per `--y`
//! name, its legend entry that name, the axes labelled with the units the file gives.

use crate::cli::stdout::say_raw;
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::Args;
use sedof_core::scenario::read::closest;
use sedof_output::atomic::AtomicFile;
use sedof_output::read::{read_run, Column, RunTable};
use sedof_plot::{Chart, Series, Style};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `sedof plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// MCAP file of `sedof run` (protobuf or JSON) or CSV of `sedof run --csv`.
    pub file: PathBuf,
    /// Quantities to draw, comma-separated names as in the CSV header (`f_m,f_se`).
    #[arg(long, value_delimiter = ',', required = true)]
    pub y: Vec<String>,
    /// Quantity on the horizontal axis.
    #[arg(long, default_value = "t")]
    pub x: String,
    /// SVG file to write (`-`: stdout). Default: FILE with its extension replaced by
    /// `.svg` (`qr.mcap` gives `qr.svg`), beside it.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// The default output: `file` with the extension `.svg`.
pub fn default_output(file: &Path) -> PathBuf {
    file.with_extension("svg")
}

/// The column `name` of `table`, or an error that names the file, suggests the nearest
/// name and lists the columns there are.
fn find<'t>(table: &'t RunTable, file: &Path, flag: &str, name: &str) -> Result<&'t Column, CliError> {
    table.column(name).ok_or_else(|| {
        let names: Vec<&str> = table.names().collect();
        let hint = closest(name, &names).map(|c| format!(" (did you mean {c:?}?)")).unwrap_or_default();
        CliError::invalid(anyhow!(
            "{flag} {name:?}: {} has no such quantity{hint}; it has {}",
            file.display(),
            sedof_core::limits::list_some(&names, 12)
        ))
    })
}

/// `name [unit]`, or the name alone when the file gives no unit.
fn with_unit(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// The chart of `ys` against `x` from `table` (`title` on top).
pub fn chart(table: &RunTable, file: &Path, x: &str, ys: &[String], title: &str) -> Result<Chart, CliError> {
    let xc = find(table, file, "--x", x)?;
    let cols = ys.iter().map(|y| find(table, file, "--y", y)).collect::<Result<Vec<_>, _>>()?;
    // One unit for the axis when they agree, else each name with its own.
    let y_label = match cols.first() {
        Some(first) if cols.iter().all(|c| c.unit == first.unit) => {
            with_unit(&cols.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", "), &first.unit)
        }
        _ => cols.iter().map(|c| with_unit(&c.name, &c.unit)).collect::<Vec<_>>().join(", "),
    };
    let mut c = Chart::new(title, &with_unit(&xc.name, &xc.unit), &y_label);
    for (name, col) in ys.iter().zip(&cols) {
        let points = xc.values.iter().copied().zip(col.values.iter().copied()).collect();
        c.push(Series::new(name.as_str(), points, Style::Line));
    }
    Ok(c)
}

/// Runs `sedof plot`.
pub fn run(args: &PlotArgs) -> CliResult {
    let table = read_run(&args.file).map_err(|e| CliError::invalid(anyhow!("{e}")))?;
    let ys: Vec<String> = args.y.iter().map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
    if ys.is_empty() {
        return Err(CliError::invalid(anyhow!("--y: name at least one quantity (such as f_m,l_se)")));
    }
    let title = args.file.file_name().map_or_else(|| args.file.display().to_string(), |n| n.to_string_lossy().into());
    let svg = chart(&table, &args.file, &args.x, &ys, &title)?.to_svg();
    let out = args.output.clone().unwrap_or_else(|| default_output(&args.file));
    if out == Path::new("-") {
        say_raw!("{svg}");
        return Ok(code::OK);
    }
    let write = || -> std::io::Result<()> {
        let mut f = AtomicFile::create(&out)?;
        f.writer().write_all(svg.as_bytes())?;
        f.commit()
    };
    write().map_err(|e| CliError::runtime(anyhow!("cannot write {}: {e}", out.display())))?;
    eprintln!("sedof: wrote {} ({} series against {})", out.display(), ys.len(), args.x);
    Ok(code::OK)
}

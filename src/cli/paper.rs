//! `sedof paper fig2|fig3|fig4|fig5|all [-o DIR]`: recompute the figures of the seed
//! paper's Section 3 (tables as CSV, charts as SVG) and print the numbers the paper
//! states beside the tool's.

use crate::cli::stdout::say;
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::{Args, ValueEnum};
use sedof_output::atomic::AtomicFile;
use sedof_paper::{fig2, fig3, fig4, fig5, Figure};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Which figure to reproduce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Which {
    /// Heat models: enthalpy rate and efficiency vs force and velocity, plus the
    /// time-domain isovelocity check.
    Fig2,
    /// Three curvatures at kappa·D_PDE,max = 198 N·s/m, c_h0 = 0.03 and 0.3.
    Fig3,
    /// Model curves: enthalpy rate / maintenance heat rate and efficiency vs relative speed.
    Fig4,
    /// The hyperbola, the F_AE line and the Appendix B example, with Section 3.3's power split.
    Fig5,
    /// All of the above.
    All,
}

/// Arguments of `sedof paper`.
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// The figure.
    #[arg(value_enum)]
    pub figure: Which,
    /// Folder for the CSV and SVG files (created if missing).
    #[arg(short = 'o', long = "output", value_name = "DIR", default_value = ".")]
    pub output: PathBuf,
}

/// Computes the figure(s), writes their files, prints their checks.
pub fn run(args: &PaperArgs) -> CliResult {
    if args.output.exists() && !args.output.is_dir() {
        return Err(CliError::invalid(anyhow!(
            "-o/--output = {}: must be a folder, not a file",
            args.output.display()
        )));
    }
    let which = match args.figure {
        Which::All => vec![Which::Fig2, Which::Fig3, Which::Fig4, Which::Fig5],
        w => vec![w],
    };
    // Missing folders are created by the first write (the rule of every subcommand).
    for w in which {
        let fig = match w {
            Which::Fig2 => fig2::figure()
                .map_err(|e| CliError { code: code::SOLVER, error: anyhow!("fig2 time-domain check: {e}") })?,
            Which::Fig3 => fig3::figure(),
            Which::Fig4 => fig4::figure(),
            Which::Fig5 => fig5::figure(),
            Which::All => unreachable!("expanded above"),
        };
        write_figure(&fig, &args.output)?;
        print_checks(&fig);
    }
    Ok(code::OK)
}

fn write_figure(fig: &Figure, dir: &Path) -> CliResult<()> {
    for (name, contents) in fig.artifacts() {
        let path = dir.join(&name);
        let write = || -> std::io::Result<()> {
            let mut f = AtomicFile::create(&path)?;
            f.writer().write_all(contents.as_bytes())?;
            f.commit()
        };
        write().map_err(|e| CliError::runtime(anyhow!("-o {}: {}: {e}", dir.display(), path.display())))?;
        say!("wrote {}", path.display());
    }
    Ok(())
}

fn print_checks(fig: &Figure) {
    say!("{}: numbers (tool beside the paper's, where it states one)", fig.id);
    for c in &fig.checks {
        say!("  {c}");
    }
}

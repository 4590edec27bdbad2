//! `sedof validate`: the validation suite of `sedof-validate` as one command (see
//! `docs/validation.md`). This module only parses the flags, reads the shipped scenarios,
//! prints the table (Markdown or JSON) and writes the optional plots; the exit code is 0
//! only if every row passes.

use super::hill::chart;
use crate::cli::stdout::{say, say_raw};
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::Args;
use sedof_core::scenario::Scenario;
use sedof_validate::{Check, Fault, Input};
use std::path::{Path, PathBuf};

/// Arguments of `sedof validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Print the table as JSON.
    #[arg(long)]
    pub json: bool,
    /// Folder of scenarios for the energy and integrator checks (default: the shipped
    /// scenarios compiled into sedof, so the command works from any folder).
    #[arg(long, value_name = "DIR")]
    pub scenarios: Option<PathBuf>,
    /// Also write the steady-state plots (SVG) into DIR.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Negative control: perturb one model term by 1 % in the simulated muscles (default
    /// `pde-slope`, the slope of Eq. 4); the suite must then fail. `list` names the terms.
    #[arg(long, value_name = "TERM", num_args = 0..=1, default_missing_value = "pde-slope", hide = true)]
    pub inject_fault: Option<String>,
}

/// Runs `sedof validate`.
pub fn run(args: &ValidateArgs) -> CliResult {
    let fault = match args.inject_fault.as_deref() {
        None => None,
        Some("list") => {
            for f in Fault::ALL {
                say!("{:<18} {}", f.name(), f.describe());
            }
            return Ok(code::OK);
        }
        Some(name) => Some(Fault::from_name(name).ok_or_else(|| {
            let names: Vec<_> = Fault::ALL.iter().map(|f| f.name()).collect();
            CliError::invalid(anyhow!("--inject-fault = {name}: unknown term; one of {} (or list)", names.join(", ")))
        })?),
    };
    let scenarios = shipped(args.scenarios.as_deref())?
        .into_iter()
        .map(|(name, text)| {
            let loaded = Scenario::from_json(&text).map_err(|e| e.to_string());
            (name, loaded)
        })
        .collect();
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).map_err(|e| CliError::runtime(anyhow!("--plots {}: {e}", dir.display())))?;
    }
    let input = Input { scenarios, fault, threads: sedof_hill::sweep::default_threads() };
    let outcome = sedof_validate::run(&input).map_err(|e| CliError::runtime(anyhow!(e)))?;
    if let Some(dir) = &args.plots {
        for (label, a) in &outcome.analyses {
            let file = dir.join(format!("hill-{}.svg", label.replace([' ', '.'], "-").replace("--", "-")));
            let title = format!("Steady states, {label} (median piglet muscle)");
            std::fs::write(&file, chart(a, &title).to_svg())
                .map_err(|e| CliError::runtime(anyhow!("{}: {e}", file.display())))?;
        }
    }
    let checks = &outcome.checks;
    let failed = outcome.failed().count();
    if args.json {
        let doc = sedof_validate::report::to_json(checks, fault);
        say!("{}", serde_json::to_string_pretty(&doc).expect("JSON"));
    } else {
        if let Some(f) = fault {
            say!("injected fault: {} ({})\n", f.name(), f.describe());
        }
        say_raw!("{}", markdown_table(checks));
        say!("\n{} of {} checks passed", checks.len() - failed, checks.len());
    }
    if failed > 0 {
        eprintln!("sedof: {failed} validation check(s) failed:");
        for c in outcome.failed() {
            eprintln!(
                "  [{}] {}: expected {}, obtained {}, tolerance {}",
                c.group,
                c.name,
                c.expected,
                c.obtained,
                c.tolerance_text()
            );
        }
        return Ok(code::RUNTIME);
    }
    Ok(code::OK)
}

/// The table as Markdown (what `docs/validation.md` shows).
pub fn markdown_table(checks: &[Check]) -> String {
    let mut o = String::from(
        "| group | check | expected | obtained | tolerance | verdict | tests |\n|---|---|---|---|---|---|---|\n",
    );
    for c in checks {
        o.push_str(&format!(
            "| {} | {} | {:.6e} | {:.6e} | {} | {} | {} |\n",
            c.group,
            c.name,
            c.expected,
            c.obtained,
            c.tolerance_text(),
            if c.pass() { "pass" } else { "FAIL" },
            c.tests
        ));
    }
    o
}

/// The scenarios as (name, text): those of `--scenarios DIR`, else the compiled-in
/// top-level ones (the same files as `scenarios/*.json` in the repository).
fn shipped(dir: Option<&Path>) -> CliResult<Vec<(String, String)>> {
    let Some(dir) = dir else {
        let v = sedof_core::scenario::shipped::in_folder("").map(|s| (s.name().to_string(), s.text.to_string()));
        return Ok(v.collect());
    };
    let rd = std::fs::read_dir(dir)
        .map_err(|e| CliError::invalid(anyhow!("--scenarios = {}: cannot read the folder ({e})", dir.display())))?;
    let mut v: Vec<PathBuf> =
        rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|e| e == "json")).collect();
    v.sort();
    if v.is_empty() {
        return Err(CliError::invalid(anyhow!("--scenarios = {}: no *.json scenario files in it", dir.display())));
    }
    v.iter()
        .map(|p| {
            let name = p.file_stem().map_or("?".into(), |s| s.to_string_lossy().into_owned());
            let text = sedof_core::scenario::read::read_file(p)
                .map_err(|e| CliError::invalid(anyhow!("--scenarios = {}: {}: {e}", dir.display(), p.display())))?;
            Ok((name, text))
        })
        .collect()
}

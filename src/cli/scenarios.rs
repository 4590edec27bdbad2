//! `sedof scenarios`: the scenarios compiled into the program, by name, with their
//! descriptions. Any of these names works where a scenario file is expected.

use crate::cli::stdout::say;
use crate::error::{code, CliResult};
use clap::Args;
use sedof_core::scenario::shipped;
use serde_json::json;

/// Arguments of `sedof scenarios`.
#[derive(Debug, Args)]
pub struct ScenariosArgs {
    /// Print the list as JSON (name, file, description).
    #[arg(long)]
    pub json: bool,
}

/// Lists the shipped scenarios on stdout.
pub fn run(args: &ScenariosArgs) -> CliResult {
    if args.json {
        let list: Vec<_> = shipped::ALL
            .iter()
            .map(|s| json!({"name": s.name(), "file": s.repo_path(), "description": s.description()}))
            .collect();
        say!("{}", serde_json::to_string_pretty(&list).expect("JSON"));
        return Ok(code::OK);
    }
    let width = shipped::ALL.iter().map(|s| s.name().len()).max().unwrap_or(0);
    for s in shipped::ALL {
        say!("{:width$}  {}", s.name(), s.description());
    }
    Ok(code::OK)
}

//! The `sedof` binary: the command line of [`sedof_cli`] on the process's arguments.

use std::process::ExitCode;

fn main() -> ExitCode {
    sedof_cli::main_with_args(std::env::args_os())
}

//! The `graspmap` command line: parse, call the library, print. Exit codes: 0 success,
//! 1 failure, 2 usage (clap's).

use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    ExitCode::from(cli::run_cli(std::env::args_os()))
}

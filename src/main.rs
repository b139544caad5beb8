//! The `graspmap` command line: parse, call the library, print.

use std::process::ExitCode;

use clap::Parser;

mod cli;

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<ExitCode> {
    let args = cli::Cli::parse();
    cli::dispatch(args)?;
    Ok(ExitCode::SUCCESS)
}

//! The `graspmap` command line: parse, call the library, print. Exit codes: 0 success,
//! 1 failure, 2 usage (clap's).

use std::process::ExitCode;

use clap::Parser;

mod cli;

fn main() -> ExitCode {
    quiet_broken_pipes();
    graspmap::gpu::quiet_window_system();
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error chain as one line, with the library's option names shown as the flags the
/// user typed (`invalid mu` → `invalid --mu`).
fn describe(e: &anyhow::Error) -> String {
    let mut text = format!("{e:#}");
    for cause in e.chain() {
        if let Some(graspmap::Error::Invalid { name, message }) = cause.downcast_ref() {
            let flagged = format!("invalid {}: {message}", graspmap::error::flag_name(name));
            text = text.replace(&cause.to_string(), &flagged);
        }
    }
    cli::with_flags(&text)
}

fn run() -> anyhow::Result<ExitCode> {
    let args = cli::Cli::parse();
    cli::dispatch(args)?;
    Ok(ExitCode::SUCCESS)
}

/// `graspmap best DIR | head -1`: when the reader goes away, printing fails with a broken
/// pipe, and the standard library's print macros panic. That is no failure of ours: end
/// quietly with exit code 0, as `cat` and `ripgrep` do; every other panic keeps its message.
fn quiet_broken_pipes() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(0);
        }
        default(info);
    }));
}

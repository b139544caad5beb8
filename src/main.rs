//! The `graspmap` command line: parse, call the library, print. Exit codes: 0 success,
//! 1 failure, 2 usage (clap's).

use std::process::ExitCode;

use clap::Parser;

mod cli;

fn main() -> ExitCode {
    quiet_broken_pipes();
    quiet_window_system();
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

/// On a headless machine Mesa's window-system probing (libwayland, when wgpu creates its
/// Vulkan instance) prints `XDG_RUNTIME_DIR is invalid or not set in the environment` for
/// every adapter search. When the variable names no folder, point it at a private, empty
/// one of our own (mode 0700), before any thread starts: there is no display to find
/// there, and nothing is printed.
fn quiet_window_system() {
    #[cfg(unix)]
    {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir()) {
            return;
        }
        let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
            return;
        };
        let dir = std::env::temp_dir().join(format!("graspmap-runtime-{uid}"));
        let ready = std::fs::create_dir_all(&dir).is_ok()
            && std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok()
            && std::fs::metadata(&dir).is_ok_and(|m| m.uid() == uid);
        if ready {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    }
}

//! The one way the integration tests run the `graspmap` binary: `cli([...])` with more
//! arguments added as needed (text or paths alike), then `.ok()` (it must succeed),
//! `.fails()` (it must fail with a message and no panic) or `.output()` (whatever happens).

use std::ffi::{OsStr, OsString};
use std::process::{Child, Command, Output, Stdio};

/// A `graspmap` command line being put together.
pub(crate) struct Cli {
    args: Vec<OsString>,
    env: Vec<(OsString, Option<OsString>)>,
}

/// `graspmap ARGS…`; add more with [`Cli::arg`] and [`Cli::args`].
pub(crate) fn cli<I, S>(args: I) -> Cli
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    Cli {
        args: Vec::new(),
        env: Vec::new(),
    }
    .args(args)
}

impl Cli {
    /// One more argument.
    pub(crate) fn arg(mut self, arg: impl AsRef<OsStr>) -> Self {
        self.args.push(arg.as_ref().to_os_string());
        self
    }

    /// More arguments.
    pub(crate) fn args<I, S>(mut self, args: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        self.args
            .extend(args.into_iter().map(|a| a.as_ref().to_os_string()));
        self
    }

    /// Runs with `key` set to `value` in the environment.
    pub(crate) fn env(mut self, key: &str, value: impl AsRef<OsStr>) -> Self {
        self.env
            .push((key.into(), Some(value.as_ref().to_os_string())));
        self
    }

    /// Runs without `key` in the environment.
    pub(crate) fn env_remove(mut self, key: &str) -> Self {
        self.env.push((key.into(), None));
        self
    }

    fn command(&self) -> Command {
        let mut command = Command::new(env!("CARGO_BIN_EXE_graspmap"));
        command.args(&self.args);
        for (key, value) in &self.env {
            match value {
                Some(v) => command.env(key, v),
                None => command.env_remove(key),
            };
        }
        command
    }

    fn shown(&self) -> String {
        self.args
            .iter()
            .map(|a| a.to_string_lossy())
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// Runs it and returns what it did, whatever its exit status.
    pub(crate) fn output(self) -> Output {
        self.command().output().expect("graspmap runs")
    }

    /// Runs it, asserting that it succeeds (its stderr the message when not); its output.
    pub(crate) fn succeeds(self) -> Output {
        let shown = self.shown();
        let out = self.output();
        assert!(
            out.status.success(),
            "graspmap {shown}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out
    }

    /// Runs it, asserting that it succeeds; its stdout.
    pub(crate) fn ok(self) -> String {
        String::from_utf8_lossy(&self.succeeds().stdout).into_owned()
    }

    /// Runs it, asserting that it fails with a message and without a panic; its stderr.
    pub(crate) fn fails(self) -> String {
        let shown = self.shown();
        let out = self.output();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(!out.status.success(), "graspmap {shown} should fail");
        assert!(
            !stderr.contains("panicked"),
            "graspmap {shown} panicked: {stderr}"
        );
        assert!(
            !stderr.trim().is_empty(),
            "graspmap {shown} failed without a message"
        );
        stderr
    }

    /// Starts it with stdout and stderr piped, for a reader that goes away early.
    pub(crate) fn spawn_piped(self) -> Child {
        self.command()
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("graspmap starts")
    }
}
